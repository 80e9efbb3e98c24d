//! PID control (seed 000 ch. 11) for closed-loop scenarios: one discrete [`Pid`] with output
//! limits, anti-windup, derivative on the measurement with an optional first-order filter and
//! angle wrapping; and ready loops for depth, heading and speed.
//!
//! Discrete update at each call `update(setpoint, y, dt)`, after Åström and Hägglund
//! (*Advanced PID Control*, 2006, ch. 3):
//!
//! ```text
//! e = setpoint - y                      (wrapped to (-pi, pi] for angles)
//! D = D + dt/(T_f + dt) (-kd (y - y_prev)/dt - D)   (backward Euler of T_f D' + D = -kd y')
//! v = bias + kp e + I + D               (I from the previous updates)
//! u = clamp(v, output_min, output_max)
//! I = I + ki e dt  (+ anti-windup)      (forward Euler: the integral acts from the next update)
//! ```
//!
//! Anti-windup ([`AntiWindup`]): *conditional integration* skips the integral update while the
//! output is saturated and the error pushes it further into saturation; *back-calculation*
//! adds `(u - v) dt / T_t` to the integral, which bleeds it off while saturated and settles it
//! at `I = u + T_t ki e - kp e - bias` under a constant error.
//!
//! Signs: the gains carry the sign of the plant. HUGIN's rudder gain `b2` is negative (a
//! positive rudder turns to port), so a HUGIN heading loop has negative gains; a torpedo's
//! depth loop wants pitch down (`theta < 0`) to go deeper, so its outer gain is negative too.

use crate::error::Error;
use serde::{Deserialize, Serialize};

pub use crate::kinematics::wrap_pi;

/// How the integrator is kept from winding up while the output saturates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AntiWindup {
    /// None: the integrator keeps integrating under saturation (for comparison).
    None,
    /// Conditional integration (clamping): no integration while saturated in the direction
    /// the error pushes.
    #[default]
    Conditional,
    /// Back-calculation with tracking time constant [`PidConfig::tracking_secs`].
    BackCalculation,
}

/// Gains, limits and options of a [`Pid`], in the units of the loop (`output` per unit of
/// measured error: rad/m for a stern plane on depth, N/m for a heave force, (rev/s)/(m/s) for
/// a propeller on speed).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PidConfig {
    /// Proportional gain, output per error unit.
    pub kp: f64,
    /// Integral gain, output per (error unit s).
    #[serde(default)]
    pub ki: f64,
    /// Derivative gain, output per (error unit / s). Acts on the measurement only.
    #[serde(default)]
    pub kd: f64,
    /// Lower output limit (`None`: unbounded).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub output_min: Option<f64>,
    /// Upper output limit (`None`: unbounded).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub output_max: Option<f64>,
    /// Time constant of the first-order derivative filter, s (0: no filter).
    #[serde(default)]
    pub derivative_filter_secs: f64,
    /// Anti-windup scheme.
    #[serde(default)]
    pub anti_windup: AntiWindup,
    /// Back-calculation tracking time constant `T_t`, s. Default `sqrt(T_i T_d)` for a PID,
    /// `T_i` for a PI (`T_i = kp/ki`, `T_d = kd/kp`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tracking_secs: Option<f64>,
    /// Wrap the error and the measurement increments to `(-pi, pi]` (angles).
    #[serde(default)]
    pub wrap_angle: bool,
    /// Constant added to the output (feed-forward, e.g. the trim command).
    #[serde(default)]
    pub bias: f64,
}

impl PidConfig {
    /// A PID with the given gains, no limits, conditional anti-windup, no filter, no bias.
    pub const fn new(kp: f64, ki: f64, kd: f64) -> Self {
        Self {
            kp,
            ki,
            kd,
            output_min: None,
            output_max: None,
            derivative_filter_secs: 0.0,
            anti_windup: AntiWindup::Conditional,
            tracking_secs: None,
            wrap_angle: false,
            bias: 0.0,
        }
    }

    /// The same with output limits `[lo, hi]`.
    pub const fn with_limits(mut self, lo: f64, hi: f64) -> Self {
        self.output_min = Some(lo);
        self.output_max = Some(hi);
        self
    }

    /// The tracking time constant back-calculation uses, s.
    fn tracking(&self) -> Result<f64, Error> {
        let tt = match self.tracking_secs {
            Some(t) => t,
            None if self.kp != 0.0 && self.ki != 0.0 => {
                let ti = self.kp / self.ki;
                let td = self.kd / self.kp;
                if td > 0.0 { libm::sqrt(ti * td) } else { ti }
            }
            None => f64::NAN,
        };
        if tt > 0.0 && tt.is_finite() {
            Ok(tt)
        } else {
            Err(Error::InvalidParameter {
                field: "tracking_secs",
                value: tt,
                expected: "> 0 (give it when kp or ki is zero or their ratio is negative)",
            })
        }
    }

    /// Checks the configuration (finite gains, `output_min < output_max`, filter `>= 0`).
    pub fn validate(&self) -> Result<(), Error> {
        crate::models::check_finite(
            &["kp", "ki", "kd", "derivative_filter_secs", "bias"],
            &[
                self.kp,
                self.ki,
                self.kd,
                self.derivative_filter_secs,
                self.bias,
            ],
        )?;
        let (lo, hi) = self.limits();
        if lo.is_nan() || hi.is_nan() || lo >= hi {
            return Err(Error::InvalidParameter {
                field: "output_min",
                value: lo,
                expected: "less than output_max",
            });
        }
        if self.derivative_filter_secs < 0.0 {
            return Err(Error::InvalidParameter {
                field: "derivative_filter_secs",
                value: self.derivative_filter_secs,
                expected: ">= 0",
            });
        }
        if self.anti_windup == AntiWindup::BackCalculation {
            self.tracking()?;
        }
        Ok(())
    }

    fn limits(&self) -> (f64, f64) {
        (
            self.output_min.unwrap_or(f64::NEG_INFINITY),
            self.output_max.unwrap_or(f64::INFINITY),
        )
    }
}

/// A discrete PID controller (see the module docs for the update law).
#[derive(Debug, Clone, PartialEq)]
pub struct Pid {
    cfg: PidConfig,
    lo: f64,
    hi: f64,
    tracking_secs: f64,
    integral: f64,
    derivative: f64,
    prev_measurement: Option<f64>,
    output: f64,
}

impl Pid {
    /// A controller at rest (zero integral, no previous measurement).
    pub fn new(cfg: PidConfig) -> Result<Self, Error> {
        cfg.validate()?;
        let (lo, hi) = cfg.limits();
        let tracking_secs = if cfg.anti_windup == AntiWindup::BackCalculation {
            cfg.tracking()?
        } else {
            f64::INFINITY
        };
        Ok(Self {
            cfg,
            lo,
            hi,
            tracking_secs,
            integral: 0.0,
            derivative: 0.0,
            prev_measurement: None,
            output: cfg.bias.clamp(lo, hi),
        })
    }

    /// The configuration.
    pub fn config(&self) -> &PidConfig {
        &self.cfg
    }

    /// The integral term, in output units.
    pub fn integral(&self) -> f64 {
        self.integral
    }

    /// Sets the integral term (output units), e.g. to start bumpless from a trim command.
    pub fn set_integral(&mut self, value: f64) {
        self.integral = value;
    }

    /// The output of the last update (bias before the first).
    pub fn output(&self) -> f64 {
        self.output
    }

    /// Back to rest: zero integral and derivative, previous measurement forgotten.
    pub fn reset(&mut self) {
        self.integral = 0.0;
        self.derivative = 0.0;
        self.prev_measurement = None;
        self.output = self.cfg.bias.clamp(self.lo, self.hi);
    }

    fn diff(&self, a: f64, b: f64) -> f64 {
        if self.cfg.wrap_angle {
            wrap_pi(a - b)
        } else {
            a - b
        }
    }

    /// One control update `dt_secs` after the previous one; returns the (limited) output.
    /// With `dt_secs <= 0` (or not finite) nothing changes and the last output is returned.
    /// The first update has no derivative term (no previous measurement).
    pub fn update(&mut self, setpoint: f64, measurement: f64, dt_secs: f64) -> f64 {
        if !(dt_secs > 0.0 && dt_secs.is_finite()) {
            return self.output;
        }
        let c = self.cfg;
        let e = self.diff(setpoint, measurement);
        if let Some(prev) = self.prev_measurement {
            let raw = -c.kd * self.diff(measurement, prev) / dt_secs;
            let alpha = dt_secs / (c.derivative_filter_secs + dt_secs);
            self.derivative += alpha * (raw - self.derivative);
        }
        self.prev_measurement = Some(measurement);
        let v = c.bias + c.kp * e + self.integral + self.derivative;
        let u = v.clamp(self.lo, self.hi);
        let di = c.ki * e * dt_secs;
        match c.anti_windup {
            AntiWindup::None => self.integral += di,
            AntiWindup::Conditional => {
                let deeper = (v > self.hi && di > 0.0) || (v < self.lo && di < 0.0);
                if !deeper {
                    self.integral += di;
                }
            }
            AntiWindup::BackCalculation => {
                // The factor is capped at one so a step longer than T_t cannot overshoot.
                let k = (dt_secs / self.tracking_secs).min(1.0);
                self.integral += di + k * (u - v);
            }
        }
        self.output = u;
        u
    }
}

/// What a depth loop drives.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DepthActuation {
    /// A stern plane (or elevator), rad: needs forward speed.
    SternPlane,
    /// A vertical thrust or heave force, N.
    VerticalThrust,
}

/// A depth loop: depth error to the actuator, optionally through a pitch loop
/// (depth -> pitch reference -> stern plane, the usual cascade of a torpedo AUV).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DepthControllerConfig {
    /// What the output drives.
    pub actuation: DepthActuation,
    /// Depth loop: error in m; output the pitch reference (rad) when `pitch` is given, the
    /// actuator command (rad or N) otherwise.
    pub depth: PidConfig,
    /// Inner pitch loop: error in rad, output the stern plane (rad).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pitch: Option<PidConfig>,
}

/// Depth controller (see [`DepthControllerConfig`]).
#[derive(Debug, Clone, PartialEq)]
pub struct DepthController {
    /// What the output drives.
    pub actuation: DepthActuation,
    depth: Pid,
    pitch: Option<Pid>,
}

impl DepthController {
    /// A controller at rest.
    pub fn new(cfg: &DepthControllerConfig) -> Result<Self, Error> {
        Ok(Self {
            actuation: cfg.actuation,
            depth: Pid::new(cfg.depth)?,
            pitch: cfg.pitch.map(Pid::new).transpose()?,
        })
    }

    /// One update: depth reference and measurement (m, down), pitch (rad); returns the
    /// stern plane (rad) or vertical thrust (N).
    pub fn update(&mut self, z_ref_m: f64, z_m: f64, theta_rad: f64, dt_secs: f64) -> f64 {
        let out = self.depth.update(z_ref_m, z_m, dt_secs);
        match &mut self.pitch {
            Some(p) => p.update(out, theta_rad, dt_secs),
            None => out,
        }
    }

    /// Back to rest.
    pub fn reset(&mut self) {
        self.depth.reset();
        if let Some(p) = &mut self.pitch {
            p.reset();
        }
    }
}

/// What a heading loop drives.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum HeadingActuation {
    /// A rudder, rad.
    Rudder,
    /// A yaw moment (differential thrust), N m.
    YawMoment,
}

/// A heading loop: error in rad (always wrapped, so the vehicle turns the short way).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HeadingControllerConfig {
    /// What the output drives.
    pub actuation: HeadingActuation,
    /// Gains and limits (output rad or N m per rad of heading error).
    pub pid: PidConfig,
}

/// Heading controller (see [`HeadingControllerConfig`]).
#[derive(Debug, Clone, PartialEq)]
pub struct HeadingController {
    /// What the output drives.
    pub actuation: HeadingActuation,
    pid: Pid,
}

impl HeadingController {
    /// A controller at rest; angle wrapping is switched on whatever the config says.
    pub fn new(cfg: &HeadingControllerConfig) -> Result<Self, Error> {
        let mut pid = cfg.pid;
        pid.wrap_angle = true;
        Ok(Self {
            actuation: cfg.actuation,
            pid: Pid::new(pid)?,
        })
    }

    /// One update: heading reference and measurement (rad, any branch); returns the rudder
    /// (rad) or yaw moment (N m).
    pub fn update(&mut self, psi_ref_rad: f64, psi_rad: f64, dt_secs: f64) -> f64 {
        self.pid.update(psi_ref_rad, psi_rad, dt_secs)
    }

    /// Back to rest.
    pub fn reset(&mut self) {
        self.pid.reset();
    }
}

/// A surge speed loop: error in m/s, output the propeller speed (rev/s); the bias is the
/// natural place for the trim propeller speed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpeedControllerConfig {
    /// Gains and limits, (rev/s) per (m/s).
    pub pid: PidConfig,
}

/// Speed controller (see [`SpeedControllerConfig`]).
#[derive(Debug, Clone, PartialEq)]
pub struct SpeedController {
    pid: Pid,
}

impl SpeedController {
    /// A controller at rest.
    pub fn new(cfg: &SpeedControllerConfig) -> Result<Self, Error> {
        Ok(Self {
            pid: Pid::new(cfg.pid)?,
        })
    }

    /// One update: surge speed reference and measurement (m/s); returns `n` (rev/s).
    pub fn update(&mut self, u_ref_mps: f64, u_mps: f64, dt_secs: f64) -> f64 {
        self.pid.update(u_ref_mps, u_mps, dt_secs)
    }

    /// Back to rest.
    pub fn reset(&mut self) {
        self.pid.reset();
    }
}
