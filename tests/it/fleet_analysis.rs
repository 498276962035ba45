//! The fleet analyses against references computed design by design on the float64 model:
//! per-vehicle optima over days and generator options, the fleet-standard pack, the budget
//! plan and the break-even price; parked stretches and per-day cargo in the cases; the
//! generator gene of GA and SA, and a problem that pairs designs with their generator's cases.

use raps::design::Design;
use raps::fleet::analysis::vehicle::Sums;
use raps::fleet::analysis::{self, AnalysisConfig, Evaluate, FleetStudy};
use raps::fleet::designs::{DesignSet, FleetDesigns};
use raps::fleet::engine::Outcome;
use raps::fleet::{Fleet, cases, survey};
use raps::optim::{Objective, Score, Space};
use raps::sim;
use raps::sweep::GridRequest;
use std::path::{Path, PathBuf};

/// Two entries on short shipped routes: cargo by day, two generator options, a pool.
pub const SMALL: &str = r#"
name = "small"
[economics]
fuel_price_per_l = 2.5
capital_budget_money = 9000
[[vehicle]]
id = "van"
preset = "gmc_savana_2500"
generators = ["own", "belt_14v_250a"]
[[vehicle.days]]
route = "nycc"
days = 2
cargo_mass_kg = [300, 700]
[[vehicle]]
id = "pool"
preset = "ford_transit_connect"
count = 3
[[vehicle.days]]
route = "udds"
days = 1
"#;

/// Synthetic delivery days on which a RAPS pays: the report's fixture.
pub const URBAN: &str = r#"
name = "urban"
[economics]
fuel_price_per_l = 1.6
capital_budget_money = 12000
[[vehicle]]
id = "u1"
preset = "gmc_savana_2500"
generators = ["own", "belt_14v_250a"]
[[vehicle.days]]
synth = "urban"
days = 1
seed = 3
[[vehicle]]
id = "s1"
preset = "ford_transit_250"
count = 4
[[vehicle.days]]
synth = "suburban"
days = 1
seed = 3
[[vehicle]]
id = "c1"
preset = "ford_transit_connect"
weight = 2.5
[[vehicle.days]]
synth = "urban"
days = 1
seed = 4
"#;

/// The coarse grid of the tests: two banks on 0.1 steps, a $3000 battery budget.
pub fn grid() -> GridRequest {
    GridRequest {
        banks: vec!["EV12_8DA_A".into(), "GBS_100AH_4S".into()],
        soc_step: 0.1,
        battery_budget_money: 3000.0,
        ..GridRequest::default()
    }
}

/// `text` written as `dir/fleet.toml`.
pub fn manifest(dir: &Path, text: &str) -> PathBuf {
    let p = dir.join("fleet.toml");
    std::fs::write(&p, text).unwrap();
    p
}

pub fn study(fleet: &Fleet, cfg: &AnalysisConfig) -> FleetStudy {
    let s = survey::survey(fleet, &mut ()).unwrap();
    let mut ev = crate::common::cpu(Some(2));
    let mut src = Evaluate {
        evaluator: &mut ev,
        cfg: cfg.engine,
    };
    analysis::run(fleet, &s, cfg, &mut src, &mut ()).unwrap()
}

fn small() -> (tempfile::TempDir, Fleet) {
    let dir = tempfile::tempdir().unwrap();
    let f = Fleet::load(&manifest(dir.path(), SMALL)).unwrap();
    (dir, f)
}

/// Every (option, design) of vehicle `v` summed over its days, design by design.
fn reference(fleet: &Fleet, designs: &FleetDesigns, v: usize) -> Vec<Vec<(Design, Sums)>> {
    let fv = &fleet.vehicles[v];
    let mut out: Vec<Vec<(Design, Sums)>> = (0..fv.generators.len())
        .map(|g| {
            designs
                .designs(v, 0..designs.count(v))
                .into_iter()
                .map(|mut d| {
                    d.generator = fv.generator_ids[g];
                    (d, Sums::default())
                })
                .collect()
        })
        .collect();
    for day in fleet.vehicle_days(v) {
        let d = cases::prepare(fleet, day.unwrap());
        for (g, row) in out.iter_mut().enumerate() {
            let case = cases::case(fleet, &d, g).unwrap();
            for (design, sums) in row.iter_mut() {
                sums.add(&Outcome::of(&sim::evaluate(&case, design)));
            }
        }
    }
    out
}

#[test]
fn per_vehicle_optima_match_design_by_design_evaluation() {
    let (_dir, fleet) = small();
    let cfg = AnalysisConfig {
        grid: grid(),
        ..AnalysisConfig::default()
    };
    let s = study(&fleet, &cfg);
    let designs = FleetDesigns::new(&fleet, &cfg.grid).unwrap();
    assert_eq!(fleet.generator_names, ["own", "belt_14v_250a"]);
    for (v, r) in s.vehicles.iter().enumerate() {
        let days = s.survey.vehicles[v].days;
        let all = reference(&fleet, &designs, v);
        let best = all
            .iter()
            .flatten()
            .min_by(|a, b| {
                a.1.score(days, 1.0, Objective::J)
                    .rank(&b.1.score(days, 1.0, Objective::J))
            })
            .unwrap();
        let got = r.best.as_ref().expect("a feasible design");
        assert_eq!(got.design, best.0, "{}", r.id);
        assert_eq!(got.cost_money, best.1.mean_cost(), "{}", r.id);
        assert_eq!(
            got.saving_money,
            s.survey.vehicles[v].conventional_cost_money() - best.1.mean_cost()
        );
    }
    // The standard pack: the largest Σ w·max(0, saving) with each vehicle's best option.
    let mut fleet_saving = vec![0.0; designs.grid.total as usize];
    for v in 0..fleet.vehicles.len() {
        let days = s.survey.vehicles[v].days;
        let conv = s.survey.vehicles[v].conventional_cost_money();
        let all = reference(&fleet, &designs, v);
        for j in 0..designs.count(v) as usize {
            let pick = all
                .iter()
                .map(|row| row[j].1.score(days, 1.0, Objective::J))
                .reduce(|a: Score, b| if b.better_than(&a) { b } else { a })
                .unwrap();
            if pick.feasible && conv - pick.cost > 0.0 {
                fleet_saving[designs.index_of(v, j as u64) as usize] +=
                    fleet.vehicles[v].weight * (conv - pick.cost);
            }
        }
    }
    let best = fleet_saving
        .iter()
        .enumerate()
        .filter(|(_, x)| **x > 0.0)
        .max_by(|a, b| a.1.total_cmp(b.1).then(b.0.cmp(&a.0)));
    assert_eq!(
        s.standard.as_ref().map(|st| st.index),
        best.map(|(i, _)| i as u64)
    );
    if let Some(st) = &s.standard {
        assert!((st.saving_money - best.unwrap().1).abs() < 1e-6 * st.saving_money.abs().max(1.0));
    }
    // The plan stays within the budget; the totals add up.
    assert!(s.plan.capex_money <= 9000.0);
    let plan_saving: f64 = s.plan.picks.iter().map(|p| p.saving_money).sum();
    assert!((plan_saving - s.plan.saving_money).abs() < 1e-6);
}

#[test]
fn a_single_days_break_even_is_the_case_studys() {
    let (_dir, fleet) = small();
    let cfg = AnalysisConfig {
        grid: grid(),
        ..AnalysisConfig::default()
    };
    let s = study(&fleet, &cfg);
    let r = &s.vehicles[1];
    assert_eq!(r.survey.days, 1);
    let b = r.best.as_ref().unwrap();
    let day = cases::prepare(&fleet, fleet.vehicle_days(1).next().unwrap().unwrap());
    let case = cases::case(&fleet, &day, 0).unwrap();
    let e = sim::evaluate(&case, &b.design);
    assert_eq!(
        b.break_even_money_per_l,
        raps::study::break_even_fuel_price(&e, &case.params.economics)
    );
    assert_eq!(b.capex_money, e.costs.initial);
    assert_eq!(b.cost_money, e.costs.objective);
}

#[test]
fn days_carry_their_cargo_and_the_generator_option() {
    let (_dir, fleet) = small();
    let days: Vec<_> = fleet
        .vehicle_days(0)
        .map(|d| cases::prepare(&fleet, d.unwrap()))
        .collect();
    let c0 = cases::case(&fleet, &days[0], 0).unwrap();
    let c1 = cases::case(&fleet, &days[1], 1).unwrap();
    assert_eq!(c0.params.vehicle.body.cargo_mass_kg, 300.0);
    assert_eq!(c1.params.vehicle.body.cargo_mass_kg, 700.0);
    assert_eq!((c0.generator_id, c1.generator_id), (0, 1));
    assert_eq!(c1.params.vehicle.generator.price_money, 450.0);
    // Heavier cargo burns more fuel on the same route.
    let c1_own = cases::case(&fleet, &days[1], 0).unwrap();
    assert!(c1_own.conventional.fuel_l > c0.conventional.fuel_l);
}

#[test]
fn parked_stretches_are_cut_before_simulation() {
    let (_dir, fleet) = small();
    let mut day = fleet.vehicle_days(0).next().unwrap().unwrap();
    let n = day.cycle.speed_mps.len();
    // Park 300 s in the middle of a stop-free stretch: insert zeros, mark them parked.
    let at = n / 2;
    let mut with_gap = day.cycle.speed_mps[..at].to_vec();
    with_gap.extend(std::iter::repeat_n(0.0, 300));
    with_gap.extend_from_slice(&day.cycle.speed_mps[at..]);
    let plain = cases::prepare(&fleet, day.clone());
    day.cycle.speed_mps = with_gap;
    day.parked = vec![(at, at + 300)];
    let cut = cases::prepare(&fleet, day);
    assert_eq!(cut.cycle.speed_mps, plain.cycle.speed_mps);
    assert_eq!(cut.info.parked_s, 300.0);
    assert_eq!(cut.info.duration_s, plain.info.duration_s);
    let a = cases::case(&fleet, &plain, 0).unwrap();
    let b = cases::case(&fleet, &cut, 0).unwrap();
    assert_eq!(a.conventional.fuel_l, b.conventional.fuel_l);
}

#[test]
fn a_feasible_share_below_one_admits_more_designs() {
    let (_dir, fleet) = small();
    let strict = study(
        &fleet,
        &AnalysisConfig {
            grid: grid(),
            ..AnalysisConfig::default()
        },
    );
    let loose = study(
        &fleet,
        &AnalysisConfig {
            grid: grid(),
            feasible_share: 0.5,
            ..AnalysisConfig::default()
        },
    );
    for (a, b) in strict.vehicles.iter().zip(&loose.vehicles) {
        let (ja, jb) = (a.best.as_ref().unwrap(), b.best.as_ref().unwrap());
        assert!(jb.cost_money <= ja.cost_money, "{}", a.id);
        assert!(jb.feasible_share >= 0.5);
    }
    let bad = AnalysisConfig {
        feasible_share: 0.0,
        ..AnalysisConfig::default()
    };
    assert!(
        bad.check()
            .unwrap_err()
            .to_string()
            .contains("--feasible-share")
    );
}

#[test]
fn memory_is_per_vehicle_not_per_day() {
    // More days of one vehicle change the sums, not what is kept: the result has one
    // entry per vehicle and at most K options each.
    let dir = tempfile::tempdir().unwrap();
    let text = SMALL.replace("days = 2", "days = 6").replace(
        "cargo_mass_kg = [300, 700]",
        "cargo_mass_kg = [300, 700, 300, 700, 300, 700]",
    );
    let fleet = Fleet::load(&manifest(dir.path(), &text)).unwrap();
    // Exhaustive, so that the small calls are many; the big run below is certified.
    let cfg = AnalysisConfig {
        grid: grid(),
        options: 3,
        engine: raps::fleet::engine::EngineConfig {
            days_per_call: 2,
            pairs_per_call: 100,
        },
        search: raps::fleet::analysis::search::Search::Exhaustive,
        ..AnalysisConfig::default()
    };
    let s = study(&fleet, &cfg);
    assert_eq!(s.survey.vehicles[0].days, 6);
    assert!(s.vehicles.iter().all(|r| r.options.len() <= 3));
    assert!(s.stats.calls > 10, "small calls: {}", s.stats.calls);
    // The same result as one big call per batch.
    let big = study(
        &fleet,
        &AnalysisConfig {
            grid: grid(),
            options: 3,
            ..AnalysisConfig::default()
        },
    );
    assert_eq!(
        s.vehicles
            .iter()
            .map(|r| r.best.clone())
            .collect::<Vec<_>>(),
        big.vehicles
            .iter()
            .map(|r| r.best.clone())
            .collect::<Vec<_>>()
    );
}

#[test]
fn refinement_runs_ga_and_sa_with_the_generator_as_a_gene() {
    let (_dir, fleet) = small();
    let mut rc = analysis::refine::RefineConfig::default();
    rc.ga = rc.ga.with_population(12).with_max_generations(4);
    rc.sa = rc.sa.with_chains(12).with_max_iterations(6);
    let cfg = AnalysisConfig {
        grid: grid(),
        refine: Some(rc),
        ..AnalysisConfig::default()
    };
    let s = study(&fleet, &cfg);
    let r = s.vehicles[0].refined.as_ref().expect("refined");
    assert!(r.calls <= 1 + 6 + 1, "GA and SA share calls: {}", r.calls);
    for d in [&r.ga, &r.sa] {
        assert!(
            fleet.vehicles[0]
                .generator_ids
                .contains(&d.design.generator)
        );
    }
    let opt = s.vehicles[0].optimum().unwrap();
    assert!(opt.cost_money <= s.vehicles[0].best.as_ref().unwrap().cost_money);
}

#[test]
fn the_generator_gene_leaves_single_generator_runs_unchanged() {
    use raps::optim::{ga, sa};
    let space = Space {
        banks: vec![(
            0,
            raps::design::BankBounds {
                min_banks: 1,
                max_banks: 6,
                soc_low_min: 0.3,
                soc_high_max: 1.0,
            },
        )],
    };
    let f = |ds: &[Design]| -> Vec<Score> {
        ds.iter()
            .map(|d| {
                Score::feasible(
                    (d.banks as f64 - 3.0).powi(2)
                        + (d.soc_low - 0.5).powi(2)
                        + if d.generator == 5 { 0.0 } else { 10.0 },
                )
            })
            .collect()
    };
    let gc = ga::GaConfig::default()
        .with_population(16)
        .with_max_generations(10);
    let sc = sa::SaConfig::default()
        .with_chains(16)
        .with_max_iterations(20);
    let mut p = f;
    let plain = ga::run(&space, &gc, &mut p).unwrap();
    assert_eq!(
        ga::run_with_generators(&space, &[], &gc, &mut p).unwrap(),
        plain
    );
    assert_eq!(
        ga::run_with_generators(&space, &[0], &gc, &mut p).unwrap(),
        plain
    );
    let plain = sa::run(&space, &sc, &mut p).unwrap();
    assert_eq!(
        sa::run_with_generators(&space, &[], &sc, &mut p).unwrap(),
        plain
    );
    // With options, the gene finds the generator that pays.
    let g = ga::run_with_generators(&space, &[2, 5, 7], &gc, &mut p).unwrap();
    assert_eq!(g.best.generator, 5);
    let s = sa::run_with_generators(&space, &[2, 5, 7], &sc, &mut p).unwrap();
    assert_eq!(s.best.generator, 5);
}

#[test]
fn a_multi_case_problem_pairs_each_design_with_its_generators_cases() {
    use raps::optim::{MultiCaseProblem, Problem};
    let (_dir, fleet) = small();
    let day = cases::prepare(&fleet, fleet.vehicle_days(0).next().unwrap().unwrap());
    let c0 = cases::case(&fleet, &day, 0).unwrap();
    let c1 = cases::case(&fleet, &day, 1).unwrap();
    let refs = [&c0, &c1];
    let mut ev = crate::common::cpu(Some(1));
    let mut p = MultiCaseProblem {
        cases: &refs,
        weights: vec![1.0, 1.0],
        min_feasible_share: 1.0,
        evaluator: &mut ev,
        objective: Default::default(),
    };
    let d = Design {
        bank: 2,
        banks: 2,
        soc_low: 0.7,
        soc_high: 0.8,
        generator: 0,
    };
    let d1 = Design { generator: 1, ..d };
    let got = p.cost(&[d, d1]).unwrap();
    assert_eq!(got[0].cost, sim::evaluate(&c0, &d).costs.objective);
    assert_eq!(got[1].cost, sim::evaluate(&c1, &d1).costs.objective);
    let err = p.cost(&[Design { generator: 9, ..d }]).unwrap_err();
    assert!(err.to_string().contains("generator option 9"), "{err}");
}
