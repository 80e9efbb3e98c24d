//! The whole identification by model name (what `auv ident` runs): split, start, output
//! error, validation and the FORMATS.md JSON report, for steering, speed, dof and diving; and
//! the data errors a user sees.

use auv_core::models::{Axis, Diving, Dof, Speed};
use auv_ident::Error;
use auv_ident::data::{CsvOptions, Experiment, parse_csv};
use auv_ident::identify::{IdentOptions, Start, identify};
use auv_ident::test_models::{
    SplitMix64, jittered_times, noisy_experiment, random_steps, reference_steering, simulate_core,
    steering_experiment,
};
use nalgebra::SVector;

#[test]
fn steering_by_name_with_split_and_json_report() {
    let truth = reference_steering();
    let exp = steering_experiment(&truth, 1500, 0.1, [0.01, 0.005, 0.005], 77).unwrap();
    let id = identify(std::slice::from_ref(&exp), None, &IdentOptions::default()).unwrap();
    assert_eq!(id.start_method, "hugin");
    assert_eq!(id.split[0].train, 0..1050);
    assert_eq!(id.split[0].validate, 1050..1500);
    assert!(id.held_out);
    for j in 0..6 {
        assert!((id.oe.params[j] - truth.params()[j]).abs() < 3.0 * id.oe.std_errors[j]);
    }
    // Held-out fit near the noise limit: above 85% on v and r.
    for (c, f) in id.validation.fit_percent() {
        assert!(f > 85.0, "{c}: {f}");
    }
    // The model is right and the noise white: the v and r residuals pass the whiteness test
    // and are not correlated with the rudder. (The heading's residual is the integral of the
    // yaw-rate error plus the noise of its first sample, so it is never white in a free run.)
    for c in id.validation.channels.iter().filter(|c| c.channel != "psi") {
        assert!(
            c.whiteness.white,
            "{}: p = {}",
            c.channel, c.whiteness.p_value
        );
        assert!(!c.inputs[0].significant, "{}", c.channel);
    }
    let json = serde_json::to_value(&id.report).unwrap();
    assert_eq!(json["model"], "steering");
    let keys: Vec<&String> = json["params"].as_object().unwrap().keys().collect();
    assert_eq!(keys.len(), 6);
    assert!(json["std_errors"]["b2"].as_f64().unwrap() > 0.0);
    assert!(json["fit_percent"]["r"].as_f64().unwrap() > 85.0);
    let it = json["iterations"].as_array().unwrap();
    assert!(it.len() >= 2);
    for k in ["cost", "gradient_norm", "step"] {
        assert!(it[1][k].is_number(), "{k}");
    }
    assert_eq!(json["validated_on"], "validation");
    // The order of the parameters is the model's, and the report reads back.
    let text = serde_json::to_string(&id.report).unwrap();
    assert!(text.find("\"a11\"").unwrap() < text.find("\"b2\"").unwrap());
    let back: auv_ident::report::IdentReport = serde_json::from_str(&text).unwrap();
    assert_eq!(back, id.report);
    // A fitted-model file the core reads back.
    let file = id.model.to_subsystem_file("fitted", &id.oe.params).unwrap();
    let st = file.steering.unwrap();
    assert_eq!(st.params().to_vec(), id.oe.params);
}

/// The speed model (HUGIN eq. 9-10) by equation error then output error, with the
/// propeller stepped between 5 and 20 rev/s.
#[test]
fn speed_by_name() {
    let truth = Speed {
        X_u: -0.05,
        X_uu: -0.3,
        T_nn: 0.002,
    };
    let mut rng = SplitMix64::new(9);
    let t = jittered_times(1200, 0.2, 0.3, &mut rng);
    let n: Vec<f64> = random_steps(&t, 1.0, 10.0, 30.0, &mut rng)
        .iter()
        .map(|v| 12.5 + 7.5 * v)
        .collect();
    let x = simulate_core(&truth, &t, std::slice::from_ref(&n), SVector::from([1.0])).unwrap();
    let e = noisy_experiment("speed", &t, &x, &["u"], &[0.005], &[("n", n)], &mut rng).unwrap();
    let id = identify(
        std::slice::from_ref(&e),
        None,
        &IdentOptions {
            model: "speed".into(),
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(id.start_method, "equation_error");
    let tp = truth.params();
    for j in 0..3 {
        assert!(
            (id.oe.params[j] - tp[j]).abs() < 3.0 * id.oe.std_errors[j],
            "{}: {} vs {}",
            id.oe.param_names[j],
            id.oe.params[j],
            tp[j]
        );
    }
    assert!(id.validation.fit_percent()[0].1 > 90.0);
}

/// One degree of freedom (Matsya eq. 80) in surge: `m u' + d1 u + d2 |u| u + g = tau`, with
/// a thrust that reverses, from the implicit equation error then output error.
#[test]
fn dof_by_name() {
    let truth = Dof {
        axis: Axis::Surge,
        m: 40.0,
        d1: 2.0,
        d2: 70.0,
        g: 0.5,
    };
    let mut rng = SplitMix64::new(13);
    let t = jittered_times(1500, 0.1, 0.3, &mut rng);
    let tau: Vec<f64> = random_steps(&t, 15.0, 3.0, 8.0, &mut rng);
    let x = simulate_core(&truth, &t, std::slice::from_ref(&tau), SVector::from([0.0])).unwrap();
    let e = noisy_experiment("pool", &t, &x, &["u"], &[0.003], &[("tau", tau)], &mut rng).unwrap();
    let opts = IdentOptions {
        model: "dof:surge".into(),
        ..Default::default()
    };
    let id = identify(std::slice::from_ref(&e), None, &opts).unwrap();
    assert_eq!(id.start_method, "equation_error");
    let tp = truth.params();
    for j in 0..4 {
        assert!(
            (id.oe.params[j] - tp[j]).abs() < 3.0 * id.oe.std_errors[j],
            "{}: {} vs {}",
            id.oe.param_names[j],
            id.oe.params[j],
            tp[j]
        );
    }
}

/// Diving (HUGIN eq. 23) with a given start, on two experiments with validation data.
#[test]
fn diving_by_name_with_validation_data() {
    let truth = Diving {
        u0: 1.5,
        c11: -0.8,
        c12: 0.9,
        c13: 0.0,
        c21: 0.2,
        c22: -1.1,
        c23: -0.25,
        d1: -0.1,
        d2: -0.6,
    };
    let make = |seed| {
        let mut rng = SplitMix64::new(seed);
        let t = jittered_times(1000, 0.1, 0.3, &mut rng);
        let ds = random_steps(&t, 0.2, 3.0, 8.0, &mut rng);
        let x = simulate_core(
            &truth,
            &t,
            std::slice::from_ref(&ds),
            SVector::from([0.0, 0.0, 0.0, 10.0]),
        )
        .unwrap();
        let mut e = noisy_experiment(
            "dive",
            &t,
            &x,
            &["w", "q", "theta", "z"],
            &[0.005, 0.003, 0.003, 0.02],
            &[("delta_s", ds)],
            &mut rng,
        )
        .unwrap();
        e.insert("u", vec![1.5; t.len()]).unwrap();
        e
    };
    let train = [make(1), make(2)];
    let valid = [make(3)];
    let start: Vec<f64> = truth.params().iter().map(|v| v * 1.15).collect();
    let opts = IdentOptions {
        model: "diving".into(),
        start: Start::Given(start),
        ..Default::default()
    };
    let id = identify(&train, Some(&valid), &opts).unwrap();
    assert!(id.split.is_empty() && id.held_out);
    let tp = truth.params();
    for j in 0..8 {
        assert!(
            (id.oe.params[j] - tp[j]).abs() < 3.0 * id.oe.std_errors[j],
            "{}",
            id.oe.param_names[j]
        );
    }
    assert_eq!(id.validation.fit_percent().len(), 4);
}

#[test]
fn errors_a_user_sees() {
    // A required column missing, named (the yaw rate, or the heading it integrates to).
    let e = parse_csv(
        "t,v,delta_r\n0,0,0\n0.1,0,0.1\n",
        "log.csv",
        &CsvOptions::default(),
    )
    .unwrap();
    let err = identify(&[e], None, &IdentOptions::default()).unwrap_err();
    assert_eq!(
        err.to_string(),
        "model `steering` needs column `r or psi`, which the data does not have"
    );
    // Too few samples for the parameters.
    // Four samples of v and r: 8 measurements for 6 parameters and 2 initial states.
    let mut e = Experiment::new("short", (0..4).map(|k| k as f64 * 0.1).collect()).unwrap();
    for c in ["v", "r"] {
        e.insert(c, vec![0.01; 4]).unwrap();
    }
    e.insert("delta_r", vec![0.1, 0.1, -0.1, -0.1]).unwrap();
    let opts = IdentOptions {
        train_fraction: 1.0,
        start: Start::Given(reference_steering().params().to_vec()),
        ..Default::default()
    };
    let err = identify(
        std::slice::from_ref(&e),
        Some(std::slice::from_ref(&e)),
        &opts,
    )
    .unwrap_err();
    assert!(
        matches!(
            err,
            Error::TooFewSamples {
                samples: 8,
                params: 8
            }
        ),
        "{err}"
    );
    // Unknown model.
    let err = identify(
        std::slice::from_ref(&e),
        None,
        &IdentOptions {
            model: "kayak".into(),
            ..Default::default()
        },
    )
    .unwrap_err();
    assert!(err.to_string().starts_with("unknown model `kayak`"));
    // Time going back names the line.
    let err = parse_csv("t,v\n0,1\n1,1\n1,2\n", "x", &CsvOptions::default()).unwrap_err();
    assert_eq!(
        err.to_string(),
        "line 4: time 1 s does not increase (previous sample 1 s)"
    );
}
