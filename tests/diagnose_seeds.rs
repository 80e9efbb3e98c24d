//! `auv diagnose` on the seeds' worked examples.
//!
//! - HUGIN 4500 (seed 001): the steering model of eq. 30 overshoots in turns "where the
//!   rudders are saturated", which the authors put down to the surge speed dropping in turns
//!   while the model holds `u0`. Data simulated from eq. 30 with the speed dropping in turns
//!   (and changed between legs) must be diagnosed as `surge_speed_variation`.
//! - Matsya 2.0 (seed 000, `matsya_drag.csv`): surge drag forward and backward differ (22.1
//!   against 19.6 N at 0.5 m/s). A surge record simulated with the two measured drag laws
//!   and diagnosed with the symmetric `dof:surge` model must name the direction dependence,
//!   which `dof` candidates call `thrust_asymmetry` (see its module documentation).

use crate::diagnose_gen;

use auv_core::integrate::{Dopri5, Integrator, StepControl};
use auv_core::system::System;
use auv_ident::data::Experiment;
use auv_ident::diagnose::{DiagnoseOptions, diagnose};
use auv_ident::drag::{fit_drag, parse_drag_csv, select};
use auv_ident::test_models::{SplitMix64, jittered_times};
use diagnose_gen::{Hidden, Noise, Truth, record};
use nalgebra::SVector;

#[test]
fn hugin_speed_drop_in_turns_is_surge_speed_variation() {
    let truth = Truth::hugin(Hidden {
        speed: Some((0.9, 10.0)),
        ..Default::default()
    });
    let noise = Noise::default();
    let tr = record(&truth, 101, 600.0, 0.5, 0.005, noise);
    let va = record(&truth, 202, 300.0, 0.5, 0.005, noise);
    let opts = DiagnoseOptions {
        threads: 1,
        ..DiagnoseOptions::for_model("steering")
    };
    let d = diagnose(&[tr], Some(&[va]), &opts).unwrap();
    let r = &d.report;
    assert_eq!(
        r.effects().first(),
        Some(&"surge_speed_variation"),
        "{}",
        d.text()
    );
    let f = &r.findings[0];
    // Eq. 16's exponents, within 15% (the fast mode of eq. 30, -3.7 1/s, is sampled at only
    // 2 Hz, which loosens the estimate).
    assert!(
        (f.params.get("n_a").unwrap() - 1.0).abs() < 0.15,
        "{:?}",
        f.params
    );
    assert!(
        (f.params.get("n_b").unwrap() - 2.0).abs() < 0.3,
        "{:?}",
        f.params
    );
    assert!(
        *f.validation_fit_gain.get("r").unwrap() > 1.0,
        "{:?}",
        f.validation_fit_gain
    );
}

/// Surge with direction-dependent drag: `m u' = tau - D_fwd(u)` for `u >= 0`, `- D_bwd(u)`
/// for `u < 0`, each `d1 u + d2 |u| u` fitted to its half of seed 000 Table 5.
struct Surge {
    m: f64,
    fwd: (f64, f64),
    bwd: (f64, f64),
}

impl System for Surge {
    type State = SVector<f64, 1>;
    type Input = f64;
    fn rhs(&self, _t: f64, x: &Self::State, tau: &f64, dx: &mut Self::State) {
        let u = x[0];
        let (d1, d2) = if u >= 0.0 { self.fwd } else { self.bwd };
        dx[0] = (tau - d1 * u - d2 * u * u.abs()) / self.m;
    }
}

fn surge_record(s: &Surge, seed: u64, secs: f64) -> Experiment {
    let mut rng = SplitMix64::new(seed);
    let n = (secs / 0.5) as usize;
    let t = jittered_times(n, 0.5, 0.3, &mut rng);
    // Thrust steps of both signs, up to the force that holds 0.5 m/s, held 8-20 s.
    let mut tau = Vec::with_capacity(n);
    let mut level = 0.0;
    let mut next = 0.0;
    for &tk in &t {
        if tk >= next {
            level = rng.range(-21.0, 21.0);
            next = tk + rng.range(8.0, 20.0);
        }
        tau.push(level);
    }
    let mut x = SVector::<f64, 1>::zeros();
    let control = StepControl {
        rtol: 1e-10,
        atol: 1e-12,
        ..Default::default()
    };
    let mut integ = Dopri5::dopri5(control, &x);
    let mut u = Vec::with_capacity(n);
    for k in 0..n {
        u.push(x[0] + 0.005 * rng.gaussian());
        if k + 1 < n {
            let mut tt = t[k];
            integ
                .solve_to(s, &mut tt, &mut x, &tau[k], t[k + 1])
                .unwrap();
        }
    }
    Experiment::new(format!("surge{seed}"), t)
        .unwrap()
        .with("u", u)
        .unwrap()
        .with("tau", tau)
        .unwrap()
}

#[test]
fn matsya_direction_dependent_surge_drag() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/data/matsya_drag.csv"
    ))
    .expect("the seed's drag table (examples/data/matsya_drag.csv)");
    let samples = parse_drag_csv(&text).unwrap();
    let law = |dir: &str| {
        let pts: Vec<(f64, f64)> = select(&samples, Some("surge"), Some(dir))
            .iter()
            .map(|s| (s.speed.abs(), s.force.abs()))
            .collect();
        let f = fit_drag(&pts, true).unwrap();
        (f.d1, f.d2)
    };
    // Matsya's dry mass is about 30 kg; with surge added mass, 40 kg.
    let s = Surge {
        m: 40.0,
        fwd: law("forward"),
        bwd: law("backward"),
    };
    let tr = surge_record(&s, 7, 600.0);
    let va = surge_record(&s, 8, 300.0);
    let opts = DiagnoseOptions {
        threads: 1,
        ..DiagnoseOptions::for_model("dof:surge")
    };
    let d = diagnose(&[tr], Some(&[va]), &opts).unwrap();
    let r = &d.report;
    assert_eq!(
        r.effects().first(),
        Some(&"thrust_asymmetry"),
        "{}",
        d.text()
    );
    // Backward drag is 5-13% above forward over 0.1-0.5 m/s, so the gain ratio
    // (1 + k) / (1 - k) is 1.05-1.13: k between 0.025 and 0.06, positive (forward stronger).
    let k = *r.findings[0].params.get("k_asym_tau").unwrap();
    assert!((0.015..0.08).contains(&k), "k_asym = {k}\n{}", d.text());
}
