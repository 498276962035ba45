//! What each CSV header means: [`recognise`] turns a header line into [`Columns`] (which
//! column is time, speed, position, elevation and each channel, at what scale), by explicit
//! mapping (`log.columns`, `log.units`), then by the words and unit of each header
//! ([`super::header::Header`]) and the vendor [`Profile`].
//!
//! Rules: a measured vehicle speed (`Speed (km/h)`, `Vehicle Speed`, `ecuSpeedMph`) beats a
//! GPS speed (`GPS Speed`), which beats speed derived from lat/lon; epoch milliseconds beat
//! epoch seconds beat ISO text for time. Two columns of the same rank for one quantity are an
//! error listing both. A speed or channel whose unit is neither in its header nor given by
//! the profile is an error naming the column. Every column not used is listed with why.

use super::channel::Channel;
use super::header::{Header, unit_of};
pub use super::vocab::Profile;
pub(crate) use super::vocab::TimeKind;
use super::vocab::{Claim, EPOCH_TIME, ISO_TIME, Role, classify, speed_scale};
use crate::error::InputError;
use std::collections::BTreeMap;

/// Which column holds what.
#[derive(Debug, Clone)]
pub(crate) struct Columns {
    pub time: (usize, String, TimeKind),
    /// Column, header, m/s per unit.
    pub speed: Option<(usize, String, f64)>,
    pub position: Option<(usize, usize)>,
    pub elevation: Option<(usize, String, f64)>,
    /// Column, header, channel, scale to the channel's unit.
    pub channels: Vec<(usize, String, Channel, f64)>,
    /// Headers not used.
    pub ignored: Vec<String>,
    /// Why each was not used, and which profile and mapping applied.
    pub notices: Vec<String>,
}

fn role_named(name: &str) -> Option<Role> {
    Some(match name {
        "time" => Role::Time(TimeKind::Auto),
        "speed" => Role::Speed,
        "lat" => Role::Lat,
        "lon" => Role::Lon,
        "elevation" => Role::Elevation,
        c => Role::Channel(Channel::named(c)?),
    })
}

/// The scale of an explicitly mapped column: from `log.units.<role>`, else as recognised.
fn mapped_claim(role: Role, h: &Header, unit: Option<&str>, profile: Profile) -> Claim {
    let given = unit.map(|u| (u, unit_of(u)));
    let with_unit = Header {
        stem: h.stem.clone(),
        unit: given.as_ref().and_then(|g| g.1.clone()).or(h.unit.clone()),
    };
    if let Some((raw, None)) = given {
        return Claim {
            role,
            scale: Err(format!("`{raw}` is not a unit raps knows")),
            rank: 9,
        };
    }
    let u = with_unit.unit.as_deref();
    let scale = match role {
        Role::Time(_) => {
            let kind = match u {
                Some("s") => TimeKind::Epoch(1.0),
                Some("ms") => TimeKind::Epoch(1e-3),
                _ => TimeKind::Auto,
            };
            return Claim {
                role: Role::Time(kind),
                scale: Ok(1.0),
                rank: 9,
            };
        }
        Role::Speed => match u {
            Some(u) => speed_scale(u).ok_or(format!("`{u}` is not a speed unit")),
            None => profile
                .bare_speed()
                .map(|s| s.0)
                .ok_or("no unit: give log.units.speed (e.g. \"km/h\")".to_string()),
        },
        Role::Lat | Role::Lon => Ok(1.0),
        _ => {
            // Recognise the header as if it were named for its role, with the unit given.
            let as_role = Header {
                stem: match role {
                    Role::Elevation => "elevation".into(),
                    Role::Channel(c) => canonical_stem(c).into(),
                    _ => h.stem.clone(),
                },
                unit: with_unit.unit.clone(),
            };
            match classify(&as_role, profile) {
                Some(c) => c.scale,
                None => Err(format!("unit {u:?} does not fit")),
            }
        }
    };
    Claim {
        role,
        scale,
        rank: 9,
    }
}

/// A stem that [`classify`] reads as channel `c`.
fn canonical_stem(c: Channel) -> &'static str {
    match c {
        Channel::EngineRpm => "engine_rpm",
        Channel::ServiceW => "service",
        Channel::FuelLph => "fuel_rate",
        Channel::BatteryA => "battery_current",
        Channel::BatteryV => "battery_voltage",
        Channel::Soc => "soc",
        Channel::GeneratorA => "generator_current",
        Channel::Ignition => "ignition",
        Channel::TotalFuelL => "total_fuel",
        Channel::IdleFuelL => "idle_fuel",
        Channel::OdometerM => "odometer",
    }
}

/// Whether a header line is a telematics log's rather than a drive trace's: it names a
/// position, engine or other channel column, or a time column that a trace does not have
/// (ISO or epoch time other than `time_s`/`cycSecs`).
pub fn looks_like_log(headers: &[&str]) -> bool {
    let trace_time = headers.iter().any(|h| *h == "time_s" || *h == "cycSecs");
    headers
        .iter()
        .any(|h| match classify(&Header::parse(h), Profile::Auto) {
            Some(c) => match c.role {
                Role::Lat | Role::Lon | Role::Channel(_) => true,
                Role::Time(_) => !trace_time,
                Role::Speed | Role::Elevation => false,
            },
            None => false,
        })
}

/// Reads the header line (see the module docs). `columns` and `units` are `log.columns` and
/// `log.units`.
// long: the recognition rules in precedence order (mapping, claims, ties, unused columns) over one
// set of claims.
pub(crate) fn recognise(
    file: &str,
    headers: &[String],
    profile: Profile,
    columns: &BTreeMap<String, String>,
    units: &BTreeMap<String, String>,
) -> Result<Columns, InputError> {
    let found = || headers.join(",");
    let parsed: Vec<Header> = headers.iter().map(|h| Header::parse(h)).collect();
    let mut claims: Vec<Option<Claim>> = parsed.iter().map(|h| classify(h, profile)).collect();
    let mut notices = Vec::new();
    if profile != Profile::Auto {
        notices.push(format!(
            "columns read with the {} profile",
            profile.as_str()
        ));
    }
    // Explicit mapping first: it replaces whatever the header would have meant.
    for (role_name, header) in columns {
        let role = role_named(role_name).ok_or_else(|| {
            InputError::value(
                format!("log.columns.{role_name}"),
                format!(
                    "expected one of time, speed, lat, lon, elevation, {}",
                    Channel::ALL.map(Channel::name).join(", ")
                ),
            )
        })?;
        let i = headers
            .iter()
            .position(|h| h.trim().eq_ignore_ascii_case(header.trim()))
            .ok_or_else(|| {
                InputError::value(
                    format!("log.columns.{role_name}"),
                    format!("{file} has no column `{header}` (found `{}`)", found()),
                )
            })?;
        for c in claims.iter_mut().flatten() {
            if c.role.key() == role.key() {
                c.rank = 0;
            }
        }
        claims[i] = Some(mapped_claim(
            role,
            &parsed[i],
            units.get(role_name).map(String::as_str),
            profile,
        ));
        notices.push(format!(
            "column `{}` mapped to {role_name} (log.columns)",
            headers[i]
        ));
    }
    for u in units.keys() {
        if !columns.contains_key(u) && role_named(u).is_none() {
            return Err(InputError::value(
                format!("log.units.{u}"),
                "expected the name of a role mapped in log.columns",
            ));
        }
    }
    // For each role, the best-ranked claim; a tie is ambiguous.
    let mut chosen: BTreeMap<&'static str, (usize, Claim)> = BTreeMap::new();
    let mut ignored: Vec<String> = Vec::new();
    for (i, c) in claims.iter().enumerate() {
        let Some(c) = c else {
            ignored.push(headers[i].clone());
            notices.push(format!(
                "column `{}` not used: not a quantity raps reads (map it with log.columns if it is one)",
                headers[i]
            ));
            continue;
        };
        match chosen.get(c.role.key()) {
            Some((j, best)) if best.rank == c.rank && c.rank > 0 => {
                return Err(InputError::field(
                    file,
                    1,
                    &headers[i],
                    format!(
                        "ambiguous columns: `{}` and `{}` both give {}; remove one or choose with log.columns.{}",
                        headers[*j],
                        headers[i],
                        c.role.key(),
                        c.role.key()
                    ),
                ));
            }
            Some((_, best)) if best.rank >= c.rank => {}
            _ => {
                chosen.insert(c.role.key(), (i, c.clone()));
            }
        }
    }
    for (i, c) in claims.iter().enumerate() {
        if let Some(c) = c
            && chosen.get(c.role.key()).is_some_and(|(j, _)| *j != i)
        {
            let winner = &headers[chosen[c.role.key()].0];
            ignored.push(headers[i].clone());
            notices.push(format!(
                "column `{}` not used: `{winner}` gives {} (ranked higher)",
                headers[i],
                c.role.key()
            ));
        }
    }
    let take = |key: &str| -> Result<Option<(usize, String, f64, Role)>, InputError> {
        match chosen.get(key) {
            None => Ok(None),
            Some((i, c)) => match &c.scale {
                Ok(s) => Ok(Some((*i, headers[*i].clone(), *s, c.role))),
                Err(why) => Err(InputError::field(file, 1, &headers[*i], why.clone())),
            },
        }
    };
    let time = match take("time")? {
        Some((i, h, _, Role::Time(kind))) => (i, h, kind),
        _ => {
            return Err(InputError::field(
                file,
                1,
                "timestamp",
                format!(
                    "missing column: expected a time column named one of {} (ISO 8601 or epoch), {} with a unit `_s` or `_ms` (epoch), or log.columns.time (found `{}`)",
                    ISO_TIME.join(", "),
                    EPOCH_TIME.join(", "),
                    found()
                ),
            ));
        }
    };
    let speed = take("speed")?.map(|(i, h, s, _)| (i, h, s));
    let position = match (take("lat")?, take("lon")?) {
        (Some(a), Some(b)) => Some((a.0, b.0)),
        (None, None) => None,
        _ => {
            return Err(InputError::field(
                file,
                1,
                "lat/lon",
                format!(
                    "expected both a latitude and a longitude column (found `{}`)",
                    found()
                ),
            ));
        }
    };
    if speed.is_none() && position.is_none() {
        return Err(InputError::field(
            file,
            1,
            "speed",
            format!(
                "missing column: expected a speed column with its unit (`Speed (km/h)`, speed_mps, speed_mph, …) or lat and lon columns (found `{}`)",
                found()
            ),
        ));
    }
    let elevation = take("elevation")?.map(|(i, h, s, _)| (i, h, s));
    let mut channels = Vec::new();
    for ch in Channel::ALL {
        if let Some((i, h, s, Role::Channel(c))) = take(ch.name())? {
            channels.push((i, h, c, s));
        }
    }
    // Not-used columns in header order.
    let mut order: Vec<(usize, String, String)> = ignored
        .into_iter()
        .map(|h| {
            let i = headers.iter().position(|x| *x == h).unwrap_or(usize::MAX);
            let note = notices
                .iter()
                .find(|n| n.starts_with(&format!("column `{h}` not used")))
                .cloned()
                .unwrap_or_default();
            (i, h, note)
        })
        .collect();
    order.sort_by_key(|o| o.0);
    notices.retain(|n| !n.contains("` not used: "));
    notices.extend(order.iter().map(|o| o.2.clone()));
    let ignored = order.into_iter().map(|o| o.1).collect();
    Ok(Columns {
        time,
        speed,
        position,
        elevation,
        channels,
        ignored,
        notices,
    })
}
