//! The input source of a scenario: open-loop signals, zig-zags and feedback loops on the
//! channels of a system with `NX` states and `NU` inputs, as an
//! [`InputSource`].
//!
//! Breakpoints are the switching times of the signals (step times, ramp ends) and, while
//! anything is sampled (a ramp or sine in progress, a zig-zag, a feedback loop), the control
//! ticks `k * tick_secs`. [`simulate`](crate::integrate::simulate) ends integration steps there,
//! so commands are held exactly between breakpoints.

use super::closed_loop::FeedbackLoop;
use super::signal::Signal;
use super::zigzag::ZigZag;
use crate::integrate::InputSource;
use crate::system::System;
use alloc::vec::Vec;
use nalgebra::SVector;

/// What drives one input channel.
#[derive(Debug, Clone, PartialEq)]
pub enum Driver {
    /// An open-loop signal.
    Signal(Signal),
    /// A zig-zag reading an angle of the state at control ticks.
    ZigZag(ZigZag),
}

/// Relative tolerance for recognising a control tick.
const TICK_TOL: f64 = 1e-9;

/// The inputs of a scenario. Channels without a driver stay at zero unless a feedback loop
/// writes them.
#[derive(Debug, Clone)]
pub struct Schedule<const NX: usize, const NU: usize> {
    drivers: Vec<(usize, Driver)>,
    loops: Vec<FeedbackLoop<NX>>,
    /// Control ticks per second; tick `k` is at `k / rate_hz` (the same formula as the output
    /// samples, so equal rates give bit-identical times and no sliver steps).
    rate_hz: f64,
    held: SVector<f64, NU>,
    /// Held value of each driver (sampled signals change only at ticks).
    held_driver: Vec<f64>,
    /// Channels whose loop contributions are thrust demands (N), mapped to shaft speed by
    /// `n = sign(T) sqrt(|T| / T_nn)` with the forward or reverse coefficient.
    thrust_maps: Vec<(usize, f64, f64)>,
    started: bool,
}

impl<const NX: usize, const NU: usize> Schedule<NX, NU> {
    /// An empty schedule (all inputs zero) with `rate_hz` (> 0) control ticks per second.
    pub fn new(rate_hz: f64) -> Self {
        Self {
            drivers: Vec::new(),
            loops: Vec::new(),
            rate_hz,
            held: SVector::zeros(),
            held_driver: Vec::new(),
            thrust_maps: Vec::new(),
            started: false,
        }
    }

    /// Drives input `channel` (index into the input vector, `< NU`) by `driver`, replacing any
    /// earlier driver of the channel.
    pub fn set(&mut self, channel: usize, driver: Driver) {
        assert!(channel < NU, "input channel {channel} out of range");
        self.drivers.retain(|(c, _)| *c != channel);
        self.drivers.push((channel, driver));
        self.held_driver.push(0.0);
    }

    /// Adds a feedback loop (its outputs are added to the channels it names).
    pub fn add_loop(&mut self, l: FeedbackLoop<NX>) {
        self.loops.push(l);
    }

    /// Interprets the loop contributions to `channel` as a thrust demand (N) and commands the
    /// shaft speed (rev/s) that gives it in bollard conditions: `sign(T) sqrt(|T| / T_nn)`
    /// with `t_nn_forward` for positive and `t_nn_reverse` for negative thrust (N/(rev/s)^2).
    pub fn map_thrust(&mut self, channel: usize, t_nn_forward: f64, t_nn_reverse: f64) {
        assert!(channel < NU, "input channel {channel} out of range");
        self.thrust_maps.push((channel, t_nn_forward, t_nn_reverse));
    }

    /// The feedback loops, in the order added.
    pub fn loops(&self) -> &[FeedbackLoop<NX>] {
        &self.loops
    }

    /// The driver of `channel`, if any.
    pub fn driver(&self, channel: usize) -> Option<&Driver> {
        self.drivers
            .iter()
            .find(|(c, _)| *c == channel)
            .map(|(_, d)| d)
    }

    /// The control tick, s.
    pub fn tick_secs(&self) -> f64 {
        1.0 / self.rate_hz
    }

    /// Forgets all running state (zig-zag references, PID integrators) so the schedule can
    /// drive a new simulation from `t = 0`.
    pub fn reset(&mut self) {
        for (_, d) in &mut self.drivers {
            if let Driver::ZigZag(z) = d {
                z.reset();
            }
        }
        for l in &mut self.loops {
            l.reset();
        }
        self.held = SVector::zeros();
        self.started = false;
    }

    fn is_tick(&self, t: f64) -> bool {
        let k = libm::round(t * self.rate_hz);
        (t - k / self.rate_hz).abs() <= TICK_TOL * (1.0 / self.rate_hz).max(t.abs())
    }

    fn next_tick(&self, t: f64) -> f64 {
        let mut k = libm::floor(t * self.rate_hz + TICK_TOL) + 1.0;
        if k / self.rate_hz <= t {
            k += 1.0;
        }
        k / self.rate_hz
    }

    /// True when something must be sampled at the ticks after `t`.
    fn needs_ticks(&self, t: f64) -> bool {
        !self.loops.is_empty()
            || self.drivers.iter().any(|(_, d)| match d {
                Driver::Signal(s) => s.varies_at(t),
                Driver::ZigZag(_) => true,
            })
    }

    /// The commands held now (after the last call of `input`).
    pub fn held(&self) -> &SVector<f64, NU> {
        &self.held
    }

    /// Computes the commands for the segment starting at `t_secs` in state `x`.
    pub fn command(&mut self, t_secs: f64, x: &SVector<f64, NX>) -> SVector<f64, NU> {
        let tick = self.is_tick(t_secs) || !self.started;
        self.started = true;
        let mut u = SVector::<f64, NU>::zeros();
        for (i, (ch, d)) in self.drivers.iter_mut().enumerate() {
            let v = match d {
                Driver::Signal(s) => {
                    // Continuous signals are sampled at ticks (and at their own start, which
                    // is a breakpoint) and held in between.
                    let eps = TICK_TOL * t_secs.abs().max(1.0);
                    let at_switch = s.next_switch(t_secs - eps) <= t_secs + eps;
                    if !s.varies_at(t_secs) || tick || at_switch {
                        s.value(t_secs)
                    } else {
                        self.held_driver[i]
                    }
                }
                Driver::ZigZag(z) => {
                    if tick {
                        z.update(t_secs, x[z.angle_index])
                    } else {
                        z.current(t_secs)
                    }
                }
            };
            self.held_driver[i] = v;
            u[*ch] = v;
        }
        let tick_secs = 1.0 / self.rate_hz;
        let mut demand = SVector::<f64, NU>::zeros();
        for l in &mut self.loops {
            if tick {
                l.update(t_secs, x, tick_secs);
            }
            for &(ch, gain) in l.outputs() {
                demand[ch] += gain * l.output();
            }
        }
        for &(ch, fwd, rev) in &self.thrust_maps {
            let t = demand[ch];
            let k = if t >= 0.0 { fwd } else { rev };
            demand[ch] = if k > 0.0 {
                libm::copysign(libm::sqrt(t.abs() / k), t)
            } else {
                0.0
            };
        }
        u += demand;
        for l in &self.loops {
            if let Some((ch, lo, hi)) = l.clamp() {
                u[ch] = u[ch].clamp(lo, hi);
            }
        }
        self.held = u;
        u
    }

    /// The first breakpoint strictly after `t_secs`.
    pub fn breakpoint_after(&self, t_secs: f64) -> f64 {
        let mut bp = f64::INFINITY;
        for (_, d) in &self.drivers {
            match d {
                Driver::Signal(s) => bp = bp.min(s.next_switch(t_secs)),
                Driver::ZigZag(z) => {
                    if t_secs < z.start_secs {
                        bp = bp.min(z.start_secs);
                    }
                }
            }
        }
        for l in &self.loops {
            bp = bp.min(l.next_switch(t_secs));
        }
        if self.needs_ticks(t_secs) {
            bp = bp.min(self.next_tick(t_secs));
        }
        bp
    }
}

impl<S, const NX: usize, const NU: usize> InputSource<S> for Schedule<NX, NU>
where
    S: System<State = SVector<f64, NX>, Input = SVector<f64, NU>>,
{
    fn input(&mut self, t_secs: f64, x: &SVector<f64, NX>) -> SVector<f64, NU> {
        self.command(t_secs, x)
    }
    fn next_breakpoint(&self, t_secs: f64) -> f64 {
        self.breakpoint_after(t_secs)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use alloc::vec;

    #[test]
    fn breakpoints_cover_steps_and_ticks_only_while_needed() {
        let mut s = Schedule::<2, 2>::new(10.0);
        s.set(
            0,
            Driver::Signal(Signal::Steps {
                times_secs: vec![0.25, 1.0],
                values: vec![1.0, 2.0],
                before: 0.0,
            }),
        );
        s.set(
            1,
            Driver::Signal(Signal::Ramp {
                start_secs: 0.5,
                end_secs: 0.7,
                from: 0.0,
                to: 1.0,
            }),
        );
        // Before the ramp: only the switching times.
        assert_eq!(s.breakpoint_after(0.0), 0.25);
        assert_eq!(s.breakpoint_after(0.25), 0.5);
        // During the ramp: ticks.
        assert!((s.breakpoint_after(0.5) - 0.6).abs() < 1e-12);
        assert!((s.breakpoint_after(0.6) - 0.7).abs() < 1e-12);
        // After it: the next step only.
        assert_eq!(s.breakpoint_after(0.7), 1.0);
        assert_eq!(s.breakpoint_after(1.0), f64::INFINITY);
        let x = SVector::<f64, 2>::zeros();
        let u = s.command(0.6, &x);
        assert_eq!(u[0], 1.0);
        assert!((u[1] - 0.5).abs() < 1e-12);
        // A non-tick breakpoint inside the ramp holds the ramp's last sample.
        let u = s.command(0.65, &x);
        assert!((u[1] - 0.5).abs() < 1e-12);
    }

    #[test]
    fn zigzag_is_updated_at_ticks_from_the_state() {
        let mut s = Schedule::<6, 1>::new(2.0);
        s.set(0, Driver::ZigZag(ZigZag::new(5, 0.2, 0.1, 0.0, 1.0)));
        let mut x = SVector::<f64, 6>::zeros();
        assert_eq!(s.command(0.0, &x)[0], 0.2);
        x[5] = 0.11;
        // Not a tick: held.
        assert_eq!(s.command(0.2, &x)[0], 0.2);
        assert_eq!(s.command(0.5, &x)[0], -0.2);
        assert_eq!(s.breakpoint_after(0.5), 1.0);
        s.reset();
        x[5] = 0.0;
        assert_eq!(s.command(0.0, &x)[0], 0.2);
    }
}
