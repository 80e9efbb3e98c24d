//! The numbers of `cargo run --release --example mako` (seed 003, MAKO): the four decoupled
//! DOF of eq. 6 against the coupled 6-DOF model of `vehicles/mako.toml`, and the closed
//! forms that explain where they part.

use crate::common;
use crate::mako;

/// Single-DOF motions: straight surge and pure heave excite no coupling term (CG at the
/// origin, symmetric thrusters, diagonal M and D), so the decoupled DOF are exact (1e-9:
/// the 60 s runs are steady to 1e-9).
#[test]
fn single_dof_motions_are_exact() {
    let m = mako::Mako::load(false);
    for u in mako::SPEEDS {
        let c = m.compare(u, 0.0, 0.0, m.thrusts_for(u, 0.0, 0.0).unwrap());
        assert!(
            c.surge_error().abs() < 1e-9 && c.v == 0.0 && c.r == 0.0,
            "{u}: {c:?}"
        );
    }
    for w in mako::HEAVE_SPEEDS {
        let c = m.compare(0.0, w, 0.0, m.thrusts_for(0.0, w, 0.0).unwrap());
        assert!(
            c.depth_rate_error().abs() < 1e-9 && c.theta == 0.0,
            "{w}: {c:?}"
        );
    }
}

/// With the Munk moment `-(m22 - m11) u v` the straight course loses directional stability
/// when it beats the yaw damping: on the linear sway-yaw pair, at
/// `U_c = sqrt(|Y_v| |N_r| / ((m22 - m11) m11))` = sqrt(15 * 3 / (39.5 * 37.5)) = 0.174 m/s
/// (bisection on the eigenvalues of the exact Jacobian to 1e-5 m/s against the closed form).
/// The decoupled yaw DOF is stable at every speed.
#[test]
fn straight_course_unstable_above_the_munk_speed() {
    let m = mako::Mako::load(false);
    let [surge, sway, _, yaw] = m.dofs;
    let uc = (sway.d1 * yaw.d1 / ((sway.m - surge.m) * surge.m)).sqrt();
    assert!(
        (m.critical_speed() - uc).abs() < 1e-5,
        "{} vs {uc}",
        m.critical_speed()
    );
    assert!(m.straight_course_growth(0.5) > 0.3);
    assert!(m.straight_course_growth(0.1) < 0.0);
    let no_munk = mako::Mako::load(true);
    assert_eq!(no_munk.critical_speed(), f64::INFINITY);
}

/// Steady turns with the Munk moments: above U_c the decoupled model under-predicts the yaw
/// rate by more than half even for gentle turns (0.02-0.05 rad/s), and over-predicts the
/// speed; the simplification fails at every tested speed and turn rate but the slowest.
#[test]
fn turns_with_munk_moments() {
    let r = mako::report(false);
    for (i, row) in r.turns.iter().enumerate() {
        for (j, c) in row.iter().enumerate() {
            let c = c.expect("within thrust");
            assert!(c.unsteady < 1e-3, "not steady at {i} {j}");
            assert!(c.yaw_error() < 0.0 && c.surge_error() > 0.0);
            if mako::SPEEDS[i] >= 0.4 {
                assert!(c.yaw_error() < -0.2, "{i} {j}: {}", c.yaw_error());
            }
        }
    }
    // Gentle turn at 0.4 m/s: 0.02 rad/s decoupled, about ten times that coupled.
    let c = r.turns[1][0].unwrap();
    assert!(c.r > 8.0 * c.r_dec, "{}", c.r);
}

/// Without the Munk moments (`drop_munk_moments` removes them with their skew-symmetric
/// partners in `C_A`, so the centripetal terms keep only the rigid-body mass `m`) the yaw DOF
/// is exactly decoupled, and the error is the centripetal coupling: the sway balance
/// `|Y_v| v + |Y_vv| |v| v = -m u r` sets a drift angle the decoupled model misses, and the
/// surge balance `|X_u| u + |X_uu| u^2 = X + m v r` a speed drop. Both closed forms hold at
/// the steady state to 1e-6 N. The simplification holds (surge error below 5 %, drift below
/// 5 deg) up to 0.05 rad/s from 0.4 m/s; the drift passes 5 deg from 0.1 rad/s.
#[test]
fn turns_without_munk_moments() {
    let m = mako::Mako::load(true);
    let [surge, sway, _, _] = m.dofs;
    let mass = m.params.mass_kg.unwrap();
    let r = mako::report(true);
    for (i, row) in r.turns.iter().enumerate() {
        for (j, c) in row.iter().enumerate() {
            let c = c.expect("within thrust");
            assert!((c.r - c.r_dec).abs() < 1e-9, "yaw {i} {j}");
            let sway_balance = sway.d1 * c.v + sway.d2 * c.v.abs() * c.v + mass * c.u * c.r;
            assert!(sway_balance.abs() < 1e-6, "sway {i} {j}: {sway_balance}");
            let x = c.thrust_n[2] + c.thrust_n[3];
            let surge_balance = surge.d1 * c.u + surge.d2 * c.u * c.u - (x + mass * c.v * c.r);
            assert!(surge_balance.abs() < 1e-6, "surge {i} {j}: {surge_balance}");
            let ok = c.surge_error().abs() < 0.05 && c.drift_rad().to_degrees().abs() < 5.0;
            if mako::TURN_RATES[j] <= 0.05 && mako::SPEEDS[i] >= 0.4 {
                assert!(ok, "{i} {j}");
            }
            if mako::TURN_RATES[j] >= 0.1 {
                assert!(!ok, "{i} {j}");
            }
        }
    }
}

/// Dives while moving ahead: the Munk pitch moment `(m33 - m11) u w` tilts the vehicle
/// against the restoring moment `B BG sin(theta)` (to 1e-3 relative: at 0.8 m/s a slow
/// heave-pitch mode is still settling after 60 s, by 1e-4 m/s over the last 5 s), and the
/// forward speed then changes the depth rate `z' = w cos(theta) - u sin(theta)`: 10 % off at
/// 0.2 m/s, the wrong sign at 0.8 m/s. Without the Munk moments the dive is exact.
#[test]
fn dives_while_moving_ahead() {
    let m = mako::Mako::load(false);
    let [surge, _, heave, _] = m.dofs;
    let bbg = m.params.buoyancy_n.unwrap() * (m.params.r_g_m[2] - m.params.r_b_m[2]);
    let r = mako::report(false);
    for row in &r.dives {
        for c in row.iter().flatten() {
            let munk = (heave.m - surge.m) * c.u * c.w;
            assert!(
                (munk - bbg * c.theta.sin()).abs() < 1e-3 * munk,
                "{munk} vs {}",
                bbg * c.theta.sin()
            );
            let zdot = c.w * c.theta.cos() - c.u * c.theta.sin();
            assert!((zdot - c.z_rate).abs() < 1e-9);
        }
    }
    let slow = r.dives[0][1].unwrap();
    assert!(
        (slow.depth_rate_error() - 0.10).abs() < 0.01,
        "{}",
        slow.depth_rate_error()
    );
    let fast = r.dives[3][1].unwrap();
    assert!(fast.z_rate < 0.0, "{}", fast.z_rate);
    let r0 = mako::report(true);
    for c in r0.dives.iter().flatten().flatten() {
        assert!(c.depth_rate_error().abs() < 1e-9);
    }
}

/// `scenarios/mako_turn.toml` (what `auv run` simulates) ends where the example's own 6-DOF
/// run with the same thrusts ends (the same RK4 steps: 1e-9), and there the decoupled DOF
/// are off as the grid says: the yaw rate 2.4 times the decoupled 0.106 rad/s, a drift of
/// 16 deg, the speed 16 % below the decoupled 0.399 m/s.
#[test]
fn mako_turn_scenario_matches_the_example() {
    let m = mako::Mako::load(false);
    let run = common::run_scenario("mako_turn");
    let x = run.states();
    let last = x[x.len() - 1];
    let t = |i: usize, n: f64| {
        let p = &m.params.thrusters[i];
        p.T_nn_forward * n * n
    };
    let f = [0.0, 0.0, t(2, 20.0), t(3, 14.0)];
    let [surge, _, _, yaw] = m.dofs;
    let (u_dec, r_dec) = (
        mako::steady(&surge, f[2] + f[3]),
        mako::steady(&yaw, mako::ARM_M * (f[2] - f[3])),
    );
    assert!(
        (u_dec - 0.399).abs() < 1e-3 && (r_dec - 0.106).abs() < 1e-3,
        "{u_dec} {r_dec}"
    );
    let c = m.compare(u_dec, 0.0, r_dec, f);
    for (a, b) in [(last[6], c.u), (last[7], c.v), (last[11], c.r)] {
        assert!((a - b).abs() < 1e-9, "{a} vs {b}");
    }
    assert!((c.r / r_dec - 2.4).abs() < 0.05, "{}", c.r / r_dec);
    assert!((c.drift_rad().to_degrees().abs() - 15.7).abs() < 0.3);
    assert!((c.surge_error() - 0.19).abs() < 0.01, "{}", c.surge_error());
}
