//! The GPU backend (float32 WGSL kernel) against the float64 CPU reference.
//!
//! Needs a GPU adapter (Mesa lavapipe is enough: `apt-get install mesa-vulkan-drivers`).
//! Without one the tests print a notice and return — unless `RAPS_REQUIRE_GPU=1`, when they
//! fail.
//!
//! Why a few designs differ: the kernel carries the state of charge as a double-float pair
//! and sums with compensation, so its trajectory tracks the float64 one to ~1e-7; but the
//! controller is full of threshold tests — the latch (`SOC < SOC_low`, `SOC ≥ SOC_high`),
//! the efficient-engine test (`η_E ≥ 0.30`), braking (`F < 0`), kickdown and overload
//! (`T_base > T_max`), `SOC ≥ SOC_max` — and a float32 rounding of a quantity that lands
//! within ~1e-7 of its threshold takes the other branch. Most such flips change one step
//! and are invisible at 1e-4; a flip of the latch moves a whole charging episode, which
//! shows as a ~1e-4..1e-3 change in fuel for a handful of designs. Feasibility can flip
//! only for designs that sit on a constraint boundary (see [`near_boundary`]).

use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

use raps::design::Design;
use raps::eval::Evaluator;
use raps::eval::cpu::CpuEvaluator;
use raps::eval::gpu::GpuEvaluator;
use raps::eval::gpu::layout::Precision;
use raps::eval::gpu::timing::PrecisionSetting;
use raps::sim::{self, Case, DayTotals, Evaluation, Ledger, SOC_FLOOR_ALLOWANCE};
use raps::vehicle::RegenRule;
use std::io::Write;
use std::path::PathBuf;
use std::time::Instant;

/// Relative tolerance that ≥ 99 % of designs meet (J and fuel).
const TIGHT: f64 = 1e-4;
/// Relative tolerance that every design meets.
const LOOSE: f64 = 1e-2;
/// "Near a constraint boundary": within this (relative, or absolute for SOC).
const NEAR: f64 = 1e-3;

/// The GPU evaluator with the float32 kernel (the float64 kernel's tests are in
/// `gpu_f64.rs`).
fn gpu() -> Option<GpuEvaluator> {
    let mut g = crate::common::gpu("GPU test")?;
    g.set_precision(PrecisionSetting::Fixed(Precision::F32))
        .unwrap();
    Some(g)
}

/// `--backend auto` opens adapters with `software_ok = false`: a software rasteriser is
/// passed over with a message saying so, a hardware adapter is taken.
#[test]
fn auto_passes_over_software_adapters() {
    let Some(any) = gpu() else { return };
    let hardware = GpuEvaluator::open(false);
    if any.is_software() {
        // The best adapter is software, so there is no hardware one.
        match hardware {
            Err(raps::eval::EvalError::NoAdapter(m)) => {
                assert!(m.contains("only the software adapter"), "{m}")
            }
            Err(e) => panic!("expected NoAdapter, got {e}"),
            Ok(g) => panic!("opened {} with software_ok = false", g.describe()),
        }
    } else {
        assert!(!hardware.unwrap().is_software());
    }
}

use crate::common::case;

/// The default case on cycle `name` with model options changed by `f`.
fn case_with(name: &str, f: impl FnOnce(&mut raps::vehicle::Control)) -> Case {
    let mut p = raps::params::Params::defaults();
    f(&mut p.vehicle.control);
    p.vehicle.validate().unwrap();
    Case::new(
        p,
        raps::cycle::load(name).unwrap(),
        raps::cycle::ServiceLoad::default_reefer(),
    )
    .unwrap()
}

/// Random designs across every bank: n from `min_banks` to a bank-dependent maximum
/// (min+12; up to 40 for the small LFP banks), `soc_low ∈ [floor, 0.95]`,
/// `soc_high ∈ [soc_low + 0.05, 1]`.
fn random_designs(case: &Case, count: usize, seed: u64) -> Vec<Design> {
    let mut rng = StdRng::seed_from_u64(seed);
    let cat = &case.params.banks;
    (0..count)
        .map(|_| {
            let bank = rng.random_range(0..cat.bank.len());
            let b = &cat.bank[bank];
            let min = b.min_banks(case.peak_service_w);
            let max = if b.capacity_ah < 10.0 {
                min.max(40)
            } else {
                min + 12
            };
            let soc_low = rng.random_range(b.soc_floor()..=0.95);
            let soc_high = rng.random_range((soc_low + 0.05)..=1.0);
            Design {
                bank,
                banks: rng.random_range(min..=max),
                soc_low,
                soc_high,
                generator: 0,
            }
        })
        .collect()
}

/// Asserts two batches of day totals are identical, naming the first difference.
fn assert_same(a: &[DayTotals], b: &[DayTotals], what: &str) {
    assert_eq!(a.len(), b.len(), "{what}: lengths");
    if let Some(i) = (0..a.len()).find(|&i| a[i] != b[i]) {
        panic!("{what}: design {i} differs:\n{:?}\n{:?}", a[i], b[i]);
    }
}

fn rel(a: f64, b: f64) -> f64 {
    let d = (a - b).abs();
    if d == 0.0 {
        0.0
    } else {
        d / a.abs().max(b.abs()).max(1e-12)
    }
}

/// J without the infeasibility penalty (compared when feasibility flips at a boundary).
fn j_unpenalised(case: &Case, e: &Evaluation) -> f64 {
    if e.feasible {
        e.costs.objective
    } else {
        e.costs.objective - case.params.economics.infeasible_penalty
    }
}

/// Whether a design whose feasibility differs between CPU and GPU sits within [`NEAR`] of a
/// constraint boundary. Detected on the float64 reference, two ways:
/// 1. the SOC floor: CPU or GPU `SOC_min` within `NEAR` of `SOC_floor − 0.01`;
/// 2. perturbation: re-simulating on the CPU with one design quantity moved by a relative
///    `NEAR` (mass, pack resistance, capacity, discharge-current limit) or a threshold
///    moved by `NEAR` (SOC_low, SOC_high) flips feasibility. This covers the count
///    constraints (discriminant, over-current, overload vs the conventional van), whose
///    margins are per-step comparisons inside the trajectory.
///
/// Returns which test found it.
fn near_boundary(case: &Case, d: &Design, cpu: &Evaluation, gpu: &Evaluation) -> Option<String> {
    let model = case.design_model(d);
    let limit = model.pack.soc_floor - SOC_FLOOR_ALLOWANCE;
    for (who, e) in [("cpu", cpu), ("gpu", gpu)] {
        if (e.day.soc_min - limit).abs() <= NEAR {
            return Some(format!(
                "{who} soc_min {:.6} within {NEAR} of floor {limit:.6}",
                e.day.soc_min
            ));
        }
    }
    type Perturb = (&'static str, fn(&mut sim::DesignModel, f64));
    let perturbations: [Perturb; 6] = [
        ("mass", |m, s| m.mass_kg *= 1.0 + s * NEAR),
        ("resistance", |m, s| m.pack.resistance_ohm *= 1.0 + s * NEAR),
        ("capacity", |m, s| m.pack.capacity_ah *= 1.0 + s * NEAR),
        ("discharge limit", |m, s| {
            m.pack.discharge_current_max_a *= 1.0 + s * NEAR
        }),
        ("soc_low", |m, s| m.soc_low += s * NEAR),
        ("soc_high", |m, s| m.soc_high += s * NEAR),
    ];
    for (name, f) in perturbations {
        for s in [-1.0, 1.0] {
            let mut m = model.clone();
            f(&mut m, s);
            let day = sim::raps::simulate(case, &m, &mut ());
            let e = sim::finish(case, d, &m, &day);
            if e.feasible != cpu.feasible {
                return Some(format!("{name} {:+e} flips feasibility", s * NEAR));
            }
        }
    }
    None
}

fn out_dir() -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("target")
        .join("gpu-equivalence");
    if std::fs::create_dir_all(&dir).is_ok() {
        dir
    } else {
        std::env::temp_dir()
    }
}

/// Writes one CSV row per design with both outputs; returns the path.
fn write_csv(
    name: &str,
    case: &Case,
    designs: &[Design],
    cpu: &[Evaluation],
    gpu: &[Evaluation],
) -> PathBuf {
    let path = out_dir().join(format!("{name}.csv"));
    let mut f = std::io::BufWriter::new(std::fs::File::create(&path).expect("create csv"));
    writeln!(
        f,
        "index,design,cpu_j,gpu_j,rel_j,cpu_fuel_l,gpu_fuel_l,rel_fuel,cpu_feasible,gpu_feasible,cpu_flags,gpu_flags,\
         cpu_soc_min,gpu_soc_min,cpu_soc_final,gpu_soc_final,cpu_overload,gpu_overload,cpu_no_root,gpu_no_root,\
         cpu_over_current,gpu_over_current,cpu_regen_j,gpu_regen_j,cpu_engine_charge_j,gpu_engine_charge_j"
    )
    .unwrap();
    for (i, ((d, c), g)) in designs.iter().zip(cpu).zip(gpu).enumerate() {
        writeln!(
            f,
            "{i},{},{},{},{:e},{},{},{:e},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            d.label(&case.params.banks),
            c.costs.objective,
            g.costs.objective,
            rel(c.costs.objective, g.costs.objective),
            c.fuel_l_per_day,
            g.fuel_l_per_day,
            rel(c.fuel_l_per_day, g.fuel_l_per_day),
            c.feasible,
            g.feasible,
            c.flags,
            g.flags,
            c.day.soc_min,
            g.day.soc_min,
            c.day.soc_final,
            g.day.soc_final,
            c.day.overload_steps,
            g.day.overload_steps,
            c.day.no_root_steps,
            g.day.no_root_steps,
            c.day.over_current_steps,
            g.day.over_current_steps,
            c.day.regen_j,
            g.day.regen_j,
            c.day.engine_charge_j,
            g.day.engine_charge_j,
        )
        .unwrap();
    }
    path
}

/// Compares GPU and CPU on `count` random designs of cycle `name`; returns the problems.
fn compare_cycle(gpu: &mut GpuEvaluator, name: &str, count: usize, seed: u64) -> Vec<String> {
    compare_case(gpu, name, &case(name), count, seed)
}

/// Compares GPU and CPU on `count` random designs of `case` (named `name`); returns the
/// problems.
fn compare_case(
    gpu: &mut GpuEvaluator,
    name: &str,
    case: &Case,
    count: usize,
    seed: u64,
) -> Vec<String> {
    let case = case.clone();
    let designs = random_designs(&case, count, seed);
    let t = Instant::now();
    let g = gpu.evaluate(&case, &designs).expect("GPU evaluate");
    let tg = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let c = CpuEvaluator::new(None)
        .evaluate(&case, &designs)
        .expect("CPU evaluate");
    let tc = t.elapsed().as_secs_f64();

    let mut problems = Vec::new();
    let (mut tight_j, mut tight_fuel, mut flips, mut worst_j, mut worst_fuel) =
        (0, 0, 0, 0.0f64, 0.0f64);
    for (i, ((d, ce), ge)) in designs.iter().zip(&c).zip(&g).enumerate() {
        let (cj, gj) = if ce.feasible == ge.feasible {
            (ce.costs.objective, ge.costs.objective)
        } else {
            flips += 1;
            match near_boundary(&case, d, ce, ge) {
                Some(why) => eprintln!("{name} design {i} ({}): feasibility cpu {} gpu {} — near a boundary: {why}",
                    d.label(&case.params.banks), ce.feasible, ge.feasible),
                None => problems.push(format!(
                    "{name} design {i} ({}): feasibility cpu {} (flags {}) gpu {} (flags {}), not near a boundary",
                    d.label(&case.params.banks), ce.feasible, ce.flags, ge.feasible, ge.flags
                )),
            }
            (j_unpenalised(&case, ce), j_unpenalised(&case, ge))
        };
        let rj = rel(cj, gj);
        let rf = rel(ce.fuel_l_per_day, ge.fuel_l_per_day);
        worst_j = worst_j.max(rj);
        worst_fuel = worst_fuel.max(rf);
        tight_j += (rj <= TIGHT) as usize;
        tight_fuel += (rf <= TIGHT) as usize;
        if rj > LOOSE || rf > LOOSE {
            problems.push(format!(
                "{name} design {i} ({}): rel J {rj:e}, rel fuel {rf:e} > {LOOSE}",
                d.label(&case.params.banks)
            ));
        }
    }
    let n = designs.len();
    eprintln!(
        "{name}: {n} designs × {} steps; GPU {tg:.2} s (kernel {:.2} s), CPU {tc:.2} s; \
         within {TIGHT}: J {tight_j}, fuel {tight_fuel}; worst rel J {worst_j:e}, fuel {worst_fuel:e}; feasibility flips {flips}",
        case.len(),
        gpu.last_kernel_seconds().unwrap_or(f64::NAN)
    );
    if (tight_j as f64) < 0.99 * n as f64 || (tight_fuel as f64) < 0.99 * n as f64 {
        problems.push(format!(
            "{name}: only {tight_j} (J) / {tight_fuel} (fuel) of {n} designs within {TIGHT}"
        ));
    }
    if !problems.is_empty() {
        let path = write_csv(&format!("{name}-seed{seed}"), &case, &designs, &c, &g);
        problems.push(format!(
            "{name}: both outputs written to {}",
            path.display()
        ));
    }
    problems
}

/// ≥ 10,000 random designs over three cycles (industry_partner, general, nycc).
#[test]
fn gpu_matches_cpu_on_random_designs() {
    let Some(mut g) = gpu() else { return };
    let mut problems = Vec::new();
    let plan = [
        ("industry_partner", 5000, 11),
        ("general", 3000, 12),
        ("nycc", 6000, 13),
    ];
    assert!(plan.iter().map(|p| p.1).sum::<usize>() >= 10_000);
    for (name, count, seed) in plan {
        problems.extend(compare_cycle(&mut g, name, count, seed));
    }
    assert!(problems.is_empty(), "GPU vs CPU:\n{}", problems.join("\n"));
}

/// The best design of a batch by the GPU, re-evaluated on the CPU, is as good as the
/// CPU's own best (relative 1e-4).
#[test]
fn gpu_best_design_is_cpu_best() {
    let Some(mut g) = gpu() else { return };
    for (name, seed) in [("industry_partner", 21), ("nycc", 22)] {
        let case = case(name);
        let designs = random_designs(&case, 1500, seed);
        let ge = g.evaluate(&case, &designs).unwrap();
        let ce = CpuEvaluator::new(None).evaluate(&case, &designs).unwrap();
        let argmin = |e: &[Evaluation]| {
            (0..e.len())
                .min_by(|&a, &b| e[a].costs.objective.total_cmp(&e[b].costs.objective))
                .unwrap()
        };
        let gi = argmin(&ge);
        let ci = argmin(&ce);
        let g_best_on_cpu = sim::evaluate(&case, &designs[gi]).costs.objective;
        let cpu_best = ce[ci].costs.objective;
        assert!(
            rel(g_best_on_cpu, cpu_best) <= TIGHT,
            "{name}: GPU best {} (J on CPU {g_best_on_cpu}) vs CPU best {} (J {cpu_best})",
            designs[gi].label(&case.params.banks),
            designs[ci].label(&case.params.banks)
        );
    }
}

/// Repeated calls reuse the context and the case cache: two calls on one case, a call on a
/// second case, and a return to the first all equal fresh evaluators' results.
#[test]
fn gpu_repeated_calls_reuse_context() {
    let Some(mut g) = gpu() else { return };
    let a = case("nycc");
    let b = case("udds");
    let da = random_designs(&a, 300, 31);
    let db = random_designs(&b, 200, 32);
    let a1 = g.days(&a, &da).unwrap();
    let a2 = g.days(&a, &da).unwrap();
    let b1 = g.days(&b, &db).unwrap();
    let a3 = g.days(&a, &da[..150]).unwrap();
    assert_same(&a1, &a2, "second call on the same case");
    assert_same(&a1[..150], &a3, "return to the first case");
    let fresh_a = gpu().unwrap().days(&a, &da).unwrap();
    let fresh_b = gpu().unwrap().days(&b, &db).unwrap();
    assert_same(&a1, &fresh_a, "fresh evaluator, first case");
    assert_same(&b1, &fresh_b, "fresh evaluator, second case");
    assert!(g.last_kernel_seconds().is_some());
    // An empty batch is fine.
    assert!(g.days(&a, &[]).unwrap().is_empty());
}

/// Chunked batches (several dispatches) give the same results as one dispatch.
#[test]
fn gpu_chunking_is_invisible() {
    let Some(mut g) = gpu() else { return };
    let c = case("nycc");
    let d = random_designs(&c, 1000, 41);
    let whole = g.days(&c, &d).unwrap();
    assert_eq!(g.last_fallback_designs(), 0, "{:?}", g.take_notices());
    assert_eq!(g.last_chunks(), &[1000]);
    g.set_max_chunk(300);
    let parts = g.days(&c, &d).unwrap();
    assert_eq!(g.last_chunks(), &[300, 300, 300, 100]);
    assert_same(&whole, &parts, "chunked vs whole");
}

/// A failing chunk is retried smaller; when failures persist the rest goes to the CPU, and
/// results already finished are kept.
#[test]
fn gpu_failures_retry_then_fall_back() {
    let Some(mut g) = gpu() else { return };
    let c = case("nycc");
    let d = random_designs(&c, 800, 51);
    let want = g.days(&c, &d).unwrap();
    let cpu = CpuEvaluator::new(None).days(&c, &d).unwrap();
    // One failure: the chunk is retried at a quarter of its size, all on the GPU.
    g.set_max_chunk(400);
    g.inject_chunk_failures(0, 1);
    let got = g.days(&c, &d).unwrap();
    assert_same(&got, &want, "after one retried chunk");
    assert_eq!(g.last_fallback_designs(), 0);
    assert_eq!(g.last_chunks()[0], 100);
    assert_eq!(g.last_chunks().iter().sum::<usize>(), 800);
    // Two good chunks, then every try fails: those 400 designs keep their GPU results, the
    // other 400 are evaluated on the CPU. (GPU and CPU results differ in the last bits, so
    // exact equality tells which evaluated a design.)
    g.set_max_chunk(200);
    g.inject_chunk_failures(2, 1000);
    let got = g.days(&c, &d).unwrap();
    g.inject_chunk_failures(0, 0);
    assert_eq!(got.len(), d.len());
    assert_eq!(g.last_chunks(), &[200, 200]);
    assert_eq!(g.last_fallback_designs(), 400);
    let from_gpu = (0..d.len())
        .filter(|&i| got[i] == want[i] && want[i] != cpu[i])
        .count();
    let from_cpu = (0..d.len())
        .filter(|&i| got[i] == cpu[i] && want[i] != cpu[i])
        .count();
    let either = (0..d.len())
        .filter(|&i| got[i] == want[i] || got[i] == cpu[i])
        .count();
    assert_eq!(either, d.len(), "every result is the GPU's or the CPU's");
    let differ = (0..d.len()).filter(|&i| want[i] != cpu[i]).count();
    assert!(
        from_gpu <= 400 && from_cpu <= 400 && from_gpu + from_cpu == differ,
        "gpu {from_gpu}, cpu {from_cpu}, differ {differ}"
    );
    assert!(
        from_gpu > 300 && from_cpu > 300,
        "gpu {from_gpu}, cpu {from_cpu}"
    );
    assert!(g.last_kernel_seconds().is_none());
    // The evaluator still works on the GPU afterwards.
    assert_same(&g.days(&c, &d).unwrap(), &want, "GPU after the fallback");
    assert_eq!(g.last_fallback_designs(), 0);
}

/// The model options follow the reference on the GPU too: the shutdown delay (30 s and
/// 120 s, the stop-table flag) and the pre-amendment `wheel_only` regen rule (a case
/// constant of the kernel).
#[test]
fn gpu_matches_cpu_with_model_options() {
    let Some(mut g) = gpu() else { return };
    let mut problems = Vec::new();
    for (label, cycle, delay, rule, count, seed) in [
        (
            "industry_partner delay 30 s",
            "industry_partner",
            30.0,
            RegenRule::Surplus,
            1000,
            61,
        ),
        (
            "general delay 120 s",
            "general",
            120.0,
            RegenRule::Surplus,
            600,
            62,
        ),
        (
            "general wheel_only",
            "general",
            0.0,
            RegenRule::WheelOnly,
            600,
            63,
        ),
        (
            "nycc delay 30 s wheel_only",
            "nycc",
            30.0,
            RegenRule::WheelOnly,
            2000,
            64,
        ),
    ] {
        let case = case_with(cycle, |c| {
            c.idle_shutdown_delay_s = delay;
            c.regen_rule = rule;
        });
        problems.extend(compare_case(&mut g, label, &case, count, seed));
    }
    assert!(problems.is_empty(), "GPU vs CPU:\n{}", problems.join("\n"));
}

/// Relative tolerances of a GPU ledger term against the CPU's, as a share of the fuel
/// energy: 99 % of designs within [`TIGHT`], every design within [`LOOSE`].
#[test]
fn gpu_ledger_matches_cpu() {
    let Some(mut g) = gpu() else { return };
    let mut problems = Vec::new();
    for (name, rule, count, seed) in [
        ("industry_partner", RegenRule::Surplus, 800, 71),
        ("general", RegenRule::Surplus, 400, 72),
        ("general", RegenRule::WheelOnly, 300, 73),
    ] {
        let case = case_with(name, |c| c.regen_rule = rule);
        let designs = random_designs(&case, count, seed);
        let gl = g.days_with_ledger(&case, &designs).expect("GPU ledger");
        let cl = CpuEvaluator::new(None)
            .days_with_ledger(&case, &designs)
            .expect("CPU ledger");
        // The ledger pipeline's totals are the plain pipeline's.
        let plain = g.days(&case, &designs).unwrap();
        for (i, ((gd, _), pd)) in gl.iter().zip(&plain).enumerate() {
            if rel(gd.fuel_l, pd.fuel_l) > 1e-6 || rel(gd.soc_final, pd.soc_final) > 1e-6 {
                problems.push(format!("{name} design {i}: ledger pipeline totals differ"));
            }
        }
        let mut tight = 0;
        let mut worst = (0.0f64, String::new(), 0usize);
        let mut worst_closure = 0.0f64;
        for (i, ((_, gl), (_, cl))) in gl.iter().zip(&cl).enumerate() {
            let scale = cl.scale_j();
            let terms = ledger_terms(gl).into_iter().zip(ledger_terms(cl));
            let mut design_worst = 0.0f64;
            for ((term, a), (_, b)) in terms {
                let r = (a - b).abs() / scale;
                design_worst = design_worst.max(r);
                if r > worst.0 {
                    worst = (r, term.clone(), i);
                }
                if r > LOOSE {
                    problems.push(format!(
                        "{name} {rule:?} design {i}: ledger {term} GPU {a} vs CPU {b} J"
                    ));
                }
            }
            tight += (design_worst <= TIGHT) as usize;
            worst_closure = worst_closure.max(gl.closure());
        }
        eprintln!(
            "{name} {rule:?}: {count} ledgers; within {TIGHT} of fuel energy: {tight}; worst {:e} ({} of design {}); GPU closure worst {worst_closure:e}",
            worst.0, worst.1, worst.2
        );
        if (tight as f64) < 0.99 * count as f64 {
            problems.push(format!(
                "{name}: only {tight} of {count} ledgers within {TIGHT}"
            ));
        }
        if worst_closure > GPU_CLOSES {
            problems.push(format!(
                "{name}: GPU ledger closes only to {worst_closure:e}"
            ));
        }
    }
    assert!(
        problems.is_empty(),
        "GPU vs CPU ledgers:\n{}",
        problems.join("\n")
    );
}

/// How closely the float32 GPU ledger closes, relative to the fuel energy.
const GPU_CLOSES: f64 = 1e-6;

/// Every term of a ledger, named (through its JSON form, so no term is left out).
fn ledger_terms(l: &Ledger) -> Vec<(String, f64)> {
    let v = serde_json::to_value(l).unwrap();
    v.as_object()
        .unwrap()
        .iter()
        .map(|(n, x)| (n.clone(), x.as_f64().unwrap()))
        .collect()
}
