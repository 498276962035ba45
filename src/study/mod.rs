//! The thesis case study (chapter 4) as a headless job: for each composite day, the
//! exhaustive grid optimum per bank (ground truth), GA and SA optima per bank and over all
//! banks, their gaps to the grid and the evaluations they used, and the data behind the
//! report's tables and plots ([`crate::report::case_study`] writes them).
//!
//! Main types: [`StudyConfig`] (what to run), [`Study`] / [`CycleStudy`] (what came out).

pub mod thesis;

use crate::design::{BankBounds, Design};
use crate::eval::Evaluator;
use crate::optim::together;
use crate::optim::{Outcome, Space, ga, sa};
use crate::params::Params;
use crate::sim::{self, Case, Evaluation};
use crate::sweep::run::{Sink, SweepConfig};
use crate::sweep::{Grid, GridSpec, default_max_banks};
use anyhow::Result;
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
    pub battery_budget: f64,
    #[serde(skip)]
    pub ga: ga::GaConfig,
    #[serde(skip)]
    pub sa: sa::SaConfig,
    /// Designs per evaluator call in the sweep.
    pub chunk: usize,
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
        }
    }
}

/// One optimiser's result for one bank (or all banks).
#[derive(Debug, Clone, Serialize)]
pub struct OptResult {
    pub outcome: Outcome,
    /// The best design re-evaluated on the float64 reference.
    pub best: Evaluation,
    /// `(J − J_grid)/J_grid` against the exhaustive optimum of the same bank(s).
    pub gap: f64,
    /// Wall time of the day's optimiser runs, s (they run together, see
    /// [`crate::optim::together`]).
    pub seconds: f64,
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
    /// Best J over the thresholds at each bank count `(n, J)` (infeasible counts included as ≥ 1e9).
    pub by_count: Vec<(u32, f64)>,
    /// Landscape at the best bank count: SOC_low values, SOC_high values, `J[j][i]`.
    pub landscape_low: Vec<f64>,
    pub landscape_high: Vec<f64>,
    pub landscape: Vec<Vec<Option<f64>>>,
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
}

/// The whole study.
#[derive(Debug, Clone, Serialize)]
pub struct Study {
    pub config: StudyConfig,
    pub params: Params,
    pub bank_names: Vec<String>,
    pub backend: String,
    pub cycles: Vec<CycleStudy>,
    pub seconds: f64,
}

/// Records J of every design of a sweep (and the index of each bank's best).
struct Landscape {
    j: Vec<f64>,
}

impl Sink for Landscape {
    fn chunk(&mut self, first: u64, _designs: &[Design], evals: &[Vec<Evaluation>]) -> Result<()> {
        for (i, e) in evals[0].iter().enumerate() {
            self.j[first as usize + i] = e.costs.objective;
        }
        Ok(())
    }
}

fn units(x: f64, step: f64) -> i64 {
    (x / step).round() as i64
}

/// Runs the study. `progress` receives a line per stage.
pub fn run(
    cfg: &StudyConfig,
    params: &Params,
    service: &crate::cycle::ServiceLoad,
    evaluator: &mut dyn Evaluator,
    progress: &mut dyn FnMut(&str),
) -> Result<Study> {
    cfg.ga
        .validate()
        .map_err(|e| anyhow::anyhow!("GA settings: {e}"))?;
    cfg.sa
        .validate()
        .map_err(|e| anyhow::anyhow!("SA settings: {e}"))?;
    let started = Instant::now();
    let cat = &params.banks;
    let bank_names: Vec<String> = if cfg.banks.is_empty() {
        cat.bank.iter().map(|b| b.name.clone()).collect()
    } else {
        cfg.banks.clone()
    };
    let mut cycles = Vec::new();
    for cycle_name in &cfg.cycles {
        let cycle = crate::cycle::load(cycle_name)?;
        let case = Case::new(params.clone(), cycle, service.clone())?;
        let mut counts = Vec::new();
        for n in &bank_names {
            let b = &cat.bank[cat.index_of(n)?];
            let n_min = b.min_banks(case.peak_service_w);
            counts.push((
                n_min,
                default_max_banks(
                    b.price_usd,
                    params.economics.battery_tax,
                    cfg.battery_budget,
                    n_min,
                ),
            ));
        }
        let grid = Grid::new(
            GridSpec {
                banks: bank_names.clone(),
                soc_step: cfg.soc_step,
                soc_low_min: 0.0,
                soc_low_max: 0.95,
                soc_high_max: 1.0,
                bank_counts: counts,
            },
            cat,
        )?;
        progress(&format!(
            "{}: exhaustive grid of {} designs",
            case.cycle.name, grid.total
        ));
        let t = Instant::now();
        let mut land = Landscape {
            j: vec![f64::NAN; grid.total as usize],
        };
        let pb = crate::cli::sweep::progress_bar(grid.total, "designs");
        crate::sweep::run::run(
            &grid,
            0..grid.total,
            std::slice::from_ref(&case),
            evaluator,
            &SweepConfig {
                chunk: cfg.chunk,
                stop_after_chunks: None,
            },
            &mut land,
            Some(&pb),
        )?;
        pb.finish_and_clear();
        let grid_seconds = t.elapsed().as_secs_f64();

        // Per bank: best design, J by bank count, landscape at the best count.
        let step = cfg.soc_step;
        let mut banks = Vec::new();
        for b in &grid.blocks {
            let range = b.first..b.first + b.len();
            let designs = grid.designs(range.clone());
            let js = &land.j[range.start as usize..range.end as usize];
            let (bi, _) = js
                .iter()
                .enumerate()
                .fold(
                    (0, f64::INFINITY),
                    |acc, (i, &j)| if j < acc.1 { (i, j) } else { acc },
                );
            let best_design = designs[bi];
            let mut by_count: Vec<(u32, f64)> = Vec::new();
            for (d, &j) in designs.iter().zip(js) {
                match by_count.last_mut() {
                    Some((n, best)) if *n == d.banks => *best = best.min(j),
                    _ => by_count.push((d.banks, j)),
                }
            }
            let lows: Vec<f64> = (b.k_low_min..=b.k_low_max)
                .map(|k| k as f64 * step)
                .collect();
            let highs: Vec<f64> = ((b.k_low_min + b.gap_units)..=b.k_high_max)
                .map(|k| k as f64 * step)
                .collect();
            let mut z = vec![vec![None; lows.len()]; highs.len()];
            for (d, &j) in designs.iter().zip(js) {
                if d.banks == best_design.banks {
                    let i = (units(d.soc_low, step) - b.k_low_min) as usize;
                    let jj = (units(d.soc_high, step) - b.k_low_min - b.gap_units) as usize;
                    if i < lows.len() && jj < highs.len() {
                        z[jj][i] = Some(j);
                    }
                }
            }
            let model = case.design_model(&best_design);
            let mut rows = Vec::new();
            let day = sim::raps::simulate(&case, &model, &mut rows);
            let best = sim::finish(&case, &best_design, &model, &day);
            let soc_trace = std::iter::once((0.0, case.params.vehicle.control.soc_initial))
                .chain(
                    rows.iter()
                        .filter(|r| r.k % 10 == 0)
                        .map(|r| (r.t_s + case.dt_s, r.soc)),
                )
                .collect();
            banks.push(BankGrid {
                bank: b.bank,
                bounds: BankBounds::new(cat, b.bank, case.peak_service_w, b.n_max),
                designs: b.len(),
                best,
                by_count,
                landscape_low: lows,
                landscape_high: highs,
                landscape: z,
                soc_trace,
            });
        }
        let best_bank = (0..banks.len())
            .min_by(|&a, &b| {
                banks[a]
                    .best
                    .costs
                    .objective
                    .total_cmp(&banks[b].best.costs.objective)
            })
            .unwrap_or(0);

        // Optimisers per bank and over all banks.
        let space = Space {
            banks: banks.iter().map(|b| (b.bank, b.bounds)).collect(),
        };
        // All 2 × (banks + 1) runs go together: one evaluator call per round.
        let subs: Vec<Space> = banks
            .iter()
            .map(|b| space.only(b.bank).expect("bank in space"))
            .collect();
        let jobs =
            together::ga_and_sa(subs.iter().chain(std::iter::once(&space)), &cfg.ga, &cfg.sa);
        progress(&format!(
            "{}: GA and SA on {} banks and over all banks ({} runs together)",
            case.cycle.name,
            banks.len(),
            jobs.len()
        ));
        let t = Instant::now();
        let (outcomes, rounds) = together::run_together(&case, evaluator, jobs);
        let seconds = t.elapsed().as_secs_f64();
        progress(&format!(
            "{}: optimisers done: {} designs in {} evaluator calls, {:.1} s",
            case.cycle.name, rounds.designs, rounds.calls, seconds
        ));
        let mut outcomes = outcomes.into_iter();
        let mut next = |j_grid: f64| -> Result<OptResult> {
            let o = outcomes.next().expect("one outcome per job")?;
            Ok(opt_result(&case, o, j_grid, seconds))
        };
        let mut ga_res = Vec::new();
        let mut sa_res = Vec::new();
        for b in &banks {
            ga_res.push(next(b.best.costs.objective)?);
            sa_res.push(next(b.best.costs.objective)?);
        }
        let j_best = banks[best_bank].best.costs.objective;
        let ga_all = next(j_best)?;
        let sa_all = next(j_best)?;

        let load_w: Vec<f64> = case
            .steps
            .iter()
            .map(|s| s.p_aux_w)
            .chain(std::iter::once(
                case.service.power_at(case.cycle.duration_s()),
            ))
            .collect();
        cycles.push(CycleStudy {
            cycle: case.cycle.name.clone(),
            duration_s: case.cycle.duration_s(),
            distance_km: case.cycle.distance_km(),
            conventional_fuel_l: case.conventional.fuel_l,
            grid_designs: grid.total,
            grid_seconds,
            banks,
            best_bank,
            ga: ga_res,
            sa: sa_res,
            ga_all,
            sa_all,
            speed_kmh: case.cycle.speed_mps.iter().map(|v| v * 3.6).collect(),
            load_w,
        });
    }
    Ok(Study {
        config: cfg.clone(),
        params: params.clone(),
        bank_names: cat.bank.iter().map(|b| b.name.clone()).collect(),
        backend: evaluator.describe(),
        cycles,
        seconds: started.elapsed().as_secs_f64(),
    })
}

/// An optimiser's outcome with its best design re-evaluated on the reference and its gap
/// to the grid optimum `j_grid`.
fn opt_result(case: &Case, outcome: Outcome, j_grid: f64, seconds: f64) -> OptResult {
    let best = sim::evaluate(case, &outcome.best);
    OptResult {
        gap: (best.costs.objective - j_grid) / j_grid,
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
