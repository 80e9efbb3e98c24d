//! One explicit Runge-Kutta engine for every tableau: fixed steps for RK4, error-controlled
//! steps with dense output for Dormand-Prince.

use super::tableau::{DOPRI5, RK4, Tableau};
use super::{Integrator, Stats, StepControl};
use crate::error::Error;
use crate::system::{OdeState, System};
use core::marker::PhantomData;

/// A Runge-Kutta method: its tableau as a compile-time constant, so the engine's loops over
/// stages unroll and zero coefficients vanish.
pub trait Method<const S: usize>: 'static {
    /// The Butcher tableau.
    const TABLEAU: Tableau<S>;
}

/// The classical fourth-order method ([`RK4`]).
#[derive(Debug, Clone, Copy)]
pub struct Classic4;

impl Method<4> for Classic4 {
    const TABLEAU: Tableau<4> = RK4;
}

/// Dormand-Prince 5(4) ([`DOPRI5`]).
#[derive(Debug, Clone, Copy)]
pub struct DormandPrince;

impl Method<7> for DormandPrince {
    const TABLEAU: Tableau<7> = DOPRI5;
}

/// True for a four-stage tableau whose nonzero stage coefficients are exactly the `a[i][i-1]` and whose
/// first stage is not reused (the classical RK4): the engine then takes a path written out
/// for it.
const fn is_chain4<const S: usize>(t: &Tableau<S>) -> bool {
    if S != 4 || t.fsal {
        return false;
    }
    let mut i = 0;
    while i < S {
        let mut j = 0;
        while j < S {
            // Off the subdiagonal zero, on it nonzero (a zero there would make the general
            // engine copy `x` where this path would add `0 k`, which differs for -0 and NaN).
            if (j + 1 == i) == (t.a[i][j] == 0.0) {
                return false;
            }
            j += 1;
        }
        i += 1;
    }
    true
}

/// An explicit Runge-Kutta integrator with `S` stages of method `M` over state type `X`.
///
/// Holds its stage buffers, so stepping never allocates.
#[derive(Debug, Clone)]
pub struct ExplicitRk<X: OdeState, const S: usize, M: Method<S>> {
    k: [X; S],
    tmp: X,
    err: X,
    /// State at the start of the last accepted step (for dense output).
    x_prev: X,
    t_prev: f64,
    h_prev: f64,
    /// Step size: fixed step for fixed-step methods, next proposal for adaptive ones.
    h: f64,
    control: StepControl,
    /// Error-controlled stepping (the tableau has an estimate and fixed steps were not forced).
    adaptive: bool,
    /// A valid `f(t, x)` for the next step exists (FSAL methods).
    fsal_valid: bool,
    /// ... and it still sits in the last stage (kept there so dense output keeps `k[0]`).
    fsal_in_last: bool,
    stats: Stats,
    method: PhantomData<M>,
}

/// Classical RK4 with a fixed step.
pub type Rk4<X> = ExplicitRk<X, 4, Classic4>;
/// Dormand-Prince RK45 with error control and dense output.
pub type Dopri5<X> = ExplicitRk<X, 7, DormandPrince>;

impl<X: OdeState> Rk4<X> {
    /// Classical RK4 with fixed step `h_secs`; `like` gives the state shape.
    pub fn rk4(h_secs: f64, like: &X) -> Self {
        Self::with_control(h_secs, StepControl::default(), like)
    }
}

impl<X: OdeState> Dopri5<X> {
    /// Dormand-Prince 5(4) with the given error control; `like` gives the state shape.
    pub fn dopri5(control: StepControl, like: &X) -> Self {
        let h0 = control.h_init_secs.unwrap_or(0.0);
        Self::with_control(h0, control, like)
    }
}

impl<X: OdeState, const S: usize, M: Method<S>> ExplicitRk<X, S, M> {
    /// An integrator of method `M`. For fixed-step methods `h_secs` is the step; for adaptive
    /// methods it is the first step (0 chooses one automatically).
    pub fn with_control(h_secs: f64, control: StepControl, like: &X) -> Self {
        let mut z = like.clone();
        z.as_mut_slice().iter_mut().for_each(|v| *v = 0.0);
        Self {
            k: core::array::from_fn(|_| z.clone()),
            tmp: z.clone(),
            err: z.clone(),
            x_prev: z,
            t_prev: 0.0,
            h_prev: 0.0,
            h: h_secs,
            control,
            adaptive: M::TABLEAU.adaptive,
            fsal_valid: false,
            fsal_in_last: false,
            stats: Stats::default(),
            method: PhantomData,
        }
    }

    /// Any tableau with a fixed step `h_secs` and no error control (used to measure the
    /// convergence order of adaptive methods, and for fixed-step runs of them).
    pub fn fixed(h_secs: f64, like: &X) -> Self {
        let mut me = Self::with_control(h_secs, StepControl::default(), like);
        me.adaptive = false;
        me
    }

    /// The tableau driving this integrator.
    pub fn tableau(&self) -> Tableau<S> {
        M::TABLEAU
    }

    /// Computes all stages for a step of size `h` from `(t, x)`; stage 0 reused when FSAL.
    #[inline(always)]
    fn stages<Sys: System<State = X>>(&mut self, sys: &Sys, t: f64, x: &X, u: &Sys::Input, h: f64) {
        let tab = &M::TABLEAU;
        let n = x.as_slice().len();
        for i in 0..S {
            if i == 0 {
                if tab.fsal && self.fsal_valid {
                    if self.fsal_in_last {
                        let (first, rest) = self.k.split_at_mut(1);
                        first[0].clone_from(&rest[S - 2]);
                        self.fsal_in_last = false;
                    }
                } else {
                    sys.rhs(t, x, u, &mut self.k[0]);
                    self.stats.rhs_evals += 1;
                }
                continue;
            }
            {
                // x + h sum_j a_ij k_j, the first nonzero term fused with the copy of x (the
                // same operations in the same order as copying first). Which terms are
                // nonzero is a property of the constant tableau, so no flag is carried
                // through the loops over the state.
                let xs = x.as_slice();
                let ts = self.tmp.as_mut_slice();
                match (0..i).find(|&j| tab.a[i][j] != 0.0) {
                    None => ts[..n].copy_from_slice(&xs[..n]),
                    Some(j0) => {
                        let ks = self.k[j0].as_slice();
                        let ha = h * tab.a[i][j0];
                        for m in 0..n {
                            ts[m] = xs[m] + ha * ks[m];
                        }
                        for j in j0 + 1..i {
                            let a = tab.a[i][j];
                            if a != 0.0 {
                                let ks = self.k[j].as_slice();
                                let ha = h * a;
                                for m in 0..n {
                                    ts[m] += ha * ks[m];
                                }
                            }
                        }
                    }
                }
            }
            sys.rhs(t + tab.c[i] * h, &self.tmp, u, &mut self.k[i]);
            self.stats.rhs_evals += 1;
        }
    }

    /// Writes `x + h Σ w_j k_j` into `out`.
    #[inline(always)]
    fn combine(k: &[X; S], w: &[f64; S], h: f64, x: &X, out: &mut X) {
        let xs = x.as_slice();
        let os = out.as_mut_slice();
        let n = xs.len();
        os[..n].copy_from_slice(&xs[..n]);
        for j in 0..S {
            if w[j] != 0.0 {
                let ks = k[j].as_slice();
                let hw = h * w[j];
                for m in 0..n {
                    os[m] += hw * ks[m];
                }
            }
        }
    }

    /// The stages of a four-stage chain tableau (classical RK4): each stage state is
    /// `x + h a[i][i-1] k[i-1]`. The same operations in the same order as [`Self::stages`]
    /// (bit for bit the same stages), written out stage by stage so that no tableau entry is
    /// tested at run time and the stage loop need not be unrolled by the compiler.
    #[inline(always)]
    fn chain4_stages<Sys: System<State = X>>(
        &mut self,
        sys: &Sys,
        t: f64,
        x: &X,
        u: &Sys::Input,
        h: f64,
    ) {
        let tab = &M::TABLEAU;
        sys.rhs(t, x, u, &mut self.k[0]);
        self.chain_stage(sys, t, x, u, h, tab, 1);
        self.chain_stage(sys, t, x, u, h, tab, 2);
        self.chain_stage(sys, t, x, u, h, tab, 3);
        self.stats.rhs_evals += 4;
    }

    /// Stage `i` of a chain tableau: `tmp = x + (h a[i][i-1]) k[i-1]`, `k[i] = f(t + c_i h, tmp)`.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn chain_stage<Sys: System<State = X>>(
        &mut self,
        sys: &Sys,
        t: f64,
        x: &X,
        u: &Sys::Input,
        h: f64,
        tab: &Tableau<S>,
        i: usize,
    ) {
        let ha = h * tab.a[i][i - 1];
        {
            let xs = x.as_slice();
            let n = xs.len();
            let ts = &mut self.tmp.as_mut_slice()[..n];
            let ks = &self.k[i - 1].as_slice()[..n];
            for m in 0..n {
                ts[m] = xs[m] + ha * ks[m];
            }
        }
        sys.rhs(t + tab.c[i] * h, &self.tmp, u, &mut self.k[i]);
    }

    // Always inlined, as `step`: a caller compiled for more instructions (the sweep's AVX2
    // lanes) then gets the whole step, the model's right-hand side included, in its code.
    #[inline(always)]
    fn fixed_step<Sys: System<State = X>>(
        &mut self,
        sys: &Sys,
        t: &mut f64,
        x: &mut X,
        u: &Sys::Input,
        h: f64,
    ) -> Result<(), Error> {
        if const { is_chain4(&M::TABLEAU) } {
            self.chain4_stages(sys, *t, x, u, h);
        } else {
            self.stages(sys, *t, x, u, h);
        }
        // In place, in the order `combine` sums (bit for bit the same result): a fixed-step
        // method has no dense output, so the previous state need not be kept.
        // One pass over the state: each component gets its stage terms in stage order and
        // is checked for finiteness on the way: `v - v` is +0 (no bit set) for a finite `v`
        // and NaN otherwise, so the OR of their bits is zero exactly when every component is
        // finite (a subtraction and an OR per component, both vectorise).
        let finite = {
            let xs = x.as_mut_slice();
            let n = xs.len();
            let b = &M::TABLEAU.b;
            let hw: [f64; S] = core::array::from_fn(|j| h * b[j]);
            let ks: [&[f64]; S] = core::array::from_fn(|j| &self.k[j].as_slice()[..n]);
            let mut nonfinite_bits = 0u64;
            for m in 0..n {
                let mut v = xs[m];
                for j in 0..S {
                    if b[j] != 0.0 {
                        v += hw[j] * ks[j][m];
                    }
                }
                xs[m] = v;
                // Deliberately `v - v`: the finiteness test, not a zero.
                #[allow(clippy::eq_op)]
                let zero_if_finite = v - v;
                nonfinite_bits |= zero_if_finite.to_bits();
            }
            nonfinite_bits == 0
        };
        if !finite {
            return Err(Error::NonFiniteState { t_secs: *t + h });
        }
        self.t_prev = *t;
        self.h_prev = h;
        *t += h;
        self.stats.steps_accepted += 1;
        if sys.project(x) {
            self.fsal_valid = false;
        }
        Ok(())
    }

    /// Hairer's starting step heuristic (Solving ODEs I, II.4).
    fn initial_step<Sys: System<State = X>>(
        &mut self,
        sys: &Sys,
        t: f64,
        x: &X,
        u: &Sys::Input,
        span: f64,
    ) -> f64 {
        let c = self.control;
        sys.rhs(t, x, u, &mut self.k[0]);
        self.stats.rhs_evals += 1;
        let (mut d0, mut d1) = (0.0, 0.0);
        let n = x.as_slice().len();
        let ne = c.error_dims.map_or(n, |d| d.clamp(1, n));
        for (xi, fi) in x.as_slice()[..ne].iter().zip(self.k[0].as_slice()) {
            let sc = c.atol + c.rtol * xi.abs();
            d0 += (xi / sc) * (xi / sc);
            d1 += (fi / sc) * (fi / sc);
        }
        d0 = libm::sqrt(d0 / ne as f64);
        d1 = libm::sqrt(d1 / ne as f64);
        let mut h0 = if d0 < 1e-5 || d1 < 1e-5 {
            1e-6
        } else {
            0.01 * d0 / d1
        };
        h0 = h0.min(span).min(c.h_max_secs);
        {
            let xs = x.as_slice();
            let ts = self.tmp.as_mut_slice();
            let ks = self.k[0].as_slice();
            for m in 0..n {
                ts[m] = xs[m] + h0 * ks[m];
            }
        }
        sys.rhs(t + h0, &self.tmp, u, &mut self.k[1]);
        self.stats.rhs_evals += 1;
        let mut d2 = 0.0;
        for m in 0..ne {
            let sc = c.atol + c.rtol * x.as_slice()[m].abs();
            let df = (self.k[1].as_slice()[m] - self.k[0].as_slice()[m]) / sc;
            d2 += df * df;
        }
        d2 = libm::sqrt(d2 / ne as f64) / h0;
        let h1 = if d1.max(d2) <= 1e-15 {
            (h0 * 1e-3).max(1e-6)
        } else {
            libm::pow(0.01 / d1.max(d2), 1.0 / (M::TABLEAU.order as f64))
        };
        self.fsal_valid = true; // k[0] = f(t, x) is valid for the first step
        self.fsal_in_last = false;
        (100.0 * h0)
            .min(h1)
            .min(span)
            .min(c.h_max_secs)
            .max(c.h_min_secs)
    }

    fn adaptive_step<Sys: System<State = X>>(
        &mut self,
        sys: &Sys,
        t: &mut f64,
        x: &mut X,
        u: &Sys::Input,
        t_stop: f64,
    ) -> Result<(), Error> {
        let span = t_stop - *t;
        if self.h <= 0.0 {
            self.h = self.initial_step(sys, *t, x, u, span);
        }
        let c = self.control;
        let q = 1.0 / (M::TABLEAU.order.min(5) as f64);
        let mut rejected = false;
        loop {
            let mut h = self.h.min(c.h_max_secs);
            // Land exactly on t_stop; avoid leaving a sliver step.
            let last = h >= span * (1.0 - 1e-12) || span - h < 1e-3 * h;
            if last {
                h = span;
            }
            if self.stats.steps_accepted + self.stats.steps_rejected >= c.max_steps {
                return Err(Error::TooManySteps {
                    t_secs: *t,
                    max_steps: c.max_steps,
                });
            }
            self.stages(sys, *t, x, u, h);
            Self::combine(&self.k, &M::TABLEAU.b, h, x, &mut self.err); // err holds x_new for now
            // Error estimate h Σ e_j k_j, scaled.
            let mut acc = 0.0;
            let n = x.as_slice().len();
            let n = c.error_dims.map_or(n, |d| d.clamp(1, n));
            {
                let xs = x.as_slice();
                let xn = self.err.as_slice();
                for m in 0..n {
                    let mut e = 0.0;
                    for j in 0..S {
                        if M::TABLEAU.e[j] != 0.0 {
                            e += M::TABLEAU.e[j] * self.k[j].as_slice()[m];
                        }
                    }
                    e *= h;
                    let sc = c.atol + c.rtol * xs[m].abs().max(xn[m].abs());
                    acc += (e / sc) * (e / sc);
                }
            }
            let err = libm::sqrt(acc / n as f64);
            if err <= 1.0 {
                // Accept.
                self.x_prev.clone_from(x);
                x.clone_from(&self.err);
                self.t_prev = *t;
                self.h_prev = h;
                *t = if last { t_stop } else { *t + h };
                self.stats.steps_accepted += 1;
                if M::TABLEAU.fsal {
                    // The last stage was evaluated at (t + h, x_new): the next first stage.
                    self.fsal_valid = true;
                    self.fsal_in_last = true;
                }
                if sys.project(x) {
                    self.fsal_valid = false;
                }
                let mut fac = if err == 0.0 {
                    c.fac_max
                } else {
                    c.safety * libm::pow(err, -q)
                };
                fac = fac.clamp(c.fac_min, c.fac_max);
                if rejected {
                    fac = fac.min(1.0);
                }
                // Keep the proposal from before a shortened last step.
                if !last || h >= self.h {
                    self.h = h * fac;
                }
                return Ok(());
            }
            // Reject (a non-finite error also lands here and shrinks the step).
            self.stats.steps_rejected += 1;
            rejected = true;
            let fac = if err.is_finite() {
                (c.safety * libm::pow(err, -q)).clamp(c.fac_min, 1.0)
            } else {
                c.fac_min
            };
            self.h = h * fac;
            if M::TABLEAU.fsal {
                // k[0] = f(t, x) is still valid after a rejection.
                self.fsal_valid = true;
                self.fsal_in_last = false;
            }
            if self.h < c.h_min_secs || self.h < 1e-14 * t.abs().max(1.0) {
                return Err(Error::StepSizeTooSmall {
                    t_secs: *t,
                    h_secs: self.h,
                });
            }
        }
    }
}

impl<X: OdeState, const S: usize, M: Method<S>> Integrator<X> for ExplicitRk<X, S, M> {
    #[inline(always)]
    fn step<Sys: System<State = X>>(
        &mut self,
        sys: &Sys,
        t: &mut f64,
        x: &mut X,
        u: &Sys::Input,
        t_stop: f64,
    ) -> Result<(), Error> {
        // (`adaptive` can only be set for a tableau with an error estimate: for the others the
        // adaptive path is compiled out.)
        if M::TABLEAU.adaptive && self.adaptive {
            self.adaptive_step(sys, t, x, u, t_stop)
        } else {
            let span = t_stop - *t;
            // Snap to t_stop when within a relative 1e-9 of a step, so step sequences that
            // should land on output samples do not leave slivers from rounding.
            let h = if self.h >= span * (1.0 - 1e-9) {
                span
            } else {
                self.h
            };
            self.fixed_step(sys, t, x, u, h)?;
            if h == span {
                *t = t_stop;
            }
            Ok(())
        }
    }

    fn has_dense_output(&self) -> bool {
        self.adaptive && M::TABLEAU.dense.is_some()
    }

    fn interpolate(&self, t: f64, x_now: &X, out: &mut X) {
        // Continuous extension in Hairer's contd5 form; without one, cubic Hermite is not
        // available (no f at the step end), so the last state is returned.
        let Some(d) = M::TABLEAU.dense else {
            out.clone_from(x_now);
            return;
        };
        let h = self.h_prev;
        let theta = if h > 0.0 { (t - self.t_prev) / h } else { 1.0 };
        let t1 = 1.0 - theta;
        let x0 = self.x_prev.as_slice();
        let x1 = x_now.as_slice();
        let o = out.as_mut_slice();
        for m in 0..x0.len() {
            let ydiff = x1[m] - x0[m];
            let k1 = self.k[0].as_slice()[m];
            let k7 = self.k[S - 1].as_slice()[m];
            let bspl = h * k1 - ydiff;
            let r4 = ydiff - h * k7 - bspl;
            let mut r5 = 0.0;
            for j in 0..S {
                if d[j] != 0.0 {
                    r5 += d[j] * self.k[j].as_slice()[m];
                }
            }
            r5 *= h;
            o[m] = x0[m] + theta * (ydiff + t1 * (bspl + theta * (r4 + t1 * r5)));
        }
    }

    fn invalidate(&mut self) {
        self.fsal_valid = false;
        self.fsal_in_last = false;
    }

    fn stats(&self) -> Stats {
        self.stats
    }
}

#[cfg(test)]
#[path = "tests.rs"]
mod tests;
