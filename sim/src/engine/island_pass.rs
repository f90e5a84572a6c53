//! Steps 2 and 3 of a period for the islands: the virtual pairs that may interact,
//! grouped into islands, each integrated by the planner (`planner_step`), on this
//! thread when there are few or in parallel, and the results written back in
//! island order.

use rayon::prelude::*;

use super::geometry::clearance;
use super::planner_step::{Advance, IslandScratch, PlannerContext};
use super::state::Simulation;
use crate::Real;
use crate::metrics::{Metrics, Stop, Violation};
use crate::model::Agent;

/// Islands per parallel task (an island's work is larger than an agent's).
pub(super) const ISLANDS_PER_TASK: usize = 8;

impl<const D: usize> Simulation<D> {
    /// Step 2: the virtual pairs that may interact in this period (from the last
    /// period's shared search, or searched now), grouped into islands.
    pub(super) fn find_islands(&mut self) {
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
    pub(super) fn advance_islands(&mut self) -> Result<(), Stop> {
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
            (self.omega_max, self.filippov, self.barrier_hole),
        );
        let t = self.time;
        let fail = |metrics: &mut Metrics<D>, v: Violation| {
            let stop = match v {
                Violation::BarrierCrossing { vehicles, time } => {
                    Stop::BarrierCrossing { vehicles, time }
                }
                ref other => unreachable!("the planner fails only on a crossing: {other:?}"),
            };
            metrics.violation(v);
            Err(stop)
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
}

/// Writes an island's result into its members' states (`agents`, and `paused` and
/// planner speeds where stored) and the metrics.
pub(super) fn apply_island<const D: usize>(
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
