//! The state of a run: [`Simulation`]'s fields, which the passes (`vehicle_pass`,
//! `pair_search`, `island_pass`) read and write and `engine` steps.

use super::geometry::Verlet;
use super::planner_step::IslandScratch;
use crate::disturbance::Disturbance;
use crate::islands::Islands;
use crate::metrics::{ClockWatch, Metrics};
use crate::model::{Agent, ClassModel, Settings};
use crate::neighbours::{NeighbourGrid, Pair};
use crate::trajectory::Trajectory;
use crate::{Real, Vector};

/// A simulation of one scenario in D dimensions.
pub struct Simulation<const D: usize> {
    pub(super) settings: Settings,
    pub(super) classes: Vec<ClassModel>,
    pub(super) trajectories: Vec<Trajectory<D>>,
    pub(super) class_of: Vec<u32>,
    pub(super) disturbance: Disturbance<D>,
    pub(super) agents: Vec<Agent<D>>,
    pub(super) inputs: Vec<Vector<D>>,
    pub(super) accels: Vec<Vector<D>>,
    pub(super) time: Real,
    pub(super) steps: u64,
    pub(super) metrics: Metrics<D>,
    /// The neighbour search, keeping the virtual agents' sorted order.
    pub(super) grid: NeighbourGrid,
    /// The vehicles' sorted order, for the same search.
    pub(super) vehicle_order: Vec<u32>,
    /// Whether `pairs` holds the virtual pairs the next period needs.
    pub(super) next_pairs_ready: bool,
    /// The vehicles' Verlet list, while it serves.
    pub(super) verlet: Option<Verlet<D>>,
    /// Whether the layers may share their pair search (always, but in the tests
    /// that compare it with the separate searches).
    pub(super) shared_search: bool,
    /// Whether small teams and few islands may take their shortcuts (the passes and
    /// islands on the calling thread, the fused pass): always, but in the tests that
    /// compare them with the general paths.
    pub(super) shortcuts: bool,
    /// Whether the planner integrates the sliding modes it recognises as Filippov's
    /// solutions (always, but in the tests that compare them with the error floor).
    pub(super) filippov: bool,
    /// A planted bug, for the tests of `tether verify search` only (see
    /// [`Self::plant_barrier_hole`]): false in every real run.
    pub(super) barrier_hole: bool,
    /// How much farther than the planner's reach every pair of virtual agents was
    /// at the last search that found none within it, less 2 ω_max h for each period
    /// since (each moves at most ω_max h a period while none is in an island): while
    /// positive, no pair is within reach and the search is skipped (teams of at most
    /// [`FEW`](crate::neighbours::FEW) only, see [`clearance`](pair_search::clearance)).
    pub(super) virtual_clear: Real,
    /// The same for the vehicles and the cutoff of the distance metrics, less twice
    /// the farthest any vehicle moved in each period since.
    pub(super) vehicle_clear: Real,
    /// Whether the last period left every state finite and below 1e300 in size, so
    /// that every q − p is finite and so every saturated two-layer input: only then
    /// may inputs and moves share one pass (a non-finite input must stop the run
    /// before anything moves).
    pub(super) fusable: bool,
    pub(super) pairs: Vec<Pair>,
    pub(super) islands: Islands,
    /// The buffers of the islands integrated on this thread.
    pub(super) island_scratch: IslandScratch<D>,
    /// Per agent, whether its clock was paused in the last period, and its last
    /// planner speed ‖w‖: kept only where the clock-deadlock check needs them.
    pub(super) paused: Vec<bool>,
    pub(super) planner_speed: Vec<Real>,
    pub(super) clock_watch: ClockWatch,
    /// max over vehicles of v^d + ρ: how fast any virtual agent can move, m/s.
    pub(super) omega_max: Real,
    /// Whether any desired trajectory moves (has a clock that matters).
    pub(super) any_moving: bool,
}
