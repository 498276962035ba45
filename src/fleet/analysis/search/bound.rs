//! The certified search's bounds, in one place: for every vehicle, generator option and
//! (bank, count) unit of the fleet grid, a floor under the mean cost of the objective (J, or
//! −NPV under `--objective npv`) of every design of that unit that is feasible on the
//! vehicle's stated share of days, and the unit's capex, both known before any design of it
//! is simulated.
//!
//! **The bound.** J = (design-only cost: the initial cost, eq. 4-7) + (running costs: fuel,
//! plug-in electricity, battery replacements, and the optional restart wear, payload,
//! degradation and carbon terms). [`cost_floor`] is the one function that turns a day's
//! usage floor and the design-only cost into a cost floor of the objective; it goes through
//! [`econ::costs`] with the day's own conventional fuel and no replacement, restart, payload
//! or degradation, so it is a floor for any objective that does not fall when fuel, plug-in
//! energy, restarts, replacements or degradation rise: J, and −NPV (each of those enters the
//! NPV's cash flows as an outflow, discounted by `(1 + r)^−t > 0` for any rate r > −1; the
//! conventional fuel is the day's own, the same as in its evaluation). Each day gives two
//! floors at the unit's total mass and pack (bank, count and generator fix both; the
//! thresholds enter neither):
//!
//! - `lo`, any day: [`crate::sim::floor::fuel_floor_l`] and no plug-in energy;
//! - `hi`, a day the design is feasible on: the lower of J at the two usage points of
//!   [`crate::sim::floor::feasible_usage_floors`] (the energy balance; J and −NPV are both
//!   affine in the day's fuel and plug-in energy, so the lower of the two is a floor), less
//!   [`J_MARGIN`] for the rounding of the balance (relative to J; under NPV relative to the
//!   size of the cash flows, [`floor_scale`]), and never below `lo`.
//!
//! A vehicle's mean-cost floor adds `hi` over its days, in day order as the fleet's sums add
//! the days' J or NPV (rounded addition is monotone, and negation is exact), less the largest `hi − lo` of as many days as the
//! feasible share lets a feasible design fail ([`infeasible_days_allowed`]; none at share 1).
//! Designs that are not feasible on the share never need the floor: the optimum, the
//! frontier's candidates and the standard's savings are all share-feasible designs. A value
//! ceiling is then `reference − cost floor` ([`saving_ceiling`]; the reference is the
//! conventional cost under J, 0 under NPV: [`super::super::vehicle::reference`]).

use crate::econ::{self, Costs, Economics};
use crate::fleet::Fleet;
use crate::fleet::FleetError;
use crate::fleet::cases;
use crate::fleet::designs::{DesignSet, FleetDesigns};
use crate::fleet::survey::Survey;
use crate::optim::Objective;
use crate::progress::Progress;
use crate::sim::Case;
use crate::sim::floor::{acceptance_ceiling_w, day_floor, feasible_usage_floors, fuel_floor_l};
use rayon::prelude::*;

/// The cost floor under `objective` (J, or −NPV) of a design whose day burns at least
/// `fuel_l_per_day`, takes at least `plug_in_kwh_per_day` overnight, whose conventional van
/// burns `conventional_fuel_l_per_day` that day (of which `conventional_unit_fuel_l_per_day`
/// in a separate service unit) and whose design-only cost is `initial_money` (see the module
/// documentation), money.
pub fn cost_floor(
    econ: &Economics,
    objective: Objective,
    fuel_l_per_day: f64,
    conventional: (f64, f64),
    plug_in_kwh_per_day: f64,
    initial_money: f64,
) -> f64 {
    objective.plain_cost(&floor_costs(
        econ,
        fuel_l_per_day,
        conventional,
        plug_in_kwh_per_day,
        initial_money,
    ))
}

/// The costs [`cost_floor`] takes its figure from.
fn floor_costs(
    econ: &Economics,
    fuel_l_per_day: f64,
    (conventional_fuel_l_per_day, conventional_unit_fuel_l_per_day): (f64, f64),
    plug_in_kwh_per_day: f64,
    initial_money: f64,
) -> Costs {
    // No replacement pack: the floor leaves out what only adds cost.
    let packs = econ::Packs {
        pack: 0.0,
        life: econ::BatteryLife {
            life_years: f64::INFINITY,
            replacements: 0,
        },
    };
    // No restart, payload or degradation either: each only adds cost (their prices are
    // ≥ 0), so J and −NPV stay above the floor. The conventional fuel (and its separate
    // unit's part) enters the NPV only (its fuel saving), never J.
    let usage = econ::Usage {
        fuel_l_per_day,
        conventional_fuel_l_per_day,
        conventional_unit_fuel_l_per_day,
        plug_in_kwh_per_day,
        ..econ::Usage::default()
    };
    econ::costs(
        econ,
        &usage,
        &econ::Capital::lump(initial_money),
        packs,
        true,
    )
}

/// Relative margin taken off a day's energy-balance cost floor: above the rounding of the
/// objective's own sums and of [`econ::costs`] on the floor's usage (a few ε each).
pub const J_MARGIN: f64 = 1e-9;

/// What −NPV's rounding is relative to: the size of every cash flow over the horizon (at
/// today's prices, raised by the fuel escalation over the horizon where it is positive), so
/// that [`J_MARGIN`] of it covers the rounding even where the NPV itself is near 0, money.
pub fn floor_scale(econ: &Economics, c: &Costs) -> f64 {
    let growth = (1.0 + econ.fuel_escalation.max(0.0)).powf(econ.years.max(0.0));
    (c.npv.abs()
        + c.initial.abs()
        + c.fuel
        + c.conventional_fuel
        + c.plug_in
        + c.carbon
        + c.conventional_carbon)
        * growth
}

/// `x` less [`J_MARGIN`] for the rounding: relative to `x` under J (positive), of
/// [`floor_scale`] `scale` under NPV.
fn less_margin(objective: Objective, x: f64, scale: f64) -> f64 {
    match objective {
        Objective::J => {
            if x > 0.0 {
                x * (1.0 - J_MARGIN)
            } else {
                x
            }
        }
        Objective::Npv => x - J_MARGIN * scale,
    }
}

/// The days of `days` a design may be infeasible on and still count as feasible on `share`
/// of them ([`super::super::vehicle::Sums::feasible`]'s own comparison).
pub fn infeasible_days_allowed(days: u64, share: f64) -> u64 {
    (0..=days)
        .rev()
        .find(|&k| (days - k) as f64 >= share * days as f64 * (1.0 - 1e-12))
        .unwrap_or(0)
}

/// The value ceiling (saving, or NPV) of a design whose mean cost is at least
/// `cost_floor_money`, for a vehicle whose value reference is `reference_money` (the
/// conventional van's cost under J, 0 under NPV), money.
pub fn saving_ceiling(reference_money: f64, cost_floor_money: f64) -> f64 {
    reference_money - cost_floor_money
}

/// One (bank, count) of the fleet grid: designs `first..first + pairs`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Unit {
    pub bank: usize,
    pub banks: u32,
    pub first: u64,
    pub pairs: u64,
}

/// The grid's units, in index order.
pub fn units(designs: &FleetDesigns) -> Vec<Unit> {
    let mut out = Vec::new();
    for b in &designs.grid.blocks {
        for n in b.n_min..=b.n_max {
            out.push(Unit {
                bank: b.bank,
                banks: n,
                first: b.first + (n - b.n_min) as u64 * b.pairs,
                pairs: b.pairs,
            });
        }
    }
    out
}

/// The unit of design index `i`.
pub fn unit_of(units: &[Unit], i: u64) -> usize {
    units.partition_point(|u| u.first + u.pairs <= i)
}

/// Per vehicle: `floor[g][u]`, the mean-cost floor of unit `u` with generator option `g`
/// (infinite where the vehicle lacks the unit), and `capex[g][u]`.
#[derive(Debug, Clone, Default)]
pub struct VehicleBounds {
    pub floor: Vec<Vec<f64>>,
    pub capex: Vec<Vec<f64>>,
}

impl VehicleBounds {
    /// The lowest cost floor of unit `u` over the generator options, money.
    pub fn min_floor(&self, u: usize) -> f64 {
        self.floor
            .iter()
            .map(|f| f[u])
            .fold(f64::INFINITY, f64::min)
    }
    /// The lowest capex of unit `u` over the generator options, $.
    pub fn min_capex(&self, u: usize) -> f64 {
        self.capex
            .iter()
            .map(|c| c[u])
            .fold(f64::INFINITY, f64::min)
    }
}

/// One case's (lo, hi, capex) per unit, with its vehicle and generator option.
type Row = (usize, usize, Vec<(f64, f64, f64)>);

/// The (lo, hi) cost floors under `objective` of one day for a unit with this design model
/// (module documentation), and its capex, money.
pub fn day_floors(
    case: &Case,
    design: &crate::design::Design,
    objective: Objective,
) -> (f64, f64, f64) {
    let econ = &case.params.economics;
    let m = case.design_model(design);
    let initial = case.initial_cost(design);
    let floor = day_floor(case, m.mass_kg, acceptance_ceiling_w(case, &m));
    debug_assert_eq!(floor.fuel_l, fuel_floor_l(case, m.mass_kg));
    let conv = (case.conventional.fuel_l, case.conventional.unit_fuel_l);
    let lo = cost_floor(econ, objective, floor.fuel_l, conv, 0.0, initial);
    let hi = match feasible_usage_floors(case, &floor, &m) {
        Some(points) => {
            let (j, scale) = points
                .iter()
                .map(|p| {
                    let c = floor_costs(econ, p.fuel_l, conv, p.plug_in_kwh, initial);
                    (objective.plain_cost(&c), floor_scale(econ, &c))
                })
                .fold((f64::INFINITY, 0.0), |a, b| {
                    (a.0.min(b.0), f64::max(a.1, b.1))
                });
            let j = less_margin(objective, j, scale);
            if j > lo { j } else { lo }
        }
        None => lo,
    };
    (lo, hi, initial)
}

/// A vehicle's mean floor of one (option, unit) from the sum `x` of its days' `hi` floors
/// (over `n` days, `size` = Σ |hi|): with `k` days a share-feasible design may fail, the `k`
/// widest `hi − lo` of `gap` come off (lo on those days), less a margin for the order of the
/// sum.
fn mean_floor(x: f64, mut gap: Vec<f64>, size: f64, k: usize, n: f64, objective: Objective) -> f64 {
    if k == 0 || !x.is_finite() {
        return x / n;
    }
    gap.sort_by(|a, b| b.total_cmp(a));
    let less: f64 = gap.iter().take(k).sum();
    let y = x - less;
    let size = if objective.is_j() { x.abs() } else { size };
    (y - J_MARGIN * (size + less.abs())) / n
}

/// The bounds of every vehicle under `objective` (one pass over the days, no design
/// simulated), for designs feasible on `share` of their vehicle's days.
pub fn bounds(
    fleet: &Fleet,
    designs: &FleetDesigns,
    survey: &Survey,
    units: &[Unit],
    share: f64,
    objective: Objective,
    progress: &mut dyn Progress,
) -> Result<Vec<VehicleBounds>, FleetError> {
    let has = |v: usize, u: &Unit| designs.local_of(v, u.first).is_some();
    let allowed: Vec<u64> = survey
        .vehicles
        .iter()
        .map(|s| infeasible_days_allowed(s.days, share))
        .collect();
    let mut sums: Vec<Vec<Vec<f64>>> = fleet
        .vehicles
        .iter()
        .map(|fv| vec![vec![0.0; units.len()]; fv.generators.len()])
        .collect();
    let mut capex: Vec<Vec<Vec<f64>>> = sums.clone();
    // Σ |hi|, what the rounding of the sums is relative to (Σ hi itself under J, hi ≥ 0).
    let mut sizes: Vec<Vec<Vec<f64>>> = sums.clone();
    // Per vehicle, option and unit, the days' hi − lo (only where days may be infeasible).
    let mut gaps: Vec<Vec<Vec<Vec<f64>>>> = fleet
        .vehicles
        .iter()
        .map(|fv| vec![vec![Vec::new(); units.len()]; fv.generators.len()])
        .collect();
    progress.stage(
        "cost floors of every (bank, count) on every day",
        Some(survey.days),
    );
    let mut days = fleet.days();
    loop {
        let mut batch = Vec::new();
        for d in days.by_ref() {
            batch.push(cases::prepare(fleet, d?));
            if batch.len() >= 16 {
                break;
            }
        }
        if batch.is_empty() {
            break;
        }
        let jobs: Vec<(usize, usize)> = batch
            .iter()
            .enumerate()
            .flat_map(|(k, d)| {
                (0..fleet.vehicles[d.info.vehicle].generators.len()).map(move |g| (k, g))
            })
            .collect();
        let rows: Vec<Row> = jobs
            .par_iter()
            .map(|&(k, g)| {
                let d = &batch[k];
                let v = d.info.vehicle;
                let case: Case = cases::case(fleet, d, g)?;
                let row = units
                    .iter()
                    .map(|u| {
                        if !has(v, u) {
                            return (f64::INFINITY, f64::INFINITY, f64::INFINITY);
                        }
                        day_floors(&case, &designs.grid.design(u.first), objective)
                    })
                    .collect();
                Ok((v, g, row))
            })
            .collect::<Result<_, FleetError>>()?;
        // Days in order, each day's options in order: the sums add days as the fleet's do.
        for (v, g, row) in rows {
            for (u, (lo, hi, c)) in row.into_iter().enumerate() {
                sums[v][g][u] += hi;
                sizes[v][g][u] += hi.abs();
                capex[v][g][u] = c;
                if allowed[v] > 0 {
                    gaps[v][g][u].push(hi - lo);
                }
            }
        }
        progress.advance(batch.len() as u64);
    }
    Ok(sums
        .into_iter()
        .zip(capex)
        .zip(gaps)
        .zip(sizes)
        .enumerate()
        .map(|(v, (((floor, capex), gaps), sizes))| {
            let n = survey.vehicles[v].days.max(1) as f64;
            let k = allowed[v] as usize;
            VehicleBounds {
                floor: floor
                    .into_iter()
                    .zip(gaps)
                    .zip(sizes)
                    .map(|((f, gaps), sizes)| {
                        f.into_iter()
                            .zip(gaps)
                            .zip(sizes)
                            .map(|((x, gap), size)| mean_floor(x, gap, size, k, n, objective))
                            .collect()
                    })
                    .collect(),
                capex,
            }
        })
        .collect())
}
