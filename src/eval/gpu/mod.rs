//! GPU backend (WGSL compute via wgpu). Placeholder until the kernel lands: reports that no
//! adapter is available.

use super::{EvalError, Evaluator};
use crate::design::Design;
use crate::sim::{Case, DayTotals};

pub struct GpuEvaluator {
    _private: (),
}

impl GpuEvaluator {
    pub fn new() -> Result<GpuEvaluator, EvalError> {
        Err(EvalError::NoAdapter(" (GPU backend not built)".into()))
    }
}

impl Evaluator for GpuEvaluator {
    fn describe(&self) -> String {
        "none".into()
    }
    fn kind(&self) -> &'static str {
        "gpu"
    }
    fn days(&mut self, _case: &Case, _designs: &[Design]) -> Result<Vec<DayTotals>, EvalError> {
        Err(EvalError::NoAdapter(String::new()))
    }
}
