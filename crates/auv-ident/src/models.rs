//! The decoupled models of auv-core as identification models, and the models addressed by
//! name (`steering`, `diving`, `speed`, `dof:<axis>`, `lateral`, `longitudinal`) or given as
//! a 6-DOF vehicle file with the subset of its parameters to identify ([`VehicleFile`]).
//!
//! The equations are auv-core's ([`auv_core::models`]): [`CoreModel`] only adapts their
//! [`Parametric::f_with_params`] to the slice interface of [`Equations`]; nothing is
//! re-derived here.

use crate::data::Experiment;
use crate::error::{Error, Result};
use crate::model::{Equations, OeModel, ParamSpec};
use crate::vehicle_model::VehicleModel;
use auv_core::Real;
use auv_core::models::{
    Axis, Diving, Dof, DofPose, FinLateral, FinLongitudinal, Parametric, Speed, Steering,
    SubsystemFile,
};
use auv_core::vehicle::VehicleParams;
use nalgebra::SVector;

/// A 6-DOF vehicle file as a model (FORMATS.md: "a vehicle file, optionally with the subset
/// of its parameters to identify"): the parsed file, so a fit can be written back into it,
/// and the [`VehicleModel`] with the chosen parameters free (dotted paths of the file).
#[derive(Debug, Clone)]
pub struct VehicleFile {
    /// The vehicle file as read (the caller reads it: library crates do no I/O).
    pub file: VehicleParams,
    /// The model; its parameters are the chosen paths.
    pub model: VehicleModel,
}

impl VehicleFile {
    /// The vehicle of `file` with the parameters at `paths` free (`damping.linear.N_r`,
    /// `current.speed_mps`, ...; see [`crate::vehicle_model`]), measuring the channels of
    /// `outputs` (all rigid-body velocities, angles and depth when empty). An unknown path
    /// is an error naming it.
    pub fn new(file: VehicleParams, paths: &[&str], outputs: &[&str]) -> Result<Self> {
        let mut model = VehicleModel::from_params(&file, paths)?;
        if !outputs.is_empty() {
            model = model.with_outputs(outputs)?;
        }
        Ok(Self { file, model })
    }

    /// The same vehicle with the parameters `extra` (path, reported name, start, bounds)
    /// free as well, after the current ones.
    pub fn with_extra(&self, extra: &[(String, ParamSpec)]) -> Result<Self> {
        Ok(Self {
            file: self.file.clone(),
            model: self.model.with_extra(extra)?,
        })
    }

    /// The vehicle file with the parameters `theta` (model order) written in: the `-o`
    /// output of `auv ident`; and the parameters it could not hold, with their values: a
    /// current (`current.*` is not part of a vehicle file) and a coefficient the file
    /// derives from another key (REMUS 100's `damping.linear.N_r` from its yaw time
    /// constant). Those are in the report.
    pub fn fitted_file(&self, theta: &[f64]) -> (VehicleParams, Vec<(String, f64)>) {
        let mut f = self.file.clone();
        let mut left_out = Vec::new();
        for ((path, spec), v) in self
            .model
            .paths()
            .iter()
            .zip(self.model.params())
            .zip(theta)
        {
            if path.starts_with("current.") || f.set_param(path, *v).is_err() {
                left_out.push((spec.name.clone(), *v));
            }
        }
        (f, left_out)
    }
}

impl PartialEq for VehicleFile {
    fn eq(&self, other: &Self) -> bool {
        self.file == other.file && self.model.params() == other.model.params()
    }
}

/// An auv-core [`Parametric`] model with names: states, inputs, and which states are the
/// measured outputs (`y = x[output_states]`).
#[derive(Debug, Clone, PartialEq)]
pub struct CoreModel<M, const NX: usize, const NU: usize> {
    /// The core model; its current parameters are the start values.
    pub model: M,
    name: String,
    states: Vec<String>,
    inputs: Vec<String>,
    output_states: Vec<usize>,
    bounds: Vec<(f64, f64)>,
}

impl<M: Parametric<NX, NU>, const NX: usize, const NU: usize> CoreModel<M, NX, NU> {
    /// Wraps `model` with its state and input names; every state is an output and every
    /// parameter is unbounded.
    pub fn new(model: M, name: impl Into<String>, states: &[&str], inputs: &[&str]) -> Self {
        assert_eq!(states.len(), NX, "one name per state");
        assert_eq!(inputs.len(), NU, "one name per input");
        let np = model.n_params();
        Self {
            model,
            name: name.into(),
            states: states.iter().map(|s| s.to_string()).collect(),
            inputs: inputs.iter().map(|s| s.to_string()).collect(),
            output_states: (0..NX).collect(),
            bounds: vec![(f64::NEG_INFINITY, f64::INFINITY); np],
        }
    }

    /// Only these states are outputs (by index, in output order).
    pub fn with_outputs(mut self, output_states: &[usize]) -> Self {
        self.output_states = output_states.to_vec();
        self
    }

    /// Bounds parameter `name` to `[lower, upper]`.
    pub fn with_bounds(mut self, name: &str, lower: f64, upper: f64) -> Result<Self> {
        let j = self
            .model
            .param_names()
            .iter()
            .position(|n| *n == name)
            .ok_or_else(|| Error::UnknownParameter {
                model: self.name.clone(),
                name: name.to_string(),
            })?;
        self.bounds[j] = (lower, upper);
        Ok(self)
    }

    /// The core model with parameters `theta` (e.g. the fitted ones).
    pub fn with_params(&self, theta: &[f64]) -> Result<M>
    where
        M: Clone,
    {
        let mut m = self.model.clone();
        m.set_params(theta)?;
        Ok(m)
    }
}

impl<T: Real, M: Parametric<NX, NU>, const NX: usize, const NU: usize> Equations<T>
    for CoreModel<M, NX, NU>
{
    #[inline]
    fn rhs(&self, _t: f64, x: &[T], u: &[T], p: &[T], dx: &mut [T]) {
        let xs = SVector::<T, NX>::from_column_slice(x);
        let us = SVector::<T, NU>::from_column_slice(u);
        let f = self.model.f_with_params(&xs, &us, p);
        dx.copy_from_slice(f.as_slice());
    }
    #[inline]
    fn output(&self, x: &[T], _u: &[T], _p: &[T], y: &mut [T]) {
        for (yk, &i) in y.iter_mut().zip(&self.output_states) {
            *yk = x[i];
        }
    }
}

impl<M, const NX: usize, const NU: usize> OeModel for CoreModel<M, NX, NU>
where
    M: Parametric<NX, NU> + Send + Sync,
{
    fn name(&self) -> String {
        self.name.clone()
    }
    fn states(&self) -> Vec<String> {
        self.states.clone()
    }
    fn inputs(&self) -> Vec<String> {
        self.inputs.clone()
    }
    fn outputs(&self) -> Vec<String> {
        self.output_states
            .iter()
            .map(|&i| self.states[i].clone())
            .collect()
    }
    fn params(&self) -> Vec<ParamSpec> {
        let mut v = vec![0.0; self.model.n_params()];
        self.model.params_into(&mut v);
        self.model
            .param_names()
            .iter()
            .zip(v)
            .zip(&self.bounds)
            .map(|((n, v), &(lo, hi))| ParamSpec::bounded(*n, v, lo, hi))
            .collect()
    }
    /// The outputs are states, so the model is affine when the core model's RHS is.
    fn is_affine(&self) -> bool {
        self.model.is_affine()
    }
}

/// A model addressed by name, holding its core model type (so a fit can be written back as
/// a vehicle subsystem file).
#[derive(Debug, Clone, PartialEq)]
pub enum NamedModel {
    /// `steering`: states `v r psi`, input `delta_r`.
    Steering(CoreModel<Steering, 3, 1>),
    /// `diving`: states `w q theta z`, input `delta_s`.
    Diving(CoreModel<Diving, 4, 1>),
    /// `speed`: state `u`, input `n`.
    Speed(CoreModel<Speed, 1, 1>),
    /// `dof:<axis>`: one velocity, input `tau`.
    Dof(CoreModel<Dof, 1, 1>),
    /// `dof:<axis>` when the data has the axis's pose (`psi` for yaw, `z` for heave, ...):
    /// the velocity and its pose as states, input `tau`.
    DofPose(CoreModel<DofPose, 2, 1>),
    /// `lateral`: Gavia yaw with four fins, states `r psi`, inputs `fin1..fin4`.
    Lateral(CoreModel<FinLateral, 2, 4>),
    /// `longitudinal`: Gavia pitch with four fins, states `q theta z`, inputs `fin1..fin4`.
    Longitudinal(CoreModel<FinLongitudinal, 3, 4>),
    /// A 6-DOF vehicle file with chosen parameters (model name `vehicle`).
    Vehicle(Box<VehicleFile>),
}

macro_rules! each {
    ($s:expr, $m:ident => $e:expr) => {
        match $s {
            NamedModel::Steering($m) => $e,
            NamedModel::Diving($m) => $e,
            NamedModel::Speed($m) => $e,
            NamedModel::Dof($m) => $e,
            NamedModel::DofPose($m) => $e,
            NamedModel::Lateral($m) => $e,
            NamedModel::Longitudinal($m) => $e,
            NamedModel::Vehicle(v) => {
                let $m = &v.model;
                $e
            }
        }
    };
}

/// Names accepted by [`NamedModel::by_name`] (besides `dof:<axis>`).
pub const MODEL_NAMES: [&str; 6] = [
    "steering",
    "diving",
    "speed",
    "dof:<axis>",
    "lateral",
    "longitudinal",
];

impl NamedModel {
    /// The model of that name with neutral start values (stable, small gains; a fit should
    /// start from a HUGIN or equation-error estimate instead). `u0` (m/s) is the cruise speed
    /// for `diving`/`longitudinal`; when `None` it is the mean `u` of `data`, else an error
    /// naming the missing column.
    ///
    /// The outputs are the model's states that `data` measures (a column with a valid
    /// sample in some experiment): a rate when it is logged, else the angle it integrates
    /// to, both when both are (all states when the data measures none of them, so that
    /// [`NamedModel::check_columns`] names what is missing). `dof:<axis>` takes its pose as
    /// a second state ([`DofPose`]) when the data has it (`psi` for yaw, `z` for heave:
    /// [`Axis::pose_name`]), so a heading-only log fits `dof:yaw`.
    pub fn by_name(name: &str, data: &[Experiment], u0: Option<f64>) -> Result<NamedModel> {
        Ok(Self::neutral(name, data, u0)?.measuring(data))
    }

    /// The model of that name with all its states as outputs.
    fn neutral(name: &str, data: &[Experiment], u0: Option<f64>) -> Result<NamedModel> {
        let cruise = || -> Result<f64> {
            if let Some(u) = u0 {
                return Ok(u);
            }
            let (s, n) = data.iter().fold((0.0, 0usize), |(s, n), e| {
                let k = e.valid_count("u");
                (s + e.mean("u").unwrap_or(0.0) * k as f64, n + k)
            });
            if n == 0 {
                return Err(Error::MissingColumn {
                    model: name.to_string(),
                    column: "u".to_string(),
                });
            }
            Ok(s / n as f64)
        };
        Ok(match name {
            "steering" => {
                let m = Steering {
                    u0: u0.or_else(|| cruise().ok()),
                    a11: -1.0,
                    a12: 0.0,
                    a21: 0.0,
                    a22: -1.0,
                    b1: 0.0,
                    b2: 0.0,
                };
                NamedModel::Steering(CoreModel::new(
                    m,
                    "steering",
                    &Steering::STATE_NAMES,
                    &Steering::INPUT_NAMES,
                ))
            }
            "diving" => {
                let m = Diving {
                    u0: cruise()?,
                    c11: -1.0,
                    c12: 0.0,
                    c13: 0.0,
                    c21: 0.0,
                    c22: -1.0,
                    c23: -0.1,
                    d1: 0.0,
                    d2: 0.0,
                };
                NamedModel::Diving(CoreModel::new(
                    m,
                    "diving",
                    &Diving::STATE_NAMES,
                    &Diving::INPUT_NAMES,
                ))
            }
            "speed" => {
                let m = Speed {
                    X_u: -0.1,
                    X_uu: -0.1,
                    T_nn: 0.01,
                };
                NamedModel::Speed(CoreModel::new(
                    m,
                    "speed",
                    &Speed::STATE_NAMES,
                    &Speed::INPUT_NAMES,
                ))
            }
            "lateral" => {
                let m = FinLateral {
                    a1: -1.0,
                    b1: 0.0,
                    b2: 0.0,
                    b3: 0.0,
                    b4: 0.0,
                };
                NamedModel::Lateral(CoreModel::new(
                    m,
                    "lateral",
                    &FinLateral::STATE_NAMES,
                    &FinLateral::INPUT_NAMES,
                ))
            }
            "longitudinal" => {
                let m = FinLongitudinal {
                    u0: cruise()?,
                    c1: -1.0,
                    c2: -0.1,
                    d1: 0.0,
                    d2: 0.0,
                    d3: 0.0,
                    d4: 0.0,
                };
                NamedModel::Longitudinal(CoreModel::new(
                    m,
                    "longitudinal",
                    &FinLongitudinal::STATE_NAMES,
                    &FinLongitudinal::INPUT_NAMES,
                ))
            }
            _ => {
                let axis = name
                    .strip_prefix("dof:")
                    .and_then(Axis::from_name)
                    .ok_or_else(|| Error::UnknownModel {
                        name: name.to_string(),
                    })?;
                let m = Dof {
                    axis,
                    m: 1.0,
                    d1: 1.0,
                    d2: 0.0,
                    g: 0.0,
                };
                NamedModel::Dof(
                    CoreModel::new(
                        m,
                        format!("dof:{}", axis.name()),
                        &[axis.velocity_name()],
                        &["tau"],
                    )
                    .with_bounds("m", 1e-9, f64::INFINITY)?,
                )
            }
        })
    }

    /// [`NamedModel::by_name`], or the vehicle file model when `vehicle` is given (the name
    /// is then only its label). A vehicle with the default outputs
    /// ([`crate::vehicle_model::DEFAULT_OUTPUTS`]) measures those of them that `data` has, so
    /// that, as for the models by name, a heading without a yaw rate is the yaw output.
    pub fn resolve(
        name: &str,
        vehicle: Option<&VehicleFile>,
        data: &[Experiment],
        u0: Option<f64>,
    ) -> Result<NamedModel> {
        match vehicle {
            Some(v) => {
                let mut v = v.clone();
                let defaults = crate::vehicle_model::DEFAULT_OUTPUTS;
                if v.model.outputs() == defaults {
                    let present: Vec<&str> = defaults
                        .into_iter()
                        .filter(|c| data.iter().any(|e| e.valid_count(c) > 0))
                        .collect();
                    if !present.is_empty() && present.len() < defaults.len() {
                        v.model = v.model.with_outputs(&present)?;
                    }
                }
                Ok(NamedModel::Vehicle(Box::new(v)))
            }
            None => NamedModel::by_name(name, data, u0),
        }
    }

    /// The data columns this model needs in every experiment (others of its outputs are
    /// optional), besides one of [`NamedModel::any_of_columns`].
    pub fn required_columns(&self) -> Vec<String> {
        let v: Vec<&str> = match self {
            NamedModel::Steering(_) => vec!["v", "delta_r"],
            NamedModel::Diving(_) => vec!["theta", "delta_s"],
            NamedModel::Speed(_) => vec!["u", "n"],
            NamedModel::Dof(_) | NamedModel::DofPose(_) => vec!["tau"],
            NamedModel::Lateral(_) => vec!["fin1", "fin2", "fin3", "fin4"],
            NamedModel::Longitudinal(_) => vec!["theta", "fin1", "fin2", "fin3", "fin4"],
            // Every command; the outputs are each optional (at least one is needed).
            NamedModel::Vehicle(v) => return v.model.inputs(),
        };
        v.into_iter().map(String::from).collect()
    }

    /// Columns of which every experiment needs at least one (empty: none): a rate or the
    /// angle it integrates to (`r` or `psi` for `steering`, `lateral` and `dof:yaw`; `w` or
    /// `z` for `dof:heave`).
    pub fn any_of_columns(&self) -> Vec<String> {
        let v: Vec<&str> = match self {
            NamedModel::Steering(_) | NamedModel::Lateral(_) => vec!["r", "psi"],
            NamedModel::Dof(m) => {
                let a = m.model.axis;
                [Some(a.velocity_name()), a.pose_name()]
                    .into_iter()
                    .flatten()
                    .collect()
            }
            NamedModel::DofPose(m) => m.model.state_names().to_vec(),
            _ => Vec::new(),
        };
        v.into_iter().map(String::from).collect()
    }

    /// Checks that every experiment has the required columns and one of
    /// [`NamedModel::any_of_columns`], naming the first missing one (`r or psi` for a
    /// choice).
    pub fn check_columns(&self, data: &[Experiment]) -> Result<()> {
        let name = self.as_model().name();
        let any = self.any_of_columns();
        for e in data {
            for c in self.required_columns() {
                e.require(&name, &c)?;
            }
            if !any.is_empty() && !any.iter().any(|c| e.channel(c).is_some()) {
                return Err(Error::MissingColumn {
                    model: name,
                    column: any.join(" or "),
                });
            }
        }
        Ok(())
    }

    /// The model with the states that `data` measures as its outputs (see
    /// [`NamedModel::by_name`]); `dof:<axis>` with its pose as a state when `data` has it.
    fn measuring(self, data: &[Experiment]) -> NamedModel {
        fn pick(states: &[String], data: &[Experiment]) -> Vec<usize> {
            let v: Vec<usize> = (0..states.len())
                .filter(|&i| data.iter().any(|e| e.valid_count(&states[i]) > 0))
                .collect();
            if v.is_empty() {
                (0..states.len()).collect()
            } else {
                v
            }
        }
        macro_rules! adapt {
            ($m:expr) => {{
                let o = pick(&$m.states, data);
                $m.with_outputs(&o)
            }};
        }
        match self {
            NamedModel::Dof(m) => {
                let pose = m.model.axis.pose_name();
                let logged = pose.is_some_and(|p| data.iter().any(|e| e.valid_count(p) > 0));
                match DofPose::new(m.model) {
                    Some(pm) if logged => {
                        let states = pm.state_names();
                        let mut c = CoreModel::new(pm, m.name.clone(), &states, &["tau"]);
                        c.bounds = m.bounds.clone();
                        NamedModel::DofPose(adapt!(c))
                    }
                    _ => NamedModel::Dof(m),
                }
            }
            NamedModel::Steering(m) => NamedModel::Steering(adapt!(m)),
            NamedModel::Diving(m) => NamedModel::Diving(adapt!(m)),
            NamedModel::Lateral(m) => NamedModel::Lateral(adapt!(m)),
            NamedModel::Longitudinal(m) => NamedModel::Longitudinal(adapt!(m)),
            other => other,
        }
    }

    /// The axis of a `dof:<axis>` model (with or without its pose state).
    pub fn dof_axis(&self) -> Option<Axis> {
        match self {
            NamedModel::Dof(m) => Some(m.model.axis),
            NamedModel::DofPose(m) => Some(m.model.axis),
            _ => None,
        }
    }

    /// The model as an [`OeModel`] trait object.
    pub fn as_model(&self) -> &dyn OeModel {
        each!(self, m => m)
    }

    /// Sets the start values (in parameter order).
    pub fn set_start(&mut self, theta: &[f64]) -> Result<()> {
        match self {
            NamedModel::Vehicle(v) => v.model.set_start(theta),
            NamedModel::Steering(m) => Ok(m.model.set_params(theta)?),
            NamedModel::Diving(m) => Ok(m.model.set_params(theta)?),
            NamedModel::Speed(m) => Ok(m.model.set_params(theta)?),
            NamedModel::Dof(m) => Ok(m.model.set_params(theta)?),
            NamedModel::DofPose(m) => Ok(m.model.set_params(theta)?),
            NamedModel::Lateral(m) => Ok(m.model.set_params(theta)?),
            NamedModel::Longitudinal(m) => Ok(m.model.set_params(theta)?),
        }
    }

    /// A vehicle subsystem file holding this model with parameters `theta` (the `-o` output of
    /// `auv ident`).
    pub fn to_subsystem_file(&self, vehicle_name: &str, theta: &[f64]) -> Result<SubsystemFile> {
        let mut f = SubsystemFile {
            name: vehicle_name.to_string(),
            description: String::new(),
            source: "auv ident".to_string(),
            steering: None,
            diving: None,
            speed: None,
            dof: Vec::new(),
            lateral: None,
            longitudinal: None,
        };
        match self {
            NamedModel::Steering(m) => f.steering = Some(m.with_params(theta)?),
            NamedModel::Diving(m) => f.diving = Some(m.with_params(theta)?),
            NamedModel::Speed(m) => f.speed = Some(m.with_params(theta)?),
            NamedModel::Dof(m) => f.dof.push(m.with_params(theta)?),
            NamedModel::DofPose(m) => f.dof.push(m.with_params(theta)?.dof()),
            NamedModel::Lateral(m) => f.lateral = Some(m.with_params(theta)?),
            NamedModel::Longitudinal(m) => f.longitudinal = Some(m.with_params(theta)?),
            NamedModel::Vehicle(_) => {
                return Err(Error::UnknownModel {
                    name: "vehicle (a 6-DOF fit is written back with VehicleFile::fitted_file)"
                        .to_string(),
                });
            }
        }
        Ok(f)
    }
}

impl<T: Real> Equations<T> for NamedModel {
    fn rhs(&self, t: f64, x: &[T], u: &[T], p: &[T], dx: &mut [T]) {
        each!(self, m => m.rhs(t, x, u, p, dx))
    }
    fn output(&self, x: &[T], u: &[T], p: &[T], y: &mut [T]) {
        each!(self, m => m.output(x, u, p, y))
    }
}

impl OeModel for NamedModel {
    fn name(&self) -> String {
        each!(self, m => m.name())
    }
    fn states(&self) -> Vec<String> {
        each!(self, m => m.states())
    }
    fn inputs(&self) -> Vec<String> {
        each!(self, m => m.inputs())
    }
    fn outputs(&self) -> Vec<String> {
        each!(self, m => m.outputs())
    }
    fn params(&self) -> Vec<ParamSpec> {
        each!(self, m => m.params())
    }
    fn initial_state(&self, first: &dyn Fn(&str) -> Option<f64>, p: &[f64], x0: &mut [f64]) {
        each!(self, m => m.initial_state(first, p, x0))
    }
    fn angle_outputs(&self) -> Vec<String> {
        each!(self, m => m.angle_outputs())
    }
    fn is_affine(&self) -> bool {
        each!(self, m => m.is_affine())
    }
    fn max_step(&self, p: &[f64]) -> f64 {
        each!(self, m => m.max_step(p))
    }
}
