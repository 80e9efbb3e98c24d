//! Hydrodynamics: added mass (Lamb's k-factors for a prolate spheroid), the Coriolis of added
//! mass with optional Munk-moment removal, and damping `D(nu_r) nu_r`: linear (optionally
//! fading with speed), quadratic `|nu| nu`, the cross-flow drag integral of slender bodies and
//! the lift/drag of the hull as a low-aspect-ratio wing (Fossen 2021, ch. 6-8).
//!
//! Sign convention: every coefficient stored here is a non-negative *drag coefficient*; the
//! generalized damping force is `-D(nu_r) nu_r`. Vehicle files hold SNAME derivatives
//! (`X_u = -D[0][0]` <= 0, `X_uu` = X_{|u|u} <= 0), see [`crate::vehicle`].

mod strips;
pub use strips::StripSums;

use crate::real::{Cmp, Real};
use crate::rigid_body::Mat6;

/// Lamb's k-factors `(k1, k2, k')` of a prolate spheroid of length `length_m` and diameter
/// `diameter_m` (Fossen 2021, eq. 8.171-8.176): added mass `X_udot = -k1 m`,
/// `Y_vdot = Z_wdot = -k2 m`, `M_qdot = N_rdot = -k' Iy`, with `m`, `Iy` of the displaced water.
pub fn lamb_k_factors(length_m: f64, diameter_m: f64) -> (f64, f64, f64) {
    let a = length_m / 2.0;
    let b = diameter_m / 2.0;
    let e = libm::sqrt(1.0 - (b / a) * (b / a));
    let e2 = e * e;
    let e3 = e2 * e;
    let lg = libm::log((1.0 + e) / (1.0 - e));
    let alpha0 = 2.0 * (1.0 - e2) / e3 * (0.5 * lg - e);
    let beta0 = 1.0 / e2 - (1.0 - e2) / (2.0 * e3) * lg;
    let k1 = alpha0 / (2.0 - alpha0);
    let k2 = beta0 / (2.0 - beta0);
    let kp = e2 * e2 * (beta0 - alpha0) / ((2.0 - e2) * (2.0 * e2 - (2.0 - e2) * (beta0 - alpha0)));
    (k1, k2, kp)
}

/// The entries of `C_A(nu_r)` that carry the Munk moments: the pitch and yaw moments from the
/// linear velocities, `(4,0) (4,2) (5,0) (5,1)`, and their skew partners `(0,4) (2,4) (0,5)
/// (1,5)` (0-based). Removing both keeps `C_A` skew-symmetric (Fossen's REMUS 100 does this:
/// without quadratic rotational damping they destabilise the model).
pub const MUNK_ENTRIES: [(usize, usize); 8] = [
    (4, 0),
    (4, 2),
    (5, 0),
    (5, 1),
    (0, 4),
    (2, 4),
    (0, 5),
    (1, 5),
];

/// The part of `C_A(nu) nu` that [`MUNK_ENTRIES`] contribute, for added mass `ma`.
#[inline(always)]
pub fn munk_terms<T: Real>(ma: &Mat6<f64>, nu: &[T; 6]) -> [T; 6] {
    let p1: [T; 3] = core::array::from_fn(|i| {
        let row = &ma[i];
        let mut acc = nu[0] * row[0];
        for j in 1..6 {
            acc += nu[j] * row[j];
        }
        acc
    });
    munk_terms_p1(&p1, nu)
}

/// [`munk_terms`] from `p1 = A11 v + A12 w` (the blocks of `C_A` next to the diagonal are
/// `-S(p1)`).
#[inline(always)]
pub fn munk_terms_p1<T: Real>(p1: &[T; 3], nu: &[T; 6]) -> [T; 6] {
    let [u, v, w, _, q, r] = *nu;
    [
        p1[2] * q - p1[1] * r, // C(0,4) = p1z, C(0,5) = -p1y
        p1[0] * r,             // C(1,5) = p1x
        -(p1[0] * q),          // C(2,4) = -p1x
        T::zero(),
        p1[0] * w - p1[2] * u, // C(4,0) = -p1z, C(4,2) = p1x
        p1[1] * u - p1[0] * v, // C(5,0) = p1y, C(5,1) = -p1x
    ]
}

/// Cross-flow drag of a slender body by strip theory (Fossen 2021, eq. 6.99): each station at
/// `x_i` sees the sectional cross-flow `v + x_i r` (horizontal plane) and, when `vertical`,
/// `w - x_i q`, with 2-D drag coefficient `cd_2d` on sectional height `height_m` (width
/// `width_m` for the vertical plane). The stations are `x_i = -L/2 + i L/N`, `i = 0..=N`, each
/// weighted `L/N`, as in Fossen's MSS/Python `crossFlowDrag` (the weights sum to
/// `(N + 1)/N L`; the stations are stepped by `x += L/N` as his are).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Crossflow {
    /// Hull length, m.
    pub length_m: f64,
    /// Sectional height seen by sway flow, m.
    pub height_m: f64,
    /// Sectional width seen by heave flow, m.
    pub width_m: f64,
    /// 2-D cross-flow drag coefficient (Hoerner), -.
    pub cd_2d: f64,
    /// Number of strips `N` (`N + 1` stations).
    pub strips: usize,
    /// Also integrate the vertical plane (heave/pitch).
    pub vertical: bool,
}

impl Crossflow {
    /// The generalized force `[0 Y Z 0 M N]` for relative velocity `nu_r` and water density,
    /// summed station by station (the reference; [`Damping`] uses
    /// [`Crossflow::force_closed_form`]).
    #[inline(always)]
    pub fn force<T: Real>(&self, nu_r: &[T; 6], rho: f64) -> [T; 6] {
        self.force_at(nu_r, rho, self.station_spacing_m())
    }

    /// The station spacing `L/N`, m.
    pub fn station_spacing_m(&self) -> f64 {
        self.length_m / self.strips.max(1) as f64
    }

    /// The closed-form strip sums of this station layout (see [`StripSums`]).
    pub fn strip_sums(&self) -> StripSums {
        StripSums::new(
            -0.5 * self.length_m,
            self.station_spacing_m(),
            self.strips.max(1) + 1,
        )
    }

    /// [`Crossflow::force`] from the closed-form sums `sums` (from [`Crossflow::strip_sums`];
    /// cached by [`Damping`]): a fixed number of operations instead of the station loop, the
    /// same forces to rounding.
    #[inline(always)]
    pub fn force_closed_form<T: Real>(&self, sums: &StripSums, nu_r: &[T; 6], rho: f64) -> [T; 6] {
        let k = self.factors(rho, sums.spacing_m()).map(T::coef);
        self.force_closed_form_k(sums, nu_r, &k)
    }

    /// [`Crossflow::force_closed_form`] with the factors [`Crossflow::factors`] given (one per
    /// member when members in lanes differ in `cd_2d`).
    #[inline(always)]
    pub fn force_closed_form_k<T: Real>(
        &self,
        sums: &StripSums,
        nu_r: &[T; 6],
        k: &[T::Coef; 3],
    ) -> [T; 6] {
        let (v, w, q, r) = (nu_r[1], nu_r[2], nu_r[4], nu_r[5]);
        let (y, nn) = sums.sums(v, r);
        let (z, m) = if self.vertical {
            sums.sums(w, -q)
        } else {
            (T::zero(), T::zero())
        };
        Self::scale(y, nn, z, m, k)
    }

    /// The factors `[k_y, k_z, -k_z]` of the station sums for water density `rho` (kg/m^3) and
    /// station spacing `dx` (m): `k_y = -rho/2 h C_d dx`, `k_z = -rho/2 b C_d dx`.
    #[inline(always)]
    pub fn factors(&self, rho: f64, dx: f64) -> [f64; 3] {
        let ky = -0.5 * rho * self.height_m * self.cd_2d * dx;
        let kz = -0.5 * rho * self.width_m * self.cd_2d * dx;
        [ky, kz, -kz]
    }

    /// `[0 Y Z 0 M N]` from the station sums of `a|a|` and `a|a| x` of both planes and the
    /// factors `k` ([`Crossflow::factors`]).
    #[inline(always)]
    fn scale<T: Real>(y: T, nn: T, z: T, m: T, k: &[T::Coef; 3]) -> [T; 6] {
        // Moment of a heave force at x: M = -x Z.
        [
            T::zero(),
            y.mul_coef(k[0]),
            z.mul_coef(k[1]),
            T::zero(),
            m.mul_coef(k[2]),
            nn.mul_coef(k[0]),
        ]
    }

    /// [`Crossflow::force`] with the station spacing `dx` given.
    #[inline(always)]
    fn force_at<T: Real>(&self, nu_r: &[T; 6], rho: f64, dx: f64) -> [T; 6] {
        let n = self.strips.max(1);
        let (v, w, q, r) = (nu_r[1], nu_r[2], nu_r[4], nu_r[5]);
        let x0 = -0.5 * self.length_m;
        // Two interleaved partial sums per integral (stations i even / odd) keep the
        // floating-point add chains short; the stations are Fossen's, x_i = x_0 + i dx.
        let (mut y0, mut y1, mut n0, mut n1) = (T::zero(), T::zero(), T::zero(), T::zero());
        let mut x = x0;
        let pairs = n.div_ceil(2); // (n + 1) / 2 station pairs; the last is single if n is even
        for _ in 0..pairs {
            let xb = x + dx;
            let va = (v + r * x).sq_signed();
            let vb = (v + r * xb).sq_signed();
            y0 += va;
            y1 += vb;
            n0 += va * x;
            n1 += vb * xb;
            x = xb + dx;
        }
        if 2 * pairs < n + 1 {
            let va = (v + r * x).sq_signed();
            y0 += va;
            n0 += va * x;
        }
        let y = y0 + y1;
        let nn = n0 + n1;
        let mut z = T::zero();
        let mut m = T::zero();
        if self.vertical {
            let mut x = x0;
            for _ in 0..n + 1 {
                let wx = (w - q * x).sq_signed();
                z += wx;
                m += wx * x;
                x += dx;
            }
        }
        Self::scale(y, nn, z, m, &self.factors(rho, dx).map(T::coef))
    }
}

/// Lift and drag of the hull as a wing of span `span_m` and planform area `area_m2` in the
/// vertical plane (Beard and McLain 2012, used by Fossen's REMUS 100):
/// `CL = CL_alpha alpha`, `CL_alpha = pi AR / (1 + sqrt(1 + (AR/2)^2))`, `AR = b^2/S`,
/// `CD = CD_0 + CL^2 / (pi e AR)`, forces `0.5 rho U_r^2 S (CD, CL)` in flow axes rotated to
/// body axes by the angle of attack `alpha = atan2(w_r, u_r)`.
///
/// For reverse flow (`u_r < 0`) the lift uses `atan(w_r/u_r)` so that it stays bounded and
/// symmetric; for forward flow this equals Fossen's `alpha`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HullLiftDrag {
    /// Planform area `S`, m^2.
    pub area_m2: f64,
    /// Span `b` (hull diameter), m.
    pub span_m: f64,
    /// Parasitic drag coefficient at zero lift, -.
    pub cd_0: f64,
    /// Oswald efficiency `e`, -.
    pub oswald: f64,
}

impl HullLiftDrag {
    /// `(CL_alpha, 1/(pi e AR))`.
    pub fn coefficients(&self) -> (f64, f64) {
        let ar = self.span_m * self.span_m / self.area_m2;
        let cl_alpha =
            core::f64::consts::PI * ar / (1.0 + libm::sqrt(1.0 + (ar / 2.0) * (ar / 2.0)));
        (cl_alpha, 1.0 / (core::f64::consts::PI * self.oswald * ar))
    }

    /// The generalized force `[X 0 Z 0 0 0]`; `coef` from [`HullLiftDrag::coefficients`].
    pub fn force<T: Real>(&self, nu_r: &[T; 6], rho: f64, coef: (f64, f64)) -> [T; 6] {
        let ur2 = nu_r[0] * nu_r[0] + nu_r[1] * nu_r[1] + nu_r[2] * nu_r[2];
        self.force_at(nu_r, ur2, rho, coef)
    }

    /// [`HullLiftDrag::force`] with `ur2 = |v_r|^2` given.
    #[inline(always)]
    pub fn force_at<T: Real>(&self, nu_r: &[T; 6], ur2: T, rho: f64, coef: (f64, f64)) -> [T; 6] {
        let (u, w) = (nu_r[0], nu_r[2]);
        let uxz2 = u * u + w * w;
        // cos/sin of alpha = atan2(w, u); alpha = 0 when u = w = 0 (as atan2(0, 0) = 0).
        let [ca, sa] = uxz2.select(
            Cmp::Gt,
            0.0,
            || {
                let inv = T::one() / uxz2.sqrt();
                [u * inv, w * inv]
            },
            || [T::one(), T::zero()],
        );
        let alpha_lift = w.atan2(u.abs());
        let cl = alpha_lift * coef.0;
        let cd = cl * cl * coef.1 + self.cd_0;
        let q = ur2 * (0.5 * rho * self.area_m2);
        let f_drag = q * cd;
        let f_lift = q * cl;
        let z = T::zero();
        [
            -(ca * f_drag) + sa * f_lift,
            z,
            -(sa * f_drag) - ca * f_lift,
            z,
            z,
            z,
        ]
    }
}

/// Damping in drag-coefficient form: generalized force
/// `-(D_l s(U_r) + D_q |nu_r|) nu_r + crossflow + hull lift/drag`, with `s(U_r) =
/// exp(-k U_r)` on the degrees of freedom in `decay_dofs` (Fossen's REMUS 100 lets linear surge
/// and sway damping vanish at speed where quadratic drag takes over) and 1 elsewhere.
///
/// Built with [`Damping::new`]; the fields are read through getters so that the cached
/// fast-path coefficients stay consistent.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Damping {
    linear: Mat6<f64>,
    linear_diagonal: bool,
    decay_rate_spm: f64,
    decay_dofs: [bool; 6],
    quadratic: [f64; 6],
    crossflow: Option<Crossflow>,
    hull_lift_drag: Option<HullLiftDrag>,
    hull_coef: (f64, f64),
    // The cross-flow strip sums in closed form (a placeholder layout without cross-flow).
    strip_sums: StripSums,
    // Diagonal fast path: D_ii split into the parts without and with decay.
    lin_fixed: [f64; 6],
    lin_decay: [f64; 6],
    has_quadratic: bool,
}

impl Default for Damping {
    fn default() -> Self {
        Self::new([[0.0; 6]; 6], 0.0, [false; 6], [0.0; 6], None, None)
    }
}

impl Damping {
    /// Damping from the linear matrix `D_l` (N s/m, N s, N m s; non-negative diagonal,
    /// `D_l + D_l^T` positive semi-definite), the decay rate `k` (s/m, 0: none) and the
    /// degrees of freedom it applies to, the quadratic drag coefficients (>= 0, N s^2/m^2,
    /// N m s^2), and the optional cross-flow and hull lift/drag terms. Checks are the
    /// caller's ([`crate::vehicle::Vehicle::new`] does them for vehicle files).
    pub fn new(
        linear: Mat6<f64>,
        decay_rate_spm: f64,
        decay_dofs: [bool; 6],
        quadratic: [f64; 6],
        crossflow: Option<Crossflow>,
        hull_lift_drag: Option<HullLiftDrag>,
    ) -> Self {
        let linear_diagonal = (0..6).all(|i| (0..6).all(|j| i == j || linear[i][j] == 0.0));
        let decays = |i: usize| decay_rate_spm != 0.0 && decay_dofs[i];
        Self {
            linear,
            linear_diagonal,
            decay_rate_spm,
            decay_dofs,
            quadratic,
            crossflow,
            hull_lift_drag,
            hull_coef: hull_lift_drag
                .map(|h| h.coefficients())
                .unwrap_or((0.0, 0.0)),
            strip_sums: crossflow.map_or(StripSums::new(0.0, 0.0, 0), |c| c.strip_sums()),
            lin_fixed: core::array::from_fn(|i| if decays(i) { 0.0 } else { linear[i][i] }),
            lin_decay: core::array::from_fn(|i| if decays(i) { linear[i][i] } else { 0.0 }),
            has_quadratic: quadratic.iter().any(|d| *d != 0.0),
        }
    }

    /// Linear damping matrix `D_l`.
    pub fn linear(&self) -> &Mat6<f64> {
        &self.linear
    }
    /// Decay rate of the linear damping with relative speed, s/m.
    pub fn decay_rate_spm(&self) -> f64 {
        self.decay_rate_spm
    }
    /// Degrees of freedom whose linear damping decays.
    pub fn decay_dofs(&self) -> [bool; 6] {
        self.decay_dofs
    }
    /// Quadratic drag coefficients.
    pub fn quadratic(&self) -> [f64; 6] {
        self.quadratic
    }
    /// Cross-flow drag.
    pub fn crossflow(&self) -> Option<&Crossflow> {
        self.crossflow.as_ref()
    }
    /// Hull lift and drag.
    pub fn hull_lift_drag(&self) -> Option<&HullLiftDrag> {
        self.hull_lift_drag.as_ref()
    }
    /// `HullLiftDrag::coefficients` of the hull term (zeros without one).
    pub fn hull_coefficients(&self) -> (f64, f64) {
        self.hull_coef
    }

    /// The generalized damping force (negative work on `nu_r`) at relative velocity `nu_r`.
    #[inline(always)]
    pub fn force<T: Real>(&self, nu_r: &[T; 6], rho: f64) -> [T; 6] {
        let ur2 = nu_r[0] * nu_r[0] + nu_r[1] * nu_r[1] + nu_r[2] * nu_r[2];
        let ur = if self.decay_rate_spm != 0.0 {
            ur2.sqrt()
        } else {
            T::zero()
        };
        self.force_at(nu_r, ur2, ur, rho)
    }

    /// [`Damping::force`] with the relative speed `ur = |v_r|` (needed only with a decay rate)
    /// and its square `ur2` given.
    #[inline(always)]
    pub fn force_at<T: Real>(&self, nu_r: &[T; 6], ur2: T, ur: T, rho: f64) -> [T; 6] {
        let k = self.crossflow_factors(rho).map(T::coef);
        self.force_at_k(nu_r, ur2, ur, rho, &k)
    }

    /// The cross-flow term's factors [`Crossflow::factors`] at water density `rho` (zeros
    /// without cross-flow drag).
    #[inline(always)]
    pub fn crossflow_factors(&self, rho: f64) -> [f64; 3] {
        self.crossflow
            .map_or([0.0; 3], |c| c.factors(rho, self.strip_sums.spacing_m()))
    }

    /// [`Damping::force_at`] with the cross-flow factors `cross_k`
    /// ([`Damping::crossflow_factors`]) given: one per member in lanes.
    #[inline(always)]
    pub fn force_at_k<T: Real>(
        &self,
        nu_r: &[T; 6],
        ur2: T,
        ur: T,
        rho: f64,
        cross_k: &[T::Coef; 3],
    ) -> [T; 6] {
        let mut f = [T::zero(); 6];
        if self.linear_diagonal {
            if self.decay_rate_spm != 0.0 {
                let s = (ur * (-self.decay_rate_spm)).exp();
                // -D_ii s(U_r) nu_i or -D_ii nu_i: each DOF has one of the two parts.
                for i in 0..6 {
                    f[i] = nu_r[i] * (s * (-self.lin_decay[i]) + (-self.lin_fixed[i]));
                }
            } else {
                for i in 0..6 {
                    f[i] = nu_r[i] * (-self.lin_fixed[i]);
                }
            }
        } else {
            let s = if self.decay_rate_spm != 0.0 {
                (ur * (-self.decay_rate_spm)).exp()
            } else {
                T::one()
            };
            for i in 0..6 {
                let mut acc = T::zero();
                for j in 0..6 {
                    acc -= nu_r[j] * self.linear[i][j];
                }
                if self.decay_rate_spm != 0.0 && self.decay_dofs[i] {
                    acc *= s;
                }
                f[i] = acc;
            }
        }
        if self.has_quadratic {
            for i in 0..6 {
                f[i] -= nu_r[i].sq_signed() * self.quadratic[i];
            }
        }
        if let Some(cf) = &self.crossflow {
            // The station sums in closed form: the same force as `Crossflow::force`'s loop.
            let c = cf.force_closed_form_k(&self.strip_sums, nu_r, cross_k);
            f[1] += c[1];
            f[2] += c[2];
            f[4] += c[4];
            f[5] += c[5];
        }
        if let Some(h) = &self.hull_lift_drag {
            let c = h.force_at(nu_r, ur2, rho, self.hull_coef);
            f[0] += c[0];
            f[2] += c[2];
        }
        f
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Lamb's factors of Fossen's REMUS 100 spheroid (L/D = 8.42), as his code gives them.
    #[test]
    fn lamb_factors_remus() {
        let (k1, k2, kp) = lamb_k_factors(1.6, 0.19);
        assert!((k1 - 0.027_035_94).abs() < 1e-7, "{k1}");
        assert!((k2 - 0.948_701_90).abs() < 1e-7, "{k2}");
        assert!((kp - 0.850_647_06).abs() < 1e-7, "{kp}");
    }

    /// A xorshift64 stream of uniform numbers in `[lo, hi)` for the randomized tests here and
    /// in `strips`.
    pub(super) fn uniform_stream(seed: u64, lo: f64, hi: f64) -> impl FnMut() -> f64 {
        let mut s = seed;
        move || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            lo + (hi - lo) * ((s >> 11) as f64 / (1u64 << 53) as f64)
        }
    }

    /// The closed-form cross-flow force (the one damping uses) equals the station loop in both
    /// planes, to rounding of the largest sectional force, with the Fossen REMUS layout.
    #[test]
    fn closed_form_crossflow_equals_the_station_loop() {
        let cf = Crossflow {
            length_m: 1.6,
            height_m: 0.19,
            width_m: 0.15,
            cd_2d: 1.2,
            strips: 20,
            vertical: true,
        };
        let sums = cf.strip_sums();
        let mut next = uniform_stream(0x2545_f491_4f6c_dd1d, -2.0, 2.0);
        for _ in 0..500 {
            let nu: [f64; 6] = core::array::from_fn(|_| next());
            let a = cf.force_closed_form(&sums, &nu, 1026.0);
            let b = cf.force(&nu, 1026.0);
            let sect = nu[1].abs().max(nu[2].abs()) + 0.8 * nu[4].abs().max(nu[5].abs());
            let scale = 0.5 * 1026.0 * 0.19 * 1.2 * 1.6 * 21.0 / 20.0 * sect * sect;
            for k in 0..6 {
                assert!(
                    (a[k] - b[k]).abs() <= 1e-13 * scale,
                    "{k}: {} vs {}",
                    a[k],
                    b[k]
                );
            }
        }
    }

    /// Every damping element dissipates: `nu^T f(nu) <= 0` over a grid of velocities (hull
    /// lift is perpendicular to the flow in the x-z plane and does no work; its drag does).
    #[test]
    fn damping_does_negative_work() {
        let hl = HullLiftDrag {
            area_m2: 0.21,
            span_m: 0.19,
            cd_0: 0.056,
            oswald: 0.7,
        };
        let lin: Mat6<f64> = core::array::from_fn(|i| {
            core::array::from_fn(|j| if i == j { 1.0 + i as f64 } else { 0.0 })
        });
        let cf = Crossflow {
            length_m: 1.6,
            height_m: 0.19,
            width_m: 0.19,
            cd_2d: 1.2,
            strips: 20,
            vertical: true,
        };
        let d = Damping::new(
            lin,
            3.0,
            [true, true, false, false, false, false],
            [2.0; 6],
            Some(cf),
            Some(hl),
        );
        let mut next = uniform_stream(0x1234_5678, -2.0, 2.0);
        for _ in 0..1000 {
            let nu: [f64; 6] = core::array::from_fn(|_| next());
            let f = d.force(&nu, 1026.0);
            let p: f64 = (0..6).map(|i| f[i] * nu[i]).sum();
            assert!(p <= 1e-12, "power {p} at {nu:?}");
        }
    }
}
