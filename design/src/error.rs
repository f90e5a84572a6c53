//! The crate's error type: bad input, named by field.

use std::path::PathBuf;

use thiserror::Error;

/// A parameter that fails validation, with the path of the field that holds it.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("invalid `{field}` = {value}: {reason}")]
pub struct ParamError {
    /// Where the value sits, e.g. `class[1].accel_bound` or `--planner-speed`.
    pub field: String,
    /// The offending value, as the user wrote it (or `missing`).
    pub value: String,
    /// What is wrong and how to fix it.
    pub reason: String,
}

impl ParamError {
    pub(crate) fn new(field: &str, value: impl ToString, reason: impl Into<String>) -> Self {
        Self {
            field: field.to_owned(),
            value: value.to_string(),
            reason: reason.into(),
        }
    }
}

/// Errors of the design crate: all of them are bad input (exit code 2 in the CLI).
///
/// Outcomes such as "no gains satisfy (9)" are not errors: see
/// [`NoDesign`](crate::NoDesign) and [`Verdict`](crate::Verdict).
#[derive(Debug, Error)]
pub enum DesignError {
    /// A value failed validation.
    #[error(transparent)]
    Param(#[from] ParamError),
    /// A configuration file could not be read.
    #[error("cannot read `{path}`: {error}")]
    Read {
        /// The file.
        path: PathBuf,
        /// The I/O error: in the message, not `source()`, so that a printed chain
        /// shows it once.
        error: std::io::Error,
    },
    /// A configuration file is not valid TOML for a team.
    #[error("`{path}` is not a valid team file: {message}")]
    Parse {
        /// The file (or `<string>`).
        path: PathBuf,
        /// The parser's message, with line and column.
        message: String,
    },
}
