//! `buoyancy_offset`: the net weight `W - B` is not zero.
//!
//! In `diving` this is physical and direct: a constant heave acceleration `w' += Z_0`
//! (`Z_0 = (W - B) / (m - Z_wdot)`, m/s^2, positive down).
//!
//! In `steering` the net weight is vertical and has no first-order effect on sway and yaw;
//! only through a static heel `phi_0` does it give a constant sway force
//! `(W - B) sin(phi_0)`. The candidate is that heading-independent constant sway
//! acceleration `v' += Y_0` (m/s^2). The physical interpretation is weak (a constant sway
//! force from any other cause shows the same way), but the candidate is honest about what it
//! tests: a constant force in sway alone, unlike `control_offset`, which acts in sway and
//! yaw in the ratio of the rudder gains. Not a candidate for `speed` (horizontal) or
//! `dof:<axis>` (whose `g` already is this load).
//!
//! For a 6-DOF vehicle file the net weight acts through the vehicle's own equations: the
//! buoyancy is changed so that `W - B` is the parameter `W_minus_B` (N, positive: heavy),
//! acting at the centre of buoyancy in `g(eta)`, and, when the data has the pitch `theta`,
//! the centre of buoyancy's longitudinal position `x_B` (m) is freed as well (a trim moment
//! `B x_B`).
//!
//! Parameter `Z_0` or `Y_0` (or `W_minus_B`, `x_B`), starts at zero (the file's `x_B`).
//! Signature: `Z_0`, `Y_0` or `W_minus_B` more than three standard errors from zero, or for a
//! vehicle `x_B` that far from the file's (a trim moment of a neutrally buoyant vehicle).

use crate::diagnose::effect::{
    CandidateFit, Context, Effect, Signature, VehicleParamSpec, fmt_num,
};
use crate::diagnose::wrap::{DynModel, Extension, Inner, Names, Wrapped};
use crate::error::{Error, Result};
use crate::model::{Equations, OeModel, ParamSpec};
use auv_core::Real;

/// The `buoyancy_offset` effect.
#[derive(Debug, Clone, Copy, Default)]
pub struct BuoyancyOffset;

/// A constant acceleration on one state.
struct Constant {
    state: usize,
}

impl Extension for Constant {
    #[inline(always)]
    fn rhs<T: Real>(&self, inner: &Inner<T>, x: &[T], u: &[T], own: &[T], dx: &mut [T])
    where
        DynModel: Equations<T>,
    {
        inner.rhs(x, u, dx);
        dx[self.state] += own[0];
    }
    fn affine(&self) -> bool {
        true
    }
}

/// `(state, parameter name)` of the offset for this model.
fn target(base: &str, model: &dyn OeModel) -> Option<(usize, &'static str)> {
    let states = model.states();
    let find = |s: &str| states.iter().position(|x| x == s);
    match base {
        "diving" => find("w").map(|i| (i, "Z_0")),
        "steering" => find("v").map(|i| (i, "Y_0")),
        _ => None,
    }
}

impl Effect for BuoyancyOffset {
    fn name(&self) -> &'static str {
        "buoyancy_offset"
    }

    fn applies(&self, ctx: &Context) -> std::result::Result<(), String> {
        if ctx.vehicle.is_some() {
            if ctx.has_param("W_minus_B") {
                return Err("already in the model".into());
            }
            if !ctx.has_column("w") && !ctx.has_column("z") {
                return Err("needs the heave velocity `w` or the depth `z`".into());
            }
            return Ok(());
        }
        let (_, name) = target(ctx.base_model, &**ctx.model).ok_or(
            "applies to vehicle files, diving (heave) and steering (sway through a static heel) only; dof's g already is this load",
        )?;
        if ctx.has_param(name) {
            return Err("already in the model".into());
        }
        Ok(())
    }

    fn extend(&self, inner: DynModel, ctx: &Context) -> Result<DynModel> {
        let (state, name) =
            target(ctx.base_model, &*inner).ok_or_else(|| Error::MissingColumn {
                model: inner.name(),
                column: "w or v".into(),
            })?;
        let names = Names::of(&*inner, self.name(), vec![ParamSpec::free(name, 0.0)]);
        Ok(Wrapped::wrap(inner, names, Constant { state }))
    }

    fn vehicle_params(&self, ctx: &Context) -> Option<Vec<VehicleParamSpec>> {
        let vf = ctx.vehicle?;
        let mut v = vec![VehicleParamSpec {
            path: "W_minus_B_n".into(),
            spec: ParamSpec::free("W_minus_B", 0.0),
        }];
        if ctx.has_column("theta") {
            let x_b = vf.model.vehicle().vehicle().restoring().r_b[0];
            v.push(VehicleParamSpec {
                path: "x_b_m".into(),
                spec: ParamSpec::free("x_B", x_b),
            });
        }
        Some(v)
    }

    fn starts(&self, ctx: &Context) -> Vec<Vec<f64>> {
        match self.vehicle_params(ctx) {
            Some(v) => vec![v.iter().map(|p| p.spec.value).collect()],
            None => vec![vec![0.0]],
        }
    }

    fn describe(&self, ctx: &Context, own: &[(String, f64, f64)]) -> String {
        if ctx.vehicle.is_some() {
            let (w, se) = (own[0].1, own[0].2);
            let mut s = if w.abs() > 3.0 * se {
                format!(
                    "net weight W - B = {} N ({})",
                    fmt_num(w),
                    if w >= 0.0 { "heavy" } else { "light" }
                )
            } else {
                format!(
                    "neutrally buoyant within the data's resolution (W - B = {} +- {} N)",
                    fmt_num(w),
                    fmt_num(se)
                )
            };
            if let Some((_, x, _)) = own.get(1) {
                s.push_str(&format!(", centre of buoyancy at x = {} m", fmt_num(*x)));
            }
            return s;
        }
        format!("constant {} = {} m/s^2", own[0].0, fmt_num(own[0].1))
    }

    fn signature(&self, ctx: &Context, fit: &CandidateFit) -> Signature {
        if let Some(spec) = self.vehicle_params(ctx)
            && spec.len() == 2
            && fit.own.len() == 2
        {
            // A trim moment alone (a centre of buoyancy ahead or aft of the file's, the
            // vehicle neutrally buoyant) is the effect as much as a net weight.
            let (w, w_se) = fit.own("W_minus_B");
            let (x, x_se) = fit.own("x_B");
            let net = Signature::nonzero("W - B", w, w_se, "a net vertical force");
            let trim = Signature::nonzero(
                "x_B - x_B_file",
                x - spec[1].spec.value,
                x_se,
                "a trim moment",
            );
            return Signature::new(
                net.passed || trim.passed,
                format!("{}; {}", net.text, trim.text),
            );
        }
        let (n, v, s) = &fit.own[0];
        Signature::nonzero(n, *v, *s, "a constant force in one axis")
    }
}
