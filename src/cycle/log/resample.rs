//! One day of cleaned raw samples → the 1 s grid: speed (interpolated, or differentiated from
//! distance and smoothed), parked gaps, the acceleration clip, grade from elevation and the
//! channels.

use super::channel::CHANNEL_COUNT;
use super::engine::Span;
use super::geo::{grade_from_elevation, moving_average};
use super::raw::Raw;
use super::report::CleaningReport;
use super::timefmt::local_strings;
use super::{Channel, DriveCycle, LogOptions, LoggedDay, MeasuredChannel};

/// How the cleaner judged the day's samples and intervals ([`super::engine::judge`]).
pub(crate) struct Judged<'a> {
    /// Per sample: the engine is off.
    pub off: &'a [bool],
    /// Per interval between samples.
    pub spans: &'a [Span],
    /// Per sample: at rest on a GPS-only track ([`super::still`]).
    pub still: &'a [bool],
}

/// What the day's columns hold.
pub(crate) struct Context {
    pub has_speed: bool,
    pub has_elevation: bool,
    pub channels_present: [bool; CHANNEL_COUNT],
}

/// For each grid time `t0 + k`: the raw interval `j` it falls in (`t_j ≤ t < t_{j+1}`, the last
/// sample for the end) and its weight within it.
fn brackets(piece: &[Raw]) -> Vec<(usize, f64)> {
    let t0 = piece[0].t_s;
    let span = piece[piece.len() - 1].t_s - t0;
    let n = (span + 1e-9).floor() as usize + 1;
    let mut out = Vec::with_capacity(n);
    let mut j = 0;
    for k in 0..n {
        let t = t0 + k as f64;
        while j + 2 < piece.len() && piece[j + 1].t_s <= t {
            j += 1;
        }
        let (a, b) = (piece[j].t_s, piece[j + 1].t_s);
        out.push((j, ((t - a) / (b - a)).clamp(0.0, 1.0)));
    }
    out
}

/// Linear interpolation (or, for a `step` state, the last value) of a sparse series (`NaN` =
/// missing) onto the grid; returns the values and how many raw values were missing. All
/// missing gives `None`.
fn sparse(
    piece: &[Raw],
    grid: &[(usize, f64)],
    step: bool,
    get: impl Fn(&Raw) -> f64,
) -> Option<(Vec<f64>, usize)> {
    let valid: Vec<(f64, f64)> = piece
        .iter()
        .filter(|r| get(r).is_finite())
        .map(|r| (r.t_s, get(r)))
        .collect();
    let missing = piece.len() - valid.len();
    if valid.is_empty() {
        return None;
    }
    let t0 = piece[0].t_s;
    let mut j = 0;
    let values = (0..grid.len())
        .map(|k| {
            let t = t0 + k as f64;
            while j + 1 < valid.len() && valid[j + 1].0 <= t {
                j += 1;
            }
            let (ta, va) = valid[j];
            match valid.get(j + 1) {
                Some(&(tb, vb)) if t > ta && !step => {
                    va + (vb - va) * ((t - ta) / (tb - ta)).clamp(0.0, 1.0)
                }
                _ => va,
            }
        })
        .collect();
    Some((values, missing))
}

/// Builds one day. `distance_m` is the cumulative driven distance of position logs.
#[allow(clippy::too_many_arguments)]
pub(crate) fn day(
    file: &str,
    stem: &str,
    piece: &[Raw],
    distance_m: Option<&[f64]>,
    judged: &Judged,
    ctx: &Context,
    opts: &LogOptions,
    rep: &mut CleaningReport,
) -> LoggedDay {
    let grid = brackets(piece);
    // Off the 1 s grid: a sample at a fractional second from the first, or closer than 1 s.
    let t0 = piece[0].t_s;
    let off_grid = piece.iter().any(|r| {
        let x = r.t_s - t0;
        (x - x.round()).abs() > 1e-6
    }) || piece.windows(2).any(|w| w[1].t_s - w[0].t_s < 1.0 - 1e-6);
    if off_grid {
        rep.resampled = true;
    }
    let (parked, idle) = rests(&grid, judged);
    let mut v = if ctx.has_speed {
        measured_speeds(piece, &grid, &parked, &idle)
    } else {
        derived_speeds(distance_m.unwrap_or(&[]), &grid, &parked, &idle, opts, rep)
    };
    clip_speeds(&mut v, opts, rep);

    // Parked ranges and gap counts.
    let ranges = runs(&parked);
    rep.gaps_parked += piece
        .windows(2)
        .zip(judged.spans)
        .filter(|(w, sp)| w[1].t_s - w[0].t_s > opts.gap_s && **sp == Span::Parked)
        .count();
    rep.parked_s += parked.iter().filter(|p| **p).count() as f64;

    let grade = if ctx.has_elevation {
        grade(piece, &grid, &v, opts, rep)
    } else {
        Vec::new()
    };
    let channels = channels(piece, &grid, &parked, ctx, rep);

    let first = &piece[0];
    let local_s = first.t_s + first.offset_s;
    let date = local_strings(local_s - opts.day_start_h * 3600.0).0;
    let start_local = local_strings(local_s).1;
    LoggedDay {
        cycle: DriveCycle {
            name: format!("{stem}_{date}"),
            source: file.to_string(),
            dt_s: 1.0,
            speed_mps: v,
            grade,
            notices: Vec::new(),
        },
        date,
        start_local,
        start_unix_s: first.t_s,
        channels,
        parked: ranges,
        lines: (first.line, piece[piece.len() - 1].line),
    }
}

/// Per grid point: parked (at an engine-off sample or inside a parked interval) and idle
/// (inside an idled gap, or at rest on a GPS-only track: zero speed).
fn rests(grid: &[(usize, f64)], judged: &Judged) -> (Vec<bool>, Vec<bool>) {
    let parked_at = |&(j, w): &(usize, f64)| {
        if w <= 0.0 {
            judged.off[j]
        } else if w >= 1.0 {
            judged.off[j + 1]
        } else {
            judged.spans[j] == Span::Parked
        }
    };
    let parked: Vec<bool> = grid.iter().map(parked_at).collect();
    let at_rest = |&(j, w): &(usize, f64)| {
        if w <= 0.0 {
            judged.still[j]
        } else if w >= 1.0 {
            judged.still[j + 1]
        } else {
            judged.still[j] && judged.still[j + 1]
        }
    };
    let idle: Vec<bool> = grid
        .iter()
        .map(|g| (g.1 > 0.0 && g.1 < 1.0 && judged.spans[g.0] == Span::Idle) || at_rest(g))
        .collect();
    (parked, idle)
}

/// Speeds from a speed column: interpolated, zero at rest.
fn measured_speeds(
    piece: &[Raw],
    grid: &[(usize, f64)],
    parked: &[bool],
    idle: &[bool],
) -> Vec<f64> {
    grid.iter()
        .zip(parked.iter().zip(idle))
        .map(|(&(j, w), (&p, &i))| {
            if p || i {
                0.0
            } else {
                let a = piece[j].speed_mps;
                let b = piece[(j + 1).min(piece.len() - 1)].speed_mps;
                a + w * (b - a)
            }
        })
        .collect()
}

/// Speeds from the cumulative distance `dist` of a position log: interpolated onto the
/// grid, differentiated (central difference), smoothed within each run of motion, zero at
/// rest and below [`LogOptions::gps_stationary_mps`].
fn derived_speeds(
    dist: &[f64],
    grid: &[(usize, f64)],
    parked: &[bool],
    idle: &[bool],
    opts: &LogOptions,
    rep: &mut CleaningReport,
) -> Vec<f64> {
    let n = grid.len();
    let s: Vec<f64> = grid
        .iter()
        .zip(parked)
        .map(|(&(j, w), &p)| {
            let b = (j + 1).min(dist.len() - 1);
            if p {
                dist[j]
            } else {
                dist[j] + w * (dist[b] - dist[j])
            }
        })
        .collect();
    let raw_v: Vec<f64> = (0..n)
        .map(|k| match (k, n) {
            (_, 1) => 0.0,
            (0, _) => s[1] - s[0],
            (k, n) if k == n - 1 => s[k] - s[k - 1],
            (k, _) => 0.5 * (s[k + 1] - s[k - 1]),
        })
        .collect();
    // Smoothed within each run of motion only, so that no speed leaks into a rest.
    let moving: Vec<bool> = parked.iter().zip(idle).map(|(p, i)| !(*p || *i)).collect();
    let mut smooth = raw_v.clone();
    for (a, k) in runs(&moving) {
        smooth[a..k].copy_from_slice(&moving_average(&raw_v[a..k], opts.smooth_s | 1));
    }
    for (x, p) in smooth.iter_mut().zip(parked.iter().zip(idle)) {
        if *p.0 || *p.1 {
            *x = 0.0;
        } else if *x > 0.0 && *x < opts.gps_stationary_mps {
            *x = 0.0;
            rep.stationary_zeroed += 1;
        }
    }
    smooth
}

/// The speed limit ([`LogOptions::max_vehicle_speed_mps`]) and the acceleration clip:
/// forward for rises, backward for falls; speeds only go down.
fn clip_speeds(v: &mut [f64], opts: &LogOptions, rep: &mut CleaningReport) {
    let n = v.len();
    for x in v.iter_mut() {
        if *x > opts.max_vehicle_speed_mps {
            *x = opts.max_vehicle_speed_mps;
            rep.speed_over_limit += 1;
        }
    }
    let a = opts.max_accel_mps2;
    let mut changed = vec![false; n];
    for k in 1..n {
        if v[k] > v[k - 1] + a {
            v[k] = v[k - 1] + a;
            changed[k] = true;
        }
    }
    for k in (0..n.saturating_sub(1)).rev() {
        if v[k] > v[k + 1] + a {
            v[k] = v[k + 1] + a;
            changed[k] = true;
        }
    }
    rep.accel_clipped += changed.iter().filter(|c| **c).count();
}

/// The runs `[start, end)` where `set` holds.
fn runs(set: &[bool]) -> Vec<(usize, usize)> {
    let n = set.len();
    let mut ranges = Vec::new();
    let mut k = 0;
    while k < n {
        if set[k] {
            let start = k;
            while k < n && set[k] {
                k += 1;
            }
            ranges.push((start, k));
        } else {
            k += 1;
        }
    }
    ranges
}

/// Grade from elevation over the driven distance of the final speeds `v`.
fn grade(
    piece: &[Raw],
    grid: &[(usize, f64)],
    v: &[f64],
    opts: &LogOptions,
    rep: &mut CleaningReport,
) -> Vec<f64> {
    let n = grid.len();
    let Some((h, missing)) = sparse(piece, grid, false, |r| r.elevation_m) else {
        *rep.channel_missing.entry("elevation_m".into()).or_insert(0) += piece.len();
        return Vec::new();
    };
    if missing > 0 {
        *rep.channel_missing.entry("elevation_m".into()).or_insert(0) += missing;
    }
    let mut s = Vec::with_capacity(n);
    let mut total = 0.0;
    for k in 0..n {
        if k > 0 {
            total += 0.5 * (v[k - 1] + v[k]);
        }
        s.push(total);
    }
    let mut grade = grade_from_elevation(&s, &h, opts.grade_window_m);
    for g in grade.iter_mut() {
        if g.abs() > opts.max_grade {
            *g = g.clamp(-opts.max_grade, opts.max_grade);
            rep.grade_clamped += 1;
        }
    }
    grade
}

/// The day's measured channels on the grid (zero while parked where [`Channel::parked_zero`]).
fn channels(
    piece: &[Raw],
    grid: &[(usize, f64)],
    parked: &[bool],
    ctx: &Context,
    rep: &mut CleaningReport,
) -> Vec<MeasuredChannel> {
    let n = grid.len();
    let mut channels = Vec::new();
    for ch in Channel::ALL {
        let ci = ch.index();
        if !ctx.channels_present[ci] {
            continue;
        }
        let (mut values, missing) = match sparse(piece, grid, ch.holds(), |r| r.channels[ci]) {
            Some(x) => x,
            None => (vec![0.0; n], piece.len()),
        };
        if missing > 0 {
            *rep.channel_missing.entry(ch.name().into()).or_insert(0) += missing;
        }
        if ch.parked_zero() {
            for (x, p) in values.iter_mut().zip(parked) {
                if *p {
                    *x = 0.0;
                }
            }
        }
        channels.push(MeasuredChannel {
            channel: ch,
            values,
        });
    }
    channels
}
