//! Linearisation about an operating point: exact Jacobians `A = df/dx`, `B = df/du` and
//! `df/dtheta` by dual numbers (one direction per column), the modes of `A` (eigenvalues with
//! natural frequency, damping ratio and time constant), and state-space to transfer-function
//! conversion.
//!
//! The eigenvalues are those of `A` itself, so they carry the mass matrix: for one decoupled
//! DOF `m x' + d1 x + d2 |x| x = tau` linearised at `x0` the eigenvalue is
//! `-(d1 + 2 d2 |x0|) / m`. (Seed 000's Tables 12-14 list `d1 + 2 d2 |x0|` and call it the
//! eigenvalue.)

use crate::error::Error;
use crate::models::Parametric;
use crate::real::Dual;
use crate::system::Dynamics;
use nalgebra::allocator::Allocator;
use nalgebra::{Complex, Const, DefaultAllocator, DimDiff, DimSub, SMatrix, SVector, U1};

/// The most parameters [`param_jacobian`] handles without allocation.
pub const MAX_PARAMS: usize = 64;

/// `(A, B) = (df/dx, df/du)` at `(x0, u0)`, exact to rounding: column `j` is the derivative
/// part of `f` evaluated with dual numbers seeded in direction `j`.
pub fn jacobians<D, const NX: usize, const NU: usize>(
    model: &D,
    x0: &SVector<f64, NX>,
    u0: &SVector<f64, NU>,
) -> (SMatrix<f64, NX, NX>, SMatrix<f64, NX, NU>)
where
    D: Dynamics<NX, NU>,
{
    let xc: SVector<Dual, NX> = x0.map(Dual::cst);
    let uc: SVector<Dual, NU> = u0.map(Dual::cst);
    let mut a = SMatrix::<f64, NX, NX>::zeros();
    let mut b = SMatrix::<f64, NX, NU>::zeros();
    for j in 0..NX {
        let mut x = xc;
        x[j].eps = 1.0;
        a.set_column(j, &model.f(&x, &uc).map(|d| d.eps));
    }
    for j in 0..NU {
        let mut u = uc;
        u[j].eps = 1.0;
        b.set_column(j, &model.f(&xc, &u).map(|d| d.eps));
    }
    (a, b)
}

/// `df/dtheta` at `(x0, u0)` and the model's current parameters: writes column `j`
/// (`df/dtheta_j`, one dual direction each) into `out[j]`, for `j < n_params`.
///
/// Errors: [`Error::ParamCount`] when `out.len() != n_params`, [`Error::TooManyParams`]
/// beyond [`MAX_PARAMS`].
pub fn param_jacobian<M, const NX: usize, const NU: usize>(
    model: &M,
    x0: &SVector<f64, NX>,
    u0: &SVector<f64, NU>,
    out: &mut [SVector<f64, NX>],
) -> Result<(), Error>
where
    M: Parametric<NX, NU>,
{
    let np = model.n_params();
    if np > MAX_PARAMS {
        return Err(Error::TooManyParams {
            count: np,
            max: MAX_PARAMS,
        });
    }
    if out.len() != np {
        return Err(Error::ParamCount {
            model: "param_jacobian output",
            expected: np,
            got: out.len(),
        });
    }
    let mut values = [0.0; MAX_PARAMS];
    model.params_into(&mut values[..np]);
    let mut theta = [Dual::cst(0.0); MAX_PARAMS];
    for (t, &v) in theta.iter_mut().zip(&values[..np]) {
        *t = Dual::cst(v);
    }
    let x: SVector<Dual, NX> = x0.map(Dual::cst);
    let u: SVector<Dual, NU> = u0.map(Dual::cst);
    for (j, col) in out.iter_mut().enumerate() {
        theta[j].eps = 1.0;
        *col = model.f_with_params(&x, &u, &theta[..np]).map(|d| d.eps);
        theta[j].eps = 0.0;
    }
    Ok(())
}

/// One mode of a linear system: an eigenvalue `lambda = sigma + i omega_d` of `A`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mode {
    /// The eigenvalue (real part 1/s, imaginary part rad/s).
    pub eigenvalue: Complex<f64>,
    /// Undamped natural frequency `|lambda|`, rad/s (zero for an integrator).
    pub natural_frequency_rad_s: f64,
    /// Damping ratio `-sigma / |lambda|` (1 for a stable real mode, negative when unstable);
    /// `None` for a zero eigenvalue (integrator).
    pub damping_ratio: Option<f64>,
    /// Time constant `-1 / sigma`, s: positive for a decaying mode, negative (e-folding time
    /// of growth) for an unstable one, infinite when `sigma = 0`.
    pub time_constant_secs: f64,
}

impl Mode {
    /// The mode of eigenvalue `lambda`; `|lambda| <= zero_tol` counts as an exact zero.
    pub fn from_eigenvalue(lambda: Complex<f64>, zero_tol: f64) -> Self {
        let wn = libm::hypot(lambda.re, lambda.im);
        if wn <= zero_tol {
            return Self {
                eigenvalue: lambda,
                natural_frequency_rad_s: 0.0,
                damping_ratio: None,
                time_constant_secs: f64::INFINITY,
            };
        }
        Self {
            eigenvalue: lambda,
            natural_frequency_rad_s: wn,
            damping_ratio: Some(-lambda.re / wn),
            time_constant_secs: if lambda.re == 0.0 {
                f64::INFINITY
            } else {
                -1.0 / lambda.re
            },
        }
    }

    /// True when the mode decays (`sigma < 0`).
    pub fn is_stable(&self) -> bool {
        self.damping_ratio.is_some_and(|z| z > 0.0)
    }

    /// True for a zero eigenvalue (a pure integrator such as heading or depth).
    pub fn is_integrator(&self) -> bool {
        self.damping_ratio.is_none()
    }
}

/// The modes of `A`, sorted by natural frequency (slowest first), then by imaginary part.
///
/// Eigenvalues come from nalgebra's real Schur decomposition (no balancing). An eigenvalue
/// with `|lambda| <= 1e-9 max(1, max |a_ij|)` is reported as an integrator: the eigen solver
/// returns the exact zeros of the kinematic states as values of order `1e-16 |A|`.
///
/// A matrix with a non-finite entry, or one whose Schur iteration does not converge within
/// `300 N^2` sweeps, gets NaN modes (nalgebra's own `complex_eigenvalues` iterates forever on
/// a NaN).
pub fn modes<const N: usize>(a: &SMatrix<f64, N, N>) -> [Mode; N]
where
    Const<N>: DimSub<U1>,
    DefaultAllocator: Allocator<Const<N>, DimDiff<Const<N>, U1>> + Allocator<DimDiff<Const<N>, U1>>,
{
    let nan = nalgebra::Complex::new(f64::NAN, f64::NAN);
    let lambdas = if a.iter().all(|v| v.is_finite()) {
        a.try_schur(f64::EPSILON, 300 * N.max(2) * N.max(2))
            .map_or([nan; N].into(), |s| s.complex_eigenvalues())
    } else {
        [nan; N].into()
    };
    let scale = a.iter().fold(1.0_f64, |m, v| m.max(v.abs()));
    let tol = 1e-9 * scale;
    let mut out: [Mode; N] = core::array::from_fn(|i| Mode::from_eigenvalue(lambdas[i], tol));
    out.sort_unstable_by(|p, q| {
        p.natural_frequency_rad_s
            .total_cmp(&q.natural_frequency_rad_s)
            .then(p.eigenvalue.im.total_cmp(&q.eigenvalue.im))
    });
    out
}

/// Transfer functions `G_i(s) = e_i^T (sI - A)^-1 b` from one input column `b` to every state
/// (output matrix `C = I`), by the Faddeev-LeVerrier recursion (exact arithmetic on the
/// entries; no root finding).
///
/// Returns `(den, num)`: the characteristic polynomial `s^N + den[0] s^(N-1) + ... + den[N-1]`
/// (monic, leading one omitted) and `num[(i, k)]`, the coefficient of `s^(N-1-k)` in the
/// numerator of `G_i`. For `N = 2` this is `det(sI - A) = s^2 - tr(A) s + det(A)` and the
/// adjugate `[[s - a22, a12], [a21, s - a11]]`.
pub fn transfer_functions<const N: usize>(
    a: &SMatrix<f64, N, N>,
    b: &SVector<f64, N>,
) -> (SVector<f64, N>, SMatrix<f64, N, N>) {
    // adj(sI - A) = sum_{k=1..N} M_k s^(N-k), M_1 = I, M_k = A M_(k-1) + c_(N-k+1) I,
    // c_(N-k) = -tr(A M_k) / k, char. polynomial sum c_i s^i with c_N = 1.
    let mut den = SVector::<f64, N>::zeros();
    let mut num = SMatrix::<f64, N, N>::zeros();
    let mut m = SMatrix::<f64, N, N>::zeros();
    let mut c_prev = 1.0;
    for k in 1..=N {
        m = a * m + SMatrix::<f64, N, N>::identity() * c_prev;
        num.set_column(k - 1, &(m * b));
        let c = -(a * m).trace() / k as f64;
        den[k - 1] = c;
        c_prev = c;
    }
    (den, num)
}
