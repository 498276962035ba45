// RAPS day loop, float32: one invocation per design, looping over every step of the case.
//
// This is the GPU twin of `sim::raps::simulate` (src/sim/raps.rs) and follows it step for
// step with the same variable names; change both together. The design-independent step
// table (`sim::steps::build`) is computed on the host in float64 and read here as float32.
//
// Precision: the state of charge is carried as a double-float pair (soc_hi + soc_lo) and
// compared with the thresholds as such; every day sum is a compensated (Neumaier) sum.
// Every struct below has a Rust twin of the same name in src/eval/gpu/layout.rs.

// Twin of `layout::StepGpu` (`sim::steps::StepPoint` with its `OperatingPoint`).
struct StepGpu {
    flags: u32,
    gear: u32,
    v_mean_mps: f32,
    c_mass: f32,
    c_0: f32,
    k_regen: f32,
    p_aux_w: f32,
    omega_e: f32,
    k_trac: f32,
    k_brake: f32,
    t_loss: f32,
    t_max: f32,
    p_gen_max: f32,
    k_head: f32,
    fuel_l_per_nm: f32,
    _pad0: u32,
}

// Twin of `layout::CaseGpu`.
struct CaseGpu {
    n_steps: u32,
    n_gears: u32,
    n_tmax: u32,
    n_gen: u32,
    dt_s: f32,
    soc_max_hi: f32,
    soc_max_lo: f32,
    soc_init_hi: f32,
    soc_init_lo: f32,
    eta_pe: f32,
    eta_c: f32,
    eff_min: f32,
    t_r: f32,
    willans_e: f32,
    wheel_r_m: f32,
    eta_driveline: f32,
    idle_radps: f32,
    max_radps: f32,
    loss_c0: f32,
    loss_c2: f32,
    fuel_k: f32,
    gen_bus_v: f32,
    gen_link_eff: f32,
    one: f32,
    ratio: array<f32, 16>,
    tmax_w: array<f32, 16>,
    tmax_nm: array<f32, 16>,
    gen_w: array<f32, 16>,
    gen_imax: array<f32, 16>,
    gen_eff: array<f32, 16>,
}

// Twin of `layout::BankGpu`: the pack OCV on a uniform SOC grid (`table::UniformTable`),
// values at ocv_y[ocv_offset ..= ocv_offset + ocv_intervals].
struct BankGpu {
    ocv_offset: u32,
    ocv_intervals: u32,
    ocv_x0: f32,
    ocv_inv_h: f32,
}

// Twin of `layout::DesignGpu` (`sim::DesignModel` resolved on the host).
struct DesignGpu {
    bank: u32,
    banks: u32,
    soc_low_hi: f32,
    soc_low_lo: f32,
    soc_high_hi: f32,
    soc_high_lo: f32,
    mass_kg: f32,
    r_ohm: f32,
    soc_per_as: f32,
    i_chg_max: f32,
    accept_r_w: f32,
    i_dis_max: f32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
    _pad3: u32,
}

// Twin of `layout::DispatchGpu`: one segment [step_begin, step_end) of the day.
struct DispatchGpu {
    n_designs: u32,
    step_begin: u32,
    step_end: u32,
    _pad0: u32,
}

// Twin of `layout::StateGpu`: a design's loop state between segments (stays on the GPU).
struct StateGpu {
    soc_hi: f32,
    soc_lo: f32,
    soc_min_hi: f32,
    soc_min_lo: f32,
    fuel_l: f32,
    fuel_l_c: f32,
    soc_throughput: f32,
    soc_throughput_c: f32,
    regen_j: f32,
    regen_j_c: f32,
    engine_charge_j: f32,
    engine_charge_j_c: f32,
    loss_j: f32,
    loss_j_c: f32,
    stored_j: f32,
    stored_j_c: f32,
    latched: u32,
    engine_on_steps: u32,
    idle_avoided_steps: u32,
    no_root_steps: u32,
    over_current_steps: u32,
    overload_steps: u32,
    clamped_steps: u32,
    _pad0: u32,
}

// Twin of `layout::ResultGpu` (`sim::DayTotals`, see `ResultGpu::to_day`).
struct ResultGpu {
    fuel_l: f32,
    soc_final_hi: f32,
    soc_final_lo: f32,
    soc_min_hi: f32,
    soc_min_lo: f32,
    soc_throughput: f32,
    regen_j: f32,
    engine_charge_j: f32,
    loss_j: f32,
    stored_j: f32,
    engine_on_steps: u32,
    idle_avoided_steps: u32,
    no_root_steps: u32,
    over_current_steps: u32,
    overload_steps: u32,
    clamped_steps: u32,
}

// Not a GPU buffer type: `sim::steps::OperatingPoint` in registers.
struct OperatingPoint {
    omega_e: f32,
    k_trac: f32,
    k_brake: f32,
    t_loss: f32,
    t_max: f32,
    p_gen_max: f32,
    k_head: f32,
    fuel_l_per_nm: f32,
}

@group(0) @binding(0) var<storage, read> case_c: CaseGpu;
@group(0) @binding(1) var<storage, read> banks: array<BankGpu>;
@group(0) @binding(2) var<storage, read> steps: array<StepGpu>;
@group(0) @binding(3) var<storage, read> ocv_y: array<f32>;
@group(1) @binding(0) var<uniform> batch: DispatchGpu;
@group(1) @binding(1) var<storage, read> designs: array<DesignGpu>;
@group(1) @binding(2) var<storage, read_write> results: array<ResultGpu>;
@group(1) @binding(3) var<storage, read_write> states: array<StateGpu>;

const WORKGROUP_SIZE: u32 = 64u;
// layout::STEP_MOVING, layout::STEP_REGEN_SPEED
const STEP_MOVING: u32 = 1u;
const STEP_REGEN_SPEED: u32 = 2u;
// sim::trace::GenMode
const MODE_OFF: u32 = 0u;
const MODE_REGEN: u32 = 1u;
const MODE_ENGINE: u32 = 2u;

// ---- compensated arithmetic -------------------------------------------------------------
// `case_c.one` is exactly 1.0 but unknown to the compiler: multiplying a rounded sum by it
// stops algebraic simplification from cancelling the error terms to zero.

// Neumaier sum: s.x running sum, s.y accumulated rounding error; the value is s.x + s.y.
fn nsum(s: vec2<f32>, x: f32) -> vec2<f32> {
    let t = (s.x + x) * case_c.one;
    var c: f32;
    if abs(s.x) >= abs(x) {
        c = (s.x - t) + x;
    } else {
        c = (x - t) + s.x;
    }
    return vec2<f32>(t, s.y + c);
}

fn nsum_value(s: vec2<f32>) -> f32 {
    return s.x + s.y;
}

// Double-float a + b where a = (hi, lo) is normalised and b a float32 (Knuth two-sum, then
// renormalisation); returns a normalised (hi, lo).
fn dd_add(a: vec2<f32>, b: f32) -> vec2<f32> {
    let s = (a.x + b) * case_c.one;
    let bb = (s - a.x) * case_c.one;
    let err = (a.x - (s - bb)) + (b - bb);
    let lo = a.y + err;
    let hi = (s + lo) * case_c.one;
    return vec2<f32>(hi, lo - (hi - s));
}

// a < b for normalised double-floats.
fn dd_lt(a: vec2<f32>, b: vec2<f32>) -> bool {
    return a.x < b.x || (a.x == b.x && a.y < b.y);
}

// ---- tables -----------------------------------------------------------------------------
// table::interp (T_max, generator maps; kickdown only): the linear scan
// `i = 1; while xs[i] < x { i += 1 }` is done as an unrolled binary search for the same i
// (the host pads unused breakpoints with f32::MAX): no loops, because some drivers
// (llvmpipe/lavapipe) cap the loop iterations of an invocation, and the step loop needs
// them all.

// Bracket of x in a 16-entry ascending table with xs[0] < x < xs[n-1]: the first i with
// xs[i] >= x (so xs[i-1] < x).
fn bracket16(xs: array<f32, 16>, x: f32) -> u32 {
    var lo = 0u;
    if xs[lo + 8u] < x { lo += 8u; }
    if xs[lo + 4u] < x { lo += 4u; }
    if xs[lo + 2u] < x { lo += 2u; }
    if xs[lo + 1u] < x { lo += 1u; }
    return lo + 1u;
}

// Pack::ocv_v = table::UniformTable::eval: the pack OCV at `soc` (a double-float) for
// catalogue bank `b`: one multiply and one truncation.
fn ocv(b: u32, soc: vec2<f32>) -> f32 {
    let bk = banks[b];
    let n = bk.ocv_intervals;
    var u = ((soc.x - bk.ocv_x0) + soc.y) * bk.ocv_inv_h;
    if u < 0.0 {
        u = 0.0;
    } else if u > f32(n) {
        u = f32(n);
    }
    let i = min(u32(u), n - 1u);
    let f = u - f32(i);
    let y0 = ocv_y[bk.ocv_offset + i];
    let y1 = ocv_y[bk.ocv_offset + i + 1u];
    return y0 + (y1 - y0) * f;
}

// Engine::max_torque_at (table by engine rad/s).
fn max_torque_at(w: f32) -> f32 {
    let n = case_c.n_tmax;
    if w <= case_c.tmax_w[0] {
        return case_c.tmax_nm[0];
    }
    if w >= case_c.tmax_w[n - 1u] {
        return case_c.tmax_nm[n - 1u];
    }
    let i = bracket16(case_c.tmax_w, w);
    let x0 = case_c.tmax_w[i - 1u];
    let x1 = case_c.tmax_w[i];
    let y0 = case_c.tmax_nm[i - 1u];
    let y1 = case_c.tmax_nm[i];
    return y0 + (y1 - y0) * ((w - x0) / (x1 - x0));
}

// Generator::max_power_w and Generator::efficiency_at, both indexed by engine rad/s
// (the host converted the generator-rpm breakpoints); returns (P_max, η_G).
fn generator_at(w: f32) -> vec2<f32> {
    let n = case_c.n_gen;
    if w <= case_c.gen_w[0] {
        return vec2<f32>(case_c.gen_bus_v * case_c.gen_imax[0], case_c.gen_eff[0]);
    }
    if w >= case_c.gen_w[n - 1u] {
        return vec2<f32>(case_c.gen_bus_v * case_c.gen_imax[n - 1u], case_c.gen_eff[n - 1u]);
    }
    let i = bracket16(case_c.gen_w, w);
    let x0 = case_c.gen_w[i - 1u];
    let x1 = case_c.gen_w[i];
    let f = (w - x0) / (x1 - x0);
    let i0 = case_c.gen_imax[i - 1u];
    let i1 = case_c.gen_imax[i];
    let e0 = case_c.gen_eff[i - 1u];
    let e1 = case_c.gen_eff[i];
    return vec2<f32>(case_c.gen_bus_v * (i0 + (i1 - i0) * f), e0 + (e1 - e0) * f);
}

// ---- operating points (sim::steps) ------------------------------------------------------

// OperatingPoint::at
fn op_at(omega_e: f32, k_trac: f32, k_brake: f32) -> OperatingPoint {
    let gen = generator_at(omega_e);
    var op: OperatingPoint;
    op.omega_e = omega_e;
    op.k_trac = k_trac;
    op.k_brake = k_brake;
    // Engine::loss_torque_nm
    op.t_loss = case_c.loss_c0 + case_c.loss_c2 * omega_e * omega_e;
    op.t_max = max_torque_at(omega_e);
    op.p_gen_max = gen.x;
    op.k_head = gen.y * case_c.gen_link_eff * omega_e;
    // Engine::fuel_coefficient_lps_per_nm · dt
    op.fuel_l_per_nm = omega_e * case_c.fuel_k;
    return op;
}

// OperatingPoint::moving
fn op_moving(gear: u32, v_mean_mps: f32) -> OperatingPoint {
    let n = case_c.ratio[gear - 1u];
    let eta = case_c.eta_driveline;
    let r = case_c.wheel_r_m;
    let omega_t = n * v_mean_mps / r;
    let omega_e = clamp(omega_t, case_c.idle_radps, case_c.max_radps);
    let slip = omega_t / omega_e;
    return op_at(omega_e, r / (n * eta) * slip, r * eta / n * slip);
}

// The cached operating point of a step.
fn step_op(sp: StepGpu) -> OperatingPoint {
    var op: OperatingPoint;
    op.omega_e = sp.omega_e;
    op.k_trac = sp.k_trac;
    op.k_brake = sp.k_brake;
    op.t_loss = sp.t_loss;
    op.t_max = sp.t_max;
    op.p_gen_max = sp.p_gen_max;
    op.k_head = sp.k_head;
    op.fuel_l_per_nm = sp.fuel_l_per_nm;
    return op;
}

// sim::raps::engine_charge_power
fn engine_charge_power(op: OperatingPoint, t_base: f32, p_cap: f32) -> f32 {
    return max(min(min(op.p_gen_max, p_cap), op.k_head * (op.t_max - t_base)), 0.0);
}

// Engine::efficiency_with_loss
fn efficiency_with_loss(torque_nm: f32, loss_torque_nm: f32) -> f32 {
    if torque_nm <= 0.0 {
        return 0.0;
    }
    return case_c.willans_e * torque_nm / (torque_nm + loss_torque_nm);
}

// ---- the day (sim::raps::simulate) ------------------------------------------------------

@compute @workgroup_size(64)
fn simulate_design(
    @builtin(global_invocation_id) gid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
) {
    // 2-D dispatch when a chunk needs more workgroups than one dimension allows.
    let idx = gid.x + gid.y * nwg.x * WORKGROUP_SIZE;
    if idx >= batch.n_designs {
        return;
    }
    let d = designs[idx];
    let t_r = case_c.t_r;
    let dt = case_c.dt_s;
    let soc_max = vec2<f32>(case_c.soc_max_hi, case_c.soc_max_lo);
    let eta_pe = case_c.eta_pe;
    let eta_c = case_c.eta_c;
    let eff_min = case_c.eff_min;
    let soc_low = vec2<f32>(d.soc_low_hi, d.soc_low_lo);
    let soc_high = vec2<f32>(d.soc_high_hi, d.soc_high_lo);
    let r = d.r_ohm;
    let soc_per_as = d.soc_per_as;

    // The day runs in segments of steps (one dispatch each); the state carries over.
    var soc = vec2<f32>(case_c.soc_init_hi, case_c.soc_init_lo);
    var latched = false;
    var soc_min = soc;
    var fuel_sum = vec2<f32>(0.0, 0.0);
    var throughput = vec2<f32>(0.0, 0.0);
    var regen_j = vec2<f32>(0.0, 0.0);
    var engine_charge_j = vec2<f32>(0.0, 0.0);
    var loss_j = vec2<f32>(0.0, 0.0);
    var stored_j = vec2<f32>(0.0, 0.0);
    var engine_on_steps = 0u;
    var idle_avoided_steps = 0u;
    var no_root_steps = 0u;
    var over_current_steps = 0u;
    var overload_steps = 0u;
    var clamped_steps = 0u;
    if batch.step_begin > 0u {
        let st = states[idx];
        soc = vec2<f32>(st.soc_hi, st.soc_lo);
        latched = st.latched != 0u;
        soc_min = vec2<f32>(st.soc_min_hi, st.soc_min_lo);
        fuel_sum = vec2<f32>(st.fuel_l, st.fuel_l_c);
        throughput = vec2<f32>(st.soc_throughput, st.soc_throughput_c);
        regen_j = vec2<f32>(st.regen_j, st.regen_j_c);
        engine_charge_j = vec2<f32>(st.engine_charge_j, st.engine_charge_j_c);
        loss_j = vec2<f32>(st.loss_j, st.loss_j_c);
        stored_j = vec2<f32>(st.stored_j, st.stored_j_c);
        engine_on_steps = st.engine_on_steps;
        idle_avoided_steps = st.idle_avoided_steps;
        no_root_steps = st.no_root_steps;
        over_current_steps = st.over_current_steps;
        overload_steps = st.overload_steps;
        clamped_steps = st.clamped_steps;
    }

    for (var k = batch.step_begin; k < batch.step_end; k += 1u) {
        let sp = steps[k];
        // §9: controller state at the start of the step (controller::update_latch).
        if dd_lt(soc, soc_low) {
            latched = true;
        } else if !dd_lt(soc, soc_high) {
            latched = false;
        }
        let v_oc = ocv(d.bank, soc);
        let p_aux = sp.p_aux_w;
        // §9: the generator feeds the service load; the pack takes what it accepts
        // (Pack::charge_acceptance_w: 0 at or above SOC_max).
        let below_max = dd_lt(soc, soc_max);
        var accept = 0.0;
        if below_max {
            accept = v_oc * d.i_chg_max + d.accept_r_w;
        }
        let p_cap = (accept + p_aux) / eta_pe;

        var op = step_op(sp);
        var p_e = 0.0;
        var mode = MODE_OFF;
        var engine_on = true;
        var t_e = 0.0;
        var fuel_l = 0.0;
        if (sp.flags & STEP_MOVING) == 0u {
            if latched {
                // Stopped and latched: charging idle, T_E = T_R + T_gen.
                p_e = engine_charge_power(op, t_r, p_cap);
                if p_e > 0.0 {
                    mode = MODE_ENGINE;
                    t_e = t_r + p_e / op.k_head;
                } else {
                    t_e = t_r;
                }
                fuel_l = op.fuel_l_per_nm * (t_e + op.t_loss);
            } else {
                // Stopped, not latched: engine off, the pack feeds the service load.
                engine_on = false;
            }
        } else {
            let f = d.mass_kg * sp.c_mass + sp.c_0;
            if f < 0.0 {
                // Braking: no engine charging; regen above the speed threshold below SOC_max.
                // Regen takes α_reg of the braking power at the wheels, not engine power, so T_E
                // has no generator term here (MODEL §9's `T_E = T_base + P_e/(η_G·η_link·ω_E)` is
                // read as the engine-charging rule).
                t_e = f * op.k_brake + t_r;
                if (sp.flags & STEP_REGEN_SPEED) != 0u && below_max {
                    p_e = max(min(min(op.p_gen_max, -f * sp.k_regen), p_cap), 0.0);
                    if p_e > 0.0 {
                        mode = MODE_REGEN;
                    }
                }
            } else {
                var gear = sp.gear;
                var t_base = f * op.k_trac + t_r;
                if gear > 1u && t_base > op.t_max {
                    // sim::steps::kickdown (no mechanical accessory load on the RAPS van).
                    loop {
                        if !(gear > 1u && t_base > op.t_max) {
                            break;
                        }
                        let omega_t_lower = case_c.ratio[gear - 2u] * sp.v_mean_mps / case_c.wheel_r_m;
                        if omega_t_lower > case_c.max_radps {
                            break;
                        }
                        gear -= 1u;
                        op = op_moving(gear, sp.v_mean_mps);
                        t_base = f * op.k_trac + t_r;
                    }
                }
                if t_base > op.t_max {
                    overload_steps += 1u;
                }
                let efficient = efficiency_with_loss(t_base, op.t_loss) >= eff_min;
                if latched || (dd_lt(soc, soc_high) && efficient) {
                    p_e = engine_charge_power(op, t_base, p_cap);
                }
                if p_e > 0.0 {
                    mode = MODE_ENGINE;
                    t_e = t_base + p_e / op.k_head;
                } else {
                    t_e = t_base;
                }
            }
            if t_e > 0.0 {
                fuel_l = op.fuel_l_per_nm * (t_e + op.t_loss);
            }
        }

        // §8: battery (battery::rint_current).
        let p_b = eta_pe * p_e - p_aux;
        let disc = v_oc * v_oc + 4.0 * r * p_b;
        let no_root = disc < 0.0;
        var i = 0.0;
        if no_root {
            i = -v_oc / (2.0 * r);
        } else {
            i = 2.0 * p_b / (v_oc + sqrt(disc));
        }
        let over_current = i < -d.i_dis_max;
        var charge = i;
        if i > 0.0 {
            charge = i * eta_c;
        }
        // soc_next = clamp(soc + charge·soc_per_as, 0, SOC_max), in double-float.
        var soc_next = dd_add(soc, charge * soc_per_as);
        var clamped = false;
        if dd_lt(soc_max, soc_next) {
            soc_next = soc_max;
            clamped = true;
        } else if dd_lt(soc_next, vec2<f32>(0.0, 0.0)) {
            soc_next = vec2<f32>(0.0, 0.0);
            clamped = true;
        }

        if no_root {
            no_root_steps += 1u;
        } else {
            loss_j = nsum(loss_j, r * i * i * dt);
        }
        if over_current {
            over_current_steps += 1u;
        }
        stored_j = nsum(stored_j, v_oc * i * dt);
        throughput = nsum(throughput, abs((soc_next.x - soc.x) + (soc_next.y - soc.y)));
        fuel_sum = nsum(fuel_sum, fuel_l);
        if mode == MODE_REGEN {
            regen_j = nsum(regen_j, p_e * dt);
        } else if mode == MODE_ENGINE {
            engine_charge_j = nsum(engine_charge_j, p_e * dt);
        }
        if engine_on {
            engine_on_steps += 1u;
        } else {
            idle_avoided_steps += 1u;
        }
        if clamped {
            clamped_steps += 1u;
        }
        soc = soc_next;
        if dd_lt(soc, soc_min) {
            soc_min = soc;
        }
    }

    if batch.step_end < case_c.n_steps {
        var st: StateGpu;
        st.soc_hi = soc.x;
        st.soc_lo = soc.y;
        st.soc_min_hi = soc_min.x;
        st.soc_min_lo = soc_min.y;
        st.fuel_l = fuel_sum.x;
        st.fuel_l_c = fuel_sum.y;
        st.soc_throughput = throughput.x;
        st.soc_throughput_c = throughput.y;
        st.regen_j = regen_j.x;
        st.regen_j_c = regen_j.y;
        st.engine_charge_j = engine_charge_j.x;
        st.engine_charge_j_c = engine_charge_j.y;
        st.loss_j = loss_j.x;
        st.loss_j_c = loss_j.y;
        st.stored_j = stored_j.x;
        st.stored_j_c = stored_j.y;
        st.latched = select(0u, 1u, latched);
        st.engine_on_steps = engine_on_steps;
        st.idle_avoided_steps = idle_avoided_steps;
        st.no_root_steps = no_root_steps;
        st.over_current_steps = over_current_steps;
        st.overload_steps = overload_steps;
        st.clamped_steps = clamped_steps;
        st._pad0 = 0u;
        states[idx] = st;
        return;
    }

    // Last segment: the day totals (engine_on_steps + idle_avoided_steps = n_steps is
    // checked on the host, so a driver that cut the loop short is caught).
    var out: ResultGpu;
    out.fuel_l = nsum_value(fuel_sum);
    out.soc_final_hi = soc.x;
    out.soc_final_lo = soc.y;
    out.soc_min_hi = soc_min.x;
    out.soc_min_lo = soc_min.y;
    out.soc_throughput = nsum_value(throughput);
    out.regen_j = nsum_value(regen_j);
    out.engine_charge_j = nsum_value(engine_charge_j);
    out.loss_j = nsum_value(loss_j);
    out.stored_j = nsum_value(stored_j);
    out.engine_on_steps = engine_on_steps;
    out.idle_avoided_steps = idle_avoided_steps;
    out.no_root_steps = no_root_steps;
    out.over_current_steps = over_current_steps;
    out.overload_steps = overload_steps;
    out.clamped_steps = clamped_steps;
    results[idx] = out;
}
