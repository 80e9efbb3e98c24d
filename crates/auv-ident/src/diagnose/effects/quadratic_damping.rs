//! `quadratic_damping`: `|v|v`-type drag, which a lumped linear model lacks. Each velocity
//! state `x` of the model (`v` and `r` in steering, `w` and `q` in diving) gets a term
//! `x' += d_xx |x| x` (per unit mass and inertia: `d_vv` in 1/m, `d_rr` dimensionless per
//! rad). Drag dissipates, so the coefficients are negative.
//!
//! For a 6-DOF vehicle file the vehicle's own quadratic derivatives (`X_uu` ... `N_rr`,
//! N s^2/m^2 or N m s^2) of the measured velocities that vary in the data are freed, in its
//! equations (force through `M^-1`), from the file's values.
//!
//! Does not apply to `speed` and `dof:<axis>`, whose nominal models already hold `X_uu` and
//! `d2`. Starts at zero. Signature: at least one coefficient is more than three standard
//! errors below zero (and none sits above it).

use crate::diagnose::effect::{
    CandidateFit, Context, Effect, Signature, VehicleParamSpec, fmt_num,
};
use crate::diagnose::wrap::{DynModel, Extension, Inner, Names, VELOCITIES, Wrapped};
use crate::error::Result;
use crate::model::{Equations, OeModel, ParamSpec};
use auv_core::Real;

/// Largest magnitude of a coefficient (per unit mass): two orders above lumped AUV values
/// (Matsya's surge `d2 / m` is about 2 1/m); beyond it a fit is mimicking a limit, not drag,
/// and its simulation turns stiff.
pub const D_MAX: f64 = 200.0;

/// The `quadratic_damping` effect.
#[derive(Debug, Clone, Copy, Default)]
pub struct QuadraticDamping;

struct Quadratic {
    /// Damped states, in parameter order.
    states: Vec<usize>,
}

impl Extension for Quadratic {
    #[inline(always)]
    fn rhs<T: Real>(&self, inner: &Inner<T>, x: &[T], u: &[T], own: &[T], dx: &mut [T])
    where
        DynModel: Equations<T>,
    {
        inner.rhs(x, u, dx);
        for (k, &i) in self.states.iter().enumerate() {
            dx[i] += own[k] * x[i].sq_signed();
        }
    }
}

/// The vehicle's quadratic damping derivatives of the measured velocities that vary in the
/// data (SNAME `X_uu` ... `N_rr`, freed in the vehicle's own equations).
fn vehicle_terms(ctx: &Context) -> Vec<VehicleParamSpec> {
    use auv_core::vehicle::param::QUADRATIC_NAMES;
    let Some(vf) = ctx.vehicle else {
        return Vec::new();
    };
    VELOCITIES
        .iter()
        .zip(QUADRATIC_NAMES)
        .filter(|(v, _)| varies(ctx, v))
        .filter_map(|(_, q)| {
            let path = format!("damping.quadratic.{q}");
            let p =
                auv_core::vehicle::param::VehicleParam::parse(&path, vf.model.vehicle().vehicle())
                    .ok()?;
            let v0 = vf.model.vehicle().nominal(p)?;
            (!vf.model.paths().contains(&path)).then(|| VehicleParamSpec {
                path,
                spec: ParamSpec::bounded(q, v0, f64::NEG_INFINITY, 0.0),
            })
        })
        .collect()
}

/// True when `channel` is in the data and its spread is more than three times its noise.
fn varies(ctx: &Context, channel: &str) -> bool {
    if !ctx.has_column(channel) {
        return false;
    }
    let v = ctx.pooled(channel);
    let n = v.len().max(1) as f64;
    let m = v.iter().sum::<f64>() / n;
    let sd = (v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / n).sqrt();
    let noise = ctx
        .train
        .iter()
        .filter_map(|e| crate::diagnose::symptoms::robust_noise_std(e.t(), e.channel(channel)?))
        .fold(0.0, f64::max);
    sd > 3.0 * noise
}

fn damped_states(model: &dyn OeModel) -> Vec<(usize, String)> {
    let outputs = model.outputs();
    model
        .states()
        .into_iter()
        .enumerate()
        .filter(|(_, s)| VELOCITIES.contains(&s.as_str()) && outputs.contains(s))
        .collect()
}

impl Effect for QuadraticDamping {
    fn name(&self) -> &'static str {
        "quadratic_damping"
    }

    fn applies(&self, ctx: &Context) -> std::result::Result<(), String> {
        if ctx.base_model == "speed" || ctx.base_model.starts_with("dof:") {
            return Err("the nominal model already has quadratic damping".into());
        }
        if ctx.vehicle.is_some() {
            if vehicle_terms(ctx).is_empty() {
                return Err(
                    "no measured, varying velocity with a quadratic term left to free".into(),
                );
            }
            return Ok(());
        }
        let states = damped_states(&**ctx.model);
        if states.is_empty() {
            return Err("no measured velocity state".into());
        }
        if states
            .iter()
            .any(|(_, s)| ctx.has_param(&format!("d_{s}{s}")))
        {
            return Err("already in the model".into());
        }
        Ok(())
    }

    fn extend(&self, inner: DynModel, _ctx: &Context) -> Result<DynModel> {
        let states = damped_states(&*inner);
        let own = states
            .iter()
            .map(|(_, s)| ParamSpec::bounded(format!("d_{s}{s}"), 0.0, -D_MAX, 0.0))
            .collect();
        let names = Names::of(&*inner, self.name(), own);
        let ext = Quadratic {
            states: states.into_iter().map(|(i, _)| i).collect(),
        };
        Ok(Wrapped::wrap(inner, names, ext))
    }

    fn vehicle_params(&self, ctx: &Context) -> Option<Vec<VehicleParamSpec>> {
        ctx.vehicle.map(|_| vehicle_terms(ctx))
    }

    fn starts(&self, ctx: &Context) -> Vec<Vec<f64>> {
        if ctx.vehicle.is_some() {
            return vec![vehicle_terms(ctx).iter().map(|p| p.spec.value).collect()];
        }
        vec![vec![0.0; damped_states(&**ctx.model).len()]]
    }

    fn signature(&self, ctx: &Context, fit: &CandidateFit) -> Signature {
        // Against the file's values for a vehicle (zero for a lumped model).
        let nominal: Vec<f64> = match ctx.vehicle {
            Some(_) => vehicle_terms(ctx).iter().map(|p| p.spec.value).collect(),
            None => vec![0.0; fit.own.len()],
        };
        let none_positive = fit
            .own
            .iter()
            .zip(&nominal)
            .all(|((_, v, s), v0)| *v - v0 < 2.0 * s || ctx.vehicle.is_some());
        let one_significant = fit.own.iter().zip(&nominal).any(|((_, v, s), v0)| {
            (*v - v0).abs() > 3.0 * s && (ctx.vehicle.is_some() || *v < *v0)
        });
        let list: Vec<String> = fit
            .own
            .iter()
            .map(|(n, v, s)| format!("{n} = {} ({:.1} se)", fmt_num(*v), v / s))
            .collect();
        Signature::new(
            none_positive && one_significant,
            format!(
                "drag grows with the square of the velocity and dissipates: {}",
                list.join(", ")
            ),
        )
    }
}
