use proptest::prelude::*;

use super::*;
use crate::params::ClassParams;
use crate::peak::impulse_norms;

fn class(mu: Real, delta: Real, vd: Real, rho: Real) -> VehicleClass {
    VehicleClass::new(
        ClassParams {
            accel_bound: mu,
            disturbance_bound: delta,
            desired_speed_bound: vd,
            planner_speed: rho,
            sigma: 1.0,
            gamma: 0.05,
        },
        "",
    )
    .expect("valid class")
}

fn opts() -> DesignOptions {
    DesignOptions::default()
}

fn best(c: &VehicleClass) -> PeakDesign {
    optimise_peak(c, &opts()).expect("a peak design")
}

#[test]
fn paper_rotorcraft_is_far_below_prop3() {
    // The paper's 2 kg rotorcraft: μ = 25/2, Δ = 0, v^d = 0, ρ = 0.5.
    let c = class(12.5, 0.0, 0.0, 0.5);
    let d = best(&c);
    let a = &d.analysis;
    assert!(a.verdict.is_certified());
    assert!(a.epsilon_pp >= a.reversal_limit);
    // Prop. 3's ε* ≈ 0.488 m.
    assert!(a.epsilon_pp < 0.2, "ε_pp* = {}", a.epsilon_pp);
    assert!(d.evaluations < 200);
}

#[test]
fn optimum_obeys_the_scaling_laws() {
    for delta in [0.0, 0.1, 0.25] {
        let base = best(&class(1.0, delta, 0.3, 0.7)).analysis;
        // (μ, Δ) → k(μ, Δ): (α, β) → (kα, k²β), ε_pp → ε_pp/k.
        let k = 7.3;
        let scaled = best(&class(k, k * delta, 0.3, 0.7)).analysis;
        let rel = |x: Real, y: Real| ((x - y) / y).abs();
        assert!(rel(scaled.epsilon_pp, base.epsilon_pp / k) < 1e-9);
        assert!(rel(scaled.alpha, k * base.alpha) < 1e-9);
        assert!(rel(scaled.beta, k * k * base.beta) < 1e-9);
        // ω → cω: (α, β) → (α/c, β/c²), ε_pp → c² ε_pp.
        let cc = 3.0;
        let fast = best(&class(1.0, delta, 0.9, 2.1)).analysis;
        assert!(rel(fast.epsilon_pp, cc * cc * base.epsilon_pp) < 1e-9);
        assert!(rel(fast.alpha, base.alpha / cc) < 1e-9);
    }
}

#[test]
fn optimum_is_at_least_the_reversal_limit_for_every_disturbance() {
    for delta in [0.0, 0.05, 0.1, 0.2, 0.3, 0.33] {
        let a = best(&class(1.0, delta, 0.0, 1.0)).analysis;
        assert!(a.verdict.is_certified());
        assert!(a.epsilon_pp >= a.reversal_limit, "Δ = {delta}: {a:?}");
        assert!(a.epsilon_pp < a.error_saturation && a.speed_peak < a.speed_bound);
    }
}

#[test]
fn no_design_when_mu_is_at_most_three_delta() {
    for delta in [1.0 / 3.0 + 1e-9, 0.5, 0.9] {
        assert!(matches!(
            optimise_peak(&class(1.0, delta, 0.0, 1.0), &opts()),
            Err(NoDesign::Infeasible { .. })
        ));
    }
}

#[test]
fn out_of_range_classes_are_refused() {
    assert!(matches!(
        optimise_peak(&class(1e250, 0.0, 0.0, 1.0), &opts()),
        Err(NoDesign::OutOfRange { .. })
    ));
}

#[test]
fn scan_is_not_beaten_by_a_finer_wider_grid() {
    for delta in [0.0, 0.1, 0.3] {
        let d = best(&class(1.0, delta, 0.0, 1.0));
        let mut unit = UnitProblem {
            delta,
            margin: 1e-6,
            evaluations: 0,
        };
        for k in 0..=6000 {
            let x = -4.0 + 10.0 * Real::from(k) / 6000.0;
            let f = unit.objective(x);
            assert!(
                f >= d.analysis.epsilon_pp * (1.0 - 1e-9),
                "Δ = {delta}, log10 w = {x}: {f} < {}",
                d.analysis.epsilon_pp
            );
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// The search's float norms lie in (or within rounding of) the enclosures.
    #[test]
    fn float_norms_lie_in_their_enclosures(log_w in -3.0..5.0_f64) {
        let w = 10.0_f64.powf(log_w);
        let n = impulse_norms(1.0, w / 4.0);
        let f = unit_norms(w);
        for (x, i) in f.iter().zip([
            n.error_per_speed,
            n.error_per_disturbance,
            n.speed_per_speed,
            n.speed_per_disturbance,
        ]) {
            let slack = 1e-12 * x.abs();
            prop_assert!(*x >= i.inf() - slack && *x <= i.sup() + slack, "w = {w}: {x} ∉ {i:?}");
        }
    }

    /// No certified gains beat the optimum (beyond its margin).
    #[test]
    fn random_feasible_gains_never_beat_the_optimum(
        delta in 0.0..0.3_f64,
        log_alpha in -2.0..1.0_f64,
        log_w in -2.0..3.0_f64,
    ) {
        let c = class(1.0, delta, 0.2, 0.8);
        let d = best(&c);
        let alpha = 10.0_f64.powf(log_alpha);
        let beta = 10.0_f64.powf(log_w) * alpha * alpha / 4.0;
        let a = analyse_peak(&c, alpha, beta, 0.0).expect("valid gains");
        if a.verdict.is_certified() {
            prop_assert!(a.epsilon_pp >= d.analysis.epsilon_pp * (1.0 - 1e-5),
                "{a:?} beats {:?}", d.analysis);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// Certified gains near the optimum do not beat it either.
    #[test]
    fn nearby_feasible_gains_never_beat_the_optimum(
        delta in 0.0..0.3_f64,
        da in -0.05..0.05_f64,
        db in -0.05..0.05_f64,
    ) {
        let c = class(1.0, delta, 0.2, 0.8);
        let d = best(&c).analysis;
        let a = analyse_peak(&c, d.alpha * da.exp(), d.beta * db.exp(), 0.0).expect("valid gains");
        if a.verdict.is_certified() {
            prop_assert!(a.epsilon_pp >= d.epsilon_pp * (1.0 - 1e-5), "{a:?} beats {d:?}");
        }
    }
}
