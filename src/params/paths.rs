//! Parameter paths: the `--set` paths of [`Params`] as numbers a fit or a Monte Carlo can
//! read and change.
//!
//! A path names one number: `vehicle.engine.resist_torque_nm`, `economics.fuel_price_per_l`,
//! `banks.bank.EV12_8DA_A.price_money` (array entries are picked by `name`, as `--set` does).
//! [`value_of`] reads the number a [`Params`] holds there; [`load_with`] loads parameters from
//! their sources with extra `path=value` overrides, through the same code as `--set`, so every
//! candidate is validated like user input. [`is_price_only`] tells the paths that change
//! costs but not the simulation.

use crate::error::InputError;
use crate::params::{ParamSources, Params};

/// The number at `path` in `params` (integers read as floats).
pub fn value_of(params: &Params, path: &str) -> Result<f64, InputError> {
    let root = toml::Value::try_from(params)
        .map_err(|e| InputError::value(path, format!("cannot read the parameters: {e}")))?;
    let mut node = &root;
    for key in path.split('.') {
        node = match node {
            toml::Value::Table(t) => t.get(key),
            toml::Value::Array(a) => a
                .iter()
                .find(|e| e.get("name").and_then(|n| n.as_str()) == Some(key)),
            _ => None,
        }
        .ok_or_else(|| {
            InputError::value(
                path,
                format!("no such parameter (`{key}` not found); paths are those of --set, e.g. vehicle.engine.resist_torque_nm"),
            )
        })?;
    }
    match node {
        toml::Value::Float(f) => Ok(*f),
        toml::Value::Integer(i) => Ok(*i as f64),
        other => Err(InputError::value(
            path,
            format!("expected a path to a number, found a {}", other.type_str()),
        )),
    }
}

/// Loads `src` with `values` applied as `path=value` overrides after the source's own.
/// Errors name `context` (e.g. `--fit vehicle.engine.idle_rpm`) and the value tried.
pub fn load_with(
    src: &ParamSources,
    values: &[(&str, f64)],
    context: &str,
) -> Result<Params, InputError> {
    let mut s = src.clone();
    for (path, v) in values {
        if !v.is_finite() {
            return Err(InputError::value(
                format!("{context} {path}"),
                format!("expected a finite number, found {v}"),
            ));
        }
        s.set.push(format!("{path}={v:?}"));
    }
    Params::load(&s).map_err(|e| {
        let tried = values
            .iter()
            .map(|(p, v)| format!("{p}={v}"))
            .collect::<Vec<_>>()
            .join(", ");
        match e {
            InputError::Value { field, expected } if field.starts_with("--set ") => {
                InputError::value(format!("{context} {}", &field[6..]), expected)
            }
            other => InputError::value(context, format!("with {tried}: {other}")),
        }
    })
}

/// Whether a path changes only costs, never the simulated day: `economics.*`, a bank's
/// `price_money`, a chemistry's `accessories_money` and the generator's `price_money`. Such
/// scenarios reuse one simulation and re-apply the end of day and costs
/// ([`crate::sim::finish`]).
pub fn is_price_only(path: &str) -> bool {
    let parts: Vec<&str> = path.split('.').collect();
    matches!(
        parts.as_slice(),
        ["economics", _]
            | ["banks", "bank", _, "price_money"]
            | ["banks", "chemistry", _, "accessories_money"]
            | ["vehicle", "generator", "price_money"]
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_and_sets_numbers_by_path() {
        let p = Params::defaults();
        assert_eq!(
            value_of(&p, "vehicle.engine.resist_torque_nm").unwrap(),
            20.0
        );
        assert_eq!(
            value_of(&p, "banks.bank.EV12_8DA_A.price_money").unwrap(),
            740.0
        );
        let q = load_with(
            &ParamSources::default(),
            &[("vehicle.engine.willans_e", 0.3412345678901234)],
            "--fit",
        )
        .unwrap();
        assert_eq!(q.vehicle.engine.willans_e, 0.3412345678901234);
        assert!(value_of(&p, "vehicle.engine.nope").is_err());
        assert!(value_of(&p, "vehicle.name").is_err());
        let e = load_with(
            &ParamSources::default(),
            &[("vehicle.engine.idle_rpm", 9000.0)],
            "--fit",
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("--fit") && e.contains("idle_rpm"), "{e}");
    }

    #[test]
    fn price_paths_are_told_apart() {
        assert!(is_price_only("economics.fuel_price_per_l"));
        assert!(is_price_only("banks.bank.GBS_100AH_4S.price_money"));
        assert!(!is_price_only("banks.bank.GBS_100AH_4S.mass_kg"));
        assert!(!is_price_only("vehicle.engine.resist_torque_nm"));
    }
}
