//! The reports crate's error type: a case that cannot be run, or an input that is
//! not valid.

use thiserror::Error;

/// A report that cannot be made (exit code 2 in the CLI): a shipped scenario that
/// does not load or build. The crate's tests build every shipped scenario, so this
/// is an internal error.
#[derive(Debug, Error)]
pub enum ReportError {
    /// A shipped scenario does not load or build.
    #[error(transparent)]
    Scenario(#[from] tether_sim::ScenarioError),
    /// A shipped scenario's class is not a valid design class.
    #[error(transparent)]
    Class(#[from] tether_design::ParamError),
    /// A team file that does not parse or validate (its message names the file
    /// and the field).
    #[error(transparent)]
    Team(#[from] tether_design::DesignError),
    /// A scenario given as evidence that does not load or build.
    #[error("the scenario `{path}` given as evidence: {error}")]
    Evidence {
        /// The file as given.
        path: String,
        /// Why.
        error: Box<ReportError>,
    },
    /// A recorded certificate that cannot be read (`--check`).
    #[error("`{path}`: {why}")]
    Recorded {
        /// The file.
        path: String,
        /// Why.
        why: String,
    },
    /// A team with more vehicles than the campaign and the property search can
    /// build (checked before anything is allocated).
    #[error(
        "`{path}`: class[{index}].count = {count}: the campaign and the property search build \
         every vehicle of the team ({total} in all), and at most {limit} can be built; lower \
         `count`, or give --cases 0 --property-cases 0 to certify on the proofs alone (they do \
         not depend on the number of vehicles)"
    )]
    TeamTooLarge {
        /// The team file.
        path: String,
        /// The largest class's index.
        index: usize,
        /// Its count.
        count: u64,
        /// The team's vehicles.
        total: u64,
        /// The most a run builds.
        limit: usize,
    },
    /// A shipped scenario lacks the gains a comparison checks.
    #[error("`{scenario}` gives no gains α and β: the comparison checks the paper's")]
    NoGains {
        /// The scenario's file name.
        scenario: &'static str,
    },
}
