//! Command line: clap argument structs, turned into validated library inputs. One file per
//! command; the library proper never sees clap types.
//!
//! The `raps` binary: this crate alone knows clap, anyhow, indicatif and the terminal; it
//! parses arguments and hands over to the `raps` library.

mod bench;
pub mod calibrate;
pub mod fleet;
mod format;
mod info;
pub mod progress;
pub mod say;
mod simulate;
pub mod study;
pub mod sweep;
pub mod uncertainty;
pub mod validate;

use anyhow::Result;
use clap::{Args, Parser, Subcommand, ValueEnum};
use raps::cycle::{self, DriveCycle, LogOptions, ServiceLoad};
use raps::eval::{self, Backend, EvalOptions, Evaluator};
use raps::params::{FlagValue, ParamSources, Params};
use std::process::ExitCode;

/// raps — design regenerative auxiliary power systems (anti-idling) for service vehicles.
#[derive(Debug, Parser)]
#[command(name = "raps", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
    /// Print only results, warnings and errors: no progress, notes or "wrote …" lines.
    #[arg(long, short = 'q', global = true)]
    pub quiet: bool,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run the thesis case study (both days, six banks, GA, SA and the exhaustive grid) and write the report.
    Study(study::StudyArgs),
    /// Simulate the conventional van and, with --design, a RAPS design over a drive cycle.
    Simulate(simulate::SimulateArgs),
    /// List the shipped vehicles, battery banks, drive cycles and service loads (--export DIR
    /// writes them as editable TOML templates).
    Presets(info::PresetsArgs),
    /// Print every resolved parameter of a run as JSON.
    Params(info::ParamsArgs),
    /// Evaluate every design of a grid (banks × count × SOC_low × SOC_high), optionally one shard.
    Sweep(sweep::SweepArgs),
    /// Merge the CSVs of a sharded sweep into one (the same as a single run).
    Merge(sweep::MergeArgs),
    /// Measure design-steps per second of the CPU (1 thread, all threads) and the GPU.
    Bench(bench::BenchArgs),
    /// Fleet studies: run a manifest (per-vehicle optima, standard pack, retrofit order), shard, merge, bench; synthesise, check and ingest logs.
    Fleet(fleet::FleetArgs),
    /// Fit parameters (any --set path, within bounds) to measured observations; write a vehicle preset.
    Calibrate(calibrate::CalibrateArgs),
    /// Run the model on a measured log's inputs and compare it with the measured channels.
    Validate(validate::ValidateArgs),
    /// Fit the generator's max-current and efficiency tables to bench points.
    FitGenerator(calibrate::FitGeneratorArgs),
    /// Monte Carlo over parameter distributions × designs: odds of payback, robust designs, tornado, break-even values.
    Uncertainty(uncertainty::UncertaintyArgs),
    /// Regenerate the synthetic calibration test data (tests/data/calib).
    #[command(hide = true)]
    SynthCalib(calibrate::SynthArgs),
}

/// Options shared by every command that runs the model.
#[derive(Debug, Clone, Args)]
pub struct ModelArgs {
    /// Vehicle preset name, or a TOML file (`raps presets --export DIR` writes templates) or
    /// a JSON file such as `raps params` output.
    #[arg(long, value_name = "NAME|FILE")]
    pub vehicle: Option<String>,
    /// Battery catalogue file, TOML or JSON (default: the six shipped banks).
    #[arg(long, id = "banks_file", value_name = "FILE")]
    pub banks: Option<String>,
    /// Economics preset (thesis_ontario_2016, us_2025, canada_2025) or file, TOML or JSON
    /// (default: thesis_ontario_2016, the thesis' CAD-2016 prices).
    #[arg(long, value_name = "NAME|FILE")]
    pub economics: Option<String>,
    /// Override one parameter, e.g. `vehicle.body.cargo_mass_kg=500` (repeatable).
    #[arg(long = "set", value_name = "PATH=VALUE")]
    pub set: Vec<String>,
    /// Service load: shipped name, `none`, a periodic TOML, a per-second `time_s,power_w` CSV,
    /// or a telematics CSV/GPX log of one day with a logged reefer power column (`Reefer Power
    /// (kW)`, `service_w`; parked stretches cut as --cycle cuts them).
    #[arg(long, default_value = "reefer_1100w", value_name = "NAME|FILE|LOG")]
    pub service: String,
    /// How a telematics CSV or GPX log given to --cycle, --service or validate, or named in
    /// calibrate's observation file (`cycle`, `days`, `log`), is read: a TOML
    /// file, or inline TOML (keys separated by `;`), with the keys of a fleet manifest's
    /// `[log]` table, e.g. `profile = "geotab"; time_zone = "America/New_York"; day_start_h = 3;
    /// columns = { speed = "Geschw" }; units = { speed = "km/h" }` (docs/fleet.md).
    #[arg(long, value_name = "FILE|TOML")]
    pub log_options: Option<String>,
    /// Fuel price per litre, in the economics' currency (shorthand for --set
    /// economics.fuel_price_per_l=…).
    #[arg(long, value_name = "MONEY", allow_negative_numbers = true)]
    pub fuel_price: Option<f64>,
    /// Electricity price per kWh, in the economics' currency (shorthand for --set
    /// economics.electricity_price_per_kwh=…).
    #[arg(long, value_name = "MONEY", allow_negative_numbers = true)]
    pub electricity_price: Option<f64>,
}

impl ModelArgs {
    /// Loads and validates the parameters (an error names the flag, `--set` path or file
    /// line the bad value came from).
    pub fn params(&self) -> Result<Params> {
        Ok(Params::load(&self.sources())?)
    }

    /// Where the parameters come from: files, `--set` overrides and the price flags.
    pub fn sources(&self) -> ParamSources {
        ParamSources {
            vehicle: self.vehicle.clone(),
            banks: self.banks.clone(),
            economics: self.economics.clone(),
            set: self.set.clone(),
            flags: price_flags(self.fuel_price, self.electricity_price),
        }
    }

    /// The service load (`--service`), printing the notes of a log it was read from.
    pub fn service(&self) -> Result<ServiceLoad> {
        let (s, notes) = cycle::load_service(&self.service, &self.log_options()?)?;
        for n in notes {
            crate::say!("note: --service: {n}");
        }
        Ok(s)
    }

    /// `--log-options` (a file, or inline TOML), checked; the defaults without it.
    pub fn log_options(&self) -> Result<LogOptions> {
        let Some(spec) = &self.log_options else {
            return Ok(LogOptions::default());
        };
        let path = std::path::Path::new(spec);
        let (file, text) = if path.is_file() {
            (path.display().to_string(), raps::error::read_text(path)?)
        } else if spec.contains('=') {
            ("--log-options".to_string(), spec.replace(';', "\n"))
        } else {
            anyhow::bail!(
                "--log-options: no file `{spec}`: expected a TOML file or inline TOML such as `profile = \"geotab\"`"
            );
        };
        let o: LogOptions =
            toml::from_str(&text).map_err(|e| raps::error::toml_error(&file, &text, &e))?;
        o.validate()?;
        Ok(o)
    }
}

/// `--fuel-price` and `--electricity-price` as the parameters they set.
pub fn price_flags(fuel_price: Option<f64>, electricity_price: Option<f64>) -> Vec<FlagValue> {
    [
        ("--fuel-price", "economics.fuel_price_per_l", fuel_price),
        (
            "--electricity-price",
            "economics.electricity_price_per_kwh",
            electricity_price,
        ),
    ]
    .into_iter()
    .filter_map(|(flag, path, v)| {
        v.map(|value| FlagValue {
            flag: flag.into(),
            path: path.into(),
            value,
        })
    })
    .collect()
}

/// Parses a design typed for `flag` and checks it against its bank's bounds for `case`'s
/// service load (outside them: a warning naming the bound).
pub fn design_arg(flag: &str, spec: &str, case: &raps::sim::Case) -> Result<raps::design::Design> {
    let (d, note) =
        raps::design::Design::parse_within(flag, spec, &case.params.banks, case.peak_service_w)?;
    if let Some(n) = note {
        eprintln!("warning: {n}");
    }
    Ok(d)
}

/// Loads a drive cycle (a log read with `--log-options`) and prints the loader's notices to
/// stderr.
pub fn load_cycle(name: &str, model: &ModelArgs) -> Result<DriveCycle> {
    let c = cycle::load_with(name, &model.log_options()?)?;
    for n in &c.notices {
        crate::say::note(n);
    }
    Ok(c)
}

pub use raps::fsio::write_atomic;

/// `--backend`: which evaluator runs the designs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ValueEnum)]
pub enum BackendArg {
    /// A hardware GPU adapter when there is one, else the CPU (a software Vulkan driver such
    /// as lavapipe is used only by `gpu`, or when RAPS_REQUIRE_GPU=1 or RAPS_GPU_ADAPTER is set).
    #[default]
    Auto,
    /// The GPU (an error when no adapter is found).
    Gpu,
    /// The CPU (rayon, float64).
    Cpu,
}

impl From<BackendArg> for Backend {
    fn from(b: BackendArg) -> Backend {
        match b {
            BackendArg::Auto => Backend::Auto,
            BackendArg::Gpu => Backend::Gpu,
            BackendArg::Cpu => Backend::Cpu,
        }
    }
}

/// The evaluator options of this run: `threads` (`--threads`) and the `RAPS_*` variables
/// (`eval::options::VARS`), read here, at the edge, and nowhere else; notices (a CPU path this
/// CPU lacks) go to stderr.
pub fn eval_options(threads: Option<usize>) -> Result<EvalOptions> {
    let (mut o, notices) = EvalOptions::from_vars(|k| std::env::var(k).ok())?;
    for n in notices {
        say::note(n);
    }
    o.threads = threads;
    Ok(o)
}

/// Opens the evaluator for `--backend` and prints which one was picked.
pub fn evaluator(backend: BackendArg, threads: Option<usize>) -> Result<Box<dyn Evaluator>> {
    let s = eval::make(backend.into(), &eval_options(threads)?)?;
    crate::say!("{}", s.notice);
    Ok(s.evaluator)
}

/// Prints an evaluator's pending notices to stderr.
pub fn print_notices(e: &mut dyn Evaluator) {
    for n in e.take_notices() {
        crate::say::note(n);
    }
}

/// A hint for an argument error that looks like a negative number given as a separate
/// word (`--shard -1/2`, `--top -3`): clap reads it as a flag.
fn negative_value_hint(args: &[String]) -> Option<String> {
    args.windows(2).find_map(|w| {
        let (flag, value) = (&w[0], &w[1]);
        let negative = value.len() > 1
            && value.starts_with('-')
            && value[1..].starts_with(|c: char| c.is_ascii_digit() || c == '.');
        (flag.starts_with("--") && !flag.contains('=') && negative).then(|| {
            format!("hint: to give {flag} a negative value, write it in one word: {flag}={value}")
        })
    })
}

/// Parses the process arguments and runs the command. Argument errors exit with status 2
/// before anything is read or computed.
pub fn run() -> Result<()> {
    // A closed pipe (`raps presets | head`) ends the process quietly, as for any Unix tool,
    // instead of a panic in `println!`.
    #[cfg(unix)]
    // SAFETY: called before any other thread exists; restores the default disposition.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let args: Vec<String> = std::env::args().collect();
    let cli = match Cli::try_parse_from(&args) {
        Ok(c) => c,
        Err(e) => {
            if !e.use_stderr() {
                e.exit(); // --help, --version
            }
            // clap's tip to pass an unknown flag "as a value" after `--` misleads: no raps
            // command takes free-form values, so the tip is left out.
            let text = e.render().to_string();
            let kept: Vec<&str> = text
                .lines()
                .filter(|l| !(l.contains("tip: to pass '") && l.contains("as a value, use '--")))
                .collect();
            eprintln!("{}", kept.join("\n").replace("\n\n\n", "\n\n").trim_end());
            if let Some(h) = negative_value_hint(&args) {
                eprintln!("{h}");
            }
            std::process::exit(2);
        }
    };
    say::set_quiet(cli.quiet);
    match cli.command {
        Command::Study(a) => study::run(&a),
        Command::Simulate(a) => simulate::run(&a),
        Command::Presets(a) => info::presets(&a),
        Command::Params(a) => info::params(&a),
        Command::Sweep(mut a) => {
            a.out = match (a.out.take(), a.format) {
                (Some(o), f) => Some(format::resolve(&o, f)?),
                (None, Some(_)) => {
                    anyhow::bail!("--format names the encoding of --out: give --out too")
                }
                (None, None) => None,
            };
            sweep::run(&a)
        }
        Command::Merge(mut a) => {
            a.out = format::resolve(&a.out, a.format)?;
            sweep::merge(&a)
        }
        Command::Bench(a) => bench::run(&a),
        Command::Fleet(mut a) => {
            fleet::resolve_format(&mut a)?;
            fleet::run(&a)
        }
        Command::Calibrate(a) => calibrate::run(&a),
        Command::Validate(a) => validate::run(&a),
        Command::FitGenerator(a) => calibrate::fit_generator(&a),
        Command::SynthCalib(a) => calibrate::synth(&a),
        Command::Uncertainty(a) => uncertainty::run(&a),
    }
}

fn main() -> ExitCode {
    // raps is headless. Mesa's implicit Vulkan layer `VK_LAYER_MESA_device_select` connects
    // to a Wayland display while adapters are enumerated and, with no session (no
    // XDG_RUNTIME_DIR, as on servers and CI), prints "error: XDG_RUNTIME_DIR is invalid"
    // twice. raps picks its adapter itself, so the layer is switched off there, unless the
    // user set NODEVICE_SELECT themselves.
    if std::env::var_os("XDG_RUNTIME_DIR").is_none()
        && std::env::var_os("NODEVICE_SELECT").is_none()
    {
        // SAFETY: first statement of main, before any thread exists.
        unsafe { std::env::set_var("NODEVICE_SELECT", "1") };
    }
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
