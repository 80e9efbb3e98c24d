//! Steady straight level motion of the 6-DOF vehicle.

use super::{NewtonParams, NewtonReport, Target, TrimSpec, solve_trim};
use crate::actuators::{Actuator, MAX_ACTUATORS};
use crate::error::Error;
use crate::system::Dynamics;
use crate::vehicle::{Vehicle, idx};
use nalgebra::SVector;

/// A trimmed operating point of the 6-DOF vehicle (see [`trim_straight_with`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StraightTrim {
    /// The trimmed state: position zero, heading as asked, actuator states at their commands.
    pub x: SVector<f64, 20>,
    /// The actuator commands (input vector): rev/s, rad.
    pub u: SVector<f64, 8>,
    /// Common propeller command, rev/s (positive: thrust forward).
    pub n_rps: f64,
    /// Pitch, rad.
    pub theta_rad: f64,
    /// Roll, rad (balances the propeller torque against the metacentric moment).
    pub phi_rad: f64,
    /// Heave velocity, m/s (`w = u tan(theta)` when level without roll).
    pub w_mps: f64,
    /// Sway velocity, m/s.
    pub v_mps: f64,
    /// Stern-plane command (SNAME: positive pitches the bow down), rad; `None` without
    /// pitch-effective fins.
    pub delta_s_rad: Option<f64>,
    /// Rudder command (SNAME: positive turns the bow to port), rad; `None` without
    /// yaw-effective fins.
    pub delta_r_rad: Option<f64>,
    /// Newton iterations (both stages) and final residual.
    pub report: NewtonReport,
}

/// Up to two targets (command and state) per actuator.
struct Group {
    targets: [(Target, f64); 2 * MAX_ACTUATORS],
    len: usize,
    /// The actuator with weight magnitude one (reads back the group command).
    lead: usize,
    lead_weight: f64,
}

impl Group {
    /// The actuators with non-zero `weight(i)`, normalised to a largest magnitude of one.
    fn new(actuators: &[Actuator], weight: impl Fn(&Actuator) -> f64) -> Option<Group> {
        let w: [f64; MAX_ACTUATORS] =
            core::array::from_fn(|i| actuators.get(i).map_or(0.0, &weight));
        let (lead, wmax) = w.iter().enumerate().fold((0, 0.0_f64), |(k, m), (i, v)| {
            if v.abs() > m { (i, v.abs()) } else { (k, m) }
        });
        if wmax == 0.0 {
            return None;
        }
        let mut g = Group {
            targets: [(Target::State(0), 0.0); 2 * MAX_ACTUATORS],
            len: 0,
            lead,
            lead_weight: w[lead] / wmax,
        };
        for (i, &wi) in w.iter().enumerate() {
            if wi.abs() > 1e-9 * wmax {
                g.targets[g.len] = (Target::Input(i), wi / wmax);
                g.targets[g.len + 1] = (Target::State(idx::ACT + i), wi / wmax);
                g.len += 2;
            }
        }
        Some(g)
    }

    fn targets(&self) -> &[(Target, f64)] {
        &self.targets[..self.len]
    }

    fn value(&self, u: &SVector<f64, 8>) -> f64 {
        u[self.lead] / self.lead_weight
    }
}

/// Fin effectiveness about body axis `axis` (4 pitch, 5 yaw): the moment per rad of
/// deflection up to the dynamic pressure, with the sign flipped so that a positive group
/// command is a positive SNAME `delta_s` (bow down) or `delta_r` (bow to port).
fn fin_moment(a: &Actuator, axis: usize) -> f64 {
    match a {
        Actuator::Fin(f) => -a.allocation_column()[axis] * f.area_m2 * f.cl_delta,
        Actuator::Thruster(_) | Actuator::Wrench(_) => 0.0,
    }
}

/// Steady straight level motion at surge speed `speed_mps` with heading zero and the default
/// solver settings: see [`trim_straight_with`].
pub fn trim_straight(vehicle: &Vehicle, speed_mps: f64) -> Result<StraightTrim, Error> {
    trim_straight_with(vehicle, speed_mps, 0.0, &NewtonParams::default())
}

/// Steady straight level motion at body surge speed `u = speed_mps` (over ground; with a
/// current set on the vehicle the trim holds the over-ground speed) and heading `psi_rad`.
///
/// Solved for (a common command per actuator group, each actuator state equal to its
/// command):
/// - the propeller speed `n` of every thruster pointing along the body x axis (`|d_x| >=
///   0.9`; other thrusters stay at zero), against the surge row `u' = 0`;
/// - pitch `theta`, heave velocity `w` and the stern-plane command `delta_s` (every fin with
///   a pitch moment, weighted by its moment per rad), against `w' = 0`, `q' = 0` and the level
///   condition `z' = 0`: they balance `W - B`, CG/CB offsets and the fin and hull lift;
/// - roll `phi`, sway `v` and the rudder command `delta_r` (fins with a yaw moment), against
///   `v' = 0`, `p' = 0`, `r' = 0`: they balance the propeller torque.
///
/// For a neutrally buoyant vehicle with the CG below the CB and a symmetric hull, all but `n`
/// and a small roll come out zero. Without stern planes or rudder the rows outnumber the
/// unknowns; the least-squares trim then converges only when the remaining unknowns suffice.
/// A first stage solves `n` alone from the surge row, starting at half the propeller limit.
///
/// Errors: [`Error::MissingActuator`] without a propeller; [`Error::TrimSaturated`] when the
/// trim needs a command beyond an actuator limit; [`Error::TrimNotConverged`] otherwise.
pub fn trim_straight_with(
    vehicle: &Vehicle,
    speed_mps: f64,
    psi_rad: f64,
    params: &NewtonParams,
) -> Result<StraightTrim, Error> {
    let acts = vehicle.actuators();
    let prop = Group::new(acts, |a| match a {
        Actuator::Thruster(t) if t.direction[0].abs() >= 0.9 => t.direction[0].signum(),
        _ => 0.0,
    })
    .ok_or(Error::MissingActuator { kind: "propeller" })?;
    let pitch = Group::new(acts, |a| fin_moment(a, 4));
    let yaw = Group::new(acts, |a| fin_moment(a, 5));

    let mut x = SVector::<f64, 20>::zeros();
    x[idx::U] = speed_mps;
    x[idx::PSI] = psi_rad;
    let mut u = SVector::<f64, 8>::zeros();
    let n_max = prop
        .targets()
        .iter()
        .filter_map(|(t, _)| match t {
            Target::Input(i) => Some(acts[*i].limit()),
            Target::State(_) => None,
        })
        .fold(f64::INFINITY, f64::min);
    let n0 = 0.5 * n_max * if speed_mps < 0.0 { -1.0 } else { 1.0 };
    for &(t, w) in prop.targets() {
        match t {
            Target::Input(i) => u[i] = w * n0,
            Target::State(s) => x[s] = w * n0,
        }
    }

    let fail = |x: &SVector<f64, 20>, u: &SVector<f64, 8>| -> Error {
        for (i, a) in acts.iter().enumerate() {
            if u[i].abs() > a.limit() {
                return Error::TrimSaturated {
                    actuator: i,
                    command: u[i],
                    limit: a.limit(),
                };
            }
        }
        let f = vehicle.f::<f64>(x, u);
        let residual = [idx::U, idx::V, idx::W, idx::P, idx::Q, idx::R, idx::Z]
            .iter()
            .fold(0.0_f64, |m, &r| m.max(f[r].abs()));
        Error::TrimNotConverged {
            speed_mps,
            residual,
        }
    };

    let stage1 = TrimSpec {
        linked: &[prop.targets()],
        residual_rows: &[idx::U],
        ..TrimSpec::default()
    };
    let r1 = solve_trim(vehicle, &mut x, &mut u, &stage1, params).map_err(|_| fail(&x, &u))?;

    let mut linked: [&[(Target, f64)]; 3] = [prop.targets(), &[], &[]];
    let mut nl = 1;
    for g in [&pitch, &yaw].into_iter().flatten() {
        linked[nl] = g.targets();
        nl += 1;
    }
    let stage2 = TrimSpec {
        free_states: &[idx::THETA, idx::W, idx::PHI, idx::V],
        linked: &linked[..nl],
        residual_rows: &[idx::U, idx::V, idx::W, idx::P, idx::Q, idx::R, idx::Z],
        ..TrimSpec::default()
    };
    let r2 = solve_trim(vehicle, &mut x, &mut u, &stage2, params).map_err(|_| fail(&x, &u))?;

    Ok(StraightTrim {
        x,
        u,
        n_rps: prop.value(&u),
        theta_rad: x[idx::THETA],
        phi_rad: x[idx::PHI],
        w_mps: x[idx::W],
        v_mps: x[idx::V],
        delta_s_rad: pitch.as_ref().map(|g| g.value(&u)),
        delta_r_rad: yaw.as_ref().map(|g| g.value(&u)),
        report: NewtonReport {
            iterations: r1.iterations + r2.iterations,
            residual: r2.residual,
        },
    })
}
