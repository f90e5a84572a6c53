//! The search: draw each case of the shard, run it, measure every property, keep
//! the worst ratio of each and the first case that breaks it, and shrink that case.

use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};

use rayon::prelude::*;
use serde::Serialize;
use tether_sim::campaign::Shard;
use tether_sim::{DesignCache, ScenarioFile};

use super::SearchError;
use super::case::{Case, Limits, case_strategy};
use super::property::{CaseOutcome, Property, evaluate};
use super::shrink::{case_seed, draw, shrink};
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
    /// A test hook: start at most this many cases, then wait until
    /// [`SearchProgress::stop_requested`] (`None`: never wait).
    pub hold_after: Option<u64>,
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
            hold_after: None,
        }
    }
}

/// Receives progress (from any thread).
pub trait SearchProgress: Sync {
    /// Before the first case: how many the shard has.
    fn begin(&self, total: u64) {
        let _ = total;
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

/// A finished search.
#[derive(Debug, Clone)]
pub struct Search {
    /// The summary.
    pub summary: SearchSummary,
    /// Every case that ran or was refused, by index.
    pub outcomes: Vec<(u64, CaseOutcome)>,
    /// Each counterexample's scenario file, beside [`SearchSummary::counterexamples`].
    pub files: Vec<ScenarioFile>,
}

/// The scenario file of case `index` of a search (for replay with `tether sim`).
pub fn case_scenario(template: &Template, options: &SearchOptions, index: u64) -> ScenarioFile {
    let strategy = case_strategy(template, &options.limits);
    let case = draw(&strategy, options.seed, index);
    case.scenario(template, &format!("{} case {index}", template.name))
}

/// Runs a search of `template`.
pub fn run_search(
    template: &Template,
    options: &SearchOptions,
    progress: &dyn SearchProgress,
) -> Result<Search, SearchError> {
    let strategy = case_strategy(template, &options.limits);
    let cache = DesignCache::new();
    let pending: Vec<u64> = (0..options.cases)
        .filter(|&k| options.shard.contains(k))
        .collect();
    progress.begin(pending.len() as u64);
    // The least failing index so far: with --stop-at-first, a later case need not
    // run, and every earlier one does, so the result is the same on any threads.
    let first_failure = AtomicU64::new(u64::MAX);
    let started = AtomicU64::new(0);
    let results: Vec<Option<Result<(u64, CaseOutcome), SearchError>>> = pending
        .par_iter()
        .with_max_len(1)
        .map(|&k| {
            if options.stop_at_first && k > first_failure.load(Ordering::SeqCst) {
                return None;
            }
            if let Some(most) = options.hold_after
                && started.fetch_add(1, Ordering::SeqCst) >= most
            {
                while !progress.stop_requested() {
                    std::thread::sleep(std::time::Duration::from_millis(10));
                }
            }
            if progress.stop_requested() {
                return None;
            }
            let case = draw(&strategy, options.seed, k);
            let file = case.scenario(template, &format!("{} case {k}", template.name));
            let outcome =
                evaluate(template, file, case.from_rest(), &cache).map_err(|e| SearchError::Case {
                    index: k,
                    reason: e.to_string(),
                });
            if let Ok(o) = &outcome {
                let broke = !o.broken().is_empty();
                if broke {
                    first_failure.fetch_min(k, Ordering::SeqCst);
                }
                progress.finished(broke);
            }
            Some(outcome.map(|o| (k, o)))
        })
        .collect();
    let mut outcomes = Vec::new();
    for r in results.into_iter().flatten() {
        outcomes.push(r?);
    }
    let cut = first_failure.load(Ordering::SeqCst);
    let stopped_at_first = options.stop_at_first && cut != u64::MAX;
    if options.stop_at_first {
        outcomes.retain(|(k, _)| *k <= cut);
    }
    let mut summary = summarise(template, options, &outcomes, stopped_at_first);
    summary.interrupted = progress.stop_requested();
    let mut files = Vec::new();
    // Shrink the first failure of each broken property, in property order.
    let firsts: Vec<(Property, u64)> = summary
        .properties
        .iter()
        .filter_map(|p| p.first_broken.map(|k| (p.property, k)))
        .collect();
    for (property, index) in firsts {
        // Interrupted: what ran is reported as it is, unshrunk.
        if progress.stop_requested() {
            summary.interrupted = true;
            break;
        }
        progress.shrinking(property, index);
        let shrunk = shrink(
            &strategy,
            options.seed,
            index,
            options.shrink_budget,
            |case| {
                let file = case.scenario(template, "shrinking");
                evaluate(template, file, case.from_rest(), &cache).is_ok_and(|o| o.breaks(property))
            },
        );
        let name = format!(
            "{} {} case {index} (shrunk)",
            template.name,
            property.name()
        );
        files.push(shrunk.case.scenario(template, &name));
        summary.counterexamples.push(Counterexample {
            property,
            case: index,
            seed: case_seed(options.seed, index),
            shrunk: shrunk.case,
            shrink_runs: shrunk.runs,
            budget_exhausted: shrunk.exhausted,
            file: format!("{}-case-{index}.toml", property.name()),
        });
    }
    Ok(Search {
        summary,
        outcomes,
        files,
    })
}

fn summarise(
    template: &Template,
    options: &SearchOptions,
    outcomes: &[(u64, CaseOutcome)],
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
    let (mut ran, mut refused, mut failures, mut simulated_seconds) = (0, 0, 0, 0.0);
    for (k, outcome) in outcomes {
        match outcome {
            CaseOutcome::Refused { .. } => refused += 1,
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
        template_certified: template.not_certified.is_empty(),
        not_certified: template.not_certified.clone(),
        mutant: template.mutant,
        seed: options.seed,
        planned: options.cases,
        shard: options.shard.to_string(),
        ran,
        refused,
        simulated_seconds,
        failures,
        stopped_at_first,
        interrupted: false,
        properties,
        counterexamples: Vec::new(),
        max_vehicles: template.max_vehicles,
        limits: options.limits,
        // A parsed scenario file always serialises (it was read from TOML).
        template_scenario: toml::to_string(&template.file).expect("a scenario file serialises"),
    }
}

impl Search {
    /// Writes `summary.json`, `cases.json` (every case's outcome) and each
    /// counterexample's scenario file into `dir` (created if needed), with its Rerun
    /// trace beside it (`<name>.rrd`; not for a search with a planted bug, which
    /// the file does not carry).
    pub fn write(&self, dir: &Path) -> Result<(), SearchError> {
        let io = |path: &Path| {
            let path = path.to_owned();
            move |e: std::io::Error| SearchError::Write {
                path: path.clone(),
                reason: e.to_string(),
            }
        };
        std::fs::create_dir_all(dir).map_err(io(dir))?;
        let summary = dir.join("summary.json");
        std::fs::write(&summary, json(&self.summary)).map_err(io(&summary))?;
        let cases = dir.join("cases.json");
        let listed: Vec<CaseRecord> = self
            .outcomes
            .iter()
            .map(|(k, o)| CaseRecord {
                case: *k,
                seed: case_seed(self.summary.seed, *k),
                outcome: o,
            })
            .collect();
        std::fs::write(&cases, json(&listed)).map_err(io(&cases))?;
        for (c, file) in self.summary.counterexamples.iter().zip(&self.files) {
            let path = dir.join(&c.file);
            let text = toml::to_string(file).map_err(|e| SearchError::Write {
                path: path.clone(),
                reason: e.to_string(),
            })?;
            let header = format!(
                "# A counterexample of `tether verify search`: case {} of seed {} breaks {} \
                 ({}), shrunk in {} runs.\n# Replay: tether sim {}\n",
                c.case,
                self.summary.seed,
                c.property.name(),
                c.property.statement(),
                c.shrink_runs,
                c.file
            );
            std::fs::write(&path, header + &text).map_err(io(&path))?;
            // Its Rerun trace beside it (same stem, `.rrd`): the file replayed, which
            // shows the failure unless the search planted a bug in the code (a
            // mutant is not in the file, so its replay would not fail).
            if self.summary.mutant.is_none() {
                let trace = path.with_extension("rrd");
                let scenario = tether_sim::Scenario { file: file.clone() };
                crate::rrd::record_scenario(&scenario, &trace, &crate::rrd::RrdOptions::default())
                    .map_err(|e| SearchError::Write {
                        path: trace.clone(),
                        reason: e.to_string(),
                    })?;
            }
        }
        Ok(())
    }
}

#[derive(Serialize)]
struct CaseRecord<'a> {
    case: u64,
    seed: u64,
    outcome: &'a CaseOutcome,
}

/// Pretty JSON with a final newline (serialising these types cannot fail: no
/// maps with non-string keys).
fn json<T: Serialize>(value: &T) -> String {
    let mut s = serde_json::to_string_pretty(value).expect("plain data serialises");
    s.push('\n');
    s
}
