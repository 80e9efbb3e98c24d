//! The simulator's sensitivities carried on multi-direction dual numbers
//! (`auv_ident::model::DualL`, one model evaluation per chunk of `LANES` directions, or
//! `DualNarrow` for at most `NARROW_LANES` directions) against
//! the per-direction `Dual` evaluations it used before (`auv_ident::test_models::PerDirection`),
//! and that reference against finite differences of the simulation.
//!
//! The value part of `DualL` is `Dual`'s bit for bit and the state's error alone controls the
//! steps, so both paths take the same steps and give the same states exactly. The derivative
//! lanes follow `Dual`'s rules with the same operations, except that a derivative divided by
//! a value is multiplied by its reciprocal: an ulp per such operation, so the sensitivities
//! agree to 1e-12 of each column's largest magnitude.

use crate::vehicle_gen;

use auv_core::vehicle::{Current, Vehicle};
use auv_ident::data::Experiment;
use auv_ident::model::{LANES, NARROW_LANES, OeModel};
use auv_ident::models::NamedModel;
use auv_ident::sim::{self, Direction, Simulation};
use auv_ident::test_models::{
    PerDirection, SplitMix64, jittered_times, reference_steering, steering_experiment,
};
use auv_ident::vehicle_model::VehicleModel;

/// 60 s of REMUS 100 at 2 Hz in a 0.25 m/s current with rudder steps of 10 deg every 12 s.
fn remus_record() -> Experiment {
    let truth = Vehicle::new(&vehicle_gen::remus_file())
        .unwrap()
        .with_current(Current::horizontal(0.25, 1.0));
    let mut rng = SplitMix64::new(5);
    let t = jittered_times(120, 0.5, 0.3, &mut rng);
    let rudder: Vec<f64> = t
        .iter()
        .map(|&tk| {
            let s = if (tk / 12.0) as i64 % 2 == 0 {
                1.0
            } else {
                -1.0
            };
            s * 10f64.to_radians()
        })
        .collect();
    let mut x0 = Vehicle::state_euler(
        [0.0, 0.0, 10.0, 0.0, 0.0, 0.2],
        [1.5, 0.0, 0.0, 0.0, 0.0, 0.0],
    );
    x0[12] = 20.0;
    x0[13] = rudder[0];
    vehicle_gen::remus_record("remus", &truth, &t, rudder, x0, &mut rng)
}

/// Every parameter and the initial values of the ten measured states.
fn directions(np: usize) -> Vec<Direction> {
    let mut d: Vec<Direction> = (0..np).map(Direction::Param).collect();
    d.extend([6, 7, 8, 9, 10, 11, 3, 4, 5, 2].map(Direction::InitialState));
    d
}

/// Same steps, same states and outputs bit for bit, sensitivities to 1e-12 of each
/// column's scale.
fn assert_same(new: &Simulation, old: &Simulation) {
    assert_eq!(new.rhs_evals, old.rhs_evals);
    assert_eq!(new.x, old.x);
    assert_eq!(new.y, old.y);
    assert_eq!(new.nd, old.nd);
    let (ny, nd) = (new.ny, new.nd);
    for c in 0..ny {
        for d in 0..nd {
            let col = |s: &Simulation| -> Vec<f64> {
                (0..s.t.len()).map(|k| s.sensitivity(k, c, d)).collect()
            };
            let (a, b) = (col(new), col(old));
            let scale = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            for (k, (x, y)) in a.iter().zip(&b).enumerate() {
                assert!(
                    (x - y).abs() <= 1e-12 * scale.max(1e-300),
                    "output {c} direction {d} sample {k}: {x} vs {y} (scale {scale})"
                );
            }
        }
    }
}

fn run<M: OeModel>(m: &M, exp: &Experiment, p: &[f64], dirs: &[Direction]) -> Simulation {
    let x0 = sim::initial_state(m, exp, p);
    sim::simulate(m, exp, p, &x0, dirs, &sim::default_step_control()).unwrap()
}

/// The REMUS 100 with `N_r` and the current free (a 0.1 m/s current towards 0.4 rad), at
/// its start values.
fn remus_with_current() -> (VehicleModel, Vec<f64>) {
    let paths = [
        "damping.linear.N_r",
        "current.speed_mps",
        "current.direction_rad",
    ];
    let m = VehicleModel::new(Vehicle::new(&vehicle_gen::remus_file()).unwrap(), &paths).unwrap();
    let mut p = oe_start(&m);
    p[1] = 0.1;
    p[2] = 0.4;
    (m, p)
}

/// The REMUS 100 with `N_r` and the current free: 13 directions, one chunk.
#[test]
fn remus_sensitivities_equal_the_per_direction_ones() {
    let exp = remus_record();
    let (m, p) = remus_with_current();
    let dirs = directions(p.len());
    assert!(dirs.len() <= LANES);
    let new = run(&m, &exp, &p, &dirs);
    let old = run(&PerDirection(m.clone()), &exp, &p, &dirs);
    assert_same(&new, &old);
    // Not vacuous: every direction moves some output.
    for d in 0..new.nd {
        let moved = (0..new.t.len()).any(|k| (0..new.ny).any(|c| new.sensitivity(k, c, d) != 0.0));
        assert!(moved, "direction {d} is zero");
    }
}

/// A simulation with at most `NARROW_LANES` directions runs on the narrower dual numbers:
/// the same steps, states, outputs and sensitivities, bit for bit, as the same directions
/// among more (the lanes are independent). REMUS with `N_r` and the current free: 13
/// directions on 16 lanes, and their first 11 on 12 lanes.
#[test]
fn narrow_lanes_give_the_bits_of_the_wide_ones() {
    let exp = remus_record();
    let (m, p) = remus_with_current();
    let wide_dirs = directions(p.len());
    let narrow_dirs = &wide_dirs[..11];
    assert!(wide_dirs.len() > NARROW_LANES && narrow_dirs.len() <= NARROW_LANES);
    let wide = run(&m, &exp, &p, &wide_dirs);
    let narrow = run(&m, &exp, &p, narrow_dirs);
    assert_eq!(narrow.rhs_evals, wide.rhs_evals);
    assert_eq!(narrow.x, wide.x);
    assert_eq!(narrow.y, wide.y);
    for k in 0..wide.t.len() {
        for c in 0..wide.ny {
            for d in 0..narrow.nd {
                assert_eq!(
                    narrow.sensitivity(k, c, d).to_bits(),
                    wide.sensitivity(k, c, d).to_bits(),
                    "sample {k} output {c} direction {d}"
                );
            }
        }
    }
}

/// Nine parameters and ten initial states: 19 directions, more than one chunk (the second
/// short), in an order that mixes parameters and states across the chunk boundary.
#[test]
fn chunks_of_directions_equal_the_per_direction_ones() {
    let exp = remus_record();
    let paths = [
        "damping.linear.N_r",
        "damping.linear.Y_v",
        "damping.linear.M_q",
        "damping.crossflow.cd_2d",
        "current.speed_mps",
        "current.direction_rad",
        "weight_n",
        "thrusters.n.T_nn_forward",
        "fins.delta_r.CL_delta",
    ];
    let m = VehicleModel::new(Vehicle::new(&vehicle_gen::remus_file()).unwrap(), &paths).unwrap();
    let mut p = oe_start(&m);
    p[4] = 0.1;
    p[5] = 0.4;
    let mut dirs = directions(p.len());
    dirs.rotate_left(5);
    assert!(dirs.len() > LANES && dirs.len() < 2 * LANES);
    let new = run(&m, &exp, &p, &dirs);
    let old = run(&PerDirection(m.clone()), &exp, &p, &dirs);
    assert_same(&new, &old);
}

/// The steering model on the integrator path (not declared affine), with fewer directions
/// than lanes.
#[test]
fn steering_sensitivities_equal_the_per_direction_ones() {
    let truth = reference_steering();
    let exp = steering_experiment(&truth, 300, 0.1, [0.01, 0.005, 0.005], 3).unwrap();
    let named = NamedModel::by_name("steering", std::slice::from_ref(&exp), Some(1.5)).unwrap();
    let m = NotAffine(named);
    let p: Vec<f64> = truth.params().iter().map(|v| v * 1.1).collect();
    let dirs: Vec<Direction> = [Direction::Param(0), Direction::InitialState(1)]
        .into_iter()
        .chain((2..p.len()).map(Direction::Param))
        .collect();
    let new = run(&m, &exp, &p, &dirs);
    let old = run(&PerDirection(NotAffine(m.0.clone())), &exp, &p, &dirs);
    assert_same(&new, &old);
}

/// The reference itself against central differences of the simulated outputs, for the
/// current's speed (step 2e-5 m/s) and the initial yaw rate (step 1e-5 rad/s), at rtol 1e-11.
/// The steps adapt to each perturbed run, so a difference quotient carries the integration
/// error over the step, ~1e-11 |y| / 4e-5 ~ 1e-6 of the sensitivity's scale, and a truncation
/// error ~ step^2 far below that: agreement to 1e-5 of each direction's largest sensitivity.
#[test]
fn per_direction_reference_matches_finite_differences() {
    let exp = remus_record();
    let paths = ["current.speed_mps", "current.direction_rad"];
    let m = VehicleModel::new(Vehicle::new(&vehicle_gen::remus_file()).unwrap(), &paths).unwrap();
    let p = vec![0.2, 0.5];
    let tight = auv_core::integrate::StepControl {
        rtol: 1e-11,
        atol: 1e-13,
        ..sim::default_step_control()
    };
    let x0 = sim::initial_state(&m, &exp, &p);
    let dirs = [Direction::Param(0), Direction::InitialState(11)];
    let s = sim::simulate(&PerDirection(m.clone()), &exp, &p, &x0, &dirs, &tight).unwrap();
    let shifted = |dp: f64, dx: f64| {
        let mut q = p.clone();
        q[0] += dp;
        let mut x = x0.clone();
        x[11] += dx;
        sim::simulate(&m, &exp, &q, &x, &[], &tight).unwrap()
    };
    for (d, (dp, dx)) in [(2e-5, 0.0), (0.0, 1e-5)].into_iter().enumerate() {
        let (a, b) = (shifted(dp, dx), shifted(-dp, -dx));
        let step = 2.0 * (dp + dx);
        let fd: Vec<f64> = a.y.iter().zip(&b.y).map(|(u, v)| (u - v) / step).collect();
        let scale = fd.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        assert!(scale > 0.0);
        for k in 0..s.t.len() {
            for c in 0..s.ny {
                let (x, y) = (s.sensitivity(k, c, d), fd[k * s.ny + c]);
                assert!(
                    (x - y).abs() <= 1e-5 * scale,
                    "direction {d} output {c} sample {k}: {x} vs fd {y}"
                );
            }
        }
    }
}

fn oe_start(m: &VehicleModel) -> Vec<f64> {
    auv_ident::oe::default_start(m)
}

/// Forwards a model without declaring it affine (the integrator path).
struct NotAffine<M>(M);

impl<T: auv_core::Real, M: auv_ident::model::Equations<T>> auv_ident::model::Equations<T>
    for NotAffine<M>
{
    fn rhs(&self, t: f64, x: &[T], u: &[T], p: &[T], dx: &mut [T]) {
        self.0.rhs(t, x, u, p, dx)
    }
    fn output(&self, x: &[T], u: &[T], p: &[T], y: &mut [T]) {
        self.0.output(x, u, p, y)
    }
}

impl<M: OeModel> OeModel for NotAffine<M> {
    fn name(&self) -> String {
        self.0.name()
    }
    fn states(&self) -> Vec<String> {
        self.0.states()
    }
    fn inputs(&self) -> Vec<String> {
        self.0.inputs()
    }
    fn outputs(&self) -> Vec<String> {
        self.0.outputs()
    }
    fn params(&self) -> Vec<auv_ident::model::ParamSpec> {
        self.0.params()
    }
}
