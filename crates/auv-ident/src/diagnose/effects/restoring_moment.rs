//! `restoring_moment`: the metacentric (BG) restoring moment in roll or pitch,
//! `-W BG sin(angle)`, which a one-degree-of-freedom model `m x' + d1 x + d2 |x| x + g = tau`
//! lacks (its `g` is a constant load). For `dof:roll` and `dof:pitch` with the angle (`phi`,
//! `theta`) in the data, the measured angle is read as an input and the moment enters with
//! the applied one: `tau_eff = tau - W_BG sin(angle)` (`W_BG` in N m).
//!
//! For a 6-DOF vehicle file the restoring moment is the vehicle's own, `W BG` through
//! `g(eta)`: the metacentric height `BG = z_g - z_b` (m) is freed from the file's value when
//! the data has `phi` or `theta`. The centre of gravity moves (the centre of buoyancy stays),
//! in the restoring moment and in the rigid-body mass matrix with its Coriolis terms
//! ([`auv_core::vehicle::param::VehicleParam::Bg`]).
//!
//! Not a candidate for `steering`: it has no roll or pitch state, and the heel's effect on
//! sway and yaw is what `coupling` tests. Not for `diving` either: its `c13`, `c23` already
//! are the restoring terms (seed 001 eq. 23).
//!
//! Starts at zero from the current fit, and, on the nominal `dof` model alone, from the
//! equation-error fit of the whole extension, `tau = m x' + d1 x + d2 |x| x + g + W_BG sin(angle)`
//! (the current fit of a model without the restoring moment damps the oscillation away, a
//! minimum output error does not leave by itself). Signature: `W_BG` is positive (restoring)
//! and more than three standard errors from zero.

use crate::diagnose::effect::{
    CandidateFit, Context, Effect, Signature, VehicleParamSpec, fmt_num,
};
use crate::diagnose::wrap::{DynModel, Extension, Inner, Names, Wrapped};
use crate::error::{Error, Result};
use crate::model::{Equations, ParamSpec};
use auv_core::Real;

/// The `restoring_moment` effect.
#[derive(Debug, Clone, Copy, Default)]
pub struct RestoringMoment;

struct Restoring {
    tau: usize,
    angle: usize,
}

impl Extension for Restoring {
    #[inline(always)]
    fn rhs<T: Real>(&self, inner: &Inner<T>, x: &[T], u: &[T], own: &[T], dx: &mut [T])
    where
        DynModel: Equations<T>,
    {
        let m = own[0] * u[self.angle].sin();
        inner.rhs_with(x, u, |b| b[self.tau] -= m, dx);
    }
}

fn angle_for(base: &str) -> Option<&'static str> {
    match base {
        "dof:roll" => Some("phi"),
        "dof:pitch" => Some("theta"),
        _ => None,
    }
}

impl Effect for RestoringMoment {
    fn name(&self) -> &'static str {
        "restoring_moment"
    }

    fn applies(&self, ctx: &Context) -> std::result::Result<(), String> {
        if ctx.vehicle.is_some() {
            if ctx.has_param("BG") {
                return Err("already in the model".into());
            }
            if !ctx.has_column("phi") && !ctx.has_column("theta") {
                return Err("needs the roll `phi` or pitch `theta` in the data".into());
            }
            return Ok(());
        }
        let angle = angle_for(ctx.base_model).ok_or(
            "applies to dof:roll and dof:pitch (steering has no roll or pitch state; diving's c13, c23 already are the restoring terms)",
        )?;
        if !ctx.has_column(angle) {
            return Err(format!("needs the angle `{angle}` in the data"));
        }
        if ctx.has_param("W_BG") {
            return Err("already in the model".into());
        }
        Ok(())
    }

    fn extend(&self, inner: DynModel, ctx: &Context) -> Result<DynModel> {
        let missing = || Error::MissingColumn {
            model: inner.name(),
            column: "phi or theta".into(),
        };
        let angle = angle_for(ctx.base_model).ok_or_else(missing)?;
        let tau = inner
            .inputs()
            .iter()
            .position(|n| n == "tau")
            .ok_or_else(missing)?;
        let mut names = Names::of(&*inner, self.name(), vec![ParamSpec::free("W_BG", 0.0)]);
        let angle = names.add_input(angle)?;
        Ok(Wrapped::wrap(inner, names, Restoring { tau, angle }))
    }

    fn vehicle_params(&self, ctx: &Context) -> Option<Vec<VehicleParamSpec>> {
        let vf = ctx.vehicle?;
        let r = vf.model.vehicle().vehicle().restoring();
        Some(vec![VehicleParamSpec {
            path: "BG_m".into(),
            spec: ParamSpec::free("BG", r.r_g[2] - r.r_b[2]),
        }])
    }

    fn starts(&self, ctx: &Context) -> Vec<Vec<f64>> {
        match self.vehicle_params(ctx) {
            Some(v) => vec![vec![v[0].spec.value]],
            None => vec![vec![0.0]],
        }
    }

    fn describe(&self, ctx: &Context, own: &[(String, f64, f64)]) -> String {
        match self.vehicle_params(ctx) {
            Some(v) => format!(
                "metacentric height BG = {} m (the vehicle file has {} m)",
                fmt_num(own[0].1),
                fmt_num(v[0].spec.value)
            ),
            None => format!("restoring moment W BG = {} N m", fmt_num(own[0].1)),
        }
    }

    fn full_start(&self, ctx: &Context) -> Option<Vec<f64>> {
        // Only on the bare dof model, whose parameters are [m, d1, d2, g].
        if !ctx.accepted.is_empty() || ctx.params.len() != 4 {
            return None;
        }
        let angle = angle_for(ctx.base_model)?;
        let velocity = if angle == "phi" { "p" } else { "q" };
        let (mut rows, mut z) = (Vec::new(), Vec::new());
        for exp in ctx.train {
            let x = exp.channel(velocity)?;
            let a = exp.held_input("dof", angle).ok()?;
            let tau = exp.held_input("dof", "tau").ok()?;
            let mut segment = vec![0usize; exp.len()];
            for k in 1..exp.len() {
                segment[k] = segment[k - 1] + usize::from(tau[k] != tau[k - 1]);
            }
            let (xs, dx) = crate::derivative::local_quadratic_segmented(exp.t(), x, 3, &segment);
            for k in 0..exp.len() {
                if xs[k].is_finite() && dx[k].is_finite() && a[k].is_finite() {
                    rows.push(vec![dx[k], xs[k], xs[k].abs() * xs[k], 1.0, a[k].sin()]);
                    z.push(tau[k]);
                }
            }
        }
        let names: Vec<String> = ["m", "d1", "d2", "g", "W_BG"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        let fit = crate::lsq::ols(&crate::lsq::matrix_from_rows(&rows), &z, &names).ok()?;
        (fit.theta[0] > 0.0).then_some(fit.theta)
    }

    fn signature(&self, ctx: &Context, fit: &CandidateFit) -> Signature {
        if let Some(spec) = self.vehicle_params(ctx) {
            let (bg, se) = fit.own("BG");
            let d = bg - spec[0].spec.value;
            let mut sig = Signature::nonzero(
                "BG - BG_file",
                d,
                se,
                "the roll and pitch restore with another metacentric height than the file's",
            );
            sig.passed &= bg > 0.0;
            return sig;
        }
        let (v, s) = fit.own("W_BG");
        let mut sig = Signature::nonzero("W_BG", v, s, "a moment restoring the angle");
        sig.passed &= v > 0.0;
        sig
    }
}
