//! The designs a fleet study evaluates: one fleet-wide grid ([`FleetDesigns`]) and, per
//! vehicle, the part of it inside that vehicle's bounds; or one list for every vehicle
//! ([`Listed`], for benchmarks). Both are a [`DesignSet`]: vehicle `v` has designs `0..count(v)`
//! (its *local* numbers), each with a *design index* shared by the fleet.
//!
//! The fleet grid is [`GridRequest::grid`] (the study's grid: banks × count × SOC_low ×
//! SOC_high on 0.02 steps by default, counts from `n_min` up to what the battery budget
//! buys) built for the smallest peak service load in the fleet, so that its `n_min` per bank
//! is the smallest any vehicle needs. A vehicle keeps the designs with at least its own
//! `n_min` (the banks that carry its service load's peak, docs/model.md §12): per bank a
//! contiguous run of the grid, since the grid counts bank by bank and count by count.
//! A design index is then the same (bank, count, thresholds) on every vehicle, which is what
//! the fleet-standard design needs. The generator option is not part of it: every option of
//! a vehicle is evaluated on every one of its designs.

use crate::design::Design;
use crate::error::InputError;
use crate::sweep::{Grid, GridRequest};
use std::ops::Range;

use super::Fleet;
use super::cases::catalogue;

/// Designs per vehicle, numbered locally from 0, each with a fleet-wide design index.
pub trait DesignSet: Sync {
    /// Designs of vehicle `v`.
    fn count(&self, v: usize) -> u64;
    /// Designs `range` (local numbers) of vehicle `v`, generator 0.
    fn designs(&self, v: usize, range: Range<u64>) -> Vec<Design>;
    /// The design index of local design `j` of vehicle `v`.
    fn index_of(&self, v: usize, j: u64) -> u64;
    /// The local number of design index `i` for vehicle `v`, if `v` has it.
    fn local_of(&self, v: usize, i: u64) -> Option<u64>;
}

/// One vehicle's part of the fleet grid: runs `[start, end)` of design indices.
#[derive(Debug, Clone, PartialEq)]
pub struct VehicleDesigns {
    /// Peak of the vehicle's service load, W (sets its `n_min`).
    pub peak_service_w: f64,
    pub runs: Vec<Range<u64>>,
    pub count: u64,
}

/// The fleet grid and each vehicle's part of it.
#[derive(Debug, Clone)]
pub struct FleetDesigns {
    pub request: GridRequest,
    pub grid: Grid,
    pub vehicles: Vec<VehicleDesigns>,
}

impl FleetDesigns {
    /// The grid of `request` for `fleet` (see the module documentation). An error names the
    /// flag at fault.
    pub fn new(fleet: &Fleet, request: &GridRequest) -> Result<FleetDesigns, InputError> {
        let cat = catalogue();
        let tax = fleet.economics.base.battery_tax;
        let peaks: Vec<f64> = fleet
            .vehicles
            .iter()
            .map(|v| v.service.max_power_w())
            .collect();
        let lowest = peaks.iter().copied().fold(f64::INFINITY, f64::min);
        let grid = request.grid(cat, tax, lowest.max(0.0))?;
        // Each vehicle's n_min per bank is checked the way the grid checks the fleet's.
        for (v, &p) in fleet.vehicles.iter().zip(&peaks) {
            request.grid(cat, tax, p).map_err(|e| {
                InputError::value(
                    "--bank",
                    format!("vehicle `{}` (service load {}): {e}", v.id, v.service.name),
                )
            })?;
        }
        let vehicles = peaks
            .iter()
            .map(|&peak| {
                let mut runs = Vec::new();
                for b in &grid.blocks {
                    let n_min = cat.bank[b.bank].min_banks(peak).max(b.n_min);
                    if n_min > b.n_max {
                        continue;
                    }
                    let start = b.first + (n_min - b.n_min) as u64 * b.pairs;
                    runs.push(start..b.first + b.len());
                }
                let count = runs.iter().map(|r| r.end - r.start).sum();
                VehicleDesigns {
                    peak_service_w: peak,
                    runs,
                    count,
                }
            })
            .collect();
        Ok(FleetDesigns {
            request: request.clone(),
            grid,
            vehicles,
        })
    }

    /// Names of the grid's banks, by catalogue index.
    pub fn bank_names(&self) -> Vec<String> {
        catalogue().bank.iter().map(|b| b.name.clone()).collect()
    }
}

impl DesignSet for FleetDesigns {
    fn count(&self, v: usize) -> u64 {
        self.vehicles[v].count
    }

    fn designs(&self, v: usize, range: Range<u64>) -> Vec<Design> {
        let mut out = Vec::with_capacity((range.end - range.start) as usize);
        let mut at = 0u64;
        for r in &self.vehicles[v].runs {
            let len = r.end - r.start;
            let lo = range.start.max(at);
            let hi = range.end.min(at + len);
            if lo < hi {
                out.extend(self.grid.designs(r.start + lo - at..r.start + hi - at));
            }
            at += len;
        }
        out
    }

    fn index_of(&self, v: usize, j: u64) -> u64 {
        let mut at = 0u64;
        for r in &self.vehicles[v].runs {
            let len = r.end - r.start;
            if j < at + len {
                return r.start + j - at;
            }
            at += len;
        }
        u64::MAX
    }

    fn local_of(&self, v: usize, i: u64) -> Option<u64> {
        let mut at = 0u64;
        for r in &self.vehicles[v].runs {
            if r.contains(&i) {
                return Some(at + i - r.start);
            }
            at += r.end - r.start;
        }
        None
    }
}

/// The same list of designs for every vehicle (benchmarks); design index = position.
#[derive(Debug, Clone)]
pub struct Listed(pub Vec<Design>);

impl DesignSet for Listed {
    fn count(&self, _: usize) -> u64 {
        self.0.len() as u64
    }
    fn designs(&self, _: usize, range: Range<u64>) -> Vec<Design> {
        let end = (range.end as usize).min(self.0.len());
        self.0[(range.start as usize).min(end)..end].to_vec()
    }
    fn index_of(&self, _: usize, j: u64) -> u64 {
        j
    }
    fn local_of(&self, _: usize, i: u64) -> Option<u64> {
        (i < self.0.len() as u64).then_some(i)
    }
}

/// One design index (or none) per vehicle: the fleet-standard design's second pass.
#[derive(Debug, Clone)]
pub struct Single<'a> {
    pub fleet: &'a FleetDesigns,
    pub index: u64,
}

impl DesignSet for Single<'_> {
    fn count(&self, v: usize) -> u64 {
        self.fleet.local_of(v, self.index).is_some() as u64
    }
    fn designs(&self, v: usize, range: Range<u64>) -> Vec<Design> {
        if range.start == 0 && range.end >= 1 && self.count(v) == 1 {
            self.fleet.grid.designs(self.index..self.index + 1)
        } else {
            Vec::new()
        }
    }
    fn index_of(&self, _: usize, _: u64) -> u64 {
        self.index
    }
    fn local_of(&self, v: usize, i: u64) -> Option<u64> {
        (i == self.index && self.count(v) == 1).then_some(0)
    }
}
