//! Restoring forces `g(eta)` of a submerged body from weight `W`, buoyancy `B`, centre of
//! gravity `r_g` and centre of buoyancy `r_b` (Fossen 2021, eq. 4.6).
//!
//! With `k = R^T e_3` the NED down direction in body axes (`k = [-sin theta, cos theta sin
//! phi, cos theta cos phi]` for Euler angles, the third row of `R`), the gravity force is
//! `f_g = W k`, the buoyancy `f_b = -B k`, and `g(eta) = -[f_g + f_b; r_g x f_g + r_b x f_b]`
//! (it sits on the left-hand side: `M nu' + ... + g(eta) = tau`).

use crate::kinematics::cross;
use crate::real::Real;

/// Weight, buoyancy and where they act.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Restoring {
    /// Weight `W = m g`, N.
    pub weight_n: f64,
    /// Buoyancy `B = rho g V`, N.
    pub buoyancy_n: f64,
    /// Centre of gravity from the body origin, m.
    pub r_g: [f64; 3],
    /// Centre of buoyancy from the body origin, m.
    pub r_b: [f64; 3],
}

/// [`Restoring`] reduced once to the two numbers `g` needs per call.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RestoringTerms {
    /// `W - B`, N.
    net_n: f64,
    /// `W r_g - B r_b`, the moment arm of the pair, N m.
    arm_nm: [f64; 3],
}

impl RestoringTerms {
    /// The terms of `r`.
    #[inline(always)]
    pub fn new(r: &Restoring) -> Self {
        Self {
            net_n: r.weight_n - r.buoyancy_n,
            arm_nm: core::array::from_fn(|i| r.weight_n * r.r_g[i] - r.buoyancy_n * r.r_b[i]),
        }
    }

    /// The terms of a net weight `net_n` (`W - B`, N) and moment arm `arm_nm`
    /// (`W r_g - B r_b`, N m): e.g. the change of `g` per unit change of one parameter.
    pub const fn from_parts(net_n: f64, arm_nm: [f64; 3]) -> Self {
        Self { net_n, arm_nm }
    }

    /// `g(eta)` from the down direction `k` in body axes.
    #[inline(always)]
    pub fn g<T: Real>(&self, k: &[T; 3]) -> [T; 6] {
        let net = self.net_n;
        let m = cross(&self.arm_nm.map(T::from_f64), k);
        [
            -(k[0] * net),
            -(k[1] * net),
            -(k[2] * net),
            -m[0],
            -m[1],
            -m[2],
        ]
    }
}

impl Restoring {
    /// `g(eta)` from the down direction `k` in body axes.
    #[inline(always)]
    pub fn g<T: Real>(&self, k: &[T; 3]) -> [T; 6] {
        RestoringTerms::new(self).g(k)
    }

    /// `g(eta)` for ZYX Euler roll `phi` and pitch `theta` (rad).
    pub fn g_euler<T: Real>(&self, phi: T, theta: T) -> [T; 6] {
        let k = [
            -theta.sin(),
            theta.cos() * phi.sin(),
            theta.cos() * phi.cos(),
        ];
        self.g(&k)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Fossen's closed form (eq. 4.6) term by term for a general r_g, r_b.
    #[test]
    fn matches_fossen_closed_form() {
        let r = Restoring {
            weight_n: 300.0,
            buoyancy_n: 310.0,
            r_g: [0.01, -0.02, 0.05],
            r_b: [0.02, 0.01, -0.03],
        };
        let (phi, th) = (0.3_f64, -0.4_f64);
        let g = r.g_euler(phi, th);
        let (w, b) = (r.weight_n, r.buoyancy_n);
        let ([xg, yg, zg], [xb, yb, zb]) = (r.r_g, r.r_b);
        let (s, c) = (libm::sin, libm::cos);
        let want = [
            (w - b) * s(th),
            -(w - b) * c(th) * s(phi),
            -(w - b) * c(th) * c(phi),
            -(yg * w - yb * b) * c(th) * c(phi) + (zg * w - zb * b) * c(th) * s(phi),
            (zg * w - zb * b) * s(th) + (xg * w - xb * b) * c(th) * c(phi),
            -(xg * w - xb * b) * c(th) * s(phi) - (yg * w - yb * b) * s(th),
        ];
        for i in 0..6 {
            assert!(
                (g[i] - want[i]).abs() < 1e-12,
                "{i}: {} vs {}",
                g[i],
                want[i]
            );
        }
    }
}
