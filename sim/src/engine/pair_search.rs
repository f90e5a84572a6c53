//! The vehicles' pair search over a period: the Verlet list shared with the
//! planner's search, the grid, and the metrics each pair met, each pair measured at
//! its exact closest approach within the period ([`closest_in_period`]).

use super::geometry::{Moved, Verlet, clearance, closest_in_period, reference, stray};
use super::state::Simulation;
use crate::Real;
use crate::model::Controller;
use crate::neighbours::Frame;

impl<const D: usize> Simulation<D> {
    /// Vehicle pairs within R: the least distance and collisions; and, at t = 0, the
    /// virtual pairs within R_p (later, the islands record them at every substep).
    ///
    /// A pair counts when it came within the cutoff at any instant of the period,
    /// not only at its end: the search reaches out by the farthest two vehicles can
    /// have strayed from their end positions ([`stray`], twice), and
    /// each pair found is measured at its exact closest approach in the period.
    pub(super) fn record_vehicle_pairs(&mut self, moved: Option<&Moved<D>>) {
        let cutoff = self
            .settings
            .sensing_radius
            .max(self.settings.safety_radius);
        let mut reach = cutoff;
        if let Some(moved) = moved {
            let max_stray = stray(
                moved.max_speed2.sqrt(),
                moved.max_accel2.sqrt(),
                self.settings.control_step,
            );
            // No vehicle strayed farther than `max_stray` from where it was at the
            // start of the period, so no pair has come within the cutoff since the
            // last search found every pair clear of it (whichever search ran in the
            // periods since).
            let stray = 2.0 * max_stray * (1.0 + 1e-9) + moved.slack();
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
    pub(super) fn closest_in_period(&self, i: usize, j: usize, h: Real) -> (Real, Real) {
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
    pub(super) fn record_vehicle_pairs_finding_virtual(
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
    pub(super) fn record_vehicle_pairs_from_verlet(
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
    pub(super) fn record_met(
        &mut self,
        mut met: Vec<(Real, Real, u32, u32)>,
        frame: Option<&Frame<D>>,
    ) {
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
}
