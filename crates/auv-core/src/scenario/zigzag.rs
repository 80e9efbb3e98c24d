//! The zig-zag manoeuvre (Kempf's Z-test, ITTC 7.5-04-02-01): the rudder (or stern plane) is
//! put to `amplitude`, and reversed each time the heading (or pitch) has changed by `threshold`
//! from its value at the start, alternately to each side.
//!
//! The reversal rule does not assume a sign convention for the control surface: after the first
//! command the vehicle turns to some side `s`; the surface is reversed when `s (psi - psi_0)`
//! reaches the threshold, then when `-s (psi - psi_0)` does, and so on. The angle is read at the
//! control ticks, so reversals happen at most one tick late (the test tolerance for a
//! zig-zag's reversal times is therefore one tick).

pub use crate::kinematics::wrap_pi;

/// A zig-zag command generator for one channel. The settings are public; the running state is
/// reset by [`ZigZag::reset`].
#[derive(Debug, Clone, PartialEq)]
pub struct ZigZag {
    /// Index of the watched angle in the state vector (`psi` = 5, `theta` = 4 for the 6-DOF
    /// vehicle).
    pub angle_index: usize,
    /// Command magnitude, in the channel's SI unit (rad for a control surface).
    pub amplitude: f64,
    /// Angle change that triggers a reversal, rad (> 0).
    pub threshold_rad: f64,
    /// Time of the first command, s; the command is `before` until then.
    pub start_secs: f64,
    /// Sign of the first command (+1 or -1).
    pub first_sign: f64,
    /// Command before the start.
    pub before: f64,
    reference: Option<f64>,
    sign: f64,
    /// Side of the next threshold crossing (`0` until the vehicle first turns through it).
    watch: f64,
    reversals: u32,
}

impl ZigZag {
    /// A zig-zag on state `angle_index` with command `amplitude` and reversal threshold
    /// `threshold_rad`, starting at `start_secs` with command `first_sign * amplitude`.
    pub fn new(
        angle_index: usize,
        amplitude: f64,
        threshold_rad: f64,
        start_secs: f64,
        first_sign: f64,
    ) -> Self {
        Self {
            angle_index,
            amplitude,
            threshold_rad,
            start_secs,
            first_sign: if first_sign < 0.0 { -1.0 } else { 1.0 },
            before: 0.0,
            reference: None,
            sign: 0.0,
            watch: 0.0,
            reversals: 0,
        }
    }

    /// Forgets the running state (reference angle and reversals).
    pub fn reset(&mut self) {
        self.reference = None;
        self.sign = 0.0;
        self.watch = 0.0;
        self.reversals = 0;
    }

    /// Reversals so far.
    pub fn reversals(&self) -> u32 {
        self.reversals
    }

    /// The command at a control tick at `t_secs`, given the watched angle (rad).
    pub fn update(&mut self, t_secs: f64, angle: f64) -> f64 {
        if t_secs < self.start_secs {
            return self.before;
        }
        let Some(reference) = self.reference else {
            self.reference = Some(angle);
            self.sign = self.first_sign;
            return self.sign * self.amplitude;
        };
        let dev = wrap_pi(angle - reference);
        if dev.abs() >= self.threshold_rad {
            let side = if dev > 0.0 { 1.0 } else { -1.0 };
            if self.watch == 0.0 || side == self.watch {
                self.sign = -self.sign;
                self.watch = -side;
                self.reversals += 1;
            }
        }
        self.sign * self.amplitude
    }

    /// The command currently held (without reading the state).
    pub fn current(&self, t_secs: f64) -> f64 {
        if t_secs < self.start_secs || self.reference.is_none() {
            self.before
        } else {
            self.sign * self.amplitude
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    const D: f64 = core::f64::consts::PI / 180.0;

    #[test]
    fn wrap_keeps_differences_in_half_open_interval() {
        assert!((wrap_pi(190.0 * D) + 170.0 * D).abs() < 1e-12);
        assert!((wrap_pi(-190.0 * D) - 170.0 * D).abs() < 1e-12);
        assert!((wrap_pi(core::f64::consts::PI) - core::f64::consts::PI).abs() < 1e-12);
        assert!((wrap_pi(-core::f64::consts::PI) - core::f64::consts::PI).abs() < 1e-12);
        assert!((wrap_pi(725.0 * D) - 5.0 * D).abs() < 1e-12);
    }

    #[test]
    fn reverses_at_alternating_thresholds_whatever_the_turn_direction() {
        // A vehicle that turns to port (negative psi) for positive rudder.
        let mut z = ZigZag::new(5, 20.0 * D, 20.0 * D, 1.0, 1.0);
        assert_eq!(z.update(0.5, 0.3), 0.0);
        let psi0 = 0.3;
        assert_eq!(z.update(1.0, psi0), 20.0 * D);
        // Turning to port: no reversal until -20 deg.
        assert_eq!(z.update(2.0, psi0 - 19.9 * D), 20.0 * D);
        assert_eq!(z.update(3.0, psi0 - 20.0 * D), -20.0 * D);
        assert_eq!(z.reversals(), 1);
        // Overshoot to port keeps the reversed command; the next threshold is +20 deg.
        assert_eq!(z.update(4.0, psi0 - 25.0 * D), -20.0 * D);
        assert_eq!(z.update(5.0, psi0 + 5.0 * D), -20.0 * D);
        assert_eq!(z.update(6.0, psi0 + 20.5 * D), 20.0 * D);
        assert_eq!(z.reversals(), 2);
        // Still beyond +20 deg on the next tick: no second reversal on the same side.
        assert_eq!(z.update(7.0, psi0 + 22.0 * D), 20.0 * D);
        assert_eq!(z.reversals(), 2);
        assert_eq!(z.current(7.5), 20.0 * D);
        z.reset();
        assert_eq!(z.current(7.5), 0.0);
    }
}
