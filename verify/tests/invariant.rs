//! The invariant-set certificate (`verify/src/invariant.rs`): it certifies the
//! paper's Sec. VI gains, where Prop. 3 and the peak certificate do not; it refuses
//! planted wrong sets; no adversarial input drives an independent float
//! integration of the saturated loop past its ε_inv; and where the peak certificate
//! holds, ε_inv is not below ε_pp (the exact worst case there).

use std::path::Path;

use tether_design::{
    ClassParams, DesignOptions, Team, VehicleClass, optimise_peak, peak_enclosures,
    saturation_levels,
};
use tether_verify::certificate::{Request, certify};
use tether_verify::class::Settings;
use tether_verify::invariant::{
    QuadraticSet, TrackerLoop, certify_set, decide_set, invariant_obligation, worst_rate,
};
use tether_verify::obligation::Status;

const BUDGET: u64 = 100_000;

fn tracker(mu: f64, delta: f64, omega: f64, alpha: f64, beta: f64) -> TrackerLoop {
    let levels = saturation_levels(mu, delta, alpha, beta);
    TrackerLoop {
        alpha,
        beta,
        speed_bound: levels.speed_bound,
        error_saturation: levels.error_saturation,
        agent_speed: omega,
        disturbance_bound: delta,
    }
}

/// The paper's Sec. VI: μ = 12.5 m/s², Δ = 0, ω = ρ = 0.5 m/s, α = 8.9, β = 80.
fn paper() -> TrackerLoop {
    tracker(12.5, 0.0, 0.5, 8.9, 80.0)
}

fn certified(l: &TrackerLoop) -> (QuadraticSet, f64) {
    let (set, status) = certify_set(l, 0.0, BUDGET);
    assert!(status.is_certified(), "{status:?} for {set:?}");
    let set = set.unwrap();
    (set, set.error_bound().sup())
}

// ---------------------------------------------------------------------------
// An independent float integration of the 2-D error system (RK4 on a fixed step,
// the inputs held over each step).

type V2 = [f64; 2];

fn norm(x: V2) -> f64 {
    x[0].hypot(x[1])
}

fn scale(x: V2, k: f64) -> V2 {
    [k * x[0], k * x[1]]
}

fn add(x: V2, y: V2) -> V2 {
    [x[0] + y[0], x[1] + y[1]]
}

/// sat_L(x) = x min(1, L/‖x‖), written anew here (not the sim crate's).
fn sat(x: V2, level: f64) -> V2 {
    let n = norm(x);
    if n > level { scale(x, level / n) } else { x }
}

fn unit(x: V2) -> V2 {
    let n = norm(x);
    if n > 0.0 {
        scale(x, 1.0 / n)
    } else {
        [0.0, 0.0]
    }
}

fn field(l: &TrackerLoop, e: V2, v: V2, w: V2, d: V2) -> (V2, V2) {
    let de = add(w, scale(v, -1.0));
    let dv = add(
        add(
            scale(sat(v, l.speed_bound), -l.alpha),
            scale(sat(e, l.error_saturation), l.beta),
        ),
        d,
    );
    (de, dv)
}

/// An adversary: the inputs (w, d) at time t and state (e, v), within their bounds.
type Adversary<'a> = dyn FnMut(f64, V2, V2) -> (V2, V2) + 'a;

/// The largest ‖e‖ and V/c over `duration` s from rest.
fn run(
    l: &TrackerLoop,
    set: &QuadraticSet,
    adversary: &mut Adversary,
    duration: f64,
) -> (f64, f64) {
    let h = 2e-4;
    let (mut e, mut v) = ([0.0, 0.0], [0.0, 0.0]);
    let value = |e: V2, v: V2| {
        set.p1 * (e[0] * e[0] + e[1] * e[1])
            + 2.0 * set.p2 * (e[0] * v[0] + e[1] * v[1])
            + set.p3 * (v[0] * v[0] + v[1] * v[1])
    };
    let (mut peak, mut level) = (0.0f64, 0.0f64);
    let steps = (duration / h) as usize;
    for k in 0..steps {
        let t = k as f64 * h;
        let (w, d) = adversary(t, e, v);
        assert!(norm(w) <= l.agent_speed * (1.0 + 1e-12));
        assert!(norm(d) <= l.disturbance_bound * (1.0 + 1e-12) + 1e-300);
        let (k1e, k1v) = field(l, e, v, w, d);
        let (k2e, k2v) = field(
            l,
            add(e, scale(k1e, h / 2.0)),
            add(v, scale(k1v, h / 2.0)),
            w,
            d,
        );
        let (k3e, k3v) = field(
            l,
            add(e, scale(k2e, h / 2.0)),
            add(v, scale(k2v, h / 2.0)),
            w,
            d,
        );
        let (k4e, k4v) = field(l, add(e, scale(k3e, h)), add(v, scale(k3v, h)), w, d);
        e = add(
            e,
            scale(
                add(add(k1e, scale(k2e, 2.0)), add(scale(k3e, 2.0), k4e)),
                h / 6.0,
            ),
        );
        v = add(
            v,
            scale(
                add(add(k1v, scale(k2v, 2.0)), add(scale(k3v, 2.0), k4v)),
                h / 6.0,
            ),
        );
        peak = peak.max(norm(e));
        level = level.max(value(e, v) / set.level);
    }
    (peak, level)
}

/// The adversaries: V pushed up along its gradient (bang-bang, w along a =
/// p₁e + p₂v and d along b = p₂e + p₃v), ‖e‖ pushed up greedily, the reversal
/// manoeuvre of PEAK.md, and seeded random switching.
fn adversaries<'a>(l: &'a TrackerLoop, set: &'a QuadraticSet) -> Vec<(String, Box<Adversary<'a>>)> {
    let (w, dd) = (l.agent_speed, l.disturbance_bound);
    let mut out: Vec<(String, Box<Adversary<'a>>)> = Vec::new();
    out.push((
        "V up along ∇V".into(),
        Box::new(move |_, e: V2, v: V2| {
            let a = add(scale(e, set.p1), scale(v, set.p2));
            let b = add(scale(e, set.p2), scale(v, set.p3));
            // From rest ∇V = 0: start along a fixed axis.
            let a = if norm(a) > 0.0 { a } else { [1.0, 0.0] };
            (scale(unit(a), w), scale(unit(b), dd))
        }),
    ));
    out.push((
        "‖e‖ up greedily".into(),
        Box::new(move |_, e: V2, v: V2| {
            let u = if norm(e) > 0.0 { unit(e) } else { [1.0, 0.0] };
            (scale(u, w), scale(unit(scale(v, -1.0)), dd))
        }),
    ));
    for lead in [0.0, 0.5, 1.0, 1.5] {
        // Reverse once the vehicle has matched the agent's velocity (and a lead).
        let mut sign = 1.0;
        out.push((
            format!("reversal, lead {lead}"),
            Box::new(move |_, _e: V2, v: V2| {
                if sign * v[0] >= w * (1.0 - 1e-3) - lead * 1e-3 {
                    sign = -sign;
                }
                ([sign * w, 0.0], [-sign * dd, 0.0])
            }),
        ));
    }
    for period in [0.05, 0.1, 0.2, 0.3, 0.45, 0.7] {
        out.push((
            format!("square wave, period {period} s"),
            Box::new(move |t: f64, _: V2, _: V2| {
                let s = if (t / (0.5 * period)).floor() as i64 % 2 == 0 {
                    1.0
                } else {
                    -1.0
                };
                ([s * w, 0.0], [-s * dd, 0.0])
            }),
        ));
    }
    for seed in 1..=4u64 {
        let mut state = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15);
        let mut current = ([w, 0.0], [0.0, 0.0]);
        out.push((
            format!("random, seed {seed}"),
            Box::new(move |t: f64, _: V2, _: V2| {
                // A new direction every 20 ms (xorshift).
                if (t / 0.02).fract() < 1e-3 {
                    state ^= state << 13;
                    state ^= state >> 7;
                    state ^= state << 17;
                    let th = (state % 10_000) as f64 / 10_000.0 * std::f64::consts::TAU;
                    let ph = ((state >> 20) % 10_000) as f64 / 10_000.0 * std::f64::consts::TAU;
                    current = ([w * th.cos(), w * th.sin()], [dd * ph.cos(), dd * ph.sin()]);
                }
                current
            }),
        ));
    }
    out
}

fn no_adversary_escapes(l: &TrackerLoop, set: &QuadraticSet, eps: f64) -> f64 {
    let mut worst = 0.0f64;
    for (name, mut adversary) in adversaries(l, set) {
        let (peak, level) = run(l, set, adversary.as_mut(), 6.0);
        println!("{name}: max ‖e‖ = {peak:.5} m (ε_inv = {eps:.5}), max V/c = {level:.4}");
        assert!(peak <= eps, "{name}: ‖e‖ reached {peak} > ε_inv = {eps}");
        assert!(level <= 1.0 + 1e-6, "{name}: V/c reached {level}");
        worst = worst.max(peak);
    }
    worst
}

// ---------------------------------------------------------------------------

#[test]
fn the_papers_sec_vi_gains_are_certified_by_an_invariant_set() {
    let l = paper();
    // Neither linear-regime certificate reaches: the linear worst case leaves the
    // region ‖e‖ < ε̄ = 0.078 m.
    let class = VehicleClass::new(
        ClassParams {
            accel_bound: 12.5,
            disturbance_bound: 0.0,
            desired_speed_bound: 0.0,
            planner_speed: 0.5,
            sigma: 1.0,
            gamma: 0.05,
        },
        "",
    )
    .unwrap();
    let enc = peak_enclosures(&class, 8.9, 80.0, 0.0);
    assert!(enc.epsilon_at_rest.inf() > l.error_saturation);
    let (set, eps) = certified(&l);
    println!(
        "paper's gains: {set:?}, ε_inv ≤ {eps} m, ε_pp (not a bound) {:?}",
        enc.epsilon_pp
    );
    // The loop saturates inside the set, the bound is above the reversal limit
    // ω²/μ = 0.02 m and below 0.13 m (the value this search reaches: 0.1222 m).
    assert!(eps > l.error_saturation && eps > 0.02, "{eps}");
    assert!(eps < 0.13, "{eps}");
    let worst = no_adversary_escapes(&l, &set, eps);
    // The tether sim of scenarios/paper-swap.toml reaches 0.0620 m; the adversaries
    // here are stronger than the planner's motion.
    assert!(worst > 0.062, "{worst}");
}

#[test]
fn a_disturbed_class_is_certified_and_no_adversary_escapes() {
    let l = tracker(12.5, 1.0, 0.5, 8.9, 80.0);
    let (set, eps) = certified(&l);
    no_adversary_escapes(&l, &set, eps);
}

/// A boundary point named by a witness (e₁, v₁), with v₂ ≥ 0 from V = c.
fn witness_state(set: &QuadraticSet, witness: &[f64]) -> (V2, V2) {
    let (e1, v1) = (witness[0], witness[1]);
    let q = set.p1 * e1 * e1 + 2.0 * set.p2 * e1 * v1 + set.p3 * v1 * v1;
    assert!(q <= set.level * (1.0 + 1e-12), "the witness is off the set");
    ([e1, 0.0], [v1, ((set.level - q) / set.p3).max(0.0).sqrt()])
}

fn assert_refused_with_witness(l: &TrackerLoop, wrong: &QuadraticSet, what: &str) {
    match decide_set(l, wrong, 0.0, BUDGET) {
        Status::Violated { witness, .. } => {
            // The witness is a boundary point where some input pushes V up.
            let (e, v) = witness_state(wrong, &witness);
            assert!(worst_rate(l, wrong, e, v) > 0.0, "{what}: {witness:?}");
        }
        other => panic!("{what}: {other:?}"),
    }
}

#[test]
fn a_planted_level_too_small_is_refused() {
    // Below the least level the search found, and near the origin, the input ω
    // wins over the loop's pull: some boundary point has V̇ > 0.
    let l = paper();
    let (set, _) = certified(&l);
    for k in [0.8, 1e-4] {
        let wrong = QuadraticSet {
            level: set.level * k,
            ..set
        };
        assert_refused_with_witness(&l, &wrong, &format!("c × {k}"));
    }
}

#[test]
fn a_planted_level_too_large_is_refused_where_prop1_does_not_cap_the_speed() {
    // With Prop. 1 (‖v‖ ≤ v̄) a large level is a true, loose certificate: only the
    // part of ∂S_c with ‖v‖ ≤ v̄ is reached. Where Prop. 1 fails (Δ above α v̄ −
    // β ε̄) the whole boundary counts, and at e = 0 with ‖v‖ large the saturated
    // damping α v̄ loses to the cross term: refused.
    let l = paper();
    let (set, eps) = certified(&l);
    let large = QuadraticSet {
        level: set.level * 100.0,
        ..set
    };
    assert!(decide_set(&l, &large, 0.0, BUDGET).is_certified());
    assert!(large.error_bound().inf() > 9.0 * eps);
    let uncapped = l.with_disturbance_bound(0.3);
    assert_eq!(uncapped.speed_cap(0.0), None);
    assert_refused_with_witness(&uncapped, &large, "c × 100 without Prop. 1");
}

#[test]
fn a_planted_cross_term_of_the_wrong_sign_is_refused() {
    // p₂ > 0: at v = 0 the spring pushes v along e and V̇ = 2(p₁ω + p₂β)‖e‖ > 0.
    let l = paper();
    let (set, _) = certified(&l);
    let wrong = QuadraticSet { p2: -set.p2, ..set };
    assert_refused_with_witness(&l, &wrong, "p₂ of the wrong sign");
}

#[test]
fn a_planted_indefinite_p_is_refused() {
    let l = paper();
    let (set, _) = certified(&l);
    let indefinite = QuadraticSet {
        p2: (set.p1 * set.p3).sqrt() * 1.01,
        ..set
    };
    assert!(!decide_set(&l, &indefinite, 0.0, BUDGET).is_certified());
    let negative = QuadraticSet { p1: -1.0, ..set };
    assert!(!decide_set(&l, &negative, 0.0, BUDGET).is_certified());
}

#[test]
fn a_start_outside_the_set_is_refused() {
    let l = paper();
    let (set, _) = certified(&l);
    let fast = (set.level / set.p3).sqrt() * 1.01;
    assert!(matches!(
        decide_set(&l, &set, fast, BUDGET),
        Status::Violated { .. }
    ));
}

#[test]
fn a_held_loop_without_prop1_at_its_hold_excess_is_inconclusive() {
    // scenarios/paper-swap.toml at 1 kHz: δ_h ≈ 0.207 m/s² on levels built for
    // Δ_d = 0, so Prop. 1 fails at Δ + δ_h and the hold's excess is not derived.
    let l = paper().with_disturbance_bound(0.2075);
    let o = invariant_obligation(&l, 0.0, Some(1e-3), BUDGET);
    assert!(
        matches!(o.status, Status::Inconclusive { .. }),
        "{:?}",
        o.status
    );
    assert_eq!(o.value, None);
}

#[test]
fn where_the_peak_certificate_holds_the_invariant_set_is_not_below_it() {
    // ε_pp is the exact worst case of the linear loop (approached by admissible
    // inputs), so no sound bound can be below it: ε_inv ≥ ε_pp.
    let class = VehicleClass::new(
        ClassParams {
            accel_bound: 12.5,
            disturbance_bound: 0.5,
            desired_speed_bound: 0.1,
            planner_speed: 0.5,
            sigma: 1.0,
            gamma: 0.05,
        },
        "",
    )
    .unwrap();
    let design = optimise_peak(&class, &DesignOptions::default(), 0.0).unwrap();
    let gains = [
        (design.analysis.alpha, design.analysis.beta),
        (6.0, 8.0),  // real roots, deep inside the linear regime
        (8.0, 30.0), // complex roots
    ];
    for (alpha, beta) in gains {
        let enc = peak_enclosures(&class, alpha, beta, 0.0);
        let l = tracker(12.5, 0.5, 0.6, alpha, beta);
        assert!(
            enc.epsilon_pp.sup() < l.error_saturation && enc.speed_peak.sup() < l.speed_bound,
            "the peak certificate must hold at ({alpha}, {beta})"
        );
        let (_, eps) = certified(&l);
        println!(
            "({alpha}, {beta}): ε_pp = {:?}, ε_inv = {eps}",
            enc.epsilon_pp
        );
        assert!(
            eps >= enc.epsilon_pp.inf(),
            "ε_inv {eps} below ε_pp {:?}",
            enc.epsilon_pp
        );
    }
}

#[test]
fn certify_takes_the_invariant_set_for_the_papers_published_gains() {
    let team = Team::load(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/paper-sec-vi-published.toml"),
    )
    .unwrap();
    // Under `--bound invariant` the set is evaluated without being asked for, and
    // it is the certificate of ε.
    let request = Request {
        optimality: false,
        bound: tether_design::Bound::Invariant,
        ..Request::new(Settings::default())
    };
    let cert = certify(&team, &request);
    let c = &cert.classes[0];
    let find = |name: &str| c.obligations.iter().find(|o| o.name == name).unwrap();
    assert!(!find("condition-9").status.is_certified());
    assert!(!find("peak-linear-regime").status.is_certified());
    let inv = find("invariant-set");
    assert!(inv.status.is_certified(), "{:?}", inv.status);
    assert_eq!(
        c.epsilon_from,
        Some(tether_design::EpsilonSource::InvariantSet)
    );
    assert_eq!(c.epsilon, inv.value);
    // R = 0.35 m is far below r + 4 ε_inv: the team is still not certified.
    assert!(!cert.certified);
    // Asked for under `best`, it is evaluated and reported, and not counted: `best`
    // is every certificate but the invariant set.
    let asked = certify(
        &team,
        &Request {
            optimality: false,
            invariant_set: true,
            ..Request::new(Settings::default())
        },
    );
    let obligation = asked.classes[0]
        .obligations
        .iter()
        .find(|o| o.name == "invariant-set")
        .expect("evaluated when asked");
    assert!(obligation.status.is_certified());
    assert_eq!(asked.classes[0].epsilon, None);
    // Without either the class has no certified ε, and no such obligation.
    let plain = certify(
        &team,
        &Request {
            optimality: false,
            ..Request::new(Settings::default())
        },
    );
    assert_eq!(plain.classes[0].epsilon, None);
    assert!(
        plain.classes[0]
            .obligations
            .iter()
            .all(|o| o.name != "invariant-set")
    );
}

#[test]
fn a_certified_team_keeps_its_epsilon_and_certificate_with_the_invariant_set() {
    let team =
        Team::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/two-rotorcraft.toml"))
            .unwrap();
    let base = Request {
        optimality: false,
        ..Request::new(Settings::default())
    };
    let plain = certify(&team, &base);
    let with = certify(
        &team,
        &Request {
            invariant_set: true,
            ..base.clone()
        },
    );
    assert!(plain.certified && with.certified);
    let (a, b) = (&plain.classes[0], &with.classes[0]);
    let inv = b
        .obligations
        .iter()
        .find(|o| o.name == "invariant-set")
        .unwrap();
    println!(
        "{:?} from {:?}; invariant set: {:?} {:?}",
        a.epsilon, a.epsilon_from, inv.value, inv.status
    );
    // Under `best` the set is reported and never counted, so the class keeps its
    // ε (and the set is not below the peak certificate's exact worst case anyway).
    assert_eq!(a.epsilon, b.epsilon);
    assert_eq!(a.epsilon_from, b.epsilon_from);
    // Certified here too (at the fourth level tried), above the peak's ε_pp.
    assert!(inv.status.is_certified(), "{:?}", inv.status);
    assert!(inv.value.unwrap() >= a.epsilon.unwrap());
}
