//! The fleet-standard design: one battery pack and controller setting (bank, count,
//! SOC_low, SOC_high: one design index of the fleet grid) for every vehicle that gets a
//! RAPS.
//!
//! **What is standard.** The pack and the thresholds. The generator stays a per-vehicle
//! choice among the vehicle's options (a box truck's PTO generator does not fit a van's
//! belt drive): each vehicle takes the option that serves the standard pack best (feasible on
//! the stated share of days first, then the lowest mean cost of the objective: J, or −NPV).
//!
//! **Which vehicles get it.** Those for which the standard design is feasible and whose value
//! is positive (it saves money over the horizon under J; its NPV is positive under NPV;
//! [`super::vehicle::reference`]); the others stay conventional. The standard design is the
//! pack that maximises the fleet's value `Σ_v w_v · max(0, value_v)` (`w_v` the entry's
//! vehicle count), i.e. minimises the fleet's total J (or −NPV) with RAPS only where it pays;
//! per-vehicle optima are judged by the same rule, so the cost of standardising is the
//! difference of the two values.
//!
//! [`StandardSums`] collects each pack's fleet value while vehicles are finalised (memory:
//! a few numbers per design of the grid, flat in vehicles and days); a second pass over the
//! days evaluates the chosen pack alone to describe it per vehicle ([`StandardVehicle`]),
//! and [`standard_of`] sums it up. [`landscapes`] gives the standard pack's threshold
//! landscape and the fleet's best value per (bank, count).

use super::vehicle::{self, DesignSummary, VehicleResult};
use super::{CountSaving, Landscape};
use crate::fleet::Fleet;
use crate::fleet::designs::FleetDesigns;
use crate::fleet::survey::Survey;
use crate::optim::Objective;
use serde::Serialize;

/// Per design index of the fleet grid: the fleet's value (saving, or NPV) with that pack as
/// its standard.
#[derive(Debug, Clone, PartialEq)]
pub struct StandardSums {
    /// Σ w · max(0, value) over vehicles where the pack is feasible, money.
    pub saving_money: Vec<f64>,
    /// Σ w of the vehicles it saves money on.
    pub equipped: Vec<f64>,
    /// Σ w of the vehicles on which it is feasible.
    pub feasible: Vec<f64>,
}

impl StandardSums {
    pub fn new(designs: u64) -> StandardSums {
        let n = designs as usize;
        StandardSums {
            saving_money: vec![0.0; n],
            equipped: vec![0.0; n],
            feasible: vec![0.0; n],
        }
    }

    /// Adds a vehicle of weight `w` whose best option at pack `index` is feasible or not and
    /// saves `saving`.
    pub fn add(&mut self, index: u64, w: f64, feasible: bool, saving: f64) {
        let i = index as usize;
        if i >= self.saving_money.len() || !feasible {
            return;
        }
        self.feasible[i] += w;
        if saving > 0.0 {
            self.saving_money[i] += w * saving;
            self.equipped[i] += w;
        }
    }

    /// The pack with the largest fleet saving (the lowest index among equals), if any saves.
    pub fn best(&self) -> Option<u64> {
        let mut best: Option<usize> = None;
        for (i, &s) in self.saving_money.iter().enumerate() {
            if s > 0.0 && best.is_none_or(|b| s > self.saving_money[b]) {
                best = Some(i);
            }
        }
        best.map(|i| i as u64)
    }
}

/// The standard design on one vehicle.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StandardVehicle {
    /// Whether the pack is within the vehicle's bounds (enough banks for its service load).
    pub available: bool,
    /// The vehicle's best option with the standard pack (None when not available).
    pub design: Option<DesignSummary>,
    /// Feasible and saving money: the vehicle gets it.
    pub equipped: bool,
}

/// The fleet-standard design and what it does.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Standard {
    /// Its design index in the fleet grid.
    pub index: u64,
    pub bank: String,
    pub banks: u32,
    pub soc_low: f64,
    pub soc_high: f64,
    /// Per vehicle entry, in manifest order.
    pub vehicles: Vec<StandardVehicle>,
    /// Fleet saving over the horizon with the standard where it pays, $.
    pub saving_money: f64,
    /// The same with each vehicle's own optimum where it pays, $.
    pub optimum_saving_money: f64,
    /// Σ w conventional cost over the horizon (the fleet's J without RAPS), $.
    pub conventional_cost_money: f64,
    /// Under `--objective npv` (absent under J): the fleet NPV with the standard where it
    /// pays (NPV > 0), and the same with each vehicle's own optimum, money.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub npv_money: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub optimum_npv_money: Option<f64>,
    /// What the pack was chosen by.
    #[serde(skip)]
    pub objective: Objective,
}

impl Standard {
    /// The fleet's value with the standard: `saving_money` under J, `npv_money` under NPV.
    pub fn value_money(&self) -> f64 {
        self.npv_money.unwrap_or(self.saving_money)
    }

    /// The same with each vehicle's own optimum.
    pub fn optimum_value_money(&self) -> f64 {
        self.optimum_npv_money.unwrap_or(self.optimum_saving_money)
    }

    /// What standardising costs: the value given up (saving over the horizon under J, NPV
    /// under NPV), money.
    pub fn cost_money(&self) -> f64 {
        self.optimum_value_money() - self.value_money()
    }

    /// The cost as a share of the per-vehicle optima's value.
    pub fn cost_share_of_saving(&self) -> f64 {
        if self.optimum_value_money() > 0.0 {
            self.cost_money() / self.optimum_value_money()
        } else {
            0.0
        }
    }

    /// The cost as a share of the fleet's total J with per-vehicle optima.
    pub fn cost_share_of_j(&self) -> f64 {
        let j = self.conventional_cost_money - self.optimum_saving_money;
        if j > 0.0 { self.cost_money() / j } else { 0.0 }
    }

    /// `2 × EV12_8DA_A (SOC 0.70–0.76)`.
    pub fn words(&self) -> String {
        format!(
            "{} × {} (SOC {:.2}–{:.2})",
            self.banks, self.bank, self.soc_low, self.soc_high
        )
    }
}

/// The standard design from its index and the second pass.
#[allow(clippy::too_many_arguments)]
pub fn standard_of(
    fleet: &Fleet,
    survey: &Survey,
    designs: &FleetDesigns,
    bank_names: &[String],
    index: u64,
    per_vehicle: Vec<StandardVehicle>,
    vehicles: &[VehicleResult],
    objective: Objective,
) -> Standard {
    let d = designs.grid.design(index);
    let w = |v: usize| fleet.vehicles[v].weight;
    let saving_money = per_vehicle
        .iter()
        .enumerate()
        .filter(|(_, s)| s.equipped)
        .filter_map(|(v, s)| s.design.as_ref().map(|d| w(v) * d.saving_money))
        .sum();
    let optimum_saving_money = vehicles
        .iter()
        .filter(|r| r.worth_equipping())
        .filter_map(|r| r.optimum().map(|b| r.weight * b.saving_money))
        .sum();
    // Under NPV, the same sums of the NPV (what the pack was chosen by).
    let npv = |f: &dyn Fn(usize) -> Option<f64>| {
        (!objective.is_j()).then(|| (0..vehicles.len()).filter_map(f).sum::<f64>())
    };
    let npv_money = npv(&|v| {
        let s = &per_vehicle[v];
        s.design
            .as_ref()
            .filter(|_| s.equipped)
            .map(|d| w(v) * d.npv_money)
    });
    let optimum_npv_money = npv(&|v| {
        let r = &vehicles[v];
        r.optimum()
            .filter(|_| r.worth_equipping())
            .map(|b| r.weight * b.npv_money)
    });
    let conventional_cost_money = survey
        .vehicles
        .iter()
        .enumerate()
        .map(|(v, s)| w(v) * s.conventional_cost_money())
        .sum();
    Standard {
        index,
        bank: bank_names[d.bank].clone(),
        banks: d.banks,
        soc_low: d.soc_low,
        soc_high: d.soc_high,
        vehicles: per_vehicle,
        saving_money,
        optimum_saving_money,
        conventional_cost_money,
        npv_money,
        optimum_npv_money,
        objective,
    }
}

/// The standard's threshold landscape and the fleet's best value per (bank, count).
#[allow(clippy::too_many_arguments)]
pub fn landscapes(
    survey: &Survey,
    fleet: &Fleet,
    designs: &FleetDesigns,
    bank_names: &[String],
    sums: &StandardSums,
    standard: Option<&Standard>,
    ceilings: &[Option<f64>],
    objective: Objective,
) -> (Option<Landscape>, Vec<CountSaving>) {
    let conv: f64 = vehicle::reference(
        objective,
        survey
            .vehicles
            .iter()
            .zip(&fleet.vehicles)
            .map(|(s, v)| v.weight * s.conventional_cost_money())
            .sum(),
    );
    let g = &designs.grid;
    let mut by_count = Vec::new();
    for b in &g.blocks {
        for n in b.n_min..=b.n_max {
            let start = b.first + (n - b.n_min) as u64 * b.pairs;
            let best = (start..start + b.pairs)
                .map(|i| sums.saving_money[i as usize])
                .fold(0.0, f64::max);
            by_count.push(CountSaving {
                bank: bank_names[b.bank].clone(),
                banks: n,
                saving_money: objective.is_j().then_some(best),
                npv_money: (!objective.is_j()).then_some(best),
                ceiling_money: ceilings.get(by_count.len()).copied().flatten(),
            });
        }
    }
    let landscape = standard.and_then(|s| {
        let b = g.blocks.iter().find(|b| bank_names[b.bank] == s.bank)?;
        let step = g.spec.soc_step;
        let units = |x: f64| (x / step).round() as i64;
        let lows: Vec<i64> = (b.k_low_min..=b.k_low_max).collect();
        let highs: Vec<i64> = (b.k_low_min + b.gap_units..=b.k_high_max).collect();
        let mut cells = vec![vec![None; lows.len()]; highs.len()];
        let start = b.first + (s.banks - b.n_min) as u64 * b.pairs;
        for (k, d) in g.designs(start..start + b.pairs).iter().enumerate() {
            let i = (units(d.soc_low) - b.k_low_min) as usize;
            let j = (units(d.soc_high) - b.k_low_min - b.gap_units) as usize;
            let at = start as usize + k;
            if i < lows.len() && j < highs.len() {
                cells[j][i] = Some(if sums.feasible[at] > 0.0 {
                    Some(conv - sums.saving_money[at])
                } else {
                    None
                });
            }
        }
        Some(Landscape {
            bank: s.bank.clone(),
            banks: s.banks,
            soc_low: lows.iter().map(|k| *k as f64 * step).collect(),
            soc_high: highs.iter().map(|k| *k as f64 * step).collect(),
            cells,
        })
    });
    (landscape, by_count)
}
