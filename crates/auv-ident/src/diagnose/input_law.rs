//! An extension that passes one actuator input through a static law with its own
//! parameters (`delta_eff = g(delta; own)`) before the inner model sees it. The effects that
//! act on the command (offset, saturation, asymmetry) are laws of this extension.

use super::effect::Context;
use super::wrap::{DynModel, Extension, Inner, Names, Wrapped};
use crate::error::Result;
use crate::model::{Equations, ParamSpec};
use auv_core::Real;

/// A static map of one command with the effect's own parameters.
pub(crate) trait InputLaw: Send + Sync + 'static {
    /// The effective command for the logged command `u` (input units).
    fn apply<T: Real>(&self, u: T, own: &[T]) -> T;
    /// True when the law is affine in the command (an offset).
    fn affine(&self) -> bool {
        false
    }
}

struct OnInput<L> {
    input: usize,
    law: L,
}

impl<L: InputLaw> Extension for OnInput<L> {
    #[inline(always)]
    fn rhs<T: Real>(&self, inner: &Inner<T>, x: &[T], u: &[T], own: &[T], dx: &mut [T])
    where
        DynModel: Equations<T>,
    {
        let v = self.law.apply(u[self.input], own);
        inner.rhs_with(x, u, |b| b[self.input] = v, dx);
    }
    #[inline(always)]
    fn output<T: Real>(&self, inner: &Inner<T>, x: &[T], u: &[T], own: &[T], y: &mut [T])
    where
        DynModel: Equations<T>,
    {
        let v = self.law.apply(u[self.input], own);
        inner.output_with(x, u, |b| b[self.input] = v, y);
    }
    fn affine(&self) -> bool {
        self.law.affine()
    }
}

/// `inner` driven by `law(u[actuator])` on the context's actuator, with the `own`
/// parameters appended.
pub(crate) fn on_actuator<L: InputLaw>(
    inner: DynModel,
    ctx: &Context,
    effect: &str,
    own: Vec<ParamSpec>,
    law: L,
) -> Result<DynModel> {
    let (input, _) = ctx.actuator_in(&*inner)?;
    let names = Names::of(&*inner, effect, own);
    Ok(Wrapped::wrap(inner, names, OnInput { input, law }))
}
