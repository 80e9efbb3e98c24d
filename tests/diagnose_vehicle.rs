//! `auv diagnose` on a full 6-DOF case: REMUS 100 data simulated in an ocean current and
//! diagnosed against the current-free vehicle file (`vehicles/remus100.toml`, the yaw damping
//! `damping.linear.N_r` free). It must name `ocean_current` first, recover the current's
//! speed and direction, and gain on held-out data.
//!
//! Data: auv-core's REMUS 100 with a 0.25 m/s current towards 60 deg, propeller 1200 rpm,
//! rudder steps of +-12 deg held 15-30 s (sustained turns: the heading spans 134 deg), 240 s of training and 120 s of validation with different programs, sampled at
//! 2 Hz with 30% jitter. Measurements over ground with DVL/AHRS-class noise: `u v w` 1 cm/s,
//! `p q r` 0.1 deg/s, `phi theta psi` 0.1 deg, `z` 2 cm.
//!
//! Measured: `V_c` 0.249 m/s and `beta_c` 60.2 deg, held-out fit of `u` from 2% to 91% and of
//! `v` from -27% to 94%, in about 8 s. Tolerances: 5% on the speed and 3 deg on the
//! direction, for the wrapper's projection `u + V_c cos(beta_c - psi)`, which ignores the
//! few degrees of pitch and roll in the turns (the truth projects the current through the
//! full rotation).

use crate::vehicle_gen;

use auv_core::vehicle::{Current, Vehicle};
use auv_ident::diagnose::{DiagnoseOptions, diagnose};
use auv_ident::models::VehicleFile;

use vehicle_gen::{remus_file_axial as remus_file, trial, trial_offset};

#[test]
fn remus_in_a_current_is_diagnosed_as_ocean_current() {
    let file = remus_file();
    let (speed, beta) = (0.25, 60f64.to_radians());
    let truth = Vehicle::new(&file)
        .unwrap()
        .with_current(Current::horizontal(speed, beta));
    let train = trial(&truth, 31, 240.0);
    let valid = trial(&truth, 32, 120.0);
    let vehicle = VehicleFile::new(file, &["damping.linear.N_r"], &[]).unwrap();
    let opts = DiagnoseOptions {
        model: "remus100".into(),
        vehicle: Some(vehicle),
        ..DiagnoseOptions::default()
    };
    let d = diagnose(&[train], Some(&[valid]), &opts).expect("diagnosis runs");
    let text = d.text();
    eprintln!("{text}");
    let r = &d.report;
    assert_eq!(r.effects().first(), Some(&"ocean_current"), "{text}");
    let f = &r.findings[0];
    let v_c = *f.params.get("V_c").unwrap();
    let beta_c = *f.params.get("beta_c").unwrap();
    assert!((v_c - speed).abs() < 0.05 * speed, "V_c {v_c}");
    assert!(
        (beta_c - beta).abs() < 3f64.to_radians(),
        "beta_c {} deg",
        beta_c.to_degrees()
    );
    for c in ["u", "v"] {
        let g = *f.validation_fit_gain.get(c).unwrap();
        assert!(g > 5.0, "{c} gains {g} pp\n{text}");
    }
}

/// A rudder zero offset of 1.5 deg (issue 14's table: it was fitted on the propeller `n`, the
/// model's first input, and named nothing). It must be named on the rudder, within 10%.
#[test]
fn remus_rudder_offset_is_named_on_the_rudder() {
    let file = remus_file();
    let truth = Vehicle::new(&file).unwrap();
    let offset = 1.5f64.to_radians();
    let train = trial_offset(&truth, 33, 240.0, offset);
    let valid = trial_offset(&truth, 34, 120.0, offset);
    let vehicle = VehicleFile::new(file, &["damping.linear.N_r"], &[]).unwrap();
    let opts = DiagnoseOptions {
        model: "remus100".into(),
        vehicle: Some(vehicle),
        ..DiagnoseOptions::default()
    };
    let d = diagnose(&[train], Some(&[valid]), &opts).expect("diagnosis runs");
    let text = d.text();
    eprintln!("{text}");
    let r = &d.report;
    assert_eq!(r.effects(), vec!["control_offset"], "{text}");
    let f = &r.findings[0];
    assert_eq!(f.actuator.as_deref(), Some("delta_r"));
    let v = *f.params.get("delta_r_0").unwrap();
    assert!((v - offset).abs() < 0.1 * offset, "delta_r_0 {v}\n{text}");
    assert!(
        f.description.starts_with("rudder zero offset +1."),
        "{}",
        f.description
    );
}
