//! Rates from the angles they integrate to, for data that logs an angle without its rate (a
//! heading without a yaw rate, a depth without a heave velocity).
//!
//! Output error needs no rate: the model integrates it to the angle, which is the measured
//! output. Two things still need a value of the rate from the data:
//!
//! - the **initial state** of a free-run simulation ([`crate::sim::initial_state`]): the
//!   rate at the first sample is the slope of the angle there ([`start_slope`]); an
//!   output-error fit then estimates it with the other initial states;
//! - the **start** of the fit (HUGIN, equation error), which regresses on rates and their
//!   derivatives: [`with_derived_rates`] fills a missing rate channel with the smoothed
//!   derivative of its angle (a local quadratic over about a second, [`crate::derivative`]).
//!   The derivative is noisier and smoother than a measured rate, so the start is biased; it
//!   is only a start, and output error on the angle removes the bias.
//!
//! Which angle a rate integrates to depends on the model's kinematics ([`pose_of_rate`]).

use crate::data::Experiment;
use crate::derivative::local_quadratic;
use crate::model::OeModel;

/// The smoothing window of a derivative of an angle, s (the local quadratic spans about
/// this much data, and at least seven samples).
pub const WINDOW_SECS: f64 = 1.0;

/// The angle (or position) channel whose time derivative is the state `rate` in a model with
/// these `states`: `psi` for `r`, `theta` for `q`, `phi` for `p` when the model has that
/// angle as a state (`psi' = r` at zero roll and pitch: exact in the decoupled models, the
/// small-angle form of the Euler rates in a 6-DOF vehicle); `z` for `w` only when the model
/// has no pitch state (`dof:heave`: `z' = w`; with pitch, `z' = w - u theta` and the slope
/// of the depth is not the heave velocity).
pub fn pose_of_rate(states: &[String], rate: &str) -> Option<&'static str> {
    let has = |s: &str| states.iter().any(|x| x == s);
    let pose = match rate {
        "r" => "psi",
        "q" => "theta",
        "p" => "phi",
        "w" if !has("theta") => "z",
        _ => return None,
    };
    (has(rate) && has(pose)).then_some(pose)
}

/// Half window (samples each side) of a local quadratic spanning about [`WINDOW_SECS`] of
/// the samples `t` (median spacing), at least three.
pub fn half_window(t: &[f64]) -> usize {
    let mut dt: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    if dt.is_empty() {
        return 3;
    }
    let mid = dt.len() / 2;
    let (_, m, _) = dt.select_nth_unstable_by(mid, f64::total_cmp);
    let h = (0.5 * WINDOW_SECS / *m).round();
    if h.is_finite() {
        (h as usize).max(3)
    } else {
        3
    }
}

/// The slope of `(t, y)` at its first valid sample (units of `y` per second): the derivative
/// of a quadratic fitted by least squares to the first `2 hw + 1` valid samples, with `hw`
/// from [`half_window`]. `None` with fewer than three valid samples.
pub fn start_slope(t: &[f64], y: &[f64]) -> Option<f64> {
    let hw = half_window(t);
    let first = y.iter().position(|v| v.is_finite())?;
    // Enough samples for the window of the first valid one (missing ones are skipped).
    let mut end = first;
    let mut valid = 0;
    while end < y.len() && valid < 2 * hw + 1 {
        valid += usize::from(y[end].is_finite());
        end += 1;
    }
    let (_, d) = local_quadratic(&t[..end], &y[..end], hw);
    d.get(first).copied().filter(|v| v.is_finite())
}

/// `data` with every state of `model` that an experiment does not log, and whose angle it
/// does ([`pose_of_rate`]), filled with the smoothed derivative of that angle (a local
/// quadratic spanning about [`WINDOW_SECS`]). Experiments that log every rate are returned
/// unchanged. For the starts of a fit (HUGIN, equation error), not for output error.
pub fn with_derived_rates(model: &dyn OeModel, data: &[Experiment]) -> Vec<Experiment> {
    let states = model.states();
    data.iter()
        .map(|e| {
            let mut e = e.clone();
            for s in &states {
                if e.valid_count(s) > 0 {
                    continue;
                }
                let Some(pose) = pose_of_rate(&states, s) else {
                    continue;
                };
                let Some(y) = e.channel(pose) else {
                    continue;
                };
                let (_, d) = local_quadratic(e.t(), y, half_window(e.t()));
                // Same length as the time by construction.
                e.insert(s.clone(), d).expect("one value per sample");
            }
            e
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(s: &[&str]) -> Vec<String> {
        s.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn pairs_follow_the_model_kinematics() {
        assert_eq!(pose_of_rate(&names(&["r", "psi"]), "r"), Some("psi"));
        assert_eq!(pose_of_rate(&names(&["w", "z"]), "w"), Some("z"));
        // Diving: z' = w - u0 theta, so the depth's slope is not w.
        assert_eq!(pose_of_rate(&names(&["w", "q", "theta", "z"]), "w"), None);
        assert_eq!(
            pose_of_rate(&names(&["w", "q", "theta", "z"]), "q"),
            Some("theta")
        );
        // The speed model has no angle.
        assert_eq!(pose_of_rate(&names(&["u"]), "u"), None);
        assert_eq!(pose_of_rate(&names(&["r"]), "r"), None);
    }

    /// The slope of a quadratic is exact whatever the window; on 10 Hz samples the window is
    /// five samples each side (one second).
    #[test]
    fn start_slope_of_a_quadratic() {
        let t: Vec<f64> = (0..40).map(|k| 3.0 + 0.1 * k as f64).collect();
        assert_eq!(half_window(&t), 5);
        let mut y: Vec<f64> = t
            .iter()
            .map(|t| 0.2 + 0.4 * (t - 3.0) - 0.3 * (t - 3.0).powi(2))
            .collect();
        y[0] = f64::NAN;
        // First valid sample at t = 3.1: slope 0.4 - 0.6 * 0.1.
        let s = start_slope(&t, &y).unwrap();
        assert!((s - 0.34).abs() < 1e-10, "{s}");
        assert_eq!(start_slope(&t[..2], &y[..2]), None);
    }
}
