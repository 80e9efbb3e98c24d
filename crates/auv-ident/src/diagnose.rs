//! Diagnosis: what a model's simulation gets wrong, its physical cause, the extended model,
//! and the gain on data the fit never saw (DESIGN.md, "Diagnosis: the loop").
//!
//! 1. **Nominal fit.** The model addressed by name, with its dynamic channels as outputs
//!    ([`nominal`]), is fitted by output error from the HUGIN or equation-error start on the
//!    training data, and simulated freely on the held-out data (the validation experiments,
//!    else the last 30% of each experiment).
//! 2. **Symptoms** ([`symptoms`]): per channel, the error's level against the noise, bias,
//!    scale, lag, the conditions where it is larger (turns, large commands, reversals) and the
//!    signals it correlates with.
//! 3. **Candidates** ([`effects`]): every effect of FORMATS.md that applies to the model and
//!    the columns present extends the current model ([`Effect::extend`], an
//!    [`crate::model::OeModel`] wrapper with its own parameters) and is fitted by output error
//!    from the current estimate plus the effect's start values; the candidates are fitted in
//!    parallel.
//! 4. **Evidence** ([`search`]): the held-out fit gain per channel, the relative decrease of
//!    the weighted held-out cost, the change of the training BIC, and the effect's own
//!    signature test. A candidate is significant when all of [`Thresholds`] hold.
//! 5. **Name and extend**: the significant candidate with the largest held-out cost decrease
//!    is accepted; the loop repeats from 2 with the extended model until no candidate is
//!    significant. With none at the first round, the model explains the data.
//!
//! # Weights and criteria
//!
//! Every fit of a diagnosis weights channel `c` by `1 / sigma_c^2`, with `sigma_c` the noise
//! level estimated from the training data ([`symptoms::robust_noise_std`]), fixed for the whole
//! diagnosis, so costs and information criteria of different candidates are comparable.
//! `BIC = m ln(cost / m) + k ln m` with `m` residuals and `k` unknowns (parameters, estimated
//! initial states, and profiled parameters): the Gaussian likelihood with the common scale
//! estimated, which stays valid when the weights are off by a common factor.
//!
//! # Thresholds, and why
//!
//! - Held-out weighted cost down by at least 2%. A parameter that the data does not need
//!   changes the held-out cost by about `k/m` (0.1% for a few parameters in a thousand
//!   samples), in either direction; 2% is far above that, and is reached by an effect whose
//!   error is about a seventh of the noise in RMS.
//! - Best channel gain at least 0.1 percentage points of fit, and no channel losing more than
//!   1 point: the effect must help where users read the fit, and not trade one channel for
//!   another.
//! - Training BIC down by at least 10 ("very strong" evidence on Kass and Raftery's scale):
//!   the held-out test guards against over-fitting, the BIC against an effect whose
//!   improvement is within what its extra parameters buy on any data.
//! - The effect's own signature passes: gains alone cannot tell apart effects that improve a
//!   fit for different reasons (a saturation limit and a speed drop both weaken large
//!   turns); the signature checks the physics in the data.
//!
//! The library does no I/O: the report serialises to the JSON of FORMATS.md and renders as
//! text; [`Diagnosis`] keeps the held-out data and both models' simulations of it, from which
//! the CLI draws its plots.

pub mod effect;
pub mod effects;
mod input_law;
pub mod nominal;
pub mod report;
pub mod search;
pub mod symptoms;
pub mod wrap;

pub use effect::{CandidateFit, Context, Effect, Signature};
pub use effects::{all_effects, effect_by_name};
pub use report::{DiagnosisReport, Finding, ModelSummary};
pub use search::{Candidate, Chain, Fitted, HeldOut, Outcome, Stage};
pub use symptoms::ChannelSymptoms;
pub use wrap::DynModel;

use crate::data::Experiment;
use crate::error::{Error, Result};
use crate::identify::Start;
use crate::models::{NamedModel, VehicleFile};
use crate::oe::{self, OeParams, TerminationReason};
use auv_core::integrate::StepControl;
use search::{FitSettings, held_out, round, train_residuals};
use std::sync::Arc;
use std::time::Instant;

/// When a candidate counts as significant (see the module documentation for the reasons).
#[derive(Debug, Clone, PartialEq)]
pub struct Thresholds {
    /// Least relative decrease of the weighted held-out cost (0.02 = 2%).
    pub min_cost_reduction: f64,
    /// Least held-out fit gain of the best channel, percentage points.
    pub min_gain_pp: f64,
    /// Largest held-out fit loss of any channel, percentage points.
    pub max_loss_pp: f64,
    /// Largest (most negative is best) change of the training BIC.
    pub max_delta_bic: f64,
    /// Whether the effect's signature must pass.
    pub require_signature: bool,
}

impl Default for Thresholds {
    fn default() -> Self {
        Self {
            min_cost_reduction: 0.02,
            min_gain_pp: 0.1,
            max_loss_pp: 1.0,
            max_delta_bic: -10.0,
            require_signature: true,
        }
    }
}

/// Settings of [`diagnose`].
#[derive(Clone)]
pub struct DiagnoseOptions {
    /// Nominal model name (`steering`, `speed`, `diving`, `dof:<axis>`, ...).
    pub model: String,
    /// A 6-DOF vehicle file as the nominal model (then `model` is only its label).
    pub vehicle: Option<VehicleFile>,
    /// Cruise speed, m/s (`None`: the mean `u` of the data where needed).
    pub u0: Option<f64>,
    /// Start of the nominal fit.
    pub start: Start,
    /// Training fraction of each experiment when no validation data is given.
    pub train_fraction: f64,
    /// The candidate effects (injectable; default [`all_effects`]).
    pub effects: Vec<Arc<dyn Effect>>,
    /// Significance thresholds.
    pub thresholds: Thresholds,
    /// Most effects to accept.
    pub max_findings: usize,
    /// Worker threads for the candidate fits (0: the machine's parallelism).
    pub threads: usize,
    /// Output-error settings (the weights are replaced by the fixed noise levels).
    pub oe: OeParams,
}

impl Default for DiagnoseOptions {
    fn default() -> Self {
        Self {
            model: "steering".to_string(),
            vehicle: None,
            u0: None,
            start: Start::Auto,
            train_fraction: 0.7,
            effects: all_effects(),
            thresholds: Thresholds::default(),
            max_findings: 4,
            threads: 0,
            oe: OeParams {
                max_iterations: 40,
                // A relative decrease of 1e-6 of a cost of thousands is far below the BIC
                // threshold of 10: converged for the purpose of comparing candidates.
                cost_tolerance: 1e-6,
                step_control: StepControl {
                    // A candidate whose simulation turns stiff fails fast instead of
                    // crawling: at most 50,000 steps per simulation (a 600 s record needs a
                    // few thousand), none below 1 us.
                    max_steps: 50_000,
                    h_min_secs: 1e-6,
                    ..crate::sim::default_step_control()
                },
                ..OeParams::default()
            },
        }
    }
}

impl DiagnoseOptions {
    /// Default options for `model`.
    pub fn for_model(model: &str) -> Self {
        Self {
            model: model.to_string(),
            ..Self::default()
        }
    }

    /// The same options without the effect `name` among the candidates.
    pub fn without(mut self, name: &str) -> Self {
        self.effects.retain(|e| e.name() != name);
        self
    }
}

/// One round of the loop: the current model's symptoms and every candidate's result.
#[derive(Clone)]
pub struct Round {
    /// Effects accepted before this round.
    pub accepted_before: Vec<&'static str>,
    /// Symptoms of the current model on the held-out data.
    pub symptoms: Vec<ChannelSymptoms>,
    /// Every candidate, in the order of the effect list.
    pub candidates: Vec<Candidate>,
    /// The candidate accepted in this round, if any.
    pub accepted: Option<&'static str>,
    /// Wall time of the round, s.
    pub seconds: f64,
}

/// Everything [`diagnose`] found.
#[derive(Clone)]
pub struct Diagnosis {
    /// The JSON report of FORMATS.md.
    pub report: DiagnosisReport,
    /// The rounds of the loop.
    pub rounds: Vec<Round>,
    /// The nominal model's stage.
    pub nominal: Stage,
    /// The final (extended) model's stage.
    pub extended: Stage,
    /// The held-out data, as given (before any effect's transform).
    pub validation_data: Vec<Experiment>,
    /// True when the held-out data was not used to fit.
    pub held_out: bool,
    /// Noise level of each output channel used as weight, `(channel, sigma)`.
    pub noise: Vec<(String, f64)>,
    /// Wall time of the whole diagnosis, s.
    pub seconds: f64,
}

/// Per-channel gain `after - before` (percentage points) over the channels of `after`.
pub fn round_gain(before: &[(String, f64)], after: &[(String, f64)]) -> Vec<(String, f64)> {
    after
        .iter()
        .filter_map(|(c, a)| {
            let b = before.iter().find(|(n, _)| n == c)?.1;
            Some((c.clone(), a - b))
        })
        .collect()
}

fn noise_levels(outputs: &[String], train: &[Experiment]) -> Vec<f64> {
    outputs
        .iter()
        .map(|name| {
            let (mut acc, mut n) = (0.0, 0usize);
            let mut all = Vec::new();
            for e in train {
                if let Some(c) = e.channel(name) {
                    if let Some(s) = symptoms::robust_noise_std(e.t(), c) {
                        let k = c.iter().filter(|v| v.is_finite()).count();
                        acc += s * s * k as f64;
                        n += k;
                    }
                    all.extend(c.iter().copied().filter(|v| v.is_finite()));
                }
            }
            let m = all.iter().sum::<f64>() / all.len().max(1) as f64;
            let spread = (all.iter().map(|v| (v - m) * (v - m)).sum::<f64>()
                / all.len().max(1) as f64)
                .sqrt();
            let s = if n > 0 { (acc / n as f64).sqrt() } else { 1.0 };
            // Noise-free channels: weight as if the noise were 1e-4 of the signal's spread.
            s.max(1e-4 * spread).max(1e-12)
        })
        .collect()
}

/// Diagnoses `opts.model` on `data`, holding out `validation` (or the last
/// `1 - train_fraction` of each experiment when `None`).
///
/// Errors: those of the nominal identification (a missing column is named), or an empty
/// effect-free fit. A candidate whose fit fails is reported as failed, not as an error.
pub fn diagnose(
    data: &[Experiment],
    validation: Option<&[Experiment]>,
    opts: &DiagnoseOptions,
) -> Result<Diagnosis> {
    let t_start = Instant::now();
    let (train, valid, held_out_data) = match validation {
        Some(v) => (data.to_vec(), v.to_vec(), true),
        None => {
            let (mut tr, mut va) = (Vec::new(), Vec::new());
            for e in data {
                let (a, b, _) = e.split(opts.train_fraction, 10)?;
                tr.push(a);
                va.push(b);
            }
            (tr, va, true)
        }
    };
    if train.is_empty() {
        return Err(Error::TooFewSamples {
            samples: 0,
            params: 1,
        });
    }
    let mut named = NamedModel::resolve(&opts.model, opts.vehicle.as_ref(), &train, opts.u0)?;
    named.check_columns(&train)?;
    named.check_columns(&valid)?;
    let (start, _method) = nominal::start(&named, &train, &opts.start);
    named.set_start(&start)?;
    let nominal_model = nominal::dyn_model(named);
    let outputs = nominal_model.outputs();
    let sigma = noise_levels(&outputs, &train);
    let settings_oe = opts.oe.clone();
    let threads = if opts.threads == 0 {
        std::thread::available_parallelism().map_or(1, |n| n.get())
    } else {
        opts.threads
    };
    let settings = FitSettings {
        oe: &settings_oe,
        sigma: &sigma,
        thresholds: &opts.thresholds,
        threads,
    };
    // 1. Nominal fit.
    let fit = oe::fit(
        &*nominal_model,
        &train,
        &start,
        settings.oe_params(&*nominal_model, Vec::new()),
    )?;
    let held = held_out(
        &*nominal_model,
        &fit.params,
        &valid,
        &sigma,
        &opts.oe.step_control,
    )?;
    let affine = nominal::affine_start(&nominal_model, &train);
    let restart = if fit.termination == TerminationReason::MaxIterations {
        affine.clone()
    } else {
        None
    };
    let nominal = Stage {
        chain: Chain::new(nominal_model),
        fit,
        train: train.clone(),
        valid: valid.clone(),
        held,
        restart,
    };
    // 2-5. The loop.
    let mut stage = nominal.clone();
    let mut rounds = Vec::new();
    let mut findings = Vec::new();
    let mut symptoms_text = Vec::new();
    let base = opts.model.as_str();
    loop {
        let t_round = Instant::now();
        let accepted_before = stage.chain.effects();
        let sym = stage_symptoms(&stage);
        let prefix = if accepted_before.is_empty() {
            String::new()
        } else {
            format!("with {}: ", accepted_before.join(" + "))
        };
        for s in &sym {
            if !s.explained() || accepted_before.is_empty() {
                symptoms_text.push(format!("{prefix}{}", s.sentence()));
            }
        }
        if findings.len() >= opts.max_findings {
            rounds.push(Round {
                accepted_before,
                symptoms: sym,
                candidates: Vec::new(),
                accepted: None,
                seconds: t_round.elapsed().as_secs_f64(),
            });
            break;
        }
        let residuals = train_residuals(&stage, &opts.oe.step_control)?;
        let remaining: Vec<Arc<dyn Effect>> = opts
            .effects
            .iter()
            .filter(|e| !accepted_before.contains(&e.name()))
            .cloned()
            .collect();
        let ctx = Context {
            base_model: base,
            model: stage.chain.model(),
            params: &stage.fit.params,
            train: &stage.train,
            residuals: &residuals,
            accepted: &accepted_before,
        };
        // Longest first: the previous round's times, else the profiled effects (a profile
        // search is several fits).
        let cost: Vec<f64> = remaining
            .iter()
            .map(|e| {
                rounds
                    .last()
                    .and_then(|r: &Round| r.candidates.iter().find(|c| c.effect == e.name()))
                    .map_or(if e.profile(&ctx).is_some() { 1.0 } else { 0.0 }, |c| {
                        c.seconds
                    })
            })
            .collect();
        let candidates = round(&remaining, &cost, &stage, &ctx, &valid, &settings);
        let best = candidates
            .iter()
            .filter_map(|c| match &c.outcome {
                Outcome::Fitted(f) if f.significant => Some((c.effect, f)),
                _ => None,
            })
            .max_by(|a, b| a.1.cost_reduction.total_cmp(&b.1.cost_reduction));
        let accepted = best.map(|(name, f)| {
            findings.push(report::finding(name, f));
            (name, f.stage.clone())
        });
        rounds.push(Round {
            accepted_before,
            symptoms: sym,
            candidates: candidates.clone(),
            accepted: accepted.as_ref().map(|a| a.0),
            seconds: t_round.elapsed().as_secs_f64(),
        });
        match accepted {
            Some((_, mut next)) => {
                // A second start for the next round when this fit did not converge: the
                // affine equation-error nominal part with the accepted effects' estimates.
                if next.fit.termination == TerminationReason::MaxIterations
                    && let Some(a) = &affine
                {
                    let mut p = a.clone();
                    p.extend_from_slice(&next.fit.params[a.len()..]);
                    next.restart = Some(p);
                }
                stage = next;
            }
            None => break,
        }
    }
    if findings.is_empty() {
        symptoms_text.push(format!(
            "no candidate effect improves the held-out fit significantly: the {} model explains the data",
            opts.model
        ));
    }
    let report = DiagnosisReport {
        model: opts.model.clone(),
        nominal: ModelSummary::of(&nominal),
        symptoms: symptoms_text,
        findings,
        extended: ModelSummary::of(&stage),
    };
    Ok(Diagnosis {
        report,
        rounds,
        nominal,
        extended: stage,
        validation_data: valid,
        held_out: held_out_data,
        noise: outputs.into_iter().zip(sigma).collect(),
        seconds: t_start.elapsed().as_secs_f64(),
    })
}

/// The symptoms of a stage's simulation of its held-out data.
pub fn stage_symptoms(stage: &Stage) -> Vec<ChannelSymptoms> {
    let model = stage.chain.model();
    let outputs = model.outputs();
    let sims: Vec<Vec<Vec<f64>>> = stage
        .held
        .sims
        .iter()
        .map(|s| (0..outputs.len()).map(|c| s.output(c)).collect())
        .collect();
    symptoms::channel_symptoms(&outputs, &model.inputs(), &stage.valid, &sims)
}
