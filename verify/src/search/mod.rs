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
mod case_row;
mod driver;
mod error;
mod layout;
mod property;
mod replay;
mod rows;
mod shrink;
mod spec;
mod template;

pub use case::{
    Case, DisturbanceDraw, Limits, MIN_DURATION, TrajectoryDraw, VehicleDraw, case_strategy,
};
pub use case_row::{CaseRow, case_columns};
pub use driver::{Search, merge_search, run_search};
pub use error::{SUMMARY, SearchError};
pub use layout::Layout;
pub use property::{CaseOutcome, Observed, Property, evaluate};
pub use replay::SavedSearch;
pub use rows::fingerprint;
pub use shrink::{Shrunk, case_seed, draw, shrink};
pub use spec::{
    Counterexample, PropertySummary, SearchOptions, SearchProgress, SearchSummary, Silent,
    case_scenario,
};
pub use template::{ClassBounds, Mutant, Template};
