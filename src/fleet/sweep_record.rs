//! What a fleet sweep writes: its CSV rows ([`COLUMNS`], one per (vehicle, day, generator
//! option, design), documented in `docs/fleet.md`), its manifest ([`FleetManifest`],
//! `OUT.partial.json`) and summary ([`FleetSummary`], `OUT.summary.json`), each read back
//! with every field checked ([`FleetManifest::load`], [`FleetSummary::load`], [`Check`]).
//! Numbers are written in shortest round-trip form with `inf`/`-inf`/`nan`
//! ([`crate::sweep::csv::number`]), so rows read back exactly.

use super::engine::{Block, Layout, Outcome};
use crate::design::Design;
use crate::sweep::SweepError;
use crate::sweep::csv::{flag_names, number};
use crate::sweep::verified::parquet::{Kind, Table};
use crate::sweep::verified::{Family, ManifestHead, RowProblem, SummaryHead, Tracked, read_json};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Format version of fleet manifests and summaries (2: the shared head first, `parts` in it;
/// 3: the restart wear, payload, degradation and net carbon columns).
pub const FORMAT: u32 = 3;
pub const MANIFEST_KIND: &str = "raps-fleet-sweep-manifest";
pub const SUMMARY_KIND: &str = "raps-fleet-sweep-summary";
/// The fleet sweep's record family.
pub const FAMILY: Family = Family {
    name: "raps fleet sweep",
    manifest_kind: MANIFEST_KIND,
    summary_kind: SUMMARY_KIND,
    format: FORMAT,
};

/// Every column, in order.
pub const COLUMNS: &[&str] = &[
    "index",
    "vehicle_id",
    "day",
    "generator",
    "design_index",
    "bank",
    "banks",
    "soc_low",
    "soc_high",
    "feasible",
    "flags",
    "flag_names",
    "cost_money",
    "objective_money",
    "fuel_l_per_day",
    "conventional_fuel_l_per_day",
    "plug_in_kwh_per_day",
    "initial_cost_money",
    "replacement_cost_money",
    "npv_money",
    "restart_wear_money",
    "payload_money",
    "degradation_money",
    "net_carbon_money",
];

/// Each column's kind in Parquet, in [`COLUMNS`] order.
pub const KINDS: &[Kind] = &{
    let mut k = [Kind::F64; 24];
    k[0] = Kind::U64;
    k[1] = Kind::Str;
    k[2] = Kind::U64;
    k[3] = Kind::Str;
    k[4] = Kind::U64;
    k[5] = Kind::Str;
    k[6] = Kind::U32;
    k[9] = Kind::Bool;
    k[10] = Kind::U32;
    k[11] = Kind::Str;
    k
};

/// The fleet sweep's columns and kinds.
pub const TABLE: Table<'static> = Table {
    columns: COLUMNS,
    kinds: KINDS,
};

/// One vehicle entry of a fleet sweep: its block of the global index.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepVehicle {
    pub id: String,
    pub days: u64,
    /// Generator options by name, in the vehicle's order.
    pub generators: Vec<String>,
    /// Its designs: runs `[start, end)` of design indices of the fleet grid.
    pub runs: Vec<(u64, u64)>,
    /// The currency and price year of its `…_money` columns (`CAD-2016`).
    pub currency: crate::econ::Money,
}

impl SweepVehicle {
    pub fn designs(&self) -> u64 {
        self.runs.iter().map(|(a, b)| b - a).sum()
    }

    /// The design index of local design `j`.
    pub fn index_of(&self, j: u64) -> Option<u64> {
        let mut at = 0;
        for (a, b) in &self.runs {
            if j < at + (b - a) {
                return Some(a + j - at);
            }
            at += b - a;
        }
        None
    }
}

/// The global index layout of `vehicles`.
pub fn layout_of(vehicles: &[SweepVehicle]) -> Layout {
    let mut at = 0u64;
    let blocks = vehicles
        .iter()
        .map(|v| {
            let b = Block {
                offset: at,
                days: v.days,
                options: v.generators.len() as u64,
                designs: v.designs(),
            };
            at = at.saturating_add(b.len());
            b
        })
        .collect();
    Layout {
        vehicles: blocks,
        total: at,
    }
}

/// Progress of an unfinished fleet sweep.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FleetManifest {
    /// Kind, format, range, rows (one per index), bytes, hash and parts so far.
    #[serde(flatten)]
    pub head: ManifestHead,
    pub bank_names: Vec<String>,
    pub vehicles: Vec<SweepVehicle>,
}

/// What a finished fleet sweep (or a merge) leaves beside its CSV.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FleetSummary {
    /// Kind, format, range, rows (one per index), bytes, hash, parts, backend, time.
    #[serde(flatten)]
    pub head: SummaryHead,
    pub bank_names: Vec<String>,
    pub vehicles: Vec<SweepVehicle>,
}

impl Tracked for FleetManifest {
    fn head(&self) -> &ManifestHead {
        &self.head
    }
    fn head_mut(&mut self) -> &mut ManifestHead {
        &mut self.head
    }
}

fn bad(path: &Path, problem: impl Into<String>) -> SweepError {
    SweepError::data(path, problem)
}

/// Checks of the fleet's own fields: banks, vehicles, and that they lay out `total` indices.
fn check_fleet(
    path: &Path,
    bank_names: &[String],
    vehicles: &[SweepVehicle],
    total: u64,
) -> Result<(), SweepError> {
    if bank_names.is_empty() || bank_names.len() > crate::params::validate::MAX_BANKS_IN_CATALOGUE {
        return Err(bad(path, "`bank_names`: expected 1 to 64 banks"));
    }
    if vehicles.is_empty() {
        return Err(bad(path, "`vehicles`: expected at least one vehicle"));
    }
    for (i, v) in vehicles.iter().enumerate() {
        if v.generators.is_empty() || v.runs.iter().any(|(a, b)| a >= b) {
            return Err(bad(
                path,
                format!("`vehicles[{i}]`: expected generators and non-empty design runs"),
            ));
        }
    }
    let l = layout_of(vehicles);
    if l.total != total {
        return Err(bad(
            path,
            format!("`vehicles` lay out {} indices, expected {total}", l.total),
        ));
    }
    Ok(())
}

impl FleetManifest {
    /// Reads and checks a manifest.
    pub fn load(path: &Path) -> Result<FleetManifest, SweepError> {
        let m: FleetManifest = read_json(path, &FAMILY, "manifest")?;
        m.head.check(path, &FAMILY, 1)?;
        let total = layout_of(&m.vehicles).total;
        if m.head.shard.range(total) != (m.head.start..m.head.end) {
            return Err(bad(path, "`start`/`end`: not the range of its shard"));
        }
        check_fleet(path, &m.bank_names, &m.vehicles, total)?;
        Ok(m)
    }
}

impl FleetSummary {
    /// Reads and checks a summary.
    pub fn load(path: &Path) -> Result<FleetSummary, SweepError> {
        let s: FleetSummary = read_json(path, &FAMILY, "summary")?;
        s.head.check(path, &FAMILY, 1)?;
        check_fleet(path, &s.bank_names, &s.vehicles, s.head.total)?;
        Ok(s)
    }

    /// The summary as the pretty JSON raps writes.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("a summary serialises")
    }
}

/// The fields of one row.
#[allow(clippy::too_many_arguments)]
pub fn row(
    index: u64,
    vehicle: &str,
    day: usize,
    generator: &str,
    design_index: u64,
    bank: &str,
    d: &Design,
    o: &Outcome,
) -> [String; 24] {
    [
        index.to_string(),
        vehicle.to_string(),
        day.to_string(),
        generator.to_string(),
        design_index.to_string(),
        bank.to_string(),
        d.banks.to_string(),
        number(d.soc_low),
        number(d.soc_high),
        (o.feasible as u8).to_string(),
        o.flags.to_string(),
        flag_names(o.flags),
        number(o.cost_money),
        number(o.objective_money),
        number(o.fuel_l_per_day),
        number(o.conventional_fuel_l_per_day),
        number(o.plug_in_kwh_per_day),
        number(o.initial_cost_money),
        number(o.replacement_cost_money),
        number(o.npv_money),
        number(o.restart_wear_money),
        number(o.payload_money),
        number(o.degradation_money),
        number(o.net_carbon_money),
    ]
}

/// A row read back and checked.
#[derive(Debug, Clone, PartialEq)]
pub struct ParsedRow {
    pub index: u64,
    pub vehicle: usize,
    pub day: u64,
    pub option: usize,
    /// Local design number within the vehicle.
    pub design: u64,
    pub design_index: u64,
    pub outcome: Outcome,
}

/// Checks rows against the layout of a summary or manifest: every field's type, the vehicle,
/// day, generator and design the index stands for, the bank, and that `feasible`, `flags`
/// and `flag_names` agree.
pub struct Check {
    pub vehicles: Vec<SweepVehicle>,
    pub bank_names: Vec<String>,
    pub layout: Layout,
}

impl Check {
    pub fn new(vehicles: &[SweepVehicle], bank_names: &[String]) -> Self {
        Check {
            vehicles: vehicles.to_vec(),
            bank_names: bank_names.to_vec(),
            layout: layout_of(vehicles),
        }
    }

    /// Reads one record (the error names the field and what was expected).
    pub fn row(&self, rec: &::csv::StringRecord) -> Result<ParsedRow, RowProblem> {
        if rec.len() != COLUMNS.len() {
            return Err(RowProblem::from(format!(
                "expected {} fields, found {}",
                COLUMNS.len(),
                rec.len()
            )));
        }
        let f = |i: usize| rec.get(i).unwrap_or("");
        let err = |i: usize, what: String| format!("field `{}`: {what}", COLUMNS[i]);
        let int = |i: usize| -> Result<u64, String> {
            f(i).parse::<u64>()
                .map_err(|_| err(i, format!("expected a whole number ≥ 0, found `{}`", f(i))))
        };
        let num = |i: usize| -> Result<f64, String> {
            f(i).parse::<f64>().map_err(|_| {
                err(
                    i,
                    format!("expected a number (or inf, -inf, nan), found `{}`", f(i)),
                )
            })
        };
        let index = int(0)?;
        if index >= self.layout.total {
            return Err(RowProblem::from(err(
                0,
                format!("index {index} is beyond the sweep's {}", self.layout.total),
            )));
        }
        let (v, day, g, j) = self.layout.locate(index);
        let sv = &self.vehicles[v];
        let expect = |i: usize, want: &str| -> Result<(), String> {
            if f(i) == want {
                Ok(())
            } else {
                Err(err(
                    i,
                    format!("expected `{want}` for index {index}, found `{}`", f(i)),
                ))
            }
        };
        expect(1, &sv.id)?;
        expect(2, &day.to_string())?;
        expect(3, &sv.generators[g as usize])?;
        let design_index = sv.index_of(j).unwrap_or(u64::MAX);
        expect(4, &design_index.to_string())?;
        if !self.bank_names.iter().any(|b| b == f(5)) {
            return Err(RowProblem::from(err(
                5,
                format!("`{}` is not a bank of this sweep", f(5)),
            )));
        }
        let banks = int(6)?;
        if banks == 0 || banks > u32::MAX as u64 {
            return Err(RowProblem::from(err(
                6,
                format!("expected a count ≥ 1, found `{}`", f(6)),
            )));
        }
        num(7)?;
        num(8)?;
        let feasible = match f(9) {
            "0" => false,
            "1" => true,
            other => return Err(err(9, format!("expected 0 or 1, found `{other}`")).into()),
        };
        let flags = u32::try_from(int(10)?)
            .map_err(|_| err(10, format!("expected a 32-bit mask, found `{}`", f(10))))?;
        if f(11) != flag_names(flags) {
            return Err(RowProblem::from(err(
                11,
                format!(
                    "expected `{}` for flags {flags}, found `{}`",
                    flag_names(flags),
                    f(11)
                ),
            )));
        }
        if feasible != (flags == 0) {
            return Err(RowProblem::from(err(
                9,
                format!("{} disagrees with flags {flags}", feasible as u8),
            )));
        }
        Ok(ParsedRow {
            index,
            vehicle: v,
            day,
            option: g as usize,
            design: j,
            design_index,
            outcome: Outcome {
                cost_money: num(12)?,
                objective_money: num(13)?,
                feasible,
                flags,
                fuel_l_per_day: num(14)?,
                conventional_fuel_l_per_day: num(15)?,
                plug_in_kwh_per_day: num(16)?,
                initial_cost_money: num(17)?,
                replacement_cost_money: num(18)?,
                npv_money: num(19)?,
                restart_wear_money: num(20)?,
                payload_money: num(21)?,
                degradation_money: num(22)?,
                net_carbon_money: num(23)?,
            },
        })
    }
}
