//! The scalar type the dynamics are written in.
//!
//! Every model right-hand side is generic over [`Real`], so the same code runs on `f64` for
//! simulation and on [`Dual`] numbers for exact Jacobians (forward-mode automatic
//! differentiation), or on [`crate::DualN`] numbers for several directional derivatives in one
//! evaluation. Finite differences are only used as a test oracle.

use core::fmt::Debug;
use core::ops::{Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Sub, SubAssign};
use num_traits::{One, Zero};

/// A real scalar: `f64`, or a dual number carrying one ([`Dual`]) or several
/// ([`crate::DualN`]) directional derivatives.
pub trait Real:
    Copy
    + Debug
    + PartialEq
    + PartialOrd
    + Zero
    + One
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign
    + DivAssign
    + Add<f64, Output = Self>
    + Sub<f64, Output = Self>
    + Mul<f64, Output = Self>
    + Div<f64, Output = Self>
    + 'static
{
    /// A constant (zero derivative).
    fn from_f64(x: f64) -> Self;
    /// The value part.
    fn re(self) -> f64;
    /// Sine.
    fn sin(self) -> Self;
    /// Cosine.
    fn cos(self) -> Self;
    /// Tangent.
    fn tan(self) -> Self;
    /// Square root.
    fn sqrt(self) -> Self;
    /// Absolute value (derivative `sign(x)`, zero at zero).
    fn abs(self) -> Self;
    /// Exponential.
    fn exp(self) -> Self;
    /// Natural logarithm.
    fn ln(self) -> Self;
    /// Hyperbolic tangent.
    fn tanh(self) -> Self;
    /// Four-quadrant arctangent of `self / x`.
    fn atan2(self, x: Self) -> Self;
    /// Arcsine.
    fn asin(self) -> Self;
    /// Sine and cosine together (one argument reduction).
    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        (self.sin(), self.cos())
    }
    /// `self * |self|`, the signed square used by quadratic drag and thrust maps.
    #[inline(always)]
    fn sq_signed(self) -> Self {
        self * self.abs()
    }
    /// Clamp the value to `[lo, hi]` (derivative zero outside).
    #[inline(always)]
    fn clamp_re(self, lo: f64, hi: f64) -> Self {
        if self.re() < lo {
            Self::from_f64(lo)
        } else if self.re() > hi {
            Self::from_f64(hi)
        } else {
            self
        }
    }

    // Value-dependent choices. A scalar takes one branch; a group of simulations in SIMD lanes
    // ([`crate::lanes::Lanes`]) evaluates both and selects lane by lane, so every lane gets
    // the value its scalar run computes.

    /// A constant of each simulated member (no derivative): `f64` for scalar types, one value
    /// per lane for [`crate::lanes::Lanes`].
    type Coef: Copy + Debug;
    /// `self * c`: for scalar types exactly `self * c` with `c: f64`.
    fn mul_coef(self, c: Self::Coef) -> Self;
    /// The constant `x` of every member.
    fn coef(x: f64) -> Self::Coef;
    /// The constant `c` as a value (no derivative): for scalar types [`Real::from_f64`].
    fn from_coef(c: Self::Coef) -> Self;
    /// `if cmp(self, rhs) { then } else { otherwise }`, on the value (NaN takes `otherwise`).
    #[inline(always)]
    fn select<const K: usize>(
        self,
        cmp: Cmp,
        rhs: f64,
        then: impl FnOnce() -> [Self; K],
        otherwise: impl FnOnce() -> [Self; K],
    ) -> [Self; K] {
        if cmp.test(self.re(), rhs) {
            then()
        } else {
            otherwise()
        }
    }
    /// `if cmp(self, rhs) { then } else { otherwise }` for constants.
    fn select_coef<const K: usize>(
        self,
        cmp: Cmp,
        rhs: f64,
        then: &[f64; K],
        otherwise: &[f64; K],
    ) -> [Self::Coef; K];
    /// Constants computed from the values of `self` and `other` by `f`.
    fn coef_from_re2<const K: usize>(
        self,
        other: Self,
        f: impl Fn(f64, f64) -> [f64; K],
    ) -> [Self::Coef; K];
}

/// A comparison of a value with a constant, for [`Real::select`]. False for NaN.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Cmp {
    /// `x > c`.
    Gt,
    /// `x <= c`.
    Le,
}

impl Cmp {
    /// `x cmp c`.
    #[inline(always)]
    pub fn test(self, x: f64, c: f64) -> bool {
        match self {
            Cmp::Gt => x > c,
            Cmp::Le => x <= c,
        }
    }
}

/// The [`Real`] items of a scalar type (one member): constants are `f64`, choices are branches.
macro_rules! scalar_coef_items {
    () => {
        type Coef = f64;
        #[inline(always)]
        fn mul_coef(self, c: f64) -> Self {
            self * c
        }
        #[inline(always)]
        fn coef(x: f64) -> f64 {
            x
        }
        #[inline(always)]
        fn from_coef(c: f64) -> Self {
            Self::from_f64(c)
        }
        #[inline(always)]
        fn select_coef<const K: usize>(
            self,
            cmp: $crate::real::Cmp,
            rhs: f64,
            then: &[f64; K],
            otherwise: &[f64; K],
        ) -> [f64; K] {
            if cmp.test(self.re(), rhs) {
                *then
            } else {
                *otherwise
            }
        }
        #[inline(always)]
        fn coef_from_re2<const K: usize>(
            self,
            other: Self,
            f: impl Fn(f64, f64) -> [f64; K],
        ) -> [f64; K] {
            f(self.re(), other.re())
        }
    };
}
pub(crate) use scalar_coef_items;

impl Real for f64 {
    scalar_coef_items!();
    #[inline(always)]
    fn from_f64(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn re(self) -> f64 {
        self
    }
    #[inline(always)]
    fn sin(self) -> Self {
        libm::sin(self)
    }
    #[inline(always)]
    fn cos(self) -> Self {
        libm::cos(self)
    }
    #[inline(always)]
    fn tan(self) -> Self {
        libm::tan(self)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        libm::sqrt(self)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        libm::fabs(self)
    }
    #[inline(always)]
    fn exp(self) -> Self {
        libm::exp(self)
    }
    #[inline(always)]
    fn ln(self) -> Self {
        libm::log(self)
    }
    #[inline(always)]
    fn tanh(self) -> Self {
        libm::tanh(self)
    }
    #[inline(always)]
    fn atan2(self, x: Self) -> Self {
        libm::atan2(self, x)
    }
    #[inline(always)]
    fn asin(self) -> Self {
        libm::asin(self)
    }
    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        libm::sincos(self)
    }
}

/// A dual number `re + eps ε` with `ε² = 0`: `f(x + ε) = f(x) + f'(x) ε`.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Dual {
    /// Value.
    pub re: f64,
    /// Directional derivative.
    pub eps: f64,
}

impl Dual {
    /// A dual number with value `re` and derivative `eps`.
    pub const fn new(re: f64, eps: f64) -> Self {
        Self { re, eps }
    }
    /// The independent variable: derivative one.
    pub const fn var(re: f64) -> Self {
        Self { re, eps: 1.0 }
    }
    /// A constant: derivative zero.
    pub const fn cst(re: f64) -> Self {
        Self { re, eps: 0.0 }
    }
}

impl PartialOrd for Dual {
    fn partial_cmp(&self, other: &Self) -> Option<core::cmp::Ordering> {
        self.re.partial_cmp(&other.re)
    }
}

impl Zero for Dual {
    fn zero() -> Self {
        Self::cst(0.0)
    }
    fn is_zero(&self) -> bool {
        self.re == 0.0 && self.eps == 0.0
    }
}

impl One for Dual {
    fn one() -> Self {
        Self::cst(1.0)
    }
}

impl Add for Dual {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        Self::new(self.re + o.re, self.eps + o.eps)
    }
}
impl Sub for Dual {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        Self::new(self.re - o.re, self.eps - o.eps)
    }
}
impl Mul for Dual {
    type Output = Self;
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        Self::new(self.re * o.re, self.re * o.eps + self.eps * o.re)
    }
}
impl Div for Dual {
    type Output = Self;
    #[inline(always)]
    fn div(self, o: Self) -> Self {
        let inv = 1.0 / o.re;
        Self::new(
            self.re * inv,
            (self.eps * o.re - self.re * o.eps) * inv * inv,
        )
    }
}
impl Neg for Dual {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        Self::new(-self.re, -self.eps)
    }
}
impl Add<f64> for Dual {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: f64) -> Self {
        Self::new(self.re + o, self.eps)
    }
}
impl Sub<f64> for Dual {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: f64) -> Self {
        Self::new(self.re - o, self.eps)
    }
}
impl Mul<f64> for Dual {
    type Output = Self;
    #[inline(always)]
    fn mul(self, o: f64) -> Self {
        Self::new(self.re * o, self.eps * o)
    }
}
impl Div<f64> for Dual {
    type Output = Self;
    #[inline(always)]
    fn div(self, o: f64) -> Self {
        Self::new(self.re / o, self.eps / o)
    }
}
impl AddAssign for Dual {
    #[inline(always)]
    fn add_assign(&mut self, o: Self) {
        *self = *self + o;
    }
}
impl SubAssign for Dual {
    #[inline(always)]
    fn sub_assign(&mut self, o: Self) {
        *self = *self - o;
    }
}
impl MulAssign for Dual {
    #[inline(always)]
    fn mul_assign(&mut self, o: Self) {
        *self = *self * o;
    }
}
impl DivAssign for Dual {
    #[inline(always)]
    fn div_assign(&mut self, o: Self) {
        *self = *self / o;
    }
}

impl Real for Dual {
    scalar_coef_items!();
    #[inline(always)]
    fn from_f64(x: f64) -> Self {
        Self::cst(x)
    }
    #[inline(always)]
    fn re(self) -> f64 {
        self.re
    }
    fn sin(self) -> Self {
        Self::new(libm::sin(self.re), self.eps * libm::cos(self.re))
    }
    fn cos(self) -> Self {
        Self::new(libm::cos(self.re), -self.eps * libm::sin(self.re))
    }
    fn tan(self) -> Self {
        let t = libm::tan(self.re);
        Self::new(t, self.eps * (1.0 + t * t))
    }
    fn sqrt(self) -> Self {
        let s = libm::sqrt(self.re);
        let d = if s > 0.0 { self.eps / (2.0 * s) } else { 0.0 };
        Self::new(s, d)
    }
    fn abs(self) -> Self {
        if self.re > 0.0 {
            self
        } else if self.re < 0.0 {
            -self
        } else {
            Self::cst(0.0)
        }
    }
    fn exp(self) -> Self {
        let e = libm::exp(self.re);
        Self::new(e, self.eps * e)
    }
    fn ln(self) -> Self {
        Self::new(libm::log(self.re), self.eps / self.re)
    }
    fn tanh(self) -> Self {
        let t = libm::tanh(self.re);
        Self::new(t, self.eps * (1.0 - t * t))
    }
    fn atan2(self, x: Self) -> Self {
        let r2 = self.re * self.re + x.re * x.re;
        let d = if r2 > 0.0 {
            (x.re * self.eps - self.re * x.eps) / r2
        } else {
            0.0
        };
        Self::new(libm::atan2(self.re, x.re), d)
    }
    fn asin(self) -> Self {
        let c = libm::sqrt(1.0 - self.re * self.re);
        Self::new(libm::asin(self.re), self.eps / c)
    }
    fn sin_cos(self) -> (Self, Self) {
        let (s, c) = libm::sincos(self.re);
        (Self::new(s, self.eps * c), Self::new(c, -self.eps * s))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each derivative rule against a central difference (step 1e-6, error O(h^2) ~ 1e-12 scale).
    #[test]
    fn dual_rules_match_central_differences() {
        type F = fn(Dual) -> Dual;
        type G = fn(f64) -> f64;
        let cases: [(F, G); 9] = [
            (|x| x.sin(), libm::sin),
            (|x| x.cos(), libm::cos),
            (|x| x.tan(), libm::tan),
            (|x| x.sqrt(), libm::sqrt),
            (|x| x.exp(), libm::exp),
            (|x| x.ln(), libm::log),
            (|x| x.tanh(), libm::tanh),
            (|x| x.asin(), libm::asin),
            (
                |x| x.sq_signed() / (x + 2.0),
                |x| x * libm::fabs(x) / (x + 2.0),
            ),
        ];
        for &x0 in &[0.3, 0.7] {
            for (fd, ff) in cases {
                let d = fd(Dual::var(x0)).eps;
                let h = 1e-6;
                let num = (ff(x0 + h) - ff(x0 - h)) / (2.0 * h);
                assert!((d - num).abs() < 1e-8, "x0 {x0}: dual {d} fd {num}");
            }
        }
        let (s, c) = Dual::var(0.9).sin_cos();
        assert_eq!((s.re, c.re), (libm::sin(0.9), libm::cos(0.9)));
        assert!((s.eps - libm::cos(0.9)).abs() < 1e-15 && (c.eps + libm::sin(0.9)).abs() < 1e-15);
        let y = Dual::var(0.4);
        let a = y.atan2(Dual::cst(-0.9)).eps;
        let h = 1e-6;
        let num = (libm::atan2(0.4 + h, -0.9) - libm::atan2(0.4 - h, -0.9)) / (2.0 * h);
        assert!((a - num).abs() < 1e-8);
    }
}
