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

    /// The pose coordinate this axis's velocity integrates to in the decoupled model
    /// ([`DofPose`]): `z` for heave (`z' = w`), `phi`, `theta`, `psi` for roll, pitch and yaw
    /// (`phi' = p`, `theta' = q`, `psi' = r`), each exact at zero roll and pitch, the
    /// decoupled model's own assumption. `None` for surge and sway, whose NED positions `x`,
    /// `y` are not along the body axis once the vehicle has turned.
    pub const fn pose_name(self) -> Option<&'static str> {
        match self {
            Axis::Surge | Axis::Sway => None,
            Axis::Heave => Some("z"),
            Axis::Roll => Some("phi"),
            Axis::Pitch => Some("theta"),
            Axis::Yaw => Some("psi"),
        }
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
        SVector::from([acceleration(x[0], u[0], p)])
    }
}

/// `x' = (tau - d1 x - d2 |x| x - g) / m` with `p = [m, d1, d2, g]`: the one equation of
/// [`Dof`] and [`DofPose`].
#[inline]
fn acceleration<T: Real>(x: T, tau: T, p: &[T]) -> T {
    (tau - p[1] * x - p[2] * x.sq_signed() - p[3]) / p[0]
}

/// [`Dof`] with its pose coordinate as a second, integrated state:
///
/// ```text
/// m x' + d1 x + d2 |x| x + g = tau
/// eta' = x
/// ```
///
/// States `[x eta]`: the velocity along [`DofPose::axis`] (m/s or rad/s) and the pose it
/// integrates to ([`Axis::pose_name`]: depth `z` in m for heave, `phi`, `theta`, `psi` in rad
/// for roll, pitch and yaw); input `[tau]` (N or N m). The same parameters as [`Dof`], so a
/// degree of freedom is identified from the pose alone when its velocity is not logged (a
/// heading without a yaw rate, a depth without a heave velocity). `eta' = x` is the
/// kinematics at zero roll and pitch, the decoupled model's own assumption.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DofPose {
    /// The degree of freedom (heave, roll, pitch or yaw: the ones with a pose along them).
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

parametric_model!(DofPose, "dof", 2, 1, [m, d1, d2, g], affine: false);

impl DofPose {
    /// `dof` with its pose as a second state; `None` for surge and sway (no pose along the
    /// axis, [`Axis::pose_name`]).
    pub fn new(dof: Dof) -> Option<Self> {
        dof.axis.pose_name()?;
        Some(Self {
            axis: dof.axis,
            m: dof.m,
            d1: dof.d1,
            d2: dof.d2,
            g: dof.g,
        })
    }

    /// The single-state model with the same parameters (what a subsystem file holds).
    pub fn dof(&self) -> Dof {
        Dof {
            axis: self.axis,
            m: self.m,
            d1: self.d1,
            d2: self.d2,
            g: self.g,
        }
    }

    /// The state names: the velocity and the pose (`["r", "psi"]` for yaw).
    pub fn state_names(&self) -> [&'static str; 2] {
        [
            self.axis.velocity_name(),
            self.axis.pose_name().unwrap_or("pose"),
        ]
    }

    fn rhs<T: Real>(&self, x: &SVector<T, 2>, u: &SVector<T, 1>, p: &[T]) -> SVector<T, 2> {
        SVector::from([acceleration(x[0], u[0], p), x[0]])
    }
}
