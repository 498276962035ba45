//! The report's opening: the verdict in plain words ([`verdict`]), a table of each day at a
//! glance ([`glance_table`]) and the headline chart of each bank's 5-year saving against the
//! thesis ([`headline_figure`]).
//!
//! "Pays back" means a positive total saving over the horizon, i.e. fuel saved is worth more
//! than the batteries, accessories, generator and plug-in electricity together; the matching
//! payback time is the net one (initial cost over the yearly fuel saving less plug-in cost),
//! and the break-even fuel price is [`crate::study::break_even_fuel_price`]. The best design
//! of a day is its exhaustive grid optimum: it has the lowest J, hence the largest total
//! saving, of all feasible designs on the grid, so if it does not pay back, none does.

use super::ReportError;
use super::doc::{Block, Table};
use super::format::{
    Money, amount, amount_signed, day_phrase, design_words, in_currency, number, per_kwh, per_l,
    pretty_cycle, years,
};
use super::plots::{self, BarGroup, BarPanel, Size};
use crate::sim::Evaluation;
use crate::study::{CycleStudy, Study, break_even_fuel_price, thesis};

/// The best design of a day and what it is worth.
struct Day<'a> {
    c: &'a CycleStudy,
    best: &'a Evaluation,
    bank: &'a str,
    pays: bool,
    /// Fuel price at which the best design breaks even, $/L.
    break_even: Option<f64>,
}

fn days(s: &Study) -> Vec<Day<'_>> {
    s.cycles
        .iter()
        .map(|c| {
            let best = &c.banks[c.best_bank].best;
            Day {
                c,
                best,
                bank: &s.bank_names[best.design.bank],
                pays: best.feasible && best.costs.total_saving > 0.0,
                break_even: break_even_fuel_price(best, &s.params.economics),
            }
        })
        .collect()
}

/// "on either day", "on the general day", "on any of the 3 days".
fn on_days(n: usize, only: Option<&str>) -> String {
    match (n, only) {
        (_, Some(name)) => format!("on the {}", day_phrase(name)),
        (2, None) => "on either day".into(),
        (_, None) => format!("on any of the {n} days"),
    }
}

/// The lead sentence over all days.
fn lead(s: &Study, days: &[Day<'_>]) -> String {
    let m = s.params.economics.money();
    let e = &s.params.economics;
    let prices = format!(
        "Under these prices ({} fuel, {} electricity, {m})",
        per_l(e.fuel_price_per_l, m),
        per_kwh(e.electricity_price_per_kwh, m),
    );
    let horizon = format!("{:.0}-year horizon", e.years);
    let paying: Vec<&Day> = days.iter().filter(|d| d.pays).collect();
    let name = |d: &Day| day_phrase(&d.c.cycle);
    let only = (days.len() == 1).then(|| days[0].c.cycle.as_str());
    if paying.is_empty() {
        let mut t = format!(
            "{prices} **no design pays back within the {horizon} {}**",
            on_days(days.len(), only)
        );
        let evens: Vec<String> = days
            .iter()
            .filter_map(|d| d.break_even.map(|p| (d, p)))
            .map(|(d, p)| {
                if days.len() == 1 {
                    per_l(p, m)
                } else {
                    format!("{} ({})", per_l(p, m), name(d))
                }
            })
            .collect();
        if !evens.is_empty() {
            t += &format!(
                "; the best design{} would break even at a fuel price of {}",
                if evens.len() > 1 { "s" } else { "" },
                evens.join(" and ")
            );
        }
        t + "."
    } else if paying.len() == days.len() {
        format!(
            "{prices} **a RAPS pays back within the {horizon} {}**: the best design gains {} over the horizon.",
            if days.len() == 1 {
                on_days(1, only)
            } else {
                "on every day".into()
            },
            days.iter()
                .map(|d| if days.len() == 1 {
                    amount(d.best.costs.total_saving, m)
                } else {
                    format!("{} ({})", amount(d.best.costs.total_saving, m), name(d))
                })
                .collect::<Vec<_>>()
                .join(" and ")
        )
    } else {
        format!(
            "{prices} **a RAPS pays back within the {horizon} only on the {}**.",
            paying
                .iter()
                .map(|d| name(d))
                .collect::<Vec<_>>()
                .join(" and the ")
        )
    }
}

/// One day in words: the best design, its cost, yearly saving, payback and break-even.
fn day_words(s: &Study, d: &Day<'_>) -> String {
    let m = s.params.economics.money();
    let e = &s.params.economics;
    let name = pretty_cycle(&d.c.cycle);
    let head = format!(
        "**{name}** ({:.0} km, {:.1} h)",
        d.c.distance_km,
        d.c.duration_s / 3600.0
    );
    if !d.best.feasible {
        return format!("{head}: no design on the grid is feasible.");
    }
    let k = &d.best.costs;
    let yearly = (k.fuel_saving - k.plug_in) / e.years;
    let saved_l = d.best.conventional_fuel_l_per_day - d.best.fuel_l_per_day;
    let mut t = format!(
        "{head}: the best design, {}, costs {} and saves {:.2} L of fuel a day, {} a year net of \
plug-in electricity",
        design_words(d.best, d.bank),
        amount(k.initial, m),
        saved_l,
        amount(yearly, m)
    );
    if yearly > 0.0 {
        t += &format!(
            ": it returns its cost in {:.1} years and {} {} over the {:.0} years.",
            k.net_payback_years,
            if k.total_saving >= 0.0 {
                "gains"
            } else {
                "loses"
            },
            amount(k.total_saving.abs(), m),
            e.years
        );
    } else {
        t += ": it never returns its cost.";
    }
    match d.break_even {
        Some(p) if d.pays => {
            t += &format!(
                " It keeps paying back down to a fuel price of {}.",
                per_l(p, m)
            )
        }
        Some(p) => t += &format!(" It would pay back at a fuel price above {}.", per_l(p, m)),
        None => t += " It saves no fuel, so no fuel price makes it pay.",
    }
    if let (Some(b), Some(p)) = (&d.c.cheapest_break_even, d.break_even)
        && b.fuel_price_money_per_l < p - 0.005
    {
        t += &format!(
            " The design that breaks even at the lowest fuel price is {}, at {}.",
            design_words(&b.design, &s.bank_names[b.design.design.bank]),
            per_l(b.fuel_price_money_per_l, m)
        );
    }
    t
}

/// The thesis' best design of a day and its 5-year saving, in words.
fn thesis_words(c: &CycleStudy, m: Money) -> Option<String> {
    let (bank, saving) = thesis::BANKS
        .iter()
        .filter_map(|b| Some((*b, thesis::best_total_saving(&c.cycle, b)?)))
        .max_by(|a, b| a.1.total_cmp(&b.1))?;
    Some(format!(
        "{} ({}, {bank})",
        amount(saving, m),
        day_phrase(&c.cycle)
    ))
}

/// Which assumption would change the answer most ([`super::depends::lever`]), in one
/// sentence; `None` without a decomposition.
pub fn lever_sentence(s: &Study) -> Option<String> {
    use super::depends::{HEADING, lever, outcome_words, setting_words};
    let (f, days) = lever(s)?;
    let per_day: Vec<String> = days
        .iter()
        .map(|(c, sc)| {
            if days.len() == 1 {
                outcome_words(s, sc)
            } else {
                format!("on the {} {}", day_phrase(&c.cycle), outcome_words(s, sc))
            }
        })
        .collect();
    let default = &days[0].0.depends.as_ref()?.default;
    Some(format!(
        "The conclusion hangs mostly on the {}: with {}, the best design {} (see \
[{}](#{})).",
        f.name(),
        setting_words(f, days[0].1, default, &s.params.economics),
        per_day.join(" and "),
        HEADING.to_lowercase(),
        super::doc::slug(HEADING)
    ))
}

/// The verdict: a framed lead sentence, one bullet per day, and which assumption would
/// change the answer most.
pub fn verdict(s: &Study) -> Block {
    let days = days(s);
    let mut md = lead(s, &days) + "\n\n";
    for d in &days {
        md += &format!("- {}\n", day_words(s, d));
    }
    let thesis: Vec<String> = s
        .cycles
        .iter()
        .filter(|c| thesis::mismatch(s, c).is_none())
        .filter_map(|c| thesis_words(c, s.params.economics.money()))
        .collect();
    if !thesis.is_empty() {
        md += &format!(
            "\nThe thesis' best designs save {} over the horizon; our model saves less fuel \
(see [why our numbers differ](#why-our-numbers-differ-from-the-thesis)).\n",
            thesis.join(" and ")
        );
    }
    if let Some(l) = lever_sentence(s) {
        md += &format!("\n{l}\n");
    }
    Block::Callout(md)
}

/// Each day at a glance: conventional fuel, the best design and what it is worth.
pub fn glance_table(s: &Study) -> Table {
    let m = s.params.economics.money();
    let saving = format!(
        "{:.0}-year total saving {}",
        s.params.economics.years,
        m.symbol()
    );
    let mut t = Table::new(
        &[
            "day",
            "conventional fuel L/day",
            "best design",
            "SOC low–high",
            "RAPS fuel L/day",
            &in_currency("initial cost $", m),
            &saving,
            "net payback years",
            &in_currency("break-even fuel $/L", m),
        ],
        true,
    );
    t.text_columns = vec![2];
    for d in days(s) {
        let k = &d.best.costs;
        let (design, window) = if d.best.feasible {
            (
                // No-break spaces: the design stays on one line.
                format!("{}\u{a0}×\u{a0}{}", d.best.design.banks, d.bank),
                format!("{:.2}–{:.2}", d.best.design.soc_low, d.best.design.soc_high),
            )
        } else {
            ("none feasible".into(), "—".into())
        };
        t.rows.push(vec![
            pretty_cycle(&d.c.cycle).to_string(),
            format!("{:.2}", d.c.conventional_fuel_l),
            design,
            window,
            format!("{:.2}", d.best.fuel_l_per_day),
            number(k.initial, 0),
            number(k.total_saving, 0),
            years(k.net_payback_years),
            d.break_even.map_or("—".into(), |p| format!("{p:.2}")),
        ]);
    }
    t
}

/// The headline chart: per day, each bank's best 5-year total saving, ours beside the
/// thesis' (where the thesis covers the day).
pub fn headline_figure(s: &Study) -> Result<Block, ReportError> {
    let m = s.params.economics.money();
    let panels: Vec<BarPanel> = s
        .cycles
        .iter()
        .map(|c| {
            let names: Vec<&str> = c
                .banks
                .iter()
                .map(|b| s.bank_names[b.bank].as_str())
                .collect();
            let mut groups = vec![BarGroup {
                label: "raps (grid optimum)".into(),
                values: c
                    .banks
                    .iter()
                    .map(|b| b.best.feasible.then_some(b.best.costs.total_saving))
                    .collect(),
            }];
            if thesis::mismatch(s, c).is_none() {
                groups.push(BarGroup {
                    label: "thesis (better of GA and SA)".into(),
                    values: names
                        .iter()
                        .map(|n| thesis::best_total_saving(&c.cycle, n))
                        .collect(),
                });
            }
            BarPanel {
                title: pretty_cycle(&c.cycle).to_string(),
                categories: c
                    .banks
                    .iter()
                    .zip(&names)
                    .map(|(b, n)| {
                        if b.best.feasible {
                            format!("{n} ×{}", b.best.design.banks)
                        } else {
                            format!("{n} (none feasible)")
                        }
                    })
                    .collect(),
                groups,
            }
        })
        .collect();
    let title = format!(
        "Total saving over {:.0} years of each bank's best design (> 0: pays back)",
        s.params.economics.years
    );
    let svg = plots::bar_panels(
        &title,
        &plots::desc("Total saving", m.symbol()),
        &panels,
        &|v| amount_signed(v, m),
        Size::new(
            900,
            120 + 48 * panels.iter().map(|p| p.categories.len()).max().unwrap_or(1) as u32,
        ),
    )?;
    Ok(Block::Figure {
        file: "headline_saving.svg".into(),
        caption: format!(
            "Saving = value of the fuel saved at {} − (batteries with tax, accessories, \
generator, plug-in electricity); a bar right of zero pays back within the horizon. ×n: the \
bank count of our optimum.",
            per_l(s.params.economics.fuel_price_per_l, m)
        ),
        svg,
        half: false,
    })
}
