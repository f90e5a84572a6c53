//! The peak certificate for the loop that actually runs: the tracker (8) computed
//! every h seconds from the sampled state and held in between (a zero-order hold),
//! while the virtual agent's velocity w and the disturbance d vary freely within
//! their bounds.
//!
//! # The argument
//!
//! The saturations of (8) act only on the samples `x_k = (e_k, v_k)`, e = p − q,
//! v = q̇. While every sample lies in the linear region (‖v_k‖ < v̄, ‖e_k‖ < ε̄),
//! `u_k = β e_k − α v_k`, and over a period, per axis,
//!
//! ```text
//! x_{k+1} = Φ x_k + ∫_period w(τ) dτ · (1, 0) + ∫_0^h d(r) (−(h − r), 1) dr,
//! Φ = [[1 − βh²/2, −h + αh²/2], [βh, 1 − αh]],
//! ```
//!
//! and between samples, at `t = mh + s`, `e(t) = c(s)·x_m + ∫_{mh}^t w −
//! ∫_{mh}^t (t − τ) d(τ) dτ` with `c(s) = (1 − βs²/2, −s + αs²/2)`. The error at t is
//! a linear functional of the inputs; its worst case over ‖w‖ ≤ ω, ‖d‖ ≤ Δ (vector
//! signals, aligned inputs approach it) is the L1 norm of its kernel:
//!
//! ```text
//! E(m, s) = ω (s + h Σ_{k<m} |c(s)·Φ^k e₁|) + Δ (s²/2 + Σ_{k<m} ∫_0^h |c(s)·Φ^k (−x, 1)| dx).
//! ```
//!
//! From rest (x_0 = 0) E increases in m, so the supremum over t is the series'
//! limit, maximised over s ∈ [0, h]. The samples' own worst cases (`s = 0`, and the
//! row (0, 1) for the speed) must stay inside the linear region: then, by induction
//! over k, every sample is inside, the loop is the linear one, and
//! `‖q − p‖ ≤ ε_h = sup_{m,s} E(m, s)` for all t. As for the continuous certificate,
//! ε_h is approached by admissible inputs.
//!
//! # Computing it soundly
//!
//! Everything is an interval. The powers Φ^k come from Cayley–Hamilton (see
//! `powers`), the series is summed for k < N with ρ(Φ)^N < 10⁻¹⁴, and its tail is
//! bounded through `|f_k|`, a geometric series. The supremum over
//! s ∈ [0, h] is taken over 32 cells of s. The L1 norm of the linear function
//! `q − p x` on [0, h] is `|qh − ph²/2|` without a sign change and
//! `(q² + (q − ph)²)/(2|p|)` with one; where the sign of the ends is undecided,
//! the hull of both (p away from 0), else between `|∫(q − px)|` and
//! `h·max(|q|, |q − ph|)`.

use inari::Interval;
use serde::Serialize;

use crate::Real;
use crate::analysis::Verdict;
use crate::elementary::{atan, sin};
use crate::enclosure::{between, point};
use crate::levels::SaturationLevels;
use crate::params::VehicleClass;
use crate::printing::Shown;

type M = [Interval; 4]; // row-major 2×2

/// The columns of one power Φ^k: `(Φ^k e₁)₀, (Φ^k e₁)₁, (Φ^k e₂)₀, (Φ^k e₂)₁`.
type Columns = (Interval, Interval, Interval, Interval);

/// `∫_0^h |q − p x| dx`.
fn linear_l1(q: Interval, p: Interval, h: Interval) -> Interval {
    let end = q - p * h;
    let same = (q * h - p * h.sqr() / point(2.0)).abs();
    let crossing = (q.sqr() + end.sqr()) / (point(2.0) * p.abs());
    if (q.inf() > 0.0 && end.inf() > 0.0) || (q.sup() < 0.0 && end.sup() < 0.0) {
        same
    } else if (q.inf() > 0.0 && end.sup() < 0.0) || (q.sup() < 0.0 && end.inf() > 0.0) {
        crossing
    } else if p.mig() > 0.0 {
        // Undecided sign at an end, p away from 0: each formula is valid in its
        // case, so the hull holds the value.
        same.convex_hull(crossing)
    } else {
        // p may vanish: between |∫(q − px)| and h·max|q − px|, the maximum of a
        // linear function's modulus sitting at an end.
        let up = (h * q.abs().max(end.abs())).sup();
        between(same.inf(), up.max(same.inf()))
    }
}

/// The sampled loop's worst cases, from rest.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SampledPeak {
    /// `sup_t ‖q − p‖`, m.
    pub epsilon: Interval,
    /// `sup_k ‖e_k‖`, the samples' error, m (must stay below ε̄).
    pub sample_error: Interval,
    /// `sup_k ‖v_k‖`, the samples' speed, m/s (must stay below v̄).
    pub sample_speed: Interval,
    /// Periods summed before the tail bound.
    pub periods: u64,
}

/// The worst cases of the held loop at gains (α, β) and period h, for
/// ‖w‖ ≤ ω and ‖d‖ ≤ Δ. `None` when Φ is not proven stable, its eigenvalues are
/// within rounding of repeated, or more than 4·10⁶ periods would be needed.
pub fn sampled_peak(
    alpha: f64,
    beta: f64,
    h: f64,
    omega: Interval,
    delta: Interval,
) -> Option<SampledPeak> {
    let (a, b, hh) = (point(alpha), point(beta), point(h));
    let half_h2 = hh.sqr() / point(2.0);
    let phi: M = [
        point(1.0) - b * half_h2,
        -hh + a * half_h2,
        b * hh,
        point(1.0) - a * hh,
    ];
    let (cols, tail) = powers(&phi)?;
    let periods = cols.len() as u64;
    // The worst case at offset s (an interval cell) for the row c.
    let worst = |c0: Interval, c1: Interval, s: Interval| -> Interval {
        let mut w_sum = point(0.0);
        let mut d_sum = point(0.0);
        for &(x0, x1, y0, y1) in &cols {
            // c·Φ^k e₁ and c·Φ^k e₂.
            let pk = c0 * x0 + c1 * x1;
            let qk = c0 * y0 + c1 * y1;
            w_sum += pk.abs();
            // The d-kernel c·Φ^k (−x, 1) = q_k − x p_k.
            d_sum += linear_l1(qk, pk, hh);
        }
        let c_norm = c0.abs() + c1.abs();
        let w_tail = c_norm * tail;
        let d_tail = c_norm * tail * hh * (point(1.0) + hh);
        omega * (s + hh * (w_sum + w_tail)) + delta * (s.sqr() / point(2.0) + d_sum + d_tail)
    };
    let zero = point(0.0);
    let sample_error = worst(point(1.0), zero, zero);
    let sample_speed = {
        // Row (0, 1) at the samples: no within-period term.
        worst(zero, point(1.0), zero)
    };
    let cells = 32;
    let mut epsilon = sample_error;
    for j in 0..cells {
        let s = between(
            h * f64::from(j) / f64::from(cells),
            h * f64::from(j + 1) / f64::from(cells),
        );
        let c0 = point(1.0) - b * s.sqr() / point(2.0);
        let c1 = -s + a * s.sqr() / point(2.0);
        epsilon = epsilon.convex_hull(worst(c0, c1, s));
    }
    Some(SampledPeak {
        epsilon,
        sample_error,
        sample_speed,
        periods,
    })
}

/// The held loop's peak certificate for one class at gains (α, β): ε_h and whether
/// it bounds ‖q − p‖.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HeldPeakAnalysis {
    /// α, 1/s.
    pub alpha: Real,
    /// β, 1/s².
    pub beta: Real,
    /// h, the control period, s.
    pub control_step: Real,
    /// ε_h = sup_t ‖q − p‖ of the held linear loop, upper end, m (absent where the
    /// loop's matrix is not proven stable). A bound on ‖q − p‖ only when certified.
    pub epsilon: Option<Real>,
    /// ε̄ minus the samples' worst error, lower end, m (positive when certified).
    pub margin: Option<Real>,
    /// Whether every sample is proven inside the linear region (‖v_k‖ < v̄,
    /// ‖e_k‖ < ε̄), so that ‖q − p‖ ≤ ε_h for all t.
    pub verdict: Verdict,
}

/// The held loop's peak certificate ([`sampled_peak`]) for `class` (its ω and its
/// Δ: the hold itself is modelled exactly, so no excess δ_h is added) at gains
/// (α, β), control period h and the controller's `levels` (built for whatever Δ_d
/// the gains were designed for), for vehicles that start no faster than
/// `initial_speed` = v₀, m/s. The certificate is for a start at rest: with v₀ > 0
/// it is inconclusive.
pub fn analyse_held_peak(
    class: &VehicleClass,
    levels: &SaturationLevels,
    (alpha, beta): (Real, Real),
    h: Real,
    initial_speed: Real,
) -> HeldPeakAnalysis {
    let p = class.params();
    let omega = point(p.desired_speed_bound) + point(p.planner_speed);
    let mut out = HeldPeakAnalysis {
        alpha,
        beta,
        control_step: h,
        epsilon: None,
        margin: None,
        verdict: Verdict::Inconclusive {
            reason: "the sampled loop's matrix is not proven stable, or its eigenvalues are \
                     within rounding of repeated"
                .into(),
        },
    };
    let Some(peak) = sampled_peak(alpha, beta, h, omega, point(p.disturbance_bound)) else {
        return out;
    };
    out.epsilon = Some(peak.epsilon.sup());
    let (speed, error) = (peak.sample_speed, peak.sample_error);
    out.verdict = if initial_speed > 0.0 {
        Verdict::Inconclusive {
            reason: format!(
                "the held loop's certificate is for a start at rest; here ‖q̇(0)‖ reaches {} \
                 m/s",
                Shown(initial_speed)
            ),
        }
    } else if speed.sup() < levels.speed_bound && error.sup() < levels.error_saturation {
        out.margin = Some((point(levels.error_saturation) - error).inf().max(0.0));
        Verdict::Certified
    } else if speed.inf() >= levels.speed_bound || error.inf() >= levels.error_saturation {
        Verdict::Violated {
            reason: format!(
                "outside the linear region at the samples: sup ‖v_k‖ ≥ {} (v̄ = {}), sup ‖e_k‖ \
                 ≥ {} (ε̄ = {})",
                speed.inf(),
                levels.speed_bound,
                error.inf(),
                levels.error_saturation
            ),
        }
    } else {
        Verdict::Inconclusive {
            reason: "the samples' worst cases and the levels agree within rounding".into(),
        }
    };
    out
}

/// The columns of Φ^k, k < N, as `(Φ^k e₁, Φ^k e₂)` entries, and an enclosure
/// `[0, T]` of `Σ_{k≥N} ‖Φ^k‖_∞`. `None` when Φ is not proven stable or its
/// eigenvalues are within rounding of repeated.
///
/// Iterating an interval matrix product wraps (the enclosure of a near-rotation
/// grows like the spectral radius of |Φ|, which exceeds 1); instead, by
/// Cayley–Hamilton, `Φ^k = f_k Φ − det(Φ) f_{k−1} I` with `f_k = (λ₁^k − λ₂^k)/(λ₁ −
/// λ₂)`: for complex eigenvalues `r e^{±iθ}`, `f_k = r^{k−1} sin(kθ)/sin θ`, with
/// `r^k` a scalar product (no wrapping) and `sin(kθ)` enclosed directly.
fn powers(phi: &M) -> Option<(Vec<Columns>, Interval)> {
    let tr = phi[0] + phi[3];
    let det = phi[0] * phi[3] - phi[1] * phi[2];
    let disc = tr.sqr() - point(4.0) * det;
    let norm = (phi[0].abs() + phi[1].abs()).max(phi[2].abs() + phi[3].abs());
    // f_k for k = 0..N, and Σ_{k≥N−1} |f_k| bounded.
    let (f, f_tail) = if disc.sup() < 0.0 {
        let r = det.sqrt();
        if r.sup() >= 1.0 {
            return None;
        }
        let c = tr / (point(2.0) * r);
        if c.inf() <= 0.0 {
            return None; // Φ turns by more than π/2 a period: h far too long
        }
        let sin_theta = (point(1.0) - c.sqr()).sqrt();
        let theta = atan(sin_theta / c);
        let n = periods_for(r.sup())?;
        let mut f = Vec::with_capacity(n + 1);
        let mut r_pow = point(1.0) / r; // r^{k−1} at k = 0
        for k in 0..=n {
            f.push(r_pow * sin(point(k as f64) * theta) / sin_theta);
            r_pow *= r;
        }
        // |f_k| ≤ r^{k−1}/sin θ: Σ_{k≥N−1} ≤ r^{N−2}/((1 − r) sin θ), bounded here
        // by the larger r^{N−3}/(…) (r < 1).
        let tail = r_power(r, n as u64 - 1) / r.sqr() / ((point(1.0) - r) * sin_theta);
        (f, tail)
    } else if disc.inf() > 0.0 {
        let root = disc.sqrt();
        let (l1, l2) = ((tr + root) / point(2.0), (tr - root) / point(2.0));
        let big = l1.abs().max(l2.abs());
        if big.sup() >= 1.0 {
            return None;
        }
        let n = periods_for(big.sup())?;
        let mut f = Vec::with_capacity(n + 1);
        let (mut p1, mut p2) = (point(1.0), point(1.0));
        for _ in 0..=n {
            f.push((p1 - p2) / (l1 - l2));
            p1 *= l1;
            p2 *= l2;
        }
        let (a1, a2) = (l1.abs(), l2.abs());
        let m = (n - 1) as u64;
        let tail = (r_power(a1, m) / (point(1.0) - a1) + r_power(a2, m) / (point(1.0) - a2))
            / (l1 - l2).abs();
        (f, tail)
    } else {
        return None;
    };
    let n = f.len() - 1;
    let cols = (0..n)
        .map(|k| {
            // Φ^k = f_k Φ − det f_{k−1} I; Φ^0 = I exactly.
            if k == 0 {
                let (one, zero) = (point(1.0), point(0.0));
                return (one, zero, zero, one);
            }
            let d = det * f[k - 1];
            (
                f[k] * phi[0] - d,
                f[k] * phi[2],
                f[k] * phi[1],
                f[k] * phi[3] - d,
            )
        })
        .collect();
    // Σ_{k≥N} ‖Φ^k‖ ≤ ‖Φ‖ Σ_{k≥N} |f_k| + |det| Σ_{k≥N−1} |f_k|.
    let t = ((norm + det.abs()) * f_tail).sup();
    Some((cols, between(0.0, t)))
}

/// N with ρ^N < 10⁻¹⁴ (ρ < 1 the spectral radius), at most 4·10⁶.
fn periods_for(rho: f64) -> Option<usize> {
    let n = ((1e-14f64).ln() / rho.ln()).ceil();
    (n.is_finite() && (2.0..=4e6).contains(&n)).then_some(n as usize)
}

/// `x^n` for `x ≥ 0`, by repeated squaring.
fn r_power(x: Interval, mut n: u64) -> Interval {
    let (mut base, mut acc) = (x, point(1.0));
    while n > 0 {
        if n & 1 == 1 {
            acc *= base;
        }
        base = base.sqr();
        n >>= 1;
    }
    acc
}
