//! Trajectory-steps per second of the scalar RK4 ([`Rk4`] stepping each member) against the
//! ensemble RK4 in SIMD lanes ([`rk4_members`]), in the same process, for the plain 6-DOF
//! model (Matsya 2.0) and REMUS 100 turning in a current; checks on the way that both give
//! the same bits.
//!
//! ```text
//! cargo run --release -p auv-core --example ensemble_speed            # all, timed
//! ensemble_speed <plain|remus> <scalar|portable|avx2|avx512> MEMBERS STEPS   # one, for cachegrind
//! ```

use std::time::Instant;

use auv_core::integrate::ensemble::{Width, rk4_members};
use auv_core::integrate::{Integrator, Rk4};
use auv_core::plain::Plain6Dof;
use auv_core::system::{Dynamics, System};
use auv_core::vehicle::{Current, Vehicle, VehicleParams};
use nalgebra::SVector;

const H: f64 = 0.02;

fn remus() -> Vehicle {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../vehicles/remus100.toml");
    let p: VehicleParams = toml::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    // The turn in a current: 0.3 m/s from the north-east.
    Vehicle::new(&p)
        .unwrap()
        .with_current(Current::horizontal(0.3, 0.8))
}

/// Member `m`'s start and input: the plain model under a constant surge force and yaw moment,
/// REMUS at 1.5 m/s with 1200 rpm and a rudder angle per member.
fn plain_case(m: usize) -> (SVector<f64, 12>, SVector<f64, 6>) {
    let f = m as f64;
    let mut x = SVector::zeros();
    x[5] = 0.01 * f;
    x[6] = 0.2;
    let u = SVector::from_column_slice(&[10.0 + 0.1 * f, 0.0, 1.0, 0.0, 0.1, 0.2 - 0.01 * f]);
    (x, u)
}

fn remus_case(m: usize) -> (SVector<f64, 20>, SVector<f64, 8>) {
    let f = m as f64;
    let x = Vehicle::state_euler(
        [0.0, 0.0, 5.0, 0.0, 0.0, 0.0],
        [1.5, 0.0, 0.0, 0.0, 0.0, 0.0],
    );
    let mut u = SVector::zeros();
    u[0] = 20.0;
    u[1] = 0.05 + 0.002 * f;
    (x, u)
}

fn scalar<S, const NX: usize, const NU: usize>(
    model: &S,
    case: fn(usize) -> (SVector<f64, NX>, SVector<f64, NU>),
    members: usize,
    steps: u64,
) -> Vec<SVector<f64, NX>>
where
    S: System<State = SVector<f64, NX>, Input = SVector<f64, NU>>,
{
    (0..members)
        .map(|m| {
            let (mut x, u) = case(m);
            let mut rk = Rk4::rk4(H, &x);
            let mut t = 0.0;
            for _ in 0..steps {
                rk.step(model, &mut t, &mut x, &u, f64::INFINITY).unwrap();
            }
            x
        })
        .collect()
}

fn lanes<M, const NX: usize, const NU: usize>(
    width: Width,
    model: &M,
    case: fn(usize) -> (SVector<f64, NX>, SVector<f64, NU>),
    members: usize,
    steps: u64,
) -> Vec<SVector<f64, NX>>
where
    M: Dynamics<NX, NU>,
{
    let mut xs: Vec<_> = (0..members).map(|m| case(m).0).collect();
    let us: Vec<_> = (0..members).map(|m| case(m).1).collect();
    let mut failed = vec![None; members];
    rk4_members(width, model, &mut xs, |m, _| us[m], H, steps, &mut failed);
    assert!(failed.iter().all(Option::is_none));
    xs
}

fn bits<const NX: usize>(xs: &[SVector<f64, NX>]) -> Vec<u64> {
    xs.iter()
        .flat_map(|x| x.iter().map(|v| v.to_bits()))
        .collect()
}

/// Best of `reps` timings of `f`, s.
fn best<R>(reps: usize, mut f: impl FnMut() -> R) -> (f64, R) {
    let mut out = None;
    let mut t_best = f64::INFINITY;
    for _ in 0..reps {
        let t0 = Instant::now();
        let r = f();
        t_best = t_best.min(t0.elapsed().as_secs_f64());
        out = Some(r);
    }
    (t_best, out.unwrap())
}

fn widths() -> Vec<Width> {
    let mut w = vec![Width::Portable];
    if Width::detect() == Width::Avx2 {
        w.push(Width::Avx2);
    }
    if Width::avx512_available() {
        w.push(Width::Avx512);
    }
    w
}

fn compare<M, const NX: usize, const NU: usize>(
    name: &str,
    model: &M,
    case: fn(usize) -> (SVector<f64, NX>, SVector<f64, NU>),
    members: usize,
    steps: u64,
) where
    M: Dynamics<NX, NU> + System<State = SVector<f64, NX>, Input = SVector<f64, NU>>,
{
    let n = (members as u64 * steps) as f64;
    let (ts, want) = best(5, || scalar(model, case, members, steps));
    println!(
        "{name}: {members} members x {steps} steps; scalar Rk4 {:.2} M trajectory-steps/s",
        n / ts / 1e6
    );
    for w in widths() {
        let (tl, got) = best(5, || lanes(w, model, case, members, steps));
        assert_eq!(bits(&got), bits(&want), "{name} {w:?}: not the scalar bits");
        println!(
            "  {w:?} ({} lanes): {:.2} M trajectory-steps/s, {:.2} x scalar (same bits)",
            w.lanes(),
            n / tl / 1e6,
            ts / tl
        );
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let plain = Plain6Dof::matsya2();
    let remus = remus();
    if args.is_empty() {
        compare("plain 6-DOF", &plain, plain_case, 64, 20_000);
        compare("REMUS 100 turn in a current", &remus, remus_case, 64, 3_000);
        return;
    }
    let members: usize = args[2].parse().unwrap();
    let steps: u64 = args[3].parse().unwrap();
    let width = match args[1].as_str() {
        "scalar" => None,
        "portable" => Some(Width::Portable),
        "avx2" => Some(Width::Avx2),
        "avx512" => Some(Width::Avx512),
        other => panic!("unknown kind {other}"),
    };
    let sum: f64 = match (args[0].as_str(), width) {
        ("plain", None) => scalar(&plain, plain_case, members, steps)[0].sum(),
        ("plain", Some(w)) => lanes(w, &plain, plain_case, members, steps)[0].sum(),
        ("remus", None) => scalar(&remus, remus_case, members, steps)[0].sum(),
        ("remus", Some(w)) => lanes(w, &remus, remus_case, members, steps)[0].sum(),
        (other, _) => panic!("unknown model {other}"),
    };
    println!("{sum}");
}
