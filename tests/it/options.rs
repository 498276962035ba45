//! Model options (docs/model.md §9, §11): the shutdown delay, the regen and overload rules,
//! battery life and replacement — their behaviour, their defaults (the model unchanged) and
//! their range checks.

use raps::cycle::{self, ServiceLoad};
use raps::design::Design;
use raps::econ;
use raps::params::{ParamSources, Params};
use raps::sim::trace::{GenMode, TraceRow};
use raps::sim::{self, Case};
use raps::vehicle::{OverloadRule, RegenRule};

fn case_with(name: &str, f: impl FnOnce(&mut Params)) -> Case {
    let mut p = Params::defaults();
    f(&mut p);
    raps::params::validate::vehicle(&p.vehicle).unwrap();
    Case::new(p, cycle::load(name).unwrap(), ServiceLoad::default_reefer()).unwrap()
}

fn design(case: &Case, bank: &str, n: u32, lo: f64, hi: f64) -> Design {
    Design {
        bank: case.params.banks.index_of(bank).unwrap(),
        banks: n,
        soc_low: lo,
        soc_high: hi,
        generator: 0,
    }
}

fn trace(case: &Case, d: &Design) -> Vec<TraceRow> {
    let mut rows = Vec::new();
    sim::raps::simulate(case, &case.design_model(d), &mut rows);
    rows
}

fn set(spec: &str) -> String {
    Params::load(&ParamSources {
        set: vec![spec.to_string()],
        ..ParamSources::default()
    })
    .unwrap_err()
    .to_string()
}

#[test]
fn defaults_are_the_model() {
    let c = Params::defaults().vehicle.control;
    assert_eq!(c.idle_shutdown_delay_s, 0.0);
    assert_eq!(c.regen_rule, RegenRule::Surplus);
    assert_eq!(c.overload_rule, OverloadRule::MoreThanConventional);
    assert!(!Params::defaults().economics.battery_replacement);
}

/// With a delay of d seconds the engine idles (at ω_idle, fuelled, counted as engine on)
/// for the first d seconds of every stop and is off after, unless latched.
#[test]
fn shutdown_delay_idles_the_first_seconds_of_every_stop() {
    let base = case_with("industry_partner", |_| {});
    let delayed = case_with("industry_partner", |p| {
        p.vehicle.control.idle_shutdown_delay_s = 30.0
    });
    let d = design(&base, "EV12_8DA_A", 3, 0.50, 0.60); // never latches on this day
    let rows0 = trace(&base, &d);
    let rows = trace(&delayed, &d);
    let idle_w = base.params.vehicle.engine.idle_radps();
    let mut delay_steps = 0;
    for (r, sp) in rows.iter().zip(&delayed.steps) {
        assert!(!r.latched);
        if sp.moving {
            assert_eq!(sp.stop_elapsed_s, 0.0);
            continue;
        }
        let inside = sp.stop_elapsed_s < 30.0;
        assert_eq!(sp.delay_idle, inside, "step {}", r.k);
        assert_eq!(r.engine_on, inside, "step {}", r.k);
        if inside {
            delay_steps += 1;
            assert!((r.omega_e - idle_w).abs() < 1e-12);
            assert!(r.fuel_lps > 0.0);
            // Idling is inefficient (η_E < 0.30): no opportunistic charging.
            assert_eq!(r.mode, GenMode::Off);
        } else {
            assert_eq!(r.fuel_lps, 0.0);
        }
    }
    // Σ over the stops of min(stop length, 30 s), from the cycle itself.
    let mut expected = 0;
    let mut run = 0;
    for sp in &delayed.steps {
        if sp.moving {
            expected += run.min(30);
            run = 0;
        } else {
            run += 1;
        }
    }
    expected += run.min(30);
    assert_eq!(delay_steps, expected);
    assert!(delay_steps > 6 * 30);
    let e0 = sim::evaluate(&base, &d);
    let e = sim::evaluate(&delayed, &d);
    assert_eq!(e.day.engine_on_s - e0.day.engine_on_s, delay_steps as f64);
    assert_eq!(
        e0.day.idle_avoided_s - e.day.idle_avoided_s,
        delay_steps as f64
    );
    assert!(e.fuel_l_per_day > e0.fuel_l_per_day);
    assert_eq!(rows0.len(), rows.len());
    // A delay of a whole day idles at every stop: the RAPS van then avoids no idling.
    let day = case_with("industry_partner", |p| {
        p.vehicle.control.idle_shutdown_delay_s = 86_400.0
    });
    assert_eq!(sim::evaluate(&day, &d).day.idle_avoided_s, 0.0);
}

/// An explicit delay of 0 and the default give the same numbers, bit for bit.
#[test]
fn zero_delay_is_the_thesis() {
    let a = case_with("general", |_| {});
    let b = case_with("general", |p| p.vehicle.control.idle_shutdown_delay_s = 0.0);
    let d = design(&a, "EV12_8DA_A", 2, 0.70, 0.75);
    assert_eq!(sim::evaluate(&a, &d), sim::evaluate(&b, &d));
}

/// `wheel_only` regen: the generator torque stays out of T_E, so regen can happen while the
/// engine is fuelled for T_R, and it regenerates more than `surplus`.
#[test]
fn wheel_only_regen_is_the_pre_amendment_reading() {
    let surplus = case_with("general", |_| {});
    let wheel = case_with("general", |p| {
        p.vehicle.control.regen_rule = RegenRule::WheelOnly
    });
    let d = design(&surplus, "GBS_100AH_4S", 1, 0.30, 0.85);
    let m = surplus.design_model(&d);
    let rows = trace(&wheel, &d);
    let mut fuelled_regen = 0;
    for r in rows.iter().filter(|r| r.mode == GenMode::Regen) {
        let sp = &wheel.steps[r.k - 1];
        let f = m.mass_kg * sp.c_mass + sp.c_0;
        // T_E is the drive torque plus T_R only.
        assert_eq!(
            r.t_e,
            f * sp.op.k_brake + wheel.params.vehicle.engine.resist_torque_nm
        );
        fuelled_regen += (r.fuel_lps > 0.0) as usize;
    }
    assert!(
        fuelled_regen > 0,
        "wheel_only regenerates on fuelled steps too"
    );
    let es = sim::evaluate(&surplus, &d);
    let ew = sim::evaluate(&wheel, &d);
    assert!(ew.regen_kwh > es.regen_kwh);
}

/// `ignore`: overload steps are still counted but never make a design infeasible.
#[test]
fn overload_rule_ignore_keeps_overloaded_designs_feasible() {
    let strict = case_with("general", |_| {});
    let lax = case_with("general", |p| {
        p.vehicle.control.overload_rule = OverloadRule::Ignore
    });
    let d = design(&strict, "EV12_8DA_A", 2, 0.70, 0.75);
    let es = sim::evaluate(&strict, &d);
    let el = sim::evaluate(&lax, &d);
    assert!(es.day.overload_steps > strict.conventional.overload_steps);
    assert_ne!(es.flags & sim::flag::OVERLOAD, 0);
    assert_eq!(el.day.overload_steps, es.day.overload_steps);
    assert_eq!(el.flags & sim::flag::OVERLOAD, 0);
    assert_eq!(el.feasible, el.flags == 0);
    assert!(el.feasible);
}

#[test]
fn replacements_within_the_horizon() {
    assert_eq!(econ::replacements_within(5.0, f64::INFINITY), 0);
    assert_eq!(econ::replacements_within(5.0, 5.0), 0);
    assert_eq!(econ::replacements_within(5.0, 5.0 * (1.0 - 1e-12)), 0);
    assert_eq!(econ::replacements_within(5.0, 4.9), 1);
    assert_eq!(econ::replacements_within(5.0, 2.5), 1);
    assert_eq!(econ::replacements_within(5.0, 2.4), 2);
    assert_eq!(econ::replacements_within(5.0, 0.0), u32::MAX);
}

/// Battery life from the cycle-life curve: reported always, priced into J and the paybacks
/// only with `economics.battery_replacement`.
#[test]
fn battery_replacement_is_off_by_default_and_priced_when_on() {
    let off = case_with("general", |_| {});
    let on = case_with("general", |p| p.economics.battery_replacement = true);
    // One lead-acid bank cycles hard: it wears out within five years.
    let d = design(&off, "EV12_140X", 1, 0.70, 0.75);
    let a = sim::evaluate(&off, &d);
    let b = sim::evaluate(&on, &d);
    let chem = &off.params.banks.chemistry["lead_acid"];
    let dod = 1.0 - a.day.soc_min;
    let phi = chem.life_throughput_efc(dod).unwrap();
    let life = (phi / a.full_cycles_per_day / 260.0).min(chem.calendar_life_years.unwrap());
    assert!((a.battery_life_years - life).abs() < 1e-12 * life);
    assert!(a.battery_life_years < 5.0, "{} years", a.battery_life_years);
    assert!(a.battery_replacements >= 1);
    // Off: the thesis's J; on: J and the investment carry the replacement packs.
    assert_eq!(a.costs.replacement, 0.0);
    assert!((a.costs.objective - (a.costs.fuel + a.costs.plug_in + a.costs.initial)).abs() < 1e-6);
    let pack = 1.13 * off.params.banks.bank[d.bank].price_money;
    let extra = b.battery_replacements as f64 * pack;
    assert!((b.costs.replacement - extra).abs() < 1e-9);
    assert!((b.costs.objective - a.costs.objective - extra).abs() < 1e-6);
    // The paybacks invest the replacements too: a design that saves fuel, with lead-acid's
    // calendar life cut to 2 years (two replacements in five).
    let short = case_with("industry_partner", |p| {
        p.economics.battery_replacement = true;
        p.banks
            .chemistry
            .get_mut("lead_acid")
            .unwrap()
            .calendar_life_years = Some(2.0);
    });
    let d2 = design(&short, "EV12_8DA_A", 2, 0.70, 0.75);
    let e = sim::evaluate(&short, &d2);
    assert_eq!(e.battery_replacements, 2);
    let invested = e.costs.initial + 2.0 * 2.0 * 1.13 * 740.0;
    assert!(e.costs.fuel_saving > 0.0);
    assert!((e.costs.payback_years - invested / (e.costs.fuel_saving / 5.0)).abs() < 1e-9);
    assert!(
        (e.costs.net_payback_years - invested / ((e.costs.fuel_saving - e.costs.plug_in) / 5.0))
            .abs()
            < 1e-9
    );
    assert!((e.costs.total_added - (invested + e.costs.plug_in)).abs() < 1e-9);
    // A big LFP pack barely cycles: its calendar life (10 years) outlasts the horizon.
    let big = design(&off, "GBS_100AH_4S", 4, 0.30, 0.85);
    let e = sim::evaluate(&on, &big);
    assert_eq!(e.battery_replacements, 0);
    assert_eq!(e.costs.replacement, 0.0);
}

#[test]
fn option_values_are_range_checked() {
    for (spec, want) in [
        (
            "vehicle.control.idle_shutdown_delay_s=-1",
            "--set vehicle.control.idle_shutdown_delay_s: expected a number in [0, 86400], found -1",
        ),
        (
            "vehicle.control.idle_shutdown_delay_s=86401",
            "control.idle_shutdown_delay_s: expected a number in [0, 86400], found 86401",
        ),
        (
            "vehicle.control.idle_shutdown_delay_s=nan",
            "control.idle_shutdown_delay_s: expected a number in [0, 86400], found NaN",
        ),
        (
            "vehicle.control.regen_rule=free",
            "expected `surplus` or `wheel_only` for control.regen_rule, found `free`",
        ),
        (
            "vehicle.control.overload_rule=never",
            "expected `more_than_conventional` or `ignore` for control.overload_rule, found `never`",
        ),
    ] {
        let e = set(spec);
        assert!(e.contains(want), "{spec}: {e}");
    }
    // Cycle-life curves are checked with the catalogue.
    let check = |f: &dyn Fn(&mut raps::vehicle::Chemistry)| {
        let mut cat = Params::defaults().banks;
        f(cat.chemistry.get_mut("lead_acid").unwrap());
        raps::params::validate::catalogue(&cat)
            .unwrap_err()
            .to_string()
    };
    let e = check(&|c| c.cycle_life = vec![4000.0, 2400.0, 2500.0, 900.0, 550.0, 400.0]);
    assert!(
        e.starts_with(
            "chemistry.lead_acid.cycle_life[2]: expected never increasing values, found 2500 after 2400"
        ),
        "{e}"
    );
    let e = check(&|c| c.cycle_life_dod[5] = 1.5);
    assert!(
        e.contains("chemistry.lead_acid.cycle_life_dod[5]: expected a number in (0, 1], found 1.5"),
        "{e}"
    );
    let e = check(&|c| c.calendar_life_years = Some(-2.0));
    assert!(e.contains("chemistry.lead_acid.calendar_life_years"), "{e}");
    let e = check(&|c| {
        c.cycle_life.pop();
    });
    assert!(
        e.contains("chemistry.lead_acid.cycle_life: expected as many values"),
        "{e}"
    );
    // Pricing replacements needs a curve for every chemistry.
    let mut p = Params::defaults();
    p.economics.battery_replacement = true;
    p.banks
        .chemistry
        .get_mut("lfp")
        .unwrap()
        .cycle_life_dod
        .clear();
    p.banks.chemistry.get_mut("lfp").unwrap().cycle_life.clear();
    let e = Case::new(
        p,
        cycle::load("nycc").unwrap(),
        ServiceLoad::default_reefer(),
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.starts_with("chemistry.lfp.cycle_life: economics.battery_replacement = true needs"),
        "{e}"
    );
}
