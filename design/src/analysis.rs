//! Proposition 3 for given gains: v̄, ε̄, ψ, the margin of (9), ε of (10) and a
//! sound verdict.

use inari::Interval;
use serde::{Deserialize, Serialize};

use crate::Real;
use crate::enclosure::{exp_neg, point};
use crate::levels::saturation_levels;
use crate::params::{Gains, VehicleClass};
use crate::printing::{Print, Rounding, directed, in_order};

/// The outcome of a check: data, not an error.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "status", rename_all = "kebab-case")]
pub enum Verdict {
    /// Proven with outward rounding.
    Certified,
    /// Proven false, with the reason.
    Violated {
        /// Why, with the numbers.
        reason: String,
    },
    /// Neither could be proven (the enclosures overlap, or a solver did not finish).
    Inconclusive {
        /// Why.
        reason: String,
    },
}

impl Verdict {
    /// Whether this is [`Verdict::Certified`].
    pub fn is_certified(&self) -> bool {
        matches!(self, Self::Certified)
    }

    /// The reason, for verdicts that have one.
    pub fn reason(&self) -> Option<&str> {
        match self {
            Self::Certified => None,
            Self::Violated { reason } | Self::Inconclusive { reason } => Some(reason),
        }
    }
}

/// Prop. 3 evaluated for one class and one set of gains.
///
/// The gains and the controller's saturation levels (v̄, ε̄) are the floats the
/// controller uses. Every other quantity is the end of its outward-rounded interval
/// enclosure that makes a reading safe: upper bounds (ψ, ψ/β, the transient bound,
/// ε) are upper ends, and what they are compared against ((μ−Δ)/2, the margin) lower
/// ends. So `margin > 0` exactly when (9) is proven to hold.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Analysis {
    /// The gains analysed.
    pub gains: Gains,
    /// v̄ = (μ+Δ)/(2α), the velocity saturation of (8) and the speed bound of Prop. 1, m/s.
    pub speed_bound: Real,
    /// ε̄ ≈ (μ−Δ)/(2β), the position-error saturation of (8), m, rounded down a
    /// few ulps so that the floats keep ‖u‖ ≤ μ and Prop. 1 (see
    /// [`saturation_levels`](crate::saturation_levels)).
    pub error_saturation: Real,
    /// ω = v^d + ρ, the bound on ‖ṗ‖, m/s.
    pub virtual_speed_bound: Real,
    /// ψ of (9), upper end, m/s².
    pub psi: Real,
    /// (μ−Δ)/2, the right-hand side of (9), lower end, m/s².
    pub psi_limit: Real,
    /// (μ−Δ)/2 − ψ, lower end: positive exactly when (9) is proven, m/s².
    pub margin: Real,
    /// margin / ((μ−Δ)/2), lower end, dimensionless.
    pub relative_margin: Real,
    /// ψ/β, the ultimate bound on ‖q − p‖, upper end, m.
    pub ultimate_bound: Real,
    /// (v̄ + ω) λ/α, the bound on ‖q − p‖ before t = λ/α, upper end, m.
    pub transient_bound: Real,
    /// ε of (10), the upper end of its interval enclosure, m. Meaningful only when
    /// the verdict is certified (∞ where it overflows).
    pub epsilon: Real,
    /// Whether (9) holds, soundly.
    pub verdict: Verdict,
}

/// Interval enclosures of the quantities of Prop. 3 at given gains, from the
/// closed form of ψ (the verify crate checks them against the proof's chain).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Prop3Enclosures {
    /// ψ of (9), m/s².
    pub psi: Interval,
    /// (μ−Δ)/2, the right-hand side of (9), m/s².
    pub psi_limit: Interval,
    /// ψ/β, the ultimate bound, m.
    pub ultimate: Interval,
    /// (v̄+ω)λ/α, the transient bound, m.
    pub transient: Interval,
    /// ε of (10), m.
    pub epsilon: Interval,
}

/// Encloses ψ of (9), (μ−Δ)/2 and ε of (10) with outward rounding, from the closed
/// form `ψ = Δ + αω/D + (β(v̄+ω)/α)(1 − λE/D) + α v̄ E/D` with the exact
/// `v̄ = (μ+Δ)/(2α)`.
pub fn prop3_enclosures(class: &VehicleClass, gains: &Gains) -> Prop3Enclosures {
    let p = class.params();
    let two = point(2.0);
    let (mu, delta) = (point(p.accel_bound), point(p.disturbance_bound));
    let omega = point(p.desired_speed_bound) + point(p.planner_speed);
    let (alpha, beta, lambda) = (point(gains.alpha), point(gains.beta), point(gains.lambda));
    let c_v = (mu + delta) / two; // α v̄, independent of α
    let psi_limit = (mu - delta) / two;
    let v_bar = c_v / alpha;
    let e = exp_neg(gains.lambda);
    let d = point(1.0) - e;
    let k = point(1.0) - lambda * e / d;
    let v_sum = v_bar + omega;
    // (9): ψ = Δ + αω/D + (β(v̄+ω)/α)(1 − λE/D) + α v̄ E/D
    let psi = delta + alpha * omega / d + beta * v_sum / alpha * k + c_v * e / d;
    // (10): ε = max{ψ/β, (v̄+ω)λ/α}
    let ultimate = psi / beta;
    let transient = v_sum * lambda / alpha;
    Prop3Enclosures {
        psi,
        psi_limit,
        ultimate,
        transient,
        epsilon: ultimate.max(transient),
    }
}

/// The sound verdict on (9) from enclosures.
pub(crate) fn verdict_of(enc: &Prop3Enclosures) -> Verdict {
    let holds = enc.psi.sup() < enc.psi_limit.inf();
    if holds && !enc.epsilon.sup().is_finite() {
        // (9) holds, but the bound (10) it buys overflows (a β of 1e-320, a λ
        // of 1e308): no finite ε, so nothing to certify a radius with.
        let (psi, limit) = in_order(
            (enc.psi.sup(), Print::Up),
            (enc.psi_limit.inf(), Print::Down),
            true,
            7,
        );
        Verdict::Inconclusive {
            reason: format!(
                "(9) holds (ψ ≤ {psi} < {limit} ≤ (μ−Δ)/2, m/s²), but ε of (10) overflows \
                 binary64 at these gains (β or α/λ too small): no finite tracking bound"
            ),
        }
    } else if holds {
        Verdict::Certified
    } else if enc.psi.inf() >= enc.psi_limit.sup() {
        let (limit, psi) = in_order(
            (enc.psi_limit.sup(), Print::Up),
            (enc.psi.inf(), Print::Down),
            false,
            7,
        );
        Verdict::Violated {
            reason: format!("(9) fails: ψ ≥ {psi} ≥ {limit} ≥ (μ−Δ)/2 (m/s²)"),
        }
    } else {
        let end = |x: Real, dir| directed(x, 17, dir);
        Verdict::Inconclusive {
            reason: format!(
                "(9) is undecided within rounding: ψ ∈ [{}, {}], (μ−Δ)/2 ∈ [{}, {}] m/s²",
                end(enc.psi.inf(), Rounding::Down),
                end(enc.psi.sup(), Rounding::Up),
                end(enc.psi_limit.inf(), Rounding::Down),
                end(enc.psi_limit.sup(), Rounding::Up)
            ),
        }
    }
}

/// Nearest-rounded ψ of (9), for the optimiser's inner loops (not for verdicts).
///
/// Domain: a validated class, gains with λ > 0. Returns m/s².
pub(crate) fn psi_float(class: &VehicleClass, g: &Gains) -> Real {
    let p = class.params();
    let omega = class.virtual_speed_bound();
    let c_v = 0.5 * (p.accel_bound + p.disturbance_bound);
    let e = (-g.lambda).exp();
    let d = -(-g.lambda).exp_m1();
    p.disturbance_bound
        + g.alpha * omega / d
        + g.beta * psi_beta_slope(class, g.alpha, g.lambda)
        + c_v * e / d
}

/// `∂ψ/∂β = (v̄ + ω)(1 − λE/D)/α` (ψ is affine in β), in closed form: the
/// difference of ψ at two β cancels catastrophically when this slope is many
/// orders below ψ (large α, small ω). Returns m ((m/s²) per 1/s²).
pub(crate) fn psi_beta_slope(class: &VehicleClass, alpha: Real, lambda: Real) -> Real {
    let p = class.params();
    let c_v = 0.5 * (p.accel_bound + p.disturbance_bound);
    let e = (-lambda).exp();
    let d = -(-lambda).exp_m1();
    (c_v / alpha + class.virtual_speed_bound()) / alpha * (1.0 - lambda * e / d)
}

/// Nearest-rounded ε of (10) (not for verdicts).
pub(crate) fn epsilon_float(class: &VehicleClass, g: &Gains) -> Real {
    let p = class.params();
    let c_v = 0.5 * (p.accel_bound + p.disturbance_bound);
    let v_sum = c_v / g.alpha + class.virtual_speed_bound();
    (psi_float(class, g) / g.beta).max(v_sum * g.lambda / g.alpha)
}

/// Evaluates Prop. 3 for `class` at `gains`.
///
/// Every field is finite for a validated class and validated gains of moderate
/// size, but ε where it overflows (then the verdict says so). When (9) does not
/// hold the verdict says so and `epsilon` is not a bound on anything.
pub fn analyse(class: &VehicleClass, gains: Gains) -> Analysis {
    let p = class.params();
    let enc = prop3_enclosures(class, &gains);
    let margin = enc.psi_limit - enc.psi;
    let levels = saturation_levels(p.accel_bound, p.disturbance_bound, gains.alpha, gains.beta);
    Analysis {
        gains,
        speed_bound: levels.speed_bound,
        error_saturation: levels.error_saturation,
        virtual_speed_bound: class.virtual_speed_bound(),
        psi: enc.psi.sup(),
        psi_limit: enc.psi_limit.inf(),
        // (+ 0.0: a lower end at zero is −0.)
        margin: margin.inf() + 0.0,
        relative_margin: (margin / enc.psi_limit).inf() + 0.0,
        ultimate_bound: enc.ultimate.sup(),
        transient_bound: enc.transient.sup(),
        epsilon: enc.epsilon.sup(),
        verdict: verdict_of(&enc),
    }
}

/// A sound lower bound of ψ over every λ in `[lo, hi]` (0 < lo ≤ hi), for fixed
/// (α, β).
///
/// ψ = Δ + (αω + α v̄ E)/D + (β(v̄+ω)/α) K(λ), where the first fraction decreases in
/// λ and `K(λ) = 1 − λ/(e^λ − 1)` increases, so each part is bounded below by its
/// value at the matching end of the interval.
fn psi_lower_on(class: &VehicleClass, alpha: Real, beta: Real, lo: Real, hi: Real) -> Real {
    let p = class.params();
    let two = point(2.0);
    let (mu, delta) = (point(p.accel_bound), point(p.disturbance_bound));
    let omega = point(p.desired_speed_bound) + point(p.planner_speed);
    let (a, b) = (point(alpha), point(beta));
    let c_v = (mu + delta) / two;
    let e_hi = exp_neg(hi);
    let d_hi = point(1.0) - e_hi;
    let e_lo = exp_neg(lo);
    let d_lo = point(1.0) - e_lo;
    let k_lo = point(1.0) - point(lo) * e_lo / d_lo;
    let first = (a * omega + c_v * e_hi) / d_hi;
    let second = b * (c_v / a + omega) / a * k_lo.max(point(0.0));
    (delta + first + second).inf()
}

/// A lower bound of ψ over `[lo, hi]` by the mean-value form around the midpoint:
/// `ψ([lo, hi]) ⊆ ψ(m) + ψ'([lo, hi]) ([lo, hi] − m)` with
/// `ψ'(λ) = E (b(λ − 1 + E) − (c_v + αω))/D²`, `b = β(v̄+ω)/α`, `c_v = α v̄`. Tight
/// near the minimum of ψ over λ, where the monotone parts of
/// [`psi_lower_on`] cancel.
fn psi_mean_value_lower(class: &VehicleClass, alpha: Real, beta: Real, lo: Real, hi: Real) -> Real {
    let p = class.params();
    let (mu, delta) = (point(p.accel_bound), point(p.disturbance_bound));
    let omega = point(p.desired_speed_bound) + point(p.planner_speed);
    let (a, b_gain) = (point(alpha), point(beta));
    let c_v = (mu + delta) / point(2.0);
    let b = b_gain * (c_v / a + omega) / a;
    let m = 0.5 * lo + 0.5 * hi;
    let (Ok(cell), Ok(offset_lo), Ok(offset_hi)) = (
        Interval::try_from((lo, hi)),
        Interval::try_from((lo, lo)),
        Interval::try_from((hi, hi)),
    ) else {
        return Real::NEG_INFINITY;
    };
    let at_m = prop3_enclosures(
        class,
        &Gains {
            alpha,
            beta,
            lambda: m,
        },
    )
    .psi
    .inf();
    let e = Interval::try_from((exp_neg(hi).inf(), exp_neg(lo).sup())).unwrap_or(Interval::ENTIRE);
    let d = point(1.0) - e;
    let slope = e * (b * (cell - point(1.0) + e) - (c_v + a * omega)) / d.sqr();
    let spread = slope * ((offset_lo - point(m)).convex_hull(offset_hi - point(m)));
    (point(at_m) + spread).inf()
}

/// The most cells [`violated_for_every_lambda`] examines.
const LAMBDA_CELLS: usize = 200_000;

/// Tries to prove that (9) fails for every λ > 0 at fixed (α, β), by covering
/// (0, ∞) with cells on each of which a sound lower bound of ψ reaches (μ−Δ)/2.
///
/// Returns true only when proven. Cells: (0, 1e-6], then geometric cells of ratio
/// 1.01 up to 1e4, then [1e4, ∞) (bounded below with `K(1e4)` and `E = 0`). A cell
/// whose bounds (monotone parts, then the mean-value form) fall short is bisected
/// (up to [`LAMBDA_CELLS`] cells, and down to a relative width of 1e-15), so that
/// a failure of (9) by a relative gap of 1e-12 is proven.
pub(crate) fn violated_for_every_lambda(class: &VehicleClass, alpha: Real, beta: Real) -> bool {
    let p = class.params();
    let limit = ((point(p.accel_bound) - point(p.disturbance_bound)) / point(2.0)).sup();
    let (first, last, ratio) = (1e-6, 1e4, 1.01);
    // (0, first]: ψ ≥ Δ + αω/D(first) since the K term is ≥ 0 and E/D ≥ 0.
    let omega = point(p.desired_speed_bound) + point(p.planner_speed);
    let head =
        (point(p.disturbance_bound) + point(alpha) * omega / (point(1.0) - exp_neg(first))).inf();
    if head < limit {
        return false;
    }
    let mut cells = Vec::new();
    let mut lo = first;
    while lo < last {
        let hi = (lo * ratio).min(last);
        cells.push((lo, hi));
        lo = hi;
    }
    cells.reverse(); // examined from small λ up
    let mut examined = 0;
    while let Some((lo, hi)) = cells.pop() {
        examined += 1;
        if psi_lower_on(class, alpha, beta, lo, hi) >= limit
            || psi_mean_value_lower(class, alpha, beta, lo, hi) >= limit
        {
            continue;
        }
        let m = 0.5 * lo + 0.5 * hi;
        // (9) holds at m: not violated.
        let at_m = prop3_enclosures(
            class,
            &Gains {
                alpha,
                beta,
                lambda: m,
            },
        );
        if at_m.psi.sup() < at_m.psi_limit.inf() {
            return false;
        }
        if examined >= LAMBDA_CELLS || hi - lo <= 1e-15 * hi || !(lo < m && m < hi) {
            return false; // undecided
        }
        cells.push((m, hi));
        cells.push((lo, m));
    }
    // [last, ∞): the decreasing part is above αω (its limit), K above K(last).
    let tail = psi_lower_on(class, alpha, beta, last, 1e300);
    tail >= limit
}

#[cfg(test)]
mod tests {
    use super::*;

    fn class(mu: Real, delta: Real, vd: Real, rho: Real) -> VehicleClass {
        VehicleClass::for_test(mu, delta, vd, rho)
    }

    #[test]
    fn alpha_times_speed_bound_does_not_depend_on_alpha() {
        let c = class(5.0, 0.5, 0.2, 0.5);
        for alpha in [0.1, 1.0, 7.3, 100.0] {
            let a = analyse(&c, Gains::new(alpha, 10.0, 1.0).unwrap());
            assert!((a.speed_bound * alpha - 2.75).abs() < 1e-12);
        }
    }

    #[test]
    fn float_psi_lies_in_its_enclosure() {
        let c = class(12.5, 0.3, 0.1, 0.5);
        for (alpha, beta, lambda) in [(8.9, 80.0, 1.0), (3.0, 2.0, 3.5), (0.5, 0.1, 20.0)] {
            let g = Gains::new(alpha, beta, lambda).unwrap();
            let enc = prop3_enclosures(&c, &g);
            let psi = psi_float(&c, &g);
            assert!(enc.psi.inf() <= psi && psi <= enc.psi.sup());
            assert!(enc.psi.wid() < 1e-12 * psi);
        }
    }

    #[test]
    fn psi_is_affine_in_beta_and_psi_over_beta_decreases() {
        let c = class(5.0, 0.5, 0.0, 0.5);
        let at = |beta| psi_float(&c, &Gains::new(2.0, beta, 2.0).unwrap());
        let (p1, p2, p3) = (at(1.0), at(2.0), at(3.0));
        assert!(((p3 - p2) - (p2 - p1)).abs() < 1e-12);
        assert!(p2 > p1);
        assert!(p2 / 2.0 < p1 && p3 / 3.0 < p2 / 2.0);
    }

    #[test]
    fn the_slope_of_psi_in_beta_is_exact_where_differences_cancel() {
        // α = 1.4e6, ω = 1e-4: ∂ψ/∂β ≈ 2e-10 m against ψ ≈ 170 m/s², so ψ(1) − ψ(0)
        // keeps only about four digits. The slope is checked against (9)'s β term,
        // written out here from the proof, (v̄ + ω)(1 − λE/D)/α.
        let c = class(500.0, 25.0, 0.0, 1e-4);
        let (alpha, lambda) = (1.394_43e6, 3.5);
        let (mu, delta, omega) = (500.0, 25.0, 1e-4);
        let v_bar = (mu + delta) / (2.0 * alpha);
        let e = (-lambda as Real).exp();
        let by_hand = (v_bar + omega) / alpha * (1.0 - lambda * e / (1.0 - e));
        let slope = psi_beta_slope(&c, alpha, lambda);
        assert!(
            ((slope - by_hand) / by_hand).abs() < 1e-13,
            "{slope} vs {by_hand}"
        );
        let at = |beta| {
            let g = Gains {
                alpha,
                beta,
                lambda,
            };
            psi_float(&c, &g)
        };
        let naive = at(1.0) - at(0.0);
        assert!(
            ((naive - by_hand) / by_hand).abs() > 1e-8,
            "the naive difference is not as bad as the test assumes"
        );
    }

    #[test]
    fn paper_sec_vi_gains_violate_nine_for_every_lambda() {
        // m = 2 kg: μ = 12.5, d = 0, fixed goal (v^d = 0), ρ = 0.5.
        let c = class(12.5, 0.0, 0.0, 0.5);
        assert!(violated_for_every_lambda(&c, 8.9, 80.0));
    }

    #[test]
    fn a_feasible_pair_is_not_proven_violated() {
        let c = class(12.5, 0.0, 0.0, 0.5);
        // A small β satisfies (9) at λ = 3 (checked soundly), so the cover must fail.
        let g = Gains::new(3.0, 1.0, 3.0).unwrap();
        assert!(analyse(&c, g).verdict.is_certified());
        assert!(!violated_for_every_lambda(&c, 3.0, 1.0));
    }

    #[test]
    fn an_overflowing_epsilon_is_not_a_failure_of_nine() {
        // The audit: α = 8.087339, β = 1e-320 printed "(10), NOT a bound: (9) fails"
        // beside a margin of +2.206. (9) holds; ε = ψ/β overflows.
        let c = class(12.5, 0.0, 0.0, 0.5);
        let a = analyse(&c, Gains::new(8.087339, 1e-320, 3.0).unwrap());
        assert!(a.margin > 1.0, "{}", a.margin);
        assert!(a.epsilon.is_infinite());
        let why = a.verdict.reason().unwrap_or("");
        assert!(matches!(a.verdict, Verdict::Inconclusive { .. }), "{why}");
        assert!(
            why.contains("(9) holds") && why.contains("overflows"),
            "{why}"
        );
    }

    #[test]
    fn reported_quantities_are_the_safe_ends_of_their_enclosures() {
        let c = class(12.5, 0.0, 0.0, 0.5);
        let g = Gains::new(8.087339, 12.8, 3.1).unwrap();
        let a = analyse(&c, g);
        let enc = prop3_enclosures(&c, &g);
        let psi = psi_float(&c, &g);
        let limit = 6.25;
        assert!(a.psi >= psi && a.psi == enc.psi.sup());
        assert!(a.psi_limit <= limit && a.psi_limit == enc.psi_limit.inf());
        assert!(a.margin <= limit - psi && a.margin > 0.0);
        assert!(a.ultimate_bound >= psi / g.beta);
        assert!(a.epsilon >= a.ultimate_bound.max(a.transient_bound));
        // margin > 0 is exactly "(9) proven".
        assert!(a.verdict.is_certified());
    }

    #[test]
    fn close_numbers_print_with_the_digits_that_show_their_order() {
        // The audit: "R = 2.25196942116671 m does not exceed ... = 2.251969 m".
        let given: Real = 2.25196942116671;
        let least = f64::from_bits(given.to_bits() + 3);
        let (a, b) = in_order((given, Print::Exact), (least, Print::Up), false, 7);
        assert_eq!(a, "2.25196942116671");
        assert!(b.parse::<Real>().unwrap() > given, "{b}");
        // ψ certified below (μ−Δ)/2 by a hair: both printed outward, still ordered.
        let (psi, limit) = (6.25 * (1.0 - 1e-12), 6.25);
        let (p, l) = in_order((psi, Print::Up), (limit, Print::Down), true, 7);
        assert!(
            p.parse::<Real>().unwrap() < l.parse::<Real>().unwrap(),
            "{p} {l}"
        );
        assert!(p.parse::<Real>().unwrap() >= psi);
        // Equal values print alike; distant ones with the digits asked for.
        assert_eq!(
            in_order((0.1, Print::Exact), (0.1, Print::Up), false, 7),
            ("0.1".to_owned(), "0.1".to_owned())
        );
        assert_eq!(
            in_order((0.5, Print::Up), (2.0 / 3.0, Print::Down), true, 3),
            ("0.500".to_owned(), "0.666".to_owned())
        );
        // Adjacent doubles still show their order.
        let x: Real = 0.1;
        let next = f64::from_bits(x.to_bits() + 1);
        let (a, b) = in_order((x, Print::Up), (next, Print::Down), true, 7);
        assert!(
            a.parse::<Real>().unwrap() < b.parse::<Real>().unwrap(),
            "{a} {b}"
        );
    }

    /// min over λ of the float ψ at (α, β), by a golden-section search on ln λ
    /// (ψ is unimodal in λ), and the λ where it sits.
    fn psi_min(c: &VehicleClass, alpha: Real, beta: Real) -> (Real, Real) {
        let f = |l: Real| {
            psi_float(
                c,
                &Gains {
                    alpha,
                    beta,
                    lambda: l.exp(),
                },
            )
        };
        let (mut a, mut b) = ((1e-3f64).ln(), (1e3f64).ln());
        let g = 0.5 * (5f64.sqrt() - 1.0);
        for _ in 0..200 {
            let (x1, x2) = (b - g * (b - a), a + g * (b - a));
            if f(x1) < f(x2) { b = x2 } else { a = x1 }
        }
        let l = 0.5 * (a + b);
        (f(l), l.exp())
    }

    /// Cases that fail (9) for every λ by a relative gap from 1e-3 down to 1e-11
    /// (and 2e-12) are all proven violated; cases that hold by a gap of 1e-9 are not.
    #[test]
    fn failures_of_9_near_the_boundary_are_proven() {
        for &(mu, dfrac, vd, rho, alpha) in &[
            (12.5, 0.0, 0.0, 0.5, 8.0),
            (5.0, 0.1, 0.3, 0.5, 1.5),
            (30.0, 0.25, 0.5, 0.5, 3.0),
            (1.0, 0.3, 0.05, 0.02, 0.4),
        ] {
            let c = class(mu, dfrac * mu, vd, rho);
            let limit = 0.5 * (mu - dfrac * mu);
            // β* with min_λ ψ = (μ−Δ)/2, by bisection (min_λ ψ increases in β).
            let (mut lo, mut hi) = (0.0, 1.0);
            while psi_min(&c, alpha, hi).0 < limit {
                hi *= 2.0;
            }
            for _ in 0..200 {
                let m = 0.5 * (lo + hi);
                if psi_min(&c, alpha, m).0 < limit {
                    lo = m
                } else {
                    hi = m
                }
            }
            let (_, l_star) = psi_min(&c, alpha, hi);
            let slope = psi_beta_slope(&c, alpha, l_star);
            for gap in [1e-3, 1e-6, 1e-9, 1e-11, 2e-12] {
                let beta = hi + gap * limit / slope;
                assert!(
                    violated_for_every_lambda(&c, alpha, beta),
                    "μ {mu} Δ/μ {dfrac} α {alpha}: gap {gap} not proven"
                );
            }
            let feasible = lo - 1e-9 * limit / slope;
            assert!(
                !violated_for_every_lambda(&c, alpha, feasible),
                "μ {mu}: feasible called violated"
            );
        }
    }
}
