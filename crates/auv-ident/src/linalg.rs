//! Small dense matrix functions: the exponential (sampling) and the principal real logarithm
//! (inverse sampling), and the zero-order-hold discretisation built on them; the SVD and
//! the eigenvalues with a bounded iteration count.

use crate::error::{Error, Result};
use nalgebra::{Complex, DMatrix, DVector, Dyn, SVD};

/// Iteration budget of the SVD and Schur iterations for an `n`-sized matrix: nalgebra's
/// `svd()` and `complex_eigenvalues()` iterate until convergence, which never comes for a
/// matrix with a NaN (a 6-DOF candidate fit hung in `svd()` for over 15 min). LAPACK allows 30
/// sweeps per eigenvalue; this is ten times as many.
fn budget(n: usize) -> usize {
    300 * n.max(2) * n.max(2)
}

fn decomposition(what: &'static str, m: &DMatrix<f64>, why: String) -> Error {
    Error::Decomposition {
        what,
        rows: m.nrows(),
        cols: m.ncols(),
        why,
    }
}

/// The singular value decomposition of `m` (singular values in descending order), refused
/// for a non-finite entry or when it does not converge.
pub fn svd(m: &DMatrix<f64>, compute_u: bool, compute_v: bool) -> Result<SVD<f64, Dyn, Dyn>> {
    const WHAT: &str = "singular value decomposition";
    if m.iter().any(|v| !v.is_finite()) {
        return Err(decomposition(WHAT, m, "a non-finite entry".into()));
    }
    let n = m.nrows().max(m.ncols());
    m.clone()
        .try_svd(compute_u, compute_v, f64::EPSILON, budget(n))
        .ok_or_else(|| {
            decomposition(
                WHAT,
                m,
                format!("no convergence in {} iterations", budget(n)),
            )
        })
}

/// The eigenvalues of the square matrix `m` (real Schur form, no balancing), refused for a
/// non-finite entry or when the iteration does not converge.
pub fn eigenvalues(m: &DMatrix<f64>) -> Result<DVector<Complex<f64>>> {
    const WHAT: &str = "eigenvalues";
    if m.iter().any(|v| !v.is_finite()) {
        return Err(decomposition(WHAT, m, "a non-finite entry".into()));
    }
    let n = m.nrows();
    m.clone()
        .try_schur(f64::EPSILON, budget(n))
        .map(|s| s.complex_eigenvalues())
        .ok_or_else(|| {
            decomposition(
                WHAT,
                m,
                format!("no convergence in {} iterations", budget(n)),
            )
        })
}

/// The matrix exponential by scaling and squaring with a diagonal Pade(8) approximant
/// (relative accuracy near machine precision for the small, well-scaled matrices of lumped
/// models).
pub fn expm(a: &DMatrix<f64>) -> DMatrix<f64> {
    let n = a.nrows();
    let norm = a.column_iter().map(|c| c.abs().sum()).fold(0.0, f64::max);
    let s = if norm > 0.5 {
        (norm / 0.5).log2().ceil() as i32
    } else {
        0
    };
    let a = a / 2f64.powi(s);
    // Pade(8,8) coefficients c_k = (2q-k)! q! / ((2q)! k! (q-k)!), q = 8.
    let q = 8usize;
    let mut c = vec![1.0f64; q + 1];
    for k in 1..=q {
        c[k] = c[k - 1] * ((q - k + 1) as f64) / ((k * (2 * q - k + 1)) as f64);
    }
    let id = DMatrix::<f64>::identity(n, n);
    let mut num = id.clone() * c[0];
    let mut den = id.clone() * c[0];
    let mut pw = id.clone();
    for (k, ck) in c.iter().enumerate().skip(1) {
        pw = &pw * &a;
        num += &pw * *ck;
        den += &pw * (if k % 2 == 0 { *ck } else { -*ck });
    }
    let mut e = den
        .lu()
        .solve(&num)
        .expect("Pade denominator is nonsingular for |A| <= 0.5");
    for _ in 0..s {
        e = &e * &e;
    }
    e
}

/// The principal real logarithm of `a`: the real `L` with `exp(L) = a` and eigenvalues with
/// imaginary parts in `(-pi, pi)`.
///
/// Refuses ([`Error::NoRealLogarithm`]) when `a` has an eigenvalue on the closed negative real
/// axis (then no principal real logarithm exists; a sampled continuous system never has
/// one). Method: inverse scaling and squaring, with square roots by the Denman-Beavers
/// iteration until `|A - I| < 1/4`, then `log(I + X)` by 12-point Gauss-Legendre quadrature of
/// `int_0^1 X (I + s X)^-1 ds`.
pub fn logm(a: &DMatrix<f64>) -> Result<DMatrix<f64>> {
    let n = a.nrows();
    let scale = a.amax().max(f64::MIN_POSITIVE);
    for ev in eigenvalues(a)?.iter() {
        if ev.im.abs() <= 1e-9 * scale && ev.re <= 1e-14 * scale {
            return Err(Error::NoRealLogarithm {
                re: ev.re,
                im: ev.im,
            });
        }
    }
    let id = DMatrix::<f64>::identity(n, n);
    let mut y = a.clone();
    let mut k = 0;
    while (&y - &id)
        .column_iter()
        .map(|c| c.abs().sum())
        .fold(0.0, f64::max)
        > 0.25
    {
        y = sqrtm_db(&y)?;
        k += 1;
        if k > 60 {
            return Err(Error::NoRealLogarithm {
                re: f64::NAN,
                im: 0.0,
            });
        }
    }
    let x = &y - &id;
    // Gauss-Legendre nodes/weights on [-1, 1], 12 points.
    const GL: [(f64, f64); 6] = [
        (0.125_233_408_511_468_9, 0.249_147_045_813_402_8),
        (0.367_831_498_998_180_2, 0.233_492_536_538_354_8),
        (0.587_317_954_286_617_4, 0.203_167_426_723_065_9),
        (0.769_902_674_194_304_7, 0.160_078_328_543_346_2),
        (0.904_117_256_370_474_9, 0.106_939_325_995_318_4),
        (0.981_560_634_246_719_3, 0.047_175_336_386_511_8),
    ];
    let mut l = DMatrix::<f64>::zeros(n, n);
    for &(node, w) in &GL {
        for sgn in [-1.0, 1.0] {
            let s = 0.5 * (1.0 + sgn * node);
            let m = &id + &x * s;
            let sol = m.lu().solve(&x).ok_or(Error::NoRealLogarithm {
                re: f64::NAN,
                im: 0.0,
            })?;
            l += sol * (0.5 * w);
        }
    }
    Ok(l * 2f64.powi(k))
}

/// Principal square root by the Denman-Beavers iteration.
fn sqrtm_db(a: &DMatrix<f64>) -> Result<DMatrix<f64>> {
    let n = a.nrows();
    let mut y = a.clone();
    let mut z = DMatrix::<f64>::identity(n, n);
    for _ in 0..100 {
        let yi = y
            .clone()
            .try_inverse()
            .ok_or(Error::NoRealLogarithm { re: 0.0, im: 0.0 })?;
        let zi = z
            .clone()
            .try_inverse()
            .ok_or(Error::NoRealLogarithm { re: 0.0, im: 0.0 })?;
        let y1 = (&y + &zi) * 0.5;
        let z1 = (&z + &yi) * 0.5;
        let diff = (&y1 - &y).amax() / y1.amax().max(f64::MIN_POSITIVE);
        y = y1;
        z = z1;
        if diff < 1e-15 {
            break;
        }
    }
    Ok(y)
}

/// Zero-order-hold discretisation of `x' = A x + B u` over `dt_secs`:
/// `[[Ad, Bd], [0, I]] = exp([[A, B], [0, 0]] dt)`.
pub fn c2d_zoh(a: &DMatrix<f64>, b: &DMatrix<f64>, dt_secs: f64) -> (DMatrix<f64>, DMatrix<f64>) {
    let (n, m) = (a.nrows(), b.ncols());
    let mut big = DMatrix::<f64>::zeros(n + m, n + m);
    big.view_mut((0, 0), (n, n)).copy_from(&(a * dt_secs));
    big.view_mut((0, n), (n, m)).copy_from(&(b * dt_secs));
    let e = expm(&big);
    (
        e.view((0, 0), (n, n)).into_owned(),
        e.view((0, n), (n, m)).into_owned(),
    )
}

/// Inverse zero-order-hold sampling: the continuous `(A, B)` whose ZOH discretisation over
/// `dt_secs` is `(Ad, Bd)`, from the logarithm of `[[Ad, Bd], [0, I]]`.
pub fn d2c_zoh(
    ad: &DMatrix<f64>,
    bd: &DMatrix<f64>,
    dt_secs: f64,
) -> Result<(DMatrix<f64>, DMatrix<f64>)> {
    let (n, m) = (ad.nrows(), bd.ncols());
    // The eigenvalues of the augmented matrix are those of Ad and ones: check Ad alone.
    let scale = ad.amax().max(f64::MIN_POSITIVE);
    for ev in eigenvalues(ad)?.iter() {
        if ev.im.abs() <= 1e-9 * scale && ev.re <= 1e-14 * scale {
            return Err(Error::NoRealLogarithm {
                re: ev.re,
                im: ev.im,
            });
        }
    }
    let mut big = DMatrix::<f64>::identity(n + m, n + m);
    big.view_mut((0, 0), (n, n)).copy_from(ad);
    big.view_mut((0, n), (n, m)).copy_from(bd);
    let l = logm(&big)? / dt_secs;
    Ok((
        l.view((0, 0), (n, n)).into_owned(),
        l.view((0, n), (n, m)).into_owned(),
    ))
}

/// The triangular factor `R` of the Householder QR of the `m x n` matrix `a` (column-major,
/// overwritten), as an `n x n` upper-triangular matrix (rows past `m` zero). Plain loops over
/// contiguous columns: for the tall, skinny Jacobians of output error (thousands of rows, a
/// few columns) this is one pass per column with no blocking or scaling overhead. Unscaled
/// norms: entries must stay below about 1e150 in magnitude. Compiled for the best instruction
/// set of the CPU (runtime dispatch; no fused multiply-add, so the same bits everywhere).
pub fn householder_r(a: &mut [f64], m: usize, n: usize) -> DMatrix<f64> {
    assert_eq!(a.len(), m * n, "column-major m x n");
    struct Op<'a>(&'a mut [f64], usize, usize);
    impl pulp::WithSimd for Op<'_> {
        type Output = DMatrix<f64>;
        #[inline(always)]
        fn with_simd<S: pulp::Simd>(self, _simd: S) -> DMatrix<f64> {
            householder_r_impl(self.0, self.1, self.2)
        }
    }
    pulp::Arch::new().dispatch(Op(a, m, n))
}

#[inline(always)]
fn householder_r_impl(a: &mut [f64], m: usize, n: usize) -> DMatrix<f64> {
    let mut r = DMatrix::zeros(n, n);
    for k in 0..n.min(m) {
        let (done, rest) = a.split_at_mut((k + 1) * m);
        let v = &mut done[k * m + k..(k + 1) * m];
        let alpha = dot(v, v).sqrt();
        if alpha > 0.0 {
            // v = x - beta e1 with beta = -sign(x0) |x|; H = I - 2 v v^T / (v^T v).
            let beta = if v[0] > 0.0 { -alpha } else { alpha };
            v[0] -= beta;
            let vv = 2.0 / dot(v, v);
            for (j, col) in rest.chunks_exact_mut(m).enumerate() {
                let c = &mut col[k..];
                let s = vv * dot(v, c);
                c.iter_mut().zip(v.iter()).for_each(|(c, v)| *c -= s * v);
                r[(k, k + 1 + j)] = c[0];
            }
            r[(k, k)] = beta;
        } else {
            for (j, col) in rest.chunks_exact(m).enumerate() {
                r[(k, k + 1 + j)] = col[k];
            }
        }
    }
    r
}

/// `a . b` with sixteen partial sums (independent chains that vectorise; deterministic,
/// though not the same rounding as a sequential sum).
#[inline(always)]
pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    const K: usize = 16;
    let mut acc = [0.0; K];
    let (ca, cb) = (a.chunks_exact(K), b.chunks_exact(K));
    let tail: f64 = ca
        .remainder()
        .iter()
        .zip(cb.remainder())
        .map(|(x, y)| x * y)
        .sum();
    for (x, y) in ca.zip(cb) {
        for l in 0..K {
            acc[l] += x[l] * y[l];
        }
    }
    let mut w = K;
    while w > 1 {
        w /= 2;
        for l in 0..w {
            acc[l] += acc[l + w];
        }
    }
    acc[0] + tail
}

#[cfg(test)]
mod tests {
    use super::*;

    /// exp of a rotation generator is the rotation; log undoes exp (round trip to 1e-12).
    #[test]
    fn exp_and_log_round_trip() {
        let w = 0.7;
        let a = DMatrix::from_row_slice(2, 2, &[0.0, -w, w, 0.0]);
        let e = expm(&a);
        assert!((e[(0, 0)] - w.cos()).abs() < 1e-14 && (e[(1, 0)] - w.sin()).abs() < 1e-14);
        let m = DMatrix::from_row_slice(3, 3, &[-1.0, -1.2, 0.3, -0.3, -1.5, -0.9, 0.2, 0.1, -0.4]);
        let l = logm(&expm(&(&m * 0.37))).unwrap();
        assert!((l - &m * 0.37).amax() < 1e-12);
    }

    #[test]
    fn zoh_round_trip_and_refusal() {
        let a = DMatrix::from_row_slice(2, 2, &[-1.0, -1.2, -0.3, -1.5]);
        let b = DMatrix::from_row_slice(2, 1, &[0.3, -0.9]);
        let (ad, bd) = c2d_zoh(&a, &b, 0.5);
        let (a2, b2) = d2c_zoh(&ad, &bd, 0.5).unwrap();
        assert!((a2 - &a).amax() < 1e-12 && (b2 - &b).amax() < 1e-12);
        let neg = DMatrix::from_row_slice(2, 2, &[-0.5, 0.0, 0.0, 0.9]);
        assert!(matches!(
            d2c_zoh(&neg, &b, 1.0),
            Err(Error::NoRealLogarithm { re, .. }) if (re + 0.5).abs() < 1e-12
        ));
    }

    /// `R` of a tall matrix against the normal equations (`R^T R = A^T A`) and against
    /// nalgebra's QR (the same `|R_ij|`, signs per row aside).
    #[test]
    fn householder_r_of_a_tall_matrix() {
        let (m, n) = (57, 5);
        let a = DMatrix::from_fn(m, n, |i, j| {
            ((i * 7 + j * 13) % 11) as f64 - 5.0 + 0.1 * j as f64
        });
        let mut col: Vec<f64> = a.as_slice().to_vec();
        let r = householder_r(&mut col, m, n);
        let ata = a.transpose() * &a;
        let rtr = r.transpose() * &r;
        assert!((rtr - &ata).amax() <= 1e-12 * ata.amax());
        let r2 = a.qr().r();
        for i in 0..n {
            for j in 0..n {
                assert!((r[(i, j)].abs() - r2[(i, j)].abs()).abs() <= 1e-12 * ata.amax().sqrt());
                if j < i {
                    assert_eq!(r[(i, j)], 0.0);
                }
            }
        }
        // Fewer rows than columns: the rows past m stay zero.
        let mut short = vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
        let r = householder_r(&mut short, 2, 3);
        assert_eq!(r.row(2).iter().copied().collect::<Vec<_>>(), vec![0.0; 3]);
        assert!((r[(0, 0)].abs() - 5f64.sqrt()).abs() < 1e-15);
    }
}
