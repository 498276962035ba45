//! Streaming the days of a fleet: [`FleetDays`] yields one [`FleetDay`] per (vehicle, day),
//! loading each log file only when its first day is asked for, and holding at most one file's
//! days at a time. A thousand vans × twenty logged days never sit in memory together.
//!
//! A file that cannot be used yields one `Err` and the stream goes on with the next file, so
//! a caller can stop at the first error or collect them.

use super::manifest::{Cargo, DaySource, Fleet, FleetVehicle};
use super::synth;
use crate::cycle::log::{self, CleaningReport, MeasuredChannel};
use crate::cycle::{self, DriveCycle, ServiceLoad};
use crate::error::InputError;
use std::collections::VecDeque;
use std::sync::Arc;

/// One day of one vehicle of a fleet, loaded.
#[derive(Debug, Clone)]
pub struct FleetDay {
    /// Index into [`Fleet::vehicles`].
    pub vehicle: usize,
    /// The vehicle's id.
    pub vehicle_id: String,
    /// Day number within the vehicle, from 0.
    pub index: usize,
    /// Where the day came from: the log file, the route, or `synth:<class>`.
    pub origin: String,
    /// Local date for logged and synthetic days.
    pub date: Option<String>,
    pub cycle: DriveCycle,
    /// Cargo for this day, kg.
    pub cargo_mass_kg: f64,
    /// The measured service load (a log's `service_w` channel), else `None` (use the
    /// vehicle's service load).
    pub measured_service: Option<ServiceLoad>,
    /// Measured channels of logged days.
    pub channels: Vec<MeasuredChannel>,
    /// Parked ranges of logged days.
    pub parked: Vec<(usize, usize)>,
    /// The cleaning report of the day's log file (shared by its days).
    pub report: Option<Arc<CleaningReport>>,
}

impl Fleet {
    /// Streams every day of every vehicle, in manifest order.
    pub fn days(&self) -> FleetDays<'_> {
        FleetDays::new(self, 0..self.vehicles.len())
    }

    /// Streams the days of vehicle `v` only.
    pub fn vehicle_days(&self, v: usize) -> FleetDays<'_> {
        FleetDays::new(self, v..(v + 1).min(self.vehicles.len()))
    }
}

/// The day stream (see the module docs).
pub struct FleetDays<'a> {
    fleet: &'a Fleet,
    vehicles: std::ops::Range<usize>,
    vehicle: usize,
    source: usize,
    /// Position within the source: next file (logs) or next day (route, synth).
    pos: usize,
    day_index: usize,
    buffer: VecDeque<FleetDay>,
    route_cache: Option<(String, DriveCycle)>,
    /// Logged days of the current vehicle so far: (vehicle, start, end s, file, date).
    seen: Vec<(usize, f64, f64, String, String)>,
    /// Dates the current source's logs gave, and whether its per-date values were checked.
    source_dates: std::collections::BTreeSet<String>,
    source_checked: bool,
}

/// Two logged days of one vehicle overlapping by more than this are the same day from two
/// sources, s.
pub const OVERLAP_S: f64 = 60.0;

impl<'a> FleetDays<'a> {
    fn new(fleet: &'a Fleet, vehicles: std::ops::Range<usize>) -> FleetDays<'a> {
        FleetDays {
            fleet,
            vehicle: vehicles.start,
            vehicles,
            source: 0,
            pos: 0,
            day_index: 0,
            buffer: VecDeque::new(),
            route_cache: None,
            seen: Vec::new(),
            source_dates: Default::default(),
            source_checked: false,
        }
    }

    fn day_cargo(v: &FleetVehicle, cargo: &Cargo, k: usize, date: Option<&str>) -> f64 {
        let own = v.vehicle.body.cargo_mass_kg;
        match cargo {
            Cargo::Default => own,
            Cargo::All(x) => *x,
            Cargo::PerDay(list) => list.get(k).copied().unwrap_or(own),
            Cargo::ByDate(map) => date.and_then(|d| map.get(d)).copied().unwrap_or(own),
        }
    }

    /// Produces the next item of the current source, or `None` when it is exhausted.
    // long: the day stream's state machine, one arm per source kind.
    fn step(&mut self) -> Option<Result<FleetDay, InputError>> {
        let fleet = self.fleet;
        let vi = self.vehicle;
        let v = &fleet.vehicles[vi];
        let src = v.days.get(self.source)?;
        let base = |cycle: DriveCycle, origin: String, date: Option<String>, cargo: f64| FleetDay {
            vehicle: vi,
            vehicle_id: v.id.clone(),
            index: 0,
            origin,
            date,
            cycle,
            cargo_mass_kg: cargo,
            measured_service: None,
            channels: Vec::new(),
            parked: Vec::new(),
            report: None,
        };
        match src {
            DaySource::Logs { files, cargo } => {
                let Some(path) = files.get(self.pos) else {
                    // Every file read: a per-date value that matched no day is an error.
                    if let Cargo::ByDate(map) = cargo
                        && !self.source_checked
                    {
                        self.source_checked = true;
                        let unmatched: Vec<&str> = map
                            .keys()
                            .filter(|d| !self.source_dates.contains(*d))
                            .map(String::as_str)
                            .collect();
                        if !unmatched.is_empty() {
                            return Some(Err(InputError::value(
                                format!("{}: vehicle {} cargo_mass_kg", fleet.file, v.id),
                                format!(
                                    "no logged day on {} (the logs have {}): each date must be a day of the vehicle's logs",
                                    unmatched.join(", "),
                                    if self.source_dates.is_empty() {
                                        "none".to_string()
                                    } else {
                                        self.source_dates
                                            .iter()
                                            .cloned()
                                            .collect::<Vec<_>>()
                                            .join(", ")
                                    }
                                ),
                            )));
                        }
                    }
                    return None;
                };
                self.pos += 1;
                let own;
                let opts = match &v.time_zone {
                    Some(tz) => {
                        own = crate::cycle::LogOptions {
                            time_zone: Some(tz.clone()),
                            ..fleet.log.clone()
                        };
                        &own
                    }
                    None => &fleet.log,
                };
                let log = match log::load(path, opts) {
                    Ok(l) => l,
                    Err(e) => return Some(Err(e)),
                };
                let report = Arc::new(log.report);
                self.seen.retain(|s| s.0 == vi);
                let mut twice = Vec::new();
                for d in log.days {
                    let start = d.start_unix_s;
                    let end = start + d.cycle.duration_s();
                    let clash = self
                        .seen
                        .iter()
                        .find(|s| s.3 != log.file && start.max(s.1) + OVERLAP_S < end.min(s.2));
                    if let Some(c) = clash {
                        let h = (end.min(c.2) - start.max(c.1)) / 3600.0;
                        twice.push(format!(
                            "{} of {} overlaps {} of {} by {h:.1} h",
                            d.date, log.file, c.4, c.3
                        ));
                        continue;
                    }
                    self.seen
                        .push((vi, start, end, log.file.clone(), d.date.clone()));
                    self.source_dates.insert(d.date.clone());
                    let cargo_kg = Self::day_cargo(v, cargo, 0, Some(&d.date));
                    let measured_service = d.service_load();
                    let mut day = base(d.cycle, log.file.clone(), Some(d.date), cargo_kg);
                    day.measured_service = measured_service;
                    day.channels = d.channels;
                    day.parked = d.parked;
                    day.report = Some(report.clone());
                    self.buffer.push_back(day);
                }
                if !twice.is_empty() {
                    return Some(Err(InputError::file(
                        &log.file,
                        format!(
                            "vehicle {}: the same day from two sources, not counted twice: {}; list each day once",
                            v.id,
                            twice.join(", ")
                        ),
                    )));
                }
                match self.buffer.pop_front() {
                    Some(d) => Some(Ok(d)),
                    None => self.step(),
                }
            }
            DaySource::Route { route, days, cargo } => {
                if self.pos >= *days {
                    return None;
                }
                let k = self.pos;
                self.pos += 1;
                let cached = matches!(&self.route_cache, Some((r, _)) if r == route);
                if !cached {
                    match cycle::load(route) {
                        Ok(c) => self.route_cache = Some((route.clone(), c)),
                        Err(e) => {
                            self.pos = *days;
                            return Some(Err(e));
                        }
                    }
                }
                let c = self.route_cache.as_ref().map(|(_, c)| c.clone())?;
                Some(Ok(base(
                    c,
                    route.clone(),
                    None,
                    Self::day_cargo(v, cargo, k, None),
                )))
            }
            DaySource::Synth {
                class,
                seed,
                days,
                cargo,
            } => {
                if self.pos >= *days {
                    return None;
                }
                let k = self.pos;
                self.pos += 1;
                let d = synth::day(*class, *seed, vi as u64, k as u64);
                let date = synth::date_of(k);
                Some(Ok(base(
                    d.cycle,
                    format!("synth:{}", class.as_str()),
                    Some(date),
                    Self::day_cargo(v, cargo, k, None),
                )))
            }
        }
    }
}

impl Iterator for FleetDays<'_> {
    type Item = Result<FleetDay, InputError>;

    fn next(&mut self) -> Option<Self::Item> {
        loop {
            if let Some(mut d) = self.buffer.pop_front() {
                d.index = self.day_index;
                self.day_index += 1;
                return Some(Ok(d));
            }
            if self.vehicle >= self.vehicles.end {
                return None;
            }
            match self.step() {
                Some(Ok(mut d)) => {
                    d.index = self.day_index;
                    self.day_index += 1;
                    return Some(Ok(d));
                }
                Some(Err(e)) => return Some(Err(e)),
                None => {
                    // Source exhausted: next source, or next vehicle.
                    self.source += 1;
                    self.pos = 0;
                    self.source_dates.clear();
                    self.source_checked = false;
                    let n_sources = self.fleet.vehicles[self.vehicle].days.len();
                    if self.source >= n_sources {
                        self.vehicle += 1;
                        self.source = 0;
                        self.day_index = 0;
                    }
                }
            }
        }
    }
}
