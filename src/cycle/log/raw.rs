//! The log pipeline's raw samples: one sample ([`Raw`]) and a whole file's samples
//! ([`RawLog`]), their channels indexed by [`super::Channel::index`]. The readers (CSV in
//! [`super::columns`], GPX in [`super::gpx`]) produce a [`RawLog`]; [`super::clean`] and
//! [`super::resample`] consume it.

use super::channel::CHANNEL_COUNT;
use super::report::CleaningReport;

/// One raw sample of a log, in SI units; `NaN` where a value is absent.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Raw {
    /// Line in the file (CSV row or GPX `<trkpt>`).
    pub line: u64,
    /// Seconds since 1970 (UTC; the local clock for times without an offset).
    pub t_s: f64,
    /// Local clock minus `t_s`, s.
    pub offset_s: f64,
    pub speed_mps: f64,
    pub lat_deg: f64,
    pub lon_deg: f64,
    pub elevation_m: f64,
    pub channels: [f64; CHANNEL_COUNT],
    /// GPX track segment (no distance is counted between segments); 0 for CSV.
    pub segment: u32,
}

/// A whole file's raw samples and what is known about its columns.
#[derive(Debug, Clone)]
pub(crate) struct RawLog {
    pub file: String,
    pub samples: Vec<Raw>,
    /// Speed from a column (else from positions).
    pub has_speed: bool,
    pub has_elevation: bool,
    pub channels_present: [bool; CHANNEL_COUNT],
    /// The time column's name, for errors.
    pub time_field: String,
    /// Times are seconds since the log's start with no date: one undated day.
    pub undated: bool,
    pub report: CleaningReport,
}
