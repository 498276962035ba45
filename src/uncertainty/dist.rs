//! Parameter distributions, read from a documented TOML file:
//!
//! ```toml
//! [[parameter]]
//! path = "vehicle.engine.resist_torque_nm"   # any --set path (vehicle.…, banks.bank.NAME.…,
//!                                            # economics.…), or banks.price_scale (every
//!                                            # bank's price_money times the value)
//! label = "T_R"                              # optional, for reports
//! dist = "triangular"                        # uniform | normal | triangular
//! low = 10.0                                 # uniform, triangular: support; normal: optional
//! mode = 20.0                                # triangular
//! high = 40.0                                #   truncation bounds
//! # mean = 1.5, sd = 0.2                     # normal
//! ```
//!
//! Every distribution is sampled by its inverse CDF ([`Dist::quantile`]) from one seeded
//! stream, so a seed gives the same scenarios everywhere. The normal CDF uses the
//! complementary error function of Numerical Recipes (relative error < 1.2e-7) and its
//! inverse Acklam's rational approximation refined by one Newton step.

use crate::error::{InputError, read_text, toml_error};
use crate::params::Params;
use crate::params::paths;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The path that scales every bank's price.
pub const PRICE_SCALE: &str = "banks.price_scale";

/// A distribution of one number.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "dist", rename_all = "snake_case")]
pub enum Dist {
    Uniform {
        low: f64,
        high: f64,
    },
    /// Normal, optionally truncated to `[low, high]` (±∞ when absent).
    Normal {
        mean: f64,
        sd: f64,
        low: f64,
        high: f64,
    },
    Triangular {
        low: f64,
        mode: f64,
        high: f64,
    },
}

/// Standard normal CDF.
pub fn norm_cdf(x: f64) -> f64 {
    0.5 * erfc(-x / std::f64::consts::SQRT_2)
}

fn erfc(x: f64) -> f64 {
    let z = x.abs();
    let t = 1.0 / (1.0 + 0.5 * z);
    let r = t
        * (-z * z - 1.26551223
            + t * (1.00002368
                + t * (0.37409196
                    + t * (0.09678418
                        + t * (-0.18628806
                            + t * (0.27886807
                                + t * (-1.13520398
                                    + t * (1.48851587 + t * (-0.82215223 + t * 0.17087277)))))))))
            .exp();
    if x >= 0.0 { r } else { 2.0 - r }
}

/// Standard normal quantile (inverse CDF), `p` in (0, 1).
pub fn norm_ppf(p: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969683028665376e1,
        2.209460984245205e2,
        -2.759285104469687e2,
        1.38357751867269e2,
        -3.066479806614716e1,
        2.506628277459239,
    ];
    const B: [f64; 5] = [
        -5.447609879822406e1,
        1.615858368580409e2,
        -1.556989798598866e2,
        6.680131188771972e1,
        -1.328068155288572e1,
    ];
    const C: [f64; 6] = [
        -7.784894002430293e-3,
        -3.223964580411365e-1,
        -2.400758277161838,
        -2.549732539343734,
        4.374664141464968,
        2.938163982698783,
    ];
    const D: [f64; 4] = [
        7.784695709041462e-3,
        3.224671290700398e-1,
        2.445134137142996,
        3.754408661907416,
    ];
    if p <= 0.0 {
        return f64::NEG_INFINITY;
    }
    if p >= 1.0 {
        return f64::INFINITY;
    }
    let pl = 0.02425;
    let x = if p < pl {
        let q = (-2.0 * p.ln()).sqrt();
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    } else if p <= 1.0 - pl {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    } else {
        let q = (-2.0 * (1.0 - p).ln()).sqrt();
        -(((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    };
    // One Newton step on the CDF.
    let e = norm_cdf(x) - p;
    let pdf = (-0.5 * x * x).exp() / (2.0 * std::f64::consts::PI).sqrt();
    if pdf > 0.0 { x - e / pdf } else { x }
}

impl Dist {
    /// The value with CDF `u` (u in [0, 1]).
    pub fn quantile(&self, u: f64) -> f64 {
        let u = u.clamp(0.0, 1.0);
        match *self {
            Dist::Uniform { low, high } => low + u * (high - low),
            Dist::Normal {
                mean,
                sd,
                low,
                high,
            } => {
                let (a, b) = (norm_cdf((low - mean) / sd), norm_cdf((high - mean) / sd));
                let p = (a + u * (b - a)).clamp(1e-15, 1.0 - 1e-15);
                (mean + sd * norm_ppf(p)).clamp(low, high)
            }
            Dist::Triangular { low, mode, high } => {
                let f = (mode - low) / (high - low);
                if u < f {
                    low + (u * (high - low) * (mode - low)).sqrt()
                } else {
                    high - ((1.0 - u) * (high - low) * (high - mode)).sqrt()
                }
            }
        }
    }

    /// Whether `v` lies in the support.
    pub fn contains(&self, v: f64) -> bool {
        match *self {
            Dist::Uniform { low, high }
            | Dist::Triangular { low, high, .. }
            | Dist::Normal { low, high, .. } => v >= low && v <= high,
        }
    }
}

/// One uncertain parameter.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ParamDist {
    pub path: String,
    pub label: String,
    pub dist: Dist,
    /// The base parameters' value (the nominal scenario).
    pub nominal: f64,
    /// Whether the parameter changes only costs ([`paths::is_price_only`] or the price scale).
    pub price_only: bool,
    pub line: u64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    parameter: Vec<Raw>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Raw {
    path: String,
    label: Option<String>,
    dist: String,
    low: Option<f64>,
    high: Option<f64>,
    mode: Option<f64>,
    mean: Option<f64>,
    sd: Option<f64>,
}

/// Line of `key = …` inside the `i`-th `[[parameter]]` block (or of the header).
fn line_of(text: &str, i: usize, key: Option<&str>) -> u64 {
    crate::input::entry_line(text, "parameter", i, key)
}

/// Reads a distribution file; nominal values come from `base`.
pub fn load(path: &Path, base: &Params) -> Result<Vec<ParamDist>, InputError> {
    parse(&path.display().to_string(), &read_text(path)?, base)
}

/// Parses distribution text; `file` names it in errors.
// long: one check per field of a distribution entry, each naming its TOML line.
pub fn parse(file: &str, text: &str, base: &Params) -> Result<Vec<ParamDist>, InputError> {
    let raw: File = toml::from_str(text).map_err(|e| toml_error(file, text, &e))?;
    if raw.parameter.is_empty() {
        return Err(InputError::file(
            file,
            "expected at least one [[parameter]]",
        ));
    }
    let mut out: Vec<ParamDist> = Vec::new();
    for (i, r) in raw.parameter.into_iter().enumerate() {
        let err = |key: &str, what: String| {
            InputError::field(
                file,
                line_of(text, i, Some(key)),
                format!("parameter.{key}"),
                what,
            )
        };
        let fin = |key: &str, v: Option<f64>| -> Result<Option<f64>, InputError> {
            match v {
                Some(x) if !x.is_finite() => {
                    Err(err(key, format!("expected a finite number, found {x}")))
                }
                other => Ok(other),
            }
        };
        let (low, high, mode, mean, sd) = (
            fin("low", r.low)?,
            fin("high", r.high)?,
            fin("mode", r.mode)?,
            fin("mean", r.mean)?,
            fin("sd", r.sd)?,
        );
        let need = |key: &str, v: Option<f64>| {
            v.ok_or_else(|| err("dist", format!("a {} distribution needs `{key}`", r.dist)))
        };
        let unused = |keys: &[(&str, Option<f64>)]| -> Result<(), InputError> {
            match keys.iter().find(|(_, v)| v.is_some()) {
                Some((k, _)) => Err(err(k, format!("a {} distribution takes no `{k}`", r.dist))),
                None => Ok(()),
            }
        };
        let dist = match r.dist.as_str() {
            "uniform" => {
                unused(&[("mode", mode), ("mean", mean), ("sd", sd)])?;
                let (l, h) = (need("low", low)?, need("high", high)?);
                if l >= h {
                    return Err(err("high", format!("expected high > low ({l}), found {h}")));
                }
                Dist::Uniform { low: l, high: h }
            }
            "triangular" => {
                unused(&[("mean", mean), ("sd", sd)])?;
                let (l, m, h) = (need("low", low)?, need("mode", mode)?, need("high", high)?);
                if l >= h {
                    return Err(err("high", format!("expected high > low ({l}), found {h}")));
                }
                if !(l..=h).contains(&m) {
                    return Err(err(
                        "mode",
                        format!("expected a mode in [{l}, {h}], found {m}"),
                    ));
                }
                Dist::Triangular {
                    low: l,
                    mode: m,
                    high: h,
                }
            }
            "normal" => {
                unused(&[("mode", mode)])?;
                let (m, s) = (need("mean", mean)?, need("sd", sd)?);
                if s <= 0.0 {
                    return Err(err(
                        "sd",
                        format!("expected a standard deviation > 0, found {s}"),
                    ));
                }
                let (l, h) = (
                    low.unwrap_or(f64::NEG_INFINITY),
                    high.unwrap_or(f64::INFINITY),
                );
                if l >= h {
                    return Err(err("high", format!("expected high > low ({l}), found {h}")));
                }
                if norm_cdf((h - m) / s) - norm_cdf((l - m) / s) < 1e-6 {
                    return Err(err(
                        "low",
                        "the truncation bounds leave almost none of the distribution".into(),
                    ));
                }
                Dist::Normal {
                    mean: m,
                    sd: s,
                    low: l,
                    high: h,
                }
            }
            other => {
                return Err(err(
                    "dist",
                    format!("expected uniform, normal or triangular, found `{other}`"),
                ));
            }
        };
        let nominal = if r.path == PRICE_SCALE {
            1.0
        } else {
            paths::value_of(base, &r.path).map_err(|e| err("path", e.to_string()))?
        };
        if out.iter().any(|p| p.path == r.path) {
            return Err(err("path", format!("`{}` is given twice", r.path)));
        }
        out.push(ParamDist {
            label: r.label.clone().unwrap_or_else(|| r.path.clone()),
            price_only: r.path == PRICE_SCALE || paths::is_price_only(&r.path),
            path: r.path,
            dist,
            nominal,
            line: line_of(text, i, None),
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_invert_the_cdfs() {
        for p in [0.001, 0.1, 0.5, 0.9, 0.999] {
            assert!((norm_cdf(norm_ppf(p)) - p).abs() < 1e-7, "{p}");
        }
        assert!((norm_ppf(0.975) - 1.959964).abs() < 1e-5);
        let t = Dist::Triangular {
            low: 0.0,
            mode: 1.0,
            high: 4.0,
        };
        assert!((t.quantile(0.25) - 1.0).abs() < 1e-12);
        let n = Dist::Normal {
            mean: 0.0,
            sd: 1.0,
            low: 0.0,
            high: f64::INFINITY,
        };
        assert!((n.quantile(0.5) - 0.6744897).abs() < 1e-5);
    }
}
