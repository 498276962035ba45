//! Diesel where it burns (docs/model.md §11, "Whose fuel, at which price"): a vehicle whose
//! engine burns diesel takes the economics' diesel price and CO₂ unless the user set its own;
//! a separate service unit's litres are diesel, at the diesel price and CO₂, beside a
//! gasoline van's; the break-even fuel price holds the unit's own price, so the saving at it
//! is zero; a fleet's gasoline van prices its unit the same way.

use raps::cycle::{self, ServiceLoad};
use raps::design::Design;
use raps::econ::DIESEL_CO2_KG_PER_L;
use raps::params::{FlagValue, ParamSources, Params};
use raps::sim::{self, Case, Evaluation};

fn load(vehicle: &str, economics: &str, set: &[&str]) -> Params {
    Params::load(&ParamSources {
        vehicle: Some(vehicle.into()),
        economics: Some(economics.into()),
        set: set.iter().map(|s| s.to_string()).collect(),
        ..Default::default()
    })
    .unwrap()
}

fn evaluate(p: Params) -> Evaluation {
    let d = Design::parse("EV12_8DA_A:2:0.70:0.75", &p.banks).unwrap();
    let c = Case::new(
        p,
        cycle::load("industry_partner").unwrap(),
        ServiceLoad::default_reefer(),
    )
    .unwrap();
    sim::evaluate(&c, &d)
}

#[test]
fn a_diesel_vehicle_takes_the_diesel_price_and_co2() {
    let gasoline = load("gmc_savana_2500", "us_2025", &[]).economics;
    let diesel_price = gasoline.diesel_price_per_l.expect("us_2025 prices diesel");
    assert_ne!(diesel_price, gasoline.fuel_price_per_l);
    let truck = load("isuzu_npr_hd_diesel", "us_2025", &[]).economics;
    assert_eq!(truck.fuel_price_per_l, diesel_price);
    assert_eq!(truck.co2_kg_per_l, DIESEL_CO2_KG_PER_L);
    // Its separate unit burns its own fuel.
    assert_eq!(truck.diesel_price_per_l, None);
    assert_eq!(truck.unit_fuel_price_per_l(), diesel_price);
    // What the user sets stays, by --set or by the price flag.
    let own = load(
        "isuzu_npr_hd_diesel",
        "us_2025",
        &["economics.co2_kg_per_l=2.6"],
    );
    assert_eq!(own.economics.co2_kg_per_l, 2.6);
    assert_eq!(own.economics.fuel_price_per_l, diesel_price);
    let flagged = Params::load(&ParamSources {
        vehicle: Some("isuzu_npr_hd_diesel".into()),
        economics: Some("us_2025".into()),
        flags: vec![FlagValue {
            flag: "--fuel-price".into(),
            path: "economics.fuel_price_per_l".into(),
            value: 1.25,
        }],
        ..Default::default()
    })
    .unwrap();
    assert_eq!(flagged.economics.fuel_price_per_l, 1.25);
    let set_diesel = load(
        "isuzu_npr_hd_diesel",
        "us_2025",
        &["economics.diesel_price_per_l=1.05"],
    );
    assert_eq!(set_diesel.economics.fuel_price_per_l, 1.05);
    // Without a diesel price the fuel price stays; CO₂ is diesel's either way.
    let thesis = load("isuzu_npr_hd_diesel", "thesis_ontario_2016", &[]).economics;
    assert_eq!(
        thesis.fuel_price_per_l,
        Params::defaults().economics.fuel_price_per_l
    );
    assert_eq!(thesis.co2_kg_per_l, DIESEL_CO2_KG_PER_L);
    // The gasoline van is as it was.
    assert_eq!(
        gasoline.co2_kg_per_l,
        load("gmc_savana_2500", "us_2025", &[])
            .economics
            .co2_kg_per_l
    );
}

/// The conventional van's cost and CO₂ split its litres: the engine's at the gasoline price
/// and CO₂, the unit's at diesel's (by hand from the evaluation's litres).
#[test]
fn a_separate_unit_is_priced_and_counted_as_diesel() {
    let p = load(
        "gmc_savana_2500",
        "us_2025",
        &["vehicle.service_drive.kind=separate_unit"],
    );
    let econ = p.economics.clone();
    let e = evaluate(p);
    let (l, u) = (
        e.conventional_fuel_l_per_day,
        e.conventional_unit_fuel_l_per_day,
    );
    assert!(u > 0.5 && u < l, "unit {u} of {l} L/day");
    let days = econ.horizon_days();
    let cost = ((l - u) * econ.fuel_price_per_l + u * econ.diesel_price_per_l.unwrap()) * days;
    assert!(
        (e.costs.conventional_fuel - cost).abs() < 1e-9 * cost,
        "{} vs {cost}",
        e.costs.conventional_fuel
    );
    let co2 = (l - u) * econ.co2_kg_per_l + u * DIESEL_CO2_KG_PER_L;
    assert!((e.conventional_co2_kg_per_day - co2).abs() < 1e-12 * co2);
    let net = co2 - e.fuel_l_per_day * econ.co2_kg_per_l - e.grid_co2_kg_per_day;
    assert!((e.net_co2_saved_kg_per_day - net).abs() < 1e-9);
    // Dearer diesel, dearer conventional van: the saving grows by the unit's litres × Δp.
    let dear = evaluate(load(
        "gmc_savana_2500",
        "us_2025",
        &[
            "vehicle.service_drive.kind=separate_unit",
            "economics.diesel_price_per_l=1.5",
        ],
    ));
    let grew = dear.costs.fuel_saving - e.costs.fuel_saving;
    let want = u * (1.5 - econ.diesel_price_per_l.unwrap()) * days;
    assert!((grew - want).abs() < 1e-6 * want, "{grew} vs {want}");
    assert_eq!(
        dear.costs.objective, e.costs.objective,
        "J is the RAPS van's"
    );
}

/// At the break-even fuel price the total saving is zero: with the unit's diesel price held,
/// and (no diesel price) with the unit at the fuel price too.
#[test]
fn the_saving_is_zero_at_the_break_even_price() {
    for economics in ["us_2025", "thesis_ontario_2016"] {
        let set = ["vehicle.service_drive.kind=separate_unit"];
        let e = evaluate(load("gmc_savana_2500", economics, &set));
        let p = load("gmc_savana_2500", economics, &set).economics;
        let be = raps::study::break_even_fuel_price(&e, &p).expect("a break-even price");
        let at = format!("economics.fuel_price_per_l={be}");
        let z = evaluate(load("gmc_savana_2500", economics, &[set[0], &at]));
        assert!(
            z.costs.total_saving.abs() < 1e-6 * z.costs.total_added,
            "{economics}: saving {} at {be}",
            z.costs.total_saving
        );
    }
}

/// A fleet's gasoline van with a separate unit: its conventional cost carries the unit's
/// litres at the fleet's diesel price, as a single run's does.
#[test]
fn a_fleet_prices_a_gasoline_vans_unit_at_the_diesel_price() {
    let econ = load("gmc_savana_2500", "us_2025", &[]).economics;
    let fe = raps::fleet::FleetEconomics {
        fuel_price_per_l: [
            (raps::fleet::Fuel::Gasoline, econ.fuel_price_per_l),
            (raps::fleet::Fuel::Diesel, 1.4),
        ]
        .into_iter()
        .collect(),
        co2_kg_per_l: [
            (raps::fleet::Fuel::Gasoline, econ.co2_kg_per_l),
            (raps::fleet::Fuel::Diesel, 2.7),
        ]
        .into_iter()
        .collect(),
        electricity_price_per_kwh: econ.electricity_price_per_kwh,
        days_per_year: econ.days_per_year,
        years: econ.years,
        capital_budget_money: None,
        base: econ.clone(),
        base_name: "us_2025".into(),
    };
    let g = fe.for_fuel(raps::fleet::Fuel::Gasoline);
    assert_eq!(g.unit_fuel_price_per_l(), 1.4);
    assert_eq!(g.diesel_co2_kg_per_l, 2.7);
    assert_eq!(
        g.conventional_fuel_cost_per_day(10.0, 2.0),
        8.0 * econ.fuel_price_per_l + 2.0 * 1.4
    );
    let d = fe.for_fuel(raps::fleet::Fuel::Diesel);
    assert_eq!(d.fuel_price_per_l, 1.4);
    assert_eq!(d.unit_fuel_price_per_l(), 1.4);
    assert_eq!(
        d.conventional_co2_kg_per_day(10.0, 2.0),
        8.0 * 2.7 + 2.0 * 2.7
    );
}
