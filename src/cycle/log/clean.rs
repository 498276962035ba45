//! The format-independent half of the log pipeline: raw samples (from CSV rows or GPX points)
//! are sorted, de-duplicated, de-spiked (speed) or de-jumped (GPS), turned into cumulative
//! distance, cut into days by the gap and day rules, and handed to [`super::resample`].

use super::channel::{Channel, gap_limit_s, median_interval_s};
use super::engine::{self, Span};
use super::geo::haversine_m;
use super::raw::{Raw, RawLog};
use super::report::CleaningReport;
use super::smooth;
use super::still;
use super::{
    DaySplit, GapRule, Log, LogOptions, LoggedDay, MAX_DURATION_S, MAX_LOG_SPAN_S, resample,
};
use crate::error::InputError;

/// Samples closer than this in time are duplicates, s.
const SAME_TIME_S: f64 = 1e-3;

/// Runs the pipeline on raw samples and returns the days.
pub(crate) fn finish(mut raw: RawLog, opts: &LogOptions) -> Result<Log, InputError> {
    let file = raw.file.clone();
    let rep = &mut raw.report;
    let mut s = std::mem::take(&mut raw.samples);

    sort_in_time(&mut s, rep);

    check_span(&file, &s, &raw.time_field)?;

    if raw.has_speed {
        despike(&mut s, opts, rep);
    } else {
        reject_jumps(&mut s, opts, rep);
    }

    check_usable(&file, s.len(), opts, rep)?;

    // The logger's own sampling interval (median); gaps are intervals well beyond it.
    let times: Vec<f64> = s.iter().map(|r| r.t_s).collect();
    rep.sample_interval_s = median_interval_s(&times).unwrap_or(1.0);
    let gap_min_s = gap_limit_s(rep.sample_interval_s);
    rep.resampled |= (rep.sample_interval_s - 1.0).abs() > 1e-6;

    // Engine state and gaps, then the driven distance (position logs).
    let (off, spans) = engine::judge(
        &s,
        raw.has_speed,
        &raw.channels_present,
        opts,
        gap_min_s,
        rep,
    );
    let (still, distance) = if raw.has_speed {
        (vec![false; s.len()], Vec::new())
    } else {
        smooth::positions(&mut s, opts, rep);
        let still = still::standstill(&s, opts, rep);
        let d = cumulative_distance(&s, &spans, &still, opts, rep);
        (still, d)
    };

    let day_split = if raw.undated {
        DaySplit::Whole
    } else {
        opts.day_split
    };
    let pieces = cut_days(&s, &spans, day_split, gap_min_s, opts, rep);

    let stem = super::stem_of(&file);
    let mut days = Vec::new();
    for (a, b) in pieces {
        let piece = &s[a..b];
        let span = piece[piece.len() - 1].t_s - piece[0].t_s;
        if piece.len() < 2 || span < opts.min_day_s {
            rep.days_dropped_short += 1;
            rep.rows_in_dropped_days += piece.len();
            continue;
        }
        if span > MAX_DURATION_S as f64 {
            return Err(InputError::field(
                &file,
                piece[piece.len() - 1].line,
                &raw.time_field,
                format!(
                    "expected a day of at most {MAX_DURATION_S} s (7 days), found {span:.0} s from line {}: cut days with log.day_split = \"calendar\" or \"gap\"",
                    piece[0].line
                ),
            ));
        }
        let dist = if distance.is_empty() {
            None
        } else {
            Some(&distance[a..b])
        };
        let ctx = resample::Context {
            has_speed: raw.has_speed,
            has_elevation: raw.has_elevation,
            channels_present: raw.channels_present,
        };
        let judged = resample::Judged {
            off: &off[a..b],
            spans: &spans[a..b - 1],
            still: &still[a..b],
        };
        let day = resample::day(&file, &stem, piece, dist, &judged, &ctx, opts, rep);
        rep.rows_used += piece.len();
        days.push(day);
    }
    for d in &days {
        sanity(d, rep);
    }
    name_days(&mut days, &stem, raw.undated);
    rep.days = days.len();
    if days.is_empty() {
        return Err(InputError::file(
            &file,
            format!(
                "no day of at least {} s (log.min_day_s): {} piece(s) were shorter",
                opts.min_day_s, rep.days_dropped_short
            ),
        ));
    }
    Ok(Log {
        file,
        days,
        report: raw.report,
    })
}

/// Refuses a log spanning more than [`MAX_LOG_SPAN_S`] (a wrong time unit, most likely).
fn check_span(file: &str, s: &[Raw], time_field: &str) -> Result<(), InputError> {
    if let (Some(first), Some(last)) = (s.first(), s.last())
        && last.t_s - first.t_s > MAX_LOG_SPAN_S
    {
        return Err(InputError::field(
            file,
            last.line,
            time_field,
            format!(
                "expected a log spanning at most 366 days, found {:.0} days from line {}: wrong time unit?",
                (last.t_s - first.t_s) / 86_400.0,
                first.line
            ),
        ));
    }
    Ok(())
}

/// Refuses a log with more than [`LogOptions::max_dropped_share`] of its rows unusable, or
/// fewer than 2 `usable` samples.
fn check_usable(
    file: &str,
    usable: usize,
    opts: &LogOptions,
    rep: &CleaningReport,
) -> Result<(), InputError> {
    let unusable = rep.rows_unusable();
    if rep.rows_read > 0 && unusable as f64 > opts.max_dropped_share * rep.rows_read as f64 {
        return Err(InputError::file(
            file,
            format!(
                "{unusable} of {} rows are unusable ({} malformed, {} missing time/speed/position, {} without GPS fix, {} GPS jumps): expected at most {:.0} % (log.max_dropped_share)",
                rep.rows_read,
                rep.rows_malformed,
                rep.rows_missing_value,
                rep.rows_no_fix,
                rep.gps_jumps,
                opts.max_dropped_share * 100.0
            ),
        ));
    }
    if usable < 2 {
        return Err(InputError::file(
            file,
            format!("expected at least 2 usable rows, found {usable}"),
        ));
    }
    Ok(())
}

/// Sorts the samples by time (counting those earlier than a sample before them) and drops
/// those at the same time as an earlier one, the first kept.
fn sort_in_time(s: &mut Vec<Raw>, rep: &mut CleaningReport) {
    let mut latest = f64::NEG_INFINITY;
    for r in s.iter() {
        if r.t_s < latest {
            rep.out_of_order += 1;
        }
        latest = latest.max(r.t_s);
    }
    s.sort_by(|a, b| a.t_s.total_cmp(&b.t_s));
    let before = s.len();
    s.dedup_by(|later, kept| (later.t_s - kept.t_s).abs() < SAME_TIME_S);
    rep.duplicates = before - s.len();
}

/// Cuts the samples into days by `day_split` and the gap rule (a parked gap with
/// [`GapRule::Split`]); counts the gaps filled by interpolation. Returns `[start, end)`
/// sample ranges.
fn cut_days(
    s: &[Raw],
    spans: &[Span],
    day_split: DaySplit,
    gap_min_s: f64,
    opts: &LogOptions,
    rep: &mut CleaningReport,
) -> Vec<(usize, usize)> {
    let day_key = |r: &Raw| ((r.t_s + r.offset_s - opts.day_start_h * 3600.0) / 86_400.0).floor();
    let mut pieces: Vec<(usize, usize)> = Vec::new();
    let mut start = 0;
    for i in 1..s.len() {
        let dt = s[i].t_s - s[i - 1].t_s;
        let long = dt > opts.gap_s;
        let split_gap = long && opts.gap_rule == GapRule::Split && spans[i - 1] == Span::Parked;
        let split = split_gap
            || match day_split {
                DaySplit::Calendar => day_key(&s[i]) != day_key(&s[i - 1]),
                DaySplit::Gap => dt >= opts.day_gap_h * 3600.0,
                DaySplit::Whole => false,
            };
        if split {
            rep.gaps_split += split_gap as usize;
            pieces.push((start, i));
            start = i;
        } else if dt > gap_min_s && !long {
            rep.gaps_interpolated += 1;
            rep.gap_interpolated_s += dt - 1.0;
        }
    }
    pieces.push((start, s.len()));
    pieces
}

/// Names the days `<stem>_<date>`, later pieces of a date `_2`, `_3`, …; an undated log's
/// days are dated `undated`.
fn name_days(days: &mut [LoggedDay], stem: &str, undated: bool) {
    if undated {
        for d in days.iter_mut() {
            d.date = "undated".into();
            d.start_local = format!("{:.0} s after the log's start", d.start_unix_s);
        }
    }
    // Names: `<stem>_<date>`, later pieces of a date `_2`, `_3`, …
    let mut seen: std::collections::BTreeMap<String, usize> = Default::default();
    for d in days.iter_mut() {
        let n = seen.entry(d.date.clone()).or_insert(0);
        *n += 1;
        d.cycle.name = if *n == 1 {
            format!("{stem}_{}", d.date)
        } else {
            format!("{stem}_{}_{n}", d.date)
        };
    }
}

/// Replaces samples above the vehicle speed limit and isolated spikes by their neighbours'
/// interpolation (speed-column logs).
fn despike(s: &mut [Raw], opts: &LogOptions, rep: &mut CleaningReport) {
    let n = s.len();
    let near = |a: &Raw, b: &Raw| (b.t_s - a.t_s) <= opts.gap_s;
    let lerp = |a: &Raw, b: &Raw, t: f64| {
        let w = ((t - a.t_s) / (b.t_s - a.t_s)).clamp(0.0, 1.0);
        a.speed_mps + w * (b.speed_mps - a.speed_mps)
    };
    let vmax = opts.max_vehicle_speed_mps;
    for i in 0..n {
        if s[i].speed_mps <= vmax {
            continue;
        }
        rep.speed_over_limit += 1;
        let prev = (0..i).rev().find(|&j| s[j].speed_mps <= vmax);
        let next = (i + 1..n).find(|&j| s[j].speed_mps <= vmax);
        s[i].speed_mps = match (prev, next) {
            (Some(p), Some(q)) if near(&s[p], &s[i]) && near(&s[i], &s[q]) => {
                lerp(&s[p], &s[q], s[i].t_s)
            }
            _ => vmax,
        };
    }
    for i in 1..n.saturating_sub(1) {
        let (p, c, q) = (s[i - 1], s[i], s[i + 1]);
        if !near(&p, &c) || !near(&c, &q) {
            continue;
        }
        let lim1 = opts.max_accel_mps2 * (c.t_s - p.t_s);
        let lim2 = opts.max_accel_mps2 * (q.t_s - c.t_s);
        let d1 = c.speed_mps - p.speed_mps;
        let d2 = c.speed_mps - q.speed_mps;
        let up = d1 > lim1 && d2 > lim2;
        let down = -d1 > lim1 && -d2 > lim2;
        if up || down {
            s[i].speed_mps = lerp(&p, &q, c.t_s);
            rep.speed_spikes += 1;
        }
    }
}

/// Rejects GPS fixes that jump away from both neighbours (position logs).
fn reject_jumps(s: &mut Vec<Raw>, opts: &LogOptions, rep: &mut CleaningReport) {
    let speed = |a: &Raw, b: &Raw| {
        haversine_m(a.lat_deg, a.lon_deg, b.lat_deg, b.lon_deg) / (b.t_s - a.t_s).max(SAME_TIME_S)
    };
    let comparable = |a: &Raw, b: &Raw| a.segment == b.segment && (b.t_s - a.t_s) <= opts.gap_s;
    let lim = opts.max_gps_speed_mps;
    let mut keep: Vec<Raw> = Vec::with_capacity(s.len());
    for i in 0..s.len() {
        let c = s[i];
        if let (Some(p), Some(q)) = (keep.last(), s.get(i + 1))
            && comparable(p, &c)
            && comparable(&c, q)
            && speed(p, &c) > lim
            && speed(&c, q) > lim
            && speed(p, q) <= lim
        {
            rep.gps_jumps += 1;
            continue;
        }
        keep.push(c);
    }
    *s = keep;
}

/// Cumulative driven distance at each sample, m: haversine steps over logged and driven
/// intervals, none over parked or idled ones, between two samples at rest, over segment joins
/// and lasting GPS jumps (counted, not driven).
fn cumulative_distance(
    s: &[Raw],
    spans: &[Span],
    still: &[bool],
    opts: &LogOptions,
    rep: &mut CleaningReport,
) -> Vec<f64> {
    let mut out = Vec::with_capacity(s.len());
    let mut total = 0.0;
    for i in 0..s.len() {
        if i > 0 {
            let (a, b) = (&s[i - 1], &s[i]);
            let d = haversine_m(a.lat_deg, a.lon_deg, b.lat_deg, b.lon_deg);
            let dt = b.t_s - a.t_s;
            let counted = matches!(spans[i - 1], Span::Logged | Span::Driven);
            if !counted || a.segment != b.segment {
                rep.gap_displacement_m += d;
            } else if still[i - 1] && still[i] {
                rep.gps_still_distance_m += d;
            } else if d / dt.max(SAME_TIME_S) > opts.max_gps_speed_mps {
                rep.gps_steps += 1;
                rep.gps_step_distance_m += d;
            } else {
                total += d;
            }
        }
        out.push(total);
    }
    out
}

/// A day with engine-on time of at least this and no stop is implausible for delivery, s.
const NO_STOP_SUSPICIOUS_S: f64 = 7200.0;
/// Logged distance and odometer differing by more than this share is said.
const ODOMETER_TOLERANCE: f64 = 0.1;

/// Sanity notes for an implausible day: hours without a single stop (on a GPS-only track,
/// standstill lost to noise?), distance far from the odometer's where the log has one.
fn sanity(d: &super::LoggedDay, rep: &mut CleaningReport) {
    let v = super::cut_parked(&d.cycle.speed_mps, &d.parked);
    let still = |x: f64| x < crate::cycle::STOP_SPEED_MPS;
    let stops = v
        .windows(2)
        .filter(|w| !still(w[0]) && still(w[1]))
        .count()
        .saturating_sub(usize::from(v.last().is_some_and(|x| still(*x))));
    let hours = v.len() as f64 / 3600.0;
    if stops == 0 && v.len() as f64 >= NO_STOP_SUSPICIOUS_S {
        rep.notices.push(format!(
            "day {}: no stop in {hours:.1} h with the engine on: implausible for a delivery day (a GPS track whose standstill was lost, or a wrong speed column?)",
            d.date
        ));
    }
    let km: f64 = v.windows(2).map(|w| 0.5 * (w[0] + w[1])).sum::<f64>() / 1000.0;
    if let Some(c) = d.channel(Channel::OdometerM) {
        let odo_km = (c.values.last().copied().unwrap_or(0.0)
            - c.values.first().copied().unwrap_or(0.0))
            / 1000.0;
        if odo_km > 0.5 && (km - odo_km).abs() > ODOMETER_TOLERANCE * odo_km {
            rep.notices.push(format!(
                "day {}: {km:.1} km logged but the odometer advanced {odo_km:.1} km",
                d.date
            ));
        }
    }
}
