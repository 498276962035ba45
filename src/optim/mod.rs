//! Optimisers over bulk evaluation (thesis §4, Appendix A).
//!
//! Problem and solver apart: a [`Problem`] offers a bulk cost over [`Design`]s; the solvers
//! ([`ga`], [`sa`]; the exhaustive grid lives in [`crate::sweep`]) ask for whole batches, one
//! call per generation or iteration. Evaluations are counted in [`Counted`].
//!
//! The design space ([`Space`]) is mixed: a categorical bank, an integer bank count with
//! per-bank bounds, and two continuous thresholds with `SOC_high ≥ SOC_low + 0.05`, kept
//! by [`BankBounds::repair`].

pub mod ga;
pub mod sa;
pub mod together;

use crate::design::{BankBounds, Design};
use crate::eval::{EvalError, Evaluator};
use crate::sim::Case;
use serde::Serialize;

/// The searchable designs: for each allowed bank (catalogue index), its bounds.
#[derive(Debug, Clone, PartialEq)]
pub struct Space {
    /// `(catalogue bank index, bounds)`; at least one entry.
    pub banks: Vec<(usize, BankBounds)>,
}

impl Space {
    /// Bounds of catalogue bank `bank`, if it is in the space.
    pub fn bounds_of(&self, bank: usize) -> Option<&BankBounds> {
        self.banks
            .iter()
            .find(|(b, _)| *b == bank)
            .map(|(_, bb)| bb)
    }

    /// Moves a design into the space (bank must be one of the space's banks).
    pub fn repair(&self, d: &mut Design) {
        let bb = self.bounds_of(d.bank).unwrap_or(&self.banks[0].1);
        if self.bounds_of(d.bank).is_none() {
            d.bank = self.banks[0].0;
        }
        bb.repair(d);
    }

    /// The space of one bank only.
    pub fn only(&self, bank: usize) -> Option<Space> {
        self.bounds_of(bank).map(|bb| Space {
            banks: vec![(bank, *bb)],
        })
    }
}

/// A bulk-evaluated minimisation problem over designs.
pub trait Problem {
    /// Cost of each design, in order.
    fn cost(&mut self, designs: &[Design]) -> Result<Vec<f64>, EvalError>;

    /// Costs at or above this belong to infeasible designs (the penalty of eq. 4-8); the
    /// optimisers leave them out of the GA's stop rule and the SA's automatic temperature.
    fn infeasible_at(&self) -> f64 {
        ga::PENALTY
    }
}

/// Wraps a problem and counts every design it evaluates.
pub struct Counted<P> {
    pub inner: P,
    pub evaluations: u64,
    pub calls: u64,
}

impl<P: Problem> Counted<P> {
    pub fn new(inner: P) -> Self {
        Counted {
            inner,
            evaluations: 0,
            calls: 0,
        }
    }
}

impl<P: Problem> Problem for Counted<P> {
    fn cost(&mut self, designs: &[Design]) -> Result<Vec<f64>, EvalError> {
        self.evaluations += designs.len() as u64;
        self.calls += 1;
        self.inner.cost(designs)
    }

    fn infeasible_at(&self) -> f64 {
        self.inner.infeasible_at()
    }
}

/// The RAPS objective J (eq. 4-8) of designs on a case, by an evaluator.
pub struct RapsProblem<'a> {
    pub case: &'a Case,
    pub evaluator: &'a mut dyn Evaluator,
}

impl Problem for RapsProblem<'_> {
    fn cost(&mut self, designs: &[Design]) -> Result<Vec<f64>, EvalError> {
        Ok(self
            .evaluator
            .evaluate(self.case, designs)?
            .iter()
            .map(|e| e.costs.objective)
            .collect())
    }

    fn infeasible_at(&self) -> f64 {
        self.case.params.economics.infeasible_penalty
    }
}

/// Any closure over a batch is a problem (used for test functions).
impl<F: FnMut(&[Design]) -> Vec<f64>> Problem for F {
    fn cost(&mut self, designs: &[Design]) -> Result<Vec<f64>, EvalError> {
        Ok(self(designs))
    }
}

/// One point of an optimiser's progress.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Progress {
    /// Generation or iteration (0 = initial population/chains).
    pub iteration: u32,
    /// Designs evaluated so far (cumulative).
    pub evaluations: u64,
    /// Best cost found so far.
    pub best: f64,
    /// Mean cost of the current population (GA) or current chain states (SA).
    pub mean: f64,
}

/// What an optimiser returns.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Outcome {
    pub best: Design,
    pub best_cost: f64,
    pub evaluations: u64,
    pub history: Vec<Progress>,
    /// Why it stopped.
    pub stop: String,
}
