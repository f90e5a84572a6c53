//! The error of the scenario boundary: a scenario (or a campaign's file, which
//! varies one) that cannot be read, parsed, validated or started, named by field.
//! Results files have their own ([`crate::campaign::StoreError`]).

use std::path::PathBuf;

use thiserror::Error;

/// A scenario, or a campaign's file, that cannot be run as written (exit code 2 in
/// the CLI).
#[derive(Debug, Error)]
pub enum ScenarioError {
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
    /// The file is not a valid scenario (or campaign).
    #[error("`{path}` is not a valid {what}: {message}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// What it should be: `scenario` or `campaign`.
        what: &'static str,
        /// The parser's message, with line and column.
        message: String,
    },
    /// Two vehicles start within r (a collision at t = 0) or, under the two-layer
    /// controller, within r_p (where the barrier is undefined): the run cannot
    /// start. Bad input in a scenario; a refused run when a campaign's random
    /// draw puts them there.
    #[error("invalid `{field}`: {reason}")]
    Start {
        /// What placed them: `vehicle[k].start`, a generator's field or
        /// `perturb.start_jitter`.
        field: String,
        /// Whether the seed's draw put them there (the jitter, or random pairs), so
        /// another seed may start: a campaign then refuses the run rather than
        /// calling it invalid.
        random: bool,
        /// The pair, its distance and the fix.
        reason: String,
    },
    /// A design parameter is invalid.
    #[error(transparent)]
    Design(#[from] tether_design::ParamError),
}

impl ScenarioError {
    pub(crate) fn invalid(field: impl Into<String>, reason: impl Into<String>) -> Self {
        Self::Invalid {
            field: field.into(),
            reason: reason.into(),
        }
    }
}
