//! `tether campaign`: run a campaign (in parallel, resumably, one shard of it) and
//! merge shards.

use std::io::IsTerminal;
use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};

use anyhow::{Result, bail};
use clap::{Args, Subcommand};
use tether_sim::campaign::{
    self, Campaign, CampaignProgress, Cell, Extreme, RunOptions, RunRow, Shard, Status, Summary,
};

use crate::Outcome;
use crate::flags::RrdHow;
use crate::table::{Table, num};
use tether_verify::rrd::{check_output_dir, check_output_path, record_campaign_run};

/// Arguments of `tether campaign`.
#[derive(Debug, Args)]
#[command(
    args_conflicts_with_subcommands = true,
    subcommand_negates_reqs = true,
    after_long_help = "\
A campaign file names a base scenario, the fields that vary ([[vary]] tables: a field path
such as radii.sensing or class.0.accel_bound, and its values), `replicates` per grid point
and a `seed`. Run k's seed is splitmix64(seed ^ splitmix64(k)); `tether sim --from-campaign
FILE --run K` re-runs any run alone. Shipped campaigns are in campaigns/.

Results: DIR/parts/*.parquet while running (one file at most every second), then
DIR/results.parquet (one row per run, every metric) and DIR/summary.json. Interrupted
(Ctrl-C, kill, even kill -9), the same command resumes and skips finished runs; a
damaged or foreign results file is reported, never reused.

Exit codes: 0 every run passed (or --exit-zero and the campaign is complete); 1 some run
failed or was refused (the summary says which); 2 bad input, an invalid run or unusable
results (or another tether writing into DIR); 130 interrupted (run again to resume).
As for `tether sim`, a run passes on its outcome; the summary counts the runs that ran
outside the guarantee. `campaign show` of an unfinished DIR exits 1 (no verdict yet)."
)]
pub struct CampaignArgs {
    #[command(subcommand)]
    command: Option<CampaignCommand>,
    #[command(flatten)]
    run: RunArgs,
}

#[derive(Debug, Subcommand)]
enum CampaignCommand {
    /// Join the results of shard directories into one, checking that every run
    /// appears exactly once; the files equal those of an unsharded run, bit for bit.
    Merge(MergeArgs),
    /// Show a results directory (finished or not): its summary, or one run's row.
    /// Read-only.
    Show(ShowArgs),
}

#[derive(Debug, Args)]
struct ShowArgs {
    /// The campaign file.
    file: PathBuf,
    /// The results directory.
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// Show this run's row (every column) instead of the summary.
    #[arg(long, value_name = "K")]
    run: Option<u64>,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
    /// Re-run that run (with --run) and write its Rerun recording to this file.
    #[arg(long, value_name = "FILE.rrd", requires = "run")]
    rrd: Option<PathBuf>,
    #[command(flatten)]
    rrd_how: RrdHow,
}

#[derive(Debug, Args)]
struct RunArgs {
    /// The campaign file (TOML).
    #[arg(required = true)]
    file: Option<PathBuf>,
    /// The results directory (created if needed; resumed if it holds results).
    #[arg(long, value_name = "DIR", required = true)]
    out: Option<PathBuf>,
    /// Run only the K-th of N disjoint slices (runs k with k mod N = K − 1); K from 1.
    #[arg(long, value_name = "K/N")]
    shard: Option<String>,
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long, value_name = "T")]
    threads: Option<usize>,
    /// Print the summary as JSON instead of a table.
    #[arg(long)]
    json: bool,
    /// Exit 0 once the campaign is complete even if some runs failed or were refused
    /// (for batch schedulers, whose dependent jobs wait for success); bad input,
    /// invalid runs and unusable results still exit 2.
    #[arg(long)]
    exit_zero: bool,
    /// Start at most K runs now, then stop as Ctrl-C would (exit 130); the same
    /// command resumes. For time-boxed batches.
    #[arg(long, value_name = "K")]
    stop_after: Option<u64>,
    /// A test hook: start at most K runs, then wait for a signal.
    #[arg(long, value_name = "K", hide = true)]
    hold_after: Option<u64>,
    /// Once the campaign is done, re-run the K runs with the least vehicle distance
    /// (exact: a run depends only on the campaign and its index) and write their
    /// Rerun recordings to --rrd-dir, as `run-<index>.rrd`.
    #[arg(long, value_name = "K", requires = "rrd_dir")]
    rrd_worst: Option<u64>,
    /// The folder for the --rrd-worst recordings (checked before the campaign starts).
    #[arg(long, value_name = "DIR", requires = "rrd_worst")]
    rrd_dir: Option<PathBuf>,
    #[command(flatten)]
    rrd_how: RrdHow,
}

#[derive(Debug, Args)]
struct MergeArgs {
    /// The campaign file the shards ran.
    file: PathBuf,
    /// The merged results directory.
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// The shards' results directories.
    #[arg(required = true, value_name = "SHARD_DIR")]
    shards: Vec<PathBuf>,
    /// Print the summary as JSON instead of a table.
    #[arg(long)]
    json: bool,
    /// Exit 0 once merged even if some runs failed (as `tether campaign --exit-zero`).
    #[arg(long)]
    exit_zero: bool,
}

/// Runs `tether campaign`.
pub fn run(a: CampaignArgs) -> Result<Outcome> {
    match a.command {
        Some(CampaignCommand::Merge(m)) => merge(m),
        Some(CampaignCommand::Show(s)) => show(s),
        None => run_campaign(a.run),
    }
}

/// The progress bar on a terminal; otherwise a line every 10 % (for batch logs).
struct Bar {
    bar: indicatif::ProgressBar,
    terminal: bool,
    total: AtomicU64,
    done: AtomicU64,
    failures: AtomicU64,
}

impl Bar {
    fn new() -> Self {
        let bar =
            indicatif::ProgressBar::with_draw_target(None, indicatif::ProgressDrawTarget::stderr());
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "{elapsed_precise} [{bar:30}] {pos}/{len} runs, {per_sec}, ETA {eta}, {msg}",
            )
            .expect("a valid template"),
        );
        Self {
            bar,
            terminal: std::io::stderr().is_terminal(),
            total: AtomicU64::new(0),
            done: AtomicU64::new(0),
            failures: AtomicU64::new(0),
        }
    }
}

impl CampaignProgress for Bar {
    fn begin(&self, total: u64, done: u64, failed: u64) {
        self.total.store(total, Ordering::Relaxed);
        self.done.store(done, Ordering::Relaxed);
        self.failures.store(failed, Ordering::Relaxed);
        self.bar.set_length(total);
        self.bar.set_position(done);
        self.bar.reset_eta();
        self.bar.set_message(format!("{failed} failed"));
        if done > 0 {
            eprintln!("resuming: {done} of {total} runs already done");
        }
    }

    fn finished(&self, row: &RunRow) {
        let failed = if row.status == Status::Passed {
            self.failures.load(Ordering::Relaxed)
        } else {
            self.failures.fetch_add(1, Ordering::Relaxed) + 1
        };
        let done = self.done.fetch_add(1, Ordering::Relaxed) + 1;
        self.bar.set_message(format!("{failed} failed"));
        self.bar.inc(1);
        let total = self.total.load(Ordering::Relaxed).max(1);
        if !self.terminal && (done * 10 / total) > ((done - 1) * 10 / total) {
            eprintln!(
                "campaign: {done}/{total} runs ({}%), {failed} failed, {:.1} runs/s",
                done * 100 / total,
                self.bar.per_sec()
            );
        }
    }
}

/// Refuses a results folder that would mix a campaign's files with others': the
/// file system's root, or the folder that holds the campaign file itself.
fn refuse_shared_out(out: &std::path::Path, campaign_file: &std::path::Path) -> Result<()> {
    let canonical = |p: &std::path::Path| std::fs::canonicalize(p).ok();
    let Some(dir) = canonical(out) else {
        return Ok(()); // not there yet: a new folder
    };
    if dir.parent().is_none() {
        bail!(
            "invalid `--out` = `{}`: the file system's root; name a new folder for the results",
            out.display()
        );
    }
    let home = campaign_file.parent().and_then(|p| {
        canonical(if p.as_os_str().is_empty() {
            std::path::Path::new(".")
        } else {
            p
        })
    });
    if home.as_deref() == Some(dir.as_path()) {
        bail!(
            "invalid `--out` = `{}`: the folder of the campaign file itself; the results \
             (parts/, results.parquet, summary.json) need a folder of their own, such as `{}`",
            out.display(),
            out.join("results").display()
        );
    }
    Ok(())
}

fn run_campaign(a: RunArgs) -> Result<Outcome> {
    let (Some(file), Some(out)) = (a.file, a.out) else {
        bail!("give the campaign file and --out DIR");
    };
    crate::set_threads(a.threads)?;
    let shard = match &a.shard {
        Some(s) => Shard::parse(s).map_err(|e| anyhow::anyhow!("invalid `--shard`: {e}"))?,
        None => Shard::WHOLE,
    };
    let campaign = Campaign::load(&file)?;
    refuse_shared_out(&out, &file)?;
    // The recordings' folder is checked before any run starts.
    let rrd_options = a.rrd_how.options()?;
    if let Some(dir) = &a.rrd_dir {
        check_output_dir(dir)?;
    }
    if !a.json {
        println!(
            "Campaign `{}` ({}): {} runs{}, results in `{}`",
            campaign.name(),
            campaign.fingerprint(),
            campaign.runs(),
            if shard == Shard::WHOLE {
                String::new()
            } else {
                format!(", shard {shard} of {} runs", shard.len(campaign.runs()))
            },
            out.display()
        );
    }
    // No new runs start, finished ones are written; every file on disk is
    // complete at any instant, so a second signal may exit at once.
    crate::interrupt::install("the runs in progress");
    let bar = Bar::new();
    let outcome = campaign::run_campaign(
        &campaign,
        &out,
        &RunOptions {
            shard,
            stop_after: a.stop_after,
            hold_after: a.hold_after,
            ..RunOptions::default()
        },
        &bar,
        &crate::interrupt::STOP,
    )?;
    bar.bar.finish_and_clear();
    for note in &outcome.notes {
        eprintln!("note: {note}");
    }
    if outcome.interrupted {
        eprintln!(
            "interrupted after {} of {} runs; the same command resumes",
            outcome.rows.len(),
            shard.len(campaign.runs())
        );
        return Ok(Outcome::Interrupted);
    }
    // The results are on disk and the summary printed before any recording.
    let verdict = report(&outcome.summary, a.json, &out, a.exit_zero);
    if let (Some(k), Some(dir)) = (a.rrd_worst, &a.rrd_dir) {
        record_worst(&campaign, &outcome.rows, k, dir, &rrd_options, a.json)?;
    }
    verdict
}

/// Records the `k` runs of `rows` with the least vehicle distance (ties by index)
/// in `dir`, checking that each re-run reproduces its row's least distance.
fn record_worst(
    campaign: &Campaign,
    rows: &[RunRow],
    k: u64,
    dir: &std::path::Path,
    options: &tether_verify::rrd::RrdOptions,
    json: bool,
) -> Result<()> {
    let mut ranked: Vec<(f64, u64)> = rows
        .iter()
        .filter_map(|r| r.min_vehicle_distance.map(|d| (d, r.run)))
        .collect();
    ranked.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    let say = |line: String| {
        if json {
            eprintln!("{line}");
        } else {
            println!("{line}");
        }
    };
    for &(least, run) in ranked.iter().take(k.min(usize::MAX as u64) as usize) {
        let path = dir.join(format!("run-{run}.rrd"));
        let recorded = record_campaign_run(campaign, run, &path, options)?;
        let again = recorded.report.min_vehicle_distance.map(|p| p.distance);
        if again != Some(least) {
            bail!(
                "internal error: run {run} re-ran to a least distance of {again:?} m, not its \
                 row's {least} m"
            );
        }
        say(format!(
            "recording: run {run} (least vehicle distance {} m): {}",
            num(least, 7),
            recorded.recording.describe()
        ));
    }
    if (ranked.len() as u64) < k {
        say(format!(
            "recordings: {} of the {k} asked for (only {} runs had two vehicles within R)",
            ranked.len().min(k as usize),
            ranked.len()
        ));
    }
    Ok(())
}

fn merge(m: MergeArgs) -> Result<Outcome> {
    let campaign = Campaign::load(&m.file)?;
    let summary = campaign::merge(&campaign, &m.shards, &m.out)?;
    report(&summary, m.json, &m.out, m.exit_zero)
}

fn show(a: ShowArgs) -> Result<Outcome> {
    let campaign = Campaign::load(&a.file)?;
    let rrd_options = a.rrd_how.options()?;
    if let Some(path) = &a.rrd {
        check_output_path(path)?;
    }
    if !a.out.join(campaign::RESULTS).exists() && !a.out.join(campaign::PARTS).exists() {
        bail!(
            "`{}` holds no results (no {} and no {}/): run `tether campaign {} --out {}` first",
            a.out.display(),
            campaign::RESULTS,
            campaign::PARTS,
            a.file.display(),
            a.out.display()
        );
    }
    let contents = campaign::read_dir(&campaign, &a.out)?;
    let Some(k) = a.run else {
        // An unfinished folder is summarised as far as it goes and exits 1: its
        // verdict is not in yet (`planned` > `runs` in the JSON).
        let summary = campaign::summarise(&campaign, contents.shard, &contents.rows);
        return report(&summary, a.json, &a.out, false);
    };
    let Some(row) = contents.rows.iter().find(|r| r.run == k) else {
        if k >= campaign.runs() {
            bail!(
                "invalid `--run` = {k}: the campaign has {} runs, numbered from 0",
                campaign.runs()
            );
        }
        bail!(
            "run {k} is not in `{}` (not run yet, or another shard's)",
            a.out.display()
        );
    };
    let recording = match &a.rrd {
        Some(path) => Some(record_campaign_run(&campaign, k, path, &rrd_options)?),
        None => None,
    };
    let cols = campaign.columns();
    let cells = row.cells();
    if a.json {
        let mut object = serde_json::Map::new();
        for (c, cell) in cols.iter().zip(cells) {
            let v = match cell {
                Cell::Count(v) => serde_json::json!(v),
                Cell::Real(v) => serde_json::json!(v),
                Cell::Flag(v) => serde_json::json!(v),
                Cell::Text(v) => serde_json::json!(v),
            };
            object.insert(c.name.clone(), v);
        }
        println!("{}", serde_json::to_string_pretty(&object)?);
    } else {
        let mut t = Table::with_header(&["column", "value"]);
        for (c, cell) in cols.iter().zip(cells) {
            let v = match cell {
                Cell::Count(v) => v.map(|x| x.to_string()),
                Cell::Real(v) => v.map(|x| x.to_string()),
                Cell::Flag(v) => v.map(|x| x.to_string()),
                Cell::Text(v) => v,
            };
            t.row(&[c.name.as_str(), v.as_deref().unwrap_or("null")]);
        }
        print!("{}", t.render());
    }
    if let Some(r) = &recording {
        let line = format!("recording: {}", r.recording.describe());
        if a.json {
            eprintln!("{line}");
        } else {
            println!("{line}");
        }
    }
    Ok(match row.status {
        Status::Passed => Outcome::Certified,
        _ => Outcome::NotCertified,
    })
}

fn report(s: &Summary, json: bool, out: &std::path::Path, exit_zero: bool) -> Result<Outcome> {
    if json {
        println!("{}", serde_json::to_string_pretty(s)?);
    } else {
        print_summary(s, out);
    }
    if let Some(f) = &s.first_invalid {
        bail!(
            "{} run(s) are invalid and {} hit an internal error; the first, run {} ({}): {}",
            s.invalid,
            s.errors,
            f.run,
            f.status.name(),
            f.reason
        );
    }
    Ok(if s.all_passed() || exit_zero {
        Outcome::Certified
    } else {
        Outcome::NotCertified
    })
}

/// What "ran outside the guarantee" is measured against.
const GUARANTEE_ASSUMES: &str = "(the guarantee assumes cooperative vehicles, communicated virtual \
positions, the inputs as parsed to binary64, and continuous-time control or a zero-order hold \
covered as extra disturbance; a run where any of its checks fails ran outside it)";

fn print_summary(s: &Summary, out: &std::path::Path) {
    let mut t = Table::with_header(&["metric", "value", "run"]);
    let ext = |name: &str, e: &Option<Extreme>, unit: &str, t: &mut Table| match e {
        Some(e) => t.row(&[
            name,
            &format!("{} {unit}", num(e.value, 7)),
            &e.run.to_string(),
        ]),
        None => t.row(&[name, "none", ""]),
    };
    t.row(&["runs", &s.runs.to_string(), ""]);
    t.row(&["passed", &s.passed.to_string(), ""]);
    t.row(&["failed", &s.failed.to_string(), ""]);
    t.row(&[
        "refused (hypotheses, or drawn unstartable)",
        &s.refused.to_string(),
        "",
    ]);
    t.row(&["ran outside the guarantee", &s.unguaranteed.to_string(), ""]);
    t.row(&["invalid", &s.invalid.to_string(), ""]);
    if s.errors > 0 {
        t.row(&["internal errors", &s.errors.to_string(), ""]);
    }
    t.row(&["with a collision", &s.collisions.to_string(), ""]);
    t.row(&["with a deadlock", &s.deadlocks.to_string(), ""]);
    t.row(&[
        "with an IV.2 clock deadlock",
        &s.clock_deadlocks.to_string(),
        "",
    ]);
    t.row(&[
        "with violations",
        &format!("{} ({} in all)", s.runs_with_violations, s.violations),
        "",
    ]);
    ext(
        "worst min vehicle distance",
        &s.worst_min_vehicle_distance,
        "m",
        &mut t,
    );
    ext(
        "worst min virtual distance",
        &s.worst_min_virtual_distance,
        "m",
        &mut t,
    );
    ext(
        "worst ‖q − p‖/ε (the radii's)",
        &s.worst_tracking_ratio,
        "",
        &mut t,
    );
    ext(
        "worst ‖q − p‖/ε (Prop. 3)",
        &s.worst_tracking_prop3_ratio,
        "",
        &mut t,
    );
    ext(
        "worst ‖q − p‖/ε_pp (peak)",
        &s.worst_tracking_peak_ratio,
        "",
        &mut t,
    );
    ext("worst ‖q̇‖/v̄", &s.worst_speed_ratio, "", &mut t);
    ext("worst ‖u‖/μ", &s.worst_input_ratio, "", &mut t);
    match &s.arrival {
        Some(a) => {
            t.row(&[
                "last arrival: min",
                &format!("{} s", num(a.min.value, 5)),
                &a.min.run.to_string(),
            ]);
            t.row(&[
                "last arrival: mean / median / p95",
                &format!(
                    "{} / {} / {} s",
                    num(a.mean, 5),
                    num(a.median, 5),
                    num(a.p95, 5)
                ),
                &format!("over {} runs", a.runs),
            ]);
            t.row(&[
                "last arrival: max",
                &format!("{} s", num(a.max.value, 5)),
                &a.max.run.to_string(),
            ]);
        }
        None => t.row(&["last arrival", "no run had every vehicle arrive", ""]),
    }
    print!("{}", t.render());
    println!("{GUARANTEE_ASSUMES}");
    for f in s.failures.iter().take(10) {
        println!("  - run {} {}: {}", f.run, f.status.name(), f.reason);
    }
    if s.complete() {
        println!(
            "results: {}, {}",
            out.join(campaign::RESULTS).display(),
            out.join(campaign::SUMMARY).display()
        );
    } else {
        println!(
            "results so far: the parts in {} (results.parquet and summary.json come when \
             every run is done)",
            out.join(campaign::PARTS).display()
        );
    }
    if !s.complete() {
        println!(
            "result: UNFINISHED: {} of {} runs done; the campaign's own command resumes it",
            s.runs, s.planned
        );
    } else if s.planned == 0 {
        println!(
            "result: EMPTY SHARD: this shard holds none of the campaign's runs (fewer runs \
             than shards); nothing was checked here"
        );
    } else if s.all_passed() {
        println!("result: PASSED: every run passed");
    } else {
        println!(
            "result: FAILED: {} of {} runs did not pass",
            s.runs - s.passed,
            s.runs
        );
    }
}
