//! Property-test campaigns: search for the run that comes closest to breaking each
//! guarantee of a certified team, and shrink what breaks one to the smallest
//! scenario that shows it.
//!
//! # The stages, in order
//!
//! 1. `template`: the team under test, a scenario file used as a template, with
//!    each class's certified bounds (Prop. 3's ε, the held loop's peak ε_h) and the
//!    least start spacing r_p + 2ε; [`Mutant`]s plant a bug for the search's own
//!    tests.
//! 2. `case` and `layout`: a proptest strategy of cases that meet the guarantee's
//!    hypotheses (1 to N vehicles; random pairs, swaps, circles, crossing flows and
//!    dense clusters at exactly the least spacing; initial speeds below v̄; fixed
//!    goals, circles, lemniscates, waypoints and the tracker's aligned worst-case
//!    motion within v^d; no disturbance, wind,
//!    random draws, gusts, the adversary along q − p or the tracker's aligned worst
//!    case (peak certificate) at a random peak time, strictly inside Δ; 2-D and
//!    3-D), and the scenario file each case becomes.
//! 3. `property`: the run of a case and every property it checks, as a ratio to
//!    its bound ([`Property`]).
//! 4. `shrink`: case k's proptest value tree from (seed, k), and shrinking by
//!    `ValueTree::simplify` / `complicate`.
//! 5. `rows` and `driver`: the search as a batch of the campaign runner (one
//!    Parquet row per case, [`CaseRow`]: parallel, resumable, shardable, merged
//!    like a campaign), the [`SearchSummary`], the shrinking and the files written.
//! 6. `replay`: a saved summary read back ([`SavedSearch`]), to draw and run any of
//!    its cases again.
//!
//! A search measures a float simulation: it finds counterexamples and how close
//! the runs came to each bound; it certifies nothing.

mod case;
mod driver;
mod layout;
mod property;
mod replay;
mod rows;
mod shrink;
mod template;

use std::path::PathBuf;

use tether_sim::campaign::CampaignError;

pub use case::{
    Case, DisturbanceDraw, Limits, MIN_DURATION, TrajectoryDraw, VehicleDraw, case_strategy,
};
pub use driver::{
    Counterexample, PropertySummary, Search, SearchOptions, SearchProgress, SearchSummary, Silent,
    case_scenario, merge_search, run_search,
};
pub use layout::Layout;
pub use property::{CaseOutcome, Observed, Property, evaluate};
pub use replay::SavedSearch;
pub use rows::{CaseRow, case_columns, fingerprint};
pub use shrink::{Shrunk, case_seed, draw, shrink};
pub use template::{ClassBounds, Mutant, Template};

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
