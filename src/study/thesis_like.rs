//! The thesis-like preset (`src/presets/thesis_like.toml`) beside the default: which
//! parameters it changes ([`ThesisLikeSet`]), the bounds its calibration ran against (read
//! from the preset's header, [`fitted`]), the idle fuel rates of both, and per day the four
//! Table 4-7 fuels recomputed with both parameter sets ([`ThesisLikeDay`]) — recomputed, not
//! copied from the header, so the residuals are those of the model that writes the report.
//!
//! Main types: [`ThesisLikeSet`], [`ThesisLikeDay`], [`FittedParam`].

use super::StudyError;
use super::depends::{ParamChange, changes, idle_fuel_lph, stop_fuel};
use super::thesis;
use crate::design::Design;
use crate::params::Params;
use crate::sim::{self, Case};
use serde::Serialize;

/// One parameter the calibration fitted, as the preset's header states it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FittedParam {
    pub path: String,
    pub value: f64,
    /// The bounds the calibration called defensible.
    pub lower: f64,
    pub upper: f64,
    /// The header's remark, e.g. `AT UPPER BOUND`.
    pub remark: Option<String>,
}

/// The fitted parameters listed in a preset header written by `raps calibrate`
/// (`#   path = value ± error  [lower .. upper]  REMARK`); lines of another shape are
/// skipped, so an edited header loses lines, never the report.
pub fn fitted(preset: &str) -> Vec<FittedParam> {
    preset
        .lines()
        .take_while(|l| l.starts_with('#'))
        .filter_map(|l| {
            let l = l.trim_start_matches('#').trim();
            let (path, rest) = l.split_once(" = ")?;
            if !path.starts_with("vehicle.") && !path.starts_with("economics.") {
                return None;
            }
            let (value, rest) = rest.split_once(" ± ")?;
            let (_, rest) = rest.split_once('[')?;
            let (bounds, remark) = rest.split_once(']')?;
            let (lower, upper) = bounds.split_once("..")?;
            let remark = remark.trim();
            Some(FittedParam {
                path: path.trim().to_string(),
                value: value.trim().parse().ok()?,
                lower: lower.trim().parse().ok()?,
                upper: upper.trim().parse().ok()?,
                remark: (!remark.is_empty()).then(|| remark.to_string()),
            })
        })
        .collect()
}

/// The embedded thesis-like preset's text.
pub fn preset_text() -> &'static str {
    crate::params::VEHICLES
        .iter()
        .find(|(n, _)| *n == "thesis_like")
        .map(|(_, t)| *t)
        .expect("the thesis_like preset is embedded")
}

/// The thesis-like parameter set against the default.
#[derive(Debug, Clone, Serialize)]
pub struct ThesisLikeSet {
    /// Every parameter the preset changes.
    pub changes: Vec<ParamChange>,
    /// The fitted parameters and their bounds (from the preset's header).
    pub fitted: Vec<FittedParam>,
    /// The service load of the idle rates, W (the study's peak service load).
    pub reefer_w: f64,
    /// Conventional van standing with the reefer on, L/h: `(default, thesis-like)`.
    pub idle_lph_reefer: (f64, f64),
    /// Conventional van standing with no service load, L/h: `(default, thesis-like)`.
    pub idle_lph_bare: (f64, f64),
}

impl ThesisLikeSet {
    pub fn new(defaults: &Params, tl: &Params, reefer_w: f64) -> Result<Self, StudyError> {
        Ok(ThesisLikeSet {
            changes: changes(defaults, tl),
            fitted: fitted(preset_text()),
            reefer_w,
            idle_lph_reefer: (
                idle_fuel_lph(defaults, reefer_w)?,
                idle_fuel_lph(tl, reefer_w)?,
            ),
            idle_lph_bare: (idle_fuel_lph(defaults, 0.0)?, idle_fuel_lph(tl, 0.0)?),
        })
    }
}

/// One day's Table 4-7 fuels, thesis and model, with both parameter sets.
#[derive(Debug, Clone, Serialize)]
pub struct ThesisLikeDay {
    /// Table 4-7: `(conventional, optimal RAPS)`, L/day.
    pub thesis_fuel_l: (f64, f64),
    /// The thesis' optimal design (the one behind Table 4-7's RAPS fuel).
    pub thesis_design: Design,
    /// Conventional van, L/day: `(default, thesis-like)`.
    pub conventional_fuel_l: (f64, f64),
    /// The thesis' optimal design in our model, L/day: `(default, thesis-like)`.
    pub thesis_design_fuel_l: (f64, f64),
    /// The conventional van's fuel while stopped, L/day: `(default, thesis-like)`.
    pub stop_fuel_l: (f64, f64),
    /// Time stopped over the day, s.
    pub stopped_s: f64,
}

impl ThesisLikeDay {
    /// The day of `base` (a case with the default parameters) against `tl`; `None` when the
    /// thesis has no Table 4-7 row for the day.
    pub fn new(base: &Case, tl: &Params) -> Result<Option<Self>, StudyError> {
        let (Some(fuel), Some((bank, o))) = (
            thesis::fuel(&base.cycle.name),
            thesis::best_design(&base.cycle.name),
        ) else {
            return Ok(None);
        };
        let d = Design {
            bank: base.params.banks.index_of(bank)?,
            banks: o.banks,
            soc_low: o.soc_low_pct / 100.0,
            soc_high: o.soc_high_pct / 100.0,
            generator: 0,
        };
        let other = Case::new(tl.clone(), base.cycle.clone(), base.service.clone())?;
        let (stop_default, stopped_s) = stop_fuel(base);
        Ok(Some(ThesisLikeDay {
            thesis_fuel_l: fuel.per_day,
            thesis_design: d,
            conventional_fuel_l: (base.conventional.fuel_l, other.conventional.fuel_l),
            thesis_design_fuel_l: (
                sim::evaluate(base, &d).fuel_l_per_day,
                sim::evaluate(&other, &d).fuel_l_per_day,
            ),
            stop_fuel_l: (stop_default, stop_fuel(&other).0),
            stopped_s,
        }))
    }

    /// The thesis' saving, L/day.
    pub fn thesis_saving_l(&self) -> f64 {
        self.thesis_fuel_l.0 - self.thesis_fuel_l.1
    }

    /// The idle rate the thesis' saving would need if it all came from stopping the engine,
    /// L/h.
    pub fn implied_idle_lph(&self) -> f64 {
        self.thesis_saving_l() / (self.stopped_s / 3600.0)
    }

    /// Relative residuals of the thesis-like model against Table 4-7:
    /// `(conventional, optimal RAPS)`.
    pub fn residuals(&self) -> (f64, f64) {
        let r = |model: f64, thesis: f64| (model - thesis) / thesis;
        (
            r(self.conventional_fuel_l.1, self.thesis_fuel_l.0),
            r(self.thesis_design_fuel_l.1, self.thesis_fuel_l.1),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_preset_header_lists_its_fitted_parameters() {
        let f = fitted(preset_text());
        let paths: Vec<&str> = f.iter().map(|p| p.path.as_str()).collect();
        assert!(paths.contains(&"vehicle.engine.willans_e"), "{f:?}");
        assert!(f.iter().all(|p| p.lower < p.upper));
        let e = f
            .iter()
            .find(|p| p.path == "vehicle.engine.willans_e")
            .unwrap();
        assert_eq!(e.value, 0.42);
        assert_eq!(e.remark.as_deref(), Some("AT UPPER BOUND"));
    }
}
