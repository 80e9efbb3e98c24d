//! `coupling`: a cross-coupling between the decoupled subsystems, read from the measured
//! signals of the other subsystem (used as inputs, so the candidate adds no states):
//!
//! - `steering` with a roll angle `phi` in the data: roll-induced sway and yaw,
//!   `v' += Y_phi phi`, `r' += N_phi phi` (a heeled hull and tilted rudder give a sway force
//!   and yaw moment; per unit mass and inertia, 1/s^2 per rad).
//! - `speed` with a yaw rate `r` in the data: the surge speed drops in turns,
//!   `u' += X_rr r^2` (the added-mass coupling `(m - Y_vdot) v r` and the drag of the drifting
//!   hull, in lumped form, per unit mass: m/s^2 per (rad/s)^2).
//!
//! - a 6-DOF vehicle file: the linear cross-derivatives the file lacks (at zero), `Y_r` and
//!   `N_v` when the yaw rate varies, `Z_q` and `M_w` when the pitch rate varies, freed in the
//!   vehicle's own equations (SNAME units, N s or N s/m), except those of a row whose linear
//!   damping fades with speed (not identifiable at cruise). When the file drops the Munk
//!   moments (`drop_munk_moments`), the candidate is instead the share `f_munk` of them that
//!   acts (0..1, the `added_mass.munk_fraction` of `C_A`), alone: the cross-derivatives are
//!   nearly collinear with it at cruise speed. A fitted share may leave the straight run
//!   unstable, as it leaves a real hull: the plausibility check says so in a note instead of
//!   refusing the fit.
//!
//! Starts at zero. Signature: the coupling signal varies by more than three times its noise
//! level and at least one coefficient is more than three standard errors from zero.

use crate::diagnose::effect::{
    CandidateFit, Context, Effect, Signature, VehicleParamSpec, fmt_num,
};
use crate::diagnose::symptoms::robust_noise_std as data_noise_std;
use crate::diagnose::wrap::{DynModel, Extension, Inner, Names, Wrapped};
use crate::error::{Error, Result};
use crate::model::{Equations, ParamSpec};
use auv_core::Real;

/// The `coupling` effect.
#[derive(Debug, Clone, Copy, Default)]
pub struct Coupling;

/// How the coupling signal enters.
#[derive(Clone, Copy)]
enum Law {
    /// `dx[i] += p * s` for each target state.
    Linear,
    /// `dx[i] += p * s^2`.
    Square,
}

struct Coupled {
    signal: usize,
    targets: Vec<usize>,
    law: Law,
}

impl Extension for Coupled {
    #[inline(always)]
    fn rhs<T: Real>(&self, inner: &Inner<T>, x: &[T], u: &[T], own: &[T], dx: &mut [T])
    where
        DynModel: Equations<T>,
    {
        inner.rhs(x, u, dx);
        let s = u[self.signal];
        let s = match self.law {
            Law::Linear => s,
            Law::Square => s * s,
        };
        for (k, &i) in self.targets.iter().enumerate() {
            dx[i] += own[k] * s;
        }
    }
}

/// For a vehicle file: the linear cross-derivatives (`Y_r`, `N_v` in the horizontal plane,
/// `Z_q`, `M_w` in the vertical) the file has at zero, for the planes whose rates vary in
/// the data.
fn vehicle_terms(ctx: &Context) -> Vec<VehicleParamSpec> {
    let Some(vf) = ctx.vehicle else {
        return Vec::new();
    };
    let varies = |c: &str| {
        let (std, noise) = signal_stats(ctx, c);
        ctx.has_column(c) && std > 3.0 * noise
    };
    let mut out = Vec::new();
    // The Munk moments a file drops: one fraction of the added-mass terms it leaves out.
    let munk = "added_mass.munk_fraction";
    if vf.model.vehicle().vehicle().drops_munk_moments()
        && !vf.model.paths().iter().any(|p| p == munk)
        && (varies("r") || varies("q"))
    {
        out.push(VehicleParamSpec {
            path: munk.into(),
            spec: ParamSpec::bounded("f_munk", 0.0, 0.0, 1.0),
        });
    }
    // Then the share alone: the cross-derivatives beside it are nearly collinear with it at
    // cruise speed (a Munk moment is an `N_v` times `u`). Freed together on REMUS, they
    // biased the share by +0.0025 (0.0123 for 0.01, 0.0532 for 0.05; alone 0.0104, 0.0502)
    // and let the candidate mimic a rudder dead time or lag.
    if !out.is_empty() {
        return out;
    }
    let d = vf.model.vehicle().vehicle().damping();
    for (rate, terms) in [("r", ["Y_r", "N_v"]), ("q", ["Z_q", "M_w"])] {
        if !varies(rate) {
            continue;
        }
        for t in terms {
            let path = format!("damping.linear.{t}");
            let Ok(p) =
                auv_core::vehicle::param::VehicleParam::parse(&path, vf.model.vehicle().vehicle())
            else {
                continue;
            };
            // A derivative of a row whose linear damping fades with speed (REMUS's sway,
            // `exp(-3 U)`) is scaled by the same factor: at cruise it is not identifiable.
            let fades = matches!(p, auv_core::vehicle::param::VehicleParam::Linear(i, _)
                if d.decay_rate_spm() != 0.0 && d.decay_dofs()[i]);
            if !fades
                && vf.model.vehicle().nominal(p) == Some(0.0)
                && !vf.model.paths().contains(&path)
            {
                out.push(VehicleParamSpec {
                    path,
                    spec: ParamSpec::free(t, 0.0),
                });
            }
        }
    }
    out
}

/// `name = value (z se)` for each `(name, value, standard error)`, comma separated.
fn with_se<'a>(own: impl IntoIterator<Item = &'a (String, f64, f64)>) -> String {
    own.into_iter()
        .map(|(n, v, s)| format!("{n} = {} ({:.1} se)", fmt_num(*v), v.abs() / s))
        .collect::<Vec<_>>()
        .join(", ")
}

/// `(signal column, [(target state, parameter name)], law)`.
type Plan = (&'static str, Vec<(&'static str, &'static str)>, Law);

/// The coupling plan for the nominal model.
fn plan(base: &str) -> Option<Plan> {
    match base {
        "steering" => Some(("phi", vec![("v", "Y_phi"), ("r", "N_phi")], Law::Linear)),
        "speed" => Some(("r", vec![("u", "X_rr")], Law::Square)),
        _ => None,
    }
}

fn signal_stats(ctx: &Context, name: &str) -> (f64, f64) {
    let v = ctx.pooled(name);
    let n = v.len().max(1) as f64;
    let mean = v.iter().sum::<f64>() / n;
    let std = (v.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / n).sqrt();
    let (mut acc, mut cnt) = (0.0, 0usize);
    for e in ctx.train {
        if let Some(c) = e.channel(name)
            && let Some(s) = data_noise_std(e.t(), c)
        {
            acc += s * s * c.len() as f64;
            cnt += c.len();
        }
    }
    (
        std,
        if cnt > 0 {
            (acc / cnt as f64).sqrt()
        } else {
            0.0
        },
    )
}

impl Effect for Coupling {
    fn name(&self) -> &'static str {
        "coupling"
    }

    fn applies(&self, ctx: &Context) -> std::result::Result<(), String> {
        if ctx.vehicle.is_some() {
            if vehicle_terms(ctx).is_empty() {
                return Err(
                    "the vehicle file has every cross-derivative of the varying planes".into(),
                );
            }
            return Ok(());
        }
        let (signal, targets, _) =
            plan(ctx.base_model).ok_or("no coupling candidate for this model")?;
        if !ctx.has_column(signal) {
            return Err(format!(
                "needs `{signal}` of the coupled subsystem in the data"
            ));
        }
        if ctx.model.inputs().iter().any(|i| i == signal) || ctx.has_param(targets[0].1) {
            return Err("already in the model".into());
        }
        Ok(())
    }

    fn extend(&self, inner: DynModel, ctx: &Context) -> Result<DynModel> {
        let missing = || Error::MissingColumn {
            model: inner.name(),
            column: "a coupling signal".into(),
        };
        let (signal, targets, law) = plan(ctx.base_model).ok_or_else(missing)?;
        let own = targets
            .iter()
            .map(|(_, p)| ParamSpec::free(*p, 0.0))
            .collect();
        let mut names = Names::of(&*inner, self.name(), own);
        let idx = targets
            .iter()
            .map(|(s, _)| names.state(s))
            .collect::<Option<Vec<_>>>()
            .ok_or_else(missing)?;
        let signal = names.add_input(signal)?;
        let ext = Coupled {
            signal,
            targets: idx,
            law,
        };
        Ok(Wrapped::wrap(inner, names, ext))
    }

    fn vehicle_params(&self, ctx: &Context) -> Option<Vec<VehicleParamSpec>> {
        ctx.vehicle.map(|_| vehicle_terms(ctx))
    }

    fn describe(&self, ctx: &Context, own: &[(String, f64, f64)]) -> String {
        let (munk, rest): (Vec<_>, Vec<_>) = own.iter().partition(|p| p.0 == "f_munk");
        let mut parts = Vec::new();
        if let Some((_, f, _)) = munk.first() {
            parts.push(format!(
                "the Munk moments the vehicle file drops act at {:.1}% of their potential-flow \
                 value (f_munk = {})",
                100.0 * f,
                fmt_num(*f)
            ));
        }
        if !rest.is_empty() {
            let what = if ctx.vehicle.is_some() {
                "cross-derivatives the file lacks"
            } else {
                "coupling terms"
            };
            parts.push(format!("{what}: {}", with_se(rest)));
        }
        parts.join("; ")
    }

    fn starts(&self, ctx: &Context) -> Vec<Vec<f64>> {
        if ctx.vehicle.is_some() {
            return vec![vec![0.0; vehicle_terms(ctx).len()]];
        }
        let n = plan(ctx.base_model).map_or(0, |p| p.1.len());
        vec![vec![0.0; n]]
    }

    fn signature(&self, ctx: &Context, fit: &CandidateFit) -> Signature {
        if ctx.vehicle.is_some() {
            let significant = fit.own.iter().any(|(_, v, s)| v.abs() > 3.0 * s);
            return Signature::new(
                significant,
                format!("terms the vehicle file lacks: {}", with_se(fit.own)),
            );
        }
        let Some((signal, _, _)) = plan(ctx.base_model) else {
            return Signature::new(false, "no coupling for this model");
        };
        let (std, noise) = signal_stats(ctx, signal);
        let significant = fit.own.iter().any(|(_, v, s)| v.abs() > 3.0 * s);
        Signature::new(
            std > 3.0 * noise && significant,
            format!(
                "{signal} varies ({:.1} times its noise) and drives the model: {}",
                if noise > 0.0 {
                    std / noise
                } else {
                    f64::INFINITY
                },
                with_se(fit.own)
            ),
        )
    }
}
