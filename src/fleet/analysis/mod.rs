//! The fleet analyses over bulk multi-case evaluation ([`run`] → [`FleetStudy`]):
//!
//! 1. **Per-vehicle optimum** ([`vehicle`]): every design of the fleet grid within the
//!    vehicle's bounds, with every generator option it offers, on every one of its days; the
//!    design with the lowest mean cost of the chosen objective ([`AnalysisConfig::objective`]:
//!    J, or −NPV) that is feasible on the stated share of days. Optionally refined by GA and
//!    SA ([`refine`]). The standard pack, the frontiers and the budget plan maximise the
//!    objective's value (the saving, or the NPV; [`vehicle::reference`]).
//! 2. **Fleet-standard design** ([`standard`]): the pack that saves the fleet the most when
//!    fitted wherever it pays, and what standardising costs against the per-vehicle optima.
//! 3. **Fleet totals** ([`totals`]): fuel, CO₂, capex, savings and paybacks for the
//!    per-vehicle optima, the standard design and the plan under the budget.
//! 4. **Retrofit order under the budget** ([`knapsack`]): which vehicles first, and the
//!    saving-vs-capex curve.
//! 5. **Break-even fuel price** of each vehicle's optimum ([`crate::econ::Economics::break_even_fuel_price`]).
//! 6. Optionally, **which shutdown delay to set** on each vehicle ([`delay`]): the analyses at
//!    each candidate delay, then once more at the delays chosen.
//!
//! Evaluations come from a [`Source`]: the engine on an evaluator ([`Evaluate`]), or the
//! rows of a merged fleet sweep ([`crate::fleet::sweep_source::SweepSource`]). Days are streamed
//! and each vehicle's sums are dropped once it is complete ([`acc`]).

pub mod acc;
pub mod delay;
pub mod knapsack;
pub mod refine;
pub mod search;
pub mod standard;
pub mod totals;
pub mod vehicle;

use super::designs::{DesignSet, FleetDesigns, Single};
use super::engine::{self, Consumer, EngineConfig, EngineStats, Layout};
use super::survey::Survey;
use super::{Fleet, FleetError};
use crate::error::InputError;
use crate::eval::Evaluator;
use crate::optim::Objective;
use crate::progress::Progress;
use crate::sweep::GridRequest;
use search::{Certificate, Search};
use serde::Serialize;
use standard::Standard;
use std::time::Instant;
use vehicle::VehicleResult;

/// What the analyses run with.
#[derive(Debug, Clone, Serialize)]
pub struct AnalysisConfig {
    /// The fleet grid (the study's by default: 0.02 SOC steps, a $5000 battery budget).
    pub grid: GridRequest,
    /// Share of a vehicle's days a design must be feasible on, in (0, 1].
    pub feasible_share: f64,
    /// Capex–saving options per vehicle for the knapsack.
    pub options: usize,
    /// Refine each optimum with GA and SA.
    #[serde(skip)]
    pub refine: Option<refine::RefineConfig>,
    pub refined: bool,
    /// The capital budget, $, replacing the manifest's.
    pub budget_money: Option<f64>,
    pub engine: EngineConfig,
    /// How the grid is searched (certified: bounds and refinement; exhaustive: every design).
    pub search: Search,
    /// What designs are ranked by (`--objective`): J (the default, not written) or the NPV.
    #[serde(skip_serializing_if = "Objective::is_j")]
    pub objective: Objective,
}

impl Default for AnalysisConfig {
    fn default() -> Self {
        AnalysisConfig {
            grid: GridRequest::default(),
            feasible_share: 1.0,
            options: 6,
            refine: None,
            refined: false,
            budget_money: None,
            engine: EngineConfig::default(),
            search: Search::default(),
            objective: Objective::J,
        }
    }
}

impl AnalysisConfig {
    /// Checks the settings; an error names the flag.
    pub fn check(&self) -> Result<(), InputError> {
        self.grid.check()?;
        let s = self.feasible_share;
        if !(s.is_finite() && s > 0.0 && s <= 1.0) {
            return Err(InputError::value(
                "--feasible-share",
                format!("expected a share in (0, 1], found {s}"),
            ));
        }
        if !(1..=255).contains(&self.options) {
            return Err(InputError::value(
                "--plan-options",
                format!(
                    "expected 1 to 255 options per vehicle, found {}",
                    self.options
                ),
            ));
        }
        if let Some(b) = self.budget_money
            && !(b.is_finite() && (0.0..=1e12).contains(&b))
        {
            return Err(InputError::value(
                "--budget",
                format!("expected a budget in [0, 1e12] $, found {b}"),
            ));
        }
        if self.engine.days_per_call == 0 || self.engine.days_per_call > 4096 {
            return Err(InputError::value(
                "--days-per-call",
                format!("expected 1 to 4096, found {}", self.engine.days_per_call),
            ));
        }
        if self.engine.pairs_per_call == 0 || self.engine.pairs_per_call > 1 << 26 {
            return Err(InputError::value(
                "--pairs-per-call",
                format!(
                    "expected 1 to {}, found {}",
                    1u64 << 26,
                    self.engine.pairs_per_call
                ),
            ));
        }
        if let Some(r) = &self.refine {
            r.ga.validate()
                .map_err(|e| InputError::value("--refine", e.to_string()))?;
            r.sa.validate()
                .map_err(|e| InputError::value("--refine", e.to_string()))?;
        }
        Ok(())
    }
}

/// Where evaluations come from.
pub trait Source {
    /// What evaluates (backend and device, or the sweep file).
    fn describe(&self) -> String;
    /// Gives `consumer` every outcome of `designs` on every day, in `layout`'s order.
    fn pass(
        &mut self,
        fleet: &Fleet,
        designs: &dyn DesignSet,
        layout: &Layout,
        consumer: &mut dyn Consumer,
        progress: &mut dyn Progress,
    ) -> Result<EngineStats, FleetError>;
    /// The evaluator, for the refinement (none for a sweep file).
    fn evaluator(&mut self) -> Option<&mut dyn Evaluator> {
        None
    }
    /// Whether [`Source::pass`] takes any design set (a sweep file holds the whole grid only,
    /// so the certified search falls back to the exhaustive one on it).
    fn any_designs(&self) -> bool {
        false
    }
}

/// Evaluations by the engine on an evaluator.
pub struct Evaluate<'a> {
    pub evaluator: &'a mut dyn Evaluator,
    pub cfg: EngineConfig,
}

impl Source for Evaluate<'_> {
    fn describe(&self) -> String {
        format!("{} ({})", self.evaluator.kind(), self.evaluator.describe())
    }

    fn pass(
        &mut self,
        fleet: &Fleet,
        designs: &dyn DesignSet,
        layout: &Layout,
        consumer: &mut dyn Consumer,
        progress: &mut dyn Progress,
    ) -> Result<EngineStats, FleetError> {
        engine::run(
            fleet,
            designs,
            layout,
            0..layout.total,
            self.evaluator,
            &self.cfg,
            consumer,
            progress,
        )
    }

    fn evaluator(&mut self) -> Option<&mut dyn Evaluator> {
        Some(&mut *self.evaluator)
    }

    fn any_designs(&self) -> bool {
        true
    }
}

/// The fleet standard's J over (SOC_low, SOC_high) at its bank and count.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Landscape {
    pub bank: String,
    pub banks: u32,
    pub soc_low: Vec<f64>,
    pub soc_high: Vec<f64>,
    /// `cells[j][i]` at (`soc_low[i]`, `soc_high[j]`): the fleet's cost under the objective
    /// with RAPS where it pays, money: fleet J, or −(fleet NPV) under NPV (None: not a
    /// design; `Some(None)`: feasible on no vehicle).
    pub cells: Vec<Vec<Option<Option<f64>>>>,
}

/// The fleet's best value (saving, or NPV) over the thresholds at each (bank, count).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CountSaving {
    pub bank: String,
    pub banks: u32,
    /// Under J: the best fleet saving found, in the economics' currency (exact unless
    /// `ceiling_money` is given).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub saving_money: Option<f64>,
    /// Under NPV: the best fleet NPV found (Σ over the vehicles where it is positive).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub npv_money: Option<f64>,
    /// Where the certified search did not need this (bank, count) exactly: a ceiling on its
    /// best fleet value (the true value lies between the figure above and `ceiling_money`).
    pub ceiling_money: Option<f64>,
}

impl CountSaving {
    /// The best fleet value found: the saving under J, the NPV under NPV.
    pub fn value_money(&self) -> f64 {
        self.saving_money.or(self.npv_money).unwrap_or(0.0)
    }
}

/// Everything the fleet analyses found.
#[derive(Debug, Clone, Serialize)]
pub struct FleetStudy {
    pub name: String,
    /// The currency and price year of every amount (`CAD-2016`), and the economics preset
    /// or file they come from.
    pub currency: crate::econ::Money,
    pub economics: String,
    pub manifest: String,
    pub config: AnalysisConfig,
    pub survey: Survey,
    /// Designs in the fleet grid.
    pub grid_designs: u64,
    pub bank_names: Vec<String>,
    pub generator_names: Vec<String>,
    pub vehicles: Vec<VehicleResult>,
    pub standard: Option<Standard>,
    pub landscape: Option<Landscape>,
    pub by_count: Vec<CountSaving>,
    pub totals: totals::Totals,
    pub plan: totals::Budget,
    /// Horizon, years, and working days per year.
    pub horizon_years: f64,
    pub days_per_year: f64,
    /// Fuel price of each fuel the fleet burns, money/L.
    pub fuel_prices: Vec<(String, f64)>,
    pub electricity_money_per_kwh: f64,
    /// Under `--objective npv` (absent under J): the real discount rate and fuel-price
    /// escalation per year the NPV is at.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub discount_rate: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fuel_escalation: Option<f64>,
    /// The economics' optional capital lines every equipped vehicle pays (installation,
    /// reefer conversion, start-stop hardware, charger; those not 0), money each.
    pub capital_lines_money: Vec<(String, f64)>,
    /// What evaluated, and how fast.
    pub source: String,
    pub stats: EngineStats,
    /// What the search proves about the optima, the frontiers and the standard pack.
    pub certificate: Certificate,
    /// The shutdown delays searched and set, when they were ([`delay::choose`]).
    pub delays: Option<delay::FleetDelays>,
    pub seconds: f64,
}

/// Runs the analyses on `fleet` (surveyed as `survey`) with evaluations from `source`.
// long: one call per analysis, in report order, over the shared survey and evaluations.
pub fn run(
    fleet: &Fleet,
    survey: &Survey,
    cfg: &AnalysisConfig,
    source: &mut dyn Source,
    progress: &mut dyn Progress,
) -> Result<FleetStudy, FleetError> {
    cfg.check()?;
    let started = Instant::now();
    let designs = FleetDesigns::new(fleet, &cfg.grid)?;
    let bank_names = designs.bank_names();
    let layout = Layout::new(fleet, survey, &designs);
    let ctx = acc::Finalise {
        fleet,
        designs: &designs,
        survey,
        bank_names: &bank_names,
        share: cfg.feasible_share,
        options: cfg.options,
        objective: cfg.objective,
    };
    let designs_total: u64 = (0..fleet.vehicles.len()).map(|v| designs.count(v)).sum();
    let (mut vehicles, sums, mut stats, certificate, ceilings) = if cfg.search == Search::Certified
        && source.any_designs()
    {
        let mut pass = |d: &dyn DesignSet,
                        l: &Layout,
                        c: &mut dyn Consumer,
                        p: &mut dyn Progress| source.pass(fleet, d, l, c, p);
        let f = search::certified(fleet, survey, &designs, &ctx, &mut pass, progress)?;
        (
            f.vehicles,
            f.standard,
            f.stats,
            f.certificate,
            f.count_ceilings,
        )
    } else {
        progress.stage(
                &format!(
                    "evaluating {} design-days: {} vehicle entries, {} days, {} designs in the grid, {} generator options",
                    layout.total,
                    fleet.vehicles.len(),
                    survey.days,
                    designs.grid.total,
                    fleet.generator_names.len()
                ),
                Some(layout.total),
            );
        let mut acc = acc::Accumulator::new(
            fleet,
            &designs,
            survey,
            &bank_names,
            cfg.feasible_share,
            cfg.options,
            cfg.objective,
            designs.grid.total,
        );
        let stats = source.pass(fleet, &designs, &layout, &mut acc, progress)?;
        let vehicles = acc
            .vehicles
            .iter()
            .enumerate()
            .map(|(v, r)| {
                r.clone()
                    .unwrap_or_else(|| acc::bare_result(fleet, survey, v, designs.count(v)))
            })
            .collect();
        (
            vehicles,
            acc.standard,
            stats,
            Certificate::exhaustive(designs_total),
            Vec::new(),
        )
    };
    let standard = match sums.best() {
        None => None,
        Some(index) => {
            let single = Single {
                fleet: &designs,
                index,
            };
            let l2 = Layout::new(fleet, survey, &single);
            progress.stage("the fleet-standard design on every vehicle", Some(l2.total));
            let mut pass = acc::StandardPass::new(
                fleet,
                &single,
                survey,
                &bank_names,
                cfg.feasible_share,
                cfg.objective,
            );
            let s2 = source.pass(fleet, &single, &l2, &mut pass, progress)?;
            stats.pairs += s2.pairs;
            stats.design_steps += s2.design_steps;
            stats.calls += s2.calls;
            stats.cases += s2.cases;
            stats.eval_seconds += s2.eval_seconds;
            Some(standard::standard_of(
                fleet,
                survey,
                &designs,
                &bank_names,
                index,
                pass.vehicles,
                &vehicles,
                cfg.objective,
            ))
        }
    };
    if let Some(rc) = &cfg.refine {
        progress.stage(
            "refining each optimum with GA and SA",
            Some(vehicles.len() as u64),
        );
        for (v, res) in vehicles.iter_mut().enumerate() {
            if let (Some(best), Some(ev)) = (res.best.clone(), source.evaluator()) {
                let r = refine::refine(
                    fleet,
                    &designs,
                    &survey.vehicles[v],
                    v,
                    cfg.feasible_share,
                    cfg.objective,
                    best.rank_cost(),
                    rc,
                    ev,
                )?;
                if let Some(r) = &r {
                    let mut cand = res.options.clone();
                    cand.push(r.best().clone());
                    res.options = vehicle::frontier(cand, cfg.options);
                }
                res.refined = r;
            }
            progress.advance(1);
        }
    }
    let (landscape, by_count) = standard::landscapes(
        survey,
        fleet,
        &designs,
        &bank_names,
        &sums,
        standard.as_ref(),
        &ceilings,
        cfg.objective,
    );
    let budget = cfg.budget_money.or(fleet.economics.capital_budget_money);
    let plan = totals::budget(&vehicles, budget, cfg.objective);
    let totals = totals::totals(fleet, &vehicles, standard.as_ref(), &plan, cfg.objective);
    Ok(FleetStudy {
        name: fleet.name.clone(),
        currency: fleet.economics.base.money(),
        economics: fleet.economics.base_name.clone(),
        manifest: fleet.file.clone(),
        config: AnalysisConfig {
            refined: cfg.refine.is_some(),
            ..cfg.clone()
        },
        survey: survey.clone(),
        grid_designs: designs.grid.total,
        bank_names,
        generator_names: fleet.generator_names.clone(),
        vehicles,
        standard,
        landscape,
        by_count,
        totals,
        plan,
        horizon_years: fleet.economics.years,
        days_per_year: fleet.economics.days_per_year,
        fuel_prices: crate::fleet::Fuel::ALL
            .iter()
            .filter(|f| fleet.vehicles.iter().any(|v| v.fuel == **f))
            .map(|f| (f.as_str().to_string(), fleet.economics.fuel_price_per_l[f]))
            .collect(),
        electricity_money_per_kwh: fleet.economics.electricity_price_per_kwh,
        discount_rate: (!cfg.objective.is_j()).then_some(fleet.economics.base.discount_rate),
        fuel_escalation: (!cfg.objective.is_j()).then_some(fleet.economics.base.fuel_escalation),
        capital_lines_money: crate::econ::capital::named_lines(&fleet.economics.base),
        source: source.describe(),
        stats,
        certificate,
        delays: None,
        seconds: started.elapsed().as_secs_f64(),
    })
}
