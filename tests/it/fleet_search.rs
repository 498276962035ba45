//! The certified fleet search against the exhaustive one on synthetic fleets: the same
//! per-vehicle optima and capex–saving options, the same standard pack and landscape, the
//! same retrofit order and totals; the fleet's best saving per (bank, count) exact or inside
//! its stated ceiling; and the fuel floor the bounds rest on below every design's fuel. The
//! same under `--objective npv` at a nonzero discount rate, where the chosen designs are the
//! NPV's (the highest mean NPV among the feasible designs, not J's optima).

use crate::fleet_analysis::{SMALL, URBAN, manifest, study};
use raps::design::{Design, random_designs};
use raps::fleet::analysis::AnalysisConfig;
use raps::fleet::analysis::search::Search;
use raps::fleet::analysis::search::bound::day_floors;
use raps::fleet::analysis::vehicle::Sums;
use raps::fleet::designs::{DesignSet, FleetDesigns};
use raps::fleet::engine::Outcome;
use raps::fleet::{Fleet, cases};
use raps::optim::Objective;
use raps::sim::{self, floor::fuel_floor_l};
use raps::sweep::GridRequest;

/// Six vans of three synthetic classes, two to three days each, two with a generator option.
const MIXED: &str = r#"
name = "mixed"
[economics]
fuel_price_per_l = 1.8
capital_budget_money = 15000
[[vehicle]]
id = "a"
preset = "gmc_savana_2500"
generators = ["own", "belt_14v_250a"]
[[vehicle.days]]
synth = "urban"
days = 3
seed = 11
[[vehicle]]
id = "b"
preset = "ford_transit_250"
count = 3
[[vehicle.days]]
synth = "suburban"
days = 2
seed = 12
[[vehicle]]
id = "c"
preset = "ford_transit_connect"
[[vehicle.days]]
synth = "regional"
days = 2
seed = 13
[[vehicle]]
id = "d"
preset = "gmc_savana_2500"
[[vehicle.days]]
synth = "urban"
days = 2
seed = 14
[[vehicle]]
id = "e"
preset = "ford_transit_250"
generators = ["own", "belt_14v_250a"]
[[vehicle.days]]
synth = "urban"
days = 2
seed = 15
[[vehicle]]
id = "f"
preset = "ford_transit_connect"
weight = 2
[[vehicle.days]]
synth = "suburban"
days = 2
seed = 16
"#;

/// Three vans of five and six synthetic days each with the reefer, on a small grid.
const LONG: &str = r#"
name = "long"
[economics]
fuel_price_per_l = 1.7
[[vehicle]]
id = "l1"
preset = "gmc_savana_2500"
service = "reefer_1100w"
[[vehicle.days]]
synth = "urban"
days = 5
seed = 31
[[vehicle]]
id = "l2"
preset = "ford_transit_250"
service = "reefer_1100w"
generators = ["own", "belt_14v_250a"]
[[vehicle.days]]
synth = "suburban"
days = 6
seed = 32
[[vehicle]]
id = "l3"
preset = "ford_transit_connect"
service = "reefer_1100w"
[[vehicle.days]]
synth = "urban"
days = 5
seed = 33
"#;

fn grids() -> Vec<GridRequest> {
    vec![
        GridRequest {
            banks: vec!["EV12_8DA_A".into(), "GBS_100AH_4S".into()],
            soc_step: 0.1,
            battery_budget_money: 3000.0,
            ..GridRequest::default()
        },
        GridRequest {
            banks: vec!["EV12_8DA_A".into(), "GBS_100AH_4S".into()],
            soc_step: 0.05,
            battery_budget_money: 5000.0,
            ..GridRequest::default()
        },
    ]
}

fn both(
    fleet: &Fleet,
    grid: &GridRequest,
    share: f64,
) -> (
    raps::fleet::analysis::FleetStudy,
    raps::fleet::analysis::FleetStudy,
) {
    both_by(fleet, grid, share, Objective::J)
}

fn both_by(
    fleet: &Fleet,
    grid: &GridRequest,
    share: f64,
    objective: Objective,
) -> (
    raps::fleet::analysis::FleetStudy,
    raps::fleet::analysis::FleetStudy,
) {
    let cfg = |search| AnalysisConfig {
        grid: grid.clone(),
        search,
        feasible_share: share,
        objective,
        ..AnalysisConfig::default()
    };
    (
        study(fleet, &cfg(Search::Certified)),
        study(fleet, &cfg(Search::Exhaustive)),
    )
}

#[test]
fn certified_search_finds_what_the_exhaustive_search_finds() {
    let mut pruned = false;
    let small_grid = GridRequest {
        banks: vec!["EV12_8DA_A".into()],
        soc_step: 0.1,
        battery_budget_money: 3000.0,
        ..GridRequest::default()
    };
    let runs = [
        ("small", SMALL, grids(), 1.0),
        ("urban", URBAN, grids(), 1.0),
        ("mixed", MIXED, grids(), 1.0),
        ("long", LONG, vec![small_grid.clone()], 1.0),
        ("long, share 0.6", LONG, vec![small_grid], 0.6),
    ];
    for (name, text, grids, share) in runs {
        let dir = tempfile::tempdir().unwrap();
        let fleet = Fleet::load(&manifest(dir.path(), text)).unwrap();
        for grid in grids {
            let (c, e) = both(&fleet, &grid, share);
            let at = format!("{name} at step {}", grid.soc_step);
            pruned |= same_result(&c, &e, &at);
        }
    }
    assert!(pruned, "the bounds ruled nothing out on any fleet");
}

/// Asserts that the certified study `c` found what the exhaustive `e` did; whether the
/// bounds ruled any design out.
fn same_result(
    c: &raps::fleet::analysis::FleetStudy,
    e: &raps::fleet::analysis::FleetStudy,
    at: &str,
) -> bool {
    assert_eq!(c.certificate.search, Search::Certified, "{at}");
    assert!(c.certificate.exact, "{at}");
    assert!(c.certificate.statement.starts_with("exact: "), "{at}");
    assert_eq!(e.certificate.search, Search::Exhaustive, "{at}");
    assert_eq!(
        c.vehicles, e.vehicles,
        "{at}: per-vehicle optima and options"
    );
    assert_eq!(c.standard, e.standard, "{at}: standard pack");
    assert_eq!(c.landscape, e.landscape, "{at}: standard landscape");
    assert_eq!(c.plan, e.plan, "{at}: retrofit order");
    assert_eq!(c.totals, e.totals, "{at}: totals");
    assert_eq!(c.by_count.len(), e.by_count.len());
    for (x, y) in c.by_count.iter().zip(&e.by_count) {
        assert_eq!((&x.bank, x.banks), (&y.bank, y.banks));
        assert_eq!(y.ceiling_money, None);
        let (xv, yv) = (x.value_money(), y.value_money());
        match x.ceiling_money {
            None => assert_eq!(xv, yv, "{at}: {x:?}"),
            Some(top) => assert!(xv <= yv && yv <= top, "{at}: {x:?} against {y:?}"),
        }
    }
    let cert = &c.certificate;
    assert_eq!(cert.designs_total, e.certificate.designs_total);
    assert!(cert.designs_evaluated <= cert.designs_total);
    assert!(c.stats.pairs <= e.stats.pairs + e.stats.pairs / 2);
    cert.designs_evaluated < cert.designs_total
}

/// The discount rate and escalation of the NPV tests (as `raps fleet run --set`): high
/// enough that the NPV's optima are not J's.
const NPV_RATES: [&str; 2] = [
    "economics.discount_rate=0.2",
    "economics.fuel_escalation=0.02",
];

/// The fleet of manifest `text` (written in `dir`) at [`NPV_RATES`].
fn at_npv_rates(dir: &std::path::Path, text: &str) -> Fleet {
    let mut fleet = Fleet::load(&manifest(dir, text)).unwrap();
    let set: Vec<String> = NPV_RATES.iter().map(|s| s.to_string()).collect();
    raps::fleet::overrides::apply(&mut fleet, &set, &[]).unwrap();
    assert_eq!(fleet.economics.base.discount_rate, 0.2);
    fleet
}

#[test]
fn certified_search_is_exact_under_npv() {
    let mut pruned = false;
    let small_grid = GridRequest {
        banks: vec!["EV12_8DA_A".into()],
        soc_step: 0.1,
        battery_budget_money: 3000.0,
        ..GridRequest::default()
    };
    let runs = [
        ("small", SMALL, grids(), 1.0),
        ("mixed", MIXED, grids(), 1.0),
        ("long, share 0.6", LONG, vec![small_grid], 0.6),
    ];
    for (name, text, grids, share) in runs {
        let dir = tempfile::tempdir().unwrap();
        let fleet = at_npv_rates(dir.path(), text);
        for grid in grids {
            let (c, e) = both_by(&fleet, &grid, share, Objective::Npv);
            let at = format!("{name} by NPV at step {}", grid.soc_step);
            assert_eq!(c.config.objective, Objective::Npv, "{at}");
            assert!(c.certificate.statement.contains("−NPV floor"), "{at}");
            pruned |= same_result(&c, &e, &at);
            // The plan and the standard name their NPV; the undiscounted saving stays beside.
            assert!(c.plan.npv_money.is_some(), "{at}");
            if let Some(st) = &c.standard {
                assert!(
                    st.npv_money.is_some() && st.optimum_npv_money.is_some(),
                    "{at}"
                );
            }
        }
    }
    assert!(
        pruned,
        "the bounds ruled nothing out on any fleet under NPV"
    );
}

/// Every design of every vehicle's grid with every generator option, summed over its days
/// on the float64 reference (independently of the analyses' passes).
fn every_design(fleet: &Fleet, grid: &GridRequest) -> Vec<Vec<(Design, Sums)>> {
    let designs = FleetDesigns::new(fleet, grid).unwrap();
    let mut out: Vec<Vec<(Design, Sums)>> = fleet
        .vehicles
        .iter()
        .enumerate()
        .map(|(v, fv)| {
            let local = designs.designs(v, 0..designs.count(v));
            fv.generator_ids
                .iter()
                .flat_map(|g| {
                    local.iter().map(move |d| {
                        let mut d = *d;
                        d.generator = *g;
                        (d, Sums::default())
                    })
                })
                .collect()
        })
        .collect();
    for day in fleet.days() {
        let d = cases::prepare(fleet, day.unwrap());
        let v = d.info.vehicle;
        let fv = &fleet.vehicles[v];
        for g in 0..fv.generators.len() {
            let case = cases::case(fleet, &d, g).unwrap();
            for (design, sums) in out[v].iter_mut() {
                if design.generator == case.generator_id {
                    sums.add(&Outcome::of(&sim::evaluate(&case, design)));
                }
            }
        }
    }
    out
}

#[test]
fn under_npv_each_optimum_has_the_highest_npv_of_the_feasible_designs() {
    let grid = grids().remove(0);
    let mut differs = 0;
    for text in [SMALL, MIXED] {
        let dir = tempfile::tempdir().unwrap();
        let fleet = at_npv_rates(dir.path(), text);
        let by = |objective| {
            study(
                &fleet,
                &AnalysisConfig {
                    grid: grid.clone(),
                    search: Search::Exhaustive,
                    objective,
                    ..AnalysisConfig::default()
                },
            )
        };
        let (npv, j) = (by(Objective::Npv), by(Objective::J));
        let all = every_design(&fleet, &grid);
        for (v, r) in npv.vehicles.iter().enumerate() {
            let days = r.survey.days;
            let feasible: Vec<&(Design, Sums)> = all[v]
                .iter()
                .filter(|(_, s)| s.feasible(days, 1.0))
                .collect();
            let at = format!("{}: {}", fleet.name, r.id);
            let Some(o) = r.optimum() else {
                assert!(feasible.is_empty(), "{at}: feasible designs but no optimum");
                continue;
            };
            let top = feasible
                .iter()
                .map(|(_, s)| s.mean_npv())
                .fold(f64::NEG_INFINITY, f64::max);
            let tol = 1e-9 * top.abs().max(1.0);
            assert!(
                (o.npv_money - top).abs() <= tol,
                "{at}: NPV {} of the optimum, best {top}",
                o.npv_money
            );
            assert!(
                feasible
                    .iter()
                    .any(|(d, s)| *d == o.design && s.mean_npv() == o.npv_money),
                "{at}: the optimum {:?} is not a feasible design of the grid",
                o.design
            );
            // J's optimum is J's: never a lower J, never a higher NPV than the NPV's own.
            let oj = j.vehicles[v]
                .optimum()
                .expect("the same designs are feasible");
            assert!(oj.cost_money <= o.cost_money + tol, "{at}");
            assert!(oj.npv_money <= o.npv_money + tol, "{at}");
            differs += (oj.design != o.design) as u32;
            // Its frontier is the NPV's: every option has a positive NPV, rising with capex.
            for w in r.options.windows(2) {
                assert!(
                    w[0].capex_money < w[1].capex_money && w[0].npv_money < w[1].npv_money,
                    "{at}"
                );
            }
            assert!(r.options.iter().all(|d| d.npv_money > 0.0), "{at}");
        }
        // The plan maximises the NPV within the budget: its picks' NPVs add up to it.
        let picked: f64 = npv.plan.picks.iter().map(|p| p.npv_money.unwrap()).sum();
        let plan = npv.plan.npv_money.unwrap();
        assert!((picked - plan).abs() <= 1e-6 * plan.abs().max(1.0));
        assert!(npv.plan.picks.iter().all(|p| p.design.npv_money > 0.0));
    }
    assert!(
        differs > 0,
        "the NPV chose J's optimum on every vehicle: the test shows nothing"
    );
}

/// Every vehicle preset with the synthetic fleets' reefer, on every synthetic class, with
/// dearer plug-in energy on the US 2025 economics (the energy balance's other branch).
const PRESETS: &str = r#"
name = "presets"
[economics]
fuel_price_per_l = 1.2
electricity_price_per_kwh = 0.45
preset = "us_2025"
[[vehicle]]
id = "savana"
preset = "gmc_savana_2500"
service = "reefer_1100w"
generators = ["own", "belt_14v_250a"]
[[vehicle.days]]
synth = "urban"
days = 2
seed = 21
[[vehicle]]
id = "transit"
preset = "ford_transit_250"
service = "reefer_1100w"
[[vehicle.days]]
synth = "suburban"
days = 2
seed = 22
[[vehicle]]
id = "connect"
preset = "ford_transit_connect"
service = "reefer_1100w"
[[vehicle.days]]
synth = "regional"
days = 2
seed = 23
[[vehicle]]
id = "npr"
preset = "isuzu_npr_hd_diesel"
service = "reefer_1100w"
[[vehicle.days]]
synth = "urban"
days = 2
seed = 24
[[vehicle]]
id = "express"
preset = "chevrolet_express_1500"
[[vehicle.days]]
synth = "suburban"
days = 2
seed = 25
"#;

#[test]
fn the_floors_are_below_every_designs_fuel_and_j() {
    let mut checked = 0;
    let mut tight = 0;
    let mut feasible = 0;
    let mut lifted = 0;
    let mut npv_lifted = 0;
    for (text, rates) in [(MIXED, false), (PRESETS, false), (MIXED, true)] {
        let dir = tempfile::tempdir().unwrap();
        let fleet = if rates {
            at_npv_rates(dir.path(), text)
        } else {
            Fleet::load(&manifest(dir.path(), text)).unwrap()
        };
        for day in fleet.days() {
            let d = cases::prepare(&fleet, day.unwrap());
            let fv = &fleet.vehicles[d.info.vehicle];
            for g in 0..fv.generators.len() {
                let case = cases::case(&fleet, &d, g).unwrap();
                let designs: Vec<Design> = random_designs(
                    &case.params.banks,
                    case.peak_service_w,
                    80,
                    6,
                    7 + d.info.index as u64,
                );
                for design in designs {
                    let m = case.design_model(&design);
                    let floor = fuel_floor_l(&case, m.mass_kg);
                    let e = sim::evaluate(&case, &design);
                    let at = format!("{}: {design:?}", d.info.label);
                    assert!(
                        floor <= e.fuel_l_per_day,
                        "{at}: floor {floor} L above {} L",
                        e.fuel_l_per_day
                    );
                    assert!(floor > 0.0);
                    tight += (floor > 0.5 * e.fuel_l_per_day) as u32;
                    checked += 1;
                    let (lo, hi, capex) = day_floors(&case, &design, Objective::J);
                    let j = e.costs.cost();
                    assert_eq!(capex, e.costs.initial, "{at}");
                    assert!(lo <= hi, "{at}: {lo} > {hi}");
                    assert!(lo <= j, "{at}: J floor {lo} above J {j}");
                    // The same floors of −NPV (at the manifests' discount rates).
                    let (nlo, nhi, _) = day_floors(&case, &design, Objective::Npv);
                    let c = -e.costs.npv;
                    assert!(nlo <= nhi, "{at}: {nlo} > {nhi}");
                    assert!(nlo <= c, "{at}: −NPV floor {nlo} above −NPV {c}");
                    if e.feasible {
                        assert!(hi <= j, "{at}: feasible-day J floor {hi} above J {j}");
                        assert!(
                            nhi <= c,
                            "{at}: feasible-day −NPV floor {nhi} above −NPV {c}"
                        );
                        feasible += 1;
                        lifted += (hi - lo > 0.02 * (j - lo)) as u32;
                        npv_lifted += (nhi - nlo > 0.02 * (c - nlo)) as u32;
                    }
                }
            }
        }
    }
    assert!(checked > 1000, "{checked}");
    // The fuel floor is a real bound, not zero: most of a day's fuel is the driving.
    assert!(tight * 2 > checked, "{tight} of {checked}");
    // The energy balance lifts the floor for most feasible designs.
    assert!(feasible > 200, "{feasible}");
    assert!(lifted * 2 > feasible, "{lifted} of {feasible}");
    assert!(npv_lifted * 2 > feasible, "{npv_lifted} of {feasible}");
}
