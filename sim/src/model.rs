//! What the engine simulates: vehicle classes, agents, settings, and the observer
//! interface through which traces watch a run.

use crate::controllers::{PlannerGains, TrackerGains};
use crate::trajectory::Trajectory;
use crate::{Real, Vector};

/// One vehicle class as the simulator sees it.
#[derive(Debug, Clone, PartialEq)]
pub struct ClassModel {
    /// A name for reports.
    pub name: String,
    /// μ, m/s².
    pub accel_bound: Real,
    /// Δ, m/s².
    pub disturbance_bound: Real,
    /// The tracker (8).
    pub tracker: TrackerGains,
    /// The planner (7).
    pub planner: PlannerGains,
    /// The tracking bound ε that the radii assume, m.
    pub epsilon: Real,
}

/// Which controller runs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Controller {
    /// Planner (7) + tracker (8).
    TwoLayer,
    /// The paper's baseline (11).
    Baseline {
        /// k_p, 1/s².
        kp: Real,
        /// k_v, 1/s.
        kv: Real,
    },
    /// The speed-matched baseline (see [`BaselineLaw::SpeedMatched`](crate::controllers::BaselineLaw::SpeedMatched)).
    BaselineMatched {
        /// k_v, 1/s.
        kv: Real,
    },
}

impl Controller {
    /// A short name for reports.
    pub fn name(&self) -> &'static str {
        match self {
            Self::TwoLayer => "two-layer",
            Self::Baseline { .. } => "baseline",
            Self::BaselineMatched { .. } => "baseline-matched",
        }
    }
}

/// Settings of a run, validated by the scenario layer.
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    /// Simulated time, s.
    pub duration: Real,
    /// The control period h (1/rate), s.
    pub control_step: Real,
    /// The planner's error tolerance per control period, m.
    pub planner_tolerance: Real,
    /// Assumption IV.2: pause a desired trajectory's clock while another virtual
    /// agent is within R_p.
    pub pause_clocks: bool,
    /// The controller.
    pub controller: Controller,
    /// r, m.
    pub safety_radius: Real,
    /// R, m.
    pub sensing_radius: Real,
    /// r_p, m.
    pub virtual_safety_radius: Real,
    /// R_p, m.
    pub virtual_sensing_radius: Real,
    /// A vehicle has arrived while within this distance of q^d, m.
    pub arrival_tolerance: Real,
    /// A vehicle that moved less than `stall_distance` for this long is stalled, s.
    pub stall_window: Real,
    /// See `stall_window`, m.
    pub stall_distance: Real,
}

/// One vehicle at t = 0.
#[derive(Debug, Clone, PartialEq)]
pub struct VehicleInit<const D: usize> {
    /// Index into the classes.
    pub class: usize,
    /// q(0) = p(0), m.
    pub start: Vector<D>,
    /// q̇(0), m/s.
    pub velocity: Vector<D>,
    /// q^d.
    pub trajectory: Trajectory<D>,
}

/// The state of one agent: vehicle and virtual agent.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Agent<const D: usize> {
    /// q, m.
    pub position: Vector<D>,
    /// q̇, m/s.
    pub velocity: Vector<D>,
    /// p, m.
    pub virtual_position: Vector<D>,
    /// τ, the desired trajectory's own clock, s.
    pub clock: Real,
    /// The last accepted planner substep, s (the next one starts from it).
    pub(super) substep: Real,
}

/// What an observer sees at each tick.
pub trait Observer<const D: usize> {
    /// Called once before the first control period, with the states at `t` (0 for
    /// a new simulation). No input has been held yet.
    fn on_start(&mut self, _t: Real, _agents: &[Agent<D>]) {}

    /// Called after every control period, with `t` its end, the states at `t`, and
    /// the inputs that were held over the period just ended.
    fn on_tick(&mut self, t: Real, agents: &[Agent<D>], inputs: &[Vector<D>]);
}

/// An observer that ignores everything.
pub struct NoObserver;

impl<const D: usize> Observer<D> for NoObserver {
    fn on_tick(&mut self, _: Real, _: &[Agent<D>], _: &[Vector<D>]) {}
}

impl<const D: usize> Agent<D> {
    /// ‖q − p‖, m.
    pub fn tracking_error(&self) -> Real {
        (self.position - self.virtual_position).norm()
    }
}

/// Agents per parallel task. A team of at most this many runs its passes over the
/// vehicles on the calling thread, in one chunk: no job for the pool (which a
/// caller outside the pool would wait for) and no per-period allocations.
pub(crate) const PER_TASK: usize = 1024;
