//! The cross-flow strip sums in closed form.
//!
//! Strip theory sums `a_i |a_i|` and `a_i |a_i| x_i` over the stations `x_i = x_0 + i dx`,
//! `i = 0..=N`, with the sectional cross-flow `a_i = c + s x_i` (`c = v`, `s = r` in the
//! horizontal plane; `c = w`, `s = -q` in the vertical one). `a_i` is linear in `i`, so it
//! changes sign at most once along the hull: the first `j` stations have one sign, the
//! others the opposite one. On each group `a |a| = ±(c^2 + 2 c s x + s^2 x^2)`, so both sums
//! follow from the power sums `Σ x_i^k`, `k = 0..3`, of the two groups, and those from
//! Faulhaber's formulas for `Σ i^m`. That is a fixed number of operations (one division for
//! `j`) instead of a loop over the `N + 1` stations.
//!
//! The sums are the same function of `c` and `s` as the station loop
//! ([`super::Crossflow::force`]), so value and derivative (dual numbers) agree with it to
//! rounding; a station whose `a_i` rounds to the other side of zero contributes `a_i^2`, a
//! rounding-sized amount, either way.

use crate::real::Real;

/// The cached constants of the closed form for one station layout.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StripSums {
    x0: f64,
    dx: f64,
    /// `N + 1`, as f64.
    stations: f64,
    /// `Σ x_i^k` over all stations, `k = 0..3`.
    total: [f64; 4],
}

impl StripSums {
    /// The layout `x_i = x0 + i dx`, `i = 0..stations`.
    pub fn new(x0: f64, dx: f64, stations: usize) -> Self {
        let mut me = Self {
            x0,
            dx,
            stations: stations as f64,
            total: [0.0; 4],
        };
        me.total = me.partial(me.stations);
        me
    }

    /// The station spacing `dx`, m.
    #[inline(always)]
    pub fn spacing_m(&self) -> f64 {
        self.dx
    }

    /// `Σ_{i<j} x_i^k`, `k = 0..3`, for an integer-valued `j` (Faulhaber: `Σ_{i<j} i = j(j-1)/2`,
    /// `Σ i^2 = (j-1) j (2j-1)/6`, `Σ i^3 = (Σ i)^2`).
    #[inline(always)]
    fn partial(&self, j: f64) -> [f64; 4] {
        let s1 = 0.5 * j * (j - 1.0);
        let s2 = (j - 1.0) * j * (2.0 * j - 1.0) * (1.0 / 6.0);
        let s3 = s1 * s1;
        let (a, h) = (self.x0, self.dx);
        [
            j,
            a * j + h * s1,
            a * a * j + 2.0 * a * h * s1 + h * h * s2,
            a * a * a * j + 3.0 * a * a * h * s1 + 3.0 * a * h * h * s2 + h * h * h * s3,
        ]
    }

    /// `sign(a) Σ_i x_i^k`, `k = 0..3`, over the stations for `a_i = c + s x_i` (values
    /// `cr`, `sr`): second group minus first group, `Σ_{i>=j} x^k - Σ_{i<j} x^k`.
    #[inline(always)]
    fn weights(&self, cr: f64, sr: f64) -> [f64; 4] {
        // `j`: the number of stations before the sign change, with `sign` the sign of the
        // others (that of `s`, as `a_i` grows with `i` when `s > 0`). Stations i < t, where
        // `a` vanishes at `i = t`, come first: j = ceil(t) clamped to the stations.
        //
        // Written without branches on the values (every choice a selection of computed
        // values), so that lanes compute it together: for `sr = 0` the quotient is not
        // finite, and the selection drops it.
        let t = (-(cr + sr * self.x0) / (sr * self.dx)).clamp(0.0, self.stations);
        // `t` lies in `[0, N + 1]` or is NaN (taken as 0 by both conversions); below 2^31
        // the 32-bit conversion, which vector units have, gives the same whole number.
        let whole = if self.stations < 2_147_483_648.0 {
            t as i32 as f64
        } else {
            t as u64 as f64
        };
        let j_t = if t > whole { whole + 1.0 } else { whole };
        let sign_t = if sr > 0.0 { 1.0 } else { -1.0 };
        let j_0 = if cr >= 0.0 { 0.0 } else { self.stations };
        let moving = sr != 0.0;
        let sign = if moving { sign_t } else { 1.0 };
        let j = if moving { j_t } else { j_0 };
        let p = self.partial(j);
        core::array::from_fn(|k| sign * (self.total[k] - 2.0 * p[k]))
    }

    /// `(Σ a_i |a_i|, Σ a_i |a_i| x_i)` for `a_i = c + s x_i`.
    #[inline(always)]
    pub fn sums<T: Real>(&self, c: T, s: T) -> (T, T) {
        // The weights depend on the values of `c` and `s` (per lane for lanes).
        let d = c.coef_from_re2(
            s,
            #[inline(always)]
            |cr, sr| self.weights(cr, sr),
        );
        let (cc, cs, ss) = (c * c, c * s * 2.0, s * s);
        (
            cc.mul_coef(d[0]) + cs.mul_coef(d[1]) + ss.mul_coef(d[2]),
            cc.mul_coef(d[1]) + cs.mul_coef(d[2]) + ss.mul_coef(d[3]),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::real::Dual;

    /// The direct station sums, stepped `x += dx` as Fossen's loop does.
    fn direct(x0: f64, dx: f64, n: usize, c: f64, s: f64) -> (f64, f64) {
        let (mut y, mut m, mut x) = (0.0, 0.0, x0);
        for _ in 0..n {
            let a = c + s * x;
            y += a * a.abs();
            m += a * a.abs() * x;
            x += dx;
        }
        (y, m)
    }

    /// Agreement with the station loop to rounding, relative to the largest possible term
    /// (`(|c| + |s| L/2)^2` per station), over flows that change sign along the hull, at any
    /// station, or not at all, including `s = 0` and `c = 0`.
    #[test]
    fn closed_form_equals_the_station_loop() {
        let mut next = crate::hydro::tests::uniform_stream(0x9e37_79b9_7f4a_7c15, -1.0, 1.0);
        let mut sign_changes = 0;
        for (len, n) in [(1.6, 20), (1.6, 21), (3.0, 1), (5.0, 200)] {
            let (x0, dx) = (-0.5 * len, len / n as f64);
            let sums = StripSums::new(x0, dx, n + 1);
            let special = [
                (0.7, 0.0),
                (-0.7, 0.0),
                (0.0, 0.5),
                (0.0, -0.5),
                (0.0, 0.0),
                // Zero exactly at a station: a_i = 0 at i = 3.
                (-(x0 + 3.0 * dx) * 0.8, 0.8),
            ];
            let random: [(f64, f64); 2000] = core::array::from_fn(|_| (next(), 3.0 * next()));
            for (c, s) in random.into_iter().chain(special) {
                let (y, m) = sums.sums(c, s);
                let (yd, md) = direct(x0, dx, n + 1, c, s);
                let amax = c.abs() + s.abs() * 0.5 * len;
                let scale = (n + 1) as f64 * amax * amax;
                assert!(
                    (y - yd).abs() <= 1e-13 * scale,
                    "Y {y} vs {yd} at c {c} s {s}"
                );
                assert!(
                    (m - md).abs() <= 1e-13 * scale * len,
                    "M {m} vs {md} at c {c} s {s}"
                );
                if (c + s * x0) * (c + s * (x0 + n as f64 * dx)) < 0.0 {
                    sign_changes += 1;
                }
            }
        }
        assert!(
            sign_changes > 1000,
            "{sign_changes} cases change sign along the hull"
        );
    }

    /// The derivatives with respect to `c` and `s` (dual numbers) equal the station loop's
    /// analytic ones, `Σ 2 |a_i| (1, x_i)` and `Σ 2 |a_i| x_i (1, x_i)`.
    #[test]
    fn derivatives_equal_the_station_loop() {
        let (x0, dx, n) = (-0.8, 0.08, 21);
        let sums = StripSums::new(x0, dx, n);
        for (c, s) in [(0.3, 1.1), (-0.2, 0.9), (0.5, -0.4), (1.0, 0.05)] {
            let (yc, mc) = sums.sums(Dual::new(c, 1.0), Dual::cst(s));
            let (ys, ms) = sums.sums(Dual::cst(c), Dual::new(s, 1.0));
            let (mut dyc, mut dys, mut dmc, mut dms) = (0.0, 0.0, 0.0, 0.0);
            for i in 0..n {
                let x = x0 + i as f64 * dx;
                let g = 2.0 * (c + s * x).abs();
                dyc += g;
                dys += g * x;
                dmc += g * x;
                dms += g * x * x;
            }
            for (got, want) in [(yc.eps, dyc), (ys.eps, dys), (mc.eps, dmc), (ms.eps, dms)] {
                assert!(
                    (got - want).abs() <= 1e-12 * (1.0 + want.abs()),
                    "{got} vs {want}"
                );
            }
        }
    }
}
