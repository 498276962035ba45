//! CPU backend: rayon over designs, each running the float64 reference day loop
//! ([`crate::sim::raps::simulate`]), so results are bit-identical to the reference.

use super::{EvalError, Evaluator, check_designs};
use crate::design::Design;
use crate::sim::{Case, DayTotals, raps};
use rayon::prelude::*;

/// Designs per lockstep group. 8 measured faster than 4 on the 2-core development machine
/// (`raps bench --backend cpu --cpu-designs 4096`: about 130 vs 118 M design-steps/s on two
/// threads); results do not depend on it.
pub const LANES: usize = 8;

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
        // Groups of LANES designs run in lockstep (see `raps::simulate_lockstep`); results are
        // bit-identical to `raps::simulate`.
        let groups: Vec<Vec<DayTotals>> = self.pool.install(|| {
            designs
                .par_chunks(LANES)
                .map(|g| {
                    let models: Vec<_> = g.iter().map(|d| case.design_model(d)).collect();
                    if models.len() == LANES {
                        raps::simulate_lockstep::<LANES>(case, std::array::from_fn(|j| &models[j]))
                            .to_vec()
                    } else {
                        models
                            .iter()
                            .map(|m| raps::simulate(case, m, &mut ()))
                            .collect()
                    }
                })
                .collect()
        });
        Ok(groups.into_iter().flatten().collect())
    }
}
