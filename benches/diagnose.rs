//! `auv diagnose` with every candidate effect, on all cores (BENCHMARKS.md), on two records:
//! - steering: a 600 s record at 2 Hz (1,200 jittered samples, the last 30% held out) that
//!   hides a rudder saturation, so the loop runs two rounds (the second finds nothing);
//! - REMUS 100 (issue 14's case): 240 s of training and 120 s of validation at 2 Hz with 30%
//!   jitter from auv-core's 6-DOF REMUS 100 in a 0.25 m/s current towards 60 deg, diagnosed
//!   against the current-free vehicle file with `damping.linear.N_r` free.
//!
//! `cargo bench --bench diagnose` runs criterion and prints the time of each candidate per
//! round. Under `cargo test` (no `--bench` argument) it runs the short CI variant: one
//! diagnosis of each, checked for the finding and timed.

#[path = "../tests/diagnose_gen/mod.rs"]
mod diagnose_gen;
#[path = "../tests/vehicle_gen/mod.rs"]
mod vehicle_gen;

use auv_core::vehicle::{Current, Vehicle};
use auv_ident::data::Experiment;
use auv_ident::diagnose::{DiagnoseOptions, Diagnosis, Outcome, diagnose};
use auv_ident::models::VehicleFile;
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

/// The REMUS 100 case: training and validation records, and the options.
fn remus() -> (Experiment, Experiment, DiagnoseOptions) {
    let file = vehicle_gen::remus_file_axial();
    let truth = Vehicle::new(&file)
        .unwrap()
        .with_current(Current::horizontal(0.25, 60f64.to_radians()));
    let train = vehicle_gen::trial(&truth, 31, 240.0);
    let valid = vehicle_gen::trial(&truth, 32, 120.0);
    let vehicle = VehicleFile::new(file, &["damping.linear.N_r"], &[]).unwrap();
    let opts = DiagnoseOptions {
        model: "remus100".into(),
        vehicle: Some(vehicle),
        ..DiagnoseOptions::default()
    };
    (train, valid, opts)
}

fn run_remus(case: &(Experiment, Experiment, DiagnoseOptions)) -> Diagnosis {
    let (train, valid, opts) = case;
    diagnose(
        std::slice::from_ref(train),
        Some(std::slice::from_ref(valid)),
        opts,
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
            println!(
                "    {:<30} {:>7.3} s  {what}",
                c.label().to_string(),
                c.seconds
            );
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

    let case = remus();
    let t0 = Instant::now();
    let d = run_remus(&case);
    let secs = t0.elapsed().as_secs_f64();
    println!("REMUS 100:");
    report_times(&d);
    assert_eq!(
        d.report.effects().first(),
        Some(&"ocean_current"),
        "{}",
        d.text()
    );
    // Issue 14's target is 5 s on this machine (3.2 s on this rudder-only record, not met on
    // the three-actuator ones: BENCHMARKS.md); this bound only catches a hang or a gross
    // slowdown.
    assert!(secs < 120.0, "REMUS diagnosis took {secs} s");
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
    let case = remus();
    println!("REMUS 100:");
    report_times(&run_remus(&case));
    c.bench_function("diagnose_remus100_240s_2hz_all_candidates", |b| {
        b.iter(|| black_box(run_remus(&case)))
    });
    c.final_summary();
}
