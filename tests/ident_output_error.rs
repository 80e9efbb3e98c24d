//! Output error on steering data simulated by auv-core (known parameters, Gaussian noise,
//! jittered sampling, seeded): recovery within the intervals, honest intervals over many
//! seeds, a fit at the noise limit, several experiments jointly, missing samples, bounds,
//! exact sensitivities against finite differences, and the constant-input diagnosis.

use auv_core::models::Steering;
use auv_ident::Error;
use auv_ident::models::NamedModel;
use auv_ident::oe::{self, OeParams, TerminationReason, Weights};
use auv_ident::sim::{self, Direction};
use auv_ident::test_models::{reference_steering, steering_experiment};
use auv_ident::validate;

/// Noise of the simulated measurements: v 0.01 m/s, r 0.005 rad/s, psi 0.005 rad (about 3%
/// of the signals' spread).
const SIGMA: [f64; 3] = [0.01, 0.005, 0.005];

fn steering_model(exps: &[auv_ident::data::Experiment]) -> NamedModel {
    NamedModel::by_name("steering", exps, Some(1.5)).unwrap()
}

fn perturbed(truth: &Steering, factor: f64) -> Vec<f64> {
    truth.params().iter().map(|v| v * factor).collect()
}

#[test]
fn steering_recovered_within_intervals_at_the_noise_limit() {
    let truth = reference_steering();
    let exp = steering_experiment(&truth, 1200, 0.1, SIGMA, 11).unwrap();
    let valid = steering_experiment(&truth, 600, 0.1, SIGMA, 12).unwrap();
    let model = steering_model(std::slice::from_ref(&exp));
    let rep = oe::fit(
        &model,
        std::slice::from_ref(&exp),
        &perturbed(&truth, 1.3),
        OeParams::default(),
    )
    .unwrap();
    assert!(matches!(
        rep.termination,
        TerminationReason::CostConverged
            | TerminationReason::StepConverged
            | TerminationReason::GradientConverged
    ));
    // A single seed: every parameter within 3 standard errors (99.7% each); the 95% honesty
    // of the intervals is the coverage test below.
    for (j, name) in rep.param_names.iter().enumerate() {
        let err = rep.params[j] - truth.params()[j];
        assert!(
            err.abs() < 3.0 * rep.std_errors[j],
            "{name}: error {err}, se {}",
            rep.std_errors[j]
        );
        // And the intervals are informative: a few percent of the value.
        assert!(rep.std_errors[j] < 0.1 * truth.params()[j].abs(), "{name}");
    }
    // The weights match the noise: s^2 = cost / (m - n) near 1 (sampling error ~ sqrt(2/m)).
    assert!(
        (rep.noise_scale - 1.0).abs() < 0.1,
        "s^2 = {}",
        rep.noise_scale
    );
    for (c, s) in rep.noise_std.iter().enumerate() {
        assert!((s / SIGMA[c] - 1.0).abs() < 0.1, "channel {c}: noise {s}");
    }
    // On held-out data the fit equals that of the true parameters to 0.3 points: the model
    // error is below the noise.
    let v = validate::validate(
        &model,
        std::slice::from_ref(&valid),
        &rep.params,
        None,
        &sim::default_step_control(),
    )
    .unwrap();
    let vt = validate::validate(
        &model,
        std::slice::from_ref(&valid),
        &truth.params(),
        None,
        &sim::default_step_control(),
    )
    .unwrap();
    for (a, b) in v.channels.iter().zip(&vt.channels) {
        assert!(
            a.fit_percent > b.fit_percent - 0.3,
            "{}: {} vs {}",
            a.channel,
            a.fit_percent,
            b.fit_percent
        );
        assert!(a.fit_percent > 85.0, "{}: {}", a.channel, a.fit_percent);
    }
}

/// The 95% intervals are honest: over 40 seeds (six parameters each, 240 intervals) the
/// coverage is 95% up to sampling error (binomial sd 1.4%): we require 89%..99% overall and
/// at least 33 of 40 per parameter (38 expected, 33 is 3.6 sd below).
#[test]
fn interval_coverage_over_40_seeds() {
    let truth = reference_steering();
    let tp = truth.params();
    let mut hits = [0usize; 6];
    let seeds = 40;
    for seed in 0..seeds {
        let exp = steering_experiment(&truth, 400, 0.1, SIGMA, 1000 + seed).unwrap();
        let model = steering_model(std::slice::from_ref(&exp));
        let rep = oe::fit(
            &model,
            std::slice::from_ref(&exp),
            &perturbed(&truth, 1.1),
            OeParams::default(),
        )
        .unwrap();
        for j in 0..6 {
            let (lo, hi) = rep.ci95[j];
            if lo <= tp[j] && tp[j] <= hi {
                hits[j] += 1;
            }
        }
    }
    let total: usize = hits.iter().sum();
    let coverage = total as f64 / (6 * seeds) as f64;
    eprintln!("coverage per parameter {hits:?}, overall {coverage:.3}");
    assert!(
        (0.89..=0.99).contains(&coverage),
        "coverage {coverage}, {hits:?}"
    );
    assert!(hits.iter().all(|&h| h >= 33), "{hits:?}");
}

#[test]
fn several_experiments_fit_jointly() {
    let truth = reference_steering();
    let exps: Vec<_> = (0..3)
        .map(|k| steering_experiment(&truth, 400, 0.1, SIGMA, 50 + k).unwrap())
        .collect();
    let model = steering_model(&exps);
    let joint = oe::fit(&model, &exps, &perturbed(&truth, 1.2), OeParams::default()).unwrap();
    let single = oe::fit(
        &model,
        &exps[..1],
        &perturbed(&truth, 1.2),
        OeParams::default(),
    )
    .unwrap();
    // Each experiment has its own estimated initial state.
    assert_eq!(joint.initial_states.len(), 3);
    assert_eq!(joint.n_unknowns, 6 + 3 * 3);
    for j in 0..6 {
        let err = joint.params[j] - truth.params()[j];
        assert!(
            err.abs() < 3.0 * joint.std_errors[j],
            "{}",
            joint.param_names[j]
        );
        // Three times the data: standard errors shrink by about sqrt(3) = 1.73 (1.3..2.3
        // allows for the different excitation of the three manoeuvres).
        let ratio = single.std_errors[j] / joint.std_errors[j];
        assert!(
            (1.3..2.3).contains(&ratio),
            "{}: ratio {ratio}",
            joint.param_names[j]
        );
    }
}

#[test]
fn missing_samples_and_missing_channels() {
    let truth = reference_steering();
    let mut exp = steering_experiment(&truth, 800, 0.1, SIGMA, 21).unwrap();
    // Drop every 7th r sample and every 11th v sample, and the whole psi channel.
    let t = exp.t().to_vec();
    let mut r = exp.channel("r").unwrap().to_vec();
    let mut v = exp.channel("v").unwrap().to_vec();
    for k in (0..t.len()).step_by(7) {
        r[k] = f64::NAN;
    }
    for k in (3..t.len()).step_by(11) {
        v[k] = f64::NAN;
    }
    exp.insert("r", r).unwrap();
    exp.insert("v", v).unwrap();
    let mut e2 = auv_ident::data::Experiment::new("no psi", t).unwrap();
    for c in ["v", "r", "delta_r"] {
        e2.insert(c, exp.channel(c).unwrap().to_vec()).unwrap();
    }
    let model = steering_model(std::slice::from_ref(&e2));
    let rep = oe::fit(
        &model,
        std::slice::from_ref(&e2),
        &perturbed(&truth, 1.2),
        OeParams::default(),
    )
    .unwrap();
    let expected = 800 - 800_usize.div_ceil(7) + 800 - (800 - 3_usize).div_ceil(11);
    assert_eq!(rep.n_residuals, expected);
    for j in 0..6 {
        let err = rep.params[j] - truth.params()[j];
        assert!(
            err.abs() < 3.0 * rep.std_errors[j],
            "{}",
            rep.param_names[j]
        );
    }
}

#[test]
fn bounds_hold_and_fixed_parameters_stay() {
    let truth = reference_steering();
    let exp = steering_experiment(&truth, 600, 0.1, SIGMA, 31).unwrap();
    // b1 bounded below its true value 0.3: the fit ends on the bound.
    let model = match steering_model(std::slice::from_ref(&exp)) {
        NamedModel::Steering(m) => m.with_bounds("b1", -1.0, 0.2).unwrap(),
        _ => unreachable!(),
    };
    let rep = oe::fit(
        &model,
        std::slice::from_ref(&exp),
        &perturbed(&truth, 0.5),
        OeParams::default(),
    )
    .unwrap();
    assert_eq!(rep.param("b1"), Some(0.2));
    // ... and is reported as set by the bound, not by the data.
    assert_eq!(rep.at_bound, ["b1"]);
    // Fixing a22 at a wrong value keeps it there and reports no standard error for it.
    let model = steering_model(std::slice::from_ref(&exp));
    let mut start = truth.params().to_vec();
    start[3] = -1.4;
    let params = OeParams {
        fixed: vec!["a22".into()],
        ..OeParams::default()
    };
    let rep = oe::fit(&model, std::slice::from_ref(&exp), &start, params).unwrap();
    assert_eq!(rep.param("a22"), Some(-1.4));
    assert_eq!(rep.std_error("a22"), Some(0.0));
    assert!(!rep.free[3] && rep.covariance.nrows() == 5);
    // No bound was reached (a fixed parameter is not "at a bound").
    assert!(rep.at_bound.is_empty(), "{:?}", rep.at_bound);
}

/// Exact sensitivities (forward sensitivity equations on dual numbers) against central
/// differences of the simulated outputs: agreement to 1e-5 relative (the differences carry
/// O(h^2) = 1e-8 truncation and the 1e-10 integration tolerance divided by h).
#[test]
fn sensitivities_match_central_differences() {
    let truth = reference_steering();
    let exp = steering_experiment(&truth, 300, 0.1, SIGMA, 41).unwrap();
    let model = steering_model(std::slice::from_ref(&exp));
    let p = truth.params();
    let x0 = [0.02, -0.01, 0.1];
    let tight = auv_core::integrate::StepControl {
        rtol: 1e-11,
        atol: 1e-13,
        ..Default::default()
    };
    let dirs: Vec<Direction> = (0..6)
        .map(Direction::Param)
        .chain([Direction::InitialState(1)])
        .collect();
    let s = sim::simulate(&model, &exp, &p, &x0, &dirs, &tight).unwrap();
    let h = 1e-5;
    for (d, dir) in dirs.iter().enumerate() {
        let (mut pp, mut pm, mut xp, mut xm) = (p.to_vec(), p.to_vec(), x0, x0);
        match *dir {
            Direction::Param(j) => {
                pp[j] += h;
                pm[j] -= h;
            }
            Direction::InitialState(i) => {
                xp[i] += h;
                xm[i] -= h;
            }
        }
        let a = sim::simulate(&model, &exp, &pp, &xp, &[], &tight).unwrap();
        let b = sim::simulate(&model, &exp, &pm, &xm, &[], &tight).unwrap();
        let mut worst: f64 = 0.0;
        let mut scale: f64 = 0.0;
        for k in 0..exp.len() {
            for c in 0..3 {
                let fd = (a.y[k * 3 + c] - b.y[k * 3 + c]) / (2.0 * h);
                worst = worst.max((fd - s.sensitivity(k, c, d)).abs());
                scale = scale.max(fd.abs());
            }
        }
        assert!(
            worst < 1e-5 * scale.max(1e-3),
            "direction {dir:?}: {worst} of {scale}"
        );
    }
}

#[test]
fn constant_rudder_is_diagnosed() {
    let truth = reference_steering();
    let mut exp = steering_experiment(&truth, 300, 0.1, SIGMA, 61).unwrap();
    exp.insert("delta_r", vec![0.05; 300]).unwrap();
    let model = steering_model(std::slice::from_ref(&exp));
    let err = oe::fit(
        &model,
        std::slice::from_ref(&exp),
        &truth.params(),
        OeParams::default(),
    )
    .unwrap_err();
    assert_eq!(
        err.to_string(),
        "delta_r is constant; b1, b2 are not identifiable"
    );
    assert!(matches!(err, Error::ConstantInput { .. }));
}

#[test]
fn uniform_and_given_weights() {
    let truth = reference_steering();
    let exp = steering_experiment(&truth, 600, 0.1, SIGMA, 71).unwrap();
    let model = steering_model(std::slice::from_ref(&exp));
    let given = OeParams {
        weights: Weights::NoiseStd(vec![
            ("v".into(), 0.01),
            ("r".into(), 0.005),
            ("psi".into(), 0.005),
        ]),
        ..OeParams::default()
    };
    let a = oe::fit(
        &model,
        std::slice::from_ref(&exp),
        &perturbed(&truth, 1.2),
        given,
    )
    .unwrap();
    let b = oe::fit(
        &model,
        std::slice::from_ref(&exp),
        &perturbed(&truth, 1.2),
        OeParams::default(),
    )
    .unwrap();
    // Given the true noise levels, the estimate equals the reweighted automatic one closely
    // (the weights differ only by the noise estimates' sampling error, a few percent).
    for j in 0..6 {
        assert!(
            (a.params[j] - b.params[j]).abs() < 0.3 * a.std_errors[j],
            "{}",
            a.param_names[j]
        );
    }
    assert!((a.noise_scale - 1.0).abs() < 0.15);
    // Uniform weights (seed 001 eq. 26): the cost is the plain sum of squares.
    let u = OeParams {
        weights: Weights::Uniform,
        ..OeParams::default()
    };
    let c = oe::fit(
        &model,
        std::slice::from_ref(&exp),
        &perturbed(&truth, 1.2),
        u,
    )
    .unwrap();
    let expected = 600.0 * (SIGMA[0].powi(2) + SIGMA[1].powi(2) + SIGMA[2].powi(2));
    assert!(
        (c.cost / expected - 1.0).abs() < 0.15,
        "{} vs {expected}",
        c.cost
    );
}

/// The step size is controlled on the state alone (`StepControl::error_dims`), so a
/// simulation with sensitivities takes the same steps as one without: the outputs agree to
/// rounding (1e-12 relative), which lets output error try steps cost-only and compute the
/// sensitivities only at an accepted one. The work differs by the number of directions.
#[test]
fn sensitivities_do_not_change_the_simulated_outputs() {
    let truth = reference_steering();
    let exp = steering_experiment(&truth, 600, 0.1, SIGMA, 21).unwrap();
    let model = steering_model(std::slice::from_ref(&exp));
    let p = perturbed(&truth, 1.1);
    let x0 = sim::initial_state(&model, &exp, &p);
    let control = sim::default_step_control();
    let plain = sim::simulate(&model, &exp, &p, &x0, &[], &control).unwrap();
    let dirs: Vec<Direction> = (0..p.len())
        .map(Direction::Param)
        .chain((0..3).map(Direction::InitialState))
        .collect();
    let sens = sim::simulate(&model, &exp, &p, &x0, &dirs, &control).unwrap();
    let scale = plain.y.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for (a, b) in plain.y.iter().zip(&sens.y) {
        assert!((a - b).abs() <= 1e-12 * scale, "{a} vs {b}");
    }
    // Same steps: the augmented system's evaluations equal the plain one's.
    assert_eq!(plain.rhs_evals, sens.rhs_evals);
}

/// The fit stops before simulating a step that the Gauss-Newton model predicts cannot lower
/// the cost by the tolerance (`|Q^T r|^2 < cost_tolerance * cost`). Checked against what such
/// a step does: restarted from the final parameters with no cost tolerance and one iteration
/// allowed, the fit takes that step, and it lowers the cost by less than the tolerance. The
/// iteration table's last recorded decrease is itself above the tolerance (the stop came from
/// the prediction, one simulation earlier than a test on the decrease made).
#[test]
fn the_fit_stops_when_the_predicted_decrease_is_below_the_tolerance() {
    let truth = reference_steering();
    let exp = steering_experiment(&truth, 300, 0.1, [0.01, 0.005, -1.0], 5).unwrap();
    let model = steering_model(std::slice::from_ref(&exp));
    let tol = 1e-10;
    let params = OeParams {
        weights: Weights::Uniform,
        estimate_initial_state: false,
        cost_tolerance: tol,
        ..OeParams::default()
    };
    let rep = oe::fit(
        &model,
        std::slice::from_ref(&exp),
        &perturbed(&truth, 1.1),
        params.clone(),
    )
    .unwrap();
    assert_eq!(rep.termination, TerminationReason::CostConverged);
    let it = &rep.iterations;
    let last = it.len() - 1;
    let made = (it[last - 1].cost - it[last].cost) / it[last - 1].cost;
    assert!(made >= tol, "last decrease {made:e} below {tol:e}");
    let more = oe::fit(
        &model,
        std::slice::from_ref(&exp),
        &rep.params,
        OeParams {
            cost_tolerance: 0.0,
            gradient_tolerance: 0.0,
            step_tolerance: 0.0,
            max_iterations: 1,
            ..params
        },
    )
    .unwrap();
    assert_eq!(more.iterations.len(), 2, "one step taken");
    let gain = (rep.cost - more.cost) / rep.cost;
    assert!(
        (0.0..tol).contains(&gain),
        "the step the prediction skipped lowers the cost by {gain:e}"
    );
}

/// The sandwich covariance of coloured residuals ([`oe::hac_covariance`]) against the
/// spread of the estimates over 40 noise seeds of one record (600 s at 2 Hz, rudder steps
/// held 3-10 s). With white noise of the weights' level it agrees with the Gauss-Newton
/// covariance; with AR(1) noise of `rho = 0.9` (a correlation time of 5 s, as a model error
/// has) the estimates spread several times more than the Gauss-Newton covariance says, and
/// the sandwich follows them.
#[test]
fn the_sandwich_covariance_follows_the_spread_of_coloured_residuals() {
    let truth = reference_steering();
    let clean = steering_experiment(&truth, 1200, 0.5, [0.0, 0.0, -1.0], 31).unwrap();
    let model = steering_model(std::slice::from_ref(&clean));
    let params = OeParams {
        weights: Weights::NoiseStd(vec![("v".into(), SIGMA[0]), ("r".into(), SIGMA[1])]),
        reweight: false,
        ..OeParams::default()
    };
    // (empirical variance, mean Gauss-Newton variance, mean sandwich variance) per parameter.
    let spread = |rho: f64| -> Vec<(f64, f64, f64)> {
        let seeds = 40;
        let np = truth.params().len();
        let (mut est, mut gn, mut hac) = (vec![Vec::new(); np], vec![0.0; np], vec![0.0; np]);
        for seed in 0..seeds {
            let mut rng = auv_ident::test_models::SplitMix64::new(500 + seed);
            let mut exp = clean.clone();
            for (c, s) in [("v", SIGMA[0]), ("r", SIGMA[1])] {
                let mut e = s * rng.gaussian();
                let noisy: Vec<f64> = clean
                    .channel(c)
                    .unwrap()
                    .iter()
                    .map(|y| {
                        let v = y + e;
                        e = rho * e + (1.0 - rho * rho).sqrt() * s * rng.gaussian();
                        v
                    })
                    .collect();
                exp.insert(c, noisy).unwrap();
            }
            let data = std::slice::from_ref(&exp);
            let rep = oe::fit(&model, data, &truth.params(), params.clone()).unwrap();
            let cov = oe::hac_covariance(&model, data, &rep, params.clone()).unwrap();
            for j in 0..np {
                est[j].push(rep.params[j]);
                gn[j] += rep.covariance[(j, j)] / seeds as f64;
                hac[j] += cov[(j, j)] / seeds as f64;
            }
        }
        (0..np)
            .map(|j| {
                let m = est[j].iter().sum::<f64>() / est[j].len() as f64;
                let v =
                    est[j].iter().map(|x| (x - m).powi(2)).sum::<f64>() / (est[j].len() - 1) as f64;
                (v, gn[j], hac[j])
            })
            .collect()
    };
    // White: measured 0.85-1.03 of the spread (Gauss-Newton 0.89-1.13). An empirical
    // variance over 40 seeds is uncertain by sqrt(2 / 39) = 23 %: 0.5-1.7 is three of that.
    for (v, _, hac) in spread(0.0) {
        assert!(
            (0.5..1.7).contains(&(hac / v)),
            "white: sandwich {:.2} of the spread",
            hac / v
        );
    }
    // AR(1), rho = 0.9: measured Gauss-Newton 0.23-0.44 of the spread, the sandwich 0.57-0.69
    // (the Bartlett kernel's truncation and the estimated residuals keep it short of 1). Each
    // at least 1.4 times the Gauss-Newton variance and half the spread.
    for (v, gn, hac) in spread(0.9) {
        assert!(
            gn / v < 0.5,
            "AR(1): Gauss-Newton {:.2} of the spread",
            gn / v
        );
        assert!(
            hac / v > 0.5 && hac > 1.4 * gn,
            "AR(1): sandwich {:.2}, Gauss-Newton {:.2}",
            hac / v,
            gn / v
        );
    }
}
