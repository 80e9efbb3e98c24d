//! The lumped linear subsystems of HUGIN (seed 001): steering (eq. 17), diving (eq. 23) and
//! speed (eq. 9-10 divided by the surge mass).

use super::{check_finite, parametric_model};
use crate::error::Error;
use crate::real::Real;
use nalgebra::SVector;
use serde::{Deserialize, Serialize};

/// Lumped linear steering model (seed 001 eq. 17), at constant cruise speed `u0`:
///
/// ```text
/// v'   = a11 v + a12 r + b1 delta_r
/// r'   = a21 v + a22 r + b2 delta_r
/// psi' = r
/// ```
///
/// States `[v r psi]` (m/s, rad/s, rad), input `[delta_r]` (rad). The coefficients are the
/// rows of `-M^-1 N` and `M^-1 b` of eq. 16 ([`super::SteeringPhysical::to_lumped`]); they
/// depend on `u0`, which is recorded but not used by the dynamics.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Steering {
    /// Cruise speed the coefficients hold at, m/s. `None`: take the mean `u` of the data.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub u0: Option<f64>,
    /// `dv'/dv`, 1/s.
    pub a11: f64,
    /// `dv'/dr`, (m/s^2)/(rad/s) = m/(s rad).
    pub a12: f64,
    /// `dr'/dv`, (rad/s^2)/(m/s) = rad/(m s).
    pub a21: f64,
    /// `dr'/dr`, 1/s.
    pub a22: f64,
    /// `dv'/d delta_r`, m/s^2 per rad.
    pub b1: f64,
    /// `dr'/d delta_r`, 1/s^2 (rad/s^2 per rad).
    pub b2: f64,
}

parametric_model!(
    Steering,
    "steering",
    3,
    1,
    [a11, a12, a21, a22, b1, b2],
    affine: true
);

impl Steering {
    /// State names, in state order.
    pub const STATE_NAMES: [&'static str; 3] = ["v", "r", "psi"];
    /// Input names, in input order.
    pub const INPUT_NAMES: [&'static str; 1] = ["delta_r"];

    /// The system matrix of the `[v r]` part, `[[a11 a12] [a21 a22]]`.
    pub fn a_matrix(&self) -> nalgebra::Matrix2<f64> {
        nalgebra::Matrix2::new(self.a11, self.a12, self.a21, self.a22)
    }

    /// The input matrix of the `[v r]` part, `[b1 b2]^T`.
    pub fn b_vector(&self) -> nalgebra::Vector2<f64> {
        nalgebra::Vector2::new(self.b1, self.b2)
    }

    /// Every parameter (and `u0` when given) is finite.
    pub fn validate(&self) -> Result<(), Error> {
        check_finite(Self::PARAM_NAMES, &self.params())?;
        check_finite(&["u0"], &[self.u0.unwrap_or(0.0)])
    }

    fn rhs<T: Real>(&self, x: &SVector<T, 3>, u: &SVector<T, 1>, p: &[T]) -> SVector<T, 3> {
        let (v, r, dr) = (x[0], x[1], u[0]);
        SVector::from([
            p[0] * v + p[1] * r + p[4] * dr,
            p[2] * v + p[3] * r + p[5] * dr,
            r,
        ])
    }
}

/// Lumped linear diving model (seed 001 eq. 23), at constant cruise speed `u0`:
///
/// ```text
/// w'     = c11 w + c12 q + c13 theta + d1 delta_s
/// q'     = c21 w + c22 q + c23 theta + d2 delta_s
/// theta' = q
/// z'     = w - u0 theta
/// ```
///
/// States `[w q theta z]` (m/s, rad/s, rad, m down), input `[delta_s]` (rad). `c13`, `c23`
/// carry the restoring (metacentric) terms: `c23 = -BG_z W / (I_y - M_qdot)` when `M_wdot`
/// vanishes. `z' = w - u0 theta` is the small-angle form of `-u sin(theta) + w cos(theta)`
/// of eq. 23; Gavia's eq. 6 is the special case without `w`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Diving {
    /// Cruise speed, m/s (enters `z'`).
    pub u0: f64,
    /// `dw'/dw`, 1/s.
    pub c11: f64,
    /// `dw'/dq`, m/(s rad).
    pub c12: f64,
    /// `dw'/dtheta`, m/s^2 per rad.
    pub c13: f64,
    /// `dq'/dw`, rad/(m s).
    pub c21: f64,
    /// `dq'/dq`, 1/s.
    pub c22: f64,
    /// `dq'/dtheta`, 1/s^2 (restoring when negative).
    pub c23: f64,
    /// `dw'/d delta_s`, m/s^2 per rad.
    pub d1: f64,
    /// `dq'/d delta_s`, 1/s^2.
    pub d2: f64,
}

parametric_model!(
    Diving,
    "diving",
    4,
    1,
    [c11, c12, c13, c21, c22, c23, d1, d2],
    affine: true
);

impl Diving {
    /// State names, in state order.
    pub const STATE_NAMES: [&'static str; 4] = ["w", "q", "theta", "z"];
    /// Input names, in input order.
    pub const INPUT_NAMES: [&'static str; 1] = ["delta_s"];

    /// Every parameter and `u0` is finite.
    pub fn validate(&self) -> Result<(), Error> {
        check_finite(Self::PARAM_NAMES, &self.params())?;
        check_finite(&["u0"], &[self.u0])
    }

    fn rhs<T: Real>(&self, x: &SVector<T, 4>, u: &SVector<T, 1>, p: &[T]) -> SVector<T, 4> {
        let (w, q, th, ds) = (x[0], x[1], x[2], u[0]);
        SVector::from([
            p[0] * w + p[1] * q + p[2] * th + p[6] * ds,
            p[3] * w + p[4] * q + p[5] * th + p[7] * ds,
            q,
            w - th * self.u0,
        ])
    }
}

/// Lumped speed (surge) model (seed 001 eq. 9-10 divided by `m - X_udot`, with
/// `T_|n|u = 0` and `T_loss = 0`):
///
/// ```text
/// u' = X_u u + X_uu |u| u + T_nn |n| n
/// ```
///
/// State `[u]` (m/s), input `[n]` (propeller, rev/s). The lumped coefficients are the
/// physical ones per unit surge mass ([`super::SpeedPhysical::to_lumped`]); damping makes
/// `X_u` and `X_uu` negative.
#[allow(non_snake_case)]
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Speed {
    /// Linear damping per unit mass, 1/s (negative).
    pub X_u: f64,
    /// Quadratic damping per unit mass, 1/m (negative).
    pub X_uu: f64,
    /// Thrust coefficient per unit mass, m (m/s^2 per (rev/s)^2).
    pub T_nn: f64,
}

parametric_model!(Speed, "speed", 1, 1, [X_u, X_uu, T_nn], affine: false);

impl Speed {
    /// State names, in state order.
    pub const STATE_NAMES: [&'static str; 1] = ["u"];
    /// Input names, in input order.
    pub const INPUT_NAMES: [&'static str; 1] = ["n"];

    /// Every parameter is finite.
    pub fn validate(&self) -> Result<(), Error> {
        check_finite(Self::PARAM_NAMES, &self.params())
    }

    /// The propeller speed that holds surge speed `u_mps` steady (rev/s, sign of the thrust
    /// needed), or `None` when the model has no thrust (`T_nn = 0`).
    pub fn steady_n(&self, u_mps: f64) -> Option<f64> {
        if self.T_nn == 0.0 {
            return None;
        }
        // T_nn |n| n = -(X_u u + X_uu |u| u)
        let need = -(self.X_u * u_mps + self.X_uu * u_mps.abs() * u_mps) / self.T_nn;
        Some(need.signum() * libm::sqrt(need.abs()))
    }

    fn rhs<T: Real>(&self, x: &SVector<T, 1>, u: &SVector<T, 1>, p: &[T]) -> SVector<T, 1> {
        SVector::from([p[0] * x[0] + p[1] * x[0].sq_signed() + p[2] * u[0].sq_signed()])
    }
}
