//! The case-study report: `report.md` (with `figures/*.svg`), a self-contained
//! `report.html`, `params.json` and CSV results, written to a folder atomically ([`write()`]).
//!
//! [`blocks`] lays the report out: the verdict and headline chart first ([`super::verdict`]),
//! what the conclusion depends on ([`super::depends`]) and the thesis-like preset beside the
//! default ([`super::thesis_like`]), fuel, where the energy goes ([`super::energy`]), then per
//! day the optimal designs, the optimisers against the grid and the figures
//! ([`super::tables`], [`super::figures`]), and, where the thesis covers the study, why our
//! numbers differ from it. The CSVs are written by [`super::csv`].

use super::ReportError;
pub use super::csv::{by_count_csv, convergence_csv, depends_csv, ledger_csv, optima_csv};
use super::doc::Block;
use super::figures::day_figures;
use super::folder::{self, Contents, FolderKind};
use super::format::{day_phrase, per_l, pretty_cycle};
use super::tables::{fuel_table, optima_tables, optimiser_table};
use super::verdict::{glance_table, headline_figure, verdict};
use crate::fsio::FsError;
use crate::study::{Study, thesis};
use std::path::Path;

type Result<T, E = ReportError> = std::result::Result<T, E>;

/// Why our figures differ from the thesis', one Markdown item each.
const DIFFERENCES: [&str; 9] = [
    "**Unknown thesis parameters.** The thesis gives neither the engine's friction constants \
and full-load curve, nor the generator map as numbers, nor the battery resistance, charge \
voltage and current, nor the idle and charging-idle speeds; docs/model.md §13 chooses them. The \
conventional van's fuel (Table 4-7 row 1) is the direct check of the engine and road-load \
model, and is within a few per cent of the thesis on both days.",
    "**Mechanical service load.** The conventional van drives its reefer from the engine \
belt at η = 1 (the thesis' lossless drive: the reefer's power added to the engine torque; \
docs/model.md §9 names the other baselines, an alternator-fed or a separate diesel unit); \
the RAPS van makes the same energy through a generator of 40–70 % efficiency. \
Engine charging therefore costs more fuel per kWh than the conventional van spends, and the \
RAPS saves fuel only by switching the engine off at stops, by regenerative braking and by \
plug-in energy. Our fuel savings are smaller than the thesis' and the paybacks longer; \
[what the conclusion depends on](#what-the-conclusion-depends-on) shows how much a less \
efficient reefer drive, and a higher idle fuel rate, would change that.",
    "**Sales tax and the unexplained C$200.** Initial costs are `1.13 × price × n + accessories + \
generator` (docs/model.md §14); Table 4-5 adds a further C$200 (CAD-2016) to every cell that we do not.",
    "**Bank prices.** Tables 4-5 and 4-6 price ANR26650 and GBS banks differently; we use the \
per-bank prices of docs/model.md §13 in both.",
    "**Depth of discharge of lithium banks** is 70 % (the text), not 80 % (Table 3-1).",
    "**Overload constraint.** A design with more full-load (overload) steps than the conventional \
van is infeasible (docs/model.md §11). Heavy lead-acid packs add mass that the van cannot carry \
through the hardest US06 launches, which rules out some of the thesis' larger packs on the \
general day.",
    "**Payback** in the per-bank tables is initial cost over yearly fuel saving as in the \
thesis (plug-in ignored); the verdict and the table at a glance use the net payback, which \
charges the plug-in energy (also in `optima.csv`).",
    "**Table 4-7** compares the conventional van with the exhaustive optimum of each day; the \
thesis' optimal industry-day fuel (13.15 L/day) disagrees with its own Table 4-6 \
(24169 $ ⇒ 12.39 L/day).",
    "**Optimisers.** Our GA and SA search continuous thresholds and are checked against the \
exhaustive grid; the thesis' GA and SA runs are single MATLAB runs with unknown settings, so \
their optima (e.g. SOC_low at exactly the floor for SA) are not expected to match ours.",
];

/// The title: the thesis' van and reefer when the study runs them, else the vehicle and
/// the service load.
fn title(s: &Study) -> String {
    let defaults = s.params == crate::params::Params::defaults()
        && s.service == crate::cycle::ServiceLoad::default_reefer().name;
    if defaults {
        "RAPS case study: GMC Savana 2500 with an 1100 W reefer".into()
    } else {
        format!(
            "RAPS case study: {} with the {} service load",
            s.params.vehicle.name, s.service
        )
    }
}

/// The report's first line: what it is about (vehicle, days, service load, economics and
/// currency).
fn what_it_is(s: &Study) -> String {
    let e = &s.params.economics;
    let m = e.money();
    // The shipped economics preset these prices are, if any.
    let preset = crate::params::ECONOMICS_PRESETS
        .iter()
        .find(|(_, t)| toml::from_str::<crate::econ::Economics>(t).is_ok_and(|p| p == *e))
        .map(|(n, _)| format!("the `{n}` preset"))
        .unwrap_or_else(|| "changed prices".into());
    let days: Vec<String> = s.cycles.iter().map(|c| day_phrase(&c.cycle)).collect();
    let peak_w = crate::cycle::ServiceLoad::load(&s.service)
        .map(|l| l.max_power_w())
        .unwrap_or(0.0);
    format!(
        "Vehicle `{}`; {} {}; service load `{}`, which the conventional van powers by {}; \
economics: {preset} ({} fuel, {} electricity, {} working days a year over {} years); amounts \
in {m} ({}).",
        s.params.vehicle.name,
        if days.len() == 1 { "day" } else { "days" },
        days.join(" and "),
        s.service,
        s.params.vehicle.service_drive.describe(peak_w),
        per_l(e.fuel_price_per_l, m),
        crate::report::format::per_kwh(e.electricity_price_per_kwh, m),
        crate::report::format::number(e.days_per_year, 0),
        crate::report::format::number(e.years, 0),
        m.symbol(),
    )
}

/// Builds the report's blocks.
// long: the report's blocks in the order they print.
pub fn blocks(s: &Study, generated: &str) -> Result<Vec<Block>> {
    let covered: Vec<bool> = s
        .cycles
        .iter()
        .map(|c| thesis::mismatch(s, c).is_none())
        .collect();
    let any_thesis = covered.iter().any(|&c| c);
    let mut b = vec![
        Block::Heading(1, title(s)),
        Block::Paragraph(what_it_is(s)),
        Block::Note(generated.to_string()),
        Block::Heading(2, "Verdict".into()),
        verdict(s),
        headline_figure(s)?,
        Block::Table(glance_table(s)),
    ];
    b.push(Block::Paragraph(format!(
        "For each drive day and each battery bank, the design (bank count, SOC_low, SOC_high) \
with the lowest {:.0}-year cost J found by a genetic algorithm (GA) and by simulated annealing \
(SA), checked against the exhaustive optimum of a grid with {} SOC steps (bank counts from the \
minimum that carries the service load up to what {} of batteries buys).{}",
        s.params.economics.years,
        s.config.soc_step,
        super::format::amount(s.config.battery_budget, s.params.economics.money()),
        if any_thesis {
            " This reproduces chapter 4 of the thesis; its values are shown beside ours with the \
relative difference Δ."
        } else {
            ""
        }
    )));
    if s.config.objective != crate::optim::Objective::J {
        b.push(Block::Note(format!(
            "Objective: {} at {} % real (`--objective {}`), not the thesis' J: the optima, their \
gaps and the landscapes are of −NPV; the J columns still show each optimum's J.",
            s.config.objective.describe(),
            crate::report::format::number(100.0 * s.params.economics.discount_rate, 1),
            s.config.objective.name()
        )));
    }
    for (c, _) in s.cycles.iter().zip(&covered).filter(|(_, cov)| !**cov) {
        if let Some(why) = thesis::mismatch(s, c) {
            b.push(Block::Note(format!(
                "No thesis comparison for the {}: {why}.",
                day_phrase(&c.cycle)
            )));
        }
    }
    b.extend(super::depends::section(s)?);
    b.extend(super::thesis_like::section(s));
    b.push(Block::Heading(
        2,
        if any_thesis {
            "Fuel (Table 4-7)"
        } else {
            "Fuel"
        }
        .into(),
    ));
    b.push(Block::Table(fuel_table(s)));
    b.extend(super::energy::section(s)?);
    b.extend(super::delay::section(s));
    for (c, &with_thesis) in s.cycles.iter().zip(&covered) {
        let name = pretty_cycle(&c.cycle);
        b.push(Block::Heading(
            2,
            format!("{name} ({:.0} s, {:.1} km)", c.duration_s, c.distance_km),
        ));
        let best = &c.banks[c.best_bank].best;
        b.push(Block::Paragraph(format!(
            "Conventional van: {:.2} L/day. Exhaustive optimum: **{}** ×{}, SOC_low {:.2}, \
SOC_high {:.2}: {:.2} L/day, J = {}.",
            c.conventional_fuel_l,
            s.bank_names[best.design.bank],
            best.design.banks,
            best.design.soc_low,
            best.design.soc_high,
            best.fuel_l_per_day,
            if best.feasible {
                super::format::amount(best.costs.objective, s.params.economics.money())
            } else {
                "infeasible".into()
            },
        )));
        let table_no = match c.cycle.as_str() {
            "general" if with_thesis => " (cf. Table 4-5)",
            "industry_partner" if with_thesis => " (cf. Table 4-6)",
            _ => "",
        };
        let (design, savings) = optima_tables(s, c, with_thesis);
        b.push(Block::Heading(
            3,
            format!("Optimal designs per bank{table_no}"),
        ));
        b.push(Block::Paragraph(format!(
            "Per bank: the GA and SA optima{} and the grid optimum. Costs are over the horizon; \
initial = batteries with tax, accessories and generator (and the economics' capital lines); \
payback = initial cost / yearly fuel saving.{}",
            if with_thesis {
                " (with the thesis' and the difference Δ below each)"
            } else {
                ""
            },
            crate::report::format::capital_lines(
                &crate::econ::capital::named_lines(&s.params.economics),
                s.params.economics.money()
            )
        )));
        b.push(Block::Tables(vec![
            ("Design and added cost:".into(), design),
            ("Fuel and savings:".into(), savings),
        ]));
        b.push(Block::Heading(
            3,
            "Optimisers against the exhaustive grid".into(),
        ));
        b.push(Block::Paragraph(
            "Gap = (J_optimiser − J_grid)/J_grid; negative when the continuous optimiser finds a \
point between grid nodes."
                .into(),
        ));
        b.push(Block::Table(optimiser_table(s, c)));
        b.push(Block::Heading(3, "Figures".into()));
        b.extend(day_figures(s, c)?);
    }
    if any_thesis {
        b.push(Block::Heading(
            2,
            "Why our numbers differ from the thesis".into(),
        ));
        b.push(Block::Paragraph(
            "Our figures follow `docs/model.md`, which fixes what the thesis leaves open; they \
differ from the thesis where that model differs from the thesis' Simulink model or where the \
thesis is inconsistent with itself:"
                .into(),
        ));
        let mut items: Vec<String> = DIFFERENCES.iter().map(|d| d.to_string()).collect();
        items.extend(super::thesis_findings::table_4_7(s));
        items.push(super::thesis_findings::charging_rule(s));
        b.push(Block::List(items));
    }
    Ok(b)
}

/// Marker kind of a case-study report folder ([`crate::fsio::marker`]).
pub const MARKER_KIND: &str = "case-study";

/// Whether a relative entry of a report folder is one `write` puts there (used to
/// recognise reports written before the marker existed).
fn known_report_entry(e: &str) -> bool {
    matches!(
        e,
        "report.md"
            | "report.html"
            | "params.json"
            | "optima.csv"
            | "convergence.csv"
            | "j_vs_banks.csv"
            | "ledger.csv"
            | "depends.csv"
            | "figures"
    ) || e
        .strip_prefix("figures/")
        .is_some_and(|f| f.ends_with(".svg") && !f.contains('/'))
}

/// Whether a folder without a marker carries a report's signature: a `params.json` that
/// raps wrote (it names `raps_version`).
fn signed_report(dir: &Path) -> bool {
    std::fs::read_to_string(dir.join("params.json"))
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        .is_some_and(|v| v.get("raps_version").is_some())
}

/// The case-study report folder: marker kind `case-study`; a folder of the known entries
/// with a `params.json` that names `raps_version` is one an older raps wrote.
pub const FOLDER: FolderKind = FolderKind {
    name: MARKER_KIND,
    what: "the report",
    known: known_report_entry,
    signed: signed_report,
};

/// Checks, before any work, that `out` may receive a report: absent, empty, or a report
/// that raps wrote with nothing added by hand. Anything else (the working folder, a file,
/// a user's folder) is refused with what is there and what to do.
pub fn check_out(out: &Path) -> Result<crate::fsio::marker::DirState, FsError> {
    FOLDER.check(out)
}

/// Writes the report folder `out` atomically ([`folder::write`]): an existing report is
/// removed only once the new one is whole. `out` must pass [`check_out`] (checked again
/// there); the new folder carries the marker that lists what raps wrote.
pub fn write(
    s: &Study,
    service: &crate::cycle::ServiceLoad,
    generated: &str,
    out: &Path,
) -> Result<()> {
    check_out(out)?;
    let blocks = blocks(s, generated)?;
    let params = serde_json::json!({
        "raps_version": env!("CARGO_PKG_VERSION"),
        "currency": s.params.economics.money(),
        "study": s.config,
        "ga": s.config.ga,
        "sa": s.config.sa,
        "params": s.params,
        "service_load": { "name": service.name, "source": service.source, "peak_w": service.max_power_w() },
        "cycles": s.cycles.iter().map(|c| serde_json::json!({
            "name": c.cycle, "duration_s": c.duration_s, "distance_km": c.distance_km,
            "conventional_fuel_l_per_day": c.conventional_fuel_l, "grid_designs": c.grid_designs,
        })).collect::<Vec<_>>(),
        "backend": s.backend,
    });
    let params = serde_json::to_string_pretty(&params).expect("params serialise");
    let contents = Contents::new()
        .folder("figures")
        .doc("RAPS case study", &blocks)
        .file("optima.csv", optima_csv(s))
        .file("convergence.csv", convergence_csv(s))
        .file("j_vs_banks.csv", by_count_csv(s))
        .file("ledger.csv", ledger_csv(s))
        .file("depends.csv", depends_csv(s))
        .file("params.json", params);
    folder::write(out, &FOLDER, contents)?;
    Ok(())
}
