//! The exponential of every lane: `libm`'s `exp` (0.2, after FreeBSD msun `e_exp.c`,
//! Copyright (C) 2004 Sun Microsystems, freely redistributable with this notice) for all
//! lanes together.
//!
//! The operations are `libm`'s, in its order, so each lane is bit for bit `libm::exp` of its
//! argument, which is what [`Real::exp`](crate::real::Real::exp) of `f64` calls. Its three
//! argument reductions are one formula with the reduction multiple `k` chosen per lane (for
//! `k = 0`, `x - 0 ln2_hi = x` and `0 ln2_lo = 0` exactly, which are `libm`'s values), and
//! `scalbn(y, k)` is the product with `2^k`, exact for `|x| < 700` (`|k| <= 1010`, a normal
//! result). When any lane is outside `2^-28 < |x| < 700` (tiny, huge, infinite or NaN) every
//! lane calls `libm::exp` itself. Tested against `libm::exp` over arguments of every magnitude
//! and the special values.

// The constants of libm's exp.rs (the digits are libm's).
const HALF: [f64; 2] = [0.5, -0.5];
#[allow(clippy::excessive_precision)]
const LN2HI: f64 = 6.93147180369123816490e-01;
#[allow(clippy::excessive_precision)]
const LN2LO: f64 = 1.90821492927058770002e-10;
// libm's digits, which round to `LOG2_E`'s value; kept as libm writes them.
#[allow(clippy::excessive_precision, clippy::approx_constant)]
const INVLN2: f64 = 1.44269504088896338700e+00;
#[allow(clippy::excessive_precision)]
const P1: f64 = 1.66666666666666019037e-01;
#[allow(clippy::excessive_precision)]
const P2: f64 = -2.77777777770155933842e-03;
#[allow(clippy::excessive_precision)]
const P3: f64 = 6.61375632143793436117e-05;
#[allow(clippy::excessive_precision)]
const P4: f64 = -1.65339022054652515390e-06;
#[allow(clippy::excessive_precision)]
const P5: f64 = 4.13813679705723846039e-08;

/// High word of `|x|` below which `libm::exp` returns `1 + x` (`|x| <= 2^-28`).
const TINY_HX: u32 = 0x3e30_0000;
/// High word of 700 (the lanes' range ends below `libm`'s overflow and underflow handling).
const BIG_HX: u32 = 0x4085_e000;

/// `libm::exp` of every lane.
#[inline(always)]
pub(super) fn exp<const N: usize>(x: [f64; N]) -> [f64; N] {
    let mut inside = true;
    for v in x {
        let hx = ((v.to_bits() >> 32) as u32) & 0x7fff_ffff;
        inside &= hx > TINY_HX && hx < BIG_HX;
    }
    if !inside {
        return x.map(libm::exp);
    }
    let mut out = [0.0; N];
    for l in 0..N {
        let v = x[l];
        let bits = v.to_bits();
        let hx = ((bits >> 32) as u32) & 0x7fff_ffff;
        let sign = (bits >> 63) as usize;
        // libm: k from INVLN2 x for |x| >= 1.5 ln2, +-1 for 0.5 ln2 < |x| < 1.5 ln2, else 0.
        let k: i32 = if hx >= 0x3ff0_a2b2 {
            (INVLN2 * v + HALF[sign]) as i32
        } else if hx > 0x3fd6_2e42 {
            1 - 2 * sign as i32
        } else {
            0
        };
        let kf = k as f64;
        let hi = v - kf * LN2HI;
        let lo = kf * LN2LO;
        let r = hi - lo;
        let xx = r * r;
        let c = r - xx * (P1 + xx * (P2 + xx * (P3 + xx * (P4 + xx * P5))));
        let y = 1. + (r * c / (2. - c) - lo + hi);
        // scalbn(y, k): 2^k is normal for |k| <= 1010, and y 2^k exact.
        out[l] = y * f64::from_bits(((0x3ff + k) as u64) << 52);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check(xs: [f64; 4]) {
        let got = exp(xs);
        for l in 0..4 {
            let want = libm::exp(xs[l]);
            assert!(
                got[l].to_bits() == want.to_bits(),
                "exp({:e}) = {:e}, libm {:e}",
                xs[l],
                got[l],
                want
            );
        }
    }

    #[test]
    fn lanes_are_libm_exp() {
        // Arguments of every magnitude, both signs, across the reductions' thresholds
        // (0.5 ln2, 1.5 ln2, 2^-28, 700) and beyond them (the per-lane fallback).
        let mut state = 0x9e37_79b9_7f4a_7c15_u64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        for _ in 0..200_000 {
            let xs: [f64; 4] = core::array::from_fn(|_| {
                let r = next();
                let mag = libm::exp2((r % 1000) as f64 / 1000.0 * 42.0 - 32.0); // 2^-32 .. 2^10
                let frac = (next() >> 11) as f64 / (1u64 << 53) as f64;
                let v = mag * (0.5 + frac);
                if r & (1 << 40) != 0 { -v } else { v }
            });
            check(xs);
        }
        let ln2 = core::f64::consts::LN_2;
        for base in [
            0.5 * ln2,
            1.5 * ln2,
            libm::exp2(-28.0),
            700.0,
            708.0,
            709.8,
            745.2,
        ] {
            for ulps in -3i64..=3 {
                let v = f64::from_bits((base.to_bits() as i64 + ulps) as u64);
                check([v, -v, 1.0, -1.0]);
            }
        }
        for special in [
            0.0,
            -0.0,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            1e-320,
            800.0,
        ] {
            check([special, 0.3, -2.0, 20.0]);
        }
    }
}
