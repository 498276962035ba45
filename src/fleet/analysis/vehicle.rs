//! One vehicle's designs judged over its days: the running sums of each (generator option,
//! design) ([`Sums`]), what they say about a design averaged over the days
//! ([`DesignSummary`]: J, saving, fuel, payback, break-even fuel price, feasible share), and
//! the vehicle's result ([`VehicleResult`]): its optimum and its capex–saving options.
//!
//! **Averages.** A day's J is the horizon cost as if every working day were that day (fuel
//! and plug-in × days per year × years, plus the investment), so the mean J over the days
//! logged is the horizon cost at the logged mix of days: each day carries weight
//! `1/days logged` (× the entry's vehicle count for fleet totals), which is
//! `days per year / days logged` on a day's operating cost per year.
//!
//! **Feasibility.** A design is feasible for a vehicle when it is feasible (its own §11 flag)
//! on at least the stated share of the vehicle's days (`--feasible-share`, 1 = every day).
//! Designs are ranked feasible first, then by the mean over the days of the chosen
//! objective's cost without the infeasibility penalty ([`Objective::plain_cost`]): J, or
//! −NPV (`--objective npv`).
//!
//! **Value.** What the fleet's frontier, standard pack and budget plan maximise is the
//! objective's value: `reference − cost`, the conventional van's cost − J (the saving)
//! under J, 0 − (−NPV) = the NPV under NPV (the NPV is already measured against the
//! conventional van) ([`reference`]). At a zero discount rate and no fuel escalation the two
//! agree up to when replacements are paid.

use crate::design::Design;
use crate::econ::Economics;
use crate::fleet::engine::Outcome;
use crate::fleet::survey::VehicleSurvey;
use crate::optim::{Objective, Score};
use serde::Serialize;

/// Sums over the days seen of one (vehicle, generator option, design).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Sums {
    pub days: u32,
    pub feasible_days: u32,
    /// Union of the days' flag bits.
    pub flags: u32,
    pub cost_money: f64,
    pub fuel_l: f64,
    pub plug_in_kwh: f64,
    pub replacement_money: f64,
    /// The design's initial cost (the same every day), $.
    pub initial_money: f64,
    pub npv_money: f64,
    /// Restart wear, payload and net carbon: running costs beside fuel and plug-in, $.
    pub extra_running_money: f64,
    /// The battery cost α adds (eq. 6-1), $.
    pub degradation_money: f64,
}

impl Sums {
    pub fn add(&mut self, o: &Outcome) {
        self.days += 1;
        self.feasible_days += o.feasible as u32;
        self.flags |= o.flags;
        self.cost_money += o.cost_money;
        self.fuel_l += o.fuel_l_per_day;
        self.plug_in_kwh += o.plug_in_kwh_per_day;
        self.replacement_money += o.replacement_cost_money;
        self.initial_money = o.initial_cost_money;
        self.npv_money += o.npv_money;
        self.extra_running_money += o.restart_wear_money + o.payload_money + o.net_carbon_money;
        self.degradation_money += o.degradation_money;
    }

    /// Whether the design is feasible on at least `share` of `days` days.
    pub fn feasible(&self, days: u64, share: f64) -> bool {
        self.days as u64 == days
            && days > 0
            && self.feasible_days as f64 >= share * days as f64 * (1.0 - 1e-12)
    }

    /// Mean J without the penalty, $.
    pub fn mean_cost(&self) -> f64 {
        self.cost_money / self.days.max(1) as f64
    }

    /// Mean NPV over the days, money.
    pub fn mean_npv(&self) -> f64 {
        self.npv_money / self.days.max(1) as f64
    }

    /// The mean over the days of `objective`'s cost without the penalty: mean J, or −(mean
    /// NPV), money.
    pub fn cost(&self, objective: Objective) -> f64 {
        match objective {
            Objective::J => self.mean_cost(),
            Objective::Npv => -self.mean_npv(),
        }
    }

    /// The ranking score: share-feasible first, then the objective's mean cost.
    pub fn score(&self, days: u64, share: f64, objective: Objective) -> Score {
        Score {
            cost: self.cost(objective),
            feasible: self.feasible(days, share),
        }
    }
}

/// What a design's value is measured from (module documentation): the conventional van's
/// cost `conventional_money` under J, 0 under NPV; value = reference − cost.
pub fn reference(objective: Objective, conventional_money: f64) -> f64 {
    match objective {
        Objective::J => conventional_money,
        Objective::Npv => 0.0,
    }
}

/// A design judged over a vehicle's days (means over the days; money over the horizon
/// unless it says per year).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DesignSummary {
    /// The design, with its generator option's fleet-wide number.
    pub design: Design,
    /// Its index in the fleet's design grid.
    pub index: u64,
    pub bank: String,
    pub generator: String,
    /// Feasible on the stated share of days.
    pub feasible: bool,
    pub feasible_share: f64,
    pub flags: u32,
    /// Mean J without the penalty, $.
    pub cost_money: f64,
    /// Initial cost (capex): banks with tax, accessories, generator, $.
    pub capex_money: f64,
    /// Battery replacements priced into J (mean), $.
    pub replacement_money: f64,
    /// Conventional van's cost − J: what the design saves over the horizon after paying for
    /// itself, $.
    pub saving_money: f64,
    pub fuel_l_per_day: f64,
    pub plug_in_kwh_per_day: f64,
    pub fuel_saved_l_per_year: f64,
    /// Fuel saving − plug-in electricity − the other running costs (restart wear, payload,
    /// RAPS − conventional carbon), per year, $.
    pub net_saving_money_per_year: f64,
    /// Investment (capex, replacements, the degradation term) / net saving per year, years
    /// (infinite when it never pays back).
    #[serde(serialize_with = "crate::sweep::nonfinite::serialize")]
    pub payback_years: f64,
    /// The fuel price at which `saving_money` is zero, $/L (none when it saves no fuel or is
    /// not feasible).
    pub break_even_money_per_l: Option<f64>,
    /// Mean NPV over the days at `economics.discount_rate` (docs/model.md §11 (time value)).
    pub npv_money: f64,
    /// The objective the fleet ranks by (`config.objective` of the study).
    #[serde(skip)]
    pub objective: Objective,
}

impl DesignSummary {
    /// `2 × EV12_8DA_A (SOC 0.70–0.76), belt_14v_250a`.
    pub fn words(&self) -> String {
        format!(
            "{} × {} (SOC {:.2}–{:.2}), {}",
            self.design.banks, self.bank, self.design.soc_low, self.design.soc_high, self.generator
        )
    }

    /// Its ranking cost: mean J (`cost_money`) or −(mean NPV).
    pub fn rank_cost(&self) -> f64 {
        match self.objective {
            Objective::J => self.cost_money,
            Objective::Npv => -self.npv_money,
        }
    }

    /// Its value (module documentation): `saving_money` under J, `npv_money` under NPV.
    pub fn value_money(&self) -> f64 {
        match self.objective {
            Objective::J => self.saving_money,
            Objective::Npv => self.npv_money,
        }
    }

    /// Its ranking score: feasible first, then [`DesignSummary::rank_cost`].
    pub fn score(&self) -> Score {
        Score {
            cost: self.rank_cost(),
            feasible: self.feasible,
        }
    }
}

/// Summarises `sums` of `design` (index `index`) for a vehicle with survey `s`, ranked by
/// `objective`.
#[allow(clippy::too_many_arguments)]
pub fn summarise(
    objective: Objective,
    sums: &Sums,
    s: &VehicleSurvey,
    econ: &Economics,
    share: f64,
    design: Design,
    index: u64,
    bank: &str,
    generator: &str,
) -> DesignSummary {
    let n = sums.days.max(1) as f64;
    let cost = sums.mean_cost();
    let conv_l = s.conventional_fuel_l_per_day();
    let fuel_l = sums.fuel_l / n;
    let plug = sums.plug_in_kwh / n;
    let replacement = sums.replacement_money / n;
    // Restart wear, payload and net carbon over the horizon (0 unless priced), and α's
    // battery cost, which econ::costs counts as paid at the start (its cash flows).
    let extra = sums.extra_running_money / n;
    let degradation = sums.degradation_money / n;
    let unit_l = s.conventional_unit_fuel_l_per_day();
    let saved_l = conv_l - fuel_l;
    let invested = sums.initial_money + replacement + degradation;
    // The fuel money saved a year: the conventional van's fuel cost (its separate unit's
    // litres at the unit's price, econ::Economics::conventional_fuel_cost_per_day) less the
    // design's.
    let fuel_saved_per_year = if unit_l == 0.0 {
        saved_l * econ.days_per_year * econ.fuel_price_per_l
    } else {
        (econ.conventional_fuel_cost_per_day(conv_l, unit_l) - fuel_l * econ.fuel_price_per_l)
            * econ.days_per_year
    };
    let net_per_year = fuel_saved_per_year
        - plug * econ.electricity_price_per_kwh * econ.days_per_year
        - extra / econ.years;
    let feasible = sums.feasible(s.days, share);
    // As econ::costs: plug-in cost = kWh/day × price × days of the horizon.
    let total_added =
        invested + plug * econ.electricity_price_per_kwh * econ.horizon_days() + extra;
    DesignSummary {
        design,
        index,
        bank: bank.to_string(),
        generator: generator.to_string(),
        feasible,
        feasible_share: sums.feasible_days as f64 / s.days.max(1) as f64,
        flags: sums.flags,
        cost_money: cost,
        capex_money: sums.initial_money,
        replacement_money: replacement,
        saving_money: s.conventional_cost_money() - cost,
        fuel_l_per_day: fuel_l,
        plug_in_kwh_per_day: plug,
        fuel_saved_l_per_year: saved_l * econ.days_per_year,
        net_saving_money_per_year: net_per_year,
        payback_years: if net_per_year > 0.0 {
            invested / net_per_year
        } else {
            f64::INFINITY
        },
        break_even_money_per_l: if feasible {
            econ.break_even_fuel_price(total_added, conv_l, unit_l, fuel_l)
        } else {
            None
        },
        npv_money: sums.npv_money / n,
        objective,
    }
}

/// A vehicle entry's result.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VehicleResult {
    pub index: usize,
    pub id: String,
    /// Preset or vehicle file.
    pub source: String,
    pub fuel: String,
    /// How its conventional van powers the service load (`[service_drive]`): the baseline's
    /// description (docs/model.md §9).
    pub service_drive: String,
    /// Vehicles the entry stands for.
    pub weight: f64,
    pub survey: VehicleSurvey,
    /// Generator options, by name.
    pub generators: Vec<String>,
    /// Designs evaluated per generator option.
    pub designs: u64,
    /// The design with the lowest mean cost of the objective (J, or −NPV) among those
    /// feasible on the stated share of days (`None`: no design is).
    pub best: Option<DesignSummary>,
    /// Up to K designs on the vehicle's capex–value frontier (the cheapest design for each
    /// level of value, value > 0: the saving under J, the NPV under NPV), by capex; the
    /// knapsack's options.
    pub options: Vec<DesignSummary>,
    /// The GA/SA refinement of the optimum, when asked for.
    pub refined: Option<Refined>,
}

impl VehicleResult {
    /// The vehicle's optimum: the grid's best, or the refinement's when it is better.
    pub fn optimum(&self) -> Option<&DesignSummary> {
        let score = |d: &DesignSummary| d.score();
        match (&self.best, &self.refined) {
            (Some(b), Some(r)) if score(r.best()).better_than(&score(b)) => Some(r.best()),
            (Some(b), _) => Some(b),
            (None, Some(r)) if r.best().feasible => Some(r.best()),
            _ => None,
        }
    }

    /// Whether the vehicle should get a RAPS: its optimum's value is positive (it saves
    /// money over the horizon under J; its NPV is positive under NPV).
    pub fn worth_equipping(&self) -> bool {
        self.optimum().is_some_and(|b| b.value_money() > 0.0)
    }
}

/// The capex–value frontier of `candidates` (feasible, value > 0; [`DesignSummary::value_money`]):
/// for rising capex, each design whose value is above every cheaper one's; then at most `k`
/// of them, spread evenly along the frontier and always keeping the largest value.
pub fn frontier(mut candidates: Vec<DesignSummary>, k: usize) -> Vec<DesignSummary> {
    candidates.retain(|c| c.feasible && c.value_money() > 0.0);
    candidates.sort_by(|a, b| {
        a.capex_money
            .total_cmp(&b.capex_money)
            .then(b.value_money().total_cmp(&a.value_money()))
            .then(a.index.cmp(&b.index))
    });
    let mut front: Vec<DesignSummary> = Vec::new();
    for c in candidates {
        if front
            .last()
            .is_none_or(|f| c.value_money() > f.value_money())
        {
            if front.last().is_some_and(|f| f.capex_money == c.capex_money) {
                front.pop();
            }
            front.push(c);
        }
    }
    if front.len() <= k || k == 0 {
        return if k == 0 { Vec::new() } else { front };
    }
    let n = front.len();
    let mut picked: Vec<usize> = (0..k)
        .map(|i| ((i as f64 + 1.0) * n as f64 / k as f64).ceil() as usize - 1)
        .collect();
    picked.dedup();
    picked.into_iter().map(|i| front[i].clone()).collect()
}

/// What the refinement found for one vehicle.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Refined {
    pub ga: DesignSummary,
    pub sa: DesignSummary,
    /// Designs evaluated by both (each on every day of its generator).
    pub evaluations: u64,
    /// Evaluator calls.
    pub calls: u64,
    /// `(c_GA − c_grid)/|c_grid|` of the objective's cost c (J, or −NPV), and the same for SA
    /// (negative: better than the grid).
    pub ga_gap: f64,
    pub sa_gap: f64,
}

impl Refined {
    /// The better of GA and SA.
    pub fn best(&self) -> &DesignSummary {
        let (g, s) = (&self.ga, &self.sa);
        if s.score().better_than(&g.score()) {
            s
        } else {
            g
        }
    }
}
