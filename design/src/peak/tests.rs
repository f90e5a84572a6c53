//! Independent checks of the peak certificate: the closed forms against quadrature of
//! the time-domain responses, the DC-gain identities, the physical limit, the scaling
//! laws, and the aligned worst-case input through the saturated loop.

use super::*;
use crate::impulse::{Roots, impulse_norms};
use inari::const_interval;

fn class(mu: Real, delta: Real, vd: Real, rho: Real) -> VehicleClass {
    VehicleClass::for_test(mu, delta, vd, rho)
}

/// Deterministic pseudo-random numbers in [0, 1).
fn uniform(seed: &mut u64) -> Real {
    *seed ^= *seed << 13;
    *seed ^= *seed >> 7;
    *seed ^= *seed << 17;
    (*seed >> 11) as Real / (1u64 << 53) as Real
}

/// The four impulse responses at t, in floats, from `e^{At} = e^{−σt}(C I + S M)`
/// with `M = A + σI`, `M² = κ² I`, `κ² = σ² − β`: `C = cosh κt`, `S = sinh(κt)/κ`
/// (cos and sin for κ² < 0), by series where `|κ²t²|` is small, so one formula
/// serves real, repeated and complex roots. Returns `(h_ew, h_ed, h_vw, h_vd)`.
fn responses(alpha: Real, beta: Real, t: Real) -> (Real, Real, Real, Real) {
    let sigma = alpha / 2.0;
    let k2 = sigma * sigma - beta;
    let y = k2 * t * t;
    // (e^{−σt} C, e^{−σt} S)
    let (c, s) = if y.abs() < 0.5 {
        let (mut c, mut s, mut term_c, mut term_s) = (0.0, 0.0, 1.0, t);
        for n in 0..30 {
            c += term_c;
            s += term_s;
            let n = n as Real;
            term_c *= y / ((2.0 * n + 1.0) * (2.0 * n + 2.0));
            term_s *= y / ((2.0 * n + 2.0) * (2.0 * n + 3.0));
        }
        let e = (-sigma * t).exp();
        (e * c, e * s)
    } else if k2 > 0.0 {
        // Roots −a, −b with a = β/(σ+κ) (no cancellation), b = σ + κ.
        let k = k2.sqrt();
        let (slow, fast) = ((-beta / (sigma + k) * t).exp(), (-(sigma + k) * t).exp());
        (0.5 * (slow + fast), 0.5 * (slow - fast) / k)
    } else {
        let k = (-k2).sqrt();
        let e = (-sigma * t).exp();
        (e * (k * t).cos(), e * (k * t).sin() / k)
    };
    (c + sigma * s, -s, beta * s, c - sigma * s)
}

/// The slowest decay rate of the responses, 1/s.
fn slow_rate(alpha: Real, beta: Real) -> Real {
    let sigma = alpha / 2.0;
    let k2 = sigma * sigma - beta;
    if k2 > 0.0 {
        beta / (sigma + k2.sqrt())
    } else {
        sigma
    }
}

/// `∫₀^T |h|` by composite Simpson on a fine grid, each cell split at a sign change
/// (found by bisection) so that Simpson never straddles the kink of |h|, plus the
/// max of |h| on the grid.
fn quadrature(h: impl Fn(Real) -> Real, t_end: Real, cells: usize) -> (Real, Real) {
    let dt = t_end / cells as Real;
    let simpson = |a: Real, b: Real| (b - a) / 6.0 * (h(a) + 4.0 * h(0.5 * (a + b)) + h(b));
    let (mut sum, mut peak) = (0.0, 0.0_f64);
    for i in 0..cells {
        let (a, b) = (i as Real * dt, (i + 1) as Real * dt);
        let (ha, hb) = (h(a), h(b));
        peak = peak.max(ha.abs());
        if ha * hb < 0.0 {
            let (mut lo, mut hi) = (a, b);
            for _ in 0..60 {
                let m = 0.5 * (lo + hi);
                if h(m) * ha > 0.0 { lo = m } else { hi = m }
            }
            sum += simpson(a, lo).abs() + simpson(lo, b).abs();
        } else {
            sum += simpson(a, b).abs();
        }
    }
    (sum, peak)
}

/// Gains across the regimes: real, near-repeated on both sides, repeated, complex.
fn regime_gains() -> Vec<(Real, Real)> {
    let mut g = vec![
        (10.0, 4.0),
        (11.2, 13.9),
        (2.0, 0.1),
        (4.0, 4.0),
        (2.0, 1.0),
        (2.0, 1.0 + 1e-12),
        (2.0, 1.0 - 1e-12),
        (2.0, 1.0 + 1e-6),
        (2.0, 1.0 - 1e-6),
        (2.0, 1.01),
        (2.0, 0.99),
        (8.9, 80.0),
        (1.0, 100.0),
        (0.3, 0.5),
        (50.0, 700.0),
    ];
    let mut seed = 0xdead_beef_cafe_f00d;
    for _ in 0..30 {
        let alpha = 10f64.powf(uniform(&mut seed) * 3.0 - 1.0);
        // ζ = α/(2√β) from 0.05 to 5.
        let zeta = 10f64.powf(uniform(&mut seed) * 2.0 - 1.3);
        let beta = (alpha / (2.0 * zeta)).powi(2);
        g.push((alpha, beta));
    }
    g
}

#[test]
fn real_roots_give_the_dc_gains() {
    let mut seed = 0x0123_4567_89ab_cdef;
    for _ in 0..10_000 {
        let alpha = 10f64.powf(uniform(&mut seed) * 6.0 - 3.0);
        let beta = alpha * alpha / 4.0 * (0.999 * uniform(&mut seed)).max(1e-9);
        let n = impulse_norms(alpha, beta);
        if n.roots != Roots::Real {
            continue;
        }
        assert!(n.error_per_speed.contains(alpha / beta), "{alpha} {beta}");
        assert_eq!(n.speed_per_speed, const_interval!(1.0, 1.0));
        assert!(n.error_per_disturbance.contains(1.0 / beta));
        // ∫|h_vd| = 2 sup|h_ed| exactly (one sign change at the peak of |h_ed|).
        assert!(
            !(n.speed_per_disturbance / point(2.0))
                .intersection(n.error_per_initial_speed)
                .is_empty()
        );
    }
}

#[test]
fn each_norm_matches_quadrature_of_its_time_domain_response() {
    for (alpha, beta) in regime_gains() {
        let n = impulse_norms(alpha, beta);
        let t_end = 36.0 / slow_rate(alpha, beta);
        let fast = alpha.max(beta.sqrt());
        let cells = ((t_end * fast * 40.0) as usize).clamp(20_000, 400_000);
        let pick = [
            |r: (Real, Real, Real, Real)| r.0,
            |r: (Real, Real, Real, Real)| r.1,
            |r: (Real, Real, Real, Real)| r.2,
            |r: (Real, Real, Real, Real)| r.3,
        ];
        let encl = [
            n.error_per_speed,
            n.error_per_disturbance,
            n.speed_per_speed,
            n.speed_per_disturbance,
        ];
        for (which, (f, e)) in pick.iter().zip(encl).enumerate() {
            let (quad, peak) = quadrature(|t| f(responses(alpha, beta, t)), t_end, cells);
            let tol = 1e-7 * quad;
            assert!(
                e.inf() - tol <= quad && quad <= e.sup() + tol,
                "α {alpha} β {beta} response {which}: {e:?} vs quadrature {quad}"
            );
            assert!(
                e.wid() <= 1e-10 * quad,
                "α {alpha} β {beta} {which}: wide {e:?}"
            );
            if which == 1 {
                // The grid misses the true maximum by O((dt · rate)²) relative.
                let sup = n.error_per_initial_speed;
                let grid = (t_end / cells as Real * fast).powi(2).max(1e-9);
                assert!(
                    peak <= sup.sup() * (1.0 + 1e-12) && peak >= sup.inf() * (1.0 - grid),
                    "α {alpha} β {beta}: sup|h_ed| {sup:?} vs grid max {peak}"
                );
            }
        }
        // sup|h_vd| = h_vd(0) = 1 (energy: ½v² + ½βe² does not increase).
        assert_eq!(responses(alpha, beta, 0.0).3, 1.0);
    }
}

#[test]
fn the_closed_forms_are_continuous_across_the_repeated_root() {
    let at = |beta: Real| impulse_norms(2.0, beta);
    let mid = at(1.0);
    assert_eq!(mid.roots, Roots::Repeated);
    // At σ = 1: ∫|h_vd| = 2/e, sup|h_ed| = 1/e, ∫|h_ew| = 2, ∫|h_ed| = ∫|h_vw| = 1.
    assert!(
        mid.speed_per_disturbance
            .contains(2.0 / std::f64::consts::E)
    );
    assert!(mid.error_per_speed.contains(2.0) && mid.speed_per_speed.contains(1.0));
    for eps in [1e-15, 1e-12, 1e-9, 1e-6] {
        for beta in [1.0 - eps, 1.0 + eps] {
            let n = at(beta);
            for (a, b) in [
                (n.error_per_speed, mid.error_per_speed),
                (n.error_per_disturbance, mid.error_per_disturbance),
                (n.speed_per_speed, mid.speed_per_speed),
                (n.speed_per_disturbance, mid.speed_per_disturbance),
                (n.error_per_initial_speed, mid.error_per_initial_speed),
            ] {
                assert!(
                    (a.mid() - b.mid()).abs() <= 10.0 * eps.sqrt() + 1e-14,
                    "{beta}"
                );
                assert!(a.wid() <= 1e-13, "{beta}: {a:?}");
            }
        }
    }
    assert_eq!(at(1.0 + 1e-17).roots, Roots::Repeated); // β rounds to 1
    assert!(matches!(
        at(1.0 + 2e-16).roots,
        Roots::Complex | Roots::NearRepeated
    ));
}

#[test]
fn norms_of_bad_gains_are_unknown_not_a_panic() {
    for (a, b) in [
        (0.0, 1.0),
        (1.0, -1.0),
        (Real::NAN, 1.0),
        (1.0, Real::INFINITY),
    ] {
        assert_eq!(impulse_norms(a, b).error_per_speed.sup(), Real::INFINITY);
    }
    // Extreme but valid: β/α² below the float range, and the reverse.
    let n = impulse_norms(1e200, 1e-200);
    assert!(n.error_per_speed.inf() > 0.0);
    let n = impulse_norms(1e-200, 1e200);
    assert!(n.speed_per_speed.inf() > 1.0);
    let c = class(5.0, 0.0, 0.0, 0.5);
    assert!(analyse_peak(&c, -1.0, 1.0, 0.0).is_err());
    assert!(analyse_peak(&c, 1.0, 1.0, Real::NAN).is_err());
}

#[test]
fn certified_gains_never_beat_the_reversal_limit() {
    let mut seed = 0x1357_9bdf_2468_ace0;
    let mut certified = 0;
    for _ in 0..20_000 {
        let mu = 1.0 + 19.0 * uniform(&mut seed);
        let delta = mu * 0.6 * uniform(&mut seed);
        let rho = 0.1 + 1.9 * uniform(&mut seed);
        let c = class(mu, delta, 0.0, rho);
        let alpha = 10f64.powf(uniform(&mut seed) * 3.0 - 1.0);
        let beta = 10f64.powf(uniform(&mut seed) * 4.0 - 1.0);
        let a = analyse_peak(&c, alpha, beta, 0.0).unwrap();
        if a.verdict.is_certified() {
            certified += 1;
            assert!(
                a.epsilon_pp >= a.reversal_limit,
                "μ {mu} Δ {delta} ρ {rho} α {alpha} β {beta}: {} < {}",
                a.epsilon_pp,
                a.reversal_limit
            );
        }
    }
    assert!(certified > 200, "only {certified} certified");
}

#[test]
fn epsilon_scales_exactly_as_the_laws_say() {
    // (μ, Δ) → k(μ, Δ), (α, β) → (kα, k²β): ε_pp → ε_pp/k, sup W unchanged.
    // ω → cω, (α, β) → (α/c, β/c²): ε_pp → c² ε_pp, sup W → c sup W.
    // Both follow from den_k(s) = k² den(s/k): h_ew,k(t) = h_ew(kt), h_ed,k(t) =
    // h_ed(kt)/k, h_vw,k(t) = k h_vw(kt), h_vd,k(t) = h_vd(kt).
    let base = class(5.0, 0.5, 0.0, 0.5);
    for (alpha, beta) in regime_gains() {
        let e = peak_enclosures(&base, alpha, beta, 0.0);
        for k in [0.5, 3.0, 10.0] {
            let ck = class(5.0 * k, 0.5 * k, 0.0, 0.5);
            let ek = peak_enclosures(&ck, k * alpha, k * k * beta, 0.0);
            let rel = |a: Interval, b: Real| (a.mid() - b).abs() / b;
            assert!(
                rel(ek.epsilon_pp, e.epsilon_pp.mid() / k) < 1e-9,
                "{alpha} {beta} {k}"
            );
            assert!(
                rel(ek.speed_peak, e.speed_peak.mid()) < 1e-9,
                "{alpha} {beta} {k}"
            );
            let cc = class(5.0, 0.5, 0.0, 0.5 * k);
            let ec = peak_enclosures(&cc, alpha / k, beta / (k * k), 0.0);
            assert!(
                rel(ec.epsilon_pp, e.epsilon_pp.mid() * k * k) < 1e-9,
                "{alpha} {beta}"
            );
            assert!(
                rel(ec.speed_peak, e.speed_peak.mid() * k) < 1e-9,
                "{alpha} {beta}"
            );
            // The verdict is invariant: the levels scale the same way.
            let v = |c: &VehicleClass, a: Real, b: Real| {
                analyse_peak(c, a, b, 0.0).unwrap().verdict.is_certified()
            };
            let v0 = v(&base, alpha, beta);
            assert_eq!(v(&ck, k * alpha, k * k * beta), v0);
            assert_eq!(v(&cc, alpha / k, beta / (k * k)), v0);
        }
    }
}

#[test]
fn the_aligned_disturbance_sign_is_the_sign_of_h_ed() {
    for (alpha, beta) in regime_gains() {
        let half = disturbance_half_period(alpha, beta);
        let complex = beta > alpha * alpha / 4.0 * (1.0 + 1e-9);
        let real = beta < alpha * alpha / 4.0 * (1.0 - 1e-9);
        assert!(!complex || half.is_some(), "{alpha} {beta}");
        assert!(!real || half.is_none(), "{alpha} {beta}");
        let scale = 1.0 / slow_rate(alpha, beta);
        let mut seed = 0x5eed_0f00_d15c_0001;
        for _ in 0..2000 {
            let peak = 30.0 * scale * uniform(&mut seed);
            let t = peak * uniform(&mut seed);
            let h = responses(alpha, beta, peak - t).1;
            // Skip the neighbourhood of a zero, where the float responses may differ.
            let near_zero = half.is_some_and(|p| {
                let x = (peak - t) / p;
                (x - x.round()).abs() < 1e-9 * (1.0 + x)
            });
            if near_zero || h == 0.0 {
                continue;
            }
            let s = aligned_disturbance_sign(alpha, beta, peak, t);
            assert_eq!(s, h.signum(), "α {alpha} β {beta} T {peak} t {t}");
        }
        // Past T: the pattern's period 2π/ν (constant with real roots).
        let s = |t: Real| aligned_disturbance_sign(alpha, beta, 1.0, t);
        let period = half.map_or(1.0, |p| 2.0 * p);
        for t in [0.1, 0.37, 0.9] {
            assert_eq!(s(t), s(t + period), "α {alpha} β {beta}");
        }
    }
    assert_eq!(disturbance_half_period(0.0, 1.0), None);
    assert_eq!(disturbance_half_period(1.0, Real::NAN), None);
    assert_eq!(
        aligned_disturbance_sign(1.0, 100.0, Real::INFINITY, 0.0),
        -1.0
    );
}

/// Runs the scalar saturated loop (8) from rest with piecewise-constant inputs
/// `w`, `d` (RK4, steps landing on every switch), returning `(e(T), max|e|, max|v|)`.
fn saturated_run(
    alpha: Real,
    beta: Real,
    levels: (Real, Real),
    t_end: Real,
    input: impl Fn(Real) -> (Real, Real),
    switches: &[Real],
    dt: Real,
) -> (Real, Real, Real) {
    let (v_bar, e_bar) = levels;
    let field = |e: Real, v: Real, w: Real, d: Real| {
        (
            w - v,
            -alpha * v.clamp(-v_bar, v_bar) + beta * e.clamp(-e_bar, e_bar) + d,
        )
    };
    let (mut e, mut v, mut t) = (0.0, 0.0, 0.0);
    let (mut max_e, mut max_v) = (0.0_f64, 0.0_f64);
    let mut edges: Vec<Real> = switches
        .iter()
        .copied()
        .filter(|&s| s > 0.0 && s < t_end)
        .collect();
    edges.push(t_end);
    edges.sort_by(Real::total_cmp);
    for &edge in &edges {
        let (w, d) = input(0.5 * (t + edge));
        let steps = ((edge - t) / dt).ceil().max(1.0) as usize;
        let h = (edge - t) / steps as Real;
        for _ in 0..steps {
            let k1 = field(e, v, w, d);
            let k2 = field(e + 0.5 * h * k1.0, v + 0.5 * h * k1.1, w, d);
            let k3 = field(e + 0.5 * h * k2.0, v + 0.5 * h * k2.1, w, d);
            let k4 = field(e + h * k3.0, v + h * k3.1, w, d);
            e += h / 6.0 * (k1.0 + 2.0 * k2.0 + 2.0 * k3.0 + k4.0);
            v += h / 6.0 * (k1.1 + 2.0 * k2.1 + 2.0 * k3.1 + k4.1);
            max_e = max_e.max(e.abs());
            max_v = max_v.max(v.abs());
        }
        t = edge;
    }
    (e, max_e, max_v)
}

#[test]
fn the_aligned_input_reaches_epsilon_pp_through_the_saturated_loop() {
    // Gains that certify, complex and real roots.
    for (mu, delta, rho, alpha, beta) in [
        (10.0, 0.5, 0.3, 4.0, 20.0),
        (10.0, 1.0, 0.3, 6.0, 4.0),
        (5.0, 0.0, 0.2, 3.0, 9.0),
    ] {
        let c = class(mu, delta, 0.0, rho);
        let a = analyse_peak(&c, alpha, beta, 0.0).unwrap();
        assert!(a.verdict.is_certified(), "{a:?}");
        let t_end = 40.0 / slow_rate(alpha, beta);
        // Zeros of h_ew and h_ed (complex roots only; with real roots they keep a sign).
        let sigma = alpha / 2.0;
        let mut switches = Vec::new();
        if beta > sigma * sigma {
            let nu = (beta - sigma * sigma).sqrt();
            let phi = nu.atan2(sigma);
            for k in 1..((t_end * nu / std::f64::consts::PI) as usize + 2) {
                let k = k as Real * std::f64::consts::PI;
                switches.push(t_end - (k - phi) / nu);
                switches.push(t_end - k / nu);
            }
        }
        // The disturbance stays strictly inside its bound, as ‖d‖ < Δ asks.
        let d_max = delta * (1.0 - 1e-9);
        let input = |tau: Real| {
            let r = responses(alpha, beta, t_end - tau);
            (rho * r.0.signum(), d_max * r.1.signum())
        };
        let levels = (a.speed_bound, a.error_saturation);
        let (e_end, max_e, max_v) = saturated_run(
            alpha,
            beta,
            levels,
            t_end,
            input,
            &switches,
            1e-3 / alpha.max(beta.sqrt()),
        );
        assert!(
            max_e < a.error_saturation && max_v < a.speed_bound,
            "left Ω: {a:?}"
        );
        // RK4's own error (about 1e-14 here) is the only room allowed above ε_pp.
        let slack = 1.0 + 1e-9;
        assert!(
            max_e <= a.epsilon_pp * slack && max_v <= a.speed_peak * slack,
            "{max_e} {max_v} vs {a:?}"
        );
        assert!(
            e_end >= a.epsilon_pp * (1.0 - 1e-3),
            "μ {mu} α {alpha} β {beta}: e(T) = {e_end} vs ε_pp = {}",
            a.epsilon_pp
        );
        // Random bang-bang and sinusoidal inputs never exceed ε_pp.
        let mut seed = 0xabcd_ef01_2345_6789;
        for run in 0..20 {
            let period = 0.1 + 3.0 * uniform(&mut seed);
            let phase = uniform(&mut seed) * period;
            let sign = if uniform(&mut seed) < 0.5 { -1.0 } else { 1.0 };
            let switches: Vec<Real> = (0..200).map(|j| phase + j as Real * period / 2.0).collect();
            let input = |tau: Real| {
                let s = ((tau - phase) / (period / 2.0)).floor() as i64;
                let bang = if s.rem_euclid(2) == 0 { 1.0 } else { -1.0 };
                if run % 2 == 0 {
                    (rho * bang, sign * d_max * bang)
                } else {
                    let x = (std::f64::consts::TAU * tau / period).sin();
                    (rho * x, -sign * d_max * x)
                }
            };
            let (_, max_e, _) =
                saturated_run(alpha, beta, levels, 20.0, input, &switches, 2e-3 / alpha);
            assert!(
                max_e <= a.epsilon_pp * slack,
                "run {run}: {max_e} > {}",
                a.epsilon_pp
            );
        }
    }
}

#[test]
fn the_paper_gains_lie_outside_the_linear_regime() {
    // Sec. VI: m = 2 kg, μ = 12.5, ρ = 0.5, α = 8.9, β = 80 (PEAK.md: sup E > ε̄ = 0.078 m).
    let c = class(12.5, 0.0, 0.0, 0.5);
    let a = analyse_peak(&c, 8.9, 80.0, 0.0).unwrap();
    assert!(matches!(a.verdict, Verdict::Violated { .. }), "{a:?}");
    assert!(a.epsilon_pp > a.error_saturation);
    assert!(
        a.verdict
            .reason()
            .unwrap()
            .contains("outside the linear regime")
    );
    assert_eq!(a.roots, Roots::Complex);
}

#[test]
fn an_initial_speed_adds_the_transient_peak_and_may_leave_the_verdict_open() {
    let c = class(10.0, 0.5, 0.0, 0.3);
    let rest = analyse_peak(&c, 4.0, 20.0, 0.0).unwrap();
    assert!(rest.verdict.is_certified());
    let moving = analyse_peak(&c, 4.0, 20.0, 0.1).unwrap();
    assert!(moving.epsilon_pp > rest.epsilon_pp && moving.speed_peak > rest.speed_peak);
    let sup = impulse_norms(4.0, 20.0).error_per_initial_speed.sup();
    assert!(moving.epsilon_pp <= rest.epsilon_pp + 0.1 * sup * (1.0 + 1e-12));
    // v₀ ≥ v̄ breaks the start hypothesis.
    let fast = analyse_peak(&c, 4.0, 20.0, rest.speed_bound).unwrap();
    assert!(matches!(fast.verdict, Verdict::Violated { .. }));
    // Just below v̄ the loose v₀ term crosses v̄ though the start lies inside Ω.
    let near = analyse_peak(&c, 4.0, 20.0, rest.speed_bound * 0.999).unwrap();
    assert!(
        matches!(near.verdict, Verdict::Inconclusive { .. }),
        "{near:?}"
    );
}

#[test]
fn the_aligned_motion_sign_is_the_sign_of_h_ew_and_flips_at_its_switches() {
    for (alpha, beta) in regime_gains() {
        let scale = 1.0 / slow_rate(alpha, beta);
        let mut seed = 0x5eed_0f00_d15c_0002;
        for _ in 0..2000 {
            let peak = 30.0 * scale * uniform(&mut seed);
            let t = peak * uniform(&mut seed);
            let h = responses(alpha, beta, peak - t).0;
            // Skip the neighbourhood of a zero, where the float responses may differ.
            if h.abs() < 1e-9 * (-slow_rate(alpha, beta) * (peak - t)).exp() {
                continue;
            }
            let s = aligned_motion_sign(alpha, beta, peak, t);
            assert_eq!(s, h.signum(), "α {alpha} β {beta} T {peak} t {t}");
        }
        // The switches up to 2T: the sign is constant between two and flips at each.
        let peak = 10.0 * scale;
        let switches =
            aligned_motion_switches(alpha, beta, peak, 2.0 * peak, 100_000).expect("few");
        let s = |t: Real| aligned_motion_sign(alpha, beta, peak, t);
        let mut ends = vec![0.0];
        ends.extend(&switches);
        ends.push(2.0 * peak);
        for w in ends.windows(2) {
            let (a, b) = (w[0], w[1]);
            assert!(a < b, "ascending: {a} {b}");
            let mid = s(0.5 * (a + b));
            for f in [0.01, 0.3, 0.7, 0.99] {
                assert_eq!(s(a + f * (b - a)), mid, "α {alpha} β {beta} in ({a}, {b})");
            }
        }
        for w in ends.windows(3) {
            assert_ne!(
                s(0.5 * (w[0] + w[1])),
                s(0.5 * (w[1] + w[2])),
                "α {alpha} β {beta}: no flip at {}",
                w[1]
            );
        }
        if disturbance_half_period(alpha, beta).is_none() {
            assert!(switches.is_empty() && s(0.3 * peak) == 1.0);
        }
        // Too many switches are refused (none is never too many).
        let far = aligned_motion_switches(alpha, beta, peak, 1e9 * peak, 10);
        if switches.is_empty() {
            assert_eq!(far, Some(Vec::new()));
        } else {
            assert_eq!(far, None, "α {alpha} β {beta}");
        }
    }
}
