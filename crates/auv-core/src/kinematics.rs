//! NED kinematics: ZYX Euler angles with `J(eta)`, and unit quaternions (Fossen 2021, ch. 2).
//!
//! `eta = [x y z phi theta psi]`: NED position (m) and ZYX Euler angles (rad); `nu = [u v w p q
//! r]`: body-fixed velocities (m/s, rad/s). `eta' = J(eta) nu` with `J = diag(R_zyx, T_theta)`.
//! The Euler rate map `T_theta` is singular at `theta = ±90 deg`; the quaternion form
//! `q' = 0.5 q ⊗ (0, omega)` is not.
//!
//! Matrices are plain row-major arrays so that the same code runs on `f64` and on
//! [`Dual`](crate::Dual) numbers without allocation.

use crate::real::Real;

/// `a` wrapped to `(-pi, pi]`, rad: the one angle wrap of the crate (heading errors of the
/// PID heading controller, the zig-zag's heading deviation).
pub fn wrap_pi(a: f64) -> f64 {
    use core::f64::consts::PI;
    let w = a - 2.0 * PI * libm::round(a / (2.0 * PI));
    if w <= -PI { w + 2.0 * PI } else { w }
}

/// A 3x3 matrix, row-major: `m[row][col]`.
pub type Mat3<T> = [[T; 3]; 3];

/// Sines and cosines of the Euler angles, computed once per right-hand side.
#[derive(Debug, Clone, Copy)]
pub struct EulerTrig<T> {
    /// `sin phi`, `cos phi`.
    pub sphi: T,
    /// Cosine of roll.
    pub cphi: T,
    /// `sin theta`.
    pub sth: T,
    /// `cos theta`.
    pub cth: T,
    /// `sin psi`.
    pub spsi: T,
    /// `cos psi`.
    pub cpsi: T,
}

impl<T: Real> EulerTrig<T> {
    /// The sines and cosines of roll `phi`, pitch `theta` and yaw `psi` (rad).
    #[inline(always)]
    pub fn new(phi: T, theta: T, psi: T) -> Self {
        let (sphi, cphi) = phi.sin_cos();
        let (sth, cth) = theta.sin_cos();
        let (spsi, cpsi) = psi.sin_cos();
        Self {
            sphi,
            cphi,
            sth,
            cth,
            spsi,
            cpsi,
        }
    }

    /// `R_zyx(phi, theta, psi)`: rotation `ned_from_body` (Fossen eq. 2.18).
    #[inline(always)]
    pub fn ned_from_body(&self) -> Mat3<T> {
        let Self {
            sphi,
            cphi,
            sth,
            cth,
            spsi,
            cpsi,
        } = *self;
        [
            [
                cpsi * cth,
                -spsi * cphi + cpsi * sth * sphi,
                spsi * sphi + cpsi * cphi * sth,
            ],
            [
                spsi * cth,
                cpsi * cphi + sphi * sth * spsi,
                -cpsi * sphi + sth * spsi * cphi,
            ],
            [-sth, cth * sphi, cth * cphi],
        ]
    }

    /// `T_theta(phi, theta)`: body rates to Euler angle rates (Fossen eq. 2.28). Singular at
    /// `cos theta = 0`.
    #[inline(always)]
    pub fn euler_rates_from_body(&self) -> Mat3<T> {
        let Self {
            sphi,
            cphi,
            sth,
            cth,
            ..
        } = *self;
        let z = T::zero();
        let o = T::one();
        let tth = sth / cth;
        [
            [o, sphi * tth, cphi * tth],
            [z, cphi, -sphi],
            [z, sphi / cth, cphi / cth],
        ]
    }
}

impl<T: Real> EulerTrig<T> {
    /// `[phi' theta' psi'] = T_theta [p q r]` (rad/s) without the zero and unit entries of
    /// `T_theta` (see [`EulerTrig::euler_rates_from_body`]).
    #[inline(always)]
    pub fn euler_rates(&self, w: &[T; 3]) -> [T; 3] {
        let Self {
            sphi,
            cphi,
            sth,
            cth,
            ..
        } = *self;
        let [p, q, r] = *w;
        // psi' = (sin phi q + cos phi r) / cos theta and phi' = p + sin theta psi': the same
        // rows with one division instead of three (divisions are the slowest arithmetic in
        // the right-hand side and wait on one another in the divider).
        let psi_dot = (sphi * q + cphi * r) / cth;
        [p + sth * psi_dot, cphi * q - sphi * r, psi_dot]
    }
}

/// `R_zyx(phi, theta, psi)` (`ned_from_body`), angles in rad.
pub fn rotation_zyx<T: Real>(phi: T, theta: T, psi: T) -> Mat3<T> {
    EulerTrig::new(phi, theta, psi).ned_from_body()
}

/// `T_theta(phi, theta)`: `[phi' theta' psi'] = T_theta [p q r]`.
pub fn euler_rate_matrix<T: Real>(phi: T, theta: T) -> Mat3<T> {
    EulerTrig::new(phi, theta, T::zero()).euler_rates_from_body()
}

/// `a b` for a 3x3 matrix and a 3-vector.
#[inline(always)]
pub fn mat3_mul_vec<T: Real>(m: &Mat3<T>, v: &[T; 3]) -> [T; 3] {
    [
        m[0][0] * v[0] + m[0][1] * v[1] + m[0][2] * v[2],
        m[1][0] * v[0] + m[1][1] * v[1] + m[1][2] * v[2],
        m[2][0] * v[0] + m[2][1] * v[1] + m[2][2] * v[2],
    ]
}

/// `a^T b` for a 3x3 matrix and a 3-vector (e.g. `body_from_ned` applied with `ned_from_body`).
#[inline(always)]
pub fn mat3_tr_mul_vec<T: Real>(m: &Mat3<T>, v: &[T; 3]) -> [T; 3] {
    [
        m[0][0] * v[0] + m[1][0] * v[1] + m[2][0] * v[2],
        m[0][1] * v[0] + m[1][1] * v[1] + m[2][1] * v[2],
        m[0][2] * v[0] + m[1][2] * v[1] + m[2][2] * v[2],
    ]
}

/// Cross product `a x b`.
#[inline(always)]
pub fn cross<T: Real>(a: &[T; 3], b: &[T; 3]) -> [T; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// `eta' = J(eta) nu` for ZYX Euler angles: `eta = [x y z phi theta psi]`, `nu = [u v w p q r]`.
pub fn eta_dot_euler<T: Real>(eta: &[T; 6], nu: &[T; 6]) -> [T; 6] {
    let tr = EulerTrig::new(eta[3], eta[4], eta[5]);
    let p = mat3_mul_vec(&tr.ned_from_body(), &[nu[0], nu[1], nu[2]]);
    let a = tr.euler_rates(&[nu[3], nu[4], nu[5]]);
    [p[0], p[1], p[2], a[0], a[1], a[2]]
}

/// `R(q)` (`ned_from_body`) of a unit quaternion `q = [qw qx qy qz]` (Fossen eq. 2.72). The
/// formula assumes `|q| = 1`.
#[inline(always)]
pub fn rotation_quat<T: Real>(q: &[T; 4]) -> Mat3<T> {
    let [w, x, y, z] = *q;
    let o = T::one();
    [
        [
            o - (y * y + z * z) * 2.0,
            (x * y - z * w) * 2.0,
            (x * z + y * w) * 2.0,
        ],
        [
            (x * y + z * w) * 2.0,
            o - (x * x + z * z) * 2.0,
            (y * z - x * w) * 2.0,
        ],
        [
            (x * z - y * w) * 2.0,
            (y * z + x * w) * 2.0,
            o - (x * x + y * y) * 2.0,
        ],
    ]
}

/// `q' = 0.5 q ⊗ (0, omega)` with body rates `omega = [p q r]` (rad/s) (Fossen eq. 2.78).
#[inline(always)]
pub fn quat_rates<T: Real>(q: &[T; 4], omega: &[T; 3]) -> [T; 4] {
    let [w, x, y, z] = *q;
    let [p, qq, r] = *omega;
    [
        (-x * p - y * qq - z * r) * 0.5,
        (w * p - z * qq + y * r) * 0.5,
        (z * p + w * qq - x * r) * 0.5,
        (-y * p + x * qq + w * r) * 0.5,
    ]
}

/// The unit quaternion `[qw qx qy qz]` of ZYX Euler angles (rad).
pub fn quat_from_euler(phi: f64, theta: f64, psi: f64) -> [f64; 4] {
    let (sr, cr) = (libm::sin(phi / 2.0), libm::cos(phi / 2.0));
    let (sp, cp) = (libm::sin(theta / 2.0), libm::cos(theta / 2.0));
    let (sy, cy) = (libm::sin(psi / 2.0), libm::cos(psi / 2.0));
    [
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    ]
}

/// ZYX Euler angles `[phi theta psi]` (rad) of a unit quaternion. At `theta = ±90 deg` roll
/// and yaw are not separable; this returns `theta = ±pi/2` and a consistent pair.
pub fn euler_from_quat(q: &[f64; 4]) -> [f64; 3] {
    let [w, x, y, z] = *q;
    let sth = (2.0 * (w * y - x * z)).clamp(-1.0, 1.0);
    let phi = libm::atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y));
    let theta = libm::asin(sth);
    let psi = libm::atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z));
    [phi, theta, psi]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mat_close(a: &Mat3<f64>, b: &Mat3<f64>, tol: f64) -> bool {
        (0..3).all(|i| (0..3).all(|j| (a[i][j] - b[i][j]).abs() < tol))
    }

    /// R_zyx is orthonormal and equals R_z R_y R_x built from elementary rotations; the
    /// quaternion of the same angles gives the same matrix (round-off 1e-15).
    #[test]
    fn rotation_matches_elementary_product_and_quaternion() {
        let (phi, th, psi) = (0.3, -0.7, 2.1);
        let r = rotation_zyx(phi, th, psi);
        let (c, s) = (libm::cos, libm::sin);
        let rx = [
            [1.0, 0.0, 0.0],
            [0.0, c(phi), -s(phi)],
            [0.0, s(phi), c(phi)],
        ];
        let ry = [[c(th), 0.0, s(th)], [0.0, 1.0, 0.0], [-s(th), 0.0, c(th)]];
        let rz = [
            [c(psi), -s(psi), 0.0],
            [s(psi), c(psi), 0.0],
            [0.0, 0.0, 1.0],
        ];
        let mul = |a: &Mat3<f64>, b: &Mat3<f64>| {
            let mut m = [[0.0; 3]; 3];
            for i in 0..3 {
                for j in 0..3 {
                    m[i][j] = (0..3).map(|k| a[i][k] * b[k][j]).sum();
                }
            }
            m
        };
        let prod = mul(&rz, &mul(&ry, &rx));
        assert!(mat_close(&r, &prod, 1e-14));
        let q = quat_from_euler(phi, th, psi);
        assert!(mat_close(&rotation_quat(&q), &r, 1e-14));
        let e = euler_from_quat(&q);
        assert!((e[0] - phi).abs() < 1e-13 && (e[1] - th).abs() < 1e-13);
        assert!((e[2] - psi).abs() < 1e-13);
    }

    /// Euler rates from T_theta equal the rates of the quaternion mapped back (chain rule,
    /// central difference step 1e-6 -> error ~1e-9).
    #[test]
    fn euler_and_quaternion_rates_agree() {
        let (phi, th, psi) = (0.2, 0.5, -1.0);
        let w = [0.3, -0.2, 0.4];
        let t = euler_rate_matrix(phi, th);
        let de = mat3_mul_vec(&t, &w);
        let q = quat_from_euler(phi, th, psi);
        let dq = quat_rates(&q, &w);
        let h = 1e-6;
        let qp: [f64; 4] = core::array::from_fn(|i| q[i] + h * dq[i]);
        let qm: [f64; 4] = core::array::from_fn(|i| q[i] - h * dq[i]);
        let (ep, em) = (euler_from_quat(&qp), euler_from_quat(&qm));
        for i in 0..3 {
            let num = (ep[i] - em[i]) / (2.0 * h);
            assert!((num - de[i]).abs() < 1e-8, "{i}: {num} vs {}", de[i]);
        }
    }
}
