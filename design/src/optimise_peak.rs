//! The peak-optimal design: minimise ε_pp of the peak certificate (`paper/PEAK.md`)
//! over (α, β) subject to its two conditions, `sup W < v̄` and `ε_pp < ε̄`, for a
//! vehicle that starts no faster than v₀ (`‖q̇(0)‖ ≤ v₀`; v₀ = 0 at rest).
//!
//! With v₀ > 0 the certificate is [`analyse_peak`]'s: `ε_pp = ε_rest + v₀ sup|h_ed|`
//! and `sup W ≤ W_rest + v₀` (`sup|h_vd| = h_vd(0) = 1`), an upper bound that adds
//! the initial transient's peak to the input's. The design minimises that bound.
//!
//! # How the search is made global
//!
//! The problem is not convex, but two exact reductions leave a one-dimensional
//! search on a bounded interval:
//!
//! 1. **Scale.** The scaling laws (the book's design chapter) (`(μ, Δ) → k(μ, Δ)` with
//!    `(α, β) → (kα, k²β)` maps ε_pp → ε_pp/k; `ω → cω` with `(α, β) → (α/c, β/c²)`
//!    maps ε_pp → c²ε_pp, verdicts unchanged) reduce every class to unit scale
//!    `(μ, Δ, ω) = (1, Δ/μ, 1)`; the gains map back as `(sα, s²β)`, `s = μ/ω`.
//!    v₀ is a speed, and scales like ω: the first law leaves it unchanged
//!    (`sup|h_ed|` scales as `1/k`, like `∫|h_ew|`; `sup W` and `v̄` are unchanged),
//!    the second maps v₀ → cv₀ (`sup|h_ed|` scales as c, `sup W` and `v̄` as c). So
//!    the unit problem has `v₀ → u = v₀/ω`.
//! 2. **Damping.** Write `β = wα²/4` (`w = 4β/α²`, so `w < 1` is overdamped). At
//!    fixed w the four L1 norms and `sup|h_ed|` scale exactly in α
//!    (`h(t) = g(αt)/α` for `h_ed`): with `N_·` their values at
//!    `α = 1`, `∫|h_ew| = N_ew/α`, `∫|h_ed| = N_ed/α²`, `∫|h_vw| = N_vw`,
//!    `∫|h_vd| = N_vd/α`, `sup|h_ed| = S_ed/α`. Then
//!    `ε_pp = (ωN_ew + v₀S_ed)/α + ΔN_ed/α²` falls as α grows, while both
//!    conditions, multiplied out (by α², and by α),
//!    `(ωN_ew + v₀S_ed) α + ΔN_ed < 2(μ−Δ)/w` (ε_pp < ε̄ = 2(μ−Δ)/(wα²)) and
//!    `(ωN_vw + v₀) α + ΔN_vd < (μ+Δ)/2` (sup W < v̄ = (μ+Δ)/(2α)),
//!    are linear in α and rise with it. So at each w the best α is the largest
//!    feasible one, in closed form,
//!
//!    `α*(w) = min{ (2(μ−Δ)/w − ΔN_ed)/(ωN_ew + v₀S_ed), ((μ+Δ)/2 − ΔN_vd)/(ωN_vw + v₀) }`
//!
//!    (no gains at this w where either numerator is not positive), and ε_pp*(w)
//!    is a function of w alone. At v₀ = 0 this is the design from rest.
//!
//! Three consequences of the closed form: the numerators do not depend on v₀, so the
//! dampings that admit some gains, and so the classes that admit a design (roughly
//! μ > 3Δ), are the same at every v₀; the start hypothesis `v₀ < v̄` never binds on
//! its own, since the speed condition (with `sup W ≥ v₀`) already asks for more;
//! and ε_pp* grows with v₀ (at fixed gains ε_pp does, and the feasible set shrinks),
//! for v₀ ≫ ω like v₀² (α* ∝ 1/v₀ at each w).
//!
//! The remaining search over `ln w` is a coarse scan (w from 1e-2 to
//! 1e4, in steps of a tenth of a decade), then golden-section refinement in the
//! bracket of the best scan point. Outside the scan ε_pp*(w) only grows: as
//! `w → 0` the roots are real and ε_pp* ≥ 8ω²/(μ w)·(1 − O(Δ/μ)), and as `w → ∞`
//! the response rings (`q → 1`) and both conditions force α → 0 (the tests check
//! the scan against a much finer and wider grid, and random feasible gains, from
//! rest and moving).
//!
//! # The interval check
//!
//! α is taken a relative [`DesignOptions::margin`] below the largest feasible
//! value, and [`analyse_peak`] checks the mapped gains at the class's own v₀ with
//! outward rounding. If rounding leaves the verdict short of certified, α steps
//! back inside the feasible region by a growing margin (10×, 100×, … the first); a
//! design that is never certified is not returned.

use serde::Serialize;

use crate::Real;
use crate::optimise::{DesignOptions, NoDesign, range_error};
use crate::params::VehicleClass;
use crate::peak::{PeakAnalysis, analyse_peak};
use crate::printing::{Rounding, Shown, directed};

/// A peak-optimal design of one class.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PeakDesign {
    /// The peak certificate at the optimal gains (its verdict is the interval check,
    /// always certified), for the initial-speed bound v₀ designed for
    /// (`analysis.initial_speed`; 0 from rest).
    pub analysis: PeakAnalysis,
    /// w = 4β/α² at the optimum (below 1: overdamped; above: underdamped).
    pub damping_ratio: Real,
    /// How many closed-form evaluations of the norms the search made.
    pub evaluations: u32,
}

/// The scan of `ln w`: w from 1e-2 to 1e4 in tenths of a decade.
const SCAN_FROM: Real = -2.0;
const SCAN_TO: Real = 4.0;
const SCAN_STEPS: u32 = 60;

/// Golden-section iterations: the bracket of two scan steps (0.2 decade) shrinks by
/// 0.618 per step, to about 1e-11 decade after 50.
const GOLDEN_STEPS: u32 = 50;

/// A unit-scale class: μ = 1, ω = 1, Δ = `delta` (= Δ/μ of the class), v₀ =
/// `start` (= v₀/ω of the class).
struct UnitProblem {
    delta: Real,
    start: Real,
    margin: Real,
    evaluations: u32,
}

impl UnitProblem {
    /// The largest feasible α at `w`, times `(1 − margin)`, and ε_pp there (floats),
    /// or `None` where no α > 0 is feasible.
    fn at(&mut self, log10_w: Real, margin: Real) -> Option<(Real, Real, Real)> {
        self.evaluations += 1;
        let w = 10.0_f64.powf(log10_w);
        let beta = w / 4.0;
        let [ew, ed, vw, vd, peak] = unit_norms(w);
        let (d, v0) = (self.delta, self.start);
        // The slopes in α: ω N_ew + v₀ S_ed and ω N_vw + v₀ (exactly N_ew and N_vw
        // at v₀ = 0, so a design from rest is the same bits as without v₀).
        let (ew, vw) = (ew + v0 * peak, vw + v0);
        // ε_pp < ε̄:   (ω N_ew + v₀ S_ed) α + Δ N_ed < 2(μ−Δ)/w;
        // sup W < v̄:  (ω N_vw + v₀) α + Δ N_vd < (μ+Δ)/2.
        // Each condition keeps a relative slack of `margin` at α → 0 too, so that a
        // class at the edge of feasibility (μ = 3Δ) is infeasible, not lost to rounding.
        let (error_room, speed_room) = (2.0 * (1.0 - d) / w, 0.5 * (1.0 + d));
        let by_error = ((1.0 - margin) * error_room - d * ed) / ew;
        let by_speed = ((1.0 - margin) * speed_room - d * vd) / vw;
        let alpha = by_error.min(by_speed);
        if !(alpha.is_finite() && alpha > 0.0) {
            return None;
        }
        // ε_pp = (ω N_ew + v₀ S_ed)/α + Δ N_ed/α².
        let eps = ew / alpha + d * ed / (alpha * alpha);
        eps.is_finite()
            .then_some((alpha, alpha * alpha * beta, eps))
    }

    fn objective(&mut self, log10_w: Real) -> Real {
        let margin = self.margin;
        self.at(log10_w, margin)
            .map_or(Real::INFINITY, |(_, _, e)| e)
    }
}

/// The four L1 norms `[∫|h_ew|, ∫|h_ed|, ∫|h_vw|, ∫|h_vd|]` and `sup|h_ed|` at
/// α = 1, β = w/4, in floats: the closed forms of [`impulse_norms`](crate::impulse_norms), for the search only
/// (the result is checked with the enclosures). Domain: finite `w > 0`.
fn unit_norms(w: Real) -> [Real; 5] {
    let sigma = 0.5;
    let dc = 4.0 / w; // α/β = 1/β at α = 1
    if w <= 1.0 {
        // Real roots −σ(1 ± u): T = (1 − u) atanh(u)/u, sup|h_ed| = e^{−T}/(σ(1+u)).
        let u = (1.0 - w).sqrt();
        let ratio = if u < 1e-4 {
            1.0 + u * u / 3.0
        } else {
            u.atanh() / u
        };
        let peak = (-(1.0 - u) * ratio).exp() / (sigma * (1.0 + u));
        [dc, dc, 1.0, 2.0 * peak, peak]
    } else {
        // Complex roots −σ ± iν, x = ν/σ: lobes decay by q = e^{−π/x}.
        let x = (w - 1.0).sqrt();
        let ratio = if x < 1e-4 {
            1.0 - x * x / 3.0
        } else {
            x.atan() / x
        };
        let pi_over_x = std::f64::consts::PI / x;
        let q = (-pi_over_x).exp();
        let one_minus_q = -(-pi_over_x).exp_m1();
        let root_w = w.sqrt();
        let ew = dc * (1.0 + root_w * (ratio - pi_over_x).exp() / one_minus_q);
        let swing = (1.0 + q) / one_minus_q;
        let peak = (-ratio).exp() / (sigma * root_w);
        [ew, swing * dc, swing, 2.0 * peak / one_minus_q, peak]
    }
}

/// The largest v₀/ω the design accepts: far beyond any physical start (the gains
/// scale as α ∝ ω/v₀ and ε_pp as v₀²/μ there), and short of where the unit
/// problem's floats lose their meaning.
const MAX_START_RATIO: Real = 1e6;

/// The gains (α, β) minimising ε_pp of the peak certificate subject to
/// `sup W < v̄` and `ε_pp < ε̄`, for vehicles whose initial speed ‖q̇(0)‖ is at
/// most `initial_speed` = v₀ (m/s; 0 at rest).
/// See the module docs for the closed form in α and why the search is global.
///
/// The class carries no v₀ (a [`VehicleClass`] is what the gains are designed
/// for, the start is a hypothesis of the team or scenario), so it is an argument.
/// Every v₀ has a design where v₀ = 0 has one: smaller gains raise v̄ past any start
/// and the conditions' slack at α → 0 does not depend on v₀, so
/// [`NoDesign::Infeasible`] means, at any v₀, roughly μ ≤ 3Δ.
///
/// Returns [`NoDesign::Infeasible`] when no gains satisfy both conditions,
/// [`NoDesign::OutOfRange`] outside the numeric range the Prop. 3 optimiser
/// supports or naming `initial_speed` when v₀ is negative, not finite, or above
/// 10⁶ ω, and [`NoDesign::SolverFailure`] if the interval check cannot certify the
/// optimum even well inside the feasible region (not seen). The returned analysis
/// is of `class` itself at the mapped gains; its ε_pp is in m.
pub fn optimise_peak(
    class: &VehicleClass,
    opts: &DesignOptions,
    initial_speed: Real,
) -> Result<PeakDesign, NoDesign> {
    if let Some(no) = range_error(class) {
        return Err(no);
    }
    let p = class.params();
    let (mu, omega) = (p.accel_bound, class.virtual_speed_bound());
    let v0 = initial_speed;
    if !(v0.is_finite() && v0 >= 0.0 && v0 / omega <= MAX_START_RATIO) {
        return Err(NoDesign::OutOfRange {
            field: "initial_speed".to_owned(),
            value: Shown(v0).to_string(),
            reason: format!(
                "the initial-speed bound v₀ = {} m/s must be finite, zero (at rest) or \
                 positive, and at most 10⁶ ω = 10⁶ (v^d + ρ) = {} m/s",
                Shown(v0),
                Shown(omega * MAX_START_RATIO)
            ),
        });
    }
    let mut unit = UnitProblem {
        delta: p.disturbance_bound / mu,
        start: v0 / omega,
        margin: opts.margin,
        evaluations: 0,
    };
    let step = (SCAN_TO - SCAN_FROM) / Real::from(SCAN_STEPS);
    let (mut best_x, mut best_f) = (SCAN_FROM, Real::INFINITY);
    for k in 0..=SCAN_STEPS {
        let x = SCAN_FROM + step * Real::from(k);
        let f = unit.objective(x);
        if f < best_f {
            (best_x, best_f) = (x, f);
        }
    }
    if !best_f.is_finite() {
        return Err(NoDesign::Infeasible {
            reason: format!(
                "no gains satisfy the peak certificate's conditions sup ‖q̇‖ < v̄ and \
                 ε_pp < ε̄ (they need μ > 3Δ, roughly, at every initial speed v₀); here \
                 μ = {} and Δ = {} m/s²",
                Shown(mu),
                Shown(p.disturbance_bound)
            ),
        });
    }
    // Golden section on [best − step, best + step].
    let ratio = 0.5 * (5.0_f64.sqrt() - 1.0);
    let (mut a, mut b) = (best_x - step, best_x + step);
    let mut c = b - ratio * (b - a);
    let mut d = a + ratio * (b - a);
    let (mut fc, mut fd) = (unit.objective(c), unit.objective(d));
    for _ in 0..GOLDEN_STEPS {
        if fc < fd {
            (b, d, fd) = (d, c, fc);
            c = b - ratio * (b - a);
            fc = unit.objective(c);
        } else {
            (a, c, fc) = (c, d, fd);
            d = a + ratio * (b - a);
            fd = unit.objective(d);
        }
    }
    for (x, f) in [(c, fc), (d, fd)] {
        if f < best_f {
            (best_x, best_f) = (x, f);
        }
    }
    // Map back and check with intervals, stepping inside by a growing margin.
    let s = mu / omega;
    let mut margin = opts.margin;
    let mut last = String::new();
    for _ in 0..8 {
        if let Some((alpha_u, beta_u, _)) = unit.at(best_x, margin) {
            let (alpha, beta) = (s * alpha_u, s * s * beta_u);
            match analyse_peak(class, alpha, beta, v0) {
                Ok(analysis) if analysis.verdict.is_certified() => {
                    return Ok(PeakDesign {
                        analysis,
                        damping_ratio: 10.0_f64.powf(best_x),
                        evaluations: unit.evaluations,
                    });
                }
                Ok(analysis) => last = analysis.verdict.reason().unwrap_or("").to_owned(),
                Err(e) => last = e.to_string(),
            }
        }
        margin = (margin * 10.0).min(0.5);
    }
    Err(NoDesign::SolverFailure {
        reason: format!(
            "the peak-optimal gains were not certified by the interval check even {} \
             (relative) inside the feasible region: {last}",
            directed(margin, 3, Rounding::Up)
        ),
    })
}

#[cfg(test)]
mod tests;
