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
//! `spec` (the campaign file, its grid and each run's seed), `row` (one run and its
//! row), `columns` (the rows' columns), `parquet_codec` (rows as Parquet bytes and
//! back, with every check), `store` (results files on disk: tags, shards, atomic
//! writes, reads), `summary` (the [`Summary`] of a shard); this file runs a
//! campaign, resumes it and merges shards.

mod columns;
mod parquet_codec;
mod row;
mod spec;
mod store;
mod summary;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use rayon::prelude::*;

pub use columns::{Cell, Column, Kind, columns};
pub use row::{AxisValue, Prepared, RunRow, Status, failures, prepare, run_one};
pub use spec::{AxisFile, Campaign, CampaignFile, MAX_RUNS, RunSpec, splitmix64};
pub use store::{FileKind, FileTag, Shard, StoreError, read_rows, write_rows};
pub use summary::{ArrivalStats, Extreme, Failure, Summary};

use crate::scenario::DesignCache;
use store::{io, make_out_dir};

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

/// Receives progress (from any thread).
pub trait CampaignProgress: Sync {
    /// Before the first run: how many runs the shard has, how many were done
    /// already (resumed), and how many of those did not pass.
    fn begin(&self, total: u64, done: u64, failed: u64) {
        let _ = (total, done, failed);
    }
    /// After each run.
    fn finished(&self, row: &RunRow) {
        let _ = row;
    }
}

/// Progress nobody watches.
pub struct Quiet;

impl CampaignProgress for Quiet {}

/// How to run.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Which slice.
    pub shard: Shard,
    /// How often finished rows are written (at most).
    pub flush_every: Duration,
    /// Start at most this many runs in this call, then end as an interruption
    /// would (`None`: no limit): a batch of a campaign, and the deterministic
    /// stand-in for Ctrl-C in tests.
    pub stop_after: Option<u64>,
    /// Start at most this many runs, then wait for the stop flag (`None`: never):
    /// a test hook, so that a signal sent once the first results are on disk lands
    /// while the campaign is still running, however fast the machine.
    pub hold_after: Option<u64>,
}

impl Default for RunOptions {
    fn default() -> Self {
        Self {
            shard: Shard::WHOLE,
            flush_every: Duration::from_secs(1),
            stop_after: None,
            hold_after: None,
        }
    }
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

fn tag(campaign: &Campaign, shard: Shard, kind: FileKind) -> FileTag {
    FileTag {
        fingerprint: campaign.fingerprint().to_owned(),
        runs: campaign.runs(),
        shard,
        kind,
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

/// Writes `results.parquet` and `summary.json` of complete, sorted rows.
fn finish(
    campaign: &Campaign,
    out: &Path,
    shard: Shard,
    rows: &[RunRow],
) -> Result<Summary, StoreError> {
    write_rows(
        &out.join(RESULTS),
        campaign,
        &tag(campaign, shard, FileKind::Results),
        rows,
    )?;
    let summary = summarise(campaign, shard, rows);
    write_summary(out, &summary)?;
    Ok(summary)
}

fn write_summary(out: &Path, summary: &Summary) -> Result<(), StoreError> {
    let path = out.join(SUMMARY);
    let mut text =
        serde_json::to_string_pretty(summary).map_err(|e| io(&path)(std::io::Error::other(e)))?;
    text.push('\n');
    store::write_atomically(&path, text.as_bytes())
}

/// How many rows did not pass.
fn failed_count<'a>(rows: impl IntoIterator<Item = &'a RunRow>) -> u64 {
    rows.into_iter()
        .filter(|r| r.status != Status::Passed)
        .count() as u64
}

/// The rows already on disk in `out` for `shard`: the final results if complete,
/// else the parts. Also returns the next part number.
fn load_existing(
    campaign: &Campaign,
    out: &Path,
    shard: Shard,
    notes: &mut Option<&mut Vec<String>>,
) -> Result<(BTreeMap<u64, RunRow>, u64, bool), StoreError> {
    let results = out.join(RESULTS);
    let mut rows = BTreeMap::new();
    if results.exists() {
        let (_, found) = read_rows(&results, campaign, Some(shard), FileKind::Results)?;
        for r in found {
            if rows.insert(r.run, r).is_some() {
                return Err(StoreError::Corrupt {
                    path: results.clone(),
                    why: "a run appears twice".into(),
                });
            }
        }
        return Ok((rows, 0, true));
    }
    let parts = out.join(PARTS);
    let mut next = 0;
    if !parts.exists() {
        return Ok((rows, next, false));
    }
    let mut files: Vec<PathBuf> = std::fs::read_dir(&parts)
        .map_err(io(&parts))?
        .map(|e| e.map(|e| e.path()).map_err(io(&parts)))
        .collect::<Result<_, _>>()?;
    files.sort();
    // Which part each run came from, to name both files of a duplicate.
    let mut source: std::collections::HashMap<u64, PathBuf> = std::collections::HashMap::new();
    for path in files {
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        if name.ends_with(".parquet.tmp") {
            // A part whose writing was interrupted: its runs were never counted as
            // done, so they run again. (Only a run cleans up; readers skip it.)
            if let Some(notes) = notes {
                std::fs::remove_file(&path).map_err(io(&path))?;
                notes.push(format!(
                    "removed `{}`, a part left unfinished by an interrupted run",
                    path.display()
                ));
            }
            continue;
        }
        let number = name
            .strip_prefix("part-")
            .and_then(|n| n.strip_suffix(".parquet"))
            .and_then(|n| n.parse::<u64>().ok())
            .ok_or_else(|| StoreError::Corrupt {
                path: path.clone(),
                why: "not a part Tether writes (part-NNNNNN.parquet)".into(),
            })?;
        next = next.max(number + 1);
        let (_, found) = read_rows(&path, campaign, Some(shard), FileKind::Part)?;
        for r in found {
            let run = r.run;
            if rows.insert(run, r).is_some() {
                let earlier = source.get(&run).cloned().unwrap_or_default();
                return Err(StoreError::Duplicate {
                    path: path.clone(),
                    earlier,
                    run,
                });
            }
            source.insert(run, path.clone());
        }
    }
    Ok((rows, next, false))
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
    let shard = options.shard;
    make_out_dir(out)?;
    let _lock = DirLock::take(out)?;
    let mut notes = Vec::new();
    let (mut done, mut next_part, complete) =
        load_existing(campaign, out, shard, &mut Some(&mut notes))?;
    let resumed = done.len() as u64;
    let total = shard.len(campaign.runs());
    if complete {
        if resumed != total {
            return Err(StoreError::Corrupt {
                path: out.join(RESULTS),
                why: format!("{resumed} runs, the shard has {total}"),
            }
            .into());
        }
        let rows: Vec<RunRow> = done.into_values().collect();
        progress.begin(total, total, failed_count(&rows));
        // Rewrite the summary (it may be missing if a kill came between the two).
        let summary = summarise(campaign, shard, &rows);
        write_summary(out, &summary)?;
        remove_parts(out, &mut notes);
        return Ok(Outcome {
            rows,
            summary,
            resumed,
            interrupted: false,
            notes,
        });
    }
    let pending: Vec<u64> = (0..campaign.runs())
        .filter(|&k| shard.contains(k) && !done.contains_key(&k))
        .collect();
    progress.begin(total, resumed, failed_count(done.values()));
    let parts = out.join(PARTS);
    std::fs::create_dir_all(&parts).map_err(io(&parts))?;
    store::sync_dir(out);

    let cache = DesignCache::new();
    // Set when the writer fails: no more runs start, since none could be saved.
    let failed = AtomicBool::new(false);
    let (send, receive) = mpsc::channel::<RunRow>();
    let written = std::thread::scope(|scope| {
        let failed = &failed;
        let writer = scope.spawn(move || -> Result<Vec<RunRow>, StoreError> {
            let mut all = Vec::new();
            let mut buffer: Vec<RunRow> = Vec::new();
            let mut last = Instant::now();
            let mut flush = |buffer: &mut Vec<RunRow>, all: &mut Vec<RunRow>| {
                if buffer.is_empty() {
                    return Ok(());
                }
                buffer.sort_by_key(|r| r.run);
                let path = parts.join(format!("part-{next_part:06}.parquet"));
                write_rows(
                    &path,
                    campaign,
                    &tag(campaign, shard, FileKind::Part),
                    buffer,
                )
                .inspect_err(|_| failed.store(true, Ordering::SeqCst))?;
                next_part += 1;
                all.append(buffer);
                Ok::<(), StoreError>(())
            };
            loop {
                let wait = options.flush_every.saturating_sub(last.elapsed());
                match receive.recv_timeout(wait) {
                    Ok(row) => {
                        progress.finished(&row);
                        buffer.push(row);
                    }
                    Err(mpsc::RecvTimeoutError::Timeout) => {}
                    Err(mpsc::RecvTimeoutError::Disconnected) => break,
                }
                if last.elapsed() >= options.flush_every || buffer.len() >= 100_000 {
                    flush(&mut buffer, &mut all)?;
                    last = Instant::now();
                }
            }
            flush(&mut buffer, &mut all)?;
            Ok(all)
        });
        let started = std::sync::atomic::AtomicU64::new(0);
        pending
            .par_iter()
            .with_max_len(1)
            .for_each_with(send, |send, &k| {
                if stop.load(Ordering::Relaxed) || failed.load(Ordering::Relaxed) {
                    return;
                }
                let nth = started.fetch_add(1, Ordering::SeqCst);
                if options.stop_after.is_some_and(|most| nth >= most) {
                    return;
                }
                if options.hold_after.is_some_and(|most| nth >= most) {
                    while !stop.load(Ordering::Relaxed) && !failed.load(Ordering::Relaxed) {
                        std::thread::sleep(Duration::from_millis(10));
                    }
                    return;
                }
                if send.send(run_guarded(campaign, k, &cache)).is_err() {
                    failed.store(true, Ordering::SeqCst);
                }
            });
        writer.join().expect("the results writer does not panic")
    })?;
    for r in written {
        done.insert(r.run, r);
    }
    let rows: Vec<RunRow> = done.into_values().collect();
    let interrupted = (rows.len() as u64) < total;
    let summary = if interrupted {
        summarise(campaign, shard, &rows)
    } else {
        let s = finish(campaign, out, shard, &rows)?;
        remove_parts(out, &mut notes);
        s
    };
    Ok(Outcome {
        rows,
        summary,
        resumed,
        interrupted,
        notes,
    })
}

/// Removes the parts once `results.parquet` holds their rows; a failure only leaves
/// them behind (the next run removes them), so it is a note, not an error.
fn remove_parts(out: &Path, notes: &mut Vec<String>) {
    let parts = out.join(PARTS);
    if parts.exists()
        && let Err(e) = std::fs::remove_dir_all(&parts)
    {
        notes.push(format!(
            "could not remove `{}` ({e}); {RESULTS} is complete, so it can be deleted",
            parts.display()
        ));
    }
}

/// [`run_one`], with a panic (a bug in Tether) recorded as the run's row.
fn run_guarded(campaign: &Campaign, index: u64, cache: &DesignCache) -> RunRow {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        run_one(campaign, index, cache)
    }))
    .unwrap_or_else(|panic| {
        let what = panic
            .downcast_ref::<&str>()
            .map(|s| (*s).to_owned())
            .or_else(|| panic.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "a panic".to_owned());
        RunRow::error(
            campaign,
            index,
            format!("internal error, a bug in Tether (please report it with this run): {what}"),
        )
    })
}

/// Holds `DIR/.lock` exclusively while a campaign or a merge writes into `DIR`.
struct DirLock(#[allow(dead_code)] std::fs::File);

impl DirLock {
    fn take(dir: &Path) -> Result<Self, StoreError> {
        let path = dir.join(LOCK);
        let file = std::fs::OpenOptions::new()
            .create(true)
            .truncate(false)
            .write(true)
            .open(&path)
            .map_err(io(&path))?;
        match file.try_lock() {
            Ok(()) => Ok(Self(file)),
            Err(std::fs::TryLockError::WouldBlock) => Err(StoreError::Busy {
                path: dir.to_owned(),
            }),
            Err(std::fs::TryLockError::Error(e)) => Err(io(&path)(e)),
        }
    }
}

/// Reads the complete results of a directory (`results.parquet`, any shard).
pub fn read_results(campaign: &Campaign, dir: &Path) -> Result<(FileTag, Vec<RunRow>), StoreError> {
    read_rows(&dir.join(RESULTS), campaign, None, FileKind::Results)
}

/// What a results directory holds, complete or not, without changing it.
#[derive(Debug, Clone)]
pub struct DirContents {
    /// Its shard.
    pub shard: Shard,
    /// Its rows, sorted by run (all of the shard's once every run is on disk, even
    /// before `results.parquet` is consolidated from the parts).
    pub rows: Vec<RunRow>,
}

/// Reads a results directory of `campaign` (finished, or running, or interrupted),
/// read-only.
pub fn read_dir(campaign: &Campaign, dir: &Path) -> Result<DirContents, StoreError> {
    let results = dir.join(RESULTS);
    if results.exists() {
        let (tag, rows) = read_rows(&results, campaign, None, FileKind::Results)?;
        return Ok(DirContents {
            shard: tag.shard,
            rows,
        });
    }
    // The shard of the first part; every part must agree with it.
    let parts = dir.join(PARTS);
    let first = std::fs::read_dir(&parts)
        .map_err(io(&parts))?
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "parquet"))
        .min();
    let shard = match first {
        Some(p) => read_rows(&p, campaign, None, FileKind::Part)?.0.shard,
        None => Shard::WHOLE,
    };
    let (rows, _, _) = load_existing(campaign, dir, shard, &mut None)?;
    Ok(DirContents {
        shard,
        rows: rows.into_values().collect(),
    })
}

fn same_dir(a: &Path, b: &Path) -> bool {
    match (std::fs::canonicalize(a), std::fs::canonicalize(b)) {
        (Ok(a), Ok(b)) => a == b,
        _ => a == b,
    }
}

/// Joins the complete results of shard directories into `out`, checking that every
/// run appears exactly once; the files written equal an unsharded run's, bit for bit.
pub fn merge(
    campaign: &Campaign,
    shards: &[PathBuf],
    out: &Path,
) -> Result<Summary, CampaignError> {
    let mut rows: BTreeMap<u64, RunRow> = BTreeMap::new();
    let mut duplicates = Vec::new();
    for dir in shards {
        let path = dir.join(RESULTS);
        if !path.exists() {
            return Err(CampaignError::ShardUnfinished {
                dir: dir.clone(),
                has_parts: dir.join(PARTS).exists(),
            });
        }
        let (_, found) = read_rows(&path, campaign, None, FileKind::Results)?;
        for r in found {
            let run = r.run;
            if rows.insert(run, r).is_some() {
                duplicates.push(run);
            }
        }
    }
    if !duplicates.is_empty() {
        duplicates.sort_unstable();
        return Err(CampaignError::DuplicateRuns {
            count: duplicates.len(),
            first: duplicates.iter().take(10).copied().collect(),
        });
    }
    let mut missing = 0u64;
    let mut first_missing = Vec::new();
    for k in (0..campaign.runs()).filter(|k| !rows.contains_key(k)) {
        missing += 1;
        if first_missing.len() < 10 {
            first_missing.push(k);
        }
    }
    if missing > 0 {
        return Err(CampaignError::MissingRuns {
            missing,
            planned: campaign.runs(),
            first: first_missing,
        });
    }
    if shards.iter().any(|d| same_dir(d, out)) {
        return Err(CampaignError::OutIsAShard {
            out: out.to_owned(),
        });
    }
    make_out_dir(out)?;
    let _lock = DirLock::take(out)?;
    // Only this campaign's own results may be replaced (with the same bytes).
    let existing = out.join(RESULTS);
    if existing.exists() {
        read_rows(&existing, campaign, Some(Shard::WHOLE), FileKind::Results)?;
    }
    let rows: Vec<RunRow> = rows.into_values().collect();
    Ok(finish(campaign, out, Shard::WHOLE, &rows)?)
}
