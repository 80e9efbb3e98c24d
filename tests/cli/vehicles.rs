//! `auv vehicles` and `auv linearize`, including an installed binary away from the workspace.

use crate::common::*;
use serde_json::Value;

#[test]
fn vehicles_lists_every_shipped_file_on_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let o = run_in(dir.path(), &["vehicles"]);
    assert!(o.status.success());
    let out = String::from_utf8(o.stdout).unwrap();
    let mut shipped: Vec<String> = std::fs::read_dir(root().join("vehicles"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .map(|p| p.file_stem().unwrap().to_string_lossy().into_owned())
        .collect();
    shipped.sort();
    let names: Vec<&str> = out
        .lines()
        .map(|l| l.split_whitespace().next().unwrap())
        .collect();
    assert_eq!(names, shipped);
    for l in out.lines() {
        assert!(l.chars().count() <= 120, "too long: {l}");
    }
    let remus = out.lines().find(|l| l.starts_with("remus100")).unwrap();
    assert!(
        remus.contains("6-DOF") && remus.contains("REMUS 100"),
        "{remus}"
    );
    let hugin = out.lines().find(|l| l.starts_with("hugin4500")).unwrap();
    assert!(hugin.contains("steering"), "{hugin}");
}

#[test]
fn an_installed_binary_still_knows_the_shipped_vehicles() {
    // Copy the binary where no workspace is above it: the vehicle files are embedded.
    let dir = tempfile::tempdir().unwrap();
    let bin = dir.path().join("auv");
    std::fs::copy(env!("CARGO_BIN_EXE_auv"), &bin).unwrap();
    let scen = std::fs::read_to_string(scenario("remus100_turn.toml")).unwrap();
    std::fs::write(dir.path().join("turn.toml"), scen).unwrap();
    let o = std::process::Command::new(&bin)
        .current_dir(dir.path())
        .env_remove("AUV_VEHICLES")
        .arg("vehicles")
        .output()
        .unwrap();
    assert!(o.status.success());
    assert!(String::from_utf8_lossy(&o.stdout).contains("remus100"));
    let o = std::process::Command::new(&bin)
        .current_dir(dir.path())
        .env_remove("AUV_VEHICLES")
        .args(["run", "turn.toml", "-o", "t.csv", "-q"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    // Same numbers as the workspace copy of the vehicle file.
    let a = Table::read(&dir.path().join("t.csv"));
    let o = run_in(
        dir.path(),
        &[
            "run",
            scenario("remus100_turn.toml").to_str().unwrap(),
            "-o",
            "w.csv",
            "-q",
        ],
    );
    assert!(o.status.success());
    assert_eq!(
        a.last("x"),
        Table::read(&dir.path().join("w.csv")).last("x")
    );
    // AUV_VEHICLES adds a directory of vehicle files.
    std::fs::create_dir(dir.path().join("fleet")).unwrap();
    let veh = std::fs::read_to_string(root().join("vehicles/remus100.toml")).unwrap();
    std::fs::write(
        dir.path().join("fleet/remus_heavy.toml"),
        veh.replace("name = \"remus100\"", "name = \"remus_heavy\""),
    )
    .unwrap();
    let o = std::process::Command::new(&bin)
        .current_dir(dir.path())
        .env("AUV_VEHICLES", dir.path().join("fleet"))
        .arg("vehicles")
        .output()
        .unwrap();
    assert!(
        String::from_utf8_lossy(&o.stdout)
            .lines()
            .any(|l| l.starts_with("remus_heavy "))
    );
}

#[test]
fn linearize_remus100_json() {
    let dir = tempfile::tempdir().unwrap();
    let o = run_in(
        dir.path(),
        &["linearize", "remus100", "--speed", "2.0", "--json"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    let states: Vec<&str> = v["states"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s.as_str().unwrap())
        .collect();
    assert_eq!(states.len(), 15, "12 rigid-body states and 3 actuators");
    let at = |name: &str| states.iter().position(|s| *s == name).unwrap();
    let a = |r: &str, c: &str| v["A"][at(r)][at(c)].as_f64().unwrap();
    // Kinematics at the trim (level, heading 0, u = 2 m/s): x' = u, y' depends on psi by u,
    // z' on theta by -u; exact up to the trim's residual pitch and roll (1e-9 rad).
    assert!((a("x", "u") - 1.0).abs() < 1e-9);
    assert!((a("y", "psi") - 2.0).abs() < 1e-9);
    assert!((a("z", "theta") + 2.0).abs() < 1e-9);
    assert!((a("psi", "r") - v["trim"]["state"]["phi"].as_f64().unwrap().cos()).abs() < 1e-9);
    // Actuator lags: a' = (c - a) / T, T = 1 s (propeller), 0.1 s (fins): exact.
    assert_eq!(a("n_actual", "n_actual"), -1.0);
    assert_eq!(a("delta_r_actual", "delta_r_actual"), -10.0);
    let b = &v["B"];
    assert_eq!(b[at("n_actual")][0].as_f64().unwrap(), 1.0);
    assert_eq!(b[at("delta_s_actual")][2].as_f64().unwrap(), 10.0);
    // Trim: forward propeller, fins near zero for the symmetric hull.
    let n = v["trim"]["input"]["n"].as_f64().unwrap();
    assert!(n > 0.0 && n < 1525.0 / 60.0);
    assert!(v["trim"]["residual"].as_f64().unwrap() < 1e-8);
    // Modes: the actuator lags appear as -1, -10, -10; position and heading are integrators;
    // everything else decays (REMUS is stable straight and level).
    let modes = v["modes"].as_array().unwrap();
    assert_eq!(modes.len(), 15);
    let re = |m: &Value| m["re"].as_f64().unwrap();
    let count = |x: f64| {
        modes
            .iter()
            .filter(|m| (re(m) - x).abs() < 1e-9 && m["im"].as_f64().unwrap() == 0.0)
            .count()
    };
    assert!(count(-10.0) >= 2 && count(-1.0) >= 1);
    let integrators = modes
        .iter()
        .filter(|m| m["integrator"].as_bool().unwrap())
        .count();
    assert!(integrators >= 3, "x, y and psi are integrators");
    for m in modes {
        assert!(
            m["integrator"].as_bool().unwrap() || m["stable"].as_bool().unwrap(),
            "unstable mode {m}"
        );
        if let Some(z) = m["damping_ratio"].as_f64() {
            let wn = m["natural_frequency_rad_s"].as_f64().unwrap();
            assert!(
                (z * wn + re(m)).abs() < 1e-9 * wn.max(1.0),
                "zeta w_n = -Re(lambda)"
            );
        }
    }
}

#[test]
fn linearize_table_and_bad_vehicle() {
    let dir = tempfile::tempdir().unwrap();
    let o = run_in(dir.path(), &["linearize", "remus100", "--speed", "1.5"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8(o.stdout).unwrap();
    for part in [
        "remus100 trimmed at u = 1.5 m/s",
        "A = df/dx",
        "B = df/du",
        "modes (eigenvalues of A)",
        "integrator",
        "w_n (rad/s)",
        "zeta",
        "tau (s)",
    ] {
        assert!(out.contains(part), "{part} missing:\n{out}");
    }
    let o = run_in(dir.path(), &["linearize", "remus1000", "--speed", "1.5"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("did you mean `remus100`?"),
        "{}",
        stderr(&o)
    );
    let o = run_in(dir.path(), &["linearize", "hugin4500", "--speed", "1.5"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("subsystem models"), "{}", stderr(&o));
}
