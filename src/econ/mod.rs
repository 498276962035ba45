//! End of day, battery life and cost (docs/model.md §10–§11, thesis eqs. 3-43, 3-44,
//! 4-1…4-9, and the cycle-life extension of thesis §6.2.3); the currency of every amount
//! ([`currency`]), the capital cost line by line ([`capital`]) and the time value of the cash
//! flows ([`time_value`]).

pub mod capital;
pub mod currency;
pub mod time_value;

pub use capital::Capital;
pub use currency::{Currency, Money};
use serde::{Deserialize, Serialize};

/// Prices and horizon.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Economics {
    /// The currency of every amount of the run (`CAD`, `USD`)…
    pub currency: Currency,
    /// …and its price year (2016 for the thesis' prices).
    pub price_year: u32,
    /// Fuel price, money/L (1.5).
    pub fuel_price_per_l: f64,
    /// Diesel price, money/L (absent: the fuel price): a diesel vehicle's fuel price, and a
    /// separate service unit's ([`Economics::for_diesel_vehicle`],
    /// [`Economics::unit_fuel_price_per_l`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub diesel_price_per_l: Option<f64>,
    /// Night electricity price, money/kWh (0.14).
    pub electricity_price_per_kwh: f64,
    /// Working days per year (260).
    pub days_per_year: f64,
    /// Horizon, years (5).
    pub years: f64,
    /// Sales tax on batteries (0.13, docs/model.md §14).
    pub battery_tax: f64,
    /// Plug-in charger efficiency (1.0).
    pub charger_efficiency: f64,
    /// CO₂ per litre of the vehicle's fuel, kg (2.31, gasoline; a diesel vehicle's is
    /// `diesel_co2_kg_per_l`, [`Economics::for_diesel_vehicle`]).
    pub co2_kg_per_l: f64,
    /// CO₂ per litre of diesel, kg ([`DIESEL_CO2_KG_PER_L`]): a diesel vehicle's tailpipe and
    /// a separate service unit's.
    #[serde(default = "default_diesel_co2")]
    pub diesel_co2_kg_per_l: f64,
    /// CO₂ of grid electricity, kg/kWh, charged to the plug-in energy (0; the presets give
    /// their grid's, with the source).
    #[serde(default)]
    pub grid_co2_kg_per_kwh: f64,
    /// Added to J for an infeasible design (1e9, eq. 4-8). It steers the optimisers' search
    /// away from infeasible designs; what counts as feasible is the evaluation's own flag.
    pub infeasible_penalty: f64,
    /// Count the battery packs the cycle-life curves say are needed within the horizon in J
    /// and in the paybacks (false: the thesis, the first pack lasts the horizon).
    #[serde(default)]
    pub battery_replacement: bool,
    /// Multiplies the hardware prices of the battery catalogue and the generator (the
    /// shipped ones are CAD-2016) into this economics' currency and year (1).
    #[serde(default = "one")]
    pub hardware_price_factor: f64,
    /// Real discount rate per year of the NPV, IRR and discounted payback (0.07; J is
    /// undiscounted whatever it is).
    #[serde(default = "default_discount_rate")]
    pub discount_rate: f64,
    /// Real escalation of the fuel price per year in the NPV (0; J uses today's price).
    #[serde(default)]
    pub fuel_escalation: f64,
    /// Installation labour of one retrofit, hours (0), at…
    #[serde(default)]
    pub installation_hours: f64,
    /// …this labour rate, money/h (0) ([`capital`]).
    #[serde(default)]
    pub installation_rate_per_h: f64,
    /// Converting the reefer to electric drive, money per vehicle (0: already electric).
    #[serde(default)]
    pub reefer_conversion_money: f64,
    /// Start-stop hardware (starter, battery), money per vehicle (0).
    #[serde(default)]
    pub start_stop_money: f64,
    /// The overnight charger, money per vehicle (0).
    #[serde(default)]
    pub charger_money: f64,
    /// Starter and battery wear, money per engine restart (0).
    #[serde(default)]
    pub restart_wear_per_restart: f64,
    /// Carbon price, money per tonne of CO₂ (0): J carries the RAPS van's CO₂ (tailpipe +
    /// grid) at it, the conventional cost the conventional van's; the NPV the net saving's.
    #[serde(default)]
    pub carbon_price_per_t: f64,
    /// Value of payload, money per kg per year (0, thesis §6.2.2): J carries the added mass
    /// (the RAPS's banks and generator) at it over the horizon.
    #[serde(default)]
    pub payload_value_per_kg_year: f64,
    /// The degradation factor `K_D` of the thesis' `α = e^(DOD/K_D)` (eq. 6-1): when above 0,
    /// the batteries' cost is multiplied by α at the design's DOD threshold `1 − SOC_low`
    /// (0: off, the thesis; an alternative to `battery_replacement`, not combined with it).
    #[serde(default)]
    pub degradation_k_d: f64,
}

/// Tonnes per kilogram.
const T_PER_KG: f64 = 1e-3;

fn one() -> f64 {
    1.0
}

/// Tailpipe CO₂ of diesel, kg/L: US EPA, 10.180 kg CO₂ per gallon (3.785 L) of diesel
/// ("Greenhouse Gas Emissions from a Typical Passenger Vehicle", EPA-420-F-23-014).
pub const DIESEL_CO2_KG_PER_L: f64 = 2.69;

/// Fuel density from which an engine is taken to burn diesel, kg/L (gasoline about 0.745,
/// diesel about 0.832).
pub const DIESEL_DENSITY_MIN_KG_PER_L: f64 = 0.80;

fn default_diesel_co2() -> f64 {
    DIESEL_CO2_KG_PER_L
}

/// The default real discount rate: 7 % (US OMB Circular A-4, 2003; see the presets).
pub const DEFAULT_DISCOUNT_RATE: f64 = 0.07;

fn default_discount_rate() -> f64 {
    DEFAULT_DISCOUNT_RATE
}

impl Economics {
    /// Working days over the horizon.
    pub fn horizon_days(&self) -> f64 {
        self.days_per_year * self.years
    }

    /// The currency and price year, `CAD-2016`.
    pub fn money(&self) -> Money {
        Money {
            currency: self.currency,
            price_year: self.price_year,
        }
    }

    /// These prices for a vehicle that burns diesel: its fuel price becomes the diesel price
    /// (where one is given; `keep_price`: the user set the fuel price itself, which stays) and
    /// its CO₂ per litre diesel's (unless `keep_co2`); the diesel price is then the fuel
    /// price (`diesel_price_per_l` absent), so a separate unit burns the vehicle's own fuel.
    pub fn for_diesel_vehicle(&self, keep_price: bool, keep_co2: bool) -> Economics {
        let mut e = self.clone();
        if let (false, Some(d)) = (keep_price, e.diesel_price_per_l) {
            e.fuel_price_per_l = d;
        }
        e.diesel_price_per_l = None;
        if !keep_co2 {
            e.co2_kg_per_l = e.diesel_co2_kg_per_l;
        }
        e.diesel_co2_kg_per_l = e.co2_kg_per_l;
        e
    }

    /// The price of a separate service unit's fuel (diesel), money/L: the diesel price, or
    /// the fuel price where none is given.
    pub fn unit_fuel_price_per_l(&self) -> f64 {
        self.diesel_price_per_l.unwrap_or(self.fuel_price_per_l)
    }

    /// The conventional van's fuel cost, money per day, from its fuel `fuel_l` (L/day), of
    /// which `unit_l` the separate service unit burnt: the van's litres at the fuel price,
    /// the unit's at [`Economics::unit_fuel_price_per_l`] (exactly `fuel_l·p` without a unit:
    /// `x − 0 = x` and `x + 0·p_u = x` for finite prices).
    pub fn conventional_fuel_cost_per_day(&self, fuel_l: f64, unit_l: f64) -> f64 {
        (fuel_l - unit_l) * self.fuel_price_per_l + unit_l * self.unit_fuel_price_per_l()
    }

    /// The conventional van's tailpipe CO₂, kg per day, from the same litres: the van's at
    /// `co2_kg_per_l`, the unit's at `diesel_co2_kg_per_l`.
    pub fn conventional_co2_kg_per_day(&self, fuel_l: f64, unit_l: f64) -> f64 {
        (fuel_l - unit_l) * self.co2_kg_per_l + unit_l * self.diesel_co2_kg_per_l
    }

    /// The fuel price at which a saving over the horizon is zero, money/L, for a design that
    /// burns `fuel_l` (L/day) against the conventional van's `conventional_l`, of which
    /// `unit_l` a separate unit's, and adds `added_money` of costs that do not depend on the
    /// fuel price. The saving is linear in the fuel price `p`: `ΔL·p·D − added` with `ΔL`
    /// the litres saved per day and `D` the working days of the horizon, so
    /// `p* = added/(ΔL·D)`. When the unit's diesel has a price of its own, that price is
    /// held: `p* = (added − L_u·p_u·D)/((L_c − L_u − L)·D)` (0 when the unit alone pays). No
    /// price (`None`) when more fuel does not make the design pay.
    pub fn break_even_fuel_price(
        &self,
        added_money: f64,
        conventional_l: f64,
        unit_l: f64,
        fuel_l: f64,
    ) -> Option<f64> {
        let days = self.horizon_days();
        match self.diesel_price_per_l {
            Some(p_u) if unit_l != 0.0 => {
                let van_saved = (conventional_l - unit_l - fuel_l) * days;
                (van_saved > 0.0)
                    .then(|| ((added_money - unit_l * p_u * days) / van_saved).max(0.0))
            }
            _ => {
                let saved = (conventional_l - fuel_l) * days;
                (saved > 0.0).then(|| added_money / saved)
            }
        }
    }

    /// The rates of the time-value figures.
    pub fn rates(&self) -> time_value::Rates {
        time_value::Rates {
            discount: self.discount_rate,
            fuel_escalation: self.fuel_escalation,
            years: self.years,
        }
    }
}

/// Costs of one design against the conventional van (all over the horizon, in the
/// economics' [`Money`]). Serialised with units in the field names (`initial_money`, …; the
/// document that holds them names the currency); a payback that never comes is infinite,
/// written `"inf"`, an IRR that does not exist `"-inf"` ([`crate::nonfinite`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
pub struct Costs {
    /// Banks with tax, accessories and generator.
    #[serde(rename = "initial_money")]
    pub initial: f64,
    /// Plug-in electricity over the horizon.
    #[serde(rename = "plug_in_money")]
    pub plug_in: f64,
    /// RAPS van fuel over the horizon.
    #[serde(rename = "fuel_money")]
    pub fuel: f64,
    /// Conventional van fuel over the horizon.
    #[serde(rename = "conventional_fuel_money")]
    pub conventional_fuel: f64,
    /// Conventional − RAPS fuel cost.
    #[serde(rename = "fuel_saving_money")]
    pub fuel_saving: f64,
    /// Initial + plug-in (+ replacements when counted).
    #[serde(rename = "total_added_money")]
    pub total_added: f64,
    /// Fuel saving − total added.
    #[serde(rename = "total_saving_money")]
    pub total_saving: f64,
    /// Initial / (fuel saving per year), years (as in thesis Tables 4-5, 4-6); the
    /// investment includes the replacements when they are counted.
    #[serde(with = "crate::nonfinite")]
    pub payback_years: f64,
    /// Initial / ((fuel saving − plug-in) per year), years.
    #[serde(with = "crate::nonfinite")]
    pub net_payback_years: f64,
    /// Battery replacements within the horizon, $ (0 unless `battery_replacement`; then also
    /// in J, in the total added cost and in both paybacks' investment).
    #[serde(rename = "replacement_money")]
    pub replacement: f64,
    /// Objective J (eq. 4-8), penalty included when infeasible.
    #[serde(rename = "objective_money")]
    pub objective: f64,
    /// Net present value at the discount rate, fuel escalating ([`time_value`]); equals the
    /// total saving at rate 0 and no escalation.
    #[serde(rename = "npv_money")]
    pub npv: f64,
    /// Years until the discounted savings repay the initial cost.
    #[serde(with = "crate::nonfinite")]
    pub discounted_payback_years: f64,
    /// The capital cost line by line; `capital.total` is `initial`.
    pub capital: Capital,
    /// Starter and battery wear of the restarts over the horizon.
    #[serde(rename = "restart_wear_money")]
    pub restart_wear: f64,
    /// The payload the added mass takes away over the horizon.
    #[serde(rename = "payload_money")]
    pub payload: f64,
    /// The battery cost α adds (`(α − 1)·batteries`, eq. 6-1; 0 without `K_D`).
    #[serde(rename = "degradation_money")]
    pub degradation: f64,
    /// The RAPS van's CO₂ (tailpipe + grid) at the carbon price over the horizon…
    #[serde(rename = "carbon_money")]
    pub carbon: f64,
    /// …and the conventional van's.
    #[serde(rename = "conventional_carbon_money")]
    pub conventional_carbon: f64,
    /// The cash flows behind the NPV, for the IRR where it is reported ([`Costs::irr`]).
    #[serde(skip)]
    pub flows: time_value::Flows,
}

impl Costs {
    /// J without the infeasibility penalty, added in the order of [`costs`] (so a feasible
    /// design's is its J exactly).
    pub fn cost(&self) -> f64 {
        self.fuel
            + self.plug_in
            + (self.initial + self.replacement)
            + self.restart_wear
            + self.payload
            + self.degradation
            + self.carbon
    }

    /// The internal rate of return, per year (`−∞` when the design never earns its cost
    /// back, `+∞` above 1000 % a year). A root search: computed where it is reported, not
    /// for every design of a sweep.
    pub fn irr(&self, econ: &Economics) -> f64 {
        self.flows.irr(&econ.rates())
    }
}

/// Initial cost: `(n·price·(1 + tax) + accessories + generator)·f_hw` (eq. 4-7, Table 4-1;
/// `f_hw` the [`Economics::hardware_price_factor`], 1 for the thesis).
pub fn initial_cost(
    econ: &Economics,
    banks: u32,
    bank_price_money: f64,
    accessories_money: f64,
    generator_money: f64,
) -> f64 {
    let cost = banks as f64 * bank_price_money * (1.0 + econ.battery_tax)
        + accessories_money
        + generator_money;
    if econ.hardware_price_factor == 1.0 {
        cost
    } else {
        cost * econ.hardware_price_factor
    }
}

/// Overnight recharge to the target SOC: `SOC_charge = max(0, target − SOC_final)` (3-44).
#[inline]
pub fn soc_charge(target_soc: f64, soc_final: f64) -> f64 {
    (target_soc - soc_final).max(0.0)
}

/// Full charge–discharge cycles per day `0.5·(Σ|ΔSOC| + SOC_charge)` (3-43).
#[inline]
pub fn full_cycles_per_day(soc_throughput: f64, soc_charge: f64) -> f64 {
    0.5 * (soc_throughput + soc_charge)
}

/// Battery life of a design (docs/model.md §11).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BatteryLife {
    /// Years until the pack reaches end of life: `min(Φ(D)/(cycles per day)/days per year,
    /// calendar life)`; infinite without cycle-life data or when the pack does not cycle.
    pub life_years: f64,
    /// Packs bought after the first within the horizon: `⌈horizon/life⌉ − 1`, ≥ 0.
    pub replacements: u32,
}

/// Battery life from the life throughput `Φ` (equivalent full cycles, `None` without
/// cycle-life data), the full cycles per day (3-43) and the calendar life.
pub fn battery_life(
    econ: &Economics,
    throughput_efc: Option<f64>,
    full_cycles_per_day: f64,
    calendar_life_years: Option<f64>,
) -> BatteryLife {
    let cycling = match throughput_efc {
        Some(phi) if full_cycles_per_day > 0.0 => phi / full_cycles_per_day / econ.days_per_year,
        _ => f64::INFINITY,
    };
    let life_years = calendar_life_years.map_or(cycling, |c| cycling.min(c));
    BatteryLife {
        life_years,
        replacements: replacements_within(econ.years, life_years),
    }
}

/// Packs after the first that start within `horizon_years` for a life of `life_years`:
/// `⌈horizon/life⌉ − 1` (a relative 1e-9 short of a whole number counts as it, so a life of
/// exactly the horizon needs no replacement).
pub fn replacements_within(horizon_years: f64, life_years: f64) -> u32 {
    if life_years.is_nan() || life_years <= 0.0 {
        return u32::MAX;
    }
    let packs = horizon_years / life_years;
    if packs <= 1.0 + 1e-9 {
        0
    } else {
        ((packs * (1.0 - 1e-9)).ceil() - 1.0).min(u32::MAX as f64) as u32
    }
}

/// The replacement packs of a design: the cost of one, and the battery life that says how
/// many the horizon needs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Packs {
    pub pack: f64,
    pub life: BatteryLife,
}

/// What a design's day uses, for [`costs`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Usage {
    pub fuel_l_per_day: f64,
    pub conventional_fuel_l_per_day: f64,
    /// The separate service unit's part of the conventional fuel, L/day (0 for the other
    /// service drives).
    pub conventional_unit_fuel_l_per_day: f64,
    pub plug_in_kwh_per_day: f64,
    /// Engine restarts per day (DayTotals::restarts).
    pub restarts_per_day: f64,
    /// Mass the RAPS adds to the van, kg.
    pub added_mass_kg: f64,
    /// The battery cost α adds, money (`(α − 1)·batteries`; [`capital::alpha`]).
    pub degradation: f64,
}

/// Costs and objective (eqs. 4-2…4-9, with the optional terms of docs/model.md §11) from a
/// day's usage and the capital cost, with the time value beside them. `packs` gives the cost
/// of one replacement pack and the battery life; the replacements enter only when
/// [`Economics::battery_replacement`] is on. Terms whose prices are 0 add 0, so J is the
/// thesis' to the bit.
pub fn costs(
    econ: &Economics,
    usage: &Usage,
    capital: &Capital,
    packs: Packs,
    feasible: bool,
) -> Costs {
    let Usage {
        fuel_l_per_day,
        conventional_fuel_l_per_day,
        conventional_unit_fuel_l_per_day,
        plug_in_kwh_per_day,
        restarts_per_day,
        added_mass_kg,
        degradation,
    } = *usage;
    let initial = capital.total;
    let Packs { pack, life } = packs;
    let replacement = life.replacements as f64 * pack;
    let days = econ.horizon_days();
    let fuel = fuel_l_per_day * econ.fuel_price_per_l * days;
    let conventional_fuel = econ.conventional_fuel_cost_per_day(
        conventional_fuel_l_per_day,
        conventional_unit_fuel_l_per_day,
    ) * days;
    let plug_in = plug_in_kwh_per_day * econ.electricity_price_per_kwh * days;
    let fuel_saving = conventional_fuel - fuel;
    let replacement = if econ.battery_replacement {
        replacement
    } else {
        0.0
    };
    let invested = initial + replacement;
    let restart_wear = restarts_per_day * econ.restart_wear_per_restart * days;
    let payload = added_mass_kg * econ.payload_value_per_kg_year * econ.years;
    let carbon_per_t = econ.carbon_price_per_t * T_PER_KG * days;
    let carbon = (fuel_l_per_day * econ.co2_kg_per_l
        + plug_in_kwh_per_day * econ.grid_co2_kg_per_kwh)
        * carbon_per_t;
    let conventional_carbon = econ.conventional_co2_kg_per_day(
        conventional_fuel_l_per_day,
        conventional_unit_fuel_l_per_day,
    ) * carbon_per_t;
    let total_added = invested + plug_in + restart_wear + payload + degradation;
    let per_year = |saving: f64| {
        let y = saving / econ.years;
        if y > 0.0 { invested / y } else { f64::INFINITY }
    };
    let flows = time_value::Flows {
        initial: initial + degradation,
        fuel_saving_per_year: fuel_saving / econ.years,
        running_per_year: (plug_in + restart_wear + payload + carbon - conventional_carbon)
            / econ.years,
        replacement_pack: if econ.battery_replacement { pack } else { 0.0 },
        replacements: if econ.battery_replacement {
            life.replacements
        } else {
            0
        },
        life_years: life.life_years,
    };
    let rates = econ.rates();
    let mut c = Costs {
        npv: flows.npv(&rates),
        discounted_payback_years: flows.discounted_payback(&rates),
        initial,
        plug_in,
        fuel,
        conventional_fuel,
        fuel_saving,
        total_added,
        total_saving: fuel_saving - total_added - (carbon - conventional_carbon),
        payback_years: per_year(fuel_saving),
        net_payback_years: per_year(fuel_saving - plug_in),
        replacement,
        objective: 0.0,
        capital: *capital,
        restart_wear,
        payload,
        degradation,
        carbon,
        conventional_carbon,
        flows,
    };
    c.objective = c.cost()
        + if feasible {
            0.0
        } else {
            econ.infeasible_penalty
        };
    c
}
