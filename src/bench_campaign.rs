//! `tether bench campaign`: campaign throughput on the four-corner Monte Carlo.

use std::sync::atomic::AtomicBool;
use std::time::Instant;

use anyhow::{Result, bail};
use clap::Args;
use serde::Serialize;
use tether_sim::campaign::{self, Campaign, CampaignFile, Quiet, RunOptions};

use crate::Outcome;
use crate::table::{Table, num};

/// The shipped campaign and its base scenario, built in so the bench runs anywhere.
const CAMPAIGN: &str = include_str!("../campaigns/four-corners-monte-carlo.toml");
const BASE: &str = include_str!("../scenarios/four-corners.toml");

/// Arguments of `tether bench campaign`.
#[derive(Debug, Args)]
pub struct CampaignBenchArgs {
    /// Runs in the campaign (the shipped one has 10,000 of 20 s each).
    #[arg(long, default_value_t = 10_000)]
    runs: u64,
    /// Thread counts [default: 1 and all cores].
    #[arg(long, value_delimiter = ',')]
    threads: Vec<usize>,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
}

#[derive(Debug, Serialize)]
struct CampaignBenchRow {
    runs: u64,
    threads: usize,
    seconds: f64,
    runs_per_second: f64,
    /// Runs per second per thread over the single-thread rate (1 for one thread).
    parallel_efficiency: Option<f64>,
}

fn campaign(runs: u64) -> Result<Campaign> {
    let mut file: CampaignFile = toml::from_str(CAMPAIGN)?;
    file.replicates = runs;
    let path = std::path::Path::new("campaigns/four-corners-monte-carlo.toml");
    Ok(Campaign::new(
        file,
        path,
        BASE,
        std::path::Path::new("scenarios/four-corners.toml"),
    )?)
}

fn bench_one(c: &Campaign, threads: usize) -> Result<(f64, u64)> {
    let dir = std::env::temp_dir().join(format!(
        "tether-bench-campaign-{}-{threads}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&dir);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()?;
    let start = Instant::now();
    let outcome = pool.install(|| {
        campaign::run_campaign(
            c,
            &dir,
            &RunOptions::default(),
            &Quiet,
            &AtomicBool::new(false),
        )
    });
    let seconds = start.elapsed().as_secs_f64();
    let _ = std::fs::remove_dir_all(&dir);
    let outcome = outcome?;
    Ok((seconds, outcome.rows.len() as u64))
}

/// Runs `tether bench campaign`.
pub fn run(a: CampaignBenchArgs) -> Result<Outcome> {
    let most = tether_sim::campaign::MAX_RUNS;
    if a.runs == 0 || a.runs > most {
        bail!("invalid `--runs` = {}: give 1 to {most}", a.runs);
    }
    let threads = crate::bench_setup::thread_counts(a.threads)?;
    let c = campaign(a.runs)?;
    let mut rows: Vec<CampaignBenchRow> = Vec::new();
    for &t in &threads {
        let (seconds, done) = bench_one(&c, t)?;
        let rate = done as f64 / seconds;
        let single = rows
            .iter()
            .find(|r| r.threads == 1)
            .map(|r| r.runs_per_second);
        rows.push(CampaignBenchRow {
            runs: done,
            threads: t,
            seconds,
            runs_per_second: rate,
            parallel_efficiency: if t == 1 {
                Some(1.0)
            } else {
                single.map(|s| rate / (s * t as f64))
            },
        });
    }
    if a.json {
        println!("{}", serde_json::to_string_pretty(&rows)?);
    } else {
        let mut t = Table::with_header(&["runs", "threads", "seconds", "runs/s", "efficiency"]);
        for r in &rows {
            t.row(&[
                r.runs.to_string(),
                r.threads.to_string(),
                num(r.seconds, 4),
                num(r.runs_per_second, 5),
                r.parallel_efficiency
                    .map_or("-".to_owned(), |e| format!("{:.1}%", 100.0 * e)),
            ]);
        }
        print!("{}", t.render());
    }
    Ok(Outcome::Certified)
}
