//! A plain 6-DOF model with diagonal matrices, the reference for benchmarks:
//!
//! ```text
//! eta' = J(eta) nu
//! M nu' + C(nu) nu + (D_l + D_q |nu|) nu + g(eta) = tau
//! ```
//!
//! with `M = diag(m_i)` (rigid body plus added mass), `C(nu)` its Kirchhoff form, diagonal
//! linear and quadratic drag coefficients, and the restoring forces of
//! [`crate::restoring::Restoring`]. State `[x y z phi theta psi u v w p q r]`
//! (the first 12 entries of [`crate::vehicle::idx`]), input `tau = [X Y Z K M N]` (N, N m).

use nalgebra::SVector;

use crate::kinematics::{EulerTrig, cross, mat3_mul_vec};
use crate::real::Real;
use crate::restoring::Restoring;
use crate::system::Dynamics;

/// Plain 6-DOF model with diagonal mass and damping.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plain6Dof {
    /// Diagonal of `M = M_RB + M_A`, kg and kg m^2 (all > 0).
    pub mass: [f64; 6],
    /// Linear drag coefficients (`-X_u`, ...), >= 0.
    pub linear: [f64; 6],
    /// Quadratic drag coefficients (`-X_{|u|u}`, ...), >= 0.
    pub quadratic: [f64; 6],
    /// Weight and buoyancy.
    pub restoring: Restoring,
    inv_mass: [f64; 6],
}

impl Plain6Dof {
    /// A model from the diagonals (`mass` must be positive).
    pub fn new(
        mass: [f64; 6],
        linear: [f64; 6],
        quadratic: [f64; 6],
        restoring: Restoring,
    ) -> Self {
        Self {
            mass,
            linear,
            quadratic,
            restoring,
            inv_mass: mass.map(|m| 1.0 / m),
        }
    }

    /// Matsya 2.0 from seed 000 (Table 2 mass, Table 3 added mass, Fig. 10 damping), the
    /// diagonal model the seed itself uses; see `vehicles/matsya2.toml` for the sources.
    pub fn matsya2() -> Self {
        let m = 23.0;
        Self::new(
            [
                m + 12.39,
                m + 20.39,
                m + 20.39,
                1.34 + 0.019,
                1.897 + 0.117,
                2.45 + 0.112,
            ],
            [1.53, 34.34, 18.07, 4.5, 4.06, 1.02],
            [73.91, 29.2, 73.75, 2.23e-3, 0.868, 1.08e-3],
            Restoring {
                weight_n: 225.4,
                buoyancy_n: 227.36,
                r_g: [0.0; 3],
                r_b: [0.0, 0.0, -0.1],
            },
        )
    }
}

impl Dynamics<12, 6> for Plain6Dof {
    // Always inlined: the RK4 path then forms each stage's derivative in registers, as a
    // hand-written RK4 does (about 100 instructions per step fewer than four calls).
    #[inline(always)]
    fn f<T: Real>(&self, x: &SVector<T, 12>, tau: &SVector<T, 6>) -> SVector<T, 12> {
        let tr = EulerTrig::new(x[3], x[4], x[5]);
        let r = tr.ned_from_body();
        let v = [x[6], x[7], x[8]];
        let w = [x[9], x[10], x[11]];
        let p1 = [
            v[0] * self.mass[0],
            v[1] * self.mass[1],
            v[2] * self.mass[2],
        ];
        let p2 = [
            w[0] * self.mass[3],
            w[1] * self.mass[4],
            w[2] * self.mass[5],
        ];
        let cf = cross(&w, &p1);
        let a = cross(&v, &p1);
        let b = cross(&w, &p2);
        let c = [cf[0], cf[1], cf[2], a[0] + b[0], a[1] + b[1], a[2] + b[2]];
        let g = self.restoring.g(&[r[2][0], r[2][1], r[2][2]]);
        let mut dx = SVector::<T, 12>::zeros();
        for i in 0..6 {
            let nu = x[6 + i];
            let d = nu * self.linear[i] + nu.sq_signed() * self.quadratic[i];
            dx[6 + i] = (tau[i] - c[i] - d - g[i]) * self.inv_mass[i];
        }
        let pd = mat3_mul_vec(&r, &v);
        let ed = tr.euler_rates(&w);
        for i in 0..3 {
            dx[i] = pd[i];
            dx[3 + i] = ed[i];
        }
        dx
    }
}

crate::impl_system_for_dynamics!(Plain6Dof, 12, 6);

#[cfg(test)]
mod tests {
    use super::*;

    /// A constant surge force F settles at the root of F = d1 u + d2 u^2 (Matsya, 10 N:
    /// u = (-d1 + sqrt(d1^2 + 4 d2 F)) / (2 d2) = 0.3578 m/s); Euler forward 1 ms steps over
    /// 20 s (the slowest time constant is M/(d1 + 2 d2 u) ~ 0.6 s), tolerance 1e-6. Neutral
    /// buoyancy here: Matsya's net buoyancy (1.96 N) would make it rise, and the Munk moment
    /// `u w (m11 - m33)` of the Coriolis terms would pitch it and couple surge.
    #[test]
    fn steady_surge_speed() {
        let mut m = Plain6Dof::matsya2();
        m.restoring.buoyancy_n = m.restoring.weight_n;
        let mut x = SVector::<f64, 12>::zeros();
        let tau = SVector::<f64, 6>::from_column_slice(&[10.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
        for _ in 0..20_000 {
            let dx = m.f(&x, &tau);
            x += dx * 1e-3;
        }
        let (d1, d2) = (m.linear[0], m.quadratic[0]);
        let u = (-d1 + libm::sqrt(d1 * d1 + 4.0 * d2 * 10.0)) / (2.0 * d2);
        assert!((x[6] - u).abs() < 1e-6, "{} vs {u}", x[6]);
    }
}
