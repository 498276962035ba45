//! `raps fleet …`: the data side of fleet work.
//!
//! - `raps fleet synth --vehicles N --days D --seed S --out DIR [--log-format csv|gpx]` writes a
//!   synthetic fleet (manifest + per-day CSV and GPX logs);
//! - `raps fleet check MANIFEST [--stats FILE.csv] [--reports FILE.json]` resolves a manifest,
//!   streams every day through the log pipeline and prints per-vehicle statistics and what
//!   cleaning did;
//! - `raps fleet ingest LOG --out DIR` cleans one CSV/GPX log into per-day trace CSVs
//!   (`time_s,speed_mps,grade`, usable as `raps simulate --cycle`), their statistics and the
//!   cleaning report.
//!
//! and the analysis side:
//!
//! - `raps fleet run MANIFEST --out DIR` ([`run`]): per-vehicle optima, the fleet-standard
//!   design, totals, the retrofit order under the budget and break-even prices, as a report;
//! - `raps fleet sweep MANIFEST --out FILE.csv [--shard K/N]` and `raps fleet merge`
//!   (`sweep`): the sharded, resumable evaluation behind it, for many machines;
//! - `raps fleet bench` ([`bench`]): a synthetic fleet in memory, timed.

mod bench;
mod run;
mod sweep;

use super::write_atomic;
use anyhow::{Result, bail};
use clap::{Args, Subcommand, ValueEnum};
use raps::cycle::log::{self, LogOptions};
use raps::cycle::stats::{self, DayStats};
use raps::fleet::synth_write::{self, LogFormat, SynthOptions};
use raps::fleet::{Fleet, FleetDay};
use raps::fsio::marker;
use raps::report::folder::{self, Contents, FolderKind};
use std::collections::BTreeMap;
use std::path::PathBuf;

#[derive(Debug, Args)]
pub struct FleetArgs {
    #[command(subcommand)]
    pub command: FleetCommand,
}

#[derive(Debug, Subcommand)]
pub enum FleetCommand {
    /// Write a synthetic fleet: a manifest and per-day CSV and GPX logs built from EPA segments.
    Synth(SynthArgs),
    /// Load a fleet manifest, stream every day through the log pipeline, print statistics.
    Check(CheckArgs),
    /// Clean one CSV or GPX log into per-day trace CSVs, statistics and a cleaning report.
    Ingest(IngestArgs),
    /// Analyse a fleet: per-vehicle optima, the standard design, totals, the retrofit order under the budget; write the report.
    Run(run::RunArgs),
    /// Evaluate every (vehicle, day, generator, design) of a fleet to CSV, optionally one shard (resumable).
    Sweep(sweep::SweepArgs),
    /// Merge the shards of a fleet sweep into one CSV (the same as a single run).
    Merge(sweep::MergeArgs),
    /// Time the multi-case evaluation on a synthetic fleet in memory (design-days/s, design-steps/s).
    Bench(bench::BenchArgs),
}

#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum Format {
    Csv,
    Gpx,
}

#[derive(Debug, Args)]
pub struct SynthArgs {
    /// Number of vehicles.
    #[arg(long, default_value_t = 6)]
    pub vehicles: usize,
    /// Working days per vehicle.
    #[arg(long, default_value_t = 5)]
    pub days: usize,
    /// Random seed: the same seed writes byte-identical files.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Output folder: must not exist, be empty, or hold an earlier `raps fleet synth` output.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Which logs the written manifest reads (both are always written).
    #[arg(long, value_enum, default_value_t = Format::Csv)]
    pub log_format: Format,
}

#[derive(Debug, Args)]
pub struct CheckArgs {
    /// The fleet manifest (TOML).
    pub manifest: PathBuf,
    /// Write every day's statistics to this CSV.
    #[arg(long, value_name = "FILE.csv")]
    pub stats: Option<PathBuf>,
    /// Write every log file's cleaning report to this JSON file.
    #[arg(long, value_name = "FILE.json")]
    pub reports: Option<PathBuf>,
    /// Print the per-vehicle summary (and any source that failed) as JSON on stdout.
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Args)]
pub struct IngestArgs {
    /// The log (CSV, or GPX by its `.gpx` extension).
    pub log: PathBuf,
    /// Output folder for `<day>.csv` traces (parked stretches cut), `stats.csv` and
    /// `report.json`: absent, empty or an earlier `fleet ingest` output (never the log's
    /// folder or a folder raps did not write).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Log options as a TOML file with the keys of a manifest's `[log]` table.
    #[arg(long, value_name = "FILE.toml")]
    pub options: Option<PathBuf>,
}

/// Settles `fleet sweep`'s and `fleet merge`'s `--out` by their `--format` (see
/// [`crate::format`]).
pub fn resolve_format(a: &mut FleetArgs) -> Result<()> {
    match &mut a.command {
        FleetCommand::Sweep(s) => s.out = crate::format::resolve(&s.out, s.format)?,
        FleetCommand::Merge(m) => m.out = crate::format::resolve(&m.out, m.format)?,
        _ => {}
    }
    Ok(())
}

pub fn run(a: &FleetArgs) -> Result<()> {
    match &a.command {
        FleetCommand::Synth(s) => synth(s),
        FleetCommand::Check(c) => check(c),
        FleetCommand::Ingest(i) => ingest(i),
        FleetCommand::Run(r) => run::run(r),
        FleetCommand::Sweep(s) => sweep::sweep(s),
        FleetCommand::Merge(m) => sweep::merge(m),
        FleetCommand::Bench(b) => bench::run(b),
    }
}

fn synth(a: &SynthArgs) -> Result<()> {
    let o = SynthOptions {
        vehicles: a.vehicles,
        days: a.days,
        seed: a.seed,
        log_format: match a.log_format {
            Format::Csv => LogFormat::Csv,
            Format::Gpx => LogFormat::Gpx,
        },
    };
    let s = synth_write::write(&a.out, &o)?;
    crate::say!(
        "wrote {} files ({} days, {:.0} km) to {}; manifest {}",
        s.files,
        s.days,
        s.distance_km,
        s.out.display(),
        s.manifest.display()
    );
    Ok(())
}

#[derive(Default)]
struct Totals {
    days: usize,
    km: f64,
    hours: f64,
    stopped_h: f64,
    stops: usize,
}

// long: the check's lines in the order it prints.
fn check(a: &CheckArgs) -> Result<()> {
    let fleet = Fleet::load(&a.manifest)?;
    let inputs = fleet.input_files();
    let inputs: Vec<&std::path::Path> = inputs.iter().map(|p| p.as_path()).collect();
    if let Some(p) = &a.stats {
        marker::check_file_replaceable(p, &inputs, "the day statistics", &|f| {
            std::fs::read_to_string(f).is_ok_and(|t| t.starts_with(stats::CSV_HEADER_START))
        })?;
    }
    if let Some(p) = &a.reports {
        marker::check_file_replaceable(p, &inputs, "the cleaning reports", &|f| {
            std::fs::read_to_string(f)
                .ok()
                .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
                .and_then(|v| v.as_object().cloned())
                .is_some_and(|m| m.values().all(|r| r.get("rows_read").is_some()))
        })?;
    }
    if a.stats.is_some() && a.stats == a.reports {
        bail!("--stats and --reports name the same file");
    }
    let (route_days, files) = fleet.planned();
    crate::say!(
        "{}: {} vehicle entries ({:.0} vehicles), {route_days} route/synth days, {files} log files",
        fleet.file,
        fleet.vehicles.len(),
        fleet.weighted_vehicles()
    );
    let mut all_stats: Vec<DayStats> = Vec::new();
    let mut reports: BTreeMap<String, serde_json::Value> = BTreeMap::new();
    let mut per_vehicle: Vec<Totals> = (0..fleet.vehicles.len())
        .map(|_| Totals::default())
        .collect();
    let mut errors = Vec::new();
    for day in fleet.days() {
        let day: FleetDay = match day {
            Ok(d) => d,
            Err(e) => {
                eprintln!("error: {e}");
                errors.push(e.to_string());
                continue;
            }
        };
        if let Some(r) = &day.report
            && !reports.contains_key(&r.file)
        {
            for line in r.summary().iter().skip(1) {
                crate::say::note(line);
            }
            reports.insert(r.file.clone(), serde_json::to_value(r.as_ref())?);
        }
        let mut s = stats::of_cut(
            &day.cycle,
            &day.parked,
            day.date.clone().unwrap_or_default(),
        );
        s.name = format!("{}/{}", day.vehicle_id, day.cycle.name);
        let t = &mut per_vehicle[day.vehicle];
        t.days += 1;
        t.km += s.distance_km;
        t.hours += s.duration_s / 3600.0;
        t.stopped_h += s.stopped_s / 3600.0;
        t.stops += s.stops;
        if a.stats.is_some() {
            all_stats.push(s);
        }
    }
    if a.json {
        let rows: Vec<serde_json::Value> = fleet
            .vehicles
            .iter()
            .zip(&per_vehicle)
            .map(|(v, t)| {
                let n = t.days.max(1) as f64;
                serde_json::json!({
                    "id": v.id,
                    "vehicle": v.vehicle_source,
                    "fuel": v.fuel.as_str(),
                    "weight": v.weight,
                    "days": t.days,
                    "km_per_day": t.km / n,
                    "hours_per_day": t.hours / n,
                    "stopped_share": if t.hours > 0.0 { t.stopped_h / t.hours } else { 0.0 },
                    "stops_per_day": t.stops as f64 / n,
                })
            })
            .collect();
        let doc = serde_json::json!({
            "manifest": fleet.file,
            "vehicles": rows,
            "errors": errors,
        });
        println!("{}", serde_json::to_string_pretty(&doc)?);
    } else {
        print_check_table(&fleet, &per_vehicle);
    }
    if let Some(p) = &a.stats {
        let mut buf = Vec::new();
        stats::write_csv(&mut buf, &all_stats)?;
        write_atomic(p, &buf)?;
        crate::say!(
            "wrote {} day statistics to {}",
            all_stats.len(),
            p.display()
        );
    }
    if let Some(p) = &a.reports {
        write_atomic(p, serde_json::to_string_pretty(&reports)?.as_bytes())?;
        crate::say!(
            "wrote {} cleaning reports to {}",
            reports.len(),
            p.display()
        );
    }
    if !errors.is_empty() {
        bail!(
            "{} of the fleet's sources could not be loaded (listed above)",
            errors.len()
        );
    }
    Ok(())
}

/// The per-vehicle table of `fleet check`.
fn print_check_table(fleet: &Fleet, per_vehicle: &[Totals]) {
    println!(
        "{:<12} {:<22} {:<9} {:>6} {:>5} {:>9} {:>7} {:>7} {:>6}",
        "vehicle", "preset/file", "fuel", "weight", "days", "km/day", "h/day", "idle %", "stops"
    );
    for (v, t) in fleet.vehicles.iter().zip(per_vehicle) {
        let n = t.days.max(1) as f64;
        let short: String = v
            .vehicle_source
            .chars()
            .rev()
            .take(22)
            .collect::<Vec<_>>()
            .into_iter()
            .rev()
            .collect();
        println!(
            "{:<12} {:<22} {:<9} {:>6.1} {:>5} {:>9.1} {:>7.2} {:>7.1} {:>6.1}",
            v.id,
            short,
            v.fuel.as_str(),
            v.weight,
            t.days,
            t.km / n,
            t.hours / n,
            if t.hours > 0.0 {
                100.0 * t.stopped_h / t.hours
            } else {
                0.0
            },
            t.stops as f64 / n
        );
    }
}

/// A `fleet ingest` folder: the days as traces, their statistics and the ingest report.
const INGEST: FolderKind = FolderKind::marked("log-ingest", "the ingested days");

fn ingest(a: &IngestArgs) -> Result<()> {
    let opts = match &a.options {
        None => LogOptions::default(),
        Some(p) => {
            let text = raps::error::read_text(p)?;
            let file = p.display().to_string();
            let o: LogOptions =
                toml::from_str(&text).map_err(|e| raps::error::toml_error(&file, &text, &e))?;
            o.validate()?;
            o
        }
    };
    let mut inputs = vec![a.log.as_path()];
    inputs.extend(a.options.as_deref());
    marker::check_not_input(&a.out, &inputs, "the ingested days")?;
    INGEST.check(&a.out)?;
    let l = log::load(&a.log, &opts)?;
    for line in l.report.summary() {
        crate::say::note(line);
    }
    // Each day as the model simulates it: parked stretches cut, so that `simulate --cycle`
    // on a day file, `fleet check` and `fleet run` agree.
    let mut contents = Contents::new();
    let mut rows = Vec::new();
    for d in &l.days {
        let c = d.driven_cycle();
        let mut text = String::from(if c.grade.is_empty() {
            "time_s,speed_mps\n"
        } else {
            "time_s,speed_mps,grade\n"
        });
        for (k, v) in c.speed_mps.iter().enumerate() {
            match c.grade.get(k) {
                // Shortest round-trip form: the trace reads back bit for bit.
                Some(g) => text.push_str(&format!("{k},{v},{g}\n")),
                None => text.push_str(&format!("{k},{v}\n")),
            }
        }
        contents = contents.file(format!("{}.csv", d.cycle.name), text);
        rows.push(stats::of_day(d));
    }
    let mut buf = Vec::new();
    stats::write_csv(&mut buf, &rows)?;
    let contents = contents
        .file("stats.csv", buf)
        .file("report.json", serde_json::to_string_pretty(&l.report)?);
    folder::write(&a.out, &INGEST, contents)?;
    crate::say!(
        "wrote {} to {} (parked stretches cut: {:.0} s)",
        crate::say::count(l.days.len(), "day"),
        a.out.display(),
        l.days.iter().map(|d| d.parked_s()).sum::<f64>()
    );
    Ok(())
}
