//! The closest approach of a vehicle pair within one control period, and how far a
//! vehicle can stray from its position at either end of a period.
//!
//! Over a period the input is held, so the relative motion of a pair is a known
//! quadratic in time and its squared distance a quartic. The least distance is
//! found exactly (to rounding): at an end of the period or at a real root of the
//! quartic's derivative, a cubic whose roots are isolated between the zeros of its
//! own derivative and then found by safeguarded Newton iteration. Nothing is
//! sampled, so a pass that lasts a whole period of a slow loop is never missed.
//!
//! Beside it, the data the passes share about where the vehicles went: the
//! Verlet list ([`Verlet`]), what the dynamics pass saw ([`Moved`]) and how clear a
//! small team is of a radius ([`clearance`]).

use crate::neighbours::{FEW, Pair};
use crate::{Real, Vector};

/// The closest approach of a vehicle pair during the period that just ended, from
/// the relative state at its end: relative position `d`, velocity `dv` and the held
/// relative acceleration `da`. Over the period the relative position was
/// `x(σ) = d − dv σ + ½ da σ²` for `σ ∈ [0, h]` back in time (exact for the held
/// input). Returns (the least ‖x(σ)‖ over the period, the σ where it occurs); with
/// `h = 0`, just (‖d‖, 0). Ties go to the latest time (the smallest σ).
pub(crate) fn closest_in_period<const D: usize>(
    d: &Vector<D>,
    dv: &Vector<D>,
    da: &Vector<D>,
    h: Real,
) -> (Real, Real) {
    let at = |s: Real| (d - dv * s + da * (0.5 * s * s)).norm();
    let end = d.norm();
    if h == 0.0 || (dv.norm_squared() == 0.0 && da.norm_squared() == 0.0) {
        return (end, 0.0);
    }
    // ½ d/dσ ‖x‖² = x · x' with x' = −dv + da σ: the cubic c3 σ³ + c2 σ² + c1 σ + c0.
    let c3 = 0.5 * da.norm_squared();
    let c2 = -1.5 * dv.dot(da);
    let c1 = dv.norm_squared() + d.dot(da);
    let c0 = -d.dot(dv);
    let g = |s: Real| ((c3 * s + c2) * s + c1) * s + c0;
    let dg = |s: Real| (3.0 * c3 * s + 2.0 * c2) * s + c1;
    // The cubic is monotone between consecutive breakpoints: the ends and the zeros
    // of its derivative inside the period.
    let mut breaks = [0.0, h, h, h];
    let mut n = 1;
    for s in quadratic_roots(3.0 * c3, 2.0 * c2, c1) {
        if s > 0.0 && s < h {
            breaks[n] = s;
            n += 1;
        }
    }
    breaks[n] = h;
    breaks[1..n].sort_unstable_by(Real::total_cmp);
    let mut best = (end, 0.0);
    let mut consider = |s: Real| {
        let v = at(s);
        if v < best.0 {
            best = (v, s);
        }
    };
    for k in 0..n {
        let (a, b) = (breaks[k], breaks[k + 1]);
        let (ga, gb) = (g(a), g(b));
        // A minimum of ‖x‖² where the cubic rises through zero; the breakpoints are
        // candidates themselves (a turning point of the cubic can touch zero).
        if k > 0 {
            consider(a);
        }
        if ga < 0.0 && gb > 0.0 {
            consider(monotone_root(&g, &dg, a, b, ga));
        }
    }
    consider(h);
    best
}

/// The real roots of `a s² + b s + c` (fewer where there are none, or where the
/// polynomial is constant), computed without cancellation.
fn quadratic_roots(a: Real, b: Real, c: Real) -> impl Iterator<Item = Real> {
    let mut roots = [Real::NAN; 2];
    if a == 0.0 {
        if b != 0.0 {
            roots[0] = -c / b;
        }
    } else {
        let disc = b * b - 4.0 * a * c;
        if disc >= 0.0 {
            let q = -0.5 * (b + disc.sqrt().copysign(b));
            roots[0] = q / a;
            if q != 0.0 {
                roots[1] = c / q;
            }
        }
    }
    roots.into_iter().filter(|s| s.is_finite())
}

/// The root of `g` in `[a, b]`, where `g` rises from `g(a) < 0` to `g(b) > 0`:
/// Newton's method, falling back on bisection whenever a step leaves the bracket,
/// until the bracket cannot shrink.
fn monotone_root(
    g: &impl Fn(Real) -> Real,
    dg: &impl Fn(Real) -> Real,
    mut a: Real,
    mut b: Real,
    ga: Real,
) -> Real {
    debug_assert!(ga < 0.0);
    let mut s = a - ga / dg(a);
    if !(s > a && s < b) {
        s = 0.5 * (a + b);
    }
    for _ in 0..200 {
        let gs = g(s);
        if gs == 0.0 {
            return s;
        }
        if gs < 0.0 {
            a = s;
        } else {
            b = s;
        }
        let newton = s - gs / dg(s);
        let mid = 0.5 * (a + b);
        if mid <= a || mid >= b {
            break;
        }
        s = if newton > a && newton < b {
            newton
        } else {
            mid
        };
    }
    s
}

/// A bound on how far a vehicle strays, during a period of length `h`, from its
/// position at either end of it: with `speed` at least its speed at both ends and
/// `accel` at least the norm of the held acceleration, `speed h + ½ accel h²` (the
/// motion is `v σ + ½ a σ²` from either end, with `v` that end's velocity). Applied
/// to the team's largest speed and acceleration, it bounds every vehicle's stray.
pub(crate) fn stray(speed: Real, accel: Real, h: Real) -> Real {
    speed * h + 0.5 * accel * h * h
}

/// Candidate vehicle pairs kept over many periods (a Verlet list): every pair whose
/// reference points (the vehicles' positions when it was made, rounded to f32) were
/// within `cutoff + skin`. While every vehicle stays within `skin / 2` of its
/// reference, every pair within `cutoff` is among them.
pub(super) struct Verlet<const D: usize> {
    pub(super) refs: Vec<[f32; D]>,
    pub(super) candidates: Vec<Pair>,
    pub(super) skin: Real,
}

/// A reference point as a vector (exactly).
pub(super) fn reference<const D: usize>(r: &[f32; D]) -> Vector<D> {
    Vector::<D>::from_fn(|k, _| Real::from(r[k]))
}

/// What the dynamics pass saw of the new states: the bounding boxes of the vehicles
/// and of the virtual agents, and the largest ‖q − p‖ (its square while summing up).
pub(super) struct Moved<const D: usize> {
    pub(super) q: ([Real; D], [Real; D]),
    pub(super) p: ([Real; D], [Real; D]),
    pub(super) max_error: Real,
    /// The largest distance of a vehicle from its Verlet reference (0 without one).
    pub(super) max_shift: Real,
    /// The largest ‖q̇‖² of any vehicle at either end of the period, and the largest
    /// ‖u + d‖² it held: squares while summing up, and from them the farthest any
    /// vehicle can have strayed ([`stray`], computed once a period).
    pub(super) max_speed2: Real,
    pub(super) max_accel2: Real,
    /// The largest |coordinate| of the boxes (set once they are complete).
    pub(super) scale: Real,
}

impl<const D: usize> Moved<D> {
    /// A bound on the rounding of distances at these coordinates: far below the
    /// margins of the triangle inequalities that use it.
    pub(super) fn slack(&self) -> Real {
        64.0 * Real::EPSILON * self.scale
    }

    pub(super) fn new() -> Self {
        Self {
            q: ([Real::INFINITY; D], [Real::NEG_INFINITY; D]),
            p: ([Real::INFINITY; D], [Real::NEG_INFINITY; D]),
            max_error: 0.0,
            max_shift: 0.0,
            max_speed2: 0.0,
            max_accel2: 0.0,
            scale: 0.0,
        }
    }

    pub(super) fn merge(mut self, o: &Self) -> Self {
        for k in 0..D {
            self.q.0[k] = self.q.0[k].min(o.q.0[k]);
            self.q.1[k] = self.q.1[k].max(o.q.1[k]);
            self.p.0[k] = self.p.0[k].min(o.p.0[k]);
            self.p.1[k] = self.p.1[k].max(o.p.1[k]);
        }
        self.max_error = self.max_error.max(o.max_error);
        self.max_shift = self.max_shift.max(o.max_shift);
        self.max_speed2 = self.max_speed2.max(o.max_speed2);
        self.max_accel2 = self.max_accel2.max(o.max_accel2);
        self
    }
}

/// How much farther than `radius` apart the closest two of the `n` points are, less
/// the rounding of the distances at their coordinates, for teams of at most [`FEW`]
/// (all pairs, as the search itself tests them); 0 (nothing known) for larger teams
/// or non-finite points.
pub(super) fn clearance<const D: usize>(
    n: usize,
    point: impl Fn(usize) -> Vector<D>,
    radius: Real,
) -> Real {
    if n > FEW {
        return 0.0;
    }
    let (mut least, mut scale): (Real, Real) = (Real::INFINITY, 0.0);
    for i in 0..n {
        let a = point(i);
        if !a.iter().all(|x| x.is_finite()) {
            return 0.0;
        }
        scale = a.iter().fold(scale, |m, x| m.max(x.abs()));
        for j in i + 1..n {
            least = least.min((a - point(j)).norm_squared());
        }
    }
    least.sqrt() - radius - 64.0 * Real::EPSILON * scale.max(radius)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn v(x: Real, y: Real) -> Vector<2> {
        Vector::<2>::new(x, y)
    }

    /// The least distance of the exact motion sampled at `k + 1` instants.
    fn sampled<const D: usize>(
        d: &Vector<D>,
        dv: &Vector<D>,
        da: &Vector<D>,
        h: Real,
        k: usize,
    ) -> Real {
        (0..=k)
            .map(|i| {
                let s = h * i as Real / k as Real;
                (d - dv * s + da * (0.5 * s * s)).norm()
            })
            .fold(Real::INFINITY, Real::min)
    }

    #[test]
    fn the_closest_approach_inside_a_period_is_found() {
        // Passing each other at 0.1 m, the closest point half a period before the tick.
        let (d, back) = closest_in_period(&v(0.0005, 0.1), &v(1.0, 0.0), &v(0.0, 0.0), 1e-3);
        assert!(
            (d - 0.1).abs() < 1e-15 && (back - 5e-4).abs() < 1e-15,
            "{d} {back}"
        );
        // Receding all period: the start was closest.
        let (d, back) = closest_in_period(&v(0.3, 0.0), &v(1.0, 0.0), &v(0.0, 0.0), 1e-3);
        assert!((d - 0.299).abs() < 1e-12 && back == 1e-3);
        // Approaching all period: the end is closest; at t = 0 nothing is looked back at.
        assert_eq!(
            closest_in_period(&v(0.3, 0.0), &v(-1.0, 0.0), &v(0.0, 0.0), 1e-3),
            (0.3, 0.0)
        );
        assert_eq!(
            closest_in_period(&v(0.3, 0.0), &v(1.0, 0.0), &v(0.0, 0.0), 0.0),
            (0.3, 0.0)
        );
    }

    #[test]
    fn a_pass_that_the_linear_part_misses_is_found() {
        // x(σ) = (−(1 − σ)², 1 − σ) passes through contact at σ = 1, while the
        // closest point of its linear part (σ = 0.6) is 0.43 m away.
        let (d, dv, da) = (v(-1.0, 1.0), v(-2.0, 1.0), v(-2.0, 0.0));
        let x1 = d - dv + da * 0.5;
        assert_eq!(x1, v(0.0, 0.0));
        let (dist, back) = closest_in_period(&d, &dv, &da, 2.0);
        assert!(dist < 1e-15 && (back - 1.0).abs() < 1e-12, "{dist} {back}");
    }

    #[test]
    fn the_stray_bound_covers_the_motion() {
        // A vehicle braked to a reversal: it strays farthest from its start
        // mid-period, and the bound covers the motion from both ends.
        let (v0, a, h) = (Vector::<2>::new(2.0, 0.0), Vector::<2>::new(-4.0, 0.0), 1.0);
        let v1 = v0 + a * h;
        let s = stray(v0.norm().max(v1.norm()), a.norm(), h);
        for i in 0..=1000 {
            let t = h * i as Real / 1000.0;
            let from_start = (v0 * t + a * (0.5 * t * t)).norm();
            let from_end = (-(v1 * t) + a * (0.5 * t * t)).norm();
            assert!(from_start <= s && from_end <= s);
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

        /// Over rates from 1 kHz to 0.05 Hz, relative states of every size: the
        /// closest approach is never above the densest sampling of the exact motion,
        /// and the motion itself reaches it.
        #[test]
        fn the_closest_approach_is_the_least_of_the_exact_motion(
            d in prop::array::uniform3(-5.0..5.0f64),
            dv in prop::array::uniform3(-3.0..3.0f64),
            da in prop::array::uniform3(-30.0..30.0f64),
            log_h in -3.0..1.3f64,
        ) {
            let h = (10.0 as Real).powf(log_h);
            let (d, dv, da) = (Vector::<3>::from(d), Vector::<3>::from(dv), Vector::<3>::from(da));
            let (dist, back) = closest_in_period(&d, &dv, &da, h);
            prop_assert!((0.0..=h).contains(&back));
            let there = (d - dv * back + da * (0.5 * back * back)).norm();
            prop_assert!((there - dist).abs() <= 1e-12 * (1.0 + there));
            let dense = sampled(&d, &dv, &da, h, 20_000);
            prop_assert!(dist <= dense + 1e-12, "{dist} above the sampled {dense}");
        }
    }
}
