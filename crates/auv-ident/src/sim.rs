//! Free-run simulation of a model over an experiment's logged inputs, with exact forward
//! sensitivities.
//!
//! The inputs are held between samples (zero-order hold, as a logged command is). An affine
//! model ([`OeModel::is_affine`]) is solved exactly ([`crate::affine`]); any other is
//! integrated: the integrator ([`auv_core::integrate::Dopri5`], driven by
//! [`auv_core::integrate::simulate`]) ends its steps where an input changes and reports the state exactly at the (non-uniform)
//! sample times by dense output.
//!
//! Sensitivities: for each direction `d` (a parameter `p_j` or an initial state `x0_i`) the
//! state is augmented by `S_d = dx/dd`, with `S_d' = (df/dx) S_d + df/dp_j` (zero for an
//! initial state) and `S_d(t0) = e_i` for an initial state. The right-hand side of `S_d` is
//! the directional derivative of `f` in the direction `(S_d, e_j)`, which one evaluation of
//! the model on dual numbers gives exactly; one evaluation on [`crate::model::DualL`] carries
//! [`crate::model::LANES`] directions at once (the value part and the transcendentals are
//! then computed once for all of them), one on [`crate::model::DualNarrow`] the
//! [`crate::model::NARROW_LANES`] of a simulation with no more directions than that (the
//! lanes are independent, so either width gives the same bits). Output sensitivities are
//! `dy/dd = (dh/dx) S_d + dh/dp_j`, by the same device.

use crate::data::Experiment;
use crate::error::{Error, Result};
use crate::model::{Equations, LANES, NARROW_LANES, OeModel, dims};
use auv_core::DualN;
use auv_core::integrate::{self, Dopri5, InputSource, Integrator, StepControl};
use auv_core::system::System;
use nalgebra::DVector;
use std::cell::RefCell;

/// A direction of differentiation of the simulated outputs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    /// The parameter of that index.
    Param(usize),
    /// The initial value of the state of that index.
    InitialState(usize),
}

/// An experiment's inputs as zero-order-hold segments (a new segment where any input
/// changes).
#[derive(Debug, Clone, PartialEq)]
pub struct InputTable {
    /// Start time of each segment, s (the first is the first sample time).
    pub starts: Vec<f64>,
    /// Input values of each segment, row-major (`segments x nu`).
    pub values: Vec<f64>,
    /// Number of inputs.
    pub nu: usize,
}

impl InputTable {
    /// The model's inputs from the experiment (missing samples held). Error naming a missing
    /// input column.
    pub fn new<M: OeModel + ?Sized>(model: &M, exp: &Experiment) -> Result<Self> {
        let names = model.inputs();
        let cols = names
            .iter()
            .map(|n| exp.held_input(&model.name(), n))
            .collect::<Result<Vec<_>>>()?;
        Ok(Self::from_columns(exp.t(), &cols))
    }

    /// Segments from input columns sampled at `t`.
    pub fn from_columns(t: &[f64], cols: &[Vec<f64>]) -> Self {
        let nu = cols.len();
        let mut starts = Vec::new();
        let mut values = Vec::new();
        for k in 0..t.len() {
            let changed = k == 0 || cols.iter().any(|c| c[k] != c[k - 1]);
            if changed {
                starts.push(t[k]);
                values.extend(cols.iter().map(|c| c[k]));
            }
        }
        if starts.is_empty() {
            starts.push(0.0);
            values.extend(std::iter::repeat_n(0.0, nu));
        }
        Self { starts, values, nu }
    }

    /// Index of the segment holding at `t`.
    pub fn segment(&self, t: f64) -> usize {
        self.starts.partition_point(|&s| s <= t).saturating_sub(1)
    }

    /// The inputs of segment `k`.
    pub fn inputs(&self, k: usize) -> &[f64] {
        &self.values[k * self.nu..(k + 1) * self.nu]
    }
}

/// The result of a simulation at the sample times.
#[derive(Debug, Clone, PartialEq)]
pub struct Simulation {
    /// Sample times, s.
    pub t: Vec<f64>,
    /// Number of states.
    pub nx: usize,
    /// Number of outputs.
    pub ny: usize,
    /// Number of sensitivity directions.
    pub nd: usize,
    /// States, row-major `samples x nx`.
    pub x: Vec<f64>,
    /// Outputs, row-major `samples x ny`.
    pub y: Vec<f64>,
    /// Output sensitivities, `[k][c][d]` row-major (`samples x ny x nd`).
    pub dy: Vec<f64>,
    /// Right-hand side evaluations of the augmented system (each one is `max(1, nd)` model
    /// evaluations); for an affine model, the products with the augmented system matrix
    /// ([`crate::affine`]).
    pub rhs_evals: u64,
}

impl Simulation {
    /// Output channel `c` over time.
    pub fn output(&self, c: usize) -> Vec<f64> {
        self.y.iter().skip(c).step_by(self.ny).copied().collect()
    }
    /// State `i` over time.
    pub fn state(&self, i: usize) -> Vec<f64> {
        self.x.iter().skip(i).step_by(self.nx).copied().collect()
    }
    /// `d y_c(t_k) / d direction_d`.
    pub fn sensitivity(&self, k: usize, c: usize, d: usize) -> f64 {
        self.dy[(k * self.ny + c) * self.nd + d]
    }
}

struct Scratch<const W: usize> {
    xd: Vec<DualN<W>>,
    ud: Vec<DualN<W>>,
    pd: Vec<DualN<W>>,
    fd: Vec<DualN<W>>,
}

impl<const W: usize> Scratch<W> {
    fn new(d: &crate::model::Dims, p: &[f64], ny: usize) -> Self {
        Self {
            xd: vec![DualN::default(); d.nx],
            ud: vec![DualN::default(); d.nu],
            pd: p.iter().map(|&v| DualN::cst(v)).collect(),
            fd: vec![DualN::default(); d.nx.max(ny)],
        }
    }

    /// Seeds the dual state, parameters and inputs for the directions `chunk` (lane `l` is
    /// direction `first + l`) at the augmented state `z` (`nd` directions): lane `l` of state
    /// `i` is `S_{first+l}[i]`, of parameter `j` one when that direction is `Param(j)`; the
    /// unused lanes of a short last chunk stay zero.
    fn seed(&mut self, z: &[f64], nd: usize, u: &[f64], first: usize, chunk: &[Direction]) {
        let nx = self.xd.len();
        let n = chunk.len();
        for (i, xd) in self.xd.iter_mut().enumerate() {
            // The directions of state `i` are contiguous in `z` (see `SensSystem`).
            let s = &z[nx + i * nd + first..nx + i * nd + first + n];
            let mut eps = [0.0; W];
            eps[..n].copy_from_slice(s);
            *xd = DualN::new(z[i], eps);
        }
        for (a, &b) in self.ud.iter_mut().zip(u) {
            *a = DualN::cst(b);
        }
        for (l, dir) in chunk.iter().enumerate() {
            if let Direction::Param(j) = *dir {
                self.pd[j].eps[l] = 1.0;
            }
        }
    }

    /// Clears the parameter lanes [`Scratch::seed`] set.
    fn unseed(&mut self, chunk: &[Direction]) {
        for dir in chunk {
            if let Direction::Param(j) = *dir {
                self.pd[j].eps = [0.0; W];
            }
        }
    }
}

/// The model augmented with its sensitivity equations, as an auv-core [`System`]. The
/// augmented state is `[x, S]` with `S` row-major by state: `z[nx + i nd + d] = S_d[i]`, so
/// the directions of one state, the lanes of its dual number, are contiguous.
struct SensSystem<'a, M: ?Sized, const W: usize> {
    model: &'a M,
    p: &'a [f64],
    nx: usize,
    dirs: &'a [Direction],
    table: &'a InputTable,
    scratch: RefCell<Scratch<W>>,
}

impl<M: OeModel + Equations<DualN<W>> + ?Sized, const W: usize> System for SensSystem<'_, M, W> {
    type State = DVector<f64>;
    type Input = usize;

    fn rhs(&self, t: f64, z: &DVector<f64>, seg: &usize, dz: &mut DVector<f64>) {
        let nx = self.nx;
        let u = self.table.inputs(*seg);
        let z = z.as_slice();
        let dz = dz.as_mut_slice();
        if self.dirs.is_empty() {
            <M as crate::model::Equations<f64>>::rhs(self.model, t, &z[..nx], u, self.p, dz);
            return;
        }
        let mut sc = self.scratch.borrow_mut();
        // One model evaluation per chunk of W directions.
        let nd = self.dirs.len();
        for (c, chunk) in self.dirs.chunks(W).enumerate() {
            let first = c * W;
            sc.seed(z, nd, u, first, chunk);
            let Scratch { xd, ud, pd, fd } = &mut *sc;
            <M as Equations<DualN<W>>>::rhs(self.model, t, xd, ud, pd, &mut fd[..nx]);
            if c == 0 {
                for i in 0..nx {
                    dz[i] = fd[i].re;
                }
            }
            let n = chunk.len();
            for i in 0..nx {
                dz[nx + i * nd + first..nx + i * nd + first + n].copy_from_slice(&fd[i].eps[..n]);
            }
            sc.unseed(chunk);
        }
    }
}

struct TableSource<'a>(&'a InputTable);

impl<S: System<Input = usize>> InputSource<S> for TableSource<'_> {
    fn input(&mut self, t: f64, _x: &S::State) -> usize {
        self.0.segment(t)
    }
    fn next_breakpoint(&self, t: f64) -> f64 {
        let k = self.0.starts.partition_point(|&s| s <= t);
        self.0.starts.get(k).copied().unwrap_or(f64::INFINITY)
    }
}

/// Default step control of identification simulations (relative 1e-6, absolute 1e-8: the
/// integration error stays orders of magnitude below measurement noise).
pub fn default_step_control() -> StepControl {
    StepControl {
        rtol: 1e-6,
        atol: 1e-8,
        ..Default::default()
    }
}

/// Simulates `model` with parameters `p` from state `x0` at the experiment's first sample
/// over its logged inputs, reporting states, outputs and the output sensitivities in the
/// directions `dirs` at every sample time.
pub fn simulate<M: OeModel + ?Sized>(
    model: &M,
    exp: &Experiment,
    p: &[f64],
    x0: &[f64],
    dirs: &[Direction],
    control: &StepControl,
) -> Result<Simulation> {
    let table = InputTable::new(model, exp)?;
    simulate_with_inputs(model, exp.t(), &table, p, x0, dirs, control)
}

/// [`simulate`] with the inputs given as a table (e.g. built once and reused).
pub fn simulate_with_inputs<M: OeModel + ?Sized>(
    model: &M,
    t: &[f64],
    table: &InputTable,
    p: &[f64],
    x0: &[f64],
    dirs: &[Direction],
    control: &StepControl,
) -> Result<Simulation> {
    let all = vec![true; dims(model).ny];
    simulate_measured(model, t, table, p, x0, dirs, control, &all)
}

/// [`simulate_with_inputs`] when only the outputs with `measured[c]` are wanted (output
/// error's residuals: a channel an experiment did not log has none). The others may be left
/// out: the exact simulator of affine models gives them as NaN with zero sensitivities, and
/// leaves out of its propagation the states no wanted output depends on (NaN in `x`); the
/// integrator computes everything.
#[allow(clippy::too_many_arguments)]
pub fn simulate_measured<M: OeModel + ?Sized>(
    model: &M,
    t: &[f64],
    table: &InputTable,
    p: &[f64],
    x0: &[f64],
    dirs: &[Direction],
    control: &StepControl,
    measured: &[bool],
) -> Result<Simulation> {
    let d = dims(model);
    check_len("measured outputs", d.ny, measured.len())?;
    check_len("parameters", d.np, p.len())?;
    check_len("initial state", d.nx, x0.len())?;
    check_len("inputs", d.nu, table.nu)?;
    let nd = dirs.len();
    for dir in dirs {
        let ok = match *dir {
            Direction::Param(j) => j < d.np,
            Direction::InitialState(i) => i < d.nx,
        };
        if !ok {
            return Err(Error::DimensionMismatch {
                what: "sensitivity direction index",
                expected: d.np.max(d.nx),
                got: match *dir {
                    Direction::Param(j) | Direction::InitialState(j) => j,
                },
            });
        }
    }
    let n = t.len();
    let mut sim = Simulation {
        t: t.to_vec(),
        nx: d.nx,
        ny: d.ny,
        nd,
        x: vec![0.0; n * d.nx],
        y: vec![0.0; n * d.ny],
        dy: vec![0.0; n * d.ny * nd],
        rhs_evals: 0,
    };
    if n == 0 {
        return Ok(sim);
    }
    let max_steps = control.max_steps;
    if model.is_affine()
        && crate::affine::simulate(
            model, &d, t, table, p, x0, dirs, measured, max_steps, &mut sim,
        )?
    {
        return Ok(sim);
    }
    if nd <= NARROW_LANES {
        integrate_lanes::<M, NARROW_LANES>(model, &d, t, table, p, x0, dirs, control, &mut sim)?;
    } else {
        integrate_lanes::<M, LANES>(model, &d, t, table, p, x0, dirs, control, &mut sim)?;
    }
    Ok(sim)
}

/// The integration of [`simulate_measured`] with `W` directions per model evaluation.
#[allow(clippy::too_many_arguments)]
fn integrate_lanes<M: OeModel + Equations<DualN<W>> + ?Sized, const W: usize>(
    model: &M,
    d: &crate::model::Dims,
    t: &[f64],
    table: &InputTable,
    p: &[f64],
    x0: &[f64],
    dirs: &[Direction],
    control: &StepControl,
    sim: &mut Simulation,
) -> Result<()> {
    let nd = dirs.len();
    let sys = SensSystem {
        model,
        p,
        nx: d.nx,
        dirs,
        table,
        scratch: RefCell::new(Scratch::<W>::new(d, p, 0)),
    };
    let mut z = DVector::<f64>::zeros(d.nx * (1 + nd));
    z.as_mut_slice()[..d.nx].copy_from_slice(x0);
    for (k, dir) in dirs.iter().enumerate() {
        if let Direction::InitialState(i) = *dir {
            z[d.nx + i * nd + k] = 1.0;
        }
    }
    // The error of the state alone controls the steps: the same steps, and so the same
    // state, whether or not sensitivities ride along (a cost-only trial of output error
    // then agrees with the full simulation at the accepted point).
    let control = StepControl {
        error_dims: Some(d.nx),
        h_max_secs: control.h_max_secs.min(model.max_step(p)),
        ..*control
    };
    let mut integ = Dopri5::<DVector<f64>>::dopri5(control, &z);
    let mut src = TableSource(table);
    // Output evaluation buffers.
    let mut out = Scratch::<W>::new(d, p, d.ny);
    let mut yf = vec![0.0; d.ny];
    let (nx, ny) = (d.nx, d.ny);
    integrate::simulate(
        &sys,
        &mut integ,
        t[0],
        &mut z,
        &mut src,
        t,
        |k, _t, z, seg| {
            let z = z.as_slice();
            let u = table.inputs(*seg);
            sim.x[k * nx..(k + 1) * nx].copy_from_slice(&z[..nx]);
            <M as crate::model::Equations<f64>>::output(model, &z[..nx], u, p, &mut yf);
            sim.y[k * ny..(k + 1) * ny].copy_from_slice(&yf);
            for (c, chunk) in dirs.chunks(W).enumerate() {
                let first = c * W;
                out.seed(z, nd, u, first, chunk);
                let Scratch { xd, ud, pd, fd } = &mut out;
                <M as Equations<DualN<W>>>::output(model, xd, ud, pd, &mut fd[..ny]);
                for (ch, yd) in fd[..ny].iter().enumerate() {
                    let row = &mut sim.dy[(k * ny + ch) * nd..(k * ny + ch + 1) * nd];
                    row[first..first + chunk.len()].copy_from_slice(&yd.eps[..chunk.len()]);
                }
                out.unseed(chunk);
            }
        },
    )?;
    sim.rhs_evals = integ.stats().rhs_evals;
    Ok(())
}

fn check_len(what: &'static str, expected: usize, got: usize) -> Result<()> {
    if expected != got {
        return Err(Error::DimensionMismatch {
            what,
            expected,
            got,
        });
    }
    Ok(())
}

/// The model's initial state at the experiment's first valid samples, at parameters `p`.
///
/// A rate the experiment does not log starts at the slope of the angle it integrates to
/// when the experiment logs that ([`crate::rates::pose_of_rate`], [`crate::rates::start_slope`]:
/// `r` from the heading, `w` from the depth of `dof:heave`), else as the model says (zero
/// by default).
pub fn initial_state<M: OeModel + ?Sized>(model: &M, exp: &Experiment, p: &[f64]) -> Vec<f64> {
    let states = model.states();
    let mut x0 = vec![0.0; states.len()];
    let first = |name: &str| {
        exp.first_valid(name).or_else(|| {
            let pose = crate::rates::pose_of_rate(&states, name)?;
            crate::rates::start_slope(exp.t(), exp.channel(pose)?)
        })
    };
    model.initial_state(&first, p, &mut x0);
    x0
}
