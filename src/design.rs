//! The design vector and its bounds (docs/model.md §12, thesis §4.3.5).
//!
//! A design is `(bank, n, SOC_low, SOC_high)`: which catalogue bank, how many in parallel,
//! and the two controller thresholds. Bounds: `n ≥ n_min = ⌈P_aux,max/(V_dis·I_dis,max)⌉`,
//! `SOC_low ≥ SOC_floor = 1 − DOD_max`, `SOC_high ≥ SOC_low + 0.05`, `SOC_high ≤ 1`.

use crate::error::InputError;
use crate::params::Catalogue;
use serde::{Deserialize, Serialize};

/// Smallest gap between the two thresholds (thesis §4.3.5).
pub const MIN_THRESHOLD_GAP: f64 = 0.05;

/// One candidate design.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Design {
    /// Index into the catalogue's banks.
    pub bank: usize,
    /// Banks in parallel.
    pub banks: u32,
    /// Low SOC threshold (forced-charge latch set below it).
    pub soc_low: f64,
    /// High SOC threshold (latch cleared at it; opportunistic charging below it).
    pub soc_high: f64,
    /// Generator option: 0 is the vehicle's own generator (`vehicle.generator`); a fleet
    /// study numbers the catalogue generators it offers from 1. A design is evaluated on a
    /// case built with that generator ([`crate::sim::Case::generator_id`]).
    #[serde(default)]
    pub generator: u32,
}

/// A design outside the bounds of docs/model.md §12, naming the bound it breaks.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum OutOfBounds {
    #[error(
        "outside bounds: {banks} banks is fewer than n_min = {min} (the banks needed for the peak service load)"
    )]
    TooFewBanks { banks: u32, min: u32 },
    #[error("outside bounds: {banks} banks is more than the largest count considered, {max}")]
    TooManyBanks { banks: u32, max: u32 },
    #[error("outside bounds: SOC_low {soc_low} is below the SOC floor 1 − DOD_max = {floor}")]
    BelowFloor { soc_low: f64, floor: f64 },
    #[error("outside bounds: SOC_high {soc_high} is above {max}")]
    AboveMax { soc_high: f64, max: f64 },
    #[error("outside bounds: SOC_high {soc_high} is less than SOC_low {soc_low} + the 0.05 gap")]
    GapTooSmall { soc_low: f64, soc_high: f64 },
}

/// Bounds of the design space for one bank.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BankBounds {
    pub min_banks: u32,
    pub max_banks: u32,
    pub soc_low_min: f64,
    pub soc_high_max: f64,
}

impl BankBounds {
    /// Bounds of bank `bank` for a peak service load, with `max_banks` as the upper count.
    pub fn new(cat: &Catalogue, bank: usize, peak_service_w: f64, max_banks: u32) -> BankBounds {
        let b = &cat.bank[bank];
        let min_banks = b.min_banks(peak_service_w);
        BankBounds {
            min_banks,
            max_banks: max_banks.max(min_banks),
            soc_low_min: b.soc_floor(),
            soc_high_max: 1.0,
        }
    }

    /// Largest low threshold that leaves room for the gap.
    pub fn soc_low_max(&self) -> f64 {
        self.soc_high_max - MIN_THRESHOLD_GAP
    }

    /// Whether `d` lies inside the bounds (thresholds with a 1e-9 tolerance).
    pub fn contains(&self, d: &Design) -> bool {
        self.check(d).is_ok()
    }

    /// `Ok` when `d` lies inside the bounds, else the bound it breaks (the first of: bank
    /// count, SOC floor, SOC_high ≤ 1, the 0.05 gap). Written so that NaN thresholds fail.
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    pub fn check(&self, d: &Design) -> Result<(), OutOfBounds> {
        let tol = 1e-9;
        if d.banks < self.min_banks {
            return Err(OutOfBounds::TooFewBanks {
                banks: d.banks,
                min: self.min_banks,
            });
        }
        if d.banks > self.max_banks {
            return Err(OutOfBounds::TooManyBanks {
                banks: d.banks,
                max: self.max_banks,
            });
        }
        if !(d.soc_low >= self.soc_low_min - tol) {
            return Err(OutOfBounds::BelowFloor {
                soc_low: d.soc_low,
                floor: self.soc_low_min,
            });
        }
        if !(d.soc_high <= self.soc_high_max + tol) {
            return Err(OutOfBounds::AboveMax {
                soc_high: d.soc_high,
                max: self.soc_high_max,
            });
        }
        if !(d.soc_high >= d.soc_low + MIN_THRESHOLD_GAP - tol) {
            return Err(OutOfBounds::GapTooSmall {
                soc_low: d.soc_low,
                soc_high: d.soc_high,
            });
        }
        Ok(())
    }

    /// Moves `d` to the nearest point inside the bounds (used by the optimisers' repair).
    pub fn repair(&self, d: &mut Design) {
        d.banks = d.banks.clamp(self.min_banks, self.max_banks);
        d.soc_low = d.soc_low.clamp(self.soc_low_min, self.soc_low_max());
        d.soc_high = d
            .soc_high
            .clamp(d.soc_low + MIN_THRESHOLD_GAP, self.soc_high_max);
    }
}

impl Design {
    /// Parses `BANK:n:SOC_low:SOC_high`, e.g. `EV12_8DA_A:2:0.70:0.75`. The two thresholds
    /// are both fractions or both percent (`70:75`); a pair that mixes them is refused. The
    /// bounds are not checked here ([`BankBounds::check`], [`Design::parse_within`]).
    pub fn parse(spec: &str, cat: &Catalogue) -> Result<Design, InputError> {
        let parts: Vec<&str> = spec.split(':').collect();
        let bad = |what: &str| {
            InputError::value(
                "--design",
                format!(
                    "expected BANK:n:SOC_low:SOC_high (e.g. EV12_8DA_A:2:0.70:0.75); {what} in `{spec}`"
                ),
            )
        };
        if parts.len() != 4 {
            return Err(bad(&format!("found {} fields", parts.len())));
        }
        let bank = cat.index_of(parts[0])?;
        let banks: u32 = parts[1]
            .parse()
            .ok()
            .filter(|n| *n >= 1)
            .ok_or_else(|| bad("n must be a whole number ≥ 1"))?;
        let num = |s: &str, name: &str| -> Result<f64, InputError> {
            s.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| bad(&format!("{name} `{s}` is not a number")))
        };
        let (low, high) = (num(parts[2], "SOC_low")?, num(parts[3], "SOC_high")?);
        // Both thresholds are fractions (0.70) or both percent (70): one unit for the pair,
        // so that `0.5:1.5` is not read as 50 % and 1.5 %.
        let (soc_low, soc_high) = match (low > 1.0, high > 1.0) {
            (false, false) => (low, high),
            (true, true) => (low / 100.0, high / 100.0),
            (l, _) => {
                let (pct, frac) = if l {
                    (("SOC_low", low), ("SOC_high", high))
                } else {
                    (("SOC_high", high), ("SOC_low", low))
                };
                return Err(bad(&format!(
                    "{} {} is above 1, so it reads as a percent, but {} {} is a fraction: give both as fractions (0.70:0.75) or both as percent (70:75)",
                    pct.0, pct.1, frac.0, frac.1
                )));
            }
        };
        for (name, v, typed) in [("SOC_low", soc_low, low), ("SOC_high", soc_high, high)] {
            if !(0.0..=1.0).contains(&v) {
                return Err(bad(&format!(
                    "{name} {typed} is outside 0–1 (or 0–100 as a percent)"
                )));
            }
        }
        if soc_high < soc_low {
            return Err(bad("SOC_high must not be below SOC_low"));
        }
        Ok(Design {
            bank,
            banks,
            soc_low,
            soc_high,
            generator: 0,
        })
    }

    /// Parses a design the user typed for `flag` and checks it against the bounds of its bank
    /// for a peak service load. A design outside them (below the bank's SOC floor, without
    /// the 0.05 gap, fewer banks than n_min) is still a design one may simulate, so it is
    /// returned with a warning that names the bound (the optimisers never propose it).
    pub fn parse_within(
        flag: &str,
        spec: &str,
        cat: &Catalogue,
        peak_service_w: f64,
    ) -> Result<(Design, Option<String>), InputError> {
        let d = Design::parse(spec, cat).map_err(|e| match e {
            InputError::Value { expected, .. } => InputError::value(flag, expected),
            e => e,
        })?;
        let bounds = BankBounds::new(cat, d.bank, peak_service_w, u32::MAX);
        Ok((
            d,
            bounds.check(&d).err().map(|e| {
                format!(
                    "{flag} {spec} is {e}; evaluated all the same (the optimisers never propose it)"
                )
            }),
        ))
    }

    /// `BANK:n:low:high`.
    pub fn label(&self, cat: &Catalogue) -> String {
        format!(
            "{}:{}:{:.4}:{:.4}",
            cat.bank[self.bank].name, self.banks, self.soc_low, self.soc_high
        )
    }
}

/// `count` designs drawn uniformly inside the bounds of random banks (bank counts from
/// `n_min` to `n_min + extra_banks`), deterministic for `seed` (benchmarks, tests).
pub fn random_designs(
    cat: &Catalogue,
    peak_service_w: f64,
    count: usize,
    extra_banks: u32,
    seed: u64,
) -> Vec<Design> {
    use rand::{Rng, SeedableRng};
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    (0..count)
        .map(|_| {
            let bank = rng.random_range(0..cat.bank.len());
            let bb = BankBounds::new(cat, bank, peak_service_w, u32::MAX);
            let banks = bb.min_banks + rng.random_range(0..=extra_banks);
            let soc_low =
                bb.soc_low_min + rng.random::<f64>() * (bb.soc_low_max() - bb.soc_low_min);
            let soc_high = soc_low
                + MIN_THRESHOLD_GAP
                + rng.random::<f64>() * (bb.soc_high_max - soc_low - MIN_THRESHOLD_GAP);
            Design {
                bank,
                banks,
                soc_low,
                soc_high,
                generator: 0,
            }
        })
        .collect()
}
