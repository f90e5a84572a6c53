//! The repulsive barrier `A` of (2) (Sec. II-D). The attractive `T(x, y) = ½‖x − y‖²`
//! enters the planner only through its gradient `x − y`.

use crate::{Matrix, Real, Vector};

/// The barrier (2) as a function of `s = ‖x − y‖²`, with `a² = inner2 < outer2 = b²`:
/// `A = (min{0, (s − b²)/(s − a²)})²`, dimensionless.
///
/// Edges: 0 for `s ≥ b²`; +∞ for `s ≤ a²`. (The paper's formula gives 0 again inside
/// `a`; Tether never lets a pair get there, and reports it if it would.)
pub fn barrier(s: Real, inner2: Real, outer2: Real) -> Real {
    if s >= outer2 {
        0.0
    } else if s <= inner2 {
        Real::INFINITY
    } else {
        let f = (s - outer2) / (s - inner2);
        f * f
    }
}

/// The coefficient `c(s)` of the barrier's gradient, `∂A/∂x = c(s) (x − y)` with
/// `c(s) = 4(b² − a²)(s − b²)/(s − a²)³` (1/m²), for `a² < s < b²`; 0 for `s ≥ b²`.
///
/// The gradient is antisymmetric, `∂A/∂y = −∂A/∂x` (3), since it depends on `x − y`
/// only through `c(‖x − y‖²)(x − y)`. Domain: `s > a²`; at or below `a²` it returns
/// −∞ (an infinitely strong pull-back that callers must never integrate).
#[inline]
pub fn barrier_gradient_coefficient(s: Real, inner2: Real, outer2: Real) -> Real {
    if s >= outer2 {
        0.0
    } else if s <= inner2 {
        Real::NEG_INFINITY
    } else {
        let x = s - inner2;
        4.0 * (outer2 - inner2) * (s - outer2) / (x * x * x)
    }
}

/// The derivative `c'(s) = 4(b² − a²)(x − 3(s − b²))/x⁴`, `x = s − a²`, of
/// [`barrier_gradient_coefficient`] (1/m⁴), for `a² < s < b²`; 0 for `s ≥ b²` (the
/// one-sided value outside: the Hessian of `A` jumps at `b`, where `A` is only C¹).
#[inline]
pub fn barrier_gradient_coefficient_slope(s: Real, inner2: Real, outer2: Real) -> Real {
    if s >= outer2 {
        0.0
    } else {
        let x = s - inner2;
        4.0 * (outer2 - inner2) * (x - 3.0 * (s - outer2)) / (x * x * x * x)
    }
}

/// The Hessian `∂²A/∂x² = c(s) I + 2 c'(s) (x − y)(x − y)ᵀ` of the barrier at offset
/// `x − y` (1/m²), for `‖x − y‖² > a²`. Also `∂²A/∂x∂y = −∂²A/∂x²`, by (3).
#[inline]
pub fn barrier_hessian<const D: usize>(
    offset: &Vector<D>,
    inner2: Real,
    outer2: Real,
) -> Matrix<D> {
    let s = offset.norm_squared();
    let c = barrier_gradient_coefficient(s, inner2, outer2);
    let slope = barrier_gradient_coefficient_slope(s, inner2, outer2);
    Matrix::<D>::identity() * c + offset * offset.transpose() * (2.0 * slope)
}

/// The least value of `‖d₀ + θ(d₁ − d₀)‖²` over `θ ∈ [0, 1]`, m²: the closest
/// approach (squared) of a pair whose relative position, m, moves linearly from
/// `d₀` to `d₁` within a step; `‖d₀‖²` when the two are equal.
#[inline]
pub fn segment_min_distance2<const D: usize>(d0: &Vector<D>, d1: &Vector<D>) -> Real {
    let delta = d1 - d0;
    let dd = delta.norm_squared();
    if dd == 0.0 {
        return d0.norm_squared();
    }
    let toward = -d0.dot(&delta);
    if toward <= 0.0 && dd.is_finite() {
        // Moving apart: the start is the closest point (θ = 0, as the clamp below
        // would give, without its division).
        return d0.norm_squared();
    }
    let theta = (toward / dd).clamp(0.0, 1.0);
    (d0 + delta * theta).norm_squared()
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn v2(x: Real, y: Real) -> Vector<2> {
        Vector::<2>::new(x, y)
    }

    /// The spec's barrier (2) of the two points, written out here independently of
    /// [`barrier`]: `A(x, y, a, b) = (min{0, (s − b²)/(s − a²)})²`, `s = ‖x − y‖²`,
    /// for `s > a²`.
    fn spec_barrier(x: [Real; 2], y: [Real; 2], a: Real, b: Real) -> Real {
        let s = (x[0] - y[0]).powi(2) + (x[1] - y[1]).powi(2);
        let f = ((s - b * b) / (s - a * a)).min(0.0);
        f * f
    }

    /// The spec's gradient of (2) in x, `4(b² − a²)(s − b²)/(s − a²)³ (x − y)` inside
    /// b and 0 outside, written out here.
    fn spec_gradient(x: [Real; 2], y: [Real; 2], a: Real, b: Real) -> [Real; 2] {
        let d = [x[0] - y[0], x[1] - y[1]];
        let s = d[0] * d[0] + d[1] * d[1];
        if s >= b * b {
            return [0.0, 0.0];
        }
        let c = 4.0 * (b * b - a * a) * (s - b * b) / (s - a * a).powi(3);
        [c * d[0], c * d[1]]
    }

    /// Central differences of the spec's barrier in the coordinate `k` of x (`in_y`
    /// false) or of y (true), with step h.
    fn spec_difference(
        x: [Real; 2],
        y: [Real; 2],
        a: Real,
        b: Real,
        k: usize,
        in_y: bool,
        h: Real,
    ) -> Real {
        let moved = |p: [Real; 2], by: Real| {
            let mut p = p;
            p[k] += by;
            p
        };
        if in_y {
            (spec_barrier(x, moved(y, h), a, b) - spec_barrier(x, moved(y, -h), a, b)) / (2.0 * h)
        } else {
            (spec_barrier(moved(x, h), y, a, b) - spec_barrier(moved(x, -h), y, a, b)) / (2.0 * h)
        }
    }

    // 256 cases (proptest's default) a property: each case is a few evaluations of
    // closed forms, so the whole module runs in milliseconds; more cases would add
    // coverage of nothing but the random points.
    proptest! {
        #[test]
        fn the_gradient_matches_finite_differences(
            x in -1.0f64..1.0, y in -1.0f64..1.0, a in 0.1f64..0.5, width in 0.01f64..0.5,
            frac in 0.02f64..0.98, angle in 0.0f64..std::f64::consts::TAU,
        ) {
            // Tether's A and ∂A/∂x against the spec's A, by finite differences in x.
            let b = a + width;
            let d = a + frac * width;
            let p = v2(x, y);
            let q = p - v2(d * angle.cos(), d * angle.sin());
            let (pa, qa) = ([p[0], p[1]], [q[0], q[1]]);
            let s = (p - q).norm_squared();
            let spec = spec_barrier(pa, qa, a, b);
            prop_assert!((barrier(s, a * a, b * b) - spec).abs() <= 1e-12 * spec.max(1.0));
            let grad = (p - q) * barrier_gradient_coefficient(s, a * a, b * b);
            let h = 1e-7 * width * frac.min(1.0 - frac);
            let scale = grad.norm().max(1e-8);
            for k in 0..2 {
                let fd = spec_difference(pa, qa, a, b, k, false, h);
                prop_assert!((fd - grad[k]).abs() <= 1e-4 * scale, "k={k} fd={fd} grad={}", grad[k]);
            }
        }

        #[test]
        fn the_gradient_is_antisymmetric(
            u in -2.0f64..2.0, w in -2.0f64..2.0, frac in 0.0f64..1.0,
            angle in 0.0f64..std::f64::consts::TAU,
        ) {
            // (3): ∂A/∂y = −∂A/∂x, with ∂A/∂y by finite differences in y of the spec's
            // A (its own function of the two points, not of s), against Tether's
            // ∂A/∂x, which the engine applies as +g to one vehicle and −g to the
            // other; and Tether's ∂A/∂x against the spec's closed form. For
            // ‖x − y‖² in (1.5 a², 0.9 b²).
            let (a, b): (Real, Real) = (0.2, 3.0);
            let (a2, b2) = (a * a, b * b);
            let d = (1.5 * a2 + frac * (0.9 * b2 - 1.5 * a2)).sqrt();
            let q = v2(u, w);
            let p = q + v2(d * angle.cos(), d * angle.sin());
            let (pa, qa) = ([p[0], p[1]], [q[0], q[1]]);
            let dx = crate::controllers::barrier_gradient(&(p - q), a2, b2);
            let closed = spec_gradient(pa, qa, a, b);
            let h = 1e-6;
            let scale = dx.norm().max(1e-6);
            for k in 0..2 {
                prop_assert!((dx[k] - closed[k]).abs() <= 1e-12 * scale,
                    "k={k}: {} vs the spec's {}", dx[k], closed[k]);
                let dy = spec_difference(pa, qa, a, b, k, true, h);
                prop_assert!((dy + dx[k]).abs() <= 1e-4 * scale,
                    "k={k}: ∂A/∂y {dy} vs −∂A/∂x {}", -dx[k]);
            }
        }
    }

    // 256 cases (the default), as above.
    proptest! {
        #[test]
        fn the_hessian_matches_finite_differences_of_the_gradient(
            a in 0.1f64..0.5, width in 0.01f64..0.5, frac in 0.02f64..0.98,
            angle in 0.0f64..std::f64::consts::TAU,
        ) {
            // Each entry of Tether's Hessian, the off-diagonal ones separately (so
            // that its symmetry is checked, not assumed), against central differences
            // of the spec's closed-form gradient.
            let (b, d) = (a + width, a + frac * width);
            let (a2, b2) = (a * a, b * b);
            let off = v2(d * angle.cos(), d * angle.sin());
            let hess = barrier_hessian(&off, a2, b2);
            let h = 1e-6 * width * frac.min(1.0 - frac);
            let scale = hess.norm().max(1e-8);
            for k in 0..2 {
                let (mut plus, mut minus) = ([off[0], off[1]], [off[0], off[1]]);
                plus[k] += h;
                minus[k] -= h;
                let gp = spec_gradient(plus, [0.0, 0.0], a, b);
                let gm = spec_gradient(minus, [0.0, 0.0], a, b);
                for l in 0..2 {
                    let column = (gp[l] - gm[l]) / (2.0 * h);
                    prop_assert!((column - hess[(l, k)]).abs() <= 1e-4 * scale,
                        "({l}, {k}): finite differences {} vs {}", column, hess[(l, k)]);
                }
            }
        }
    }

    #[test]
    fn the_hessian_is_zero_outside_the_sensing_radius() {
        let off = v2(0.6, 0.8); // ‖off‖ = 1 = b
        assert_eq!(barrier_hessian(&off, 0.25, 1.0), Matrix::<2>::zeros());
        assert_eq!(
            barrier_hessian(&(off * 2.0), 0.25, 1.0),
            Matrix::<2>::zeros()
        );
    }

    #[test]
    fn the_barrier_is_zero_outside_and_infinite_at_the_inner_radius() {
        assert_eq!(barrier(1.0, 0.25, 1.0), 0.0);
        assert_eq!(barrier(2.0, 0.25, 1.0), 0.0);
        assert_eq!(barrier(0.25, 0.25, 1.0), Real::INFINITY);
        assert!(barrier(0.2500001, 0.25, 1.0) > 1e12);
        assert_eq!(barrier_gradient_coefficient(1.5, 0.25, 1.0), 0.0);
        assert!(
            barrier_gradient_coefficient(0.5, 0.25, 1.0) < 0.0,
            "points the pull towards the neighbour negative: −g repels"
        );
    }

    #[test]
    fn closest_approach_along_a_segment() {
        // Passing through the origin: the minimum is zero, though both ends are at 1.
        let m = segment_min_distance2(&v2(-1.0, 0.0), &v2(1.0, 0.0));
        assert_eq!(m, 0.0);
        let m = segment_min_distance2(&v2(-1.0, 0.5), &v2(1.0, 0.5));
        assert!((m - 0.25).abs() < 1e-15);
        let m = segment_min_distance2(&v2(2.0, 0.0), &v2(3.0, 0.0));
        assert_eq!(m, 4.0);
    }
}
