//! The conventional van's service-load baseline (docs/model.md §9, "The conventional van's
//! service drive"): how the van without a RAPS powers its reefer or other service unit.
//!
//! | kind | the service power `P_aux` costs | default |
//! |---|---|---|
//! | `engine_belt` | shaft power `P_aux/η` on the crankshaft (a belt-driven compressor) | η = 0.98 (belt loss, Remy) |
//! | `alternator` | shaft power `P_aux/η` through the OEM alternator (an electric unit) | η = 0.54 (alternator 0.55 × belt 0.98, Remy) |
//! | `separate_unit` | its own fuel, `Q_unit(P_aux)` L/h from the unit's fuel map | small diesel TRU, see [`DEFAULT_UNIT_LOAD_W`] |
//!
//! The thesis' van (`gmc_savana_2500`) is `engine_belt` at η = 1: the thesis adds `P_aux/ω_E`
//! to the engine torque with no drive loss (eq. 3-26's service term). The RAPS van powers the
//! service load from its pack whatever the baseline, so only the conventional van's day
//! ([`crate::sim::conventional`]) reads this.

use crate::table::interp;
use serde::{Deserialize, Serialize};

/// How the conventional van drives its service unit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ServiceDriveKind {
    /// A compressor on the engine's accessory belt: `P_aux/η` of shaft power.
    EngineBelt,
    /// An electric unit fed by the OEM alternator: `P_aux/η` of shaft power, η the
    /// alternator's and its belt's.
    Alternator,
    /// A separate diesel unit with its own engine and fuel map; the van's engine carries no
    /// service load.
    SeparateUnit,
}

impl ServiceDriveKind {
    /// The name as presets write it.
    pub fn name(self) -> &'static str {
        match self {
            ServiceDriveKind::EngineBelt => "engine_belt",
            ServiceDriveKind::Alternator => "alternator",
            ServiceDriveKind::SeparateUnit => "separate_unit",
        }
    }

    /// The cited default efficiency of a mechanical drive (1 for `separate_unit`, where it is
    /// not used): Remy's white paper (Bradfield, "Improving alternator efficiency measurably
    /// reduces fuel costs") gives a belt 98 % and a 14 V alternator 55 % efficient.
    pub fn default_efficiency(self) -> f64 {
        match self {
            ServiceDriveKind::EngineBelt => BELT_EFFICIENCY,
            ServiceDriveKind::Alternator => ALTERNATOR_EFFICIENCY * BELT_EFFICIENCY,
            ServiceDriveKind::SeparateUnit => 1.0,
        }
    }
}

/// Accessory-belt efficiency (Remy white paper: 98 %).
pub const BELT_EFFICIENCY: f64 = 0.98;
/// 14 V claw-pole alternator efficiency at part load (Remy white paper: 55 %; 50–62 % is the
/// commonly quoted range).
pub const ALTERNATOR_EFFICIENCY: f64 = 0.55;
/// Default separate unit's fuel map: service power delivered, W …
pub const DEFAULT_UNIT_LOAD_W: [f64; 5] = [0.0, 1000.0, 2000.0, 4000.0, 6000.0];
/// … and its fuel rate, L/h: 0.60 L/h of a small diesel (about 1 L) turning its compressor
/// unloaded, plus 0.325 L per kWh delivered (about 270 g/kWh at 0.84 kg/L, a small diesel's
/// specific consumption). Cross-checks: 0.15–0.5 L/h per kW of cooling capacity for units on
/// the market (Green Cooling Initiative, "Energy efficiency ratios" of transport
/// refrigeration), 0.4–1.1 US gal/h (1.5–4.2 L/h) for trailer units of 10–20 kW. An
/// estimate for a small truck unit: replace it with the unit maker's figures.
pub const DEFAULT_UNIT_FUEL_L_PER_H: [f64; 5] = [0.60, 0.925, 1.25, 1.90, 2.55];

/// The service-load baseline of a vehicle (`[service_drive]` in a preset).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(from = "Raw")]
pub struct ServiceDrive {
    pub kind: ServiceDriveKind,
    /// `engine_belt`, `alternator`: service power per shaft watt η (the kind's default when
    /// not given; not used by `separate_unit`).
    pub efficiency: f64,
    /// `separate_unit`: the fuel map's service powers, W (strictly increasing; the default
    /// map when not given).
    pub unit_load_w: Vec<f64>,
    /// `separate_unit`: the fuel rate at each of `unit_load_w`, L/h.
    pub unit_fuel_l_per_h: Vec<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Raw {
    kind: ServiceDriveKind,
    efficiency: Option<f64>,
    unit_load_w: Option<Vec<f64>>,
    unit_fuel_l_per_h: Option<Vec<f64>>,
}

impl From<Raw> for ServiceDrive {
    fn from(r: Raw) -> Self {
        ServiceDrive {
            kind: r.kind,
            efficiency: r.efficiency.unwrap_or(r.kind.default_efficiency()),
            unit_load_w: r.unit_load_w.unwrap_or(DEFAULT_UNIT_LOAD_W.to_vec()),
            unit_fuel_l_per_h: r
                .unit_fuel_l_per_h
                .unwrap_or(DEFAULT_UNIT_FUEL_L_PER_H.to_vec()),
        }
    }
}

impl ServiceDrive {
    /// The thesis' drive: `P_aux/ω_E` on the engine torque, lossless.
    pub fn thesis() -> ServiceDrive {
        ServiceDrive {
            kind: ServiceDriveKind::EngineBelt,
            efficiency: 1.0,
            unit_load_w: DEFAULT_UNIT_LOAD_W.to_vec(),
            unit_fuel_l_per_h: DEFAULT_UNIT_FUEL_L_PER_H.to_vec(),
        }
    }

    /// `kind` at its cited defaults: the kind's default efficiency
    /// ([`ServiceDriveKind::default_efficiency`]) and the default unit map
    /// ([`DEFAULT_UNIT_LOAD_W`], [`DEFAULT_UNIT_FUEL_L_PER_H`]), as a `[service_drive]` table
    /// that names only its kind reads.
    pub fn cited(kind: ServiceDriveKind) -> ServiceDrive {
        ServiceDrive {
            kind,
            efficiency: kind.default_efficiency(),
            unit_load_w: DEFAULT_UNIT_LOAD_W.to_vec(),
            unit_fuel_l_per_h: DEFAULT_UNIT_FUEL_L_PER_H.to_vec(),
        }
    }

    /// Shaft power the van's engine gives the service unit for service power `p_aux_w`, W:
    /// `P_aux/η`, or 0 for a separate unit.
    #[inline]
    pub fn shaft_w(&self, p_aux_w: f64) -> f64 {
        match self.kind {
            ServiceDriveKind::SeparateUnit => 0.0,
            _ => p_aux_w / self.efficiency,
        }
    }

    /// The separate unit's fuel rate at service power `p_aux_w`, L/h: 0 at no load (the unit
    /// stops its engine, as start-stop units do), else the map interpolated linearly (the
    /// caller checks the load against [`ServiceDrive::unit_max_w`]). 0 for the other kinds.
    #[inline]
    pub fn unit_l_per_h(&self, p_aux_w: f64) -> f64 {
        if self.kind != ServiceDriveKind::SeparateUnit || p_aux_w <= 0.0 {
            0.0
        } else {
            interp(&self.unit_load_w, &self.unit_fuel_l_per_h, p_aux_w)
        }
    }

    /// The largest service power the separate unit's map covers, W.
    pub fn unit_max_w(&self) -> f64 {
        self.unit_load_w.last().copied().unwrap_or(0.0)
    }

    /// How reports name it, to follow "powered by": `an engine-belt compressor at η = 0.98`,
    /// `a separate unit burning its own fuel (0.96 L/h at the peak service load of 1100 W)`.
    pub fn describe(&self, peak_service_w: f64) -> String {
        match self.kind {
            ServiceDriveKind::EngineBelt if self.efficiency == 1.0 => {
                "an engine belt at η = 1 (the thesis' lossless drive: P_aux/ω added to the engine torque)"
                    .to_string()
            }
            ServiceDriveKind::EngineBelt => {
                format!("an engine-belt compressor at η = {}", self.efficiency)
            }
            ServiceDriveKind::Alternator => {
                format!("the OEM alternator at η = {}", self.efficiency)
            }
            ServiceDriveKind::SeparateUnit => format!(
                "a separate unit burning its own fuel ({:.2} L/h at the peak service load of {:.0} W)",
                self.unit_l_per_h(peak_service_w),
                peak_service_w
            ),
        }
    }
}
