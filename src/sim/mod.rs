//! Simulation of one day: the case (vehicle, cycle, service load, prices) and its
//! design-independent step table ([`steps`]), the RAPS day ([`raps`]), the conventional
//! van's day ([`conventional`]), the energy ledger ([`ledger`]), traces ([`trace`]), and
//! [`evaluate`], which turns a day into the docs/model.md §15 outputs; [`json`] is the
//! `simulate --json` document.

pub mod conventional;
pub mod floor;
pub mod json;
pub mod ledger;
pub mod raps;
pub mod steps;
pub mod trace;

use crate::cycle::{DriveCycle, ServiceLoad};
use crate::design::Design;
use crate::econ::{self, Costs};
use crate::error::InputError;
use crate::params::Params;
use crate::vehicle::OverloadRule;
use crate::vehicle::Pack;
use conventional::ConventionalDay;
pub use ledger::{Ledger, LedgerSums};
use serde::Serialize;
use steps::{OperatingPoint, RoadSums, StepPoint};

/// Per-step and per-design flag bits (the GPU kernel writes the same bits).
pub mod flag {
    /// The pack could not deliver the asked power (negative discriminant of 3-38).
    pub const NO_ROOT: u32 = 1;
    /// Discharge current above `n·I_dis,max`.
    pub const OVER_CURRENT: u32 = 2;
    /// `SOC_min < SOC_floor − 0.01`.
    pub const SOC_FLOOR: u32 = 4;
    /// More overload steps than the conventional van.
    pub const OVERLOAD: u32 = 8;

    /// Every bit with its name, as machine-readable outputs write it.
    pub const NAMES: [(u32, &str); 4] = [
        (NO_ROOT, "no_root"),
        (OVER_CURRENT, "over_current"),
        (SOC_FLOOR, "soc_floor"),
        (OVERLOAD, "overload"),
    ];

    /// Names of the set bits, `|`-separated (`no_root|over_current`); empty for none; an
    /// unknown bit is `bitN`.
    pub fn names(bits: u32) -> String {
        let mut out: Vec<String> = NAMES
            .iter()
            .filter(|(b, _)| bits & b != 0)
            .map(|(_, n)| n.to_string())
            .collect();
        let known = NAMES.iter().fold(0, |a, (b, _)| a | b);
        for i in 0..32 {
            let b = 1u32 << i;
            if bits & b != 0 && known & b == 0 {
                out.push(format!("bit{i}"));
            }
        }
        out.join("|")
    }
}

/// Allowance below the SOC floor before a design is infeasible (docs/model.md §11).
pub const SOC_FLOOR_ALLOWANCE: f64 = 0.01;

/// A vehicle, a drive cycle, a service load and prices, with everything that does not depend
/// on the design computed once.
#[derive(Debug, Clone)]
pub struct Case {
    /// Unique per constructed case (clones share it): lets a backend cache uploads.
    /// Treat a case as immutable after [`Case::new`].
    pub id: u64,
    pub params: Params,
    pub cycle: DriveCycle,
    pub service: ServiceLoad,
    pub dt_s: f64,
    pub steps: Vec<StepPoint>,
    pub peak_service_w: f64,
    /// Service-load energy of the day, Σ P_aux·dt in step order, J (design-independent).
    pub service_j: f64,
    /// Road-work sums of the moving steps (energy ledger, docs/model.md §16).
    pub road: RoadSums,
    /// The engine idling at ω_idle with no drive torque: the conventional van at stops and
    /// the RAPS van inside the shutdown delay.
    pub idle_op: OperatingPoint,
    pub conventional: ConventionalDay,
    /// Which generator option the case's vehicle carries ([`Design::generator`]): 0 for the
    /// vehicle's own; set with [`Case::with_generator_id`] when a study offers several.
    pub generator_id: u32,
}

impl Case {
    /// Litres of fuel of one engine restart (docs/model.md §9): `restart_idle_s` seconds of
    /// the engine idling at ω_idle without a service load.
    pub fn restart_litres(&self) -> f64 {
        let idle = &self.idle_op;
        let idle_lps = idle.fuel_l_per_nm * (idle.t_res + idle.t_loss) / self.dt_s;
        self.params.vehicle.engine.restart_idle_s * idle_lps
    }

    pub fn new(
        params: Params,
        cycle: DriveCycle,
        service: ServiceLoad,
    ) -> Result<Case, InputError> {
        let p_aux = service.per_step(cycle.steps(), cycle.dt_s)?;
        let steps = steps::build(&params.vehicle, &cycle, &p_aux);
        let peak_service_w = p_aux.iter().cloned().fold(0.0, f64::max);
        let service_j = p_aux.iter().fold(0.0, |s, p| s + p * cycle.dt_s);
        let drive = &params.vehicle.service_drive;
        if drive.kind == crate::vehicle::ServiceDriveKind::SeparateUnit
            && peak_service_w > drive.unit_max_w()
        {
            return Err(InputError::value(
                "vehicle.service_drive.unit_load_w",
                format!(
                    "the separate unit's fuel map ends at {} W, but the service load `{}` \
reaches {peak_service_w} W: extend the map (with unit_fuel_l_per_h) to the load it must carry",
                    drive.unit_max_w(),
                    service.name
                ),
            ));
        }
        let road = RoadSums::of(&params.vehicle, &cycle);
        let idle_op = OperatingPoint::standing(
            &params.vehicle,
            params.vehicle.engine.idle_radps(),
            cycle.dt_s,
        );
        if params.economics.battery_replacement
            && let Some(name) = params
                .banks
                .chemistry
                .iter()
                .find(|(_, c)| !c.has_cycle_life())
                .map(|(n, _)| n)
        {
            return Err(InputError::value(
                format!("chemistry.{name}.cycle_life"),
                "economics.battery_replacement = true needs a cycle-life curve \
                     (cycle_life_dod, cycle_life) for every chemistry",
            ));
        }
        static NEXT_ID: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(1);
        let mut case = Case {
            id: NEXT_ID.fetch_add(1, std::sync::atomic::Ordering::Relaxed),
            dt_s: cycle.dt_s,
            params,
            cycle,
            service,
            steps,
            peak_service_w,
            service_j,
            road,
            idle_op,
            conventional: ConventionalDay::default(),
            generator_id: 0,
        };
        case.conventional = conventional::simulate(&case, &mut ());
        Ok(case)
    }

    /// Resolves a design into its pack and total mass (docs/model.md §4, §8).
    /// The same case labelled as carrying generator option `id` (its vehicle's
    /// `generator` must be that option's).
    pub fn with_generator_id(mut self, id: u32) -> Case {
        self.generator_id = id;
        self
    }

    pub fn design_model(&self, d: &Design) -> DesignModel {
        let cat = &self.params.banks;
        let bank = &cat.bank[d.bank];
        let chem = cat.chemistry_of(d.bank);
        let gen_mass = self.params.vehicle.generator.mass_kg;
        DesignModel {
            mass_kg: self.params.vehicle.body.base_mass_kg()
                + d.banks as f64 * bank.mass_kg
                + chem.accessories_kg
                + gen_mass,
            soc_per_amp_step: self.dt_s / (3600.0 * bank.capacity_ah * d.banks as f64),
            pack: Pack::new(bank, chem, d.banks),
            soc_low: d.soc_low,
            soc_high: d.soc_high,
        }
    }

    /// Initial cost of a design (eq. 4-7 with tax, accessories and generator, plus the
    /// economics' optional capital lines): [`Case::capital`]'s total.
    pub fn initial_cost(&self, d: &Design) -> f64 {
        self.capital(d).total
    }

    /// The capital cost of a design line by line (docs/model.md §11 (capital)).
    pub fn capital(&self, d: &Design) -> econ::Capital {
        let cat = &self.params.banks;
        econ::capital::capital(
            &self.params.economics,
            d.banks,
            cat.bank[d.bank].price_money,
            cat.chemistry_of(d.bank).accessories_money,
            self.params.vehicle.generator.price_money,
        )
    }

    /// Mass a design adds to the van: its banks, the chemistry's accessories and the
    /// generator, kg (the payload it takes away, docs/model.md §11).
    pub fn added_mass_kg(&self, d: &Design) -> f64 {
        let cat = &self.params.banks;
        d.banks as f64 * cat.bank[d.bank].mass_kg
            + cat.chemistry_of(d.bank).accessories_kg
            + self.params.vehicle.generator.mass_kg
    }

    /// Number of steps.
    pub fn len(&self) -> usize {
        self.steps.len()
    }

    pub fn is_empty(&self) -> bool {
        self.steps.is_empty()
    }
}

/// A design resolved against a case.
#[derive(Debug, Clone, PartialEq)]
pub struct DesignModel {
    /// Total mass M = M_veh + M_cargo + M_ESS, kg.
    pub mass_kg: f64,
    pub pack: Pack,
    /// SOC change per ampere over one step: `dt/(3600·Q)`.
    pub soc_per_amp_step: f64,
    pub soc_low: f64,
    pub soc_high: f64,
}

/// Sums over one RAPS day (what the day loops, CPU or GPU, return).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DayTotals {
    pub fuel_l: f64,
    pub soc_final: f64,
    pub soc_min: f64,
    /// Σ|ΔSOC| of the clamped values.
    pub soc_throughput: f64,
    pub regen_j: f64,
    pub engine_charge_j: f64,
    pub service_j: f64,
    pub engine_on_s: f64,
    /// Stopped seconds with the engine off.
    pub idle_avoided_s: f64,
    pub no_root_steps: u32,
    pub over_current_steps: u32,
    pub overload_steps: u32,
    /// Steps whose SOC was clamped at 0 or SOC_max.
    pub clamped_steps: u32,
    /// Engine restarts: steps with the engine on after a step with it off (the engine runs
    /// when the day begins), each burning `restart_idle_s` of idle fuel (docs/model.md §9).
    pub restarts: u32,
    /// Σ R·I²·dt, J.
    pub loss_j: f64,
    /// Σ V_oc·I·dt, J (energy into the chemical store, eq. 3-41).
    pub stored_j: f64,
}

impl DayTotals {
    pub fn start(soc: f64) -> DayTotals {
        DayTotals {
            fuel_l: 0.0,
            soc_final: soc,
            soc_min: soc,
            soc_throughput: 0.0,
            regen_j: 0.0,
            engine_charge_j: 0.0,
            service_j: 0.0,
            engine_on_s: 0.0,
            idle_avoided_s: 0.0,
            no_root_steps: 0,
            over_current_steps: 0,
            overload_steps: 0,
            clamped_steps: 0,
            restarts: 0,
            loss_j: 0.0,
            stored_j: 0.0,
        }
    }
}

/// Every docs/model.md §15 output of one design on one case (serialised with units in the
/// field names; non-finite values as `"inf"`/`"nan"`, [`crate::nonfinite`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Evaluation {
    pub design: Design,
    pub day: DayTotals,
    pub fuel_l_per_day: f64,
    pub conventional_fuel_l_per_day: f64,
    /// The separate service unit's part of the conventional van's fuel, L/day (0 for the
    /// other service drives; priced and counted as diesel, docs/model.md §11).
    pub conventional_unit_fuel_l_per_day: f64,
    #[serde(rename = "plug_in_kwh_per_day")]
    pub plug_in_kwh: f64,
    #[serde(rename = "regen_kwh_per_day")]
    pub regen_kwh: f64,
    #[serde(rename = "engine_charge_kwh_per_day")]
    pub engine_charge_kwh: f64,
    #[serde(rename = "service_kwh_per_day")]
    pub service_kwh: f64,
    pub full_cycles_per_day: f64,
    /// [`flag`] bits.
    pub flags: u32,
    pub feasible: bool,
    pub costs: Costs,
    /// Tailpipe CO₂ of the RAPS van and of the conventional van, kg/day.
    pub co2_kg_per_day: f64,
    pub conventional_co2_kg_per_day: f64,
    /// CO₂ of the plug-in electricity at the grid's intensity, kg/day
    /// (`economics.grid_co2_kg_per_kwh`, docs/model.md §11).
    pub grid_co2_kg_per_day: f64,
    /// Tailpipe saved − grid added, kg/day.
    pub net_co2_saved_kg_per_day: f64,
    /// Pack life from the chemistry's cycle-life curve and calendar life, years (infinite
    /// without cycle-life data or cycling; docs/model.md §11).
    #[serde(with = "crate::nonfinite")]
    pub battery_life_years: f64,
    /// Packs bought after the first within the horizon for that life (priced into J only
    /// with `economics.battery_replacement`).
    pub battery_replacements: u32,
}

/// Simulates and evaluates one design (the float64 reference).
pub fn evaluate(case: &Case, d: &Design) -> Evaluation {
    let model = case.design_model(d);
    let day = raps::simulate(case, &model, &mut ());
    finish(case, d, &model, &day)
}

/// Turns a day's totals into the §15 outputs: end of day (§10), feasibility and cost (§11).
/// Shared by every backend, so they differ only in the day loop.
pub fn finish(case: &Case, d: &Design, model: &DesignModel, day: &DayTotals) -> Evaluation {
    let ctl = &case.params.vehicle.control;
    let econ_p = &case.params.economics;
    let soc_charge = econ::soc_charge(ctl.plug_in_target_soc, day.soc_final);
    let plug_in_kwh = model
        .pack
        .plug_in_kwh(soc_charge, econ_p.charger_efficiency);
    let mut flags = 0;
    if day.no_root_steps > 0 {
        flags |= flag::NO_ROOT;
    }
    if day.over_current_steps > 0 {
        flags |= flag::OVER_CURRENT;
    }
    if day.soc_min < model.pack.soc_floor - SOC_FLOOR_ALLOWANCE {
        flags |= flag::SOC_FLOOR;
    }
    if ctl.overload_rule == OverloadRule::MoreThanConventional
        && day.overload_steps > case.conventional.overload_steps
    {
        flags |= flag::OVERLOAD;
    }
    let feasible = flags == 0;
    let full_cycles_per_day = econ::full_cycles_per_day(day.soc_throughput, soc_charge);
    // §11: battery life at the day's depth of discharge 1 − SOC_min.
    let cat = &case.params.banks;
    let chem = cat.chemistry_of(d.bank);
    let life = econ::battery_life(
        econ_p,
        chem.life_throughput_efc(1.0 - day.soc_min),
        full_cycles_per_day,
        chem.calendar_life_years,
    );
    let pack_cost = econ::initial_cost(econ_p, d.banks, cat.bank[d.bank].price_money, 0.0, 0.0);
    let capital = case.capital(d);
    let alpha = econ::capital::alpha(econ_p, d.soc_low);
    let usage = econ::Usage {
        fuel_l_per_day: day.fuel_l,
        conventional_fuel_l_per_day: case.conventional.fuel_l,
        conventional_unit_fuel_l_per_day: case.conventional.unit_fuel_l,
        plug_in_kwh_per_day: plug_in_kwh,
        restarts_per_day: day.restarts as f64,
        added_mass_kg: case.added_mass_kg(d),
        degradation: if alpha == 1.0 {
            0.0
        } else {
            (alpha - 1.0) * capital.batteries
        },
    };
    let costs = econ::costs(
        econ_p,
        &usage,
        &capital,
        econ::Packs {
            pack: pack_cost,
            life,
        },
        feasible,
    );
    let conventional_co2 =
        econ_p.conventional_co2_kg_per_day(case.conventional.fuel_l, case.conventional.unit_fuel_l);
    // Tailpipe saved − grid added (`(L_c − L)·co2` without a separate unit, as before it).
    let net_co2_saved = if case.conventional.unit_fuel_l == 0.0 {
        (case.conventional.fuel_l - day.fuel_l) * econ_p.co2_kg_per_l
    } else {
        conventional_co2 - day.fuel_l * econ_p.co2_kg_per_l
    } - plug_in_kwh * econ_p.grid_co2_kg_per_kwh;
    Evaluation {
        design: *d,
        day: *day,
        fuel_l_per_day: day.fuel_l,
        conventional_fuel_l_per_day: case.conventional.fuel_l,
        conventional_unit_fuel_l_per_day: case.conventional.unit_fuel_l,
        plug_in_kwh,
        regen_kwh: day.regen_j / 3.6e6,
        engine_charge_kwh: day.engine_charge_j / 3.6e6,
        service_kwh: day.service_j / 3.6e6,
        full_cycles_per_day,
        flags,
        feasible,
        costs,
        co2_kg_per_day: day.fuel_l * econ_p.co2_kg_per_l,
        conventional_co2_kg_per_day: conventional_co2,
        grid_co2_kg_per_day: plug_in_kwh * econ_p.grid_co2_kg_per_kwh,
        net_co2_saved_kg_per_day: net_co2_saved,
        battery_life_years: life.life_years,
        battery_replacements: life.replacements,
    }
}
