//! Trim and linearisation of a 6-DOF vehicle, and the linear form of the decoupled steering
//! and diving models, as numpy matrices and mode tuples.

use auv_core::linearize::{Mode, jacobians};
use auv_core::scenario::build::STATE_NAMES;
use auv_core::trim::trim_straight;
use auv_core::vehicle::{Vehicle, idx};
use nalgebra::{Complex, DMatrix};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray2};
use pyo3::prelude::*;

use crate::errors::{LinearizationError, VehicleError, core_err};
use crate::vehicle::PyVehicle;

/// One mode: `(re, im, natural frequency rad/s, damping ratio or None, time constant s)`.
pub type ModeTuple = (f64, f64, f64, Option<f64>, f64);

/// `(states, inputs, A, B, modes, trim state, trim input, residual, iterations)`.
pub type Linearization<'py> = (
    Vec<String>,
    Vec<String>,
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray2<f64>>,
    Vec<ModeTuple>,
    Vec<f64>,
    Vec<f64>,
    f64,
    usize,
);

fn to_numpy<'py>(py: Python<'py>, m: &DMatrix<f64>) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let (r, c) = m.shape();
    let mut v = Vec::with_capacity(r * c);
    for i in 0..r {
        v.extend(m.row(i).iter().copied());
    }
    Array2::from_shape_vec((r, c), v)
        .map(|a| a.into_pyarray(py))
        .map_err(|e| LinearizationError::new_err(e.to_string()))
}

/// The modes of `a`, slowest first (as `auv linearize` lists them).
fn modes_of(a: &DMatrix<f64>) -> PyResult<Vec<ModeTuple>> {
    let lambdas: Vec<Complex<f64>> = auv_ident::linalg::eigenvalues(a)
        .map_err(|e| LinearizationError::new_err(e.to_string()))?
        .iter()
        .copied()
        .collect();
    let scale = a.iter().fold(1.0_f64, |m, v| m.max(v.abs()));
    let mut modes: Vec<Mode> = lambdas
        .iter()
        .map(|l| Mode::from_eigenvalue(*l, 1e-9 * scale))
        .collect();
    modes.sort_by(|p, q| {
        p.natural_frequency_rad_s
            .total_cmp(&q.natural_frequency_rad_s)
            .then(p.eigenvalue.im.total_cmp(&q.eigenvalue.im))
    });
    Ok(modes
        .iter()
        .map(|m| {
            (
                m.eigenvalue.re,
                m.eigenvalue.im,
                m.natural_frequency_rad_s,
                m.damping_ratio,
                m.time_constant_secs,
            )
        })
        .collect())
}

/// Trims a 6-DOF vehicle in steady straight level motion at `speed_mps` and linearises it
/// there (GIL released); for a subsystem file, the linear `steering` or `diving` model named
/// by `model`.
#[pyfunction]
#[pyo3(signature = (vehicle, speed_mps=None, model=None))]
pub fn linearize_vehicle<'py>(
    py: Python<'py>,
    vehicle: PyRef<'py, PyVehicle>,
    speed_mps: Option<f64>,
    model: Option<String>,
) -> PyResult<Linearization<'py>> {
    use crate::vehicle::VehicleKind;
    match &vehicle.kind {
        VehicleKind::SixDof(params) => {
            let speed = speed_mps.ok_or_else(|| {
                LinearizationError::new_err(
                    "a 6-DOF vehicle is linearised at a trim speed: give speed",
                )
            })?;
            let params = params.clone();
            let (names, a, b, trim) = py
                .detach(move || -> Result<_, auv_core::Error> {
                    let v = Vehicle::new(&params)?;
                    let trim = trim_straight(&v, speed)?;
                    let (a, b) = jacobians(&v, &trim.x, &trim.u);
                    let n_act = v.actuators().len();
                    let n = idx::ACT + n_act;
                    let am = DMatrix::from_fn(n, n, |i, j| a[(i, j)]);
                    let bm = DMatrix::from_fn(n, n_act, |i, j| b[(i, j)]);
                    Ok((v.input_names().to_vec(), am, bm, trim))
                })
                .map_err(core_err)?;
            let mut states: Vec<String> = STATE_NAMES.iter().map(|s| s.to_string()).collect();
            states.extend(names.iter().map(|n| format!("{n}_actual")));
            let n = states.len();
            Ok((
                states,
                names.clone(),
                to_numpy(py, &a)?,
                to_numpy(py, &b)?,
                modes_of(&a)?,
                trim.x.iter().take(n).copied().collect(),
                trim.u.iter().take(names.len()).copied().collect(),
                trim.report.residual,
                trim.report.iterations,
            ))
        }
        VehicleKind::Subsystems(file) => {
            let which = model.unwrap_or_else(|| "steering".to_string());
            let (states, inputs, a, b): (&[&str], &[&str], DMatrix<f64>, DMatrix<f64>) =
                match which.as_str() {
                    "steering" => {
                        let m = file
                            .steering
                            .as_ref()
                            .ok_or_else(|| missing(&vehicle, &which))?;
                        let (a, b) = jacobians(m, &nalgebra::zero(), &nalgebra::zero());
                        (&["v", "r", "psi"], &["delta_r"], dm(&a), dm(&b))
                    }
                    "diving" => {
                        let m = file
                            .diving
                            .as_ref()
                            .ok_or_else(|| missing(&vehicle, &which))?;
                        let (a, b) = jacobians(m, &nalgebra::zero(), &nalgebra::zero());
                        (&["w", "q", "theta", "z"], &["delta_s"], dm(&a), dm(&b))
                    }
                    other => {
                        return Err(VehicleError::new_err(format!(
                            "{}: linearize supports the steering and diving models, not `{other}`",
                            vehicle.origin
                        )));
                    }
                };
            let nx = states.len();
            Ok((
                states.iter().map(|s| s.to_string()).collect(),
                inputs.iter().map(|s| s.to_string()).collect(),
                to_numpy(py, &a)?,
                to_numpy(py, &b)?,
                modes_of(&a)?,
                vec![0.0; nx],
                vec![0.0; inputs.len()],
                0.0,
                0,
            ))
        }
    }
}

fn dm<const R: usize, const C: usize>(m: &nalgebra::SMatrix<f64, R, C>) -> DMatrix<f64> {
    DMatrix::from_fn(R, C, |i, j| m[(i, j)])
}

fn missing(v: &PyVehicle, model: &str) -> PyErr {
    VehicleError::new_err(format!("{}: the file has no [{model}] model", v.origin))
}
