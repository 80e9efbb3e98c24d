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
//! The models the report gives are refitted once at the noise levels their own residuals
//! show where those are lower ([`reported`]): the data's estimate counts part of a fast
//! signal's curvature as noise, differently in each channel.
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

pub mod chain;
pub mod effect;
pub mod effects;
mod input_law;
pub mod nominal;
pub mod plausibility;
pub mod profile;
pub mod report;
pub mod reported;
pub mod search;
pub mod symptoms;
pub mod timing;
pub mod words;
pub mod wrap;

pub use effect::{CandidateFit, Context, Effect, Label, Signature, VehicleParamSpec};
pub use effects::{all_effects, effect_by_name};
pub use report::{DiagnosisReport, Finding, ModelSummary};
pub use search::{Candidate, Chain, Fitted, HeldOut, Outcome, Stage};
pub use symptoms::ChannelSymptoms;
pub use words::actuator_words;
pub use wrap::DynModel;

use crate::data::Experiment;
use crate::error::{Error, Result};
use crate::identify::Start;
use crate::model::OeModel;
use crate::models::{NamedModel, VehicleFile};
use crate::oe::{self, OeParams, TerminationReason};
use auv_core::integrate::StepControl;
use search::{FitSettings, held_out, round, train_residuals};
use std::sync::Arc;
use std::time::Instant;

/// Models with at least this many states are costly to integrate: their candidates are
/// screened before they are fitted ([`search::round`]).
pub const SCREEN_STATES: usize = 8;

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
    /// Place the command switches inside their sample intervals when the commands are
    /// logged in the state rows ([`timing`]); `false` simulates them at the rows.
    pub command_timing: bool,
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
            command_timing: true,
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
    pub accepted_before: Vec<Label>,
    /// Symptoms of the current model on the held-out data.
    pub symptoms: Vec<ChannelSymptoms>,
    /// Every candidate, in the order of the effect list.
    pub candidates: Vec<Candidate>,
    /// The candidate accepted in this round, if any.
    pub accepted: Option<Label>,
    /// An effect accepted earlier and dropped after this round's: the measured effect now in
    /// the model leaves it no evidence ([`backward_step`]).
    pub dropped: Option<Dropped>,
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

/// The outcome of the command-timing fit on a stage.
enum TimingFit {
    /// Placed: the stage with the phase, the phase `(name, value, standard error)`, its 95%
    /// interval and the profile's grid.
    Placed(Box<Stage>, (String, f64, f64), (f64, f64), Option<Vec<f64>>),
    /// The data does not say so.
    NotPlaced,
    /// The phase the fit gives (value) makes the plausible nominal fit implausible (why).
    Implausible(f64, String),
}

/// Fits the command timing (`effect`) on `stage`: placed when the data says so (strong
/// evidence, the BIC threshold, and an interval that excludes the rows themselves), and not
/// when only an implausible fit supports it. The phase is a nuisance that the nominal
/// model's errors pull: with a 0.15 m/s current unmodelled, a steering record whose
/// controller acts at the rows (phase 0) gave 0.40 (95 %: 0.39-0.41) with a mode at 82 1/s,
/// the plausible fit at the rows none, and the current, fitted on the data so placed, lost
/// 3 pp of held-out `r` and was not named. Once an effect is accepted the phase is searched
/// again from the rows on.
fn place_timing(
    effect: &Arc<dyn Effect>,
    stage: &Stage,
    base: &str,
    valid: &[Experiment],
    settings: &FitSettings,
    thresholds: &Thresholds,
) -> TimingFit {
    let accepted = stage.chain.labels();
    let ctx = stage.context(base, &[], &accepted);
    let grid = effect.profile(&ctx);
    let mut c = round(
        &[(effect.clone(), None)],
        &[1.0],
        stage,
        &ctx,
        valid,
        settings,
    );
    match c.pop().map(|c| c.outcome) {
        Some(Outcome::Fitted(f))
            if f.delta_bic <= thresholds.max_delta_bic
                && f.intervals[0].0 > 0.0
                && !f.plausibility.passed
                && stage.plausibility.passed =>
        {
            TimingFit::Implausible(f.own[0].1, f.plausibility.problems.join("; "))
        }
        Some(Outcome::Fitted(f))
            if f.delta_bic <= thresholds.max_delta_bic && f.intervals[0].0 > 0.0 =>
        {
            let mut st = f.stage;
            st.restart = stage.restart.clone();
            TimingFit::Placed(Box::new(st), f.own[0].clone(), f.intervals[0], grid)
        }
        _ => TimingFit::NotPlaced,
    }
}

/// Each command switch at its own phase in the reported fit of `stage` (the switches placed
/// at one common phase in the search): the switches of the training data placed with the
/// stage's model ([`timing::fit_each`]), the common phase searched again over `grid` (from
/// the rows on) with those deviations, twice (placing the switches moves the coefficients,
/// which move the switches' best phases). The held-out data and fit stay the search's (the
/// gains still add up to the models' difference, and the held-out outputs place no switch).
fn own_phases(
    stage: &Stage,
    on: &Placing,
    reference: Option<&plausibility::Reference>,
) -> OwnPhases {
    let Placing {
        commands,
        grid,
        train,
        valid,
        settings,
    } = *on;
    // A dead time acts on the data as well: its switches are not the logged ones.
    if !stage.chain.profiled_effects().is_empty() {
        return OwnPhases::NotTried;
    }
    let grid: Vec<f64> = std::iter::once(0.0).chain(grid.iter().copied()).collect();
    let control = &settings.oe.step_control;
    let mut out = OwnPhases::NotTried;
    for _pass in 0..2 {
        let st = match &out {
            OwnPhases::Placed(o, ..) => o,
            _ => stage,
        };
        let Some(phi) = st.fit.param(timing::PHASE) else {
            return out;
        };
        let model = st.chain.model();
        let mut each = timing::Deviations::default();
        for (e, x0) in train.iter().zip(&st.fit.initial_states) {
            let p = &st.fit.params;
            match timing::fit_each(&**model, p, x0, e, commands, settings.sigma, phi, control) {
                Ok(dev) => each.insert(e, dev),
                Err(_) => return out,
            }
        }
        let phases = each.phases(phi);
        let mut next = st.clone();
        next.chain = next.chain.with_timing(Arc::new(timing::CommandTiming {
            inputs: commands.to_vec(),
            each: Arc::new(each),
        }));
        // A pass that does not lower the cost keeps the one before.
        let Some((mut next, se, iv)) =
            search::reprofile(&next, timing::PHASE, grid.clone(), train, valid, settings)
        else {
            return out;
        };
        next.held = stage.held.clone();
        next.valid = stage.valid.clone();
        keep_wider_errors(&mut next.fit, &stage.fit);
        next.plausibility = plausibility::check(
            settings.base,
            next.chain.model(),
            &next.fit.params,
            &next.fit.std_errors,
            &next.train,
            reference,
        );
        if next.plausibility.passed != stage.plausibility.passed {
            return match out {
                OwnPhases::NotTried => {
                    OwnPhases::Implausible(next.plausibility.problems.join("; "))
                }
                placed => placed,
            };
        }
        out = OwnPhases::Placed(Box::new(next), se, iv, phases);
    }
    out
}

/// The switches' phases are fitted from the same data as the coefficients (one per switch,
/// hundreds in a 600 s record), and neither their number nor their uncertainty is in the
/// refit's covariance: its intervals came out too narrow (a rudder offset's 95 % interval
/// 0.02000-0.02019 for a truth of 0.02). So no parameter's standard error is below the one
/// of the fit at the common phase (`before`), whose residuals hold the timing error; the
/// intervals are centred on the refit's values.
fn keep_wider_errors(fit: &mut oe::OeReport, before: &oe::OeReport) {
    let tq = oe::student_t_975((fit.n_residuals - fit.n_unknowns).max(1) as f64);
    for j in 0..fit.params.len().min(before.params.len()) {
        let old = before.std_errors[j];
        if fit.free[j] && old.is_finite() && old > fit.std_errors[j] {
            fit.std_errors[j] = old;
            fit.ci95[j] = (fit.params[j] - tq * old, fit.params[j] + tq * old);
        }
    }
}

/// What [`own_phases`] places the switches with: the commands, the common phase's grid, the
/// original training and held-out data, the search's settings.
#[derive(Clone, Copy)]
struct Placing<'a> {
    commands: &'a [String],
    grid: &'a [f64],
    train: &'a [Experiment],
    valid: &'a [Experiment],
    settings: &'a FitSettings<'a>,
}

/// `st` with each switch at its own phase ([`own_phases`]), its phase's entry in `profiled`
/// updated, and the symptom `symptoms` gets (`which`: the fit's words). True when placed.
fn place_own(
    st: &mut Stage,
    profiled: &mut [(String, f64, (f64, f64))],
    which: &str,
    on: &Placing,
    reference: &plausibility::Reference,
    symptoms: &mut Vec<String>,
) -> bool {
    match own_phases(st, on, Some(reference)) {
        OwnPhases::Placed(better, se, iv, phases) => {
            *st = *better;
            if let Some(p) = profiled.iter_mut().find(|p| p.0 == timing::PHASE) {
                (p.1, p.2) = (se, iv);
            }
            symptoms.push(timing::each_sentence(which, phases));
            true
        }
        OwnPhases::Implausible(why) => {
            symptoms.push(format!(
                "the {which} fit with each command switch at its own phase is implausible ({why}): it keeps the common phase"
            ));
            false
        }
        OwnPhases::NotTried => false,
    }
}

/// The outcome of [`own_phases`].
enum OwnPhases {
    /// The stage with each switch at its own phase, the common phase's standard error and
    /// interval, and the switches' phases.
    Placed(Box<Stage>, f64, (f64, f64), Vec<f64>),
    /// The placed fit changes the plausibility verdict (why): the common phase stays.
    Implausible(String),
    /// Another effect acts on the data, a simulation failed, or the fit did not improve.
    NotTried,
}

/// The command timing's words: the fitted phase and its interval.
fn timing_sentence(phase: f64, (lo, hi): (f64, f64)) -> String {
    format!(
        "; the fitted switch phase is {phase:.2} of the interval (95%: {lo:.2}-{hi:.2}), and each switch is placed there"
    )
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
    let vehicle = match &named {
        NamedModel::Vehicle(v) => Some((**v).clone()),
        _ => None,
    };
    let nominal_model = nominal::dyn_model(named);
    let nominal_model_names: Vec<String> =
        nominal_model.params().into_iter().map(|p| p.name).collect();
    let outputs = nominal_model.outputs();
    let sigma = noise_levels(&outputs, &train);
    let settings_oe = opts.oe.clone();
    let threads = if opts.threads == 0 {
        std::thread::available_parallelism().map_or(1, |n| n.get())
    } else {
        opts.threads
    };
    let base = opts.model.as_str();
    let mut settings = FitSettings {
        oe: &settings_oe,
        sigma: &sigma,
        thresholds: &opts.thresholds,
        threads,
        base,
        reference: None,
        nominal: (&[], &[]),
        prior: None,
        screen: nominal_model.states().len() >= SCREEN_STATES,
    };
    // 1. Nominal fit, checked against the model at its start values. A start that fails (a
    //    misspecified model can leave the fit rank-deficient on its way) is followed by the
    //    affine equation-error start and the model's neutral values; the first error is
    //    reported when all fail.
    let nominal_oe = settings.oe_params(&*nominal_model, Vec::new());
    let affine = nominal::affine_start(&nominal_model, &train);
    let mut fit = oe::fit(&*nominal_model, &train, &start, nominal_oe.clone());
    if fit.is_err() {
        let neutral = oe::default_start(&*nominal_model);
        for s in affine.iter().chain(std::iter::once(&neutral)) {
            if let Ok(f) = oe::fit(&*nominal_model, &train, s, nominal_oe.clone()) {
                fit = Ok(f);
                break;
            }
        }
    }
    let fit = fit?;
    let held = held_out(
        &*nominal_model,
        &fit.params,
        &valid,
        &sigma,
        &opts.oe.step_control,
    )?;
    let prior = plausibility::reference(&nominal_model, &start, &train);
    // The start values serve only where they are themselves plausible (a vehicle file, the
    // model's defaults; not an equation-error start with a negative damping).
    let start_plausible = plausibility::check(
        base,
        &nominal_model,
        &start,
        &vec![0.0; start.len()],
        &train,
        None,
    )
    .passed;
    let nominal_plausibility = plausibility::check(
        base,
        &nominal_model,
        &fit.params,
        &fit.std_errors,
        &train,
        Some(&prior),
    );
    let affine_names = fit.param_names.clone();
    let restart = if fit.termination == TerminationReason::MaxIterations {
        affine.clone().map(|a| (affine_names.clone(), a))
    } else {
        None
    };
    let mut profiled: Vec<(String, f64, (f64, f64))> = Vec::new();
    let nominal = Stage {
        chain: Chain::new(nominal_model, vehicle),
        fit,
        train: train.clone(),
        valid: valid.clone(),
        held,
        restart,
        earlier: Vec::new(),
        plausibility: nominal_plausibility,
    };
    // Command timing: switches logged only in the state rows are placed inside their
    // intervals as part of the nominal model.
    let mut symptoms_text = Vec::new();
    let commands = excited_actuators(&**nominal.chain.model(), &train);
    let mut timing_grid: Option<Vec<f64>> = None;
    let mut timing_placed = false;
    let switches = timing::switches(&train, &commands, &outputs);
    let nominal = if switches.uncertain() && !opts.command_timing {
        symptoms_text.push(format!(
            "{} (simulated at the rows: the command timing fit is off)",
            switches.sentence()
        ));
        nominal
    } else if switches.uncertain() {
        let effect: Arc<dyn Effect> = Arc::new(timing::CommandTiming {
            inputs: commands.clone(),
            each: Default::default(),
        });
        settings.reference = Some(&prior);
        let placed = place_timing(&effect, &nominal, base, &valid, &settings, &opts.thresholds);
        settings.reference = None;
        let mut sentence = switches.sentence();
        let next = match placed {
            TimingFit::Placed(st, own, iv, grid) => {
                sentence.push_str(&timing_sentence(own.1, iv));
                profiled.push((own.0, own.2, iv));
                timing_placed = true;
                timing_grid = grid;
                *st
            }
            TimingFit::NotPlaced => nominal,
            TimingFit::Implausible(phase, why) => {
                sentence.push_str(&format!(
                    " (simulated at the rows: the switches placed at {phase:.2} of their intervals make the nominal fit implausible, {why})"
                ));
                nominal
            }
        };
        symptoms_text.push(sentence);
        next
    } else {
        nominal
    };
    if !timing_placed {
        timing_grid = None;
    }
    let nominal_profiled = profiled.clone();
    // The extended models' reference: the nominal fit, or the start values where the nominal
    // fit is itself implausible (the effect may be what corrects it).
    let reference = if nominal.plausibility.passed || !start_plausible {
        plausibility::reference(nominal.chain.model(), &nominal.fit.params, &train)
    } else {
        prior.clone()
    };
    let nominal_names = nominal.fit.param_names.clone();
    let nominal_params = nominal.fit.params.clone();
    settings.reference = Some(&reference);
    settings.nominal = (&nominal_names, &nominal_params);
    if start_plausible {
        settings.prior = Some((&nominal_model_names, &start));
    }
    // 2-5. The loop.
    let mut stage = nominal.clone();
    let mut rounds = Vec::new();
    let mut findings = Vec::new();
    if !nominal.plausibility.passed {
        symptoms_text.push(format!(
            "the nominal fit itself is implausible ({}): the model lacks something the data shows",
            nominal.plausibility.problems.join("; ")
        ));
    }
    loop {
        let t_round = Instant::now();
        let accepted_before = stage.chain.labels();
        let sym = stage_symptoms(&stage);
        let prefix = if accepted_before.is_empty() {
            String::new()
        } else {
            let names: Vec<String> = accepted_before.iter().map(|l| l.to_string()).collect();
            format!("with {}: ", names.join(" + "))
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
                dropped: None,
                seconds: t_round.elapsed().as_secs_f64(),
            });
            break;
        }
        let residuals = train_residuals(&stage, &opts.oe.step_control)?;
        let ctx = stage.context(base, &residuals, &accepted_before);
        let excited = excited_actuators(&**stage.chain.model(), &stage.train);
        let tries: Vec<search::Try> = opts
            .effects
            .iter()
            .flat_map(|e| {
                let targets: Vec<Option<String>> = if e.per_actuator() {
                    excited.iter().cloned().map(Some).collect()
                } else {
                    vec![None]
                };
                targets.into_iter().map(move |a| (e.clone(), a))
            })
            .filter(|(e, a)| !accepted_before.contains(&Label::new(e.name(), a.as_deref())))
            // An effect the backward step dropped is not tried again (no cycle of accepting
            // and dropping it).
            .filter(|(e, a)| {
                !rounds
                    .iter()
                    .filter_map(|r: &Round| r.dropped.as_ref())
                    .any(|d| d.label == Label::new(e.name(), a.as_deref()))
            })
            .collect();
        // Longest first: the previous round's times, else the profiled effects (a profile
        // search is several fits).
        let cost: Vec<f64> = tries
            .iter()
            .map(|(e, a)| {
                let label = Label::new(e.name(), a.as_deref());
                rounds
                    .last()
                    .and_then(|r: &Round| r.candidates.iter().find(|c| c.label() == label))
                    .map_or(
                        if e.profile(&ctx.on(a.as_deref())).is_some() {
                            1.0
                        } else {
                            0.0
                        },
                        |c| c.seconds,
                    )
            })
            .collect();
        let candidates = round(&tries, &cost, &stage, &ctx, &valid, &settings);
        let best = candidates
            .iter()
            .filter_map(|c| match &c.outcome {
                Outcome::Fitted(f) if f.significant => Some((c, f)),
                _ => None,
            })
            .max_by(|a, b| {
                (a.1.held, a.1.cost_reduction)
                    .partial_cmp(&(b.1.held, b.1.cost_reduction))
                    .unwrap_or(std::cmp::Ordering::Equal)
            });
        let confounded = best.and_then(|(c, f)| {
            confounded_with(c, f, &candidates, &opts.effects, &valid, &settings, &ctx)
        });
        let accepted = best.map(|(c, f)| {
            let mut finding = report::finding(c, f);
            finding.confounded_with = confounded;
            findings.push(finding);
            if !f.profile.is_empty() {
                profiled.push((f.own[0].0.clone(), f.own[0].2, f.intervals[0]));
            }
            if f.held {
                profiled.extend(
                    f.own
                        .iter()
                        .zip(&f.intervals)
                        .map(|(o, iv)| (o.0.clone(), o.2, *iv)),
                );
            }
            (c.label(), f.stage.clone())
        });
        rounds.push(Round {
            accepted_before,
            symptoms: sym,
            candidates: candidates.clone(),
            accepted: accepted.as_ref().map(|a| a.0.clone()),
            dropped: None,
            seconds: t_round.elapsed().as_secs_f64(),
        });
        let accepted_label = accepted.as_ref().map(|a| a.0.clone());
        match accepted {
            Some((_, mut next)) => {
                if let Some(grid) = timing_grid
                    .as_ref()
                    .filter(|_| timing_placed)
                    .map(|g| std::iter::once(0.0).chain(g.iter().copied()).collect())
                    && let Some((better, se, iv)) =
                        search::reprofile(&next, timing::PHASE, grid, &train, &valid, &settings)
                {
                    // The command timing again, with the accepted effect in the model (the
                    // nominal model's errors had pulled it), now from the rows themselves on:
                    // an unmodelled effect can have pulled the nominal's phase off zero.
                    next = better;
                    if let Some(p) = profiled.iter_mut().find(|p| p.0 == timing::PHASE) {
                        (p.1, p.2) = (se, iv);
                    }
                }
                // A second start for the next round when this fit did not converge: the
                // affine equation-error nominal part with the accepted effects' estimates.
                if next.fit.termination == TerminationReason::MaxIterations
                    && let Some(a) = &affine
                {
                    let mut values = next.fit.params.clone();
                    for (k, n) in affine_names.iter().enumerate() {
                        if let Some(j) = next.fit.param_names.iter().position(|m| m == n) {
                            values[j] = a[k];
                        }
                    }
                    next.restart = Some((next.fit.param_names.clone(), values));
                }
                next.earlier = candidates
                    .iter()
                    .filter(|c| Some(c.label()) != accepted_label)
                    .filter_map(|c| match &c.outcome {
                        Outcome::Fitted(f) if f.significant => Some((
                            c.label(),
                            f.stage.fit.param_names.clone(),
                            f.stage.fit.params.clone(),
                        )),
                        _ => None,
                    })
                    .collect();
                stage = next;
                if let Some(d) = backward_step(
                    &mut stage,
                    base,
                    &train,
                    &valid,
                    &settings,
                    &opts.thresholds,
                ) {
                    findings.retain(|f| {
                        !(f.effect == d.label.effect && f.actuator == d.label.actuator)
                    });
                    profiled.retain(|p| !d.own.contains(&p.0));
                    if let Some(r) = rounds.last_mut() {
                        r.dropped = Some(d);
                    }
                    // A profiled parameter (a dead time) was searched with the dropped
                    // effect standing in for the measured one: searched again.
                    for (label, name, effect) in stage.chain.profiled_effects() {
                        let accepted = stage.chain.labels();
                        let ctx = stage.context(base, &[], &accepted);
                        let Some(grid) = effect.profile(&ctx.on(label.actuator.as_deref())) else {
                            continue;
                        };
                        if let Some((better, se, iv)) =
                            search::reprofile(&stage, &name, grid, &train, &valid, &settings)
                        {
                            stage = better;
                            if let Some(p) = profiled.iter_mut().find(|p| p.0 == name) {
                                (p.1, p.2) = (se, iv);
                            }
                        }
                    }
                }
            }
            None => break,
        }
    }
    if findings.is_empty() {
        symptoms_text.push(match symptoms::unexplained(&stage_symptoms(&stage)) {
            None => format!(
                "no candidate effect improves the held-out fit significantly: the {} model explains the data",
                opts.model
            ),
            Some(far) => format!(
                "no candidate effect improves the held-out fit significantly, but the {} model does not explain the data ({far}): the cause is not among the candidates",
                opts.model
            ),
        });
    }
    // The reported fits with each command switch at its own phase (`own_phases`). Without
    // findings the extended model is the nominal one, placed once.
    let mut nominal = nominal;
    let mut nominal_profiled = nominal_profiled;
    if let Some(grid) = timing_grid.as_ref().filter(|_| timing_placed) {
        let on = Placing {
            commands: &commands,
            grid,
            train: &train,
            valid: &valid,
            settings: &settings,
        };
        let words = &mut symptoms_text;
        if findings.is_empty() {
            let which = "reported (nominal) model's";
            if place_own(&mut stage, &mut profiled, which, &on, &reference, words) {
                nominal = stage.clone();
                nominal_profiled = profiled.clone();
            }
        } else {
            place_own(
                &mut stage,
                &mut profiled,
                "extended model's",
                &on,
                &reference,
                words,
            );
            place_own(
                &mut nominal,
                &mut nominal_profiled,
                "nominal model's",
                &on,
                &prior,
                words,
            );
        }
    }
    // The reported fits at their own residuals' noise levels, their intervals widened to the
    // sandwich's at those weights (`reported`).
    let levels = reported::finish(&mut stage, &settings);
    let nominal_levels = reported::finish(&mut nominal, &settings);
    let named_levels = |l: &[f64]| {
        crate::report::OrderedMap(outputs.iter().cloned().zip(l.iter().copied()).collect())
    };
    let mut extended = ModelSummary::of(&stage, &profiled);
    extended.noise_levels = named_levels(&levels);
    // The findings' parameters as the extended model has them: each effect was fitted when it
    // was accepted, and refitted with every effect accepted after it.
    if !findings.is_empty() {
        let residuals = train_residuals(&stage, &opts.oe.step_control)?;
        let accepted = stage.chain.labels();
        let ctx = stage.context(base, &residuals, &accepted);
        for f in &mut findings {
            final_values(f, &extended, &opts.effects, &ctx);
        }
    }
    let report = DiagnosisReport {
        model: opts.model.clone(),
        nominal: ModelSummary {
            noise_levels: named_levels(&nominal_levels),
            ..ModelSummary::of(&nominal, &nominal_profiled)
        },
        symptoms: symptoms_text,
        findings,
        extended,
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

/// An accepted effect dropped again by [`backward_step`].
#[derive(Clone, Debug)]
pub struct Dropped {
    /// The effect.
    pub label: Label,
    /// Its own parameters' names.
    pub own: Vec<String>,
    /// The training BIC change that keeping it brings (above the threshold: too little).
    pub delta_bic: f64,
    /// The relative held-out cost decrease that keeping it brings.
    pub cost_reduction: f64,
}

/// The backward step: once an effect measured without the model is in it
/// ([`Effect::held`]), an effect accepted earlier may have stood in for it (to `v` and `r`
/// a yaw-rate gyro bias is a constant sway force with a rudder offset). Each fitted effect
/// of `stage` is tested against the stage without it, re-fitted; the one whose keeping
/// brings the least is dropped when it fails both the BIC and the held-out threshold
/// against the others, as it would fail them if it were a candidate now. At most one per
/// round (the others are tested again after the next). `stage` becomes the reduced stage.
fn backward_step(
    stage: &mut Stage,
    base: &str,
    train: &[Experiment],
    valid: &[Experiment],
    settings: &FitSettings,
    thresholds: &Thresholds,
) -> Option<Dropped> {
    if !stage.chain.has_measured() {
        return None;
    }
    let fitted = stage.chain.fitted_labels();
    let accepted = stage.chain.labels();
    let ctx = stage.context(base, &[], &accepted);
    let weakest = fitted
        .iter()
        .filter_map(|l| {
            let reduced = search::without(stage, l, &ctx, train, valid, settings)?;
            let delta_bic = stage.bic() - reduced.bic();
            let cost_reduction = 1.0 - stage.held.cost / reduced.held.cost;
            Some((l, reduced, delta_bic, cost_reduction))
        })
        .filter(|(_, r, _, _)| r.plausibility.passed || !stage.plausibility.passed)
        .max_by(|a, b| a.2.total_cmp(&b.2))?;
    let (label, reduced, delta_bic, cost_reduction) = weakest;
    if delta_bic <= thresholds.max_delta_bic || cost_reduction >= thresholds.min_cost_reduction {
        return None;
    }
    let dropped = Dropped {
        label: label.clone(),
        own: stage.chain.own_of(label),
        delta_bic,
        cost_reduction,
    };
    let earlier = std::mem::take(&mut stage.earlier);
    *stage = Stage { earlier, ..reduced };
    Some(dropped)
}

/// Sets finding `f`'s parameters, standard errors, intervals and description to the final
/// model's `extended` values.
fn final_values(
    f: &mut Finding,
    extended: &ModelSummary,
    effects: &[Arc<dyn Effect>],
    ctx: &Context,
) {
    // All or nothing: a finding whose parameter the final model lacks keeps its own values.
    if f.params
        .0
        .iter()
        .any(|(n, _)| extended.params.get(n).is_none())
    {
        return;
    }
    let mut own = Vec::new();
    for (name, v) in f.params.0.iter_mut() {
        let x = extended.params.get(name).copied().unwrap_or(*v);
        *v = x;
        let se = extended.std_errors.get(name).copied().unwrap_or(f64::NAN);
        if let Some(s) = f.std_errors.0.iter_mut().find(|s| &s.0 == name) {
            s.1 = se;
        }
        if let (Some(iv), Some(new)) = (
            f.intervals_95.0.iter_mut().find(|s| &s.0 == name),
            extended.intervals_95.get(name),
        ) {
            iv.1 = *new;
        }
        own.push((name.clone(), x, se));
    }
    if let Some(e) = effects.iter().find(|e| e.name() == f.effect) {
        f.description = e.describe(&ctx.on(f.actuator.as_deref()), &own);
    }
}

/// The actuator inputs of `model` that the training data excites: every command present in
/// each experiment (at least 10 valid samples) whose spread is more than 0.1% of its
/// largest magnitude. A constant propeller speed is not excited: an offset on it would be
/// any constant surge force, and its other effects cannot be seen.
pub fn excited_actuators(model: &dyn OeModel, train: &[Experiment]) -> Vec<String> {
    wrap::actuator_inputs(model)
        .into_iter()
        .map(|(_, n)| n)
        .filter(|name| {
            let mut all = Vec::new();
            for e in train {
                if e.valid_count(name) < 10 {
                    return false;
                }
                all.extend(
                    e.channel(name)
                        .unwrap_or(&[])
                        .iter()
                        .copied()
                        .filter(|v| v.is_finite()),
                );
            }
            let n = all.len().max(1) as f64;
            let m = all.iter().sum::<f64>() / n;
            let sd = (all.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / n).sqrt();
            let big = all.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            big > 0.0 && sd > 1e-3 * big
        })
        .collect()
}

/// Another significant candidate that the data cannot tell apart from the best one `(c, f)`:
/// nearly as good on held-out data (at least 80% of its cost reduction), and neither adds
/// significantly (training BIC) to a model that has the other. Its parameters and the
/// correlation of the two effects' first parameters in the joint fit (when both are free
/// there) are reported.
fn confounded_with(
    c: &Candidate,
    f: &Fitted,
    candidates: &[Candidate],
    effects: &[Arc<dyn Effect>],
    valid: &[Experiment],
    settings: &FitSettings,
    ctx: &Context,
) -> Option<report::Confounded> {
    let mut rivals: Vec<(&Candidate, &Fitted)> = candidates
        .iter()
        .filter(|o| o.label() != c.label() && o.effect != c.effect)
        .filter_map(|o| match &o.outcome {
            Outcome::Fitted(g) if g.significant && g.cost_reduction >= 0.8 * f.cost_reduction => {
                Some((o, &**g))
            }
            _ => None,
        })
        .collect();
    rivals.sort_by(|a, b| b.1.cost_reduction.total_cmp(&a.1.cost_reduction));
    let threshold = settings.thresholds.max_delta_bic;
    let ln_m = (f.stage.fit.n_residuals as f64).ln();
    for (o, g) in rivals {
        if best_adds_without_a_fit(f.delta_bic, g.delta_bic, g.own.len(), ln_m, threshold) {
            continue;
        }
        let effect = effects.iter().find(|e| e.name() == o.effect)?;
        let residuals = train_residuals(&f.stage, &settings.oe.step_control).ok()?;
        let accepted = f.stage.chain.labels();
        let c2 = Context {
            actuator: ctx.actuator,
            ..f.stage.context(ctx.base_model, &residuals, &accepted)
        };
        let Ok(joint) = search::fit_one(
            effect,
            o.actuator.as_deref(),
            &f.stage,
            &c2,
            valid,
            settings,
        ) else {
            continue;
        };
        // The rival adds nothing to the best, and the best nothing to the rival.
        let rival_adds = joint.delta_bic <= threshold;
        let best_adds = joint.stage.bic() - g.stage.bic() <= threshold;
        if rival_adds || best_adds {
            continue;
        }
        let correlation = search::correlation(&joint.stage.fit, &f.own[0].0, &g.own[0].0);
        return Some(report::Confounded {
            effect: o.effect.to_string(),
            actuator: o.actuator.clone(),
            params: crate::report::OrderedMap(
                g.own.iter().map(|(n, v, _)| (n.clone(), *v)).collect(),
            ),
            correlation,
        });
    }
    None
}

/// True when the best effect (training BIC change `best_delta_bic` against the common stage)
/// adds significantly to a rival (`rival_delta_bic`, `rival_params` own parameters) whatever
/// their joint fit gives: the joint model holds the best one (the rival at its null value), so
/// its training cost is at most the best's and its BIC at most the best's plus the rival's
/// parameters' penalty `rival_params ln m`; when that bound is already `threshold` below the
/// rival's own BIC, the joint fit is not needed to tell the two apart. (A stern-plane lag
/// against a dead time with three-quarters of its decrease: the joint fit, a profile search
/// over the dead time, was 1.0 s of the record's 5.0 s.)
fn best_adds_without_a_fit(
    best_delta_bic: f64,
    rival_delta_bic: f64,
    rival_params: usize,
    ln_m: f64,
    threshold: f64,
) -> bool {
    best_delta_bic + rival_params as f64 * ln_m - rival_delta_bic <= threshold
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_rival_far_behind_the_best_is_told_apart_without_the_joint_fit() {
        // The REMUS stern-plane lag record's round 1: the lag's training BIC change -7735.1,
        // the stern-plane dead time's -5340.5 (one parameter), about 3,800 residuals.
        let ln_m = 3800f64.ln();
        assert!(best_adds_without_a_fit(-7735.1, -5340.5, 1, ln_m, -10.0));
        // A rudder offset and a static sway force in steering: nearly the same BIC, so only
        // the joint fit can say whether they are confounded.
        assert!(!best_adds_without_a_fit(-500.0, -498.0, 1, ln_m, -10.0));
        // The bound is the best's BIC plus the rival's penalty: a gap of 10 + 2 ln m with a
        // two-parameter rival is exactly the threshold; a hair less is not enough.
        let gap = 10.0 + 2.0 * ln_m;
        assert!(best_adds_without_a_fit(
            -600.0 - gap,
            -600.0,
            2,
            ln_m,
            -10.0
        ));
        assert!(!best_adds_without_a_fit(
            -600.0 - gap + 1e-6,
            -600.0,
            2,
            ln_m,
            -10.0
        ));
    }
}
