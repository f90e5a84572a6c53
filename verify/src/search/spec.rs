//! What a search is asked ([`SearchOptions`], its progress) and what it answers
//! ([`SearchSummary`], from the rows of a shard by `summarise`), and the scenario
//! of any case ([`case_scenario`]): shared by the driver, the rows and the replay.

use std::path::PathBuf;

use serde::Serialize;
use tether_sim::ScenarioFile;
use tether_sim::campaign::Shard;

use super::case::{Case, Limits, case_strategy};
use super::case_row::CaseRow;
use super::property::{CaseOutcome, Property};
use super::shrink::{case_seed, draw};
use super::template::{Mutant, Template};

/// How to search.
#[derive(Debug, Clone)]
pub struct SearchOptions {
    /// Cases in the whole search (a shard runs its slice of them).
    pub cases: u64,
    /// The search seed: case k is drawn from splitmix64(seed ⊕ splitmix64(k)).
    pub seed: u64,
    /// Which slice of the cases.
    pub shard: Shard,
    /// What cases may be.
    pub limits: Limits,
    /// Stop at the first failing case (the lowest index that breaks anything):
    /// later cases are not reported, whatever the thread count.
    pub stop_at_first: bool,
    /// The most candidate runs to shrink each counterexample (0: no shrinking).
    pub shrink_budget: u64,
    /// Start at most this many cases in this call, then end as an interruption
    /// would (`None`: no limit); the same search with the same `out` resumes.
    pub stop_after: Option<u64>,
    /// A test hook: start at most this many cases, then wait until
    /// [`SearchProgress::stop_requested`] (`None`: never wait).
    pub hold_after: Option<u64>,
    /// The results directory: each case's row is streamed to it (Parquet, as a
    /// campaign's), a search resumes from the rows found there, and the summary
    /// and the counterexamples are written to it (`None`: in memory only).
    pub out: Option<PathBuf>,
}

impl Default for SearchOptions {
    fn default() -> Self {
        Self {
            cases: 100,
            seed: 0,
            shard: Shard::WHOLE,
            limits: Limits::default(),
            stop_at_first: false,
            shrink_budget: 300,
            stop_after: None,
            hold_after: None,
            out: None,
        }
    }
}

/// Receives progress (from any thread).
pub trait SearchProgress: Sync {
    /// Before the first case: how many the shard has.
    fn begin(&self, total: u64) {
        let _ = total;
    }
    /// After [`begin`](Self::begin), when the search resumes: how many of the
    /// shard's cases were found done on disk, and how many of those broke a
    /// property.
    fn resumed(&self, done: u64, broke: u64) {
        let _ = (done, broke);
    }
    /// After each case, with whether it broke a property.
    fn finished(&self, broke: bool) {
        let _ = broke;
    }
    /// Before shrinking the first failure of `property` (case `index`).
    fn shrinking(&self, property: Property, index: u64) {
        let _ = (property, index);
    }
    /// Whether to stop (Ctrl-C): asked before each case starts; once true, no
    /// case starts, the cases running finish, nothing is shrunk, and the summary
    /// says [`SearchSummary::interrupted`].
    fn stop_requested(&self) -> bool {
        false
    }
}

/// Progress nobody watches.
pub struct Silent;

impl SearchProgress for Silent {}

/// One property over the whole search.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PropertySummary {
    /// Which.
    pub property: Property,
    /// What it states.
    pub statement: &'static str,
    /// Cases that measured it.
    pub cases: u64,
    /// The worst ratio seen (1: the bound reached; for IV.2, periods that broke it).
    pub worst_ratio: Option<f64>,
    /// The case that reached it.
    pub worst_case: Option<u64>,
    /// That case's seed (splitmix64(search seed ⊕ splitmix64(case))).
    pub worst_seed: Option<u64>,
    /// Cases that broke it.
    pub broken: u64,
    /// The first case that broke it.
    pub first_broken: Option<u64>,
}

/// A failure, shrunk.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Counterexample {
    /// The property broken.
    pub property: Property,
    /// The case that first broke it.
    pub case: u64,
    /// Its seed (splitmix64(search seed ⊕ splitmix64(case))).
    pub seed: u64,
    /// The smallest failing case found.
    pub shrunk: Case,
    /// Candidate runs tried while shrinking.
    pub shrink_runs: u64,
    /// Whether the shrink budget ran out first.
    pub budget_exhausted: bool,
    /// The scenario file's name in the output directory.
    pub file: String,
}

/// What a search found: how hard it looked, the closest approach to each bound,
/// and the failures. The certification report carries it beside each certificate.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SearchSummary {
    /// The template's name.
    pub template: String,
    /// The search's fingerprint: a hash of what determines its rows (Tether's
    /// version, the template, the seed, the case count and the limits); the rows
    /// in `results.parquet` carry it, and files of another are never mixed in.
    pub fingerprint: String,
    /// Whether the template itself runs under the guarantee.
    pub template_certified: bool,
    /// Why not, if not.
    pub not_certified: Vec<String>,
    /// The planted bug (tests of the search only).
    pub mutant: Option<Mutant>,
    /// The search seed.
    pub seed: u64,
    /// Cases in the whole search.
    pub planned: u64,
    /// The shard, `K/N`.
    pub shard: String,
    /// Cases that ran.
    pub ran: u64,
    /// Cases refused by the hypotheses check (none, for a sound generator).
    pub refused: u64,
    /// Cases that hit an internal error (a bug in Tether: the search then fails
    /// with it, so a summary that counts one was written before it was reported).
    pub errors: u64,
    /// Simulated time over the cases that ran, s.
    pub simulated_seconds: f64,
    /// Cases that broke at least one property.
    pub failures: u64,
    /// Whether `--stop-at-first` cut the search short.
    pub stopped_at_first: bool,
    /// Whether the search was interrupted (Ctrl-C): only `ran` (and `refused`) of
    /// the planned cases ran, not necessarily the first ones, and the failures not
    /// shrunk by then have no counterexample (`first_broken` still names them).
    pub interrupted: bool,
    /// Per property.
    pub properties: Vec<PropertySummary>,
    /// The first failure of each broken property, shrunk.
    pub counterexamples: Vec<Counterexample>,
    /// The most vehicles a case has (what `--max-vehicles` gave).
    pub max_vehicles: usize,
    /// How the cases were drawn.
    pub limits: Limits,
    /// The most candidate runs to shrink each counterexample (what
    /// `--shrink-budget` gave; a merge of shards shrinks with it).
    pub shrink_budget: u64,
    /// The template scenario as TOML: with the seed, the limits and the vehicle
    /// bound, what it takes to draw any case again ([`SavedSearch`](super::SavedSearch),
    /// `tether sim --from-verify`).
    pub template_scenario: String,
}

impl SearchSummary {
    /// Whether any guarantee broke.
    pub fn broken(&self) -> bool {
        self.failures > 0
    }

    /// The summary of `property`.
    pub fn property(&self, property: Property) -> Option<&PropertySummary> {
        self.properties.iter().find(|p| p.property == property)
    }
}

/// The scenario file of case `index` of a search (for replay with `tether sim`).
pub fn case_scenario(template: &Template, options: &SearchOptions, index: u64) -> ScenarioFile {
    let strategy = case_strategy(template, &options.limits);
    let case = draw(&strategy, options.seed, index);
    case.scenario(template, &format!("{} case {index}", template.name))
}

/// The summary of a shard's rows (no counterexamples yet).
pub(super) fn summarise(
    template: &Template,
    options: &SearchOptions,
    fingerprint: &str,
    rows: &[CaseRow],
    stopped_at_first: bool,
) -> SearchSummary {
    let mut properties: Vec<PropertySummary> = Property::ALL
        .iter()
        .map(|&property| PropertySummary {
            property,
            statement: property.statement(),
            cases: 0,
            worst_ratio: None,
            worst_case: None,
            worst_seed: None,
            broken: 0,
            first_broken: None,
        })
        .collect();
    let (mut ran, mut refused, mut errors, mut failures, mut simulated_seconds) = (0, 0, 0, 0, 0.0);
    for row in rows {
        let k = &row.case;
        match &row.outcome {
            CaseOutcome::Refused { .. } => refused += 1,
            CaseOutcome::Error { .. } => errors += 1,
            CaseOutcome::Ran {
                simulated,
                observed,
            } => {
                ran += 1;
                simulated_seconds += simulated;
                if observed.iter().any(|o| o.broken) {
                    failures += 1;
                }
                for o in observed {
                    let p = &mut properties[Property::ALL
                        .iter()
                        .position(|&q| q == o.property)
                        .expect("every property is listed")];
                    p.cases += 1;
                    // Strictly worse replaces: the first case reaching the worst wins.
                    if p.worst_ratio.is_none_or(|w| o.ratio > w) {
                        p.worst_ratio = Some(o.ratio);
                        p.worst_case = Some(*k);
                        p.worst_seed = Some(case_seed(options.seed, *k));
                    }
                    if o.broken {
                        p.broken += 1;
                        p.first_broken = p.first_broken.or(Some(*k));
                    }
                }
            }
        }
    }
    SearchSummary {
        template: template.name.clone(),
        fingerprint: fingerprint.to_owned(),
        template_certified: template.not_certified.is_empty(),
        not_certified: template.not_certified.clone(),
        mutant: template.mutant,
        seed: options.seed,
        planned: options.cases,
        shard: options.shard.to_string(),
        ran,
        refused,
        errors,
        simulated_seconds,
        failures,
        stopped_at_first,
        interrupted: false,
        properties,
        counterexamples: Vec::new(),
        max_vehicles: template.max_vehicles,
        limits: options.limits,
        shrink_budget: options.shrink_budget,
        // A parsed scenario file always serialises (it was read from TOML).
        template_scenario: toml::to_string(&template.file).expect("a scenario file serialises"),
    }
}
