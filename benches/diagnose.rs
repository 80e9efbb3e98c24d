//! `auv diagnose` on a 600 s steering record at 2 Hz (1,200 jittered samples, the last 30%
//! held out) with every candidate effect, on all cores (4.5 s in CI, BENCHMARKS.md). The record
//! hides a rudder saturation, so the loop runs two rounds (the second finds nothing).
//!
//! `cargo bench --bench diagnose` runs criterion and prints the time of each candidate per
//! round. Under `cargo test` (no `--bench` argument) it runs the short CI variant: one
//! diagnosis, checked for the finding and timed.

#[path = "../tests/diagnose_gen/mod.rs"]
mod diagnose_gen;

use auv_ident::data::Experiment;
use auv_ident::diagnose::{DiagnoseOptions, Diagnosis, Outcome, diagnose};
use criterion::Criterion;
use diagnose_gen::{Hidden, Noise, Truth, record};
use std::hint::black_box;
use std::time::{Duration, Instant};

fn data() -> Experiment {
    let truth = Truth::reference(Hidden {
        saturation: Some(0.15),
        ..Default::default()
    });
    record(&truth, 2024, 600.0, 0.5, 0.25, Noise::default())
}

fn run(exp: &Experiment) -> Diagnosis {
    diagnose(
        std::slice::from_ref(exp),
        None,
        &DiagnoseOptions::for_model("steering"),
    )
    .unwrap()
}

fn report_times(d: &Diagnosis) {
    println!("diagnosis: {:.3} s in {} rounds", d.seconds, d.rounds.len());
    for (k, r) in d.rounds.iter().enumerate() {
        println!("  round {} ({:.3} s)", k + 1, r.seconds);
        for c in &r.candidates {
            let what = match &c.outcome {
                Outcome::NotApplicable(_) => "not applicable",
                Outcome::Failed(_) => "fit failed",
                Outcome::Fitted(f) if r.accepted.as_ref() == Some(&c.label()) && f.significant => {
                    "accepted"
                }
                Outcome::Screened(_) => "screened out",
                Outcome::Fitted(_) => "fitted",
            };
            println!("    {:<22} {:>7.3} s  {what}", c.effect, c.seconds);
        }
    }
}

fn ci_variant() {
    let exp = data();
    let t0 = Instant::now();
    let d = run(&exp);
    let secs = t0.elapsed().as_secs_f64();
    report_times(&d);
    assert_eq!(
        d.report.effects(),
        vec!["actuator_saturation"],
        "{}",
        d.text()
    );
    // Generous for CI machines under load; the benchmark itself reports the real number.
    assert!(secs < 20.0, "diagnosis took {secs} s");
}

fn main() {
    if !std::env::args().any(|a| a == "--bench") {
        ci_variant();
        return;
    }
    let exp = data();
    report_times(&run(&exp));
    let mut c = Criterion::default()
        .configure_from_args()
        .measurement_time(Duration::from_secs(20))
        .sample_size(10);
    c.bench_function("diagnose_steering_600s_2hz_all_candidates", |b| {
        b.iter(|| black_box(run(&exp)))
    });
    c.final_summary();
}
