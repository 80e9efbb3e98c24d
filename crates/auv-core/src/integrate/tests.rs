//! Integrator tests against problems with known solutions.

use super::*;
use crate::integrate::{ConstantInput, InputSource, Integrator, StepControl, simulate};
use nalgebra::{SVector, Vector1, Vector2};

/// Harmonic oscillator `x'' = -omega^2 x`: exact solution `cos(omega t)`, `-omega sin(omega t)`.
struct Oscillator {
    omega: f64,
}

impl System for Oscillator {
    type State = Vector2<f64>;
    type Input = ();
    fn rhs(&self, _t: f64, x: &Vector2<f64>, _u: &(), dx: &mut Vector2<f64>) {
        dx[0] = x[1];
        dx[1] = -self.omega * self.omega * x[0];
    }
}

fn exact(omega: f64, t: f64) -> Vector2<f64> {
    Vector2::new(libm::cos(omega * t), -omega * libm::sin(omega * t))
}

/// Integrator `x' = u` with a scalar input.
struct Integrate1;

impl System for Integrate1 {
    type State = Vector1<f64>;
    type Input = f64;
    fn rhs(&self, _t: f64, _x: &Vector1<f64>, u: &f64, dx: &mut Vector1<f64>) {
        dx[0] = *u;
    }
}

/// A step input: 0 before `t_step`, `level` after.
struct StepInput {
    t_step: f64,
    level: f64,
}

impl InputSource<Integrate1> for StepInput {
    fn input(&mut self, t: f64, _x: &Vector1<f64>) -> f64 {
        if t >= self.t_step { self.level } else { 0.0 }
    }
    fn next_breakpoint(&self, t: f64) -> f64 {
        if t < self.t_step {
            self.t_step
        } else {
            f64::INFINITY
        }
    }
}

fn fixed_error<const S: usize, M: Method<S>>(h: f64) -> f64 {
    let sys = Oscillator { omega: 2.0 };
    let x0 = exact(2.0, 0.0);
    let mut integ = ExplicitRk::<_, S, M>::fixed(h, &x0);
    let (mut t, mut x) = (0.0, x0);
    integ.solve_to(&sys, &mut t, &mut x, &(), 2.0).unwrap();
    assert_eq!(t, 2.0);
    (x - exact(2.0, 2.0)).norm()
}

/// Halving the step divides the global error by 2^p: the observed order must be within 0.15 of
/// the theoretical order (the asymptotic range is reached for h <= 0.05 at omega = 2).
#[test]
fn rk4_has_order_four_and_dopri5_order_five() {
    for (name, order, errs) in [
        (
            "rk4",
            4.0,
            [0.05, 0.025, 0.0125].map(fixed_error::<4, Classic4>),
        ),
        (
            "dopri5",
            5.0,
            [0.04, 0.02, 0.01].map(fixed_error::<7, DormandPrince>),
        ),
    ] {
        for w in errs.windows(2) {
            let p = libm::log2(w[0] / w[1]);
            assert!(
                (p - order).abs() < 0.15,
                "{name}: observed order {p}, errors {errs:?}"
            );
        }
    }
}

/// Dense output at 200 non-uniform sample times: the interpolant is 4th order accurate, so with
/// rtol = atol = 1e-8 the error stays within a small multiple (here 50x) of the tolerance.
#[test]
fn dense_output_hits_non_uniform_sample_times() {
    let sys = Oscillator { omega: 1.3 };
    let x0 = exact(1.3, 0.0);
    let control = StepControl {
        rtol: 1e-8,
        atol: 1e-8,
        ..StepControl::default()
    };
    let mut integ = Dopri5::dopri5(control, &x0);
    // Jittered times: a deterministic low-discrepancy sequence, strictly increasing.
    let mut times = [0.0; 200];
    let mut t = 0.0;
    for (i, ti) in times.iter_mut().enumerate() {
        t += 0.01 + 0.09 * ((i as f64 * 0.618_033_988_75) % 1.0);
        *ti = t;
    }
    let mut worst: f64 = 0.0;
    let mut count = 0;
    integ
        .solve_dense(&sys, 0.0, &x0, &(), &times, |i, ti, x| {
            assert_eq!(ti, times[i]);
            worst = worst.max((x - exact(1.3, ti)).amax());
            count += 1;
        })
        .unwrap();
    assert_eq!(count, times.len());
    assert!(worst < 5e-7, "dense output error {worst}");
    // Outputs do not force steps: the same steps as a plain run over the same span.
    let st = integ.stats();
    let mut plain = Dopri5::dopri5(control, &x0);
    let (mut t, mut x) = (0.0, x0);
    plain
        .solve_to(&sys, &mut t, &mut x, &(), times[199])
        .unwrap();
    assert_eq!(st.steps_accepted, plain.stats().steps_accepted, "{st:?}");
    assert!(st.steps_accepted < times.len() as u64, "{st:?}");
    // FSAL: six new stages per step (plus the two of the starting-step heuristic).
    assert_eq!(
        st.rhs_evals,
        6 * (st.steps_accepted + st.steps_rejected) + 2,
        "{st:?}"
    );
}

/// A step in the input at a time that is not on the step grid is integrated exactly: the
/// solution of `x' = u` is piecewise linear, which every Runge-Kutta method integrates exactly
/// when no step straddles the jump.
#[test]
fn step_input_is_not_smeared_across_a_stage() {
    let times: [f64; 11] = core::array::from_fn(|i| i as f64 * 0.1);
    for dense in [false, true] {
        let mut src = StepInput {
            t_step: 0.5037,
            level: 2.0,
        };
        let mut x = Vector1::new(0.0);
        let mut outs = [0.0; 11];
        let mut inputs = [0.0; 11];
        let mut record = |i: usize, _t: f64, x: &Vector1<f64>, u: &f64| {
            outs[i] = x[0];
            inputs[i] = *u;
        };
        if dense {
            let mut integ = Dopri5::dopri5(StepControl::default(), &x);
            simulate(
                &Integrate1,
                &mut integ,
                0.0,
                &mut x,
                &mut src,
                &times,
                &mut record,
            )
            .unwrap();
        } else {
            let mut integ = Rk4::rk4(0.1, &x);
            simulate(
                &Integrate1,
                &mut integ,
                0.0,
                &mut x,
                &mut src,
                &times,
                &mut record,
            )
            .unwrap();
        }
        for (i, &t) in times.iter().enumerate() {
            let want = 2.0 * (t - 0.5037).max(0.0);
            assert!(
                (outs[i] - want).abs() < 1e-12,
                "dense {dense} t {t}: {}",
                outs[i]
            );
            assert_eq!(inputs[i], if t >= 0.5037 { 2.0 } else { 0.0 });
        }
    }
}

/// `x' = x^2`, `x(0) = 1` blows up at t = 1: the adaptive method must stop with an error just
/// before the singularity instead of returning garbage.
#[test]
fn blow_up_is_reported() {
    struct Riccati;
    impl System for Riccati {
        type State = Vector1<f64>;
        type Input = ();
        fn rhs(&self, _t: f64, x: &Vector1<f64>, _u: &(), dx: &mut Vector1<f64>) {
            dx[0] = x[0] * x[0];
        }
    }
    let x0 = Vector1::new(1.0);
    let mut integ = Dopri5::dopri5(StepControl::default(), &x0);
    let (mut t, mut x) = (0.0, x0);
    let err = integ
        .solve_to(&Riccati, &mut t, &mut x, &(), 2.0)
        .unwrap_err();
    match err {
        Error::StepSizeTooSmall { t_secs, .. } | Error::TooManySteps { t_secs, .. } => {
            assert!((t_secs - 1.0).abs() < 1e-3, "stopped at {t_secs}")
        }
        Error::NonFiniteState { .. } => {}
        e => panic!("unexpected {e:?}"),
    }
    let mut rk = Rk4::rk4(0.05, &x0);
    let (mut t, mut x) = (0.0, x0);
    assert!(matches!(
        rk.solve_to(&Riccati, &mut t, &mut x, &(), 2.0),
        Err(Error::NonFiniteState { .. })
    ));
}

/// Sample times must be non-decreasing.
#[test]
fn bad_sample_times_are_rejected() {
    let x0 = exact(1.0, 0.0);
    let mut integ = Rk4::rk4(0.01, &x0);
    let sys = Oscillator { omega: 1.0 };
    let r = integ.solve_dense(&sys, 0.0, &x0, &(), &[0.1, 0.3, 0.2], |_, _, _| {});
    assert_eq!(r.unwrap_err(), Error::SampleTimesNotIncreasing { index: 2 });
    let r = integ.solve_dense(&sys, 0.0, &x0, &(), &[f64::NAN], |_, _, _| {});
    assert!(r.is_err());
}

/// The same engine on heap-backed states (identification) gives the same numbers as on
/// fixed-size ones.
#[cfg(feature = "alloc")]
#[test]
fn dynamic_states_match_fixed_states() {
    use nalgebra::DVector;
    struct DynOsc;
    impl System for DynOsc {
        type State = DVector<f64>;
        type Input = ();
        fn rhs(&self, _t: f64, x: &DVector<f64>, _u: &(), dx: &mut DVector<f64>) {
            dx[0] = x[1];
            dx[1] = -4.0 * x[0];
        }
    }
    let x0 = DVector::from_vec(alloc::vec![1.0, 0.0]);
    let mut integ = Dopri5::dopri5(StepControl::default(), &x0);
    let (mut t, mut x) = (0.0, x0);
    integ.solve_to(&DynOsc, &mut t, &mut x, &(), 2.0).unwrap();
    let mut fixed = Dopri5::dopri5(StepControl::default(), &exact(2.0, 0.0));
    let (mut t2, mut x2) = (0.0, exact(2.0, 0.0));
    fixed
        .solve_to(&Oscillator { omega: 2.0 }, &mut t2, &mut x2, &(), 2.0)
        .unwrap();
    assert_eq!(x.as_slice(), x2.as_slice());
    let _: SVector<f64, 2> = x2;
    let _ = ConstantInput(());
}

/// Classical RK4 followed by a fifth stage of weight zero: not a four-stage chain, so the
/// general stage loop runs it, with the same operations as RK4 for the propagated state.
struct Classic4Padded;

impl Method<5> for Classic4Padded {
    const TABLEAU: Tableau<5> = Tableau {
        name: "rk4+unused stage",
        a: [
            [0.0; 5],
            [0.5, 0.0, 0.0, 0.0, 0.0],
            [0.0, 0.5, 0.0, 0.0, 0.0],
            [0.0, 0.0, 1.0, 0.0, 0.0],
            [1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0, 0.0],
        ],
        b: [1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0, 0.0],
        c: [0.0, 0.5, 0.5, 1.0, 1.0],
        e: [0.0; 5],
        order: 4,
        fsal: false,
        adaptive: false,
        dense: None,
    };
}

/// The written-out RK4 path gives bit for bit the state of the general stage loop with the
/// same tableau, on a nonlinear model (the plain 6-DOF vehicle, turning, rolled and pitched),
/// and counts four evaluations and one accepted step per step.
#[test]
fn rk4_path_matches_general_engine_bit_for_bit() {
    use crate::plain::Plain6Dof;
    assert!(is_chain4(&RK4));
    assert!(!is_chain4(&DOPRI5));
    assert!(!is_chain4(&Classic4Padded::TABLEAU));
    let m = Plain6Dof::matsya2();
    let x0 = SVector::<f64, 12>::from_column_slice(&[
        0.0, 0.0, 1.0, 0.1, -0.05, 0.3, 0.4, 0.05, -0.02, 0.02, 0.01, 0.05,
    ]);
    let tau = SVector::<f64, 6>::from_column_slice(&[10.0, 2.0, -1.0, 0.1, 0.2, 0.3]);
    let mut fast = Rk4::rk4(0.02, &x0);
    let mut general = ExplicitRk::<_, 5, Classic4Padded>::fixed(0.02, &x0);
    let (mut t1, mut x1, mut t2, mut x2) = (0.0, x0, 0.0, x0);
    for _ in 0..500 {
        fast.step(&m, &mut t1, &mut x1, &tau, f64::INFINITY)
            .unwrap();
        general
            .step(&m, &mut t2, &mut x2, &tau, f64::INFINITY)
            .unwrap();
        assert_eq!(t1.to_bits(), t2.to_bits());
        for (a, b) in x1.iter().zip(x2.iter()) {
            assert_eq!(a.to_bits(), b.to_bits(), "{x1:?} vs {x2:?}");
        }
    }
    assert!((x1 - x0).norm() > 1.0, "the state moved");
    let st = fast.stats();
    assert_eq!((st.rhs_evals, st.steps_accepted), (2000, 500), "{st:?}");
    // A last step shortened to land on t_stop takes the same path.
    let stop = t1 + 0.013;
    fast.step(&m, &mut t1, &mut x1, &tau, stop).unwrap();
    general.step(&m, &mut t2, &mut x2, &tau, stop).unwrap();
    assert_eq!(t1, stop);
    assert_eq!(t1.to_bits(), t2.to_bits());
    assert_eq!(x1.as_slice(), x2.as_slice());
}

/// The same on heap-backed states (identification): the RK4 path does not depend on the
/// state type.
#[cfg(feature = "alloc")]
#[test]
fn rk4_path_matches_general_engine_on_dynamic_states() {
    use nalgebra::DVector;
    struct Pendulum;
    impl System for Pendulum {
        type State = DVector<f64>;
        type Input = f64;
        fn rhs(&self, _t: f64, x: &DVector<f64>, u: &f64, dx: &mut DVector<f64>) {
            dx[0] = x[1];
            dx[1] = -9.81 * libm::sin(x[0]) - 0.1 * x[1] + u;
        }
    }
    let x0 = DVector::from_vec(alloc::vec![1.2, -0.3]);
    let mut fast = Rk4::rk4(0.05, &x0);
    let mut general = ExplicitRk::<_, 5, Classic4Padded>::fixed(0.05, &x0);
    let (mut t1, mut x1, mut t2, mut x2) = (0.0, x0.clone(), 0.0, x0);
    fast.solve_to(&Pendulum, &mut t1, &mut x1, &0.2, 3.0)
        .unwrap();
    general
        .solve_to(&Pendulum, &mut t2, &mut x2, &0.2, 3.0)
        .unwrap();
    assert_eq!(t1, 3.0);
    assert_eq!(t1.to_bits(), t2.to_bits());
    assert_eq!(x1.as_slice(), x2.as_slice());
}
