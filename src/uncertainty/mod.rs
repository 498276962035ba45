//! Uncertainty and sensitivity of the RAPS verdict: which assumptions the answer hangs on,
//! and the odds.
//!
//! - [`dist`]: parameter distributions (uniform, normal with optional truncation,
//!   triangular) on any parameter path, prices included, from a documented TOML file;
//! - [`mc`]: Monte Carlo over scenarios × designs in bulk (multi-case evaluator calls in
//!   chunks; price-only scenarios reuse one simulation);
//! - [`sens`]: one-at-a-time sensitivities (tornado) and break-even values;
//! - [`report`]: the summary, JSON, CSV and a report folder with a plain-language verdict.
//!
//! [`analyse`] runs it all. Designs ([`DesignChoice`]): a list, a grid, the grid's per-bank
//! optima at nominal, or random designs. Per design: the distribution of total saving and
//! payback over the scenarios, P(payback ≤ horizon), P(feasible). The robust designs are
//! chosen among designs feasible in at least [`Request::min_feasible_share`] of the
//! scenarios (all designs when none is): best expected saving, and best CVaR — the mean
//! of the worst [`Request::cvar_share`] of savings. A scenario where a design is infeasible
//! counts its saving as computed; for the payback it is its own category (counted, with the
//! flags that made it so), neither paying back nor not.

pub mod dist;
pub mod mc;
pub mod report;
pub mod sens;

use crate::cycle::{DriveCycle, ServiceLoad};
use crate::design::Design;
use crate::eval::Evaluator;
use crate::nonfinite;
use crate::params::ParamSources;
use crate::progress::Progress;
use crate::sweep::GridRequest;
use dist::ParamDist;
use mc::{McConfig, Nominal, Outcomes};
use serde::Serialize;
use std::time::Instant;

/// Why an uncertainty analysis could not be done.
#[derive(Debug, thiserror::Error)]
pub enum UncertaintyError {
    #[error(transparent)]
    Input(#[from] crate::error::InputError),
    #[error(transparent)]
    Eval(#[from] crate::eval::EvalError),
    #[error(transparent)]
    Fs(#[from] crate::fsio::FsError),
    #[error("plot: {0}")]
    Plot(#[from] crate::report::plots::PlotError),
    #[error("{0}")]
    Problem(String),
}

/// Which designs the scenarios are run on.
#[derive(Debug, Clone, PartialEq)]
pub enum DesignChoice {
    List(Vec<Design>),
    /// Every design of a grid.
    Grid(GridRequest),
    /// The best feasible design of each bank on the grid, at nominal parameters.
    PerBankOptima(GridRequest),
    /// `count` random designs (design::random_designs).
    Random {
        count: usize,
        extra_banks: u32,
        seed: u64,
    },
}

/// What to analyse.
#[derive(Debug, Clone)]
pub struct Request {
    pub sources: ParamSources,
    pub cycle: DriveCycle,
    pub service: ServiceLoad,
    pub dists: Vec<ParamDist>,
    pub designs: DesignChoice,
    /// The grid whose optimum at nominal parameters is the nominal optimum (added to the
    /// designs when they lack it).
    pub optimum_grid: GridRequest,
    pub mc: McConfig,
    /// The parameter behind the idle-rate break-even, and its scan range.
    pub idle_param: String,
    pub idle_bracket: Option<(f64, f64)>,
    /// Percentiles of the one-at-a-time sensitivities (0.1, 0.9).
    pub oat_quantiles: (f64, f64),
    /// Share of worst scenarios in the CVaR (0.1).
    pub cvar_share: f64,
    /// Robust designs are picked among designs feasible in at least this share (0.9).
    pub min_feasible_share: f64,
}

/// Statistics of one design over the scenarios.
#[derive(Debug, Clone, Serialize)]
pub struct DesignStats {
    pub design: String,
    pub bank: String,
    pub nominal_total_saving_money: f64,
    #[serde(with = "nonfinite")]
    pub nominal_payback_years: f64,
    pub nominal_feasible: bool,
    pub mean_total_saving_money: f64,
    pub sd_total_saving_money: f64,
    /// Total saving at the 5, 10, 25, 50, 75, 90, 95 % quantiles.
    pub quantiles_total_saving_money: [f64; 7],
    pub cvar_total_saving_money: f64,
    /// Mean NPV at the scenarios' discount rates, and its 10, 50, 90 % quantiles.
    pub mean_npv_money: f64,
    pub quantiles_npv_money: [f64; 3],
    /// Share of the scenarios in which the design is feasible and pays back within the
    /// scenario's horizon (infeasible scenarios are their own category, not counted here).
    pub p_payback_within_horizon: f64,
    /// Net payback at the 10, 50, 90 % quantiles over the feasible scenarios (infinite where
    /// it never pays back; all infinite when no scenario is feasible).
    #[serde(with = "nonfinite::vec")]
    pub quantiles_payback_years: Vec<f64>,
    pub p_feasible: f64,
    /// Scenarios in which the design is infeasible, and how many of them raise each flag
    /// (`soc_floor`, `overload`, …; a scenario may raise several).
    pub infeasible_scenarios: u64,
    pub infeasible_by_flag: std::collections::BTreeMap<String, u64>,
}

/// The quantile levels of [`DesignStats::quantiles_total_saving_money`].
pub const LEVELS: [f64; 7] = [0.05, 0.1, 0.25, 0.5, 0.75, 0.9, 0.95];

/// Linear-interpolation quantile of sorted values (infinite neighbours give infinity).
pub fn quantile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let h = q.clamp(0.0, 1.0) * (sorted.len() - 1) as f64;
    let (i, f) = (h.floor() as usize, h.fract());
    let (a, b) = (sorted[i], sorted[(i + 1).min(sorted.len() - 1)]);
    if f == 0.0 {
        a
    } else if a.is_infinite() || b.is_infinite() {
        b.max(a)
    } else {
        a + f * (b - a)
    }
}

/// Mean of the worst `share` of values (at least one).
pub fn cvar(values: &[f64], share: f64) -> f64 {
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    let k = ((share * v.len() as f64).ceil() as usize).clamp(1, v.len().max(1));
    v[..k].iter().sum::<f64>() / k as f64
}

/// The result of an analysis.
#[derive(Debug, Clone, Serialize)]
pub struct Analysis {
    /// The currency and price year of every amount (`CAD-2016`).
    pub currency: crate::econ::Money,
    pub cycle: String,
    pub service: String,
    pub vehicle: String,
    pub scenarios: usize,
    pub seed: u64,
    pub price_only: bool,
    pub params: Vec<ParamDist>,
    pub designs: Vec<DesignStats>,
    /// Indices into `designs`.
    pub nominal_optimum: usize,
    pub best_expected: usize,
    pub best_cvar: usize,
    pub cvar_share: f64,
    pub sensitivities: Vec<sens::Sensitivity>,
    pub break_even: sens::BreakEven,
    pub verdict: String,
    pub evaluator_calls: usize,
    pub backend: String,
    pub seconds_monte_carlo: f64,
    pub seconds_total: f64,
    /// Scenario values `[scenario][parameter]` and outcomes, for the CSV and figures.
    #[serde(skip)]
    pub values: Vec<Vec<f64>>,
    #[serde(skip)]
    pub outcomes: Outcomes,
}

fn resolve_designs(
    choice: &DesignChoice,
    nominal_case: &crate::sim::Case,
    evaluator: &mut dyn Evaluator,
) -> Result<Vec<Design>, UncertaintyError> {
    let p = &nominal_case.params;
    let grid = |g: &GridRequest| {
        g.grid(
            &p.banks,
            p.economics.battery_tax,
            nominal_case.peak_service_w,
        )
    };
    Ok(match choice {
        DesignChoice::List(l) => l.clone(),
        DesignChoice::Random {
            count,
            extra_banks,
            seed,
        } => crate::design::random_designs(
            &p.banks,
            nominal_case.peak_service_w,
            *count,
            *extra_banks,
            *seed,
        ),
        DesignChoice::Grid(g) => {
            let gr = grid(g)?;
            if gr.total > 100_000 {
                return Err(UncertaintyError::Problem(format!(
                    "the grid has {} designs; at most 100000 go into a Monte Carlo: use a coarser --grid-step",
                    gr.total
                )));
            }
            gr.designs(0..gr.total)
        }
        DesignChoice::PerBankOptima(g) => per_bank_optima(&grid(g)?, nominal_case, evaluator)?
            .into_iter()
            .flatten()
            .map(|b| b.1)
            .collect(),
    })
}

/// Outcomes (scenario × design cells) an analysis may hold in memory: each keeps a saving, a
/// NPV, payback, flags and a feasibility flag (29 bytes), so 5·10⁷ cells are about 1.5 GB.
pub const MAX_OUTCOMES: u64 = 50_000_000;

/// Refuses, before any work, a scenario × design product that would not fit in memory.
pub fn check_size(scenarios: usize, designs: usize) -> Result<(), UncertaintyError> {
    let cells = scenarios as u64 * designs as u64;
    if cells > MAX_OUTCOMES {
        return Err(UncertaintyError::Problem(format!(
            "{scenarios} scenarios × {designs} designs = {cells} outcomes ({:.1} GB) is more than the {MAX_OUTCOMES} ({:.2} GB) an analysis holds in memory: give fewer --scenarios or fewer designs (a coarser --grid-step, or the per-bank optima)",
            cells as f64 * 29e-9,
            MAX_OUTCOMES as f64 * 29e-9
        )));
    }
    Ok(())
}

/// The best feasible design (lowest J) of each bank on grid `gr` at nominal parameters, with
/// its J; the first in grid order on a tie.
fn per_bank_optima(
    gr: &crate::sweep::Grid,
    nominal_case: &crate::sim::Case,
    evaluator: &mut dyn Evaluator,
) -> Result<Vec<Option<(f64, Design)>>, UncertaintyError> {
    let mut best: Vec<Option<(f64, Design)>> = vec![None; nominal_case.params.banks.bank.len()];
    let mut i = 0;
    while i < gr.total {
        let ds = gr.designs(i..(i + 16384).min(gr.total));
        for e in evaluator.evaluate(nominal_case, &ds)? {
            if e.feasible && best[e.design.bank].is_none_or(|b| e.costs.objective < b.0) {
                best[e.design.bank] = Some((e.costs.objective, e.design));
            }
        }
        i += 16384;
    }
    Ok(best)
}

/// The grid's optimum at nominal parameters: the lowest J of any feasible design of
/// `optimum_grid` (the first bank's on a tie); `None` when no design of it is feasible.
pub fn grid_optimum(
    optimum_grid: &GridRequest,
    nominal_case: &crate::sim::Case,
    evaluator: &mut dyn Evaluator,
) -> Result<Option<Design>, UncertaintyError> {
    let p = &nominal_case.params;
    let gr = optimum_grid.grid(
        &p.banks,
        p.economics.battery_tax,
        nominal_case.peak_service_w,
    )?;
    Ok(per_bank_optima(&gr, nominal_case, evaluator)?
        .into_iter()
        .flatten()
        .fold(None, |acc: Option<(f64, Design)>, b| match acc {
            Some(a) if a.0 <= b.0 => Some(a),
            _ => Some(b),
        })
        .map(|b| b.1))
}

/// Runs the Monte Carlo, the sensitivities and the break-even values.
// long: the analysis in order (Monte Carlo, optimum, sensitivities, break-evens) over one evaluator
// and grid.
pub fn analyse(
    req: &Request,
    evaluator: &mut dyn Evaluator,
    progress: &mut dyn Progress,
) -> Result<Analysis, UncertaintyError> {
    let t0 = Instant::now();
    if req.dists.is_empty() {
        return Err(UncertaintyError::Problem("no uncertain parameter".into()));
    }
    if req.mc.scenarios == 0 || req.mc.scenarios > 1_000_000 {
        return Err(crate::error::InputError::value(
            "--scenarios",
            format!(
                "expected 1 to 1000000 scenarios, found {}",
                req.mc.scenarios
            ),
        )
        .into());
    }
    let case = mc::nominal_case(&req.sources, req.cycle.clone(), req.service.clone())?;
    progress.stage("choosing designs", None);
    let mut designs = resolve_designs(&req.designs, &case, evaluator)?;
    let optimum = grid_optimum(&req.optimum_grid, &case, evaluator)?;
    if let Some(o) = optimum
        && !designs.contains(&o)
    {
        designs.push(o);
    }
    if designs.is_empty() {
        return Err(UncertaintyError::Problem(
            "no designs to analyse (no feasible design on the grid?)".into(),
        ));
    }
    check_size(req.mc.scenarios, designs.len())?;
    let nominal = Nominal::new(case, &designs, evaluator)?;
    let values = mc::draw(&req.dists, req.mc.scenarios, req.mc.seed);
    let t_mc = Instant::now();
    let out = mc::run(
        &req.sources,
        &nominal,
        &req.dists,
        &values,
        &designs,
        evaluator,
        &req.mc,
        progress,
    )?;
    let seconds_monte_carlo = t_mc.elapsed().as_secs_f64();
    let cat = &nominal.case.params.banks;
    let n = out.scenarios() as f64;
    let stats: Vec<DesignStats> = (0..designs.len())
        .map(|d| {
            let s = out.savings_of(d);
            let mut sorted = s.clone();
            sorted.sort_by(f64::total_cmp);
            let mean = s.iter().sum::<f64>() / n;
            let sd =
                (s.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0).max(1.0)).sqrt();
            let cell = |k: usize| k * out.designs + d;
            let feasible: Vec<usize> = (0..out.scenarios())
                .filter(|&k| out.feasible[cell(k)])
                .collect();
            let within = feasible
                .iter()
                .filter(|&&k| out.payback_years[cell(k)] <= out.horizon_years[k])
                .count() as f64
                / n;
            let mut pb: Vec<f64> = feasible
                .iter()
                .map(|&k| out.payback_years[cell(k)])
                .collect();
            if pb.is_empty() {
                pb.push(f64::INFINITY);
            }
            pb.sort_by(f64::total_cmp);
            let mut npv: Vec<f64> = (0..out.scenarios())
                .map(|k| out.npv_money[cell(k)])
                .collect();
            let mean_npv = npv.iter().sum::<f64>() / n;
            npv.sort_by(f64::total_cmp);
            let mut by_flag = std::collections::BTreeMap::new();
            for k in 0..out.scenarios() {
                let bits = out.flags[cell(k)];
                if !out.feasible[cell(k)] {
                    for name in crate::sim::flag::names(bits)
                        .split('|')
                        .filter(|n| !n.is_empty())
                    {
                        *by_flag.entry(name.to_string()).or_insert(0u64) += 1;
                    }
                }
            }
            let feas = feasible.len() as f64 / n;
            let e = &nominal.evals[d];
            DesignStats {
                design: designs[d].label(cat),
                bank: cat.bank[designs[d].bank].name.clone(),
                nominal_total_saving_money: e.costs.total_saving,
                nominal_payback_years: e.costs.net_payback_years,
                nominal_feasible: e.feasible,
                mean_total_saving_money: mean,
                sd_total_saving_money: sd,
                quantiles_total_saving_money: LEVELS.map(|q| quantile(&sorted, q)),
                cvar_total_saving_money: cvar(&s, req.cvar_share),
                mean_npv_money: mean_npv,
                quantiles_npv_money: [0.1, 0.5, 0.9].map(|q| quantile(&npv, q)),
                p_payback_within_horizon: within,
                quantiles_payback_years: [0.1, 0.5, 0.9]
                    .iter()
                    .map(|q| quantile(&pb, *q))
                    .collect(),
                p_feasible: feas,
                infeasible_scenarios: (out.scenarios() - feasible.len()) as u64,
                infeasible_by_flag: by_flag,
            }
        })
        .collect();
    let pick = |key: &dyn Fn(&DesignStats) -> f64, among: &dyn Fn(&DesignStats) -> bool| -> usize {
        let any = stats.iter().any(among);
        (0..stats.len())
            .filter(|&i| !any || among(&stats[i]))
            .max_by(|&a, &b| key(&stats[a]).total_cmp(&key(&stats[b])))
            .unwrap_or(0)
    };
    let robust = |s: &DesignStats| s.p_feasible >= req.min_feasible_share;
    // The grid's optimum; without a feasible design on the grid, the best analysed one.
    let nominal_optimum = match optimum.and_then(|o| designs.iter().position(|d| *d == o)) {
        Some(i) => i,
        None => pick(&|s| s.nominal_total_saving_money, &|s| s.nominal_feasible),
    };
    let best_expected = pick(&|s| s.mean_total_saving_money, &robust);
    let best_cvar = pick(&|s| s.cvar_total_saving_money, &robust);
    progress.stage("sensitivities and break-even values", None);
    let sensitivities = sens::one_at_a_time(
        &req.sources,
        &nominal,
        &req.dists,
        nominal_optimum,
        req.oat_quantiles,
        evaluator,
        progress,
    )?;
    let idle_nominal = crate::params::paths::value_of(&nominal.case.params, &req.idle_param)?;
    // Default scan range: the distribution's range widened to ¼–6× nominal, so the
    // break-even shows even when it lies outside what the distribution allows.
    let wide = (0.25 * idle_nominal, 6.0 * idle_nominal.max(1e-9));
    let bracket = req.idle_bracket.unwrap_or_else(|| {
        match req.dists.iter().find(|d| d.path == req.idle_param) {
            Some(d) => (
                d.dist.quantile(0.0).max(-1e12).min(wide.0),
                d.dist.quantile(1.0).min(1e12).max(wide.1),
            ),
            None => wide,
        }
    });
    let break_even = sens::break_even(
        &req.sources,
        &nominal,
        &nominal.evals[nominal_optimum],
        &req.idle_param,
        bracket,
        evaluator,
    )?;
    let mut a = Analysis {
        currency: nominal.case.params.economics.money(),
        cycle: nominal.case.cycle.name.clone(),
        service: nominal.case.service.name.clone(),
        vehicle: nominal.case.params.vehicle.name.clone(),
        scenarios: out.scenarios(),
        seed: req.mc.seed,
        price_only: req.dists.iter().all(|d| d.price_only),
        params: req.dists.clone(),
        designs: stats,
        nominal_optimum,
        best_expected,
        best_cvar,
        cvar_share: req.cvar_share,
        sensitivities,
        break_even,
        verdict: String::new(),
        evaluator_calls: out.evaluator_calls,
        backend: evaluator.describe(),
        seconds_monte_carlo,
        seconds_total: 0.0,
        values,
        outcomes: out,
    };
    a.verdict = report::verdict(&a);
    a.seconds_total = t0.elapsed().as_secs_f64();
    Ok(a)
}
