//! Config errors: each names the file, then the line or key path, then the reason.

use std::fmt;

/// One validation problem: a key path and what is wrong with its value.
#[derive(Debug, Clone, PartialEq)]
pub struct Problem {
    /// Dotted key path, e.g. `actuators.max_length_m` or `legs[3].node_id`.
    pub key: String,
    /// The reason, written to follow the key, e.g. `= 1.4 must be greater than …`.
    pub message: String,
}

impl fmt::Display for Problem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} {}", self.key, self.message)
    }
}

/// Why a rig config could not be loaded.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ConfigError {
    /// The file could not be read.
    #[error("{file}: cannot read: {reason}")]
    Io {
        /// File name as given.
        file: String,
        /// The operating system's reason.
        reason: String,
    },
    /// The TOML is malformed, has an unknown key or a value of the wrong type.
    #[error("{file}:{line}:{column}: {message}")]
    Parse {
        /// File name as given.
        file: String,
        /// 1-based line of the offending text (0 if unknown).
        line: usize,
        /// 1-based column (0 if unknown).
        column: usize,
        /// The parser's reason.
        message: String,
    },
    /// The file parsed, but values break the rules.
    #[error("{}", format_problems(file, problems))]
    Invalid {
        /// File name as given.
        file: String,
        /// Every problem found, in file order.
        problems: Vec<Problem>,
    },
}

fn format_problems(file: &str, problems: &[Problem]) -> String {
    problems
        .iter()
        .map(|p| format!("{file}: {p}"))
        .collect::<Vec<_>>()
        .join("\n")
}

/// 1-based line and column of byte offset `pos` in `text`.
pub(crate) fn line_col(text: &str, pos: usize) -> (usize, usize) {
    let before = &text[..pos.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, column)
}
