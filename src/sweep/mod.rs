//! Exhaustive sweeps over the design grid, deterministic sharding, streaming CSV with resume,
//! and merging of shards.
//!
//! - [`Grid`]: banks × bank count × SOC_low × SOC_high on integer multiples of a step, with
//!   the docs/model.md §12 bounds and the 5 % gap. Every design has a global index, so any index
//!   range can be enumerated without the rest ([`Grid::designs`]).
//! - [`Shard`]: `K/N` takes the contiguous index range `[K·T/N, (K+1)·T/N)`; shards of one
//!   grid partition it exactly, so N machines can split a sweep and [`merge`] joins them.
//! - [`run`]: evaluates a range in chunks on one evaluator, streaming to a sink
//!   ([`run::CsvSink`] writes CSV with a resume manifest, under the output's lock).
//! - [`csv`] (the columns, rows written and read back), [`leaders`] (the best designs),
//!   [`record`] (manifest and summary, with row counts and content hashes), [`output`]
//!   (where a CSV may be written), [`nonfinite`] (∞ and NaN in JSON).
//! - [`verified`]: the partial-CSV, resume, merge and output checks themselves, for any
//!   row format (this sweep's and the fleet sweep's).
//!
//! A [`GridRequest`] is checked before anything runs: finite thresholds in [0, 1], a
//! budget ≥ 0, banks named once, a sensible `n_min`, and no bank without designs.

pub mod csv;
pub mod leaders;
pub mod merge;
pub use crate::nonfinite;
pub mod output;
pub mod record;
pub mod run;
pub mod verified;

use crate::design::{BankBounds, Design, MIN_THRESHOLD_GAP};
use crate::error::InputError;
use crate::eval::EvalError;
use crate::fsio::FsError;
use crate::params::Catalogue;
use crate::vehicle::battery::MAX_BANK_COUNT;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// Why a sweep, a resume or a merge failed.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    #[error(transparent)]
    Input(#[from] InputError),
    #[error(transparent)]
    Eval(#[from] EvalError),
    #[error(transparent)]
    Fs(#[from] FsError),
    /// A file raps reads back (manifest, summary, shard CSV) is not what it should be.
    #[error("{}: {problem}", path.display())]
    Data { path: PathBuf, problem: String },
    /// The request cannot be carried out as asked (with what to do instead).
    #[error("{0}")]
    Refused(String),
}

impl SweepError {
    pub fn data(path: impl Into<PathBuf>, problem: impl Into<String>) -> Self {
        SweepError::Data {
            path: path.into(),
            problem: problem.into(),
        }
    }
}

/// How the grid is laid out (what the user asked for).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GridSpec {
    /// Catalogue bank names, in order.
    pub banks: Vec<String>,
    /// Threshold step (default 0.01).
    pub soc_step: f64,
    /// Lowest SOC_low (raised to each bank's floor).
    pub soc_low_min: f64,
    /// Highest SOC_low (default 0.95 = SOC_high_max − gap).
    pub soc_low_max: f64,
    /// Highest SOC_high (default 1.0).
    pub soc_high_max: f64,
    /// Bank-count range per bank: `[n_min, n_max]` (n_min from Table 4-3 or higher).
    pub bank_counts: Vec<(u32, u32)>,
}

/// One bank's block of the grid.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Block {
    /// Catalogue index.
    pub bank: usize,
    pub n_min: u32,
    pub n_max: u32,
    /// SOC_low grid units (multiples of the step): `k_low_min..=k_low_max`.
    pub k_low_min: i64,
    pub k_low_max: i64,
    /// SOC_high units: `k_low + gap_units ..= k_high_max`.
    pub gap_units: i64,
    pub k_high_max: i64,
    /// Threshold pairs per bank count.
    pub pairs: u64,
    /// Global index of this block's first design.
    pub first: u64,
}

impl Block {
    fn pairs_from(&self, k_low: i64) -> u64 {
        (self.k_high_max - (k_low + self.gap_units) + 1).max(0) as u64
    }

    /// Total designs in the block.
    pub fn len(&self) -> u64 {
        self.pairs * (self.n_max - self.n_min + 1) as u64
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// The range of a grid's SOC step, checked for the flag that gave it (`--soc-step`, or a
/// command's own name for it).
pub fn check_soc_step(flag: &str, step: f64) -> Result<(), InputError> {
    if step.is_finite() && (1e-4..=0.5).contains(&step) {
        Ok(())
    } else {
        Err(InputError::value(
            flag,
            format!("expected a step in [0.0001, 0.5], found {step}"),
        ))
    }
}

/// The enumerable grid.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Grid {
    pub spec: GridSpec,
    pub blocks: Vec<Block>,
    pub total: u64,
}

impl Grid {
    /// Builds the grid; each bank's SOC_low starts at max(spec.soc_low_min, its floor).
    pub fn new(spec: GridSpec, cat: &Catalogue) -> Result<Grid, InputError> {
        let step = spec.soc_step;
        check_soc_step("--soc-step", step)?;
        for (flag, v) in [
            ("--soc-low-min", spec.soc_low_min),
            ("--soc-low-max", spec.soc_low_max),
            ("--soc-high-max", spec.soc_high_max),
        ] {
            if !(v.is_finite() && (0.0..=1.0).contains(&v)) {
                return Err(InputError::value(
                    flag,
                    format!("expected a state of charge in [0, 1], found {v}"),
                ));
            }
        }
        if spec.banks.len() != spec.bank_counts.len() || spec.banks.is_empty() {
            return Err(InputError::value(
                "--bank",
                "expected at least one bank with a count range",
            ));
        }
        let units = |x: f64| (x / step + 1e-9).floor() as i64;
        let units_up = |x: f64| (x / step - 1e-9).ceil() as i64;
        let gap_units = units_up(MIN_THRESHOLD_GAP);
        let mut blocks = Vec::new();
        let mut first = 0u64;
        for (name, &(n_min, n_max)) in spec.banks.iter().zip(&spec.bank_counts) {
            let bank = cat.index_of(name)?;
            if n_min < 1 || n_max < n_min {
                return Err(InputError::value(
                    "--banks-max",
                    format!("bank {name}: expected 1 ≤ n_min ≤ n_max, found {n_min}..{n_max}"),
                ));
            }
            let floor = cat.bank[bank].soc_floor();
            let k_high_max = units(spec.soc_high_max.min(1.0));
            let k_low_min = units_up(spec.soc_low_min.max(floor));
            let k_low_max = units(spec.soc_low_max).min(k_high_max - gap_units);
            let mut b = Block {
                bank,
                n_min,
                n_max,
                k_low_min,
                k_low_max,
                gap_units,
                k_high_max,
                pairs: 0,
                first,
            };
            b.pairs = (k_low_min..=k_low_max).map(|k| b.pairs_from(k)).sum();
            if b.pairs == 0 {
                return Err(InputError::value(
                    "--bank",
                    format!(
                        "bank {name} has no designs in the grid: SOC_low from {:.4} (its SOC floor 1 − DOD_max = {floor:.4}, or --soc-low-min) to {:.4} leaves no SOC_high ≤ {:.4} with the 0.05 gap on {step} steps",
                        spec.soc_low_min.max(floor),
                        spec.soc_low_max,
                        spec.soc_high_max.min(1.0)
                    ),
                ));
            }
            first = first.checked_add(b.len()).ok_or_else(|| {
                InputError::value(
                    "--soc-step",
                    "the grid has more designs than can be counted",
                )
            })?;
            blocks.push(b);
        }
        Ok(Grid {
            spec,
            blocks,
            total: first,
        })
    }

    /// The threshold of `k` grid units: `k/(1/step)` when 1/step is whole (so 0.01 steps
    /// give 0.7, not 0.7000000000000001), else `k·step`.
    fn soc(&self, k: i64) -> f64 {
        let per_one = 1.0 / self.spec.soc_step;
        if (per_one - per_one.round()).abs() < 1e-9 {
            k as f64 / per_one.round()
        } else {
            k as f64 * self.spec.soc_step
        }
    }

    /// Block, bank count and threshold units of global index `i` (< total).
    pub fn locate(&self, i: u64) -> (usize, u32, i64, i64) {
        let bi = self.blocks.partition_point(|b| b.first + b.len() <= i);
        let b = &self.blocks[bi];
        let local = i - b.first;
        let n = b.n_min + (local / b.pairs) as u32;
        let mut r = local % b.pairs;
        let mut k_low = b.k_low_min;
        loop {
            let p = b.pairs_from(k_low);
            if r < p {
                break;
            }
            r -= p;
            k_low += 1;
        }
        (bi, n, k_low, k_low + b.gap_units + r as i64)
    }

    /// The design with global index `i` (< total).
    pub fn design(&self, i: u64) -> Design {
        let (bi, n, k_low, k_high) = self.locate(i);
        Design {
            bank: self.blocks[bi].bank,
            banks: n,
            soc_low: self.soc(k_low),
            soc_high: self.soc(k_high),
            generator: 0,
        }
    }

    /// Designs with indices in `range` (clipped to the grid), in index order.
    pub fn designs(&self, range: std::ops::Range<u64>) -> Vec<Design> {
        let end = range.end.min(self.total);
        let mut out = Vec::with_capacity(end.saturating_sub(range.start) as usize);
        if range.start >= end {
            return out;
        }
        // Decode the first index, then walk: SOC_high, SOC_low, bank count, block.
        let (mut bi, mut n, mut k_low, mut k_high) = self.locate(range.start);
        for _ in range.start..end {
            let b = &self.blocks[bi];
            out.push(Design {
                bank: b.bank,
                banks: n,
                soc_low: self.soc(k_low),
                soc_high: self.soc(k_high),
                generator: 0,
            });
            k_high += 1;
            if k_high > b.k_high_max {
                k_low += 1;
                if k_low > b.k_low_max || b.pairs_from(k_low) == 0 {
                    k_low = b.k_low_min;
                    n += 1;
                    if n > b.n_max {
                        bi += 1;
                        while bi < self.blocks.len() && self.blocks[bi].is_empty() {
                            bi += 1;
                        }
                        if bi >= self.blocks.len() {
                            break;
                        }
                        n = self.blocks[bi].n_min;
                        k_low = self.blocks[bi].k_low_min;
                    }
                }
                k_high = k_low + self.blocks[bi].gap_units;
            }
        }
        out
    }

    /// Checks every design lies inside its bank's bounds.
    pub fn bounds(&self, cat: &Catalogue, peak_service_w: f64) -> Vec<BankBounds> {
        self.blocks
            .iter()
            .map(|b| BankBounds::new(cat, b.bank, peak_service_w, b.n_max))
            .collect()
    }
}

/// One shard `K/N` (0 ≤ K < N) of a grid.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    pub k: u64,
    pub n: u64,
}

impl Shard {
    pub const WHOLE: Shard = Shard { k: 0, n: 1 };

    /// Parses `K/N`.
    pub fn parse(s: &str) -> Result<Shard, InputError> {
        let bad = || {
            InputError::value(
                "--shard",
                format!("expected K/N with 0 ≤ K < N (e.g. 3/16), found `{s}`"),
            )
        };
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let k: u64 = k.trim().parse().map_err(|_| bad())?;
        let n: u64 = n.trim().parse().map_err(|_| bad())?;
        if n == 0 || k >= n {
            return Err(bad());
        }
        Ok(Shard { k, n })
    }

    /// This shard's index range of a grid of `total` designs.
    pub fn range(&self, total: u64) -> std::ops::Range<u64> {
        let at = |k: u64| ((total as u128 * k as u128) / self.n as u128) as u64;
        at(self.k)..at(self.k + 1)
    }
}

/// What a user asks for: banks, threshold grid and the largest bank counts (given, or what a
/// battery budget buys). [`GridRequest::grid`] turns it into a [`Grid`] for a case.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GridRequest {
    /// Catalogue bank names (empty: every bank).
    pub banks: Vec<String>,
    pub soc_step: f64,
    pub soc_low_min: f64,
    pub soc_low_max: f64,
    pub soc_high_max: f64,
    /// Largest bank count of every bank; `None`: what `battery_budget_money` buys.
    pub banks_max: Option<u32>,
    /// Budget that sets each bank's default largest count, $ (tax included).
    pub battery_budget_money: f64,
}

impl Default for GridRequest {
    fn default() -> Self {
        GridRequest {
            banks: Vec::new(),
            soc_step: 0.02,
            soc_low_min: 0.0,
            soc_low_max: 0.95,
            soc_high_max: 1.0,
            banks_max: None,
            battery_budget_money: 5000.0,
        }
    }
}

impl GridRequest {
    /// The grid on catalogue `cat` for a service load peaking at `peak_service_w`: each bank
    /// from `n_min` (Table 4-3) to `banks_max` or what the budget buys at `tax`.
    pub fn grid(&self, cat: &Catalogue, tax: f64, peak_service_w: f64) -> Result<Grid, InputError> {
        self.check()?;
        let names: Vec<String> = if self.banks.is_empty() {
            cat.bank.iter().map(|b| b.name.clone()).collect()
        } else {
            self.banks.clone()
        };
        let mut counts = Vec::new();
        for n in &names {
            let b = &cat.bank[cat.index_of(n)?];
            let n_min = b.checked_min_banks(peak_service_w).ok_or_else(|| {
                InputError::value(
                    "--bank",
                    format!(
                        "bank {n}: the peak service load of {peak_service_w} W needs more than {MAX_BANK_COUNT} banks of {} V × {} A: check the service load and the bank's discharge voltage and current",
                        b.discharge_voltage_v, b.discharge_current_a
                    ),
                )
            })?;
            let n_max = self.banks_max.unwrap_or_else(|| {
                default_max_banks(b.price_money, tax, self.battery_budget_money, n_min)
            });
            if n_max < n_min {
                return Err(InputError::value(
                    "--banks-max",
                    format!("{n_max}: bank {n} needs at least {n_min} banks for the service load"),
                ));
            }
            counts.push((n_min, n_max));
        }
        Grid::new(
            GridSpec {
                banks: names,
                soc_step: self.soc_step,
                soc_low_min: self.soc_low_min,
                soc_low_max: self.soc_low_max,
                soc_high_max: self.soc_high_max,
                bank_counts: counts,
            },
            cat,
        )
    }

    /// Checks the request on its own (before any catalogue): each error names its flag.
    pub fn check(&self) -> Result<(), InputError> {
        for (flag, v) in [
            ("--soc-low-min", self.soc_low_min),
            ("--soc-low-max", self.soc_low_max),
            ("--soc-high-max", self.soc_high_max),
        ] {
            if !(v.is_finite() && (0.0..=1.0).contains(&v)) {
                return Err(InputError::value(
                    flag,
                    format!("expected a state of charge in [0, 1], found {v}"),
                ));
            }
        }
        if self.soc_low_min > self.soc_low_max {
            return Err(InputError::value(
                "--soc-low-min",
                format!(
                    "expected at most --soc-low-max ({}), found {}: the grid would be empty",
                    self.soc_low_max, self.soc_low_min
                ),
            ));
        }
        if self.soc_high_max < self.soc_low_min + MIN_THRESHOLD_GAP - 1e-9 {
            return Err(InputError::value(
                "--soc-high-max",
                format!(
                    "expected at least --soc-low-min + 0.05 ({}), found {}: the grid would be empty",
                    self.soc_low_min + MIN_THRESHOLD_GAP,
                    self.soc_high_max
                ),
            ));
        }
        let b = self.battery_budget_money;
        if !(b.is_finite() && b >= 0.0) {
            return Err(InputError::value(
                "--battery-budget",
                format!("expected a finite amount ≥ 0 $, found {b}"),
            ));
        }
        if let Some(n) = self.banks_max
            && !(1..=MAX_BANK_COUNT).contains(&n)
        {
            return Err(InputError::value(
                "--banks-max",
                format!("expected a count in [1, {MAX_BANK_COUNT}], found {n}"),
            ));
        }
        let mut seen = std::collections::BTreeSet::new();
        for n in &self.banks {
            if !seen.insert(n) {
                return Err(InputError::value(
                    "--bank",
                    format!("bank {n} is given twice; name each bank once"),
                ));
            }
        }
        Ok(())
    }
}

/// Default largest bank count: what a battery budget buys (at least `n_min`).
/// Capped at [`MAX_BANK_COUNT`] (a free bank gets `n_min + 10`).
pub fn default_max_banks(price_money: f64, tax: f64, budget_money: f64, n_min: u32) -> u32 {
    let per = price_money * (1.0 + tax);
    let n = if per > 0.0 && (budget_money / per).is_finite() {
        (budget_money / per).floor().min(MAX_BANK_COUNT as f64) as u32
    } else {
        n_min.saturating_add(10).min(MAX_BANK_COUNT)
    };
    n.max(n_min)
}
