//! Output error: Gauss-Newton with Levenberg-Marquardt damping on free-run simulation
//! residuals (seed 001 eq. 26, seed 002 eq. 10).
//!
//! The cost is `sum_e sum_k sum_c w_c (y_c(t_k) - yhat_c(t_k; theta))^2` over every
//! experiment `e`, sample `k` and measured channel `c` (missing samples skipped), with
//! `w_c = 1 / sigma_c^2` from the channel's noise level. `yhat` is the free-run simulation
//! ([`crate::sim`]) at the measured, non-uniform sample times; its Jacobian comes from the
//! forward sensitivity equations, exact to the integration tolerance.
//!
//! Unknowns: the free model parameters, shared by all experiments, and (optionally) the
//! initial values of the measured states of each experiment. Bounds hold by projection.
//!
//! The solver has the shape of argmin's: [`OeSolver::next_iter`] does one Gauss-Newton
//! iteration (with as many damping increases as it needs) and returns the
//! [`TerminationReason`] once it stops; [`fit`] runs it to the end.
//!
//! Covariance: `s^2 (J^T W J)^-1` with `s^2 = cost / (m - n)` at the optimum (`m` residuals,
//! `n` unknowns), so an overall misjudged noise level is corrected. With
//! [`Weights::Auto`] the channel noise levels are first estimated from the data and, after the
//! first convergence, re-estimated from the residuals and the fit continued
//! ([`OeParams::reweight`]), so the relative weights are the maximum-likelihood ones.

use crate::data::Experiment;
use crate::error::{Error, Result};
use crate::model::{OeModel, ParamSpec, dims, input_coupled_params};
use crate::sim::{self, Direction, InputTable};
use auv_core::integrate::StepControl;
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

/// How the output channels are weighted.
#[derive(Debug, Clone, PartialEq)]
pub enum Weights {
    /// `1 / sigma_c^2` with `sigma_c` estimated from the data (the scatter of each sample
    /// about the line through its neighbours), then from the residuals when
    /// [`OeParams::reweight`] is set.
    Auto,
    /// All channels weight one (the plain sum of squares of seed 001 eq. 26).
    Uniform,
    /// Given noise standard deviations per channel name (channels not named weight one).
    NoiseStd(Vec<(String, f64)>),
}

/// Settings of the output-error fit.
#[derive(Debug, Clone, PartialEq)]
pub struct OeParams {
    /// Most Gauss-Newton iterations (accepted steps).
    pub max_iterations: usize,
    /// Stop when an accepted step lowers the cost by less than this fraction, or when the
    /// Gauss-Newton model predicts that the next step cannot (`|Q^T r|^2` below this fraction
    /// of the cost).
    pub cost_tolerance: f64,
    /// Stop when the step is below this fraction of the unknowns' norm.
    pub step_tolerance: f64,
    /// Stop when every Jacobian column is this close to orthogonal to the residual
    /// (cosine; MINPACK's `gtol`).
    pub gradient_tolerance: f64,
    /// Initial Levenberg-Marquardt damping, relative to `diag(J^T J)`.
    pub lambda_init: f64,
    /// Estimate the initial values of the measured states of each experiment, and of the
    /// rates it does not log whose angle it does (else they are the first measured samples,
    /// and the angle's slope: [`crate::sim::initial_state`]).
    pub estimate_initial_state: bool,
    /// Channel weights.
    pub weights: Weights,
    /// With [`Weights::Auto`]: re-estimate the noise levels from the residuals after the first
    /// convergence and continue.
    pub reweight: bool,
    /// Parameters held at their start values.
    pub fixed: Vec<String>,
    /// Error control of the simulations.
    pub step_control: StepControl,
    /// Stops the fit with [`Error::Cancelled`] at its next iteration once set.
    pub cancel: Cancel,
}

/// A flag that stops a running fit ([`OeParams::cancel`]): set from another thread when the
/// fit's result is no longer needed. Settings with flags compare equal.
#[derive(Debug, Clone, Default)]
pub struct Cancel(Option<std::sync::Arc<std::sync::atomic::AtomicBool>>);

impl Cancel {
    /// A flag that can be set ([`Cancel::set`]).
    pub fn new() -> Self {
        Self(Some(Default::default()))
    }

    /// Sets the flag: every fit holding it stops.
    pub fn set(&self) {
        if let Some(f) = &self.0 {
            f.store(true, std::sync::atomic::Ordering::Relaxed);
        }
    }

    /// Whether the flag is set.
    pub fn is_set(&self) -> bool {
        self.0
            .as_ref()
            .is_some_and(|f| f.load(std::sync::atomic::Ordering::Relaxed))
    }
}

impl PartialEq for Cancel {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

impl Default for OeParams {
    fn default() -> Self {
        Self {
            max_iterations: 50,
            cost_tolerance: 1e-9,
            step_tolerance: 1e-9,
            gradient_tolerance: 1e-8,
            lambda_init: 1e-4,
            estimate_initial_state: true,
            weights: Weights::Auto,
            reweight: true,
            fixed: Vec::new(),
            step_control: sim::default_step_control(),
            cancel: Cancel::default(),
        }
    }
}

/// Why the fit stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TerminationReason {
    /// The relative cost decrease, made or predicted, fell below
    /// [`OeParams::cost_tolerance`].
    CostConverged,
    /// The step fell below [`OeParams::step_tolerance`].
    StepConverged,
    /// The residual is orthogonal to the Jacobian's columns ([`OeParams::gradient_tolerance`]).
    GradientConverged,
    /// No damping found a lower cost: a (local) minimum to machine precision.
    NoDescent,
    /// [`OeParams::max_iterations`] reached.
    MaxIterations,
}

/// One line of the iteration table (seed 001 Table III).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct IterationRecord {
    /// Iteration number (0 = start).
    pub iteration: usize,
    /// Weighted sum of squared residuals after the iteration.
    pub cost: f64,
    /// Norm of the cost gradient `2 J^T W r` at the start of the iteration.
    pub gradient_norm: f64,
    /// Norm of the accepted step in the unknowns (0 for the start).
    pub step: f64,
    /// Damping used.
    pub lambda: f64,
    /// True on the iteration where the channel weights were re-estimated (the cost jumps).
    pub reweighted: bool,
}

/// The result of an output-error fit.
#[derive(Debug, Clone, PartialEq)]
pub struct OeReport {
    /// Model name.
    pub model: String,
    /// Parameter names, in model order.
    pub param_names: Vec<String>,
    /// Fitted parameters (fixed ones at their start), in model order.
    pub params: Vec<f64>,
    /// Whether each parameter was estimated.
    pub free: Vec<bool>,
    /// Standard errors (0 for fixed parameters).
    pub std_errors: Vec<f64>,
    /// 95% confidence intervals (Student t with `m - n` degrees of freedom).
    pub ci95: Vec<(f64, f64)>,
    /// Covariance of the free parameters, in model order of the free ones.
    pub covariance: DMatrix<f64>,
    /// Initial state of each experiment (estimated or measured).
    pub initial_states: Vec<Vec<f64>>,
    /// Output channel names.
    pub output_names: Vec<String>,
    /// Noise standard deviation per output channel from the final residuals.
    pub noise_std: Vec<f64>,
    /// Final weighted cost.
    pub cost: f64,
    /// `s^2 = cost / (m - n)`: 1 when the weights match the residual noise.
    pub noise_scale: f64,
    /// Number of residuals `m`.
    pub n_residuals: usize,
    /// Number of unknowns `n` (free parameters plus estimated initial states).
    pub n_unknowns: usize,
    /// The iteration table.
    pub iterations: Vec<IterationRecord>,
    /// Why the fit stopped.
    pub termination: TerminationReason,
    /// Right-hand side evaluations of the augmented systems, all simulations together.
    pub rhs_evals: u64,
    /// The free parameters that ended at one of their bounds (names, model order): the data
    /// drive them beyond it, so the bound, not the data, set their value, and their standard
    /// errors and intervals (from the unconstrained Jacobian) do not hold there.
    pub at_bound: Vec<String>,
}

impl OeReport {
    /// The fitted value of a parameter by name.
    pub fn param(&self, name: &str) -> Option<f64> {
        self.param_names
            .iter()
            .position(|n| n == name)
            .map(|j| self.params[j])
    }
    /// The standard error of a parameter by name.
    pub fn std_error(&self, name: &str) -> Option<f64> {
        self.param_names
            .iter()
            .position(|n| n == name)
            .map(|j| self.std_errors[j])
    }
}

struct ExpData {
    t: Vec<f64>,
    table: InputTable,
    /// Measured outputs, `N x ny` row-major, NaN = missing.
    y: Vec<f64>,
    x0_base: Vec<f64>,
    /// States whose initial value is estimated, and the column of the first one.
    x0_free: Vec<usize>,
    x0_col: usize,
    dirs: Vec<Direction>,
    /// The outputs with at least one measurement (the others need not be simulated).
    measured: Vec<bool>,
}

/// The QR factorisation of an evaluation's sensitivity matrix `J = Q R`.
#[derive(Debug, Clone)]
struct Factors {
    /// `Q^T r`.
    qtr: DVector<f64>,
    /// Column norms of `J`.
    dcol: DVector<f64>,
    /// `R` (`n x n`, upper triangular).
    rn: DMatrix<f64>,
}

impl Evaluation {
    /// The factorisation (computed with the sensitivities).
    fn factors(&self) -> Result<&Factors> {
        self.factors.as_ref().ok_or(Error::DimensionMismatch {
            what: "sensitivities of a cost-only evaluation",
            expected: self.n,
            got: 0,
        })
    }
}

struct Evaluation {
    /// Weighted residuals `sqrt(w) (y - yhat)`.
    r: Vec<f64>,
    /// Unknowns `n` (columns of the sensitivity matrix; 0 for a cost-only evaluation).
    n: usize,
    cost: f64,
    /// The QR factorisation of the sensitivity matrix (with the sensitivities only).
    factors: Option<Factors>,
}

/// The output-error solver; one [`OeSolver::next_iter`] per Gauss-Newton iteration.
pub struct OeSolver<'a, M: OeModel + ?Sized> {
    model: &'a M,
    exps: Vec<ExpData>,
    params: OeParams,
    specs: Vec<ParamSpec>,
    /// Indices of the free parameters.
    free: Vec<usize>,
    /// Full parameter vector (fixed ones at their start values).
    theta: Vec<f64>,
    /// Unknowns: free parameters then initial states.
    vars: Vec<f64>,
    lower: Vec<f64>,
    upper: Vec<f64>,
    /// Channel noise standard deviations the weights use.
    sigma: Vec<f64>,
    eval: Evaluation,
    lambda: f64,
    iteration: usize,
    records: Vec<IterationRecord>,
    reweighted: bool,
    /// Whether the last trial step was rejected (the next trial is then cost-only).
    last_rejected: bool,
    done: Option<TerminationReason>,
    rhs_evals: u64,
    ny: usize,
    /// Channel of each residual (the measured samples, the same at every evaluation).
    chan: Vec<usize>,
    /// `[J | r]`, column-major, rebuilt and factorised in place at every evaluation with
    /// sensitivities (allocated once).
    aug: Vec<f64>,
    /// When set, a copy of the weighted `J` of the last evaluation with sensitivities, made
    /// before the factorisation overwrites it ([`hac_covariance`]).
    jacobian: Option<Vec<f64>>,
}

impl<'a, M: OeModel + ?Sized> OeSolver<'a, M> {
    /// Sets up the fit of `model` to `experiments` from parameters `start` (model order).
    ///
    /// Errors: a missing column (named), too few measurements, an input that is constant in
    /// every experiment while free parameters depend on it, a rank-deficient sensitivity
    /// matrix at the start, or a failed simulation.
    pub fn new(
        model: &'a M,
        experiments: &[Experiment],
        start: &[f64],
        params: OeParams,
    ) -> Result<Self> {
        if params.cancel.is_set() {
            return Err(Error::Cancelled);
        }
        let d = dims(model);
        let specs = model.params();
        if start.len() != d.np {
            return Err(Error::DimensionMismatch {
                what: "start parameters",
                expected: d.np,
                got: start.len(),
            });
        }
        for f in &params.fixed {
            if !specs.iter().any(|s| &s.name == f) {
                return Err(Error::UnknownParameter {
                    model: model.name(),
                    name: f.clone(),
                });
            }
        }
        let free: Vec<usize> = (0..d.np)
            .filter(|&j| !params.fixed.contains(&specs[j].name))
            .collect();
        let outputs = model.outputs();
        let name = model.name();
        let mut exps = Vec::with_capacity(experiments.len());
        let mut col = free.len();
        let theta: Vec<f64> = start
            .iter()
            .zip(&specs)
            .map(|(&v, s)| v.clamp(s.lower, s.upper))
            .collect();
        for exp in experiments {
            let table = InputTable::new(model, exp)?;
            let mut y = vec![f64::NAN; exp.len() * d.ny];
            for (c, o) in outputs.iter().enumerate() {
                if let Some(ch) = exp.channel(o) {
                    for k in 0..exp.len() {
                        y[k * d.ny + c] = ch[k];
                    }
                }
            }
            let measured: Vec<bool> = (0..d.ny)
                .map(|c| y.iter().skip(c).step_by(d.ny).any(|v| v.is_finite()))
                .collect();
            if !measured.iter().any(|&m| m) {
                return Err(Error::MissingColumn {
                    model: name.clone(),
                    column: outputs.join(" or "),
                });
            }
            let x0_base = sim::initial_state(model, exp, &theta);
            let states = model.states();
            // The measured states, and a rate the experiment does not log whose angle it
            // does (the heading's slope is the yaw rate: observable through the angle).
            let observed = |s: &String| outputs.contains(s) && exp.valid_count(s) > 0;
            let x0_free: Vec<usize> = if params.estimate_initial_state {
                (0..d.nx)
                    .filter(|&i| {
                        let s = &states[i];
                        observed(s)
                            || (exp.valid_count(s) == 0
                                && crate::rates::pose_of_rate(&states, s)
                                    .is_some_and(|p| observed(&p.to_string())))
                    })
                    .collect()
            } else {
                Vec::new()
            };
            let mut dirs: Vec<Direction> = free.iter().map(|&j| Direction::Param(j)).collect();
            dirs.extend(x0_free.iter().map(|&i| Direction::InitialState(i)));
            exps.push(ExpData {
                t: exp.t().to_vec(),
                table,
                y,
                x0_base,
                x0_col: col,
                x0_free: x0_free.clone(),
                dirs,
                measured,
            });
            col += x0_free.len();
        }
        check_constant_inputs(model, experiments, &exps, &theta, &free, &specs)?;
        let mut vars: Vec<f64> = free.iter().map(|&j| theta[j]).collect();
        let mut lower: Vec<f64> = free.iter().map(|&j| specs[j].lower).collect();
        let mut upper: Vec<f64> = free.iter().map(|&j| specs[j].upper).collect();
        for e in &exps {
            for &i in &e.x0_free {
                vars.push(e.x0_base[i]);
                lower.push(f64::NEG_INFINITY);
                upper.push(f64::INFINITY);
            }
        }
        let m: usize = exps
            .iter()
            .map(|e| e.y.iter().filter(|v| v.is_finite()).count())
            .sum();
        if m <= vars.len() {
            return Err(Error::TooFewSamples {
                samples: m,
                params: vars.len(),
            });
        }
        let sigma = initial_sigma(&params.weights, &outputs, &exps, d.ny);
        let chan = exps
            .iter()
            .flat_map(|e| e.y.iter().enumerate().filter(|(_, v)| v.is_finite()))
            .map(|(at, _)| at % d.ny)
            .collect();
        let mut s = Self {
            model,
            exps,
            lambda: params.lambda_init,
            params,
            specs,
            free,
            theta,
            vars,
            lower,
            upper,
            sigma,
            eval: Evaluation {
                r: Vec::new(),
                n: 0,
                cost: 0.0,
                factors: None,
            },
            iteration: 0,
            records: Vec::new(),
            reweighted: false,
            last_rejected: false,
            done: None,
            rhs_evals: 0,
            ny: d.ny,
            chan,
            aug: Vec::new(),
            jacobian: None,
        };
        s.eval = s.evaluate(&s.vars.clone())?;
        let names = s.unknown_names();
        let f = s.eval.factors()?;
        check_rank(&f.rn, &names)?;
        let g = gradient_norm(&f.rn, &f.qtr);
        s.records.push(IterationRecord {
            iteration: 0,
            cost: s.eval.cost,
            gradient_norm: g,
            step: 0.0,
            lambda: 0.0,
            reweighted: false,
        });
        Ok(s)
    }

    fn unknown_names(&self) -> Vec<String> {
        let mut names: Vec<String> = self
            .free
            .iter()
            .map(|&j| self.specs[j].name.clone())
            .collect();
        let states = self.model.states();
        for (k, e) in self.exps.iter().enumerate() {
            for &i in &e.x0_free {
                names.push(format!("{}0[exp{}]", states[i], k + 1));
            }
        }
        names
    }

    /// Simulates every experiment at the unknowns `vars` and stacks the weighted residuals
    /// and, with `jacobian`, the sensitivities (else `j` is empty: a cost-only trial, one
    /// model evaluation per step stage instead of one per direction).
    fn evaluate_with(&mut self, vars: &[f64], jacobian: bool) -> Result<Evaluation> {
        let nf = self.free.len();
        let mut theta = self.theta.clone();
        for (k, &j) in self.free.iter().enumerate() {
            theta[j] = vars[k];
        }
        let n = vars.len();
        let ny = self.ny;
        let sw: Vec<f64> = self.sigma.iter().map(|s| 1.0 / s).collect();
        let m = self.chan.len();
        let mut sims = Vec::with_capacity(self.exps.len());
        for e in &self.exps {
            let mut x0 = e.x0_base.clone();
            for (q, &i) in e.x0_free.iter().enumerate() {
                x0[i] = vars[e.x0_col + q];
            }
            let s = sim::simulate_measured(
                self.model,
                &e.t,
                &e.table,
                &theta,
                &x0,
                if jacobian { &e.dirs } else { &[] },
                &self.params.step_control,
                &e.measured,
            )?;
            self.rhs_evals += s.rhs_evals;
            sims.push(s);
        }
        // The weighted residuals, and with the sensitivities `[J | r]` column-major straight
        // into the factorisation's buffer: the parameters, then each experiment's free
        // initial states (zero in the other experiments' rows), then `r`.
        let mut r = Vec::with_capacity(m);
        if jacobian {
            self.aug.resize(m * (n + 1), 0.0);
        }
        let aug: &mut [f64] = &mut self.aug;
        for (ei, e) in self.exps.iter().enumerate() {
            let s = &sims[ei];
            let nd = s.nd;
            let first = r.len();
            let nx0 = e.x0_free.len();
            for (k, ym_k) in e.y.chunks_exact(ny).enumerate() {
                for (c, &ym) in ym_k.iter().enumerate() {
                    if !ym.is_finite() {
                        continue;
                    }
                    let at = k * ny + c;
                    let row = r.len();
                    r.push(sw[c] * (ym - s.y[at]));
                    if jacobian {
                        let dy = &s.dy[at * nd..(at + 1) * nd];
                        for q in 0..nf {
                            aug[q * m + row] = sw[c] * dy[q];
                        }
                        for q in 0..nx0 {
                            aug[(e.x0_col + q) * m + row] = sw[c] * dy[nf + q];
                        }
                    }
                }
            }
            if jacobian {
                // This experiment's rows of the other experiments' initial-state columns.
                for q in nf..n {
                    if q < e.x0_col || q >= e.x0_col + nx0 {
                        aug[q * m + first..q * m + r.len()].fill(0.0);
                    }
                }
            }
        }
        let cost: f64 = r.iter().map(|v| v * v).sum();
        if !cost.is_finite() {
            return Err(Error::NonFiniteCost {
                iteration: self.iteration,
            });
        }
        if jacobian && let Some(j) = self.jacobian.as_mut() {
            j.clear();
            j.extend_from_slice(&aug[..n * m]);
        }
        let factors = jacobian.then(|| {
            aug[n * m..].copy_from_slice(&r);
            qr_parts(aug, m, n)
        });
        Ok(Evaluation {
            r,
            n: if jacobian { n } else { 0 },
            cost,
            factors,
        })
    }

    /// [`Self::evaluate_with`] with the sensitivities.
    fn evaluate(&mut self, vars: &[f64]) -> Result<Evaluation> {
        self.evaluate_with(vars, true)
    }

    /// The cost decrease the linearised model predicts for the full Gauss-Newton step from
    /// the current point, `|Q^T r|^2` (the score test's statistic times the noise scale: at
    /// a point where the other unknowns are already optimal, what the free parameters that
    /// are not can gain to first order). Bounds and damping only lower the step's decrease.
    pub fn predicted_decrease(&self) -> Result<f64> {
        Ok(self.eval.factors()?.qtr.norm_squared())
    }

    /// [`Self::predicted_decrease`] for the best step within the parameters' bounds:
    /// `|Q^T r|^2 - min |Q^T r - R d|^2` over `lower <= vars + d <= upper` (a box-constrained
    /// least-squares problem in `R`, solved by [`crate::constrained::constrained_lsq`] when
    /// the full step leaves the box). A candidate whose unconstrained step has the wrong sign
    /// (quadratic damping that feeds energy in) predicts what its fit can reach, not what the
    /// fit's bounds forbid.
    pub fn predicted_decrease_within_bounds(&self) -> Result<f64> {
        let f = self.eval.factors()?;
        let full = f.qtr.norm_squared();
        let n = self.vars.len();
        let inside = |d: &DVector<f64>| {
            (0..n).all(|q| {
                let t = self.vars[q] + d[q];
                t >= self.lower[q] && t <= self.upper[q]
            })
        };
        if (0..n).all(|q| self.lower[q] == f64::NEG_INFINITY && self.upper[q] == f64::INFINITY)
            || inside(&damped_step(&f.rn, &f.qtr, &f.dcol, 0.0))
        {
            return Ok(full);
        }
        let h = faer::Mat::from_fn(n, n, |i, j| f.rn[(i, j)]);
        let c = crate::constrained::Constraints {
            lower: (0..n).map(|q| self.lower[q] - self.vars[q]).collect(),
            upper: (0..n).map(|q| self.upper[q] - self.vars[q]).collect(),
            inequalities: Vec::new(),
            equalities: Vec::new(),
        };
        let names: Vec<String> = (0..n).map(|q| format!("d{q}")).collect();
        // (Should the QP fail, the free step's prediction: screening stays as it was.)
        Ok(
            crate::constrained::constrained_lsq(&h, f.qtr.as_slice(), None, &c, &names)
                .map_or(full, |fit| (full - fit.cost).clamp(0.0, full)),
        )
    }

    /// One Gauss-Newton iteration. Returns `Some(reason)` when the fit has stopped (and on
    /// every later call).
    pub fn next_iter(&mut self) -> Result<Option<TerminationReason>> {
        if let Some(r) = self.done {
            return Ok(Some(r));
        }
        if self.params.cancel.is_set() {
            return Err(Error::Cancelled);
        }
        if self.iteration >= self.params.max_iterations {
            return Ok(self.stop(TerminationReason::MaxIterations));
        }
        let Factors { qtr, dcol, rn } = self.eval.factors()?.clone();
        let g_norm = gradient_norm(&rn, &qtr);
        if scaled_gradient(&self.eval, &rn, &qtr, &dcol) < self.params.gradient_tolerance {
            return Ok(self.stop(TerminationReason::GradientConverged));
        }
        // The linearised model's best decrease, `|r|^2 - min_d |r - J d|^2 = |Q^T r|^2`
        // (MINPACK's predicted reduction of the Gauss-Newton step; damping and bounds only
        // lower it): when even that is below the cost tolerance, no step can make a
        // decrease that counts, and the simulation of one is saved.
        if qtr.norm_squared() < self.params.cost_tolerance * self.eval.cost {
            return self.converged(TerminationReason::CostConverged);
        }
        let n = self.vars.len();
        loop {
            let delta = damped_step(&rn, &qtr, &dcol, self.lambda);
            let trial: Vec<f64> = (0..n)
                .map(|q| (self.vars[q] + delta[q]).clamp(self.lower[q], self.upper[q]))
                .collect();
            let step: f64 = trial
                .iter()
                .zip(&self.vars)
                .map(|(a, b)| (a - b) * (a - b))
                .sum::<f64>()
                .sqrt();
            let vnorm = self.vars.iter().map(|v| v * v).sum::<f64>().sqrt();
            // After an accepted step the next trial is likely accepted too: simulate it with
            // its sensitivities. After a rejection, trials are cost-only until one is
            // accepted, whose sensitivities are then computed.
            let optimistic = !self.last_rejected;
            let ev = match self.evaluate_with(&trial, optimistic) {
                Ok(ev) => Some(ev),
                // A trial that diverges is a rejected step, not the end of the fit.
                Err(Error::Core(_)) | Err(Error::NonFiniteCost { .. }) => None,
                Err(e) => return Err(e),
            };
            if let Some(ev) = ev
                && ev.cost <= self.eval.cost
            {
                let old = self.eval.cost;
                let ev = if optimistic {
                    ev
                } else {
                    self.evaluate(&trial)?
                };
                self.last_rejected = false;
                self.vars = trial;
                self.eval = ev;
                self.iteration += 1;
                self.lambda = (self.lambda * 0.1).max(1e-12);
                self.records.push(IterationRecord {
                    iteration: self.iteration,
                    cost: self.eval.cost,
                    gradient_norm: g_norm,
                    step,
                    lambda: self.lambda * 10.0,
                    reweighted: false,
                });
                let rel = (old - self.eval.cost) / old.max(f64::MIN_POSITIVE);
                if rel < self.params.cost_tolerance {
                    return self.converged(TerminationReason::CostConverged);
                }
                if step <= self.params.step_tolerance * (vnorm + self.params.step_tolerance) {
                    return self.converged(TerminationReason::StepConverged);
                }
                return Ok(None);
            }
            self.last_rejected = true;
            self.lambda *= 10.0;
            if self.lambda > 1e16 {
                self.lambda = self.params.lambda_init;
                return self.converged(TerminationReason::NoDescent);
            }
        }
    }

    fn stop(&mut self, r: TerminationReason) -> Option<TerminationReason> {
        self.done = Some(r);
        Some(r)
    }

    /// At a convergence: re-estimate the weights once (Auto), else stop.
    fn converged(&mut self, r: TerminationReason) -> Result<Option<TerminationReason>> {
        if self.params.weights == Weights::Auto && self.params.reweight && !self.reweighted {
            self.reweighted = true;
            let new_sigma = self.residual_sigma();
            let changed = new_sigma
                .iter()
                .zip(&self.sigma)
                .any(|(a, b)| (a / b).ln().abs() > 0.05);
            if changed {
                self.sigma = new_sigma;
                self.eval = self.evaluate(&self.vars.clone())?;
                self.lambda = self.params.lambda_init;
                if let Some(last) = self.records.last_mut() {
                    last.reweighted = true;
                }
                return Ok(None);
            }
        }
        Ok(self.stop(r))
    }

    /// Per-channel noise standard deviation from the current residuals (degrees of freedom
    /// shared out in proportion to each channel's residual count).
    fn residual_sigma(&self) -> Vec<f64> {
        let m = self.eval.r.len() as f64;
        let n = self.vars.len() as f64;
        let mut ss = vec![0.0; self.ny];
        let mut cnt = vec![0usize; self.ny];
        for (v, &c) in self.eval.r.iter().zip(&self.chan) {
            let raw = v * self.sigma[c];
            ss[c] += raw * raw;
            cnt[c] += 1;
        }
        (0..self.ny)
            .map(|c| {
                if cnt[c] == 0 {
                    return self.sigma[c];
                }
                let k = cnt[c] as f64;
                let dof = (k - n * k / m).max(1.0);
                (ss[c] / dof).sqrt().max(1e-300)
            })
            .collect()
    }

    /// The iteration table so far.
    pub fn iterations(&self) -> &[IterationRecord] {
        &self.records
    }

    /// The current full parameter vector.
    pub fn params(&self) -> Vec<f64> {
        let mut theta = self.theta.clone();
        for (k, &j) in self.free.iter().enumerate() {
            theta[j] = self.vars[k];
        }
        theta
    }

    /// The current cost.
    pub fn cost(&self) -> f64 {
        self.eval.cost
    }

    /// The report at the current point (normally after [`OeSolver::next_iter`] returned a
    /// reason).
    pub fn finish(self) -> Result<OeReport> {
        let names = self.unknown_names();
        let n = self.vars.len();
        let m = self.eval.r.len();
        let dof = (m - n) as f64;
        let s2 = self.eval.cost / dof;
        let cov_all = inverse_normal(&self.eval.factors()?.rn, &names)? * s2;
        let nf = self.free.len();
        let covariance = cov_all.view((0, 0), (nf, nf)).into_owned();
        let theta = self.params();
        let np = theta.len();
        let mut std_errors = vec![0.0; np];
        let mut free_mask = vec![false; np];
        let tq = student_t_975(dof);
        let mut ci95: Vec<(f64, f64)> = theta.iter().map(|&v| (v, v)).collect();
        for (k, &j) in self.free.iter().enumerate() {
            let se = covariance[(k, k)].max(0.0).sqrt();
            std_errors[j] = se;
            free_mask[j] = true;
            ci95[j] = (theta[j] - tq * se, theta[j] + tq * se);
        }
        let initial_states = self
            .exps
            .iter()
            .map(|e| {
                let mut x0 = e.x0_base.clone();
                for (q, &i) in e.x0_free.iter().enumerate() {
                    x0[i] = self.vars[e.x0_col + q];
                }
                x0
            })
            .collect();
        let noise_std = self.residual_sigma();
        let at_bound = self
            .free
            .iter()
            .enumerate()
            .filter(|&(k, &j)| at_a_bound(theta[j], self.lower[k], self.upper[k]))
            .map(|(_, &j)| self.specs[j].name.clone())
            .collect();
        Ok(OeReport {
            model: self.model.name(),
            param_names: self.specs.iter().map(|s| s.name.clone()).collect(),
            params: theta,
            free: free_mask,
            std_errors,
            ci95,
            covariance,
            initial_states,
            output_names: self.model.outputs(),
            noise_std,
            cost: self.eval.cost,
            noise_scale: s2,
            n_residuals: m,
            n_unknowns: n,
            iterations: self.records,
            termination: self.done.unwrap_or(TerminationReason::MaxIterations),
            rhs_evals: self.rhs_evals,
            at_bound,
        })
    }
}

/// The covariance of the free parameters of the fit `report` (of `model` to `experiments`
/// with `params`, the weights and fixed parameters of that fit) that holds for residuals
/// that are coloured and whose scale differs between channels: the sandwich
/// `(J^T J)^-1 Omega (J^T J)^-1 m / (m - n)` with `J` the weighted sensitivities at the fit
/// (initial states included) and `Omega` the Newey-West (Bartlett-kernel) long-run
/// covariance of the scores `s_k = sum_c J_kc^T r_kc`, summed over the channels of each
/// sample `k`, to `floor(sqrt(samples))` lags within each experiment. The Gauss-Newton
/// covariance `(J^T J)^-1 s^2` assumes white residuals of one scale; a model error that is
/// slow in one channel and not in another (a sway equation a dead time disturbs) makes it
/// too small for the parameters of that channel, and a single inflation factor cannot say
/// which. Newey and West (1987), Econometrica 55, 703-708.
///
/// Errors: those of [`OeSolver::new`] (the same as the fit's), or a rank-deficient `J`.
pub fn hac_covariance<M: OeModel + ?Sized>(
    model: &M,
    experiments: &[Experiment],
    report: &OeReport,
    params: OeParams,
) -> Result<DMatrix<f64>> {
    let mut s = OeSolver::new(model, experiments, &report.params, params)?;
    for (e, x0) in s.exps.iter().zip(&report.initial_states) {
        for (q, &i) in e.x0_free.iter().enumerate() {
            if let Some(&v) = x0.get(i) {
                s.vars[e.x0_col + q] = v;
            }
        }
    }
    s.jacobian = Some(Vec::new());
    let vars = s.vars.clone();
    let eval = s.evaluate(&vars)?;
    let j = s.jacobian.take().unwrap_or_default();
    let bread = inverse_normal(&eval.factors()?.rn, &s.unknown_names())?;
    let n = vars.len();
    let m = eval.r.len();
    // Scores per sample, in the row order of `evaluate_with`.
    let mut omega = DMatrix::<f64>::zeros(n, n);
    let mut row = 0;
    for e in &s.exps {
        let mut scores: Vec<DVector<f64>> = Vec::new();
        for ym_k in e.y.chunks_exact(s.ny) {
            let rows = ym_k.iter().filter(|v| v.is_finite()).count();
            if rows == 0 {
                continue;
            }
            let sk = DVector::from_fn(n, |q, _| {
                (row..row + rows).map(|i| j[q * m + i] * eval.r[i]).sum()
            });
            scores.push(sk);
            row += rows;
        }
        let lags = (scores.len() as f64).sqrt().floor() as usize;
        for (k, sk) in scores.iter().enumerate() {
            omega += sk * sk.transpose();
            for l in 1..=lags.min(k) {
                let w = 1.0 - l as f64 / (lags + 1) as f64;
                let cross = sk * scores[k - l].transpose();
                omega += (&cross + cross.transpose()) * w;
            }
        }
    }
    let cov = &bread * omega * &bread * (m as f64 / (m - n) as f64);
    let nf = s.free.len();
    Ok(cov.view((0, 0), (nf, nf)).into_owned())
}

/// True when `v` is at the finite bound `lower` or `upper` (the projection puts a parameter
/// driven past a bound exactly on it; 1e-9 of the bound's size, at least 1e-9, allows for a
/// step that stopped a rounding error short).
fn at_a_bound(v: f64, lower: f64, upper: f64) -> bool {
    let near = |b: f64| b.is_finite() && (v - b).abs() <= 1e-9 * b.abs().max(1.0);
    near(lower) || near(upper)
}

/// Fits `model` to `experiments` by output error from `start` (model parameter order).
pub fn fit<M: OeModel + ?Sized>(
    model: &M,
    experiments: &[Experiment],
    start: &[f64],
    params: OeParams,
) -> Result<OeReport> {
    let mut s = OeSolver::new(model, experiments, start, params)?;
    while s.next_iter()?.is_none() {}
    s.finish()
}

/// The start values of `model`'s parameters ([`ParamSpec::value`]).
pub fn default_start<M: OeModel + ?Sized>(model: &M) -> Vec<f64> {
    model.params().iter().map(|s| s.value).collect()
}

fn check_constant_inputs<M: OeModel + ?Sized>(
    model: &M,
    experiments: &[Experiment],
    exps: &[ExpData],
    theta: &[f64],
    free: &[usize],
    specs: &[ParamSpec],
) -> Result<()> {
    let inputs = model.inputs();
    for (i, name) in inputs.iter().enumerate() {
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for e in exps {
            for k in 0..e.table.starts.len() {
                let v = e.table.inputs(k)[i];
                lo = lo.min(v);
                hi = hi.max(v);
            }
        }
        if hi - lo > 1e-12 * hi.abs().max(lo.abs()).max(1e-300) {
            continue;
        }
        let u0: Vec<f64> = exps[0].table.inputs(0).to_vec();
        let x0 = sim::initial_state(model, &experiments[0], theta);
        let coupled = input_coupled_params(model, i, &x0, &u0, theta);
        let names: Vec<String> = coupled
            .into_iter()
            .filter(|j| free.contains(j))
            .map(|j| specs[j].name.clone())
            .collect();
        if !names.is_empty() {
            return Err(Error::ConstantInput {
                input: name.clone(),
                params: names,
            });
        }
    }
    Ok(())
}

/// Noise level of each channel from the data: the scatter of each sample about the straight
/// line through its two neighbours, `e_k = y_k - (a y_{k-1} + b y_{k+1})`, whose variance is
/// `sigma^2 (1 + a^2 + b^2)` for white noise on a locally linear signal.
pub fn data_noise_std(t: &[f64], y: &[f64]) -> Option<f64> {
    let pts: Vec<(f64, f64)> = t
        .iter()
        .zip(y)
        .filter(|(_, v)| v.is_finite())
        .map(|(&t, &v)| (t, v))
        .collect();
    if pts.len() < 3 {
        return None;
    }
    let mut acc = 0.0;
    let mut n = 0usize;
    for w in pts.windows(3) {
        let (t0, y0) = w[0];
        let (t1, y1) = w[1];
        let (t2, y2) = w[2];
        let b = (t1 - t0) / (t2 - t0);
        let a = 1.0 - b;
        let e = y1 - (a * y0 + b * y2);
        acc += e * e / (1.0 + a * a + b * b);
        n += 1;
    }
    Some((acc / n as f64).sqrt())
}

fn initial_sigma(w: &Weights, outputs: &[String], exps: &[ExpData], ny: usize) -> Vec<f64> {
    match w {
        Weights::Uniform => vec![1.0; ny],
        Weights::NoiseStd(list) => outputs
            .iter()
            .map(|o| {
                list.iter()
                    .find(|(n, _)| n == o)
                    .map(|(_, s)| *s)
                    .unwrap_or(1.0)
            })
            .collect(),
        Weights::Auto => (0..ny)
            .map(|c| {
                let (mut acc, mut n) = (0.0, 0usize);
                let mut scale: f64 = 0.0;
                for e in exps {
                    let y: Vec<f64> = (0..e.t.len()).map(|k| e.y[k * ny + c]).collect();
                    scale = y
                        .iter()
                        .filter(|v| v.is_finite())
                        .fold(scale, |s, v| s.max(v.abs()));
                    if let Some(s) = data_noise_std(&e.t, &y) {
                        let k = y.iter().filter(|v| v.is_finite()).count();
                        acc += s * s * k as f64;
                        n += k;
                    }
                }
                let s = if n > 0 { (acc / n as f64).sqrt() } else { 1.0 };
                // Noise-free data: fall back to a small fraction of the signal.
                s.max(1e-6 * scale.max(1e-12))
            })
            .collect(),
    }
}

/// `R` of `J = Q R`, `Q^T r` and the column norms of `J`, from one Householder QR of the
/// augmented `[J | r]` (`aug`, `m x (n + 1)` column-major, overwritten): its last column's
/// first `n` entries are `Q^T r` (no `Q` is formed).
fn qr_parts(aug: &mut [f64], m: usize, n: usize) -> Factors {
    let dcol = DVector::from_fn(n, |j, _| {
        let col = &aug[j * m..(j + 1) * m];
        crate::linalg::dot(col, col).sqrt()
    });
    let r = crate::linalg::householder_r(aug, m, n + 1);
    let rn = r.view((0, 0), (n, n)).into_owned();
    let qtr = DVector::from_fn(n, |i, _| r[(i, n)]);
    Factors { qtr, dcol, rn }
}

/// `(J^T J)^-1 = R^-1 R^-T` from `R` of `J = Q R`, after the rank check (`names`: the
/// unknowns, for the error).
fn inverse_normal(rn: &DMatrix<f64>, names: &[String]) -> Result<DMatrix<f64>> {
    check_rank(rn, names)?;
    let n = rn.ncols();
    let rinv = rn
        .clone()
        .solve_upper_triangular(&DMatrix::identity(n, n))
        .ok_or(Error::NotIdentifiable {
            params: names.to_vec(),
            condition: f64::INFINITY,
        })?;
    Ok(&rinv * rinv.transpose())
}

fn check_rank(rn: &DMatrix<f64>, names: &[String]) -> Result<()> {
    let n = rn.ncols();
    if n == 0 {
        return Ok(());
    }
    // Equilibrate columns before judging the rank.
    let mut a = rn.clone();
    for j in 0..n {
        let c = a.column(j).norm();
        if c > 0.0 {
            a.column_mut(j).scale_mut(1.0 / c);
        }
    }
    let svd = crate::linalg::svd(&a, false, true)?;
    let smax = svd.singular_values.max();
    let (kmin, smin) =
        svd.singular_values
            .iter()
            .copied()
            .enumerate()
            .fold(
                (0, f64::INFINITY),
                |acc, (k, s)| if s < acc.1 { (k, s) } else { acc },
            );
    if !(smin > 1e-10 * smax) {
        let v_t = svd.v_t.expect("requested");
        let row = v_t.row(kmin);
        let params = (0..n)
            .filter(|&j| row[j].abs() > 0.2)
            .map(|j| names[j].clone())
            .collect();
        return Err(Error::NotIdentifiable {
            params,
            condition: if smin > 0.0 {
                smax / smin
            } else {
                f64::INFINITY
            },
        });
    }
    Ok(())
}

/// Solves `min |R d - qtr|^2 + lambda |diag(dcol) d|^2` by QR of the stacked system.
fn damped_step(
    rn: &DMatrix<f64>,
    qtr: &DVector<f64>,
    dcol: &DVector<f64>,
    lambda: f64,
) -> DVector<f64> {
    let n = rn.ncols();
    let mut a = DMatrix::zeros(2 * n, n);
    a.view_mut((0, 0), (n, n)).copy_from(rn);
    let sl = lambda.sqrt();
    for j in 0..n {
        a[(n + j, j)] = sl * dcol[j].max(1e-300);
    }
    let mut b = DVector::zeros(2 * n);
    b.rows_mut(0, n).copy_from(qtr);
    let qr = a.qr();
    let qtb = qr.q().transpose() * b;
    qr.r()
        .solve_upper_triangular(&qtb)
        .unwrap_or_else(|| DVector::zeros(n))
}

/// `J^T r = R^T Q^T r` (`J = Q R`), from the factorisation instead of another pass over `J`.
fn jt_r(rn: &DMatrix<f64>, qtr: &DVector<f64>) -> DVector<f64> {
    rn.tr_mul(qtr)
}

/// `|grad cost| = 2 |J^T r|`.
fn gradient_norm(rn: &DMatrix<f64>, qtr: &DVector<f64>) -> f64 {
    2.0 * jt_r(rn, qtr).norm()
}

/// `max_j |J_j . r| / (|J_j| |r|)` (`dcol` the column norms of `J`).
fn scaled_gradient(
    ev: &Evaluation,
    rn: &DMatrix<f64>,
    qtr: &DVector<f64>,
    dcol: &DVector<f64>,
) -> f64 {
    let r_norm = crate::linalg::dot(&ev.r, &ev.r).sqrt();
    if r_norm == 0.0 {
        return 0.0;
    }
    let g = jt_r(rn, qtr);
    (0..ev.n)
        .map(|j| {
            if dcol[j] > 0.0 {
                g[j].abs() / (dcol[j] * r_norm)
            } else {
                0.0
            }
        })
        .fold(0.0, f64::max)
}

/// The 97.5% quantile of Student's t with `dof` degrees of freedom (Cornish-Fisher expansion
/// about the normal quantile; error below 1e-3 for `dof >= 5`).
pub fn student_t_975(dof: f64) -> f64 {
    let z: f64 = 1.959_963_984_540_054;
    if !(dof.is_finite()) || dof > 1e7 {
        return z;
    }
    let v = dof.max(1.0);
    let z3 = z.powi(3);
    let z5 = z.powi(5);
    let z7 = z.powi(7);
    z + (z3 + z) / (4.0 * v)
        + (5.0 * z5 + 16.0 * z3 + 3.0 * z) / (96.0 * v * v)
        + (3.0 * z7 + 19.0 * z5 + 17.0 * z3 - 15.0 * z) / (384.0 * v * v * v)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `x' = -a x + b u`, output `x`; `b` bounded to `[b_lo, b_hi]`.
    struct FirstOrder {
        b_lo: f64,
        b_hi: f64,
    }

    impl<T: auv_core::Real> crate::model::Equations<T> for FirstOrder {
        fn rhs(&self, _t: f64, x: &[T], u: &[T], p: &[T], dx: &mut [T]) {
            dx[0] = -(p[0] * x[0]) + p[1] * u[0];
        }
        fn output(&self, x: &[T], _u: &[T], _p: &[T], y: &mut [T]) {
            y[0] = x[0];
        }
    }

    impl OeModel for FirstOrder {
        fn name(&self) -> String {
            "first_order".into()
        }
        fn states(&self) -> Vec<String> {
            vec!["x".into()]
        }
        fn inputs(&self) -> Vec<String> {
            vec!["u".into()]
        }
        fn outputs(&self) -> Vec<String> {
            vec!["x".into()]
        }
        fn params(&self) -> Vec<ParamSpec> {
            vec![
                ParamSpec::free("a", 1.0),
                ParamSpec::bounded("b", 1.0, self.b_lo, self.b_hi),
            ]
        }
    }

    /// The bounded one-step prediction: data from `a = 1, b = 2` (noise-free, input steps),
    /// the solver at `a = 1, b = 1`. With `b` free (or its bound beyond the step) it is the
    /// free step's `|Q^T r|^2`. With `b <= 1` (its start) the box's best step keeps `b` at
    /// its bound, so the prediction is that of the model with `b` held at 1 and `a` free:
    /// equal to the one-parameter solver's own `|Q^T r|^2` (to 1e-6 relative, the QP's
    /// tolerance), and below the free step's.
    #[test]
    fn the_one_step_prediction_stays_within_the_bounds() {
        let t: Vec<f64> = (0..200).map(|k| 0.1 * k as f64).collect();
        let u: Vec<f64> = t
            .iter()
            .map(|&t| if (t / 3.0) as i64 % 2 == 0 { 1.0 } else { -0.5 })
            .collect();
        // Exact response of x' = -x + 2 u to the held steps (x(0) = 0).
        let mut x = vec![0.0; t.len()];
        for k in 1..t.len() {
            let dt = t[k] - t[k - 1];
            let target = 2.0 * u[k - 1];
            x[k] = target + (x[k - 1] - target) * (-dt).exp();
        }
        let e = Experiment::new("steps", t)
            .unwrap()
            .with("u", u)
            .unwrap()
            .with("x", x)
            .unwrap();
        let data = [e];
        let prediction = |b_lo: f64, b_hi: f64, fixed: Vec<String>| {
            let m = FirstOrder { b_lo, b_hi };
            let params = OeParams {
                fixed,
                ..OeParams::default()
            };
            let s = OeSolver::new(&m, &data, &[1.0, 1.0], params).unwrap();
            (
                s.predicted_decrease().unwrap(),
                s.predicted_decrease_within_bounds().unwrap(),
            )
        };
        let (free, free_b) = prediction(f64::NEG_INFINITY, f64::INFINITY, Vec::new());
        assert!(free > 0.0);
        assert_eq!(free, free_b, "no bound: the free step");
        let (wide, wide_b) = prediction(0.0, 10.0, Vec::new());
        assert_eq!(
            (wide, wide_b),
            (free, free),
            "a bound beyond the step does not bind"
        );
        let (_, bound) = prediction(0.0, 1.0, Vec::new());
        let (held, _) = prediction(0.0, 1.0, vec!["b".into()]);
        assert!(bound < 0.9 * free, "{bound} vs {free}");
        assert!((bound - held).abs() <= 1e-6 * held, "{bound} vs {held}");
    }

    #[test]
    fn student_t_quantiles() {
        // Tables: t_{0.975}(10) = 2.228, (30) = 2.042, (1000) = 1.962.
        assert!((student_t_975(10.0) - 2.228).abs() < 2e-3);
        assert!((student_t_975(30.0) - 2.042).abs() < 1e-3);
        assert!((student_t_975(1000.0) - 1.962).abs() < 1e-3);
    }

    #[test]
    fn data_noise_estimate_of_white_noise_on_a_line() {
        // y = 0.5 t + noise of std 0.1 (deterministic pseudo-random): the estimate is within
        // 10% (2000 samples: relative sampling error of a variance ~ sqrt(2/N) = 3%).
        let mut s: u64 = 7;
        let mut gauss = || {
            let mut acc = 0.0;
            for _ in 0..12 {
                s = s
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                acc += (s >> 11) as f64 / (1u64 << 53) as f64;
            }
            acc - 6.0
        };
        let t: Vec<f64> = (0..2000)
            .map(|k| k as f64 * 0.1 + 0.03 * ((k * 7 % 5) as f64))
            .collect();
        let y: Vec<f64> = t.iter().map(|t| 0.5 * t + 0.1 * gauss()).collect();
        let s = data_noise_std(&t, &y).unwrap();
        assert!((s / 0.1 - 1.0).abs() < 0.1, "{s}");
    }
}
