//! The fleet report's "Which shutdown delay to set" ([`section`]): when `fleet run
//! --shutdown-delays` searched them ([`crate::fleet::analysis::delay`]), one sentence on what
//! the delays change and one table of each vehicle entry's optimum cost at every delay, its
//! own and the one to set.

use super::verdict::entry_name;
use crate::fleet::analysis::FleetStudy;
use crate::fleet::analysis::delay::FleetDelays;
use crate::fleet::analysis::vehicle::DesignSummary;
use crate::optim::Objective;
use crate::report::doc::{Block, Table};
use crate::report::format::{amount, number};

/// The section's heading.
pub const HEADING: &str = "Which shutdown delay to set";

fn seconds(d: f64) -> String {
    format!("{} s", number(d, if d.fract() == 0.0 { 0 } else { 1 }))
}

/// Every delay any vehicle was evaluated at, rising.
fn columns(d: &FleetDelays) -> Vec<f64> {
    let mut all: Vec<f64> = d
        .vehicles
        .iter()
        .flat_map(|v| v.rows.iter().map(|r| r.delay_s))
        .collect();
    all.sort_by(f64::total_cmp);
    all.dedup();
    all
}

/// The sentence: how many entries move off their own delay, and what that gains.
fn answer(s: &FleetStudy, d: &FleetDelays) -> String {
    let m = s.currency;
    let moved: Vec<_> = d
        .vehicles
        .iter()
        .filter(|v| v.chosen_delay_s != v.own_delay_s)
        .collect();
    let gain: f64 = moved
        .iter()
        .filter_map(|v| {
            let own = v.own()?.best.as_ref().filter(|b| b.feasible)?;
            let chosen = v.chosen()?.best.as_ref()?;
            Some(own.rank_cost() - chosen.rank_cost())
        })
        .sum();
    let tried = columns(d)
        .iter()
        .map(|x| seconds(*x))
        .collect::<Vec<_>>()
        .join(", ");
    let head = format!(
        "Each vehicle's optimum was found at idle shutdown delays of {tried} \
(`vehicle.control.idle_shutdown_delay_s`; each vehicle's own among them, {} design-days in {} s), \
and the rest of this report is at the delay each vehicle is set to: the best optimum (the \
objective's ranking, feasible first), the shorter delay on a tie.",
        number(d.design_days as f64, 0),
        number(d.seconds, 1)
    );
    if moved.is_empty() {
        format!("{head} Every vehicle is best at its own delay.")
    } else {
        format!(
            "{head} {} of {} vehicle entries are best at another delay than their own, which \
{} their optima by {} in all over the horizon.",
            moved.len(),
            d.vehicles.len(),
            match s.config.objective {
                Objective::J => "lowers the J of",
                Objective::Npv => "raises the NPV of",
            },
            amount(gain, m)
        )
    }
}

/// What the optimum is ranked by, as the table shows it: J, or the NPV itself.
fn ranked(b: &DesignSummary) -> f64 {
    match b.objective {
        Objective::J => b.cost_money,
        Objective::Npv => b.npv_money,
    }
}

/// The table: a row per vehicle entry, its own and chosen delay and its optimum's cost at
/// each delay (`—`: no feasible design there; blank: not tried on it).
fn table(s: &FleetStudy, d: &FleetDelays) -> Table {
    let m = s.currency;
    let cols = columns(d);
    let mut head: Vec<String> = vec!["vehicle".into(), "own".into(), "set to".into()];
    head.extend(
        cols.iter()
            .map(|c| format!("J {} at {}", m.symbol(), seconds(*c))),
    );
    let refs: Vec<&str> = head.iter().map(|h| h.as_str()).collect();
    let mut t = Table::new(&refs, true);
    for (v, vd) in d.vehicles.iter().enumerate() {
        let name = s.vehicles.get(v).map_or_else(|| vd.id.clone(), entry_name);
        let mut row = vec![name, seconds(vd.own_delay_s), seconds(vd.chosen_delay_s)];
        for c in &cols {
            // Blank: not tried on this vehicle (another's own delay); `—`: nothing feasible.
            let cell = match vd.rows.iter().find(|r| r.delay_s == *c) {
                None => String::new(),
                Some(r) => r
                    .best
                    .as_ref()
                    .filter(|b| b.feasible)
                    .map_or("—".to_string(), |b| amount(ranked(b), m)),
            };
            row.push(cell);
        }
        t.rows.push(row);
    }
    t
}

/// The section's blocks (none when no delays were searched).
pub fn section(s: &FleetStudy) -> Vec<Block> {
    match &s.delays {
        None => Vec::new(),
        Some(d) => vec![
            Block::Heading(2, HEADING.into()),
            Block::Paragraph(answer(s, d)),
            Block::Table(table(s, d)),
        ],
    }
}
