//! The error type of auv-ident. Variants carry values; the CLI adds file context.

/// Errors of identification.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// An error of the dynamics core (integration, model checks).
    #[error(transparent)]
    Core(#[from] auv_core::Error),

    // --- data ---
    /// The CSV text has no header line.
    #[error("the data has no header line")]
    NoHeader,
    /// A column name appears twice in the header.
    #[error("column `{name}` appears twice in the header")]
    DuplicateColumn {
        /// Column name (after renaming).
        name: String,
    },
    /// A row has a different number of fields than the header.
    #[error("line {line}: {got} fields, the header has {expected}")]
    RaggedRow {
        /// 1-based line number in the text (the header is line 1).
        line: usize,
        /// Fields in the header.
        expected: usize,
        /// Fields in this row.
        got: usize,
    },
    /// A cell is neither a number, empty, nor `nan`.
    #[error("line {line}, column `{column}`: `{value}` is not a number")]
    NotANumber {
        /// 1-based line number.
        line: usize,
        /// Column name.
        column: String,
        /// The cell text.
        value: String,
    },
    /// Time is missing in a row.
    #[error("line {line}: time `t` is missing")]
    MissingTime {
        /// 1-based line number.
        line: usize,
    },
    /// Time does not increase strictly.
    #[error("line {line}: time {t_secs} s does not increase (previous sample {t_prev_secs} s)")]
    TimeNotIncreasing {
        /// 1-based line number (for data built in code: the 0-based sample index).
        line: usize,
        /// Previous time, s.
        t_prev_secs: f64,
        /// This time, s.
        t_secs: f64,
    },
    /// A channel has a different length than the time vector.
    #[error("channel `{name}` has {got} samples, time has {expected}")]
    ChannelLength {
        /// Channel name.
        name: String,
        /// Number of time samples.
        expected: usize,
        /// Number of channel samples.
        got: usize,
    },
    /// A column the model needs is not in the data.
    #[error("model `{model}` needs column `{column}`, which the data does not have")]
    MissingColumn {
        /// Model name.
        model: String,
        /// The missing column.
        column: String,
    },
    /// A column is present but has no valid sample.
    #[error("column `{column}` has no valid (non-missing) sample")]
    NoValidSamples {
        /// Column name.
        column: String,
    },
    /// Fewer measurements than parameters (plus one).
    #[error("{samples} measurements are too few to identify {params} parameters")]
    TooFewSamples {
        /// Number of usable measurements.
        samples: usize,
        /// Number of free parameters.
        params: usize,
    },
    /// An input never changes, so the parameters it excites cannot be identified.
    #[error("{input} is constant; {} {} not identifiable", .params.join(", "), if .params.len() == 1 { "is" } else { "are" })]
    ConstantInput {
        /// Input name.
        input: String,
        /// The parameters the input alone excites.
        params: Vec<String>,
    },
    /// The regressors or sensitivities are (numerically) linearly dependent.
    #[error("parameters {} are not identifiable from this data (rank-deficient, condition {condition:e})", .params.join(", "))]
    NotIdentifiable {
        /// The parameters in the dependent set.
        params: Vec<String>,
        /// Ratio of largest to smallest pivot.
        condition: f64,
    },
    /// A train/validate split or a window leaves too few samples.
    #[error(
        "splitting {samples} samples at fraction {fraction} leaves a part with fewer than {min} samples"
    )]
    SplitTooSmall {
        /// Samples in the experiment.
        samples: usize,
        /// Training fraction requested.
        fraction: f64,
        /// Minimum per part.
        min: usize,
    },

    // --- models and options ---
    /// No model of that name.
    #[error("unknown model `{name}` (expected steering, diving, speed, dof:<axis>, drag)")]
    UnknownModel {
        /// The name given.
        name: String,
    },
    /// No parameter of that name in the model.
    #[error("model `{model}` has no parameter `{name}`")]
    UnknownParameter {
        /// Model name.
        model: String,
        /// The name given.
        name: String,
    },
    /// A unit conversion that is not known.
    #[error("unknown unit `{unit}` for column `{column}` (expected deg or rpm)")]
    UnknownUnit {
        /// Column name.
        column: String,
        /// Unit given.
        unit: String,
    },
    /// An option value outside its range.
    #[error("{option} = {value} is invalid: expected {expected}")]
    InvalidOption {
        /// Option name.
        option: &'static str,
        /// Value given.
        value: f64,
        /// What was expected.
        expected: &'static str,
    },
    /// Sizes do not agree.
    #[error("{what}: expected length {expected}, got {got}")]
    DimensionMismatch {
        /// What was being checked.
        what: &'static str,
        /// Expected length.
        expected: usize,
        /// Length given.
        got: usize,
    },

    // --- methods ---
    /// The fit was stopped by its caller ([`crate::oe::Cancel`]): another fit made it
    /// unnecessary.
    #[error("the fit was cancelled")]
    Cancelled,
    /// The discrete-time system matrix has no real logarithm (an eigenvalue on the closed
    /// negative real axis), so no continuous-time model samples to it.
    #[error(
        "no real matrix logarithm: eigenvalue {re} + {im}i of the discrete system lies on the negative real axis (or is zero)"
    )]
    NoRealLogarithm {
        /// Real part of the offending eigenvalue.
        re: f64,
        /// Imaginary part.
        im: f64,
    },
    /// The output matrix cannot be inverted for the change of basis to `C = I`.
    #[error(
        "the output matrix is singular (smallest singular value {sigma_min:e}); no basis with C = I"
    )]
    SingularOutputMatrix {
        /// Smallest singular value.
        sigma_min: f64,
    },
    /// The constrained solver did not find a solution.
    #[error("constrained least squares: solver status {status}")]
    QpFailed {
        /// Clarabel's status.
        status: String,
    },
    /// The constraints cannot all hold.
    #[error("constrained least squares: the constraints are infeasible")]
    Infeasible,
    /// Equation error needs a model whose right-hand side is affine in its parameters.
    #[error(
        "model `{model}` is not linear in its parameters; equation error does not apply (use output error)"
    )]
    NotLinearInParameters {
        /// Model name.
        model: String,
    },
    /// A matrix decomposition (SVD, real Schur) of a matrix with a non-finite entry, or one
    /// that did not converge within its iteration budget.
    #[error("the {what} of a {rows}x{cols} matrix failed: {why}")]
    Decomposition {
        /// `"singular value decomposition"` or `"eigenvalues"`.
        what: &'static str,
        /// Rows of the matrix.
        rows: usize,
        /// Columns of the matrix.
        cols: usize,
        /// `"a non-finite entry"` or the iteration budget.
        why: String,
    },
    /// The cost became NaN or infinite.
    #[error("the cost is not finite at iteration {iteration}")]
    NonFiniteCost {
        /// Iteration number.
        iteration: usize,
    },
}

/// Result alias of the crate.
pub type Result<T, E = Error> = core::result::Result<T, E>;
