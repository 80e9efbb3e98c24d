//! Linearisation: exact dual-number Jacobians against central differences for every model,
//! parameter sensitivities, modes, and seed 000's surge linearisation with true eigenvalues.

use auv_core::linearize::{Mode, jacobians, modes, param_jacobian, transfer_functions};
use auv_core::models::{
    Axis, Diving, Dof, FinLateral, FinLongitudinal, Parametric, Speed, Steering,
};
use auv_core::{Dynamics, Error};
use nalgebra::{Complex, Matrix2, Matrix3, SMatrix, SVector, Vector3};

/// SplitMix64, for reproducible test points.
struct Rng(u64);
impl Rng {
    fn next_f64(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Uniform in `[-a, a]`.
    fn sym(&mut self, a: f64) -> f64 {
        a * (2.0 * self.next_f64() - 1.0)
    }
}

/// Central differences (the oracle), step `h max(1, |x_j|)` in variable `j`.
fn central<D: Dynamics<NX, NU>, const NX: usize, const NU: usize>(
    m: &D,
    x: &SVector<f64, NX>,
    u: &SVector<f64, NU>,
    h: f64,
) -> (SMatrix<f64, NX, NX>, SMatrix<f64, NX, NU>) {
    let mut a = SMatrix::<f64, NX, NX>::zeros();
    let mut b = SMatrix::<f64, NX, NU>::zeros();
    for j in 0..NX {
        let hj = h * x[j].abs().max(1.0);
        let (mut p, mut q) = (*x, *x);
        p[j] += hj;
        q[j] -= hj;
        a.set_column(j, &((m.f(&p, u) - m.f(&q, u)) / (2.0 * hj)));
    }
    for j in 0..NU {
        let hj = h * u[j].abs().max(1.0);
        let (mut p, mut q) = (*u, *u);
        p[j] += hj;
        q[j] -= hj;
        b.set_column(j, &((m.f(x, &p) - m.f(x, &q)) / (2.0 * hj)));
    }
    (a, b)
}

/// Dual Jacobians agree with central differences at `n` random points, and `df/dtheta` with
/// central differences in the parameters.
///
/// Every subsystem is polynomial of degree at most two in each variable away from zero (`|x| x`
/// terms) and the points keep `|x| >= 0.05 >> h`, so the central difference is exact up to
/// rounding: `eps |f| / h` ~ 1e-16 * 10 / 1e-6 = 1e-9 (the step scales with `|x_j|` above
/// one). Tolerance 1e-7 relative to the scale.
fn check_model<M, const NX: usize, const NU: usize>(
    m: &M,
    rng: &mut Rng,
    n: usize,
    scale_x: [f64; NX],
    scale_u: [f64; NU],
) where
    M: Parametric<NX, NU> + Clone,
{
    let away = |r: &mut Rng, s: f64| {
        let v = r.sym(s);
        if v.abs() < 0.05 * s { 0.05 * s } else { v }
    };
    for _ in 0..n {
        let x = SVector::<f64, NX>::from(scale_x.map(|s| away(rng, s)));
        let u = SVector::<f64, NU>::from(scale_u.map(|s| away(rng, s)));
        let (a, b) = jacobians(m, &x, &u);
        let (fa, fb) = central(m, &x, &u, 1e-6);
        let tol = 1e-7 * (1.0 + a.abs().max().max(b.abs().max()));
        assert!((a - fa).abs().max() < tol, "A {a} vs {fa}");
        assert!((b - fb).abs().max() < tol, "B {b} vs {fb}");

        let np = m.n_params();
        let mut cols = vec![SVector::<f64, NX>::zeros(); np];
        param_jacobian(m, &x, &u, &mut cols).unwrap();
        let mut theta = vec![0.0; np];
        m.params_into(&mut theta);
        for j in 0..np {
            let h = 1e-6 * (1.0 + theta[j].abs());
            let (mut tp, mut tm) = (theta.clone(), theta.clone());
            tp[j] += h;
            tm[j] -= h;
            let fd = (m.f_with_params(&x, &u, &tp) - m.f_with_params(&x, &u, &tm)) / (2.0 * h);
            let tol = 1e-7 * (1.0 + cols[j].abs().max());
            assert!(
                (cols[j] - fd).abs().max() < tol,
                "df/d{} {} vs {fd}",
                m.param_names()[j],
                cols[j]
            );
        }
        // Wrong output length is an error, not a panic.
        let mut short = vec![SVector::<f64, NX>::zeros(); np - 1];
        assert!(matches!(
            param_jacobian(m, &x, &u, &mut short),
            Err(Error::ParamCount { .. })
        ));
    }
}

fn steering() -> Steering {
    Steering {
        u0: Some(1.9),
        a11: 1.529,
        a12: 0.190,
        a21: -44.970,
        a22: -5.355,
        b1: 1.490,
        b2: -35.586,
    }
}

#[test]
fn jacobians_match_central_differences_for_every_subsystem() {
    let mut rng = Rng(0x5EED_0001);
    check_model(&steering(), &mut rng, 20, [0.5, 0.2, 3.0], [0.3]);
    let d = Diving {
        u0: 2.0,
        c11: -0.5,
        c12: 1.8,
        c13: 0.01,
        c21: 0.2,
        c22: -0.9,
        c23: -0.05,
        d1: -0.1,
        d2: -0.6,
    };
    check_model(&d, &mut rng, 20, [0.2, 0.1, 0.3, 50.0], [0.3]);
    let s = Speed {
        X_u: -0.02,
        X_uu: -0.04,
        T_nn: 0.015,
    };
    check_model(&s, &mut rng, 20, [2.0], [10.0]);
    for axis in Axis::ALL {
        let dof = Dof {
            axis,
            m: 35.39,
            d1: 1.53,
            d2: 73.91,
            g: 0.3,
        };
        check_model(&dof, &mut rng, 5, [0.5], [20.0]);
    }
    let lat = FinLateral {
        a1: -0.9497,
        b1: 0.0355,
        b2: -0.0355,
        b3: 0.0355,
        b4: -0.0355,
    };
    check_model(&lat, &mut rng, 10, [0.1, 3.0], [0.35; 4]);
    let lon = FinLongitudinal {
        u0: 1.6,
        c1: -0.9093,
        c2: -0.0094,
        d1: -0.344,
        d2: 0.344,
        d3: 0.344,
        d4: -0.344,
    };
    check_model(&lon, &mut rng, 10, [0.1, 0.3, 5.0], [0.35; 4]);
}

/// For the linear models the dual Jacobian is the coefficient matrix bit for bit, and the
/// parameter sensitivities are the regressors (`df/da11 = [v 0 0]`).
#[test]
fn linear_model_jacobians_are_exact() {
    let s = steering();
    let x = SVector::from([0.3, -0.02, 1.0]);
    let u = SVector::from([0.1]);
    let (a, b) = jacobians(&s, &x, &u);
    let expect = Matrix3::new(s.a11, s.a12, 0.0, s.a21, s.a22, 0.0, 0.0, 1.0, 0.0);
    assert_eq!(a, expect);
    assert_eq!(b, Vector3::new(s.b1, s.b2, 0.0));
    let mut cols = [SVector::<f64, 3>::zeros(); 6];
    param_jacobian(&s, &x, &u, &mut cols).unwrap();
    let (v, r, dr) = (x[0], x[1], u[0]);
    let expect = [
        [v, 0.0, 0.0],
        [r, 0.0, 0.0],
        [0.0, v, 0.0],
        [0.0, r, 0.0],
        [dr, 0.0, 0.0],
        [0.0, dr, 0.0],
    ];
    for (c, e) in cols.iter().zip(expect) {
        assert_eq!(c.as_slice(), &e);
    }
}

/// Seed 000, ch. 10, case 1: linearisation of the decoupled surge DOF of Matsya 2.0 about the
/// surge speeds of Table 12.
///
/// Table 12's first entries 16.31, 31.09, 45.87, 75.43 are `d1 + 2 d2 |u0|` with d1 = 1.53 and
/// d2 = 73.9 N s^2/m^2 (eq. 95 prints the slope 147.8 = 2 d2; Table 8's 73.91 would give 45.88
/// and 75.44): the Jacobian of the *damping force*, sign dropped, printed as an "eigenvalue".
/// The true eigenvalue of the linearised DOF `m du' = -(d1 + 2 d2 |u0|) du` divides by the
/// surge mass: m = 23 kg (Table 2) + 12.39 kg (added mass X_udot, Table 3) = 35.39 kg, so
/// -0.4609 ... -2.1314 1/s (time constants 2.17 to 0.47 s). The other entries of Table 12
/// (34.34, 18.07, 4.5, 4.06, 1.02) are likewise the linear damping of sway, heave, roll,
/// pitch, yaw, not eigenvalues.
///
/// Two inconsistencies of the seed: Table 8 gives the linear surge term as 10.53, but Table 12
/// needs 1.53 (Fig. 10 prints "-1.153"); and Table 14 (heave) grows as 18.07 + 2 * 29.2 w0,
/// i.e. with the *sway* quadratic term 29.2 in place of the heave one, 73.75.
///
/// Tolerance: Table 12 is printed to 2 decimals (0.005); the dual Jacobian is exact for the
/// polynomial DOF (1e-12).
#[test]
fn matsya_surge_linearisation_true_eigenvalues() {
    let m = 23.0 + 12.39;
    let surge = Dof {
        axis: Axis::Surge,
        m,
        d1: 1.53,
        d2: 73.9,
        g: 0.0,
    };
    let table12 = [(0.1, 16.31), (0.2, 31.09), (0.3, 45.87), (0.5, 75.43)];
    let mut measured = Vec::new();
    for (u0, printed) in table12 {
        let tau = surge.steady_tau(u0);
        let (a, b) = jacobians(&surge, &SVector::from([u0]), &SVector::from([tau]));
        let lambda = a[(0, 0)];
        assert!((lambda - -(surge.d1 + 2.0 * surge.d2 * u0) / m).abs() < 1e-12);
        assert!((b[(0, 0)] - 1.0 / m).abs() < 1e-15);
        // The seed's number is the damping derivative: -m lambda.
        assert!(
            (-m * lambda - printed).abs() < 0.005,
            "{} vs {printed}",
            -m * lambda
        );
        let mode = modes(&a)[0];
        assert!((mode.time_constant_secs - -1.0 / lambda).abs() < 1e-12);
        assert_eq!(mode.damping_ratio, Some(1.0));
        measured.push(lambda);
    }
    let expect = [-0.460_865, -0.878_497, -1.296_129, -2.131_393];
    for (l, e) in measured.iter().zip(expect) {
        assert!((l - e).abs() < 5e-7, "{l} vs {e}");
    }

    // Table 14 (heave, m = 23 + 20.39 kg): 23.91, 29.75, 35.59 follow the sway quadratic term
    // 29.2; the heave DOF with Table 8's own Z_ww = 73.75 gives 32.82, 47.57, 62.32.
    let heave = |d2| Dof {
        axis: Axis::Heave,
        m: 23.0 + 20.39,
        d1: 18.07,
        d2,
        g: 0.0,
    };
    for (w0, printed) in [(0.1, 23.91), (0.2, 29.75), (0.3, 35.59)] {
        let damping = |d: &Dof| {
            let x = SVector::from([w0]);
            let (a, _) = jacobians(d, &x, &SVector::from([d.steady_tau(w0)]));
            -d.m * a[(0, 0)]
        };
        assert!((damping(&heave(29.2)) - printed).abs() < 0.005);
        assert!((damping(&heave(73.75)) - printed).abs() > 8.0);
    }
}

/// Modes of a damped oscillator `x'' + 2 zeta wn x' + wn^2 x = 0` report `wn`, `zeta` and the
/// envelope time constant `1 / (zeta wn)` (1e-12: the 2x2 closed form), and an unstable and a
/// zero eigenvalue are classified as such.
#[test]
fn modes_report_frequency_damping_and_time_constant() {
    let (wn, zeta) = (2.5, 0.3);
    let a = Matrix2::new(0.0, 1.0, -wn * wn, -2.0 * zeta * wn);
    let m = modes(&a);
    for mode in m {
        assert!((mode.natural_frequency_rad_s - wn).abs() < 1e-12);
        assert!((mode.damping_ratio.unwrap() - zeta).abs() < 1e-12);
        assert!((mode.time_constant_secs - 1.0 / (zeta * wn)).abs() < 1e-12);
        assert!(mode.is_stable());
    }
    assert!(m[0].eigenvalue.im < 0.0 && m[1].eigenvalue.im > 0.0);
    assert!((m[1].eigenvalue.im - wn * (1.0 - zeta * zeta).sqrt()).abs() < 1e-12);

    let u = Mode::from_eigenvalue(Complex::new(0.5, 0.0), 1e-12);
    assert_eq!(u.damping_ratio, Some(-1.0));
    assert_eq!(u.time_constant_secs, -2.0);
    assert!(!u.is_stable() && !u.is_integrator());

    // Steering: psi integrates r; its zero eigenvalue is found as an integrator.
    let (a, _) = jacobians(&steering(), &SVector::zeros(), &SVector::zeros());
    let m = modes(&a);
    assert!(m[0].is_integrator());
    assert_eq!(m[0].time_constant_secs, f64::INFINITY);
    assert!(m[1..].iter().all(Mode::is_stable));
}

/// Faddeev-LeVerrier transfer functions equal `(sI - A)^-1 b` at test frequencies, for a 4x4
/// diving model (complex s; 1e-12 relative: a 4x4 solve).
#[test]
fn transfer_functions_match_the_resolvent() {
    let d = Diving {
        u0: 2.0,
        c11: -0.5,
        c12: 1.8,
        c13: 0.01,
        c21: 0.2,
        c22: -0.9,
        c23: -0.05,
        d1: -0.1,
        d2: -0.6,
    };
    let (a, b) = jacobians(&d, &SVector::zeros(), &SVector::zeros());
    let b = b.column(0).into_owned();
    let (den, num) = transfer_functions(&a, &b);
    for s in [
        Complex::new(0.0, 0.3),
        Complex::new(-0.2, 1.7),
        Complex::new(2.0, 0.0),
    ] {
        let poly = |c: &[f64]| c.iter().fold(Complex::new(0.0, 0.0), |acc, &k| acc * s + k);
        let mut dc = vec![1.0];
        dc.extend(den.iter());
        let den_s = poly(&dc);
        let ac = a.map(|v| Complex::new(v, 0.0));
        let si = SMatrix::<Complex<f64>, 4, 4>::identity() * s;
        let g = (si - ac)
            .lu()
            .solve(&b.map(|v| Complex::new(v, 0.0)))
            .unwrap();
        for i in 0..4 {
            let row: Vec<f64> = num.row(i).iter().copied().collect();
            let gi = poly(&row) / den_s;
            assert!(
                (gi - g[i]).norm() < 1e-12 * (1.0 + g[i].norm()),
                "{gi} vs {}",
                g[i]
            );
        }
    }
}

fn remus() -> auv_core::vehicle::Vehicle {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/vehicles/remus100.toml");
    let text = std::fs::read_to_string(path).expect("read vehicles/remus100.toml");
    let p: auv_core::vehicle::VehicleParams = toml::from_str(&text).expect("parse");
    auv_core::vehicle::Vehicle::new(&p).expect("valid vehicle")
}

/// The 6-DOF REMUS 100 (20 states, 8 inputs): dual Jacobians against central differences at
/// random states, without and with an ocean current.
///
/// The points keep every non-smooth term away from its kink (the model is smooth there):
/// surge 1-2 m/s, `|v| > |r| L/2` and `|w| > |q| L/2` so no cross-flow strip changes sign,
/// propeller forward and inside its limit, fins and commands inside their limits. Step
/// `h = 1e-6 max(1, |x_j|)`: truncation `h^2 |f'''|` ~ 1e-12, rounding `eps |f| / h` ~ 1e-9
/// for rows up to 10 (the 0.1 s fin lags); tolerance 1e-6 relative to the largest entry.
#[test]
fn vehicle_jacobians_match_central_differences() {
    use auv_core::vehicle::{Current, idx};
    let mut rng = Rng(0x5EED_0006);
    for current in [Current::NONE, Current::horizontal(0.3, 0.7)] {
        let veh = remus().with_current(current);
        for _ in 0..10 {
            let mut x = SVector::<f64, 20>::zeros();
            for i in 0..3 {
                x[i] = rng.sym(50.0);
            }
            x[idx::PHI] = rng.sym(0.3);
            x[idx::THETA] = rng.sym(0.3);
            x[idx::PSI] = rng.sym(3.0);
            x[idx::U] = 1.0 + rng.next_f64();
            x[idx::V] = 0.1 + 0.1 * rng.next_f64();
            x[idx::W] = -(0.1 + 0.1 * rng.next_f64());
            x[idx::P] = rng.sym(0.2);
            x[idx::Q] = rng.sym(0.1);
            x[idx::R] = rng.sym(0.1);
            x[idx::ACT] = 10.0 + 10.0 * rng.next_f64();
            x[idx::ACT + 1] = rng.sym(0.2);
            x[idx::ACT + 2] = rng.sym(0.2);
            let u = SVector::<f64, 8>::from_fn(|i, _| match i {
                0 => 10.0 + 10.0 * rng.next_f64(),
                1 | 2 => rng.sym(0.2),
                _ => 0.0,
            });
            let (a, b) = jacobians(&veh, &x, &u);
            let (fa, fb) = central(&veh, &x, &u, 1e-6);
            let scale = 1.0 + a.abs().max().max(b.abs().max());
            let (ea, eb) = ((a - fa).abs().max(), (b - fb).abs().max());
            assert!(ea < 1e-6 * scale, "A error {ea} (scale {scale})");
            assert!(eb < 1e-6 * scale, "B error {eb} (scale {scale})");
        }
    }
}

/// Modes of REMUS 100 linearised at its straight trim at 1.5 m/s.
///
/// Nine zero eigenvalues: x, y, z and psi do not act on the dynamics (no current), and the
/// five unused actuator slots have no dynamics. The actuator lags give -1 (propeller, 1 s)
/// and -10 twice (fins, 0.1 s) exactly. The roll mode is the one the vehicle file builds
/// its roll damping for, `D44 = 2 zeta w M44` with `zeta = 0.3` and `w = sqrt(W BG_z /
/// M44)`. The sway-roll inertia coupling `M24 = -m z_g` lowers the effective roll inertia to
/// about `M44 - M24^2 / M22` (4 % less), which raises wn by about 2 % (measured 6.336 against
/// 6.207 rad/s, zeta 0.306): tolerance 5 %.
#[test]
fn remus_trim_modes() {
    let v = remus();
    let tr = auv_core::trim::trim_straight(&v, 1.5).unwrap();
    let (a, _) = jacobians(&v, &tr.x, &tr.u);
    let m = modes(&a);
    assert_eq!(m.iter().filter(|m| m.is_integrator()).count(), 9);
    assert!(m.iter().filter(|m| !m.is_integrator()).all(Mode::is_stable));
    let real = |target: f64| {
        m.iter()
            .filter(|m| m.eigenvalue.im == 0.0 && (m.eigenvalue.re - target).abs() < 1e-6)
            .count()
    };
    assert_eq!(real(-10.0), 2);
    assert!(real(-1.0) >= 1);
    let roll = m
        .iter()
        .filter(|m| m.eigenvalue.im > 0.0)
        .max_by(|p, q| {
            p.natural_frequency_rad_s
                .total_cmp(&q.natural_frequency_rad_s)
        })
        .unwrap();
    let m44 = v.mass_matrix()[3][3];
    let r = v.restoring();
    let w_roll = (r.weight_n * (r.r_g[2] - r.r_b[2]) / m44).sqrt();
    eprintln!("roll mode {roll:?}, uncoupled wn {w_roll}");
    assert!((roll.natural_frequency_rad_s / w_roll - 1.0).abs() < 0.05);
    assert!((roll.damping_ratio.unwrap() / 0.3 - 1.0).abs() < 0.05);
}

/// A NaN in `A` gives NaN modes at once (nalgebra's own `complex_eigenvalues` iterates
/// forever on it).
#[test]
fn modes_of_a_matrix_with_a_nan_are_nan_not_a_hang() {
    let mut a = SMatrix::<f64, 4, 4>::from_fn(|i, j| if i == j { -1.0 - i as f64 } else { 0.1 });
    let finite = modes(&a);
    assert!(finite.iter().all(|m| m.eigenvalue.re < 0.0));
    a[(1, 2)] = f64::NAN;
    let m = modes(&a);
    assert!(m.iter().all(|m| m.eigenvalue.re.is_nan()));
}
