//! A first pass over a fleet's days, before any design is evaluated ([`survey`]): every log is
//! read and cleaned (so a bad file fails the run before hours of computation), every day is
//! prepared ([`super::cases::prepare`]) and its conventional van simulated, and per vehicle
//! the pass keeps only sums ([`VehicleSurvey`]): days, time, idle, distance, parked time and
//! the conventional van's fuel. It also fingerprints everything that determines a fleet
//! sweep's rows (vehicles, generators, prices, every day's speeds, grades, cargo and service
//! load). Memory stays flat in the number of days: days are streamed in small batches.

use super::cases::{self, PreparedDay};
use super::{Fleet, FleetError};
use crate::cycle::service::ServiceKind;
use crate::progress::Progress;
use rayon::prelude::*;
use serde::Serialize;

/// Days per batch of the survey (prepared and simulated in parallel).
const BATCH: usize = 32;

/// Sums over one vehicle's days.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct VehicleSurvey {
    pub days: u64,
    /// Simulated seconds (parked stretches cut).
    pub duration_s: f64,
    /// Seconds standing still with the ignition on.
    pub stopped_s: f64,
    pub distance_km: f64,
    /// Seconds cut as parked with the ignition off.
    pub parked_s: f64,
    /// Σ over days of the conventional van's fuel, L…
    pub conventional_fuel_l: f64,
    /// …and of its separate service unit's part of it, L (0 for the other service drives).
    pub conventional_unit_fuel_l: f64,
    /// Σ over days of the conventional van's fuel cost over the horizon, $ (each day's as if
    /// every day of the horizon were like it, as in J).
    pub conventional_cost_money: f64,
    /// Days whose service load is the log's measured one.
    pub measured_days: u64,
    /// Σ over days of the cargo, kg.
    pub cargo_kg: f64,
    /// Simulation steps over the days.
    pub steps: u64,
}

impl VehicleSurvey {
    /// Share of the (ignition-on) time standing still: where the conventional van idles.
    pub fn idle_share(&self) -> f64 {
        if self.duration_s > 0.0 {
            self.stopped_s / self.duration_s
        } else {
            0.0
        }
    }

    /// Mean conventional fuel, L/day.
    pub fn conventional_fuel_l_per_day(&self) -> f64 {
        self.conventional_fuel_l / self.days.max(1) as f64
    }

    /// Mean litres of the separate service unit in the conventional fuel, L/day.
    pub fn conventional_unit_fuel_l_per_day(&self) -> f64 {
        self.conventional_unit_fuel_l / self.days.max(1) as f64
    }

    /// Mean conventional fuel cost over the horizon, $.
    pub fn conventional_cost_money(&self) -> f64 {
        self.conventional_cost_money / self.days.max(1) as f64
    }
}

/// What the survey found.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Survey {
    pub vehicles: Vec<VehicleSurvey>,
    /// Days in the fleet.
    pub days: u64,
    /// Simulation steps over every day (one design on every day of every vehicle).
    pub steps: u64,
    /// blake3 (128 bits, hex) of everything that determines an evaluation's outcome.
    pub fingerprint: String,
}

/// Surveys `fleet` (see the module documentation). The first unreadable source ends it with
/// its error.
pub fn survey(fleet: &Fleet, progress: &mut dyn Progress) -> Result<Survey, FleetError> {
    let (planned, files) = fleet.planned();
    progress.stage(
        &format!(
            "reading the fleet: {} vehicle entries, {planned} route/synthetic days and {files} log files",
            fleet.vehicles.len()
        ),
        None,
    );
    let mut h = blake3::Hasher::new();
    h.update(b"raps fleet survey 1\n");
    let econ = serde_json::to_string(&fleet.economics.base).unwrap_or_default();
    h.update(econ.as_bytes());
    for (f, p) in &fleet.economics.fuel_price_per_l {
        h.update(f.as_str().as_bytes());
        h.update(&p.to_le_bytes());
    }
    for x in [
        fleet.economics.electricity_price_per_kwh,
        fleet.economics.days_per_year,
        fleet.economics.years,
    ] {
        h.update(&x.to_le_bytes());
    }
    for v in &fleet.vehicles {
        h.update(v.id.as_bytes());
        h.update(
            serde_json::to_string(&v.vehicle)
                .unwrap_or_default()
                .as_bytes(),
        );
        for (g, id) in v.generators.iter().zip(&v.generator_ids) {
            h.update(&id.to_le_bytes());
            h.update(serde_json::to_string(g).unwrap_or_default().as_bytes());
        }
        h.update(&v.weight.to_le_bytes());
        h.update(v.fuel.as_str().as_bytes());
    }
    let mut out = Survey {
        vehicles: vec![VehicleSurvey::default(); fleet.vehicles.len()],
        days: 0,
        steps: 0,
        fingerprint: String::new(),
    };
    let mut batch: Vec<PreparedDay> = Vec::with_capacity(BATCH);
    let mut days = fleet.days();
    loop {
        let next = days.next();
        let end = next.is_none();
        if let Some(d) = next {
            batch.push(cases::prepare(fleet, d?));
        }
        if batch.len() >= BATCH || (end && !batch.is_empty()) {
            let conventional: Vec<(f64, f64)> = batch
                .par_iter()
                .map(|d| {
                    cases::case(fleet, d, 0)
                        .map(|c| (c.conventional.fuel_l, c.conventional.unit_fuel_l))
                })
                .collect::<Result<_, _>>()?;
            for (d, fuel) in batch.drain(..).zip(conventional) {
                add_day(fleet, &mut out, &mut h, &d, fuel);
            }
            progress.note(&format!("read {} days", out.days));
        }
        if end {
            break;
        }
    }
    out.fingerprint = h.finalize().to_hex()[..32].to_string();
    Ok(out)
}

/// Adds a prepared day whose conventional van burnt `(fuel_l, unit_l)` (L, the separate
/// unit's part second).
fn add_day(
    fleet: &Fleet,
    out: &mut Survey,
    h: &mut blake3::Hasher,
    d: &PreparedDay,
    (fuel_l, unit_l): (f64, f64),
) {
    let i = &d.info;
    let econ = fleet.economics.for_fuel(fleet.vehicles[i.vehicle].fuel);
    let s = &mut out.vehicles[i.vehicle];
    s.days += 1;
    s.duration_s += i.duration_s;
    s.stopped_s += i.stopped_s;
    s.distance_km += i.distance_km;
    s.parked_s += i.parked_s;
    s.conventional_fuel_l += fuel_l;
    s.conventional_unit_fuel_l += unit_l;
    // As econ::costs computes the conventional van's fuel cost (and its carbon cost, 0 without
    // a carbon price), so that a saving is conventional cost − J.
    s.conventional_cost_money +=
        econ.conventional_fuel_cost_per_day(fuel_l, unit_l) * econ.horizon_days();
    s.conventional_cost_money += econ.conventional_co2_kg_per_day(fuel_l, unit_l)
        * (econ.carbon_price_per_t * 1e-3 * econ.horizon_days());
    s.measured_days += i.measured_service as u64;
    s.cargo_kg += i.cargo_mass_kg;
    s.steps += d.cycle.steps() as u64;
    out.days += 1;
    out.steps += d.cycle.steps() as u64;
    h.update(&(i.vehicle as u64).to_le_bytes());
    h.update(&(i.index as u64).to_le_bytes());
    h.update(i.label.as_bytes());
    h.update(&i.cargo_mass_kg.to_le_bytes());
    h.update(&d.cycle.dt_s.to_le_bytes());
    for x in d.cycle.speed_mps.iter().chain(&d.cycle.grade) {
        h.update(&x.to_le_bytes());
    }
    match &d.service.kind {
        ServiceKind::Periodic(p) | ServiceKind::Trace(p) => {
            for (a, b) in p {
                h.update(&a.to_le_bytes());
                h.update(&b.to_le_bytes());
            }
        }
    }
}
