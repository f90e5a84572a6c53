//! Reports on Tether's results: each claim beside the value that Tether finds for
//! it, with a verdict, as data that the CLI prints (a table, Markdown, JSON, plots).
//!
//! # What it holds
//!
//! 1. `paper`: what the reference paper reports, as numbers: the radii of its cases
//!    ([`SEC_VI`], [`FIG_5`], [`TABLE_1`]), the values it states and the tolerance
//!    each is granted ([`Around`]), and the shipped scenarios that run its cases as
//!    published ([`Shipped`]).
//! 2. `distances`: the least vehicle and virtual-agent distances over a run
//!    ([`Distances`], an observer of the simulation), the series behind the paper's
//!    distance plots.
//! 3. `reproduce`: the paper reproduced ([`reproduce`]): Sec. VI (Fig. 4), Fig. 5
//!    and Table 1 #1 and #2 run as published, each reported figure a
//!    [`Comparison`] whose `agrees` is its verdict, with the series of every plot
//!    ([`Reproduction`]). One file per part of the paper: `sec_vi`, `fig5`,
//!    `table1`.
//!
//! 4. `certify`: certification reports (`tether certify`): a team's design, every
//!    proof obligation, the evidence of a campaign and given scenarios, the verdict
//!    and the fixes, as `certificate.json` ([`CertificateReport`]), `report.md` and
//!    `report.html`, and their re-derivation ([`check`]).
//!
//! Data flows one way: this crate reads `tether-design`, `tether-sim` and
//! `tether-verify`, and none knows of it. Text a comparison states (the paper's wording, Tether's
//! value with its unit), the reports' Markdown and HTML and every plot (SVG, with
//! plotters) are made here; the CLI writes them to files and prints its tables.

mod certify;
mod distances;
mod error;
mod paper;
mod reproduce;

pub use certify::{
    Assumption, AssumptionStatus, CampaignEvidence, CertificateReport, Certification, CertifyInput,
    Checked, ClassBounds, ClassDesign, Decision, DesignSection, Difference, Evidence, FORMAT, Fix,
    FixKind, InputFile, Inputs, ObligationRow, Plots, Progress, Provenance, RadiusLines,
    RecordableRun, ScenarioEvidence, Silent, TeamDesign, TeamScenario, TeamVerdict, Trace,
    TraceFile, WorstMargin, certify_team, check, compare, html, inputs_hash, markdown, schema_json,
    sha256_hex, team_scenario, team_template,
};
pub use distances::Distances;
pub use error::ReportError;
pub use paper::{
    Around, CONCENTRIC, FIG_5, FOUR_CORNERS, Fig5, PAPER_SWAP, PAPER_SWAP_BASELINE,
    PAPER_SWAP_MATCHED, SEC_VI, SecVi, Shipped, TABLE_1, Table1,
};
pub use reproduce::{
    Comparison, Fig4Series, Figure, Reproduction, Table1Series, reproduce, reproduction_figures,
    reproduction_report, rmin_svg,
};

/// The one scalar type of Tether.
pub use tether_sim::Real;
