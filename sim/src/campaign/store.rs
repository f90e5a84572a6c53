//! Results on disk: Parquet files of rows (their bytes are `parquet_codec`'s),
//! written atomically and read back with every check that lets a resumed campaign
//! trust them.
//!
//! A file carries, in its key-value metadata, the campaign's fingerprint, its run
//! count, the shard, what the file is (a part of a running campaign or the final
//! results), its row count and a hash of its rows. Reading checks all of them: a
//! truncated file fails at its footer, a damaged one at its pages or at the hash.

use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};

use super::batch::Batch;
use super::parquet_codec::{decode, encode};

/// What a results file is.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FileTag {
    /// The campaign's fingerprint.
    pub fingerprint: String,
    /// The campaign's run count.
    pub runs: u64,
    /// The shard, `K/N` (1-based).
    pub shard: Shard,
    /// What the file is.
    pub kind: FileKind,
}

/// What a results file is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FileKind {
    /// Rows of a running campaign (`parts/part-NNNNNN.parquet`).
    Part,
    /// Every row of a finished shard (`results.parquet`).
    Results,
}

impl FileKind {
    /// Its name in the file's metadata.
    pub fn name(self) -> &'static str {
        match self {
            Self::Part => "part",
            Self::Results => "results",
        }
    }
}

/// The K-th of N disjoint slices of a campaign: runs with index ≡ K − 1 (mod N).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// K, from 1.
    pub index: u64,
    /// N.
    pub count: u64,
}

impl Shard {
    /// The whole campaign.
    pub const WHOLE: Self = Self { index: 1, count: 1 };

    /// Parses `K/N`.
    pub fn parse(s: &str) -> Result<Self, String> {
        let (k, n) = s
            .split_once('/')
            .ok_or_else(|| format!("`{s}` is not K/N (e.g. 3/8)"))?;
        let k: u64 = k
            .trim()
            .parse()
            .map_err(|_| format!("`{k}` in `{s}` is not a whole number"))?;
        let n: u64 = n
            .trim()
            .parse()
            .map_err(|_| format!("`{n}` in `{s}` is not a whole number"))?;
        if n == 0 || k == 0 || k > n {
            return Err(format!(
                "`{s}`: shards are numbered 1 to N, with N ≥ 1 (a Kubernetes index i is shard i+1)"
            ));
        }
        Ok(Self { index: k, count: n })
    }

    /// Whether run `run` belongs to this shard.
    pub fn contains(&self, run: u64) -> bool {
        run % self.count == self.index - 1
    }

    /// How many of `runs` runs it holds.
    pub fn len(&self, runs: u64) -> u64 {
        let first = self.index - 1;
        if runs <= first {
            0
        } else {
            (runs - first).div_ceil(self.count)
        }
    }

    /// Whether it holds no run of `runs`.
    pub fn is_empty(&self, runs: u64) -> bool {
        self.len(runs) == 0
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// Why a results file cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    /// I/O.
    #[error("`{path}`: {error}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error: in the message, not `source()`, so that a printed chain
        /// shows it once.
        error: std::io::Error,
    },
    /// Not readable as what Tether writes.
    #[error(
        "`{path}` is corrupt or truncated ({why}); Tether never reuses it: delete it to re-run \
         its runs, or restore it from a copy"
    )]
    Corrupt {
        /// The file.
        path: PathBuf,
        /// What failed.
        why: String,
    },
    /// A part repeats runs of another (a copied part, say).
    #[error(
        "`{path}` repeats run {run} of `{earlier}`, a duplicate (a copied part?); delete the \
         copy to resume"
    )]
    Duplicate {
        /// The later part.
        path: PathBuf,
        /// The part that holds the run first.
        earlier: PathBuf,
        /// The repeated run.
        run: u64,
    },
    /// The results directory names something that is not a directory.
    #[error("`{path}` is not a directory ({what}): name a folder for --out")]
    NotADirectory {
        /// The path given.
        path: PathBuf,
        /// What it is instead.
        what: &'static str,
    },
    /// Another process is writing into the directory.
    #[error(
        "`{path}` is in use by another tether campaign or merge (it holds the lock `.lock`); \
         wait for it, or use another --out directory"
    )]
    Busy {
        /// The directory.
        path: PathBuf,
    },
    /// Readable, but of another campaign or shard.
    #[error("`{path}` belongs to {found}, not to {expected}; use another --out directory")]
    Foreign {
        /// The file.
        path: PathBuf,
        /// What it is.
        found: String,
        /// What was expected.
        expected: String,
    },
}

pub(super) fn corrupt(path: &Path, why: impl std::fmt::Display) -> StoreError {
    StoreError::Corrupt {
        path: path.to_owned(),
        why: why.to_string(),
    }
}

/// Writes `rows` to `path` atomically: to a temporary file in the same directory,
/// flushed to disk, then renamed over `path`.
pub fn write_rows<B: Batch>(
    path: &Path,
    batch: &B,
    tag: &FileTag,
    rows: &[B::Row],
) -> Result<(), StoreError> {
    let bytes = encode(batch, tag, rows).map_err(|e| {
        io(path)(std::io::Error::other(format!(
            "cannot encode the results: {e}"
        )))
    })?;
    write_atomically(path, &bytes)
}

/// Writes `bytes` to `path` atomically: to `path` + `.tmp`, flushed to disk, renamed
/// over `path`, and the directory synced.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), StoreError> {
    let io = io(path);
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = PathBuf::from(tmp);
    let mut f = File::create(&tmp).map_err(io)?;
    f.write_all(bytes).map_err(io)?;
    f.sync_all().map_err(io)?;
    drop(f);
    std::fs::rename(&tmp, path).map_err(io)?;
    // Make the rename itself durable.
    if let Some(dir) = path.parent() {
        sync_dir(dir);
    }
    Ok(())
}

/// An I/O error at `path`.
pub(crate) fn io(path: &Path) -> impl Fn(std::io::Error) -> StoreError + Copy + '_ {
    move |error| StoreError::Io {
        path: path.to_owned(),
        error,
    }
}

/// Creates the results directory `out` (and its parents), refusing a path that
/// names a file or a dangling link (which `create_dir_all` would report only as
/// "File exists").
pub(crate) fn make_out_dir(out: &Path) -> Result<(), StoreError> {
    if let Ok(meta) = std::fs::symlink_metadata(out)
        && !std::fs::metadata(out).is_ok_and(|m| m.is_dir())
    {
        let what = if meta.file_type().is_symlink() {
            "a link to nothing, or to something other than a folder"
        } else {
            "a file"
        };
        return Err(StoreError::NotADirectory {
            path: out.to_owned(),
            what,
        });
    }
    std::fs::create_dir_all(out).map_err(io(out))
}

/// Makes a directory's entries durable (best effort: not every platform allows it).
pub(crate) fn sync_dir(dir: &Path) {
    if let Ok(d) = File::open(dir) {
        let _ = d.sync_all();
    }
}

/// Reads a file Tether wrote, checks it against the batch, the `expected` shard
/// (if given) and its kind (`part` or `results`), and returns its tag and rows.
///
/// The bytes before the footer are checked against their hash before any page is
/// decoded; should the Parquet decoder still panic on damaged input (a damaged
/// footer can make it), the panic is reported as a corrupt file, and prints nothing.
pub fn read_rows<B: Batch>(
    path: &Path,
    batch: &B,
    expected: Option<Shard>,
    kind: FileKind,
) -> Result<(FileTag, Vec<B::Row>), StoreError> {
    let bytes = std::fs::read(path).map_err(io(path))?;
    let decoded = quietly(|| decode(path, bytes, batch, expected));
    if let Ok(Ok((tag, _))) = &decoded
        && tag.kind != kind
    {
        return Err(corrupt(
            path,
            format!(
                "a `{}` file where a `{}` file belongs",
                tag.kind.name(),
                kind.name()
            ),
        ));
    }
    decoded.unwrap_or_else(|_| Err(corrupt(path, "the Parquet decoder failed on it")))
}

thread_local! {
    /// Whether a panic on this thread is caught and reported by [`quietly`].
    static QUIET: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// Runs `f`, catching a panic, which then prints nothing: the caller reports it (a
/// damaged file that the Parquet decoder chokes on is an error to report, not a
/// crash to show). The process's panic hook is wrapped once, to stay silent while
/// this thread is in here and to do what it did before everywhere else.
fn quietly<R>(f: impl FnOnce() -> R) -> std::thread::Result<R> {
    static WRAP: std::sync::Once = std::sync::Once::new();
    WRAP.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if !QUIET.with(std::cell::Cell::get) {
                previous(info);
            }
        }));
    });
    let was = QUIET.with(|q| q.replace(true));
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(f));
    QUIET.with(|q| q.set(was));
    result
}
