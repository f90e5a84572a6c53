//! `tether bench search`: property-test campaign throughput on the certified four
//! corners, and the time to shrink a planted failure.

use std::time::Instant;

use anyhow::{Result, bail};
use clap::Args;
use serde::Serialize;
use tether_sim::{DesignCache, Scenario};
use tether_verify::search::{
    Mutant, Property, SearchOptions, Silent, Template, case_strategy, evaluate, run_search, shrink,
};

use crate::Outcome;
use crate::table::{Table, num};

/// The template of the throughput run and of the planted failure, built in so the
/// bench runs anywhere.
const FOUR_CORNERS: &str = include_str!("../scenarios/four-corners-certified.toml");
const GUSTY: &str = include_str!("../scenarios/search-gusty-team.toml");

/// Arguments of `tether bench search`.
#[derive(Debug, Args)]
pub struct SearchBenchArgs {
    /// Cases of the search of the certified four corners (1 to 15 s each).
    #[arg(long, default_value_t = 10_000)]
    cases: u64,
    /// Worker threads (default: all cores).
    #[arg(long, value_name = "T")]
    threads: Option<usize>,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
}

#[derive(Debug, Serialize)]
struct SearchBenchReport {
    cases: u64,
    threads: usize,
    seconds: f64,
    cases_per_second: f64,
    simulated_seconds: f64,
    failures: u64,
    /// The planted failure (a tracker with half its β): the case that first broke
    /// ‖q − p‖ < ε, and the shrinking of it.
    planted_case: u64,
    shrink_runs: u64,
    shrink_seconds: f64,
    shrunk_vehicles: usize,
    shrunk_duration: f64,
}

fn template(text: &str, name: &str) -> Result<Template> {
    let scenario = Scenario::from_toml_str(text, std::path::Path::new(name))?;
    Ok(Template::new(&scenario, None)?)
}

/// Runs `tether bench search`.
pub fn run(a: SearchBenchArgs) -> Result<Outcome> {
    if a.cases == 0 {
        bail!("invalid `--cases` = 0: give at least 1");
    }
    crate::set_threads(a.threads)?;
    let four = template(FOUR_CORNERS, "scenarios/four-corners-certified.toml")?;
    let options = SearchOptions {
        cases: a.cases,
        ..SearchOptions::default()
    };
    let start = Instant::now();
    let search = run_search(&four, &options, &Silent)?;
    let seconds = start.elapsed().as_secs_f64();
    // The planted failure: found first (untimed), then shrunk (timed).
    let planted =
        template(GUSTY, "scenarios/search-gusty-team.toml")?.with_mutant(Mutant::HalvedBeta);
    let find = SearchOptions {
        cases: 100,
        shrink_budget: 0,
        ..SearchOptions::default()
    };
    let found = run_search(&planted, &find, &Silent)?;
    let Some(index) = found
        .summary
        .property(Property::TrackingRadii)
        .and_then(|p| p.first_broken)
    else {
        bail!("the planted failure was not found in {} cases", find.cases);
    };
    let strategy = case_strategy(&planted, &find.limits);
    let cache = DesignCache::new();
    let start = Instant::now();
    let shrunk = shrink(&strategy, find.seed, index, 300, |case| {
        let file = case.scenario(&planted, "shrinking");
        evaluate(&planted, file, case.from_rest(), &cache)
            .is_ok_and(|o| o.breaks(Property::TrackingRadii))
    });
    let shrink_seconds = start.elapsed().as_secs_f64();
    let s = &search.summary;
    let report = SearchBenchReport {
        cases: s.ran + s.refused,
        threads: rayon::current_num_threads(),
        seconds,
        cases_per_second: (s.ran + s.refused) as f64 / seconds,
        simulated_seconds: s.simulated_seconds,
        failures: s.failures,
        planted_case: index,
        shrink_runs: shrunk.runs,
        shrink_seconds,
        shrunk_vehicles: shrunk.case.vehicles.len(),
        shrunk_duration: shrunk.case.duration,
    };
    if a.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        let mut t = Table::with_header(&["what", "threads", "seconds", "detail"]);
        t.row(&[
            format!("search, {} cases", report.cases),
            report.threads.to_string(),
            num(report.seconds, 4),
            format!(
                "{} cases/s, {} s simulated, {} failed",
                num(report.cases_per_second, 4),
                num(report.simulated_seconds, 6),
                report.failures
            ),
        ]);
        t.row(&[
            format!("shrink, planted case {}", report.planted_case),
            report.threads.to_string(),
            num(report.shrink_seconds, 4),
            format!(
                "{} runs, to {} vehicle(s), {} s",
                report.shrink_runs,
                report.shrunk_vehicles,
                num(report.shrunk_duration, 4)
            ),
        ]);
        print!("{}", t.render());
    }
    Ok(Outcome::Certified)
}
