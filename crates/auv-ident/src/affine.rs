//! Exact simulation of affine time-invariant models, with their sensitivities.
//!
//! A model that declares itself affine ([`OeModel::is_affine`]) is `x' = A x + B u + c`,
//! `y = C x + D u + e`, every matrix a function of the parameters `p`, with the inputs held
//! between samples (zero-order hold). Its matrices, and their derivatives along every
//! sensitivity direction, are read off the model's own equations with [`Dual`] numbers: one
//! evaluation at the origin and one per unit state and per unit input, exact for an affine
//! map ([`AffineForm::new`]).
//!
//! Over a stretch of time with a constant input, the state and its sensitivities,
//! `z = [x, S_1, ..., S_nd]`, obey the linear system `z' = Ã z + g` with the block lower
//! triangular `Ã = [[A, 0], [A_d, A]]` and `g = [B u + c; B_d u + c_d]` (`A_d = dA/dd`), whose
//! solution `tau` seconds on is the series
//!
//! ```text
//! z(tau) = z(0) + sum_{m = 1..M} tau^m / m! u_m,    u_1 = Ã z(0) + g,  u_{m+1} = Ã u_m.
//! ```
//!
//! The samples are taken in blocks of constant input no longer than `H = 1 / rho`
//! (`rho = ||A||_inf`, 1/s; at most 8 samples): the coefficients `u_m = Ã^(m-1) u_1` are
//! computed once per block, from a table of the powers `Ã^m` made once per simulation (so the
//! products are independent, not a chain), and every sample inside is the polynomial in its
//! `tau` by Horner's rule. Each sample takes the smallest `M` with
//! `(rho tau)^M / M! <= 1e-13` (the block's end `(rho H)^M / M!`): the first omitted term
//! relative to the increment, for the state and (one order slower, because of the coupling
//! blocks `A_d`) for the sensitivities; `rho H <= 1` keeps every term below the first (no
//! cancellation) and `M <= 16`. An input change between samples ends a block there. The
//! truncation error is so some 1e-13 of the increment per block, seven orders below the
//! integration tolerance of the general path ([`crate::sim::default_step_control`]), and the
//! same `M` serves with and without sensitivities, so both give the same states.
//!
//! The state and its sensitivities are stored per state component, `[x_i, S_1i, ...,
//! S_nd,i]` padded to a lane width, so one product with `Ã` (or a power of it) is at most
//! `2 nx^2` fixed-size multiply-adds over all directions at once (the zero entries of `A` and
//! of the coupling blocks skipped); the
//! kernel is compiled for each state count up to [`MAX_STATES`] and each lane width, and for
//! the best instruction set of the CPU (runtime dispatch; no fused multiply-add, so every CPU
//! computes the same bits). Larger models, or more than 15 directions, go to the integrator.

use crate::error::{Error, Result};
use crate::model::{Dims, OeModel};
use crate::sim::{Direction, InputTable, Simulation};
use auv_core::Dual;

/// Truncation tolerance of the series, relative to the increment over one interval.
const SERIES_TOL: f64 = 1e-13;

/// Lane widths: value plus sensitivity directions, padded to one of these.
const WIDTHS: [usize; 4] = [4, 8, 12, 16];

/// Series terms at most: `rho H <= 1` needs 16 for `SERIES_TOL`.
const MAX_TERMS: usize = 17;

/// Samples per block at most (the size of the buffer their states are written to).
const MAX_BLOCK: usize = 8;

/// `INV[m] = 1 / m` (`INV[0]` unused).
const INV: [f64; MAX_TERMS + 2] = {
    let mut a = [0.0; MAX_TERMS + 2];
    let mut m = 1;
    while m < MAX_TERMS + 2 {
        a[m] = 1.0 / m as f64;
        m += 1;
    }
    a
};

/// The most states the exact simulator is compiled for.
pub const MAX_STATES: usize = 6;

/// The matrices of an affine model at one parameter value and their derivatives along the
/// sensitivity directions, in lanes of `width`: lane 0 a value, lane `1 + d` its derivative
/// along direction `d` (zero for an initial-state direction).
#[derive(Debug, Clone, PartialEq)]
pub struct AffineForm {
    nx: usize,
    nu: usize,
    ny: usize,
    nd: usize,
    width: usize,
    /// `||A||_inf`, 1/s.
    rho: f64,
    /// `A`, row-major `nx x nx`: acts on the values and the sensitivities alike.
    a: Vec<f64>,
    /// `dA/dd` in lanes, `[i][j]` (lane 0 zero): acts on the value only (the coupling of
    /// `S_d` to `x`).
    da: Vec<f64>,
    /// `[B | c]` and derivatives in lanes, `[i][q]`: `q < nu` an input, `q = nu` the
    /// constant.
    bc: Vec<f64>,
    /// `C` (row-major `ny x nx`), acting on values and sensitivities alike.
    c: Vec<f64>,
    /// `[dC/dd | D | e]` in lanes, `[c][k]` (`k < nx`: lane 0 zero), and the entries
    /// `(c, k)` nonzero in some lane.
    cde: Vec<f64>,
    cde_nz: Vec<(usize, usize)>,
    /// The outputs wanted (all unless [`simulate`] is told otherwise); the others are NaN.
    measured: Vec<bool>,
    /// The model's index of each state of the form ([`AffineForm::restrict`]), and the
    /// model's state count.
    keep: Vec<usize>,
    nx_model: usize,
}

/// The model's `f` and `h` at the origin, at each unit state and at each unit input.
struct UnitEvaluations {
    /// `f[k][i]`: column `k < nx` the unit state `e_k`, then the unit inputs, then the
    /// origin.
    f: Vec<Vec<Dual>>,
    h: Vec<Vec<Dual>>,
}

impl UnitEvaluations {
    fn new<M: OeModel + ?Sized>(model: &M, d: &Dims, p: &[Dual]) -> Self {
        let w = d.nx + d.nu + 1;
        let mut f = vec![vec![Dual::default(); d.nx]; w];
        let mut h = vec![vec![Dual::default(); d.ny]; w];
        let mut x = vec![Dual::cst(0.0); d.nx];
        let mut u = vec![Dual::cst(0.0); d.nu];
        for k in 0..w {
            if k < d.nx {
                x[k] = Dual::cst(1.0);
            } else if k < d.nx + d.nu {
                u[k - d.nx] = Dual::cst(1.0);
            }
            <M as crate::model::Equations<Dual>>::rhs(model, 0.0, &x, &u, p, &mut f[k]);
            <M as crate::model::Equations<Dual>>::output(model, &x, &u, p, &mut h[k]);
            x.iter_mut()
                .chain(u.iter_mut())
                .for_each(|v| *v = Dual::cst(0.0));
        }
        Self { f, h }
    }

    /// Column `k` of `[A | B | c]` (of `[C | D | e]` when `output`), row `i`: the origin
    /// column is the constant, the others differ from it.
    fn entry(&self, output: bool, i: usize, k: usize) -> Dual {
        let cols = if output { &self.h } else { &self.f };
        let origin = cols[cols.len() - 1][i];
        if k == cols.len() - 1 {
            origin
        } else {
            let v = cols[k][i];
            Dual::new(v.re - origin.re, v.eps - origin.eps)
        }
    }
}

impl AffineForm {
    /// Reads `A, B, c, C, D, e` and their derivatives along `dirs` from `model`'s equations
    /// at parameters `p` (the model must be affine: [`OeModel::is_affine`]). `None` for a
    /// model the exact simulator is not compiled for (more than [`MAX_STATES`] states or 15
    /// directions).
    pub fn new<M: OeModel + ?Sized>(
        model: &M,
        d: &Dims,
        p: &[f64],
        dirs: &[Direction],
    ) -> Option<Self> {
        let (nx, nu, ny, nd) = (d.nx, d.nu, d.ny, dirs.len());
        let width = *WIDTHS.iter().find(|&&w| w > nd)?;
        if nx > MAX_STATES {
            return None;
        }
        let (wb, wc) = (nu + 1, nx + nu + 1);
        let mut pd: Vec<Dual> = p.iter().map(|&v| Dual::cst(v)).collect();
        let value = UnitEvaluations::new(model, d, &pd);
        let mut da = vec![0.0; nx * nx * width];
        let mut bc = vec![0.0; nx * wb * width];
        let mut cde = vec![0.0; ny * wc * width];
        for i in 0..nx {
            for q in 0..wb {
                bc[(i * wb + q) * width] = value.entry(false, i, nx + q).re;
            }
        }
        for c in 0..ny {
            for k in nx..wc {
                cde[(c * wc + k) * width] = value.entry(true, c, k).re;
            }
        }
        for (dd, dir) in dirs.iter().enumerate() {
            // An initial-state direction leaves every matrix unchanged.
            let Direction::Param(j) = *dir else { continue };
            pd[j].eps = 1.0;
            let ev = UnitEvaluations::new(model, d, &pd);
            pd[j].eps = 0.0;
            let lane = 1 + dd;
            for i in 0..nx {
                for k in 0..nx {
                    da[(i * nx + k) * width + lane] = ev.entry(false, i, k).eps;
                }
                for q in 0..wb {
                    bc[(i * wb + q) * width + lane] = ev.entry(false, i, nx + q).eps;
                }
            }
            for c in 0..ny {
                for k in 0..wc {
                    cde[(c * wc + k) * width + lane] = ev.entry(true, c, k).eps;
                }
            }
        }
        let a: Vec<f64> = (0..nx * nx)
            .map(|e| value.entry(false, e / nx, e % nx).re)
            .collect();
        let rho = inf_norm(&a, nx);
        let c = (0..ny * nx)
            .map(|e| value.entry(true, e / nx, e % nx).re)
            .collect();
        let cde_nz = nonzero_entries(&cde, ny, wc, width);
        Some(Self {
            nx,
            nu,
            ny,
            nd,
            width,
            rho,
            a,
            da,
            bc,
            c,
            cde,
            cde_nz,
            measured: vec![true; ny],
            keep: (0..nx).collect(),
            nx_model: nx,
        })
    }

    /// The form of the states the `measured` outputs depend on: those an output reads
    /// (through `C` or `dC/dd`) and, repeatedly, those such a state's derivative reads
    /// (through `A` or `dA/dd`). The others (a heading integrated from a yaw rate when only
    /// the rates are measured) change neither those outputs nor their sensitivities, and are
    /// left out of the propagation.
    fn restrict(mut self, measured: &[bool]) -> Self {
        let (nx, ny, w, wc) = (self.nx, self.ny, self.width, self.nx + self.nu + 1);
        let any = |v: &[f64]| v.iter().any(|&x| x != 0.0);
        let mut need = vec![false; nx];
        for c in (0..ny).filter(|&c| measured[c]) {
            for j in 0..nx {
                let e = c * wc + j;
                need[j] |= self.c[c * nx + j] != 0.0 || any(&self.cde[e * w..(e + 1) * w]);
            }
        }
        for _ in 0..nx {
            for i in 0..nx {
                for j in 0..nx {
                    let e = i * nx + j;
                    if need[i] && (self.a[e] != 0.0 || any(&self.da[e * w..(e + 1) * w])) {
                        need[j] = true;
                    }
                }
            }
        }
        self.measured = measured.to_vec();
        let keep: Vec<usize> = (0..nx).filter(|&j| need[j]).collect();
        if keep.len() == nx {
            return self;
        }
        let (k, wb, wck) = (keep.len(), self.nu + 1, keep.len() + self.nu + 1);
        let lanes = |src: &[f64], e: usize| src[e * w..(e + 1) * w].to_vec();
        let mut a = Vec::with_capacity(k * k);
        let mut da = Vec::with_capacity(k * k * w);
        let mut bc = Vec::with_capacity(k * wb * w);
        for &i in &keep {
            for &j in &keep {
                a.push(self.a[i * nx + j]);
                da.extend(lanes(&self.da, i * nx + j));
            }
            for q in 0..wb {
                bc.extend(lanes(&self.bc, i * wb + q));
            }
        }
        let mut c = Vec::with_capacity(ny * k);
        let mut cde = Vec::with_capacity(ny * wck * w);
        for cc in 0..ny {
            c.extend(keep.iter().map(|&j| self.c[cc * nx + j]));
            for &j in &keep {
                cde.extend(lanes(&self.cde, cc * wc + j));
            }
            for q in nx..wc {
                cde.extend(lanes(&self.cde, cc * wc + q));
            }
        }
        self.rho = inf_norm(&a, k);
        self.cde_nz = nonzero_entries(&cde, ny, wck, w);
        (
            self.nx, self.a, self.da, self.bc, self.c, self.cde, self.keep,
        ) = (k, a, da, bc, c, cde, keep);
        self
    }

    fn is_finite(&self) -> bool {
        [&self.a, &self.da, &self.bc, &self.c, &self.cde]
            .iter()
            .all(|v| v.iter().all(|x| x.is_finite()))
    }
}

/// `||A||_inf` of the row-major `n x n` matrix `a`.
fn inf_norm(a: &[f64], n: usize) -> f64 {
    a.chunks_exact(n.max(1))
        .map(|row| row.iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

/// The entries `(row, col)` of the `rows x cols` matrix of `width`-lane entries `m` that are
/// nonzero in some lane.
fn nonzero_entries(m: &[f64], rows: usize, cols: usize, width: usize) -> Vec<(usize, usize)> {
    (0..rows * cols)
        .filter(|&e| m[e * width..(e + 1) * width].iter().any(|&v| v != 0.0))
        .map(|e| (e / cols, e % cols))
        .collect()
}

/// The state with its sensitivities: component `i` in lanes, `[x_i, S_1i, ..., S_nd,i]`.
type State<const NX: usize, const W: usize> = [[f64; W]; NX];

#[inline(always)]
fn add_scaled<const W: usize>(o: &mut [f64; W], a: f64, b: &[f64; W]) {
    for l in 0..W {
        o[l] += a * b[l];
    }
}

/// `LIMITS[m] = (SERIES_TOL m!)^(1 / m)`: the largest `rho tau` for which `m` terms meet the
/// tolerance, `(rho tau)^m / m! <= SERIES_TOL` (increasing in `m`; entries below 2 unused).
fn series_limits() -> [f64; MAX_TERMS + 1] {
    let mut lim = [0.0; MAX_TERMS + 1];
    let mut fact = 1.0;
    for (m, l) in lim.iter_mut().enumerate().skip(1) {
        fact *= m as f64;
        *l = (SERIES_TOL * fact).powf(1.0 / m as f64);
    }
    lim
}

/// Number of series terms for `rho_h = rho tau <= 1`: the smallest `M >= 2` with
/// `(rho tau)^M / M! <= SERIES_TOL`, counted over the table without branches.
#[inline(always)]
fn series_terms(limits: &[f64; MAX_TERMS + 1], rho_h: f64) -> usize {
    let mut m = 2;
    for &l in &limits[2..MAX_TERMS] {
        m += usize::from(rho_h > l);
    }
    m
}

/// A power `Ã^m = [[P, 0], [L_d, P]]` of the augmented matrix: `P = A^m` and the coupling
/// blocks `L_d` in lanes (lane 0 zero), with the entries that are zero in every lane marked
/// (skipped: the same branches for every block, so they predict perfectly).
#[derive(Clone, Copy)]
struct Power<const NX: usize, const W: usize> {
    p: [[f64; NX]; NX],
    l: [[[f64; W]; NX]; NX],
    l_nz: [[bool; NX]; NX],
}

impl<const NX: usize, const W: usize> Power<NX, W> {
    fn new(p: [[f64; NX]; NX], l: [[[f64; W]; NX]; NX]) -> Self {
        let mut l_nz = [[false; NX]; NX];
        for i in 0..NX {
            for j in 0..NX {
                l_nz[i][j] = l[i][j].iter().any(|&v| v != 0.0);
            }
        }
        Self { p, l, l_nz }
    }

    /// `Ã^0 ... Ã^(MAX_TERMS - 1)` by `Ã^m = Ã Ã^(m-1)`: `P_m = A P_(m-1)`,
    /// `L_m = A_d P_(m-1) + A L_(m-1)`. A few thousand operations per simulation.
    fn table(a: &[[f64; NX]; NX], da: &[[[f64; W]; NX]; NX]) -> Vec<Self> {
        let mut p = [[0.0; NX]; NX];
        for (i, row) in p.iter_mut().enumerate() {
            row[i] = 1.0;
        }
        let mut l = [[[0.0; W]; NX]; NX];
        let mut out = Vec::with_capacity(MAX_TERMS);
        out.push(Self::new(p, l));
        for _ in 1..MAX_TERMS {
            let mut np = [[0.0; NX]; NX];
            let mut nl = [[[0.0; W]; NX]; NX];
            for i in 0..NX {
                for j in 0..NX {
                    for k in 0..NX {
                        np[i][j] += a[i][k] * p[k][j];
                        add_scaled(&mut nl[i][j], p[k][j], &da[i][k]);
                        add_scaled(&mut nl[i][j], a[i][k], &l[k][j]);
                    }
                }
            }
            (p, l) = (np, nl);
            out.push(Self::new(p, l));
        }
        out
    }

    /// `Ã^m v`: `P v` on every lane plus the coupling `L_d v_0`.
    #[inline(always)]
    fn apply(&self, v: &State<NX, W>) -> State<NX, W> {
        let mut out = [[0.0; W]; NX];
        for (i, o) in out.iter_mut().enumerate() {
            let mut acc = [0.0; W];
            for j in 0..NX {
                add_scaled(&mut acc, self.p[i][j], &v[j]);
                if self.l_nz[i][j] {
                    add_scaled(&mut acc, v[j][0], &self.l[i][j]);
                }
            }
            *o = acc;
        }
        out
    }
}

/// `z + tau (u_1 + tau/2 (u_2 + ... + tau/M u_M))` by Horner's rule over the coefficients
/// `u` (`M = u.len()`); with `PARTIAL`, only the values of the components not `observed`
/// (their sensitivities are left at `z`'s). Two instances rather than a test per lane: a
/// branch inside the lane loop makes the compiler split the lanes.
#[inline(always)]
fn horner<const NX: usize, const W: usize, const PARTIAL: bool>(
    z: &State<NX, W>,
    u: &[State<NX, W>],
    tau: f64,
    observed: &[bool; NX],
) -> State<NX, W> {
    let ms = u.len();
    let mut acc = u[ms - 1];
    for m in (1..ms).rev() {
        let f = tau * INV[m + 1];
        for r in 0..NX {
            if !PARTIAL || observed[r] {
                let mut next = u[m - 1][r];
                add_scaled(&mut next, f, &acc[r]);
                acc[r] = next;
            } else {
                acc[r][0] = u[m - 1][r][0] + f * acc[r][0];
            }
        }
    }
    let mut state = *z;
    for r in 0..NX {
        if !PARTIAL || observed[r] {
            add_scaled(&mut state[r], tau, &acc[r]);
        } else {
            state[r][0] += tau * acc[r][0];
        }
    }
    state
}

/// The propagation of one simulation, for `NX` states and lanes of width `W`.
struct Propagator<'a, const NX: usize, const W: usize> {
    form: &'a AffineForm,
    a: [[f64; NX]; NX],
    da: [[[f64; W]; NX]; NX],
    /// Whether `dA_ij/dd` is nonzero for some direction (the zero entries of `A` and `dA`
    /// are skipped: the same branches on every product, so they predict perfectly).
    da_nz: [[bool; NX]; NX],
    z: State<NX, W>,
    /// The Taylor coefficients of the current block (allocated once).
    u: Vec<State<NX, W>>,
    /// `Ã^m` for `m < MAX_TERMS`.
    powers: Vec<Power<NX, W>>,
    /// Whether an output reads component `i` (`C[., i] != 0`).
    observed: [bool; NX],
    /// ... every component.
    all_observed: bool,
    /// [`series_limits`].
    limits: [f64; MAX_TERMS + 1],
    /// Products with `Ã` so far.
    products: u64,
}

impl<'a, const NX: usize, const W: usize> Propagator<'a, NX, W> {
    #[inline(always)]
    fn new(form: &'a AffineForm, x0: &[f64], dirs: &[Direction]) -> Self {
        // `x0` and the initial-state directions are in the model's state order; the form's
        // states are the kept ones.
        let mut z = [[0.0; W]; NX];
        for (i, &orig) in form.keep.iter().enumerate() {
            z[i][0] = x0[orig];
            for (k, dir) in dirs.iter().enumerate() {
                if *dir == Direction::InitialState(orig) {
                    z[i][1 + k] = 1.0;
                }
            }
        }
        let observed: [bool; NX] =
            core::array::from_fn(|i| (0..form.ny).any(|c| form.c[c * NX + i] != 0.0));
        let a = core::array::from_fn(|i| core::array::from_fn(|j| form.a[i * NX + j]));
        let da = core::array::from_fn(|i| {
            core::array::from_fn(|j| core::array::from_fn(|l| form.da[(i * NX + j) * W + l]))
        });
        let da_nz = core::array::from_fn(|i| {
            core::array::from_fn(|j| da[i][j].iter().any(|&v: &f64| v != 0.0))
        });
        Self {
            form,
            a,
            da,
            da_nz,
            z,
            u: vec![[[0.0; W]; NX]; MAX_TERMS],
            powers: Power::table(&a, &da),
            observed,
            all_observed: observed.iter().all(|&o| o),
            limits: series_limits(),
            products: 0,
        }
    }

    /// `base + Ã v`.
    #[inline(always)]
    fn product(&self, v: &State<NX, W>, base: &State<NX, W>) -> State<NX, W> {
        let mut out = *base;
        for (i, o) in out.iter_mut().enumerate() {
            // Row i accumulated in a local, written once.
            let mut acc = *o;
            for j in 0..NX {
                if self.a[i][j] != 0.0 {
                    add_scaled(&mut acc, self.a[i][j], &v[j]);
                }
                if self.da_nz[i][j] {
                    add_scaled(&mut acc, v[j][0], &self.da[i][j]);
                }
            }
            *o = acc;
        }
        out
    }

    /// Advances the state by `taus.last()` seconds (`rho * taus.last() <= 1`) with the
    /// constant term `g`, writing into `states[i]` the state at each of the increasing times
    /// `taus[i]` from now (complete at the last; before it, the sensitivities of components no
    /// output reads are stale). A buffer, not a callback: a closure is compiled outside the
    /// kernel's instruction set unless inlined, and the compiler does not inline it.
    ///
    /// The Taylor coefficients `u_m = Ã^(m-1) u_1` are computed once, `M` products with the
    /// table of powers; the state at each time is then a polynomial in `tau` over them,
    /// independent work per sample: a block of samples costs one set of products, not one per
    /// sample.
    #[inline(always)]
    fn advance(&mut self, g: &State<NX, W>, taus: &[f64], states: &mut [State<NX, W>; MAX_BLOCK]) {
        let h = taus.last().copied().unwrap_or(0.0);
        let rho = self.form.rho;
        let terms = series_terms(&self.limits, rho * h);
        debug_assert!(
            terms <= MAX_TERMS,
            "rho h <= 1 needs at most {MAX_TERMS} terms"
        );
        let mut u = std::mem::take(&mut self.u);
        // u_(m+1) = Ã^m u_1 from the table of powers: independent products the processor
        // overlaps, not a chain of dependent ones.
        u[0] = self.product(&self.z, g);
        for m in 1..terms {
            u[m] = self.powers[m].apply(&u[0]);
        }
        self.products += terms as u64;
        // z + tau (u_1 + tau/2 (u_2 + ... + tau/M u_M)) per sample, with the terms its own
        // tau needs (the block's end needs all of them); before the block's end only the
        // values and the sensitivities of the components the outputs read. The samples are
        // independent chains, which the processor overlaps.
        let ns = taus.len();
        debug_assert!(ns <= MAX_BLOCK);
        for (s, &tau) in taus.iter().enumerate() {
            let last = s + 1 == ns;
            let ms = if last {
                terms
            } else {
                series_terms(&self.limits, rho * tau)
            };
            states[s] = if last || self.all_observed {
                horner::<NX, W, false>(&self.z, &u[..ms], tau, &self.observed)
            } else {
                horner::<NX, W, true>(&self.z, &u[..ms], tau, &self.observed)
            };
            if last {
                self.z = states[s];
            }
        }
        self.u = u;
    }

    /// The constant term `g = [B u + c; dB/dd u + dc/dd]` for the input `u`.
    #[inline(always)]
    fn constant(&self, u: &[f64]) -> State<NX, W> {
        let (bc, wb) = (self.form.bc.as_chunks::<W>().0, self.form.nu + 1);
        core::array::from_fn(|i| {
            let mut g = bc[i * wb + wb - 1];
            for (q, &uq) in u.iter().enumerate() {
                add_scaled(&mut g, uq, &bc[i * wb + q]);
            }
            g
        })
    }
}

/// Outputs `y` and their sensitivities `dy` (`[output][direction]`) at `z` with input
/// `u`.
#[inline(always)]
fn outputs<const NX: usize, const W: usize>(
    form: &AffineForm,
    z: &State<NX, W>,
    u: &[f64],
    y: &mut [f64],
    dy: &mut [f64],
) {
    let nd = form.nd;
    let wc = NX + form.nu + 1;
    let cde = form.cde.as_chunks::<W>().0;
    for c in 0..form.ny {
        if !form.measured[c] {
            y[c] = f64::NAN;
            continue;
        }
        let mut acc = [0.0; W];
        for (i, &ci) in form.c[c * NX..(c + 1) * NX].iter().enumerate() {
            if ci != 0.0 {
                add_scaled(&mut acc, ci, &z[i]);
            }
        }
        for &(_, k) in form.cde_nz.iter().filter(|(cc, _)| *cc == c) {
            let v = match k {
                k if k < NX => z[k][0],
                k if k < wc - 1 => u[k - NX],
                _ => 1.0,
            };
            add_scaled(&mut acc, v, &cde[c * wc + k]);
        }
        y[c] = acc[0];
        // Element by element over the fixed lane count (a short copy of run-time length
        // would be a call to memcpy per sample).
        let out = &mut dy[c * nd..(c + 1) * nd];
        for d in 0..W - 1 {
            if d < nd {
                out[d] = acc[1 + d];
            }
        }
    }
}

/// [`crate::sim::simulate_with_inputs`] for an affine model: the exact solution at the
/// sample times `t` (see the module documentation) written into `sim`; `Ok(false)` (nothing
/// written) for a model the exact simulator is not compiled for. `max_steps` bounds the
/// number of blocks (a wildly unstable trial is an error, not a hang).
#[allow(clippy::too_many_arguments)]
pub(crate) fn simulate<M: OeModel + ?Sized>(
    model: &M,
    d: &Dims,
    t: &[f64],
    table: &InputTable,
    p: &[f64],
    x0: &[f64],
    dirs: &[Direction],
    measured: &[bool],
    max_steps: u64,
    sim: &mut Simulation,
) -> Result<bool> {
    let Some(form) = AffineForm::new(model, d, p, dirs) else {
        return Ok(false);
    };
    let form = form.restrict(measured);
    if !form.is_finite() {
        return Err(not_finite(t[0]));
    }
    pulp::Arch::new().dispatch(Run {
        form: &form,
        t,
        table,
        x0,
        dirs,
        max_steps,
        sim,
    })?;
    Ok(true)
}

/// The arguments of [`run`], dispatched to an instruction set.
struct Run<'a> {
    form: &'a AffineForm,
    t: &'a [f64],
    table: &'a InputTable,
    x0: &'a [f64],
    dirs: &'a [Direction],
    max_steps: u64,
    sim: &'a mut Simulation,
}

/// `run::<NX, W>` for the form's state count and lane width.
macro_rules! dispatch_sizes {
    ($args:expr, [$($nx:literal),+]) => {
        match ($args.form.nx, $args.form.width) {
            $(
                ($nx, 4) => run::<$nx, 4>($args),
                ($nx, 8) => run::<$nx, 8>($args),
                ($nx, 12) => run::<$nx, 12>($args),
                ($nx, _) => run::<$nx, 16>($args),
            )+
            _ => unreachable!("AffineForm::new refuses more than MAX_STATES states"),
        }
    };
}

impl pulp::WithSimd for Run<'_> {
    type Output = Result<()>;

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) -> Result<()> {
        dispatch_sizes!(self, [0, 1, 2, 3, 4, 5, 6])
    }
}

#[inline(always)]
fn run<const NX: usize, const W: usize>(args: Run<'_>) -> Result<()> {
    let Run {
        form,
        t,
        table,
        x0,
        dirs,
        max_steps,
        sim,
    } = args;
    let n = t.len();
    let mut prop = Propagator::<NX, W>::new(form, x0, dirs);
    let mut states = [[[0.0; W]; NX]; MAX_BLOCK];
    let mut g = [[0.0; W]; NX];
    let mut g_seg = usize::MAX;
    let (mut now, mut k, mut blocks) = (t[0], 0usize, 0u64);
    let mut taus = Vec::new();
    // Blocks of constant input no longer than 1 / rho; the samples inside come out of the
    // block's series.
    // Time only moves forward: the segment and the block's end are found by scanning on
    // from where they were (a few steps), not by searching the whole table.
    // Each block spans at most 1 / rho: a trial whose fastest mode needs more blocks than
    // the budget over the data's span fails now, with the error it would reach after the
    // budget's worth of blocks (a wildly unstable trial, or a start from data with a spike,
    // must not spend minutes finding that out).
    let span = t[n - 1] - t[0];
    if form.rho * span > max_steps as f64 {
        return Err(Error::Core(auv_core::Error::TooManySteps {
            t_secs: t[0],
            max_steps,
        }));
    }
    let mut seg = table.segment(now);
    while k < n {
        while table.starts.get(seg + 1).is_some_and(|&s| s <= now) {
            seg += 1;
        }
        let brk = table.starts.get(seg + 1).copied().unwrap_or(f64::INFINITY);
        let reach = brk.min(now + 1.0 / form.rho);
        let mut end = k;
        while end < n.min(k + MAX_BLOCK) && t[end] <= reach {
            end += 1;
        }
        if g_seg != seg {
            g = prop.constant(table.inputs(seg));
            g_seg = seg;
        }
        taus.clear();
        if end > k {
            taus.extend(t[k..end].iter().map(|&tk| tk - now));
        } else {
            taus.push(reach - now);
        }
        prop.advance(&g, &taus, &mut states);
        for (i, z) in states[..end - k].iter().enumerate() {
            // A sample at the break has the next segment's input.
            let s = if t[k + i] >= brk { seg + 1 } else { seg };
            write_sample(form, sim, k + i, table.inputs(s), z)?;
        }
        (now, k) = if end > k {
            (t[end - 1], end)
        } else {
            (reach, k)
        };
        blocks += 1;
        if blocks > max_steps {
            return Err(Error::Core(auv_core::Error::TooManySteps {
                t_secs: now,
                max_steps,
            }));
        }
    }
    sim.rhs_evals = prop.products;
    Ok(())
}

/// Sample `k` of `sim` (state, outputs and their sensitivities) from the state `z` with the
/// input `u`; an error at a state that is not finite.
#[inline(always)]
fn write_sample<const NX: usize, const W: usize>(
    form: &AffineForm,
    sim: &mut Simulation,
    k: usize,
    u: &[f64],
    z: &State<NX, W>,
) -> Result<()> {
    let (ny, nd, nxm) = (form.ny, form.nd, form.nx_model);
    let x = &mut sim.x[k * nxm..(k + 1) * nxm];
    let mut finite = true;
    if NX < nxm {
        // States left out of the propagation ([`AffineForm::restrict`]).
        x.fill(f64::NAN);
    }
    for i in 0..NX {
        x[form.keep[i]] = z[i][0];
        finite &= z[i][0].is_finite();
    }
    if !finite {
        return Err(not_finite(sim.t[k]));
    }
    outputs(
        form,
        z,
        u,
        &mut sim.y[k * ny..(k + 1) * ny],
        &mut sim.dy[k * ny * nd..(k + 1) * ny * nd],
    );
    Ok(())
}

fn not_finite(t_secs: f64) -> Error {
    Error::Core(auv_core::Error::NonFiniteState { t_secs })
}
