//! The fleet report's tables: the per-vehicle designs ([`vehicles_table`]), the fleet at a
//! glance ([`totals_table`]), the retrofit order ([`plan_table`]) and the standard design on
//! each vehicle ([`standard_table`]).

use super::verdict::{by_npv, count, entry_name, thousands};
use crate::fleet::Fuel;
use crate::fleet::analysis::FleetStudy;
use crate::fleet::analysis::vehicle::DesignSummary;
use crate::report::doc::Table;
use crate::report::format::{amount, in_currency, per_l, years};

/// `2 × EV12_8DA_A` and `0.70–0.76`.
fn pack(d: &DesignSummary) -> (String, String) {
    (
        format!("{} × {}", d.design.banks, d.bank),
        format!("{:.2}–{:.2}", d.design.soc_low, d.design.soc_high),
    )
}

fn pct(x: f64) -> String {
    format!("{:.0} %", 100.0 * x)
}

/// Under `--objective npv`, the headers of what was ranked say NPV (the figures are NPVs).
fn npv_headers(s: &FleetStudy, t: &mut Table) {
    if by_npv(s) {
        for h in &mut t.header {
            *h = h
                .replace("saving $ (horizon)", "NPV $")
                .replace("saving per $", "NPV per $")
                .replace("running saving $", "running NPV $")
                .replace("own optimum saves $", "own optimum's NPV $");
        }
    }
}

/// One row per vehicle entry: its days and its optimum.
pub fn vehicles_table(s: &FleetStudy) -> Table {
    let m = s.currency;
    let mut t = Table::new(
        &[
            "vehicle",
            "days",
            "idle",
            "km/day",
            "best design",
            "SOC",
            "generator",
            "capex $",
            "net saving $/yr",
            "saving $ (horizon)",
            "payback yr",
            "break-even $/L",
        ],
        true,
    );
    t.text_columns = vec![4, 6];
    for r in &s.vehicles {
        let n = r.survey.days.max(1) as f64;
        let mut row = vec![
            entry_name(r),
            r.survey.days.to_string(),
            pct(r.survey.idle_share()),
            format!("{:.0}", r.survey.distance_km / n),
        ];
        match r.optimum() {
            Some(b) => {
                let (p, soc) = pack(b);
                let mark = if r.worth_equipping() {
                    ""
                } else {
                    " (not worth it)"
                };
                row.extend([
                    format!("{p}{mark}"),
                    soc,
                    b.generator.clone(),
                    amount(b.capex_money, m),
                    amount(b.net_saving_money_per_year, m),
                    amount(b.value_money(), m),
                    years(b.payback_years),
                    b.break_even_money_per_l.map_or("—".into(), |p| per_l(p, m)),
                ]);
            }
            None => row
                .extend(["no feasible design", "", "", "—", "—", "—", "—", "—"].map(String::from)),
        }
        t.rows.push(row);
    }
    npv_headers(s, &mut t);
    t.header = t.header.iter().map(|h| in_currency(h, m)).collect();
    t
}

/// Fuel per year by fuel, `12,345 (gasoline) + 6,789 (diesel)`.
fn by_fuel(m: &std::collections::BTreeMap<Fuel, f64>, present: &[Fuel]) -> String {
    present
        .iter()
        .map(|f| {
            let x = m.get(f).copied().unwrap_or(0.0);
            if present.len() == 1 {
                thousands(x)
            } else {
                format!("{} {}", thousands(x), f.as_str())
            }
        })
        .collect::<Vec<_>>()
        .join(" + ")
}

/// The conventional fleet and each retrofit.
pub fn totals_table(s: &FleetStudy) -> Table {
    let m = s.currency;
    let t = &s.totals;
    let fuels: Vec<Fuel> = Fuel::ALL
        .iter()
        .copied()
        .filter(|f| {
            t.conventional_fuel_l_per_year
                .get(f)
                .is_some_and(|l| *l > 0.0)
        })
        .collect();
    let mut tab = Table::new(
        &[
            "fleet",
            "vehicles equipped",
            "capex $",
            "fuel L/yr",
            "fuel saved L/yr",
            "CO₂ saved t/yr",
            "net saving $/yr",
            "saving $ (horizon)",
            "payback yr",
        ],
        true,
    );
    tab.rows.push(vec![
        "conventional".into(),
        "0".into(),
        "—".into(),
        by_fuel(&t.conventional_fuel_l_per_year, &fuels),
        "—".into(),
        "—".into(),
        "—".into(),
        "—".into(),
        "—".into(),
    ]);
    for sc in &t.scenarios {
        let co2: f64 = sc.co2_saved_t_per_year.values().sum();
        tab.rows.push(vec![
            sc.name.clone(),
            format!("{} of {}", count(sc.vehicles), count(t.vehicles)),
            amount(sc.capex_money, m),
            by_fuel(&sc.fuel_l_per_year, &fuels),
            by_fuel(&sc.fuel_saved_l_per_year, &fuels),
            format!("{co2:.1}"),
            amount(sc.net_saving_money_per_year, m),
            amount(sc.npv_money.unwrap_or(sc.saving_money), m),
            years(sc.payback_years),
        ]);
    }
    npv_headers(s, &mut tab);
    tab.header = tab.header.iter().map(|h| in_currency(h, m)).collect();
    tab
}

/// The plan within the budget, in retrofit order, with running totals.
pub fn plan_table(s: &FleetStudy) -> Table {
    let m = s.currency;
    let mut t = Table::new(
        &[
            "order",
            "vehicle",
            "vehicles",
            "design",
            "SOC",
            "generator",
            "capex $",
            "saving $ (horizon)",
            "saving per $",
            "running capex $",
            "running saving $",
        ],
        true,
    );
    t.text_columns = vec![1, 3, 5];
    let (mut capex, mut saving) = (0.0, 0.0);
    for (k, p) in s.plan.picks.iter().enumerate() {
        capex += p.capex_money;
        saving += p.value_money();
        let (d, soc) = pack(&p.design);
        t.rows.push(vec![
            (k + 1).to_string(),
            p.id.clone(),
            count(p.units),
            d,
            soc,
            p.design.generator.clone(),
            amount(p.capex_money, m),
            amount(p.value_money(), m),
            format!("{:.2}", p.value_money() / p.capex_money.max(1e-9)),
            amount(capex, m),
            amount(saving, m),
        ]);
    }
    npv_headers(s, &mut t);
    t.header = t.header.iter().map(|h| in_currency(h, m)).collect();
    t
}

/// The standard design on each vehicle.
pub fn standard_table(s: &FleetStudy) -> Option<Table> {
    let m = s.currency;
    let st = s.standard.as_ref()?;
    let mut t = Table::new(
        &[
            "vehicle",
            "gets it",
            "generator",
            "feasible days",
            "capex $",
            "saving $ (horizon)",
            "payback yr",
            "own optimum saves $",
        ],
        true,
    );
    t.text_columns = vec![1, 2];
    for (r, v) in s.vehicles.iter().zip(&st.vehicles) {
        let own = r
            .optimum()
            .filter(|_| r.worth_equipping())
            .map_or("—".into(), |b| amount(b.value_money(), m));
        let row = match &v.design {
            None => vec![
                entry_name(r),
                "no: too few banks for its service load".into(),
                "—".into(),
                "—".into(),
                "—".into(),
                "—".into(),
                "—".into(),
                own,
            ],
            Some(d) => vec![
                entry_name(r),
                if v.equipped {
                    "yes".into()
                } else if !d.feasible {
                    "no: infeasible".into()
                } else {
                    "no: does not pay".into()
                },
                d.generator.clone(),
                pct(d.feasible_share),
                amount(d.capex_money, m),
                amount(d.value_money(), m),
                years(d.payback_years),
                own,
            ],
        };
        t.rows.push(row);
    }
    npv_headers(s, &mut t);
    t.header = t.header.iter().map(|h| in_currency(h, m)).collect();
    Some(t)
}
