//! The RAPS objectives the optimisers minimise, over bulk evaluation:
//! - [`Objective`]: what a design's cost is: the thesis' undiscounted J (eq. 4-8, the
//!   default) or the NPV at `economics.discount_rate`, maximised (the optimisers minimise
//!   −NPV), each with the infeasibility penalty when infeasible;
//! - [`RapsProblem`]: that cost of designs on one case;
//! - [`MultiCaseProblem`]: that cost summed over several cases (vehicles, days) with weights,
//!   one evaluator call per batch (every design on every case in one multi-case call).
//!
//! Feasibility is the evaluation's own flag; over several cases a design is feasible when it
//! is feasible on at least a stated share of the (weighted) cases.
//!
//! A case carries one generator option ([`Case::generator_id`]); a design is paired with the
//! cases built with its generator only, so one problem can hold a vehicle's days once per
//! generator option and GA and SA can search the generator as a gene. With every case and
//! design on option 0 (the usual case) every design meets every case, as before.

use super::{Problem, Score};
use crate::design::Design;
use crate::eval::{EvalError, Evaluator, Pair};
use crate::sim::{Case, Evaluation};
use serde::Serialize;

/// What the optimisers minimise (`--objective j|npv`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Objective {
    /// The thesis' undiscounted horizon cost J (eq. 4-8), minimised.
    #[default]
    J,
    /// The net present value at `economics.discount_rate` (docs/model.md §11 (time value)),
    /// maximised: the cost is −NPV.
    Npv,
}

impl Objective {
    /// Every objective, with its name.
    pub const ALL: [(&'static str, Objective); 2] = [("j", Objective::J), ("npv", Objective::Npv)];

    /// The objective named `name` (`j`, `npv`; any case).
    pub fn parse(name: &str) -> Option<Objective> {
        Self::ALL
            .iter()
            .find(|(n, _)| n.eq_ignore_ascii_case(name))
            .map(|(_, o)| *o)
    }

    /// Its name, as `parse` takes it.
    pub fn name(self) -> &'static str {
        match self {
            Objective::J => "j",
            Objective::Npv => "npv",
        }
    }

    /// Whether it is J (the default; reports and files that name the objective only when it
    /// is not J skip it by this).
    pub fn is_j(&self) -> bool {
        *self == Objective::J
    }

    /// The cost of `costs` under this objective without the infeasibility penalty: J's
    /// (`Costs::cost`), or −NPV. The fleet ranks designs by its mean over a vehicle's days,
    /// feasible first.
    pub fn plain_cost(self, costs: &crate::econ::Costs) -> f64 {
        match self {
            Objective::J => costs.cost(),
            Objective::Npv => -costs.npv,
        }
    }

    /// What it is, for reports: `J (undiscounted cost over the horizon, minimised)`.
    pub fn describe(self) -> &'static str {
        match self {
            Objective::J => "J (the thesis' undiscounted cost over the horizon, minimised)",
            Objective::Npv => "NPV at the discount rate (maximised: the optimisers minimise −NPV)",
        }
    }

    /// The cost of an evaluation under this objective: J, or −NPV; an infeasible design's
    /// carries the infeasibility penalty either way (J's own, eq. 4-8).
    pub fn cost(self, e: &Evaluation) -> f64 {
        match self {
            Objective::J => e.costs.objective,
            Objective::Npv => {
                let penalty = if e.feasible {
                    0.0
                } else {
                    e.costs.objective - e.costs.cost()
                };
                -e.costs.npv + penalty
            }
        }
    }

    /// An evaluation's score: [`Objective::cost`] and the evaluation's own feasibility flag.
    pub fn score(self, e: &Evaluation) -> Score {
        Score {
            cost: self.cost(e),
            feasible: e.feasible,
        }
    }
}

/// The RAPS objective (J, eq. 4-8, or −NPV) of designs on a case, by an evaluator.
pub struct RapsProblem<'a> {
    pub case: &'a Case,
    pub evaluator: &'a mut dyn Evaluator,
    pub objective: Objective,
}

impl Problem for RapsProblem<'_> {
    fn cost(&mut self, designs: &[Design]) -> Result<Vec<Score>, EvalError> {
        let objective = self.objective;
        Ok(self
            .evaluator
            .evaluate(self.case, designs)?
            .iter()
            .map(|e| objective.score(e))
            .collect())
    }
}

/// The objective summed over cases: `cost = Σ_c w_c·J_c(design)` (or `Σ_c w_c·(−NPV_c)`) over
/// the cases built with the design's generator (each carries its own penalty when infeasible
/// on case c), feasible when the
/// weight of the cases it is feasible on is at least `min_feasible_share` of the weight of
/// those cases (1 = feasible on every one). A design whose generator no case carries is an
/// error.
pub struct MultiCaseProblem<'a> {
    pub cases: &'a [&'a Case],
    /// One weight per case (e.g. 1/days for a mean over days, × vehicle count for a fleet).
    pub weights: Vec<f64>,
    /// Share of the total weight a design must be feasible on, in (0, 1].
    pub min_feasible_share: f64,
    pub evaluator: &'a mut dyn Evaluator,
    pub objective: Objective,
}

impl<'a> MultiCaseProblem<'a> {
    /// Equal weights `1/n` (the mean over the cases), feasible on every case.
    pub fn mean(cases: &'a [&'a Case], evaluator: &'a mut dyn Evaluator) -> Self {
        let n = cases.len().max(1) as f64;
        MultiCaseProblem {
            cases,
            weights: vec![1.0 / n; cases.len()],
            min_feasible_share: 1.0,
            evaluator,
            objective: Objective::J,
        }
    }
}

impl Problem for MultiCaseProblem<'_> {
    fn cost(&mut self, designs: &[Design]) -> Result<Vec<Score>, EvalError> {
        if self.weights.len() != self.cases.len() {
            return Err(EvalError::BadDesign {
                index: 0,
                problem: format!(
                    "{} weights for {} cases",
                    self.weights.len(),
                    self.cases.len()
                ),
            });
        }
        let n = designs.len();
        // at[c·n + j]: where design j on case c is in the batch (None: another generator).
        let mut at: Vec<Option<usize>> = vec![None; self.cases.len() * n];
        let mut pairs: Vec<Pair> = Vec::with_capacity(self.cases.len() * n);
        for (c, case) in self.cases.iter().enumerate() {
            for (j, &design) in designs.iter().enumerate() {
                if design.generator == case.generator_id {
                    at[c * n + j] = Some(pairs.len());
                    pairs.push(Pair {
                        case: c as u32,
                        design,
                    });
                }
            }
        }
        if let Some(j) = (0..n).find(|&j| (0..self.cases.len()).all(|c| at[c * n + j].is_none())) {
            return Err(EvalError::BadDesign {
                index: j,
                problem: format!(
                    "generator option {} is carried by none of the {} cases",
                    designs[j].generator,
                    self.cases.len()
                ),
            });
        }
        let evals = self.evaluator.evaluate_multi(self.cases, &pairs)?;
        Ok((0..n)
            .map(|j| {
                let mut cost = 0.0;
                let mut ok = 0.0;
                let mut total_w = Vec::with_capacity(self.cases.len());
                for (c, w) in self.weights.iter().enumerate() {
                    let Some(i) = at[c * n + j] else { continue };
                    let e = &evals[i];
                    cost += w * self.objective.cost(e);
                    if e.feasible {
                        ok += w;
                    }
                    total_w.push(*w);
                }
                let total: f64 = total_w.iter().sum();
                Score {
                    cost,
                    feasible: ok >= self.min_feasible_share * total * (1.0 - 1e-12),
                }
            })
            .collect())
    }
}
