//! `raps._raps`, the native half of the Python package (the Python half, `python/raps/`,
//! wraps it in DataFrames). An edge like the command line: every number comes from a library
//! call, the `RAPS_*` variables are read here (as `cli::eval_options` does), and library
//! errors become Python exceptions carrying the library's own messages (file:line:field,
//! `--set path`): `InputError` (a `ValueError`) for bad input, `FileError` (an `OSError`) for
//! files, `SweepError` (a `RuntimeError`) for the rest. Evaluations run with the GIL
//! released; a progress callback is called (with the GIL) after each chunk.

use arrow::pyarrow::ToPyArrow;
use pyo3::exceptions::{PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use raps::cycle::{self, DriveCycle, ServiceLoad};
use raps::design::Design;
use raps::error::InputError;
use raps::eval::{self, Backend, EvalOptions};
use raps::params::{ParamSources, Params};
use raps::sim::{self, Case};

mod fleet;
mod sweep;

pyo3::create_exception!(
    _raps,
    RapsError,
    PyRuntimeError,
    "A raps failure (base class)."
);
pyo3::create_exception!(
    _raps,
    InputErr,
    PyValueError,
    "Bad input: the message names its source (file:line:field, a parameter path or argument)."
);
pyo3::create_exception!(
    _raps,
    FileErr,
    PyOSError,
    "A file could not be read or written (the path is in the message)."
);

/// Bad input as `raps.InputError`; a file that cannot be read as `raps.FileError`.
pub(crate) fn input_err(e: InputError) -> PyErr {
    match e {
        InputError::Io { .. } => FileErr::new_err(e.to_string()),
        other => InputErr::new_err(other.to_string()),
    }
}

/// Any library error, by kind.
pub(crate) fn sweep_err(e: raps::sweep::SweepError) -> PyErr {
    use raps::sweep::SweepError as E;
    match e {
        E::Input(e) => input_err(e),
        E::Fs(e) => FileErr::new_err(e.to_string()),
        other => RapsError::new_err(other.to_string()),
    }
}

/// The vehicle, battery catalogue and economics of a run, with `--set`-style overrides.
#[pyclass(module = "raps._raps", name = "Vehicle", skip_from_py_object)]
#[derive(Clone)]
pub struct Vehicle {
    pub(crate) sources: ParamSources,
    pub(crate) service: String,
}

impl Vehicle {
    fn new(sources: ParamSources) -> PyResult<Vehicle> {
        let v = Vehicle {
            sources,
            service: "reefer_1100w".into(),
        };
        v.params()?;
        Ok(v)
    }

    pub(crate) fn params(&self) -> PyResult<Params> {
        Params::load(&self.sources).map_err(input_err)
    }

    pub(crate) fn service_load(&self) -> PyResult<ServiceLoad> {
        ServiceLoad::load(&self.service).map_err(input_err)
    }
}

#[pymethods]
impl Vehicle {
    /// A shipped vehicle preset by name (`raps.presets()`).
    #[staticmethod]
    fn preset(name: &str) -> PyResult<Vehicle> {
        Vehicle::new(ParamSources {
            vehicle: Some(name.to_string()),
            ..Default::default()
        })
    }

    /// A vehicle from a TOML (or JSON) file; `banks` and `economics` files optionally.
    #[staticmethod]
    #[pyo3(signature = (path, banks=None, economics=None))]
    fn from_toml(
        path: &str,
        banks: Option<String>,
        economics: Option<String>,
    ) -> PyResult<Vehicle> {
        Vehicle::new(ParamSources {
            vehicle: Some(path.to_string()),
            banks,
            economics,
            ..Default::default()
        })
    }

    /// Sets one parameter, as `--set path=value` does (same paths, same range checks; the
    /// error names `--set path`). `value` is a number or text.
    fn set(&mut self, path: &str, value: &Bound<'_, PyAny>) -> PyResult<()> {
        let text = match value.extract::<f64>() {
            Ok(x) if value.extract::<bool>().is_err() => format!("{x:?}"),
            _ => value.str()?.to_string(),
        };
        let mut next = self.sources.clone();
        next.set.push(format!("{path}={text}"));
        Params::load(&next).map_err(input_err)?;
        self.sources = next;
        Ok(())
    }

    /// The service load: a shipped name, `none`, a periodic TOML or a per-second CSV.
    fn set_service(&mut self, service: &str) -> PyResult<()> {
        ServiceLoad::load(service).map_err(input_err)?;
        self.service = service.to_string();
        Ok(())
    }

    /// Every parameter as JSON text (what `raps params` prints).
    fn to_json(&self) -> PyResult<String> {
        serde_json::to_string(&self.params()?).map_err(|e| RapsError::new_err(e.to_string()))
    }

    fn __repr__(&self) -> String {
        format!(
            "Vehicle({}, {} override(s), service {})",
            self.sources.vehicle.as_deref().unwrap_or("gmc_savana_2500"),
            self.sources.set.len(),
            self.service
        )
    }
}

/// A drive cycle (or a logged day), resampled to 1 s as the command line loads it.
#[pyclass(module = "raps._raps", name = "Cycle", skip_from_py_object)]
#[derive(Clone)]
pub struct Cycle {
    pub(crate) cycle: DriveCycle,
}

#[pymethods]
impl Cycle {
    /// A shipped cycle (udds, ftp75, hwfet, nycc, us06, industry_partner, general).
    #[staticmethod]
    fn named(name: &str) -> PyResult<Cycle> {
        if !cycle::shipped_names().contains(&name) {
            return Err(InputErr::new_err(format!(
                "cycle `{name}`: not a shipped cycle (expected one of {})",
                cycle::shipped_names().join(", ")
            )));
        }
        Ok(Cycle {
            cycle: cycle::load(name).map_err(input_err)?,
        })
    }

    /// A trace CSV, a TOML composite, or a telematics CSV/GPX log of one day.
    #[staticmethod]
    fn from_file(path: &str) -> PyResult<Cycle> {
        if !std::path::Path::new(path).exists() {
            return Err(FileErr::new_err(format!("{path}: file not found")));
        }
        Ok(Cycle {
            cycle: cycle::load(path).map_err(input_err)?,
        })
    }

    /// A trace from arrays (numpy or lists): time in s, speed in m/s, optional grade (rise
    /// over run). Checked like a trace file named `name`.
    #[staticmethod]
    #[pyo3(signature = (time_s, speed_mps, grade=None, name="arrays"))]
    fn from_arrays(
        time_s: Vec<f64>,
        speed_mps: Vec<f64>,
        grade: Option<Vec<f64>>,
        name: &str,
    ) -> PyResult<Cycle> {
        let n = time_s.len();
        if speed_mps.len() != n || grade.as_ref().is_some_and(|g| g.len() != n) {
            return Err(InputErr::new_err(format!(
                "{name}: time_s, speed_mps and grade must have the same length (found {n}, {}, {})",
                speed_mps.len(),
                grade.as_ref().map_or(n, |g| g.len())
            )));
        }
        let mut text = String::from(if grade.is_some() {
            "time_s,speed_mps,grade\n"
        } else {
            "time_s,speed_mps\n"
        });
        for i in 0..n {
            text += &format!("{:?},{:?}", time_s[i], speed_mps[i]);
            if let Some(g) = &grade {
                text += &format!(",{:?}", g[i]);
            }
            text.push('\n');
        }
        Ok(Cycle {
            cycle: cycle::trace::parse(name, name, &text).map_err(input_err)?,
        })
    }

    #[getter]
    fn name(&self) -> String {
        self.cycle.name.clone()
    }
    #[getter]
    fn duration_s(&self) -> f64 {
        self.cycle.duration_s()
    }
    #[getter]
    fn distance_km(&self) -> f64 {
        self.cycle.distance_km()
    }
    /// Speed samples, m/s (1 s apart).
    #[getter]
    fn speed_mps(&self) -> Vec<f64> {
        self.cycle.speed_mps.clone()
    }
    /// What the loader did that a user should know (resampling, …).
    #[getter]
    fn notices(&self) -> Vec<String> {
        self.cycle.notices.clone()
    }

    fn __repr__(&self) -> String {
        format!(
            "Cycle({}, {:.0} s, {:.2} km)",
            self.cycle.name,
            self.cycle.duration_s(),
            self.cycle.distance_km()
        )
    }
}

/// Names of the shipped vehicle presets.
#[pyfunction]
fn presets() -> Vec<String> {
    raps::params::VEHICLES
        .iter()
        .map(|(n, _)| n.to_string())
        .collect()
}

/// Names of the shipped drive cycles.
#[pyfunction]
fn cycles() -> Vec<String> {
    cycle::shipped_names()
        .iter()
        .map(|s| s.to_string())
        .collect()
}

/// The case of `cycle` on `vehicle` (default: the GMC Savana 2500 with the reefer load).
pub(crate) fn case(cycle: &Cycle, vehicle: Option<&Vehicle>) -> PyResult<Case> {
    let v = match vehicle {
        Some(v) => v.clone(),
        None => Vehicle::new(ParamSources::default())?,
    };
    Case::new(v.params()?, cycle.cycle.clone(), v.service_load()?).map_err(input_err)
}

/// Simulates one day: returns the `simulate --json` document as JSON text and, when
/// `trace`, the per-second trace (of the design, or of the conventional van) as a pyarrow
/// RecordBatch.
#[pyfunction]
#[pyo3(signature = (cycle, vehicle=None, design=None, trace=false))]
fn simulate<'py>(
    py: Python<'py>,
    cycle: &Cycle,
    vehicle: Option<&Vehicle>,
    design: Option<&str>,
    trace: bool,
) -> PyResult<(String, Option<Bound<'py, PyAny>>)> {
    let case = case(cycle, vehicle)?;
    let design = design
        .map(|s| Design::parse(s, &case.params.banks))
        .transpose()
        .map_err(input_err)?;
    let (doc, rows) = py.detach(|| {
        let doc = sim::json::document(&case, design.as_ref());
        let rows = trace.then(|| {
            let mut rows = Vec::with_capacity(case.len());
            match &design {
                Some(d) => {
                    sim::raps::simulate(&case, &case.design_model(d), &mut rows);
                }
                None => {
                    sim::conventional::simulate(&case, &mut rows);
                }
            }
            rows
        });
        (doc, rows)
    });
    let text = serde_json::to_string(&doc).map_err(|e| RapsError::new_err(e.to_string()))?;
    let batch = match rows {
        Some(rows) => {
            let mut csv = Vec::new();
            sim::trace::write_csv(&mut csv, &rows).map_err(|e| FileErr::new_err(e.to_string()))?;
            Some(sweep::csv_to_batch(&csv)?.to_pyarrow(py)?)
        }
        None => None,
    };
    Ok((text, batch))
}

/// The evaluator options of this process: the `RAPS_*` variables, as the command line reads
/// them.
pub(crate) fn eval_options() -> PyResult<EvalOptions> {
    let (o, _notices) = EvalOptions::from_vars(|k| std::env::var(k).ok())
        .map_err(|e| InputErr::new_err(e.to_string()))?;
    Ok(o)
}

pub(crate) fn backend(name: &str) -> PyResult<Backend> {
    match name {
        "auto" => Ok(Backend::Auto),
        "gpu" => Ok(Backend::Gpu),
        "cpu" => Ok(Backend::Cpu),
        other => Err(InputErr::new_err(format!(
            "backend: expected auto, gpu or cpu, found `{other}`"
        ))),
    }
}

pub(crate) fn evaluator(name: &str) -> PyResult<Box<dyn eval::Evaluator>> {
    eval::make(backend(name)?, &eval_options()?)
        .map(|s| s.evaluator)
        .map_err(|e| RapsError::new_err(e.to_string()))
}

#[pymodule]
fn _raps(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("RapsError", m.py().get_type::<RapsError>())?;
    m.add("InputError", m.py().get_type::<InputErr>())?;
    m.add("FileError", m.py().get_type::<FileErr>())?;
    m.add_class::<Vehicle>()?;
    m.add_class::<Cycle>()?;
    m.add_function(wrap_pyfunction!(presets, m)?)?;
    m.add_function(wrap_pyfunction!(cycles, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep, m)?)?;
    m.add_function(wrap_pyfunction!(fleet::fleet_run, m)?)?;
    m.add_function(wrap_pyfunction!(fleet::fleet_ingest, m)?)?;
    Ok(())
}
