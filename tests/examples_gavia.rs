//! The numbers of `cargo run --release --example gavia` (seed 002, Gavia): Table 2 recovered
//! from trials logged at the seed's 0.5 Hz. (`tests/ident_gavia.rs` checks the same library
//! path at 4 Hz with open-loop random fins; this file checks the seed's rate, closed-loop
//! depth changes and its reported numbers.)

use crate::common;
use crate::gavia;

/// The vehicle file holds Table 2 per radian (Table 2 is per degree of fin).
#[test]
fn vehicle_file_is_table_2_per_radian() {
    let f = common::subsystems("gavia");
    let (lat, lon) = (
        f.lateral.unwrap().params(),
        f.longitudinal.unwrap().params(),
    );
    for (j, t) in gavia::TABLE_2_LATERAL.iter().enumerate() {
        let s = if j == 0 { 1.0 } else { gavia::PER_DEGREE };
        assert!((lat[j] * s - t).abs() < 1e-9, "lateral {j}");
    }
    for (j, t) in gavia::TABLE_2_LONGITUDINAL.iter().enumerate() {
        let s = if j < 2 { 1.0 } else { gavia::PER_DEGREE };
        assert!((lon[j] * s - t).abs() < 1e-9, "longitudinal {j}");
    }
}

fn check(r: &gavia::SubsystemId, seed_mse: f64) {
    // Equation error with the INS accelerations: every parameter within 2 % (c2, the tiny
    // restoring term, within 3 %), and within 4 standard errors (the regressors carry gyro
    // noise: errors in variables bias it by about a1 sigma_r^2 / var(r), 1e-5 here).
    for j in 0..r.truth.len() {
        let (e, t) = (r.ee.params[j], r.truth[j]);
        let tol = if r.ee.param_names[j] == "c2" {
            0.03
        } else {
            0.02
        };
        assert!(
            (e - t).abs() < tol * t.abs(),
            "EE {}: {e} vs {t}",
            r.ee.param_names[j]
        );
        assert!(
            (e - t).abs() < 4.0 * r.ee.std_errors[j],
            "EE {}: {e} vs {t} +- {}",
            r.ee.param_names[j],
            r.ee.std_errors[j]
        );
    }
    // The equation-error residual is the acceleration noise plus a1 times the gyro noise:
    // the seed's s^2 to 15 % (the scatter of a variance estimate from 800 samples is 5 %;
    // the seed's own value carries its model's errors too).
    let mse = r.ee.equations[0].mse * (180.0 / std::f64::consts::PI).powi(2);
    assert!(
        (mse - seed_mse).abs() < 0.15 * seed_mse,
        "{mse} vs {seed_mse}"
    );
    // Output error from there: within 3 standard errors and 0.5 % (fins, damping) or 1 %
    // (c2); and at least as close to the truth as equation error in the sense of the cost.
    for j in 0..r.truth.len() {
        let (o, t) = (r.oe.params[j], r.truth[j]);
        assert!(
            (o - t).abs() < 3.0 * r.oe.std_errors[j],
            "OE {}: {o} vs {t} +- {}",
            r.oe.param_names[j],
            r.oe.std_errors[j]
        );
        let tol = if r.oe.param_names[j] == "c2" {
            0.01
        } else {
            0.005
        };
        assert!(
            (o - t).abs() < tol * t.abs(),
            "OE {}: {o} vs {t}",
            r.oe.param_names[j]
        );
    }
    assert!(r.oe.cost <= r.oe.iterations[0].cost);
    // The free-run simulator reproduces the held-out segment.
    for (c, f) in r.validation.fit_percent() {
        let min = if c == "z" { 80.0 } else { 95.0 };
        assert!(f > min, "{c}: {f}");
    }
    // The four fins are independent: alternating signs with equal magnitudes (to 1 %).
    let fins = &r.oe.params[r.truth.len() - 4..];
    let m = fins.iter().map(|f| f.abs()).sum::<f64>() / 4.0;
    for (i, f) in fins.iter().enumerate() {
        assert!((f.abs() - m).abs() < 0.01 * m, "fin {i}");
        assert_eq!(f.signum(), r.truth[r.truth.len() - 4 + i].signum());
    }
}

#[test]
fn lateral_table_2_recovered_at_half_a_hertz() {
    let r = gavia::identify_lateral();
    assert_eq!(r.samples, 4 * 201);
    check(&r, 1.92e-4);
    // Eigenvalues: the heading integrator and a1 (seed: l_A1 = -0.9497, l_A2 = 0), to 0.3 %.
    assert!(r.modes[0].is_integrator());
    assert!((r.modes[1].eigenvalue.re + 0.9497).abs() < 0.003 * 0.9497 && r.modes[1].is_stable());
}

#[test]
fn longitudinal_table_2_recovered_at_half_a_hertz() {
    let r = gavia::identify_longitudinal();
    check(&r, 1.94e-4);
    // Eigenvalues: the depth integrator, -0.0105 and -0.8988 (seed's l_B), to 1 % (the slow
    // mode is c2 / c1 to first order, known to 1 %).
    assert!(r.modes[0].is_integrator());
    let slow = r.modes[1].eigenvalue.re;
    let fast = r.modes[2].eigenvalue.re;
    assert!((slow + 0.0105).abs() < 0.01 * 0.0105 + 5e-5, "{slow}");
    assert!((fast + 0.8988).abs() < 0.005 * 0.8988, "{fast}");
    assert!(r.modes[1].is_stable() && r.modes[2].is_stable());
}

/// Table 2's own modes are the seed's eigenvalues (to its printed digits): -0.9497 and 0;
/// 0, -0.0105 and -0.8988. Zero eigenvalues are integrators (heading, depth), which the
/// seed counts as "not equal to zero ... stable": they are marginal, and the stability comes
/// from the other, negative ones.
#[test]
fn table_2_eigenvalues() {
    let (lat, lon) = gavia::table_2_modes();
    assert!(lat[0].is_integrator() && (lat[1].eigenvalue.re + 0.9497).abs() < 1e-12);
    assert!(lon[0].is_integrator());
    assert!(
        (lon[1].eigenvalue.re + 0.0105).abs() < 5e-5
            && (lon[2].eigenvalue.re + 0.8988).abs() < 5e-5
    );
}
