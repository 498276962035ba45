//! `--set` and price flags on a fleet: the same paths, range checks and error labels as for
//! one vehicle ([`Params::overridden`]), applied to every vehicle of a resolved [`Fleet`] and to
//! its economics (per fuel: `economics.fuel_price_per_l` sets the price of every fuel).
//!
//! What a fleet takes from elsewhere is refused with the reason: the battery catalogue
//! (`banks.*`) is the shipped one, each day's cargo comes from the manifest, and generator
//! options from each vehicle's `generators`.

use super::Fleet;
use super::cases::catalogue;
use crate::error::InputError;
use crate::params::{FlagValue, Params};

/// The `--set` path of an override (`vehicle.engine.idle_rpm=650` → `vehicle.engine.idle_rpm`).
fn path_of(spec: &str) -> &str {
    spec.split_once('=').map_or(spec, |(p, _)| p).trim()
}

/// Refuses overrides a fleet cannot take, naming the override and where the value comes from.
fn check_path(label: &str, path: &str) -> Result<(), InputError> {
    let why = if path.starts_with("banks.") || path == "banks" {
        Some("a fleet study uses the shipped battery catalogue")
    } else if path == "vehicle.body.cargo_mass_kg" {
        Some("each day's cargo comes from the manifest (`cargo_kg` of the vehicle or its days)")
    } else if path.starts_with("vehicle.generator") {
        Some("a fleet vehicle's generators come from its `generators` list in the manifest")
    } else {
        None
    };
    match why {
        Some(w) => Err(InputError::value(label, format!("not for a fleet: {w}"))),
        None => Ok(()),
    }
}

/// Applies `set` (`PATH=VALUE`, in order) and `flags` to every vehicle and to the economics
/// of `fleet`. Nothing changes unless every vehicle takes every override.
pub fn apply(fleet: &mut Fleet, set: &[String], flags: &[FlagValue]) -> Result<(), InputError> {
    if set.is_empty() && flags.is_empty() {
        return Ok(());
    }
    for s in set {
        check_path(&format!("--set {}", path_of(s)), path_of(s))?;
    }
    for f in flags {
        check_path(&f.flag, &f.path)?;
    }
    let mut next = fleet.clone();
    for v in &mut next.vehicles {
        let p = Params {
            vehicle: v.vehicle.clone(),
            banks: catalogue().clone(),
            economics: fleet.economics.for_fuel(v.fuel),
        };
        v.vehicle = p
            .overridden(&format!("fleet vehicle {}", v.id), set, flags)?
            .vehicle;
    }
    let e = &mut next.economics;
    for fuel in super::Fuel::ALL {
        let p = Params {
            vehicle: fleet
                .vehicles
                .first()
                .map_or_else(|| Params::defaults().vehicle, |v| v.vehicle.clone()),
            banks: catalogue().clone(),
            economics: fleet.economics.for_fuel(fuel),
        };
        let o = p
            .overridden(&format!("{} [economics]", fleet.file), set, flags)?
            .economics;
        e.fuel_price_per_l.insert(fuel, o.fuel_price_per_l);
        e.co2_kg_per_l.insert(fuel, o.co2_kg_per_l);
        e.electricity_price_per_kwh = o.electricity_price_per_kwh;
        e.days_per_year = o.days_per_year;
        e.years = o.years;
        e.base = o;
    }
    *fleet = next;
    Ok(())
}
