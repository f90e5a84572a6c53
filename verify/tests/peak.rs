//! The peak certificate's ε_pp is the worst case, shown not claimed: the aligned
//! worst-case input, run through the sim crate's saturated tracker (8), comes
//! within 1e-3 of ε_pp from below, and ten thousand random admissible inputs never
//! exceed it.
//!
//! The loop is integrated with classical RK4 at a step that resolves the inputs'
//! switches; the continuous-time loop is the one the certificate is for (the
//! engine's 1 kHz hold is measured in the design crate's sampled-loop checks).

use tether_design::{ClassParams, DesignOptions, VehicleClass, analyse_peak, optimise};
use tether_sim::Vector;
use tether_sim::controllers::{TrackerGains, tracker_input};

type V = Vector<2>;

/// The impulse responses h_ew = L⁻¹[(s+α)/den] and h_ed = L⁻¹[−1/den], in floats.
fn responses(alpha: f64, beta: f64, t: f64) -> (f64, f64) {
    let disc = alpha * alpha - 4.0 * beta;
    if disc > 0.0 {
        let root = disc.sqrt();
        let (r1, r2) = (0.5 * (-alpha + root), 0.5 * (-alpha - root));
        let (e1, e2) = ((r1 * t).exp(), (r2 * t).exp());
        (
            ((r1 + alpha) * e1 - (r2 + alpha) * e2) / (r1 - r2),
            -(e1 - e2) / (r1 - r2),
        )
    } else {
        let (sigma, nu) = (0.5 * alpha, (0.5 * (-disc).sqrt()).max(1e-300));
        let decay = (-sigma * t).exp();
        let (s, c) = (nu * t).sin_cos();
        (decay * (c + sigma / nu * s), -decay * s / nu)
    }
}

/// Integrates the saturated loop `ṗ = w(t)`, `q̈ = u + d(t)` from rest with
/// p(0) = q(0) = 0 and returns the largest ‖q − p‖ seen and the final one.
fn run(
    gains: &TrackerGains,
    end: f64,
    dt: f64,
    input: &mut dyn FnMut(f64, V, V) -> (V, V),
) -> (f64, f64) {
    let (mut p, mut q, mut v) = (V::zeros(), V::zeros(), V::zeros());
    let mut worst = 0.0f64;
    let steps = (end / dt).ceil() as usize;
    for k in 0..steps {
        let t = k as f64 * dt;
        // Inputs held over the step (sampled at its middle): piecewise constant.
        let (w, d) = input(t + 0.5 * dt, p - q, v);
        let f = |p: V, q: V, v: V| (w, v, tracker_input(&q, &v, &p, gains) + d);
        let (a1, b1, c1) = f(p, q, v);
        let (a2, b2, c2) = f(
            p + a1 * (0.5 * dt),
            q + b1 * (0.5 * dt),
            v + c1 * (0.5 * dt),
        );
        let (a3, b3, c3) = f(
            p + a2 * (0.5 * dt),
            q + b2 * (0.5 * dt),
            v + c2 * (0.5 * dt),
        );
        let (a4, b4, c4) = f(p + a3 * dt, q + b3 * dt, v + c3 * dt);
        p += (a1 + a2 * 2.0 + a3 * 2.0 + a4) * (dt / 6.0);
        q += (b1 + b2 * 2.0 + b3 * 2.0 + b4) * (dt / 6.0);
        v += (c1 + c2 * 2.0 + c3 * 2.0 + c4) * (dt / 6.0);
        worst = worst.max((p - q).norm());
    }
    (worst, (p - q).norm())
}

/// Classes and gains: Prop. 3's optimal design (complex roots for these) and two
/// hand-picked pairs, one with real roots.
fn cases() -> Vec<(ClassParams, f64, f64)> {
    let class = |mu, delta, vd, rho| ClassParams {
        accel_bound: mu,
        disturbance_bound: delta,
        desired_speed_bound: vd,
        planner_speed: rho,
        sigma: 1.0,
        gamma: 0.05,
    };
    let mut out = Vec::new();
    for p in [class(12.5, 0.0, 0.0, 0.5), class(12.5, 1.0, 0.2, 0.5)] {
        let vc = VehicleClass::new(p, "").unwrap();
        let g = optimise(&vc, &DesignOptions::default())
            .unwrap()
            .analysis
            .gains;
        out.push((p, g.alpha, g.beta));
    }
    out.push((class(12.5, 1.0, 0.2, 0.5), 6.0, 8.0)); // real roots: α² = 36 > 4β = 32
    out
}

#[test]
fn the_aligned_worst_case_reaches_epsilon_pp_from_below() {
    for (p, alpha, beta) in cases() {
        let vc = VehicleClass::new(p, "").unwrap();
        let peak = analyse_peak(&vc, alpha, beta, 0.0).unwrap();
        assert!(
            peak.verdict.is_certified(),
            "{p:?} {alpha} {beta}: {:?}",
            peak.verdict
        );
        let gains = TrackerGains::new(alpha, beta, p.accel_bound, p.disturbance_bound);
        let omega = p.desired_speed_bound + p.planner_speed;
        let delta = p.disturbance_bound * (1.0 - 1e-12); // ‖d‖ < Δ
        let end = 40.0 / (0.5 * alpha).min(beta / alpha);
        let ux = V::new(1.0, 0.0);
        let mut aligned = |t: f64, _e: V, _v: V| {
            let (hw, hd) = responses(alpha, beta, end - t);
            (ux * (omega * hw.signum()), ux * (delta * hd.signum()))
        };
        let (worst, last) = run(&gains, end, 2e-5 * end, &mut aligned);
        let eps = peak.epsilon_pp;
        assert!(worst <= eps * (1.0 + 1e-9), "{worst} > {eps}");
        assert!(
            last >= eps * (1.0 - 1e-3),
            "{p:?} α {alpha} β {beta}: {last} < {eps}(1 − 1e-3)"
        );
    }
}

mod common;

/// A random unit vector of the plane.
fn unit(rng: &mut common::Rng) -> V {
    let [x, y] = rng.unit();
    V::new(x, y)
}

#[test]
fn ten_thousand_random_inputs_never_exceed_epsilon_pp() {
    let cases = cases();
    let mut rng = common::Rng(0x9e37_79b9_7f4a_7c15);
    for run_index in 0..10_000 {
        let (p, alpha, beta) = cases[run_index % cases.len()];
        let vc = VehicleClass::new(p, "").unwrap();
        let eps = analyse_peak(&vc, alpha, beta, 0.0).unwrap().epsilon_pp;
        let gains = TrackerGains::new(alpha, beta, p.accel_bound, p.disturbance_bound);
        let omega = p.desired_speed_bound + p.planner_speed;
        let delta = p.disturbance_bound * (1.0 - 1e-12);
        let end = 6.0;
        let kind = run_index % 4;
        let (freq, phase, dir, turn) = (
            0.1 + 5.0 * rng.next(),
            std::f64::consts::TAU * rng.next(),
            unit(&mut rng),
            4.0 * (rng.next() - 0.5),
        );
        let switches: Vec<(f64, V)> = (0..12)
            .map(|_| (end * rng.next(), unit(&mut rng)))
            .collect();
        let mut input = |t: f64, e: V, _v: V| {
            let w = match kind {
                // Bang-bang: full speed, direction switching at random times.
                0 => {
                    let mut d = dir;
                    for &(at, u) in &switches {
                        if t >= at {
                            d = u;
                        }
                    }
                    d * omega
                }
                // A sinusoid along a random axis.
                1 => dir * (omega * (freq * t + phase).sin()),
                // Random turns at full speed.
                2 => {
                    let a = phase + turn * t + (freq * t).sin();
                    V::new(a.cos(), a.sin()) * omega
                }
                // Reversals at a random period.
                _ => dir * (omega * (freq * t + phase).sin().signum()),
            };
            // An adversarial disturbance: push the error outward.
            let n = e.norm();
            let d = if n > 0.0 {
                e * (-delta / n)
            } else {
                dir * delta
            };
            (w, d)
        };
        let (worst, _) = run(&gains, end, 2e-3, &mut input);
        assert!(
            worst <= eps * (1.0 + 1e-6),
            "run {run_index} (kind {kind}): {worst} > {eps}"
        );
    }
}

#[test]
fn outside_the_linear_regime_the_certificate_says_so_and_it_is_right_to() {
    // α = 9, β = 12 for this class: the worst case from rest leaves Ω.
    let p = ClassParams {
        accel_bound: 12.5,
        disturbance_bound: 1.0,
        desired_speed_bound: 0.2,
        planner_speed: 0.5,
        sigma: 1.0,
        gamma: 0.05,
    };
    let vc = VehicleClass::new(p, "").unwrap();
    let peak = analyse_peak(&vc, 9.0, 12.0, 0.0).unwrap();
    let reason = peak.verdict.reason().unwrap_or_default().to_owned();
    assert!(reason.contains("outside the linear regime"), "{reason}");
    // And the saturated loop does exceed the linear worst case for some input.
    let gains = TrackerGains::new(9.0, 12.0, p.accel_bound, p.disturbance_bound);
    let ux = V::new(1.0, 0.0);
    let mut reversals = |t: f64, e: V, _v: V| {
        let n = e.norm();
        let d = if n > 0.0 {
            e * (-0.999 / n)
        } else {
            ux * 0.999
        };
        (ux * (0.7 * (1.3 * t).sin().signum()), d)
    };
    let (worst, _) = run(&gains, 8.0, 1e-3, &mut reversals);
    assert!(worst > peak.epsilon_pp, "{worst} ≤ {}", peak.epsilon_pp);
}

/// The engine holds u for a control period h (1 kHz shipped). The certificate is
/// for continuous time; here the hold's effect is measured on the continuous
/// worst-case input: through the held loop it moves the final error by about 1e-4
/// relative at 1 kHz and 1e-2 at 20 Hz (α = 4, β = 6: ε_pp 0.65354, held 0.65346
/// and 0.64818 m when this test was written). That input is not the held loop's
/// own worst case, which a sampled certificate (the lifted system's L1 norm) must
/// bound; until then the held loop's guarantee is the design crate's δ_h rule.
#[test]
fn the_one_kilohertz_hold_moves_the_worst_case_by_under_one_percent() {
    // Complex roots (α² = 16 < 4β = 24), so the aligned input reverses.
    let (p, alpha, beta) = (cases()[1].0, 4.0, 6.0);
    let vc = VehicleClass::new(p, "").unwrap();
    let peak = analyse_peak(&vc, alpha, beta, 0.0).unwrap();
    assert!(peak.verdict.is_certified(), "{:?}", peak.verdict);
    let eps = peak.epsilon_pp;
    let gains = TrackerGains::new(alpha, beta, p.accel_bound, p.disturbance_bound);
    let omega = p.desired_speed_bound + p.planner_speed;
    let end = 40.0 / (0.5 * alpha).min(beta / alpha);
    let held = |h: f64| {
        let steps = (end / h).ceil() as usize;
        let (mut pp, mut q, mut v) = (V::zeros(), V::zeros(), V::zeros());
        let ux = V::new(1.0, 0.0);
        for k in 0..steps {
            let u = tracker_input(&q, &v, &pp, &gains);
            // Within the period: u held, w switching at the response's zeros; 50
            // exact sub-steps (the motion is a polynomial between switches).
            let sub = h / 50.0;
            for j in 0..50 {
                let t = k as f64 * h + (j as f64 + 0.5) * sub;
                let (hw, hd) = responses(alpha, beta, end - t);
                let w = ux * (omega * hw.signum());
                let a = u + ux * (p.disturbance_bound * (1.0 - 1e-12) * hd.signum());
                pp += w * sub;
                q += v * sub + a * (0.5 * sub * sub);
                v += a * sub;
            }
        }
        (pp - q).norm()
    };
    let (khz, slow) = (held(1e-3), held(5e-2));
    eprintln!("ε_pp {eps}: held at 1 kHz {khz}, at 20 Hz {slow}");
    assert!(
        (khz - eps).abs() <= 1e-2 * eps,
        "1 kHz: {khz} vs ε_pp {eps}"
    );
    assert!(
        (slow - eps).abs() > (khz - eps).abs(),
        "20 Hz: {slow}, 1 kHz {khz}, ε_pp {eps}"
    );
}

#[test]
fn the_sampled_certificate_tends_to_the_continuous_one_and_bounds_the_held_loop() {
    use tether_design::enclosure::point;
    use tether_design::sampled_peak;
    let (p, alpha, beta) = (cases()[1].0, 4.0, 6.0);
    let vc = VehicleClass::new(p, "").unwrap();
    let eps = analyse_peak(&vc, alpha, beta, 0.0).unwrap().epsilon_pp;
    let omega = point(p.desired_speed_bound + p.planner_speed);
    let delta = point(p.disturbance_bound);
    let fine = sampled_peak(alpha, beta, 1e-4, omega, delta).unwrap();
    assert!(
        (fine.epsilon.sup() - eps).abs() <= 2e-3 * eps,
        "{:?} vs {eps}",
        fine.epsilon
    );
    let khz = sampled_peak(alpha, beta, 1e-3, omega, delta).unwrap();
    let slow = sampled_peak(alpha, beta, 5e-2, omega, delta).unwrap();
    eprintln!(
        "ε_pp {eps}; sampled: 10 kHz {:?}, 1 kHz {:?}, 20 Hz {:?}",
        fine.epsilon, khz.epsilon, slow.epsilon
    );
    // At 1 kHz the held loop's certified worst case is within 1e-4 of the
    // continuous one; every certified ε is at least its samples' error.
    assert!(
        (khz.epsilon.sup() - eps).abs() < 1e-4 * eps,
        "{:?} vs {eps}",
        khz.epsilon
    );
    for c in [&fine, &khz, &slow] {
        assert!(c.epsilon.sup() >= c.sample_error.sup());
    }
    // Random inputs through the held loop never exceed the 20 Hz certificate.
    let h = 5e-2;
    let gains = TrackerGains::new(alpha, beta, p.accel_bound, p.disturbance_bound);
    let mut rng = common::Rng(0x7777_1234_abcd_0001);
    for _ in 0..300 {
        let (freq, phase, dir) = (
            0.1 + 5.0 * rng.next(),
            std::f64::consts::TAU * rng.next(),
            unit(&mut rng),
        );
        let (mut pp, mut q, mut v) = (V::zeros(), V::zeros(), V::zeros());
        let mut worst = 0.0f64;
        for k in 0..200 {
            let u = tracker_input(&q, &v, &pp, &gains);
            let sub = h / 20.0;
            for j in 0..20 {
                let t = k as f64 * h + (j as f64 + 0.5) * sub;
                let w = dir * (0.7 * (freq * t + phase).sin().signum());
                let e = pp - q;
                let d = if e.norm() > 0.0 {
                    e * (-0.999_999 / e.norm())
                } else {
                    dir * 0.999_999
                };
                let a = u + d;
                pp += w * sub;
                q += v * sub + a * (0.5 * sub * sub);
                v += a * sub;
                worst = worst.max((pp - q).norm());
            }
        }
        assert!(
            worst <= slow.epsilon.sup() * (1.0 + 1e-9),
            "{worst} > {:?}",
            slow.epsilon
        );
    }
}

/// The sampled certificate's formulas against the held loop itself: the input
/// aligned with the kernel of the error at sample m (w per period, d within each
/// period), computed in floats from Φ's powers, drives the sim's held tracker to
/// within 1e-3 of the certified sample error, from below.
#[test]
fn the_sampled_worst_case_is_reached_by_its_aligned_input() {
    use tether_design::enclosure::point;
    use tether_design::sampled_peak;
    let (p, alpha, beta) = (cases()[1].0, 4.0, 6.0);
    let (omega, delta, h) = (0.7, p.disturbance_bound, 5e-2);
    let cert = sampled_peak(alpha, beta, h, point(omega), point(delta)).unwrap();
    let phi = [
        1.0 - beta * h * h / 2.0,
        -h + alpha * h * h / 2.0,
        beta * h,
        1.0 - alpha * h,
    ];
    let m = 600;
    // (p_k, q_k) = first row of Φ^k: c = (1, 0) at a sample.
    let mut rows = Vec::with_capacity(m);
    let (mut r0, mut r1) = (1.0, 0.0);
    for _ in 0..m {
        rows.push((r0, r1));
        (r0, r1) = (r0 * phi[0] + r1 * phi[2], r0 * phi[1] + r1 * phi[3]);
    }
    let gains = TrackerGains::new(alpha, beta, p.accel_bound, p.disturbance_bound);
    let ux = V::new(1.0, 0.0);
    let (mut pp, mut q, mut v) = (V::zeros(), V::zeros(), V::zeros());
    let sub = 400;
    for j in 0..m {
        let (pk, qk) = rows[m - 1 - j];
        let u = tracker_input(&q, &v, &pp, &gains);
        let dt = h / f64::from(sub);
        for i in 0..sub {
            let r = (f64::from(i) + 0.5) * dt;
            let w = ux * (omega * pk.signum());
            let d = ux * (delta * (1.0 - 1e-12) * (qk - (h - r) * pk).signum());
            let a = u + d;
            pp += w * dt;
            q += v * dt + a * (0.5 * dt * dt);
            v += a * dt;
        }
    }
    let e = (pp - q).norm();
    let bound = cert.sample_error.sup();
    assert!(e <= bound * (1.0 + 1e-9), "{e} > {bound}");
    assert!(e >= bound * (1.0 - 1e-3), "{e} < {bound}(1 − 1e-3)");
}
