//! A saved search read back: the summary a search wrote (`summary.json`, or its
//! `--json`) holds the template scenario, the seed, the vehicle bound and the
//! limits, which is all that case k depends on; so any case can be drawn again and
//! run exactly as the search ran it (`tether sim --from-verify SUMMARY --case K`).

use std::path::{Path, PathBuf};

use serde::Deserialize;
use tether_sim::{Scenario, ScenarioFile};

use super::SearchError;
use super::case::Limits;
use super::driver::{SearchOptions, case_scenario};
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
    /// Read only to refuse a search with a planted bug (it is not in the file).
    mutant: Option<serde_json::Value>,
}

/// A saved search, ready to draw its cases again.
#[derive(Debug, Clone)]
pub struct SavedSearch {
    /// Where the summary was read from.
    pub path: PathBuf,
    /// The template, rebuilt from the scenario the summary holds.
    pub template: Template,
    /// The search's seed, case count and limits (the shard and the shrinking do not
    /// change a case).
    pub options: SearchOptions,
}

impl SavedSearch {
    /// Reads the summary at `path`.
    pub fn load(path: &Path) -> Result<Self, SearchError> {
        let text = std::fs::read_to_string(path).map_err(|e| SearchError::Summary {
            path: path.to_owned(),
            reason: e.to_string(),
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
        Ok(Self {
            path: path.to_owned(),
            template,
            options: SearchOptions {
                cases: saved.planned,
                seed: saved.seed,
                limits: saved.limits,
                ..SearchOptions::default()
            },
        })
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
