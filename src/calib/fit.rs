//! Bounded nonlinear least squares over the bulk evaluator.
//!
//! Solver: the `levenberg-marquardt` crate (a port of MINPACK's `lmder`, on nalgebra):
//! maintained, dependency-light, with MINPACK's trust-region step and column scaling, and a
//! problem trait that hands us each trial point before asking for residuals and Jacobian, so
//! both can come from one evaluator call. Bounds go in through a smooth transform: the
//! solver moves `u`, the model sees `x = lo + (hi − lo)·(1 + sin u)/2` (MINUIT's map), which
//! stays inside `[lo, hi]` for any `u`.
//!
//! Each trial point is one [`Model::predict`] call with `n + 1` candidates: the point and its
//! forward finite-difference neighbours `x + h_j·e_j` (`h_j = fd_step·(hi − lo)`, stepping
//! backward at the upper bound), so the Jacobian is ready when the solver accepts the point.
//! Recent points are cached (the solver re-sets the last accepted point after a rejected
//! step).
//!
//! Statistics at the optimum (convention): with weighted residuals `r_i = (m_i − y_i)/σ_i`
//! and `J = ∂r/∂x` (finite differences at the optimum, in the parameters' own units),
//! `cov = s²·(JᵀJ)⁻¹ = s²·(JₘᵀWJₘ)⁻¹` with `W = diag(1/σ²)` and `s² = χ²/(m − n)` (reduced
//! chi-square: the σ are relative weights and their scale is estimated). `std_error` is
//! `√cov_jj`; `std_error_sigma_absolute` is the same with `s² = 1` (σ taken as absolute).

use super::CalibError;
use super::model::{FitParam, Model};
use crate::nonfinite;
use levenberg_marquardt::{LeastSquaresProblem, LevenbergMarquardt};
use nalgebra::{DMatrix, DVector, Dyn, Owned};
use serde::Serialize;

/// How the fit runs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FitConfig {
    /// Finite-difference step as a fraction of each parameter's bound range (1e-3).
    pub fd_step: f64,
    /// Solver patience: at most `patience·(n + 1)` trial points (MINPACK's `maxfev`).
    pub patience: usize,
    /// Relative tolerance on χ² and on the step (1e-8).
    pub tol: f64,
    /// Significant figures the fitted values are rounded to before the final evaluation
    /// (so the written preset is exactly what the residuals describe); `None`: no rounding.
    pub round_sig: Option<u32>,
    /// Starting points: the base values, then `starts − 1` spread over the bounds (1).
    pub starts: usize,
}

impl Default for FitConfig {
    fn default() -> Self {
        FitConfig {
            fd_step: 1e-3,
            patience: 30,
            tol: 1e-8,
            round_sig: Some(5),
            starts: 1,
        }
    }
}

/// The convention of the reported uncertainties.
pub const CONVENTION: &str = "cov = s²·(JᵀWJ)⁻¹, J = ∂model/∂parameter at the optimum (forward differences), W = diag(1/σ²), s² = χ²/(m − n) (reduced chi-square); std_error_sigma_absolute uses s² = 1";

/// `x(u)` and `dx/du` of the bound transform.
fn to_x(f: &FitParam, u: f64) -> (f64, f64) {
    let half = 0.5 * (f.hi - f.lo);
    (f.lo + half * (1.0 + u.sin()), half * u.cos())
}

fn to_u(f: &FitParam, x: f64) -> f64 {
    let range = f.hi - f.lo;
    // Start a little inside the bounds: the transform is flat at them.
    let x = x.clamp(f.lo + 1e-3 * range, f.hi - 1e-3 * range);
    (2.0 * (x - f.lo) / range - 1.0).asin()
}

/// The candidates of one trial point: the point and its forward-difference neighbours.
pub fn neighbours(fit: &[FitParam], x: &[f64], fd_step: f64) -> (Vec<Vec<f64>>, Vec<f64>) {
    let mut xs = vec![x.to_vec()];
    let mut h = Vec::with_capacity(fit.len());
    for (j, f) in fit.iter().enumerate() {
        let mut step = fd_step * (f.hi - f.lo);
        if x[j] + step > f.hi {
            step = -step;
        }
        let mut n = x.to_vec();
        n[j] += step;
        // The step actually taken after rounding.
        h.push(n[j] - x[j]);
        xs.push(n);
    }
    (xs, h)
}

/// Weighted residuals and weighted Jacobian (in x) from one batch of predictions.
fn weighted(preds: &[Vec<f64>], h: &[f64], y: &[f64], s: &[f64]) -> (DVector<f64>, DMatrix<f64>) {
    let m = y.len();
    let r = DVector::from_fn(m, |i, _| (preds[0][i] - y[i]) / s[i]);
    let j = DMatrix::from_fn(m, h.len(), |i, k| {
        (preds[k + 1][i] - preds[0][i]) / h[k] / s[i]
    });
    (r, j)
}

struct Lm<'m, 'a> {
    model: &'m mut Model<'a>,
    cfg: FitConfig,
    y: Vec<f64>,
    s: Vec<f64>,
    u: DVector<f64>,
    cache: Vec<(DVector<f64>, DVector<f64>, DMatrix<f64>)>,
    current: Option<(DVector<f64>, DMatrix<f64>)>,
    error: Option<CalibError>,
}

impl Lm<'_, '_> {
    fn xs(&self, u: &DVector<f64>) -> (Vec<f64>, Vec<f64>) {
        self.model
            .fit
            .iter()
            .zip(u.iter())
            .map(|(f, u)| to_x(f, *u))
            .unzip()
    }
}

impl LeastSquaresProblem<f64, Dyn, Dyn> for Lm<'_, '_> {
    type ResidualStorage = Owned<f64, Dyn>;
    type JacobianStorage = Owned<f64, Dyn, Dyn>;
    type ParameterStorage = Owned<f64, Dyn>;

    fn set_params(&mut self, u: &DVector<f64>) {
        self.u = u.clone();
        if let Some((_, r, j)) = self.cache.iter().find(|(cu, _, _)| cu == u) {
            self.current = Some((r.clone(), j.clone()));
            return;
        }
        if self.error.is_some() {
            self.current = None;
            return;
        }
        let (x, dxdu) = self.xs(u);
        let (cands, h) = neighbours(self.model.fit, &x, self.cfg.fd_step);
        match self.model.predict(&cands) {
            Ok(p) => {
                let (r, jx) = weighted(&p, &h, &self.y, &self.s);
                let mut ju = jx;
                for (k, d) in dxdu.iter().enumerate() {
                    ju.column_mut(k).scale_mut(*d);
                }
                if self.cache.len() >= 4 {
                    self.cache.remove(0);
                }
                self.cache.push((u.clone(), r.clone(), ju.clone()));
                self.current = Some((r, ju));
            }
            Err(e) => {
                self.error = Some(e);
                self.current = None;
            }
        }
    }

    fn params(&self) -> DVector<f64> {
        self.u.clone()
    }

    fn residuals(&self) -> Option<DVector<f64>> {
        self.current.as_ref().map(|c| c.0.clone())
    }

    fn jacobian(&self) -> Option<DMatrix<f64>> {
        self.current.as_ref().map(|c| c.1.clone())
    }
}

/// One fitted parameter.
#[derive(Debug, Clone, Serialize)]
pub struct FittedParam {
    pub path: String,
    pub lo: f64,
    pub hi: f64,
    pub start: f64,
    pub value: f64,
    #[serde(with = "nonfinite")]
    pub std_error: f64,
    #[serde(with = "nonfinite")]
    pub std_error_sigma_absolute: f64,
    /// `"lower"` or `"upper"` when the value sits at a bound.
    pub at_bound: Option<&'static str>,
}

/// What the solver returned, before the per-observation summary.
#[derive(Debug, Clone)]
pub struct Solved {
    pub start: Vec<f64>,
    pub x: Vec<f64>,
    /// Predictions at the start and at the optimum.
    pub start_pred: Vec<f64>,
    pub pred: Vec<f64>,
    /// Weighted Jacobian at the optimum (in x).
    pub jacobian: DMatrix<f64>,
    pub termination: String,
    pub successful: bool,
    pub trial_points: usize,
}

/// Runs the solver from the base values (or each parameter's start) and, with
/// [`FitConfig::starts`] > 1, from further starting points spread over the bounds (an
/// additive-recurrence low-discrepancy sequence, deterministic); keeps the lowest χ². The
/// RAPS day is piecewise smooth in the parameters (controller thresholds switch), so a
/// local solver can stop in a local minimum; more starts guard against that.
pub fn solve(model: &mut Model, cfg: &FitConfig) -> Result<Solved, CalibError> {
    let base = model.params(&[])?;
    let start: Vec<f64> = model
        .fit
        .iter()
        .map(|f| match f.start {
            Some(s) => Ok(s),
            None => crate::params::paths::value_of(&base, &f.path)
                .map(|v| v.clamp(f.lo, f.hi))
                .map_err(|e| {
                    crate::error::InputError::value(format!("--fit {}", f.path), e.to_string())
                }),
        })
        .collect::<Result<_, _>>()?;
    let (y, s) = model.targets();
    if y.is_empty() {
        return Err(CalibError::Problem(
            "no residuals: every observation is empty".into(),
        ));
    }
    let start_pred = model.predict(std::slice::from_ref(&start))?.remove(0);
    let chi2 = |p: &[f64]| -> f64 {
        p.iter()
            .zip(&y)
            .zip(&s)
            .map(|((p, y), s)| ((p - y) / s).powi(2))
            .sum()
    };
    let mut best: Option<(f64, Solved)> = None;
    let mut trials = 0;
    for k in 0..cfg.starts.max(1) {
        let x0: Vec<f64> = if k == 0 {
            start.clone()
        } else {
            // R-sequence: frac(0.5 + k·α_j), α_j = 1/φ_d^(j+1), φ_d the d-dimensional golden ratio.
            let d = model.fit.len() as f64;
            let phi = (0..30).fold(2.0f64, |x, _| (1.0 + x).powf(1.0 / (d + 1.0)));
            model
                .fit
                .iter()
                .enumerate()
                .map(|(j, f)| {
                    let a = 1.0 / phi.powi(j as i32 + 1);
                    f.lo + (f.hi - f.lo) * (0.5 + k as f64 * a).fract()
                })
                .collect()
        };
        let mut r = solve_from(model, cfg, &x0, &y, &s)?;
        trials += r.trial_points;
        r.start = start.clone();
        r.start_pred = start_pred.clone();
        let c = chi2(&r.pred);
        if best.as_ref().is_none_or(|b| c < b.0) {
            best = Some((c, r));
        }
    }
    let (_, mut b) = best.expect("at least one start");
    b.trial_points = trials;
    Ok(b)
}

fn solve_from(
    model: &mut Model,
    cfg: &FitConfig,
    start: &[f64],
    y: &[f64],
    s: &[f64],
) -> Result<Solved, CalibError> {
    let u0 = DVector::from_iterator(
        start.len(),
        model.fit.iter().zip(start).map(|(f, x)| to_u(f, *x)),
    );
    let mut lm = Lm {
        model,
        cfg: *cfg,
        y: y.to_vec(),
        s: s.to_vec(),
        u: u0.clone(),
        cache: Vec::new(),
        current: None,
        error: None,
    };
    lm.set_params(&u0);
    if let Some(e) = lm.error.take() {
        return Err(e);
    }
    let solver = LevenbergMarquardt::new()
        .with_ftol(cfg.tol)
        .with_xtol(cfg.tol)
        .with_patience(cfg.patience);
    let (mut lm, report) = solver.minimize(lm);
    if let Some(e) = lm.error.take() {
        return Err(e);
    }
    let (mut x, _) = lm.xs(&lm.u.clone());
    if let Some(sig) = cfg.round_sig {
        for (v, f) in x.iter_mut().zip(lm.model.fit) {
            *v = round_sig(*v, sig).clamp(f.lo, f.hi);
        }
    }
    let (cands, h) = neighbours(lm.model.fit, &x, cfg.fd_step);
    let preds = lm.model.predict(&cands)?;
    let (_, jacobian) = weighted(&preds, &h, y, s);
    Ok(Solved {
        start: start.to_vec(),
        x,
        start_pred: Vec::new(),
        pred: preds[0].clone(),
        jacobian,
        termination: termination_words(&report.termination),
        successful: report.termination.was_successful(),
        trial_points: report.number_of_evaluations,
    })
}

/// Why the least-squares search stopped, in words (for the report and the terminal).
pub fn termination_words(t: &levenberg_marquardt::TerminationReason) -> String {
    use levenberg_marquardt::TerminationReason as T;
    match t {
        T::User(w) => format!("stopped: the model could not be evaluated ({w})"),
        T::Numerical(w) => format!("stopped: a non-finite number appeared ({w})"),
        T::ResidualsZero => "converged: the observations are matched exactly".into(),
        T::Orthogonal => "converged: no direction reduces the residuals (gradient test)".into(),
        T::Converged { ftol, xtol } => match (ftol, xtol) {
            (true, true) => "converged: the residuals and the parameters stopped changing",
            (true, false) => "converged: the residuals stopped changing",
            _ => "converged: the parameters stopped changing",
        }
        .into(),
        T::NoImprovementPossible(w) => {
            format!("stopped: no further improvement is possible at machine precision ({w})")
        }
        T::LostPatience => "stopped: the evaluation limit was reached before converging".into(),
        T::NoParameters => "stopped: there is no parameter to fit".into(),
        T::NoResiduals => "stopped: there is no observation to fit".into(),
        T::WrongDimensions(w) => format!("stopped: internal shape mismatch ({w})"),
    }
}

/// Rounds to `sig` significant figures (through the decimal text, so it reads back exactly).
pub fn round_sig(v: f64, sig: u32) -> f64 {
    if v == 0.0 || !v.is_finite() {
        return v;
    }
    format!("{:.*e}", sig.saturating_sub(1) as usize, v)
        .parse()
        .unwrap_or(v)
}

/// Covariance, correlation and condition of a weighted Jacobian.
#[derive(Debug, Clone, Serialize)]
pub struct Uncertainty {
    #[serde(with = "nonfinite::mat")]
    pub covariance: Vec<Vec<f64>>,
    #[serde(with = "nonfinite::mat")]
    pub correlation: Vec<Vec<f64>>,
    #[serde(with = "nonfinite::vec")]
    pub std_error: Vec<f64>,
    #[serde(with = "nonfinite::vec")]
    pub std_error_sigma_absolute: Vec<f64>,
    pub chi2: f64,
    pub residuals: usize,
    pub dof: i64,
    pub s2: f64,
    /// Condition number of JᵀJ with its columns scaled to unit diagonal.
    #[serde(with = "nonfinite")]
    pub condition_number: f64,
    /// Columns of J that are all zero (no observation depends on the parameter).
    pub insensitive: Vec<usize>,
}

/// The statistics of [`CONVENTION`] from the weighted residuals `r` and Jacobian `j` of
/// `observations` observations (a trace counts once however many samples it has, so the
/// degrees of freedom are observations − parameters).
pub fn uncertainty(r: &[f64], j: &DMatrix<f64>, observations: usize) -> Uncertainty {
    let (m, n) = (j.nrows(), j.ncols());
    let chi2: f64 = r.iter().map(|v| v * v).sum();
    let dof = observations as i64 - n as i64;
    let s2 = if dof > 0 { chi2 / dof as f64 } else { 1.0 };
    let a = j.transpose() * j;
    let d: Vec<f64> = (0..n).map(|k| a[(k, k)].sqrt()).collect();
    let insensitive: Vec<usize> = (0..n).filter(|&k| d[k].is_nan() || d[k] <= 0.0).collect();
    let nan = vec![vec![f64::NAN; n]; n];
    if !insensitive.is_empty() {
        // The parameters the observations see keep their statistics (from their own columns,
        // with this fit's s²); one the observations cannot see has an infinite standard
        // error and no correlations, and JᵀJ as a whole is singular.
        let keep: Vec<usize> = (0..n).filter(|k| !insensitive.contains(k)).collect();
        let mut u = Uncertainty {
            covariance: nan.clone(),
            correlation: nan,
            std_error: vec![f64::INFINITY; n],
            std_error_sigma_absolute: vec![f64::INFINITY; n],
            chi2,
            residuals: m,
            dof,
            s2,
            condition_number: f64::INFINITY,
            insensitive,
        };
        if !keep.is_empty() {
            let sub = DMatrix::from_fn(m, keep.len(), |i, c| j[(i, keep[c])]);
            let su = uncertainty(r, &sub, observations);
            let ratio = s2 / su.s2;
            for (a, &p) in keep.iter().enumerate() {
                u.std_error[p] = su.std_error[a] * ratio.sqrt();
                u.std_error_sigma_absolute[p] = su.std_error_sigma_absolute[a];
                for (b, &q) in keep.iter().enumerate() {
                    u.covariance[p][q] = su.covariance[a][b] * ratio;
                    u.correlation[p][q] = su.correlation[a][b];
                }
            }
        }
        return u;
    }
    let scaled = DMatrix::from_fn(n, n, |p, q| a[(p, q)] / (d[p] * d[q]));
    let eig = nalgebra::SymmetricEigen::new(scaled);
    let (lmin, lmax) = eig
        .eigenvalues
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(lo, hi), &l| {
            (lo.min(l), hi.max(l))
        });
    let cond = if lmin > 0.0 {
        lmax / lmin
    } else {
        f64::INFINITY
    };
    if cond.is_nan() || cond >= 1e14 {
        return Uncertainty {
            covariance: nan.clone(),
            correlation: nan,
            std_error: vec![f64::INFINITY; n],
            std_error_sigma_absolute: vec![f64::INFINITY; n],
            chi2,
            residuals: m,
            dof,
            s2,
            condition_number: cond,
            insensitive,
        };
    }
    // (D·S·D)⁻¹ = D⁻¹·S⁻¹·D⁻¹ with S = V·Λ·Vᵀ.
    let v = &eig.eigenvectors;
    let inv = DMatrix::from_fn(n, n, |p, q| {
        (0..n)
            .map(|k| v[(p, k)] * v[(q, k)] / eig.eigenvalues[k])
            .sum::<f64>()
            / (d[p] * d[q])
    });
    let cov: Vec<Vec<f64>> = (0..n)
        .map(|p| (0..n).map(|q| s2 * inv[(p, q)]).collect())
        .collect();
    let corr = (0..n)
        .map(|p| {
            (0..n)
                .map(|q| inv[(p, q)] / (inv[(p, p)] * inv[(q, q)]).sqrt())
                .collect()
        })
        .collect();
    Uncertainty {
        std_error: (0..n).map(|k| cov[k][k].sqrt()).collect(),
        std_error_sigma_absolute: (0..n).map(|k| inv[(k, k)].sqrt()).collect(),
        covariance: cov,
        correlation: corr,
        chi2,
        residuals: m,
        dof,
        s2,
        condition_number: cond,
        insensitive,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_transform_stays_inside_the_bounds_and_inverts() {
        let f = FitParam {
            path: "p".into(),
            lo: 5.0,
            hi: 60.0,
            start: None,
        };
        for x in [6.0, 20.0, 59.0] {
            assert!((to_x(&f, to_u(&f, x)).0 - x).abs() < 1e-12);
        }
        for u in [-100.0, -1.0, 0.0, 3.0, 1e6] {
            let (x, _) = to_x(&f, u);
            assert!((5.0..=60.0).contains(&x));
        }
    }

    #[test]
    fn straight_line_statistics_match_the_closed_form() {
        // y = a + b·t with unit σ: cov = s²·(XᵀX)⁻¹.
        let t = [0.0, 1.0, 2.0, 3.0];
        let r = [0.1, -0.2, 0.15, -0.05];
        let j = DMatrix::from_fn(4, 2, |i, k| if k == 0 { 1.0 } else { t[i] });
        let u = uncertainty(&r, &j, 4);
        let s2 = r.iter().map(|v| v * v).sum::<f64>() / 2.0;
        // (XᵀX)⁻¹ = [[0.7, -0.3], [-0.3, 0.2]].
        assert!((u.covariance[0][0] - s2 * 0.7).abs() < 1e-12);
        assert!((u.covariance[1][1] - s2 * 0.2).abs() < 1e-12);
        assert!((u.correlation[0][1] + 0.3 / (0.7f64 * 0.2).sqrt()).abs() < 1e-12);
        assert_eq!(round_sig(23.456789, 5), 23.457);
    }

    #[test]
    fn a_parameter_nothing_sees_leaves_the_others_statistics() {
        // The straight line with a third, all-zero column: a and b keep their covariance
        // (with the fit's own s², one more parameter in the degrees of freedom).
        let t = [0.0, 1.0, 2.0, 3.0, 4.0];
        let r = [0.1, -0.2, 0.15, -0.05, 0.02];
        let line = DMatrix::from_fn(5, 2, |i, k| if k == 0 { 1.0 } else { t[i] });
        let with_dead = DMatrix::from_fn(5, 3, |i, k| match k {
            0 => 1.0,
            1 => t[i],
            _ => 0.0,
        });
        let (a, u) = (uncertainty(&r, &line, 5), uncertainty(&r, &with_dead, 5));
        assert_eq!(u.insensitive, vec![2]);
        assert_eq!(u.dof, 2);
        let ratio = u.s2 / a.s2;
        for p in 0..2 {
            assert!((u.std_error[p] - a.std_error[p] * ratio.sqrt()).abs() < 1e-12);
            for q in 0..2 {
                assert!((u.correlation[p][q] - a.correlation[p][q]).abs() < 1e-12);
            }
        }
        assert!(u.std_error[2].is_infinite() && u.correlation[0][2].is_nan());
        assert!(u.condition_number.is_infinite());
    }
}
