//! The interface of a physical effect: one type with one job. It says whether it applies to
//! the model and data, extends the model (an [`OeModel`] wrapper with its own parameters),
//! says where its parameters start, and tests its own signature in the data.

use super::wrap::DynModel;
use crate::data::Experiment;
use crate::error::{Error, Result};
use crate::model::{OeModel, ParamSpec};
use crate::models::VehicleFile;
use crate::oe::OeReport;

/// An accepted (or candidate) effect: its name and, for an effect on one actuator, the
/// actuator's input name (`delta_r`, `n`, `thr3`, ...).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Label {
    /// Effect name (FORMATS.md).
    pub effect: &'static str,
    /// The actuator it acts on.
    pub actuator: Option<String>,
}

impl Label {
    /// The label of `effect` on `actuator`.
    pub fn new(effect: &'static str, actuator: Option<&str>) -> Self {
        Self {
            effect,
            actuator: actuator.map(str::to_string),
        }
    }
}

impl std::fmt::Display for Label {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match &self.actuator {
            Some(a) => write!(f, "{}({a})", self.effect),
            None => f.write_str(self.effect),
        }
    }
}

/// What an effect may look at: the nominal model's name, the current (possibly already
/// extended) model with its fitted parameters, the training data as that model sees it, and
/// the residuals of its fit.
pub struct Context<'a> {
    /// Name of the nominal model (`steering`, `speed`, `diving`, `dof:surge`, ...).
    pub base_model: &'a str,
    /// The current model.
    pub model: &'a DynModel,
    /// Its fitted parameters (model order).
    pub params: &'a [f64],
    /// Training experiments (after the data transforms of accepted effects).
    pub train: &'a [Experiment],
    /// Per training experiment: `(output channel, measured - simulated)` of the current fit.
    pub residuals: &'a [Vec<(String, Vec<f64>)>],
    /// Effects already accepted.
    pub accepted: &'a [Label],
    /// The actuator input an effect on one actuator is tried on (its name in the model's
    /// inputs); `None` for the other effects.
    pub actuator: Option<&'a str>,
    /// The nominal vehicle file of a 6-DOF diagnosis (with its free parameters), for the
    /// vehicle-level effects that act through the vehicle's own equations.
    pub vehicle: Option<&'a VehicleFile>,
}

impl<'a> Context<'a> {
    /// True when every training experiment has at least 10 valid samples of `name`.
    pub fn has_column(&self, name: &str) -> bool {
        !self.train.is_empty() && self.train.iter().all(|e| e.valid_count(name) >= 10)
    }

    /// The valid samples of a channel, pooled over the training experiments.
    pub fn pooled(&self, name: &str) -> Vec<f64> {
        self.train
            .iter()
            .filter_map(|e| e.channel(name))
            .flat_map(|c| c.iter().copied().filter(|v| v.is_finite()))
            .collect()
    }

    /// Mean of a channel over the training data.
    pub fn mean(&self, name: &str) -> Option<f64> {
        let v = self.pooled(name);
        (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
    }

    /// The current model's residual of `channel` in training experiment `exp`.
    pub fn residual(&self, exp: usize, channel: &str) -> Option<&[f64]> {
        self.residuals
            .get(exp)?
            .iter()
            .find(|(n, _)| n == channel)
            .map(|(_, r)| r.as_slice())
    }

    /// True when the current model has a parameter of that name.
    pub fn has_param(&self, name: &str) -> bool {
        self.model.params().iter().any(|p| p.name == name)
    }

    /// True when `effect` was accepted (on this context's actuator, for an effect on one).
    pub fn is_accepted(&self, effect: &str) -> bool {
        self.accepted
            .iter()
            .any(|l| l.effect == effect && l.actuator.as_deref() == self.actuator)
    }

    /// The targeted actuator's name, or an error naming what is missing.
    pub fn actuator_name(&self) -> std::result::Result<&str, String> {
        self.actuator
            .ok_or_else(|| "no actuator targeted (an effect on one actuator)".to_string())
    }

    /// Index of the targeted actuator among `model`'s inputs.
    pub fn actuator_in(&self, model: &dyn OeModel) -> Result<(usize, String)> {
        let name = self.actuator.unwrap_or("an actuator input");
        model
            .inputs()
            .iter()
            .position(|n| n == name)
            .map(|i| (i, name.to_string()))
            .ok_or_else(|| Error::MissingColumn {
                model: model.name(),
                column: name.to_string(),
            })
    }

    /// The same context targeting `actuator`.
    pub fn on<'b>(&self, actuator: Option<&'b str>) -> Context<'b>
    where
        'a: 'b,
    {
        Context { actuator, ..*self }
    }
}

/// A vehicle parameter that a vehicle-level effect frees in the vehicle's own equations:
/// its dotted path in the vehicle file schema (`current.speed_mps`, `W_minus_B_n`, ...),
/// and the effect's name, start and bounds for it.
#[derive(Debug, Clone, PartialEq)]
pub struct VehicleParamSpec {
    /// Dotted path of [`auv_core::vehicle::param::VehicleParam::parse`].
    pub path: String,
    /// The parameter as the effect reports it (name, start, bounds).
    pub spec: ParamSpec,
}

/// The effect's own test of whether the data shows it.
#[derive(Debug, Clone, PartialEq)]
pub struct Signature {
    /// Whether the data shows the effect's signature.
    pub passed: bool,
    /// What was tested, with numbers.
    pub text: String,
}

impl Signature {
    /// A signature test result.
    pub fn new(passed: bool, text: impl Into<String>) -> Self {
        Self {
            passed,
            text: text.into(),
        }
    }

    /// The common test of a parameter that is zero without the effect: `|value| > 3 se`.
    pub fn nonzero(name: &str, value: f64, se: f64, what: &str) -> Self {
        let z = if se > 0.0 {
            value.abs() / se
        } else {
            f64::INFINITY
        };
        Signature::new(
            z > 3.0,
            format!(
                "{what}: {name} = {} ({:.1} standard errors from zero)",
                fmt_num(value),
                z
            ),
        )
    }
}

/// A fitted candidate, as its signature test sees it.
pub struct CandidateFit<'a> {
    /// The extended model.
    pub model: &'a DynModel,
    /// The effect's own parameters (names, values, standard errors).
    pub own: &'a [(String, f64, f64)],
    /// The output-error fit of the extended model.
    pub report: &'a OeReport,
    /// The training data it was fitted to.
    pub train: &'a [Experiment],
}

impl CandidateFit<'_> {
    /// The effect's own parameter `name`: `(value, standard error)`.
    pub fn own(&self, name: &str) -> (f64, f64) {
        self.own
            .iter()
            .find(|(n, _, _)| n == name)
            .map(|(_, v, s)| (*v, *s))
            .unwrap_or((f64::NAN, f64::NAN))
    }
}

/// A physical effect that `diagnose` can name (FORMATS.md, "Effect names").
pub trait Effect: Send + Sync {
    /// The effect name of FORMATS.md (`surge_speed_variation`, ...).
    fn name(&self) -> &'static str;

    /// `Ok` when the effect applies to the current model and the data, else why not.
    fn applies(&self, ctx: &Context) -> std::result::Result<(), String>;

    /// The current model extended by this effect (its parameters appended).
    fn extend(&self, inner: DynModel, ctx: &Context) -> Result<DynModel>;

    /// True for an effect on one actuator (offset, delay, lag, saturation, asymmetry): it is
    /// a separate candidate for each actuator input the data excites, and `ctx.actuator`
    /// names it.
    fn per_actuator(&self) -> bool {
        false
    }

    /// For a 6-DOF vehicle file (`ctx.vehicle`): the vehicle parameters this effect frees in
    /// the vehicle's own equations instead of wrapping the model (the current through the
    /// relative velocity, the net weight in `g(eta)`, an actuator's time constant). `None`:
    /// the effect wraps the model ([`Effect::extend`]).
    fn vehicle_params(&self, _ctx: &Context) -> Option<Vec<VehicleParamSpec>> {
        None
    }

    /// The finding in words and numbers, e.g. "rudder zero offset +1.50 deg", from the
    /// effect's own parameters `(name, value, standard error)`.
    fn describe(&self, ctx: &Context, own: &[(String, f64, f64)]) -> String {
        let p: Vec<String> = own
            .iter()
            .map(|(n, v, _)| format!("{n} = {}", fmt_num(*v)))
            .collect();
        let on = ctx
            .actuator
            .map(|a| format!(" on the {}", super::actuator_words(a)))
            .unwrap_or_default();
        format!("{}{on}: {}", self.name().replace('_', " "), p.join(", "))
    }

    /// Start values of the effect's own parameters; several starts are fitted and the best
    /// kept (for costs with more than one valley, e.g. a saturation limit).
    fn starts(&self, ctx: &Context) -> Vec<Vec<f64>>;

    /// A start for every parameter of the extended model (the current model's first, then
    /// the effect's), when the effect can estimate the whole extension by equation error.
    /// It is fitted besides the current fit's parameters, which may sit in a minimum that the
    /// missing effect created (a roll model without its restoring moment fits the oscillation
    /// away as heavy damping). Default: none.
    fn full_start(&self, _ctx: &Context) -> Option<Vec<f64>> {
        None
    }

    /// For an effect whose parameters the data measures without the model (a gyro bias from
    /// the rate against its angle's change, [`crate::diagnose::effects::sensor_bias::kinematic_bias`]):
    /// each own parameter's `(value, standard error)`. They are held there by output error
    /// (counted as estimated unknowns in the BIC), and a significant candidate of this kind
    /// is accepted before the effects the model fits: those can take up its error in a
    /// combination (to `v` and `r` a yaw-rate bias is a constant sway force with a rudder
    /// offset), the measurement cannot. Default: none (the parameters are fitted).
    fn held(&self, _ctx: &Context) -> Option<Vec<(f64, f64)>> {
        None
    }

    /// For an effect whose first parameter acts on the data rather than in the equations
    /// (a dead time shifts the logged command): the values to scan. That parameter is then
    /// held fixed by output error and found by a profile search.
    fn profile(&self, _ctx: &Context) -> Option<Vec<f64>> {
        None
    }

    /// The data as the extended model `model` sees it, given the effect's own parameters.
    /// Identity unless [`Effect::profile`] is given.
    fn transform(
        &self,
        _model: &dyn OeModel,
        exp: &Experiment,
        _own: &[f64],
        _actuator: Option<&str>,
    ) -> Result<Experiment> {
        Ok(exp.clone())
    }

    /// The effect's signature in the data, given its fit.
    fn signature(&self, ctx: &Context, fit: &CandidateFit) -> Signature;
}

/// A number in 4 significant digits, plain or scientific.
pub fn fmt_num(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let a = v.abs();
    if (1e-3..1e5).contains(&a) {
        let digits = (3 - a.log10().floor() as i32).max(0) as usize;
        format!("{v:.digits$}")
    } else {
        format!("{v:.3e}")
    }
}
