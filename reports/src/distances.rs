//! The least distances of a run over time: the series behind the paper's distance
//! plots (Fig. 4(b), Fig. 7), recorded by an [`Observer`].

use tether_sim::{Agent, Observer, Vector};

use crate::Real;

/// Records, every `every` control periods, the least distance between two vehicles
/// and between two virtual agents, over all pairs.
#[derive(Debug, Clone, PartialEq)]
pub struct Distances {
    every: u64,
    ticks: u64,
    /// (t, min ‖q_i − q_j‖): s, m.
    pub vehicle: Vec<(Real, Real)>,
    /// (t, min ‖p_i − p_j‖): s, m.
    pub virtual_agents: Vec<(Real, Real)>,
}

impl Distances {
    /// A recorder that samples every `every` control periods (at least 1).
    pub fn new(every: u64) -> Self {
        Self {
            every: every.max(1),
            ticks: 0,
            vehicle: Vec::new(),
            virtual_agents: Vec::new(),
        }
    }

    /// The first sampled time, s, at which the least vehicle distance is at most
    /// `d`, m; `None` if it never is.
    pub fn first_within(&self, d: Real) -> Option<Real> {
        self.vehicle.iter().find(|p| p.1 <= d).map(|p| p.0)
    }

    /// The last sampled least vehicle distance, m; NaN before any sample.
    pub fn last_vehicle_distance(&self) -> Real {
        self.vehicle.last().map_or(Real::NAN, |p| p.1)
    }
}

impl<const D: usize> Observer<D> for Distances {
    fn on_tick(&mut self, t: Real, agents: &[Agent<D>], _: &[Vector<D>]) {
        self.ticks += 1;
        if !self.ticks.is_multiple_of(self.every) {
            return;
        }
        let (mut q, mut p) = (Real::INFINITY, Real::INFINITY);
        for (i, a) in agents.iter().enumerate() {
            for b in &agents[i + 1..] {
                q = q.min((a.position - b.position).norm());
                p = p.min((a.virtual_position - b.virtual_position).norm());
            }
        }
        self.vehicle.push((t, q));
        self.virtual_agents.push((t, p));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::paper::PAPER_SWAP;

    #[test]
    fn samples_every_nth_period_and_finds_the_first_close_time() {
        let s = PAPER_SWAP.scenario().unwrap();
        let mut run = s.build().unwrap();
        let mut every_period = Distances::new(1);
        let mut every_tenth = Distances::new(10);
        run.run_observed(&mut every_period);
        let mut again = s.build().unwrap();
        let report = again.run_observed(&mut every_tenth);
        assert_eq!(every_period.vehicle.len() as u64, report.steps);
        assert_eq!(every_tenth.vehicle.len() as u64, report.steps / 10);
        // The tenth samples are every tenth of the full series.
        for (k, p) in every_tenth.vehicle.iter().enumerate() {
            assert_eq!(*p, every_period.vehicle[10 * k + 9]);
        }
        let least = every_period
            .vehicle
            .iter()
            .map(|p| p.1)
            .fold(Real::INFINITY, Real::min);
        let at = every_period
            .vehicle
            .iter()
            .find(|p| p.1 == least)
            .unwrap()
            .0;
        assert_eq!(every_period.first_within(least), Some(at));
        assert_eq!(every_period.first_within(0.0), None);
        assert!(Distances::new(3).last_vehicle_distance().is_nan());
    }
}
