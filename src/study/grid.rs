//! The case study's stage 1: every design of the grid (banks × count × thresholds) on a day
//! ([`exhaustive_grid`]), each design's score kept by a sweep sink ([`Scores`], with the design
//! that breaks even at the lowest fuel price), and the per-bank optima over bank counts
//! ([`per_bank`]) that are the ground truth GA and SA are measured against.

use super::{BankGrid, Cell, CountBest, StudyConfig, StudyError, break_even_fuel_price};
use crate::design::{BankBounds, Design};
use crate::eval::Evaluator;
use crate::optim::{Objective, Score};
use crate::progress::Progress;
use crate::sim::{self, Case, Evaluation};
use crate::sweep::run::{Sink, SweepConfig};
use crate::sweep::{Grid, GridRequest, SweepError};

/// Records the score (J and feasibility) of every design of a sweep, and the design that
/// breaks even at the lowest fuel price.
pub(super) struct Scores {
    pub(super) all: Vec<Score>,
    pub(super) objective: Objective,
    pub(super) economics: crate::econ::Economics,
    /// `(break-even fuel price, design index)`.
    pub(super) cheapest: Option<(f64, u64)>,
}

impl Sink for Scores {
    fn chunk(
        &mut self,
        first: u64,
        _designs: &[Design],
        evals: &[Vec<Evaluation>],
    ) -> Result<(), SweepError> {
        for (i, e) in evals[0].iter().enumerate() {
            self.all[first as usize + i] = self.objective.score(e);
            if let Some(p) = break_even_fuel_price(e, &self.economics)
                && self.cheapest.is_none_or(|(q, _)| p < q)
            {
                self.cheapest = Some((p, first + i as u64));
            }
        }
        Ok(())
    }
}

pub(super) fn units(x: f64, step: f64) -> i64 {
    (x / step).round() as i64
}

/// Stage 1: every design of the grid (banks × count × thresholds) on the case: each design's
/// score, and the design that breaks even at the lowest fuel price.
pub(super) fn exhaustive_grid(
    cfg: &StudyConfig,
    case: &Case,
    evaluator: &mut dyn Evaluator,
    progress: &mut dyn Progress,
) -> Result<(Grid, Scores), StudyError> {
    let request = GridRequest {
        banks: cfg.banks.clone(),
        soc_step: cfg.soc_step,
        battery_budget_money: cfg.battery_budget,
        ..GridRequest::default()
    };
    let p = &case.params;
    let grid = request.grid(&p.banks, p.economics.battery_tax, case.peak_service_w)?;
    progress.stage(
        &format!(
            "{}: exhaustive grid of {} designs",
            case.cycle.name, grid.total
        ),
        Some(grid.total),
    );
    let mut scores = Scores {
        all: vec![Score::feasible(f64::NAN); grid.total as usize],
        objective: cfg.objective,
        economics: p.economics.clone(),
        cheapest: None,
    };
    crate::sweep::run::run(
        &grid,
        0..grid.total,
        std::slice::from_ref(case),
        evaluator,
        &SweepConfig {
            chunk: cfg.chunk,
            stop_after_chunks: None,
        },
        &mut scores,
        progress,
    )?;
    Ok((grid, scores))
}

/// Stage 2: per bank, the best design (re-evaluated on the reference, with its SOC trace),
/// the best J at each bank count, and the J landscape at the best count.
pub(super) fn per_bank(case: &Case, grid: &Grid, scores: &[Score], step: f64) -> Vec<BankGrid> {
    let cat = &case.params.banks;
    let mut banks = Vec::new();
    for b in &grid.blocks {
        let range = b.first..b.first + b.len();
        let designs = grid.designs(range.clone());
        let sc = &scores[range.start as usize..range.end as usize];
        let bi = (0..sc.len())
            .reduce(|best, i| {
                if sc[i].better_than(&sc[best]) {
                    i
                } else {
                    best
                }
            })
            .unwrap_or(0);
        let best_design = designs[bi];
        let mut by_count: Vec<CountBest> = Vec::new();
        for (d, s) in designs.iter().zip(sc) {
            match by_count.last_mut() {
                Some(c) if c.banks == d.banks => {
                    let here = Score {
                        cost: c.objective,
                        feasible: c.feasible,
                    };
                    if s.better_than(&here) {
                        c.objective = s.cost;
                        c.feasible = s.feasible;
                    }
                }
                _ => by_count.push(CountBest {
                    banks: d.banks,
                    objective: s.cost,
                    feasible: s.feasible,
                }),
            }
        }
        let lows: Vec<f64> = (b.k_low_min..=b.k_low_max)
            .map(|k| k as f64 * step)
            .collect();
        let highs: Vec<f64> = ((b.k_low_min + b.gap_units)..=b.k_high_max)
            .map(|k| k as f64 * step)
            .collect();
        let mut z = vec![vec![Cell::Impossible; lows.len()]; highs.len()];
        for (d, s) in designs.iter().zip(sc) {
            if d.banks == best_design.banks {
                let i = (units(d.soc_low, step) - b.k_low_min) as usize;
                let jj = (units(d.soc_high, step) - b.k_low_min - b.gap_units) as usize;
                if i < lows.len() && jj < highs.len() {
                    z[jj][i] = if s.feasible {
                        Cell::Feasible(s.cost)
                    } else {
                        Cell::Infeasible
                    };
                }
            }
        }
        let model = case.design_model(&best_design);
        let mut rows = Vec::new();
        let day = sim::raps::simulate(case, &model, &mut rows);
        let best = sim::finish(case, &best_design, &model, &day);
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
    banks
}
