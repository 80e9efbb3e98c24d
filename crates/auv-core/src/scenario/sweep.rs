//! Monte Carlo sweeps: the nominal scenario, its dispersions and metrics, and the run of one
//! sweep member `(seed, run)`, a pure function of its arguments (so any thread, process or
//! machine computes the same numbers).

use super::build::{LoggedInputs, Scenario};
use super::columns::Columns;
use super::dispersion::{Dispersion, Distribution};
use super::error::{Problem, SpecError};
use super::metrics::{Metric, MetricKind, MetricState, Reference};
use super::rng::RunRng;
use super::run::RunError;
use super::spec::*;
use crate::vehicle::VehicleParams;
use alloc::format;
use alloc::string::{String, ToString};
use alloc::vec::Vec;

/// One dispersed setting.
#[derive(Debug, Clone, PartialEq)]
pub struct Dispersed {
    /// Its path (`vehicle.<path>` or a scenario path).
    pub path: String,
    /// The nominal value.
    pub nominal: f64,
    /// The distribution.
    pub dispersion: Dispersion,
}

/// A sweep: nominal scenario and vehicle, dispersions, metrics.
#[derive(Debug, Clone)]
pub struct SweepPlan {
    spec: ScenarioSpec,
    params: VehicleParams,
    logged: Option<LoggedInputs>,
    /// Dispersed settings, in file order (each draws from its own random stream).
    pub dispersed: Vec<Dispersed>,
    /// `(name, metric)` in file order.
    pub metrics: Vec<(String, Metric)>,
    /// Output columns of every run.
    pub columns: Columns,
}

/// The result of one run.
#[derive(Debug, Clone, PartialEq)]
pub struct RunOutcome {
    /// Run index.
    pub run: u64,
    /// Drawn values, in the order of [`SweepPlan::dispersed`].
    pub draws: Vec<f64>,
    /// Metric values (NaN when undefined or failed), in the order of [`SweepPlan::metrics`].
    pub metrics: Vec<f64>,
    /// Why the run failed (`None`: it succeeded).
    pub failure: Option<String>,
    /// The run was stopped by its output callback (not a failure of the model).
    pub stopped: bool,
}

/// Degrees per radian.
const TO_DEG: f64 = 180.0 / core::f64::consts::PI;

/// Columns that are angles (wrapped in errors) and columns in rad or rad/s (that accept a
/// `_deg` suffix).
fn angle_kind(cols: &Columns, c: usize, fin_inputs: &[usize]) -> (bool, bool) {
    let name = cols.names[c].as_str();
    let wrapped = matches!(name, "phi" | "theta" | "psi" | "psi_ref" | "theta_ref");
    let radians = wrapped || matches!(name, "p" | "q" | "r") || fin_inputs.contains(&c);
    (wrapped, radians)
}

/// Resolves `name` (a column, or a radian column with `_deg`) to `(column, scale, wrap)`.
fn column_of(
    cols: &Columns,
    name: &str,
    fin_cols: &[usize],
) -> Result<(usize, f64, bool), Problem> {
    if let Some(c) = cols.index(name) {
        let (w, _) = angle_kind(cols, c, fin_cols);
        return Ok((c, 1.0, w));
    }
    if let Some(base) = name.strip_suffix("_deg")
        && let Some(c) = cols.index(base)
    {
        let (w, rad) = angle_kind(cols, c, fin_cols);
        if rad {
            return Ok((c, TO_DEG, w));
        }
    }
    let mut known: Vec<String> = cols.names[1..].to_vec();
    for c in 1..cols.len() {
        if angle_kind(cols, c, fin_cols).1 {
            known.push(format!("{}_deg", cols.names[c]));
        }
    }
    Err(Problem::UnknownColumn {
        name: name.to_string(),
        known,
    })
}

impl SweepPlan {
    /// Checks the sweep section against the nominal scenario (which must build).
    pub fn new(
        spec: &ScenarioSpec,
        params: &VehicleParams,
        logged: Option<&LoggedInputs>,
    ) -> Result<Self, SpecError> {
        let nominal = Scenario::build(spec, params, logged)?;
        let columns = nominal.columns.clone();
        let fin_cols: Vec<usize> = nominal
            .vehicle
            .actuators()
            .iter()
            .enumerate()
            .filter(|(_, a)| matches!(a, crate::actuators::Actuator::Fin(_)))
            .flat_map(|(i, _)| [columns.inputs.start + i, columns.actuators.start + i])
            .collect();
        let empty = SweepSpec::default();
        let sweep = spec.sweep.as_ref().unwrap_or(&empty);
        let mut dispersed = Vec::new();
        for (k, d) in sweep.disperse.iter().enumerate() {
            let p = format!("sweep.disperse[{k}]");
            let nominal = match d.path.strip_prefix("vehicle.") {
                Some(vp) => params.param(vp),
                None => spec.param(&d.path),
            }
            .ok_or_else(|| {
                SpecError::at(
                    format!("{p}.path"),
                    Problem::UnknownPath {
                        path: d.path.clone(),
                    },
                )
            })?;
            let req = |v: Option<f64>, field: &'static str| -> Result<f64, SpecError> {
                match v {
                    Some(x) if x.is_finite() => Ok(x),
                    Some(x) => Err(SpecError::at(
                        format!("{p}.{field}"),
                        Problem::Invalid {
                            value: x,
                            expected: "a finite number",
                        },
                    )),
                    None => Err(SpecError::at(p.clone(), Problem::Missing { field })),
                }
            };
            let no = |v: Option<f64>, field: &str, why: &str| -> Result<(), SpecError> {
                match v {
                    Some(_) => Err(SpecError::at(
                        format!("{p}.{field}"),
                        Problem::Conflict {
                            first: field.to_string(),
                            second: why.to_string(),
                        },
                    )),
                    None => Ok(()),
                }
            };
            let dist = match d.dist {
                DistName::Normal => {
                    no(d.low, "low", "dist = \"normal\"")?;
                    no(d.high, "high", "dist = \"normal\"")?;
                    no(d.half_width, "half_width", "dist = \"normal\"")?;
                    let std = req(d.std, "std")?;
                    if std < 0.0 {
                        return Err(SpecError::at(
                            format!("{p}.std"),
                            Problem::Invalid {
                                value: std,
                                expected: ">= 0",
                            },
                        ));
                    }
                    Distribution::Normal { mean: d.mean, std }
                }
                DistName::Uniform => {
                    no(d.std, "std", "dist = \"uniform\"")?;
                    no(d.mean, "mean", "dist = \"uniform\"")?;
                    let (low, high) = match (d.low, d.high, d.half_width) {
                        (Some(_), Some(_), None) => (req(d.low, "low")?, req(d.high, "high")?),
                        (None, None, Some(_)) => {
                            let hw = req(d.half_width, "half_width")?;
                            if d.relative {
                                (-hw, hw)
                            } else {
                                (nominal - hw, nominal + hw)
                            }
                        }
                        _ => {
                            return Err(SpecError::at(
                                p,
                                Problem::ExactlyOne {
                                    options: "`low` and `high`, or `half_width`",
                                },
                            ));
                        }
                    };
                    if !(high >= low) {
                        return Err(SpecError::at(
                            format!("{p}.high"),
                            Problem::Invalid {
                                value: high,
                                expected: ">= low",
                            },
                        ));
                    }
                    Distribution::Uniform { low, high }
                }
            };
            dispersed.push(Dispersed {
                path: d.path.clone(),
                nominal,
                dispersion: Dispersion {
                    dist,
                    relative: d.relative,
                },
            });
        }
        let duration = spec.duration_secs;
        let mut metrics = Vec::new();
        for (k, m) in sweep.metric.iter().enumerate() {
            let p = format!("sweep.metric[{k}]");
            if metrics.iter().any(|(n, _): &(String, Metric)| *n == m.name) || m.name.is_empty() {
                return Err(SpecError::at(
                    format!("{p}.name"),
                    Problem::Invalid {
                        value: f64::NAN,
                        expected: "a unique, non-empty name",
                    },
                ));
            }
            let (column, scale, wrap) = column_of(&columns, &m.channel, &fin_cols)
                .map_err(|e| SpecError::at(format!("{p}.channel"), e))?;
            let need = |v: Option<f64>, field: &'static str| {
                v.ok_or_else(|| SpecError::at(p.clone(), Problem::Missing { field }))
            };
            let kind = match m.kind {
                MetricName::Final => MetricKind::Final,
                MetricName::Max => MetricKind::Max,
                MetricName::Min => MetricKind::Min,
                MetricName::MaxAbs => MetricKind::MaxAbs,
                MetricName::Mean => MetricKind::Mean,
                MetricName::SettlingTime => {
                    let band = need(m.band, "band")?;
                    if !(band > 0.0) {
                        return Err(SpecError::at(
                            format!("{p}.band"),
                            Problem::Invalid {
                                value: band,
                                expected: "> 0",
                            },
                        ));
                    }
                    MetricKind::SettlingTime {
                        target: m.target,
                        band,
                    }
                }
                MetricName::RmsError => {
                    let reference = match (&m.reference, m.target) {
                        (Some(r), None) => {
                            let (c, _, _) = column_of(&columns, r, &fin_cols)
                                .map_err(|e| SpecError::at(format!("{p}.reference"), e))?;
                            Reference::Column(c)
                        }
                        (None, Some(v)) => Reference::Value(v),
                        _ => {
                            return Err(SpecError::at(
                                p,
                                Problem::ExactlyOne {
                                    options: "`reference` (a column) or `target` (a value)",
                                },
                            ));
                        }
                    };
                    MetricKind::RmsError { reference }
                }
                MetricName::TimeToReach => MetricKind::TimeToReach {
                    value: need(m.value, "value")?,
                },
                MetricName::Overshoot => MetricKind::OvershootPercent {
                    target: need(m.target, "target")?,
                },
            };
            metrics.push((
                m.name.clone(),
                Metric {
                    column,
                    scale,
                    wrap,
                    kind,
                    from_secs: m.from_secs.unwrap_or(0.0),
                    to_secs: m.to_secs.unwrap_or(duration),
                },
            ));
        }
        Ok(Self {
            spec: spec.clone(),
            params: params.clone(),
            logged: logged.cloned(),
            dispersed,
            metrics,
            columns,
        })
    }

    /// The values drawn for run `run` of a sweep with seed `seed`.
    pub fn draws(&self, seed: u64, run: u64) -> Vec<f64> {
        self.dispersed
            .iter()
            .enumerate()
            .map(|(k, d)| {
                d.dispersion
                    .draw(d.nominal, &mut RunRng::new(seed, run, k as u64))
            })
            .collect()
    }

    /// The scenario of run `run`: the nominal one with the drawn values in place.
    pub fn scenario(&self, draws: &[f64]) -> Result<Scenario, SpecError> {
        let mut spec = self.spec.clone();
        let mut params = self.params.clone();
        for (d, &v) in self.dispersed.iter().zip(draws) {
            let ok = match d.path.strip_prefix("vehicle.") {
                Some(vp) => params.set_param(vp, v).is_ok(),
                None => spec.set_param(&d.path, v),
            };
            debug_assert!(ok, "checked in SweepPlan::new");
        }
        Scenario::build(&spec, &params, self.logged.as_ref())
    }

    /// The outcome of run `run` before it runs (drawn values, NaN metrics) and its scenario,
    /// or the outcome of a drawn scenario that does not build.
    fn prepare(&self, seed: u64, run: u64) -> Result<(RunOutcome, Scenario), RunOutcome> {
        let draws = self.draws(seed, run);
        let mut outcome = RunOutcome {
            run,
            metrics: alloc::vec![f64::NAN; self.metrics.len()],
            draws,
            failure: None,
            stopped: false,
        };
        match self.scenario(&outcome.draws) {
            Ok(s) => Ok((outcome, s)),
            Err(e) => {
                outcome.failure = Some(format!("invalid drawn scenario: {e}"));
                Err(outcome)
            }
        }
    }

    fn metric_states(&self) -> Vec<MetricState<'_>> {
        self.metrics
            .iter()
            .map(|(_, m)| MetricState::new(m))
            .collect()
    }

    /// Runs member `run` of the sweep with seed `seed`. Every output row goes to `rows`
    /// (which returns `false` to stop the run, e.g. on interruption).
    pub fn run<F: FnMut(&[f64]) -> bool>(&self, seed: u64, run: u64, mut rows: F) -> RunOutcome {
        let (mut outcome, mut scenario) = match self.prepare(seed, run) {
            Ok(p) => p,
            Err(failed) => return failed,
        };
        let mut states = self.metric_states();
        let result = scenario.run(|row| {
            for s in &mut states {
                s.observe(row[0], row);
            }
            rows(row)
        });
        match result {
            Ok(_) => {
                for (v, s) in outcome.metrics.iter_mut().zip(&states) {
                    *v = s.finish();
                }
            }
            Err(RunError::Stopped { .. }) => outcome.stopped = true,
            Err(e) => outcome.failure = Some(e.to_string()),
        }
        outcome
    }

    /// Why the runs of this sweep cannot share SIMD lanes, in a sentence (`None`: they can,
    /// [`SweepPlan::run_group`] runs them in groups). Lanes share the vehicle's parameters
    /// except the current and `damping.crossflow.cd_2d`, and their integration steps.
    pub fn lanes_blocked(&self) -> Option<String> {
        if matches!(self.spec.integrator.method, Method::Rk45) {
            return Some(
                "the adaptive integrator (`rk45`) chooses each run's own steps".to_string(),
            );
        }
        let shared = self.dispersed.iter().find(|d| {
            d.path
                .strip_prefix("vehicle.")
                .is_some_and(|p| !LANE_VEHICLE_PATHS.contains(&p))
        });
        if let Some(d) = shared {
            return Some(format!(
                "`{}` is dispersed, and runs in lanes share every vehicle parameter but {}",
                d.path,
                LANE_VEHICLE_PATHS.join(", ")
            ));
        }
        None
    }

    /// Runs the members `runs` of the sweep with seed `seed`, in groups of SIMD lanes when the
    /// sweep allows it ([`SweepPlan::lanes_blocked`]) and the processor has AVX2, else one by
    /// one; `stop` is asked now and then (a stopped run is marked so). Each outcome, in the
    /// order of `runs`, is bit for bit [`SweepPlan::run`]'s.
    pub fn run_group(&self, seed: u64, runs: &[u64], stop: &dyn Fn() -> bool) -> Vec<RunOutcome> {
        if self.lanes_blocked().is_none() {
            #[cfg(all(feature = "std", target_arch = "x86_64"))]
            if crate::integrate::ensemble::Width::detect()
                == crate::integrate::ensemble::Width::Avx2
            {
                // A model branch not written as a lane-wise choice panics (`Lanes::re`) rather
                // than give one lane's branch to all: its runs then go one by one.
                let lanes = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                    // SAFETY: the processor has AVX2 (detected above).
                    #[allow(unsafe_code)]
                    unsafe {
                        self.run_group_avx2(seed, runs, stop)
                    }
                }));
                if let Ok(outcomes) = lanes {
                    return outcomes;
                }
            }
        }
        self.run_each(seed, runs, stop)
    }

    /// Members per group of [`SweepPlan::run_group`] on this processor (1: one by one).
    pub fn group_lanes(&self) -> usize {
        #[cfg(all(feature = "std", target_arch = "x86_64"))]
        if self.lanes_blocked().is_none()
            && crate::integrate::ensemble::Width::detect()
                == crate::integrate::ensemble::Width::Avx2
        {
            return 4;
        }
        1
    }

    /// [`SweepPlan::run_group_in`] at 4 lanes, compiled for AVX2 (no FMA).
    #[cfg(all(feature = "std", target_arch = "x86_64"))]
    #[target_feature(enable = "avx2")]
    fn run_group_avx2(&self, seed: u64, runs: &[u64], stop: &dyn Fn() -> bool) -> Vec<RunOutcome> {
        self.run_group_in::<4>(seed, runs, stop)
    }

    /// Runs the members `runs` one by one ([`SweepPlan::run`], `stop` asked at every row).
    pub fn run_each(&self, seed: u64, runs: &[u64], stop: &dyn Fn() -> bool) -> Vec<RunOutcome> {
        runs.iter()
            .map(|&r| self.run(seed, r, |_| !stop()))
            .collect()
    }

    /// [`SweepPlan::run_group`] in groups of `L` lanes (the last padded with copies of its last
    /// member) with the code compiled for the baseline instructions, whether or not
    /// [`SweepPlan::lanes_blocked`]: a group whose members cannot share lanes runs them alone.
    #[inline(always)]
    pub fn run_group_in<const L: usize>(
        &self,
        seed: u64,
        runs: &[u64],
        stop: &dyn Fn() -> bool,
    ) -> Vec<RunOutcome> {
        let mut out = Vec::with_capacity(runs.len());
        for group in runs.chunks(L) {
            let mut outcomes = Vec::with_capacity(L);
            let mut scenarios = Vec::with_capacity(L);
            for &r in group {
                match self.prepare(seed, r) {
                    Ok((o, s)) => {
                        outcomes.push(o);
                        scenarios.push(s);
                    }
                    Err(failed) => outcomes.push(failed),
                }
            }
            if scenarios.len() < group.len() || self.lanes_blocked().is_some() {
                out.extend(self.run_each(seed, group, stop));
                continue;
            }
            while scenarios.len() < L {
                let last = scenarios[scenarios.len() - 1].clone();
                scenarios.push(last);
            }
            let mut states: Vec<Vec<MetricState<'_>>> =
                (0..L).map(|_| self.metric_states()).collect();
            match super::lanes::run_together::<L>(&mut scenarios, &mut states, stop) {
                super::lanes::Together::Done => {
                    for (o, st) in outcomes.iter_mut().zip(&states) {
                        for (v, s) in o.metrics.iter_mut().zip(st) {
                            *v = s.finish();
                        }
                    }
                    out.extend(outcomes);
                }
                super::lanes::Together::Stopped => out.extend(outcomes.into_iter().map(|mut o| {
                    o.stopped = true;
                    o
                })),
                super::lanes::Together::Apart => out.extend(self.run_each(seed, group, stop)),
            }
        }
        out
    }
}

/// The vehicle parameters (paths under `vehicle.`) in which runs in lanes may differ.
const LANE_VEHICLE_PATHS: &[&str] = &["damping.crossflow.cd_2d"];
