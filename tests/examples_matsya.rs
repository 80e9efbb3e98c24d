//! The numbers of `cargo run --release --example matsya` (seed 000, Matsya 2.0): drag fits of
//! the pool tests, free decay, the surge-and-depth coupling, and the PID steps.

use crate::common;
use crate::matsya_control;
use crate::matsya_drag;
use crate::matsya_dynamics;

use auv_core::vehicle::idx;

/// The example's copy of the pool data is the shared file, byte for byte.
#[test]
fn drag_data_copy_is_the_shared_file() {
    let shared = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../shared/data/matsya_drag.csv"
    );
    if let Ok(s) = std::fs::read_to_string(shared) {
        assert_eq!(s, common::read("examples/data/matsya_drag.csv"));
    }
}

/// Table 8's other columns and the second directions. The quadratic through three or four
/// points is plain least squares: the reference values are numpy's `polyfit` of the same
/// data (agreement to 1e-3, the rounding of the reference). The through-zero physical fits
/// are the non-negative least squares of `F = d1 v + d2 v^2` (scipy's `nnls`, 1e-3).
#[test]
fn drag_fits_per_direction() {
    let r = matsya_drag::drag_report();
    let quad = [
        ([73.9091, -1.1527, 1.6484], [81.25, 0.335, 1.561]),
        ([29.2, 34.34, 0.734], [20.1333, 49.46, -0.1773]),
        ([73.75, 18.075, 0.5875], [109.25, 9.385, 1.1625]),
    ];
    let origin = [
        ([10.971, 55.803], [11.816, 64.104]),
        ([41.69, 13.957], [47.684, 23.816]),
        ([23.192, 64.274], [19.51, 90.5]),
    ];
    for (k, (a, b)) in r.fits.iter().enumerate() {
        for (fit, q, o) in [(a, quad[k].0, origin[k].0), (b, quad[k].1, origin[k].1)] {
            for j in 0..3 {
                assert!(
                    (fit.quadratic[j] - q[j]).abs() < 1e-3 * q[j].abs().max(1.0),
                    "{} {} c{}: {}",
                    fit.axis,
                    fit.direction,
                    j + 1,
                    fit.quadratic[j]
                );
            }
            for j in 0..2 {
                assert!(
                    (fit.physical[j] - o[j]).abs() < 1e-3 * o[j],
                    "{} {} d{}: {}",
                    fit.axis,
                    fit.direction,
                    j + 1,
                    fit.physical[j]
                );
            }
            // Damping dissipates in every fit with the constraint.
            assert!(fit.physical_offset.d1 >= 0.0 && fit.physical_offset.d2 >= 0.0);
        }
    }
    // Surge forward is the only direction whose free quadratic has negative linear damping,
    // and the constraint holds it at zero there (the quadratic term takes over: 72.10).
    assert!(r.fits[0].0.quadratic[1] < 0.0);
    assert!(
        r.fits[0].0.physical_offset.at_bound[0]
            && (r.fits[0].0.physical_offset.d2 - 72.10).abs() < 0.01
    );
    // Table 8's misprinted 10.53 is closest to the through-zero linear term (10.97), 4% off:
    // no fit of the data gives it exactly.
    assert!((r.fits[0].0.physical[0] - 10.53).abs() < 0.05 * 10.53);
}

/// Backward, right and up drag more than forward, left and down, at every speed tested
/// (the thesis notes the asymmetry only for thrust). Means of the per-speed ratios, from the
/// table values directly (0.05 percentage points: arithmetic on four-digit data).
#[test]
fn drag_direction_difference() {
    let r = matsya_drag::drag_report();
    let means = [10.6, 17.1, 7.2];
    for (a, m) in r.asymmetry.iter().zip(means) {
        assert!(
            (a.mean_percent - m).abs() < 0.06,
            "{}: {}",
            a.axis,
            a.mean_percent
        );
        assert!(
            a.per_speed_percent.iter().all(|(_, p)| *p > 0.0),
            "{}",
            a.axis
        );
        // The difference grows with speed: it is in the quadratic term.
        assert!(a.per_speed_percent.last().unwrap().1 > a.per_speed_percent[0].1);
        assert!(a.fitted_ratio_at_top_speed > 1.1 && a.fitted_ratio_at_top_speed < 1.25);
    }
    // The vehicle file keeps Table 8's quadratic and linear terms but drops the offset c3:
    // it misses the low-speed drag, and the through-zero physical fit is at least twice as
    // close to the data on every axis.
    for (k, (file, fit)) in r.vehicle_file_rms.iter().enumerate() {
        assert!(*fit < 0.5 * file, "axis {k}: file {file}, fit {fit}");
    }
}

/// Free decay from 40 deg. Period and damping read off the extrema agree with the modes of
/// the model linearised at rest: roll within 1 % in period and 0.02 in damping ratio (the
/// only nonlinearities are sin(phi), which softens the restoring moment by at most 8 % at
/// 40 deg, and K_pp = 2.2e-3 N m s^2, negligible against K_p = 4.5 N m s at 3 rad/s); pitch
/// is damped more than its linear mode (0.30) because M_qq |q| = 0.87 |q| reaches 40 % of
/// M_q at the 2 rad/s of the first swing.
#[test]
fn roll_and_pitch_decay() {
    let roll = matsya_dynamics::free_decay(false);
    let td_lin =
        2.0 * std::f64::consts::PI / (roll.linear_wn * (1.0 - roll.linear_zeta.powi(2)).sqrt());
    assert!(
        (roll.read.period_secs - td_lin).abs() < 0.01 * td_lin,
        "{} vs {td_lin}",
        roll.read.period_secs
    );
    assert!(
        (roll.read.zeta - roll.linear_zeta).abs() < 0.02,
        "{} vs {}",
        roll.read.zeta,
        roll.linear_zeta
    );
    // The linear roll mode itself: wn = sqrt(B BG / (Ixx - K_pdot)), zeta = |K_p| / (2 wn I)
    // with 227.36 N * 0.1 m and 1.34 + 0.019 kg m^2 (1e-9: closed form of a 2x2 block).
    let wn = (227.36 * 0.1 / 1.359f64).sqrt();
    assert!(
        (roll.linear_wn - wn).abs() < 1e-9
            && (roll.linear_zeta - 4.5 / (2.0 * wn * 1.359)).abs() < 1e-9
    );
    let pitch = matsya_dynamics::free_decay(true);
    assert!(
        pitch.read.zeta > pitch.linear_zeta + 0.05 && pitch.read.zeta < 0.45,
        "{}",
        pitch.read.zeta
    );
    // Both settle within 2 deg in under 2.5 s (two periods, zeta about 0.4).
    assert!(roll.settle_2deg_secs < 2.5 && pitch.settle_2deg_secs < 2.5);
    // Extrema alternate in sign and shrink.
    for d in [&roll, &pitch] {
        for w in d.read.peaks.windows(2).take(4) {
            assert!(w[0] * w[1] < 0.0 && w[1].abs() < w[0].abs());
        }
    }
}

/// Seed inconsistency: the roll reading of sec. 8.2.2 (zeta 0.34, wn 1.738 rad/s) needs
/// B BG = 4.1 N m (BG = 1.8 cm), a fifth of Table 2's 22.7 N m, and with the identified
/// K_p = 4.5 N m s it would be damped at zeta 0.95, not 0.34.
#[test]
fn thesis_roll_reading_contradicts_table_2() {
    let (bbg, zeta) = matsya_dynamics::thesis_roll_implies();
    assert!((bbg - 4.105).abs() < 0.01, "{bbg}");
    assert!(bbg < 0.2 * matsya_dynamics::restoring_arm());
    assert!((zeta - 0.953).abs() < 0.005, "{zeta}");
}

/// The surge-and-depth run. At the end the nonlinear vehicle is steady (accelerations below
/// 1e-6) and its pitch balances the Munk moment against the restoring moment,
/// `(m_A33 - m_A11) u w = B BG sin(theta)`, to 1e-4 relative (RK4 at 12.5 ms, exact
/// equilibrium). The linearisation at rest has no pitch at all (the coupling is bilinear in
/// u and w); at the surge trim it has `dq'/dw = 8.0 u0 / 2.014` but over-predicts the heave
/// speed (its heave drag is linearised at w = 0) and so the pitch, nearly twice; only the
/// linearisation at the end state itself ends at the right pitch (1e-3 deg), with an RMS
/// error a ninth of the decoupled model's.
#[test]
fn surge_and_depth_pitch_coupling() {
    let s = matsya_dynamics::surge_and_depth();
    assert!(s.end_residual < 1e-6, "{}", s.end_residual);
    let end = s.nonlinear[s.nonlinear.len() - 1];
    let munk = matsya_dynamics::munk_pitch_coefficient() * end[idx::U] * end[idx::W];
    let restoring = matsya_dynamics::restoring_arm() * end[idx::THETA].sin();
    assert!(
        (munk - restoring).abs() < 1e-4 * munk,
        "{munk} vs {restoring}"
    );
    let nl = s.difference(&s.nonlinear);
    assert!(
        nl.max_pitch_deg > 2.0 && nl.max_pitch_deg < 2.7,
        "{}",
        nl.max_pitch_deg
    );
    let rest = s.difference(&s.linear_rest);
    assert_eq!(rest.max_pitch_deg, 0.0);
    assert_eq!(s.dqdot_dw_rest, 0.0);
    assert!((s.dqdot_dw_surge - 8.0 * s.u0_mps / (1.897 + 0.117)).abs() < 1e-9);
    let surge = s.difference(&s.linear_surge);
    assert!(
        surge.final_pitch_deg > 1.5 * nl.final_pitch_deg
            && surge.final_w_mps > 1.5 * nl.final_w_mps
    );
    let endlin = s.difference(&s.linear_end);
    assert!((endlin.final_pitch_deg - nl.final_pitch_deg).abs() < 1e-3);
    assert!(
        endlin.rms_pitch_error_deg < rest.rms_pitch_error_deg / 8.0,
        "{} vs {}",
        endlin.rms_pitch_error_deg,
        rest.rms_pitch_error_deg
    );
    // The decoupled model linearised at rest has only linear surge drag: it runs away to
    // twelve times the speed.
    assert!(rest.final_u_mps > 10.0 * nl.final_u_mps);
}

/// Depth PID, 1 m step: the same discrete PID (20 Hz, conditional anti-windup, 16 N limit)
/// on the nonlinear 6-DOF model and on its linearisation at rest. The linear model meets the
/// thesis's constraints (overshoot < 20 %, settling < 30 s) with the thesis's 18 % overshoot;
/// the nonlinear one overshoots less and settles later, as the thesis reports (Fig. 22),
/// because the quadratic heave drag Z_ww = -73.75 N s^2/m^2 (22 N at the 0.3 m/s descent,
/// more than the linear 5 N) damps it. Overshoot read to 0.1 %, settling to the 50 ms
/// output step.
#[test]
fn depth_step_linear_and_nonlinear() {
    let r = matsya_control::depth_step();
    assert!(
        (r.lin2.overshoot_percent - 17.7).abs() < 0.2,
        "{}",
        r.lin2.overshoot_percent
    );
    assert!(r.lin2.settling_secs < 30.0);
    assert!(
        (r.nl2.overshoot_percent - 10.9).abs() < 0.2,
        "{}",
        r.nl2.overshoot_percent
    );
    assert!(r.nl2.overshoot_percent < r.lin2.overshoot_percent - 5.0);
    // Thesis: "settling time for non linear model is 50 % more"; here 60 % (2 % band) and
    // 43 % (5 % band).
    let ratio2 = r.nl2.settling_secs / r.lin2.settling_secs;
    let ratio5 = r.nl5.settling_secs / r.lin5.settling_secs;
    assert!(
        ratio2 > 1.4 && ratio2 < 1.8 && ratio5 > 1.3 && ratio5 < 1.6,
        "{ratio2} {ratio5}"
    );
    // Thrust saturates at the start (16 N), and a pure heave manoeuvre does not pitch or
    // roll the vehicle (symmetric heave thrusters).
    assert!((r.peak_output - 16.0).abs() < 1e-6);
    assert!(r.max_other_angle_deg < 1e-9);
    // Both reach the set-point.
    let (zl, zn) = (
        r.linear[r.linear.len() - 1],
        r.nonlinear[r.nonlinear.len() - 1],
    );
    assert!((zl - 1.0).abs() < 0.01 && (zn - 1.0).abs() < 0.01);
}

/// Heading PID, 90 deg: the yaw DOF is nearly linear (N_rr = 1.1e-3 N m s^2), so linear and
/// nonlinear responses agree to 0.1 % of overshoot and 0.5 s of settling, as the thesis
/// says (Fig. 23). These gains meet both of its constraints (overshoot < 10 %, settling
/// < 20 s), which the thesis could not: its plant has the yaw inertia 3.81 kg m^2 (from
/// its transfer function), ours Izz - N_rdot = 2.56.
#[test]
fn heading_step_linear_and_nonlinear() {
    let r = matsya_control::heading_step();
    assert!((r.nl2.overshoot_percent - r.lin2.overshoot_percent).abs() < 0.1);
    assert!((r.nl2.settling_secs - r.lin2.settling_secs).abs() < 0.5);
    assert!(r.nl2.overshoot_percent < 10.0 && r.nl2.settling_secs < 20.0);
    assert!(r.peak_output <= 3.5 + 1e-6);
}

/// The thesis's printed gains (345, 1023, 20.34 read as Kp, Ki, Kd in N/m, N/(m s), N s/m)
/// destabilise the linear heave loop: Routh's condition fails by a factor of 3.3.
#[test]
fn thesis_depth_gains_fail_routh() {
    let (lhs, rhs) = matsya_control::thesis_gains_routh();
    assert!(lhs < rhs / 3.0, "{lhs} vs {rhs}");
}
