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
//! Not an effect of FORMATS.md: it is part of the nominal model of a diagnosis (its
//! parameter `phi_cmd` is listed with the nominal parameters), and the symptoms say what was
//! detected and fitted.

use super::effect::{CandidateFit, Context, Effect, Signature};
use super::wrap::{DynModel, Extension, Names, Wrapped};
use crate::data::Experiment;
use crate::error::Result;
use crate::model::{OeModel, ParamSpec};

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
    let t = exp.t();
    if phase <= 0.0 || t.len() < 2 {
        return Ok(exp.clone());
    }
    let cols: Vec<(usize, Vec<f64>)> = exp
        .channels()
        .iter()
        .enumerate()
        .filter(|(_, c)| inputs.contains(&c.name))
        .map(|(i, c)| Ok((i, exp.held_input(&exp.name, &c.name)?)))
        .collect::<Result<_>>()?;
    let phase = phase.min(MAX_PHASE);
    let mut times = Vec::with_capacity(t.len() + t.len() / 4);
    // Each new row: Some(k) an original row, None(k) an inserted switch of row k.
    let mut rows: Vec<(usize, bool)> = Vec::with_capacity(times.capacity());
    times.push(t[0]);
    rows.push((0, true));
    for k in 1..t.len() {
        let changed = cols.iter().any(|(_, c)| c[k] != c[k - 1]);
        if changed {
            let s = t[k] - phase * (t[k] - t[k - 1]);
            if s > t[k - 1] && s < t[k] {
                times.push(s);
                rows.push((k, false));
            }
        }
        times.push(t[k]);
        rows.push((k, true));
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

/// The command-timing pseudo-effect of the nominal model (see the module documentation).
#[derive(Debug, Clone, Default)]
pub struct CommandTiming {
    /// The commands whose switches are placed.
    pub inputs: Vec<String>,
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
        place_switches(exp, &self.inputs, own[0])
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
}
