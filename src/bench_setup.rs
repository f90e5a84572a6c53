//! What the benchmarks share: the antipodal circle they run and the thread counts
//! they run it at.

use anyhow::{Result, bail};
use tether_sim::Scenario;

/// The antipodal circle with N agents 2 m apart along it, certified radii.
pub fn antipodal(n: usize) -> Result<Scenario> {
    let radius = 2.0 * n as f64 / std::f64::consts::TAU;
    let text = format!(
        r#"
name = "bench-antipodal-{n}"
duration = 1000.0
[radii]
safety = 0.2
sensing = "certified"
[[class]]
name = "quadrotor"
accel_bound = 25.0
disturbance_bound = 1.0
planner_speed = 0.5
[generator]
kind = "antipodal-circle"
count = {n}
radius = {radius}
"#
    );
    Ok(Scenario::from_toml_str(
        &text,
        std::path::Path::new("<bench>"),
    )?)
}

/// The thread counts to bench: as given, or 1 and all cores; each at least 1.
pub fn thread_counts(given: Vec<usize>) -> Result<Vec<usize>> {
    let all = std::thread::available_parallelism().map_or(1, |n| n.get());
    let mut threads = if given.is_empty() {
        vec![1, all]
    } else {
        given
    };
    threads.dedup();
    if threads
        .iter()
        .any(|t| !(1..=crate::MAX_THREADS).contains(t))
    {
        bail!(
            "invalid `--threads`: give counts from 1 to {}",
            crate::MAX_THREADS
        );
    }
    Ok(threads)
}
