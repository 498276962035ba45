//! The words of header names: [`Profile`] (a vendor's conventions), and [`classify`], which
//! says what one header ([`Header`]: words and unit) claims to be — time, speed, position,
//! elevation or a channel — at what scale and rank. [`super::recognise`] weighs the claims of
//! a whole header line.

use super::channel::Channel;
use super::header::Header;
use serde::{Deserialize, Serialize};

/// A vendor's export conventions (`log.profile`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Profile {
    /// Units from the headers only (default).
    #[default]
    Auto,
    /// Geotab (MyGeotab `LogRecord`/`StatusData` exports): `DateTime` in UTC, a bare
    /// `Speed` in km/h, `Ignition`/`IsIgnitionOn`.
    Geotab,
    /// Samsara (vehicle stats history): `time`, `speedMilesPerHour`/bare speed in mph,
    /// `engineStates` (On/Idle/Off), `ecuSpeedMph`, `engineRpm`, `obdOdometerMeters`.
    Samsara,
    /// A generic OBD-II/J1939 logger: a bare `Vehicle Speed`/`Wheel-Based Vehicle Speed`
    /// (PID 0x0D, SPN 84) in km/h, `Engine Speed`/`Engine RPM` (SPN 190), `Engine Fuel
    /// Rate` in L/h (SPN 183), `Engine Total Fuel Used` (SPN 250) and `Engine Total Idle
    /// Fuel Used` (SPN 236) in litres.
    #[serde(alias = "j1939", alias = "obd2")]
    Obd,
    /// GPX whose track points carry a speed (`<speed>` or a `speed` extension, m/s): the
    /// speed is required on every point and beats the positions.
    Gpx,
}

impl Profile {
    pub fn as_str(self) -> &'static str {
        match self {
            Profile::Auto => "auto",
            Profile::Geotab => "geotab",
            Profile::Samsara => "samsara",
            Profile::Obd => "obd",
            Profile::Gpx => "gpx",
        }
    }

    /// Speed unit of a header without one: (m/s per unit, unit name).
    pub(crate) fn bare_speed(self) -> Option<(f64, &'static str)> {
        match self {
            Profile::Geotab | Profile::Obd => Some((1.0 / 3.6, "km/h")),
            Profile::Samsara => Some((0.44704, "mph")),
            Profile::Auto | Profile::Gpx => None,
        }
    }

    /// Volume unit of a fuel header without one, L per unit.
    fn bare_fuel(self) -> Option<f64> {
        match self {
            Profile::Geotab | Profile::Obd => Some(1.0),
            _ => None,
        }
    }
}

/// How a time column is read.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum TimeKind {
    /// ISO text, or a number as epoch (unit fixed by the first number).
    Auto,
    /// Epoch numbers, seconds per unit.
    Epoch(f64),
    /// Seconds since the log's start (`elapsed_s`), seconds per unit: one undated day, or
    /// from `log.start_date`.
    Elapsed(f64),
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Role {
    Time(TimeKind),
    Speed,
    Lat,
    Lon,
    Elevation,
    Channel(Channel),
}

impl Role {
    pub fn key(self) -> &'static str {
        match self {
            Role::Time(_) => "time",
            Role::Speed => "speed",
            Role::Lat => "lat",
            Role::Lon => "lon",
            Role::Elevation => "elevation",
            Role::Channel(c) => c.name(),
        }
    }
}

/// One header's claim: role, scale (or why the unit is unknown) and rank (higher wins).
#[derive(Debug, Clone)]
pub(crate) struct Claim {
    pub role: Role,
    pub scale: Result<f64, String>,
    pub rank: u8,
}

pub(crate) const ISO_TIME: &[&str] = &[
    "timestamp",
    "time",
    "datetime",
    "date_time",
    "time_utc",
    "utc",
    "gps_time",
    "timestamp_iso",
    "timestamp_utc",
    "date_time_utc",
    "time_stamp",
    "event_time",
    "local_time",
];
pub(crate) const EPOCH_TIME: &[&str] = &[
    "timestamp",
    "epoch",
    "unix",
    "time",
    "elapsed",
    "t",
    "time_stamp",
    "unix_time",
    "epoch_time",
];
const SPEED_QUALIFIERS: &[&str] = &[
    "vehicle", "wheel", "based", "obd", "ecu", "can", "road", "ground", "gps", "measured",
];

pub(crate) fn speed_scale(unit: &str) -> Option<f64> {
    Some(match unit {
        "mps" => 1.0,
        "kmh" => 1.0 / 3.6,
        "mph" => 0.44704,
        "kn" => 1852.0 / 3600.0,
        _ => return None,
    })
}

fn volume_scale(unit: &str) -> Option<f64> {
    Some(match unit {
        "l" => 1.0,
        "gal" => 3.785_411_784,
        "ml" => 1e-3,
        _ => return None,
    })
}

/// What header `h` claims to be, if anything.
// long: the header vocabulary as one ordered table of rules; the order is the precedence.
pub(crate) fn classify(h: &Header, profile: Profile) -> Option<Claim> {
    let stem = h.stem.as_str();
    let unit = h.unit.as_deref();
    let is = |list: &[&str]| list.contains(&stem);
    let claim =
        |role: Role, scale: Result<f64, String>, rank: u8| Some(Claim { role, scale, rank });
    let needs = |what: &str, units: &str| {
        Err(format!(
            "ambiguous unit: no unit for {what}: name it in the header (e.g. `{stem} ({units})`), choose a vendor profile (log.profile) or give log.units"
        ))
    };
    let wrong = |u: &str, what: &str| Err(format!("`{u}` is not a unit of {what}"));
    // Time.
    let epoch = |scale: f64| {
        if stem == "elapsed" {
            TimeKind::Elapsed(scale)
        } else {
            TimeKind::Epoch(scale)
        }
    };
    match unit {
        Some("ms") if is(EPOCH_TIME) => return claim(Role::Time(epoch(1e-3)), Ok(1.0), 3),
        Some("s") if is(EPOCH_TIME) => return claim(Role::Time(epoch(1.0)), Ok(1.0), 2),
        None if is(ISO_TIME) => return claim(Role::Time(TimeKind::Auto), Ok(1.0), 1),
        _ => {}
    }
    // Speed: `[qualifiers_]speed` or `velocity`; `engine_speed` is the engine's (rpm).
    let words: Vec<&str> = stem.split('_').collect();
    if let Some((last, quals)) = words.split_last()
        && (*last == "speed" || *last == "velocity")
        && quals.iter().all(|q| SPEED_QUALIFIERS.contains(q))
    {
        let gps = quals.contains(&"gps");
        let scale = match unit {
            Some(u) => speed_scale(u).ok_or(()).or_else(|()| wrong(u, "speed")),
            None => match profile.bare_speed() {
                Some((s, _)) => Ok(s),
                None => needs("speed", "km/h"),
            },
        };
        return claim(Role::Speed, scale, if gps { 1 } else { 2 });
    }
    if matches!(unit, None | Some("deg")) {
        if is(&["lat", "latitude", "gps_latitude", "gps_lat"]) {
            return claim(Role::Lat, Ok(1.0), 1);
        }
        if is(&[
            "lon",
            "lng",
            "long",
            "longitude",
            "gps_longitude",
            "gps_lon",
            "gps_lng",
        ]) {
            return claim(Role::Lon, Ok(1.0), 1);
        }
    }
    if is(&[
        "elevation",
        "alt",
        "altitude",
        "ele",
        "gps_altitude",
        "gps_elevation",
    ]) {
        let scale = match unit {
            None | Some("m") => Ok(1.0),
            Some("ft") => Ok(0.3048),
            Some(u) => wrong(u, "elevation"),
        };
        return claim(Role::Elevation, scale, 1);
    }
    // Engine speed.
    if (is(&["engine_rpm", "rpm", "engine_speed"]) && matches!(unit, None | Some("rpm")))
        || (stem == "engine" && unit == Some("rpm"))
    {
        return claim(Role::Channel(Channel::EngineRpm), Ok(1.0), 1);
    }
    if is(&[
        "ignition",
        "is_ignition_on",
        "ignition_on",
        "ignition_state",
        "ignition_status",
        "engine_state",
        "engine_states",
        "engine_on",
        "key_on",
        "key_state",
    ]) && unit.is_none()
    {
        return claim(Role::Channel(Channel::Ignition), Ok(1.0), 1);
    }
    if is(&[
        "service",
        "reefer",
        "service_power",
        "reefer_power",
        "service_load",
    ]) {
        let scale = match unit {
            Some("w") => Ok(1.0),
            Some("kw") => Ok(1000.0),
            Some(u) => wrong(u, "power"),
            None => needs("service power", "kW"),
        };
        return claim(Role::Channel(Channel::ServiceW), scale, 1);
    }
    let rate = is(&[
        "fuel_rate",
        "engine_fuel_rate",
        "fuel_flow",
        "fuel_flow_rate",
        "fuel_consumption_rate",
    ]);
    if rate || (stem == "fuel" && matches!(unit, Some("lph" | "gph"))) {
        let scale = match unit {
            Some("lph") => Ok(1.0),
            Some("gph") => Ok(3.785_411_784),
            Some(u) => wrong(u, "fuel rate"),
            None => profile
                .bare_fuel()
                .ok_or(())
                .or_else(|()| needs("fuel rate", "L/h")),
        };
        return claim(Role::Channel(Channel::FuelLph), scale, 1);
    }
    for (ch, stems) in [
        (
            Channel::IdleFuelL,
            &[
                "idle_fuel",
                "idle_fuel_used",
                "total_idle_fuel_used",
                "engine_total_idle_fuel_used",
                "engine_idle_fuel_used",
            ][..],
        ),
        (
            Channel::TotalFuelL,
            &[
                "total_fuel",
                "total_fuel_used",
                "engine_total_fuel_used",
                "fuel_used",
                "fuel_consumed",
                "engine_fuel_used",
            ][..],
        ),
    ] {
        if is(stems) {
            let scale = match unit {
                Some(u) => volume_scale(u)
                    .ok_or(())
                    .or_else(|()| wrong(u, "fuel volume")),
                None => profile
                    .bare_fuel()
                    .ok_or(())
                    .or_else(|()| needs("fuel volume", "L")),
            };
            return claim(Role::Channel(ch), scale, 1);
        }
    }
    if is(&[
        "odometer",
        "obd_odometer",
        "gps_odometer",
        "odo",
        "vehicle_odometer",
    ]) {
        let scale = match unit {
            Some("m") => Ok(1.0),
            Some("km") => Ok(1000.0),
            Some("mi") => Ok(1609.344),
            Some(u) => wrong(u, "distance"),
            None => needs("odometer", "km"),
        };
        return claim(Role::Channel(Channel::OdometerM), scale, 1);
    }
    let electric = |bases: &[&str], u: &str, named: &[&str]| {
        (bases.contains(&stem) && unit == Some(u))
            || (is(named) && (unit.is_none() || unit == Some(u)))
    };
    if electric(&["battery"], "a", &["battery_current"]) {
        return claim(Role::Channel(Channel::BatteryA), Ok(1.0), 1);
    }
    if electric(&["battery"], "v", &["battery_voltage"]) {
        return claim(Role::Channel(Channel::BatteryV), Ok(1.0), 1);
    }
    if electric(
        &["generator", "alternator"],
        "a",
        &["generator_current", "alternator_current"],
    ) {
        return claim(Role::Channel(Channel::GeneratorA), Ok(1.0), 1);
    }
    if is(&["soc", "state_of_charge", "battery_soc"]) {
        let scale = match unit {
            None => Ok(1.0),
            Some("pct") => Ok(0.01),
            Some(u) => wrong(u, "state of charge"),
        };
        return claim(Role::Channel(Channel::Soc), scale, 1);
    }
    None
}
