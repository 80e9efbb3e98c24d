//! Integrators behind one trait: fixed-step RK4 and adaptive Dormand-Prince RK45 with dense
//! output, both driven by one Runge-Kutta engine ([`explicit_rk`]) and a tableau that is data
//! ([`tableau`]). [`simulate`] drives either over piecewise-constant inputs and produces
//! outputs exactly at given, possibly non-uniform, sample times.

pub mod ensemble;
pub mod explicit_rk;
pub mod tableau;

pub use explicit_rk::{Classic4, Dopri5, DormandPrince, ExplicitRk, Method, Rk4};

use crate::error::Error;
use crate::system::{OdeState, System};

/// Error control of adaptive methods. The scaled error of a step is
/// `sqrt(mean_i (e_i / (atol + rtol max(|x_i|, |x_new_i|)))^2)`; a step is accepted when it is
/// at most one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepControl {
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance (state units).
    pub atol: f64,
    /// Smallest step before giving up, s.
    pub h_min_secs: f64,
    /// Largest step, s.
    pub h_max_secs: f64,
    /// First step, s (`None`: Hairer's heuristic).
    pub h_init_secs: Option<f64>,
    /// Most steps (accepted + rejected) in one call of `step`'s owner.
    pub max_steps: u64,
    /// Safety factor on the optimal step.
    pub safety: f64,
    /// Smallest step change factor.
    pub fac_min: f64,
    /// Largest step change factor.
    pub fac_max: f64,
    /// Only the first this many components enter the error norm (`None`: all). A state
    /// augmented with its sensitivities controls the error of the state alone, as CVODES
    /// does by default: the step sequence, and so the state, is then the same with and
    /// without the sensitivities.
    pub error_dims: Option<usize>,
}

impl Default for StepControl {
    fn default() -> Self {
        Self {
            rtol: 1e-6,
            atol: 1e-9,
            h_min_secs: 1e-12,
            h_max_secs: f64::INFINITY,
            h_init_secs: None,
            max_steps: 50_000_000,
            safety: 0.9,
            fac_min: 0.2,
            fac_max: 10.0,
            error_dims: None,
        }
    }
}

/// Work counters, to snapshot and compare.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Stats {
    /// Right-hand side evaluations.
    pub rhs_evals: u64,
    /// Accepted steps.
    pub steps_accepted: u64,
    /// Rejected steps.
    pub steps_rejected: u64,
}

/// A one-step integrator. Implementors provide `step` and (for dense methods) `interpolate`;
/// `solve_to`, `solve_dense` and [`simulate`] are built on them.
pub trait Integrator<X: OdeState> {
    /// Advances `(t, x)` by one accepted step, never past `t_stop` (landing on it exactly when
    /// the step reaches it). The input `u` is held constant over the step.
    fn step<S: System<State = X>>(
        &mut self,
        sys: &S,
        t: &mut f64,
        x: &mut X,
        u: &S::Input,
        t_stop: f64,
    ) -> Result<(), Error>;

    /// True when [`Integrator::interpolate`] gives a continuous extension of the last step.
    fn has_dense_output(&self) -> bool;

    /// The solution at `t` inside the last accepted step (`x_now` is the state at its end).
    fn interpolate(&self, t: f64, x_now: &X, out: &mut X);

    /// Forget cached stages (call when the input or the state changes between steps).
    fn invalidate(&mut self);

    /// Work done so far.
    fn stats(&self) -> Stats;

    /// Integrates with constant input `u` from `t` to `t_end`.
    fn solve_to<S: System<State = X>>(
        &mut self,
        sys: &S,
        t: &mut f64,
        x: &mut X,
        u: &S::Input,
        t_end: f64,
    ) -> Result<(), Error>
    where
        Self: Sized,
    {
        self.invalidate();
        while *t < t_end {
            self.step(sys, t, x, u, t_end)?;
        }
        Ok(())
    }

    /// Integrates with constant input `u` from `(t0, x0)` and calls `out(i, t_i, x(t_i))` at
    /// each sample time (non-decreasing, `>= t0`).
    fn solve_dense<S: System<State = X>, F: FnMut(usize, f64, &X)>(
        &mut self,
        sys: &S,
        t0: f64,
        x0: &X,
        u: &S::Input,
        sample_times: &[f64],
        mut out: F,
    ) -> Result<X, Error>
    where
        Self: Sized,
    {
        let mut src = ConstantInput(u.clone());
        let mut x = x0.clone();
        simulate(
            sys,
            self,
            t0,
            &mut x,
            &mut src,
            sample_times,
            |i, t, x, _| out(i, t, x),
        )?;
        Ok(x)
    }
}

/// Where the inputs of a simulation come from: schedules, logged commands, or controllers.
pub trait InputSource<S: System> {
    /// The input for the segment that starts at `t_secs` in state `x` (closed-loop sources may
    /// use the state). It is held until [`InputSource::next_breakpoint`].
    fn input(&mut self, t_secs: f64, x: &S::State) -> S::Input;
    /// The first time strictly after `t_secs` at which the input may change
    /// (`f64::INFINITY` when it never does).
    fn next_breakpoint(&self, t_secs: f64) -> f64;
}

/// An input that never changes.
#[derive(Debug, Clone)]
pub struct ConstantInput<U>(pub U);

impl<S: System> InputSource<S> for ConstantInput<S::Input> {
    fn input(&mut self, _t: f64, _x: &S::State) -> S::Input {
        self.0.clone()
    }
    fn next_breakpoint(&self, _t: f64) -> f64 {
        f64::INFINITY
    }
}

/// Simulates from `(t0, x)` to the last sample time with inputs from `src`, calling
/// `out(i, t_i, x(t_i), u(t_i))` at every sample time. On return `x` is the state at the last
/// sample.
///
/// Steps end at every input breakpoint, so a step change of the input is never smeared across
/// the stages of one step. Fixed-step methods also end steps at sample times; dense methods
/// interpolate inside steps, so the sample times cost no extra steps. A sample exactly at a
/// breakpoint reports the input that starts there.
pub fn simulate<S, I, Src, F>(
    sys: &S,
    integ: &mut I,
    t0: f64,
    x: &mut S::State,
    src: &mut Src,
    sample_times: &[f64],
    out: F,
) -> Result<(), Error>
where
    S: System,
    I: Integrator<S::State>,
    Src: InputSource<S>,
    F: FnMut(usize, f64, &S::State, &S::Input),
{
    simulate_inline(sys, integ, t0, x, src, sample_times, out)
}

/// [`simulate`], always inlined: a caller compiled for more instructions (the sweep's AVX2
/// lanes) gets the whole simulation in its code.
#[inline(always)]
pub fn simulate_inline<S, I, Src, F>(
    sys: &S,
    integ: &mut I,
    t0: f64,
    x: &mut S::State,
    src: &mut Src,
    sample_times: &[f64],
    mut out: F,
) -> Result<(), Error>
where
    S: System,
    I: Integrator<S::State>,
    Src: InputSource<S>,
    F: FnMut(usize, f64, &S::State, &S::Input),
{
    for (i, w) in sample_times.windows(2).enumerate() {
        // NaN is rejected too.
        if w[1].is_nan() || w[1] < w[0] {
            return Err(Error::SampleTimesNotIncreasing { index: i + 1 });
        }
    }
    let Some(&t_end) = sample_times.last() else {
        return Ok(());
    };
    if sample_times[0].is_nan() || sample_times[0] < t0 {
        return Err(Error::SampleTimesNotIncreasing { index: 0 });
    }
    let dense = integ.has_dense_output();
    let mut t = t0;
    let mut k = 0usize;
    let mut interp = x.clone();
    loop {
        let u = src.input(t, x);
        integ.invalidate();
        while k < sample_times.len() && sample_times[k] <= t {
            out(k, sample_times[k], x, &u);
            k += 1;
        }
        if k == sample_times.len() {
            return Ok(());
        }
        let bp = src.next_breakpoint(t);
        let seg_end = if bp > t { bp.min(t_end) } else { t_end };
        while t < seg_end {
            if dense {
                integ.step(sys, &mut t, x, &u, seg_end)?;
                while k < sample_times.len() && sample_times[k] < seg_end && sample_times[k] <= t {
                    if sample_times[k] == t {
                        out(k, t, x, &u);
                    } else {
                        integ.interpolate(sample_times[k], x, &mut interp);
                        out(k, sample_times[k], &interp, &u);
                    }
                    k += 1;
                }
            } else {
                let target = sample_times[k].min(seg_end);
                integ.step(sys, &mut t, x, &u, target)?;
                if t == target && target < seg_end {
                    while k < sample_times.len() && sample_times[k] <= t {
                        out(k, sample_times[k], x, &u);
                        k += 1;
                    }
                }
            }
        }
        t = seg_end;
        if seg_end >= t_end {
            // Samples at the end, with the input of the last segment.
            while k < sample_times.len() {
                out(k, sample_times[k], x, &u);
                k += 1;
            }
            return Ok(());
        }
    }
}
