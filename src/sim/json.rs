//! The `raps simulate --json` document, made once here for every caller (the command line
//! prints it, the Python package's `SimResult.to_dict()` parses the same text): the cycle,
//! the conventional van (with its service-drive baseline) and, for a design, the RAPS van,
//! each with its energy ledger
//! (docs/model.md §16). Field names come from the serde serialisation of [`Evaluation`] and
//! [`Ledger`], plus the few named here.

use super::ledger::IDENTITIES;
use super::{Case, Evaluation, Ledger};
use crate::design::{BankBounds, Design};
use serde_json::{Value, json};

/// The whole document for `case`, and `design` when one is given.
pub fn document(case: &Case, design: Option<&Design>) -> Value {
    let eval = design.map(|d| super::evaluate(case, d));
    let ledger =
        design.map(|d| super::raps::simulate_with_ledger(case, &case.design_model(d), &mut ()).1);
    let econ = &case.params.economics;
    let drive = &case.params.vehicle.service_drive;
    json!({
        "currency": econ.money(),
        "discount_rate": econ.discount_rate,
        "fuel_escalation": econ.fuel_escalation,
        "cycle": {
            "name": case.cycle.name,
            "source": case.cycle.source,
            "duration_s": case.cycle.duration_s(),
            "distance_km": case.cycle.distance_km(),
        },
        "service_load": case.service.name,
        "conventional": {
            "fuel_l_per_day": case.conventional.fuel_l,
            "co2_kg_per_day": econ.conventional_co2_kg_per_day(case.conventional.fuel_l, case.conventional.unit_fuel_l),
            "engine_on_s": case.conventional.engine_on_s,
            "idle_s": case.conventional.idle_s,
            "overload_steps": case.conventional.overload_steps,
            "service_drive": {
                "kind": drive.kind.name(),
                "efficiency": drive.efficiency,
                "description": drive.describe(case.peak_service_w),
                "unit_fuel_l_per_day": case.conventional.unit_fuel_l,
                "unit_fuel_money_per_l": econ.unit_fuel_price_per_l(),
            },
            "service_kwh": case.conventional.service_j / 3.6e6,
            "fuel_cost_horizon_money": econ.conventional_fuel_cost_per_day(case.conventional.fuel_l, case.conventional.unit_fuel_l) * econ.horizon_days(),
            "ledger": ledger_json(&case.conventional.ledger),
        },
        "raps": eval.map(|e| {
            let mut v = evaluation_json(case, &e);
            if let Some(l) = &ledger {
                v["ledger"] = ledger_json(l);
            }
            v
        }),
    })
}

/// A ledger as JSON: its terms (J), each identity's residual (J) and the closure (largest
/// |residual| relative to the fuel energy).
pub fn ledger_json(l: &Ledger) -> Value {
    let mut v = serde_json::to_value(l).unwrap_or_default();
    let residuals: serde_json::Map<String, Value> = IDENTITIES
        .iter()
        .zip(l.residuals())
        .map(|(n, r)| (n.to_string(), json!(r)))
        .collect();
    v["residuals_j"] = Value::Object(residuals);
    v["closure"] = json!(l.closure());
    v
}

/// One evaluation as JSON, with the design named.
pub fn evaluation_json(case: &Case, e: &Evaluation) -> Value {
    let mut v = serde_json::to_value(e).unwrap_or_default();
    let econ = &case.params.economics;
    // The IRR is a root search, made here where it is reported (not for every design of a
    // sweep): `-inf` when the design never earns its cost back.
    v["costs"]["irr_per_year"] = crate::nonfinite::json(e.costs.irr(econ));
    v["currency"] = json!(econ.money());
    v["design_label"] = json!(e.design.label(&case.params.banks));
    v["bank_name"] = json!(case.params.banks.bank[e.design.bank].name);
    v["flag_names"] = json!(super::flag::names(e.flags));
    v["out_of_bounds"] = json!(out_of_bounds(case, &e.design));
    v
}

/// Which bound of docs/model.md §12 the design breaks, if any (a design outside the bounds
/// is simulated all the same, and said to be outside).
pub fn out_of_bounds(case: &Case, d: &Design) -> Option<String> {
    let bb = BankBounds::new(&case.params.banks, d.bank, case.peak_service_w, u32::MAX);
    bb.check(d).err().map(|e| e.to_string())
}
