//! Feedback loops of closed-loop scenarios: a [`Pid`] (or the depth cascade
//! [`DepthController`]) on one measured state (depth `z`, heading
//! `psi`, surge speed `u`, pitch `theta`) tracking a piecewise-constant set-point schedule,
//! updated at the control ticks. Its output is added, with gains, to one or more input
//! channels: a rudder, a propeller, or several thrusters through an allocation.

use super::signal::Signal;
use crate::error::Error;
use crate::pid::{DepthController, DepthControllerConfig, Pid, PidConfig};
use alloc::vec::Vec;
use nalgebra::SVector;

/// The controller of a loop.
#[derive(Debug, Clone, PartialEq)]
pub enum Controller {
    /// One PID on the measured state.
    Pid(Pid),
    /// Depth, optionally through an inner pitch loop reading state `theta_index`.
    Depth {
        /// The cascade.
        controller: DepthController,
        /// Index of `theta` in the state.
        theta_index: usize,
    },
}

/// A feedback loop on state `state_index`.
#[derive(Debug, Clone, PartialEq)]
pub struct FeedbackLoop<const NX: usize> {
    /// Name of the loop (`depth`, `heading`, `speed`, `pitch`).
    pub name: &'static str,
    /// Index of the measured state.
    pub state_index: usize,
    /// Set-point schedule, in the state's SI unit (m, rad, m/s).
    pub setpoint: Signal,
    controller: Controller,
    outputs: Vec<(usize, f64)>,
    clamp: Option<(usize, f64, f64)>,
    last_t: Option<f64>,
    output: f64,
}

impl<const NX: usize> FeedbackLoop<NX> {
    /// A PID loop (set `cfg.wrap_angle` for angles).
    pub fn pid(
        name: &'static str,
        state_index: usize,
        setpoint: Signal,
        cfg: PidConfig,
    ) -> Result<Self, Error> {
        Ok(Self::with(
            name,
            state_index,
            setpoint,
            Controller::Pid(Pid::new(cfg)?),
        ))
    }

    /// A depth loop on state `z_index`, with the pitch cascade reading `theta_index`.
    pub fn depth(
        z_index: usize,
        theta_index: usize,
        setpoint: Signal,
        cfg: &DepthControllerConfig,
    ) -> Result<Self, Error> {
        assert!(theta_index < NX, "state index {theta_index} out of range");
        let c = Controller::Depth {
            controller: DepthController::new(cfg)?,
            theta_index,
        };
        Ok(Self::with("depth", z_index, setpoint, c))
    }

    fn with(
        name: &'static str,
        state_index: usize,
        setpoint: Signal,
        controller: Controller,
    ) -> Self {
        assert!(state_index < NX, "state index {state_index} out of range");
        Self {
            name,
            state_index,
            setpoint,
            controller,
            outputs: Vec::new(),
            clamp: None,
            last_t: None,
            output: 0.0,
        }
    }

    /// Adds `gain * output` to input `channel`.
    pub fn drive(&mut self, channel: usize, gain: f64) {
        self.outputs.push((channel, gain));
    }

    /// Clamps input `channel` to `[lo, hi]` after all loops have written it.
    pub fn clamp_channel(&mut self, channel: usize, lo: f64, hi: f64) {
        self.clamp = Some((channel, lo, hi));
    }

    /// The `(channel, gain)` pairs the output is added to.
    pub fn outputs(&self) -> &[(usize, f64)] {
        &self.outputs
    }

    /// The channel clamp, if any.
    pub fn clamp(&self) -> Option<(usize, f64, f64)> {
        self.clamp
    }

    /// The output of the last update.
    pub fn output(&self) -> f64 {
        self.output
    }

    /// The set-point at `t_secs`.
    pub fn reference(&self, t_secs: f64) -> f64 {
        self.setpoint.value(t_secs)
    }

    /// The next set-point change after `t_secs`.
    pub fn next_switch(&self, t_secs: f64) -> f64 {
        self.setpoint.next_switch(t_secs)
    }

    /// Back to rest.
    pub fn reset(&mut self) {
        match &mut self.controller {
            Controller::Pid(p) => p.reset(),
            Controller::Depth { controller, .. } => controller.reset(),
        }
        self.last_t = None;
        self.output = 0.0;
    }

    /// One control update at `t_secs` from state `x`; `tick_secs` is the interval assumed for
    /// the first update (when there is no previous one).
    pub fn update(&mut self, t_secs: f64, x: &SVector<f64, NX>, tick_secs: f64) {
        let dt = match self.last_t {
            Some(t0) => t_secs - t0,
            None => tick_secs,
        };
        if !(dt > 0.0) {
            return;
        }
        self.last_t = Some(t_secs);
        let r = self.setpoint.value(t_secs);
        let y = x[self.state_index];
        self.output = match &mut self.controller {
            Controller::Pid(p) => p.update(r, y, dt),
            Controller::Depth {
                controller,
                theta_index,
            } => controller.update(r, y, x[*theta_index], dt),
        };
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pid::{DepthActuation, PidConfig};

    #[test]
    fn heading_loop_turns_the_short_way_and_integrates() {
        let mut cfg = PidConfig::new(0.1, 0.5, 0.0);
        cfg.wrap_angle = true;
        let mut l = FeedbackLoop::<3>::pid("heading", 2, Signal::Constant(3.0), cfg).unwrap();
        let mut x = SVector::<f64, 3>::zeros();
        // psi = -3.0: the shortest way to +3.0 is -0.283 rad (through pi), not +6 rad.
        x[2] = -3.0;
        let e = 6.0 - 2.0 * core::f64::consts::PI;
        l.update(0.0, &x, 0.5);
        assert!((l.output() - 0.1 * e).abs() < 1e-12);
        // The integral of the first update (ki e dt) acts from the second.
        l.update(0.5, &x, 0.5);
        assert!((l.output() - (0.1 * e + 0.5 * e * 0.5)).abs() < 1e-12);
        // A repeated time (a non-tick call) changes nothing.
        l.update(0.5, &x, 0.5);
        assert!((l.output() - (0.1 * e + 0.5 * e * 0.5)).abs() < 1e-12);
    }

    #[test]
    fn depth_cascade_reads_pitch() {
        // Depth error 1 m -> pitch reference -0.2 rad (nose down) -> stern plane 2 (-0.2 - 0.1).
        let cfg = DepthControllerConfig {
            actuation: DepthActuation::SternPlane,
            depth: PidConfig::new(-0.2, 0.0, 0.0),
            pitch: Some(PidConfig::new(2.0, 0.0, 0.0)),
        };
        let mut l = FeedbackLoop::<6>::depth(2, 4, Signal::Constant(1.0), &cfg).unwrap();
        let mut x = SVector::<f64, 6>::zeros();
        x[4] = 0.1;
        l.update(0.0, &x, 0.05);
        assert!((l.output() - 2.0 * (-0.2 - 0.1)).abs() < 1e-12);
    }
}
