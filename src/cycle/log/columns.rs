//! The CSV row reader: each line becomes a [`Raw`] sample with range-checked numbers, by
//! the columns [`super::recognise`] found in the header.

use super::channel::{CHANNEL_COUNT, Channel};
use super::clock::Clock;
use super::raw::{Raw, RawLog};
use super::recognise::{Columns, Profile, TimeKind, recognise};
use super::report::CleaningReport;
use super::timefmt::{self, Stamp};
use super::{LogOptions, MAX_SPEED_MPS};
use crate::error::InputError;
use crate::input::{CsvInput, CsvOptions};

/// Elevations accepted, m (Dead Sea shore to above any road).
pub const ELEVATION_RANGE_M: (f64, f64) = (-500.0, 9000.0);

/// Negative speeds down to this are noise, set to 0; lower is an error, m/s.
const NEGATIVE_SPEED_NOISE_MPS: f64 = -0.5;

/// A field's number: `Ok(None)` when empty or a missing-value word, an error text otherwise.
fn number(raw: &str) -> Result<Option<f64>, String> {
    let s = raw.trim();
    if s.is_empty()
        || ["nan", "na", "n/a", "null", "none", "-"].contains(&s.to_ascii_lowercase().as_str())
    {
        return Ok(None);
    }
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(Some(v)),
        Ok(_) => Err(format!("expected a finite number, found `{raw}`")),
        Err(_) => Err(format!("expected a number, found `{raw}`")),
    }
}

/// An engine or ignition state: `Ok(None)` when empty, 1 for on (`on`, `true`, `1`, `yes`,
/// `idle`, `running`), 0 for off (`off`, `false`, `0`, `no`, `stopped`).
fn state(raw: &str) -> Result<Option<f64>, String> {
    let s = raw.trim().to_ascii_lowercase();
    match s.as_str() {
        "" | "nan" | "na" | "n/a" | "null" | "none" | "-" => Ok(None),
        "on" | "true" | "1" | "yes" | "y" | "idle" | "idling" | "running" | "run" | "1.0" => {
            Ok(Some(1.0))
        }
        "off" | "false" | "0" | "no" | "n" | "stopped" | "stop" | "0.0" => Ok(Some(0.0)),
        _ => Err(format!(
            "expected an ignition/engine state (on, off, idle, true, false, 1, 0), found `{raw}`"
        )),
    }
}

/// Reads every row of a CSV log into raw samples.
pub(crate) fn read_csv(file: &str, text: &str, opts: &LogOptions) -> Result<RawLog, InputError> {
    if text.trim().is_empty() {
        return Err(InputError::file(
            file,
            "empty file: expected a header such as `timestamp,speed_kmh` and at least 2 rows",
        ));
    }
    let mut reader = CsvInput::new(
        file,
        text,
        CsvOptions {
            comments: true,
            flexible: true,
        },
    )?;
    let headers = reader.headers().clone();
    let names: Vec<String> = headers
        .iter()
        .map(|h| h.trim_start_matches('\u{feff}').trim().to_string())
        .collect();
    if opts.profile == Profile::Gpx {
        return Err(InputError::value(
            "log.profile",
            format!(
                "`gpx` is the profile of GPX files, but {file} is read as CSV: choose auto, geotab, samsara or obd"
            ),
        ));
    }
    let cols = recognise(file, &names, opts.profile, &opts.columns, &opts.units)?;
    let mut out = empty_log(file, &cols);
    let mut epoch_scale: Option<f64> = match cols.time.2 {
        TimeKind::Epoch(s) => Some(s),
        TimeKind::Elapsed(s) => Some(s),
        TimeKind::Auto => None,
    };
    let mut clock = Clock::new(opts)?;
    // Elapsed seconds: from the stated start date's local midnight, else one undated day.
    let elapsed = matches!(cols.time.2, TimeKind::Elapsed(_));
    let elapsed_start = match (&opts.start_date, elapsed) {
        (Some(d), true) => {
            timefmt::parse_iso(&format!("{d}T00:00:00"))
                .map_err(|m| InputError::value("log.start_date", m.0))?
                .t_s
        }
        _ => 0.0,
    };
    out.undated = elapsed && opts.start_date.is_none();
    for row in reader.rows() {
        let row = row?;
        let (line, record) = (row.line, &row.record);
        out.report.rows_read += 1;
        if record.len() != headers.len() {
            out.report.rows_malformed += 1;
            continue;
        }
        let field = |i: usize| record.get(i).unwrap_or("");
        let err = |name: &str, msg: String| InputError::field(file, line, name, msg);
        // Time.
        let (tc, tname, _) = &cols.time;
        let raw_t = field(*tc);
        let stamp = read_stamp(raw_t, &cols.time.2, &mut epoch_scale, elapsed_start, &|m| {
            err(tname, m)
        })?;
        // Speed.
        let mut speed = f64::NAN;
        let mut missing = stamp.is_none();
        if let Some((sc, sname, scale)) = &cols.speed {
            match read_speed(field(*sc), *scale, &|m| err(sname, m), &mut out.report)? {
                None => missing = true,
                Some(v) => speed = v,
            }
        }
        // Position.
        let (mut lat, mut lon) = (f64::NAN, f64::NAN);
        if let Some((la, lo)) = cols.position {
            let a = read_degrees(field(la), 90.0, "latitude", &|m| err(&headers[la], m))?;
            let b = read_degrees(field(lo), 180.0, "longitude", &|m| err(&headers[lo], m))?;
            match (a, b) {
                (Some(a), Some(b)) if a == 0.0 && b == 0.0 => {
                    if !out.has_speed {
                        out.report.rows_no_fix += 1;
                        continue;
                    }
                }
                (Some(a), Some(b)) => (lat, lon) = (a, b),
                _ => missing |= !out.has_speed,
            }
        }
        if missing {
            out.report.rows_missing_value += 1;
            continue;
        }
        // Elevation and channels: missing values are interpolated later (counted there).
        let (elevation, channels) = read_extras(record, &cols, &err)?;
        let Some(stamp) = stamp else {
            continue;
        };
        let (t_s, offset_s) = clock.place(stamp, line).map_err(|m| err(tname, m))?;
        out.samples.push(Raw {
            line,
            t_s,
            offset_s,
            speed_mps: speed,
            lat_deg: lat,
            lon_deg: lon,
            elevation_m: elevation,
            channels,
            segment: 0,
        });
    }
    Ok(out)
}

/// The raw log of `file` before its rows: what its columns hold, and the report's account
/// of them.
fn empty_log(file: &str, cols: &Columns) -> RawLog {
    let mut report = CleaningReport::new(file, "csv");
    report.time_column = cols.time.1.clone();
    report.speed_source = match (&cols.speed, cols.position) {
        (Some(s), Some(_)) => format!("column `{}` (measured; lat/lon judge gaps)", s.1),
        (Some(s), None) => format!("column `{}`", s.1),
        (None, _) => "lat/lon (haversine)".to_string(),
    };
    report.ignored_columns = cols.ignored.clone();
    report.notices = cols.notices.clone();
    let mut present = [false; CHANNEL_COUNT];
    for c in &cols.channels {
        present[c.2.index()] = true;
    }
    RawLog {
        file: file.to_string(),
        samples: Vec::new(),
        has_speed: cols.speed.is_some(),
        has_elevation: cols.elevation.is_some(),
        channels_present: present,
        time_field: cols.time.1.clone(),
        report,
        undated: false,
    }
}

/// A row's speed from its field `raw` (`scale` m/s per unit), m/s, or `None` when missing:
/// at most [`MAX_SPEED_MPS`]; small negative values are noise, clamped to 0 (counted).
/// `err` says what is wrong with the speed field.
fn read_speed(
    raw: &str,
    scale: f64,
    err: &dyn Fn(String) -> InputError,
    rep: &mut CleaningReport,
) -> Result<Option<f64>, InputError> {
    let Some(v) = number(raw).map_err(err)? else {
        return Ok(None);
    };
    let mps = v * scale;
    if mps > MAX_SPEED_MPS {
        return Err(err(format!(
            "expected a speed ≤ {MAX_SPEED_MPS} m/s (360 km/h), found {v} (= {mps:.1} m/s): wrong unit?"
        )));
    }
    if mps < NEGATIVE_SPEED_NOISE_MPS {
        return Err(err(format!("expected a speed ≥ 0, found {v}")));
    }
    if mps < 0.0 {
        rep.negative_speed_clamped += 1;
    }
    Ok(Some(mps.max(0.0)))
}

/// A latitude or longitude (`what`) from its field `raw`, within ±`limit`°, or `None` when
/// missing; `err` says what is wrong with the field.
fn read_degrees(
    raw: &str,
    limit: f64,
    what: &str,
    err: &dyn Fn(String) -> InputError,
) -> Result<Option<f64>, InputError> {
    let v = number(raw).map_err(err)?;
    if let Some(v) = v
        && v.abs() > limit
    {
        return Err(err(format!(
            "expected a {what} in [-{limit}, {limit}]°, found {v}"
        )));
    }
    Ok(v)
}

/// A row's time stamp from its time field `raw_t`, or `None` when empty: a number is epoch
/// seconds (milliseconds from 1e11 on, the scale fixed by the first number) or elapsed
/// seconds from `elapsed_start`, anything else ISO 8601. `err` says what is wrong with the
/// time field.
fn read_stamp(
    raw_t: &str,
    kind: &TimeKind,
    epoch_scale: &mut Option<f64>,
    elapsed_start: f64,
    err: &dyn Fn(String) -> InputError,
) -> Result<Option<Stamp>, InputError> {
    let elapsed = matches!(kind, TimeKind::Elapsed(_));
    Ok(match number(raw_t) {
        Ok(None) => None,
        Ok(Some(v)) => {
            let scale = *epoch_scale.get_or_insert(if v >= 1e11 { 1e-3 } else { 1.0 });
            let t = v * scale;
            if !elapsed {
                timefmt::in_range(t, raw_t).map_err(|m| err(m.0))?;
            } else if !(0.0..=crate::cycle::log::MAX_LOG_SPAN_S).contains(&t) {
                return Err(err(format!(
                    "expected elapsed seconds in [0, {}], found `{raw_t}`",
                    crate::cycle::log::MAX_LOG_SPAN_S
                )));
            }
            Some(Stamp {
                t_s: t + elapsed_start,
                offset_s: None,
                naive: elapsed,
            })
        }
        Err(_) if epoch_scale.is_some() && *kind != TimeKind::Auto => {
            return Err(err(format!(
                "expected epoch seconds as a number, found `{raw_t}`"
            )));
        }
        Err(_) => Some(timefmt::parse_iso(raw_t).map_err(|m| err(m.0))?),
    })
}

/// A row's elevation (m, NaN when missing) and channel values (NaN when missing), each
/// checked against its range; `err(field, what)` names the row's line.
fn read_extras(
    record: &csv::StringRecord,
    cols: &Columns,
    err: &dyn Fn(&str, String) -> InputError,
) -> Result<(f64, [f64; CHANNEL_COUNT]), InputError> {
    let field = |i: usize| record.get(i).unwrap_or("");
    let mut elevation = f64::NAN;
    if let Some((ec, ename, scale)) = &cols.elevation
        && let Some(v) = number(field(*ec)).map_err(|m| err(ename, m))?
    {
        let m = v * scale;
        if !(ELEVATION_RANGE_M.0..=ELEVATION_RANGE_M.1).contains(&m) {
            return Err(err(
                ename,
                format!(
                    "expected an elevation in [{}, {}] m, found {v}",
                    ELEVATION_RANGE_M.0, ELEVATION_RANGE_M.1
                ),
            ));
        }
        elevation = m;
    }
    let mut channels = [f64::NAN; CHANNEL_COUNT];
    for (ci, cname, ch, scale) in &cols.channels {
        let value = if *ch == Channel::Ignition {
            state(field(*ci))
        } else {
            number(field(*ci))
        };
        if let Some(v) = value.map_err(|m| err(cname, m))? {
            let x = v * scale;
            let (min, max) = ch.range();
            if !(min..=max).contains(&x) {
                return Err(err(
                    cname,
                    format!(
                        "expected {} in [{}, {}] {}, found {v}",
                        ch.name(),
                        min / scale,
                        max / scale,
                        ch.unit()
                    ),
                ));
            }
            channels[ch.index()] = x;
        }
    }
    Ok((elevation, channels))
}
