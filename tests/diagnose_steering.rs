//! `auv diagnose` on steering data with exactly one hidden effect: it must name that effect
//! first (and nothing after it), recover its parameters, and gain on held-out data; with no
//! effect it must name nothing.
//!
//! Data (see `diagnose_gen`): the reference 2 m AUV at 1.5 m/s, 600 s of training and 300 s
//! of validation at 2 Hz with 30% jitter, different seeds and manoeuvre schedules (zig-zags,
//! sustained turns, heading changes, random steps up to 0.25 rad), noise v 0.01 m/s,
//! r 0.002 rad/s, psi 0.003 rad, u 0.01 m/s.
//!
//! Parameter tolerances: the fitted effect parameters have standard errors of 0.1-2% of the
//! magnitudes used here (printed in the evidence); the tolerances are a few standard errors
//! plus the bias of estimating with measured, noisy `u`/`phi`/`psi` as inputs. Where the
//! tolerance is wider, the comment says why.

use crate::diagnose_gen;

use auv_ident::diagnose::{DiagnoseOptions, Diagnosis, diagnose};
use diagnose_gen::{Hidden, Truth, train_valid};

fn run_with(hidden: Hidden, seed: u64, opts: &DiagnoseOptions) -> Diagnosis {
    let truth = Truth::reference(hidden);
    let (tr, va) = train_valid(&truth, seed);
    diagnose(&[tr], Some(&[va]), opts).expect("diagnosis runs")
}

/// Options of the tests: one worker thread per diagnosis (the test harness already runs the
/// tests in parallel on every core).
fn opts() -> DiagnoseOptions {
    DiagnoseOptions {
        threads: 1,
        ..DiagnoseOptions::for_model("steering")
    }
}

fn run(hidden: Hidden, seed: u64) -> Diagnosis {
    run_with(hidden, seed, &opts())
}

/// The diagnosis names exactly `effect`, with positive held-out gains, and returns its
/// parameters by name.
fn names_only(d: &Diagnosis, effect: &str) -> Vec<(String, f64)> {
    let r = &d.report;
    assert_eq!(r.effects(), vec![effect], "findings\n{}", d.text());
    let f = &r.findings[0];
    let best = f
        .validation_fit_gain
        .0
        .iter()
        .map(|g| g.1)
        .fold(f64::NEG_INFINITY, f64::max);
    assert!(best > 0.1, "gain {:?}", f.validation_fit_gain);
    assert!(
        f.validation_fit_gain.0.iter().all(|g| g.1 > -0.5),
        "{:?}",
        f.validation_fit_gain
    );
    f.params.0.clone()
}

fn param(p: &[(String, f64)], name: &str) -> f64 {
    p.iter()
        .find(|(n, _)| n == name)
        .unwrap_or_else(|| panic!("no {name} in {p:?}"))
        .1
}

fn close(p: &[(String, f64)], name: &str, truth: f64, rel: f64) {
    let v = param(p, name);
    assert!(
        (v - truth).abs() <= rel * truth.abs(),
        "{name} = {v}, truth {truth} (tolerance {rel})"
    );
}

#[test]
fn no_effect_no_finding() {
    let d = run(Hidden::default(), 11);
    assert!(d.report.findings.is_empty(), "{}", d.text());
    assert!(
        d.report
            .symptoms
            .iter()
            .any(|s| s.contains("explains the data"))
    );
    // The nominal fit is at the noise level: fit percent within 1 point of the extended.
    assert_eq!(d.report.nominal, d.report.extended);
}

#[test]
fn surge_speed_variation() {
    // Speed drops in turns (u' = (u_cmd - u)/10 s - 0.9 r^2, about 0.2 m/s in a 0.15 rad/s
    // turn) and changes between legs (+-20%); coefficients scale as eq. 16 says.
    let d = run(
        Hidden {
            speed: Some((0.9, 10.0)),
            ..Default::default()
        },
        12,
    );
    let p = names_only(&d, "surge_speed_variation");
    // se of n_a, n_b about 0.02; the measured u (noise 0.01 m/s) biases them slightly low.
    close(&p, "n_a", 1.0, 0.08);
    close(&p, "n_b", 2.0, 0.08);
}

#[test]
fn ocean_current() {
    let d = run(
        Hidden {
            current: Some((0.15, 0.7)),
            ..Default::default()
        },
        13,
    );
    let p = names_only(&d, "ocean_current");
    close(&p, "V_c", 0.15, 0.05);
    assert!((param(&p, "beta_c") - 0.7).abs() < 0.05, "{p:?}");
}

#[test]
fn quadratic_damping() {
    let d = run(
        Hidden {
            quad: Some((-2.0, -3.0)),
            ..Default::default()
        },
        14,
    );
    let p = names_only(&d, "quadratic_damping");
    // d_vv has se about 0.13 (v is small in most manoeuvres): 15%.
    close(&p, "d_vv", -2.0, 0.15);
    close(&p, "d_rr", -3.0, 0.05);
}

#[test]
fn actuator_saturation() {
    let d = run(
        Hidden {
            saturation: Some(0.15),
            ..Default::default()
        },
        15,
    );
    let p = names_only(&d, "actuator_saturation");
    close(&p, "delta_r_max", 0.15, 0.01);
}

#[test]
fn actuator_delay() {
    let d = run(
        Hidden {
            delay: Some(0.6),
            ..Default::default()
        },
        16,
    );
    let p = names_only(&d, "actuator_delay");
    close(&p, "tau_d_delta_r", 0.6, 0.03);
}

#[test]
fn control_offset() {
    let d = run(
        Hidden {
            offset: Some(0.02),
            ..Default::default()
        },
        17,
    );
    let p = names_only(&d, "control_offset");
    close(&p, "delta_r_0", 0.02, 0.03);
}

#[test]
fn sensor_bias() {
    let d = run(
        Hidden {
            bias_r: Some(0.005),
            ..Default::default()
        },
        18,
    );
    let p = names_only(&d, "sensor_bias");
    close(&p, "b_r", 0.005, 0.05);
}

#[test]
fn thrust_asymmetry() {
    let d = run(
        Hidden {
            asym: Some(0.2),
            ..Default::default()
        },
        19,
    );
    let p = names_only(&d, "thrust_asymmetry");
    close(&p, "k_asym_delta_r", 0.2, 0.03);
}

#[test]
fn buoyancy_offset() {
    // A constant sway acceleration (the steering reading of a net weight through a static
    // heel).
    let d = run(
        Hidden {
            sway: Some(0.02),
            ..Default::default()
        },
        20,
    );
    let p = names_only(&d, "buoyancy_offset");
    close(&p, "Y_0", 0.02, 0.05);
}

#[test]
fn coupling() {
    // Roll (w = 1.2 rad/s, zeta = 0.3) driven by the turn; sway and yaw feel the heel.
    let d = run(
        Hidden {
            roll: Some((0.3, -0.4)),
            ..Default::default()
        },
        21,
    );
    let p = names_only(&d, "coupling");
    close(&p, "N_phi", -0.4, 0.1);
    // The heel follows the yaw rate closely (quasi-static roll), so Y_phi phi is nearly
    // collinear with a12 r: Y_phi is poorly determined (se about 0.03 at best, and biased by
    // the trade with a12). Only its sign is tested.
    assert!(param(&p, "Y_phi") > 0.0, "{p:?}");
}

#[test]
fn removing_the_effect_from_the_candidates_loses_it() {
    // Saturated data diagnosed without the saturation candidate: the true cause cannot be
    // named, and whatever else is accepted explains less on held-out data.
    let hidden = Hidden {
        saturation: Some(0.15),
        ..Default::default()
    };
    let full = run(hidden.clone(), 15);
    // One round is enough to show it (and keeps the test short).
    let without = run_with(
        hidden,
        15,
        &DiagnoseOptions {
            max_findings: 1,
            ..opts().without("actuator_saturation")
        },
    );
    assert!(!without.report.effects().contains(&"actuator_saturation"));
    for c in ["v", "r"] {
        let a = full.report.extended.fit_percent.get(c).unwrap();
        let b = without.report.extended.fit_percent.get(c).unwrap();
        assert!(a > b, "{c}: with {a}, without {b}\n{}", without.text());
    }
}

#[test]
fn an_injected_candidate_list_is_used() {
    // Only two candidates: neither is the hidden offset; the rounds list exactly them.
    use auv_ident::diagnose::effects::{
        actuator_delay::ActuatorDelay, quadratic_damping::QuadraticDamping,
    };
    let mut opts = opts();
    opts.effects = vec![
        std::sync::Arc::new(QuadraticDamping),
        std::sync::Arc::new(ActuatorDelay),
    ];
    let d = run_with(
        Hidden {
            offset: Some(0.02),
            ..Default::default()
        },
        17,
        &opts,
    );
    let names: Vec<&str> = d.rounds[0].candidates.iter().map(|c| c.effect).collect();
    assert_eq!(names, vec!["quadratic_damping", "actuator_delay"]);
    assert!(!d.report.effects().contains(&"control_offset"));
}

/// The detection-limit sweep: each effect at decreasing magnitudes (seed 51, the data of this
/// file), printing whether it was named first. Run with
/// `cargo test --release --workspace --test diagnosis diagnose_steering::detection_limits -- --ignored --nocapture`
/// (about a minute). Measured (smallest magnitude named / largest missed):
///
/// | effect | named at | missed at | against |
/// |---|---|---|---|
/// | `control_offset` `delta_0` | 0.002 rad (0.11 deg) | 0.001 rad | rudder up to 0.25 rad |
/// | `sensor_bias` `b_r` | 0.001 rad/s | 0.0005 rad/s | gyro noise 0.002 rad/s |
/// | `actuator_delay` `tau_d` | 0.1 s | 0.05 s | samples every 0.5 s |
/// | `actuator_saturation` `delta_max` | 0.235 rad | 0.245 rad | commands up to 0.25 rad |
/// | `ocean_current` `V_c` | 0.005 m/s | (not reached) | velocity noise 0.01 m/s |
/// | `thrust_asymmetry` `k_asym` | 0.01 | 0.005 | |
///
/// Below these the candidate's held-out gain or BIC falls under the thresholds and the model
/// "explains the data"; none of the sweeps named a wrong effect.
#[test]
#[ignore = "exploration: prints the detection limits (about a minute)"]
fn detection_limits() {
    type Make = fn(f64) -> Hidden;
    let cases: [(&str, Make, [f64; 4]); 6] = [
        (
            "control_offset",
            |m| Hidden {
                offset: Some(m),
                ..Default::default()
            },
            [0.004, 0.002, 0.001, 0.0005],
        ),
        (
            "sensor_bias",
            |m| Hidden {
                bias_r: Some(m),
                ..Default::default()
            },
            [0.001, 0.0005, 0.00025, 0.0001],
        ),
        (
            "actuator_delay",
            |m| Hidden {
                delay: Some(m),
                ..Default::default()
            },
            [0.2, 0.1, 0.05, 0.02],
        ),
        (
            "actuator_saturation",
            |m| Hidden {
                saturation: Some(m),
                ..Default::default()
            },
            [0.22, 0.235, 0.245, 0.25],
        ),
        (
            "ocean_current",
            |m| Hidden {
                current: Some((m, 0.7)),
                ..Default::default()
            },
            [0.04, 0.02, 0.01, 0.005],
        ),
        (
            "thrust_asymmetry",
            |m| Hidden {
                asym: Some(m),
                ..Default::default()
            },
            [0.04, 0.02, 0.01, 0.005],
        ),
    ];
    for (name, make, mags) in cases {
        for m in mags {
            let d = run(make(m), 51);
            let first = d
                .report
                .effects()
                .first()
                .map(|s| s.to_string())
                .unwrap_or_default();
            println!(
                "{name:<22} magnitude {m:<8} -> {}",
                if first == name {
                    "found"
                } else if first.is_empty() {
                    "nothing"
                } else {
                    "OTHER"
                }
            );
        }
    }
}
