//! What the campaign runner runs: a [`Batch`] of independent, indexed runs, each
//! giving one [`BatchRow`]. A campaign is one (its runs are grid points and
//! replicates); the verify crate's property search is another (its runs are drawn
//! cases). Both get the same parallel, resumable, shardable runner, the same
//! Parquet results and the same checks on them.

use std::path::Path;

use super::columns::{Cell, Column};
use super::tags::{Shard, StoreError};
use crate::scenario::DesignCache;

/// One run's row.
pub trait BatchRow: Clone + Send + Sync {
    /// The run's index in its batch.
    fn index(&self) -> u64;
    /// Its cells, in the order of [`Batch::columns`].
    fn cells(&self) -> Vec<Cell>;
    /// Whether the run passed (counted as failed in progress otherwise).
    fn passed(&self) -> bool;
}

/// Independent runs numbered `0..runs()`, where run k depends only on the batch and
/// k (so a resumed or sharded batch gives the rows of an uninterrupted one).
pub trait Batch: Sync {
    /// A run's row.
    type Row: BatchRow;

    /// A name, for messages and the files' metadata.
    fn name(&self) -> String;

    /// A hash of everything that determines the rows: files of another
    /// fingerprint are never mixed in.
    fn fingerprint(&self) -> &str;

    /// How many runs.
    fn runs(&self) -> u64;

    /// The columns of its rows.
    fn columns(&self) -> Vec<Column>;

    /// The inverse of [`BatchRow::cells`]; `None` if the cells do not fit.
    fn row_from_cells(&self, cells: Vec<Cell>) -> Option<Self::Row>;

    /// Runs run `index`.
    fn run(&self, index: u64, cache: &DesignCache) -> Self::Row;

    /// The row of run `index` that hit an internal error (a panic, a bug).
    fn error_row(&self, index: u64, reason: String) -> Self::Row;

    /// Whether run `index` need not start, given the rows seen so far (a search
    /// that stops at its first failure skips every later case). Asked before each
    /// run starts; the default runs everything.
    fn skip(&self, index: u64) -> bool {
        let _ = index;
        false
    }

    /// Sees each row: the ones resumed from disk before any run starts, then each
    /// new one as it finishes (from any thread). The default ignores them.
    fn seen(&self, row: &Self::Row) {
        let _ = row;
    }

    /// Writes the summary of a complete shard's rows into `out` (once its
    /// `results.parquet` is written).
    fn write_summary(&self, out: &Path, shard: Shard, rows: &[Self::Row])
    -> Result<(), StoreError>;
}
