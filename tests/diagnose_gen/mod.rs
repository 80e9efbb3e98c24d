//! Test-data generator for `auv diagnose`: a steering truth model with hidden effects,
//! written here independently of the effect wrappers in `auv_ident::diagnose` (so a wrong
//! extension cannot agree with a wrong truth), simulated with auv-core's Dormand-Prince
//! integrator between the samples, with a discrete autopilot deciding the rudder at each
//! (jittered) sample time: zig-zags, sustained turns, heading changes, random steps, and
//! surge speed changes.
//!
//! Truth (states `v r psi u p phi`, rudder `d` after the actuator effects):
//!
//! ```text
//! d    = clamp((cmd(t - tau_d) + delta_0) (1 + k_asym sign), -delta_max, delta_max)
//! v'   = s_a (a11 v + a12 r) + s_b b1 d + d_vv |v|v + Y_0 + Y_phi phi
//! r'   = s_a (a21 v + a22 r) + s_b b2 d + d_rr |r|r + N_phi phi
//! psi' = r
//! u'   = (u_cmd - u) / T_u - k_rr r^2          (only with a speed variation; else u = u0)
//! p'   = -w^2 phi - 2 zeta w p + K u r,  phi' = p   (roll driven by the turn)
//! ```
//!
//! with `s_a = u/u0`, `s_b = (u/u0)^2` when the speed variation is on (seed 001 eq. 16), and
//! measurements `v + V_c sin(beta_c - psi)`, `u + V_c cos(beta_c - psi)`, `r + b_r`, `psi`,
//! each with white Gaussian noise.

#![allow(dead_code)]

use auv_core::integrate::{Dopri5, Integrator, StepControl};
use auv_core::models::Steering;
use auv_core::system::System;
use auv_ident::data::Experiment;
use auv_ident::test_models::{SplitMix64, jittered_times};
use nalgebra::SVector;

type X = SVector<f64, 6>;

/// The hidden effects (None / zero: absent).
#[derive(Debug, Clone, Default)]
pub struct Hidden {
    /// Speed drop in turns and speed changes: `(k_rr, T_u)`; coefficients scale with u.
    pub speed: Option<(f64, f64)>,
    /// Ocean current `(V_c m/s, beta_c rad)`.
    pub current: Option<(f64, f64)>,
    /// Quadratic damping `(d_vv, d_rr)`.
    pub quad: Option<(f64, f64)>,
    /// Rudder limit, rad.
    pub saturation: Option<f64>,
    /// Dead time, s.
    pub delay: Option<f64>,
    /// Rudder zero offset, rad.
    pub offset: Option<f64>,
    /// Yaw-rate gyro bias, rad/s.
    pub bias_r: Option<f64>,
    /// Rudder asymmetry `k_asym`.
    pub asym: Option<f64>,
    /// Constant sway acceleration, m/s^2.
    pub sway: Option<f64>,
    /// Roll coupling `(Y_phi, N_phi)`.
    pub roll: Option<(f64, f64)>,
}

/// When the commands switch, against the logged rows.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub enum Sampling {
    /// The autopilot decides at each (jittered: 30%, cumulative) sample instant and the
    /// row logs that decision: a switch is exactly at its row.
    #[default]
    Rows,
    /// The autopilot decides on its own clock (`k dt`); the rows are taken at `k dt` jittered
    /// by up to `jitter dt` either way and log the command in effect. A switch then
    /// appears in the log at the first row after it: on time when the row is late, one
    /// interval late when it is early (issue 13's records).
    Clock {
        /// Largest row offset from the clock, in sample intervals (0.2: +-20%).
        jitter: f64,
    },
}

/// The truth: lumped steering plus hidden effects.
#[derive(Debug, Clone)]
pub struct Truth {
    /// Lumped coefficients at `u0`.
    pub steering: Steering,
    /// Cruise speed, m/s.
    pub u0: f64,
    /// Hidden effects.
    pub hidden: Hidden,
    /// Command timing against the rows.
    pub sampling: Sampling,
}

impl Truth {
    /// The reference vehicle of auv-ident's tests (a 2 m AUV at 1.5 m/s) with `hidden`.
    pub fn reference(hidden: Hidden) -> Self {
        Self {
            steering: auv_ident::test_models::reference_steering(),
            u0: 1.5,
            hidden,
            sampling: Sampling::Rows,
        }
    }

    /// The steering of issue 13's records (time constants of about 1 s: modes at -0.62 and
    /// -1.48 1/s) at 1.5 m/s, with `hidden`.
    pub fn issue13(hidden: Hidden) -> Self {
        Self {
            steering: Steering {
                u0: Some(1.5),
                a11: -0.9,
                a12: -1.1,
                a21: -0.25,
                a22: -1.2,
                b1: 0.25,
                b2: -1.0,
            },
            u0: 1.5,
            hidden,
            sampling: Sampling::Rows,
        }
    }

    /// The same truth with another command timing.
    pub fn sampled(mut self, sampling: Sampling) -> Self {
        self.sampling = sampling;
        self
    }

    /// HUGIN 4500 (seed 001 eq. 30, the Gauss-Newton estimate) at 1.9 m/s with `hidden`.
    ///
    /// The seed's numbers are not in consistent SI units: their steady yaw-rate gain is
    /// about -35 (rad/s)/rad, 200 deg/s for 5 deg of rudder, and `a11 = 1.529` is positive (an
    /// unstable sway mode on its own; the coupled system is stable, with modes at -0.095 and
    /// -3.73 1/s). They are used as given, with rudder commands of at most 0.005 rad so that
    /// the yaw rates stay near 0.15 rad/s.
    pub fn hugin(hidden: Hidden) -> Self {
        Self {
            steering: Steering {
                u0: Some(1.9),
                a11: 1.529,
                a12: 0.190,
                a21: -44.970,
                a22: -5.355,
                b1: 1.490,
                b2: -35.586,
            },
            u0: 1.9,
            hidden,
            sampling: Sampling::Rows,
        }
    }

    fn effective_rudder(&self, cmd: f64) -> f64 {
        let h = &self.hidden;
        let mut d = cmd + h.offset.unwrap_or(0.0);
        if let Some(k) = h.asym {
            d *= 1.0 + k * d.signum() * f64::from(u8::from(d != 0.0));
        }
        if let Some(l) = h.saturation {
            d = d.clamp(-l, l);
        }
        d
    }
}

/// Input over one integration piece: logged (delayed) command (rad) and speed set-point (m/s).
#[derive(Debug, Clone, Copy)]
pub struct Piece {
    pub cmd: f64,
    pub u_cmd: f64,
}

impl System for Truth {
    type State = X;
    type Input = Piece;

    fn rhs(&self, _t: f64, x: &X, inp: &Piece, dx: &mut X) {
        let s = &self.steering;
        let h = &self.hidden;
        let (v, r, u, p, phi) = (x[0], x[1], x[3], x[4], x[5]);
        let d = self.effective_rudder(inp.cmd);
        let (sa, sb) = if h.speed.is_some() {
            let q = u / self.u0;
            (q, q * q)
        } else {
            (1.0, 1.0)
        };
        let (dvv, drr) = h.quad.unwrap_or((0.0, 0.0));
        let (yphi, nphi) = h.roll.unwrap_or((0.0, 0.0));
        dx[0] = sa * (s.a11 * v + s.a12 * r)
            + sb * s.b1 * d
            + dvv * v * v.abs()
            + h.sway.unwrap_or(0.0)
            + yphi * phi;
        dx[1] = sa * (s.a21 * v + s.a22 * r) + sb * s.b2 * d + drr * r * r.abs() + nphi * phi;
        dx[2] = r;
        dx[3] = match h.speed {
            Some((k_rr, t_u)) => (inp.u_cmd - u) / t_u - k_rr * r * r,
            None => 0.0,
        };
        let (w, zeta, k) = (1.2, 0.3, 0.5);
        dx[4] = -w * w * phi - 2.0 * zeta * w * p + k * u * r;
        dx[5] = p;
    }
}

/// One leg of a manoeuvre schedule.
#[derive(Debug, Clone, Copy)]
pub enum Leg {
    /// Zig-zag: rudder `+-amp` switched when the heading passes `+-switch` from the leg's
    /// start heading.
    ZigZag { amp: f64, switch: f64, secs: f64 },
    /// A sustained turn with the rudder held.
    Turn { rudder: f64, secs: f64 },
    /// Heading hold (PD autopilot) to a new heading `offset` from the current one.
    Heading { offset: f64, secs: f64 },
    /// Random rudder steps of up to `amp`, held 3-10 s.
    Steps { amp: f64, secs: f64 },
}

/// A random schedule of legs for `secs` seconds with commands up to `amp` rad.
pub fn schedule(seed: u64, secs: f64, amp: f64) -> Vec<Leg> {
    let mut rng = SplitMix64::new(seed ^ 0x5DEE_CE66);
    let mut legs = Vec::new();
    let mut total = 0.0;
    let mut k = rng.next_u64() % 4;
    while total < secs {
        let d = rng.range(35.0, 70.0);
        let sgn = if rng.uniform() < 0.5 { -1.0 } else { 1.0 };
        legs.push(match k % 4 {
            0 => Leg::ZigZag {
                amp: amp * rng.range(0.5, 1.0),
                switch: rng.range(10.0, 25.0).to_radians(),
                secs: d,
            },
            1 => Leg::Turn {
                rudder: sgn * amp * rng.range(0.6, 1.0),
                secs: d * 0.6,
            },
            2 => Leg::Heading {
                offset: sgn * rng.range(60.0, 150.0).to_radians(),
                secs: d,
            },
            _ => Leg::Steps { amp, secs: d },
        });
        total += d;
        k += 1 + rng.next_u64() % 2;
    }
    legs
}

/// Noise standard deviations of the measurements.
#[derive(Debug, Clone, Copy)]
pub struct Noise {
    /// v, m/s.
    pub v: f64,
    /// r, rad/s.
    pub r: f64,
    /// psi, rad.
    pub psi: f64,
    /// u, m/s.
    pub u: f64,
    /// p (rad/s) and phi (rad).
    pub roll: f64,
}

impl Default for Noise {
    fn default() -> Self {
        // A DVL to 1 cm/s, a fibre-optic gyro to 0.1 deg/s, heading to 0.2 deg.
        Self {
            v: 0.01,
            r: 0.002,
            psi: 0.003,
            u: 0.01,
            roll: 0.003,
        }
    }
}

/// A record: `secs` seconds at nominal `dt` (the truth's [`Sampling`]), the schedule of
/// `seed`, commands up to `amp` rad. Columns `u v r psi delta_r` (and `p phi` when the roll
/// coupling is on).
pub fn record(truth: &Truth, seed: u64, secs: f64, dt: f64, amp: f64, noise: Noise) -> Experiment {
    let mut rng = SplitMix64::new(seed);
    let n = (secs / dt) as usize;
    // Row times, and the autopilot's decision times.
    let (t, decisions) = match truth.sampling {
        Sampling::Rows => {
            let t = jittered_times(n, dt, 0.3, &mut rng);
            (t.clone(), t)
        }
        Sampling::Clock { jitter } => {
            let t: Vec<f64> = (0..n)
                .map(|k| {
                    let e = jitter * dt * (2.0 * rng.uniform() - 1.0);
                    if k == 0 { 0.0 } else { k as f64 * dt + e }
                })
                .collect();
            (t, (0..n).map(|k| k as f64 * dt).collect::<Vec<f64>>())
        }
    };
    let legs = schedule(seed, secs, amp);
    let speeds = [truth.u0, 0.8 * truth.u0, 1.15 * truth.u0];
    let mut x = X::zeros();
    x[3] = truth.u0;
    x[2] = rng.range(-3.0, 3.0);
    let control = StepControl {
        rtol: 1e-10,
        atol: 1e-12,
        ..Default::default()
    };
    let mut integ = Dopri5::<X>::dopri5(control, &x);
    let mut states = Vec::with_capacity(n);
    let mut cmds = Vec::with_capacity(n);
    // Decisions so far: (time, rudder command, speed set-point).
    let mut decided: Vec<(f64, f64, f64)> = Vec::with_capacity(decisions.len());
    let (mut leg, mut leg_start, mut leg_psi) = (0usize, 0.0, x[2]);
    let mut zz_sign = 1.0;
    let mut step_level = 0.0;
    let mut next_step = 0.0;
    let b2s = truth.steering.b2.signum();
    let tau = truth.hidden.delay.unwrap_or(0.0);
    // Events in time order, a decision before a row at the same instant.
    let mut events: Vec<(f64, bool)> = decisions
        .iter()
        .map(|&d| (d, true))
        .chain(t.iter().map(|&r| (r, false)))
        .collect();
    events.sort_by(|a, b| a.0.total_cmp(&b.0).then(b.1.cmp(&a.1)));
    let mut tt = 0.0;
    for (te, is_decision) in events {
        // Integrate to the event; the delayed command switches at each decision + tau.
        if te > tt {
            let mut cuts: Vec<f64> = decided
                .iter()
                .map(|d| d.0 + tau)
                .filter(|&s| s > tt + 1e-12 && s < te - 1e-12)
                .collect();
            cuts.push(te);
            for cut in cuts {
                let q = tt + 1e-12 - tau;
                let j = decided.partition_point(|d| d.0 <= q + 1e-12);
                let d = decided[j.saturating_sub(1)];
                let piece = Piece {
                    cmd: d.1,
                    u_cmd: decided.last().map_or(truth.u0, |l| l.2),
                };
                integ
                    .solve_to(truth, &mut tt, &mut x, &piece, cut)
                    .expect("truth integrates");
            }
        }
        if is_decision {
            while leg + 1 < legs.len() && te - leg_start > leg_secs(&legs[leg]) {
                leg_start += leg_secs(&legs[leg]);
                leg += 1;
                leg_psi = x[2];
            }
            let cmd = match legs[leg] {
                Leg::ZigZag { amp, switch, .. } => {
                    // The turn goes the way of b2 * cmd.
                    if b2s * zz_sign * (x[2] - leg_psi) > switch {
                        zz_sign = -zz_sign;
                    }
                    zz_sign * amp
                }
                Leg::Turn { rudder, .. } => rudder,
                Leg::Heading { offset, .. } => {
                    let e = x[2] - (leg_psi + offset);
                    (-(0.6 * e + 1.5 * x[1]) / truth.steering.b2).clamp(-amp, amp)
                }
                Leg::Steps { amp, .. } => {
                    if te >= next_step {
                        step_level = rng.range(-amp, amp);
                        next_step = te + rng.range(3.0, 10.0);
                    }
                    step_level
                }
            };
            decided.push((te, cmd, speeds[(leg / 2) % 3]));
        } else {
            states.push(x);
            cmds.push(decided.last().map_or(0.0, |d| d.1));
        }
    }
    let h = &truth.hidden;
    let (vc, beta) = h.current.unwrap_or((0.0, 0.0));
    let mut col = |f: &dyn Fn(&X) -> f64, sd: f64| -> Vec<f64> {
        states.iter().map(|x| f(x) + sd * rng.gaussian()).collect()
    };
    let v = col(&|x| x[0] + vc * (beta - x[2]).sin(), noise.v);
    let u = col(&|x| x[3] + vc * (beta - x[2]).cos(), noise.u);
    let r = col(&|x| x[1] + h.bias_r.unwrap_or(0.0), noise.r);
    let psi = col(&|x| x[2], noise.psi);
    let mut e = Experiment::new(format!("seed{seed}"), t)
        .unwrap()
        .with("u", u)
        .unwrap()
        .with("v", v)
        .unwrap()
        .with("r", r)
        .unwrap()
        .with("psi", psi)
        .unwrap()
        .with("delta_r", cmds)
        .unwrap();
    if h.roll.is_some() {
        let p = col(&|x| x[4], noise.roll);
        let phi = col(&|x| x[5], noise.roll);
        e.insert("p", p).unwrap();
        e.insert("phi", phi).unwrap();
    }
    e
}

fn leg_secs(l: &Leg) -> f64 {
    match *l {
        Leg::ZigZag { secs, .. }
        | Leg::Turn { secs, .. }
        | Leg::Heading { secs, .. }
        | Leg::Steps { secs, .. } => secs,
    }
}

/// A training record (600 s) and a validation record (300 s, other seed and schedule).
pub fn train_valid(truth: &Truth, seed: u64) -> (Experiment, Experiment) {
    let amp = 0.25;
    (
        record(truth, seed, 600.0, 0.5, amp, Noise::default()),
        record(
            truth,
            seed.wrapping_mul(31).wrapping_add(7),
            300.0,
            0.5,
            amp,
            Noise::default(),
        ),
    )
}
