//! Heading-only identification (issue 15 item 4): `dof:yaw` from the heading alone, when
//! the log has no yaw rate, recovers the parameters as well as the fit with the yaw rate.
//!
//! Data: `tests/support/yaw.rs` (an independent RK4 of `m r' + d1 r + d2 |r| r + g = N`,
//! `psi' = r`), 10 Hz with 30 % jitter, 300 s of yaw-moment steps, heading noise 0.5 deg
//! (wrapped to (-pi, pi] and unwrapped as the CSV reader does), yaw-rate noise 0.6 deg/s.
//! Both fits run the whole identification (`identify`: split, start, output error,
//! validation on the last 30 %).
//!
//! Why the heading-only fit can match the rate fit: the heading is the integral of the rate,
//! so its noise (0.0087 rad) is small against the signal it integrates; a rate error `e`
//! held over a time constant `m / d1 = 2.4 s` moves the heading by `2.4 e`, which the fit
//! sees against 0.0087 rad, where the rate fit sees `e` against 0.01 rad/s.
//!
//! Measured (this data, `cargo test --release --workspace --test suite ident_heading_only:: -- --nocapture`):
//!
//! | | m (kg m^2) | d1 (N m s) | d2 (N m s^2) | g (N m) |
//! |---|---|---|---|---|
//! | truth | 2.6 | 1.1 | 2.5 | 0 |
//! | with r | 2.5969 +- 0.0019 | 1.0977 +- 0.0034 | 2.5020 +- 0.0056 | -0.00014 +- 0.00035 |
//! | heading only | 2.6010 +- 0.0006 | 1.0997 +- 0.0003 | 2.5005 +- 0.0005 | 0.00000 +- 0.00001 |

use crate::yaw;

use auv_ident::data::{Experiment, unwrap_angle};
use auv_ident::diagnose::{DiagnoseOptions, diagnose};
use auv_ident::identify::{IdentOptions, Identification, identify};
use auv_ident::models::NamedModel;
use auv_ident::test_models::SplitMix64;
use yaw::{SIGMA_PSI, TRUTH};

/// Three runs of 300 s (different manoeuvres), measured with the given channels.
fn data(rate: bool, heading: bool) -> Vec<Experiment> {
    (0..3)
        .map(|k| {
            let run = yaw::simulate(3000, 41 + k);
            let mut rng = SplitMix64::new(900 + k);
            let mut e = Experiment::new(format!("run{k}"), run.t.clone())
                .unwrap()
                .with("tau", run.tau.clone())
                .unwrap();
            let (psi, r) = (run.psi_measured(&mut rng), run.r_measured(&mut rng));
            if heading {
                let mut psi = psi;
                unwrap_angle(&mut psi);
                e.insert("psi", psi).unwrap();
            }
            if rate {
                e.insert("r", r).unwrap();
            }
            e
        })
        .collect()
}

fn fit(data: &[Experiment]) -> Identification {
    identify(
        data,
        None,
        &IdentOptions {
            model: "dof:yaw".into(),
            ..IdentOptions::default()
        },
    )
    .unwrap()
}

/// `(name, estimate, standard error, relative error)` of the true parameters.
fn errors(id: &Identification) -> Vec<(&'static str, f64, f64, f64)> {
    TRUTH
        .iter()
        .map(|&(n, v)| {
            let est = id.oe.param(n).unwrap();
            let se = id.oe.std_error(n).unwrap();
            let rel = if v == 0.0 { est } else { (est - v) / v };
            (n, est, se, rel)
        })
        .collect()
}

/// The tolerance both fits meet: `m`, `d1`, `d2` within 1.5 % of the truth and within four
/// standard errors (a 1-in-15,000 event per parameter for a correct fit), the constant
/// moment within four standard errors of zero and below 0.02 N m (1 % of the moments
/// applied). 1.5 % is about five standard errors of the rate fit's `d1` (0.3 %), so a fit
/// that is biased by its start or stops early fails it.
fn assert_recovered(label: &str, id: &Identification) {
    for (n, est, se, rel) in errors(id) {
        assert!(
            se.is_finite() && se > 0.0,
            "{label}: {n} has no standard error"
        );
        let truth = TRUTH.iter().find(|(t, _)| *t == n).unwrap().1;
        assert!(
            (est - truth).abs() < 4.0 * se,
            "{label}: {n} = {est} +- {se}, truth {truth}"
        );
        if n == "g" {
            assert!(est.abs() < 0.02, "{label}: g = {est}");
        } else {
            assert!(
                rel.abs() < 0.015,
                "{label}: {n} = {est}, truth {truth} ({rel:+.4})"
            );
        }
    }
}

#[test]
fn heading_only_fit_recovers_the_parameters_of_the_rate_fit() {
    let with_rate = fit(&data(true, false));
    let heading_only = fit(&data(false, true));
    assert_eq!(with_rate.oe.output_names, ["r"]);
    assert_eq!(heading_only.oe.output_names, ["psi"]);
    assert!(matches!(heading_only.model, NamedModel::DofPose(_)));
    for (label, id) in [("with r", &with_rate), ("heading only", &heading_only)] {
        println!("{label} (start: {}):", id.start_method);
        for (n, est, se, rel) in errors(id) {
            println!("  {n:>2} = {est:9.5} +- {se:.5}  (error {rel:+.5})");
        }
        println!("  held-out fit {:?}", id.report.fit_percent);
    }
    assert_recovered("with r", &with_rate);
    assert_recovered("heading only", &heading_only);
    // As precise: no heading-only standard error is larger than the rate fit's. (They come
    // out 3 to 30 times smaller: the heading integrates the rate, so each sample carries the
    // whole history of the rate's error. That holds for data whose only disturbance is
    // sensor noise; an unmodelled moment makes the heading residual a random walk, and
    // its standard errors optimistic.)
    for ((n, _, se_r, _), (_, _, se_h, _)) in errors(&with_rate).iter().zip(errors(&heading_only)) {
        assert!(
            se_h <= *se_r,
            "{n}: standard error {se_h} (heading) against {se_r} (rate)"
        );
    }
    // The held-out heading is simulated from the initial yaw rate that the heading's slope
    // gives: a free run of 90 s that follows the measured heading closely.
    let psi_fit = *heading_only.report.fit_percent.get("psi").unwrap();
    assert!(psi_fit > 95.0, "held-out heading fit {psi_fit} %");
}

/// With both columns the fit uses both (the rate, and the heading as its integral).
#[test]
fn rate_and_heading_are_both_outputs_when_both_are_logged() {
    let both = fit(&data(true, true));
    assert_eq!(both.oe.output_names, ["r", "psi"]);
    assert_recovered("r and psi", &both);
}

/// Without either column the error names both (exit 2 at the CLI).
#[test]
fn missing_rate_and_heading_are_named() {
    let mut d = data(true, false);
    for e in &mut d {
        *e = Experiment::new(e.name.clone(), e.t().to_vec())
            .unwrap()
            .with("tau", e.channel("tau").unwrap().to_vec())
            .unwrap();
    }
    let err = identify(
        &d,
        None,
        &IdentOptions {
            model: "dof:yaw".into(),
            ..IdentOptions::default()
        },
    )
    .unwrap_err();
    assert_eq!(
        err.to_string(),
        "model `dof:yaw` needs column `r or psi`, which the data does not have"
    );
}

/// The diagnosis runs on heading-only data: its nominal model keeps the heading as its
/// output (the only measurement of the yaw dynamics), weighted by the heading's noise, which
/// the diagnosis estimates within 20 % of the true 0.5 deg; on data without a hidden effect
/// it names none.
#[test]
fn diagnosis_runs_on_heading_only_data() {
    let d = data(false, true);
    let diag = diagnose(&d[..1], None, &DiagnoseOptions::for_model("dof:yaw")).unwrap();
    assert_eq!(diag.noise.len(), 1);
    let (channel, sigma) = &diag.noise[0];
    assert_eq!(channel, "psi");
    assert!(
        (sigma / SIGMA_PSI - 1.0).abs() < 0.2,
        "heading noise {sigma} rad, true {SIGMA_PSI}"
    );
    assert!(
        diag.report.findings.is_empty(),
        "findings on effect-free data: {:?}",
        diag.report
            .findings
            .iter()
            .map(|f| &f.effect)
            .collect::<Vec<_>>()
    );
    let fit = *diag.report.nominal.fit_percent.get("psi").unwrap();
    assert!(fit > 95.0, "nominal held-out heading fit {fit} %");
}

/// `steering` from sway velocity and heading, without the yaw rate: the lumped coefficients
/// of the rate fit, within the same tolerance. Data: auv-core's steering model through its
/// own integrator (`test_models::steering_experiment`), sway noise 1 cm/s, heading 0.3 deg.
#[test]
fn steering_fits_from_sway_and_heading() {
    use auv_ident::test_models::{reference_steering, steering_experiment};
    let truth = reference_steering();
    let exps: Vec<Experiment> = (0..2)
        .map(|s| steering_experiment(&truth, 3000, 0.1, [0.01, 0.005, 0.005], 7 + s).unwrap())
        .collect();
    let without_r: Vec<Experiment> = exps
        .iter()
        .map(|e| {
            let mut x = Experiment::new(e.name.clone(), e.t().to_vec()).unwrap();
            for c in ["v", "psi", "delta_r"] {
                x.insert(c, e.channel(c).unwrap().to_vec()).unwrap();
            }
            x
        })
        .collect();
    let opts = IdentOptions {
        model: "steering".into(),
        ..IdentOptions::default()
    };
    let id = identify(&without_r, None, &opts).unwrap();
    assert_eq!(id.oe.output_names, ["v", "psi"]);
    let want = truth.params();
    for (j, name) in ["a11", "a12", "a21", "a22", "b1", "b2"].iter().enumerate() {
        let est = id.oe.param(name).unwrap();
        let se = id.oe.std_error(name).unwrap();
        println!("{name} = {est:.4} +- {se:.4} (truth {})", want[j]);
        // 3 % of the coefficient (or 0.02 of a small one) and four standard errors.
        assert!(
            (est - want[j]).abs() < (0.03 * want[j].abs()).max(0.02),
            "{name} = {est}, truth {}",
            want[j]
        );
        assert!((est - want[j]).abs() < 4.0 * se, "{name} = {est} +- {se}");
    }
}

/// `dof:heave` from depth alone (a pressure sensor, 2 cm noise), without a heave velocity:
/// Matsya 2.0's heave (mass with added mass 43.4 kg, `Z_w` 18.07 N s/m, `Z_ww` 73.75
/// N s^2/m^2, 1.96 N positively buoyant: `g = W - B = -1.96 N`), heave force steps of up to
/// 15 N. Data: auv-core's `DofPose` through its own integrator.
#[test]
fn heave_fits_from_depth_alone() {
    use auv_core::models::{Axis, Dof, DofPose};
    use auv_ident::test_models::{jittered_times, noisy_experiment, random_steps, simulate_core};
    let truth = Dof {
        axis: Axis::Heave,
        m: 43.4,
        d1: 18.07,
        d2: 73.75,
        g: -1.96,
    };
    let sys = DofPose::new(truth).unwrap();
    let exps: Vec<Experiment> = (0..2)
        .map(|k| {
            let mut rng = SplitMix64::new(300 + k);
            let t = jittered_times(3000, 0.1, 0.3, &mut rng);
            let tau = random_steps(&t, 15.0, 2.0, 8.0, &mut rng);
            let x0 = nalgebra::SVector::from([0.0, 1.0]);
            let x = simulate_core(&sys, &t, std::slice::from_ref(&tau), x0).unwrap();
            noisy_experiment(
                "heave",
                &t,
                &x,
                &["", "z"],
                &[0.0, 0.02],
                &[("tau", tau)],
                &mut rng,
            )
            .unwrap()
        })
        .collect();
    let id = identify(
        &exps,
        None,
        &IdentOptions {
            model: "dof:heave".into(),
            ..IdentOptions::default()
        },
    )
    .unwrap();
    assert_eq!(id.oe.output_names, ["z"]);
    for (name, want, tol) in [
        ("m", truth.m, 0.03 * truth.m),
        ("d1", truth.d1, 0.05 * truth.d1),
        ("d2", truth.d2, 0.05 * truth.d2),
        ("g", truth.g, 0.1),
    ] {
        let est = id.oe.param(name).unwrap();
        let se = id.oe.std_error(name).unwrap();
        println!("{name} = {est:.4} +- {se:.4} (truth {want})");
        assert!((est - want).abs() < tol, "{name} = {est}, truth {want}");
        assert!((est - want).abs() < 4.0 * se, "{name} = {est} +- {se}");
    }
}

/// `diving` from heave velocity, pitch and depth, without the pitch rate. Data: auv-core's
/// diving model through its own integrator; noise 1 cm/s, 0.1 deg, 2 cm.
#[test]
fn diving_fits_without_the_pitch_rate() {
    use auv_core::models::Diving;
    use auv_ident::test_models::{jittered_times, noisy_experiment, random_steps, simulate_core};
    let truth = Diving {
        u0: 1.5,
        c11: -0.9,
        c12: 0.3,
        c13: -0.1,
        c21: -0.2,
        c22: -1.1,
        c23: -0.6,
        d1: 0.2,
        d2: -0.8,
    };
    let exps: Vec<Experiment> = (0..2)
        .map(|k| {
            let mut rng = SplitMix64::new(500 + k);
            let t = jittered_times(3000, 0.1, 0.3, &mut rng);
            let ds = random_steps(&t, 0.2, 3.0, 8.0, &mut rng);
            let x0 = nalgebra::SVector::from([0.0, 0.0, 0.0, 5.0]);
            let x = simulate_core(&truth, &t, std::slice::from_ref(&ds), x0).unwrap();
            noisy_experiment(
                "diving",
                &t,
                &x,
                &["w", "", "theta", "z"],
                &[0.01, 0.0, 0.1f64.to_radians(), 0.02],
                &[("delta_s", ds)],
                &mut rng,
            )
            .unwrap()
        })
        .collect();
    let id = identify(
        &exps,
        None,
        &IdentOptions {
            model: "diving".into(),
            u0: Some(1.5),
            ..IdentOptions::default()
        },
    )
    .unwrap();
    assert_eq!(id.oe.output_names, ["w", "theta", "z"]);
    let want = truth.params();
    for (j, name) in Diving::PARAM_NAMES.iter().enumerate() {
        let est = id.oe.param(name).unwrap();
        let se = id.oe.std_error(name).unwrap();
        println!("{name} = {est:.4} +- {se:.4} (truth {})", want[j]);
        assert!(
            (est - want[j]).abs() < (0.03 * want[j].abs()).max(0.02),
            "{name} = {est}, truth {}",
            want[j]
        );
        assert!((est - want[j]).abs() < 4.0 * se, "{name} = {est} +- {se}");
    }
}
