//! One round of the search: fit every candidate extension of the current model (in
//! parallel), measure its evidence, and judge it against the thresholds.

pub use super::chain::Chain;
use super::chain::by_name;
use super::effect::{CandidateFit, Context, Effect, Label, Signature};
use super::plausibility::{self, Plausibility, Reference};
use super::profile::{self, ProfileProblem};
use super::{Thresholds, round_gain};
use crate::data::Experiment;
use crate::error::{Error, Result};
use crate::model::{OeModel, ParamSpec};
use crate::oe::{self, OeParams, OeReport, Weights};
use crate::sim::{self, Simulation};
use crate::validate::nrmse_fit;
use auv_core::integrate::StepControl;
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

/// A model's simulation of held-out data: fit per channel, weighted cost, simulations.
#[derive(Clone)]
pub struct HeldOut {
    /// `(output channel, NRMSE fit percent)` for the channels in the data.
    pub fit_percent: Vec<(String, f64)>,
    /// `sum_c sum_k ((y - yhat) / sigma_c)^2`.
    pub cost: f64,
    /// One free-run simulation per experiment.
    pub sims: Vec<Simulation>,
}

/// Simulates `model` freely over each experiment from its first samples and scores it.
pub fn held_out(
    model: &dyn OeModel,
    params: &[f64],
    data: &[Experiment],
    sigma: &[f64],
    control: &StepControl,
) -> Result<HeldOut> {
    let outputs = model.outputs();
    let mut sims = Vec::with_capacity(data.len());
    for e in data {
        let x0 = sim::initial_state(model, e, params);
        sims.push(sim::simulate(model, e, params, &x0, &[], control)?);
    }
    let (cost, fit_percent) = score(&outputs, data, &sims, sigma);
    Ok(HeldOut {
        fit_percent,
        cost,
        sims,
    })
}

fn score(
    outputs: &[String],
    data: &[Experiment],
    sims: &[Simulation],
    sigma: &[f64],
) -> (f64, Vec<(String, f64)>) {
    let mut cost = 0.0;
    let mut fits = Vec::new();
    for (c, name) in outputs.iter().enumerate() {
        let (mut y, mut yh) = (Vec::new(), Vec::new());
        for (e, s) in data.iter().zip(sims) {
            let Some(m) = e.channel(name) else { continue };
            let sim = s.output(c);
            for (a, b) in m.iter().zip(&sim) {
                if a.is_finite() {
                    cost += ((a - b) / sigma[c]).powi(2);
                }
            }
            y.extend_from_slice(m);
            yh.extend(sim);
        }
        if !y.is_empty() {
            fits.push((name.clone(), nrmse_fit(&y, &yh)));
        }
    }
    (cost, fits)
}

/// A fitted model at one stage of the search.
#[derive(Clone)]
pub struct Stage {
    /// The model.
    pub chain: Chain,
    /// Its output-error fit on the (transformed) training data.
    pub fit: OeReport,
    /// Training data as the model sees it.
    pub train: Vec<Experiment>,
    /// Held-out data as the model sees it.
    pub valid: Vec<Experiment>,
    /// Its simulation of the held-out data.
    pub held: HeldOut,
    /// A second start for the candidate fits `(names, values)`, when the fit did not
    /// converge.
    pub restart: Option<(Vec<String>, Vec<f64>)>,
    /// The significant candidates' fits `(label, names, values)` of the round that led to
    /// this stage, not accepted there: another start for the same candidate in the next
    /// round. The accepted effect's fit took up part of that candidate's error and moved the
    /// coefficients; the candidate's own earlier fit can lie in the valley that the
    /// extended model's minimum is in (a dead time fitted after quadratic damping).
    pub earlier: Vec<(Label, Vec<String>, Vec<f64>)>,
    /// The physical checks of the fit.
    pub plausibility: Plausibility,
}

impl Stage {
    /// Bayesian information criterion `m ln(cost / m) + k ln m` of the training fit (`k`:
    /// every estimated unknown, the profiled parameters included).
    pub fn bic(&self) -> f64 {
        bic(&self.fit, self.chain.fixed().len())
    }

    /// The effects' context of this stage (no actuator chosen): its model, fit, training
    /// data and vehicle, with the given residuals and accepted effects.
    pub fn context<'a>(
        &'a self,
        base_model: &'a str,
        residuals: &'a [ChannelResiduals],
        accepted: &'a [Label],
    ) -> Context<'a> {
        Context {
            base_model,
            model: self.chain.model(),
            params: &self.fit.params,
            train: &self.train,
            residuals,
            accepted,
            actuator: None,
            vehicle: self.chain.vehicle(),
        }
    }
}

fn bic(fit: &OeReport, profiled: usize) -> f64 {
    let m = fit.n_residuals as f64;
    m * (fit.cost / m).ln() + (fit.n_unknowns + profiled) as f64 * m.ln()
}

fn aic(fit: &OeReport, profiled: usize) -> f64 {
    let m = fit.n_residuals as f64;
    m * (fit.cost / m).ln() + 2.0 * (fit.n_unknowns + profiled) as f64
}

/// What happened to one candidate.
#[derive(Clone)]
pub enum Outcome {
    /// The effect does not apply to this model or data (why).
    NotApplicable(String),
    /// Its fit failed (the error).
    Failed(String),
    /// Not fitted: its screening predicted too little (the prediction).
    Screened(String),
    /// Fitted and judged.
    Fitted(Box<Fitted>),
}

/// A fitted candidate with its evidence.
#[derive(Clone)]
pub struct Fitted {
    /// The effect's own parameters: `(name, value, standard error)`.
    pub own: Vec<(String, f64, f64)>,
    /// The 95% intervals of the own parameters (a profiled one from its profile).
    pub intervals: Vec<(f64, f64)>,
    /// The finding in words and numbers ("rudder zero offset +1.50 deg").
    pub description: String,
    /// Held-out fit of each channel, percent.
    pub fit_percent: Vec<(String, f64)>,
    /// Held-out fit gain over the current model, percentage points.
    pub gain: Vec<(String, f64)>,
    /// Relative decrease of the weighted held-out cost, `1 - cost / cost_current`.
    pub cost_reduction: f64,
    /// Change of the training BIC against the current model (negative: better).
    pub delta_bic: f64,
    /// Change of the training AIC.
    pub delta_aic: f64,
    /// The effect's signature test.
    pub signature: Signature,
    /// The physical checks of the extended model.
    pub plausibility: Plausibility,
    /// Whether every threshold holds.
    pub significant: bool,
    /// Whether the effect's parameters are held at a model-free measurement
    /// ([`Effect::held`]): when significant, it is accepted before the fitted ones.
    pub held: bool,
    /// The thresholds that failed.
    pub failed: Vec<String>,
    /// The profile `(value, training cost)` of a profiled parameter.
    pub profile: Vec<(f64, f64)>,
    /// The stage this candidate would become.
    pub stage: Stage,
}

/// One candidate's result.
#[derive(Clone)]
pub struct Candidate {
    /// Effect name.
    pub effect: &'static str,
    /// The actuator input of an effect on one actuator.
    pub actuator: Option<String>,
    /// What happened.
    pub outcome: Outcome,
    /// Wall time of its fit, s.
    pub seconds: f64,
}

impl Candidate {
    /// The candidate's label: effect and actuator.
    pub fn label(&self) -> Label {
        Label::new(self.effect, self.actuator.as_deref())
    }
}

/// Settings shared by the candidate fits.
pub struct FitSettings<'a> {
    /// Output-error settings (weights replaced by `sigma`).
    pub oe: &'a OeParams,
    /// Noise standard deviation per output channel (model output order).
    pub sigma: &'a [f64],
    /// Thresholds of significance.
    pub thresholds: &'a Thresholds,
    /// Worker threads.
    pub threads: usize,
    /// The nominal model's name (`steering`, `dof:yaw`, a vehicle's name).
    pub base: &'a str,
    /// The nominal fit's linear part, which every extended model is checked against.
    pub reference: Option<&'a Reference>,
    /// The nominal fit's parameters by name: another start for an implausible candidate.
    pub nominal: (&'a [String], &'a [f64]),
    /// The nominal model's start values by name, when they are plausible (a vehicle file,
    /// the model's defaults, a plausible HUGIN or equation-error start): the start of last
    /// resort for an implausible candidate, away from an implausible nominal fit's valley.
    pub prior: Option<(&'a [String], &'a [f64])>,
    /// Screen the candidates before fitting them (models that are costly to integrate).
    pub screen: bool,
}

impl FitSettings<'_> {
    /// Output-error settings with fixed weights and the given fixed parameters.
    pub fn oe_params(&self, model: &dyn OeModel, fixed: Vec<String>) -> OeParams {
        let outputs = model.outputs();
        let mut p = self.oe.clone();
        p.weights = Weights::NoiseStd(
            outputs
                .into_iter()
                .zip(self.sigma.iter().copied())
                .collect(),
        );
        p.reweight = false;
        p.fixed = fixed;
        if self.screen {
            p.max_iterations = p.max_iterations.min(SCREENED_MAX_ITERATIONS);
        }
        p
    }
}

/// Most Gauss-Newton iterations of a fit of a model that is costly to integrate (the
/// screened ones): a candidate that has not converged by then is ill-conditioned on the
/// data, and its iterations were most of a 6-DOF diagnosis's time.
pub const SCREENED_MAX_ITERATIONS: usize = 20;

/// Residuals of one experiment: `(channel, measured - simulated)` per output channel.
pub type ChannelResiduals = Vec<(String, Vec<f64>)>;

/// The residuals `measured - simulated` of a training fit, per experiment and channel.
pub fn train_residuals(stage: &Stage, control: &StepControl) -> Result<Vec<ChannelResiduals>> {
    let model = stage.chain.model();
    let outputs = model.outputs();
    let mut out = Vec::new();
    for (k, e) in stage.train.iter().enumerate() {
        let x0 = stage.fit.initial_states[k].clone();
        let s = sim::simulate(&**model, e, &stage.fit.params, &x0, &[], control)?;
        let mut ch = Vec::new();
        for (c, name) in outputs.iter().enumerate() {
            if let Some(m) = e.channel(name) {
                ch.push((
                    name.clone(),
                    m.iter().zip(s.output(c)).map(|(a, b)| a - b).collect(),
                ));
            }
        }
        out.push(ch);
    }
    Ok(out)
}

/// A candidate: an effect, on one actuator for the effects on one.
pub type Try = (Arc<dyn Effect>, Option<String>);

/// Most candidates fitted in full after screening.
pub const MAX_FULL_FITS: usize = 4;

/// Least share of the strongest candidate's predicted BIC decrease that a screened candidate
/// needs to be fitted in full. For the strongest candidate the one-step prediction is near
/// the fitted BIC change (REMUS records: 1-6 % in round 1, 26 % short for a rudder offset
/// after a current), and a candidate with a fifth of the strongest one's decrease is hardly
/// the round's best; if it is real it is screened again in the next round, against the model
/// with the strongest effect. (The fits skipped were the rounds' longest: a vehicle's
/// `quadratic_damping`, 3-4 s, that ended implausible.)
pub const MIN_SHARE_OF_STRONGEST: f64 = 0.2;

/// Screened candidates fitted before the strongest significant fit's decrease is known (the
/// best predicted): the others need a fifth of it too ([`MIN_SHARE_OF_STRONGEST`]). (A vehicle's
/// `quadratic_damping` predicted at a quarter of a rudder offset's one-step decrease took
/// 2.7 s to end without a signature, beside the offset's fit of 0.2 s whose decrease was a
/// third larger than predicted.)
pub const LEAD_FITS: usize = 1;

/// `f` of each item on `threads` workers, started in decreasing order of `cost`; results in
/// item order (`None` where `f` panicked).
fn parallel_map<T: Sync, R: Send>(
    items: &[T],
    cost: &[f64],
    threads: usize,
    f: impl Fn(&T) -> R + Sync,
) -> Vec<Option<R>> {
    let mut order: Vec<usize> = (0..items.len()).collect();
    order.sort_by(|&a, &b| {
        let ca = cost.get(a).copied().unwrap_or(0.0);
        let cb = cost.get(b).copied().unwrap_or(0.0);
        cb.total_cmp(&ca)
    });
    let next = AtomicUsize::new(0);
    let results: Vec<std::sync::Mutex<Option<R>>> =
        items.iter().map(|_| std::sync::Mutex::new(None)).collect();
    let threads = threads.clamp(1, items.len().max(1));
    std::thread::scope(|s| {
        for _ in 0..threads {
            s.spawn(|| {
                loop {
                    let q = next.fetch_add(1, Ordering::Relaxed);
                    let Some(&k) = order.get(q) else {
                        break;
                    };
                    // A panic in one candidate (a bug) must not take the diagnosis down.
                    let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| f(&items[k])));
                    if let (Ok(r), Ok(mut slot)) = (r, results[k].lock()) {
                        *slot = Some(r);
                    }
                }
            });
        }
    });
    results
        .into_iter()
        .map(|m| m.into_inner().ok().flatten())
        .collect()
}

/// The screening of a candidate: the training cost one Gauss-Newton step from its starts is
/// predicted to reach (the score test), and for a profiled effect the predicted profile
/// over its (thinned) grid.
#[derive(Debug, Clone, PartialEq)]
pub struct Screening {
    /// The least predicted training cost.
    pub predicted_cost: f64,
    /// Predicted `(value, cost)` of a profiled parameter over its grid.
    pub scan: Vec<(f64, f64)>,
}

/// Fits and judges every candidate against `stage`, in parallel, starting them in
/// decreasing order of `expected_cost` (any unit; longest first keeps the threads busy to
/// the end). The result is in the order of `candidates`.
///
/// With `settings.screen` (models that are costly to integrate), every candidate is first
/// screened ([`Screening`]) and only those whose predicted BIC change reaches half the
/// threshold and a fifth of the strongest one's ([`MIN_SHARE_OF_STRONGEST`]) are fitted, at
/// most [`MAX_FULL_FITS`], best first; the others are reported as
/// screened out with their prediction.
pub fn round(
    candidates: &[Try],
    expected_cost: &[f64],
    stage: &Stage,
    ctx: &Context,
    original_valid: &[Experiment],
    settings: &FitSettings,
) -> Vec<Candidate> {
    let lost = |(e, a): &Try| Candidate {
        effect: e.name(),
        actuator: a.clone(),
        outcome: Outcome::Failed("internal error in the candidate's fit".into()),
        seconds: 0.0,
    };
    if !settings.screen {
        return parallel_map(candidates, expected_cost, settings.threads, |(e, a)| {
            candidate(e, a.as_deref(), stage, ctx, original_valid, settings, None)
        })
        .into_iter()
        .zip(candidates)
        .map(|(c, t)| c.unwrap_or_else(|| lost(t)))
        .collect();
    }
    let t0 = Instant::now();
    let screened = parallel_map(candidates, expected_cost, settings.threads, |(e, a)| {
        let c = ctx.on(a.as_deref());
        match e.applies(&c) {
            Err(why) => Err(Outcome::NotApplicable(why)),
            Ok(()) => screen(e, stage, &c, settings).map_err(|e| Outcome::Failed(e.to_string())),
        }
    });
    let screen_secs = t0.elapsed().as_secs_f64() / candidates.len().max(1) as f64;
    // Predicted BIC change of each screened candidate.
    let m = stage.fit.n_residuals as f64;
    let bic_of = |cost: f64, k: usize| m * (cost / stage.fit.cost).ln() + k as f64 * m.ln();
    let mut ranked: Vec<(usize, f64)> = screened
        .iter()
        .enumerate()
        .filter_map(|(i, r)| match r {
            Some(Ok(s)) => {
                let k = own_count(&candidates[i], stage, ctx);
                Some((i, bic_of(s.predicted_cost, k)))
            }
            _ => None,
        })
        .collect();
    ranked.sort_by(|a, b| a.1.total_cmp(&b.1));
    let strongest = ranked.first().map_or(0.0, |r| r.1.min(0.0));
    // A measured candidate ([`Effect::held`]) is accepted before the fitted ones when its
    // measurement is more than three standard errors from zero and the fit does not
    // contradict it: it is fitted in full then (first), whatever its predicted decrease.
    let measured_z: Vec<Option<f64>> = candidates
        .iter()
        .map(|(e, a)| {
            e.held(&ctx.on(a.as_deref())).map(|h| {
                h.iter()
                    .map(|(v, se)| v.abs() / se)
                    .fold(f64::INFINITY, f64::min)
            })
        })
        .collect();
    let measured = |i: usize| measured_z[i].map(|z| z > 3.0);
    let ln_m = m.ln();
    let mut selected: Vec<usize> = ranked
        .iter()
        .filter(|(i, b)| {
            measured(*i) == Some(true)
                && *b - own_count(&candidates[*i], stage, ctx) as f64 * ln_m
                    <= -settings.thresholds.max_delta_bic
        })
        .map(|(i, _)| *i)
        .collect();
    selected.extend(
        ranked
            .iter()
            .filter(|(i, _)| measured(*i).is_none())
            .filter(|(_, b)| *b <= 0.5 * settings.thresholds.max_delta_bic)
            .filter(|(_, b)| *b <= MIN_SHARE_OF_STRONGEST * strongest)
            .map(|(i, _)| *i),
    );
    selected.truncate(MAX_FULL_FITS);
    let chosen: Vec<(usize, Screening)> = selected
        .iter()
        .filter_map(|&i| match &screened[i] {
            Some(Ok(s)) => Some((i, s.clone())),
            _ => None,
        })
        .collect();
    // The leading fits decide the others: those after them are kept only when their
    // predicted decrease is still a fifth of the strongest significant fit's (whose decrease
    // the prediction can miss by a third). They run beside the leading ones, and are
    // cancelled as soon as the leading ones decide against them; the decision depends on
    // the leading fits alone, so the same fits are reported whatever the threads' timing.
    let lead = chosen.len().min(LEAD_FITS);
    let keep = |lead_fits: &[Option<f64>]| -> (f64, Vec<bool>) {
        let strongest_fit = lead_fits.iter().flatten().fold(strongest, |a, b| a.min(*b));
        let keep = chosen
            .iter()
            .enumerate()
            .map(|(k, (i, _))| {
                k < lead
                    || measured(*i) == Some(true)
                    || ranked
                        .iter()
                        .find(|r| r.0 == *i)
                        .is_some_and(|r| r.1 <= MIN_SHARE_OF_STRONGEST * strongest_fit)
            })
            .collect();
        (strongest_fit, keep)
    };
    let significant_bic = |c: &Candidate| match &c.outcome {
        Outcome::Fitted(f) if f.significant => Some(f.delta_bic),
        _ => None,
    };
    let cancels: Vec<oe::Cancel> = chosen.iter().map(|_| oe::Cancel::new()).collect();
    let lead_done = std::sync::Mutex::new(vec![None; lead]);
    let lead_left = AtomicUsize::new(lead);
    let order: Vec<usize> = (0..chosen.len()).collect();
    let full = parallel_map(&order, &[], settings.threads, |&k| {
        let (i, s) = &chosen[k];
        let (e, a) = &candidates[*i];
        if cancels[k].is_set() {
            return None;
        }
        let oe = OeParams {
            cancel: cancels[k].clone(),
            ..settings.oe.clone()
        };
        let with_cancel = FitSettings {
            oe: &oe,
            ..*settings
        };
        let c = candidate(
            e,
            a.as_deref(),
            stage,
            ctx,
            original_valid,
            &with_cancel,
            Some(s),
        );
        if k < lead
            && let Ok(mut d) = lead_done.lock()
        {
            d[k] = significant_bic(&c);
            if lead_left.fetch_sub(1, Ordering::SeqCst) == 1 {
                for (flag, kept) in cancels.iter().zip(keep(&d).1) {
                    if !kept {
                        flag.set();
                    }
                }
            }
        }
        Some(c)
    });
    // The decision again, from the leading results as returned (also when one was lost).
    let lead_fits: Vec<Option<f64>> = full[..lead]
        .iter()
        .map(|c| {
            c.as_ref()
                .and_then(|c| c.as_ref().and_then(significant_bic))
        })
        .collect();
    let (fitted_strongest, kept) = keep(&lead_fits);
    let chosen: Vec<(usize, Screening)> = chosen
        .into_iter()
        .zip(&kept)
        .filter_map(|(c, k)| k.then_some(c))
        .collect();
    let full: Vec<Option<Candidate>> = full
        .into_iter()
        .zip(&kept)
        .filter_map(|(c, k)| k.then(|| c.flatten()))
        .collect();
    let mut out: Vec<Candidate> = Vec::with_capacity(candidates.len());
    for (i, t) in candidates.iter().enumerate() {
        if let Some(k) = chosen.iter().position(|(j, _)| *j == i) {
            out.push(full[k].clone().unwrap_or_else(|| lost(t)));
            continue;
        }
        let outcome = match &screened[i] {
            Some(Err(o)) => o.clone(),
            Some(Ok(s)) => {
                let b = ranked.iter().find(|r| r.0 == i).map_or(f64::NAN, |r| r.1);
                let weak = if let Some(z) = measured_z[i] {
                    if z > 3.0 {
                        ", the fit contradicts the measured value".to_string()
                    } else {
                        format!(", the measured value {z:.1} standard errors from zero")
                    }
                } else if b <= 0.5 * settings.thresholds.max_delta_bic
                    && b > MIN_SHARE_OF_STRONGEST * strongest
                {
                    format!(
                        ", under {:.0}% of the strongest candidate's {strongest:+.1}",
                        100.0 * MIN_SHARE_OF_STRONGEST
                    )
                } else if b <= 0.5 * settings.thresholds.max_delta_bic
                    && b > MIN_SHARE_OF_STRONGEST * fitted_strongest
                {
                    format!(
                        ", under {:.0}% of the strongest fit's {fitted_strongest:+.1}",
                        100.0 * MIN_SHARE_OF_STRONGEST
                    )
                } else {
                    String::new()
                };
                Outcome::Screened(format!(
                    "one Gauss-Newton step predicts the training cost {:+.1}% (BIC {b:+.1}{weak}); not fitted",
                    100.0 * (s.predicted_cost / stage.fit.cost - 1.0)
                ))
            }
            None => lost(t).outcome,
        };
        out.push(Candidate {
            effect: t.0.name(),
            actuator: t.1.clone(),
            outcome,
            seconds: screen_secs,
        });
    }
    out
}

/// Number of own parameters the candidate adds.
fn own_count((e, a): &Try, stage: &Stage, ctx: &Context) -> usize {
    let c = ctx.on(a.as_deref());
    stage
        .chain
        .extended(e, &c)
        .map_or(1, |ch| ch.last_own().len())
}

/// The candidate's extended chain, its own parameters' indices and the start of the other
/// parameters (by name from the current fit).
fn prepare(
    effect: &Arc<dyn Effect>,
    stage: &Stage,
    ctx: &Context,
) -> Result<(Chain, Vec<usize>, Vec<f64>)> {
    let chain = stage.chain.extended(effect, ctx)?;
    let model = chain.model().clone();
    let specs = model.params();
    let own_names = chain.last_own().to_vec();
    let own_idx: Vec<usize> = own_names
        .iter()
        .map(|n| specs.iter().position(|s| &s.name == n))
        .collect::<Option<_>>()
        .ok_or_else(|| Error::UnknownParameter {
            model: model.name(),
            name: own_names.join(", "),
        })?;
    let base = by_name(&specs, &stage.fit.param_names, &stage.fit.params);
    Ok((chain, own_idx, base))
}

fn with_own(base: &[f64], own_idx: &[usize], own: &[f64]) -> Vec<f64> {
    let mut p = base.to_vec();
    for (k, &j) in own_idx.iter().enumerate() {
        if let Some(v) = own.get(k) {
            p[j] = *v;
        }
    }
    p
}

/// A profiled effect's own parameters at the profiled value `g`: `g`, then the rest of its
/// first start.
fn profiled_own(starts: &[Vec<f64>], g: f64) -> Vec<f64> {
    let mut own = vec![g];
    if let Some(s) = starts.first() {
        own.extend_from_slice(&s[1..]);
    }
    own
}

/// The stage's training data as the extended model sees it with the effect's own
/// parameters `own` (a dead time shifts its input).
fn profiled_data(
    effect: &Arc<dyn Effect>,
    model: &dyn OeModel,
    stage: &Stage,
    ctx: &Context,
    own: &[f64],
) -> Result<Vec<Experiment>> {
    stage
        .train
        .iter()
        .map(|e| effect.transform(model, e, own, ctx.actuator))
        .collect()
}

/// The screening of one candidate (see [`Screening`]).
fn screen(
    effect: &Arc<dyn Effect>,
    stage: &Stage,
    ctx: &Context,
    settings: &FitSettings,
) -> Result<Screening> {
    let (chain, own_idx, base) = prepare(effect, stage, ctx)?;
    let model = chain.model().clone();
    let oe_params = settings.oe_params(&*model, chain.fixed());
    let control = &settings.oe.step_control;
    let predicted = |data: &[Experiment], start: &[f64]| -> Option<f64> {
        let s = oe::OeSolver::new(&*model, data, start, oe_params.clone()).ok()?;
        let c = s.cost() - s.predicted_decrease_within_bounds().ok()?;
        c.is_finite().then_some(c.max(0.0))
    };
    let starts = effect.starts(ctx);
    match effect.profile(ctx) {
        None => {
            let best = starts
                .iter()
                .filter_map(|s| predicted(&stage.train, &with_own(&base, &own_idx, s)))
                .fold(f64::INFINITY, f64::min);
            if !best.is_finite() {
                return Err(Error::TooFewSamples {
                    samples: 0,
                    params: own_idx.len(),
                });
            }
            Ok(Screening {
                predicted_cost: best,
                scan: Vec::new(),
            })
        }
        Some(grid) => {
            let own_at = |g: f64| profiled_own(&starts, g);
            let data_at = |g: f64| profiled_data(effect, &*model, stage, ctx, &own_at(g));
            // The free-run cost over the thinned grid (plain simulations, a tenth of the
            // cost of one with sensitivities), then the one-step prediction at the least
            // and at its two neighbours, which bracket the refinement's start.
            let thinned = profile::thin(&grid, false);
            let raw: Vec<f64> = thinned
                .iter()
                .map(|&g| {
                    let p = with_own(&base, &own_idx, &own_at(g));
                    data_at(g)
                        .and_then(|d| held_out(&*model, &p, &d, settings.sigma, control))
                        .map_or(f64::INFINITY, |h| h.cost)
                })
                .collect();
            let k = (0..raw.len())
                .filter(|&j| raw[j].is_finite())
                .min_by(|&a, &b| raw[a].total_cmp(&raw[b]));
            let mut scan = Vec::new();
            for j in k.map_or(Vec::new(), |k| vec![k.wrapping_sub(1), k, k + 1]) {
                let Some(&g) = thinned.get(j) else { continue };
                let data = data_at(g)?;
                if let Some(c) = predicted(&data, &with_own(&base, &own_idx, &own_at(g))) {
                    scan.push((g, c));
                }
            }
            let best = scan.iter().map(|s| s.1).fold(f64::INFINITY, f64::min);
            if !best.is_finite() {
                return Err(Error::TooFewSamples {
                    samples: 0,
                    params: 1,
                });
            }
            Ok(Screening {
                predicted_cost: best,
                scan,
            })
        }
    }
}

/// The fit of `stage` extended by `effect` on `actuator`, judged (one candidate). With
/// `settings.screen` a profiled parameter's scan is the screening's one-step prediction over
/// its grid, as for the round's candidates (a joint fit of a dead time beside a lag scanned
/// 12 integrated fits, 6-8 s of a REMUS diagnosis, for the confounding check).
pub fn fit_one(
    effect: &Arc<dyn Effect>,
    actuator: Option<&str>,
    stage: &Stage,
    ctx: &Context,
    original_valid: &[Experiment],
    settings: &FitSettings,
) -> Result<Fitted> {
    let ctx = ctx.on(actuator);
    effect
        .applies(&ctx)
        .map_err(|why| Error::UnknownModel { name: why })?;
    let screening = if settings.screen {
        screen(effect, stage, &ctx, settings).ok()
    } else {
        None
    };
    fit_candidate(
        effect,
        stage,
        &ctx,
        original_valid,
        settings,
        screening.as_ref(),
    )
}

/// Largest long-run variance factor of a residual.
pub const MAX_INFLATION: f64 = 25.0;

/// The long-run variance factor of `fit`'s training residuals: `(1 + rho) / (1 - rho)` with
/// `rho` the lag-one autocorrelation of a channel's residuals (an AR(1) reading), the largest
/// over the channels, at least 1 and at most [`MAX_INFLATION`]. White residuals give 1: the
/// Gauss-Newton covariance is then right; coloured ones (a dynamic error, the random
/// lateness of logged command switches) make it too small by about this factor.
pub fn residual_inflation(
    model: &dyn OeModel,
    fit: &OeReport,
    data: &[Experiment],
    control: &StepControl,
) -> f64 {
    let outputs = model.outputs();
    let mut worst: f64 = 1.0;
    let mut acc = vec![(0.0, 0.0); outputs.len()];
    for (k, e) in data.iter().enumerate() {
        let Some(x0) = fit.initial_states.get(k) else {
            continue;
        };
        let Ok(s) = sim::simulate(model, e, &fit.params, x0, &[], control) else {
            return 1.0;
        };
        for (c, name) in outputs.iter().enumerate() {
            let Some(m) = e.channel(name) else { continue };
            let r: Vec<f64> = m.iter().zip(s.output(c)).map(|(a, b)| a - b).collect();
            let mut prev: Option<f64> = None;
            for v in r {
                if !v.is_finite() {
                    // Inserted samples (a placed switch) carry no measurement: skip them.
                    continue;
                }
                if let Some(p) = prev {
                    acc[c].0 += p * v;
                }
                acc[c].1 += v * v;
                prev = Some(v);
            }
        }
    }
    for (num, den) in acc {
        if den > 0.0 {
            let rho = (num / den).clamp(0.0, 0.999);
            worst = worst.max((1.0 + rho) / (1.0 - rho));
        }
    }
    worst.min(MAX_INFLATION)
}

/// Scales a fit's standard errors and intervals by `sqrt(factor)`.
fn inflate(fit: &mut OeReport, factor: f64) {
    if !(factor > 1.0) {
        return;
    }
    let s = factor.sqrt();
    for j in 0..fit.params.len() {
        fit.std_errors[j] *= s;
        let (lo, hi) = fit.ci95[j];
        let v = fit.params[j];
        fit.ci95[j] = (v - (v - lo) * s, v + (hi - v) * s);
    }
    fit.covariance *= factor;
}

/// The correlation of parameters `a` and `b` (by name) in a fit's covariance, when both
/// were free.
pub fn correlation(fit: &OeReport, a: &str, b: &str) -> Option<f64> {
    let free: Vec<usize> = (0..fit.params.len()).filter(|&j| fit.free[j]).collect();
    let at = |n: &str| {
        let j = fit.param_names.iter().position(|m| m == n)?;
        free.iter().position(|&f| f == j)
    };
    let (i, j) = (at(a)?, at(b)?);
    let c = &fit.covariance;
    let r = c[(i, j)] / (c[(i, i)] * c[(j, j)]).sqrt();
    r.is_finite().then_some(r)
}

fn candidate(
    effect: &Arc<dyn Effect>,
    actuator: Option<&str>,
    stage: &Stage,
    ctx: &Context,
    original_valid: &[Experiment],
    settings: &FitSettings,
    screening: Option<&Screening>,
) -> Candidate {
    let t0 = Instant::now();
    let ctx = ctx.on(actuator);
    let outcome = match effect.applies(&ctx) {
        Err(why) => Outcome::NotApplicable(why),
        Ok(()) => match fit_candidate(effect, stage, &ctx, original_valid, settings, screening) {
            Ok(f) => Outcome::Fitted(Box::new(f)),
            Err(e) => Outcome::Failed(e.to_string()),
        },
    };
    Candidate {
        effect: effect.name(),
        actuator: actuator.map(str::to_string),
        outcome,
        seconds: t0.elapsed().as_secs_f64(),
    }
}

/// The prior start of a candidate (see [`FitSettings::prior`]): the model's own coefficients
/// at their start values, the accepted effects and the command timing at the stage's fit.
fn prior_start(settings: &FitSettings, stage: &Stage, specs: &[ParamSpec]) -> Option<Vec<f64>> {
    let (names, values) = settings.prior?;
    let merged_names: Vec<String> = names
        .iter()
        .chain(&stage.fit.param_names)
        .cloned()
        .collect();
    let merged: Vec<f64> = values.iter().chain(&stage.fit.params).copied().collect();
    Some(by_name(specs, &merged_names, &merged))
}

/// The best (lowest-cost) successful fit of `model` from each start, or the last error.
fn best_fit(
    model: &dyn OeModel,
    train: &[Experiment],
    tries: Vec<(Vec<f64>, &OeParams)>,
) -> Result<OeReport> {
    let mut best: Option<OeReport> = None;
    let mut last_err = None;
    for (start, o) in tries {
        match oe::fit(model, train, &start, o.clone()) {
            Ok(f) if f.cost.is_finite() && best.as_ref().is_none_or(|b| f.cost < b.cost) => {
                best = Some(f)
            }
            Ok(_) => {}
            Err(e) => last_err = Some(e),
        }
    }
    best.ok_or_else(|| {
        last_err.unwrap_or(Error::TooFewSamples {
            samples: 0,
            params: 1,
        })
    })
}

fn fit_candidate(
    effect: &Arc<dyn Effect>,
    stage: &Stage,
    ctx: &Context,
    original_valid: &[Experiment],
    settings: &FitSettings,
    screening: Option<&Screening>,
) -> Result<Fitted> {
    let (chain, own_idx, base) = prepare(effect, stage, ctx)?;
    let model = chain.model().clone();
    let specs = model.params();
    let control = &settings.oe.step_control;
    let oe_params = settings.oe_params(&*model, chain.fixed());
    // For second opinions (a restart, another start of an implausible fit): a shorter fit.
    let short = OeParams {
        max_iterations: oe_params.max_iterations.min(15),
        ..oe_params.clone()
    };
    let with_own = |base: &[f64], own: &[f64]| with_own(base, &own_idx, own);
    // Parameters the data measures without the model start, and stay, at that measurement.
    let measured = effect.held(ctx).filter(|h| h.len() == own_idx.len());
    let starts = match &measured {
        Some(h) => vec![h.iter().map(|v| v.0).collect()],
        None => effect.starts(ctx),
    };
    // This candidate's fit of the previous round, the accepted effect at the stage's fit.
    let label = Label::new(effect.name(), ctx.actuator);
    let earlier: Option<Vec<f64>> = stage.earlier.iter().find(|e| e.0 == label).map(|e| {
        let names: Vec<String> = e.1.iter().chain(&stage.fit.param_names).cloned().collect();
        let values: Vec<f64> = e.2.iter().chain(&stage.fit.params).copied().collect();
        by_name(&specs, &names, &values)
    });
    let (fit, train, profiled) = match effect.profile(ctx) {
        None => {
            // Every start: the effect's own values on the current fit's parameters, then on
            // the restart (shorter), then the effect's full start.
            let mut tries: Vec<(Vec<f64>, &OeParams)> = starts
                .iter()
                .map(|s| (with_own(&base, s), &oe_params))
                .collect();
            if let Some((names, values)) = &stage.restart {
                let r = by_name(&specs, names, values);
                tries.extend(starts.iter().map(|s| (with_own(&r, s), &short)));
            }
            if let Some(full) = effect.full_start(ctx)
                && full.len() == specs.len()
                && full.iter().all(|v| v.is_finite())
            {
                tries.push((full, &oe_params));
            }
            if let Some(e) = &earlier {
                tries.push((e.clone(), &oe_params));
            }
            // A stage that is itself implausible is a poor start: the prior start too.
            if !stage.plausibility.passed
                && let Some(p) = prior_start(settings, stage, &specs)
            {
                tries.extend(starts.iter().map(|s| (with_own(&p, s), &oe_params)));
            }
            let fit = best_fit(&*model, &stage.train, tries)?;
            (fit, stage.train.clone(), None)
        }
        Some(grid) => {
            let own_at = |g: f64| profiled_own(&starts, g);
            let data_at = |g: f64| profiled_data(effect, &*model, stage, ctx, &own_at(g));
            let prob = ProfileProblem {
                model: &*model,
                index: own_idx[0],
                grid,
                start: with_own(&base, &own_at(0.0)),
                oe: oe_params.clone(),
                inflation: 1.0,
                at_zero: Some(stage.fit.cost),
                scan: screening.map(|s| s.scan.clone()).filter(|s| !s.is_empty()),
                earlier: earlier.map(|e| (e[own_idx[0]], e)),
            };
            let mut prof = profile::search(&prob, &data_at)?;
            let inflation = residual_inflation(&*model, &prof.fit, &prof.data, control);
            prof.set_interval(inflation);
            let mut fit = prof.fit;
            inflate(&mut fit, inflation);
            // The other parameters carry the profiled one's uncertainty along the valley:
            // var(theta_j) += (d theta_j / d g)^2 var(g).
            if let Some(slope) = &prof.slope {
                let tq = oe::student_t_975((fit.n_residuals - fit.n_unknowns).max(1) as f64);
                for j in 0..fit.params.len() {
                    if fit.free[j] && slope[j].is_finite() {
                        let se = fit.std_errors[j].hypot(slope[j] * prof.std_error);
                        fit.std_errors[j] = se;
                        fit.ci95[j] = (fit.params[j] - tq * se, fit.params[j] + tq * se);
                    }
                }
            }
            let extra = (prof.interval, prof.std_error, prof.curve);
            (fit, prof.data, Some(extra))
        }
    };
    let mut fit = fit;
    let mut plaus = plausibility::check(
        settings.base,
        &model,
        &fit.params,
        &fit.std_errors,
        &train,
        settings.reference,
    );
    if !plaus.passed && profiled.is_none() {
        // Other starts: the nominal fit's parameters (before any accepted effect) and the
        // restart, with each of the effect's starts; the plausible fit of least cost wins.
        let nominal = by_name(&specs, settings.nominal.0, settings.nominal.1);
        let mut tries: Vec<Vec<f64>> = starts.iter().map(|s| with_own(&nominal, s)).collect();
        if let Some((names, values)) = &stage.restart {
            let r = by_name(&specs, names, values);
            tries.extend(starts.iter().map(|s| with_own(&r, s)));
        }
        // The prior start: the model's own coefficients at their start values, the accepted
        // effects and the command timing at the current fit's.
        // (Not for a model that is costly to integrate whose stage is plausible: there the
        // prior start is the vehicle file the nominal fit started from.)
        if stage.plausibility.passed
            && !settings.screen
            && let Some(p) = prior_start(settings, stage, &specs)
        {
            tries.extend(starts.iter().map(|s| with_own(&p, s)));
        }
        for start in tries {
            let Ok(f) = oe::fit(&*model, &train, &start, short.clone()) else {
                continue;
            };
            let p = plausibility::check(
                settings.base,
                &model,
                &f.params,
                &f.std_errors,
                &train,
                settings.reference,
            );
            if p.passed && (!plaus.passed || f.cost < fit.cost) {
                fit = f;
                plaus = p;
            }
        }
    }
    // Standard errors and intervals that hold for coloured residuals (a model error, command
    // timing): the Gauss-Newton covariance times the residual's long-run variance factor. A
    // profiled parameter got its factor in its interval above.
    if profiled.is_none() {
        let factor = residual_inflation(&*model, &fit, &train, control);
        inflate(&mut fit, factor);
    }
    let mut own: Vec<(String, f64, f64)> = own_idx
        .iter()
        .map(|&j| (specs[j].name.clone(), fit.params[j], fit.std_errors[j]))
        .collect();
    let mut intervals: Vec<(f64, f64)> = own_idx.iter().map(|&j| fit.ci95[j]).collect();
    let mut curve = Vec::new();
    if let Some((iv, se, c)) = profiled {
        own[0].2 = se;
        intervals[0] = iv;
        curve = c;
    }
    if let Some(h) = &measured {
        let tq = oe::student_t_975((fit.n_residuals - fit.n_unknowns).max(1) as f64);
        for (k, &j) in own_idx.iter().enumerate() {
            let (v, se) = (fit.params[j], h[k].1);
            own[k].2 = se;
            intervals[k] = (v - tq * se, v + tq * se);
            fit.std_errors[j] = se;
            fit.ci95[j] = intervals[k];
        }
    }
    let valid = chain.transform(original_valid, &fit.params)?;
    let held = held_out(&*model, &fit.params, &valid, settings.sigma, control)?;
    let gain = round_gain(&stage.held.fit_percent, &held.fit_percent);
    let cost_reduction = 1.0 - held.cost / stage.held.cost;
    let n_prof = chain.fixed().len();
    let delta_bic = bic(&fit, n_prof) - stage.bic();
    let delta_aic = aic(&fit, n_prof) - aic(&stage.fit, stage.chain.fixed().len());
    let cand_ctx = Context {
        train: &train,
        ..*ctx
    };
    let signature = effect.signature(
        &cand_ctx,
        &CandidateFit {
            model: &model,
            own: &own,
            report: &fit,
            train: &train,
        },
    );
    let description = effect.describe(ctx, &own);
    let th = settings.thresholds;
    let mut failed = Vec::new();
    if !plaus.passed {
        failed.push(format!("implausible: {}", plaus.problems.join("; ")));
    }
    if th.require_signature && !signature.passed {
        failed.push("no signature in the data".to_string());
    }
    // Parameters measured without the model (`measured`): the evidence is the measurement
    // (the signature), and the fit must only not contradict it. Other effects in the model
    // can stand in for it (a sway force and a rudder offset for a yaw-rate bias), so it need
    // not improve the fit: the held-out cost may not rise by the threshold, nor the training
    // cost by the BIC threshold's evidence (beyond the parameters' own `ln m` each).
    if measured.is_some() {
        if cost_reduction < -th.min_cost_reduction {
            failed.push(format!(
                "held-out cost {:+.1}% with the measured value (at most +{:.1}%)",
                -100.0 * cost_reduction,
                100.0 * th.min_cost_reduction
            ));
        }
    } else {
        if cost_reduction < th.min_cost_reduction {
            failed.push(format!(
                "held-out cost {:+.1}% (needs <= {:.1}%)",
                -100.0 * cost_reduction,
                -100.0 * th.min_cost_reduction
            ));
        }
        let best_gain = gain.iter().map(|g| g.1).fold(f64::NEG_INFINITY, f64::max);
        if !(best_gain >= th.min_gain_pp) {
            failed.push(format!(
                "best held-out gain {best_gain:+.2} pp (needs >= {:.2} pp)",
                th.min_gain_pp
            ));
        }
    }
    if let Some((c, g)) = gain.iter().find(|g| g.1 < -th.max_loss_pp) {
        failed.push(format!(
            "{c} loses {:.2} pp held-out (at most {:.2} pp)",
            -g, th.max_loss_pp
        ));
    }
    if measured.is_some() {
        let rise = delta_bic - own_idx.len() as f64 * (fit.n_residuals as f64).ln();
        if !(rise <= -th.max_delta_bic) {
            failed.push(format!(
                "training fit worse by {rise:+.1} in BIC units with the measured value (at most {:+.1})",
                -th.max_delta_bic
            ));
        }
    } else if !(delta_bic <= th.max_delta_bic) {
        failed.push(format!(
            "BIC {delta_bic:+.1} (needs <= {:.1})",
            th.max_delta_bic
        ));
    }
    let fit_percent = held.fit_percent.clone();
    Ok(Fitted {
        own,
        intervals,
        description,
        fit_percent,
        gain,
        cost_reduction,
        delta_bic,
        delta_aic,
        signature,
        plausibility: plaus.clone(),
        significant: failed.is_empty(),
        held: measured.is_some(),
        failed,
        profile: curve,
        stage: Stage {
            chain,
            fit,
            train,
            valid,
            held,
            restart: None,
            earlier: Vec::new(),
            plausibility: plaus,
        },
    })
}

/// The stage without its accepted effect `label`, re-fitted (every other parameter from the
/// stage's fit; profiled and measured ones held), on the original data `train` and
/// `original_valid` (before any transform). `None` when the fit fails.
pub fn without(
    stage: &Stage,
    label: &Label,
    ctx: &Context,
    train: &[Experiment],
    original_valid: &[Experiment],
    settings: &FitSettings,
) -> Option<Stage> {
    let chain = stage.chain.without(label, ctx).ok()?;
    let model = chain.model().clone();
    let specs = model.params();
    let control = &settings.oe.step_control;
    let start = by_name(&specs, &stage.fit.param_names, &stage.fit.params);
    let data = chain.transform(train, &start).ok()?;
    let oe_params = settings.oe_params(&*model, chain.fixed());
    let mut fit = oe::fit(&*model, &data, &start, oe_params).ok()?;
    let factor = residual_inflation(&*model, &fit, &data, control);
    inflate(&mut fit, factor);
    let valid = chain.transform(original_valid, &fit.params).ok()?;
    let held = held_out(&*model, &fit.params, &valid, settings.sigma, control).ok()?;
    let plausibility = plausibility::check(
        settings.base,
        &model,
        &fit.params,
        &fit.std_errors,
        &data,
        settings.reference,
    );
    Some(Stage {
        chain,
        fit,
        train: data,
        valid,
        held,
        restart: None,
        earlier: Vec::new(),
        plausibility,
    })
}

/// The stage with its profiled parameter `name` searched again over `grid` (all other
/// parameters re-fitted), on the original training data `train` (before any transform):
/// a nuisance that the nominal model estimated (the command timing) is re-estimated once
/// effects have been added; with the parameter's standard error and interval. `None` when
/// the search fails or does not lower the cost.
pub fn reprofile(
    stage: &Stage,
    name: &str,
    grid: Vec<f64>,
    train: &[Experiment],
    original_valid: &[Experiment],
    settings: &FitSettings,
) -> Option<(Stage, f64, (f64, f64))> {
    let model = stage.chain.model().clone();
    let index = stage.fit.param_names.iter().position(|n| n == name)?;
    let control = &settings.oe.step_control;
    let params_at = |g: f64| {
        let mut p = stage.fit.params.clone();
        p[index] = g;
        p
    };
    let data_at = |g: f64| stage.chain.transform(train, &params_at(g));
    let prob = ProfileProblem {
        model: &*model,
        index,
        grid,
        start: stage.fit.params.clone(),
        oe: settings.oe_params(&*model, stage.chain.fixed()),
        inflation: 1.0,
        at_zero: None,
        scan: None,
        earlier: None,
    };
    let mut prof = profile::search(&prob, &data_at).ok()?;
    if !(prof.fit.cost < stage.fit.cost) {
        return None;
    }
    let inflation = residual_inflation(&*model, &prof.fit, &prof.data, control);
    prof.set_interval(inflation);
    let mut fit = prof.fit;
    inflate(&mut fit, inflation);
    let valid = stage.chain.transform(original_valid, &fit.params).ok()?;
    let held = held_out(&*model, &fit.params, &valid, settings.sigma, control).ok()?;
    let stage = Stage {
        chain: stage.chain.clone(),
        fit,
        train: prof.data,
        valid,
        held,
        restart: stage.restart.clone(),
        earlier: stage.earlier.clone(),
        plausibility: stage.plausibility.clone(),
    };
    Some((stage, prof.std_error, prof.interval))
}
