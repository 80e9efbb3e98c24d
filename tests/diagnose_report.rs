//! `auv diagnose`: two hidden effects found in turn, the FORMATS.md JSON report, the text and
//! SVG renderings, and the split when no validation data is given.

use crate::diagnose_gen;

use auv_ident::diagnose::{DiagnoseOptions, DiagnosisReport, diagnose};
use diagnose_gen::{Hidden, Noise, Truth, record, train_valid};

fn opts() -> DiagnoseOptions {
    DiagnoseOptions {
        threads: 1,
        ..DiagnoseOptions::for_model("steering")
    }
}

#[test]
fn two_effects_are_found_in_turn() {
    // A rudder limit and a current: the limit first (it dominates the yaw channel), the
    // current in the second round, then nothing.
    let truth = Truth::reference(Hidden {
        saturation: Some(0.15),
        current: Some((0.12, -1.2)),
        ..Default::default()
    });
    let (tr, va) = train_valid(&truth, 31);
    let d = diagnose(&[tr], Some(&[va]), &opts()).unwrap();
    let mut names = d.report.effects();
    assert_eq!(names.len(), 2, "{}", d.text());
    names.sort();
    assert_eq!(
        names,
        vec!["actuator_saturation", "ocean_current"],
        "{}",
        d.text()
    );
    let get = |e: &str, p: &str| {
        let f = d.report.findings.iter().find(|f| f.effect == e).unwrap();
        *f.params.get(p).unwrap()
    };
    assert!((get("actuator_saturation", "delta_r_max") - 0.15).abs() < 0.003);
    assert!((get("ocean_current", "V_c") - 0.12).abs() < 0.012);
    assert!((get("ocean_current", "beta_c") - (-1.2)).abs() < 0.08);
    // Gains add up to extended - nominal, per channel.
    for c in ["v", "r"] {
        let total: f64 = d
            .report
            .findings
            .iter()
            .map(|f| *f.validation_fit_gain.get(c).unwrap())
            .sum();
        let diff = d.report.extended.fit_percent.get(c).unwrap()
            - d.report.nominal.fit_percent.get(c).unwrap();
        assert!((total - diff).abs() < 1e-9, "{c}: {total} vs {diff}");
        assert!(diff > 1.0, "{c} gains {diff}");
    }
    // Three rounds: two acceptances and a last one with nothing significant.
    assert_eq!(d.rounds.len(), 3);
    assert!(d.rounds[2].accepted.is_none());
}

#[test]
fn report_json_has_the_formats_keys_and_renders() {
    let truth = Truth::reference(Hidden {
        offset: Some(0.02),
        ..Default::default()
    });
    // One 600 s record, split 70/30 (no --validate).
    let exp = record(&truth, 41, 600.0, 0.5, 0.25, Noise::default());
    let d = diagnose(&[exp], None, &opts()).unwrap();
    assert_eq!(
        d.validation_data[0].len(),
        360,
        "last 30% of 1200 samples held out"
    );
    let json = serde_json::to_value(&d.report).unwrap();
    let obj = json.as_object().unwrap();
    let mut keys: Vec<&str> = obj.keys().map(|k| k.as_str()).collect();
    keys.sort();
    assert_eq!(
        keys,
        vec!["extended", "findings", "model", "nominal", "symptoms"]
    );
    assert_eq!(json["model"], "steering");
    for part in ["nominal", "extended"] {
        let mut k: Vec<&str> = json[part]
            .as_object()
            .unwrap()
            .keys()
            .map(|k| k.as_str())
            .collect();
        k.sort();
        assert_eq!(
            k,
            vec![
                "fit_percent",
                "intervals_95",
                "noise_levels",
                "params",
                "plausibility",
                "std_errors"
            ]
        );
        assert!(json[part]["fit_percent"]["r"].is_number());
        assert_eq!(json[part]["plausibility"]["passed"], true, "{part}");
    }
    // Parameter order is the model's (in the text: serde_json's Value sorts keys).
    let text = serde_json::to_string(&d.report).unwrap();
    let pos: Vec<usize> = [
        "\"a11\"",
        "\"a12\"",
        "\"a21\"",
        "\"a22\"",
        "\"b1\"",
        "\"b2\"",
        "\"delta_r_0\"",
    ]
    .iter()
    .map(|k| text.rfind(k).unwrap())
    .collect();
    assert!(pos.windows(2).all(|w| w[0] < w[1]), "{text}");
    let f = &json["findings"][0];
    let mut k: Vec<&str> = f.as_object().unwrap().keys().map(|k| k.as_str()).collect();
    k.sort();
    assert_eq!(
        k,
        vec![
            "actuator",
            "description",
            "effect",
            "evidence",
            "intervals_95",
            "params",
            "std_errors",
            "validation_fit_gain"
        ]
    );
    assert_eq!(f["effect"], "control_offset");
    // The finding names its actuator, in the JSON and in words.
    assert_eq!(f["actuator"], "delta_r");
    assert!(
        f["description"]
            .as_str()
            .unwrap()
            .starts_with("rudder zero offset +"),
        "{}",
        f["description"]
    );
    // The interval of the offset holds its value.
    let iv = &f["intervals_95"]["delta_r_0"];
    let v = f["params"]["delta_r_0"].as_f64().unwrap();
    assert!(iv[0].as_f64().unwrap() < v && v < iv[1].as_f64().unwrap());
    assert!(f["params"]["delta_r_0"].as_f64().unwrap() > 0.0);
    assert!(f["validation_fit_gain"]["v"].as_f64().unwrap() > 0.0);
    assert!(json["extended"]["params"]["delta_r_0"].is_number());
    assert!(
        json["symptoms"]
            .as_array()
            .unwrap()
            .iter()
            .all(|s| s.is_string())
    );
    // Round trip through the text (keeps the order).
    let back: DiagnosisReport = serde_json::from_str(&text).unwrap();
    assert_eq!(back, d.report);
    // Text: the finding, its evidence and the fit table.
    let text = d.text(); // the terminal rendering
    for needle in [
        "control_offset",
        "ACCEPTED",
        "held-out fit, percent",
        "delta_r_0 =",
        "control_offset (rudder): rudder zero offset +",
    ] {
        assert!(text.contains(needle), "{needle} missing from\n{text}");
    }
}

#[test]
fn symptoms_name_the_channel_and_the_heading_correlation() {
    // A current: the sway error follows heading, and the symptoms must say so.
    let truth = Truth::reference(Hidden {
        current: Some((0.15, 0.7)),
        ..Default::default()
    });
    let (tr, va) = train_valid(&truth, 13);
    let mut o = opts();
    o.max_findings = 0;
    let d = diagnose(&[tr], Some(&[va]), &o).unwrap();
    let v = d
        .report
        .symptoms
        .iter()
        .find(|s| s.starts_with("v "))
        .expect("a v symptom");
    assert!(v.contains("sin psi") || v.contains("cos psi"), "{v}");
    assert!(d.report.findings.is_empty());
}
