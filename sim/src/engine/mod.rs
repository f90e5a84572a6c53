//! The time-stepping engine: one control period at a time.
//!
//! Per period `[t, t + h]` (two-layer controller):
//!
//! 1. **tracker**: every vehicle's input (8) from its state at `t`, held over the
//!    period (zero-order hold), and its disturbance, sampled at `t` and held;
//! 2. **neighbours**: the pairs of virtual agents closer than `R_p + 2ω_max h` (the
//!    only pairs that can interact during the period), grouped into islands;
//! 3. **planner**: each island integrates (7) over the period with its own adaptive
//!    substeps (Bogacki–Shampine 3(2), and a barrier check that no pair's
//!    straight-line motion comes within r_p), holding a member spinning round a
//!    point of g = 0 at that point and sliding a pair along R_p where the field
//!    drives it onto the sphere from both sides (Filippov's solutions, see
//!    `crate::capture`); agents in no island integrate alone (explicit midpoint
//!    with an embedded Euler error estimate: their field is smooth);
//! 4. **dynamics**: the exact solution of `q̈ = u + d` for constant `u + d`;
//! 5. **metrics**: distances (vehicle pairs at their closest point within the period),
//!    bounds, arrivals, stalls, violations.
//!
//! Everything that runs in parallel (tracker, islands, lone agents, pair search)
//! writes only its own outputs and sums in a fixed order, so results are the same
//! bit for bit whatever the thread count.
//!
//! # How the stages run
//!
//! The stages are the paper's; their execution is fused for speed, with the same
//! floating-point operations in the same order, so results do not depend on it:
//!
//! - one pass over the vehicles computes the inputs (1) and records the bounds at
//!   `t`, and the arrivals and stalls left pending from the end of the last period
//!   (the state has not changed since);
//! - one pass integrates the lone agents (3), moves every vehicle (4) and notes the
//!   bounding boxes and the largest ‖q − p‖; in a period with no island (step 2 runs
//!   first, from positions that step 1 does not change) both passes are one, once a
//!   period has shown every state finite (see `Simulation::fusable`);
//! - teams of at most [`PER_TASK`] vehicles run these passes, and islands run when
//!   there are at most [`ISLANDS_PER_TASK`] of them, on the calling thread, with no
//!   job for the pool and no per-period allocations; up to 16 points are paired
//!   without a grid, in the grid search's order (a test checks that these shortcuts
//!   give the general paths' reports);
//! - the pair searches of both layers share one candidate list (two-layer): a
//!   Verlet list of vehicle pairs, kept while no vehicle has moved far from where
//!   it was made. Virtual pairs are vehicle pairs within `reach + 2 e_max`, so they
//!   are among its candidates too. Only the order of the search matters for the
//!   results (the planner's sums, ties of the least distance, the list of
//!   collisions), and the pairs are put back in that order
//!   ([`crate::neighbours::Frame`]'s ranks). Where the premises fail (large
//!   tracking errors, huge coordinates, the baseline), the separate grid searches
//!   run instead.

mod pair_search;

use rayon::prelude::*;

use crate::capture::{Capture, Slide};
use crate::controllers::{
    BaselineLaw, PlannerGains, TrackerGains, barrier_gradient, baseline_input, planner_velocity,
    tracker_input,
};
use crate::disturbance::Disturbance;
use crate::islands::Islands;
use crate::metrics::{Metrics, RunReport, VehicleMetrics, Violation};
use crate::neighbours::{FEW, Frame, NeighbourGrid, Pair, include};
use crate::potential::segment_min_distance2;
use crate::trajectory::Trajectory;
use crate::{Real, Vector};
use pair_search::closest_in_period;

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
    /// The speed-matched baseline (see [`BaselineLaw::SpeedMatched`]).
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
    substep: Real,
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

/// The read-only context the planner needs.
struct PlannerContext<'a, const D: usize> {
    trajectories: &'a [Trajectory<D>],
    class_of: &'a [u32],
    classes: &'a [ClassModel],
    inner2: Real,
    outer2: Real,
    pause: bool,
    control_step: Real,
    tolerance: Real,
    /// See [`Capture::radius`].
    capture_radius: Real,
    /// Whether the capture rules of [`crate::capture`] apply (always, but in the
    /// tests that compare them with the error floor alone).
    filippov: bool,
}

/// The result of integrating one island over a period.
#[derive(Clone, Default)]
struct Advance<const D: usize> {
    positions: Vec<Vector<D>>,
    clocks: Vec<Real>,
    paused: Vec<bool>,
    speeds: Vec<Real>,
    substep: Real,
    substeps: u32,
    closest: Option<(Real, u32, u32, Real)>,
}

/// Agents per parallel task. A team of at most this many runs its passes over the
/// vehicles on the calling thread, in one chunk: no job for the pool (which a
/// caller outside the pool would wait for) and no per-period allocations.
pub(crate) const PER_TASK: usize = 1024;
/// Lone agents planned side by side (see `PlannerContext::advance_lone_block`).
const BLOCK: usize = 8;
/// Islands per parallel task (an island's work is larger than an agent's).
const ISLANDS_PER_TASK: usize = 8;

/// The capture radius of [`crate::capture`], as a fraction of ω_max h (the farthest a
/// virtual agent moves in a period), or the planner tolerance if that is larger:
/// 5e-6 m at 0.5 m/s and 1 kHz. A member may jump onto its point of g = 0 by at most
/// this, and a pair slides along R_p only within this of it. A member spinning round
/// that point at the error floor stays 1e-6 to 1e-5 m from it, and a pair chattering
/// across R_p about 1e-6 m from the sphere (measured on the four-corner Monte Carlo),
/// so the floor's error is of that size already; the exact solution converges to
/// the point, and stays on the sphere.
const CAPTURE_REACH: Real = 1e-2;
/// The smallest substep a barrier rejection may reach, as a fraction of h.
const BARRIER_FLOOR: Real = 1e-10;
/// Below this fraction of h the error test is waived. The planner's field jumps where
/// η switches on or off (at R_p) or turns over (at g = 0). The sliding modes that
/// the capture rules recognise are integrated as Filippov's solutions; anywhere else
/// that no step size meets the error test (a slide with several pairs at once, a
/// spin in 3-D, a crossing), the substep stays at this floor (1 µs at 1 kHz), so the
/// chattering it leaves is below ω_max·1e-3·h per substep (5e-7 m at ω = 0.5 m/s
/// and 1 kHz).
const ERROR_FLOOR: Real = 1e-3;

impl<'a, const D: usize> PlannerContext<'a, D> {
    fn new(
        s: &Settings,
        trajectories: &'a [Trajectory<D>],
        class_of: &'a [u32],
        classes: &'a [ClassModel],
        (omega_max, filippov): (Real, bool),
    ) -> Self {
        Self {
            trajectories,
            class_of,
            classes,
            inner2: s.virtual_safety_radius.powi(2),
            outer2: s.virtual_sensing_radius.powi(2),
            pause: s.pause_clocks,
            control_step: s.control_step,
            tolerance: s.planner_tolerance,
            capture_radius: s
                .planner_tolerance
                .max(CAPTURE_REACH * omega_max * s.control_step),
            filippov,
        }
    }

    fn gains(&self, i: u32) -> &PlannerGains {
        &self.classes[self.class_of[i as usize] as usize].planner
    }

    /// Member k's (agent i's) w at `p` and clock `tau`, given its barrier sum and
    /// whether η is on, with its clock's rate (0 while Assumption IV.2 pauses it).
    #[inline]
    fn field(
        &self,
        i: u32,
        p: &Vector<D>,
        tau: Real,
        barrier: &Vector<D>,
        in_range: bool,
    ) -> (Vector<D>, Real) {
        let (goal, goal_velocity, rate) = self.desired(i, tau, in_range);
        let w = planner_velocity(p, &goal, &goal_velocity, barrier, in_range, self.gains(i));
        (w.velocity, rate)
    }

    /// Agent i's desired point and velocity at clock `tau`, and its clock's rate:
    /// velocity and rate 0 while Assumption IV.2 pauses it (a neighbour in range).
    #[inline]
    fn desired(&self, i: u32, tau: Real, in_range: bool) -> (Vector<D>, Vector<D>, Real) {
        let (goal, goal_velocity) = self.trajectories[i as usize].sample(tau);
        if self.pause && in_range {
            (goal, Vector::<D>::zeros(), 0.0)
        } else {
            (goal, goal_velocity, 1.0)
        }
    }

    /// w for every member at positions `p` and clocks `clock`, with each member's
    /// barrier sum, whether a neighbour is within R_p and its clock's rate; pair
    /// `slide` (an index into `pairs`) slides along R_p (see [`Slide`]).
    #[allow(clippy::too_many_arguments)]
    fn velocities(
        &self,
        members: &[u32],
        pairs: &[(u32, u32)],
        p: &[Vector<D>],
        clock: &[Real],
        slide: Option<usize>,
        (grad, in_range, rate): (&mut [Vector<D>], &mut [bool], &mut [Real]),
        w: &mut [Vector<D>],
    ) {
        grad.fill(Vector::<D>::zeros());
        in_range.fill(false);
        for (n, &(a, b)) in pairs.iter().enumerate() {
            let off = p[a as usize] - p[b as usize];
            if off.norm_squared() < self.outer2 {
                let g = barrier_gradient(&off, self.inner2, self.outer2);
                grad[a as usize] += g;
                grad[b as usize] -= g; // (3): antisymmetric
                if slide != Some(n) {
                    in_range[a as usize] = true;
                    in_range[b as usize] = true;
                }
            }
        }
        for (k, &i) in members.iter().enumerate() {
            (w[k], rate[k]) = self.field(i, &p[k], clock[k], &grad[k], in_range[k]);
        }
        if let Some(n) = slide {
            let (a, b) = (pairs[n].0 as usize, pairs[n].1 as usize);
            let inside = [a, b].map(|k| self.field(members[k], &p[k], clock[k], &grad[k], true));
            let off = p[a] - p[b];
            let lambda = Slide::weight(
                off.dot(&(w[a] - w[b])),
                off.dot(&(inside[0].0 - inside[1].0)),
                off.norm_squared() < self.outer2,
            );
            for (k, (w_in, rate_in)) in [a, b].into_iter().zip(inside) {
                w[k] = w_in * lambda + w[k] * (1.0 - lambda);
                rate[k] = rate_in * lambda + rate[k] * (1.0 - lambda);
                in_range[k] |= lambda > 0.0;
            }
        }
    }

    /// The first pair of the island that slides along R_p at `p` (see [`Slide`]),
    /// given the barrier sums `grad` there; never one with a captured member.
    fn find_slide(
        &self,
        members: &[u32],
        pairs: &[(u32, u32)],
        p: &[Vector<D>],
        clock: &[Real],
        grad: &[Vector<D>],
        captured: &[bool],
    ) -> Option<usize> {
        if !self.filippov {
            return None;
        }
        let reach = self.capture_radius;
        let sensing = self.outer2.sqrt();
        // Whether member k has a neighbour within R_p other than by pair n.
        let others_in = |k: usize, n: usize| {
            pairs.iter().enumerate().any(|(o, &(a, b))| {
                o != n
                    && (a as usize == k || b as usize == k)
                    && (p[a as usize] - p[b as usize]).norm_squared() < self.outer2
            })
        };
        pairs.iter().enumerate().position(|(n, &(a, b))| {
            let (a, b) = (a as usize, b as usize);
            let off = p[a] - p[b];
            if captured[a] || captured[b] || (off.norm() - sensing).abs() > reach {
                return false;
            }
            let (held_a, held_b) = (others_in(a, n), others_in(b, n));
            if held_a && held_b {
                return false; // the pair switches nobody's η: no jump
            }
            let [out_a, out_b] = [(a, held_a), (b, held_b)]
                .map(|(k, held)| self.field(members[k], &p[k], clock[k], &grad[k], held).0);
            let [in_a, in_b] =
                [a, b].map(|k| self.field(members[k], &p[k], clock[k], &grad[k], true).0);
            Slide::slides(off.dot(&(out_a - out_b)), off.dot(&(in_a - in_b)))
        })
    }

    /// Whether every pair stays farther than r_p along the straight motion `a → b`;
    /// returns the first offending pair otherwise.
    fn barrier_holds(
        &self,
        pairs: &[(u32, u32)],
        a: &[Vector<D>],
        b: &[Vector<D>],
    ) -> Result<(), (u32, u32)> {
        for &(i, j) in pairs {
            let d0 = a[i as usize] - a[j as usize];
            let d1 = b[i as usize] - b[j as usize];
            if segment_min_distance2(&d0, &d1) <= self.inner2 {
                return Err((i, j));
            }
        }
        Ok(())
    }

    /// Integrates one agent with no neighbour in reach over the period, in place:
    /// no barrier, no η and no paused clock, so its field is smooth and mild, and the
    /// explicit midpoint rule with the embedded Euler step as its error estimate
    /// (two evaluations a substep, against the islands' three) meets the tolerance
    /// in one substep a period. Returns the substeps taken and the last ‖w‖.
    fn advance_lone(&self, i: usize, a: &mut Agent<D>) -> (u32, Real) {
        let h_total = self.control_step;
        let trajectory = &self.trajectories[i];
        let gains = self.gains(i as u32);
        let zero = Vector::<D>::zeros();
        let field = |p: &Vector<D>, tau: Real| {
            let (goal, goal_velocity) = trajectory.sample(tau);
            planner_velocity(p, &goal, &goal_velocity, &zero, false, gains).velocity
        };
        let mut h = a.substep.min(h_total);
        let (mut done, mut substeps) = (0.0, 0);
        let mut last_w = None;
        let mut w0 = field(&a.virtual_position, a.clock);
        while done < h_total {
            let hs = h.min(h_total - done);
            let half = a.virtual_position + w0 * (0.5 * hs);
            let w1 = field(&half, a.clock + 0.5 * hs);
            let err = (w1 - w0).norm() * hs; // Euler vs midpoint
            let allowed = self.tolerance * hs / h_total;
            if err > allowed && hs > ERROR_FLOOR * h_total {
                h = hs * (0.9 * allowed / err).max(0.2);
                continue;
            }
            a.virtual_position += w1 * hs;
            a.clock += hs;
            done += hs;
            substeps += 1;
            last_w = Some(w1);
            h = if err > 0.0 {
                hs * (0.9 * allowed / err).clamp(0.2, 2.0)
            } else {
                2.0 * hs
            };
            h = h.max(ERROR_FLOOR * h_total);
            if done < h_total {
                w0 = field(&a.virtual_position, a.clock);
            }
        }
        a.substep = h.min(h_total);
        (substeps, last_w.map_or(0.0, |w| w.norm()))
    }

    /// [`Self::advance_lone`] for the agents `block` (numbered from `first`) marked
    /// `lone`, into `out`. Most take one full substep: those first steps are taken
    /// side by side, stage by stage (so the processor overlaps the agents' chains of
    /// roots and divisions), with the same operations in the same order as
    /// [`Self::advance_lone`]; any other agent, or one whose step is rejected, runs
    /// that from its start.
    fn advance_lone_block(
        &self,
        first: usize,
        block: &mut [Agent<D>],
        lone: &[bool; BLOCK],
        out: &mut [(u32, Real); BLOCK],
    ) {
        let h_total = self.control_step;
        let hs = h_total; // a full first substep: h_total − 0
        let zero = Vector::<D>::zeros();
        let field = |i: usize, p: &Vector<D>, tau: Real| {
            let (goal, goal_velocity) = self.trajectories[i].sample(tau);
            planner_velocity(p, &goal, &goal_velocity, &zero, false, self.gains(i as u32)).velocity
        };
        let mut full = [false; BLOCK];
        let (mut w0, mut w1) = ([zero; BLOCK], [zero; BLOCK]);
        for (k, a) in block.iter().enumerate() {
            full[k] = lone[k] && a.substep.min(h_total) == h_total;
            if full[k] {
                w0[k] = field(first + k, &a.virtual_position, a.clock);
            }
        }
        for (k, a) in block.iter().enumerate() {
            if full[k] {
                let half = a.virtual_position + w0[k] * (0.5 * hs);
                w1[k] = field(first + k, &half, a.clock + 0.5 * hs);
            }
        }
        for (k, a) in block.iter_mut().enumerate() {
            if !lone[k] {
                continue;
            }
            if full[k] {
                let err = (w1[k] - w0[k]).norm() * hs;
                let allowed = self.tolerance * hs / h_total;
                if !(err > allowed && hs > ERROR_FLOOR * h_total) {
                    a.virtual_position += w1[k] * hs;
                    a.clock += hs;
                    let h = if err > 0.0 {
                        hs * (0.9 * allowed / err).clamp(0.2, 2.0)
                    } else {
                        2.0 * hs
                    };
                    a.substep = h.max(ERROR_FLOOR * h_total).min(h_total);
                    out[k] = (1, w1[k].norm());
                    continue;
                }
            }
            out[k] = self.advance_lone(first + k, a);
        }
    }

    /// The capture rule of [`crate::capture`] for the island's `pairs`.
    fn capture<'p>(&self, pairs: &'p [(u32, u32)]) -> Capture<'p> {
        Capture {
            pairs,
            inner2: self.inner2,
            outer2: self.outer2,
            tolerance: self.tolerance,
            radius: self.capture_radius,
        }
    }

    /// Marks in `captured` the members that the capture rule holds at `p` (with
    /// `grad`, `range` and `w` the field there), skipping those `released`; returns
    /// whether any is.
    #[allow(clippy::too_many_arguments)]
    fn find_captures(
        &self,
        members: &[u32],
        pairs: &[(u32, u32)],
        p: &[Vector<D>],
        clock: &[Real],
        (grad, range, w): (&[Vector<D>], &[bool], &[Vector<D>]),
        released: &[bool],
        captured: &mut [bool],
    ) -> bool {
        captured.fill(false);
        if D != 2 || !self.filippov {
            return false;
        }
        let capture = self.capture(pairs);
        let mut any = false;
        for (k, &i) in members.iter().enumerate() {
            if released[k] || !range[k] {
                continue;
            }
            let (goal, goal_velocity, _) = self.desired(i, clock[k], true); // in range
            let gains = self.gains(i);
            captured[k] =
                capture.captures(k, p, &goal, &goal_velocity, &grad[k], w, gains, captured);
            any |= captured[k];
        }
        any
    }

    /// Puts every captured member of `stage` at its point of g = 0 (its desired
    /// point at `clock`), the free members where `stage` has them; returns the first
    /// member for which that fails.
    fn hold_captured(
        &self,
        members: &[u32],
        pairs: &[(u32, u32)],
        captured: &[bool],
        stage: &mut [Vector<D>],
        clock: impl Fn(usize) -> Real,
    ) -> Result<(), usize> {
        let capture = self.capture(pairs);
        for (k, &i) in members.iter().enumerate() {
            if captured[k] {
                let (goal, _) = self.trajectories[i as usize].sample(clock(k));
                stage[k] = capture.equilibrium(k, &stage[k], &goal, stage).ok_or(k)?;
            }
        }
        Ok(())
    }

    /// One stage of a substep at `stage` (clocks `clock`): puts the captured members
    /// at their points of g = 0, checks every pair's straight motion from `p`
    /// against r_p, and evaluates the field there (with pair `slide` sliding) into
    /// `field` and `w`.
    /// Fails with the first pair that comes within r_p, or the first captured
    /// member that cannot be held.
    #[allow(clippy::too_many_arguments)]
    fn stage(
        &self,
        members: &[u32],
        pairs: &[(u32, u32)],
        p: &[Vector<D>],
        (stage, clock): (&mut [Vector<D>], &[Real]),
        (captured, slide): (Option<&[bool]>, Option<usize>),
        field: (&mut [Vector<D>], &mut [bool], &mut [Real]),
        w: &mut [Vector<D>],
    ) -> Result<(), StageFailure> {
        if let Some(captured) = captured {
            self.hold_captured(members, pairs, captured, stage, |k| clock[k])
                .map_err(StageFailure::Release)?;
        }
        self.barrier_holds(pairs, p, stage)
            .map_err(|(a, b)| StageFailure::Crossing(a, b))?;
        self.velocities(members, pairs, stage, clock, slide, field, w);
        Ok(())
    }

    /// Integrates the members over `[t0, t0 + h]`, into `s.out`: Bogacki–Shampine
    /// 3(2) on each member's state (p, τ), τ running at rate 1 unless Assumption
    /// IV.2 pauses it, with the captured members held at their points of g = 0 at
    /// every stage and a pair sliding along R_p moved by Filippov's field (see
    /// [`Slide`]). The tableau: stages at 0, h/2 and 3h/4, the third-order point
    /// `p + h(2k₁ + 3k₂ + 4k₃)/9`, and the field there, k₄, which is the next
    /// substep's k₁ (first same as last); the local error estimate is the distance
    /// to the embedded second-order point, `h‖−5k₁/72 + k₂/12 + k₃/9 − k₄/8‖`.
    fn advance(
        &self,
        members: &[u32],
        pairs: &[(u32, u32)],
        agents: &[Agent<D>],
        t0: Real,
        s: &mut IslandScratch<D>,
    ) -> Result<(), Violation> {
        let m = members.len();
        let h_total = self.control_step;
        s.resize(m);
        let IslandScratch {
            grad,
            k: [k1, k2, k3, k4],
            range: [r1, r2, r3, r4],
            rate: [q1, q2, q3, q4],
            stage,
            stage_clock,
            next,
            next_clock,
            captured,
            released,
            out,
        } = s;
        let (p, clock, paused) = (&mut out.positions, &mut out.clocks, &mut out.paused);
        for (k, &i) in members.iter().enumerate() {
            let a = &agents[i as usize];
            (p[k], clock[k], paused[k]) = (a.virtual_position, a.clock, false);
        }
        released.fill(false);
        let mut h = members
            .iter()
            .map(|&i| agents[i as usize].substep)
            .fold(h_total, Real::min);
        let mut done = 0.0;
        let mut substeps = 0;
        let mut closest: Option<(Real, u32, u32, Real)> = None;
        // The field at the start of the substep: k1, r1, q1 and `grad`, with the
        // pair `slide` sliding.
        let mut slide = None;
        self.velocities(members, pairs, p, clock, slide, (grad, r1, q1), k1);
        let mut any_captured =
            self.find_captures(members, pairs, p, clock, (grad, r1, k1), released, captured);
        // Whether `grad` holds the barrier sums at p (not after a rejection).
        let mut fresh = true;
        while done < h_total {
            let hs = h.min(h_total - done);
            // Slides start and end only between substeps.
            if std::mem::take(&mut fresh) {
                let sliding = self.find_slide(members, pairs, p, clock, grad, captured);
                if sliding != slide {
                    slide = sliding;
                    self.velocities(members, pairs, p, clock, slide, (grad, r1, q1), k1);
                }
            }
            let held = (any_captured.then_some(&captured[..]), slide);
            // A captured member starts each stage from where it is; `stage` moves it.
            let attempt = 'attempt: {
                let at = (&mut stage[..], &mut stage_clock[..]);
                stage_start((p, clock, captured), (k1, q1), 0.5 * hs, at);
                let at = (&mut stage[..], &stage_clock[..]);
                if let Err(e) = self.stage(members, pairs, p, at, held, (grad, r2, q2), k2) {
                    break 'attempt Err(e);
                }
                let at = (&mut stage[..], &mut stage_clock[..]);
                stage_start((p, clock, captured), (k2, q2), 0.75 * hs, at);
                let at = (&mut stage[..], &stage_clock[..]);
                if let Err(e) = self.stage(members, pairs, p, at, held, (grad, r3, q3), k3) {
                    break 'attempt Err(e);
                }
                for k in 0..m {
                    next[k] = if captured[k] {
                        p[k]
                    } else {
                        p[k] + (k1[k] * (2.0 / 9.0) + k2[k] * (1.0 / 3.0) + k3[k] * (4.0 / 9.0))
                            * hs
                    };
                    let rate = 2.0 / 9.0 * q1[k] + 1.0 / 3.0 * q2[k] + 4.0 / 9.0 * q3[k];
                    next_clock[k] = clock[k] + rate * hs;
                }
                let at = (&mut next[..], &next_clock[..]);
                self.stage(members, pairs, p, at, held, (grad, r4, q4), k4)
            };
            match attempt {
                Ok(()) => {}
                // The capture rule failed for member k: redo the substep with it free.
                Err(StageFailure::Release(k)) => {
                    (released[k], captured[k]) = (true, false);
                    any_captured = captured.iter().any(|&c| c);
                    continue;
                }
                Err(StageFailure::Crossing(a, b)) => {
                    if hs <= BARRIER_FLOOR * h_total {
                        let (i, j) = (members[a as usize], members[b as usize]);
                        return Err(Violation::BarrierCrossing {
                            vehicles: (i.min(j) as usize, i.max(j) as usize),
                            time: t0 + done,
                        });
                    }
                    h = 0.25 * hs;
                    continue;
                }
            }
            // The local error of the free members (a captured one solves g = 0). √ is
            // monotone and correctly rounded: the largest norm is √ of the largest square.
            let err = (0..m)
                .filter(|&k| !captured[k])
                .map(|k| {
                    (k1[k] * (-5.0 / 72.0) + k2[k] * (1.0 / 12.0) + k3[k] * (1.0 / 9.0)
                        - k4[k] * 0.125)
                        .norm_squared()
                })
                .fold(0.0, Real::max)
                .sqrt()
                * hs;
            let allowed = self.tolerance * hs / h_total;
            // The error per unit step goes as hs², hence the square root.
            let factor = if err > 0.0 {
                0.9 * (allowed / err).sqrt()
            } else {
                Real::INFINITY
            };
            if err > allowed && hs > ERROR_FLOOR * h_total {
                h = hs * factor.max(0.2);
                continue;
            }
            for k in 0..m {
                if captured[k] {
                    // How it moved along its point, from stage 3 (at 3h/4) on: the jump
                    // onto the point, at stage 2 of its first substep, is not motion.
                    out.speeds[k] = (next[k] - stage[k]).norm() / (0.25 * hs);
                }
                // Held back by Assumption IV.2 at some stage: stopped, or slowed to
                // 1 − λ while its pair slides along R_p. The clock-deadlock check also
                // asks that nobody move, and a virtual agent that follows a clock
                // running at 1 − λ moves at about (1 − λ)‖q̇^d‖, so a team it stops
                // has clocks creeping at 1 − λ below (stall speed)/‖q̇^d‖ (1.5e-5 at
                // the defaults, 5e-6 m/s, and 0.335 m/s): stopped in all but name.
                paused[k] = q1[k] < 1.0 || q2[k] < 1.0 || q3[k] < 1.0;
                p[k] = next[k];
                clock[k] = next_clock[k];
            }
            std::mem::swap(k1, k4);
            std::mem::swap(r1, r4);
            std::mem::swap(q1, q4);
            done += hs;
            substeps += 1;
            for &(a, b) in pairs {
                let d2 = (p[a as usize] - p[b as usize]).norm_squared();
                if closest.is_none_or(|c| d2 < c.0) {
                    closest = Some((d2, members[a as usize], members[b as usize], t0 + done));
                }
            }
            // Grow or shrink for the next substep, but not below the error floor: only a
            // barrier rejection may go lower.
            h = (hs * factor.clamp(0.2, 5.0)).max(ERROR_FLOOR * h_total);
            fresh = true;
            if done < h_total {
                // `grad` holds the last stage's sums: the field at the new start.
                let field = (&grad[..], &r1[..], &k1[..]);
                any_captured =
                    self.find_captures(members, pairs, p, clock, field, released, captured);
            }
        }
        // The last substep's captured members keep the speed they moved at.
        for (k, speed) in out.speeds.iter_mut().enumerate() {
            if !captured[k] {
                *speed = k1[k].norm();
            }
        }
        out.substep = h.min(h_total);
        out.substeps = substeps;
        out.closest = closest;
        Ok(())
    }
}

/// The start of an explicit stage at `a` (s) along `(w, rate)`: `p + a w` for the
/// free members (a captured one starts where it is, for `hold_captured` to move),
/// and clocks `clock + a · rate`.
fn stage_start<const D: usize>(
    (p, clock, captured): (&[Vector<D>], &[Real], &[bool]),
    (w, rate): (&[Vector<D>], &[Real]),
    a: Real,
    (stage, stage_clock): (&mut [Vector<D>], &mut [Real]),
) {
    for k in 0..p.len() {
        stage[k] = if captured[k] { p[k] } else { p[k] + w[k] * a };
        stage_clock[k] = clock[k] + a * rate[k];
    }
}

/// Why a stage of a substep failed.
enum StageFailure {
    /// The straight motion of this pair (members) came within r_p.
    Crossing(u32, u32),
    /// This captured member could not be held at its point of g = 0.
    Release(usize),
}

/// The buffers of one island's integration, reused island after island; `out`
/// holds the last island's result.
#[derive(Default)]
struct IslandScratch<const D: usize> {
    grad: Vec<Vector<D>>,
    /// The field at the four stages of a substep.
    k: [Vec<Vector<D>>; 4],
    /// Whether each member has a neighbour within R_p, at each stage.
    range: [Vec<bool>; 4],
    /// How fast each member's clock runs, at each stage.
    rate: [Vec<Real>; 4],
    stage: Vec<Vector<D>>,
    stage_clock: Vec<Real>,
    next: Vec<Vector<D>>,
    next_clock: Vec<Real>,
    /// Members held at their point of g = 0 in this substep (see `crate::capture`),
    /// and those released from it for the rest of the period.
    captured: Vec<bool>,
    released: Vec<bool>,
    out: Advance<D>,
}

impl<const D: usize> IslandScratch<D> {
    /// Room for an island of `m` members (contents unspecified).
    fn resize(&mut self, m: usize) {
        let zero = Vector::<D>::zeros();
        let [k1, k2, k3, k4] = &mut self.k;
        for v in [
            &mut self.grad,
            k1,
            k2,
            k3,
            k4,
            &mut self.stage,
            &mut self.next,
            &mut self.out.positions,
        ] {
            v.resize(m, zero);
        }
        let [q1, q2, q3, q4] = &mut self.rate;
        for v in [
            q1,
            q2,
            q3,
            q4,
            &mut self.stage_clock,
            &mut self.next_clock,
            &mut self.out.clocks,
            &mut self.out.speeds,
        ] {
            v.resize(m, 0.0);
        }
        let [r1, r2, r3, r4] = &mut self.range;
        for v in [
            r1,
            r2,
            r3,
            r4,
            &mut self.captured,
            &mut self.released,
            &mut self.out.paused,
        ] {
            v.resize(m, false);
        }
    }
}

/// What the dynamics pass saw of the new states: the bounding boxes of the vehicles
/// and of the virtual agents, and the largest ‖q − p‖ (its square while summing up).
struct Moved<const D: usize> {
    q: ([Real; D], [Real; D]),
    p: ([Real; D], [Real; D]),
    max_error: Real,
    /// The largest distance of a vehicle from its Verlet reference (0 without one).
    max_shift: Real,
    /// The farthest any vehicle can have strayed during the period from where it
    /// was at either end of it ([`pair_search::sweep`]).
    max_sweep: Real,
    /// The largest |coordinate| of the boxes (set once they are complete).
    scale: Real,
}

impl<const D: usize> Moved<D> {
    /// A bound on the rounding of distances at these coordinates: far below the
    /// margins of the triangle inequalities that use it.
    fn slack(&self) -> Real {
        64.0 * Real::EPSILON * self.scale
    }

    fn new() -> Self {
        Self {
            q: ([Real::INFINITY; D], [Real::NEG_INFINITY; D]),
            p: ([Real::INFINITY; D], [Real::NEG_INFINITY; D]),
            max_error: 0.0,
            max_shift: 0.0,
            max_sweep: 0.0,
            scale: 0.0,
        }
    }

    fn merge(mut self, o: &Self) -> Self {
        for k in 0..D {
            self.q.0[k] = self.q.0[k].min(o.q.0[k]);
            self.q.1[k] = self.q.1[k].max(o.q.1[k]);
            self.p.0[k] = self.p.0[k].min(o.p.0[k]);
            self.p.1[k] = self.p.1[k].max(o.p.1[k]);
        }
        self.max_error = self.max_error.max(o.max_error);
        self.max_shift = self.max_shift.max(o.max_shift);
        self.max_sweep = self.max_sweep.max(o.max_sweep);
        self
    }
}

/// What a [`Simulation::vehicle_pass`] does.
#[derive(Clone, Copy)]
struct Pass {
    /// Step 1.
    inputs: bool,
    /// Steps 3 (agents in no island) and 4.
    moves: bool,
}

/// The per-vehicle buffers of one chunk of vehicles.
struct VehicleSlices<'a, const D: usize> {
    agents: &'a mut [Agent<D>],
    inputs: &'a mut [Vector<D>],
    metrics: &'a mut [VehicleMetrics<D>],
    accels: Option<&'a mut [Vector<D>]>,
    paused: Option<&'a mut [bool]>,
    speeds: Option<&'a mut [Real]>,
}

/// What a [`Simulation::vehicle_pass`] found, chunk by chunk, then merged in chunk
/// order.
struct PassOutcome<const D: usize> {
    /// The inputs' violations, in vehicle order.
    found: Vec<Violation>,
    /// The first vehicle with a non-finite input.
    bad_input: Option<usize>,
    /// The first vehicle with a non-finite state after its move.
    bad_state: Option<usize>,
    /// The planner substeps of the agents in no island.
    substeps: u64,
    moved: Moved<D>,
}

impl<const D: usize> PassOutcome<D> {
    fn new() -> Self {
        Self {
            found: Vec::new(),
            bad_input: None,
            bad_state: None,
            substeps: 0,
            moved: Moved::new(),
        }
    }

    fn merge(mut self, o: Self) -> Self {
        self.found.extend(o.found);
        self.bad_input = self.bad_input.or(o.bad_input);
        self.bad_state = self.bad_state.or(o.bad_state);
        self.substeps += o.substeps;
        self.moved = self.moved.merge(&o.moved);
        self
    }
}

/// Candidate vehicle pairs kept over many periods (a Verlet list): every pair whose
/// reference points (the vehicles' positions when it was made, rounded to f32) were
/// within `cutoff + skin`. While every vehicle stays within `skin / 2` of its
/// reference, every pair within `cutoff` is among them.
struct Verlet<const D: usize> {
    refs: Vec<[f32; D]>,
    candidates: Vec<Pair>,
    skin: Real,
}

/// A reference point as a vector (exactly).
fn reference<const D: usize>(r: &[f32; D]) -> Vector<D> {
    Vector::<D>::from_fn(|k, _| Real::from(r[k]))
}

/// A simulation of one scenario in D dimensions.
pub struct Simulation<const D: usize> {
    settings: Settings,
    classes: Vec<ClassModel>,
    trajectories: Vec<Trajectory<D>>,
    class_of: Vec<u32>,
    disturbance: Disturbance<D>,
    agents: Vec<Agent<D>>,
    inputs: Vec<Vector<D>>,
    accels: Vec<Vector<D>>,
    time: Real,
    steps: u64,
    metrics: Metrics<D>,
    /// The neighbour search, keeping the virtual agents' sorted order.
    grid: NeighbourGrid,
    /// The vehicles' sorted order, for the same search.
    vehicle_order: Vec<u32>,
    /// Whether `pairs` holds the virtual pairs the next period needs.
    next_pairs_ready: bool,
    /// The vehicles' Verlet list, while it serves.
    verlet: Option<Verlet<D>>,
    /// Whether the layers may share their pair search (always, but in the tests
    /// that compare it with the separate searches).
    shared_search: bool,
    /// Whether small teams and few islands may take their shortcuts (the passes and
    /// islands on the calling thread, the fused pass): always, but in the tests that
    /// compare them with the general paths.
    shortcuts: bool,
    /// Whether the planner integrates the sliding modes it recognises as Filippov's
    /// solutions (always, but in the tests that compare them with the error floor).
    filippov: bool,
    /// How much farther than the planner's reach every pair of virtual agents was
    /// at the last search that found none within it, less 2 ω_max h for each period
    /// since (each moves at most ω_max h a period while none is in an island): while
    /// positive, no pair is within reach and the search is skipped (teams of at most
    /// [`FEW`] only, see [`clearance`]).
    virtual_clear: Real,
    /// The same for the vehicles and the cutoff of the distance metrics, less twice
    /// the farthest any vehicle moved in each period since.
    vehicle_clear: Real,
    /// Whether the last period left every state finite and below 1e300 in size, so
    /// that every q − p is finite and so every saturated two-layer input: only then
    /// may inputs and moves share one pass (a non-finite input must stop the run
    /// before anything moves).
    fusable: bool,
    pairs: Vec<Pair>,
    islands: Islands,
    /// The buffers of the islands integrated on this thread.
    island_scratch: IslandScratch<D>,
    /// Per agent, whether its clock was paused in the last period, and its last
    /// planner speed ‖w‖: kept only where the clock-deadlock check needs them.
    paused: Vec<bool>,
    planner_speed: Vec<Real>,
    stall_since: Option<Real>,
    /// max over vehicles of v^d + ρ: how fast any virtual agent can move, m/s.
    omega_max: Real,
    /// Whether any desired trajectory moves (has a clock that matters).
    any_moving: bool,
}

impl<const D: usize> Simulation<D> {
    /// A simulation at t = 0 with `p(0) = q(0)` and every clock at 0.
    pub fn new(
        settings: Settings,
        classes: Vec<ClassModel>,
        vehicles: Vec<VehicleInit<D>>,
        disturbance: Disturbance<D>,
    ) -> Self {
        let n = vehicles.len();
        let agents = vehicles
            .iter()
            .map(|v| Agent {
                position: v.start,
                velocity: v.velocity,
                virtual_position: v.start,
                clock: 0.0,
                substep: settings.control_step,
            })
            .collect::<Vec<_>>();
        let class_of = vehicles.iter().map(|v| v.class as u32).collect();
        // Collected afresh: collecting in place would keep the larger buffer of the
        // vehicles (88 bytes a vehicle in 2-D, for 48).
        let mut trajectories: Vec<Trajectory<D>> = Vec::with_capacity(n);
        trajectories.extend(vehicles.into_iter().map(|v| v.trajectory));
        let omega_max = trajectories
            .iter()
            .zip(&class_of)
            .map(|(tr, &c): (&Trajectory<D>, &u32)| {
                tr.speed_bound() + classes[c as usize].planner.planner_speed
            })
            .fold(0.0, Real::max);
        let any_moving = trajectories.iter().any(Trajectory::is_moving);
        // Only the clock-deadlock check reads the paused clocks and planner speeds.
        let watch_stall =
            settings.controller == Controller::TwoLayer && settings.pause_clocks && any_moving;
        let metrics = Metrics::new(&agents);
        // With no disturbance u + d is u: not stored.
        let accels = if disturbance == Disturbance::None {
            Vec::new()
        } else {
            vec![Vector::<D>::zeros(); n]
        };
        Self {
            settings,
            classes,
            trajectories,
            class_of,
            disturbance,
            agents,
            inputs: vec![Vector::<D>::zeros(); n],
            accels,
            time: 0.0,
            steps: 0,
            metrics,
            grid: NeighbourGrid::new(),
            vehicle_order: Vec::new(),
            next_pairs_ready: false,
            verlet: None,
            shared_search: true,
            shortcuts: true,
            filippov: true,
            virtual_clear: 0.0,
            vehicle_clear: 0.0,
            fusable: false,
            pairs: Vec::new(),
            islands: Islands::default(),
            island_scratch: IslandScratch::default(),
            paused: if watch_stall {
                vec![false; n]
            } else {
                Vec::new()
            },
            planner_speed: if watch_stall {
                vec![0.0; n]
            } else {
                Vec::new()
            },
            stall_since: None,
            omega_max,
            any_moving,
        }
    }

    /// The agents' current states.
    pub fn agents(&self) -> &[Agent<D>] {
        &self.agents
    }

    /// The current time, s.
    pub fn time(&self) -> Real {
        self.time
    }

    /// The settings.
    pub fn settings(&self) -> &Settings {
        &self.settings
    }

    /// Runs to the end (or to the first fatal violation) and reports.
    pub fn run(&mut self, observer: &mut impl Observer<D>) -> RunReport {
        let total = (self.settings.duration / self.settings.control_step).round() as u64;
        self.record_vehicle_pairs(None);
        observer.on_start(self.time, &self.agents);
        let mut stopped = None;
        while self.steps < total {
            match self.step() {
                Ok(()) => observer.on_tick(self.time, &self.agents, &self.inputs),
                Err(reason) => {
                    stopped = Some(reason);
                    break;
                }
            }
        }
        self.metrics
            .flush_after_step(&self.settings, &self.agents, &self.trajectories, self.steps);
        self.metrics.report(
            &self.settings,
            &self.classes,
            &self.class_of,
            &self.agents,
            &self.trajectories,
            self.time,
            self.steps,
            stopped,
        )
    }

    /// One control period. `Err` ends the run, with the reason.
    pub fn step(&mut self) -> Result<(), String> {
        let t = self.time;
        let two_layer = self.settings.controller == Controller::TwoLayer;
        if two_layer {
            self.find_islands();
        }
        let fused = two_layer && self.fusable && self.shortcuts && self.islands.is_empty();
        let mut first = self.vehicle_pass(Pass {
            inputs: true,
            moves: fused,
        });
        let found = self.record_found(&mut first);
        debug_assert!(!fused || found.is_none(), "see `fusable`");
        if let Some(i) = found {
            self.metrics.violation(Violation::NonFinite {
                vehicle: i,
                time: t,
            });
            return Err(format!("non-finite input for vehicle {i} at t = {t} s"));
        }
        let moves = if fused {
            first
        } else {
            if two_layer {
                self.advance_islands()?;
            }
            self.vehicle_pass(Pass {
                inputs: false,
                moves: true,
            })
        };
        self.metrics.planner_substeps += moves.substeps;
        let mut moved = moves.moved;
        moved.scale = [moved.q.0, moved.q.1, moved.p.0, moved.p.1]
            .iter()
            .flatten()
            .fold(0.0, |m: Real, x| m.max(x.abs()));
        self.fusable = moves.bad_state.is_none() && moved.scale < 1e300;
        // The largest squares above; √ is monotone, so these are the largest norms.
        moved.max_error = moved.max_error.sqrt();
        moved.max_shift = moved.max_shift.sqrt();
        // No virtual agent outside an island moved farther than ω_max h.
        self.virtual_clear -= 2.0 * self.omega_max * self.settings.control_step;
        self.steps += 1;
        self.time = self.steps as Real * self.settings.control_step;
        if let Some(i) = moves.bad_state {
            self.metrics.violation(Violation::NonFinite {
                vehicle: i,
                time: self.time,
            });
            return Err(format!(
                "non-finite state of vehicle {i} at t = {} s",
                self.time
            ));
        }
        self.record_vehicle_pairs(Some(&moved));
        self.metrics.pending_after_step = true;
        self.check_clock_deadlock()
    }

    /// Records the violations an inputs pass found; returns its first vehicle with a
    /// non-finite input.
    fn record_found(&mut self, pass: &mut PassOutcome<D>) -> Option<usize> {
        for v in std::mem::take(&mut pass.found) {
            self.metrics.violation(v);
        }
        pass.bad_input
    }

    /// The acceleration `u + d` held over the last period by vehicle `i`.
    fn accel(&self, i: usize) -> Vector<D> {
        accel_of(&self.inputs, &self.accels, i)
    }

    /// The baseline's Σ_j ∂A(q_i, q_j, r, R)/∂q_i over the pairs within R, in pair
    /// order (nothing for the two-layer controller).
    fn baseline_gradients(&mut self) -> Vec<Vector<D>> {
        let settings = &self.settings;
        let agents = &self.agents;
        if settings.controller == Controller::TwoLayer {
            return Vec::new();
        }
        self.grid.pairs_within_by(
            agents.len(),
            |i| agents[i].position,
            settings.sensing_radius,
            Some(&mut self.vehicle_order),
            &mut self.pairs,
        );
        let (inner2, outer2) = (
            settings.safety_radius.powi(2),
            settings.sensing_radius.powi(2),
        );
        let mut grad = vec![Vector::<D>::zeros(); agents.len()];
        for &(i, j) in &self.pairs {
            let off = agents[i as usize].position - agents[j as usize].position;
            // Inside r the vehicles have collided (recorded by the metrics); the
            // paper's formula gives 0 there and so does the baseline.
            if off.norm_squared() > inner2 {
                let g = barrier_gradient(&off, inner2, outer2);
                grad[i as usize] += g;
                grad[j as usize] -= g;
            }
        }
        grad
    }

    /// Step 2: the virtual pairs that may interact in this period (from the last
    /// period's shared search, or searched now), grouped into islands.
    fn find_islands(&mut self) {
        let s = &self.settings;
        let reach = s.virtual_sensing_radius + 2.0 * self.omega_max * s.control_step;
        let agents = &self.agents;
        if !std::mem::take(&mut self.next_pairs_ready) {
            if self.virtual_clear > 0.0 && self.shortcuts {
                self.pairs.clear(); // see `virtual_clear`
            } else {
                let point = |i: usize| agents[i].virtual_position;
                self.grid
                    .pairs_within_by(agents.len(), point, reach, None, &mut self.pairs);
                if self.pairs.is_empty() {
                    self.virtual_clear = clearance(agents.len(), point, reach);
                }
            }
        }
        self.islands.build(self.agents.len(), &self.pairs);
    }

    /// Step 3 for the islands found by [`Self::find_islands`]: the planner over one
    /// period, island by island.
    fn advance_islands(&mut self) -> Result<(), String> {
        if self.islands.is_empty() {
            return Ok(());
        }
        let s = &self.settings;
        let agents = &self.agents;
        let ctx = PlannerContext::new(
            s,
            &self.trajectories,
            &self.class_of,
            &self.classes,
            (self.omega_max, self.filippov),
        );
        let t = self.time;
        let fail = |metrics: &mut Metrics<D>, v: Violation| {
            let msg = v.describe();
            metrics.violation(v);
            Err(msg)
        };
        if self.shortcuts && self.islands.len() <= ISLANDS_PER_TASK {
            // A few islands: on this thread, one after the other, in one set of buffers
            // (an island reads and writes only its own members).
            let scratch = &mut self.island_scratch;
            for k in 0..self.islands.len() {
                let (members, pairs) = self.islands.island(k);
                if let Err(v) = ctx.advance(members, pairs, &self.agents, t, scratch) {
                    return fail(&mut self.metrics, v);
                }
                let states = (
                    &mut self.agents[..],
                    &mut self.paused[..],
                    &mut self.planner_speed[..],
                );
                apply_island(states, &mut self.metrics, members, &scratch.out);
            }
            return Ok(());
        }
        let islands = &self.islands;
        let results: Vec<Result<Advance<D>, Violation>> = (0..islands.len())
            .into_par_iter()
            .with_min_len(ISLANDS_PER_TASK)
            .map_init(IslandScratch::default, |scratch, k| {
                let (members, pairs) = islands.island(k);
                ctx.advance(members, pairs, agents, t, scratch)?;
                Ok(scratch.out.clone())
            })
            .collect();
        for (k, result) in results.into_iter().enumerate() {
            let adv = match result {
                Ok(adv) => adv,
                Err(v) => return fail(&mut self.metrics, v),
            };
            let (members, _) = self.islands.island(k);
            let states = (
                &mut self.agents[..],
                &mut self.paused[..],
                &mut self.planner_speed[..],
            );
            apply_island(states, &mut self.metrics, members, &adv);
        }
        Ok(())
    }

    /// One pass over the vehicles doing, for each block of [`BLOCK`] of them, what
    /// `pass` asks, in this order:
    ///
    /// - **inputs** (step 1): the input (ZOH) and disturbance, with the bound metrics
    ///   at `t`, and the arrivals and stalls pending from the last period;
    /// - **moves**: the planner for the agents in no island (step 3: no neighbour can
    ///   reach them this period) and the dynamics (step 4, (1)) of every vehicle, with
    ///   u + d held over the period: exact.
    ///
    /// Each vehicle's numbers depend on its own state alone (the baseline's barrier
    /// gradients, which read the others', are summed before the pass), so doing both
    /// in one pass (where there is no island) gives the same numbers as two passes.
    fn vehicle_pass(&mut self, pass: Pass) -> PassOutcome<D> {
        let t = self.time;
        let steps = self.steps;
        let h = self.settings.control_step;
        let grad = if pass.inputs {
            self.baseline_gradients()
        } else {
            Vec::new()
        };
        let settings = &self.settings;
        let (classes, class_of, trajectories) = (&self.classes, &self.class_of, &self.trajectories);
        let disturbance = &self.disturbance;
        let two_layer = settings.controller == Controller::TwoLayer;
        let pending = pass.inputs && std::mem::take(&mut self.metrics.pending_after_step);
        let islands = &self.islands;
        let ctx = PlannerContext::new(
            settings,
            trajectories,
            class_of,
            classes,
            (self.omega_max, self.filippov),
        );
        let refs = self.verlet.as_ref().map(|v| &v.refs[..]);
        let grad = &grad;
        let input = |i: usize, a: &Agent<D>, c: &ClassModel| -> (Vector<D>, Vector<D>) {
            match settings.controller {
                Controller::TwoLayer => {
                    let u =
                        tracker_input(&a.position, &a.velocity, &a.virtual_position, &c.tracker);
                    let away = a.position - a.virtual_position;
                    (u, disturbance.sample(i, c.disturbance_bound, t, &away))
                }
                Controller::Baseline { .. } | Controller::BaselineMatched { .. } => {
                    let (goal, _) = trajectories[i].sample(t);
                    let law = match settings.controller {
                        Controller::Baseline { kp, kv } => BaselineLaw::Paper { kp, kv },
                        Controller::BaselineMatched { kv } => BaselineLaw::SpeedMatched {
                            kv,
                            planner_speed: c.planner.planner_speed,
                            sigma: c.planner.sigma,
                        },
                        Controller::TwoLayer => unreachable!("handled above"),
                    };
                    let u = baseline_input(
                        &a.position,
                        &a.velocity,
                        &goal,
                        &grad[i],
                        &law,
                        c.accel_bound,
                    );
                    let away = a.position - goal;
                    (u, disturbance.sample(i, c.disturbance_bound, t, &away))
                }
            }
        };
        // Step 4 for vehicle i, noting the first non-finite state and the boxes.
        let move_one = |a: &mut Agent<D>, acc: Vector<D>, i: usize, out: &mut PassOutcome<D>| {
            let step = a.velocity * h + acc * (0.5 * h * h);
            let speed = a.velocity.norm();
            a.position += step;
            a.velocity += acc * h;
            let state = [a.position, a.velocity, a.virtual_position];
            if out.bad_state.is_none() && !state.iter().all(|v| v.iter().all(|x| x.is_finite())) {
                out.bad_state = Some(i);
            }
            let moved = &mut out.moved;
            let swept = pair_search::sweep(speed, a.velocity.norm(), acc.norm(), h);
            moved.max_sweep = moved.max_sweep.max(swept);
            include(&mut moved.q, &a.position);
            include(&mut moved.p, &a.virtual_position);
            moved.max_error = moved
                .max_error
                .max((a.position - a.virtual_position).norm_squared());
            if let Some(refs) = refs {
                let shift = (a.position - reference(&refs[i])).norm_squared();
                moved.max_shift = moved.max_shift.max(shift);
            }
        };
        let work = |chunk: usize, mut slices: VehicleSlices<'_, D>| {
            let mut out = PassOutcome::new();
            let mut lone = [false; BLOCK];
            let mut planned = [(0, 0.0); BLOCK];
            let mut start = 0;
            while start < slices.agents.len() {
                let end = (start + BLOCK).min(slices.agents.len());
                let first = chunk * PER_TASK + start;
                if pass.inputs {
                    for k in start..end {
                        let (i, a, m) = (
                            chunk * PER_TASK + k,
                            &slices.agents[k],
                            &mut slices.metrics[k],
                        );
                        if pending {
                            m.after_step(settings, a, &trajectories[i], steps);
                        }
                        let c = &classes[class_of[i] as usize];
                        let (u, d) = input(i, a, c);
                        slices.inputs[k] = u;
                        if let Some(accs) = slices.accels.as_deref_mut() {
                            accs[k] = u + d;
                        }
                        m.record_inputs(i, c, a, &u, two_layer, steps, t, &mut out.found);
                        if out.bad_input.is_none() && !u.iter().all(|x| x.is_finite()) {
                            out.bad_input = Some(i);
                        }
                    }
                }
                if pass.moves {
                    let block = &mut slices.agents[start..end];
                    if two_layer {
                        for (k, l) in lone.iter_mut().enumerate() {
                            *l = k < block.len() && !islands.is_linked(first + k);
                        }
                        ctx.advance_lone_block(first, block, &lone, &mut planned);
                    }
                    for (k, a) in block.iter_mut().enumerate() {
                        let (i, at) = (first + k, start + k);
                        if two_layer && lone[k] {
                            let (n, w) = planned[k];
                            if let (Some(paused), Some(speeds)) =
                                (slices.paused.as_deref_mut(), slices.speeds.as_deref_mut())
                            {
                                paused[at] = false;
                                speeds[at] = w;
                            }
                            out.substeps += u64::from(n);
                        }
                        move_one(
                            a,
                            accel_of(slices.inputs, slices.accels.as_deref().unwrap_or(&[]), at),
                            i,
                            &mut out,
                        );
                    }
                }
                start = end;
            }
            out
        };
        let n = self.agents.len();
        if self.shortcuts && n <= PER_TASK {
            // One chunk, on this thread (see `PER_TASK`).
            let slices = VehicleSlices {
                agents: &mut self.agents,
                inputs: &mut self.inputs,
                metrics: &mut self.metrics.per_vehicle,
                accels: if_stored(&mut self.accels),
                paused: if_stored(&mut self.paused),
                speeds: if_stored(&mut self.planner_speed),
            };
            return work(0, slices);
        }
        let parts: Vec<PassOutcome<D>> = self
            .agents
            .par_chunks_mut(PER_TASK)
            .zip(self.inputs.par_chunks_mut(PER_TASK))
            .zip(self.metrics.per_vehicle.par_chunks_mut(PER_TASK))
            .zip(chunks_if_stored(&mut self.accels, n))
            .zip(chunks_if_stored(&mut self.paused, n))
            .zip(chunks_if_stored(&mut self.planner_speed, n))
            .enumerate()
            .map(
                |(chunk, (((((agents, inputs), metrics), accels), paused), speeds))| {
                    let slices = VehicleSlices {
                        agents,
                        inputs,
                        metrics,
                        accels,
                        paused,
                        speeds,
                    };
                    work(chunk, slices)
                },
            )
            .collect();
        parts
            .into_iter()
            .reduce(PassOutcome::merge)
            .unwrap_or_else(PassOutcome::new)
    }

    /// Vehicle pairs within R: the least distance and collisions; and, at t = 0, the
    /// virtual pairs within R_p (later, the islands record them at every substep).
    ///
    /// A pair counts when it came within the cutoff at any instant of the period,
    /// not only at its end: the search reaches out by the farthest two vehicles can
    /// have strayed from their end positions ([`pair_search::sweep`], twice), and
    /// each pair found is measured at its exact closest approach in the period.
    fn record_vehicle_pairs(&mut self, moved: Option<&Moved<D>>) {
        let cutoff = self
            .settings
            .sensing_radius
            .max(self.settings.safety_radius);
        let mut reach = cutoff;
        if let Some(moved) = moved {
            // No vehicle strayed farther than `max_sweep` from where it was at the
            // start of the period, so no pair has come within the cutoff since the
            // last search found every pair clear of it (whichever search ran in the
            // periods since).
            let stray = 2.0 * moved.max_sweep * (1.0 + 1e-9) + moved.slack();
            self.vehicle_clear -= stray;
            if self.record_vehicle_pairs_finding_virtual(moved, (cutoff, stray)) {
                return;
            }
            if self.vehicle_clear > 0.0 && self.shortcuts {
                return;
            }
            reach += stray;
        }
        let mut pairs = std::mem::take(&mut self.pairs);
        let agents = &self.agents;
        let point = |i: usize| agents[i].position;
        let order = Some(&mut self.vehicle_order);
        self.grid
            .pairs_within_by(agents.len(), point, reach, order, &mut pairs);
        if pairs.is_empty() {
            self.vehicle_clear = clearance(agents.len(), point, cutoff);
        }
        let h = if self.steps == 0 {
            0.0
        } else {
            self.settings.control_step
        };
        let met = pairs
            .iter()
            .filter_map(|&(i, j)| {
                let (d, back) = self.closest_in_period(i as usize, j as usize, h);
                (d < cutoff).then_some((d, back, i, j))
            })
            .collect();
        // The search reached beyond the cutoff: its order is not the cutoff's.
        let frame = moved.and_then(|m| Frame::new(&m.q, cutoff));
        self.record_met(met, frame.as_ref());
        let agents = &self.agents;
        if self.settings.controller == Controller::TwoLayer && self.steps == 0 {
            self.grid.pairs_within_by(
                agents.len(),
                |i| agents[i].virtual_position,
                self.settings.virtual_sensing_radius,
                None,
                &mut pairs,
            );
            for &(i, j) in &pairs {
                let d = (agents[i as usize].virtual_position - agents[j as usize].virtual_position)
                    .norm();
                self.metrics
                    .record_virtual_pair(d, i as usize, j as usize, self.time);
            }
        }
        self.pairs = pairs;
    }

    /// The closest approach of vehicles `i` and `j` in the period of length `h` that
    /// just ended: see [`closest_in_period`].
    fn closest_in_period(&self, i: usize, j: usize, h: Real) -> (Real, Real) {
        let (a, b) = (&self.agents[i], &self.agents[j]);
        closest_in_period(
            &(a.position - b.position),
            &(a.velocity - b.velocity),
            &(self.accel(i) - self.accel(j)),
            h,
        )
    }

    /// [`Self::record_vehicle_pairs`], also finding the virtual pairs the next period
    /// needs (two-layer): a vehicle is within `e` of its virtual agent, so virtual
    /// pairs within the planner's reach are vehicle pairs within `reach + 2 e_max`,
    /// below `cutoff` while the tracking errors are small. Returns `false` (and does
    /// nothing) where that does not apply.
    fn record_vehicle_pairs_finding_virtual(
        &mut self,
        moved: &Moved<D>,
        (cutoff, stray): (Real, Real),
    ) -> bool {
        let s = &self.settings;
        if s.controller != Controller::TwoLayer || !self.shared_search {
            return false;
        }
        let reach = s.virtual_sensing_radius + 2.0 * self.omega_max * s.control_step;
        // The rounding of the norms, at these coordinates, is far below this margin
        // of the triangle inequalities used here and in the Verlet list.
        let slack = moved.slack();
        if reach + 2.0 * moved.max_error + slack > 0.95 * cutoff {
            return false;
        }
        let Some(frame) = Frame::new(&moved.p, reach) else {
            return false;
        };
        self.record_vehicle_pairs_from_verlet(moved, (cutoff, stray), reach, slack, &frame)
    }

    /// [`Self::record_vehicle_pairs_finding_virtual`] from the Verlet list (made
    /// anew when a vehicle has moved too far from its reference): the vehicle pairs,
    /// and so the virtual pairs, are among its candidates. The virtual pairs are put in
    /// the order of their own search (`virtual_frame`); of the vehicle pairs, those
    /// that change the metrics (the least distance, collisions) are put in the
    /// order of the vehicles' search, and recorded in it. Returns `false` (and does
    /// nothing) where that does not apply.
    fn record_vehicle_pairs_from_verlet(
        &mut self,
        moved: &Moved<D>,
        (cutoff, stray): (Real, Real),
        reach: Real,
        slack: Real,
        virtual_frame: &Frame<D>,
    ) -> bool {
        let Some(vehicle_frame) = Frame::new(&moved.q, cutoff) else {
            return false;
        };
        // References in f32 must be finite.
        if moved.q.0.iter().chain(&moved.q.1).any(|x| x.abs() > 1e30) {
            self.verlet = None;
            return false;
        }
        let agents = &self.agents;
        let n = agents.len();
        let valid = self
            .verlet
            .as_ref()
            .is_some_and(|v| 2.0 * moved.max_shift + stray + slack <= v.skin);
        if !valid {
            let mut v = self.verlet.take().unwrap_or(Verlet {
                refs: Vec::new(),
                candidates: Vec::new(),
                skin: 0.25 * cutoff,
            });
            v.refs.clear();
            v.refs.reserve_exact(n);
            v.refs.extend(
                agents
                    .iter()
                    .map(|a| std::array::from_fn(|k| a.position[k] as f32)),
            );
            let shift = agents
                .iter()
                .zip(&v.refs)
                .map(|(a, r)| (a.position - reference(r)).norm_squared())
                .fold(0.0, Real::max)
                .sqrt();
            if 2.0 * shift + stray + slack > v.skin {
                return false;
            }
            let refs = &v.refs;
            // Rare: with the virtual agents' sorted order (close to the vehicles').
            self.grid.pairs_within_by(
                n,
                |i| reference(&refs[i]),
                cutoff + v.skin,
                None,
                &mut v.candidates,
            );
            self.verlet = Some(v);
        }
        let candidates = &self.verlet.as_ref().expect("made above").candidates;
        let reach2 = reach * reach;
        self.pairs.clear();
        self.pairs
            .extend(candidates.iter().copied().filter(|&(i, j)| {
                (agents[i as usize].virtual_position - agents[j as usize].virtual_position)
                    .norm_squared()
                    < reach2
            }));
        self.pairs.sort_by_cached_key(|&(i, j)| {
            virtual_frame.pair_rank(
                (i, &agents[i as usize].virtual_position),
                (j, &agents[j as usize].virtual_position),
            )
        });
        self.next_pairs_ready = true;
        let h = self.settings.control_step;
        let near2 = (cutoff + stray) * (cutoff + stray);
        let met = candidates
            .iter()
            .filter(|&&(i, j)| {
                (agents[i as usize].position - agents[j as usize].position).norm_squared() < near2
            })
            .filter_map(|&(i, j)| {
                let (d, back) = self.closest_in_period(i as usize, j as usize, h);
                (d < cutoff).then_some((d, back, i, j))
            })
            .collect();
        self.record_met(met, Some(&vehicle_frame));
        true
    }

    /// Records the vehicle pairs met within the cutoff this period, as (least
    /// distance, how long before the tick, i, j): in the vehicles' search order at
    /// the cutoff (`frame`'s ranks, or the order given), only those that change the
    /// metrics: the first at the least of this period where that beats the least
    /// so far, and the collisions.
    fn record_met(&mut self, mut met: Vec<(Real, Real, u32, u32)>, frame: Option<&Frame<D>>) {
        let least = met.iter().map(|m| m.0).fold(Real::INFINITY, Real::min);
        let record = self
            .metrics
            .min_vehicle_distance()
            .is_none_or(|m| least < m);
        let r = self.settings.safety_radius;
        met.retain(|m| (record && m.0 == least) || m.0 <= r);
        if let Some(frame) = frame {
            let agents = &self.agents;
            met.sort_by_cached_key(|m| {
                frame.pair_rank(
                    (m.2, &agents[m.2 as usize].position),
                    (m.3, &agents[m.3 as usize].position),
                )
            });
        }
        for (d, back, i, j) in met {
            self.metrics.record_vehicle_pair(
                &self.settings,
                d,
                i as usize,
                j as usize,
                self.time - back,
            );
        }
    }

    /// Assumption IV.2 can stop a team for good: every moving trajectory's clock
    /// paused and nobody moving. Ends the run once that lasted `stall_window`.
    fn check_clock_deadlock(&mut self) -> Result<(), String> {
        // Only moving trajectories have clocks that matter (known from the start).
        if self.settings.controller != Controller::TwoLayer
            || !self.settings.pause_clocks
            || !self.any_moving
        {
            return Ok(());
        }
        let mut any_moving_trajectory = false;
        let all_paused = (0..self.agents.len()).all(|i| {
            if self.trajectories[i].is_moving() {
                any_moving_trajectory = true;
                self.paused[i]
            } else {
                true
            }
        });
        let still = self.agents.iter().zip(&self.planner_speed).all(|(a, &w)| {
            w < 1e-3 * self.settings.stall_distance / self.settings.stall_window
                && a.velocity.norm() < self.settings.stall_distance / self.settings.stall_window
        });
        if any_moving_trajectory && all_paused && still {
            let since = *self.stall_since.get_or_insert(self.time);
            if self.time - since >= self.settings.stall_window {
                self.metrics.clock_deadlock = Some(since);
                return Err(format!(
                    "every desired trajectory is paused by Assumption IV.2 and nobody moves (since t = {since} s)"
                ));
            }
        } else {
            self.stall_since = None;
        }
        Ok(())
    }
}

/// How much farther than `radius` apart the closest two of the `n` points are, less
/// the rounding of the distances at their coordinates, for teams of at most [`FEW`]
/// (all pairs, as the search itself tests them); 0 (nothing known) for larger teams
/// or non-finite points.
fn clearance<const D: usize>(n: usize, point: impl Fn(usize) -> Vector<D>, radius: Real) -> Real {
    if n > FEW {
        return 0.0;
    }
    let (mut least, mut scale): (Real, Real) = (Real::INFINITY, 0.0);
    for i in 0..n {
        let a = point(i);
        if !a.iter().all(|x| x.is_finite()) {
            return 0.0;
        }
        scale = a.iter().fold(scale, |m, x| m.max(x.abs()));
        for j in i + 1..n {
            least = least.min((a - point(j)).norm_squared());
        }
    }
    least.sqrt() - radius - 64.0 * Real::EPSILON * scale.max(radius)
}

/// The acceleration `u + d` of vehicle `i`: stored in `accels`, unless there is no
/// disturbance (`accels` empty), where it is `u + 0` (computed as the input pass
/// would, so that even the signs of zeros agree).
fn accel_of<const D: usize>(inputs: &[Vector<D>], accels: &[Vector<D>], i: usize) -> Vector<D> {
    match accels.get(i) {
        Some(acc) => *acc,
        None => inputs[i] + Vector::<D>::zeros(),
    }
}

/// Writes an island's result into its members' states (`agents`, and `paused` and
/// planner speeds where stored) and the metrics.
fn apply_island<const D: usize>(
    (agents, paused, speeds): (&mut [Agent<D>], &mut [bool], &mut [Real]),
    metrics: &mut Metrics<D>,
    members: &[u32],
    adv: &Advance<D>,
) {
    for (x, &i) in members.iter().enumerate() {
        let a = &mut agents[i as usize];
        a.virtual_position = adv.positions[x];
        a.clock = adv.clocks[x];
        a.substep = adv.substep;
        if let Some(paused) = paused.get_mut(i as usize) {
            *paused = adv.paused[x];
            speeds[i as usize] = adv.speeds[x];
        }
    }
    metrics.planner_substeps += u64::from(adv.substeps);
    if let Some((d2, i, j, time)) = adv.closest {
        metrics.record_virtual_pair(d2.sqrt(), i as usize, j as usize, time);
    }
}

/// `v`, or `None` if it is not stored (empty).
fn if_stored<T>(v: &mut [T]) -> Option<&mut [T]> {
    (!v.is_empty()).then_some(v)
}

/// `v` in chunks of [`PER_TASK`], or as many `None`s as `n` agents make chunks if it
/// is not stored (empty).
fn chunks_if_stored<T: Send>(v: &mut [T], n: usize) -> Vec<Option<&mut [T]>> {
    if v.is_empty() {
        (0..n.div_ceil(PER_TASK)).map(|_| None).collect()
    } else {
        v.chunks_mut(PER_TASK).map(Some).collect()
    }
}

impl<const D: usize> Agent<D> {
    /// ‖q − p‖, m.
    pub fn tracking_error(&self) -> Real {
        (self.position - self.virtual_position).norm()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// 16 s of the two-layer controller at 1 kHz with radii (r, R, r_p, R_p), m.
    fn settings_16s([r, big_r, rp, big_rp]: [Real; 4]) -> Settings {
        Settings {
            duration: 16.0,
            control_step: 1e-3,
            planner_tolerance: 1e-7,
            pause_clocks: true,
            controller: Controller::TwoLayer,
            safety_radius: r,
            sensing_radius: big_r,
            virtual_safety_radius: rp,
            virtual_sensing_radius: big_rp,
            arrival_tolerance: 0.05,
            stall_window: 5.0,
            stall_distance: 0.01,
        }
    }

    /// Twelve vehicles on a circle swapping with their antipodes, with r_p far
    /// below r (settings no scenario would pass), so that they collide, in
    /// symmetric (tied) pairs, while their virtual agents interact.
    fn colliding_swap(shared_search: bool) -> RunReport {
        let (mu, delta) = (25.0, 1.0);
        let class = ClassModel {
            name: "q".to_owned(),
            accel_bound: mu,
            disturbance_bound: delta,
            tracker: TrackerGains::new(8.0, 40.0, mu, delta),
            planner: PlannerGains {
                planner_speed: 0.5,
                sigma: 1.0,
                gamma: 0.05,
            },
            epsilon: 0.1,
        };
        let settings = settings_16s([1.0, 2.0, 0.3, 0.9]);
        let vehicles = (0..12)
            .map(|k| {
                let a = std::f64::consts::TAU * k as Real / 12.0;
                let at = |a: Real| Vector::<2>::new(3.0 * a.cos(), 3.0 * a.sin());
                VehicleInit {
                    class: 0,
                    start: at(a),
                    velocity: Vector::<2>::zeros(),
                    trajectory: Trajectory::Goal(at(a + std::f64::consts::PI)),
                }
            })
            .collect();
        let mut sim = Simulation::new(settings, vec![class], vehicles, Disturbance::None);
        sim.shared_search = shared_search;
        sim.run(&mut NoObserver)
    }

    /// A shipped scenario, `duration` s long, run with or without the shortcuts.
    fn shipped(name: &str, duration: Real, shortcuts: bool) -> String {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios");
        let mut scenario = crate::Scenario::load(&path.join(name)).expect("shipped");
        scenario.file.duration = duration;
        let mut built = scenario.build().expect("builds");
        match &mut built.simulation {
            crate::BuiltScenario::Two(s) => s.shortcuts = shortcuts,
            crate::BuiltScenario::Three(s) => s.shortcuts = shortcuts,
        }
        format!("{:?}", built.run())
    }

    /// Run `index` of the four-corner Monte Carlo, with or without the capture rules.
    fn four_corners_run(index: u64, filippov: bool) -> RunReport {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../campaigns/four-corners-monte-carlo.toml");
        let campaign = crate::campaign::Campaign::load(&path).expect("shipped");
        let spec = campaign.run(index).expect("a run");
        let mut built = spec.scenario.build().expect("builds");
        let crate::BuiltScenario::Two(sim) = &mut built.simulation else {
            panic!("a 2-D campaign")
        };
        sim.filippov = filippov;
        sim.run(&mut NoObserver)
    }

    /// Agent 1 flies from (−3, y) to (3, y) past agent 0, at its goal at the origin
    /// (r_p = 0.5, R_p = 0.7), for 16 s, with or without the capture rules.
    fn passing_by(y: Real, filippov: bool) -> RunReport {
        let class = ClassModel {
            name: "q".to_owned(),
            accel_bound: 5.0,
            disturbance_bound: 0.0,
            tracker: TrackerGains::new(11.2, 13.9, 5.0, 0.0),
            planner: PlannerGains {
                planner_speed: 0.5,
                sigma: 1.0,
                gamma: 0.1,
            },
            epsilon: 0.2,
        };
        let settings = settings_16s([0.1, 1.1, 0.5, 0.7]);
        let at = |x: Real, y: Real| Vector::<2>::new(x, y);
        let vehicles = [(at(0.0, 0.0), at(0.0, 0.0)), (at(-3.0, y), at(3.0, y))]
            .map(|(start, goal)| VehicleInit {
                class: 0,
                start,
                velocity: Vector::<2>::zeros(),
                trajectory: Trajectory::Goal(goal),
            })
            .to_vec();
        let mut sim = Simulation::new(settings, vec![class], vehicles, Disturbance::None);
        sim.filippov = filippov;
        sim.run(&mut NoObserver)
    }

    #[test]
    fn a_pair_slides_along_the_virtual_sensing_radius() {
        // On a course grazing R_p (y = −0.6998): inside R_p, η turns agent 1
        // clockwise, away from agent 0, faster than its course takes it in; outside,
        // its course draws it back in. It slides a short arc (17 mm, from where the
        // course meets R_p to where it would leave it) along R_p, then flies on.
        let (slid, floor) = (passing_by(-0.6998, true), passing_by(-0.6998, false));
        for r in [&slid, &floor] {
            assert!(r.safe, "{r:?}");
        }
        let least = |r: &RunReport| r.min_virtual_distance.expect("in range").distance;
        // On the sphere, to within the capture radius (5e-6 m here).
        assert!((least(&slid) - 0.7).abs() < 5e-6, "{}", least(&slid));
        assert!((least(&slid) - least(&floor)).abs() < 1e-5);
        // Sliding costs no more substeps than passing by out of range (y = −0.8: the
        // two fly alone, one substep a period each); the error floor pays half as
        // many again.
        let alone = passing_by(-0.8, true);
        assert!(alone.min_virtual_distance.is_none(), "out of range");
        assert!(
            slid.planner_substeps <= alone.planner_substeps,
            "{} against {}",
            slid.planner_substeps,
            alone.planner_substeps
        );
        assert!(
            floor.planner_substeps > alone.planner_substeps * 3 / 2,
            "{}",
            floor.planner_substeps
        );
    }

    #[test]
    fn filippovs_solutions_agree_with_the_error_floor_at_a_fraction_of_the_cost() {
        // Run 3 has a virtual agent spinning round a point of g = 0 for 0.3 s, run 4
        // a pair chattering across R_p: the rules hold the one and slide the other.
        for index in [3, 4] {
            let (fast, floor) = (
                four_corners_run(index, true),
                four_corners_run(index, false),
            );
            assert!(
                (fast.planner_substeps as Real) < 0.8 * floor.planner_substeps as Real,
                "run {index}: {} substeps against {}",
                fast.planner_substeps,
                floor.planner_substeps
            );
            for (what, a, b) in [
                (
                    "vehicle",
                    fast.min_vehicle_distance.map(|d| d.distance),
                    floor.min_vehicle_distance.map(|d| d.distance),
                ),
                (
                    "virtual",
                    fast.min_virtual_distance.map(|d| d.distance),
                    floor.min_virtual_distance.map(|d| d.distance),
                ),
            ] {
                let (a, b) = (a.expect("a distance"), b.expect("a distance"));
                assert!((a - b).abs() < 1e-4, "run {index}, {what}: {a} against {b}");
            }
        }
    }

    #[test]
    fn the_clearance_is_the_gap_to_the_radius_of_the_closest_pair() {
        let points = [
            Vector::<2>::new(0.0, 0.0),
            Vector::<2>::new(3.0, 0.0),
            Vector::<2>::new(0.0, 2.0),
        ];
        let at = |i: usize| points[i];
        // The closest pair is 2 m apart.
        let gap = clearance(3, at, 1.5);
        assert!(gap > 0.5 - 1e-12 && gap < 0.5, "{gap}");
        assert!(
            clearance(3, at, 2.0) <= 0.0,
            "a pair at the radius is not clear"
        );
        let nan = |i: usize| {
            if i == 1 {
                Vector::<2>::new(Real::NAN, 0.0)
            } else {
                points[i]
            }
        };
        assert_eq!(clearance(3, nan, 1.0), 0.0);
        let many = |i: usize| Vector::<2>::new(10.0 * i as Real, 0.0);
        assert_eq!(clearance(FEW + 1, many, 1.0), 0.0, "only small teams");
        assert!(clearance(FEW, many, 1.0) > 8.9);
    }

    #[test]
    fn the_shortcuts_give_the_general_paths_results() {
        // Islands (a swap), a stored disturbance (the random one of the circle),
        // paused clocks and planner speeds (moving goals), 3-D, and the baseline.
        for (name, duration) in [
            ("paper-swap.toml", 12.0),
            // Clear of R at first, then the shared pair search, then the separate
            // ones once the tracking errors grow (and the clearances throughout).
            ("four-corners.toml", 12.0),
            ("antipodal-circle-2d.toml", 15.0),
            ("concentric-circles.toml", 6.0),
            ("antipodal-sphere-3d.toml", 6.0),
            ("paper-swap-baseline.toml", 12.0),
        ] {
            let report = shipped(name, duration, true);
            assert!(report.contains("planner_substeps"), "a report");
            assert_eq!(report, shipped(name, duration, false), "{name}");
        }
    }

    #[test]
    fn the_shared_pair_search_gives_the_separate_searches_results() {
        let shared = colliding_swap(true);
        assert!(
            shared
                .violations
                .iter()
                .filter(|v| matches!(v, Violation::Collision { .. }))
                .count()
                > 2,
            "{:?}",
            shared.violations
        );
        assert!(shared.min_virtual_distance.is_some());
        assert_eq!(
            format!("{shared:?}"),
            format!("{:?}", colliding_swap(false))
        );
    }
}
