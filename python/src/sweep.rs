//! `raps.sweep`: the exhaustive grid of the command line's `raps sweep`, evaluated with the
//! GIL released, its rows arriving as Arrow record batches (one per chunk) with the sweep
//! CSV's columns, units and kinds. Each row is the CSV's own text (`sweep::csv::row`) read
//! into typed columns (`sweep::verified::parquet::Columns`), the same path a Parquet sweep
//! takes, so a DataFrame, a CSV and a Parquet file of one sweep hold the same numbers to
//! the last bit.

use crate::{Cycle, Vehicle, case, evaluator, input_err, sweep_err};
use arrow::array::RecordBatch;
use arrow::pyarrow::ToPyArrow;
use pyo3::prelude::*;
use raps::design::Design;
use raps::progress::Progress;
use raps::sim::Evaluation;
use raps::sweep::csv::row;
use raps::sweep::record::TABLE;
use raps::sweep::run::{self, Sink, SweepConfig};
use raps::sweep::verified::parquet::Columns;
use raps::sweep::{GridRequest, Shard, SweepError};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// Collects each chunk as a record batch.
struct BatchSink {
    cycles: Vec<String>,
    banks: Vec<String>,
    columns: Columns,
    batches: Vec<RecordBatch>,
    /// Set when the progress callback raised: the sweep stops at the next chunk.
    stop: Arc<AtomicBool>,
}

impl Sink for BatchSink {
    fn chunk(
        &mut self,
        first: u64,
        designs: &[Design],
        evals: &[Vec<Evaluation>],
    ) -> Result<(), SweepError> {
        if self.stop.load(Ordering::Relaxed) {
            return Err(SweepError::Refused(
                "stopped by the progress callback".into(),
            ));
        }
        for (j, d) in designs.iter().enumerate() {
            for (c, ev) in evals.iter().enumerate() {
                let fields = row(
                    first + j as u64,
                    &self.cycles[c],
                    &self.banks[d.bank],
                    &ev[j],
                );
                self.columns
                    .push_text(&::csv::StringRecord::from(&fields[..]))
                    .map_err(SweepError::Refused)?;
            }
        }
        self.batches.push(self.columns.batch());
        Ok(())
    }
}

/// Calls a Python callable `progress(done, total)` after each chunk (attaching to the
/// interpreter for the call); the first exception it raises stops the sweep and is raised.
struct Callback {
    callable: Option<Py<PyAny>>,
    done: u64,
    total: u64,
    error: Option<PyErr>,
    stop: Arc<AtomicBool>,
}

impl Progress for Callback {
    fn stage(&mut self, _: &str, total: Option<u64>) {
        self.total = total.unwrap_or(0);
    }
    fn advance(&mut self, n: u64) {
        self.done += n;
        if let (Some(cb), None) = (&self.callable, &self.error) {
            let (done, total) = (self.done, self.total);
            if let Err(e) = Python::attach(|py| cb.call1(py, (done, total)).map(drop)) {
                self.error = Some(e);
                self.stop.store(true, Ordering::Relaxed);
            }
        }
    }
    fn note(&mut self, _: &str) {}
}

/// Sweeps the design grid on `cycles`; returns the rows as a list of pyarrow RecordBatches.
#[pyfunction]
#[pyo3(signature = (
    cycles, vehicle=None, banks=None, soc_step=0.02, soc_low_min=0.0, soc_low_max=0.95,
    soc_high_max=1.0, banks_max=None, battery_budget=5000.0, backend="auto", progress=None,
    chunk=16384, shard=None
))]
#[allow(clippy::too_many_arguments)]
pub fn sweep<'py>(
    py: Python<'py>,
    cycles: Vec<PyRef<'py, Cycle>>,
    vehicle: Option<&Vehicle>,
    banks: Option<Vec<String>>,
    soc_step: f64,
    soc_low_min: f64,
    soc_low_max: f64,
    soc_high_max: f64,
    banks_max: Option<u32>,
    battery_budget: f64,
    backend: &str,
    progress: Option<Py<PyAny>>,
    chunk: usize,
    shard: Option<&str>,
) -> PyResult<Vec<Bound<'py, PyAny>>> {
    if cycles.is_empty() {
        return Err(crate::InputErr::new_err(
            "cycles: expected at least one cycle",
        ));
    }
    if chunk == 0 {
        return Err(crate::InputErr::new_err(
            "chunk: expected at least 1 design per evaluator call",
        ));
    }
    let mut cases = Vec::new();
    for c in &cycles {
        cases.push(case(c, vehicle)?);
    }
    let infos = run::cycle_infos(&cases).map_err(sweep_err)?;
    let req = GridRequest {
        banks: banks.unwrap_or_default(),
        soc_step,
        soc_low_min,
        soc_low_max,
        soc_high_max,
        banks_max,
        battery_budget_money: battery_budget,
    };
    let p = &cases[0].params;
    let grid = req
        .grid(&p.banks, p.economics.battery_tax, cases[0].peak_service_w)
        .map_err(input_err)?;
    let shard = shard
        .map(Shard::parse)
        .transpose()
        .map_err(input_err)?
        .unwrap_or(Shard::WHOLE);
    let range = shard.range(grid.total);
    let mut sink = BatchSink {
        cycles: infos.iter().map(|c| c.name.clone()).collect(),
        banks: p.banks.bank.iter().map(|b| b.name.clone()).collect(),
        columns: Columns::new(TABLE.columns, TABLE.kinds),
        batches: Vec::new(),
        stop: Arc::new(AtomicBool::new(false)),
    };
    let mut evaluator = evaluator(backend)?;
    let mut cb = Callback {
        callable: progress,
        done: 0,
        total: range.end - range.start,
        error: None,
        stop: sink.stop.clone(),
    };
    cb.stage("evaluating", Some(range.end - range.start));
    let cfg = SweepConfig {
        chunk,
        stop_after_chunks: None,
    };
    let ran = py.detach(|| {
        run::run(
            &grid,
            range,
            &cases,
            evaluator.as_mut(),
            &cfg,
            &mut sink,
            &mut cb,
        )
    });
    if let Some(e) = cb.error {
        return Err(e);
    }
    ran.map_err(sweep_err)?;
    if sink.batches.is_empty() {
        sink.batches.push(sink.columns.batch());
    }
    sink.batches.iter().map(|b| b.to_pyarrow(py)).collect()
}

/// A CSV the library wrote (e.g. a trace) as one record batch: a column whose fields all
/// read as numbers (empty ones as nulls) is float64, any other is text.
pub fn csv_to_batch(text: &[u8]) -> PyResult<RecordBatch> {
    let bad = |e: ::csv::Error| crate::FileErr::new_err(e.to_string());
    let mut r = ::csv::ReaderBuilder::new().from_reader(text);
    let header: Vec<String> = r.headers().map_err(bad)?.iter().map(String::from).collect();
    let records: Vec<::csv::StringRecord> = r.records().collect::<Result<_, _>>().map_err(bad)?;
    let numeric = |i: usize| {
        records.iter().all(|rec| {
            rec.get(i)
                .is_some_and(|f| f.is_empty() || f.parse::<f64>().is_ok())
        })
    };
    let mut arrays: Vec<arrow::array::ArrayRef> = Vec::new();
    let mut fields = Vec::new();
    for (i, name) in header.iter().enumerate() {
        if numeric(i) {
            let a: arrow::array::Float64Array = records
                .iter()
                .map(|rec| rec.get(i).and_then(|f| f.parse::<f64>().ok()))
                .collect();
            arrays.push(std::sync::Arc::new(a));
            fields.push(arrow::datatypes::Field::new(
                name,
                arrow::datatypes::DataType::Float64,
                true,
            ));
        } else {
            let a: arrow::array::StringArray = records.iter().map(|rec| rec.get(i)).collect();
            arrays.push(std::sync::Arc::new(a));
            fields.push(arrow::datatypes::Field::new(
                name,
                arrow::datatypes::DataType::Utf8,
                true,
            ));
        }
    }
    RecordBatch::try_new(
        std::sync::Arc::new(arrow::datatypes::Schema::new(fields)),
        arrays,
    )
    .map_err(|e| crate::RapsError::new_err(e.to_string()))
}
