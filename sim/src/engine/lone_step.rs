//! The planner for agents in no island: the explicit midpoint rule with an embedded
//! Euler error estimate, one block of agents at a time.

use super::planner_step::{BLOCK, ERROR_FLOOR, PlannerContext};
use crate::controllers::planner_velocity;
use crate::model::Agent;
use crate::{Real, Vector};

impl<const D: usize> PlannerContext<'_, D> {
    /// Integrates one agent with no neighbour in reach over the period, in place:
    /// no barrier, no η and no paused clock, so its field is smooth and mild, and the
    /// explicit midpoint rule with the embedded Euler step as its error estimate
    /// (two evaluations a substep, against the islands' three) meets the tolerance
    /// in one substep a period. Returns the substeps taken and the last ‖w‖.
    pub(super) fn advance_lone(&self, i: usize, a: &mut Agent<D>) -> (u32, Real) {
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
    pub(super) fn advance_lone_block(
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
}
