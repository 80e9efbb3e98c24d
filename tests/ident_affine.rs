//! The exact simulator of affine models (`auv_ident::affine`), against a closed-form solution,
//! against the general Dormand-Prince path at tight tolerance, and the affinity each named
//! model declares, checked on its own equations.

use auv_core::Real;
use auv_core::integrate::StepControl;
use auv_ident::model::{Equations, OeModel, ParamSpec};
use auv_ident::models::NamedModel;
use auv_ident::sim::{self, Direction, InputTable, Simulation};
use auv_ident::test_models::{reference_steering, steering_experiment};

/// Forwards a model but does not declare it affine: the integrator path for comparison.
struct Integrated<M>(M);

impl<T: Real, M: Equations<T>> Equations<T> for Integrated<M> {
    fn rhs(&self, t: f64, x: &[T], u: &[T], p: &[T], dx: &mut [T]) {
        self.0.rhs(t, x, u, p, dx)
    }
    fn output(&self, x: &[T], u: &[T], p: &[T], y: &mut [T]) {
        self.0.output(x, u, p, y)
    }
}

impl<M: OeModel> OeModel for Integrated<M> {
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
    fn params(&self) -> Vec<ParamSpec> {
        self.0.params()
    }
}

/// `x' = a x + b u + c_1 + ... + c_k`, `y = g x + d u`: one state, every kind of matrix
/// entry a parameter (`A`, `B`, the constant, `C`, `D`), and `k` constant terms to make many
/// sensitivity directions.
struct FirstOrder {
    constants: usize,
}

impl<T: Real> Equations<T> for FirstOrder {
    fn rhs(&self, _t: f64, x: &[T], u: &[T], p: &[T], dx: &mut [T]) {
        let mut f = p[0] * x[0] + p[1] * u[0];
        for c in &p[4..4 + self.constants] {
            f += *c;
        }
        dx[0] = f;
    }
    fn output(&self, x: &[T], u: &[T], p: &[T], y: &mut [T]) {
        y[0] = p[2] * x[0] + p[3] * u[0];
    }
}

impl OeModel for FirstOrder {
    fn name(&self) -> String {
        "first_order".into()
    }
    fn states(&self) -> Vec<String> {
        vec!["x".into()]
    }
    fn inputs(&self) -> Vec<String> {
        vec!["u".into()]
    }
    fn outputs(&self) -> Vec<String> {
        vec!["y".into()]
    }
    fn params(&self) -> Vec<ParamSpec> {
        let mut p = vec![
            ParamSpec::free("a", -0.5),
            ParamSpec::free("b", 2.0),
            ParamSpec::free("g", 3.0),
            ParamSpec::free("d", 0.25),
        ];
        for k in 0..self.constants {
            p.push(ParamSpec::free(format!("c{k}"), 0.01 * (k + 1) as f64));
        }
        p
    }
    fn is_affine(&self) -> bool {
        true
    }
}

fn all_directions(np: usize, nx: usize) -> Vec<Direction> {
    (0..np)
        .map(Direction::Param)
        .chain((0..nx).map(Direction::InitialState))
        .collect()
}

/// Sample times with an input change between samples and a 30 s gap (`|a| h = 15`: the
/// series is split into parts there).
fn first_order_case() -> (Vec<f64>, InputTable) {
    let mut t: Vec<f64> = (0..40)
        .map(|k| 0.1 * k as f64 + 0.013 * (k % 3) as f64)
        .collect();
    t.push(34.0);
    t.extend((1..10).map(|k| 34.0 + 0.37 * k as f64));
    let table = InputTable {
        starts: vec![0.0, 1.234, 3.05, 34.0, 35.5],
        values: vec![1.0, -0.5, 2.0, 0.0, -1.5],
        nu: 1,
    };
    (t, table)
}

/// The exact solution of `x' = a x + q` (`q = b u + c` constant) over `h` and its
/// derivatives: `x1 = e x0 + (e - 1) / a q` with `e = exp(a h)`.
fn step(a: f64, q: f64, h: f64, x0: f64) -> (f64, f64, f64) {
    let e = (a * h).exp();
    let phi = (e - 1.0) / a;
    let dphi_da = (h * e - phi) / a;
    // (x1, dx1/dx0 = e, dx1/da at fixed x0 and q)
    (e * x0 + phi * q, e, h * e * x0 + dphi_da * q)
}

/// Closed form along the table's segments, with the sensitivities to `a`, `b`, `c`, `x0`.
fn closed_form(p: &[f64], x0: f64, t: &[f64], table: &InputTable) -> Vec<[f64; 5]> {
    let (a, b) = (p[0], p[1]);
    let c: f64 = p[4..].iter().sum();
    // state: x, dx/da, dx/db, dx/dc, dx/dx0
    let mut s = [x0, 0.0, 0.0, 0.0, 1.0];
    let mut out = vec![s];
    for k in 1..t.len() {
        let mut now = t[k - 1];
        while now < t[k] {
            let seg = table.segment(now);
            let end = table.starts.get(seg + 1).map_or(t[k], |&b| b.min(t[k]));
            let u = table.inputs(seg)[0];
            let (h, q) = (end - now, b * u + c);
            let (x1, e, dxa) = step(a, q, h, s[0]);
            let phi = (e - 1.0) / a;
            s = [
                x1,
                e * s[1] + dxa,
                e * s[2] + phi * u,
                e * s[3] + phi,
                e * s[4],
            ];
            now = end;
        }
        out.push(s);
    }
    out
}

#[test]
fn affine_first_order_matches_the_closed_form() {
    let model = FirstOrder { constants: 1 };
    let p: Vec<f64> = model.params().iter().map(|s| s.value).collect();
    let (t, table) = first_order_case();
    let dirs = all_directions(p.len(), 1);
    let s = sim::simulate_with_inputs(
        &model,
        &t,
        &table,
        &p,
        &[0.7],
        &dirs,
        &sim::default_step_control(),
    )
    .unwrap();
    let exact = closed_form(&p, 0.7, &t, &table);
    let (g, d) = (p[2], p[3]);
    for (k, e) in exact.iter().enumerate() {
        let u = table.inputs(table.segment(t[k]))[0];
        let want = [
            g * e[0] + d * u, // y
            g * e[1],         // dy/da
            g * e[2],         // dy/db
            e[0],             // dy/dg
            u,                // dy/dd
            g * e[3],         // dy/dc0
            g * e[4],         // dy/dx0
        ];
        let got = [
            s.y[k],
            s.sensitivity(k, 0, 0),
            s.sensitivity(k, 0, 1),
            s.sensitivity(k, 0, 2),
            s.sensitivity(k, 0, 3),
            s.sensitivity(k, 0, 4),
            s.sensitivity(k, 0, 5),
        ];
        for (i, (w, g)) in want.iter().zip(&got).enumerate() {
            // The series is cut at 1e-13 of each interval's increment; the closed form has
            // the rounding of exp and (e - 1) / a. Together well under 1e-11.
            assert!(
                (w - g).abs() <= 1e-11 * (1.0 + w.abs()),
                "sample {k} (t = {}), quantity {i}: exact {w}, simulated {g}",
                t[k]
            );
        }
    }
}

/// Outputs and sensitivities of two simulations agree within `tol` relative to each
/// quantity's range over the record.
fn assert_close(a: &Simulation, b: &Simulation, tol: f64) {
    let scale = |v: &[f64], stride: usize, off: usize| {
        v.iter()
            .skip(off)
            .step_by(stride)
            .fold(0.0f64, |m, x| m.max(x.abs()))
    };
    for c in 0..a.ny {
        let sc = scale(&a.y, a.ny, c);
        for k in 0..a.t.len() {
            let (ya, yb) = (a.y[k * a.ny + c], b.y[k * b.ny + c]);
            assert!((ya - yb).abs() <= tol * sc, "y{c} at {k}: {ya} vs {yb}");
        }
    }
    for d in 0..a.nd {
        for c in 0..a.ny {
            let sc = scale(&a.dy, a.nd, c * a.nd + d).max(1e-300);
            for k in 0..a.t.len() {
                let (sa, sb) = (a.sensitivity(k, c, d), b.sensitivity(k, c, d));
                assert!(
                    (sa - sb).abs() <= tol * sc,
                    "dy{c}/d{d} at {k}: {sa} vs {sb}"
                );
            }
        }
    }
}

fn tight() -> StepControl {
    StepControl {
        rtol: 1e-11,
        atol: 1e-13,
        ..sim::default_step_control()
    }
}

/// The steering model on jittered samples with rudder steps: the exact simulator and
/// Dormand-Prince at rtol 1e-11 solve the same equations, so they agree to the integrator's
/// tolerance (1e-8 of each quantity's range leaves room for its error accumulated over 1,200
/// samples).
#[test]
fn affine_steering_matches_the_integrator() {
    let truth = reference_steering();
    let exp = steering_experiment(&truth, 1200, 0.1, [0.01, 0.005, 0.005], 5).unwrap();
    let model = NamedModel::by_name("steering", std::slice::from_ref(&exp), Some(1.5)).unwrap();
    assert!(model.is_affine());
    let p: Vec<f64> = truth.params().iter().map(|v| v * 1.2).collect();
    let x0 = sim::initial_state(&model, &exp, &p);
    let dirs = all_directions(p.len(), 3);
    let exact = sim::simulate(&model, &exp, &p, &x0, &dirs, &tight()).unwrap();
    let integ = Integrated(model.clone());
    let rk = sim::simulate(&integ, &exp, &p, &x0, &dirs, &tight()).unwrap();
    assert_close(&exact, &rk, 1e-8);
    // The states too (psi is not an output here but is simulated).
    for (a, b) in exact.x.iter().zip(&rk.x) {
        assert!((a - b).abs() <= 1e-8 * (1.0 + a.abs()), "{a} vs {b}");
    }
    // Cost-only and with sensitivities: the same states, bit for bit.
    let plain = sim::simulate(&model, &exp, &p, &x0, &[], &tight()).unwrap();
    assert_eq!(plain.x, exact.x);
    assert_eq!(plain.y, exact.y);
}

/// The integrator path keeps its own property: sensitivities riding along change neither the
/// steps nor the states (the error of the state alone controls the step).
#[test]
fn integrator_steps_do_not_depend_on_the_sensitivities() {
    let truth = reference_steering();
    let exp = steering_experiment(&truth, 600, 0.1, [0.01, 0.005, 0.005], 21).unwrap();
    let model =
        Integrated(NamedModel::by_name("steering", std::slice::from_ref(&exp), Some(1.5)).unwrap());
    let p: Vec<f64> = truth.params().iter().map(|v| v * 1.1).collect();
    let x0 = sim::initial_state(&model, &exp, &p);
    let control = sim::default_step_control();
    let plain = sim::simulate(&model, &exp, &p, &x0, &[], &control).unwrap();
    let sens = sim::simulate(&model, &exp, &p, &x0, &all_directions(p.len(), 3), &control).unwrap();
    let scale = plain.y.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for (a, b) in plain.y.iter().zip(&sens.y) {
        assert!((a - b).abs() <= 1e-12 * scale, "{a} vs {b}");
    }
    assert_eq!(plain.rhs_evals, sens.rhs_evals);
}

/// 15 directions fit the widest lanes; 16 go to the integrator, whose result is then exactly
/// that of the integrator path, and agrees with the exact one to its tolerance.
#[test]
fn many_directions_fall_back_to_the_integrator() {
    let (t, table) = first_order_case();
    for (constants, fallback) in [(11, false), (12, true)] {
        let model = FirstOrder { constants };
        let p: Vec<f64> = model.params().iter().map(|s| s.value).collect();
        let dirs: Vec<Direction> = (0..p.len()).map(Direction::Param).collect();
        assert_eq!(dirs.len(), 4 + constants);
        let run = |m: &dyn OeModel| {
            sim::simulate_with_inputs(m, &t, &table, &p, &[0.7], &dirs, &tight()).unwrap()
        };
        let (a, b) = (run(&model), run(&Integrated(FirstOrder { constants })));
        if fallback {
            assert_eq!(a, b);
        } else {
            assert_ne!(a.rhs_evals, b.rhs_evals);
            assert_close(&a, &b, 1e-8);
        }
    }
}

/// Every named model's declaration (`is_affine`) against its own equations: an affine map
/// takes convex combinations to convex combinations, `f(s p1 + (1-s) p2) = s f(p1) + (1-s)
/// f(p2)` for points `p = (x, u)`; the nonlinear ones (speed: `|u| u`; dof: `|v| v`) do not.
#[test]
fn declared_affinity_holds_for_every_named_model() {
    let truth = reference_steering();
    let exp = steering_experiment(&truth, 50, 0.1, [0.01, 0.005, 0.005], 1).unwrap();
    let data = std::slice::from_ref(&exp);
    let names = [
        "steering",
        "diving",
        "speed",
        "dof:surge",
        // The data has a heading: the yaw DOF with its heading as a state (`DofPose`).
        "dof:yaw",
        "lateral",
        "longitudinal",
    ];
    for name in names {
        let model = NamedModel::by_name(name, data, Some(1.5)).unwrap();
        let d = auv_ident::model::dims(&model);
        let p: Vec<f64> = model
            .params()
            .iter()
            .enumerate()
            .map(|(j, s)| {
                if s.value != 0.0 {
                    s.value
                } else {
                    0.1 * (j + 1) as f64
                }
            })
            .collect();
        let point = |seed: f64, n: usize| -> Vec<f64> {
            (0..n)
                .map(|i| (seed * (i + 1) as f64).sin() * 2.0)
                .collect()
        };
        let (x1, u1, x2, u2) = (
            point(1.3, d.nx),
            point(2.1, d.nu),
            point(0.7, d.nx),
            point(3.3, d.nu),
        );
        let s = 0.3;
        let mix = |a: &[f64], b: &[f64]| -> Vec<f64> {
            a.iter()
                .zip(b)
                .map(|(a, b)| s * a + (1.0 - s) * b)
                .collect()
        };
        let eval = |x: &[f64], u: &[f64]| -> Vec<f64> {
            let mut f = vec![0.0; d.nx];
            <NamedModel as Equations<f64>>::rhs(&model, 0.0, x, u, &p, &mut f);
            let mut y = vec![0.0; d.ny];
            <NamedModel as Equations<f64>>::output(&model, x, u, &p, &mut y);
            f.extend(y);
            f
        };
        let (f1, f2, fm) = (
            eval(&x1, &u1),
            eval(&x2, &u2),
            eval(&mix(&x1, &x2), &mix(&u1, &u2)),
        );
        let gap = mix(&f1, &f2)
            .iter()
            .zip(&fm)
            .map(|(a, b)| (a - b).abs() / (1.0 + a.abs()))
            .fold(0.0, f64::max);
        if model.is_affine() {
            assert!(gap < 1e-13, "{name} declares itself affine, gap {gap}");
        } else {
            assert!(
                gap > 1e-6,
                "{name} is nonlinear but the test points miss it: gap {gap}"
            );
        }
    }
}

/// Only `v` and `r` measured: the heading, which no measured output reads and which feeds
/// neither rate, is left out of the exact simulator's propagation. The measured outputs and
/// their sensitivities (initial-heading direction included, zero) are those of the full
/// simulation to rounding (1e-13 relative: the same series on the rows kept); the heading
/// state and output come out as NaN, as `simulate_measured` documents.
#[test]
fn unmeasured_heading_is_left_out_of_the_propagation() {
    let truth = reference_steering();
    let exp = steering_experiment(&truth, 600, 0.1, [0.01, 0.005, 0.005], 8).unwrap();
    let model = NamedModel::by_name("steering", std::slice::from_ref(&exp), Some(1.5)).unwrap();
    let p: Vec<f64> = truth.params().iter().map(|v| v * 1.2).collect();
    let x0 = sim::initial_state(&model, &exp, &p);
    let dirs = all_directions(p.len(), 3);
    let table = InputTable::new(&model, &exp).unwrap();
    let ctl = sim::default_step_control();
    let full = sim::simulate_with_inputs(&model, exp.t(), &table, &p, &x0, &dirs, &ctl).unwrap();
    let part = sim::simulate_measured(
        &model,
        exp.t(),
        &table,
        &p,
        &x0,
        &dirs,
        &ctl,
        &[true, true, false],
    )
    .unwrap();
    for k in 0..exp.len() {
        for c in 0..2 {
            let (a, b) = (full.y[k * 3 + c], part.y[k * 3 + c]);
            assert!(
                (a - b).abs() <= 1e-13 * (1.0 + a.abs()),
                "y[{k}][{c}]: {a} vs {b}"
            );
            for d in 0..dirs.len() {
                let (a, b) = (full.sensitivity(k, c, d), part.sensitivity(k, c, d));
                assert!(
                    (a - b).abs() <= 1e-13 * (1.0 + a.abs()),
                    "dy[{k}][{c}][{d}]: {a} vs {b}"
                );
            }
            assert_eq!(part.x[k * 3 + c], full.x[k * 3 + c]);
        }
        assert!(part.y[k * 3 + 2].is_nan() && part.x[k * 3 + 2].is_nan());
    }
    // The work: two of three rows propagated, so fewer lanes, not fewer products.
    assert_eq!(part.rhs_evals, full.rhs_evals);
}
