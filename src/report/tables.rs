//! The report's tables: the optimal designs per bank in the layout of thesis Tables 4-5 and
//! 4-6, split in two narrow tables (design and costs; fuel and savings) so no cell wraps
//! ([`optima_tables`]); the optimisers against the exhaustive grid ([`optimiser_table`]); and
//! fuel per day against thesis Table 4-7 ([`fuel_table`]). Thesis rows appear only where the
//! thesis covers the day (`with_thesis`).

use super::doc::Table;
use super::format::{delta, money, number, objective, pretty_cycle, years};
use crate::sim::Evaluation;
use crate::study::{CycleStudy, OptResult, Study, thesis};

/// Which half of the optima table.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Half {
    /// Thresholds, bank count and added costs.
    Design,
    /// Fuel costs, savings, payback and J.
    Savings,
}

const DESIGN_HEADER: [&str; 7] = [
    "bank / method",
    "SOC_low %",
    "SOC_high %",
    "banks",
    "initial $",
    "plug-in $",
    "total added $",
];
const SAVINGS_HEADER: [&str; 7] = [
    "bank / method",
    "conv. fuel $",
    "RAPS fuel $",
    "fuel saving $",
    "total saving $",
    "payback years",
    "J $",
];

fn ours(e: &Evaluation, h: Half) -> Vec<String> {
    let c = &e.costs;
    match h {
        Half::Design => vec![
            format!("{:.2}", 100.0 * e.design.soc_low),
            format!("{:.2}", 100.0 * e.design.soc_high),
            format!("{}", e.design.banks),
            money(c.initial),
            money(c.plug_in),
            money(c.total_added),
        ],
        Half::Savings => vec![
            number(c.conventional_fuel, 0),
            number(c.fuel, 0),
            number(c.fuel_saving, 0),
            money(c.total_saving),
            years(c.payback_years),
            objective(e),
        ],
    }
}

fn theirs(t: &thesis::Optimum, h: Half) -> Vec<String> {
    match h {
        Half::Design => vec![
            format!("{:.2}", t.soc_low_pct),
            format!("{:.2}", t.soc_high_pct),
            format!("{}", t.banks),
            money(t.initial),
            money(t.plug_in),
            money(t.total_added),
        ],
        Half::Savings => vec![
            number(t.conventional_fuel, 0),
            number(t.fuel, 0),
            number(t.fuel_saving, 0),
            money(t.total_saving),
            years(t.payback_years),
            money(t.fuel + t.plug_in + t.initial),
        ],
    }
}

fn deltas(e: &Evaluation, t: &thesis::Optimum, h: Half) -> Vec<String> {
    let c = &e.costs;
    match h {
        Half::Design => vec![
            crate::report::format::signed(100.0 * e.design.soc_low - t.soc_low_pct, 2),
            crate::report::format::signed(100.0 * e.design.soc_high - t.soc_high_pct, 2),
            crate::report::format::signed(e.design.banks as f64 - t.banks as f64, 0),
            delta(c.initial, t.initial),
            delta(c.plug_in, t.plug_in),
            delta(c.total_added, t.total_added),
        ],
        Half::Savings => vec![
            delta(c.conventional_fuel, t.conventional_fuel),
            delta(c.fuel, t.fuel),
            delta(c.fuel_saving, t.fuel_saving),
            delta(c.total_saving, t.total_saving),
            delta(c.payback_years, t.payback_years),
            delta(c.objective, t.fuel + t.plug_in + t.initial),
        ],
    }
}

fn optima_half(s: &Study, c: &CycleStudy, h: Half, with_thesis: bool) -> Table {
    let header = match h {
        Half::Design => DESIGN_HEADER,
        Half::Savings => SAVINGS_HEADER,
    };
    let mut t = Table::new(&header, true);
    let th = thesis::optima(&c.cycle).filter(|_| with_thesis);
    for (i, b) in c.banks.iter().enumerate() {
        let name = &s.bank_names[b.bank];
        let ti = thesis::BANKS.iter().position(|n| n == name);
        for (m, (label, r)) in [("GA", &c.ga[i]), ("SA", &c.sa[i])].into_iter().enumerate() {
            t.rows
                .push([vec![format!("**{name}** {label}")], ours(&r.best, h)].concat());
            if let (Some(th), Some(ti)) = (th, ti) {
                let o = &th[ti][m];
                t.rows
                    .push([vec![format!("thesis {label}")], theirs(o, h)].concat());
                t.rows
                    .push([vec!["Δ".to_string()], deltas(&r.best, o, h)].concat());
            }
        }
        t.rows
            .push([vec![format!("{name} grid")], ours(&b.best, h)].concat());
    }
    t
}

/// The optimal designs per bank: (design and added costs, fuel and savings).
pub fn optima_tables(s: &Study, c: &CycleStudy, with_thesis: bool) -> (Table, Table) {
    (
        optima_half(s, c, Half::Design, with_thesis),
        optima_half(s, c, Half::Savings, with_thesis),
    )
}

fn gap(r: &OptResult) -> String {
    format!("{} %", crate::report::format::signed(100.0 * r.gap, 3))
}

/// GA and SA per bank and over all banks against the exhaustive grid.
pub fn optimiser_table(s: &Study, c: &CycleStudy) -> Table {
    let mut t = Table::new(
        &[
            "bank",
            "grid J $",
            "grid designs",
            "GA J $",
            "GA gap",
            "GA evals",
            "SA J $",
            "SA gap",
            "SA evals",
        ],
        true,
    );
    for (i, b) in c.banks.iter().enumerate() {
        t.rows.push(vec![
            s.bank_names[b.bank].clone(),
            objective(&b.best),
            b.designs.to_string(),
            objective(&c.ga[i].best),
            gap(&c.ga[i]),
            c.ga[i].outcome.evaluations.to_string(),
            objective(&c.sa[i].best),
            gap(&c.sa[i]),
            c.sa[i].outcome.evaluations.to_string(),
        ]);
    }
    let best = &c.banks[c.best_bank];
    let named = |r: &OptResult| {
        format!(
            "{} ({})",
            objective(&r.best),
            s.bank_names[r.best.design.bank]
        )
    };
    t.rows.push(vec![
        format!("all banks (best: {})", s.bank_names[best.bank]),
        objective(&best.best),
        c.grid_designs.to_string(),
        named(&c.ga_all),
        gap(&c.ga_all),
        c.ga_all.outcome.evaluations.to_string(),
        named(&c.sa_all),
        gap(&c.sa_all),
        c.sa_all.outcome.evaluations.to_string(),
    ]);
    t
}

/// Fuel per day and over the horizon, conventional and optimal RAPS, per day; with the
/// thesis' Table 4-7 and Δ rows for the days it covers.
pub fn fuel_table(s: &Study) -> Table {
    let mut header = vec![String::new()];
    for c in &s.cycles {
        for what in ["conventional", "optimal RAPS"] {
            header.push(format!("{what}, {}", pretty_cycle(&c.cycle)));
        }
    }
    let days = s.params.economics.horizon_days();
    let with_thesis = |c: &CycleStudy| thesis::mismatch(s, c).is_none();
    let any_thesis = s.cycles.iter().any(with_thesis);
    let mut rows = Vec::new();
    let horizon = format!("fuel, L over {} years", s.params.economics.years);
    for (label, scale, decimals) in [("fuel, L/day", 1.0, 2usize), (horizon.as_str(), days, 0)] {
        let mut ours = vec![label.to_string()];
        let mut theirs = vec!["thesis".to_string()];
        let mut d = vec!["Δ".to_string()];
        for c in &s.cycles {
            let raps = c.banks[c.best_bank].best.fuel_l_per_day;
            let t = thesis::fuel(&c.cycle).filter(|_| with_thesis(c));
            for (k, v) in [c.conventional_fuel_l, raps].into_iter().enumerate() {
                let v = v * scale;
                ours.push(format!("{v:.decimals$}"));
                let tv = t.map(|t| {
                    let pair = if decimals == 2 {
                        t.per_day
                    } else {
                        t.five_years
                    };
                    [pair.0, pair.1][k]
                });
                theirs.push(tv.map_or("—".into(), |x| format!("{x:.decimals$}")));
                d.push(tv.map_or("—".into(), |x| delta(v, x)));
            }
        }
        rows.push(ours);
        if any_thesis {
            rows.push(theirs);
            rows.push(d);
        }
    }
    Table {
        header,
        rows,
        numeric: true,
        text_columns: Vec::new(),
    }
}
