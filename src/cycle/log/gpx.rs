//! GPX 1.0/1.1 tracks as logs: every `<trk>/<trkseg>/<trkpt lat lon>` with its `<time>`
//! (ISO 8601, required) and optional `<ele>` (m) becomes a raw sample of the log pipeline
//! ([`super`]): haversine speed, smoothing, grade from elevation, resampling, gaps and
//! days, with the same [`CleaningReport`].
//!
//! The XML is parsed by `roxmltree` (which refuses DTDs with entity expansion, so a hostile
//! file cannot blow up); elements are matched by local name, so any namespace prefix works.
//! No distance is counted between track segments (a segment is one continuous recording).
//! Errors name the file, the line of the `<trkpt>` and the field (`trkpt.lat`, `trkpt.time`).

use super::channel::CHANNEL_COUNT;
use super::clock::Clock;
use super::raw::{Raw, RawLog};
use super::report::CleaningReport;
use super::timefmt::parse_iso;
use super::{Log, LogOptions, MAX_SPEED_MPS, Profile};
use crate::error::InputError;

/// Largest GPX text accepted, bytes (about 2 million track points).
pub const MAX_GPX_BYTES: usize = 512 * 1024 * 1024;

/// Parses GPX text into days. `file` names it in errors and the report.
pub fn parse(file: &str, text: &str, opts: &LogOptions) -> Result<Log, InputError> {
    opts.validate()?;
    let doc = document(file, text)?;
    let root = doc.root_element();
    let mut clock = Clock::new(opts)?;
    let mut report = CleaningReport::new(file, "gpx");
    report.speed_source = "lat/lon (haversine)".into();
    report.time_column = "trkpt.time".into();
    let mut samples = Vec::new();
    let mut has_elevation = false;
    let mut with_speed = 0usize;
    // Lines by counting newlines forward (points come in document order): O(n) overall,
    // where roxmltree's `text_pos_at` scans from the start each time.
    let mut lines = (0usize, 1u64);
    let mut line_of = |offset: usize| -> u64 {
        let (from, line) = lines;
        let to = offset.min(text.len()).max(from);
        let n = text.as_bytes()[from..to]
            .iter()
            .filter(|b| **b == b'\n')
            .count() as u64;
        lines = (to, line + n);
        line + n
    };
    for (seg_index, seg) in root
        .descendants()
        .filter(|n| n.is_element() && n.tag_name().name() == "trkseg")
        .enumerate()
    {
        let segment = seg_index as u32 + 1;
        for pt in seg
            .children()
            .filter(|n| n.is_element() && n.tag_name().name() == "trkpt")
        {
            report.rows_read += 1;
            let line = line_of(pt.range().start);
            let err = |field: &str, msg: String| InputError::field(file, line, field, msg);
            let lat = coord(&pt, "lat", 90.0, &err)?;
            let lon = coord(&pt, "lon", 180.0, &err)?;
            let child = |name: &str| {
                pt.children()
                    .find(|c| c.is_element() && c.tag_name().name() == name)
                    .map(|c| c.text().unwrap_or("").trim().to_string())
            };
            let Some(time_text) = child("time") else {
                return Err(err(
                    "trkpt.time",
                    "missing <time>: expected every track point to carry an ISO 8601 time (speed comes from time and distance)".into(),
                ));
            };
            let stamp = parse_iso(&time_text).map_err(|m| err("trkpt.time", m.0))?;
            let (t_s, offset_s) = clock.place(stamp, line).map_err(|m| err("trkpt.time", m))?;
            let mut elevation = f64::NAN;
            if let Some(e) = child("ele") {
                has_elevation = true;
                elevation = read_elevation(&e, &err)?;
            }
            // A measured (Doppler) speed: GPX 1.0 `<speed>` or a `speed` extension (Garmin
            // TrackPointExtension v2), m/s.
            let speed_text = pt
                .descendants()
                .find(|c| c.is_element() && c.tag_name().name() == "speed")
                .map(|c| c.text().unwrap_or("").trim().to_string());
            let mut speed = f64::NAN;
            if let Some(t) = &speed_text {
                speed = read_speed(t, &err)?;
                with_speed += 1;
            } else if opts.profile == Profile::Gpx {
                return Err(err(
                    "trkpt.speed",
                    "missing <speed>: log.profile = \"gpx\" expects a speed (m/s) on every track point".into(),
                ));
            }
            if lat == 0.0 && lon == 0.0 {
                report.rows_no_fix += 1;
                continue;
            }
            samples.push(Raw {
                line,
                t_s,
                offset_s,
                speed_mps: speed,
                lat_deg: lat,
                lon_deg: lon,
                elevation_m: elevation,
                channels: [f64::NAN; CHANNEL_COUNT],
                segment,
            });
        }
    }
    if report.rows_read == 0 {
        return Err(InputError::file(
            file,
            "expected at least 2 track points (<trk><trkseg><trkpt lat=… lon=…><time>…), found none",
        ));
    }
    let has_speed = speed_rule(&mut samples, with_speed, &mut report);
    let raw = RawLog {
        file: file.to_string(),
        samples,
        has_speed,
        has_elevation,
        channels_present: [false; CHANNEL_COUNT],
        time_field: "trkpt.time".into(),
        report,
        undated: false,
    };
    super::clean::finish(raw, opts)
}

/// The measured speed is used when every point has one (`with_speed` of them do); else
/// positions (said, the speeds dropped). Returns whether the speeds are used.
fn speed_rule(samples: &mut [Raw], with_speed: usize, report: &mut CleaningReport) -> bool {
    let has_speed = with_speed > 0 && with_speed == report.rows_read;
    if has_speed {
        report.speed_source = "trkpt speed (measured; positions judge gaps)".into();
    } else if with_speed > 0 {
        report.notices.push(format!(
            "a speed on only {with_speed} of {} track points: speed from positions",
            report.rows_read
        ));
        for r in samples.iter_mut() {
            r.speed_mps = f64::NAN;
        }
    }
    has_speed
}

/// The GPX document of `text`, its root checked to be `<gpx>`.
fn document<'a>(file: &str, text: &'a str) -> Result<roxmltree::Document<'a>, InputError> {
    if text.trim().is_empty() {
        return Err(InputError::file(
            file,
            "empty file: expected a GPX document",
        ));
    }
    if text.len() > MAX_GPX_BYTES {
        return Err(InputError::file(
            file,
            format!(
                "expected a GPX file of at most {MAX_GPX_BYTES} bytes, found {}",
                text.len()
            ),
        ));
    }
    let doc = roxmltree::Document::parse(text).map_err(|e| {
        let pos = e.pos();
        InputError::field(
            file,
            pos.row as u64,
            "(xml)",
            format!("expected well-formed GPX XML: {e}"),
        )
    })?;
    let root = doc.root_element();
    if root.tag_name().name() != "gpx" {
        return Err(InputError::field(
            file,
            doc.text_pos_at(root.range().start).row as u64,
            "gpx",
            format!(
                "expected a <gpx> root element, found <{}>",
                root.tag_name().name()
            ),
        ));
    }
    Ok(doc)
}

/// A point's `lat` or `lon` attribute (`name`), within ±`limit` degrees; `err(field, what)`
/// names the point's line.
fn coord(
    pt: &roxmltree::Node,
    name: &str,
    limit: f64,
    err: &dyn Fn(&str, String) -> InputError,
) -> Result<f64, InputError> {
    let field = format!("trkpt.{name}");
    let raw = pt.attribute(name).ok_or_else(|| {
        err(
            &field,
            format!("missing attribute `{name}` (decimal degrees)"),
        )
    })?;
    let v: f64 = raw.trim().parse().map_err(|_| {
        err(
            &field,
            format!("expected a number of degrees, found `{raw}`"),
        )
    })?;
    if !v.is_finite() || v.abs() > limit {
        return Err(err(
            &field,
            format!("expected degrees in [-{limit}, {limit}], found `{raw}`"),
        ));
    }
    Ok(v)
}

/// A point's `<ele>` text `e`, m, within −500…9000 m.
fn read_elevation(e: &str, err: &dyn Fn(&str, String) -> InputError) -> Result<f64, InputError> {
    let v: f64 = e.parse().map_err(|_| {
        err(
            "trkpt.ele",
            format!("expected metres as a number, found `{e}`"),
        )
    })?;
    if !(v.is_finite() && (-500.0..=9000.0).contains(&v)) {
        return Err(err(
            "trkpt.ele",
            format!("expected an elevation in [-500, 9000] m, found `{e}`"),
        ));
    }
    Ok(v)
}

/// A point's measured speed text `t`, m/s, up to [`MAX_SPEED_MPS`]; down to −0.5 m/s is
/// noise, clamped to 0.
fn read_speed(t: &str, err: &dyn Fn(&str, String) -> InputError) -> Result<f64, InputError> {
    let v: f64 = t.parse().map_err(|_| {
        err(
            "trkpt.speed",
            format!("expected a speed in m/s as a number, found `{t}`"),
        )
    })?;
    if !(v.is_finite() && (-0.5..=MAX_SPEED_MPS).contains(&v)) {
        return Err(err(
            "trkpt.speed",
            format!("expected a speed in [0, {MAX_SPEED_MPS}] m/s, found `{t}`"),
        ));
    }
    Ok(v.max(0.0))
}
