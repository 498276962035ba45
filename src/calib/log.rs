//! Measured logs for `raps validate` and trace observations of `raps calibrate`: the
//! `time_s` CSV below, read here, or a telematics CSV or GPX log of one day read by
//! `cycle::log` (the pipeline of `fleet ingest` and `--cycle`) and taken over by
//! [`Log::from_day`].
//!
//! Columns (header names):
//! - inputs: `time_s` (s, increasing), one speed column `speed_mps`, `speed_kmh` or
//!   `speed_mph`; optional `grade` (rise over run) and `service_w` (service load, W);
//! - measured channels ([`Channel::COMPARED`]), any of: `battery_a` (charge positive, A), `battery_v` (terminal, V),
//!   `soc` (fraction 0–1), `generator_a` (A), `fuel_lph` (L/h), `engine_rpm` (rpm).
//!
//! Every number is range-checked; an error names `file:line: field`. An empty cell in a
//! measured channel is a missing sample (skipped by the metrics); inputs may not be empty.
//! A log not on a 1 s grid starting at 0 is resampled to one by linear interpolation, with a
//! notice. An interval between two samples longer than 2 s and than twice the
//! log's median interval is a gap ([`Gap`], the gap rule of the telematics cleaner,
//! [`crate::cycle::log::gap_limit_s`]): the model runs through it on interpolated inputs, but the samples inside it
//! are not measurements, so [`Log::on_steps`] gives them as missing (NaN) and `validate`
//! names each gap and leaves it out of the errors.

use crate::cycle::log::{Channel, gap_limit_s, median_interval_s};
use crate::cycle::service::ServiceKind;
use crate::cycle::{
    DriveCycle, LogOptions, LoggedDay, MAX_DURATION_S, MAX_GRADE, MAX_SPEED_MPS, ServiceLoad,
};
use crate::error::{InputError, read_text};
use crate::input::{CsvInput, CsvOptions};
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::Path;

/// The accepted range `(lo, hi)` of a measured channel in the `time_s` format and what it
/// means, for the range check; `None` for a channel the format does not read (it reads
/// [`Channel::COMPARED`]). The format's own documented ranges (docs/calibration.md): wider
/// than the telematics cleaner's [`Channel::range`] for `generator_a` (±5000 A) and
/// `engine_rpm` (to 20000 rpm).
fn time_s_range(ch: Channel) -> Option<(f64, f64, &'static str)> {
    Some(match ch {
        Channel::BatteryA => (-5000.0, 5000.0, "a current within ±5000 A"),
        Channel::BatteryV => (0.0, 1000.0, "a voltage in [0, 1000] V"),
        Channel::Soc => (
            0.0,
            1.0,
            "a fraction in [0, 1] (a percentage must be divided by 100)",
        ),
        Channel::GeneratorA => (-5000.0, 5000.0, "a current within ±5000 A"),
        Channel::FuelLph => (0.0, 500.0, "a fuel rate in [0, 500] L/h"),
        Channel::EngineRpm => (0.0, 20000.0, "an engine speed in [0, 20000] rpm"),
        _ => return None,
    })
}

/// Largest service load accepted, W.
pub const MAX_SERVICE_W: f64 = 100_000.0;

/// A stretch of a log without measurements: the samples of the 1 s grid strictly between
/// two logged samples more than a gap apart.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Gap {
    /// Time of the last sample before and the first after the gap, s from the log's start.
    pub from_s: f64,
    pub to_s: f64,
    /// File lines of those two samples.
    pub lines: (u64, u64),
    /// Grid samples inside the gap (interpolated, not measured): `[first, end)`.
    #[serde(skip)]
    pub samples: (usize, usize),
}

impl Gap {
    /// Seconds without a measurement.
    pub fn duration_s(&self) -> f64 {
        self.to_s - self.from_s
    }

    /// The gap in words: "a gap of 3.0 h from t = 3600 s to t = 14400 s (lines 3602–3603)".
    pub fn describe(&self) -> String {
        let d = self.duration_s();
        let len = if d >= 3600.0 {
            format!("{:.1} h", d / 3600.0)
        } else if d >= 120.0 {
            format!("{:.1} min", d / 60.0)
        } else {
            format!("{d:.0} s")
        };
        format!(
            "a gap of {len} from t = {} s to t = {} s (lines {}–{})",
            self.from_s, self.to_s, self.lines.0, self.lines.1
        )
    }
}

/// A measured log on a 1 s grid from t = 0.
#[derive(Debug, Clone, PartialEq)]
pub struct Log {
    pub name: String,
    pub source: String,
    /// Sample times, s (0, 1, 2, …).
    pub time_s: Vec<f64>,
    pub speed_mps: Vec<f64>,
    /// Grade per sample; empty when the log has none.
    pub grade: Vec<f64>,
    /// Service load per sample, W, when the log has it.
    pub service_w: Option<Vec<f64>>,
    /// Measured channels (NaN: missing sample).
    pub channels: BTreeMap<Channel, Vec<f64>>,
    /// Stretches without measurements (see the module docs), in time order.
    pub gaps: Vec<Gap>,
    pub notices: Vec<String>,
}

const SPEEDS: [(&str, f64); 3] = [
    ("speed_mps", 1.0),
    ("speed_kmh", 1.0 / 3.6),
    ("speed_mph", 0.44704),
];

impl Log {
    /// Reads a log file (a telematics log with the default [`LogOptions`]).
    pub fn load(path: &Path) -> Result<Log, InputError> {
        Self::load_with(path, &LogOptions::default())
    }

    /// Reads a log file: a CSV with a `time_s` column in the format above, or else a
    /// telematics CSV or GPX log of one day through the pipeline of `fleet ingest` and
    /// `--cycle` (`cycle::log`, read with `opts`; [`Log::from_day`]).
    pub fn load_with(path: &Path, opts: &LogOptions) -> Result<Log, InputError> {
        let text = read_text(path)?;
        let time_s = text
            .lines()
            .map(str::trim)
            .find(|l| !l.is_empty() && !l.starts_with('#'))
            .is_some_and(|h| h.split(',').any(|c| c.trim().trim_matches('"') == "time_s"));
        if !time_s && crate::cycle::is_log_file_with(path, &text, opts) {
            let (day, notes) = crate::cycle::log_day(path, opts)?;
            return Ok(Log::from_day(&day, notes));
        }
        let name = path
            .file_stem()
            .map(|s| s.to_string_lossy().to_string())
            .unwrap_or_else(|| "log".into());
        Log::parse(&name, &path.display().to_string(), &text)
    }

    /// Parses log text; `file` names it in errors.
    pub fn parse(name: &str, file: &str, text: &str) -> Result<Log, InputError> {
        let mut rd = CsvInput::new(file, text, CsvOptions::COMMENTED)?;
        let time_c = rd.require("time_s", "expected `time_s`")?;
        let (speed_c, speed_name, speed_k) = SPEEDS
            .iter()
            .find_map(|(n, k)| rd.column(n).map(|c| (c, *n, *k)))
            .ok_or_else(|| {
                rd.missing(
                    "speed_mps",
                    "expected one of speed_mps, speed_kmh, speed_mph",
                )
            })?;
        let grade_c = rd.column("grade");
        let service_c = rd.column(Channel::ServiceW.name());
        let chan_c: Vec<(Channel, usize, (f64, f64, &str))> = Channel::COMPARED
            .into_iter()
            .filter_map(|ch| Some((ch, rd.column(ch.name())?, time_s_range(ch)?)))
            .collect();
        let mut t = Vec::new();
        let mut lines = Vec::new();
        let mut v = Vec::new();
        let mut g = Vec::new();
        let mut s = Vec::new();
        let mut chans: BTreeMap<Channel, Vec<f64>> =
            chan_c.iter().map(|(ch, ..)| (*ch, Vec::new())).collect();
        for row in rd.rows() {
            let row = row?;
            let line = row.line;
            let num = |c: usize, field: &str, lo: f64, hi: f64, what: &str, optional: bool| {
                if row.get(c).is_empty() && optional {
                    return Ok(f64::NAN);
                }
                row.ranged(c, field, (lo, hi), what)
            };
            let ti = num(
                time_c,
                "time_s",
                0.0,
                MAX_DURATION_S as f64,
                "a time in [0, 604800] s",
                false,
            )?;
            if let Some(&prev) = t.last()
                && ti <= prev
            {
                return Err(InputError::field(
                    file,
                    line,
                    "time_s",
                    format!("expected time to increase, found {ti} after {prev}"),
                ));
            }
            t.push(ti);
            lines.push(line);
            let vmax = MAX_SPEED_MPS / speed_k;
            v.push(
                num(
                    speed_c,
                    speed_name,
                    0.0,
                    vmax,
                    &format!("a speed in [0, {vmax:.0}]"),
                    false,
                )? * speed_k,
            );
            if let Some(c) = grade_c {
                g.push(num(
                    c,
                    "grade",
                    -MAX_GRADE,
                    MAX_GRADE,
                    "a grade (rise over run) within ±1",
                    false,
                )?);
            }
            if let Some(c) = service_c {
                s.push(num(
                    c,
                    Channel::ServiceW.name(),
                    0.0,
                    MAX_SERVICE_W,
                    "a service load in [0, 100000] W",
                    false,
                )?);
            }
            for (ch, c, (lo, hi, what)) in &chan_c {
                let x = num(*c, ch.name(), *lo, *hi, what, true)?;
                chans.get_mut(ch).expect("channel").push(x);
            }
        }
        if t.len() < 2 {
            return Err(InputError::file(
                file,
                format!("expected at least 2 samples, found {}", t.len()),
            ));
        }
        let mut log = Log {
            name: name.into(),
            source: file.into(),
            time_s: t,
            speed_mps: v,
            grade: g,
            service_w: service_c.map(|_| s),
            channels: chans,
            gaps: Vec::new(),
            notices: Vec::new(),
        };
        let gaps = find_gaps(&log.time_s, &lines);
        log.regrid();
        log.gaps = gaps;
        Ok(log)
    }

    /// A day of a telematics log as a measured log: the day as the model simulates it
    /// ([`LoggedDay::driven_cycle`]: parked stretches cut, said in the notices), its service
    /// power and measured channels cut the same way; `notes` (the cleaning summary) first.
    /// Its gaps were judged by the cleaner (filled up to `log.gap_s`, longer ones parked).
    pub fn from_day(day: &LoggedDay, notes: Vec<String>) -> Log {
        let cycle = day.driven_cycle();
        let cut = |ch: Channel| {
            day.channel(ch)
                .map(|c| crate::cycle::log::cut_parked(&c.values, &day.parked))
        };
        let mut notices = notes;
        notices.extend(cycle.notices.iter().cloned());
        Log {
            name: cycle.name.clone(),
            source: cycle.source.clone(),
            time_s: (0..cycle.speed_mps.len()).map(|k| k as f64).collect(),
            speed_mps: cycle.speed_mps,
            grade: cycle.grade,
            service_w: cut(Channel::ServiceW),
            channels: Channel::COMPARED
                .into_iter()
                .filter_map(|ch| cut(ch).map(|v| (ch, v)))
                .collect(),
            gaps: Vec::new(),
            notices,
        }
    }

    /// Resamples to 1 s from t = 0 when the log is not on that grid.
    fn regrid(&mut self) {
        let t0 = self.time_s[0];
        let on_grid = self
            .time_s
            .iter()
            .enumerate()
            .all(|(i, t)| (t - t0 - i as f64).abs() < 1e-6);
        if on_grid {
            if t0 != 0.0 {
                self.notices
                    .push(format!("times shifted by {t0} s to start at 0"));
            }
            self.time_s = (0..self.time_s.len()).map(|i| i as f64).collect();
            return;
        }
        let end = self.time_s.last().copied().unwrap_or(t0) - t0;
        let n = end.floor() as usize + 1;
        let old: Vec<f64> = self.time_s.iter().map(|t| t - t0).collect();
        let re = |y: &[f64]| -> Vec<f64> {
            (0..n)
                .map(|i| {
                    let x = i as f64;
                    let j = old.partition_point(|&o| o <= x).clamp(1, old.len() - 1);
                    let (x0, x1) = (old[j - 1], old[j]);
                    let w = ((x - x0) / (x1 - x0)).clamp(0.0, 1.0);
                    y[j - 1] + w * (y[j] - y[j - 1])
                })
                .collect()
        };
        self.speed_mps = re(&self.speed_mps);
        if !self.grade.is_empty() {
            self.grade = re(&self.grade);
        }
        if let Some(s) = &self.service_w {
            self.service_w = Some(re(s));
        }
        for y in self.channels.values_mut() {
            *y = re(y);
        }
        self.notices.push(format!(
            "resampled {} samples to {n} samples at 1 s (linear interpolation)",
            old.len()
        ));
        self.time_s = (0..n).map(|i| i as f64).collect();
    }

    /// The drive cycle of the log (speed and grade).
    pub fn cycle(&self) -> DriveCycle {
        DriveCycle {
            name: self.name.clone(),
            source: self.source.clone(),
            dt_s: 1.0,
            speed_mps: self.speed_mps.clone(),
            grade: self.grade.clone(),
            notices: self.notices.clone(),
        }
    }

    /// The log's service load (`service_w` held from each sample), or `default` without one.
    pub fn service(&self, default: &ServiceLoad) -> ServiceLoad {
        match &self.service_w {
            Some(s) => ServiceLoad {
                name: format!("{} service_w", self.name),
                source: self.source.clone(),
                kind: ServiceKind::Trace(self.time_s.iter().copied().zip(s.clone()).collect()),
            },
            None => default.clone(),
        }
    }

    /// The first measured SOC, when the log has one.
    pub fn initial_soc(&self) -> Option<f64> {
        self.channels
            .get(&Channel::Soc)
            .and_then(|s| s.first().copied())
            .filter(|s| s.is_finite())
    }

    /// Measured values per step k = 1..n: a state (SOC) at the step's end `t_k`; a rate
    /// (current, voltage, fuel rate, engine speed) as the sample at `t_{k−1}`, held over the
    /// step — the zero-order hold the model applies to the service load (docs/model.md §1).
    /// Samples inside a [`Gap`] are missing (NaN).
    pub fn on_steps(&self, ch: Channel) -> Option<Vec<f64>> {
        let mut y = self.channels.get(&ch)?.clone();
        for g in &self.gaps {
            for x in y.iter_mut().take(g.samples.1).skip(g.samples.0) {
                *x = f64::NAN;
            }
        }
        let n = y.len() - 1;
        Some(if ch.is_state() {
            y[1..].to_vec()
        } else {
            y[..n].to_vec()
        })
    }

    /// Steps per `on_steps` index that lie in a gap, for `ch` (a state at the step's end, a
    /// rate at its start).
    pub fn gap_steps(&self, ch: Channel) -> Vec<bool> {
        let n = self.time_s.len();
        let mut inside = vec![false; n];
        for g in &self.gaps {
            for x in inside.iter_mut().take(g.samples.1).skip(g.samples.0) {
                *x = true;
            }
        }
        if ch.is_state() {
            inside[1..].to_vec()
        } else {
            inside[..n - 1].to_vec()
        }
    }
}

/// The gaps of a log with sample times `t` (s, increasing; any origin) and file `lines`,
/// with grid samples counted from `t[0]` on the 1 s grid that `regrid` makes.
fn find_gaps(t: &[f64], lines: &[u64]) -> Vec<Gap> {
    let Some(median) = median_interval_s(t) else {
        return Vec::new();
    };
    let limit = gap_limit_s(median);
    let t0 = t[0];
    t.windows(2)
        .enumerate()
        .filter(|(_, w)| w[1] - w[0] > limit)
        .map(|(i, w)| {
            let (a, b) = (w[0] - t0, w[1] - t0);
            // Grid samples x with a < x < b (not the measured ends).
            let first = (a + 1e-6).floor() as usize + 1;
            let end = ((b - 1e-6).ceil() as usize).max(first);
            Gap {
                from_s: a,
                to_s: b,
                lines: (lines[i], lines[i + 1]),
                samples: (first, end),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_channels_and_checks_ranges() {
        let log = Log::parse(
            "t",
            "t.csv",
            "time_s,speed_kmh,soc,battery_a\n0,0,0.9,\n1,3.6,0.89,-10\n2,7.2,0.88,-12\n",
        )
        .unwrap();
        assert_eq!(log.speed_mps, vec![0.0, 1.0, 2.0]);
        assert!(log.channels[&Channel::BatteryA][0].is_nan());
        assert_eq!(log.on_steps(Channel::Soc).unwrap(), vec![0.89, 0.88]);
        assert_eq!(log.on_steps(Channel::BatteryA).unwrap()[1], -10.0);
        let e = Log::parse("t", "t.csv", "time_s,speed_mps,soc\n0,0,0.9\n1,1,90\n")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("t.csv:3: field `soc`"), "{e}");
    }

    #[test]
    fn gaps_are_found_and_their_samples_missing() {
        // 1 Hz, then nothing from t = 3 s to t = 20 s.
        let log = Log::parse(
            "t",
            "t.csv",
            "time_s,speed_mps,soc,fuel_lph\n0,0,0.9,1\n1,0,0.9,1\n2,0,0.9,1\n3,0,0.9,1\n20,0,0.8,2\n21,0,0.8,2\n",
        )
        .unwrap();
        assert_eq!(log.gaps.len(), 1);
        let g = &log.gaps[0];
        assert_eq!(
            (g.from_s, g.to_s, g.lines, g.samples),
            (3.0, 20.0, (5, 6), (4, 20))
        );
        assert!(
            g.describe()
                .contains("17 s from t = 3 s to t = 20 s (lines 5–6)")
        );
        let soc = log.on_steps(Channel::Soc).unwrap();
        // States at steps' ends t = 1..21: t = 4..19 are in the gap.
        assert_eq!(soc.iter().filter(|v| v.is_nan()).count(), 16);
        assert!(soc[2].is_finite() && soc[3].is_nan() && soc[18].is_nan() && soc[19].is_finite());
        let fuel = log.on_steps(Channel::FuelLph).unwrap();
        assert!(
            fuel[3].is_finite() && fuel[4].is_nan() && fuel[19].is_nan() && fuel[20].is_finite()
        );
        assert_eq!(
            log.gap_steps(Channel::FuelLph)
                .iter()
                .filter(|x| **x)
                .count(),
            16
        );
        // A logger at a steady 5 s has no gaps.
        let log = Log::parse(
            "t",
            "t.csv",
            "time_s,speed_mps,soc\n0,0,0.9\n5,0,0.9\n10,0,0.9\n",
        )
        .unwrap();
        assert!(log.gaps.is_empty());
    }

    #[test]
    fn the_time_s_format_keeps_its_documented_ranges() {
        // Wider than the telematics cleaner's: engine speed to 20000 rpm, generator ±5000 A.
        let log = Log::parse(
            "t",
            "t.csv",
            "time_s,speed_mps,engine_rpm,generator_a\n0,0,15000,-200\n1,0,800,10\n",
        )
        .unwrap();
        assert_eq!(log.channels[&Channel::EngineRpm][0], 15000.0);
        assert!(Channel::EngineRpm.range().1 < 15000.0);
        assert!(Channel::GeneratorA.range().0 > -200.0);
        let e = Log::parse(
            "t",
            "t.csv",
            "time_s,speed_mps,engine_rpm\n0,0,800\n1,0,20001\n",
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.starts_with("t.csv:3: field `engine_rpm`") && e.contains("[0, 20000] rpm"),
            "{e}"
        );
        // A channel outside the compared six is not read: an ignition column is ignored.
        let log = Log::parse("t", "t.csv", "time_s,speed_mps,ignition\n0,0,1\n1,0,1\n").unwrap();
        assert!(log.channels.is_empty());
    }

    #[test]
    fn off_grid_logs_are_resampled() {
        let log = Log::parse("t", "t.csv", "time_s,speed_mps\n0,0\n2,2\n4,0\n").unwrap();
        assert_eq!(log.speed_mps, vec![0.0, 1.0, 2.0, 1.0, 0.0]);
        assert_eq!(log.notices.len(), 1);
    }
}
