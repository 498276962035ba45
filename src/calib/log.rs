//! Measured-log CSV reader for `raps validate` and trace observations of `raps calibrate`.
//!
//! Columns (header names):
//! - inputs: `time_s` (s, increasing), one speed column `speed_mps`, `speed_kmh` or
//!   `speed_mph`; optional `grade` (rise over run) and `service_w` (service load, W);
//! - measured channels, any of: `battery_a` (charge positive, A), `battery_v` (terminal, V),
//!   `soc` (fraction 0–1), `generator_a` (A), `fuel_lph` (L/h), `engine_rpm` (rpm).
//!
//! Every number is range-checked; an error names `file:line: field`. An empty cell in a
//! measured channel is a missing sample (skipped by the metrics); inputs may not be empty.
//! A log not on a 1 s grid starting at 0 is resampled to one by linear interpolation, with a
//! notice. The reader is small and self-contained on purpose: a general telematics loader
//! under `cycle/` can replace it by producing the same [`Log`].

use crate::cycle::service::ServiceKind;
use crate::cycle::{DriveCycle, MAX_DURATION_S, MAX_GRADE, MAX_SPEED_MPS, ServiceLoad};
use crate::error::{InputError, read_text};
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::Path;

/// A measured channel of a log.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Channel {
    BatteryA,
    BatteryV,
    Soc,
    GeneratorA,
    FuelLph,
    EngineRpm,
}

impl Channel {
    pub const ALL: [Channel; 6] = [
        Channel::BatteryA,
        Channel::BatteryV,
        Channel::Soc,
        Channel::GeneratorA,
        Channel::FuelLph,
        Channel::EngineRpm,
    ];

    /// The CSV column name.
    pub fn column(self) -> &'static str {
        match self {
            Channel::BatteryA => "battery_a",
            Channel::BatteryV => "battery_v",
            Channel::Soc => "soc",
            Channel::GeneratorA => "generator_a",
            Channel::FuelLph => "fuel_lph",
            Channel::EngineRpm => "engine_rpm",
        }
    }

    /// Unit for axis labels and reports.
    pub fn unit(self) -> &'static str {
        match self {
            Channel::BatteryA | Channel::GeneratorA => "A",
            Channel::BatteryV => "V",
            Channel::Soc => "-",
            Channel::FuelLph => "L/h",
            Channel::EngineRpm => "rpm",
        }
    }

    /// Plain-language name.
    pub fn title(self) -> &'static str {
        match self {
            Channel::BatteryA => "battery current (charge +)",
            Channel::BatteryV => "battery voltage",
            Channel::Soc => "state of charge",
            Channel::GeneratorA => "generator current",
            Channel::FuelLph => "fuel rate",
            Channel::EngineRpm => "engine speed",
        }
    }

    /// Accepted range `(lo, hi)` and what it means, for the range check.
    fn range(self) -> (f64, f64, &'static str) {
        match self {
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
        }
    }

    /// Whether the channel is a state at the end of a step (SOC) rather than a rate over it.
    pub fn is_state(self) -> bool {
        self == Channel::Soc
    }
}

/// Largest service load accepted, W.
pub const MAX_SERVICE_W: f64 = 100_000.0;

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
    pub notices: Vec<String>,
}

const SPEEDS: [(&str, f64); 3] = [
    ("speed_mps", 1.0),
    ("speed_kmh", 1.0 / 3.6),
    ("speed_mph", 0.44704),
];

impl Log {
    /// Reads a log file.
    pub fn load(path: &Path) -> Result<Log, InputError> {
        let text = read_text(path)?;
        let name = path
            .file_stem()
            .map(|s| s.to_string_lossy().to_string())
            .unwrap_or_else(|| "log".into());
        Log::parse(&name, &path.display().to_string(), &text)
    }

    /// Parses log text; `file` names it in errors.
    pub fn parse(name: &str, file: &str, text: &str) -> Result<Log, InputError> {
        let mut rd = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .comment(Some(b'#'))
            .from_reader(text.as_bytes());
        let headers = rd
            .headers()
            .map_err(|e| InputError::file(file, format!("cannot read the header line: {e}")))?
            .clone();
        let found = headers.iter().collect::<Vec<_>>().join(",");
        let col = |n: &str| headers.iter().position(|h| h == n);
        let time_c = col("time_s").ok_or_else(|| {
            InputError::field(
                file,
                1,
                "time_s",
                format!("missing column: expected `time_s` (found `{found}`)"),
            )
        })?;
        let (speed_c, speed_name, speed_k) = SPEEDS
            .iter()
            .find_map(|(n, k)| col(n).map(|c| (c, *n, *k)))
            .ok_or_else(|| {
                InputError::field(
                    file,
                    1,
                    "speed_mps",
                    format!(
                        "missing column: expected one of speed_mps, speed_kmh, speed_mph (found `{found}`)"
                    ),
                )
            })?;
        let grade_c = col("grade");
        let service_c = col("service_w");
        let chan_c: Vec<(Channel, usize)> = Channel::ALL
            .iter()
            .filter_map(|ch| col(ch.column()).map(|c| (*ch, c)))
            .collect();
        let mut t = Vec::new();
        let mut v = Vec::new();
        let mut g = Vec::new();
        let mut s = Vec::new();
        let mut chans: BTreeMap<Channel, Vec<f64>> =
            chan_c.iter().map(|(ch, _)| (*ch, Vec::new())).collect();
        for rec in rd.records() {
            let rec = rec.map_err(|e| {
                InputError::field(
                    file,
                    e.position().map(|p| p.line()).unwrap_or(0),
                    "(row)",
                    format!("malformed row: {e}"),
                )
            })?;
            let line = rec.position().map(|p| p.line()).unwrap_or(0);
            let num = |c: usize, field: &str, lo: f64, hi: f64, what: &str, optional: bool| {
                let raw = rec.get(c).unwrap_or("");
                if raw.is_empty() && optional {
                    return Ok(f64::NAN);
                }
                match raw.parse::<f64>() {
                    Ok(x) if x.is_finite() && x >= lo && x <= hi => Ok(x),
                    _ => Err(InputError::field(
                        file,
                        line,
                        field,
                        format!("expected {what}, found `{raw}`"),
                    )),
                }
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
                    "service_w",
                    0.0,
                    MAX_SERVICE_W,
                    "a service load in [0, 100000] W",
                    false,
                )?);
            }
            for (ch, c) in &chan_c {
                let (lo, hi, what) = ch.range();
                let x = num(*c, ch.column(), lo, hi, what, true)?;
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
            notices: Vec::new(),
        };
        log.regrid();
        Ok(log)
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
    pub fn on_steps(&self, ch: Channel) -> Option<Vec<f64>> {
        let y = self.channels.get(&ch)?;
        let n = y.len() - 1;
        Some(if ch.is_state() {
            y[1..].to_vec()
        } else {
            y[..n].to_vec()
        })
    }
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
    fn off_grid_logs_are_resampled() {
        let log = Log::parse("t", "t.csv", "time_s,speed_mps\n0,0\n2,2\n4,0\n").unwrap();
        assert_eq!(log.speed_mps, vec![0.0, 1.0, 2.0, 1.0, 0.0]);
        assert_eq!(log.notices.len(), 1);
    }
}
