//! Rerun recordings (`.rrd`) of simulation runs: the team moving, its radii, its
//! margins over time and its events, viewable with `rerun FILE.rrd` and checked
//! against the run that wrote them.
//!
//! The writer is one [`Observer`](tether_sim::Observer) of the sim engine
//! ([`RrdRecorder`]); the engine does not know it is there, and a run's report is
//! the same bit for bit with or without it. [`record_scenario`] and
//! [`record_campaign_run`] run and record in one call.
//!
//! # What a recording holds
//!
//! One timeline, `sim_time` (simulated time, a duration). A sample is taken at
//! t = 0 and then every `every`-th control period ([`RrdOptions::rate`]).
//!
//! Teams of at most [`RrdOptions::per_vehicle_limit`] vehicles get a path per
//! vehicle ([`Layout::PerVehicle`]), each part its own entity so that each can be
//! hidden: `vehicles/{i}/vehicle` (q), `vehicles/{i}/vehicle/safety` (a circle in
//! 2-D, a sphere in 3-D, of radius r/2 around q: two of them touch exactly when
//! two vehicles are r apart), `vehicles/{i}/trail` (the whole sampled path,
//! static), `vehicles/{i}/virtual_agent` (p) with `…/epsilon` (radius ε) and, on
//! demand, `…/sensing` (radius R_p), and `vehicles/{i}/desired` (q^d(τ)) with
//! `…/path` (the desired trajectory, for moving ones). Larger teams get one entity
//! per role, one instance per vehicle ([`Layout::Team`]): `team/vehicles` (drawn
//! with radius r/2), `team/virtual_agents` (radius ε), `team/virtual_agents/sensing`
//! (radius R_p, on demand), `team/desired`.
//!
//! Scalar series ([`paths::Series`]), per vehicle at `plots/{series}/{i}` or for
//! the team at `plots/{series}/team` (one instance per vehicle):
//! `nearest_distance` (to the nearest other vehicle, capped at R: R means none
//! within R), `tracking_ratio` (‖q − p‖/ε) and `speed_ratio` (‖q̇‖/v̄), two-layer
//! only, and `input_ratio` (‖u‖/μ of the input held over the period that ends at
//! the sample, from the first period on). `plots/least_distance/team` is the
//! team's least distance at each sample (capped at R) plus one row at the
//! report's closest approach, which the engine finds between samples, so that the
//! series' least value and its time are the report's; `plots/least_distance/r`
//! draws r beside it.
//!
//! `events` is a text log: the violations, an early stop, the closest approach,
//! arrivals, deadlocks and the clock deadlock, at their times. `summary` is a
//! static Markdown document: the team, radii, each class's gains and ε with the
//! certificate that proved it (Prop. 3 or the peak certificate), the guarantee, the verdict and the extremes.
//!
//! Every temporal entity is written as columns (Rerun's `send_columns`), one
//! chunk per entity per block of up to about a million vehicle-samples, so a
//! 10,000-vehicle run costs a handful of chunks per sample block rather than a
//! message per vehicle and sample. Positions are single precision (Rerun's);
//! scalars are the run's binary64 values.
//!
//! # Without Rerun
//!
//! Rerun's writer is the `rerun` cargo feature (on by default). In a build
//! without it the types and functions here stay, so that every caller compiles
//! unchanged, and every recording is refused before anything runs
//! ([`check_output_path`]) or when it would start ([`RrdRecorder::create`]):
//! [`RrdError::NotBuilt`], with the rebuild that brings it back.
//!
//! # Determinism
//!
//! The logged values depend only on the run (so on the scenario and its seed).
//! The file's bytes do not: Rerun stamps each chunk and row with an id made from
//! the clock, so two recordings of a run decode to the same data but differ as
//! files.

#[cfg(feature = "rerun")]
mod emit;
#[cfg(feature = "rerun")]
mod frame;
mod options;
pub mod paths;
#[cfg(feature = "rerun")]
mod recorder;
#[cfg(feature = "rerun")]
mod summary;
#[cfg(not(feature = "rerun"))]
mod unbuilt;

use std::path::Path;

use tether_sim::campaign::{Campaign, Prepared, prepare};
use tether_sim::{DesignCache, RunReport, Scenario};

pub use options::{DEFAULT_BUDGET, Layout, LogRate, RecordingSummary, RrdError, RrdOptions};
#[cfg(feature = "rerun")]
pub use recorder::RrdRecorder;
#[cfg(not(feature = "rerun"))]
pub use unbuilt::RrdRecorder;

/// Checks, before a long run, that a recording can be written at `path`: not a
/// directory, its folder exists and accepts a new file (tried by creating and
/// removing a probe file beside it). Leaves nothing behind. In a build without
/// Rerun, [`RrdError::NotBuilt`] whatever the path.
pub fn check_output_path(path: &Path) -> Result<(), RrdError> {
    if !cfg!(feature = "rerun") {
        return Err(RrdError::NotBuilt);
    }
    let bad = |reason: String| RrdError::Path {
        path: path.to_owned(),
        reason,
    };
    if path.as_os_str().is_empty() {
        return Err(bad("empty; name a file such as `run.rrd`".into()));
    }
    if path.is_dir() {
        return Err(bad(
            "a directory; name a file inside it, such as `run.rrd`".into()
        ));
    }
    let folder = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    if !folder.is_dir() {
        return Err(bad(format!(
            "its folder `{}` does not exist (or is not a folder); create it first",
            folder.display()
        )));
    }
    let name = path
        .file_name()
        .map_or_else(Default::default, |n| n.to_owned());
    let mut probe_name = std::ffi::OsString::from(".");
    probe_name.push(&name);
    probe_name.push(".tether-probe");
    let probe = folder.join(probe_name);
    match std::fs::File::create(&probe) {
        Ok(_) => {
            let _ = std::fs::remove_file(&probe);
            Ok(())
        }
        Err(e) => Err(bad(format!(
            "its folder `{}` does not accept new files ({e}); choose a writable folder",
            folder.display()
        ))),
    }
}

/// Checks that `dir` can hold recordings: creates it if needed, then tries a file
/// in it (see [`check_output_path`]).
pub fn check_output_dir(dir: &Path) -> Result<(), RrdError> {
    if !cfg!(feature = "rerun") {
        return Err(RrdError::NotBuilt);
    }
    if dir.exists() && !dir.is_dir() {
        return Err(RrdError::Path {
            path: dir.to_owned(),
            reason: "not a folder; name a folder for the recordings".into(),
        });
    }
    std::fs::create_dir_all(dir).map_err(|e| RrdError::Path {
        path: dir.to_owned(),
        reason: format!("cannot create the folder ({e}); choose a writable place"),
    })?;
    check_output_path(&dir.join("probe.rrd"))
}

/// A recorded run: its report and the recording.
#[derive(Debug, Clone)]
pub struct Recorded {
    /// The run's report, the same as without the recorder.
    pub report: RunReport,
    /// What was written.
    pub recording: RecordingSummary,
}

/// Builds `scenario`, runs it whatever its hypotheses say (the recording's
/// summary says whether they hold), and records it at `path`.
pub fn record_scenario(
    scenario: &Scenario,
    path: &Path,
    options: &RrdOptions,
) -> Result<Recorded, RrdError> {
    let mut run = scenario.build()?;
    record_run(&mut run, path, options)
}

/// Runs a built run (not yet run) and records it at `path`.
pub fn record_run(
    run: &mut tether_sim::SimRun,
    path: &Path,
    options: &RrdOptions,
) -> Result<Recorded, RrdError> {
    let mut recorder = RrdRecorder::create(run, path, options)?;
    let report = run.run_observed(&mut recorder);
    let recording = recorder.finish(&report, &run.hypotheses)?;
    Ok(Recorded { report, recording })
}

/// Re-runs run `index` of `campaign` exactly as the campaign ran it (same
/// scenario, seed and policy: its report equals its row) and records it.
pub fn record_campaign_run(
    campaign: &Campaign,
    index: u64,
    path: &Path,
    options: &RrdOptions,
) -> Result<Recorded, RrdError> {
    let spec = campaign.run(index)?;
    match prepare(campaign, &spec, &DesignCache::new())? {
        Prepared::Ready(mut run) => record_run(&mut run, path, options),
        Prepared::Refused(reason) => Err(RrdError::Refused { run: index, reason }),
    }
}
