//! Certification reports: `tether certify TEAM.toml --out DIR`.
//!
//! # The pipeline (`derive`), in order
//!
//! 1. `inputs`: the team file and any scenario files verbatim, each with its
//!    SHA-256, the seed and case count, one hash over all, Tether's version and
//!    commit, the date.
//! 2. The design (`tether_design::design_team`, both certificates): per class α,
//!    β, λ, v̄, ε̄, ψ and the (9) margin, Prop. 3's ε and the peak certificate's
//!    ε_pp beside the reversal limit, the optimality gap; the team's radii and
//!    which certificate set them.
//! 3. The proof obligations (`tether_verify::certificate::certify`), one row each,
//!    and what the guarantee assumes rather than checks.
//! 4. The evidence (`evidence`): a Monte Carlo campaign of the team as a scenario
//!    (`team_scenario`) and any given scenarios, with their worst margins and the
//!    worst case's series.
//! 5. The verdict, and for a team that is not certified the fixes (`fixes`): the
//!    least R, the largest ρ and the least μ with their gains, under each
//!    certificate.
//!
//! Then the formats: `certificate.json` ([`CertificateReport`], whose JSON Schema
//! [`schema_json`] generates), `report.md` ([`markdown`]) and `report.html`
//! ([`html`], self-contained, inline SVG). [`check`] re-derives a recorded
//! certificate from its own inputs and names every claim that changed.

mod cells;
mod check;
mod claims;
mod derive;
mod evidence;
mod fixes;
pub(crate) mod html;
mod inputs;
pub(crate) mod markdown;
mod model;
pub(crate) mod page;
pub(crate) mod plot;
mod proofs;
mod team_scenario;

pub use check::{Checked, Difference, check, compare};
pub use derive::{
    Certification, CertifyInput, ClassBounds, Plots, RadiusLines, RecordableRun, certify_team,
    team_template,
};
pub use evidence::{Progress, Silent, Trace};
pub use html::html;
pub use inputs::{inputs_hash, sha256_hex};
pub use markdown::markdown;
pub use model::{
    Assumption, AssumptionStatus, CampaignEvidence, CertificateReport, ClassDesign, Decision,
    DesignSection, Evidence, FORMAT, Fix, FixKind, InputFile, Inputs, ObligationRow, Provenance,
    ScenarioEvidence, TeamDesign, TeamVerdict, TraceFile, WorstMargin, schema_json,
};
pub use team_scenario::{TeamScenario, team_scenario};
