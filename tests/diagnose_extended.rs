//! The extended model must be right, not only better (issue 13): effect parameters and the
//! extended model's coefficients recovered, honest intervals, implausible fits refused,
//! command timing fitted, three effects found in turn, confounded effects said so.
//!
//! Data (see `diagnose_gen`): issue 13's steering (modes at -0.62 and -1.48 1/s, time
//! constants of about 1 s) at 1.5 m/s, 600 s of training and 300 s of validation at 2 Hz,
//! noise v 0.01 m/s, r 0.002 rad/s, psi 0.003 rad. "Jittered" records take the rows at the
//! controller's clock +-20%, so a command switch appears in the log up to one sample late
//! (`Sampling::Clock`); the others log each decision in its row (`Sampling::Rows`, 30%
//! cumulative jitter).
//!
//! Tolerances: the effect's parameters within 5-10% (their standard errors are 0.5-3%), the
//! coefficients `a11..b2` within 15% (issue 13's criterion; their standard errors are 1-4%).

use crate::diagnose_gen;

use auv_ident::diagnose::{DiagnoseOptions, Diagnosis, diagnose, effect_by_name};
use diagnose_gen::{Hidden, Sampling, Truth, train_valid};

const JITTER: Sampling = Sampling::Clock { jitter: 0.2 };

fn opts() -> DiagnoseOptions {
    DiagnoseOptions {
        threads: 1,
        ..DiagnoseOptions::for_model("steering")
    }
}

fn run_with(truth: &Truth, seed: u64, opts: &DiagnoseOptions) -> Diagnosis {
    let (tr, va) = train_valid(truth, seed);
    diagnose(&[tr], Some(&[va]), opts).expect("diagnosis runs")
}

fn get(map: &auv_ident::report::OrderedMap<f64>, name: &str) -> f64 {
    *map.get(name)
        .unwrap_or_else(|| panic!("no {name} in {:?}", map.0))
}

/// The extended model's coefficients within `rel` of the truth, and its plausibility.
fn coefficients_right(d: &Diagnosis, truth: &Truth, rel: f64) {
    let s = &truth.steering;
    let p = &d.report.extended.params;
    for (n, t) in [
        ("a11", s.a11),
        ("a12", s.a12),
        ("a21", s.a21),
        ("a22", s.a22),
        ("b1", s.b1),
        ("b2", s.b2),
    ] {
        let v = get(p, n);
        assert!(
            (v - t).abs() <= rel * t.abs(),
            "{n} = {v}, truth {t} (tolerance {rel})\n{}",
            d.text()
        );
    }
    assert!(
        d.report.extended.plausibility.passed,
        "{:?}",
        d.report.extended.plausibility
    );
}

fn finding<'a>(d: &'a Diagnosis, effect: &str) -> &'a auv_ident::diagnose::Finding {
    d.report
        .findings
        .iter()
        .find(|f| f.effect == effect)
        .unwrap_or_else(|| panic!("{effect} not found\n{}", d.text()))
}

fn close(d: &Diagnosis, effect: &str, name: &str, truth: f64, rel: f64) {
    let f = finding(d, effect);
    let v = get(&f.params, name);
    assert!(
        (v - truth).abs() <= rel * truth.abs(),
        "{name} = {v}, truth {truth} (tolerance {rel})\n{}",
        d.text()
    );
    // The interval is finite and holds the truth.
    let iv = f.intervals_95.get(name).expect("an interval");
    assert!(
        iv[0].is_finite() && iv[1].is_finite() && iv[0] <= truth && truth <= iv[1],
        "{name}: interval {iv:?} misses {truth}"
    );
}

#[test]
fn a_long_dead_time_is_found_by_the_global_search() {
    // 1.5 s of dead time against ~1 s time constants: a local search from a Pade estimate
    // found 0.95 s with "infinite standard errors", an unstable yaw and a reversed rudder.
    let truth = Truth::issue13(Hidden {
        delay: Some(1.5),
        ..Default::default()
    });
    let d = run_with(&truth, 61, &opts());
    assert_eq!(
        d.report.effects().first(),
        Some(&"actuator_delay"),
        "{}",
        d.text()
    );
    assert_eq!(d.report.findings[0].actuator.as_deref(), Some("delta_r"));
    close(&d, "actuator_delay", "tau_d_delta_r", 1.5, 0.05);
    coefficients_right(&d, &truth, 0.15);
}

/// In this record quadratic damping is accepted first (held-out cost -51 % against the
/// dead time's -32 %), and took up part of the delay. The dead time fitted after it from the
/// quadratic fit's coefficients stopped in another valley (1.27 s, then a false 0.30 s
/// `actuator_lag` made up the rest); the delay's own fit of round 1 as a second start
/// (`Stage::earlier`) finds 1.498 s. Seeds 62-69 measured: tau_d 1.495-1.512 s, every
/// coefficient within 11 % but one (seed 66, `a21` +18 %).
#[test]
fn dead_time_and_quadratic_damping_are_found_in_turn() {
    let truth = Truth::issue13(Hidden {
        delay: Some(1.5),
        quad: Some((-2.0, -4.0)),
        ..Default::default()
    });
    let d = run_with(&truth, 62, &opts());
    let mut names = d.report.effects();
    names.sort();
    assert_eq!(
        names,
        vec!["actuator_delay", "quadratic_damping"],
        "{}",
        d.text()
    );
    close(&d, "actuator_delay", "tau_d_delta_r", 1.5, 0.05);
    // d_vv is weakly determined (v stays small): 25%; d_rr 10%.
    let f = finding(&d, "quadratic_damping");
    assert!((get(&f.params, "d_vv") + 2.0).abs() < 0.5, "{:?}", f.params);
    assert!((get(&f.params, "d_rr") + 4.0).abs() < 0.4, "{:?}", f.params);
    coefficients_right(&d, &truth, 0.15);
}

/// The bias of the coefficients `a22` and `b2` on jittered data, with and without the
/// command-timing fit: `(relative error with, relative error without)` for each.
fn timing_bias(hidden: Hidden, seed: u64) -> (Diagnosis, [(f64, f64); 2]) {
    let truth = Truth::issue13(hidden).sampled(JITTER);
    let with = run_with(&truth, seed, &opts());
    let without = run_with(
        &truth,
        seed,
        &DiagnoseOptions {
            command_timing: false,
            ..opts()
        },
    );
    let rel = |d: &Diagnosis, n: &str, t: f64| (get(&d.report.extended.params, n) - t) / t.abs();
    let s = &truth.steering;
    let b = [
        (rel(&with, "a22", s.a22), rel(&without, "a22", s.a22)),
        (rel(&with, "b2", s.b2), rel(&without, "b2", s.b2)),
    ];
    eprintln!(
        "relative errors (with, without the timing fit): a22 {:?}, b2 {:?}",
        b[0], b[1]
    );
    (with, b)
}

#[test]
fn jittered_command_timing_is_detected_and_does_not_bias_the_fit() {
    let (d, bias) = timing_bias(Hidden::default(), 63);
    // Detected and stated, with the size of the uncertainty.
    assert!(
        d.report
            .symptoms
            .iter()
            .any(|s| s.contains("known only to within the sample interval")
                && s.contains("fitted switch phase")),
        "{:?}",
        d.report.symptoms
    );
    // Then each switch at its own phase: the controller's clock puts a switch just before
    // its row or just after the previous one, so the phases gather at both ends.
    assert!(
        d.report
            .symptoms
            .iter()
            .any(|s| s.contains("each command switch at its own phase")),
        "{:?}",
        d.report.symptoms
    );
    // One phase for all switches: near the middle of the interval.
    let phi = get(&d.report.nominal.params, "phi_cmd");
    assert!((0.3..0.7).contains(&phi), "phi_cmd = {phi}");
    assert!(d.report.findings.is_empty(), "{}", d.text());
    // Every coefficient within 10 % (measured: at most 2.1 %, a21; seed 163: 4.4 %). With one
    // common phase they were a21 16 % and b1 14 % off.
    coefficients_right(&d, &Truth::issue13(Hidden::default()), 0.10);
    // The fit at the rows is biased by several percent; placing the switches removes most.
    for (with, without) in bias {
        assert!(
            with.abs() < 0.5 * without.abs(),
            "with {with}, without {without}"
        );
    }
}

#[test]
fn quadratic_damping_on_jittered_data() {
    let hidden = Hidden {
        quad: Some((-2.0, -4.0)),
        ..Default::default()
    };
    let (d, bias) = timing_bias(hidden.clone(), 64);
    assert_eq!(
        d.report.effects(),
        vec!["quadratic_damping"],
        "{}",
        d.text()
    );
    // Measured with each switch at its own phase: d_rr -4.03, d_vv -1.88, coefficients
    // within 5.1 % (a11). With one common phase: d_rr -3.37 (16 % low), a22 10 % off; issue
    // 13's record: d_rr -5.8, a22 -2.37, b2 -1.50. d_vv is the weakest (v stays small; its
    // standard error is 0.13), so 25 %.
    let f = finding(&d, "quadratic_damping");
    assert!((get(&f.params, "d_rr") + 4.0).abs() < 0.4, "{:?}", f.params);
    assert!((get(&f.params, "d_vv") + 2.0).abs() < 0.5, "{:?}", f.params);
    coefficients_right(&d, &Truth::issue13(hidden), 0.15);
    for (with, without) in bias {
        assert!(
            with.abs() < 0.5 * without.abs(),
            "with {with}, without {without}"
        );
    }
}

#[test]
fn rudder_offset_on_jittered_data() {
    let hidden = Hidden {
        offset: Some(0.02),
        ..Default::default()
    };
    let (d, bias) = timing_bias(hidden.clone(), 65);
    assert_eq!(d.report.effects(), vec!["control_offset"], "{}", d.text());
    close(&d, "control_offset", "delta_r_0", 0.02, 0.05);
    // Measured: every coefficient within 3.4 % (a21) with each switch at its own phase (a12
    // 19 % and b1 39 % off with one common phase; a22 74 % and b2 42 % without the timing
    // fit; issue 13's record: a22 -2.91, b2 -1.78).
    coefficients_right(&d, &Truth::issue13(hidden.clone()), 0.10);
    for (with, without) in bias {
        assert!(
            with.abs() < 0.5 * without.abs(),
            "with {with}, without {without}"
        );
    }
    assert!(d.report.extended.plausibility.passed);
}

#[test]
fn current_and_rudder_offset_on_jittered_data() {
    let hidden = Hidden {
        current: Some((0.15, 0.7)),
        offset: Some(0.02),
        ..Default::default()
    };
    let truth = Truth::issue13(hidden.clone()).sampled(JITTER);
    let d = run_with(&truth, 66, &opts());
    let mut names = d.report.effects();
    names.sort();
    assert_eq!(
        names,
        vec!["control_offset", "ocean_current"],
        "{}",
        d.text()
    );
    close(&d, "ocean_current", "V_c", 0.15, 0.05);
    close(&d, "control_offset", "delta_r_0", 0.02, 0.1);
    // Measured: every coefficient within 1.3 % (a21) with each switch at its own phase (b1
    // 20 % off with one common phase; issue 13's record: a22 -3.35, b2 -1.96).
    coefficients_right(&d, &Truth::issue13(hidden), 0.10);
}

/// A current the nominal fit cannot follow: in these records (the coverage test's current,
/// 0.15 m/s towards 0.7 rad) the nominal fit of the over-ground velocities is unstable (seed
/// 1014: `a11 -0.33 ... b2 -0.75`), ends in a valley of large, nearly cancelling
/// coefficients (1045: `a11 -2.4, a12 -2.4, a21 +1.8, a22 +1.8`) or has a mode at 230 1/s
/// (1090), and the current's fit from those coefficients, or from the HUGIN start of the
/// same data, stayed in the valley (`a11 -77, a12 -100, a21 +56, a22 +75` at 20 times the
/// truth's training cost). The current's start with the coefficients from the HUGIN start of
/// the relative velocities (the current's start taken out) reaches the truth's minimum. In
/// 1081 the nominal fit placed the command switches at 0.40 of their intervals (the
/// controller acts at the rows) with a mode at 82 1/s, and the current fitted on data so
/// placed lost 3 pp of held-out `r`; now the switches stay at the rows (docs/diagnosis.md,
/// command timing). Tolerances: `V_c` 5 %, the coefficients 15 % (issue 13's), all measured
/// within 5 % (`b1` 4.4 %: its standard error is 4 %).
#[test]
fn a_current_the_nominal_fit_cannot_follow_is_fitted_from_the_relative_velocities() {
    let truth = Truth::issue13(Hidden {
        current: Some((0.15, 0.7)),
        ..Default::default()
    });
    let o = DiagnoseOptions {
        effects: vec![effect_by_name("ocean_current").unwrap()],
        max_findings: 1,
        ..opts()
    };
    for seed in [1014, 1045, 1081, 1090] {
        let d = run_with(&truth, seed, &o);
        close(&d, "ocean_current", "V_c", 0.15, 0.05);
        coefficients_right(&d, &truth, 0.15);
    }
}

/// Issue 13's record: rudder offset 0.02 rad, dead time 0.8 s, yaw-rate gyro bias 0.005
/// rad/s. A constant sway force (`buoyancy_offset`, held-out cost -74.8 % against the
/// offset's -73.9 %) is accepted first: to `v` and `r` the bias is a constant sway force and
/// yaw moment (`-a12 b_r`, `-a22 b_r`), which `Y_0` and the offset span. The bias, measured
/// from `psi` against the integral of `r` and held there, is accepted next (the fit does not
/// contradict it), then the dead time and the offset; the backward step then drops `Y_0`
/// (keeping it: BIC +7.4, held-out cost -0.0 %) and searches the dead time again.
#[test]
fn three_effects_in_one_record_are_found_in_turn() {
    // Issue 13's record: rudder offset, dead time and a yaw-rate gyro bias. The bias was
    // missed and the offset named as a buoyancy-induced sway force.
    let hidden = Hidden {
        offset: Some(0.02),
        delay: Some(0.8),
        bias_r: Some(0.005),
        ..Default::default()
    };
    let truth = Truth::issue13(hidden);
    let d = run_with(&truth, 67, &opts());
    let mut names = d.report.effects();
    names.sort();
    assert_eq!(
        names,
        vec!["actuator_delay", "control_offset", "sensor_bias"],
        "{}",
        d.text()
    );
    close(&d, "actuator_delay", "tau_d_delta_r", 0.8, 0.05);
    close(&d, "control_offset", "delta_r_0", 0.02, 0.1);
    close(&d, "sensor_bias", "b_r", 0.005, 0.1);
    coefficients_right(&d, &truth, 0.15);
}

#[test]
fn an_offset_the_data_cannot_tell_from_a_sway_force_is_reported_as_confounded() {
    // A rudder that acts in sway almost alone (b2 a thirtieth of b1 in effect on r): its
    // zero offset is a constant sway force to the data.
    let mut truth = Truth::issue13(Hidden {
        offset: Some(0.05),
        ..Default::default()
    });
    truth.steering.b2 = -0.01;
    let d = run_with(&truth, 68, &opts());
    let f = &d
        .report
        .findings
        .first()
        .unwrap_or_else(|| panic!("{}", d.text()));
    let c = f
        .confounded_with
        .as_ref()
        .unwrap_or_else(|| panic!("not reported as confounded\n{}", d.text()));
    let pair = [f.effect.as_str(), c.effect.as_str()];
    assert!(
        pair.contains(&"control_offset") && pair.contains(&"buoyancy_offset"),
        "{pair:?}"
    );
    let r = c
        .correlation
        .expect("both parameters free in the joint fit");
    assert!(r.abs() > 0.9, "correlation {r}");
    assert!(d.text().contains("CONFOUNDED"));
}

/// Coverage of the 95% intervals: the effect's parameters and the extended model's
/// coefficients hold the truth in at least 90 % of the records (issue 13's, over at least 40
/// seeds per effect). For the rudder offset, the current and the dead time over 120 seeds,
/// at least 108 (with a true coverage of 95 %, fewer than 108 of 120 happens with
/// probability 0.7 %, fewer than 36 of 40 with 4.8 %: the count's own scatter is 2.4 records
/// of 120, 1.4 of 40); for the other five steering effects with a generator here over 40
/// seeds, at least 36. A record whose effect is not named covers nothing. Each record is
/// diagnosed with its effect as the only candidate (the search itself is tested above; here
/// it is the intervals).
///
/// Measured (the reported fits at the noise levels their residuals show, docs/diagnosis.md,
/// intervals the larger of the search's and the sandwich covariance's). Seeds 1000-1119: the
/// offset's `delta_r_0` 114 and its coefficients 117-118; the current's `V_c`, `beta_c` 117,
/// its coefficients 113-117; the dead time's `tau_d_delta_r` 116 (its profile interval), its
/// coefficients 111-115 (the sway equation's `a11` 111, `a12` and `b1` 112; 107-109 while
/// the fits were reported at the search's noise levels, which put `r` at 1.5-2.6 times its
/// noise: over seeds 1000-1039 `a11 a12 b1` 33-34 of 40 then, 35-36 now). Seeds 1000-1039:
/// quadratic damping's `d_vv` 40, `d_rr` 38, coefficients 37-39; the saturation limit 36,
/// coefficients 37-39; the gyro bias 39, coefficients 36-39; the thrust asymmetry 39,
/// coefficients 38-40; the sway force `Y_0` 39, coefficients 37-39.
#[test]
fn intervals_cover_the_truth() {
    let mut failures = Vec::new();
    for (seeds, effects) in [
        (1000..1120, "control_offset,ocean_current,actuator_delay"),
        (
            1000..1040,
            "quadratic_damping,actuator_saturation,sensor_bias,thrust_asymmetry,buoyancy_offset",
        ),
    ] {
        let n = (seeds.end - seeds.start) as usize;
        for (effect, counts) in coverage(seeds, Some(effects)) {
            for (name, c) in counts {
                let frac = c as f64 / n as f64;
                eprintln!("{effect:<20} {name:<14} covered in {c} of {n} ({frac:.3})");
                if c * 10 < n * 9 {
                    failures.push(format!("{effect} {name}: {c} of {n}"));
                }
            }
        }
    }
    assert!(failures.is_empty(), "coverage below 90 %: {failures:?}");
}

/// The coverage over other seeds. Run with `AUV_SEEDS=1120..1200 AUV_EFFECT=actuator_delay
/// cargo test --release --workspace --test diagnosis coverage_over_other_seeds -- --ignored
/// --nocapture` (about a second per record and core).
#[test]
#[ignore = "exploration: coverage counts over AUV_SEEDS (a..b) for AUV_EFFECT (names, comma-separated; all eight if unset)"]
fn coverage_over_other_seeds() {
    let range = std::env::var("AUV_SEEDS").unwrap_or_else(|_| "1120..1200".into());
    let (a, b) = range.split_once("..").expect("AUV_SEEDS as a..b");
    let seeds = a.parse::<u64>().expect("seed")..b.parse::<u64>().expect("seed");
    let only = std::env::var("AUV_EFFECT").ok();
    for (effect, counts) in coverage(seeds.clone(), only.as_deref()) {
        for (n, c) in counts {
            eprintln!(
                "{effect:<16} {n:<14} covered in {c} of {}",
                seeds.end - seeds.start
            );
        }
    }
}

/// For each of the coverage test's effects (or those `only` names, comma-separated), the
/// number of records of `seeds` whose 95 % intervals of the effect's parameters and of
/// `a11 ... b2` hold the truth. A record whose effect is not named covers nothing.
fn coverage(
    seeds: std::ops::Range<u64>,
    only: Option<&str>,
) -> Vec<(&'static str, Vec<(&'static str, usize)>)> {
    type Make = fn() -> (Hidden, Vec<(&'static str, f64)>);
    let cases: [(&str, Make); 8] = [
        ("control_offset", || {
            (
                Hidden {
                    offset: Some(0.02),
                    ..Default::default()
                },
                vec![("delta_r_0", 0.02)],
            )
        }),
        ("ocean_current", || {
            (
                Hidden {
                    current: Some((0.15, 0.7)),
                    ..Default::default()
                },
                vec![("V_c", 0.15), ("beta_c", 0.7)],
            )
        }),
        ("actuator_delay", || {
            (
                Hidden {
                    delay: Some(1.5),
                    ..Default::default()
                },
                vec![("tau_d_delta_r", 1.5)],
            )
        }),
        ("quadratic_damping", || {
            (
                Hidden {
                    quad: Some((-2.0, -3.0)),
                    ..Default::default()
                },
                vec![("d_vv", -2.0), ("d_rr", -3.0)],
            )
        }),
        ("actuator_saturation", || {
            (
                Hidden {
                    saturation: Some(0.15),
                    ..Default::default()
                },
                vec![("delta_r_max", 0.15)],
            )
        }),
        ("sensor_bias", || {
            (
                Hidden {
                    bias_r: Some(0.005),
                    ..Default::default()
                },
                vec![("b_r", 0.005)],
            )
        }),
        ("thrust_asymmetry", || {
            (
                Hidden {
                    asym: Some(0.2),
                    ..Default::default()
                },
                vec![("k_asym_delta_r", 0.2)],
            )
        }),
        ("buoyancy_offset", || {
            (
                Hidden {
                    sway: Some(0.02),
                    ..Default::default()
                },
                vec![("Y_0", 0.02)],
            )
        }),
    ];
    let mut out = Vec::new();
    for (effect, make) in cases {
        if only.is_some_and(|o| !o.split(',').any(|x| x == effect)) {
            continue;
        }
        let (hidden, own) = make();
        let truth = Truth::issue13(hidden);
        let s = &truth.steering;
        let mut params: Vec<(&str, f64)> = own.clone();
        params.extend([
            ("a11", s.a11),
            ("a12", s.a12),
            ("a21", s.a21),
            ("a22", s.a22),
            ("b1", s.b1),
            ("b2", s.b2),
        ]);
        let mut covered = vec![0usize; params.len()];
        let o = DiagnoseOptions {
            effects: vec![effect_by_name(effect).unwrap()],
            max_findings: 1,
            ..opts()
        };
        // Two workers (the records are independent; each diagnosis runs on one thread).
        let all: Vec<u64> = seeds.clone().collect();
        let parts: Vec<Vec<usize>> = std::thread::scope(|sc| {
            let workers: Vec<_> = all
                .chunks(all.len().div_ceil(2).max(1))
                .map(|chunk| {
                    let (truth, o, params) = (&truth, &o, &params);
                    sc.spawn(move || {
                        let mut covered = vec![0usize; params.len()];
                        for &seed in chunk {
                            let d = run_with(truth, seed, o);
                            let Some(f) = d.report.findings.first() else {
                                continue;
                            };
                            for (k, (n, t)) in params.iter().enumerate() {
                                let iv = f
                                    .intervals_95
                                    .get(n)
                                    .or_else(|| d.report.extended.intervals_95.get(n))
                                    .copied()
                                    .unwrap_or([f64::NAN; 2]);
                                if iv[0] <= *t && *t <= iv[1] {
                                    covered[k] += 1;
                                }
                            }
                        }
                        covered
                    })
                })
                .collect();
            workers
                .into_iter()
                .map(|w| w.join().expect("coverage worker"))
                .collect()
        });
        for part in parts {
            for (c, p) in covered.iter_mut().zip(part) {
                *c += p;
            }
        }
        out.push((effect, params.iter().map(|p| p.0).zip(covered).collect()));
    }
    out
}
