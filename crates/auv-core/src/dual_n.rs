//! A dual number carrying `N` directional derivatives at once ([`DualN`]).
//!
//! `f(x + sum_l eps_l e_l) = f(x) + sum_l f'(x) eps_l e_l` with `e_l e_m = 0`: one evaluation
//! of a model on [`DualN<N>`] gives its value and `N` directional derivatives, where [`Dual`]
//! needs `N` evaluations. The value part and every transcendental (`sin`, `cos`, `sqrt`,
//! `exp`, ...) are computed once per evaluation instead of once per direction; the
//! derivative lanes are fixed-size arrays that the compiler vectorises.
//!
//! Each rule is [`Dual`]'s, lane by lane, with the same operations in the same order, so
//! lane `l` of a [`DualN`] result equals the [`Dual`] result in direction `l`. The value part
//! is [`Dual`]'s value part, bit for bit: a simulation's state is the same whether [`Dual`]
//! or [`DualN`] of any width carries its derivatives.
//! The only difference from [`Dual`]: a derivative divided by a value (`/ f64`, `sqrt`,
//! `ln`, `atan2`, `asin`) is multiplied by the reciprocal, computed once, instead of divided
//! lane by lane (a rounding difference of an ulp).
//!
//! [`Dual`]: crate::Dual

use crate::real::Real;
use core::ops::{Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Sub, SubAssign};
use num_traits::{One, Zero};

/// A dual number `re + sum_l eps[l] e_l` with `e_l e_m = 0`: a value and `N` directional
/// derivatives.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DualN<const N: usize> {
    /// Value.
    pub re: f64,
    /// Directional derivatives, one per lane.
    pub eps: [f64; N],
}

impl<const N: usize> DualN<N> {
    /// A dual number with value `re` and derivatives `eps`.
    #[inline(always)]
    pub const fn new(re: f64, eps: [f64; N]) -> Self {
        Self { re, eps }
    }
    /// A constant: every derivative zero.
    #[inline(always)]
    pub const fn cst(re: f64) -> Self {
        Self { re, eps: [0.0; N] }
    }
    /// The independent variable of lane `lane`: derivative one there, zero elsewhere.
    #[inline(always)]
    pub fn var(re: f64, lane: usize) -> Self {
        let mut eps = [0.0; N];
        eps[lane] = 1.0;
        Self { re, eps }
    }
    /// `(re, eps * k)`: the chain rule's scaling of every lane by `f'(x) = k`.
    #[inline(always)]
    fn chain(self, re: f64, k: f64) -> Self {
        let mut eps = self.eps;
        for e in &mut eps {
            *e *= k;
        }
        Self { re, eps }
    }
}

impl<const N: usize> Default for DualN<N> {
    #[inline(always)]
    fn default() -> Self {
        Self::cst(0.0)
    }
}

impl<const N: usize> PartialOrd for DualN<N> {
    #[inline(always)]
    fn partial_cmp(&self, other: &Self) -> Option<core::cmp::Ordering> {
        self.re.partial_cmp(&other.re)
    }
}

impl<const N: usize> Zero for DualN<N> {
    #[inline(always)]
    fn zero() -> Self {
        Self::cst(0.0)
    }
    fn is_zero(&self) -> bool {
        self.re == 0.0 && self.eps.iter().all(|&e| e == 0.0)
    }
}

impl<const N: usize> One for DualN<N> {
    #[inline(always)]
    fn one() -> Self {
        Self::cst(1.0)
    }
}

impl<const N: usize> Add for DualN<N> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        let mut eps = self.eps;
        for l in 0..N {
            eps[l] += o.eps[l];
        }
        Self::new(self.re + o.re, eps)
    }
}
impl<const N: usize> Sub for DualN<N> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        let mut eps = self.eps;
        for l in 0..N {
            eps[l] -= o.eps[l];
        }
        Self::new(self.re - o.re, eps)
    }
}
impl<const N: usize> Mul for DualN<N> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        let mut eps = [0.0; N];
        for l in 0..N {
            eps[l] = self.re * o.eps[l] + self.eps[l] * o.re;
        }
        Self::new(self.re * o.re, eps)
    }
}
impl<const N: usize> Div for DualN<N> {
    type Output = Self;
    #[inline(always)]
    fn div(self, o: Self) -> Self {
        let inv = 1.0 / o.re;
        let mut eps = [0.0; N];
        for l in 0..N {
            eps[l] = (self.eps[l] * o.re - self.re * o.eps[l]) * inv * inv;
        }
        Self::new(self.re * inv, eps)
    }
}
impl<const N: usize> Neg for DualN<N> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        let mut eps = self.eps;
        for e in &mut eps {
            *e = -*e;
        }
        Self::new(-self.re, eps)
    }
}
impl<const N: usize> Add<f64> for DualN<N> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: f64) -> Self {
        Self::new(self.re + o, self.eps)
    }
}
impl<const N: usize> Sub<f64> for DualN<N> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: f64) -> Self {
        Self::new(self.re - o, self.eps)
    }
}
impl<const N: usize> Mul<f64> for DualN<N> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, o: f64) -> Self {
        self.chain(self.re * o, o)
    }
}
impl<const N: usize> Div<f64> for DualN<N> {
    type Output = Self;
    #[inline(always)]
    fn div(self, o: f64) -> Self {
        self.chain(self.re / o, 1.0 / o)
    }
}
impl<const N: usize> AddAssign for DualN<N> {
    #[inline(always)]
    fn add_assign(&mut self, o: Self) {
        *self = *self + o;
    }
}
impl<const N: usize> SubAssign for DualN<N> {
    #[inline(always)]
    fn sub_assign(&mut self, o: Self) {
        *self = *self - o;
    }
}
impl<const N: usize> MulAssign for DualN<N> {
    #[inline(always)]
    fn mul_assign(&mut self, o: Self) {
        *self = *self * o;
    }
}
impl<const N: usize> DivAssign for DualN<N> {
    #[inline(always)]
    fn div_assign(&mut self, o: Self) {
        *self = *self / o;
    }
}

impl<const N: usize> Real for DualN<N> {
    crate::real::scalar_coef_items!();
    #[inline(always)]
    fn from_f64(x: f64) -> Self {
        Self::cst(x)
    }
    #[inline(always)]
    fn re(self) -> f64 {
        self.re
    }
    #[inline]
    fn sin(self) -> Self {
        self.chain(libm::sin(self.re), libm::cos(self.re))
    }
    #[inline]
    fn cos(self) -> Self {
        self.chain(libm::cos(self.re), -libm::sin(self.re))
    }
    #[inline]
    fn tan(self) -> Self {
        let t = libm::tan(self.re);
        self.chain(t, 1.0 + t * t)
    }
    #[inline]
    fn sqrt(self) -> Self {
        let s = libm::sqrt(self.re);
        if s > 0.0 {
            self.chain(s, 1.0 / (2.0 * s))
        } else {
            Self::cst(s)
        }
    }
    #[inline]
    fn abs(self) -> Self {
        if self.re > 0.0 {
            self
        } else if self.re < 0.0 {
            -self
        } else {
            Self::cst(0.0)
        }
    }
    #[inline]
    fn exp(self) -> Self {
        let e = libm::exp(self.re);
        self.chain(e, e)
    }
    #[inline]
    fn ln(self) -> Self {
        self.chain(libm::log(self.re), 1.0 / self.re)
    }
    #[inline]
    fn tanh(self) -> Self {
        let t = libm::tanh(self.re);
        self.chain(t, 1.0 - t * t)
    }
    #[inline]
    fn atan2(self, x: Self) -> Self {
        let r2 = self.re * self.re + x.re * x.re;
        let mut eps = [0.0; N];
        if r2 > 0.0 {
            let inv = 1.0 / r2;
            for l in 0..N {
                eps[l] = (x.re * self.eps[l] - self.re * x.eps[l]) * inv;
            }
        }
        Self::new(libm::atan2(self.re, x.re), eps)
    }
    #[inline]
    fn asin(self) -> Self {
        let c = libm::sqrt(1.0 - self.re * self.re);
        self.chain(libm::asin(self.re), 1.0 / c)
    }
    #[inline]
    fn sin_cos(self) -> (Self, Self) {
        let (s, c) = libm::sincos(self.re);
        (self.chain(s, c), self.chain(c, -s))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Dual;

    const N: usize = 5;

    /// A small deterministic stream in `[-1, 1)` (xorshift64).
    struct Stream(u64);
    impl Stream {
        fn next(&mut self) -> f64 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            (self.0 >> 11) as f64 / (1u64 << 52) as f64 - 1.0
        }
        fn dual(&mut self, re: f64) -> DualN<N> {
            DualN::new(re, core::array::from_fn(|_| self.next()))
        }
    }

    fn lane(x: DualN<N>, l: usize) -> Dual {
        Dual::new(x.re, x.eps[l])
    }

    /// `a` against the per-lane [`Dual`] results `b(l)`: the value bit for bit, each lane to
    /// `tol` relative (1e-15 where the rule is written identically, a few ulp where a
    /// division became a multiplication by the reciprocal).
    fn check(what: &str, a: DualN<N>, b: impl Fn(usize) -> Dual, tol: f64) {
        for l in 0..N {
            let d = b(l);
            assert_eq!(
                a.re.to_bits(),
                d.re.to_bits(),
                "{what}: value {} vs {}",
                a.re,
                d.re
            );
            let scale = d.eps.abs().max(1e-300);
            assert!(
                (a.eps[l] - d.eps).abs() <= tol * scale,
                "{what} lane {l}: {} vs {}",
                a.eps[l],
                d.eps
            );
        }
    }

    /// Every binary operator and every [`Real`] rule, lane by lane, against [`Dual`] at
    /// random points (both signs, values away from the rules' singular points).
    #[test]
    fn every_rule_matches_dual_lane_by_lane() {
        let mut s = Stream(0x9e37_79b9_7f4a_7c15);
        for _ in 0..200 {
            let xr = 0.9 * s.next();
            let yr = 2.0 * s.next();
            let x = s.dual(xr);
            let y = s.dual(if yr.abs() < 0.05 { 0.5 } else { yr });
            let k = 3.0 * s.next() + 0.01;
            let (lx, ly) = (|l| lane(x, l), |l| lane(y, l));
            check("x + y", x + y, |l| lx(l) + ly(l), 0.0);
            check("x - y", x - y, |l| lx(l) - ly(l), 0.0);
            check("x * y", x * y, |l| lx(l) * ly(l), 0.0);
            check("x / y", x / y, |l| lx(l) / ly(l), 0.0);
            check("-x", -x, |l| -lx(l), 0.0);
            check("x + k", x + k, |l| lx(l) + k, 0.0);
            check("x - k", x - k, |l| lx(l) - k, 0.0);
            check("x * k", x * k, |l| lx(l) * k, 0.0);
            check("x / k", x / k, |l| lx(l) / k, 4e-16);
            let mut a = x;
            a += y;
            a -= y * 0.5;
            a *= y;
            a /= y + 3.0;
            let b = |l| {
                let mut d = lx(l);
                d += ly(l);
                d -= ly(l) * 0.5;
                d *= ly(l);
                d /= ly(l) + 3.0;
                d
            };
            check("assign ops", a, b, 0.0);
            check("sin", x.sin(), |l| lx(l).sin(), 0.0);
            check("cos", x.cos(), |l| lx(l).cos(), 0.0);
            check("tan", x.tan(), |l| lx(l).tan(), 0.0);
            let ax = x.abs();
            check("abs", ax, |l| lx(l).abs(), 0.0);
            check("sqrt", ax.sqrt(), |l| lx(l).abs().sqrt(), 4e-16);
            check("exp", x.exp(), |l| lx(l).exp(), 0.0);
            check("ln", ax.ln(), |l| lx(l).abs().ln(), 4e-16);
            check("tanh", x.tanh(), |l| lx(l).tanh(), 0.0);
            check("atan2", x.atan2(y), |l| lx(l).atan2(ly(l)), 4e-16);
            check("asin", x.asin(), |l| lx(l).asin(), 4e-16);
            let (sn, cs) = x.sin_cos();
            check("sin_cos.0", sn, |l| lx(l).sin_cos().0, 0.0);
            check("sin_cos.1", cs, |l| lx(l).sin_cos().1, 0.0);
            check("sq_signed", y.sq_signed(), |l| ly(l).sq_signed(), 0.0);
            check(
                "clamp_re",
                y.clamp_re(-0.5, 0.5),
                |l| ly(l).clamp_re(-0.5, 0.5),
                0.0,
            );
            assert_eq!(x < y, lx(0) < ly(0));
        }
    }

    /// Each rule's lanes against central differences of the `f64` function along the lane's
    /// direction: `d/dh f(x + h eps)` with step 1e-6 (truncation O(h^2 f''') ~ 1e-12, rounding
    /// ~ 1e-16 / 1e-6 = 1e-10 relative to |f|), so agreement to 1e-8.
    #[test]
    fn every_rule_matches_central_differences() {
        type F = fn(DualN<N>) -> DualN<N>;
        type G = fn(f64) -> f64;
        let cases: [(&str, F, G); 12] = [
            ("sin", |x| x.sin(), libm::sin),
            ("cos", |x| x.cos(), libm::cos),
            ("tan", |x| x.tan(), libm::tan),
            ("sqrt", |x| x.sqrt(), libm::sqrt),
            ("exp", |x| x.exp(), libm::exp),
            ("ln", |x| x.ln(), libm::log),
            ("tanh", |x| x.tanh(), libm::tanh),
            ("asin", |x| x.asin(), libm::asin),
            ("abs", |x| (x - 0.5).abs(), |x| libm::fabs(x - 0.5)),
            (
                "atan2",
                |x| x.atan2(x * x - 1.0),
                |x| libm::atan2(x, x * x - 1.0),
            ),
            (
                "sin_cos",
                |x| x.sin_cos().0 * x.sin_cos().1,
                |x| libm::sin(x) * libm::cos(x),
            ),
            (
                "rational",
                |x| (x.sq_signed() * 3.0 - x) / (x + 2.0) + x / 4.0,
                |x| (x * libm::fabs(x) * 3.0 - x) / (x + 2.0) + x / 4.0,
            ),
        ];
        let mut s = Stream(7);
        for &x0 in &[0.3, 0.7] {
            let x = s.dual(x0);
            for (name, fd, ff) in cases {
                let y = fd(x);
                // (A quotient's value is `a * (1 / b)`, as [`Dual`]'s: an ulp from `a / b`.)
                assert!(
                    (y.re - ff(x0)).abs() <= 1e-15 * ff(x0).abs(),
                    "{name} value"
                );
                for l in 0..N {
                    let h = 1e-6 * x.eps[l];
                    let num = (ff(x0 + h) - ff(x0 - h)) / 2e-6;
                    assert!(
                        (y.eps[l] - num).abs() < 1e-8 * num.abs().max(1.0),
                        "{name} x0 {x0} lane {l}: dual {} fd {num}",
                        y.eps[l]
                    );
                }
            }
        }
    }

    /// The constructors and the zero-derivative cases: `sqrt` and `abs` at zero, `atan2` at
    /// the origin, constants, `var`, `Zero` and `One`.
    #[test]
    fn constructors_and_zero_cases() {
        let v = DualN::<3>::var(2.0, 1);
        assert_eq!(v.eps, [0.0, 1.0, 0.0]);
        assert_eq!(DualN::<3>::cst(2.0).eps, [0.0; 3]);
        assert!(DualN::<3>::zero().is_zero() && !v.is_zero());
        assert_eq!(DualN::<3>::one().re, 1.0);
        assert_eq!(DualN::<3>::default(), DualN::cst(0.0));
        let z = DualN::<3>::new(0.0, [1.0, -2.0, 3.0]);
        assert_eq!(z.sqrt(), DualN::cst(0.0));
        assert_eq!(z.abs(), DualN::cst(0.0));
        assert_eq!(z.atan2(z).eps, [0.0; 3]);
        assert_eq!(DualN::<3>::from_f64(1.5).re(), 1.5);
    }
}
