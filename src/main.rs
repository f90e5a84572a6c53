//! `tether`: the command-line front end. Glue only: clap arguments become a
//! validated configuration, the library crates do the work, and this binary prints.
//!
//! Exit codes: 0 when everything asked for is certified, 1 when it is not (with the
//! reason), 2 on bad input or an internal error.

use std::process::ExitCode;

use clap::{Parser, Subcommand};
use stats_alloc::{INSTRUMENTED_SYSTEM, StatsAlloc};

/// The system allocator, counting the bytes it hands out, so that `tether bench sim`
/// can report the heap a simulation holds (a few atomic additions per allocation;
/// the engine's periods allocate almost nothing).
#[global_allocator]
static ALLOCATOR: &StatsAlloc<std::alloc::System> = &INSTRUMENTED_SYSTEM;

mod bench_campaign;
mod bench_cmd;
mod bench_rrd;
mod bench_search;
mod bench_setup;
mod campaign_cmd;
mod certify_cmd;
mod design_cmd;
mod flags;
mod interrupt;
mod output_dir;
mod reproduce_cmd;
mod sim_cmd;
mod spinner;
mod sweep_cmd;
mod table;
mod verify_cmd;
mod verify_search_cmd;

/// Verified design and analysis of two-layer decentralized collision avoidance.
///
/// Tether implements one published method: each vehicle (a double integrator with
/// bounded acceleration μ and bounded disturbance Δ) follows a virtual agent, an
/// online planner with a barrier potential and a deadlock-breaking perturbation,
/// through a saturated tracking controller. Prop. 3 bounds the tracking error by ε,
/// so a sensing radius R > r + 4ε guarantees that no two vehicles come closer than r.
///
/// Exit codes: 0 certified (a simulation: passed), 1 not certified or failed (the reason is
/// printed), 2 bad input, 130 interrupted (a campaign: the same command resumes).
#[derive(Debug, Parser)]
#[command(name = "tether", version, propagate_version = true)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// The main job: certify a team (design, every proof obligation, a campaign and
    /// any scenarios as evidence) and write report.html, report.md and
    /// certificate.json; `--check` re-derives a recorded certificate.
    Certify(Box<certify_cmd::CertifyArgs>),
    /// Gain design: the gains that minimise ε, the radii they need, inverse design
    /// and sweeps (Prop. 3 and Remark 3 of the paper).
    Design(Box<design_cmd::DesignArgs>),
    /// Simulate a scenario under the two-layer controller or the paper's baseline, and
    /// report distances, bounds, arrivals, deadlocks and violations.
    Sim(sim_cmd::SimArgs),
    /// Campaigns: thousands of runs over a grid of parameters and random draws, in
    /// parallel, resumable, sharded over a cluster, with Parquet results.
    Campaign(Box<campaign_cmd::CampaignArgs>),
    /// Sweeps over simulations: `tether sweep rmin` gives the least collision-free
    /// sensing radius per acceleration bound (the paper's Fig. 5).
    Sweep(sweep_cmd::SweepArgs),
    /// Reproduce the paper: Sec. VI (Fig. 4), Fig. 5 and Table 1 #1 and #2, each
    /// reported figure beside Tether's, with SVG plots.
    Reproduce(reproduce_cmd::ReproduceArgs),
    /// Interval certificates of every proof obligation behind the guarantee:
    /// `tether verify certificate` (Props. 1, 3, 4, the barrier, the radii, the
    /// peak certificates), `tether verify rates` (the certified ε against the
    /// control rate) and `tether verify search` (property-test campaigns that try
    /// to break every guarantee, with shrunk counterexamples).
    Verify(verify_cmd::VerifyArgs),
    /// Measure performance: `tether bench sim` reports agent-steps per second.
    Bench(bench_cmd::BenchArgs),
}

/// What a command concluded; `main` turns it into the exit code.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    /// Everything asked for is certified.
    Certified,
    /// Something is not certified; the reason was printed.
    NotCertified,
    /// Interrupted (Ctrl-C); the command resumes where it stopped.
    Interrupted,
}

/// The most worker threads Tether starts: results do not depend on the count, and
/// many more threads than cores only cost time.
pub const MAX_THREADS: usize = 1024;

/// Sizes the global thread pool from `--threads` (none: all cores).
pub fn set_threads(threads: Option<usize>) -> anyhow::Result<()> {
    use anyhow::Context;
    if let Some(t) = threads {
        if t == 0 {
            anyhow::bail!("invalid `--threads` = 0: give at least 1");
        }
        if t > MAX_THREADS {
            anyhow::bail!(
                "invalid `--threads` = {t}: at most {MAX_THREADS} (this machine has {} cores)",
                std::thread::available_parallelism().map_or(1, |n| n.get())
            );
        }
        rayon::ThreadPoolBuilder::new()
            .num_threads(t)
            .build_global()
            .context("starting the thread pool")?;
    }
    Ok(())
}

/// A reader that closed its end of stdout (`tether ... | head`) is not an error
/// in Tether: `println!` panics on the broken pipe, and this hook turns that panic
/// into a quiet exit with the shell's code for SIGPIPE (141), as `cat` would die.
/// Every other panic reports as before.
fn exit_quietly_on_a_closed_stdout() {
    let report = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let message = info
            .payload()
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| info.payload().downcast_ref::<&str>().copied())
            .unwrap_or("");
        if message.contains("failed printing to stdout") && message.contains("Broken pipe") {
            std::process::exit(141);
        }
        report(info);
    }));
}

/// `text` with its control characters escaped (`\u{1b}`), but for line breaks
/// and tabs: an error quotes what the user gave (a path, a value), and an escape
/// sequence in it must not reach the terminal.
fn printable(text: &str) -> String {
    text.chars()
        .map(|c| {
            if c.is_control() && c != '\n' && c != '\t' {
                c.escape_unicode().to_string()
            } else {
                c.to_string()
            }
        })
        .collect()
}

fn main() -> ExitCode {
    exit_quietly_on_a_closed_stdout();
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Certify(args) => certify_cmd::run(*args),
        Command::Design(args) => design_cmd::run(*args),
        Command::Sim(args) => sim_cmd::run(args),
        Command::Campaign(args) => campaign_cmd::run(*args),
        Command::Sweep(args) => sweep_cmd::run(args),
        Command::Reproduce(args) => reproduce_cmd::run(args),
        Command::Verify(args) => verify_cmd::run(args),
        Command::Bench(args) => bench_cmd::run(args),
    };
    match result {
        Ok(Outcome::Certified) => ExitCode::SUCCESS,
        Ok(Outcome::NotCertified) => ExitCode::from(1),
        Ok(Outcome::Interrupted) => ExitCode::from(130),
        Err(err) => {
            eprintln!("error: {}", printable(&format!("{err:#}")));
            ExitCode::from(2)
        }
    }
}
