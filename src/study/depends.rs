//! What the conclusion depends on: the day's optimum re-optimised with one assumption changed
//! at a time, and with the thesis-like and permissive settings added one after another.
//!
//! The assumptions ([`Factor`]) are the ones the gap to the thesis hangs on: the idle fuel
//! rate (idle speed and engine resistance of the thesis-like preset), the engine's Willans
//! slope, the conventional van's reefer drive (η_aux), the stop policy (a shutdown delay), the
//! regen rule and the overload rule; and, one at a time only, the engine anchored to measured
//! idle and EPA fuel (the anchored V8 van's engine fit on the thesis' van, docs/model.md §6)
//! and the fuel of every engine restart (docs/model.md §9), and the conventional van's two other
//! named service-load baselines at their cited defaults, an alternator-fed reefer and a separate
//! unit with its own fuel (docs/model.md §9, "The conventional van's service drive"). Each
//! [`Scenario`] records exactly which parameters
//! differ from the default ([`changes`], a comparison of the two parameter sets, not a
//! list kept by hand), the conventional van's fuel, and the best design found by
//! [`super::search`] (the study grid thinned and refined: ~15 % of its designs).
//!
//! The cumulative chain ([`CHAIN`]) goes from our default to "all thesis-like/permissive":
//! its first three steps give the thesis-like preset exactly (a test checks it); the stop
//! delays are one-at-a-time only, since the thesis and our default both stop the engine at
//! once. Effects depend on the order: one-at-a-time effects do not add up to the cumulative
//! total.
//!
//! Main types: [`Factor`], [`Scenario`], [`Depends`]; the stage is [`run`].

use super::search::{self, SearchConfig};
use super::{StudyConfig, StudyError};
use crate::cycle::{DriveCycle, ServiceLoad};
use crate::design::Design;
use crate::eval::Evaluator;
use crate::params::{ParamSources, Params};
use crate::progress::Progress;
use crate::sim::trace::{Observer, TraceRow};
use crate::sim::{Case, Evaluation};
use crate::sweep::GridRequest;
use crate::vehicle::{OverloadRule, RegenRule, ServiceDrive, ServiceDriveKind};
use serde::Serialize;
use std::time::Instant;

/// One assumption the conclusion may hang on, at its thesis-like or permissive setting.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum Factor {
    /// The thesis-like preset's idle speed and engine resistance `T_R`.
    IdleFuelRate,
    /// The thesis-like preset's Willans slope `e` (fuel per unit of work, at idle too).
    EngineEfficiency,
    /// The thesis-like preset's η_aux: how the conventional van drives its reefer.
    ReeferDrive,
    /// The RAPS van idles this long at every stop before it shuts the engine down.
    StopDelay { seconds: f64 },
    /// Regen by the pre-amendment `wheel_only` rule (creates shaft work, docs/model.md §9).
    RegenWheelOnly,
    /// Overload steps never make a design infeasible.
    OverloadIgnored,
    /// The engine fit of the anchored V8 van ([`ANCHORED_PRESET`]: Willans slope, gas-exchange
    /// loss, resistance torque, accessory power, transmission efficiency) on the thesis' van:
    /// idle and driving fuel anchored to measurements instead of to the thesis.
    AnchoredEngine,
    /// Every engine restart of the RAPS van burns [`RESTART_IDLE_S`] of idle fuel (the
    /// thesis and our default: restarts are free).
    RestartFuel,
    /// The conventional van feeds its reefer through the OEM alternator at the cited
    /// efficiency ([`ServiceDrive::cited`]: alternator 0.55 × belt 0.98, Remy) instead of the
    /// thesis' lossless belt.
    AlternatorDrive,
    /// The conventional van's reefer is a separate unit burning its own fuel by the default
    /// map ([`ServiceDrive::cited`]); the van's engine carries no service load.
    SeparateUnit,
}

/// Seconds of idle fuel per warm restart: Argonne measured a warm restart at about 10 s of
/// idling or less (Gaines, Rask & Keller, "Which Is Greener: Idle, or Stop and Restart?",
/// TRB 2013; DOE VTO Fact of the Week #1239, 2022).
pub const RESTART_IDLE_S: f64 = 10.0;

/// The anchored preset whose engine [`Factor::AnchoredEngine`] puts into the default van.
pub const ANCHORED_PRESET: &str = "chevrolet_express_1500";

/// The presets the factors take their settings from.
#[derive(Debug, Clone)]
pub struct References {
    /// The thesis-like preset (`thesis_like`).
    pub thesis_like: Params,
    /// The anchored V8 van ([`ANCHORED_PRESET`]).
    pub anchored: Params,
}

impl References {
    /// The embedded presets with the default banks and prices.
    pub fn load() -> Result<References, StudyError> {
        Ok(References {
            thesis_like: thesis_like_params()?,
            anchored: preset_params(ANCHORED_PRESET)?,
        })
    }
}

/// The cumulative chain from our default to every thesis-like and permissive setting; the
/// first [`THESIS_LIKE_STEPS`] make the thesis-like preset.
pub const CHAIN: [Factor; 5] = [
    Factor::IdleFuelRate,
    Factor::EngineEfficiency,
    Factor::ReeferDrive,
    Factor::RegenWheelOnly,
    Factor::OverloadIgnored,
];

/// How many of [`CHAIN`]'s first factors are the thesis-like preset's.
pub const THESIS_LIKE_STEPS: usize = 3;

/// Shutdown delays tried one at a time, s (the thesis and our default: 0 s).
pub const STOP_DELAYS_S: [f64; 2] = [30.0, 120.0];

/// Fields of [`Params`] that name a preset rather than describe the van.
const NAMES: [&str; 2] = ["vehicle.name", "vehicle.description"];

impl Factor {
    /// Every factor tried one at a time: the chain, the stop delays, the anchored engine,
    /// restart fuel and the two other service-load baselines.
    pub fn one_at_a_time() -> Vec<Factor> {
        CHAIN
            .into_iter()
            .chain(STOP_DELAYS_S.map(|seconds| Factor::StopDelay { seconds }))
            .chain([
                Factor::AnchoredEngine,
                Factor::RestartFuel,
                Factor::AlternatorDrive,
                Factor::SeparateUnit,
            ])
            .collect()
    }

    /// Whether the factor sets the conventional van's reefer drive (`[service_drive]`): the
    /// thesis-like drive and the two cited baselines set the same parameters.
    pub fn is_reefer_drive(self) -> bool {
        matches!(
            self,
            Factor::ReeferDrive | Factor::AlternatorDrive | Factor::SeparateUnit
        )
    }

    /// The assumption's name: `idle fuel rate`, `stop policy`, ….
    pub fn name(self) -> &'static str {
        match self {
            Factor::IdleFuelRate => "idle fuel rate",
            Factor::EngineEfficiency => "engine efficiency",
            Factor::ReeferDrive => "reefer drive path",
            Factor::StopDelay { .. } => "stop policy",
            Factor::RegenWheelOnly => "regen rule",
            Factor::OverloadIgnored => "overload rule",
            Factor::AnchoredEngine => "engine anchored to measured idle and EPA fuel",
            Factor::RestartFuel => "restart fuel",
            Factor::AlternatorDrive => "alternator-fed reefer",
            Factor::SeparateUnit => "separate reefer unit",
        }
    }

    /// The setting this factor tries, in words: `thesis-like`, `wheel_only`, `30 s delay`.
    pub fn setting(self) -> String {
        match self {
            Factor::IdleFuelRate | Factor::EngineEfficiency | Factor::ReeferDrive => {
                "thesis-like".into()
            }
            Factor::StopDelay { seconds } => format!("{seconds:.0} s delay"),
            Factor::RegenWheelOnly => "wheel_only".into(),
            Factor::OverloadIgnored => "ignore".into(),
            Factor::AnchoredEngine => "anchored".into(),
            Factor::RestartFuel => format!("{RESTART_IDLE_S:.0} s of idle fuel"),
            Factor::AlternatorDrive => format!(
                "cited η = {}",
                ServiceDriveKind::Alternator.default_efficiency()
            ),
            Factor::SeparateUnit => "default fuel map".into(),
        }
    }

    /// The parameters this factor changes (paths as `--set` writes them).
    pub fn paths(self) -> &'static [&'static str] {
        match self {
            Factor::IdleFuelRate => &["vehicle.engine.idle_rpm", "vehicle.engine.resist_torque_nm"],
            Factor::EngineEfficiency => &["vehicle.engine.willans_e"],
            Factor::ReeferDrive => &[
                "vehicle.service_drive.kind",
                "vehicle.service_drive.efficiency",
            ],
            Factor::StopDelay { .. } => &["vehicle.control.idle_shutdown_delay_s"],
            Factor::RegenWheelOnly => &["vehicle.control.regen_rule"],
            Factor::OverloadIgnored => &["vehicle.control.overload_rule"],
            Factor::AnchoredEngine => &[
                "vehicle.driveline.transmission_efficiency",
                "vehicle.engine.accessory_power_w",
                "vehicle.engine.gas_exchange_loss_bar",
                "vehicle.engine.resist_torque_nm",
                "vehicle.engine.willans_e",
            ],
            Factor::RestartFuel => &["vehicle.engine.restart_idle_s"],
            Factor::AlternatorDrive => &[
                "vehicle.service_drive.kind",
                "vehicle.service_drive.efficiency",
            ],
            // The thesis' van already carries the default unit map and η = 1, the value a
            // separate unit's (unused) efficiency defaults to.
            Factor::SeparateUnit => &["vehicle.service_drive.kind"],
        }
    }

    /// Sets this factor in `p`; the thesis-like and anchored values come from `refs`.
    pub fn apply(self, p: &mut Params, refs: &References) {
        let (e, c) = (&mut p.vehicle.engine, &mut p.vehicle.control);
        let tl = &refs.thesis_like.vehicle;
        let an = &refs.anchored.vehicle;
        match self {
            Factor::IdleFuelRate => {
                e.idle_rpm = tl.engine.idle_rpm;
                e.resist_torque_nm = tl.engine.resist_torque_nm;
            }
            Factor::EngineEfficiency => e.willans_e = tl.engine.willans_e,
            Factor::ReeferDrive => p.vehicle.service_drive = tl.service_drive.clone(),
            Factor::StopDelay { seconds } => c.idle_shutdown_delay_s = seconds,
            Factor::RegenWheelOnly => c.regen_rule = RegenRule::WheelOnly,
            Factor::OverloadIgnored => c.overload_rule = OverloadRule::Ignore,
            Factor::AnchoredEngine => {
                e.willans_e = an.engine.willans_e;
                e.gas_exchange_loss_bar = an.engine.gas_exchange_loss_bar;
                e.resist_torque_nm = an.engine.resist_torque_nm;
                e.accessory_power_w = an.engine.accessory_power_w;
                p.vehicle.driveline.transmission_efficiency = an.driveline.transmission_efficiency;
            }
            Factor::RestartFuel => e.restart_idle_s = RESTART_IDLE_S,
            Factor::AlternatorDrive => {
                p.vehicle.service_drive = ServiceDrive::cited(ServiceDriveKind::Alternator)
            }
            Factor::SeparateUnit => {
                p.vehicle.service_drive = ServiceDrive::cited(ServiceDriveKind::SeparateUnit)
            }
        }
    }
}

/// The embedded preset `name` with the default banks and prices.
fn preset_params(name: &str) -> Result<Params, StudyError> {
    Ok(Params::load(&ParamSources {
        vehicle: Some(name.into()),
        ..ParamSources::default()
    })?)
}

/// The embedded thesis-like preset with the default banks and prices.
pub fn thesis_like_params() -> Result<Params, StudyError> {
    preset_params("thesis_like")
}

/// `base` with `factors` applied in order.
pub fn with_factors(base: &Params, refs: &References, factors: &[Factor]) -> Params {
    let mut p = base.clone();
    for f in factors {
        f.apply(&mut p, refs);
    }
    p
}

/// One parameter that differs between two parameter sets.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ParamChange {
    /// As `--set` writes it: `vehicle.engine.idle_rpm`, `banks.bank.EV12_8DA_A.price_money`.
    pub path: String,
    pub from: serde_json::Value,
    pub to: serde_json::Value,
}

/// Every parameter whose value differs from `a` to `b` (the preset's name and description
/// left out), sorted by path. Arrays of numbers count as one value;
/// arrays of tables are followed entry by entry (by `name` where they have one).
pub fn changes(a: &Params, b: &Params) -> Vec<ParamChange> {
    fn go(path: &str, a: &serde_json::Value, b: &serde_json::Value, out: &mut Vec<ParamChange>) {
        use serde_json::Value::{Array, Null, Object};
        let join = |k: &str| {
            if path.is_empty() {
                k.to_string()
            } else {
                format!("{path}.{k}")
            }
        };
        match (a, b) {
            (Object(x), Object(y)) => {
                let mut keys: Vec<&String> = x.keys().chain(y.keys()).collect();
                keys.sort();
                keys.dedup();
                for k in keys {
                    go(
                        &join(k),
                        x.get(k).unwrap_or(&Null),
                        y.get(k).unwrap_or(&Null),
                        out,
                    );
                }
            }
            (Array(x), Array(y)) if x.len() == y.len() && x.iter().any(|v| v.is_object()) => {
                for (i, (u, v)) in x.iter().zip(y).enumerate() {
                    let name = u.get("name").and_then(|n| n.as_str());
                    let key = name.map_or(i.to_string(), str::to_string);
                    go(&join(&key), u, v, out);
                }
            }
            _ if a != b => out.push(ParamChange {
                path: path.to_string(),
                from: a.clone(),
                to: b.clone(),
            }),
            _ => {}
        }
    }
    let (va, vb) = (
        serde_json::to_value(a).expect("parameters serialise"),
        serde_json::to_value(b).expect("parameters serialise"),
    );
    let mut out = Vec::new();
    go("", &va, &vb, &mut out);
    out.retain(|c| !NAMES.contains(&c.path.as_str()));
    out
}

/// How a scenario relates to the default.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Kind {
    /// Our default assumptions (the study's exhaustive optimum).
    Default,
    /// One factor changed from the default.
    Alone,
    /// The first factors of [`CHAIN`] together.
    Cumulative,
}

/// The day re-optimised under one set of assumptions.
#[derive(Debug, Clone, Serialize)]
pub struct Scenario {
    pub kind: Kind,
    /// The factors applied to the default, in order.
    pub factors: Vec<Factor>,
    /// Every parameter that differs from the default.
    pub changes: Vec<ParamChange>,
    /// The best design under these assumptions (float64 reference).
    pub best: Evaluation,
    /// The conventional van's fuel, L/day.
    pub conventional_fuel_l: f64,
    /// The conventional van's fuel while stopped (what stopping the engine can save), L/day.
    pub stop_fuel_l: f64,
    /// The conventional van's idle fuel rate with the day's peak service load on, L/h.
    pub idle_fuel_lph: f64,
    /// Designs evaluated to find `best`.
    pub designs: u64,
}

impl Scenario {
    /// Whether the best design pays back within the horizon (a positive total saving).
    pub fn pays_back(&self) -> bool {
        self.best.feasible && self.best.costs.total_saving > 0.0
    }
}

/// The decomposition of one day.
#[derive(Debug, Clone, Serialize)]
pub struct Depends {
    /// Our default: the study's exhaustive optimum.
    pub default: Scenario,
    /// The search on the default assumptions, to compare with the exhaustive optimum.
    pub check: Evaluation,
    /// Each factor of [`Factor::one_at_a_time`] alone.
    pub alone: Vec<Scenario>,
    /// The first 1, 2, … factors of [`CHAIN`] together.
    pub cumulative: Vec<Scenario>,
    pub search: SearchConfig,
    /// Designs evaluated by all the stage's searches.
    pub designs: u64,
    /// Wall time of the stage, s.
    pub seconds: f64,
}

impl Depends {
    /// The cumulative step that is the thesis-like preset.
    pub fn thesis_like(&self) -> &Scenario {
        &self.cumulative[THESIS_LIKE_STEPS - 1]
    }
}

/// Sums the conventional van's fuel and time on stopped steps.
#[derive(Default)]
struct StopFuel {
    dt_s: f64,
    litres: f64,
    seconds: f64,
}

impl Observer for StopFuel {
    fn step(&mut self, r: &TraceRow) {
        if r.gear == 0 {
            self.litres += r.fuel_lps * self.dt_s;
            self.seconds += self.dt_s;
        }
    }
}

/// The conventional van's fuel (L/day) and time (s) at stops on `case`.
pub fn stop_fuel(case: &Case) -> (f64, f64) {
    let mut o = StopFuel {
        dt_s: case.dt_s,
        ..StopFuel::default()
    };
    crate::sim::conventional::simulate(case, &mut o);
    (o.litres, o.seconds)
}

/// The conventional van's idle fuel rate standing for an hour with a constant service load
/// of `service_w`, L/h.
pub fn idle_fuel_lph(params: &Params, service_w: f64) -> Result<f64, StudyError> {
    let service = if service_w > 0.0 {
        ServiceLoad::constant(service_w)
    } else {
        ServiceLoad::load("none")?
    };
    Ok(Case::new(params.clone(), DriveCycle::idle(3600), service)?
        .conventional
        .fuel_l)
}

/// What the default case's study found, handed to [`run`].
pub struct Baseline<'a> {
    pub case: &'a Case,
    /// The exhaustive optimum over all banks.
    pub best: &'a Evaluation,
    /// Each bank's exhaustive optimum (tried as seeds of every search).
    pub bank_bests: Vec<Design>,
    pub grid_designs: u64,
}

/// The stage: the default, each factor alone and the cumulative chain on the baseline's day.
pub fn run(
    cfg: &StudyConfig,
    base: &Baseline<'_>,
    thesis_like: &Params,
    evaluator: &mut dyn Evaluator,
    progress: &mut dyn Progress,
) -> Result<Depends, StudyError> {
    let t = Instant::now();
    let case = base.case;
    let defaults = &case.params;
    let request = GridRequest {
        banks: cfg.banks.clone(),
        soc_step: cfg.soc_step,
        battery_budget_money: cfg.battery_budget,
        ..GridRequest::default()
    };
    let refs = References {
        thesis_like: thesis_like.clone(),
        anchored: preset_params(ANCHORED_PRESET)?,
    };
    let alone_factors = Factor::one_at_a_time();
    let chain: Vec<Vec<Factor>> = (2..=CHAIN.len()).map(|n| CHAIN[..n].to_vec()).collect();
    progress.stage(
        &format!(
            "{}: what the conclusion depends on ({} re-optimisations)",
            case.cycle.name,
            1 + alone_factors.len() + chain.len()
        ),
        None,
    );
    let mut seeds = base.bank_bests.clone();
    seeds.push(base.best.design);
    let mut scenario = |kind: Kind, factors: Vec<Factor>| -> Result<Scenario, StudyError> {
        let params = with_factors(defaults, &refs, &factors);
        let c = Case::new(params, case.cycle.clone(), case.service.clone())?;
        let p = &c.params;
        let grid = request.grid(&p.banks, p.economics.battery_tax, c.peak_service_w)?;
        let found = search::search(
            &c,
            &grid,
            &cfg.search,
            &seeds,
            crate::optim::Objective::J,
            evaluator,
            cfg.chunk,
        )?;
        Ok(Scenario {
            kind,
            changes: changes(defaults, &c.params),
            factors,
            best: found.best,
            conventional_fuel_l: c.conventional.fuel_l,
            stop_fuel_l: stop_fuel(&c).0,
            idle_fuel_lph: idle_fuel_lph(&c.params, c.service.max_power_w())?,
            designs: found.designs,
        })
    };
    let check = scenario(Kind::Default, Vec::new())?;
    let mut designs = check.designs;
    let check = check.best;
    let mut alone = Vec::new();
    for f in alone_factors {
        alone.push(scenario(Kind::Alone, vec![f])?);
        designs += alone.last().map_or(0, |s| s.designs);
    }
    let mut cumulative = vec![Scenario {
        kind: Kind::Cumulative,
        ..alone[0].clone()
    }];
    for factors in chain {
        cumulative.push(scenario(Kind::Cumulative, factors)?);
        designs += cumulative.last().map_or(0, |s| s.designs);
    }
    let default = Scenario {
        kind: Kind::Default,
        factors: Vec::new(),
        changes: Vec::new(),
        best: *base.best,
        conventional_fuel_l: case.conventional.fuel_l,
        stop_fuel_l: stop_fuel(case).0,
        idle_fuel_lph: idle_fuel_lph(defaults, case.service.max_power_w())?,
        designs: base.grid_designs,
    };
    let seconds = t.elapsed().as_secs_f64();
    progress.note(&format!(
        "{}: what the conclusion depends on: {designs} designs in {seconds:.1} s",
        case.cycle.name,
    ));
    Ok(Depends {
        default,
        check,
        alone,
        cumulative,
        search: cfg.search,
        designs,
        seconds,
    })
}
