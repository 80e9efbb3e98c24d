//! `ocean_current`: the dynamics act on the velocity relative to the water, the data (DVL,
//! navigation) is over ground. For a constant, irrotational current of speed `V_c` (m/s)
//! flowing towards `beta_c` (rad from north), the rigid-body and hydrodynamic terms written
//! in the relative velocity are the current-free equations (Fossen 2011, sec. 10.3), so the
//! model's states are the relative velocities and only the measurement changes:
//!
//! ```text
//! u_over_ground = u_r + V_c cos(beta_c - psi)
//! v_over_ground = v_r + V_c sin(beta_c - psi)
//! ```
//!
//! For a 6-DOF vehicle file the current acts through the vehicle's own current model
//! instead: its speed and direction (`current.speed_mps`, `current.direction_rad`) are freed
//! in the vehicle's equations, where every hydrodynamic force sees the relative velocity
//! `nu_r = nu - R^T v_c` (projected with the full attitude), the kinematics add `v_c` and the
//! propeller's advance speed is the one the vehicle file defines (through the water, or over
//! ground as in Fossen's code).
//!
//! Applies to models with `u` or `v` among their outputs when the data has the heading `psi`
//! (read as a measured input: the model's own integrated heading would drift) spanning at
//! least 90 degrees
//! (else a current is a constant offset and cannot be told from a bias). Starts from the
//! regression of the current model's velocity residual on `cos psi` and `sin psi`.
//! Signature: the error follows heading, i.e. that regression's amplitude is more than three
//! standard errors (with the residual's autocorrelation taken into account) and the fitted
//! `V_c` is more than three standard errors from zero. Where the current model's error is
//! coloured (another error dominates it: the coefficients absorbed part of the current) and
//! the extended model's is white, the regression is that of the extended model's partial
//! residual (its error plus the current's own contribution to the output).

use crate::diagnose::effect::{
    CandidateFit, Context, Effect, Signature, VehicleParamSpec, fmt_num,
};
use crate::diagnose::nominal::data_start;
use crate::diagnose::symptoms::effective_samples;
use crate::diagnose::wrap::{DynModel, Extension, Inner, Names, Wrapped};
use crate::error::{Error, Result};
use crate::model::{Equations, OeModel, ParamSpec};
use auv_core::Real;

/// The `ocean_current` effect.
#[derive(Debug, Clone, Copy, Default)]
pub struct OceanCurrent;

struct OverGround {
    /// Input index of the measured heading.
    heading: usize,
    /// `(output index, state index, true for v (sin), false for u (cos))`.
    channels: Vec<(usize, usize, bool)>,
    states: Vec<String>,
}

impl Extension for OverGround {
    #[inline(always)]
    fn output<T: Real>(&self, inner: &Inner<T>, x: &[T], u: &[T], own: &[T], y: &mut [T])
    where
        DynModel: Equations<T>,
    {
        inner.output(x, u, y);
        let d = own[1] - u[self.heading];
        for &(c, _, is_v) in &self.channels {
            y[c] += own[0] * if is_v { d.sin() } else { d.cos() };
        }
    }
    fn init(&self, first: &dyn Fn(&str) -> Option<f64>, own: &[f64], x0: &mut [f64]) {
        let psi = first("psi").unwrap_or(0.0);
        for &(_, i, is_v) in &self.channels {
            let d = own[1] - psi;
            let c = own[0] * if is_v { d.sin() } else { d.cos() };
            if let Some(v) = first(&self.states[i]) {
                x0[i] = v - c;
            }
        }
    }
}

/// The velocity outputs that are also states: `(output, state, is_v)`.
fn velocity_channels(model: &dyn OeModel) -> Vec<(usize, usize, bool)> {
    let states = model.states();
    model
        .outputs()
        .iter()
        .enumerate()
        .filter_map(|(c, o)| {
            let i = states.iter().position(|s| s == o)?;
            match o.as_str() {
                "u" => Some((c, i, false)),
                "v" => Some((c, i, true)),
                _ => None,
            }
        })
        .collect()
}

/// Least squares of `e = a cos psi + b sin psi + c`: `(a, b, se_amplitude)`, with the
/// standard error inflated for the residual's lag-one autocorrelation.
pub fn heading_regression(pairs: &[(f64, f64)], lag1: f64) -> Option<(f64, f64, f64)> {
    if pairs.len() < 10 {
        return None;
    }
    let mut ata = nalgebra::Matrix3::<f64>::zeros();
    let mut atb = nalgebra::Vector3::<f64>::zeros();
    for &(psi, e) in pairs {
        let row = nalgebra::Vector3::new(psi.cos(), psi.sin(), 1.0);
        ata += row * row.transpose();
        atb += row * e;
    }
    let inv = ata.try_inverse()?;
    let th = inv * atb;
    let ss: f64 = pairs
        .iter()
        .map(|&(psi, e)| {
            let f = th[0] * psi.cos() + th[1] * psi.sin() + th[2];
            (e - f) * (e - f)
        })
        .sum();
    let n = pairs.len() as f64;
    let s2 = ss / (n - 3.0).max(1.0);
    let inflate = n / effective_samples(pairs.len(), lag1).max(1.0);
    let amp = th[0].hypot(th[1]).max(1e-300);
    // Variance of the amplitude by the delta method.
    let g = nalgebra::Vector2::new(th[0] / amp, th[1] / amp);
    let c = inv.fixed_view::<2, 2>(0, 0) * s2 * inflate;
    let var = (g.transpose() * c * g)[(0, 0)];
    Some((th[0], th[1], var.max(0.0).sqrt()))
}

fn residual_pairs(ctx: &Context, channel: &str) -> (Vec<(f64, f64)>, f64) {
    let mut pairs = Vec::new();
    let mut lag = (0.0, 0.0);
    for (k, e) in ctx.train.iter().enumerate() {
        let (Some(res), Some(psi)) = (ctx.residual(k, channel), e.channel("psi")) else {
            continue;
        };
        let mut prev: Option<f64> = None;
        for (r, p) in res.iter().zip(psi) {
            if r.is_finite() && p.is_finite() {
                pairs.push((*p, *r));
                if let Some(q) = prev {
                    lag.0 += q * r;
                }
                lag.1 += r * r;
                prev = Some(*r);
            }
        }
    }
    (pairs, if lag.1 > 0.0 { lag.0 / lag.1 } else { 0.0 })
}

/// Lag-one autocorrelation above which a residual is a dynamic error rather than noise.
const COLOURED: f64 = 0.5;

/// `(psi, partial residual)` of the candidate's output `c` (its residual plus the current's
/// own contribution: the output at the fitted `V_c` minus the output at `V_c = 0`, same
/// initial state), with the lag-one autocorrelation of the residual itself.
fn partial_pairs(fit: &CandidateFit, c: usize) -> Option<(Vec<(f64, f64)>, f64)> {
    let j = fit.report.param_names.iter().position(|n| n == "V_c")?;
    let mut still = fit.report.params.clone();
    still[j] = 0.0;
    let control = crate::sim::default_step_control();
    let name = fit.model.outputs().get(c)?.clone();
    let (mut pairs, mut lag) = (Vec::new(), (0.0, 0.0));
    for (k, e) in fit.train.iter().enumerate() {
        let x0 = fit.report.initial_states.get(k)?;
        let with = crate::sim::simulate(&**fit.model, e, &fit.report.params, x0, &[], &control)
            .ok()?
            .output(c);
        let without = crate::sim::simulate(&**fit.model, e, &still, x0, &[], &control)
            .ok()?
            .output(c);
        let (Some(m), Some(psi)) = (e.channel(&name), e.channel("psi")) else {
            continue;
        };
        let mut prev: Option<f64> = None;
        for i in 0..m.len().min(with.len()).min(without.len()).min(psi.len()) {
            let r = m[i] - with[i];
            if !(r.is_finite() && psi[i].is_finite() && without[i].is_finite()) {
                continue;
            }
            pairs.push((psi[i], r + with[i] - without[i]));
            if let Some(q) = prev {
                lag.0 += q * r;
            }
            lag.1 += r * r;
            prev = Some(r);
        }
    }
    let lag1 = if lag.1 > 0.0 { lag.0 / lag.1 } else { 0.0 };
    Some((pairs, lag1))
}

fn heading_span(ctx: &Context) -> f64 {
    ctx.train
        .iter()
        .filter_map(|e| e.channel("psi"))
        .map(|c| {
            let (lo, hi) = c
                .iter()
                .filter(|v| v.is_finite())
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                    (a.min(*v), b.max(*v))
                });
            hi - lo
        })
        .fold(0.0, f64::max)
}

/// `(V_c, beta_c)` from the regression coefficients of a `v` (`is_v`) or `u` residual.
fn current_from(a: f64, b: f64, is_v: bool) -> (f64, f64) {
    // v: V sin(beta - psi) = V sin(beta) cos(psi) - V cos(beta) sin(psi)
    // u: V cos(beta - psi) = V cos(beta) cos(psi) + V sin(beta) sin(psi)
    let (s, c) = if is_v { (a, -b) } else { (b, a) };
    (s.hypot(c), s.atan2(c))
}

impl Effect for OceanCurrent {
    fn name(&self) -> &'static str {
        "ocean_current"
    }

    fn applies(&self, ctx: &Context) -> std::result::Result<(), String> {
        if velocity_channels(&**ctx.model).is_empty() {
            return Err("the model has no u or v output".into());
        }
        if !ctx.has_column("psi") {
            return Err("needs the heading `psi` in the data".into());
        }
        if ctx.has_param("V_c")
            || ctx
                .vehicle
                .is_some_and(|v| v.model.paths().iter().any(|p| p.starts_with("current.")))
        {
            return Err("already in the model".into());
        }
        let span = heading_span(ctx);
        if span < core::f64::consts::FRAC_PI_2 {
            return Err(format!(
                "the heading spans only {:.0} deg (a current needs at least 90 deg to be told from a bias)",
                span.to_degrees()
            ));
        }
        Ok(())
    }

    fn extend(&self, inner: DynModel, _ctx: &Context) -> Result<DynModel> {
        let channels = velocity_channels(&*inner);
        if channels.is_empty() {
            return Err(Error::MissingColumn {
                model: inner.name(),
                column: "u or v".into(),
            });
        }
        let own = vec![
            ParamSpec::bounded("V_c", 0.05, 0.0, f64::INFINITY),
            ParamSpec::free("beta_c", 0.0),
        ];
        let mut names = Names::of(&*inner, self.name(), own);
        let heading = names.add_input("psi")?;
        let states = names.states.clone();
        Ok(Wrapped::wrap(
            inner,
            names,
            OverGround {
                heading,
                channels,
                states,
            },
        ))
    }

    fn vehicle_params(&self, ctx: &Context) -> Option<Vec<VehicleParamSpec>> {
        ctx.vehicle?;
        let start = self.starts(ctx).pop().unwrap_or_else(|| vec![0.05, 0.0]);
        Some(vec![
            VehicleParamSpec {
                path: "current.speed_mps".into(),
                spec: ParamSpec::bounded("V_c", start[0], 0.0, f64::INFINITY),
            },
            VehicleParamSpec {
                path: "current.direction_rad".into(),
                spec: ParamSpec::free("beta_c", start[1]),
            },
        ])
    }

    fn describe(&self, _ctx: &Context, own: &[(String, f64, f64)]) -> String {
        format!(
            "ocean current {} m/s towards {:.0} deg",
            fmt_num(own[0].1),
            own[1].1.to_degrees().rem_euclid(360.0)
        )
    }

    fn starts(&self, ctx: &Context) -> Vec<Vec<f64>> {
        let channels = velocity_channels(&**ctx.model);
        let outputs = ctx.model.outputs();
        let mut best = (0.05, 0.0);
        if let Some(&(c, _, is_v)) = channels.first() {
            let (pairs, lag1) = residual_pairs(ctx, &outputs[c]);
            if let Some((a, b, _)) = heading_regression(&pairs, lag1) {
                best = current_from(a, b, is_v);
            }
        }
        vec![vec![best.0.max(0.02), best.1]]
    }

    /// The current's start with the model's coefficients estimated from the data with that
    /// current taken out of the velocities (the relative velocities the equations act on),
    /// by the nominal fit's start method ([`data_start`]). The current model's
    /// coefficients, fitted to over-ground velocities, can lie in a valley the extended fit
    /// does not leave: steering records with a 0.15 m/s current gave `a11 = -77, a12 = -100,
    /// a21 = 56, a22 = 75` (truth -0.9, -1.1, -0.25, -1.2) at twenty times the truth's
    /// training cost, from the current model's fit as from the HUGIN start, even with the
    /// current held at its start. Not for a vehicle file (its current acts in its
    /// equations).
    fn full_start(&self, ctx: &Context) -> Option<Vec<f64>> {
        if ctx.vehicle.is_some() {
            return None;
        }
        let current = self.starts(ctx).pop()?;
        let (vc, beta) = (current[0], current[1]);
        let mut relative = Vec::with_capacity(ctx.train.len());
        for e in ctx.train {
            let psi = e.channel("psi")?;
            let mut r = e.clone();
            for &(_, _, is_v) in &velocity_channels(&**ctx.model) {
                let name = if is_v { "v" } else { "u" };
                let x = e.channel(name)?;
                let w = x
                    .iter()
                    .zip(psi)
                    .map(|(x, p)| {
                        let d = beta - p;
                        x - vc * if is_v { d.sin() } else { d.cos() }
                    })
                    .collect();
                r.insert(name, w).ok()?;
            }
            relative.push(r);
        }
        let names: Vec<String> = ctx.model.params().into_iter().map(|s| s.name).collect();
        let mut start = ctx.params.to_vec();
        for (n, v) in data_start(ctx.model, ctx.base_model, &relative)? {
            if let Some(j) = names.iter().position(|m| *m == n) {
                start[j] = v;
            }
        }
        start.extend([vc, beta]);
        start.iter().all(|v| v.is_finite()).then_some(start)
    }

    fn signature(&self, ctx: &Context, fit: &CandidateFit) -> Signature {
        let channels = velocity_channels(&**ctx.model);
        let outputs = ctx.model.outputs();
        let Some(&(c, _, _)) = channels.first() else {
            return Signature::new(false, "no velocity output");
        };
        let (pairs, lag1) = residual_pairs(ctx, &outputs[c]);
        let Some((a, b, se)) = heading_regression(&pairs, lag1) else {
            return Signature::new(false, "too few samples with heading");
        };
        let amp = a.hypot(b);
        let z = if se > 0.0 { amp / se } else { f64::INFINITY };
        let (vc, vse) = fit.own("V_c");
        let (beta, _) = fit.own("beta_c");
        let zf = if vse > 0.0 { vc / vse } else { f64::INFINITY };
        let mut text = format!(
            "the {} error follows heading: amplitude {} m/s ({:.1} standard errors) over a heading span of {:.0} deg; V_c = {} m/s towards {:.0} deg",
            outputs[c],
            fmt_num(amp),
            z,
            heading_span(ctx).to_degrees(),
            fmt_num(vc),
            beta.to_degrees().rem_euclid(360.0)
        );
        let mut follows = z > 3.0;
        // A nominal error dominated by another model error (coloured: the current model's
        // coefficients absorbed part of the current) hides the heading pattern in the
        // nominal's residual. Then the candidate's own residual decides: where the extended
        // model leaves a white error, its partial residual (that error plus the current's
        // own contribution to the output) must follow heading.
        if !follows
            && lag1 > COLOURED
            && let Some((partial, lag_c)) = partial_pairs(fit, c)
            && lag_c < COLOURED
            && let Some((a2, b2, se2)) = heading_regression(&partial, lag_c)
        {
            let z2 = if se2 > 0.0 {
                a2.hypot(b2) / se2
            } else {
                f64::INFINITY
            };
            follows = z2 > 3.0;
            text.push_str(&format!(
                "; the nominal error is coloured (lag-one autocorrelation {lag1:.2}), the extended model's is not ({lag_c:.2}), and its partial residual follows heading: amplitude {} m/s ({z2:.1} standard errors)",
                fmt_num(a2.hypot(b2))
            ));
        }
        Signature::new(follows && zf > 3.0, text)
    }
}
