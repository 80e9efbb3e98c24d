//! `auv sweep`: reproducible whatever `--jobs`, failed runs recorded, interruption and
//! `--resume`, per-run trajectories.

use crate::common::*;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn sweep(dir: &Path, args: &[&str]) -> std::process::Output {
    let mut a = vec!["sweep"];
    a.extend_from_slice(args);
    run_in(dir, &a)
}

fn summary(dir: &Path) -> String {
    std::fs::read_to_string(dir.join("summary.csv")).unwrap()
}

#[test]
fn identical_results_whatever_the_number_of_jobs_and_lanes() {
    let tmp = tempfile::tempdir().unwrap();
    let s = scenario("remus100_turn_current.toml");
    let s = s.to_str().unwrap();
    let mut texts = Vec::new();
    for jobs in ["1", "2", "3"] {
        let out = format!("j{jobs}");
        let o = sweep(
            tmp.path(),
            &[s, "--runs", "60", "--jobs", jobs, "-o", &out, "-q"],
        );
        assert!(o.status.success(), "{}", stderr(&o));
        texts.push(summary(&tmp.path().join(&out)));
    }
    // One run at a time instead of SIMD lanes (where the processor has them): the same bytes.
    let o = auv()
        .current_dir(tmp.path())
        .env("AUV_SWEEP_LANES", "0")
        .args([
            "sweep", s, "--runs", "60", "--jobs", "1", "-o", "scalar", "-q",
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    texts.push(summary(&tmp.path().join("scalar")));
    assert_eq!(texts[0], texts[1]);
    assert_eq!(texts[0], texts[2]);
    assert_eq!(texts[0], texts[3], "lanes and one run at a time");
    // The header: run, status, drawn parameters by path, metrics by name, reason.
    let t = Table::read(&tmp.path().join("j1/summary.csv"));
    assert_eq!(
        t.names,
        "run status current.speed_mps current.beta_c_deg vehicle.damping.crossflow.cd_2d initial.psi_deg x_final_m y_final_m u_final_mps r_min_degps depth_max_m t_psi_minus_180_s reason"
            .split(' ')
            .collect::<Vec<_>>()
    );
    assert_eq!(t.rows, 60);
    assert_eq!(t.col("run"), (0..60).map(|i| i as f64).collect::<Vec<_>>());
    // Draws stay in their distributions: uniform speed in [0.2, 0.8], direction in [0, 360).
    assert!(
        t.col("current.speed_mps")
            .iter()
            .all(|v| (0.2..=0.8).contains(v))
    );
    assert!(
        t.col("current.beta_c_deg")
            .iter()
            .all(|v| (0.0..360.0).contains(v))
    );
    // Relative normal on cd_2d = 1.1977, 10 %: the mean of 60 draws is within 3 standard
    // errors (3 * 0.12 / sqrt 60 = 0.046).
    let cd = t.col("vehicle.damping.crossflow.cd_2d");
    let mean = cd.iter().sum::<f64>() / cd.len() as f64;
    assert!((mean - 1.1977).abs() < 0.046, "mean cd_2d {mean}");
    // A different seed draws differently.
    let o = sweep(
        tmp.path(),
        &[s, "--runs", "60", "--seed", "7", "-o", "s7", "-q"],
    );
    assert!(o.status.success());
    assert_ne!(summary(&tmp.path().join("s7")), texts[0]);
}

#[test]
fn diverging_and_invalid_runs_are_recorded_and_the_sweep_continues() {
    // RK4 at h = 0.25 s is unstable on a rudder lag T < h / 2.785 = 0.0898 s: the rudder
    // state grows by |R(-h/T)| per step, R the RK4 stability polynomial, and the run fails
    // when a state passes 1e9. In 60 s (240 steps) that needs |R| > 1.1, T < 0.0875 s: runs
    // with T in [0.0875, 0.0898) diverge too slowly to be caught. Negative time constants
    // are rejected when the vehicle is built. Both failures carry their reason.
    let tmp = tempfile::tempdir().unwrap();
    let scen = format!(
        "vehicle = {:?}\nduration_secs = 60.0\n[integrator]\nstep_secs = 0.25\n[output]\nrate_hz = 4.0\n[inputs]\ndelta_r_deg = 5.0\nn_rpm = 1525.0\n\
         [[sweep.disperse]]\npath = \"vehicle.fins.delta_r.time_constant_s\"\ndist = \"uniform\"\nlow = -0.05\nhigh = 0.3\n\
         [[sweep.metric]]\nname = \"r_final\"\nkind = \"final\"\nchannel = \"r\"\n",
        root().join("vehicles/remus100.toml").display().to_string()
    );
    std::fs::write(tmp.path().join("s.toml"), scen).unwrap();
    let o = sweep(tmp.path(), &["s.toml", "--runs", "80", "-o", "out", "-q"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = summary(&tmp.path().join("out"));
    let mut n_fail = 0;
    for line in text.lines().skip(1) {
        let cells: Vec<&str> = line.splitn(5, ',').collect();
        let tc: f64 = cells[2].parse().unwrap();
        match cells[1] {
            "ok" => {
                assert!(tc >= 0.0875, "time constant {tc} should have diverged");
                assert!(cells[3].parse::<f64>().unwrap() < 0.0, "a port turn");
                assert_eq!(cells[4], "", "no reason for a good run");
            }
            "failed" => {
                n_fail += 1;
                assert_eq!(cells[3], "", "no metric for a failed run");
                if tc <= 0.0 {
                    assert!(
                        cells[4].contains("invalid drawn scenario")
                            && cells[4].contains("time_constant_s"),
                        "{line}"
                    );
                } else {
                    assert!(tc < 0.0898, "{line}");
                    assert!(cells[4].contains("diverged"), "{line}");
                }
            }
            s => panic!("status {s}"),
        }
    }
    // About (0.0898 + 0.05) / 0.35 = 40 % of the runs fail.
    assert!((15..=50).contains(&n_fail), "{n_fail} failures");
}

/// Starts a sweep, waits until its summary holds `rows` rows, then sends `signal`.
fn interrupt_after(dir: &Path, s: &str, runs: &str, rows: usize, signal: &str) -> Option<i32> {
    let mut child = auv()
        .current_dir(dir)
        .args(["sweep", s, "--runs", runs, "--jobs", "2", "-o", "out", "-q"])
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    loop {
        let n = std::fs::read_to_string(dir.join("out/summary.csv"))
            .map_or(0, |t| t.lines().count().saturating_sub(1));
        if n >= rows {
            break;
        }
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "the sweep did not start"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    let ok = Command::new("kill")
        .args([signal, &child.id().to_string()])
        .status()
        .unwrap();
    assert!(ok.success());
    child.wait().unwrap().code()
}

#[test]
fn interrupted_sweeps_keep_finished_runs_and_resume_to_the_same_result() {
    let tmp = tempfile::tempdir().unwrap();
    let s = scenario("remus100_turn_current.toml");
    let s = s.to_str().unwrap();
    let runs = "2000";
    let reference = {
        let d = tmp.path().join("ref");
        std::fs::create_dir(&d).unwrap();
        let o = sweep(&d, &[s, "--runs", runs, "-o", "out", "-q"]);
        assert!(o.status.success(), "{}", stderr(&o));
        summary(&d.join("out"))
    };
    for signal in ["-INT", "-TERM", "-KILL"] {
        let d = tmp.path().join(signal.trim_start_matches('-'));
        std::fs::create_dir(&d).unwrap();
        let code = interrupt_after(&d, s, runs, 20, signal);
        let part = summary(&d.join("out"));
        let n = part.lines().count() - 1;
        if signal == "-KILL" {
            assert_eq!(code, None, "killed by the signal");
        } else {
            // A clean stop: the runs in flight finish, every row is whole and in order.
            assert_eq!(code, Some(130), "exit code after {signal}");
            assert!(part.ends_with('\n'));
            assert!(
                reference.starts_with(&part),
                "the rows written are the reference's first {n}"
            );
        }
        assert!((20..2000).contains(&n), "{n} rows after {signal}");
        // No temporary files anywhere.
        assert!(
            files(&d.join("out")).iter().all(|f| !f.starts_with('.')),
            "{:?}",
            files(&d.join("out"))
        );
        let o = sweep(&d, &[s, "--runs", runs, "-o", "out", "--resume", "-q"]);
        assert!(o.status.success(), "resume after {signal}: {}", stderr(&o));
        assert_eq!(
            summary(&d.join("out")),
            reference,
            "resumed sweep after {signal} equals the uninterrupted one"
        );
        // Resuming a finished sweep does nothing.
        let o = sweep(&d, &[s, "--runs", runs, "-o", "out", "--resume"]);
        assert!(o.status.success());
        assert!(stderr(&o).contains("nothing to do"), "{}", stderr(&o));
    }
}

#[test]
fn resume_refuses_a_different_sweep_and_start_refuses_to_overwrite() {
    let tmp = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(scenario("remus100_turn_current.toml")).unwrap();
    std::fs::write(tmp.path().join("s.toml"), &text).unwrap();
    let o = sweep(tmp.path(), &["s.toml", "--runs", "5", "-o", "out", "-q"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = sweep(tmp.path(), &["s.toml", "--runs", "5", "-o", "out", "-q"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("already holds a sweep") && stderr(&o).contains("--resume"));
    let o = sweep(
        tmp.path(),
        &[
            "s.toml", "--runs", "5", "-o", "out", "--resume", "--seed", "3",
        ],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("seed 2024, not 3"), "{}", stderr(&o));
    std::fs::write(
        tmp.path().join("s.toml"),
        text.replace("std = 5.0", "std = 6.0"),
    )
    .unwrap();
    let o = sweep(
        tmp.path(),
        &["s.toml", "--runs", "5", "-o", "out", "--resume"],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("changed since the sweep started"),
        "{}",
        stderr(&o)
    );
    // More runs on resume extend the sweep with the same draws for the first ones.
    std::fs::write(tmp.path().join("s.toml"), &text).unwrap();
    let before = summary(&tmp.path().join("out"));
    let o = sweep(
        tmp.path(),
        &["s.toml", "--runs", "8", "-o", "out", "--resume", "-q"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let after = summary(&tmp.path().join("out"));
    assert!(after.starts_with(&before) && after.lines().count() == 9);
}

#[test]
fn sweep_errors_name_the_field() {
    let tmp = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(scenario("remus100_turn_current.toml")).unwrap();
    let cases = [
        (
            "path = \"current.speed_mps\"",
            "path = \"current.sped_mps\"",
            "`current.sped_mps` is not a numeric setting",
            "sweep.disperse[0].path",
        ),
        (
            "channel = \"r_deg\"",
            "channel = \"rr_deg\"",
            "no output column `rr_deg`",
            "did you mean `r_deg`?",
        ),
        (
            "kind = \"min\"",
            "kind = \"minimum\"",
            "unknown variant `minimum`",
            "sweep.metric[3].kind",
        ),
    ];
    for (from, to, msg, more) in cases {
        std::fs::write(tmp.path().join("s.toml"), text.replacen(from, to, 1)).unwrap();
        let o = sweep(tmp.path(), &["s.toml", "--runs", "3", "-o", "out"]);
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        let e = stderr(&o);
        assert!(
            e.contains(msg) && e.contains(more) && e.contains("s.toml:"),
            "{e}"
        );
        assert!(
            !tmp.path().join("out").exists(),
            "nothing written on bad input"
        );
    }
}

#[test]
fn trajectory_shards_match_the_summary() {
    let tmp = tempfile::tempdir().unwrap();
    let s = scenario("remus100_turn_current.toml");
    let o = sweep(
        tmp.path(),
        &[
            s.to_str().unwrap(),
            "--runs",
            "4",
            "-o",
            "out",
            "--trajectories",
            "csv",
            "-q",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let sum = Table::read(&tmp.path().join("out/summary.csv"));
    for i in 0..4 {
        let t = Table::read(&tmp.path().join(format!("out/runs/run_{i:06}.csv")));
        assert_eq!(t.rows, 3001);
        assert_eq!(t.last("x"), sum.col("x_final_m")[i]);
        let rmin = t
            .col("r")
            .iter()
            .cloned()
            .fold(f64::INFINITY, f64::min)
            .to_degrees();
        assert!((rmin - sum.col("r_min_degps")[i]).abs() < 1e-12);
    }
    let o = sweep(
        tmp.path(),
        &[
            s.to_str().unwrap(),
            "--runs",
            "2",
            "-o",
            "m",
            "--trajectories",
            "mcap",
            "-q",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        files(&tmp.path().join("m/runs")),
        vec!["run_000000.mcap", "run_000001.mcap"]
    );
}
