//! Step 3 of a period, the planner (7): one island integrated on its own adaptive
//! substeps (Bogacki–Shampine 3(2) with the barrier check and Filippov's sliding
//! modes), in its scratch buffers; lone agents by the explicit midpoint rule
//! (`lone_step`). Which islands run, and where, is `island_pass`'s.

use crate::capture::Slide;
use crate::controllers::{PlannerGains, barrier_gradient, planner_velocity};
use crate::metrics::Violation;
use crate::model::{Agent, ClassModel, Settings};
use crate::potential::segment_min_distance2;
use crate::trajectory::Trajectory;
use crate::{Real, Vector};

/// The read-only context the planner needs.
pub(super) struct PlannerContext<'a, const D: usize> {
    pub(super) trajectories: &'a [Trajectory<D>],
    pub(super) class_of: &'a [u32],
    pub(super) classes: &'a [ClassModel],
    pub(super) inner2: Real,
    pub(super) outer2: Real,
    pub(super) pause: bool,
    pub(super) control_step: Real,
    pub(super) tolerance: Real,
    /// See [`Capture::radius`](crate::capture::Capture::radius).
    pub(super) capture_radius: Real,
    /// Whether the capture rules of [`crate::capture`] apply (always, but in the
    /// tests that compare them with the error floor alone).
    pub(super) filippov: bool,
    /// The planted bug of [`Simulation::plant_barrier_hole`](super::Simulation::plant_barrier_hole):
    /// a barrier that is zero inside r_p, and no crossing check.
    pub(super) hole: bool,
}

/// The result of integrating one island over a period.
#[derive(Clone, Default)]
pub(super) struct Advance<const D: usize> {
    pub(super) positions: Vec<Vector<D>>,
    pub(super) clocks: Vec<Real>,
    pub(super) paused: Vec<bool>,
    pub(super) speeds: Vec<Real>,
    pub(super) substep: Real,
    pub(super) substeps: u32,
    pub(super) closest: Option<(Real, u32, u32, Real)>,
}

/// Lone agents planned side by side (see `PlannerContext::advance_lone_block`).
pub(super) const BLOCK: usize = 8;

/// The capture radius of [`crate::capture`], as a fraction of ω_max h (the farthest a
/// virtual agent moves in a period), or the planner tolerance if that is larger:
/// 5e-6 m at 0.5 m/s and 1 kHz. A member may jump onto its point of g = 0 by at most
/// this, and a pair slides along R_p only within this of it. A member spinning round
/// that point at the error floor stays 1e-6 to 1e-5 m from it, and a pair chattering
/// across R_p about 1e-6 m from the sphere (measured on the four-corner Monte Carlo),
/// so the floor's error is of that size already; the exact solution converges to
/// the point, and stays on the sphere.
pub(super) const CAPTURE_REACH: Real = 1e-2;
/// The smallest substep a barrier rejection may reach, as a fraction of h.
pub(super) const BARRIER_FLOOR: Real = 1e-10;
/// Below this fraction of h the error test is waived. The planner's field jumps where
/// η switches on or off (at R_p) or turns over (at g = 0). The sliding modes that
/// the capture rules recognise are integrated as Filippov's solutions; anywhere else
/// that no step size meets the error test (a slide with several pairs at once, a
/// spin in 3-D, a crossing), the substep stays at this floor (1 µs at 1 kHz), so the
/// chattering it leaves is below ω_max·1e-3·h per substep (5e-7 m at ω = 0.5 m/s
/// and 1 kHz).
pub(super) const ERROR_FLOOR: Real = 1e-3;

impl<'a, const D: usize> PlannerContext<'a, D> {
    pub(super) fn new(
        s: &Settings,
        trajectories: &'a [Trajectory<D>],
        class_of: &'a [u32],
        classes: &'a [ClassModel],
        (omega_max, filippov, hole): (Real, bool, bool),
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
            hole,
        }
    }

    pub(super) fn gains(&self, i: u32) -> &PlannerGains {
        &self.classes[self.class_of[i as usize] as usize].planner
    }

    /// Member k's (agent i's) w at `p` and clock `tau`, given its barrier sum and
    /// whether η is on, with its clock's rate (0 while Assumption IV.2 pauses it).
    #[inline]
    pub(super) fn field(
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
    pub(super) fn desired(
        &self,
        i: u32,
        tau: Real,
        in_range: bool,
    ) -> (Vector<D>, Vector<D>, Real) {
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
    pub(super) fn velocities(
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
            let s2 = off.norm_squared();
            if s2 < self.outer2 {
                // The planted bug: (2)'s formula gives 0 again inside r_p.
                let g = if self.hole && s2 <= self.inner2 {
                    Vector::<D>::zeros()
                } else {
                    barrier_gradient(&off, self.inner2, self.outer2)
                };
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

    /// Whether every pair stays farther than r_p along the straight motion `a → b`;
    /// returns the first offending pair otherwise.
    pub(super) fn barrier_holds(
        &self,
        pairs: &[(u32, u32)],
        a: &[Vector<D>],
        b: &[Vector<D>],
    ) -> Result<(), (u32, u32)> {
        if self.hole {
            return Ok(());
        }
        for &(i, j) in pairs {
            let d0 = a[i as usize] - a[j as usize];
            let d1 = b[i as usize] - b[j as usize];
            if segment_min_distance2(&d0, &d1) <= self.inner2 {
                return Err((i, j));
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
    pub(super) fn stage(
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
    pub(super) fn advance(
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
        let (mut done, mut substeps) = (0.0, 0);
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
            let err = local_error([k1, k2, k3, k4], captured, hs);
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
            accept_substep(
                (p, clock, paused, &mut out.speeds),
                (next, next_clock, stage),
                [q1, q2, q3],
                captured,
                hs,
            );
            std::mem::swap(k1, k4);
            std::mem::swap(r1, r4);
            std::mem::swap(q1, q4);
            done += hs;
            substeps += 1;
            closest_pair(&mut closest, members, pairs, p, t0 + done);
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
        for k in (0..m).filter(|&k| !captured[k]) {
            out.speeds[k] = k1[k].norm();
        }
        out.substep = h.min(h_total);
        out.substeps = substeps;
        out.closest = closest;
        Ok(())
    }
}

/// The Bogacki–Shampine local error of a substep of `hs` seconds from its four
/// stage velocities, over the free members (a captured one solves g = 0). √ is
/// monotone and correctly rounded: the largest norm is √ of the largest square.
#[inline]
fn local_error<const D: usize>(k: [&[Vector<D>]; 4], captured: &[bool], hs: Real) -> Real {
    let [k1, k2, k3, k4] = k;
    (0..captured.len())
        .filter(|&i| !captured[i])
        .map(|i| {
            (k1[i] * (-5.0 / 72.0) + k2[i] * (1.0 / 12.0) + k3[i] * (1.0 / 9.0) - k4[i] * 0.125)
                .norm_squared()
        })
        .fold(0.0, Real::max)
        .sqrt()
        * hs
}

/// An accepted substep of `hs` seconds: positions and clocks move to `next`, each
/// member's pause flag is set from its clock rates `q`, and a captured member's
/// speed is how it moved along its point.
#[inline]
fn accept_substep<const D: usize>(
    (p, clock, paused, speeds): (&mut [Vector<D>], &mut [Real], &mut [bool], &mut [Real]),
    (next, next_clock, stage): (&[Vector<D>], &[Real], &[Vector<D>]),
    [q1, q2, q3]: [&[Real]; 3],
    captured: &[bool],
    hs: Real,
) {
    for k in 0..captured.len() {
        if captured[k] {
            // How it moved along its point, from stage 3 (at 3h/4) on: the jump onto
            // the point, at stage 2 of its first substep, is not motion.
            speeds[k] = (next[k] - stage[k]).norm() / (0.25 * hs);
        }
        // Held back by Assumption IV.2 at some stage: stopped, or slowed to 1 − λ
        // while its pair slides along R_p. The clock-deadlock check also asks that
        // nobody move, and a virtual agent that follows a clock running at 1 − λ
        // moves at about (1 − λ)‖q̇^d‖, so a team it stops has clocks creeping at
        // 1 − λ below (stall speed)/‖q̇^d‖ (1.5e-5 at the defaults, 5e-6 m/s, and
        // 0.335 m/s): stopped in all but name.
        paused[k] = q1[k] < 1.0 || q2[k] < 1.0 || q3[k] < 1.0;
        p[k] = next[k];
        clock[k] = next_clock[k];
    }
}

/// Keeps in `closest` the island's closest pair of virtual agents so far, as
/// `(squared distance, vehicle, vehicle, time)`.
#[inline]
fn closest_pair<const D: usize>(
    closest: &mut Option<(Real, u32, u32, Real)>,
    members: &[u32],
    pairs: &[(u32, u32)],
    p: &[Vector<D>],
    time: Real,
) {
    for &(a, b) in pairs {
        let d2 = (p[a as usize] - p[b as usize]).norm_squared();
        if closest.is_none_or(|c| d2 < c.0) {
            *closest = Some((d2, members[a as usize], members[b as usize], time));
        }
    }
}

/// The start of an explicit stage at `a` (s) along `(w, rate)`: `p + a w` for the
/// free members (a captured one starts where it is, for `hold_captured` to move),
/// and clocks `clock + a · rate`.
pub(super) fn stage_start<const D: usize>(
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
pub(super) enum StageFailure {
    /// The straight motion of this pair (members) came within r_p.
    Crossing(u32, u32),
    /// This captured member could not be held at its point of g = 0.
    Release(usize),
}

/// The buffers of one island's integration, reused island after island; `out`
/// holds the last island's result.
#[derive(Default)]
pub(super) struct IslandScratch<const D: usize> {
    pub(super) grad: Vec<Vector<D>>,
    /// The field at the four stages of a substep.
    pub(super) k: [Vec<Vector<D>>; 4],
    /// Whether each member has a neighbour within R_p, at each stage.
    pub(super) range: [Vec<bool>; 4],
    /// How fast each member's clock runs, at each stage.
    pub(super) rate: [Vec<Real>; 4],
    pub(super) stage: Vec<Vector<D>>,
    pub(super) stage_clock: Vec<Real>,
    pub(super) next: Vec<Vector<D>>,
    pub(super) next_clock: Vec<Real>,
    /// Members held at their point of g = 0 in this substep (see `crate::capture`),
    /// and those released from it for the rest of the period.
    pub(super) captured: Vec<bool>,
    pub(super) released: Vec<bool>,
    pub(super) out: Advance<D>,
}

impl<const D: usize> IslandScratch<D> {
    /// Room for an island of `m` members (contents unspecified).
    pub(super) fn resize(&mut self, m: usize) {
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
