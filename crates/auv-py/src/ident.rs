//! Measured data (CSV text or numpy columns) to auv-ident experiments, and identification with
//! its report (the JSON of FORMATS.md) and the free-run simulations of the validation.

use auv_ident::data::{CsvOptions, Experiment, Unit, parse_csv, unwrap_angle};
use auv_ident::identify::{IdentOptions, Start, identify};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1};
use pyo3::prelude::*;

use crate::errors::{DataError, ident_err};

/// One experiment: strictly increasing time and named channels (NaN = missing).
#[pyclass(frozen, module = "auv._auv", name = "Experiment")]
#[derive(Debug, Clone)]
pub struct PyExperiment {
    /// The data.
    pub exp: Experiment,
}

fn csv_options(
    rename: Vec<(String, String)>,
    units: Vec<(String, String)>,
) -> PyResult<CsvOptions> {
    let mut opts = CsvOptions::default();
    for (from, to) in rename {
        opts.rename.push((from, to));
    }
    for (col, unit) in units {
        let u = Unit::parse(&col, &unit).map_err(ident_err)?;
        opts.units.push((col, u));
    }
    Ok(opts)
}

#[pymethods]
impl PyExperiment {
    /// Parses CSV text in the layout of FORMATS.md. `rename` pairs `(name in file, SNAME
    /// name)`; `units` pairs `(column, "deg" | "rpm")` converted to SI; `psi` is unwrapped.
    #[staticmethod]
    #[pyo3(signature = (text, name, rename=Vec::new(), units=Vec::new()))]
    fn from_csv(
        py: Python<'_>,
        text: &str,
        name: &str,
        rename: Vec<(String, String)>,
        units: Vec<(String, String)>,
    ) -> PyResult<Self> {
        let opts = csv_options(rename, units)?;
        let exp = py
            .detach(|| parse_csv(text, name, &opts))
            .map_err(|e| DataError::new_err(format!("{name}: {e}")))?;
        Ok(Self { exp })
    }

    /// An experiment from time `t` (s) and `(name, values)` columns (already renamed); `units`
    /// converts columns from degrees or rpm; `psi` is unwrapped.
    #[staticmethod]
    #[pyo3(signature = (name, t, columns, units=Vec::new()))]
    fn from_columns(
        name: &str,
        t: PyReadonlyArray1<'_, f64>,
        columns: Vec<(String, PyReadonlyArray1<'_, f64>)>,
        units: Vec<(String, String)>,
    ) -> PyResult<Self> {
        let err = |e| DataError::new_err(format!("{name}: {}", ident_err_text(e)));
        let mut exp = Experiment::new(name, t.as_slice()?.to_vec()).map_err(err)?;
        for (col, values) in columns {
            let mut v = values.as_slice()?.to_vec();
            if let Some((_, unit)) = units.iter().find(|(c, _)| *c == col) {
                let k = Unit::parse(&col, unit).map_err(ident_err)?.to_si();
                v.iter_mut().for_each(|x| *x *= k);
            }
            if col == "psi" {
                unwrap_angle(&mut v);
            }
            exp.insert(col, v).map_err(err)?;
        }
        Ok(Self { exp })
    }

    /// Experiment name.
    #[getter]
    fn name(&self) -> String {
        self.exp.name.clone()
    }

    /// Channel names, in column order.
    #[getter]
    fn channel_names(&self) -> Vec<String> {
        self.exp
            .channel_names()
            .into_iter()
            .map(String::from)
            .collect()
    }

    /// Time, s.
    #[getter]
    fn t<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.exp.t().to_vec().into_pyarray(py)
    }

    /// A channel's values (NaN = missing).
    fn channel<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyArray1<f64>>> {
        match self.exp.channel(name) {
            Some(v) => Ok(v.to_vec().into_pyarray(py)),
            None => Err(DataError::new_err(format!(
                "{}: no channel `{name}`",
                self.exp.name
            ))),
        }
    }

    fn __len__(&self) -> usize {
        self.exp.len()
    }
}

fn ident_err_text(e: auv_ident::Error) -> String {
    e.to_string()
}

/// The free-run simulation of one validation experiment: `(name, t, output names, measured,
/// simulated)`, the last two `samples x outputs`.
pub type ValidationRun<'py> = (
    String,
    Bound<'py, PyArray1<f64>>,
    Vec<String>,
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray2<f64>>,
);

/// `(report JSON, start method, held out, validation runs)`.
pub type IdentResult<'py> = (String, String, bool, Vec<ValidationRun<'py>>);

fn start_of(start: Option<Bound<'_, PyAny>>) -> PyResult<Start> {
    let Some(s) = start else {
        return Ok(Start::Auto);
    };
    if let Ok(name) = s.extract::<String>() {
        return match name.as_str() {
            "auto" => Ok(Start::Auto),
            "hugin" => Ok(Start::Hugin),
            "equation_error" => Ok(Start::EquationError),
            other => Err(pyo3::exceptions::PyValueError::new_err(format!(
                "start `{other}`: expected auto, hugin, equation_error or a list of values"
            ))),
        };
    }
    Ok(Start::Given(s.extract::<Vec<f64>>()?))
}

/// The 6-DOF vehicle with the parameters `params` (dotted paths) free, measuring `outputs`
/// (all rigid-body channels when empty); `None` without a vehicle.
fn vehicle_file(
    vehicle: Option<&crate::vehicle::PyVehicle>,
    params: &[String],
    outputs: &[String],
) -> PyResult<Option<auv_ident::models::VehicleFile>> {
    let Some(v) = vehicle else {
        return Ok(None);
    };
    let file = v.six_dof("identifying a vehicle's parameters")?.clone();
    let paths: Vec<&str> = params.iter().map(String::as_str).collect();
    let outs: Vec<&str> = outputs.iter().map(String::as_str).collect();
    auv_ident::models::VehicleFile::new(file, &paths, &outs)
        .map(Some)
        .map_err(|e| crate::vehicle::prefix(&v.origin, ident_err(e)))
}

/// Identifies `model` from `data` (GIL released), validating on `validation` when given,
/// else on the last `1 - train_fraction` of each experiment.
#[pyfunction]
#[pyo3(signature = (data, model, validation=None, u0=None, start=None, train_fraction=0.7,
                    fixed=Vec::new(), max_iterations=None, vehicle=None, params=Vec::new(),
                    outputs=Vec::new()))]
#[allow(clippy::too_many_arguments)]
pub fn identify_model<'py>(
    py: Python<'py>,
    data: Vec<PyRef<'py, PyExperiment>>,
    model: String,
    validation: Option<Vec<PyRef<'py, PyExperiment>>>,
    u0: Option<f64>,
    start: Option<Bound<'py, PyAny>>,
    train_fraction: f64,
    fixed: Vec<String>,
    max_iterations: Option<usize>,
    vehicle: Option<PyRef<'py, crate::vehicle::PyVehicle>>,
    params: Vec<String>,
    outputs: Vec<String>,
) -> PyResult<IdentResult<'py>> {
    let data: Vec<Experiment> = data.iter().map(|e| e.exp.clone()).collect();
    let validation: Option<Vec<Experiment>> =
        validation.map(|v| v.iter().map(|e| e.exp.clone()).collect());
    let mut opts = IdentOptions {
        model,
        vehicle: vehicle_file(vehicle.as_deref(), &params, &outputs)?,
        u0,
        start: start_of(start)?,
        train_fraction,
        ..IdentOptions::default()
    };
    opts.oe.fixed = fixed;
    if let Some(n) = max_iterations {
        opts.oe.max_iterations = n;
    }
    let ident = py
        .detach(|| identify(&data, validation.as_deref(), &opts))
        .map_err(ident_err)?;
    let report = serde_json::to_string(&ident.report)
        .map_err(|e| crate::errors::IdentificationError::new_err(e.to_string()))?;
    let outputs = ident.oe.output_names.clone();
    let mut runs = Vec::new();
    for (exp, sim) in ident
        .validation_data
        .iter()
        .zip(&ident.validation.simulations)
    {
        let n = sim.t.len();
        let ny = sim.ny;
        let mut measured = Vec::with_capacity(n * ny);
        let chans: Vec<Option<&[f64]>> = outputs.iter().map(|o| exp.channel(o)).collect();
        // The simulation samples the experiment's own times.
        for k in 0..n {
            for c in &chans {
                measured.push(c.and_then(|v| v.get(k).copied()).unwrap_or(f64::NAN));
            }
        }
        let to_arr = |v: Vec<f64>| {
            Array2::from_shape_vec((n, ny), v)
                .map_err(|e| crate::errors::IdentificationError::new_err(e.to_string()))
        };
        runs.push((
            exp.name.clone(),
            sim.t.clone().into_pyarray(py),
            outputs.clone(),
            to_arr(measured)?.into_pyarray(py),
            to_arr(sim.y.clone())?.into_pyarray(py),
        ));
    }
    Ok((report, ident.start_method.clone(), ident.held_out, runs))
}

/// The held-out simulations of one validation experiment for a diagnosis: `(name, t, output
/// names, measured, nominal simulation, extended simulation)`.
pub type DiagnosisRun<'py> = (
    String,
    Bound<'py, PyArray1<f64>>,
    Vec<String>,
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray2<f64>>,
);

/// `(report JSON, held out, runs)` of a diagnosis.
pub type DiagnosisResult<'py> = (String, bool, Vec<DiagnosisRun<'py>>);

/// Samples `rows x outputs` of the named channels (NaN where absent), as a numpy array.
fn measured_matrix<'py>(
    py: Python<'py>,
    exp: &Experiment,
    outputs: &[String],
    rows: usize,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let chans: Vec<Option<&[f64]>> = outputs.iter().map(|o| exp.channel(o)).collect();
    let mut v = Vec::with_capacity(rows * outputs.len());
    for k in 0..rows {
        for c in &chans {
            v.push(c.and_then(|x| x.get(k).copied()).unwrap_or(f64::NAN));
        }
    }
    matrix(py, v, rows, outputs.len())
}

fn matrix<'py>(
    py: Python<'py>,
    v: Vec<f64>,
    rows: usize,
    cols: usize,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    Array2::from_shape_vec((rows, cols), v)
        .map(|a| a.into_pyarray(py))
        .map_err(|e| crate::errors::IdentificationError::new_err(e.to_string()))
}

/// Simulated outputs of `sim` for the channels `want` (NaN for a channel the model lacks).
fn sim_matrix<'py>(
    py: Python<'py>,
    sim: &auv_ident::sim::Simulation,
    model_outputs: &[String],
    want: &[String],
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let n = sim.t.len();
    let idx: Vec<Option<usize>> = want
        .iter()
        .map(|w| model_outputs.iter().position(|o| o == w))
        .collect();
    let mut v = Vec::with_capacity(n * want.len());
    for k in 0..n {
        for i in &idx {
            v.push(i.map_or(f64::NAN, |c| sim.y[k * sim.ny + c]));
        }
    }
    matrix(py, v, n, want.len())
}

/// Diagnoses `model` on `data` (GIL released): fits it, names what its held-out simulation
/// gets wrong, extends it with the significant effects. `effects` restricts the candidates.
#[pyfunction]
#[pyo3(signature = (data, model, validation=None, u0=None, train_fraction=0.7,
                    max_findings=None, effects=None, threads=0, vehicle=None,
                    params=Vec::new(), outputs=Vec::new(), command_timing=true))]
#[allow(clippy::too_many_arguments)]
pub fn diagnose_model<'py>(
    py: Python<'py>,
    data: Vec<PyRef<'py, PyExperiment>>,
    model: String,
    validation: Option<Vec<PyRef<'py, PyExperiment>>>,
    u0: Option<f64>,
    train_fraction: f64,
    max_findings: Option<usize>,
    effects: Option<Vec<String>>,
    threads: usize,
    vehicle: Option<PyRef<'py, crate::vehicle::PyVehicle>>,
    params: Vec<String>,
    outputs: Vec<String>,
    command_timing: bool,
) -> PyResult<DiagnosisResult<'py>> {
    use auv_ident::diagnose::{DiagnoseOptions, diagnose, effect_by_name};
    use auv_ident::model::OeModel;

    let data: Vec<Experiment> = data.iter().map(|e| e.exp.clone()).collect();
    let validation: Option<Vec<Experiment>> =
        validation.map(|v| v.iter().map(|e| e.exp.clone()).collect());
    let mut opts = DiagnoseOptions {
        model,
        vehicle: vehicle_file(vehicle.as_deref(), &params, &outputs)?,
        u0,
        train_fraction,
        threads,
        command_timing,
        ..DiagnoseOptions::default()
    };
    if let Some(n) = max_findings {
        opts.max_findings = n;
    }
    if let Some(names) = effects {
        let mut list = Vec::new();
        for n in names {
            list.push(effect_by_name(&n).ok_or_else(|| {
                pyo3::exceptions::PyValueError::new_err(format!("unknown effect `{n}`"))
            })?);
        }
        opts.effects = list;
    }
    let diag = py
        .detach(|| diagnose(&data, validation.as_deref(), &opts))
        .map_err(ident_err)?;
    let report = serde_json::to_string(&diag.report)
        .map_err(|e| crate::errors::IdentificationError::new_err(e.to_string()))?;
    let nominal_outputs = diag.nominal.chain.model().outputs();
    let extended_outputs = diag.extended.chain.model().outputs();
    let mut runs = Vec::new();
    for (i, exp) in diag.validation_data.iter().enumerate() {
        let (Some(sn), Some(se)) = (
            diag.nominal.held.sims.get(i),
            diag.extended.held.sims.get(i),
        ) else {
            continue;
        };
        let n = sn.t.len();
        runs.push((
            exp.name.clone(),
            sn.t.clone().into_pyarray(py),
            nominal_outputs.clone(),
            measured_matrix(py, exp, &nominal_outputs, n)?,
            sim_matrix(py, sn, &nominal_outputs, &nominal_outputs)?,
            sim_matrix(py, se, &extended_outputs, &nominal_outputs)?,
        ));
    }
    Ok((report, diag.held_out, runs))
}
