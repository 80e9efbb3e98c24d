//! Command timing: when the commands are logged only in the state rows, a switch of a
//! command is known only to within the sample interval before the row that first shows it.
//! A simulation that switches at the row assumes the latest instant; with jittered sampling
//! (a row late or early against the controller's clock) that is a random lateness of up to
//! one interval, which a fit turns into biased coefficients (slower dynamics, weaker rudder).
//!
//! The switch instants are made part of the fit: each switch is placed at the fraction
//! `phi_cmd` of its interval before its row, `s = t_k - phi_cmd (t_k - t_(k-1))`, with
//! `phi_cmd` in `[0, 0.95]` found by a profile search of the nominal model (exact
//! simulations, the other parameters re-fitted). `phi_cmd = 0` is a controller that acts at
//! the sample instants; `0.5` the unbiased choice when switches fall anywhere in their
//! intervals. It is realised on the data like a dead time: a sample with missing outputs
//! and the new commands is inserted at each placed switch.
//!
//! One phase is right on average, not for each switch: a controller on its own clock with
//! rows jittered about it puts a switch just before its row or just after the previous one.
//! The reported fits therefore place each switch at its own phase ([`fit_each`], kept as
//! [`Deviations`] from `phi_cmd`), fitted from the outputs between it and the next switch.
//!
//! Not an effect of FORMATS.md: it is part of the nominal model of a diagnosis (its
//! parameter `phi_cmd` is listed with the nominal parameters), and the symptoms say what was
//! detected and fitted.

use super::effect::{CandidateFit, Context, Effect, Signature};
use super::wrap::{DynModel, Extension, Names, Wrapped};
use crate::data::Experiment;
use crate::error::Result;
use crate::model::{OeModel, ParamSpec};
use crate::sim;
use auv_core::integrate::StepControl;
use std::sync::Arc;

/// The pseudo-effect's name.
pub const NAME: &str = "command_timing";

/// The name of the switch-phase parameter.
pub const PHASE: &str = "phi_cmd";

/// Largest phase: a switch placed on the previous row would contradict its logged command.
pub const MAX_PHASE: f64 = 0.95;

/// What the data says about the timing of its command switches.
#[derive(Debug, Clone, PartialEq)]
pub struct Switches {
    /// Number of switches that appear in rows with measured outputs.
    pub in_state_rows: usize,
    /// Number of switches in rows without any measured output (a separate command stream).
    pub in_command_rows: usize,
    /// Median and largest interval before a switch row, s.
    pub median_interval_secs: f64,
    /// Largest interval before a switch row, s.
    pub max_interval_secs: f64,
}

impl Switches {
    /// True when the switch instants are uncertain: most switches sit in state rows.
    pub fn uncertain(&self) -> bool {
        self.in_state_rows >= 5 && self.in_state_rows >= 2 * self.in_command_rows
    }

    /// The symptom sentence.
    pub fn sentence(&self) -> String {
        format!(
            "commands are logged in the state rows: each of {} switches is known only to within the sample interval before it (median {:.2} s, up to {:.2} s)",
            self.in_state_rows, self.median_interval_secs, self.max_interval_secs
        )
    }
}

/// The switches of `inputs` in `data`, and where they appear.
pub fn switches(data: &[Experiment], inputs: &[String], outputs: &[String]) -> Switches {
    let (mut in_state, mut in_cmd) = (0, 0);
    let mut gaps = Vec::new();
    for e in data {
        let t = e.t();
        let cols: Vec<&[f64]> = inputs.iter().filter_map(|n| e.channel(n)).collect();
        let outs: Vec<&[f64]> = outputs.iter().filter_map(|n| e.channel(n)).collect();
        for k in 1..t.len() {
            let changed = cols
                .iter()
                .any(|c| c[k].is_finite() && c[k - 1].is_finite() && c[k] != c[k - 1]);
            if !changed {
                continue;
            }
            if outs.iter().any(|o| o[k].is_finite()) {
                in_state += 1;
                gaps.push(t[k] - t[k - 1]);
            } else {
                in_cmd += 1;
            }
        }
    }
    gaps.sort_by(f64::total_cmp);
    Switches {
        in_state_rows: in_state,
        in_command_rows: in_cmd,
        median_interval_secs: gaps.get(gaps.len() / 2).copied().unwrap_or(0.0),
        max_interval_secs: gaps.last().copied().unwrap_or(0.0),
    }
}

/// The experiment with every switch of `inputs` moved to the fraction `phase` of its
/// interval before its row: a sample with the new commands (every other channel missing) is
/// inserted there.
pub fn place_switches(exp: &Experiment, inputs: &[String], phase: f64) -> Result<Experiment> {
    if phase <= 0.0 {
        return Ok(exp.clone());
    }
    let phase = phase.min(MAX_PHASE);
    place_each(exp, inputs, |_| phase)
}

/// The experiment with the switch of row `k` moved to the fraction `phase(k)` of its
/// interval before its row (none moved where it is zero or less).
fn place_each(
    exp: &Experiment,
    inputs: &[String],
    phase: impl Fn(usize) -> f64,
) -> Result<Experiment> {
    let t = exp.t();
    if t.len() < 2 {
        return Ok(exp.clone());
    }
    let cols: Vec<(usize, Vec<f64>)> = exp
        .channels()
        .iter()
        .enumerate()
        .filter(|(_, c)| inputs.contains(&c.name))
        .map(|(i, c)| Ok((i, exp.held_input(&exp.name, &c.name)?)))
        .collect::<Result<_>>()?;
    let mut times = Vec::with_capacity(t.len() + t.len() / 4);
    // Each new row: (k, true) the original row k, (k, false) the inserted switch of row k.
    let mut rows: Vec<(usize, bool)> = Vec::with_capacity(times.capacity());
    times.push(t[0]);
    rows.push((0, true));
    for k in 1..t.len() {
        let changed = cols.iter().any(|(_, c)| c[k] != c[k - 1]);
        let phi = phase(k);
        if changed && phi > 0.0 {
            let s = t[k] - phi * (t[k] - t[k - 1]);
            if s > t[k - 1] && s < t[k] {
                times.push(s);
                rows.push((k, false));
            }
        }
        times.push(t[k]);
        rows.push((k, true));
    }
    if rows.len() == t.len() {
        return Ok(exp.clone());
    }
    let mut out = Experiment::new(exp.name.clone(), times)?;
    for (i, ch) in exp.channels().iter().enumerate() {
        let held = cols.iter().find(|(j, _)| *j == i).map(|(_, c)| c);
        let values: Vec<f64> = rows
            .iter()
            .map(|&(k, original)| match (original, held) {
                (true, _) => ch.values[k],
                (false, Some(c)) => c[k],
                (false, None) => f64::NAN,
            })
            .collect();
        out.insert(ch.name.clone(), values)?;
    }
    Ok(out)
}

/// Largest phase of a single switch: just after the previous row (which shows the old
/// command). A controller on its own clock with rows jittered about it puts a switch either
/// just before its row or just after the previous one.
pub const MAX_EACH: f64 = 0.99;

/// Most rows after a switch whose outputs place it (fewer when the next switch comes
/// sooner): 8 rows, 4 s at 2 Hz, about three of the slowest steering time constant (1.6 s).
const WINDOW_ROWS: usize = 8;

/// Each switch's own deviation from a common phase (`ExpKey`: the experiment it belongs to;
/// per row, zero where there is no switch).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Deviations(Vec<(ExpKey, Vec<f64>)>);

/// An experiment, by name, length and the bits of its first and last time.
#[derive(Debug, Clone, PartialEq, Eq)]
struct ExpKey(String, usize, u64, u64);

impl ExpKey {
    fn of(e: &Experiment) -> Self {
        let t = e.t();
        let bits = |v: Option<&f64>| v.map_or(0, |v| v.to_bits());
        Self(e.name.clone(), t.len(), bits(t.first()), bits(t.last()))
    }
}

impl Deviations {
    /// The deviations of `exp`'s rows, if fitted.
    fn of(&self, exp: &Experiment) -> Option<&[f64]> {
        let key = ExpKey::of(exp);
        self.0.iter().find(|(k, _)| *k == key).map(|(_, d)| &d[..])
    }

    /// Adds `exp`'s deviations.
    pub fn insert(&mut self, exp: &Experiment, rows: Vec<f64>) {
        let key = ExpKey::of(exp);
        self.0.retain(|(k, _)| *k != key);
        self.0.push((key, rows));
    }

    /// Every switch's phase `common + deviation` (of every experiment), for the symptoms.
    pub fn phases(&self, common: f64) -> Vec<f64> {
        self.0
            .iter()
            .flat_map(|(_, d)| d.iter().filter(|v| **v != 0.0).map(move |v| common + v))
            .collect()
    }
}

/// The symptom for the switches of `which` fit placed each at its own phase (`phases`):
/// their quartiles.
pub fn each_sentence(which: &str, mut phases: Vec<f64>) -> String {
    phases.sort_by(f64::total_cmp);
    let q = |f: f64| {
        let k = ((phases.len().max(1) - 1) as f64 * f).round() as usize;
        phases.get(k).copied().unwrap_or(f64::NAN)
    };
    format!(
        "the {which} fit places each command switch at its own phase, fitted from the outputs after it (quartiles {:.2}, {:.2}, {:.2} of the interval)",
        q(0.25),
        q(0.5),
        q(0.75)
    )
}

/// The rows where a command of `inputs` switches.
fn switch_rows(exp: &Experiment, inputs: &[String]) -> Result<Vec<usize>> {
    let held: Vec<Vec<f64>> = inputs
        .iter()
        .filter(|c| exp.channel(c).is_some())
        .map(|c| exp.held_input(&exp.name, c))
        .collect::<Result<_>>()?;
    Ok((1..exp.len())
        .filter(|&k| held.iter().any(|c| c[k] != c[k - 1]))
        .collect())
}

/// Each switch's own phase in `exp`, as its deviation from `common` per row, fitted in one
/// pass forward in time: from the state the model `model` at `p` (simulated from `x0` with
/// the switches placed so far) has at the row before a switch, the rows up to the next
/// switch are simulated with this switch at each phase of a grid (0.05 apart, up to
/// [`MAX_EACH`]); the phase with the smallest weighted squared error over the first
/// [`WINDOW_ROWS`] of them (weights `1 / sigma^2` per output, `sigma` in the model's output
/// order) is kept, and its simulation carries the state to the next switch. Only the rows
/// before the next switch place a switch: later ones depend on the later switch as well. A
/// phase whose simulation fails is passed over; an error when no phase of a switch simulates
/// (the reported fit then keeps the common phase).
#[allow(clippy::too_many_arguments)]
pub fn fit_each(
    model: &dyn OeModel,
    p: &[f64],
    x0: &[f64],
    exp: &Experiment,
    inputs: &[String],
    sigma: &[f64],
    common: f64,
    control: &StepControl,
) -> Result<Vec<f64>> {
    let n = exp.len();
    let rows = switch_rows(exp, inputs)?;
    let mut dev = vec![0.0; n];
    let Some(&first) = rows.first() else {
        return Ok(dev);
    };
    let outputs: Vec<(usize, String, f64)> = model
        .outputs()
        .into_iter()
        .enumerate()
        .filter_map(|(c, name)| {
            let w = sigma.get(c).filter(|s| **s > 0.0).map(|s| 1.0 / (s * s))?;
            exp.channel(&name)?;
            Some((c, name, w))
        })
        .collect();
    let mut grid: Vec<f64> = (0..20).map(|i| i as f64 * 0.05).collect();
    grid.push(MAX_EACH);
    // The state at the row before the first switch.
    let lead = sim::simulate(model, &exp.slice(0..first), p, x0, &[], control)?;
    let mut x = lead.x[(first - 1) * lead.nx..first * lead.nx].to_vec();
    for (i, &k) in rows.iter().enumerate() {
        let next = rows.get(i + 1).copied().unwrap_or(n);
        let sub = exp.slice(k - 1..next);
        let mut best: Option<(f64, f64, Vec<f64>)> = None;
        for g in grid.iter().copied().chain(std::iter::once(common)) {
            let win = place_each(&sub, inputs, |j| if j == 1 { g } else { 0.0 })?;
            let Ok(s) = sim::simulate(model, &win, p, &x, &[], control) else {
                continue;
            };
            let inserted = win.len() - sub.len();
            let mut cost = 0.0;
            for (c, name, w) in &outputs {
                let Some(y) = win.channel(name) else {
                    continue;
                };
                for (r, yr) in y.iter().enumerate().take(1 + inserted + WINDOW_ROWS) {
                    if yr.is_finite() {
                        let e = yr - s.y[r * s.ny + c];
                        cost += w * e * e;
                    }
                }
            }
            let last = s.x[(win.len() - 1) * s.nx..].to_vec();
            if cost.is_finite() && best.as_ref().is_none_or(|b| cost < b.0) {
                best = Some((cost, g, last));
            }
        }
        let Some((_, phase, last)) = best else {
            return Err(crate::error::Error::NonFiniteCost { iteration: 0 });
        };
        if last.iter().any(|v| !v.is_finite()) {
            return Err(crate::error::Error::NonFiniteCost { iteration: 0 });
        }
        dev[k] = phase - common;
        x = last;
    }
    Ok(dev)
}

/// The command-timing pseudo-effect of the nominal model (see the module documentation).
#[derive(Debug, Clone, Default)]
pub struct CommandTiming {
    /// The commands whose switches are placed.
    pub inputs: Vec<String>,
    /// Each switch's own deviation from the common phase, where fitted ([`fit_each`]).
    pub each: Arc<Deviations>,
}

struct OnData;

impl Extension for OnData {
    fn affine(&self) -> bool {
        true
    }
}

impl Effect for CommandTiming {
    fn name(&self) -> &'static str {
        NAME
    }

    fn applies(&self, _ctx: &Context) -> std::result::Result<(), String> {
        if self.inputs.is_empty() {
            return Err("no commands vary".into());
        }
        Ok(())
    }

    fn extend(&self, inner: DynModel, _ctx: &Context) -> Result<DynModel> {
        let names = Names::of(&*inner, self.name(), vec![ParamSpec::free(PHASE, 0.0)]);
        Ok(Wrapped::wrap(inner, names, OnData))
    }

    fn starts(&self, _ctx: &Context) -> Vec<Vec<f64>> {
        vec![vec![0.0]]
    }

    fn profile(&self, ctx: &Context) -> Option<Vec<f64>> {
        // Exactly simulated models afford a fine grid; integrated ones a coarse one (the
        // parabola through the best three refines it).
        let h = if ctx.model.is_affine() { 0.05 } else { 0.25 };
        let n = (MAX_PHASE / h).floor() as usize;
        Some((1..=n).map(|k| k as f64 * h).collect())
    }

    fn transform(
        &self,
        _model: &dyn OeModel,
        exp: &Experiment,
        own: &[f64],
        _actuator: Option<&str>,
    ) -> Result<Experiment> {
        match self.each.of(exp) {
            Some(dev) => place_each(exp, &self.inputs, |k| {
                if dev[k] == 0.0 {
                    own[0].min(MAX_PHASE)
                } else {
                    (own[0] + dev[k]).clamp(0.0, MAX_EACH)
                }
            }),
            None => place_switches(exp, &self.inputs, own[0]),
        }
    }

    fn signature(&self, _ctx: &Context, fit: &CandidateFit) -> Signature {
        let (_, phi, se) = &fit.own[0];
        Signature::new(
            *phi > 2.0 * se,
            format!("switch phase {phi:.2} of the interval (se {se:.2})"),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn switches_are_placed_inside_their_intervals() {
        let e = Experiment::new("e", vec![0.0, 1.0, 2.0, 3.0])
            .unwrap()
            .with("v", vec![0.1, 0.2, 0.3, 0.4])
            .unwrap()
            .with("delta_r", vec![0.0, 0.0, 1.0, 1.0])
            .unwrap();
        let inputs = vec!["delta_r".to_string()];
        let sw = switches(std::slice::from_ref(&e), &inputs, &["v".to_string()]);
        assert_eq!((sw.in_state_rows, sw.in_command_rows), (1, 0));
        let p = place_switches(&e, &inputs, 0.5).unwrap();
        assert_eq!(p.t(), &[0.0, 1.0, 1.5, 2.0, 3.0]);
        assert_eq!(p.channel("delta_r").unwrap(), &[0.0, 0.0, 1.0, 1.0, 1.0]);
        let v = p.channel("v").unwrap();
        assert!(v[2].is_nan() && v[3] == 0.3);
        // Phase zero: the data as logged.
        assert_eq!(place_switches(&e, &inputs, 0.0).unwrap().t(), e.t());
    }

    /// Noise-free steering data (issue 13's time constants of about 1 s, 2 Hz rows), the
    /// rudder switching every fourth row at 0.1, 0.5 or 0.9 of the interval before its row:
    /// with the true model every switch's phase is found to within half the grid's 0.05.
    #[test]
    fn each_switch_phase_is_found_from_the_outputs_after_it() {
        use crate::models::NamedModel;
        use crate::test_models::{SplitMix64, reference_steering};
        let n = 240;
        let t: Vec<f64> = (0..n).map(|k| 0.5 * k as f64).collect();
        let mut rng = SplitMix64::new(7);
        let (mut cmd, mut truth) = (vec![0.0; n], vec![0.0; n]);
        let mut level = 0.0;
        for k in 1..n {
            if k % 4 == 0 {
                level = rng.range(-0.2, 0.2);
                truth[k] = [0.1, 0.5, 0.9][(k / 4) % 3];
            }
            cmd[k] = level;
        }
        let zeros = vec![0.0; n];
        let mut logged = Experiment::new("e", t)
            .unwrap()
            .with("delta_r", cmd)
            .unwrap();
        for c in ["v", "r", "psi"] {
            logged.insert(c, zeros.clone()).unwrap();
        }
        let model =
            NamedModel::by_name("steering", std::slice::from_ref(&logged), Some(1.5)).unwrap();
        let s = reference_steering();
        let p: Vec<f64> = model
            .params()
            .iter()
            .map(|q| match q.name.as_str() {
                "a11" => s.a11,
                "a12" => s.a12,
                "a21" => s.a21,
                "a22" => s.a22,
                "b1" => s.b1,
                "b2" => s.b2,
                _ => q.value,
            })
            .collect();
        let inputs = vec!["delta_r".to_string()];
        let control = sim::default_step_control();
        let x0 = vec![0.0; model.states().len()];
        let placed = place_each(&logged, &inputs, |k| truth[k]).unwrap();
        let run = sim::simulate(&model, &placed, &p, &x0, &[], &control).unwrap();
        for (c, name) in model.outputs().iter().enumerate() {
            let y: Vec<f64> = logged
                .t()
                .iter()
                .map(|tk| run.y[placed.t().partition_point(|s| s < tk) * run.ny + c])
                .collect();
            logged.insert(name.clone(), y).unwrap();
        }
        let sigma = [0.01, 0.002, 0.003];
        let dev = fit_each(&model, &p, &x0, &logged, &inputs, &sigma, 0.5, &control).unwrap();
        for k in (4..n).step_by(4) {
            let phase = 0.5 + dev[k];
            assert!(
                (phase - truth[k]).abs() <= 0.026,
                "row {k}: {phase} for {}",
                truth[k]
            );
        }
        assert!((1..n).filter(|k| k % 4 != 0).all(|k| dev[k] == 0.0));
    }
}
