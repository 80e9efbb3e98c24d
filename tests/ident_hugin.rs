//! The HUGIN start (seed 001 sec. V): FIR -> ARX -> discrete state space -> inverse sampling
//! -> C = I; then Gauss-Newton from it. Also the seed's own numbers: eq. 28 is eq. 29's
//! continuous-time transfer function (printed as if in z), and read in z it has no real
//! logarithm, which the inverse sampling refuses.

use auv_ident::Error;
use auv_ident::hugin::{HuginParams, hugin_start};
use auv_ident::linalg::d2c_zoh;
use auv_ident::models::NamedModel;
use auv_ident::oe::{self, OeParams};
use auv_ident::test_models::{reference_steering, steering_experiment};
use nalgebra::DMatrix;

#[test]
fn hugin_start_is_close_and_gauss_newton_improves_on_it() {
    let truth = reference_steering();
    let tp = truth.params();
    let exp = steering_experiment(&truth, 1200, 0.1, [0.01, 0.005, 0.005], 5).unwrap();
    let data = std::slice::from_ref(&exp);
    let h = hugin_start(data, &["v", "r"], "delta_r", &HuginParams::default()).unwrap();
    assert!(
        (h.dt_secs - 0.1).abs() < 0.01,
        "median interval {}",
        h.dt_secs
    );
    let start = h.steering_params().unwrap();
    // The black-box route alone: every lumped coefficient within 15% of the truth (it
    // carries the resampling of jittered data and the FIR truncation).
    for j in 0..6 {
        let rel = (start[j] - tp[j]).abs() / tp[j].abs();
        assert!(
            rel < 0.15,
            "param {j}: start {} truth {} ({rel})",
            start[j],
            tp[j]
        );
    }
    // Gauss-Newton from there: a lower cost (marginally, as in seed 001 Table III, because
    // the start is already good at the data's own sampling) and the truth within 3
    // standard errors.
    let model = NamedModel::by_name("steering", data, Some(1.5)).unwrap();
    let rep = oe::fit(&model, data, &start, OeParams::default()).unwrap();
    let c0 = rep.iterations[0].cost;
    assert!(rep.cost < c0, "start cost {c0}, final {}", rep.cost);
    for j in 0..6 {
        assert!(
            (rep.params[j] - tp[j]).abs() < 3.0 * rep.std_errors[j],
            "{}",
            rep.param_names[j]
        );
    }
    // Like seed 001 Table III: a handful of iterations.
    assert!(
        rep.iterations.len() <= 12,
        "{} iterations",
        rep.iterations.len()
    );
}

/// Resampled three times coarser than the data (0.3 s) the start is still usable (within
/// 25%) but biased: the interval means of the rudder only approximate the zero-order hold
/// when steps fall between grid points. (At the seed's 1 Hz this vehicle's fast mode,
/// e^(-1.88) = 0.15 per sample, is too close to zero for ARX(2,2,1) to resolve.) Here
/// Gauss-Newton clearly improves on the start: the cost drops and the estimate moves from
/// many standard errors off to within three.
#[test]
fn hugin_start_resampled_coarser_and_refined() {
    let truth = reference_steering();
    let tp = truth.params();
    let exp = steering_experiment(&truth, 1500, 0.1, [0.01, 0.005, 0.005], 6).unwrap();
    let p = HuginParams {
        dt_secs: Some(0.3),
        fir_order: Some(50),
        ..HuginParams::default()
    };
    let start = hugin_start(std::slice::from_ref(&exp), &["v", "r"], "delta_r", &p)
        .unwrap()
        .steering_params()
        .unwrap();
    for j in 0..6 {
        let rel = (start[j] - tp[j]).abs() / tp[j].abs();
        assert!(rel < 0.25, "param {j}: start {} truth {}", start[j], tp[j]);
    }
    let data = std::slice::from_ref(&exp);
    let model = NamedModel::by_name("steering", data, Some(1.5)).unwrap();
    let rep = oe::fit(&model, data, &start, OeParams::default()).unwrap();
    let z2 = |p: &[f64]| -> f64 {
        (0..6)
            .map(|j| ((p[j] - tp[j]) / rep.std_errors[j]).powi(2))
            .sum()
    };
    assert!(
        rep.cost < 0.8 * rep.iterations[0].cost,
        "{} -> {}",
        rep.iterations[0].cost,
        rep.cost
    );
    assert!(
        z2(&start) > 15.0 && z2(&rep.params) < 0.2 * z2(&start),
        "{} -> {}",
        z2(&start),
        z2(&rep.params)
    );
    for j in 0..6 {
        assert!(
            (rep.params[j] - tp[j]).abs() < 3.0 * rep.std_errors[j],
            "{}",
            rep.param_names[j]
        );
    }
}

/// Seed 001 eq. 29 (continuous, C = I) has the transfer functions
/// `(b1 s + a12 b2 - a22 b1) / (s^2 - tr(A) s + det A)` and `(b2 s + a21 b1 - a11 b2) / ...`:
/// these are eq. 28's polynomials to the printed three digits (1%), so eq. 28 is in s, not z.
#[test]
fn seed_eq_28_is_the_continuous_transfer_function_of_eq_29() {
    let (a11, a12, a21, a22, b1, b2) = (1.555, 0.187, -44.925, -5.183, 1.476, -35.475);
    let tr = a11 + a22;
    let det = a11 * a22 - a12 * a21;
    let close = |x: f64, printed: f64| (x - printed).abs() <= 0.01 * printed.abs() + 0.005;
    assert!(
        close(-tr, 3.63) && close(det, 0.338),
        "den s^2 + {} s + {}",
        -tr,
        det
    );
    assert!(close(b1, 1.48) && close(a12 * b2 - a22 * b1, 1.02));
    assert!(close(b2, -35.5) && close(a21 * b1 - a11 * b2, -11.2));
}

/// Read in z, eq. 28's denominator `z^2 + 3.63 z + 0.338` has poles at -0.096 and -3.53: on
/// the negative real axis, so no continuous model samples to it, and inverse sampling
/// refuses with the offending eigenvalue.
#[test]
fn inverse_sampling_refuses_negative_real_poles() {
    let ad = DMatrix::from_row_slice(2, 2, &[-3.63, -0.338, 1.0, 0.0]);
    let bd = DMatrix::from_row_slice(2, 1, &[1.0, 0.0]);
    let err = d2c_zoh(&ad, &bd, 1.0).unwrap_err();
    match &err {
        Error::NoRealLogarithm { re, im } => {
            assert_eq!(*im, 0.0);
            let poles = [-0.0954, -3.5346];
            assert!(poles.iter().any(|p| (re - p).abs() < 1e-3), "{re}");
        }
        e => panic!("{e}"),
    }
    assert!(err.to_string().contains("negative real axis"));
}

#[test]
fn hugin_needs_as_many_outputs_as_states_and_an_exciting_input() {
    let truth = reference_steering();
    let mut exp = steering_experiment(&truth, 300, 0.1, [0.01, 0.005, 0.005], 7).unwrap();
    let e = hugin_start(
        std::slice::from_ref(&exp),
        &["r"],
        "delta_r",
        &HuginParams::default(),
    )
    .unwrap_err();
    assert!(
        matches!(
            e,
            Error::DimensionMismatch {
                expected: 2,
                got: 1,
                ..
            }
        ),
        "{e}"
    );
    exp.insert("delta_r", vec![0.1; 300]).unwrap();
    let e = hugin_start(
        std::slice::from_ref(&exp),
        &["v", "r"],
        "delta_r",
        &HuginParams::default(),
    )
    .unwrap_err();
    assert!(e.to_string().starts_with("delta_r is constant"), "{e}");
}

/// nalgebra's `svd()` and `complex_eigenvalues()` iterate until convergence, which a matrix
/// with a NaN never reaches: a REMUS 100 candidate fit (actuator lag on the stern plane after
/// a fin asymmetry) hung in the rank check for more than 15 minutes. The bounded versions
/// refuse the matrix at once, naming the decomposition and the reason.
#[test]
fn decompositions_of_a_matrix_with_a_nan_are_refused_not_iterated_forever() {
    use auv_ident::linalg::{eigenvalues, svd};
    let mut m = DMatrix::<f64>::from_fn(12, 12, |i, j| 1.0 / (1.0 + i as f64 + j as f64));
    m[(3, 7)] = f64::NAN;
    let e = svd(&m, false, true).expect_err("a NaN entry is refused");
    assert!(
        matches!(
            e,
            Error::Decomposition {
                rows: 12,
                cols: 12,
                ..
            }
        ),
        "{e}"
    );
    assert!(e.to_string().contains("non-finite"), "{e}");
    m[(3, 7)] = f64::INFINITY;
    assert!(eigenvalues(&m).is_err());
    // Finite matrices decompose as before: the Hilbert-like matrix's singular values and the
    // eigenvalues of a rotation generator (+-i), to round-off.
    m[(3, 7)] = m[(7, 3)];
    let s = svd(&m, false, false).unwrap().singular_values;
    let ref_s = m.clone().svd(false, false).singular_values;
    assert!((s - ref_s).amax() <= 1e-14);
    let r = DMatrix::from_row_slice(2, 2, &[0.0, -1.0, 1.0, 0.0]);
    let ev = eigenvalues(&r).unwrap();
    assert!(
        ev.iter()
            .all(|l| l.re.abs() < 1e-15 && (l.im.abs() - 1.0).abs() < 1e-15)
    );
}
