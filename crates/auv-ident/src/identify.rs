//! The whole identification of a model addressed by name, as `auv ident` runs it: split
//! (when no validation data is given), start (HUGIN or equation error), output error,
//! validation on held-out data, report.

use crate::data::{Experiment, SplitInfo};
use crate::equation_error::{EeParams, dof_equation_error, equation_error};
use crate::error::Result;
use crate::hugin::{HuginParams, hugin_start};
use crate::models::{NamedModel, VehicleFile};
use crate::oe::{self, OeParams, OeReport};
use crate::rates::with_derived_rates;
use crate::report::IdentReport;
use crate::validate::{self, ValidationReport};

/// Where the output-error fit starts.
#[derive(Debug, Clone, PartialEq)]
pub enum Start {
    /// HUGIN for `steering` with `v`, `r` measured, equation error otherwise, falling back
    /// to the model's neutral values when neither applies. A rate the data does not log is
    /// taken as the smoothed derivative of its angle for the start
    /// ([`crate::rates::with_derived_rates`]).
    Auto,
    /// The HUGIN black-box start (steering).
    Hugin,
    /// Equation error.
    EquationError,
    /// Given values, model parameter order.
    Given(Vec<f64>),
}

/// Options of [`identify`].
#[derive(Debug, Clone, PartialEq)]
pub struct IdentOptions {
    /// Model name (`steering`, `diving`, `speed`, `dof:<axis>`, `lateral`, `longitudinal`).
    pub model: String,
    /// A 6-DOF vehicle file with the parameters to identify (then `model` is only its
    /// label).
    pub vehicle: Option<VehicleFile>,
    /// Cruise speed, m/s (`None`: mean `u` of the data where needed).
    pub u0: Option<f64>,
    /// Start of the fit.
    pub start: Start,
    /// Output-error settings.
    pub oe: OeParams,
    /// HUGIN settings.
    pub hugin: HuginParams,
    /// Equation-error settings.
    pub ee: EeParams,
    /// Training fraction of each experiment when no validation data is given.
    pub train_fraction: f64,
}

impl Default for IdentOptions {
    fn default() -> Self {
        Self {
            model: "steering".to_string(),
            vehicle: None,
            u0: None,
            start: Start::Auto,
            oe: OeParams::default(),
            hugin: HuginParams::default(),
            ee: EeParams::default(),
            train_fraction: 0.7,
        }
    }
}

/// Everything [`identify`] produced.
#[derive(Debug, Clone)]
pub struct Identification {
    /// The model (start values set to the start of the fit).
    pub model: NamedModel,
    /// How the start was found (`hugin`, `equation_error`, `given`, `model`).
    pub start_method: String,
    /// The start values.
    pub start: Vec<f64>,
    /// The output-error fit.
    pub oe: OeReport,
    /// Validation on the held-out data (or on the training data when there is none).
    pub validation: ValidationReport,
    /// The data validated on.
    pub validation_data: Vec<Experiment>,
    /// True when the validation data was not used to fit.
    pub held_out: bool,
    /// For each experiment split in time: the samples used for training and validation.
    pub split: Vec<SplitInfo>,
    /// The JSON report.
    pub report: IdentReport,
}

/// Identifies `opts.model` from `data`, validating on `validation` when given, else on the
/// last `1 - train_fraction` of each experiment.
pub fn identify(
    data: &[Experiment],
    validation: Option<&[Experiment]>,
    opts: &IdentOptions,
) -> Result<Identification> {
    let probe = NamedModel::resolve(&opts.model, opts.vehicle.as_ref(), data, opts.u0)?;
    probe.check_columns(data)?;
    if let Some(v) = validation {
        probe.check_columns(v)?;
    }
    let (train, valid, split, held_out) = match validation {
        Some(v) => (data.to_vec(), v.to_vec(), Vec::new(), true),
        None if opts.train_fraction > 0.0 && opts.train_fraction < 1.0 => {
            let mut tr = Vec::new();
            let mut va = Vec::new();
            let mut info = Vec::new();
            for e in data {
                let (a, b, s) = e.split(opts.train_fraction, 10)?;
                tr.push(a);
                va.push(b);
                info.push(s);
            }
            (tr, va, info, true)
        }
        None => (data.to_vec(), data.to_vec(), Vec::new(), false),
    };
    let mut model = NamedModel::resolve(&opts.model, opts.vehicle.as_ref(), &train, opts.u0)?;
    let (start, start_method) = find_start(&model, &train, opts)?;
    model.set_start(&start)?;
    let fit = oe::fit(model.as_model(), &train, &start, opts.oe.clone())?;
    let validation = validate::validate(
        model.as_model(),
        &valid,
        &fit.params,
        None,
        &opts.oe.step_control,
    )?;
    let report = IdentReport::from_oe(&fit, &validation, held_out);
    Ok(Identification {
        model,
        start_method,
        start,
        oe: fit,
        validation,
        validation_data: valid,
        held_out,
        split,
        report,
    })
}

fn find_start(
    model: &NamedModel,
    train: &[Experiment],
    opts: &IdentOptions,
) -> Result<(Vec<f64>, String)> {
    let neutral = oe::default_start(model.as_model());
    // A rate the data does not log, from its angle (for the starts only).
    let derived = with_derived_rates(model.as_model(), train);
    let train = derived.as_slice();
    let hugin = || -> Result<Vec<f64>> {
        let h = hugin_start(train, &["v", "r"], "delta_r", &opts.hugin)?;
        Ok(h.steering_params()?.to_vec())
    };
    let ee = || -> Result<Vec<f64>> {
        if let Some(axis) = model.dof_axis() {
            let (p, _) =
                dof_equation_error(train, axis.velocity_name(), "tau", opts.ee.half_window)?;
            return Ok(p.to_vec());
        }
        Ok(equation_error(model.as_model(), train, &opts.ee)?.params)
    };
    match &opts.start {
        Start::Given(p) => Ok((p.clone(), "given".to_string())),
        Start::Hugin => Ok((hugin()?, "hugin".to_string())),
        Start::EquationError => Ok((ee()?, "equation_error".to_string())),
        // A vehicle file's own values are its start (the model is not affine in them).
        Start::Auto if matches!(model, NamedModel::Vehicle(_)) => Ok((neutral, "model".into())),
        Start::Auto => {
            if matches!(model, NamedModel::Steering(_))
                && let Ok(p) = hugin()
            {
                return Ok((p, "hugin".to_string()));
            }
            match ee() {
                Ok(p) if p.iter().all(|v| v.is_finite()) => Ok((p, "equation_error".to_string())),
                _ => Ok((neutral, "model".to_string())),
            }
        }
    }
}
