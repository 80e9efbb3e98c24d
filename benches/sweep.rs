//! Sweep throughput and memory: `auv sweep` on the shipped 60 s REMUS 100 Monte Carlo
//! scenario (`scenarios/remus100_turn_current.toml`: RK4 at 0.02 s, 3000 steps per run,
//! four dispersed settings, six metrics), run as the user runs it, in separate processes.
//!
//! Measures, with the same total number of runs N (default 10,000):
//! - runs/s with `--jobs 1`;
//! - runs/s with `--jobs 2`;
//! - the combined rate of two independent `--jobs 1` processes of N/2 runs each running at
//!   once: the ceiling for two workers on this machine (its 2 vCPUs deliver about 1.25x one);
//!   the target is `--jobs 2` at 90 % of it or more;
//! - peak resident memory (VmHWM, reported by `auv sweep` in `sweep.json`) at N/10 and N
//!   runs: flat memory means within 10 %.
//!
//! Environment: `AUV_BENCH_SWEEP_RUNS` sets N (CI: e.g. 400); `AUV_BENCH_ROUNDS` the number
//! of interleaved rounds whose best figures are kept (default 2); `AUV_BIN` names the binary
//! (default: builds and uses `target/release/auv`). Prints a table; exits non-zero when a
//! target is missed and `AUV_BENCH_STRICT=1`. Other load on the machine lowers every figure
//! and makes the ratios noisy: run it on a quiet machine.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::Instant;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).to_path_buf()
}

fn binary() -> PathBuf {
    if let Some(p) = std::env::var_os("AUV_BIN") {
        return PathBuf::from(p);
    }
    let target =
        std::env::var_os("CARGO_TARGET_DIR").map_or_else(|| root().join("target"), PathBuf::from);
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let status = Command::new(cargo)
        .current_dir(root())
        .args([
            "build",
            "--release",
            "-p",
            "auv-cli",
            "--bin",
            "auv",
            "--quiet",
        ])
        .status()
        .expect("cargo runs");
    assert!(status.success(), "building auv failed");
    target.join("release").join("auv")
}

fn spawn(bin: &Path, runs: u64, jobs: u32, seed: u64, out: &Path) -> Child {
    spawn_lanes(bin, runs, jobs, seed, out, true)
}

/// [`spawn`], in SIMD lanes or (`lanes` false: `AUV_SWEEP_LANES=0`) one run at a time.
fn spawn_lanes(bin: &Path, runs: u64, jobs: u32, seed: u64, out: &Path, lanes: bool) -> Child {
    Command::new(bin)
        .env("AUV_SWEEP_LANES", if lanes { "1" } else { "0" })
        .args(["sweep"])
        .arg(root().join("scenarios/remus100_turn_current.toml"))
        .args([
            "--runs",
            &runs.to_string(),
            "--jobs",
            &jobs.to_string(),
            "--seed",
            &seed.to_string(),
            "-q",
            "-o",
        ])
        .arg(out)
        .stdout(Stdio::null())
        .spawn()
        .expect("auv sweep starts")
}

/// Peak RSS (KiB) and CPU seconds the sweep recorded about itself.
fn recorded(out: &Path) -> (u64, f64) {
    let text = std::fs::read_to_string(out.join("sweep.json")).expect("sweep.json");
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let s = &v["last_invocation"];
    (
        s["peak_rss_kib"].as_u64().unwrap(),
        s["cpu_secs"].as_f64().unwrap(),
    )
}

/// Wall-clock runs/s of one sweep, its peak RSS and its CPU seconds.
fn one(bin: &Path, tmp: &Path, name: &str, runs: u64, jobs: u32) -> (f64, u64, f64) {
    one_lanes(bin, tmp, name, runs, jobs, true)
}

/// [`one`], in lanes or one run at a time.
fn one_lanes(
    bin: &Path,
    tmp: &Path,
    name: &str,
    runs: u64,
    jobs: u32,
    lanes: bool,
) -> (f64, u64, f64) {
    let out = tmp.join(name);
    let t = Instant::now();
    let status = spawn_lanes(bin, runs, jobs, 1, &out, lanes).wait().unwrap();
    let secs = t.elapsed().as_secs_f64();
    assert!(status.success(), "sweep {name} failed");
    let (rss, cpu) = recorded(&out);
    (runs as f64 / secs, rss, cpu)
}

/// Combined runs/s of two independent `--jobs 1` sweeps sharing `runs`, started together,
/// and their CPU seconds.
fn pair(bin: &Path, tmp: &Path, name: &str, runs: u64) -> (f64, f64) {
    let t = Instant::now();
    let (da, db) = (tmp.join(format!("{name}_a")), tmp.join(format!("{name}_b")));
    let mut a = spawn(bin, runs / 2, 1, 2, &da);
    let mut b = spawn(bin, runs - runs / 2, 1, 3, &db);
    assert!(a.wait().unwrap().success() && b.wait().unwrap().success());
    let rate = runs as f64 / t.elapsed().as_secs_f64();
    (rate, recorded(&da).1 + recorded(&db).1)
}

fn env_or<T: std::str::FromStr>(key: &str, default: T) -> T {
    std::env::var(key)
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(default)
}

fn main() {
    let runs: u64 = env_or("AUV_BENCH_SWEEP_RUNS", 10_000);
    // Rounds interleave the three throughput measurements and keep the best of each, so that
    // load from other processes hits them alike.
    let rounds: u32 = env_or("AUV_BENCH_ROUNDS", 2u32).max(1);
    let strict = std::env::var("AUV_BENCH_STRICT").is_ok_and(|s| s == "1");
    let bin = binary();
    let tmp = tempfile::tempdir().unwrap();
    let tmp = tmp.path();
    println!(
        "auv sweep benchmark: {runs} runs of the 60 s REMUS 100 scenario, best of {rounds} interleaved rounds ({})",
        bin.display()
    );
    let per_run = |cpu: f64| 1e3 * cpu / runs as f64;
    let (mut r1, mut r2, mut rp) = (0.0_f64, 0.0_f64, 0.0_f64);
    let (mut c1, mut c2, mut cp) = (f64::INFINITY, f64::INFINITY, f64::INFINITY);
    let (mut rss1, mut rss2) = (0, 0);
    let (mut rs, mut cs) = (0.0_f64, f64::INFINITY);
    for k in 0..rounds {
        // The scalar sweep of the same runs (one run at a time), the lanes' baseline.
        let (s, _, csc) = one_lanes(&bin, tmp, &format!("scalar_{k}"), runs, 1, false);
        let same = std::fs::read(tmp.join(format!("scalar_{k}/summary.csv"))).unwrap();
        let (a, m1, ca) = one(&bin, tmp, &format!("jobs1_{k}"), runs, 1);
        let lanes = std::fs::read(tmp.join(format!("jobs1_{k}/summary.csv"))).unwrap();
        assert!(
            same == lanes,
            "the summary in lanes is the scalar one, byte for byte"
        );
        rs = rs.max(s);
        cs = cs.min(csc);
        let (b, m2, cb) = one(&bin, tmp, &format!("jobs2_{k}"), runs, 2);
        let (c, cc) = pair(&bin, tmp, &format!("pair_{k}"), runs);
        println!(
            "  round {}: --jobs 1 {a:.1}, --jobs 2 {b:.1}, pair {c:.1} runs/s; CPU ms per run {:.3}, {:.3}, {:.3}",
            k + 1,
            per_run(ca),
            per_run(cb),
            per_run(cc)
        );
        r1 = r1.max(a);
        r2 = r2.max(b);
        rp = rp.max(c);
        c1 = c1.min(ca);
        c2 = c2.min(cb);
        cp = cp.min(cc);
        rss1 = rss1.max(m1);
        rss2 = rss2.max(m2);
    }
    // Memory at a tenth of the runs, same jobs.
    let small = (runs / 10).max(1);
    let (_, rss_small, _) = one(&bin, tmp, "small", small, 2);

    let eff = r2 / rp;
    let mem = rss2 as f64 / rss_small as f64;
    println!("{:<44} {:>10}", "", "runs/s");
    println!(
        "{:<44} {:>10.1}",
        "--jobs 1, one run at a time (scalar)", rs
    );
    println!(
        "{:<44} {:>10.1}",
        "--jobs 1 (SIMD lanes when available)", r1
    );
    println!(
        "{:<44} {:>9.2}x  (CPU per run {:.2}x; target >= 3x)",
        "lanes / scalar, --jobs 1",
        r1 / rs,
        cs / c1
    );
    println!("{:<44} {:>10.1}", "--jobs 2", r2);
    println!(
        "{:<44} {:>10.1}",
        "two --jobs 1 processes at once (ceiling)", rp
    );
    println!(
        "{:<44} {:>9.1}%  (target >= 90 %)",
        "--jobs 2 / ceiling",
        100.0 * eff
    );
    println!("{:<44} {:>9.2}x", "--jobs 2 / --jobs 1", r2 / r1);
    // CPU time per run depends less on other load than wall time: --jobs 2 costing no more
    // CPU per run than the pair means its threads add no overhead of their own.
    println!(
        "CPU ms per run: --jobs 1 {:.3}, --jobs 2 {:.3}, pair {:.3} (pair / --jobs 2 = {:.1} %)",
        per_run(c1),
        per_run(c2),
        per_run(cp),
        100.0 * cp / c2
    );
    println!(
        "peak RSS: {rss_small} KiB at {small} runs, {rss2} KiB at {runs} runs (ratio {mem:.3}, target within 10 %); --jobs 1: {rss1} KiB"
    );
    let ok = eff >= 0.9 && (mem - 1.0).abs() <= 0.1;
    println!(
        "{}",
        if ok {
            "jobs and memory targets met"
        } else {
            "JOBS OR MEMORY TARGETS MISSED"
        }
    );
    if r1 / rs < 3.0 {
        println!(
            "LANES TARGET MISSED: {:.2}x the scalar sweep (issue 18 asks 3x)",
            r1 / rs
        );
    }
    if strict && !ok {
        std::process::exit(1);
    }
}
