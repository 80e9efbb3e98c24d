//! REMUS 100 records for the vehicle tests (`ident_vehicle`, `diagnose_vehicle`): the shipped
//! vehicle file, DVL/AHRS-class measurement noise, and a simulated, noisy record of a rudder
//! programme at a constant propeller speed.

#![allow(dead_code)]

use auv_core::vehicle::{Vehicle, VehicleParams};
use auv_ident::data::Experiment;
use auv_ident::test_models::{SplitMix64, noisy_experiment, simulate_core};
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
