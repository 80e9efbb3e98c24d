//! The `System` trait every model implements, and the state vectors integrators work on.

use crate::real::Real;
use nalgebra::SVector;

/// A state vector the integrators can operate on: fixed-size (`SVector`) in the simulation
/// path, heap-backed (`DVector`, with the `alloc` feature) for identification, where the state
/// size depends on the number of parameters.
pub trait OdeState: Clone {
    /// The components.
    fn as_slice(&self) -> &[f64];
    /// The components, mutable.
    fn as_mut_slice(&mut self) -> &mut [f64];
}

impl<const N: usize> OdeState for SVector<f64, N> {
    #[inline(always)]
    fn as_slice(&self) -> &[f64] {
        self.as_slice()
    }
    #[inline(always)]
    fn as_mut_slice(&mut self) -> &mut [f64] {
        self.as_mut_slice()
    }
}

#[cfg(feature = "alloc")]
impl OdeState for nalgebra::DVector<f64> {
    fn as_slice(&self) -> &[f64] {
        self.as_slice()
    }
    fn as_mut_slice(&mut self) -> &mut [f64] {
        self.as_mut_slice()
    }
}

/// A dynamical system `x' = f(t, x, u)` with an input `u` held constant over each step
/// (piecewise-constant inputs; the simulation driver ends steps at input changes).
pub trait System {
    /// State vector type.
    type State: OdeState;
    /// Input type (commands held constant over a step).
    type Input: Clone;
    /// Writes `f(t, x, u)` into `dxdt`.
    fn rhs(&self, t_secs: f64, x: &Self::State, u: &Self::Input, dxdt: &mut Self::State);
    /// Puts a state back on its manifold after an accepted step (e.g. renormalises a unit
    /// quaternion). Returns true when it changed the state. Default: nothing to do.
    fn project(&self, _x: &mut Self::State) -> bool {
        false
    }
}

/// A time-invariant model whose right-hand side is written once, generically over the scalar
/// [`Real`], so that it runs on `f64` for simulation and on dual numbers for exact Jacobians.
///
/// `NX` is the number of states, `NU` the number of inputs.
pub trait Dynamics<const NX: usize, const NU: usize> {
    /// `x' = f(x, u)`.
    fn f<T: Real>(&self, x: &SVector<T, NX>, u: &SVector<T, NU>) -> SVector<T, NX>;
}

/// Implements [`System`] (state `SVector<f64, NX>`, input `SVector<f64, NU>`) for a type that
/// implements [`Dynamics<NX, NU>`].
#[macro_export]
macro_rules! impl_system_for_dynamics {
    ($ty:ty, $nx:expr, $nu:expr) => {
        impl $crate::system::System for $ty {
            type State = nalgebra::SVector<f64, { $nx }>;
            type Input = nalgebra::SVector<f64, { $nu }>;
            // A thin wrapper: always inlined, so where `f` is inlined too (the integrators' RK4
            // path) the derivative is formed in place of the stage buffer.
            #[inline(always)]
            fn rhs(&self, _t: f64, x: &Self::State, u: &Self::Input, dxdt: &mut Self::State) {
                *dxdt = <Self as $crate::system::Dynamics<{ $nx }, { $nu }>>::f(self, x, u);
            }
        }
    };
}
