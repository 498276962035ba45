//! The fleet's bulk evaluation: every (vehicle, day, generator option, design) through one
//! [`Evaluator`] in large multi-case calls ([`Evaluator::evaluate_multi`]), streamed.
//!
//! The work has a global index ([`Layout`]): vehicles in manifest order, then each vehicle's
//! days, then its generator options, then its designs:
//! `index = offset(v) + (d·G_v + g)·D_v + j`. [`run`] evaluates any range of it: days stream from the manifest
//! ([`Fleet::days`]), [`EngineConfig::days_per_call`] of them are prepared and turned into
//! cases at a time (one per generator option, in parallel), and the (case, design) pairs in
//! index order are cut into calls of at most [`EngineConfig::pairs_per_call`]. Each call's
//! outcomes go to a [`Consumer`] in index order, one contiguous piece per case, and the
//! consumer hears when a vehicle is complete. Only the current batch's cases and one call's
//! evaluations are in memory, whatever the number of days.

use super::cases::{self, PreparedDay};
use super::designs::DesignSet;
use super::survey::Survey;
use super::{Fleet, FleetError};
use crate::design::Design;
use crate::eval::{Evaluator, Pair};
use crate::progress::Progress;
use crate::sim::{Case, Evaluation};
use rayon::prelude::*;
use serde::Serialize;
use std::ops::Range;
use std::time::Instant;

/// What the analyses need of one evaluation (and what a fleet sweep row holds).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Outcome {
    /// J without the infeasibility penalty: fuel + plug-in + initial (+ replacements, and the
    /// optional restart wear, payload, degradation and carbon terms), money.
    pub cost_money: f64,
    /// J as the optimisers see it (with the penalty when infeasible), $.
    pub objective_money: f64,
    pub feasible: bool,
    /// [`crate::sim::flag`] bits.
    pub flags: u32,
    pub fuel_l_per_day: f64,
    pub conventional_fuel_l_per_day: f64,
    pub plug_in_kwh_per_day: f64,
    pub initial_cost_money: f64,
    /// Battery replacements priced into J (0 unless `economics.battery_replacement`), $.
    pub replacement_cost_money: f64,
    /// NPV at `economics.discount_rate` (docs/model.md §11 (time value)), money.
    pub npv_money: f64,
    /// The restarts' starter and battery wear over the horizon, money.
    pub restart_wear_money: f64,
    /// The payload the added mass takes away over the horizon, money.
    pub payload_money: f64,
    /// The battery cost the degradation factor α adds (eq. 6-1), money.
    pub degradation_money: f64,
    /// The RAPS van's carbon cost (tailpipe + grid) − the conventional van's, money.
    pub net_carbon_money: f64,
}

impl Outcome {
    pub fn of(e: &Evaluation) -> Outcome {
        let c = &e.costs;
        Outcome {
            // J without the penalty (econ::Costs::cost): a feasible design's cost is its J.
            cost_money: c.cost(),
            objective_money: c.objective,
            feasible: e.feasible,
            flags: e.flags,
            fuel_l_per_day: e.fuel_l_per_day,
            conventional_fuel_l_per_day: e.conventional_fuel_l_per_day,
            plug_in_kwh_per_day: e.plug_in_kwh,
            initial_cost_money: c.initial,
            replacement_cost_money: c.replacement,
            npv_money: c.npv,
            restart_wear_money: c.restart_wear,
            payload_money: c.payload,
            degradation_money: c.degradation,
            net_carbon_money: c.carbon - c.conventional_carbon,
        }
    }
}

/// Where a piece of outcomes belongs: vehicle, day, generator option (position in the
/// vehicle's options) and the local number of its first design.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Position {
    pub vehicle: usize,
    pub day: usize,
    pub option: usize,
    pub design: u64,
    /// Global index of the first outcome.
    pub index: u64,
}

/// Receives outcomes in index order.
pub trait Consumer {
    /// Outcomes of designs `at.design ..` (given in `designs`, with their generator) of one
    /// case.
    fn take(
        &mut self,
        at: Position,
        designs: &[Design],
        outcomes: &[Outcome],
    ) -> Result<(), FleetError>;
    /// Every outcome of vehicle `v` in the range has been given (called for every vehicle, in
    /// order, including those with none).
    fn vehicle_done(&mut self, _v: usize) -> Result<(), FleetError> {
        Ok(())
    }
    /// An evaluator call's outcomes have all been given (a sink may write them out now).
    fn flush(&mut self) -> Result<(), FleetError> {
        Ok(())
    }
}

/// One vehicle's block of the global index.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Block {
    pub offset: u64,
    pub days: u64,
    pub options: u64,
    pub designs: u64,
}

impl Block {
    pub fn len(&self) -> u64 {
        self.days * self.options * self.designs
    }
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    pub fn end(&self) -> u64 {
        self.offset + self.len()
    }
}

/// The global index of a fleet's work (see the module documentation).
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Layout {
    pub vehicles: Vec<Block>,
    pub total: u64,
}

impl Layout {
    pub fn new(fleet: &Fleet, survey: &Survey, designs: &dyn DesignSet) -> Layout {
        let mut at = 0u64;
        let vehicles = fleet
            .vehicles
            .iter()
            .enumerate()
            .map(|(v, fv)| {
                let b = Block {
                    offset: at,
                    days: survey.vehicles[v].days,
                    options: fv.generators.len() as u64,
                    designs: designs.count(v),
                };
                at = at.saturating_add(b.len());
                b
            })
            .collect();
        Layout {
            vehicles,
            total: at,
        }
    }

    /// Global index range of (vehicle `v`, day `d`, every option and design).
    pub fn day_range(&self, v: usize, d: u64) -> Range<u64> {
        let b = &self.vehicles[v];
        let per_day = b.options * b.designs;
        b.offset + d * per_day..b.offset + (d + 1) * per_day
    }

    /// `(vehicle, day, option, design)` of global index `i` (< total).
    pub fn locate(&self, i: u64) -> (usize, u64, u64, u64) {
        let v = self.vehicles.partition_point(|b| b.end() <= i);
        let b = &self.vehicles[v.min(self.vehicles.len() - 1)];
        let local = i - b.offset;
        let per_day = b.options * b.designs;
        (
            v,
            local / per_day,
            (local % per_day) / b.designs,
            local % b.designs,
        )
    }
}

/// How the work is cut into evaluator calls.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct EngineConfig {
    /// Days prepared and turned into cases at a time (their cases are in memory together).
    pub days_per_call: usize,
    /// Most (case, design) pairs per evaluator call.
    pub pairs_per_call: usize,
}

impl Default for EngineConfig {
    fn default() -> Self {
        EngineConfig {
            days_per_call: 16,
            pairs_per_call: 65_536,
        }
    }
}

/// What a run did.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct EngineStats {
    /// (case, design) pairs evaluated: design-days.
    pub pairs: u64,
    /// Σ pairs × steps of their day: design-steps.
    pub design_steps: u64,
    pub calls: u64,
    pub cases: u64,
    pub seconds: f64,
    /// Seconds inside the evaluator.
    pub eval_seconds: f64,
}

/// One case of a batch and the part of its designs in the range.
struct Piece {
    case: usize,
    vehicle: usize,
    day: usize,
    option: usize,
    designs: Range<u64>,
    first_index: u64,
}

/// Evaluates global indices `range` of `layout` (see the module documentation).
#[allow(clippy::too_many_arguments)]
pub fn run(
    fleet: &Fleet,
    designs: &dyn DesignSet,
    layout: &Layout,
    range: Range<u64>,
    evaluator: &mut dyn Evaluator,
    cfg: &EngineConfig,
    consumer: &mut dyn Consumer,
    progress: &mut dyn Progress,
) -> Result<EngineStats, FleetError> {
    let started = Instant::now();
    let mut stats = EngineStats::default();
    let range = range.start..range.end.min(layout.total);
    let mut done = 0usize;
    let mut finish_upto = |upto: u64, c: &mut dyn Consumer| -> Result<(), FleetError> {
        while done < layout.vehicles.len() && layout.vehicles[done].end() <= upto {
            c.vehicle_done(done)?;
            done += 1;
        }
        Ok(())
    };
    let mut batch: Vec<PreparedDay> = Vec::new();
    let mut days = fleet.days();
    loop {
        let next = match days.next() {
            Some(d) => Some(d?),
            None => None,
        };
        let end = next.is_none();
        if let Some(d) = next {
            let r = layout.day_range(d.vehicle, d.index as u64);
            if r.end <= range.start || r.is_empty() {
                // Before the range (a resumed or later shard), or nothing to evaluate.
            } else if r.start >= range.end {
                break;
            } else {
                batch.push(cases::prepare(fleet, d));
            }
        }
        if batch.len() >= cfg.days_per_call.max(1) || (end && !batch.is_empty()) {
            let upto = evaluate_batch(
                fleet, designs, layout, &range, &batch, evaluator, cfg, consumer, progress,
                &mut stats,
            )?;
            batch.clear();
            finish_upto(upto, consumer)?;
        }
        if end {
            break;
        }
    }
    if !batch.is_empty() {
        let upto = evaluate_batch(
            fleet, designs, layout, &range, &batch, evaluator, cfg, consumer, progress, &mut stats,
        )?;
        finish_upto(upto, consumer)?;
    }
    finish_upto(u64::MAX, consumer)?;
    stats.seconds = started.elapsed().as_secs_f64();
    Ok(stats)
}

/// Builds the batch's cases and evaluates their pairs within `range`; returns the global
/// index after the batch.
#[allow(clippy::too_many_arguments)]
// long: the batch's cases and their pairs in one index order, which the cut into calls needs.
fn evaluate_batch(
    fleet: &Fleet,
    designs: &dyn DesignSet,
    layout: &Layout,
    range: &Range<u64>,
    batch: &[PreparedDay],
    evaluator: &mut dyn Evaluator,
    cfg: &EngineConfig,
    consumer: &mut dyn Consumer,
    progress: &mut dyn Progress,
    stats: &mut EngineStats,
) -> Result<u64, FleetError> {
    let mut jobs = Vec::new();
    let mut pieces = Vec::new();
    for d in batch {
        let v = d.info.vehicle;
        let b = layout.vehicles[v];
        for g in 0..b.options {
            let first = layout.day_range(v, d.info.index as u64).start + g * b.designs;
            let lo = range.start.max(first);
            let hi = range.end.min(first + b.designs);
            if lo >= hi {
                continue;
            }
            pieces.push(Piece {
                case: jobs.len(),
                vehicle: v,
                day: d.info.index,
                option: g as usize,
                designs: lo - first..hi - first,
                first_index: lo,
            });
            jobs.push((d, g as usize));
        }
    }
    let cases: Vec<Case> = jobs
        .par_iter()
        .map(|(d, g)| cases::case(fleet, d, *g))
        .collect::<Result<_, _>>()?;
    stats.cases += cases.len() as u64;
    let refs: Vec<&Case> = cases.iter().collect();
    let mut upto = range.start;
    // Pairs in index order, cut into calls.
    let mut queue: Vec<(usize, Range<u64>)> = Vec::new();
    let mut queued = 0usize;
    let flush = |queue: &mut Vec<(usize, Range<u64>)>,
                 stats: &mut EngineStats,
                 evaluator: &mut dyn Evaluator,
                 consumer: &mut dyn Consumer,
                 progress: &mut dyn Progress|
     -> Result<(), FleetError> {
        if queue.is_empty() {
            return Ok(());
        }
        let mut pairs = Vec::new();
        let mut spans = Vec::new();
        for (p, r) in queue.iter() {
            let piece = &pieces[*p];
            let id = cases[piece.case].generator_id;
            let ds: Vec<Design> = designs
                .designs(piece.vehicle, r.clone())
                .into_iter()
                .map(|mut d| {
                    d.generator = id;
                    d
                })
                .collect();
            spans.push((pairs.len(), ds.len()));
            pairs.extend(ds.into_iter().map(|design| Pair {
                case: piece.case as u32,
                design,
            }));
            stats.design_steps += (r.end - r.start) * cases[piece.case].len() as u64;
        }
        let t = Instant::now();
        let evals = evaluator.evaluate_multi(&refs, &pairs)?;
        stats.eval_seconds += t.elapsed().as_secs_f64();
        stats.calls += 1;
        stats.pairs += pairs.len() as u64;
        let outcomes: Vec<Outcome> = evals.par_iter().map(Outcome::of).collect();
        drop(evals);
        for ((p, r), (at, n)) in queue.iter().zip(spans) {
            let piece = &pieces[*p];
            let ds: Vec<Design> = pairs[at..at + n].iter().map(|q| q.design).collect();
            consumer.take(
                Position {
                    vehicle: piece.vehicle,
                    day: piece.day,
                    option: piece.option,
                    design: r.start,
                    index: piece.first_index + (r.start - piece.designs.start),
                },
                &ds,
                &outcomes[at..at + n],
            )?;
        }
        consumer.flush()?;
        progress.advance(pairs.len() as u64);
        queue.clear();
        Ok(())
    };
    let per_call = cfg.pairs_per_call.max(1);
    for (p, piece) in pieces.iter().enumerate() {
        let mut at = piece.designs.start;
        while at < piece.designs.end {
            let take = ((piece.designs.end - at) as usize).min(per_call - queued);
            queue.push((p, at..at + take as u64));
            queued += take;
            at += take as u64;
            if queued >= per_call {
                flush(&mut queue, stats, evaluator, consumer, progress)?;
                queued = 0;
            }
        }
        upto = piece.first_index + (piece.designs.end - piece.designs.start);
    }
    flush(&mut queue, stats, evaluator, consumer, progress)?;
    if let Some(d) = batch.last() {
        upto = upto.max(
            layout
                .day_range(d.info.vehicle, d.info.index as u64)
                .end
                .min(range.end),
        );
    }
    Ok(upto)
}
