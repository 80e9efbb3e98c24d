//! `actuator_lag`: a first-order lag `T x_act' = x_cmd - x_act` between the logged command
//! and the actuation, the usual behaviour of thrusters and fin servos.
//!
//! - In a decoupled model the lag is a new state `lag:<input>` that the model sees in place
//!   of the command, at rest at the first command.
//! - A 6-DOF vehicle file already has a lag per actuator (its `time_constant_s`): the effect
//!   frees that time constant in the vehicle's own equations (rate limit and stops kept).
//!
//! A lag is not a dead time: a step command moves the actuator at once, at the rate
//! `(x_cmd - x_act) / T`, and it reaches 63% after `T`; a dead time moves nothing for
//! `tau_d`, then all of the step. For dynamics much slower than both they look alike; the
//! held-out cost of the two candidates says which the data shows, and both can be found in
//! one record.
//!
//! A candidate for each actuator input the data excites. Parameter `T_<input>` (s), bounded
//! to `[0.01, 20]`; starts at the vehicle file's time constant (or 0.2 s) and at 1 s.
//! Signature: the fitted `T` is more than three standard errors from the nominal (zero, or the
//! file's value) and differs from it by at least 0.05 s.

use crate::diagnose::effect::{
    CandidateFit, Context, Effect, Signature, VehicleParamSpec, fmt_num,
};
use crate::diagnose::words::actuator_words;
use crate::diagnose::wrap::{DynModel, Extension, Inner, Names, Wrapped};
use crate::error::Result;
use crate::model::{Equations, ParamSpec};
use auv_core::Real;
use auv_core::vehicle::param::VehicleParam;

/// The `actuator_lag` effect.
#[derive(Debug, Clone, Copy, Default)]
pub struct ActuatorLag;

/// Shortest and longest time constant fitted, s.
const T_BOUNDS: (f64, f64) = (0.01, 20.0);

/// The parameter name of the lag of `input`.
pub fn lag_name(input: &str) -> String {
    format!("T_{input}")
}

struct Lag {
    input: usize,
    state: usize,
    name: String,
}

impl Extension for Lag {
    #[inline(always)]
    fn rhs<T: Real>(&self, inner: &Inner<T>, x: &[T], u: &[T], own: &[T], dx: &mut [T])
    where
        DynModel: Equations<T>,
    {
        let a = x[self.state];
        inner.rhs_with(x, u, |b| b[self.input] = a, dx);
        dx[self.state] = (u[self.input] - a) / own[0];
    }
    #[inline(always)]
    fn output<T: Real>(&self, inner: &Inner<T>, x: &[T], u: &[T], _own: &[T], y: &mut [T])
    where
        DynModel: Equations<T>,
    {
        let a = x[self.state];
        inner.output_with(x, u, |b| b[self.input] = a, y);
    }
    fn init(&self, first: &dyn Fn(&str) -> Option<f64>, _own: &[f64], x0: &mut [f64]) {
        x0[self.state] = first(&self.name).unwrap_or(0.0);
    }
    fn affine(&self) -> bool {
        true
    }
    fn max_step(&self, inner: f64, own: &[f64]) -> f64 {
        inner.min(crate::model::STABLE_STEPS * own[0])
    }
}

/// The vehicle file's time constant path of `input` and its value, when the vehicle has
/// that actuator as a fin or thruster.
fn vehicle_lag(ctx: &Context, input: &str) -> Option<(String, f64)> {
    let vf = ctx.vehicle?;
    let vehicle = vf.model.vehicle().vehicle();
    ["fins", "thrusters"].into_iter().find_map(|kind| {
        let path = format!("{kind}.{input}.time_constant_s");
        let p = VehicleParam::parse(&path, vehicle).ok()?;
        Some((path, vf.model.vehicle().nominal(p)?))
    })
}

/// The time constant the model has without the effect (0 for a decoupled model).
fn nominal_lag(ctx: &Context) -> f64 {
    ctx.actuator
        .and_then(|a| vehicle_lag(ctx, a))
        .map_or(0.0, |(_, t)| t)
}

impl Effect for ActuatorLag {
    fn name(&self) -> &'static str {
        "actuator_lag"
    }

    fn per_actuator(&self) -> bool {
        true
    }

    fn applies(&self, ctx: &Context) -> std::result::Result<(), String> {
        let name = ctx.actuator_name()?;
        if ctx.has_param(&lag_name(name)) {
            return Err("already in the model".into());
        }
        if !ctx.has_column(name) {
            return Err(format!("needs the command `{name}`"));
        }
        Ok(())
    }

    fn extend(&self, inner: DynModel, ctx: &Context) -> Result<DynModel> {
        let (input, name) = ctx.actuator_in(&*inner)?;
        let own = vec![ParamSpec::bounded(
            lag_name(&name),
            0.2,
            T_BOUNDS.0,
            T_BOUNDS.1,
        )];
        let mut names = Names::of(&*inner, self.name(), own);
        let state = names.add_state(format!("lag:{name}"));
        Ok(Wrapped::wrap(inner, names, Lag { input, state, name }))
    }

    fn vehicle_params(&self, ctx: &Context) -> Option<Vec<VehicleParamSpec>> {
        let input = ctx.actuator?;
        let (path, t0) = vehicle_lag(ctx, input)?;
        Some(vec![VehicleParamSpec {
            path,
            spec: ParamSpec::bounded(lag_name(input), t0, T_BOUNDS.0, T_BOUNDS.1),
        }])
    }

    fn starts(&self, ctx: &Context) -> Vec<Vec<f64>> {
        let t0 = nominal_lag(ctx);
        vec![vec![if t0 > 0.0 { t0 } else { 0.2 }], vec![1.0]]
    }

    fn describe(&self, ctx: &Context, own: &[(String, f64, f64)]) -> String {
        let a = ctx.actuator.unwrap_or_default();
        let t0 = nominal_lag(ctx);
        let file = if t0 > 0.0 {
            format!(" (the vehicle file has {} s)", fmt_num(t0))
        } else {
            String::new()
        };
        format!(
            "{} lag, time constant {} s{file}",
            actuator_words(a),
            fmt_num(own[0].1)
        )
    }

    fn signature(&self, ctx: &Context, fit: &CandidateFit) -> Signature {
        let (_, t, se) = &fit.own[0];
        let t0 = nominal_lag(ctx);
        let z = if *se > 0.0 {
            (t - t0).abs() / se
        } else {
            f64::INFINITY
        };
        Signature::new(
            z > 3.0 && (t - t0).abs() >= 0.05,
            format!(
                "the actuation follows the logged {} through a lag of {} s ({:.1} standard errors from {} s)",
                ctx.actuator.unwrap_or_default(),
                fmt_num(*t),
                z,
                fmt_num(t0)
            ),
        )
    }
}
