//! `auv-fuzz`: fuzz the readers of `auv` on stable Rust.
//!
//! ```text
//! auv-fuzz [--cases N] [--seconds S] [--seed S] [--timeout-secs T] [--crash-dir DIR] TARGET... | all
//! auv-fuzz --replay TARGET FILE...     run saved cases in this process, print their verdicts
//! auv-fuzz --list                      the targets
//! ```
//!
//! Prints one line per target (`target cases accepted rejected findings seconds`) and exits
//! 1 when anything was found (the inputs are in the crash directory).

use auv_fuzz::driver::{Options, campaign, replay, worker};
use auv_fuzz::targets::{TARGETS, find};
use auv_fuzz::{Target, Verdict};
use std::path::PathBuf;
use std::process::ExitCode;

fn usage() -> ExitCode {
    eprintln!(
        "usage: auv-fuzz [--cases N] [--seconds S] [--seed S] [--timeout-secs T] [--crash-dir DIR] TARGET...|all\n       auv-fuzz --replay TARGET FILE...\n       auv-fuzz --list"
    );
    ExitCode::from(2)
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.first().map(String::as_str) == Some("--worker") {
        let Some(t) = args.get(1).and_then(|n| find(n)) else {
            return usage();
        };
        let limit = args
            .get(3)
            .and_then(|s| s.parse().ok())
            .unwrap_or(4u64 << 30);
        return match worker(t, limit) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("worker: {e}");
                ExitCode::FAILURE
            }
        };
    }
    if args.first().map(String::as_str) == Some("--list") {
        for t in TARGETS {
            println!("{:10} {}", t.name, t.about);
        }
        return ExitCode::SUCCESS;
    }
    if args.first().map(String::as_str) == Some("--replay") {
        let Some(t) = args.get(1).and_then(|n| find(n)) else {
            return usage();
        };
        let mut bad = false;
        for f in &args[2..] {
            let data = match std::fs::read(f) {
                Ok(d) => d,
                Err(e) => {
                    eprintln!("{f}: {e}");
                    return ExitCode::from(2);
                }
            };
            let v = replay(t, &data);
            bad |= matches!(v, Verdict::Finding(_));
            println!("{f}: {v:?}");
        }
        let _ = std::fs::remove_dir_all(auv_fuzz::targets::scratch_dir(std::process::id()));
        return if bad {
            ExitCode::FAILURE
        } else {
            ExitCode::SUCCESS
        };
    }
    let mut opts = Options::default();
    let mut targets: Vec<&Target> = Vec::new();
    let mut it = args.iter();
    while let Some(a) = it.next() {
        let mut value = |name: &str| -> Option<String> {
            let v = it.next().cloned();
            if v.is_none() {
                eprintln!("{name} needs a value");
            }
            v
        };
        match a.as_str() {
            "--cases" => match value(a).and_then(|v| v.parse().ok()) {
                Some(n) => opts.cases = n,
                None => return usage(),
            },
            "--seconds" => match value(a).and_then(|v| v.parse().ok()) {
                Some(s) => opts.seconds = s,
                None => return usage(),
            },
            "--seed" => match value(a).and_then(|v| v.parse().ok()) {
                Some(s) => opts.seed = s,
                None => return usage(),
            },
            "--timeout-secs" => match value(a).and_then(|v| v.parse().ok()) {
                Some(s) => opts.timeout_secs = s,
                None => return usage(),
            },
            "--crash-dir" => match value(a) {
                Some(d) => opts.crash_dir = PathBuf::from(d),
                None => return usage(),
            },
            "all" => targets.extend(TARGETS.iter()),
            name => match find(name) {
                Some(t) => targets.push(t),
                None => {
                    eprintln!("unknown target `{name}` (auv-fuzz --list)");
                    return usage();
                }
            },
        }
    }
    if targets.is_empty() {
        return usage();
    }
    let exe = match std::env::current_exe() {
        Ok(e) => e,
        Err(e) => {
            eprintln!("cannot find this program: {e}");
            return ExitCode::FAILURE;
        }
    };
    println!("target cases accepted rejected findings seconds cases/s");
    let mut found = false;
    for t in targets {
        let r = campaign(&exe, t, &opts, |r| {
            eprintln!(
                "  {}: {} cases ({} accepted, {} rejected), {} findings, {:.0} s",
                t.name,
                r.cases,
                r.accepted,
                r.rejected,
                r.findings.len(),
                r.elapsed_secs
            );
        });
        let r = match r {
            Ok(r) => r,
            Err(e) => {
                eprintln!("{}: cannot run the worker: {e}", t.name);
                return ExitCode::FAILURE;
            }
        };
        println!(
            "{} {} {} {} {} {:.1} {:.0}",
            t.name,
            r.cases,
            r.accepted,
            r.rejected,
            r.findings.len(),
            r.elapsed_secs,
            r.cases as f64 / r.elapsed_secs.max(1e-9)
        );
        for (kind, msg, path) in &r.findings {
            found = true;
            eprintln!(
                "  {kind}: {} ({})",
                msg.lines().next().unwrap_or(""),
                path.display()
            );
        }
    }
    if found {
        ExitCode::FAILURE
    } else {
        ExitCode::SUCCESS
    }
}
