//! What a run reports: the closest pairs, the worst bounds, the violations and each
//! vehicle's outcome, as serialisable data ([`RunReport`]).

use serde::Serialize;

use super::stop::{Stop, Violation};
use crate::Real;

/// A pair of vehicles at a time.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PairAt {
    /// The distance, m.
    pub distance: Real,
    /// The two vehicles (indices, the smaller first).
    pub vehicles: (usize, usize),
    /// When, s.
    pub time: Real,
}

/// The worst value of a per-vehicle quantity against its bound: ‖q − p‖ against ε
/// (m), ‖q̇‖ against v̄ (m/s) or ‖u‖ against μ (m/s²).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct WorstAt {
    /// Which vehicle (its index in the scenario).
    pub vehicle: usize,
    /// The value, in the quantity's unit.
    pub value: Real,
    /// Its bound, same unit.
    pub bound: Real,
    /// value / bound, dimensionless (below 1 within the bound).
    pub ratio: Real,
    /// When, s.
    pub time: Real,
}

/// What happened to one vehicle.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VehicleReport {
    /// Its class.
    pub class: String,
    /// The time after which it stayed within the arrival tolerance of q^d, s.
    pub arrival_time: Option<Real>,
    /// ‖q − q^d‖ at the end, m.
    pub final_goal_error: Real,
    /// max ‖q − p‖ over the run (two-layer), m.
    pub max_tracking_error: Real,
    /// max ‖q̇‖, m/s.
    pub max_speed: Real,
    /// max ‖u‖, m/s².
    pub max_input: Real,
    /// Stalled away from q^d at the end.
    pub deadlocked: bool,
}

/// The report of a run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunReport {
    /// Which controller ran.
    pub controller: String,
    /// How many vehicles.
    pub vehicles_count: usize,
    /// Simulated time reached, s.
    pub time: Real,
    /// Control periods run.
    pub steps: u64,
    /// Planner substeps taken, over all islands and lone agents.
    pub planner_substeps: u64,
    /// Why the run stopped early, if it did.
    pub stopped_early: Option<Stop>,
    /// The closest two vehicles came (among pairs within R), if any came within R.
    pub min_vehicle_distance: Option<PairAt>,
    /// The closest two virtual agents came (two-layer), if any came within R_p.
    pub min_virtual_distance: Option<PairAt>,
    /// The worst ‖q − p‖/ε (two-layer).
    pub worst_tracking: Option<WorstAt>,
    /// The worst ‖q̇‖/v̄ (two-layer).
    pub worst_speed: Option<WorstAt>,
    /// The worst ‖u‖/μ.
    pub worst_input: Option<WorstAt>,
    /// How many vehicles ended within the arrival tolerance.
    pub arrived: usize,
    /// The latest arrival time, s, if all arrived.
    pub last_arrival: Option<Real>,
    /// Vehicles stalled away from q^d at the end.
    pub deadlocked: Vec<usize>,
    /// Assumption IV.2 stopped the team (every clock paused, nobody moving) since
    /// this time, s.
    pub clock_deadlock: Option<Real>,
    /// No collision, no barrier crossing, no non-finite state.
    pub safe: bool,
    /// Violations: the first of each kind per vehicle (or pair), at most 1,000 listed.
    pub violations: Vec<Violation>,
    /// How many such first violations, listed or not.
    pub violation_count: u64,
    /// Per vehicle.
    pub vehicles: Vec<VehicleReport>,
}
