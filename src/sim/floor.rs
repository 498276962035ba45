//! A floor under the day's fuel of every RAPS design of a given total mass (docs/model.md,
//! "Bounds for the certified fleet search"): [`fuel_floor_l`].
//!
//! The floor runs the step of [`super::raps::step`] with the design's choices taken at their
//! cheapest, step by step:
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
//! fuel of every design with this mass exactly, not merely up to rounding. `tests/it/fleet_search.rs`
//! checks it against random designs.

use super::Case;
use super::raps::fmin;
use super::steps::kickdown;

/// A lower bound on [`super::DayTotals::fuel_l`] of every design whose total mass
/// ([`super::DesignModel::mass_kg`]) is `mass_kg`, on `case`'s day, L.
pub fn fuel_floor_l(case: &Case, mass_kg: f64) -> f64 {
    let veh = &case.params.vehicle;
    let dt = case.dt_s;
    let idle = &case.idle_op;
    let idle_l = idle.fuel_l_per_nm * (idle.t_res + idle.t_loss);
    let mut fuel = 0.0;
    for sp in &case.steps {
        let step_l = if !sp.moving {
            if sp.delay_idle {
                let op = &sp.op;
                fmin(idle_l, op.fuel_l_per_nm * (op.t_res + op.t_loss))
            } else {
                0.0
            }
        } else {
            let f = mass_kg * sp.c_mass + sp.c_0;
            let op = &sp.op;
            if f < 0.0 {
                let t_base = f * op.k_brake + op.t_res;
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
                    op.fuel_l_per_nm * (t_base + op.t_loss)
                } else {
                    0.0
                }
            }
        };
        fuel += step_l;
    }
    fuel
}
