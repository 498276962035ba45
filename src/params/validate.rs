//! Every parameter's physical range, in one place: a table per part (vehicle, battery
//! catalogue, economics) that says, for each number, which values are physical, plus the
//! few rules that relate two numbers (idle below maximum speed, SOC start below SOC_max, …)
//! and the shape of every look-up table.
//!
//! The rules, in short: masses, costs and prices ≥ 0 and finite; efficiencies and fractions
//! in (0, 1]; ratios, currents, voltages, torques, capacities and resistances above 0; SOC
//! values in [0, 1]; breakpoints strictly increasing; OCV curves inside [0, 1] in SOC with
//! voltages above 0 that never fall; the horizon 0 < years ≤ 100 and 0 < days per year ≤ 366;
//! at most 64 banks with unique names. A [`Violation`] names the field (as a `--set` path
//! would, within its part) and what was expected; [`crate::params::Params::load`] adds where
//! the value came from (`--set`, a flag, or `file:line`).

use crate::econ::Economics;
use crate::params::Catalogue;
use crate::vehicle::{Bank, Chemistry, Vehicle};

/// A value outside its range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{path}: {expected}")]
pub struct Violation {
    /// Field within its part, e.g. `body.cargo_mass_kg`, `bank.EV12_140X.price_money`,
    /// `driveline.gear_ratios[2]`.
    pub path: String,
    /// What was expected and what was found.
    pub expected: String,
    /// Other fields the rule involves (an override of any of them is blamed too).
    pub related: Vec<String>,
}

impl Violation {
    fn new(path: impl Into<String>, expected: impl Into<String>) -> Self {
        Violation {
            path: path.into(),
            expected: expected.into(),
            related: Vec::new(),
        }
    }

    fn with(mut self, related: &str) -> Self {
        self.related.push(related.to_string());
        self
    }
}

/// The heaviest vehicle (kerb mass, and rotating mass) accepted, kg.
pub const MAX_BODY_MASS_KG: f64 = 40_000.0;
/// The heaviest cargo accepted, kg (the fleet manifests' ceiling too).
pub const MAX_CARGO_MASS_KG: f64 = 30_000.0;

/// A physical range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Range {
    /// Finite and > 0.
    Positive,
    /// Finite and ≥ 0.
    NonNegative,
    /// In (0, 1]: efficiencies and fractions that cannot be zero.
    Fraction,
    /// In [0, 1]: SOC values and fractions that may be zero.
    Unit,
    /// In (lo, hi].
    AboveUpTo(f64, f64),
    /// In [0, hi].
    UpTo(f64),
}

impl Range {
    pub fn contains(self, v: f64) -> bool {
        v.is_finite()
            && match self {
                Range::Positive => v > 0.0,
                Range::NonNegative => v >= 0.0,
                Range::Fraction => v > 0.0 && v <= 1.0,
                Range::Unit => (0.0..=1.0).contains(&v),
                Range::AboveUpTo(lo, hi) => v > lo && v <= hi,
                Range::UpTo(hi) => (0.0..=hi).contains(&v),
            }
    }

    /// "a finite number > 0", "a number in (0, 1]", …
    pub fn describe(self) -> String {
        match self {
            Range::Positive => "a finite number > 0".into(),
            Range::NonNegative => "a finite number ≥ 0".into(),
            Range::Fraction => "a number in (0, 1]".into(),
            Range::Unit => "a number in [0, 1]".into(),
            Range::AboveUpTo(lo, hi) => format!("a number in ({lo}, {hi}]"),
            Range::UpTo(hi) => format!("a number in [0, {hi}]"),
        }
    }

    fn check(self, path: &str, v: f64) -> Result<(), Violation> {
        if self.contains(v) {
            Ok(())
        } else {
            Err(Violation::new(
                path,
                format!("expected {}, found {v}", self.describe()),
            ))
        }
    }
}

/// One number of a part.
struct Scalar<T> {
    path: &'static str,
    get: fn(&T) -> f64,
    range: Range,
}

/// How the entries of a list must be ordered.
#[derive(Clone, Copy, PartialEq)]
enum Order {
    Any,
    /// Strictly increasing (breakpoints).
    Increasing,
    /// Never falling (an OCV curve may be flat).
    NonDecreasing,
    /// Never rising (cycle life against depth of discharge).
    NonIncreasing,
}

/// A list of numbers (a table's breakpoints or values).
struct List<T> {
    path: &'static str,
    get: fn(&T) -> &[f64],
    range: Range,
    order: Order,
    /// Fewest and most entries.
    len: (usize, usize),
}

/// `rules![T; "path" => |t| t.field, Range; …]`: a table of [`Scalar`] rules on `T`.
macro_rules! rules {
    ($t:ty; $($path:literal => |$v:ident| $e:expr, $range:expr;)*) => {
        &[$(Scalar::<$t> { path: $path, get: |$v: &$t| $e, range: $range }),*]
    };
}

/// `lists![T; "path" => |t| t.list, Range, Order, (fewest, most); …]`: [`List`] rules.
macro_rules! lists {
    ($t:ty; $($path:literal => |$v:ident| $e:expr, $range:expr, $order:expr, $len:expr;)*) => {
        &[$(List::<$t> { path: $path, get: |$v: &$t| &$e, range: $range, order: $order, len: $len }),*]
    };
}

use Order::{Any, Increasing, NonDecreasing, NonIncreasing};
use Range::*;

/// The vehicle's numbers (docs/model.md §4–§9).
#[rustfmt::skip]
const VEHICLE: &[Scalar<Vehicle>] = rules![Vehicle;
    // Physical ceilings (a class-8 truck's 36 t, a 30 t payload, a 1.5 m wheel, a 15 m²
    // front): a finite but absurd body would give infinite forces and no flag.
    "body.vehicle_mass_kg" => |v| v.body.vehicle_mass_kg, AboveUpTo(0.0, MAX_BODY_MASS_KG);
    "body.cargo_mass_kg" => |v| v.body.cargo_mass_kg, UpTo(MAX_CARGO_MASS_KG);
    "body.rotating_mass_kg" => |v| v.body.rotating_mass_kg, UpTo(MAX_BODY_MASS_KG);
    "body.wheel_radius_m" => |v| v.body.wheel_radius_m, AboveUpTo(0.0, 1.5);
    "body.frontal_area_m2" => |v| v.body.frontal_area_m2, UpTo(15.0);
    "body.drag_coefficient" => |v| v.body.drag_coefficient, UpTo(3.0);
    "body.rolling_resistance" => |v| v.body.rolling_resistance, UpTo(0.5);
    "body.air_density_kgpm3" => |v| v.body.air_density_kgpm3, UpTo(3.0);
    "body.gravity_mps2" => |v| v.body.gravity_mps2, AboveUpTo(0.0, 30.0);
    "driveline.final_drive_ratio" => |v| v.driveline.final_drive_ratio, Positive;
    "driveline.transmission_efficiency" => |v| v.driveline.transmission_efficiency, Fraction;
    "driveline.final_drive_efficiency" => |v| v.driveline.final_drive_efficiency, Fraction;
    "engine.displacement_l" => |v| v.engine.displacement_l, Positive;
    "engine.bore_m" => |v| v.engine.bore_m, Positive;
    "engine.stroke_m" => |v| v.engine.stroke_m, Positive;
    "engine.strokes" => |v| v.engine.strokes, Positive;
    "engine.idle_rpm" => |v| v.engine.idle_rpm, Positive;
    "engine.max_rpm" => |v| v.engine.max_rpm, Positive;
    "engine.charge_idle_rpm" => |v| v.engine.charge_idle_rpm, Positive;
    "engine.willans_e" => |v| v.engine.willans_e, Fraction;
    "engine.gas_exchange_loss_bar" => |v| v.engine.gas_exchange_loss_bar, NonNegative;
    "engine.k1_pa" => |v| v.engine.k1_pa, NonNegative;
    "engine.k2" => |v| v.engine.k2, NonNegative;
    "engine.k3_s2pm2" => |v| v.engine.k3_s2pm2, NonNegative;
    "engine.k4_m" => |v| v.engine.k4_m, Positive;
    "engine.boost_ratio" => |v| v.engine.boost_ratio, Positive;
    "engine.resist_torque_nm" => |v| v.engine.resist_torque_nm, NonNegative;
    "engine.accessory_power_w" => |v| v.engine.accessory_power_w, UpTo(MAX_ACCESSORY_W);
    "engine.restart_idle_s" => |v| v.engine.restart_idle_s, UpTo(600.0);
    "engine.lhv_mjpkg" => |v| v.engine.lhv_mjpkg, Positive;
    "engine.fuel_density_kgpl" => |v| v.engine.fuel_density_kgpl, Positive;
    "generator.ratio" => |v| v.generator.ratio, Positive;
    "generator.link_efficiency" => |v| v.generator.link_efficiency, Fraction;
    "generator.bus_voltage_v" => |v| v.generator.bus_voltage_v, Positive;
    "generator.mass_kg" => |v| v.generator.mass_kg, NonNegative;
    "generator.price_money" => |v| v.generator.price_money, NonNegative;
    "control.regen_fraction" => |v| v.control.regen_fraction, Unit;
    "control.regen_min_speed_kmh" => |v| v.control.regen_min_speed_kmh, NonNegative;
    "control.soc_max" => |v| v.control.soc_max, Fraction;
    "control.soc_initial" => |v| v.control.soc_initial, Unit;
    "control.efficient_engine_min" => |v| v.control.efficient_engine_min, Unit;
    "control.power_electronics_efficiency" => |v| v.control.power_electronics_efficiency, Fraction;
    "control.coulombic_efficiency" => |v| v.control.coulombic_efficiency, Fraction;
    "control.plug_in_target_soc" => |v| v.control.plug_in_target_soc, Fraction;
    "control.idle_shutdown_delay_s" => |v| v.control.idle_shutdown_delay_s, UpTo(crate::vehicle::controller::MAX_SHUTDOWN_DELAY_S);
    // The conventional van's service drive η (engine belt, alternator; docs/model.md §9).
    "service_drive.efficiency" => |v| v.service_drive.efficiency, Fraction;
];

/// The vehicle's tables (at most 16 breakpoints each: the GPU kernel's fixed arrays).
#[rustfmt::skip]
const VEHICLE_LISTS: &[List<Vehicle>] = lists![Vehicle;
    "driveline.gear_ratios" => |v| v.driveline.gear_ratios, Positive, Any, (1, 16);
    "driveline.upshift_kmh" => |v| v.driveline.upshift_kmh, NonNegative, Increasing, (0, 15);
    "engine.max_torque_rpm" => |v| v.engine.max_torque_rpm, NonNegative, Increasing, (1, 16);
    "engine.max_torque_nm" => |v| v.engine.max_torque_nm, Positive, Any, (1, 16);
    "generator.speed_rpm" => |v| v.generator.speed_rpm, NonNegative, Increasing, (1, 16);
    "generator.max_current_a" => |v| v.generator.max_current_a, NonNegative, Any, (1, 16);
    "generator.efficiency" => |v| v.generator.efficiency, Unit, Any, (1, 16);
    // The separate unit's fuel map: service powers up to 100 kW, rates up to 50 L/h (a
    // trailer unit burns at most a few), never falling with load.
    "service_drive.unit_load_w" => |v| v.service_drive.unit_load_w, UpTo(100_000.0), Increasing, (2, 16);
    "service_drive.unit_fuel_l_per_h" => |v| v.service_drive.unit_fuel_l_per_h, UpTo(50.0), NonDecreasing, (2, 16);
];

/// A chemistry's numbers (`chemistry.NAME.…`).
#[rustfmt::skip]
const CHEMISTRY: &[Scalar<Chemistry>] = rules![Chemistry;
    "nominal_v" => |c| c.nominal_v, Positive;
    "accessories_money" => |c| c.accessories_money, NonNegative;
    "accessories_kg" => |c| c.accessories_kg, NonNegative;
];

/// A chemistry's OCV curve: SOC breakpoints and voltages.
#[rustfmt::skip]
const CHEMISTRY_LISTS: &[List<Chemistry>] = lists![Chemistry;
    "ocv_soc" => |c| c.ocv_soc, Unit, Increasing, (1, 16);
    "ocv_v" => |c| c.ocv_v, Positive, NonDecreasing, (1, 16);
    "cycle_life_dod" => |c| c.cycle_life_dod, Fraction, Increasing, (0, crate::vehicle::battery::MAX_LIFE_BREAKPOINTS);
    "cycle_life" => |c| c.cycle_life, Positive, NonIncreasing, (0, crate::vehicle::battery::MAX_LIFE_BREAKPOINTS);
];

/// A bank's numbers (`bank.NAME.…`, Tables 3-1 and 4-3).
#[rustfmt::skip]
const BANK: &[Scalar<Bank>] = rules![Bank;
    "nominal_v" => |b| b.nominal_v, Positive;
    "capacity_ah" => |b| b.capacity_ah, Positive;
    "mass_kg" => |b| b.mass_kg, NonNegative;
    "price_money" => |b| b.price_money, NonNegative;
    "dod_max" => |b| b.dod_max, Fraction;
    "discharge_current_a" => |b| b.discharge_current_a, Positive;
    "discharge_voltage_v" => |b| b.discharge_voltage_v, Positive;
    "resistance_ohm" => |b| b.resistance_ohm, Positive;
    "charge_voltage_v" => |b| b.charge_voltage_v, Positive;
    "charge_current_a" => |b| b.charge_current_a, Positive;
];

/// Prices and horizon (docs/model.md §11).
#[rustfmt::skip]
const ECONOMICS: &[Scalar<Economics>] = rules![Economics;
    "price_year" => |e| e.price_year as f64, AboveUpTo(1989.0, 2100.0);
    "fuel_price_per_l" => |e| e.fuel_price_per_l, NonNegative;
    "diesel_price_per_l" => |e| e.diesel_price_per_l.unwrap_or(0.0), NonNegative;
    "electricity_price_per_kwh" => |e| e.electricity_price_per_kwh, NonNegative;
    "days_per_year" => |e| e.days_per_year, AboveUpTo(0.0, 366.0);
    "years" => |e| e.years, AboveUpTo(0.0, 100.0);
    "battery_tax" => |e| e.battery_tax, Unit;
    "charger_efficiency" => |e| e.charger_efficiency, Fraction;
    "co2_kg_per_l" => |e| e.co2_kg_per_l, NonNegative;
    "diesel_co2_kg_per_l" => |e| e.diesel_co2_kg_per_l, NonNegative;
    "grid_co2_kg_per_kwh" => |e| e.grid_co2_kg_per_kwh, UpTo(2.0);
    "infeasible_penalty" => |e| e.infeasible_penalty, NonNegative;
    "hardware_price_factor" => |e| e.hardware_price_factor, AboveUpTo(0.0, 100.0);
    "discount_rate" => |e| e.discount_rate, AboveUpTo(-0.5, 1.0);
    "fuel_escalation" => |e| e.fuel_escalation, AboveUpTo(-0.5, 1.0);
    // The capital lines and optional terms of docs/model.md §11 (capital, carbon, payload):
    // ceilings far above any published figure (a retrofit day is 8 h; Level 2 chargers
    // US$500–700, Orange & Rockland Utilities; the EPA's 2023 social cost of carbon
    // US$190/t), so a unit slip (cents for dollars) is caught and a real price never is.
    "installation_hours" => |e| e.installation_hours, UpTo(200.0);
    "installation_rate_per_h" => |e| e.installation_rate_per_h, UpTo(1000.0);
    "reefer_conversion_money" => |e| e.reefer_conversion_money, UpTo(100_000.0);
    "start_stop_money" => |e| e.start_stop_money, UpTo(20_000.0);
    "charger_money" => |e| e.charger_money, UpTo(50_000.0);
    "restart_wear_per_restart" => |e| e.restart_wear_per_restart, UpTo(10.0);
    "carbon_price_per_t" => |e| e.carbon_price_per_t, UpTo(2000.0);
    "payload_value_per_kg_year" => |e| e.payload_value_per_kg_year, UpTo(1000.0);
    // K_D of eq. 6-1 (0: off); see economics() for its floor.
    "degradation_k_d" => |e| e.degradation_k_d, UpTo(100.0);
];

/// Most banks in a catalogue (the GPU kernel's bank table).
pub const MAX_BANKS_IN_CATALOGUE: usize = 64;

fn scalars<T>(rules: &[Scalar<T>], prefix: &str, t: &T) -> Result<(), Violation> {
    for r in rules {
        r.range.check(&format!("{prefix}{}", r.path), (r.get)(t))?;
    }
    Ok(())
}

fn lists<T>(rules: &[List<T>], prefix: &str, t: &T) -> Result<(), Violation> {
    for r in rules {
        let path = format!("{prefix}{}", r.path);
        let xs = (r.get)(t);
        let (lo, hi) = r.len;
        if xs.len() < lo || xs.len() > hi {
            return Err(Violation::new(
                &path,
                format!("expected {lo} to {hi} values, found {}", xs.len()),
            ));
        }
        for (i, x) in xs.iter().enumerate() {
            r.range.check(&format!("{path}[{i}]"), *x)?;
        }
        let bad = match r.order {
            Any => None,
            Increasing => xs.windows(2).position(|w| w[1] <= w[0]),
            NonDecreasing => xs.windows(2).position(|w| w[1] < w[0]),
            NonIncreasing => xs.windows(2).position(|w| w[1] > w[0]),
        };
        if let Some(i) = bad {
            let how = match r.order {
                Increasing => "strictly increasing",
                NonIncreasing => "never increasing",
                _ => "never decreasing",
            };
            return Err(Violation::new(
                format!("{path}[{}]", i + 1),
                format!("expected {how} values, found {} after {}", xs[i + 1], xs[i]),
            ));
        }
    }
    Ok(())
}

fn same_len(a: &str, xa: &[f64], b: &str, xb: &[f64]) -> Result<(), Violation> {
    if xa.len() == xb.len() {
        Ok(())
    } else {
        Err(Violation::new(
            b,
            format!(
                "expected as many values as {a} has breakpoints ({}), found {}",
                xa.len(),
                xb.len()
            ),
        )
        .with(a))
    }
}

/// Checks every number and table of a vehicle.
/// Largest accessory power carried by the engine, W (a 250 A alternator at 14 V is 3.5 kW).
pub const MAX_ACCESSORY_W: f64 = 20_000.0;

/// The anchors' ranges: labels in (0, 150] mpg (the label equations need < 306 mpg), idle
/// in (0, 50] L/h, the test cargo in [0, 20000] kg, a sibling's mass and area above 0.
fn anchors(a: &crate::vehicle::Anchors) -> Result<(), Violation> {
    Range::AboveUpTo(0.0, 150.0).check("anchors.city_label_mpg", a.city_label_mpg)?;
    Range::AboveUpTo(0.0, 150.0).check("anchors.highway_label_mpg", a.highway_label_mpg)?;
    Range::AboveUpTo(0.0, 50.0).check("anchors.idle_l_per_h", a.idle_l_per_h)?;
    if let Some(m) = a.test_vehicle_mass_kg {
        Range::Positive.check("anchors.test_vehicle_mass_kg", m)?;
    }
    if let Some(area) = a.test_frontal_area_m2 {
        Range::Positive.check("anchors.test_frontal_area_m2", area)?;
    }
    Range::UpTo(20_000.0).check("anchors.test_cargo_kg", a.test_cargo_kg)
}

pub fn vehicle(v: &Vehicle) -> Result<(), Violation> {
    scalars(VEHICLE, "", v)?;
    if let Some(a) = &v.anchors {
        anchors(a)?;
    }
    lists(VEHICLE_LISTS, "", v)?;
    let d = &v.driveline;
    if d.upshift_kmh.len() + 1 != d.gear_ratios.len() {
        return Err(Violation::new(
            "driveline.upshift_kmh",
            format!(
                "expected {} upshift speeds for {} gears, found {}",
                d.gear_ratios.len() - 1,
                d.gear_ratios.len(),
                d.upshift_kmh.len()
            ),
        )
        .with("driveline.gear_ratios"));
    }
    let e = &v.engine;
    same_len(
        "engine.max_torque_rpm",
        &e.max_torque_rpm,
        "engine.max_torque_nm",
        &e.max_torque_nm,
    )?;
    if e.idle_rpm >= e.max_rpm {
        return Err(Violation::new(
            "engine.idle_rpm",
            format!(
                "expected less than engine.max_rpm ({}), found {}",
                e.max_rpm, e.idle_rpm
            ),
        )
        .with("engine.max_rpm"));
    }
    if !(e.idle_rpm..=e.max_rpm).contains(&e.charge_idle_rpm) {
        return Err(Violation::new(
            "engine.charge_idle_rpm",
            format!(
                "expected a speed from engine.idle_rpm ({}) to engine.max_rpm ({}), found {}",
                e.idle_rpm, e.max_rpm, e.charge_idle_rpm
            ),
        )
        .with("engine.idle_rpm")
        .with("engine.max_rpm"));
    }
    let g = &v.generator;
    same_len(
        "generator.speed_rpm",
        &g.speed_rpm,
        "generator.max_current_a",
        &g.max_current_a,
    )?;
    same_len(
        "generator.speed_rpm",
        &g.speed_rpm,
        "generator.efficiency",
        &g.efficiency,
    )?;
    same_len(
        "service_drive.unit_load_w",
        &v.service_drive.unit_load_w,
        "service_drive.unit_fuel_l_per_h",
        &v.service_drive.unit_fuel_l_per_h,
    )?;
    let c = &v.control;
    if let Some(x) = c.aux_drive_efficiency {
        return Err(Violation::new(
            "control.aux_drive_efficiency",
            format!(
                "found {x}, but the conventional van's service drive is now its own table: \
[service_drive] with kind = \"engine_belt\" | \"alternator\" | \"separate_unit\" and \
efficiency = {x} (docs/model.md §9); remove control.aux_drive_efficiency"
            ),
        ));
    }
    for (name, x) in [
        ("control.soc_initial", c.soc_initial),
        ("control.plug_in_target_soc", c.plug_in_target_soc),
    ] {
        if x > c.soc_max {
            return Err(Violation::new(
                name,
                format!("expected ≤ control.soc_max ({}), found {x}", c.soc_max),
            )
            .with("control.soc_max"));
        }
    }
    Ok(())
}

/// Checks the chemistries and banks of a catalogue.
pub fn catalogue(cat: &Catalogue) -> Result<(), Violation> {
    if cat.bank.is_empty() || cat.bank.len() > MAX_BANKS_IN_CATALOGUE {
        return Err(Violation::new(
            "bank",
            format!(
                "expected 1 to {MAX_BANKS_IN_CATALOGUE} battery banks, found {}",
                cat.bank.len()
            ),
        ));
    }
    for (name, c) in &cat.chemistry {
        let prefix = format!("chemistry.{name}.");
        scalars(CHEMISTRY, &prefix, c)?;
        lists(CHEMISTRY_LISTS, &prefix, c)?;
        same_len(
            &format!("{prefix}ocv_soc"),
            &c.ocv_soc,
            &format!("{prefix}ocv_v"),
            &c.ocv_v,
        )?;
        // Battery life (docs/model.md §11): an optional curve and an optional calendar life.
        same_len(
            &format!("{prefix}cycle_life_dod"),
            &c.cycle_life_dod,
            &format!("{prefix}cycle_life"),
            &c.cycle_life,
        )?;
        if let Some(y) = c.calendar_life_years {
            AboveUpTo(0.0, 100.0).check(&format!("{prefix}calendar_life_years"), y)?;
        }
    }
    let mut seen = std::collections::BTreeMap::new();
    for (i, b) in cat.bank.iter().enumerate() {
        if b.name.trim().is_empty() {
            return Err(Violation::new(
                format!("bank[{i}].name"),
                "expected a name, found an empty one",
            ));
        }
        let prefix = format!("bank.{}.", b.name);
        // Named by index: either entry's name may be the one an override changed.
        if let Some(first) = seen.insert(&b.name, i) {
            return Err(Violation::new(
                format!("bank[{i}].name"),
                format!("expected unique bank names, found `{}` twice", b.name),
            )
            .with(&format!("bank[{first}].name")));
        }
        if !cat.chemistry.contains_key(&b.chemistry) {
            return Err(Violation::new(
                format!("{prefix}chemistry"),
                format!(
                    "unknown chemistry `{}`, expected one of {}",
                    b.chemistry,
                    cat.chemistry.keys().cloned().collect::<Vec<_>>().join(", ")
                ),
            ));
        }
        scalars(BANK, &prefix, b)?;
    }
    Ok(())
}

/// The smallest `K_D` of eq. 6-1 accepted: α = e^(DOD/K_D) stays below e^20 at a full
/// discharge (the thesis gives no value: K_D is to be fitted per pack to its data sheet).
pub const MIN_DEGRADATION_K_D: f64 = 0.05;

/// Checks prices and horizon.
pub fn economics(e: &Economics) -> Result<(), Violation> {
    scalars(ECONOMICS, "", e)?;
    let k = e.degradation_k_d;
    if k != 0.0 && k < MIN_DEGRADATION_K_D {
        return Err(Violation::new(
            "degradation_k_d",
            format!(
                "0 (off) or at least {MIN_DEGRADATION_K_D} (α = e^(DOD/K_D) ≤ e^20), found {k}"
            ),
        ));
    }
    if k != 0.0 && e.battery_replacement {
        return Err(Violation::new(
            "degradation_k_d",
            "the thesis' α rule (eq. 6-1) is an alternative to battery_replacement: set one \
             of them, not both",
        )
        .with("battery_replacement"));
    }
    Ok(())
}

/// Every path a rule covers, with its range (`*` for a bank or chemistry name): the list
/// behind the README's validation rules, and what the test that every number has a range
/// checks against.
pub fn covered() -> Vec<(String, String)> {
    let mut v = Vec::new();
    let mut put = |part: &str, path: String, range: Range| {
        v.push((format!("{part}.{path}"), range.describe()));
    };
    for r in VEHICLE {
        put("vehicle", r.path.into(), r.range);
    }
    for r in VEHICLE_LISTS {
        put("vehicle", r.path.into(), r.range);
    }
    for r in CHEMISTRY {
        put("banks", format!("chemistry.*.{}", r.path), r.range);
    }
    for r in CHEMISTRY_LISTS {
        put("banks", format!("chemistry.*.{}", r.path), r.range);
    }
    put(
        "banks",
        "chemistry.*.calendar_life_years".into(),
        AboveUpTo(0.0, 100.0),
    );
    for r in BANK {
        put("banks", format!("bank.*.{}", r.path), r.range);
    }
    for r in ECONOMICS {
        put("economics", r.path.into(), r.range);
    }
    v
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::Params;

    /// Every number of the parameters (as `raps params` prints them) has a range here: a new
    /// field needs a rule.
    #[test]
    fn every_number_has_a_range() {
        let p = Params::defaults();
        let json = serde_json::to_value(&p).unwrap();
        let covered: std::collections::BTreeSet<String> =
            covered().into_iter().map(|(p, _)| p).collect();
        fn leaves(v: &serde_json::Value, path: String, out: &mut Vec<String>) {
            match v {
                serde_json::Value::Number(_) => out.push(path),
                serde_json::Value::Array(a) if a.iter().all(|x| x.is_number()) => out.push(path),
                serde_json::Value::Array(a) => {
                    for x in a {
                        leaves(x, format!("{path}.*"), out);
                    }
                }
                serde_json::Value::Object(m) => {
                    for (k, x) in m {
                        let key = if path.ends_with("banks.chemistry") {
                            "*"
                        } else {
                            k
                        };
                        leaves(x, format!("{path}.{key}"), out);
                    }
                }
                _ => {}
            }
        }
        let mut all = Vec::new();
        leaves(&json, String::new(), &mut all);
        let missing: Vec<String> = all
            .into_iter()
            .map(|p| p.trim_start_matches('.').to_string())
            .filter(|p| !covered.contains(p))
            .collect();
        assert!(missing.is_empty(), "numbers without a range: {missing:?}");
    }

    #[test]
    fn violations_name_the_field() {
        let mut p = Params::defaults();
        p.vehicle.engine.max_torque_rpm[2] = 10.0;
        let v = vehicle(&p.vehicle).unwrap_err();
        assert_eq!(v.path, "engine.max_torque_rpm[2]");
        let mut p = Params::defaults();
        p.banks.chemistry.get_mut("lfp").unwrap().ocv_soc[9] = 1.5;
        assert_eq!(
            catalogue(&p.banks).unwrap_err().to_string(),
            "chemistry.lfp.ocv_soc[9]: expected a number in [0, 1], found 1.5"
        );
        let mut p = Params::defaults();
        p.economics.years = f64::INFINITY;
        assert_eq!(
            economics(&p.economics).unwrap_err().to_string(),
            "years: expected a number in (0, 100], found inf"
        );
    }
}
