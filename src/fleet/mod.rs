//! Fleets: many vehicles × many days × designs. This module holds the data side:
//!
//! - [`manifest`]: the fleet manifest (TOML) → a resolved [`Fleet`] of vehicles, their day
//!   sources, economics and log options; its format is documented there and in
//!   `fleets/README.md`;
//!   [`sources`] resolves each vehicle's `[[vehicle.days]]`, [`economics`] its `[economics]`;
//! - [`days`]: the streaming iterator over (vehicle, day) that loads logs on demand;
//! - [`overrides`]: `--set` and price flags applied to every vehicle and the economics;
//! - [`generators`]: the generator catalogue (belt alternators, PTO generators);
//! - [`synth`]: synthetic delivery days from EPA segments; [`synth_write`]: `raps fleet
//!   synth`'s deterministic, atomic writer of a synthetic fleet (manifest + CSV/GPX logs).
//!
//! and the analysis side:
//!
//! - [`cases`]: a day as the model sees it (parked stretches cut) and its cases, one per
//!   generator option; [`survey`]: the first pass over the days (checks, sums, fingerprint);
//! - [`designs`]: the fleet grid and each vehicle's part of it;
//! - [`engine`]: the streamed bulk evaluation of (vehicle, day, generator, design);
//! - [`analysis`]: per-vehicle optima, the fleet-standard design, totals, the retrofit
//!   order under the budget, break-even fuel prices;
//! - [`sweep`]: the sharded, resumable fleet sweep (CSV rows through the verified machinery
//!   of [`crate::sweep`]); [`mod@bench`]: a synthetic fleet in memory, timed.

pub mod analysis;
pub mod bench;
pub mod cases;
pub mod days;
pub mod designs;
pub mod economics;
pub mod engine;
pub mod generators;
pub mod manifest;
pub mod overrides;
pub mod sources;
pub mod survey;
pub mod sweep;
pub mod sweep_record;
pub mod sweep_source;
pub mod synth;
pub mod synth_export;
pub mod synth_write;

pub use days::{FleetDay, FleetDays};
pub use generators::{GeneratorCatalogue, NamedGenerator};
pub use manifest::{DaySource, Fleet, FleetEconomics, FleetVehicle};

use crate::error::InputError;
use serde::{Deserialize, Serialize};
use std::ops::Range;
use std::path::PathBuf;

/// Fuel of a vehicle (the vehicle schema has none: a manifest entry says it, or it is read
/// off the engine's fuel density, ≥ 0.80 kg/L being diesel).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Fuel {
    Gasoline,
    Diesel,
}

impl Fuel {
    /// Every fuel.
    pub const ALL: [Fuel; 2] = [Fuel::Gasoline, Fuel::Diesel];

    pub fn as_str(self) -> &'static str {
        match self {
            Fuel::Gasoline => "gasoline",
            Fuel::Diesel => "diesel",
        }
    }

    /// The fuel a vehicle's engine burns, judged by fuel density (gasoline ~0.745, diesel
    /// ~0.832 kg/L).
    pub fn of_density(kg_per_l: f64) -> Fuel {
        if kg_per_l >= crate::econ::DIESEL_DENSITY_MIN_KG_PER_L {
            Fuel::Diesel
        } else {
            Fuel::Gasoline
        }
    }
}

/// Errors of fleet work: bad input, or an output that could not be written or was refused.
#[derive(Debug, thiserror::Error)]
pub enum FleetError {
    #[error(transparent)]
    Input(#[from] InputError),
    #[error(transparent)]
    Eval(#[from] crate::eval::EvalError),
    #[error(transparent)]
    Fs(#[from] crate::fsio::FsError),
    #[error(transparent)]
    Sweep(#[from] crate::sweep::SweepError),
    #[error("{path}: cannot write: {source}")]
    Write {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{path}: {reason}")]
    Refused { path: PathBuf, reason: String },
}

/// 1-based line of byte `offset` in `text`.
pub(crate) fn line_at(text: &str, offset: usize) -> u64 {
    let end = offset.min(text.len());
    let end = (0..=end)
        .rev()
        .find(|i| text.is_char_boundary(*i))
        .unwrap_or(0);
    text[..end].matches('\n').count() as u64 + 1
}

/// Line of the `key = …` line of the table whose span is `span` in `text`: searched from the
/// span's start up to the next table header (toml spans of array-of-table entries may cover
/// only their header). The span's first line if the key is not there.
pub(crate) fn key_line(text: &str, span: Range<usize>, key: &str) -> u64 {
    let start = span.start.min(text.len());
    let Some(part) = text.get(start..) else {
        return line_at(text, start);
    };
    if key.is_empty() {
        return line_at(text, start);
    }
    let mut offset = 0;
    for (i, l) in part.split_inclusive('\n').enumerate() {
        let t = l.trim_start();
        if i > 0 && t.starts_with('[') && start + offset >= span.end.min(text.len()) {
            break;
        }
        let t = t.trim_start_matches('{').trim_start();
        if let Some(rest) = t.strip_prefix(key)
            && rest.trim_start().starts_with('=')
        {
            return line_at(text, start + offset);
        }
        // Inline tables: `{ key = …, other = … }` on one line.
        if l.contains(&format!(" {key} =")) || l.contains(&format!(",{key} =")) {
            return line_at(text, start + offset);
        }
        offset += l.len();
    }
    line_at(text, start)
}
