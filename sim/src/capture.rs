//! Filippov's solutions where the planner's field (7) jumps: a member held at a
//! point of `g = 0` (2-D), and a pair sliding along R_p.
//!
//! The field (7) is discontinuous where `g_i = 0` while `η_i` is on: `η_i = γ v/‖v‖`
//! turns over with `g_i`. Near a point `p*` where `g_i` vanishes and `V_i` is locally
//! convex (a virtual agent held against its goal by its neighbours' barriers), the
//! exact solution spirals into `p*`: along it `V_i` falls at the rate
//! `ρ‖g‖²/(‖g − η‖ + σ)` whatever `η` is (`η ⊥ g`), while `η` turns it round `p*` at
//! the speed `ργ/(‖g − η‖ + σ)`, ever faster in angle as it closes in. An error
//! control can follow that spin only with substeps at its floor.
//!
//! In 2-D, as `g_i` turns round `0` so does `v_i` (a quarter turn ahead), so the
//! limits of `w_i` at `p*` fill the circle `q̇^d + (ργ/(γ + σ)) S¹` and Filippov's set
//! there is the disk it bounds. The Filippov solution may therefore stay on
//! `g_i = 0` while the velocity that keeps it there, from `d g_i/dt = 0`,
//!
//! ```text
//! ṗ* = H⁻¹ (q̇^d + Σ_j ∇²A_ij w_j),   H = I + Σ_j ∇²A_ij   (the Hessian of V_i),
//! ```
//!
//! lies in that disk. That is the limit the exact spiral converges to: relative to
//! `p*`, the motion of `p*` turns with the spin and averages out (for `‖ṗ* − q̇^d‖`
//! below the disk's radius `ργ/(γ + σ)` the weighted mean of its radial part over a
//! turn is zero), while the pull `−H(p − p*)` draws the agent in. Beyond the disk the
//! agent lags `p*` at a fixed offset where `g ≠ 0` and the field is smooth, which
//! the error control follows with ordinary substeps.
//!
//! **The rule.** At the start of each substep a member is *captured* when all of
//! these hold (see [`Capture::captures`]):
//!
//! - η is on: a neighbour within R_p, and `p ≠ q^d`;
//! - `‖g‖ ≤ SPIN · γ`, so that η dominates the push `g − η`;
//! - `H ≻ 0` (a Cholesky factorisation exists): `p*` is a strict local minimum of `V_i`
//!   in `p_i`, which the exact solution approaches;
//! - the Newton step `‖H⁻¹ g‖` is at most the capture radius: the larger of the
//!   planner tolerance and `1e-2 · ω_max · h` (a member spinning at the error floor
//!   stays 1e-6 to 1e-5 m from `p*` at 1 kHz, so the jump onto it is of the size of
//!   the error the floor leaves anyway);
//! - `‖ṗ* − q̇^d‖ ≤ 0.9 ργ/(γ + σ)`: inside Filippov's disk, with a margin for the
//!   change of `ṗ*` within the substep;
//! - no island partner is captured, so that each `p*` depends on free members only.
//!
//! At each stage of the substep a captured member sits at `p*`, solved by Newton's
//! method from where it is, with the free members where that stage puts them. If
//! Newton fails (no convergence, `H` not positive definite, a pair at r_p, or no
//! neighbour left within R_p), the member is released and the substep is redone with
//! it free. The error test then covers the free members only; a captured member's
//! position is the solution of an algebraic equation, to Newton's tolerance.
//!
//! In 3-D the limits of `v/‖v‖` lie in a plane (`v_2 = v_3` where `g_1 ≠ 0`), so
//! Filippov's set is a flat disk and staying on `g = 0` needs `ṗ*` in that plane;
//! Tether does not capture there, and the error floor handles the spin as before.

use crate::controllers::PlannerGains;
use crate::potential::{barrier_gradient_coefficient, barrier_hessian};
use crate::{Matrix, Real, Vector};

/// A member may be captured only while `‖g‖ ≤ SPIN · γ`.
const SPIN: Real = 1e-2;
/// A member may be captured only while `ṗ*` is within this fraction of Filippov's disk.
const DISK_MARGIN: Real = 0.9;
/// Newton's method stops once a step is below this fraction of the planner tolerance.
const NEWTON_STOP: Real = 1e-3;
/// Newton's method gives up after this many steps.
const NEWTON_STEPS: usize = 16;

/// One island's barrier, for the capture rule: its pairs (member indices) and radii.
pub(crate) struct Capture<'a> {
    pub pairs: &'a [(u32, u32)],
    /// r_p², m².
    pub inner2: Real,
    /// R_p², m².
    pub outer2: Real,
    /// The planner tolerance per period, m (Newton's method stops well below it).
    pub tolerance: Real,
    /// The largest jump onto `p*` that a capture may make, m.
    pub radius: Real,
}

/// `V_k`'s gradient and Hessian in `p_k`.
struct Model<const D: usize> {
    gradient: Vector<D>,
    hessian: Matrix<D>,
    /// `Σ_j ∇²A_kj w_j`, when velocities were given.
    drift: Vector<D>,
    /// Whether some neighbour is within R_p.
    in_range: bool,
}

impl Capture<'_> {
    /// The partners of member `k` among the island's pairs.
    fn partners(&self, k: usize) -> impl Iterator<Item = usize> + '_ {
        self.pairs.iter().filter_map(move |&(a, b)| {
            if a as usize == k {
                Some(b as usize)
            } else if b as usize == k {
                Some(a as usize)
            } else {
                None
            }
        })
    }

    /// `V_k`'s gradient and Hessian with member `k` at `at` and the others at `p`
    /// (`p[k]` unread), and the drift term if `w` is given; `None` if a pair is at or
    /// within r_p, outside the barrier's domain.
    fn model<const D: usize>(
        &self,
        k: usize,
        at: &Vector<D>,
        goal: &Vector<D>,
        p: &[Vector<D>],
        w: Option<&[Vector<D>]>,
    ) -> Option<Model<D>> {
        let mut m = Model {
            gradient: at - goal,
            hessian: Matrix::<D>::identity(),
            drift: Vector::<D>::zeros(),
            in_range: false,
        };
        for j in self.partners(k) {
            let off = at - p[j];
            let s = off.norm_squared();
            if s <= self.inner2 {
                return None;
            }
            if s >= self.outer2 {
                continue;
            }
            m.in_range = true;
            m.gradient += off * barrier_gradient_coefficient(s, self.inner2, self.outer2);
            let hess = barrier_hessian(&off, self.inner2, self.outer2);
            m.hessian += hess;
            if let Some(w) = w {
                m.drift += hess * w[j];
            }
        }
        Some(m)
    }

    /// The point `p*` near `from` where `g_k = 0` with the others at `p`: Newton's
    /// method, requiring `H ≻ 0` and a neighbour within R_p at every iterate.
    pub(crate) fn equilibrium<const D: usize>(
        &self,
        k: usize,
        from: &Vector<D>,
        goal: &Vector<D>,
        p: &[Vector<D>],
    ) -> Option<Vector<D>> {
        let mut x = *from;
        for _ in 0..NEWTON_STEPS {
            let m = self.model(k, &x, goal, p, None)?;
            if !m.in_range {
                return None;
            }
            let step = m.hessian.cholesky()?.solve(&m.gradient);
            x -= step;
            if !x.iter().all(|c| c.is_finite()) {
                return None;
            }
            if step.norm() <= NEWTON_STOP * self.tolerance {
                return Some(x);
            }
        }
        None
    }

    /// Whether member `k` at `p[k]`, with desired point `goal` and velocity
    /// `desired_velocity` (zero while its clock is paused), the others at `p` moving
    /// at `w`, and its barrier sum `barrier` (`Σ_j ∂A/∂p_k`), is captured by the rule
    /// of this module. `captured` holds the members captured so far.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn captures<const D: usize>(
        &self,
        k: usize,
        p: &[Vector<D>],
        goal: &Vector<D>,
        desired_velocity: &Vector<D>,
        barrier: &Vector<D>,
        w: &[Vector<D>],
        gains: &PlannerGains,
        captured: &[bool],
    ) -> bool {
        if D != 2 {
            return false;
        }
        let attraction = p[k] - goal;
        // η off (the field is smooth), or η does not dominate the push.
        if attraction.norm_squared() == 0.0
            || (attraction + barrier).norm_squared() > (SPIN * gains.gamma).powi(2)
            || self.partners(k).any(|j| captured[j])
        {
            return false;
        }
        let Some(m) = self.model(k, &p[k], goal, p, Some(w)) else {
            return false;
        };
        let Some(factor) = m.hessian.cholesky() else {
            return false;
        };
        if !m.in_range || factor.solve(&m.gradient).norm() > self.radius {
            return false;
        }
        let hold = factor.solve(&(desired_velocity + m.drift));
        let disk = gains.planner_speed * gains.gamma / (gains.gamma + gains.sigma);
        (hold - desired_velocity).norm() <= DISK_MARGIN * disk
    }
}

/// Filippov's rule for a pair sliding along R_p.
///
/// η switches on where a neighbour comes within R_p (and Assumption IV.2 pauses
/// the clock), so the field (7) jumps across the sphere `‖p_a − p_b‖ = R_p` for a
/// member whose only neighbour in range is the other. Where the field inside drives
/// the pair apart and the one outside draws it together, no solution crosses: the
/// pair slides along the sphere (a Filippov sliding mode), and an error control can
/// follow the chattering across it only with substeps at its floor. Filippov's
/// solution moves both members by `λ F_in + (1 − λ) F_out`, clocks included, with
/// the one λ in [0, 1] that keeps the distance constant:
///
/// ```text
/// λ = ḋ_out / (ḋ_out − ḋ_in),   ḋ = (p_a − p_b)·(w_a − w_b)/‖p_a − p_b‖.
/// ```
///
/// The engine takes a pair as sliding at the start of a substep when its distance
/// is within the capture radius of R_p, the pair is the only neighbour in range of
/// at least one of its members (so that some η jumps), neither member is captured,
/// and `ḋ_out < 0 < ḋ_in`. Within the substep the weight is recomputed at each
/// stage; where the pair no longer slides it is 1 inside R_p and 0 outside, which is
/// the field (7) itself. The combined field is smooth along the sphere, so the
/// error control takes ordinary substeps there.
pub(crate) struct Slide;

impl Slide {
    /// Whether the pair slides, given `off · (w_a − w_b)` with the pair counted out
    /// of range (`out_rate`) and in range (`in_rate`).
    pub(crate) fn slides(out_rate: Real, in_rate: Real) -> bool {
        out_rate < 0.0 && in_rate > 0.0
    }

    /// Filippov's weight λ of the field inside R_p; where the pair does not slide,
    /// 1 if it is `inside` and 0 if not.
    pub(crate) fn weight(out_rate: Real, in_rate: Real, inside: bool) -> Real {
        if Self::slides(out_rate, in_rate) {
            out_rate / (out_rate - in_rate)
        } else if inside {
            1.0
        } else {
            0.0
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::controllers::{barrier_gradient, planner_velocity};

    fn v2(x: Real, y: Real) -> Vector<2> {
        Vector::<2>::new(x, y)
    }

    const GAINS: PlannerGains = PlannerGains {
        planner_speed: 0.5,
        sigma: 1.0,
        gamma: 0.1,
    };

    /// Member 0 with its goal at (−3, 0), held back by members 1 and 2 at (0, ±0.3)
    /// (r_p = 0.5, R_p = 0.7): V_0 has a strict minimum near (0.609, 0), inside R_p
    /// of both (a pocket; a single neighbour head-on would make a saddle).
    fn held() -> (Capture<'static>, Vector<2>, Vec<Vector<2>>) {
        let capture = Capture {
            pairs: &[(0, 1), (0, 2)],
            inner2: 0.25,
            outer2: 0.49,
            tolerance: 1e-7,
            radius: 5e-7,
        };
        let goal = v2(-3.0, 0.0);
        let start = vec![v2(0.62, 0.01), v2(0.0, 0.3), v2(0.0, -0.3)];
        (capture, goal, start)
    }

    /// Σ_j ∂A/∂p_0, by the planner's own function.
    fn barrier0(capture: &Capture<'_>, p: &[Vector<2>]) -> Vector<2> {
        (1..p.len())
            .map(|j| barrier_gradient(&(p[0] - p[j]), capture.inner2, capture.outer2))
            .sum()
    }

    fn g0(capture: &Capture<'_>, goal: &Vector<2>, p: &[Vector<2>]) -> Vector<2> {
        p[0] - goal + barrier0(capture, p)
    }

    #[test]
    fn the_sliding_weight_keeps_the_distance_constant() {
        let (out_rate, in_rate) = (-0.3, 0.1);
        assert!(Slide::slides(out_rate, in_rate));
        let lambda = Slide::weight(out_rate, in_rate, true);
        assert!((0.0..=1.0).contains(&lambda));
        assert!((lambda * in_rate + (1.0 - lambda) * out_rate).abs() < 1e-16);
        // Crossing, not sliding: the field of the side the pair is on.
        assert!(!Slide::slides(0.2, 0.1) && !Slide::slides(-0.2, -0.1));
        assert_eq!(Slide::weight(0.2, 0.1, true), 1.0);
        assert_eq!(Slide::weight(-0.2, -0.1, false), 0.0);
    }

    #[test]
    fn newton_finds_the_zero_of_the_gradient() {
        let (capture, goal, p) = held();
        let x = capture.equilibrium(0, &p[0], &goal, &p).expect("converges");
        let at = [x, p[1], p[2]];
        let g = g0(&capture, &goal, &at);
        assert!(g.norm() < 1e-12, "g = {g}");
        // On the axis by symmetry, and within R_p of both neighbours.
        assert!(x[1].abs() < 1e-12, "p* = {x}");
        assert!((1..3).all(|j| (x - p[j]).norm_squared() < capture.outer2));
    }

    #[test]
    fn a_member_at_the_minimum_is_captured_and_one_away_from_it_is_not() {
        let (capture, goal, mut p) = held();
        p[0] = capture.equilibrium(0, &p[0], &goal, &p).expect("converges");
        let barrier = barrier0(&capture, &p);
        let still = [Vector::<2>::zeros(); 3];
        let zero = Vector::<2>::zeros();
        assert!(capture.captures(0, &p, &goal, &zero, &barrier, &still, &GAINS, &[false; 3]));
        // Not while its partner is captured.
        assert!(!capture.captures(
            0,
            &p,
            &goal,
            &zero,
            &barrier,
            &still,
            &GAINS,
            &[false, true, false]
        ));
        // Not when the jump onto p* would exceed the capture radius (1e-6 m off p*).
        let mut off = p.clone();
        off[0][1] += 1e-6;
        let barrier = barrier0(&capture, &off);
        assert!(!capture.captures(0, &off, &goal, &zero, &barrier, &still, &GAINS, &[false; 3]));
        // Not in 3-D, even at the same point (the rule's guard: see the module's notes).
        let p3: Vec<Vector<3>> = p
            .iter()
            .map(|v| Vector::<3>::new(v[0], v[1], 0.0))
            .collect();
        let (goal3, z3) = (
            Vector::<3>::new(goal[0], goal[1], 0.0),
            Vector::<3>::zeros(),
        );
        let b3 = Vector::<3>::new(barrier[0], barrier[1], 0.0);
        assert!(!capture.captures(0, &p3, &goal3, &z3, &b3, &[z3; 3], &GAINS, &[false; 3]));
    }

    #[test]
    fn a_neighbour_too_fast_for_the_spin_releases_the_member() {
        let (capture, goal, mut p) = held();
        p[0] = capture.equilibrium(0, &p[0], &goal, &p).expect("converges");
        let barrier = barrier0(&capture, &p);
        let zero = Vector::<2>::zeros();
        // ṗ* = H⁻¹ ∇²A_01 w_1: member 1 moving along x drags p* with it. Find the
        // speed at which ‖ṗ*‖ reaches 0.9 of the disk ργ/(γ + σ), independently: by
        // finite differences of p* in p_1.
        let h = 1e-6;
        let mut moved = p.clone();
        moved[1][0] += h;
        let shifted = capture
            .equilibrium(0, &p[0], &goal, &moved)
            .expect("converges");
        let gain = (shifted - p[0]).norm() / h; // ‖∂p*/∂p_1‖ along x
        let limit =
            DISK_MARGIN * GAINS.planner_speed * GAINS.gamma / (GAINS.gamma + GAINS.sigma) / gain;
        for (speed, held) in [(0.99 * limit, true), (1.01 * limit, false)] {
            let w = [zero, v2(speed, 0.0), zero];
            let got = capture.captures(0, &p, &goal, &zero, &barrier, &w, &GAINS, &[false; 3]);
            assert_eq!(got, held, "at {speed} m/s against the limit {limit} m/s");
        }
    }

    #[test]
    fn the_exact_field_spins_round_the_captured_point_without_leaving_it() {
        // The premise of the rule: near p*, η turns the agent round p* while V_0 falls.
        // Integrate (7) itself with tiny Euler steps from 2e-7 m off p*: over 60 µs it
        // turns round p* more than once, and its distance to p* never grows by more
        // than Euler's own drift (a relative 1e-3 here).
        let (capture, goal, mut p) = held();
        let star = capture.equilibrium(0, &p[0], &goal, &p).expect("converges");
        p[0] = star + v2(0.0, 2e-7);
        let (zero, dt) = (Vector::<2>::zeros(), 1e-9);
        let mut worst: Real = 0.0;
        let mut turned = 0.0;
        let mut last = (p[0] - star).y.atan2((p[0] - star).x);
        for _ in 0..60_000 {
            let b = barrier0(&capture, &p);
            let w = planner_velocity(&p[0], &goal, &zero, &b, true, &GAINS).velocity;
            p[0] += w * dt;
            worst = worst.max((p[0] - star).norm());
            let angle = (p[0] - star).y.atan2((p[0] - star).x);
            let mut d = angle - last;
            if d > std::f64::consts::PI {
                d -= std::f64::consts::TAU;
            } else if d < -std::f64::consts::PI {
                d += std::f64::consts::TAU;
            }
            turned += d;
            last = angle;
        }
        assert!(worst <= 2e-7 * (1.0 + 1e-3), "left p*: {worst} m");
        assert!(
            turned.abs() > std::f64::consts::TAU,
            "turned only {turned} rad"
        );
    }
}
