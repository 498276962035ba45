//! The analyses' [`Consumer`]s: [`Accumulator`] keeps the running [`Sums`] of every
//! (generator option, design) of the vehicles whose days are under way, and finalises a
//! vehicle when the engine says it is complete: its optimum, its capex–saving options, and
//! its contribution to each pack's fleet saving ([`StandardSums`]). Then its sums are
//! dropped, so memory holds only the vehicles in flight. [`StandardPass`] collects the
//! second pass (the standard pack alone).

use super::standard::{StandardSums, StandardVehicle};
use super::vehicle::{DesignSummary, Sums, VehicleResult, frontier, reference, summarise};
use crate::design::Design;
use crate::fleet::designs::DesignSet;
use crate::fleet::engine::{Consumer, Outcome, Position};
use crate::fleet::survey::Survey;
use crate::fleet::{Fleet, FleetError};
use crate::optim::Objective;
use std::collections::BTreeMap;

/// Pass one: every design of every vehicle.
pub struct Accumulator<'a> {
    pub fleet: &'a Fleet,
    pub designs: &'a dyn DesignSet,
    pub survey: &'a Survey,
    pub bank_names: &'a [String],
    pub share: f64,
    /// Options per vehicle kept for the knapsack.
    pub options: usize,
    /// What designs are ranked by.
    pub objective: Objective,
    open: BTreeMap<usize, Vec<Sums>>,
    pub vehicles: Vec<Option<VehicleResult>>,
    pub standard: StandardSums,
}

impl<'a> Accumulator<'a> {
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        fleet: &'a Fleet,
        designs: &'a dyn DesignSet,
        survey: &'a Survey,
        bank_names: &'a [String],
        share: f64,
        options: usize,
        objective: Objective,
        grid_designs: u64,
    ) -> Self {
        Accumulator {
            fleet,
            designs,
            survey,
            bank_names,
            share,
            options,
            objective,
            open: BTreeMap::new(),
            vehicles: vec![None; fleet.vehicles.len()],
            standard: StandardSums::new(grid_designs),
        }
    }

    fn sums_of(&mut self, v: usize) -> &mut Vec<Sums> {
        let n = (self.fleet.vehicles[v].generators.len() as u64 * self.designs.count(v)) as usize;
        self.open
            .entry(v)
            .or_insert_with(|| vec![Sums::default(); n])
    }
}

/// The summary of local design `j` of vehicle `v` with option `g` from `sums`, ranked by
/// `objective`.
#[allow(clippy::too_many_arguments)]
pub fn summary(
    objective: Objective,
    fleet: &Fleet,
    designs: &dyn DesignSet,
    survey: &Survey,
    bank_names: &[String],
    share: f64,
    v: usize,
    g: usize,
    j: u64,
    sums: &Sums,
) -> DesignSummary {
    let fv = &fleet.vehicles[v];
    let mut d: Design = designs.designs(v, j..j + 1)[0];
    d.generator = fv.generator_ids[g];
    summarise(
        objective,
        sums,
        &survey.vehicles[v],
        &fleet.economics.for_fuel(fv.fuel),
        share,
        d,
        designs.index_of(v, j),
        &bank_names[d.bank],
        &fv.generators[g].name,
    )
}

/// A vehicle's result with no design yet judged.
pub fn bare_result(fleet: &Fleet, survey: &Survey, v: usize, designs: u64) -> VehicleResult {
    let fv = &fleet.vehicles[v];
    VehicleResult {
        index: v,
        id: fv.id.clone(),
        source: fv.vehicle_source.clone(),
        fuel: fv.fuel.as_str().to_string(),
        service_drive: fv.vehicle.service_drive.describe(fv.service.max_power_w()),
        weight: fv.weight,
        survey: survey.vehicles[v],
        generators: fv.generators.iter().map(|g| g.name.clone()).collect(),
        designs,
        best: None,
        options: Vec::new(),
        refined: None,
    }
}

impl Consumer for Accumulator<'_> {
    fn take(&mut self, at: Position, _: &[Design], outcomes: &[Outcome]) -> Result<(), FleetError> {
        let d = self.designs.count(at.vehicle);
        let base = (at.option as u64 * d + at.design) as usize;
        let sums = self.sums_of(at.vehicle);
        for (s, o) in sums[base..base + outcomes.len()].iter_mut().zip(outcomes) {
            s.add(o);
        }
        Ok(())
    }

    fn vehicle_done(&mut self, v: usize) -> Result<(), FleetError> {
        let sums = self.open.remove(&v).unwrap_or_default();
        let count = self.designs.count(v);
        let options = self.fleet.vehicles[v].generators.len() as u64;
        let complete = sums.len() as u64 == options * count;
        let ctx = Finalise {
            fleet: self.fleet,
            designs: self.designs,
            survey: self.survey,
            bank_names: self.bank_names,
            share: self.share,
            options: self.options,
            objective: self.objective,
        };
        let packs = if complete { 0..count } else { 0..0 };
        let r = ctx.vehicle(
            v,
            &mut packs.into_iter(),
            &|g, j| &sums[(g as u64 * count + j) as usize],
            &mut self.standard,
        );
        self.vehicles[v] = Some(r);
        Ok(())
    }
}

/// What judging a vehicle's designs needs (shared by the exhaustive [`Accumulator`] and the
/// certified search, which has evaluated only some designs).
pub struct Finalise<'a> {
    pub fleet: &'a Fleet,
    pub designs: &'a dyn DesignSet,
    pub survey: &'a Survey,
    pub bank_names: &'a [String],
    pub share: f64,
    /// Options per vehicle kept for the knapsack.
    pub options: usize,
    /// What designs are ranked by.
    pub objective: Objective,
}

impl Finalise<'_> {
    /// Vehicle `v`'s result from the sums of the local designs `packs` (rising), each with
    /// every generator option (`sums(g, j)`): its optimum, its capex–value options, and its
    /// contribution to each pack's fleet value in `standard` (the saving under J, the NPV
    /// under NPV: [`super::vehicle::reference`]).
    pub fn vehicle<'s>(
        &self,
        v: usize,
        packs: &mut dyn Iterator<Item = u64>,
        sums: &dyn Fn(usize, u64) -> &'s Sums,
        standard: &mut StandardSums,
    ) -> VehicleResult {
        let days = self.survey.vehicles[v].days;
        let count = self.designs.count(v);
        let options = self.fleet.vehicles[v].generators.len();
        let w = self.fleet.vehicles[v].weight;
        let o = self.objective;
        let conv = reference(o, self.survey.vehicles[v].conventional_cost_money());
        let mut r = bare_result(self.fleet, self.survey, v, count);
        let mut best: Option<(usize, u64, crate::optim::Score)> = None;
        let mut candidates = Vec::new();
        for j in packs {
            // The pack's best generator option, for the standard design.
            let mut pack: Option<(usize, crate::optim::Score)> = None;
            for g in 0..options {
                let sc = sums(g, j).score(days, self.share, o);
                if pack.is_none_or(|(_, b)| sc.better_than(&b)) {
                    pack = Some((g, sc));
                }
                if best.is_none_or(|(_, _, b)| sc.better_than(&b)) {
                    best = Some((g, j, sc));
                }
            }
            if let Some((g, sc)) = pack {
                standard.add(self.designs.index_of(v, j), w, sc.feasible, conv - sc.cost);
                if sc.feasible && conv - sc.cost > 0.0 {
                    candidates.push((g, j));
                }
            }
        }
        let summary = |g: usize, j: u64| {
            summary(
                o,
                self.fleet,
                self.designs,
                self.survey,
                self.bank_names,
                self.share,
                v,
                g,
                j,
                sums(g, j),
            )
        };
        if let Some((g, j, sc)) = best
            && sc.feasible
        {
            r.best = Some(summary(g, j));
        }
        // The frontier needs capex and value only: summarise the candidates cheaply first.
        let mut front: Vec<(f64, f64, usize, u64)> = candidates
            .iter()
            .map(|&(g, j)| {
                let s = sums(g, j);
                (s.initial_money, conv - s.cost(o), g, j)
            })
            .collect();
        front.sort_by(|a, b| a.0.total_cmp(&b.0).then(b.1.total_cmp(&a.1)));
        let mut kept: Vec<(usize, u64)> = Vec::new();
        let mut top = f64::NEG_INFINITY;
        for (_, saving, g, j) in front {
            if saving > top {
                kept.push((g, j));
                top = saving;
            }
        }
        r.options = frontier(
            kept.iter().map(|&(g, j)| summary(g, j)).collect(),
            self.options,
        );
        r
    }
}

/// Pass two: the standard pack, every generator option, on every vehicle that has it.
pub struct StandardPass<'a> {
    pub fleet: &'a Fleet,
    pub designs: &'a dyn DesignSet,
    pub survey: &'a Survey,
    pub bank_names: &'a [String],
    pub share: f64,
    pub objective: Objective,
    open: BTreeMap<usize, Vec<Sums>>,
    pub vehicles: Vec<StandardVehicle>,
}

impl<'a> StandardPass<'a> {
    pub fn new(
        fleet: &'a Fleet,
        designs: &'a dyn DesignSet,
        survey: &'a Survey,
        bank_names: &'a [String],
        share: f64,
        objective: Objective,
    ) -> Self {
        StandardPass {
            fleet,
            designs,
            survey,
            bank_names,
            share,
            objective,
            open: BTreeMap::new(),
            vehicles: Vec::new(),
        }
    }
}

impl Consumer for StandardPass<'_> {
    fn take(&mut self, at: Position, _: &[Design], outcomes: &[Outcome]) -> Result<(), FleetError> {
        let n = self.fleet.vehicles[at.vehicle].generators.len();
        let sums = self
            .open
            .entry(at.vehicle)
            .or_insert_with(|| vec![Sums::default(); n]);
        for o in outcomes {
            sums[at.option].add(o);
        }
        Ok(())
    }

    fn vehicle_done(&mut self, v: usize) -> Result<(), FleetError> {
        let sums = self.open.remove(&v);
        let days = self.survey.vehicles[v].days;
        let entry = match sums {
            Some(sums) if self.designs.count(v) == 1 => {
                let g = (0..sums.len())
                    .reduce(|a, b| {
                        let (sa, sb) = (
                            sums[a].score(days, self.share, self.objective),
                            sums[b].score(days, self.share, self.objective),
                        );
                        if sb.better_than(&sa) { b } else { a }
                    })
                    .unwrap_or(0);
                let d = summary(
                    self.objective,
                    self.fleet,
                    self.designs,
                    self.survey,
                    self.bank_names,
                    self.share,
                    v,
                    g,
                    0,
                    &sums[g],
                );
                StandardVehicle {
                    available: true,
                    equipped: d.feasible && d.value_money() > 0.0,
                    design: Some(d),
                }
            }
            _ => StandardVehicle {
                available: self.designs.count(v) == 1,
                design: None,
                equipped: false,
            },
        };
        self.vehicles.push(entry);
        Ok(())
    }
}
