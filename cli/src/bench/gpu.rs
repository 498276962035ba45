//! `raps bench`, the GPU part: the adapter and its features (stderr), then for each kernel
//! precision the adapter runs (float32; float64 where it has `SHADER_F64`, unless
//! `RAPS_GPU_PRECISION` names one) the end-to-end and kernel-only rows of the table, a
//! breakdown of the best run (host preparation, upload, kernel, readback, finishing; the
//! kernel timed by GPU timestamps where the adapter has them, else by host clocks), the host
//! path per design against the uncached path it replaced, and which precision `auto` picks.
//! `--gpu-check N` adds the GPU-vs-CPU comparison on N random designs of the bench cycle and
//! on N (vehicle, day) pairs of a small fleet.

use super::{BenchArgs, Row};
use crate::progress::Bar;
use crate::{BackendArg, print_notices};
use anyhow::Result;
use clap::Args;
use raps::cycle::{self, ServiceLoad};
use raps::design::{Design, random_designs};
use raps::eval::EvalOptions;
use raps::eval::gpu::GpuEvaluator;
use raps::eval::gpu::host::uncached_record;
use raps::eval::gpu::layout::Precision;
use raps::eval::gpu::mirror::Narrow;
use raps::eval::gpu::timing::{Breakdown, KernelTimer, PrecisionSetting};
use raps::eval::{Evaluator, Pair, cpu::CpuEvaluator, finish_all};
use raps::params::{ParamSources, Params};
use raps::progress::Progress;
use raps::sim::{Case, Evaluation};
use std::time::Instant;

#[derive(Debug, Args)]
pub struct GpuBenchArgs {
    /// GPU: also compare the GPU with the CPU (float64 reference) on this many random
    /// designs of the bench cycle and as many (vehicle, day) pairs of a small fleet, in each
    /// precision; prints the share within tolerance and the worst errors.
    #[arg(long, value_name = "N")]
    pub gpu_check: Option<usize>,
}

/// Opens the GPU for `--backend`: `gpu` takes any adapter; `auto` follows
/// [`raps::eval::make`]'s rule (software adapters only when asked for): `Ok(Err(why))`
/// when `auto` passes over the GPU.
pub fn open(
    backend: BackendArg,
    options: &EvalOptions,
) -> Result<std::result::Result<GpuEvaluator, String>> {
    match backend {
        BackendArg::Gpu => Ok(Ok(GpuEvaluator::open(options, true)?)),
        _ => match GpuEvaluator::open(options, options.gpu.software_ok_for_auto()) {
            Ok(g) => Ok(Ok(g)),
            Err(e) if options.gpu.require => Err(e.into()),
            Err(e) => Ok(Err(e.to_string())),
        },
    }
}

/// The GPU batch for about `target_s` per timing: 512 designs timed once, scaled.
fn batch_size(g: &mut GpuEvaluator, case: &Case, target_s: f64, bar: &mut Bar) -> Result<usize> {
    const PROBE: usize = 512;
    bar.stage(&format!("GPU: sizing the batch ({PROBE} designs)"), None);
    let designs = random_designs(&case.params.banks, case.peak_service_w, PROBE, 12, 11);
    g.evaluate(case, &designs[..64])?;
    let t = Instant::now();
    g.evaluate(case, &designs)?;
    let per_design = t.elapsed().as_secs_f64() / PROBE as f64;
    let n = (target_s / per_design.max(1e-12)) as usize / PROBE * PROBE;
    Ok(n.clamp(PROBE, 1 << 20))
}

/// The best of `repeat` `evaluate` calls on `designs` (after a warm-up): wall seconds and
/// that run's breakdown.
fn time(
    g: &mut GpuEvaluator,
    case: &Case,
    designs: &[Design],
    repeat: usize,
    bar: &mut Bar,
    what: &str,
) -> Result<(f64, Breakdown)> {
    let repeat = repeat.max(1);
    bar.stage(
        &format!(
            "{what}: {} designs, warm-up and {repeat} timed runs",
            designs.len()
        ),
        Some(repeat as u64 + 1),
    );
    g.evaluate(case, &designs[..designs.len().min(64)])?;
    bar.advance(1);
    let mut best = (f64::INFINITY, Breakdown::default());
    for _ in 0..repeat {
        let t = Instant::now();
        g.evaluate(case, designs)?;
        let s = t.elapsed().as_secs_f64();
        if s < best.0 {
            best = (s, *g.last_breakdown());
        }
        bar.advance(1);
    }
    bar.finish();
    Ok(best)
}

/// The host path per design before the cache, on `designs` (at most 65,536 of them): the
/// records built serially with `Case::design_model` each, and `eval::finish_all`
/// (in parallel, `Case::design_model` each). Nanoseconds per design.
fn old_host_path(case: &Case, designs: &[Design], days: &[raps::sim::DayTotals]) -> (f64, f64) {
    let n = designs.len().min(1 << 16);
    let t = Instant::now();
    let recs: Vec<_> = designs[..n]
        .iter()
        .map(|d| uncached_record(case, d).narrow())
        .collect();
    let prep = t.elapsed().as_secs_f64() / n as f64 * 1e9;
    std::hint::black_box(recs);
    let t = Instant::now();
    std::hint::black_box(finish_all(case, &designs[..n], &days[..n]));
    let finish = t.elapsed().as_secs_f64() / n as f64 * 1e9;
    (prep, finish)
}

/// The precisions to time: one if the options (`RAPS_GPU_PRECISION`) name it, else every
/// one the adapter runs.
fn precisions(g: &GpuEvaluator, options: &EvalOptions) -> Vec<Precision> {
    match options.gpu.precision {
        PrecisionSetting::Fixed(p) => vec![p],
        _ => Precision::ALL
            .into_iter()
            .filter(|&p| p == Precision::F32 || g.supports_f64())
            .collect(),
    }
}

/// Times the GPU paths, adds their rows to `rows` and prints the breakdown, the host path
/// and (with `--gpu-check`) the comparison; returns the text printed after the main table.
// long: the GPU timings and their breakdown in the order they print.
pub fn run(
    mut g: GpuEvaluator,
    case: &Case,
    a: &BenchArgs,
    options: &EvalOptions,
    bar: &mut Bar,
    rows: &mut Vec<Row>,
) -> Result<Vec<String>> {
    for line in g.adapter_report() {
        eprintln!("GPU {line}");
    }
    let mut after = Vec::new();
    let steps = case.len() as f64;
    let mut breakdowns = Vec::new();
    for p in precisions(&g, options) {
        g.set_precision(PrecisionSetting::Fixed(p))?;
        let n = match a.gpu_designs {
            Some(n) => n.max(1),
            None => batch_size(&mut g, case, 1.0, bar)?,
        };
        let designs = random_designs(&case.params.banks, case.peak_service_w, n, 12, 7);
        let path = format!("GPU {}", g.describe());
        let (wall, bd) = time(&mut g, case, &designs, a.repeat, bar, &path)?;
        rows.push(Row {
            path: format!("{path}, end to end (evaluate)"),
            designs: n,
            seconds: wall,
        });
        rows.push(Row {
            path: format!("{path}, kernel only"),
            designs: n,
            seconds: bd.kernel_s,
        });
        let days: Vec<_> = g.days(case, &designs[..n.min(1 << 16)])?;
        let (old_prep, old_finish) = old_host_path(case, &designs, &days);
        breakdowns.push((p, n, wall, bd, old_prep, old_finish));
        print_notices(&mut g);
    }
    after.push(String::new());
    after.push(format!(
        "GPU breakdown of the best run ({} steps per design; parts overlap: chunks are double-buffered)",
        steps
    ));
    after.push(format!(
        "{:<9} {:>8} {:>10} {:>10} {:>10} {:>10} {:>10} {:>10}  {:>13} {:>13}  kernel timer",
        "precision",
        "designs",
        "prep s",
        "upload s",
        "kernel s",
        "readback s",
        "finish s",
        "wall s",
        "kernel d-s/s",
        "e2e d-s/s"
    ));
    for (p, n, wall, bd, _, _) in &breakdowns {
        let ds = *n as f64 * steps;
        after.push(format!(
            "{:<9} {:>8} {:>10.4} {:>10.4} {:>10.4} {:>10.4} {:>10.4} {:>10.4}  {:>13.3e} {:>13.3e}  {}{}",
            p.name(),
            n,
            bd.host_prep_s,
            bd.upload_s,
            bd.kernel_s,
            bd.readback_s,
            bd.finish_s,
            wall,
            ds / bd.kernel_s.max(1e-12),
            ds / wall.max(1e-12),
            match bd.timer {
                Some(KernelTimer::Timestamps) => "GPU timestamps",
                _ => "host clocks",
            },
            if bd.copy_timed {
                " (readback copy on GPU timestamps too)"
            } else {
                ""
            }
        ));
    }
    after.push(String::new());
    after.push(
        "GPU host path per design (ns): preparation (records) and finishing (end of day, cost)"
            .into(),
    );
    after.push(format!(
        "{:<9} {:>14} {:>14} {:>14} {:>14}",
        "precision", "prep, before", "prep, now", "finish, before", "finish, now"
    ));
    for (p, n, _, bd, old_prep, old_finish) in &breakdowns {
        after.push(format!(
            "{:<9} {:>14.1} {:>14.1} {:>14.1} {:>14.1}",
            p.name(),
            old_prep,
            bd.host_prep_s / *n as f64 * 1e9,
            old_finish,
            bd.finish_s / *n as f64 * 1e9
        ));
    }
    after.push(
        "  before: DesignGpu::from_design serially (Case::design_model each) and eval::finish_all \
         (Case::design_model each, rayon); now: blocks cached per (bank, count), built and \
         finished in parallel, finishing overlapping the next chunk's kernel"
            .into(),
    );
    // What `auto` picks.
    if options.gpu.precision == PrecisionSetting::Auto && g.supports_f64() {
        g.set_precision(PrecisionSetting::Auto)?;
        let probe = random_designs(&case.params.banks, case.peak_service_w, 64, 12, 13);
        g.days(case, &probe)?;
        for n in g.take_notices() {
            after.push(format!("auto: {n}"));
        }
    } else if !g.supports_f64() {
        after.push("auto: f32 (the adapter has no SHADER_F64)".into());
    }
    if let Some(n) = a.gpu.gpu_check {
        after.extend(check(&mut g, case, n.max(1), options, bar)?);
    }
    Ok(after)
}

/// Share within `tol` and worst relative errors of J and fuel, and feasibility flips.
fn stats(gpu: &[Evaluation], cpu: &[Evaluation], tol: f64) -> String {
    let rel = |a: f64, b: f64| {
        let d = (a - b).abs();
        if d == 0.0 {
            0.0
        } else {
            d / a.abs().max(b.abs()).max(1e-12)
        }
    };
    let (mut within, mut flips, mut wj, mut wf) = (0usize, 0usize, 0.0f64, 0.0f64);
    for (g, c) in gpu.iter().zip(cpu) {
        let rj = rel(g.costs.objective, c.costs.objective);
        let rf = rel(g.fuel_l_per_day, c.fuel_l_per_day);
        if g.feasible != c.feasible {
            flips += 1;
        } else {
            wj = wj.max(rj);
        }
        wf = wf.max(rf);
        within += (rj <= tol && rf <= tol) as usize;
    }
    format!(
        "{within} of {} within {tol:e} (J and fuel); worst rel J {wj:.3e} (same feasibility), fuel {wf:.3e}; feasibility flips {flips}",
        gpu.len()
    )
}

/// A small fleet's days: three presets (the default van also loaded heavier) on four
/// shipped cycles.
fn fleet() -> Result<Vec<Case>> {
    let mut out = Vec::new();
    for (preset, cargo) in [
        (None, None),
        (None, Some(900.0)),
        (Some("ford_transit_250"), None),
        (Some("isuzu_npr_hd_diesel"), None),
    ] {
        let mut p = Params::load(&ParamSources {
            vehicle: preset.map(str::to_string),
            ..Default::default()
        })?;
        if let Some(kg) = cargo {
            p.vehicle.body.cargo_mass_kg = kg;
        }
        for c in ["udds", "nycc", "hwfet", "industry_partner"] {
            out.push(Case::new(
                p.clone(),
                cycle::load(c)?,
                ServiceLoad::default_reefer(),
            )?);
        }
    }
    Ok(out)
}

/// GPU against the CPU on `n` designs of `case` and `n` fleet pairs, in each precision.
fn check(
    g: &mut GpuEvaluator,
    case: &Case,
    n: usize,
    options: &EvalOptions,
    bar: &mut Bar,
) -> Result<Vec<String>> {
    let mut out = vec![
        String::new(),
        format!(
            "GPU vs CPU (float64 reference), {n} designs of {} and {n} fleet pairs",
            case.cycle.name
        ),
    ];
    bar.stage(&format!("check: CPU on {n} designs"), None);
    let designs = random_designs(&case.params.banks, case.peak_service_w, n, 12, 17);
    let mut cpu = CpuEvaluator::from_options(options);
    let t = Instant::now();
    let c1 = cpu.evaluate(case, &designs)?;
    let cpu_s = t.elapsed().as_secs_f64();
    let cases = fleet()?;
    let refs: Vec<&Case> = cases.iter().collect();
    let fleet_designs = random_designs(&cases[0].params.banks, cases[0].peak_service_w, n, 12, 19);
    let pairs: Vec<Pair> = fleet_designs
        .into_iter()
        .enumerate()
        .map(|(i, design)| Pair {
            case: (i.wrapping_mul(7919) % refs.len()) as u32,
            design,
        })
        .collect();
    bar.stage(&format!("check: CPU on {n} fleet pairs"), None);
    let t = Instant::now();
    let c2 = cpu.evaluate_multi(&refs, &pairs)?;
    let cpu2_s = t.elapsed().as_secs_f64();
    for p in precisions(g, options) {
        g.set_precision(PrecisionSetting::Fixed(p))?;
        let tol = match p {
            Precision::F32 => 1e-4,
            Precision::F64 => 1e-12,
        };
        bar.stage(&format!("check: GPU {p} on {n} designs"), None);
        let t = Instant::now();
        let g1 = g.evaluate(case, &designs)?;
        let g1_s = t.elapsed().as_secs_f64();
        let fb1 = g.last_fallback_designs();
        bar.stage(&format!("check: GPU {p} on {n} fleet pairs"), None);
        let t = Instant::now();
        let g2 = g.evaluate_multi(&refs, &pairs)?;
        let g2_s = t.elapsed().as_secs_f64();
        let fb2 = g.last_fallback_designs();
        out.push(format!(
            "{p} single case: {} (GPU {g1_s:.2} s, CPU {cpu_s:.2} s{})",
            stats(&g1, &c1, tol),
            if fb1 > 0 {
                format!(", {fb1} on the CPU fallback")
            } else {
                String::new()
            }
        ));
        out.push(format!(
            "{p} multi-case ({} cases): {} (GPU {g2_s:.2} s, CPU {cpu2_s:.2} s{})",
            refs.len(),
            stats(&g2, &c2, tol),
            if fb2 > 0 {
                format!(", {fb2} on the CPU fallback")
            } else {
                String::new()
            }
        ));
        print_notices(g);
    }
    bar.finish();
    Ok(out)
}
