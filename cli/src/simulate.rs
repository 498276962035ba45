//! `raps simulate`: the conventional van and one RAPS design side by side, with both vans'
//! energy ledgers (docs/model.md §16).

use super::{ModelArgs, load_cycle, write_atomic};
use anyhow::Result;
use clap::Args;
use raps::sim::{self, Case, Evaluation, Ledger, trace};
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
    let cycle = load_cycle(&a.cycle, &a.model)?;
    let case = Case::new(params, cycle, a.model.service()?)?;
    let design = a
        .design
        .as_deref()
        .map(|s| super::design_arg("--design", s, &case))
        .transpose()?;
    let eval = design.map(|d| sim::evaluate(&case, &d));
    let ledger =
        design.map(|d| sim::raps::simulate_with_ledger(&case, &case.design_model(&d), &mut ()).1);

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
        crate::say!("wrote {} steps to {}", rows.len(), path.display());
    }

    if a.json {
        let out = sim::json::document(&case, design.as_ref());
        println!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        crate::say!(
            "the conventional van powers the service load by {} ([service_drive], docs/model.md §9)",
            case.params
                .vehicle
                .service_drive
                .describe(case.peak_service_w)
        );
        print!("{}", table(&case, eval.as_ref()));
        print!(
            "{}",
            ledger_table(&case.conventional.ledger, ledger.as_ref())
        );
    }
    Ok(())
}

/// The energy ledgers as a table in kWh/day, conventional van and RAPS van side by side.
fn ledger_table(conv: &Ledger, raps: Option<&Ledger>) -> String {
    type Term = (&'static str, fn(&Ledger) -> f64);
    let rows: [Term; 34] = [
        ("fuel chemical energy", |l| l.fuel_j),
        ("  indicated-efficiency loss", |l| l.indicated_loss_j),
        ("  engine restarts", |l| l.restart_fuel_j),
        ("  separate service unit", |l| l.service_unit_fuel_j),
        ("  friction and pumping (w*T_L)", |l| l.friction_j),
        ("  brake work (w*T_E, fuelled)", |l| l.brake_work_j),
        ("brake work goes to", |_| f64::NAN),
        ("  road: kinetic (net)", |l| l.kinetic_j),
        ("  road: aerodynamic drag", |l| l.aero_j),
        ("  road: rolling resistance", |l| l.rolling_j),
        ("  road: grade (net)", |l| l.grade_j),
        ("  driveline loss", |l| l.driveline_loss_j),
        ("  engine resistance (w*T_R)", |l| l.engine_resistance_j),
        ("  generator shaft, on the crank", |l| {
            l.generator_shaft_j - l.free_shaft_j
        }),
        ("  service drive (mechanical)", |l| l.service_drive_j),
        ("  + braking dissipated", |l| l.braking_dissipated_j),
        ("wheels: traction / braking back", |_| f64::NAN),
        ("  road work while driving", |l| l.wheel_traction_j),
        ("  braking energy at the wheels", |l| l.wheel_braking_j),
        ("generator shaft work", |l| l.generator_shaft_j),
        ("  of it free (wheel_only regen)", |l| l.free_shaft_j),
        ("  electrical output P_e", |l| l.generator_electric_j),
        ("  generator + belt/PTO losses", |l| {
            l.generator_loss_j + l.link_loss_j
        }),
        ("service load asked", |l| l.service_j),
        ("  not delivered (pack short)", |l| l.service_undelivered_j),
        ("  power-electronics loss", |l| l.power_electronics_loss_j),
        ("  separate service unit's loss", |l| l.service_unit_loss_j),
        ("battery in / out (terminals)", |_| f64::NAN),
        ("  charge", |l| l.battery_charge_j),
        ("  discharge", |l| l.battery_discharge_j),
        ("  resistive loss (R*I^2)", |l| l.battery_resistive_j),
        ("  coulombic loss", |l| l.coulombic_loss_j),
        ("  lost to SOC clamping", |l| l.soc_clamp_j),
        ("  store change (V_oc*dSOC*Q)", |l| l.battery_store_j),
    ];
    let cell = |l: Option<&Ledger>, f: fn(&Ledger) -> f64| match l {
        Some(l) if !f(l).is_nan() => format!("{:.3}", f(l) / 3.6e6),
        _ => String::new(),
    };
    let w0 = rows.iter().map(|r| r.0.len()).max().unwrap_or(0);
    let mut s = format!(
        "\nenergy ledger [kWh/day]\n{:<w0$}  {:>14}  {:>24}\n",
        "",
        "conventional",
        if raps.is_some() { "RAPS" } else { "" }
    );
    for (name, f) in rows {
        s += &format!(
            "{name:<w0$}  {:>14}  {:>24}\n",
            cell(Some(conv), f),
            cell(raps, f)
        );
    }
    s += &format!(
        "{:<w0$}  {:>14.1e}  {:>24}\n",
        "closure (max |residual|/fuel)",
        conv.closure(),
        raps.map(|l| format!("{:.1e}", l.closure()))
            .unwrap_or_default()
    );
    s
}

/// One line of the capital cost, and one optional cost term, for the table.
type CapitalLine = fn(&raps::econ::Capital) -> f64;
type CostTerm = fn(&raps::econ::Costs) -> f64;

// long: the command's table, row by row in the order it prints.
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
    if c.unit_fuel_l > 0.0 {
        row(
            "  of it the separate unit's [L/day]",
            format!("{:.3}", c.unit_fuel_l),
            None,
        );
    }
    row(
        "CO2 [kg/day]",
        format!("{:.2}", c.fuel_l * econ.co2_kg_per_l),
        r(&|e| format!("{:.2}", e.co2_kg_per_day)),
    );
    if e.is_some() {
        row(
            "CO2 grid (plug-in) [kg/day]",
            String::new(),
            r(&|e| format!("{:.2}", e.grid_co2_kg_per_day)),
        );
        row(
            "CO2 net saved [kg/day]",
            String::new(),
            r(&|e| format!("{:.2}", e.net_co2_saved_kg_per_day)),
        );
    }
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
            "battery life [years] / replacements",
            String::new(),
            r(&|e| format!("{:.2} / {}", e.battery_life_years, e.battery_replacements)),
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
            r(&|e| {
                if e.feasible {
                    "yes".into()
                } else {
                    format!("NO ({})", sim::flag::names(e.flags).replace('|', ", "))
                }
            }),
        );
        row(
            "design bounds (§12)",
            String::new(),
            r(&|e| sim::json::out_of_bounds(case, &e.design).unwrap_or_else(|| "inside".into())),
        );
    }
    let years = econ.years;
    let sym = econ.money().symbol();
    row(
        &format!("fuel cost, {years} y [{sym}]"),
        format!(
            "{:.0}",
            c.fuel_l * econ.fuel_price_per_l * econ.horizon_days()
        ),
        r(&|e| format!("{:.0}", e.costs.fuel)),
    );
    if e.is_some() {
        row(
            &format!("initial cost [{sym}]"),
            String::new(),
            r(&|e| format!("{:.1}", e.costs.initial)),
        );
        // The capital lines beyond the hardware, where the economics give them.
        let lines: [(&str, CapitalLine); 4] = [
            ("installation", |c| c.installation),
            ("reefer conversion", |c| c.reefer_conversion),
            ("start-stop hardware", |c| c.start_stop),
            ("charger", |c| c.charger),
        ];
        for (name, line) in lines {
            if e.iter().any(|e| line(&e.costs.capital) != 0.0) {
                row(
                    &format!("  of which {name} [{sym}]"),
                    String::new(),
                    r(&|e| format!("{:.1}", line(&e.costs.capital))),
                );
            }
        }
        let terms: [(&str, CostTerm); 4] = [
            ("restart wear", |c| c.restart_wear),
            ("payload value", |c| c.payload),
            ("degradation α (eq. 6-1)", |c| c.degradation),
            ("carbon (RAPS van)", |c| c.carbon),
        ];
        for (name, term) in terms {
            if e.iter().any(|e| term(&e.costs) != 0.0) {
                row(
                    &format!("{name}, {years} y [{sym}]"),
                    String::new(),
                    r(&|e| format!("{:.1}", term(&e.costs))),
                );
            }
        }
        row(
            &format!("plug-in cost, {years} y [{sym}]"),
            String::new(),
            r(&|e| format!("{:.1}", e.costs.plug_in)),
        );
        if econ.battery_replacement {
            row(
                &format!("battery replacements, {years} y [{sym}]"),
                String::new(),
                r(&|e| format!("{:.1}", e.costs.replacement)),
            );
        }
        row(
            &format!("fuel saving [{sym}]"),
            String::new(),
            r(&|e| format!("{:.0}", e.costs.fuel_saving)),
        );
        row(
            &format!("total saving [{sym}]"),
            String::new(),
            r(&|e| format!("{:.1}", e.costs.total_saving)),
        );
        row(
            &format!("NPV at {} % real [{sym}]", 100.0 * econ.discount_rate),
            String::new(),
            r(&|e| format!("{:.1}", e.costs.npv)),
        );
        row(
            "IRR [%/year]",
            String::new(),
            r(&|e| {
                let irr = e.costs.irr(econ);
                if irr.is_finite() {
                    format!("{:.1}", 100.0 * irr)
                } else {
                    "none".into()
                }
            }),
        );
        row(
            "discounted payback [years]",
            String::new(),
            r(&|e| format!("{:.3}", e.costs.discounted_payback_years)),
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
            &format!("objective J [{sym}]"),
            String::new(),
            r(&|e| {
                if e.feasible {
                    format!("{:.1}", e.costs.objective)
                } else {
                    "— (infeasible)".into()
                }
            }),
        );
    }
    let mut s = format!(
        "cycle {} ({:.0} s, {:.1} km), service load {}, prices in {}\n",
        case.cycle.name,
        case.cycle.duration_s(),
        case.cycle.distance_km(),
        case.service.name,
        econ.money()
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
