//! The fleet report's opening: the verdict in plain words ([`verdict`]).
//!
//! The lead sentence answers the budget question (what the plan within the capital budget
//! equips and saves); the bullets answer the others: which vehicles should get a RAPS,
//! standard or per-vehicle designs and what standardising costs, the fleet's fuel and CO₂,
//! the payback spread, and the break-even fuel prices. "Saves" is the saving over the
//! horizon after the RAPS has paid for itself (the conventional van's cost − J); per year it
//! is the fuel saving less the plug-in electricity. Under `--objective npv` the figures that
//! were ranked (the plan's, the standard's, each vehicle's) are NPVs ([`by_npv`]).

use crate::fleet::Fuel;
use crate::fleet::analysis::FleetStudy;
use crate::fleet::analysis::vehicle::VehicleResult;
use crate::report::doc::Block;
use crate::report::format::{amount, per_l, years};

/// A vehicle count in whole vehicles: entries' weights need not be whole (a pool of 22.5
/// vehicle-equivalents), but a count reads as vehicles, so a fractional one is rounded (at
/// least 1 when above 0); the report states the weighting once ([`weighting`]).
pub fn count(x: f64) -> String {
    let x = x + 0.0; // no "-0"
    let whole = if x > 0.0 {
        x.round().max(1.0)
    } else {
        x.round()
    };
    format!("{:.0}", whole + 0.0)
}

/// Whether a count is fractional (then [`count`] rounds it).
pub fn fractional(x: f64) -> bool {
    (x - x.round()).abs() >= 1e-9
}

/// The weighting, said once where the fleet's size is: empty when every weight is whole,
/// else ` (the entries' weights sum to 22.5; counts are rounded to whole vehicles)`.
pub fn weighting(s: &FleetStudy) -> String {
    if s.vehicles.iter().any(|r| fractional(r.weight)) || fractional(s.totals.vehicles) {
        format!(
            " (the entries' weights sum to {}; counts are rounded to whole vehicles)",
            trim(s.totals.vehicles)
        )
    } else {
        String::new()
    }
}

/// "vehicle"/"vehicles" for a count.
fn vehicles_word(x: f64) -> &'static str {
    if count(x) == "1" {
        "vehicle"
    } else {
        "vehicles"
    }
}

/// `van01`, or `city-pool ×12` for an entry standing for several vehicles.
pub fn entry_name(r: &VehicleResult) -> String {
    if (r.weight - 1.0).abs() < 1e-9 {
        r.id.clone()
    } else {
        format!("{} ×{}", r.id, count(r.weight))
    }
}

/// A list of names, at most `n` then "and k more".
fn names(items: &[String], n: usize) -> String {
    if items.len() <= n {
        items.join(", ")
    } else {
        format!("{} and {} more", items[..n].join(", "), items.len() - n)
    }
}

/// The lead: the plan under the budget.
fn lead(s: &FleetStudy) -> String {
    let m = s.currency;
    let p = &s.plan;
    let e = s.totals.scenarios.last();
    let total = s.totals.vehicles;
    let equipped: f64 = p.picks.iter().map(|k| k.units).sum();
    let per_year = e.map(|e| e.net_saving_money_per_year).unwrap_or(0.0);
    let horizon = format!("{} years", trim(s.horizon_years));
    if equipped <= 0.0 {
        return nothing_equipped(s, &horizon);
    }
    let first: Vec<String> = p
        .picks
        .iter()
        .take(3)
        .map(|k| {
            let r = &s.vehicles[k.vehicle];
            if (r.weight - 1.0).abs() < 1e-9 {
                r.id.clone()
            } else {
                format!("{} of {} {}", count(k.units), count(r.weight), r.id)
            }
        })
        .collect();
    let within = match p.budget_money {
        Some(b) => format!("within the {} budget", amount(b, m)),
        None => "(the manifest sets no capital budget)".into(),
    };
    let earns = if by_npv(s) {
        format!(
            "has an {} of {} ({} saved over {horizon}, undiscounted)",
            npv_at(s),
            amount(p.value_money(), m),
            amount(p.saving_money, m)
        )
    } else {
        format!("saves {} over {horizon}", amount(p.saving_money, m))
    };
    format!(
        "**Equipping {} of {} {} {within} {earns}** ({} a year in fuel less electricity) for {} of RAPS; first in line: {}.{}",
        count(equipped),
        count(total),
        vehicles_word(total),
        amount(per_year, m),
        amount(p.capex_money, m),
        first.join(", "),
        budget_binds(s).unwrap_or_default()
    )
}

/// The binding constraint when nothing is equipped: no design pays back at these prices
/// (with the lowest break-even fuel price), or the budget is too small for the cheapest
/// design that pays back (and how much more would equip it).
pub fn nothing_equipped(s: &FleetStudy, horizon: &str) -> String {
    let m = s.currency;
    let total = s.totals.vehicles;
    let cheapest = s
        .vehicles
        .iter()
        .flat_map(|r| {
            r.options
                .iter()
                .filter(|o| o.feasible && o.value_money() > 0.0)
                .map(move |o| (o.capex_money, r))
        })
        .min_by(|a, b| a.0.total_cmp(&b.0));
    let (pays, does) = if by_npv(s) {
        (format!("has a positive {}", npv_at(s)), "has one")
    } else {
        (format!("pays back within {horizon}"), "pays back")
    };
    match (cheapest, s.plan.budget_money) {
        (Some((capex, r)), Some(b)) => format!(
            "**The budget binds:** no RAPS that {pays} fits the {} budget; {} more would equip {} (its cheapest design that {does} costs {}).",
            amount(b, m),
            amount(capex - b, m),
            entry_name(r),
            amount(capex, m)
        ),
        _ => {
            let be = s
                .vehicles
                .iter()
                .filter_map(|r| {
                    r.optimum()
                        .and_then(|o| o.break_even_money_per_l)
                        .map(|p| (p, r))
                })
                .min_by(|a, b| a.0.total_cmp(&b.0));
            let tail = match be {
                Some((p, r)) => format!(
                    ": break-even fuel price {} ({}, today {})",
                    per_l(p, m),
                    entry_name(r),
                    s.fuel_prices
                        .iter()
                        .map(|(f, p)| format!("{f} {}", per_l(*p, m)))
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
                None => String::new(),
            };
            format!(
                "**Nothing pays back at these prices{tail}.** No RAPS design {pays} on any of the fleet's {} {}, at any budget.",
                count(total),
                vehicles_word(total)
            )
        }
    }
}

/// When the budget leaves a saving on the table: how much more would buy the next step
/// of the saving-vs-capex curve, and what it saves.
fn budget_binds(s: &FleetStudy) -> Option<String> {
    let m = s.currency;
    let b = s.plan.budget_money?;
    let next = s
        .plan
        .frontier
        .iter()
        .filter(|f| f.capex_money > b && f.value_money() > s.plan.value_money() + 0.5)
        .min_by(|x, y| x.capex_money.total_cmp(&y.capex_money))?;
    Some(format!(
        " The budget binds: {} more would {} {} more{}.",
        amount(next.capex_money - b, m),
        if by_npv(s) { "add" } else { "save" },
        amount(next.value_money() - s.plan.value_money(), m),
        if by_npv(s) { " of NPV" } else { "" }
    ))
}

/// Whether the study ranked by the NPV (`--objective npv`): the report then shows the NPV
/// where it shows what was ranked.
pub fn by_npv(s: &FleetStudy) -> bool {
    !s.config.objective.is_j()
}

/// `NPV at 5 % real` (with the fuel escalation where there is one).
pub fn npv_at(s: &FleetStudy) -> String {
    let pct = |x: f64| trim(100.0 * x);
    match (
        s.discount_rate.unwrap_or(0.0),
        s.fuel_escalation.unwrap_or(0.0),
    ) {
        (r, 0.0) => format!("NPV at {} % real", pct(r)),
        (r, g) => format!(
            "NPV at {} % real, fuel escalating {} % a year",
            pct(r),
            pct(g)
        ),
    }
}

/// A number without trailing zeros: `5`, `2.5`.
pub fn trim(x: f64) -> String {
    let t = format!("{x:.2}");
    t.trim_end_matches('0').trim_end_matches('.').to_string()
}

/// Which vehicles should get a RAPS.
fn which(s: &FleetStudy) -> String {
    let m = s.currency;
    let worth: Vec<&VehicleResult> = s.vehicles.iter().filter(|r| r.worth_equipping()).collect();
    let not: Vec<String> = s
        .vehicles
        .iter()
        .filter(|r| !r.worth_equipping())
        .map(|r| match r.optimum() {
            None => format!("{} (no feasible design)", entry_name(r)),
            Some(b) => format!("{} (best {})", entry_name(r), amount(b.value_money(), m)),
        })
        .collect();
    let w: f64 = worth.iter().map(|r| r.weight).sum();
    let mut t = format!(
        "**Which vehicles:** {} of {} {} {}",
        count(w),
        count(s.totals.vehicles),
        vehicles_word(s.totals.vehicles),
        if by_npv(s) {
            format!("have a positive {} with a RAPS", npv_at(s))
        } else {
            "save money with a RAPS over the horizon".into()
        }
    );
    if !not.is_empty() {
        t += &format!("; not worth it: {}", names(&not, 4));
    }
    t + "."
}

/// Standard or per-vehicle designs.
fn standard(s: &FleetStudy) -> String {
    let m = s.currency;
    let Some(st) = &s.standard else {
        return "**Standard or per-vehicle:** no single pack saves money on any vehicle.".into();
    };
    let fitted: f64 = st
        .vehicles
        .iter()
        .zip(&s.vehicles)
        .filter(|(v, _)| v.equipped)
        .map(|(_, r)| r.weight)
        .sum();
    if by_npv(s) {
        return format!(
            "**Standard or per-vehicle:** each vehicle's own optimum has a fleet {} of {}; the standard pack **{}** (with each vehicle's best generator), fitted on the {} {} where its NPV is positive, has {}: standardising costs **{}** of NPV, {:.1} % of the per-vehicle NPV.",
            npv_at(s),
            amount(st.optimum_value_money(), m),
            st.words(),
            count(fitted),
            vehicles_word(fitted),
            amount(st.value_money(), m),
            amount(st.cost_money(), m),
            100.0 * st.cost_share_of_saving(),
        );
    }
    format!(
        "**Standard or per-vehicle:** each vehicle's own optimum saves {} over the horizon; the standard pack **{}** (with each vehicle's best generator), fitted on the {} {} where it pays, saves {}: standardising costs **{}**, {:.1} % of the per-vehicle saving ({:.2} % of the fleet's total cost J).",
        amount(st.optimum_saving_money, m),
        st.words(),
        count(fitted),
        vehicles_word(fitted),
        amount(st.saving_money, m),
        amount(st.cost_money(), m),
        100.0 * st.cost_share_of_saving(),
        100.0 * st.cost_share_of_j()
    )
}

/// Fuel, CO₂ and capex of the per-vehicle optima; the payback spread.
fn fleet(s: &FleetStudy) -> String {
    let m = s.currency;
    let t = &s.totals;
    let Some(opt) = t.scenarios.first() else {
        return String::new();
    };
    let conv: f64 = t.conventional_fuel_l_per_year.values().sum();
    let saved: f64 = opt.fuel_saved_l_per_year.values().sum();
    let co2: f64 = opt.co2_saved_t_per_year.values().sum();
    let mut pb: Vec<f64> = t
        .paybacks
        .iter()
        .map(|p| p.2)
        .filter(|p| p.is_finite())
        .collect();
    pb.sort_by(f64::total_cmp);
    let spread = match (pb.first(), pb.last()) {
        (Some(a), Some(b)) => format!(
            "; paybacks from {} to {} years (median {})",
            years(*a),
            years(*b),
            years(pb[pb.len() / 2])
        ),
        _ => String::new(),
    };
    let by_fuel: Vec<String> = Fuel::ALL
        .iter()
        .filter(|f| {
            t.conventional_fuel_l_per_year
                .get(f)
                .is_some_and(|l| *l > 0.0)
        })
        .map(|f| {
            format!(
                "{} {:.1} t",
                f.as_str(),
                opt.co2_saved_t_per_year.get(f).copied().unwrap_or(0.0)
            )
        })
        .collect();
    format!(
        "**Fleet totals** (each vehicle's optimum where it pays): fuel {} → {} L/yr ({}), CO₂ saved {:.1} t/yr ({}); capex {}{spread}.",
        thousands(conv),
        thousands(conv - saved),
        signed_pct(if conv > 0.0 {
            -100.0 * saved / conv
        } else {
            0.0
        }),
        co2,
        by_fuel.join(", "),
        amount(opt.capex_money, m)
    )
}

/// `−28.0 %`, `+1.2 %`, `0.0 %`.
fn signed_pct(x: f64) -> String {
    let t = format!("{:.1}", x.abs());
    if t == "0.0" {
        "0.0 %".into()
    } else if x < 0.0 {
        format!("−{t} %")
    } else {
        format!("+{t} %")
    }
}

/// Whole numbers with thousands separators.
pub fn thousands(x: f64) -> String {
    amount(x, crate::econ::Money::THESIS).replace(crate::econ::Money::THESIS.symbol(), "")
}

/// Break-even fuel prices.
fn break_even(s: &FleetStudy) -> Option<String> {
    let m = s.currency;
    let mut be: Vec<(f64, &VehicleResult)> = s
        .vehicles
        .iter()
        .filter_map(|r| {
            r.optimum()
                .and_then(|b| b.break_even_money_per_l)
                .map(|p| (p, r))
        })
        .collect();
    if be.is_empty() {
        return None;
    }
    be.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (lo, hi) = (be[0], be[be.len() - 1]);
    let prices: Vec<String> = s
        .fuel_prices
        .iter()
        .map(|(f, p)| format!("{} {}", f, per_l(*p, m)))
        .collect();
    Some(if be.len() == 1 {
        format!(
            "**Break-even fuel price:** {} for {} (today: {}).",
            per_l(lo.0, m),
            entry_name(lo.1),
            prices.join(", ")
        )
    } else {
        format!(
            "**Break-even fuel price** of each vehicle's optimum: from {} ({}) to {} ({}); today: {}.",
            per_l(lo.0, m),
            entry_name(lo.1),
            per_l(hi.0, m),
            entry_name(hi.1),
            prices.join(", ")
        )
    })
}

/// The verdict box.
pub fn verdict(s: &FleetStudy) -> Block {
    let mut items = vec![which(s), standard(s), fleet(s)];
    items.extend(break_even(s));
    let list: String = items.iter().map(|i| format!("- {i}\n")).collect();
    Block::Callout(format!("{}\n\n{list}", lead(s)))
}
