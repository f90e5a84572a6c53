//! A saved search read back: the summary a search wrote (`summary.json`, or its
//! `--json`) holds the template scenario, the seed, the vehicle bound and the
//! limits, which is all that case k depends on; so any case can be drawn again and
//! run exactly as the search ran it (`tether sim --from-verify SUMMARY --case K`).

use std::path::{Path, PathBuf};

use serde::Deserialize;
use tether_sim::{Scenario, ScenarioFile};

use super::case::Limits;
use super::case_row::CaseRow;
use super::error::SearchError;
use super::rows::{SearchBatch, fingerprint};
use super::spec::{SearchOptions, case_scenario};
use super::template::Template;

/// What a replay reads of a [`SearchSummary`](super::SearchSummary); the rest is
/// ignored.
#[derive(Deserialize)]
struct Saved {
    template: String,
    template_scenario: String,
    seed: u64,
    planned: u64,
    max_vehicles: usize,
    limits: Limits,
    /// Absent from summaries written before it was recorded: the default then.
    #[serde(default = "default_shrink_budget")]
    shrink_budget: u64,
    /// Read only to refuse a search with a planted bug (it is not in the file).
    mutant: Option<serde_json::Value>,
    /// The hash of what determines the search's cases, checked against the rest of
    /// the summary (an edited template or seed is refused).
    fingerprint: Option<String>,
}

fn default_shrink_budget() -> u64 {
    SearchOptions::default().shrink_budget
}

/// A saved search, ready to draw its cases again.
#[derive(Debug, Clone)]
pub struct SavedSearch {
    /// Where the summary was read from.
    pub path: PathBuf,
    /// The template, rebuilt from the scenario the summary holds.
    pub template: Template,
    /// The search's seed, case count, limits and shrink budget (the shard does not
    /// change a case).
    pub options: SearchOptions,
}

impl SavedSearch {
    /// Reads the summary at `path`.
    pub fn load(path: &Path) -> Result<Self, SearchError> {
        let bytes = std::fs::read(path).map_err(|e| SearchError::Summary {
            path: path.to_owned(),
            reason: e.to_string(),
        })?;
        let text = String::from_utf8(bytes).map_err(|_| SearchError::Summary {
            path: path.to_owned(),
            reason: "not the summary of a search (not even text); give the summary.json that \
                     `tether verify search --out DIR` wrote"
                .into(),
        })?;
        Self::parse(&text, path)
    }

    /// Parses a summary's JSON (`path` names it in errors): a file that is not a
    /// search summary, or one from a search with a planted bug, is an error.
    pub fn parse(text: &str, path: &Path) -> Result<Self, SearchError> {
        let bad = |reason: String| SearchError::Summary {
            path: path.to_owned(),
            reason,
        };
        let saved: Saved = serde_json::from_str(text).map_err(|e| {
            bad(format!(
                "not the summary of a search ({e}); give the summary.json that \
                 `tether verify search --out DIR` wrote, or its --json output"
            ))
        })?;
        if saved.mutant.is_some_and(|m| !m.is_null()) {
            return Err(bad(
                "a search with a planted bug (a mutant of the code, not of the file): \
                 its cases cannot be replayed from a file"
                    .into(),
            ));
        }
        let scenario = Scenario::from_toml_str(&saved.template_scenario, path)
            .map_err(|e| bad(format!("its template scenario does not parse: {e}")))?;
        let template = Template::new(&scenario, Some(saved.max_vehicles))?;
        if template.name != saved.template {
            return Err(bad(format!(
                "its template scenario is named `{}`, the summary says `{}`",
                template.name, saved.template
            )));
        }
        let options = SearchOptions {
            cases: saved.planned,
            seed: saved.seed,
            limits: saved.limits,
            shrink_budget: saved.shrink_budget,
            ..SearchOptions::default()
        };
        // The fingerprint covers the template scenario, the seed, the case count, the
        // vehicle bound, the limits and Tether's version: a summary whose fields
        // were edited (or that another Tether wrote) would replay another case.
        let derived = fingerprint(&template, &options);
        match saved.fingerprint {
            Some(f) if f == derived => {}
            Some(f) => {
                return Err(bad(format!(
                    "its `fingerprint` {f} does not match the search it describes ({derived}): \
                     the summary was edited, or written by another Tether than {}; run the \
                     search again with `tether verify search`",
                    env!("CARGO_PKG_VERSION")
                )));
            }
            None => {
                return Err(bad("it has no `fingerprint`: give the summary.json that \
                     `tether verify search --out DIR` wrote, or its --json output"
                    .into()));
            }
        }
        Ok(Self {
            path: path.to_owned(),
            template,
            options,
        })
    }

    /// The rows this search wrote into `dir` (its `results.parquet`, or its parts
    /// while it runs or once interrupted), sorted by case, each file checked
    /// against the search's fingerprint.
    pub fn rows(&self, dir: &Path) -> Result<Vec<CaseRow>, SearchError> {
        let batch = SearchBatch::new(&self.template, &self.options);
        tether_sim::campaign::read_batch_dir(&batch, dir)
            .map(|c| c.rows)
            .map_err(|e| SearchError::Store(Box::new(e.into())))
    }

    /// The scenario file of case `index`, exactly as the search ran it; an index
    /// past the search's cases is an error naming `--case`.
    pub fn case(&self, index: u64) -> Result<ScenarioFile, SearchError> {
        let n = self.options.cases;
        if index >= n {
            return Err(SearchError::invalid(
                "--case",
                format!(
                    "{index} is past the search's cases: `{}` has {n}, numbered 0 to {}",
                    self.path.display(),
                    n.saturating_sub(1)
                ),
            ));
        }
        Ok(case_scenario(&self.template, &self.options, index))
    }
}
