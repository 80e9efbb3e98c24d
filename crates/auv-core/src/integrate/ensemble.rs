//! Fixed-step classical RK4 of a group of simulations in SIMD lanes ([`Lanes`]): one model
//! evaluation advances every member, each lane computing bit for bit what the scalar
//! [`super::Rk4`] computes for its member (the same operations in the same order).
//!
//! [`rk4_step`] steps one group of lanes; [`rk4_members`] integrates any number of members
//! in groups of lanes whose width is chosen at run time (AVX2 when present, see [`Width`]).

use nalgebra::SVector;

use super::tableau::RK4;
use crate::lanes::Lanes;
use crate::system::Dynamics;

/// `out = x + ha k`, lane by lane, with the scalar RK4's operand order.
#[inline(always)]
fn axpy<const NX: usize, const L: usize>(
    x: &SVector<Lanes<L>, NX>,
    ha: f64,
    k: &SVector<Lanes<L>, NX>,
    out: &mut SVector<Lanes<L>, NX>,
) {
    for m in 0..NX {
        for l in 0..L {
            out[m].0[l] = x[m].0[l] + ha * k[m].0[l];
        }
    }
}

/// One classical RK4 step of size `h_secs` for every lane of `x`, with the input `u` held
/// over the step; returns the lanes (bit `l` for lane `l`) whose new state is not finite.
///
/// Lane `l` of the result is bit for bit [`super::Rk4`]'s step of member `l` alone (the
/// stage states `x + (h a_i) k_{i-1}`, then `x + (h b_0) k_0 + ... + (h b_3) k_3` summed in
/// stage order), for a time-invariant model ([`Dynamics`]) without a projection.
#[inline(always)]
pub fn rk4_step<M, const NX: usize, const NU: usize, const L: usize>(
    model: &M,
    x: &mut SVector<Lanes<L>, NX>,
    u: &SVector<Lanes<L>, NU>,
    h_secs: f64,
) -> u64
where
    M: Dynamics<NX, NU>,
{
    const { assert!(L <= 64, "at most 64 lanes (one bit each)") };
    let tab = &RK4;
    let h = h_secs;
    let mut tmp = *x;
    let k0 = model.f(x, u);
    axpy(x, h * tab.a[1][0], &k0, &mut tmp);
    let k1 = model.f(&tmp, u);
    axpy(x, h * tab.a[2][1], &k1, &mut tmp);
    let k2 = model.f(&tmp, u);
    axpy(x, h * tab.a[3][2], &k2, &mut tmp);
    let k3 = model.f(&tmp, u);
    let hw: [f64; 4] = core::array::from_fn(|j| h * tab.b[j]);
    let ks = [&k0, &k1, &k2, &k3];
    // As the scalar step: `v - v` is +0 for a finite `v` and NaN otherwise.
    let mut nonfinite = [0u64; L];
    for m in 0..NX {
        for l in 0..L {
            let mut v = x[m].0[l];
            for j in 0..4 {
                v += hw[j] * ks[j][m].0[l];
            }
            x[m].0[l] = v;
            #[allow(clippy::eq_op)]
            let zero_if_finite = v - v;
            nonfinite[l] |= zero_if_finite.to_bits();
        }
    }
    let mut bad = 0u64;
    for l in 0..L {
        bad |= u64::from(nonfinite[l] != 0) << l;
    }
    bad
}

/// Lane width of the code [`rk4_members`] ran.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Width {
    /// Portable code, [`PORTABLE_LANES`] lanes (the compiler's baseline instructions).
    Portable,
    /// 4 lanes compiled for AVX2 (x86-64 with `std`, detected at run time; no FMA).
    Avx2,
    /// 8 lanes compiled for AVX-512F (x86-64 with `std`, detected at run time; no FMA).
    Avx512,
}

impl Width {
    /// Members per group.
    pub const fn lanes(self) -> usize {
        match self {
            Width::Portable => PORTABLE_LANES,
            Width::Avx2 => 4,
            Width::Avx512 => 8,
        }
    }

    /// The code to run on this processor: AVX2 when it has it, else the portable code.
    /// AVX-512F is not chosen: on the development machine its 8 lanes ran the plain model at
    /// less than half the rate of AVX2's 4 and REMUS at the same rate (`ensemble_speed`
    /// example); [`Width::avx512_available`] tells whether it can be asked for.
    pub fn detect() -> Self {
        #[cfg(all(feature = "std", target_arch = "x86_64"))]
        {
            if std::is_x86_feature_detected!("avx2") {
                return Width::Avx2;
            }
        }
        Width::Portable
    }
}

impl Width {
    /// True when this processor runs [`Width::Avx512`].
    pub fn avx512_available() -> bool {
        #[cfg(all(feature = "std", target_arch = "x86_64"))]
        {
            std::is_x86_feature_detected!("avx512f")
        }
        #[cfg(not(all(feature = "std", target_arch = "x86_64")))]
        {
            false
        }
    }
}

/// Lanes of the portable code.
pub const PORTABLE_LANES: usize = 4;

/// Integrates each member `xs[i]` over `steps` RK4 steps of `h_secs` from `(model, xs[i])`,
/// with input `input(i, s)` over step `s`, in groups of `width.lanes()` members (the last
/// group padded with copies of its last member, whose results are dropped).
///
/// `failed[i]` becomes `Some(s)` when step `s` of member `i` gave a non-finite state (the
/// member stops there, as the scalar integrator returns its error; `xs[i]` is that state),
/// else `None`. Every member's result is bit for bit that of [`super::Rk4`] stepping it alone,
/// whatever the width.
///
/// # Panics
/// When `failed` is shorter than `xs`, or `width` is not available on this processor (use
/// [`Width::detect`] or [`Width::Portable`]).
pub fn rk4_members<M, F, const NX: usize, const NU: usize>(
    width: Width,
    model: &M,
    xs: &mut [SVector<f64, NX>],
    input: F,
    h_secs: f64,
    steps: u64,
    failed: &mut [Option<u64>],
) where
    M: Dynamics<NX, NU>,
    F: Fn(usize, u64) -> SVector<f64, NU>,
{
    assert!(failed.len() >= xs.len(), "one failure slot per member");
    match width {
        Width::Portable => {
            groups::<M, F, NX, NU, PORTABLE_LANES>(model, xs, &input, h_secs, steps, failed)
        }
        #[cfg(all(feature = "std", target_arch = "x86_64"))]
        Width::Avx2 => {
            assert!(std::is_x86_feature_detected!("avx2"), "AVX2 not available");
            // SAFETY: the processor has AVX2 (checked above).
            #[allow(unsafe_code)]
            unsafe {
                groups_avx2(model, xs, &input, h_secs, steps, failed)
            }
        }
        #[cfg(all(feature = "std", target_arch = "x86_64"))]
        Width::Avx512 => {
            assert!(
                std::is_x86_feature_detected!("avx512f"),
                "AVX-512F not available"
            );
            // SAFETY: the processor has AVX-512F (checked above).
            #[allow(unsafe_code)]
            unsafe {
                groups_avx512(model, xs, &input, h_secs, steps, failed)
            }
        }
        #[cfg(not(all(feature = "std", target_arch = "x86_64")))]
        _ => panic!("{width:?} is not available without std on x86-64"),
    }
}

/// [`groups`] at 4 lanes compiled with AVX2 (not FMA: no contraction is wanted, and Rust
/// makes none).
#[cfg(all(feature = "std", target_arch = "x86_64"))]
#[target_feature(enable = "avx2")]
fn groups_avx2<M, F, const NX: usize, const NU: usize>(
    model: &M,
    xs: &mut [SVector<f64, NX>],
    input: &F,
    h_secs: f64,
    steps: u64,
    failed: &mut [Option<u64>],
) where
    M: Dynamics<NX, NU>,
    F: Fn(usize, u64) -> SVector<f64, NU>,
{
    groups::<M, F, NX, NU, 4>(model, xs, input, h_secs, steps, failed)
}

/// [`groups`] at 8 lanes compiled with AVX-512F (not FMA).
#[cfg(all(feature = "std", target_arch = "x86_64"))]
#[target_feature(enable = "avx512f")]
fn groups_avx512<M, F, const NX: usize, const NU: usize>(
    model: &M,
    xs: &mut [SVector<f64, NX>],
    input: &F,
    h_secs: f64,
    steps: u64,
    failed: &mut [Option<u64>],
) where
    M: Dynamics<NX, NU>,
    F: Fn(usize, u64) -> SVector<f64, NU>,
{
    groups::<M, F, NX, NU, 8>(model, xs, input, h_secs, steps, failed)
}

/// The members in groups of `L` lanes.
#[inline(always)]
fn groups<M, F, const NX: usize, const NU: usize, const L: usize>(
    model: &M,
    xs: &mut [SVector<f64, NX>],
    input: &F,
    h_secs: f64,
    steps: u64,
    failed: &mut [Option<u64>],
) where
    M: Dynamics<NX, NU>,
    F: Fn(usize, u64) -> SVector<f64, NU>,
{
    for (g, (chunk, fail)) in xs.chunks_mut(L).zip(failed.chunks_mut(L)).enumerate() {
        let n = chunk.len();
        let first = g * L;
        // Lane `l` runs member `first + member(l)`: padding lanes repeat the last member.
        let member = |l: usize| l.min(n - 1);
        let mut x = SVector::<Lanes<L>, NX>::from_fn(|i, _| {
            Lanes(core::array::from_fn(|l| chunk[member(l)][i]))
        });
        fail[..n].iter_mut().for_each(|f| *f = None);
        let live = if n == 64 { u64::MAX } else { (1u64 << n) - 1 };
        let mut dead = 0u64;
        for s in 0..steps {
            let us: [SVector<f64, NU>; L] = core::array::from_fn(|l| input(first + member(l), s));
            let u =
                SVector::<Lanes<L>, NU>::from_fn(|i, _| Lanes(core::array::from_fn(|l| us[l][i])));
            let bad = rk4_step(model, &mut x, &u, h_secs) & live & !dead;
            if bad != 0 {
                for l in 0..n {
                    if bad >> l & 1 != 0 {
                        fail[l] = Some(s);
                        chunk[l] = SVector::from_fn(|i, _| x[i].0[l]);
                    }
                }
                dead |= bad;
                if dead == live {
                    break;
                }
            }
        }
        for l in 0..n {
            if dead >> l & 1 == 0 {
                chunk[l] = SVector::from_fn(|i, _| x[i].0[l]);
            }
        }
    }
}

#[cfg(all(test, feature = "std"))]
#[path = "ensemble_tests.rs"]
mod tests;
