//! `raps simulate`: the conventional van and one RAPS design side by side.

use super::{ModelArgs, load_cycle, write_atomic};
use crate::design::Design;
use crate::sim::{self, Case, Evaluation, trace};
use anyhow::Result;
use clap::Args;
use serde_json::json;
use std::path::PathBuf;

#[derive(Debug, Args)]
pub struct SimulateArgs {
    /// Drive cycle: shipped name (udds, ftp75, hwfet, nycc, us06, industry_partner, general)
    /// or a path to a CSV trace or TOML composite.
    #[arg(long, default_value = "industry_partner", value_name = "NAME|FILE")]
    pub cycle: String,
    /// RAPS design `BANK:n:SOC_low:SOC_high`, e.g. `EV12_8DA_A:2:0.70:0.75`.
    #[arg(long, value_name = "BANK:N:LOW:HIGH")]
    pub design: Option<String>,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Write the per-second trace (of the design, or of the conventional van) to this CSV.
    #[arg(long, value_name = "FILE.csv")]
    pub trace: Option<PathBuf>,
    #[command(flatten)]
    pub model: ModelArgs,
}

pub fn run(a: &SimulateArgs) -> Result<()> {
    let params = a.model.params()?;
    let cycle = load_cycle(&a.cycle)?;
    let case = Case::new(params, cycle, a.model.service()?)?;
    let design = a
        .design
        .as_deref()
        .map(|s| Design::parse(s, &case.params.banks))
        .transpose()?;
    let eval = design.map(|d| sim::evaluate(&case, &d));

    if let Some(path) = &a.trace {
        let mut rows = Vec::with_capacity(case.len());
        match &design {
            Some(d) => {
                sim::raps::simulate(&case, &case.design_model(d), &mut rows);
            }
            None => {
                sim::conventional::simulate(&case, &mut rows);
            }
        }
        let mut buf = Vec::new();
        trace::write_csv(&mut buf, &rows)?;
        write_atomic(path, &buf)?;
        eprintln!("wrote {} steps to {}", rows.len(), path.display());
    }

    if a.json {
        let out = json!({
            "cycle": {
                "name": case.cycle.name,
                "source": case.cycle.source,
                "duration_s": case.cycle.duration_s(),
                "distance_km": case.cycle.distance_km(),
            },
            "service_load": case.service.name,
            "conventional": {
                "fuel_l_per_day": case.conventional.fuel_l,
                "co2_kg_per_day": case.conventional.fuel_l * case.params.economics.co2_kg_per_l,
                "engine_on_s": case.conventional.engine_on_s,
                "idle_s": case.conventional.idle_s,
                "overload_steps": case.conventional.overload_steps,
                "service_kwh": case.conventional.service_j / 3.6e6,
                "fuel_cost_horizon": case.conventional.fuel_l * case.params.economics.fuel_price_per_l * case.params.economics.horizon_days(),
            },
            "raps": eval.map(|e| evaluation_json(&case, &e)),
        });
        println!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        print!("{}", table(&case, eval.as_ref()));
    }
    Ok(())
}

/// One evaluation as JSON, with the design named.
pub fn evaluation_json(case: &Case, e: &Evaluation) -> serde_json::Value {
    let mut v = serde_json::to_value(e).unwrap_or_default();
    v["design_label"] = json!(e.design.label(&case.params.banks));
    v["bank_name"] = json!(case.params.banks.bank[e.design.bank].name);
    v
}

fn table(case: &Case, e: Option<&Evaluation>) -> String {
    let c = &case.conventional;
    let econ = &case.params.economics;
    let mut rows: Vec<(String, String, String)> = Vec::new();
    let mut row = |name: &str, conv: String, raps: Option<String>| {
        rows.push((name.to_string(), conv, raps.unwrap_or_default()));
    };
    let r = |f: &dyn Fn(&Evaluation) -> String| e.map(f);
    row(
        "fuel [L/day]",
        format!("{:.3}", c.fuel_l),
        r(&|e| format!("{:.3}", e.fuel_l_per_day)),
    );
    row(
        "CO2 [kg/day]",
        format!("{:.2}", c.fuel_l * econ.co2_kg_per_l),
        r(&|e| format!("{:.2}", e.co2_kg_per_day)),
    );
    row(
        "engine on [s]",
        format!("{:.0}", c.engine_on_s),
        r(&|e| format!("{:.0}", e.day.engine_on_s)),
    );
    row(
        "idle avoided [s]",
        "0".into(),
        r(&|e| format!("{:.0}", e.day.idle_avoided_s)),
    );
    row(
        "service load [kWh]",
        format!("{:.3}", c.service_j / 3.6e6),
        r(&|e| format!("{:.3}", e.service_kwh)),
    );
    row(
        "overload steps",
        format!("{}", c.overload_steps),
        r(&|e| format!("{}", e.day.overload_steps)),
    );
    if e.is_some() {
        row(
            "SOC final / min",
            String::new(),
            r(&|e| format!("{:.4} / {:.4}", e.day.soc_final, e.day.soc_min)),
        );
        row(
            "regen [kWh]",
            String::new(),
            r(&|e| format!("{:.3}", e.regen_kwh)),
        );
        row(
            "engine charge [kWh]",
            String::new(),
            r(&|e| format!("{:.3}", e.engine_charge_kwh)),
        );
        row(
            "plug-in [kWh/day]",
            String::new(),
            r(&|e| format!("{:.3}", e.plug_in_kwh)),
        );
        row(
            "full cycles [1/day]",
            String::new(),
            r(&|e| format!("{:.3}", e.full_cycles_per_day)),
        );
        row(
            "flags (root/current/floor/overload)",
            String::new(),
            r(&|e| {
                format!(
                    "{}/{}/{}/{}",
                    e.day.no_root_steps,
                    e.day.over_current_steps,
                    (e.flags & sim::flag::SOC_FLOOR != 0) as u8,
                    (e.flags & sim::flag::OVERLOAD != 0) as u8
                )
            }),
        );
        row(
            "feasible",
            String::new(),
            r(&|e| (if e.feasible { "yes" } else { "NO" }).into()),
        );
    }
    let years = econ.years;
    row(
        &format!("fuel cost, {years} y [$]"),
        format!(
            "{:.0}",
            c.fuel_l * econ.fuel_price_per_l * econ.horizon_days()
        ),
        r(&|e| format!("{:.0}", e.costs.fuel)),
    );
    if e.is_some() {
        row(
            "initial cost [$]",
            String::new(),
            r(&|e| format!("{:.1}", e.costs.initial)),
        );
        row(
            &format!("plug-in cost, {years} y [$]"),
            String::new(),
            r(&|e| format!("{:.1}", e.costs.plug_in)),
        );
        row(
            "fuel saving [$]",
            String::new(),
            r(&|e| format!("{:.0}", e.costs.fuel_saving)),
        );
        row(
            "total saving [$]",
            String::new(),
            r(&|e| format!("{:.1}", e.costs.total_saving)),
        );
        row(
            "payback [years]",
            String::new(),
            r(&|e| format!("{:.3}", e.costs.payback_years)),
        );
        row(
            "net payback [years]",
            String::new(),
            r(&|e| format!("{:.3}", e.costs.net_payback_years)),
        );
        row(
            "objective J [$]",
            String::new(),
            r(&|e| format!("{:.1}", e.costs.objective)),
        );
    }
    let mut s = format!(
        "cycle {} ({:.0} s, {:.1} km), service load {}\n",
        case.cycle.name,
        case.cycle.duration_s(),
        case.cycle.distance_km(),
        case.service.name
    );
    let title = e
        .map(|e| e.design.label(&case.params.banks))
        .unwrap_or_default();
    let w0 = rows
        .iter()
        .map(|r| r.0.chars().count())
        .max()
        .unwrap_or(0)
        .max(10);
    s += &format!(
        "{:<w0$}  {:>14}  {:>24}\n",
        "",
        "conventional",
        if e.is_some() { title.as_str() } else { "" }
    );
    for (n, a, b) in rows {
        s += &format!("{n:<w0$}  {a:>14}  {b:>24}\n");
    }
    s
}
