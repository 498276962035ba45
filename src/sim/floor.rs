//! Floors under a day's use of fuel and plug-in energy by every RAPS design of a given total
//! mass and pack (docs/model.md, "Bounds for the certified fleet search"): [`day_floor`] and
//! [`fuel_floor_l`] at a mass, [`feasible_usage_floors`] for a pack on a feasible day.
//!
//! **The fuel floor** runs the step of [`super::raps::step`] with the design's choices taken
//! at their cheapest, step by step:
//!
//! - **stopped, past the shutdown delay:** the engine may be off, so 0;
//! - **stopped, inside the delay:** the engine runs at ω_idle (not latched) or at the charging
//!   idle speed (latched) with `T_E = T_res + P_e·T/W ≥ T_res`: the smaller of the two with
//!   `P_e = 0`;
//! - **braking:** `T_E = T_base` when `T_base > 0` (no regen then, under either regen rule), and
//!   no fuel otherwise: design-independent at a given mass;
//! - **traction:** the same kickdown as the step, then `T_E = T_base + P_e·T/W ≥ T_base`;
//! - **restarts:** at least 0.
//!
//! Each step's term is computed with the same float64 operations as the step's own fuel for
//! that choice and is ≤ it (the step adds non-negative torque and restart litres to the same
//! expression), and rounded addition in step order is monotone, so the floor is ≤ the day's
//! fuel of every design with this mass exactly, not merely up to rounding.
//!
//! **The energy balance.** The pack feeds the whole service load (`P_b = η_PE·P_e − P_aux`,
//! engine on or off); what it gets back comes from regen (at most `min(P_max, |F|·k_regen)`
//! per braking step, and the braking surplus under `surplus`), from engine charging (each W
//! of `P_e` costs `fuel_l_per_nm·nm_per_w` litres on top of the fuel floor's term, at least
//! the day's smallest such marginal) and from the overnight plug-in (eq. 4-4). The same
//! [`day_floor`] pass sums the regen ceiling and the service load and finds that marginal;
//! [`feasible_usage_floors`] turns them into the (fuel, plug-in) pairs between which every
//! feasible design's usage lies ([`UsageFloor`]). `tests/it/fleet_search.rs` checks both
//! against random designs.

use super::raps::fmin;
use super::steps::kickdown;
use super::{Case, DesignModel, SOC_FLOOR_ALLOWANCE};
use crate::sim::raps::fmax;

/// The design-independent sums of [`day_floor`] at one total mass.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DayFloor {
    /// The fuel floor, L (see the module documentation).
    pub fuel_l: f64,
    /// Σ over braking steps above the regen speed of the most regen power the generator can
    /// give there, W·steps (the step's own expression without the pack's acceptance).
    pub regen_w_steps: f64,
    /// Σ P_aux over the steps, W·steps.
    pub service_w_steps: f64,
    /// The smallest litres per W·step of engine-charging power on top of the fuel floor's
    /// term, over every step where the engine can charge (0 where some step charges free).
    pub charge_l_per_w_step: f64,
    /// Every step's service load is ≥ 0 (the energy balance needs it).
    pub service_nonnegative: bool,
}

/// A lower bound on [`super::DayTotals::fuel_l`] of every design whose total mass
/// ([`super::DesignModel::mass_kg`]) is `mass_kg`, on `case`'s day, L.
pub fn fuel_floor_l(case: &Case, mass_kg: f64) -> f64 {
    day_floor(case, mass_kg, f64::INFINITY).fuel_l
}

/// The fuel floor and the energy-balance sums at total mass `mass_kg` on `case`'s day, with
/// the regen ceiling capped by what the pack can take: `accept_max_w` at least its charge
/// acceptance at every SOC of the day ([`acceptance_ceiling_w`]; ∞ for no cap).
pub fn day_floor(case: &Case, mass_kg: f64, accept_max_w: f64) -> DayFloor {
    let inv_eta_pe = 1.0 / veh_eta_pe(case);
    let veh = &case.params.vehicle;
    let dt = case.dt_s;
    let surplus = veh.control.regen_rule == crate::vehicle::RegenRule::Surplus;
    let idle = &case.idle_op;
    let idle_l = idle.fuel_l_per_nm * (idle.t_res + idle.t_loss);
    // Litres per W·step of engine charging at `op` (∞ where the generator cannot charge).
    let marginal = |op: &super::steps::OperatingPoint| {
        if op.k_head > 0.0 {
            op.fuel_l_per_nm * op.nm_per_w
        } else {
            f64::INFINITY
        }
    };
    let mut fuel = 0.0;
    let mut regen = 0.0;
    let mut service = 0.0;
    let mut m_min = f64::INFINITY;
    let mut service_nonnegative = true;
    for sp in &case.steps {
        service += sp.p_aux_w;
        service_nonnegative &= sp.p_aux_w >= 0.0;
        let step_l = if !sp.moving {
            let op = &sp.op;
            if sp.delay_idle {
                // Latched at `op` or idling at ω_idle: either base ≥ the min, + P_e·marginal.
                m_min = fmin(m_min, fmin(marginal(op), marginal(idle)));
                fmin(idle_l, op.fuel_l_per_nm * (op.t_res + op.t_loss))
            } else {
                // Off, or latched at `op`: φ(T_res + T_L) + P_e·marginal ≥ P_e·marginal when
                // T_res + T_L ≥ 0.
                let m = if op.t_res + op.t_loss >= 0.0 {
                    marginal(op)
                } else {
                    0.0
                };
                m_min = fmin(m_min, m);
                0.0
            }
        } else {
            let f = mass_kg * sp.c_mass + sp.c_0;
            let op = &sp.op;
            if f < 0.0 {
                let t_base = f * op.k_brake + op.t_res;
                if sp.regen_speed {
                    // The step's p_cap, (acceptance + P_aux)/η_PE, with the acceptance at
                    // its ceiling: monotone operations, so ≥ the step's own.
                    let p_cap = (accept_max_w + sp.p_aux_w) * inv_eta_pe;
                    let offered = fmin(fmin(op.p_gen_max, -f * sp.k_regen), p_cap);
                    let p = if surplus {
                        fmax(fmin(offered, op.k_head * fmax(-t_base, 0.0)), 0.0)
                    } else {
                        fmax(offered, 0.0)
                    };
                    regen += p;
                }
                if t_base > 0.0 {
                    op.fuel_l_per_nm * (t_base + op.t_loss)
                } else {
                    0.0
                }
            } else {
                let mut t_base = f * op.k_trac + op.t_res;
                let kicked;
                let mut op = op;
                if sp.gear > 1 && t_base > op.t_max {
                    (_, kicked, t_base) = kickdown(veh, sp, f, 0.0, dt);
                    op = &kicked;
                }
                if t_base > 0.0 {
                    m_min = fmin(m_min, marginal(op));
                    op.fuel_l_per_nm * (t_base + op.t_loss)
                } else {
                    // T_E may stay ≤ 0 while charging: no fuel, so charging is free here.
                    if op.k_head > 0.0 {
                        m_min = 0.0;
                    }
                    0.0
                }
            }
        };
        fuel += step_l;
    }
    DayFloor {
        fuel_l: fuel,
        regen_w_steps: regen,
        service_w_steps: service,
        charge_l_per_w_step: if m_min.is_finite() {
            fmax(m_min, 0.0)
        } else {
            0.0
        },
        service_nonnegative,
    }
}

/// `x > 0` (false for NaN).
fn positive(x: f64) -> bool {
    x > 0.0
}

fn veh_eta_pe(case: &Case) -> f64 {
    case.params.vehicle.control.power_electronics_efficiency
}

/// The least and greatest OCV knot of `model.pack` over the SOC range a feasible day stays
/// in, `[SOC_floor − 0.01, max(SOC_0, SOC_max)]` (each interpolated value lies between its
/// interval's knots); `None` where that range reaches 0 or below (the clamp at 0 could raise
/// the SOC) or the OCV is not positive.
pub fn feasible_ocv_range(case: &Case, model: &DesignModel) -> Option<(f64, f64)> {
    let ctl = &case.params.vehicle.control;
    let pack = &model.pack;
    let lowest = pack.soc_floor - SOC_FLOOR_ALLOWANCE;
    if !positive(lowest) {
        return None;
    }
    let top = fmax(ctl.soc_initial, ctl.soc_max);
    let t = &pack.ocv;
    let n = t.y.len() - 1;
    let knot = |x: f64, up: bool| {
        let u = ((x - t.x0) * t.inv_h).clamp(0.0, n as f64);
        (if up { u.ceil() } else { u.floor() }) as usize
    };
    let (lo_k, hi_k) = (knot(lowest, false).min(n), knot(top, true).min(n));
    let (mut v_lo, mut v_hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for &y in &t.y[lo_k..=hi_k.max(lo_k)] {
        v_lo = v_lo.min(y);
        v_hi = v_hi.max(y);
    }
    (v_lo > 0.0 && v_hi.is_finite()).then_some((v_lo, v_hi))
}

/// A ceiling on `model.pack`'s charge acceptance (`V_oc·I_chg,max + R·I_chg,max²`) at every
/// SOC of a feasible day, W (∞ where [`feasible_ocv_range`] is `None`).
pub fn acceptance_ceiling_w(case: &Case, model: &DesignModel) -> f64 {
    match feasible_ocv_range(case, model) {
        Some((_, v_hi)) => {
            let p = &model.pack;
            v_hi * (1.0 + RELATIVE_MARGIN) * p.charge_current_max_a + p.charge_loss_w
        }
        None => f64::INFINITY,
    }
}

/// A (fuel, plug-in) point of [`feasible_usage_floors`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UsageFloor {
    pub fuel_l: f64,
    pub plug_in_kwh: f64,
}

/// Relative margin on the balance's coefficients, the fuel and the plug-in energy: above
/// the rounding of `n` steps (`n·ε`, ε = 2⁻⁵³) for days of up to 10⁶ steps.
pub const RELATIVE_MARGIN: f64 = 1e-9;
/// Absolute margin on the SOC balance: above its rounding over up to 10⁶ steps (each step
/// rounds `soc + ΔSOC` once, ≤ ε at SOC ≤ 1, and the balance's own sums).
pub const SOC_MARGIN: f64 = 1e-8;

/// Two (fuel, plug-in) points such that the usage `(F, P)` of every design with pack
/// `model.pack` and total mass `model.mass_kg` (the mass of `floor`) that is **feasible on
/// the day** satisfies `J(F, P) ≥ min(J(a), J(b))` for every objective `J` affine and
/// nondecreasing in the day's fuel and plug-in energy (docs/model.md, "Bounds for the
/// certified fleet search"). `floor` must be [`day_floor`]'s at the design's mass with at
/// most [`acceptance_ceiling_w`]'s cap. `None` where the balance does not apply (a negative
/// service load, a SOC floor at or below the allowance, a pack without charge).
///
/// With `X` the engine-charging energy (W·steps), the day's fuel is at least
/// `F0 + m·X` and its SOC at the end at most `SOC_0 + s·(a·η_PE·(R + X) − b·A)` (`s` the
/// SOC per A·step, `a = max(η_c/V_lo, 1/V_hi)`, `b = min(η_c/V_lo, 1/V_hi)` over the OCV
/// of the SOC range a feasible day stays in, `R` the regen ceiling, `A` the service load):
/// each step's ΔSOC is `≤ s·η_c·P_b/V_oc` when charging and `≤ s·P_b/V_oc` when not, since
/// `P_b = V_oc·I + R·I²`. The plug-in energy is `K·max(0, target − SOC_end)` and feasibility
/// keeps `SOC_end ≥ SOC_floor − 0.01`, so `X ≥ X_min`; J along that is convex piecewise
/// linear in `X`, lowest at `X_min` or where the plug-in reaches 0.
pub fn feasible_usage_floors(
    case: &Case,
    floor: &DayFloor,
    model: &DesignModel,
) -> Option<[UsageFloor; 2]> {
    let ctl = &case.params.vehicle.control;
    let pack = &model.pack;
    let lowest = pack.soc_floor - SOC_FLOOR_ALLOWANCE;
    let soc_0 = ctl.soc_initial;
    let s = model.soc_per_amp_step;
    if !floor.service_nonnegative || !positive(s) || !s.is_finite() {
        return None;
    }
    let (v_lo, v_hi) = feasible_ocv_range(case, model)?;
    let eta_c = ctl.coulombic_efficiency;
    let eta_pe = ctl.power_electronics_efficiency;
    if !positive(eta_pe) || !positive(eta_c) {
        return None;
    }
    let up = 1.0 + RELATIVE_MARGIN;
    let down = 1.0 - RELATIVE_MARGIN;
    let (charge, discharge) = (eta_c / v_lo, 1.0 / v_hi);
    let a = charge.max(discharge) * up;
    let b = charge.min(discharge) * down;
    let m = floor.charge_l_per_w_step * down;
    // SOC at the end ≤ SOC_0 + s·(a·η_PE·(R + X) − b·A) + SOC_MARGIN.
    let gain = s * a * eta_pe;
    let base_end = soc_0 + s * (a * eta_pe * floor.regen_w_steps - b * floor.service_w_steps);
    let econ = &case.params.economics;
    // kWh per unit of SOC charged (eq. 4-4).
    let k = pack.capacity_ah * pack.charge_voltage_v / 1000.0 / econ.charger_efficiency;
    if !positive(k) || !k.is_finite() || !positive(gain) {
        return None;
    }
    // X ≥ X_min: SOC_end ≥ lowest.
    let x_min = fmax((lowest - SOC_MARGIN - base_end) / gain, 0.0);
    // The deficit target − SOC_end ≥ d0 − gain·X.
    let d0 = ctl.plug_in_target_soc - base_end - SOC_MARGIN;
    let x_zero = fmax(d0 / gain, x_min);
    let at = |x: f64| UsageFloor {
        fuel_l: (floor.fuel_l + m * x) * down,
        plug_in_kwh: fmax(d0 - gain * x, 0.0) * k * down,
    };
    Some([at(x_min), at(x_zero)])
}
