//! From a scenario file ([`ScenarioSpec`]) and a vehicle file ([`VehicleParams`]) to a
//! runnable [`Scenario`]: units converted to SI and radians, channels resolved, every value
//! checked with the field it came from.

use super::closed_loop::FeedbackLoop;
use super::columns::Columns;
use super::error::{Origin, Problem, SpecError};
use super::schedule::{Driver, Schedule};
use super::signal::Signal;
use super::spec::*;
use super::times::SampleTimes;
use super::zigzag::ZigZag;
use crate::actuators::Actuator;
use crate::integrate::StepControl;
use crate::pid::{DepthActuation, DepthControllerConfig, PidConfig};
use crate::vehicle::{Current, Vehicle, VehicleParams, idx};
use alloc::format;
use alloc::string::{String, ToString};
use alloc::vec::Vec;
use nalgebra::SVector;

/// State size of the 6-DOF vehicle.
pub const NX: usize = 20;
/// Input size of the 6-DOF vehicle.
pub const NU: usize = 8;

const DEG: f64 = core::f64::consts::PI / 180.0;
/// A state beyond this magnitude (m, rad, m/s, rad/s, rev/s) at a sample means the
/// simulation has diverged, even if it is still finite (RK4 beyond its stability limit grows
/// geometrically and can take thousands of steps to overflow).
pub const DIVERGED: f64 = 1e9;

/// Names of the rigid-body states, in state order.
pub const STATE_NAMES: [&str; 12] = [
    "x", "y", "z", "phi", "theta", "psi", "u", "v", "w", "p", "q", "r",
];

/// Logged commands read from a CSV file (already checked: times strictly increasing, at
/// least one row).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct LoggedInputs {
    /// Sample times, s.
    pub times_secs: Vec<f64>,
    /// `(column name, values)`; the name is an input key (`delta_r`, `n_rpm`, ...).
    pub columns: Vec<(String, Vec<f64>)>,
}

/// The integration method of a scenario.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum IntegratorChoice {
    /// Classical RK4 with a fixed step, s.
    Rk4 {
        /// Step, s.
        step_secs: f64,
    },
    /// Dormand-Prince 5(4) with error control.
    Rk45(StepControl),
}

/// A runnable scenario of the 6-DOF vehicle.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// The vehicle, with the scenario's current.
    pub vehicle: Vehicle,
    /// Initial state `[x y z phi theta psi | u v w p q r | actuators]`.
    pub initial: SVector<f64, NX>,
    /// The inputs.
    pub schedule: Schedule<NX, NU>,
    /// The integrator.
    pub integrator: IntegratorChoice,
    /// Output sample times, s (from 0 to the duration), generated as the run goes.
    pub sample_times: SampleTimes,
    /// The output row layout.
    pub columns: Columns,
    pub(super) n_inputs: usize,
}

/// How an input key maps to a channel: index, factor to SI, the key's unit suffix.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChannelKey {
    /// Input index.
    pub index: usize,
    /// Factor from the key's unit to SI.
    pub scale: f64,
}

/// Resolves an input key (`delta_r`, `delta_r_deg`, `n_rpm`) against the vehicle's inputs.
pub fn resolve_channel(key: &str, vehicle: &Vehicle) -> Result<ChannelKey, Problem> {
    let names = vehicle.input_names();
    if let Some(i) = names.iter().position(|n| n == key) {
        return Ok(ChannelKey {
            index: i,
            scale: 1.0,
        });
    }
    for (suffix, scale, wants_fin) in [("_deg", DEG, true), ("_rpm", 1.0 / 60.0, false)] {
        if let Some(base) = key.strip_suffix(suffix)
            && let Some(i) = names.iter().position(|n| n == base)
        {
            let act = vehicle.actuators()[i];
            let is_fin = matches!(act, Actuator::Fin(_));
            let is_wrench = matches!(act, Actuator::Wrench(_));
            if is_fin != wants_fin || is_wrench {
                let (kind, hint) = if is_wrench {
                    (
                        "a body force or moment (N, N m)",
                        format!("use `{base}` (SI, no unit suffix)"),
                    )
                } else if is_fin {
                    (
                        "a control surface (rad)",
                        format!("use `{base}` (rad) or `{base}_deg`"),
                    )
                } else {
                    (
                        "a thruster (rev/s)",
                        format!("use `{base}` (rev/s) or `{base}_rpm`"),
                    )
                };
                return Err(Problem::WrongUnit {
                    name: key.to_string(),
                    kind,
                    hint,
                });
            }
            return Ok(ChannelKey { index: i, scale });
        }
    }
    Err(Problem::UnknownChannel {
        name: key.to_string(),
        known: channel_keys(vehicle),
    })
}

/// Every input key the vehicle accepts (`n`, `n_rpm`, `delta_r`, `delta_r_deg`, ...).
pub fn channel_keys(vehicle: &Vehicle) -> Vec<String> {
    let mut v = Vec::new();
    for (n, a) in vehicle.input_names().iter().zip(vehicle.actuators()) {
        v.push(n.clone());
        match a {
            Actuator::Fin(_) => v.push(format!("{n}_deg")),
            Actuator::Thruster(_) => v.push(format!("{n}_rpm")),
            Actuator::Wrench(_) => {}
        }
    }
    v
}

pub(crate) fn positive(path: &str, v: f64) -> Result<f64, SpecError> {
    if v > 0.0 && v.is_finite() {
        Ok(v)
    } else {
        Err(SpecError::at(
            path,
            Problem::Invalid {
                value: v,
                expected: "a finite number > 0",
            },
        ))
    }
}

pub(crate) fn finite(path: &str, v: f64) -> Result<f64, SpecError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(SpecError::at(
            path,
            Problem::Invalid {
                value: v,
                expected: "a finite number",
            },
        ))
    }
}

pub(crate) fn angle(
    path: &str,
    rad: Option<f64>,
    deg: Option<f64>,
    name: &str,
) -> Result<f64, SpecError> {
    match (rad, deg) {
        (Some(_), Some(_)) => Err(SpecError::at(
            format!("{path}.{name}_deg"),
            Problem::Conflict {
                first: name.to_string(),
                second: format!("{name}_deg"),
            },
        )),
        (Some(r), None) => finite(&format!("{path}.{name}"), r),
        (None, Some(d)) => Ok(finite(&format!("{path}.{name}_deg"), d)? * DEG),
        (None, None) => Ok(0.0),
    }
}

/// A piecewise-constant schedule from `[[t, value], ...]` (values times `scale`).
fn steps(path: &str, table: &[(f64, f64)], scale: f64, before: f64) -> Result<Signal, SpecError> {
    let mut times = Vec::with_capacity(table.len());
    let mut values = Vec::with_capacity(table.len());
    for (i, &(t, v)) in table.iter().enumerate() {
        let p = format!("{path}[{i}]");
        finite(&p, t)?;
        finite(&p, v)?;
        if let Some(&prev) = times.last()
            && !(t > prev)
        {
            return Err(SpecError::at(
                p,
                Problem::NotIncreasing {
                    index: i,
                    prev,
                    next: t,
                },
            ));
        }
        times.push(t);
        values.push(v * scale);
    }
    if times.is_empty() {
        return Err(SpecError::at(
            path,
            Problem::Invalid {
                value: 0.0,
                expected: "at least one [t_secs, value] entry",
            },
        ));
    }
    Ok(Signal::Steps {
        times_secs: times,
        values,
        before,
    })
}

pub(crate) fn signal_of(
    path: &str,
    spec: &InputSpec,
    scale: f64,
    angle_index: usize,
) -> Result<Driver, SpecError> {
    let s = match spec {
        InputSpec::Constant(v) => {
            return Ok(Driver::Signal(Signal::Constant(finite(path, *v)? * scale)));
        }
        InputSpec::Signal(s) => s,
    };
    let given = [
        s.constant.is_some(),
        s.steps.is_some(),
        s.ramp.is_some(),
        s.sine.is_some(),
        s.zigzag.is_some(),
    ]
    .iter()
    .filter(|b| **b)
    .count();
    if given != 1 {
        return Err(SpecError::at(
            path,
            Problem::ExactlyOne {
                options: "`constant`, `steps`, `ramp`, `sine`, `zigzag`",
            },
        ));
    }
    if let Some(c) = s.constant {
        return Ok(Driver::Signal(Signal::Constant(
            finite(&format!("{path}.constant"), c)? * scale,
        )));
    }
    if let Some(table) = &s.steps {
        return Ok(Driver::Signal(steps(
            &format!("{path}.steps"),
            table,
            scale,
            0.0,
        )?));
    }
    if let Some(r) = &s.ramp {
        let p = format!("{path}.ramp");
        finite(&format!("{p}.start_secs"), r.start_secs)?;
        if !(r.end_secs > r.start_secs) || !r.end_secs.is_finite() {
            return Err(SpecError::at(
                format!("{p}.end_secs"),
                Problem::Invalid {
                    value: r.end_secs,
                    expected: "a time after start_secs",
                },
            ));
        }
        return Ok(Driver::Signal(Signal::Ramp {
            start_secs: r.start_secs,
            end_secs: r.end_secs,
            from: finite(&format!("{p}.from"), r.from)? * scale,
            to: finite(&format!("{p}.to"), r.to)? * scale,
        }));
    }
    if let Some(sn) = &s.sine {
        let p = format!("{path}.sine");
        let freq = match (sn.period_secs, sn.freq_hz) {
            (Some(t), None) => 1.0 / positive(&format!("{p}.period_secs"), t)?,
            (None, Some(f)) => positive(&format!("{p}.freq_hz"), f)?,
            _ => {
                return Err(SpecError::at(
                    p,
                    Problem::ExactlyOne {
                        options: "`period_secs`, `freq_hz`",
                    },
                ));
            }
        };
        return Ok(Driver::Signal(Signal::Sine {
            offset: finite(&format!("{p}.offset"), sn.offset)? * scale,
            amplitude: finite(&format!("{p}.amplitude"), sn.amplitude)? * scale,
            freq_hz: freq,
            phase_rad: finite(&format!("{p}.phase_deg"), sn.phase_deg)? * DEG,
            start_secs: finite(&format!("{p}.start_secs"), sn.start_secs)?,
        }));
    }
    let z = s.zigzag.as_ref().expect("one signal given");
    let p = format!("{path}.zigzag");
    let angle_index = match z.angle.as_deref() {
        None => angle_index,
        Some("psi") => idx::PSI,
        Some("theta") => idx::THETA,
        Some(_) => {
            return Err(SpecError::at(
                format!("{p}.angle"),
                Problem::Invalid {
                    value: f64::NAN,
                    expected: "`psi` or `theta`",
                },
            ));
        }
    };
    if !(z.first_sign == 1.0 || z.first_sign == -1.0) {
        return Err(SpecError::at(
            format!("{p}.first_sign"),
            Problem::Invalid {
                value: z.first_sign,
                expected: "1 or -1",
            },
        ));
    }
    Ok(Driver::ZigZag(ZigZag::new(
        angle_index,
        positive(&format!("{p}.amplitude"), z.amplitude)? * scale,
        positive(&format!("{p}.threshold_deg"), z.threshold_deg)? * DEG,
        finite(&format!("{p}.start_secs"), z.start_secs)?,
        z.first_sign,
    )))
}

/// The integrator of `[integrator]` (RK4 by default, step 0.01 s), with errors naming the key.
pub(crate) fn integrator_of(
    spec: &super::spec::IntegratorSpec,
) -> Result<IntegratorChoice, SpecError> {
    let g = spec;
    Ok(match g.method {
        Method::Rk4 => {
            for (k, v) in [
                ("rtol", g.rtol),
                ("atol", g.atol),
                ("max_step_secs", g.max_step_secs),
                ("min_step_secs", g.min_step_secs),
            ] {
                if v.is_some() {
                    return Err(SpecError::at(
                        format!("integrator.{k}"),
                        Problem::Conflict {
                            first: "method = \"rk4\"".into(),
                            second: k.into(),
                        },
                    ));
                }
            }
            IntegratorChoice::Rk4 {
                step_secs: positive("integrator.step_secs", g.step_secs.unwrap_or(0.01))?,
            }
        }
        Method::Rk45 => {
            if g.step_secs.is_some() {
                return Err(SpecError::at(
                    "integrator.step_secs",
                    Problem::Conflict {
                        first: "method = \"rk45\"".into(),
                        second: "step_secs (use max_step_secs)".into(),
                    },
                ));
            }
            IntegratorChoice::Rk45(StepControl {
                rtol: positive("integrator.rtol", g.rtol.unwrap_or(1e-6))?,
                atol: positive("integrator.atol", g.atol.unwrap_or(1e-8))?,
                h_max_secs: g.max_step_secs.map_or(Ok(f64::INFINITY), |h| {
                    positive("integrator.max_step_secs", h)
                })?,
                h_min_secs: g
                    .min_step_secs
                    .map_or(Ok(1e-10), |h| positive("integrator.min_step_secs", h))?,
                ..StepControl::default()
            })
        }
    })
}

/// Output sample times `k / rate_hz` up to `duration`, plus the duration itself, after
/// checking that a fixed-step integrator would not take more than [`MAX_STEPS`] steps.
pub(crate) fn sample_times_of(
    duration: f64,
    rate_hz: f64,
    integrator: &IntegratorChoice,
) -> Result<SampleTimes, SpecError> {
    if let IntegratorChoice::Rk4 { step_secs } = *integrator {
        let steps = duration / step_secs;
        if steps > MAX_STEPS as f64 {
            return Err(SpecError::at(
                "integrator.step_secs",
                Problem::TooManySteps {
                    steps,
                    max: MAX_STEPS,
                    duration_secs: duration,
                },
            ));
        }
    }
    SampleTimes::new(duration, rate_hz)
}

/// The control rate, Hz, after checking that its ticks (each of which ends an integration
/// step) stay within the step budget [`MAX_STEPS`].
pub(crate) fn control_rate(duration: f64, rate_hz: f64) -> Result<f64, SpecError> {
    let rate = positive("control.rate_hz", rate_hz)?;
    let ticks = duration * rate;
    if ticks > MAX_STEPS as f64 {
        return Err(SpecError::at(
            "control.rate_hz",
            Problem::TooManySteps {
                steps: ticks,
                max: MAX_STEPS,
                duration_secs: duration,
            },
        ));
    }
    Ok(rate)
}

/// Most integration steps of one run: the step budget of the adaptive integrator
/// ([`StepControl::max_steps`]), which fixed-step runs are held to before they start
/// (about 2.5 min of REMUS 100 RK4 on one core of the reference machine).
pub const MAX_STEPS: u64 = 50_000_000;

/// Output samples a run may have by default (`auv run --max-samples`, the Python
/// `simulate`): 10 million rows, about 2.5 GB of CSV for a REMUS 100 scenario.
pub const DEFAULT_MAX_SAMPLES: u64 = 10_000_000;

impl Scenario {
    /// Checks that the run's output fits `max_samples` rows; the error names `output.rate_hz`
    /// with the number of samples asked for.
    pub fn check_samples(&self, max_samples: u64) -> Result<(), SpecError> {
        check_samples(&self.sample_times, self.columns.len(), max_samples)
    }
}

/// See [`Scenario::check_samples`].
pub(crate) fn check_samples(
    times: &SampleTimes,
    columns: usize,
    max_samples: u64,
) -> Result<(), SpecError> {
    let samples = times.count();
    if samples > max_samples {
        return Err(SpecError::at(
            "output.rate_hz",
            Problem::TooManySamples {
                samples,
                max: max_samples,
                bytes: (samples as f64) * (columns as f64) * 8.0,
                duration_secs: times.last(),
                rate_hz: times.rate_hz(),
            },
        ));
    }
    Ok(())
}

/// Generalised force names and their DOF index.
const FORCES: [&str; 6] = ["X", "Y", "Z", "K", "M", "N"];

impl Scenario {
    /// Builds the scenario `spec` for the vehicle `params`, with logged commands when the
    /// scenario has an `[input_csv]`.
    pub fn build(
        spec: &ScenarioSpec,
        params: &VehicleParams,
        logged: Option<&LoggedInputs>,
    ) -> Result<Self, SpecError> {
        let mut vehicle = Vehicle::new(params).map_err(SpecError::vehicle)?;
        let duration = positive("duration_secs", spec.duration_secs)?;

        // Current (Fossen: towards beta_c, clockwise from north).
        let c = &spec.current;
        finite("current.speed_mps", c.speed_mps)?;
        if c.speed_mps < 0.0 {
            return Err(SpecError::at(
                "current.speed_mps",
                Problem::Invalid {
                    value: c.speed_mps,
                    expected: ">= 0 (give the direction in beta_c_deg)",
                },
            ));
        }
        vehicle.set_current(Current {
            speed_mps: c.speed_mps,
            direction_rad: finite("current.beta_c_deg", c.beta_c_deg)? * DEG,
            down_mps: finite("current.down_mps", c.down_mps)?,
        });

        // Initial state.
        let i = &spec.initial;
        let eta = [
            finite("initial.x", i.x)?,
            finite("initial.y", i.y)?,
            finite("initial.z", i.z)?,
            angle("initial", i.phi, i.phi_deg, "phi")?,
            angle("initial", i.theta, i.theta_deg, "theta")?,
            angle("initial", i.psi, i.psi_deg, "psi")?,
        ];
        let nu = [
            finite("initial.u", i.u)?,
            finite("initial.v", i.v)?,
            finite("initial.w", i.w)?,
            finite("initial.p", i.p)?,
            finite("initial.q", i.q)?,
            finite("initial.r", i.r)?,
        ];
        let initial = Vehicle::state_euler(eta, nu);

        let integrator = integrator_of(&spec.integrator)?;
        let sample_times = sample_times_of(duration, spec.output.rate_hz, &integrator)?;

        // Inputs.
        let mut schedule = Schedule::<NX, NU>::new(control_rate(duration, spec.control.rate_hz)?);
        let mut driven: Vec<(usize, String)> = Vec::new();
        fn claim(
            driven: &mut Vec<(usize, String)>,
            ch: usize,
            by: String,
            vehicle: &Vehicle,
        ) -> Result<(), SpecError> {
            if let Some((_, first)) = driven.iter().find(|(c, _)| *c == ch) {
                return Err(SpecError::at(
                    by.clone(),
                    Problem::DrivenTwice {
                        channel: vehicle.input_names()[ch].clone(),
                        first: first.clone(),
                        second: by,
                    },
                ));
            }
            driven.push((ch, by));
            Ok(())
        }
        for (key, input) in &spec.inputs {
            let path = format!("inputs.{key}");
            let ck = resolve_channel(key, &vehicle).map_err(|p| SpecError::at(path.clone(), p))?;
            claim(&mut driven, ck.index, path.clone(), &vehicle)?;
            let default_angle = if vehicle.input_names()[ck.index] == "delta_s" {
                idx::THETA
            } else {
                idx::PSI
            };
            schedule.set(ck.index, signal_of(&path, input, ck.scale, default_angle)?);
        }
        if let Some(csv) = &spec.input_csv {
            let logged = logged.ok_or_else(|| {
                SpecError::at("input_csv.file", Problem::Missing { field: "file" })
            })?;
            let wanted: Option<&Vec<String>> = csv.columns.as_ref();
            if let Some(w) = wanted {
                for (k, name) in w.iter().enumerate() {
                    if !logged.columns.iter().any(|(n, _)| n == name) {
                        return Err(SpecError::at(
                            format!("input_csv.columns[{k}]"),
                            Problem::UnknownColumn {
                                name: name.clone(),
                                known: logged.columns.iter().map(|(n, _)| n.clone()).collect(),
                            },
                        ));
                    }
                }
            }
            for (name, values) in &logged.columns {
                let selected = wanted.is_none_or(|w| w.contains(name));
                if !selected {
                    continue;
                }
                let ck = match resolve_channel(name, &vehicle) {
                    Ok(ck) => ck,
                    // Without an explicit list, columns that are not inputs are ignored.
                    Err(Problem::UnknownChannel { .. }) if wanted.is_none() => continue,
                    Err(p) => {
                        return Err(SpecError::in_file(Origin::InputCsv, name.clone(), p));
                    }
                };
                claim(&mut driven, ck.index, format!("input_csv:{name}"), &vehicle)?;
                schedule.set(
                    ck.index,
                    Driver::Signal(Signal::Steps {
                        times_secs: logged.times_secs.clone(),
                        values: values.iter().map(|v| v * ck.scale).collect(),
                        before: values[0] * ck.scale,
                    }),
                );
            }
        }

        // Feedback loops.
        let loops: [(&'static str, &Option<LoopSpec>, usize, bool); 4] = [
            ("depth", &spec.control.depth, idx::Z, false),
            ("heading", &spec.control.heading, idx::PSI, true),
            ("speed", &spec.control.speed, idx::U, false),
            ("pitch", &spec.control.pitch, idx::THETA, true),
        ];
        let mut ref_names = Vec::new();
        let mut thrust_channels: Vec<usize> = Vec::new();
        for (name, l, state, is_angle) in loops {
            let Some(l) = l else { continue };
            let path = format!("control.{name}");
            let setpoint = match (&l.setpoints, &l.setpoints_deg) {
                (Some(s), None) => steps(&format!("{path}.setpoints"), s, 1.0, 0.0)?,
                (None, Some(s)) if is_angle => {
                    steps(&format!("{path}.setpoints_deg"), s, DEG, 0.0)?
                }
                (None, Some(_)) => {
                    return Err(SpecError::at(
                        format!("{path}.setpoints_deg"),
                        Problem::WrongUnit {
                            name: "setpoints_deg".into(),
                            kind: "not an angle loop",
                            hint: "use `setpoints`".into(),
                        },
                    ));
                }
                (Some(_), Some(_)) => {
                    return Err(SpecError::at(
                        format!("{path}.setpoints_deg"),
                        Problem::Conflict {
                            first: "setpoints".into(),
                            second: "setpoints_deg".into(),
                        },
                    ));
                }
                (None, None) => {
                    return Err(SpecError::at(
                        path.clone(),
                        Problem::Missing {
                            field: if is_angle {
                                "setpoints_deg"
                            } else {
                                "setpoints"
                            },
                        },
                    ));
                }
            };
            // Where the output goes: a channel (with unit) or a generalised force (through
            // the thrusters' allocation, or straight to the axis of a wrench-commanded
            // vehicle, whose allocation is the identity).
            let force = FORCES.iter().position(|f| *f == l.output);
            let targets: Vec<(usize, f64)> = match force {
                Some(dof) => {
                    let t = vehicle.allocation_matrix();
                    let thr: Vec<usize> = vehicle
                        .actuators()
                        .iter()
                        .enumerate()
                        .filter(|(_, a)| matches!(a, Actuator::Thruster(_) | Actuator::Wrench(_)))
                        .map(|(i, _)| i)
                        .collect();
                    let gains = allocate(&t, &thr, dof);
                    if gains.iter().all(|(_, g)| g.abs() < 1e-12) {
                        return Err(SpecError::at(
                            format!("{path}.output"),
                            Problem::Invalid {
                                value: f64::NAN,
                                expected: "a force or moment the vehicle's thrusters (or commanded wrench axes) can produce",
                            },
                        ));
                    }
                    for &(ch, _) in &gains {
                        if !thrust_channels.contains(&ch) {
                            thrust_channels.push(ch);
                        }
                    }
                    gains
                }
                None => {
                    let ck = resolve_channel(&l.output, &vehicle).map_err(|p| {
                        let p = match p {
                            Problem::UnknownChannel { name, mut known } => {
                                known.extend(FORCES.iter().map(|s| s.to_string()));
                                Problem::UnknownChannel { name, known }
                            }
                            p => p,
                        };
                        SpecError::at(format!("{path}.output"), p)
                    })?;
                    alloc::vec![(ck.index, ck.scale)]
                }
            };
            for &(ch, _) in &targets {
                if force.is_none() {
                    claim(&mut driven, ch, format!("{path}.output"), &vehicle)?;
                } else if let Some((_, first)) = driven
                    .iter()
                    .find(|(c, b)| *c == ch && !b.starts_with("control."))
                {
                    return Err(SpecError::at(
                        format!("{path}.output"),
                        Problem::DrivenTwice {
                            channel: vehicle.input_names()[ch].clone(),
                            first: first.clone(),
                            second: format!("{path}.output"),
                        },
                    ));
                }
            }
            let mut cfg = PidConfig::new(
                finite(&format!("{path}.kp"), l.kp)?,
                finite(&format!("{path}.ki"), l.ki)?,
                finite(&format!("{path}.kd"), l.kd)?,
            );
            cfg.bias = finite(&format!("{path}.bias"), l.bias)?;
            cfg.derivative_filter_secs = finite(
                &format!("{path}.derivative_filter_secs"),
                l.derivative_filter_secs,
            )?;
            if let Some(lim) = l.limit {
                let lim = positive(&format!("{path}.limit"), lim)?;
                cfg = cfg.with_limits(-lim, lim);
            }
            cfg.wrap_angle = is_angle;
            let mut fl = if name == "depth" {
                let inner = match &l.pitch {
                    Some(p) => {
                        let pp = format!("{path}.pitch");
                        let mut c = PidConfig::new(
                            finite(&format!("{pp}.kp"), p.kp)?,
                            finite(&format!("{pp}.ki"), p.ki)?,
                            finite(&format!("{pp}.kd"), p.kd)?,
                        );
                        if let Some(lim) = p.limit {
                            let lim = positive(&format!("{pp}.limit"), lim)?;
                            c = c.with_limits(-lim, lim);
                        }
                        c.wrap_angle = true;
                        Some(c)
                    }
                    None => None,
                };
                let dc = DepthControllerConfig {
                    actuation: if force.is_some() {
                        DepthActuation::VerticalThrust
                    } else {
                        DepthActuation::SternPlane
                    },
                    depth: cfg,
                    pitch: inner,
                };
                FeedbackLoop::depth(idx::Z, idx::THETA, setpoint, &dc)
            } else {
                if l.pitch.is_some() {
                    return Err(SpecError::at(
                        format!("{path}.pitch"),
                        Problem::Invalid {
                            value: f64::NAN,
                            expected: "an inner pitch loop only under [control.depth]",
                        },
                    ));
                }
                FeedbackLoop::pid(name, state, setpoint, cfg)
            }
            .map_err(|e| SpecError::at(path.clone(), Problem::Model(e)))?;
            for (ch, g) in targets {
                fl.drive(ch, g);
            }
            ref_names.push(match name {
                "depth" => "z_ref",
                "heading" => "psi_ref",
                "speed" => "u_ref",
                _ => "theta_ref",
            });
            schedule.add_loop(fl);
        }
        for ch in thrust_channels {
            if let Actuator::Thruster(t) = vehicle.actuators()[ch] {
                schedule.map_thrust(ch, t.t_nn_forward, t.t_nn_reverse);
            }
        }

        // Output columns.
        let n_inputs = vehicle.actuators().len();
        let mut names: Vec<String> = alloc::vec!["t".to_string()];
        names.extend(STATE_NAMES.iter().map(|s| s.to_string()));
        names.extend(vehicle.input_names().iter().cloned());
        names.extend(vehicle.input_names().iter().map(|n| format!("{n}_actual")));
        names.extend(ref_names.iter().map(|s| s.to_string()));
        let columns = Columns {
            states: 1..13,
            inputs: 13..13 + n_inputs,
            actuators: 13 + n_inputs..13 + 2 * n_inputs,
            references: 13 + 2 * n_inputs..13 + 2 * n_inputs + ref_names.len(),
            names,
        };
        Ok(Self {
            vehicle,
            initial,
            schedule,
            integrator,
            sample_times,
            columns,
            n_inputs,
        })
    }
}

/// Least-squares allocation of a unit generalised force in DOF `dof` to the thrusters `thr`
/// (columns of `t`): the minimum-norm thrusts that produce it with no force or moment in the
/// other DOFs, as far as the thrusters can (pseudo-inverse). Returns `(channel, N per unit)`.
pub fn allocate(
    t: &[[f64; crate::actuators::MAX_ACTUATORS]; 6],
    thr: &[usize],
    dof: usize,
) -> Vec<(usize, f64)> {
    let n = thr.len();
    if n == 0 {
        return Vec::new();
    }
    let m = nalgebra::DMatrix::<f64>::from_fn(6, n, |i, j| t[i][thr[j]]);
    let Ok(pinv) = m.clone().pseudo_inverse(1e-9) else {
        return Vec::new();
    };
    let gains: Vec<f64> = (0..n).map(|j| pinv[(j, dof)]).collect();
    // Rounding leaves ~1e-17 on thrusters that do not act in `dof`; the square-root thrust
    // map would turn that into a visible command, so drop it.
    let big = gains.iter().fold(0.0_f64, |m, g| m.max(g.abs()));
    thr.iter()
        .zip(gains)
        .filter(|(_, g)| g.abs() > 1e-9 * big)
        .map(|(&ch, g)| (ch, g))
        .collect()
}
