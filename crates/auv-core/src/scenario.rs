//! Scenarios: input schedules, closed-loop missions and Monte Carlo dispersions, as pure
//! computation (the CLI reads the files and writes the results).
//!
//! - [`signal`]: open-loop commands (constant, steps, ramps, sines, logged tables).
//! - [`zigzag`]: the zig-zag manoeuvre, reversing at heading thresholds read from the state.
//! - [`closed_loop`]: PID loops on depth, heading, speed with set-point schedules.
//! - [`schedule`]: all of these on the channels of a system, as an
//!   [`InputSource`](crate::integrate::InputSource) with breakpoints at every change.
//! - [`metrics`]: per-run metrics evaluated while the samples stream.
//! - [`rng`], [`dispersion`]: reproducible per-run random draws.

pub mod build;
pub mod closed_loop;
pub mod columns;
pub mod dispersion;
pub mod error;
mod lanes;
pub mod metrics;
pub mod paths;
pub mod rng;
pub mod run;
pub mod schedule;
pub mod signal;
pub mod spec;
pub mod subsystem;
pub mod sweep;
pub mod times;
pub mod zigzag;

pub use build::{IntegratorChoice, LoggedInputs, Scenario};
pub use closed_loop::{Controller, FeedbackLoop};
pub use columns::Columns;
pub use dispersion::{Dispersion, Distribution};
pub use error::{Origin, Problem, Spec, SpecError};
pub use metrics::{Metric, MetricKind, MetricState, Reference};
pub use rng::RunRng;
pub use run::{RunError, RunInfo};
pub use schedule::{Driver, Schedule};
pub use signal::Signal;
pub use sweep::{RunOutcome, SweepPlan};
pub use times::SampleTimes;
pub use zigzag::ZigZag;
