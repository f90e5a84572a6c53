//! What a campaign found, over all its runs, each extreme with the run that gave it.

use serde::Serialize;

use super::row::{RunRow, Status};
use crate::Real;

/// An extreme value and the first run (lowest index) that reached it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Extreme {
    /// The value, in the unit of the quantity summarised.
    pub value: Real,
    /// The run's index in the campaign.
    pub run: u64,
}

/// Statistics of the last arrival time over the runs where every vehicle arrived.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ArrivalStats {
    /// How many runs had every vehicle arrive.
    pub runs: u64,
    /// The earliest, s.
    pub min: Extreme,
    /// The mean, s.
    pub mean: Real,
    /// The median (nearest rank), s.
    pub median: Real,
    /// The 95th percentile (nearest rank), s.
    pub p95: Real,
    /// The latest, s.
    pub max: Extreme,
}

/// A run that did not pass.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Failure {
    /// The run.
    pub run: u64,
    /// Its status.
    pub status: Status,
    /// Why.
    pub reason: String,
}

/// The summary of a campaign (or of one shard).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// The campaign's name.
    pub campaign: String,
    /// Its fingerprint.
    pub fingerprint: String,
    /// The shard summarised, `K/N` (`1/1`: the whole campaign).
    pub shard: String,
    /// Runs summarised.
    pub runs: u64,
    /// Runs the shard holds: more than `runs` in an unfinished results folder
    /// (`tether campaign show` before the campaign ends).
    pub planned: u64,
    /// Runs that passed.
    pub passed: u64,
    /// Runs that ran and failed.
    pub failed: u64,
    /// Runs not run: refused on the guarantee's hypotheses, or drawn by their seed
    /// where no run can start.
    pub refused: u64,
    /// Runs that ran outside Props. 3-4's guarantee (forced past its hypotheses,
    /// radii or gains not certified, IV.2 off, or the baseline): their outcome is
    /// what happened, not what is proven.
    pub unguaranteed: u64,
    /// Runs whose scenario is invalid.
    pub invalid: u64,
    /// Runs that hit an internal error.
    pub errors: u64,
    /// The first run (by index) that is invalid or hit an internal error.
    pub first_invalid: Option<Failure>,
    /// Runs in which two vehicles came within r.
    pub collisions: u64,
    /// Runs with a vehicle stalled away from its goal.
    pub deadlocks: u64,
    /// Runs stopped for good by Assumption IV.2's clocks.
    pub clock_deadlocks: u64,
    /// Runs with at least one violation.
    pub runs_with_violations: u64,
    /// First violations over all runs.
    pub violations: u64,
    /// The least vehicle distance of any run, m.
    pub worst_min_vehicle_distance: Option<Extreme>,
    /// The least virtual-agent distance of any run, m.
    pub worst_min_virtual_distance: Option<Extreme>,
    /// The largest ‖q − p‖/ε of any run (the ε behind the radii).
    pub worst_tracking_ratio: Option<Extreme>,
    /// The largest ‖q − p‖ over Prop. 3's ε of the vehicle's class, of any run.
    pub worst_tracking_prop3_ratio: Option<Extreme>,
    /// The largest ‖q − p‖ over the peak certificate's ε_pp of the vehicle's
    /// class, of any run.
    pub worst_tracking_peak_ratio: Option<Extreme>,
    /// The largest ‖q̇‖/v̄ of any run.
    pub worst_speed_ratio: Option<Extreme>,
    /// The largest ‖u‖/μ of any run.
    pub worst_input_ratio: Option<Extreme>,
    /// The last arrival time over the runs where every vehicle arrived.
    pub arrival: Option<ArrivalStats>,
    /// The first failures, by run index (at most 20 listed).
    pub failures: Vec<Failure>,
}

const LISTED: usize = 20;

fn extreme(
    rows: &[RunRow],
    value: impl Fn(&RunRow) -> Option<Real>,
    least: bool,
) -> Option<Extreme> {
    let mut best: Option<Extreme> = None;
    for r in rows {
        if let Some(v) = value(r).filter(|v| !v.is_nan()) {
            let better = best.is_none_or(|b| if least { v < b.value } else { v > b.value });
            if better {
                best = Some(Extreme {
                    value: v,
                    run: r.run,
                });
            }
        }
    }
    best
}

impl Summary {
    /// Summarises `rows` (sorted by run).
    pub fn of(
        campaign: String,
        fingerprint: String,
        shard: String,
        planned: u64,
        rows: &[RunRow],
    ) -> Self {
        let count = |f: &dyn Fn(&RunRow) -> bool| rows.iter().filter(|r| f(r)).count() as u64;
        let mut arrivals: Vec<(Real, u64)> = rows
            .iter()
            .filter_map(|r| r.last_arrival.map(|t| (t, r.run)))
            .collect();
        arrivals.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let arrival = (!arrivals.is_empty()).then(|| {
            let n = arrivals.len();
            let rank = |p: Real| arrivals[((p * n as Real).ceil() as usize).clamp(1, n) - 1].0;
            // Sorted by (time, run): the first entry of the latest time has its least run.
            let latest = arrivals[n - 1].0;
            let first_max = arrivals.iter().find(|a| a.0 == latest).map_or(0, |a| a.1);
            ArrivalStats {
                runs: n as u64,
                min: Extreme {
                    value: arrivals[0].0,
                    run: arrivals[0].1,
                },
                mean: arrivals.iter().map(|a| a.0).sum::<Real>() / n as Real,
                median: rank(0.5),
                p95: rank(0.95),
                max: Extreme {
                    value: arrivals[n - 1].0,
                    run: first_max,
                },
            }
        });
        Self {
            campaign,
            fingerprint,
            shard,
            runs: rows.len() as u64,
            planned,
            passed: count(&|r| r.status == Status::Passed),
            failed: count(&|r| r.status == Status::Failed),
            refused: count(&|r| r.status == Status::Refused),
            unguaranteed: count(&|r| r.guaranteed == Some(false)),
            invalid: count(&|r| r.status == Status::Invalid),
            errors: count(&|r| r.status == Status::Error),
            first_invalid: rows
                .iter()
                .find(|r| matches!(r.status, Status::Invalid | Status::Error))
                .map(|r| Failure {
                    run: r.run,
                    status: r.status,
                    reason: r.reason.clone().unwrap_or_default(),
                }),
            collisions: count(&|r| r.collided == Some(true)),
            deadlocks: count(&|r| r.deadlocked.is_some_and(|d| d > 0)),
            clock_deadlocks: count(&|r| r.clock_deadlock.is_some()),
            runs_with_violations: count(&|r| r.violation_count.is_some_and(|v| v > 0)),
            violations: rows.iter().filter_map(|r| r.violation_count).sum(),
            worst_min_vehicle_distance: extreme(rows, |r| r.min_vehicle_distance, true),
            worst_min_virtual_distance: extreme(rows, |r| r.min_virtual_distance, true),
            worst_tracking_ratio: extreme(rows, |r| r.worst_tracking_ratio, false),
            worst_tracking_prop3_ratio: extreme(rows, |r| r.worst_tracking_prop3_ratio, false),
            worst_tracking_peak_ratio: extreme(rows, |r| r.worst_tracking_peak_ratio, false),
            worst_speed_ratio: extreme(rows, |r| r.worst_speed_ratio, false),
            worst_input_ratio: extreme(rows, |r| r.worst_input_ratio, false),
            arrival,
            failures: rows
                .iter()
                .filter(|r| r.status != Status::Passed)
                .take(LISTED)
                .map(|r| Failure {
                    run: r.run,
                    status: r.status,
                    reason: r.reason.clone().unwrap_or_default(),
                })
                .collect(),
        }
    }

    /// Whether every run of the shard ran and passed.
    pub fn all_passed(&self) -> bool {
        self.complete() && self.passed == self.runs
    }

    /// Whether every run of the shard is summarised.
    pub fn complete(&self) -> bool {
        self.runs == self.planned
    }
}
