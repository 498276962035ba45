//! `raps study`: the thesis case study as a headless report (the main job).
//!
//! Before any computation (and before any GPU probing) it checks the flags, the
//! parameters, the cycles and the grid, and that `--out` may receive a report: absent,
//! empty, or a raps report (replaced atomically). The output is locked (`OUT.lock`) for the
//! whole run.

use super::progress::Bar;
use super::{BackendArg, ModelArgs, evaluator, load_cycle, print_notices};
use anyhow::{Result, bail};
use clap::Args;
use raps::cycle::ServiceLoad;
use raps::eval::Backend;
use raps::fsio::OutputLock;
use raps::params::Params;
use raps::sim::Case;
use raps::study::{self, StudyConfig};
use raps::sweep::GridRequest;
use std::path::PathBuf;

#[derive(Debug, Args)]
pub struct StudyArgs {
    /// Report folder (report.md, report.html, figures/, params.json, CSVs). It must be new,
    /// empty, or an earlier raps report, which is replaced atomically; a folder raps did not
    /// write is never touched. The committed example is refreshed with
    /// `--out reports/case-study`.
    #[arg(long, default_value = "out/case-study", value_name = "DIR")]
    pub out: PathBuf,
    /// Also print the study (verdict, optima per cycle and bank, the runs of GA and SA) as
    /// JSON on stdout.
    #[arg(long)]
    pub json: bool,
    /// Drive cycles (repeatable; default industry_partner and general).
    #[arg(long = "cycle", id = "cycle", value_name = "NAME|FILE")]
    pub cycles: Vec<String>,
    /// Banks (repeatable, each once; default all).
    #[arg(long = "bank", id = "bank", value_name = "NAME")]
    pub banks: Vec<String>,
    /// Threshold step of the exhaustive grid (the same default as `raps sweep`; about 20 s
    /// on the CPU backend of a 2-core machine).
    #[arg(long, default_value_t = 0.02, allow_negative_numbers = true)]
    pub soc_step: f64,
    /// The thesis' full grid: 0.01 SOC steps instead of 0.02, about four times the designs
    /// (about a minute on the CPU backend of a 2-core machine); the same as --soc-step 0.01.
    #[arg(long, conflicts_with = "soc_step")]
    pub full: bool,
    /// Battery budget that sets each bank's largest count, in the economics' currency (tax
    /// included).
    #[arg(long, default_value_t = 5000.0, allow_negative_numbers = true)]
    pub battery_budget: f64,
    /// Seed of GA and SA.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// GA population.
    #[arg(long, default_value_t = 64)]
    pub ga_population: usize,
    /// GA generation limit.
    #[arg(long, default_value_t = 60)]
    pub ga_generations: u32,
    /// SA chains run in parallel.
    #[arg(long, default_value_t = 64)]
    pub sa_chains: usize,
    /// SA iteration limit.
    #[arg(long, default_value_t = 150)]
    pub sa_iterations: u32,
    /// What the grid, GA and SA optimise: `j`, the thesis' undiscounted cost over the horizon
    /// (minimised; the thesis comparison), or `npv`, the net present value at
    /// economics.discount_rate (maximised: the optimisers minimise −NPV). "What the
    /// conclusion depends on" stays on J.
    #[arg(long, default_value = "j", value_name = "j|npv", value_parser = parse_objective)]
    pub objective: raps::optim::Objective,
    /// Leave out the re-optimisations of "What the conclusion depends on" (each factor of the
    /// gap to the thesis alone and added up; about half a minute on the CPU backend of a
    /// 2-core machine). The thesis-like fuels are still compared.
    #[arg(long)]
    pub no_depends: bool,
    /// Idle shutdown delays searched with the design, s, comma-separated: the best design at
    /// each and the delay to set the controller to (a few seconds on the CPU backend of a
    /// 2-core machine per delay and day). Default 0,5,10,20,30,60; `off` searches none. The
    /// vehicle's own delay (`vehicle.control.idle_shutdown_delay_s`) is always included
    #[arg(long, value_name = "S,...|off")]
    pub shutdown_delays: Option<String>,
    /// Evaluator backend.
    #[arg(long, value_enum, default_value_t = BackendArg::Auto)]
    pub backend: BackendArg,
    /// CPU threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    #[command(flatten)]
    pub model: ModelArgs,
}

impl StudyArgs {
    /// The `--shutdown-delays` list, checked (the flag named in the error).
    pub fn shutdown_delays(&self) -> Result<Vec<f64>> {
        Ok(parse_shutdown_delays(self.shutdown_delays.as_deref())?
            .unwrap_or_else(|| raps::study::delay::CANDIDATE_DELAYS_S.to_vec()))
    }

    pub fn config(&self) -> StudyConfig {
        let d = StudyConfig::default();
        let soc_step = if self.full { 0.01 } else { self.soc_step };
        StudyConfig {
            cycles: if self.cycles.is_empty() {
                d.cycles
            } else {
                self.cycles.clone()
            },
            banks: self.banks.clone(),
            soc_step,
            battery_budget: self.battery_budget,
            ga: d
                .ga
                .with_population(self.ga_population)
                .with_max_generations(self.ga_generations)
                .with_seed(self.seed),
            sa: d
                .sa
                .with_chains(self.sa_chains)
                .with_max_iterations(self.sa_iterations)
                .with_seed(self.seed),
            chunk: d.chunk,
            depends: !self.no_depends,
            search: raps::study::search::SearchConfig::for_step(soc_step),
            shutdown_delays_s: d.shutdown_delays_s,
            objective: self.objective,
        }
    }
}

/// `--shutdown-delays S,...|off`, checked (the flag named in the error): `None` when the flag
/// is not given, an empty list for `off`.
pub fn parse_shutdown_delays(text: Option<&str>) -> Result<Option<Vec<f64>>> {
    let Some(text) = text else {
        return Ok(None);
    };
    if text.trim() == "off" {
        return Ok(Some(Vec::new()));
    }
    let delays = text
        .split(',')
        .map(|t| {
            t.trim().parse::<f64>().map_err(|_| {
                anyhow::anyhow!(
                    "--shutdown-delays: `{}` is not a number of seconds",
                    t.trim()
                )
            })
        })
        .collect::<Result<Vec<f64>>>()?;
    raps::study::delay::check(&delays, "--shutdown-delays")?;
    Ok(Some(delays))
}

/// `--objective`: `j` or `npv` (any case).
pub fn parse_objective(s: &str) -> Result<raps::optim::Objective, String> {
    raps::optim::Objective::parse(s).ok_or_else(|| {
        format!(
            "unknown objective `{s}`, expected one of {}",
            raps::optim::Objective::ALL
                .iter()
                .map(|(n, _)| *n)
                .collect::<Vec<_>>()
                .join(", ")
        )
    })
}

/// Most designs in one cycle's exhaustive grid (the study keeps a score per design).
pub const MAX_STUDY_DESIGNS: u64 = 20_000_000;

/// Every check that can fail before the computation: parameters, service load, GA and SA
/// settings, each cycle and its grid, and `--out` (then locked for the run).
fn preflight(a: &StudyArgs) -> Result<(Params, ServiceLoad, StudyConfig, OutputLock)> {
    raps::report::case_study::check_out(&a.out)?;
    let params = a.model.params()?;
    let service = a.model.service()?;
    let mut cfg = a.config();
    cfg.shutdown_delays_s = a.shutdown_delays()?;
    cfg.ga
        .validate()
        .map_err(|e| anyhow::anyhow!("GA settings: {e}"))?;
    cfg.sa
        .validate()
        .map_err(|e| anyhow::anyhow!("SA settings: {e}"))?;
    // The same grid request as the study's exhaustive stage.
    let request = GridRequest {
        banks: cfg.banks.clone(),
        soc_step: cfg.soc_step,
        battery_budget_money: cfg.battery_budget,
        ..GridRequest::default()
    };
    for name in &cfg.cycles {
        let case = Case::new(params.clone(), load_cycle(name, &a.model)?, service.clone())?;
        let p = &case.params;
        let grid = request.grid(&p.banks, p.economics.battery_tax, case.peak_service_w)?;
        if grid.total > MAX_STUDY_DESIGNS {
            bail!(
                "--soc-step {}: the grid on {name} has {} designs, more than the study's {MAX_STUDY_DESIGNS}; use a coarser step, fewer banks or a smaller --battery-budget (or `raps sweep`, which streams to a CSV)",
                cfg.soc_step,
                grid.total
            );
        }
    }
    let lock = OutputLock::acquire(&a.out)?;
    // What a killed run left (a half-built folder, a swap cut short) is tidied, and the
    // output checked again under the lock.
    for note in raps::fsio::clean_stale(&a.out)? {
        crate::say::note(note);
    }
    raps::report::case_study::check_out(&a.out)?;
    Ok((params, service, cfg, lock))
}

pub fn run(a: &StudyArgs) -> Result<()> {
    let (params, service, cfg, _lock) = preflight(a)?;
    let mut evaluator = evaluator(a.backend, a.threads)?;
    let mut bar = Bar::new("designs");
    let s = study::run(&cfg, &params, &service, evaluator.as_mut(), &mut bar)?;
    bar.finish();
    print_notices(evaluator.as_mut());
    let generated = generated_line(&s, a.backend.into());
    raps::report::case_study::write(&s, &service, &generated, &a.out)?;
    crate::say!("{generated}");
    crate::say!("wrote {}/report.md and report.html", a.out.display());
    if a.json {
        let verdict = match raps::report::verdict::verdict(&s) {
            raps::report::doc::Block::Callout(t) => t.replace("**", ""),
            _ => String::new(),
        };
        let mut study = serde_json::to_value(&s)?;
        // The per-second speed and service-load traces are the inputs, drawn in the report's
        // figures; the summary leaves them out.
        if let Some(cycles) = study["cycles"].as_array_mut() {
            for c in cycles.iter_mut().filter_map(|c| c.as_object_mut()) {
                c.remove("speed_kmh");
                c.remove("load_w");
            }
        }
        let doc = serde_json::json!({
            "verdict": verdict,
            "report": a.out.display().to_string(),
            "study": study,
        });
        println!("{}", serde_json::to_string_pretty(&doc)?);
    }
    Ok(())
}

/// The report's header line: version, backend and run time.
pub fn generated_line(s: &study::Study, backend: Backend) -> String {
    let grid: f64 = s.cycles.iter().map(|c| c.grid_seconds).sum();
    format!(
        "Generated by raps {} with `--backend {backend}` on {} in {:.1} s (exhaustive grids {:.1} s).",
        env!("CARGO_PKG_VERSION"),
        s.backend,
        s.seconds,
        grid
    )
}
