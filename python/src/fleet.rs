//! `raps.fleet`: `fleet run`'s analyses and `fleet ingest`'s days. The tables are the
//! library's own report CSVs (`report::fleet::csv`: per-vehicle results, the standard
//! design, the retrofit plan, the totals; `cycle::stats` for logged days) read into Arrow
//! record batches, so a DataFrame holds what the report's CSV file holds.

use crate::sweep::csv_to_batch;
use crate::{Cycle, FileErr, RapsError, evaluator, input_err};
use arrow::pyarrow::ToPyArrow;
use pyo3::prelude::*;
use raps::cycle::log::{self, LogOptions};
use raps::cycle::stats;
use raps::fleet::analysis::{self, AnalysisConfig, Evaluate};
use raps::fleet::{Fleet, FleetError, survey};
use raps::report::fleet::csv as report_csv;
use std::collections::BTreeMap;
use std::path::Path;

fn fleet_err(e: FleetError) -> PyErr {
    match e {
        FleetError::Input(e) => input_err(e),
        FleetError::Sweep(e) => crate::sweep_err(e),
        FleetError::Fs(e) => FileErr::new_err(e.to_string()),
        other => RapsError::new_err(other.to_string()),
    }
}

/// Runs the fleet analyses of `manifest` (a fleet TOML) on the CPU or GPU; returns the
/// tables (`vehicles`, `options`, `plan`, `frontier`, `standard`, `totals`) as pyarrow
/// RecordBatches.
#[pyfunction]
#[pyo3(signature = (manifest, soc_step=0.02, battery_budget=5000.0, feasible_share=1.0, budget=None, backend="auto"))]
pub fn fleet_run<'py>(
    py: Python<'py>,
    manifest: &str,
    soc_step: f64,
    battery_budget: f64,
    feasible_share: f64,
    budget: Option<f64>,
    backend: &str,
) -> PyResult<BTreeMap<String, Bound<'py, PyAny>>> {
    let fleet = Fleet::load(Path::new(manifest)).map_err(input_err)?;
    let mut cfg = AnalysisConfig::default();
    cfg.grid.soc_step = soc_step;
    cfg.grid.battery_budget_money = battery_budget;
    cfg.feasible_share = feasible_share;
    cfg.budget_money = budget;
    cfg.check().map_err(input_err)?;
    let mut ev = evaluator(backend)?;
    let study = py
        .detach(|| {
            let survey = survey::survey(&fleet, &mut ())?;
            let mut src = Evaluate {
                evaluator: ev.as_mut(),
                cfg: cfg.engine,
            };
            analysis::run(&fleet, &survey, &cfg, &mut src, &mut ())
        })
        .map_err(fleet_err)?;
    let tables = [
        ("vehicles", report_csv::vehicles_csv(&study)),
        ("options", report_csv::options_csv(&study)),
        ("plan", report_csv::plan_csv(&study)),
        ("frontier", report_csv::frontier_csv(&study)),
        ("standard", report_csv::standard_csv(&study)),
        ("totals", report_csv::totals_csv(&study)),
    ];
    let mut out = BTreeMap::new();
    for (name, text) in tables {
        out.insert(
            name.to_string(),
            csv_to_batch(text.as_bytes())?.to_pyarrow(py)?,
        );
    }
    Ok(out)
}

/// Reads a telematics CSV or GPX log (`fleet ingest`): returns each day as a `Cycle` (parked
/// stretches cut, as the model simulates it) and the per-day statistics as a pyarrow
/// RecordBatch.
#[pyfunction]
pub fn fleet_ingest<'py>(
    py: Python<'py>,
    log_path: &str,
) -> PyResult<(Vec<Cycle>, Bound<'py, PyAny>)> {
    let l = py
        .detach(|| log::load(Path::new(log_path), &LogOptions::default()))
        .map_err(input_err)?;
    let days: Vec<Cycle> = l
        .days
        .iter()
        .map(|d| Cycle {
            cycle: d.driven_cycle(),
        })
        .collect();
    let rows: Vec<_> = l.days.iter().map(stats::of_day).collect();
    let mut buf = Vec::new();
    stats::write_csv(&mut buf, &rows).map_err(|e| FileErr::new_err(e.to_string()))?;
    Ok((days, csv_to_batch(&buf)?.to_pyarrow(py)?))
}
