//! What the command line says on stderr besides errors: notes, progress and "wrote …" lines,
//! all silenced by `--quiet` (errors and warnings are always printed), and the one way
//! rates and counts are written for a person ("11.5 k/s", "1 thread").

use std::sync::atomic::{AtomicBool, Ordering};

static QUIET: AtomicBool = AtomicBool::new(false);

/// Sets `--quiet` for the rest of the run.
pub fn set_quiet(q: bool) {
    QUIET.store(q, Ordering::Relaxed);
}

/// Whether `--quiet` was given.
pub fn quiet() -> bool {
    QUIET.load(Ordering::Relaxed)
}

/// `eprintln!` unless `--quiet`.
#[macro_export]
macro_rules! say {
    ($($arg:tt)*) => {
        if !$crate::say::quiet() {
            eprintln!($($arg)*);
        }
    };
}

/// A note line (`note: …`) unless `--quiet`.
pub fn note(text: impl std::fmt::Display) {
    if !quiet() {
        eprintln!("note: {text}");
    }
}

/// A rate per second in three significant figures with an SI prefix: `11.5 k designs/s`,
/// `291 M design-steps/s`, `0.52 designs/s`.
pub fn rate(per_s: f64, unit: &str) -> String {
    if !per_s.is_finite() || per_s <= 0.0 {
        return format!("– {unit}/s");
    }
    let (v, p) = [(1e12, "T "), (1e9, "G "), (1e6, "M "), (1e3, "k ")]
        .into_iter()
        .find(|(s, _)| per_s >= *s)
        .map(|(s, p)| (per_s / s, p))
        .unwrap_or((per_s, ""));
    let digits = if v >= 99.95 {
        0
    } else if v >= 9.995 {
        1
    } else {
        2
    };
    format!("{v:.digits$} {p}{unit}/s")
}

/// A count with its noun: `1 cycle`, `3 cycles`.
pub fn count(n: usize, noun: &str) -> String {
    format!("{n} {noun}{}", if n == 1 { "" } else { "s" })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rates_read_plainly() {
        assert_eq!(rate(11_468.122_6, "designs"), "11.5 k designs/s");
        assert_eq!(rate(2.91e8, "design-steps"), "291 M design-steps/s");
        assert_eq!(rate(0.52, "designs"), "0.52 designs/s");
        assert_eq!(rate(0.0, "design-steps"), "– design-steps/s");
    }
}
