//! The decoupled subsystems of the seeds as first-class models with named parameters.
//!
//! | model | states | inputs | parameters | source |
//! |---|---|---|---|---|
//! | [`Steering`] | `v r psi` | `delta_r` | `a11 a12 a21 a22 b1 b2` | HUGIN eq. 16-17 |
//! | [`Diving`] | `w q theta z` | `delta_s` | `c11 c12 c13 c21 c22 c23 d1 d2` | HUGIN eq. 22-23 |
//! | [`Speed`] | `u` | `n` | `X_u X_uu T_nn` | HUGIN eq. 9-10 |
//! | [`Dof`] | one velocity | `tau` | `m d1 d2 g` | Matsya eq. 80, MAKO eq. 6 |
//! | [`DofPose`] | one velocity and its pose (`r psi`, `w z`, ...) | `tau` | `m d1 d2 g` | the same, with `eta' = x` |
//! | [`FinLateral`] | `r psi` | `fin1..fin4` | `a1 b1 b2 b3 b4` | Gavia eq. 5 |
//! | [`FinLongitudinal`] | `q theta z` | `fin1..fin4` | `c1 c2 d1 d2 d3 d4` | Gavia eq. 6 |
//!
//! Every right-hand side is written once, generically over [`Real`], as a function of the
//! parameter vector ([`Parametric::f_with_params`]); [`Dynamics::f`] evaluates it at the
//! model's own parameters. Identification therefore gets `df/dx`, `df/du` and `df/dtheta`
//! exactly from one code path with [`crate::Dual`] numbers (see
//! [`crate::linearize::jacobians`] and [`crate::linearize::param_jacobian`]).
//!
//! The physical (non-lumped) forms [`SteeringPhysical`], [`DivingPhysical`] and
//! [`SpeedPhysical`] hold masses, added masses and hydrodynamic derivatives and map to the
//! lumped models.

use crate::error::Error;
use crate::real::Real;
use crate::system::Dynamics;
use nalgebra::SVector;

mod dof;
#[cfg(feature = "alloc")]
mod file;
mod fins;
mod lumped;
mod physical;

pub use dof::{Axis, Dof, DofPose};
#[cfg(feature = "alloc")]
pub use file::SubsystemFile;
pub use fins::{FinLateral, FinLongitudinal};
pub use lumped::{Diving, Speed, Steering};
pub use physical::{DivingPhysical, SpeedPhysical, SteeringPhysical};

/// A model whose right-hand side can be evaluated as a function of its parameter vector, so
/// that identification can differentiate with respect to the parameters.
///
/// The parameter vector is a slice in the order of [`Parametric::param_names`]; its length is
/// [`Parametric::n_params`]. `f_with_params(x, u, theta)` with `theta` = the model's own
/// parameters equals [`Dynamics::f`]`(x, u)` exactly (it is the same code).
///
/// To get `df/dtheta_j` at `(x, u)`, evaluate `f_with_params` with `x`, `u` as constant dual
/// numbers and `theta_j` seeded with derivative one ([`crate::linearize::param_jacobian`]
/// does this for every `j`).
pub trait Parametric<const NX: usize, const NU: usize>: Dynamics<NX, NU> {
    /// The parameter names, in vector order (the names of the identification report).
    fn param_names(&self) -> &'static [&'static str];
    /// Number of parameters.
    fn n_params(&self) -> usize {
        self.param_names().len()
    }
    /// Writes the current parameter values into `out[..n_params]`.
    ///
    /// # Panics
    /// When `out` is shorter than [`Parametric::n_params`].
    fn params_into(&self, out: &mut [f64]);
    /// True when `f_with_params(x, u, theta)` is affine in `x` and `u` for every `theta`
    /// (`x' = A(theta) x + B(theta) u + c(theta)`): a linear time-invariant model, which
    /// identification simulates exactly instead of integrating it. Default `false`.
    fn is_affine(&self) -> bool {
        false
    }
    /// Sets every parameter from `theta` (length [`Parametric::n_params`], finite values).
    fn set_params(&mut self, theta: &[f64]) -> Result<(), Error>;
    /// `x' = f(x, u; theta)`, with `theta.len() == n_params()`.
    fn f_with_params<T: Real>(
        &self,
        x: &SVector<T, NX>,
        u: &SVector<T, NU>,
        theta: &[T],
    ) -> SVector<T, NX>;
}

/// Checks that every value is finite, naming the first one that is not.
pub(crate) fn check_finite(names: &[&'static str], values: &[f64]) -> Result<(), Error> {
    match names.iter().zip(values).find(|(_, v)| !v.is_finite()) {
        Some((&field, _)) => Err(Error::NotFinite { field }),
        None => Ok(()),
    }
}

/// Implements the parameter vector view and [`Dynamics`] for a model with `f64` parameter
/// fields and an inherent `fn rhs<T: Real>(&self, x, u, theta: &[T])`.
///
/// Generates `PARAM_NAMES`, `params()`, [`Parametric`], [`Dynamics`] (the RHS at the model's
/// own parameters) and [`crate::System`]. `affine: true` declares the RHS affine in `x` and
/// `u` ([`Parametric::is_affine`]; a test checks every declaration).
macro_rules! parametric_model {
    (
        $ty:ident, $name:literal, $nx:literal, $nu:literal, [$($field:ident),+ $(,)?],
        affine: $affine:literal $(,)?
    ) => {
        impl $ty {
            /// Model name, as addressed by the CLI and in reports.
            pub const NAME: &'static str = $name;
            /// The parameter names, in vector order.
            pub const PARAM_NAMES: &'static [&'static str] = &[$(stringify!($field)),+];
            /// The parameter vector, in the order of [`Self::PARAM_NAMES`].
            pub fn params(&self) -> [f64; { [$(stringify!($field)),+].len() }] {
                [$(self.$field),+]
            }
        }

        impl $crate::models::Parametric<$nx, $nu> for $ty {
            fn param_names(&self) -> &'static [&'static str] {
                Self::PARAM_NAMES
            }
            fn is_affine(&self) -> bool {
                $affine
            }
            fn params_into(&self, out: &mut [f64]) {
                let p = self.params();
                out[..p.len()].copy_from_slice(&p);
            }
            #[allow(non_snake_case)]
            fn set_params(&mut self, theta: &[f64]) -> Result<(), $crate::error::Error> {
                let &[$($field),+] = theta else {
                    return Err($crate::error::Error::ParamCount {
                        model: $name,
                        expected: Self::PARAM_NAMES.len(),
                        got: theta.len(),
                    });
                };
                $crate::models::check_finite(Self::PARAM_NAMES, theta)?;
                $(self.$field = $field;)+
                Ok(())
            }
            #[inline]
            fn f_with_params<T: $crate::real::Real>(
                &self,
                x: &nalgebra::SVector<T, $nx>,
                u: &nalgebra::SVector<T, $nu>,
                theta: &[T],
            ) -> nalgebra::SVector<T, $nx> {
                self.rhs(x, u, theta)
            }
        }

        impl $crate::system::Dynamics<$nx, $nu> for $ty {
            #[inline]
            fn f<T: $crate::real::Real>(
                &self,
                x: &nalgebra::SVector<T, $nx>,
                u: &nalgebra::SVector<T, $nu>,
            ) -> nalgebra::SVector<T, $nx> {
                let theta = self.params().map(T::from_f64);
                self.rhs(x, u, &theta)
            }
        }

        $crate::impl_system_for_dynamics!($ty, $nx, $nu);
    };
}
pub(crate) use parametric_model;
