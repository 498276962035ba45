//! The optional refinement of a vehicle's grid optimum by GA and SA ([`refine`]): both run
//! together over a [`MultiCaseProblem`] holding the vehicle's days once per generator option
//! (weights `1/days`, the stated feasible share), one evaluator call per round
//! ([`together::run_together_on`]), with the bank, the count, the two thresholds and the
//! generator as genes, minimising the study's objective (J, or −NPV, each with J's
//! infeasibility penalty: [`crate::optim::Objective::cost`]). Their best designs are then
//! judged like the grid's (the objective's mean cost without penalty over every day,
//! [`super::vehicle::Sums`]), and the better of the three is the vehicle's optimum.
//!
//! Memory: unlike the grid pass, which streams days, this holds one vehicle's cases (its
//! days × generator options) while its runs go.

use super::vehicle::{DesignSummary, Refined, Sums, summarise};
use crate::design::{BankBounds, Design};
use crate::eval::{Evaluator, Pair};
use crate::fleet::cases::{self, catalogue};
use crate::fleet::designs::FleetDesigns;
use crate::fleet::engine::Outcome;
use crate::fleet::survey::VehicleSurvey;
use crate::fleet::{Fleet, FleetError};
use crate::optim::together::{self, Job, SharedProblem};
use crate::optim::{MultiCaseProblem, Objective, Outcome as RunOutcome, Space, ga, sa};
use crate::sim::Case;

/// Settings of the refinement.
#[derive(Debug, Clone)]
pub struct RefineConfig {
    pub ga: ga::GaConfig,
    pub sa: sa::SaConfig,
}

impl Default for RefineConfig {
    fn default() -> Self {
        RefineConfig {
            ga: ga::GaConfig::default()
                .with_population(48)
                .with_max_generations(40),
            sa: sa::SaConfig::default()
                .with_chains(48)
                .with_max_iterations(100)
                .with_stall_iterations(30),
        }
    }
}

/// Refines vehicle `v`'s optimum under `objective` (whose grid best has mean cost
/// `grid_cost`: J, or −NPV).
#[allow(clippy::too_many_arguments)]
pub fn refine(
    fleet: &Fleet,
    designs: &FleetDesigns,
    survey: &VehicleSurvey,
    v: usize,
    share: f64,
    objective: Objective,
    grid_cost: f64,
    cfg: &RefineConfig,
    evaluator: &mut dyn Evaluator,
) -> Result<Option<Refined>, FleetError> {
    let fv = &fleet.vehicles[v];
    let peak = designs.vehicles[v].peak_service_w;
    let cat = catalogue();
    let space = Space {
        banks: designs
            .grid
            .blocks
            .iter()
            .filter(|b| cat.bank[b.bank].min_banks(peak) <= b.n_max)
            .map(|b| (b.bank, BankBounds::new(cat, b.bank, peak, b.n_max)))
            .collect(),
    };
    if space.banks.is_empty() || survey.days == 0 {
        return Ok(None);
    }
    let mut all: Vec<Case> = Vec::new();
    for day in fleet.vehicle_days(v) {
        let d = cases::prepare(fleet, day?);
        for g in 0..fv.generators.len() {
            all.push(cases::case(fleet, &d, g)?);
        }
    }
    let refs: Vec<&Case> = all.iter().collect();
    let weights = vec![1.0 / survey.days as f64; refs.len()];
    let gens = fv.generator_ids.clone();
    let (ga_cfg, sa_cfg) = (cfg.ga.clone(), cfg.sa.clone());
    let (space_ga, gens_ga) = (&space, &gens);
    let jobs: Vec<Job<'_, RunOutcome>> = vec![
        Box::new(move |p: &mut SharedProblem| {
            ga::run_with_generators(space_ga, gens_ga, &ga_cfg, p)
        }),
        Box::new(move |p: &mut SharedProblem| {
            sa::run_with_generators(space_ga, gens_ga, &sa_cfg, p)
        }),
    ];
    let mut problem = MultiCaseProblem {
        cases: &refs,
        weights,
        min_feasible_share: share,
        evaluator,
        // The fleet judges designs by the objective's mean cost (fleet::analysis::vehicle).
        objective,
    };
    let (outcomes, rounds) = together::run_together_on(&mut problem, jobs);
    let mut best = Vec::new();
    for o in outcomes {
        best.push(o?.best);
    }
    let judged = judge(
        fleet,
        v,
        survey,
        share,
        objective,
        &refs,
        &best,
        problem.evaluator,
    )?;
    let gap = |d: &DesignSummary| (d.rank_cost() - grid_cost) / grid_cost.abs();
    Ok(Some(Refined {
        ga_gap: gap(&judged[0]),
        sa_gap: gap(&judged[1]),
        ga: judged[0].clone(),
        sa: judged[1].clone(),
        evaluations: rounds.designs,
        calls: rounds.calls,
    }))
}

/// Each of `designs` judged over every day of its generator, as the grid pass judges.
#[allow(clippy::too_many_arguments)]
fn judge(
    fleet: &Fleet,
    v: usize,
    survey: &VehicleSurvey,
    share: f64,
    objective: Objective,
    cases: &[&Case],
    designs: &[Design],
    evaluator: &mut dyn Evaluator,
) -> Result<Vec<DesignSummary>, FleetError> {
    let fv = &fleet.vehicles[v];
    let mut pairs = Vec::new();
    for (j, d) in designs.iter().enumerate() {
        for (c, case) in cases.iter().enumerate() {
            if case.generator_id == d.generator {
                pairs.push((
                    j,
                    Pair {
                        case: c as u32,
                        design: *d,
                    },
                ));
            }
        }
    }
    let only: Vec<Pair> = pairs.iter().map(|(_, p)| *p).collect();
    let evals = evaluator.evaluate_multi(cases, &only)?;
    let mut sums = vec![Sums::default(); designs.len()];
    for ((j, _), e) in pairs.iter().zip(&evals) {
        sums[*j].add(&Outcome::of(e));
    }
    let econ = fleet.economics.for_fuel(fv.fuel);
    let cat = catalogue();
    Ok(designs
        .iter()
        .zip(&sums)
        .map(|(d, s)| {
            let option = fv
                .generator_ids
                .iter()
                .position(|g| *g == d.generator)
                .unwrap_or(0);
            summarise(
                objective,
                s,
                survey,
                &econ,
                share,
                *d,
                u64::MAX,
                &cat.bank[d.bank].name,
                &fv.generators[option].name,
            )
        })
        .collect())
}
