//! Integration tests of the design crate against independent computations:
//! the proof's integrals by quadrature, a global grid search with a local polish,
//! the scaling laws, closed-loop simulation of the tracker, and bad input.

use std::path::Path;

use proptest::prelude::*;
use tether_design::{
    ClassParams, DesignOptions, Dimension, Gains, KktBackend, NoDesign, Team, TeamClass, Variant,
    VehicleClass, analyse, analyse_best_lambda, design_team, lambda_min, max_planner_speed,
    min_accel_bound, optimise,
};

fn class(mu: f64, delta: f64, vd: f64, rho: f64) -> VehicleClass {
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

// ---------------------------------------------------------------------------
// The oracle: Prop. 3 from the proof's own inequalities.
// ---------------------------------------------------------------------------

/// The proof's bound on ‖Φ‖ with the integral done by composite Simpson's rule:
/// `∫_0^δ e^{−αs}(β(v̄+ω)s + Δ) ds + e^{−αδ} v̄`, δ = λ/α.
fn phi_max_by_quadrature(mu: f64, delta: f64, omega: f64, g: Gains) -> f64 {
    let v_bar = (mu + delta) / (2.0 * g.alpha);
    let window = g.lambda / g.alpha;
    let f = |s: f64| (-g.alpha * s).exp() * (g.beta * (v_bar + omega) * s + delta);
    let n = 4000;
    let h = window / n as f64;
    let mut sum = f(0.0) + f(window);
    for k in 1..n {
        sum += if k % 2 == 1 { 4.0 } else { 2.0 } * f(k as f64 * h);
    }
    sum * h / 3.0 + (-g.lambda).exp() * v_bar
}

/// The same bound with each integral done by hand (not the expanded ψ of (9)).
fn phi_max_closed(mu: f64, delta: f64, omega: f64, g: Gains) -> f64 {
    let v_bar = (mu + delta) / (2.0 * g.alpha);
    let e = (-g.lambda).exp();
    g.beta * (v_bar + omega) * (1.0 - (g.lambda + 1.0) * e) / (g.alpha * g.alpha)
        + delta * (1.0 - e) / g.alpha
        + e * v_bar
}

/// ψ as the proof defines it: `dṼ/dt ≤ ‖q̃‖ (ω + ‖Φ‖ − ‖g‖ (1 − e^{−λ})/α)`, negative
/// exactly when `‖g‖ > α(ω + ‖Φ‖max)/(1 − e^{−λ})`.
fn psi_proof(mu: f64, delta: f64, omega: f64, g: Gains) -> f64 {
    g.alpha * (omega + phi_max_closed(mu, delta, omega, g)) / (1.0 - (-g.lambda).exp())
}

/// ε of (10) from the oracle's ψ, or ∞ where (9) with the margin fails.
fn eps_proof(mu: f64, delta: f64, omega: f64, margin: f64, g: Gains) -> f64 {
    let psi = psi_proof(mu, delta, omega, g);
    if psi > (1.0 - margin) * 0.5 * (mu - delta) {
        return f64::INFINITY;
    }
    let v_bar = (mu + delta) / (2.0 * g.alpha);
    (psi / g.beta).max((v_bar + omega) * g.lambda / g.alpha)
}

fn logspace(a: f64, b: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|k| (a.ln() + (b.ln() - a.ln()) * k as f64 / (n - 1) as f64).exp())
        .collect()
}

/// Golden-section minimisation of a unimodal `f` on `[a, b]`.
fn golden(f: impl Fn(f64) -> f64, mut a: f64, mut b: f64, iterations: usize) -> (f64, f64) {
    let r = 0.5 * (5f64.sqrt() - 1.0);
    let mut c = b - r * (b - a);
    let mut d = a + r * (b - a);
    let (mut fc, mut fd) = (f(c), f(d));
    for _ in 0..iterations {
        if fc <= fd {
            b = d;
            (d, fd) = (c, fc);
            c = b - r * (b - a);
            fc = f(c);
        } else {
            a = c;
            (c, fc) = (d, fd);
            d = a + r * (b - a);
            fd = f(d);
        }
    }
    if fc <= fd { (c, fc) } else { (d, fd) }
}

/// The largest β with (9) at (α, λ), by bisection on ln β (ψ increases with β).
fn beta_max(mu: f64, delta: f64, omega: f64, margin: f64, alpha: f64, lambda: f64) -> f64 {
    let ok = |ln_b: f64| {
        let g = Gains {
            alpha,
            beta: ln_b.exp(),
            lambda,
        };
        psi_proof(mu, delta, omega, g) <= (1.0 - margin) * 0.5 * (mu - delta)
    };
    let (mut lo, mut hi) = (-200.0, 200.0);
    if !ok(lo) {
        return 0.0;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if ok(mid) { lo = mid } else { hi = mid }
    }
    lo.exp()
}

/// The global optimum of ε by a dense grid over (α, β, λ), then a polish by nested
/// golden sections over (ln λ, ln α) with β on the boundary of (9) found by
/// bisection.
fn oracle_optimum(mu: f64, delta: f64, omega: f64, margin: f64) -> f64 {
    let (sa, sb) = (mu / omega, (mu / omega).powi(2));
    // (9) can only hold where Δ + α v̄ E/D < (μ−Δ)/2, i.e. beyond λ_min.
    let c_v = 0.5 * (mu + delta);
    let slack = (1.0 - margin) * 0.5 * (mu - delta) - delta;
    let lambda_min = (1.0 + c_v / slack).ln();
    let alphas = logspace(sa * 1e-8, sa * 1e2, 60);
    let betas = logspace(sb * 1e-18, sb * 1e2, 80);
    let lambdas: Vec<f64> = logspace(1e-3, 1e3, 60)
        .into_iter()
        .map(|s| lambda_min + s * lambda_min.max(1.0))
        .collect();
    let mut best = (f64::INFINITY, 0.0, 0.0);
    for &alpha in &alphas {
        for &beta in &betas {
            for &lambda in &lambdas {
                let e = eps_proof(
                    mu,
                    delta,
                    omega,
                    margin,
                    Gains {
                        alpha,
                        beta,
                        lambda,
                    },
                );
                if e < best.0 {
                    best = (e, alpha, lambda);
                }
            }
        }
    }
    assert!(best.0.is_finite(), "the grid found no feasible point");
    let inner = |ln_lambda: f64| {
        let lambda = ln_lambda.exp();
        let h = |ln_alpha: f64| {
            let alpha = ln_alpha.exp();
            let beta = beta_max(mu, delta, omega, margin, alpha, lambda);
            if beta == 0.0 {
                return f64::INFINITY;
            }
            eps_proof(
                mu,
                delta,
                omega,
                margin * (1.0 - 1e-9),
                Gains {
                    alpha,
                    beta,
                    lambda,
                },
            )
        };
        golden(h, best.1.ln() - 4.0, best.1.ln() + 4.0, 90).1
    };
    let k = lambdas.iter().position(|&l| l == best.2).unwrap();
    let (lo, hi) = (
        lambdas[k.saturating_sub(4)].ln(),
        lambdas[(k + 4).min(59)].ln(),
    );
    let (_, polished) = golden(inner, lo, hi, 60);
    polished.min(best.0)
}

/// How closely the optimiser and the oracle agree on ε*. Over 1,500 random classes
/// (and 1,500 across scales) the largest gap seen was 4e-12 (3e-13) relative.
/// Before α was polished, clarabel's tolerance left noise of a few 1e-8 in ε(λ),
/// and one class ended 1.3e-5 above the optimum (see
/// `optimiser_matches_global_search_where_the_solver_misled_it`).
const ORACLE_AGREEMENT: f64 = 1e-8;

fn assert_matches_oracle(mu: f64, delta: f64, vd: f64, rho: f64) {
    let opts = DesignOptions::default();
    let c = class(mu, delta, vd, rho);
    let design = optimise(&c, &opts).expect("a design exists");
    let a = &design.analysis;
    assert!(a.verdict.is_certified(), "{:?}", a.verdict);
    // The promise of `DesignOptions::margin`: ψ ≤ (1 − margin)(μ−Δ)/2. β is put on
    // that boundary in floating point and `a.psi` is the upper end of an interval
    // enclosure, so ψ may exceed it by rounding (a few ulps, 1e-15 relative): 1e-12
    // relative allows that and nothing more (the margin itself is 1e-6).
    let promised = (1.0 - opts.margin) * 0.5 * (mu - delta);
    assert!(
        a.psi <= promised * (1.0 + 1e-12),
        "(9) with margin: ψ = {} > (1 − margin)(μ−Δ)/2 = {promised}",
        a.psi
    );
    // The same with ψ from the proof's integrals (the oracle's own formula).
    let psi = psi_proof(mu, delta, vd + rho, a.gains);
    assert!(
        psi <= promised * (1.0 + 1e-12),
        "(9) with margin, oracle's ψ = {psi} > {promised}"
    );
    let oracle = oracle_optimum(mu, delta, vd + rho, opts.margin);
    let rel = (a.epsilon - oracle) / oracle;
    assert!(
        rel.abs() < ORACLE_AGREEMENT,
        "μ={mu} Δ={delta} v^d={vd} ρ={rho}: tether ε* = {} vs oracle {oracle} (rel {rel:e})",
        a.epsilon
    );
}

// ---------------------------------------------------------------------------
// ψ and ε against the proof.
// ---------------------------------------------------------------------------

#[test]
fn psi_matches_the_proofs_integrals_by_quadrature() {
    for (mu, delta, vd, rho) in [
        (12.5, 0.0, 0.0, 0.5),
        (5.0, 1.0, 0.3, 0.8),
        (50.0, 10.0, 2.0, 1.0),
    ] {
        let c = class(mu, delta, vd, rho);
        for (alpha, beta, lambda) in [
            (8.9, 80.0, 1.0),
            (3.0, 2.0, 3.1),
            (0.4, 0.05, 12.0),
            (20.0, 300.0, 0.2),
        ] {
            let g = Gains::new(alpha, beta, lambda).unwrap();
            let omega = vd + rho;
            let quad = phi_max_by_quadrature(mu, delta, omega, g);
            let closed = phi_max_closed(mu, delta, omega, g);
            assert!(
                ((quad - closed) / closed).abs() < 1e-11,
                "Φ: {quad} vs {closed}"
            );
            let psi = g.alpha * (omega + quad) / (1.0 - (-lambda).exp());
            let a = analyse(&c, g);
            assert!(((a.psi - psi) / psi).abs() < 1e-10, "ψ: {} vs {psi}", a.psi);
            let v_bar = (mu + delta) / (2.0 * alpha);
            let eps = (psi / beta).max((v_bar + omega) * lambda / alpha);
            assert!(
                ((a.epsilon - eps) / eps).abs() < 1e-10,
                "ε: {} vs {eps}",
                a.epsilon
            );
            assert!(a.epsilon >= a.ultimate_bound.max(a.transient_bound));
        }
    }
}

// ---------------------------------------------------------------------------
// The optimiser against the global search.
// ---------------------------------------------------------------------------

#[test]
fn optimiser_matches_global_search_on_the_papers_masses() {
    for m in [0.5, 1.0, 2.0, 3.0, 4.0, 5.0] {
        assert_matches_oracle(25.0 / m, 0.0, 0.0, 0.5);
    }
}

#[test]
fn optimiser_matches_global_search_on_table_1() {
    assert_matches_oracle(5.0, 0.0, 0.0, 0.5);
    assert_matches_oracle(5.0, 0.0, 0.0, 0.8);
    // Circles of period 30 s: v^d = 2π·1.6/30 for vehicle 1.
    assert_matches_oracle(5.0, 0.0, 2.0 * std::f64::consts::PI * 1.6 / 30.0, 0.8);
}

#[test]
fn optimiser_matches_global_search_near_infeasibility() {
    // Δ close to μ/3, the largest disturbance any gains tolerate: λ_min runs large.
    for gap in [1e-1, 1e-2, 1e-3, 1e-4] {
        let mu = 5.0;
        let delta = mu / 3.0 * (1.0 - gap);
        assert_matches_oracle(mu, delta, 0.0, 0.5);
        let lmin = lambda_min(&class(mu, delta, 0.0, 0.5), 1e-6).unwrap();
        let d = optimise(&class(mu, delta, 0.0, 0.5), &DesignOptions::default()).unwrap();
        assert!(d.analysis.gains.lambda > lmin);
    }
    let big = optimise(
        &class(5.0, 5.0 / 3.0 * (1.0 - 1e-4), 0.0, 0.5),
        &DesignOptions::default(),
    )
    .unwrap();
    assert!(big.analysis.gains.lambda > 8.0, "{:?}", big.analysis.gains);
}

#[test]
fn optimiser_matches_global_search_where_the_solver_misled_it() {
    // Found by the random-class property. Here the outer search over λ settled
    // 1.3e-5 above the optimum, misled by the noise clarabel's tolerance left in
    // ε(λ).
    let mu = 70.949_715_831_813_65;
    assert_matches_oracle(
        mu,
        0.256_271_826_356_844 * mu,
        0.222_333_087_865_992_7,
        0.659_540_247_583_418_9,
    );
    // Here β was snapped with a slope of ψ taken as ψ(1) − ψ(0), which cancelled
    // (the slope is 1e-12 of ψ): the design broke (9) by 2e-5 and was not
    // certified.
    assert_matches_oracle(500.0, 25.0, 0.0, 1e-4);
    // Here clarabel ended `AlmostSolved` at one λ near the optimum; taken as
    // ε = ∞, that point stopped the search 2e-8 above the optimum.
    assert_matches_oracle(
        30.177_652_164_775_424,
        8.581_622_667_427_6,
        0.426_761_020_062_965_5,
        1.832_806_062_355_755_6,
    );
}

#[test]
fn both_kkt_backends_reach_the_same_optimum() {
    for (mu, delta, vd, rho) in [
        (12.5, 0.0, 0.0, 0.5),
        (5.0, 1.0, 0.3, 0.8),
        (
            70.949_715_831_813_65,
            18.182_413_255_717_97,
            0.222_333,
            0.659_54,
        ),
    ] {
        let c = class(mu, delta, vd, rho);
        let eps = |backend| {
            let opts = DesignOptions {
                backend,
                ..DesignOptions::default()
            };
            optimise(&c, &opts)
                .expect("a design exists")
                .analysis
                .epsilon
        };
        let (faer, qdldl) = (eps(KktBackend::Faer), eps(KktBackend::Qdldl));
        assert!(
            ((faer - qdldl) / faer).abs() < 1e-10,
            "μ={mu}: faer {faer} vs qdldl {qdldl}"
        );
    }
}

// 24 cases a property, for CI time: an oracle case is a 288,000-point grid and its
// polish, about 36 ms in release, so each oracle property takes about 0.9 s and the
// block about 2 s on two cores. Coverage comes from wider runs when the optimiser
// changes: 1,500 cases of each oracle property (see ORACLE_AGREEMENT) and of the
// scaling property (its tolerances come from 3,000 random classes), with `cases`
// raised here (this explicit count overrides PROPTEST_CASES).
// `..ProptestConfig::default()` keeps proptest's default failure persistence: a
// failing case is saved, and re-run first from then on, in
// `design/tests/design.proptest-regressions` (SourceParallel finds no lib.rs above
// tests/, and falls back to a file beside this one). Commit that file if it appears.
proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    #[test]
    fn optimiser_matches_global_search_on_random_classes(
        mu in 0.5f64..100.0,
        delta_frac in 0.0f64..0.32,
        vd in 0.0f64..2.0,
        rho in 0.05f64..2.0,
    ) {
        assert_matches_oracle(mu, delta_frac * mu, vd, rho);
    }

    #[test]
    fn optimiser_matches_global_search_across_scales(
        ln_mu in (1e-2f64).ln()..(1e5f64).ln(),
        delta_frac in 0.0f64..0.32,
        ln_rho in (1e-4f64).ln()..(1e2f64).ln(),
        vd_frac in 0.0f64..2.0,
    ) {
        // Classes far from the paper's: the design must stay certified and optimal
        // whatever the units (the slope of ψ in β once cancelled catastrophically at
        // μ = 500, ρ = 1e-4).
        let rho = ln_rho.exp();
        let mu = ln_mu.exp();
        assert_matches_oracle(mu, delta_frac * mu, vd_frac * rho, rho);
    }

    #[test]
    fn scaling_accelerations_by_k_divides_epsilon_by_k(
        mu in 1.0f64..50.0,
        delta_frac in 0.0f64..0.3,
        rho in 0.1f64..2.0,
        k in 0.1f64..10.0,
    ) {
        let opts = DesignOptions::default();
        let base = optimise(&class(mu, delta_frac * mu, 0.0, rho), &opts).unwrap();
        let scaled = optimise(&class(k * mu, k * delta_frac * mu, 0.0, rho), &opts).unwrap();
        // ε* → ε*/k: each design is within ORACLE_AGREEMENT of the optimum.
        let (g0, g1) = (base.analysis.gains, scaled.analysis.gains);
        let rel = (scaled.analysis.epsilon * k - base.analysis.epsilon) / base.analysis.epsilon;
        prop_assert!(rel.abs() < 2.0 * ORACLE_AGREEMENT, "ε* ratio: rel {rel:e}");
        // The optimal gains map as (α, β, λ) → (kα, k²β, λ). β to 1e-6 (seen: 1e-10
        // over 3,000 random classes). α and λ are less well determined: ε is flat in
        // λ at its optimum, so the λ where the search ends (and the α that goes with
        // it) moves with ulps of Δ/μ, by up to 1.1e-5 relative over those 3,000
        // classes (at Δ/μ = 0.287, λ = 15; all others within 1e-6) while ε moved by
        // 9e-11. Hence 1e-4 for them, and the exact check with k a power of two below.
        let gb = g1.beta / (k * k * g0.beta) - 1.0;
        prop_assert!(gb.abs() < 1e-6, "β ratio − 1 = {gb:e}");
        let ga = g1.alpha / (k * g0.alpha) - 1.0;
        prop_assert!(ga.abs() < 1e-4, "α ratio − 1 = {ga:e}");
        let gl = g1.lambda / g0.lambda - 1.0;
        prop_assert!(gl.abs() < 1e-4, "λ ratio − 1 = {gl:e}");
        // Checked against the proof's formulas: ε of (10) at the mapped gains, for the
        // scaled class, is ε*/k (the law on the formulas, to their rounding).
        let delta = delta_frac * mu;
        let mapped = Gains { alpha: k * g0.alpha, beta: k * k * g0.beta, lambda: g0.lambda };
        let oracle = eps_proof(k * mu, k * delta, rho, opts.margin * (1.0 - 1e-6), mapped);
        let rel = (oracle * k - base.analysis.epsilon) / base.analysis.epsilon;
        prop_assert!(rel.abs() < 1e-9, "oracle's ε at (kα, k²β): rel {rel:e}");
        // With k a power of two, k(μ, Δ) has exactly the same Δ/μ, so the search at
        // unit scale is the same and the gains must map exactly (to the rounding of
        // the mapping): α, β and λ to 1e-14, ε to the enclosure's rounding.
        let two_k = k.log2().round().exp2();
        let exact = optimise(&class(two_k * mu, two_k * delta, 0.0, rho), &opts).unwrap();
        let g2 = exact.analysis.gains;
        for (what, got, want) in [
            ("α", g2.alpha, two_k * g0.alpha),
            ("β", g2.beta, two_k * two_k * g0.beta),
            ("λ", g2.lambda, g0.lambda),
            ("ε", exact.analysis.epsilon * two_k, base.analysis.epsilon),
        ] {
            prop_assert!((got / want - 1.0).abs() < 1e-14, "k = {two_k}: {what} {got} vs {want}");
        }
    }

    #[test]
    fn scaling_omega_by_c_multiplies_epsilon_by_c_squared(
        mu in 1.0f64..50.0,
        delta_frac in 0.0f64..0.3,
        vd in 0.0f64..1.0,
        rho in 0.1f64..2.0,
        c in 0.2f64..5.0,
    ) {
        let opts = DesignOptions::default();
        let base = optimise(&class(mu, delta_frac * mu, vd, rho), &opts).unwrap();
        let scaled = optimise(&class(mu, delta_frac * mu, c * vd, c * rho), &opts).unwrap();
        let rel = (scaled.analysis.epsilon - c * c * base.analysis.epsilon) / (c * c * base.analysis.epsilon);
        prop_assert!(rel.abs() < 1e-6, "rel {rel:e}");
    }
}

#[test]
fn the_scaling_laws_follow_from_nine_and_ten() {
    // Check the laws on the formulas themselves before relying on them: (α, β) →
    // (kα, k²β) under (μ, Δ) → k(μ, Δ) maps ψ → kψ and ε → ε/k; (α, β) → (α/c, β/c²)
    // under ω → cω maps ψ → ψ and ε → c²ε, for the same λ.
    let g = Gains::new(3.0, 2.0, 2.5).unwrap();
    let base = analyse(&class(5.0, 1.0, 0.2, 0.5), g);
    let k = 3.7;
    let a = analyse(
        &class(5.0 * k, 1.0 * k, 0.2, 0.5),
        Gains::new(3.0 * k, 2.0 * k * k, 2.5).unwrap(),
    );
    assert!((a.psi / (k * base.psi) - 1.0).abs() < 1e-13);
    assert!((a.epsilon * k / base.epsilon - 1.0).abs() < 1e-13);
    let c = 0.6;
    let b = analyse(
        &class(5.0, 1.0, 0.2 * c, 0.5 * c),
        Gains::new(3.0 / c, 2.0 / (c * c), 2.5).unwrap(),
    );
    assert!((b.psi / base.psi - 1.0).abs() < 1e-13);
    assert!((b.epsilon / (c * c * base.epsilon) - 1.0).abs() < 1e-13);
}

#[test]
fn every_design_satisfies_nine_and_beta_sits_on_its_boundary() {
    let opts = DesignOptions::default();
    for (mu, delta, rho) in [(12.5, 0.0, 0.5), (5.0, 1.2, 0.3), (80.0, 20.0, 3.0)] {
        let d = optimise(&class(mu, delta, 0.0, rho), &opts).unwrap();
        let a = &d.analysis;
        assert!(a.verdict.is_certified());
        // Within the margin, and no more than solver precision inside it.
        assert!(a.relative_margin >= opts.margin * (1.0 - 1e-6));
        assert!(
            a.relative_margin <= opts.margin * 1.01,
            "β left slack: {}",
            a.relative_margin
        );
        // A slightly larger β breaks (9) with the margin: β is on the boundary.
        let more = analyse(
            &class(mu, delta, 0.0, rho),
            Gains {
                beta: a.gains.beta * 1.001,
                ..a.gains
            },
        );
        assert!(more.relative_margin < opts.margin);
    }
}

#[test]
fn infeasible_when_mu_is_at_most_three_delta() {
    for (mu, delta) in [(3.0, 1.0), (5.0, 2.0), (5.0, 4.9)] {
        match optimise(&class(mu, delta, 0.0, 0.5), &DesignOptions::default()) {
            Err(NoDesign::Infeasible { reason }) => assert!(reason.contains("μ > 3Δ"), "{reason}"),
            other => panic!("expected infeasible, got {other:?}"),
        }
    }
}

#[test]
fn epsilon_decreases_as_the_acceleration_bound_grows() {
    let opts = DesignOptions::default();
    let mut last = f64::INFINITY;
    for mu in [3.2, 3.5, 4.0, 6.0, 10.0, 40.0] {
        let e = optimise(&class(mu, 1.0, 0.1, 0.5), &opts)
            .unwrap()
            .analysis
            .epsilon;
        assert!(e < last, "ε* not decreasing at μ = {mu}");
        last = e;
    }
}

// ---------------------------------------------------------------------------
// Prop. 3 in closed loop: a certified ε bounds the tracking error.
// ---------------------------------------------------------------------------

fn sat(v: [f64; 2], bound: f64) -> [f64; 2] {
    let n = (v[0] * v[0] + v[1] * v[1]).sqrt();
    if n <= bound {
        v
    } else {
        [v[0] * bound / n, v[1] * bound / n]
    }
}

/// Simulates (1) with the tracker (8) following `p(t)`, under a disturbance that
/// pushes the vehicle away from its virtual agent at 0.999Δ, and returns
/// max ‖p − q‖ (semi-implicit Euler, small step).
fn max_tracking_error(
    mu: f64,
    delta: f64,
    g: Gains,
    p: impl Fn(f64) -> [f64; 2],
    t_end: f64,
) -> f64 {
    let (v_bar, e_bar) = (
        (mu + delta) / (2.0 * g.alpha),
        (mu - delta) / (2.0 * g.beta),
    );
    let dt = 2e-5;
    let mut q = p(0.0);
    let mut v = [0.0, 0.0];
    let mut worst: f64 = 0.0;
    let steps = (t_end / dt) as usize;
    for k in 0..steps {
        let t = k as f64 * dt;
        let pt = p(t);
        let e = [pt[0] - q[0], pt[1] - q[1]];
        let en = (e[0] * e[0] + e[1] * e[1]).sqrt();
        worst = worst.max(en);
        let sv = sat(v, v_bar);
        let se = sat(e, e_bar);
        let u = [
            -g.alpha * sv[0] + g.beta * se[0],
            -g.alpha * sv[1] + g.beta * se[1],
        ];
        let d = if en > 0.0 {
            [-0.999 * delta * e[0] / en, -0.999 * delta * e[1] / en]
        } else {
            [0.0, 0.0]
        };
        v = [v[0] + dt * (u[0] + d[0]), v[1] + dt * (u[1] + d[1])];
        q = [q[0] + dt * v[0], q[1] + dt * v[1]];
    }
    worst
}

#[test]
fn a_certified_epsilon_bounds_the_closed_loop_tracking_error() {
    let (mu, delta, omega) = (5.0, 1.0, 0.5);
    let d = optimise(&class(mu, delta, 0.0, omega), &DesignOptions::default()).unwrap();
    let g = d.analysis.gains;
    let eps = d.analysis.epsilon;
    // p moving at speed ω: a straight line reversing every 2 s, and a tight circle.
    let zigzag = |t: f64| {
        let phase = t % 4.0;
        let x = if phase < 2.0 { phase } else { 4.0 - phase };
        [omega * x, 0.0]
    };
    let circle = |t: f64| {
        let rad = 0.3;
        let w = omega / rad;
        [rad * (w * t).cos(), rad * (w * t).sin()]
    };
    let e1 = max_tracking_error(mu, delta, g, zigzag, 12.0);
    let e2 = max_tracking_error(mu, delta, g, circle, 12.0);
    assert!(e1 < eps && e2 < eps, "errors {e1}, {e2} vs ε = {eps}");
    // The bound is not vacuous: the error is a visible fraction of it.
    assert!(e1.max(e2) > 0.01 * eps, "errors {e1}, {e2} vs ε = {eps}");
}

// ---------------------------------------------------------------------------
// The paper's own gains.
// ---------------------------------------------------------------------------

#[test]
fn the_papers_sec_vi_gains_fail_nine_for_every_lambda_and_every_mass() {
    let opts = DesignOptions::default();
    for m in [0.5, 1.0, 2.0, 5.0] {
        let a = analyse_best_lambda(&class(25.0 / m, 0.0, 0.0, 0.5), 8.9, 80.0, &opts);
        let reason = a.verdict.reason().expect("not certified");
        assert!(reason.contains("every λ"), "m = {m}: {reason}");
    }
}

#[test]
fn the_papers_table_1_gains_fail_nine_for_every_lambda() {
    let opts = DesignOptions::default();
    for rho in [0.5, 0.8] {
        let a = analyse_best_lambda(&class(5.0, 0.0, 0.0, rho), 11.2, 13.9, &opts);
        assert!(
            a.verdict
                .reason()
                .expect("not certified")
                .contains("every λ")
        );
    }
}

#[test]
fn the_papers_published_radius_is_not_certified_but_the_designed_one_is() {
    let opts = DesignOptions::default();
    let c = class(12.5, 0.0, 0.0, 0.5);
    let team = |big_r| {
        Team::new(
            0.3,
            Some(big_r),
            Dimension::Two,
            Variant::Communicated,
            vec![TeamClass {
                name: "quad".into(),
                count: 2,
                vehicle: c,
                gains: None,
                design_disturbance: None,
                initial_speed: 0.0,
            }],
        )
        .unwrap()
    };
    let published = design_team(&team(0.35), &opts);
    assert!(!published.verdict.is_certified());
    let least = published.min_sensing_radius.unwrap();
    let eps = published.max_epsilon.unwrap();
    assert!((least - least_radius(0.3, eps)).abs() < 1e-12);
    let designed = design_team(&team(least * (1.0 + 1e-9)), &opts);
    assert!(designed.verdict.is_certified(), "{:?}", designed.verdict);
    let just_below = design_team(&team(least * (1.0 - 1e-9)), &opts);
    assert!(
        !just_below.verdict.is_certified(),
        "R below r + 4ε and the least band is not enough"
    );
}

// ---------------------------------------------------------------------------
// Team quantities and inverse design.
// ---------------------------------------------------------------------------

#[test]
fn team_quantities_follow_from_the_worst_class() {
    let text = r#"
        safety_radius = 0.1
        sensing_radius = 50.0
        dimension = 3
        variant = "sensed"
        [[class]]
        name = "light"
        count = 3
        accel_bound = 20.0
        disturbance_bound = 1.0
        desired_speed_bound = 0.2
        planner_speed = 0.5
        [[class]]
        name = "heavy"
        count = 2
        accel_bound = 8.0
        disturbance_bound = 1.0
        desired_speed_bound = 0.2
        planner_speed = 0.5
    "#;
    let team = Team::from_toml_str(text, Path::new("team.toml")).unwrap();
    assert_eq!(team.vehicle_count(), 5);
    let opts = DesignOptions::default();
    let r = design_team(&team, &opts);
    let heavy = optimise(&team.classes[1].vehicle, &opts)
        .unwrap()
        .analysis
        .epsilon;
    let light = optimise(&team.classes[0].vehicle, &opts)
        .unwrap()
        .analysis
        .epsilon;
    assert!(heavy > light);
    let eps = r.max_epsilon.unwrap();
    assert_eq!(eps, heavy);
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs().max(1.0);
    assert!(close(r.virtual_safety_radius.unwrap(), 0.1 + 3.0 * eps));
    // r + 5ε and the least band 2⁻¹⁰ r_p (the method chapter).
    assert!(close(r.min_sensing_radius.unwrap(), least_sensed(0.1, eps)));
    assert!(close(r.virtual_sensing_radius.unwrap(), 50.0 - 2.0 * eps));
    assert!(close(r.initial_spacing.unwrap(), 0.1 + 5.0 * eps));
    let rp = 0.1 + 3.0 * eps;
    let bound = 2.5 * ((50.0 - 2.0 * eps) / (rp * 2f64.sqrt())).powi(3);
    assert!(close(r.neighbour_bound.unwrap(), bound));
    assert!(r.verdict.is_certified(), "{:?} with ε = {eps}", r.verdict);
}

#[test]
fn max_planner_speed_matches_the_omega_squared_law() {
    // ε*(ω) = ε*(1)·ω², so R > (1 + κ)(r + 2ε*) + 2ε* (r + 4ε* and the least band,
    // restated from the method chapter) gives ρ < sqrt(budget/ε*(1)) − v^d.
    let opts = DesignOptions::default();
    let (mu, delta, vd, r, big_r) = (12.5, 0.5, 0.1, 0.3, 1.0);
    let unit = optimise(&class(mu, delta, 0.0, 1.0), &opts)
        .unwrap()
        .analysis
        .epsilon;
    let expected = (epsilon_budget(big_r, r) / unit).sqrt() - vd;
    let found = max_planner_speed(
        &class(mu, delta, vd, 1.0),
        r,
        big_r,
        Variant::Communicated,
        &opts,
        0.0,
    )
    .unwrap();
    assert!(
        ((found.value - expected) / expected).abs() < 1e-6,
        "{} vs {expected}",
        found.value
    );
    assert!(found.value <= found.limit_bracket.1);
    assert!(
        found
            .design
            .design
            .as_ref()
            .unwrap()
            .analysis
            .verdict
            .is_certified()
    );
    assert!(found.sensing_margin > 0.0);
}

#[test]
fn min_accel_bound_matches_the_inverse_mu_law_without_disturbance() {
    // With Δ = 0, ε*(μ) = ε*(1)/μ, so R above the least radius gives μ > ε*(1)/budget.
    let opts = DesignOptions::default();
    let (r, big_r) = (0.3, 0.8);
    let unit = optimise(&class(1.0, 0.0, 0.0, 0.5), &opts)
        .unwrap()
        .analysis
        .epsilon;
    let expected = unit / epsilon_budget(big_r, r);
    let found = min_accel_bound(
        &class(1.0, 0.0, 0.0, 0.5),
        r,
        big_r,
        Variant::Communicated,
        &opts,
        0.0,
    )
    .unwrap();
    assert!(
        ((found.value - expected) / expected).abs() < 1e-6,
        "{} vs {expected}",
        found.value
    );
    // With a disturbance the least μ exceeds 3Δ and certifies R.
    let with_d = min_accel_bound(
        &class(1.0, 0.5, 0.0, 0.5),
        r,
        big_r,
        Variant::Sensed,
        &opts,
        0.0,
    )
    .unwrap();
    assert!(with_d.value > 1.5);
    let eps = optimise(&class(with_d.value, 0.5, 0.0, 0.5), &opts)
        .unwrap()
        .analysis
        .epsilon;
    assert!(least_sensed(r, eps) < big_r);
    let below = optimise(&class(with_d.limit_bracket.0, 0.5, 0.0, 0.5), &opts)
        .unwrap()
        .analysis
        .epsilon;
    assert!(least_sensed(r, below) >= big_r * (1.0 - 1e-6));
}

#[test]
fn no_planner_speed_fits_when_the_desired_speed_alone_is_too_fast() {
    let opts = DesignOptions::default();
    let res = max_planner_speed(
        &class(1.0, 0.0, 5.0, 1.0),
        0.3,
        0.31,
        Variant::Communicated,
        &opts,
        0.0,
    );
    assert!(matches!(res, Err(NoDesign::Infeasible { .. })), "{res:?}");
}

// ---------------------------------------------------------------------------
// Malformed input: errors name the field.
// ---------------------------------------------------------------------------

fn team_error(text: &str) -> String {
    Team::from_toml_str(text, Path::new("bad.toml"))
        .unwrap_err()
        .to_string()
}

const GOOD_CLASS: &str =
    "accel_bound = 5.0\ndisturbance_bound = 0.0\ndesired_speed_bound = 0.0\nplanner_speed = 0.5\n";

#[test]
fn malformed_team_files_are_rejected_with_the_field_named() {
    let e = team_error(&format!(
        "safety_radius = 0.1\n[[class]]\n{GOOD_CLASS}colour = 1\n"
    ));
    assert!(e.contains("colour"), "{e}");
    let e = team_error("safety_radius = 0.1\n[[class]]\naccel_bound = 5.0\n");
    assert!(e.contains("disturbance_bound"), "{e}");
    let e = team_error(&format!("safety_radius = -0.1\n[[class]]\n{GOOD_CLASS}"));
    assert!(e.contains("safety_radius") && e.contains("positive"), "{e}");
    let e = team_error(&format!(
        "safety_radius = 0.3\nsensing_radius = 0.2\n[[class]]\n{GOOD_CLASS}"
    ));
    assert!(e.contains("sensing_radius") && e.contains("exceed"), "{e}");
    let e = team_error(
        "safety_radius = 0.1\n[[class]]\naccel_bound = nan\ndisturbance_bound = 0.0\ndesired_speed_bound = 0.0\nplanner_speed = 0.5\n",
    );
    assert!(
        e.contains("class[0].accel_bound") && e.contains("finite"),
        "{e}"
    );
    let e = team_error(
        "safety_radius = 0.1\n[[class]]\naccel_bound = 1.0\ndisturbance_bound = 1.0\ndesired_speed_bound = 0.0\nplanner_speed = 0.5\n",
    );
    assert!(
        e.contains("class[0].disturbance_bound") && e.contains("Δ < μ"),
        "{e}"
    );
    let e = team_error(&format!(
        "safety_radius = 0.1\ndimension = 4\n[[class]]\n{GOOD_CLASS}"
    ));
    assert!(e.contains("dimension"), "{e}");
    let e = team_error(&format!(
        "safety_radius = 0.1\n[[class]]\nname = \"a\"\n{GOOD_CLASS}[[class]]\nname = \"a\"\n{GOOD_CLASS}"
    ));
    assert!(
        e.contains("class[1].name") && e.contains("earlier class"),
        "{e}"
    );
    let e = team_error(&format!(
        "safety_radius = 0.1\n[[class]]\nname = \" \"\n{GOOD_CLASS}"
    ));
    assert!(
        e.contains("class[0].name") && e.contains("needs a name"),
        "{e}"
    );
    let e = team_error("safety_radius = 0.1\n");
    assert!(e.contains("class"), "{e}");
    let e = team_error(&format!(
        "safety_radius = 0.1\n[[class]]\n{GOOD_CLASS}count = 0\n"
    ));
    assert!(e.contains("class[0].count"), "{e}");
    let e = team_error(&format!(
        "safety_radius = 0.1\n[[class]]\n{GOOD_CLASS}gains = {{ alpha = -1.0, beta = 2.0 }}\n"
    ));
    assert!(e.contains("class[0].gains.alpha"), "{e}");
    let e = team_error("this is not toml");
    assert!(e.contains("bad.toml"), "{e}");
}

#[test]
fn invalid_classes_are_rejected_with_the_field_named() {
    let bad = |p: ClassParams| VehicleClass::new(p, "x.").unwrap_err().field;
    let ok = ClassParams {
        accel_bound: 5.0,
        disturbance_bound: 0.0,
        desired_speed_bound: 0.0,
        planner_speed: 0.5,
        sigma: 1.0,
        gamma: 0.0,
    };
    assert_eq!(
        bad(ClassParams {
            accel_bound: -1.0,
            ..ok
        }),
        "x.accel_bound"
    );
    assert_eq!(
        bad(ClassParams {
            accel_bound: f64::INFINITY,
            ..ok
        }),
        "x.accel_bound"
    );
    assert_eq!(
        bad(ClassParams {
            disturbance_bound: -0.1,
            ..ok
        }),
        "x.disturbance_bound"
    );
    assert_eq!(
        bad(ClassParams {
            disturbance_bound: 6.0,
            ..ok
        }),
        "x.disturbance_bound"
    );
    assert_eq!(
        bad(ClassParams {
            planner_speed: 0.0,
            ..ok
        }),
        "x.planner_speed"
    );
    assert_eq!(
        bad(ClassParams {
            desired_speed_bound: f64::NAN,
            ..ok
        }),
        "x.desired_speed_bound"
    );
    assert_eq!(bad(ClassParams { sigma: 0.0, ..ok }), "x.sigma");
    assert_eq!(bad(ClassParams { gamma: -1.0, ..ok }), "x.gamma");
    assert!(Gains::new(1.0, f64::NAN, 1.0).is_err());
}

#[test]
fn ill_conditioned_classes_still_design_or_say_why() {
    let opts = DesignOptions::default();
    // Extreme but valid scales: tiny and huge μ, very slow and very fast planners.
    for (mu, delta, vd, rho) in [
        (1e-3, 0.0, 0.0, 1e-3),
        (1e4, 1e3, 10.0, 50.0),
        (1.0, 0.0, 0.0, 1e-4),
        (1.0, 0.33, 0.0, 100.0),
    ] {
        let d = optimise(&class(mu, delta, vd, rho), &opts).unwrap();
        assert!(d.analysis.verdict.is_certified());
        assert!(d.analysis.epsilon.is_finite() && d.analysis.epsilon > 0.0);
    }
}

#[test]
fn gains_whose_epsilon_overflows_are_not_certified() {
    // (9) holds with room to spare at β = 1e-320, but ε = ψ/β overflows: no bound.
    let c = class(10.0, 0.0, 0.0, 1.0);
    let a = analyse(
        &c,
        Gains {
            alpha: 3.0,
            beta: 1e-320,
            lambda: 2.0,
        },
    );
    assert!(a.psi < a.psi_limit);
    assert!(!a.verdict.is_certified(), "{:?}", a.verdict);
    assert!(a.verdict.reason().unwrap_or("").contains("overflows"));
    let best = analyse_best_lambda(&c, 3.0, 1e-320, &DesignOptions::default());
    assert!(!best.verdict.is_certified());
    assert!(
        best.verdict.reason().unwrap_or("").contains("overflows"),
        "{:?}",
        best.verdict
    );
}

#[test]
fn an_inverse_search_that_reaches_its_cap_says_the_limit_lies_beyond() {
    // R = 1e300 m: every ρ the search tries fits, and so does every μ.
    let c = class(10.0, 0.0, 0.0, 1.0);
    let opts = DesignOptions::default();
    let rho = max_planner_speed(&c, 1.0, 1e300, Variant::Communicated, &opts, 0.0).unwrap();
    assert!(
        rho.design
            .design
            .as_ref()
            .unwrap()
            .analysis
            .verdict
            .is_certified()
    );
    assert_eq!(rho.limit_bracket, (rho.value, f64::INFINITY));
    let mu = min_accel_bound(&c, 1.0, 1e300, Variant::Communicated, &opts, 0.0).unwrap();
    assert!(
        mu.design
            .design
            .as_ref()
            .unwrap()
            .analysis
            .verdict
            .is_certified()
    );
    assert_eq!(mu.limit_bracket, (0.0, mu.value));
    // An ordinary radius still brackets the limit tightly.
    let tight = max_planner_speed(&c, 1.0, 5.0, Variant::Communicated, &opts, 0.0).unwrap();
    let (lo, hi) = tight.limit_bracket;
    assert!(lo == tight.value && hi > lo && (hi - lo) < 1e-8 * hi);
}

/// 1 + κ, with κ = 2⁻¹⁰ the barrier's least band as a fraction of r_p (the
/// method chapter).
const GROW: f64 = 1.0 + 1.0 / 1024.0;

/// The least sensing radius, restated from the method chapter rather than taken
/// from the rule under test: (1 + κ)(r + 2ε) + 2ε, communicated.
fn least_radius(r: f64, eps: f64) -> f64 {
    GROW * (r + 2.0 * eps) + 2.0 * eps
}

/// The same for sensed positions: (1 + κ)(r + 3ε) + 2ε.
fn least_sensed(r: f64, eps: f64) -> f64 {
    GROW * (r + 3.0 * eps) + 2.0 * eps
}

/// The largest ε that a sensing radius R admits under [`least_radius`].
fn epsilon_budget(big_r: f64, r: f64) -> f64 {
    (big_r - GROW * r) / (2.0 * GROW + 2.0)
}
