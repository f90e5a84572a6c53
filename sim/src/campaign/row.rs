//! One row per run: every metric of its report, flat, as the results file stores it.

use serde::Serialize;

use super::spec::{Campaign, RunSpec, value_text};
use crate::metrics::RunReport;
use crate::scenario::{DesignCache, Hypotheses};
use crate::{Real, ScenarioError};

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Status {
    /// Safe, free of violations and deadlocks, every vehicle arrived.
    Passed,
    /// Ran, and something failed (the reason says what).
    Failed,
    /// Not run: the start violates the guarantee's hypotheses (the campaign does not
    /// force such runs), or the run's own draw put two vehicles where no run can
    /// start (within r, or r_p under the two-layer controller).
    Refused,
    /// Not run: this run's scenario is invalid (the reason names the field).
    Invalid,
    /// The run hit an internal error (a bug in Tether; the reason says what).
    Error,
}

impl Status {
    /// Its name in results files.
    pub fn name(self) -> &'static str {
        match self {
            Self::Passed => "passed",
            Self::Failed => "failed",
            Self::Refused => "refused",
            Self::Invalid => "invalid",
            Self::Error => "error",
        }
    }

    /// The inverse of [`Status::name`].
    pub fn from_name(s: &str) -> Option<Self> {
        [
            Self::Passed,
            Self::Failed,
            Self::Refused,
            Self::Invalid,
            Self::Error,
        ]
        .into_iter()
        .find(|k| k.name() == s)
    }
}

/// The value of one axis in a row.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum AxisValue {
    /// A numeric axis.
    Number(Real),
    /// Any other axis, as TOML text.
    Text(String),
}

/// Why a run did not pass (empty when it did).
pub fn failures(report: &RunReport) -> Vec<String> {
    let mut out = Vec::new();
    if let Some(why) = &report.stopped_early {
        out.push(format!(
            "stopped at t = {} s: {why}",
            tether_design::significant(report.time, 7)
        ));
    }
    if report.violation_count > 0 {
        out.push(format!("{} violation(s)", report.violation_count));
    }
    if let Some(t) = report.clock_deadlock {
        out.push(format!(
            "clock deadlock since t = {t} s (Assumption IV.2 paused every clock)"
        ));
    }
    if !report.deadlocked.is_empty() {
        out.push(format!(
            "deadlock: vehicles {:?} stalled away from their goals",
            report.deadlocked
        ));
    }
    if report.arrived < report.vehicles_count {
        out.push(format!(
            "{} of {} vehicles did not arrive",
            report.vehicles_count - report.arrived,
            report.vehicles_count
        ));
    }
    out
}

/// Every metric of one run. Metrics are absent (null) for runs that did not run,
/// and where the report has none (no pair came within R, say).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunRow {
    /// The run's index.
    pub run: u64,
    /// Its seed.
    pub seed: u64,
    /// Its replicate at its grid point.
    pub replicate: u64,
    /// Each axis's value, in the campaign's order.
    pub values: Vec<AxisValue>,
    /// How it ended.
    pub status: Status,
    /// Why it did not pass, `; `-separated.
    pub reason: Option<String>,
    /// Whether Props. 3-4 guarantee it (from the hypotheses check).
    pub guaranteed: Option<bool>,
    /// The controller that ran.
    pub controller: Option<String>,
    /// How many vehicles.
    pub vehicles: Option<u64>,
    /// r, m.
    pub safety_radius: Option<Real>,
    /// R, m.
    pub sensing_radius: Option<Real>,
    /// The ε behind r_p and R_p, m.
    pub epsilon: Option<Real>,
    /// Prop. 3's certified ε at the run's gains, m: the largest over its classes
    /// (absent if a class has none: (9) fails there).
    pub epsilon_prop3: Option<Real>,
    /// The peak certificate's ε_pp at the run's gains for each class's v₀, m: the
    /// largest over its classes (absent if a class has none).
    pub epsilon_peak: Option<Real>,
    /// The reversal limit ω²/(μ − Δ) no tracker with ‖u‖ ≤ μ beats, m: the
    /// largest over its classes.
    pub reversal_limit: Option<Real>,
    /// Simulated time reached, s.
    pub time: Option<Real>,
    /// Control periods.
    pub steps: Option<u64>,
    /// Planner substeps.
    pub planner_substeps: Option<u64>,
    /// Why the run stopped early.
    pub stopped_early: Option<String>,
    /// No collision, barrier crossing or non-finite state.
    pub safe: Option<bool>,
    /// Two vehicles came within r.
    pub collided: Option<bool>,
    /// The least vehicle distance (among pairs within R), m.
    pub min_vehicle_distance: Option<Real>,
    /// Its pair's first vehicle.
    pub min_vehicle_i: Option<u64>,
    /// Its pair's second vehicle.
    pub min_vehicle_j: Option<u64>,
    /// When, s.
    pub min_vehicle_time: Option<Real>,
    /// The least virtual-agent distance (among pairs within R_p), m.
    pub min_virtual_distance: Option<Real>,
    /// When, s.
    pub min_virtual_time: Option<Real>,
    /// The worst ‖q − p‖/ε, dimensionless.
    pub worst_tracking_ratio: Option<Real>,
    /// Its vehicle.
    pub worst_tracking_vehicle: Option<u64>,
    /// The worst ‖q − p‖ over Prop. 3's ε of the vehicle's class, dimensionless
    /// (over the vehicles whose class has one).
    pub worst_tracking_prop3_ratio: Option<Real>,
    /// The worst ‖q − p‖ over the peak certificate's ε_pp of the vehicle's class,
    /// dimensionless (over the vehicles whose class has one).
    pub worst_tracking_peak_ratio: Option<Real>,
    /// The worst ‖q̇‖/v̄, dimensionless.
    pub worst_speed_ratio: Option<Real>,
    /// The worst ‖u‖/μ, dimensionless.
    pub worst_input_ratio: Option<Real>,
    /// Vehicles within the arrival tolerance at the end.
    pub arrived: Option<u64>,
    /// The last arrival time, s, if all arrived.
    pub last_arrival: Option<Real>,
    /// The mean arrival time of those that arrived, s.
    pub mean_arrival: Option<Real>,
    /// Vehicles stalled away from their goals.
    pub deadlocked: Option<u64>,
    /// Since when Assumption IV.2 has stopped the team, s.
    pub clock_deadlock: Option<Real>,
    /// First violations (one per kind and vehicle or pair).
    pub violation_count: Option<u64>,
    /// The first of them, described.
    pub first_violation: Option<String>,
}

impl RunRow {
    /// The row of a run that hit an internal error.
    pub fn error(campaign: &Campaign, index: u64, reason: String) -> Self {
        Self::empty(campaign, index, Status::Error, reason)
    }

    /// A row with every metric absent.
    fn empty(campaign: &Campaign, index: u64, status: Status, reason: String) -> Self {
        Self {
            run: index,
            seed: campaign.seed(index),
            replicate: campaign.replicate(index),
            values: axis_values(campaign, index),
            status,
            reason: Some(reason),
            guaranteed: None,
            controller: None,
            vehicles: None,
            safety_radius: None,
            sensing_radius: None,
            epsilon: None,
            epsilon_prop3: None,
            epsilon_peak: None,
            reversal_limit: None,
            time: None,
            steps: None,
            planner_substeps: None,
            stopped_early: None,
            safe: None,
            collided: None,
            min_vehicle_distance: None,
            min_vehicle_i: None,
            min_vehicle_j: None,
            min_vehicle_time: None,
            min_virtual_distance: None,
            min_virtual_time: None,
            worst_tracking_ratio: None,
            worst_tracking_vehicle: None,
            worst_tracking_prop3_ratio: None,
            worst_tracking_peak_ratio: None,
            worst_speed_ratio: None,
            worst_input_ratio: None,
            arrived: None,
            last_arrival: None,
            mean_arrival: None,
            deadlocked: None,
            clock_deadlock: None,
            violation_count: None,
            first_violation: None,
        }
    }

    /// The row of a run that ran.
    pub fn from_report(
        campaign: &Campaign,
        index: u64,
        hyp: &Hypotheses,
        report: &RunReport,
    ) -> Self {
        let why = failures(report);
        let [r, big_r, ..] = hyp.radii;
        let arrivals: Vec<Real> = report
            .vehicles
            .iter()
            .filter_map(|v| v.arrival_time)
            .collect();
        let mean_arrival =
            (!arrivals.is_empty()).then(|| arrivals.iter().sum::<Real>() / arrivals.len() as Real);
        let status = if why.is_empty() {
            Status::Passed
        } else {
            Status::Failed
        };
        let mut row = Self::empty(campaign, index, status, String::new());
        row.reason = (!why.is_empty()).then(|| why.join("; "));
        row.guaranteed = Some(hyp.guaranteed);
        row.controller = Some(report.controller.clone());
        row.vehicles = Some(report.vehicles_count as u64);
        row.safety_radius = Some(r);
        row.sensing_radius = Some(big_r);
        row.epsilon = Some(hyp.epsilon);
        // Every certified bound, each where every class has it (the team's is the
        // largest), and each vehicle's error against its own class's.
        row.epsilon_prop3 = hyp.team_bound(|b| b.prop3);
        row.epsilon_peak = hyp.team_bound(|b| b.peak);
        row.reversal_limit = hyp.team_bound(|b| Some(b.reversal_limit));
        row.worst_tracking_prop3_ratio = hyp.worst_tracking_against(report, |b| b.prop3);
        row.worst_tracking_peak_ratio = hyp.worst_tracking_against(report, |b| b.peak);
        row.time = Some(report.time);
        row.steps = Some(report.steps);
        row.planner_substeps = Some(report.planner_substeps);
        row.stopped_early = report.stopped_early.map(|s| s.to_string());
        row.safe = Some(report.safe);
        // Every pair within r is within R, so the least distance says it all.
        row.collided = Some(report.min_vehicle_distance.is_some_and(|m| m.distance <= r));
        if let Some(m) = report.min_vehicle_distance {
            row.min_vehicle_distance = Some(m.distance);
            row.min_vehicle_i = Some(m.vehicles.0 as u64);
            row.min_vehicle_j = Some(m.vehicles.1 as u64);
            row.min_vehicle_time = Some(m.time);
        }
        if let Some(m) = report.min_virtual_distance {
            row.min_virtual_distance = Some(m.distance);
            row.min_virtual_time = Some(m.time);
        }
        if let Some(w) = report.worst_tracking {
            row.worst_tracking_ratio = Some(w.ratio);
            row.worst_tracking_vehicle = Some(w.vehicle as u64);
        }
        row.worst_speed_ratio = report.worst_speed.map(|w| w.ratio);
        row.worst_input_ratio = report.worst_input.map(|w| w.ratio);
        row.arrived = Some(report.arrived as u64);
        row.last_arrival = report.last_arrival;
        row.mean_arrival = mean_arrival;
        row.deadlocked = Some(report.deadlocked.len() as u64);
        row.clock_deadlock = report.clock_deadlock;
        row.violation_count = Some(report.violation_count);
        row.first_violation = report.violations.first().map(|v| v.describe());
        row
    }
}

/// Builds and runs one run of a campaign (`index` < its run count), and reduces it
/// to its row.
pub fn run_one(campaign: &Campaign, index: u64, cache: &DesignCache) -> RunRow {
    let prepared = campaign
        .run(index)
        .and_then(|spec| prepare(campaign, &spec, cache));
    match prepared {
        Err(e) => RunRow::empty(campaign, index, Status::Invalid, e.to_string()),
        Ok(Prepared::Refused(why)) => RunRow::empty(campaign, index, Status::Refused, why),
        Ok(Prepared::Ready(mut run)) => {
            let report = run.run();
            RunRow::from_report(campaign, index, &run.hypotheses, &report)
        }
    }
}

/// A run built and checked.
pub enum Prepared {
    /// Ready to run.
    Ready(Box<crate::SimRun>),
    /// Refused: the hypotheses it violates.
    Refused(String),
}

/// Builds a run and applies the campaign's policy on violated hypotheses.
pub fn prepare(
    campaign: &Campaign,
    spec: &RunSpec,
    cache: &DesignCache,
) -> Result<Prepared, ScenarioError> {
    let run = match spec.scenario.build_with(cache) {
        Ok(run) => run,
        // The run's own draw put two vehicles where no run can start: an outcome of
        // the seed, not an error in the file (which was checked with the base seed's
        // draw when the campaign was loaded).
        Err(ScenarioError::Start {
            field,
            reason,
            random: true,
        }) => {
            return Ok(Prepared::Refused(format!(
                "cannot run even with `force`: `{field}`: {reason}"
            )));
        }
        Err(e) => return Err(e),
    };
    if !run.hypotheses.violations.is_empty() && !campaign.file.force {
        return Ok(Prepared::Refused(format!(
            "the start violates the guarantee's hypotheses (set `force = true` to run it): {}",
            run.hypotheses.violations.join("; ")
        )));
    }
    Ok(Prepared::Ready(Box::new(run)))
}

/// The axis values of a run, typed as the results file stores them: a number on a
/// numeric axis, else the value's TOML text.
pub fn axis_values(campaign: &Campaign, index: u64) -> Vec<AxisValue> {
    campaign
        .axis_values(index)
        .into_iter()
        .enumerate()
        .map(|(a, v)| match v {
            toml::Value::Float(x) if campaign.axis_is_numeric(a) => AxisValue::Number(*x),
            toml::Value::Integer(k) if campaign.axis_is_numeric(a) => AxisValue::Number(*k as Real),
            other => AxisValue::Text(value_text(other)),
        })
        .collect()
}
