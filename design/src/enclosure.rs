//! Outward-rounded enclosures of the transcendental values the bound needs.
//!
//! inari's elementary functions (`exp` among them) live behind its `gmp` feature,
//! which builds GMP and MPFR from C; Tether builds inari without it. The only
//! transcendental value Prop. 3 needs is `e^{−λ}` for `λ ≥ 0`, and this module
//! encloses it from inari's correctly-rounded-outward `+ − × ÷` alone:
//!
//! 1. reduce: `y = λ / 2^k ≤ 1/2` (exact in binary floating point);
//! 2. the alternating Taylor series `Σ_{j≤J} (−y)^j / j!` with terms decreasing in
//!    size, whose truncation error is at most the first omitted term `y^{J+1}/(J+1)!`;
//! 3. square `k` times: `e^{−λ} = (e^{−y})^{2^k}`.

use inari::{Interval, const_interval};

use crate::Real;

/// Taylor degree: `0.5^19 / 19! < 2e-23`, far below one ulp of `e^{−1/2}`.
const TAYLOR_DEGREE: u32 = 18;

/// The point interval `[x, x]`.
///
/// Domain: finite `x`; a non-finite `x` gives the entire line (a sound, useless
/// enclosure) rather than a panic.
pub fn point(x: Real) -> Interval {
    Interval::try_from((x, x)).unwrap_or(Interval::ENTIRE)
}

/// The interval `[lo, hi]`.
///
/// Domain: `lo ≤ hi`, neither NaN; otherwise the entire line (a sound, useless
/// enclosure) rather than a panic.
pub fn between(lo: Real, hi: Real) -> Interval {
    Interval::try_from((lo, hi)).unwrap_or(Interval::ENTIRE)
}

/// An interval containing `e^{−x}`, for `x ≥ 0` exactly representable.
///
/// Edges: `x = 0` gives `[1, 1]`; `x > 745.2` (where `e^{−x}` is below the least
/// subnormal) gives `[0, f64::MIN_POSITIVE]`; a negative or non-finite `x` gives
/// `[0, +∞)`, a sound enclosure of nothing useful.
pub fn exp_neg(x: Real) -> Interval {
    if !(x >= 0.0 && x.is_finite()) {
        return Interval::try_from((0.0, Real::INFINITY)).expect("valid bounds");
    }
    if x > 745.2 {
        return Interval::try_from((0.0, Real::MIN_POSITIVE)).expect("valid bounds");
    }
    let mut k = 0;
    let mut y = x;
    while y > 0.5 {
        y *= 0.5; // exact: y stays a normal number here
        k += 1;
    }
    let y_i = point(y);
    // Horner form of Σ_{j≤J} (−y)^j / j!: 1 − y/1 (1 − y/2 (1 − ... (1 − y/J))).
    let one = const_interval!(1.0, 1.0);
    let mut sum = one;
    for j in (1..=TAYLOR_DEGREE).rev() {
        sum = one - y_i * sum / point(Real::from(j));
    }
    // Truncation: the true value lies within the first omitted term of the sum.
    let mut tail = one;
    for j in 1..=TAYLOR_DEGREE + 1 {
        tail = tail * y_i / point(Real::from(j));
    }
    let t = tail.sup();
    let mut e = sum + Interval::try_from((-t, t)).expect("t ≥ 0");
    for _ in 0..k {
        e = e.sqr();
    }
    e
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exp_neg_encloses_the_float_exponential() {
        for &x in &[
            0.0, 1e-12, 1e-3, 0.25, 0.5, 0.7, 1.0, 2.5, 10.0, 100.0, 700.0,
        ] {
            let e = exp_neg(x);
            let f = (-x).exp();
            // libm's exp is within an ulp or so; the enclosure must contain a value
            // within a few ulps of it and be narrow: each of the k ≈ log2(x) squarings
            // doubles the relative width, so it grows like x.
            assert!(
                e.inf() <= f * (1.0 + 4e-16) && f * (1.0 - 4e-16) <= e.sup(),
                "{x}: {e:?} vs {f}"
            );
            assert!(
                e.wid() <= 64.0 * f64::EPSILON * x.max(1.0) * f,
                "{x}: too wide {e:?}"
            );
        }
    }

    #[test]
    fn exp_neg_edges() {
        assert_eq!(exp_neg(0.0), const_interval!(1.0, 1.0));
        assert_eq!(exp_neg(800.0).inf(), 0.0);
        assert!(exp_neg(-1.0).sup().is_infinite());
        assert!(exp_neg(Real::NAN).sup().is_infinite());
    }

    #[test]
    fn exp_neg_contains_exact_values_of_known_identities() {
        // e^{-ln 2} = 1/2 with ln 2 rounded: the enclosure of e^{-fl(ln 2)} must lie
        // within the slope bound of 1/2.
        let ln2 = std::f64::consts::LN_2;
        let e = exp_neg(ln2);
        assert!(e.inf() <= 0.5 + 1e-16 && 0.5 - 1e-16 <= e.sup());
    }
}
