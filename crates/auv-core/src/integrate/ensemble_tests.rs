//! The ensemble RK4 against the scalar RK4, member by member, bit for bit.

use super::*;
use crate::integrate::{Integrator, Rk4};
use crate::plain::Plain6Dof;
use crate::system::System;
use crate::vehicle::{Current, Vehicle, VehicleParams};
use std::vec::Vec;

/// The scalar reference: [`Rk4`] stepping member `m` alone (never near `t_stop`, so every
/// step is `h`), its state after each step; stops after the step that fails.
fn scalar_run<S, const NX: usize, const NU: usize>(
    model: &S,
    x0: SVector<f64, NX>,
    input: impl Fn(u64) -> SVector<f64, NU>,
    h: f64,
    steps: u64,
) -> (Vec<SVector<f64, NX>>, Option<u64>)
where
    S: System<State = SVector<f64, NX>, Input = SVector<f64, NU>>,
{
    let mut rk = Rk4::rk4(h, &x0);
    let (mut t, mut x) = (0.0, x0);
    let mut out = Vec::new();
    for s in 0..steps {
        let r = rk.step(model, &mut t, &mut x, &input(s), f64::INFINITY);
        out.push(x);
        if r.is_err() {
            return (out, Some(s));
        }
    }
    (out, None)
}

fn same_bits<const NX: usize>(a: &SVector<f64, NX>, b: &SVector<f64, NX>) -> bool {
    a.iter()
        .zip(b.iter())
        .all(|(p, q)| p.to_bits() == q.to_bits())
}

/// Members in groups of `L` lanes through [`rk4_step`]: after every step every lane holds
/// the bits of its member's scalar state (padding lanes repeat the last member).
fn check_width<M, const NX: usize, const NU: usize, const L: usize>(
    model: &M,
    x0: &[SVector<f64, NX>],
    input: &impl Fn(usize, u64) -> SVector<f64, NU>,
    h: f64,
    steps: u64,
) where
    M: Dynamics<NX, NU> + System<State = SVector<f64, NX>, Input = SVector<f64, NU>>,
{
    let want: Vec<_> = (0..x0.len())
        .map(|m| scalar_run(model, x0[m], |s| input(m, s), h, steps))
        .collect();
    for first in (0..x0.len()).step_by(L) {
        let member = |l: usize| (first + l).min(x0.len() - 1);
        let mut x = SVector::<Lanes<L>, NX>::from_fn(|i, _| {
            Lanes(core::array::from_fn(|l| x0[member(l)][i]))
        });
        for s in 0..steps {
            let u = SVector::<Lanes<L>, NU>::from_fn(|i, _| {
                Lanes(core::array::from_fn(|l| input(member(l), s)[i]))
            });
            let bad = rk4_step(model, &mut x, &u, h);
            for l in 0..L {
                let m = member(l);
                let (traj, fail) = &want[m];
                if s as usize >= traj.len() {
                    continue;
                }
                let got = SVector::<f64, NX>::from_fn(|i, _| x[i].0[l]);
                assert!(
                    same_bits(&got, &traj[s as usize]),
                    "L {L}, member {m}, step {s}: {got:?} vs {:?}",
                    traj[s as usize]
                );
                assert_eq!(
                    bad >> l & 1 != 0,
                    *fail == Some(s),
                    "L {L} member {m} step {s}"
                );
            }
        }
    }
}

fn check_widths<M, const NX: usize, const NU: usize>(
    model: &M,
    x0: &[SVector<f64, NX>],
    input: &impl Fn(usize, u64) -> SVector<f64, NU>,
    h: f64,
    steps: u64,
) where
    M: Dynamics<NX, NU> + System<State = SVector<f64, NX>, Input = SVector<f64, NU>>,
{
    check_width::<M, NX, NU, 1>(model, x0, input, h, steps);
    check_width::<M, NX, NU, 2>(model, x0, input, h, steps);
    check_width::<M, NX, NU, 4>(model, x0, input, h, steps);
    check_width::<M, NX, NU, 8>(model, x0, input, h, steps);
}

/// Eight plain 6-DOF members (Matsya 2.0) from different attitudes and velocities, each with
/// its own force schedule (signs switching at member-dependent steps): 3000 steps of 20 ms.
#[test]
fn plain_lanes_are_scalar_runs() {
    let model = Plain6Dof::matsya2();
    let x0: Vec<SVector<f64, 12>> = (0..8)
        .map(|m| {
            let f = m as f64;
            SVector::from_fn(|i, _| match i {
                3..=5 => 0.1 * (f - 3.5) * (i as f64 - 2.0),
                6 => 0.2 * f - 0.5,
                7..=11 => 0.05 * (f - 4.0) / (i as f64 - 5.0),
                _ => f,
            })
        })
        .collect();
    let input = |m: usize, s: u64| {
        let sign = if s < 400 + 250 * m as u64 { 1.0 } else { -1.0 };
        let a = 1.0 + 0.3 * m as f64;
        SVector::<f64, 6>::from_column_slice(&[
            20.0 * a * sign,
            3.0 * a,
            -2.0 * sign,
            0.1 * a,
            -0.2 * sign,
            0.3 * a * sign,
        ])
    };
    check_widths(&model, &x0, &input, 0.02, 3000);
}

fn vehicle_file(name: &str) -> VehicleParams {
    let path = std::format!("{}/../../vehicles/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    toml::from_str(&std::fs::read_to_string(&path).expect("vehicle file")).expect("parses")
}

/// Eight members of a vehicle: from rest and in pure sway (without a current, both take
/// the hull lift's `u_r = w_r = 0` branch in the first stage, beside lanes that do not),
/// and at different speeds, headings and depths; commands per actuator of 1.3 times its
/// limit (saturated) or fractions of it, switching sign at member-dependent steps (forward
/// and reverse thrust, rudder zig-zags). 3000 steps of 20 ms.
fn check_vehicle(params: &VehicleParams, current: Current) {
    let vehicle = Vehicle::new(params).expect("builds").with_current(current);
    let x0: Vec<SVector<f64, 20>> = (0..8)
        .map(|m| {
            let f = m as f64;
            if m == 0 {
                Vehicle::state_euler([0.0; 6], [0.0; 6])
            } else if m == 1 {
                Vehicle::state_euler(
                    [1.0, 2.0, 3.0, 0.0, 0.0, 0.5],
                    [0.0, 0.5, 0.0, 0.0, 0.0, 0.0],
                )
            } else {
                Vehicle::state_euler(
                    [f, -f, 2.0 + f, 0.01 * f, -0.02 * f, 0.7 * f],
                    [0.3 * f, 0.02 * f, -0.01 * f, 0.0, 0.01, -0.02 * f],
                )
            }
        })
        .collect();
    let limits: Vec<f64> = vehicle.actuators().iter().map(|a| a.limit()).collect();
    let input = move |m: usize, s: u64| {
        SVector::<f64, 8>::from_fn(|i, _| {
            let Some(&lim) = limits.get(i) else {
                return 0.0;
            };
            let amp = [1.3, 0.6, -0.4, 1.3, 0.2, -1.3, 0.9, 0.05][(m + 3 * i) % 8];
            let period = 300 + 170 * m as u64 + 90 * i as u64;
            let sign = if (s / period).is_multiple_of(2) {
                1.0
            } else {
                -1.0
            };
            lim * amp * sign
        })
    };
    check_widths(&vehicle, &x0, &input, 0.02, 3000);
}

/// REMUS 100 (propeller, rudder, stern planes; hull lift, cross-flow strips), without and
/// with a current.
#[test]
fn remus_lanes_are_scalar_runs() {
    check_vehicle(&vehicle_file("remus100"), Current::NONE);
    check_vehicle(&vehicle_file("remus100"), Current::horizontal(0.3, 1.0));
}

/// REMUS 100 with rate limits on the propeller and the fins: lanes hit and leave the rate
/// limits at different steps.
#[test]
fn rate_limited_remus_lanes_are_scalar_runs() {
    let mut p = vehicle_file("remus100");
    for t in &mut p.thrusters {
        t.rate_limit_rps2 = Some(4.0);
    }
    for f in &mut p.fins {
        f.rate_limit_radps = Some(0.3);
    }
    check_vehicle(&p, Current::horizontal(0.3, 1.0));
}

/// The seeds' 6-DOF vehicles: Matsya 2.0 (six thrusters; and commanded by its wrench) and
/// Mako (thrusters). HUGIN 4500 and Gavia are lumped subsystem models, not 6-DOF vehicles.
#[test]
fn seed_vehicle_lanes_are_scalar_runs() {
    for name in ["matsya2", "matsya2_wrench", "mako"] {
        check_vehicle(&vehicle_file(name), Current::horizontal(0.2, -0.5));
    }
}

/// [`rk4_members`] at every width this processor runs, on 11 members (a padded last
/// group), one of which starts from a NaN state and fails on its first step: final states
/// and failures are the scalar ones, bit for bit.
#[test]
fn members_at_every_width_are_scalar_runs() {
    let model = Vehicle::new(&vehicle_file("remus100")).expect("builds");
    let x0: Vec<SVector<f64, 20>> = (0..11)
        .map(|m| {
            let mut x = Vehicle::state_euler([0.0, 0.0, 5.0, 0.0, 0.0, 0.3 * m as f64], [1.0; 6]);
            if m == 6 {
                x[3] = f64::NAN;
            }
            x
        })
        .collect();
    let input = |m: usize, s: u64| {
        let sign = if s < 100 * m as u64 { 1.0 } else { -1.0 };
        SVector::<f64, 8>::from_column_slice(&[
            20.0 - m as f64,
            0.4 * sign,
            -0.05 * m as f64,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
        ])
    };
    let steps = 1500;
    let want: Vec<_> = (0..x0.len())
        .map(|m| scalar_run(&model, x0[m], |s| input(m, s), 0.02, steps))
        .collect();
    let mut widths = std::vec![Width::Portable];
    if Width::detect() != Width::Portable {
        widths.push(Width::Avx2);
    }
    if Width::avx512_available() {
        widths.push(Width::Avx512);
    }
    for w in widths {
        let mut xs = x0.clone();
        let mut failed = std::vec![Some(7); xs.len()];
        rk4_members(w, &model, &mut xs, input, 0.02, steps, &mut failed);
        for m in 0..xs.len() {
            let (traj, fail) = &want[m];
            assert_eq!(failed[m], *fail, "{w:?} member {m}");
            assert!(same_bits(&xs[m], traj.last().unwrap()), "{w:?} member {m}");
        }
        assert_eq!(failed[6], Some(0));
    }
}

/// The per-actuator force ([`crate::actuators::Actuator::force`], used by the parameter
/// sensitivities) of REMUS's propeller and fins in four lanes of forward, reverse, zero and
/// saturated commands against each lane's scalar force, bit for bit.
#[test]
fn actuator_force_lanes_are_scalar() {
    let v = Vehicle::new(&vehicle_file("remus100")).expect("builds");
    let a = Lanes([30.0, -12.0, 0.0, 0.21]);
    let nu: [Lanes<4>; 6] =
        core::array::from_fn(|i| Lanes([1.2, -0.3, 0.0, 2.0]) * (i as f64 - 2.0));
    for act in v.actuators() {
        let got = act.force(a, &nu, &nu, 1026.0);
        for l in 0..4 {
            let nul = crate::lanes::extract(&nu, l);
            let want = act.force(a.0[l], &nul, &nul, 1026.0);
            for k in 0..6 {
                assert_eq!(
                    got[k].0[l].to_bits(),
                    want[k].to_bits(),
                    "{act:?} lane {l} {k}"
                );
            }
        }
    }
}
