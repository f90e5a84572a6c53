//! A validated enclosure of the window integral of Prop. 3's step 2,
//! `∫_0^δ e^{−αs} (β(v̄+ω) s + Δ) ds` with `δ = λ/α`, by an interval Taylor form:
//! independent of the closed form it is checked against.
//!
//! With `x = αs` the integral is `(1/α) ∫_0^λ e^{−x} (a x + b) dx`, `a = β(v̄+ω)/α`,
//! `b = Δ`. `[0, λ]` is cut into pieces `[x₀, x₀ + w]` of width `w ≤ 1/2`, and on
//! each `∫ e^{−x}(a x + b) = e^{−x₀} ((a x₀ + b) J₀(w) + a J₁(w))` with
//! `J_k(w) = ∫_0^w t^k e^{−t} dt = Σ_j (−1)^j w^{j+k+1} / (j! (j+k+1))`, an
//! alternating series of decreasing terms for `w ≤ 1`, truncated with the first
//! omitted term as its error. Beyond `x = 64` the tail is bounded by
//! `∫_X^∞ e^{−x}(a x + b) dx = e^{−X}(a(X+1) + b)`.

use inari::Interval;
use tether_design::enclosure::{between, exp_neg, point};

/// Series terms kept: `0.5^22 / (21! · 22) < 1e-27`, far below an ulp.
const TERMS: u32 = 22;
/// Where the pieces stop and the tail bound starts.
const TAIL_START: f64 = 64.0;

/// `J_k(w)` for `k ∈ {0, 1}` and `0 ≤ w ≤ 1/2` (w exact).
fn j_k(k: u32, w: f64) -> Interval {
    let w_i = point(w);
    let mut power = w_i; // w^{j+k+1} / j!, built term by term
    for _ in 0..k {
        power *= w_i;
    }
    let mut sum = point(0.0);
    for j in 0..TERMS {
        let term = power / point(f64::from(j + k + 1));
        sum = if j % 2 == 0 { sum + term } else { sum - term };
        power = power * w_i / point(f64::from(j + 1));
    }
    // The first omitted term bounds the truncation error.
    let tail = (power / point(f64::from(TERMS + k + 1))).sup();
    sum + between(-tail, tail)
}

/// An enclosure of `∫_0^λ e^{−x} (a x + b) dx` for `a, b ≥ 0` (intervals) and a
/// finite `λ ≥ 0`.
pub fn window_integral(a: Interval, b: Interval, lambda: f64) -> Interval {
    if !(lambda.is_finite() && lambda >= 0.0) {
        return Interval::ENTIRE;
    }
    let mut total = point(0.0);
    let end = lambda.min(TAIL_START);
    let mut k = 0u32;
    loop {
        let x0 = 0.5 * f64::from(k); // exact
        if x0 >= end {
            break;
        }
        let w = (end - x0).min(0.5); // exact (Sterbenz, or x0 = 0)
        let lin = a * point(x0) + b;
        let piece = exp_neg(x0) * (lin * j_k(0, w) + a * j_k(1, w));
        total += piece;
        k += 1;
    }
    if lambda > TAIL_START {
        let x = point(TAIL_START);
        let tail = exp_neg(TAIL_START) * (a * (x + point(1.0)) + b);
        total += between(0.0, tail.sup());
    }
    total
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The closed form `a(1 − (λ+1)e^{−λ}) + b(1 − e^{−λ})`, in floats.
    fn closed(a: f64, b: f64, lambda: f64) -> f64 {
        let e = (-lambda).exp();
        a * (1.0 - (lambda + 1.0) * e) + b * (1.0 - e)
    }

    #[test]
    fn the_enclosure_contains_the_closed_form_and_is_narrow() {
        for &(a, b, lambda) in &[
            (1.0, 0.0, 1.0),
            (0.0, 1.0, 1.0),
            (3.5, 0.25, 0.3),
            (2.0, 1.0, 7.25),
            (1e-3, 5.0, 20.0),
            (10.0, 10.0, 63.9),
            (1.0, 1.0, 100.0),
        ] {
            let i = window_integral(point(a), point(b), lambda);
            let c = closed(a, b, lambda);
            assert!(
                i.inf() <= c * (1.0 + 1e-14) && c * (1.0 - 1e-14) <= i.sup(),
                "{a} {b} {lambda}: {i:?} vs {c}"
            );
            assert!(
                i.wid() <= 1e-12 * c.max(1e-300),
                "{a} {b} {lambda}: too wide {i:?}"
            );
        }
    }

    #[test]
    fn a_midpoint_rule_with_many_panels_lands_inside() {
        // An independent check: composite Simpson on 20,000 panels.
        let (a, b, lambda) = (1.7, 0.4, 3.3);
        let f = |x: f64| (-x).exp() * (a * x + b);
        let n = 20_000;
        let h = lambda / n as f64;
        let mut s = f(0.0) + f(lambda);
        for i in 1..n {
            s += f(i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
        }
        let simpson = s * h / 3.0;
        let i = window_integral(point(a), point(b), lambda);
        assert!((i.mid() - simpson).abs() < 1e-12, "{i:?} vs {simpson}");
    }

    #[test]
    fn zero_window_and_bad_input() {
        assert_eq!(window_integral(point(1.0), point(1.0), 0.0), point(0.0));
        assert!(window_integral(point(1.0), point(1.0), f64::NAN).is_entire());
    }
}
