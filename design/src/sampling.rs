//! The sampled loop: the tracker (8) held for a control period `h`.
//!
//! Props. 1 and 3 are proofs about continuous-time control. A controller that
//! computes (8) at the ticks `t_k = k h` and holds it in between applies
//! `u(t_k) = u(t) + (u(t_k) − u(t))`, and the difference acts as extra disturbance.
//! Both saturations of (8) are 1-Lipschitz, so with `‖q̈‖ ≤ μ + Δ` and
//! `‖d/dt q̃‖ ≤ v̄ + ω` the held input is within
//!
//! `δ_h = h (α (μ + Δ) + β (v̄ + ω))`
//!
//! of the continuous one over the whole period. A loop whose gains and saturation
//! levels were designed for a disturbance bound `Δ_d ≥ Δ + δ_h` (with `v̄` the speed
//! bound of that design, `(μ + Δ_d)/(2α)`) is then covered by Props. 1 and 3: while
//! `‖q̇‖ ≤ v̄` the total disturbance stays below `Δ_d`, and Prop. 1 for `Δ_d` keeps
//! `‖q̇‖ ≤ v̄` (the first time it would fail, the bound held until then). [`covers_hold`]
//! decides this with outward rounding; [`optimise_sampled`] designs for it, a fixed
//! point in the gains.
//!
//! Where the planner holds a virtual agent at a point (the sim's Filippov
//! solutions), p jumps by at most the capture radius: not covered by the Lipschitz
//! argument, and negligible beside δ_h (see the sim crate).

use inari::Interval;
use serde::Serialize;

use crate::Real;
use crate::enclosure::point;
use crate::optimise::{Design, DesignOptions, NoDesign, optimise};
use crate::optimise_peak::{PeakDesign, optimise_peak};
use crate::params::VehicleClass;

/// The control period of a loop run at `rate` Hz, rounded up (s): `1/rate` is
/// rarely a binary64, and δ_h grows with h, so a hold check at this h covers the
/// loop at the exact rate.
pub fn control_period(rate: Real) -> Real {
    (point(1.0) / point(rate)).sup()
}

/// An outward-rounded enclosure of δ_h, m/s², for a loop whose gains and saturation
/// levels were designed for the disturbance bound `design_disturbance`, run by a
/// vehicle of `class` (its μ, its true Δ, its ω) with control period `h` (s).
fn enclose_hold_excess(
    class: &VehicleClass,
    design_disturbance: Real,
    (alpha, beta): (Real, Real),
    h: Real,
) -> Interval {
    let p = class.params();
    let (mu, delta) = (point(p.accel_bound), point(p.disturbance_bound));
    let omega = point(p.desired_speed_bound) + point(p.planner_speed);
    let (alpha, beta) = (point(alpha), point(beta));
    let v_bar = (mu + point(design_disturbance)) / (point(2.0) * alpha);
    point(h) * (alpha * (mu + delta) + beta * (v_bar + omega))
}

/// δ_h rounded up, m/s² (see the module docs).
pub fn hold_excess(
    class: &VehicleClass,
    design_disturbance: Real,
    gains: (Real, Real),
    h: Real,
) -> Real {
    enclose_hold_excess(class, design_disturbance, gains, h).sup()
}

/// Whether the hold of period `h` is covered, soundly: `Δ + δ_h ≤ Δ_d` with the
/// left side rounded up. `h = 0` (continuous control) is covered when `Δ ≤ Δ_d`.
pub fn covers_hold(
    class: &VehicleClass,
    design_disturbance: Real,
    gains: (Real, Real),
    h: Real,
) -> bool {
    let need = point(class.params().disturbance_bound)
        + enclose_hold_excess(class, design_disturbance, gains, h);
    need.sup() <= design_disturbance
}

/// An optimal design for the sampled loop: by default Prop. 3's ([`Design`]);
/// [`optimise_peak_sampled`] gives the peak certificate's ([`PeakDesign`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SampledDesign<D = Design> {
    /// The design for the disturbance bound `design_disturbance`: its gains, its
    /// saturation levels and its bound are the ones to use.
    pub design: D,
    /// Δ_d, the disturbance bound the gains were designed for, m/s²: the class's Δ
    /// plus at least δ_h.
    pub design_disturbance: Real,
    /// δ_h at the design, rounded up, m/s².
    pub hold_excess: Real,
    /// How many designs the fixed point took.
    pub iterations: u32,
}

/// How far above δ_h each iterate aims, relative: the fixed point of the inflated
/// map lies strictly inside the covered set, so the iteration ends.
const INFLATION: Real = 1e-3;

/// The most designs the fixed point may take (it contracts by about `h β/(2α)`
/// a step and takes 3 or 4 at 1 kHz).
const MAX_ITERATIONS: u32 = 60;

/// The gains minimising ε of (10) for the loop held over periods of `h` seconds:
/// designed for `Δ_d = Δ + (1 + 10⁻³) δ_h(Δ_d)`, found by fixed-point iteration from
/// Δ_d = Δ and accepted once [`covers_hold`] proves the hold covered. `h = 0` is
/// the continuous design. Fails where some iterate has no design (δ_h grows past
/// what (9) allows: the control rate is too slow for this class) or where the
/// iteration does not settle.
pub fn optimise_sampled(
    class: &VehicleClass,
    opts: &DesignOptions,
    h: Real,
) -> Result<SampledDesign, NoDesign> {
    held_fixed_point(
        class,
        h,
        |c| optimise(c, opts),
        |d| (d.analysis.gains.alpha, d.analysis.gains.beta),
    )
}

/// The gains minimising ε_pp of the peak certificate for the loop held over
/// periods of `h` seconds, for vehicles that start no faster than `initial_speed`
/// = v₀ (m/s; 0 at rest): the same fixed point as [`optimise_sampled`] around
/// [`optimise_peak`] at v₀ (each iterate's interval check is at v₀).
///
/// The module's argument carries over: while `‖q̇‖ ≤ v̄` the held input is within
/// δ_h of (8), so the held loop is the continuous one with a disturbance below
/// `Δ + δ_h ≤ Δ_d`, and the peak certificate for Δ_d keeps `‖q̇‖ ≤ sup W < v̄` (and
/// `‖q − p‖ ≤ ε_pp`) up to the first time either could fail, hence always.
pub fn optimise_peak_sampled(
    class: &VehicleClass,
    opts: &DesignOptions,
    h: Real,
    initial_speed: Real,
) -> Result<SampledDesign<PeakDesign>, NoDesign> {
    held_fixed_point(
        class,
        h,
        |c| optimise_peak(c, opts, initial_speed),
        |d| (d.analysis.alpha, d.analysis.beta),
    )
}

/// The fixed point `Δ_d = Δ + (1 + 10⁻³) δ_h(Δ_d)` around the optimiser `design`
/// of the class designed for Δ_d, whose gains `gains` reads.
fn held_fixed_point<D>(
    class: &VehicleClass,
    h: Real,
    design: impl Fn(&VehicleClass) -> Result<D, NoDesign>,
    gains: impl Fn(&D) -> (Real, Real),
) -> Result<SampledDesign<D>, NoDesign> {
    let base = class.params().disturbance_bound;
    let mut design_disturbance = base;
    for iterations in 1..=MAX_ITERATIONS {
        let designed = class
            .with_disturbance_bound(design_disturbance)
            .map_err(|_| too_slow(class, h, design_disturbance, "it is not below μ"))?;
        let found = design(&designed).map_err(|no| match no {
            NoDesign::Infeasible { reason } if iterations > 1 => {
                too_slow(class, h, design_disturbance, &reason)
            }
            other => other,
        })?;
        let g = gains(&found);
        let excess = hold_excess(class, design_disturbance, g, h);
        if covers_hold(class, design_disturbance, g, h) {
            return Ok(SampledDesign {
                design: found,
                design_disturbance,
                hold_excess: excess,
                iterations,
            });
        }
        design_disturbance = base + (1.0 + INFLATION) * excess;
    }
    Err(NoDesign::Infeasible {
        reason: format!(
            "the design for the control period h = {h} s did not settle in {MAX_ITERATIONS} \
             iterations (δ_h grows with the gains it buys): raise the control rate"
        ),
    })
}

/// The answer where the hold's excess leaves no design.
fn too_slow(class: &VehicleClass, h: Real, design_disturbance: Real, why: &str) -> NoDesign {
    NoDesign::Infeasible {
        reason: format!(
            "no gains cover the zero-order hold at h = {} s: holding (8) for a period adds \
             up to δ_h = h(α(μ+Δ) + β(v̄+ω)) to the disturbance, and the design for \
             Δ + δ_h = {} m/s² (μ = {} m/s²) fails: {why}. Raise the control rate",
            crate::printing::Shown(h),
            crate::directed(design_disturbance, 6, crate::Rounding::Up),
            crate::printing::Shown(class.params().accel_bound),
        ),
    }
}

/// Whether a loop with gains (α, β) and saturation levels designed for Δ_d covers
/// the zero-order hold of its control period.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct HoldCoverage {
    /// The control period, s.
    pub control_step: Real,
    /// Δ_d, the disturbance bound behind the gains and saturation levels, m/s².
    pub design_disturbance: Real,
    /// δ_h rounded up, m/s².
    pub hold_excess: Real,
    /// Whether `Δ + δ_h ≤ Δ_d` holds (soundly).
    pub covered: bool,
}

impl HoldCoverage {
    /// The coverage of a loop with gains `g` = (α, β) designed for
    /// `design_disturbance`, for `class` run at control period `h`.
    pub fn of(class: &VehicleClass, design_disturbance: Real, g: (Real, Real), h: Real) -> Self {
        Self {
            control_step: h,
            design_disturbance,
            hold_excess: hold_excess(class, design_disturbance, g, h),
            covered: covers_hold(class, design_disturbance, g, h),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rotorcraft() -> VehicleClass {
        VehicleClass::for_test(12.5, 0.0, 0.0, 0.5)
    }

    #[test]
    fn the_hold_excess_is_the_lipschitz_bound() {
        let c = rotorcraft();
        // δ_h = h (α μ + β ((μ + Δ_d)/(2α) + ω)) by hand, Δ = 0.
        let (a, b, h, dd) = (8.0, 12.0, 1e-3, 0.1);
        let by_hand = h * (a * 12.5 + b * ((12.5 + dd) / (2.0 * a) + 0.5));
        let got = hold_excess(&c, dd, (a, b), h);
        assert!(
            got >= by_hand && got <= by_hand * (1.0 + 1e-14),
            "{got} {by_hand}"
        );
        assert!(covers_hold(&c, by_hand * 1.001, (a, b), h));
        assert!(!covers_hold(&c, by_hand * 0.999, (a, b), h));
        // Continuous control is covered by the design for Δ itself.
        assert!(covers_hold(&c, 0.0, (a, b), 0.0));
    }

    #[test]
    fn the_sampled_design_covers_its_hold_and_tends_to_the_continuous_one() {
        let c = rotorcraft();
        let opts = DesignOptions::default();
        let continuous = optimise(&c, &opts).expect("a design");
        let mut last = 0.0;
        for rate in [1e5, 1e4, 1e3, 200.0] {
            let h = 1.0 / rate;
            let s = optimise_sampled(&c, &opts, h).expect("a design");
            let g = (s.design.analysis.gains.alpha, s.design.analysis.gains.beta);
            // Re-derived here: Δ + δ_h at the returned gains, against Δ_d.
            let a = g.0;
            let delta_h = h * (a * 12.5 + g.1 * ((12.5 + s.design_disturbance) / (2.0 * a) + 0.5));
            assert!(delta_h <= s.design_disturbance, "{rate} Hz");
            assert!(s.design.analysis.verdict.is_certified());
            // A slower loop pays for its hold with a larger ε.
            assert!(s.design.analysis.epsilon > continuous.analysis.epsilon);
            assert!(s.design.analysis.epsilon > last, "{rate} Hz");
            last = s.design.analysis.epsilon;
        }
        let fast = optimise_sampled(&c, &opts, 1e-7).expect("a design");
        let rel = fast.design.analysis.epsilon / continuous.analysis.epsilon - 1.0;
        assert!(rel > 0.0 && rel < 1e-4, "{rel}");
    }

    #[test]
    fn the_peak_sampled_design_covers_its_hold_and_tends_to_the_continuous_one() {
        let c = rotorcraft();
        let opts = DesignOptions::default();
        let continuous = crate::optimise_peak(&c, &opts, 0.0)
            .expect("a design")
            .analysis;
        let mut last = continuous.epsilon_pp;
        for rate in [1e5, 1e4, 1e3, 200.0] {
            let h = 1.0 / rate;
            let s = optimise_peak_sampled(&c, &opts, h, 0.0).expect("a design");
            let a = &s.design.analysis;
            // Re-derived here: Δ + δ_h at the returned gains, against Δ_d, and the
            // certificate is of the class designed for Δ_d (its levels use it).
            let delta_h = h
                * (a.alpha * 12.5
                    + a.beta * ((12.5 + s.design_disturbance) / (2.0 * a.alpha) + 0.5));
            assert!(delta_h <= s.design_disturbance, "{rate} Hz");
            assert!(a.verdict.is_certified());
            let levels = crate::saturation_levels(12.5, s.design_disturbance, a.alpha, a.beta);
            assert_eq!(a.speed_bound, levels.speed_bound);
            // A slower loop pays for its hold with a larger ε_pp, and at every rate
            // the peak certificate stays well below Prop. 3's design for the hold.
            assert!(a.epsilon_pp > last, "{rate} Hz");
            last = a.epsilon_pp;
            let prop3 = optimise_sampled(&c, &opts, h).expect("a design");
            assert!(a.epsilon_pp < 0.5 * prop3.design.analysis.epsilon);
        }
        let fast = optimise_peak_sampled(&c, &opts, 1e-7, 0.0).expect("a design");
        let rel = fast.design.analysis.epsilon_pp / continuous.epsilon_pp - 1.0;
        assert!(rel > 0.0 && rel < 1e-4, "{rel}");
    }

    #[test]
    fn the_peak_sampled_design_for_a_moving_start_is_certified_at_it() {
        let (c, opts, h) = (rotorcraft(), DesignOptions::default(), 1e-3);
        let rest = optimise_peak_sampled(&c, &opts, h, 0.0).expect("a design");
        let moving = optimise_peak_sampled(&c, &opts, h, 0.1).expect("a design");
        let a = &moving.design.analysis;
        assert_eq!(a.initial_speed, 0.1);
        assert!(a.verdict.is_certified());
        assert!(covers_hold(
            &c,
            moving.design_disturbance,
            (a.alpha, a.beta),
            h
        ));
        // The certificate is of the class designed for Δ_d, at v₀, re-derived here.
        let designed = c.with_disturbance_bound(moving.design_disturbance).unwrap();
        let again = crate::analyse_peak(&designed, a.alpha, a.beta, 0.1).unwrap();
        assert!(again.verdict.is_certified());
        assert_eq!(again.epsilon_pp, a.epsilon_pp);
        // The design from rest is not certified for the moving start; this one costs more.
        let r = &rest.design.analysis;
        let rest_designed = c.with_disturbance_bound(rest.design_disturbance).unwrap();
        let at_v0 = crate::analyse_peak(&rest_designed, r.alpha, r.beta, 0.1).unwrap();
        assert!(!at_v0.verdict.is_certified());
        assert!(a.epsilon_pp > r.epsilon_pp);
    }

    #[test]
    fn too_slow_a_loop_has_no_design() {
        let no = optimise_sampled(&rotorcraft(), &DesignOptions::default(), 0.5).unwrap_err();
        assert!(no.reason().contains("zero-order hold"), "{}", no.reason());
    }
}
