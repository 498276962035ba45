//! The fleet manifest: which vehicles, which days, which prices. [`Fleet::load`] parses and
//! resolves it (presets, vehicle files, service loads, generator names, log globs) without
//! loading any day; [`Fleet::days`](super::days) then streams the days.
//!
//! ```toml
//! name = "example"                       # optional
//! description = "six vans"               # optional
//! generators_file = "gens.toml"          # optional: a generator catalogue replacing the embedded one
//!
//! [economics]                            # optional; every key optional
//! preset = "canada_2025"                 # economics preset or file (relative to this file); default thesis_ontario_2016
//! fuel_price_per_l = { gasoline = 1.50, diesel = 1.65 }   # or one number for every fuel (1.5)
//! co2_kg_per_l = { gasoline = 2.31, diesel = 2.69 }       # or one number
//! electricity_price_per_kwh = 0.14       # $/kWh (0.14)
//! days_per_year = 260                    # (260)
//! years = 5                              # horizon (5)
//! capital_budget_money = 60000             # optional: the whole fleet's RAPS budget
//!
//! [log]                                  # optional: cleaning options of every log (cycle::log::LogOptions)
//! gap_s = 60
//! gap_rule = "park"                      # or "split"
//! day_split = "calendar"                 # or "gap", "whole"
//! utc_offset_h = -5
//!
//! [[vehicle]]
//! id = "van-01"                          # unique
//! preset = "gmc_savana_2500"             # or vehicle_file = "vans/custom.toml" (relative to this file)
//! fuel = "gasoline"                      # optional: default from the engine's fuel density
//! service = "reefer_1100w"               # shipped name, "none", or a file (.toml periodic, .csv per second)
//! generators = ["own", "belt_14v_250a"]   # catalogue names, `own` = the preset's; default: own
//! count = 12                             # identical vans this entry stands for; or weight = 12.5
//! cargo_mass_kg = 400                    # optional: every day of this vehicle
//!
//! [[vehicle.days]]                       # exactly one of logs, route, synth
//! logs = ["example/van01/*.csv", "example/van01/*.gpx"]   # globs relative to this file
//! cargo_mass_kg = 350                    # optional: a number, or { "2024-05-01" = 350 } by date
//!
//! [[vehicle.days]]
//! route = "industry_partner"             # shipped cycle/composite name, or a file
//! days = 5
//! cargo_mass_kg = [300, 350, 400, 450, 500]   # optional: one number, or one per day
//!
//! [[vehicle.days]]
//! synth = "urban"                        # synthetic delivery days: urban, suburban, regional
//! days = 3
//! seed = 7
//! ```
//!
//! Every number is range-checked; every error names `file:line:field`.

use super::economics::{EconomicsEntry, economics};
use super::generators::{GeneratorCatalogue, NamedGenerator, OWN};
use super::sources::{DaysEntry, check_cargo, resolve_days};
use super::{Fuel, key_line};
use crate::cycle::log::LogOptions;
use crate::cycle::{self, ServiceLoad};
use crate::error::{InputError, read_text, toml_error};
use crate::params::VEHICLES;
use crate::vehicle::Vehicle;
use serde::Deserialize;
use std::path::{Path, PathBuf};
use toml::Spanned;

pub use super::economics::FleetEconomics;
pub use super::sources::{Cargo, DaySource, MAX_CARGO_KG, MAX_LOG_FILES, MAX_ROUTE_DAYS};

/// Most vehicle entries in one manifest.
pub const MAX_VEHICLES: usize = 100_000;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ManifestFile {
    name: Option<String>,
    #[allow(dead_code)]
    description: Option<String>,
    generators_file: Option<Spanned<String>>,
    economics: Option<Spanned<EconomicsEntry>>,
    log: Option<Spanned<LogOptions>>,
    vehicle: Vec<Spanned<VehicleEntry>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct VehicleEntry {
    id: String,
    preset: Option<String>,
    vehicle_file: Option<String>,
    fuel: Option<Fuel>,
    service: Option<String>,
    #[serde(default)]
    generators: Vec<String>,
    count: Option<i64>,
    weight: Option<f64>,
    cargo_mass_kg: Option<f64>,
    /// IANA time zone of this vehicle's logs (replaces `[log] time_zone`).
    time_zone: Option<String>,
    #[serde(default)]
    days: Vec<Spanned<DaysEntry>>,
}

/// A resolved vehicle entry.
#[derive(Debug, Clone, PartialEq)]
pub struct FleetVehicle {
    pub id: String,
    /// The preset name or vehicle file.
    pub vehicle_source: String,
    /// The vehicle, validated, with the entry's cargo applied.
    pub vehicle: Vehicle,
    pub fuel: Fuel,
    pub service: ServiceLoad,
    /// Generator options (at least one; the preset's own, named `own`, by default).
    pub generators: Vec<NamedGenerator>,
    /// The fleet-wide number of each option ([`crate::design::Design::generator`]): 0 for
    /// the preset's own, else its index in [`Fleet::generator_names`].
    pub generator_ids: Vec<u32>,
    /// How many identical vehicles this entry stands for (count or weight).
    pub weight: f64,
    /// IANA time zone of this vehicle's logs, if it has its own.
    pub time_zone: Option<String>,
    pub days: Vec<DaySource>,
}

/// A resolved fleet manifest.
#[derive(Debug, Clone, PartialEq)]
pub struct Fleet {
    pub file: String,
    /// Folder that relative paths are resolved against.
    pub base: PathBuf,
    pub name: String,
    pub economics: FleetEconomics,
    pub log: LogOptions,
    pub vehicles: Vec<FleetVehicle>,
    /// Generator option numbers: `generator_names[id]`; `[0]` is `own` (each vehicle's
    /// preset generator), then the catalogue generators any vehicle offers, numbered from 1
    /// in catalogue order.
    pub generator_names: Vec<String>,
}

impl Fleet {
    /// Reads, parses and resolves a manifest file.
    pub fn load(path: &Path) -> Result<Fleet, InputError> {
        let text = read_text(path)?;
        let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
        Self::parse(&path.display().to_string(), &text, &base)
    }

    /// Parses and resolves manifest `text`; relative paths are resolved against `base`.
    pub fn parse(file: &str, text: &str, base: &Path) -> Result<Fleet, InputError> {
        let m: ManifestFile = toml::from_str(text).map_err(|e| toml_error(file, text, &e))?;
        let ferr = |line: u64, field: &str, msg: String| InputError::field(file, line, field, msg);
        let catalogue = match &m.generators_file {
            None => GeneratorCatalogue::embedded(),
            Some(g) => GeneratorCatalogue::load(Some(&base.join(g.get_ref())))?,
        };
        let economics = economics(file, text, base, m.economics.as_ref())?;
        let log = match &m.log {
            None => LogOptions::default(),
            Some(l) => {
                l.get_ref().validate().map_err(|e| {
                    let (field, msg) = match &e {
                        InputError::Value { field, expected } => (field.clone(), expected.clone()),
                        other => ("log".to_string(), other.to_string()),
                    };
                    let key = field.trim_start_matches("log.");
                    ferr(key_line(text, l.span(), key), &field, msg)
                })?;
                l.get_ref().clone()
            }
        };
        if m.vehicle.is_empty() {
            return Err(InputError::file(
                file,
                "field `vehicle`: expected at least one [[vehicle]]",
            ));
        }
        if m.vehicle.len() > MAX_VEHICLES {
            return Err(InputError::file(
                file,
                format!(
                    "field `vehicle`: expected at most {MAX_VEHICLES} entries, found {}",
                    m.vehicle.len()
                ),
            ));
        }
        let mut vehicles: Vec<FleetVehicle> = Vec::with_capacity(m.vehicle.len());
        for (i, entry) in m.vehicle.iter().enumerate() {
            let v = resolve_vehicle(file, text, base, &catalogue, i, entry)?;
            if vehicles.iter().any(|o| o.id == v.id) {
                return Err(ferr(
                    key_line(text, entry.span(), "id"),
                    &format!("vehicle[{i}].id"),
                    format!("`{}` appears twice: expected unique ids", v.id),
                ));
            }
            vehicles.push(v);
        }
        let name = m.name.unwrap_or_else(|| crate::cycle::log::stem_of(file));
        // Fleet-wide generator numbers: 0 = own, then the offered catalogue entries.
        let mut generator_names = vec![OWN.to_string()];
        for n in catalogue.names() {
            let offered = vehicles
                .iter()
                .any(|v| v.generators.iter().any(|g| g.name == n));
            if offered && n != OWN {
                generator_names.push(n.to_string());
            }
        }
        for v in &mut vehicles {
            v.generator_ids = v
                .generators
                .iter()
                .map(|g| {
                    generator_names
                        .iter()
                        .position(|n| *n == g.name)
                        .unwrap_or(0) as u32
                })
                .collect();
        }
        Ok(Fleet {
            file: file.to_string(),
            base: base.to_path_buf(),
            name,
            economics,
            log,
            vehicles,
            generator_names,
        })
    }

    /// Weighted number of vehicles (Σ count/weight).
    pub fn weighted_vehicles(&self) -> f64 {
        self.vehicles.iter().map(|v| v.weight).sum()
    }

    /// Every file the fleet reads: the manifest, its log files and routes (outputs must name
    /// none of them).
    pub fn input_files(&self) -> Vec<PathBuf> {
        let mut out = vec![PathBuf::from(&self.file)];
        for v in &self.vehicles {
            for d in &v.days {
                match d {
                    DaySource::Logs { files, .. } => out.extend(files.iter().cloned()),
                    DaySource::Route { route, .. } => out.push(PathBuf::from(route)),
                    DaySource::Synth { .. } => {}
                }
            }
        }
        out
    }

    /// Days a full pass will yield from routes and synth entries, and the log files it will
    /// read (each holding one or more days).
    pub fn planned(&self) -> (usize, usize) {
        let mut days = 0;
        let mut files = 0;
        for v in &self.vehicles {
            for d in &v.days {
                match d {
                    DaySource::Logs { files: f, .. } => files += f.len(),
                    DaySource::Route { days: n, .. } | DaySource::Synth { days: n, .. } => {
                        days += n
                    }
                }
            }
        }
        (days, files)
    }
}

// long: one check per field of a manifest's vehicle entry, each naming its TOML line.
fn resolve_vehicle(
    file: &str,
    text: &str,
    base: &Path,
    catalogue: &GeneratorCatalogue,
    i: usize,
    entry: &Spanned<VehicleEntry>,
) -> Result<FleetVehicle, InputError> {
    let e = entry.get_ref();
    let span = entry.span();
    let line = |k: &str| key_line(text, span.clone(), k);
    let at = |k: &str| format!("vehicle[{i}].{k}");
    let ferr = |k: &str, msg: String| InputError::field(file, line(k), at(k), msg);
    if e.id.trim().is_empty() || e.id.len() > 128 || e.id.contains(['/', '\\']) {
        return Err(ferr(
            "id",
            format!(
                "expected a non-empty id of at most 128 characters without slashes, found `{}`",
                e.id
            ),
        ));
    }
    let (mut vehicle, vehicle_source) = match (&e.preset, &e.vehicle_file) {
        (Some(p), None) => {
            let Some((_, t)) = VEHICLES.iter().find(|(n, _)| n == p) else {
                let known: Vec<&str> = VEHICLES.iter().map(|(n, _)| *n).collect();
                return Err(ferr(
                    "preset",
                    format!("unknown preset `{p}`: expected one of {}", known.join(", ")),
                ));
            };
            (
                toml::from_str::<Vehicle>(t).expect("embedded preset parses"),
                p.clone(),
            )
        }
        (None, Some(f)) => {
            let path = base.join(f);
            if !path.is_file() {
                return Err(ferr(
                    "vehicle_file",
                    format!("no such file `{}`", path.display()),
                ));
            }
            let vf = path.display().to_string();
            let vt = read_text(&path)?;
            let v: Vehicle = toml::from_str(&vt).map_err(|err| toml_error(&vf, &vt, &err))?;
            crate::params::validate::vehicle(&v)
                .map_err(|m| InputError::file(&vf, m.to_string()))?;
            (v, vf)
        }
        _ => {
            return Err(ferr(
                "preset",
                "expected exactly one of `preset` or `vehicle_file`".into(),
            ));
        }
    };
    if let Some(c) = e.cargo_mass_kg {
        check_cargo(c).map_err(|m| ferr("cargo_mass_kg", m.to_string()))?;
        vehicle.body.cargo_mass_kg = c;
    }
    let fuel = e
        .fuel
        .unwrap_or_else(|| Fuel::of_density(vehicle.engine.fuel_density_kgpl));
    let service_name = e.service.clone().unwrap_or_else(|| "reefer_1100w".into());
    let shipped = service_name == "none"
        || cycle::service::SHIPPED
            .iter()
            .any(|(n, _)| *n == service_name);
    let service_arg = if shipped {
        service_name.clone()
    } else {
        base.join(&service_name).display().to_string()
    };
    let service = ServiceLoad::load(&service_arg).map_err(|err| match err {
        InputError::UnknownName { known, .. } => ferr("service", format!("unknown service load `{service_name}`: expected one of {known}, or a file relative to the manifest")),
        other => other,
    })?;
    let own = NamedGenerator::new(
        OWN,
        &format!("the generator of {vehicle_source}"),
        vehicle.generator.clone(),
    );
    let generators = if e.generators.is_empty() {
        vec![own]
    } else {
        let mut out: Vec<NamedGenerator> = Vec::new();
        for g in &e.generators {
            if out.iter().any(|o| o.name == *g) {
                return Err(ferr("generators", format!("`{g}` appears twice")));
            }
            if g == OWN {
                out.push(own.clone());
                continue;
            }
            let found = catalogue.get(g).map_err(|_| {
                ferr(
                    "generators",
                    format!(
                        "unknown generator `{g}`: expected `{OWN}` or one of {}",
                        catalogue.names().join(", ")
                    ),
                )
            })?;
            out.push(found.clone());
        }
        out
    };
    let weight = match (e.count, e.weight) {
        (Some(c), None) if (1..=1_000_000).contains(&c) => c as f64,
        (Some(c), None) => {
            return Err(ferr(
                "count",
                format!("expected a whole number in [1, 1000000], found {c}"),
            ));
        }
        (None, Some(w)) if w.is_finite() && w > 0.0 && w <= 1e6 => w,
        (None, Some(w)) => {
            return Err(ferr(
                "weight",
                format!("expected a number in (0, 1000000], found {w}"),
            ));
        }
        (None, None) => 1.0,
        (Some(_), Some(_)) => {
            return Err(ferr(
                "weight",
                "expected either `count` or `weight`, not both".into(),
            ));
        }
    };
    if e.days.is_empty() {
        return Err(ferr(
            "days",
            "expected at least one [[vehicle.days]] entry (logs, route or synth)".into(),
        ));
    }
    if let Some(tz) = &e.time_zone {
        let o = LogOptions {
            time_zone: Some(tz.clone()),
            ..LogOptions::default()
        };
        o.validate()
            .map_err(|err| ferr("time_zone", err.to_string()))?;
    }
    let mut days = Vec::with_capacity(e.days.len());
    for (j, d) in e.days.iter().enumerate() {
        days.push(resolve_days(file, text, base, i, j, d)?);
    }
    Ok(FleetVehicle {
        id: e.id.clone(),
        vehicle_source,
        vehicle,
        fuel,
        service,
        generators,
        generator_ids: Vec::new(),
        weight,
        time_zone: e.time_zone.clone(),
        days,
    })
}
