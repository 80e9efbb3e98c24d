//! Linear least squares with faer: ordinary and weighted (seed 002 eq. 14-15), with the
//! parameter covariance `s^2 (H^T W H)^-1` and standard errors.
//!
//! The regressor columns are equilibrated (scaled to unit norm) and factored by Householder
//! QR, so the normal equations are never formed; the covariance comes from the triangular
//! factor, `(H^T W H)^-1 = R^-1 R^-T`. Rank deficiency is detected from the singular values of
//! `R` and reported with the parameters involved.

use crate::error::{Error, Result};
use faer::Mat;
use faer::linalg::solvers::SolveLstsq;
use nalgebra::DMatrix;

/// The result of a linear least-squares fit `z = H theta + e`.
#[derive(Debug, Clone, PartialEq)]
pub struct LsqFit {
    /// Estimated parameters.
    pub theta: Vec<f64>,
    /// Parameter covariance `s^2 (H^T W H)^-1`.
    pub covariance: DMatrix<f64>,
    /// Standard errors, the square roots of the covariance diagonal.
    pub std_errors: Vec<f64>,
    /// Residual variance estimate `s^2 = sum w e^2 / (N - p)` (weighted units).
    pub sigma2: f64,
    /// Residuals `z - H theta`, unweighted.
    pub residuals: Vec<f64>,
    /// Mean squared residual `sum e^2 / N` (seed 002 eq. 16), unweighted.
    pub mse: f64,
    /// Condition number of the equilibrated weighted regressor (from the singular values of
    /// `R` up to 32 parameters; beyond, the ratio of its diagonal entries, an estimate).
    pub condition: f64,
}

/// Smallest ratio of singular values accepted before the problem is called rank-deficient.
pub const RANK_TOL: f64 = 1e-10;

/// Ordinary least squares. `names` label the columns in errors.
pub fn ols(h: &Mat<f64>, z: &[f64], names: &[String]) -> Result<LsqFit> {
    wls(h, z, None, names)
}

/// Weighted least squares with weights `w` (one per row, `1 / sigma_i^2`; `None`: all one).
pub fn wls(h: &Mat<f64>, z: &[f64], w: Option<&[f64]>, names: &[String]) -> Result<LsqFit> {
    let (n, p) = (h.nrows(), h.ncols());
    if z.len() != n {
        return Err(Error::DimensionMismatch {
            what: "observations",
            expected: n,
            got: z.len(),
        });
    }
    if let Some(w) = w
        && w.len() != n
    {
        return Err(Error::DimensionMismatch {
            what: "weights",
            expected: n,
            got: w.len(),
        });
    }
    if n <= p {
        return Err(Error::TooFewSamples {
            samples: n,
            params: p,
        });
    }
    let sw = |i: usize| w.map(|w| w[i].sqrt()).unwrap_or(1.0);
    let solved = solve_scaled(h, z, &sw, names)?;
    let theta = solved.theta;
    let mut residuals = vec![0.0; n];
    let (mut wss, mut ss) = (0.0, 0.0);
    for i in 0..n {
        let mut pred = 0.0;
        for j in 0..p {
            pred += h[(i, j)] * theta[j];
        }
        let e = z[i] - pred;
        residuals[i] = e;
        ss += e * e;
        let s = sw(i);
        wss += s * s * e * e;
    }
    let sigma2 = wss / (n - p) as f64;
    let covariance = &solved.inv_normal * sigma2;
    let std_errors = (0..p).map(|j| covariance[(j, j)].max(0.0).sqrt()).collect();
    Ok(LsqFit {
        theta,
        covariance,
        std_errors,
        sigma2,
        residuals,
        mse: ss / n as f64,
        condition: solved.condition,
    })
}

/// A solved, scaled least-squares problem.
pub(crate) struct Solved {
    pub theta: Vec<f64>,
    /// `(H^T W H)^-1` in the original parameter units.
    pub inv_normal: DMatrix<f64>,
    pub condition: f64,
}

/// Solves `min || diag(sw) (H theta - z) ||` with column equilibration.
pub(crate) fn solve_scaled(
    h: &Mat<f64>,
    z: &[f64],
    sw: &dyn Fn(usize) -> f64,
    names: &[String],
) -> Result<Solved> {
    let (n, p) = (h.nrows(), h.ncols());
    let mut a = Mat::<f64>::zeros(n, p);
    let mut b = Mat::<f64>::zeros(n, 1);
    for i in 0..n {
        let s = sw(i);
        for j in 0..p {
            a[(i, j)] = s * h[(i, j)];
        }
        b[(i, 0)] = s * z[i];
    }
    let mut col_scale = vec![1.0; p];
    for (j, cs) in col_scale.iter_mut().enumerate() {
        let norm = (0..n).map(|i| a[(i, j)] * a[(i, j)]).sum::<f64>().sqrt();
        if norm > 0.0 {
            *cs = 1.0 / norm;
            for i in 0..n {
                a[(i, j)] *= *cs;
            }
        }
    }
    let qr = a.qr();
    let r = qr.thin_R();
    let mut rn = DMatrix::<f64>::zeros(p, p);
    for i in 0..p {
        for j in i..p {
            rn[(i, j)] = r[(i, j)];
        }
    }
    // Cheap screen on the diagonal of R (columns are equilibrated); the SVD, which names the
    // dependent parameters, only for small problems or when the screen trips.
    let diag: Vec<f64> = (0..p).map(|i| rn[(i, i)].abs()).collect();
    let dmax = diag.iter().copied().fold(0.0, f64::max);
    let dmin = diag.iter().copied().fold(f64::INFINITY, f64::min);
    let screen_ok = dmin > 1e-8 * dmax;
    let condition = if p <= 32 || !screen_ok {
        let svd = crate::linalg::svd(&rn, false, true)?;
        let smax = svd.singular_values.max();
        let (kmin, smin) = svd.singular_values.iter().copied().enumerate().fold(
            (0, f64::INFINITY),
            |acc, (k, s)| if s < acc.1 { (k, s) } else { acc },
        );
        let condition = if smin > 0.0 {
            smax / smin
        } else {
            f64::INFINITY
        };
        if !(smin > RANK_TOL * smax) {
            let v_t = svd.v_t.expect("requested");
            let row = v_t.row(kmin);
            let params = (0..p)
                .filter(|&j| row[j].abs() > 0.2)
                .map(|j| names.get(j).cloned().unwrap_or_else(|| format!("#{j}")))
                .collect();
            return Err(Error::NotIdentifiable { params, condition });
        }
        condition
    } else {
        dmax / dmin
    };
    let x = qr.solve_lstsq(&b);
    let theta: Vec<f64> = (0..p).map(|j| x[(j, 0)] * col_scale[j]).collect();
    // (A^T A)^-1 = R^-1 R^-T in scaled units.
    let rinv =
        rn.solve_upper_triangular(&DMatrix::identity(p, p))
            .ok_or(Error::NotIdentifiable {
                params: names.to_vec(),
                condition,
            })?;
    let inv_scaled = &rinv * rinv.transpose();
    let inv_normal = DMatrix::from_fn(p, p, |i, j| {
        inv_scaled[(i, j)] * col_scale[i] * col_scale[j]
    });
    Ok(Solved {
        theta,
        inv_normal,
        condition,
    })
}

/// Least-squares solutions `argmin |H theta_c - z_c|` for several right-hand sides `z_c`
/// sharing one regressor (one QR factorisation), without covariances. Rank deficiency is
/// reported as in [`ols`].
pub fn lstsq_multi(h: &Mat<f64>, zs: &[Vec<f64>], names: &[String]) -> Result<Vec<Vec<f64>>> {
    let (n, p) = (h.nrows(), h.ncols());
    if n <= p {
        return Err(Error::TooFewSamples {
            samples: n,
            params: p,
        });
    }
    let mut col_scale = vec![1.0; p];
    let mut a = h.clone();
    for (j, cs) in col_scale.iter_mut().enumerate() {
        let norm = (0..n).map(|i| a[(i, j)] * a[(i, j)]).sum::<f64>().sqrt();
        if norm > 0.0 {
            *cs = 1.0 / norm;
            for i in 0..n {
                a[(i, j)] *= *cs;
            }
        }
    }
    let qr = a.qr();
    let r = qr.thin_R();
    let diag: Vec<f64> = (0..p).map(|i| r[(i, i)].abs()).collect();
    let dmax = diag.iter().copied().fold(0.0, f64::max);
    if let Some(j) = (0..p).find(|&j| !(diag[j] > RANK_TOL * dmax)) {
        return Err(Error::NotIdentifiable {
            params: vec![names.get(j).cloned().unwrap_or_else(|| format!("#{j}"))],
            condition: f64::INFINITY,
        });
    }
    let b = Mat::from_fn(n, zs.len(), |i, c| zs[c][i]);
    let x = qr.solve_lstsq(&b);
    Ok((0..zs.len())
        .map(|c| (0..p).map(|j| x[(j, c)] * col_scale[j]).collect())
        .collect())
}

/// A regressor matrix from rows.
pub fn matrix_from_rows(rows: &[Vec<f64>]) -> Mat<f64> {
    let p = rows.first().map(|r| r.len()).unwrap_or(0);
    Mat::from_fn(rows.len(), p, |i, j| rows[i][j])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(k: usize) -> Vec<String> {
        (0..k).map(|j| format!("c{j}")).collect()
    }

    /// A straight line through exactly known points is recovered to rounding, and the
    /// covariance matches the textbook formula for simple regression.
    #[test]
    fn line_fit_and_covariance() {
        let xs: Vec<f64> = (0..20).map(|i| i as f64 * 0.5).collect();
        // Deterministic "noise" with zero mean.
        let e: Vec<f64> = (0..20)
            .map(|i| if i % 2 == 0 { 0.1 } else { -0.1 })
            .collect();
        let z: Vec<f64> = xs.iter().zip(&e).map(|(x, e)| 2.0 + 3.0 * x + e).collect();
        let h = matrix_from_rows(&xs.iter().map(|&x| vec![1.0, x]).collect::<Vec<_>>());
        let f = ols(&h, &z, &names(2)).unwrap();
        let n = 20.0;
        let xbar = xs.iter().sum::<f64>() / n;
        let sxx: f64 = xs.iter().map(|x| (x - xbar).powi(2)).sum();
        let se_slope = (f.sigma2 / sxx).sqrt();
        assert!((f.std_errors[1] - se_slope).abs() < 1e-12 * se_slope.max(1.0));
        assert!((f.theta[1] - 3.0).abs() < 0.05 && (f.theta[0] - 2.0).abs() < 0.2);
    }

    #[test]
    fn weights_downweight_outliers_and_rank_deficiency_is_named() {
        let rows: Vec<Vec<f64>> = (0..10).map(|i| vec![1.0, i as f64]).collect();
        let mut z: Vec<f64> = (0..10).map(|i| 1.0 + i as f64).collect();
        z[9] += 100.0;
        let mut w = vec![1.0; 10];
        w[9] = 1e-12;
        let f = wls(&matrix_from_rows(&rows), &z, Some(&w), &names(2)).unwrap();
        assert!((f.theta[1] - 1.0).abs() < 1e-6, "{:?}", f.theta);
        let dup: Vec<Vec<f64>> = (0..10)
            .map(|i| vec![i as f64, 1.0, 2.0 * i as f64])
            .collect();
        let err = ols(&matrix_from_rows(&dup), &z, &names(3)).unwrap_err();
        match err {
            Error::NotIdentifiable { params, .. } => assert_eq!(params, vec!["c0", "c2"]),
            e => panic!("{e}"),
        }
    }
}
