//! Day sources of a fleet vehicle (`[[vehicle.days]]` of a manifest): log globs, route
//! classes and synthetic classes, each with its cargo, resolved into a [`DaySource`].

use super::key_line;
use super::synth::SynthClass;
use crate::cycle;
use crate::error::InputError;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use toml::Spanned;

/// Most days of one route or synth entry.
pub const MAX_ROUTE_DAYS: usize = 10_000;
/// Most log files matched by one entry.
pub const MAX_LOG_FILES: usize = 100_000;
/// Heaviest accepted cargo, kg.
pub const MAX_CARGO_KG: f64 = crate::params::validate::MAX_CARGO_MASS_KG;

#[derive(Deserialize)]
#[serde(untagged)]
pub(crate) enum CargoEntry {
    One(f64),
    Each(Vec<f64>),
    ByDate(BTreeMap<String, f64>),
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct DaysEntry {
    logs: Option<Vec<String>>,
    route: Option<String>,
    synth: Option<SynthClass>,
    days: Option<i64>,
    seed: Option<u64>,
    cargo_mass_kg: Option<CargoEntry>,
}

/// Cargo of the days of one source.
#[derive(Debug, Clone, PartialEq)]
pub enum Cargo {
    /// The vehicle's own cargo (its entry's `cargo_mass_kg`, else the preset's).
    Default,
    /// The same for every day.
    All(f64),
    /// One per day, in day order.
    PerDay(Vec<f64>),
    /// By local date (`YYYY-MM-DD`); other dates take the vehicle's cargo.
    ByDate(BTreeMap<String, f64>),
}

/// Where a vehicle's days come from.
#[derive(Debug, Clone, PartialEq)]
pub enum DaySource {
    /// Log files (CSV or GPX), each holding one or more days.
    Logs { files: Vec<PathBuf>, cargo: Cargo },
    /// `days` repetitions of one cycle (shipped name or file).
    Route {
        route: String,
        days: usize,
        cargo: Cargo,
    },
    /// `days` synthetic delivery days of a class.
    Synth {
        class: SynthClass,
        seed: u64,
        days: usize,
        cargo: Cargo,
    },
}

/// A cargo mass outside `[0, MAX_CARGO_KG]` kg (the caller names where it came from).
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("expected a cargo mass in [0, {MAX_CARGO_KG}] kg, found {0}")]
pub(crate) struct BadCargo(pub f64);

pub(crate) fn check_cargo(c: f64) -> Result<(), BadCargo> {
    if c.is_finite() && (0.0..=MAX_CARGO_KG).contains(&c) {
        Ok(())
    } else {
        Err(BadCargo(c))
    }
}

// long: one arm per kind of day source of a manifest, each naming its TOML line.
pub(crate) fn resolve_days(
    file: &str,
    text: &str,
    base: &Path,
    i: usize,
    j: usize,
    entry: &Spanned<DaysEntry>,
) -> Result<DaySource, InputError> {
    let d = entry.get_ref();
    let span = entry.span();
    let ferr = |k: &str, msg: String| {
        InputError::field(
            file,
            key_line(text, span.clone(), k),
            format!("vehicle[{i}].days[{j}].{k}"),
            msg,
        )
    };
    let kinds = d.logs.is_some() as u8 + d.route.is_some() as u8 + d.synth.is_some() as u8;
    if kinds != 1 {
        return Err(ferr(
            "logs",
            "expected exactly one of `logs`, `route` or `synth`".into(),
        ));
    }
    let count = |required: bool| -> Result<usize, InputError> {
        match d.days {
            Some(n) if n >= 1 && n as usize <= MAX_ROUTE_DAYS => Ok(n as usize),
            Some(n) => Err(ferr(
                "days",
                format!("expected a whole number of days in [1, {MAX_ROUTE_DAYS}], found {n}"),
            )),
            None if required => Err(ferr(
                "days",
                "expected `days = N` with a route or synth class".into(),
            )),
            None => Ok(0),
        }
    };
    let cargo = |n: Option<usize>| -> Result<Cargo, InputError> {
        let c = match &d.cargo_mass_kg {
            None => return Ok(Cargo::Default),
            Some(CargoEntry::One(x)) => {
                check_cargo(*x).map_err(|m| ferr("cargo_mass_kg", m.to_string()))?;
                Cargo::All(*x)
            }
            Some(CargoEntry::Each(list)) => {
                let Some(n) = n else {
                    return Err(ferr("cargo_mass_kg", "expected one number or a table by date (`{ \"2024-05-01\" = 350 }`) for log days".into()));
                };
                if list.len() != n {
                    return Err(ferr(
                        "cargo_mass_kg",
                        format!(
                            "expected {n} cargo masses (one per day), found {}",
                            list.len()
                        ),
                    ));
                }
                for x in list {
                    check_cargo(*x).map_err(|m| ferr("cargo_mass_kg", m.to_string()))?;
                }
                Cargo::PerDay(list.clone())
            }
            Some(CargoEntry::ByDate(map)) => {
                if n.is_some() {
                    return Err(ferr(
                        "cargo_mass_kg",
                        "expected one number or a list of one per day for route/synth days".into(),
                    ));
                }
                for (date, x) in map {
                    let ok =
                        date.len() == 10 && jiff::civil::Date::strptime("%Y-%m-%d", date).is_ok();
                    if !ok {
                        return Err(ferr(
                            "cargo_mass_kg",
                            format!("expected dates as YYYY-MM-DD, found `{date}`"),
                        ));
                    }
                    check_cargo(*x).map_err(|m| ferr("cargo_mass_kg", m.to_string()))?;
                }
                Cargo::ByDate(map.clone())
            }
        };
        Ok(c)
    };
    if d.seed.is_some() && d.synth.is_none() {
        return Err(ferr("seed", "`seed` applies to synth days only".into()));
    }
    if let Some(patterns) = &d.logs {
        if d.days.is_some() {
            return Err(ferr(
                "days",
                "log days come from the files: expected no `days`".into(),
            ));
        }
        if patterns.is_empty() {
            return Err(ferr("logs", "expected at least one file or glob".into()));
        }
        let mut files = Vec::new();
        for p in patterns {
            let full = base.join(p);
            let pat = full.to_string_lossy().to_string();
            let paths =
                glob::glob(&pat).map_err(|e| ferr("logs", format!("bad glob `{p}`: {e}")))?;
            let mut found: Vec<PathBuf> = paths
                .filter_map(Result::ok)
                .filter(|p| p.is_file())
                .collect();
            found.sort();
            if found.is_empty() {
                return Err(ferr(
                    "logs",
                    format!("`{p}` matches no file (relative to {})", base.display()),
                ));
            }
            for f in found {
                let ext = f
                    .extension()
                    .map(|e| e.to_string_lossy().to_ascii_lowercase())
                    .unwrap_or_default();
                if !["csv", "gpx", "txt"].contains(&ext.as_str()) {
                    return Err(ferr(
                        "logs",
                        format!("`{}`: expected a .csv or .gpx log", f.display()),
                    ));
                }
                if !files.contains(&f) {
                    files.push(f);
                }
            }
            if files.len() > MAX_LOG_FILES {
                return Err(ferr(
                    "logs",
                    format!("expected at most {MAX_LOG_FILES} files"),
                ));
            }
        }
        return Ok(DaySource::Logs {
            files,
            cargo: cargo(None)?,
        });
    }
    let n = count(true)?;
    if let Some(class) = d.synth {
        return Ok(DaySource::Synth {
            class,
            seed: d.seed.unwrap_or(0),
            days: n,
            cargo: cargo(Some(n))?,
        });
    }
    let route = d.route.clone().unwrap_or_default();
    let known = cycle::shipped_names().contains(&route.as_str());
    let resolved = if known {
        route.clone()
    } else {
        let p = base.join(&route);
        if !p.is_file() {
            return Err(ferr(
                "route",
                format!(
                    "unknown route `{route}`: expected one of {}, or a cycle file relative to the manifest",
                    cycle::shipped_names().join(", ")
                ),
            ));
        }
        p.display().to_string()
    };
    Ok(DaySource::Route {
        route: resolved,
        days: n,
        cargo: cargo(Some(n))?,
    })
}
