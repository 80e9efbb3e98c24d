//! One decoupled degree of freedom (seed 000 eq. 80, seed 003 eq. 6).

use super::{check_finite, parametric_model};
use crate::error::Error;
use crate::real::Real;
use nalgebra::SVector;
use serde::{Deserialize, Serialize};

/// A body axis: the degree of freedom of a [`Dof`] model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Axis {
    /// Surge, velocity `u` (m/s), force `X` (N).
    Surge,
    /// Sway, velocity `v` (m/s), force `Y` (N).
    Sway,
    /// Heave, velocity `w` (m/s), force `Z` (N).
    Heave,
    /// Roll, rate `p` (rad/s), moment `K` (N m).
    Roll,
    /// Pitch, rate `q` (rad/s), moment `M` (N m).
    Pitch,
    /// Yaw, rate `r` (rad/s), moment `N` (N m).
    Yaw,
}

impl Axis {
    /// All axes, in the order of the body velocity vector `[u v w p q r]`.
    pub const ALL: [Axis; 6] = [
        Axis::Surge,
        Axis::Sway,
        Axis::Heave,
        Axis::Roll,
        Axis::Pitch,
        Axis::Yaw,
    ];

    /// The axis name (`surge` ... `yaw`), as in `dof:<axis>`.
    pub const fn name(self) -> &'static str {
        match self {
            Axis::Surge => "surge",
            Axis::Sway => "sway",
            Axis::Heave => "heave",
            Axis::Roll => "roll",
            Axis::Pitch => "pitch",
            Axis::Yaw => "yaw",
        }
    }

    /// The SNAME velocity along this axis (`u v w p q r`): the data column of the state.
    pub const fn velocity_name(self) -> &'static str {
        match self {
            Axis::Surge => "u",
            Axis::Sway => "v",
            Axis::Heave => "w",
            Axis::Roll => "p",
            Axis::Pitch => "q",
            Axis::Yaw => "r",
        }
    }

    /// Index into the body velocity vector `[u v w p q r]`.
    pub const fn index(self) -> usize {
        self as usize
    }

    /// True for roll, pitch and yaw (state in rad/s, input in N m).
    pub const fn is_rotation(self) -> bool {
        self.index() >= 3
    }

    /// Parses an axis name (`surge`) or its velocity name (`u`).
    pub fn from_name(s: &str) -> Option<Axis> {
        Axis::ALL
            .into_iter()
            .find(|a| a.name() == s || a.velocity_name() == s)
    }
}

/// One decoupled degree of freedom:
///
/// ```text
/// m x' + d1 x + d2 |x| x + g = tau
/// ```
///
/// State `[x]`, the velocity along [`Dof::axis`] (m/s or rad/s); input `[tau]`, the force or
/// moment (N or N m). `m` includes the added mass, `d1` and `d2` are positive for damping
/// (the seeds' signs: drag opposes motion), `g` is the constant net gravity-buoyancy load
/// (`W - B` in heave; the seeds treat it as constant in every DOF, so a restoring moment that
/// depends on the angle is not part of this model).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Dof {
    /// The degree of freedom.
    pub axis: Axis,
    /// Mass plus added mass, kg (or inertia plus added inertia, kg m^2). Must be positive.
    pub m: f64,
    /// Linear damping, N s/m (N m s/rad).
    pub d1: f64,
    /// Quadratic damping, N s^2/m^2 (N m s^2/rad^2).
    pub d2: f64,
    /// Constant gravity and buoyancy load, N (N m).
    #[serde(default)]
    pub g: f64,
}

parametric_model!(Dof, "dof", 1, 1, [m, d1, d2, g], affine: false);

impl Dof {
    /// Every parameter is finite and `m` is positive.
    pub fn validate(&self) -> Result<(), Error> {
        check_finite(Self::PARAM_NAMES, &self.params())?;
        if self.m <= 0.0 {
            return Err(Error::InvalidParameter {
                field: "m",
                value: self.m,
                expected: "> 0",
            });
        }
        Ok(())
    }

    /// The load that holds velocity `x` steady: `d1 x + d2 |x| x + g` (N or N m).
    pub fn steady_tau(&self, x: f64) -> f64 {
        self.d1 * x + self.d2 * x.abs() * x + self.g
    }

    fn rhs<T: Real>(&self, x: &SVector<T, 1>, u: &SVector<T, 1>, p: &[T]) -> SVector<T, 1> {
        let v = x[0];
        SVector::from([(u[0] - p[1] * v - p[2] * v.sq_signed() - p[3]) / p[0]])
    }
}
