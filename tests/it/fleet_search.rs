//! The certified fleet search against the exhaustive one on synthetic fleets: the same
//! per-vehicle optima and capex–saving options, the same standard pack and landscape, the
//! same retrofit order and totals; the fleet's best saving per (bank, count) exact or inside
//! its stated ceiling; and the fuel floor the bounds rest on below every design's fuel.

use crate::fleet_analysis::{SMALL, URBAN, manifest, study};
use raps::design::{Design, random_designs};
use raps::fleet::analysis::AnalysisConfig;
use raps::fleet::analysis::search::Search;
use raps::fleet::analysis::search::bound::day_floors;
use raps::fleet::{Fleet, cases};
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
    let cfg = |search| AnalysisConfig {
        grid: grid.clone(),
        search,
        feasible_share: share,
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
                match x.ceiling_money {
                    None => assert_eq!(x.saving_money, y.saving_money, "{at}: {x:?}"),
                    Some(top) => assert!(
                        x.saving_money <= y.saving_money && y.saving_money <= top,
                        "{at}: {x:?} against {y:?}"
                    ),
                }
            }
            let cert = &c.certificate;
            assert_eq!(cert.designs_total, e.certificate.designs_total);
            assert!(cert.designs_evaluated <= cert.designs_total);
            assert!(c.stats.pairs <= e.stats.pairs + e.stats.pairs / 2);
            pruned |= cert.designs_evaluated < cert.designs_total;
        }
    }
    assert!(pruned, "the bounds ruled nothing out on any fleet");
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
    for text in [MIXED, PRESETS] {
        let dir = tempfile::tempdir().unwrap();
        let fleet = Fleet::load(&manifest(dir.path(), text)).unwrap();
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
                    let (lo, hi, capex) = day_floors(&case, &design);
                    let j = e.costs.cost();
                    assert_eq!(capex, e.costs.initial, "{at}");
                    assert!(lo <= hi, "{at}: {lo} > {hi}");
                    assert!(lo <= j, "{at}: J floor {lo} above J {j}");
                    if e.feasible {
                        assert!(hi <= j, "{at}: feasible-day J floor {hi} above J {j}");
                        feasible += 1;
                        lifted += (hi - lo > 0.02 * (j - lo)) as u32;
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
}
