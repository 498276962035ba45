//! Engine state and gaps: whether each stretch between two samples was driven, idled or
//! parked with the engine off (docs/fleet.md, "Parked or idling"). [`judge`] decides it from,
//! in order:
//!
//! 1. **an engine channel**: `ignition` (on/off), else `engine_rpm` (on at or above
//!    [`LogOptions::engine_on_rpm`]). A state holds until the next sample that says otherwise:
//!    the stretch after an "off" sample is parked, whatever its length. A gap longer than
//!    [`LogOptions::gap_s`] after an "on" sample is driven when the vehicle moved (2.), idled
//!    when it lasts at most [`LogOptions::engine_on_gap_s`] or the logger's standstill
//!    interval (3.), and parked when longer: the logger lost power with the ignition. An
//!    "off" sample at more than [`OFF_MOVING_MPS`] is not believed (counted).
//! 2. without one, for an interval longer than [`LogOptions::gap_s`]: **did it move?** Speeds
//!    above [`MOVING_MPS`] at both ends, or a displacement of more than
//!    [`LogOptions::park_move_m`], is driven;
//! 3. else **the logging pattern**: a logger that keeps logging at a standstill, only slowly
//!    (runs of consecutive slow intervals at a standstill), throttles its logging while the
//!    engine idles. A standstill gap no longer than that interval (×1.25; or than
//!    [`LogOptions::standstill_logging_s`] when stated) is idled; a longer one is parked.

use super::LogOptions;
use super::channel::{CHANNEL_COUNT, Channel};
use super::geo::haversine_m;
use super::raw::Raw;
use super::report::CleaningReport;

/// What the stretch between two consecutive samples was.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Span {
    /// An ordinary interval (at most `gap_s`, engine not off): interpolated.
    Logged,
    /// Parked with the engine off: zero speed, no distance, cut from the simulated day.
    Parked,
    /// A long standstill with the engine running: zero speed, no distance, idled.
    Idle,
    /// A long interval over which the vehicle moved: interpolated, distance counted.
    Driven,
}

/// Speeds above this at both ends of a gap mean the vehicle was moving, m/s.
pub const MOVING_MPS: f64 = 0.5;
/// An "off" sample faster than this is a faulty ignition signal, not parking, m/s.
pub const OFF_MOVING_MPS: f64 = 1.0;
/// Longest interval considered a logger's standstill heartbeat, s.
const MAX_HEARTBEAT_S: f64 = 900.0;
/// Standstill below this mean speed over an interval (positions), m/s.
const STILL_MPS: f64 = 0.3;

/// The engine state of each sample (`None`: the log has no engine channel), held forward
/// over missing values (and backward before the first known one).
fn engine_states(
    s: &[Raw],
    present: &[bool; CHANNEL_COUNT],
    opts: &LogOptions,
) -> Option<Vec<bool>> {
    let raw: Vec<f64> = if present[Channel::Ignition.index()] {
        s.iter()
            .map(|r| r.channels[Channel::Ignition.index()])
            .collect()
    } else if present[Channel::EngineRpm.index()] {
        s.iter()
            .map(|r| {
                let v = r.channels[Channel::EngineRpm.index()];
                if v.is_finite() {
                    (v >= opts.engine_on_rpm) as u8 as f64
                } else {
                    f64::NAN
                }
            })
            .collect()
    } else {
        return None;
    };
    let first = raw.iter().copied().find(|v| v.is_finite())?;
    let mut last = first;
    Some(
        raw.iter()
            .map(|v| {
                if v.is_finite() {
                    last = *v;
                }
                last >= 0.5
            })
            .collect(),
    )
}

/// Judges every interval (see the module docs): per sample, whether the engine is off; per
/// interval, its [`Span`].
pub(crate) fn judge(
    s: &[Raw],
    has_speed: bool,
    present: &[bool; CHANNEL_COUNT],
    opts: &LogOptions,
    gap_min_s: f64,
    rep: &mut CleaningReport,
) -> (Vec<bool>, Vec<Span>) {
    let n = s.len();
    let has_pos = s.iter().any(|r| r.lat_deg.is_finite());
    let moved_m = |a: &Raw, b: &Raw| {
        if a.lat_deg.is_finite() && b.lat_deg.is_finite() && a.segment == b.segment {
            haversine_m(a.lat_deg, a.lon_deg, b.lat_deg, b.lon_deg)
        } else {
            0.0
        }
    };
    let still = |a: &Raw, b: &Raw| {
        let dt = (b.t_s - a.t_s).max(1e-3);
        if has_speed {
            a.speed_mps < STILL_MPS && b.speed_mps < STILL_MPS
        } else {
            moved_m(a, b) / dt < STILL_MPS && moved_m(a, b) <= opts.park_move_m
        }
    };
    let moving = |a: &Raw, b: &Raw| {
        (has_speed && a.speed_mps > MOVING_MPS && b.speed_mps > MOVING_MPS)
            || (has_pos && moved_m(a, b) > opts.park_move_m)
    };
    let states = engine_states(s, present, opts);
    let mut off = vec![false; n];
    if let Some(on) = &states {
        rep.engine_source = if present[Channel::Ignition.index()] {
            "ignition".into()
        } else {
            "engine_rpm".into()
        };
        for k in 0..n {
            if !on[k] {
                if has_speed && s[k].speed_mps > OFF_MOVING_MPS {
                    rep.engine_off_moving += 1;
                } else {
                    off[k] = true;
                }
            }
        }
    } else {
        rep.engine_source = "none (gaps judged by movement and logging pattern)".into();
    }
    // The standstill heartbeat of a logger that throttles: consecutive slow standstill
    // intervals.
    let heartbeat = if opts.standstill_logging_s > 0.0 {
        Some(opts.standstill_logging_s)
    } else {
        let slow = |k: usize| {
            let dt = s[k + 1].t_s - s[k].t_s;
            dt > gap_min_s && dt <= MAX_HEARTBEAT_S && still(&s[k], &s[k + 1])
        };
        let mut beats: Vec<f64> = (1..n.saturating_sub(1))
            .filter(|&k| slow(k - 1) && slow(k))
            .map(|k| s[k + 1].t_s - s[k].t_s)
            .collect();
        beats.sort_by(f64::total_cmp);
        (beats.len() >= 3).then(|| 1.25 * beats[(beats.len() * 9) / 10])
    };
    rep.standstill_logging_s = heartbeat.unwrap_or(0.0);
    let mut spans = Vec::with_capacity(n.saturating_sub(1));
    for k in 0..n.saturating_sub(1) {
        let (a, b) = (&s[k], &s[k + 1]);
        let dt = b.t_s - a.t_s;
        let long = dt > opts.gap_s;
        let span = if states.is_some() {
            if off[k] {
                Span::Parked
            } else if !long {
                Span::Logged
            } else if moving(a, b) {
                Span::Driven
            } else if dt <= opts.engine_on_gap_s.max(heartbeat.unwrap_or(0.0)) {
                Span::Idle
            } else {
                Span::Parked
            }
        } else if !long {
            Span::Logged
        } else if moving(a, b) {
            Span::Driven
        } else if heartbeat.is_some_and(|h| dt <= h) {
            Span::Idle
        } else {
            Span::Parked
        };
        if long {
            match span {
                Span::Idle => {
                    rep.gaps_idle += 1;
                    rep.gap_idle_s += dt;
                }
                Span::Driven => rep.gaps_driven += 1,
                _ => {}
            }
        }
        spans.push(span);
    }
    (off, spans)
}
