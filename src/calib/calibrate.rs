//! `calibrate`: the fit of chosen parameters to observations, and its summary — fitted
//! values with standard errors, correlation, residuals per observation (absolute, relative,
//! in σ) and warnings (a parameter at a bound, an ill-conditioned or under-determined fit,
//! parameters the data cannot tell apart). Main type: [`Calibration`].

use super::CalibError;
use super::fit::{self, CONVENTION, FitConfig, FittedParam, Uncertainty};
use super::model::{FitParam, Model};
use super::observe::{ObservationSet, Quantity};
use crate::eval::Evaluator;
use crate::nonfinite;
use crate::params::ParamSources;
use crate::progress::Progress;
use serde::Serialize;
use std::time::Instant;

/// One observation against the model, at the start and at the optimum.
#[derive(Debug, Clone, Serialize)]
pub struct ObservationFit {
    pub label: String,
    pub quantity: Quantity,
    pub unit: &'static str,
    pub input: String,
    pub design: Option<String>,
    /// Residual entries (1 for a scalar, the valid samples of a trace).
    pub samples: usize,
    /// Measured value (a trace: the mean of its samples).
    pub value: f64,
    pub sigma: f64,
    /// Model at the start values and at the optimum (a trace: means).
    pub start_model: f64,
    pub model: f64,
    /// `model − value` (a trace: the mean difference, its bias).
    pub residual: f64,
    /// `residual / value`.
    #[serde(with = "nonfinite")]
    pub relative: f64,
    /// `residual / σ` (a trace: its RMS difference / σ, the root of its share of χ²).
    pub in_sigma: f64,
    /// A trace's RMS difference (NaN for scalars).
    #[serde(with = "nonfinite")]
    pub rmse: f64,
}

/// The result of a calibration.
#[derive(Debug, Clone, Serialize)]
pub struct Calibration {
    pub observations_file: String,
    pub params: Vec<FittedParam>,
    pub observations: Vec<ObservationFit>,
    pub uncertainty: Uncertainty,
    pub convention: &'static str,
    pub warnings: Vec<String>,
    pub termination: String,
    /// Evaluator calls (one per trial point, with its finite-difference neighbours).
    pub evaluator_calls: usize,
    /// Candidate parameter sets evaluated.
    pub candidate_sets: usize,
    pub trial_points: usize,
    pub seconds: f64,
    pub backend: String,
    pub config: FitConfig,
}

/// Fits `fit` to `obs`, starting from the parameters of `sources`.
// long: the fit and its result share the residual function and the parameter map.
pub fn calibrate(
    sources: &ParamSources,
    fit_params: &[FitParam],
    obs: &ObservationSet,
    cfg: &FitConfig,
    evaluator: &mut dyn Evaluator,
    progress: &mut dyn Progress,
) -> Result<Calibration, CalibError> {
    if fit_params.is_empty() {
        return Err(CalibError::Problem(
            "nothing to fit: give at least one --fit PATH=LO..HI".into(),
        ));
    }
    for (i, f) in fit_params.iter().enumerate() {
        if fit_params[..i].iter().any(|g| g.path == f.path) {
            return Err(CalibError::Problem(format!(
                "--fit {}: the path is given twice",
                f.path
            )));
        }
    }
    if !(cfg.fd_step > 0.0 && cfg.fd_step <= 0.1) {
        return Err(CalibError::Problem(format!(
            "--fd-step: expected a fraction in (0, 0.1], found {}",
            cfg.fd_step
        )));
    }
    let t0 = Instant::now();
    progress.stage(
        &format!(
            "calibrating {} parameters to {} observations ({} residuals)",
            fit_params.len(),
            obs.observations.len(),
            obs.residual_count()
        ),
        None,
    );
    let backend = evaluator.describe();
    let mut model = Model {
        sources,
        fit: fit_params,
        obs,
        evaluator,
        progress,
        calls: 0,
        candidates: 0,
    };
    let solved = fit::solve(&mut model, cfg)?;
    let (y, s) = model.targets();
    let r: Vec<f64> = solved
        .pred
        .iter()
        .zip(&y)
        .zip(&s)
        .map(|((p, y), s)| (p - y) / s)
        .collect();
    let unc = fit::uncertainty(&r, &solved.jacobian, obs.observations.len());
    let mut warnings = Vec::new();
    let params: Vec<FittedParam> = fit_params
        .iter()
        .enumerate()
        .map(|(k, f)| {
            let x = solved.x[k];
            let tol = 1e-3 * (f.hi - f.lo);
            let at_bound = if x - f.lo <= tol {
                Some("lower")
            } else if f.hi - x <= tol {
                Some("upper")
            } else {
                None
            };
            if let Some(b) = at_bound {
                warnings.push(format!(
                    "{} sits at its {b} bound ({x}): the observations pull it beyond [{}, {}]; its standard error does not describe a minimum",
                    f.path, f.lo, f.hi
                ));
            }
            FittedParam {
                path: f.path.clone(),
                lo: f.lo,
                hi: f.hi,
                start: solved.start[k],
                value: x,
                std_error: unc.std_error[k],
                std_error_sigma_absolute: unc.std_error_sigma_absolute[k],
                at_bound,
            }
        })
        .collect();
    for &k in &unc.insensitive {
        warnings.push(format!(
            "no observation depends on {} (its column of the Jacobian is zero): it cannot be fitted from these data",
            fit_params[k].path
        ));
    }
    if unc.dof <= 0 {
        warnings.push(format!(
            "{} observations for {} parameters: the fit has no degrees of freedom left, so s² = 1 (σ taken as absolute) and the residuals say nothing about the model's error",
            obs.observations.len(),
            fit_params.len()
        ));
    }
    if unc.insensitive.is_empty() && unc.condition_number > 1e8 {
        warnings.push(format!(
            "ill-conditioned: the condition number of the scaled JᵀJ is {:.3e}; some combination of parameters is barely constrained",
            unc.condition_number
        ));
    }
    for p in 0..fit_params.len() {
        for q in p + 1..fit_params.len() {
            let c = unc.correlation[p][q];
            if c.abs() > 0.95 {
                warnings.push(format!(
                    "{} and {} are correlated at {c:+.3}: the observations hardly tell them apart",
                    fit_params[p].path, fit_params[q].path
                ));
            }
        }
    }
    if !solved.successful {
        warnings.push(format!(
            "the solver stopped without converging: {}",
            solved.termination
        ));
    }
    if let Some(w) = chi2_warning(unc.chi2, unc.dof) {
        warnings.push(w);
    }
    let mut observations = Vec::new();
    let mut at = 0;
    for o in &obs.observations {
        let n = o.values.iter().filter(|v| v.is_finite()).count();
        let rng = at..at + n;
        at += n;
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
        let value = mean(&y[rng.clone()]);
        let model_v = mean(&solved.pred[rng.clone()]);
        let residual = model_v - value;
        let trace = o.quantity.is_trace();
        // A trace's residuals are weighted 1/(σ·√N) (it counts as one observation), so the
        // root of their squares' sum is RMS/σ, the trace's share of χ² in σ units.
        let in_sigma = if trace {
            r[rng.clone()].iter().map(|v| v * v).sum::<f64>().sqrt()
        } else {
            residual / o.sigma
        };
        let rmse = if trace {
            (rng.clone()
                .map(|i| (solved.pred[i] - y[i]).powi(2))
                .sum::<f64>()
                / n.max(1) as f64)
                .sqrt()
        } else {
            f64::NAN
        };
        observations.push(ObservationFit {
            label: o.label.clone(),
            quantity: o.quantity,
            unit: o.quantity.unit(),
            input: o.input_label.clone(),
            design: o.design_label.clone(),
            samples: n,
            value,
            sigma: o.sigma,
            start_model: mean(&solved.start_pred[rng.clone()]),
            model: model_v,
            residual,
            relative: residual / value,
            in_sigma,
            rmse,
        });
    }
    Ok(Calibration {
        observations_file: obs.file.clone(),
        params,
        observations,
        uncertainty: unc,
        convention: CONVENTION,
        warnings,
        termination: solved.termination,
        evaluator_calls: model.calls,
        candidate_sets: model.candidates,
        trial_points: solved.trial_points,
        seconds: t0.elapsed().as_secs_f64(),
        backend,
        config: *cfg,
    })
}

/// χ²'s 99.9 % point for `dof` degrees of freedom (Wilson–Hilferty: χ²/k is close to a cube of
/// a normal variable): 3 % above the exact quantile at k = 1, under 1 % from k = 10, so it
/// errs towards fewer warnings.
pub fn chi2_q999(dof: i64) -> f64 {
    let k = dof.max(1) as f64;
    let z = 3.090_232; // the standard normal's 99.9 % point
    let c = 2.0 / (9.0 * k);
    k * (1.0 - c + z * c.sqrt()).powi(3)
}

/// A warning when χ² is beyond what `dof` degrees of freedom allow at 99.9 %: the observations
/// contradict each other, or their σ are too small for what the model can reach.
pub fn chi2_warning(chi2: f64, dof: i64) -> Option<String> {
    if dof <= 0 || !chi2.is_finite() {
        return None;
    }
    let q = chi2_q999(dof);
    (chi2 > q).then(|| {
        format!(
            "χ² = {} on {dof} degree{} of freedom (χ²/dof = {}) is beyond the 99.9 % point {}: the observations contradict each other or their σ are too small; the residuals below say which, and the standard errors are scaled by √(χ²/dof)",
            sig3(chi2),
            if dof == 1 { "" } else { "s" },
            sig3(chi2 / dof as f64),
            sig3(q)
        )
    })
}

/// Three significant figures, without exponent for ordinary sizes.
fn sig3(v: f64) -> String {
    if v != 0.0 && (v.abs() >= 1e6 || v.abs() < 1e-3) {
        return format!("{v:.2e}");
    }
    let digits = (2 - v.abs().log10().floor() as i32).max(0) as usize;
    format!("{v:.digits$}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chi2_quantile_matches_tables() {
        // χ²_{0.999}: 10.828 (k = 1), 29.588 (k = 10), 149.449 (k = 100).
        for (k, q) in [(1, 10.828), (10, 29.588), (100, 149.449)] {
            let got = chi2_q999(k);
            assert!(
                (0.0..0.035).contains(&(got / q - 1.0)),
                "k = {k}: {got} against {q}"
            );
        }
    }

    #[test]
    fn a_contradicting_fit_is_warned_and_a_good_one_not() {
        let w = chi2_warning(20_000.0, 1).expect("a warning");
        assert!(w.contains("χ² = 20000 on 1 degree of freedom"), "{w}");
        assert!(w.contains("contradict"), "{w}");
        assert_eq!(chi2_warning(1.2, 1), None);
        assert_eq!(chi2_warning(25.0, 10), None);
        assert_eq!(chi2_warning(1e9, 0), None, "no dof: the dof warning speaks");
    }
}
