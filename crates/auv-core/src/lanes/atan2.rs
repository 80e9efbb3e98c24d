//! The four-quadrant arctangent of every lane: `libm`'s `atan2` and `atan` (0.2, after
//! FreeBSD msun `e_atan2.c` and `s_atan.c`, Copyright (C) 1993 Sun Microsystems, freely
//! redistributable with this notice) for all lanes together.
//!
//! The operations are `libm`'s, in its order, so each lane is bit for bit `libm::atan2` of its
//! arguments, which is what [`Real::atan2`](crate::real::Real::atan2) of `f64` calls. `atan`'s
//! five argument ranges are computed for every lane and selected per lane. When any lane
//! takes one of `atan2`'s special paths (a zero, infinite or NaN argument, `x = 1`, a ratio
//! `|y/x|` beyond `2^64` or below `2^-64` with `x < 0`) or one of `atan`'s (ratio below
//! `2^-27`), every lane calls `libm::atan2` itself. Tested against `libm::atan2` over
//! arguments of every magnitude and sign and the special values.

// The constants of libm's atan.rs and atan2.rs (the digits are libm's; two round to pi/4
// and pi/2).
#[allow(clippy::excessive_precision, clippy::approx_constant)]
const ATANHI: [f64; 4] = [
    4.63647609000806093515e-01,
    7.85398163397448278999e-01,
    9.82793723247329054082e-01,
    1.57079632679489655800e+00,
];
#[allow(clippy::excessive_precision)]
const ATANLO: [f64; 4] = [
    2.26987774529616870924e-17,
    3.06161699786838301793e-17,
    1.39033110312309984516e-17,
    6.12323399573676603587e-17,
];
#[allow(clippy::excessive_precision)]
const AT: [f64; 11] = [
    3.33333333333329318027e-01,
    -1.99999999998764832476e-01,
    1.42857142725034663711e-01,
    -1.11111104054623557880e-01,
    9.09088713343650656196e-02,
    -7.69187620504482999495e-02,
    6.66107313738753120669e-02,
    -5.83357013379057348645e-02,
    4.97687799461593236017e-02,
    -3.65315727442169155270e-02,
    1.62858201153657823623e-02,
];
// libm's digits of pi, which round to `PI`'s value.
#[allow(clippy::excessive_precision, clippy::approx_constant)]
const PI: f64 = 3.1415926535897931160E+00;
#[allow(clippy::excessive_precision)]
const PI_LO: f64 = 1.2246467991473531772E-16;

/// True when `libm::atan2(y, x)` takes its main path, and `atan` of the ratio its polynomial.
#[inline(always)]
fn main_path(y: f64, x: f64) -> bool {
    let (ix, lx) = ((x.to_bits() >> 32) as u32, x.to_bits() as u32);
    let (iy, ly) = ((y.to_bits() >> 32) as u32, y.to_bits() as u32);
    let x_is_one = (ix.wrapping_sub(0x3ff0_0000) | lx) == 0;
    let x_neg = ix >> 31 != 0;
    let (ix, iy) = (ix & 0x7fff_ffff, iy & 0x7fff_ffff);
    let finite_nonzero = (iy | ly) != 0 && (ix | lx) != 0 && ix < 0x7ff0_0000 && iy < 0x7ff0_0000;
    let ratio_in = ix.wrapping_add(64 << 20) >= iy && !(x_neg && iy.wrapping_add(64 << 20) < ix);
    // atan(|y/x|) without its tiny (|a| < 2^-27) and huge (>= 2^66) shortcuts.
    let ia = ((y / x).abs().to_bits() >> 32) as u32;
    finite_nonzero && !x_is_one && ratio_in && (0x3e40_0000..0x4410_0000).contains(&ia)
}

/// `libm::atan2(y[l], x[l])` of every lane.
#[inline(always)]
pub(super) fn atan2<const N: usize>(y: [f64; N], x: [f64; N]) -> [f64; N] {
    let mut main = true;
    for l in 0..N {
        main &= main_path(y[l], x[l]);
    }
    if !main {
        return core::array::from_fn(|l| libm::atan2(y[l], x[l]));
    }
    let mut out = [0.0; N];
    for l in 0..N {
        let (yl, xl) = (y[l], x[l]);
        // atan(|y/x|), as libm's atan of a non-negative argument.
        let a = (yl / xl).abs();
        let ia = (a.to_bits() >> 32) as u32;
        let (r, id) = if ia < 0x3fdc_0000 {
            (a, -1i32)
        } else if ia < 0x3fe6_0000 {
            ((2. * a - 1.) / (2. + a), 0)
        } else if ia < 0x3ff3_0000 {
            ((a - 1.) / (a + 1.), 1)
        } else if ia < 0x4003_8000 {
            ((a - 1.5) / (1. + 1.5 * a), 2)
        } else {
            (-1. / a, 3)
        };
        let z = r * r;
        let w = z * z;
        let s1 = z * (AT[0] + w * (AT[2] + w * (AT[4] + w * (AT[6] + w * (AT[8] + w * AT[10])))));
        let s2 = w * (AT[1] + w * (AT[3] + w * (AT[5] + w * (AT[7] + w * AT[9]))));
        let k = id.max(0) as usize;
        let zt = if id < 0 {
            r - r * (s1 + s2)
        } else {
            ATANHI[k] - (r * (s1 + s2) - ATANLO[k] - r)
        };
        // The quadrant: m = 2 sign(x) + sign(y).
        let m = (yl.to_bits() >> 63) | ((xl.to_bits() >> 63) << 1);
        out[l] = match m {
            0 => zt,
            1 => -zt,
            2 => PI - (zt - PI_LO),
            _ => (zt - PI_LO) - PI,
        };
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check(ys: [f64; 4], xs: [f64; 4]) {
        let got = atan2(ys, xs);
        for l in 0..4 {
            let want = libm::atan2(ys[l], xs[l]);
            assert!(
                got[l].to_bits() == want.to_bits(),
                "atan2({:e}, {:e}) = {:e}, libm {:e}",
                ys[l],
                xs[l],
                got[l],
                want
            );
        }
    }

    #[test]
    fn lanes_are_libm_atan2() {
        let mut state = 0x2545_f491_4f6c_dd1d_u64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        let mut value = |span: f64| {
            let r = next();
            let mag = libm::exp2((r % 4096) as f64 / 4096.0 * 2.0 * span - span);
            if r & (1 << 40) != 0 { -mag } else { mag }
        };
        // Ratios of every size (all of atan's ranges and beyond the fast path's), all signs.
        for span in [4.0, 30.0, 80.0] {
            for _ in 0..100_000 {
                let ys: [f64; 4] = core::array::from_fn(|_| value(span));
                let xs: [f64; 4] = core::array::from_fn(|_| value(span));
                check(ys, xs);
            }
        }
        // Ratios at atan's thresholds (7/16, 11/16, 19/16, 39/16), a few ulps either side.
        for t in [0.4375, 0.6875, 1.1875, 2.4375, libm::exp2(-27.0)] {
            for ulps in -3i64..=3 {
                let v = f64::from_bits((f64::to_bits(t) as i64 + ulps) as u64);
                check([v, -v, v, -v], [1.5, 1.5, -1.5, -1.5].map(|s: f64| s / 1.5));
                check(
                    [v * 3.0, -v * 3.0, v, -v],
                    [3.0, 3.0, -1.0000001, -1.0000001],
                );
            }
        }
        let specials = [
            0.0,
            -0.0,
            1.0,
            -1.0,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            1e-310,
            1e300,
        ];
        for &a in &specials {
            for &b in &specials {
                check([a, 0.3, b, -2.0], [b, 1.7, a, -0.4]);
            }
        }
    }
}
