//! The reported fits: each stage the report gives (nominal and extended) refitted at the
//! noise levels its own residuals show, and its intervals widened to the sandwich
//! covariance's.
//!
//! The search weights every fit by noise levels estimated from the data alone
//! ([`super::symptoms::robust_noise_std`]), fixed so that the candidates' costs compare. That
//! estimate counts part of a fast signal's curvature as noise: on steering data at 2 Hz with
//! time constants of about 1 s it gives `r` 0.0033-0.0052 rad/s where the noise is 0.002
//! (`v` 0.011 against 0.010). Weights off by different factors in different channels make
//! the fit put too little on the channel it over-estimates, and the Gauss-Newton covariance,
//! with one common scale, too narrow for the parameters the other channel determines: over
//! 40 noise draws of one dead-time record the sway equation's coefficients spread 1.15 times
//! their reported standard errors (the yaw equation's 0.80-0.85 times), and 0.96-1.09 times
//! with the true noise levels as weights.
//!
//! A model that explains the data leaves residuals at the noise (0.0098-0.0103 and
//! 0.0019-0.0021 there); one that does not leaves its error in them (jittered command
//! switches: `v` 0.020, `r` 0.016 against the data's 0.010, 0.0028). Each estimate counts
//! something else as noise, so each channel's level is the smaller of the two, and the
//! reported fit is the model refitted with those as weights, once, as an output-error fit
//! with re-estimated noise levels does ([`crate::oe::OeParams::reweight`]). The held-out fit
//! and the findings' gains stay those of the search's fits (so the gains add up to the
//! models' difference); the refit moves the parameters by less than their standard errors
//! (at most 0.67 of them over 20 dead-time records).

use super::plausibility;
use super::search::{self, FitSettings, Stage};
use crate::oe;

/// The reported fit of `stage`: refitted at its residuals' noise levels
/// ([`at_residual_noise`]), its intervals widened to the sandwich's at the weights it ends
/// with ([`widen_to_hac`]). Returns those weights (`settings.sigma` when not refitted).
pub fn finish(stage: &mut Stage, settings: &FitSettings) -> Vec<f64> {
    let levels = at_residual_noise(stage, settings).unwrap_or_else(|| settings.sigma.to_vec());
    widen_to_hac(
        stage,
        &FitSettings {
            sigma: &levels,
            ..*settings
        },
    );
    levels
}

/// Refits `stage` with each output channel weighted by the smaller of its training
/// residuals' noise level and the search's (`settings.sigma`), from its fit's parameters,
/// with the same parameters held: a profiled dead time stays at its profile's minimum, a
/// measured effect (a gyro bias from the heading) at its measurement, and both keep their
/// standard errors and intervals. The refit's standard errors are its Gauss-Newton ones times
/// the residuals' long-run factor ([`search::residual_inflation`]), with the share that a
/// profiled parameter's uncertainty added along its valley kept. The plausibility checks
/// follow the refit; the held-out simulation stays the search's. Returns the noise levels
/// used, or `None` (the stage unchanged) when they are within 5 % of the search's in every
/// channel, or the refit fails or does not converge, or it changes the plausibility verdict
/// (which the symptoms already state).
pub fn at_residual_noise(stage: &mut Stage, settings: &FitSettings) -> Option<Vec<f64>> {
    let levels: Vec<f64> = stage
        .fit
        .noise_std
        .iter()
        .zip(settings.sigma)
        .map(|(a, b)| a.min(*b))
        .collect();
    if stage.fit.noise_std.len() != settings.sigma.len()
        || levels.iter().any(|s| !(s.is_finite() && *s > 0.0))
        || levels
            .iter()
            .zip(settings.sigma)
            .all(|(a, b)| (a / b).ln().abs() <= 0.05)
    {
        return None;
    }
    let model = stage.chain.model().clone();
    let at_levels = FitSettings {
        sigma: &levels,
        ..*settings
    };
    let params = at_levels.oe_params(&*model, stage.chain.fixed());
    let mut fit = oe::fit(&*model, &stage.train, &stage.fit.params, params).ok()?;
    if fit.termination == oe::TerminationReason::MaxIterations {
        return None;
    }
    let control = &settings.oe.step_control;
    let inflation = search::residual_inflation(&*model, &fit, &stage.train, control);
    let old = &stage.fit;
    let free: Vec<usize> = (0..fit.params.len()).filter(|&j| fit.free[j]).collect();
    if free.len() != old.covariance.nrows() {
        return None;
    }
    let tq = oe::student_t_975((fit.n_residuals - fit.n_unknowns).max(1) as f64);
    for (k, &j) in free.iter().enumerate() {
        // The old standard error is the (inflated) Gauss-Newton one, with a profiled
        // parameter's share along its valley added in quadrature: keep that share.
        let valley = (old.std_errors[j].powi(2) - old.covariance[(k, k)]).max(0.0);
        let se = (fit.covariance[(k, k)].max(0.0) * inflation.max(1.0) + valley).sqrt();
        fit.std_errors[j] = se;
        fit.ci95[j] = (fit.params[j] - tq * se, fit.params[j] + tq * se);
    }
    fit.covariance *= inflation.max(1.0);
    for j in (0..fit.params.len()).filter(|&j| !fit.free[j]) {
        fit.std_errors[j] = old.std_errors[j];
        fit.ci95[j] = old.ci95[j];
    }
    let plaus = plausibility::check(
        settings.base,
        &model,
        &fit.params,
        &fit.std_errors,
        &stage.train,
        settings.reference,
    );
    if plaus.passed != stage.plausibility.passed {
        return None;
    }
    stage.fit = fit;
    stage.plausibility = plaus;
    Some(levels)
}

/// Widens the standard errors and intervals of `stage`'s free parameters to the
/// autocorrelation- and channel-scale-consistent ones ([`oe::hac_covariance`]) where those
/// are larger. The search's own (the Gauss-Newton covariance times the residuals' lag-one
/// long-run factor, [`search::residual_inflation`], one number for all parameters; a
/// profiled parameter's uncertainty carried along its valley) serve the candidates' tests;
/// the reported intervals take the larger of the two.
fn widen_to_hac(stage: &mut Stage, settings: &FitSettings) {
    let model = stage.chain.model().clone();
    let oe_params = settings.oe_params(&*model, stage.chain.fixed());
    let Ok(cov) = oe::hac_covariance(&*model, &stage.train, &stage.fit, oe_params) else {
        return;
    };
    let fit = &mut stage.fit;
    let tq = oe::student_t_975((fit.n_residuals - fit.n_unknowns).max(1) as f64);
    let free: Vec<usize> = (0..fit.params.len()).filter(|&j| fit.free[j]).collect();
    for (k, &j) in free.iter().enumerate() {
        let se = cov[(k, k)].max(0.0).sqrt();
        if se.is_finite() && se > fit.std_errors[j] {
            fit.std_errors[j] = se;
            fit.ci95[j] = (fit.params[j] - tq * se, fit.params[j] + tq * se);
        }
    }
}
