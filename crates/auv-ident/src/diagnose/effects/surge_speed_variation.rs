//! `surge_speed_variation`: the speed is not constant (it drops in turns, it is changed
//! between legs) but the lumped model holds its coefficients at the cruise speed `u0`.
//!
//! Why the coefficients scale with speed, from seed 001 eq. 16: the matrix multiplying
//! `[v r]` holds `-Y_v, -Y_r + m u0, -N_v, -N_r`. The hydrodynamic derivatives of a slender
//! body are lift-like, `Y_v = Y_uv u`, `N_r = N_ur u` (Fossen 2011, sec. 7.5), and the
//! Coriolis term is `m u`: every entry is proportional to `u`, while the mass matrix is not.
//! The rudder force is lift on the fin, `Y_delta = Y_uu_delta u^2`. So
//! `A(u) = A(u0) (u/u0)` and `B(u) = B(u0) (u/u0)^2`. The extension writes this with the
//! exponents as parameters, which the data may correct:
//!
//! ```text
//! x'_dyn = (u/u0)^n_a f(x, 0) + (u/u0)^n_b (f(x, delta) - f(x, 0))
//! ```
//!
//! on the dynamic rows (velocities and rates; kinematic rows such as `psi' = r` are left
//! alone, and `z' = w - u0 theta` of diving gets `-(u - u0) theta`), with the measured `u`
//! read as an input and `u0` the mean `u` of the training data. Parameters `n_a`, `n_b`
//! (dimensionless), starting at the eq. 16 values 1 and 2. The power law does not depend on
//! the choice of `u0` (another reference speed only rescales the fitted coefficients).
//!
//! Applies to the lumped models (`steering`, `diving`, `lateral`, `longitudinal`) when the
//! data has `u`. Signature: the speed varies by more than three times its noise level and at
//! least one exponent is more than three standard errors from zero.

use crate::diagnose::effect::{CandidateFit, Context, Effect, Signature, fmt_num};
use crate::diagnose::symptoms::robust_noise_std as data_noise_std;
use crate::diagnose::wrap::{DynModel, Extension, Inner, Names, VELOCITIES, Wrapped, is_actuator};
use crate::error::{Error, Result};
use crate::model::{Equations, ParamSpec};
use auv_core::Real;

/// The `surge_speed_variation` effect.
#[derive(Debug, Clone, Copy, Default)]
pub struct SurgeSpeedVariation;

const MAX_STATES: usize = 16;

struct SpeedScaled {
    u0: f64,
    u_input: usize,
    dynamic: Vec<bool>,
    actuators: Vec<usize>,
    /// `(z, theta)` state indices when the model has a depth row.
    depth: Option<(usize, usize)>,
}

impl Extension for SpeedScaled {
    #[inline(always)]
    fn rhs<T: Real>(&self, inner: &Inner<T>, x: &[T], u: &[T], own: &[T], dx: &mut [T])
    where
        DynModel: Equations<T>,
    {
        let nx = x.len();
        let mut f0 = [T::zero(); MAX_STATES];
        inner.rhs_with(
            x,
            u,
            |b| {
                for &i in &self.actuators {
                    b[i] = T::zero();
                }
            },
            &mut f0[..nx],
        );
        inner.rhs(x, u, dx);
        let speed = u[self.u_input];
        let ratio = (speed / self.u0).re().max(0.05);
        let ln = T::from_f64(ratio.ln());
        let (sa, sb) = ((own[0] * ln).exp(), (own[1] * ln).exp());
        for i in 0..nx {
            if self.dynamic[i] {
                dx[i] = f0[i] * sa + (dx[i] - f0[i]) * sb;
            }
        }
        if let Some((z, th)) = self.depth {
            dx[z] -= (speed - self.u0) * x[th];
        }
    }
}

fn speed_stats(ctx: &Context) -> (f64, f64, f64) {
    let u = ctx.pooled("u");
    let n = u.len().max(1) as f64;
    let mean = u.iter().sum::<f64>() / n;
    let std = (u.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / n).sqrt();
    let (mut acc, mut cnt) = (0.0, 0usize);
    for e in ctx.train {
        if let Some(c) = e.channel("u")
            && let Some(s) = data_noise_std(e.t(), c)
        {
            acc += s * s * c.len() as f64;
            cnt += c.len();
        }
    }
    let noise = if cnt > 0 {
        (acc / cnt as f64).sqrt()
    } else {
        0.0
    };
    (mean, std, noise)
}

impl Effect for SurgeSpeedVariation {
    fn name(&self) -> &'static str {
        "surge_speed_variation"
    }

    fn applies(&self, ctx: &Context) -> std::result::Result<(), String> {
        if !matches!(
            ctx.base_model,
            "steering" | "diving" | "lateral" | "longitudinal"
        ) {
            return Err("only the lumped models hold their coefficients at a cruise speed".into());
        }
        if ctx.model.states().iter().any(|s| s == "u")
            || ctx.model.inputs().iter().any(|s| s == "u")
        {
            return Err("the model already uses u".into());
        }
        if !ctx.has_column("u") {
            return Err("needs the surge speed `u` in the data".into());
        }
        let (mean, std, _) = speed_stats(ctx);
        if !(mean > 0.0) || std <= 1e-6 * mean {
            return Err("u is constant (or not positive)".into());
        }
        Ok(())
    }

    fn extend(&self, inner: DynModel, ctx: &Context) -> Result<DynModel> {
        let u0 = ctx
            .mean("u")
            .filter(|v| *v > 0.0)
            .ok_or_else(|| Error::MissingColumn {
                model: inner.name(),
                column: "u".into(),
            })?;
        let own = vec![ParamSpec::free("n_a", 1.0), ParamSpec::free("n_b", 2.0)];
        let mut names = Names::of(&*inner, self.name(), own);
        if names.nx_inner > MAX_STATES {
            return Err(Error::DimensionMismatch {
                what: "states of a lumped model scaled with speed",
                expected: MAX_STATES,
                got: names.nx_inner,
            });
        }
        let actuators = (0..names.nu_inner)
            .filter(|&i| is_actuator(&names.inputs[i]))
            .collect();
        let dynamic = names
            .states
            .iter()
            .map(|s| VELOCITIES.contains(&s.as_str()))
            .collect();
        let depth = names.state("z").zip(names.state("theta"));
        let u_input = names.add_input("u")?;
        let ext = SpeedScaled {
            u0,
            u_input,
            dynamic,
            actuators,
            depth,
        };
        Ok(Wrapped::wrap(inner, names, ext))
    }

    fn starts(&self, _ctx: &Context) -> Vec<Vec<f64>> {
        vec![vec![1.0, 2.0]]
    }

    fn signature(&self, ctx: &Context, fit: &CandidateFit) -> Signature {
        let (mean, std, noise) = speed_stats(ctx);
        let (na, sa) = fit.own("n_a");
        let (nb, sb) = fit.own("n_b");
        let varies = std > 3.0 * noise;
        let significant = na.abs() > 3.0 * sa || nb.abs() > 3.0 * sb;
        Signature::new(
            varies && significant,
            format!(
                "u varies by {:.1}% (std {} m/s, {:.1} times its noise) and the coefficients follow it: n_a = {} +- {}, n_b = {} +- {} (eq. 16: 1 and 2)",
                100.0 * std / mean,
                fmt_num(std),
                if noise > 0.0 {
                    std / noise
                } else {
                    f64::INFINITY
                },
                fmt_num(na),
                fmt_num(sa),
                fmt_num(nb),
                fmt_num(sb)
            ),
        )
    }
}
