//! The numbers of `cargo run --release --example hugin` (seed 001, HUGIN 4500): the seed's
//! identification procedure at its own 1 Hz on a survey mission simulated from eq. 30.
//! (`tests/ident_hugin.rs` checks the procedure on another model at 10 and 3.3 Hz; this file
//! checks the seed's vehicle, rate and numbers.)

use crate::common;
use crate::hugin;

/// The vehicle file holds eq. 30.
#[test]
fn vehicle_file_is_eq_30() {
    let s = common::subsystems("hugin4500").steering.unwrap();
    assert_eq!(s.params(), hugin::EQ_30);
}

/// One mission, the whole procedure.
///
/// - The ARX(2,2,1) poles at 1 Hz are eq. 30's `exp(lambda T)`: 0.9089 (slow mode) within
///   0.002 and 0.024 (fast mode, tau = 0.27 s) within 0.01. The fast pole is nearly zero at
///   this rate, so its relative error is large (and a negative estimate would have no real
///   logarithm); its eigenvalue comes out within 15 %, the slow one within 1 %.
/// - The black-box start (our eq. 29) is within 10 % of eq. 30 in every coefficient (the
///   seed's eq. 29 is within 3.3 %).
/// - Gauss-Newton lowers the cost only slightly (below 5 %; seed Table III: 1.4 %), as the
///   start is already the output-error fit of the resampled data, and changes the
///   parameters by less than 10 % (seed: at most 3.3 %).
/// - The result contains eq. 30: each coefficient within 3 standard errors, and the
///   likelihood ratio of eq. 30 below the 99 % point of chi-square with 6 degrees of freedom
///   (16.81). The noise level comes back within 3 % (the sum of 14,000 squared residuals).
#[test]
fn identification_at_1_hz_reproduces_eq_29_and_30() {
    let r = hugin::identify(hugin::SEED);
    let s = &r.start;
    assert_eq!(s.dt_secs, 1.0);
    let poles = hugin::discrete_poles(&s.arx_a);
    let lam = r.eigenvalues[0];
    assert!((poles[1] - lam[1].exp()).abs() < 0.002, "{poles:?}");
    assert!(
        (poles[0] - lam[0].exp()).abs() < 0.01 && poles[0] > 0.0,
        "{poles:?}"
    );
    for j in 0..6 {
        let rel = (r.start_params[j] - r.truth[j]).abs() / r.truth[j].abs();
        assert!(
            rel < 0.10,
            "start {j}: {} vs {}",
            r.start_params[j],
            r.truth[j]
        );
    }
    let e = r.eigenvalues[1];
    assert!((e[1] - lam[1]).abs() < 0.01 * lam[1].abs(), "{e:?}");
    assert!((e[0] - lam[0]).abs() < 0.15 * lam[0].abs(), "{e:?}");
    let it = &r.fit.iterations;
    assert!(
        r.fit.cost < it[0].cost && r.fit.cost > 0.95 * it[0].cost,
        "{} -> {}",
        it[0].cost,
        r.fit.cost
    );
    assert!(
        it.windows(2).all(|w| w[1].cost <= w[0].cost),
        "cost increases"
    );
    assert!(it.len() <= 30, "{} iterations", it.len());
    for j in 0..6 {
        let z = (r.fit.params[j] - r.truth[j]) / r.fit.std_errors[j];
        assert!(z.abs() < 3.0, "{}: z = {z}", hugin::EQ_30[j]);
        let (lo, hi) = r.fit.ci95[j];
        assert!(lo < r.truth[j] && r.truth[j] < hi);
        let change = (r.fit.params[j] / r.start_params[j] - 1.0).abs();
        assert!(change < 0.1, "change {j}: {change}");
    }
    assert!(
        r.lr_statistic >= -1e-6 && r.lr_statistic < 16.81,
        "{}",
        r.lr_statistic
    );
    let sigma = r.fit.noise_scale.sqrt();
    assert!(
        (sigma - hugin::NOISE_STD).abs() < 0.03 * hugin::NOISE_STD,
        "{sigma}"
    );
    // The fitted eigenvalues: the slow mode to 0.5 %, the fast one to 2 %.
    assert!((r.eigenvalues[2][1] - lam[1]).abs() < 0.005 * lam[1].abs());
    assert!((r.eigenvalues[2][0] - lam[0]).abs() < 0.02 * lam[0].abs());
}

/// The seed's own numbers: eq. 30 is stable (both eigenvalues negative although a11 > 0),
/// and its steady yaw-rate gain, (a21 b1 - a11 b2) / det A = -35.4 per rad of rudder, is
/// 140 deg/s at 4 deg of rudder: the seed's units cannot be SI rad/s (read in deg/s with the
/// rudder in rad it is a 44 m turning radius at 4 deg of rudder and 1.9 m/s). The seed's
/// eq. 28 is eq. 29's continuous-time transfer function printed in z
/// (`tests/ident_hugin.rs`).
#[test]
fn eq_30_is_stable_and_its_gain_is_not_si() {
    let e = hugin::eig2(&hugin::EQ_30);
    assert!(e[0] < e[1] && e[1] < 0.0, "{e:?}");
    let [a11, a12, a21, a22, b1, b2] = hugin::EQ_30;
    let det = a11 * a22 - a12 * a21;
    let gain = (a21 * b1 - a11 * b2) / det;
    assert!((gain + 35.4).abs() < 0.1, "{gain}");
    assert!((gain.abs() * 4f64.to_radians()).to_degrees() > 100.0);
    let r_degps = gain.abs() * 4f64.to_radians();
    let radius = 1.9 / r_degps.to_radians();
    assert!((radius - 44.0).abs() < 0.5, "{radius}");
}

/// `diagnose` on a mission with the speed drop (eq. 30 scaled by `u/u0` and `(u/u0)^2`,
/// speed 8 % down in the line-change turns): it names `surge_speed_variation` first, with the
/// exponents of seed 001 eq. 16 (1 and 2) within 0.15 (about 3 standard errors: the fit uses
/// the noisy logged `u` as an input), and a held-out gain in `r` of more than half a point
/// (the nominal model's turn error is twice the noise). `actuator_delay` is left out of the
/// candidates here to keep the test short (its profile search costs most of the 70 s the
/// full list takes; the example runs them all, and it is dropped there: the commands are
/// logged exactly when issued).
#[test]
fn diagnose_names_the_speed_drop_in_turns() {
    use auv_ident::diagnose::{DiagnoseOptions, diagnose};
    let truth = hugin::speed_drop_truth();
    let train = hugin::speed_drop_mission(&truth, 1200.0, hugin::SEED + 1);
    let valid = hugin::speed_drop_mission(&truth, 600.0, hugin::SEED + 2);
    let opts = DiagnoseOptions::for_model("steering").without("actuator_delay");
    let d = diagnose(&[train], Some(&[valid]), &opts).expect("diagnosis");
    let r = &d.report;
    assert_eq!(r.effects()[0], "surge_speed_variation", "{}", d.text());
    assert_eq!(r.findings.len(), 1, "{}", d.text());
    let f = &r.findings[0];
    let p = |n: &str| f.params.0.iter().find(|(k, _)| k == n).unwrap().1;
    assert!(
        (p("n_a") - 1.0).abs() < 0.15 && (p("n_b") - 2.0).abs() < 0.15,
        "{:?}",
        f.params
    );
    let gain = |c: &str| {
        f.validation_fit_gain
            .0
            .iter()
            .find(|(k, _)| k == c)
            .unwrap()
            .1
    };
    assert!(
        gain("r") > 0.5 && gain("v") > -0.5,
        "{:?}",
        f.validation_fit_gain
    );
    assert!(
        r.symptoms.iter().any(|s| s.contains("sustained turns")),
        "{:?}",
        r.symptoms
    );
}
