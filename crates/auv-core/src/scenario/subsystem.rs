//! Scenarios of the seeds' lumped steering model (a vehicle file with a `[steering]` table,
//! such as HUGIN 4500's seed 001 eq. 30): the scenario file's rudder program, initial
//! `v r psi`, integrator and output rate, simulated on
//! `v' = a11 v + a12 r + b1 delta_r`, `r' = a21 v + a22 r + b2 delta_r`, `psi' = r`.
//!
//! What a subsystem has no state or input for is an error naming the key: a current, a
//! propeller or stern-plane command, an initial depth or speed, feedback loops, logged
//! inputs. The rudder takes every open-loop signal of a 6-DOF scenario, the zig-zag included
//! (it watches `psi`).

use super::build::{
    IntegratorChoice, angle, control_rate, finite, integrator_of, positive, sample_times_of,
    signal_of,
};
use super::error::{Problem, SpecError};
use super::run::{RunError, RunInfo};
use super::schedule::{Driver, Schedule};
use super::spec::ScenarioSpec;
use super::times::SampleTimes;
use crate::integrate::{Dopri5, Integrator, Rk4, Stats, simulate};
use crate::models::Steering;
use alloc::string::{String, ToString};
use alloc::vec::Vec;
use nalgebra::SVector;

/// The output columns: time, states, the rudder command.
pub const STEERING_COLUMNS: [&str; 5] = ["t", "v", "r", "psi", "delta_r"];

/// A built steering scenario.
#[derive(Debug, Clone)]
pub struct SteeringScenario {
    /// The model (the vehicle file's `[steering]`).
    pub model: Steering,
    /// Integration method.
    pub integrator: IntegratorChoice,
    /// Output sample times, s, generated as the run goes.
    pub sample_times: SampleTimes,
    schedule: Schedule<3, 1>,
    initial: SVector<f64, 3>,
}

fn unsupported(path: &str, what: &'static str) -> SpecError {
    SpecError::at(
        path.to_string(),
        Problem::Conflict {
            first: "a steering-model vehicle (states v, r, psi; input delta_r)".into(),
            second: String::from(what),
        },
    )
}

impl SteeringScenario {
    /// Builds `spec` for the steering model `model`.
    pub fn build(spec: &ScenarioSpec, model: &Steering) -> Result<Self, SpecError> {
        let duration = positive("duration_secs", spec.duration_secs)?;
        let c = &spec.current;
        if c.speed_mps != 0.0 || c.down_mps != 0.0 {
            return Err(unsupported("current", "an ocean current"));
        }
        if spec.input_csv.is_some() {
            return Err(unsupported("input_csv", "logged inputs"));
        }
        let ctl = &spec.control;
        for (name, l) in [
            ("control.depth", &ctl.depth),
            ("control.heading", &ctl.heading),
            ("control.speed", &ctl.speed),
            ("control.pitch", &ctl.pitch),
        ] {
            if l.is_some() {
                return Err(unsupported(name, "feedback loops"));
            }
        }
        let i = &spec.initial;
        for (name, v) in [
            ("initial.x", i.x),
            ("initial.y", i.y),
            ("initial.z", i.z),
            ("initial.u", i.u),
            ("initial.w", i.w),
            ("initial.p", i.p),
            ("initial.q", i.q),
        ] {
            if v != 0.0 {
                return Err(unsupported(
                    name,
                    "a state the steering model does not have",
                ));
            }
        }
        if i.phi.is_some() || i.phi_deg.is_some() || i.theta.is_some() || i.theta_deg.is_some() {
            return Err(unsupported(
                "initial",
                "a roll or pitch angle (the steering model has neither)",
            ));
        }
        let initial = SVector::<f64, 3>::new(
            finite("initial.v", i.v)?,
            finite("initial.r", i.r)?,
            angle("initial", i.psi, i.psi_deg, "psi")?,
        );
        let integrator = integrator_of(&spec.integrator)?;
        let sample_times = sample_times_of(duration, spec.output.rate_hz, &integrator)?;
        let mut schedule = Schedule::<3, 1>::new(control_rate(duration, ctl.rate_hz)?);
        for (key, input) in &spec.inputs {
            let path = alloc::format!("inputs.{key}");
            let scale = match key.as_str() {
                "delta_r" => 1.0,
                "delta_r_deg" => core::f64::consts::PI / 180.0,
                _ => {
                    return Err(SpecError::at(
                        path,
                        Problem::UnknownChannel {
                            name: key.clone(),
                            known: alloc::vec!["delta_r".into(), "delta_r_deg".into()],
                        },
                    ));
                }
            };
            let mut driver = signal_of(&path, input, scale, 2)?;
            if let Driver::ZigZag(z) = &mut driver {
                // The 6-DOF index of an explicit `angle = "psi"`; `theta` has no state here.
                match z.angle_index {
                    2 | 5 => z.angle_index = 2,
                    _ => return Err(unsupported(&path, "a zig-zag on theta")),
                }
            }
            schedule.set(0, driver);
        }
        Ok(Self {
            model: *model,
            integrator,
            sample_times,
            schedule,
            initial,
        })
    }

    /// Checks that the run's output fits `max_samples` rows (see
    /// [`Scenario::check_samples`](super::build::Scenario::check_samples)).
    pub fn check_samples(&self, max_samples: u64) -> Result<(), SpecError> {
        super::build::check_samples(&self.sample_times, STEERING_COLUMNS.len(), max_samples)
    }

    /// Runs from the initial state, calling `out(row)` at every sample time with the row laid
    /// out as [`STEERING_COLUMNS`]; `out` returns `false` to stop.
    pub fn run<F: FnMut(&[f64]) -> bool>(&mut self, mut out: F) -> Result<RunInfo, RunError> {
        self.schedule.reset();
        let mut x = self.initial;
        let mut samples = 0usize;
        let mut stop_at = None;
        let mut emit = |t: f64, xs: &SVector<f64, 3>, u: &SVector<f64, 1>| -> bool {
            if stop_at.is_some() {
                return false;
            }
            samples += 1;
            if !out(&[t, xs[0], xs[1], xs[2], u[0]]) {
                stop_at = Some(t);
            }
            stop_at.is_none()
        };
        let (model, times, schedule) = (&self.model, &self.sample_times, &mut self.schedule);
        let stats = match self.integrator {
            IntegratorChoice::Rk4 { step_secs } => integrate(
                model,
                Rk4::rk4(step_secs, &x),
                &mut x,
                schedule,
                times,
                &mut emit,
            ),
            IntegratorChoice::Rk45(control) => integrate(
                model,
                Dopri5::dopri5(control, &x),
                &mut x,
                schedule,
                times,
                &mut emit,
            ),
        }?;
        if let Some(t_secs) = stop_at {
            return Err(RunError::Stopped { t_secs });
        }
        Ok(RunInfo { stats, samples })
    }
}

/// Runs `integ` on `model` from `x` over the sample times (generated a chunk at a time),
/// `emit` at each; its work.
fn integrate<I: Integrator<SVector<f64, 3>>>(
    model: &Steering,
    mut integ: I,
    x: &mut SVector<f64, 3>,
    schedule: &mut Schedule<3, 1>,
    times: &SampleTimes,
    emit: &mut impl FnMut(f64, &SVector<f64, 3>, &SVector<f64, 1>) -> bool,
) -> Result<Stats, RunError> {
    const CHUNK: u64 = 2048;
    let mut window = Vec::with_capacity(CHUNK as usize);
    let (mut t0, mut start, count) = (0.0, 0u64, times.count());
    let mut go_on = true;
    while start < count && go_on {
        let end = start.saturating_add(CHUNK).min(count);
        times.fill(start, end, &mut window);
        simulate(
            model,
            &mut integ,
            t0,
            x,
            schedule,
            &window,
            |_, t, xs, u| {
                if go_on {
                    go_on = emit(t, xs, u);
                }
            },
        )?;
        t0 = window[window.len() - 1];
        start = end;
    }
    Ok(integ.stats())
}
