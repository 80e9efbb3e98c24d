//! The Gavia lateral and longitudinal models with four independent fins (seed 002 eq. 5-8,
//! Table 2).
//!
//! Seed 002 reads its fin angles in degrees ("four independent values in degrees"), so its
//! Table 2 gains `b_i`, `d_i` are per degree. These models take radians like everything else;
//! a file holding Table 2 multiplies the gains by `180/pi` (see `vehicles/gavia.toml`).
//!
//! The seed also decides stability from "eigenvalues not equal to zero"; the zero eigenvalues
//! are the heading and depth integrators (marginal), the others are negative (stable).

use super::lumped::Diving;
use super::{check_finite, parametric_model};
use crate::error::Error;
use crate::real::Real;
use nalgebra::SVector;
use serde::{Deserialize, Serialize};

/// Fin input names, in input order (`fin1`..`fin4`, rad).
pub const FIN_NAMES: [&str; 4] = ["fin1", "fin2", "fin3", "fin4"];

/// Gavia lateral (yaw) model, seed 002 eq. 5, sway neglected:
///
/// ```text
/// r'   = a1 r + b1 fin1 + b2 fin2 + b3 fin3 + b4 fin4
/// psi' = r
/// ```
///
/// States `[r psi]` (rad/s, rad), inputs `[fin1 fin2 fin3 fin4]` (rad).
/// `a1 = N_r / (I_zz - N_rdot)`, `b_i = N_delta_i / (I_zz - N_rdot)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FinLateral {
    /// Yaw damping per unit inertia, 1/s.
    pub a1: f64,
    /// Yaw acceleration per rad of fin 1, 1/s^2.
    pub b1: f64,
    /// Yaw acceleration per rad of fin 2, 1/s^2.
    pub b2: f64,
    /// Yaw acceleration per rad of fin 3, 1/s^2.
    pub b3: f64,
    /// Yaw acceleration per rad of fin 4, 1/s^2.
    pub b4: f64,
}

parametric_model!(FinLateral, "lateral", 2, 4, [a1, b1, b2, b3, b4], affine: true);

impl FinLateral {
    /// State names, in state order.
    pub const STATE_NAMES: [&'static str; 2] = ["r", "psi"];
    /// Input names, in input order.
    pub const INPUT_NAMES: [&'static str; 4] = FIN_NAMES;

    /// Every parameter is finite.
    pub fn validate(&self) -> Result<(), Error> {
        check_finite(Self::PARAM_NAMES, &self.params())
    }

    fn rhs<T: Real>(&self, x: &SVector<T, 2>, u: &SVector<T, 4>, p: &[T]) -> SVector<T, 2> {
        let r = x[0];
        let fins = p[1] * u[0] + p[2] * u[1] + p[3] * u[2] + p[4] * u[3];
        SVector::from([p[0] * r + fins, r])
    }
}

/// Gavia longitudinal (pitch-depth) model, seed 002 eq. 6, heave velocity neglected:
///
/// ```text
/// q'     = c1 q + c2 theta + d1 fin1 + d2 fin2 + d3 fin3 + d4 fin4
/// theta' = q
/// z'     = -u0 theta
/// ```
///
/// States `[q theta z]` (rad/s, rad, m down), inputs `[fin1 fin2 fin3 fin4]` (rad).
/// `c1 = M_q / (I_yy - M_qdot)`, `c2 = -BG_z W / (I_yy - M_qdot)` (restoring when negative),
/// `d_i = M_delta_i / (I_yy - M_qdot)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FinLongitudinal {
    /// Forward speed, m/s (enters `z'`).
    pub u0: f64,
    /// Pitch damping per unit inertia, 1/s.
    pub c1: f64,
    /// Restoring per unit inertia, 1/s^2.
    pub c2: f64,
    /// Pitch acceleration per rad of fin 1, 1/s^2.
    pub d1: f64,
    /// Pitch acceleration per rad of fin 2, 1/s^2.
    pub d2: f64,
    /// Pitch acceleration per rad of fin 3, 1/s^2.
    pub d3: f64,
    /// Pitch acceleration per rad of fin 4, 1/s^2.
    pub d4: f64,
}

parametric_model!(
    FinLongitudinal,
    "longitudinal",
    3,
    4,
    [c1, c2, d1, d2, d3, d4],
    affine: true
);

impl FinLongitudinal {
    /// State names, in state order.
    pub const STATE_NAMES: [&'static str; 3] = ["q", "theta", "z"];
    /// Input names, in input order.
    pub const INPUT_NAMES: [&'static str; 4] = FIN_NAMES;

    /// Every parameter and `u0` is finite.
    pub fn validate(&self) -> Result<(), Error> {
        check_finite(Self::PARAM_NAMES, &self.params())?;
        check_finite(&["u0"], &[self.u0])
    }

    /// The equivalent single-input [`Diving`] model when the fins move together as
    /// `fin_i = mix_i delta_s` (e.g. `mix = [1, -1, -1, 1]` for a stern plane on an X-wing
    /// whose fin signs alternate): `c22 = c1`, `c23 = c2`, `d2 = sum d_i mix_i`, and every
    /// heave term zero, so `w` stays zero from `w = 0`.
    pub fn to_diving(&self, mix: [f64; 4]) -> Diving {
        Diving {
            u0: self.u0,
            c11: 0.0,
            c12: 0.0,
            c13: 0.0,
            c21: 0.0,
            c22: self.c1,
            c23: self.c2,
            d1: 0.0,
            d2: self.d1 * mix[0] + self.d2 * mix[1] + self.d3 * mix[2] + self.d4 * mix[3],
        }
    }

    fn rhs<T: Real>(&self, x: &SVector<T, 3>, u: &SVector<T, 4>, p: &[T]) -> SVector<T, 3> {
        let (q, th) = (x[0], x[1]);
        let fins = p[2] * u[0] + p[3] * u[1] + p[4] * u[2] + p[5] * u[3];
        SVector::from([p[0] * q + p[1] * th + fins, q, -(th * self.u0)])
    }
}
