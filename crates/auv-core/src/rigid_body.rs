//! Rigid-body mass matrix `M_RB` and the Coriolis-centripetal forces `C(nu) nu` of a mass
//! matrix (Fossen 2021, eq. 3.44 and Thm. 3.2 / eq. 6.43).
//!
//! For any symmetric 6x6 mass matrix `M = [M11 M12; M21 M22]` the Kirchhoff parametrisation
//!
//! ```text
//! C(nu) = [ 0            -S(M11 v + M12 w)
//!          -S(M11 v + M12 w)  -S(M21 v + M22 w) ],   nu = [v; w]
//! ```
//!
//! is skew-symmetric, so `nu^T C(nu) nu = 0`. It is linear in `M`, so
//! `C_RB(nu) + C_A(nu) = C(M_RB + M_A)(nu)`. With `p1 = M11 v + M12 w` and `p2 = M21 v + M22 w`,
//! `C(nu) nu = [w x p1; v x p1 + w x p2]`, which is what the model evaluates (no 6x6 matrix).

use crate::kinematics::{Mat3, cross};
use crate::real::Real;

/// A 6x6 matrix, row-major.
pub type Mat6<T> = [[T; 6]; 6];

/// `S(a)`, the skew-symmetric cross-product matrix: `S(a) b = a x b`.
pub fn skew(a: &[f64; 3]) -> Mat3<f64> {
    [[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]]
}

/// Mass and principal moments of inertia (about the centre, kg, kg m^2) of a solid prolate
/// spheroid of length `length_m` and diameter `diameter_m`, whose mass is that of the displaced
/// water of density `rho_kgpm3` (neutral buoyancy): `m = 4/3 pi rho a b^2`,
/// `Ixx = 2/5 m b^2`, `Iyy = Izz = 1/5 m (a^2 + b^2)` with `a = L/2`, `b = D/2`
/// (Fossen 2021, sec. 8.4.2).
pub fn spheroid_mass_inertia(length_m: f64, diameter_m: f64, rho_kgpm3: f64) -> (f64, [f64; 3]) {
    let a = length_m / 2.0;
    let b = diameter_m / 2.0;
    let m = 4.0 / 3.0 * core::f64::consts::PI * rho_kgpm3 * a * b * b;
    let ix = 0.4 * m * b * b;
    let iy = 0.2 * m * (a * a + b * b);
    (m, [ix, iy, iy])
}

/// `M_RB` about the body origin CO for mass `m` (kg), CG at `r_g` (m, from CO) and inertia
/// `inertia_cg` (kg m^2) about the CG in body axes (Fossen eq. 3.44):
/// `[[m I, -m S(r_g)], [m S(r_g), I_cg - m S(r_g)^2]]`.
pub fn rigid_body_mass_matrix(m: f64, r_g: &[f64; 3], inertia_cg: &Mat3<f64>) -> Mat6<f64> {
    let s = skew(r_g);
    let mut out = [[0.0; 6]; 6];
    for i in 0..3 {
        out[i][i] = m;
        for j in 0..3 {
            out[i][3 + j] = -m * s[i][j];
            out[3 + i][j] = m * s[i][j];
            // I_o = I_cg - m S(r_g) S(r_g) (parallel-axis theorem).
            let ss: f64 = (0..3).map(|k| s[i][k] * s[k][j]).sum();
            out[3 + i][3 + j] = inertia_cg[i][j] - m * ss;
        }
    }
    out
}

/// `p1 = M11 v + M12 w` and `p2 = M21 v + M22 w` (the momenta `dT/dnu` of the kinetic energy).
#[inline(always)]
pub fn momenta<T: Real>(m: &Mat6<f64>, nu: &[T; 6]) -> ([T; 3], [T; 3]) {
    let mut p = [T::zero(); 6];
    for (i, pi) in p.iter_mut().enumerate() {
        let row = &m[i];
        let mut acc = nu[0] * row[0];
        for j in 1..6 {
            acc += nu[j] * row[j];
        }
        *pi = acc;
    }
    ([p[0], p[1], p[2]], [p[3], p[4], p[5]])
}

/// The longitudinal degrees of freedom (surge, heave, pitch) and the lateral ones (sway, roll,
/// yaw): a vehicle with port/starboard (xz-plane) symmetry does not couple the two groups in
/// its mass matrix (Fossen 2021, sec. 3.3.2 and 6.3).
pub const LONGITUDINAL: [usize; 3] = [0, 2, 4];
/// See [`LONGITUDINAL`].
pub const LATERAL: [usize; 3] = [1, 3, 5];

/// A 6x6 matrix for products with vectors, in the cheapest exact form found once at
/// construction: two 3x3 blocks when the matrix does not couple the [`LONGITUDINAL`] and
/// [`LATERAL`] degrees of freedom (xz-plane symmetry: 18 multiplications instead of 36),
/// dense otherwise. The blocks hold the same numbers as the dense rows, in the same order,
/// so both forms give the same sums.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum MatVec6 {
    /// Any matrix, row-major.
    Dense(Mat6<f64>),
    /// `[lon, lat]`: the rows and columns [`LONGITUDINAL`] and [`LATERAL`].
    XzSymmetric([Mat3<f64>; 2]),
}

impl MatVec6 {
    /// The block form of `m` when its longitudinal-lateral coupling entries are all exactly
    /// zero, the dense form otherwise.
    pub fn new(m: &Mat6<f64>) -> Self {
        let uncoupled = LONGITUDINAL
            .iter()
            .all(|&i| LATERAL.iter().all(|&j| m[i][j] == 0.0 && m[j][i] == 0.0));
        if uncoupled {
            let block = |ix: &[usize; 3]| -> Mat3<f64> {
                core::array::from_fn(|a| core::array::from_fn(|b| m[ix[a]][ix[b]]))
            };
            MatVec6::XzSymmetric([block(&LONGITUDINAL), block(&LATERAL)])
        } else {
            MatVec6::Dense(*m)
        }
    }

    /// `m v`.
    #[inline(always)]
    pub fn mul_vec<T: Real>(&self, v: &[T; 6]) -> [T; 6] {
        match self {
            MatVec6::Dense(m) => core::array::from_fn(|i| {
                let row = &m[i];
                let mut acc = v[0] * row[0];
                for j in 1..6 {
                    acc += v[j] * row[j];
                }
                acc
            }),
            MatVec6::XzSymmetric([lon, lat]) => {
                let mut out = [T::zero(); 6];
                for (blk, ix) in [(lon, &LONGITUDINAL), (lat, &LATERAL)] {
                    for a in 0..3 {
                        let row = &blk[a];
                        out[ix[a]] = v[ix[0]] * row[0] + v[ix[1]] * row[1] + v[ix[2]] * row[2];
                    }
                }
                out
            }
        }
    }
}

/// `C(nu) nu` of the symmetric mass matrix `m` in the Kirchhoff (skew-symmetric) form.
#[inline(always)]
pub fn coriolis_times<T: Real>(m: &Mat6<f64>, nu: &[T; 6]) -> [T; 6] {
    let (p1, p2) = momenta(m, nu);
    coriolis_from_momenta(&p1, &p2, nu)
}

/// `C(nu) nu = [w x p1; v x p1 + w x p2]` from the momenta `p1`, `p2` (see [`momenta`]).
#[inline(always)]
pub fn coriolis_from_momenta<T: Real>(p1: &[T; 3], p2: &[T; 3], nu: &[T; 6]) -> [T; 6] {
    let v = [nu[0], nu[1], nu[2]];
    let w = [nu[3], nu[4], nu[5]];
    let f = cross(&w, p1);
    let a = cross(&v, p1);
    let b = cross(&w, p2);
    [f[0], f[1], f[2], a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

/// The matrix `C(nu)` of the symmetric mass matrix `m` (for tests and analysis; the model
/// uses [`coriolis_times`]).
pub fn coriolis_matrix<T: Real>(m: &Mat6<f64>, nu: &[T; 6]) -> Mat6<T> {
    let (p1, p2) = momenta(m, nu);
    let neg_skew = |a: &[T; 3]| -> [[T; 3]; 3] {
        let z = T::zero();
        [[z, a[2], -a[1]], [-a[2], z, a[0]], [a[1], -a[0], z]]
    };
    let s1 = neg_skew(&p1);
    let s2 = neg_skew(&p2);
    let mut c = [[T::zero(); 6]; 6];
    for i in 0..3 {
        for j in 0..3 {
            c[i][3 + j] = s1[i][j];
            c[3 + i][j] = s1[i][j];
            c[3 + i][3 + j] = s2[i][j];
        }
    }
    c
}

#[cfg(test)]
mod tests {
    use super::*;

    /// With r_g = 0 the Kirchhoff form reduces to the Newton-Euler terms
    /// `[m w x v; w x (I w)]` (exact up to round-off).
    #[test]
    fn coriolis_reduces_to_newton_euler_at_cg() {
        let i_cg = [[2.0, 0.1, 0.0], [0.1, 3.0, 0.2], [0.0, 0.2, 4.0]];
        let m = rigid_body_mass_matrix(10.0, &[0.0; 3], &i_cg);
        let nu = [1.0, -0.5, 0.3, 0.2, -0.1, 0.4];
        let c = coriolis_times(&m, &nu);
        let v = [nu[0], nu[1], nu[2]];
        let w = [nu[3], nu[4], nu[5]];
        let mv = [10.0 * v[0], 10.0 * v[1], 10.0 * v[2]];
        let f = cross(&w, &mv);
        let iw: [f64; 3] = core::array::from_fn(|i| (0..3).map(|k| i_cg[i][k] * w[k]).sum());
        let mo = cross(&w, &iw);
        for k in 0..3 {
            assert!((c[k] - f[k]).abs() < 1e-13);
            assert!((c[3 + k] - mo[k]).abs() < 1e-13);
        }
    }

    /// A mass matrix with the CG below the origin (xz-plane symmetry) takes the block form,
    /// and so does its inverse; the products equal the dense ones exactly. A CG off the
    /// centreline couples the groups and keeps the dense form.
    #[test]
    fn block_form_of_xz_symmetric_matrices() {
        let i_cg = [[2.0, 0.0, 0.3], [0.0, 3.0, 0.0], [0.3, 0.0, 4.0]];
        let m = rigid_body_mass_matrix(10.0, &[0.1, 0.0, 0.05], &i_cg);
        let inv = nalgebra::Matrix6::from_fn(|i, j| m[i][j])
            .try_inverse()
            .unwrap();
        let m_inv: Mat6<f64> = core::array::from_fn(|i| core::array::from_fn(|j| inv[(i, j)]));
        let nu = [1.0, -0.5, 0.3, 0.2, -0.1, 0.4];
        for a in [&m, &m_inv] {
            let b = MatVec6::new(a);
            assert!(matches!(b, MatVec6::XzSymmetric(_)));
            assert_eq!(b.mul_vec(&nu), MatVec6::Dense(*a).mul_vec(&nu));
        }
        let coupled = rigid_body_mass_matrix(10.0, &[0.1, 0.02, 0.05], &i_cg);
        assert!(matches!(MatVec6::new(&coupled), MatVec6::Dense(_)));
    }

    /// The spheroid of Fossen's REMUS 100 (L = 1.6 m, D = 0.19 m, rho = 1026) weighs 31.03 kg.
    #[test]
    fn spheroid_mass() {
        let (m, i) = spheroid_mass_inertia(1.6, 0.19, 1026.0);
        assert!((m - 31.029_385).abs() < 1e-5, "{m}");
        assert!((i[1] - 4.027_769).abs() < 1e-5);
    }
}
