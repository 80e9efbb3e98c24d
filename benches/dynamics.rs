//! Right-hand-side evaluations and RK4 steps per second of the full REMUS 100 model and of the
//! plain 6-DOF model, each against a hand-written, fixed-size, f64-only version of the same
//! equations with a hand-written RK4 in this file. REMUS has three: `hand` is specialised to
//! its geometry (terms that are zero for REMUS are left out by hand) and sums the cross-flow
//! station by station as Fossen's code does, `hand_closed` is the same with the cross-flow
//! sums in closed form as the library evaluates them (the same algorithm on both sides), and
//! `hand_general` keeps the library's general actuator and added-mass formulas, so library vs
//! `hand_general` is the cost of the abstractions (generic scalar, traits, integrator engine)
//! and `hand_general` vs `hand` the cost of generality. Before timing, each hand-written RHS is
//! checked against the library's at a cruising, turning state (agreement to round-off). The
//! hand-written kernels take sine and cosine together (`libm::sincos`), as the library does:
//! the comparison is of the structure, not of a trigonometric shortcut only one side has.
//!
//! After criterion's groups, the paired comparison (see [`paired`] and
//! [`paired_processes`]): library and hand kernel interleaved, in five processes, the measure
//! of record for "the library no slower than the hand-written kernel" on a machine whose speed
//! drifts. `AUV_BENCH_KERNEL` runs one kernel for instruction counting (see [`count_mode`]).
//!
//! `cargo bench --bench dynamics` (short by default: 10 samples, 1 s each).

use std::hint::black_box;
use std::time::Duration;

use auv_core::actuators::Actuator;
use auv_core::integrate::{Integrator, Rk4};
use auv_core::plain::Plain6Dof;
use auv_core::system::System;
use auv_core::vehicle::{Vehicle, VehicleParams};
use criterion::{Criterion, Throughput, criterion_group};
use nalgebra::SVector;

const STEPS: u64 = 1000;
const DT: f64 = 0.02;

fn remus() -> Vehicle {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/vehicles/remus100.toml");
    let params: VehicleParams = toml::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    Vehicle::new(&params).unwrap()
}

/// REMUS 100 written out by hand (no generics, no loops over actuator lists): the equations of
/// `auv_core::vehicle` specialised to one propeller, a rudder and a stern plane, no current.
struct HandRemus {
    m: [[f64; 6]; 6],
    m_inv: [[f64; 6]; 6],
    ma: [f64; 6],
    dl: [f64; 6],
    decay: f64,
    cf_len: f64,
    cf_k: f64,
    cf_n: usize,
    // The station layout and power sums of the closed-form strip sums (`rhs_closed`).
    cf_x0: f64,
    cf_dx: f64,
    cf_stations: f64,
    cf_tot: [f64; 4],
    half_rho_s: f64,
    cd0: f64,
    cla: f64,
    kind: f64,
    wb: f64,
    arm: [f64; 3],
    prop: [f64; 8],
    wake: f64,
    n_max: f64,
    t_n: f64,
    rud: [f64; 5],
    ste: [f64; 5],
}

impl HandRemus {
    fn new(v: &Vehicle) -> Self {
        let d = v.damping();
        let cf = *d.crossflow().unwrap();
        let hl = *d.hull_lift_drag().unwrap();
        let rs = v.restoring();
        let rho = v.rho();
        let Actuator::Thruster(t) = v.actuators()[0] else {
            panic!()
        };
        let fin = |i: usize| {
            let Actuator::Fin(f) = v.actuators()[i] else {
                panic!()
            };
            [
                0.5 * rho * f.area_m2 * f.cl_delta,
                0.5 * rho * f.area_m2 * f.cd_delta2,
                f.position_m[0],
                f.delta_max_rad,
                f.time_constant_s,
            ]
        };
        Self {
            m: *v.mass_matrix(),
            m_inv: *v.mass_matrix_inverse(),
            ma: core::array::from_fn(|i| v.added_mass_matrix()[i][i]),
            dl: core::array::from_fn(|i| d.linear()[i][i]),
            decay: d.decay_rate_spm(),
            cf_len: cf.length_m,
            cf_k: -0.5 * rho * cf.height_m * cf.cd_2d * cf.length_m / cf.strips as f64,
            cf_n: cf.strips,
            cf_x0: -0.5 * cf.length_m,
            cf_dx: cf.length_m / cf.strips as f64,
            cf_stations: (cf.strips + 1) as f64,
            cf_tot: power_sums(
                -0.5 * cf.length_m,
                cf.length_m / cf.strips as f64,
                (cf.strips + 1) as f64,
            ),
            half_rho_s: 0.5 * rho * hl.area_m2,
            cd0: hl.cd_0,
            cla: d.hull_coefficients().0,
            kind: d.hull_coefficients().1,
            wb: rs.weight_n - rs.buoyancy_n,
            arm: core::array::from_fn(|i| rs.weight_n * rs.r_g[i] - rs.buoyancy_n * rs.r_b[i]),
            prop: [
                t.t_nn_forward,
                t.t_nu_forward,
                t.t_nn_reverse,
                t.t_nu_reverse,
                t.q_nn_forward,
                t.q_nu_forward,
                t.q_nn_reverse,
                t.q_nu_reverse,
            ],
            wake: t.wake_fraction,
            n_max: t.n_max_rps,
            t_n: t.time_constant_s,
            rud: fin(1),
            ste: fin(2),
        }
    }

    /// The right-hand side with Fossen's station loop for the cross-flow.
    #[inline(always)]
    fn rhs(&self, x: &[f64; 20], cmd: &[f64; 8]) -> [f64; 20] {
        self.rhs_with::<false>(x, cmd)
    }

    /// The right-hand side with the cross-flow strip sums in closed form, as the library
    /// evaluates them: the same algorithm on both sides.
    #[inline(always)]
    fn rhs_closed(&self, x: &[f64; 20], cmd: &[f64; 8]) -> [f64; 20] {
        self.rhs_with::<true>(x, cmd)
    }

    /// `(Σ a|a|, Σ a|a| x)` over the stations for `a = v + r x`, in closed form: `a` changes
    /// sign at most once along the hull, at station `t`; each side's sum is a quadratic in
    /// `v`, `r` with the power sums of its stations as coefficients.
    #[inline(always)]
    fn strip_sums(&self, v: f64, r: f64) -> (f64, f64) {
        let (x0, h, n1) = (self.cf_x0, self.cf_dx, self.cf_stations);
        let (sign, j) = if r != 0.0 {
            let t = (-(v + r * x0) / (r * h)).clamp(0.0, n1);
            let k = t as u64 as f64;
            (r.signum(), if t > k { k + 1.0 } else { k })
        } else if v >= 0.0 {
            (1.0, 0.0)
        } else {
            (1.0, n1)
        };
        let p = power_sums(x0, h, j);
        let d: [f64; 4] = core::array::from_fn(|k| sign * (self.cf_tot[k] - 2.0 * p[k]));
        (
            v * v * d[0] + 2.0 * v * r * d[1] + r * r * d[2],
            v * v * d[1] + 2.0 * v * r * d[2] + r * r * d[3],
        )
    }

    #[inline(always)]
    fn rhs_with<const CLOSED: bool>(&self, x: &[f64; 20], cmd: &[f64; 8]) -> [f64; 20] {
        let (sphi, cphi) = libm::sincos(x[3]);
        let (sth, cth) = libm::sincos(x[4]);
        let (spsi, cpsi) = libm::sincos(x[5]);
        let [u, v, w, p, q, r] = [x[6], x[7], x[8], x[9], x[10], x[11]];
        let ur2 = u * u + v * v + w * w;
        let ur = ur2.sqrt();
        // Linear damping with decay, hull lift/drag, cross-flow.
        let s = libm::exp(-self.decay * ur);
        let mut f = [
            -self.dl[0] * u * s,
            -self.dl[1] * v * s,
            -self.dl[2] * w,
            -self.dl[3] * p,
            -self.dl[4] * q,
            -self.dl[5] * r,
        ];
        let (yh, nh) = if CLOSED {
            self.strip_sums(v, r)
        } else {
            let dx = self.cf_len / self.cf_n as f64;
            let (mut yh, mut nh) = (0.0, 0.0);
            let mut xl = -0.5 * self.cf_len;
            for _ in 0..=self.cf_n {
                let vx = v + r * xl;
                let sq = vx * vx.abs();
                yh += sq;
                nh += sq * xl;
                xl += dx;
            }
            (yh, nh)
        };
        f[1] += yh * self.cf_k;
        f[5] += nh * self.cf_k;
        let uxz2 = u * u + w * w;
        let (ca, sa) = if uxz2 > 0.0 {
            let inv = 1.0 / uxz2.sqrt();
            (u * inv, w * inv)
        } else {
            (1.0, 0.0)
        };
        let cl = self.cla * libm::atan2(w, u.abs());
        let cd = self.cd0 + self.kind * cl * cl;
        let qd = ur2 * self.half_rho_s;
        f[0] += -ca * qd * cd + sa * qd * cl;
        f[2] += -sa * qd * cd - ca * qd * cl;
        // Coriolis of M, minus the Munk entries of M_A.
        let nu = [u, v, w, p, q, r];
        let mut pm = [0.0; 6];
        for i in 0..6 {
            pm[i] = (0..6).map(|j| self.m[i][j] * nu[j]).sum();
        }
        let (p1, p2) = ([pm[0], pm[1], pm[2]], [pm[3], pm[4], pm[5]]);
        let c = [
            q * p1[2] - r * p1[1],
            r * p1[0] - p * p1[2],
            p * p1[1] - q * p1[0],
            v * p1[2] - w * p1[1] + q * p2[2] - r * p2[1],
            w * p1[0] - u * p1[2] + r * p2[0] - p * p2[2],
            u * p1[1] - v * p1[0] + p * p2[1] - q * p2[0],
        ];
        let a1 = [self.ma[0] * u, self.ma[1] * v, self.ma[2] * w];
        let mk = [
            a1[2] * q - a1[1] * r,
            a1[0] * r,
            -a1[0] * q,
            0.0,
            -a1[2] * u + a1[0] * w,
            a1[1] * u - a1[0] * v,
        ];
        // Restoring.
        let k = [-sth, cth * sphi, cth * cphi];
        let a = self.arm;
        let g = [
            -self.wb * k[0],
            -self.wb * k[1],
            -self.wb * k[2],
            -(a[1] * k[2] - a[2] * k[1]),
            -(a[2] * k[0] - a[0] * k[2]),
            -(a[0] * k[1] - a[1] * k[0]),
        ];
        // Propeller (on the x axis through the CO), rudder, stern plane.
        let n = x[12].clamp(-self.n_max, self.n_max);
        let ua = ur * (1.0 - self.wake);
        let (nn, na) = (n * n.abs(), n.abs() * ua);
        let (thrust, torque) = if n > 0.0 {
            (
                nn * self.prop[0] + na * self.prop[1],
                nn * self.prop[4] + na * self.prop[5],
            )
        } else {
            (
                nn * self.prop[2] + na * self.prop[3],
                nn * self.prop[6] + na * self.prop[7],
            )
        };
        let dr = x[13].clamp(-self.rud[3], self.rud[3]);
        let uh2 = u * u + v * v;
        let (lr, drr) = (uh2 * self.rud[0] * dr, uh2 * self.rud[1] * dr * dr);
        let ds = x[14].clamp(-self.ste[3], self.ste[3]);
        let uv2 = u * u + w * w;
        let (ls, dss) = (uv2 * self.ste[0] * ds, uv2 * self.ste[1] * ds * ds);
        let tau = [
            thrust - drr - dss,
            lr,
            -ls,
            torque,
            // Stern lift -ls along z at x_s: M = -x_s Z.
            self.ste[2] * ls,
            self.rud[2] * lr,
        ];
        let mut rhs = [0.0; 6];
        for i in 0..6 {
            rhs[i] = tau[i] + f[i] - c[i] + mk[i] - g[i];
        }
        let mut out = [0.0; 20];
        for i in 0..6 {
            out[6 + i] = (0..6).map(|j| self.m_inv[i][j] * rhs[j]).sum();
        }
        // Kinematics.
        out[0] = cpsi * cth * u
            + (-spsi * cphi + cpsi * sth * sphi) * v
            + (spsi * sphi + cpsi * cphi * sth) * w;
        out[1] = spsi * cth * u
            + (cpsi * cphi + sphi * sth * spsi) * v
            + (-cpsi * sphi + sth * spsi * cphi) * w;
        out[2] = -sth * u + cth * sphi * v + cth * cphi * w;
        let tth = sth / cth;
        out[3] = p + sphi * tth * q + cphi * tth * r;
        out[4] = cphi * q - sphi * r;
        out[5] = sphi / cth * q + cphi / cth * r;
        // Actuator lags.
        out[12] = (cmd[0].clamp(-self.n_max, self.n_max) - x[12]) / self.t_n;
        out[13] = (cmd[1].clamp(-self.rud[3], self.rud[3]) - x[13]) / self.rud[4];
        out[14] = (cmd[2].clamp(-self.ste[3], self.ste[3]) - x[14]) / self.ste[4];
        out
    }
}

/// REMUS 100 by hand in the library's general form (actuators with arbitrary position,
/// direction and hinge axis; full `M_A` rows for the Munk terms), f64 arrays, no traits or
/// generics: the difference to the library is the cost of the abstractions alone.
struct HandGeneral {
    base: HandRemus,
    ma_top: [[f64; 6]; 3],
    rho: f64,
    acts: Vec<Actuator>,
}

impl HandGeneral {
    fn new(v: &Vehicle) -> Self {
        Self {
            base: HandRemus::new(v),
            ma_top: [
                v.added_mass_matrix()[0],
                v.added_mass_matrix()[1],
                v.added_mass_matrix()[2],
            ],
            rho: v.rho(),
            acts: v.actuators().to_vec(),
        }
    }

    #[inline(always)]
    fn rhs(&self, x: &[f64; 20], cmd: &[f64; 8]) -> [f64; 20] {
        let b = &self.base;
        let (sphi, cphi) = libm::sincos(x[3]);
        let (sth, cth) = libm::sincos(x[4]);
        let (spsi, cpsi) = libm::sincos(x[5]);
        let nu = [x[6], x[7], x[8], x[9], x[10], x[11]];
        let [u, v, w, p, q, r] = nu;
        let ur2 = u * u + v * v + w * w;
        let ur = ur2.sqrt();
        let s = libm::exp(-b.decay * ur);
        let mut f = [
            -b.dl[0] * u * s,
            -b.dl[1] * v * s,
            -b.dl[2] * w,
            -b.dl[3] * p,
            -b.dl[4] * q,
            -b.dl[5] * r,
        ];
        let dx = b.cf_len / b.cf_n as f64;
        let (mut yh, mut nh) = (0.0, 0.0);
        let mut xl = -0.5 * b.cf_len;
        for _ in 0..=b.cf_n {
            let vx = v + r * xl;
            let sq = vx * vx.abs();
            yh += sq;
            nh += sq * xl;
            xl += dx;
        }
        f[1] += yh * b.cf_k;
        f[5] += nh * b.cf_k;
        let uxz2 = u * u + w * w;
        let (ca, sa) = if uxz2 > 0.0 {
            let inv = 1.0 / uxz2.sqrt();
            (u * inv, w * inv)
        } else {
            (1.0, 0.0)
        };
        let cl = b.cla * libm::atan2(w, u.abs());
        let cd = b.cd0 + b.kind * cl * cl;
        let qd = ur2 * b.half_rho_s;
        f[0] += -ca * qd * cd + sa * qd * cl;
        f[2] += -sa * qd * cd - ca * qd * cl;
        let mut pm = [0.0; 6];
        for i in 0..6 {
            pm[i] = (0..6).map(|j| b.m[i][j] * nu[j]).sum();
        }
        let cross = |a: [f64; 3], c: [f64; 3]| {
            [
                a[1] * c[2] - a[2] * c[1],
                a[2] * c[0] - a[0] * c[2],
                a[0] * c[1] - a[1] * c[0],
            ]
        };
        let (vv, ww) = ([u, v, w], [p, q, r]);
        let (p1, p2) = ([pm[0], pm[1], pm[2]], [pm[3], pm[4], pm[5]]);
        let (c1, c2, c3) = (cross(ww, p1), cross(vv, p1), cross(ww, p2));
        let c = [
            c1[0],
            c1[1],
            c1[2],
            c2[0] + c3[0],
            c2[1] + c3[1],
            c2[2] + c3[2],
        ];
        let a1: [f64; 3] =
            core::array::from_fn(|i| (0..6).map(|j| self.ma_top[i][j] * nu[j]).sum());
        let mk = [
            a1[2] * q - a1[1] * r,
            a1[0] * r,
            -a1[0] * q,
            0.0,
            -a1[2] * u + a1[0] * w,
            a1[1] * u - a1[0] * v,
        ];
        let k = [-sth, cth * sphi, cth * cphi];
        let m = cross(b.arm, k);
        let g = [
            -b.wb * k[0],
            -b.wb * k[1],
            -b.wb * k[2],
            -m[0],
            -m[1],
            -m[2],
        ];
        let mut tau = [0.0; 6];
        let mut adot = [0.0; 8];
        for (i, act) in self.acts.iter().enumerate() {
            let st = x[12 + i];
            let (force, pos, torque_dir, torque, lim, tc) = match act {
                Actuator::Thruster(t) => {
                    let n = st.clamp(-t.n_max_rps, t.n_max_rps);
                    let ua = ur * (1.0 - t.wake_fraction);
                    let (nn, na) = (n * n.abs(), n.abs() * ua);
                    let (th, tq) = if n > 0.0 {
                        (
                            nn * t.t_nn_forward + na * t.t_nu_forward,
                            nn * t.q_nn_forward + na * t.q_nu_forward,
                        )
                    } else {
                        (
                            nn * t.t_nn_reverse + na * t.t_nu_reverse,
                            nn * t.q_nn_reverse + na * t.q_nu_reverse,
                        )
                    };
                    let d = t.direction;
                    (
                        [th * d[0], th * d[1], th * d[2]],
                        t.position_m,
                        d,
                        tq,
                        t.n_max_rps,
                        t.time_constant_s,
                    )
                }
                Actuator::Fin(fi) => {
                    let de = st.clamp(-fi.delta_max_rad, fi.delta_max_rad);
                    let h = fi.hinge_axis;
                    let al = u * h[0] + v * h[1] + w * h[2];
                    let qf = (ur2 - al * al) * 0.5 * self.rho * fi.area_m2;
                    let (lift, drag) = (qf * fi.cl_delta * de, qf * fi.cd_delta2 * de * de);
                    let l = fi.lift_direction;
                    (
                        [lift * l[0] - drag, lift * l[1], lift * l[2]],
                        fi.position_m,
                        [0.0; 3],
                        0.0,
                        fi.delta_max_rad,
                        fi.time_constant_s,
                    )
                }
                Actuator::Wrench(_) => unreachable!("REMUS 100 has thrusters and fins only"),
            };
            let mo = cross(pos, force);
            for j in 0..3 {
                tau[j] += force[j];
                tau[3 + j] += mo[j] + torque * torque_dir[j];
            }
            adot[i] = (cmd[i].clamp(-lim, lim) - st) / tc;
        }
        let mut rhs = [0.0; 6];
        for i in 0..6 {
            rhs[i] = tau[i] + f[i] - c[i] + mk[i] - g[i];
        }
        let mut out = [0.0; 20];
        for i in 0..6 {
            out[6 + i] = (0..6).map(|j| b.m_inv[i][j] * rhs[j]).sum();
        }
        out[0] = cpsi * cth * u
            + (-spsi * cphi + cpsi * sth * sphi) * v
            + (spsi * sphi + cpsi * cphi * sth) * w;
        out[1] = spsi * cth * u
            + (cpsi * cphi + sphi * sth * spsi) * v
            + (-cpsi * sphi + sth * spsi * cphi) * w;
        out[2] = -sth * u + cth * sphi * v + cth * cphi * w;
        let tth = sth / cth;
        out[3] = p + sphi * tth * q + cphi * tth * r;
        out[4] = cphi * q - sphi * r;
        out[5] = sphi / cth * q + cphi / cth * r;
        out[12..20].copy_from_slice(&adot);
        out
    }
}

/// The plain 6-DOF model by hand.
struct HandPlain {
    inv_m: [f64; 6],
    m: [f64; 6],
    d1: [f64; 6],
    d2: [f64; 6],
    wb: f64,
    arm: [f64; 3],
}

impl HandPlain {
    fn new(p: &Plain6Dof) -> Self {
        let rs = p.restoring;
        Self {
            inv_m: p.mass.map(|m| 1.0 / m),
            m: p.mass,
            d1: p.linear,
            d2: p.quadratic,
            wb: rs.weight_n - rs.buoyancy_n,
            arm: core::array::from_fn(|i| rs.weight_n * rs.r_g[i] - rs.buoyancy_n * rs.r_b[i]),
        }
    }

    #[inline(always)]
    fn rhs(&self, x: &[f64; 12], tau: &[f64; 6]) -> [f64; 12] {
        let (sphi, cphi) = libm::sincos(x[3]);
        let (sth, cth) = libm::sincos(x[4]);
        let (spsi, cpsi) = libm::sincos(x[5]);
        let [u, v, w, p, q, r] = [x[6], x[7], x[8], x[9], x[10], x[11]];
        let m = &self.m;
        let (p1, p2) = (
            [m[0] * u, m[1] * v, m[2] * w],
            [m[3] * p, m[4] * q, m[5] * r],
        );
        let c = [
            q * p1[2] - r * p1[1],
            r * p1[0] - p * p1[2],
            p * p1[1] - q * p1[0],
            v * p1[2] - w * p1[1] + q * p2[2] - r * p2[1],
            w * p1[0] - u * p1[2] + r * p2[0] - p * p2[2],
            u * p1[1] - v * p1[0] + p * p2[1] - q * p2[0],
        ];
        let k = [-sth, cth * sphi, cth * cphi];
        let a = self.arm;
        let g = [
            -self.wb * k[0],
            -self.wb * k[1],
            -self.wb * k[2],
            -(a[1] * k[2] - a[2] * k[1]),
            -(a[2] * k[0] - a[0] * k[2]),
            -(a[0] * k[1] - a[1] * k[0]),
        ];
        let nu = [u, v, w, p, q, r];
        let mut out = [0.0; 12];
        for i in 0..6 {
            let d = self.d1[i] * nu[i] + self.d2[i] * nu[i] * nu[i].abs();
            out[6 + i] = (tau[i] - c[i] - d - g[i]) * self.inv_m[i];
        }
        out[0] = cpsi * cth * u
            + (-spsi * cphi + cpsi * sth * sphi) * v
            + (spsi * sphi + cpsi * cphi * sth) * w;
        out[1] = spsi * cth * u
            + (cpsi * cphi + sphi * sth * spsi) * v
            + (-cpsi * sphi + sth * spsi * cphi) * w;
        out[2] = -sth * u + cth * sphi * v + cth * cphi * w;
        let tth = sth / cth;
        out[3] = p + sphi * tth * q + cphi * tth * r;
        out[4] = cphi * q - sphi * r;
        out[5] = sphi / cth * q + cphi / cth * r;
        out
    }
}

/// `Σ_{i<j} x_i^k`, `k = 0..3`, for the stations `x_i = x0 + i h` (Faulhaber's sums of `i^m`).
fn power_sums(x0: f64, h: f64, j: f64) -> [f64; 4] {
    let s1 = 0.5 * j * (j - 1.0);
    let s2 = (j - 1.0) * j * (2.0 * j - 1.0) / 6.0;
    let s3 = s1 * s1;
    [
        j,
        x0 * j + h * s1,
        x0 * x0 * j + 2.0 * x0 * h * s1 + h * h * s2,
        x0 * x0 * x0 * j + 3.0 * x0 * x0 * h * s1 + 3.0 * x0 * h * h * s2 + h * h * h * s3,
    ]
}

/// Classical RK4 on a fixed-size array.
#[inline(always)]
fn hand_rk4<const N: usize, F: Fn(&[f64; N]) -> [f64; N]>(f: &F, x: &mut [f64; N], h: f64) {
    let k1 = f(x);
    let mut y = [0.0; N];
    for i in 0..N {
        y[i] = x[i] + 0.5 * h * k1[i];
    }
    let k2 = f(&y);
    for i in 0..N {
        y[i] = x[i] + 0.5 * h * k2[i];
    }
    let k3 = f(&y);
    for i in 0..N {
        y[i] = x[i] + h * k3[i];
    }
    let k4 = f(&y);
    for i in 0..N {
        x[i] += h / 6.0 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
    }
}

/// A cruising, turning, slightly rolled and pitched state.
fn remus_state() -> [f64; 20] {
    let mut x = [0.0; 20];
    let vals = [
        1.0, 2.0, 3.0, 0.05, -0.04, 0.7, 2.3, -0.15, 0.05, 0.01, 0.02, 0.06, 24.0, -0.08, 0.03,
    ];
    x[..vals.len()].copy_from_slice(&vals);
    x
}

fn check_same<const N: usize>(a: &[f64; N], b: &[f64]) {
    for i in 0..N {
        let tol = 1e-12 * (1.0 + a[i].abs());
        assert!(
            (a[i] - b[i]).abs() < tol,
            "state {i}: hand {} library {}",
            a[i],
            b[i]
        );
    }
}

/// One criterion group: each benchmark runs [`STEPS`] steps of one of the [`Kernels`],
/// labelled `(benchmark, kernel)`.
fn bench_group(c: &mut Criterion, group: &str, benches: &[(&str, &str)]) {
    let mut k = Kernels::new();
    let mut g = c.benchmark_group(group);
    g.throughput(Throughput::Elements(STEPS));
    for &(label, kernel) in benches {
        g.bench_function(label, |b| b.iter(|| k.run(kernel, STEPS)));
    }
    g.finish();
}

fn bench_remus(c: &mut Criterion) {
    bench_group(
        c,
        "remus100",
        &[
            ("rhs/library", "remus_rhs_library"),
            ("rhs/hand", "remus_rhs_hand"),
            ("rhs/hand_general", "remus_rhs_hand_general"),
            ("rk4_step/library", "remus_library"),
            ("rk4_step/hand", "remus_hand"),
            ("rk4_step/hand_general", "remus_hand_general"),
        ],
    );
}

fn bench_plain(c: &mut Criterion) {
    bench_group(
        c,
        "plain6dof",
        &[
            ("rhs/library", "plain_rhs_library"),
            ("rhs/hand", "plain_rhs_hand"),
            ("rk4_step/library", "plain_library"),
            ("rk4_step/hand", "plain_hand"),
        ],
    );
}

fn config() -> Criterion {
    Criterion::default()
        .sample_size(10)
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(1))
}

criterion_group! {
    name = benches;
    config = config();
    targets = bench_remus, bench_plain
}
/// The kernels of the benchmarks above, each run for a given number of steps from the same
/// start: RK4 steps `<remus|plain>_<library|hand>` (and `remus_hand_closed`,
/// `remus_hand_general`), right-hand-side evaluations `<remus|plain>_rhs_<library|hand>` (and
/// `remus_rhs_hand_closed`; the loops of the `rhs/*` benchmarks). Every run starts from the
/// same state, so every batch integrates the same trajectory.
struct Kernels {
    veh: Vehicle,
    hand: HandRemus,
    general: HandGeneral,
    x0: [f64; 20],
    cmd: [f64; 8],
    xs: SVector<f64, 20>,
    us: SVector<f64, 8>,
    rk_remus: Rk4<SVector<f64, 20>>,
    m: Plain6Dof,
    hp: HandPlain,
    p0: [f64; 12],
    tau: [f64; 6],
    ps: SVector<f64, 12>,
    ts: SVector<f64, 6>,
    rk_plain: Rk4<SVector<f64, 12>>,
}

impl Kernels {
    fn new() -> Self {
        let veh = remus();
        let x0 = remus_state();
        let mut cmd = [0.0; 8];
        cmd[..3].copy_from_slice(&[25.4, -0.087, 0.0]);
        let xs = SVector::<f64, 20>::from_column_slice(&x0);
        let m = Plain6Dof::matsya2();
        let p0 = [
            0.0, 0.0, 1.0, 0.1, -0.05, 0.3, 0.4, 0.05, -0.02, 0.02, 0.01, 0.05,
        ];
        let ps = SVector::<f64, 12>::from_column_slice(&p0);
        let tau = [10.0, 2.0, -1.0, 0.1, 0.2, 0.3];
        let me = Self {
            hand: HandRemus::new(&veh),
            general: HandGeneral::new(&veh),
            us: SVector::<f64, 8>::from_column_slice(&cmd),
            rk_remus: Rk4::rk4(DT, &xs),
            hp: HandPlain::new(&m),
            ts: SVector::<f64, 6>::from_column_slice(&tau),
            rk_plain: Rk4::rk4(DT, &ps),
            veh,
            x0,
            cmd,
            xs,
            m,
            p0,
            tau,
            ps,
        };
        me.check();
        me
    }

    /// Each hand-written RHS against the library's at the start state (agreement to
    /// round-off), before anything is timed.
    fn check(&self) {
        let mut d = self.xs;
        self.veh.rhs(0.0, &self.xs, &self.us, &mut d);
        check_same(&self.hand.rhs(&self.x0, &self.cmd), d.as_slice());
        check_same(&self.hand.rhs_closed(&self.x0, &self.cmd), d.as_slice());
        check_same(&self.general.rhs(&self.x0, &self.cmd), d.as_slice());
        let mut d = self.ps;
        self.m.rhs(0.0, &self.ps, &self.ts, &mut d);
        check_same(&self.hp.rhs(&self.p0, &self.tau), d.as_slice());
    }

    /// Runs `steps` of `kernel`; the result goes through `black_box`. Each kernel is its own
    /// function, not inlined here, so that its loop is compiled (and can be read in a profile)
    /// on its own.
    fn run(&mut self, kernel: &str, steps: u64) {
        match kernel {
            "remus_library" => black_box(remus_library(
                &self.veh,
                &mut self.rk_remus,
                &self.xs,
                &self.us,
                steps,
            )),
            "remus_hand" => black_box(remus_hand(&self.hand, &self.x0, &self.cmd, steps)),
            "remus_hand_closed" => {
                black_box(remus_hand_closed(&self.hand, &self.x0, &self.cmd, steps))
            }
            "remus_rhs_hand_closed" => black_box(remus_rhs_hand_closed(
                &self.hand, &self.x0, &self.cmd, steps,
            )),
            "remus_hand_general" => black_box(remus_hand_general(
                &self.general,
                &self.x0,
                &self.cmd,
                steps,
            )),
            "plain_library" => black_box(plain_library(
                &self.m,
                &mut self.rk_plain,
                &self.ps,
                &self.ts,
                steps,
            )),
            "plain_hand" => black_box(plain_hand(&self.hp, &self.p0, &self.tau, steps)),
            "remus_rhs_library" => {
                black_box(remus_rhs_library(&self.veh, &self.xs, &self.us, steps))
            }
            "remus_rhs_hand" => black_box(remus_rhs_hand(&self.hand, &self.x0, &self.cmd, steps)),
            "remus_rhs_hand_general" => black_box(remus_rhs_hand_general(
                &self.general,
                &self.x0,
                &self.cmd,
                steps,
            )),
            "plain_rhs_library" => black_box(plain_rhs_library(&self.m, &self.ps, &self.ts, steps)),
            "plain_rhs_hand" => black_box(plain_rhs_hand(&self.hp, &self.p0, &self.tau, steps)),
            other => panic!("unknown kernel {other}"),
        };
    }
}

#[inline(never)]
fn remus_library(
    veh: &Vehicle,
    rk: &mut Rk4<SVector<f64, 20>>,
    xs: &SVector<f64, 20>,
    us: &SVector<f64, 8>,
    steps: u64,
) -> f64 {
    let (mut x, mut t) = (*xs, 0.0);
    for _ in 0..steps {
        rk.step(veh, &mut t, &mut x, us, f64::INFINITY).unwrap();
    }
    x.sum()
}

#[inline(never)]
fn remus_hand(hand: &HandRemus, x0: &[f64; 20], cmd: &[f64; 8], steps: u64) -> f64 {
    hand_rk4_run(|x| hand.rhs(x, cmd), x0, steps)
}

#[inline(never)]
fn remus_hand_closed(hand: &HandRemus, x0: &[f64; 20], cmd: &[f64; 8], steps: u64) -> f64 {
    hand_rk4_run(|x| hand.rhs_closed(x, cmd), x0, steps)
}

#[inline(never)]
fn remus_rhs_hand_closed(hand: &HandRemus, x0: &[f64; 20], cmd: &[f64; 8], steps: u64) -> f64 {
    hand_rhs_run(|x| hand.rhs_closed(x, cmd), x0, steps)
}

#[inline(never)]
fn remus_hand_general(general: &HandGeneral, x0: &[f64; 20], cmd: &[f64; 8], steps: u64) -> f64 {
    hand_rk4_run(|x| general.rhs(x, cmd), x0, steps)
}

#[inline(never)]
fn remus_rhs_hand_general(
    general: &HandGeneral,
    x0: &[f64; 20],
    cmd: &[f64; 8],
    steps: u64,
) -> f64 {
    hand_rhs_run(|x| general.rhs(x, cmd), x0, steps)
}

#[inline(never)]
fn plain_library(
    m: &Plain6Dof,
    rk: &mut Rk4<SVector<f64, 12>>,
    ps: &SVector<f64, 12>,
    ts: &SVector<f64, 6>,
    steps: u64,
) -> f64 {
    let (mut x, mut t) = (*ps, 0.0);
    for _ in 0..steps {
        rk.step(m, &mut t, &mut x, ts, f64::INFINITY).unwrap();
    }
    x.sum()
}

#[inline(never)]
fn plain_hand(hp: &HandPlain, p0: &[f64; 12], tau: &[f64; 6], steps: u64) -> f64 {
    hand_rk4_run(|x| hp.rhs(x, tau), p0, steps)
}

#[inline(never)]
fn remus_rhs_library(
    veh: &Vehicle,
    xs: &SVector<f64, 20>,
    us: &SVector<f64, 8>,
    steps: u64,
) -> f64 {
    let (mut x, mut d, mut acc) = (*xs, *xs, 0.0);
    for _ in 0..steps {
        veh.rhs(0.0, black_box(&x), us, &mut d);
        acc += black_box(&d)[6];
        x[5] += 1e-9;
    }
    acc
}

#[inline(never)]
fn remus_rhs_hand(hand: &HandRemus, x0: &[f64; 20], cmd: &[f64; 8], steps: u64) -> f64 {
    hand_rhs_run(|x| hand.rhs(x, cmd), x0, steps)
}

#[inline(never)]
fn plain_rhs_library(
    m: &Plain6Dof,
    ps: &SVector<f64, 12>,
    ts: &SVector<f64, 6>,
    steps: u64,
) -> f64 {
    let (mut x, mut d, mut acc) = (*ps, *ps, 0.0);
    for _ in 0..steps {
        m.rhs(0.0, black_box(&x), ts, &mut d);
        acc += black_box(&d)[6];
        x[5] += 1e-9;
    }
    acc
}

#[inline(never)]
fn plain_rhs_hand(hp: &HandPlain, p0: &[f64; 12], tau: &[f64; 6], steps: u64) -> f64 {
    hand_rhs_run(|x| hp.rhs(x, tau), p0, steps)
}

/// `steps` hand-written RK4 steps of `f` from `x0`.
#[inline(always)]
fn hand_rk4_run<const N: usize>(
    f: impl Fn(&[f64; N]) -> [f64; N],
    x0: &[f64; N],
    steps: u64,
) -> f64 {
    let mut x = *x0;
    for _ in 0..steps {
        hand_rk4(&f, &mut x, DT);
    }
    x.iter().sum()
}

/// `steps` evaluations of the hand-written right-hand side `f` from `x0`, the heading nudged
/// by 1e-9 rad each time (the loop of the library's `*_rhs_library` kernels).
#[inline(always)]
fn hand_rhs_run<const N: usize>(
    f: impl Fn(&[f64; N]) -> [f64; N],
    x0: &[f64; N],
    steps: u64,
) -> f64 {
    let (mut x, mut acc) = (*x0, 0.0);
    for _ in 0..steps {
        let o = f(black_box(&x));
        acc += black_box(&o)[6];
        x[5] += 1e-9;
    }
    acc
}

/// The pairs of the paired comparison: library kernel, hand kernel, steps per batch (about
/// half a millisecond each).
const PAIRS: [(&str, &str, u64); 7] = [
    ("remus_library", "remus_hand", 1000),
    ("remus_library", "remus_hand_closed", 1000),
    ("remus_library", "remus_hand_general", 1000),
    ("plain_library", "plain_hand", 3000),
    ("remus_rhs_library", "remus_rhs_hand", 5000),
    ("remus_rhs_library", "remus_rhs_hand_closed", 5000),
    ("plain_rhs_library", "plain_rhs_hand", 15000),
];

/// Library against hand-written kernel, interleaved in one process so that the machine's drift
/// (±10-20 % over minutes here) falls on both alike: `rounds` pairs of batches of `steps`,
/// alternating which kernel goes first (ABBA), each pair giving the ratio of the library's time
/// to the hand kernel's. Prints the median ratio with a distribution-free 95 % confidence
/// interval for it (the order statistics at ranks n/2 ± 0.98 sqrt(n)), and returns the median.
/// A ratio below 1 means the library is faster.
fn paired(k: &mut Kernels, library: &str, hand: &str, steps: u64, rounds: usize) -> f64 {
    let time = |k: &mut Kernels, name: &str| {
        let t = std::time::Instant::now();
        k.run(name, steps);
        t.elapsed().as_secs_f64()
    };
    // Warm-up: caches, branch predictors and the CPU's clock settle before the first pair.
    for _ in 0..rounds.div_ceil(10) {
        time(k, library);
        time(k, hand);
    }
    let mut ratios: Vec<f64> = (0..rounds)
        .map(|i| {
            let (tl, th) = if i % 2 == 0 {
                let tl = time(k, library);
                (tl, time(k, hand))
            } else {
                let th = time(k, hand);
                (time(k, library), th)
            };
            tl / th
        })
        .collect();
    ratios.sort_by(f64::total_cmp);
    let n = ratios.len();
    let half = 0.98 * (n as f64).sqrt();
    let lo = ((n as f64 / 2.0 - half).floor().max(0.0)) as usize;
    let hi = ((n as f64 / 2.0 + half).ceil() as usize).min(n - 1);
    println!(
        "paired {library:>18} / {hand:<18} {steps:>6} steps x {rounds} rounds: \
         time ratio {:.3} (95 % CI {:.3}-{:.3})",
        ratios[n / 2],
        ratios[lo],
        ratios[hi]
    );
    ratios[n / 2]
}

/// The paired comparison in `procs` separate processes (this binary, re-run with
/// `AUV_BENCH_PAIRED=child`): the within-process interval above is narrow, but where the code
/// and stack land in memory changes from one process to the next and moves the ratio by a
/// few per cent, so the spread over processes is the honest uncertainty. Prints, per pair,
/// the median over processes and their range.
fn paired_processes(procs: usize) {
    let exe = std::env::current_exe().expect("the bench binary's path");
    let mut medians = vec![Vec::new(); PAIRS.len()];
    for _ in 0..procs {
        let out = std::process::Command::new(&exe)
            .env("AUV_BENCH_PAIRED", "child")
            .output()
            .expect("the bench binary re-runs itself");
        assert!(out.status.success(), "paired child failed: {out:?}");
        let text = String::from_utf8_lossy(&out.stdout);
        for line in text.lines().filter_map(|l| l.strip_prefix("median ")) {
            let mut it = line.split_whitespace();
            let (i, r) = (it.next().unwrap(), it.next().unwrap());
            medians[i.parse::<usize>().unwrap()].push(r.parse::<f64>().unwrap());
        }
    }
    println!(
        "paired comparison, library time / hand time (< 1: the library is faster), {procs} processes:"
    );
    for ((library, hand, _), mut m) in PAIRS.into_iter().zip(medians) {
        m.sort_by(f64::total_cmp);
        println!(
            "  {library:>18} / {hand:<22} median {:.3}, range {:.3}-{:.3}",
            m[m.len() / 2],
            m[0],
            m[m.len() - 1]
        );
    }
}

/// `AUV_BENCH_KERNEL=<kernel> AUV_BENCH_STEPS=N` runs N steps of that kernel and exits
/// (instruction-count mode: under `valgrind --tool=cachegrind`, the difference of the
/// instruction totals of two step counts divided by their difference is the instructions per
/// step, deterministic for a given binary). The steps run in batches of [`STEPS`] from the
/// same start, as in the timed benchmarks: one long run would turn the vehicle through
/// thousands of radians of heading (slower sines and cosines) and let the actuator lags decay
/// into subnormal numbers.
fn count_mode(kernel: &str, steps: u64) {
    let mut k = Kernels::new();
    for _ in 0..steps / STEPS {
        k.run(kernel, STEPS);
    }
    k.run(kernel, steps % STEPS);
}

fn main() {
    if let Ok(kernel) = std::env::var("AUV_BENCH_KERNEL") {
        let steps = std::env::var("AUV_BENCH_STEPS")
            .ok()
            .and_then(|s| s.parse().ok())
            .unwrap_or(10_000);
        count_mode(&kernel, steps);
        return;
    }
    // The comparison of record for "the library no slower than the hand-written kernel":
    // interleaved, so drift cancels; each process prints its pairs, the parent the summary.
    if std::env::var("AUV_BENCH_PAIRED").as_deref() == Ok("child") {
        let rounds = std::env::var("AUV_BENCH_PAIRED_ROUNDS")
            .ok()
            .and_then(|s| s.parse().ok())
            .unwrap_or(201);
        let mut k = Kernels::new();
        for (i, (library, hand, steps)) in PAIRS.into_iter().enumerate() {
            let m = paired(&mut k, library, hand, steps, rounds);
            println!("median {i} {m}");
        }
        return;
    }
    benches();
    Criterion::default().configure_from_args().final_summary();
    let procs = std::env::var("AUV_BENCH_PAIRED_PROCS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(5);
    paired_processes(procs);
}
