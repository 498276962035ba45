//! One-at-a-time sensitivities and break-even values of the optimum's total saving.
//!
//! - Sensitivities: each parameter at its distribution's 10th and 90th percentile, the
//!   others at nominal; the optimum design's total saving at each (a tornado chart).
//! - Break-even fuel price (closed form: the saving is linear in the price,
//!   `S(p) = (F_conv − F_raps)·p·D − plug-in − initial − replacements`, so
//!   `p* = (plug-in + initial + replacements) / ((F_conv − F_raps)·D)` with D the horizon's
//!   days; replacements are 0 unless `economics.battery_replacement`).
//! - Break-even battery price scale k on every bank's `price_money` (closed form:
//!   `S(k) = fuel saving − plug-in − (1 + r)·n·price·k·(1 + tax) − accessories − generator`,
//!   r the replacements counted within the horizon).
//! - Break-even idle fuel rate, through the parameter that sets it (default
//!   `vehicle.engine.resist_torque_nm`, T_R; any path): the saving is not linear in it, so
//!   it is bracketed by a 9-point scan of its range (one multi-case evaluator call) and
//!   refined by three more 9-point scans of the bracketing interval (resolution 1/4096 of the
//!   range). Reported as the parameter's value and the conventional van's unloaded idle fuel
//!   rate (L/h) there. The design is held at the nominal optimum throughout.

use super::UncertaintyError;
use super::dist::ParamDist;
use super::mc::{Nominal, evaluate_sets, scenario_params};
use crate::cycle::{DriveCycle, ServiceLoad};
use crate::design::Design;
use crate::eval::{Evaluator, Pair};
use crate::nonfinite;
use crate::params::paths;
use crate::params::{ParamSources, Params};
use crate::progress::Progress;
use crate::sim::{Case, Evaluation};
use rayon::prelude::*;
use serde::Serialize;

/// One parameter's swing.
#[derive(Debug, Clone, Serialize)]
pub struct Sensitivity {
    pub path: String,
    pub label: String,
    pub low_value: f64,
    pub high_value: f64,
    pub saving_at_low_money: f64,
    pub saving_at_high_money: f64,
    pub swing_money: f64,
}

/// The saving's sensitivities for `design` (index into the nominal's designs).
#[allow(clippy::too_many_arguments)]
pub fn one_at_a_time(
    sources: &ParamSources,
    nominal: &Nominal,
    dists: &[ParamDist],
    design: usize,
    quantiles: (f64, f64),
    evaluator: &mut dyn Evaluator,
    progress: &mut dyn Progress,
) -> Result<Vec<Sensitivity>, UncertaintyError> {
    let nominal_values: Vec<f64> = dists.iter().map(|d| d.nominal).collect();
    let d = [nominal.evals[design].design];
    let one = Nominal {
        case: nominal.case.clone(),
        models: vec![nominal.models[design].clone()],
        days: vec![nominal.days[design]],
        evals: vec![nominal.evals[design]],
    };
    let mut out = Vec::new();
    for (j, p) in dists.iter().enumerate() {
        let (lo, hi) = (p.dist.quantile(quantiles.0), p.dist.quantile(quantiles.1));
        let sets: Vec<Params> = [lo, hi]
            .iter()
            .map(|v| {
                let mut vals = nominal_values.clone();
                vals[j] = *v;
                scenario_params(sources, dists, &vals)
            })
            .collect::<Result<_, _>>()?;
        let mut s = [0.0; 2];
        evaluate_sets(
            &one,
            &sets,
            p.price_only,
            &d,
            evaluator,
            2,
            progress,
            |i, e| s[i] = e[0].costs.total_saving,
        )?;
        out.push(Sensitivity {
            path: p.path.clone(),
            label: p.label.clone(),
            low_value: lo,
            high_value: hi,
            saving_at_low_money: s[0],
            saving_at_high_money: s[1],
            swing_money: (s[1] - s[0]).abs(),
        });
    }
    out.sort_by(|a, b| b.swing_money.total_cmp(&a.swing_money));
    Ok(out)
}

/// Break-even of the idle fuel rate through one parameter.
#[derive(Debug, Clone, Serialize)]
pub struct IdleBreakEven {
    pub path: String,
    pub nominal_value: f64,
    pub bracket: (f64, f64),
    /// The parameter value where the saving crosses zero (None: no crossing in the bracket).
    pub value: Option<f64>,
    pub idle_fuel_lph_nominal: f64,
    pub idle_fuel_lph_at_break_even: Option<f64>,
    /// The saving at the bracket's ends.
    pub saving_at_bracket_money: (f64, f64),
}

/// Break-even values of the optimum.
#[derive(Debug, Clone, Serialize)]
pub struct BreakEven {
    pub design: String,
    pub nominal_total_saving_money: f64,
    pub nominal_fuel_price_per_l: f64,
    /// None: the design saves no fuel, so no fuel price pays it back.
    pub fuel_price_per_l: Option<f64>,
    /// Scale on every bank's price; None: the saving does not cover the accessories and
    /// generator even with free batteries (or the design has no battery cost).
    pub battery_price_scale: Option<f64>,
    #[serde(with = "nonfinite")]
    pub bank_price_money_at_break_even: f64,
    pub idle: IdleBreakEven,
}

/// The conventional van's idle fuel rate (L/h, 1 h standing, no service load).
pub fn idle_rate(params: &Params) -> Result<f64, UncertaintyError> {
    Ok(Case::new(
        params.clone(),
        DriveCycle::idle(3600),
        ServiceLoad::load("none")?,
    )?
    .conventional
    .fuel_l)
}

/// The optimum's saving at parameter values `xs` of `path` (one multi-case call).
fn savings_at(
    sources: &ParamSources,
    nominal: &Nominal,
    path: &str,
    xs: &[f64],
    d: Design,
    evaluator: &mut dyn Evaluator,
) -> Result<Vec<f64>, UncertaintyError> {
    let base = &nominal.case;
    let cases: Vec<Case> = xs
        .par_iter()
        .map(|x| -> Result<Case, UncertaintyError> {
            let p = paths::load_with(sources, &[(path, *x)], "--idle-param")?;
            Ok(Case::new(p, base.cycle.clone(), base.service.clone())?)
        })
        .collect::<Result<_, _>>()?;
    let refs: Vec<&Case> = cases.iter().collect();
    let pairs: Vec<Pair> = (0..cases.len())
        .map(|c| Pair {
            case: c as u32,
            design: d,
        })
        .collect();
    Ok(evaluator
        .evaluate_multi(&refs, &pairs)?
        .iter()
        .map(|e| e.costs.total_saving)
        .collect())
}

/// Break-even values for the design `e` (the nominal optimum's evaluation).
#[allow(clippy::too_many_arguments)]
pub fn break_even(
    sources: &ParamSources,
    nominal: &Nominal,
    e: &Evaluation,
    idle_path: &str,
    bracket: (f64, f64),
    evaluator: &mut dyn Evaluator,
) -> Result<BreakEven, UncertaintyError> {
    let p = &nominal.case.params;
    let econ = &p.economics;
    // Replacements (0 unless `economics.battery_replacement`) are bought at the bank price
    // too: they join the fixed cost of the fuel break-even and scale with the battery price.
    let replacement = e.costs.replacement;
    let fuel_price = econ.break_even_fuel_price(
        e.costs.plug_in + e.costs.initial + replacement,
        e.conventional_fuel_l_per_day,
        e.conventional_unit_fuel_l_per_day,
        e.fuel_l_per_day,
    );
    let bank = &p.banks.bank[e.design.bank];
    let battery = e.design.banks as f64 * bank.price_money * (1.0 + econ.battery_tax);
    let fixed = e.costs.initial - battery;
    let scale = if battery > 0.0 {
        let k = (e.costs.fuel_saving - e.costs.plug_in - fixed) / (battery + replacement);
        (k >= 0.0).then_some(k)
    } else {
        None
    };
    let nominal_value = paths::value_of(p, idle_path)?;
    let (mut lo, mut hi) = bracket;
    let d = e.design;
    let mut xs: Vec<f64> = (0..9).map(|i| lo + (hi - lo) * i as f64 / 8.0).collect();
    let mut s = savings_at(sources, nominal, idle_path, &xs, d, evaluator)?;
    let ends = (s[0], s[8]);
    let mut value = None;
    for _round in 0..4 {
        let Some(i) = (0..8).find(|&i| (s[i] <= 0.0) != (s[i + 1] <= 0.0)) else {
            break;
        };
        lo = xs[i];
        hi = xs[i + 1];
        // Linear interpolation inside the last bracket.
        value = Some(lo + (hi - lo) * s[i] / (s[i] - s[i + 1]));
        xs = (0..9).map(|k| lo + (hi - lo) * k as f64 / 8.0).collect();
        s = savings_at(sources, nominal, idle_path, &xs, d, evaluator)?;
    }
    if let Some(i) = (0..8).find(|&i| (s[i] <= 0.0) != (s[i + 1] <= 0.0)) {
        value = Some(xs[i] + (xs[i + 1] - xs[i]) * s[i] / (s[i] - s[i + 1]));
    }
    let at = |v: f64| -> Result<f64, UncertaintyError> {
        idle_rate(&paths::load_with(
            sources,
            &[(idle_path, v)],
            "--idle-param",
        )?)
    };
    Ok(BreakEven {
        design: d.label(&p.banks),
        nominal_total_saving_money: e.costs.total_saving,
        nominal_fuel_price_per_l: econ.fuel_price_per_l,
        fuel_price_per_l: fuel_price,
        battery_price_scale: scale,
        bank_price_money_at_break_even: scale.map(|k| k * bank.price_money).unwrap_or(f64::NAN),
        idle: IdleBreakEven {
            path: idle_path.into(),
            nominal_value,
            bracket,
            value,
            idle_fuel_lph_nominal: idle_rate(p)?,
            idle_fuel_lph_at_break_even: value.map(at).transpose()?,
            saving_at_bracket_money: ends,
        },
    })
}
