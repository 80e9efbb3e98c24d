//! The full 6-DOF vehicle of auv-core as an identification model, with a chosen subset of
//! its parameters free ([`VehicleModel`]).
//!
//! The equations are auv-core's: [`ParamVehicle::f_with`] evaluates [`auv_core::vehicle::Vehicle`]'s
//! right-hand side with the chosen parameters as [`Real`] values, so output error gets exact
//! sensitivities. Parameters are addressed by the dotted paths of the vehicle file
//! (`damping.linear.N_r`, `damping.quadratic.Y_vv`, `fins.delta_r.CL_delta`, ...) and of the
//! current (`current.speed_mps`, `current.direction_rad`, `current.down_mps`); see
//! [`VehicleParam::parse`].

use crate::error::{Error, Result};
use crate::model::{Equations, OeModel, ParamSpec, STABLE_STEPS};
use auv_core::Real;
use auv_core::vehicle::param::{ParamVehicle, VehicleParam};
use auv_core::vehicle::{Vehicle, VehicleParams, idx};

// The actuator states follow the 12 rigid-body states in auv-core's layout.
const _: () = assert!(idx::ACT == 12);
use nalgebra::SVector;

/// Rigid-body state names in state order (`x y z` m, `phi theta psi` rad, `u v w` m/s,
/// `p q r` rad/s).
pub const RIGID_BODY_STATES: [&str; 12] = [
    "x", "y", "z", "phi", "theta", "psi", "u", "v", "w", "p", "q", "r",
];

/// The default measured channels.
pub const DEFAULT_OUTPUTS: [&str; 10] = ["u", "v", "w", "p", "q", "r", "phi", "theta", "psi", "z"];

/// A 6-DOF vehicle with free parameters. States: the 12 rigid-body states, then one state
/// per actuator named `act:<input>` (rev/s or rad); inputs: the vehicle's input names;
/// outputs: rigid-body states by name ([`DEFAULT_OUTPUTS`] unless
/// [`VehicleModel::with_outputs`]).
#[derive(Debug, Clone)]
pub struct VehicleModel {
    vehicle: ParamVehicle,
    paths: Vec<String>,
    params: Vec<VehicleParam>,
    start: Vec<f64>,
    /// Parameter names in reports: the path, or the name an effect gives it (`V_c`).
    names: Vec<String>,
    /// Bounds of each parameter.
    bounds: Vec<(f64, f64)>,
    inputs: Vec<String>,
    outputs: Vec<usize>,
}

impl VehicleModel {
    /// The model of `vehicle` with the parameters at `paths` free, starting from the
    /// vehicle's values (its current for `current.*`). An unknown path, or one naming an
    /// element the vehicle lacks, is an error.
    pub fn new(vehicle: Vehicle, paths: &[&str]) -> Result<Self> {
        let mut params = Vec::with_capacity(paths.len());
        for p in paths {
            let q = VehicleParam::parse(p, &vehicle)?;
            if params.contains(&q) {
                return Err(Error::UnknownParameter {
                    model: "vehicle".to_string(),
                    name: format!("{p} (listed twice)"),
                });
            }
            params.push(q);
        }
        let inputs = vehicle.input_names().to_vec();
        let pv = ParamVehicle::new(vehicle);
        let start = params
            .iter()
            .map(|p| pv.nominal(*p).unwrap_or(0.0))
            .collect();
        let outputs = DEFAULT_OUTPUTS
            .iter()
            .map(|n| RIGID_BODY_STATES.iter().position(|s| s == n).unwrap_or(0))
            .collect();
        let bounds = params.iter().map(|p| default_bounds(*p)).collect();
        Ok(Self {
            vehicle: pv,
            paths: paths.iter().map(|s| s.to_string()).collect(),
            names: paths.iter().map(|s| s.to_string()).collect(),
            bounds,
            params,
            start,
            inputs,
            outputs,
        })
    }

    /// The model with more parameters free, appended after the current ones: each a dotted
    /// path with the name, start and bounds it is reported with (a vehicle-level effect of
    /// the diagnosis names `current.speed_mps` `V_c`). An unknown or repeated path is an error.
    pub fn with_extra(&self, extra: &[(String, ParamSpec)]) -> Result<Self> {
        let mut m = self.clone();
        for (path, spec) in extra {
            let q = VehicleParam::parse(path, m.vehicle.vehicle())?;
            if m.params.contains(&q) || m.names.contains(&spec.name) {
                return Err(Error::UnknownParameter {
                    model: "vehicle".to_string(),
                    name: format!("{path} (listed twice)"),
                });
            }
            m.params.push(q);
            m.paths.push(path.clone());
            m.names.push(spec.name.clone());
            m.start.push(spec.value);
            m.bounds.push((spec.lower, spec.upper));
        }
        Ok(m)
    }

    /// The dotted path of each parameter, in parameter order.
    pub fn paths(&self) -> &[String] {
        &self.paths
    }

    /// [`VehicleModel::new`] for the vehicle built from a vehicle file.
    pub fn from_params(file: &VehicleParams, paths: &[&str]) -> Result<Self> {
        Self::new(Vehicle::new(file)?, paths)
    }

    /// Measures the rigid-body states `names` (in this order).
    pub fn with_outputs(mut self, names: &[&str]) -> Result<Self> {
        self.outputs = names
            .iter()
            .map(|n| {
                RIGID_BODY_STATES
                    .iter()
                    .position(|s| s == n)
                    .ok_or_else(|| Error::UnknownParameter {
                        model: "vehicle".to_string(),
                        name: format!("output {n}"),
                    })
            })
            .collect::<Result<_>>()?;
        Ok(self)
    }

    /// Sets the start values (model parameter order).
    pub fn set_start(&mut self, theta: &[f64]) -> Result<()> {
        if theta.len() != self.start.len() {
            return Err(Error::DimensionMismatch {
                what: "start parameters",
                expected: self.start.len(),
                got: theta.len(),
            });
        }
        self.start = theta.to_vec();
        Ok(())
    }

    /// The wrapped vehicle with its nominal parameters.
    pub fn vehicle(&self) -> &ParamVehicle {
        &self.vehicle
    }

    /// The selected parameters, in parameter order.
    pub fn selected(&self) -> &[VehicleParam] {
        &self.params
    }

    /// The vehicle with parameters `theta` (model order) written back, for simulation;
    /// `current.*` set the vehicle's current, the others the vehicle file `file` the model
    /// was built from (by path; an error when the path is not in the file, e.g.
    /// `damping.linear.N_r` of a file giving time constants).
    pub fn vehicle_with(&self, file: &VehicleParams, theta: &[f64]) -> Result<Vehicle> {
        let mut f = file.clone();
        let mut current = self.vehicle.vehicle().current();
        let [mut north, mut east, _] = current.ned();
        let mut cartesian = false;
        for ((path, p), v) in self.paths.iter().zip(&self.params).zip(theta) {
            match p {
                VehicleParam::CurrentSpeed => current.speed_mps = *v,
                VehicleParam::CurrentDirection => current.direction_rad = *v,
                VehicleParam::CurrentDown => current.down_mps = *v,
                VehicleParam::CurrentNorth => (north, cartesian) = (*v, true),
                VehicleParam::CurrentEast => (east, cartesian) = (*v, true),
                _ => f.set_param(path, *v)?,
            }
        }
        if cartesian {
            current.speed_mps = north.hypot(east);
            current.direction_rad = east.atan2(north);
        }
        Ok(Vehicle::new(&f)?.with_current(current))
    }
}

/// Physical bounds of a freed vehicle parameter: a current speed and a time constant are
/// positive.
fn default_bounds(p: VehicleParam) -> (f64, f64) {
    match p {
        VehicleParam::CurrentSpeed => (0.0, f64::INFINITY),
        VehicleParam::TimeConstant(_) => (1e-3, f64::INFINITY),
        _ => (f64::NEG_INFINITY, f64::INFINITY),
    }
}

impl<T: Real> Equations<T> for VehicleModel {
    fn rhs(&self, _t: f64, x: &[T], u: &[T], p: &[T], dx: &mut [T]) {
        let na = self.inputs.len();
        // Filled element by element (zeroing the whole vector first, then copying, costs two
        // passes over 20 numbers that are wide on dual numbers).
        let xs = SVector::<T, 20>::from_fn(|i, _| if i < 12 + na { x[i] } else { T::zero() });
        let us = SVector::<T, 8>::from_fn(|i, _| if i < na { u[i] } else { T::zero() });
        let f = self.vehicle.f_with(&xs, &us, &self.params, p);
        dx.copy_from_slice(&f.as_slice()[..12 + na]);
    }
    fn output(&self, x: &[T], _u: &[T], _p: &[T], y: &mut [T]) {
        for (yk, &i) in y.iter_mut().zip(&self.outputs) {
            *yk = x[i];
        }
    }
}

impl OeModel for VehicleModel {
    fn name(&self) -> String {
        "vehicle".to_string()
    }
    /// [`STABLE_STEPS`] times the shortest actuator time constant (a free one at its value in
    /// `p`); direct actuators (a wrench without a lag) have none.
    fn max_step(&self, p: &[f64]) -> f64 {
        let actuators = self.vehicle.vehicle().actuators();
        let shortest = actuators
            .iter()
            .enumerate()
            .map(|(k, a)| {
                self.params
                    .iter()
                    .position(|q| *q == VehicleParam::TimeConstant(k))
                    .map_or(a.time_constant_s(), |j| p[j])
            })
            .filter(|&tc| tc > 0.0)
            .fold(f64::INFINITY, f64::min);
        STABLE_STEPS * shortest
    }
    fn states(&self) -> Vec<String> {
        RIGID_BODY_STATES
            .iter()
            .map(|s| s.to_string())
            .chain(self.inputs.iter().map(|n| format!("act:{n}")))
            .collect()
    }
    fn inputs(&self) -> Vec<String> {
        self.inputs.clone()
    }
    fn outputs(&self) -> Vec<String> {
        self.outputs
            .iter()
            .map(|&i| RIGID_BODY_STATES[i].to_string())
            .collect()
    }
    fn params(&self) -> Vec<ParamSpec> {
        self.names
            .iter()
            .zip(&self.start)
            .zip(&self.bounds)
            .map(|((n, &v), &(lo, hi))| ParamSpec::bounded(n, v, lo, hi))
            .collect()
    }
    /// Rigid-body states from the channels of their names (else zero); each actuator from
    /// its logged state `<input>_actual` when the data has it, else at its first command
    /// (the logged actuator at rest at its command).
    fn initial_state(&self, first: &dyn Fn(&str) -> Option<f64>, _p: &[f64], x0: &mut [f64]) {
        for (i, name) in RIGID_BODY_STATES.iter().enumerate() {
            x0[i] = first(name).unwrap_or(0.0);
        }
        let lim: Vec<f64> = self
            .vehicle
            .vehicle()
            .actuators()
            .iter()
            .map(|a| a.limit())
            .collect();
        for (k, name) in self.inputs.iter().enumerate() {
            // The logged actuator state (`<input>_actual`, as `auv run` writes it) when
            // present, else the actuator at rest at its first command.
            let a = first(&format!("{name}_actual")).or_else(|| first(name));
            x0[12 + k] = a.unwrap_or(0.0).clamp(-lim[k], lim[k]);
        }
    }
}
