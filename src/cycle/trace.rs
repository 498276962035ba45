//! Drive-trace CSV reader.
//!
//! Accepted columns (header names, case-sensitive):
//! - time: `time_s` or FASTSim's `cycSecs`
//! - speed: `speed_mps`, `speed_mph`, `speed_kmh` or FASTSim's `cycMps`
//! - grade (optional): `grade` or FASTSim's `cycGrade`, rise over run
//!
//! Exactly one column per quantity: a file with both `speed_mps` and `speed_kmh` (or two
//! time or grade columns) is refused rather than read one way. Samples must have strictly
//! increasing times, finite non-negative speeds and finite grades. Traces not on a 1 s grid are resampled to 1 s by linear interpolation, with a
//! notice.

use super::{DriveCycle, MAX_DURATION_S, MAX_GRADE, MAX_SPEED_MPS};
use crate::error::InputError;
use crate::input::{CsvInput, CsvOptions};

const TIME_COLUMNS: &[&str] = &["time_s", "cycSecs"];
const SPEED_COLUMNS: &[(&str, f64)] = &[
    ("speed_mps", 1.0),
    ("cycMps", 1.0),
    ("speed_mph", 0.44704),
    ("speed_kmh", 1.0 / 3.6),
];
const GRADE_COLUMNS: &[&str] = &["grade", "cycGrade"];

/// Parses a trace. `name` names the cycle, `file` is used in error messages.
pub fn parse(name: &str, file: &str, text: &str) -> Result<DriveCycle, InputError> {
    if text.trim().is_empty() {
        return Err(InputError::file(
            file,
            "empty file: expected a header such as `time_s,speed_mps` and at least 2 samples",
        ));
    }
    let reader = CsvInput::new(file, text, CsvOptions::default())?;
    let width = reader.headers().len();
    let mut reader = reader.row_hint(format!("; expected {width} comma-separated fields"));
    let c = columns(&reader)?;
    let (times, speeds, grades) = samples(file, &mut reader, &c)?;
    finish(name, file, times, speeds, grades)
}

/// The columns of a trace, found in its header.
struct Columns {
    time: usize,
    time_name: String,
    speed: usize,
    speed_name: &'static str,
    /// Metres per second per unit of the speed column.
    speed_scale: f64,
    grade: Option<(usize, String)>,
}

/// Finds the time, speed and grade columns; a quantity with two columns is refused.
fn columns(reader: &CsvInput) -> Result<Columns, InputError> {
    let file = reader.file();
    let headers = reader.headers();
    // A column named twice, or two columns for one quantity (e.g. `speed_mps` and
    // `speed_kmh`), is an error: raps never picks one silently.
    let present =
        |names: &[&str]| -> Vec<&str> { headers.iter().filter(|h| names.contains(h)).collect() };
    let speed_names: Vec<&str> = SPEED_COLUMNS.iter().map(|(n, _)| *n).collect();
    for (names, what) in [
        (TIME_COLUMNS, "time"),
        (&speed_names[..], "speed"),
        (GRADE_COLUMNS, "grade"),
    ] {
        let found = present(names);
        if found.len() > 1 {
            return Err(InputError::field(
                file,
                1,
                found[1],
                format!(
                    "expected one {what} column, found {}: keep only one",
                    found
                        .iter()
                        .map(|n| format!("`{n}`"))
                        .collect::<Vec<_>>()
                        .join(" and ")
                ),
            ));
        }
    }
    let find = |names: &[&str]| headers.iter().position(|h| names.contains(&h));
    let time_col = find(TIME_COLUMNS).ok_or_else(|| {
        reader.missing(
            "time_s",
            &format!(
                "expected a time column named one of {}",
                TIME_COLUMNS.join(", ")
            ),
        )
    })?;
    let (speed_col, speed_name, speed_scale) = SPEED_COLUMNS
        .iter()
        .find_map(|(n, s)| headers.iter().position(|h| h == *n).map(|i| (i, *n, *s)))
        .ok_or_else(|| {
            reader.missing(
                "speed_mps",
                &format!(
                    "expected a speed column named one of {}",
                    speed_names.join(", ")
                ),
            )
        })?;
    let grade_col = find(GRADE_COLUMNS);
    let time_name = headers.get(time_col).unwrap_or("time_s").to_string();

    Ok(Columns {
        time: time_col,
        time_name,
        speed: speed_col,
        speed_name,
        speed_scale,
        grade: grade_col.map(|gc| (gc, headers.get(gc).unwrap_or("grade").to_string())),
    })
}

/// Reads the rows: times (s), speeds (m/s) and grades, each checked.
#[allow(clippy::type_complexity)]
fn samples(
    file: &str,
    reader: &mut CsvInput,
    c: &Columns,
) -> Result<(Vec<f64>, Vec<f64>, Vec<f64>), InputError> {
    let (time_col, time_name) = (c.time, &c.time_name);
    let (speed_col, speed_name, speed_scale) = (c.speed, c.speed_name, c.speed_scale);
    let mut times = Vec::new();
    let mut speeds = Vec::new();
    let mut grades = Vec::new();
    for row in reader.rows() {
        let row = row?;
        let (line, record) = (row.line, &row.record);
        let number = |col: usize, field: &str, what: &str| -> Result<f64, InputError> {
            let raw = record.get(col).unwrap_or("");
            match raw.parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(v),
                Ok(_) => Err(InputError::field(
                    file,
                    line,
                    field,
                    format!("expected a finite number ({what}), found `{raw}`"),
                )),
                Err(_) => Err(InputError::field(
                    file,
                    line,
                    field,
                    format!("expected a number ({what}), found `{raw}`"),
                )),
            }
        };
        let t = number(time_col, time_name, "seconds")?;
        if let Some(&prev) = times.last()
            && t <= prev
        {
            return Err(InputError::field(
                file,
                line,
                time_name,
                format!("expected time to increase, found {t} after {prev}"),
            ));
        }
        let v = number(speed_col, speed_name, "speed ≥ 0")?;
        if v < 0.0 {
            return Err(InputError::field(
                file,
                line,
                speed_name,
                format!("expected a speed ≥ 0, found {v}"),
            ));
        }
        if v * speed_scale > MAX_SPEED_MPS {
            return Err(InputError::field(
                file,
                line,
                speed_name,
                format!(
                    "expected a speed ≤ {MAX_SPEED_MPS} m/s (360 km/h), found {v} (= {:.1} m/s)",
                    v * speed_scale
                ),
            ));
        }
        if let Some(&t0) = times.first()
            && t - t0 > MAX_DURATION_S as f64
        {
            return Err(InputError::field(
                file,
                line,
                time_name,
                format!(
                    "expected a trace of at most {MAX_DURATION_S} s (7 days) in seconds, found {t} s after a start at {t0} s"
                ),
            ));
        }
        times.push(t);
        speeds.push(v * speed_scale);
        if let Some((gc, name)) = &c.grade {
            let (gc, name) = (*gc, name.as_str());
            let g = number(gc, name, "rise over run")?;
            if g.abs() > MAX_GRADE {
                return Err(InputError::field(
                    file,
                    line,
                    name,
                    format!(
                        "expected a grade in [-{MAX_GRADE}, {MAX_GRADE}] as rise over run (0.05 is 5 %), found {g}"
                    ),
                ));
            }
            grades.push(g);
        }
    }
    Ok((times, speeds, grades))
}

/// The cycle of checked samples: at least 2, resampled to 1 s (with a notice) when they are
/// not on a 1 s grid.
fn finish(
    name: &str,
    file: &str,
    times: Vec<f64>,
    mut speeds: Vec<f64>,
    mut grades: Vec<f64>,
) -> Result<DriveCycle, InputError> {
    if speeds.len() < 2 {
        return Err(InputError::file(
            file,
            format!("expected at least 2 samples, found {}", speeds.len()),
        ));
    }

    let mut notices = Vec::new();
    let uniform = times.windows(2).all(|w| ((w[1] - w[0]) - 1.0).abs() < 1e-9);
    if !uniform {
        let (t_new, v_new) = resample(&times, &speeds);
        let g_new = if grades.is_empty() {
            Vec::new()
        } else {
            resample(&times, &grades).1
        };
        notices.push(format!(
            "{file}: samples are not on a 1 s grid; resampled {} samples over {:.1} s to {} samples at 1 s by linear interpolation",
            times.len(),
            times[times.len() - 1] - times[0],
            t_new.len()
        ));
        speeds = v_new;
        grades = g_new;
    }
    if speeds.len() < 2 {
        return Err(InputError::file(
            file,
            "expected a trace lasting at least 1 s",
        ));
    }
    Ok(DriveCycle {
        name: name.to_string(),
        source: file.to_string(),
        dt_s: 1.0,
        speed_mps: speeds,
        grade: grades,
        notices,
    })
}

/// Linear interpolation of `(t, y)` onto `t0, t0+1, …, ≤ t_end`.
fn resample(t: &[f64], y: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let t0 = t[0];
    let n = ((t[t.len() - 1] - t0) + 1e-9).floor() as usize + 1;
    let mut out_t = Vec::with_capacity(n);
    let mut out_y = Vec::with_capacity(n);
    let mut j = 0;
    for i in 0..n {
        let ti = t0 + i as f64;
        while j + 2 < t.len() && t[j + 1] < ti {
            j += 1;
        }
        let (ta, tb) = (t[j], t[j + 1]);
        let w = ((ti - ta) / (tb - ta)).clamp(0.0, 1.0);
        out_t.push(ti);
        out_y.push(y[j] + w * (y[j + 1] - y[j]));
    }
    (out_t, out_y)
}
