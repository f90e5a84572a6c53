//! What must not happen ([`Violation`]), how a run ends early (the [`Stop`] that
//! ends it), and the clock-deadlock judgement of Assumption IV.2 ([`ClockWatch`]).

use serde::Serialize;
use tether_design::{related, significant};

use crate::Real;
use crate::model::{Agent, Settings};
use crate::trajectory::Trajectory;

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

/// What the clock-deadlock judgement reads of a team at a tick.
pub(crate) struct WatchedTeam<'a, const D: usize> {
    pub(crate) settings: &'a Settings,
    pub(crate) agents: &'a [Agent<D>],
    pub(crate) trajectories: &'a [Trajectory<D>],
    /// Per agent, whether its clock was paused in the last period.
    pub(crate) paused: &'a [bool],
    /// Per agent, its last planner speed ‖w‖, m/s.
    pub(crate) planner_speed: &'a [Real],
}

/// Assumption IV.2 can stop a team for good: every moving trajectory's clock
/// paused and nobody moving (planner speeds below 10⁻³ and vehicle speeds below
/// `stall_distance / stall_window`). Watches for how long that has lasted.
#[derive(Debug, Default)]
pub(crate) struct ClockWatch {
    since: Option<Real>,
}

impl ClockWatch {
    /// The team at time `t` (s): when the stand-still began, once it has lasted
    /// the stall window.
    pub(crate) fn check<const D: usize>(
        &mut self,
        team: &WatchedTeam<'_, D>,
        t: Real,
    ) -> Option<Real> {
        let s = team.settings;
        let mut any_moving_trajectory = false;
        let all_paused = (0..team.agents.len()).all(|i| {
            if team.trajectories[i].is_moving() {
                any_moving_trajectory = true;
                team.paused[i]
            } else {
                true
            }
        });
        let still = team.agents.iter().zip(team.planner_speed).all(|(a, &w)| {
            w < 1e-3 * s.stall_distance / s.stall_window
                && a.velocity.norm() < s.stall_distance / s.stall_window
        });
        if any_moving_trajectory && all_paused && still {
            let since = *self.since.get_or_insert(t);
            (t - since >= s.stall_window).then_some(since)
        } else {
            self.since = None;
            None
        }
    }
}

/// Why a run ended before its duration: what [`crate::Simulation::step`] returns
/// and [`RunReport::stopped_early`](super::RunReport::stopped_early) keeps. Shown (and serialised) as its message.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Stop {
    /// A vehicle's input was not finite at the start of a period.
    NonFiniteInput {
        /// The vehicle.
        vehicle: usize,
        /// s.
        time: Real,
    },
    /// A vehicle's state was not finite at the end of a period.
    NonFiniteState {
        /// The vehicle.
        vehicle: usize,
        /// s.
        time: Real,
    },
    /// The planner could not keep a pair of virtual agents outside r_p.
    BarrierCrossing {
        /// The pair.
        vehicles: (usize, usize),
        /// s.
        time: Real,
    },
    /// Assumption IV.2 stopped the team for good: every moving trajectory's clock
    /// paused and nobody moving, for the stall window.
    ClockDeadlock {
        /// When it began, s.
        since: Real,
    },
}

impl std::fmt::Display for Stop {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            Self::NonFiniteInput { vehicle, time } => {
                write!(f, "non-finite input for vehicle {vehicle} at t = {time} s")
            }
            Self::NonFiniteState { vehicle, time } => {
                write!(f, "non-finite state of vehicle {vehicle} at t = {time} s")
            }
            Self::BarrierCrossing { vehicles, time } => {
                f.write_str(&Violation::BarrierCrossing { vehicles, time }.describe())
            }
            Self::ClockDeadlock { since } => write!(
                f,
                "every desired trajectory is paused by Assumption IV.2 and nobody moves \
                 (since t = {since} s)"
            ),
        }
    }
}

impl Serialize for Stop {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}
