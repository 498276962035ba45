//! Telematics and GPS logs → cleaned 1 Hz days: CSV here, GPX in [`gpx`]; both share
//! one cleaning pipeline. The main types are [`LogOptions`] (how to clean), [`Log`] (what comes
//! out: one [`LoggedDay`] per day plus a [`CleaningReport`]) and [`load`] / [`parse_csv`].
//!
//! # CSV columns
//! A header line names the columns; the `recognise` step matches them by their words and unit
//! whatever the case or punctuation (`Speed (km/h)`, `speed [mph]`, `Vehicle Speed km/h`,
//! `speedMilesPerHour`, `Engine RPM`, `IsIgnitionOn`), with a vendor [`Profile`]
//! (`log.profile`) for headers without units and explicit mapping (`log.columns`,
//! `log.units`); docs/fleet.md lists them. Lines starting with `#` are comments. A measured
//! speed beats a GPS speed, which beats lat/lon; every column not used is named with why
//! ([`CleaningReport::notices`]); two columns of one rank for one quantity are an error.
//!
//! Timestamps with a numeric offset (`+02:00`) are local time at that offset; timestamps
//! without an offset are local time; epoch numbers and `Z` times are UTC and are shifted by
//! [`LogOptions::utc_offset_h`] to find the local calendar day.
//!
//! # Cleaning, in order (every step counts what it did in the [`CleaningReport`])
//! 1. Rows: a row with a different number of fields than the header is dropped
//!    (`rows_malformed`); an empty or `NaN`/`NA`/`null` time, speed or position drops the row
//!    (`rows_missing_value`); `lat = lon = 0` is a GPS without a fix (`rows_no_fix`); small
//!    negative speeds down to −0.5 m/s are sensor noise, set to 0 (`negative_speed_clamped`).
//!    Text that is not a number, an infinite value, or a value outside its physical range (speed
//!    above [`MAX_SPEED_MPS`], latitude outside ±90°, elevation outside −500…9000 m, a channel
//!    outside its [`Channel::range`]) is an [`InputError`] naming file:line:field.
//! 2. Time order: rows are sorted by time (`out_of_order` counts rows earlier than a row before
//!    them); rows at the same time as an earlier row are dropped, the first kept (`duplicates`).
//!    A log spanning more than [`MAX_LOG_SPAN_S`] (366 days) is refused.
//! 3. Spikes (speed column): a sample above [`LogOptions::max_vehicle_speed_mps`] is replaced
//!    by its neighbours' interpolation (`speed_over_limit`); a sample that jumps away from
//!    both neighbours by more than [`LogOptions::max_accel_mps2`]·Δt and back is replaced the
//!    same way (`speed_spikes`).
//! 4. GPS (no speed column): a fix implying more than [`LogOptions::max_gps_speed_mps`] from
//!    the fix before and to the fix after is rejected (`gps_jumps`); a lasting jump keeps the
//!    fix but adds no distance for that interval (`gps_steps`, `gps_step_distance_m`). Distance
//!    is the haversine great-circle distance ([`haversine_m`]).
//! 5. Engine state and gaps (`engine.rs`, docs/fleet.md "Parked or idling"): an
//!    interval longer than 2 s and than twice the logger's median interval
//!    (`sample_interval_s`), and at most [`LogOptions::gap_s`] (60 s), is filled by linear
//!    interpolation (`gaps_interpolated`). Each stretch is judged by the engine channel
//!    (`ignition`, else `engine_rpm`), then by movement, then by the logging pattern: driven
//!    (`gaps_driven`), idled (`gaps_idle`: zero speed, engine on) or parked with the engine
//!    off — zero speed, channels `engine_rpm`, `fuel_lph`, `generator_a` and `ignition` zero,
//!    no distance (`gaps_parked`, `parked_s`, `gap_displacement_m` for how far the GPS moved
//!    meanwhile); with [`GapRule::Split`] a parked gap ends one day and starts the next
//!    (`gaps_split`).
//! 6. Days, by [`LogOptions::day_split`]: `calendar` (default) cuts at local midnight plus
//!    [`LogOptions::day_start_h`]; `gap` cuts at a gap of at least [`LogOptions::day_gap_h`]
//!    (4 h); `whole` keeps one day (at most [`MAX_DURATION_S`]). A day runs from its first to
//!    its last sample; a day shorter than [`LogOptions::min_day_s`] is dropped
//!    (`days_dropped_short`, `rows_in_dropped_days`).
//! 7. Resampling to 1 s from each day's first sample (linear; `resampled` when the input was
//!    not already on a 1 s grid). From positions: cumulative distance is interpolated and
//!    differentiated (central difference), smoothed by a centred moving average of
//!    [`LogOptions::smooth_s`] samples (the fixes first smoothed by a Kalman/RTS smoother
//!    with [`LogOptions::gps_smooth_m`], `smooth`, `gps_smoothed_samples`); samples at rest by the standstill test (`still`:
//!    windows of [`LogOptions::gps_still_window_s`], hysteresis, minimum duration; no
//!    distance between them, `gps_still_samples`) and speeds below
//!    [`LogOptions::gps_stationary_mps`] are set to 0 (`stationary_zeroed`).
//! 8. Acceleration: speeds are lowered where they rise or fall faster than
//!    [`LogOptions::max_accel_mps2`] (`accel_clipped`); the clip only ever lowers speeds.
//! 9. Grade from elevation: the least-squares slope of elevation over distance within
//!    [`LogOptions::grade_window_m`] (100 m) around each sample, clamped to
//!    ±[`LogOptions::max_grade`] (15 %) (`grade_clamped`); missing elevations and channel values
//!    are interpolated (`channel_missing`).
//!
//! More than half the rows unusable (malformed, missing, no fix, GPS jumps) is an error, not
//! a log with a few samples left.

mod channel;
mod clean;
mod clock;
mod columns;
mod engine;
mod geo;
pub mod gpx;
mod header;
mod raw;
mod recognise;
mod report;
mod resample;
mod smooth;
mod still;
mod timefmt;
mod vocab;

pub use channel::{CHANNEL_COUNT, Channel, GAP_MIN_S, gap_limit_s, median_interval_s};
pub use engine::{MOVING_MPS, OFF_MOVING_MPS};
pub use geo::{EARTH_RADIUS_M, destination, haversine_m};
pub use recognise::{Profile, looks_like_log};
pub use report::CleaningReport;

pub use timefmt::{offset_string, utc_string};

use crate::cycle::ServiceLoad;
use crate::cycle::service::ServiceKind;
use crate::cycle::{DriveCycle, MAX_DURATION_S, MAX_GRADE, MAX_SPEED_MPS};
use crate::error::{InputError, read_text};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

/// Longest span of one log file, s (366 days).
pub const MAX_LOG_SPAN_S: f64 = 366.0 * 86_400.0;

/// What a gap longer than [`LogOptions::gap_s`] means.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum GapRule {
    /// Parked with the ignition off: zero speed for the gap (default).
    Park,
    /// The gap ends the day; the next sample starts another.
    Split,
}

/// How a multi-day log is cut into days.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum DaySplit {
    /// At local midnight plus [`LogOptions::day_start_h`] (default).
    Calendar,
    /// At any gap of at least [`LogOptions::day_gap_h`].
    Gap,
    /// Never: the whole log is one day (at most 7 days long).
    Whole,
}

/// How logs are cleaned and cut into days (the `[log]` table of a fleet manifest).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LogOptions {
    /// Longest gap filled by interpolation, s (60).
    pub gap_s: f64,
    /// What a longer gap is (`park`).
    pub gap_rule: GapRule,
    /// How days are cut (`calendar`).
    pub day_split: DaySplit,
    /// Calendar days start at this local hour, h (0: midnight; 3: days run 03:00–03:00).
    pub day_start_h: f64,
    /// With `day_split = "gap"`: the shortest gap that starts a new day, h (4).
    pub day_gap_h: f64,
    /// Local offset from UTC for epoch and `Z` timestamps, h (0; −5 for US Eastern standard);
    /// [`LogOptions::time_zone`] replaces it.
    pub utc_offset_h: f64,
    /// IANA time zone of the vehicle's clock (`America/New_York`): local days and daylight
    /// saving for UTC times, and naive times placed on the time line (a fall-back hour kept).
    pub time_zone: Option<String>,
    /// With an `elapsed_s` time column: the local date of its start (`YYYY-MM-DD`); without,
    /// the log is one undated day.
    pub start_date: Option<String>,
    /// Fastest plausible speed of a delivery vehicle, m/s (45 = 162 km/h): faster samples (up
    /// to the hard limit [`MAX_SPEED_MPS`]) are spikes.
    pub max_vehicle_speed_mps: f64,
    /// Largest plausible acceleration or deceleration, m/s² (6 ≈ 0.6 g, about what tyres allow
    /// a loaded van when braking; the EPA cycles peak at 3.8): more is a sensor spike.
    pub max_accel_mps2: f64,
    /// GPS fixes implying more than this from their neighbours are jumps, m/s (60).
    pub max_gps_speed_mps: f64,
    /// Moving-average window for speeds derived from positions, samples (5; 1 = none).
    pub smooth_s: usize,
    /// Derived speeds below this are GPS jitter at a standstill, m/s (0.3).
    pub gps_stationary_mps: f64,
    /// GPS-only tracks: the window of the standstill test, s (10); rests shorter than it are
    /// not stops.
    pub gps_still_window_s: f64,
    /// GPS-only tracks: at rest when the position moves less than this over the window
    /// behind or ahead, m (5; 0: no standstill test).
    pub gps_still_m: f64,
    /// GPS-only tracks: position error σ of the constant-velocity Kalman/RTS smoother run
    /// over the fixes before the standstill test, m (2.5, a phone's; 0: off).
    pub gps_smooth_m: f64,
    /// Distance window of the grade fit, m (100).
    pub grade_window_m: f64,
    /// Grades are clamped to ±this, rise over run (0.15; public roads rarely exceed 12 %).
    pub max_grade: f64,
    /// Days shorter than this are dropped, s (60).
    pub min_day_s: f64,
    /// Most rows that may be unusable before the log is refused, share (0.5).
    pub max_dropped_share: f64,
    /// Vendor export conventions: `auto` (units from the headers), `geotab`, `samsara`,
    /// `obd` (OBD-II/J1939), `gpx` (GPX with a speed on every point).
    pub profile: Profile,
    /// Explicit column mapping, role → header: roles `time`, `speed`, `lat`, `lon`,
    /// `elevation` and the channel names of [`Channel`] (`ignition`, `fuel_lph`, …).
    pub columns: BTreeMap<String, String>,
    /// Units of mapped columns, role → unit (`speed = "km/h"`, `time = "ms"`).
    pub units: BTreeMap<String, String>,
    /// With an `engine_rpm` channel and no `ignition`: the engine runs at or above this, rpm
    /// (300).
    pub engine_on_rpm: f64,
    /// With an engine channel: a gap after an "engine on" sample is idled up to this long (a
    /// throttling logger), and parked when longer (the logger lost power), s (300).
    pub engine_on_gap_s: f64,
    /// A gap across which the position moved more than this was driven, not parked, m (200).
    pub park_move_m: f64,
    /// The longest interval the logger leaves between samples at a standstill with the engine
    /// running, s (0: detect it from the log's runs of slow standstill samples).
    pub standstill_logging_s: f64,
}

impl Default for LogOptions {
    fn default() -> Self {
        LogOptions {
            gap_s: 60.0,
            gap_rule: GapRule::Park,
            day_split: DaySplit::Calendar,
            day_start_h: 0.0,
            day_gap_h: 4.0,
            utc_offset_h: 0.0,
            time_zone: None,
            start_date: None,
            max_vehicle_speed_mps: 45.0,
            max_accel_mps2: 6.0,
            max_gps_speed_mps: 60.0,
            smooth_s: 5,
            gps_stationary_mps: 0.3,
            gps_still_window_s: 10.0,
            gps_still_m: 5.0,
            gps_smooth_m: 2.5,
            grade_window_m: 100.0,
            max_grade: 0.15,
            min_day_s: 60.0,
            max_dropped_share: 0.5,
            profile: Profile::Auto,
            columns: BTreeMap::new(),
            units: BTreeMap::new(),
            engine_on_rpm: 300.0,
            engine_on_gap_s: 300.0,
            park_move_m: 200.0,
            standstill_logging_s: 0.0,
        }
    }
}

impl LogOptions {
    /// Checks every option for range; the error names the option.
    pub fn validate(&self) -> Result<(), InputError> {
        let check = |name: &str, v: f64, lo: f64, hi: f64| -> Result<(), InputError> {
            if v.is_finite() && v >= lo && v <= hi {
                Ok(())
            } else {
                Err(InputError::value(
                    format!("log.{name}"),
                    format!("expected a number in [{lo}, {hi}], found {v}"),
                ))
            }
        };
        check("gap_s", self.gap_s, 2.0, 86_400.0)?;
        check("day_start_h", self.day_start_h, 0.0, 23.99)?;
        check("day_gap_h", self.day_gap_h, 0.1, 168.0)?;
        check("utc_offset_h", self.utc_offset_h, -14.0, 14.0)?;
        check(
            "max_vehicle_speed_mps",
            self.max_vehicle_speed_mps,
            5.0,
            MAX_SPEED_MPS,
        )?;
        check("max_accel_mps2", self.max_accel_mps2, 0.5, 20.0)?;
        check("max_gps_speed_mps", self.max_gps_speed_mps, 5.0, 340.0)?;
        check("smooth_s", self.smooth_s as f64, 1.0, 120.0)?;
        check("gps_stationary_mps", self.gps_stationary_mps, 0.0, 2.0)?;
        check("gps_still_window_s", self.gps_still_window_s, 2.0, 600.0)?;
        check("gps_still_m", self.gps_still_m, 0.0, 500.0)?;
        check("gps_smooth_m", self.gps_smooth_m, 0.0, 50.0)?;
        check("grade_window_m", self.grade_window_m, 5.0, 5000.0)?;
        check("max_grade", self.max_grade, 0.0, MAX_GRADE)?;
        check("min_day_s", self.min_day_s, 1.0, 86_400.0)?;
        check("max_dropped_share", self.max_dropped_share, 0.0, 1.0)?;
        clock::Clock::new(self)?;
        if let Some(d) = &self.start_date
            && jiff::civil::Date::strptime("%Y-%m-%d", d).is_err()
        {
            return Err(InputError::value(
                "log.start_date",
                format!("expected a date YYYY-MM-DD, found `{d}`"),
            ));
        }
        check("engine_on_rpm", self.engine_on_rpm, 1.0, 5000.0)?;
        check("engine_on_gap_s", self.engine_on_gap_s, 0.0, 86_400.0)?;
        check("park_move_m", self.park_move_m, 10.0, 100_000.0)?;
        check(
            "standstill_logging_s",
            self.standstill_logging_s,
            0.0,
            86_400.0,
        )?;
        if self.day_split == DaySplit::Gap && self.day_gap_h * 3600.0 < self.gap_s {
            return Err(InputError::value(
                "log.day_gap_h",
                format!(
                    "expected a day gap at least as long as log.gap_s ({} s), found {} h",
                    self.gap_s, self.day_gap_h
                ),
            ));
        }
        Ok(())
    }
}

/// A measured per-second channel of a day, kept for comparing the model with the vehicle.
#[derive(Debug, Clone, PartialEq)]
pub struct MeasuredChannel {
    pub channel: Channel,
    /// One value per sample of the day's cycle, in [`Channel::unit`].
    pub values: Vec<f64>,
}

/// One day of a log on the 1 s grid.
#[derive(Debug, Clone, PartialEq)]
pub struct LoggedDay {
    /// The drive cycle: name `<file stem>_<date>` (`_2`, `_3`… for later pieces of a date),
    /// source the log file, 1 s steps, speed in m/s, grade when the log has elevation.
    pub cycle: DriveCycle,
    /// Local calendar date of the day, `YYYY-MM-DD` (the date on which the day window of
    /// [`LogOptions::day_start_h`] containing the first sample begins).
    pub date: String,
    /// Local time of the first sample, ISO 8601 without offset.
    pub start_local: String,
    /// The first sample as seconds since 1970-01-01T00:00:00Z (the local clock when the log
    /// gives local times without an offset).
    pub start_unix_s: f64,
    /// Measured channels present in the log, aligned with the cycle's samples.
    pub channels: Vec<MeasuredChannel>,
    /// Sample ranges `[start, end)` parked with the ignition off (gaps, [`GapRule::Park`]).
    pub parked: Vec<(usize, usize)>,
    /// First and last line (CSV) of the rows used for this day.
    pub lines: (u64, u64),
}

impl LoggedDay {
    /// The values of channel `ch`, if the log has it.
    pub fn channel(&self, ch: Channel) -> Option<&MeasuredChannel> {
        self.channels.iter().find(|c| c.channel == ch)
    }

    /// The measured service load (`service_w` channel) as a per-second [`ServiceLoad`].
    pub fn service_load(&self) -> Option<ServiceLoad> {
        let c = self.channel(Channel::ServiceW)?;
        Some(ServiceLoad {
            name: format!("{}_service", self.cycle.name),
            source: self.cycle.source.clone(),
            kind: ServiceKind::Trace(
                c.values
                    .iter()
                    .enumerate()
                    .map(|(k, p)| (k as f64, *p))
                    .collect(),
            ),
        })
    }

    /// The measured service load of the day as the model simulates it: [`Self::service_load`]
    /// with the parked stretches cut as [`Self::driven_cycle`] cuts them.
    pub fn driven_service_load(&self) -> Option<ServiceLoad> {
        let c = self.channel(Channel::ServiceW)?;
        Some(ServiceLoad {
            name: format!("{}_service", self.cycle.name),
            source: self.cycle.source.clone(),
            kind: ServiceKind::Trace(
                cut_parked(&c.values, &self.parked)
                    .into_iter()
                    .enumerate()
                    .map(|(k, p)| (k as f64, p))
                    .collect(),
            ),
        })
    }

    /// Seconds parked with the ignition off.
    pub fn parked_s(&self) -> f64 {
        self.parked.iter().map(|(a, b)| (b - a) as f64).sum()
    }

    /// The day as the model simulates it: the drive cycle with its parked stretches cut
    /// ([`cut_parked`]), named and sourced as the day, with a notice saying what was cut.
    pub fn driven_cycle(&self) -> DriveCycle {
        let mut c = self.cycle.clone();
        if !self.parked.is_empty() {
            c.speed_mps = cut_parked(&c.speed_mps, &self.parked);
            if !c.grade.is_empty() {
                c.grade = cut_parked(&c.grade, &self.parked);
            }
            c.notices.push(format!(
                "{}: {:.0} s parked with the engine off in {} stretch(es) cut from the day",
                c.name,
                self.parked_s(),
                self.parked.len()
            ));
        }
        c
    }
}

/// `values` without the samples inside the `[start, end)` ranges of `parked`: the samples on
/// either side of a parked range become neighbours (both at a standstill: the cleaner brings
/// the speed to zero at a parked range). Ranges beyond `values` are ignored.
pub fn cut_parked<T: Copy>(values: &[T], parked: &[(usize, usize)]) -> Vec<T> {
    let mut keep = vec![true; values.len()];
    for &(a, b) in parked {
        for k in keep.iter_mut().take(b.min(values.len())).skip(a) {
            *k = false;
        }
    }
    values
        .iter()
        .zip(&keep)
        .filter(|(_, k)| **k)
        .map(|(v, _)| *v)
        .collect()
}

/// A loaded log: its days and what cleaning did.
#[derive(Debug, Clone, PartialEq)]
pub struct Log {
    pub file: String,
    pub days: Vec<LoggedDay>,
    pub report: CleaningReport,
}

/// Loads a log file: `.gpx` as GPX, anything else as CSV.
pub fn load(path: &Path, opts: &LogOptions) -> Result<Log, InputError> {
    let text = read_text(path)?;
    let file = path.display().to_string();
    let is_gpx = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("gpx"));
    if is_gpx {
        gpx::parse(&file, &text, opts)
    } else {
        parse_csv(&file, &text, opts)
    }
}

/// Parses a CSV log. `file` names the log in errors, cycle names and the report.
pub fn parse_csv(file: &str, text: &str, opts: &LogOptions) -> Result<Log, InputError> {
    opts.validate()?;
    let raw = columns::read_csv(file, text, opts)?;
    clean::finish(raw, opts)
}

/// The file stem of `file`, for cycle names.
pub(crate) fn stem_of(file: &str) -> String {
    Path::new(file)
        .file_stem()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_else(|| file.to_string())
}
