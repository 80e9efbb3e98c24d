//! The error type of auv-core. Variants carry values; the CLI adds file, line and field context.

/// Errors of the dynamics core.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    // --- integration ---
    /// The adaptive step fell below the smallest allowed step.
    #[error("step size {h_secs:e} s too small at t = {t_secs} s (stiff or diverging)")]
    StepSizeTooSmall {
        /// Time of failure, s.
        t_secs: f64,
        /// Proposed step, s.
        h_secs: f64,
    },
    /// The state became NaN or infinite.
    #[error("state is not finite at t = {t_secs} s (the simulation diverged)")]
    NonFiniteState {
        /// Time of failure, s.
        t_secs: f64,
    },
    /// Step budget exhausted.
    #[error("more than {max_steps} steps before t = {t_secs} s")]
    TooManySteps {
        /// Time reached, s.
        t_secs: f64,
        /// The budget.
        max_steps: u64,
    },
    /// Output sample times must be non-decreasing and not before the initial time.
    #[error("sample times are not non-decreasing at index {index}")]
    SampleTimesNotIncreasing {
        /// First offending index.
        index: usize,
    },
    // --- vehicle checks ---
    /// A parameter is NaN or infinite.
    #[error("{field} is not a finite number")]
    NotFinite {
        /// Field name as in the vehicle file.
        field: &'static str,
    },
    /// A matrix that must be symmetric is not.
    #[error("{matrix} is not symmetric: entry ({row}, {col}) differs from ({col}, {row})")]
    NotSymmetric {
        /// Matrix name.
        matrix: &'static str,
        /// Row.
        row: usize,
        /// Column.
        col: usize,
    },
    /// A matrix that must be positive definite is not.
    #[error("{matrix} is not positive definite")]
    NotPositiveDefinite {
        /// Matrix name.
        matrix: &'static str,
    },
    /// Damping would add energy.
    #[error("{field} would add energy (damping must dissipate: {expected})")]
    NotDissipative {
        /// Field name as in the vehicle file.
        field: &'static str,
        /// What was expected.
        expected: &'static str,
    },
    /// A setting that does not fit the rest of the vehicle file (a wrench-commanded vehicle
    /// with thrusters, an axis listed twice, ...).
    #[error("{field}: {problem}")]
    InvalidSetting {
        /// Field name as in the vehicle file.
        field: &'static str,
        /// What is wrong, and how to mend it.
        problem: &'static str,
    },
    /// A parameter is outside its physical range.
    #[error("{field} = {value} is invalid: expected {expected}")]
    InvalidParameter {
        /// Field name as in the vehicle file.
        field: &'static str,
        /// The value given.
        value: f64,
        /// What was expected.
        expected: &'static str,
    },
    /// Too many actuators for the fixed-size state.
    #[error("{count} actuators given; at most {max} are supported")]
    TooManyActuators {
        /// Number given.
        count: usize,
        /// Capacity.
        max: usize,
    },
    // --- linearisation and trim ---
    /// The trim solver did not converge.
    #[error("trim at {speed_mps} m/s did not converge (residual {residual:e})")]
    TrimNotConverged {
        /// Requested speed, m/s.
        speed_mps: f64,
        /// Final residual norm.
        residual: f64,
    },
    // --- subsystem models, linearisation, trim and PID (models helper) ---
    /// A parameter vector of the wrong length was given to a model.
    #[error("{model} has {expected} parameters, {got} given")]
    ParamCount {
        /// Model name (`steering`, `diving`, ...).
        model: &'static str,
        /// Number of parameters of the model.
        expected: usize,
        /// Length given.
        got: usize,
    },
    /// More parameters than the fixed-size (no allocation) sensitivity buffer holds.
    #[error("{count} parameters; at most {max} are supported")]
    TooManyParams {
        /// Number of parameters.
        count: usize,
        /// Capacity.
        max: usize,
    },
    /// The trim problem is malformed: more unknowns than residual rows, too many unknowns for
    /// the fixed-size solver, or an index out of range.
    #[error("trim problem with {unknowns} unknowns and {residuals} residual rows is invalid")]
    InvalidTrimProblem {
        /// Free states plus free inputs.
        unknowns: usize,
        /// Residual rows.
        residuals: usize,
    },
    /// The Newton iteration met a singular Jacobian (the free variables do not act on the
    /// residual rows).
    #[error("singular trim Jacobian at iteration {iteration}")]
    SingularJacobian {
        /// Newton iteration.
        iteration: usize,
    },
    /// The generic Newton solver did not converge.
    #[error("Newton iteration did not converge in {iterations} iterations (residual {residual:e})")]
    NewtonNotConverged {
        /// Iterations done.
        iterations: usize,
        /// Final residual (largest absolute row).
        residual: f64,
    },
    /// The trim needs a command beyond an actuator's limit.
    #[error("trim needs actuator {actuator} at {command}, beyond its limit {limit}")]
    TrimSaturated {
        /// Actuator (input) index.
        actuator: usize,
        /// The command the trim reached (rev/s or rad).
        command: f64,
        /// The limit (rev/s or rad).
        limit: f64,
    },
    /// The 6-DOF vehicle lacks an actuator the trim needs.
    #[error("trim needs an actuator of kind {kind}; the vehicle has none")]
    MissingActuator {
        /// The kind needed (`propeller`, `stern plane`).
        kind: &'static str,
    },
    // --- 6-DOF vehicle model and vehicle files (vehicle helper) ---
    /// A required vehicle parameter is missing.
    #[error("{field} is missing")]
    MissingParameter {
        /// Field name as in the vehicle file.
        field: &'static str,
    },
    /// Two vehicle parameters exclude each other.
    #[error("{first} and {second} cannot both be given")]
    ConflictingParameters {
        /// First field.
        first: &'static str,
        /// Second field.
        second: &'static str,
    },
    /// A parameter of one actuator (`thrusters[index]` or `fins[index]`) is invalid.
    #[error("{group}[{index}].{field} = {value} is invalid: expected {expected}")]
    InvalidActuatorParameter {
        /// `thrusters` or `fins`.
        group: &'static str,
        /// Position in its group (0-based).
        index: usize,
        /// Field name as in the vehicle file.
        field: &'static str,
        /// The value given.
        value: f64,
        /// What was expected.
        expected: &'static str,
    },
    /// A dotted parameter path names no numeric vehicle parameter.
    #[cfg(feature = "alloc")]
    #[error("no vehicle parameter at path `{path}`")]
    UnknownParameter {
        /// The path given.
        path: alloc::string::String,
    },
    /// An input name is not one of the vehicle's actuators.
    #[cfg(feature = "alloc")]
    #[error("the vehicle has no input `{name}`")]
    UnknownInput {
        /// The name given.
        name: alloc::string::String,
    },
    // --- scenarios and sweeps (CLI helper) ---
    /// A scenario, its vehicle file or its logged-input CSV cannot be built: the file, the
    /// dotted path of the field and what is wrong (see [`crate::scenario::error`]).
    #[cfg(feature = "alloc")]
    #[error("{0}")]
    Spec(alloc::boxed::Box<crate::scenario::error::Spec>),
    /// A run's output callback asked to stop.
    #[error("stopped at t = {t_secs} s")]
    Stopped {
        /// Time of the last sample written, s.
        t_secs: f64,
    },
    /// A state grew beyond any physical value (finite, but the simulation has diverged).
    #[error(
        "state {state} = {value:e} at t = {t_secs} s exceeds {bound:e} (the simulation diverged)"
    )]
    StateDiverged {
        /// Time of the sample, s.
        t_secs: f64,
        /// Name of the state.
        state: &'static str,
        /// Its value.
        value: f64,
        /// The bound it exceeded.
        bound: f64,
    },
}
