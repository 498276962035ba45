//! `raps calibrate` (fit parameters to observations, write a vehicle preset),
//! `raps fit-generator` (bench points → generator tables) and the hidden
//! `raps synth-calib` (regenerates the synthetic data of `tests/data/calib`).

use super::progress::Bar;
use super::{BackendArg, ModelArgs, evaluator, print_notices, write_atomic};
use anyhow::{Context, Result};
use clap::Args;
use raps::calib::fit::FitConfig;
use raps::calib::generator::{self, GenFitConfig};
use raps::calib::model::FitParam;
use raps::calib::observe::ObservationSet;
use raps::calib::preset::{PresetMeta, preset_toml};
use raps::calib::{self, Calibration, model};
use raps::params::ParamSources;
use std::path::PathBuf;

/// The parameter sources of the model options (with the price shorthands as overrides).
pub fn sources(m: &ModelArgs) -> ParamSources {
    m.sources()
}

/// The command line as typed, with the program called `raps`.
pub fn command_line() -> String {
    let mut a: Vec<String> = std::env::args().collect();
    if !a.is_empty() {
        a[0] = "raps".into();
    }
    a.iter()
        .map(|s| {
            if s.contains(' ') || s.is_empty() {
                format!("'{s}'")
            } else {
                s.clone()
            }
        })
        .collect::<Vec<_>>()
        .join(" ")
}

#[derive(Debug, Args)]
pub struct CalibrateArgs {
    /// Observation file: TOML `[[observation]]` tables with label, quantity (fuel_lph, fuel_l,
    /// fuel_l_per_100km, soc, battery_a), one input (idle_s, cycle or log), service or
    /// service_w, optional design, value and sigma (see docs/calibration.md, "The observation file").
    #[arg(long, value_name = "FILE.toml")]
    pub observations: PathBuf,
    /// A parameter to fit, `PATH=LO..HI` or `PATH=LO..HI@START` (repeatable), e.g.
    /// `vehicle.engine.resist_torque_nm=5..60`.
    #[arg(long = "fit", value_name = "PATH=LO..HI", required = true)]
    pub fit: Vec<String>,
    /// Write the calibrated vehicle preset here (usable with --vehicle).
    #[arg(long, value_name = "FILE.toml")]
    pub out: Option<PathBuf>,
    /// Name of the written preset.
    #[arg(long, default_value = "calibrated")]
    pub name: String,
    /// Description of the written preset.
    #[arg(long, default_value = "vehicle calibrated with raps calibrate")]
    pub description: String,
    /// How to regenerate the preset, for its header (default: this command line).
    #[arg(long, value_name = "TEXT")]
    pub regenerate_with: Option<String>,
    /// A line for the preset's header comment (repeatable).
    #[arg(long = "note", value_name = "TEXT")]
    pub notes: Vec<String>,
    /// Print JSON instead of tables.
    #[arg(long)]
    pub json: bool,
    /// Also write the JSON result to this file.
    #[arg(long, value_name = "FILE.json")]
    pub json_out: Option<PathBuf>,
    /// Finite-difference step as a fraction of each bound range.
    #[arg(long, default_value_t = 1e-3)]
    pub fd_step: f64,
    /// Solver patience (at most PATIENCE·(n+1) trial points).
    #[arg(long, default_value_t = 30)]
    pub patience: usize,
    /// Starting points (the base values, then points spread over the bounds); the best fit is kept.
    #[arg(long, default_value_t = 1)]
    pub starts: usize,
    /// Evaluator backend (cpu: float64, the reference; a float32 GPU adds noise to the Jacobian).
    #[arg(long, value_enum, default_value_t = BackendArg::Cpu)]
    pub backend: BackendArg,
    /// CPU threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    #[command(flatten)]
    pub model: ModelArgs,
}

fn g(v: f64) -> String {
    if !v.is_finite() {
        return format!("{v}");
    }
    let a = v.abs();
    if a == 0.0 || (1e-3..1e5).contains(&a) {
        let s = format!("{v:.5}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        format!("{v:.4e}")
    }
}

/// The printed summary of a calibration.
pub fn summary(c: &Calibration) -> String {
    let mut s = format!(
        "fitted {} parameters to {} observations ({} residuals) in {:.1} s: {} evaluator calls, {} candidate sets, {}\n\n",
        c.params.len(),
        c.observations.len(),
        c.uncertainty.residuals,
        c.seconds,
        c.evaluator_calls,
        c.candidate_sets,
        c.termination
    );
    s += &format!(
        "{:<44} {:>12} {:>12} {:>12}  bounds\n",
        "parameter", "start", "fitted", "std error"
    );
    for p in &c.params {
        s += &format!(
            "{:<44} {:>12} {:>12} {:>12}  [{}, {}]{}\n",
            p.path,
            g(p.start),
            g(p.value),
            g(p.std_error),
            g(p.lo),
            g(p.hi),
            p.at_bound
                .map(|b| format!("  at {b} bound"))
                .unwrap_or_default()
        );
    }
    s += &format!(
        "χ² = {}, {} degrees of freedom, s² = {}, condition number {}\n",
        g(c.uncertainty.chi2),
        c.uncertainty.dof,
        g(c.uncertainty.s2),
        g(c.uncertainty.condition_number)
    );
    if c.params.len() > 1 {
        s += "correlation:\n";
        for (i, row) in c.uncertainty.correlation.iter().enumerate() {
            s += &format!(
                "  {:<40} {}\n",
                c.params[i].path,
                row.iter()
                    .map(|v| format!("{v:+.3}"))
                    .collect::<Vec<_>>()
                    .join(" ")
            );
        }
    }
    s += &format!(
        "\n{:<34} {:>10} {:>9} {:>10} {:>10} {:>10} {:>8} {:>7}\n",
        "observation", "measured", "σ", "start", "model", "residual", "rel %", "in σ"
    );
    for o in &c.observations {
        s += &format!(
            "{:<34} {:>10} {:>9} {:>10} {:>10} {:>10} {:>8.2} {:>7.2}  {}\n",
            o.label,
            g(o.value),
            g(o.sigma),
            g(o.start_model),
            g(o.model),
            g(o.residual),
            100.0 * o.relative,
            o.in_sigma,
            o.unit
        );
    }
    for w in &c.warnings {
        s += &format!("warning: {w}\n");
    }
    s
}

pub fn run(a: &CalibrateArgs) -> Result<()> {
    anyhow::ensure!(
        a.patience >= 1,
        "--patience: expected at least 1, found {}",
        a.patience
    );
    anyhow::ensure!(
        (1..=1000).contains(&a.starts),
        "--starts: expected 1 to 1000, found {}",
        a.starts
    );
    let src = sources(&a.model);
    let base = a.model.params()?;
    let obs = ObservationSet::load_with(
        &a.observations,
        &a.model.service()?,
        &base.banks,
        &a.model.log_options()?,
    )?;
    for n in &obs.notices {
        crate::say::note(n);
    }
    let fit: Vec<FitParam> = a
        .fit
        .iter()
        .map(|f| FitParam::parse(f))
        .collect::<Result<_, _>>()?;
    let mut ev = evaluator(a.backend, a.threads)?;
    let cfg = FitConfig {
        fd_step: a.fd_step,
        patience: a.patience,
        starts: a.starts,
        ..FitConfig::default()
    };
    let mut bar = Bar::new("trial points");
    let cal = calib::calibrate(&src, &fit, &obs, &cfg, ev.as_mut(), &mut bar)?;
    bar.finish();
    print_notices(ev.as_mut());
    let json = serde_json::to_string_pretty(&cal)?;
    if a.json {
        println!("{json}");
    } else {
        print!("{}", summary(&cal));
    }
    if let Some(p) = &a.json_out {
        write_atomic(p, json.as_bytes())?;
    }
    if let Some(out) = &a.out {
        let x: Vec<f64> = cal.params.iter().map(|p| p.value).collect();
        let fitted = model::candidate(&src, &fit, &x)?;
        let text = preset_toml(
            &fitted,
            &cal,
            &PresetMeta {
                name: &a.name,
                description: &a.description,
                command: &a.regenerate_with.clone().unwrap_or_else(command_line),
                notes: &a.notes,
            },
        )?;
        write_atomic(out, text.as_bytes())?;
        crate::say!(
            "wrote preset {} (use with --vehicle {})",
            out.display(),
            out.display()
        );
    }
    Ok(())
}

#[derive(Debug, Args)]
pub struct FitGeneratorArgs {
    /// Bench CSV: speed_rpm, current_a, voltage_v, and torque_nm or shaft_power_w.
    #[arg(value_name = "BENCH.csv")]
    pub bench: PathBuf,
    /// Output folder: generator.toml, fit.json, figures (max_current.svg, efficiency.svg).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Breakpoint speeds, generator rpm, comma-separated (default: the data's speed clusters).
    #[arg(long, value_delimiter = ',', value_name = "RPM,…")]
    pub speeds: Option<Vec<f64>>,
    /// Zero-output point at this generator speed, rpm.
    #[arg(long, value_name = "RPM")]
    pub cut_in: Option<f64>,
    /// Efficiency from points at or above this share of the max current.
    #[arg(long, default_value_t = 0.5)]
    pub load_share: f64,
    /// Also write the whole vehicle (from --vehicle) with the fitted generator to this file.
    #[arg(long, value_name = "FILE.toml")]
    pub vehicle_out: Option<PathBuf>,
    /// Print the fit (breakpoints, tables, notices; fit.json) on stdout instead of the table.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub model: ModelArgs,
}

pub fn fit_generator(a: &FitGeneratorArgs) -> Result<()> {
    if !(a.load_share.is_finite() && (0.0..1.0).contains(&a.load_share)) {
        anyhow::bail!(
            "--load-share: expected a fraction in [0, 1), found {}",
            a.load_share
        );
    }
    generator::FOLDER.check(&a.out)?;
    let base = a.model.params()?;
    let pts = generator::load_bench(&a.bench)?;
    let cfg = GenFitConfig {
        speeds: a.speeds.clone(),
        cut_in_rpm: a.cut_in,
        load_share: a.load_share,
        ..GenFitConfig::default()
    };
    let fit = generator::fit_generator(&pts, &base.vehicle.generator, &cfg)?;
    let header = vec![
        format!("Generator tables fitted by `{}`", command_line()),
        format!(
            "from {} bench points in {}; max current = median of the {} largest currents per speed (non-decreasing),",
            pts.len(),
            a.bench.display(),
            cfg.top
        ),
        format!(
            "efficiency = ΣV·I/ΣP_shaft over points at ≥ {:.0} % of that speed's max current. Drop-in [generator] section.",
            100.0 * cfg.load_share
        ),
    ];
    generator::write_report(&a.out, &pts, &fit, &header)?;
    let json = serde_json::to_string_pretty(&fit)?;
    if a.json {
        println!("{json}");
    } else {
        println!(
            "{:>10} {:>7} {:>12} {:>12} {:>10}",
            "speed_rpm", "points", "max_current", "(raw) A", "efficiency"
        );
        for b in &fit.breakpoints {
            println!(
                "{:>10.0} {:>7} {:>12.2} {:>12.2} {:>10.4}",
                b.speed_rpm, b.points, b.max_current_a, b.max_current_raw_a, b.efficiency
            );
        }
    }
    for n in &fit.notices {
        crate::say::note(n);
    }
    if let Some(p) = &a.vehicle_out {
        let mut v = base.vehicle.clone();
        v.generator = fit.generator.clone();
        let text = format!(
            "# {} with the generator fitted by `{}`\n{}",
            v.name,
            command_line(),
            toml::to_string(&v)?
        );
        write_atomic(p, text.as_bytes())?;
        crate::say!("wrote vehicle {}", p.display());
    }
    crate::say!("wrote {}", a.out.display());
    Ok(())
}

#[derive(Debug, Args)]
pub struct SynthArgs {
    /// Folder to write bench.csv, log.csv and observations.toml into.
    #[arg(long, default_value = "tests/data/calib")]
    pub out: PathBuf,
    /// Seed of the synthetic noise (the committed data uses the default).
    #[arg(long, default_value_t = 2026)]
    pub seed: u64,
}

pub fn synth(a: &SynthArgs) -> Result<()> {
    for (name, text) in calib::synth::files(a.seed)? {
        let p = a.out.join(name);
        write_atomic(&p, text.as_bytes()).with_context(|| format!("writing {}", p.display()))?;
        crate::say!("wrote {}", p.display());
    }
    Ok(())
}
