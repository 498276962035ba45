//! Piecewise-linear look-up tables (breakpoints ascending, clamped at both ends).

use serde::{Deserialize, Serialize};

/// `y(x)` by linear interpolation between breakpoints, held constant outside them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Table {
    pub x: Vec<f64>,
    pub y: Vec<f64>,
}

impl Table {
    /// Builds a table, checking lengths and that `x` is strictly increasing.
    pub fn new(x: Vec<f64>, y: Vec<f64>) -> Result<Table, String> {
        if x.len() != y.len() {
            return Err(format!(
                "expected as many values as breakpoints, found {} breakpoints and {} values",
                x.len(),
                y.len()
            ));
        }
        if x.is_empty() {
            return Err("expected at least one breakpoint".into());
        }
        if x.iter().chain(&y).any(|v| !v.is_finite()) {
            return Err("expected finite numbers".into());
        }
        if x.windows(2).any(|w| w[1] <= w[0]) {
            return Err("expected strictly increasing breakpoints".into());
        }
        Ok(Table { x, y })
    }

    /// Interpolated value at `x` (clamped ends).
    #[inline]
    pub fn eval(&self, x: f64) -> f64 {
        interp(&self.x, &self.y, x)
    }

    /// The same table with every value multiplied by `k`.
    pub fn scaled(&self, k: f64) -> Table {
        Table {
            x: self.x.clone(),
            y: self.y.iter().map(|v| v * k).collect(),
        }
    }
}

/// Linear interpolation over ascending breakpoints `xs`, clamped at both ends.
///
/// The WGSL twin is `interp` in `shaders/evaluate.wgsl`: same scan, same formula.
#[inline]
pub fn interp(xs: &[f64], ys: &[f64], x: f64) -> f64 {
    let n = xs.len();
    if x <= xs[0] {
        return ys[0];
    }
    if x >= xs[n - 1] {
        return ys[n - 1];
    }
    let mut i = 1;
    while xs[i] < x {
        i += 1;
    }
    let (x0, x1) = (xs[i - 1], xs[i]);
    let (y0, y1) = (ys[i - 1], ys[i]);
    y0 + (y1 - y0) * ((x - x0) / (x1 - x0))
}
