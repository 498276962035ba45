//! `raps fleet run MANIFEST --out DIR`: the fleet analyses and their report.
//!
//! Before any computation it checks that `--out` may receive a report (absent, empty, or an
//! earlier fleet report, replaced atomically), the manifest, every flag and the grid for
//! every vehicle; then it locks `--out`, reads every day (a bad log fails here), evaluates
//! (or reads a merged `raps fleet sweep`), analyses and writes the report.

use crate::progress::Bar;
use crate::{BackendArg, evaluator, print_notices};
use anyhow::Result;
use clap::Args;
use raps::fleet::analysis::refine::RefineConfig;
use raps::fleet::analysis::search::Search;
use raps::fleet::analysis::{self, AnalysisConfig, Evaluate, FleetStudy, Source};
use raps::fleet::designs::FleetDesigns;
use raps::fleet::engine::EngineConfig;
use raps::fleet::{Fleet, survey};
use raps::fsio::OutputLock;
use raps::sweep::GridRequest;
use std::path::PathBuf;

/// The fleet grid (the case study's by default).
#[derive(Debug, Clone, Args)]
pub struct GridArgs {
    /// Banks (repeatable, each once; default the whole catalogue).
    #[arg(long = "bank", id = "bank", value_name = "NAME")]
    pub banks: Vec<String>,
    /// Threshold step of the grid (the study's default).
    #[arg(long, default_value_t = 0.02, allow_negative_numbers = true)]
    pub soc_step: f64,
    /// Battery budget that sets each bank's largest count, in the economics' currency (tax
    /// included).
    #[arg(long, default_value_t = 5000.0, allow_negative_numbers = true)]
    pub battery_budget: f64,
    /// Largest bank count of every bank (instead of the battery budget's).
    #[arg(long)]
    pub banks_max: Option<u32>,
}

impl GridArgs {
    pub fn request(&self) -> GridRequest {
        GridRequest {
            banks: self.banks.clone(),
            soc_step: self.soc_step,
            battery_budget_money: self.battery_budget,
            banks_max: self.banks_max,
            ..GridRequest::default()
        }
    }
}

/// `--search`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum SearchArg {
    Certified,
    Exhaustive,
}

/// How the evaluation runs.
#[derive(Debug, Clone, Args)]
pub struct EvalArgs {
    /// Evaluator backend.
    #[arg(long, value_enum, default_value_t = BackendArg::Auto)]
    pub backend: BackendArg,
    /// CPU threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Days turned into cases at a time (their step tables are in memory together).
    #[arg(long, default_value_t = 16)]
    pub days_per_call: usize,
    /// Most (day, design) pairs per evaluator call.
    #[arg(long, default_value_t = 65_536)]
    pub pairs_per_call: usize,
}

impl EvalArgs {
    pub fn engine(&self) -> EngineConfig {
        EngineConfig {
            days_per_call: self.days_per_call,
            pairs_per_call: self.pairs_per_call,
        }
    }
}

#[derive(Debug, Args)]
pub struct RunArgs {
    /// The fleet manifest (TOML; fleets/README.md).
    pub manifest: PathBuf,
    /// Report folder (report.md, report.html, figures/, params.json, CSVs). It must be new,
    /// empty, or an earlier fleet report, which is replaced atomically.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Analyse the rows of a finished `raps fleet sweep` (merged, or a single whole-fleet
    /// shard) of the same manifest and grid instead of evaluating.
    #[arg(long, value_name = "FILE.csv")]
    pub sweep: Option<PathBuf>,
    /// Share of a vehicle's days a design must be feasible on, in (0, 1].
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    pub feasible_share: f64,
    /// Capex–saving options per vehicle for the budget plan (1 to 255).
    #[arg(long = "plan-options", default_value_t = 6, value_name = "N")]
    pub options: usize,
    /// Capital budget, in the economics' currency (default: the manifest's
    /// `capital_budget_money`).
    #[arg(long, value_name = "MONEY", allow_negative_numbers = true)]
    pub budget: Option<f64>,
    /// Refine each vehicle's optimum by GA and SA over all its days (holds one vehicle's
    /// days in memory at a time).
    #[arg(long)]
    pub refine: bool,
    /// Seed of GA and SA.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Idle shutdown delays searched with the designs, s, comma-separated: each vehicle's
    /// optimum at each delay, and the delay to set it to (one more run of the analyses per
    /// delay). Default `off`: every vehicle at its own delay
    /// (`vehicle.control.idle_shutdown_delay_s`), which is always a candidate.
    #[arg(long, value_name = "S,...|off")]
    pub shutdown_delays: Option<String>,
    /// Print the analyses (verdict, per-vehicle optima, standard pack, totals, budget plan)
    /// as JSON on stdout.
    #[arg(long)]
    pub json: bool,
    /// Override one parameter of every vehicle or of the economics, e.g.
    /// `economics.years=7` or `vehicle.engine.restart_idle_s=2` (repeatable; the paths of
    /// `raps simulate --set`).
    #[arg(long = "set", value_name = "PATH=VALUE")]
    pub set: Vec<String>,
    /// Fuel price of every fuel, per litre in the economics' currency (instead of the
    /// manifest's; shorthand for --set economics.fuel_price_per_l=…).
    #[arg(long, value_name = "MONEY", allow_negative_numbers = true)]
    pub fuel_price: Option<f64>,
    /// Electricity price, per kWh (shorthand for --set economics.electricity_price_per_kwh=…).
    #[arg(long, value_name = "MONEY", allow_negative_numbers = true)]
    pub electricity_price: Option<f64>,
    /// How the grid is searched: `certified` (bounds rule out what cannot win; the report
    /// states why the result is exact) or `exhaustive` (every design on every day).
    #[arg(long, value_enum, default_value_t = SearchArg::Certified)]
    pub search: SearchArg,
    /// What the designs are ranked by: `j`, the thesis' undiscounted cost over the horizon
    /// (minimised), or `npv`, the net present value at economics.discount_rate (maximised:
    /// the analyses minimise −NPV). It picks each vehicle's optimum, the standard pack, the
    /// frontiers and the budget plan (the plan then maximises the fleet's NPV).
    #[arg(long, default_value = "j", value_name = "j|npv", value_parser = crate::study::parse_objective)]
    pub objective: raps::optim::Objective,
    #[command(flatten)]
    pub grid: GridArgs,
    #[command(flatten)]
    pub eval: EvalArgs,
}

impl RunArgs {
    pub fn config(&self) -> AnalysisConfig {
        AnalysisConfig {
            grid: self.grid.request(),
            feasible_share: self.feasible_share,
            options: self.options,
            refine: self.refine.then(|| {
                let d = RefineConfig::default();
                RefineConfig {
                    ga: d.ga.with_seed(self.seed),
                    sa: d.sa.with_seed(self.seed),
                }
            }),
            refined: self.refine,
            budget_money: self.budget,
            engine: self.eval.engine(),
            search: match self.search {
                SearchArg::Certified => Search::Certified,
                SearchArg::Exhaustive => Search::Exhaustive,
            },
            objective: self.objective,
        }
    }
}

pub fn run(a: &RunArgs) -> Result<()> {
    raps::report::fleet::check_out(&a.out)?;
    let mut fleet = Fleet::load(&a.manifest)?;
    let flags = crate::price_flags(a.fuel_price, a.electricity_price);
    if a.sweep.is_some() && !(a.set.is_empty() && flags.is_empty()) {
        anyhow::bail!(
            "--set and price flags change the evaluation: they cannot apply to the rows of a --sweep file (give them to a run without --sweep)"
        );
    }
    raps::fleet::overrides::apply(&mut fleet, &a.set, &flags)?;
    let cfg = a.config();
    cfg.check()?;
    if a.refine && a.sweep.is_some() {
        anyhow::bail!("--refine evaluates designs: it cannot run on a --sweep file");
    }
    let delays = crate::study::parse_shutdown_delays(a.shutdown_delays.as_deref())?;
    if a.sweep.is_some() && delays.as_ref().is_some_and(|d| !d.is_empty()) {
        anyhow::bail!(
            "--shutdown-delays evaluates designs at each delay: it cannot run on a --sweep file"
        );
    }
    let designs = FleetDesigns::new(&fleet, &cfg.grid)?;
    let _lock = OutputLock::acquire(&a.out)?;
    for note in raps::fsio::clean_stale(&a.out)? {
        crate::say::note(note);
    }
    raps::report::fleet::check_out(&a.out)?;
    let mut bar = Bar::new("design-days");
    let survey = survey::survey(&fleet, &mut bar)?;
    bar.finish();
    crate::say!(
        "{}: {} vehicle entries ({} vehicles), {} days; grid of {} designs",
        fleet.file,
        fleet.vehicles.len(),
        fleet.weighted_vehicles(),
        survey.days,
        designs.grid.total
    );
    let study = match &a.sweep {
        Some(p) => {
            let mut src =
                raps::fleet::sweep_source::SweepSource::open(p, &fleet, &survey, &cfg.grid)?;
            analyse(&fleet, &survey, &cfg, &mut src, &mut bar)?
        }
        None => {
            let mut ev = evaluator(a.eval.backend, a.eval.threads)?;
            let mut src = Evaluate {
                evaluator: ev.as_mut(),
                cfg: cfg.engine,
            };
            let s = match delays.filter(|d| !d.is_empty()) {
                None => analyse(&fleet, &survey, &cfg, &mut src, &mut bar)?,
                Some(d) => {
                    let (set, found) =
                        analysis::delay::choose(&fleet, &d, &cfg, &mut src, &mut bar)?;
                    let survey = survey::survey(&set, &mut bar)?;
                    let mut s = analyse(&set, &survey, &cfg, &mut src, &mut bar)?;
                    s.delays = Some(found);
                    s
                }
            };
            print_notices(ev.as_mut());
            s
        }
    };
    // Read from a sweep file, nothing was evaluated: no evaluation rate to give.
    let rate = match &a.sweep {
        Some(_) => String::new(),
        None => format!(
            ", {} of evaluation",
            crate::say::rate(
                study.stats.design_steps as f64 / study.stats.eval_seconds.max(1e-9),
                "design-steps"
            )
        ),
    };
    let generated = format!(
        "Generated by raps {} from `{}` on {} in {:.1} s: {} design-days{rate}.",
        env!("CARGO_PKG_VERSION"),
        a.manifest.display(),
        study.source,
        study.seconds,
        raps::report::format::number(study.stats.pairs as f64, 0),
    );
    raps::report::fleet::write(&study, &generated, &a.out)?;
    crate::say!("{generated}");
    let verdict = match raps::report::fleet::verdict::verdict(&study) {
        raps::report::doc::Block::Callout(t) => t.replace("**", ""),
        _ => String::new(),
    };
    if a.json {
        let doc = serde_json::json!({
            "verdict": verdict,
            "report": a.out.display().to_string(),
            "study": study,
        });
        println!("{}", serde_json::to_string_pretty(&doc)?);
    } else {
        println!("{}", verdict.lines().next().unwrap_or(""));
    }
    crate::say!("wrote {}/report.md and report.html", a.out.display());
    Ok(())
}

fn analyse(
    fleet: &Fleet,
    survey: &survey::Survey,
    cfg: &AnalysisConfig,
    src: &mut dyn Source,
    bar: &mut Bar,
) -> Result<FleetStudy> {
    let s = analysis::run(fleet, survey, cfg, src, bar)?;
    bar.finish();
    Ok(s)
}
