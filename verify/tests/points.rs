//! A million random states of each domain never contradict a certified
//! obligation. The states are vectors in 2-D and 3-D (not the obligations' scalar
//! coordinates), so these tests also check the rotation-invariance reductions.
//! Each quantity is evaluated with intervals at the point: a contradiction would be
//! an enclosure whose lower end breaks the bound.

use inari::Interval;
use proptest::prelude::*;
use tether_design::enclosure::point;
use tether_design::{ClassParams, DesignOptions, VehicleClass, optimise, saturation_levels};

const POINTS: usize = 1_000_000;

mod common;
use common::Rng;

fn dot(a: &[Interval], b: &[Interval]) -> Interval {
    a.iter()
        .zip(b)
        .fold(point(0.0), |acc, (x, y)| acc + *x * *y)
}

fn pts(v: &[f64]) -> Vec<Interval> {
    v.iter().map(|&x| point(x)).collect()
}

/// sat_x(v) with intervals.
fn sat(v: &[Interval], x: f64) -> Vec<Interval> {
    let norm = dot(v, v).sqrt();
    if norm.sup() <= x {
        return v.to_vec();
    }
    v.iter().map(|c| *c * point(x) / norm).collect()
}

fn designed() -> (f64, f64, f64, f64, f64) {
    let class = VehicleClass::new(
        ClassParams {
            accel_bound: 12.5,
            disturbance_bound: 1.0,
            desired_speed_bound: 0.2,
            planner_speed: 0.5,
            sigma: 1.0,
            gamma: 0.05,
        },
        "",
    )
    .unwrap();
    let g = optimise(&class, &DesignOptions::default())
        .unwrap()
        .analysis
        .gains;
    (12.5, 1.0, g.alpha, g.beta, 0.0)
}

#[test]
fn a_million_states_respect_the_input_bound() {
    let (mu, delta, alpha, beta, _) = designed();
    let l = saturation_levels(mu, delta, alpha, beta);
    let mut rng = Rng(0x1234_5678_9abc_def1);
    for i in 0..POINTS {
        let n = 2 + i % 2;
        let v = pts(&rng.vector(n, 3.0 * l.speed_bound));
        let e = pts(&rng.vector(n, 3.0 * l.error_saturation));
        let u: Vec<Interval> = sat(&v, l.speed_bound)
            .iter()
            .zip(sat(&e, l.error_saturation))
            .map(|(a, b)| -point(alpha) * *a + point(beta) * b)
            .collect();
        let excess = dot(&u, &u) - point(mu).sqr();
        assert!(excess.inf() <= 0.0, "‖u‖ > μ at {v:?}, {e:?}");
    }
}

#[test]
fn a_million_states_respect_prop1() {
    let (mu, delta, alpha, beta, _) = designed();
    let l = saturation_levels(mu, delta, alpha, beta);
    let mut rng = Rng(0x0fed_cba9_8765_4321);
    for i in 0..POINTS {
        let n = 2 + i % 2;
        // q̇ on the sphere ‖q̇‖ = v̄ (up to rounding, which the check carries).
        let raw = rng.vector(n, 1.0);
        let norm = raw.iter().map(|x| x * x).sum::<f64>().sqrt();
        let qd = pts(&raw
            .iter()
            .map(|x| x / norm * l.speed_bound)
            .collect::<Vec<_>>());
        let e = pts(&rng.vector(n, 3.0 * l.error_saturation));
        let dir = rng.vector(n, 1.0);
        let dn = dir.iter().map(|x| x * x).sum::<f64>().sqrt();
        let size = delta * rng.next();
        let d = pts(&dir.iter().map(|x| x / dn * size).collect::<Vec<_>>());
        let speed = dot(&qd, &qd).sqrt();
        let accel: Vec<Interval> = qd
            .iter()
            .zip(sat(&e, l.error_saturation))
            .zip(&d)
            .map(|((v, s), dk)| -point(alpha) * *v + point(beta) * s + *dk)
            .collect();
        // d/dt ½‖q̇‖² + ‖q̇‖ (Δ − ‖d‖) ≤ 0, the certified form.
        let f = dot(&qd, &accel) + speed * (point(delta) - dot(&d, &d).sqrt());
        assert!(
            f.inf() <= 0.0,
            "Prop. 1 contradicted at {qd:?} {e:?} {d:?}: {f:?}"
        );
    }
}

#[test]
fn a_million_pair_configurations_keep_the_lyapunov_function_non_increasing() {
    use tether_verify::model::{pair_gradient, perturbation_matrix};
    let (rp, big_rp, rho, sigma, gamma) = (0.5, 1.3, 0.5, 1.0, 0.05);
    let (a2, b2) = (point(rp).sqr(), point(big_rp).sqr());
    let mut rng = Rng(0x5555_aaaa_3333_cccc);
    for i in 0..POINTS {
        let n = 2 + i % 2;
        let p1 = rng.vector(n, big_rp);
        let p2 = rng.vector(n, big_rp);
        let s: f64 = p1.iter().zip(&p2).map(|(a, b)| (a - b) * (a - b)).sum();
        if s <= rp * rp * (1.0 + 1e-9) {
            continue;
        }
        let (x1, x2) = (pts(&p1), pts(&p2));
        let mut vdot = point(0.0);
        for (pi, pj) in [(&x1, &x2), (&x2, &x1)] {
            let e = pts(&rng.vector(n, big_rp));
            let g: Vec<Interval> = pair_gradient(pi, pj, a2, b2)
                .iter()
                .zip(&e)
                .map(|(b, e)| *b + *e)
                .collect();
            let l = (0..n).find(|&k| g[k].mid() != 0.0).unwrap_or(0);
            let j = perturbation_matrix(n, l);
            let v: Vec<Interval> = (0..n)
                .map(|r| (0..n).fold(point(0.0), |acc, c| acc + point(j[r * n + c]) * g[c]))
                .collect();
            let vn = dot(&v, &v).sqrt();
            let active = s < big_rp * big_rp && dot(&e, &e).sup() > 0.0;
            let eta: Vec<Interval> = if active && vn.inf() > 0.0 {
                v.iter().map(|c| point(gamma) * *c / vn).collect()
            } else {
                vec![point(0.0); n]
            };
            let push: Vec<Interval> = g.iter().zip(&eta).map(|(a, b)| *a - *b).collect();
            let w: Vec<Interval> = push
                .iter()
                .map(|c| -point(rho) * *c / (dot(&push, &push).sqrt() + point(sigma)))
                .collect();
            vdot += dot(&g, &w);
        }
        // A point evaluation of g·η is a tiny interval around 0, so V̇'s
        // enclosure may reach a hair above 0; a contradiction is a lower end > 0.
        assert!(vdot.inf() <= 0.0, "V̇ > 0 at {p1:?} {p2:?}: {vdot:?}");
    }
}

#[test]
fn a_million_planner_pushes_stay_within_rho() {
    let mut rng = Rng(0x2468_ace0_1357_9bdf);
    for i in 0..POINTS {
        let n = 2 + i % 2;
        let size = 10f64.powf(-6.0 + 18.0 * rng.next());
        let dir = rng.vector(n, 1.0);
        let push = pts(&dir.iter().map(|x| x * size).collect::<Vec<_>>());
        let (rho, sigma) = (
            point(0.05 + 2.0 * rng.next()),
            point(0.1 + 2.0 * rng.next()),
        );
        let norm = dot(&push, &push).sqrt();
        // ‖w − q̇^d‖² = ρ²‖g − η‖²/(‖g − η‖ + σ)² ≤ ρ².
        let w: Vec<Interval> = push.iter().map(|c| rho * *c / (norm + sigma)).collect();
        assert!((dot(&w, &w) - rho.sqr()).inf() <= 0.0, "{push:?}");
    }
}

#[test]
fn a_million_pairs_see_the_barrier_the_obligations_certify() {
    use tether_verify::model::{barrier, pair_gradient};
    let (rp, big_rp) = (0.5, 1.3);
    let (a2, b2) = (point(rp).sqr(), point(big_rp).sqr());
    let mut rng = Rng(0x1111_2222_3333_4444);
    for i in 0..POINTS {
        let n = 2 + i % 2;
        let x = pts(&rng.vector(n, 2.0 * big_rp));
        let y = pts(&rng.vector(n, 2.0 * big_rp));
        let offset: Vec<Interval> = x.iter().zip(&y).map(|(a, b)| *a - *b).collect();
        let s = dot(&offset, &offset);
        if s.inf() <= a2.sup() {
            continue;
        }
        let a = barrier(s, a2, b2);
        if s.inf() >= b2.sup() {
            assert!(a.inf() <= 0.0 && a.sup() >= 0.0, "A ≠ 0 outside R_p: {a:?}");
        } else if s.sup() < b2.inf() {
            assert!(a.sup() > 0.0, "A not positive inside R_p: {a:?}");
            // The gradient points towards the neighbour, and swaps sign with the pair.
            let g = pair_gradient(&x, &y, a2, b2);
            assert!(dot(&g, &offset).inf() <= 0.0, "{g:?}");
            let back = pair_gradient(&y, &x, a2, b2);
            for (f, b) in g.iter().zip(&back) {
                assert!((*f + *b).contains(0.0), "{f:?} {b:?}");
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// (9)'s verdict agrees with the design crate's wherever the design's margin
    /// is clear of rounding.
    #[test]
    fn condition_9_agrees_with_the_design_crate(
        mu in 1.0f64..50.0, dfrac in 0.0f64..0.3, vd in 0.0f64..2.0, rho in 0.05f64..2.0,
        alpha in 0.5f64..40.0, beta in 0.5f64..400.0, lambda in 0.2f64..12.0,
    ) {
        use tether_verify::class::{ClassBox, Controller, Settings, class_obligations};
        let params = ClassParams {
            accel_bound: mu, disturbance_bound: dfrac * mu, desired_speed_bound: vd,
            planner_speed: rho, sigma: 1.0, gamma: 0.05,
        };
        let class = VehicleClass::new(params, "").unwrap();
        let gains = tether_design::Gains::new(alpha, beta, lambda).unwrap();
        let a = tether_design::analyse(&class, gains);
        let settings = Settings::default();
        let b = ClassBox::at(&params);
        let obligations = class_obligations(&b, &Controller::for_class(&b, gains, None, &settings.model), &settings);
        let nine = obligations.iter().find(|o| o.name == "condition-9").unwrap();
        if a.relative_margin > 1e-9 {
            prop_assert!(nine.status.is_certified(), "{:?}", nine.status);
        } else if a.verdict.reason().is_some_and(|r| r.starts_with("(9) fails")) {
            let violated = matches!(nine.status, tether_verify::obligation::Status::Violated { .. });
            prop_assert!(violated, "{:?}", nine.status);
        }
        for name in ["prop3-closed-form", "input-bound", "prop1-speed-invariance"] {
            let o = obligations.iter().find(|o| o.name == name).unwrap();
            prop_assert!(o.status.is_certified(), "{name}: {:?}", o.status);
        }
    }

    /// The optimality bound is a lower bound: no gains that satisfy (9) do better.
    #[test]
    fn no_feasible_gains_beat_the_optimality_bound(
        alpha in 0.5f64..30.0, beta in 0.5f64..200.0, lambda in 0.5f64..10.0,
    ) {
        let class = VehicleClass::new(ClassParams {
            accel_bound: 12.5, disturbance_bound: 1.0, desired_speed_bound: 0.2,
            planner_speed: 0.5, sigma: 1.0, gamma: 0.05,
        }, "").unwrap();
        let best = optimise(&class, &DesignOptions::default()).unwrap().analysis;
        let o = tether_verify::optimality::optimality(&class, &best.gains, 100_000).unwrap();
        prop_assert!(o.lower_bound <= best.epsilon && o.gap <= 1e-4, "{o:?}");
        let a = tether_design::analyse(&class, tether_design::Gains::new(alpha, beta, lambda).unwrap());
        if a.verdict.is_certified() {
            prop_assert!(a.epsilon >= o.lower_bound, "{} < {}", a.epsilon, o.lower_bound);
        }
    }
}
