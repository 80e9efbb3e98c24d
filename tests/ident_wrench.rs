//! Identification and diagnosis of a wrench-commanded vehicle (issue 15 item 5): the 6-DOF
//! model of `vehicles/matsya2_wrench.toml` with free damping, its inputs the data columns
//! `X Y Z M N` (the controller's body wrench, N and N m).
//!
//! Data: auv-core's simulation of the shipped file (its dynamics equal the thruster
//! vehicle's to 1e-12, `tests/core_wrench.rs`) under a pool manoeuvre: yaw-moment and
//! sway-force steps, a surge force and a heave force, 10 Hz with 30 % jitter, 150 s, with
//! DVL/AHRS-class noise (`u v w` 1 cm/s, `p q r` 0.1 deg/s, `phi theta psi` 0.1 deg, `z`
//! 2 cm). The fit starts from a file whose yaw and sway damping are 50 % too large.

use auv_core::vehicle::{Vehicle, VehicleParams};
use auv_ident::data::Experiment;
use auv_ident::diagnose::{DiagnoseOptions, diagnose};
use auv_ident::identify::{IdentOptions, identify};
use auv_ident::model::OeModel;
use auv_ident::models::VehicleFile;
use auv_ident::test_models::{
    SplitMix64, jittered_times, noisy_experiment, random_steps, simulate_core,
};
use nalgebra::SVector;

fn shipped() -> VehicleParams {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/vehicles/matsya2_wrench.toml");
    toml::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// Noise (1 sigma) of the measured channels, with their state index.
const NOISE: [(&str, usize, f64); 10] = [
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

/// `n` samples of the truth under random wrench steps (N held 2-6 s up to 3 N m, Y up to 10 N,
/// X 4-12 N, Z up to 8 N, M zero), inputs in the vehicle's order `X Y Z M N`.
fn record(truth: &VehicleParams, n: usize, seed: u64) -> Experiment {
    let v = Vehicle::new(truth).unwrap();
    let mut rng = SplitMix64::new(seed);
    let t = jittered_times(n, 0.1, 0.3, &mut rng);
    let x_force: Vec<f64> = random_steps(&t, 4.0, 4.0, 10.0, &mut rng)
        .iter()
        .map(|f| 8.0 + f)
        .collect();
    let y_force = random_steps(&t, 10.0, 2.0, 6.0, &mut rng);
    let z_force = random_steps(&t, 8.0, 3.0, 8.0, &mut rng);
    let n_moment = random_steps(&t, 3.0, 2.0, 6.0, &mut rng);
    let columns = [
        ("X", x_force),
        ("Y", y_force),
        ("Z", z_force),
        ("M", vec![0.0; t.len()]),
        ("N", n_moment),
    ];
    let mut inputs = vec![vec![0.0; t.len()]; 8];
    for (k, (_, c)) in columns.iter().enumerate() {
        inputs[k] = c.clone();
    }
    let mut x0 = SVector::<f64, 20>::zeros();
    x0[2] = 1.0; // 1 m deep
    // Each lagged axis at rest at its first command (as the model starts it).
    for k in 0..columns.len() {
        x0[12 + k] = inputs[k][0];
    }
    let x = simulate_core(&v, &t, &inputs, x0).unwrap();
    let mut names = [""; 20];
    let mut sigma = [0.0; 20];
    for (n, i, s) in NOISE {
        names[i] = n;
        sigma[i] = s;
    }
    let cols: Vec<(&str, Vec<f64>)> = columns.into_iter().collect();
    noisy_experiment("wrench", &t, &x, &names, &sigma, &cols, &mut rng).unwrap()
}

/// The truth's file with `N_r` and `Y_v` 50 % too large: the start of the fit.
fn start_file(truth: &VehicleParams) -> VehicleParams {
    let mut f = truth.clone();
    for p in ["damping.linear.N_r", "damping.linear.Y_v"] {
        let v = f.param(p).unwrap();
        f.set_param(p, 1.5 * v).unwrap();
    }
    f
}

/// `auv ident` of the yaw and sway damping from wrench-commanded data: both within 3 % and
/// four standard errors of the file's values (`N_r = -1.02 N m s`, `Y_v = -34.34 N s/m`).
#[test]
fn ident_recovers_damping_from_wrench_commanded_data() {
    let truth = shipped();
    let data = [record(&truth, 1500, 11)];
    let paths = ["damping.linear.N_r", "damping.linear.Y_v"];
    let vehicle = VehicleFile::new(start_file(&truth), &paths, &[]).unwrap();
    assert_eq!(vehicle.model.inputs(), ["X", "Y", "Z", "M", "N"]);
    let id = identify(
        &data,
        None,
        &IdentOptions {
            model: "matsya2_wrench".into(),
            vehicle: Some(vehicle),
            ..IdentOptions::default()
        },
    )
    .unwrap();
    println!(
        "{} iterations, {:?}",
        id.oe.iterations.len(),
        id.oe.termination
    );
    for p in paths {
        let want = truth.param(p).unwrap();
        let est = id.oe.param(p).unwrap();
        let se = id.oe.std_error(p).unwrap();
        println!("{p} = {est:.5} +- {se:.2e} (truth {want})");
        assert!(
            ((est - want) / want).abs() < 0.03,
            "{p} = {est}, truth {want}"
        );
        assert!((est - want).abs() < 4.0 * se, "{p} = {est} +- {se}");
    }
}

/// `auv diagnose --model` with a wrench-commanded vehicle: the nominal fit runs from the
/// wrong damping and reaches the truth's held-out fit (above 90 % on the yaw rate).
#[test]
fn diagnosis_nominal_fit_runs_on_a_wrench_commanded_vehicle() {
    let truth = shipped();
    let data = [record(&truth, 1500, 21)];
    let vehicle = VehicleFile::new(start_file(&truth), &["damping.linear.N_r"], &[]).unwrap();
    let d = diagnose(
        &data,
        None,
        &DiagnoseOptions {
            model: "matsya2_wrench".into(),
            vehicle: Some(vehicle),
            effects: Vec::new(),
            ..DiagnoseOptions::default()
        },
    )
    .unwrap();
    let n_r = *d.report.nominal.params.get("damping.linear.N_r").unwrap();
    assert!((n_r / -1.02 - 1.0).abs() < 0.05, "N_r = {n_r}");
    let r_fit = *d.report.nominal.fit_percent.get("r").unwrap();
    assert!(r_fit > 90.0, "held-out yaw-rate fit {r_fit} %");
    assert!(d.report.findings.is_empty());
}
