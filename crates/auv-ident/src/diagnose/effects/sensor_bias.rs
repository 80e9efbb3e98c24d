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
//! With roll and pitch in the data the angle's rate is the Euler kinematics of the measured
//! rates (Fossen's `T(Theta)`, [`kinematic_bias`]); a heading logged in `(-pi, pi]` is
//! unwrapped sample to sample.
//!
//! Parameter `b_<rate>` (rad/s), **held at the kinematic estimate** ([`Effect::held`]): the
//! model's outputs cannot tell it apart. With `v` and `r` fitted, a yaw-rate bias is a
//! constant sway force and yaw moment `(-a12 b_r, -a22 b_r)`, which a rudder offset with a
//! sway force spans exactly; fitted free beside them the bias is rank-deficient, and accepted
//! after them it adds nothing. The kinematic estimate is model-free and about as precise as
//! an output-error one. The candidate is accepted before the fitted effects when its
//! signature passes and the fit does not contradict it; the fitted effects that stood in for
//! it are then dropped by the diagnosis's backward step. Signature: `|b_kin|` is more than
//! three standard errors from zero.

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

/// The kinematic rate of `angle` from the measured rates at row `k` (ZYX Euler angles,
/// Fossen's `T(Theta)`), and the factor by which a bias of `rate` enters it:
/// `psi' = (q sin phi + r cos phi) / cos theta`, `theta' = q cos phi - r sin phi`,
/// `phi' = p + (q sin phi + r cos phi) tan theta`. Absent channels are zero (a planar
/// model's `psi' = r`).
fn euler_rate(rate: &str, p: f64, q: f64, r: f64, phi: f64, theta: f64) -> (f64, f64) {
    let (sp, cp) = phi.sin_cos();
    let (st, ct) = theta.sin_cos();
    match rate {
        "r" => ((q * sp + r * cp) / ct, cp / ct),
        "q" => (q * cp - r * sp, cp),
        _ => (p + (q * sp + r * cp) * st / ct, 1.0),
    }
}

/// The sum of the wrapped increments of an angle over its valid samples in rows `k0..=k1`:
/// the change of the unwrapped angle (a heading logged in `(-pi, pi]` crosses the cut).
fn angle_change(a: &[f64], k0: usize, k1: usize) -> f64 {
    let mut prev: Option<f64> = None;
    let mut total = 0.0;
    for &v in a[k0..=k1].iter().filter(|v| v.is_finite()) {
        if let Some(p) = prev {
            let d = v - p;
            total += d - std::f64::consts::TAU * (d / std::f64::consts::TAU).round();
        }
        prev = Some(v);
    }
    total
}

/// The kinematic bias estimate `(b_kin, standard error, seconds of data)` of `rate` against
/// `angle`, pooled over experiments by weighted least squares. Per experiment, with the
/// other rates and angles where logged (held between their samples):
///
/// ```text
/// integral of f(rates_measured, angles) dt - (angle(t_end) - angle(t_start)) = b * integral of g dt
/// ```
///
/// ([`euler_rate`]), the left side's variance `2 sigma_angle^2 + sigma_rate^2 dt T`.
pub fn kinematic_bias(
    exps: &[crate::data::Experiment],
    rate: &str,
    angle: &str,
) -> Option<(f64, f64, f64)> {
    let (mut gr, mut gg, mut total) = (0.0, 0.0, 0.0);
    for e in exps {
        let (Some(rm), Some(a)) = (e.channel(rate), e.channel(angle)) else {
            continue;
        };
        let t = e.t();
        let both: Vec<usize> = (0..t.len())
            .filter(|&k| rm[k].is_finite() && a[k].is_finite())
            .collect();
        let (Some(&k0), Some(&k1)) = (both.first(), both.last()) else {
            continue;
        };
        let span = t[k1] - t[k0];
        if span <= 0.0 {
            continue;
        }
        // Every channel of the kinematics at row k, held from its last valid sample (zero
        // where never logged); only the rows with a valid `rate` are integrated.
        let held = |name: &str| {
            e.held_input(&e.name, name)
                .unwrap_or_else(|_| vec![0.0; t.len()])
        };
        let (p, q, r, phi, theta) = (held("p"), held("q"), held("r"), held("phi"), held("theta"));
        let idx: Vec<usize> = (k0..=k1).filter(|&k| rm[k].is_finite()).collect();
        let fg: Vec<(f64, f64)> = idx
            .iter()
            .map(|&k| euler_rate(rate, p[k], q[k], r[k], phi[k], theta[k]))
            .collect();
        let (mut int_f, mut int_g) = (0.0, 0.0);
        for (w, x) in idx.windows(2).zip(fg.windows(2)) {
            let h = t[w[1]] - t[w[0]];
            int_f += 0.5 * (x[0].0 + x[1].0) * h;
            int_g += 0.5 * (x[0].1 + x[1].1) * h;
        }
        let lhs = int_f - angle_change(a, k0, k1);
        let s_a = data_noise_std(t, a).unwrap_or(0.0);
        let s_r = data_noise_std(t, rm).unwrap_or(0.0);
        let dt = span / idx.len().max(1) as f64;
        let v = (2.0 * s_a * s_a + s_r * s_r * dt * span).max(f64::MIN_POSITIVE);
        gr += int_g * lhs / v;
        gg += int_g * int_g / v;
        total += span;
    }
    (total > 0.0 && gg > 0.0).then(|| (gr / gg, gg.sqrt().recip(), total))
}

/// The kinematic estimate of the model's rate bias, with its standard error.
fn kinematic_estimate(ctx: &Context) -> Option<(f64, f64)> {
    let (rate, angle) = rate_pair(&**ctx.model)?;
    kinematic_bias(ctx.train, &rate, angle).map(|(b, se, _)| (b, se))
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
        vec![vec![kinematic_estimate(ctx).map_or(0.0, |x| x.0)]]
    }

    fn held(&self, ctx: &Context) -> Option<Vec<(f64, f64)>> {
        kinematic_estimate(ctx).map(|x| vec![x])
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
        let (bf, _) = fit.own(&format!("b_{rate}"));
        let z = if se > 0.0 {
            b.abs() / se
        } else {
            f64::INFINITY
        };
        // The fitted value is the held one unless the effect is fitted (a user's model with
        // the parameter free): then it must agree with the measurement.
        let tol = (3.0 * se).max(0.3 * b.abs());
        Signature::new(
            z > 3.0 && (bf - b).abs() <= tol,
            format!(
                "{rate} and d({angle})/dt disagree by {} rad/s over {:.0} s of data ({:.1} standard errors); b_{rate} held there",
                fmt_num(b),
                secs,
                z
            ),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::data::Experiment;

    /// A vehicle turning at a steady 0.1 rad/s of yaw rate with 20 deg of roll, 10 deg of
    /// pitch and a pitch rate of 0.02 rad/s, its heading integrated from Fossen's
    /// `psi' = (q sin phi + r cos phi) / cos theta` and logged in `(-pi, pi]` (it wraps
    /// about 10 times in 600 s), the yaw-rate gyro reading `r + b`.
    fn turning(b: f64) -> Experiment {
        let dt = 0.5;
        let n = 1201;
        let (phi, theta, q, r) = (20f64.to_radians(), 10f64.to_radians(), 0.02, 0.1);
        let psi_rate = (q * phi.sin() + r * phi.cos()) / theta.cos();
        let t: Vec<f64> = (0..n).map(|k| k as f64 * dt).collect();
        let wrap = |a: f64| a - std::f64::consts::TAU * (a / std::f64::consts::TAU).round();
        let mut e = Experiment::new("turn", t.clone()).unwrap();
        e.insert("psi", t.iter().map(|s| wrap(0.3 + psi_rate * s)).collect())
            .unwrap();
        e.insert("r", vec![r + b; n]).unwrap();
        e.insert("q", vec![q; n]).unwrap();
        e.insert("phi", vec![phi; n]).unwrap();
        e.insert("theta", vec![theta; n]).unwrap();
        e
    }

    #[test]
    fn the_bias_through_the_euler_kinematics_of_a_wrapped_heading() {
        // Noise-free data: the estimate is exact up to rounding (the integrand is constant,
        // so the trapezoid rule is exact).
        let b = 0.004;
        let (est, _, secs) = kinematic_bias(&[turning(b)], "r", "psi").unwrap();
        assert!((est - b).abs() < 1e-12, "estimate {est}, truth {b}");
        assert_eq!(secs, 600.0);
        let (zero, _, _) = kinematic_bias(&[turning(0.0)], "r", "psi").unwrap();
        assert!(zero.abs() < 1e-12, "no bias: {zero}");
        // Without roll and pitch (psi' = r) the same data would read a bias of
        // r - psi' = 0.1 - 0.1024 = -0.0024 rad/s: the kinematics matter at 20 deg of roll.
        let mut flat = turning(0.0);
        flat.insert("phi", vec![0.0; 1201]).unwrap();
        flat.insert("theta", vec![0.0; 1201]).unwrap();
        let (wrong, _, _) = kinematic_bias(&[flat], "r", "psi").unwrap();
        assert!((wrong + 0.00237).abs() < 1e-4, "{wrong}");
    }
}
