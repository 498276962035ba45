//! The measured-log vocabulary: [`Channel`], the one typed name of every measured channel a
//! log may carry (telematics CSV and GPX through this pipeline, and the `time_s` logs of
//! `raps validate` and `raps calibrate`, `calib::log`), with its canonical column name, unit,
//! accepted range and how the cleaner treats it; and the gap rule ([`gap_limit_s`]) that
//! both the cleaner and `calib::log` apply.

use serde::Serialize;

/// A measured channel. The order of [`Channel::ALL`] is the order channels are recognised,
/// listed and kept in a [`super::LoggedDay`]; [`Channel::index`] indexes per-channel arrays.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Channel {
    EngineRpm,
    ServiceW,
    FuelLph,
    BatteryA,
    BatteryV,
    Soc,
    GeneratorA,
    /// 1 on, 0 off.
    Ignition,
    TotalFuelL,
    IdleFuelL,
    OdometerM,
}

/// Number of channels (the length of per-channel arrays).
pub const CHANNEL_COUNT: usize = 11;

impl Channel {
    /// Every channel, in the pipeline's order.
    pub const ALL: [Channel; CHANNEL_COUNT] = [
        Channel::EngineRpm,
        Channel::ServiceW,
        Channel::FuelLph,
        Channel::BatteryA,
        Channel::BatteryV,
        Channel::Soc,
        Channel::GeneratorA,
        Channel::Ignition,
        Channel::TotalFuelL,
        Channel::IdleFuelL,
        Channel::OdometerM,
    ];

    /// The channels the model predicts, which validation compares and calibration may
    /// observe, in the order reports list them.
    pub const COMPARED: [Channel; 6] = [
        Channel::BatteryA,
        Channel::BatteryV,
        Channel::Soc,
        Channel::GeneratorA,
        Channel::FuelLph,
        Channel::EngineRpm,
    ];

    /// Position in [`Channel::ALL`], for per-channel arrays.
    pub fn index(self) -> usize {
        self as usize
    }

    /// The channel called `name` (its canonical column name).
    pub fn named(name: &str) -> Option<Channel> {
        Channel::ALL.into_iter().find(|c| c.name() == name)
    }

    /// The canonical column name (`fuel_lph`, `battery_a`, …).
    pub fn name(self) -> &'static str {
        match self {
            Channel::EngineRpm => "engine_rpm",
            Channel::ServiceW => "service_w",
            Channel::FuelLph => "fuel_lph",
            Channel::BatteryA => "battery_a",
            Channel::BatteryV => "battery_v",
            Channel::Soc => "soc",
            Channel::GeneratorA => "generator_a",
            Channel::Ignition => "ignition",
            Channel::TotalFuelL => "total_fuel_l",
            Channel::IdleFuelL => "idle_fuel_l",
            Channel::OdometerM => "odometer_m",
        }
    }

    /// The unit of the values (`1` for a fraction or a state).
    pub fn unit(self) -> &'static str {
        match self {
            Channel::EngineRpm => "rpm",
            Channel::ServiceW => "W",
            Channel::FuelLph => "L/h",
            Channel::BatteryA | Channel::GeneratorA => "A",
            Channel::BatteryV => "V",
            Channel::Soc | Channel::Ignition => "1",
            Channel::TotalFuelL | Channel::IdleFuelL => "L",
            Channel::OdometerM => "m",
        }
    }

    /// The unit as reports and axis labels write it: `-` for a fraction.
    pub fn label_unit(self) -> &'static str {
        match self {
            Channel::Soc => "-",
            c => c.unit(),
        }
    }

    /// Plain-language name.
    pub fn title(self) -> &'static str {
        match self {
            Channel::EngineRpm => "engine speed",
            Channel::ServiceW => "service power",
            Channel::FuelLph => "fuel rate",
            Channel::BatteryA => "battery current (charge +)",
            Channel::BatteryV => "battery voltage",
            Channel::Soc => "state of charge",
            Channel::GeneratorA => "generator current",
            Channel::Ignition => "ignition",
            Channel::TotalFuelL => "total fuel used",
            Channel::IdleFuelL => "idle fuel used",
            Channel::OdometerM => "odometer",
        }
    }

    /// The range a telematics log's value must lie in, `(min, max)` in [`Channel::unit`].
    pub fn range(self) -> (f64, f64) {
        match self {
            Channel::EngineRpm => (0.0, 10_000.0),
            Channel::ServiceW => (0.0, 100_000.0),
            Channel::FuelLph => (0.0, 500.0),
            Channel::BatteryA => (-5000.0, 5000.0),
            Channel::BatteryV => (0.0, 1000.0),
            Channel::Soc | Channel::Ignition => (0.0, 1.0),
            Channel::GeneratorA => (-100.0, 5000.0),
            Channel::TotalFuelL | Channel::IdleFuelL => (0.0, 1.0e8),
            Channel::OdometerM => (0.0, 1.0e10),
        }
    }

    /// Zero while parked with the ignition off (engine speed, fuel rate, generator current,
    /// ignition).
    pub fn parked_zero(self) -> bool {
        matches!(
            self,
            Channel::EngineRpm | Channel::FuelLph | Channel::GeneratorA | Channel::Ignition
        )
    }

    /// A state that holds until the next sample (resampled by holding, not interpolating).
    pub fn holds(self) -> bool {
        self == Channel::Ignition
    }

    /// Whether the model compares the channel as a state at the end of a step (SOC) rather
    /// than a rate over it.
    pub fn is_state(self) -> bool {
        self == Channel::Soc
    }
}

/// Intervals longer than this, and than twice the logger's median interval, count as gaps
/// (1 Hz loggers jitter by a fraction of a second), s.
pub const GAP_MIN_S: f64 = 2.0;

/// The logger's own sampling interval: the median interval between the sample times `t`
/// (increasing), s; `None` with fewer than two samples.
pub fn median_interval_s(t: &[f64]) -> Option<f64> {
    let mut dt: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    dt.sort_by(f64::total_cmp);
    dt.get(dt.len() / 2).copied()
}

/// The gap rule: an interval between two samples longer than this is a gap, for a logger
/// whose median interval is `median_interval_s` (see [`GAP_MIN_S`]), s.
pub fn gap_limit_s(median_interval_s: f64) -> f64 {
    GAP_MIN_S.max(2.0 * median_interval_s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_and_indices_round_trip() {
        for (i, c) in Channel::ALL.into_iter().enumerate() {
            assert_eq!(c.index(), i);
            assert_eq!(Channel::named(c.name()), Some(c));
            let (lo, hi) = c.range();
            assert!(lo < hi, "{c:?}");
        }
        assert_eq!(Channel::named("speed"), None);
    }

    #[test]
    fn the_gap_rule() {
        assert_eq!(median_interval_s(&[0.0]), None);
        assert_eq!(median_interval_s(&[0.0, 1.0, 2.0, 10.0]), Some(1.0));
        assert_eq!(gap_limit_s(0.5), GAP_MIN_S);
        assert_eq!(gap_limit_s(5.0), 10.0);
    }
}
