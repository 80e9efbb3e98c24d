//! One way to extend a model: an [`Extension`] states only what it adds (its parameters,
//! appended states and inputs, and its change to the right-hand side, the output or the
//! inputs the wrapped model sees); [`Wrapped`] does the forwarding of everything else, once.
//!
//! The wrapped model's parameters, states and inputs come first; the extension's own
//! parameters (`own`), states and inputs are appended. [`Inner`] evaluates the wrapped model
//! on the prefixes, so an extension that only adds a term writes one line:
//!
//! ```
//! use auv_core::Real;
//! use auv_ident::diagnose::wrap::{Extension, Inner, Names, Wrapped};
//! use auv_ident::diagnose::DynModel;
//! use auv_ident::model::{Equations, OeModel, ParamSpec};
//!
//! /// A constant acceleration `c` (the own parameter) on state 0.
//! struct Constant;
//!
//! impl Extension for Constant {
//!     fn rhs<T: Real>(&self, inner: &Inner<T>, x: &[T], u: &[T], own: &[T], dx: &mut [T])
//!     where
//!         DynModel: Equations<T>,
//!     {
//!         inner.rhs(x, u, dx);
//!         dx[0] += own[0];
//!     }
//! }
//!
//! # fn wrap(model: DynModel) -> DynModel {
//! let names = Names::of(&*model, "constant", vec![ParamSpec::free("c", 0.0)]);
//! Wrapped::wrap(model, names, Constant)
//! # }
//! ```
//!
//! Test wrappers and new effects use the same two types (DESIGN.md: adding an effect touches
//! one file and its test).

use crate::model::{Equations, OeModel, ParamSpec};
use auv_core::Real;
use std::sync::Arc;

/// A model chosen at run time: the nominal model or an extension of it.
pub type DynModel = Arc<dyn OeModel>;

/// Most inputs a wrapper copies onto the stack (inner inputs plus the ones it adds).
pub const MAX_INPUTS: usize = 16;

/// Calls `f` with a copy of the inputs `u` changed by `edit`, on the stack. The common
/// small case (at most four inputs) copies with fixed sizes, so a wrapper in the hot loop of
/// a simulation neither zeroes a large buffer nor calls `memmove` (which dominated the
/// profile of `diagnose` before).
#[inline(always)]
pub fn with_inputs<T: Real, R>(
    u: &[T],
    edit: impl FnOnce(&mut [T]),
    f: impl FnOnce(&[T]) -> R,
) -> R {
    let n = u.len();
    macro_rules! small {
        ($($k:literal)*) => {
            match n {
                $($k => {
                    let mut b: [T; $k] = core::array::from_fn(|i| u[i]);
                    edit(&mut b);
                    return f(&b);
                })*
                _ => {}
            }
        };
    }
    small!(0 1 2 3 4);
    let mut b = [T::zero(); MAX_INPUTS];
    let n = n.min(MAX_INPUTS);
    b[..n].copy_from_slice(&u[..n]);
    edit(&mut b[..n]);
    f(&b[..n])
}

/// The names of a wrapped model.
#[derive(Debug, Clone)]
pub struct Names {
    /// Model name (`inner+effect`).
    pub name: String,
    /// States: the inner model's, then the appended ones.
    pub states: Vec<String>,
    /// Inputs: the inner model's, then the appended ones.
    pub inputs: Vec<String>,
    /// Outputs (the inner model's).
    pub outputs: Vec<String>,
    /// Parameters: the inner model's, then the extension's own.
    pub params: Vec<ParamSpec>,
    /// Parameters of the inner model (they come first).
    pub n_inner: usize,
    /// Inputs of the inner model (they come first).
    pub nu_inner: usize,
    /// States of the inner model (they come first).
    pub nx_inner: usize,
}

impl Names {
    /// The inner model's names with `effect` appended to the name and `extra` parameters.
    pub fn of(inner: &dyn OeModel, effect: &str, extra: Vec<ParamSpec>) -> Self {
        let mut params = inner.params();
        let n_inner = params.len();
        params.extend(extra);
        let inputs = inner.inputs();
        let states = inner.states();
        Self {
            name: format!("{}+{}", inner.name(), effect),
            nu_inner: inputs.len(),
            nx_inner: states.len(),
            states,
            inputs,
            outputs: inner.outputs(),
            params,
            n_inner,
        }
    }

    /// Appends an input channel (a measured signal the extension reads); returns its index.
    /// At most [`MAX_INPUTS`] inputs in all (a wrapper copies them onto the stack).
    pub fn add_input(&mut self, name: &str) -> crate::error::Result<usize> {
        if self.inputs.len() >= MAX_INPUTS {
            return Err(crate::error::Error::DimensionMismatch {
                what: "inputs of an extended model",
                expected: MAX_INPUTS,
                got: self.inputs.len() + 1,
            });
        }
        self.inputs.push(name.to_string());
        Ok(self.inputs.len() - 1)
    }

    /// Appends a state (the extension's own dynamics); returns its index.
    pub fn add_state(&mut self, name: impl Into<String>) -> usize {
        self.states.push(name.into());
        self.states.len() - 1
    }

    /// Index of a state by name.
    pub fn state(&self, name: &str) -> Option<usize> {
        self.states.iter().position(|s| s == name)
    }

    /// Index of an output by name.
    pub fn output(&self, name: &str) -> Option<usize> {
        self.outputs.iter().position(|s| s == name)
    }

    /// Index of an input by name.
    pub fn input(&self, name: &str) -> Option<usize> {
        self.inputs.iter().position(|s| s == name)
    }
}

/// The wrapped model inside an [`Extension`]'s equations: evaluates it with its own
/// parameters on the prefixes of the outer state, inputs and derivative.
pub struct Inner<'a, T> {
    model: &'a DynModel,
    t: f64,
    p: &'a [T],
    nx: usize,
    nu: usize,
}

impl<T: Real> Inner<'_, T>
where
    DynModel: Equations<T>,
{
    /// States of the wrapped model.
    pub fn nx(&self) -> usize {
        self.nx
    }

    /// Inputs of the wrapped model.
    pub fn nu(&self) -> usize {
        self.nu
    }

    /// The wrapped model's `x'` into `dx[..nx]`, from the outer `x` and `u`.
    #[inline(always)]
    pub fn rhs(&self, x: &[T], u: &[T], dx: &mut [T]) {
        <DynModel as Equations<T>>::rhs(
            self.model,
            self.t,
            &x[..self.nx],
            &u[..self.nu],
            self.p,
            &mut dx[..self.nx],
        );
    }

    /// [`Inner::rhs`] with the wrapped model's inputs changed by `edit`.
    #[inline(always)]
    pub fn rhs_with(&self, x: &[T], u: &[T], edit: impl FnOnce(&mut [T]), dx: &mut [T]) {
        with_inputs(&u[..self.nu], edit, |ue| self.rhs(x, ue, dx));
    }

    /// The wrapped model's outputs.
    #[inline(always)]
    pub fn output(&self, x: &[T], u: &[T], y: &mut [T]) {
        <DynModel as Equations<T>>::output(self.model, &x[..self.nx], &u[..self.nu], self.p, y);
    }

    /// [`Inner::output`] with the wrapped model's inputs changed by `edit`.
    #[inline(always)]
    pub fn output_with(&self, x: &[T], u: &[T], edit: impl FnOnce(&mut [T]), y: &mut [T]) {
        with_inputs(&u[..self.nu], edit, |ue| self.output(x, ue, y));
    }
}

/// What a model extension adds. Every method has the forwarding default, so an extension
/// states only its change. `own` holds the extension's own parameters; `x`, `u`, `dx`, `y`
/// are the outer (extended) model's slices.
pub trait Extension: Send + Sync + 'static {
    /// `x'` of the extended model (default: the wrapped model's, appended states at rest).
    #[inline(always)]
    fn rhs<T: Real>(&self, inner: &Inner<T>, x: &[T], u: &[T], own: &[T], dx: &mut [T])
    where
        DynModel: Equations<T>,
    {
        let _ = own;
        for d in dx[inner.nx()..].iter_mut() {
            *d = T::zero();
        }
        inner.rhs(x, u, dx);
    }

    /// The outputs of the extended model (default: the wrapped model's).
    #[inline(always)]
    fn output<T: Real>(&self, inner: &Inner<T>, x: &[T], u: &[T], own: &[T], y: &mut [T])
    where
        DynModel: Equations<T>,
    {
        let _ = own;
        inner.output(x, u, y);
    }

    /// Adjusts the initial state after the wrapped model set its part (appended states start
    /// at zero). `first(name)` is the first valid sample of a data channel.
    fn init(&self, first: &dyn Fn(&str) -> Option<f64>, own: &[f64], x0: &mut [f64]) {
        let _ = (first, own, x0);
    }

    /// True when the extension keeps an affine model affine (a constant, an offset on a
    /// command, a bias on an output). Default `false`.
    fn affine(&self) -> bool {
        false
    }

    /// The largest integration step of the extended model ([`OeModel::max_step`]), given
    /// the wrapped model's `inner` (default: the wrapped model's).
    fn max_step(&self, inner: f64, own: &[f64]) -> f64 {
        let _ = own;
        inner
    }
}

/// A model wrapped by an [`Extension`]: the one generic place that forwards names,
/// parameters, initial states and the equations of the wrapped model.
pub struct Wrapped<E> {
    inner: DynModel,
    names: Names,
    ext: E,
}

impl<E: Extension> Wrapped<E> {
    /// `inner` extended by `ext`, with `names` from [`Names::of`] (plus appended states and
    /// inputs).
    pub fn wrap(inner: DynModel, names: Names, ext: E) -> DynModel {
        Arc::new(Self { inner, names, ext })
    }

    #[inline(always)]
    fn split<'a, T>(&'a self, t: f64, p: &'a [T]) -> (Inner<'a, T>, &'a [T]) {
        let n = self.names.n_inner;
        (
            Inner {
                model: &self.inner,
                t,
                p: &p[..n],
                nx: self.names.nx_inner,
                nu: self.names.nu_inner,
            },
            &p[n..],
        )
    }
}

impl<T: Real, E: Extension> Equations<T> for Wrapped<E>
where
    DynModel: Equations<T>,
{
    #[inline(always)]
    fn rhs(&self, t: f64, x: &[T], u: &[T], p: &[T], dx: &mut [T]) {
        let (inner, own) = self.split(t, p);
        self.ext.rhs(&inner, x, u, own, dx);
    }
    #[inline(always)]
    fn output(&self, x: &[T], u: &[T], p: &[T], y: &mut [T]) {
        let (inner, own) = self.split(0.0, p);
        self.ext.output(&inner, x, u, own, y);
    }
}

impl<E: Extension> OeModel for Wrapped<E> {
    fn name(&self) -> String {
        self.names.name.clone()
    }
    fn states(&self) -> Vec<String> {
        self.names.states.clone()
    }
    fn inputs(&self) -> Vec<String> {
        self.names.inputs.clone()
    }
    fn outputs(&self) -> Vec<String> {
        self.names.outputs.clone()
    }
    fn params(&self) -> Vec<ParamSpec> {
        self.names.params.clone()
    }
    fn initial_state(&self, first: &dyn Fn(&str) -> Option<f64>, p: &[f64], x0: &mut [f64]) {
        let (n, nx) = (self.names.n_inner, self.names.nx_inner);
        self.inner.initial_state(first, &p[..n], &mut x0[..nx]);
        for x in x0[nx..].iter_mut() {
            *x = 0.0;
        }
        self.ext.init(first, &p[n..], x0);
    }
    fn angle_outputs(&self) -> Vec<String> {
        self.inner.angle_outputs()
    }
    fn is_affine(&self) -> bool {
        self.ext.affine() && self.inner.is_affine()
    }
    fn max_step(&self, p: &[f64]) -> f64 {
        let n = self.names.n_inner;
        self.ext.max_step(self.inner.max_step(&p[..n]), &p[n..])
    }
}

/// Body velocities and rates (SNAME): the dynamic states.
pub const VELOCITIES: [&str; 6] = ["u", "v", "w", "p", "q", "r"];
/// Positions and Euler angles: the kinematic states.
pub const POSES: [&str; 6] = ["x", "y", "z", "phi", "theta", "psi"];

/// True for a channel that is an actuator command (not a velocity, pose, `t` or an
/// actuator's logged state `<input>_actual`).
pub fn is_actuator(name: &str) -> bool {
    !VELOCITIES.contains(&name)
        && !POSES.contains(&name)
        && name != "t"
        && !name.ends_with("_actual")
}

/// The actuator inputs of a model (commands, in input order) with their indices.
pub fn actuator_inputs(model: &dyn OeModel) -> Vec<(usize, String)> {
    model
        .inputs()
        .into_iter()
        .enumerate()
        .filter(|(_, n)| is_actuator(n))
        .collect()
}

/// The angle a rate integrates to (`r -> psi`, `q -> theta`, `p -> phi`).
pub fn angle_of_rate(rate: &str) -> Option<&'static str> {
    match rate {
        "r" => Some("psi"),
        "q" => Some("theta"),
        "p" => Some("phi"),
        _ => None,
    }
}
