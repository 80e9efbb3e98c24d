//! Sine and cosine of every lane: `libm`'s `sincos` (0.2, after FreeBSD msun `s_sin.c`,
//! Copyright (C) 1993 Sun Microsystems, freely redistributable with this notice), with its
//! argument reduction per lane and its polynomial kernels evaluated for all lanes together.
//!
//! The operations are `libm`'s, in its order, so each lane is bit for bit `libm::sincos` of
//! its argument, which is what [`Real::sin_cos`](crate::real::Real::sin_cos) of `f64` calls;
//! arguments of `|x| >= 2^20 pi/2` (reduced with many digits of `2/pi`) call `libm::sincos`
//! itself. Tested against `libm::sincos` over arguments of every magnitude and the special
//! values: a `libm` whose `sincos` changed would fail the test, not give other bits.

// The kernels' constants, as in libm's k_sin.rs and k_cos.rs (the digits are libm's).
#[allow(clippy::excessive_precision)]
const S1: f64 = -1.66666666666666324348e-01;
#[allow(clippy::excessive_precision)]
const S2: f64 = 8.33333333332248946124e-03;
#[allow(clippy::excessive_precision)]
const S3: f64 = -1.98412698298579493134e-04;
#[allow(clippy::excessive_precision)]
const S4: f64 = 2.75573137070700676789e-06;
#[allow(clippy::excessive_precision)]
const S5: f64 = -2.50507602534068634195e-08;
#[allow(clippy::excessive_precision)]
const S6: f64 = 1.58969099521155010221e-10;
#[allow(clippy::excessive_precision)]
const C1: f64 = 4.16666666666666019037e-02;
#[allow(clippy::excessive_precision)]
const C2: f64 = -1.38888888888741095749e-03;
#[allow(clippy::excessive_precision)]
const C3: f64 = 2.48015872894767294178e-05;
#[allow(clippy::excessive_precision)]
const C4: f64 = -2.75573143513906633035e-07;
#[allow(clippy::excessive_precision)]
const C5: f64 = 2.08757232129817482790e-09;
#[allow(clippy::excessive_precision)]
const C6: f64 = -1.13596475577881948265e-11;

// Argument reduction (libm's rem_pio2.rs).
#[allow(clippy::excessive_precision)]
const EPS: f64 = 2.2204460492503131e-16;
const TO_INT: f64 = 1.5 / EPS;
const _: () = assert!(INV_PIO2.to_bits() == 0x3fe4_5f30_6dc9_c883);
// 2/pi (libm's digits; the same bits as `FRAC_2_PI`).
#[allow(clippy::excessive_precision, clippy::approx_constant)]
const INV_PIO2: f64 = 6.36619772367581382433e-01;
#[allow(clippy::excessive_precision)]
const PIO2_1: f64 = 1.57079632673412561417e+00;
#[allow(clippy::excessive_precision)]
const PIO2_1T: f64 = 6.07710050650619224932e-11;
#[allow(clippy::excessive_precision)]
const PIO2_2: f64 = 6.07710050630396597660e-11;
#[allow(clippy::excessive_precision)]
const PIO2_2T: f64 = 2.02226624879595063154e-21;
#[allow(clippy::excessive_precision)]
const PIO2_3: f64 = 2.02226624871116645580e-21;
#[allow(clippy::excessive_precision)]
const PIO2_3T: f64 = 8.47842766036889956997e-32;

/// `|x|`'s high word: the exponent and top mantissa bits the branches test.
#[inline(always)]
fn high(x: f64) -> u32 {
    (x.to_bits() >> 32) as u32 & 0x7fff_ffff
}

/// libm's `rem_pio2` medium case: `x - n pi/2` as `y0 + y1` in up to three rounds.
#[inline]
fn medium(x: f64, ix: u32) -> (i32, f64, f64) {
    let tmp = x * INV_PIO2 + TO_INT;
    let f_n = tmp - TO_INT;
    let n = f_n as i32;
    let mut r = x - f_n * PIO2_1;
    let mut w = f_n * PIO2_1T;
    let mut y0 = r - w;
    let ey = (y0.to_bits() >> 52) as i32 & 0x7ff;
    let ex = (ix >> 20) as i32;
    if ex - ey > 16 {
        let t = r;
        w = f_n * PIO2_2;
        r = t - w;
        w = f_n * PIO2_2T - ((t - r) - w);
        y0 = r - w;
        let ey = (y0.to_bits() >> 52) as i32 & 0x7ff;
        if ex - ey > 49 {
            let t = r;
            w = f_n * PIO2_3;
            r = t - w;
            w = f_n * PIO2_3T - ((t - r) - w);
            y0 = r - w;
        }
    }
    let y1 = (r - y0) - w;
    (n, y0, y1)
}

/// `x - k pi/2` for `k = ±1..±4` in one round, as libm's fast cases (`kf = k as f64`).
#[inline(always)]
fn near(x: f64, k: i32) -> (i32, f64, f64) {
    let kf = k.unsigned_abs() as f64;
    if k > 0 {
        let z = x - kf * PIO2_1;
        let y0 = z - kf * PIO2_1T;
        (k, y0, (z - y0) - kf * PIO2_1T)
    } else {
        let z = x + kf * PIO2_1;
        let y0 = z + kf * PIO2_1T;
        (k, y0, (z - y0) + kf * PIO2_1T)
    }
}

/// libm's `rem_pio2` for `pi/4 < |x| < 2^20 pi/2` (`ix` the high word of `|x|`).
#[inline]
fn rem_pio2(x: f64, ix: u32) -> (i32, f64, f64) {
    let s = if x.to_bits() >> 63 == 0 { 1 } else { -1 };
    if ix <= 0x400f_6a7a {
        if (ix & 0xfffff) == 0x921fb {
            return medium(x, ix);
        }
        return if ix <= 0x4002_d97c {
            near(x, s)
        } else {
            near(x, 2 * s)
        };
    }
    if ix <= 0x401c_463b {
        if ix <= 0x4015_fdbc {
            if ix == 0x4012_d97c {
                return medium(x, ix);
            }
            return near(x, 3 * s);
        }
        if ix == 0x4019_21fb {
            return medium(x, ix);
        }
        return near(x, 4 * s);
    }
    medium(x, ix)
}

/// What a lane needs.
#[derive(Clone, Copy, PartialEq)]
enum Case {
    /// `|x| < 2^-27 sqrt 2`: `(x, 1)`.
    Tiny,
    /// `|x| <= pi/4`: the kernels of `x`.
    Kernel,
    /// Reduced by `rem_pio2` to quadrant `n`.
    Reduced(i32),
    /// Infinite or NaN: `x - x`.
    NotFinite,
    /// `|x| >= 2^20 pi/2`: `libm::sincos`.
    Large,
}

/// `(sin x, cos x)` of every lane, each bit for bit `libm::sincos`.
#[inline(always)]
pub(super) fn sin_cos<const N: usize>(x: [f64; N]) -> ([f64; N], [f64; N]) {
    let mut all_kernel = true;
    for l in 0..N {
        let ix = high(x[l]);
        all_kernel &= (0x3e46_a09e..=0x3fe9_21fb).contains(&ix);
    }
    if all_kernel {
        // The common case of attitude angles: no reduction, all lanes in the kernels.
        let y = [0.0; N];
        return (k_sin0(&x), k_cos(&x, &y));
    }
    let (mut y0, mut y1) = (x, [0.0; N]);
    let mut case = [Case::Kernel; N];
    for l in 0..N {
        let ix = high(x[l]);
        case[l] = if ix <= 0x3fe9_21fb {
            if ix < 0x3e46_a09e {
                Case::Tiny
            } else {
                Case::Kernel
            }
        } else if ix >= 0x7ff0_0000 {
            Case::NotFinite
        } else if ix < 0x4139_21fb {
            let (n, a, b) = rem_pio2(x[l], ix);
            (y0[l], y1[l]) = (a, b);
            Case::Reduced(n)
        } else {
            Case::Large
        };
    }
    let s0 = k_sin0(&y0);
    let s1 = k_sin1(&y0, &y1);
    let c = k_cos(&y0, &y1);
    let (mut so, mut co) = (x, x);
    for l in 0..N {
        (so[l], co[l]) = match case[l] {
            Case::Tiny => (x[l], 1.0),
            Case::Kernel => (s0[l], c[l]),
            Case::Reduced(n) => match n & 3 {
                0 => (s1[l], c[l]),
                1 => (c[l], -s1[l]),
                2 => (-s1[l], -c[l]),
                _ => (-c[l], s1[l]),
            },
            Case::NotFinite => {
                // NaN for an infinity or a NaN, as libm.
                #[allow(clippy::eq_op)]
                let rv = x[l] - x[l];
                (rv, rv)
            }
            Case::Large => libm::sincos(x[l]),
        };
    }
    (so, co)
}

/// libm's `k_sin(x, 0.0, 0)` in every lane.
#[inline(always)]
fn k_sin0<const N: usize>(x: &[f64; N]) -> [f64; N] {
    let mut o = *x;
    for l in 0..N {
        let x = x[l];
        let z = x * x;
        let w = z * z;
        let r = S2 + z * (S3 + z * S4) + z * w * (S5 + z * S6);
        let v = z * x;
        o[l] = x + v * (S1 + z * r);
    }
    o
}

/// libm's `k_sin(x, y, 1)` in every lane.
#[inline(always)]
fn k_sin1<const N: usize>(x: &[f64; N], y: &[f64; N]) -> [f64; N] {
    let mut o = *x;
    for l in 0..N {
        let (x, y) = (x[l], y[l]);
        let z = x * x;
        let w = z * z;
        let r = S2 + z * (S3 + z * S4) + z * w * (S5 + z * S6);
        let v = z * x;
        o[l] = x - ((z * (0.5 * y - v * r) - y) - v * S1);
    }
    o
}

/// libm's `k_cos(x, y)` in every lane.
#[inline(always)]
fn k_cos<const N: usize>(x: &[f64; N], y: &[f64; N]) -> [f64; N] {
    let mut o = *x;
    for l in 0..N {
        let (x, y) = (x[l], y[l]);
        let z = x * x;
        let w = z * z;
        let r = z * (C1 + z * (C2 + z * C3)) + w * w * (C4 + z * (C5 + z * C6));
        let hz = 0.5 * z;
        let w = 1.0 - hz;
        o[l] = w + (((1.0 - w) - hz) + (z * r - x * y));
    }
    o
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check<const N: usize>(x: [f64; N]) {
        let (s, c) = sin_cos(x);
        for l in 0..N {
            let (ws, wc) = libm::sincos(x[l]);
            assert_eq!(
                (s[l].to_bits(), c[l].to_bits()),
                (ws.to_bits(), wc.to_bits()),
                "x = {:e} ({:#x})",
                x[l],
                x[l].to_bits()
            );
        }
    }

    /// Against `libm::sincos`, bit for bit: 4 x 300,000 arguments log-uniform in magnitude
    /// over 2^-40..2^30 (every branch: tiny, kernel, the one-round cases near k pi/2, the
    /// medium reduction with one, two and three rounds, the large case), both signs, in
    /// groups of 4 mixing cases and of 4 within the kernel range; the multiples of pi/2 up
    /// to 2^21 and their neighbours (cancellation); zeros, subnormals, infinities, NaN.
    #[test]
    fn lanes_are_libm_sincos() {
        let mut st = 0x2545_f491_4f6c_dd1du64;
        let mut next = || {
            st ^= st << 13;
            st ^= st >> 7;
            st ^= st << 17;
            st
        };
        for _ in 0..300_000 {
            let mut g = [0.0; 4];
            let mut k = [0.0; 4];
            for l in 0..4 {
                let r = next();
                let e = (r % 70) as i32 - 40;
                let m = 1.0 + (r >> 11) as f64 / (1u64 << 53) as f64;
                let sign = if r >> 63 == 0 { 1.0 } else { -1.0 };
                g[l] = sign * m * libm::ldexp(1.0, e);
                k[l] = sign * m * 0.39;
            }
            check(g);
            check(k);
        }
        for j in 0..1_400_000u64 {
            let k = if j < 1_000_000 {
                j as f64
            } else {
                libm::ldexp(1.0, (j % 22) as i32)
            };
            let x = k * core::f64::consts::FRAC_PI_2;
            let b = x.to_bits();
            check([
                x,
                f64::from_bits(b + 1),
                f64::from_bits(b.saturating_sub(1)),
                -x,
            ]);
        }
        let special = [
            0.0,
            -0.0,
            1e-310,
            -1e-310,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ];
        for a in special {
            check([a, 0.3, 1e300, -2.0]);
            check([a]);
        }
    }
}
