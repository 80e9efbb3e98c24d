//! The HUGIN black-box start (seed 001 sec. V, steps 1-2): a start for the grey-box fit
//! without any prior guess.
//!
//! 1. Resample every experiment on a uniform grid: outputs by linear interpolation, the held
//!    input by its mean over each grid interval (so steps between grid points keep their
//!    effect on the next sample, instead of a whole-sample delay error).
//! 2. Fit a high-order FIR model `y_k = sum_{i=1}^{n} g_i u_{k-i}` by least squares.
//! 3. Simulate the FIR model noise-free on the true input.
//! 4. Fit ARX(na, nb, nk) with a common denominator for all outputs on that simulation
//!    (an output-error-like estimate, better suited for simulation than ARX on raw data),
//!    refined by Steiglitz-McBride iterations ([`HuginParams::refine_iterations`]).
//! 5. Write it as a discrete state space (controllable canonical form, `B = e1`).
//! 6. Inverse sampling: `(A, B)` from the principal logarithm of `[[Ad, Bd], [0, I]]`
//!    (zero-order hold), refused when `Ad` has a negative real eigenvalue.
//! 7. Change of state variables `x := C x`, so that `C = I` and the states are the measured
//!    outputs, as the lumped models (seed 001 eq. 17) need.

use crate::data::{Experiment, interp_linear, interval_means};
use crate::error::{Error, Result};
use crate::linalg::d2c_zoh;
use crate::lsq::{self, matrix_from_rows};
use nalgebra::DMatrix;

/// Settings of the HUGIN start.
#[derive(Debug, Clone, PartialEq)]
pub struct HuginParams {
    /// Uniform resampling interval, s (`None`: the median sample interval of the data).
    pub dt_secs: Option<f64>,
    /// FIR order `n` (`None`: a fifth of the shortest resampled experiment, at most 150).
    pub fir_order: Option<usize>,
    /// ARX denominator order (the seed's 2).
    pub na: usize,
    /// ARX numerator length (the seed's 2).
    pub nb: usize,
    /// ARX input delay in samples (the seed's 1; ZOH sampling of a strictly proper system).
    pub nk: usize,
    /// Steiglitz-McBride refinements of the ARX fit: refit on the signals filtered by the
    /// current `1 / A(q)`, which turns the equation-error ARX estimate into the output-error
    /// one the seed aims at (the FIR simulation still carries the FIR's estimation error, and
    /// equation error amplifies it at fast sampling). 0 gives the plain ARX of the seed.
    pub refine_iterations: usize,
}

impl Default for HuginParams {
    fn default() -> Self {
        Self {
            dt_secs: None,
            fir_order: None,
            na: 2,
            nb: 2,
            nk: 1,
            refine_iterations: 20,
        }
    }
}

/// Every intermediate result of the HUGIN start.
#[derive(Debug, Clone, PartialEq)]
pub struct HuginStart {
    /// Resampling interval, s.
    pub dt_secs: f64,
    /// Output names (the measured states, in order).
    pub outputs: Vec<String>,
    /// Input name.
    pub input: String,
    /// FIR coefficients per output, `g_1..g_n`.
    pub fir: Vec<Vec<f64>>,
    /// ARX denominator `1 + a_1 q^-1 + ... + a_na q^-na`: `[a_1..a_na]`.
    pub arx_a: Vec<f64>,
    /// ARX numerators per output, `[b_1..b_nb]` (delay `nk`).
    pub arx_b: Vec<Vec<f64>>,
    /// Discrete state matrix (controllable canonical form).
    pub ad: DMatrix<f64>,
    /// Discrete input matrix.
    pub bd: DMatrix<f64>,
    /// Discrete output matrix.
    pub cd: DMatrix<f64>,
    /// Continuous state matrix in the basis with `C = I` (rows/columns: outputs).
    pub a: DMatrix<f64>,
    /// Continuous input matrix in that basis.
    pub b: DMatrix<f64>,
}

impl HuginStart {
    /// The lumped steering parameters `[a11 a12 a21 a22 b1 b2]` (outputs must be `v r`).
    pub fn steering_params(&self) -> Result<[f64; 6]> {
        if self.outputs != ["v", "r"] {
            return Err(Error::DimensionMismatch {
                what: "HUGIN start outputs (expected v, r)",
                expected: 2,
                got: self.outputs.len(),
            });
        }
        let (a, b) = (&self.a, &self.b);
        Ok([
            a[(0, 0)],
            a[(0, 1)],
            a[(1, 0)],
            a[(1, 1)],
            b[(0, 0)],
            b[(1, 0)],
        ])
    }
}

/// A uniform resampling of one experiment: outputs (rows: outputs) and the input.
fn resample(
    exp: &Experiment,
    outputs: &[&str],
    input: &str,
    dt: f64,
) -> Result<(Vec<Vec<f64>>, Vec<f64>)> {
    let t = exp.t();
    let n = ((exp.duration_secs() / dt).floor() as usize) + 1;
    let grid: Vec<f64> = (0..n).map(|k| t[0] + k as f64 * dt).collect();
    let ys = outputs
        .iter()
        .map(|o| Ok(interp_linear(t, exp.require("hugin", o)?, &grid)))
        .collect::<Result<Vec<_>>>()?;
    let u = interval_means(t, &exp.held_input("hugin", input)?, &grid, dt);
    Ok((ys, u))
}

/// The HUGIN start from `experiments` for the single-input model with measured states
/// `outputs` and input `input`. The number of outputs must equal the state dimension
/// `max(na, nb + nk - 1)` for the change of basis to `C = I`.
pub fn hugin_start(
    experiments: &[Experiment],
    outputs: &[&str],
    input: &str,
    params: &HuginParams,
) -> Result<HuginStart> {
    let HuginParams { na, nb, nk, .. } = *params;
    let nstate = na.max(nb + nk - 1);
    if outputs.len() != nstate {
        return Err(Error::DimensionMismatch {
            what: "outputs for C = I (state dimension of the ARX model)",
            expected: nstate,
            got: outputs.len(),
        });
    }
    let dt = match params.dt_secs {
        Some(d) if d > 0.0 => d,
        Some(d) => {
            return Err(Error::InvalidOption {
                option: "dt_secs",
                value: d,
                expected: "> 0",
            });
        }
        None => median_interval(experiments),
    };
    let data = experiments
        .iter()
        .map(|e| resample(e, outputs, input, dt))
        .collect::<Result<Vec<_>>>()?;
    let shortest = data.iter().map(|(_, u)| u.len()).min().unwrap_or(0);
    let nfir = params.fir_order.unwrap_or((shortest / 5).clamp(2, 150));
    if shortest <= nfir + 1 {
        return Err(Error::TooFewSamples {
            samples: shortest,
            params: nfir,
        });
    }
    let varies = experiments.iter().any(|e| {
        e.held_input("hugin", input)
            .map(|u| u.iter().any(|&v| v != u[0]))
            .unwrap_or(false)
    });
    if !varies {
        return Err(Error::ConstantInput {
            input: input.to_string(),
            params: outputs
                .iter()
                .map(|o| format!("the {o} response"))
                .collect(),
        });
    }
    // 2. FIR per output: one regressor matrix and one QR for all outputs when no output
    //    sample is missing, else one fit per output over its valid rows.
    let fir_names: Vec<String> = (1..=nfir).map(|i| format!("g{i}")).collect();
    let complete = data
        .iter()
        .all(|(ys, _)| ys.iter().all(|y| y[nfir..].iter().all(|v| v.is_finite())));
    let mut fir = Vec::with_capacity(outputs.len());
    if complete {
        let mut rows = Vec::new();
        let mut zs: Vec<Vec<f64>> = vec![Vec::new(); outputs.len()];
        for (ys, u) in &data {
            for k in nfir..u.len() {
                rows.push((1..=nfir).map(|i| u[k - i]).collect::<Vec<_>>());
                for (c, z) in zs.iter_mut().enumerate() {
                    z.push(ys[c][k]);
                }
            }
        }
        fir = lsq::lstsq_multi(&matrix_from_rows(&rows), &zs, &fir_names)?;
    } else {
        for c in 0..outputs.len() {
            let mut rows = Vec::new();
            let mut z = Vec::new();
            for (ys, u) in &data {
                for k in nfir..u.len() {
                    if !ys[c][k].is_finite() {
                        continue;
                    }
                    rows.push((1..=nfir).map(|i| u[k - i]).collect::<Vec<_>>());
                    z.push(ys[c][k]);
                }
            }
            fir.push(lsq::ols(&matrix_from_rows(&rows), &z, &fir_names)?.theta);
        }
    }
    // 3. Noise-free FIR simulation.
    let sims: Vec<Vec<Vec<f64>>> = data
        .iter()
        .map(|(_, u)| {
            fir.iter()
                .map(|g| {
                    (0..u.len())
                        .map(|k| (1..=nfir.min(k)).map(|i| g[i - 1] * u[k - i]).sum())
                        .collect()
                })
                .collect()
        })
        .collect();
    // 4. ARX with a common denominator: unknowns [a_1..a_na, b_{c,1..nb} for each c].
    let ny = outputs.len();
    let np = na + ny * nb;
    let mut names: Vec<String> = (1..=na).map(|i| format!("a{i}")).collect();
    for o in outputs {
        names.extend((1..=nb).map(|j| format!("b{j}[{o}]")));
    }
    let start = nfir.max(na).max(nk + nb - 1);
    let arx_rows = |ufilt: &[Vec<f64>], yfilt: &[Vec<Vec<f64>>]| {
        let mut rows = Vec::new();
        let mut z = Vec::new();
        for (u, ys) in ufilt.iter().zip(yfilt) {
            for c in 0..ny {
                for k in start..u.len() {
                    let mut row = vec![0.0; np];
                    for i in 1..=na {
                        row[i - 1] = -ys[c][k - i];
                    }
                    for j in 0..nb {
                        row[na + c * nb + j] = u[k - nk - j];
                    }
                    rows.push(row);
                    z.push(ys[c][k]);
                }
            }
        }
        (rows, z)
    };
    let inputs: Vec<Vec<f64>> = data.iter().map(|(_, u)| u.clone()).collect();
    let (rows, z) = arx_rows(&inputs, &sims);
    let mut arx = lsq::ols(&matrix_from_rows(&rows), &z, &names)?.theta;
    for _ in 0..params.refine_iterations {
        let a: Vec<f64> = arx[..na].to_vec();
        if !stable_polynomial(&a) {
            break;
        }
        let uf: Vec<Vec<f64>> = inputs.iter().map(|u| filter_ar(&a, u)).collect();
        let yf: Vec<Vec<Vec<f64>>> = sims
            .iter()
            .map(|ys| ys.iter().map(|y| filter_ar(&a, y)).collect())
            .collect();
        let (rows, z) = arx_rows(&uf, &yf);
        let next = lsq::ols(&matrix_from_rows(&rows), &z, &names)?.theta;
        let change = next
            .iter()
            .zip(&arx)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        arx = next;
        if change < 1e-12 {
            break;
        }
    }
    let arx_a = arx[..na].to_vec();
    let arx_b: Vec<Vec<f64>> = (0..ny)
        .map(|c| arx[na + c * nb..na + (c + 1) * nb].to_vec())
        .collect();
    // 5. Controllable canonical form.
    let n = nstate;
    let mut ad = DMatrix::<f64>::zeros(n, n);
    for i in 0..na {
        ad[(0, i)] = -arx_a[i];
    }
    for i in 1..n {
        ad[(i, i - 1)] = 1.0;
    }
    let mut bd = DMatrix::<f64>::zeros(n, 1);
    bd[(0, 0)] = 1.0;
    let mut cd = DMatrix::<f64>::zeros(ny, n);
    for c in 0..ny {
        for j in 0..nb {
            cd[(c, nk - 1 + j)] = arx_b[c][j];
        }
    }
    // 6. Inverse sampling.
    let (ac, bc) = d2c_zoh(&ad, &bd, dt)?;
    // 7. Basis with C = I.
    let svd = crate::linalg::svd(&cd, false, false)?;
    let smin = svd.singular_values.min();
    if !(smin > 1e-12 * svd.singular_values.max()) {
        return Err(Error::SingularOutputMatrix { sigma_min: smin });
    }
    let cinv = cd
        .clone()
        .try_inverse()
        .ok_or(Error::SingularOutputMatrix { sigma_min: smin })?;
    let a = &cd * ac * &cinv;
    let b = &cd * bc;
    Ok(HuginStart {
        dt_secs: dt,
        outputs: outputs.iter().map(|s| s.to_string()).collect(),
        input: input.to_string(),
        fir,
        arx_a,
        arx_b,
        ad,
        bd,
        cd,
        a,
        b,
    })
}

/// `y_k = x_k - sum_i a_i y_{k-i}`: filtering by `1 / A(q)`.
fn filter_ar(a: &[f64], x: &[f64]) -> Vec<f64> {
    let mut y = vec![0.0; x.len()];
    for k in 0..x.len() {
        let mut v = x[k];
        for (i, ai) in a.iter().enumerate() {
            if k > i {
                v -= ai * y[k - 1 - i];
            }
        }
        y[k] = v;
    }
    y
}

/// True when every root of `z^n + a_1 z^(n-1) + ... + a_n` lies strictly inside the unit
/// circle (companion-matrix eigenvalues).
fn stable_polynomial(a: &[f64]) -> bool {
    let n = a.len();
    if n == 0 {
        return true;
    }
    let mut c = DMatrix::<f64>::zeros(n, n);
    for i in 0..n {
        c[(0, i)] = -a[i];
    }
    for i in 1..n {
        c[(i, i - 1)] = 1.0;
    }
    crate::linalg::eigenvalues(&c).is_ok_and(|ev| ev.iter().all(|z| z.norm() < 1.0 - 1e-9))
}

/// The median sample interval over all experiments, s.
pub fn median_interval(experiments: &[Experiment]) -> f64 {
    let mut d: Vec<f64> = experiments
        .iter()
        .flat_map(|e| e.t().windows(2).map(|w| w[1] - w[0]).collect::<Vec<_>>())
        .collect();
    if d.is_empty() {
        return 1.0;
    }
    d.sort_by(|a, b| a.total_cmp(b));
    d[d.len() / 2]
}
