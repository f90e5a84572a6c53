use super::*;
use crate::impulse::impulse_norms;
use crate::optimise::DesignOptions;
use crate::optimise_peak::optimise_peak;
use crate::params::VehicleClass;
use crate::peak::{analyse_peak, analyse_peak_sharp, peak_enclosures, peak_enclosures_sharp};

/// `sup_t E(t)` and `sup_t W(t)` in floats, independently of the enclosure: the
/// responses in PEAK.md's phase form, the partial integrals of |h| by the trapezoid
/// rule on a fine grid (which errs by O(dt²)), to 60/σ.
fn dense_suprema(alpha: Real, beta: Real, omega: Real, delta: Real, v0: Real) -> [Real; 2] {
    let sigma = alpha / 2.0;
    let nu = (beta - sigma * sigma).sqrt();
    let phi = nu.atan2(sigma);
    let root_b = beta.sqrt();
    let h_ew = |t: Real| root_b / nu * (-sigma * t).exp() * (nu * t + phi).sin();
    let h_ed = |t: Real| -(-sigma * t).exp() * (nu * t).sin() / nu;
    let h_vw = |t: Real| -beta * h_ed(t);
    let h_vd =
        |t: Real| root_b / nu * (-sigma * t).exp() * (nu * t + std::f64::consts::PI - phi).sin();
    let n = 400_000;
    let dt = 60.0 / sigma / Real::from(n);
    let (mut i_ew, mut i_ed, mut i_vw, mut i_vd) = (0.0, 0.0, 0.0, 0.0);
    let (mut e_max, mut w_max) = (0.0_f64, v0);
    for j in 0..n {
        let (t0, t1) = (dt * Real::from(j), dt * Real::from(j + 1));
        let trap = |f: &dyn Fn(Real) -> Real| 0.5 * dt * (f(t0).abs() + f(t1).abs());
        i_ew += trap(&h_ew);
        i_ed += trap(&h_ed);
        i_vw += trap(&h_vw);
        i_vd += trap(&h_vd);
        e_max = e_max.max(v0 * h_ed(t1).abs() + omega * i_ew + delta * i_ed);
        w_max = w_max.max(v0 * h_vd(t1).abs() + omega * i_vw + delta * i_vd);
    }
    [e_max, w_max]
}

fn class(mu: Real, delta: Real, rho: Real) -> VehicleClass {
    VehicleClass::for_test(mu, delta, 0.0, rho)
}

#[test]
fn the_enclosure_holds_the_dense_suprema_and_never_exceeds_the_sum_of_the_sups() {
    // Underdamped gains (4β/α² from 1.2 to 20), inputs with and without Δ, starts
    // from slow to fast.
    for (alpha, beta) in [
        (9.02, 53.37),
        (6.2, 35.7),
        (2.0, 10.0),
        (4.0, 4.8),
        (1.0, 5.0),
    ] {
        for (mu, delta) in [(12.5, 0.0), (12.5, 1.0)] {
            for v0 in [0.01, 0.1, 0.3, 1.0] {
                let c = class(mu, delta, 0.5);
                let enc = peak_enclosures_sharp(&c, alpha, beta, v0);
                let norms = impulse_norms(alpha, beta);
                let old_e = (enc.epsilon_at_rest + point(v0) * norms.error_per_initial_speed).sup();
                let old_w = (enc.speed_at_rest + point(v0)).sup();
                let [e, w] = dense_suprema(alpha, beta, 0.5, delta, v0);
                let case = format!("α = {alpha}, β = {beta}, Δ = {delta}, v₀ = {v0}");
                // The float suprema lie inside (the trapezoid rule errs by ~1e-10 here).
                let slack = 1e-8;
                assert!(
                    e <= enc.epsilon_pp.sup() * (1.0 + slack),
                    "{case}: {e} {:?}",
                    enc.epsilon_pp
                );
                assert!(
                    w <= enc.speed_peak.sup() * (1.0 + slack),
                    "{case}: {w} {:?}",
                    enc.speed_peak
                );
                // The lower ends (the limits from rest, v₀ sup|h_ed|, v₀) against the
                // dense values, which fall short of the limits by the trapezoid rule's
                // error at the kinks of |h| (~1e-5 of it over 80 lobes).
                let below = 1e-4;
                assert!(enc.epsilon_pp.inf() <= e * (1.0 + below), "{case}");
                assert!(enc.speed_peak.inf() <= w * (1.0 + below), "{case}");
                // Never above the sum of the sups, and within 3% of the true suprema (the cover
                // of 2048 boxes is coarsest for the long ringing of 4β/α² = 20).
                assert!(
                    enc.epsilon_pp.sup() <= old_e && enc.speed_peak.sup() <= old_w,
                    "{case}"
                );
                assert!(
                    enc.epsilon_pp.sup() <= e * 1.03,
                    "{case}: {} vs {e}",
                    enc.epsilon_pp.sup()
                );
                assert!(
                    enc.speed_peak.sup() <= w * 1.03,
                    "{case}: {} vs {w}",
                    enc.speed_peak.sup()
                );
            }
        }
    }
}

#[test]
fn from_rest_and_without_complex_roots_the_bound_is_the_closed_form() {
    let c = class(12.5, 0.5, 0.5);
    for (alpha, beta) in [(9.02, 53.37), (10.0, 20.0), (10.0, 25.0)] {
        let enc = peak_enclosures_sharp(&c, alpha, beta, 0.0);
        assert_eq!(enc, peak_enclosures(&c, alpha, beta, 0.0));
        assert_eq!(enc.epsilon_pp, enc.epsilon_at_rest);
        assert_eq!(enc.speed_peak, enc.speed_at_rest);
    }
    // Real roots (4β/α² = 0.8): the sum of the sups, as before.
    let norms = impulse_norms(10.0, 20.0);
    assert!(transient_suprema(10.0, 20.0, point(0.5), point(0.5), 0.1, &norms).is_none());
    let enc = peak_enclosures_sharp(&c, 10.0, 20.0, 0.1);
    assert_eq!(
        enc.epsilon_pp,
        enc.epsilon_at_rest + point(0.1) * norms.error_per_initial_speed
    );
}

#[test]
fn the_rotorcraft_moving_start_bound_shrinks() {
    // The 2 kg rotorcraft (μ = 12.5 m/s², ρ = 0.5 m/s): at the gains designed for v₀
    // on the old bound, ε_pp and sup ‖q̇‖ by the sum of the sups and by the cover.
    let c = class(12.5, 0.0, 0.5);
    let opts = DesignOptions::default();
    for v0 in [0.1, 0.3] {
        let d = optimise_peak(&c, &opts, v0).unwrap().analysis;
        let norms = impulse_norms(d.alpha, d.beta);
        let enc = peak_enclosures_sharp(&c, d.alpha, d.beta, v0);
        let old_e = (enc.epsilon_at_rest + point(v0) * norms.error_per_initial_speed).sup();
        let old_w = (enc.speed_at_rest + point(v0)).sup();
        // The design is on the sum of the sups; the sharp analysis is the cover's.
        assert_eq!(d.epsilon_pp, old_e);
        let sharp = analyse_peak_sharp(&c, d.alpha, d.beta, v0).unwrap();
        assert_eq!(sharp.epsilon_pp, enc.epsilon_pp.sup());
        assert!(sharp.verdict.is_certified());
        assert!(enc.epsilon_pp.sup() < old_e && enc.speed_peak.sup() < old_w);
        println!(
            "v₀ = {v0}: ε_pp {old_e:.7} → {:.7} m, sup ‖q̇‖ {old_w:.7} → {:.7} m/s",
            enc.epsilon_pp.sup(),
            enc.speed_peak.sup()
        );
        // The gains designed from rest: is a start at v₀ certified there now?
        let rest = optimise_peak(&c, &opts, 0.0).unwrap().analysis;
        let at = analyse_peak_sharp(&c, rest.alpha, rest.beta, v0).unwrap();
        let old = analyse_peak(&c, rest.alpha, rest.beta, v0).unwrap();
        assert!(!old.verdict.is_certified());
        println!(
            "  at the gains from rest: ε_pp ≤ {:.7} m vs ε̄ = {:.7} m, sup ‖q̇‖ ≤ {:.7} vs v̄ = {:.7}: {}",
            at.epsilon_pp,
            at.error_saturation,
            at.speed_peak,
            at.speed_bound,
            at.verdict.is_certified()
        );
    }
}
