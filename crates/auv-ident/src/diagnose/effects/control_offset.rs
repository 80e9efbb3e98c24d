//! `control_offset`: an actuator zero offset (fin misalignment, rudder zero error, thruster
//! bias). The effective command is `delta + delta_0`, so the model feels a constant force and
//! moment in the ratio of the actuator's gains (`b1 delta_0`, `b2 delta_0` in steering).
//!
//! A candidate for each actuator input the data excites, in models whose parameters do not
//! already hold a constant load (`dof:<axis>` has `g`, which is the same thing). Parameter
//! `<input>_0` in the input's unit (`delta_r_0` rad, `n_0` rev/s); starts at zero.
//! Signature: the offset is more than three standard errors from zero.

use crate::diagnose::effect::{CandidateFit, Context, Effect, Signature};
use crate::diagnose::input_law::{InputLaw, on_actuator};
use crate::diagnose::words::{actuator_words, command_value};
use crate::diagnose::wrap::DynModel;
use crate::error::Result;
use crate::model::ParamSpec;
use auv_core::Real;

/// The `control_offset` effect.
#[derive(Debug, Clone, Copy, Default)]
pub struct ControlOffset;

struct Offset;

impl InputLaw for Offset {
    #[inline]
    fn apply<T: Real>(&self, u: T, own: &[T]) -> T {
        u + own[0]
    }
    fn affine(&self) -> bool {
        true
    }
}

/// The parameter name of an offset on `input`.
pub fn offset_name(input: &str) -> String {
    format!("{input}_0")
}

impl Effect for ControlOffset {
    fn name(&self) -> &'static str {
        "control_offset"
    }

    fn per_actuator(&self) -> bool {
        true
    }

    fn applies(&self, ctx: &Context) -> std::result::Result<(), String> {
        if ctx.base_model.starts_with("dof:") {
            return Err("the dof model's constant load g already is an offset".into());
        }
        let name = ctx.actuator_name()?;
        if ctx.has_param(&offset_name(name)) {
            return Err("already in the model".into());
        }
        Ok(())
    }

    fn extend(&self, inner: DynModel, ctx: &Context) -> Result<DynModel> {
        let name = ctx.actuator.unwrap_or_default();
        let own = vec![ParamSpec::free(offset_name(name), 0.0)];
        on_actuator(inner, ctx, self.name(), own, Offset)
    }

    fn starts(&self, _ctx: &Context) -> Vec<Vec<f64>> {
        vec![vec![0.0]]
    }

    fn describe(&self, ctx: &Context, own: &[(String, f64, f64)]) -> String {
        let a = ctx.actuator.unwrap_or_default();
        format!(
            "{} zero offset {}",
            actuator_words(a),
            command_value(a, own[0].1)
        )
    }

    fn signature(&self, _ctx: &Context, fit: &CandidateFit) -> Signature {
        let (n, v, s) = &fit.own[0];
        Signature::nonzero(n, *v, *s, "a constant command offset")
    }
}
