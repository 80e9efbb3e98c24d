//! `actuator_saturation`: the actuator stops at a limit that the logged command exceeds. The
//! effective command is `clamp(delta, -delta_max, delta_max)` (a symmetric mechanical stop;
//! the derivative with respect to `delta_max` is one while the command is beyond it).
//!
//! A candidate for each actuator input the data excites. Parameter `<input>_max` in the
//! input's unit (`delta_r_max` rad, `n_max` rev/s). The cost has
//! a flat valley for limits above every logged command (no sensitivity there), so the fit
//! starts inside the logged range, at 60% and at 85% of the largest logged command, and the
//! better fit is kept. Signature: the logged command exceeds the fitted limit in at least 2%
//! of the samples, and the limit is more than three standard errors below the largest logged
//! command.

use crate::diagnose::effect::{CandidateFit, Context, Effect, Signature, fmt_num};
use crate::diagnose::input_law::{InputLaw, on_actuator};
use crate::diagnose::words::{actuator_words, command_magnitude};
use crate::diagnose::wrap::DynModel;
use crate::error::Result;
use crate::model::ParamSpec;
use auv_core::Real;

/// The `actuator_saturation` effect.
#[derive(Debug, Clone, Copy, Default)]
pub struct ActuatorSaturation;

struct Clamp;

impl InputLaw for Clamp {
    #[inline]
    fn apply<T: Real>(&self, u: T, own: &[T]) -> T {
        let lim = own[0];
        if u.re() > lim.re() {
            lim
        } else if u.re() < -lim.re() {
            -lim
        } else {
            u
        }
    }
}

/// The parameter name of a limit on `input`.
pub fn limit_name(input: &str) -> String {
    format!("{input}_max")
}

fn max_abs(ctx: &Context, input: &str) -> f64 {
    ctx.pooled(input).iter().fold(0.0f64, |m, v| m.max(v.abs()))
}

impl Effect for ActuatorSaturation {
    fn name(&self) -> &'static str {
        "actuator_saturation"
    }

    fn per_actuator(&self) -> bool {
        true
    }

    fn applies(&self, ctx: &Context) -> std::result::Result<(), String> {
        let name = ctx.actuator_name()?;
        if ctx.has_param(&limit_name(name)) {
            return Err("already in the model".into());
        }
        if !(max_abs(ctx, name) > 0.0) {
            return Err(format!("{name} is zero throughout"));
        }
        Ok(())
    }

    fn extend(&self, inner: DynModel, ctx: &Context) -> Result<DynModel> {
        let name = ctx.actuator.unwrap_or_default();
        let m = max_abs(ctx, name);
        let own = vec![ParamSpec::bounded(
            limit_name(name),
            0.85 * m,
            1e-3 * m,
            2.0 * m,
        )];
        on_actuator(inner, ctx, self.name(), own, Clamp)
    }

    fn starts(&self, ctx: &Context) -> Vec<Vec<f64>> {
        let m = max_abs(ctx, ctx.actuator.unwrap_or_default());
        vec![vec![0.6 * m], vec![0.85 * m]]
    }

    fn describe(&self, ctx: &Context, own: &[(String, f64, f64)]) -> String {
        let a = ctx.actuator.unwrap_or_default();
        format!(
            "{} stops at {} (logged commands up to {})",
            actuator_words(a),
            command_magnitude(a, own[0].1),
            command_magnitude(a, max_abs(ctx, a))
        )
    }

    fn signature(&self, ctx: &Context, fit: &CandidateFit) -> Signature {
        let input = ctx.actuator.unwrap_or_default();
        let (lim, se) = (fit.own[0].1, fit.own[0].2);
        let logged = ctx.pooled(input);
        let beyond = logged.iter().filter(|v| v.abs() > 1.02 * lim).count();
        let frac = beyond as f64 / logged.len().max(1) as f64;
        let m = max_abs(ctx, input);
        let passed = frac >= 0.02 && lim + 3.0 * se < m;
        Signature::new(
            passed,
            format!(
                "logged |{input}| exceeds the fitted limit {} in {:.1}% of the samples (largest {}, limit {:.1} standard errors below it)",
                fmt_num(lim),
                100.0 * frac,
                fmt_num(m),
                if se > 0.0 {
                    (m - lim) / se
                } else {
                    f64::INFINITY
                }
            ),
        )
    }
}
