//! The metrics of a run: distances, bounds, arrivals, deadlocks and violations,
//! recorded period by period (this file) into what the run reports (`report`);
//! `stop` holds what ends a run early and the clock-deadlock check.

use rayon::prelude::*;

mod report;
mod stop;

pub use report::{PairAt, RunReport, VehicleReport, WorstAt};
pub(crate) use stop::{ClockWatch, WatchedTeam};
pub use stop::{Stop, Violation};

use crate::model::{Agent, ClassModel, Controller, PER_TASK, Settings};
use crate::trajectory::Trajectory;
use crate::{Real, Vector};

const MAX_LISTED: usize = 1000;

/// A tick, as the index of the control period it ends: every time the engine
/// records is `k · h` exactly (`Simulation::time` is computed so), so four bytes
/// stand for eight. Saturates past 2³² − 2 periods (50 days at 1 kHz), where the
/// recorded times would stop: see [`Tick::time`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Tick(u32);

impl Tick {
    const NONE: Self = Self(u32::MAX);

    #[inline]
    fn of(steps: u64) -> Self {
        Self(steps.min(u64::from(u32::MAX - 1)) as u32)
    }

    /// `k · h`, s: the same value as the engine's clock at that tick.
    fn time(self, h: Real) -> Real {
        u64::from(self.0) as Real * h
    }
}

/// Per-vehicle running metrics: each (value, tick) is a running maximum. Ticks
/// rather than times, and arrival as a tick, keep it at 8 words in 2-D.
#[derive(Debug, Clone, Copy)]
pub(crate) struct VehicleMetrics<const D: usize> {
    max_tracking: Real,
    max_speed: Real,
    max_input: Real,
    anchor: Vector<D>,
    max_tracking_at: Tick,
    max_speed_at: Tick,
    max_input_at: Tick,
    /// `Tick::NONE` while not within the arrival tolerance.
    arrival: Tick,
    anchor_at: Tick,
    /// Which per-vehicle violation kinds were recorded already.
    flags: u8,
}

/// Running metrics of a whole run.
pub(crate) struct Metrics<const D: usize> {
    min_vehicle: Option<PairAt>,
    min_virtual: Option<PairAt>,
    pub per_vehicle: Vec<VehicleMetrics<D>>,
    collided: std::collections::BTreeSet<(usize, usize)>,
    violations: Vec<Violation>,
    violation_count: u64,
    fatal: bool,
    pub planner_substeps: u64,
    pub clock_deadlock: Option<Real>,
    /// The arrivals and stalls at the end of the last period, not recorded yet: the
    /// engine records them in its next pass over the vehicles (or before a report).
    pub pending_after_step: bool,
}

impl<const D: usize> Metrics<D> {
    pub fn new(agents: &[Agent<D>]) -> Self {
        Self {
            min_vehicle: None,
            min_virtual: None,
            per_vehicle: agents
                .iter()
                .map(|a| VehicleMetrics {
                    max_tracking: 0.0,
                    max_speed: 0.0,
                    max_input: 0.0,
                    anchor: a.position,
                    max_tracking_at: Tick(0),
                    max_speed_at: Tick(0),
                    max_input_at: Tick(0),
                    arrival: Tick::NONE,
                    anchor_at: Tick(0),
                    flags: 0,
                })
                .collect(),
            collided: Default::default(),
            violations: Vec::new(),
            violation_count: 0,
            fatal: false,
            planner_substeps: 0,
            clock_deadlock: None,
            pending_after_step: false,
        }
    }

    pub fn violation(&mut self, v: Violation) {
        if matches!(
            v,
            Violation::Collision { .. }
                | Violation::BarrierCrossing { .. }
                | Violation::NonFinite { .. }
        ) {
            self.fatal = true;
        }
        self.violation_count += 1;
        if self.violations.len() < MAX_LISTED {
            self.violations.push(v);
        }
    }

    pub fn record_vehicle_pair(
        &mut self,
        settings: &Settings,
        d: Real,
        i: usize,
        j: usize,
        t: Real,
    ) {
        if self.min_vehicle.is_none_or(|m| d < m.distance) {
            self.min_vehicle = Some(PairAt {
                distance: d,
                vehicles: (i, j),
                time: t,
            });
        }
        if d <= settings.safety_radius && self.collided.insert((i, j)) {
            self.violation(Violation::Collision {
                vehicles: (i, j),
                time: t,
                distance: d,
            });
        }
    }

    /// The least vehicle distance so far, m.
    pub fn min_vehicle_distance(&self) -> Option<Real> {
        self.min_vehicle.map(|m| m.distance)
    }

    pub fn record_virtual_pair(&mut self, d: Real, i: usize, j: usize, t: Real) {
        let (i, j) = (i.min(j), i.max(j));
        if self.min_virtual.is_none_or(|m| d < m.distance) {
            self.min_virtual = Some(PairAt {
                distance: d,
                vehicles: (i, j),
                time: t,
            });
        }
    }

    /// Records the pending arrivals and stalls at tick `steps`, if any (every
    /// vehicle's state is still the one at that tick).
    pub fn flush_after_step(
        &mut self,
        settings: &Settings,
        agents: &[Agent<D>],
        trajectories: &[Trajectory<D>],
        steps: u64,
    ) {
        if !std::mem::take(&mut self.pending_after_step) {
            return;
        }
        self.per_vehicle
            .par_iter_mut()
            .zip(agents.par_iter().zip(trajectories.par_iter()))
            .with_min_len(PER_TASK)
            .for_each(|(m, (a, traj))| m.after_step(settings, a, traj, steps));
    }

    fn goal_of(settings: &Settings, a: &Agent<D>, traj: &Trajectory<D>, t: Real) -> Vector<D> {
        let tau = if settings.controller == Controller::TwoLayer {
            a.clock
        } else {
            t
        };
        traj.sample(tau).0
    }

    #[allow(clippy::too_many_arguments)]
    pub fn report(
        &self,
        settings: &Settings,
        classes: &[ClassModel],
        class_of: &[u32],
        agents: &[Agent<D>],
        trajectories: &[Trajectory<D>],
        time: Real,
        steps: u64,
        stopped: Option<Stop>,
    ) -> RunReport {
        debug_assert!(!self.pending_after_step, "flushed before the report");
        let two_layer = settings.controller == Controller::TwoLayer;
        let h = settings.control_step;
        let worst = |value: &dyn Fn(&VehicleMetrics<D>) -> (Real, Tick),
                     bound: &dyn Fn(usize) -> Real| {
            self.per_vehicle
                .iter()
                .map(value)
                .enumerate()
                .map(|(i, (v, t))| WorstAt {
                    vehicle: i,
                    value: v,
                    bound: bound(i),
                    ratio: v / bound(i),
                    time: t.time(h),
                })
                .max_by(|a, b| a.ratio.total_cmp(&b.ratio).then(b.vehicle.cmp(&a.vehicle)))
        };
        let class = |i: usize| &classes[class_of[i] as usize];
        let vehicles: Vec<VehicleReport> = agents
            .iter()
            .enumerate()
            .map(|(i, a)| {
                let goal = Self::goal_of(settings, a, &trajectories[i], time);
                let err = (a.position - goal).norm();
                let m = &self.per_vehicle[i];
                let arrival = (m.arrival != Tick::NONE).then(|| m.arrival.time(h));
                VehicleReport {
                    class: class(i).name.clone(),
                    arrival_time: arrival,
                    final_goal_error: err,
                    max_tracking_error: m.max_tracking,
                    max_speed: m.max_speed,
                    max_input: m.max_input,
                    deadlocked: arrival.is_none()
                        && time - m.anchor_at.time(h) >= settings.stall_window,
                }
            })
            .collect();
        let arrived = vehicles.iter().filter(|v| v.arrival_time.is_some()).count();
        RunReport {
            controller: settings.controller.name().to_owned(),
            vehicles_count: agents.len(),
            time,
            steps,
            planner_substeps: self.planner_substeps,
            stopped_early: stopped,
            min_vehicle_distance: self.min_vehicle,
            min_virtual_distance: self.min_virtual,
            worst_tracking: two_layer
                .then(|| {
                    worst(&|m| (m.max_tracking, m.max_tracking_at), &|i| {
                        class(i).epsilon
                    })
                })
                .flatten(),
            worst_speed: two_layer
                .then(|| {
                    worst(&|m| (m.max_speed, m.max_speed_at), &|i| {
                        class(i).tracker.speed_bound
                    })
                })
                .flatten(),
            worst_input: worst(&|m| (m.max_input, m.max_input_at), &|i| {
                class(i).accel_bound
            }),
            arrived,
            last_arrival: (arrived == agents.len()).then(|| {
                vehicles
                    .iter()
                    .filter_map(|v| v.arrival_time)
                    .fold(0.0, Real::max)
            }),
            deadlocked: vehicles
                .iter()
                .enumerate()
                .filter(|(_, v)| v.deadlocked)
                .map(|(i, _)| i)
                .collect(),
            clock_deadlock: self.clock_deadlock,
            safe: !self.fatal,
            violations: self.violations.clone(),
            violation_count: self.violation_count,
            vehicles,
        }
    }
}

impl<const D: usize> VehicleMetrics<D> {
    /// The bounds at tick `steps` (time `t`) for vehicle `i` of class `c`, with the
    /// input `u` held from then: running maxima, and the first violation of each
    /// kind, appended to `found` in kind order.
    #[allow(clippy::too_many_arguments)]
    pub fn record_inputs(
        &mut self,
        i: usize,
        c: &ClassModel,
        a: &Agent<D>,
        u: &Vector<D>,
        two_layer: bool,
        steps: u64,
        t: Real,
        found: &mut Vec<Violation>,
    ) {
        let tick = Tick::of(steps);
        let mut flag = |m: &mut Self, k: u8, v: Violation| {
            let bit = 1u8 << k;
            if m.flags & bit == 0 {
                m.flags |= bit;
                found.push(v);
            }
        };
        // Each norm is needed only where it may beat its running maximum or break
        // its bound: elsewhere its square shows that, without the root.
        let input_bound = c.accel_bound * (1.0 + 1e-12);
        if let Some(un) = root_unless_below(u.norm_squared(), self.max_input.min(input_bound)) {
            if un > self.max_input {
                (self.max_input, self.max_input_at) = (un, tick);
            }
            if un > input_bound {
                flag(
                    self,
                    0,
                    Violation::InputBound {
                        vehicle: i,
                        time: t,
                        input: un,
                        bound: c.accel_bound,
                    },
                );
            }
        }
        let speed_bound = c.tracker.speed_bound * (1.0 + 1e-9);
        let speed_test = if two_layer {
            self.max_speed.min(speed_bound)
        } else {
            self.max_speed
        };
        if let Some(speed) = root_unless_below(a.velocity.norm_squared(), speed_test) {
            if speed > self.max_speed {
                (self.max_speed, self.max_speed_at) = (speed, tick);
            }
            if two_layer && speed > speed_bound {
                flag(
                    self,
                    1,
                    Violation::SpeedBound {
                        vehicle: i,
                        time: t,
                        speed,
                        bound: c.tracker.speed_bound,
                    },
                );
            }
        }
        if two_layer {
            let offset = (a.position - a.virtual_position).norm_squared();
            if let Some(err) = root_unless_below(offset, self.max_tracking.min(c.epsilon)) {
                if err > self.max_tracking {
                    (self.max_tracking, self.max_tracking_at) = (err, tick);
                }
                if err >= c.epsilon {
                    flag(
                        self,
                        2,
                        Violation::TrackingBound {
                            vehicle: i,
                            time: t,
                            error: err,
                            epsilon: c.epsilon,
                        },
                    );
                }
            }
        }
    }

    /// Arrival and stall at tick `steps`.
    pub fn after_step(
        &mut self,
        settings: &Settings,
        a: &Agent<D>,
        traj: &Trajectory<D>,
        steps: u64,
    ) {
        let t = steps as Real * settings.control_step;
        let goal = Metrics::<D>::goal_of(settings, a, traj, t);
        if (a.position - goal).norm() <= settings.arrival_tolerance {
            if self.arrival == Tick::NONE {
                self.arrival = Tick::of(steps);
            }
        } else {
            self.arrival = Tick::NONE;
        }
        if (a.position - self.anchor).norm() > settings.stall_distance {
            self.anchor = a.position;
            self.anchor_at = Tick::of(steps);
        }
    }
}

/// `√n2`, unless that is certainly below `m ≥ 0` (so that both `√n2 > m` and
/// `√n2 ≥ m` fail): then `None`, without the root. The test is on the squares, with a
/// margin of 8 ε that covers the rounding of `m²`, of the margin's product and of the
/// root (each half an ulp), so the decision is the one the roots would give.
fn root_unless_below(n2: Real, m: Real) -> Option<Real> {
    if n2 < m * m * (1.0 - 8.0 * Real::EPSILON) {
        None
    } else {
        Some(n2.sqrt())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_skipped_root_is_below_the_threshold() {
        // Squares within a few ulps of m², where rounding decides, for m spread over
        // mantissas and exponents (a margin of 0 fails here).
        let mut x = 0.5f64;
        for k in 0..40_000 {
            x = (x + 0.618_033_988_749_894_9) % 1.0;
            let m = (1.0 + x) * [1e-150, 1e-8, 1.0, 3.0, 1e8, 1e150][k % 6];
            for ulps in -16i64..=16 {
                let n2 = f64::from_bits(((m * m).to_bits() as i64 + ulps) as u64);
                match root_unless_below(n2, m) {
                    None => assert!(
                        n2.sqrt() < m,
                        "skipped √{n2:e} = {:e} against {m:e}",
                        n2.sqrt()
                    ),
                    Some(r) => assert_eq!(r, n2.sqrt()),
                }
            }
        }
    }

    #[test]
    fn far_below_is_skipped_and_nan_is_not() {
        assert_eq!(root_unless_below(0.25, 1.0), None);
        assert_eq!(root_unless_below(4.0, 1.0), Some(2.0));
        assert_eq!(root_unless_below(0.0, 0.0), Some(0.0));
        assert!(root_unless_below(Real::NAN, 1.0).is_some_and(Real::is_nan));
    }
}
