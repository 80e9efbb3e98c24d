//! Sweep members run together, one per SIMD lane ([`Lanes`]): the scenarios of a group share
//! their vehicle except for [`MemberConsts`] (current, cross-flow drag), their RK4 step and
//! their sample times, and each lane computes bit for bit what [`Scenario::run`] computes for
//! its member.
//!
//! The integration is the scalar code at `L` lanes: [`simulate`] with the same breakpoints and
//! chunks, the same RK4 engine over the lanes' components ([`OdeState`] of a lane state), and
//! the vehicle's right-hand side written over [`Real`](crate::real::Real), whose choices
//! (saturation, rate limits, thruster direction) are lane-wise selections. The commands
//! (open-loop signals, zig-zags, PID ticks) are each member's own [`Schedule`] evaluated for its
//! lane at the segment starts, as the scalar run evaluates it. Where members cannot stay
//! together (their breakpoints differ, or one state stops being finite or diverges) the group
//! reports [`Together::Apart`] and its members are run alone, which gives the scalar result,
//! error message included.
//!
//! [`OdeState`]: crate::system::OdeState
//! [`Schedule`]: super::Schedule

use super::build::{IntegratorChoice, NU, NX, Scenario};
use super::closed_loop::FeedbackLoop;
use super::metrics::MetricState;
use super::run::{CHUNK, fill_row};
use crate::integrate::{InputSource, Rk4, simulate_inline};
use crate::lanes::Lanes;
use crate::system::System;
use crate::vehicle::{MemberConsts, Vehicle};
use alloc::vec::Vec;
use core::cell::Cell;
use nalgebra::SVector;

/// The vehicle of a group: shared parameters, one [`MemberConsts`] per lane.
struct LaneVehicle<const L: usize> {
    vehicle: Vehicle,
    mc: MemberConsts<Lanes<L>>,
}

impl<const L: usize> System for LaneVehicle<L> {
    type State = SVector<Lanes<L>, NX>;
    type Input = SVector<Lanes<L>, NU>;
    #[inline(always)]
    fn rhs(&self, _t: f64, x: &Self::State, u: &Self::Input, dxdt: &mut Self::State) {
        *dxdt = self.vehicle.f_with(x, u, &self.mc);
    }
}

/// Lane `l` of a lane vector.
#[inline(always)]
fn lane<const N: usize, const L: usize>(v: &SVector<Lanes<L>, N>, l: usize) -> SVector<f64, N> {
    SVector::from_fn(|i, _| v[i].0[l])
}

/// The commands of a group: member `l`'s schedule for lane `l`.
struct LaneSource<'s> {
    members: &'s mut [Scenario],
    /// Set when the members' breakpoints differ (the group cannot share its steps).
    mismatch: Cell<bool>,
}

impl<const L: usize> InputSource<LaneVehicle<L>> for LaneSource<'_> {
    fn input(&mut self, t_secs: f64, x: &SVector<Lanes<L>, NX>) -> SVector<Lanes<L>, NU> {
        let mut u = SVector::<Lanes<L>, NU>::from_element(Lanes::splat(0.0));
        for (l, m) in self.members.iter_mut().enumerate() {
            let ul = m.schedule.command(t_secs, &lane(x, l));
            for i in 0..NU {
                u[i].0[l] = ul[i];
            }
        }
        u
    }
    fn next_breakpoint(&self, t_secs: f64) -> f64 {
        let b = self.members[0].schedule.breakpoint_after(t_secs);
        if self.members[1..]
            .iter()
            .any(|m| m.schedule.breakpoint_after(t_secs).to_bits() != b.to_bits())
        {
            self.mismatch.set(true);
        }
        b
    }
}

/// How a group's run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Together {
    /// Every member ran to its end (its metric states hold the whole run).
    Done,
    /// `stop()` asked to stop.
    Stopped,
    /// The members cannot be run together (different steps, sample times or breakpoints, or
    /// a lane's state not finite or beyond the divergence bound): run them alone.
    Apart,
}

/// True when the scenarios can share lanes: the same fixed RK4 step, sample times and inputs,
/// and all or none with a current.
fn compatible(members: &[Scenario]) -> bool {
    let first = &members[0];
    matches!(first.integrator, IntegratorChoice::Rk4 { .. })
        && members.iter().all(|m| {
            m.integrator == first.integrator
                && m.sample_times == first.sample_times
                && m.n_inputs == first.n_inputs
                && m.columns.names == first.columns.names
                && m.vehicle.has_current() == first.vehicle.has_current()
        })
}

/// Runs the `L` scenarios `members` together, feeding member `l`'s output rows to its metric
/// states `states[l]`; `stop` is asked before each chunk of samples. Always inlined, down to
/// the right-hand side, so that the AVX2 caller's code holds all of it.
#[inline(always)]
pub(super) fn run_together<const L: usize>(
    members: &mut [Scenario],
    states: &mut [Vec<MetricState<'_>>],
    stop: &dyn Fn() -> bool,
) -> Together {
    assert!(
        members.len() == L && states.len() == L,
        "one scenario per lane"
    );
    if !compatible(members) {
        return Together::Apart;
    }
    let IntegratorChoice::Rk4 { step_secs } = members[0].integrator else {
        return Together::Apart;
    };
    let consts: [MemberConsts<f64>; L] =
        core::array::from_fn(|l| members[l].vehicle.member_consts());
    let sys = LaneVehicle {
        vehicle: members[0].vehicle.clone(),
        mc: MemberConsts {
            current_ned: core::array::from_fn(|i| {
                Lanes(core::array::from_fn(|l| consts[l].current_ned[i]))
            }),
            crossflow: core::array::from_fn(|i| {
                Lanes(core::array::from_fn(|l| consts[l].crossflow[i]))
            }),
        },
    };
    let mut x = SVector::<Lanes<L>, NX>::from_fn(|i, _| {
        Lanes(core::array::from_fn(|l| members[l].initial[i]))
    });
    for m in members.iter_mut() {
        m.schedule.reset();
    }
    let n_in = members[0].n_inputs;
    let refs = members[0].columns.references.clone();
    let times = members[0].sample_times;
    let mut row = alloc::vec![0.0; members[0].columns.len()];
    let mut integ = Rk4::rk4(step_secs, &x);
    let count = times.count();
    let mut window = Vec::with_capacity(CHUNK);
    let (mut t0, mut start) = (0.0, 0u64);
    // The same chunks as `Scenario::run`: each starts a segment (and a command) at its first
    // sample, so the lanes must take them where the scalar run does.
    while start < count {
        if stop() {
            return Together::Stopped;
        }
        let end = start.saturating_add(CHUNK as u64).min(count);
        times.fill(start, end, &mut window);
        let loops: Vec<Vec<FeedbackLoop<NX>>> = members
            .iter()
            .map(|m| m.schedule.loops().to_vec())
            .collect();
        let mut src = LaneSource {
            members: &mut *members,
            mismatch: Cell::new(false),
        };
        let mut apart = false;
        let res = simulate_inline(
            &sys,
            &mut integ,
            t0,
            &mut x,
            &mut src,
            &window,
            |_, t, xs, u| {
                if apart {
                    return;
                }
                for l in 0..L {
                    let (xl, ul) = (lane(xs, l), lane(u, l));
                    if fill_row(
                        &mut row,
                        &sys.vehicle,
                        n_in,
                        refs.clone(),
                        t,
                        &xl,
                        &ul,
                        &loops[l],
                    )
                    .is_err()
                    {
                        apart = true;
                        return;
                    }
                    for s in &mut states[l] {
                        s.observe(row[0], &row);
                    }
                }
            },
        );
        if res.is_err() || apart || src.mismatch.get() {
            return Together::Apart;
        }
        t0 = window[window.len() - 1];
        start = end;
    }
    Together::Done
}

#[cfg(all(test, feature = "std"))]
#[path = "lanes_tests.rs"]
mod tests;
