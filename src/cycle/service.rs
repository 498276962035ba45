//! Service (auxiliary) load cycles (docs/model.md §3).
//!
//! Two forms:
//! - periodic phases in TOML (`phases = [{ power_w, duration_s }, …]`, repeating from t = 0),
//!   the shipped default being `reefer_1100w` (1100 W for 600 s, 0 W for 300 s);
//! - a per-second CSV with columns `time_s,power_w`, held from each sample to the next.
//!
//! The load of step k is its value at `t_{k−1}` (zero-order hold, docs/model.md §1).
//! Powers are finite, ≥ 0 W and at most [`MAX_SERVICE_W`]; durations and times are finite
//! and at most [`crate::cycle::MAX_DURATION_S`].

use crate::error::{InputError, read_text, toml_error};
use crate::input::{CsvInput, CsvOptions};
use serde::Deserialize;
use std::path::Path;

/// Largest service power accepted, W (1 MW: a van's reefer draws a few kW; more is a unit
/// mistake).
pub const MAX_SERVICE_W: f64 = 1e6;

/// The shipped service loads.
pub const SHIPPED: &[(&str, &str)] = &[(
    "reefer_1100w",
    include_str!("../../cycles/reefer_1100w.toml"),
)];

/// A service-load cycle.
#[derive(Debug, Clone, PartialEq)]
pub struct ServiceLoad {
    pub name: String,
    pub source: String,
    pub kind: ServiceKind,
}

#[derive(Debug, Clone, PartialEq)]
pub enum ServiceKind {
    /// Phases `(power_w, duration_s)` repeating from t = 0.
    Periodic(Vec<(f64, f64)>),
    /// Samples `(time_s, power_w)`, each held until the next.
    Trace(Vec<(f64, f64)>),
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PeriodicFile {
    name: Option<String>,
    phases: Vec<toml::Spanned<Phase>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Phase {
    power_w: f64,
    duration_s: f64,
}

impl ServiceLoad {
    /// The default on/off reefer load of thesis Fig. 4-5.
    pub fn default_reefer() -> ServiceLoad {
        Self::periodic("reefer_1100w", &[(1100.0, 600.0), (0.0, 300.0)])
    }

    /// A periodic load from `(power_w, duration_s)` phases.
    pub fn periodic(name: &str, phases: &[(f64, f64)]) -> ServiceLoad {
        ServiceLoad {
            name: name.into(),
            source: "built-in".into(),
            kind: ServiceKind::Periodic(phases.to_vec()),
        }
    }

    /// A constant load.
    pub fn constant(power_w: f64) -> ServiceLoad {
        Self::periodic(&format!("constant_{power_w}w"), &[(power_w, 1.0)])
    }

    /// Loads a shipped name, `none`, or a path (`.toml` periodic or `.csv` per-second).
    pub fn load(name_or_path: &str) -> Result<ServiceLoad, InputError> {
        if name_or_path == "none" {
            return Ok(Self::periodic("none", &[(0.0, 1.0)]));
        }
        if let Some((_, text)) = SHIPPED.iter().find(|(n, _)| *n == name_or_path) {
            return parse_periodic(&format!("cycles/{name_or_path}.toml"), text);
        }
        let path = Path::new(name_or_path);
        if !path.is_file() {
            return Err(InputError::UnknownName {
                what: "service load",
                name: name_or_path.into(),
                known: SHIPPED
                    .iter()
                    .map(|(n, _)| *n)
                    .chain(["none"])
                    .collect::<Vec<_>>()
                    .join(", "),
            });
        }
        let text = read_text(path)?;
        let file = path.display().to_string();
        if path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("toml"))
        {
            parse_periodic(&file, &text)
        } else {
            parse_csv(&file, &text)
        }
    }

    /// Power (W) at time `t_s`.
    pub fn power_at(&self, t_s: f64) -> f64 {
        match &self.kind {
            ServiceKind::Periodic(phases) => {
                let period: f64 = phases.iter().map(|p| p.1).sum();
                let mut t = t_s.rem_euclid(period);
                for &(p, d) in phases {
                    if t < d {
                        return p;
                    }
                    t -= d;
                }
                phases.last().map(|p| p.0).unwrap_or(0.0)
            }
            ServiceKind::Trace(samples) => {
                let i = samples.partition_point(|s| s.0 <= t_s + 1e-9);
                samples[i.saturating_sub(1)].1
            }
        }
    }

    /// Largest power the load ever asks for (W).
    pub fn max_power_w(&self) -> f64 {
        match &self.kind {
            ServiceKind::Periodic(p) => p.iter().map(|s| s.0).fold(0.0, f64::max),
            ServiceKind::Trace(p) => p.iter().map(|s| s.1).fold(0.0, f64::max),
        }
    }

    /// The load of each step `k = 1..=steps` (value at `t_{k−1}`), in W.
    pub fn per_step(&self, steps: usize, dt_s: f64) -> Result<Vec<f64>, InputError> {
        if let ServiceKind::Trace(samples) = &self.kind {
            let last = samples.last().map(|s| s.0).unwrap_or(0.0);
            let needed = (steps.saturating_sub(1)) as f64 * dt_s;
            if last + 1e-9 < needed {
                return Err(InputError::file(
                    &self.source,
                    format!(
                        "covers 0–{last} s but the drive cycle needs a load up to {needed} s: expected a trace at least as long as the cycle"
                    ),
                ));
            }
        }
        Ok((0..steps).map(|k| self.power_at(k as f64 * dt_s)).collect())
    }
}

fn parse_periodic(file: &str, text: &str) -> Result<ServiceLoad, InputError> {
    let parsed: PeriodicFile = toml::from_str(text).map_err(|e| toml_error(file, text, &e))?;
    if parsed.phases.is_empty() {
        return Err(InputError::file(
            file,
            "field `phases`: expected at least one phase",
        ));
    }
    let max_s = super::MAX_DURATION_S as f64;
    for (i, sp) in parsed.phases.iter().enumerate() {
        let line = text[..sp.span().start.min(text.len())]
            .matches('\n')
            .count() as u64
            + 1;
        let p = sp.get_ref();
        if !(p.power_w.is_finite() && (0.0..=MAX_SERVICE_W).contains(&p.power_w)) {
            return Err(InputError::field(
                file,
                line,
                format!("phases[{i}].power_w"),
                format!(
                    "expected a power in [0, {MAX_SERVICE_W}] W, found {}",
                    p.power_w
                ),
            ));
        }
        if !(p.duration_s.is_finite() && p.duration_s > 0.0 && p.duration_s <= max_s) {
            return Err(InputError::field(
                file,
                line,
                format!("phases[{i}].duration_s"),
                format!(
                    "expected a duration in (0, {max_s}] s, found {}",
                    p.duration_s
                ),
            ));
        }
    }
    let name = parsed.name.unwrap_or_else(|| {
        Path::new(file)
            .file_stem()
            .map(|s| s.to_string_lossy().to_string())
            .unwrap_or_default()
    });
    Ok(ServiceLoad {
        name,
        source: file.into(),
        kind: ServiceKind::Periodic(
            parsed
                .phases
                .iter()
                .map(|p| (p.get_ref().power_w, p.get_ref().duration_s))
                .collect(),
        ),
    })
}

fn parse_csv(file: &str, text: &str) -> Result<ServiceLoad, InputError> {
    if text.trim().is_empty() {
        return Err(InputError::file(
            file,
            "empty file: expected a header `time_s,power_w` and at least 2 samples",
        ));
    }
    let mut reader = CsvInput::new(file, text, CsvOptions::default())?;
    let col = |name: &str| {
        if reader.count(name) > 1 {
            return Err(InputError::field(
                file,
                1,
                name,
                "expected the column once, found it twice: keep only one",
            ));
        }
        reader.require(name, "expected columns `time_s,power_w`")
    };
    let (tc, pc) = (col("time_s")?, col("power_w")?);
    let mut samples: Vec<(f64, f64)> = Vec::new();
    for row in reader.rows() {
        let row = row?;
        let line = row.line;
        let get = |c: usize, field: &str| row.number(c, field);
        let t = get(tc, "time_s")?;
        let p = get(pc, "power_w")?;
        if p < 0.0 {
            return Err(InputError::field(
                file,
                line,
                "power_w",
                format!("expected a power ≥ 0 W, found {p}"),
            ));
        }
        if p > MAX_SERVICE_W {
            return Err(InputError::field(
                file,
                line,
                "power_w",
                format!("expected a power of at most {MAX_SERVICE_W} W, found {p}"),
            ));
        }
        if t > super::MAX_DURATION_S as f64 {
            return Err(InputError::field(
                file,
                line,
                "time_s",
                format!(
                    "expected times of at most {} s (7 days) in seconds, found {t}",
                    super::MAX_DURATION_S
                ),
            ));
        }
        if let Some(&(prev, _)) = samples.last() {
            if t <= prev {
                return Err(InputError::field(
                    file,
                    line,
                    "time_s",
                    format!("expected time to increase, found {t} after {prev}"),
                ));
            }
        } else if t > 0.0 {
            return Err(InputError::field(
                file,
                line,
                "time_s",
                format!("expected the first sample at t = 0, found {t}"),
            ));
        }
        samples.push((t, p));
    }
    if samples.len() < 2 {
        return Err(InputError::file(
            file,
            format!("expected at least 2 samples, found {}", samples.len()),
        ));
    }
    let name = Path::new(file)
        .file_stem()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_default();
    Ok(ServiceLoad {
        name,
        source: file.into(),
        kind: ServiceKind::Trace(samples),
    })
}
