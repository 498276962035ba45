//! The observations a calibration fits, read from a documented TOML file.
//!
//! ```toml
//! [[observation]]
//! label = "idle with the reefer on"   # shown in reports
//! quantity = "fuel_lph"   # fuel_lph (mean rate), fuel_l (total), fuel_l_per_100km,
//!                         # soc or battery_a (per-second traces; need `log` and `design`)
//! idle_s = 3600           # the input: a standstill of this many seconds, or
//! # cycle = "industry_partner"   # a drive cycle (shipped name or file), or
//! # log = "run.csv"              # a measured log (its speed, grade and service_w)
//! service = "reefer_1100w"       # service load: name, file or "none"; or service_w = 1100
//! # design = "EV12_8DA_A:1:0.70:0.75"   # a RAPS design; without it, the conventional van
//! value = 2.9             # measured value in the quantity's unit (from the log if omitted
//!                         # for fuel quantities on a log with fuel_lph; never for traces)
//! sigma = 0.6             # its uncertainty (1σ), the weight 1/σ² of its residual; for a
//!                         # trace, the uncertainty of its RMS (the trace counts as one
//!                         # observation: each of its N samples is weighted 1/(N·σ²))
//! ```
//!
//! Besides such measurements, four kinds of what fleets measure are first-class
//! (`kind = …`; docs/calibration.md, "Observation kinds"), each expanded here into the
//! measurements above, on the conventional van:
//!
//! ```toml
//! [[observation]]
//! kind = "epa_label"          # city/highway label → unadjusted UDDS and HWFET, L/100 km
//! label = "2021 label"
//! city_mpg = 15.0
//! highway_mpg = 19.0
//! test_cargo_kg = 136.0       # optional: EPA's loaded vehicle weight, curb + 300 lb
//! sigma = 0.6                 # L/100 km, each of the two
//!
//! [[observation]]
//! kind = "idle_rate"          # warm idle, L/h, with the service load given (or none)
//! label = "idle, reefer on"
//! l_per_h = 2.1
//! service = "reefer_1100w"
//! sigma = 0.2
//!
//! [[observation]]
//! kind = "fuel_card"          # litres per vehicle over a period of days
//! label = "fuel cards, March"
//! litres = 412.0
//! days = [{ cycle = "industry_partner", count = 14 }, { cycle = "general", count = 6 }]
//! sigma = 12.0
//!
//! [[observation]]
//! kind = "ecu"                # J1939 engine totals over a period: SPN 236 total idle fuel
//! label = "ECU, March"        # used, SPN 235 total idle hours, SPN 250 total fuel used
//! idle_fuel_l = 61.2
//! idle_hours = 29.5
//! sigma = 0.15                # L/h, of the idle rate idle_fuel_l / idle_hours
//! total_fuel_l = 410.0        # optional, with days and total_sigma (L)
//! days = [{ cycle = "industry_partner", count = 20 }]
//! total_sigma = 10.0
//! ```
//!
//! Relative paths are read from the observation file's folder. The service load defaults to
//! the command's `--service`. A trace observation on a log with an `soc` column starts the
//! model at the log's first SOC. Main types: [`ObservationSet`], [`Observation`], [`Quantity`].

mod kinds;

use super::log::Log;
use crate::cycle::log::Channel;
use crate::cycle::{self, DriveCycle, LogOptions, ServiceLoad};
use crate::design::Design;
use crate::error::{InputError, read_text, toml_error};
use crate::params::Catalogue;
use kinds::{File, Measure, expand};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// What is observed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Quantity {
    /// Mean fuel rate over the input, L/h.
    FuelLph,
    /// Fuel over the whole input (a day), L.
    FuelL,
    /// Fuel per distance, L/100 km.
    FuelLPer100km,
    /// SOC per second (trace).
    Soc,
    /// Battery current per second, A (trace).
    BatteryA,
}

impl Quantity {
    pub fn unit(self) -> &'static str {
        match self {
            Quantity::FuelLph => "L/h",
            Quantity::FuelL => "L",
            Quantity::FuelLPer100km => "L/100 km",
            Quantity::Soc => "-",
            Quantity::BatteryA => "A",
        }
    }

    pub fn is_trace(self) -> bool {
        matches!(self, Quantity::Soc | Quantity::BatteryA)
    }

    pub fn channel(self) -> Option<Channel> {
        match self {
            Quantity::Soc => Some(Channel::Soc),
            Quantity::BatteryA => Some(Channel::BatteryA),
            _ => None,
        }
    }
}

/// Seconds of the standstill an idle rate is simulated on.
pub const IDLE_RATE_S: u32 = 3600;

/// What the model is run on for one observation (shared by observations with equal inputs).
#[derive(Debug, Clone)]
pub struct CaseInput {
    pub cycle: DriveCycle,
    pub service: ServiceLoad,
    /// Initial SOC from a log, overriding `vehicle.control.soc_initial`.
    pub soc_initial: Option<f64>,
    /// Cargo of an EPA test, overriding `vehicle.body.cargo_mass_kg`.
    pub cargo_kg: Option<f64>,
    /// Identity of the input, for sharing.
    key: String,
}

/// One resolved observation.
#[derive(Debug, Clone)]
pub struct Observation {
    pub label: String,
    pub quantity: Quantity,
    /// Index into [`ObservationSet::inputs`].
    pub input: usize,
    /// What the predicted litres sum: `(input, weight)`, `[(input, 1)]` but for a period of
    /// days (`fuel_card`, an `ecu` total), whose litres are `Σ count·day litres`.
    pub terms: Vec<(usize, f64)>,
    pub design: Option<Design>,
    /// The design as written in the file.
    pub design_label: Option<String>,
    /// The measured value (scalars) or per-step values (traces; NaN: missing).
    pub values: Vec<f64>,
    pub sigma: f64,
    /// Line of its `[[observation]]` header.
    pub line: u64,
    /// How the input reads in reports, e.g. `cycle industry_partner, service reefer_1100w`.
    pub input_label: String,
}

/// Every observation of a file, with the inputs they run on.
#[derive(Debug, Clone)]
pub struct ObservationSet {
    pub file: String,
    pub inputs: Vec<CaseInput>,
    pub observations: Vec<Observation>,
    /// What reading the cycles and logs it names said (ignored columns, cut stretches),
    /// each prefixed with the observation's file:line: for the command to show.
    pub notices: Vec<String>,
}

/// Line of `key = …` inside the `i`-th `[[observation]]` block (or of the header).
fn line_of(text: &str, i: usize, key: Option<&str>) -> u64 {
    crate::input::entry_line(text, "observation", i, key)
}

impl ObservationSet {
    /// Reads and resolves an observation file. `default_service` is the command's
    /// `--service`; designs are parsed against `banks`.
    pub fn load(
        path: &Path,
        default_service: &ServiceLoad,
        banks: &Catalogue,
    ) -> Result<ObservationSet, InputError> {
        Self::load_with(path, default_service, banks, &LogOptions::default())
    }

    /// [`Self::load`], reading the telematics logs its observations name (as `cycle`,
    /// `days` or `log`) with `log_options` (the command's `--log-options`).
    pub fn load_with(
        path: &Path,
        default_service: &ServiceLoad,
        banks: &Catalogue,
        log_options: &LogOptions,
    ) -> Result<ObservationSet, InputError> {
        let text = read_text(path)?;
        let file = path.display().to_string();
        let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
        Self::parse_with(&file, &text, &base, default_service, banks, log_options)
    }

    /// Parses observation text; relative paths are resolved against `base`.
    pub fn parse(
        file: &str,
        text: &str,
        base: &Path,
        default_service: &ServiceLoad,
        banks: &Catalogue,
    ) -> Result<ObservationSet, InputError> {
        Self::parse_with(
            file,
            text,
            base,
            default_service,
            banks,
            &LogOptions::default(),
        )
    }

    /// [`Self::parse`] with the options telematics logs are read with.
    // long: one pass over the observation entries whose checks share the entry's resolved inputs
    // and name its TOML line.
    pub fn parse_with(
        file: &str,
        text: &str,
        base: &Path,
        default_service: &ServiceLoad,
        banks: &Catalogue,
        log_options: &LogOptions,
    ) -> Result<ObservationSet, InputError> {
        let raw: File = toml::from_str(text).map_err(|e| toml_error(file, text, &e))?;
        if raw.observation.is_empty() {
            return Err(InputError::file(
                file,
                "expected at least one [[observation]]",
            ));
        }
        let mut set = ObservationSet {
            file: file.into(),
            inputs: Vec::new(),
            observations: Vec::new(),
            notices: Vec::new(),
        };
        for (i, entry) in raw.observation.into_iter().enumerate() {
            let err = |key: &str, what: String| {
                InputError::field(
                    file,
                    line_of(text, i, Some(key)),
                    format!("observation.{key}"),
                    what,
                )
            };
            for m in expand(entry, &err)? {
                let Measure {
                    raw: r,
                    days,
                    cargo_kg,
                } = m;
                let Some(q) = r.quantity else {
                    return Err(err(
                    "quantity",
                    "expected a quantity (fuel_lph, fuel_l, fuel_l_per_100km, soc, battery_a) or a kind (epa_label, idle_rate, fuel_card, ecu)".into(),
                ));
                };
                let resolve = |p: &str| -> String {
                    let pb = PathBuf::from(p);
                    if pb.is_relative() && base.join(&pb).is_file() {
                        base.join(pb).display().to_string()
                    } else {
                        p.to_string()
                    }
                };
                if !(r.sigma.is_finite() && r.sigma > 0.0) {
                    return Err(err(
                        "sigma",
                        format!("expected a finite uncertainty > 0, found {}", r.sigma),
                    ));
                }
                let given = [r.idle_s.is_some(), r.cycle.is_some(), r.log.is_some()];
                if given.iter().filter(|g| **g).count() != 1 {
                    return Err(err(
                        "label",
                        "expected exactly one input: idle_s, cycle or log".into(),
                    ));
                }
                let service = match (&r.service, r.service_w) {
                    (Some(_), Some(_)) => {
                        return Err(err(
                            "service_w",
                            "expected either service or service_w, not both".into(),
                        ));
                    }
                    (Some(s), None) => ServiceLoad::load(&resolve(s))
                        .map_err(|e| err("service", format!("{e}")))?,
                    (None, Some(w)) if w.is_finite() && (0.0..=100_000.0).contains(&w) => {
                        ServiceLoad::constant(w)
                    }
                    (None, Some(w)) => {
                        return Err(err(
                            "service_w",
                            format!("expected a power in [0, 100000] W, found {w}"),
                        ));
                    }
                    (None, None) => default_service.clone(),
                };
                let design = r
                    .design
                    .as_deref()
                    .map(|d| Design::parse(d, banks).map_err(|e| err("design", e.to_string())))
                    .transpose()?;
                let mut log = None;
                let (cycle, what) = if let Some(s) = r.idle_s {
                    if !(1..=86_400).contains(&s) {
                        return Err(err(
                            "idle_s",
                            format!("expected a standstill of 1 to 86400 s, found {s}"),
                        ));
                    }
                    (DriveCycle::idle(s as usize), format!("standstill {s} s"))
                } else if let Some(c) = &r.cycle {
                    // A period's first day stands in for the input; its errors name `days`.
                    let key = if days.is_empty() { "cycle" } else { "days" };
                    let cy = cycle::load_with(&resolve(c), log_options)
                        .map_err(|e| err(key, e.to_string()))?;
                    let at = line_of(text, i, Some(key));
                    set.notices.extend(
                        cy.notices
                            .iter()
                            .map(|n| format!("{file}:{at}: observation.{key} {c}: {n}")),
                    );
                    (cy, format!("cycle {c}"))
                } else {
                    let p = resolve(r.log.as_deref().unwrap_or_default());
                    let l = Log::load_with(Path::new(&p), log_options)
                        .map_err(|e| err("log", e.to_string()))?;
                    let at = line_of(text, i, Some("log"));
                    let name = r.log.as_deref().unwrap_or_default();
                    set.notices.extend(
                        l.notices
                            .iter()
                            .map(|n| format!("{file}:{at}: observation.log {name}: {n}")),
                    );
                    let c = l.cycle();
                    log = Some(l);
                    (c, format!("log {}", r.log.as_deref().unwrap_or_default()))
                };
                let service = match &log {
                    Some(l) => l.service(&service),
                    None => service,
                };
                let mut soc_initial = None;
                let values = if q.is_trace() {
                    let (Some(l), Some(ch)) = (&log, q.channel()) else {
                        return Err(err(
                            "quantity",
                            "a trace quantity (soc, battery_a) needs a log".into(),
                        ));
                    };
                    if design.is_none() {
                        return Err(err(
                            "design",
                            "a trace quantity needs the RAPS design that was measured".into(),
                        ));
                    }
                    if r.value.is_some() {
                        return Err(err(
                            "value",
                            "a trace takes its values from the log; remove `value`".into(),
                        ));
                    }
                    soc_initial = l.initial_soc();
                    l.on_steps(ch).ok_or_else(|| {
                        err("quantity", format!("the log has no `{}` column", ch.name()))
                    })?
                } else {
                    // A RAPS van on a measured log starts where the log does, whatever it measures.
                    if let (Some(l), Some(_)) = (&log, &design) {
                        soc_initial = l.initial_soc();
                    }
                    let v =
                        match (r.value, &log) {
                            (Some(v), _) => v,
                            (None, Some(l)) => measured_fuel(l, q, cycle.distance_km())
                                .ok_or_else(|| {
                                    err(
                                "value",
                                "expected a value, or a log with a complete fuel_lph column".into(),
                            )
                                })?,
                            (None, None) => return Err(err("value", "expected a value".into())),
                        };
                    if !(v.is_finite() && v >= 0.0) {
                        return Err(err(
                            "value",
                            format!("expected a finite value ≥ 0, found {v}"),
                        ));
                    }
                    if q == Quantity::FuelLPer100km && cycle.distance_km() <= 0.0 {
                        return Err(err("quantity", "L/100 km needs an input that moves".into()));
                    }
                    vec![v]
                };
                let input = set.input_of(cycle, &what, &service, soc_initial, cargo_kg);
                let mut terms = vec![(input, 1.0)];
                let mut input_label = format!("{what}, service {}", service.name);
                if !days.is_empty() {
                    terms.clear();
                    let mut named = Vec::new();
                    for (c, count) in &days {
                        let cy = cycle::load_with(&resolve(c), log_options)
                            .map_err(|e| err("days", e.to_string()))?;
                        let at = line_of(text, i, Some("days"));
                        set.notices.extend(
                            cy.notices
                                .iter()
                                .map(|n| format!("{file}:{at}: observation.days {c}: {n}")),
                        );
                        let at = set.input_of(cy, &format!("cycle {c}"), &service, None, None);
                        terms.push((at, *count));
                        named.push(format!("{count} × {c}"));
                    }
                    input_label = format!("days {}, service {}", named.join(" + "), service.name);
                }
                if let Some(c) = cargo_kg {
                    input_label.push_str(&format!(", cargo {c} kg"));
                }
                set.observations.push(Observation {
                    label: r.label,
                    quantity: q,
                    input,
                    terms,
                    design,
                    design_label: r.design.clone(),
                    values,
                    sigma: r.sigma,
                    line: line_of(text, i, None),
                    input_label,
                });
            }
        }
        Ok(set)
    }

    /// The index of the input with these properties, added when new.
    fn input_of(
        &mut self,
        cycle: DriveCycle,
        what: &str,
        service: &ServiceLoad,
        soc_initial: Option<f64>,
        cargo_kg: Option<f64>,
    ) -> usize {
        let key = format!(
            "{what}|{}|{}|{:?}|{:?}",
            service.name, service.source, soc_initial, cargo_kg
        );
        match self.inputs.iter().position(|x| x.key == key) {
            Some(k) => k,
            None => {
                self.inputs.push(CaseInput {
                    cycle,
                    service: service.clone(),
                    soc_initial,
                    cargo_kg,
                    key,
                });
                self.inputs.len() - 1
            }
        }
    }

    /// Number of residuals (one per scalar, one per valid trace sample).
    pub fn residual_count(&self) -> usize {
        self.observations
            .iter()
            .map(|o| o.values.iter().filter(|v| v.is_finite()).count())
            .sum()
    }
}

/// A log's measured fuel in the unit of `q` (None when fuel_lph is missing anywhere).
fn measured_fuel(log: &Log, q: Quantity, distance_km: f64) -> Option<f64> {
    let steps = log.on_steps(Channel::FuelLph)?;
    if steps.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let litres: f64 = steps.iter().sum::<f64>() / 3600.0;
    let hours = steps.len() as f64 / 3600.0;
    match q {
        Quantity::FuelL => Some(litres),
        Quantity::FuelLph => Some(litres / hours),
        Quantity::FuelLPer100km if distance_km > 0.0 => Some(litres / distance_km * 100.0),
        _ => None,
    }
}
