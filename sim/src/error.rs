//! The sim crate's error type: bad scenarios, named by field.

use std::path::PathBuf;

use thiserror::Error;

/// A scenario that cannot be run as written (exit code 2 in the CLI).
#[derive(Debug, Error)]
pub enum SimError {
    /// A field has a bad value.
    #[error("invalid `{field}`: {reason}")]
    Invalid {
        /// Where, e.g. `vehicle[3].start`.
        field: String,
        /// What is wrong and how to fix it.
        reason: String,
    },
    /// The file could not be read.
    #[error("cannot read `{path}`: {error}")]
    Read {
        /// The file.
        path: PathBuf,
        /// The I/O error: in the message, not `source()`, so that a printed chain
        /// shows it once.
        error: std::io::Error,
    },
    /// The file is not a valid scenario.
    #[error("`{path}` is not a valid scenario: {message}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// The parser's message, with line and column.
        message: String,
    },
    /// A design parameter is invalid.
    #[error(transparent)]
    Design(#[from] tether_design::ParamError),
}

impl SimError {
    pub(crate) fn invalid(field: impl Into<String>, reason: impl Into<String>) -> Self {
        Self::Invalid {
            field: field.into(),
            reason: reason.into(),
        }
    }
}
