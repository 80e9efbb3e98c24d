//! Several simulations in SIMD lanes: [`Lanes<N>`] holds one `f64` per simulated member and
//! implements [`Real`] lane by lane, so a model written over [`Real`] advances `N` members with
//! one evaluation.
//!
//! Every lane computes exactly what the scalar `f64` run of its member computes, bit for bit:
//! arithmetic is the plain per-lane IEEE operation in the scalar order (no fused multiply-add;
//! Rust never contracts `a * b + c`), sines, cosines, square roots and the other functions
//! call the same `libm` function per lane as `f64` does, and value-dependent choices
//! ([`Real::select`], [`Real::clamp_re`], ...) are taken lane by lane.
//!
//! The value of several lanes has no single meaning: [`Real::re`] and comparisons
//! (`PartialOrd`) panic unless all lanes agree, so a model branch that was not written as a
//! lane-wise choice fails loudly instead of giving one lane's branch to all.

use core::ops::{Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Sub, SubAssign};
use num_traits::{One, Zero};

use crate::real::{Cmp, Real};

mod atan2;
mod exp;
mod sincos;

/// `N` values, one per simulated member (lane). `repr(transparent)`: a vector of `Lanes` is
/// laid out as `N` consecutive `f64` per component (see the [`OdeState`] impl).
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(transparent)]
pub struct Lanes<const N: usize>(pub [f64; N]);

impl<const N: usize> Lanes<N> {
    /// All lanes `x`.
    #[inline(always)]
    pub const fn splat(x: f64) -> Self {
        Self([x; N])
    }

    /// `f` applied to each lane.
    #[inline(always)]
    pub fn map(self, f: impl Fn(f64) -> f64) -> Self {
        let mut o = self.0;
        for l in 0..N {
            o[l] = f(self.0[l]);
        }
        Self(o)
    }

    /// `f` applied to each pair of lanes.
    #[inline(always)]
    pub fn zip(self, b: Self, f: impl Fn(f64, f64) -> f64) -> Self {
        let mut o = self.0;
        for l in 0..N {
            o[l] = f(self.0[l], b.0[l]);
        }
        Self(o)
    }

    /// Lane 0 when all lanes hold the same bits (the value of a group of equal members).
    ///
    /// # Panics
    /// When lanes differ: a scalar value of differing lanes would be one lane's.
    #[inline]
    fn common(self) -> f64 {
        let v = self.0[0];
        assert!(
            self.0.iter().all(|x| x.to_bits() == v.to_bits()),
            "lane-dependent value used as one scalar (write the choice with Real::select)"
        );
        v
    }
}

/// A state of `N` lanes is `NX * N` components for the integrators, component-major (lane `l`
/// of component `m` at `m * N + l`): their updates are component by component, so each lane
/// gets the operations its scalar run gets.
impl<const NX: usize, const N: usize> crate::system::OdeState for nalgebra::SVector<Lanes<N>, NX> {
    #[inline(always)]
    fn as_slice(&self) -> &[f64] {
        let s: &[Lanes<N>] = nalgebra::Matrix::as_slice(self);
        // SAFETY: `Lanes<N>` is `repr(transparent)` over `[f64; N]`, so `NX` contiguous
        // `Lanes<N>` are `NX * N` contiguous, aligned `f64`; the borrow is the same.
        #[allow(unsafe_code)]
        unsafe {
            core::slice::from_raw_parts(s.as_ptr().cast::<f64>(), NX * N)
        }
    }
    #[inline(always)]
    fn as_mut_slice(&mut self) -> &mut [f64] {
        let s: &mut [Lanes<N>] = nalgebra::Matrix::as_mut_slice(self);
        // SAFETY: as in `as_slice`; the unique borrow is passed on.
        #[allow(unsafe_code)]
        unsafe {
            core::slice::from_raw_parts_mut(s.as_mut_ptr().cast::<f64>(), NX * N)
        }
    }
}

impl<const N: usize> PartialOrd for Lanes<N> {
    /// The ordering all lanes agree on.
    ///
    /// # Panics
    /// When lanes order differently (a branch on it would be one lane's branch).
    fn partial_cmp(&self, other: &Self) -> Option<core::cmp::Ordering> {
        let o = self.0[0].partial_cmp(&other.0[0]);
        for l in 1..N {
            assert!(
                self.0[l].partial_cmp(&other.0[l]) == o,
                "lane-dependent comparison (write the choice with Real::select)"
            );
        }
        o
    }
}

impl<const N: usize> Zero for Lanes<N> {
    #[inline(always)]
    fn zero() -> Self {
        Self::splat(0.0)
    }
    fn is_zero(&self) -> bool {
        self.0.iter().all(|x| *x == 0.0)
    }
}

impl<const N: usize> One for Lanes<N> {
    #[inline(always)]
    fn one() -> Self {
        Self::splat(1.0)
    }
}

/// `Lanes op Lanes`, `Lanes op f64` (the constant in every lane) and `Lanes op= Lanes`, as
/// loops over the lanes.
macro_rules! lane_ops {
    ($tr:ident, $f:ident, $tra:ident, $fa:ident, $op:tt) => {
        impl<const N: usize> $tr for Lanes<N> {
            type Output = Self;
            #[inline(always)]
            fn $f(self, b: Self) -> Self {
                let mut o = self.0;
                for l in 0..N {
                    o[l] = self.0[l] $op b.0[l];
                }
                Self(o)
            }
        }
        impl<const N: usize> $tr<f64> for Lanes<N> {
            type Output = Self;
            #[inline(always)]
            fn $f(self, b: f64) -> Self {
                let mut o = self.0;
                for l in 0..N {
                    o[l] = self.0[l] $op b;
                }
                Self(o)
            }
        }
        impl<const N: usize> $tra for Lanes<N> {
            #[inline(always)]
            fn $fa(&mut self, b: Self) {
                *self = *self $op b;
            }
        }
    };
}

lane_ops!(Add, add, AddAssign, add_assign, +);
lane_ops!(Sub, sub, SubAssign, sub_assign, -);
lane_ops!(Mul, mul, MulAssign, mul_assign, *);
lane_ops!(Div, div, DivAssign, div_assign, /);

impl<const N: usize> Neg for Lanes<N> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        let mut o = self.0;
        for l in 0..N {
            o[l] = -self.0[l];
        }
        Self(o)
    }
}

impl<const N: usize> Real for Lanes<N> {
    type Coef = Self;

    #[inline(always)]
    fn from_f64(x: f64) -> Self {
        Self::splat(x)
    }
    /// The common value of all lanes.
    ///
    /// # Panics
    /// When lanes differ.
    #[inline]
    fn re(self) -> f64 {
        self.common()
    }
    // The functions: the `f64` implementation's `libm` call in each lane.
    #[inline(always)]
    fn sin(self) -> Self {
        self.map(<f64 as Real>::sin)
    }
    #[inline(always)]
    fn cos(self) -> Self {
        self.map(<f64 as Real>::cos)
    }
    #[inline(always)]
    fn tan(self) -> Self {
        self.map(<f64 as Real>::tan)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        self.map(<f64 as Real>::sqrt)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        self.map(<f64 as Real>::abs)
    }
    #[inline(always)]
    fn exp(self) -> Self {
        Self(exp::exp(self.0))
    }
    #[inline(always)]
    fn ln(self) -> Self {
        self.map(<f64 as Real>::ln)
    }
    #[inline(always)]
    fn tanh(self) -> Self {
        self.map(<f64 as Real>::tanh)
    }
    #[inline(always)]
    fn atan2(self, x: Self) -> Self {
        Self(atan2::atan2(self.0, x.0))
    }
    #[inline(always)]
    fn asin(self) -> Self {
        self.map(<f64 as Real>::asin)
    }
    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        // `libm::sincos` per lane, its polynomials for all lanes at once.
        let (s, c) = sincos::sin_cos(self.0);
        (Self(s), Self(c))
    }
    #[inline(always)]
    fn sq_signed(self) -> Self {
        self * self.abs()
    }
    #[inline(always)]
    fn clamp_re(self, lo: f64, hi: f64) -> Self {
        // `if x < lo { lo } else if x > hi { hi } else { x }` (the f64 default, NaN kept)
        // as two selects, which vectorise.
        self.map(|x| {
            let below_hi = if x > hi { hi } else { x };
            if x < lo { lo } else { below_hi }
        })
    }

    #[inline(always)]
    fn mul_coef(self, c: Self) -> Self {
        self * c
    }
    #[inline(always)]
    fn coef(x: f64) -> Self {
        Self::splat(x)
    }
    #[inline(always)]
    fn from_coef(c: Self) -> Self {
        c
    }
    /// Both branches evaluated, each lane taking the one its scalar run takes.
    #[inline(always)]
    fn select<const K: usize>(
        self,
        cmp: Cmp,
        rhs: f64,
        then: impl FnOnce() -> [Self; K],
        otherwise: impl FnOnce() -> [Self; K],
    ) -> [Self; K] {
        let (a, mut o) = (then(), otherwise());
        for l in 0..N {
            if cmp.test(self.0[l], rhs) {
                for k in 0..K {
                    o[k].0[l] = a[k].0[l];
                }
            }
        }
        o
    }
    #[inline(always)]
    fn select_coef<const K: usize>(
        self,
        cmp: Cmp,
        rhs: f64,
        then: &[f64; K],
        otherwise: &[f64; K],
    ) -> [Self; K] {
        let mut o = [Self::splat(0.0); K];
        for l in 0..N {
            let c = if cmp.test(self.0[l], rhs) {
                then
            } else {
                otherwise
            };
            for k in 0..K {
                o[k].0[l] = c[k];
            }
        }
        o
    }
    #[inline(always)]
    fn coef_from_re2<const K: usize>(
        self,
        other: Self,
        f: impl Fn(f64, f64) -> [f64; K],
    ) -> [Self; K] {
        let mut o = [Self::splat(0.0); K];
        for l in 0..N {
            let c = f(self.0[l], other.0[l]);
            for k in 0..K {
                o[k].0[l] = c[k];
            }
        }
        o
    }
}

/// Member `l` of a vector of lanes.
#[inline(always)]
pub fn extract<const N: usize, const K: usize>(a: &[Lanes<N>; K], l: usize) -> [f64; K] {
    core::array::from_fn(|k| a[k].0[l])
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A small deterministic stream in `[-1, 1)` (xorshift64).
    struct Stream(u64);
    impl Stream {
        fn next(&mut self) -> f64 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            (self.0 >> 11) as f64 / (1u64 << 52) as f64 - 1.0
        }
    }

    /// Every operation and function of four lanes against the `f64` one of each lane, bit
    /// for bit, over random arguments and the special values (zeros of both signs,
    /// infinities, NaN).
    #[test]
    fn every_lane_is_its_scalar() {
        type L = Lanes<4>;
        let mut st = Stream(0x9e37_79b9_7f4a_7c15);
        let special = [
            0.0,
            -0.0,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            1e-310,
        ];
        let eq = |a: L, b: [f64; 4], what: &str| {
            for l in 0..4 {
                assert_eq!(a.0[l].to_bits(), b[l].to_bits(), "{what} lane {l}");
            }
        };
        for round in 0..200 {
            let mut v = [0.0; 8];
            for x in &mut v {
                *x = st.next() * 10.0;
            }
            if round < special.len() {
                v[round % 8] = special[round];
                v[4 + (round + 1) % 4] = special[(round + 2) % special.len()];
            }
            let (a, b) = (L::new4(&v[..4]), L::new4(&v[4..]));
            let av = a.0;
            let bv = b.0;
            let per = |f: &dyn Fn(f64, f64) -> f64| -> [f64; 4] {
                core::array::from_fn(|l| f(av[l], bv[l]))
            };
            let per1 = |f: &dyn Fn(f64) -> f64| -> [f64; 4] { core::array::from_fn(|l| f(av[l])) };
            eq(a + b, per(&|x, y| x + y), "+");
            eq(a - b, per(&|x, y| x - y), "-");
            eq(a * b, per(&|x, y| x * y), "*");
            eq(a / b, per(&|x, y| x / y), "/");
            eq(a * 0.7, per1(&|x| x * 0.7), "* f64");
            eq(a + 0.7, per1(&|x| x + 0.7), "+ f64");
            eq(a - 0.7, per1(&|x| x - 0.7), "- f64");
            eq(a / 0.7, per1(&|x| x / 0.7), "/ f64");
            eq(-a, per1(&|x| -x), "neg");
            eq(a.sin(), per1(&<f64 as Real>::sin), "sin");
            eq(a.cos(), per1(&<f64 as Real>::cos), "cos");
            eq(a.tan(), per1(&<f64 as Real>::tan), "tan");
            eq(a.sqrt(), per1(&<f64 as Real>::sqrt), "sqrt");
            eq(a.abs(), per1(&<f64 as Real>::abs), "abs");
            eq(a.exp(), per1(&<f64 as Real>::exp), "exp");
            eq(a.ln(), per1(&<f64 as Real>::ln), "ln");
            eq(a.tanh(), per1(&<f64 as Real>::tanh), "tanh");
            eq(a.asin(), per1(&<f64 as Real>::asin), "asin");
            eq(a.atan2(b), per(&<f64 as Real>::atan2), "atan2");
            eq(a.sq_signed(), per1(&<f64 as Real>::sq_signed), "sq_signed");
            eq(
                a.clamp_re(-3.0, 2.0),
                per1(&|x| x.clamp_re(-3.0, 2.0)),
                "clamp",
            );
            let (s, c) = a.sin_cos();
            eq(s, per1(&|x| Real::sin_cos(x).0), "sin_cos.0");
            eq(c, per1(&|x| Real::sin_cos(x).1), "sin_cos.1");
            for cmp in [Cmp::Gt, Cmp::Le] {
                let [p, q] = a.select(cmp, 0.5, || [a * 2.0, b], || [b, a + 1.0]);
                eq(
                    p,
                    per(&|x, y| x.select(cmp, 0.5, || [x * 2.0], || [y])[0]),
                    "select 0",
                );
                eq(
                    q,
                    per(&|x, y| x.select(cmp, 0.5, || [y], || [x + 1.0])[0]),
                    "select 1",
                );
                let k = a.select_coef(cmp, 0.5, &[1.0, 2.0], &[3.0, 4.0]);
                for j in 0..2 {
                    let want = per1(&|x| x.select_coef(cmp, 0.5, &[1.0, 2.0], &[3.0, 4.0])[j]);
                    eq(k[j], want, "select_coef");
                }
            }
            let k = a.coef_from_re2(b, |x, y| [x - y, x * y]);
            eq(k[0], per(&|x, y| x - y), "coef_from_re2 0");
            eq(k[1], per(&|x, y| x * y), "coef_from_re2 1");
            eq(a.mul_coef(b), per(&|x, y| x.mul_coef(y)), "mul_coef");
        }
    }

    /// A branch on differing lanes is refused.
    #[test]
    #[should_panic(expected = "lane-dependent")]
    fn differing_lanes_have_no_scalar_value() {
        let _ = Lanes([1.0, 2.0]).re();
    }

    /// Equal lanes have their common value and ordering.
    #[test]
    fn equal_lanes_have_their_value() {
        let a = Lanes([1.5; 3]);
        assert_eq!(a.re(), 1.5);
        assert!(a < Lanes([2.0, 3.0, 4.0]));
    }

    impl Lanes<4> {
        fn new4(v: &[f64]) -> Self {
            Self([v[0], v[1], v[2], v[3]])
        }
    }
}
