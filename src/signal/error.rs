//! Errors of the drive-signal module: each names the file, then the line, column or key, then
//! the reason.

use crate::csv::CsvError;

/// Why a signal spec, source or preprocessing chain could not be turned into a trajectory.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum SignalError {
    /// A file could not be read or written.
    #[error("{file}: cannot {action}: {reason}")]
    Io {
        /// File name as given (resolved against the spec's folder).
        file: String,
        /// `read` or `write`.
        action: &'static str,
        /// The operating system's reason.
        reason: String,
    },
    /// The spec TOML is malformed, has an unknown key, an unknown source/step kind or a value
    /// of the wrong type.
    #[error("{file}:{line}:{column}: {message}")]
    Parse {
        /// Spec file name.
        file: String,
        /// 1-based line (0 if unknown).
        line: usize,
        /// 1-based column (0 if unknown).
        column: usize,
        /// The parser's reason (names the key).
        message: String,
    },
    /// The spec parsed but a value breaks a rule.
    #[error("{file}:{line}: {key}: {message}")]
    Invalid {
        /// Spec file name.
        file: String,
        /// 1-based line of the table holding the key (0 if unknown).
        line: usize,
        /// Key path, e.g. `steps[2].cutoff_hz`.
        key: String,
        /// The reason.
        message: String,
    },
    /// The CSV layer refused the file (names file, line and column).
    #[error(transparent)]
    Csv(#[from] CsvError),
    /// A CSV source file parsed as CSV but its content is not a usable signal.
    #[error("{file}: line {line}{}: {message}", column_text(.column))]
    CsvData {
        /// CSV file name.
        file: String,
        /// 1-based line.
        line: usize,
        /// 1-based column and its name, if the problem sits in one column.
        column: Option<(usize, String)>,
        /// The reason.
        message: String,
    },
    /// An sbgECom capture could not be turned into a signal.
    #[error("{file}: {message}")]
    Sbg {
        /// Capture file name.
        file: String,
        /// The reason (names the log, channel and time where it applies).
        message: String,
    },
    /// A preprocessing step cannot be applied to the signal it receives.
    #[error("{file}:{line}: steps[{index}] ({kind}): {message}")]
    Step {
        /// Spec file name.
        file: String,
        /// 1-based line of the `[[steps]]` table.
        line: usize,
        /// 0-based position of the step in the chain.
        index: usize,
        /// The step's kind.
        kind: &'static str,
        /// The reason.
        message: String,
    },
    /// The chain produced something that is not a playable trajectory (too short, not finite).
    #[error("{file}: {message}")]
    Result {
        /// Spec file name.
        file: String,
        /// The reason.
        message: String,
    },
}

fn column_text(column: &Option<(usize, String)>) -> String {
    match column {
        Some((i, name)) => format!(", column {i} (`{name}`)"),
        None => String::new(),
    }
}

/// A processing problem without file context; the caller adds the spec file and step.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct ProcessError(pub String);

impl ProcessError {
    /// Builds an error from any message.
    pub fn new(message: impl Into<String>) -> Self {
        Self(message.into())
    }
}
