//! The full cost of a retrofit (docs/model.md §11: capital, carbon, payload, degradation)
//! and the objective the optimisers take (J or NPV): each optional line and term enters J
//! and the NPV as documented, the thesis' J is untouched while they are 0, and the objective
//! switch moves the optimum where discounting should.

use raps::cycle::{self, ServiceLoad};
use raps::design::Design;
use raps::optim::{Objective, Problem, RapsProblem};
use raps::params::{ParamSources, Params};
use raps::sim::{self, Case, Evaluation};
use std::process::Command;

fn params(economics: Option<&str>, set: &[&str]) -> Result<Params, String> {
    Params::load(&ParamSources {
        economics: economics.map(String::from),
        set: set.iter().map(|s| s.to_string()).collect(),
        ..Default::default()
    })
    .map_err(|e| e.to_string())
}

fn case_with(p: Params, cycle: &str) -> Case {
    Case::new(
        p,
        cycle::load(cycle).unwrap(),
        ServiceLoad::default_reefer(),
    )
    .unwrap()
}

fn design(p: &Params, bank: &str, banks: u32, low: f64, high: f64) -> Design {
    Design {
        bank: p.banks.index_of(bank).unwrap(),
        banks,
        soc_low: low,
        soc_high: high,
        generator: 0,
    }
}

/// A design on the general day, with the default economics changed by `set`.
fn eval(set: &[&str]) -> (Evaluation, Case) {
    let p = params(None, set).unwrap();
    let d = design(&p, "EV12_8DA_A", 3, 0.55, 0.70);
    let case = case_with(p, "general");
    (sim::evaluate(&case, &d), case)
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1.0)
}

#[test]
fn capital_lines_add_up_and_enter_j_once() {
    let (base, _) = eval(&[]);
    let (e, _) = eval(&[
        "economics.installation_hours=7.5",
        "economics.installation_rate_per_h=42",
        "economics.reefer_conversion_money=1800",
        "economics.start_stop_money=520",
        "economics.charger_money=640",
    ]);
    let c = &e.costs.capital;
    assert_eq!(c.installation, 7.5 * 42.0);
    let lines = c.batteries
        + c.accessories
        + c.generator
        + c.installation
        + c.reefer_conversion
        + c.start_stop
        + c.charger;
    assert!(close(lines, c.total) && close(c.total, e.costs.initial));
    let added = 7.5 * 42.0 + 1800.0 + 520.0 + 640.0;
    assert!(close(e.costs.initial - base.costs.initial, added));
    assert!(close(e.costs.objective - base.costs.objective, added));
    // The NPV pays them at year 0; the fuel is the same.
    assert!(close(base.costs.npv - e.costs.npv, added));
    assert_eq!(base.costs.fuel.to_bits(), e.costs.fuel.to_bits());
    // Without them the breakdown is the thesis' hardware, and J is the thesis' to the bit.
    let b = &base.costs.capital;
    assert_eq!(
        b.installation + b.reefer_conversion + b.start_stop + b.charger,
        0.0
    );
    assert_eq!(b.total.to_bits(), base.costs.initial.to_bits());
}

#[test]
fn carbon_price_charges_the_raps_van_and_credits_the_net_saving() {
    let (base, case) = eval(&["economics.discount_rate=0"]);
    let (e, _) = eval(&[
        "economics.discount_rate=0",
        "economics.carbon_price_per_t=95",
    ]);
    let econ = &case.params.economics;
    let days = econ.horizon_days();
    let raps_t = (e.co2_kg_per_day + e.grid_co2_kg_per_day) * days / 1000.0;
    let net_t = e.net_co2_saved_kg_per_day * days / 1000.0;
    assert!(net_t > 0.0);
    assert!(close(e.costs.carbon, 95.0 * raps_t));
    assert!(close(
        e.costs.objective - base.costs.objective,
        95.0 * raps_t
    ));
    // The saving and the (undiscounted) NPV gain the net CO₂ saved at the price.
    assert!(close(
        e.costs.total_saving - base.costs.total_saving,
        95.0 * net_t
    ));
    assert!((e.costs.npv - base.costs.npv - 95.0 * net_t).abs() < 1e-6);
}

#[test]
fn payload_value_and_restart_wear_enter_j_as_documented() {
    let (base, case) = eval(&[]);
    let (e, _) = eval(&[
        "economics.payload_value_per_kg_year=1.5",
        "economics.restart_wear_per_restart=0.004",
    ]);
    let econ = &case.params.economics;
    let cat = &case.params.banks;
    let d = &e.design;
    let mass = d.banks as f64 * cat.bank[d.bank].mass_kg
        + cat.chemistry_of(d.bank).accessories_kg
        + case.params.vehicle.generator.mass_kg;
    assert!(close(e.costs.payload, 1.5 * mass * econ.years));
    assert!(e.day.restarts > 0);
    let wear = 0.004 * e.day.restarts as f64 * econ.horizon_days();
    assert!(close(e.costs.restart_wear, wear));
    let more = e.costs.payload + wear;
    assert!(close(e.costs.objective - base.costs.objective, more));
    assert!(close(base.costs.total_saving - e.costs.total_saving, more));
    assert!(e.costs.npv < base.costs.npv);
}

#[test]
fn the_thesis_alpha_multiplies_the_battery_cost() {
    let (base, _) = eval(&[]);
    let (e, _) = eval(&["economics.degradation_k_d=0.5"]);
    let alpha = ((1.0 - 0.55) / 0.5f64).exp();
    assert!(close(
        e.costs.degradation,
        (alpha - 1.0) * base.costs.capital.batteries
    ));
    assert!(close(
        e.costs.objective - base.costs.objective,
        e.costs.degradation
    ));
    // A deeper threshold costs more.
    let p = params(None, &["economics.degradation_k_d=0.5"]).unwrap();
    let case = case_with(p.clone(), "general");
    let deep = sim::evaluate(&case, &design(&p, "EV12_8DA_A", 3, 0.35, 0.70));
    assert!(deep.costs.degradation > e.costs.degradation);
    // It is an alternative to the cycle-life replacements, not an addition; both named.
    let err = params(
        None,
        &[
            "economics.degradation_k_d=0.5",
            "economics.battery_replacement=true",
        ],
    )
    .unwrap_err();
    assert!(
        err.contains("degradation_k_d") && err.contains("battery_replacement"),
        "{err}"
    );
    let err = params(None, &["economics.degradation_k_d=0.01"]).unwrap_err();
    assert!(err.contains("--set economics.degradation_k_d"), "{err}");
}

#[test]
fn new_prices_are_range_checked_with_their_flag() {
    for set in [
        "economics.carbon_price_per_t=-5",
        "economics.payload_value_per_kg_year=1e6",
        "economics.installation_hours=-1",
        "economics.charger_money=nan",
    ] {
        let err = params(None, &[set]).unwrap_err();
        let field = set.split('=').next().unwrap();
        assert!(err.contains(&format!("--set {field}")), "{set}: {err}");
    }
}

/// Every design of a small grid on `case`, ranked under `objective` by the evaluator the
/// optimisers use: the best.
fn best_under(case: &Case, designs: &[Design], objective: Objective) -> Design {
    let mut ev = crate::common::cpu(None);
    let mut p = RapsProblem {
        case,
        evaluator: &mut ev,
        objective,
    };
    let scores = p.cost(designs).unwrap();
    let best = (0..designs.len())
        .reduce(|a, b| {
            if scores[b].better_than(&scores[a]) {
                b
            } else {
                a
            }
        })
        .unwrap();
    assert!(scores[best].feasible);
    designs[best]
}

#[test]
fn the_objective_switch_moves_the_optimum_where_discounting_bites() {
    // A long horizon at a steep discount rate: J (undiscounted) buys the banks whose fuel
    // saving repays them over ten years; the NPV discounts the late years away and keeps the
    // cheaper design. At a 0 % rate and no escalation the two agree.
    let set = [
        "economics.years=20",
        "economics.fuel_price_per_l=3",
        "economics.discount_rate=0.5",
    ];
    let p = params(None, &set).unwrap();
    let case = case_with(p.clone(), "industry_partner");
    let mut designs = Vec::new();
    for bank in &p.banks.bank {
        for n in 1..=6 {
            for k in 0..5 {
                let low = 0.30 + 0.1 * k as f64;
                designs.push(design(&p, &bank.name, n, low, low + 0.15));
            }
        }
    }
    let j = best_under(&case, &designs, Objective::J);
    let npv = best_under(&case, &designs, Objective::Npv);
    assert_ne!(
        j, npv,
        "the objectives agree here; the case needs a steeper rate"
    );
    eprintln!("J: {j:?}\nNPV: {npv:?}");
    let (ej, en) = (sim::evaluate(&case, &j), sim::evaluate(&case, &npv));
    assert!(en.costs.initial < ej.costs.initial);
    assert!(en.costs.npv > ej.costs.npv && ej.costs.objective < en.costs.objective);
    // Undiscounted, the NPV is the total saving = conventional cost − J: the same optimum.
    let p0 = params(None, &[set[0], set[1], "economics.discount_rate=0"]).unwrap();
    let case0 = case_with(p0, "industry_partner");
    assert_eq!(
        best_under(&case0, &designs, Objective::J),
        best_under(&case0, &designs, Objective::Npv)
    );
}

#[test]
fn the_study_takes_its_objective_by_name() {
    assert_eq!(Objective::parse("NPV"), Some(Objective::Npv));
    assert_eq!(Objective::parse("j"), Some(Objective::J));
    let out = Command::new(env!("CARGO_BIN_EXE_raps"))
        .args(["study", "--objective", "irr", "--out", "out/never"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--objective") && err.contains("npv"), "{err}");
}

#[test]
fn simulate_json_shows_the_capital_breakdown() {
    let out = Command::new(env!("CARGO_BIN_EXE_raps"))
        .args(["simulate", "--design", "EV12_8DA_A:2:0.70:0.75", "--json"])
        .args(["--set", "economics.charger_money=700"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let c = &v["raps"]["costs"];
    assert_eq!(c["capital"]["charger_money"], 700.0);
    for key in ["batteries_money", "installation_money", "total_money"] {
        assert!(c["capital"][key].is_number(), "{key}: {c}");
    }
    for key in ["carbon_money", "payload_money", "restart_wear_money"] {
        assert!(c[key].is_number(), "{key}: {c}");
    }
    let total = c["capital"]["total_money"].as_f64().unwrap();
    assert!((total - c["initial_money"].as_f64().unwrap()).abs() < 1e-9);
}

#[test]
fn fleet_paybacks_and_break_evens_count_every_priced_term() {
    use crate::fleet_analysis::{URBAN, grid, manifest, study};
    use raps::fleet::Fleet;
    use raps::fleet::analysis::AnalysisConfig;
    // URBAN on economics with a carbon price, a payload value and restart wear: every term
    // beside fuel, plug-in and capex that J counts.
    let dir = tempfile::tempdir().unwrap();
    let thesis = include_str!("../../src/presets/thesis_ontario_2016.toml");
    let priced = thesis
        .replace(
            "restart_wear_per_restart = 0.0",
            "restart_wear_per_restart = 0.05",
        )
        .replace("carbon_price_per_t = 0.0", "carbon_price_per_t = 120.0")
        .replace(
            "payload_value_per_kg_year = 0.0",
            "payload_value_per_kg_year = 4.0",
        );
    assert_ne!(priced, thesis);
    std::fs::write(dir.path().join("priced.toml"), priced).unwrap();
    let text = URBAN.replace("[economics]\n", "[economics]\npreset = \"priced.toml\"\n");
    let fleet = Fleet::load(&manifest(dir.path(), &text)).unwrap();
    let base = &fleet.economics.base;
    assert!(base.carbon_price_per_t > 0.0 && base.payload_value_per_kg_year > 0.0);
    let econ = fleet.economics.for_fuel(raps::fleet::Fuel::Gasoline);
    let cfg = AnalysisConfig {
        grid: grid(),
        ..AnalysisConfig::default()
    };
    let s = study(&fleet, &cfg);
    let mut checked = 0;
    for r in &s.vehicles {
        for d in r.best.iter().chain(&r.options) {
            // saving = conventional − J = net saving per year × years − investment, when the
            // net saving and the investment carry every term J does.
            let invested = d.capex_money + d.replacement_money;
            let from_parts = d.net_saving_money_per_year * econ.years - invested;
            assert!(
                (from_parts - d.saving_money).abs() <= 1e-6 * d.saving_money.abs().max(1.0),
                "{}: net saving {} × {} years − investment {invested} = {from_parts}, but J saves {}",
                d.words(),
                d.net_saving_money_per_year,
                econ.years,
                d.saving_money
            );
            // The saving is linear in the fuel price with slope ΔL·D, zero at the break-even.
            if let Some(p) = d.break_even_money_per_l {
                let conv = r.survey.conventional_fuel_l_per_day();
                let slope = (conv - d.fuel_l_per_day) * econ.horizon_days();
                let at_break_even = d.saving_money + (p - econ.fuel_price_per_l) * slope;
                assert!(
                    at_break_even.abs() <= 1e-6 * d.saving_money.abs().max(1.0),
                    "{}: break-even {p}/L leaves a saving of {at_break_even}",
                    d.words()
                );
            }
            checked += 1;
        }
    }
    assert!(checked >= 3, "only {checked} designs had a result to check");
}
