//! "What the conclusion depends on": the gap to the thesis decomposed one assumption at a
//! time ([`crate::study::depends`]): what each factor changes, a waterfall from our default
//! to every thesis-like and permissive setting with each factor alone below it, a table per
//! day, how much the order matters, and the sentence the verdict borrows ([`lever`]).

use super::ReportError;
use super::doc::{Block, Table};
use super::format::{amount, amount_signed, day_phrase, pretty_cycle, years};
use super::plots::Size;
use super::plots::waterfall::{self, WaterfallPanel, WaterfallRow};
use crate::study::depends::{
    CHAIN, Depends, Factor, Kind, ParamChange, Scenario, THESIS_LIKE_STEPS,
};
use crate::study::{CycleStudy, Study, thesis};

/// Anchor of the section's heading.
pub const HEADING: &str = "What the conclusion depends on";

/// A parameter's name and unit in the report.
pub fn param_name(path: &str) -> (&str, &str) {
    match path {
        "vehicle.engine.idle_rpm" => ("idle speed", "rpm"),
        "vehicle.engine.resist_torque_nm" => ("engine resistance T_R", "N·m"),
        "vehicle.engine.willans_e" => ("Willans slope e", ""),
        "vehicle.service_drive.kind" => ("conventional van's reefer drive", ""),
        "vehicle.service_drive.efficiency" => ("reefer drive efficiency η", ""),
        "vehicle.control.idle_shutdown_delay_s" => ("shutdown delay", "s"),
        "vehicle.control.regen_rule" => ("regen rule", ""),
        "vehicle.control.overload_rule" => ("overload rule", ""),
        "vehicle.engine.accessory_power_w" => ("accessory power P_acc", "W"),
        "vehicle.engine.restart_idle_s" => ("restart fuel", "s of idle fuel"),
        "vehicle.engine.gas_exchange_loss_bar" => ("gas-exchange loss p_LG", "bar"),
        "vehicle.driveline.transmission_efficiency" => ("transmission efficiency η_T", ""),
        other => (other, ""),
    }
}

/// A parameter value: numbers with up to four significant digits, names as code.
pub fn value_text(v: &serde_json::Value) -> String {
    match v {
        serde_json::Value::Number(n) => {
            let x = n.as_f64().unwrap_or(f64::NAN);
            let s = format!("{x:.4}");
            let s = s.trim_end_matches('0').trim_end_matches('.');
            if x.abs() >= 100.0 {
                format!("{x:.2}")
                    .trim_end_matches('0')
                    .trim_end_matches('.')
                    .to_string()
            } else {
                s.to_string()
            }
        }
        serde_json::Value::String(s) => format!("`{s}`"),
        other => other.to_string(),
    }
}

/// A change in words: `idle speed 600 → 650 rpm (+8 %)`.
pub fn change_words(c: &ParamChange) -> String {
    let (name, unit) = param_name(&c.path);
    let unit = if unit.is_empty() {
        String::new()
    } else {
        format!(" {unit}")
    };
    let rel = match (c.from.as_f64(), c.to.as_f64()) {
        (Some(a), Some(b)) if a != 0.0 => format!(
            " ({} %)",
            crate::report::format::signed(100.0 * (b - a) / a, 0)
        ),
        _ => String::new(),
    };
    format!(
        "{name} {} → {}{unit}{rel}",
        value_text(&c.from),
        value_text(&c.to)
    )
}

/// What a factor stands for, in one sentence (the list of the section).
fn meaning(f: Factor) -> &'static str {
    match f {
        Factor::IdleFuelRate => {
            "the fuel the engine burns standing still, which stopping the engine saves"
        }
        Factor::EngineEfficiency => {
            "fuel per unit of work everywhere, idling included: a more efficient engine has less to save"
        }
        Factor::ReeferDrive => {
            "how the conventional van powers its reefer, the baseline of the saving: the thesis \
adds the reefer's power to the engine torque with no loss (an engine belt at η = 1); an \
alternator-fed unit takes about twice the reefer's energy from the engine; the RAPS van's \
electric reefer is unchanged"
        }
        Factor::StopDelay { .. } => {
            "the RAPS van idles the first seconds of every stop before the engine stops (a \
driver or controller that waits); the thesis and our default stop at once"
        }
        Factor::RegenWheelOnly => {
            "the thesis' reading of regenerative braking, which leaves the generator torque out \
of the crankshaft balance and so creates energy (docs/model.md §9)"
        }
        Factor::OverloadIgnored => {
            "heavy packs become feasible although the van then cannot carry the hardest launches \
at full load as often as without them (docs/model.md §11)"
        }
        Factor::AnchoredEngine => {
            "the engine fitted to a full-size V8 van's measured idle (DOE/Argonne) and EPA label \
fuel, accessories as a power instead of the thesis' 20 N·m torque: idle and driving fuel each \
anchored rather than fitted to the thesis (docs/model.md §6)"
        }
        Factor::RestartFuel => {
            "every restart of the RAPS van's engine burns about 10 s of idle fuel (Argonne's \
measurement of a warm restart); the thesis and our default count restarts as free, so short \
stops save more than they do (docs/model.md §9)"
        }
        Factor::AlternatorDrive => {
            "the baseline van feeds an electric reefer through its OEM alternator, at the cited \
η = 0.55 × 0.98 (a 14 V alternator at part load and its belt; Remy's white paper): each kWh of \
reefer load costs the engine about 1.9 kWh of shaft work (docs/model.md §9)"
        }
        Factor::SeparateUnit => {
            "the baseline van's reefer is a separate unit with its own small diesel, as on box \
trucks: the van's engine carries no reefer load, and the unit burns 0.60 L/h unloaded plus \
0.325 L per kWh delivered (an estimate for a small truck unit; docs/model.md §9), its litres \
priced and counted for CO₂ as diesel (at the fuel price where the economics give no diesel \
price)"
        }
    }
}

/// The row label of a scenario.
fn label(s: &Scenario) -> String {
    match s.kind {
        Kind::Default => "our default".into(),
        Kind::Alone => {
            let f = s.factors[0];
            format!("{}: {}", f.name(), f.setting())
        }
        Kind::Cumulative => {
            // `\+`: a cell is Markdown, where a leading `+ ` would start a list.
            let f = s.factors[s.factors.len() - 1];
            let mut t = format!("\\+ {}: {}", f.name(), f.setting());
            if s.factors.len() == THESIS_LIKE_STEPS {
                t += " (= thesis-like preset)";
            } else if s.factors.len() == CHAIN.len() {
                t += " (= all)";
            }
            t
        }
    }
}

/// The best design and its thresholds in two table cells (no-break spaces: one line).
pub fn design_cells(s: &Study, e: &crate::sim::Evaluation) -> [String; 2] {
    if !e.feasible {
        return ["none feasible".into(), "—".into()];
    }
    [
        format!(
            "{}\u{a0}×\u{a0}{}",
            e.design.banks, s.bank_names[e.design.bank]
        ),
        format!("{:.2}–{:.2}", e.design.soc_low, e.design.soc_high),
    ]
}

fn pays_words(sc: &Scenario, default: &Scenario) -> String {
    let yes = if sc.pays_back() { "yes" } else { "no" };
    if sc.kind != Kind::Default && sc.pays_back() != default.pays_back() {
        // A no-break space: the cell stays on one line.
        format!("**{yes}**\u{a0}(flips)")
    } else {
        yes.into()
    }
}

/// The table of one day: our default, then `rows`.
fn table(s: &Study, d: &Depends, rows: &[&Scenario]) -> Table {
    let saving = format!("{:.0}-year total saving $", s.params.economics.years);
    let mut t = Table::new(
        &[
            "assumptions",
            "best design",
            "SOC low–high",
            "idle fuel L/h",
            "conv. fuel L/day",
            "RAPS fuel L/day",
            &saving,
            "Δ saving $",
            "net payback years",
            "pays back",
        ],
        true,
    );
    t.text_columns = vec![1, 9];
    let base = d.default.best.costs.total_saving;
    for sc in std::iter::once(&d.default).chain(rows.iter().copied()) {
        let k = &sc.best.costs;
        let [design, window] = design_cells(s, &sc.best);
        t.rows.push(vec![
            label(sc),
            design,
            window,
            format!("{:.2}", sc.idle_fuel_lph),
            format!("{:.2}", sc.conventional_fuel_l),
            format!("{:.2}", sc.best.fuel_l_per_day),
            crate::report::format::number(k.total_saving, 0),
            if sc.kind == Kind::Default {
                "—".into()
            } else {
                crate::report::format::signed(k.total_saving - base, 0)
            },
            years(k.net_payback_years),
            pays_words(sc, &d.default),
        ]);
    }
    t
}

/// The waterfall of every covered day: the chain from our default, then each factor alone.
fn waterfall_figure(s: &Study, days: &[(&CycleStudy, &Depends)]) -> Result<Block, ReportError> {
    let m = s.params.economics.money();
    let panels: Vec<WaterfallPanel> = days
        .iter()
        .map(|(c, d)| {
            let base = d.default.best.costs.total_saving;
            let mut rows = vec![WaterfallRow {
                label: "our default".into(),
                from: 0.0,
                to: base,
                total: true,
                linked: false,
            }];
            let mut prev = base;
            for (i, sc) in d.cumulative.iter().enumerate() {
                let f = sc.factors[sc.factors.len() - 1];
                let v = sc.best.costs.total_saving;
                rows.push(WaterfallRow {
                    label: format!("+ {}", f.name()),
                    from: prev,
                    to: v,
                    total: false,
                    linked: true,
                });
                prev = v;
                if i + 1 == THESIS_LIKE_STEPS || i + 1 == CHAIN.len() {
                    rows.push(WaterfallRow {
                        label: if i + 1 == THESIS_LIKE_STEPS {
                            "= thesis-like preset".into()
                        } else {
                            "= all thesis-like/permissive".into()
                        },
                        from: 0.0,
                        to: v,
                        total: true,
                        linked: false,
                    });
                }
            }
            rows.push(WaterfallRow {
                label: "each alone, from our default:".into(),
                from: f64::NAN,
                to: f64::NAN,
                total: false,
                linked: false,
            });
            for sc in &d.alone {
                let f = sc.factors[0];
                let name = match f {
                    Factor::StopDelay { seconds } => format!("stop delay {seconds:.0} s"),
                    f => f.name().to_string(),
                };
                rows.push(WaterfallRow {
                    label: name,
                    from: base,
                    to: sc.best.costs.total_saving,
                    total: false,
                    linked: false,
                });
            }
            WaterfallPanel {
                title: pretty_cycle(&c.cycle).to_string(),
                rows,
            }
        })
        .collect();
    let n = panels.iter().map(|p| p.rows.len()).max().unwrap_or(1) as u32;
    let years = s.params.economics.years;
    let svg = waterfall::waterfall_panels(
        &format!("Total saving over {years:.0} years of the re-optimised design"),
        &super::plots::desc("Total saving (right of 0: pays back)", m.symbol()),
        &panels,
        &|v| amount_signed(v, m),
        &|v| amount_signed(v, m),
        Size::new(960, 60 + panels.len() as u32 * (100 + 24 * n)),
    )?;
    Ok(Block::Figure {
        file: "depends_waterfall.svg".into(),
        caption: "From our default down the chain of thesis-like and permissive settings (each \
step re-optimises the design with the factors above it), then each factor alone from our \
default. Green raises the saving, red lowers it; the totals are blue."
            .into(),
        svg,
        half: false,
    })
}

/// The factor whose change alone moves the total saving most against the verdict, summed
/// over the covered days: toward paying back where no day pays back, away from it where one
/// does. With each day's scenario for that factor.
pub fn lever(s: &Study) -> Option<(Factor, Vec<(&CycleStudy, &Scenario)>)> {
    let days: Vec<(&CycleStudy, &Depends)> = s
        .cycles
        .iter()
        .filter_map(|c| c.depends.as_ref().map(|d| (c, d)))
        .collect();
    let first = days.first()?.1;
    let pays = days.iter().any(|(_, d)| d.default.pays_back());
    let sign = if pays { -1.0 } else { 1.0 };
    let score = |i: usize| -> f64 {
        days.iter()
            .map(|(_, d)| d.alone[i].best.costs.total_saving - d.default.best.costs.total_saving)
            .sum::<f64>()
            * sign
    };
    let best = (0..first.alone.len()).max_by(|&a, &b| score(a).total_cmp(&score(b)))?;
    (score(best) > 0.0).then(|| {
        (
            first.alone[best].factors[0],
            days.iter().map(|(c, d)| (*c, &d.alone[best])).collect(),
        )
    })
}

/// A scenario's outcome in words: `pays back in 3.8 years (gains $1,734)`.
pub fn outcome_words(s: &Study, sc: &Scenario) -> String {
    let m = s.params.economics.money();
    let k = &sc.best.costs;
    let years = s.params.economics.years;
    if !sc.best.feasible {
        "has no feasible design".into()
    } else if sc.pays_back() {
        format!(
            "pays back in {:.1} years (gains {} over {years:.0} years)",
            k.net_payback_years,
            amount(k.total_saving, m)
        )
    } else if k.net_payback_years.is_finite() && k.net_payback_years > 0.0 {
        format!(
            "still does not pay back (loses {}; net payback {:.1} years)",
            amount(-k.total_saving, m),
            k.net_payback_years
        )
    } else {
        format!("never pays back (loses {})", amount(-k.total_saving, m))
    }
}

/// The setting of a factor in words for the verdict: `the thesis-like idle fuel rate (2.58
/// instead of 1.62 L/h standing with the reefer on: idle speed 650 rpm, engine resistance
/// T_R 30.08 N·m)`. `default` is the day's default scenario.
pub fn setting_words(
    f: Factor,
    sc: &Scenario,
    default: &Scenario,
    econ: &crate::econ::Economics,
) -> String {
    let to: Vec<String> = sc
        .changes
        .iter()
        .map(|c| {
            let (name, unit) = param_name(&c.path);
            let unit = if unit.is_empty() {
                String::new()
            } else {
                format!(" {unit}")
            };
            format!("{name} {}{unit}", value_text(&c.to))
        })
        .collect();
    let (now, was) = (sc.idle_fuel_lph, default.idle_fuel_lph);
    match f {
        Factor::StopDelay { seconds } => format!("a {seconds:.0} s shutdown delay"),
        Factor::RestartFuel => format!(
            "restarts at {:.0} s of idle fuel each",
            crate::study::depends::RESTART_IDLE_S
        ),
        Factor::RegenWheelOnly => "the `wheel_only` regen rule".into(),
        Factor::AlternatorDrive => format!(
            "the baseline van's reefer fed through its alternator at the cited η = {} ({now:.2} \
instead of {was:.2} L/h standing with the reefer on)",
            crate::vehicle::ServiceDriveKind::Alternator.default_efficiency()
        ),
        Factor::SeparateUnit => format!(
            "the baseline van's reefer run by a separate unit burning its own diesel ({now:.2} \
instead of {was:.2} L/h standing with the reefer on, the unit's included; its litres at {})",
            match econ.diesel_price_per_l {
                Some(p) => format!(
                    "the diesel price, {}",
                    super::format::per_l(p, econ.money())
                ),
                None => "the van's fuel price, as the economics give no diesel price".into(),
            }
        ),
        Factor::OverloadIgnored => "overload ignored".into(),
        Factor::AnchoredEngine => format!(
            "the engine anchored to measured idle and EPA fuel ({now:.2} instead of {was:.2} L/h \
standing with the reefer on: {})",
            to.join(", ")
        ),
        Factor::IdleFuelRate => format!(
            "the thesis-like idle fuel rate ({now:.2} instead of {was:.2} L/h standing with the \
reefer on: {})",
            to.join(", ")
        ),
        f => format!("the thesis-like {} ({})", f.name(), to.join(", ")),
    }
}

/// The section.
// long: the section's text in the order it prints.
pub fn section(s: &Study) -> Result<Vec<Block>, ReportError> {
    let mut b = vec![Block::Heading(2, HEADING.into())];
    let days: Vec<(&CycleStudy, &Depends)> = s
        .cycles
        .iter()
        .filter_map(|c| c.depends.as_ref().map(|d| (c, d)))
        .collect();
    let missing: Vec<String> = s
        .cycles
        .iter()
        .filter(|c| c.depends.is_none())
        .map(|c| match thesis::mismatch(s, c) {
            Some(why) => format!("the {}: {why}", day_phrase(&c.cycle)),
            None => format!("the {}: left out (`--no-depends`)", day_phrase(&c.cycle)),
        })
        .collect();
    if !missing.is_empty() {
        b.push(Block::Note(format!(
            "Not computed for {}. The decomposition changes our default toward the thesis' \
assumptions, so it needs a day the thesis covers, with its six banks, the default parameters \
and the 1100 W reefer.",
            missing.join("; ")
        )));
    }
    let Some((_, first)) = days.first() else {
        return Ok(b);
    };
    b.push(Block::Paragraph(
        "Our verdict rests on assumptions that the thesis does not state or makes differently. \
Each is changed below on its own from our default, and then added one after another from our \
default to every thesis-like and permissive setting; each time the design is **re-optimised** \
(the best design under the changed assumption, not our optimum re-priced). The factors and \
what they change:"
            .into(),
    ));
    // One item per factor name (the stop delays together).
    let mut items: Vec<(&str, Vec<String>, Vec<String>, Factor)> = Vec::new();
    for sc in &first.alone {
        let f = sc.factors[0];
        match items.iter_mut().find(|i| i.0 == f.name()) {
            Some(i) => {
                // Another setting of the same parameters: only its values.
                i.1.push(f.setting());
                for (w, c) in i.2.iter_mut().zip(&sc.changes) {
                    let (_, unit) = param_name(&c.path);
                    let v = value_text(&c.to);
                    match w.strip_suffix(&format!(" {unit}")) {
                        Some(head) if !unit.is_empty() => *w = format!("{head} or {v} {unit}"),
                        _ => *w = format!("{w} or {v}"),
                    }
                }
            }
            None => {
                let what = sc.changes.iter().map(change_words).collect();
                items.push((f.name(), vec![f.setting()], what, f))
            }
        }
    }
    let items: Vec<String> = items
        .into_iter()
        .map(|(name, settings, what, f)| {
            format!(
                "**{name}** ({}): {}; {}.",
                settings.join(", "),
                what.join("; "),
                meaning(f)
            )
        })
        .collect();
    b.push(Block::List(items));
    let idle = |sc: &Scenario| sc.idle_fuel_lph;
    let searches = first.alone.len() + first.cumulative.len();
    b.push(Block::Paragraph(format!(
        "With the 1100 W reefer on, the conventional van idles at {:.2} L/h by our default, \
{:.2} L/h with the thesis-like idle speed and engine resistance, and {:.2} L/h with the whole \
thesis-like preset. How each day was re-optimised: the study's own grid ({} SOC steps, every \
bank and bank count) first thinned to one threshold in {}, then refined around each bank's \
best (±{} steps, ±{} bank) until it stops moving — about {} designs a re-optimisation instead \
of the grid's {}, {} in all over the {} re-optimisations of the day, {:.0} s. On our default \
assumptions this search finds {} on {}. (GA and SA would need as many evaluations as the \
grid; the thinned grid is deterministic and checked.)",
        idle(&first.default),
        idle(&first.alone[0]),
        idle(first.thesis_like()),
        s.config.soc_step,
        first.search.coarse,
        first.search.window,
        first.search.window_banks,
        first.designs / searches as u64,
        first.default.designs,
        first.designs,
        searches,
        days.iter().map(|(_, d)| d.seconds).sum::<f64>() / days.len() as f64,
        if days
            .iter()
            .all(|(_, d)| d.check.design == d.default.best.design)
        {
            "the exhaustive optimum itself".to_string()
        } else {
            let worst = days
                .iter()
                .map(|(_, d)| {
                    (d.check.costs.objective - d.default.best.costs.objective)
                        / d.default.best.costs.objective
                })
                .fold(0.0, f64::max);
            format!(
                "a design within {:.3} % of the exhaustive optimum's J",
                100.0 * worst
            )
        },
        match days.len() {
            1 => format!("the {}", day_phrase(&days[0].0.cycle)),
            2 => "both days".into(),
            n => format!("all {n} days"),
        },
    )));
    b.push(waterfall_figure(s, &days)?);
    for (c, d) in &days {
        b.push(Block::Heading(3, pretty_cycle(&c.cycle).to_string()));
        let alone: Vec<&Scenario> = d.alone.iter().collect();
        let chain: Vec<&Scenario> = d.cumulative.iter().collect();
        b.push(Block::Paragraph("One at a time from our default:".into()));
        b.push(Block::Table(table(s, d, &alone)));
        b.push(Block::Paragraph(
            "Added one after another (each row adds its factor to those above it):".into(),
        ));
        b.push(Block::Table(table(s, d, &chain)));
        b.push(Block::Paragraph(order_words(s, c, d)));
    }
    Ok(b)
}

/// How much the order matters on a day: the chain factors' effects alone against their
/// cumulative steps.
fn order_words(s: &Study, c: &CycleStudy, d: &Depends) -> String {
    let m = s.params.economics.money();
    let base = d.default.best.costs.total_saving;
    let alone_sum: f64 = d.alone[..CHAIN.len()]
        .iter()
        .map(|sc| sc.best.costs.total_saving - base)
        .sum();
    let total = d.cumulative[CHAIN.len() - 1].best.costs.total_saving - base;
    // The factor whose step in the chain differs most from its effect alone.
    let mut prev = base;
    let mut worst: Option<(Factor, f64, f64)> = None;
    for (i, sc) in d.cumulative.iter().enumerate() {
        let step = sc.best.costs.total_saving - prev;
        prev = sc.best.costs.total_saving;
        let alone = d.alone[i].best.costs.total_saving - base;
        if worst.is_none_or(|(_, a, st)| (step - alone).abs() > (st - a).abs()) {
            worst = Some((CHAIN[i], alone, step));
        }
    }
    let mut t = format!(
        "**Order matters** on the {}: alone, the {} chain factors change the saving by {} in \
all; one after another, by {}.",
        day_phrase(&c.cycle),
        CHAIN.len(),
        amount_signed(alone_sum, m),
        amount_signed(total, m)
    );
    if let Some((f, alone, step)) = worst {
        t += &format!(
            " The largest difference is the {}: {} alone, {} after the factors above it.",
            f.name(),
            amount_signed(alone, m),
            amount_signed(step, m)
        );
    }
    let delays: Vec<String> = d
        .alone
        .iter()
        .filter_map(|sc| match sc.factors[0] {
            Factor::StopDelay { seconds } => Some(format!(
                "{seconds:.0} s costs {}",
                amount(base - sc.best.costs.total_saving, m)
            )),
            _ => None,
        })
        .collect();
    if !delays.is_empty() {
        t += &format!(
            " A shutdown delay works against the RAPS: waiting {} of the {:.0}-year saving.",
            delays.join(", waiting "),
            s.params.economics.years
        );
    }
    t
}
