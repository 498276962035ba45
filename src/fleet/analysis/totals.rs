//! Fleet totals and the plan under the budget.
//!
//! - [`budget`]: the retrofit plan ([`Budget`]): the knapsack over every vehicle's
//!   capex–value options within the capital budget (the manifest's, or without one
//!   everything worth doing), the plan in retrofit order (best value per dollar first) and
//!   the value-vs-capex frontier. The value is the objective's
//!   ([`super::vehicle::reference`]): the saving under J, the NPV under NPV; under NPV the
//!   plan, its picks and the totals carry `npv_money` beside the (undiscounted) saving.
//! - [`totals`]: for the conventional fleet and three retrofits — each vehicle's optimum
//!   where it pays, the standard design where it pays, and the plan under the budget — the
//!   vehicles equipped, capex, fuel and CO₂ per year (per fuel: a conventional separate
//!   service unit's litres are diesel's, whatever the vehicle burns), savings and the paybacks.
//!
//! Per-year figures are means over each vehicle's logged days × days per year, summed over
//! vehicles with their count (weight).

use super::knapsack;
use super::standard::Standard;
use super::vehicle::{DesignSummary, VehicleResult};
use crate::fleet::{Fleet, Fuel};
use crate::optim::Objective;
use serde::Serialize;
use std::collections::BTreeMap;

/// One step of the retrofit order.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Pick {
    pub vehicle: usize,
    pub id: String,
    /// Vehicles of the entry equipped in this step.
    pub units: f64,
    pub design: DesignSummary,
    /// For all `units` vehicles, $.
    pub capex_money: f64,
    pub saving_money: f64,
    /// Under NPV (absent under J): the NPV of all `units` vehicles, money.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub npv_money: Option<f64>,
}

impl Pick {
    /// What the plan maximised: the saving under J, the NPV under NPV.
    pub fn value_money(&self) -> f64 {
        self.npv_money.unwrap_or(self.saving_money)
    }
}

/// One point of the value-vs-capex curve.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CurvePoint {
    /// The budget (in whole units of the resolution) from which this value is reached, $.
    pub budget_money: f64,
    /// Capex of the plan, $.
    pub capex_money: f64,
    /// Under J: the plan's saving over the horizon.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub saving_money: Option<f64>,
    /// Under NPV: the plan's NPV.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub npv_money: Option<f64>,
    /// Vehicles equipped.
    pub vehicles: f64,
}

impl CurvePoint {
    /// The plan's value: the saving under J, the NPV under NPV.
    pub fn value_money(&self) -> f64 {
        self.saving_money.or(self.npv_money).unwrap_or(0.0)
    }
}

/// The plan under the budget.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Budget {
    /// The budget, $ (`None`: the manifest gives none; the plan is then every vehicle worth
    /// equipping).
    pub budget_money: Option<f64>,
    /// The largest budget of the curve, $: the budget or what the best option of every
    /// vehicle costs, whichever is larger.
    pub solved_money: f64,
    pub resolution_money: f64,
    /// In retrofit order (value per dollar, highest first).
    pub picks: Vec<Pick>,
    pub capex_money: f64,
    /// The plan's saving over the horizon (undiscounted).
    pub saving_money: f64,
    /// Under NPV (absent under J): the plan's NPV, what it maximised.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub npv_money: Option<f64>,
    pub frontier: Vec<CurvePoint>,
}

impl Budget {
    /// What the plan maximised: the saving under J, the NPV under NPV.
    pub fn value_money(&self) -> f64 {
        self.npv_money.unwrap_or(self.saving_money)
    }
}

/// The retrofit plan within `budget_money` (see the module documentation), maximising
/// `objective`'s value.
pub fn budget(
    vehicles: &[VehicleResult],
    budget_money: Option<f64>,
    objective: Objective,
) -> Budget {
    let npv = !objective.is_j();
    let mut groups = Vec::new();
    for r in vehicles {
        let opts: Vec<(f64, f64)> = r
            .options
            .iter()
            .map(|o| (o.capex_money, o.value_money()))
            .collect();
        groups.extend(knapsack::groups_of(r.index, r.weight, &opts));
    }
    let everything: f64 = groups
        .iter()
        .map(|g| g.choices.iter().map(|c| c.capex_money).fold(0.0, f64::max))
        .sum();
    // The curve runs past the budget to what equipping everyone would cost.
    let solved = budget_money
        .map_or(everything, |b| b.max(everything))
        .ceil();
    let sol = knapsack::solve(groups, solved);
    let plan = match budget_money {
        Some(b) => sol.plan_at((b / sol.resolution_money).floor() as usize),
        None => sol.plan(),
    };
    let mut picks: Vec<Pick> = plan
        .picks
        .iter()
        .map(|(g, c)| {
            let r = &vehicles[g.vehicle];
            let d = &r.options[c.option];
            Pick {
                vehicle: g.vehicle,
                id: r.id.clone(),
                units: g.units,
                design: d.clone(),
                capex_money: c.capex_money,
                // The knapsack's figure is the value; under NPV the saving is the design's.
                saving_money: if npv {
                    d.saving_money * g.units
                } else {
                    c.saving_money
                },
                npv_money: npv.then_some(c.saving_money),
            }
        })
        .collect();
    let saving_money = if npv {
        picks.iter().map(|p| p.saving_money).sum()
    } else {
        plan.saving_money
    };
    // Merge the groups of one entry that took the same design.
    let mut merged: Vec<Pick> = Vec::new();
    for p in picks.drain(..) {
        match merged
            .iter_mut()
            .find(|m| m.vehicle == p.vehicle && m.design.design == p.design.design)
        {
            Some(m) => {
                m.units += p.units;
                m.capex_money += p.capex_money;
                m.saving_money += p.saving_money;
                m.npv_money = m.npv_money.zip(p.npv_money).map(|(a, b)| a + b);
            }
            None => merged.push(p),
        }
    }
    merged.sort_by(|a, b| {
        (b.value_money() / b.capex_money.max(1e-9))
            .total_cmp(&(a.value_money() / a.capex_money.max(1e-9)))
            .then(a.vehicle.cmp(&b.vehicle))
    });
    Budget {
        budget_money,
        solved_money: solved,
        resolution_money: sol.resolution_money,
        capex_money: plan.capex_money,
        saving_money,
        npv_money: npv.then_some(plan.saving_money),
        frontier: sol
            .frontier()
            .into_iter()
            .map(|p| CurvePoint {
                budget_money: p.budget_money,
                capex_money: p.capex_money,
                saving_money: (!npv).then_some(p.saving_money),
                npv_money: npv.then_some(p.saving_money),
                vehicles: p.vehicles,
            })
            .collect(),
        picks: merged,
    }
}

/// One scenario's totals.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Scenario {
    pub name: String,
    /// Vehicles equipped (weighted).
    pub vehicles: f64,
    pub capex_money: f64,
    /// Fleet fuel per year, L, by fuel.
    pub fuel_l_per_year: BTreeMap<Fuel, f64>,
    /// Fuel saved against the conventional fleet, L/yr, by fuel.
    pub fuel_saved_l_per_year: BTreeMap<Fuel, f64>,
    /// CO₂ saved, t/yr, by fuel.
    pub co2_saved_t_per_year: BTreeMap<Fuel, f64>,
    /// Fuel saving − plug-in electricity, $/yr.
    pub net_saving_money_per_year: f64,
    /// Over the horizon, after paying for the RAPS, $.
    pub saving_money: f64,
    /// Under NPV (absent under J): the NPV of the equipped vehicles, money.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub npv_money: Option<f64>,
    /// capex / net saving per year, years.
    #[serde(serialize_with = "crate::sweep::nonfinite::serialize")]
    pub payback_years: f64,
}

/// The conventional fleet and the three retrofits.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Totals {
    pub vehicles: f64,
    pub conventional_fuel_l_per_year: BTreeMap<Fuel, f64>,
    pub conventional_co2_t_per_year: BTreeMap<Fuel, f64>,
    pub scenarios: Vec<Scenario>,
    /// `(vehicle, weight, payback years)` of each vehicle's optimum where it pays.
    pub paybacks: Vec<(usize, f64, f64)>,
}

/// Adds `litres` a year of `fuel` (weighted) and their CO₂ to a scenario's savings.
fn add_saved(s: &mut Scenario, fleet: &Fleet, fuel: Fuel, litres: f64) {
    *s.fuel_saved_l_per_year.entry(fuel).or_default() += litres;
    *s.co2_saved_t_per_year.entry(fuel).or_default() +=
        litres * fleet.economics.co2_kg_per_l[&fuel] / 1000.0;
}

/// The scenario of `equipped` (vehicle, units, design); `unit_l_per_year[v]` is what vehicle
/// `v`'s conventional separate service unit burns a year (diesel whatever the vehicle burns;
/// 0 for the other service drives), which a RAPS saves as diesel.
fn scenario(
    fleet: &Fleet,
    name: &str,
    equipped: &[(usize, f64, &DesignSummary)],
    unit_l_per_year: &[f64],
    objective: Objective,
) -> Scenario {
    let mut s = Scenario {
        name: name.to_string(),
        vehicles: 0.0,
        capex_money: 0.0,
        fuel_l_per_year: BTreeMap::new(),
        fuel_saved_l_per_year: BTreeMap::new(),
        co2_saved_t_per_year: BTreeMap::new(),
        net_saving_money_per_year: 0.0,
        saving_money: 0.0,
        npv_money: (!objective.is_j()).then_some(0.0),
        payback_years: f64::INFINITY,
    };
    for f in Fuel::ALL {
        s.fuel_saved_l_per_year.insert(f, 0.0);
        s.co2_saved_t_per_year.insert(f, 0.0);
    }
    for &(v, units, d) in equipped {
        let fuel = fleet.vehicles[v].fuel;
        let unit = unit_l_per_year[v];
        s.vehicles += units;
        s.capex_money += units * d.capex_money;
        if unit == 0.0 || fuel == Fuel::Diesel {
            add_saved(&mut s, fleet, fuel, units * d.fuel_saved_l_per_year);
        } else {
            add_saved(
                &mut s,
                fleet,
                fuel,
                units * (d.fuel_saved_l_per_year - unit),
            );
            add_saved(&mut s, fleet, Fuel::Diesel, units * unit);
        }
        s.net_saving_money_per_year += units * d.net_saving_money_per_year;
        s.saving_money += units * d.saving_money;
        if let Some(n) = &mut s.npv_money {
            *n += units * d.npv_money;
        }
    }
    if s.net_saving_money_per_year > 0.0 {
        s.payback_years = s.capex_money / s.net_saving_money_per_year;
    }
    s
}

/// The totals (see the module documentation).
pub fn totals(
    fleet: &Fleet,
    vehicles: &[VehicleResult],
    standard: Option<&Standard>,
    plan: &Budget,
    objective: Objective,
) -> Totals {
    let e = &fleet.economics;
    let mut conv_l: BTreeMap<Fuel, f64> = Fuel::ALL.iter().map(|f| (*f, 0.0)).collect();
    let mut unit_l = vec![0.0; fleet.vehicles.len()];
    for r in vehicles {
        let f = fleet.vehicles[r.index].fuel;
        let unit = r.survey.conventional_unit_fuel_l_per_day() * e.days_per_year;
        unit_l[r.index] = unit;
        let all = r.survey.conventional_fuel_l_per_day() * e.days_per_year;
        if unit == 0.0 || f == Fuel::Diesel {
            *conv_l.entry(f).or_default() += r.weight * all;
        } else {
            *conv_l.entry(f).or_default() += r.weight * (all - unit);
            *conv_l.entry(Fuel::Diesel).or_default() += r.weight * unit;
        }
    }
    let conv_co2 = conv_l
        .iter()
        .map(|(f, l)| (*f, l * e.co2_kg_per_l[f] / 1000.0))
        .collect();
    let optimum: Vec<(usize, f64, &DesignSummary)> = vehicles
        .iter()
        .filter(|r| r.worth_equipping())
        .filter_map(|r| r.optimum().map(|d| (r.index, r.weight, d)))
        .collect();
    let mut scenarios = vec![scenario(
        fleet,
        "each vehicle's optimum",
        &optimum,
        &unit_l,
        objective,
    )];
    if let Some(s) = standard {
        let eq: Vec<(usize, f64, &DesignSummary)> = s
            .vehicles
            .iter()
            .enumerate()
            .filter(|(_, sv)| sv.equipped)
            .filter_map(|(v, sv)| sv.design.as_ref().map(|d| (v, fleet.vehicles[v].weight, d)))
            .collect();
        scenarios.push(scenario(
            fleet,
            "the standard design",
            &eq,
            &unit_l,
            objective,
        ));
    }
    let planned: Vec<(usize, f64, &DesignSummary)> = plan
        .picks
        .iter()
        .map(|p| (p.vehicle, p.units, &p.design))
        .collect();
    scenarios.push(scenario(
        fleet,
        if plan.budget_money.is_some() {
            "the plan within the budget"
        } else {
            "the plan (no budget given)"
        },
        &planned,
        &unit_l,
        objective,
    ));
    for s in &mut scenarios {
        s.fuel_l_per_year = conv_l
            .iter()
            .map(|(f, l)| {
                (
                    *f,
                    l - s.fuel_saved_l_per_year.get(f).copied().unwrap_or(0.0),
                )
            })
            .collect();
    }
    Totals {
        vehicles: vehicles.iter().map(|r| r.weight).sum(),
        conventional_fuel_l_per_year: conv_l,
        conventional_co2_t_per_year: conv_co2,
        scenarios,
        paybacks: optimum
            .iter()
            .map(|(v, w, d)| (*v, *w, d.payback_years))
            .collect(),
    }
}
