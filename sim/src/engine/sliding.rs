//! The planner's recognised sliding modes, integrated as Filippov's solutions: a
//! member held at a point of g = 0 (2-D) and a pair sliding along R_p (see
//! `crate::capture` for the rules).

use super::planner_step::PlannerContext;
use crate::capture::{Capture, Slide};
use crate::{Real, Vector};

impl<const D: usize> PlannerContext<'_, D> {
    /// The first pair of the island that slides along R_p at `p` (see [`Slide`]),
    /// given the barrier sums `grad` there; never one with a captured member.
    pub(super) fn find_slide(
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

    /// The capture rule of [`crate::capture`] for the island's `pairs`.
    pub(super) fn capture<'p>(&self, pairs: &'p [(u32, u32)]) -> Capture<'p> {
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
    pub(super) fn find_captures(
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
    pub(super) fn hold_captured(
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
}
