//! Which idle shutdown delay to set on each vehicle of a fleet (the fleet's twin of
//! `study/delay.rs`; docs/fleet.md, "Which shutdown delay to set"): the controller's minimum
//! stop before it shuts the engine down (`vehicle.control.idle_shutdown_delay_s`) searched
//! together with the battery design.
//!
//! The delay changes every day's step table, so each candidate delay is its own fleet: every
//! vehicle set to it, its optima found by the analyses as configured (the certified search,
//! exact, or the exhaustive one). Each vehicle's own delay is a candidate too (one more pass
//! when some vehicle's own delay is not in the list). Each vehicle takes the delay whose
//! optimum ranks first (feasible first, then the lower cost; on a tie the shorter delay); a
//! vehicle with no feasible design at any delay keeps its own. "Cost" is the objective's (`--objective`: J, or −NPV). The caller then runs the
//! analyses once more on the fleet [`choose`] returns, every vehicle at its chosen delay, so
//! that the standard pack, the totals and the budget plan hold for the delays it says to set.
//!
//! Main types: [`FleetDelays`], [`VehicleDelays`]; the stage is [`choose`].

use super::vehicle::DesignSummary;
use super::{AnalysisConfig, Source, run};
use crate::fleet::survey::survey;
use crate::fleet::{Fleet, FleetError};
use crate::optim::Score;
use crate::progress::Progress;
use serde::Serialize;
use std::time::Instant;

/// A vehicle's optimum at one delay.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DelayOptimum {
    #[serde(rename = "idle_shutdown_delay_s")]
    pub delay_s: f64,
    /// The optimum at this delay (none: no design in the grid).
    pub best: Option<DesignSummary>,
}

/// One vehicle entry's delays.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VehicleDelays {
    pub id: String,
    /// Its own delay (the manifest's vehicle), s.
    pub own_delay_s: f64,
    /// The delay to set, s.
    pub chosen_delay_s: f64,
    /// Every candidate in rising order, its own among them.
    pub rows: Vec<DelayOptimum>,
}

impl VehicleDelays {
    /// The row of the chosen delay.
    pub fn chosen(&self) -> Option<&DelayOptimum> {
        self.rows.iter().find(|r| r.delay_s == self.chosen_delay_s)
    }

    /// The row of its own delay.
    pub fn own(&self) -> Option<&DelayOptimum> {
        self.rows.iter().find(|r| r.delay_s == self.own_delay_s)
    }
}

/// What the delay search found.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FleetDelays {
    /// The candidate delays given, s (each vehicle's own is added to its rows).
    pub delays_s: Vec<f64>,
    pub vehicles: Vec<VehicleDelays>,
    /// Design-days the delay passes evaluated (besides the final run's).
    pub design_days: u64,
    pub seconds: f64,
}

/// The fleet with every vehicle's delay set to `delay_s`.
fn at_delay(fleet: &Fleet, delay_s: f64) -> Fleet {
    let mut f = fleet.clone();
    for v in &mut f.vehicles {
        v.vehicle.control.idle_shutdown_delay_s = delay_s;
    }
    f
}

/// The optimum's ranking score under the study's objective (J or −NPV).
fn score(b: &Option<DesignSummary>) -> Option<Score> {
    b.as_ref().map(DesignSummary::score)
}

/// Searches `delays_s` (checked by the caller, e.g. [`crate::study::delay::check`]) with the
/// designs; returns the fleet with every vehicle at its chosen delay, and what was found.
pub fn choose(
    fleet: &Fleet,
    delays_s: &[f64],
    cfg: &AnalysisConfig,
    source: &mut dyn Source,
    progress: &mut dyn Progress,
) -> Result<(Fleet, FleetDelays), FleetError> {
    let started = Instant::now();
    let own: Vec<f64> = fleet
        .vehicles
        .iter()
        .map(|v| v.vehicle.control.idle_shutdown_delay_s)
        .collect();
    let mut rows: Vec<Vec<DelayOptimum>> = vec![Vec::new(); fleet.vehicles.len()];
    let mut design_days = 0;
    let mut passes: Vec<(Option<f64>, Fleet)> = delays_s
        .iter()
        .map(|&d| (Some(d), at_delay(fleet, d)))
        .collect();
    if own.iter().any(|o| !delays_s.contains(o)) {
        passes.push((None, fleet.clone()));
    }
    for (delay, f) in &passes {
        progress.note(&match delay {
            Some(d) => format!("every vehicle at a shutdown delay of {d} s"),
            None => "every vehicle at its own shutdown delay".to_string(),
        });
        let s = survey(f, progress)?;
        let study = run(f, &s, cfg, source, progress)?;
        design_days += study.stats.pairs;
        for (v, r) in study.vehicles.iter().enumerate() {
            let d = delay.unwrap_or(own[v]);
            if delay.is_none() && delays_s.contains(&d) {
                continue;
            }
            rows[v].push(DelayOptimum {
                delay_s: d,
                best: r.optimum().cloned(),
            });
        }
    }
    let mut chosen = fleet.clone();
    let mut vehicles = Vec::with_capacity(rows.len());
    for (v, mut r) in rows.into_iter().enumerate() {
        r.sort_by(|a, b| a.delay_s.total_cmp(&b.delay_s));
        // Rising delays: a later row must rank strictly better to win the tie.
        let mut pick: Option<(f64, Score)> = None;
        for row in &r {
            if let Some(sc) = score(&row.best).filter(|s| s.feasible)
                && pick.is_none_or(|(_, p)| sc.better_than(&p))
            {
                pick = Some((row.delay_s, sc));
            }
        }
        let chosen_delay_s = pick.map_or(own[v], |(d, _)| d);
        chosen.vehicles[v].vehicle.control.idle_shutdown_delay_s = chosen_delay_s;
        vehicles.push(VehicleDelays {
            id: fleet.vehicles[v].id.clone(),
            own_delay_s: own[v],
            chosen_delay_s,
            rows: r,
        });
    }
    Ok((
        chosen,
        FleetDelays {
            delays_s: delays_s.to_vec(),
            vehicles,
            design_days,
            seconds: started.elapsed().as_secs_f64(),
        },
    ))
}
