//! Reference data with known answers, shared by tests and benchmarks: a seeded random number
//! generator, jittered sample times, rudder and fin manoeuvres, and simulation of auv-core
//! models (through auv-core's own [`System`] implementations and integrators, independent of
//! [`crate::sim`]) into noisy [`Experiment`]s.

use crate::data::Experiment;
use crate::error::Result;
use crate::model::{Equations, OeModel, ParamSpec};
use auv_core::integrate::{self, Dopri5, InputSource, StepControl};
use auv_core::models::Steering;
use auv_core::system::System;
use auv_core::{Dual, DualN};
use nalgebra::SVector;

/// SplitMix64: a small, fast, seedable generator (Steele, Lea and Flood 2014).
#[derive(Debug, Clone)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    /// A generator from `seed`.
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }
    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in `[0, 1)`.
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Uniform in `[lo, hi)`.
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }
    /// Standard normal (Box-Muller).
    pub fn gaussian(&mut self) -> f64 {
        let u1 = self.uniform().max(1e-300);
        let u2 = self.uniform();
        (-2.0 * u1.ln()).sqrt() * (2.0 * core::f64::consts::PI * u2).cos()
    }
}

/// The steering model the tests identify: a stable lumped model of a 2 m AUV at about
/// 1.5 m/s (modes at -0.62 and -1.88 1/s; 0.2 rad of rudder gives about 10 deg/s of yaw rate).
///
/// Seed 001's own numbers (eq. 29-30) are not used as truth: they give a steady yaw-rate gain
/// of about -35 (rad/s)/rad, 200 deg/s for 5 deg of rudder, so the seed's data cannot have
/// been in SI units.
pub fn reference_steering() -> Steering {
    Steering {
        u0: Some(1.5),
        a11: -1.0,
        a12: -1.2,
        a21: -0.3,
        a22: -1.5,
        b1: 0.3,
        b2: -0.9,
    }
}

/// `n` sample times from 0 with nominal step `dt_secs` and uniform jitter of `jitter` times
/// the step (0.3: each step in `[0.7, 1.3] dt`).
pub fn jittered_times(n: usize, dt_secs: f64, jitter: f64, rng: &mut SplitMix64) -> Vec<f64> {
    let mut t = Vec::with_capacity(n);
    let mut now = 0.0;
    for _ in 0..n {
        t.push(now);
        now += dt_secs * (1.0 + jitter * (2.0 * rng.uniform() - 1.0));
    }
    t
}

/// A piecewise-constant command on the sample times `t`: a new level, uniform in
/// `[-amplitude, amplitude]`, every `hold_min..hold_max` seconds (rad for a rudder).
pub fn random_steps(
    t: &[f64],
    amplitude: f64,
    hold_min_secs: f64,
    hold_max_secs: f64,
    rng: &mut SplitMix64,
) -> Vec<f64> {
    let mut out = Vec::with_capacity(t.len());
    let mut level = rng.range(-amplitude, amplitude);
    let mut next = t.first().copied().unwrap_or(0.0) + rng.range(hold_min_secs, hold_max_secs);
    for &tk in t {
        if tk >= next {
            level = rng.range(-amplitude, amplitude);
            next = tk + rng.range(hold_min_secs, hold_max_secs);
        }
        out.push(level);
    }
    out
}

struct HeldInputs<'a, const NU: usize> {
    t: &'a [f64],
    u: &'a [Vec<f64>],
}

impl<S, const NU: usize> InputSource<S> for HeldInputs<'_, NU>
where
    S: System<Input = SVector<f64, NU>>,
{
    fn input(&mut self, t: f64, _x: &S::State) -> SVector<f64, NU> {
        let k = self.t.partition_point(|&s| s <= t).saturating_sub(1);
        SVector::from_fn(|i, _| self.u[i][k])
    }
    fn next_breakpoint(&self, t: f64) -> f64 {
        let k = self.t.partition_point(|&s| s <= t);
        self.t.get(k).copied().unwrap_or(f64::INFINITY)
    }
}

/// Simulates an auv-core system with inputs held between the samples `t` (one column per
/// input) from `x0`, with tight tolerances, and returns the state at each sample (rows).
pub fn simulate_core<S, const NX: usize, const NU: usize>(
    sys: &S,
    t: &[f64],
    inputs: &[Vec<f64>],
    x0: SVector<f64, NX>,
) -> Result<Vec<SVector<f64, NX>>>
where
    S: System<State = SVector<f64, NX>, Input = SVector<f64, NU>>,
{
    let control = StepControl {
        rtol: 1e-10,
        atol: 1e-12,
        ..Default::default()
    };
    let mut integ = Dopri5::dopri5(control, &x0);
    let mut x = x0;
    let mut src = HeldInputs::<NU> { t, u: inputs };
    let mut out = vec![SVector::<f64, NX>::zeros(); t.len()];
    integrate::simulate(
        sys,
        &mut integ,
        t[0],
        &mut x,
        &mut src,
        t,
        |k, _t, x, _u| {
            out[k] = *x;
        },
    )?;
    Ok(out)
}

/// Builds an experiment from simulated states: channel `names[i]` is state `i` plus white
/// Gaussian noise of standard deviation `noise[i]`; inputs are added noise-free.
pub fn noisy_experiment<const NX: usize>(
    name: &str,
    t: &[f64],
    states: &[SVector<f64, NX>],
    names: &[&str],
    noise: &[f64],
    inputs: &[(&str, Vec<f64>)],
    rng: &mut SplitMix64,
) -> Result<Experiment> {
    let mut e = Experiment::new(name, t.to_vec())?;
    for (i, n) in names.iter().enumerate() {
        if n.is_empty() {
            continue;
        }
        let v = states
            .iter()
            .map(|x| x[i] + noise[i] * rng.gaussian())
            .collect();
        e.insert(*n, v)?;
    }
    for (n, u) in inputs {
        e.insert(*n, u.clone())?;
    }
    Ok(e)
}

/// A steering experiment of `n` samples at nominal `dt_secs` (jitter 0.3), random rudder
/// steps of up to 0.25 rad held 3-10 s, noise `sigma = [v, r, psi]` (m/s, rad/s, rad; a zero
/// leaves the channel noise-free; `psi` is omitted when its sigma is negative).
pub fn steering_experiment(
    truth: &Steering,
    n: usize,
    dt_secs: f64,
    sigma: [f64; 3],
    seed: u64,
) -> Result<Experiment> {
    let mut rng = SplitMix64::new(seed);
    let t = jittered_times(n, dt_secs, 0.3, &mut rng);
    let delta = random_steps(&t, 0.25, 3.0, 10.0, &mut rng);
    let x0 = SVector::from([0.05 * rng.gaussian(), 0.02 * rng.gaussian(), 0.0]);
    let states = simulate_core(truth, &t, std::slice::from_ref(&delta), x0)?;
    let names = ["v", "r", if sigma[2] < 0.0 { "" } else { "psi" }];
    noisy_experiment(
        &format!("seed{seed}"),
        &t,
        &states,
        &names,
        &[sigma[0], sigma[1], sigma[2].max(0.0)],
        &[("delta_r", delta)],
        &mut rng,
    )
}

/// A model whose multi-direction evaluations ([`DualN`]) are done one direction at a time,
/// each a [`Dual`] evaluation of the inner model: the per-direction sensitivities that
/// [`crate::sim`] computed before it evaluated [`crate::model::DualL`] (the same rules, one
/// evaluation per direction), as the reference of tests and the baseline of benchmarks. A
/// lane without any derivative seed is not evaluated (its derivative is zero).
#[derive(Debug, Clone)]
pub struct PerDirection<M>(pub M);

/// Most entries of one slice argument [`PerDirection`] copies onto the stack.
const PER_DIRECTION_MAX: usize = 64;

impl<M: Equations<f64>> Equations<f64> for PerDirection<M> {
    fn rhs(&self, t: f64, x: &[f64], u: &[f64], p: &[f64], dx: &mut [f64]) {
        self.0.rhs(t, x, u, p, dx)
    }
    fn output(&self, x: &[f64], u: &[f64], p: &[f64], y: &mut [f64]) {
        self.0.output(x, u, p, y)
    }
}

impl<M: Equations<Dual>> Equations<Dual> for PerDirection<M> {
    fn rhs(&self, t: f64, x: &[Dual], u: &[Dual], p: &[Dual], dx: &mut [Dual]) {
        self.0.rhs(t, x, u, p, dx)
    }
    fn output(&self, x: &[Dual], u: &[Dual], p: &[Dual], y: &mut [Dual]) {
        self.0.output(x, u, p, y)
    }
}

impl<M: Equations<Dual>> PerDirection<M> {
    /// `out = g(x, u, p)` lane by lane, `g` one [`Dual`] evaluation.
    fn lanes<const W: usize>(
        x: &[DualN<W>],
        u: &[DualN<W>],
        p: &[DualN<W>],
        out: &mut [DualN<W>],
        g: impl Fn(&[Dual], &[Dual], &[Dual], &mut [Dual]),
    ) {
        assert!(
            [x.len(), u.len(), p.len(), out.len()]
                .iter()
                .all(|&n| n <= PER_DIRECTION_MAX),
            "PerDirection: more than {PER_DIRECTION_MAX} entries"
        );
        let mut xd = [Dual::default(); PER_DIRECTION_MAX];
        let mut ud = [Dual::default(); PER_DIRECTION_MAX];
        let mut pd = [Dual::default(); PER_DIRECTION_MAX];
        let mut od = [Dual::default(); PER_DIRECTION_MAX];
        let seeded = |l: usize| [x, u, p].iter().any(|s| s.iter().any(|v| v.eps[l] != 0.0));
        let mut valued = false;
        for l in 0..W {
            if !seeded(l) && (valued || l + 1 < W) {
                continue;
            }
            let lane = |src: &[DualN<W>], dst: &mut [Dual]| {
                for (d, s) in dst.iter_mut().zip(src) {
                    *d = Dual::new(s.re, s.eps[l]);
                }
            };
            lane(x, &mut xd);
            lane(u, &mut ud);
            lane(p, &mut pd);
            let n = out.len();
            g(&xd[..x.len()], &ud[..u.len()], &pd[..p.len()], &mut od[..n]);
            for (o, d) in out.iter_mut().zip(&od[..n]) {
                if !valued {
                    *o = DualN::cst(d.re);
                }
                o.eps[l] = d.eps;
            }
            valued = true;
        }
    }
}

impl<const W: usize, M: Equations<Dual>> Equations<DualN<W>> for PerDirection<M> {
    fn rhs(&self, t: f64, x: &[DualN<W>], u: &[DualN<W>], p: &[DualN<W>], dx: &mut [DualN<W>]) {
        Self::lanes(x, u, p, dx, |x, u, p, dx| self.0.rhs(t, x, u, p, dx));
    }
    fn output(&self, x: &[DualN<W>], u: &[DualN<W>], p: &[DualN<W>], y: &mut [DualN<W>]) {
        Self::lanes(x, u, p, y, |x, u, p, y| self.0.output(x, u, p, y));
    }
}

impl<M: OeModel> OeModel for PerDirection<M> {
    fn name(&self) -> String {
        self.0.name()
    }
    fn states(&self) -> Vec<String> {
        self.0.states()
    }
    fn inputs(&self) -> Vec<String> {
        self.0.inputs()
    }
    fn outputs(&self) -> Vec<String> {
        self.0.outputs()
    }
    fn params(&self) -> Vec<ParamSpec> {
        self.0.params()
    }
    fn initial_state(&self, first: &dyn Fn(&str) -> Option<f64>, p: &[f64], x0: &mut [f64]) {
        self.0.initial_state(first, p, x0)
    }
    fn angle_outputs(&self) -> Vec<String> {
        self.0.angle_outputs()
    }
    fn is_affine(&self) -> bool {
        self.0.is_affine()
    }
    fn max_step(&self, p: &[f64]) -> f64 {
        self.0.max_step(p)
    }
}
