//! The thesis case study (chapter 4) as a headless job: for each composite day, the
//! exhaustive grid optimum per bank (ground truth), GA and SA optima per bank and over all
//! banks, their gaps to the grid and the evaluations they used, and the data behind the
//! report's tables and plots, the energy ledgers of each day's optimum ([`energy`]), the
//! break-even fuel price of a design ([`break_even_fuel_price`]) and, where the thesis covers
//! the day, what the conclusion depends on ([`depends`], re-optimised by [`search`]) and the
//! thesis-like preset beside the default ([`thesis_like`]); [`crate::report::case_study`]
//! writes the report.
//!
//! The exhaustive grid of stage 1 is `grid.rs`.
//!
//! Main types: [`StudyConfig`] (what to run), [`Study`] / [`CycleStudy`] (what came out).

pub mod delay;
pub mod depends;
pub mod energy;
mod grid;
pub mod search;
pub mod thesis;
pub mod thesis_like;

use crate::design::BankBounds;
use crate::error::InputError;
use crate::eval::{EvalError, Evaluator};
use crate::optim::together;
use crate::optim::{Objective, Outcome, Space, ga, sa};
use crate::params::Params;
use crate::progress::Progress;
use crate::sim::{self, Case, Evaluation};
use crate::sweep::SweepError;
use grid::{Scores, exhaustive_grid, per_bank};
use serde::Serialize;
use std::time::Instant;

/// What the study runs.
#[derive(Debug, Clone, Serialize)]
pub struct StudyConfig {
    /// Drive cycles (default: industry_partner, general).
    pub cycles: Vec<String>,
    /// Banks (default: the whole catalogue).
    pub banks: Vec<String>,
    /// Threshold step of the exhaustive grid (default 0.02; the full grid is 0.01).
    pub soc_step: f64,
    /// Battery budget that sets each bank's largest count, $ (default 5000).
    #[serde(rename = "battery_budget_money")]
    pub battery_budget: f64,
    #[serde(skip)]
    pub ga: ga::GaConfig,
    #[serde(skip)]
    pub sa: sa::SaConfig,
    /// Designs per evaluator call in the sweep.
    pub chunk: usize,
    /// Run [`depends`] (and the thesis-like optimum) on the days the thesis covers.
    pub depends: bool,
    /// How [`depends`] re-optimises ([`search`]).
    pub search: search::SearchConfig,
    /// Idle shutdown delays searched with the design ([`delay`]), s; empty: none (the
    /// vehicle's own delay only).
    pub shutdown_delays_s: Vec<f64>,
    /// What the grid, GA and SA optimise: J (the thesis', the default) or the NPV
    /// (maximised). [`depends`] and the thesis comparison stay on J.
    pub objective: Objective,
}

impl Default for StudyConfig {
    fn default() -> Self {
        StudyConfig {
            cycles: vec!["industry_partner".into(), "general".into()],
            banks: Vec::new(),
            soc_step: 0.02,
            battery_budget: 5000.0,
            ga: ga::GaConfig::default()
                .with_population(64)
                .with_max_generations(60),
            sa: sa::SaConfig::default()
                .with_chains(64)
                .with_max_iterations(150)
                .with_stall_iterations(40),
            chunk: 16384,
            depends: true,
            search: search::SearchConfig::default(),
            shutdown_delays_s: delay::CANDIDATE_DELAYS_S.to_vec(),
            objective: Objective::J,
        }
    }
}

/// One optimiser's result for one bank (or all banks).
#[derive(Debug, Clone, Serialize)]
pub struct OptResult {
    pub outcome: Outcome,
    /// The best design re-evaluated on the float64 reference.
    pub best: Evaluation,
    /// `(J − J_grid)/|J_grid|` against the exhaustive optimum of the same bank(s) (with
    /// `--objective npv`, the same of −NPV).
    pub gap: f64,
    /// Wall time of the day's optimiser runs, s (they run together, see
    /// [`crate::optim::together`]).
    pub seconds: f64,
}

/// The best over the thresholds at one bank count.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CountBest {
    pub banks: u32,
    /// J of the best design at this count, $ (with the penalty when infeasible).
    pub objective: f64,
    /// Whether any design at this count is feasible.
    pub feasible: bool,
}

/// One point of a threshold landscape.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum Cell {
    /// Not a design: SOC_high < SOC_low + gap (§12).
    Impossible,
    /// A design that fails a constraint (§11).
    Infeasible,
    /// A feasible design and its J, $.
    Feasible(f64),
}

/// Exhaustive results of one bank on one cycle.
#[derive(Debug, Clone, Serialize)]
pub struct BankGrid {
    pub bank: usize,
    pub bounds: BankBounds,
    /// Designs of this bank in the grid.
    pub designs: u64,
    /// The best design (reference evaluation).
    pub best: Evaluation,
    /// The best design over the thresholds at each bank count.
    pub by_count: Vec<CountBest>,
    /// Landscape at the best bank count: SOC_low values, SOC_high values, `cell[j][i]`.
    pub landscape_low: Vec<f64>,
    pub landscape_high: Vec<f64>,
    pub landscape: Vec<Vec<Cell>>,
    /// SOC over the day of the best design: `(t_s, soc)` every 10 s.
    pub soc_trace: Vec<(f64, f64)>,
}

/// Everything about one drive cycle.
#[derive(Debug, Clone, Serialize)]
pub struct CycleStudy {
    pub cycle: String,
    pub duration_s: f64,
    pub distance_km: f64,
    pub conventional_fuel_l: f64,
    pub grid_designs: u64,
    pub grid_seconds: f64,
    pub banks: Vec<BankGrid>,
    /// Index into `banks` of the overall optimum.
    pub best_bank: usize,
    /// Per bank, GA and SA (same order as `banks`).
    pub ga: Vec<OptResult>,
    pub sa: Vec<OptResult>,
    /// Over all banks at once.
    pub ga_all: OptResult,
    pub sa_all: OptResult,
    /// Speed (km/h) and service load (W) per second, for the day plot.
    pub speed_kmh: Vec<f64>,
    pub load_w: Vec<f64>,
    /// The feasible grid design that breaks even at the lowest fuel price, if any saves fuel.
    pub cheapest_break_even: Option<BreakEven>,
    /// Both vans' energy ledgers, the RAPS van with the day's optimum.
    pub ledger: energy::DayLedger,
    /// What the conclusion depends on (only where the thesis covers the day and
    /// [`StudyConfig::depends`]).
    pub depends: Option<depends::Depends>,
    /// Table 4-7's fuels with the default and the thesis-like parameters (only where the
    /// thesis covers the day).
    pub thesis_like: Option<thesis_like::ThesisLikeDay>,
    /// The best design at each candidate shutdown delay and the delay to set (unless
    /// [`StudyConfig::shutdown_delays_s`] is empty).
    pub shutdown_delay: Option<delay::DelayChoice>,
}

/// A design and the fuel price at which its total saving over the horizon is zero.
#[derive(Debug, Clone, Serialize)]
pub struct BreakEven {
    /// The design, re-evaluated on the float64 reference.
    pub design: Evaluation,
    /// [`break_even_fuel_price`] of the design, $/L.
    pub fuel_price_money_per_l: f64,
}

/// The fuel price at which a feasible design's total saving over the horizon is zero, $/L:
/// [`crate::econ::Economics::break_even_fuel_price`] of its fuel against the conventional
/// van's (its separate unit's litres apart) and its total added cost (feasibility does not
/// depend on prices). Above it the design pays for itself within the horizon. `None` when
/// the design is infeasible or more fuel does not make it pay.
pub fn break_even_fuel_price(e: &Evaluation, econ: &crate::econ::Economics) -> Option<f64> {
    if !e.feasible {
        return None;
    }
    econ.break_even_fuel_price(
        e.costs.total_added,
        e.conventional_fuel_l_per_day,
        e.conventional_unit_fuel_l_per_day,
        e.fuel_l_per_day,
    )
}

/// The whole study.
#[derive(Debug, Clone, Serialize)]
pub struct Study {
    pub config: StudyConfig,
    pub params: Params,
    pub bank_names: Vec<String>,
    pub backend: String,
    /// Name of the service load (e.g. `reefer_1100w`).
    pub service: String,
    pub cycles: Vec<CycleStudy>,
    /// The thesis-like preset against the default (when the thesis covers any day).
    pub thesis_like: Option<thesis_like::ThesisLikeSet>,
    pub seconds: f64,
}

/// Why the study could not run.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    #[error(transparent)]
    Input(#[from] InputError),
    #[error(transparent)]
    Eval(#[from] EvalError),
    #[error(transparent)]
    Sweep(#[from] SweepError),
    #[error("{0}")]
    Config(String),
}

/// Runs the study, one drive cycle after another. `progress` hears of every stage.
pub fn run(
    cfg: &StudyConfig,
    params: &Params,
    service: &crate::cycle::ServiceLoad,
    evaluator: &mut dyn Evaluator,
    progress: &mut dyn Progress,
) -> Result<Study, StudyError> {
    cfg.ga
        .validate()
        .map_err(|e| StudyError::Config(format!("GA settings: {e}")))?;
    cfg.sa
        .validate()
        .map_err(|e| StudyError::Config(format!("SA settings: {e}")))?;
    delay::check(&cfg.shutdown_delays_s, "shutdown delays")?;
    let started = Instant::now();
    let mut cycles = Vec::new();
    let mut tl: Option<Params> = None;
    for cycle_name in &cfg.cycles {
        let cycle = crate::cycle::load(cycle_name)?;
        let case = Case::new(params.clone(), cycle, service.clone())?;
        let mut c = cycle_study(cfg, &case, evaluator, progress)?;
        let names: Vec<&str> = c
            .banks
            .iter()
            .map(|b| params.banks.bank[b.bank].name.as_str())
            .collect();
        if thesis::covers(&c.cycle, &names, params, &service.name).is_none() {
            let tl = match &mut tl {
                Some(p) => p,
                none => none.insert(depends::thesis_like_params()?),
            };
            c.thesis_like = thesis_like::ThesisLikeDay::new(&case, tl)?;
            if cfg.depends {
                let base = depends::Baseline {
                    case: &case,
                    best: &c.banks[c.best_bank].best,
                    bank_bests: c.banks.iter().map(|b| b.best.design).collect(),
                    grid_designs: c.grid_designs,
                };
                c.depends = Some(depends::run(cfg, &base, tl, evaluator, progress)?);
            }
        }
        cycles.push(c);
    }
    let thesis_like = tl
        .map(|tl| thesis_like::ThesisLikeSet::new(params, &tl, service.max_power_w()))
        .transpose()?;
    Ok(Study {
        config: cfg.clone(),
        params: params.clone(),
        bank_names: params.banks.bank.iter().map(|b| b.name.clone()).collect(),
        backend: evaluator.describe(),
        service: service.name.clone(),
        cycles,
        thesis_like,
        seconds: started.elapsed().as_secs_f64(),
    })
}

/// One drive cycle: the four stages in order.
fn cycle_study(
    cfg: &StudyConfig,
    case: &Case,
    evaluator: &mut dyn Evaluator,
    progress: &mut dyn Progress,
) -> Result<CycleStudy, StudyError> {
    let t = Instant::now();
    let (
        grid,
        Scores {
            all: scores,
            cheapest,
            ..
        },
    ) = exhaustive_grid(cfg, case, evaluator, progress)?;
    let grid_seconds = t.elapsed().as_secs_f64();
    let banks = per_bank(case, &grid, &scores, cfg.soc_step);
    let best_bank = (0..banks.len())
        .min_by(|&a, &b| {
            let score = |i: usize| cfg.objective.score(&banks[i].best);
            score(a).rank(&score(b))
        })
        .unwrap_or(0);
    let opt = optimisers(cfg, case, evaluator, &banks, best_bank, progress)?;
    let (speed_kmh, load_w) = day_profile(case);
    let cheapest_break_even = cheapest.and_then(|(_, i)| {
        let design = sim::evaluate(case, &grid.designs(i..i + 1)[0]);
        let p = break_even_fuel_price(&design, &case.params.economics)?;
        Some(BreakEven {
            design,
            fuel_price_money_per_l: p,
        })
    });
    let ledger = energy::DayLedger::new(case, &banks[best_bank].best);
    let shutdown_delay = if cfg.shutdown_delays_s.is_empty() {
        None
    } else {
        progress.stage(
            &format!(
                "{}: the design at {} shutdown delays",
                case.cycle.name,
                cfg.shutdown_delays_s.len()
            ),
            None,
        );
        let base = delay::Base {
            case,
            grid: &grid,
            best: &banks[best_bank].best,
            bank_bests: banks.iter().map(|b| b.best.design).collect(),
        };
        let d = delay::run(
            &base,
            &cfg.shutdown_delays_s,
            &cfg.search,
            cfg.objective,
            cfg.chunk,
            evaluator,
        )?;
        progress.note(&format!(
            "{}: shutdown delays: {} designs in {:.1} s, best {} s",
            case.cycle.name,
            d.designs,
            d.seconds,
            d.chosen().delay_s
        ));
        Some(d)
    };
    Ok(CycleStudy {
        cycle: case.cycle.name.clone(),
        duration_s: case.cycle.duration_s(),
        distance_km: case.cycle.distance_km(),
        conventional_fuel_l: case.conventional.fuel_l,
        grid_designs: grid.total,
        grid_seconds,
        banks,
        best_bank,
        ga: opt.ga,
        sa: opt.sa,
        ga_all: opt.ga_all,
        sa_all: opt.sa_all,
        speed_kmh,
        load_w,
        cheapest_break_even,
        ledger,
        depends: None,
        thesis_like: None,
        shutdown_delay,
    })
}

/// Stage 3's results: GA and SA per bank (in the order of the banks) and over all banks.
struct Optimised {
    ga: Vec<OptResult>,
    sa: Vec<OptResult>,
    ga_all: OptResult,
    sa_all: OptResult,
}

/// Stage 3: GA and SA on each bank and over all banks, all runs together (one evaluator call
/// per round, [`together`]), each compared with the grid optimum of the same bank(s).
fn optimisers(
    cfg: &StudyConfig,
    case: &Case,
    evaluator: &mut dyn Evaluator,
    banks: &[BankGrid],
    best_bank: usize,
    progress: &mut dyn Progress,
) -> Result<Optimised, StudyError> {
    let space = Space {
        banks: banks.iter().map(|b| (b.bank, b.bounds)).collect(),
    };
    let subs: Vec<Space> = banks
        .iter()
        .map(|b| Space {
            banks: vec![(b.bank, b.bounds)],
        })
        .collect();
    let jobs = together::ga_and_sa(subs.iter().chain(std::iter::once(&space)), &cfg.ga, &cfg.sa);
    progress.stage(
        &format!(
            "{}: GA and SA on {} banks and over all banks ({} runs together)",
            case.cycle.name,
            banks.len(),
            jobs.len()
        ),
        None,
    );
    let t = Instant::now();
    let (outcomes, rounds) = together::run_together_for(case, evaluator, cfg.objective, jobs);
    let seconds = t.elapsed().as_secs_f64();
    progress.note(&format!(
        "{}: optimisers done: {} designs in {} evaluator calls, {:.1} s",
        case.cycle.name, rounds.designs, rounds.calls, seconds
    ));
    let mut outcomes = outcomes.into_iter();
    let mut next = |j_grid: f64| -> Result<OptResult, StudyError> {
        let o = outcomes.next().expect("one outcome per job")?;
        Ok(opt_result(case, cfg.objective, o, j_grid, seconds))
    };
    let mut ga = Vec::new();
    let mut sa = Vec::new();
    for b in banks {
        ga.push(next(cfg.objective.cost(&b.best))?);
        sa.push(next(cfg.objective.cost(&b.best))?);
    }
    let j_best = cfg.objective.cost(&banks[best_bank].best);
    let ga_all = next(j_best)?;
    let sa_all = next(j_best)?;
    Ok(Optimised {
        ga,
        sa,
        ga_all,
        sa_all,
    })
}

/// Stage 4: speed (km/h) per sample and service load (W) per second, for the day plot.
fn day_profile(case: &Case) -> (Vec<f64>, Vec<f64>) {
    let load_w = case
        .steps
        .iter()
        .map(|s| s.p_aux_w)
        .chain(std::iter::once(
            case.service.power_at(case.cycle.duration_s()),
        ))
        .collect();
    let speed = case.cycle.speed_mps.iter().map(|v| v * 3.6).collect();
    (speed, load_w)
}

/// An optimiser's outcome with its best design re-evaluated on the reference and its gap
/// to the grid optimum `j_grid` (the objective's cost of it).
fn opt_result(
    case: &Case,
    objective: Objective,
    outcome: Outcome,
    j_grid: f64,
    seconds: f64,
) -> OptResult {
    let best = sim::evaluate(case, &outcome.best);
    OptResult {
        gap: (objective.cost(&best) - j_grid) / j_grid.abs(),
        outcome,
        best,
        seconds,
    }
}

/// Every per-bank optimiser gap of a study: `(cycle, bank name, method, gap)`.
pub fn gaps(s: &Study) -> Vec<(String, String, &'static str, f64)> {
    let mut v = Vec::new();
    for c in &s.cycles {
        for (b, (g, a)) in c.banks.iter().zip(c.ga.iter().zip(&c.sa)) {
            let name = s.bank_names[b.bank].clone();
            v.push((c.cycle.clone(), name.clone(), "GA", g.gap));
            v.push((c.cycle.clone(), name, "SA", a.gap));
        }
    }
    v
}
