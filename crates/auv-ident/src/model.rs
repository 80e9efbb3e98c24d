//! The model interface of identification.
//!
//! A model is a state-space system `x' = f(t, x, u; p)`, `y = h(x, u; p)` written **once**,
//! generically over the scalar [`Real`] ([`Equations<T>`] for every `T: Real`), plus names
//! ([`OeModel`]). Output error runs it on `f64` for simulation and on [`DualN`] numbers for
//! the exact forward sensitivities `S' = (df/dx) S + df/dp`: one evaluation carries up to
//! [`LANES`] directions `(S e_j, e_j)` at once ([`Dual`] numbers, one direction per evaluation,
//! serve the one-off derivatives).
//!
//! # Extending a model
//!
//! A wrapper holds the inner model, appends its own parameters (and, if needed, states) after
//! the inner ones, and implements [`Equations<T>`] for every `T` the inner model implements:
//!
//! ```
//! use auv_core::Real;
//! use auv_ident::model::{Equations, OeModel, ParamSpec};
//!
//! /// Adds a constant offset `delta_0` (rad) to the first input.
//! struct InputOffset<M>(M);
//!
//! impl<T: Real, M: Equations<T>> Equations<T> for InputOffset<M> {
//!     fn rhs(&self, t: f64, x: &[T], u: &[T], p: &[T], dx: &mut [T]) {
//!         let n = p.len() - 1; // inner parameters come first
//!         let mut u2 = [T::zero(); 8];
//!         u2[..u.len()].copy_from_slice(u);
//!         u2[0] += p[n];
//!         self.0.rhs(t, x, &u2[..u.len()], &p[..n], dx);
//!     }
//!     fn output(&self, x: &[T], u: &[T], p: &[T], y: &mut [T]) {
//!         self.0.output(x, u, &p[..p.len() - 1], y);
//!     }
//! }
//!
//! impl<M: OeModel> OeModel for InputOffset<M> {
//!     fn name(&self) -> String { format!("{}+offset", self.0.name()) }
//!     fn states(&self) -> Vec<String> { self.0.states() }
//!     fn inputs(&self) -> Vec<String> { self.0.inputs() }
//!     fn outputs(&self) -> Vec<String> { self.0.outputs() }
//!     fn params(&self) -> Vec<ParamSpec> {
//!         let mut p = self.0.params();
//!         p.push(ParamSpec::free("delta_0", 0.0));
//!         p
//!     }
//! }
//! ```
//!
//! The wrapper is itself an [`OeModel`], so [`crate::oe::fit`] fits it unchanged, and
//! wrappers nest. `Box<dyn OeModel>` is an [`OeModel`] too (models chosen by name at run
//! time).

use auv_core::{Dual, DualN, Real};

/// Sensitivity directions one model evaluation carries in a simulation ([`crate::sim`]):
/// the lanes of [`DualL`]. More directions are taken in chunks of this many.
pub const LANES: usize = 16;

/// The lanes of a simulation with at most this many directions ([`DualNarrow`]): a 6-DOF
/// vehicle fit carries its free parameters and its eight measured initial states, 9-12
/// directions, for which 16 lanes would be a quarter to nearly half idle.
pub const NARROW_LANES: usize = 12;

/// The dual number of simulations with at most [`NARROW_LANES`] directions.
pub type DualNarrow = DualN<NARROW_LANES>;

/// The multi-direction dual number of simulations: [`DualN`] with [`LANES`] lanes.
pub type DualL = DualN<LANES>;

/// The equations of a model for one scalar type `T`. Implement it generically
/// (`impl<T: Real> Equations<T> for MyModel`) so the same code yields values and exact
/// derivatives.
///
/// Slices: `x` has [`OeModel::states`]`.len()` entries, `u` [`OeModel::inputs`]`.len()`,
/// `p` [`OeModel::params`]`.len()`, `dx` as `x`, `y` [`OeModel::outputs`]`.len()`.
pub trait Equations<T: Real> {
    /// Writes `x' = f(t, x, u; p)` into `dx` (state units per second).
    fn rhs(&self, t_secs: f64, x: &[T], u: &[T], p: &[T], dx: &mut [T]);
    /// Writes the outputs `y = h(x, u; p)` (the measured channels, in [`OeModel::outputs`]
    /// order) into `y`.
    fn output(&self, x: &[T], u: &[T], p: &[T], y: &mut [T]);
}

/// A parameter: name, start (or nominal) value and bounds.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamSpec {
    /// Name as in reports (`a11`, `X_u`, ...).
    pub name: String,
    /// Start value of a fit, in the parameter's SI unit.
    pub value: f64,
    /// Lower bound (`-inf` when free).
    pub lower: f64,
    /// Upper bound (`+inf` when free).
    pub upper: f64,
}

impl ParamSpec {
    /// An unbounded parameter.
    pub fn free(name: impl Into<String>, value: f64) -> Self {
        Self {
            name: name.into(),
            value,
            lower: f64::NEG_INFINITY,
            upper: f64::INFINITY,
        }
    }

    /// A parameter bounded to `[lower, upper]`.
    pub fn bounded(name: impl Into<String>, value: f64, lower: f64, upper: f64) -> Self {
        Self {
            name: name.into(),
            value,
            lower,
            upper,
        }
    }
}

/// A model output error can fit: [`Equations`] on `f64`, [`Dual`], [`DualNarrow`] and
/// [`DualL`], with names. (A model written generically over [`Real`] has all four.)
pub trait OeModel:
    Equations<f64> + Equations<Dual> + Equations<DualNarrow> + Equations<DualL> + Send + Sync
{
    /// Model name for reports (`steering`, `dof:surge`, ...).
    fn name(&self) -> String;
    /// State names, in state order (SNAME names where they are measured channels).
    fn states(&self) -> Vec<String>;
    /// Input channel names, in input order.
    fn inputs(&self) -> Vec<String>;
    /// Output channel names, in output order: the data columns compared with the simulation.
    fn outputs(&self) -> Vec<String>;
    /// Parameters with start values and bounds, in parameter order.
    fn params(&self) -> Vec<ParamSpec>;
    /// The state at the first sample. `first(name)` is the first valid value of a data
    /// channel. Default: each state from the channel of its name, else zero.
    fn initial_state(&self, first: &dyn Fn(&str) -> Option<f64>, _p: &[f64], x0: &mut [f64]) {
        for (x, name) in x0.iter_mut().zip(self.states()) {
            *x = first(&name).unwrap_or(0.0);
        }
    }
    /// The output channels that are angles (unwrapped, compared without wrapping).
    fn angle_outputs(&self) -> Vec<String> {
        self.outputs()
            .into_iter()
            .filter(|n| matches!(n.as_str(), "psi" | "phi" | "theta"))
            .collect()
    }
    /// True when, for every parameter value, `f` and `h` are affine in the state and the
    /// inputs and `f` does not depend on time: `x' = A(p) x + B(p) u + c(p)`,
    /// `y = C(p) x + D(p) u + e(p)`. Such a model is simulated exactly ([`crate::affine`])
    /// instead of integrated. Default `false`; a wrapper that adds a nonlinearity (a
    /// saturation, a delay) must leave it `false`.
    fn is_affine(&self) -> bool {
        false
    }
    /// The largest integration step, s, at parameters `p`: the model's fastest mode that is
    /// known in closed form (a first-order actuator `T a' = c - a` has `lambda = -1/T`), times
    /// [`STABLE_STEPS`]. The step control judges the error of the state alone, so where a
    /// state rests at its equilibrium nothing else keeps an explicit Runge-Kutta step inside
    /// its stability region, and the sensitivities riding along would grow without bound (a
    /// REMUS fin lag fitted to 0.013 s gave infinite sensitivities after a long steady
    /// stretch). The limit depends on `p` only, so a simulation takes the same steps with and
    /// without sensitivities. Default: no limit.
    fn max_step(&self, p: &[f64]) -> f64 {
        let _ = p;
        f64::INFINITY
    }
}

/// Steps per time constant of the fastest first-order mode ([`OeModel::max_step`]):
/// Dormand-Prince 5(4) is stable on the negative real axis up to `h |lambda|` of about 3.3;
/// at 3 its amplification is 0.57.
pub const STABLE_STEPS: f64 = 3.0;

macro_rules! forward_model {
    ($ptr:ty) => {
        impl<T: Real, M: Equations<T> + ?Sized> Equations<T> for $ptr {
            fn rhs(&self, t: f64, x: &[T], u: &[T], p: &[T], dx: &mut [T]) {
                (**self).rhs(t, x, u, p, dx)
            }
            fn output(&self, x: &[T], u: &[T], p: &[T], y: &mut [T]) {
                (**self).output(x, u, p, y)
            }
        }
        impl<M: OeModel + ?Sized> OeModel for $ptr {
            fn name(&self) -> String {
                (**self).name()
            }
            fn states(&self) -> Vec<String> {
                (**self).states()
            }
            fn inputs(&self) -> Vec<String> {
                (**self).inputs()
            }
            fn outputs(&self) -> Vec<String> {
                (**self).outputs()
            }
            fn params(&self) -> Vec<ParamSpec> {
                (**self).params()
            }
            fn initial_state(
                &self,
                first: &dyn Fn(&str) -> Option<f64>,
                p: &[f64],
                x0: &mut [f64],
            ) {
                (**self).initial_state(first, p, x0)
            }
            fn angle_outputs(&self) -> Vec<String> {
                (**self).angle_outputs()
            }
            fn is_affine(&self) -> bool {
                (**self).is_affine()
            }
            fn max_step(&self, p: &[f64]) -> f64 {
                (**self).max_step(p)
            }
        }
    };
}
forward_model!(Box<M>);
forward_model!(&M);
forward_model!(std::sync::Arc<M>);

/// Sizes of a model, read once.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Dims {
    /// States.
    pub nx: usize,
    /// Inputs.
    pub nu: usize,
    /// Outputs.
    pub ny: usize,
    /// Parameters.
    pub np: usize,
}

/// The sizes of `model`.
pub fn dims<M: OeModel + ?Sized>(model: &M) -> Dims {
    Dims {
        nx: model.states().len(),
        nu: model.inputs().len(),
        ny: model.outputs().len(),
        np: model.params().len(),
    }
}

/// The parameters whose effect on `x'` changes with input `input` (`d^2 f / du dp != 0`),
/// tested at the state `x`, input `u` and parameters `p` and at the input moved by one unit.
/// When that input is constant in the data, these parameters are not identifiable from it.
pub fn input_coupled_params<M: OeModel + ?Sized>(
    model: &M,
    input: usize,
    x: &[f64],
    u: &[f64],
    p: &[f64],
) -> Vec<usize> {
    let d = dims(model);
    let xd: Vec<Dual> = x.iter().map(|&v| Dual::cst(v)).collect();
    let mut dx0 = vec![Dual::default(); d.nx];
    let mut dx1 = vec![Dual::default(); d.nx];
    let mut out = Vec::new();
    for j in 0..d.np {
        let pd: Vec<Dual> = p
            .iter()
            .enumerate()
            .map(|(k, &v)| if k == j { Dual::var(v) } else { Dual::cst(v) })
            .collect();
        let u0: Vec<Dual> = u.iter().map(|&v| Dual::cst(v)).collect();
        let mut u1 = u0.clone();
        u1[input].re += 1.0;
        model.rhs(0.0, &xd, &u0, &pd, &mut dx0);
        model.rhs(0.0, &xd, &u1, &pd, &mut dx1);
        let scale = dx0.iter().map(|v| v.eps.abs()).fold(1.0, f64::max);
        if dx0
            .iter()
            .zip(&dx1)
            .any(|(a, b)| (a.eps - b.eps).abs() > 1e-9 * scale)
        {
            out.push(j);
        }
    }
    out
}
