//! One output-error fit of the full 6-DOF REMUS 100: the case of `tests/diagnose_vehicle.rs`
//! (240 s of 2 Hz jittered data in a 0.25 m/s current towards 60 deg, DVL/AHRS-class noise),
//! with `damping.linear.N_r`, `current.speed_mps` and `current.direction_rad` free and the
//! initial values of the ten measured states estimated: 13 sensitivity directions over 14
//! states, integrated by Dormand-Prince.
//!
//! Two paths side by side: the library's (the sensitivity directions carried together on
//! `auv_ident::model::DualL` numbers, one model evaluation per chunk of `LANES` directions),
//! and the per-direction baseline (`auv_ident::test_models::PerDirection`: one `Dual`
//! evaluation of the model per direction, as the simulator worked before).
//!
//! `cargo bench --bench vehicle_fit` runs criterion on both. Under `cargo test` (no
//! `--bench` argument) it runs the short CI variant: one fit on each path, checked against the
//! truth and against each other, and timed.
//!
//! Instruction counts (stable on a loaded machine): `AUV_BENCH_FITS=N` runs N fits and
//! exits, `AUV_BENCH_SIMS=N` N simulations with all 13 sensitivity directions at the start
//! values, on the per-direction baseline when `AUV_BENCH_PATH=per_direction`; under
//! `valgrind --tool=cachegrind` the difference of the totals of two counts over their
//! difference is the instructions per fit (or simulation). `docs/fit-speed.md` has the
//! commands and the numbers.

#[path = "../tests/vehicle_gen/mod.rs"]
mod vehicle_gen;

use auv_core::vehicle::{Current, Vehicle};
use auv_ident::data::Experiment;
use auv_ident::model::OeModel;
use auv_ident::oe::{self, OeParams, OeReport, Weights};
use auv_ident::sim::{self, Direction};
use auv_ident::test_models::{PerDirection, SplitMix64, jittered_times};
use auv_ident::vehicle_model::VehicleModel;
use criterion::Criterion;
use std::hint::black_box;
use std::time::{Duration, Instant};

const PATHS: [&str; 3] = [
    "damping.linear.N_r",
    "current.speed_mps",
    "current.direction_rad",
];

/// The training record of `tests/diagnose_vehicle.rs` (seed 31, 240 s).
fn data() -> Experiment {
    let truth = Vehicle::new(&vehicle_gen::remus_file_axial())
        .unwrap()
        .with_current(Current::horizontal(0.25, 60f64.to_radians()));
    let mut rng = SplitMix64::new(31);
    let t = jittered_times(480, 0.5, 0.3, &mut rng);
    let rudder = vehicle_gen::rudder_program(&t, &mut rng);
    let mut x0 = Vehicle::state_euler(
        [0.0, 0.0, 10.0, 0.0, 0.0, 0.35],
        [1.5, 0.0, 0.0, 0.0, 0.0, 0.0],
    );
    x0[12] = 20.0;
    x0[13] = rudder[0];
    vehicle_gen::remus_record("remus", &truth, &t, rudder, x0, &mut rng)
}

/// The current-free vehicle with `N_r` and the current free; the current starts at
/// 0.1 m/s towards 20 deg (a start a heading regression gives roughly).
fn model() -> (VehicleModel, Vec<f64>) {
    let mut m = VehicleModel::new(
        Vehicle::new(&vehicle_gen::remus_file_axial()).unwrap(),
        &PATHS,
    )
    .unwrap();
    let mut start = oe::default_start(&m);
    start[1] = 0.1;
    start[2] = 20f64.to_radians();
    m.set_start(&start).unwrap();
    (m, start)
}

/// The settings of a diagnosis candidate fit (`DiagnoseOptions::default().oe` with the noise
/// levels fixed).
fn params() -> OeParams {
    let mut p = auv_ident::diagnose::DiagnoseOptions::default().oe;
    p.weights = Weights::NoiseStd(
        vehicle_gen::NOISE
            .iter()
            .map(|(n, _, s)| (n.to_string(), *s))
            .collect(),
    );
    p.reweight = false;
    p
}

fn fit<M: OeModel>(model: &M, exp: &Experiment, start: &[f64]) -> OeReport {
    oe::fit(model, std::slice::from_ref(exp), start, params()).unwrap()
}

/// One simulation with all 13 directions (3 parameters, 10 initial states) at the start.
fn simulate<M: OeModel>(model: &M, exp: &Experiment, start: &[f64]) -> sim::Simulation {
    let x0 = sim::initial_state(model, exp, start);
    let mut dirs: Vec<Direction> = (0..3).map(Direction::Param).collect();
    dirs.extend([6, 7, 8, 9, 10, 11, 3, 4, 5, 2].map(Direction::InitialState));
    sim::simulate(model, exp, start, &x0, &dirs, &params().step_control).unwrap()
}

fn summary(rep: &OeReport, secs: f64) -> String {
    format!(
        "N_r {:.4} +- {:.4}, V_c {:.4} +- {:.4} m/s, beta_c {:.2} +- {:.2} deg; {} iterations, {} RHS evaluations, {:.3} s",
        rep.params[0],
        rep.std_errors[0],
        rep.params[1],
        rep.std_errors[1],
        rep.params[2].to_degrees(),
        rep.std_errors[2].to_degrees(),
        rep.iterations.len() - 1,
        rep.rhs_evals,
        secs
    )
}

fn ci_variant() {
    let exp = data();
    let (m, start) = model();
    let t0 = Instant::now();
    let rep = fit(&m, &exp, &start);
    let secs = t0.elapsed().as_secs_f64();
    println!("vehicle fit (CI variant):  {}", summary(&rep, secs));
    let t0 = Instant::now();
    let old = fit(&PerDirection(m.clone()), &exp, &start);
    let old_secs = t0.elapsed().as_secs_f64();
    println!("  per-direction baseline:  {}", summary(&old, old_secs));
    println!("  time ratio baseline / library: {:.2}", old_secs / secs);
    // The model is the truth's own equations (the current acts through the vehicle), so
    // the fit must find the current to a few standard errors.
    assert!((rep.params[1] - 0.25).abs() < 0.01, "V_c {}", rep.params[1]);
    assert!(
        (rep.params[2] - 60f64.to_radians()).abs() < 1f64.to_radians(),
        "beta_c {}",
        rep.params[2].to_degrees()
    );
    // Both paths take the same steps (the state's error alone controls them) and the same
    // Gauss-Newton iterations; their sensitivities differ by rounding only, so the fitted
    // parameters agree to far below a standard error.
    assert_eq!(rep.rhs_evals, old.rhs_evals);
    assert_eq!(rep.iterations.len(), old.iterations.len());
    for j in 0..3 {
        let d = (rep.params[j] - old.params[j]).abs();
        assert!(d < 1e-6 * rep.std_errors[j], "parameter {j} moved {d}");
    }
}

fn count_mode(what: &str, n: usize, per_direction: bool) {
    let exp = data();
    let (m, start) = model();
    let old = PerDirection(m.clone());
    let mut times = Vec::with_capacity(n);
    for _ in 0..n {
        let t0 = Instant::now();
        match (what, per_direction) {
            ("fits", false) => drop(black_box(fit(&m, &exp, &start))),
            ("fits", true) => drop(black_box(fit(&old, &exp, &start))),
            (_, false) => drop(black_box(simulate(&m, &exp, &start))),
            (_, true) => drop(black_box(simulate(&old, &exp, &start))),
        }
        times.push(t0.elapsed().as_secs_f64());
    }
    times.sort_by(f64::total_cmp);
    if let (Some(min), Some(med)) = (times.first(), times.get(n / 2)) {
        eprintln!(
            "{n} {what}{}: min {:.3} ms, median {:.3} ms",
            if per_direction {
                " (per direction)"
            } else {
                ""
            },
            min * 1e3,
            med * 1e3
        );
    }
}

fn main() {
    let per_direction = std::env::var("AUV_BENCH_PATH").is_ok_and(|p| p == "per_direction");
    for what in ["fits", "sims"] {
        let var = format!("AUV_BENCH_{}", what.to_uppercase());
        if let Some(n) = std::env::var(var).ok().and_then(|s| s.parse().ok()) {
            count_mode(what, n, per_direction);
            return;
        }
    }
    if !std::env::args().any(|a| a == "--bench") {
        ci_variant();
        return;
    }
    let exp = data();
    let (m, start) = model();
    let old = PerDirection(m.clone());
    let t0 = Instant::now();
    let rep = fit(&m, &exp, &start);
    println!("{}", summary(&rep, t0.elapsed().as_secs_f64()));
    let mut c = Criterion::default()
        .configure_from_args()
        .measurement_time(Duration::from_secs(10))
        .sample_size(10);
    c.bench_function("remus_sim_240s_13_directions", |b| {
        b.iter(|| black_box(simulate(&m, &exp, &start)))
    });
    c.bench_function("remus_sim_240s_13_directions_per_direction", |b| {
        b.iter(|| black_box(simulate(&old, &exp, &start)))
    });
    c.bench_function("remus_fit_240s_nr_current", |b| {
        b.iter(|| black_box(fit(&m, &exp, &start)))
    });
    c.bench_function("remus_fit_240s_nr_current_per_direction", |b| {
        b.iter(|| black_box(fit(&old, &exp, &start)))
    });
    c.final_summary();
}
