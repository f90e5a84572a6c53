//! Inverse design: the fastest planner a sensing radius allows, and the least
//! acceleration bound that buys a guarantee.
//!
//! Both are monotone one-dimensional searches around the optimal design of the
//! bound chosen ([`DesignOptions::bound`]): Prop. 3's ε* ([`optimise`]), the peak
//! certificate's ε_pp* ([`optimise_peak`](crate::optimise_peak)), or, with [`Bound::Best`], the smaller
//! certified of ε and ε_pp at Prop. 3's optimal gains, the rule `tether design`
//! uses. Each grows with ρ (indeed `∝ (v^d + ρ)²`, the ω scaling law that both
//! certificates obey exactly) and shrinks as μ grows, so the set of certified
//! values is an interval and bisection finds its end. The value returned is the
//! certified end of the final bracket, so it always comes with a certified design.
//!
//! Each search starts from one design and the scaling laws: where the first value
//! tried does not fit, `ε* ∝ ω²` (for ρ) and `ε*` falling at least as fast as `1/μ`
//! (for μ) put the first certified value near the limit in one step. Only a proof
//! ends a search with "no value fits" ((9) infeasible, or the ω² law at ρ → 0): a
//! solver failure or a class outside the supported numeric range is passed on as
//! such, never read as "does not fit".
//!
//! # A moving start
//!
//! For vehicles that start no faster than v₀ > 0 ([`max_planner_speed`],
//! [`min_accel_bound`]) every value tried is designed for v₀
//! ([`bounded_design`]). The ω² law is then not exact (v₀ scales like ω, and
//! is fixed), so the search for ρ brackets the certified verdict at v₀ instead,
//! capped by the search from rest (the `moving` module's docs); the search for μ
//! used its law only for a first value, and is the same search on the verdict at
//! v₀. At v₀ = 0 both are the searches from rest, bit for bit.

use serde::Serialize;

use crate::Real;
use crate::bound::{Bound, TrackingBound};
use crate::decision::{ClassRequest, GainObjective, decide_class};
use crate::enclosure::point;
use crate::optimise::{Design, DesignOptions, NoDesign, VALUE_RANGE};
use crate::params::{Variant, VehicleClass};
use crate::peak::PeakAnalysis;
use crate::printing::{Rounding, Shown, directed};
use crate::team::{LEAST_BAND, least_sensing_radius};

mod moving;

pub use moving::max_planner_speed;
use moving::{check_initial_speed, moving_note};

/// An optimal design under a [`Bound`], and the bound on ‖q − p‖ it certifies.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BoundedDesign {
    /// Prop. 3's optimal design (absent with [`Bound::Peak`], whose gains are the
    /// peak certificate's).
    pub design: Option<Design>,
    /// The peak certificate at the gains used, for the initial-speed bound v₀ designed
    /// for (0 from rest): the peak-optimal design's with [`Bound::Peak`], at Prop. 3's
    /// optimal gains with [`Bound::Best`] (absent with [`Bound::Prop3`], or where the
    /// gains leave its domain).
    pub peak: Option<PeakAnalysis>,
    /// The smallest certified bound the [`Bound`] admits, and which certificate
    /// proved it.
    pub tracking_bound: TrackingBound,
}

impl BoundedDesign {
    /// The gains (α, β) used, 1/s and 1/s².
    pub fn gains(&self) -> (Real, Real) {
        match (&self.design, &self.peak) {
            (Some(d), _) => (d.analysis.gains.alpha, d.analysis.gains.beta),
            (None, Some(p)) => (p.alpha, p.beta),
            (None, None) => unreachable!("a bounded design has gains"),
        }
    }
}

/// The certified optimal design of `class` under `opts.bound` for vehicles whose
/// initial speed ‖q̇(0)‖ is at most `initial_speed` = v₀ (m/s), for continuous-time
/// control: the class decision ([`decide_class`]) of the optimal gains, certified.
///
/// Prop. 3 holds only for starts with `‖q̇(0)‖ ≤ v̄` (Prop. 1): where v₀ exceeds v̄
/// of its optimal gains and no other certificate the bound admits holds, the answer
/// is [`NoDesign::OutOfRange`] naming `initial_speed`. An optimal design that its
/// own certificates do not certify is a [`NoDesign::SolverFailure`]. Errors
/// otherwise as the optimisers'.
pub fn bounded_design(
    class: &VehicleClass,
    opts: &DesignOptions,
    initial_speed: Real,
) -> Result<BoundedDesign, NoDesign> {
    if opts.bound != Bound::Peak && !(initial_speed.is_finite() && initial_speed >= 0.0) {
        return Err(NoDesign::OutOfRange {
            field: "initial_speed".to_owned(),
            value: Shown(initial_speed).to_string(),
            reason: "the initial-speed bound v₀ (m/s) must be finite, zero (at rest) or \
                     positive"
                .to_owned(),
        });
    }
    let request = ClassRequest {
        initial_speed,
        ..ClassRequest::optimal(*class, opts.bound)
    };
    let decision = decide_class(&request, opts);
    if let Some(no) = decision.no_design {
        return Err(no);
    }
    let analysis = decision
        .analysis
        .as_ref()
        .expect("a decision with a design has gains");
    let Some(tracking_bound) = decision.tracking_bound else {
        let v_bar = analysis.speed_bound;
        if opts.bound != Bound::Peak && analysis.verdict.is_certified() && initial_speed > v_bar {
            return Err(NoDesign::OutOfRange {
                field: "initial_speed".to_owned(),
                value: Shown(initial_speed).to_string(),
                reason: format!(
                    "Prop. 1 needs ‖q̇(0)‖ ≤ v̄, and Prop. 3's optimal gains have v̄ = {} m/s, \
                     below v₀ = {} m/s: design with the peak certificate alone (bound peak), \
                     which designs for v₀",
                    Shown(v_bar),
                    Shown(initial_speed)
                ),
            });
        }
        return Err(NoDesign::SolverFailure {
            reason: format!(
                "the optimal design is not certified: {}",
                decision.verdict.reason().unwrap_or("")
            ),
        });
    };
    let by_prop3 = decision.objective == Some(GainObjective::Prop3);
    Ok(BoundedDesign {
        design: decision.prop3_design.filter(|_| by_prop3),
        peak: decision.peak.filter(|_| opts.bound != Bound::Prop3),
        tracking_bound,
    })
}

/// The result of an inverse search.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct InverseResult {
    /// The certified value found (ρ in m/s, or μ in m/s²).
    pub value: Real,
    /// The first uncertified value beyond it: the true limit lies in between. When
    /// the search reached its cap, or the edge of the supported numeric range, still
    /// certified, the far end is the cap's side of the range: `+∞` for ρ (every ρ up
    /// to 2^40 m/s fits), `0` for μ (every μ down to 2^-40 m/s² fits), so the value
    /// is a bound on the limit, not its estimate.
    pub limit_bracket: (Real, Real),
    /// The optimal design at `value`, under the bound searched.
    #[serde(flatten)]
    pub design: BoundedDesign,
    /// R − (r + k·ε*) at `value`, m (positive, rounded down), ε* the design's
    /// tracking bound.
    pub sensing_margin: Real,
}

/// Relative width at which the bisections stop.
const RELATIVE_TOLERANCE: Real = 1e-9;

/// Where the growing searches stop: ρ above this, μ below its inverse.
const CAP: Real = 1e12;

/// A ratio μ/ω (1/s) inside the supported range (1e-100 to 1e100), for first values.
const INSIDE_SCALE: Real = 1e99;

/// Whether `x` lies in the range of μ and ω that the design supports.
fn supported(x: Real) -> bool {
    x >= VALUE_RANGE.0 && x <= VALUE_RANGE.1
}

/// How many steps a search may take from the scaling laws' estimate to a first
/// certified value (each a factor of 2; one is usual).
const ESTIMATE_STEPS: u32 = 60;

/// A certified design and the margin `R − (r + k ε*)` it leaves, m.
type Fit = (BoundedDesign, Real);

/// The certified optimal design of `class` under the bound, or `None` where no
/// gains are certified (a proof). Solver failures, uncertified designs and classes
/// out of range are errors.
///
/// For starts `‖q̇(0)‖ ≤ v₀` (`initial_speed`, m/s): under [`Bound::Prop3`] and
/// [`Bound::Best`] a v₀ above v̄ of Prop. 3's optimal gains certifies nothing there
/// (Prop. 1), which is "does not fit" too; under [`Bound::Peak`] a v₀ out of the
/// design's range stays an error.
fn design_of(
    class: &VehicleClass,
    opts: &DesignOptions,
    initial_speed: Real,
) -> Result<Option<BoundedDesign>, NoDesign> {
    match bounded_design(class, opts, initial_speed) {
        Ok(d) => Ok(Some(d)),
        Err(NoDesign::Infeasible { .. }) => Ok(None),
        Err(NoDesign::OutOfRange { field, .. })
            if field == "initial_speed" && opts.bound != Bound::Peak && initial_speed > 0.0 =>
        {
            Ok(None)
        }
        Err(other) => Err(other),
    }
}

/// The radii of a search.
#[derive(Clone, Copy)]
struct Radii {
    safety: Real,
    sensing: Real,
    variant: Variant,
}

impl Radii {
    /// R minus the least sensing radius at ε* rounded down, when positive: then R
    /// is certified.
    fn margin(&self, design: &BoundedDesign) -> Option<Real> {
        self.margin_of(design.tracking_bound.epsilon)
    }

    /// R minus the least sensing radius ([`least_sensing_radius`]: r + kε and the
    /// barrier's band) rounded down, when positive, for a bound ε (m).
    fn margin_of(&self, epsilon: Real) -> Option<Real> {
        let need = least_sensing_radius(self.safety, self.variant, epsilon);
        let margin = (point(self.sensing) - point(need.sup())).inf();
        (margin > 0.0).then_some(margin)
    }

    fn fit(&self, design: Option<BoundedDesign>) -> Option<Fit> {
        let design = design?;
        let margin = self.margin(&design)?;
        Some((design, margin))
    }

    /// The ε* a design must stay below, m: R = (1 + κ)(r + k_p ε) + 2ε solved for
    /// ε (a float estimate; the searches decide_class on [`Self::margin_of`]).
    fn budget(&self) -> Real {
        let grow = 1.0 + LEAST_BAND;
        (self.sensing - grow * self.safety) / (grow * self.variant.avoidance_inflation() + 2.0)
    }
}

/// Bisects between a certified value `good` (with its fit) and an uncertified
/// `bad` to relative width [`RELATIVE_TOLERANCE`], and returns the certified end with
/// its design and the bracket `(lower, upper)`.
fn bisect(
    at: impl Fn(Real) -> Result<Option<Fit>, NoDesign>,
    mut good: Real,
    mut good_fit: Fit,
    mut bad: Real,
) -> Result<InverseResult, NoDesign> {
    while (bad - good).abs() > RELATIVE_TOLERANCE * bad.abs().max(good.abs()) {
        let mid = 0.5 * (good + bad);
        match at(mid)? {
            Some(fit) => (good, good_fit) = (mid, fit),
            None => bad = mid,
        }
    }
    let (design, sensing_margin) = good_fit;
    Ok(InverseResult {
        value: good,
        limit_bracket: (good.min(bad), good.max(bad)),
        design,
        sensing_margin,
    })
}

/// The result of a search that reached its cap with `value` still certified: the
/// limit lies beyond, towards `beyond`.
fn capped(value: Real, (design, sensing_margin): Fit, beyond: Real) -> InverseResult {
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
                "need 0 < r < R, finite; got r = {} m, R = {} m",
                Shown(safety_radius),
                Shown(sensing_radius)
            ),
        })
    }
}

/// An out-of-range error at a value the search chose (not one the user gave).
fn answer_out_of_range(what: &str, field: &str, value: Real, no: NoDesign) -> NoDesign {
    match no {
        NoDesign::OutOfRange { reason, .. } => NoDesign::OutOfRange {
            field: field.to_owned(),
            value: Shown(value).to_string(),
            reason: format!("{what}, about {}, lies {reason}", Shown(value)),
        },
        other => other,
    }
}

/// Steps from the scaling laws' `estimate` by factors of 2 (`grow` up or down)
/// to the first value that fits.
fn first_fit(
    at: &impl Fn(Real) -> Result<Option<Fit>, NoDesign>,
    estimate: Real,
    grow: bool,
    what: &str,
    field: &str,
) -> Result<Option<(Real, Fit)>, NoDesign> {
    let mut x = estimate;
    for _ in 0..ESTIMATE_STEPS {
        match at(x) {
            Ok(Some(fit)) => return Ok(Some((x, fit))),
            Ok(None) => x = if grow { 2.0 * x } else { 0.5 * x },
            Err(no) => return Err(answer_out_of_range(what, field, x, no)),
        }
    }
    Ok(None)
}

/// The largest planner speed ρ for which the optimal design of `class` (its own ρ
/// is ignored) certifies the sensing radius R: `R > r + 4ε*` (communicated) or
/// `R > r + 5ε*` (sensed), for vehicles that start at rest; the moving start's
/// [`max_planner_speed`] begins here.
pub(crate) fn max_planner_speed_from_rest(
    class: &VehicleClass,
    safety_radius: Real,
    sensing_radius: Real,
    variant: Variant,
    opts: &DesignOptions,
) -> Result<InverseResult, NoDesign> {
    check_radii(safety_radius, sensing_radius)?;
    let radii = Radii {
        safety: safety_radius,
        sensing: sensing_radius,
        variant,
    };
    let with_rho = |rho: Real| {
        class
            .with_planner_speed(rho)
            .map_err(|e| NoDesign::SolverFailure {
                reason: format!("the search left the valid planner speeds: {e}"),
            })
    };
    let at = |rho: Real| Ok(radii.fit(design_of(&with_rho(rho)?, opts, 0.0)?));
    // The first value: ρ = 1, or nearer μ where μ/ω would leave the supported range
    // at ρ = 1. Infeasibility of (9) there holds for every ρ.
    let (mu, vd) = (class.accel_bound(), class.params().desired_speed_bound);
    let start = match mu / (vd + 1.0) {
        s if s > INSIDE_SCALE => mu / INSIDE_SCALE,
        s if s < 1.0 / INSIDE_SCALE && mu * INSIDE_SCALE > vd => mu * INSIDE_SCALE - vd,
        _ => 1.0,
    };
    // (Where that leaves the supported values, μ itself is out of range: say so.)
    let start = if supported(start) { start } else { 1.0 };
    let first = bounded_design(&with_rho(start)?, opts, 0.0)?;
    let (mut lo, mut lo_fit) = match radii.margin(&first) {
        Some(m) => (start, (first, m)),
        None => {
            // ε*(ω) = ε*(ω₁)(ω/ω₁)² with ω = v^d + ρ: the largest ω that fits.
            let omega1 = vd + start;
            let eps1 = first.tracking_bound.epsilon;
            let omega = omega1 * (radii.budget() / eps1).sqrt();
            let eps_at_vd = eps1 * (vd / omega1) * (vd / omega1);
            if vd > 0.0 && eps_at_vd >= radii.budget() {
                let least = least_sensing_radius(safety_radius, variant, eps_at_vd);
                return Err(NoDesign::Infeasible {
                    reason: format!(
                        "no planner speed ρ > 0 certifies R = {} m: ε* grows as ω² with \
                         ω = v^d + ρ, and as ρ → 0 it tends to the ε* of ω = v^d = {} m/s, \
                         about {} m, which needs R above about {} m: raise R or μ",
                        Shown(sensing_radius),
                        Shown(vd),
                        directed(eps_at_vd, 4, Rounding::Up),
                        directed(least.sup(), 4, Rounding::Up),
                    ),
                });
            }
            let what = "the largest planner speed that certifies R";
            let estimate = (omega - vd) * (1.0 - 1e-6);
            if estimate.is_nan() || estimate <= 0.0 {
                return Err(NoDesign::OutOfRange {
                    field: "planner_speed".to_owned(),
                    value: Shown(estimate).to_string(),
                    reason: format!(
                        "{what} is too small for binary64 to resolve (beside v^d = {} m/s, \
                         or at all): outside the supported numeric range",
                        Shown(vd)
                    ),
                });
            }
            match first_fit(&at, estimate, false, what, "planner_speed")? {
                Some(found) => found,
                None => {
                    return Err(NoDesign::SolverFailure {
                        reason: format!(
                            "no planner speed down to {} m/s fits, against the ω² law \
                             (which puts the limit near {} m/s)",
                            Shown(estimate * 0.5f64.powi(ESTIMATE_STEPS as i32)),
                            Shown(estimate)
                        ),
                    });
                }
            }
        }
    };
    // An uncertified upper end: double ρ until it no longer fits.
    let mut hi = lo * 2.0;
    loop {
        match at(hi) {
            Ok(Some(fit)) => {
                (lo, lo_fit) = (hi, fit);
                hi *= 2.0;
                if hi > CAP {
                    return Ok(capped(lo, lo_fit, Real::INFINITY));
                }
            }
            Ok(None) => break,
            // The supported range ends before the limit: every value searched fits.
            Err(NoDesign::OutOfRange { .. }) => return Ok(capped(lo, lo_fit, Real::INFINITY)),
            Err(no) => return Err(no),
        }
    }
    bisect(at, lo, lo_fit, hi)
}

/// The smallest acceleration bound μ for which the optimal design of `class` (its
/// own μ is ignored; Δ, v^d and ρ are kept) certifies the sensing radius R for
/// vehicles whose initial speed ‖q̇(0)‖ is at most `initial_speed` = v₀ (m/s; 0 at
/// rest): every value tried is
/// designed by [`bounded_design`] at v₀, so under [`Bound::Peak`] with the
/// peak-optimal gains for v₀.
///
/// No scaling law in v₀ is used: the laws only choose the first value tried, and the
/// search then brackets the certified verdict at v₀, both ends evaluated. Under
/// [`Bound::Peak`] the certified set is an interval `[μ*, ∞)` (at fixed gains ε_pp
/// does not depend on μ, and the conditions' levels v̄, ε̄ grow with μ); under
/// [`Bound::Prop3`] and [`Bound::Best`] a v₀ above v̄ of Prop. 3's optimal gains
/// does not fit (with Δ = 0, v̄ does not depend on μ, so then no μ fits).
///
/// Errors as [`max_planner_speed`]'s, plus [`NoDesign::OutOfRange`] naming
/// `initial_speed` where v₀ is negative or not finite.
pub fn min_accel_bound(
    class: &VehicleClass,
    safety_radius: Real,
    sensing_radius: Real,
    variant: Variant,
    opts: &DesignOptions,
    initial_speed: Real,
) -> Result<InverseResult, NoDesign> {
    check_radii(safety_radius, sensing_radius)?;
    check_initial_speed(initial_speed)?;
    let v0 = initial_speed;
    let radii = Radii {
        safety: safety_radius,
        sensing: sensing_radius,
        variant,
    };
    let delta = class.disturbance_bound();
    // μ ≤ Δ is not a class at all, and has no design: "does not fit".
    let at = |mu: Real| match class.with_accel_bound(mu) {
        Ok(c) => Ok(radii.fit(design_of(&c, opts, v0)?)),
        Err(_) => Ok(None),
    };
    // The first value: μ = max(4Δ, 1), where (9) is feasible, or nearer ω where
    // μ/ω would leave the supported range there.
    let omega = class.virtual_speed_bound();
    let usual = (4.0 * delta).max(1.0);
    let start = match usual / omega {
        s if s > INSIDE_SCALE => (4.0 * delta).max(omega * INSIDE_SCALE),
        s if s < 1.0 / INSIDE_SCALE => omega / INSIDE_SCALE,
        _ => usual,
    };
    // (Where that leaves the supported values, ω itself is out of range: say so.)
    let start = if supported(start) { start } else { usual };
    let start_class = class
        .with_accel_bound(start)
        .map_err(|e| NoDesign::Infeasible {
            reason: e.to_string(),
        })?;
    let Some(from_rest) = design_of(&start_class, opts, 0.0)? else {
        return Err(NoDesign::Infeasible {
            reason: format!("no design at μ = {} m/s² = max(4Δ, 1)", Shown(start)),
        });
    };
    // From rest the design at `start` exists; for a moving start it may not (v₀ above
    // Prop. 3's v̄), and the estimate then starts from the design from rest.
    let moving = if v0 > 0.0 {
        design_of(&start_class, opts, v0)?
    } else {
        None
    };
    let fits_first = match &moving {
        Some(d) => radii.margin(d),
        None if v0 > 0.0 => None,
        None => radii.margin(&from_rest),
    };
    let first = moving.unwrap_or(from_rest);
    let (mut hi, mut hi_fit) = match fits_first {
        Some(m) => (start, (first, m)),
        None => {
            // ε*(μ) = (ω²/μ) f(Δ/μ) with f increasing, so above `start` ε* falls at
            // least as fast as 1/μ: μ = start·ε*(start)/budget fits, up to rounding.
            let estimate = start * (first.tracking_bound.epsilon / radii.budget()) * (1.0 + 1e-6);
            let what = "the least acceleration bound that certifies R";
            match first_fit(&at, estimate, true, what, "accel_bound")? {
                Some(found) => found,
                None => {
                    return Err(NoDesign::Infeasible {
                        reason: format!(
                            "no acceleration bound up to {} m/s² certifies R = {} m{}",
                            Shown(estimate * 2f64.powi(ESTIMATE_STEPS as i32)),
                            Shown(sensing_radius),
                            moving_note(opts.bound, v0)
                        ),
                    });
                }
            }
        }
    };
    // An uncertified lower end: halve towards 3Δ (below which nothing is feasible).
    let floor = 3.0 * delta;
    let mut lo = floor + 0.5 * (hi - floor);
    loop {
        match at(lo) {
            Ok(Some(fit)) => {
                (hi, hi_fit) = (lo, fit);
                lo = floor + 0.5 * (lo - floor);
                if lo < 1.0 / CAP {
                    return Ok(capped(hi, hi_fit, 0.0));
                }
            }
            Ok(None) => break,
            Err(NoDesign::OutOfRange { .. }) => return Ok(capped(hi, hi_fit, 0.0)),
            Err(no) => return Err(no),
        }
    }
    bisect(at, hi, hi_fit, lo)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bound::EpsilonSource;
    use crate::optimise::optimise;
    use crate::peak::{analyse_peak, analyse_peak_sharp};

    /// The least sensing radius of the communicated variant, restated from the
    /// method chapter rather than taken from the rule: (1 + κ)(r + 2ε) + 2ε.
    pub(super) fn least(r: Real, eps: Real) -> Real {
        (1.0 + LEAST_BAND) * (r + 2.0 * eps) + 2.0 * eps
    }

    /// The largest ε that R admits under [`least`].
    pub(super) fn budget(big_r: Real, r: Real) -> Real {
        (big_r - (1.0 + LEAST_BAND) * r) / (2.0 * (1.0 + LEAST_BAND) + 2.0)
    }

    fn class(mu: Real, delta: Real, vd: Real, rho: Real) -> VehicleClass {
        VehicleClass::for_test(mu, delta, vd, rho)
    }

    #[test]
    fn a_class_out_of_range_is_an_error_not_a_proof() {
        // The audit: ρ = 1e-300 gave "no acceleration bound up to 1e12 certifies R",
        // and μ = 1e300 "no planner speed ρ > 0 ... (or a larger μ)": each read
        // solver failures as "does not fit".
        let opts = DesignOptions::default();
        let v = Variant::Communicated;
        match min_accel_bound(&class(1.0, 0.0, 0.0, 1e-300), 0.3, 1.0, v, &opts, 0.0) {
            Err(NoDesign::OutOfRange { field, .. }) => assert_eq!(field, "planner_speed"),
            other => panic!("{other:?}"),
        }
        match max_planner_speed(&class(1e300, 0.0, 0.0, 1.0), 0.3, 1.0, v, &opts, 0.0) {
            Err(NoDesign::OutOfRange { field, .. }) => assert_eq!(field, "accel_bound"),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn limits_beyond_the_old_search_floors_are_found_by_the_scaling_laws() {
        // ε* = ε*(1)·ω²: at μ = 1e-30 the largest ρ for R = 1 m is about 1e-16 m/s,
        // below the 1e-12 m/s where the search used to stop and claim "no ρ > 0".
        let opts = DesignOptions::default();
        let (r, big_r, v) = (0.3, 1.0, Variant::Communicated);
        let unit = optimise(&class(1e-30, 0.0, 0.0, 1.0), &opts).unwrap();
        let law = (budget(big_r, r) / unit.analysis.epsilon).sqrt();
        let rho = max_planner_speed(&class(1e-30, 0.0, 0.0, 1.0), r, big_r, v, &opts, 0.0).unwrap();
        assert_eq!(rho.design.tracking_bound.certificate, EpsilonSource::Prop3);
        assert!((rho.value / law - 1.0).abs() < 1e-6, "{} {law}", rho.value);
        let (lo, hi) = rho.limit_bracket;
        assert!(lo == rho.value && hi > lo && hi - lo < 1e-8 * hi);
        // ρ = 1e5 m/s needs μ ≈ 1.4e12 m/s², above the old 1e12 cap.
        let mu = min_accel_bound(&class(1.0, 0.0, 0.0, 1e5), r, big_r, v, &opts, 0.0).unwrap();
        let at_one = optimise(&class(1.0, 0.0, 0.0, 1e5), &opts).unwrap();
        let law = at_one.analysis.epsilon / budget(big_r, r);
        assert!(
            mu.value > 1e12 && (mu.value / law - 1.0).abs() < 1e-6,
            "{}",
            mu.value
        );
        // μ = 1e-150 is supported, though μ/ω at ρ = 1 is not: the search starts
        // where it is, and finds ρ ≈ 1e-76 m/s.
        let tiny = class(1e-150, 0.0, 0.0, 1.0);
        let unit = optimise(&class(1e-150, 0.0, 0.0, 1e-75), &opts).unwrap();
        let law = 1e-75 * (budget(big_r, r) / unit.analysis.epsilon).sqrt();
        let rho = max_planner_speed(&tiny, r, big_r, v, &opts, 0.0).unwrap();
        assert!((rho.value / law - 1.0).abs() < 1e-6, "{} {law}", rho.value);
        // A desired speed that alone needs more than R: no ρ, said with the law.
        let no = max_planner_speed(&class(1.0, 0.0, 5.0, 1.0), r, 0.31, v, &opts, 0.0).unwrap_err();
        assert!(matches!(no, NoDesign::Infeasible { .. }));
        assert!(no.reason().contains("ω = v^d"), "{}", no.reason());
    }

    #[test]
    fn a_bounded_design_for_a_moving_start_uses_the_peak_design_for_it() {
        let rotorcraft = class(12.5, 0.0, 0.0, 0.5);
        let v0 = 0.1;
        // Under `peak`: the peak-optimal design for v₀, certified at v₀.
        let d = bounded_design(&rotorcraft, &with(Bound::Peak), v0).unwrap();
        let p = d.peak.as_ref().unwrap();
        assert_eq!(p.initial_speed, v0);
        assert!(p.verdict.is_certified());
        let rest = bounded_design(&rotorcraft, &with(Bound::Peak), 0.0).unwrap();
        assert!(d.tracking_bound.epsilon > rest.tracking_bound.epsilon);
        // Its bound is the sharp moving-start one at the gains (never above the sum
        // of the suprema the design minimises).
        let sharp = analyse_peak_sharp(&rotorcraft, p.alpha, p.beta, v0).unwrap();
        let summed = analyse_peak(&rotorcraft, p.alpha, p.beta, v0).unwrap();
        assert_eq!(sharp.epsilon_pp, d.tracking_bound.epsilon);
        assert!(sharp.epsilon_pp <= summed.epsilon_pp);
        // At v₀ = 0 it is the design from rest.
        assert_eq!(
            bounded_design(&rotorcraft, &with(Bound::Peak), 0.0).unwrap(),
            rest
        );
        // Under `best`: the better certified of the two designs, for v₀.
        let best = bounded_design(&rotorcraft, &with(Bound::Best), v0).unwrap();
        let prop3 = bounded_design(&rotorcraft, &with(Bound::Prop3), v0).unwrap();
        assert_eq!(best.peak.as_ref().unwrap().initial_speed, v0);
        assert!(best.tracking_bound.epsilon <= d.tracking_bound.epsilon);
        assert!(best.tracking_bound.epsilon <= prop3.tracking_bound.epsilon);
        // Past Prop. 3's v̄, Prop. 3 does not apply: an error naming the field under
        // `prop3`; `best` and `peak` take the peak design for v₀.
        let v_bar = prop3.design.as_ref().unwrap().analysis.speed_bound;
        match bounded_design(&rotorcraft, &with(Bound::Prop3), 1.5 * v_bar) {
            Err(NoDesign::OutOfRange { field, .. }) => assert_eq!(field, "initial_speed"),
            other => panic!("{other:?}"),
        }
        for bound in [Bound::Peak, Bound::Best] {
            let fast = bounded_design(&rotorcraft, &with(bound), 1.5 * v_bar).unwrap();
            assert!(fast.peak.unwrap().verdict.is_certified());
            assert_ne!(fast.tracking_bound.certificate, EpsilonSource::Prop3);
        }
    }

    fn with(bound: Bound) -> DesignOptions {
        DesignOptions {
            bound,
            ..DesignOptions::default()
        }
    }

    #[test]
    fn each_bound_searches_its_own_certificate() {
        // The paper's 2 kg rotorcraft (μ = 12.5 m/s², ρ = 0.5 m/s), r = 0.3 m, R = 1 m.
        let (r, big_r, v) = (0.3, 1.0, Variant::Communicated);
        let rotorcraft = class(12.5, 0.0, 0.0, 0.5);
        let mut rho = Vec::new();
        for bound in [Bound::Prop3, Bound::Peak, Bound::Best] {
            let opts = with(bound);
            let found = max_planner_speed(&rotorcraft, r, big_r, v, &opts, 0.0).unwrap();
            // The bound at the value found fits R (r + 4ε and the least band below R),
            // and it is the one the bound's own design gives there.
            let at = bounded_design(
                &rotorcraft.with_planner_speed(found.value).unwrap(),
                &opts,
                0.0,
            )
            .unwrap();
            assert_eq!(at.tracking_bound, found.design.tracking_bound);
            let eps = found.design.tracking_bound.epsilon;
            assert!(least(r, eps) < big_r && found.sensing_margin > 0.0);
            // The ω² law from one independent design at ρ = 1 (v^d = 0, so ω = ρ).
            let unit = bounded_design(&rotorcraft.with_planner_speed(1.0).unwrap(), &opts, 0.0)
                .unwrap()
                .tracking_bound
                .epsilon;
            let law = (budget(big_r, r) / unit).sqrt();
            assert!(
                (found.value / law - 1.0).abs() < 1e-6,
                "{bound:?}: {} {law}",
                found.value
            );
            // And past the bracket's far end the bound's design no longer fits.
            let beyond = rotorcraft.with_planner_speed(found.limit_bracket.1 * (1.0 + 1e-6));
            let past = bounded_design(&beyond.unwrap(), &opts, 0.0).unwrap();
            assert!(least(r, past.tracking_bound.epsilon) >= big_r * (1.0 - 1e-9));
            rho.push(found.value);
        }
        // The peak certificate's optimum is the smallest bound, so the fastest planner;
        // best takes the better certified design, the same one.
        assert!(rho[1] > rho[0] && rho[2] == rho[1], "{rho:?}");
        assert_eq!(
            max_planner_speed(&rotorcraft, r, big_r, v, &with(Bound::Peak), 0.0)
                .unwrap()
                .design
                .tracking_bound
                .certificate,
            EpsilonSource::Peak
        );
    }

    #[test]
    fn the_least_acceleration_under_the_peak_certificate_fits_and_a_smaller_does_not() {
        let (r, big_r, v) = (0.3, 0.6, Variant::Communicated);
        let c = class(12.5, 1.0, 0.2, 0.5);
        let opts = with(Bound::Peak);
        let mu = min_accel_bound(&c, r, big_r, v, &opts, 0.0).unwrap();
        assert_eq!(mu.design.tracking_bound.certificate, EpsilonSource::Peak);
        assert!(mu.design.design.is_none());
        let fits = |m: Real| {
            let d = bounded_design(&c.with_accel_bound(m).unwrap(), &opts, 0.0).unwrap();
            least(r, d.tracking_bound.epsilon) < big_r
        };
        assert!(fits(mu.value));
        // The bracket's lower end is the last value that did not fit.
        assert!(mu.limit_bracket.0 < mu.value && !fits(mu.limit_bracket.0));
        // Prop. 3 needs more acceleration for the same radii.
        let prop3 = min_accel_bound(&c, r, big_r, v, &with(Bound::Prop3), 0.0).unwrap();
        assert!(prop3.value > mu.value, "{} {}", prop3.value, mu.value);
    }
}
