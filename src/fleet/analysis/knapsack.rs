//! The retrofit order under a capital budget: a multiple-choice knapsack, solved exactly by
//! dynamic programming over capex ([`solve`]).
//!
//! Each *group* is one or more identical vehicles that are equipped together with one of
//! their options (capex, saving over the horizon), or not at all. The program maximises the
//! total saving with total capex within the budget.
//!
//! **Resolution.** Capex is counted in whole units of `r` dollars, each option's capex
//! rounded *up* (so a plan never exceeds the budget); `r` = $1 for budgets up to
//! [`MAX_STATES`] dollars, else the budget over [`MAX_STATES`] rounded up to a whole
//! dollar, raised further so that the choice table (groups × states bytes) stays within
//! [`MAX_TABLE`]. The optimum is exact for the rounded capexes; a plan that fits the budget
//! only by less than `r` per vehicle can be missed. The resolution is reported.
//!
//! **Frontier.** The program gives the best saving for every budget from 0 to the budget at
//! once; [`Solution::frontier`] lists the budgets where it rises, with the plan at each.
//!
//! **Pools.** A manifest entry standing for `count` identical vehicles is split into groups
//! so that any number of them can be equipped: one group per vehicle up to
//! [`SINGLES`], then groups of 1, 2, 4, … for the rest (each group's vehicles share one
//! design; exact for pools of up to [`SINGLES`] vehicles). An entry with a fractional
//! `weight` (a share of a pool) is one group, equipped as a whole.

use serde::Serialize;

/// Most capex states (budget / resolution).
pub const MAX_STATES: u64 = 20_000;
/// Most bytes of the choice table.
pub const MAX_TABLE: u64 = 200_000_000;
/// Vehicles of a pool that get a group each.
pub const SINGLES: u64 = 32;

/// One option of a group: capex and saving of the whole group, and what it is.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Choice {
    pub capex_money: f64,
    pub saving_money: f64,
    /// Which of the vehicle's options.
    pub option: usize,
}

/// Vehicles equipped together.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Group {
    /// Vehicle entry.
    pub vehicle: usize,
    /// Vehicles in the group (its share for a weighted entry).
    pub units: f64,
    pub choices: Vec<Choice>,
}

/// The groups of vehicle entry `vehicle` of weight `weight` whose per-vehicle options are
/// `(capex, saving)` (see the module documentation on pools).
pub fn groups_of(vehicle: usize, weight: f64, options: &[(f64, f64)]) -> Vec<Group> {
    if options.is_empty() {
        return Vec::new();
    }
    let make = |units: f64| Group {
        vehicle,
        units,
        choices: options
            .iter()
            .enumerate()
            .map(|(option, &(c, s))| Choice {
                capex_money: c * units,
                saving_money: s * units,
                option,
            })
            .collect(),
    };
    if weight.fract() != 0.0 || weight < 1.0 {
        return vec![make(weight)];
    }
    let count = weight as u64;
    let singles = count.min(SINGLES);
    let mut out: Vec<Group> = (0..singles).map(|_| make(1.0)).collect();
    let mut rest = count - singles;
    let mut size = 1u64;
    while rest > 0 {
        let s = size.min(rest);
        out.push(make(s as f64));
        rest -= s;
        size *= 2;
    }
    out
}

/// What [`solve`] found.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Solution {
    pub budget_money: f64,
    /// Dollars per capex unit.
    pub resolution_money: f64,
    /// Best saving for a budget of `b` units, `b = 0..=states`.
    #[serde(skip)]
    pub best: Vec<f64>,
    /// `choice[g][b]`: 0 = group g not equipped, k = its choice k − 1.
    #[serde(skip)]
    choice: Vec<Vec<u8>>,
    #[serde(skip)]
    groups: Vec<Group>,
}

/// A plan: which choice each equipped group takes.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Plan {
    pub capex_money: f64,
    pub saving_money: f64,
    /// `(group, choice)` of every equipped group, in group order.
    pub picks: Vec<(Group, Choice)>,
}

/// One point of the saving-vs-capex curve.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FrontierPoint {
    /// The budget (in whole units of the resolution) from which this saving is reached, $.
    pub budget_money: f64,
    /// Capex of the plan, $.
    pub capex_money: f64,
    pub saving_money: f64,
    /// Vehicles equipped.
    pub vehicles: f64,
}

/// Dollars per capex unit for `budget_money` and `groups` groups (module documentation).
pub fn resolution(budget_money: f64, groups: usize) -> f64 {
    let mut r = (budget_money / MAX_STATES as f64).ceil().max(1.0);
    let states = |r: f64| (budget_money / r).floor() as u64 + 1;
    while states(r) * groups.max(1) as u64 > MAX_TABLE {
        r = (r * 1.25).ceil();
    }
    r
}

/// Solves the knapsack for `groups` within `budget_money` (finite, ≥ 0). Choices with no
/// positive saving are never taken.
pub fn solve(groups: Vec<Group>, budget_money: f64) -> Solution {
    let r = resolution(budget_money, groups.len());
    let states = (budget_money / r).floor() as usize;
    let mut best = vec![0.0f64; states + 1];
    let mut choice = Vec::with_capacity(groups.len());
    for g in &groups {
        let mut row = vec![0u8; states + 1];
        let costs: Vec<(usize, f64, u8)> = g
            .choices
            .iter()
            .enumerate()
            .filter(|(_, c)| c.saving_money > 0.0 && c.capex_money.is_finite())
            .take(255)
            .map(|(k, c)| {
                (
                    (c.capex_money / r).ceil() as usize,
                    c.saving_money,
                    k as u8 + 1,
                )
            })
            .collect();
        // Backwards over budgets: each group is used at most once.
        for b in (0..=states).rev() {
            let mut here = best[b];
            for &(w, s, k) in &costs {
                if w <= b && best[b - w] + s > here {
                    here = best[b - w] + s;
                    row[b] = k;
                }
            }
            best[b] = here;
        }
        choice.push(row);
    }
    Solution {
        budget_money,
        resolution_money: r,
        best,
        choice,
        groups,
    }
}

impl Solution {
    /// Budget states.
    pub fn states(&self) -> usize {
        self.best.len().saturating_sub(1)
    }

    /// The optimal plan for a budget of `b` units.
    pub fn plan_at(&self, b: usize) -> Plan {
        let mut b = b.min(self.states());
        let mut picks = Vec::new();
        for (g, row) in self.groups.iter().zip(&self.choice).rev() {
            let k = row[b];
            if k > 0 {
                let c = g.choices[k as usize - 1];
                b -= (c.capex_money / self.resolution_money).ceil() as usize;
                picks.push((g.clone(), c));
            }
        }
        picks.reverse();
        Plan {
            capex_money: picks.iter().map(|(_, c)| c.capex_money).sum(),
            saving_money: picks.iter().map(|(_, c)| c.saving_money).sum(),
            picks,
        }
    }

    /// The optimal plan for the whole budget.
    pub fn plan(&self) -> Plan {
        self.plan_at(self.states())
    }

    /// The budgets where the best saving rises, with the plan there.
    pub fn frontier(&self) -> Vec<FrontierPoint> {
        let mut out: Vec<FrontierPoint> = Vec::new();
        let mut last = f64::NEG_INFINITY;
        for (b, &v) in self.best.iter().enumerate() {
            if v > last {
                let p = self.plan_at(b);
                out.push(FrontierPoint {
                    budget_money: b as f64 * self.resolution_money,
                    capex_money: p.capex_money,
                    saving_money: p.saving_money,
                    vehicles: p.picks.iter().map(|(g, _)| g.units).sum(),
                });
                last = v;
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn brute(groups: &[Group], budget: f64) -> f64 {
        fn go(gs: &[Group], left: f64) -> f64 {
            let Some((g, rest)) = gs.split_first() else {
                return 0.0;
            };
            let mut best = go(rest, left);
            for c in &g.choices {
                if c.capex_money <= left && c.saving_money > 0.0 {
                    best = best.max(c.saving_money + go(rest, left - c.capex_money));
                }
            }
            best
        }
        go(groups, budget)
    }

    #[test]
    fn dp_matches_brute_force_on_whole_dollars() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand::rngs::StdRng::seed_from_u64(3);
        for _ in 0..200 {
            let groups: Vec<Group> = (0..rng.random_range(1..6))
                .map(|v| Group {
                    vehicle: v,
                    units: 1.0,
                    choices: (0..rng.random_range(1..4))
                        .map(|option| Choice {
                            capex_money: rng.random_range(1..60) as f64,
                            saving_money: rng.random_range(-10..100) as f64,
                            option,
                        })
                        .collect(),
                })
                .collect();
            let budget = rng.random_range(0..150) as f64;
            let s = solve(groups.clone(), budget);
            let p = s.plan();
            assert_eq!(p.saving_money, brute(&groups, budget));
            assert!(p.capex_money <= budget);
            assert_eq!(s.best[s.states()], p.saving_money);
        }
    }

    #[test]
    fn pools_split_so_any_number_can_be_equipped() {
        let g = groups_of(0, 40.0, &[(100.0, 50.0)]);
        let units: Vec<f64> = g.iter().map(|g| g.units).collect();
        assert_eq!(units.iter().sum::<f64>(), 40.0);
        assert_eq!(units.len(), 32 + 4); // 1, 2, 4, 1
        assert_eq!(groups_of(0, 4.5, &[(1.0, 1.0)]).len(), 1);
        let s = solve(groups_of(0, 12.0, &[(100.0, 50.0)]), 950.0);
        assert_eq!(s.plan().picks.len(), 9);
    }
}
