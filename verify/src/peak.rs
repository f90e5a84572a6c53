//! The peak certificate of `PEAK.md` as an obligation: in the tracker's linear
//! region, the worst case of ‖q − p‖ over every admissible virtual-agent motion and
//! disturbance is a peak-to-peak gain, `ε_pp = ω∫|h_ew| + Δ∫|h_ed|` (from rest),
//! and it is a bound for all t when that worst case (and the speed's) stays inside
//! the region: `sup W < v̄`, `sup E < ε̄`.
//!
//! The design crate computes the norms `∫₀^∞|h|` in closed form (real roots: one
//! sign change; complex roots: a geometric series over half-periods). This module
//! checks them by a different route, a validated quadrature in the time domain:
//! `[0, T]` is cut into pieces, on each the response `h(t)` is enclosed from its
//! time-domain formula over the whole piece; where the enclosure keeps one sign
//! the piece contributes `|H(b) − H(a)|` exactly (H the antiderivative), where it
//! may change sign at most the piece's width times `max|h|`; the tail beyond T is
//! bounded by the envelope. The two enclosures must intersect.

use inari::Interval;
use tether_design::elementary::{cos, exp, sin};
use tether_design::enclosure::{between, point};
use tether_design::{
    PeakEnclosures, SaturationLevels, VehicleClass, Verdict, analyse_peak, peak_enclosures,
    peak_enclosures_sharp,
};

use crate::obligation::{Obligation, Status};

/// A response `L⁻¹[(n₁s + n₀)/(s² + αs + β)]` in the time domain.
#[derive(Debug, Clone, Copy)]
enum Response {
    /// Roots r₁ ≠ r₂ real: `h = (n(r₁)e^{r₁t} − n(r₂)e^{r₂t})/(r₁ − r₂)`.
    Real {
        r1: Interval,
        r2: Interval,
        n1: Interval,
        n2: Interval,
    },
    /// Roots −σ ± iν: `h = e^{−σt}(a cos νt + b sin νt)`.
    Complex {
        sigma: Interval,
        nu: Interval,
        a: Interval,
        b: Interval,
    },
}

impl Response {
    /// The response with numerator `n₁s + n₀` at gains (α, β), or `None` within
    /// rounding of a repeated root.
    fn new(alpha: f64, beta: f64, n1: f64, n0: f64) -> Option<Self> {
        let (a, b) = (point(alpha), point(beta));
        let disc = a.sqr() - point(4.0) * b;
        let (n1, n0) = (point(n1), point(n0));
        let half = point(0.5);
        if disc.inf() > 0.0 {
            let root = disc.sqrt();
            let (r1, r2) = ((-a + root) * half, (-a - root) * half);
            Some(Self::Real {
                r1,
                r2,
                n1: n1 * r1 + n0,
                n2: n1 * r2 + n0,
            })
        } else if disc.sup() < 0.0 {
            let (sigma, nu) = (a * half, (-disc).sqrt() * half);
            Some(Self::Complex {
                sigma,
                nu,
                a: n1,
                b: (n0 - n1 * sigma) / nu,
            })
        } else {
            None
        }
    }

    /// An enclosure of h over the times `t`.
    fn value(&self, t: Interval) -> Interval {
        match *self {
            Self::Real { r1, r2, n1, n2 } => (n1 * exp(r1 * t) - n2 * exp(r2 * t)) / (r1 - r2),
            Self::Complex { sigma, nu, a, b } => {
                exp(-sigma * t) * (a * cos(nu * t) + b * sin(nu * t))
            }
        }
    }

    /// The antiderivative H (H' = h) at t.
    fn antiderivative(&self, t: Interval) -> Interval {
        match *self {
            Self::Real { r1, r2, n1, n2 } => {
                (n1 / r1 * exp(r1 * t) - n2 / r2 * exp(r2 * t)) / (r1 - r2)
            }
            Self::Complex { sigma, nu, a, b } => {
                let m = sigma.sqr() + nu.sqr();
                let c = -(sigma * a + nu * b) / m;
                let d = (nu * a - sigma * b) / m;
                exp(-sigma * t) * (c * cos(nu * t) + d * sin(nu * t))
            }
        }
    }

    /// `∫_T^∞ |h|` bounded by the envelope, and the slowest decay rate.
    fn tail(&self, t: f64) -> Interval {
        let t = point(t);
        let up = match *self {
            Self::Real { r1, r2, n1, n2 } => {
                (n1.abs() * exp(r1 * t) / r1.abs() + n2.abs() * exp(r2 * t) / r2.abs())
                    / (r1 - r2).abs()
            }
            Self::Complex { sigma, a, b, .. } => (a.abs() + b.abs()) * exp(-sigma * t) / sigma,
        };
        between(0.0, up.sup())
    }

    fn decay(&self) -> f64 {
        match *self {
            Self::Real { r1, r2, .. } => r1.sup().abs().min(r2.sup().abs()),
            Self::Complex { sigma, .. } => sigma.inf(),
        }
    }

    fn frequency(&self) -> f64 {
        match *self {
            Self::Real { .. } => 0.0,
            Self::Complex { nu, .. } => nu.sup(),
        }
    }

    /// An enclosure of `∫_a^b |h|`: `|H(b) − H(a)|` where h keeps one sign on the
    /// piece; where it may change sign (a zero inside, or at an end such as
    /// h(0) = 0), the halves, down to `depth` levels, and then between `|∫h|` and
    /// the width times `max|h|`.
    fn piece(&self, a: f64, b: f64, depth: u32) -> Interval {
        let exact = (self.antiderivative(point(b)) - self.antiderivative(point(a))).abs();
        let cell = between(a, b);
        let h = self.value(cell);
        if h.inf() > 0.0 || h.sup() < 0.0 {
            return exact;
        }
        let m = 0.5 * a + 0.5 * b;
        if depth > 0 && a < m && m < b {
            return self.piece(a, m, depth - 1) + self.piece(m, b, depth - 1);
        }
        between(exact.inf(), exact.sup().max((point(b - a) * h.abs()).sup()))
    }

    /// An enclosure of `∫₀^∞ |h|` by the validated quadrature.
    fn l1(&self) -> Interval {
        let decay = self.decay();
        if !(decay.is_finite() && decay > 0.0) {
            return Interval::ENTIRE;
        }
        let end = 40.0 / decay;
        let pieces = (4_000.0_f64)
            .max(40.0 * self.frequency() * end / std::f64::consts::PI)
            .min(200_000.0) as u32;
        let width = end / f64::from(pieces);
        let mut total = point(0.0);
        for k in 0..pieces {
            total += self.piece(width * f64::from(k), width * f64::from(k + 1), 48);
        }
        // The tail from where the pieces end (not `end`: they may differ by rounding).
        total + self.tail(width * f64::from(pieces))
    }
}

/// The agreement of the design crate's closed forms of `∫|h|` with the validated
/// time-domain quadrature, at gains (α, β): a disagreement is a bug.
pub fn peak_closed_form_obligation(class: &VehicleClass, alpha: f64, beta: f64) -> Obligation {
    let enc = peak_enclosures(class, alpha, beta, 0.0);
    Obligation {
        name: "peak-closed-form",
        reference: "PEAK.md",
        statement: "the design crate's closed forms of ∫|h_ew|, ∫|h_ed|, ∫|h_vw|, ∫|h_vd| \
                    agree with a validated time-domain quadrature (skipped within rounding of \
                    a repeated root, where the time-domain form degenerates)"
            .into(),
        domain: Vec::new(),
        value: None,
        status: match disagreement(alpha, beta, &enc) {
            Some(reason) => Status::Violated {
                witness: vec![alpha, beta],
                reason,
            },
            None => Status::scalar_certified(0.0, Vec::new()),
        },
    }
}

/// The peak obligation for a class at gains (α, β) and initial-speed bound v₀:
/// the sharp bound of [`peak_enclosures_sharp`] (for v₀ > 0, sup_t E(t) by a cover
/// in t rather than the sum of the suprema).
pub fn peak_obligation(
    class: &VehicleClass,
    levels: &SaturationLevels,
    alpha: f64,
    beta: f64,
    initial_speed: f64,
) -> Obligation {
    let statement = format!(
        "from ‖q̇(0)‖ ≤ v₀ = {initial_speed} m/s, sup W < v̄ and sup E < ε̄: the tracker never \
         leaves its linear region, and ‖q − p‖ ≤ ε_pp for every admissible w and d, the exact \
         worst case (PEAK.md) (value: ε_pp, m)"
    );
    let mut obligation = Obligation {
        name: "peak-linear-regime",
        reference: "(8), PEAK.md",
        statement,
        domain: Vec::new(),
        value: None,
        status: Status::Inconclusive {
            undecided: 1,
            fraction: 1.0,
            reason: "not evaluated".into(),
        },
    };
    if let Err(e) = analyse_peak(class, alpha, beta, initial_speed) {
        obligation.status = Status::Inconclusive {
            undecided: 1,
            fraction: 1.0,
            reason: e.to_string(),
        };
        return obligation;
    }
    // Decided against the levels the controller under test holds, with the sharp
    // moving-start bound (the design crate's decision uses it too; at v₀ = 0 it is
    // the closed form).
    let enc = peak_enclosures_sharp(class, alpha, beta, initial_speed);
    let (v_bar, e_bar) = (levels.speed_bound, levels.error_saturation);
    obligation.value = Some(enc.epsilon_pp.sup());
    obligation.status = if enc.speed_peak.sup() < v_bar && enc.epsilon_pp.sup() < e_bar {
        Status::scalar_certified((point(e_bar) - enc.epsilon_pp).inf().max(0.0), Vec::new())
    } else if enc.speed_at_rest.inf() >= v_bar || enc.epsilon_at_rest.inf() >= e_bar {
        Status::Violated {
            witness: vec![alpha, beta],
            reason: format!(
                "outside the linear regime: from rest sup ‖q̇‖ ≥ {} (v̄ = {v_bar}) or ε_pp ≥ {} \
                 (ε̄ = {e_bar}); the loop saturates for some admissible input and the peak \
                 certificate says nothing",
                tether_design::Shown(enc.speed_at_rest.inf()),
                tether_design::Shown(enc.epsilon_at_rest.inf()),
            ),
        }
    } else {
        Status::Inconclusive {
            undecided: 1,
            fraction: 1.0,
            reason: "the worst cases and the saturation levels agree within rounding".into(),
        }
    };
    obligation
}

/// Where the closed forms and the quadrature disagree (disjoint enclosures), why.
fn disagreement(alpha: f64, beta: f64, enc: &PeakEnclosures) -> Option<String> {
    let checks = [
        ("∫|h_ew|", 1.0, alpha, enc.norms.error_per_speed),
        ("∫|h_ed|", 0.0, -1.0, enc.norms.error_per_disturbance),
        ("∫|h_vw|", 0.0, beta, enc.norms.speed_per_speed),
        ("∫|h_vd|", 1.0, 0.0, enc.norms.speed_per_disturbance),
    ];
    for (name, n1, n0, closed) in checks {
        // At a repeated root the time-domain form degenerates: the closed form alone.
        let response = Response::new(alpha, beta, n1, n0)?;
        let quadrature = response.l1();
        if quadrature.intersection(closed).is_empty() {
            return Some(format!(
                "the closed form gives {name} ∈ [{:e}, {:e}], the time-domain quadrature \
                 [{:e}, {:e}]: one of them is wrong",
                closed.inf(),
                closed.sup(),
                quadrature.inf(),
                quadrature.sup()
            ));
        }
    }
    None
}

/// The peak certificate of the held loop
/// ([`analyse_held_peak`](tether_design::analyse_held_peak)) for a class (its ω and
/// its Δ: the hold is modelled exactly) at gains (α, β) and control period h,
/// against the controller's float levels, for starts no faster than v₀
/// (`initial_speed`, m/s; the certificate is for a start at rest).
pub fn sampled_peak_obligation(
    class: &VehicleClass,
    levels: &SaturationLevels,
    (alpha, beta): (f64, f64),
    h: f64,
    initial_speed: f64,
) -> Obligation {
    let held = tether_design::analyse_held_peak(class, levels, (alpha, beta), h, initial_speed);
    let status = match (&held.verdict, held.margin) {
        (Verdict::Certified, Some(margin)) => Status::scalar_certified(margin, Vec::new()),
        (Verdict::Violated { reason }, _) => Status::Violated {
            witness: vec![alpha, beta, h],
            reason: reason.clone(),
        },
        (verdict, _) => Status::Inconclusive {
            undecided: 1,
            fraction: 1.0,
            reason: verdict.reason().unwrap_or("").to_owned(),
        },
    };
    Obligation {
        name: "peak-sampled",
        reference: "(8) held, PEAK.md",
        statement: format!(
            "with (8) computed every h = {h} s and held, the samples' worst cases stay inside \
             the linear region (‖v_k‖ < v̄, ‖e_k‖ < ε̄), so ‖q − p‖ ≤ ε_h for every \
             admissible w and d, between samples included (value: ε_h, m)"
        ),
        domain: Vec::new(),
        // A start the certificate is not for has no value to read.
        value: held.epsilon.filter(|_| initial_speed == 0.0),
        status,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_quadrature_is_narrow_and_knows_the_real_root_identities() {
        // Real roots: h_ew > 0 and h_vw > 0, so ∫|h_ew| = α/β and ∫|h_vw| = 1.
        let (alpha, beta) = (8.0, 4.0);
        let ew = Response::new(alpha, beta, 1.0, alpha).unwrap().l1();
        let vw = Response::new(alpha, beta, 0.0, beta).unwrap().l1();
        assert!(ew.contains(2.0) && ew.wid() < 1e-9, "{ew:?}");
        assert!(vw.contains(1.0) && vw.wid() < 1e-9, "{vw:?}");
        // Complex roots: ∫|h_ed| = ∫ e^{−σt}|sin νt|/ν, a geometric series:
        // (1/ν) · ν(1 + e^{−σπ/ν})/(σ² + ν²) / (1 − e^{−σπ/ν}).
        let (alpha, beta) = (2.0, 10.0);
        let (sigma, nu) = (1.0f64, 3.0f64);
        let q = (-sigma * std::f64::consts::PI / nu).exp();
        let expected = (1.0 + q) / (sigma * sigma + nu * nu) / (1.0 - q);
        let ed = Response::new(alpha, beta, 0.0, -1.0).unwrap().l1();
        assert!(
            ed.inf() <= expected * (1.0 + 1e-12) && expected * (1.0 - 1e-12) <= ed.sup(),
            "{ed:?} vs {expected}"
        );
        assert!(ed.wid() < 1e-3 * expected, "{ed:?}");
    }
}
