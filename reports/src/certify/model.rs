//! The certification report as data: what `certificate.json` holds, field by field.
//! The HTML and Markdown pages are made from it (and from the plotted series, which
//! the JSON leaves out); `--check` re-derives it and compares it with a recorded one;
//! the shipped JSON Schema (`schemas/certificate.schema.json`) is generated from
//! these types ([`schema_json`]).

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::Real;

/// The `format` of every certificate this version writes.
pub const FORMAT: &str = "tether-certificate/1";

/// A certification report: every claim with its numbers, and the inputs verbatim.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CertificateReport {
    /// Always [`FORMAT`], `tether-certificate/1`.
    pub format: String,
    /// The Tether that wrote it.
    pub tether: Provenance,
    /// When it was written, UTC, RFC 3339 (`2026-12-16T21:40:00Z`).
    pub date: String,
    /// The inputs exactly as given, with their hashes and the seeds.
    pub inputs: Inputs,
    /// The design: gains, levels, every certified ε, the team's radii.
    pub design: DesignSection,
    /// Every proof obligation, one row each.
    pub obligations: Vec<ObligationRow>,
    /// What the guarantee assumes rather than checks.
    pub assumptions: Vec<Assumption>,
    /// Simulation evidence: the campaign and the given scenarios.
    pub evidence: Evidence,
    /// The verdict and its reasons.
    pub verdict: TeamVerdict,
    /// For a team that is not certified: what would fix it, by inverse design
    /// (empty for a certified team).
    pub fixes: Vec<Fix>,
    /// The Rerun recordings written beside the report, in `traces/` (absent when
    /// none were written: `--no-traces`, or nothing to record). Outputs, not
    /// claims: `--check` does not compare them.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub traces: Vec<TraceFile>,
}

/// A Rerun recording of one run of the evidence.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TraceFile {
    /// Its file name in `traces/` (`campaign-case-17.rrd`).
    pub file: String,
    /// The run it records (`campaign case 17 (least distance)`, `scenario
    /// scenarios/paper-swap.toml`).
    pub run: String,
    /// Samples recorded (t = 0 included). Not its size in bytes: Rerun stamps
    /// ids from the clock, so the bytes (and their compressed size) change from
    /// run to run while the decoded data does not.
    pub samples: u64,
    /// The last sample's time, s.
    pub last_time: Real,
}

/// Which Tether wrote a report.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Provenance {
    /// The version (`0.1.0`).
    pub version: String,
    /// The git commit it was built from (`unknown` outside a git checkout).
    pub commit: String,
}

/// One input file, verbatim.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct InputFile {
    /// The path as given on the command line.
    pub path: String,
    /// SHA-256 of its bytes, lower-case hex.
    pub sha256: String,
    /// Its text, exactly.
    pub text: String,
}

/// The inputs of a report.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Inputs {
    /// The team file.
    pub team: InputFile,
    /// The scenario files given as evidence (`--scenario`), in order.
    pub scenarios: Vec<InputFile>,
    /// The campaign's seed (`--seed`).
    pub seed: u64,
    /// The campaign's case count (`--cases`).
    pub cases: u64,
    /// The property search's case count (`--property-cases`).
    pub property_cases: u64,
    /// The control rate f, Hz, at which the tracker (8) is computed and held for
    /// h = 1/f (`--control-rate`, default 1000): the certificates are for that
    /// held loop, and the campaigns run at it. `null`: continuous-time control
    /// (`--continuous-time`), with the campaigns at 1 kHz.
    pub control_rate: Option<Real>,
    /// SHA-256 over every input (each file's path and text, the seed, the case
    /// counts and the control rate, in this order): what `--check` compares first.
    pub hash: String,
}

/// One class's design.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ClassDesign {
    /// The class name.
    pub name: String,
    /// How many vehicles of it.
    pub count: u64,
    /// μ, m/s².
    pub accel_bound: Real,
    /// Δ, m/s².
    pub disturbance_bound: Real,
    /// v^d, m/s.
    pub desired_speed_bound: Real,
    /// ρ, m/s.
    pub planner_speed: Real,
    /// σ, m.
    pub sigma: Real,
    /// γ, m.
    pub gamma: Real,
    /// Where the gains come from: `optimal`, `given` or `given, best λ`.
    pub gains_from: String,
    /// α, 1/s (absent: no gains, see the obligations).
    pub alpha: Option<Real>,
    /// β, 1/s².
    pub beta: Option<Real>,
    /// λ of Prop. 3's proof window.
    pub lambda: Option<Real>,
    /// Δ_d, m/s²: the disturbance the gains and levels are designed for: Δ (or
    /// the team file's `design_disturbance_bound`) for continuous control, at
    /// least Δ plus the hold's excess δ_h for a held loop.
    pub design_disturbance: Real,
    /// v̄ = (μ+Δ)/(2α), m/s (Δ_d in place of Δ for a held loop).
    pub speed_bound: Option<Real>,
    /// ε̄ = (μ−Δ)/(2β), m.
    pub error_saturation: Option<Real>,
    /// ψ of (9), upper end, m/s².
    pub psi: Option<Real>,
    /// (μ−Δ)/2 − ψ, the (9) margin, lower end, m/s² (negative: (9) fails).
    pub margin_9: Option<Real>,
    /// Prop. 3's ε of (10), m, when certified.
    pub epsilon_prop3: Option<Real>,
    /// The peak certificate's ε_pp, m, when certified (from rest).
    pub epsilon_peak: Option<Real>,
    /// The held loop's peak certificate's ε_pp, m, where certified (a control
    /// rate only). The continuous one above bounds the held loop too where the
    /// hold is covered (Δ + δ_h ≤ Δ_d, the obligation `hold-covered`).
    pub epsilon_peak_held: Option<Real>,
    /// ω²/(μ−Δ), m: no tracker with ‖u‖ ≤ μ does better.
    pub reversal_limit: Real,
    /// The class's certified ε, m: the least of those that hold.
    pub epsilon: Option<Real>,
    /// Which certificate gave it, by its short name (`Prop. 3`, `peak`, `peak at
    /// Δ_d`, `sampled peak`, `invariant set`: `tether_design::EpsilonSource`).
    pub epsilon_from: Option<String>,
    /// How far Prop. 3's ε is above the least Prop. 3 allows, relative (proven).
    pub optimality_gap: Option<Real>,
}

/// The team's radii and counts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TeamDesign {
    /// The control rate the certificates are for, Hz (absent: continuous-time
    /// control).
    pub control_rate: Option<Real>,
    /// r, m.
    pub safety_radius: Real,
    /// R as given, m.
    pub sensing_radius: Option<Real>,
    /// `communicated` or `sensed`.
    pub variant: String,
    /// n.
    pub dimension: u32,
    /// Vehicles in all.
    pub vehicles: u64,
    /// The largest certified ε over the classes, m.
    pub epsilon: Option<Real>,
    /// Which certificate set the radii.
    pub radii_set_by: Option<String>,
    /// r_p, m.
    pub virtual_safety_radius: Option<Real>,
    /// The least R the guarantee allows (R must exceed it), m.
    pub least_sensing_radius: Option<Real>,
    /// R_p, m.
    pub virtual_sensing_radius: Option<Real>,
    /// R minus the least R, m.
    pub sensing_margin: Option<Real>,
    /// Remark 3: the most neighbours acting on a virtual agent.
    pub neighbour_bound: Option<Real>,
    /// The least initial spacing the guarantee asks, m.
    pub initial_spacing: Option<Real>,
}

/// The design section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct DesignSection {
    /// Per class, in the team file's order.
    pub classes: Vec<ClassDesign>,
    /// The team.
    pub team: TeamDesign,
}

/// A verdict on one claim.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum Decision {
    /// Proven with outward-rounded interval arithmetic.
    Certified,
    /// Proven false at a witness.
    Violated,
    /// Undecided (the budget ran out, or it rests on a claim that fails).
    Inconclusive,
}

impl Decision {
    /// `certified`, `violated` or `inconclusive`.
    pub fn word(self) -> &'static str {
        match self {
            Self::Certified => "certified",
            Self::Violated => "violated",
            Self::Inconclusive => "inconclusive",
        }
    }
}

/// One proof obligation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ObligationRow {
    /// `<class>/<name>` or `team/<name>`: what `--check` names.
    pub id: String,
    /// The class it belongs to, or `team`.
    pub scope: String,
    /// The obligation (`condition-9`, `sensing-radius`, ...).
    pub name: String,
    /// The paper's reference.
    pub reference: String,
    /// What is proven.
    pub statement: String,
    /// The verdict.
    pub decision: Decision,
    /// The least margin proven, in the obligation's unit (certified only).
    pub margin: Option<Real>,
    /// The bound it produces, when it produces one.
    pub value: Option<Real>,
    /// Cells of the branch-and-bound (certified only).
    pub cells: Option<u64>,
    /// Why it fails or is undecided, with the numbers.
    pub reason: Option<String>,
    /// The witness of a violation, named by coordinate.
    pub witness: Option<String>,
    /// Whether the verdict needs it: `false` for a certificate of ε that fails
    /// while another one holds.
    pub needed: bool,
}

/// How an assumption stands.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum AssumptionStatus {
    /// Assumed, not checked by Tether.
    Assumed,
    /// Enforced by what Tether runs (the sim's rules), not proven.
    Enforced,
}

/// What the guarantee assumes rather than checks.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Assumption {
    /// A stable name (`cooperative`, ...).
    pub id: String,
    /// What is assumed.
    pub statement: String,
    /// Assumed or enforced.
    pub status: AssumptionStatus,
    /// How, or what the user must ensure.
    pub how: String,
}

/// A worst margin over runs, and the run that gave it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct WorstMargin {
    /// What is measured: `min ‖q_i − q_j‖ − r` (m), `max ‖q − p‖/ε`, `max ‖q̇‖/v̄`,
    /// `max ‖u‖/μ`.
    pub quantity: String,
    /// The worst value over the runs.
    pub value: Real,
    /// Its limit (r in m, or 1 for a ratio).
    pub limit: Real,
    /// How far the worst value stays inside the limit (negative: broken).
    pub margin: Real,
    /// The case that gave it (the campaign's run index; 0 for a scenario).
    pub case: u64,
}

/// The property or Monte Carlo campaign's summary.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CampaignEvidence {
    /// `monte-carlo` (the sim crate's campaign runner) or `property` (the verify
    /// crate's property-test search).
    pub kind: String,
    /// What the cases vary, in words.
    pub description: String,
    /// Cases planned.
    pub cases: u64,
    /// Cases run.
    pub ran: u64,
    /// Cases that passed (safe, no violation, every vehicle arrived).
    pub passed: u64,
    /// Cases not run: their draw broke the start's hypotheses.
    pub refused: u64,
    /// Cases that could not be built, or hit an internal error.
    pub errors: u64,
    /// Cases with a violation of a bound or a collision: zero for a certified team.
    pub violations: u64,
    /// Cases with a collision (‖q_i − q_j‖ ≤ r).
    pub collisions: u64,
    /// Cases that ended in a deadlock or with a vehicle short of its goal (liveness,
    /// not part of the safety guarantee).
    pub unfinished: u64,
    /// The worst margins, each with its case.
    pub worst: Vec<WorstMargin>,
    /// The first few cases with a violation: `case k: reason`.
    pub first_violations: Vec<String>,
}

/// One given scenario, run once.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ScenarioEvidence {
    /// The file, as given.
    pub path: String,
    /// The scenario's name.
    pub name: String,
    /// Whether the guarantee's hypotheses hold for it (as `tether sim` says).
    pub guaranteed: bool,
    /// Whether it passed (safe, no violation, every vehicle arrived).
    pub passed: bool,
    /// Violations counted (collisions, bounds).
    pub violations: u64,
    /// The first few, described.
    pub first_violations: Vec<String>,
    /// Its worst margins (case 0).
    pub worst: Vec<WorstMargin>,
}

/// The evidence section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Evidence {
    /// The campaign (absent when it could not be set up: see `campaign_note`).
    pub campaign: Option<CampaignEvidence>,
    /// Why there is no campaign, or what it assumed.
    pub campaign_note: String,
    /// The property-test search of `tether verify search` over the same team
    /// scenario (absent when it could not run: see `property_note`).
    pub property: Option<CampaignEvidence>,
    /// Why there is no property search, or how many cases it ran.
    pub property_note: String,
    /// The given scenarios.
    pub scenarios: Vec<ScenarioEvidence>,
}

/// The team's verdict: certified or not, with the reasons.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TeamVerdict {
    /// Whether the team is certified: every needed obligation holds and the
    /// evidence has no violation.
    pub certified: bool,
    /// One line.
    pub summary: String,
    /// Why not, one reason a line (empty when certified).
    pub reasons: Vec<String>,
}

/// Which fix.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum FixKind {
    /// The least sensing radius R, m, at the optimal gains.
    LeastSensingRadius,
    /// The largest planner speed ρ, m/s, for the given R.
    LargestPlannerSpeed,
    /// The least acceleration bound μ, m/s², for the given R.
    LeastAccelBound,
}

/// One fix computed by inverse design.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Fix {
    /// Which.
    pub kind: FixKind,
    /// The certificate it is computed under: `Prop. 3` or `peak`.
    pub certificate: String,
    /// The class it changes (absent for R, a team quantity).
    pub class: Option<String>,
    /// The value (absent: none exists, see `note`).
    pub value: Option<Real>,
    /// Its unit.
    pub unit: String,
    /// The gains α (1/s) at that value.
    pub alpha: Option<Real>,
    /// β, 1/s².
    pub beta: Option<Real>,
    /// The certified ε there, m.
    pub epsilon: Option<Real>,
    /// What it assumes, or why there is none.
    pub note: String,
}

/// The JSON Schema of [`CertificateReport`], pretty-printed with a final newline:
/// the text of the shipped `schemas/certificate.schema.json`.
pub fn schema_json() -> String {
    let schema = schemars::schema_for!(CertificateReport);
    let mut text = serde_json::to_string_pretty(&schema).expect("a schema is always serialisable");
    text.push('\n');
    text
}
