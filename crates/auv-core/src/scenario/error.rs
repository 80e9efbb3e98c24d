//! Errors of building a scenario: each names the field (dotted path in the file it belongs
//! to) and carries values; the CLI turns them into file, line and column. They are the
//! [`Error::Spec`](crate::Error::Spec) variant of the crate's one error type.

use alloc::string::String;
use alloc::vec::Vec;

/// Which file a problem is in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Origin {
    /// The scenario file.
    Scenario,
    /// The vehicle file.
    Vehicle,
    /// The logged-input CSV (the path is the column name).
    InputCsv,
}

/// What is wrong.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Problem {
    /// A value out of its range.
    #[error("{value} is invalid: expected {expected}")]
    Invalid {
        /// The value.
        value: f64,
        /// What was expected.
        expected: &'static str,
    },
    /// A required setting is missing.
    #[error("missing `{field}`")]
    Missing {
        /// The missing key.
        field: &'static str,
    },
    /// Two settings that exclude each other.
    #[error("`{first}` and `{second}` cannot both be given")]
    Conflict {
        /// One key.
        first: String,
        /// The other.
        second: String,
    },
    /// A table must have exactly one of several keys.
    #[error("give exactly one of {options}")]
    ExactlyOne {
        /// The keys.
        options: &'static str,
    },
    /// A name that is not an input channel of the vehicle.
    #[error("the vehicle has no input `{name}`")]
    UnknownChannel {
        /// The name given.
        name: String,
        /// The names the vehicle has (with unit suffixes).
        known: Vec<String>,
    },
    /// A unit suffix that does not fit the channel.
    #[error("`{name}` is {kind}: {hint}")]
    WrongUnit {
        /// The key given.
        name: String,
        /// What the channel is.
        kind: &'static str,
        /// The keys that would work.
        hint: String,
    },
    /// A channel driven twice.
    #[error("input `{channel}` is driven twice (by `{first}` and `{second}`)")]
    DrivenTwice {
        /// The channel.
        channel: String,
        /// One driver.
        first: String,
        /// The other.
        second: String,
    },
    /// A name that is not an output column (metrics).
    #[error("no output column `{name}`")]
    UnknownColumn {
        /// The name given.
        name: String,
        /// The columns there are.
        known: Vec<String>,
    },
    /// Times of a schedule that do not increase.
    #[error("times must increase strictly: {next} s follows {prev} s (entry {index})")]
    NotIncreasing {
        /// Entry index (0-based).
        index: usize,
        /// The earlier time.
        prev: f64,
        /// The offending time.
        next: f64,
    },
    /// A dispersion path that addresses nothing numeric.
    #[error("`{path}` is not a numeric setting of this scenario")]
    UnknownPath {
        /// The path.
        path: String,
    },
    /// The vehicle (or a controller) rejected its parameters.
    #[error("{0}")]
    Model(crate::error::Error),
    /// More output samples than the limit (`--max-samples`).
    #[error(
        "{duration_secs} s at {rate_hz} Hz is {samples} output samples ({bytes:.3e} bytes of doubles), more than the limit of {max}"
    )]
    TooManySamples {
        /// Samples asked for (saturated at `u64::MAX`).
        samples: u64,
        /// The limit.
        max: u64,
        /// Size of the samples as doubles, bytes (`samples x columns x 8`).
        bytes: f64,
        /// Duration, s.
        duration_secs: f64,
        /// Output rate, Hz.
        rate_hz: f64,
    },
    /// A fixed-step run that would take more steps than the step budget.
    #[error(
        "{duration_secs} s at this step or control rate is {steps:.3e} integration steps, more than the budget of {max}"
    )]
    TooManySteps {
        /// Steps asked for.
        steps: f64,
        /// The budget.
        max: u64,
        /// Duration, s.
        duration_secs: f64,
    },
}

/// What [`Error::Spec`](crate::Error::Spec) holds: which file, which field, what is wrong.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{path}: {problem}")]
pub struct Spec {
    /// Which file.
    pub origin: Origin,
    /// Dotted path of the field in that file (`inputs.delta_r_deg`, `thrusters[0].T_nn_forward`).
    pub path: String,
    /// What is wrong.
    pub problem: Problem,
}

/// A scenario that cannot be built: the crate's one [`Error`](crate::Error), as its
/// [`Error::Spec`](crate::Error::Spec) variant (the name stays for the builders' signatures).
pub type SpecError = crate::Error;

impl crate::Error {
    /// A problem at `path` of the scenario file.
    pub fn at(path: impl Into<String>, problem: Problem) -> Self {
        Self::in_file(Origin::Scenario, path, problem)
    }

    /// A problem at `path` of the file `origin`.
    pub fn in_file(origin: Origin, path: impl Into<String>, problem: Problem) -> Self {
        Self::Spec(alloc::boxed::Box::new(Spec {
            origin,
            path: path.into(),
            problem,
        }))
    }

    /// Which file, field and problem, for an error of building a scenario.
    pub fn spec(&self) -> Option<&Spec> {
        match self {
            Self::Spec(s) => Some(s),
            _ => None,
        }
    }

    /// A problem with the vehicle file, from the vehicle's error (the path is the field it
    /// names, in the file's `table[index].key` form).
    pub fn vehicle(e: crate::error::Error) -> Self {
        use crate::error::Error as E;
        let path = match &e {
            E::NotFinite { field }
            | E::NotDissipative { field, .. }
            | E::InvalidParameter { field, .. }
            | E::InvalidSetting { field, .. }
            | E::MissingParameter { field } => String::from(*field),
            E::InvalidActuatorParameter {
                group,
                index,
                field,
                ..
            } => alloc::format!("{group}[{index}].{field}"),
            E::ConflictingParameters { first, .. } => String::from(*first),
            E::NotSymmetric { matrix, .. } | E::NotPositiveDefinite { matrix } => {
                String::from(match *matrix {
                    "M_A" => "added_mass",
                    _ => "mass_kg",
                })
            }
            E::TooManyActuators { .. } => String::from("fins"),
            E::UnknownParameter { path } => path.clone(),
            _ => String::new(),
        };
        Self::Spec(alloc::boxed::Box::new(Spec {
            origin: Origin::Vehicle,
            path,
            problem: Problem::Model(e),
        }))
    }
}
