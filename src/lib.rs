//! raps: design regenerative auxiliary power systems (anti-idling) for service vehicles.
//!
//! The data flows cycle → step table → evaluator → optimiser → report:
//! - [`cycle`]: drive traces, composite days, service loads (docs/model.md §1–§3)
//! - [`vehicle`]: body, driveline, engine, generator, battery, controller (§4–§9)
//! - [`sim`]: the step table and the day loops, float64 reference (§1, §4–§10)
//! - [`econ`]: end of day, cost, savings, payback (§10–§11)
//! - [`design`]: the design vector and its bounds (§12)
//! - [`params`]: presets and overrides (§13)
//! - [`fleet`]: fleet manifests, streamed (vehicle, day) pairs, generator catalogue, synthetic fleets

pub mod calib;
pub mod cycle;
pub mod design;
pub mod econ;
pub mod error;
pub mod eval;
pub mod fleet;
pub mod fsio;
pub mod input;
pub mod nonfinite;
pub mod optim;
pub mod params;
pub mod progress;
pub mod report;
pub mod sim;
pub mod study;
pub mod sweep;
pub mod table;
pub mod uncertainty;
pub mod vehicle;
