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
//! Each file names the campaign's fingerprint and shard in its metadata and carries a
//! hash of its rows: a file of another campaign, or a damaged one, stops the
//! campaign with an error naming it; nothing is silently reused or overwritten.

mod columns;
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
pub use spec::{AxisFile, Campaign, CampaignFile, MAX_RUNS, RunSpec, splitmix64, value_text};
pub use store::{FileTag, Shard, StoreError, encode, read_rows, rows_hash, write_rows};
pub use summary::{ArrivalStats, Extreme, Failure, Summary};

use crate::scenario::DesignCache;

/// The final results file of a directory.
pub const RESULTS: &str = "results.parquet";
/// The summary file of a directory.
pub const SUMMARY: &str = "summary.json";
/// The directory of parts.
pub const PARTS: &str = "parts";

/// Why a campaign could not run or finish.
#[derive(Debug, thiserror::Error)]
pub enum CampaignError {
    /// A results file cannot be used.
    #[error(transparent)]
    Store(#[from] StoreError),
    /// Merged shards do not make the campaign exactly once.
    #[error("the shards do not make the whole campaign: {0}")]
    Incomplete(String),
}

/// Receives progress (from any thread).
pub trait CampaignProgress: Sync {
    /// Before the first run: how many runs the shard has, and how many were done
    /// already (resumed).
    fn begin(&self, total: u64, done: u64) {
        let _ = (total, done);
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
}

impl Default for RunOptions {
    fn default() -> Self {
        Self {
            shard: Shard::WHOLE,
            flush_every: Duration::from_secs(1),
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

fn io(path: &Path) -> impl Fn(std::io::Error) -> StoreError + '_ {
    move |source| StoreError::Io {
        path: path.to_owned(),
        source,
    }
}

fn tag(campaign: &Campaign, shard: Shard, kind: &'static str) -> FileTag {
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
        &tag(campaign, shard, "results"),
        rows,
    )?;
    let summary = summarise(campaign, shard, rows);
    write_summary(out, &summary)?;
    Ok(summary)
}

fn write_summary(out: &Path, summary: &Summary) -> Result<(), StoreError> {
    let path = out.join(SUMMARY);
    let mut text = serde_json::to_string_pretty(summary).map_err(|e| StoreError::Io {
        path: path.clone(),
        source: std::io::Error::other(e),
    })?;
    text.push('\n');
    let tmp = path.with_extension("json.tmp");
    std::fs::write(&tmp, text).map_err(io(&tmp))?;
    std::fs::rename(&tmp, &path).map_err(io(&path))?;
    Ok(())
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
        let (_, found) = read_rows(&results, campaign, Some(shard))?;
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
        let (_, found) = read_rows(&path, campaign, Some(shard))?;
        for r in found {
            let run = r.run;
            if rows.insert(run, r).is_some() {
                return Err(StoreError::Corrupt {
                    path: path.clone(),
                    why: format!("run {run} is also in an earlier part"),
                });
            }
        }
    }
    Ok((rows, next, false))
}

/// Runs (or resumes) a campaign's shard into `out`; sets nothing on `stop`, but
/// stops starting runs once it is set, writes what finished, and returns with
/// `interrupted`.
pub fn run_campaign(
    campaign: &Campaign,
    out: &Path,
    options: &RunOptions,
    progress: &dyn CampaignProgress,
    stop: &AtomicBool,
) -> Result<Outcome, CampaignError> {
    let shard = options.shard;
    std::fs::create_dir_all(out).map_err(io(out))?;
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
        progress.begin(total, total);
        // Rewrite the summary (it may be missing if a kill came between the two).
        let summary = summarise(campaign, shard, &rows);
        write_summary(out, &summary)?;
        remove_parts(out)?;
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
    progress.begin(total, resumed);
    let parts = out.join(PARTS);
    std::fs::create_dir_all(&parts).map_err(io(&parts))?;

    let cache = DesignCache::new();
    let (send, receive) = mpsc::channel::<RunRow>();
    let written = std::thread::scope(|scope| {
        let writer = scope.spawn(move || -> Result<Vec<RunRow>, StoreError> {
            let mut all = Vec::new();
            let mut buffer: Vec<RunRow> = Vec::new();
            let mut last = Instant::now();
            let flush = |buffer: &mut Vec<RunRow>, next_part: &mut u64| {
                if buffer.is_empty() {
                    return Ok(());
                }
                buffer.sort_by_key(|r| r.run);
                let path = parts.join(format!("part-{:06}.parquet", *next_part));
                write_rows(&path, campaign, &tag(campaign, shard, "part"), buffer)?;
                *next_part += 1;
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
                    flush(&mut buffer, &mut next_part)?;
                    all.append(&mut buffer);
                    last = Instant::now();
                }
            }
            flush(&mut buffer, &mut next_part)?;
            all.append(&mut buffer);
            Ok(all)
        });
        pending
            .par_iter()
            .with_max_len(1)
            .for_each_with(send, |send, &k| {
                if stop.load(Ordering::Relaxed) {
                    return;
                }
                // The writer only stops receiving on an error, which it reports.
                let _ = send.send(run_one(campaign, k, &cache));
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
        remove_parts(out)?;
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

fn remove_parts(out: &Path) -> Result<(), StoreError> {
    let parts = out.join(PARTS);
    if parts.exists() {
        std::fs::remove_dir_all(&parts).map_err(io(&parts))?;
    }
    Ok(())
}

/// Reads the complete results of a directory (`results.parquet`, any shard).
pub fn read_results(campaign: &Campaign, dir: &Path) -> Result<(FileTag, Vec<RunRow>), StoreError> {
    read_rows(&dir.join(RESULTS), campaign, None)
}

/// What a results directory holds, complete or not, without changing it.
#[derive(Debug, Clone)]
pub struct DirContents {
    /// Its shard.
    pub shard: Shard,
    /// Its rows, sorted by run.
    pub rows: Vec<RunRow>,
    /// Whether every run of the shard is done.
    pub complete: bool,
}

/// Reads a results directory of `campaign` (finished, or running, or interrupted),
/// read-only.
pub fn read_dir(campaign: &Campaign, dir: &Path) -> Result<DirContents, StoreError> {
    let results = dir.join(RESULTS);
    if results.exists() {
        let (tag, rows) = read_rows(&results, campaign, None)?;
        let complete = rows.len() as u64 == tag.shard.len(campaign.runs());
        return Ok(DirContents {
            shard: tag.shard,
            rows,
            complete,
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
        Some(p) => read_rows(&p, campaign, None)?.0.shard,
        None => Shard::WHOLE,
    };
    let (rows, _, _) = load_existing(campaign, dir, shard, &mut None)?;
    Ok(DirContents {
        shard,
        rows: rows.into_values().collect(),
        complete: false,
    })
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
            let parts = dir.join(PARTS).exists();
            return Err(CampaignError::Incomplete(format!(
                "`{}` has no {RESULTS}{}",
                dir.display(),
                if parts {
                    ": that shard is unfinished (run its command again to complete it)"
                } else {
                    ""
                }
            )));
        }
        let (_, found) = read_rows(&path, campaign, None)?;
        for r in found {
            let run = r.run;
            if rows.insert(run, r).is_some() {
                duplicates.push(run);
            }
        }
    }
    if !duplicates.is_empty() {
        duplicates.sort_unstable();
        return Err(CampaignError::Incomplete(format!(
            "{} run(s) appear in more than one shard, first {:?}",
            duplicates.len(),
            &duplicates[..duplicates.len().min(10)]
        )));
    }
    let missing: Vec<u64> = (0..campaign.runs())
        .filter(|k| !rows.contains_key(k))
        .collect();
    if !missing.is_empty() {
        return Err(CampaignError::Incomplete(format!(
            "{} of {} runs are missing, first {:?}",
            missing.len(),
            campaign.runs(),
            &missing[..missing.len().min(10)]
        )));
    }
    std::fs::create_dir_all(out).map_err(io(out))?;
    let rows: Vec<RunRow> = rows.into_values().collect();
    Ok(finish(campaign, out, Shard::WHOLE, &rows)?)
}
