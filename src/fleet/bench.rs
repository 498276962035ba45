//! `raps fleet bench`: a synthetic fleet in memory (no files), evaluated end to end by the
//! fleet engine ([`run`]): N vehicles (presets and delivery classes drawn as `raps fleet
//! synth` draws them) × D synthetic days × K random designs (the same for every vehicle),
//! through the same streamed multi-case calls and per-design running sums as the analyses.
//! It reports design-days (pairs) and design-steps per second, the survey pass (day
//! generation and the conventional van) timed apart.

use super::analysis::vehicle::Sums;
use super::designs::{DesignSet, Listed};
use super::engine::{self, Consumer, EngineConfig, EngineStats, Layout, Outcome, Position};
use super::synth_write::vehicle_kind;
use super::{Fleet, FleetError, survey};
use crate::design::{Design, random_designs};
use crate::error::InputError;
use crate::eval::Evaluator;
use crate::progress::Progress;
use serde::Serialize;
use std::collections::BTreeMap;
use std::time::Instant;

/// What to time.
#[derive(Debug, Clone, PartialEq)]
pub struct BenchConfig {
    pub vehicles: usize,
    pub days: usize,
    pub designs: usize,
    pub seed: u64,
    pub engine: EngineConfig,
}

/// What it measured.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BenchResult {
    pub vehicles: usize,
    pub days: u64,
    pub designs: usize,
    /// Simulated steps of one design over every day.
    pub steps: u64,
    /// The survey pass: days generated, conventional van simulated, s.
    pub survey_seconds: f64,
    pub engine: EngineStats,
    /// Designs whose sums were kept (a check that every outcome arrived).
    pub accumulated: u64,
}

impl BenchResult {
    pub fn design_days_per_s(&self) -> f64 {
        self.engine.pairs as f64 / self.engine.seconds.max(1e-9)
    }
    pub fn design_steps_per_s(&self) -> f64 {
        self.engine.design_steps as f64 / self.engine.seconds.max(1e-9)
    }
}

/// The manifest of a synthetic fleet of `n` vehicles × `d` days (seeded).
pub fn manifest_text(n: usize, d: usize, seed: u64) -> String {
    let mut t = String::from("name = \"bench\"\n");
    for v in 0..n {
        let (preset, class) = vehicle_kind(seed, v);
        t += &format!(
            "\n[[vehicle]]\nid = \"v{v:05}\"\npreset = \"{preset}\"\n\n[[vehicle.days]]\nsynth = \"{}\"\ndays = {d}\nseed = {seed}\n",
            class.as_str()
        );
    }
    t
}

/// Keeps per-design sums like the analyses do (and counts them).
struct Keep<'a> {
    designs: &'a dyn DesignSet,
    open: BTreeMap<usize, Vec<Sums>>,
    done: u64,
}

impl Consumer for Keep<'_> {
    fn take(&mut self, at: Position, _: &[Design], outcomes: &[Outcome]) -> Result<(), FleetError> {
        let n = self.designs.count(at.vehicle) as usize;
        let sums = self
            .open
            .entry(at.vehicle)
            .or_insert_with(|| vec![Sums::default(); n]);
        for (s, o) in sums[at.design as usize..].iter_mut().zip(outcomes) {
            s.add(o);
        }
        Ok(())
    }

    fn vehicle_done(&mut self, v: usize) -> Result<(), FleetError> {
        if let Some(s) = self.open.remove(&v) {
            self.done += s.iter().filter(|s| s.days > 0).count() as u64;
        }
        Ok(())
    }
}

/// Checks the sizes; errors name the flag.
pub fn check(c: &BenchConfig) -> Result<(), InputError> {
    let bad = |flag: &str, what: String| Err(InputError::value(flag, what));
    if !(1..=100_000).contains(&c.vehicles) {
        return bad(
            "--vehicles",
            format!("expected 1 to 100000, found {}", c.vehicles),
        );
    }
    if !(1..=10_000).contains(&c.days) {
        return bad("--days", format!("expected 1 to 10000, found {}", c.days));
    }
    if !(1..=10_000_000).contains(&c.designs) {
        return bad(
            "--designs",
            format!("expected 1 to 10000000, found {}", c.designs),
        );
    }
    Ok(())
}

/// Builds the synthetic fleet and times it on `evaluator`.
pub fn run(
    c: &BenchConfig,
    evaluator: &mut dyn Evaluator,
    progress: &mut dyn Progress,
) -> Result<BenchResult, FleetError> {
    check(c)?;
    let fleet = Fleet::parse(
        "bench.toml",
        &manifest_text(c.vehicles, c.days, c.seed),
        std::path::Path::new("."),
    )?;
    let t = Instant::now();
    let survey = survey::survey(&fleet, progress)?;
    let survey_seconds = t.elapsed().as_secs_f64();
    let cat = super::cases::catalogue();
    let designs = Listed(random_designs(cat, 1100.0, c.designs, 12, c.seed ^ 0xBE7C));
    let layout = Layout::new(&fleet, &survey, &designs);
    progress.stage(
        &format!(
            "evaluating {} design-days ({} vehicles × {} days × {} designs)",
            layout.total, c.vehicles, survey.days, c.designs
        ),
        Some(layout.total),
    );
    let mut keep = Keep {
        designs: &designs,
        open: BTreeMap::new(),
        done: 0,
    };
    let engine = engine::run(
        &fleet,
        &designs,
        &layout,
        0..layout.total,
        evaluator,
        &c.engine,
        &mut keep,
        progress,
    )?;
    Ok(BenchResult {
        vehicles: c.vehicles,
        days: survey.days,
        designs: c.designs,
        steps: survey.steps,
        survey_seconds,
        engine,
        accumulated: keep.done,
    })
}
