//! The search: the shard's cases through the campaign runner (`rows`), the worst
//! ratio of each property and the first case that breaks it, that case shrunk,
//! and the files written; shards merged.

use std::path::{Path, PathBuf};

use tether_sim::campaign::{
    Batch, CampaignError, CampaignProgress, RunOptions, merge_batch, run_batch, write_json,
};
use tether_sim::{DesignCache, ScenarioFile};

use super::case_row::CaseRow;
use super::error::{SUMMARY, SearchError};
use super::property::{CaseOutcome, Property, evaluate};
use super::replay::SavedSearch;
use super::rows::SearchBatch;
use super::shrink::{case_seed, shrink};
use super::spec::{Counterexample, SearchOptions, SearchProgress, SearchSummary, summarise};
use super::template::Template;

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
            // mutant is not in the file, so its replay would not fail). A build
            // without Rerun writes the scenario file alone.
            if self.summary.mutant.is_none() && cfg!(feature = "rerun") {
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
