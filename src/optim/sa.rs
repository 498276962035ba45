//! Simulated annealing with many chains in parallel (thesis Appendix A, eq. A-1).
//!
//! [`SaConfig`] holds the settings (validated by [`SaConfig::validate`], built with `with_*`);
//! [`run`] anneals [`SaConfig::chains`] independent chains and returns an [`Outcome`].
//!
//! Each iteration every chain proposes one neighbour and **all** candidates are evaluated
//! in one `problem.cost` call (plus one call for the initial states), so
//! `evaluations = chains × (iterations + 1)`. A candidate replaces its chain's state with
//! the Metropolis probability `min(1, exp(−ΔJ / (k·T)))`.
//!
//! - **Temperature**: `T0` is [`SaConfig::initial_temperature`] or, automatically, the
//!   standard deviation of the feasible initial costs; it cools exponentially,
//!   `T ← cooling · T` per iteration.
//! - **Reannealing**: every [`SaConfig::reanneal_interval`] iterations the `m`-th reheating
//!   sets `T = T0 · reanneal_fraction^m`, and the worst [`SaConfig::restart_fraction`] of
//!   the chains restart from the best design so far.
//! - **Neighbours**, scaled by `τ = T/T0`: rarely another bank ([`SaConfig::bank_switch`],
//!   count and thresholds repaired into its bounds); with probability
//!   [`SaConfig::count_move`] a count step of ±1..±k, `k = max(1, round(step·√τ·range))`;
//!   Gaussian threshold steps `σ = range · max(step·√τ, min_step)`; [`Space::repair`]
//!   after every move. With a generator gene ([`run_with_generators`], fleet studies) a
//!   neighbour switches to another generator option with probability
//!   [`SaConfig::generator_switch`]; with fewer than two options no random number is drawn
//!   for it, so single-generator runs are unchanged.
//! - **Stop**: after [`SaConfig::max_iterations`], or when the best cost (once finite) has
//!   not improved by more than [`SaConfig::tolerance`] for [`SaConfig::stall_iterations`]
//!   iterations. [`Outcome::stop`] says which.
//!
//! Deterministic for a seed: one [`StdRng`] drawn in chain order, no threads.

use super::moves::{
    Genes, Tracker, bounds, gauss, random_design, step_count, switch_bank, threshold_range,
};
use super::{ConfigError, Outcome, Problem, Score, Space};
use crate::design::Design;
use crate::eval::EvalError;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

/// Settings of the simulated annealing.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SaConfig {
    /// Chains annealed side by side (the batch size). Default 256.
    pub chains: usize,
    /// Iteration limit (iteration 0 evaluates the initial states). Default 200.
    pub max_iterations: u32,
    /// Starting temperature T0 in $; `None` = the standard deviation of the feasible
    /// initial costs (1 $ if that is not positive). Default `None`.
    pub initial_temperature: Option<f64>,
    /// Boltzmann scaling k of the acceptance `exp(−ΔJ/(k·T))`. Default 1.
    pub boltzmann: f64,
    /// Temperature factor per iteration (exponential cooling), in (0, 1). Default 0.96.
    pub cooling: f64,
    /// Reanneal every this many iterations; 0 = never. Default 50.
    pub reanneal_interval: u32,
    /// The m-th reheating sets `T = T0 · reanneal_fraction^m`, in (0, 1]. Default 0.25.
    pub reanneal_fraction: f64,
    /// Share of the chains (the worst) restarted from the best design at a reheating,
    /// in [0, 1]. Default 0.25.
    pub restart_fraction: f64,
    /// Neighbour step at T0: threshold σ and count step as fractions of their ranges;
    /// scaled by √(T/T0). Default 0.25.
    pub step: f64,
    /// Smallest threshold σ, as a fraction of the threshold range. Default 0.002.
    pub min_step: f64,
    /// Probability that a neighbour changes the count. Default 0.3.
    pub count_move: f64,
    /// Probability that a neighbour switches to another allowed bank. Default 0.05.
    pub bank_switch: f64,
    /// Probability that a neighbour switches to another generator option (only with
    /// several, [`run_with_generators`]). Default 0.1.
    pub generator_switch: f64,
    /// An improvement of the best by at most this ($) does not count. Default 1.
    pub tolerance: f64,
    /// Stop after this many iterations without a counted improvement. Default 60.
    pub stall_iterations: u32,
    /// Seed of the random generator. Default 1.
    pub seed: u64,
}

impl Default for SaConfig {
    fn default() -> Self {
        SaConfig {
            chains: 256,
            max_iterations: 200,
            initial_temperature: None,
            boltzmann: 1.0,
            cooling: 0.96,
            reanneal_interval: 50,
            reanneal_fraction: 0.25,
            restart_fraction: 0.25,
            step: 0.25,
            min_step: 0.002,
            count_move: 0.3,
            bank_switch: 0.05,
            generator_switch: 0.1,
            tolerance: 1.0,
            stall_iterations: 60,
            seed: 1,
        }
    }
}

impl SaConfig {
    /// Checks the settings; the message names the field and what it must be.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let positive = |v: f64, name: &str| {
            if v > 0.0 && v.is_finite() {
                Ok(())
            } else {
                Err(ConfigError(format!("SA {name} must be positive, got {v}")))
            }
        };
        let rate = |v: f64, name: &str| {
            if (0.0..=1.0).contains(&v) {
                Ok(())
            } else {
                Err(ConfigError(format!("SA {name} must be in [0, 1], got {v}")))
            }
        };
        if self.chains < 1 {
            return Err(ConfigError("SA chains must be at least 1".into()));
        }
        if let Some(t0) = self.initial_temperature {
            positive(t0, "initial temperature")?;
        }
        positive(self.boltzmann, "Boltzmann scaling")?;
        if !(self.cooling > 0.0 && self.cooling < 1.0) {
            return Err(ConfigError(format!(
                "SA cooling factor must be in (0, 1), got {}",
                self.cooling
            )));
        }
        if !(self.reanneal_fraction > 0.0 && self.reanneal_fraction <= 1.0) {
            return Err(ConfigError(format!(
                "SA reanneal fraction must be in (0, 1], got {}",
                self.reanneal_fraction
            )));
        }
        rate(self.restart_fraction, "restart fraction")?;
        positive(self.step, "step")?;
        positive(self.min_step, "minimum step")?;
        rate(self.count_move, "count move probability")?;
        rate(self.bank_switch, "bank switch probability")?;
        rate(self.generator_switch, "generator switch probability")?;
        if !(self.tolerance >= 0.0 && self.tolerance.is_finite()) {
            return Err(ConfigError(format!(
                "SA tolerance must be ≥ 0 $, got {}",
                self.tolerance
            )));
        }
        if self.stall_iterations < 1 {
            return Err(ConfigError("SA stall iterations must be at least 1".into()));
        }
        Ok(())
    }

    /// Sets [`SaConfig::chains`].
    pub fn with_chains(mut self, v: usize) -> Self {
        self.chains = v;
        self
    }
    /// Sets [`SaConfig::max_iterations`].
    pub fn with_max_iterations(mut self, v: u32) -> Self {
        self.max_iterations = v;
        self
    }
    /// Sets [`SaConfig::initial_temperature`] ($).
    pub fn with_initial_temperature(mut self, v: f64) -> Self {
        self.initial_temperature = Some(v);
        self
    }
    /// Sets [`SaConfig::boltzmann`].
    pub fn with_boltzmann(mut self, v: f64) -> Self {
        self.boltzmann = v;
        self
    }
    /// Sets [`SaConfig::cooling`].
    pub fn with_cooling(mut self, v: f64) -> Self {
        self.cooling = v;
        self
    }
    /// Sets [`SaConfig::reanneal_interval`] (0 = never).
    pub fn with_reanneal_interval(mut self, v: u32) -> Self {
        self.reanneal_interval = v;
        self
    }
    /// Sets [`SaConfig::reanneal_fraction`].
    pub fn with_reanneal_fraction(mut self, v: f64) -> Self {
        self.reanneal_fraction = v;
        self
    }
    /// Sets [`SaConfig::restart_fraction`].
    pub fn with_restart_fraction(mut self, v: f64) -> Self {
        self.restart_fraction = v;
        self
    }
    /// Sets [`SaConfig::step`].
    pub fn with_step(mut self, v: f64) -> Self {
        self.step = v;
        self
    }
    /// Sets [`SaConfig::min_step`].
    pub fn with_min_step(mut self, v: f64) -> Self {
        self.min_step = v;
        self
    }
    /// Sets [`SaConfig::count_move`].
    pub fn with_count_move(mut self, v: f64) -> Self {
        self.count_move = v;
        self
    }
    /// Sets [`SaConfig::bank_switch`].
    pub fn with_bank_switch(mut self, v: f64) -> Self {
        self.bank_switch = v;
        self
    }
    /// Sets [`SaConfig::generator_switch`].
    pub fn with_generator_switch(mut self, v: f64) -> Self {
        self.generator_switch = v;
        self
    }
    /// Sets [`SaConfig::tolerance`] ($).
    pub fn with_tolerance(mut self, v: f64) -> Self {
        self.tolerance = v;
        self
    }
    /// Sets [`SaConfig::stall_iterations`].
    pub fn with_stall_iterations(mut self, v: u32) -> Self {
        self.stall_iterations = v;
        self
    }
    /// Sets [`SaConfig::seed`].
    pub fn with_seed(mut self, v: u64) -> Self {
        self.seed = v;
        self
    }
}

/// Runs SA over `space` (pass [`Space::only`] for one bank), seeded from `cfg.seed`.
///
/// # Panics
/// If `cfg` fails [`SaConfig::validate`] or `space` has no banks.
pub fn run<P: Problem>(
    space: &Space,
    cfg: &SaConfig,
    problem: &mut P,
) -> Result<Outcome, EvalError> {
    run_with_rng(space, cfg, problem, &mut StdRng::seed_from_u64(cfg.seed))
}

/// [`run`] with a caller's random generator (`cfg.seed` is not used).
///
/// # Panics
/// If `cfg` fails [`SaConfig::validate`] or `space` has no banks.
pub fn run_with_rng<P: Problem, R: Rng>(
    space: &Space,
    cfg: &SaConfig,
    problem: &mut P,
    rng: &mut R,
) -> Result<Outcome, EvalError> {
    anneal(
        &Genes {
            space,
            generators: &[],
        },
        cfg,
        problem,
        rng,
    )
}

/// [`run`] with a generator gene over `generators` (fleet-wide option numbers, see
/// [`crate::design::Design::generator`]); `&[]` or one option is [`run`].
///
/// # Panics
/// If `cfg` fails [`SaConfig::validate`] or `space` has no banks.
pub fn run_with_generators<P: Problem>(
    space: &Space,
    generators: &[u32],
    cfg: &SaConfig,
    problem: &mut P,
) -> Result<Outcome, EvalError> {
    anneal(
        &Genes { space, generators },
        cfg,
        problem,
        &mut StdRng::seed_from_u64(cfg.seed),
    )
}

fn anneal<P: Problem, R: Rng>(
    genes: &Genes,
    cfg: &SaConfig,
    problem: &mut P,
    rng: &mut R,
) -> Result<Outcome, EvalError> {
    let space = genes.space;
    if let Err(e) = cfg.validate() {
        panic!("invalid SaConfig: {e}");
    }
    assert!(
        !space.banks.is_empty(),
        "SA needs a space with at least one bank"
    );

    let mut states: Vec<Design> = (0..cfg.chains)
        .map(|i| random_design(genes, i, rng))
        .collect();
    let mut tracker = Tracker::default();
    let scores = tracker.evaluate(problem, &states)?;
    let mut costs = super::ga::costs_of(&scores);
    let t0 = cfg
        .initial_temperature
        .unwrap_or_else(|| auto_temperature(&scores));
    let mut temperature = t0;
    let mut reheats = 0;
    let mut stall = Stall::new(tracker.best_cost());
    let mut stop = format!("iteration limit ({})", cfg.max_iterations);

    for i in 1..=cfg.max_iterations {
        if cfg.reanneal_interval > 0 && i > 1 && (i - 1) % cfg.reanneal_interval == 0 {
            reheats += 1;
            temperature = t0 * cfg.reanneal_fraction.powi(reheats);
            restart_worst(&mut states, &mut costs, &tracker, cfg.restart_fraction);
        }
        let tau = temperature / t0;
        let candidates: Vec<Design> = states
            .iter()
            .map(|d| neighbour(genes, cfg, d, tau, rng))
            .collect();
        let candidate_costs = super::ga::costs_of(&tracker.evaluate_only(problem, &candidates)?);
        for (c, (cand, cand_cost)) in candidates.iter().zip(&candidate_costs).enumerate() {
            if accept(costs[c], *cand_cost, cfg.boltzmann * temperature, rng) {
                states[c] = *cand;
                costs[c] = *cand_cost;
            }
        }
        tracker.record(costs.iter().sum::<f64>() / costs.len() as f64);
        temperature *= cfg.cooling;
        if stall.stalled(i, tracker.best_cost(), cfg.tolerance, cfg.stall_iterations) {
            stop = format!(
                "best cost improved by at most {} $ over the last {} iterations",
                cfg.tolerance, cfg.stall_iterations
            );
            break;
        }
    }
    Ok(tracker.finish(stop))
}

/// The automatic T0: standard deviation of the feasible designs' costs, or 1 $ when that is
/// not positive (fewer than two feasible, or all equal).
pub fn auto_temperature(scores: &[Score]) -> f64 {
    let feasible: Vec<f64> = scores
        .iter()
        .filter(|s| s.feasible)
        .map(|s| s.cost)
        .collect();
    if feasible.len() < 2 {
        return 1.0;
    }
    let n = feasible.len() as f64;
    let mean = feasible.iter().sum::<f64>() / n;
    let sd = (feasible.iter().map(|c| (c - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    if sd > 0.0 && sd.is_finite() { sd } else { 1.0 }
}

/// Metropolis: downhill (or equal) always, uphill with probability `exp(−ΔJ/kT)`.
/// Draws a random number only for uphill moves.
fn accept<R: Rng>(current: f64, candidate: f64, kt: f64, rng: &mut R) -> bool {
    if candidate <= current {
        return true;
    }
    let p = (-(candidate - current) / kt).exp();
    p > 0.0 && rng.random::<f64>() < p
}

/// One neighbour of `d` at relative temperature `tau = T/T0`, repaired into the space.
fn neighbour<R: Rng>(genes: &Genes, cfg: &SaConfig, d: &Design, tau: f64, rng: &mut R) -> Design {
    let space = genes.space;
    let mut n = *d;
    let scale = cfg.step * tau.sqrt();
    let mut moved = false;
    if space.banks.len() > 1 && rng.random_bool(cfg.bank_switch) {
        switch_bank(space, &mut n, rng);
        moved = true;
    }
    if genes.has_generator_gene() && rng.random_bool(cfg.generator_switch) {
        genes.switch_generator(&mut n, rng);
        moved = true;
    }
    let bb = *bounds(space, &n);
    if rng.random_bool(cfg.count_move) {
        step_count(&bb, &mut n, scale, rng);
        moved = true;
    }
    if !moved || rng.random_bool(0.5) {
        let sigma = threshold_range(&bb) * scale.max(cfg.min_step);
        n.soc_low += sigma * gauss(rng);
        n.soc_high += sigma * gauss(rng);
    }
    genes.repair(&mut n);
    n
}

/// Puts the best design so far into the worst `fraction` of the chains (by current cost,
/// ties by chain order).
fn restart_worst(states: &mut [Design], costs: &mut [f64], tracker: &Tracker, fraction: f64) {
    let Some(best) = tracker.best_design() else {
        return;
    };
    let count = ((fraction * states.len() as f64).round() as usize).min(states.len());
    let mut order: Vec<usize> = (0..states.len()).collect();
    order.sort_by(|&a, &b| costs[b].total_cmp(&costs[a]).then(a.cmp(&b)));
    for &c in &order[..count] {
        states[c] = best;
        costs[c] = tracker.best_cost();
    }
}

/// The stall stop: iterations since the best last improved by more than the tolerance.
struct Stall {
    reference: f64,
    since: u32,
}

impl Stall {
    fn new(best: f64) -> Self {
        Stall {
            reference: best,
            since: 0,
        }
    }

    /// Whether iteration `i` ends `stall` iterations without a counted improvement (only
    /// once a finite best exists).
    fn stalled(&mut self, i: u32, best: f64, tolerance: f64, stall: u32) -> bool {
        if !self.reference.is_finite() || self.reference - best > tolerance {
            self.reference = best;
            self.since = i;
            return false;
        }
        i - self.since >= stall
    }
}
