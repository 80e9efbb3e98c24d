//! `sensor_bias`: a constant bias in a measured rate, in the measurement and not in the
//! dynamics: `r_measured = r + b_r` (steering; `q` with `theta` in diving, `p` with `phi`).
//! The angle integrates the true rate, so the bias breaks the kinematic consistency of the
//! two sensors, which the signature tests directly on the data:
//!
//! ```text
//! b_kin = ( integral of r_measured dt - (psi(t_end) - psi(t_start)) ) / (t_end - t_start)
//! ```
//!
//! The heading differences telescope, so `b_kin` is precise: its standard error is
//! `sqrt(2) sigma_psi / T` from the heading noise plus `sigma_r sqrt(dt / T)` from the rate
//! noise. A bias on the angle itself is not identifiable (the estimated initial angle takes
//! it), and one on a velocity without a position has no kinematic check, so neither is a
//! candidate.
//!
//! Parameter `b_<rate>` (rad/s), starts at the kinematic estimate. Signature: `|b_kin|` is
//! more than three standard errors from zero and the fitted bias agrees with it (within three
//! combined standard errors or 30%).

use crate::diagnose::effect::{CandidateFit, Context, Effect, Signature, fmt_num};
use crate::diagnose::symptoms::robust_noise_std as data_noise_std;
use crate::diagnose::wrap::{DynModel, Extension, Inner, Names, Wrapped, angle_of_rate};
use crate::error::{Error, Result};
use crate::model::{Equations, OeModel, ParamSpec};
use auv_core::Real;

/// The `sensor_bias` effect.
#[derive(Debug, Clone, Copy, Default)]
pub struct SensorBias;

struct Bias {
    /// The biased output and its state.
    output: usize,
    state: usize,
    rate: String,
}

impl Extension for Bias {
    #[inline(always)]
    fn output<T: Real>(&self, inner: &Inner<T>, x: &[T], u: &[T], own: &[T], y: &mut [T])
    where
        DynModel: Equations<T>,
    {
        inner.output(x, u, y);
        y[self.output] += own[0];
    }
    fn init(&self, first: &dyn Fn(&str) -> Option<f64>, own: &[f64], x0: &mut [f64]) {
        if let Some(r) = first(&self.rate) {
            x0[self.state] = r - own[0];
        }
    }
    fn affine(&self) -> bool {
        true
    }
}

/// The rate of the model that is a state and an output and has an angle (the angle need
/// only be in the data, for the kinematic check).
fn rate_pair(model: &dyn OeModel) -> Option<(String, &'static str)> {
    let states = model.states();
    let outputs = model.outputs();
    ["r", "q", "p"].into_iter().find_map(|rate| {
        let angle = angle_of_rate(rate)?;
        let ok = states.iter().any(|s| s == rate) && outputs.iter().any(|s| s == rate);
        ok.then(|| (rate.to_string(), angle))
    })
}

/// The kinematic bias estimate `(b_kin, standard error, seconds of data)` of `rate` against
/// `angle`, pooled over experiments (weighted by duration).
pub fn kinematic_bias(
    exps: &[crate::data::Experiment],
    rate: &str,
    angle: &str,
) -> Option<(f64, f64, f64)> {
    let (mut num, mut var, mut total) = (0.0, 0.0, 0.0);
    for e in exps {
        let (Some(r), Some(a)) = (e.channel(rate), e.channel(angle)) else {
            continue;
        };
        let t = e.t();
        let both: Vec<usize> = (0..t.len())
            .filter(|&k| r[k].is_finite() && a[k].is_finite())
            .collect();
        let (Some(&k0), Some(&k1)) = (both.first(), both.last()) else {
            continue;
        };
        let span = t[k1] - t[k0];
        if span <= 0.0 {
            continue;
        }
        let idx: Vec<usize> = (k0..=k1).filter(|&k| r[k].is_finite()).collect();
        let integral: f64 = idx
            .windows(2)
            .map(|w| 0.5 * (r[w[0]] + r[w[1]]) * (t[w[1]] - t[w[0]]))
            .sum();
        let b = (integral - (a[k1] - a[k0])) / span;
        let s_a = data_noise_std(t, a).unwrap_or(0.0);
        let s_r = data_noise_std(t, r).unwrap_or(0.0);
        let dt = span / idx.len().max(1) as f64;
        let v = 2.0 * s_a * s_a / (span * span) + s_r * s_r * dt / span;
        num += b * span;
        var += v * span * span;
        total += span;
    }
    (total > 0.0).then(|| (num / total, var.sqrt() / total, total))
}

impl Effect for SensorBias {
    fn name(&self) -> &'static str {
        "sensor_bias"
    }

    fn applies(&self, ctx: &Context) -> std::result::Result<(), String> {
        let (rate, angle) = rate_pair(&**ctx.model).ok_or("no measured rate with an angle")?;
        if !ctx.has_column(&rate) || !ctx.has_column(angle) {
            return Err(format!("needs both `{rate}` and `{angle}` in the data"));
        }
        if ctx.has_param(&format!("b_{rate}")) {
            return Err("already in the model".into());
        }
        Ok(())
    }

    fn extend(&self, inner: DynModel, _ctx: &Context) -> Result<DynModel> {
        let (rate, _) = rate_pair(&*inner).ok_or_else(|| Error::MissingColumn {
            model: inner.name(),
            column: "a rate with its angle".into(),
        })?;
        let names = Names::of(
            &*inner,
            self.name(),
            vec![ParamSpec::free(format!("b_{rate}"), 0.0)],
        );
        let missing = || Error::MissingColumn {
            model: names.name.clone(),
            column: rate.clone(),
        };
        let output = names.output(&rate).ok_or_else(missing)?;
        let state = names.state(&rate).ok_or_else(missing)?;
        Ok(Wrapped::wrap(
            inner,
            names,
            Bias {
                output,
                state,
                rate,
            },
        ))
    }

    fn starts(&self, ctx: &Context) -> Vec<Vec<f64>> {
        let b = rate_pair(&**ctx.model)
            .and_then(|(r, a)| kinematic_bias(ctx.train, &r, a))
            .map(|x| x.0)
            .unwrap_or(0.0);
        vec![vec![b]]
    }

    fn describe(&self, ctx: &Context, own: &[(String, f64, f64)]) -> String {
        let rate = rate_pair(&**ctx.model).map(|r| r.0).unwrap_or_default();
        let what = match rate.as_str() {
            "r" => "yaw-rate",
            "q" => "pitch-rate",
            _ => "roll-rate",
        };
        format!(
            "{what} gyro bias {} rad/s ({:+.3} deg/s)",
            fmt_num(own[0].1),
            own[0].1.to_degrees()
        )
    }

    fn signature(&self, ctx: &Context, fit: &CandidateFit) -> Signature {
        let Some((rate, angle)) = rate_pair(&**ctx.model) else {
            return Signature::new(false, "no rate with its angle");
        };
        let Some((b, se, secs)) = kinematic_bias(ctx.train, &rate, angle) else {
            return Signature::new(false, "no data for the kinematic check");
        };
        let (bf, sf) = (fit.own[0].1, fit.own[0].2);
        let z = if se > 0.0 {
            b.abs() / se
        } else {
            f64::INFINITY
        };
        let tol = (3.0 * (se * se + sf * sf).sqrt()).max(0.3 * b.abs());
        Signature::new(
            z > 3.0 && (bf - b).abs() <= tol,
            format!(
                "{rate} and d({angle})/dt disagree by {} rad/s over {:.0} s of data ({:.1} standard errors); fitted b_{rate} = {}",
                fmt_num(b),
                secs,
                z,
                fmt_num(bf)
            ),
        )
    }
}
