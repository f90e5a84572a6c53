//! `tether bench sim`: simulation throughput on the antipodal circle.

use std::time::Instant;

use anyhow::{Result, bail};
use clap::{Args, Subcommand};
use serde::Serialize;
use tether_sim::BuiltScenario;

use crate::Outcome;
use crate::bench_setup::{antipodal, thread_counts};
use crate::table::{Table, num};

/// Arguments of `tether bench`.
#[derive(Debug, Args)]
pub struct BenchArgs {
    #[command(subcommand)]
    what: BenchCommand,
}

#[derive(Debug, Subcommand)]
enum BenchCommand {
    /// Agent-steps per second of the two-layer controller on N agents on a circle
    /// (2-D, fixed spacing along the circle, each flying to its antipode), and the
    /// heap the simulation holds, in bytes per agent.
    Sim(SimBenchArgs),
    /// Runs per second of a campaign: the four-corner Monte Carlo (Table 1 #1,
    /// jittered, 20 s per run), on 1 thread and on all, with the parallel efficiency.
    Campaign(crate::bench_campaign::CampaignBenchArgs),
    /// What a Rerun recording costs: the time to write the paper swap's (2
    /// vehicles, 30 s, every period) and the size of a large antipodal circle's
    /// (10,000 vehicles at 10 Hz for 10 s).
    Rrd(crate::bench_rrd::RrdBenchArgs),
    /// Cases per second of a property-test campaign (`tether verify search`) on the
    /// certified four corners, and the time to shrink a planted failure (a tracker
    /// with half its β).
    Search(crate::bench_search::SearchBenchArgs),
}

#[derive(Debug, Args)]
struct SimBenchArgs {
    /// Numbers of agents [default: 1000, 10000, 100000].
    #[arg(long, value_delimiter = ',')]
    agents: Vec<usize>,
    /// Thread counts [default: 1 and all cores].
    #[arg(long, value_delimiter = ',')]
    threads: Vec<usize>,
    /// Control periods timed (after 10 untimed ones).
    #[arg(long, default_value_t = 100)]
    steps: u64,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
}

#[derive(Debug, Serialize)]
struct SimBenchRow {
    agents: usize,
    threads: usize,
    steps: u64,
    seconds: f64,
    agent_steps_per_second: f64,
    agent_steps_per_second_per_thread: f64,
    bytes_per_agent: f64,
}

/// The bytes the process holds on the heap now (from the counting allocator).
fn heap_bytes() -> f64 {
    let stats = stats_alloc::INSTRUMENTED_SYSTEM.stats();
    stats.bytes_allocated as f64 - stats.bytes_deallocated as f64
}

fn bench_one(n: usize, threads: usize, steps: u64) -> Result<SimBenchRow> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()?;
    pool.install(|| {
        let before = heap_bytes();
        let mut run = antipodal(n)?.build()?;
        let mut step = |k: u64| -> Result<()> {
            for _ in 0..k {
                let r = match &mut run.simulation {
                    BuiltScenario::Two(s) => s.step(),
                    BuiltScenario::Three(s) => s.step(),
                };
                if let Err(why) = r {
                    bail!("the benchmark run stopped: {why}");
                }
            }
            Ok(())
        };
        step(10)?;
        let warm = heap_bytes();
        let start = Instant::now();
        step(steps)?;
        let seconds = start.elapsed().as_secs_f64();
        // What the simulation holds on the heap, after the warm-up or at the end.
        let memory = (warm.max(heap_bytes()) - before).max(0.0) / n as f64;
        let rate = (n as f64 * steps as f64) / seconds;
        Ok(SimBenchRow {
            agents: n,
            threads,
            steps,
            seconds,
            agent_steps_per_second: rate,
            agent_steps_per_second_per_thread: rate / threads as f64,
            bytes_per_agent: memory,
        })
    })
}

/// Runs `tether bench`.
pub fn run(a: BenchArgs) -> Result<Outcome> {
    let b = match a.what {
        BenchCommand::Sim(b) => b,
        BenchCommand::Campaign(c) => return crate::bench_campaign::run(c),
        BenchCommand::Rrd(r) => return crate::bench_rrd::run(r),
        BenchCommand::Search(c) => return crate::bench_search::run(c),
    };
    let agents = if b.agents.is_empty() {
        vec![1000, 10_000, 100_000]
    } else {
        b.agents
    };
    let threads = thread_counts(b.threads)?;
    // The antipodal-circle generator makes at most MAX_GENERATED.
    let most = tether_sim::MAX_GENERATED;
    if let Some(n) = agents.iter().find(|&&n| !(2..=most).contains(&n)) {
        bail!("invalid `--agents` = {n}: give 2 to {most}");
    }
    if b.steps == 0 {
        bail!("invalid `--steps` = 0: give at least 1");
    }
    let mut rows = Vec::new();
    for &n in &agents {
        for &t in &threads {
            rows.push(bench_one(n, t, b.steps)?);
        }
    }
    if b.json {
        println!("{}", serde_json::to_string_pretty(&rows)?);
    } else {
        let mut t = Table::with_header(&[
            "agents",
            "threads",
            "steps",
            "seconds",
            "agent-steps/s",
            "per thread",
            "bytes/agent",
        ]);
        for r in &rows {
            t.row(&[
                r.agents.to_string(),
                r.threads.to_string(),
                r.steps.to_string(),
                num(r.seconds, 4),
                format!("{:.3e}", r.agent_steps_per_second),
                format!("{:.3e}", r.agent_steps_per_second_per_thread),
                format!("{:.0}", r.bytes_per_agent),
            ]);
        }
        print!("{}", t.render());
    }
    Ok(Outcome::Certified)
}
