//! Running a [`Scenario`]: integration over the schedule in chunks of output samples, the
//! output rows, and the divergence guard.

use super::build::{DIVERGED, IntegratorChoice, NU, NX, STATE_NAMES, Scenario};
use super::closed_loop::FeedbackLoop;
use super::schedule::Schedule;
use super::times::SampleTimes;
use crate::integrate::{Dopri5, Integrator, Rk4, simulate};
use crate::vehicle::{Vehicle, idx};
use alloc::vec::Vec;
use nalgebra::SVector;

/// Why a run stopped early: the crate's one [`Error`](crate::Error), either
/// [`Error::Stopped`](crate::Error::Stopped) (the output callback asked to stop) or the
/// integration's failure (non-finite state, step size underflow, step budget, divergence).
pub type RunError = crate::error::Error;

/// What a run did.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RunInfo {
    /// Integrator work.
    pub stats: crate::integrate::Stats,
    /// Output samples written.
    pub samples: usize,
}

impl Scenario {
    /// Runs the scenario from its initial state, calling `out(row)` at every sample time with
    /// the row laid out as [`Scenario::columns`]; `out` returns `false` to stop the run.
    pub fn run<F: FnMut(&[f64]) -> bool>(&mut self, mut out: F) -> Result<RunInfo, RunError> {
        self.schedule.reset();
        let mut row = alloc::vec![0.0; self.columns.len()];
        let mut x = self.initial;
        let n_in = self.n_inputs;
        let refs = self.columns.references.clone();
        let mut samples = 0usize;
        let mut stopped = None;
        let sys = &self.vehicle;
        let schedule = &mut self.schedule;
        let times = &self.sample_times;
        // Simulate in chunks of samples so that a stop request is honoured promptly.
        let mut diverged = None;
        let mut emit = |t: f64,
                        x: &SVector<f64, NX>,
                        u: &SVector<f64, NU>,
                        loops: &[FeedbackLoop<NX>]|
         -> bool {
            if let Err((k, v)) = fill_row(&mut row, sys, n_in, refs.clone(), t, x, u, loops) {
                diverged = Some((t, k, *v));
                return false;
            }
            samples += 1;
            out(&row)
        };
        let stats = match self.integrator {
            IntegratorChoice::Rk4 { step_secs } => {
                let mut integ = Rk4::rk4(step_secs, &x);
                run_chunks(
                    sys,
                    &mut integ,
                    schedule,
                    times,
                    CHUNK,
                    &mut x,
                    &mut stopped,
                    &mut emit,
                )?;
                integ.stats()
            }
            IntegratorChoice::Rk45(control) => {
                let mut integ = Dopri5::dopri5(control, &x);
                run_chunks(
                    sys,
                    &mut integ,
                    schedule,
                    times,
                    CHUNK,
                    &mut x,
                    &mut stopped,
                    &mut emit,
                )?;
                integ.stats()
            }
        };
        if let Some((t_secs, k, value)) = diverged {
            const ACT: [&str; 8] = [
                "actuator 0",
                "actuator 1",
                "actuator 2",
                "actuator 3",
                "actuator 4",
                "actuator 5",
                "actuator 6",
                "actuator 7",
            ];
            let state = if k < 12 { STATE_NAMES[k] } else { ACT[k - 12] };
            return Err(crate::error::Error::StateDiverged {
                t_secs,
                state,
                value,
                bound: DIVERGED,
            });
        }
        if let Some(t_secs) = stopped {
            return Err(RunError::Stopped { t_secs });
        }
        Ok(RunInfo { stats, samples })
    }
}

/// Writes the output row of time `t`, state `x`, input `u` and loops `loops` (their
/// references in the columns `refs`), or returns the first state component beyond
/// [`DIVERGED`] (index, value) without writing.
#[allow(clippy::too_many_arguments)]
#[inline]
pub(super) fn fill_row<'x>(
    row: &mut [f64],
    sys: &Vehicle,
    n_in: usize,
    refs: core::ops::Range<usize>,
    t: f64,
    x: &'x SVector<f64, NX>,
    u: &SVector<f64, NU>,
    loops: &[FeedbackLoop<NX>],
) -> Result<(), (usize, &'x f64)> {
    if let Some(bad) = x.iter().enumerate().find(|(_, v)| v.abs() > DIVERGED) {
        return Err(bad);
    }
    row[0] = t;
    row[1..13].copy_from_slice(&x.as_slice()[..12]);
    for (k, a) in sys.actuators().iter().enumerate().take(n_in) {
        row[13 + k] = u[k];
        row[13 + n_in + k] = a.acting(x[idx::ACT + k], u[k]);
    }
    for (j, l) in refs.zip(loops) {
        row[j] = l.reference(t);
    }
    Ok(())
}

/// Output samples per call of `simulate` (a stop request is honoured between them); the
/// lanes' runner uses the same chunks, so its segments, and so its results, are the same.
pub(super) const CHUNK: usize = 2048;

fn run_chunks<I, F>(
    sys: &Vehicle,
    integ: &mut I,
    schedule: &mut Schedule<NX, NU>,
    times: &SampleTimes,
    chunk: usize,
    x: &mut SVector<f64, NX>,
    stopped: &mut Option<f64>,
    emit: &mut F,
) -> Result<(), RunError>
where
    I: Integrator<SVector<f64, NX>>,
    F: FnMut(f64, &SVector<f64, NX>, &SVector<f64, NU>, &[FeedbackLoop<NX>]) -> bool,
{
    let mut t0 = 0.0;
    let mut start = 0u64;
    let count = times.count();
    // The chunk's sample times, generated as the run goes (never the whole run's).
    let mut window = Vec::with_capacity(chunk);
    while start < count && stopped.is_none() {
        let end = start.saturating_add(chunk as u64).min(count);
        times.fill(start, end, &mut window);
        let window = &window[..];
        // The schedule is borrowed by `simulate`; the loops' set-points are read from a
        // snapshot taken per chunk (set-point schedules do not change while running).
        let loops_snapshot: Vec<FeedbackLoop<NX>> = schedule.loops().to_vec();
        let mut stop_at = None;
        simulate(sys, integ, t0, x, schedule, window, |_, t, xs, u| {
            if stop_at.is_none() && !emit(t, xs, u, &loops_snapshot) {
                stop_at = Some(t);
            }
        })?;
        if let Some(t) = stop_at {
            *stopped = Some(t);
        }
        t0 = window[window.len() - 1];
        start = end;
    }
    Ok(())
}
