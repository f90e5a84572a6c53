//! The search: the shard's cases through the campaign runner (`rows`), the worst
//! ratio of each property and the first case that breaks it, that case shrunk,
//! and the files written; shards merged.

use std::path::{Path, PathBuf};

use serde::Serialize;
use tether_sim::campaign::{
    Batch, CampaignError, CampaignProgress, RunOptions, Shard, merge_batch, run_batch, write_json,
};
use tether_sim::{DesignCache, ScenarioFile};

use super::case::{Case, Limits, case_strategy};
use super::property::{CaseOutcome, Property, evaluate};
use super::replay::SavedSearch;
use super::rows::{CaseRow, SearchBatch};
use super::shrink::{case_seed, draw, shrink};
use super::template::{Mutant, Template};
use super::{SUMMARY, SearchError};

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

/// A finished search.
#[derive(Debug, Clone)]
pub struct Search {
    /// The summary.
    pub summary: SearchSummary,
    /// Every case that ran or was refused, by index (its Parquet row).
    pub rows: Vec<CaseRow>,
    /// Each counterexample's scenario file, beside [`SearchSummary::counterexamples`].
    pub files: Vec<ScenarioFile>,
}

/// The scenario file of case `index` of a search (for replay with `tether sim`).
pub fn case_scenario(template: &Template, options: &SearchOptions, index: u64) -> ScenarioFile {
    let strategy = case_strategy(template, &options.limits);
    let case = draw(&strategy, options.seed, index);
    case.scenario(template, &format!("{} case {index}", template.name))
}

/// Forwards the campaign runner's progress to a [`SearchProgress`].
struct Forward<'a>(&'a dyn SearchProgress);

impl CampaignProgress<CaseRow> for Forward<'_> {
    fn begin(&self, total: u64, done: u64, failed: u64) {
        self.0.begin(total);
        if done > 0 {
            self.0.resumed(done, failed);
        }
    }

    fn finished(&self, row: &CaseRow) {
        self.0.finished(row.broke());
    }
}

fn store_error(e: CampaignError) -> SearchError {
    SearchError::Store(Box::new(e))
}

/// Runs a search of `template`: its shard's cases through the campaign runner
/// (into [`SearchOptions::out`] if given: resumed from the rows found there), then
/// the shrinking of each broken property's first failure. With `out`, writes the
/// summary and the counterexamples there too ([`Search::write`]).
pub fn run_search(
    template: &Template,
    options: &SearchOptions,
    progress: &dyn SearchProgress,
) -> Result<Search, SearchError> {
    let batch = SearchBatch::new(template, options);
    let ran = run_batch(
        &batch,
        options.out.as_deref(),
        &RunOptions {
            shard: options.shard,
            stop_after: options.stop_after,
            hold_after: options.hold_after,
            ..RunOptions::default()
        },
        &Forward(progress),
        &|| progress.stop_requested(),
    )
    .map_err(store_error)?;
    conclude(&batch, template, options, ran.rows, progress)
}

/// Merges the complete results of a search's shards (each the `--out` of
/// `tether verify search --shard K/N`) into `out`, and shrinks and writes as the
/// unsharded search would: the files equal its files, bit for bit (the Rerun
/// traces excepted, whose bytes carry the clock). The search is read back from
/// the first shard's summary; every shard's rows must be of that search.
pub fn merge_search(
    shards: &[PathBuf],
    out: &Path,
    progress: &dyn SearchProgress,
) -> Result<Search, SearchError> {
    let Some(first) = shards.first() else {
        return Err(SearchError::invalid(
            "SHARD_DIR",
            "give the shards' result directories",
        ));
    };
    let summary = first.join(SUMMARY);
    if !summary.is_file() {
        return Err(SearchError::invalid(
            "SHARD_DIR",
            format!(
                "`{}` holds no {SUMMARY}: give the --out directories of `tether verify search \
                 --shard K/N` runs",
                first.display()
            ),
        ));
    }
    let saved = SavedSearch::load(&summary)?;
    let options = SearchOptions {
        out: Some(out.to_owned()),
        ..saved.options
    };
    let batch = SearchBatch::new(&saved.template, &options);
    let rows = merge_batch(&batch, shards, out).map_err(store_error)?;
    conclude(&batch, &saved.template, &options, rows, progress)
}

/// What follows the cases: the summary of the rows, the counterexamples shrunk,
/// and with [`SearchOptions::out`] everything written.
fn conclude(
    batch: &SearchBatch<'_>,
    template: &Template,
    options: &SearchOptions,
    mut rows: Vec<CaseRow>,
    progress: &dyn SearchProgress,
) -> Result<Search, SearchError> {
    if let Some((index, reason)) = rows.iter().find_map(|r| match &r.outcome {
        CaseOutcome::Error { reason } => Some((r.case, reason.clone())),
        _ => None,
    }) {
        return Err(SearchError::Case { index, reason });
    }
    let cut = rows
        .iter()
        .filter(|r| r.broke())
        .map(|r| r.case)
        .min()
        .filter(|_| options.stop_at_first);
    if let Some(cut) = cut {
        rows.retain(|r| r.case <= cut);
    }
    // Every case of the shard up to the cut has a row, unless the search was
    // stopped (Ctrl-C, --stop-after).
    let last = cut.map_or(options.cases, |c| c + 1);
    let expected = options.shard.len(last);
    let mut summary = summarise(template, options, batch.fingerprint(), &rows, cut.is_some());
    summary.interrupted = (rows.len() as u64) < expected || progress.stop_requested();
    let cache = DesignCache::new();
    let strategy = batch.strategy();
    let mut files = Vec::new();
    // Shrink the first failure of each broken property, in property order.
    let firsts: Vec<(Property, u64)> = summary
        .properties
        .iter()
        .filter_map(|p| p.first_broken.map(|k| (p.property, k)))
        .collect();
    for (property, index) in firsts {
        // Interrupted: what ran is reported as it is, unshrunk.
        if summary.interrupted || progress.stop_requested() {
            summary.interrupted = true;
            break;
        }
        progress.shrinking(property, index);
        let shrunk = shrink(
            strategy,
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
    let search = Search {
        summary,
        rows,
        files,
    };
    if let Some(out) = &options.out {
        search.write(out)?;
    }
    Ok(search)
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

impl Search {
    /// Writes `summary.json` and each counterexample's scenario file into `dir`
    /// (created if needed), with its Rerun trace beside it (`<name>.rrd`; not for a
    /// search with a planted bug, which the file does not carry). The rows are
    /// the runner's, in `dir/results.parquet`.
    pub fn write(&self, dir: &Path) -> Result<(), SearchError> {
        let io = |path: &Path| {
            let path = path.to_owned();
            move |e: std::io::Error| SearchError::Write {
                path: path.clone(),
                reason: e.to_string(),
            }
        };
        std::fs::create_dir_all(dir).map_err(io(dir))?;
        write_json(&dir.join(SUMMARY), &self.summary).map_err(|e| store_error(e.into()))?;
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
