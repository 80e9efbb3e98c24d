//! The nominal model of a diagnosis: the model addressed by name, with its outputs reduced
//! to the dynamic channels, and its start values.
//!
//! Pure integrals of the state (`psi`, `x`, `y`, `z`, which no other state depends on) are
//! left out of the outputs: their free-run error is the running integral of the rate error,
//! a random walk that a white-noise weight overstates by orders of magnitude, and it makes
//! the output-error cost so curved that Gauss-Newton crawls. Seed 001 fits `y = [v r]`
//! (eq. 26) for the same reason. The heading stays in the data, where the effects that need
//! it read it as measured (the current's projection, the gyro bias's kinematic check).
//!
//! An integral stays an output when the data does not log its rate (heading-only data,
//! `dof:heave` from depth alone): it is then the only measurement of the dynamics, and its
//! weight `1 / sigma^2` is its own noise level, like every channel's.

use super::wrap::{DynModel, Extension, Inner, MAX_INPUTS, Wrapped};
use crate::data::Experiment;
use crate::equation_error::{EeParams, dof_equation_error, equation_error};
use crate::error::Result;
use crate::hugin::{HuginParams, hugin_start};
use crate::identify::Start;
use crate::model::{Equations, OeModel, ParamSpec};
use crate::models::NamedModel;
use crate::oe::default_start;
use auv_core::Real;

/// States that are pure integrals and are not fitted as outputs.
pub const INTEGRAL_STATES: [&str; 4] = ["psi", "x", "y", "z"];

/// A named model whose outputs are its dynamic channels only.
#[derive(Debug, Clone)]
pub struct DynamicOutputs {
    /// The model addressed by name.
    pub model: NamedModel,
    keep: Vec<usize>,
    outputs: Vec<String>,
    ny_inner: usize,
}

impl DynamicOutputs {
    /// `model` without its integral outputs, except an integral that is the only
    /// measurement of its rate (a heading without a yaw rate, the depth of `dof:heave`
    /// without a heave velocity: [`crate::rates::pose_of_rate`]).
    pub fn new(model: NamedModel) -> Self {
        let all = model.outputs();
        let states = model.states();
        // The pose state of `dof:<axis>` is a pure integral too.
        let dof_pose = model.dof_axis().and_then(|a| a.pose_name());
        let integral = |n: &str| INTEGRAL_STATES.contains(&n) || dof_pose == Some(n);
        let only_measurement = |n: &str| {
            states
                .iter()
                .any(|r| crate::rates::pose_of_rate(&states, r) == Some(n) && !all.contains(r))
        };
        let keep: Vec<usize> = (0..all.len())
            .filter(|&c| !integral(&all[c]) || only_measurement(&all[c]))
            .collect();
        let outputs = keep.iter().map(|&c| all[c].clone()).collect();
        Self {
            ny_inner: all.len(),
            model,
            keep,
            outputs,
        }
    }
}

impl<T: Real> Equations<T> for DynamicOutputs
where
    NamedModel: Equations<T>,
{
    fn rhs(&self, t: f64, x: &[T], u: &[T], p: &[T], dx: &mut [T]) {
        self.model.rhs(t, x, u, p, dx)
    }
    fn output(&self, x: &[T], u: &[T], p: &[T], y: &mut [T]) {
        let mut all = [T::zero(); MAX_INPUTS];
        self.model.output(x, u, p, &mut all[..self.ny_inner]);
        for (k, &c) in self.keep.iter().enumerate() {
            y[k] = all[c];
        }
    }
}

impl OeModel for DynamicOutputs {
    fn name(&self) -> String {
        self.model.name()
    }
    fn states(&self) -> Vec<String> {
        self.model.states()
    }
    fn inputs(&self) -> Vec<String> {
        self.model.inputs()
    }
    fn outputs(&self) -> Vec<String> {
        self.outputs.clone()
    }
    fn params(&self) -> Vec<ParamSpec> {
        self.model.params()
    }
    fn initial_state(&self, first: &dyn Fn(&str) -> Option<f64>, p: &[f64], x0: &mut [f64]) {
        self.model.initial_state(first, p, x0)
    }
    fn max_step(&self, p: &[f64]) -> f64 {
        self.model.max_step(p)
    }
}

/// The start of the nominal fit: given values, else the HUGIN start for `steering`, else
/// equation error, else the model's neutral values; `(values, method)`.
pub fn start(model: &NamedModel, train: &[Experiment], how: &Start) -> (Vec<f64>, String) {
    let neutral = default_start(model.as_model());
    // A rate the data does not log, from its angle (for the start only).
    let derived = crate::rates::with_derived_rates(model.as_model(), train);
    let train = derived.as_slice();
    let hugin = || steering_hugin(train).map(|p| p.to_vec());
    let ee = || -> Result<Vec<f64>> {
        let p = EeParams::default();
        if let Some(axis) = model.dof_axis() {
            let (v, _) = dof_equation_error(train, axis.velocity_name(), "tau", p.half_window)?;
            return Ok(v.to_vec());
        }
        Ok(equation_error(model.as_model(), train, &p)?.params)
    };
    let finite = |p: &Vec<f64>| p.len() == neutral.len() && p.iter().all(|v| v.is_finite());
    match how {
        Start::Given(p) => (p.clone(), "given".into()),
        Start::Hugin => match hugin() {
            Ok(p) if finite(&p) => (p, "hugin".into()),
            _ => (neutral, "model".into()),
        },
        Start::EquationError => match ee() {
            Ok(p) if finite(&p) => (p, "equation_error".into()),
            _ => (neutral, "model".into()),
        },
        Start::Auto if matches!(model, NamedModel::Vehicle(_)) => (neutral, "model".into()),
        Start::Auto => {
            if matches!(model, NamedModel::Steering(_))
                && let Ok(p) = hugin()
                && finite(&p)
            {
                return (p, "hugin".into());
            }
            match ee() {
                Ok(p) if finite(&p) => (p, "equation_error".into()),
                _ => (neutral, "model".into()),
            }
        }
    }
}

/// The HUGIN start of the `steering` model's coefficients (`v`, `r` measured, `delta_r`),
/// in its parameter order.
fn steering_hugin(train: &[Experiment]) -> Result<[f64; 6]> {
    hugin_start(train, &["v", "r"], "delta_r", &HuginParams::default())?.steering_params()
}

/// The dynamic-output model as a [`DynModel`].
pub fn dyn_model(model: NamedModel) -> DynModel {
    std::sync::Arc::new(DynamicOutputs::new(model))
}

/// A constant added to each measured velocity equation (`x' += c_x`): affine in its
/// parameters when the model is, so equation error fits it.
struct WithConstants {
    rows: Vec<usize>,
}

impl Extension for WithConstants {
    fn rhs<T: Real>(&self, inner: &Inner<T>, x: &[T], u: &[T], own: &[T], dx: &mut [T])
    where
        DynModel: Equations<T>,
    {
        inner.rhs(x, u, dx);
        for (k, &i) in self.rows.iter().enumerate() {
            dx[i] += own[k];
        }
    }
    fn affine(&self) -> bool {
        true
    }
}

/// A restart for the candidate fits when the nominal fit slid down a valley (a misspecified
/// model often has no finite optimum): equation error of the nominal model with a constant
/// in each measured velocity equation, which absorbs offsets (a command or sensor offset, a
/// constant force) that bias both the HUGIN start and the output-error fit. `None` when
/// equation error does not apply.
pub fn affine_start(model: &DynModel, train: &[Experiment]) -> Option<Vec<f64>> {
    let outputs = model.outputs();
    let rows: Vec<usize> = model
        .states()
        .iter()
        .enumerate()
        .filter(|(_, s)| super::wrap::VELOCITIES.contains(&s.as_str()) && outputs.contains(s))
        .map(|(i, _)| i)
        .collect();
    let own = rows
        .iter()
        .map(|&i| ParamSpec::free(format!("c_{}", model.states()[i]), 0.0))
        .collect();
    let names = super::wrap::Names::of(&**model, "constants", own);
    let n = names.n_inner;
    let m = Wrapped::wrap(model.clone(), names, WithConstants { rows });
    // Equation error's affinity test evaluates the model at zero parameters; a model that
    // divides by a parameter (dof's mass) gives NaN there, which that test does not catch and
    // which stalls the least-squares SVD. Such a model is not affine: no start.
    let d = crate::model::dims(&*m);
    let (x, u, p) = (vec![0.3; d.nx], vec![0.2; d.nu], vec![0.0; d.np]);
    let mut f = vec![0.0; d.nx];
    <DynModel as Equations<f64>>::rhs(&m, 0.0, &x, &u, &p, &mut f);
    if f.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let fit = equation_error(&*m, train, &EeParams::default()).ok()?;
    let p = fit.params[..n].to_vec();
    p.iter().all(|v| v.is_finite()).then_some(p)
}

/// A data-based start for the coefficients of `model` (of the diagnosis of `base`) on
/// `train`, by the nominal fit's own method: HUGIN for `steering` (its six coefficients),
/// else equation error of `model`. Rows whose velocity outputs are missing (the samples a
/// command timing or a dead time inserts at its switches) are left out: they break the
/// derivatives and the HUGIN grid. `(name, value)` of the parameters the method estimates;
/// `None` where neither applies.
pub fn data_start(
    model: &DynModel,
    base: &str,
    train: &[Experiment],
) -> Option<Vec<(String, f64)>> {
    let outputs = model.outputs();
    let measured: Vec<&str> = outputs
        .iter()
        .map(String::as_str)
        .filter(|o| super::wrap::VELOCITIES.contains(o))
        .collect();
    let kept: Vec<Experiment> = train
        .iter()
        .map(|e| {
            let rows: Vec<usize> = (0..e.len())
                .filter(|&k| {
                    measured
                        .iter()
                        .all(|c| e.channel(c).is_none_or(|x| x[k].is_finite()))
                })
                .collect();
            let mut x = Experiment::new(e.name.clone(), rows.iter().map(|&k| e.t()[k]).collect())?;
            for c in e.channels() {
                x.insert(c.name.clone(), rows.iter().map(|&k| c.values[k]).collect())?;
            }
            Ok(x)
        })
        .collect::<Result<_>>()
        .ok()?;
    let finite = |p: &[f64]| p.iter().all(|v| v.is_finite());
    if base == "steering"
        && let Ok(p) = steering_hugin(&kept)
        && finite(&p)
    {
        let names = auv_core::models::Steering::PARAM_NAMES.iter();
        return Some(names.map(|n| n.to_string()).zip(p).collect());
    }
    let ee = equation_error(&**model, &kept, &EeParams::default()).ok()?;
    let names = model.params().into_iter().map(|s| s.name);
    let p: Vec<(String, f64)> = names
        .zip(ee.params)
        .zip(ee.std_errors)
        .filter(|(_, se)| se.is_finite())
        .map(|(p, _)| p)
        .collect();
    (!p.is_empty() && p.iter().all(|(_, v)| v.is_finite())).then_some(p)
}
