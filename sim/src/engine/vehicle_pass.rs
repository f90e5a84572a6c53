//! Steps 1 and 4 of a period: the tracker (8) or the baseline (11) and the
//! disturbance, held over the period, and the exact motion under the held input,
//! in one pass over the vehicles (chunked for the pool).

use rayon::prelude::*;

use super::geometry::{Moved, reference};
use super::planner_step::{BLOCK, PlannerContext};
use super::state::Simulation;
use crate::controllers::{BaselineLaw, barrier_gradient, baseline_input, tracker_input};
use crate::disturbance::Disturbance;
use crate::metrics::{VehicleMetrics, Violation};
use crate::model::{Agent, ClassModel, Controller, PER_TASK, Settings};
use crate::neighbours::include;
use crate::trajectory::Trajectory;
use crate::{Real, Vector};

/// What a [`Simulation::vehicle_pass`] does.
#[derive(Clone, Copy)]
pub(super) struct Pass {
    /// Step 1.
    pub(super) inputs: bool,
    /// Steps 3 (agents in no island) and 4.
    pub(super) moves: bool,
}

/// The per-vehicle buffers of one chunk of vehicles.
pub(super) struct VehicleSlices<'a, const D: usize> {
    pub(super) agents: &'a mut [Agent<D>],
    pub(super) inputs: &'a mut [Vector<D>],
    pub(super) metrics: &'a mut [VehicleMetrics<D>],
    pub(super) accels: Option<&'a mut [Vector<D>]>,
    pub(super) paused: Option<&'a mut [bool]>,
    pub(super) speeds: Option<&'a mut [Real]>,
}

/// What a [`Simulation::vehicle_pass`] found, chunk by chunk, then merged in chunk
/// order.
pub(super) struct PassOutcome<const D: usize> {
    /// The inputs' violations, in vehicle order.
    pub(super) found: Vec<Violation>,
    /// The first vehicle with a non-finite input.
    pub(super) bad_input: Option<usize>,
    /// The first vehicle with a non-finite state after its move.
    pub(super) bad_state: Option<usize>,
    /// The planner substeps of the agents in no island.
    pub(super) substeps: u64,
    pub(super) moved: Moved<D>,
}

impl<const D: usize> PassOutcome<D> {
    pub(super) fn new() -> Self {
        Self {
            found: Vec::new(),
            bad_input: None,
            bad_state: None,
            substeps: 0,
            moved: Moved::new(),
        }
    }

    pub(super) fn merge(mut self, o: Self) -> Self {
        self.found.extend(o.found);
        self.bad_input = self.bad_input.or(o.bad_input);
        self.bad_state = self.bad_state.or(o.bad_state);
        self.substeps += o.substeps;
        self.moved = self.moved.merge(&o.moved);
        self
    }
}

impl<const D: usize> Simulation<D> {
    /// Records the violations an inputs pass found; returns its first vehicle with a
    /// non-finite input.
    pub(super) fn record_found(&mut self, pass: &mut PassOutcome<D>) -> Option<usize> {
        for v in std::mem::take(&mut pass.found) {
            self.metrics.violation(v);
        }
        pass.bad_input
    }

    /// The acceleration `u + d` held over the last period by vehicle `i`.
    pub(super) fn accel(&self, i: usize) -> Vector<D> {
        accel_of(&self.inputs, &self.accels, i)
    }

    /// The baseline's Σ_j ∂A(q_i, q_j, r, R)/∂q_i over the pairs within R, in pair
    /// order (nothing for the two-layer controller).
    pub(super) fn baseline_gradients(&mut self) -> Vec<Vector<D>> {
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
    pub(super) fn vehicle_pass(&mut self, pass: Pass) -> PassOutcome<D> {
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
            (self.omega_max, self.filippov, self.barrier_hole),
        );
        let refs = self.verlet.as_ref().map(|v| &v.refs[..]);
        let grad = &grad;
        let inputs = InputLaw {
            settings,
            disturbance,
            trajectories,
            gradients: grad,
            t,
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
                        let (u, d) = inputs.of(i, a, c);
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
                        move_vehicle(
                            a,
                            accel_of(slices.inputs, slices.accels.as_deref().unwrap_or(&[]), at),
                            h,
                            refs.map(|r| &r[i]),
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
}

/// Step 2 of the period for one vehicle: its input u under the controller, and the
/// disturbance d it meets, at time `t`.
struct InputLaw<'a, const D: usize> {
    settings: &'a Settings,
    disturbance: &'a Disturbance<D>,
    trajectories: &'a [Trajectory<D>],
    /// The baselines' barrier gradients (empty under the two-layer controller).
    gradients: &'a [Vector<D>],
    t: Real,
}

impl<const D: usize> InputLaw<'_, D> {
    /// `(u, d)` for vehicle `i` in state `a` of class `c`.
    #[inline]
    fn of(&self, i: usize, a: &Agent<D>, c: &ClassModel) -> (Vector<D>, Vector<D>) {
        let (settings, t) = (self.settings, self.t);
        let (u, away) = match settings.controller {
            Controller::TwoLayer => (
                tracker_input(&a.position, &a.velocity, &a.virtual_position, &c.tracker),
                a.position - a.virtual_position,
            ),
            Controller::Baseline { .. } | Controller::BaselineMatched { .. } => {
                let (goal, _) = self.trajectories[i].sample(t);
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
                    &self.gradients[i],
                    &law,
                    c.accel_bound,
                );
                (u, a.position - goal)
            }
        };
        let d = self
            .disturbance
            .sample(i, c.disturbance_bound, &c.tracker, t, &away);
        (u, d)
    }
}

/// Step 4 for vehicle `i`: one period of `acc` held, noting the first non-finite
/// state, the boxes, the speeds and the shift from its Verlet reference.
#[inline]
fn move_vehicle<const D: usize>(
    a: &mut Agent<D>,
    acc: Vector<D>,
    h: Real,
    reference_point: Option<&[f32; D]>,
    i: usize,
    out: &mut PassOutcome<D>,
) {
    let step = a.velocity * h + acc * (0.5 * h * h);
    let speed2 = a.velocity.norm_squared();
    a.position += step;
    a.velocity += acc * h;
    let state = [a.position, a.velocity, a.virtual_position];
    if out.bad_state.is_none() && !state.iter().all(|v| v.iter().all(|x| x.is_finite())) {
        out.bad_state = Some(i);
    }
    let moved = &mut out.moved;
    moved.max_speed2 = moved.max_speed2.max(speed2.max(a.velocity.norm_squared()));
    moved.max_accel2 = moved.max_accel2.max(acc.norm_squared());
    include(&mut moved.q, &a.position);
    include(&mut moved.p, &a.virtual_position);
    moved.max_error = moved
        .max_error
        .max((a.position - a.virtual_position).norm_squared());
    if let Some(r) = reference_point {
        let shift = (a.position - reference(r)).norm_squared();
        moved.max_shift = moved.max_shift.max(shift);
    }
}

/// The acceleration `u + d` of vehicle `i`: stored in `accels`, unless there is no
/// disturbance (`accels` empty), where it is `u + 0` (computed as the input pass
/// would, so that even the signs of zeros agree).
pub(super) fn accel_of<const D: usize>(
    inputs: &[Vector<D>],
    accels: &[Vector<D>],
    i: usize,
) -> Vector<D> {
    match accels.get(i) {
        Some(acc) => *acc,
        None => inputs[i] + Vector::<D>::zeros(),
    }
}

/// `v`, or `None` if it is not stored (empty).
pub(super) fn if_stored<T>(v: &mut [T]) -> Option<&mut [T]> {
    (!v.is_empty()).then_some(v)
}

/// `v` in chunks of [`PER_TASK`], or as many `None`s as `n` agents make chunks if it
/// is not stored (empty).
pub(super) fn chunks_if_stored<T: Send>(v: &mut [T], n: usize) -> Vec<Option<&mut [T]>> {
    if v.is_empty() {
        (0..n.div_ceil(PER_TASK)).map(|_| None).collect()
    } else {
        v.chunks_mut(PER_TASK).map(Some).collect()
    }
}
