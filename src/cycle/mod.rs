//! Drive cycles and service-load cycles (docs/model.md §1–§3).
//!
//! - [`DriveCycle`]: 1 Hz speed trace (m/s) with an optional road grade, loaded from a CSV
//!   trace ([`trace`]) or expanded from a declarative composite day ([`composite`]).
//! - [`ServiceLoad`]: the auxiliary (reefer) electrical load per second ([`service`]).
//! - Logged days: telematics CSV ([`log`]) and GPX tracks ([`log::gpx`]) cleaned into one
//!   [`LoggedDay`] per day with a [`CleaningReport`]; per-day statistics in [`stats`].
//!
//! Shipped cycles live in `cycles/` and are embedded in the binary; any argument that is not a
//! shipped name is read as a path.

pub mod composite;
pub mod log;
pub mod service;
pub mod stats;
pub mod trace;

use crate::error::InputError;
use std::path::Path;

pub use log::{CleaningReport, Log, LogOptions, LoggedDay};
pub use service::ServiceLoad;
pub use stats::DayStats;

/// Speed threshold (m/s) below which a sample counts as standing still (docs/model.md §1).
pub const STOP_SPEED_MPS: f64 = 0.01;

/// Longest drive cycle accepted, s (7 days): the model simulates a working day, and the
/// limit keeps a mistyped time (e.g. milliseconds for seconds) from filling memory.
pub const MAX_DURATION_S: usize = 7 * 86_400;

/// Fastest speed accepted in a trace, m/s (360 km/h): faster is a unit mistake.
pub const MAX_SPEED_MPS: f64 = 100.0;

/// Steepest road grade accepted, rise over run (45°): steeper is most likely percent.
pub const MAX_GRADE: f64 = 1.0;

/// A drive cycle on a uniform time grid.
#[derive(Debug, Clone, PartialEq)]
pub struct DriveCycle {
    /// Name (shipped name or file stem).
    pub name: String,
    /// Where it came from (shipped file or user path), for reports.
    pub source: String,
    /// Sample spacing in seconds (1 s after loading).
    pub dt_s: f64,
    /// Speed samples `v_0..v_n` in m/s.
    pub speed_mps: Vec<f64>,
    /// Road grade per sample (rise over run); empty when the cycle has none.
    pub grade: Vec<f64>,
    /// Things the loader did that a user should know (resampling, …).
    pub notices: Vec<String>,
}

impl DriveCycle {
    /// Number of steps (samples − 1).
    pub fn steps(&self) -> usize {
        self.speed_mps.len().saturating_sub(1)
    }

    /// Duration in seconds.
    pub fn duration_s(&self) -> f64 {
        self.steps() as f64 * self.dt_s
    }

    /// Distance in km: Σ v̄·dt over the steps (trapezoid, docs/model.md §1).
    pub fn distance_km(&self) -> f64 {
        self.speed_mps
            .windows(2)
            .map(|w| 0.5 * (w[0] + w[1]) * self.dt_s)
            .sum::<f64>()
            / 1000.0
    }

    /// Grade (rise over run) between samples k−1 and k: the mean of the two samples.
    pub fn step_grade(&self, k: usize) -> f64 {
        if self.grade.is_empty() {
            0.0
        } else {
            0.5 * (self.grade[k - 1] + self.grade[k])
        }
    }

    /// Maximum speed in km/h.
    pub fn max_speed_kmh(&self) -> f64 {
        self.speed_mps.iter().cloned().fold(0.0, f64::max) * 3.6
    }

    /// Seconds spent standing still (steps with both ends below [`STOP_SPEED_MPS`]).
    pub fn stopped_s(&self) -> f64 {
        self.speed_mps
            .windows(2)
            .filter(|w| w[0] < STOP_SPEED_MPS && w[1] < STOP_SPEED_MPS)
            .count() as f64
            * self.dt_s
    }

    /// A cycle of `s` seconds standing still: `s + 1` zero samples (docs/model.md §2).
    pub fn idle(seconds: usize) -> DriveCycle {
        DriveCycle {
            name: format!("idle_{seconds}s"),
            source: "idle".into(),
            dt_s: 1.0,
            speed_mps: vec![0.0; seconds + 1],
            grade: Vec::new(),
            notices: Vec::new(),
        }
    }
}

/// Shipped drive traces and composite days, embedded at build time.
pub const SHIPPED_TRACES: &[(&str, &str)] = &[
    ("udds", include_str!("../../cycles/udds.csv")),
    ("ftp75", include_str!("../../cycles/ftp75.csv")),
    ("hwfet", include_str!("../../cycles/hwfet.csv")),
    ("nycc", include_str!("../../cycles/nycc.csv")),
    ("us06", include_str!("../../cycles/us06.csv")),
];

/// Shipped composite days (docs/model.md §2).
pub const SHIPPED_COMPOSITES: &[(&str, &str)] = &[
    (
        "industry_partner",
        include_str!("../../cycles/industry_partner.toml"),
    ),
    ("general", include_str!("../../cycles/general.toml")),
];

/// Names of every shipped drive cycle.
pub fn shipped_names() -> Vec<&'static str> {
    SHIPPED_TRACES
        .iter()
        .chain(SHIPPED_COMPOSITES)
        .map(|(n, _)| *n)
        .collect()
}

/// Loads a drive cycle by shipped name or by path (`.csv` trace or `.toml` composite, or a
/// telematics CSV or GPX log of one day read with the default [`LogOptions`]).
pub fn load(name_or_path: &str) -> Result<DriveCycle, InputError> {
    load_with(name_or_path, &LogOptions::default())
}

/// Like [`load`], reading a log with `opts` (vendor profile, column mapping, time zone and
/// shift boundary: the `[log]` table of a fleet manifest). The pieces of a composite day are
/// read with the default options.
pub fn load_with(name_or_path: &str, opts: &LogOptions) -> Result<DriveCycle, InputError> {
    load_with_base(name_or_path, None, opts)
}

/// Whether the file at `path` (with its `text`) is a telematics CSV or GPX log.
pub fn is_log_file(path: &Path, text: &str) -> bool {
    is_log_file_with(path, text, &LogOptions::default())
}

/// [`is_log_file`], where a CSV is also a log when `opts.columns` maps a role to one of its
/// headers (`columns = { time = "Zeit" }` on a file without `time_s`): the user said how
/// to read it as one.
pub fn is_log_file_with(path: &Path, text: &str, opts: &LogOptions) -> bool {
    let ext = |e: &str| path.extension().is_some_and(|x| x.eq_ignore_ascii_case(e));
    if ext("gpx") {
        return true;
    }
    if ext("toml") {
        return false;
    }
    let names = header_names(text);
    let trace_time = names.iter().any(|h| *h == "time_s" || *h == "cycSecs");
    log::looks_like_log(&names)
        || (!trace_time
            && opts
                .columns
                .values()
                .any(|c| names.iter().any(|h| h.eq_ignore_ascii_case(c.trim()))))
}

/// A log of exactly one day (a longer one is refused, naming its days and the `fleet ingest`
/// command that splits it), with the cleaning summary.
pub fn log_day(path: &Path, opts: &LogOptions) -> Result<(LoggedDay, Vec<String>), InputError> {
    let file = path.display().to_string();
    let mut l = log::load(path, opts)?;
    if l.days.len() != 1 {
        let dates: Vec<&str> = l.days.iter().map(|d| d.date.as_str()).collect();
        return Err(InputError::file(
            &file,
            format!(
                "expected a log of one day for a drive cycle, found {} days ({}): split it with `raps fleet ingest {file} --out DIR` and pass one of its day files",
                l.days.len(),
                dates.join(", ")
            ),
        ));
    }
    Ok((l.days.remove(0), l.report.summary()))
}

/// A service load as [`ServiceLoad::load`] reads it, or, from a telematics CSV or GPX log of
/// one day, its logged service power (`service_w`: a column such as `Reefer Power (kW)` or
/// `service_w`) with the parked stretches cut as the day's drive cycle cuts them (so
/// `--cycle LOG --service LOG` stay aligned second by second). Returns the cleaning notes.
pub fn load_service(
    name_or_path: &str,
    opts: &LogOptions,
) -> Result<(ServiceLoad, Vec<String>), InputError> {
    let path = Path::new(name_or_path);
    if name_or_path != "none" && path.is_file() {
        let text = crate::error::read_text(path)?;
        if is_log_file_with(path, &text, opts) {
            let (day, mut notes) = log_day(path, opts)?;
            let file = path.display().to_string();
            let Some(s) = day.driven_service_load() else {
                return Err(InputError::file(
                    &file,
                    "expected a logged service power channel for a service load (a column such as `Reefer Power (kW)`, `reefer_power_w` or `service_w`), found none: give a shipped service load, a periodic TOML or a `time_s,power_w` CSV instead",
                ));
            };
            notes.push(format!(
                "service load from {file}: its `service_w` channel, {} s{}",
                day.driven_cycle().duration_s(),
                if day.parked.is_empty() {
                    String::new()
                } else {
                    format!(", {:.0} s parked cut as from the day", day.parked_s())
                }
            ));
            return Ok((s, notes));
        }
    }
    Ok((ServiceLoad::load(name_or_path)?, Vec::new()))
}

/// Whether CSV `text` is a telematics log rather than a trace ([`log::looks_like_log`] on its
/// first line that is not a comment).
/// The names of a CSV's header line (the first that is not blank or a `#` comment).
fn header_names(text: &str) -> Vec<&str> {
    let Some(header) = text
        .lines()
        .map(str::trim)
        .find(|l| !l.is_empty() && !l.starts_with('#'))
    else {
        return Vec::new();
    };
    header
        .split(',')
        .map(|h| h.trim().trim_start_matches('\u{feff}').trim_matches('"'))
        .collect()
}

/// A telematics CSV or GPX log of one day as a drive cycle, through the same pipeline as
/// `fleet ingest` (with `opts`): the day with its parked stretches cut, the
/// cleaning summary as notices. A log of several days is refused, naming them.
fn load_log_day(path: &Path, opts: &LogOptions) -> Result<DriveCycle, InputError> {
    let (day, mut notices) = log_day(path, opts)?;
    let mut c = day.driven_cycle();
    notices.append(&mut c.notices);
    c.notices = notices;
    Ok(c)
}

/// Like [`load`], resolving relative paths against `base` (the folder of a composite file).
pub(crate) fn load_with_base(
    name_or_path: &str,
    base: Option<&Path>,
    opts: &LogOptions,
) -> Result<DriveCycle, InputError> {
    if let Some((_, text)) = SHIPPED_TRACES.iter().find(|(n, _)| *n == name_or_path) {
        return trace::parse(name_or_path, &format!("cycles/{name_or_path}.csv"), text);
    }
    if let Some((_, text)) = SHIPPED_COMPOSITES.iter().find(|(n, _)| *n == name_or_path) {
        return composite::parse(&format!("cycles/{name_or_path}.toml"), text, None);
    }
    let path = match base {
        Some(b) if Path::new(name_or_path).is_relative() => b.join(name_or_path),
        _ => Path::new(name_or_path).to_path_buf(),
    };
    if !path.is_file() {
        return Err(InputError::UnknownName {
            what: "drive cycle",
            name: name_or_path.to_string(),
            known: shipped_names().join(", "),
        });
    }
    let text = crate::error::read_text(&path)?;
    let file = path.display().to_string();
    let is_toml = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("toml"));
    if is_log_file_with(&path, &text, opts) {
        return load_log_day(&path, opts);
    }
    if is_toml {
        composite::parse(&file, &text, path.parent())
    } else {
        let stem = path
            .file_stem()
            .map(|s| s.to_string_lossy().to_string())
            .unwrap_or_else(|| file.clone());
        trace::parse(&stem, &file, &text)
    }
}
