//! `tether verify search` (also `tether verify FILE --cases K`): a property-test
//! campaign against a certified team, with the worst ratio to every bound and the
//! shrunk counterexamples.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use anyhow::{Result, bail};
use clap::{Args, Subcommand};
use tether_design::significant;
use tether_sim::Scenario;
use tether_sim::campaign::Shard;
use tether_verify::search::{
    Limits, MIN_DURATION, Property, SUMMARY, Search, SearchOptions, SearchProgress, SearchSummary,
    Template, case_scenario, merge_search, run_search,
};

use crate::Outcome;
use crate::table::Table;

/// The long help of `tether verify search`.
pub const SEARCH_HELP: &str = "\
Draws K random cases from the template scenario (1 to N vehicles; random pairs, swaps, \
circles, crossing flows and dense clusters at exactly the least spacing Prop. 4 allows; \
initial speeds below v̄; goals, circles, lemniscates, waypoints and the tracker's aligned \
worst-case motion within v^d; no \
disturbance, wind, random draws, gusts, the adversary along q − p or the tracker's aligned \
worst case at a random peak time, inside Δ; 2-D and 3-D), runs each, and checks every guarantee: vehicle distance > r, virtual distance > \
r_p, ‖q − p‖ < ε (the radii's, Prop. 3's and the held peak certificate's, each \
separately), ‖q̇‖ ≤ v̄, ‖u‖ ≤ μ, Assumption IV.2, finite states. Case k is drawn from \
splitmix64(seed ^ splitmix64(k)): the same command gives the same cases and numbers on \
any thread count. The first failure of each property is shrunk (fewer vehicles, shorter, \
simpler trajectories, smaller disturbances) and, with --out, written as a scenario file \
`tether sim` replays, with its Rerun trace; `--case K --write FILE` writes any case's \
scenario.

Results (--out DIR), as a campaign's: one Parquet row per case (its seed, layout, \
vehicles, disturbance, and every property's ratio and verdict) in DIR/parts/*.parquet \
while running, then DIR/results.parquet, with DIR/summary.json. Interrupted (Ctrl-C, \
SIGTERM, kill -9, --stop-after), the same command resumes and skips the cases done; a \
damaged or foreign results file is reported, never reused. --shard K/N runs one slice; \
`tether verify search merge --out DIR SHARD_DIR...` joins the slices' results, checking \
that every case appears once, and shrinks as the unsharded search would: the same files.

Ctrl-C (or SIGTERM) stops the search: no new case starts, the partial summary is \
printed and, with --out, written (`interrupted` in summary.json, with the cases that ran), \
and it exits 130.

Exit codes: 0 no guarantee broke (the table says how close the cases came); 1 some \
guarantee broke (the counterexamples say which); 2 bad input; 130 interrupted.";

/// Arguments of `tether verify search`: a search, or its `merge`.
#[derive(Debug, Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct SearchCommandArgs {
    #[command(subcommand)]
    command: Option<SearchCommand>,
    #[command(flatten)]
    search: SearchArgs,
}

#[derive(Debug, Subcommand)]
enum SearchCommand {
    /// Join the results of a search's shards (each the --out of `tether verify search
    /// --shard K/N`), checking that every case appears exactly once, then shrink and
    /// write as the unsharded search would: the same files, bit for bit (the Rerun
    /// traces' ids excepted).
    Merge(MergeArgs),
}

#[derive(Debug, Args)]
struct MergeArgs {
    /// The merged results directory.
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// The shards' results directories (the search is read from the first one's
    /// summary.json; every shard's rows must be of that search).
    #[arg(required = true, value_name = "SHARD_DIR")]
    shards: Vec<PathBuf>,
    /// Worker threads for the shrinking (default: all cores). Results do not
    /// depend on it.
    #[arg(long, value_name = "T")]
    threads: Option<usize>,
    /// Print the summary as JSON instead of a table.
    #[arg(long)]
    json: bool,
}

/// Arguments of `tether verify search`.
#[derive(Debug, Args)]
pub struct SearchArgs {
    /// The template: a scenario file (as for `tether sim`) whose classes, radii,
    /// controller and control rate every case keeps, or a team file (as for
    /// `tether design --config`), run as `tether certify` runs it (its certified
    /// gains and radii, held at 1 kHz).
    #[arg(value_name = "TEMPLATE.toml", required = true)]
    pub file: Option<PathBuf>,
    /// How many cases.
    #[arg(long, value_name = "K", default_value_t = 100)]
    pub cases: u64,
    /// The search seed.
    #[arg(long, value_name = "S", default_value_t = 0)]
    pub seed: u64,
    /// The most vehicles in a case [default: the template's count].
    #[arg(long, value_name = "N")]
    pub max_vehicles: Option<usize>,
    /// The longest case, s (cases last 1 s to this).
    #[arg(long, value_name = "S", default_value_t = 15.0)]
    pub max_duration: f64,
    /// Draw only the template's dimension (default: 2-D and 3-D).
    #[arg(long)]
    pub same_dimension: bool,
    /// Stop at the first failing case (the lowest index that breaks anything).
    #[arg(long)]
    pub stop_at_first: bool,
    /// The most runs to shrink each counterexample (0: no shrinking).
    #[arg(long, value_name = "RUNS", default_value_t = 300)]
    pub shrink_budget: u64,
    /// Run only the K-th of N disjoint slices of the cases (k mod N = K − 1).
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long, value_name = "T")]
    pub threads: Option<usize>,
    /// The results directory (created if needed; resumed if it holds this search's
    /// rows): results.parquet (a row per case), summary.json, and the
    /// counterexamples' scenario files and Rerun traces (`.rrd`).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Start at most K cases now, then stop as Ctrl-C would (exit 130); the same
    /// command with the same --out resumes. For time-boxed batches.
    #[arg(long, value_name = "K", requires = "out")]
    pub stop_after: Option<u64>,
    /// With --write: the case whose scenario to write (nothing runs).
    #[arg(long, value_name = "K", requires = "write")]
    pub case: Option<u64>,
    /// Write case --case's scenario file here, for `tether sim`.
    #[arg(long, value_name = "FILE", requires = "case")]
    pub write: Option<PathBuf>,
    /// Print the summary as JSON instead of a table.
    #[arg(long)]
    pub json: bool,
    /// A test hook: start at most K cases, then wait for a signal.
    #[arg(long, value_name = "K", hide = true)]
    pub hold_after: Option<u64>,
}

/// A progress bar on a terminal's stderr; nothing otherwise.
struct Bar {
    bar: Option<indicatif::ProgressBar>,
    failed: AtomicU64,
    done: AtomicU64,
    /// `--hold-after K`: say so on stderr once K cases are done.
    hold_after: Option<u64>,
}

impl SearchProgress for Bar {
    fn begin(&self, total: u64) {
        if let Some(b) = &self.bar {
            b.set_length(total);
        }
    }

    fn resumed(&self, done: u64, broke: u64) {
        self.done.store(done, Ordering::SeqCst);
        self.failed.store(broke, Ordering::SeqCst);
        if let Some(b) = &self.bar {
            b.set_position(done);
            b.set_message(format!("{broke} failed, {done} resumed"));
        }
    }

    fn finished(&self, broke: bool) {
        let failed = self.failed.fetch_add(u64::from(broke), Ordering::Relaxed) + u64::from(broke);
        let done = self.done.fetch_add(1, Ordering::SeqCst) + 1;
        if self.hold_after == Some(done) {
            eprintln!("holding after {done} cases until a signal");
        }
        if let Some(b) = &self.bar {
            b.set_message(format!("{failed} failed"));
            b.inc(1);
        }
    }

    fn shrinking(&self, property: Property, index: u64) {
        if let Some(b) = &self.bar {
            b.set_message(format!("shrinking case {index} ({})", property.name()));
        }
    }

    fn stop_requested(&self) -> bool {
        crate::interrupt::STOP.load(Ordering::SeqCst)
    }
}

/// Runs `tether verify search` or its `merge`.
pub fn run_command(a: SearchCommandArgs) -> Result<Outcome> {
    match a.command {
        Some(SearchCommand::Merge(m)) => merge(m),
        None => run(a.search),
    }
}

fn progress_bar(hidden: bool, hold_after: Option<u64>) -> Bar {
    Bar {
        bar: (std::io::stderr().is_terminal() && !hidden).then(|| {
            let b = indicatif::ProgressBar::new(0);
            b.set_style(
                indicatif::ProgressStyle::with_template(
                    "{elapsed_precise} [{bar:30}] {pos}/{len} cases, {per_sec}, ETA {eta}, {msg}",
                )
                .expect("a valid template"),
            );
            b
        }),
        failed: AtomicU64::new(0),
        done: AtomicU64::new(0),
        hold_after,
    }
}

fn merge(m: MergeArgs) -> Result<Outcome> {
    crate::set_threads(m.threads)?;
    let bar = progress_bar(m.json, None);
    crate::interrupt::install("the shrinking in progress");
    let search = merge_search(&m.shards, &m.out, &bar)?;
    if let Some(b) = &bar.bar {
        b.finish_and_clear();
    }
    conclude(&search, m.json, Some(&m.out))
}

/// Prints a search's summary and gives its exit code.
fn conclude(search: &Search, json: bool, out: Option<&Path>) -> Result<Outcome> {
    let s = &search.summary;
    if json {
        println!("{}", serde_json::to_string_pretty(s)?);
    } else {
        print!("{}", render(s, out));
    }
    Ok(if s.interrupted {
        eprintln!(
            "interrupted after {} of {} cases; the summary{} is partial{}",
            s.ran + s.refused,
            s.planned,
            out.map_or(String::new(), |d| format!(
                " in `{}`",
                d.join(SUMMARY).display()
            )),
            if out.is_some() {
                " (the same command resumes)"
            } else {
                ""
            }
        );
        Outcome::Interrupted
    } else if s.broken() {
        Outcome::NotCertified
    } else {
        Outcome::Certified
    })
}

/// The control rate a team file's template runs at, Hz (`tether certify`'s default).
const TEAM_RATE: f64 = 1000.0;

/// The template of a search: a scenario file, or a team file (it has a top-level
/// `safety_radius`) as `tether certify` runs it: its campaign scenario at the
/// certified gains and radii, held at 1 kHz, named after the file.
fn load_template(file: &Path) -> Result<Scenario> {
    let text = std::fs::read_to_string(file)
        .map_err(|e| anyhow::anyhow!("cannot read `{}`: {e}", file.display()))?;
    let is_team =
        toml::from_str::<toml::Table>(&text).is_ok_and(|t| t.contains_key("safety_radius"));
    if !is_team {
        return Ok(Scenario::load(file)?);
    }
    let team = tether_design::Team::from_toml_str(&text, file)?;
    let template = tether_reports::team_template(&team, Some(TEAM_RATE)).map_err(|why| {
        anyhow::anyhow!(
            "`{}`: this team cannot be searched: {why} (give a scenario file as the template)",
            file.display()
        )
    })?;
    let mut scenario = Scenario::from_toml_str(&template.text, file)?;
    scenario.file.name = file.file_stem().map(|s| s.to_string_lossy().into_owned());
    Ok(scenario)
}

/// Runs `tether verify search`.
pub fn run(a: SearchArgs) -> Result<Outcome> {
    let Some(file) = a.file.clone() else {
        bail!("give the template scenario file: tether verify search SCENARIO.toml --cases K");
    };
    crate::set_threads(a.threads)?;
    if a.cases == 0 {
        bail!("invalid `--cases` = 0: give at least 1");
    }
    if !(a.max_duration.is_finite() && a.max_duration >= MIN_DURATION) {
        bail!(
            "invalid `--max-duration` = {}: give a number of seconds, at least {MIN_DURATION}",
            a.max_duration
        );
    }
    let shard = match &a.shard {
        Some(s) => Shard::parse(s).map_err(|e| anyhow::anyhow!("invalid `--shard`: {e}"))?,
        None => Shard::WHOLE,
    };
    let scenario = load_template(&file)?;
    let template = Template::new(&scenario, a.max_vehicles)?;
    let options = SearchOptions {
        cases: a.cases,
        seed: a.seed,
        shard,
        limits: Limits {
            max_duration: a.max_duration,
            both_dimensions: !a.same_dimension,
        },
        stop_at_first: a.stop_at_first,
        shrink_budget: a.shrink_budget,
        stop_after: a.stop_after,
        hold_after: a.hold_after,
        out: a.out.clone(),
    };
    if let (Some(k), Some(out)) = (a.case, &a.write) {
        if k >= a.cases {
            bail!(
                "invalid `--case` = {k}: the search has {} cases, numbered 0 to {}",
                a.cases,
                a.cases - 1
            );
        }
        let text = toml::to_string(&case_scenario(&template, &options, k))?;
        std::fs::write(out, text)
            .map_err(|e| anyhow::anyhow!("cannot write `{}`: {e}", out.display()))?;
        println!(
            "case {k} of seed {} written to `{}` (replay: tether sim {})",
            a.seed,
            out.display(),
            out.display()
        );
        return Ok(Outcome::Certified);
    }
    let bar = progress_bar(a.json, a.hold_after);
    // No new case starts, the running ones finish, the partial summary is
    // written and printed, and the search exits 130 (a second signal exits at
    // once: every results file on disk is complete at any instant).
    crate::interrupt::install("the cases in progress");
    let search = run_search(&template, &options, &bar)?;
    if let Some(b) = &bar.bar {
        b.finish_and_clear();
    }
    conclude(&search, a.json, a.out.as_deref())
}

fn ratio_text(p: Property, ratio: f64) -> String {
    match p {
        Property::VehicleDistance => format!("least distance {} r", significant(1.0 / ratio, 4)),
        Property::VirtualDistance => format!("least distance {} r_p", significant(1.0 / ratio, 4)),
        Property::ClockPause => format!("{ratio} periods"),
        Property::Finite => (if ratio > 0.0 { "not finite" } else { "finite" }).to_owned(),
        _ => format!("{} of the bound", significant(ratio, 4)),
    }
}

fn render(s: &SearchSummary, out: Option<&Path>) -> String {
    use std::fmt::Write as _;
    let mut o = String::new();
    let _ = writeln!(
        o,
        "search of `{}`: {} cases (seed {}, shard {}), up to {} vehicles; {}",
        s.template,
        s.planned,
        s.seed,
        s.shard,
        s.max_vehicles,
        if s.template_certified {
            "the template runs under the guarantee"
        } else {
            "the template runs OUTSIDE the guarantee"
        }
    );
    for why in &s.not_certified {
        let _ = writeln!(o, "  - {why}");
    }
    let _ = writeln!(
        o,
        "ran {} cases ({} refused by the hypotheses check), {} s simulated{}",
        s.ran,
        s.refused,
        significant(s.simulated_seconds, 6),
        if s.stopped_at_first {
            ", stopped at the first failure"
        } else {
            ""
        }
    );
    let _ = writeln!(o);
    let mut table = Table::with_header(&["property", "cases", "worst", "at case", "broken"]);
    for p in &s.properties {
        table.row(&[
            p.statement.to_owned(),
            p.cases.to_string(),
            p.worst_ratio
                .map_or("-".to_owned(), |r| ratio_text(p.property, r)),
            p.worst_case.map_or("-".to_owned(), |k| k.to_string()),
            p.broken.to_string(),
        ]);
    }
    o.push_str(&table.render());
    for c in &s.counterexamples {
        let _ = writeln!(
            o,
            "counterexample: {} broken first by case {} (seed {}); shrunk in {} runs{} to {} \
             vehicle(s), {} s{}",
            c.property.name(),
            c.case,
            c.seed,
            c.shrink_runs,
            if c.budget_exhausted {
                " (budget spent)"
            } else {
                ""
            },
            c.shrunk.vehicles.len(),
            significant(c.shrunk.duration, 4),
            match out {
                Some(dir) if s.mutant.is_none() => format!(
                    ": {} (trace: {})",
                    dir.join(&c.file).display(),
                    dir.join(&c.file).with_extension("rrd").display()
                ),
                Some(dir) => format!(": {}", dir.join(&c.file).display()),
                None => String::new(),
            }
        );
    }
    let _ = writeln!(
        o,
        "{}",
        if s.interrupted {
            format!(
                "result: INTERRUPTED after {} of {} cases ({} broke a guarantee): a partial \
                 search, its failures not all shrunk",
                s.ran + s.refused,
                s.planned,
                s.failures
            )
        } else if s.broken() {
            format!(
                "result: BROKEN: {} of {} cases broke a guarantee",
                s.failures, s.ran
            )
        } else {
            format!(
                "result: nothing broke in {} cases (a search, not a proof: the table is how close \
                 they came)",
                s.ran
            )
        }
    );
    o
}
