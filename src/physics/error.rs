//! Errors of the suspension model and its offline tools.

use crate::csv::CsvError;

/// What went wrong building, initialising or running the suspension model.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum PhysicsError {
    /// A parameter is outside its physical range.
    #[error("suspension parameter `{name}` = {value} {reason}")]
    InvalidParameter {
        /// Parameter name, as in [`crate::physics::SuspensionParams`] and the config keys.
        name: &'static str,
        /// The value found.
        value: f64,
        /// Why it was refused.
        reason: &'static str,
    },
    /// A parameter-set name is not known.
    #[error("unknown suspension parameter set `{name}` (expected \"initial\" or \"optimum\")")]
    UnknownParameterSet {
        /// The name given.
        name: String,
    },
    /// An argument of a model run is outside its range.
    #[error("{name} = {value} {reason}")]
    InvalidArgument {
        /// Argument name with its unit, e.g. `dt_s`.
        name: &'static str,
        /// The value given.
        value: f64,
        /// Why it was refused.
        reason: &'static str,
    },
    /// The initial-state solver did not converge.
    #[error("{what}: Newton iteration did not converge (residual {residual_n:e} N)")]
    NoConvergence {
        /// Which initial state was being solved.
        what: &'static str,
        /// Final residual force, N.
        residual_n: f64,
    },
    /// An input series is unusable.
    #[error(transparent)]
    Series(#[from] SeriesError),
}

/// Problems with a mount-motion time series (from a file or a signal source).
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum SeriesError {
    /// The CSV layer failed (I/O, header, field count, number format).
    #[error(transparent)]
    Csv(#[from] CsvError),
    /// Too few samples for the derivative scheme.
    #[error("{source_name}: {found} samples, at least {needed} are needed")]
    TooShort {
        /// File or source name.
        source_name: String,
        /// Samples found.
        found: usize,
        /// Samples needed.
        needed: usize,
    },
    /// Time does not increase from one row to the next.
    #[error(
        "{source_name}: line {line}, column {column_index} (`time_s`): time {time_s} s does not increase (previous {previous_s} s)"
    )]
    NonIncreasingTime {
        /// File or source name.
        source_name: String,
        /// 1-based line (or sample index for in-memory sources).
        line: usize,
        /// 1-based column of `time_s`.
        column_index: usize,
        /// The time found.
        time_s: f64,
        /// The time of the row before.
        previous_s: f64,
    },
    /// A time step differs from the series' first step.
    #[error(
        "{source_name}: line {line}, column {column_index} (`time_s`): step {step_s} s differs from the first step {uniform_step_s} s (a uniform time step is required)"
    )]
    NonUniformTime {
        /// File or source name.
        source_name: String,
        /// 1-based line (or sample index for in-memory sources).
        line: usize,
        /// 1-based column of `time_s`.
        column_index: usize,
        /// The step found, s.
        step_s: f64,
        /// The first step of the series, s.
        uniform_step_s: f64,
    },
    /// Columns of an in-memory series differ in length.
    #[error("{source_name}: column `{column}` has {found} samples, expected {expected}")]
    LengthMismatch {
        /// Source name.
        source_name: String,
        /// The column that differs.
        column: &'static str,
        /// Its length.
        found: usize,
        /// The length of the first column.
        expected: usize,
    },
    /// A sample of an in-memory series is not finite.
    #[error("{source_name}: sample {index} of `{column}` is not finite ({value})")]
    NotFinite {
        /// Source name.
        source_name: String,
        /// The column.
        column: &'static str,
        /// 0-based sample index.
        index: usize,
        /// The value found.
        value: f64,
    },
}
