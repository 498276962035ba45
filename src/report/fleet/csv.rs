//! The fleet report's CSV files (columns in `docs/fleet.md`): `vehicles.csv` (each entry's
//! days and optimum), `options.csv` (each entry's capex–saving options, the knapsack's
//! input), `plan.csv` (the retrofit order within the budget), `frontier.csv` (the
//! saving-vs-capex curve), `standard.csv` (the standard design on each entry) and
//! `totals.csv` (the fleet per scenario). Under `--objective npv` the files that carry what
//! the plan maximised name it: `plan.csv` and `totals.csv` add NPV columns at the end and
//! `frontier.csv`'s curve is `npv_money` (J's files are as they always were). Field names
//! carry their units; numbers are written
//! in shortest round-trip form with `inf`, `-inf` and `nan` for non-finite values and an
//! empty field for "none" (the sweep CSV's convention, [`crate::sweep::csv::number`]).

use crate::fleet::Fuel;
use crate::fleet::analysis::FleetStudy;
use crate::fleet::analysis::vehicle::DesignSummary;
use crate::sweep::csv::{flag_names, number, writer};

/// The columns every design carries.
pub const DESIGN_COLUMNS: &[&str] = &[
    "design_index",
    "bank",
    "banks",
    "soc_low",
    "soc_high",
    "generator",
    "feasible",
    "feasible_share",
    "flags",
    "flag_names",
    "capex_money",
    "cost_money",
    "saving_money",
    "fuel_l_per_day",
    "plug_in_kwh_per_day",
    "fuel_saved_l_per_year",
    "net_saving_money_per_year",
    "payback_years",
    "break_even_fuel_money_per_l",
    "npv_money",
];

fn design_fields(d: Option<&DesignSummary>) -> Vec<String> {
    let Some(d) = d else {
        return vec![String::new(); DESIGN_COLUMNS.len()];
    };
    vec![
        if d.index == u64::MAX {
            String::new()
        } else {
            d.index.to_string()
        },
        d.bank.clone(),
        d.design.banks.to_string(),
        number(d.design.soc_low),
        number(d.design.soc_high),
        d.generator.clone(),
        (d.feasible as u8).to_string(),
        number(d.feasible_share),
        d.flags.to_string(),
        flag_names(d.flags),
        number(d.capex_money),
        number(d.cost_money),
        number(d.saving_money),
        number(d.fuel_l_per_day),
        number(d.plug_in_kwh_per_day),
        number(d.fuel_saved_l_per_year),
        number(d.net_saving_money_per_year),
        number(d.payback_years),
        d.break_even_money_per_l.map(number).unwrap_or_default(),
        number(d.npv_money),
    ]
}

fn table(header: Vec<String>, rows: Vec<Vec<String>>) -> String {
    let mut w = writer(Vec::new());
    w.write_record(&header).expect("writing to memory");
    for r in rows {
        w.write_record(&r).expect("writing to memory");
    }
    String::from_utf8(w.into_inner().expect("writing to memory")).expect("UTF-8 fields")
}

fn with_design(first: &[&str]) -> Vec<String> {
    first
        .iter()
        .chain(DESIGN_COLUMNS)
        .map(|s| s.to_string())
        .collect()
}

/// `vehicles.csv`.
pub fn vehicles_csv(s: &FleetStudy) -> String {
    let header = with_design(&[
        "vehicle_id",
        "vehicles",
        "source",
        "fuel",
        "days",
        "duration_s_per_day",
        "idle_share",
        "km_per_day",
        "parked_s_per_day",
        "cargo_kg_per_day",
        "measured_service_days",
        "conventional_fuel_l_per_day",
        "conventional_cost_money",
        "designs_per_generator",
        "generators",
        "worth_equipping",
        "refined",
    ]);
    let rows = s
        .vehicles
        .iter()
        .map(|r| {
            let v = &r.survey;
            let n = v.days.max(1) as f64;
            let refined = r
                .refined
                .as_ref()
                .zip(r.best.as_ref())
                .is_some_and(|(f, b)| r.optimum() != Some(b) && r.optimum() == Some(f.best()));
            let mut row = vec![
                r.id.clone(),
                number(r.weight),
                r.source.clone(),
                r.fuel.clone(),
                v.days.to_string(),
                number(v.duration_s / n),
                number(v.idle_share()),
                number(v.distance_km / n),
                number(v.parked_s / n),
                number(v.cargo_kg / n),
                v.measured_days.to_string(),
                number(v.conventional_fuel_l_per_day()),
                number(v.conventional_cost_money()),
                r.designs.to_string(),
                r.generators.join("|"),
                (r.worth_equipping() as u8).to_string(),
                (refined as u8).to_string(),
            ];
            row.extend(design_fields(r.optimum()));
            row
        })
        .collect();
    table(header, rows)
}

/// `options.csv`.
pub fn options_csv(s: &FleetStudy) -> String {
    let header = with_design(&["vehicle_id", "option"]);
    let mut rows = Vec::new();
    for r in &s.vehicles {
        for (k, o) in r.options.iter().enumerate() {
            let mut row = vec![r.id.clone(), k.to_string()];
            row.extend(design_fields(Some(o)));
            rows.push(row);
        }
    }
    table(header, rows)
}

/// `plan.csv`.
pub fn plan_csv(s: &FleetStudy) -> String {
    let npv = s.plan.npv_money.is_some();
    let mut header = with_design(&[
        "order",
        "vehicle_id",
        "vehicles",
        "plan_capex_money",
        "plan_saving_money",
        "running_capex_money",
        "running_saving_money",
    ]);
    if npv {
        header.extend(["plan_npv_money", "running_npv_money"].map(String::from));
    }
    let (mut c, mut v, mut n) = (0.0, 0.0, 0.0);
    let rows = s
        .plan
        .picks
        .iter()
        .enumerate()
        .map(|(k, p)| {
            c += p.capex_money;
            v += p.saving_money;
            let mut row = vec![
                (k + 1).to_string(),
                p.id.clone(),
                number(p.units),
                number(p.capex_money),
                number(p.saving_money),
                number(c),
                number(v),
            ];
            row.extend(design_fields(Some(&p.design)));
            if let Some(x) = p.npv_money {
                n += x;
                row.extend([number(x), number(n)]);
            }
            row
        })
        .collect();
    table(header, rows)
}

/// `frontier.csv`.
pub fn frontier_csv(s: &FleetStudy) -> String {
    let value = if s.plan.npv_money.is_some() {
        "npv_money"
    } else {
        "saving_money"
    };
    let header = ["budget_money", "capex_money", value, "vehicles"]
        .map(String::from)
        .to_vec();
    let rows = s
        .plan
        .frontier
        .iter()
        .map(|p| {
            vec![
                number(p.budget_money),
                number(p.capex_money),
                number(p.value_money()),
                number(p.vehicles),
            ]
        })
        .collect();
    table(header, rows)
}

/// `standard.csv`.
pub fn standard_csv(s: &FleetStudy) -> String {
    let header = with_design(&["vehicle_id", "vehicles", "available", "equipped"]);
    let rows = match &s.standard {
        None => Vec::new(),
        Some(st) => s
            .vehicles
            .iter()
            .zip(&st.vehicles)
            .map(|(r, v)| {
                let mut row = vec![
                    r.id.clone(),
                    number(r.weight),
                    (v.available as u8).to_string(),
                    (v.equipped as u8).to_string(),
                ];
                row.extend(design_fields(v.design.as_ref()));
                row
            })
            .collect(),
    };
    table(header, rows)
}

/// `totals.csv`.
pub fn totals_csv(s: &FleetStudy) -> String {
    let t = &s.totals;
    let mut header: Vec<String> = vec!["scenario".into(), "vehicles".into(), "capex_money".into()];
    for f in Fuel::ALL {
        header.push(format!("{}_l_per_year", f.as_str()));
        header.push(format!("{}_saved_l_per_year", f.as_str()));
        header.push(format!("{}_co2_saved_t_per_year", f.as_str()));
    }
    header.extend(["net_saving_money_per_year", "saving_money", "payback_years"].map(String::from));
    let npv = t.scenarios.iter().any(|sc| sc.npv_money.is_some());
    if npv {
        header.push("npv_money".into());
    }
    let get =
        |m: &std::collections::BTreeMap<Fuel, f64>, f: Fuel| m.get(&f).copied().unwrap_or(0.0);
    let mut rows = Vec::new();
    let mut conv = vec!["conventional".into(), "0".into(), "0".into()];
    for f in Fuel::ALL {
        conv.push(number(get(&t.conventional_fuel_l_per_year, f)));
        conv.push("0".into());
        conv.push("0".into());
    }
    conv.extend(["0", "0", "inf"].map(String::from));
    if npv {
        conv.push("0".into());
    }
    rows.push(conv);
    for sc in &t.scenarios {
        let mut row = vec![sc.name.clone(), number(sc.vehicles), number(sc.capex_money)];
        for f in Fuel::ALL {
            row.push(number(get(&sc.fuel_l_per_year, f)));
            row.push(number(get(&sc.fuel_saved_l_per_year, f)));
            row.push(number(get(&sc.co2_saved_t_per_year, f)));
        }
        row.push(number(sc.net_saving_money_per_year));
        row.push(number(sc.saving_money));
        row.push(number(sc.payback_years));
        if let Some(x) = sc.npv_money {
            row.push(number(x));
        }
        rows.push(row);
    }
    table(header, rows)
}
