//! The RAPS van's day: the step in docs/model.md order (§8 battery, §9 controller), float64.
//!
//! This is the reference every other path is checked against. The WGSL kernel
//! (`shaders/evaluate.wgsl`, fn `step`) follows [`step`] line for line with the same names,
//! and its loop state `DesignStateGpu` mirrors [`DesignState`]; change both together.
//!
//! The energy ledger (docs/model.md §16) is a compile-time choice: `step::<true, _>`
//! accumulates [`LedgerSums`], `step::<false, _>` compiles without them, so the optimisers do
//! not pay for the ledger (the kernel has the same switch as the override constant `LEDGER`).

use super::ledger::{Ledger, LedgerSums};
use super::steps::{OperatingPoint, StepPoint, kickdown};
use super::trace::{GenMode, Observer, TraceRow};
use super::{Case, DayTotals, DesignModel, flag};
use crate::vehicle::RegenRule;
use crate::vehicle::battery::rint_current;
use crate::vehicle::controller::update_latch;

/// `min` of two finite numbers (a plain comparison, as WGSL's `min` on finite values).
#[inline(always)]
pub fn fmin(a: f64, b: f64) -> f64 {
    if a < b { a } else { b }
}

/// `max` of two finite numbers.
#[inline(always)]
pub fn fmax(a: f64, b: f64) -> f64 {
    if a > b { a } else { b }
}

/// Engine-charging power: `min(P_max(ω_G), P_cap, η_G·η_link·(T_max − T_base)·ω_E)`, ≥ 0.
#[inline(always)]
pub fn engine_charge_power(op: &OperatingPoint, t_base: f64, p_cap: f64) -> f64 {
    fmax(
        fmin(fmin(op.p_gen_max, p_cap), op.k_head * (op.t_max - t_base)),
        0.0,
    )
}

/// Design-independent constants of the step, read once per day.
#[derive(Debug, Clone, Copy)]
pub struct StepConsts<'a> {
    pub veh: &'a crate::vehicle::Vehicle,
    pub dt: f64,
    pub soc_max: f64,
    pub eta_pe: f64,
    /// `1/η_PE`.
    pub inv_eta_pe: f64,
    pub eta_c: f64,
    pub eff_min: f64,
    /// The Willans slope `e` of `η_E = e·T/(T + T_L)` (`Engine::efficiency_with_loss`),
    /// which the vector path and the kernel evaluate inline.
    pub willans_e: f64,
    /// `control.regen_rule` is `surplus`.
    pub regen_surplus: bool,
    /// The engine idling at ω_idle with no drive torque (stop delay, docs/model.md §9).
    pub idle: &'a OperatingPoint,
    /// Litres of one restart: `restart_idle_s` of warm-idle fuel,
    /// `t_restart·fuel_l_per_nm(ω_idle)·(T_res + T_L)/dt`.
    pub restart_l: f64,
}

impl<'a> StepConsts<'a> {
    pub fn of(case: &'a Case) -> StepConsts<'a> {
        let veh = &case.params.vehicle;
        let ctl = &veh.control;
        StepConsts {
            veh,
            dt: case.dt_s,
            soc_max: ctl.soc_max,
            eta_pe: ctl.power_electronics_efficiency,
            inv_eta_pe: 1.0 / ctl.power_electronics_efficiency,
            eta_c: ctl.coulombic_efficiency,
            eff_min: ctl.efficient_engine_min,
            willans_e: veh.engine.willans_e,
            regen_surplus: ctl.regen_rule == RegenRule::Surplus,
            idle: &case.idle_op,
            restart_l: case.restart_litres(),
        }
    }
}

/// The state a design carries from step to step. WGSL twin: `DesignStateGpu`.
#[derive(Debug, Clone, Copy)]
pub struct DesignState {
    pub soc: f64,
    pub latched: bool,
    /// The engine ran in the previous step (true before the first: the day begins running).
    pub was_on: bool,
    /// Steps with the engine running (it is off only at stops without the latch, after the
    /// shutdown delay).
    pub engine_on_steps: u32,
    pub tot: DayTotals,
    /// Energy-ledger sums (left at zero by `step::<false, _>`).
    pub ledger: LedgerSums,
}

impl DesignState {
    pub fn start(case: &Case) -> DesignState {
        let soc = case.params.vehicle.control.soc_initial;
        DesignState {
            soc,
            latched: false,
            was_on: true,
            engine_on_steps: 0,
            tot: DayTotals::start(soc),
            ledger: LedgerSums::default(),
        }
    }

    /// The day's totals once every step is done (with the design-independent service energy
    /// of the case).
    pub fn finish(mut self, case: &Case) -> DayTotals {
        self.tot.soc_final = self.soc;
        self.tot.service_j = case.service_j;
        self.tot.engine_on_s = self.engine_on_steps as f64 * case.dt_s;
        self.tot.idle_avoided_s =
            (case.steps.len() as u32 - self.engine_on_steps) as f64 * case.dt_s;
        self.tot
    }
}

/// One step `k` (0-based) of one design: controller, engine, generator, battery, sums; with
/// `LEDGER`, the energy-ledger sums too.
#[inline(always)]
// long: the model's step kept whole so that eval/simd/step.rs and shaders/evaluate.wgsl mirror it
// line by line.
pub fn step<const LEDGER: bool, O: Observer>(
    c: &StepConsts,
    d: &DesignModel,
    sp: &StepPoint,
    k: usize,
    st: &mut DesignState,
    obs: &mut O,
) {
    let StepConsts {
        veh,
        dt,
        soc_max,
        eta_pe,
        inv_eta_pe,
        eta_c,
        eff_min,
        // `Engine::efficiency_with_loss` reads the same e from the vehicle.
        willans_e: _,
        regen_surplus,
        idle,
        restart_l,
    } = *c;
    let pack = &d.pack;
    let r = pack.resistance_ohm;
    let soc_per_as = d.soc_per_amp_step;
    let soc = st.soc;
    // §9: controller state at the start of the step.
    let latched = update_latch(st.latched, soc, d.soc_low, d.soc_high);
    st.latched = latched;
    let v_oc = pack.ocv_v(soc);
    let p_aux = sp.p_aux_w;
    // §9: the generator feeds the service load; the pack takes what it accepts.
    let p_cap = (pack.charge_acceptance_w(v_oc, soc, soc_max) + p_aux) * inv_eta_pe;

    let kicked;
    let mut op = &sp.op;
    let mut gear = sp.gear;
    let mut p_e = 0.0;
    let mut mode = GenMode::Off;
    let mut engine_on = true;
    let mut t_e = 0.0;
    let mut fuel_l = 0.0;
    let mut f = 0.0;
    // Regen whose shaft torque stays out of the crankshaft balance (`wheel_only`).
    let mut free_shaft = false;
    if !sp.moving {
        gear = 0;
        if latched {
            // Stopped and latched: charging idle, T_E = T_res + T_gen.
            p_e = engine_charge_power(op, op.t_res, p_cap);
        } else if sp.delay_idle {
            // Stopped inside the shutdown delay: idling, the engine-on charge rule (not
            // latched: only an efficient engine below SOC_high charges).
            op = idle;
            let efficient = veh.engine.efficiency_with_loss(op.t_res, op.t_loss) >= eff_min;
            if soc < d.soc_high && efficient {
                p_e = engine_charge_power(op, op.t_res, p_cap);
            }
        } else {
            // Stopped, not latched, past the delay: engine off, the pack feeds the service load.
            engine_on = false;
        }
        if engine_on {
            if p_e > 0.0 {
                mode = GenMode::Engine;
            }
            t_e = op.t_res + p_e * op.nm_per_w;
            fuel_l = op.fuel_l_per_nm * (t_e + op.t_loss);
        }
    } else {
        f = d.mass_kg * sp.c_mass + sp.c_0;
        if f < 0.0 {
            // Braking: no engine charging; regen above the speed threshold below SOC_max.
            let t_base = f * op.k_brake + op.t_res;
            t_e = t_base;
            if sp.regen_speed && soc < soc_max {
                let offered = fmin(fmin(op.p_gen_max, -f * sp.k_regen), p_cap);
                if regen_surplus {
                    // Only the braking surplus after T_res: T_E = T_base + T_gen ≤ 0.
                    p_e = fmax(fmin(offered, op.k_head * fmax(-t_base, 0.0)), 0.0);
                } else {
                    p_e = fmax(offered, 0.0);
                }
                if p_e > 0.0 {
                    mode = GenMode::Regen;
                    if regen_surplus {
                        // `fmin` keeps the rounding of P_e·nm_per_w from making T_E > 0.
                        t_e = fmin(t_base + p_e * op.nm_per_w, 0.0);
                    } else {
                        free_shaft = true;
                    }
                }
            }
        } else {
            let mut t_base = f * op.k_trac + op.t_res;
            if gear > 1 && t_base > op.t_max {
                let k;
                (gear, k, t_base) = kickdown(veh, sp, f, 0.0, dt);
                kicked = k;
                op = &kicked;
            }
            if t_base > op.t_max {
                st.tot.overload_steps += 1;
            }
            let efficient = veh.engine.efficiency_with_loss(t_base, op.t_loss) >= eff_min;
            if latched || (soc < d.soc_high && efficient) {
                p_e = engine_charge_power(op, t_base, p_cap);
            }
            if p_e > 0.0 {
                mode = GenMode::Engine;
            }
            t_e = t_base + p_e * op.nm_per_w;
        }
        if t_e > 0.0 {
            fuel_l = op.fuel_l_per_nm * (t_e + op.t_loss);
        }
    }

    // §8: battery.
    let p_b = eta_pe * p_e - p_aux;
    let (i, no_root) = rint_current(v_oc, r, p_b);
    let over_current = i < -pack.discharge_current_max_a;
    let charge = if i > 0.0 { i * eta_c } else { i };
    let soc_raw = soc + charge * soc_per_as;
    let soc_next = fmin(fmax(soc_raw, 0.0), soc_max);

    let tot = &mut st.tot;
    let mut flags = 0u32;
    if no_root {
        flags |= flag::NO_ROOT;
        tot.no_root_steps += 1;
    } else {
        tot.loss_j += r * i * i * dt;
    }
    if over_current {
        flags |= flag::OVER_CURRENT;
        tot.over_current_steps += 1;
    }
    tot.stored_j += v_oc * i * dt;
    tot.soc_throughput += (soc_next - soc).abs();
    // §9: a restart burns `restart_idle_s` of idle fuel.
    if engine_on && !st.was_on {
        fuel_l += restart_l;
        tot.restarts += 1;
    }
    st.was_on = engine_on;
    tot.fuel_l += fuel_l;
    match mode {
        GenMode::Regen => tot.regen_j += p_e * dt,
        GenMode::Engine => tot.engine_charge_j += p_e * dt,
        GenMode::Off => {}
    }
    st.engine_on_steps += engine_on as u32;
    if soc_next != soc_raw {
        tot.clamped_steps += 1;
    }
    // §16: energy ledger.
    if LEDGER {
        let l = &mut st.ledger;
        if engine_on {
            let t_free = if free_shaft { p_e * op.nm_per_w } else { 0.0 };
            l.engine(
                op.omega_e * dt,
                t_e,
                t_free,
                op.t_loss,
                !sp.moving || t_e > 0.0,
            );
        }
        if sp.moving {
            l.wheels(f * sp.v_mean_mps * dt);
        }
        if p_e > 0.0 {
            l.generator(op, p_e, dt);
        }
        l.battery(
            p_b,
            i,
            no_root,
            v_oc,
            r,
            eta_c,
            dt,
            [soc, soc_raw, soc_next],
        );
    }
    obs.step(&TraceRow {
        k: k + 1,
        t_s: k as f64 * dt,
        speed_mps: sp.v_mean_mps,
        gear,
        omega_e: if engine_on { op.omega_e } else { 0.0 },
        t_e,
        engine_on,
        fuel_lps: fuel_l / dt,
        p_gen_w: p_e,
        mode,
        p_aux_w: p_aux,
        i_a: i,
        soc: soc_next,
        latched,
        flags,
    });
    st.soc = soc_next;
    tot.soc_min = fmin(tot.soc_min, soc_next);
}

/// Simulates one design over the case's day with or without the ledger sums.
fn day<const LEDGER: bool, O: Observer>(
    case: &Case,
    d: &DesignModel,
    obs: &mut O,
) -> (DayTotals, LedgerSums) {
    let c = StepConsts::of(case);
    let mut st = DesignState::start(case);
    for (k, sp) in case.steps.iter().enumerate() {
        step::<LEDGER, O>(&c, d, sp, k, &mut st, obs);
    }
    (st.finish(case), st.ledger)
}

/// Simulates one RAPS design over the case's day, reporting each step to `obs`.
pub fn simulate<O: Observer>(case: &Case, d: &DesignModel, obs: &mut O) -> DayTotals {
    day::<false, O>(case, d, obs).0
}

/// [`simulate`] with the energy ledger (docs/model.md §16). The totals are bit-identical to
/// [`simulate`]'s.
pub fn simulate_with_ledger<O: Observer>(
    case: &Case,
    d: &DesignModel,
    obs: &mut O,
) -> (DayTotals, Ledger) {
    let (tot, sums) = day::<true, O>(case, d, obs);
    (tot, Ledger::raps(case, d, &tot, &sums))
}

/// Simulates `K` designs in lockstep over the day. Each design's step depends on its own
/// previous SOC (a long latency chain through the OCV look-up, a square root and a
/// division); interleaving independent designs lets the CPU overlap those chains. Every
/// design goes through the same [`step`] in the same order as [`simulate`], so the results
/// are bit-identical to it (and, with `LEDGER`, to [`simulate_with_ledger`]'s sums).
pub fn simulate_lockstep<const K: usize, const LEDGER: bool>(
    case: &Case,
    d: [&DesignModel; K],
) -> [(DayTotals, LedgerSums); K] {
    let c = StepConsts::of(case);
    let mut st = [DesignState::start(case); K];
    for (k, sp) in case.steps.iter().enumerate() {
        for j in 0..K {
            step::<LEDGER, ()>(&c, d[j], sp, k, &mut st[j], &mut ());
        }
    }
    st.map(|s| (s.finish(case), s.ledger))
}
