//! Heading-only test data (issue 15 item 4): one yaw degree of freedom of a RoboSub-class
//! vehicle, `m r' + d1 r + d2 |r| r + g = N`, `psi' = r` (Matsya eq. 80 with the kinematics
//! at zero roll and pitch), simulated here by its own RK4 (1 ms steps, the moment held
//! between samples), independently of auv-core and auv-ident's simulators. Shared by
//! `tests/ident_heading_only.rs` and `tests/cli/ident.rs` (a module of both test binaries).

#![allow(dead_code)]

use auv_ident::test_models::{SplitMix64, jittered_times, random_steps};

/// The true yaw degree of freedom: inertia with added inertia `m` (kg m^2; Matsya's
/// `Izz - N_rdot` = 2.56), linear and quadratic damping `d1` (N m s), `d2` (N m s^2), and no
/// constant moment `g`.
pub const TRUTH: [(&str, f64); 4] = [("m", 2.6), ("d1", 1.1), ("d2", 2.5), ("g", 0.0)];

/// Heading noise, rad (1 sigma): 0.5 deg, an AHRS in a pool with magnetic disturbance.
pub const SIGMA_PSI: f64 = 0.5 * std::f64::consts::PI / 180.0;
/// Yaw-rate noise, rad/s (1 sigma): 0.6 deg/s, a MEMS gyro on a thruster-driven frame.
pub const SIGMA_R: f64 = 0.01;

/// One simulated run: sample times (s), true yaw rate (rad/s) and heading (rad, not
/// wrapped), and the commanded yaw moment `tau` (N m, held from each sample to the next).
pub struct Run {
    pub t: Vec<f64>,
    pub r: Vec<f64>,
    pub psi: Vec<f64>,
    pub tau: Vec<f64>,
}

fn accel(r: f64, tau: f64) -> f64 {
    let [(_, m), (_, d1), (_, d2), (_, g)] = TRUTH;
    (tau - d1 * r - d2 * r.abs() * r - g) / m
}

/// `n` samples at 10 Hz with 30 % jitter; yaw moment steps of up to 3 N m held 2-8 s (yaw
/// rates up to about 1 rad/s, where the quadratic damping is twice the linear); from a
/// random initial turn and heading.
pub fn simulate(n: usize, seed: u64) -> Run {
    let mut rng = SplitMix64::new(seed);
    let t = jittered_times(n, 0.1, 0.3, &mut rng);
    let tau = random_steps(&t, 3.0, 2.0, 8.0, &mut rng);
    let mut r = 0.3 * rng.gaussian();
    let mut psi = rng.range(-3.0, 3.0);
    let (mut rs, mut ps) = (vec![r], vec![psi]);
    for k in 1..n {
        let dt = t[k] - t[k - 1];
        let steps = (dt / 1e-3).ceil() as usize;
        let h = dt / steps as f64;
        let u = tau[k - 1];
        for _ in 0..steps {
            // RK4 on (r, psi) with psi' = r.
            let k1 = accel(r, u);
            let k2 = accel(r + 0.5 * h * k1, u);
            let k3 = accel(r + 0.5 * h * k2, u);
            let k4 = accel(r + h * k3, u);
            let (r1, r2, r3) = (r + 0.5 * h * k1, r + 0.5 * h * k2, r + h * k3);
            psi += h / 6.0 * (r + 2.0 * r1 + 2.0 * r2 + r3);
            r += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
        }
        rs.push(r);
        ps.push(psi);
    }
    Run {
        t,
        r: rs,
        psi: ps,
        tau,
    }
}

/// `x` wrapped to `(-pi, pi]`, as a compass or AHRS reports it.
pub fn wrap(x: f64) -> f64 {
    use std::f64::consts::PI;
    let y = x - 2.0 * PI * ((x + PI) / (2.0 * PI)).floor();
    if y <= -PI { y + 2.0 * PI } else { y }
}

impl Run {
    /// The measured heading: wrapped, with noise `SIGMA_PSI`.
    pub fn psi_measured(&self, rng: &mut SplitMix64) -> Vec<f64> {
        self.psi
            .iter()
            .map(|p| wrap(p + SIGMA_PSI * rng.gaussian()))
            .collect()
    }

    /// The measured yaw rate, with noise `SIGMA_R`.
    pub fn r_measured(&self, rng: &mut SplitMix64) -> Vec<f64> {
        self.r
            .iter()
            .map(|r| r + SIGMA_R * rng.gaussian())
            .collect()
    }
}
