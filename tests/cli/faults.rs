//! Faults while writing and hard kills: a full disk (a small tmpfs the test mounts in a mount
//! namespace of its own, `unshare -m`), a read-only output directory, an output path that is
//! a directory, and a sweep killed with SIGKILL at random moments then resumed. Each fault
//! gives an error with the README's exit code, leaves no partial file, and keeps the rows a
//! sweep had written.

use crate::common::*;
use std::path::Path;
use std::process::{Command, Output};
use std::time::Duration;

/// A scenario of `secs` seconds of REMUS 100 with a dispersion and a metric.
fn short_sweep_scenario(dir: &Path, secs: f64, rate_hz: f64) -> std::path::PathBuf {
    let p = dir.join("short.toml");
    std::fs::write(
        &p,
        format!(
            "vehicle = \"remus100\"\nduration_secs = {secs}\n[integrator]\nmethod = \"rk4\"\nstep_secs = 0.02\n\
             [output]\nrate_hz = {rate_hz}\n[inputs]\nn_rpm = 1500\ndelta_r_deg = 5\n\
             [sweep]\nseed = 3\n[[sweep.disperse]]\npath = \"initial.psi_deg\"\ndist = \"uniform\"\nlow = 0\nhigh = 90\n\
             [[sweep.metric]]\nname = \"x_final\"\nkind = \"final\"\nchannel = \"x\"\n"
        ),
    )
    .unwrap();
    p
}

/// Runs the shell script `script` in a mount namespace of its own (so the tmpfs it mounts
/// is gone when it ends), with `$AUV` the binary; `None` (and a loud message) where this
/// machine cannot make one.
fn in_namespace(script: &str) -> Option<Output> {
    let probe = Command::new("unshare")
        .args([
            "-m",
            "sh",
            "-c",
            "mount -t tmpfs -o size=64k tmpfs /mnt && umount /mnt",
        ])
        .output();
    if !probe.is_ok_and(|o| o.status.success()) {
        eprintln!(
            "\n\n*** SKIPPED: cannot mount a tmpfs in a mount namespace here (unshare -m, needs root); \
             the full-disk and read-only tests did not run ***\n\n"
        );
        return None;
    }
    Some(
        Command::new("unshare")
            .args(["-m", "sh", "-c", script])
            .env("AUV", env!("CARGO_BIN_EXE_auv"))
            .env_remove("AUV_VEHICLES")
            .output()
            .unwrap(),
    )
}

/// The lines after `marker` in `text`.
fn after<'a>(text: &'a str, marker: &str) -> Vec<&'a str> {
    text.split(marker)
        .nth(1)
        .unwrap_or("")
        .lines()
        .filter(|l| !l.is_empty())
        .collect()
}

#[test]
fn a_full_disk_fails_auv_run_with_exit_1_and_leaves_no_file() {
    let work = tempfile::tempdir().unwrap();
    let sc = scenario("remus100_turn.toml");
    // The trajectory is ~1 MB; the tmpfs holds 64 KiB.
    let script = format!(
        "D={d}/disk; mkdir -p $D; mount -t tmpfs -o size=64k tmpfs $D || exit 99\n\
         $AUV run {sc} -o $D/out.csv -q; echo \"rc=$?\"\n\
         echo '--files'; ls -A $D\n",
        d = work.path().display(),
        sc = sc.display()
    );
    let Some(o) = in_namespace(&script) else {
        return;
    };
    let out = String::from_utf8_lossy(&o.stdout);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(out.contains("rc=1\n"), "{out}\n{err}");
    assert!(err.contains("No space left on device"), "{err}");
    assert_eq!(after(&out, "--files"), Vec::<&str>::new(), "{out}");
}

#[test]
fn a_full_disk_stops_a_sweep_with_its_rows_whole_and_no_partial_trajectory() {
    let work = tempfile::tempdir().unwrap();
    // Trajectories of 6 rows (~1.7 kB) each take a 4 KiB page of the tmpfs: the estimate
    // (bytes) lets the sweep start, the pages fill the 256 KiB disk about half-way.
    let sc = short_sweep_scenario(work.path(), 0.5, 10.0);
    let script = format!(
        "D={d}/disk; mkdir -p $D; mount -t tmpfs -o size=256k tmpfs $D || exit 99\n\
         $AUV sweep {sc} --runs 120 --jobs 2 --trajectories csv -o $D/sw -q; echo \"rc=$?\"\n\
         echo '--runs'; ls -A $D/sw/runs\n\
         echo '--summary'; cat $D/sw/summary.csv\n",
        d = work.path().display(),
        sc = sc.display()
    );
    let Some(o) = in_namespace(&script) else {
        return;
    };
    let out = String::from_utf8_lossy(&o.stdout);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(out.contains("rc=1\n"), "{out}\n{err}");
    assert!(err.contains("No space left on device"), "{err}");
    let files = after(&out, "--runs");
    let files: Vec<&str> = files
        .into_iter()
        .take_while(|l| *l != "--summary")
        .collect();
    assert!(
        files
            .iter()
            .all(|f| f.starts_with("run_") && f.ends_with(".csv")),
        "a partial file was left: {files:?}"
    );
    let summary = after(&out, "--summary");
    assert_eq!(summary[0], "run,status,initial.psi_deg,x_final,reason");
    let rows = &summary[1..];
    // Some runs finished before the disk filled, not all; each row whole, in increasing
    // run order (a run whose trajectory hit the full disk leaves a gap that --resume
    // fills), and each with its trajectory on disk.
    assert!(!rows.is_empty() && rows.len() < 120, "{} rows", rows.len());
    let mut prev = None;
    for r in rows {
        let cells: Vec<&str> = r.split(',').collect();
        assert_eq!(cells.len(), 5, "torn row {r:?}");
        let i: u64 = cells[0].parse().unwrap();
        assert!(prev.is_none_or(|p| i > p), "rows out of order: {rows:?}");
        prev = Some(i);
        assert_eq!(cells[1], "ok");
        assert!(cells[3].parse::<f64>().unwrap().is_finite());
        assert!(
            files.contains(&format!("run_{i:06}.csv").as_str()),
            "no trajectory of run {i}"
        );
    }
}

#[test]
fn a_read_only_output_directory_fails_with_exit_1_and_writes_nothing() {
    let work = tempfile::tempdir().unwrap();
    let sc = short_sweep_scenario(work.path(), 1.0, 10.0);
    let script = format!(
        "D={d}/ro; mkdir -p $D; mount -t tmpfs -o ro,size=64k tmpfs $D || exit 99\n\
         $AUV run {sc} -o $D/out.csv -q; echo \"run=$?\"\n\
         $AUV sweep {sc} --runs 5 -o $D/sw -q; echo \"sweep=$?\"\n\
         echo '--files'; ls -A $D\n",
        d = work.path().display(),
        sc = sc.display()
    );
    let Some(o) = in_namespace(&script) else {
        return;
    };
    let out = String::from_utf8_lossy(&o.stdout);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        out.contains("run=1\n") && out.contains("sweep=1\n"),
        "{out}\n{err}"
    );
    assert!(err.contains("Read-only file system"), "{err}");
    assert_eq!(after(&out, "--files"), Vec::<&str>::new(), "{out}");
}

#[test]
fn an_output_path_that_is_a_directory_is_an_input_error() {
    let work = tempfile::tempdir().unwrap();
    let sc = short_sweep_scenario(work.path(), 1.0, 10.0);
    std::fs::create_dir(work.path().join("taken.csv")).unwrap();
    let o = run_in(
        work.path(),
        &["run", sc.to_str().unwrap(), "-o", "taken.csv"],
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("is a directory"), "{}", stderr(&o));
    std::fs::write(work.path().join("file"), "x").unwrap();
    let o = run_in(
        work.path(),
        &["sweep", sc.to_str().unwrap(), "--runs", "3", "-o", "file"],
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("not a directory"), "{}", stderr(&o));
    // Nothing was written besides what the test made.
    let mut names = files(work.path());
    names.sort();
    assert_eq!(names, ["file", "short.toml", "taken.csv"]);
    assert!(files(&work.path().join("taken.csv")).is_empty());
}

#[test]
fn a_sweep_killed_at_random_moments_and_resumed_equals_an_uninterrupted_one() {
    let work = tempfile::tempdir().unwrap();
    let sc = short_sweep_scenario(work.path(), 2.0, 10.0);
    let sc = sc.to_str().unwrap();
    let runs = "3000";
    let o = run_in(
        work.path(),
        &[
            "sweep", sc, "--runs", runs, "--jobs", "2", "-o", "whole", "-q",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let whole = std::fs::read(work.path().join("whole/summary.csv")).unwrap();
    // SplitMix64 on a fixed seed: the kill moments are reproducible (wall clock is not).
    let mut state = 0x5EED_u64;
    let mut next = || {
        state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    };
    let summary = work.path().join("killed/summary.csv");
    let mut kills = 0;
    let mut finished_early = 0;
    while kills < 20 {
        let mut cmd = auv();
        cmd.current_dir(work.path()).args([
            "sweep", sc, "--runs", runs, "--jobs", "2", "-o", "killed", "-q",
        ]);
        if summary.exists() {
            cmd.arg("--resume");
        }
        let mut child = cmd.stderr(std::process::Stdio::null()).spawn().unwrap();
        std::thread::sleep(Duration::from_millis(20 + next() % 180));
        match child.try_wait().unwrap() {
            Some(_) => finished_early += 1,
            None => {
                child.kill().unwrap(); // SIGKILL
                child.wait().unwrap();
                kills += 1;
            }
        }
        if finished_early > 0 {
            // Completed before a kill: start the next round from scratch.
            std::fs::remove_dir_all(work.path().join("killed")).unwrap();
            finished_early = 0;
        }
    }
    let mut cmd = auv();
    cmd.current_dir(work.path()).args([
        "sweep", sc, "--runs", runs, "--jobs", "2", "-o", "killed", "-q",
    ]);
    if summary.exists() {
        cmd.arg("--resume");
    }
    let o = cmd.output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let resumed = std::fs::read(&summary).unwrap();
    assert_eq!(kills, 20);
    assert!(
        resumed == whole,
        "the resumed summary differs from the uninterrupted one"
    );
    // No temporary files are left behind.
    assert!(
        files(&work.path().join("killed"))
            .iter()
            .all(|f| !f.contains(".partial"))
    );
}

/// Writes a scenario text into `dir`.
fn write_scenario(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.to_str().unwrap().to_string()
}

#[test]
fn requests_too_large_to_meet_are_refused_before_any_work_with_the_key_and_size() {
    let work = tempfile::tempdir().unwrap();
    let d = work.path();
    // The two aborts: 1e12 s (1e14 RK4 steps), and 1e9 Hz for 100 s (1e11 rows).
    let long = write_scenario(
        d,
        "long.toml",
        "vehicle = \"remus100\"\nduration_secs = 1e12\n",
    );
    let fast = write_scenario(
        d,
        "fast.toml",
        "vehicle = \"remus100\"\nduration_secs = 100\n[output]\nrate_hz = 1e9\n",
    );
    for (sc, field, size) in [
        (&long, "integrator.step_secs", "1.000e14"),
        (&fast, "output.rate_hz", "100000000001 output samples"),
    ] {
        for cmd in [
            vec!["run", sc.as_str(), "-o", "x.csv"],
            vec!["sweep", sc.as_str(), "--runs", "3", "-o", "sw"],
        ] {
            let o = run_in(d, &cmd);
            let e = stderr(&o);
            assert_eq!(o.status.code(), Some(2), "{cmd:?}: {e}");
            assert!(
                e.contains(&format!("field: {field}")) && e.contains(size),
                "{e}"
            );
        }
    }
    // --max-samples raises the limit: 1e7 + 1 rows at the default is refused, not at 2e7.
    let ten_m = write_scenario(
        d,
        "tenm.toml",
        "vehicle = \"remus100\"\nduration_secs = 1e6\n[integrator]\nmethod = \"rk45\"\n[output]\nrate_hz = 10\n",
    );
    let o = run_in(d, &["run", &ten_m, "-o", "y.csv"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("more than the limit of 10000000"),
        "{}",
        stderr(&o)
    );
    // A sweep whose trajectories cannot fit on this disk: 1e6 runs of 10,001 rows.
    let traj = write_scenario(
        d,
        "traj.toml",
        "vehicle = \"remus100\"\nduration_secs = 1000\n[output]\nrate_hz = 10\n",
    );
    let o = run_in(
        d,
        &[
            "sweep",
            &traj,
            "--runs",
            "100000000",
            "--trajectories",
            "csv",
            "-o",
            "big",
        ],
    );
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(
        e.contains("would not fit on disk") && e.contains("field: --trajectories"),
        "{e}"
    );
    // Nothing was written by any of these.
    let mut names = files(d);
    names.sort();
    assert_eq!(names, ["fast.toml", "long.toml", "tenm.toml", "traj.toml"]);
}

#[test]
fn a_10_gb_data_file_is_refused_clearly_before_it_is_read() {
    let work = tempfile::tempdir().unwrap();
    let big = work.path().join("big.csv");
    // A sparse file: 10 GB long, no blocks on disk.
    let f = std::fs::File::create(&big).unwrap();
    f.set_len(10_000_000_000).unwrap();
    let t0 = std::time::Instant::now();
    let o = run_in(work.path(), &["ident", "big.csv", "--model", "steering"]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(
        e.contains("the file is 10.0 GB, more than auv reads into memory"),
        "{e}"
    );
    assert!(e.contains("help: split the data"), "{e}");
    // Refused from its size, not after reading it.
    assert!(t0.elapsed() < Duration::from_secs(20));
}
