//! What an uncertainty analysis shows a fleet engineer: a plain-language verdict, the
//! tables (assumptions, designs, sensitivities, break-even values), figures (saving
//! histogram, payback histogram, tornado), `analysis.json`, `designs.csv` and
//! `scenarios.csv`, written into a report folder atomically (marker `.raps-report`).

use super::dist::Dist;
use super::{Analysis, DesignStats, LEVELS, UncertaintyError};
use crate::report::doc::{Block, Table};
use crate::report::folder::{self, Contents, FolderKind};
use crate::report::format::amount;
use crate::report::plots::{self, Size, Tornado, TornadoBar, desc};
use std::fmt::Write;
use std::path::Path;

/// A number in prose: three significant digits, the report's number format (`2.51`, `79.6`,
/// `1,240`).
fn sig(v: f64) -> String {
    if !v.is_finite() {
        return num(v);
    }
    let a = v.abs();
    let d = if a >= 100.0 || a == 0.0 {
        0
    } else {
        (2 - a.log10().floor() as i32).clamp(0, 6) as usize
    };
    crate::report::format::number(v, d)
}

/// A design `BANK:n:lo:hi` in words: `2 × EV12_8DA_A (SOC 0.70–0.76)`.
fn design_words(d: &str) -> String {
    let p: Vec<&str> = d.split(':').collect();
    match (
        p.as_slice(),
        p.get(2).and_then(|x| x.parse::<f64>().ok()),
        p.get(3).and_then(|x| x.parse::<f64>().ok()),
    ) {
        ([bank, n, _, _], Some(lo), Some(hi)) => {
            format!("{n}\u{a0}×\u{a0}{bank} (SOC {lo:.2}–{hi:.2})")
        }
        _ => d.to_string(),
    }
}

fn num(v: f64) -> String {
    if !v.is_finite() {
        return if v > 0.0 {
            "∞".into()
        } else {
            format!("{v}")
        };
    }
    let a = v.abs();
    if a >= 1000.0 {
        format!("{v:.0}")
    } else if a >= 10.0 {
        format!("{v:.2}")
    } else {
        format!("{v:.4}")
            .trim_end_matches('0')
            .trim_end_matches('.')
            .to_string()
    }
}

/// A payback in words against the horizon `h`: `3.2 years`, or `beyond 5 years` (a payback
/// past the horizon is not worth stating to the year, and a 596-year one is noise).
fn payback_words(years: f64, h: f64) -> String {
    if years.is_finite() && years <= h {
        format!("{} years", crate::report::format::number(years, 1))
    } else {
        format!("beyond {} years", num(h))
    }
}

/// A payback in a table cell: `3.2`, or `> 5` past the horizon `h`.
fn payback_cell(years: f64, h: f64) -> String {
    if years.is_finite() && years <= h {
        crate::report::format::number(years, 1)
    } else {
        format!("> {}", num(h))
    }
}

/// A price scale in words, two significant figures: `0.097` → `9.7 % of`, `1.4` → `1.4×`.
fn scale_words(k: f64) -> String {
    let two = |v: f64| {
        if v == 0.0 || !v.is_finite() {
            return v;
        }
        let m = 10f64.powi(1 - v.abs().log10().floor() as i32);
        (v * m).round() / m
    };
    if k < 1.0 {
        format!("{} % of", num(two(100.0 * k)))
    } else {
        format!("{}×", num(two(k)))
    }
}

/// Why a design is infeasible in some scenarios: `in 12 of 1,000 scenarios it is infeasible
/// (soc_floor 10, overload 3)`; empty when never.
fn infeasible_words(s: &DesignStats, scenarios: usize) -> String {
    if s.infeasible_scenarios == 0 {
        return String::new();
    }
    let why: Vec<String> = s
        .infeasible_by_flag
        .iter()
        .map(|(f, n)| format!("{f} {}", crate::report::format::number(*n as f64, 0)))
        .collect();
    format!(
        "in {} of {} scenarios it is infeasible ({}), a category of its own: neither paying back nor not",
        crate::report::format::number(s.infeasible_scenarios as f64, 0),
        crate::report::format::number(scenarios as f64, 0),
        why.join(", ")
    )
}

/// The designs the report follows: nominal optimum, best expected, best CVaR (deduplicated).
pub fn reported(a: &Analysis) -> Vec<(usize, String)> {
    let mut v: Vec<(usize, String)> = Vec::new();
    for (i, role) in [
        (a.nominal_optimum, "nominal optimum"),
        (a.best_expected, "best expected saving"),
        (a.best_cvar, "best CVaR"),
    ] {
        match v.iter_mut().find(|x| x.0 == i) {
            Some(x) => x.1 += &format!(", {role}"),
            None => v.push((i, role.to_string())),
        }
    }
    v
}

/// The plain-language verdict that opens the report.
pub fn verdict(a: &Analysis) -> String {
    let m = a.currency;
    let o = &a.designs[a.nominal_optimum];
    let h = a
        .outcomes
        .horizon_years
        .first()
        .copied()
        .unwrap_or(f64::NAN);
    let years = a
        .params
        .iter()
        .find(|p| p.path == "economics.years")
        .map(|p| {
            format!(
                "its horizon ({}–{} years)",
                num(p.dist.quantile(0.0)),
                num(p.dist.quantile(1.0))
            )
        })
        .unwrap_or_else(|| format!("{} years", num(h)));
    let mut s = format!(
        "In {} of {} scenarios the best design at nominal assumptions, {}, pays back within {years}",
        share(o.p_payback_within_horizon),
        crate::report::format::number(a.scenarios as f64, 0),
        design_words(&o.design),
    );
    let why = infeasible_words(o, a.scenarios);
    if why.is_empty() {
        s += ".";
    } else {
        let _ = write!(s, "; {why}.");
    }
    let _ = write!(
        s,
        " Its median payback where feasible: {}; its expected NPV {} (10–90 %: {} to {}).",
        payback_words(o.quantiles_payback_years[1], h),
        amount(o.mean_npv_money, m),
        amount(o.quantiles_npv_money[0], m),
        amount(o.quantiles_npv_money[2], m)
    );
    let _ = write!(
        s,
        " Its expected total saving is {} (10–90 %: {} to {}); the worst {:.0} % of scenarios average {}.",
        amount(o.mean_total_saving_money, m),
        amount(o.quantiles_total_saving_money[1], m),
        amount(o.quantiles_total_saving_money[5], m),
        100.0 * a.cvar_share,
        amount(o.cvar_total_saving_money, m)
    );
    if !o.nominal_feasible {
        s += " No design is feasible at nominal assumptions; this is the best infeasible one.";
    }
    let top: Vec<String> = a
        .sensitivities
        .iter()
        .take(2)
        .map(|t| format!("{} (swing {})", t.label, amount(t.swing_money, m)))
        .collect();
    if !top.is_empty() {
        let _ = write!(s, " The answer hangs most on {}.", top.join(" and "));
    }
    let b = &a.break_even;
    if let Some(p) = b.fuel_price_per_l {
        let _ = write!(
            s,
            " It breaks even at a fuel price of {} (nominal {}).",
            crate::report::format::per_l(p, m),
            crate::report::format::per_l(b.nominal_fuel_price_per_l, m)
        );
    }
    if let Some(k) = b.battery_price_scale {
        let _ = write!(
            s,
            " It breaks even at {} today's battery prices.",
            scale_words(k)
        );
    }
    if let (Some(v), Some(r)) = (b.idle.value, b.idle.idle_fuel_lph_at_break_even) {
        let _ = write!(
            s,
            " It breaks even at an unloaded idle fuel rate of {} L/h (nominal {} L/h; {} = {}).",
            sig(r),
            sig(b.idle.idle_fuel_lph_nominal),
            b.idle.path,
            sig(v)
        );
    }
    if b.idle.value.is_none() {
        let _ = write!(
            s,
            " No value of {} in [{}, {}] makes it break even (saving {} to {}).",
            b.idle.path,
            sig(b.idle.bracket.0),
            sig(b.idle.bracket.1),
            amount(b.idle.saving_at_bracket_money.0, m),
            amount(b.idle.saving_at_bracket_money.1, m)
        );
    }
    if a.best_expected != a.nominal_optimum || a.best_cvar != a.nominal_optimum {
        let _ = write!(
            s,
            " Over the scenarios, the best expected saving comes from {}; the best worst-{:.0} % average from {}.",
            design_words(&a.designs[a.best_expected].design),
            100.0 * a.cvar_share,
            design_words(&a.designs[a.best_cvar].design)
        );
    }
    s
}

fn dist_text(d: &Dist) -> String {
    match *d {
        Dist::Uniform { low, high } => format!("uniform [{}, {}]", num(low), num(high)),
        Dist::Triangular { low, mode, high } => {
            format!("triangular [{}, {}, {}]", num(low), num(mode), num(high))
        }
        Dist::Normal {
            mean,
            sd,
            low,
            high,
        } => {
            let t = if low.is_finite() || high.is_finite() {
                format!(", truncated to [{}, {}]", num(low), num(high))
            } else {
                String::new()
            };
            format!("normal {} ± {}{t}", num(mean), num(sd))
        }
    }
}

fn design_row(s: &DesignStats, role: &str, h: f64) -> Vec<String> {
    vec![
        s.design.clone(),
        // The currency is in the header (one symbol per column, not per cell).
        crate::report::format::number(s.nominal_total_saving_money, 0),
        crate::report::format::number(s.mean_total_saving_money, 0),
        crate::report::format::number(s.quantiles_total_saving_money[1], 0),
        crate::report::format::number(s.quantiles_total_saving_money[3], 0),
        crate::report::format::number(s.quantiles_total_saving_money[5], 0),
        crate::report::format::number(s.cvar_total_saving_money, 0),
        share(s.p_payback_within_horizon),
        payback_cell(s.quantiles_payback_years[1], h),
        share(s.p_feasible),
        role.to_string(),
    ]
}

/// The report's blocks.
// long: the report's text, block by block in the order it prints.
pub fn blocks(a: &Analysis, command: &str) -> Result<Vec<Block>, UncertaintyError> {
    let m = a.currency;
    let mut b = vec![
        Block::Heading(1, "Will RAPS pay back? Uncertainty and sensitivity".into()),
        // The headline sentence in bold, the rest plain.
        Block::Paragraph(match a.verdict.split_once(". ") {
            Some((first, rest)) => format!("**{first}.** {rest}"),
            None => format!("**{}**", a.verdict),
        }),
        Block::Paragraph(format!(
            "Vehicle `{}`, day `{}`, service load `{}`; {} scenarios (seed {}) × {} designs; made with `{command}`.",
            a.vehicle,
            a.cycle,
            a.service,
            a.scenarios,
            a.seed,
            a.designs.len()
        )),
        Block::Heading(2, "Assumptions varied".into()),
    ];
    b.push(Block::Table(Table {
        header: [
            "parameter",
            "path",
            "distribution",
            "nominal",
            "10 %",
            "90 %",
        ]
        .map(String::from)
        .to_vec(),
        rows: a
            .params
            .iter()
            .map(|p| {
                vec![
                    p.label.clone(),
                    format!("`{}`", p.path),
                    dist_text(&p.dist),
                    num(p.nominal),
                    num(p.dist.quantile(0.1)),
                    num(p.dist.quantile(0.9)),
                ]
            })
            .collect(),
        numeric: false,
        text_columns: Vec::new(),
    }));
    b.push(Block::Heading(2, "Designs".into()));
    let rep = reported(a);
    // The longest horizon of the scenarios: a median payback past it reads "> N".
    let h = a.outcomes.horizon_years.iter().cloned().fold(0.0, f64::max);
    let mut order: Vec<usize> = (0..a.designs.len()).collect();
    order.sort_by(|&x, &y| {
        a.designs[y]
            .mean_total_saving_money
            .total_cmp(&a.designs[x].mean_total_saving_money)
    });
    let mut rows: Vec<Vec<String>> = rep
        .iter()
        .map(|(i, r)| design_row(&a.designs[*i], r, h))
        .collect();
    for &i in order
        .iter()
        .filter(|i| !rep.iter().any(|r| r.0 == **i))
        .take(12)
    {
        rows.push(design_row(&a.designs[i], "", h));
    }
    b.push(Block::Table(Table {
        header: [
            "design",
            &format!("nominal saving {}", m.symbol()),
            &format!("mean {}", m.symbol()),
            &format!("10 % {}", m.symbol()),
            &format!("median {}", m.symbol()),
            &format!("90 % {}", m.symbol()),
            &format!("CVaR {:.0} % {}", 100.0 * a.cvar_share, m.symbol()),
            "P(payback ≤ horizon)",
            "median payback [y]",
            "P(feasible)",
            "followed as",
        ]
        .map(String::from)
        .to_vec(),
        rows,
        numeric: true,
        text_columns: vec![10],
    }));
    b.push(Block::Paragraph(format!("Total saving = fuel saving − initial cost − plug-in electricity over the horizon. The table lists the followed designs, then the {} best by mean saving (all {} in `designs.csv`). P(payback ≤ horizon) counts the scenarios in which the design is feasible and pays back; the scenarios in which it is infeasible are their own category (1 − P(feasible)), and the median payback is over the feasible ones (\"> N\": beyond the horizon).", 12.min(a.designs.len().saturating_sub(rep.len())), a.designs.len())));
    let series: Vec<(String, Vec<f64>)> = rep
        .iter()
        .map(|(i, _)| (a.designs[*i].design.clone(), a.outcomes.savings_of(*i)))
        .collect();
    b.push(Block::Figure {
        half: false,
        file: "saving_hist.svg".into(),
        caption: "Total saving over the scenarios for the followed designs (dashed: break-even)"
            .into(),
        svg: plots::share_histogram(
            "Total saving over the scenarios",
            &desc("Total saving", a.currency.symbol()),
            &desc("Share of scenarios", "%"),
            &series,
            40,
            &[("break-even".into(), 0.0)],
            Size::new(900, 420),
        )?,
    });
    let horizon = a.outcomes.horizon_years.iter().cloned().fold(0.0, f64::max);
    let pb: Vec<(String, Vec<f64>)> = rep
        .iter()
        .map(|(i, _)| {
            let d = *i;
            // Over the feasible scenarios: the infeasible ones are their own category.
            let v = (0..a.outcomes.scenarios())
                .map(|s| s * a.outcomes.designs + d)
                .filter(|&k| a.outcomes.feasible[k])
                .map(|k| a.outcomes.payback_years[k].min(3.0 * horizon));
            (a.designs[d].design.clone(), v.collect())
        })
        .collect();
    b.push(Block::Figure {
            half: false,
        file: "payback_hist.svg".into(),
        caption: format!("Payback over the scenarios in which the design is feasible (capped at {} years: the last bar holds every longer case; dashed: the horizon)", num(3.0 * horizon)),
        svg: plots::share_histogram(
            "Payback over the scenarios",
            &desc("Payback", "years"),
            &desc("Share of scenarios", "%"),
            &pb,
            36,
            &[("horizon".into(), horizon)],
            Size::new(900, 420),
        )?,
    });
    b.push(Block::Heading(
        2,
        format!(
            "What the answer hangs on (design {})",
            a.designs[a.nominal_optimum].design
        ),
    ));
    b.push(Block::Table(Table {
        header: [
            "parameter",
            "at 10 %",
            "saving",
            "at 90 %",
            "saving",
            "swing",
        ]
        .map(String::from)
        .to_vec(),
        rows: a
            .sensitivities
            .iter()
            .map(|t| {
                vec![
                    t.label.clone(),
                    num(t.low_value),
                    amount(t.saving_at_low_money, m),
                    num(t.high_value),
                    amount(t.saving_at_high_money, m),
                    amount(t.swing_money, m),
                ]
            })
            .collect(),
        numeric: true,
        text_columns: Vec::new(),
    }));
    let bars: Vec<TornadoBar> = a
        .sensitivities
        .iter()
        .map(|t| TornadoBar {
            label: t.label.clone(),
            at_low: t.saving_at_low_money,
            at_high: t.saving_at_high_money,
            low_text: num(t.low_value),
            high_text: num(t.high_value),
        })
        .collect();
    b.push(Block::Figure {
            half: false,
        file: "tornado.svg".into(),
        caption: "One at a time: the optimum's total saving with each parameter at its 10th (blue) and 90th (orange) percentile, the others nominal".into(),
        svg: plots::tornado(
            &Tornado {
                title: "Total saving: one parameter at a time",
                x_label: &desc("Total saving", a.currency.symbol()),
                nominal: a.designs[a.nominal_optimum].nominal_total_saving_money,
                bars: &bars,
                low_label: "parameter at its 10th percentile",
                high_label: "parameter at its 90th percentile",
                nominal_label: "all nominal",
            },
            Size::new(900, (170 + 44 * bars.len() as u32).max(290)),
        )?,
    });
    let be = &a.break_even;
    b.push(Block::Heading(2, "Break-even values".into()));
    b.push(Block::Table(Table {
        header: ["quantity", "nominal", "break-even", "how"]
            .map(String::from)
            .to_vec(),
        rows: vec![
            vec![
                format!("fuel price [{}/L]", a.currency.symbol()),
                crate::report::format::number(be.nominal_fuel_price_per_l, 2),
                be.fuel_price_per_l
                    .map_or("none".into(), |p| crate::report::format::number(p, 2)),
                "closed form (saving linear in the price)".into(),
            ],
            vec![
                "battery price scale [×]".into(),
                "1".into(),
                be.battery_price_scale
                    .map_or("none".into(), |k| format!("{k:.2}")),
                format!(
                    "closed form; bank price at break-even {}",
                    amount(be.bank_price_money_at_break_even, m)
                ),
            ],
        ],
        numeric: false,
        text_columns: Vec::new(),
    }));
    if let Block::Table(t) = b.last_mut().expect("table") {
        t.rows.push(vec![
            format!("idle fuel rate via `{}`", be.idle.path),
            format!("{} ({} L/h)", num(be.idle.nominal_value), num(be.idle.idle_fuel_lph_nominal)),
            match (be.idle.value, be.idle.idle_fuel_lph_at_break_even) {
                (Some(v), Some(r)) => format!("{} ({} L/h)", num(v), num(r)),
                _ => format!("none in [{}, {}] (saving {} to {})", num(be.idle.bracket.0), num(be.idle.bracket.1), amount(be.idle.saving_at_bracket_money.0, m), amount(be.idle.saving_at_bracket_money.1, m)),
            },
            "scan and refine (4 rounds of 9 points); idle rate of the conventional van standing, no load".into(),
        ]);
    }
    b.push(Block::Heading(2, "Method".into()));
    b.push(Block::Paragraph(format!(
        "Scenarios are drawn by inverse-CDF sampling from one seeded stream. {} {} evaluator calls; Monte Carlo {:.1} s, total {:.1} s on {}. Quantiles interpolate linearly; CVaR {:.0} % is the mean of the worst {:.0} % of savings. Break-even values hold the design at the nominal optimum.",
        if a.price_only { "Every varied parameter only changes costs, so each design's day was simulated once and the end of day and costs re-applied per scenario." } else { "Scenarios that change vehicle or battery parameters are cases of multi-case evaluator calls, in chunks." },
        a.evaluator_calls, a.seconds_monte_carlo, a.seconds_total, a.backend, 100.0 * a.cvar_share, 100.0 * a.cvar_share
    )));
    Ok(b)
}

/// `designs.csv`: one row per design.
pub fn designs_csv(a: &Analysis) -> String {
    let mut s = String::from(
        "design,bank,nominal_total_saving_money,nominal_payback_years,nominal_feasible,mean_total_saving_money,sd_total_saving_money",
    );
    for q in LEVELS {
        let _ = write!(s, ",p{:02.0}_total_saving_money", 100.0 * q);
    }
    s += ",cvar_total_saving_money,p_payback_within_horizon,p10_payback_years,p50_payback_years,p90_payback_years,p_feasible,infeasible_scenarios,infeasible_flags,mean_npv_money,p10_npv_money,p50_npv_money,p90_npv_money\n";
    let f = number;
    for d in &a.designs {
        let _ = write!(
            s,
            "{},{},{},{},{},{},{}",
            d.design,
            d.bank,
            f(d.nominal_total_saving_money),
            f(d.nominal_payback_years),
            d.nominal_feasible,
            f(d.mean_total_saving_money),
            f(d.sd_total_saving_money)
        );
        for q in d.quantiles_total_saving_money {
            let _ = write!(s, ",{}", f(q));
        }
        let flags: Vec<String> = d
            .infeasible_by_flag
            .iter()
            .map(|(k, n)| format!("{k}:{n}"))
            .collect();
        let _ = writeln!(
            s,
            ",{},{},{},{},{},{},{},{},{},{},{},{}",
            f(d.cvar_total_saving_money),
            d.p_payback_within_horizon,
            f(d.quantiles_payback_years[0]),
            f(d.quantiles_payback_years[1]),
            f(d.quantiles_payback_years[2]),
            d.p_feasible,
            d.infeasible_scenarios,
            flags.join("|"),
            f(d.mean_npv_money),
            f(d.quantiles_npv_money[0]),
            f(d.quantiles_npv_money[1]),
            f(d.quantiles_npv_money[2])
        );
    }
    s
}

/// `scenarios.csv`: one row per scenario, its parameter values and the followed designs'
/// outcomes.
pub fn scenarios_csv(a: &Analysis) -> String {
    let rep = reported(a);
    let mut s = String::from("scenario");
    for p in &a.params {
        let _ = write!(s, ",{}", p.path);
    }
    for (i, _) in &rep {
        let l = &a.designs[*i].design;
        let _ = write!(
            s,
            ",total_saving_money[{l}],payback_years[{l}],feasible[{l}]"
        );
    }
    s.push('\n');
    let o = &a.outcomes;
    for (k, v) in a.values.iter().enumerate() {
        let _ = write!(s, "{k}");
        for x in v {
            let _ = write!(s, ",{x}");
        }
        for (i, _) in &rep {
            let j = k * o.designs + i;
            // An infeasible scenario never pays back (as in the statistics).
            let p = if o.feasible[j] {
                o.payback_years[j]
            } else {
                f64::INFINITY
            };
            let _ = write!(
                s,
                ",{},{},{}",
                number(o.total_saving_money[j]),
                number(p),
                o.feasible[j]
            );
        }
        s.push('\n');
    }
    s
}

/// A probability as a percentage that never rounds a rare event to 0 % or a near-certain one
/// to 100 %: whole per cent, with one decimal (or "< 0.1 %", "> 99.9 %") near the ends.
fn share(p: f64) -> String {
    let pc = 100.0 * p;
    if p <= 0.0 || p >= 1.0 || (1.0..=99.0).contains(&pc) {
        format!("{pc:.0} %")
    } else if pc < 0.1 {
        "< 0.1 %".into()
    } else if pc > 99.9 {
        "> 99.9 %".into()
    } else {
        format!("{pc:.1} %")
    }
}

/// A CSV number: shortest round-trip text, `inf`/`-inf`/`nan` for non-finite values
/// ([`crate::nonfinite`]).
fn number(v: f64) -> String {
    if v.is_finite() {
        format!("{v}")
    } else {
        crate::nonfinite::text(v).into()
    }
}

/// Marker kind of an uncertainty report folder.
pub const MARKER_KIND: &str = "uncertainty";

/// The uncertainty report folder.
pub const FOLDER: FolderKind = FolderKind::marked(MARKER_KIND, "the uncertainty report");

/// Writes the report folder.
pub fn write(out: &Path, a: &Analysis, command: &str) -> Result<(), UncertaintyError> {
    FOLDER.check(out)?;
    let blocks = blocks(a, command)?;
    let json =
        serde_json::to_string_pretty(a).map_err(|e| UncertaintyError::Problem(e.to_string()))?;
    let contents = Contents::new()
        .doc("RAPS uncertainty", &blocks)
        .file("analysis.json", json)
        .file("designs.csv", designs_csv(a))
        .file("scenarios.csv", scenarios_csv(a));
    folder::write(out, &FOLDER, contents)?;
    Ok(())
}
