//! The search as a batch of the campaign runner (`tether_sim::campaign`): one
//! Parquet row per case, so a search runs in parallel, streams its rows to disk,
//! resumes after an interruption, shards and merges exactly as a campaign does.
//!
//! A row holds what a case was (its seed, dimension, vehicles, layout,
//! disturbance, duration) and what it measured: for each [`Property`] its ratio
//! and whether the case broke it (null where the property does not apply).

use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};

use proptest::strategy::SBoxedStrategy;
use tether_sim::DesignCache;
use tether_sim::campaign::{Batch, Cell, Column, Fnv1a, Shard, StoreError, write_json};

use super::case::{Case, case_strategy};
use super::case_row::{CaseRow, case_columns, row_from_cells};
use super::property::{CaseOutcome, evaluate};
use super::shrink::{case_seed, draw};
use super::spec::{SearchOptions, summarise};
use super::template::Template;

/// The version of the rows' layout, part of every search fingerprint.
const LAYOUT: u32 = 1;

/// A search's cases as a batch of the campaign runner.
pub(super) struct SearchBatch<'a> {
    template: &'a Template,
    options: &'a SearchOptions,
    strategy: SBoxedStrategy<Case>,
    fingerprint: String,
    /// The least index of a case that broke a property (`u64::MAX`: none yet).
    first_failure: AtomicU64,
}

impl<'a> SearchBatch<'a> {
    pub(super) fn new(template: &'a Template, options: &'a SearchOptions) -> Self {
        Self {
            template,
            options,
            strategy: case_strategy(template, &options.limits),
            fingerprint: fingerprint(template, options),
            first_failure: AtomicU64::new(u64::MAX),
        }
    }

    /// The case strategy.
    pub(super) fn strategy(&self) -> &SBoxedStrategy<Case> {
        &self.strategy
    }
}

/// A hash of what determines a search's rows: Tether's version and the rows'
/// layout, the template (its scenario, name, vehicle bound and any planted bug),
/// the seed, the case count and the limits. The shard, the shrinking and
/// `--stop-at-first` change which rows are kept or what follows them, not a row.
pub fn fingerprint(template: &Template, options: &SearchOptions) -> String {
    // A parsed scenario file always serialises (it was read from TOML).
    let scenario = toml::to_string(&template.file).expect("a scenario file serialises");
    let text = format!(
        "tether {} search layout {LAYOUT}\n{}\n{}\nvehicles {}\nmutant {:?}\nseed {}\ncases \
         {}\nlimits {}\n",
        env!("CARGO_PKG_VERSION"),
        scenario,
        template.name,
        template.max_vehicles,
        template.mutant,
        options.seed,
        options.cases,
        serde_json::to_string(&options.limits).expect("plain data serialises"),
    );
    format!("{:016x}", Fnv1a::of(text.as_bytes()))
}

impl Batch for SearchBatch<'_> {
    type Row = CaseRow;

    fn name(&self) -> String {
        format!("search of {}", self.template.name)
    }

    fn fingerprint(&self) -> &str {
        &self.fingerprint
    }

    fn runs(&self) -> u64 {
        self.options.cases
    }

    fn columns(&self) -> Vec<Column> {
        case_columns()
    }

    fn row_from_cells(&self, cells: Vec<Cell>) -> Option<CaseRow> {
        row_from_cells(cells)
    }

    fn run(&self, index: u64, cache: &DesignCache) -> CaseRow {
        let (template, seed) = (self.template, case_seed(self.options.seed, index));
        let case = draw(&self.strategy, self.options.seed, index);
        let file = case.scenario(template, &format!("{} case {index}", template.name));
        let outcome = evaluate(template, file, case.from_rest(), cache).unwrap_or_else(|e| {
            CaseOutcome::Error {
                reason: format!("its scenario could not be built: {e}"),
            }
        });
        CaseRow::new(index, seed, &case, outcome)
    }

    fn error_row(&self, index: u64, reason: String) -> CaseRow {
        CaseRow {
            case: index,
            seed: case_seed(self.options.seed, index),
            dimension: None,
            vehicles: None,
            layout: None,
            disturbance: None,
            duration: None,
            outcome: CaseOutcome::Error { reason },
        }
    }

    fn skip(&self, index: u64) -> bool {
        // With --stop-at-first a case past the least failing index need not run,
        // and every earlier one does: the same result on any thread count.
        self.options.stop_at_first && index > self.first_failure.load(Ordering::SeqCst)
    }

    fn seen(&self, row: &CaseRow) {
        if row.broke() {
            self.first_failure.fetch_min(row.case, Ordering::SeqCst);
        }
    }

    fn write_summary(&self, out: &Path, shard: Shard, rows: &[CaseRow]) -> Result<(), StoreError> {
        // The summary of the rows alone; the search rewrites it with its
        // counterexamples once they are shrunk.
        let mut options = self.options.clone();
        options.shard = shard;
        let summary = summarise(self.template, &options, &self.fingerprint, rows, false);
        write_json(&out.join(super::error::SUMMARY), &summary)
    }
}
