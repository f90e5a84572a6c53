//! `tether bench rrd`: what a Rerun recording costs, in time and bytes: the paper
//! swap (2 vehicles, 30 s, every period) and a large antipodal circle (10,000
//! vehicles logged at 10 Hz for 10 s by default).

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Result, bail};
use clap::Args;
use serde::Serialize;
use tether_sim::Scenario;
use tether_verify::rrd::{LogRate, RrdOptions, check_output_dir, record_run};

use crate::Outcome;
use crate::table::{Table, num};

/// Arguments of `tether bench rrd`.
#[derive(Debug, Args)]
pub struct RrdBenchArgs {
    /// Vehicles of the antipodal circle.
    #[arg(long, default_value_t = 10_000)]
    agents: usize,
    /// Its simulated time, s.
    #[arg(long, default_value_t = 10.0)]
    duration: f64,
    /// Its logging rate, Hz.
    #[arg(long, default_value_t = 10.0)]
    rate: f64,
    /// Keep the recordings in this folder (default: a temporary one, removed after).
    #[arg(long, value_name = "DIR")]
    dir: Option<PathBuf>,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
}

#[derive(Debug, Serialize)]
struct RrdBenchRow {
    case: String,
    vehicles: usize,
    samples: u64,
    /// The run alone (build and run), s.
    run_seconds: f64,
    /// The run recorded (build, run, record, close the file), s.
    recorded_seconds: f64,
    /// The difference: what the recording cost, s.
    write_seconds: f64,
    bytes: u64,
}

fn bench_case(
    name: &str,
    scenario: &Scenario,
    path: &Path,
    options: &RrdOptions,
) -> Result<RrdBenchRow> {
    let start = Instant::now();
    let mut run = scenario.build()?;
    let _ = run.run();
    let alone = start.elapsed().as_secs_f64();
    let start = Instant::now();
    let mut run = scenario.build()?;
    let recorded = record_run(&mut run, path, options)?;
    let with = start.elapsed().as_secs_f64();
    Ok(RrdBenchRow {
        case: name.to_owned(),
        vehicles: recorded.recording.vehicles,
        samples: recorded.recording.samples,
        run_seconds: alone,
        recorded_seconds: with,
        write_seconds: with - alone,
        bytes: recorded.recording.bytes,
    })
}

/// Runs `tether bench rrd`.
pub fn run(a: RrdBenchArgs) -> Result<Outcome> {
    let most = tether_sim::MAX_GENERATED;
    if !(2..=most).contains(&a.agents) {
        bail!("invalid `--agents` = {}: give 2 to {most}", a.agents);
    }
    crate::flags::finite_positive("--duration", a.duration, "the simulated time (s)")?;
    crate::flags::finite_positive("--rate", a.rate, "the logging rate (Hz)")?;
    let dir = match &a.dir {
        Some(d) => d.clone(),
        None => std::env::temp_dir().join(format!("tether-bench-rrd-{}", std::process::id())),
    };
    check_output_dir(&dir)?;
    let swap = tether_reports::PAPER_SWAP.scenario()?;
    let mut rows = vec![bench_case(
        "paper swap, every period",
        &swap,
        &dir.join("paper-swap.rrd"),
        &RrdOptions::default(),
    )?];
    let mut circle = crate::bench_setup::antipodal(a.agents)?;
    circle.file.duration = a.duration;
    rows.push(bench_case(
        &format!("antipodal circle, {} Hz", a.rate),
        &circle,
        &dir.join("antipodal-circle.rrd"),
        &RrdOptions {
            rate: LogRate::Hz(a.rate),
            ..RrdOptions::default()
        },
    )?);
    if a.dir.is_none() {
        let _ = std::fs::remove_dir_all(&dir);
    }
    if a.json {
        println!("{}", serde_json::to_string_pretty(&rows)?);
    } else {
        let mut t = Table::with_header(&[
            "case",
            "vehicles",
            "samples",
            "run (s)",
            "recorded (s)",
            "write (s)",
            "MB",
        ]);
        for r in &rows {
            t.row(&[
                r.case.clone(),
                r.vehicles.to_string(),
                r.samples.to_string(),
                num(r.run_seconds, 4),
                num(r.recorded_seconds, 4),
                num(r.write_seconds, 3),
                num(r.bytes as f64 / 1e6, 4),
            ]);
        }
        print!("{}", t.render());
    }
    Ok(Outcome::Certified)
}
