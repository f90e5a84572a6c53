//! The L1 norms of the tracker's linear error system (`paper/PEAK.md`): the four
//! impulse responses of `den(s) = s² + αs + β` and `sup|h_ed|`, in closed form for
//! real, repeated and complex roots, enclosed with outward rounding. The peak
//! certificate ([`peak`](crate::peak)) and its moving-start transient
//! ([`peak_transient`](crate::peak_transient)) build on them.

use inari::{Interval, const_interval};
use serde::Serialize;

use crate::Real;
use crate::elementary::{atan, atan_ratio_series, atanh_ratio, exp, one_minus_exp_neg};
use crate::enclosure::point;

/// Which closed form an enclosure comes from: the roots of `s² + αs + β`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Roots {
    /// Real and distinct (`α² > 4β`, proven): overdamped.
    Real,
    /// Repeated (`α² = 4β`, proven): critically damped.
    Repeated,
    /// Complex (`α² < 4β`, proven): underdamped.
    Complex,
    /// Within rounding of a repeated root, sign of `α² − 4β` unknown: the enclosures
    /// are hulls of the real and the complex closed forms (both continuous there).
    NearRepeated,
}

/// Enclosures of the L1 norms `∫₀^∞ |h|` of the linear error system's four impulse
/// responses (PEAK.md), and of `sup_t |h_ed(t)|`, at gains (α, β).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImpulseNorms {
    /// `∫|h_ew|`, `h_ew = L⁻¹[(s+α)/den]` (virtual-agent speed → error), s.
    pub error_per_speed: Interval,
    /// `∫|h_ed|`, `h_ed = L⁻¹[−1/den]` (disturbance → error), s².
    pub error_per_disturbance: Interval,
    /// `∫|h_vw|`, `h_vw = L⁻¹[β/den]` (virtual-agent speed → speed), dimensionless.
    pub speed_per_speed: Interval,
    /// `∫|h_vd|`, `h_vd = L⁻¹[s/den]` (disturbance → speed), s.
    pub speed_per_disturbance: Interval,
    /// `sup_t |h_ed(t)|` (initial speed → error), s. (`sup_t |h_vd(t)| = h_vd(0) = 1`.)
    pub error_per_initial_speed: Interval,
    /// Which closed form produced the enclosures.
    pub roots: Roots,
}

/// `[0, +∞]`: a sound enclosure of a norm where nothing better is known.
pub(crate) const UNKNOWN: Interval = const_interval!(0.0, Real::INFINITY);

/// Encloses the L1 norms of the four impulse responses of the linear error system
/// (PEAK.md) and `sup|h_ed|`, at gains α (1/s) and β (1/s²).
///
/// Domain: finite positive α and β; elsewhere every norm is `[0, +∞]`. Real,
/// repeated and complex roots alike; within rounding of a repeated root the result
/// is the hull of both closed forms ([`Roots::NearRepeated`]).
pub fn impulse_norms(alpha: Real, beta: Real) -> ImpulseNorms {
    let unknown = ImpulseNorms {
        error_per_speed: UNKNOWN,
        error_per_disturbance: UNKNOWN,
        speed_per_speed: UNKNOWN,
        speed_per_disturbance: UNKNOWN,
        error_per_initial_speed: UNKNOWN,
        roots: Roots::NearRepeated,
    };
    let positive = |x: Real| x.is_finite() && x > 0.0;
    if !(positive(alpha) && positive(beta)) {
        return unknown;
    }
    let (a, b) = (point(alpha), point(beta));
    // w = 4β/α² (as (4β/α)/α: no overflow of α²), z = 1 − w.
    let w = point(4.0) * b / a / a;
    let z = point(1.0) - w;
    let real = (z.sup() >= 0.0).then(|| {
        real_roots(
            a,
            b,
            z.intersection(const_interval!(0.0, 1.0)),
            w.intersection(const_interval!(0.0, 1.0)),
        )
    });
    let complex = (z.inf() < 0.0).then(|| {
        complex_roots(
            a,
            b,
            z.intersection(const_interval!(Real::NEG_INFINITY, 0.0)),
            w.intersection(const_interval!(1.0, Real::INFINITY)),
        )
    });
    let roots = if z.inf() > 0.0 {
        Roots::Real
    } else if z.sup() < 0.0 {
        Roots::Complex
    } else if z.inf() == 0.0 && z.sup() == 0.0 {
        Roots::Repeated
    } else {
        Roots::NearRepeated
    };
    let hull = |f: fn(&[Interval; 5]) -> Interval| match (&real, &complex) {
        (Some(r), Some(c)) => f(r).convex_hull(f(c)),
        (Some(r), None) => f(r),
        (None, Some(c)) => f(c),
        (None, None) => UNKNOWN,
    };
    let norms = ImpulseNorms {
        error_per_speed: hull(|n| n[0]),
        error_per_disturbance: hull(|n| n[1]),
        speed_per_speed: hull(|n| n[2]),
        speed_per_disturbance: hull(|n| n[3]),
        error_per_initial_speed: hull(|n| n[4]),
        roots,
    };
    // The norms are non-negative; an empty or NaN piece means nothing is known.
    let clean = |x: Interval| {
        let x = x.intersection(UNKNOWN);
        if x.is_empty() { UNKNOWN } else { x }
    };
    ImpulseNorms {
        error_per_speed: clean(norms.error_per_speed),
        error_per_disturbance: clean(norms.error_per_disturbance),
        speed_per_speed: clean(norms.speed_per_speed),
        speed_per_disturbance: clean(norms.speed_per_disturbance),
        error_per_initial_speed: clean(norms.error_per_initial_speed),
        roots,
    }
}

/// Real roots `−σ(1 ± u)`, `u = √z`, for every `z` in `z ⊆ [0, 1]` (`w = 1 − z`):
/// `[∫|h_ew|, ∫|h_ed|, ∫|h_vw|, ∫|h_vd|, sup|h_ed|]`.
fn real_roots(a: Interval, b: Interval, z: Interval, w: Interval) -> [Interval; 5] {
    let one = point(1.0);
    let sigma = a / point(2.0);
    let u = z.sqrt();
    // h_ew, h_ed, h_vw keep one sign: their norms are the DC gains α/β, 1/β, 1.
    // h_vd = −ḣ_ed changes sign once, at the peak of |h_ed|, so ∫|h_vd| = 2 sup|h_ed|
    // = (2/b_)(a_/b_)^{a_/(b_−a_)} with roots −a_, −b_; in u this is
    // 2 e^{−T}/(σ(1+u)), T = (1 − u) atanh(u)/u, 1 − u = w/(1 + u).
    let ratio = atanh_ratio(z, w);
    let t = w / (one + u) * ratio;
    let peak = exp(-t) / (sigma * (one + u));
    [a / b, one / b, one, point(2.0) * peak, peak]
}

/// Complex roots `−σ ± iν`, `x = ν/σ = √(−z)`, for every `z` in `z ⊆ (−∞, 0]`
/// (`w = 1 − z ⊆ [1, ∞)`): `[∫|h_ew|, ∫|h_ed|, ∫|h_vw|, ∫|h_vd|, sup|h_ed|]`.
fn complex_roots(a: Interval, b: Interval, z: Interval, w: Interval) -> [Interval; 5] {
    let (one, two) = (point(1.0), point(2.0));
    let sigma = a / two;
    // x² from either enclosure; both hold it.
    let x2 = (-z).intersection(w - one);
    let x = x2.sqrt();
    // A = atan(x)/x = σφ/ν with φ = atan2(ν, σ), the series near x = 0.
    let ratio = if x2.sup() <= 0.25 {
        atan_ratio_series(z)
    } else {
        atan(x) / x
    };
    // Half-period decay q = e^{−σπ/ν} = e^{−π/x}; x ∋ 0 gives π/x = [., +∞], q ∋ 0.
    let pi_over_x = Interval::PI / x;
    let q = exp(-pi_over_x);
    let one_minus_q = one_minus_exp_neg(pi_over_x);
    let root_w = w.sqrt(); // √β/σ
    // h_ew = (√β/ν) e^{−σt} sin(νt + φ): first zero at (π − φ)/ν, then a geometric
    // series over half-periods: ∫|h_ew| = (α/β)(1 + √w e^{−(π − φ)σ/ν}/(1 − q)).
    let first = exp(-(pi_over_x - ratio));
    let ew = a / b * (one + root_w * first / one_minus_q);
    // h_ed = −e^{−σt} sin(νt)/ν, h_vw = −β h_ed: zeros at kπ/ν, ∫ = (1+q)/(1−q) × DC gain.
    let swing = one + two * q / one_minus_q;
    // h_vd = −ḣ_ed = (√β/ν) e^{−σt} sin(νt + π − φ): first zero at φ/ν, where |h_ed| peaks
    // at e^{−σφ/ν}/√β; ∫|h_vd| is twice the sum of the peaks of |h_ed|, decaying by q.
    let peak = exp(-ratio) / (sigma * root_w);
    [ew, swing / b, swing, two * peak / one_minus_q, peak]
}
