//! Where every joule goes on a day: both vans' energy ledgers (docs/model.md §16), the RAPS
//! van with the day's optimum, for the report's energy-flow figure and `ledger.csv`.
//!
//! Main type: [`DayLedger`].

use crate::design::Design;
use crate::sim::{self, Case, Evaluation, Ledger};
use serde::Serialize;

/// The day's ledgers: the conventional van and the RAPS van with one design.
#[derive(Debug, Clone, Serialize)]
pub struct DayLedger {
    pub design: Design,
    pub conventional: Ledger,
    pub raps: Ledger,
    /// The design's plug-in energy overnight, kWh/day (outside the day's ledger: it refills
    /// the pack's store after the day).
    pub plug_in_kwh: f64,
}

impl DayLedger {
    /// The ledgers of design `e` (an evaluation on `case`), on the float64 reference.
    pub fn new(case: &Case, e: &Evaluation) -> DayLedger {
        let model = case.design_model(&e.design);
        let (_, raps) = sim::raps::simulate_with_ledger(case, &model, &mut ());
        DayLedger {
            design: e.design,
            conventional: case.conventional.ledger,
            raps,
            plug_in_kwh: e.plug_in_kwh,
        }
    }
}
