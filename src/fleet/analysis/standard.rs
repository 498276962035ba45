//! The fleet-standard design: one battery pack and controller setting (bank, count,
//! SOC_low, SOC_high: one design index of the fleet grid) for every vehicle that gets a
//! RAPS.
//!
//! **What is standard.** The pack and the thresholds. The generator stays a per-vehicle
//! choice among the vehicle's options (a box truck's PTO generator does not fit a van's
//! belt drive): each vehicle takes the option that serves the standard pack best (feasible on
//! the stated share of days first, then the lowest mean J).
//!
//! **Which vehicles get it.** Those for which the standard design is feasible and saves money
//! over the horizon; the others stay conventional. The standard design is the pack that
//! maximises the fleet's saving `Σ_v w_v · max(0, saving_v)` (`w_v` the entry's vehicle
//! count), i.e. minimises the fleet's total J with RAPS only where it pays; per-vehicle
//! optima are judged by the same rule, so the cost of standardising is the difference of the
//! two savings.
//!
//! [`StandardSums`] collects each pack's fleet saving while vehicles are finalised (memory:
//! a few numbers per design of the grid, flat in vehicles and days); a second pass over the
//! days evaluates the chosen pack alone to describe it per vehicle ([`StandardVehicle`]).

use super::vehicle::DesignSummary;
use serde::Serialize;

/// Per design index of the fleet grid: what the fleet saves with that pack as its standard.
#[derive(Debug, Clone, PartialEq)]
pub struct StandardSums {
    /// Σ w · max(0, saving) over vehicles where the pack is feasible, $.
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
}

impl Standard {
    /// What standardising costs over the horizon: the saving given up, $.
    pub fn cost_money(&self) -> f64 {
        self.optimum_saving_money - self.saving_money
    }

    /// The cost as a share of the per-vehicle optima's saving.
    pub fn cost_share_of_saving(&self) -> f64 {
        if self.optimum_saving_money > 0.0 {
            self.cost_money() / self.optimum_saving_money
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
