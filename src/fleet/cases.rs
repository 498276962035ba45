//! From a fleet day to the cases the model evaluates (docs/model.md, "Fleet days").
//!
//! - [`prepare`]: a [`FleetDay`] as the model sees it ([`PreparedDay`]): the stretches the
//!   log marks as parked with the ignition off are **cut out** of the day (speed, grade and a
//!   measured service load alike), so that neither van idles there, the reefer draws nothing
//!   and the battery neither charges nor discharges; the day's statistics ([`DayInfo`]) are
//!   of the cut day.
//! - [`case`]: the [`Case`] of a prepared day with one of its vehicle's generator options:
//!   the vehicle with that generator and the day's cargo, the fleet's prices for the
//!   vehicle's fuel, and the measured service load when the log has one (else the vehicle's),
//!   labelled with the option's fleet-wide number ([`Case::with_generator_id`]).

use super::manifest::{Fleet, FleetVehicle};
use super::{FleetDay, FleetError};
use crate::cycle::log::{Channel, cut_parked};
use crate::cycle::service::ServiceKind;
use crate::cycle::{DriveCycle, ServiceLoad};
use crate::error::InputError;
use crate::params::{Catalogue, Params};
use crate::sim::Case;
use serde::Serialize;
use std::sync::OnceLock;

/// What a day is, after the parked stretches are cut (statistics of the cut day).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DayInfo {
    /// Index into [`Fleet::vehicles`].
    pub vehicle: usize,
    /// Day number within the vehicle, from 0.
    pub index: usize,
    /// The day's cycle name (`<log stem>_<date>`, the route, or the synthetic day).
    pub label: String,
    /// Where it came from: the log file, the route, or `synth:<class>`.
    pub origin: String,
    pub date: Option<String>,
    /// Simulated seconds (parked stretches cut).
    pub duration_s: f64,
    /// Seconds standing still with the ignition on (the conventional van idles).
    pub stopped_s: f64,
    pub distance_km: f64,
    /// Seconds cut as parked with the ignition off.
    pub parked_s: f64,
    pub cargo_mass_kg: f64,
    /// Whether the service load is the log's measured one.
    pub measured_service: bool,
}

/// A day ready to become cases: its cut cycle, service load and statistics.
#[derive(Debug, Clone)]
pub struct PreparedDay {
    pub info: DayInfo,
    pub cycle: DriveCycle,
    pub service: ServiceLoad,
}

/// The battery catalogue every fleet design draws from (the embedded one).
pub fn catalogue() -> &'static Catalogue {
    static CAT: OnceLock<Catalogue> = OnceLock::new();
    CAT.get_or_init(|| Params::defaults().banks)
}

/// A day with its parked stretches cut (see the module documentation). The samples on
/// either side of a parked range become neighbours: the step between them is an ordinary
/// step (both are at or near a standstill: the log cleaner's acceleration clip brings the
/// speed to zero at a parked range).
pub fn prepare(fleet: &Fleet, day: FleetDay) -> PreparedDay {
    let v = &fleet.vehicles[day.vehicle];
    let n = day.cycle.speed_mps.len();
    let parked_s = day
        .parked
        .iter()
        .map(|(a, b)| (b.min(&n) - a.min(&n)) as f64)
        .sum();
    let mut cycle = day.cycle;
    if !day.parked.is_empty() {
        cycle.speed_mps = cut_parked(&cycle.speed_mps, &day.parked);
        if !cycle.grade.is_empty() {
            cycle.grade = cut_parked(&cycle.grade, &day.parked);
        }
    }
    let measured = day
        .channels
        .iter()
        .find(|c| c.channel == Channel::ServiceW)
        .filter(|c| c.values.len() == n);
    let service = match measured {
        Some(c) => ServiceLoad {
            name: format!("{}_service", cycle.name),
            source: cycle.source.clone(),
            kind: ServiceKind::Trace(
                cut_parked(&c.values, &day.parked)
                    .into_iter()
                    .enumerate()
                    .map(|(k, p)| (k as f64 * cycle.dt_s, p))
                    .collect(),
            ),
        },
        None => v.service.clone(),
    };
    let info = DayInfo {
        vehicle: day.vehicle,
        index: day.index,
        label: cycle.name.clone(),
        origin: day.origin,
        date: day.date,
        duration_s: cycle.duration_s(),
        stopped_s: cycle.stopped_s(),
        distance_km: cycle.distance_km(),
        parked_s,
        cargo_mass_kg: day.cargo_mass_kg,
        measured_service: measured.is_some(),
    };
    PreparedDay {
        info,
        cycle,
        service,
    }
}

/// The parameters of vehicle `v` with generator option `option` (position in its
/// `generators`) and `cargo_mass_kg`.
pub fn params(fleet: &Fleet, v: &FleetVehicle, option: usize, cargo_mass_kg: f64) -> Params {
    let mut vehicle = v.vehicle.clone();
    vehicle.generator = v.generators[option].generator.clone();
    vehicle.body.cargo_mass_kg = cargo_mass_kg;
    Params {
        vehicle,
        banks: catalogue().clone(),
        economics: fleet.economics.for_fuel(v.fuel),
    }
}

/// The case of `day` with generator option `option` (its position in the vehicle's
/// `generators`), labelled with the option's fleet-wide number.
pub fn case(fleet: &Fleet, day: &PreparedDay, option: usize) -> Result<Case, FleetError> {
    let v = &fleet.vehicles[day.info.vehicle];
    let p = params(fleet, v, option, day.info.cargo_mass_kg);
    Case::new(p, day.cycle.clone(), day.service.clone())
        .map(|c| c.with_generator_id(v.generator_ids[option]))
        .map_err(|e| {
            FleetError::Input(InputError::file(
                &day.info.origin,
                format!(
                    "vehicle `{}`, day {} ({}): {e}",
                    v.id, day.info.index, day.info.label
                ),
            ))
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parked_samples_are_cut() {
        assert_eq!(
            cut_parked(&(0..10).collect::<Vec<_>>(), &[(2, 5), (8, 9), (12, 20)]),
            vec![0, 1, 5, 6, 7, 9]
        );
    }
}
