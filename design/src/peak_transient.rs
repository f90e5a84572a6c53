//! A sharper enclosure of the peak certificate's suprema for a moving start
//! (`paper/PEAK.md`, "Computing it soundly": with v₀ > 0 the free terms need a sound
//! bound of `sup_t (v₀|h(t)| + ∫₀ᵗ …)`).
//!
//! [`peak_enclosures`](crate::peak_enclosures) bounds `sup_t E(t)`, with
//! `E(t) = v₀|h_ed(t)| + ω∫₀ᵗ|h_ew| + Δ∫₀ᵗ|h_ed|`, by the sum of the sups,
//! `v₀ sup|h_ed| + ω∫₀^∞|h_ew| + Δ∫₀^∞|h_ed|`: the transient peaks early, when the
//! integrals are far from their limits. Here `sup_t E` (and `sup_t W`, with
//! `W(t) = v₀|h_vd(t)| + ω∫₀ᵗ|h_vw| + Δ∫₀ᵗ|h_vd|`) is enclosed on a cover of
//! `[0, T]` by boxes `[t_i, t_{i+1}]`, with outward rounding throughout:
//!
//! - For complex roots `−σ ± iν` every response is `e^{−σt}(p cos νt + q sin νt)`,
//!   with antiderivative `e^{−σt}(P cos νt + Q sin νt)/β`, `P = −σp − νq`,
//!   `Q = νp − σq` (`σ² + ν² = β`). On a box where the response's enclosure keeps
//!   one sign, `∫|h| = |H(t_{i+1}) − H(t_i)|`; on the few boxes around a zero,
//!   `∫|h| ≤ (t_{i+1} − t_i) sup|h|`. The partial integrals so accumulated are
//!   capped by the closed-form `∫₀^∞|h|` of [`impulse_norms`](crate::impulse_norms).
//! - On a box, `E(t) ≤ v₀ sup_box|h_ed| + ω I_ew(t_{i+1}) + Δ I_ed(t_{i+1})`, since the
//!   partial integrals do not decrease.
//! - For `t ≥ T` the integrals are within their limits and
//!   `|h_ed(t)| ≤ e^{−σT}/ν`, `|h_vd(t)| ≤ e^{−σT}√β/ν`; T is chosen so that this
//!   tail adds about 1e-9 of the bound from rest.
//!
//! Real, repeated and near-repeated roots are left to the old bound (`None`). The
//! result is never used above the old bound (the caller takes the smaller), and at
//! v₀ = 0 it is not used at all (`E` and `W` then increase to their limits, which the
//! closed forms give exactly).

use inari::Interval;

use crate::Real;
use crate::elementary::{cos, exp, sin};
use crate::enclosure::{between, point};
use crate::impulse::{ImpulseNorms, Roots};

/// The boxes covering `[0, T]`.
const BOXES: u32 = 2048;

/// The tail's share of the bound from rest that fixes T.
const TAIL_SHARE: Real = 1e-9;

/// Upper ends of `sup_t E(t)` (m) and `sup_t W(t)` (m/s) at gains α (1/s), β (1/s²),
/// for inputs bounded by ω (m/s), Δ (m/s²) and starts `‖v(0)‖ ≤ v₀` (m/s), from the
/// cover of the module docs; `None` unless the roots are proven complex, v₀ > 0 and
/// every quantity is finite. `norms` are [`impulse_norms`](crate::impulse_norms) at
/// the same gains.
pub(crate) fn transient_suprema(
    alpha: Real,
    beta: Real,
    omega: Interval,
    delta: Interval,
    initial_speed: Real,
    norms: &ImpulseNorms,
) -> Option<[Real; 2]> {
    if norms.roots != Roots::Complex || !(initial_speed > 0.0 && initial_speed.is_finite()) {
        return None;
    }
    let (a, b, v0) = (point(alpha), point(beta), point(initial_speed));
    let (zero, one) = (point(0.0), point(1.0));
    let sigma = a / point(2.0);
    let nu2 = b - sigma.sqr();
    if !(nu2.inf() > 0.0 && sigma.inf() > 0.0) {
        return None;
    }
    let nu = nu2.sqrt();
    let ratio = sigma / nu;
    // [h_ew, h_ed, h_vw, h_vd] = e^{−σt}(p cos νt + q sin νt) (PEAK.md's transfer
    // functions: h_ew = (√β/ν) e^{−σt} sin(νt + φ), h_ed = −e^{−σt} sin(νt)/ν,
    // h_vw = −β h_ed, h_vd = −ḣ_ed).
    let coefficients = [
        (one, ratio),
        (zero, -(one / nu)),
        (zero, b / nu),
        (one, -ratio),
    ];
    let antiderivative = coefficients.map(|(p, q)| (-(sigma * p) - nu * q, nu * p - sigma * q));
    let limits = [
        norms.error_per_speed,
        norms.error_per_disturbance,
        norms.speed_per_speed,
        norms.speed_per_disturbance,
    ];
    let rest_e = omega * limits[0] + delta * limits[1];
    let rest_w = omega * limits[2] + delta * limits[3];
    // T: the tail's envelope v₀ e^{−σT} √β/ν at about TAIL_SHARE of the bound from rest.
    let envelope = (v0 * b.sqrt() / nu).sup();
    let scale = rest_e.sup().min(rest_w.sup()).max(Real::MIN_POSITIVE);
    let horizon = (envelope / (TAIL_SHARE * scale)).ln().max(1.0) / sigma.inf();
    if !(horizon.is_finite()
        && horizon > 0.0
        && [rest_e, rest_w].iter().all(|x| x.sup().is_finite()))
    {
        return None;
    }
    let step = horizon / Real::from(BOXES);
    let at = |t: Interval| -> (Interval, Interval, Interval) {
        let nt = nu * t;
        (exp(-(sigma * t)), cos(nt), sin(nt))
    };
    let response = |(p, q): (Interval, Interval), (d, c, s): (Interval, Interval, Interval)| {
        d * (p * c + q * s)
    };
    let integral = |(pp, qq): (Interval, Interval), (d, c, s): (Interval, Interval, Interval)| {
        d * (pp * c + qq * s) / b
    };
    let mut before = [zero; 4];
    let start = at(zero);
    for k in 0..4 {
        before[k] = integral(antiderivative[k], start);
    }
    // Upper ends of ∫₀^{t_i}|h| for the four responses.
    let mut partial = [0.0; 4];
    let (mut sup_e, mut sup_w) = (0.0_f64, 0.0_f64);
    for i in 0..BOXES {
        let (t0, t1) = (step * Real::from(i), step * Real::from(i + 1));
        let span = point(t1) - point(t0);
        let on_box = at(between(t0, t1));
        let at_end = at(point(t1));
        let mut on = [zero; 4];
        for k in 0..4 {
            let h = response(coefficients[k], on_box);
            let after = integral(antiderivative[k], at_end);
            let piece = if h.inf() > 0.0 || h.sup() < 0.0 {
                (after - before[k]).abs()
            } else {
                span * h.abs()
            };
            partial[k] = (point(partial[k]) + piece).sup().min(limits[k].sup());
            before[k] = after;
            on[k] = h;
        }
        let p = partial.map(point);
        let e = v0 * on[1].abs() + omega * p[0] + delta * p[1];
        let w = v0 * on[3].abs() + omega * p[2] + delta * p[3];
        sup_e = sup_e.max(e.sup());
        sup_w = sup_w.max(w.sup());
    }
    // t ≥ T: |sin|, |cos − (σ/ν) sin| ≤ 1, √(1 + σ²/ν²) = √β/ν.
    let decay = exp(-(sigma * point(horizon)));
    let tail_e = v0 * decay / nu + rest_e;
    let tail_w = v0 * decay * b.sqrt() / nu + rest_w;
    let bounds = [sup_e.max(tail_e.sup()), sup_w.max(tail_w.sup())];
    bounds.iter().all(|x| x.is_finite()).then_some(bounds)
}

#[cfg(test)]
mod tests;
