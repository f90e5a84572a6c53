//! The tracker's saturation levels (8) as the controller uses them: binary64
//! numbers chosen so that the two facts the proofs need hold for the floats
//! themselves, not only for the exact (μ ± Δ)/2.
//!
//! With exact levels `α v̄ = (μ+Δ)/2` and `β ε̄ = (μ−Δ)/2`:
//! - `‖u‖ ≤ α v̄ + β ε̄ = μ` (the input bound), and
//! - `α v̄ − β ε̄ = Δ`, which makes `d/dt ½‖q̇‖² ≤ −v̄ (Δ − ‖d‖)` on `‖q̇‖ = v̄`
//!   (Prop. 1).
//!
//! Both are equalities, so nearest rounding breaks one of them about half the time
//! (by an ulp, but a proof is a proof). Tether keeps v̄ nearest-rounded and rounds
//! ε̄ down, just far enough that `β ε̄ ≤ min(μ − α v̄, α v̄ − Δ)` is proven with
//! outward rounding. `β ε̄` then sits a few ulps of μ below `(μ−Δ)/2`, and every bound
//! of Prop. 3 is taken against `β ε̄`, which is at most `(μ−Δ)/2`.

use inari::Interval;
use serde::Serialize;

use crate::Real;
use crate::enclosure::point;

/// The saturation levels of (8), as binary64 numbers the controller uses.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SaturationLevels {
    /// v̄ ≈ (μ+Δ)/(2α), nearest-rounded, m/s: the velocity saturation and Prop. 1's
    /// speed bound.
    pub speed_bound: Real,
    /// ε̄ ≤ (μ−Δ)/(2β), rounded down so that the input bound and Prop. 1 hold for
    /// the floats, m: the position-error saturation.
    pub error_saturation: Real,
}

/// The levels for acceleration bound μ, (design) disturbance bound Δ and gains
/// α, β (all finite, `0 ≤ Δ < μ`, α, β > 0).
///
/// Guarantees, proven with outward rounding: `β ε̄ ≤ μ − α v̄` and
/// `β ε̄ ≤ α v̄ − Δ`, with `ε̄ ≥ 0`. Where the inputs leave no room (Δ within
/// rounding of μ) ε̄ is 0.
pub fn saturation_levels(
    accel_bound: Real,
    disturbance_bound: Real,
    alpha: Real,
    beta: Real,
) -> SaturationLevels {
    let speed_bound = (accel_bound + disturbance_bound) / (2.0 * alpha);
    let pushed = point(alpha) * point(speed_bound);
    let room = (point(accel_bound) - pushed)
        .inf()
        .min((pushed - point(disturbance_bound)).inf());
    let fits = |e: Real| (point(beta) * point(e)).sup() <= room;
    let nearest = (accel_bound - disturbance_bound) / (2.0 * beta);
    // A few steps down from the nearest value reach a proven level in all but
    // degenerate cases; the quotient rounded down is the sound fallback.
    let mut e = nearest;
    for _ in 0..8 {
        if e.is_finite() && e >= 0.0 && fits(e) {
            return SaturationLevels {
                speed_bound,
                error_saturation: e,
            };
        }
        e = e.next_down();
    }
    let fallback = if room > 0.0 {
        (Interval::try_from((room, room)).unwrap_or(Interval::EMPTY) / point(beta)).inf()
    } else {
        0.0
    };
    SaturationLevels {
        speed_bound,
        error_saturation: if fallback.is_finite() && fallback > 0.0 && fits(fallback) {
            fallback
        } else {
            0.0
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An independent exact check: with the levels scaled by 2^k into integers, the
    /// two inequalities are comparisons of exact rationals, done here in i128 for
    /// inputs on a dyadic grid.
    #[test]
    fn the_levels_meet_both_inequalities_exactly_on_a_dyadic_grid() {
        // μ, Δ, α, β multiples of 2^-8 below 64, so every product of two of them
        // and of a level (53-bit mantissa) is exact in i128 at scale 2^-(8+60).
        let mut seed = 0x9e37_79b9_7f4a_7c15_u64;
        let mut next = |hi: u64| {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            1 + seed % hi
        };
        for _ in 0..20_000 {
            let mu = next(16_000) as f64 / 256.0;
            let delta = (next(16_000) as f64 / 256.0).min(mu * 0.999);
            let (alpha, beta) = (next(16_000) as f64 / 256.0, next(16_000) as f64 / 256.0);
            let l = saturation_levels(mu, delta, alpha, beta);
            let exact = |x: f64| -> (i128, i32) {
                // x = m · 2^e exactly
                let bits = x.to_bits();
                let exp = ((bits >> 52) & 0x7ff) as i32;
                let man = (bits & ((1 << 52) - 1)) | (1 << 52);
                (man as i128, exp - 1075)
            };
            // Compare a·b against c − d·e, all exact, at a common scale.
            let scale = |(m, e): (i128, i32), to: i32| m << (e - to);
            let (av_m, av_e) = {
                let (am, ae) = exact(alpha);
                let (vm, ve) = exact(l.speed_bound);
                (am * vm, ae + ve)
            };
            let (be_m, be_e) = if l.error_saturation == 0.0 {
                (0, av_e)
            } else {
                let (bm, bexp) = exact(beta);
                let (em, ee) = exact(l.error_saturation);
                (bm * em, bexp + ee)
            };
            let lowest = av_e.min(be_e).min(-8);
            let av = scale((av_m, av_e), lowest);
            let be = scale((be_m, be_e), lowest);
            let mu_s = scale(((mu * 256.0) as i128, -8), lowest);
            let delta_s = scale(((delta * 256.0) as i128, -8), lowest);
            assert!(av + be <= mu_s, "input bound: {mu} {delta} {alpha} {beta}");
            assert!(av - be >= delta_s, "Prop. 1: {mu} {delta} {alpha} {beta}");
            // And β ε̄ is within a few ulps of μ below (μ−Δ)/2: the room is lost
            // to the rounding of α v̄, which is relative to μ, not to μ − Δ.
            let nearest = (mu - delta) / (2.0 * beta);
            assert!(
                (nearest - l.error_saturation) * beta <= 8.0 * f64::EPSILON * mu,
                "{mu} {delta} {alpha} {beta}: {} vs {nearest}",
                l.error_saturation
            );
        }
    }

    #[test]
    fn the_speed_bound_is_the_nearest_value() {
        let l = saturation_levels(5.0, 1.0, 3.0, 7.0);
        assert_eq!(l.speed_bound, 1.0);
        assert!(l.error_saturation <= 2.0 / 7.0);
    }
}
