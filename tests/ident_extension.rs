//! A model extension on top of output error (the shape `diagnose` builds effects in): a
//! wrapper adds a parameter and a term to the steering model. On data with a hidden rudder
//! offset the nominal model's residuals fail the whiteness test and its held-out fit is
//! worse; the extended model finds the offset and its residuals are white again. (The plots
//! are drawn by the CLI: tests/cli/ident.rs.)

use auv_core::Real;
use auv_ident::model::{Equations, OeModel, ParamSpec};
use auv_ident::models::NamedModel;
use auv_ident::oe::{self, OeParams};
use auv_ident::sim;
use auv_ident::test_models::{
    SplitMix64, jittered_times, noisy_experiment, random_steps, reference_steering, simulate_core,
};
use auv_ident::validate::validate;
use nalgebra::SVector;

/// `control_offset`-like: the rudder acts as `delta_r + delta_0`.
struct RudderOffset<M>(M);

impl<T: Real, M: Equations<T>> Equations<T> for RudderOffset<M> {
    fn rhs(&self, t: f64, x: &[T], u: &[T], p: &[T], dx: &mut [T]) {
        let n = p.len() - 1;
        let u2 = [u[0] + p[n]];
        self.0.rhs(t, x, &u2, &p[..n], dx);
    }
    fn output(&self, x: &[T], u: &[T], p: &[T], y: &mut [T]) {
        self.0.output(x, u, &p[..p.len() - 1], y);
    }
}

impl<M: OeModel> OeModel for RudderOffset<M> {
    fn name(&self) -> String {
        format!("{}+rudder_offset", self.0.name())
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
        let mut p = self.0.params();
        p.push(ParamSpec::bounded("delta_0", 0.0, -0.2, 0.2));
        p
    }
}

fn trial(seed: u64, offset: f64) -> auv_ident::data::Experiment {
    let truth = reference_steering();
    let mut rng = SplitMix64::new(seed);
    let t = jittered_times(1000, 0.1, 0.3, &mut rng);
    let cmd = random_steps(&t, 0.25, 3.0, 10.0, &mut rng);
    let acting: Vec<f64> = cmd.iter().map(|d| d + offset).collect();
    let x = simulate_core(&truth, &t, std::slice::from_ref(&acting), SVector::zeros()).unwrap();
    noisy_experiment(
        "offset",
        &t,
        &x,
        &["v", "r", ""],
        &[0.01, 0.005, 0.0],
        &[("delta_r", cmd)],
        &mut rng,
    )
    .unwrap()
}

#[test]
fn extension_finds_a_hidden_rudder_offset() {
    let offset = 0.03; // rad, 1.7 degrees of fin misalignment
    let (train, held) = (trial(1, offset), trial(2, offset));
    let nominal = NamedModel::by_name("steering", std::slice::from_ref(&train), Some(1.5)).unwrap();
    let start = reference_steering().params().map(|v| v * 1.1).to_vec();
    let nom = oe::fit(
        &nominal,
        std::slice::from_ref(&train),
        &start,
        OeParams::default(),
    )
    .unwrap();
    let ext_model = RudderOffset(nominal.clone());
    let mut ext_start = nom.params.clone();
    ext_start.push(0.0);
    let ext = oe::fit(
        &ext_model,
        std::slice::from_ref(&train),
        &ext_start,
        OeParams::default(),
    )
    .unwrap();
    let d0 = ext.param("delta_0").unwrap();
    let se = ext.std_error("delta_0").unwrap();
    assert!((d0 - offset).abs() < 3.0 * se, "delta_0 {d0} +- {se}");
    assert!(se < 0.1 * offset);
    let control = sim::default_step_control();
    let vn = validate(
        &nominal,
        std::slice::from_ref(&held),
        &nom.params,
        None,
        &control,
    )
    .unwrap();
    let ve = validate(
        &ext_model,
        std::slice::from_ref(&held),
        &ext.params,
        None,
        &control,
    )
    .unwrap();
    // The nominal model's held-out residuals are far from white (Ljung-Box p < 1e-9 here:
    // Q = 328 and 112 on 25 lags); the extension's Q drops at least threefold to the 1-5%
    // region (a free run carries the estimation error of the parameters, a smooth residual,
    // so even the right model sits near the 5% line), and its held-out fit gains over 10
    // points on both channels (75 -> 94 and 77 -> 96 here).
    for (n, e) in vn.channels.iter().zip(&ve.channels) {
        assert!(
            n.whiteness.p_value < 1e-9,
            "{}: nominal p = {}",
            n.channel,
            n.whiteness.p_value
        );
        assert!(
            e.whiteness.ljung_box < n.whiteness.ljung_box / 3.0,
            "{}",
            e.channel
        );
        assert!(
            e.whiteness.p_value > 0.01,
            "{}: p = {}",
            e.channel,
            e.whiteness.p_value
        );
        assert!(
            e.fit_percent > n.fit_percent + 10.0,
            "{}: {} vs {}",
            e.channel,
            e.fit_percent,
            n.fit_percent
        );
    }
}
