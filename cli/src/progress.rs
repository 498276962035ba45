//! The command line's [`Progress`]: an indicatif bar for stages with a known size, a line on
//! stderr for the rest (the library reports progress through the trait and never prints).

use indicatif::{ProgressBar, ProgressStyle};
use raps::progress::Progress;

/// Progress on stderr: one bar per sized stage, notes printed above it.
#[derive(Default)]
pub struct Bar {
    bar: Option<ProgressBar>,
    unit: String,
}

impl Bar {
    /// A progress display whose bars count `unit` (e.g. "designs").
    pub fn new(unit: &str) -> Bar {
        Bar {
            bar: None,
            unit: unit.to_string(),
        }
    }

    /// Starts the current bar at `pos` (a resumed sweep).
    pub fn set_position(&mut self, pos: u64) {
        if let Some(b) = &self.bar {
            b.set_position(pos);
        }
    }

    /// Clears the bar.
    pub fn finish(&mut self) {
        if let Some(b) = self.bar.take() {
            b.finish_and_clear();
        }
    }
}

impl Drop for Bar {
    fn drop(&mut self) {
        self.finish();
    }
}

fn style(unit: &str) -> ProgressStyle {
    ProgressStyle::with_template(&format!(
        "{{elapsed_precise}} [{{bar:40}}] {{human_pos}}/{{human_len}} {unit} ({{rate}}, eta {{eta}})"
    ))
    .unwrap_or_else(|_| ProgressStyle::default_bar())
    .with_key("rate", {
        let unit = unit.to_string();
        move |s: &indicatif::ProgressState, w: &mut dyn std::fmt::Write| {
            let _ = w.write_str(&crate::say::rate(s.per_sec(), &unit));
        }
    })
    .progress_chars("=> ")
}

impl Progress for Bar {
    fn stage(&mut self, name: &str, total: Option<u64>) {
        self.finish();
        if crate::say::quiet() {
            return;
        }
        eprintln!("{name}");
        if let Some(t) = total {
            let b = ProgressBar::new(t);
            b.set_style(style(&self.unit));
            self.bar = Some(b);
        }
    }

    fn advance(&mut self, n: u64) {
        if let Some(b) = &self.bar {
            b.inc(n);
        }
    }

    fn note(&mut self, line: &str) {
        if crate::say::quiet() {
            return;
        }
        match &self.bar {
            Some(b) => b.println(line),
            None => eprintln!("{line}"),
        }
    }
}
