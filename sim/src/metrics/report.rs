//! What a run reports: the closest pairs, the worst bounds, the violations and each
//! vehicle's outcome, as serialisable data ([`RunReport`]).

use serde::Serialize;
use tether_design::{related, significant};

use super::Stop;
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

/// Something that must not happen.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum Violation {
    /// `‖q_i − q_j‖ ≤ r` (first time for the pair).
    Collision {
        /// The pair.
        vehicles: (usize, usize),
        /// When, s.
        time: Real,
        /// The distance, m.
        distance: Real,
    },
    /// The planner could not keep a virtual pair outside r_p (the run stops).
    BarrierCrossing {
        /// The pair.
        vehicles: (usize, usize),
        /// When, s.
        time: Real,
    },
    /// `‖q − p‖ ≥ ε` (first time for the vehicle).
    TrackingBound {
        /// The vehicle.
        vehicle: usize,
        /// When, s.
        time: Real,
        /// ‖q − p‖, m.
        error: Real,
        /// ε, m.
        epsilon: Real,
    },
    /// `‖q̇‖ > v̄` (first time for the vehicle).
    SpeedBound {
        /// The vehicle.
        vehicle: usize,
        /// When, s.
        time: Real,
        /// ‖q̇‖, m/s.
        speed: Real,
        /// v̄, m/s.
        bound: Real,
    },
    /// `‖u‖ > μ` (first time for the vehicle).
    InputBound {
        /// The vehicle.
        vehicle: usize,
        /// When, s.
        time: Real,
        /// ‖u‖, m/s².
        input: Real,
        /// μ, m/s².
        bound: Real,
    },
    /// A state or input became NaN or infinite (the run stops).
    NonFinite {
        /// The vehicle.
        vehicle: usize,
        /// When, s.
        time: Real,
    },
}

impl Violation {
    /// A one-line description.
    pub fn describe(&self) -> String {
        match self {
            Self::Collision {
                vehicles: (i, j),
                time,
                distance,
            } => {
                format!(
                    "collision: vehicles {i} and {j} at {} m (≤ r) at t = {time:.4} s",
                    significant(*distance, 6)
                )
            }
            Self::BarrierCrossing {
                vehicles: (i, j),
                time,
            } => format!(
                "virtual agents {i} and {j} would cross r_p at t = {time:.6} s: step refinement \
                 could not keep them outside"
            ),
            Self::TrackingBound {
                vehicle,
                time,
                error,
                epsilon,
            } => {
                let (e, bound) = related(*error, *epsilon, false);
                format!(
                    "tracking bound: vehicle {vehicle} at ‖q − p‖ = {e} m ≥ ε = {bound} m at t = {time:.4} s"
                )
            }
            Self::SpeedBound {
                vehicle,
                time,
                speed,
                bound,
            } => {
                let (v, bound) = related(*speed, *bound, true);
                format!(
                    "speed bound: vehicle {vehicle} at ‖q̇‖ = {v} m/s > v̄ = {bound} m/s at t = {time:.4} s"
                )
            }
            Self::InputBound {
                vehicle,
                time,
                input,
                bound,
            } => {
                let (u, bound) = related(*input, *bound, true);
                format!(
                    "input bound: vehicle {vehicle} at ‖u‖ = {u} m/s² > μ = {bound} m/s² at t = {time:.4} s"
                )
            }
            Self::NonFinite { vehicle, time } => {
                format!("non-finite state or input of vehicle {vehicle} at t = {time:.6} s")
            }
        }
    }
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
