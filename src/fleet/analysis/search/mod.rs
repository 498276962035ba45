//! The certified search (`fleet run --search certified`): the per-vehicle optima, their
//! capex–saving frontiers (the knapsack's options, hence the retrofit order) and the
//! fleet-standard pack that evaluating every design on every day would find, without
//! evaluating every design, and the proof ([`Certificate`]). docs/model.md, "Bounds for the
//! certified fleet search", states what it rests on.
//!
//! Everything below holds for the objective the study ranks by: J, or −NPV (`--objective
//! npv`), with "saving" the objective's value ([`super::vehicle::reference`]).
//!
//! 1. **Floors** ([`bound`]): per vehicle, generator option and (bank, count) unit, a floor
//!    under the mean cost (J, or −NPV) of every share-feasible design of the unit (the fuel
//!    floor and the day's energy balance), and its capex; no design is simulated.
//! 2. **Coarse rounds:** the coarse threshold lattice (every [`COARSE`]-th SOC_low and
//!    SOC_high) of the units the bounds keep, in [`ROUNDS`]: each vehicle's lowest-floor
//!    unit first, then the next two, four, eight and sixteen, then every unit still kept. A unit is ruled out for
//!    the optimum when its J floor is above the vehicle's best feasible J found, and for the
//!    frontier when its saving ceiling is ≤ 0 or ≤ the saving of an evaluated candidate with
//!    a smaller capex than any of the unit's (so none of its designs saves more than every
//!    cheaper design); as designs are evaluated, the best J falls and the cheaper savings
//!    rise, so a unit once ruled out stays out.
//! 3. **Fine rounds:** every remaining design of the units still kept, in the same rounds.
//! 4. **Standard rounds:** a pack's fleet-saving ceiling adds, in vehicle order, the exact
//!    saving where it is evaluated and the unit's saving ceiling where not; the packs whose
//!    ceiling reaches the best fully evaluated pack's saving are evaluated on the vehicles
//!    they lack, highest ceiling first ([`STANDARD_FIRST`], four times more each round), until
//!    none is left. The standard's own unit is then completed on every vehicle (its threshold
//!    landscape).
//!
//! The results are then judged by the same code as the exhaustive pass
//! ([`super::acc::Finalise`]) over the evaluated designs, in the same order, so ties break the
//! same way; every design left out is strictly worse for what it was left out of. Which
//! designs the rounds evaluate first changes only the work, never the result.

pub mod bound;
pub mod subset;

use super::acc::Finalise;
use super::standard::StandardSums;
use super::vehicle::{Sums, VehicleResult, reference};
use crate::fleet::designs::{DesignSet, FleetDesigns};
use crate::fleet::engine::{Consumer, EngineStats, Layout};
use crate::fleet::survey::Survey;
use crate::fleet::{Fleet, FleetError};
use crate::optim::{Objective, Score};
use crate::progress::Progress;
use bound::{Unit, VehicleBounds, saving_ceiling};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use subset::{Collector, Evaluated, Subset};

/// How `fleet run` searches the grid.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Search {
    /// Bounds, a coarse lattice and refinement where the bounds cannot rule a design out.
    #[default]
    Certified,
    /// Every design of the grid on every day.
    Exhaustive,
}

impl Search {
    pub fn as_str(&self) -> &'static str {
        match self {
            Search::Certified => "certified",
            Search::Exhaustive => "exhaustive",
        }
    }
}

/// What the search proves about its result.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Certificate {
    pub search: Search,
    /// The optima, frontiers and standard pack are those of the exhaustive search.
    pub exact: bool,
    /// Why, in words.
    pub statement: String,
    /// (vehicle, design) pairs evaluated, each with every generator option on every day.
    pub designs_evaluated: u64,
    /// (vehicle, design) pairs in the vehicles' grids.
    pub designs_total: u64,
    /// Passes over the days that evaluated designs.
    pub passes: u32,
}

impl Certificate {
    /// The exhaustive search's certificate.
    pub fn exhaustive(designs_total: u64) -> Certificate {
        Certificate {
            search: Search::Exhaustive,
            exact: true,
            statement:
                "exact: every design of the grid was evaluated on every day of every vehicle".into(),
            designs_evaluated: designs_total,
            designs_total,
            passes: 1,
        }
    }
}

/// Every-th SOC_low and SOC_high of the coarse lattice.
pub const COARSE: i64 = 4;

/// Units per vehicle evaluated in each round of the lattice and of the refinement, lowest
/// J floor first (the last round takes every unit still kept): the early rounds' incumbents
/// let the bounds rule out more units before they are evaluated at all.
pub const ROUNDS: [usize; 6] = [1, 2, 4, 8, 16, usize::MAX];

/// Packs evaluated on every vehicle in the first round of the standard's search (4× more
/// each round after), highest fleet-saving ceiling first.
pub const STANDARD_FIRST: usize = 4;

/// Evaluates a design set over the fleet's days, giving the outcomes to a consumer.
pub type Pass<'p> = dyn FnMut(
        &dyn DesignSet,
        &Layout,
        &mut dyn Consumer,
        &mut dyn Progress,
    ) -> Result<EngineStats, FleetError>
    + 'p;

/// What the certified search found.
pub struct Found {
    pub vehicles: Vec<VehicleResult>,
    pub standard: StandardSums,
    /// Per (bank, count) unit in grid order: a ceiling on the fleet's best saving with a pack
    /// of that unit where the search did not need it exactly (None: exact).
    pub count_ceilings: Vec<Option<f64>>,
    pub certificate: Certificate,
    pub stats: EngineStats,
}

/// The pack's best generator option: feasible first, then the lowest mean cost, the first
/// among equals (the rule of [`Finalise::vehicle`]).
fn pack_best(sums: &[Sums], days: u64, share: f64, o: Objective) -> (usize, Score) {
    let mut pack: Option<(usize, Score)> = None;
    for (g, s) in sums.iter().enumerate() {
        let sc = s.score(days, share, o);
        if pack.is_none_or(|(_, b)| sc.better_than(&b)) {
            pack = Some((g, sc));
        }
    }
    pack.expect("a vehicle has at least one generator option")
}

struct Run<'r, 'p> {
    fleet: &'r Fleet,
    survey: &'r Survey,
    designs: &'r FleetDesigns,
    objective: Objective,
    options: Vec<usize>,
    evaluated: Evaluated,
    stats: EngineStats,
    passes: u32,
    pass: &'r mut Pass<'p>,
}

impl Run<'_, '_> {
    /// Evaluates `local` (per vehicle, local numbers not yet evaluated, rising).
    fn evaluate(
        &mut self,
        local: Vec<Vec<u64>>,
        what: &str,
        progress: &mut dyn Progress,
    ) -> Result<(), FleetError> {
        let sub = Subset {
            fleet: self.designs,
            local,
        };
        if sub.is_empty() {
            return Ok(());
        }
        let layout = Layout::new(self.fleet, self.survey, &sub);
        progress.stage(
            &format!("{what}: {} design-days", layout.total),
            Some(layout.total),
        );
        let mut c = Collector {
            subset: &sub,
            options: self.options.clone(),
            evaluated: &mut self.evaluated,
        };
        let s = (self.pass)(&sub, &layout, &mut c, progress)?;
        self.stats.pairs += s.pairs;
        self.stats.design_steps += s.design_steps;
        self.stats.calls += s.calls;
        self.stats.cases += s.cases;
        self.stats.seconds += s.seconds;
        self.stats.eval_seconds += s.eval_seconds;
        self.passes += 1;
        Ok(())
    }

    /// Local numbers of unit `u` on vehicle `v`, if it has the unit.
    fn unit_local(&self, v: usize, u: &Unit) -> Option<std::ops::Range<u64>> {
        self.designs.local_of(v, u.first).map(|s| s..s + u.pairs)
    }

    /// Per vehicle, the designs of `want(v, u)` units not yet evaluated.
    fn missing(&self, units: &[Unit], want: &dyn Fn(usize, usize) -> bool) -> Vec<Vec<u64>> {
        (0..self.fleet.vehicles.len())
            .map(|v| {
                let mut out = Vec::new();
                if self.survey.vehicles[v].days == 0 {
                    return out;
                }
                for (k, u) in units.iter().enumerate() {
                    if let Some(r) = self.unit_local(v, u)
                        && want(v, k)
                    {
                        out.extend(r.filter(|j| !self.evaluated[v].contains_key(j)));
                    }
                }
                out
            })
            .collect()
    }

    /// Per vehicle and unit: whether the bounds keep the unit, given the designs evaluated
    /// so far: its cost floor is not above the vehicle's best feasible cost, or its value
    /// ceiling is above 0 and above the saving of every evaluated candidate with a smaller
    /// capex (docs/model.md, "Bounds for the certified fleet search").
    fn wanted(&self, units: &[Unit], b: &[VehicleBounds], share: f64) -> Vec<Vec<bool>> {
        let mut wanted = vec![vec![false; units.len()]; self.fleet.vehicles.len()];
        for (v, want) in wanted.iter_mut().enumerate() {
            let s = &self.survey.vehicles[v];
            if s.days == 0 {
                continue;
            }
            let o = self.objective;
            let conv = reference(o, s.conventional_cost_money());
            let mut best = f64::INFINITY;
            let mut cands: Vec<(f64, f64)> = Vec::new();
            for sums in self.evaluated[v].values() {
                for x in sums {
                    let sc = x.score(s.days, share, o);
                    if sc.feasible {
                        best = best.min(sc.cost);
                    }
                }
                let (gb, sc) = pack_best(sums, s.days, share, o);
                if sc.feasible && conv - sc.cost > 0.0 {
                    cands.push((sums[gb].initial_money, conv - sums[gb].cost(o)));
                }
            }
            cands.sort_by(|a, b| a.0.total_cmp(&b.0));
            let mut prefix = Vec::with_capacity(cands.len());
            let mut top = f64::NEG_INFINITY;
            for c in &cands {
                top = top.max(c.1);
                prefix.push(top);
            }
            // The most any evaluated candidate cheaper than `capex` saves.
            let cheaper = |capex: f64| {
                let k = cands.partition_point(|c| c.0 < capex);
                if k == 0 {
                    f64::NEG_INFINITY
                } else {
                    prefix[k - 1]
                }
            };
            for (k, w) in want.iter_mut().enumerate() {
                let floor = b[v].min_floor(k);
                if !floor.is_finite() {
                    continue;
                }
                let top = saving_ceiling(conv, floor);
                let for_best = floor <= best;
                let for_frontier = top > 0.0 && top > cheaper(b[v].min_capex(k));
                *w = for_best || for_frontier;
            }
        }
        wanted
    }

    /// Per pack: the fleet saving over the vehicles it is evaluated on (what
    /// [`StandardSums`] adds), its ceiling, and whether it is evaluated on every vehicle.
    fn standard_ceilings(
        &self,
        units: &[Unit],
        b: &[VehicleBounds],
        share: f64,
    ) -> (Vec<f64>, Vec<f64>, Vec<bool>) {
        let n = self.designs.grid.total as usize;
        let mut exact = vec![0.0; n];
        let mut ceiling = vec![0.0; n];
        let mut complete = vec![true; n];
        for (v, fv) in self.fleet.vehicles.iter().enumerate() {
            let s = &self.survey.vehicles[v];
            if s.days == 0 {
                continue;
            }
            let w = fv.weight;
            let conv = reference(self.objective, s.conventional_cost_money());
            for (k, u) in units.iter().enumerate() {
                let Some(r) = self.unit_local(v, u) else {
                    continue;
                };
                let top = saving_ceiling(conv, b[v].min_floor(k));
                for (p, j) in (u.first..u.first + u.pairs).zip(r) {
                    let p = p as usize;
                    match self.evaluated[v].get(&j) {
                        Some(sums) => {
                            let (_, sc) = pack_best(sums, s.days, share, self.objective);
                            let saving = conv - sc.cost;
                            if sc.feasible && saving > 0.0 {
                                exact[p] += w * saving;
                                ceiling[p] += w * saving;
                            }
                        }
                        None => {
                            complete[p] = false;
                            if top > 0.0 {
                                ceiling[p] += w * top;
                            }
                        }
                    }
                }
            }
        }
        (exact, ceiling, complete)
    }
}

/// Runs the certified search (see the module documentation).
// long: the certified search's numbered steps (module docs) in order, over shared bounds and the
// best so far.
pub fn certified(
    fleet: &Fleet,
    survey: &Survey,
    designs: &FleetDesigns,
    ctx: &Finalise,
    pass: &mut Pass,
    progress: &mut dyn Progress,
) -> Result<Found, FleetError> {
    let units = bound::units(designs);
    let o = ctx.objective;
    let b = bound::bounds(fleet, designs, survey, &units, ctx.share, o, progress)?;
    let share = ctx.share;
    let mut run = Run {
        fleet,
        survey,
        designs,
        objective: o,
        options: fleet.vehicles.iter().map(|v| v.generators.len()).collect(),
        evaluated: vec![BTreeMap::new(); fleet.vehicles.len()],
        stats: EngineStats::default(),
        passes: 0,
        pass,
    };
    // 2. The coarse lattice, the same offsets in every unit of a bank's block.
    let g = &designs.grid;
    let on_lattice: Vec<Vec<bool>> = units
        .iter()
        .map(|u| {
            (u.first..u.first + u.pairs)
                .map(|i| {
                    let (bi, _, kl, kh) = g.locate(i);
                    let blk = &g.blocks[bi];
                    (kl - blk.k_low_min) % COARSE == 0 && (blk.k_high_max - kh) % COARSE == 0
                })
                .collect()
        })
        .collect();
    // 2–3. The lattice, then every design, of the units the bounds keep, in rounds.
    let all: Vec<Vec<bool>> = units.iter().map(|u| vec![true; u.pairs as usize]).collect();
    for (scope, what) in [
        (&on_lattice, "the coarse threshold lattice"),
        (&all, "every threshold pair of the units the bounds keep"),
    ] {
        for (round, quota) in ROUNDS.iter().enumerate() {
            let wanted = run.wanted(&units, &b, share);
            let local: Vec<Vec<u64>> = (0..fleet.vehicles.len())
                .map(|v| {
                    // The kept units with designs of the scope to evaluate, lowest floor first.
                    let mut open: Vec<(f64, usize)> = (0..units.len())
                        .filter(|&k| wanted[v][k])
                        .filter(|&k| {
                            run.unit_local(v, &units[k]).is_some_and(|r| {
                                r.zip(&scope[k])
                                    .any(|(j, on)| *on && !run.evaluated[v].contains_key(&j))
                            })
                        })
                        .map(|k| (b[v].min_floor(k), k))
                        .collect();
                    open.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
                    let mut take: Vec<usize> = open.iter().take(*quota).map(|x| x.1).collect();
                    take.sort_unstable();
                    let mut out = Vec::new();
                    for k in take {
                        let r = run
                            .unit_local(v, &units[k])
                            .expect("the unit is the vehicle's");
                        out.extend(
                            r.zip(&scope[k])
                                .filter(|(j, on)| **on && !run.evaluated[v].contains_key(j))
                                .map(|(j, _)| j),
                        );
                    }
                    out
                })
                .collect();
            if local.iter().all(|l| l.is_empty()) {
                break;
            }
            let what = if round + 1 < ROUNDS.len() {
                format!("{what} (round {}, lowest floors first)", round + 1)
            } else {
                what.to_string()
            };
            run.evaluate(local, &what, progress)?;
        }
    }

    // 4. Packs whose fleet-saving ceiling reaches the best evaluated pack's saving.
    let mut standard_round = 0u32;
    loop {
        let (exact, ceiling, complete) = run.standard_ceilings(&units, &b, share);
        let best = (0..exact.len())
            .filter(|&p| complete[p])
            .map(|p| exact[p])
            .fold(0.0, f64::max);
        let mut open: Vec<usize> = (0..exact.len())
            .filter(|&p| !complete[p] && ceiling[p] > 0.0 && ceiling[p] >= best)
            .collect();
        if open.is_empty() {
            break;
        }
        // The highest ceilings first, more packs each round: an early good pack lets the
        // ceilings rule the rest out.
        open.sort_by(|&x, &y| ceiling[y].total_cmp(&ceiling[x]).then(x.cmp(&y)));
        let mut need = vec![false; exact.len()];
        for &p in open
            .iter()
            .take(STANDARD_FIRST << (2 * standard_round.min(16)))
        {
            need[p] = true;
        }
        standard_round += 1;
        let local: Vec<Vec<u64>> = (0..fleet.vehicles.len())
            .map(|v| {
                if survey.vehicles[v].days == 0 {
                    return Vec::new();
                }
                let mut out = Vec::new();
                for u in &units {
                    if let Some(r) = run.unit_local(v, u) {
                        for (p, j) in (u.first..u.first + u.pairs).zip(r) {
                            if need[p as usize] && !run.evaluated[v].contains_key(&j) {
                                out.push(j);
                            }
                        }
                    }
                }
                out
            })
            .collect();
        run.evaluate(
            local,
            "packs that could still be the fleet standard",
            progress,
        )?;
    }
    let judge = |run: &Run| {
        let mut standard = StandardSums::new(designs.grid.total);
        let vehicles: Vec<VehicleResult> = (0..fleet.vehicles.len())
            .map(|v| {
                let ev = &run.evaluated[v];
                let complete = survey.vehicles[v].days > 0;
                let mut packs = ev.keys().copied().filter(|_| complete);
                ctx.vehicle(v, &mut packs, &|g, j| &ev[&j][g], &mut standard)
            })
            .collect();
        (vehicles, standard)
    };
    // The standard's unit on every vehicle, for its threshold landscape.
    let (_, standard) = judge(&run);
    if let Some(p) = standard.best() {
        let k = bound::unit_of(&units, p);
        let local = run.missing(&units, &|_, u| u == k);
        run.evaluate(
            local,
            "the standard pack's thresholds on every vehicle",
            progress,
        )?;
    }
    let (vehicles, standard) = judge(&run);
    let (exact, ceiling, complete) = run.standard_ceilings(&units, &b, share);
    let count_ceilings = units
        .iter()
        .map(|u| {
            let r = u.first as usize..(u.first + u.pairs) as usize;
            let known = r.clone().map(|p| exact[p]).fold(0.0, f64::max);
            let open = r
                .filter(|&p| !complete[p])
                .map(|p| ceiling[p])
                .fold(f64::NEG_INFINITY, f64::max);
            (open > known).then_some(open)
        })
        .collect();
    let designs_evaluated: u64 = run.evaluated.iter().map(|e| e.len() as u64).sum();
    let designs_total: u64 = (0..fleet.vehicles.len()).map(|v| designs.count(v)).sum();
    // What the statement calls the cost and the value (the J statement as it always was).
    let (c, value) = match o {
        Objective::J => ("J", "saving"),
        Objective::Npv => ("−NPV", "NPV"),
    };
    let statement = format!(
        "exact: {designs_evaluated} of {designs_total} (vehicle, design) pairs evaluated; every other design is in a (bank, count) unit whose {c} floor (its initial cost plus, on each day, the cheaper of two usage points of the day's energy balance for a feasible day: the fuel of an engine that is off at every stop past the shutdown delay, plus the fuel or plug-in energy that must make up the service load the regen ceiling cannot, at the unit's mass and pack) is above the vehicle's best feasible {c}, and whose {value} ceiling is at most 0 or at most the {value} of an evaluated design with a lower capex; and every pack not evaluated on every vehicle has a fleet-{value} ceiling below the standard pack's {value}"
    );
    Ok(Found {
        vehicles,
        standard,
        count_ceilings,
        certificate: Certificate {
            search: Search::Certified,
            exact: true,
            statement,
            designs_evaluated,
            designs_total,
            passes: run.passes,
        },
        stats: run.stats,
    })
}
