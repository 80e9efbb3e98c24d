//! `thrust_asymmetry`: forward and reverse actuation differ for the same command. The
//! effective command is `delta (1 + k_asym sign(delta))`: the gain is `1 + k_asym` for
//! positive and `1 - k_asym` for negative commands.
//!
//! For a propeller (`speed`: input `n`) this is the forward/reverse thrust difference. For a
//! rudder or plane it is an asymmetric fin (a bent trailing edge, the propeller's swirl). In
//! `dof:<axis>` the input is the force itself, and a direction-dependent drag shows the same
//! way in steady data (`tau (1 + k sign tau) = D(x)` is a drag law `D / (1 +- k)` per
//! direction), so this candidate also names the asymmetric drag of the Matsya pool tables.
//!
//! On a 6-DOF vehicle file, whose fins and thrusters keep their coefficients, the positive
//! side keeps the file's gain and the negative side acts with `(1 - k) / (1 + k)` of it: the
//! same ratio of the two gains.
//!
//! A candidate for each actuator input the data excites. Parameter `k_asym_<input>`
//! (dimensionless, bounded to `(-0.9, 0.9)`), starts at zero. Signature:
//! the data holds both signs of the command (each in at least 10% of the samples) and
//! `k_asym` is more than three standard errors from zero.

use crate::diagnose::effect::{CandidateFit, Context, Effect, Signature, fmt_num};
use crate::diagnose::input_law::{InputLaw, on_actuator};
use crate::diagnose::words::actuator_words;
use crate::diagnose::wrap::DynModel;
use crate::error::Result;
use crate::model::ParamSpec;
use auv_core::Real;

/// The parameter name of the asymmetry of `input`.
pub fn asymmetry_name(input: &str) -> String {
    format!("k_asym_{input}")
}

/// The `thrust_asymmetry` effect.
#[derive(Debug, Clone, Copy, Default)]
pub struct ThrustAsymmetry;

/// `u (1 + k sign u)`: positive commands gain `1 + k`, negative `1 - k`.
struct Asymmetric;

impl InputLaw for Asymmetric {
    #[inline]
    fn apply<T: Real>(&self, u: T, own: &[T]) -> T {
        let s = if u.re() > 0.0 {
            1.0
        } else if u.re() < 0.0 {
            -1.0
        } else {
            0.0
        };
        u + u * own[0] * s
    }
}

/// The same ratio of gains with the positive side as the vehicle file has it (a vehicle's
/// gains are its fin and thruster coefficients, not free): `u` for positive commands,
/// `u (1 - k) / (1 + k)` for negative ones.
struct NegativeSide;

impl InputLaw for NegativeSide {
    #[inline]
    fn apply<T: Real>(&self, u: T, own: &[T]) -> T {
        if u.re() < 0.0 {
            u * (-own[0] + 1.0) / (own[0] + 1.0)
        } else {
            u
        }
    }
}

fn sign_fractions(ctx: &Context, input: &str) -> (f64, f64) {
    let v = ctx.pooled(input);
    let n = v.len().max(1) as f64;
    let pos = v.iter().filter(|x| **x > 0.0).count() as f64 / n;
    let neg = v.iter().filter(|x| **x < 0.0).count() as f64 / n;
    (pos, neg)
}

impl Effect for ThrustAsymmetry {
    fn name(&self) -> &'static str {
        "thrust_asymmetry"
    }

    fn per_actuator(&self) -> bool {
        true
    }

    fn applies(&self, ctx: &Context) -> std::result::Result<(), String> {
        let name = ctx.actuator_name()?;
        if ctx.has_param(&asymmetry_name(name)) {
            return Err("already in the model".into());
        }
        let (pos, neg) = sign_fractions(ctx, name);
        if pos < 0.1 || neg < 0.1 {
            return Err(format!(
                "{name} is of one sign in more than 90% of the samples ({:.0}% positive, {:.0}% negative)",
                100.0 * pos,
                100.0 * neg
            ));
        }
        Ok(())
    }

    fn extend(&self, inner: DynModel, ctx: &Context) -> Result<DynModel> {
        let name = ctx.actuator.unwrap_or_default();
        let own = vec![ParamSpec::bounded(asymmetry_name(name), 0.0, -0.9, 0.9)];
        if ctx.vehicle.is_some() {
            return on_actuator(inner, ctx, self.name(), own, NegativeSide);
        }
        on_actuator(inner, ctx, self.name(), own, Asymmetric)
    }

    fn starts(&self, _ctx: &Context) -> Vec<Vec<f64>> {
        vec![vec![0.0]]
    }

    fn describe(&self, ctx: &Context, own: &[(String, f64, f64)]) -> String {
        let a = ctx.actuator.unwrap_or_default();
        let k = own[0].1;
        format!(
            "{} acts {:.0}% more for {} than for {} commands (k_asym = {})",
            actuator_words(a),
            100.0 * ((1.0 + k.abs()) / (1.0 - k.abs()) - 1.0),
            if k >= 0.0 { "positive" } else { "negative" },
            if k >= 0.0 { "negative" } else { "positive" },
            fmt_num(k)
        )
    }

    fn signature(&self, ctx: &Context, fit: &CandidateFit) -> Signature {
        let input = ctx.actuator.unwrap_or_default();
        let (n, k, se) = &fit.own[0];
        let (pos, neg) = sign_fractions(ctx, input);
        let mut s = Signature::nonzero(
            n,
            *k,
            *se,
            &format!(
                "positive and negative {input} act differently ({:.0}% / {:.0}% of the samples)",
                100.0 * pos,
                100.0 * neg
            ),
        );
        s.passed &= pos >= 0.1 && neg >= 0.1;
        s
    }
}
