//! Campaigns: many runs of one base scenario over a grid of parameters and random
//! draws, run in parallel, streamed to disk, resumable, and splittable into shards.
//!
//! # On disk (`--out DIR`)
//! - `DIR/parts/part-NNNNNN.parquet`: rows of finished runs, written while the
//!   campaign runs (at most a second after each run ends), each file written
//!   atomically (a temporary file, flushed, renamed). A killed campaign loses at most
//!   the runs of the last second; resuming re-runs exactly those, and since a run
//!   depends only on the campaign and its index, the results equal an uninterrupted
//!   run's.
//! - `DIR/results.parquet`: every row of the shard, sorted by run, once all are done
//!   (the parts are then removed); `DIR/summary.json`: the [`Summary`].
//!
//! Each file names the campaign's fingerprint and shard in its metadata and carries
//! hashes of its bytes and rows: a file of another campaign, or a damaged one, stops
//! the campaign with an error naming it; nothing is silently reused or overwritten.
//! `DIR/.lock` is held exclusively while a campaign or a merge writes into `DIR`.
//!
//! # The files
//!
//! `batch` (what the runner runs: [`Batch`], independent indexed runs and their
//! rows; a campaign is one, the verify crate's property search another), `runner`
//! (a batch's shard run in parallel, streamed to parts, resumed, finished, and
//! shards merged), `spec` (the campaign file, its grid and each run's seed), `row`
//! (one run and its row), `columns` (the rows' columns), `parquet_codec` (rows as
//! Parquet bytes and back, with every check), `store` (results files on disk: tags,
//! shards, atomic writes, reads), `summary` (the [`Summary`] of a shard); this file
//! makes a campaign a batch.

mod batch;
mod columns;
mod parquet_codec;
mod row;
mod runner;
mod spec;
mod store;
mod summary;
mod tags;

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

pub use batch::{Batch, BatchRow};
pub use columns::{Cell, CellReader, Column, Kind, columns};
pub use row::{AxisValue, Prepared, RunRow, Status, failures, prepare, run_one};
pub use runner::{
    BatchOutcome, CampaignProgress, DirContents, Quiet, RunOptions, merge_batch, read_batch_dir,
    run_batch,
};
pub use spec::{AxisFile, Campaign, CampaignFile, Fnv1a, MAX_RUNS, RunSpec, splitmix64};
pub use store::{read_rows, write_rows};
pub use summary::{ArrivalStats, Extreme, Failure, Summary};
pub use tags::{FileKind, FileTag, Shard, StoreError};

use crate::scenario::DesignCache;
use store::io;

/// The final results file of a directory.
pub const RESULTS: &str = "results.parquet";
/// The summary file of a directory.
pub const SUMMARY: &str = "summary.json";
/// The directory of parts.
pub const PARTS: &str = "parts";
/// The lock file of a results directory.
pub const LOCK: &str = ".lock";

/// Why a campaign could not run or finish.
#[derive(Debug, thiserror::Error)]
pub enum CampaignError {
    /// A results file cannot be used.
    #[error(transparent)]
    Store(#[from] StoreError),
    /// A shard's directory has no results file.
    #[error(
        "the shards do not make the whole campaign: `{}` has no {RESULTS}{}",
        dir.display(),
        if *has_parts {
            ": that shard is unfinished (run its command again to complete it)"
        } else {
            ""
        }
    )]
    ShardUnfinished {
        /// The shard's directory.
        dir: PathBuf,
        /// Whether it holds parts (a shard started but not finished).
        has_parts: bool,
    },
    /// Runs appear in more than one shard.
    #[error(
        "the shards do not make the whole campaign: {count} run(s) appear in more than one \
         shard, first {first:?}"
    )]
    DuplicateRuns {
        /// How many.
        count: usize,
        /// The first ten, in order.
        first: Vec<u64>,
    },
    /// Runs are in no shard.
    #[error(
        "the shards do not make the whole campaign: {missing} of {planned} runs are \
         missing, first {first:?}"
    )]
    MissingRuns {
        /// How many.
        missing: u64,
        /// The campaign's runs.
        planned: u64,
        /// The first ten, in order.
        first: Vec<u64>,
    },
    /// The merge would write into one of its shards.
    #[error(
        "the shards do not make the whole campaign: --out `{}` is one of the shards: merge \
         into another directory",
        out.display()
    )]
    OutIsAShard {
        /// The output directory.
        out: PathBuf,
    },
}

/// What a campaign run ended with.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// The shard's rows so far, sorted by run.
    pub rows: Vec<RunRow>,
    /// Their summary.
    pub summary: Summary,
    /// Runs found done on disk (resumed).
    pub resumed: u64,
    /// Whether the stop flag ended the campaign before every run was done (then no
    /// `results.parquet` was written).
    pub interrupted: bool,
    /// What was cleaned up or noticed on the way (unfinished temporary files).
    pub notes: Vec<String>,
}

impl BatchRow for RunRow {
    fn index(&self) -> u64 {
        self.run
    }

    fn cells(&self) -> Vec<Cell> {
        RunRow::cells(self)
    }

    fn passed(&self) -> bool {
        self.status == Status::Passed
    }
}

impl Batch for Campaign {
    type Row = RunRow;

    fn name(&self) -> String {
        Campaign::name(self)
    }

    fn fingerprint(&self) -> &str {
        Campaign::fingerprint(self)
    }

    fn runs(&self) -> u64 {
        Campaign::runs(self)
    }

    fn columns(&self) -> Vec<Column> {
        Campaign::columns(self)
    }

    fn row_from_cells(&self, cells: Vec<Cell>) -> Option<RunRow> {
        RunRow::from_cells(cells, self.fields().len())
    }

    fn run(&self, index: u64, cache: &DesignCache) -> RunRow {
        run_one(self, index, cache)
    }

    fn error_row(&self, index: u64, reason: String) -> RunRow {
        RunRow::error(self, index, reason)
    }

    fn write_summary(&self, out: &Path, shard: Shard, rows: &[RunRow]) -> Result<(), StoreError> {
        write_json(&out.join(SUMMARY), &summarise(self, shard, rows))
    }
}

/// The summary of a shard's rows.
pub fn summarise(campaign: &Campaign, shard: Shard, rows: &[RunRow]) -> Summary {
    Summary::of(
        campaign.name(),
        campaign.fingerprint().to_owned(),
        shard.to_string(),
        shard.len(campaign.runs()),
        rows,
    )
}

/// Writes `value` as pretty JSON with a final newline to `path`, atomically.
pub fn write_json<T: serde::Serialize>(path: &Path, value: &T) -> Result<(), StoreError> {
    let mut text =
        serde_json::to_string_pretty(value).map_err(|e| io(path)(std::io::Error::other(e)))?;
    text.push('\n');
    store::write_atomically(path, text.as_bytes())
}

/// Runs (or resumes) a campaign's shard into `out`. Once `stop` is set (by a
/// signal handler, say) no new run starts; what finished is written and the outcome
/// says `interrupted`.
pub fn run_campaign(
    campaign: &Campaign,
    out: &Path,
    options: &RunOptions,
    progress: &dyn CampaignProgress,
    stop: &AtomicBool,
) -> Result<Outcome, CampaignError> {
    let ran = run_batch(campaign, Some(out), options, progress, &|| {
        stop.load(Ordering::Relaxed)
    })?;
    Ok(Outcome {
        summary: summarise(campaign, options.shard, &ran.rows),
        rows: ran.rows,
        resumed: ran.resumed,
        interrupted: ran.interrupted,
        notes: ran.notes,
    })
}

/// Reads the complete results of a directory (`results.parquet`, any shard).
pub fn read_results(campaign: &Campaign, dir: &Path) -> Result<(FileTag, Vec<RunRow>), StoreError> {
    read_rows(&dir.join(RESULTS), campaign, None, FileKind::Results)
}

/// Reads a results directory of `campaign` (finished, or running, or interrupted),
/// read-only.
pub fn read_dir(campaign: &Campaign, dir: &Path) -> Result<DirContents<RunRow>, StoreError> {
    read_batch_dir(campaign, dir)
}

/// Joins the complete results of shard directories into `out`, checking that every
/// run appears exactly once; the files written equal an unsharded run's, bit for bit.
pub fn merge(
    campaign: &Campaign,
    shards: &[PathBuf],
    out: &Path,
) -> Result<Summary, CampaignError> {
    let rows = merge_batch(campaign, shards, out)?;
    Ok(summarise(campaign, Shard::WHOLE, &rows))
}
