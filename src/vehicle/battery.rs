//! Battery: catalogue banks, packs of parallel banks and the Rint model
//! (docs/model.md §8, thesis eqs. 3-37…3-42).
//!
//! A bank is one catalogue entry (a 12 V block or a 4-series cell string); a pack is `n`
//! banks in parallel: `R = R_bank/n`, `Q = n·Q_bank`, `V_oc(SOC) = V_nom·ocv_norm(SOC)`.

use crate::table::{Table, UniformTable};
use serde::{Deserialize, Serialize};

/// A battery chemistry: normalised open-circuit-voltage curve and RAPS accessories.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Chemistry {
    /// Nominal voltage of the OCV table, V (lead-acid 12, LiFePO4 13.2).
    pub nominal_v: f64,
    /// OCV breakpoints: state of charge 0…1.
    pub ocv_soc: Vec<f64>,
    /// OCV at those states of charge, V (for a bank of `nominal_v`).
    pub ocv_v: Vec<f64>,
    /// Price of the accessories (charger, management, wiring), in the run's money
    /// (the shipped catalogue: CAD-2016; see `economics.hardware_price_factor`).
    #[serde(alias = "accessories_usd")]
    pub accessories_money: f64,
    /// Mass of the accessories, kg.
    pub accessories_kg: f64,
    /// Cycle-life curve: depths of discharge `DOD = 1 − SOC` at the bottom of a daily cycle,
    /// ascending in (0, 1] (docs/model.md §11). Empty: no cycle-life data.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub cycle_life_dod: Vec<f64>,
    /// Cycles to end of life (80 % of rated capacity) at those depths.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub cycle_life: Vec<f64>,
    /// Calendar life, years: the pack is replaced after this long however little it cycles.
    /// Absent: no calendar limit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub calendar_life_years: Option<f64>,
}

/// Most cycle-life breakpoints accepted.
pub const MAX_LIFE_BREAKPOINTS: usize = 16;

impl Chemistry {
    /// Whether the chemistry has a cycle-life curve.
    pub fn has_cycle_life(&self) -> bool {
        !self.cycle_life_dod.is_empty()
    }

    /// Life throughput in equivalent full cycles for daily cycles to depth `dod`:
    /// `Φ(D) = N(D)·D`, with `D` clamped to the curve's depths (docs/model.md §11); `None`
    /// without a curve.
    pub fn life_throughput_efc(&self, dod: f64) -> Option<f64> {
        let xs = &self.cycle_life_dod;
        if xs.is_empty() {
            return None;
        }
        let d = dod.clamp(xs[0], xs[xs.len() - 1]);
        Some(crate::table::interp(xs, &self.cycle_life, d) * d)
    }
}

/// One catalogue battery bank (Tables 3-1, 4-3).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bank {
    /// Catalogue name, e.g. `EV12_8DA_A`.
    pub name: String,
    /// Key into the chemistry table (`lead_acid`, `lfp`).
    pub chemistry: String,
    /// Nominal voltage V_nom, V.
    pub nominal_v: f64,
    /// Capacity Q_bank, Ah.
    pub capacity_ah: f64,
    /// Mass, kg.
    pub mass_kg: f64,
    /// Price per bank before tax (the shipped catalogue: CAD-2016).
    #[serde(alias = "price_usd")]
    pub price_money: f64,
    /// Maximum depth of discharge for a 5-year life (SOC floor = 1 − DOD_max).
    pub dod_max: f64,
    /// Maximum continuous discharge current, A (Table 4-3).
    pub discharge_current_a: f64,
    /// Voltage at that discharge current, V (Table 4-3).
    pub discharge_voltage_v: f64,
    /// Internal resistance R_bank, Ω.
    pub resistance_ohm: f64,
    /// Charging voltage V_charge, V (plug-in energy, eq. 4-4).
    pub charge_voltage_v: f64,
    /// Maximum charging current I_chg,max, A.
    pub charge_current_a: f64,
}

impl Bank {
    /// SOC floor `1 − DOD_max` (docs/model.md §11).
    pub fn soc_floor(&self) -> f64 {
        1.0 - self.dod_max
    }

    /// Fewest banks that carry the peak service load:
    /// `n_min = ⌈P_aux,max/(V_dis·I_dis,max)⌉` (Table 4-3), at least 1; `None` when that is
    /// not a number or more than [`MAX_BANK_COUNT`] (a unit mistake, never a design). Computed
    /// in floating point, so it never wraps or saturates.
    pub fn checked_min_banks(&self, peak_service_w: f64) -> Option<u32> {
        let per_bank = self.discharge_voltage_v * self.discharge_current_a;
        let n = ((peak_service_w / per_bank) - 1e-9).ceil().max(1.0);
        (n.is_finite() && n <= MAX_BANK_COUNT as f64).then_some(n as u32)
    }

    /// [`Bank::checked_min_banks`] for inputs already checked (the sweep grid and the study
    /// check it first); [`MAX_BANK_COUNT`] + 1 when it has no valid value.
    pub fn min_banks(&self, peak_service_w: f64) -> u32 {
        self.checked_min_banks(peak_service_w)
            .unwrap_or(MAX_BANK_COUNT + 1)
    }
}

/// Most banks in parallel raps considers in a design.
pub const MAX_BANK_COUNT: u32 = 10_000;

/// Finest OCV grid: 1000 intervals (breakpoints at 0.001 SOC resolution are exact).
pub const OCV_MAX_INTERVALS: usize = 1000;

/// A pack of `n` identical banks in parallel, resolved to the numbers the step uses.
#[derive(Debug, Clone, PartialEq)]
pub struct Pack {
    pub banks: u32,
    /// Pack resistance `R_bank/n`, Ω.
    pub resistance_ohm: f64,
    /// Pack capacity `n·Q_bank`, Ah.
    pub capacity_ah: f64,
    /// Pack charge-current limit `n·I_chg,max`, A.
    pub charge_current_max_a: f64,
    /// Loss at the charge-current limit `R·I_chg,max²` (pack), W.
    pub charge_loss_w: f64,
    /// Pack discharge-current limit `n·I_dis,max`, A.
    pub discharge_current_max_a: f64,
    /// Open-circuit voltage of the pack by SOC (the chemistry's curve scaled to V_nom), on a
    /// uniform SOC grid over [0, 1] holding every breakpoint (lead-acid 0.1, LiFePO4 0.05).
    pub ocv: UniformTable,
    /// SOC floor `1 − DOD_max`.
    pub soc_floor: f64,
    /// Charging voltage, V.
    pub charge_voltage_v: f64,
}

impl Pack {
    /// Builds the pack of `banks` parallel `bank`s of chemistry `chem`.
    pub fn new(bank: &Bank, chem: &Chemistry, banks: u32) -> Pack {
        let n = banks as f64;
        let curve = Table {
            x: chem.ocv_soc.clone(),
            y: chem
                .ocv_v
                .iter()
                .map(|v| v * bank.nominal_v / chem.nominal_v)
                .collect(),
        };
        let ocv = UniformTable::resample(&curve, 0.0, 1.0, OCV_MAX_INTERVALS);
        Pack {
            banks,
            resistance_ohm: bank.resistance_ohm / n,
            capacity_ah: bank.capacity_ah * n,
            charge_current_max_a: bank.charge_current_a * n,
            charge_loss_w: bank.resistance_ohm / n * (bank.charge_current_a * n).powi(2),
            discharge_current_max_a: bank.discharge_current_a * n,
            ocv,
            soc_floor: bank.soc_floor(),
            charge_voltage_v: bank.charge_voltage_v,
        }
    }

    /// Open-circuit voltage at `soc`, V.
    #[inline]
    pub fn ocv_v(&self, soc: f64) -> f64 {
        self.ocv.eval(soc)
    }

    /// Charge acceptance: the largest battery power the pack takes at `v_oc`,
    /// `V_oc·I_chg,max + R·I_chg,max²` (pack values), W; 0 at or above `soc_max`.
    #[inline]
    pub fn charge_acceptance_w(&self, v_oc: f64, soc: f64, soc_max: f64) -> f64 {
        if soc >= soc_max {
            0.0
        } else {
            v_oc * self.charge_current_max_a + self.charge_loss_w
        }
    }

    /// Overnight plug-in energy for `soc_charge`, kWh: `SOC_charge·Q·V_charge/1000/η_charger`
    /// (eq. 4-4, docs/model.md §10).
    pub fn plug_in_kwh(&self, soc_charge: f64, charger_efficiency: f64) -> f64 {
        soc_charge * self.capacity_ah * self.charge_voltage_v / 1000.0 / charger_efficiency
    }
}

/// Battery current for desired battery power `p_b_w` (charge positive), eq. (3-38):
/// the root nearer the ideal current (3-40), written `I = 2P/(V + √(V² + 4RP))` so it is
/// stable for small R. Returns `(current_a, infeasible)`: when the discriminant is negative
/// the pack cannot deliver `p_b_w`; the current is then the maximum-power current `−V/(2R)`.
#[inline]
pub fn rint_current(v_oc: f64, resistance_ohm: f64, p_b_w: f64) -> (f64, bool) {
    let disc = v_oc * v_oc + 4.0 * resistance_ohm * p_b_w;
    if disc < 0.0 {
        (-v_oc / (2.0 * resistance_ohm), true)
    } else {
        (2.0 * p_b_w / (v_oc + disc.sqrt()), false)
    }
}
