//! The fleet report (`raps fleet run`): `report.md` with `figures/*.svg`, a self-contained
//! `report.html`, `params.json` and the CSVs of [`csv`], written to a folder atomically
//! ([`write()`]) that carries the `.raps-report` marker of kind [`MARKER_KIND`].
//!
//! [`blocks`] lays it out: the verdict first ([`verdict`]), the fleet at a glance, the
//! per-vehicle table, the retrofit order under the budget with its curve, the fleet-standard
//! design with its landscape, which shutdown delay to set (when searched, [`delays`]),
//! paybacks and idle share, and the method (what was modelled how) with the parameters.

pub mod csv;
pub mod delays;
pub mod figures;
pub mod tables;
pub mod verdict;

use super::ReportError;
use super::doc::Block;
use super::folder::{self, Contents, FolderKind};
use super::format::{self, amount, per_kwh, per_l};
use crate::econ::Money;
use crate::fleet::analysis::FleetStudy;
use crate::fsio::FsError;
use std::path::Path;

type Result<T, E = ReportError> = std::result::Result<T, E>;

/// Marker kind of a fleet report folder ([`crate::fsio::marker`]).
pub const MARKER_KIND: &str = "fleet-study";

/// Writes one CSV of the report.
type CsvWriter = fn(&FleetStudy) -> String;

/// Every CSV of the report, with its writer.
const CSVS: [(&str, CsvWriter); 6] = [
    ("vehicles.csv", csv::vehicles_csv),
    ("options.csv", csv::options_csv),
    ("plan.csv", csv::plan_csv),
    ("frontier.csv", csv::frontier_csv),
    ("standard.csv", csv::standard_csv),
    ("totals.csv", csv::totals_csv),
];

fn method(s: &FleetStudy) -> Vec<String> {
    let mut items = method_j(s);
    if verdict::by_npv(s) {
        // What J ranks (the lowest mean J, the saving), the NPV ranks under `--objective npv`.
        for item in &mut items {
            *item = item
                .replace(
                    "among those the lowest mean J wins",
                    "among those the highest mean NPV wins",
                )
                .replace("capex–saving frontier", "capex–NPV frontier")
                .replace("each level of saving", "each level of NPV")
                .replace("by saving per unit of capex", "by NPV per unit of capex")
                .replace(
                    "fitted only where it is feasible and saves money",
                    "fitted only where it is feasible and its NPV is positive",
                )
                .replace("the saving given up", "the NPV given up");
        }
    }
    items
}

/// The method's items as under J (the default).
fn method_j(s: &FleetStudy) -> Vec<String> {
    let m = s.currency;
    let c = &s.config;
    let g = &c.grid;
    vec![
        format!(
            "**Designs.** One grid for the fleet: every bank{} × bank count (from the fewest that carry a vehicle's peak service load up to {}) × SOC_low × SOC_high on {} steps with SOC_high ≥ SOC_low + 0.05: {} designs; each vehicle evaluates those within its bounds with every generator option it offers (the generator is a design variable: its price is in the capex, its mass in the vehicle).",
            if g.banks.is_empty() { "".to_string() } else { format!(" of {}", g.banks.join(", ")) },
            match g.banks_max {
                Some(n) => format!("{n}"),
                None => format!("what {} of batteries buys", amount(g.battery_budget_money, m)),
            },
            g.soc_step,
            s.grid_designs
        ),
        baseline(s),
        "**Parked stretches.** Where a log shows the engine off (an ignition or RPM channel), or has a gap that the cleaning's parked rule judges parked (docs/fleet.md, \"Parked or idling\"), the van is parked with the ignition off: those seconds are cut from the day before it is simulated, so neither the conventional van nor the RAPS van idles there, the reefer draws nothing and the battery rests; they cost and save nothing (docs/model.md, Fleet days).".into(),
        format!(
            "**Averages and weights.** A day's J is the horizon cost as if every working day were that day; a vehicle's J is the mean over its logged days (each day weighs 1/days logged, i.e. {} working days per year / days logged on its yearly cost); fleet totals weigh each entry by the vehicles it stands for.",
            s.days_per_year
        ),
        format!(
            "**Feasibility.** A design counts for a vehicle when it is feasible (no pack over-current or failed root, SOC above the floor, no more engine overload than the conventional van) on at least {:.0} % of the vehicle's days; among those the lowest mean J wins.",
            100.0 * c.feasible_share
        ),
        "**Standard design.** One pack and controller setting (bank, count, SOC_low, SOC_high) for every vehicle that gets a RAPS; the generator stays each vehicle's best option for it; fitted only where it is feasible and saves money. Its cost is the saving given up against each vehicle's own optimum (also fitted only where it pays).".into(),
        format!(
            "**Budget plan.** A multiple-choice knapsack over each vehicle's capex–saving frontier (up to {} options each, the cheapest design for each level of saving), solved exactly by dynamic programming over capex in {} steps (capex rounded up, so the plan never exceeds the budget); pools of identical vehicles can be equipped in part (one group per vehicle up to 32, then groups of 1, 2, 4, …); the retrofit order lists the plan by saving per unit of capex.",
            c.options, amount(s.plan.resolution_money, m)
        ),
        "**Break-even fuel price.** The fuel price at which the optimum's saving over the horizon is zero: investment and plug-in electricity over the fuel saved over the horizon (the case study's formula, on the means over the days).".into(),
        if c.refined {
            "**Refinement.** Each optimum was refined by GA and SA over all its days (bank, count, thresholds and generator as genes, one evaluator call per round); the better of grid, GA and SA is the optimum.".into()
        } else {
            "**Refinement.** Not run (`--refine` refines each optimum by GA and SA).".into()
        },
    ]
}

/// The baseline the savings are measured against: how each vehicle's conventional van
/// powers its service load (docs/model.md §9), with the vehicles of each.
fn baseline(s: &FleetStudy) -> String {
    let mut kinds: Vec<(String, Vec<String>)> = Vec::new();
    for v in &s.vehicles {
        match kinds.iter_mut().find(|(k, _)| *k == v.service_drive) {
            Some((_, ids)) => ids.push(v.id.clone()),
            None => kinds.push((v.service_drive.clone(), vec![v.id.clone()])),
        }
    }
    let parts: Vec<String> = kinds
        .iter()
        .map(|(k, ids)| match ids.len() {
            1..=6 => format!("{k} ({})", ids.join(", ")),
            n => format!("{k} ({n} vehicle entries)"),
        })
        .collect();
    format!(
        "**Baseline.** Each saving is against the same vehicle without a RAPS, powering its service \
load as its preset's `[service_drive]` says (the RAPS van powers it from the pack): {}.",
        parts.join("; ")
    )
}

/// Builds the report's blocks.
pub fn blocks(s: &FleetStudy, generated: &str) -> Result<Vec<Block>> {
    let m = s.currency;
    let mut b = vec![
        Block::Heading(1, format!("RAPS fleet study: {}", s.name)),
        Block::Note(generated.to_string()),
        Block::Heading(2, "Verdict".into()),
        verdict::verdict(s),
        Block::Paragraph(format!(
            "The fleet: {} vehicle entries standing for {} vehicles{}, {} logged or simulated days. Prices ({}, economics `{}`): {}, electricity {}; horizon {} years of {} working days. Savings are over the horizon after paying for the RAPS (the conventional van's cost − J); net savings per year are the fuel saved less the plug-in electricity.",
            s.vehicles.len(),
            verdict::count(s.totals.vehicles),
            verdict::weighting(s),
            s.survey.days,
            s.currency,
            s.economics,
            s.fuel_prices
                .iter()
                .map(|(f, p)| format!("{f} {}", per_l(*p, m)))
                .collect::<Vec<_>>()
                .join(", "),
            per_kwh(s.electricity_money_per_kwh, m),
            verdict::trim(s.horizon_years),
            verdict::trim(s.days_per_year)
        )),
    ];
    if verdict::by_npv(s) {
        b.push(Block::Paragraph(format!(
            "**Objective: {}** (`--objective {}`), not the thesis' J: each vehicle's optimum, the standard pack, the capex–NPV frontiers and the budget plan maximise the {}; the tables show the NPV where they show what was ranked, and savings elsewhere stay undiscounted (the conventional van's cost − J).",
            s.config.objective.describe(),
            s.config.objective.name(),
            verdict::npv_at(s)
        )));
    }
    b.extend([
        Block::Heading(2, "The fleet at a glance".into()),
        Block::Table(tables::totals_table(s)),
        Block::Heading(2, "Each vehicle's best design".into()),
        Block::Paragraph(format!(
            "Idle: the share of the (ignition-on) day standing still, where the conventional van idles. Best design: the {} feasible on the stated share of days; capex = batteries with tax, accessories and generator, and the economics' capital lines; payback = capex / net saving per year.{}",
            if verdict::by_npv(s) {
                "highest mean NPV"
            } else {
                "lowest mean J"
            },
            crate::report::format::capital_lines(&s.capital_lines_money, s.currency)
        )),
        Block::Table(tables::vehicles_table(s)),
        Block::Heading(2, "Retrofit order under the budget".into()),
    ]);
    if s.plan.picks.is_empty() {
        // Nothing to list and a flat curve: say why instead (the binding constraint).
        let horizon = format!("{} years", verdict::trim(s.horizon_years));
        b.push(Block::Paragraph(format!(
            "Nothing is equipped, so there is no retrofit order and no budget curve. {}",
            verdict::nothing_equipped(s, &horizon).replace("**", "")
        )));
    } else {
        push_plan(&mut b, s, m)?;
    }
    b.push(Block::Heading(2, "The fleet-standard design".into()));
    match &s.standard {
        Some(st) if verdict::by_npv(s) => {
            b.push(Block::Paragraph(format!(
                "One pack for every vehicle that gets a RAPS: **{}**, with each vehicle's best generator for it, fitted where it is feasible and its NPV is positive. Its fleet {} is {} against {} with each vehicle's own optimum: standardising costs {} of NPV ({:.1} % of it).",
                st.words(),
                verdict::npv_at(s),
                amount(st.value_money(), m),
                amount(st.optimum_value_money(), m),
                amount(st.cost_money(), m),
                100.0 * st.cost_share_of_saving()
            )));
            push_standard(&mut b, s)?;
        }
        Some(st) => {
            b.push(Block::Paragraph(format!(
                "One pack for every vehicle that gets a RAPS: **{}**, with each vehicle's best generator for it, fitted where it is feasible and pays. It saves {} over the horizon against {} with each vehicle's own optimum: standardising costs {} ({:.1} % of the saving).",
                st.words(),
                amount(st.saving_money, m),
                amount(st.optimum_saving_money, m),
                amount(st.cost_money(), m),
                100.0 * st.cost_share_of_saving()
            )));
            push_standard(&mut b, s)?;
        }
        None => b.push(Block::Paragraph(
            "No single pack saves money on any vehicle, so there is no standard design.".into(),
        )),
    }
    b.extend(delays::section(s));
    b.push(Block::Heading(2, "Paybacks and idle time".into()));
    b.push(figures::payback_histogram(s)?);
    b.push(figures::idle_scatter(s)?);
    b.push(Block::Heading(2, "Method".into()));
    b.push(Block::List(method(s)));
    b.push(Block::Paragraph(format!(
        "Files: `report.md`, `report.html`, `figures/*.svg`, `params.json` (every setting and price), and the CSVs {} (columns and units in docs/fleet.md). Evaluated by {}: {} design-days ({} design-steps) in {} evaluator calls.",
        CSVS.iter().map(|(n, _)| format!("`{n}`")).collect::<Vec<_>>().join(", "),
        s.source,
        format::number(s.stats.pairs as f64, 0),
        format::count(s.stats.design_steps as f64),
        format::number(s.stats.calls as f64, 0)
    )));
    b.push(Block::Paragraph(format!(
        "**Search ({}).** {} (docs/model.md, \"Bounds for the certified fleet search\").",
        s.certificate.search.as_str(),
        s.certificate.statement
    )));
    Ok(b)
}

/// The standard pack's table and figures.
fn push_standard(b: &mut Vec<Block>, s: &FleetStudy) -> Result<(), ReportError> {
    if let Some(t) = tables::standard_table(s) {
        b.push(Block::Table(t));
    }
    if let Some(f) = figures::standard_landscape(s)? {
        b.push(f);
    }
    b.push(figures::standard_by_count(s)?);
    Ok(())
}

/// The plan's sentence, its table and the budget curve (a plan with picks).
fn push_plan(b: &mut Vec<Block>, s: &FleetStudy, m: Money) -> Result<(), ReportError> {
    let npv = verdict::by_npv(s).then(|| verdict::npv_at(s));
    b.push(Block::Paragraph(match (s.plan.budget_money, npv) {
        (Some(x), Some(npv)) => format!(
            "The plan with the largest {npv} within the {} budget, in the order to retrofit (NPV per dollar first): {} of capex for an NPV of {} ({} saved over the horizon, undiscounted).",
            amount(x, m),
            amount(s.plan.capex_money, m),
            amount(s.plan.value_money(), m),
            amount(s.plan.saving_money, m)
        ),
        (None, Some(_)) => format!(
            "The manifest sets no capital budget (`capital_budget_money`): the plan is every vehicle with a positive NPV, in the order to retrofit (NPV per dollar first), {} of capex for an NPV of {}.",
            amount(s.plan.capex_money, m),
            amount(s.plan.value_money(), m)
        ),
        (budget, None) => match budget {
        Some(x) => format!(
            "The plan with the largest saving within the {} budget, in the order to retrofit (saving per dollar first): {} of capex for {} saved over the horizon.",
            amount(x, m),
            amount(s.plan.capex_money, m),
            amount(s.plan.saving_money, m)
        ),
        None => format!(
            "The manifest sets no capital budget (`capital_budget_money`): the plan is every vehicle worth equipping, in the order to retrofit (saving per dollar first), {} of capex for {} saved.",
            amount(s.plan.capex_money, m),
            amount(s.plan.saving_money, m)
        ),
        },
    }));
    b.push(Block::Table(tables::plan_table(s)));
    b.push(figures::budget_curve(s)?);
    Ok(())
}

fn known_entry(e: &str) -> bool {
    matches!(e, "report.md" | "report.html" | "params.json" | "figures")
        || CSVS.iter().any(|(n, _)| *n == e)
        || e.strip_prefix("figures/")
            .is_some_and(|f| f.ends_with(".svg") && !f.contains('/'))
}

/// The fleet report folder: marker kind `fleet-study`.
pub const FOLDER: FolderKind = FolderKind {
    name: MARKER_KIND,
    what: "the fleet report",
    known: known_entry,
    signed: |_| false,
};

/// Checks, before any work, that `out` may receive a fleet report: absent, empty, or a fleet
/// report raps wrote with nothing added by hand.
pub fn check_out(out: &Path) -> Result<crate::fsio::marker::DirState, FsError> {
    FOLDER.check(out)
}

/// Writes the report folder `out` atomically ([`folder::write`]).
pub fn write(s: &FleetStudy, generated: &str, out: &Path) -> Result<()> {
    check_out(out)?;
    let blocks = blocks(s, generated)?;
    let params = serde_json::json!({
        "raps_version": env!("CARGO_PKG_VERSION"),
        "manifest": s.manifest,
        "name": s.name,
        "currency": s.currency,
        "economics": s.economics,
        "config": s.config,
        "grid_designs": s.grid_designs,
        "generators": s.generator_names,
        "fuel_prices_money_per_l": s.fuel_prices,
        "electricity_money_per_kwh": s.electricity_money_per_kwh,
        "horizon_years": s.horizon_years,
        "days_per_year": s.days_per_year,
        "budget_money": s.plan.budget_money,
        "knapsack_resolution_money": s.plan.resolution_money,
        "days": s.survey.days,
        "fingerprint": s.survey.fingerprint,
        "source": s.source,
        "evaluation": s.stats,
        "certificate": s.certificate,
    });
    let params = serde_json::to_string_pretty(&params).expect("params serialise");
    let mut contents = Contents::new()
        .folder("figures")
        .doc(format!("RAPS fleet study: {}", s.name), &blocks);
    for (name, f) in CSVS {
        contents = contents.file(name, f(s));
    }
    folder::write(out, &FOLDER, contents.file("params.json", params))?;
    Ok(())
}
