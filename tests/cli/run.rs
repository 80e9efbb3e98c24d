//! `auv run` end to end: the shipped scenarios, their CSV and MCAP files, checked in numbers.

use crate::common::*;
use std::f64::consts::PI;
use std::path::Path;

fn run_scenario(dir: &Path, scenario: &Path, out: &str) -> Table {
    let o = run_in(dir, &["run", scenario.to_str().unwrap(), "-o", out, "-q"]);
    assert!(o.status.success(), "auv run failed: {}", stderr(&o));
    Table::read(&dir.join(out))
}

#[test]
fn remus100_turn_csv_layout_and_actuator_lags() {
    let dir = tempfile::tempdir().unwrap();
    let t = run_scenario(dir.path(), &scenario("remus100_turn.toml"), "turn.csv");
    let expected: Vec<&str> = "t x y z phi theta psi u v w p q r n delta_r delta_s n_actual delta_r_actual delta_s_actual"
        .split(' ')
        .collect();
    assert_eq!(t.names, expected);
    // 60 s at 50 Hz, both ends included; sample k at exactly k / 50 s.
    assert_eq!(t.rows, 3001);
    for (k, &tk) in t.col("t").iter().enumerate() {
        assert_eq!(tk, k as f64 / 50.0);
    }
    // Commands in SI: 1525 rpm = 25.4167 rev/s, 5 deg in rad, stern plane 0.
    assert!(t.col("n").iter().all(|&n| n == 1525.0 / 60.0));
    assert!(t.col("delta_r").iter().all(|&d| d == 5f64.to_radians()));
    assert!(t.col("delta_s").iter().all(|&d| d == 0.0));
    // From rest, each actuator is a first-order lag of its command, n_c (1 - exp(-t/T)),
    // with T = 1 s (propeller) and 0.1 s (rudder). RK4 at h = 0.02 s errs by about
    // (h/T)^4 / 120 relative per unit time: 1e-9 for the propeller, 1.3e-5 for the rudder.
    for &tk in &[0.5, 1.0, 2.0, 5.0] {
        let n = t.at("n_actual", tk);
        let exact = 1525.0 / 60.0 * (1.0 - (-tk).exp());
        assert!(
            (n - exact).abs() < 1e-8 * exact,
            "n_actual({tk}) = {n}, lag gives {exact}"
        );
    }
    for &tk in &[0.1, 0.2, 0.5] {
        let d = t.at("delta_r_actual", tk);
        let exact = 5f64.to_radians() * (1.0 - (-tk / 0.1).exp());
        assert!(
            (d - exact).abs() < 2e-5 * exact,
            "delta_r_actual({tk}) = {d}, lag gives {exact}"
        );
    }
    // The stern plane stays at zero: no pitch command.
    assert!(t.col("delta_s_actual").iter().all(|&d| d == 0.0));
}

#[test]
fn remus100_turn_is_a_steady_port_turn_consistent_with_the_kinematics() {
    let dir = tempfile::tempdir().unwrap();
    let t = run_scenario(dir.path(), &scenario("remus100_turn.toml"), "turn.csv");
    // Positive rudder turns the bow to port (SNAME): yaw rate negative, heading decreasing.
    let r60 = t.last("r");
    assert!(r60 < -0.03, "r(60) = {r60}");
    assert!(
        t.last("psi") < -PI,
        "the vehicle turns more than half a circle in 60 s"
    );
    // Steady by the end: yaw rate and speed change less than 1 % over the last 10 s.
    let (r50, u50, u60) = (t.at("r", 50.0), t.at("u", 50.0), t.last("u"));
    assert!((r60 - r50).abs() < 0.01 * r60.abs(), "r {r50} -> {r60}");
    assert!((u60 - u50).abs() < 0.01 * u60, "u {u50} -> {u60}");
    // Kinematics: x' = u cos psi - v sin psi, y' = u sin psi + v cos psi at small roll and
    // pitch (both below 0.2 deg here). Central differences at 0.02 s err by h^2 x''' / 6,
    // about 1e-5 m/s on this turn; the roll/pitch terms are below 5e-3 m/s.
    let (x, y, u, v, psi) = (t.col("x"), t.col("y"), t.col("u"), t.col("v"), t.col("psi"));
    for i in (100..t.rows - 1).step_by(97) {
        let dx = (x[i + 1] - x[i - 1]) / 0.04;
        let dy = (y[i + 1] - y[i - 1]) / 0.04;
        let ex = u[i] * psi[i].cos() - v[i] * psi[i].sin();
        let ey = u[i] * psi[i].sin() + v[i] * psi[i].cos();
        assert!(
            (dx - ex).abs() < 5e-3 && (dy - ey).abs() < 5e-3,
            "t = {}: {dx} vs {ex}, {dy} vs {ey}",
            t.col("t")[i]
        );
    }
    // The steady turning circle: points 20 s apart (1.26 rad of arc) on the path lie on a
    // circle of radius U / |r|, U the horizontal speed. The turn is steady to 1e-9 from
    // t = 20 s; roll and pitch (below 0.1 deg) and the slow depth change shift it by less
    // than 1e-3.
    let speed = (u60 * u60 + t.last("v").powi(2)).sqrt();
    let radius = speed / r60.abs();
    let pts: Vec<(f64, f64)> = [20.0, 40.0, 60.0]
        .iter()
        .map(|&tk| (t.at("x", tk), t.at("y", tk)))
        .collect();
    let side = |a: (f64, f64), b: (f64, f64)| ((a.0 - b.0).powi(2) + (a.1 - b.1).powi(2)).sqrt();
    let (a, b, c) = (
        side(pts[0], pts[1]),
        side(pts[1], pts[2]),
        side(pts[2], pts[0]),
    );
    let area = ((pts[1].0 - pts[0].0) * (pts[2].1 - pts[0].1)
        - (pts[2].0 - pts[0].0) * (pts[1].1 - pts[0].1))
        .abs()
        / 2.0;
    let circumradius = a * b * c / (4.0 * area);
    assert!(
        (circumradius - radius).abs() < 1e-3 * radius,
        "path radius {circumradius} m, U/r = {radius} m"
    );
}

/// Replaces `from` by `to` in a text, which must contain it.
fn edit(text: &str, from: &str, to: &str) -> String {
    assert!(text.contains(from), "{from:?} not in the text");
    text.replacen(from, to, 1)
}

#[test]
fn current_is_galilean_for_a_vehicle_whose_thrust_sees_the_water() {
    // In a uniform irrotational current the motion relative to the water does not depend on
    // the current, if the vehicle starts at rest relative to the water and nothing in the
    // model reads the velocity over ground. Fossen's REMUS propeller reads the speed over
    // ground (advance_speed = "ground_speed"), which breaks this; with "relative_speed" the
    // positions must differ by exactly v_c t and the velocities by R^T v_c.
    let dir = tempfile::tempdir().unwrap();
    let veh = std::fs::read_to_string(root().join("vehicles/remus100.toml")).unwrap();
    std::fs::write(
        dir.path().join("remus_rel.toml"),
        edit(
            &veh,
            "advance_speed = \"ground_speed\"",
            "advance_speed = \"relative_speed\"",
        ),
    )
    .unwrap();
    let base = std::fs::read_to_string(scenario("remus100_turn_current.toml")).unwrap();
    let base = edit(
        &base,
        "vehicle = \"remus100\"",
        "vehicle = \"remus_rel.toml\"",
    );
    let (vc, beta) = (0.5, 170f64.to_radians());
    // Heading 0 at the start: body axes are NED axes, so the water velocity is (u, v).
    let with = edit(
        &base,
        "[current]",
        &format!(
            "[initial]\nu = {}\nv = {}\n\n[current]",
            vc * beta.cos(),
            vc * beta.sin()
        ),
    );
    let without = edit(&base, "speed_mps = 0.5", "speed_mps = 0.0");
    std::fs::write(dir.path().join("with.toml"), with).unwrap();
    std::fs::write(dir.path().join("without.toml"), without).unwrap();
    let a = run_scenario(dir.path(), &dir.path().join("with.toml"), "a.csv");
    let b = run_scenario(dir.path(), &dir.path().join("without.toml"), "b.csv");
    let (cn, ce) = (vc * beta.cos(), vc * beta.sin());
    for i in (0..a.rows).step_by(250) {
        let tk = a.col("t")[i];
        // The two runs integrate the same relative motion in different variables (velocity
        // over ground vs through the water), so RK4's truncation errors differ slightly:
        // measured 6e-12 m after 60 s; allow 1e-9 m and 1e-10 rad.
        assert!(
            (a.col("x")[i] - b.col("x")[i] - cn * tk).abs() < 1e-9,
            "x at {tk}"
        );
        assert!(
            (a.col("y")[i] - b.col("y")[i] - ce * tk).abs() < 1e-9,
            "y at {tk}"
        );
        assert!((a.col("z")[i] - b.col("z")[i]).abs() < 1e-9, "z at {tk}");
        for ang in ["phi", "theta", "psi"] {
            assert!(
                (a.col(ang)[i] - b.col(ang)[i]).abs() < 1e-10,
                "{ang} at {tk}"
            );
        }
        // Velocities over ground differ by the current in body axes, R(phi, theta, psi)^T v_c.
        let (sf, cf) = a.col("phi")[i].sin_cos();
        let (st, ct) = a.col("theta")[i].sin_cos();
        let (sp, cp) = a.col("psi")[i].sin_cos();
        let uc = cp * ct * cn + sp * ct * ce;
        let vcb = (cp * st * sf - sp * cf) * cn + (sp * st * sf + cp * cf) * ce;
        let wc = (cp * st * cf + sp * sf) * cn + (sp * st * cf - cp * sf) * ce;
        assert!(
            (a.col("u")[i] - b.col("u")[i] - uc).abs() < 1e-9,
            "u at {tk}"
        );
        assert!(
            (a.col("v")[i] - b.col("v")[i] - vcb).abs() < 1e-9,
            "v at {tk}"
        );
        assert!(
            (a.col("w")[i] - b.col("w")[i] - wc).abs() < 1e-9,
            "w at {tk}"
        );
    }
}

#[test]
fn remus100_turn_current_drifts_with_the_water() {
    // The shipped scenario starts at rest over ground (moving at -v_c through the water) and
    // its propeller reads the speed over ground, so the drift is not exactly v_c t: the
    // displacement relative to the same turn without current is v_c t to within 15 %
    // (measured 3 %), in the direction the water flows towards (170 deg).
    let dir = tempfile::tempdir().unwrap();
    let a = run_scenario(dir.path(), &scenario("remus100_turn_current.toml"), "a.csv");
    let b = run_scenario(dir.path(), &scenario("remus100_turn.toml"), "b.csv");
    let (dx, dy) = (a.last("x") - b.last("x"), a.last("y") - b.last("y"));
    let drift = (dx * dx + dy * dy).sqrt();
    assert!((drift - 30.0).abs() < 4.5, "drift {drift} m, v_c t = 30 m");
    let dir_deg = dy.atan2(dx).to_degrees();
    assert!(
        (dir_deg - 170.0).abs() < 10.0,
        "drift towards {dir_deg} deg"
    );
}

#[test]
fn zigzag_reverses_at_the_heading_thresholds() {
    let dir = tempfile::tempdir().unwrap();
    let t = run_scenario(dir.path(), &scenario("remus100_zigzag.toml"), "zz.csv");
    let (time, psi, rud) = (t.col("t"), t.col("psi"), t.col("delta_r"));
    let start = time.iter().position(|&x| x == 20.0).unwrap();
    let psi0 = psi[start];
    let amp = 10f64.to_radians();
    assert!(
        rud[..start].iter().all(|&d| d == 0.0),
        "no rudder before the start"
    );
    assert_eq!(rud[start], amp, "first command +10 deg at t = 20 s");
    // Control and output run at 50 Hz, so the command at each sample reflects the heading of
    // that sample: the rudder reverses exactly at the first sample beyond the threshold,
    // alternately on each side.
    let mut reversals = Vec::new();
    let mut side = 0.0;
    for i in start + 1..t.rows {
        let dev = psi[i] - psi0;
        if rud[i] != rud[i - 1] {
            assert!(
                dev.abs() >= amp,
                "reversal at t = {} with deviation {} deg",
                time[i],
                dev.to_degrees()
            );
            let s = dev.signum();
            assert_ne!(s, side, "two reversals on the same side");
            side = s;
            assert!(
                (psi[i - 1] - psi0) * s < amp,
                "reversal late at t = {}",
                time[i]
            );
            assert_eq!(rud[i], -rud[i - 1]);
            reversals.push(time[i]);
        }
    }
    // 80 s of zig-zag with a half period of about 3 s: at least 20 reversals, evenly spaced
    // once the first (a quarter swing from straight) is past.
    assert!(reversals.len() >= 20, "{} reversals", reversals.len());
    let half: Vec<f64> = reversals.windows(2).skip(1).map(|w| w[1] - w[0]).collect();
    let mean = half.iter().sum::<f64>() / half.len() as f64;
    assert!(
        half.iter().all(|h| (h - mean).abs() < 0.1),
        "half periods {half:?}"
    );
    // Overshoot: the heading swings beyond the threshold after each reversal.
    let max_dev = psi[start..]
        .iter()
        .map(|p| (p - psi0).abs())
        .fold(0.0, f64::max);
    assert!(
        max_dev > amp && max_dev < 2.0 * amp,
        "largest deviation {} deg",
        max_dev.to_degrees()
    );
}

#[test]
fn stdout_output_equals_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let s = scenario("remus100_turn.toml");
    let o = run_in(dir.path(), &["run", s.to_str().unwrap(), "-o", "-"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o2 = run_in(
        dir.path(),
        &["run", s.to_str().unwrap(), "-o", "f.csv", "-q"],
    );
    assert!(o2.status.success());
    assert_eq!(o.stdout, std::fs::read(dir.path().join("f.csv")).unwrap());
    // `-o -` writes no file; the default name is <scenario name>.csv.
    let o3 = run_in(dir.path(), &["run", s.to_str().unwrap(), "-q"]);
    assert!(o3.status.success());
    assert_eq!(files(dir.path()), vec!["f.csv", "remus100_turn.csv"]);
}

#[test]
fn a_diverging_run_fails_and_leaves_no_file() {
    // RK4 is unstable on the 0.1 s rudder lag once h / T > 2.78: a 0.5 s step diverges.
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(scenario("remus100_turn.toml")).unwrap();
    let text = text
        .replace("step_secs = 0.02", "step_secs = 0.5")
        .replace("rate_hz = 50.0", "rate_hz = 2.0");
    std::fs::write(
        dir.path().join("unstable.toml"),
        text.replace(
            "vehicle = \"remus100\"",
            &format!(
                "vehicle = {:?}",
                root().join("vehicles/remus100.toml").display().to_string()
            ),
        ),
    )
    .unwrap();
    for out in ["out.csv", "out.mcap"] {
        let o = run_in(dir.path(), &["run", "unstable.toml", "-o", out]);
        assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
        let e = stderr(&o);
        assert!(
            (e.contains("not finite") || e.contains("diverged")) && e.contains("no output written"),
            "{e}"
        );
    }
    assert_eq!(
        files(dir.path()),
        vec!["unstable.toml"],
        "no output and no temporary file left"
    );
}

#[test]
fn matsya_pid_mission_reaches_depth_and_heading_through_the_allocation() {
    let dir = tempfile::tempdir().unwrap();
    let t = run_scenario(dir.path(), &scenario("matsya2_depth_heading.toml"), "m.csv");
    assert_eq!(
        &t.names[t.names.len() - 2..],
        ["z_ref", "psi_ref"],
        "set-point columns"
    );
    assert_eq!(t.at("z_ref", 1.95), 0.0);
    assert_eq!(t.at("z_ref", 2.0), 1.0);
    assert_eq!(t.at("psi_ref", 30.0), 90f64.to_radians());
    let (time, z, psi) = (t.col("t"), t.col("z"), t.col("psi"));
    // Depth: the seed's targets (overshoot < 20 %, settling < 30 s), measured 7 % and 12 s.
    let zmax = z.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    assert!(zmax > 1.0 && zmax < 1.2, "overshoot {}", zmax - 1.0);
    for (k, &tk) in time.iter().enumerate() {
        if tk >= 32.0 {
            assert!((z[k] - 1.0).abs() < 0.05, "depth {} at {tk}", z[k]);
        }
        // Heading within 2 deg from 10 s after the command, overshoot under 10 % (9 deg).
        if tk >= 40.0 {
            assert!(
                (psi[k].to_degrees() - 90.0).abs() < 2.0,
                "heading {} at {tk}",
                psi[k].to_degrees()
            );
        }
    }
    assert!(psi.iter().all(|p| p.to_degrees() < 99.0));
    // Allocation: the heave demand goes to the vertical pair equally, the yaw moment to the
    // surge pair as equal and opposite thrusts (T = 0.004 n^2 forward, 0.0032 n^2 reverse),
    // nothing to the sway pair. At the end the integrator holds the 1.96 N of net buoyancy:
    // 0.98 N per vertical thruster, n = sqrt(0.98 / 0.004) = 15.65 rev/s.
    let thrust = |n: f64| {
        if n >= 0.0 {
            0.004 * n * n
        } else {
            -0.0032 * n * n
        }
    };
    for k in (0..t.rows).step_by(37) {
        // Equal to the rounding of the pseudo-inverse (SVD): 1e-12 relative.
        let (n1, n2) = (t.col("thr1")[k], t.col("thr2")[k]);
        assert!(
            (n1 - n2).abs() <= 1e-12 * n1.abs().max(1.0),
            "vertical pair {n1} {n2}"
        );
        let (t3, t4) = (thrust(t.col("thr3")[k]), thrust(t.col("thr4")[k]));
        assert!(
            (t3 + t4).abs() < 1e-9,
            "surge pair {t3} {t4} at {}",
            time[k]
        );
        assert_eq!(t.col("thr5")[k], 0.0);
        assert_eq!(t.col("thr6")[k], 0.0);
    }
    let n_end = t.last("thr1");
    assert!(
        (n_end - (0.98f64 / 0.004).sqrt()).abs() < 0.05,
        "hover command {n_end}"
    );
}

#[test]
fn replaying_logged_commands_reproduces_a_closed_loop_run_exactly() {
    // The zig-zag's rudder changes only at control ticks, which are output samples here; its
    // logged commands (t, delta_r in rad, n in rev/s) replayed as an [input_csv] give the same
    // piecewise-constant input, the same integration steps and so the same numbers, bit for
    // bit (the CSV's shortest round-trip decimals parse back to the same doubles).
    let dir = tempfile::tempdir().unwrap();
    let zz = run_scenario(dir.path(), &scenario("remus100_zigzag.toml"), "zz.csv");
    let mut log = String::from("t,delta_r,n\n");
    for k in 0..zz.rows {
        log.push_str(&format!(
            "{:?},{:?},{:?}\n",
            zz.col("t")[k],
            zz.col("delta_r")[k],
            zz.col("n")[k]
        ));
    }
    std::fs::write(dir.path().join("log.csv"), log).unwrap();
    let text = std::fs::read_to_string(scenario("remus100_zigzag.toml")).unwrap();
    let head = text.split("[inputs]").next().unwrap();
    let replay = format!("{head}[inputs]\ndelta_s_deg = 0.0\n\n[input_csv]\nfile = \"log.csv\"\n");
    std::fs::write(dir.path().join("replay.toml"), replay).unwrap();
    let r = run_scenario(dir.path(), &dir.path().join("replay.toml"), "r.csv");
    assert_eq!(r.names, zz.names);
    for name in &zz.names {
        assert_eq!(r.col(name), zz.col(name), "column {name}");
    }
}

#[test]
fn logged_commands_hold_between_rows_and_over_missing_cells() {
    // Rows at t = 0, 1.5, 4 s; the empty cell at 1.5 s keeps 100 rpm; units from the header.
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("cmd.csv"),
        "t,n_rpm,delta_r_deg,unused\n0,100,0,7\n1.5,,2,7\n4,300,-2,7\n",
    )
    .unwrap();
    let scen = format!(
        "vehicle = {:?}\nduration_secs = 5.0\n[integrator]\nstep_secs = 0.05\n[output]\nrate_hz = 2.0\n[input_csv]\nfile = \"cmd.csv\"\n",
        root().join("vehicles/remus100.toml").display().to_string()
    );
    std::fs::write(dir.path().join("s.toml"), scen).unwrap();
    let t = run_scenario(dir.path(), &dir.path().join("s.toml"), "o.csv");
    let n: Vec<f64> = t.col("n").iter().map(|v| v * 60.0).collect();
    let d: Vec<f64> = t.col("delta_r").iter().map(|v| v.to_degrees()).collect();
    // Samples at 0, 0.5, ..., 5 s.
    let n_expect = [
        100.0, 100.0, 100.0, 100.0, 100.0, 100.0, 100.0, 100.0, 300.0, 300.0, 300.0,
    ];
    let d_expect = [0.0, 0.0, 0.0, 2.0, 2.0, 2.0, 2.0, 2.0, -2.0, -2.0, -2.0];
    for k in 0..11 {
        assert!(
            (n[k] - n_expect[k]).abs() < 1e-9 && (d[k] - d_expect[k]).abs() < 1e-9,
            "sample {k}: n {} rpm, delta_r {} deg",
            n[k],
            d[k]
        );
    }
}

#[test]
fn interrupting_a_run_leaves_no_file() {
    // A long simulation, interrupted while it writes: exit code 130 and no file, not even the
    // hidden partial one.
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(scenario("remus100_turn.toml")).unwrap();
    let text = text
        .replace("duration_secs = 60.0", "duration_secs = 100000.0")
        .replace(
            "vehicle = \"remus100\"",
            &format!(
                "vehicle = {:?}",
                root().join("vehicles/remus100.toml").display().to_string()
            ),
        );
    std::fs::write(dir.path().join("long.toml"), text).unwrap();
    let child = auv()
        .current_dir(dir.path())
        .args(["run", "long.toml", "-o", "long.mcap"])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let start = std::time::Instant::now();
    while !files(dir.path()).iter().any(|f| f.ends_with(".partial")) {
        assert!(start.elapsed().as_secs() < 60, "no partial file appeared");
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    std::thread::sleep(std::time::Duration::from_millis(100));
    assert!(
        std::process::Command::new("kill")
            .args(["-INT", &child.id().to_string()])
            .status()
            .unwrap()
            .success()
    );
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(130), "{}", stderr(&out));
    assert!(stderr(&out).contains("no output written"));
    assert_eq!(files(dir.path()), vec!["long.toml"]);
}

/// HUGIN 4500's steering model of seed 001 eq. 30 in a scenario (`hugin4500_line_change`):
/// columns `t v r psi delta_r`, and `v`, `r` equal to the exact solution of the linear ODE
/// over the piecewise-constant rudder (`x(t) = x_ss + e^{A (t - t_k)} (x(t_k) - x_ss)`,
/// `e^{At}` by Sylvester's formula for the two distinct real eigenvalues) to 1e-5 of their
/// range (RK45 at rtol 1e-6), and `psi` to the exact integral of `r`
/// (`x_ss h + A^-1 (e^{Ah} - I)(x(t_k) - x_ss)` per segment) to 1e-5 of its range.
#[test]
fn hugin_eq30_line_change_is_the_exact_linear_response() {
    let dir = tempfile::tempdir().unwrap();
    let t = run_scenario(dir.path(), &scenario("hugin4500_line_change.toml"), "h.csv");
    assert_eq!(t.names, ["t", "v", "r", "psi", "delta_r"]);
    // vehicles/hugin4500.toml (seed 001 eq. 30; tests/core_models.rs checks the file).
    let (a11, a12, a21, a22, b1, b2): (f64, f64, f64, f64, f64, f64) =
        (1.529, 0.190, -44.970, -5.355, 1.490, -35.586);
    let (tr, det) = (a11 + a22, a11 * a22 - a12 * a21);
    let disc = (tr * tr - 4.0 * det).sqrt();
    let (l1, l2) = ((tr + disc) / 2.0, (tr - disc) / 2.0);
    let expm = |h: f64| {
        let (e1, e2) = ((l1 * h).exp(), (l2 * h).exp());
        let c0 = (l1 * e2 - l2 * e1) / (l1 - l2);
        let c1 = (e1 - e2) / (l1 - l2);
        [[c0 + c1 * a11, c1 * a12], [c1 * a21, c0 + c1 * a22]]
    };
    let steady = |d: f64| {
        // x_ss = -A^-1 B d
        let (bv, br) = (b1 * d, b2 * d);
        [-(a22 * bv - a12 * br) / det, -(-a21 * bv + a11 * br) / det]
    };
    let deg = std::f64::consts::PI / 180.0;
    let rudder = |tk: f64| match tk {
        x if x < 10.0 => 0.0,
        x if x < 80.0 => 4.0 * deg,
        x if x < 84.0 => -2.0 * deg,
        _ => 0.0,
    };
    // Exact propagation between the switch times and the samples.
    let mut events: Vec<f64> = t.col("t").to_vec();
    events.extend([10.0, 80.0, 84.0]);
    events.sort_by(f64::total_cmp);
    events.dedup();
    let mut x = [0.0, 0.0, 0.0]; // v, r, psi
    let mut exact = std::collections::HashMap::new();
    for w in events.windows(2) {
        exact.insert(w[0].to_bits(), x);
        let (d, h) = (rudder(w[0]), w[1] - w[0]);
        let (ss, e) = (steady(d), expm(h));
        let dx = [x[0] - ss[0], x[1] - ss[1]];
        // (e^{Ah} - I) dx, then the r row of A^-1 applied to it.
        let g = [
            (e[0][0] - 1.0) * dx[0] + e[0][1] * dx[1],
            e[1][0] * dx[0] + (e[1][1] - 1.0) * dx[1],
        ];
        let dpsi = ss[1] * h + (-a21 * g[0] + a11 * g[1]) / det;
        x = [
            ss[0] + e[0][0] * dx[0] + e[0][1] * dx[1],
            ss[1] + e[1][0] * dx[0] + e[1][1] * dx[1],
            x[2] + dpsi,
        ];
    }
    exact.insert(events[events.len() - 1].to_bits(), x);
    let (v, r) = (t.col("v"), t.col("r"));
    let range = r.iter().fold(0.0f64, |m, a| m.max(a.abs()));
    for (k, &tk) in t.col("t").iter().enumerate() {
        let e = exact[&tk.to_bits()];
        assert!(
            (v[k] - e[0]).abs() < 1e-5 * range,
            "v at {tk}: {} vs {}",
            v[k],
            e[0]
        );
        assert!(
            (r[k] - e[1]).abs() < 1e-5 * range,
            "r at {tk}: {} vs {}",
            r[k],
            e[1]
        );
        assert!(
            (t.col("delta_r")[k] - rudder(tk)).abs() < 1e-15,
            "delta_r at {tk}"
        );
    }
    let psi = t.col("psi");
    let psi_range = psi.iter().fold(0.0f64, |m, a| m.max(a.abs()));
    for (k, &tk) in t.col("t").iter().enumerate() {
        let e = exact[&tk.to_bits()][2];
        assert!(
            (psi[k] - e).abs() < 1e-5 * psi_range,
            "psi at {tk}: {} vs {e}",
            psi[k]
        );
    }
}

/// A scenario asking the steering model for what it does not have is an input error naming
/// the key; MCAP needs a 6-DOF pose.
#[test]
fn hugin_scenario_errors_name_the_key() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(scenario("hugin4500_line_change.toml")).unwrap();
    // A propeller command: the steering model has no such input.
    let edited = text.replace(
        "[inputs.delta_r_deg]",
        "[inputs]\nn_rpm = 1200.0\n\n[inputs.delta_r_deg]",
    );
    std::fs::write(dir.path().join("bad.toml"), edited).unwrap();
    let o = run_in(dir.path(), &["run", "bad.toml", "-o", "x.csv"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("inputs.n_rpm"), "{}", stderr(&o));
    assert!(stderr(&o).contains("delta_r"), "{}", stderr(&o));
    assert!(!dir.path().join("x.csv").exists());
    let edited = text.replace(
        "vehicle = \"hugin4500\"",
        "vehicle = \"hugin4500\"\n[current]\nspeed_mps = 0.3\n",
    );
    std::fs::write(dir.path().join("cur.toml"), edited).unwrap();
    let o = run_in(dir.path(), &["run", "cur.toml", "-o", "x.csv"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("current"), "{}", stderr(&o));
    let o = run_in(
        dir.path(),
        &[
            "run",
            scenario("hugin4500_line_change.toml").to_str().unwrap(),
            "-o",
            "x.mcap",
        ],
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("6-DOF"), "{}", stderr(&o));
}
