//! `actuator_delay`: dead time between the logged command and the actuation (a servo's
//! transport delay, or a clock offset between the command log and the sensors). The model
//! sees `delta(t - tau_d)`.
//!
//! A dead time moves the switching instants of a held command, so the output is not
//! differentiable in `tau_d` by dual numbers through a zero-order-hold table. It is
//! realised on the data instead: the command column is shifted by `tau_d` and a sample (with
//! missing outputs) is inserted at every shifted switching instant, so the simulation still
//! switches exactly there. `tau_d` is found by a global profile search
//! ([`crate::diagnose::profile`]): the whole range from 0 to [`MAX_DELAY_SECS`] is scanned
//! with exact simulations, the other parameters re-fitted at each delay (continued from the
//! neighbouring delay), and the best grid point refined by a parabola through exact fits.
//! The interval of `tau_d` comes from the profile itself (where the cost rises by the 95%
//! chi-square quantile times the noise scale), so it is never "infinite standard errors".
//! A local search from a Pade approximant, as before, lands on the wrong minimum when the
//! delay is long against the dynamics (1.5 s against 1 s time constants).
//!
//! A candidate for each actuator input the data excites. A first-order actuator lag is a
//! different effect (`actuator_lag`); both can be found in one record, and the held-out cost
//! tells which one the data shows.
//!
//! Parameter `tau_d_<input>` (s). Signature: `tau_d` is at least 0.05 s and its profile
//! interval excludes zero.

use crate::data::Experiment;
use crate::diagnose::effect::{CandidateFit, Context, Effect, Signature, fmt_num};
use crate::diagnose::words::actuator_words;
use crate::diagnose::wrap::{DynModel, Extension, Names, Wrapped};
use crate::error::Result;
use crate::model::{OeModel, ParamSpec};

/// The `actuator_delay` effect.
#[derive(Debug, Clone, Copy, Default)]
pub struct ActuatorDelay;

/// The longest dead time searched, s.
pub const MAX_DELAY_SECS: f64 = 3.0;

/// The parameter that acts on the data only: the equations are the inner model's.
struct OnData;

impl Extension for OnData {
    fn affine(&self) -> bool {
        true
    }
}

/// The parameter name of the dead time of `input`.
pub fn delay_name(input: &str) -> String {
    format!("tau_d_{input}")
}

/// The profile grid: from the step (a twentieth of the median sample interval, at least
/// 0.02 s, at most 0.1 s) to [`MAX_DELAY_SECS`] or a tenth of the shortest record.
pub fn delay_grid(train: &[Experiment]) -> Vec<f64> {
    let mut dts: Vec<f64> = train
        .iter()
        .flat_map(|e| e.t().windows(2).map(|w| w[1] - w[0]).collect::<Vec<_>>())
        .filter(|d| *d > 0.0)
        .collect();
    dts.sort_by(f64::total_cmp);
    let dt = dts.get(dts.len() / 2).copied().unwrap_or(0.5);
    let h = (dt / 5.0).clamp(0.02, 0.1);
    let shortest = train
        .iter()
        .map(|e| e.duration_secs())
        .fold(f64::INFINITY, f64::min);
    let hi = MAX_DELAY_SECS.min(0.1 * shortest).max(h);
    let n = (hi / h).round() as usize;
    (1..=n).map(|k| k as f64 * h).collect()
}

/// The experiment with channel `input` delayed by `tau_secs`: the command at `t` is the
/// logged one at `t - tau` (held; the first value before the start), and a sample with every
/// other channel missing is inserted at each shifted switching instant.
pub fn delay_channel(exp: &Experiment, input: &str, tau_secs: f64) -> Result<Experiment> {
    let c = exp.held_input(&exp.name, input)?;
    let t = exp.t();
    if tau_secs == 0.0 || t.is_empty() {
        return Ok(exp.clone());
    }
    let (t0, t1) = (t[0], t[t.len() - 1]);
    let mut extra: Vec<f64> = (1..t.len())
        .filter(|&k| c[k] != c[k - 1])
        .map(|k| t[k] + tau_secs)
        .filter(|&s| s > t0 && s < t1)
        .collect();
    extra.sort_by(f64::total_cmp);
    // Merge, marking the original rows.
    let mut times = Vec::with_capacity(t.len() + extra.len());
    let mut orig = Vec::with_capacity(t.len() + extra.len());
    let (mut i, mut j) = (0, 0);
    let tol = 1e-9 * (1.0 + t1.abs());
    while i < t.len() || j < extra.len() {
        if j >= extra.len() || (i < t.len() && t[i] <= extra[j] + tol) {
            if j < extra.len() && (t[i] - extra[j]).abs() <= tol {
                j += 1;
            }
            times.push(t[i]);
            orig.push(Some(i));
            i += 1;
        } else {
            if times.last().is_none_or(|&l| extra[j] > l + tol) {
                times.push(extra[j]);
                orig.push(None);
            }
            j += 1;
        }
    }
    let mut out = Experiment::new(exp.name.clone(), times.clone())?;
    for ch in exp.channels() {
        let values: Vec<f64> = if ch.name == input {
            times
                .iter()
                .map(|&s| {
                    let q = s - tau_secs;
                    let k = t.partition_point(|&tk| tk <= q + tol);
                    c[k.saturating_sub(1)]
                })
                .collect()
        } else {
            orig.iter()
                .map(|o| o.map_or(f64::NAN, |k| ch.values[k]))
                .collect()
        };
        out.insert(ch.name.clone(), values)?;
    }
    Ok(out)
}

impl Effect for ActuatorDelay {
    fn name(&self) -> &'static str {
        "actuator_delay"
    }

    fn per_actuator(&self) -> bool {
        true
    }

    fn applies(&self, ctx: &Context) -> std::result::Result<(), String> {
        let name = ctx.actuator_name()?;
        if ctx.has_param(&delay_name(name)) {
            return Err("already in the model".into());
        }
        if !ctx.has_column(name) {
            return Err(format!("needs the command `{name}`"));
        }
        Ok(())
    }

    fn extend(&self, inner: DynModel, ctx: &Context) -> Result<DynModel> {
        ctx.actuator_in(&*inner)?;
        let name = ctx.actuator.unwrap_or_default();
        let names = Names::of(
            &*inner,
            self.name(),
            vec![ParamSpec::free(delay_name(name), 0.0)],
        );
        Ok(Wrapped::wrap(inner, names, OnData))
    }

    fn starts(&self, _ctx: &Context) -> Vec<Vec<f64>> {
        vec![vec![0.0]]
    }

    fn profile(&self, ctx: &Context) -> Option<Vec<f64>> {
        Some(delay_grid(ctx.train))
    }

    fn transform(
        &self,
        _model: &dyn OeModel,
        exp: &Experiment,
        own: &[f64],
        actuator: Option<&str>,
    ) -> Result<Experiment> {
        delay_channel(exp, actuator.unwrap_or_default(), own[0])
    }

    fn describe(&self, ctx: &Context, own: &[(String, f64, f64)]) -> String {
        format!(
            "{} dead time {} s",
            actuator_words(ctx.actuator.unwrap_or_default()),
            fmt_num(own[0].1)
        )
    }

    fn signature(&self, ctx: &Context, fit: &CandidateFit) -> Signature {
        let (_, tau, se) = &fit.own[0];
        let input = ctx.actuator.unwrap_or_default();
        let z = if *se > 0.0 {
            tau.abs() / se
        } else {
            f64::INFINITY
        };
        Signature::new(
            tau.abs() >= 0.05 && z > 3.0,
            format!(
                "the response follows the logged {input} {} s late (global profile minimum, {:.1} standard errors from zero)",
                fmt_num(tau.abs()),
                z
            ),
        )
    }
}
