//! The short fuzz run of the test suite: every target for a few seconds (the long run of
//! 1 M cases per target is `cargo run --release -p auv-fuzz -- --cases 1000000 all`, its
//! figures in docs/robustness.md), and every committed regression case replayed.

use auv_fuzz::Verdict;
use auv_fuzz::driver::replay;
use auv_fuzz::targets::TARGETS;
use std::process::Command;

/// Seconds per target: long enough for a few thousand cases on a loaded 2-core machine.
const SECONDS: &str = "4";

/// The in-process tests share this process's scratch directory: one at a time, each
/// removing it at its end (it is made again on first use).
static SCRATCH: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn remove_scratch() {
    let _ = std::fs::remove_dir_all(auv_fuzz::targets::scratch_dir(std::process::id()));
}

#[test]
fn every_target_survives_a_short_campaign() {
    let crashes = tempfile::tempdir().unwrap();
    let scratch = tempfile::tempdir_in(auv_fuzz::targets::scratch_dir(0).parent().unwrap())
        .unwrap_or_else(|_| tempfile::tempdir().unwrap());
    for t in TARGETS {
        let out = Command::new(env!("CARGO_BIN_EXE_auv-fuzz"))
            .args(["--seconds", SECONDS, "--cases", "1000000", "--seed", "16"])
            .arg("--crash-dir")
            .arg(crashes.path())
            .arg(t.name)
            .env("AUV_FUZZ_SCRATCH", scratch.path())
            .output()
            .unwrap();
        let stdout = String::from_utf8_lossy(&out.stdout);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(
            out.status.success(),
            "{}: findings (inputs in {}):\n{stdout}\n{stderr}",
            t.name,
            crashes.path().display()
        );
        // `target cases accepted rejected findings seconds cases/s`
        let line = stdout
            .lines()
            .find(|l| l.starts_with(&format!("{} ", t.name)))
            .unwrap();
        let f: Vec<u64> = line
            .split_whitespace()
            .skip(1)
            .take(4)
            .map(|x| x.parse().unwrap())
            .collect();
        let (cases, accepted, rejected, findings) = (f[0], f[1], f[2], f[3]);
        // A campaign that ran almost nothing, or never got an input past the parser, or
        // never had one refused, would pass while testing nothing.
        assert!(cases >= 200, "{}: only {cases} cases", t.name);
        assert!(accepted > 0, "{}: no input was accepted: {line}", t.name);
        assert!(rejected > 0, "{}: no input was refused: {line}", t.name);
        assert_eq!(findings, 0, "{line}");
        assert_eq!(cases, accepted + rejected, "{line}");
    }
    // The workers' scratch directories went with them (the campaigns' own: other
    // processes' leftovers in /dev/shm are not this test's business).
    let left: Vec<_> = std::fs::read_dir(scratch.path())
        .map(|rd| rd.flatten().map(|e| e.file_name()).collect())
        .unwrap_or_default();
    assert!(
        left.is_empty(),
        "scratch directories of ended workers: {left:?}"
    );
}

#[test]
fn committed_regression_cases_are_handled() {
    let _one = SCRATCH.lock().unwrap_or_else(|e| e.into_inner());
    let mut n = 0;
    for t in TARGETS {
        for (path, data) in auv_fuzz::read_dir_files(&auv_fuzz::regressions_dir(t.name)) {
            if path.extension().is_some_and(|e| e == "txt" || e == "md") {
                continue;
            }
            let v = replay(t, &data);
            assert!(
                !matches!(v, Verdict::Finding(_)),
                "{}: {}: {v:?}",
                t.name,
                path.display()
            );
            n += 1;
        }
    }
    eprintln!("{n} regression cases replayed");
    remove_scratch();
}

#[test]
fn the_corpus_has_seeds_for_every_target() {
    let _one = SCRATCH.lock().unwrap_or_else(|e| e.into_inner());
    for t in TARGETS {
        let seeds = auv_fuzz::read_dir_files(&auv_fuzz::corpus_dir(t.name));
        assert!(seeds.len() >= 2, "{}: {} seeds", t.name, seeds.len());
        // The committed seeds are good inputs: each is read (accepted) or, for scenario
        // files that refer to files elsewhere, refused with a diagnostic; none is a finding.
        for (p, d) in seeds {
            let v = replay(t, &d);
            assert!(!matches!(v, Verdict::Finding(_)), "{}: {v:?}", p.display());
        }
    }
    remove_scratch();
}
