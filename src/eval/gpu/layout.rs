//! Every struct that crosses to the GPU, defined once here (`#[repr(C)]`, Pod, 4-byte
//! scalars and fixed arrays of them, explicit padding) and once in `shaders/evaluate.wgsl`
//! under the same name. Each has a compile-time size assertion; the unit tests below check
//! the field offsets, and `tests/shader_validation.rs` checks that naga lays the WGSL twins
//! out with the same sizes.
//!
//! The host side converts the float64 model (`Case`, `StepPoint`, `DesignModel`) into these
//! float32 records. Numbers that the kernel compares against the state of charge (SOC
//! thresholds, SOC_max, SOC_0) are sent as a double-float pair `hi + lo` so that the
//! comparisons are as exact as the float64 reference's.

use super::super::EvalError;
use crate::design::Design;
use crate::sim::steps::StepPoint;
use crate::sim::{Case, DayTotals};
use crate::vehicle::Pack;
use crate::vehicle::engine::RAD_PER_RPM;
use bytemuck::{Pod, Zeroable};
use std::f64::consts::PI;
use std::mem::size_of;

/// Largest table (breakpoints, gears) the kernel holds; params validation enforces it.
pub const MAX_TABLE: usize = 16;
/// Invocations per workgroup (`@workgroup_size` in the shader).
pub const WORKGROUP_SIZE: u32 = 64;

/// `StepGpu::flags` bit: the step is moving (`StepPoint::moving`).
pub const STEP_MOVING: u32 = 1;
/// `StepGpu::flags` bit: moving above the regen speed (`StepPoint::regen_speed`).
pub const STEP_REGEN_SPEED: u32 = 2;

/// Splits a float64 into a normalised float32 pair with `hi + lo ≈ x` to ~48 bits.
pub fn split(x: f64) -> (f32, f32) {
    let hi = x as f32;
    let lo = (x - hi as f64) as f32;
    (hi, lo)
}

/// One step of the design-independent table: float32 twin of [`StepPoint`] (and its
/// `OperatingPoint`). WGSL twin: `struct StepGpu` in `shaders/evaluate.wgsl`.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default, Pod, Zeroable)]
pub struct StepGpu {
    /// [`STEP_MOVING`] | [`STEP_REGEN_SPEED`].
    pub flags: u32,
    /// Nominal gear (1-based; 0 when stopped).
    pub gear: u32,
    pub v_mean_mps: f32,
    pub c_mass: f32,
    pub c_0: f32,
    pub k_regen: f32,
    pub p_aux_w: f32,
    pub omega_e: f32,
    pub k_trac: f32,
    pub k_brake: f32,
    pub t_loss: f32,
    pub t_max: f32,
    pub p_gen_max: f32,
    pub k_head: f32,
    pub fuel_l_per_nm: f32,
    pub _pad0: u32,
}
const _: () = assert!(size_of::<StepGpu>() == 64);

impl StepGpu {
    pub fn from_step(sp: &StepPoint) -> StepGpu {
        let mut flags = 0;
        if sp.moving {
            flags |= STEP_MOVING;
        }
        if sp.regen_speed {
            flags |= STEP_REGEN_SPEED;
        }
        let op = &sp.op;
        StepGpu {
            flags,
            gear: sp.gear,
            v_mean_mps: sp.v_mean_mps as f32,
            c_mass: sp.c_mass as f32,
            c_0: sp.c_0 as f32,
            k_regen: sp.k_regen as f32,
            p_aux_w: sp.p_aux_w as f32,
            omega_e: op.omega_e as f32,
            k_trac: op.k_trac as f32,
            k_brake: op.k_brake as f32,
            t_loss: op.t_loss as f32,
            t_max: op.t_max as f32,
            p_gen_max: op.p_gen_max as f32,
            k_head: op.k_head as f32,
            fuel_l_per_nm: op.fuel_l_per_nm as f32,
            _pad0: 0,
        }
    }
}

/// Case constants: controller, engine (Willans), driveline and generator tables — what the
/// kernel needs to recompute an operating point on kickdown (`OperatingPoint::moving`).
/// WGSL twin: `struct CaseGpu`.
///
/// Speed tables are converted to *engine* speed in rad/s on the host, so the kernel
/// interpolates on `ω_E` directly: `tmax_w = rpm·π/30`, `gen_w = rpm_G·π/30 / N_G`.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct CaseGpu {
    pub n_steps: u32,
    pub n_gears: u32,
    pub n_tmax: u32,
    pub n_gen: u32,
    pub dt_s: f32,
    pub soc_max_hi: f32,
    pub soc_max_lo: f32,
    pub soc_init_hi: f32,
    pub soc_init_lo: f32,
    /// η_PE.
    pub eta_pe: f32,
    /// η_c.
    pub eta_c: f32,
    /// Efficient-engine threshold (0.30).
    pub eff_min: f32,
    /// T_R, N·m.
    pub t_r: f32,
    /// Willans e.
    pub willans_e: f32,
    pub wheel_r_m: f32,
    /// η = η_T·η_F.
    pub eta_driveline: f32,
    pub idle_radps: f32,
    pub max_radps: f32,
    /// Loss torque `T_L(ω) = loss_c0 + loss_c2·ω²` (Engine::loss_torque_nm expanded).
    pub loss_c0: f32,
    pub loss_c2: f32,
    /// `fuel_l_per_nm = ω·fuel_k`, `fuel_k = dt/(e·H_L·ρ)`.
    pub fuel_k: f32,
    pub gen_bus_v: f32,
    pub gen_link_eff: f32,
    /// Exactly 1.0, read at run time: multiplying by it keeps shader compilers from
    /// algebraically cancelling the error terms of compensated sums.
    pub one: f32,
    /// Overall ratios `N_T(i)·N_F`, gear i at index i−1.
    pub ratio: [f32; MAX_TABLE],
    pub tmax_w: [f32; MAX_TABLE],
    pub tmax_nm: [f32; MAX_TABLE],
    pub gen_w: [f32; MAX_TABLE],
    /// Generator maximum current, A.
    pub gen_imax: [f32; MAX_TABLE],
    /// Generator efficiency η_G.
    pub gen_eff: [f32; MAX_TABLE],
}
const _: () = assert!(size_of::<CaseGpu>() == 480);

/// A table's breakpoints: unused entries are `f32::MAX`, so the kernel's unrolled bracket
/// search never stops in the padding.
fn breakpoints16(
    what: &str,
    v: impl ExactSizeIterator<Item = f64>,
) -> Result<[f32; MAX_TABLE], EvalError> {
    let n = v.len();
    let mut out = table16(what, v)?;
    for o in &mut out[n..] {
        *o = f32::MAX;
    }
    Ok(out)
}

fn table16(
    what: &str,
    v: impl ExactSizeIterator<Item = f64>,
) -> Result<[f32; MAX_TABLE], EvalError> {
    if v.len() == 0 || v.len() > MAX_TABLE {
        return Err(EvalError::Gpu(format!(
            "{what}: the GPU kernel holds 1 to {MAX_TABLE} entries, found {}",
            v.len()
        )));
    }
    let mut out = [0.0f32; MAX_TABLE];
    for (o, x) in out.iter_mut().zip(v) {
        *o = x as f32;
    }
    Ok(out)
}

impl CaseGpu {
    pub fn from_case(case: &Case) -> Result<CaseGpu, EvalError> {
        let veh = &case.params.vehicle;
        let ctl = &veh.control;
        let e = &veh.engine;
        let g = &veh.generator;
        let dl = &veh.driveline;
        let n_steps = u32::try_from(case.steps.len())
            .map_err(|_| EvalError::Gpu("too many steps for the GPU kernel".into()))?;
        // Engine::loss_torque_nm: T_L = (p_LG·1e5 + k1·(k2 + k3·(S·ω)²)·Π·√(k4/B))·V_d/(N_s·π).
        let sq = (e.k4_m / e.bore_m).sqrt();
        let per_pa = e.displacement_l * 1e-3 / (e.strokes * PI);
        let loss_c0 =
            (e.gas_exchange_loss_bar * 1e5 + e.k1_pa * e.k2 * e.boost_ratio * sq) * per_pa;
        let loss_c2 = e.k1_pa * e.k3_s2pm2 * e.stroke_m * e.stroke_m * e.boost_ratio * sq * per_pa;
        let (soc_max_hi, soc_max_lo) = split(ctl.soc_max);
        let (soc_init_hi, soc_init_lo) = split(ctl.soc_initial);
        if e.max_torque_rpm.len() != e.max_torque_nm.len()
            || g.speed_rpm.len() != g.max_current_a.len()
            || g.speed_rpm.len() != g.efficiency.len()
        {
            return Err(EvalError::Gpu("table lengths differ".into()));
        }
        Ok(CaseGpu {
            n_steps,
            n_gears: dl.gear_ratios.len() as u32,
            n_tmax: e.max_torque_rpm.len() as u32,
            n_gen: g.speed_rpm.len() as u32,
            dt_s: case.dt_s as f32,
            soc_max_hi,
            soc_max_lo,
            soc_init_hi,
            soc_init_lo,
            eta_pe: ctl.power_electronics_efficiency as f32,
            eta_c: ctl.coulombic_efficiency as f32,
            eff_min: ctl.efficient_engine_min as f32,
            t_r: e.resist_torque_nm as f32,
            willans_e: e.willans_e as f32,
            wheel_r_m: veh.body.wheel_radius_m as f32,
            eta_driveline: dl.efficiency() as f32,
            idle_radps: e.idle_radps() as f32,
            max_radps: e.max_radps() as f32,
            loss_c0: loss_c0 as f32,
            loss_c2: loss_c2 as f32,
            fuel_k: (e.fuel_coefficient_lps_per_nm(1.0) * case.dt_s) as f32,
            gen_bus_v: g.bus_voltage_v as f32,
            gen_link_eff: g.link_efficiency as f32,
            one: 1.0,
            ratio: table16(
                "driveline.gear_ratios",
                (1..dl.gear_ratios.len() + 1).map(|i| dl.overall_ratio(i)),
            )?,
            tmax_w: breakpoints16(
                "engine.max_torque_rpm",
                e.max_torque_rpm.iter().map(|r| r * RAD_PER_RPM),
            )?,
            tmax_nm: table16("engine.max_torque_nm", e.max_torque_nm.iter().copied())?,
            gen_w: breakpoints16(
                "generator.speed_rpm",
                g.speed_rpm.iter().map(|r| r * RAD_PER_RPM / g.ratio),
            )?,
            gen_imax: table16("generator.max_current_a", g.max_current_a.iter().copied())?,
            gen_eff: table16("generator.efficiency", g.efficiency.iter().copied())?,
        })
    }
}

/// One catalogue bank's OCV curve: the pack's uniform grid (`Pack::ocv`, a
/// `table::UniformTable` over SOC, the same for any bank count) with its values at
/// `ocv_offset..=ocv_offset + ocv_intervals` of the flat OCV value buffer.
/// WGSL twin: `struct BankGpu`.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct BankGpu {
    pub ocv_offset: u32,
    pub ocv_intervals: u32,
    pub ocv_x0: f32,
    pub ocv_inv_h: f32,
}
const _: () = assert!(size_of::<BankGpu>() == 16);

impl BankGpu {
    /// Every bank of the catalogue and the flat buffer of their OCV values (V).
    pub fn all(case: &Case) -> Result<(Vec<BankGpu>, Vec<f32>), EvalError> {
        let cat = &case.params.banks;
        let mut banks = Vec::with_capacity(cat.bank.len());
        let mut values = Vec::new();
        for i in 0..cat.bank.len() {
            let ocv = Pack::new(&cat.bank[i], cat.chemistry_of(i), 1).ocv;
            if ocv.y.len() < 2 {
                return Err(EvalError::Gpu("OCV grid with fewer than 2 points".into()));
            }
            banks.push(BankGpu {
                ocv_offset: values.len() as u32,
                ocv_intervals: (ocv.y.len() - 1) as u32,
                ocv_x0: ocv.x0 as f32,
                ocv_inv_h: ocv.inv_h as f32,
            });
            values.extend(ocv.y.iter().map(|&v| v as f32));
        }
        Ok((banks, values))
    }
}

/// One design resolved on the host (`Case::design_model`): mass and pack numbers.
/// WGSL twin: `struct DesignGpu`.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default, Pod, Zeroable)]
pub struct DesignGpu {
    pub bank: u32,
    pub banks: u32,
    pub soc_low_hi: f32,
    pub soc_low_lo: f32,
    pub soc_high_hi: f32,
    pub soc_high_lo: f32,
    /// Total mass M, kg.
    pub mass_kg: f32,
    /// Pack resistance R, Ω.
    pub r_ohm: f32,
    /// `dt/(3600·Q)`, SOC per ampere-step.
    pub soc_per_as: f32,
    /// Pack charge-current limit `n·I_chg,max`, A.
    pub i_chg_max: f32,
    /// `R·I_chg,max²` (second term of `Pack::charge_acceptance_w`), W.
    pub accept_r_w: f32,
    /// Pack discharge-current limit `n·I_dis,max`, A.
    pub i_dis_max: f32,
    pub _pad0: u32,
    pub _pad1: u32,
    pub _pad2: u32,
    pub _pad3: u32,
}
const _: () = assert!(size_of::<DesignGpu>() == 64);

impl DesignGpu {
    pub fn from_design(case: &Case, d: &Design) -> DesignGpu {
        let m = case.design_model(d);
        let p = &m.pack;
        let (soc_low_hi, soc_low_lo) = split(m.soc_low);
        let (soc_high_hi, soc_high_lo) = split(m.soc_high);
        let i = p.charge_current_max_a;
        DesignGpu {
            bank: d.bank as u32,
            banks: d.banks,
            soc_low_hi,
            soc_low_lo,
            soc_high_hi,
            soc_high_lo,
            mass_kg: m.mass_kg as f32,
            r_ohm: p.resistance_ohm as f32,
            soc_per_as: (case.dt_s / (3600.0 * p.capacity_ah)) as f32,
            i_chg_max: i as f32,
            accept_r_w: (p.resistance_ohm * i * i) as f32,
            i_dis_max: p.discharge_current_max_a as f32,
            ..DesignGpu::default()
        }
    }
}

/// Steps per dispatch: the day runs in segments of at most this many steps, the loop state
/// carried over in [`StateGpu`]. This bounds the loop iterations of one invocation (llvmpipe
/// caps them at 65535 per invocation, kickdown iterations included) and the length of one
/// dispatch (GPU watchdogs).
pub const STEPS_PER_DISPATCH: u32 = 8192;

/// Per-dispatch parameters (uniform): the chunk size and the segment of steps it runs.
/// WGSL twin: `struct DispatchGpu`.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default, Pod, Zeroable)]
pub struct DispatchGpu {
    pub n_designs: u32,
    pub step_begin: u32,
    pub step_end: u32,
    pub _pad0: u32,
}
const _: () = assert!(size_of::<DispatchGpu>() == 16);

/// A design's loop state between segments; written and read only by the kernel (the host
/// just sizes the buffer). Sums are Neumaier pairs `(sum, compensation)`.
/// WGSL twin: `struct StateGpu`.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default, Pod, Zeroable)]
pub struct StateGpu {
    pub soc_hi: f32,
    pub soc_lo: f32,
    pub soc_min_hi: f32,
    pub soc_min_lo: f32,
    pub fuel_l: f32,
    pub fuel_l_c: f32,
    pub soc_throughput: f32,
    pub soc_throughput_c: f32,
    pub regen_j: f32,
    pub regen_j_c: f32,
    pub engine_charge_j: f32,
    pub engine_charge_j_c: f32,
    pub loss_j: f32,
    pub loss_j_c: f32,
    pub stored_j: f32,
    pub stored_j_c: f32,
    pub latched: u32,
    pub engine_on_steps: u32,
    pub idle_avoided_steps: u32,
    pub no_root_steps: u32,
    pub over_current_steps: u32,
    pub overload_steps: u32,
    pub clamped_steps: u32,
    pub _pad0: u32,
}
const _: () = assert!(size_of::<StateGpu>() == 96);

/// One design's day sums as the kernel writes them. WGSL twin: `struct ResultGpu`.
///
/// SOC values come back as double-float pairs; sums are compensated (Neumaier) on the GPU
/// and rounded once to float32. Times come back as step counts (× dt on the host), and the
/// design-independent service energy is summed on the host in float64.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default, Pod, Zeroable)]
pub struct ResultGpu {
    pub fuel_l: f32,
    pub soc_final_hi: f32,
    pub soc_final_lo: f32,
    pub soc_min_hi: f32,
    pub soc_min_lo: f32,
    pub soc_throughput: f32,
    pub regen_j: f32,
    pub engine_charge_j: f32,
    pub loss_j: f32,
    pub stored_j: f32,
    pub engine_on_steps: u32,
    pub idle_avoided_steps: u32,
    pub no_root_steps: u32,
    pub over_current_steps: u32,
    pub overload_steps: u32,
    pub clamped_steps: u32,
}
const _: () = assert!(size_of::<ResultGpu>() == 64);

/// Host-side sums that do not depend on the design.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CaseSums {
    /// Σ p_aux·dt of the case (`Case::service_j`, as the CPU reports it).
    pub service_j: f64,
    pub dt_s: f64,
}

impl CaseSums {
    pub fn of(case: &Case) -> CaseSums {
        CaseSums {
            service_j: case.service_j,
            dt_s: case.dt_s,
        }
    }
}

impl ResultGpu {
    /// Converts to the float64 day totals.
    pub fn to_day(&self, sums: &CaseSums) -> DayTotals {
        let dt = sums.dt_s;
        DayTotals {
            fuel_l: self.fuel_l as f64,
            soc_final: self.soc_final_hi as f64 + self.soc_final_lo as f64,
            soc_min: self.soc_min_hi as f64 + self.soc_min_lo as f64,
            soc_throughput: self.soc_throughput as f64,
            regen_j: self.regen_j as f64,
            engine_charge_j: self.engine_charge_j as f64,
            service_j: sums.service_j,
            engine_on_s: self.engine_on_steps as f64 * dt,
            idle_avoided_s: self.idle_avoided_steps as f64 * dt,
            no_root_steps: self.no_root_steps,
            over_current_steps: self.over_current_steps,
            overload_steps: self.overload_steps,
            clamped_steps: self.clamped_steps,
            loss_j: self.loss_j as f64,
            stored_j: self.stored_j as f64,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::mem::offset_of;

    /// Offsets as WGSL lays the twins out (storage/uniform: 4-byte scalars packed in order,
    /// `array<f32, 16>` with stride 4).
    #[test]
    fn step_offsets_match_wgsl() {
        let names = [
            offset_of!(StepGpu, flags),
            offset_of!(StepGpu, gear),
            offset_of!(StepGpu, v_mean_mps),
            offset_of!(StepGpu, c_mass),
            offset_of!(StepGpu, c_0),
            offset_of!(StepGpu, k_regen),
            offset_of!(StepGpu, p_aux_w),
            offset_of!(StepGpu, omega_e),
            offset_of!(StepGpu, k_trac),
            offset_of!(StepGpu, k_brake),
            offset_of!(StepGpu, t_loss),
            offset_of!(StepGpu, t_max),
            offset_of!(StepGpu, p_gen_max),
            offset_of!(StepGpu, k_head),
            offset_of!(StepGpu, fuel_l_per_nm),
            offset_of!(StepGpu, _pad0),
        ];
        for (i, o) in names.iter().enumerate() {
            assert_eq!(*o, 4 * i, "StepGpu field {i}");
        }
    }

    #[test]
    fn case_offsets_match_wgsl() {
        assert_eq!(offset_of!(CaseGpu, n_steps), 0);
        assert_eq!(offset_of!(CaseGpu, n_gen), 12);
        assert_eq!(offset_of!(CaseGpu, dt_s), 16);
        assert_eq!(offset_of!(CaseGpu, soc_max_hi), 20);
        assert_eq!(offset_of!(CaseGpu, soc_max_lo), 24);
        assert_eq!(offset_of!(CaseGpu, soc_init_hi), 28);
        assert_eq!(offset_of!(CaseGpu, soc_init_lo), 32);
        assert_eq!(offset_of!(CaseGpu, eta_pe), 36);
        assert_eq!(offset_of!(CaseGpu, eta_c), 40);
        assert_eq!(offset_of!(CaseGpu, eff_min), 44);
        assert_eq!(offset_of!(CaseGpu, t_r), 48);
        assert_eq!(offset_of!(CaseGpu, willans_e), 52);
        assert_eq!(offset_of!(CaseGpu, wheel_r_m), 56);
        assert_eq!(offset_of!(CaseGpu, eta_driveline), 60);
        assert_eq!(offset_of!(CaseGpu, idle_radps), 64);
        assert_eq!(offset_of!(CaseGpu, max_radps), 68);
        assert_eq!(offset_of!(CaseGpu, loss_c0), 72);
        assert_eq!(offset_of!(CaseGpu, loss_c2), 76);
        assert_eq!(offset_of!(CaseGpu, fuel_k), 80);
        assert_eq!(offset_of!(CaseGpu, gen_bus_v), 84);
        assert_eq!(offset_of!(CaseGpu, gen_link_eff), 88);
        assert_eq!(offset_of!(CaseGpu, one), 92);
        assert_eq!(offset_of!(CaseGpu, ratio), 96);
        assert_eq!(offset_of!(CaseGpu, tmax_w), 160);
        assert_eq!(offset_of!(CaseGpu, tmax_nm), 224);
        assert_eq!(offset_of!(CaseGpu, gen_w), 288);
        assert_eq!(offset_of!(CaseGpu, gen_imax), 352);
        assert_eq!(offset_of!(CaseGpu, gen_eff), 416);
    }

    #[test]
    fn bank_offsets_match_wgsl() {
        assert_eq!(offset_of!(BankGpu, ocv_offset), 0);
        assert_eq!(offset_of!(BankGpu, ocv_intervals), 4);
        assert_eq!(offset_of!(BankGpu, ocv_x0), 8);
        assert_eq!(offset_of!(BankGpu, ocv_inv_h), 12);
    }

    #[test]
    fn design_offsets_match_wgsl() {
        let o = [
            offset_of!(DesignGpu, bank),
            offset_of!(DesignGpu, banks),
            offset_of!(DesignGpu, soc_low_hi),
            offset_of!(DesignGpu, soc_low_lo),
            offset_of!(DesignGpu, soc_high_hi),
            offset_of!(DesignGpu, soc_high_lo),
            offset_of!(DesignGpu, mass_kg),
            offset_of!(DesignGpu, r_ohm),
            offset_of!(DesignGpu, soc_per_as),
            offset_of!(DesignGpu, i_chg_max),
            offset_of!(DesignGpu, accept_r_w),
            offset_of!(DesignGpu, i_dis_max),
            offset_of!(DesignGpu, _pad0),
            offset_of!(DesignGpu, _pad1),
            offset_of!(DesignGpu, _pad2),
            offset_of!(DesignGpu, _pad3),
        ];
        for (i, x) in o.iter().enumerate() {
            assert_eq!(*x, 4 * i, "DesignGpu field {i}");
        }
    }

    #[test]
    fn state_offsets_match_wgsl() {
        let o = [
            offset_of!(StateGpu, soc_hi),
            offset_of!(StateGpu, soc_lo),
            offset_of!(StateGpu, soc_min_hi),
            offset_of!(StateGpu, soc_min_lo),
            offset_of!(StateGpu, fuel_l),
            offset_of!(StateGpu, fuel_l_c),
            offset_of!(StateGpu, soc_throughput),
            offset_of!(StateGpu, soc_throughput_c),
            offset_of!(StateGpu, regen_j),
            offset_of!(StateGpu, regen_j_c),
            offset_of!(StateGpu, engine_charge_j),
            offset_of!(StateGpu, engine_charge_j_c),
            offset_of!(StateGpu, loss_j),
            offset_of!(StateGpu, loss_j_c),
            offset_of!(StateGpu, stored_j),
            offset_of!(StateGpu, stored_j_c),
            offset_of!(StateGpu, latched),
            offset_of!(StateGpu, engine_on_steps),
            offset_of!(StateGpu, idle_avoided_steps),
            offset_of!(StateGpu, no_root_steps),
            offset_of!(StateGpu, over_current_steps),
            offset_of!(StateGpu, overload_steps),
            offset_of!(StateGpu, clamped_steps),
            offset_of!(StateGpu, _pad0),
        ];
        for (i, x) in o.iter().enumerate() {
            assert_eq!(*x, 4 * i, "StateGpu field {i}");
        }
    }

    #[test]
    fn dispatch_and_result_offsets_match_wgsl() {
        assert_eq!(offset_of!(DispatchGpu, n_designs), 0);
        assert_eq!(offset_of!(DispatchGpu, step_begin), 4);
        assert_eq!(offset_of!(DispatchGpu, step_end), 8);
        assert_eq!(offset_of!(DispatchGpu, _pad0), 12);
        let o = [
            offset_of!(ResultGpu, fuel_l),
            offset_of!(ResultGpu, soc_final_hi),
            offset_of!(ResultGpu, soc_final_lo),
            offset_of!(ResultGpu, soc_min_hi),
            offset_of!(ResultGpu, soc_min_lo),
            offset_of!(ResultGpu, soc_throughput),
            offset_of!(ResultGpu, regen_j),
            offset_of!(ResultGpu, engine_charge_j),
            offset_of!(ResultGpu, loss_j),
            offset_of!(ResultGpu, stored_j),
            offset_of!(ResultGpu, engine_on_steps),
            offset_of!(ResultGpu, idle_avoided_steps),
            offset_of!(ResultGpu, no_root_steps),
            offset_of!(ResultGpu, over_current_steps),
            offset_of!(ResultGpu, overload_steps),
            offset_of!(ResultGpu, clamped_steps),
        ];
        for (i, x) in o.iter().enumerate() {
            assert_eq!(*x, 4 * i, "ResultGpu field {i}");
        }
    }

    #[test]
    fn split_is_close() {
        for x in [0.95, 0.3, 1.0, 0.123456789, 1e-3] {
            let (h, l) = split(x);
            assert!((h as f64 + l as f64 - x).abs() < 1e-14 * x.max(1.0));
            assert!(l.abs() <= f32::EPSILON * h.abs());
        }
    }

    #[test]
    fn case_and_steps_convert() {
        let params = crate::params::Params::defaults();
        let cycle = crate::cycle::load("nycc").unwrap();
        let case = Case::new(params, cycle, crate::cycle::ServiceLoad::default_reefer()).unwrap();
        let c = CaseGpu::from_case(&case).unwrap();
        assert_eq!(c.n_steps as usize, case.steps.len());
        let e = &case.params.vehicle.engine;
        for w in [60.0, 200.0, 500.0] {
            let want = e.loss_torque_nm(w);
            let got = c.loss_c0 as f64 + c.loss_c2 as f64 * w * w;
            assert!(
                (got - want).abs() < 1e-5 * want,
                "loss torque at {w}: {got} vs {want}"
            );
        }
        let (banks, ocv) = BankGpu::all(&case).unwrap();
        assert_eq!(banks.len(), case.params.banks.bank.len());
        let last = banks.last().unwrap();
        assert_eq!(
            ocv.len(),
            (last.ocv_offset + last.ocv_intervals + 1) as usize
        );
        let s: Vec<StepGpu> = case.steps.iter().map(StepGpu::from_step).collect();
        assert_eq!(s.len(), case.steps.len());
    }
}
