//! Bulk evaluation: one interface, a batch of designs in, one [`Evaluation`] per design out.
//!
//! Backends:
//! - [`cpu::CpuEvaluator`]: rayon over designs, float64, bit-identical to
//!   [`crate::sim::evaluate`]: the vector path ([`simd`], AVX-512/AVX2 lanes) or the
//!   reference day loop itself (the scalar path);
//! - [`gpu::GpuEvaluator`]: WGSL compute kernel (`shaders/evaluate.wgsl`), float32, one
//!   invocation per design looping over the steps.
//!
//! Backends compute only the day totals ([`DayTotals`]); the end of day, feasibility and
//! cost are applied by [`crate::sim::finish`] on the host for every backend alike.

pub mod cpu;
pub mod gpu;
pub mod options;
pub mod simd;

pub use options::{EvalOptions, GpuOptions};

use crate::design::Design;
use crate::sim::{self, Case, DayTotals, Evaluation, Ledger};
use rayon::prelude::*;
use std::fmt;

/// Which evaluator to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Backend {
    /// A hardware GPU adapter when there is one, else the CPU (a software Vulkan driver such
    /// as lavapipe is used only by `gpu`, or when [`GpuOptions`] require a GPU or name an
    /// adapter).
    #[default]
    Auto,
    /// The GPU (an error when no adapter is found).
    Gpu,
    /// The CPU (rayon, float64).
    Cpu,
}

/// An evaluation failure (never a property of a design: infeasible designs are data).
#[derive(Debug, Clone, thiserror::Error)]
pub enum EvalError {
    #[error("no GPU adapter found{0}")]
    NoAdapter(String),
    #[error("GPU error: {0}")]
    Gpu(String),
    #[error("GPU device lost or out of memory: {0}")]
    DeviceLost(String),
    #[error("design {index}: {problem}")]
    BadDesign { index: usize, problem: String },
}

/// Evaluates batches of designs on a case.
pub trait Evaluator: Send {
    /// Human-readable backend description (device name, backend, type; or CPU threads).
    fn describe(&self) -> String;

    /// Short backend name: `cpu` or `gpu`.
    fn kind(&self) -> &'static str;

    /// Seconds the device spent on the last batch (GPU kernels to readback), when known.
    fn last_kernel_seconds(&self) -> Option<f64> {
        None
    }

    /// Day totals of each design, in order.
    fn days(&mut self, case: &Case, designs: &[Design]) -> Result<Vec<DayTotals>, EvalError>;

    /// Notices since the last call (e.g. a GPU batch that fell back to the CPU), oldest first.
    /// The library never prints: the caller shows them.
    fn take_notices(&mut self) -> Vec<String> {
        Vec::new()
    }

    /// Day totals and the energy ledger (docs/model.md §16) of each design, in order; the
    /// totals are those of [`Evaluator::days`] on the same backend. Slower than `days`, so the
    /// optimisers never ask for it. The default runs the float64 reference on this thread.
    fn days_with_ledger(
        &mut self,
        case: &Case,
        designs: &[Design],
    ) -> Result<Vec<(DayTotals, Ledger)>, EvalError> {
        check_designs(case, designs)?;
        Ok(designs
            .iter()
            .map(|d| sim::raps::simulate_with_ledger(case, &case.design_model(d), &mut ()))
            .collect())
    }

    /// Full §15 outputs of each design, in order.
    fn evaluate(&mut self, case: &Case, designs: &[Design]) -> Result<Vec<Evaluation>, EvalError> {
        let days = self.days(case, designs)?;
        Ok(finish_all(case, designs, &days))
    }

    /// Day totals of a multi-case batch: `pairs[i]` is design `pairs[i].design` on case
    /// `cases[pairs[i].case]`; results in the order of `pairs`. A case is a vehicle's
    /// parameters with one day's cycle, service load and prices, so one call can hold many
    /// vehicles and days. The default groups the pairs by case and calls [`Evaluator::days`]
    /// once per case; backends override it to evaluate the whole batch at once.
    fn days_multi(&mut self, cases: &[&Case], pairs: &[Pair]) -> Result<Vec<DayTotals>, EvalError> {
        check_pairs(cases, pairs)?;
        let mut by_case: Vec<Vec<usize>> = vec![Vec::new(); cases.len()];
        for (i, p) in pairs.iter().enumerate() {
            by_case[p.case as usize].push(i);
        }
        let mut out: Vec<Option<DayTotals>> = vec![None; pairs.len()];
        for (c, idx) in by_case.iter().enumerate() {
            if idx.is_empty() {
                continue;
            }
            let designs: Vec<Design> = idx.iter().map(|&i| pairs[i].design).collect();
            for (&i, day) in idx.iter().zip(self.days(cases[c], &designs)?) {
                out[i] = Some(day);
            }
        }
        Ok(out
            .into_iter()
            .map(|d| d.expect("every pair evaluated"))
            .collect())
    }

    /// Full §15 outputs of a multi-case batch, in the order of `pairs`.
    fn evaluate_multi(
        &mut self,
        cases: &[&Case],
        pairs: &[Pair],
    ) -> Result<Vec<Evaluation>, EvalError> {
        let days = self.days_multi(cases, pairs)?;
        Ok(pairs
            .par_iter()
            .zip(days.par_iter())
            .map(|(p, day)| {
                let case = cases[p.case as usize];
                sim::finish(case, &p.design, &case.design_model(&p.design), day)
            })
            .collect())
    }
}

/// One entry of a multi-case batch: a design on one of the batch's cases.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pair {
    /// Index into the batch's cases.
    pub case: u32,
    pub design: Design,
}

/// Checks that every pair names a case of the batch and a valid design of that case.
pub fn check_pairs(cases: &[&Case], pairs: &[Pair]) -> Result<(), EvalError> {
    for (index, p) in pairs.iter().enumerate() {
        let Some(case) = cases.get(p.case as usize) else {
            return Err(EvalError::BadDesign {
                index,
                problem: format!(
                    "case index {} out of range (batch has {} cases)",
                    p.case,
                    cases.len()
                ),
            });
        };
        check_designs(case, std::slice::from_ref(&p.design)).map_err(|e| match e {
            EvalError::BadDesign { problem, .. } => EvalError::BadDesign { index, problem },
            other => other,
        })?;
    }
    Ok(())
}

/// Applies [`sim::finish`] to a batch (in parallel).
pub fn finish_all(case: &Case, designs: &[Design], days: &[DayTotals]) -> Vec<Evaluation> {
    designs
        .par_iter()
        .zip(days.par_iter())
        .map(|(d, day)| sim::finish(case, d, &case.design_model(d), day))
        .collect()
}

/// Checks that every design names a bank of the case's catalogue and has ≥ 1 bank.
pub fn check_designs(case: &Case, designs: &[Design]) -> Result<(), EvalError> {
    let nb = case.params.banks.bank.len();
    for (index, d) in designs.iter().enumerate() {
        if d.bank >= nb {
            return Err(EvalError::BadDesign {
                index,
                problem: format!("bank index {} out of range (catalogue has {nb})", d.bank),
            });
        }
        if d.banks == 0 {
            return Err(EvalError::BadDesign {
                index,
                problem: "0 banks".into(),
            });
        }
        if !(d.soc_low.is_finite() && d.soc_high.is_finite()) {
            return Err(EvalError::BadDesign {
                index,
                problem: "non-finite threshold".into(),
            });
        }
        if d.generator != case.generator_id {
            return Err(EvalError::BadDesign {
                index,
                problem: format!(
                    "generator option {} on a case built with generator option {}",
                    d.generator, case.generator_id
                ),
            });
        }
    }
    Ok(())
}

/// An evaluator picked by [`make`], with a line saying which and why.
pub struct Selected {
    pub evaluator: Box<dyn Evaluator>,
    /// e.g. `backend: cpu (CPU avx2 ×4 lanes, float64, 2 threads)`, with the reason when
    /// `Auto` fell back from a GPU that was there but failed.
    pub notice: String,
    /// Why `Auto` did not take a GPU (also when there is simply none, or only a software
    /// adapter, which the notice leaves out as the expected case).
    pub fallback: Option<String>,
}

/// Makes the evaluator for `backend` with `options`. `Auto` takes a hardware GPU when
/// there is one and otherwise the CPU, saying which in [`Selected::notice`]. `Auto` passes
/// over software rasterisers such as Mesa lavapipe (the CPU backend is several times faster
/// than them) unless the options require a GPU or name an adapter; when they require one,
/// "no adapter" is an error for `Auto` too.
pub fn make(backend: Backend, options: &EvalOptions) -> Result<Selected, EvalError> {
    let picked = |e: Box<dyn Evaluator>, why: Option<&EvalError>| {
        // No adapter (or only a software one) is the normal case on a machine without a
        // GPU: said in `fallback`, not in the notice printed on every run.
        let shown = why
            .filter(|w| !matches!(w, EvalError::NoAdapter(_)))
            .map(|w| format!(" — {w}"))
            .unwrap_or_default();
        let notice = format!("backend: {} ({}){shown}", e.kind(), e.describe());
        Selected {
            evaluator: e,
            notice,
            fallback: why.map(|w| w.to_string()),
        }
    };
    let cpu = || Box::new(cpu::CpuEvaluator::from_options(options));
    match backend {
        Backend::Cpu => Ok(picked(cpu(), None)),
        Backend::Gpu => Ok(picked(
            Box::new(gpu::GpuEvaluator::open(options, true)?),
            None,
        )),
        Backend::Auto => {
            match gpu::GpuEvaluator::open(options, options.gpu.software_ok_for_auto()) {
                Ok(g) => Ok(picked(Box::new(g), None)),
                Err(e) if options.gpu.require => Err(e),
                Err(e) => Ok(picked(cpu(), Some(&e))),
            }
        }
    }
}

impl fmt::Display for Backend {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Backend::Auto => "auto",
            Backend::Gpu => "gpu",
            Backend::Cpu => "cpu",
        })
    }
}
