//! "The thesis-like parameter set beside the default": what the calibrated preset changes
//! and within which bounds, its residuals against Table 4-7 recomputed with the model that
//! writes the report, the study's headline numbers under it, and why no defensible set
//! matches all four Table 4-7 numbers ([`section`]).

use super::depends::{HEADING as DEPENDS, design_cells, param_name, value_text};
use super::doc::{Block, Table, slug};
use super::format::{amount, day_phrase, pretty_cycle, years};
use crate::study::thesis_like::{ThesisLikeDay, ThesisLikeSet};
use crate::study::{CycleStudy, Study};

/// Anchor of the section's heading.
pub const HEADING: &str = "The thesis-like parameter set beside the default";

/// The residual tolerance the calibration aimed at (relative).
const WITHIN: f64 = 0.03;

fn pct(x: f64) -> String {
    format!("{} %", crate::report::format::signed(100.0 * x, 1))
}

/// The parameter table: default, thesis-like, change and the calibration's bounds.
fn params_table(t: &ThesisLikeSet) -> Table {
    let mut tab = Table::new(
        &[
            "parameter",
            "default",
            "thesis-like",
            "change",
            "bounds of the fit",
            "at a bound",
        ],
        true,
    );
    tab.text_columns = vec![5];
    for c in &t.changes {
        let fit = t.fitted.iter().find(|f| f.path == c.path);
        let (name, unit) = param_name(&c.path);
        let name = if unit.is_empty() {
            name.to_string()
        } else {
            format!("{name}, {unit}")
        };
        let rel = match (c.from.as_f64(), c.to.as_f64()) {
            (Some(a), Some(b)) if a != 0.0 => format!(
                "{} %",
                crate::report::format::signed(100.0 * (b - a) / a, 0)
            ),
            _ => "—".into(),
        };
        tab.rows.push(vec![
            format!("{name} (`{}`)", c.path),
            value_text(&c.from),
            value_text(&c.to),
            rel,
            fit.map_or("—".into(), |f| format!("{}–{}", f.lower, f.upper)),
            fit.and_then(|f| f.remark.as_deref())
                .map_or("no".into(), |r| r.to_lowercase().replace("at ", "")),
        ]);
    }
    tab
}

/// The four Table 4-7 fuels, the thesis' against both models.
fn fuel_table(s: &Study, days: &[(&CycleStudy, &ThesisLikeDay)]) -> Table {
    let mut t = Table::new(
        &[
            "Table 4-7 fuel",
            "thesis L/day",
            "default model L/day",
            "Δ",
            "thesis-like L/day",
            "Δ",
        ],
        true,
    );
    let d = |a: f64, b: f64| pct((a - b) / b);
    for (c, tl) in days {
        t.rows.push(vec![
            format!("conventional, {}", pretty_cycle(&c.cycle)),
            format!("{:.2}", tl.thesis_fuel_l.0),
            format!("{:.2}", tl.conventional_fuel_l.0),
            d(tl.conventional_fuel_l.0, tl.thesis_fuel_l.0),
            format!("{:.2}", tl.conventional_fuel_l.1),
            d(tl.conventional_fuel_l.1, tl.thesis_fuel_l.0),
        ]);
        let td = &tl.thesis_design;
        t.rows.push(vec![
            format!(
                "optimal RAPS ({}\u{a0}×\u{a0}{} {:.2}–{:.2}), {}",
                td.banks,
                s.bank_names[td.bank],
                td.soc_low,
                td.soc_high,
                pretty_cycle(&c.cycle)
            ),
            format!("{:.2}", tl.thesis_fuel_l.1),
            format!("{:.2}", tl.thesis_design_fuel_l.0),
            d(tl.thesis_design_fuel_l.0, tl.thesis_fuel_l.1),
            format!("{:.2}", tl.thesis_design_fuel_l.1),
            d(tl.thesis_design_fuel_l.1, tl.thesis_fuel_l.1),
        ]);
    }
    t
}

/// The study's headline per day under both parameter sets (where it was re-optimised).
fn headline_table(s: &Study) -> Option<Table> {
    let saving = format!("{:.0}-year total saving $", s.params.economics.years);
    let mut t = Table::new(
        &[
            "day",
            "parameters",
            "best design",
            "SOC low–high",
            "fuel saved L/day",
            &saving,
            "net payback years",
        ],
        true,
    );
    t.text_columns = vec![1, 2];
    for c in &s.cycles {
        let Some(d) = &c.depends else { continue };
        for (which, sc) in [("default", &d.default), ("thesis-like", d.thesis_like())] {
            let e = &sc.best;
            let [design, window] = design_cells(s, e);
            t.rows.push(vec![
                pretty_cycle(&c.cycle).to_string(),
                which.into(),
                design,
                window,
                format!("{:.2}", e.conventional_fuel_l_per_day - e.fuel_l_per_day),
                crate::report::format::number(e.costs.total_saving, 0),
                years(e.costs.net_payback_years),
            ]);
        }
    }
    (!t.rows.is_empty()).then_some(t)
}

/// Why no defensible set matches Table 4-7, from the recomputed numbers.
fn honesty(t: &ThesisLikeSet, days: &[(&CycleStudy, &ThesisLikeDay)]) -> String {
    let mut worst: Option<(f64, String)> = None;
    for (c, tl) in days {
        let (conv, raps) = tl.residuals();
        for (r, what) in [(conv, "conventional"), (raps, "optimal RAPS")] {
            if worst.as_ref().is_none_or(|(w, _)| r.abs() > w.abs()) {
                worst = Some((r, format!("the {}'s {what} fuel", day_phrase(&c.cycle))));
            }
        }
    }
    let Some((w, where_)) = worst else {
        return String::new();
    };
    let bound: Vec<String> = t
        .fitted
        .iter()
        .filter_map(|f| {
            let r = f.remark.as_ref()?;
            Some(format!(
                "{} sits at {} ({})",
                param_name(&f.path).0,
                f.value,
                r.to_lowercase()
            ))
        })
        .collect();
    let mut text = if w.abs() > WITHIN {
        format!(
            "**No defensible parameter set matches all four Table 4-7 numbers within {:.0} %.** \
This one is the closest the calibration found within its bounds; its largest residual is \
{} on {where_}",
            100.0 * WITHIN,
            pct(w)
        )
    } else {
        format!(
            "All four Table 4-7 numbers are matched within {:.0} % (largest residual {} on \
{where_})",
            100.0 * WITHIN,
            pct(w)
        )
    };
    if !bound.is_empty() {
        text += &format!(
            ", and {} — where the thesis pulls past what we call defensible",
            bound.join(" and ")
        );
    }
    text += ".";
    // The day whose saving stopping the engine cannot cover.
    for (c, tl) in days {
        let (stop_tl, saving) = (tl.stop_fuel_l.1, tl.thesis_saving_l());
        if saving > stop_tl {
            text += &format!(
                " The reason is the {day}: the thesis saves {saving:.2} L/day there, but the \
thesis-like conventional van burns only {stop_tl:.2} L/day in its {:.0} s at stops — and \
stopping the engine at stops is most of what a RAPS saves (the rest is the reefer's energy \
moved off the engine and regen). The thesis' saving would need {:.1} L/h of idle fuel on that \
day, against the {:.2} L/h of the thesis-like preset (with the reefer), so the fit trades the \
{day}'s conventional fuel (too low) against its RAPS fuel.",
                tl.stopped_s,
                tl.implied_idle_lph(),
                t.idle_lph_reefer.1,
                day = day_phrase(&c.cycle),
            );
            let others: Vec<String> = days
                .iter()
                .filter(|(o, _)| o.cycle != c.cycle)
                .map(|(o, otl)| {
                    format!(
                        "{:.1} L/h on the {}",
                        otl.implied_idle_lph(),
                        day_phrase(&o.cycle)
                    )
                })
                .collect();
            if !others.is_empty() {
                text += &format!(
                    " Read the same way, the thesis' saving needs {}.",
                    others.join(" and ")
                );
            }
            break;
        }
    }
    text
}

/// The section (empty when the thesis covers no day).
pub fn section(s: &Study) -> Vec<Block> {
    let m = s.params.economics.money();
    let Some(t) = &s.thesis_like else {
        return Vec::new();
    };
    let days: Vec<(&CycleStudy, &ThesisLikeDay)> = s
        .cycles
        .iter()
        .filter_map(|c| c.thesis_like.as_ref().map(|t| (c, t)))
        .collect();
    let mut b = vec![
        Block::Heading(2, HEADING.into()),
        Block::Paragraph(format!(
            "`src/presets/thesis_like.toml` is our default van calibrated \
(`scripts/calibrate-thesis-like.sh`, `raps calibrate`) to the thesis' Table 4-7 fuels and to \
the idle rate its savings imply; run it with `--vehicle thesis_like`. It changes {} \
parameters, each within bounds we call defensible (from the preset's header):",
            t.changes.len()
        )),
        Block::Table(params_table(t)),
        Block::Paragraph(format!(
            "The conventional van then idles at {:.2} L/h with the {:.0} W reefer on instead of \
{:.2} L/h ({:.2} instead of {:.2} L/h without it). The four Table 4-7 fuels recomputed with both \
parameter sets (the optimal RAPS rows at the thesis' own optimal design):",
            t.idle_lph_reefer.1,
            t.reefer_w,
            t.idle_lph_reefer.0,
            t.idle_lph_bare.1,
            t.idle_lph_bare.0,
        )),
        Block::Table(fuel_table(s, &days)),
        Block::Paragraph(honesty(t, &days)),
    ];
    match headline_table(s) {
        Some(h) => {
            b.push(Block::Paragraph(format!(
                "The study under the thesis-like preset (the design re-optimised as in \
[{DEPENDS}](#{})):",
                slug(DEPENDS)
            )));
            b.push(Block::Table(h));
            let words: Vec<String> = s
                .cycles
                .iter()
                .filter_map(|c| {
                    let d = c.depends.as_ref()?;
                    let sc = d.thesis_like();
                    Some(format!(
                        "{} on the {}",
                        if sc.pays_back() {
                            format!("pays back in {:.1} years", sc.best.costs.net_payback_years)
                        } else {
                            format!(
                                "does not pay back (loses {})",
                                amount(-sc.best.costs.total_saving, m)
                            )
                        },
                        day_phrase(&c.cycle)
                    ))
                })
                .collect();
            b.push(Block::Paragraph(format!(
                "With the thesis-like preset the best design {}.",
                words.join(" and ")
            )));
        }
        None => b.push(Block::Note(
            "The study was not re-optimised under the thesis-like preset (`--no-depends`).".into(),
        )),
    }
    b
}
