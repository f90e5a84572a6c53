//! The runner of a [`Batch`]: its runs in parallel, streamed to disk as parts,
//! resumed from them, finished into `results.parquet`, and shards merged.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use rayon::prelude::*;

use super::batch::{Batch, BatchRow};
use super::store::{self, io, make_out_dir, read_rows};
use super::tags::{FileKind, FileTag, Shard, StoreError};
use super::{CampaignError, LOCK, PARTS, RESULTS};
use crate::scenario::DesignCache;

/// Receives progress (from any thread).
pub trait CampaignProgress<R = super::RunRow>: Sync {
    /// Before the first run: how many runs the shard has, how many were done
    /// already (resumed), and how many of those did not pass.
    fn begin(&self, total: u64, done: u64, failed: u64) {
        let _ = (total, done, failed);
    }
    /// After each run.
    fn finished(&self, row: &R) {
        let _ = row;
    }
}

/// Progress nobody watches.
pub struct Quiet;

impl<R> CampaignProgress<R> for Quiet {}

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

/// What running a batch's shard ended with.
#[derive(Debug, Clone)]
pub struct BatchOutcome<R> {
    /// The shard's rows so far, sorted by run.
    pub rows: Vec<R>,
    /// Runs found done on disk (resumed).
    pub resumed: u64,
    /// Whether some run of the shard has no row: the stop flag, `stop_after` or
    /// [`Batch::skip`] ended it early (then no `results.parquet` was written).
    pub interrupted: bool,
    /// What was cleaned up or noticed on the way (unfinished temporary files).
    pub notes: Vec<String>,
}

pub(super) fn tag<B: Batch>(batch: &B, shard: Shard, kind: FileKind) -> FileTag {
    FileTag {
        fingerprint: batch.fingerprint().to_owned(),
        runs: batch.runs(),
        shard,
        kind,
    }
}

/// Writes `results.parquet` and the summary of complete, sorted rows.
fn finish<B: Batch>(
    batch: &B,
    out: &Path,
    shard: Shard,
    rows: &[B::Row],
) -> Result<(), StoreError> {
    store::write_rows(
        &out.join(RESULTS),
        batch,
        &tag(batch, shard, FileKind::Results),
        rows,
    )?;
    batch.write_summary(out, shard, rows)
}

/// How many rows did not pass.
fn failed_count<'a, R: BatchRow + 'a>(rows: impl IntoIterator<Item = &'a R>) -> u64 {
    rows.into_iter().filter(|r| !r.passed()).count() as u64
}

/// What a results directory holds for a shard.
struct OnDisk<R> {
    /// The rows, by run.
    rows: BTreeMap<u64, R>,
    /// The number of the next part to write.
    next_part: u64,
    /// Whether they are the final results (`results.parquet`).
    complete: bool,
}

/// The rows already on disk in `out` for `shard`: the final results if complete,
/// else the parts. With `notes`, unfinished temporary parts are removed (and
/// noted).
fn load_existing<B: Batch>(
    batch: &B,
    out: &Path,
    shard: Shard,
    notes: &mut Option<&mut Vec<String>>,
) -> Result<OnDisk<B::Row>, StoreError> {
    let results = out.join(RESULTS);
    let mut rows = BTreeMap::new();
    if results.exists() {
        let (_, found) = read_rows(&results, batch, Some(shard), FileKind::Results)?;
        for r in found {
            if rows.insert(r.index(), r).is_some() {
                return Err(StoreError::Corrupt {
                    path: results.clone(),
                    why: "a run appears twice".into(),
                });
            }
        }
        return Ok(OnDisk {
            rows,
            next_part: 0,
            complete: true,
        });
    }
    let parts = out.join(PARTS);
    let mut next = 0;
    if !parts.exists() {
        return Ok(OnDisk {
            rows,
            next_part: next,
            complete: false,
        });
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
        let (_, found) = read_rows(&path, batch, Some(shard), FileKind::Part)?;
        for r in found {
            let run = r.index();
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
    Ok(OnDisk {
        rows,
        next_part: next,
        complete: false,
    })
}

/// Runs (or resumes) a batch's shard, into `out` if given (else in memory only:
/// nothing is read or written). Once `stop` returns true (a signal handler set a
/// flag, say) no new run starts; what finished is written and the outcome says
/// `interrupted`.
pub fn run_batch<B: Batch>(
    batch: &B,
    out: Option<&Path>,
    options: &RunOptions,
    progress: &dyn CampaignProgress<B::Row>,
    stop: &(dyn Fn() -> bool + Sync),
) -> Result<BatchOutcome<B::Row>, CampaignError> {
    let shard = options.shard;
    let total = shard.len(batch.runs());
    let mut notes = Vec::new();
    let _lock = match out {
        Some(out) => {
            make_out_dir(out)?;
            Some(DirLock::take(out)?)
        }
        None => None,
    };
    let OnDisk {
        rows: mut done,
        mut next_part,
        complete,
    } = match out {
        Some(out) => load_existing(batch, out, shard, &mut Some(&mut notes))?,
        None => OnDisk {
            rows: BTreeMap::new(),
            next_part: 0,
            complete: false,
        },
    };
    let resumed = done.len() as u64;
    done.values().for_each(|r| batch.seen(r));
    if let (true, Some(out)) = (complete, out) {
        if resumed != total {
            return Err(StoreError::Corrupt {
                path: out.join(RESULTS),
                why: format!("{resumed} runs, the shard has {total}"),
            }
            .into());
        }
        let rows: Vec<B::Row> = done.into_values().collect();
        progress.begin(total, total, failed_count(&rows));
        // Rewrite the summary (it may be missing if a kill came between the two).
        batch.write_summary(out, shard, &rows)?;
        remove_parts(out, &mut notes);
        return Ok(BatchOutcome {
            rows,
            resumed,
            interrupted: false,
            notes,
        });
    }
    let pending: Vec<u64> = (0..batch.runs())
        .filter(|&k| shard.contains(k) && !done.contains_key(&k))
        .collect();
    progress.begin(total, resumed, failed_count(done.values()));
    let parts = out.map(|out| out.join(PARTS));
    if let (Some(parts), Some(out)) = (&parts, out) {
        std::fs::create_dir_all(parts).map_err(io(parts))?;
        store::sync_dir(out);
    }

    let cache = DesignCache::new();
    // Set when the writer fails: no more runs start, since none could be saved.
    let failed = AtomicBool::new(false);
    let (send, receive) = mpsc::channel::<B::Row>();
    let written = std::thread::scope(|scope| {
        let failed = &failed;
        let writer = scope.spawn(move || -> Result<Vec<B::Row>, StoreError> {
            let mut all = Vec::new();
            let mut buffer: Vec<B::Row> = Vec::new();
            let mut last = Instant::now();
            let mut flush = |buffer: &mut Vec<B::Row>, all: &mut Vec<B::Row>| {
                if buffer.is_empty() {
                    return Ok(());
                }
                buffer.sort_by_key(BatchRow::index);
                if let Some(parts) = &parts {
                    let path = parts.join(format!("part-{next_part:06}.parquet"));
                    store::write_rows(&path, batch, &tag(batch, shard, FileKind::Part), buffer)
                        .inspect_err(|_| failed.store(true, Ordering::SeqCst))?;
                    next_part += 1;
                }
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
        let started = AtomicU64::new(0);
        pending
            .par_iter()
            .with_max_len(1)
            .for_each_with(send, |send, &k| {
                if stop() || failed.load(Ordering::Relaxed) || batch.skip(k) {
                    return;
                }
                let nth = started.fetch_add(1, Ordering::SeqCst);
                if options.stop_after.is_some_and(|most| nth >= most) {
                    return;
                }
                if options.hold_after.is_some_and(|most| nth >= most) {
                    while !stop() && !failed.load(Ordering::Relaxed) {
                        std::thread::sleep(Duration::from_millis(10));
                    }
                    return;
                }
                let row = run_guarded(batch, k, &cache);
                batch.seen(&row);
                if send.send(row).is_err() {
                    failed.store(true, Ordering::SeqCst);
                }
            });
        writer.join().expect("the results writer does not panic")
    })?;
    for r in written {
        done.insert(r.index(), r);
    }
    let rows: Vec<B::Row> = done.into_values().collect();
    let interrupted = (rows.len() as u64) < total;
    if let (false, Some(out)) = (interrupted, out) {
        finish(batch, out, shard, &rows)?;
        remove_parts(out, &mut notes);
    }
    Ok(BatchOutcome {
        rows,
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

/// [`Batch::run`], with a panic (a bug in Tether) recorded as the run's row.
fn run_guarded<B: Batch>(batch: &B, index: u64, cache: &DesignCache) -> B::Row {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| batch.run(index, cache)))
        .unwrap_or_else(|panic| {
            let what = panic
                .downcast_ref::<&str>()
                .map(|s| (*s).to_owned())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "a panic".to_owned());
            batch.error_row(
                index,
                format!("internal error, a bug in Tether (please report it with this run): {what}"),
            )
        })
}

/// Holds `DIR/.lock` exclusively while a batch or a merge writes into `DIR`.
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

/// What a results directory holds, complete or not, without changing it.
#[derive(Debug, Clone)]
pub struct DirContents<R> {
    /// Its shard.
    pub shard: Shard,
    /// Its rows, sorted by run (all of the shard's once every run is on disk, even
    /// before `results.parquet` is consolidated from the parts).
    pub rows: Vec<R>,
}

/// Reads a results directory of `batch` (finished, or running, or interrupted),
/// read-only.
pub fn read_batch_dir<B: Batch>(batch: &B, dir: &Path) -> Result<DirContents<B::Row>, StoreError> {
    let results = dir.join(RESULTS);
    if results.exists() {
        let (tag, rows) = read_rows(&results, batch, None, FileKind::Results)?;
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
        Some(p) => read_rows(&p, batch, None, FileKind::Part)?.0.shard,
        None => Shard::WHOLE,
    };
    let found = load_existing(batch, dir, shard, &mut None)?;
    Ok(DirContents {
        shard,
        rows: found.rows.into_values().collect(),
    })
}

fn same_dir(a: &Path, b: &Path) -> bool {
    match (std::fs::canonicalize(a), std::fs::canonicalize(b)) {
        (Ok(a), Ok(b)) => a == b,
        _ => a == b,
    }
}

/// Joins the complete results of shard directories into `out`, checking that every
/// run appears exactly once; the files written equal an unsharded run's, bit for
/// bit. Returns the rows, sorted by run.
pub fn merge_batch<B: Batch>(
    batch: &B,
    shards: &[PathBuf],
    out: &Path,
) -> Result<Vec<B::Row>, CampaignError> {
    let mut rows: BTreeMap<u64, B::Row> = BTreeMap::new();
    let mut duplicates = Vec::new();
    for dir in shards {
        let path = dir.join(RESULTS);
        if !path.exists() {
            return Err(CampaignError::ShardUnfinished {
                dir: dir.clone(),
                has_parts: dir.join(PARTS).exists(),
            });
        }
        let (_, found) = read_rows(&path, batch, None, FileKind::Results)?;
        for r in found {
            let run = r.index();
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
    for k in (0..batch.runs()).filter(|k| !rows.contains_key(k)) {
        missing += 1;
        if first_missing.len() < 10 {
            first_missing.push(k);
        }
    }
    if missing > 0 {
        return Err(CampaignError::MissingRuns {
            missing,
            planned: batch.runs(),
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
    // Only this batch's own results may be replaced (with the same bytes).
    let existing = out.join(RESULTS);
    if existing.exists() {
        read_rows(&existing, batch, Some(Shard::WHOLE), FileKind::Results)?;
    }
    let rows: Vec<B::Row> = rows.into_values().collect();
    finish(batch, out, Shard::WHOLE, &rows)?;
    Ok(rows)
}
