//! The observation file's entries as written ([`Raw`]) and the four kinds of what fleets
//! measure (`epa_label`, `idle_rate`, `fuel_card`, `ecu`; docs/calibration.md, "Observation
//! kinds") expanded into plain measurements ([`expand`] → [`Measure`]), each key checked and an
//! error naming the entry's file:line:field.

use super::{IDLE_RATE_S, Quantity};
use crate::error::InputError;
use serde::Deserialize;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct File {
    pub(super) observation: Vec<Raw>,
}

/// One entry of `days`: a day's cycle and how many such days the period had.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct DayCount {
    pub(super) cycle: String,
    pub(super) count: u32,
}

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct Raw {
    pub(super) label: String,
    pub(super) kind: Option<String>,
    pub(super) quantity: Option<Quantity>,
    pub(super) city_mpg: Option<f64>,
    pub(super) highway_mpg: Option<f64>,
    pub(super) test_cargo_kg: Option<f64>,
    pub(super) l_per_h: Option<f64>,
    pub(super) litres: Option<f64>,
    pub(super) days: Option<Vec<DayCount>>,
    pub(super) idle_fuel_l: Option<f64>,
    pub(super) idle_hours: Option<f64>,
    pub(super) total_fuel_l: Option<f64>,
    pub(super) total_sigma: Option<f64>,
    pub(super) idle_s: Option<u32>,
    pub(super) cycle: Option<String>,
    pub(super) log: Option<String>,
    pub(super) service: Option<String>,
    pub(super) service_w: Option<f64>,
    pub(super) design: Option<String>,
    pub(super) value: Option<f64>,
    pub(super) sigma: f64,
}

impl Raw {
    /// The keys this entry gives (besides `label`, `kind` and `sigma`).
    pub(super) fn given(&self) -> Vec<&'static str> {
        let keys = [
            ("quantity", self.quantity.is_some()),
            ("city_mpg", self.city_mpg.is_some()),
            ("highway_mpg", self.highway_mpg.is_some()),
            ("test_cargo_kg", self.test_cargo_kg.is_some()),
            ("l_per_h", self.l_per_h.is_some()),
            ("litres", self.litres.is_some()),
            ("days", self.days.is_some()),
            ("idle_fuel_l", self.idle_fuel_l.is_some()),
            ("idle_hours", self.idle_hours.is_some()),
            ("total_fuel_l", self.total_fuel_l.is_some()),
            ("total_sigma", self.total_sigma.is_some()),
            ("idle_s", self.idle_s.is_some()),
            ("cycle", self.cycle.is_some()),
            ("log", self.log.is_some()),
            ("service", self.service.is_some()),
            ("service_w", self.service_w.is_some()),
            ("design", self.design.is_some()),
            ("value", self.value.is_some()),
        ];
        keys.iter().filter(|(_, g)| *g).map(|(k, _)| *k).collect()
    }
}

/// The keys each kind takes besides `label`, `kind` and `sigma`; the first group is
/// required.
pub(super) fn kind_keys(kind: &str) -> Option<(&'static [&'static str], &'static [&'static str])> {
    Some(match kind {
        "epa_label" => (&["city_mpg", "highway_mpg"], &["test_cargo_kg"]),
        "idle_rate" => (&["l_per_h"], &["service", "service_w"]),
        "fuel_card" => (&["litres", "days"], &["service", "service_w"]),
        "ecu" => (
            &["idle_fuel_l", "idle_hours"],
            &[
                "total_fuel_l",
                "days",
                "total_sigma",
                "service",
                "service_w",
            ],
        ),
        _ => return None,
    })
}

/// A plain measurement: what one entry of a kind becomes (one or more of them), with the
/// days of a period and the test cargo beside it.
pub(super) struct Measure {
    pub(super) raw: Raw,
    /// `(cycle, count)` of a period's days: the litres are `Σ count·day litres`.
    pub(super) days: Vec<(String, f64)>,
    pub(super) cargo_kg: Option<f64>,
}

/// A positive finite number, or the error `err(key, …)` names.
pub(super) fn positive(
    v: Option<f64>,
    key: &str,
    what: &str,
    err: &dyn Fn(&str, String) -> InputError,
) -> Result<f64, InputError> {
    match v {
        Some(x) if x.is_finite() && x > 0.0 => Ok(x),
        Some(x) => Err(err(key, format!("expected {what} > 0, found {x}"))),
        None => Err(err(key, format!("expected {what}"))),
    }
}

/// Expands an entry of a kind into plain measurements (an entry without `kind` is one).
// long: one arm per observation kind, each a few lines; the kinds read best side by side.
pub(super) fn expand(
    r: Raw,
    err: &dyn Fn(&str, String) -> InputError,
) -> Result<Vec<Measure>, InputError> {
    let Some(kind) = r.kind.clone() else {
        return Ok(vec![Measure {
            raw: r,
            days: Vec::new(),
            cargo_kg: None,
        }]);
    };
    let (required, optional) = kind_keys(&kind).ok_or_else(|| {
        err(
            "kind",
            format!("unknown kind `{kind}`: expected epa_label, idle_rate, fuel_card or ecu"),
        )
    })?;
    let given = r.given();
    if let Some(k) = given
        .iter()
        .find(|k| !required.contains(k) && !optional.contains(k))
    {
        return Err(err(
            k,
            format!(
                "`{k}` is not used by kind = \"{kind}\" (it takes {})",
                required
                    .iter()
                    .chain(optional)
                    .copied()
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        ));
    }
    if let Some(k) = required.iter().find(|k| !given.contains(k)) {
        return Err(err("kind", format!("kind = \"{kind}\" needs `{k}`")));
    }
    let days = |r: &Raw| -> Result<Vec<(String, f64)>, InputError> {
        let d = r.days.clone().unwrap_or_default();
        if d.is_empty() {
            return Err(err(
                "days",
                "expected at least one { cycle, count } day".into(),
            ));
        }
        d.into_iter()
            .map(|x| {
                if (1..=100_000).contains(&x.count) {
                    Ok((x.cycle, x.count as f64))
                } else {
                    Err(err(
                        "days",
                        format!(
                            "expected a count of 1 to 100000 days for `{}`, found {}",
                            x.cycle, x.count
                        ),
                    ))
                }
            })
            .collect()
    };
    let plain = |label: String, quantity: Quantity, value: f64, sigma: f64| Raw {
        label,
        quantity: Some(quantity),
        value: Some(value),
        sigma,
        service: r.service.clone(),
        service_w: r.service_w,
        ..Raw::default()
    };
    Ok(match kind.as_str() {
        "epa_label" => {
            use crate::vehicle::anchors::{
                l_per_100km, unadjusted_city_mpg, unadjusted_highway_mpg,
            };
            let city = positive(r.city_mpg, "city_mpg", "a label value in mpg", err)?;
            let hwy = positive(r.highway_mpg, "highway_mpg", "a label value in mpg", err)?;
            let cargo = match r.test_cargo_kg {
                // EPA's loaded vehicle weight: curb + 300 lb.
                None => crate::vehicle::anchors::EPA_TEST_LOAD_KG,
                Some(c) if c.is_finite() && (0.0..=20_000.0).contains(&c) => c,
                Some(c) => {
                    return Err(err(
                        "test_cargo_kg",
                        format!("expected a cargo in [0, 20000] kg, found {c}"),
                    ));
                }
            };
            let mut out = Vec::new();
            for (cycle, what, mpg, unadjusted) in [
                ("udds", "city", city, unadjusted_city_mpg(city)),
                ("hwfet", "highway", hwy, unadjusted_highway_mpg(hwy)),
            ] {
                if !(unadjusted.is_finite() && unadjusted > 0.0) {
                    return Err(err(
                        if what == "city" {
                            "city_mpg"
                        } else {
                            "highway_mpg"
                        },
                        format!(
                            "a {what} label of {mpg} mpg has no unadjusted value (EPA's formula needs a label below 300 mpg)"
                        ),
                    ));
                }
                let mut m = plain(
                    format!(
                        "{}: {what} label {mpg} mpg → unadjusted {} {:.2} mpg",
                        r.label,
                        cycle.to_uppercase(),
                        unadjusted
                    ),
                    Quantity::FuelLPer100km,
                    l_per_100km(unadjusted),
                    r.sigma,
                );
                m.cycle = Some(cycle.into());
                m.service = Some("none".into());
                out.push(Measure {
                    raw: m,
                    days: Vec::new(),
                    cargo_kg: Some(cargo),
                });
            }
            out
        }
        "idle_rate" => {
            let v = positive(r.l_per_h, "l_per_h", "an idle rate in L/h", err)?;
            let mut m = plain(r.label.clone(), Quantity::FuelLph, v, r.sigma);
            m.idle_s = Some(IDLE_RATE_S);
            vec![Measure {
                raw: m,
                days: Vec::new(),
                cargo_kg: None,
            }]
        }
        "fuel_card" => {
            let v = positive(r.litres, "litres", "the period's litres", err)?;
            let d = days(&r)?;
            let mut m = plain(r.label.clone(), Quantity::FuelL, v, r.sigma);
            m.cycle = Some(d[0].0.clone());
            vec![Measure {
                raw: m,
                days: d,
                cargo_kg: None,
            }]
        }
        _ => {
            // ecu
            let fuel = positive(r.idle_fuel_l, "idle_fuel_l", "the idle fuel in L", err)?;
            let hours = positive(r.idle_hours, "idle_hours", "the idle hours", err)?;
            let mut m = plain(
                format!("{}: idle fuel {fuel} L over {hours} h", r.label),
                Quantity::FuelLph,
                fuel / hours,
                r.sigma,
            );
            m.idle_s = Some(IDLE_RATE_S);
            let mut out = vec![Measure {
                raw: m,
                days: Vec::new(),
                cargo_kg: None,
            }];
            match (r.total_fuel_l, r.days.is_some(), r.total_sigma) {
                (None, false, None) => {}
                (Some(_), true, Some(s)) => {
                    let total =
                        positive(r.total_fuel_l, "total_fuel_l", "the total fuel in L", err)?;
                    let s = positive(Some(s), "total_sigma", "an uncertainty in L", err)?;
                    let d = days(&r)?;
                    let mut t = plain(
                        format!("{}: total fuel", r.label),
                        Quantity::FuelL,
                        total,
                        s,
                    );
                    t.cycle = Some(d[0].0.clone());
                    out.push(Measure {
                        raw: t,
                        days: d,
                        cargo_kg: None,
                    });
                }
                _ => {
                    return Err(err(
                        "total_fuel_l",
                        "the ECU's total fuel needs all of total_fuel_l, days and total_sigma"
                            .into(),
                    ));
                }
            }
            out
        }
    })
}
