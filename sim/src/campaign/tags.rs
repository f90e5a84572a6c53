//! What a results file is ([`FileTag`], [`FileKind`], [`Shard`]) and what can go
//! wrong reading or writing one ([`StoreError`]): shared by the batch, the codec
//! and the store.

use std::path::{Path, PathBuf};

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
