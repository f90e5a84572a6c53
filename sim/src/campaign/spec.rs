//! Campaign files: a base scenario, the fields that vary over a grid, and the
//! seeds of the runs.
//!
//! A run's index k counts through the grid in file order, the last `[[vary]]`
//! varying fastest, and through the replicates fastest of all:
//! k = ((i₀·n₁ + i₁)·n₂ + …)·replicates + replicate. Its seed is
//! `splitmix64(campaign seed ⊕ splitmix64(k))`, so every run can be re-run alone,
//! and its random draws (random start/goal layouts, `[perturb]`, random
//! disturbances) differ from every other run's.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::ScenarioError;
use crate::scenario::{DesignCache, Scenario, ScenarioFile};

/// The most runs a campaign may have (every row is held in memory at the end;
/// split bigger studies into several campaigns).
pub const MAX_RUNS: u64 = 10_000_000;

/// The version of the results' layout, part of every fingerprint.
const LAYOUT: u32 = 2;

/// A campaign file as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CampaignFile {
    /// A name.
    pub name: Option<String>,
    /// What it shows.
    pub description: Option<String>,
    /// The base scenario, relative to the campaign file.
    pub scenario: PathBuf,
    /// The campaign seed (default 0).
    #[serde(default)]
    pub seed: u64,
    /// Runs per grid point (default 1).
    #[serde(default = "one")]
    pub replicates: u64,
    /// Run starts that violate the guarantee's hypotheses anyway (default false:
    /// such runs are recorded as refused).
    #[serde(default)]
    pub force: bool,
    /// The grid, one axis per table.
    #[serde(default, rename = "vary")]
    pub axes: Vec<AxisFile>,
}

fn one() -> u64 {
    1
}

/// One axis of the grid.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AxisFile {
    /// A path into the scenario: table keys and array indices joined by dots, e.g.
    /// `radii.sensing`, `class.0.accel_bound`, `generator.count`, `controller`.
    pub field: String,
    /// The values it takes, as they would be written in the scenario.
    pub values: Vec<toml::Value>,
}

/// A validated campaign.
#[derive(Debug, Clone)]
pub struct Campaign {
    /// The file.
    pub file: CampaignFile,
    /// Where it was read from.
    pub path: PathBuf,
    base: toml::Value,
    runs: u64,
    fingerprint: String,
}

/// One run of a campaign.
#[derive(Debug, Clone)]
pub struct RunSpec {
    /// Its index.
    pub index: u64,
    /// Its seed (the scenario's `seed`).
    pub seed: u64,
    /// The replicate at its grid point.
    pub replicate: u64,
    /// Each axis's value, as TOML text.
    pub values: Vec<String>,
    /// The scenario it runs.
    pub scenario: Scenario,
}

/// SplitMix64's output function: a bijection of u64 that mixes every bit.
pub fn splitmix64(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// The FNV-1a hash (a fingerprint, not a cryptographic hash), fed in pieces.
#[derive(Debug, Clone, Copy)]
pub struct Fnv1a(u64);

impl Fnv1a {
    /// The hash of nothing.
    pub fn new() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }

    /// Feeds `bytes`.
    pub fn eat(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0 ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3);
        }
    }

    /// The hash of `bytes`.
    pub fn of(bytes: &[u8]) -> u64 {
        let mut h = Self::new();
        h.eat(bytes);
        h.0
    }

    /// The hash of what was fed.
    pub fn finish(self) -> u64 {
        self.0
    }
}

impl Default for Fnv1a {
    fn default() -> Self {
        Self::new()
    }
}

/// A field path's segments, indices normalised (`class.01` is `class.1`).
fn segments(path: &str) -> Vec<String> {
    path.split('.')
        .map(|s| s.parse::<usize>().map_or(s.to_owned(), |k| k.to_string()))
        .collect()
}

/// Sets `path` (dotted keys and indices) in `root` to `value`; missing table keys
/// are created, array indices must exist.
fn set_path(root: &mut toml::Value, path: &str, value: toml::Value) -> Result<(), String> {
    if path.split('.').any(str::is_empty) {
        return Err(format!("`{path}` has an empty segment"));
    }
    let mut at = root;
    let mut walked = String::new();
    for seg in path.split('.') {
        at = match at {
            toml::Value::Table(t) => t
                .entry(seg.to_string())
                .or_insert_with(|| toml::Value::Table(toml::Table::new())),
            toml::Value::Array(a) => {
                let k: usize = seg
                    .parse()
                    .map_err(|_| format!("`{walked}` is an array: `{seg}` must be an index"))?;
                let n = a.len();
                a.get_mut(k).ok_or_else(|| {
                    format!("`{walked}` has {n} entries, so index {k} does not exist")
                })?
            }
            _ => return Err(format!("`{walked}` is a value, not a table or an array")),
        };
        if !walked.is_empty() {
            walked.push('.');
        }
        walked.push_str(seg);
    }
    *at = value;
    Ok(())
}

/// A TOML value as one line of text (strings without quotes).
pub fn value_text(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

impl Campaign {
    /// Reads and validates a campaign file and its base scenario: every value of
    /// every axis must give a valid scenario on its own (built, with the base's
    /// seed), and a campaign without axes must have a base that builds.
    /// Combinations are checked when they run: an invalid one is a row with status
    /// `invalid` (or `refused`, when only the run's own draw cannot start).
    pub fn load(path: &Path) -> Result<Self, ScenarioError> {
        let text = tether_design::read_input(path).map_err(|error| ScenarioError::Read {
            path: path.to_owned(),
            error,
        })?;
        let file: CampaignFile = toml::from_str(&text).map_err(|e| ScenarioError::Parse {
            path: path.to_owned(),
            what: "campaign",
            message: e.to_string(),
        })?;
        let base_path = path.parent().unwrap_or(Path::new(".")).join(&file.scenario);
        let base_text =
            tether_design::read_input(&base_path).map_err(|error| ScenarioError::Read {
                path: base_path.clone(),
                error,
            })?;
        Self::new(file, path, &base_text, &base_path)
    }

    /// Validates a parsed campaign against its base scenario's text.
    pub fn new(
        file: CampaignFile,
        path: &Path,
        base_text: &str,
        base_path: &Path,
    ) -> Result<Self, ScenarioError> {
        let base: toml::Value = toml::from_str(base_text).map_err(|e| ScenarioError::Parse {
            path: base_path.to_owned(),
            what: "scenario",
            message: e.to_string(),
        })?;
        // The base must parse as a scenario by itself. Without axes every run is the
        // base with its own seed, so it must also build (an axis may instead set
        // what the base leaves invalid: each axis value is built below).
        let scenario = Scenario::from_toml_str(base_text, base_path)?;
        let cache = DesignCache::new();
        if file.axes.is_empty() {
            scenario.build_with(&cache).map_err(|e| {
                ScenarioError::invalid(
                    "scenario",
                    format!(
                        "the base scenario `{}` cannot run: {e}",
                        base_path.display()
                    ),
                )
            })?;
        }
        if let Some(name) = &file.name {
            tether_design::check_name("name", name)?;
        }
        if file.replicates == 0 {
            return Err(ScenarioError::invalid(
                "replicates",
                "must be at least 1 (runs per grid point)",
            ));
        }
        if file.replicates > MAX_RUNS {
            return Err(ScenarioError::invalid(
                "replicates",
                format!("at most {MAX_RUNS} runs in one campaign: split it into several"),
            ));
        }
        let mut runs = file.replicates;
        for (a, axis) in file.axes.iter().enumerate() {
            if axis.values.is_empty() {
                return Err(ScenarioError::invalid(
                    format!("vary[{a}].values"),
                    "needs at least one value",
                ));
            }
            if axis.field == "seed" {
                return Err(ScenarioError::invalid(
                    format!("vary[{a}].field"),
                    "the seed is set per run from the campaign seed; use `replicates`",
                ));
            }
            if axis.field == "name" {
                return Err(ScenarioError::invalid(
                    format!("vary[{a}].field"),
                    "each run is named after the campaign and its index",
                ));
            }
            let here = segments(&axis.field);
            if let Some(o) = file.axes[..a].iter().find(|o| {
                let there = segments(&o.field);
                here.starts_with(&there) || there.starts_with(&here)
            }) {
                return Err(ScenarioError::invalid(
                    format!("vary[{a}].field"),
                    format!(
                        "`{}` overlaps `{}`, which an earlier axis varies: one would override \
                         the other",
                        axis.field, o.field
                    ),
                ));
            }
            for (v, value) in axis.values.iter().enumerate() {
                let mut doc = base.clone();
                set_path(&mut doc, &axis.field, value.clone())
                    .and_then(|()| ScenarioFile::deserialize(doc).map_err(|e| e.to_string()))
                    .and_then(|file| {
                        Scenario { file }
                            .build_with(&cache)
                            .map(drop)
                            .map_err(|e| e.to_string())
                    })
                    .map_err(|e| {
                        ScenarioError::invalid(
                            format!("vary[{a}].values[{v}]"),
                            format!("setting `{}` = {}: {e}", axis.field, value_text(value)),
                        )
                    })?;
            }
            runs = runs
                .checked_mul(axis.values.len() as u64)
                .filter(|&n| n <= MAX_RUNS)
                .ok_or_else(|| {
                    ScenarioError::invalid("vary", format!("more than {MAX_RUNS} runs"))
                })?;
        }
        // The fingerprint covers what determines the results: Tether's version and
        // layout, the campaign as parsed (not its comments or description) and the
        // base scenario as parsed.
        let canonical = |what: &str, v: Result<String, toml::ser::Error>| {
            v.map_err(|e| ScenarioError::invalid(what, format!("cannot be fingerprinted: {e}")))
        };
        let mut described = file.clone();
        described.description = None;
        let text = format!(
            "tether {} layout {LAYOUT}\n{}\n{}",
            env!("CARGO_PKG_VERSION"),
            canonical("campaign", toml::to_string(&described))?,
            canonical("scenario", toml::to_string(&base))?
        );
        let fingerprint = format!("{:016x}", Fnv1a::of(text.as_bytes()));
        Ok(Self {
            file,
            path: path.to_owned(),
            base,
            runs,
            fingerprint,
        })
    }

    /// The campaign's name.
    pub fn name(&self) -> String {
        self.file.name.clone().unwrap_or_else(|| {
            self.path
                .file_stem()
                .map_or("campaign".to_owned(), |s| s.to_string_lossy().into_owned())
        })
    }

    /// How many runs.
    pub fn runs(&self) -> u64 {
        self.runs
    }

    /// A hash of everything that determines the results; results of another
    /// fingerprint are never mixed in.
    pub fn fingerprint(&self) -> &str {
        &self.fingerprint
    }

    /// The varying fields, in order.
    pub fn fields(&self) -> Vec<&str> {
        self.file.axes.iter().map(|a| a.field.as_str()).collect()
    }

    /// Whether every value of axis `a` is a number.
    pub fn axis_is_numeric(&self, a: usize) -> bool {
        self.file.axes[a]
            .values
            .iter()
            .all(|v| matches!(v, toml::Value::Integer(_) | toml::Value::Float(_)))
    }

    /// The seed of run `index`.
    pub fn seed(&self, index: u64) -> u64 {
        splitmix64(self.file.seed ^ splitmix64(index))
    }

    /// Run `index`'s replicate and the index of each axis's value.
    fn grid_point(&self, index: u64) -> (u64, Vec<usize>) {
        let replicate = index % self.file.replicates;
        let mut rest = index / self.file.replicates;
        let mut picks = vec![0; self.file.axes.len()];
        for (a, axis) in self.file.axes.iter().enumerate().rev() {
            let n = axis.values.len() as u64;
            picks[a] = (rest % n) as usize;
            rest /= n;
        }
        (replicate, picks)
    }

    /// Run `index`'s replicate at its grid point.
    pub fn replicate(&self, index: u64) -> u64 {
        index % self.file.replicates
    }

    /// Run `index`'s axis values.
    pub fn axis_values(&self, index: u64) -> Vec<&toml::Value> {
        let (_, picks) = self.grid_point(index);
        self.file
            .axes
            .iter()
            .zip(picks)
            .map(|(axis, v)| &axis.values[v])
            .collect()
    }

    /// Run `index`'s axis values, as TOML text.
    pub fn values(&self, index: u64) -> Vec<String> {
        self.axis_values(index)
            .into_iter()
            .map(value_text)
            .collect()
    }

    /// Run `index`: its grid point, seed and scenario.
    pub fn run(&self, index: u64) -> Result<RunSpec, ScenarioError> {
        if index >= self.runs {
            return Err(ScenarioError::invalid(
                "--run",
                format!(
                    "the campaign has {} runs, numbered 0 to {}",
                    self.runs,
                    self.runs - 1
                ),
            ));
        }
        let (replicate, picks) = self.grid_point(index);
        let mut doc = self.base.clone();
        for (axis, &v) in self.file.axes.iter().zip(&picks) {
            set_path(&mut doc, &axis.field, axis.values[v].clone())
                .map_err(|e| ScenarioError::invalid(&axis.field, e))?;
        }
        let seed = self.seed(index);
        // No path in the message: rows must not depend on how the file was named.
        let mut file = ScenarioFile::deserialize(doc)
            .map_err(|e| ScenarioError::invalid(format!("run {index}"), e.to_string()))?;
        file.seed = seed;
        file.name = Some(format!("{} run {index}", self.name()));
        Ok(RunSpec {
            index,
            seed,
            replicate,
            values: self.values(index),
            scenario: Scenario { file },
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const BASE: &str = r#"
duration = 1.0
[radii]
safety = 0.1
sensing = 1.1
epsilon = 0.2
[[class]]
name = "q"
accel_bound = 5.0
planner_speed = 0.5
alpha = 11.2
beta = 13.9
[[vehicle]]
start = [0.0, 0.0]
goal = [1.0, 0.0]
"#;

    fn campaign(extra: &str) -> Result<Campaign, ScenarioError> {
        let text = format!("scenario = \"base.toml\"\n{extra}");
        let file: CampaignFile = toml::from_str(&text).expect("campaign parses");
        Campaign::new(file, Path::new("c.toml"), BASE, Path::new("base.toml"))
    }

    #[test]
    fn runs_count_through_the_grid_with_the_last_axis_fastest() {
        let c = campaign(
            r#"
replicates = 2
[[vary]]
field = "radii.sensing"
values = [1.0, 2.0, 3.0]
[[vary]]
field = "class.0.accel_bound"
values = [4.0, 6.0]
"#,
        )
        .expect("valid");
        assert_eq!(c.runs(), 12);
        let mut seen = std::collections::BTreeSet::new();
        for k in 0..12 {
            let r = c.run(k).expect("run");
            let f = &r.scenario.file;
            let expect_r = [1.0, 2.0, 3.0][(k / 4) as usize];
            let expect_mu = [4.0, 6.0][((k / 2) % 2) as usize];
            assert_eq!(f.radii.sensing, crate::RadiusChoice::Value(expect_r));
            assert_eq!(f.classes[0].accel_bound, expect_mu);
            assert_eq!(r.replicate, k % 2);
            assert_eq!(f.seed, c.seed(k));
            assert!(seen.insert(f.seed), "seeds differ between runs");
        }
        assert!(c.run(12).is_err());
    }

    /// Asserts that the campaign `text` is refused (`why`), with a message naming `what`.
    fn assert_refused(text: &str, why: &str, what: &str) {
        let err = campaign(text).expect_err(why).to_string();
        assert!(err.contains(what), "{why}: {err}");
    }

    #[test]
    fn without_axes_the_base_itself_must_run() {
        // A sensing radius below the safety radius: every run would be invalid.
        let base = BASE.replace("sensing = 1.1", "sensing = 0.05");
        let file: CampaignFile =
            toml::from_str("scenario = \"base.toml\"\nreplicates = 3\n").expect("parses");
        let err = Campaign::new(file, Path::new("c.toml"), &base, Path::new("base.toml"))
            .expect_err("the base cannot run")
            .to_string();
        assert!(err.contains("invalid `scenario`"), "{err}");
        assert!(err.contains("radii.sensing"), "{err}");
        // With an axis that sets the radius, the same base is fine.
        let file: CampaignFile = toml::from_str(
            "scenario = \"base.toml\"\n[[vary]]\nfield = \"radii.sensing\"\nvalues = [1.1]\n",
        )
        .expect("parses");
        Campaign::new(file, Path::new("c.toml"), &base, Path::new("base.toml"))
            .expect("the axis makes every run valid");
    }

    #[test]
    fn a_malformed_campaign_file_is_called_a_campaign() {
        let dir = tempfile::tempdir().expect("tmp");
        let path = dir.path().join("c.toml");
        std::fs::write(&path, "scenario = \"base.toml\"\ncolour = 3\n").expect("write");
        let err = Campaign::load(&path)
            .expect_err("unknown field")
            .to_string();
        assert!(err.contains("is not a valid campaign"), "{err}");
        assert!(err.contains("colour"), "{err}");
    }

    #[test]
    fn bad_axes_name_the_value_at_fault() {
        assert_refused(
            "[[vary]]\nfield = \"radii.sensing\"\nvalues = [1.0, \"wide\"]\n",
            "a string is no radius",
            "vary[0].values[1]",
        );
        assert_refused(
            "[[vary]]\nfield = \"class.3.sigma\"\nvalues = [1.0]\n",
            "no class 3",
            "index 3 does not exist",
        );
        assert_refused("replicates = 0\n", "no runs", "replicates");
        assert_refused(
            "[[vary]]\nfield = \"seed\"\nvalues = [1]\n",
            "seed is per run",
            "replicates",
        );
        assert_refused(
            "[[vary]]\nfield = \"perturb\"\nvalues = [{}]\n\
             [[vary]]\nfield = \"perturb.start_jitter\"\nvalues = [0.1]\n",
            "overlapping axes",
            "overlaps",
        );
        assert_refused("replicates = 20000000\n", "too many runs", "at most");
    }

    #[test]
    fn the_fingerprint_follows_the_content() {
        let a = campaign("seed = 1\n").expect("valid");
        let b = campaign("seed = 2\n").expect("valid");
        let a2 = campaign("seed = 1 # a comment\ndescription = \"words\"\n").expect("valid");
        assert_ne!(a.fingerprint(), b.fingerprint());
        assert_eq!(a.fingerprint(), a2.fingerprint());
    }

    #[test]
    fn value_text_is_one_line() {
        assert_eq!(value_text(&toml::Value::Float(0.35)), "0.35");
        assert_eq!(
            value_text(&toml::Value::String("baseline".into())),
            "baseline"
        );
        let t: toml::Value = toml::from_str::<toml::Table>("v = { kind = \"a\", count = 3 }")
            .expect("table")["v"]
            .clone();
        let text = value_text(&t);
        assert!(!text.contains('\n') && text.contains("count = 3"), "{text}");
    }
}
