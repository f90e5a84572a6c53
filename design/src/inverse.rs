//! Inverse design: the fastest planner a sensing radius allows, and the least
//! acceleration bound that buys a guarantee.
//!
//! Both are monotone one-dimensional searches around [`optimise`]: ε* grows with ρ
//! (indeed `ε* ∝ (v^d + ρ)²`) and shrinks as μ grows, so the set of certified
//! values is an interval and bisection finds its end. The value returned is the
//! certified end of the final bracket, so it always comes with a certified design.

use serde::Serialize;

use crate::Real;
use crate::enclosure::point;
use crate::optimise::{Design, DesignOptions, NoDesign, optimise};
use crate::params::{Variant, VehicleClass};

/// The result of an inverse search.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct InverseResult {
    /// The certified value found (ρ in m/s, or μ in m/s²).
    pub value: Real,
    /// The first uncertified value beyond it: the true limit lies in between. When
    /// the search reached its cap still certified, the far end is the cap's side of
    /// the range: `+∞` for ρ (every ρ up to 2^40 m/s fits), `0` for μ (every μ down
    /// to 2^-40 m/s² fits), so the value is a bound on the limit, not its estimate.
    pub limit_bracket: (Real, Real),
    /// The optimal design at `value`.
    pub design: Design,
    /// R − (r + k·ε*) at `value`, m (positive).
    pub sensing_margin: Real,
}

/// Relative width at which the bisections stop.
const RELATIVE_TOLERANCE: Real = 1e-9;

/// Whether `class` has an optimal design with `r + k ε* < R` (soundly), and the design.
fn fits(
    class: &VehicleClass,
    safety_radius: Real,
    sensing_radius: Real,
    variant: Variant,
    opts: &DesignOptions,
) -> Option<(Design, Real)> {
    let design = optimise(class, opts).ok()?;
    if !design.analysis.verdict.is_certified() {
        return None;
    }
    let need = (point(safety_radius)
        + point(variant.sensing_inflation()) * point(design.analysis.epsilon))
    .sup();
    (need < sensing_radius).then_some((design, sensing_radius - need))
}

/// Bisects between a certified value `good` (with its fit) and an uncertified
/// `bad` to relative width [`RELATIVE_TOLERANCE`], and returns the certified end with
/// its design and the bracket `(lower, upper)`.
fn bisect(
    at: impl Fn(Real) -> Option<(Design, Real)>,
    mut good: Real,
    mut good_fit: (Design, Real),
    mut bad: Real,
) -> InverseResult {
    while (bad - good).abs() > RELATIVE_TOLERANCE * bad.abs().max(good.abs()) {
        let mid = 0.5 * (good + bad);
        match at(mid) {
            Some(fit) => (good, good_fit) = (mid, fit),
            None => bad = mid,
        }
    }
    let (design, sensing_margin) = good_fit;
    InverseResult {
        value: good,
        limit_bracket: (good.min(bad), good.max(bad)),
        design,
        sensing_margin,
    }
}

/// The result of a search that reached its cap with `value` still certified: the
/// limit lies beyond, towards `beyond`.
fn capped(value: Real, fit: Option<(Design, Real)>, beyond: Real) -> InverseResult {
    let (design, sensing_margin) = fit.expect("the capped end fits");
    InverseResult {
        value,
        limit_bracket: (value.min(beyond), value.max(beyond)),
        design,
        sensing_margin,
    }
}

fn check_radii(safety_radius: Real, sensing_radius: Real) -> Result<(), NoDesign> {
    if safety_radius > 0.0 && sensing_radius > safety_radius && sensing_radius.is_finite() {
        Ok(())
    } else {
        Err(NoDesign::Infeasible {
            reason: format!(
                "need 0 < r < R, finite; got r = {safety_radius} m, R = {sensing_radius} m"
            ),
        })
    }
}

/// The largest planner speed ρ for which the optimal design of `class` (its own ρ
/// is ignored) certifies the sensing radius R: `R > r + 4ε*` (communicated) or
/// `R > r + 5ε*` (sensed).
pub fn max_planner_speed(
    class: &VehicleClass,
    safety_radius: Real,
    sensing_radius: Real,
    variant: Variant,
    opts: &DesignOptions,
) -> Result<InverseResult, NoDesign> {
    check_radii(safety_radius, sensing_radius)?;
    let at = |rho: Real| {
        let c = class.with_planner_speed(rho).ok()?;
        fits(&c, safety_radius, sensing_radius, variant, opts)
    };
    // A certified lower end: halve ρ until it fits.
    let mut lo = 1.0;
    let mut lo_fit = at(lo);
    while lo_fit.is_none() {
        lo *= 0.5;
        if lo < 1e-12 {
            return Err(NoDesign::Infeasible {
                reason: format!(
                    "no planner speed ρ > 0 certifies R = {sensing_radius} m: even as ρ → 0 \
                     the bound for v^d = {} m/s needs a larger R (or a larger μ)",
                    class.params().desired_speed_bound
                ),
            });
        }
        lo_fit = at(lo);
    }
    // An uncertified upper end: double ρ until it no longer fits.
    let mut hi = lo * 2.0;
    while let Some(fit) = at(hi) {
        (lo, lo_fit) = (hi, Some(fit));
        hi *= 2.0;
        if hi > 1e12 {
            return Ok(capped(lo, lo_fit, Real::INFINITY));
        }
    }
    Ok(bisect(at, lo, lo_fit.expect("lo always fits"), hi))
}

/// The smallest acceleration bound μ for which the optimal design of `class` (its
/// own μ is ignored; Δ, v^d and ρ are kept) certifies the sensing radius R.
pub fn min_accel_bound(
    class: &VehicleClass,
    safety_radius: Real,
    sensing_radius: Real,
    variant: Variant,
    opts: &DesignOptions,
) -> Result<InverseResult, NoDesign> {
    check_radii(safety_radius, sensing_radius)?;
    let delta = class.disturbance_bound();
    let at = |mu: Real| {
        let c = class.with_accel_bound(mu).ok()?;
        fits(&c, safety_radius, sensing_radius, variant, opts)
    };
    // A certified upper end: double μ until it fits.
    let mut hi = (4.0 * delta).max(1.0);
    let mut hi_fit = at(hi);
    while hi_fit.is_none() {
        hi *= 2.0;
        if hi > 1e12 {
            return Err(NoDesign::Infeasible {
                reason: format!(
                    "no acceleration bound up to 1e12 m/s² certifies R = {sensing_radius} m"
                ),
            });
        }
        hi_fit = at(hi);
    }
    // An uncertified lower end: halve towards 3Δ (below which nothing is feasible).
    let floor = 3.0 * delta;
    let mut lo = 0.5 * hi;
    while let Some(fit) = at(lo) {
        (hi, hi_fit) = (lo, Some(fit));
        lo = floor + 0.5 * (lo - floor);
        if lo < 1e-12 {
            return Ok(capped(hi, hi_fit, 0.0));
        }
    }
    Ok(bisect(at, hi, hi_fit.expect("hi always fits"), lo))
}
