//! CPU backend: rayon over designs, each running the float64 reference day loop
//! ([`crate::sim::raps::simulate`]), so results are bit-identical to the reference.

use super::{EvalError, Evaluator, check_designs};
use crate::design::Design;
use crate::sim::{Case, DayTotals, raps};
use rayon::prelude::*;

/// Evaluates designs on a rayon pool.
pub struct CpuEvaluator {
    pool: rayon::ThreadPool,
}

impl CpuEvaluator {
    /// A pool of `threads` workers (default: all cores).
    pub fn new(threads: Option<usize>) -> CpuEvaluator {
        let mut b = rayon::ThreadPoolBuilder::new();
        if let Some(t) = threads {
            b = b.num_threads(t.max(1));
        }
        CpuEvaluator {
            pool: b.build().expect("rayon thread pool"),
        }
    }

    pub fn threads(&self) -> usize {
        self.pool.current_num_threads()
    }
}

impl Evaluator for CpuEvaluator {
    fn describe(&self) -> String {
        format!("CPU, float64, {} threads", self.threads())
    }

    fn kind(&self) -> &'static str {
        "cpu"
    }

    fn days(&mut self, case: &Case, designs: &[Design]) -> Result<Vec<DayTotals>, EvalError> {
        check_designs(case, designs)?;
        Ok(self.pool.install(|| {
            designs
                .par_iter()
                .with_min_len(4)
                .map(|d| raps::simulate(case, &case.design_model(d), &mut ()))
                .collect()
        }))
    }
}
