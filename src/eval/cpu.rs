//! CPU backend: rayon over designs, bit-identical to the float64 reference
//! ([`crate::sim::raps::simulate`]) on every path.
//!
//! Paths ([`CpuPath`], detected at run time; [`super::EvalOptions`] may pick one): the vector path
//! ([`super::simd`]: AVX-512 or AVX2 lanes, one masked step) for [`Evaluator::days`] and
//! [`Evaluator::days_multi`]; the scalar path runs the reference step itself in lockstep
//! groups of [`LANES`] designs (`raps::simulate_lockstep`). The energy ledger
//! ([`Evaluator::days_with_ledger`]) always takes the scalar path.

use super::simd::{self, CpuPath, PathError, RunStats};
use super::{EvalError, Evaluator, Pair, check_designs, check_pairs};
use crate::design::Design;
use crate::sim::{Case, DayTotals, DesignModel, Ledger, LedgerSums, raps};
use rayon::prelude::*;

/// Designs per lockstep group of the scalar path. 8 measured faster than 4 on the 2-core
/// development machine (`raps bench --backend cpu --cpu-designs 4096`: about 130 vs 118 M
/// design-steps/s on two threads); results do not depend on it.
pub const LANES: usize = 8;

/// Evaluates designs on a rayon pool.
pub struct CpuEvaluator {
    pool: rayon::ThreadPool,
    path: CpuPath,
    tables: bool,
    last: RunStats,
}

impl CpuEvaluator {
    /// A pool of `threads` workers (default: all cores) on the fastest path this CPU has.
    pub fn new(threads: Option<usize>) -> CpuEvaluator {
        CpuEvaluator::on(threads, CpuPath::best())
    }

    /// A pool of `options.threads` workers on the path the options choose (else the
    /// fastest; [`super::EvalOptions::from_vars`] only chooses paths this CPU has).
    pub fn from_options(options: &super::EvalOptions) -> CpuEvaluator {
        CpuEvaluator::on(options.threads, options.cpu_path())
    }

    /// A pool of `threads` workers on `path`; an error when this CPU lacks it.
    pub fn with_path(threads: Option<usize>, path: CpuPath) -> Result<CpuEvaluator, PathError> {
        CpuPath::parse(path.name())?;
        Ok(CpuEvaluator::on(threads, path))
    }

    fn on(threads: Option<usize>, path: CpuPath) -> CpuEvaluator {
        let mut b = rayon::ThreadPoolBuilder::new();
        if let Some(t) = threads {
            b = b.num_threads(t.max(1));
        }
        CpuEvaluator {
            pool: b.build().expect("rayon thread pool"),
            path,
            tables: true,
            last: RunStats::default(),
        }
    }

    /// The same evaluator with per-(bank, count) step tables allowed (the default) or not
    /// (every vector prepares its own steps; results are the same bits either way).
    pub fn with_tables(mut self, tables: bool) -> CpuEvaluator {
        self.tables = tables;
        self
    }

    pub fn threads(&self) -> usize {
        self.pool.current_num_threads()
    }

    /// The path [`Evaluator::days`] takes.
    pub fn path(&self) -> CpuPath {
        self.path
    }

    /// What the last `days`/`days_multi` call did on the vector path (zeros after a scalar
    /// call).
    pub fn last_stats(&self) -> RunStats {
        self.last
    }

    /// `out(model, totals, ledger sums)` of each design on the scalar path: groups of
    /// [`LANES`] designs run in lockstep (see `raps::simulate_lockstep`).
    fn run_scalar<const LEDGER: bool, T: Send>(
        &self,
        case: &Case,
        designs: &[Design],
        out: impl Fn(&DesignModel, DayTotals, LedgerSums) -> T + Sync,
    ) -> Vec<T> {
        let groups: Vec<Vec<T>> = self.pool.install(|| {
            designs
                .par_chunks(LANES)
                .map(|g| {
                    let models: Vec<DesignModel> = g.iter().map(|d| case.design_model(d)).collect();
                    lockstep::<LEDGER>(case, &models)
                        .into_iter()
                        .zip(&models)
                        .map(|((day, sums), m)| out(m, day, sums))
                        .collect()
                })
                .collect()
        });
        groups.into_iter().flatten().collect()
    }

    /// Day totals of checked `pairs` on this evaluator's path, all cases in one rayon region.
    fn run_pairs(&mut self, cases: &[&Case], pairs: &[Pair]) -> Vec<DayTotals> {
        self.last = RunStats::default();
        #[cfg(target_arch = "x86_64")]
        if self.path != CpuPath::Scalar {
            let (days, stats) = simd::days(&self.pool, self.path, self.tables, cases, pairs);
            self.last = stats;
            return days;
        }
        // Scalar: lockstep groups of same-case designs, every case's groups in one region.
        let mut by_case: Vec<Vec<usize>> = vec![Vec::new(); cases.len()];
        for (i, p) in pairs.iter().enumerate() {
            by_case[p.case as usize].push(i);
        }
        let groups: Vec<(usize, &[usize])> = by_case
            .iter()
            .enumerate()
            .flat_map(|(c, idx)| idx.chunks(LANES).map(move |g| (c, g)))
            .collect();
        let days: Vec<Vec<DayTotals>> = self.pool.install(|| {
            groups
                .par_iter()
                .map(|&(c, g)| {
                    let models: Vec<DesignModel> = g
                        .iter()
                        .map(|&i| cases[c].design_model(&pairs[i].design))
                        .collect();
                    lockstep::<false>(cases[c], &models)
                        .into_iter()
                        .map(|(d, _)| d)
                        .collect()
                })
                .collect()
        });
        let mut out = vec![DayTotals::start(0.0); pairs.len()];
        for ((_, g), d) in groups.iter().zip(days) {
            for (&i, day) in g.iter().zip(d) {
                out[i] = day;
            }
        }
        out
    }
}

/// The reference step over `models` (at most [`LANES`]) in lockstep.
fn lockstep<const LEDGER: bool>(
    case: &Case,
    models: &[DesignModel],
) -> Vec<(DayTotals, LedgerSums)> {
    if models.len() == LANES {
        raps::simulate_lockstep::<LANES, LEDGER>(case, std::array::from_fn(|j| &models[j])).to_vec()
    } else {
        models
            .iter()
            .map(|m| raps::simulate_lockstep::<1, LEDGER>(case, [m])[0])
            .collect()
    }
}

impl CpuEvaluator {
    /// Day totals and, with `LEDGER`, the ledger sums of each design (zero sums without), on
    /// the scalar path.
    pub fn days_and_sums<const LEDGER: bool>(
        &self,
        case: &Case,
        designs: &[Design],
    ) -> Result<Vec<(DayTotals, LedgerSums)>, EvalError> {
        check_designs(case, designs)?;
        Ok(self.run_scalar::<LEDGER, _>(case, designs, |_, day, sums| (day, sums)))
    }
}

/// "1 thread", "2 threads".
pub fn threads_words(n: usize) -> String {
    format!("{n} thread{}", if n == 1 { "" } else { "s" })
}

impl Evaluator for CpuEvaluator {
    fn describe(&self) -> String {
        let threads = threads_words(self.threads());
        match self.path {
            CpuPath::Scalar => format!("CPU scalar, float64, {threads}"),
            p => format!("CPU {p} ×{} lanes, float64, {threads}", p.lanes()),
        }
    }

    fn kind(&self) -> &'static str {
        "cpu"
    }

    fn days(&mut self, case: &Case, designs: &[Design]) -> Result<Vec<DayTotals>, EvalError> {
        check_designs(case, designs)?;
        let pairs: Vec<Pair> = designs
            .iter()
            .map(|&design| Pair { case: 0, design })
            .collect();
        Ok(self.run_pairs(&[case], &pairs))
    }

    fn days_with_ledger(
        &mut self,
        case: &Case,
        designs: &[Design],
    ) -> Result<Vec<(DayTotals, Ledger)>, EvalError> {
        check_designs(case, designs)?;
        Ok(self.run_scalar::<true, _>(case, designs, |m, day, sums| {
            (day, Ledger::raps(case, m, &day, &sums))
        }))
    }

    /// Every case's designs in one rayon region (the default would call `days` once per
    /// case, leaving cores idle on a case with few designs).
    fn days_multi(&mut self, cases: &[&Case], pairs: &[Pair]) -> Result<Vec<DayTotals>, EvalError> {
        check_pairs(cases, pairs)?;
        Ok(self.run_pairs(cases, pairs))
    }
}
