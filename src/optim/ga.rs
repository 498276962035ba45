//! Genetic algorithm over the mixed design space (thesis Appendix A).
//!
//! [`GaConfig`] holds the settings (validated by [`GaConfig::validate`], built with `with_*`);
//! [`run`] evolves a population and returns an [`Outcome`].
//!
//! Encoding is mixed, one gene per design variable:
//! - **bank** (categorical): crossover takes one parent's bank (and that parent's count when
//!   the parents' banks differ); mutation switches to another allowed bank with probability
//!   [`GaConfig::bank_switch`], after which the count and thresholds are repaired into the
//!   new bank's bounds;
//! - **n** (integer): crossover picks or rounds a blend of the parents' counts; mutation
//!   steps it by ±1..±k, k shrinking with the generations;
//! - **SOC_low, SOC_high** (continuous): blend (BLX-α) crossover, Gaussian mutation scaled
//!   to the threshold range and shrinking with the generations.
//!
//! - **generator** (categorical, fleet studies only: [`run_with_generators`]): a design's
//!   generator option; random designs take the options in turn, crossover takes either
//!   parent's, mutation switches to another option with probability
//!   [`GaConfig::generator_switch`]. With fewer than two options there is no gene and no
//!   random number is drawn for it, so single-generator runs are unchanged.
//!
//! [`Space::repair`] runs after every operator, so every design asked for lies in the space
//! (bounds and the 5 % threshold gap). Selection is by tournament; the best
//! [`GaConfig::elites`] members pass unchanged. With several banks, *bank niches*
//! ([`GaConfig::bank_share`]) breed a share of each generation within each bank and keep
//! each bank's best, so a bank with a wide, poorly sampled threshold range (LFP) is not
//! crowded out by one whose narrow range makes random members look good (lead-acid).
//!
//! Each generation is one `problem.cost` call with the whole population (plus one for the
//! initial population), so `evaluations = population × (generations + 1)`.
//!
//! **Stop rule** (the thesis' "average change in the fitness value less than $50"): after
//! each generation `g` the *robust mean* `m_g` is taken — the mean cost of the best half of
//! the population, leaving out infeasible members (by their [`Score::feasible`] flag);
//! the run stops when `m_g` is finite and the average change per generation
//! over the last `S` = [`GaConfig::stall_generations`] generations,
//! `|m_{g−S} − m_g| / S`, is below [`GaConfig::tolerance`]; otherwise after
//! [`GaConfig::max_generations`]. [`Outcome::stop`] says which.
//!
//! The run is deterministic for a seed: one [`StdRng`] drawn in a fixed order, no hashing,
//! no threads.

use super::moves::{
    Genes, Tracker, bounds, gauss, random_design, step_count, switch_bank, threshold_range,
};
use super::{ConfigError, Outcome, Problem, Score, Space};
use crate::design::Design;
use crate::eval::EvalError;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

/// Settings of the genetic algorithm.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct GaConfig {
    /// Members per generation. Default 64.
    pub population: usize,
    /// Best members copied unchanged into the next generation. Default 2.
    pub elites: usize,
    /// Probability that a child is a crossover of two parents (else a copy of one).
    /// Default 0.8 (the thesis: usually above 0.6).
    pub crossover_rate: f64,
    /// Per-gene probability of mutating the count and each threshold. Default 0.25
    /// (the thesis: usually below 0.5).
    pub mutation_rate: f64,
    /// Per-child probability of switching to another allowed bank. Default 0.05.
    pub bank_switch: f64,
    /// Per-child probability of switching to another generator option (only with several,
    /// [`run_with_generators`]). Default 0.1.
    pub generator_switch: f64,
    /// Bank niches: share of each generation bred within each bank (split evenly, parents
    /// of that bank only), and each bank's best member kept as an elite, so that a bank
    /// whose good region is narrow is not crowded out early. 0 = off; no effect with one
    /// bank. Default 0.25.
    pub bank_share: f64,
    /// Gaussian threshold mutation σ as a fraction of the threshold range, and the count
    /// step k as a fraction of the count range, in generation 1. Default 0.1.
    pub mutation_scale: f64,
    /// How much the mutation scale shrinks by the last generation (0 = not at all,
    /// 1 = to zero); it falls linearly. Default 0.8.
    pub mutation_shrink: f64,
    /// Members per selection tournament (drawn with replacement). Default 3.
    pub tournament: usize,
    /// Generation limit (generation 0 is the initial population). Default 60.
    pub max_generations: u32,
    /// Stop when the robust mean cost changes by less than this per generation, on
    /// average over `stall_generations`, in $. Default 50 (thesis Appendix A).
    pub tolerance: f64,
    /// The window `S` of the stop rule, in generations. Default 5.
    pub stall_generations: u32,
    /// Seed of the random generator. Default 1.
    pub seed: u64,
}

impl Default for GaConfig {
    fn default() -> Self {
        GaConfig {
            population: 64,
            elites: 2,
            crossover_rate: 0.8,
            mutation_rate: 0.25,
            bank_switch: 0.05,
            generator_switch: 0.1,
            bank_share: 0.25,
            mutation_scale: 0.1,
            mutation_shrink: 0.8,
            tournament: 3,
            max_generations: 60,
            tolerance: 50.0,
            stall_generations: 5,
            seed: 1,
        }
    }
}

impl GaConfig {
    /// Checks the settings; the message names the field and what it must be.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let rate = |v: f64, name: &str| {
            if (0.0..=1.0).contains(&v) {
                Ok(())
            } else {
                Err(ConfigError(format!("GA {name} must be in [0, 1], got {v}")))
            }
        };
        if self.population < 2 {
            return Err(ConfigError(format!(
                "GA population must be at least 2, got {}",
                self.population
            )));
        }
        if self.elites >= self.population {
            return Err(ConfigError(format!(
                "GA elites must be fewer than the population ({}), got {}",
                self.population, self.elites
            )));
        }
        rate(self.crossover_rate, "crossover rate")?;
        rate(self.mutation_rate, "mutation rate")?;
        rate(self.bank_switch, "bank switch rate")?;
        rate(self.generator_switch, "generator switch rate")?;
        rate(self.bank_share, "bank share")?;
        rate(self.mutation_shrink, "mutation shrink")?;
        if !(self.mutation_scale > 0.0 && self.mutation_scale.is_finite()) {
            return Err(ConfigError(format!(
                "GA mutation scale must be positive, got {}",
                self.mutation_scale
            )));
        }
        if self.tournament < 1 {
            return Err(ConfigError("GA tournament size must be at least 1".into()));
        }
        if !(self.tolerance >= 0.0 && self.tolerance.is_finite()) {
            return Err(ConfigError(format!(
                "GA tolerance must be ≥ 0 $, got {}",
                self.tolerance
            )));
        }
        if self.stall_generations < 1 {
            return Err(ConfigError(
                "GA stall generations must be at least 1".into(),
            ));
        }
        Ok(())
    }

    /// Sets [`GaConfig::population`].
    pub fn with_population(mut self, v: usize) -> Self {
        self.population = v;
        self
    }
    /// Sets [`GaConfig::elites`].
    pub fn with_elites(mut self, v: usize) -> Self {
        self.elites = v;
        self
    }
    /// Sets [`GaConfig::crossover_rate`].
    pub fn with_crossover_rate(mut self, v: f64) -> Self {
        self.crossover_rate = v;
        self
    }
    /// Sets [`GaConfig::mutation_rate`].
    pub fn with_mutation_rate(mut self, v: f64) -> Self {
        self.mutation_rate = v;
        self
    }
    /// Sets [`GaConfig::bank_switch`].
    pub fn with_bank_switch(mut self, v: f64) -> Self {
        self.bank_switch = v;
        self
    }
    /// Sets [`GaConfig::generator_switch`].
    pub fn with_generator_switch(mut self, v: f64) -> Self {
        self.generator_switch = v;
        self
    }
    /// Sets [`GaConfig::bank_share`] (0 = no bank niches).
    pub fn with_bank_share(mut self, v: f64) -> Self {
        self.bank_share = v;
        self
    }
    /// Sets [`GaConfig::mutation_scale`].
    pub fn with_mutation_scale(mut self, v: f64) -> Self {
        self.mutation_scale = v;
        self
    }
    /// Sets [`GaConfig::mutation_shrink`].
    pub fn with_mutation_shrink(mut self, v: f64) -> Self {
        self.mutation_shrink = v;
        self
    }
    /// Sets [`GaConfig::tournament`].
    pub fn with_tournament(mut self, v: usize) -> Self {
        self.tournament = v;
        self
    }
    /// Sets [`GaConfig::max_generations`].
    pub fn with_max_generations(mut self, v: u32) -> Self {
        self.max_generations = v;
        self
    }
    /// Sets [`GaConfig::tolerance`] ($).
    pub fn with_tolerance(mut self, v: f64) -> Self {
        self.tolerance = v;
        self
    }
    /// Sets [`GaConfig::stall_generations`].
    pub fn with_stall_generations(mut self, v: u32) -> Self {
        self.stall_generations = v;
        self
    }
    /// Sets [`GaConfig::seed`].
    pub fn with_seed(mut self, v: u64) -> Self {
        self.seed = v;
        self
    }
}

/// Runs the GA over `space` (pass [`Space::only`] for one bank), seeded from `cfg.seed`.
///
/// # Panics
/// If `cfg` fails [`GaConfig::validate`] or `space` has no banks.
pub fn run<P: Problem>(
    space: &Space,
    cfg: &GaConfig,
    problem: &mut P,
) -> Result<Outcome, EvalError> {
    run_with_rng(space, cfg, problem, &mut StdRng::seed_from_u64(cfg.seed))
}

/// [`run`] with a generator gene over `generators` (fleet-wide option numbers, see
/// [`crate::design::Design::generator`]); `&[]` or one option is [`run`].
///
/// # Panics
/// If `cfg` fails [`GaConfig::validate`] or `space` has no banks.
pub fn run_with_generators<P: Problem>(
    space: &Space,
    generators: &[u32],
    cfg: &GaConfig,
    problem: &mut P,
) -> Result<Outcome, EvalError> {
    evolve(
        &Genes { space, generators },
        cfg,
        problem,
        &mut StdRng::seed_from_u64(cfg.seed),
    )
}

/// [`run`] with a caller's random generator (`cfg.seed` is not used).
///
/// # Panics
/// If `cfg` fails [`GaConfig::validate`] or `space` has no banks.
pub fn run_with_rng<P: Problem, R: Rng>(
    space: &Space,
    cfg: &GaConfig,
    problem: &mut P,
    rng: &mut R,
) -> Result<Outcome, EvalError> {
    evolve(
        &Genes {
            space,
            generators: &[],
        },
        cfg,
        problem,
        rng,
    )
}

fn evolve<P: Problem, R: Rng>(
    genes: &Genes,
    cfg: &GaConfig,
    problem: &mut P,
    rng: &mut R,
) -> Result<Outcome, EvalError> {
    let space = genes.space;
    if let Err(e) = cfg.validate() {
        panic!("invalid GaConfig: {e}");
    }
    assert!(
        !space.banks.is_empty(),
        "GA needs a space with at least one bank"
    );

    let mut pop: Vec<Design> = (0..cfg.population)
        .map(|i| random_design(genes, i, rng))
        .collect();
    let mut tracker = Tracker::default();
    let scores = tracker.evaluate(problem, &pop)?;
    let mut costs = costs_of(&scores);
    let mut means = vec![robust_mean(&scores)];
    let mut stop = format!("generation limit ({})", cfg.max_generations);

    for g in 1..=cfg.max_generations {
        let scale = cfg.mutation_scale
            * (1.0 - cfg.mutation_shrink * f64::from(g - 1) / f64::from(cfg.max_generations));
        pop = next_generation(genes, cfg, &pop, &costs, scale, rng);
        let scores = tracker.evaluate(problem, &pop)?;
        costs = costs_of(&scores);
        means.push(robust_mean(&scores));
        if let Some(change) = converged(&means, cfg.stall_generations, cfg.tolerance) {
            stop = format!(
                "robust mean cost changed by {change:.3} $/generation over the last {} generations (< {} $)",
                cfg.stall_generations, cfg.tolerance
            );
            break;
        }
    }
    Ok(tracker.finish(stop))
}

/// The average change per generation of the robust mean over the last `stall` generations,
/// if it is below `tolerance` (the stop rule).
fn converged(means: &[f64], stall: u32, tolerance: f64) -> Option<f64> {
    let s = stall as usize;
    let g = means.len().checked_sub(1)?;
    if g < s || !means[g].is_finite() || !means[g - s].is_finite() {
        return None;
    }
    let change = (means[g - s] - means[g]).abs() / s as f64;
    (change < tolerance).then_some(change)
}

/// The costs of a batch's scores.
pub(crate) fn costs_of(scores: &[Score]) -> Vec<f64> {
    scores.iter().map(|s| s.cost).collect()
}

/// Mean cost of the best half of the population (by cost), leaving out infeasible members;
/// infinite when none of the best half is feasible.
pub fn robust_mean(scores: &[Score]) -> f64 {
    let mut sorted: Vec<Score> = scores.to_vec();
    sorted.sort_by(|a, b| a.cost.total_cmp(&b.cost));
    let half = scores.len().div_ceil(2);
    let feasible: Vec<f64> = sorted[..half]
        .iter()
        .filter(|s| s.feasible)
        .map(|s| s.cost)
        .collect();
    if feasible.is_empty() {
        f64::INFINITY
    } else {
        feasible.iter().sum::<f64>() / feasible.len() as f64
    }
}

/// Elites, then each bank's reserved children, then children of tournament-selected parents
/// from the whole population until it is full.
fn next_generation<R: Rng>(
    genes: &Genes,
    cfg: &GaConfig,
    pop: &[Design],
    costs: &[f64],
    scale: f64,
    rng: &mut R,
) -> Vec<Design> {
    let space = genes.space;
    let all: Vec<usize> = (0..pop.len()).collect();
    let mut next = elites(space, cfg, pop, costs);
    let quota = bank_quota(space, cfg);
    for (bank, _) in &space.banks {
        let members: Vec<usize> = all
            .iter()
            .copied()
            .filter(|&i| pop[i].bank == *bank)
            .collect();
        for _ in 0..quota {
            if members.is_empty() || next.len() >= cfg.population {
                break;
            }
            next.push(child(genes, cfg, pop, costs, &members, scale, rng));
        }
    }
    while next.len() < cfg.population {
        next.push(child(genes, cfg, pop, costs, &all, scale, rng));
    }
    next
}

/// The best `cfg.elites` members, and (with bank niches on and several banks) the best
/// member of each bank not among them; at most `population − 1`.
fn elites(space: &Space, cfg: &GaConfig, pop: &[Design], costs: &[f64]) -> Vec<Design> {
    let mut order: Vec<usize> = (0..pop.len()).collect();
    order.sort_by(|&a, &b| costs[a].total_cmp(&costs[b]).then(a.cmp(&b)));
    let mut keep: Vec<usize> = order[..cfg.elites].to_vec();
    if bank_quota(space, cfg) > 0 {
        for (bank, _) in &space.banks {
            let best = order.iter().find(|&&i| pop[i].bank == *bank);
            if let Some(&i) = best.filter(|_| !keep.iter().any(|&k| pop[k].bank == *bank)) {
                keep.push(i);
            }
        }
    }
    keep.truncate(cfg.population - 1);
    keep.iter().map(|&i| pop[i]).collect()
}

/// Children reserved for each bank per generation: `⌊bank_share · population / banks⌋`,
/// none when the space has one bank.
fn bank_quota(space: &Space, cfg: &GaConfig) -> usize {
    if space.banks.len() < 2 {
        return 0;
    }
    (cfg.bank_share * cfg.population as f64 / space.banks.len() as f64).floor() as usize
}

/// One child of parents drawn by tournament from `pool` (member indices): a crossover with
/// probability `crossover_rate`, else a copy; then mutated.
fn child<R: Rng>(
    genes: &Genes,
    cfg: &GaConfig,
    pop: &[Design],
    costs: &[f64],
    pool: &[usize],
    scale: f64,
    rng: &mut R,
) -> Design {
    let a = pop[tournament(costs, pool, cfg.tournament, rng)];
    let mut child = if rng.random_bool(cfg.crossover_rate) {
        let b = pop[tournament(costs, pool, cfg.tournament, rng)];
        crossover(genes, &a, &b, rng)
    } else {
        a
    };
    mutate(genes, cfg, &mut child, scale, rng);
    child
}

/// The member of `pool` with the lowest cost among `k` drawn with replacement (first drawn
/// wins ties).
fn tournament<R: Rng>(costs: &[f64], pool: &[usize], k: usize, rng: &mut R) -> usize {
    let mut best = pool[rng.random_range(0..pool.len())];
    for _ in 1..k {
        let i = pool[rng.random_range(0..pool.len())];
        if costs[i] < costs[best] {
            best = i;
        }
    }
    best
}

/// BLX-α blend factor range: a child's value lies in `[a − α·d, b + α·d]`.
const BLEND_ALPHA: f64 = 0.25;

/// One child of parents `a` and `b`: one parent's bank, a picked or blended count, blended
/// thresholds, either parent's generator; repaired.
fn crossover<R: Rng>(genes: &Genes, a: &Design, b: &Design, rng: &mut R) -> Design {
    let (first, other) = if rng.random_bool(0.5) { (a, b) } else { (b, a) };
    let mut child = *first;
    if first.bank == other.bank {
        let n = blend(f64::from(first.banks), f64::from(other.banks), rng).round();
        child.banks = n.max(0.0) as u32;
    }
    child.soc_low = blend(first.soc_low, other.soc_low, rng);
    child.soc_high = blend(first.soc_high, other.soc_high, rng);
    if genes.has_generator_gene() && rng.random_bool(0.5) {
        child.generator = other.generator;
    }
    genes.repair(&mut child);
    child
}

/// A BLX-α blend of `x` and `y`.
fn blend<R: Rng>(x: f64, y: f64, rng: &mut R) -> f64 {
    let u = -BLEND_ALPHA + (1.0 + 2.0 * BLEND_ALPHA) * rng.random::<f64>();
    x + u * (y - x)
}

/// Mutates `d` in place: maybe another bank, maybe another generator, then count and
/// thresholds gene by gene; repaired after each operator.
fn mutate<R: Rng>(genes: &Genes, cfg: &GaConfig, d: &mut Design, scale: f64, rng: &mut R) {
    let space = genes.space;
    if space.banks.len() > 1 && rng.random_bool(cfg.bank_switch) {
        switch_bank(space, d, rng);
    }
    if genes.has_generator_gene() && rng.random_bool(cfg.generator_switch) {
        genes.switch_generator(d, rng);
    }
    let bb = *bounds(space, d);
    if rng.random_bool(cfg.mutation_rate) {
        step_count(&bb, d, scale, rng);
    }
    let sigma = scale * threshold_range(&bb);
    if rng.random_bool(cfg.mutation_rate) {
        d.soc_low += sigma * gauss(rng);
    }
    if rng.random_bool(cfg.mutation_rate) {
        d.soc_high += sigma * gauss(rng);
    }
    genes.repair(d);
}
