//! The Python exception tree: every Rust error becomes a subclass of `auv.AuvError` carrying the
//! Rust error's message unchanged.
//!
//! ```text
//! AuvError
//! +-- VehicleError        vehicle and model checks, parameters, actuators
//! +-- ScenarioError       scenario structure, schedules, dispersions, metrics
//! +-- IntegrationError    step size underflow, non-finite state, step budget
//! +-- LinearizationError  trim and Newton failures
//! +-- IdentificationError fits that fail or are not identifiable
//! +-- DataError           measured data: columns, time, missing samples
//! ```

use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;

create_exception!(
    auv,
    AuvError,
    PyException,
    "Base class of every error raised by auv."
);
create_exception!(
    auv,
    VehicleError,
    AuvError,
    "A vehicle or model is invalid."
);
create_exception!(auv, ScenarioError, AuvError, "A scenario is invalid.");
create_exception!(
    auv,
    IntegrationError,
    AuvError,
    "A simulation failed (diverged, step too small)."
);
create_exception!(
    auv,
    LinearizationError,
    AuvError,
    "Trim or linearisation failed."
);
create_exception!(
    auv,
    IdentificationError,
    AuvError,
    "An identification or diagnosis failed."
);
create_exception!(
    auv,
    DataError,
    AuvError,
    "Measured data is malformed or insufficient."
);

/// Registers the exception classes on the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("AuvError", py.get_type::<AuvError>())?;
    m.add("VehicleError", py.get_type::<VehicleError>())?;
    m.add("ScenarioError", py.get_type::<ScenarioError>())?;
    m.add("IntegrationError", py.get_type::<IntegrationError>())?;
    m.add("LinearizationError", py.get_type::<LinearizationError>())?;
    m.add("IdentificationError", py.get_type::<IdentificationError>())?;
    m.add("DataError", py.get_type::<DataError>())?;
    Ok(())
}

/// The Python exception for an error of the dynamics core, same message.
pub fn core_err(e: auv_core::Error) -> PyErr {
    use auv_core::Error as E;
    let msg = e.to_string();
    match e {
        E::StepSizeTooSmall { .. } | E::NonFiniteState { .. } | E::TooManySteps { .. } => {
            IntegrationError::new_err(msg)
        }
        E::Spec(s) if s.origin == auv_core::scenario::Origin::Vehicle => VehicleError::new_err(msg),
        E::SampleTimesNotIncreasing { .. } | E::Spec(_) | E::Stopped { .. } => {
            ScenarioError::new_err(msg)
        }
        E::NotFinite { .. }
        | E::NotSymmetric { .. }
        | E::NotPositiveDefinite { .. }
        | E::NotDissipative { .. }
        | E::InvalidParameter { .. }
        | E::TooManyActuators { .. }
        | E::ParamCount { .. }
        | E::TooManyParams { .. }
        | E::MissingActuator { .. } => VehicleError::new_err(msg),
        E::TrimNotConverged { .. }
        | E::InvalidTrimProblem { .. }
        | E::SingularJacobian { .. }
        | E::NewtonNotConverged { .. } => LinearizationError::new_err(msg),
        _ => AuvError::new_err(msg),
    }
}

/// The Python exception for an error of identification, same message.
pub fn ident_err(e: auv_ident::Error) -> PyErr {
    use auv_ident::Error as E;
    match e {
        E::Core(c) => core_err(c),
        E::NoHeader
        | E::DuplicateColumn { .. }
        | E::RaggedRow { .. }
        | E::NotANumber { .. }
        | E::MissingTime { .. }
        | E::TimeNotIncreasing { .. }
        | E::ChannelLength { .. }
        | E::MissingColumn { .. }
        | E::NoValidSamples { .. }
        | E::TooFewSamples { .. }
        | E::SplitTooSmall { .. }
        | E::UnknownUnit { .. } => DataError::new_err(e.to_string()),
        other => IdentificationError::new_err(other.to_string()),
    }
}

/// The Python exception for an error reading a vehicle log: `OSError` for I/O, else
/// `DataError`; a map error names its line and column in `map_src`.
pub fn log_err(e: auv_log::Error, map_src: &str) -> PyErr {
    let mut msg = e.to_string();
    if let Some((_, Some(span))) = e.map_location()
        && !map_src.is_empty()
    {
        let (line, col) = auv_log::map::line_col(map_src, span.start);
        msg.push_str(&format!(" (map line {line}, column {col})"));
    }
    if let auv_log::Error::MapToml(t) = &e
        && let Some(span) = t.span()
    {
        let (line, col) = auv_log::map::line_col(map_src, span.start);
        msg = format!("map line {line}, column {col}: {}", t.message().trim_end());
    }
    match e {
        auv_log::Error::Io { .. } => pyo3::exceptions::PyOSError::new_err(msg),
        _ => DataError::new_err(msg),
    }
}
