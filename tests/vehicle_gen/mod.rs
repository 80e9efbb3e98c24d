//! REMUS 100 records for the vehicle tests (`ident_vehicle`, `diagnose_vehicle`) and
//! `benches/diagnose.rs`: the shipped vehicle file, DVL/AHRS-class measurement noise, and a
//! simulated, noisy record of a rudder programme at a constant propeller speed.

#![allow(dead_code)]

use auv_core::actuators::AdvanceSpeed;
use auv_core::vehicle::{Vehicle, VehicleParams};
use auv_ident::data::Experiment;
use auv_ident::test_models::{SplitMix64, jittered_times, noisy_experiment, simulate_core};
use nalgebra::SVector;

/// The shipped `vehicles/remus100.toml`.
pub fn remus_file() -> VehicleParams {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/vehicles/remus100.toml");
    let text = std::fs::read_to_string(path).expect("read vehicles/remus100.toml");
    toml::from_str(&text).expect("parse remus100.toml")
}

/// Noise (1 sigma) of `u v w p q r phi theta psi z` with their state index: DVL-class 1 cm/s,
/// gyro 0.1 deg/s, AHRS 0.1 deg, depth 2 cm.
pub const NOISE: [(&str, usize, f64); 10] = [
    ("u", 6, 0.01),
    ("v", 7, 0.01),
    ("w", 8, 0.01),
    ("p", 9, 0.002),
    ("q", 10, 0.002),
    ("r", 11, 0.002),
    ("phi", 3, 0.002),
    ("theta", 4, 0.002),
    ("psi", 5, 0.002),
    ("z", 2, 0.02),
];

/// `truth` simulated from `x0` at the sample times `t` with the propeller at 20 rev/s
/// (1200 rpm: about 1.5 m/s), the rudder `rudder` and the stern plane at zero, measured
/// with [`NOISE`] drawn from `rng`.
pub fn remus_record(
    name: &str,
    truth: &Vehicle,
    t: &[f64],
    rudder: Vec<f64>,
    x0: SVector<f64, 20>,
    rng: &mut SplitMix64,
) -> Experiment {
    remus_record_offset(name, truth, t, rudder, 0.0, x0, rng)
}

/// [`remus_record`] with the rudder actuated at `rudder + offset_rad` while the logged
/// command is `rudder` (a rudder zero offset hidden in the data).
pub fn remus_record_offset(
    name: &str,
    truth: &Vehicle,
    t: &[f64],
    rudder: Vec<f64>,
    offset_rad: f64,
    x0: SVector<f64, 20>,
    rng: &mut SplitMix64,
) -> Experiment {
    let mut inputs = vec![vec![0.0; t.len()]; 8];
    inputs[0] = vec![20.0; t.len()];
    inputs[1] = rudder.iter().map(|d| d + offset_rad).collect();
    let x = simulate_core(truth, t, &inputs, x0).expect("truth simulates");
    let mut names = [""; 20];
    let mut sigma = [0.0; 20];
    for (n, i, s) in NOISE {
        names[i] = n;
        sigma[i] = s;
    }
    noisy_experiment(
        name,
        t,
        &x,
        &names,
        &sigma,
        &[
            ("n", inputs[0].clone()),
            ("delta_r", rudder),
            ("delta_s", inputs[2].clone()),
        ],
        rng,
    )
    .expect("experiment")
}

/// The shipped REMUS 100 with the propeller's advance speed taken through the water
/// (`axial_relative`). The shipped file follows Fossen's code, whose advance speed is the
/// speed over ground: in a current the thrust then depends on the current itself, which no
/// current-free model reproduces (with it the diagnosis still names `ocean_current` first,
/// but `V_c` comes out 15% low and `u` keeps a heading-correlated error of 4 times the noise:
/// measured while writing this test).
pub fn remus_file_axial() -> VehicleParams {
    let mut f = remus_file();
    f.thrusters[0].advance_speed = AdvanceSpeed::AxialRelative;
    f
}

/// Rudder steps of +-12 deg (random sign and a random fraction of it), held 15-30 s.
pub fn rudder_program(t: &[f64], rng: &mut SplitMix64) -> Vec<f64> {
    let amp = 12f64.to_radians();
    let mut level = amp;
    let mut next = rng.range(15.0, 30.0);
    t.iter()
        .map(|&tk| {
            if tk >= next {
                let sign = if level > 0.0 { -1.0 } else { 1.0 };
                level = sign * amp * rng.range(0.5, 1.0);
                next = tk + rng.range(15.0, 30.0);
            }
            level
        })
        .collect()
}

pub fn trial(truth: &Vehicle, seed: u64, secs: f64) -> Experiment {
    trial_offset(truth, seed, secs, 0.0)
}

pub fn trial_offset(truth: &Vehicle, seed: u64, secs: f64, offset_rad: f64) -> Experiment {
    let mut rng = SplitMix64::new(seed);
    let n = (secs * 2.0) as usize;
    let t = jittered_times(n, 0.5, 0.3, &mut rng);
    let rudder = rudder_program(&t, &mut rng);
    // Start at the steady speed over ground of the straight run, heading 20 deg.
    let mut x0 = Vehicle::state_euler(
        [0.0, 0.0, 10.0, 0.0, 0.0, 0.35],
        [1.5, 0.0, 0.0, 0.0, 0.0, 0.0],
    );
    // Actuators at rest at their first commands (as the model's initial state assumes).
    x0[12] = 20.0;
    x0[13] = rudder[0] + offset_rad;
    remus_record_offset("remus", truth, &t, rudder, offset_rad, x0, &mut rng)
}
