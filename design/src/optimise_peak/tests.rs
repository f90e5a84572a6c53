use proptest::prelude::*;

use super::*;
use crate::impulse::impulse_norms;
use crate::params::ClassParams;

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
    optimise_peak(c, &opts(), 0.0).expect("a peak design")
}

/// The peak-optimal design for starts no faster than `v0` (m/s).
fn moving(c: &VehicleClass, v0: Real) -> PeakDesign {
    optimise_peak(c, &opts(), v0).expect("a peak design")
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
            optimise_peak(&class(1.0, delta, 0.0, 1.0), &opts(), 0.0),
            Err(NoDesign::Infeasible { .. })
        ));
    }
}

#[test]
fn out_of_range_classes_are_refused() {
    assert!(matches!(
        optimise_peak(&class(1e250, 0.0, 0.0, 1.0), &opts(), 0.0),
        Err(NoDesign::OutOfRange { .. })
    ));
}

#[test]
fn scan_is_not_beaten_by_a_finer_wider_grid() {
    for delta in [0.0, 0.1, 0.3] {
        let d = best(&class(1.0, delta, 0.0, 1.0));
        let mut unit = UnitProblem {
            delta,
            start: 0.0,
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
            n.error_per_initial_speed,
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

#[test]
fn at_rest_the_design_is_the_one_before_initial_speeds_bit_for_bit() {
    // (α, β, ε_pp) bits and evaluations of `optimise_peak` as it was before it took
    // v₀ into account (commit b15ca80), for four classes (μ, Δ, v^d, ρ).
    // (μ, Δ, v^d, ρ) and (α, β, ε_pp) bits with the evaluation count.
    type Pinned = ((Real, Real, Real, Real), (u64, u64, u64, u32));
    let before: [Pinned; 4] = [
        (
            (12.5, 0.0, 0.0, 0.5),
            (
                0x4024a21a33bb9f8a,
                0x404e527ee1095922,
                0x3fba621c1a5bd0a3,
                114,
            ),
        ),
        (
            (1.0, 0.1, 0.2, 0.8),
            (
                0x3fd35eb463531005,
                0x3fa6e800fb1b7bda,
                0x40241de3233444dd,
                114,
            ),
        ),
        (
            (3.0, 0.9, 0.0, 1.0),
            (
                0x3fc28f0e0492aca1,
                0x3f7b404e17cd1d12,
                0x4063ba413d62a68f,
                114,
            ),
        ),
        (
            (7.0, 1.0, 0.5, 0.3),
            (
                0x4001acfdf5ac73e6,
                0x4001af9dbba89e90,
                0x3ff5b649f94fc41f,
                114,
            ),
        ),
    ];
    for ((mu, delta, vd, rho), (alpha, beta, eps, evaluations)) in before {
        let c = class(mu, delta, vd, rho);
        for d in [best(&c), moving(&c, 0.0)] {
            let a = &d.analysis;
            assert_eq!(
                (a.alpha.to_bits(), a.beta.to_bits(), a.epsilon_pp.to_bits()),
                (alpha, beta, eps),
                "μ = {mu}, Δ = {delta}"
            );
            assert_eq!((d.evaluations, a.initial_speed), (evaluations, 0.0));
        }
    }
}

#[test]
fn moving_rotorcraft_matches_an_independent_integration() {
    // The paper's 2 kg rotorcraft (μ = 12.5 m/s², Δ = 0, ω = ρ = 0.5 m/s) starting
    // at up to 0.1 m/s. Independently (`independent_check.py` beside this file, no
    // closed forms): the impulse responses integrated with exact steps e^{A dt}
    // (dt = 0.004 s at α = 1, time-scaled), their norms by the trapezoid rule, and
    // a brute-force grid over
    // w ∈ [1.5, 4.5] (301 points) and α ∈ [5, 15] (20001 points) with both
    // conditions checked directly: ε_pp* ≤ 0.1171239 m at α ≈ 9.024, w ≈ 2.62
    // (and 0.1030619 m from rest, at α ≈ 10.31, w ≈ 2.28). The grid's best lies
    // above the optimum, within its resolution (about 1e-4 relative).
    let c = class(12.5, 0.0, 0.0, 0.5);
    for (v0, grid_eps, grid_alpha, grid_w) in
        [(0.0, 0.1030619, 10.31, 2.28), (0.1, 0.1171239, 9.024, 2.62)]
    {
        let d = moving(&c, v0);
        let a = &d.analysis;
        assert!(a.verdict.is_certified());
        assert_eq!(a.initial_speed, v0);
        assert!(
            a.epsilon_pp <= grid_eps * (1.0 + 1e-5) && a.epsilon_pp >= grid_eps * (1.0 - 1e-3),
            "v₀ = {v0}: ε_pp* = {} vs the grid's {grid_eps}",
            a.epsilon_pp
        );
        assert!((a.alpha / grid_alpha - 1.0).abs() < 0.01, "α = {}", a.alpha);
        assert!(
            (d.damping_ratio / grid_w - 1.0).abs() < 0.02,
            "w = {}",
            d.damping_ratio
        );
    }
    // The design from rest sits on the edge ε_pp = ε̄: a moving start leaves it
    // uncertified, the design for v₀ is certified there.
    let rest = best(&c).analysis;
    let at_v0 = analyse_peak(&c, rest.alpha, rest.beta, 0.1).unwrap();
    assert!(!at_v0.verdict.is_certified());
}

/// The best certified ε_pp on a grid of (α, β), analysed with [`analyse_peak`]
/// at v₀ (nothing of the search): log10 α over `alphas` and log10 w over [−2, 3].
fn grid_best(c: &VehicleClass, v0: Real, alphas: (Real, Real), n: u32) -> Real {
    let mut top = Real::INFINITY;
    for i in 0..=n {
        let alpha = 10.0_f64.powf(alphas.0 + (alphas.1 - alphas.0) * Real::from(i) / Real::from(n));
        for j in 0..=n {
            let w = 10.0_f64.powf(-2.0 + 5.0 * Real::from(j) / Real::from(n));
            let a = analyse_peak(c, alpha, w * alpha * alpha / 4.0, v0).expect("valid gains");
            if a.verdict.is_certified() {
                top = top.min(a.epsilon_pp);
            }
        }
    }
    top
}

#[test]
fn a_dense_grid_finds_no_better_certified_gains_for_a_moving_start() {
    for (delta, v0) in [(0.0, 0.2), (0.0, 3.0), (0.1, 1.0), (0.25, 0.5)] {
        // μ = 1, ω = 1: gains of order one; the grid spans four decades of α.
        let c = class(1.0, delta, 0.3, 0.7);
        let d = moving(&c, v0).analysis;
        assert!(d.verdict.is_certified());
        let grid = grid_best(&c, v0, (-3.0, 1.0), 400);
        // No grid point beats the optimum (beyond its margin), and the grid comes
        // close to it: the optimum is a real point of the certified set.
        assert!(
            grid >= d.epsilon_pp * (1.0 - 1e-5),
            "Δ = {delta}, v₀ = {v0}: {grid} < {}",
            d.epsilon_pp
        );
        assert!(
            grid <= d.epsilon_pp * 1.03,
            "Δ = {delta}, v₀ = {v0}: {grid} ≫ {}",
            d.epsilon_pp
        );
    }
}

#[test]
fn the_scan_is_not_beaten_by_a_finer_wider_grid_for_a_moving_start() {
    for (delta, start) in [(0.0, 0.3), (0.1, 2.0), (0.3, 10.0)] {
        let d = moving(&class(1.0, delta, 0.0, 1.0), start);
        let mut unit = UnitProblem {
            delta,
            start,
            margin: 1e-6,
            evaluations: 0,
        };
        for k in 0..=6000 {
            let x = -4.0 + 10.0 * Real::from(k) / 6000.0;
            let f = unit.objective(x);
            assert!(
                f >= d.analysis.epsilon_pp * (1.0 - 1e-9),
                "Δ = {delta}, v₀ = {start}, log10 w = {x}: {f} < {}",
                d.analysis.epsilon_pp
            );
        }
    }
}

#[test]
fn epsilon_pp_grows_with_the_initial_speed() {
    for delta in [0.0, 0.2] {
        let c = class(1.0, delta, 0.0, 1.0);
        let mut last = best(&c).analysis;
        for v0 in [1e-3, 0.01, 0.1, 0.3, 1.0, 3.0, 10.0] {
            let d = moving(&c, v0).analysis;
            assert!(d.verdict.is_certified(), "v₀ = {v0}: {d:?}");
            assert!(
                d.epsilon_pp > last.epsilon_pp,
                "v₀ = {v0}: {d:?} vs {last:?}"
            );
            // The start hypothesis holds with room: sup ‖q̇‖ ≥ v₀ stays below v̄.
            assert!(v0 < d.speed_peak && d.speed_peak < d.speed_bound);
            // The design for the slower start is not certified for this one (it is
            // on the edge), while this one covers every slower start.
            let slower = analyse_peak(&c, last.alpha, last.beta, v0).unwrap();
            assert!(!slower.verdict.is_certified(), "v₀ = {v0}");
            let covers = analyse_peak(&c, d.alpha, d.beta, last.initial_speed).unwrap();
            assert!(covers.verdict.is_certified() && covers.epsilon_pp <= d.epsilon_pp);
            last = d;
        }
        // For v₀ ≫ ω the gains fall as 1/v₀ and ε_pp* grows as v₀².
        let (a, b) = (moving(&c, 1e3).analysis, moving(&c, 1e4).analysis);
        let rel = |x: Real, y: Real| (x / y - 1.0).abs();
        assert!(
            rel(b.epsilon_pp / a.epsilon_pp, 100.0) < 0.01,
            "{} {}",
            a.epsilon_pp,
            b.epsilon_pp
        );
        assert!(rel(a.alpha / b.alpha, 10.0) < 0.01);
    }
}

#[test]
fn optimum_obeys_the_scaling_laws_with_a_moving_start() {
    let rel = |x: Real, y: Real| ((x - y) / y).abs();
    for (delta, v0) in [(0.0, 0.4), (0.1, 1.0), (0.25, 0.05)] {
        let base = moving(&class(1.0, delta, 0.3, 0.7), v0).analysis;
        // (μ, Δ) → k(μ, Δ), v₀ unchanged: (α, β) → (kα, k²β), ε_pp → ε_pp/k.
        let k = 7.3;
        let scaled = moving(&class(k, k * delta, 0.3, 0.7), v0).analysis;
        assert!(rel(scaled.epsilon_pp, base.epsilon_pp / k) < 1e-9);
        assert!(rel(scaled.alpha, k * base.alpha) < 1e-9);
        assert!(rel(scaled.beta, k * k * base.beta) < 1e-9);
        // ω → cω and v₀ → cv₀ (v₀ is a speed): (α, β) → (α/c, β/c²), ε_pp → c² ε_pp.
        let cc = 3.0;
        let fast = moving(&class(1.0, delta, 0.9, 2.1), cc * v0).analysis;
        assert!(rel(fast.epsilon_pp, cc * cc * base.epsilon_pp) < 1e-9);
        assert!(rel(fast.alpha, base.alpha / cc) < 1e-9);
        assert!(rel(fast.beta, base.beta / (cc * cc)) < 1e-9);
        // With ω alone scaled (v₀ kept), the law does not hold: v₀ matters.
        let only_omega = moving(&class(1.0, delta, 0.9, 2.1), v0).analysis;
        assert!(only_omega.epsilon_pp < cc * cc * base.epsilon_pp * (1.0 - 1e-3));
    }
}

#[test]
fn the_infeasible_edge_does_not_move_with_the_initial_speed() {
    // μ ≤ 3Δ (roughly) has no design at any v₀; just inside, every v₀ has one.
    for v0 in [0.0, 0.1, 10.0] {
        for delta in [1.0 / 3.0 + 1e-9, 0.5] {
            match optimise_peak(&class(1.0, delta, 0.0, 1.0), &opts(), v0) {
                Err(NoDesign::Infeasible { reason }) => {
                    assert!(reason.contains("3Δ"), "{reason}");
                }
                other => panic!("Δ = {delta}, v₀ = {v0}: {other:?}"),
            }
        }
        let inside = moving(&class(1.0, 0.33, 0.0, 1.0), v0).analysis;
        assert!(inside.verdict.is_certified(), "v₀ = {v0}");
        assert!(inside.initial_speed < inside.speed_bound);
    }
}

#[test]
fn bad_initial_speeds_are_refused_naming_the_field() {
    // ω = 1 m/s here, so 10⁶ ω = 10⁶ m/s is the largest v₀ accepted.
    let c = class(1.0, 0.0, 0.0, 1.0);
    for v0 in [-1e-9, -1.0, Real::NAN, Real::INFINITY, 1.1e6] {
        match optimise_peak(&c, &opts(), v0) {
            Err(NoDesign::OutOfRange { field, reason, .. }) => {
                assert_eq!(field, "initial_speed");
                assert!(reason.contains("v₀"), "{reason}");
            }
            other => panic!("v₀ = {v0}: {other:?}"),
        }
    }
    assert!(moving(&c, 1e6).analysis.verdict.is_certified());
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// No gains certified for a moving start beat the design for it (beyond its
    /// margin).
    #[test]
    fn random_gains_certified_for_a_moving_start_never_beat_its_design(
        delta in 0.0..0.3_f64,
        v0 in 0.0..3.0_f64,
        log_alpha in -2.0..1.0_f64,
        log_w in -2.0..3.0_f64,
    ) {
        let c = class(1.0, delta, 0.2, 0.8);
        let d = moving(&c, v0).analysis;
        let alpha = 10.0_f64.powf(log_alpha);
        let beta = 10.0_f64.powf(log_w) * alpha * alpha / 4.0;
        let a = analyse_peak(&c, alpha, beta, v0).expect("valid gains");
        if a.verdict.is_certified() {
            prop_assert!(a.epsilon_pp >= d.epsilon_pp * (1.0 - 1e-5), "{a:?} beats {d:?}");
        }
    }
}
