//! Scenario files (TOML text or a JSON-encoded dict) to runnable auv-core scenarios, and their
//! simulation to numpy arrays.

use auv_core::scenario::build::channel_keys;
use auv_core::scenario::spec::ScenarioSpec;
use auv_core::scenario::{LoggedInputs, Origin, RunError, Scenario, SpecError};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray2};
use pyo3::prelude::*;

use crate::errors::{ScenarioError, VehicleError, core_err};
use crate::vehicle::PyVehicle;

/// A scenario error, as the class of the file it is in, with that file named.
pub fn spec_err(e: SpecError, scenario_origin: &str, vehicle_origin: &str) -> PyErr {
    match e.spec().map(|s| s.origin) {
        Some(Origin::Vehicle) => VehicleError::new_err(format!("{vehicle_origin}: {e}")),
        Some(Origin::InputCsv) => {
            ScenarioError::new_err(format!("{scenario_origin}: input_csv: {e}"))
        }
        Some(Origin::Scenario) | None => ScenarioError::new_err(format!("{scenario_origin}: {e}")),
    }
}

/// A run's failure as the Python exception of its cause.
pub fn run_err(e: RunError) -> PyErr {
    match e {
        RunError::Stopped { .. } => ScenarioError::new_err(e.to_string()),
        e => core_err(e),
    }
}

/// A runnable scenario: the parsed file, its vehicle and logged commands, and the built
/// scenario.
#[pyclass(frozen, module = "auv._auv", name = "Scenario")]
#[derive(Debug, Clone)]
pub struct PyScenario {
    /// The scenario file, parsed.
    pub spec: ScenarioSpec,
    /// The vehicle it runs.
    pub vehicle: PyVehicle,
    /// Logged commands (`[input_csv]`), already read.
    pub logged: Option<LoggedInputs>,
    /// The built scenario (cloned for each run).
    pub built: Scenario,
    /// Where the scenario came from, for messages.
    pub origin: String,
}

fn parse_spec_toml(text: &str, origin: &str) -> PyResult<ScenarioSpec> {
    toml::from_str(text).map_err(|e| ScenarioError::new_err(format!("{origin}: {e}")))
}

fn parse_spec_json(text: &str, origin: &str) -> PyResult<ScenarioSpec> {
    serde_json::from_str(text).map_err(|e| ScenarioError::new_err(format!("{origin}: {e}")))
}

impl PyScenario {
    /// Builds from a parsed spec (checks everything, as the CLI does before running).
    pub fn new(
        spec: ScenarioSpec,
        vehicle: PyVehicle,
        logged: Option<LoggedInputs>,
        origin: String,
    ) -> PyResult<Self> {
        let params = vehicle.six_dof("a scenario")?;
        let built = Scenario::build(&spec, params, logged.as_ref())
            .map_err(|e| spec_err(e, &origin, &vehicle.origin))?;
        Ok(Self {
            spec,
            vehicle,
            logged,
            built,
            origin,
        })
    }
}

/// Logged commands as Python passes them: `(t, [(key, values)])`.
pub type LoggedColumns = (Vec<f64>, Vec<(String, Vec<f64>)>);

/// Logged commands from `t` and `(key, values)` columns.
fn logged_inputs(logged: Option<LoggedColumns>) -> Option<LoggedInputs> {
    logged.map(|(times_secs, columns)| LoggedInputs {
        times_secs,
        columns,
    })
}

#[pymethods]
impl PyScenario {
    /// Builds a scenario from its TOML text, the vehicle it names (loaded by the caller) and
    /// its logged commands (`(t, [(key, values)])`, read by the caller) if it has an
    /// `[input_csv]`.
    #[staticmethod]
    #[pyo3(signature = (text, origin, vehicle, logged=None))]
    fn from_toml(
        text: &str,
        origin: &str,
        vehicle: PyRef<'_, PyVehicle>,
        logged: Option<LoggedColumns>,
    ) -> PyResult<Self> {
        let spec = parse_spec_toml(text, origin)?;
        Self::new(
            spec,
            vehicle.clone(),
            logged_inputs(logged),
            origin.to_string(),
        )
    }

    /// As `from_toml`, from JSON text of a dict with the keys of a scenario file.
    #[staticmethod]
    #[pyo3(signature = (text, origin, vehicle, logged=None))]
    fn from_json(
        text: &str,
        origin: &str,
        vehicle: PyRef<'_, PyVehicle>,
        logged: Option<LoggedColumns>,
    ) -> PyResult<Self> {
        let spec = parse_spec_json(text, origin)?;
        Self::new(
            spec,
            vehicle.clone(),
            logged_inputs(logged),
            origin.to_string(),
        )
    }

    /// The files a scenario's TOML text refers to: `(vehicle, input_csv file or None,
    /// input_csv columns or None)`, for the caller to read.
    #[staticmethod]
    fn references_toml(
        text: &str,
        origin: &str,
    ) -> PyResult<(String, Option<String>, Option<Vec<String>>)> {
        let spec = parse_spec_toml(text, origin)?;
        Ok(references(&spec))
    }

    /// As `references_toml`, for JSON text.
    #[staticmethod]
    fn references_json(
        text: &str,
        origin: &str,
    ) -> PyResult<(String, Option<String>, Option<Vec<String>>)> {
        let spec = parse_spec_json(text, origin)?;
        Ok(references(&spec))
    }

    /// Input keys the vehicle accepts (`n`, `n_rpm`, `delta_r`, `delta_r_deg`, ...).
    #[staticmethod]
    fn channel_keys(vehicle: &PyVehicle) -> PyResult<Vec<String>> {
        let params = vehicle.six_dof("input keys")?;
        let v = auv_core::vehicle::Vehicle::new(params).map_err(core_err)?;
        Ok(channel_keys(&v))
    }

    /// Output column names (`t`, states, inputs, actuator states, set-points).
    #[getter]
    fn columns(&self) -> Vec<String> {
        self.built.columns.names.clone()
    }

    /// Output sample times, s.
    #[getter]
    fn sample_times<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, numpy::PyArray1<f64>>> {
        self.check_samples()?;
        Ok(self.built.sample_times.to_vec().into_pyarray(py))
    }

    /// Where the scenario came from.
    #[getter]
    fn origin(&self) -> String {
        self.origin.clone()
    }

    /// Scenario name (`name` key, else empty).
    #[getter]
    fn name(&self) -> String {
        self.spec.name.clone().unwrap_or_default()
    }

    /// The vehicle.
    #[getter]
    fn vehicle(&self) -> PyVehicle {
        self.vehicle.clone()
    }

    /// Runs the scenario (GIL released) and returns the output rows, shape
    /// `(samples, columns)`, as a C-contiguous array that owns the Rust buffer (no copy).
    fn simulate<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        self.check_samples()?;
        let mut sc = self.built.clone();
        let ncol = sc.columns.len();
        let n = sc.sample_times.len();
        let data = py
            .detach(move || {
                let mut data = Vec::with_capacity(n * ncol);
                sc.run(|row| {
                    data.extend_from_slice(row);
                    true
                })
                .map(|_| data)
            })
            .map_err(run_err)?;
        let rows = data.len() / ncol.max(1);
        let arr = Array2::from_shape_vec((rows, ncol), data)
            .map_err(|e| ScenarioError::new_err(e.to_string()))?;
        Ok(arr.into_pyarray(py))
    }

    /// The `[sweep] seed` of the scenario, if any.
    #[getter]
    fn sweep_seed(&self) -> Option<u64> {
        self.spec.sweep.as_ref().and_then(|s| s.seed)
    }

    /// Runs `start..stop` of the scenario's sweep with seed `seed` on `jobs` threads (0: all
    /// cores), GIL released. Returns `(names, values, failures)`: `names` = `run`, the
    /// dispersed paths, the metric names; `values` one row per run in run order (the run index
    /// as a float first); `failures` the reason of each failed run, `None` for the others.
    #[pyo3(signature = (seed, start, stop, jobs=0))]
    fn sweep<'py>(
        &self,
        py: Python<'py>,
        seed: u64,
        start: u64,
        stop: u64,
        jobs: usize,
    ) -> PyResult<crate::sweep::SweepRows<'py>> {
        crate::sweep::sweep_rows(self, py, seed, start, stop, jobs)
    }

    /// For benchmarks: the mean wall time, s, of one run done entirely in Rust (the run and
    /// the row buffer `simulate` fills, without any Python object), over `repeats` runs.
    fn bench_rust_secs(&self, py: Python<'_>, repeats: usize) -> PyResult<f64> {
        self.check_samples()?;
        let mut sc = self.built.clone();
        let ncol = sc.columns.len();
        let n = sc.sample_times.len();
        let repeats = repeats.max(1);
        py.detach(move || {
            let t0 = std::time::Instant::now();
            for _ in 0..repeats {
                let mut data = Vec::with_capacity(n * ncol);
                sc.run(|row| {
                    data.extend_from_slice(row);
                    true
                })?;
                std::hint::black_box(&data);
            }
            Ok(t0.elapsed().as_secs_f64() / repeats as f64)
        })
        .map_err(run_err)
    }

    fn __repr__(&self) -> String {
        self.repr()
    }
}

impl PyScenario {
    /// Refuses (ScenarioError) a run of more samples than the default limit, before the
    /// output array is allocated.
    fn check_samples(&self) -> PyResult<()> {
        self.built
            .check_samples(auv_core::scenario::build::DEFAULT_MAX_SAMPLES)
            .map_err(|e| ScenarioError::new_err(format!("{}: {e}", self.origin)))
    }

    fn repr(&self) -> String {
        format!(
            "Scenario({:?}, vehicle={:?}, origin={})",
            self.name(),
            self.vehicle.name(),
            self.origin
        )
    }
}

fn references(spec: &ScenarioSpec) -> (String, Option<String>, Option<Vec<String>>) {
    (
        spec.vehicle.clone(),
        spec.input_csv.as_ref().map(|c| c.file.clone()),
        spec.input_csv.as_ref().and_then(|c| c.columns.clone()),
    )
}
