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
//! The files follow the period, from the ground up: `crate::model` (classes,
//! agents, settings, the observer interface, shared with the metrics),
//! `planner_step` (step 3 in one island, with `sliding` for Filippov's solutions,
//! and `lone_step` for agents in no island), `geometry` (a pair's exact closest
//! approach within the period, the stray bound, the Verlet list's data),
//! `state` (the [`Simulation`]'s fields), then the passes over that state:
//! `vehicle_pass` (steps 1 and 4), `pair_search` (step 5's vehicle pairs) and
//! `island_pass` (steps 2 and 3 for the islands: found, run here or in parallel,
//! written back); this file builds a [`Simulation`] and runs it (`run`, `step`).
//! The run-level judgements (violations, the clock deadlock) are
//! `crate::metrics`'s.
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
//!   there are at most [`ISLANDS_PER_TASK`](island_pass::ISLANDS_PER_TASK) of
//!   them, on the calling thread, with no job for the pool and no per-period
//!   allocations; up to 16 points are paired without a grid, in the grid
//!   search's order (a test checks that these shortcuts give the general paths'
//!   reports);
//! - the pair searches of both layers share one candidate list (two-layer): a
//!   Verlet list of vehicle pairs, kept while no vehicle has moved far from where
//!   it was made. Virtual pairs are vehicle pairs within `reach + 2 e_max`, so they
//!   are among its candidates too. Only the order of the search matters for the
//!   results (the planner's sums, ties of the least distance, the list of
//!   collisions), and the pairs are put back in that order
//!   ([`crate::neighbours::Frame`]'s ranks). Where the premises fail (large
//!   tracking errors, huge coordinates, the baseline), the separate grid searches
//!   run instead.

mod geometry;
mod island_pass;
mod lone_step;
mod pair_search;
mod planner_step;
mod sliding;
mod state;
mod vehicle_pass;

use crate::disturbance::Disturbance;
use crate::islands::Islands;
use crate::metrics::{ClockWatch, Metrics, RunReport, Stop, Violation, WatchedTeam};
pub use crate::model::{
    Agent, ClassModel, Controller, NoObserver, Observer, Settings, VehicleInit,
};
use crate::neighbours::NeighbourGrid;
use crate::trajectory::Trajectory;
use crate::{Real, Vector};
use planner_step::IslandScratch;
pub use state::Simulation;
use vehicle_pass::Pass;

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
            barrier_hole: false,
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
            clock_watch: ClockWatch::default(),
            omega_max,
            any_moving,
        }
    }

    /// Plants a bug, for testing that a property search finds it: the planner's
    /// barrier becomes the paper's formula (2) taken literally, zero inside r_p, and
    /// no step is checked against r_p, so a pair that a step carries across r_p
    /// meets no barrier and nothing stops the run. Never called by Tether itself:
    /// only `tether_verify::search::Mutant::BarrierZeroInside` calls it.
    #[doc(hidden)]
    pub fn plant_barrier_hole(&mut self) {
        self.barrier_hole = true;
    }

    /// The agents' current states.
    pub fn agents(&self) -> &[Agent<D>] {
        &self.agents
    }

    /// The current time, s.
    pub fn time(&self) -> Real {
        self.time
    }

    /// The vehicles' desired trajectories.
    pub fn trajectories(&self) -> &[Trajectory<D>] {
        &self.trajectories
    }

    /// The settings.
    pub fn settings(&self) -> &Settings {
        &self.settings
    }

    /// The vehicle classes.
    pub fn classes(&self) -> &[ClassModel] {
        &self.classes
    }

    /// The class of `vehicle` (an index into [`Self::classes`]); `vehicle` must be
    /// below the team's size.
    pub fn class_of(&self, vehicle: usize) -> usize {
        self.class_of[vehicle] as usize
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
    pub fn step(&mut self) -> Result<(), Stop> {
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
            return Err(Stop::NonFiniteInput {
                vehicle: i,
                time: t,
            });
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
            return Err(Stop::NonFiniteState {
                vehicle: i,
                time: self.time,
            });
        }
        self.record_vehicle_pairs(Some(&moved));
        self.metrics.pending_after_step = true;
        self.check_clock_deadlock()
    }

    /// Assumption IV.2 can stop a team for good: ends the run once every moving
    /// trajectory's clock has been paused, with nobody moving, for the stall window
    /// (the judgement is `metrics::ClockWatch`'s).
    fn check_clock_deadlock(&mut self) -> Result<(), Stop> {
        // Only moving trajectories have clocks that matter (known from the start).
        if self.settings.controller != Controller::TwoLayer
            || !self.settings.pause_clocks
            || !self.any_moving
        {
            return Ok(());
        }
        let watched = WatchedTeam {
            settings: &self.settings,
            agents: &self.agents,
            trajectories: &self.trajectories,
            paused: &self.paused,
            planner_speed: &self.planner_speed,
        };
        match self.clock_watch.check(&watched, self.time) {
            Some(since) => {
                self.metrics.clock_deadlock = Some(since);
                Err(Stop::ClockDeadlock { since })
            }
            None => Ok(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::geometry::clearance;
    use super::*;
    use crate::controllers::{PlannerGains, TrackerGains};
    use crate::neighbours::FEW;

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
