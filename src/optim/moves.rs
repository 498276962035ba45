//! What the genetic algorithm and simulated annealing share: the genes of a design
//! ([`Genes`]: the space and the generator options), the moves (bank switch, count step,
//! Gaussian draws, uniform random designs) and the bookkeeping of a run ([`Tracker`]:
//! evaluations, the best design, the history).

use super::{Outcome, Problem, Progress, Score, Space};
use crate::design::{BankBounds, Design, MIN_THRESHOLD_GAP};
use crate::eval::EvalError;
use rand::Rng;

/// The search space and the generator options (the gene exists with two or more).
#[derive(Clone, Copy)]
pub(crate) struct Genes<'a> {
    pub space: &'a Space,
    pub generators: &'a [u32],
}

impl Genes<'_> {
    /// Whether the generator is a gene.
    pub(crate) fn has_generator_gene(&self) -> bool {
        self.generators.len() > 1
    }

    /// Moves a design into the space and onto one of the generator options.
    pub(crate) fn repair(&self, d: &mut Design) {
        self.space.repair(d);
        if let Some(&first) = self.generators.first()
            && !self.generators.contains(&d.generator)
        {
            d.generator = first;
        }
    }

    /// Moves `d` to another generator option, uniformly (needs two or more).
    pub(crate) fn switch_generator<R: Rng>(&self, d: &mut Design, rng: &mut R) {
        let g = self.generators;
        let here = g.iter().position(|x| *x == d.generator).unwrap_or(0);
        let mut j = rng.random_range(0..g.len() - 1);
        if j >= here {
            j += 1;
        }
        d.generator = g[j];
    }
}

/// Moves `d` to another allowed bank (uniformly), repairing its count and thresholds into
/// the new bank's bounds. Needs at least two banks in the space.
pub(crate) fn switch_bank<R: Rng>(space: &Space, d: &mut Design, rng: &mut R) {
    let here = space
        .banks
        .iter()
        .position(|(b, _)| *b == d.bank)
        .unwrap_or(0);
    let mut j = rng.random_range(0..space.banks.len() - 1);
    if j >= here {
        j += 1;
    }
    d.bank = space.banks[j].0;
    space.repair(d);
}

/// Steps the count by ±1..±k, `k = max(1, round(scale·(max − min)))`; clamped to the bounds.
pub(crate) fn step_count<R: Rng>(bb: &BankBounds, d: &mut Design, scale: f64, rng: &mut R) {
    let span = f64::from(bb.max_banks.saturating_sub(bb.min_banks));
    let k = ((scale * span).round() as i64).max(1);
    let step = rng.random_range(1..=k) * if rng.random_bool(0.5) { 1 } else { -1 };
    let n = (i64::from(d.banks) + step).clamp(i64::from(bb.min_banks), i64::from(bb.max_banks));
    d.banks = n as u32;
}

/// Bounds of `d`'s bank in `space` (the first bank's if it is not there).
pub(crate) fn bounds<'a>(space: &'a Space, d: &Design) -> &'a BankBounds {
    space.bounds_of(d.bank).unwrap_or(&space.banks[0].1)
}

/// Width of the range each threshold can take, `soc_low_max − soc_low_min` (≥ 0).
pub(crate) fn threshold_range(bb: &BankBounds) -> f64 {
    (bb.soc_low_max() - bb.soc_low_min).max(0.0)
}

/// A standard normal draw (Box–Muller).
pub(crate) fn gauss<R: Rng>(rng: &mut R) -> f64 {
    let u1 = 1.0 - rng.random::<f64>(); // (0, 1]
    let u2 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// A uniform random design of the `i`-th allowed bank (round-robin, so every bank is
/// represented): count uniform in its bounds, `SOC_low` uniform in its range, `SOC_high`
/// uniform above `SOC_low + gap`; generator options in turn, bank round by bank round (no
/// random number drawn for them).
pub(crate) fn random_design<R: Rng>(genes: &Genes, i: usize, rng: &mut R) -> Design {
    let space = genes.space;
    let (bank, bb) = space.banks[i % space.banks.len()];
    let banks = rng.random_range(bb.min_banks..=bb.max_banks.max(bb.min_banks));
    let soc_low = bb.soc_low_min + threshold_range(&bb) * rng.random::<f64>();
    let lo = soc_low + MIN_THRESHOLD_GAP;
    let soc_high = lo + (bb.soc_high_max - lo).max(0.0) * rng.random::<f64>();
    let mut d = Design {
        bank,
        banks,
        soc_low,
        soc_high,
        generator: 0,
    };
    if !genes.generators.is_empty() {
        d.generator = genes.generators[(i / space.banks.len()) % genes.generators.len()];
    }
    genes.repair(&mut d);
    d
}

/// Counts evaluations, keeps the best design and the history of one run.
#[derive(Default)]
pub(crate) struct Tracker {
    best: Option<(Design, Score)>,
    evaluations: u64,
    history: Vec<Progress>,
}

impl Tracker {
    /// Evaluates a batch in one `problem.cost` call, checks the answer's length, reads NaN
    /// as +∞, updates the best and appends one [`Progress`] (mean of this batch's costs).
    pub(crate) fn evaluate<P: Problem>(
        &mut self,
        problem: &mut P,
        designs: &[Design],
    ) -> Result<Vec<Score>, EvalError> {
        let scores = self.evaluate_only(problem, designs)?;
        let mean = scores.iter().map(|s| s.cost).sum::<f64>() / scores.len() as f64;
        self.record(mean);
        Ok(scores)
    }

    /// As [`Tracker::evaluate`] but without the history point (the caller records it).
    pub(crate) fn evaluate_only<P: Problem>(
        &mut self,
        problem: &mut P,
        designs: &[Design],
    ) -> Result<Vec<Score>, EvalError> {
        let mut costs = problem.cost(designs)?;
        if costs.len() != designs.len() {
            return Err(EvalError::BadDesign {
                index: costs.len().min(designs.len()),
                problem: format!(
                    "the problem returned {} costs for {} designs",
                    costs.len(),
                    designs.len()
                ),
            });
        }
        self.evaluations += designs.len() as u64;
        for (d, c) in designs.iter().zip(&mut costs) {
            if c.cost.is_nan() {
                c.cost = f64::INFINITY;
            }
            if self.best.is_none_or(|(_, b)| c.better_than(&b)) {
                self.best = Some((*d, *c));
            }
        }
        Ok(costs)
    }

    /// Appends a history point with the best so far and the given mean.
    pub(crate) fn record(&mut self, mean: f64) {
        self.history.push(Progress {
            iteration: self.history.len() as u32,
            evaluations: self.evaluations,
            best: self.best_cost(),
            best_feasible: self.best.is_some_and(|(_, s)| s.feasible),
            mean,
        });
    }

    /// Best cost so far (+∞ before any evaluation).
    pub(crate) fn best_cost(&self) -> f64 {
        self.best.map_or(f64::INFINITY, |(_, s)| s.cost)
    }

    /// Best design so far.
    pub(crate) fn best_design(&self) -> Option<Design> {
        self.best.map(|(d, _)| d)
    }

    /// The outcome, with the stop reason.
    pub(crate) fn finish(self, stop: String) -> Outcome {
        let (best, score) = self.best.expect("at least one design was evaluated");
        Outcome {
            best,
            best_cost: score.cost,
            best_feasible: score.feasible,
            evaluations: self.evaluations,
            history: self.history,
            stop,
        }
    }
}
