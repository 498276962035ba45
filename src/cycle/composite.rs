//! Composite days: a declarative list of segments that the loader expands (docs/model.md §2).
//!
//! ```toml
//! name = "industry_partner"
//! description = "30 min highway, five 5-min stops with city driving between, highway back"
//! segments = [
//!   { cycle = "hwfet", repeat = 3 },
//!   { group = [ { cycle = "nycc" }, { idle_s = 300 } ], repeat = 5 },
//!   { cycle = "hwfet", repeat = 2 },
//! ]
//! ```
//!
//! A segment is exactly one of `cycle` (a shipped name or a path relative to this file),
//! `idle_s` (standing still for that many seconds: `s + 1` zero samples) or `group` (a nested
//! list), with an optional `repeat` (default 1). Joining drops the leading sample of each
//! following segment, so durations add; segments must meet at the same speed.
//!
//! Expansion is bounded: a day longer than 7 days, a group with no segments, a repeat
//! larger than the samples a day may hold, and composite files that refer to each other in
//! a loop (the error shows the chain) are refused before they can fill memory or the stack.

use super::DriveCycle;
use crate::error::{InputError, toml_error};
use serde::Deserialize;
use std::path::Path;
use toml::Spanned;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct CompositeFile {
    name: Option<String>,
    #[allow(dead_code)]
    description: Option<String>,
    segments: Vec<Spanned<Segment>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Segment {
    cycle: Option<String>,
    idle_s: Option<i64>,
    group: Option<Vec<Spanned<Segment>>>,
    repeat: Option<i64>,
}

/// Most composite files nested in one another.
const MAX_FILE_DEPTH: usize = 16;

thread_local! {
    /// The composite files being expanded on this thread, outermost first.
    static CHAIN: std::cell::RefCell<Vec<(String, String)>> = const { std::cell::RefCell::new(Vec::new()) };
}

/// Removes this file from [`CHAIN`] when its expansion ends, however it ends.
struct InChain;

impl Drop for InChain {
    fn drop(&mut self) {
        CHAIN.with(|c| c.borrow_mut().pop());
    }
}

/// Enters `file` into the chain of files being expanded, refusing a loop or a chain deeper
/// than [`MAX_FILE_DEPTH`].
fn enter(file: &str) -> Result<InChain, InputError> {
    let key = std::fs::canonicalize(file)
        .map(|p| p.display().to_string())
        .unwrap_or_else(|_| file.to_string());
    CHAIN.with(|c| {
        let mut c = c.borrow_mut();
        let shown = || {
            c.iter()
                .map(|(_, f)| f.as_str())
                .chain(std::iter::once(file))
                .collect::<Vec<_>>()
                .join(" → ")
        };
        if c.iter().any(|(k, _)| *k == key) {
            return Err(InputError::file(
                file,
                format!("composite days refer to each other in a loop: {}", shown()),
            ));
        }
        if c.len() >= MAX_FILE_DEPTH {
            return Err(InputError::file(
                file,
                format!(
                    "composite days nested more than {MAX_FILE_DEPTH} files deep: {}",
                    shown()
                ),
            ));
        }
        c.push((key, file.to_string()));
        Ok(InChain)
    })
}

/// Parses and expands a composite day.
pub fn parse(file: &str, text: &str, base: Option<&Path>) -> Result<DriveCycle, InputError> {
    let _in_chain = enter(file)?;
    let parsed: CompositeFile = toml::from_str(text).map_err(|e| toml_error(file, text, &e))?;
    let name = parsed.name.clone().unwrap_or_else(|| {
        Path::new(file)
            .file_stem()
            .map(|s| s.to_string_lossy().to_string())
            .unwrap_or_else(|| file.to_string())
    });
    if parsed.segments.is_empty() {
        return Err(InputError::file(
            file,
            "field `segments`: expected at least one segment",
        ));
    }
    let mut out: Vec<f64> = Vec::new();
    let mut grade: Vec<f64> = Vec::new();
    let mut any_grade = false;
    let mut notices = Vec::new();
    expand(
        file,
        text,
        base,
        &parsed.segments,
        &mut out,
        &mut grade,
        &mut any_grade,
        &mut notices,
        0,
    )?;
    if out.len() < 2 {
        return Err(InputError::file(file, "expands to fewer than 2 samples"));
    }
    Ok(DriveCycle {
        name,
        source: file.to_string(),
        dt_s: 1.0,
        speed_mps: out,
        grade: if any_grade { grade } else { Vec::new() },
        notices,
    })
}

#[allow(clippy::too_many_arguments)]
// long: the composite grammar (groups, repeats, segments) in one reader with one error style.
fn expand(
    file: &str,
    text: &str,
    base: Option<&Path>,
    segments: &[Spanned<Segment>],
    out: &mut Vec<f64>,
    grade: &mut Vec<f64>,
    any_grade: &mut bool,
    notices: &mut Vec<String>,
    depth: usize,
) -> Result<(), InputError> {
    if depth > 16 {
        return Err(InputError::file(
            file,
            "groups nested deeper than 16 levels",
        ));
    }
    for seg in segments {
        let line = crate::input::line_at(text, seg.span().start);
        let s = seg.get_ref();
        let repeat = s.repeat.unwrap_or(1);
        // Every repetition adds at least one sample, so more than a day's samples is refused
        // at once (an empty group with a huge repeat would otherwise spin).
        if repeat < 1 {
            return Err(InputError::field(
                file,
                line,
                "repeat",
                format!("expected an integer ≥ 1, found {repeat}"),
            ));
        }
        let kinds = s.cycle.is_some() as u8 + s.idle_s.is_some() as u8 + s.group.is_some() as u8;
        if kinds != 1 {
            return Err(InputError::field(
                file,
                line,
                "segment",
                "expected exactly one of `cycle`, `idle_s` or `group`",
            ));
        }
        let too_long = || {
            InputError::field(
                file,
                line,
                "repeat",
                format!(
                    "the day expands past {} s (7 days): expected a day no longer than that",
                    super::MAX_DURATION_S
                ),
            )
        };
        if repeat > super::MAX_DURATION_S as i64 {
            return Err(too_long());
        }
        if let Some(g) = &s.group {
            if g.is_empty() {
                return Err(InputError::field(
                    file,
                    line,
                    "group",
                    "expected at least one segment in the group",
                ));
            }
            for _ in 0..repeat {
                expand(
                    file,
                    text,
                    base,
                    g,
                    out,
                    grade,
                    any_grade,
                    notices,
                    depth + 1,
                )?;
                if out.len() > super::MAX_DURATION_S + 1 {
                    return Err(too_long());
                }
            }
            continue;
        }
        let piece = if let Some(c) = &s.cycle {
            super::load_with_base(c, base, &super::LogOptions::default()).map_err(|e| match e {
                InputError::UnknownName { known, .. } if crate::error::looks_like_path(c) => {
                    InputError::field(
                        file,
                        line,
                        "cycle",
                        format!(
                            "file not found: {} (a path is relative to this file's folder; shipped cycles: {known})",
                            base.map(|b| b.join(c)).unwrap_or_else(|| c.into()).display()
                        ),
                    )
                }
                InputError::UnknownName { known, .. } => InputError::field(
                    file,
                    line,
                    "cycle",
                    format!("unknown cycle `{c}`: expected one of {known}, or a path relative to this file"),
                ),
                other => other,
            })?
        } else {
            let secs = s.idle_s.unwrap_or(0);
            if secs < 1 || secs > super::MAX_DURATION_S as i64 {
                return Err(InputError::field(
                    file,
                    line,
                    "idle_s",
                    format!(
                        "expected a whole number of seconds in [1, {}], found {secs}",
                        super::MAX_DURATION_S
                    ),
                ));
            }
            DriveCycle::idle(secs as usize)
        };
        notices.extend(piece.notices.iter().cloned());
        for _ in 0..repeat {
            append(file, line, out, grade, any_grade, &piece)?;
            if out.len() > super::MAX_DURATION_S + 1 {
                return Err(too_long());
            }
        }
    }
    Ok(())
}

fn append(
    file: &str,
    line: u64,
    out: &mut Vec<f64>,
    grade: &mut Vec<f64>,
    any_grade: &mut bool,
    piece: &DriveCycle,
) -> Result<(), InputError> {
    let skip = if let Some(&last) = out.last() {
        let first = piece.speed_mps[0];
        if (first - last).abs() > 0.01 {
            return Err(InputError::field(
                file,
                line,
                "cycle",
                format!(
                    "`{}` starts at {first:.3} m/s but the day so far ends at {last:.3} m/s: expected segments to meet at the same speed",
                    piece.name
                ),
            ));
        }
        1
    } else {
        0
    };
    let g: Vec<f64> = if piece.grade.is_empty() {
        vec![0.0; piece.speed_mps.len()]
    } else {
        *any_grade = true;
        piece.grade.clone()
    };
    out.extend_from_slice(&piece.speed_mps[skip..]);
    grade.extend_from_slice(&g[skip..]);
    Ok(())
}
