//! The vehicle preset a calibration writes: the whole vehicle with the fitted values, usable
//! with `--vehicle FILE` (or embedded under `src/presets/`), behind a header comment that
//! says how it was made — the command, the model version, the observations with their
//! residuals, the fitted values with standard errors, and the warnings.

use super::CalibError;
use super::calibrate::Calibration;
use crate::params::Params;
use std::fmt::Write;

/// What goes into the header besides the calibration itself.
#[derive(Debug, Clone)]
pub struct PresetMeta<'a> {
    pub name: &'a str,
    pub description: &'a str,
    /// The command line that made it.
    pub command: &'a str,
    /// Free lines placed after the title (e.g. what the observations stand for).
    pub notes: &'a [String],
}

/// The model version the preset was fitted with: the crate version and a fingerprint of the
/// model — the default van's figures for one design on the industry day, which change
/// whenever an equation or a controller rule changes (e.g. docs/model.md §9's regen rule).
pub fn model_version() -> String {
    let fp = (|| -> Option<String> {
        let p = Params::defaults();
        let d = crate::design::Design::parse("EV12_8DA_A:1:0.70:0.75", &p.banks).ok()?;
        let case = crate::sim::Case::new(
            p,
            crate::cycle::load("industry_partner").ok()?,
            crate::cycle::ServiceLoad::default_reefer(),
        )
        .ok()?;
        let e = crate::sim::evaluate(&case, &d);
        Some(format!(
            "default van, EV12_8DA_A:1:0.70:0.75 on industry_partner: {:.4} L/day (conventional {:.4}), regen {:.4} kWh, engine charge {:.4} kWh",
            e.fuel_l_per_day, e.conventional_fuel_l_per_day, e.regen_kwh, e.engine_charge_kwh
        ))
    })()
    .unwrap_or_else(|| "unavailable".into());
    format!(
        "raps {}; model fingerprint: {fp}",
        env!("CARGO_PKG_VERSION")
    )
}

fn num(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.6}")
            .trim_end_matches('0')
            .trim_end_matches('.')
            .to_string()
    } else {
        format!("{v}")
    }
}

/// The preset text: header comment and the vehicle of `fitted` (the base parameters with
/// the fitted values), renamed.
pub fn preset_toml(
    fitted: &Params,
    cal: &Calibration,
    meta: &PresetMeta,
) -> Result<String, CalibError> {
    let mut v = fitted.vehicle.clone();
    v.name = meta.name.to_string();
    v.description = meta.description.to_string();
    let body = toml::to_string(&v)
        .map_err(|e| CalibError::Problem(format!("cannot write the preset: {e}")))?;
    let mut h = String::new();
    let _ = writeln!(h, "# {} — {}", meta.name, meta.description);
    let _ = writeln!(h, "#");
    let _ = writeln!(
        h,
        "# Made by `raps calibrate`; regenerate, do not edit by hand:"
    );
    let _ = writeln!(h, "#   {}", meta.command);
    let _ = writeln!(h, "# Model version: {}", model_version());
    for n in meta.notes {
        let _ = writeln!(h, "# {n}");
    }
    let _ = writeln!(h, "#");
    let _ = writeln!(h, "# Fitted parameters (value ± standard error; bounds):");
    for p in &cal.params {
        let _ = writeln!(
            h,
            "#   {} = {} ± {}  [{} .. {}]{}",
            p.path,
            num(p.value),
            num(p.std_error),
            num(p.lo),
            num(p.hi),
            p.at_bound
                .map(|b| format!("  AT {} BOUND", b.to_uppercase()))
                .unwrap_or_default()
        );
        if !p.path.starts_with("vehicle.") {
            let _ = writeln!(
                h,
                "#     (not part of a vehicle preset: pass --set {}={} with it)",
                p.path,
                num(p.value)
            );
        }
    }
    let _ = writeln!(h, "#   uncertainty convention: {}", cal.convention);
    let _ = writeln!(
        h,
        "#   χ² = {:.4}, {} residuals, {} degrees of freedom",
        cal.uncertainty.chi2, cal.uncertainty.residuals, cal.uncertainty.dof
    );
    let _ = writeln!(h, "#");
    let _ = writeln!(
        h,
        "# Observations ({}): measured ± σ → model (residual, relative, in σ):",
        cal.observations_file
    );
    for o in &cal.observations {
        let _ = writeln!(
            h,
            "#   {}: {} ± {} {} → {} ({:+}, {:+.1} %, {:+.2} σ); start {} ({:+.1} %){}",
            o.label,
            num(o.value),
            num(o.sigma),
            o.unit,
            num(o.model),
            num(o.residual),
            100.0 * o.relative,
            o.in_sigma,
            num(o.start_model),
            100.0 * (o.start_model - o.value) / o.value,
            o.design
                .as_deref()
                .map(|d| format!("  [{}; design {d}]", o.input))
                .unwrap_or_else(|| format!("  [{}; conventional van]", o.input))
        );
    }
    if !cal.warnings.is_empty() {
        let _ = writeln!(h, "#");
        let _ = writeln!(h, "# Warnings:");
        for w in &cal.warnings {
            let _ = writeln!(h, "#   {w}");
        }
    }
    let _ = writeln!(h);
    let text = h + &body;
    // The preset must read back as a valid vehicle.
    let back: crate::vehicle::Vehicle = toml::from_str(&text)
        .map_err(|e| CalibError::Problem(format!("the written preset does not read back: {e}")))?;
    crate::params::validate::vehicle(&back)
        .map_err(|e| CalibError::Problem(format!("the written preset is not valid: {e}")))?;
    Ok(text)
}
