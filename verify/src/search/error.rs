//! Why a search could not run ([`SearchError`]), and the name of its summary file.

use std::path::PathBuf;

use tether_sim::campaign::CampaignError;

/// The summary file of a search's results directory.
pub const SUMMARY: &str = "summary.json";

/// Why a search could not run.
#[derive(Debug, thiserror::Error)]
pub enum SearchError {
    /// The template is not a scenario Tether can run.
    #[error(transparent)]
    Scenario(#[from] tether_sim::ScenarioError),
    /// A setting is out of range.
    #[error("invalid `{field}`: {reason}")]
    Invalid {
        /// The field or flag.
        field: String,
        /// Why, and what to give instead.
        reason: String,
    },
    /// A case could not be built or run: a bug in Tether.
    #[error(
        "case {index} failed (a bug in Tether, please report it with the template and \
         seed): {reason}"
    )]
    Case {
        /// The case.
        index: u64,
        /// The build error.
        reason: String,
    },
    /// A saved search summary that cannot be read back.
    #[error("cannot replay the search summary `{}`: {reason}", path.display())]
    Summary {
        /// The file.
        path: PathBuf,
        /// Why.
        reason: String,
    },
    /// The results directory cannot be used (the campaign runner's checks: a
    /// damaged or foreign results file, a directory in use, shards that do not
    /// make the whole search).
    #[error(transparent)]
    Store(Box<CampaignError>),
    /// An output file could not be written.
    #[error("cannot write `{}`: {reason}", path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// Why.
        reason: String,
    },
}

impl SearchError {
    /// An out-of-range setting.
    pub fn invalid(field: impl Into<String>, reason: impl Into<String>) -> Self {
        Self::Invalid {
            field: field.into(),
            reason: reason.into(),
        }
    }
}
