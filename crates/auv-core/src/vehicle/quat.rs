//! The vehicle with a unit-quaternion attitude: no singularity at `theta = ±90 deg`.

use nalgebra::SVector;

use super::{Vehicle, fixed, idx, idx_quat};
use crate::actuators::MAX_ACTUATORS;
use crate::kinematics::{
    euler_from_quat, mat3_mul_vec, quat_from_euler, quat_rates, rotation_quat,
};
use crate::real::Real;
use crate::system::{Dynamics, System};

/// [`Vehicle`] on the state `[x y z | qw qx qy qz | u v w p q r | a_0..a_7]` (see
/// [`idx_quat`]). The right-hand side uses `R(q / |q|)`; [`System::project`] renormalises the
/// quaternion after every accepted step.
#[derive(Debug, Clone)]
pub struct VehicleQuat {
    /// The vehicle.
    pub vehicle: Vehicle,
}

impl VehicleQuat {
    /// Wraps a vehicle.
    pub fn new(vehicle: Vehicle) -> Self {
        Self { vehicle }
    }

    /// The quaternion state of an Euler state.
    pub fn from_euler_state(x: &SVector<f64, 20>) -> SVector<f64, 21> {
        let q = quat_from_euler(x[idx::PHI], x[idx::THETA], x[idx::PSI]);
        let mut y = SVector::<f64, 21>::zeros();
        for i in 0..3 {
            y[i] = x[i];
        }
        for i in 0..4 {
            y[idx_quat::QW + i] = q[i];
        }
        for i in 0..6 {
            y[idx_quat::U + i] = x[idx::U + i];
        }
        for i in 0..MAX_ACTUATORS {
            y[idx_quat::ACT + i] = x[idx::ACT + i];
        }
        y
    }

    /// The Euler state of a quaternion state (angles from the normalised quaternion).
    pub fn to_euler_state(y: &SVector<f64, 21>) -> SVector<f64, 20> {
        let q = [
            y[idx_quat::QW],
            y[idx_quat::QX],
            y[idx_quat::QY],
            y[idx_quat::QZ],
        ];
        let n = libm::sqrt(q.iter().map(|v| v * v).sum());
        let e = euler_from_quat(&q.map(|v| v / n));
        let mut x = SVector::<f64, 20>::zeros();
        for i in 0..3 {
            x[i] = y[i];
            x[idx::PHI + i] = e[i];
        }
        for i in 0..6 {
            x[idx::U + i] = y[idx_quat::U + i];
        }
        for i in 0..MAX_ACTUATORS {
            x[idx::ACT + i] = y[idx_quat::ACT + i];
        }
        x
    }
}

impl Dynamics<21, 8> for VehicleQuat {
    #[inline]
    fn f<T: Real>(&self, x: &SVector<T, 21>, u: &SVector<T, 8>) -> SVector<T, 21> {
        let q = [
            x[idx_quat::QW],
            x[idx_quat::QX],
            x[idx_quat::QY],
            x[idx_quat::QZ],
        ];
        let n2 = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3];
        let inv = T::one() / n2.sqrt();
        let qn = q.map(|v| v * inv);
        let r = rotation_quat(&qn);
        let nu: [T; 6] = core::array::from_fn(|i| x[idx_quat::U + i]);
        let a = fixed::<T, MAX_ACTUATORS>(&x.as_slice()[idx_quat::ACT..]);
        let uu = fixed::<T, MAX_ACTUATORS>(u.as_slice());
        let (nu_dot, a_dot) = self.vehicle.body_rates(&r, &nu, a, uu);
        let p_dot = mat3_mul_vec(&r, &[nu[0], nu[1], nu[2]]);
        let q_dot = quat_rates(&q, &[nu[3], nu[4], nu[5]]);
        let mut dx = SVector::<T, 21>::zeros();
        for i in 0..3 {
            dx[i] = p_dot[i];
        }
        for i in 0..4 {
            dx[idx_quat::QW + i] = q_dot[i];
        }
        for i in 0..6 {
            dx[idx_quat::U + i] = nu_dot[i];
        }
        for i in 0..MAX_ACTUATORS {
            dx[idx_quat::ACT + i] = a_dot[i];
        }
        dx
    }
}

impl System for VehicleQuat {
    type State = SVector<f64, 21>;
    type Input = SVector<f64, 8>;

    #[inline]
    fn rhs(&self, _t: f64, x: &Self::State, u: &Self::Input, dxdt: &mut Self::State) {
        *dxdt = <Self as Dynamics<21, 8>>::f(self, x, u);
    }

    fn project(&self, x: &mut Self::State) -> bool {
        let n2: f64 = (idx_quat::QW..=idx_quat::QZ).map(|i| x[i] * x[i]).sum();
        let n = libm::sqrt(n2);
        if n > 0.0 && n != 1.0 {
            for i in idx_quat::QW..=idx_quat::QZ {
                x[i] /= n;
            }
            true
        } else {
            false
        }
    }
}
