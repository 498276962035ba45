//! Generator: belt or PTO drive, speed-indexed current and efficiency maps
//! (docs/model.md §7, thesis eqs. 3-15…3-25).

use crate::table::interp;
use serde::{Deserialize, Serialize};

use super::engine::RAD_PER_RPM;

/// How the generator is driven.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum GeneratorDrive {
    /// Low-power: on the serpentine belt, `ω_G = N_G·ω_E`, belt efficiency as η_link.
    Belt,
    /// High-power: transmission-aperture PTO, `ω_G = N_PTO·ω_E`, η_PTO as η_link
    /// (regen power also passes through η_PTO).
    Pto,
}

/// Generator parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Generator {
    /// Belt or PTO.
    pub drive: GeneratorDrive,
    /// Speed ratio generator/engine (N_G for a belt, N_PTO for a PTO) (3.0).
    pub ratio: f64,
    /// Efficiency of the belt or PTO, η_link (0.98).
    pub link_efficiency: f64,
    /// Bus voltage V_bus, V (14).
    pub bus_voltage_v: f64,
    /// Map breakpoints: generator speed, rpm.
    pub speed_rpm: Vec<f64>,
    /// Maximum output current at those speeds, A.
    pub max_current_a: Vec<f64>,
    /// Electrical efficiency η_G at those speeds.
    pub efficiency: Vec<f64>,
    /// Mass, kg (7).
    pub mass_kg: f64,
    /// Price (300; the shipped presets: CAD-2016).
    #[serde(alias = "price_usd")]
    pub price_money: f64,
}

impl Generator {
    /// Generator shaft speed for engine speed `omega_e_radps`.
    #[inline]
    pub fn speed_radps(&self, omega_e_radps: f64) -> f64 {
        self.ratio * omega_e_radps
    }

    /// Maximum electrical output `P_max(ω_G) = V_bus·I_max(ω_G)`, W.
    pub fn max_power_w(&self, omega_g_radps: f64) -> f64 {
        self.bus_voltage_v
            * interp(
                &self.speed_rpm,
                &self.max_current_a,
                omega_g_radps / RAD_PER_RPM,
            )
    }

    /// Electrical efficiency η_G(ω_G).
    pub fn efficiency_at(&self, omega_g_radps: f64) -> f64 {
        interp(
            &self.speed_rpm,
            &self.efficiency,
            omega_g_radps / RAD_PER_RPM,
        )
    }
}
