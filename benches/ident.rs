//! Output-error identification of the steering model (seed 001): 1,200 jittered samples of
//! `v, r` with noise, HUGIN start, Gauss-Newton / Levenberg-Marquardt with exact
//! sensitivities (the model is affine, so it is simulated exactly: `auv_ident::affine`),
//! against `scipy.optimize.least_squares` on the same data and start
//! (`benches/scipy_steering.py`, run in the same process's environment).
//!
//! `cargo bench --bench ident` runs criterion and the scipy comparison (skipped with a note
//! when python3 with numpy/scipy is missing). Under `cargo test` (no `--bench` argument) it
//! runs the short CI variant: one fit on 300 samples, checked.

use auv_ident::data::Experiment;
use auv_ident::hugin::{HuginParams, hugin_start};
use auv_ident::models::NamedModel;
use auv_ident::oe::{self, OeParams, OeReport, Weights};
use auv_ident::test_models::{reference_steering, steering_experiment};
use criterion::Criterion;
use std::fmt::Write as _;
use std::hint::black_box;
use std::time::{Duration, Instant};

/// `v, r` only (the HUGIN problem); noise 0.01 m/s and 0.005 rad/s.
fn data(n: usize) -> Experiment {
    steering_experiment(&reference_steering(), n, 0.1, [0.01, 0.005, -1.0], 2024).unwrap()
}

/// The problem scipy solves too: plain sum of squares, initial state = first sample.
fn params() -> OeParams {
    OeParams {
        weights: Weights::Uniform,
        estimate_initial_state: false,
        cost_tolerance: 1e-12,
        ..OeParams::default()
    }
}

fn start(exp: &Experiment) -> Vec<f64> {
    hugin_start(
        std::slice::from_ref(exp),
        &["v", "r"],
        "delta_r",
        &HuginParams::default(),
    )
    .unwrap()
    .steering_params()
    .unwrap()
    .to_vec()
}

fn fit(model: &NamedModel, exp: &Experiment, start: &[f64]) -> OeReport {
    oe::fit(model, std::slice::from_ref(exp), start, params()).unwrap()
}

fn csv(exp: &Experiment) -> String {
    let mut s = String::from("t,v,r,delta_r\n");
    let (v, r, d) = (
        exp.channel("v").unwrap(),
        exp.channel("r").unwrap(),
        exp.channel("delta_r").unwrap(),
    );
    for k in 0..exp.len() {
        let _ = writeln!(
            s,
            "{:.17e},{:.17e},{:.17e},{:.17e}",
            exp.t()[k],
            v[k],
            r[k],
            d[k]
        );
    }
    s
}

fn ci_variant() {
    let exp = data(300);
    let model = NamedModel::by_name("steering", std::slice::from_ref(&exp), Some(1.5)).unwrap();
    let s = start(&exp);
    let t0 = Instant::now();
    let rep = fit(&model, &exp, &s);
    let el = t0.elapsed();
    assert!(rep.cost <= rep.iterations[0].cost);
    println!(
        "ident (CI variant): 300 samples, {} iterations, cost {:.6e}, {:.2} ms",
        rep.iterations.len() - 1,
        rep.cost,
        el.as_secs_f64() * 1e3
    );
}

fn scipy_comparison(exp: &Experiment, start: &[f64], rust: &OeReport, rust_secs: f64) {
    let path = std::env::temp_dir().join(format!("auv_ident_bench_{}.csv", std::process::id()));
    std::fs::write(&path, csv(exp)).unwrap();
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/benches/scipy_steering.py");
    let mut cmd = std::process::Command::new("python3");
    cmd.arg(script).arg(&path);
    for v in start {
        cmd.arg(format!("{v:.17e}"));
    }
    let out = cmd.output();
    let _ = std::fs::remove_file(&path);
    let out = match out {
        Ok(o) if o.status.success() => o,
        Ok(o) => {
            println!(
                "scipy comparison skipped: {}",
                String::from_utf8_lossy(&o.stderr)
                    .lines()
                    .last()
                    .unwrap_or("")
            );
            return;
        }
        Err(e) => {
            println!("scipy comparison skipped: python3 not runnable ({e})");
            return;
        }
    };
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let ex = &j["exact"];
    let (sp_secs, sp_cost) = (ex["time_s"].as_f64().unwrap(), ex["cost"].as_f64().unwrap());
    let ivp = &j["solve_ivp"];
    let ivp_secs = ivp["extrapolated_s"].as_f64().unwrap();
    println!(
        "steering output error, {} samples, from the HUGIN start:",
        exp.len()
    );
    println!(
        "  auv (exact affine simulation):      {:>10.3} ms  cost {:.9e}  {} iterations",
        rust_secs * 1e3,
        rust.cost,
        rust.iterations.len() - 1
    );
    println!(
        "  scipy least_squares, exact ZOH:     {:>10.3} ms  cost {:.9e}  {} evaluations",
        sp_secs * 1e3,
        sp_cost,
        ex["nfev"]
    );
    println!(
        "  scipy least_squares, solve_ivp:     {:>10.3} s   ({} evaluations timed, {:.3} s each, extrapolated to {})",
        ivp_secs,
        ivp["nfev"],
        ivp["time_per_eval_s"].as_f64().unwrap(),
        ex["nfev"]
    );
    println!(
        "  same cost: relative difference {:.2e}; speed-up {:.1}x over exact ZOH, {:.0}x over solve_ivp",
        (rust.cost - sp_cost).abs() / sp_cost,
        sp_secs / rust_secs,
        ivp_secs / rust_secs
    );
}

/// Instruction-count mode: `AUV_BENCH_FITS=N` runs N output-error fits of the 1,200-sample
/// problem and exits. Under `valgrind --tool=cachegrind`, the difference of the instruction
/// totals of two fit counts over their difference is the instructions per fit, independent
/// of the machine's load.
fn count_mode(fits: usize) {
    let exp = data(1200);
    let model = NamedModel::by_name("steering", std::slice::from_ref(&exp), Some(1.5)).unwrap();
    let s = start(&exp);
    let mut times = Vec::with_capacity(fits);
    for _ in 0..fits {
        let t0 = Instant::now();
        black_box(fit(&model, &exp, &s));
        times.push(t0.elapsed().as_secs_f64());
    }
    times.sort_by(f64::total_cmp);
    if let (Some(min), Some(med)) = (times.first(), times.get(fits / 2)) {
        eprintln!(
            "{fits} fits: min {:.3} ms, median {:.3} ms",
            min * 1e3,
            med * 1e3
        );
    }
}

fn main() {
    if let Some(n) = std::env::var("AUV_BENCH_FITS")
        .ok()
        .and_then(|s| s.parse().ok())
    {
        count_mode(n);
        return;
    }
    if !std::env::args().any(|a| a == "--bench") {
        ci_variant();
        return;
    }
    let exp = data(1200);
    let model = NamedModel::by_name("steering", std::slice::from_ref(&exp), Some(1.5)).unwrap();
    let s = start(&exp);
    let mut c = Criterion::default()
        .configure_from_args()
        .measurement_time(Duration::from_secs(5))
        .sample_size(20);
    c.bench_function("hugin_start_1200", |b| b.iter(|| black_box(start(&exp))));
    c.bench_function("oe_steering_1200_from_hugin", |b| {
        b.iter(|| black_box(fit(&model, &exp, &s)))
    });
    c.bench_function("hugin_then_oe_1200", |b| {
        b.iter(|| {
            let s = start(&exp);
            black_box(fit(&model, &exp, &s))
        })
    });
    c.final_summary();
    // Timed runs for the comparison (median of 101: a fit takes under a millisecond, and a
    // shared machine's interruptions are then a large share of a few runs).
    let mut times = Vec::new();
    let mut rep = None;
    for _ in 0..101 {
        let t0 = Instant::now();
        rep = Some(fit(&model, &exp, &s));
        times.push(t0.elapsed().as_secs_f64());
    }
    times.sort_by(f64::total_cmp);
    scipy_comparison(&exp, &s, rep.as_ref().unwrap(), times[50]);
}
