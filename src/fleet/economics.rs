//! Fleet economics: fuel prices and CO₂ per fuel, electricity, horizon and the capital budget
//! (the `[economics]` table of a fleet manifest), and the per-vehicle [`Economics`] they give.
//! The table's `preset` names the economics everything else comes from: a shipped preset
//! (`thesis_ontario_2016`, the default; `us_2025`; `canada_2025`) or an economics file
//! relative to the manifest; the table's own keys then override it.

use super::{Fuel, key_line};
use crate::econ::Economics;
use crate::error::InputError;
use crate::params::{ECONOMICS_PRESETS, source, validate};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::Path;
use toml::Spanned;

#[derive(Deserialize)]
#[serde(untagged)]
pub(crate) enum PerFuel {
    One(f64),
    Each(BTreeMap<String, f64>),
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub(crate) struct EconomicsEntry {
    preset: Option<String>,
    fuel_price_per_l: Option<PerFuel>,
    co2_kg_per_l: Option<PerFuel>,
    electricity_price_per_kwh: Option<f64>,
    days_per_year: Option<f64>,
    years: Option<f64>,
    #[serde(alias = "capital_budget_usd")]
    capital_budget_money: Option<f64>,
}

/// Fleet prices and horizon.
#[derive(Debug, Clone, PartialEq)]
pub struct FleetEconomics {
    pub fuel_price_per_l: BTreeMap<Fuel, f64>,
    pub co2_kg_per_l: BTreeMap<Fuel, f64>,
    pub electricity_price_per_kwh: f64,
    pub days_per_year: f64,
    pub years: f64,
    pub capital_budget_money: Option<f64>,
    /// The economics preset or file the rest comes from (currency, tax, charger, penalty,
    /// time value).
    pub base: Economics,
    /// Its name or file, as the manifest gives it (`thesis_ontario_2016` by default).
    pub base_name: String,
}

impl FleetEconomics {
    /// The per-vehicle [`Economics`] for a vehicle burning `fuel`.
    pub fn for_fuel(&self, fuel: Fuel) -> Economics {
        let diesel = self.fuel_price_per_l[&Fuel::Diesel];
        Economics {
            fuel_price_per_l: self.fuel_price_per_l[&fuel],
            co2_kg_per_l: self.co2_kg_per_l[&fuel],
            // A separate service unit burns diesel, at the fleet's diesel price and CO₂: a
            // price of its own beside another fuel's, none (the fuel price) on a diesel vehicle.
            diesel_price_per_l: (fuel != Fuel::Diesel && diesel != self.fuel_price_per_l[&fuel])
                .then_some(diesel),
            diesel_co2_kg_per_l: self.co2_kg_per_l[&Fuel::Diesel],
            electricity_price_per_kwh: self.electricity_price_per_kwh,
            days_per_year: self.days_per_year,
            years: self.years,
            ..self.base.clone()
        }
    }
}

fn per_fuel(
    file: &str,
    line: u64,
    field: &str,
    v: Option<&PerFuel>,
    default: impl Fn(Fuel) -> f64,
    range: (f64, f64),
) -> Result<BTreeMap<Fuel, f64>, InputError> {
    let mut out: BTreeMap<Fuel, f64> = Fuel::ALL.iter().map(|f| (*f, default(*f))).collect();
    match v {
        None => {}
        Some(PerFuel::One(x)) => {
            for f in Fuel::ALL {
                out.insert(f, *x);
            }
        }
        Some(PerFuel::Each(map)) => {
            for (k, x) in map {
                let fuel = Fuel::ALL
                    .into_iter()
                    .find(|f| f.as_str() == k)
                    .ok_or_else(|| {
                        InputError::field(
                            file,
                            line,
                            format!("{field}.{k}"),
                            "unknown fuel: expected gasoline or diesel",
                        )
                    })?;
                out.insert(fuel, *x);
            }
        }
    }
    for (f, x) in &out {
        if !(x.is_finite() && *x >= range.0 && *x <= range.1) {
            return Err(InputError::field(
                file,
                line,
                format!("{field}.{}", f.as_str()),
                format!("expected a number in [{}, {}], found {x}", range.0, range.1),
            ));
        }
    }
    Ok(out)
}

/// The economics preset `name`, or the economics file `name` relative to `dir`.
fn base_economics(name: &str, dir: &Path) -> Result<Economics, InputError> {
    let arg = if ECONOMICS_PRESETS.iter().any(|(n, _)| *n == name) {
        name.to_string()
    } else {
        dir.join(name).display().to_string()
    };
    let src = source::open(Some(&arg), ECONOMICS_PRESETS, "economics")?;
    let value = source::read::<Economics>(&src, "economics")?;
    let e: Economics = value
        .try_into()
        .map_err(|e: toml::de::Error| InputError::file(&src.label, e.message()))?;
    validate::economics(&e).map_err(|v| InputError::file(&src.label, v.to_string()))?;
    Ok(e)
}

pub(crate) fn economics(
    file: &str,
    text: &str,
    dir: &Path,
    e: Option<&Spanned<EconomicsEntry>>,
) -> Result<FleetEconomics, InputError> {
    let empty = EconomicsEntry::default();
    let (entry, span) = match e {
        Some(s) => (s.get_ref(), s.span()),
        None => (&empty, 0..0),
    };
    let line = |k: &str| key_line(text, span.clone(), k);
    let base_name = entry
        .preset
        .clone()
        .unwrap_or_else(|| ECONOMICS_PRESETS[0].0.to_string());
    let base = base_economics(&base_name, dir).map_err(|err| {
        InputError::field(file, line("preset"), "economics.preset", err.to_string())
    })?;
    let num = |k: &str,
               v: Option<f64>,
               default: f64,
               lo: f64,
               hi: f64,
               lo_open: bool|
     -> Result<f64, InputError> {
        let x = v.unwrap_or(default);
        let ok = x.is_finite() && x <= hi && if lo_open { x > lo } else { x >= lo };
        if ok {
            Ok(x)
        } else {
            let bracket = if lo_open { "(" } else { "[" };
            Err(InputError::field(
                file,
                line(k),
                format!("economics.{k}"),
                format!("expected a number in {bracket}{lo}, {hi}], found {x}"),
            ))
        }
    };
    let fuel_price_per_l = per_fuel(
        file,
        line("fuel_price_per_l"),
        "economics.fuel_price_per_l",
        entry.fuel_price_per_l.as_ref(),
        |f| match f {
            Fuel::Diesel => base.diesel_price_per_l.unwrap_or(base.fuel_price_per_l),
            _ => base.fuel_price_per_l,
        },
        (0.0, 100.0),
    )?;
    let co2_kg_per_l = per_fuel(
        file,
        line("co2_kg_per_l"),
        "economics.co2_kg_per_l",
        entry.co2_kg_per_l.as_ref(),
        |f| {
            if f == Fuel::Gasoline {
                base.co2_kg_per_l
            } else {
                base.diesel_co2_kg_per_l
            }
        },
        (0.0, 10.0),
    )?;
    let capital_budget_money = match entry.capital_budget_money {
        None => None,
        Some(b) => Some(num("capital_budget_money", Some(b), 0.0, 0.0, 1e12, true)?),
    };
    Ok(FleetEconomics {
        fuel_price_per_l,
        co2_kg_per_l,
        electricity_price_per_kwh: num(
            "electricity_price_per_kwh",
            entry.electricity_price_per_kwh,
            base.electricity_price_per_kwh,
            0.0,
            10.0,
            false,
        )?,
        days_per_year: num(
            "days_per_year",
            entry.days_per_year,
            base.days_per_year,
            0.0,
            366.0,
            true,
        )?,
        years: num("years", entry.years, base.years, 0.0, 50.0, true)?,
        capital_budget_money,
        base,
        base_name,
    })
}
