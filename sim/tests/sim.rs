//! Integration tests of the simulator: the paper's cases pinned, determinism across
//! thread counts, convergence in step and tolerance, certified runs free of
//! violations, invariance under renumbering and turning, the hypotheses check, and
//! bad scenarios.

use std::path::{Path, PathBuf};

use tether_sim::{RunReport, Scenario, ScenarioError, Violation};

fn shipped(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../scenarios")
        .join(name)
}

fn load(name: &str) -> Scenario {
    Scenario::load(&shipped(name)).expect("shipped scenarios parse")
}

fn run(s: &Scenario) -> RunReport {
    let mut built = s.build().expect("shipped scenarios build");
    built.run()
}

fn min_vehicle(r: &RunReport) -> f64 {
    r.min_vehicle_distance.expect("vehicles met").distance
}

fn min_virtual(r: &RunReport) -> f64 {
    r.min_virtual_distance.expect("virtual agents met").distance
}

/// The first time two of the circles' desired positions `c + a (cos θ, sin θ)`,
/// `θ = φ ± 2πt/T`, come within `reach` of each other, sampled every `h` up to
/// `t_end` (None if they do not). Computed from the circles as given, not by Tether.
fn first_meeting(
    circles: &[(f64, f64, f64)],
    period: f64,
    reach: f64,
    h: f64,
    t_end: f64,
) -> Option<f64> {
    let at = |&(radius, sense, phase): &(f64, f64, f64), t: f64| {
        let theta = phase + sense * std::f64::consts::TAU * t / period;
        (radius * theta.cos(), radius * theta.sin())
    };
    let mut k = 0u64;
    while (k as f64) * h <= t_end {
        let t = k as f64 * h;
        let points: Vec<(f64, f64)> = circles.iter().map(|c| at(c, t)).collect();
        for (i, a) in points.iter().enumerate() {
            if points[i + 1..]
                .iter()
                .any(|b| (a.0 - b.0).hypot(a.1 - b.1) <= reach)
            {
                return Some(t);
            }
        }
        k += 1;
    }
    None
}

/// The circles of a shipped scenario, as (radius, sense, phase), and their one
/// period: read from the file's text as plain TOML, not by Tether's parser.
fn circles_in(name: &str) -> (Vec<(f64, f64, f64)>, f64) {
    let text = std::fs::read_to_string(shipped(name)).expect("shipped");
    let file: toml::Value = toml::from_str(&text).expect("TOML");
    let num = |v: &toml::Value| v.as_float().expect("a number");
    let mut period = None;
    let circles = file["vehicle"]
        .as_array()
        .expect("vehicles")
        .iter()
        .map(|v| {
            let t = &v["trajectory"];
            assert_eq!(t["kind"].as_str(), Some("circle"));
            let c: Vec<f64> = t["center"].as_array().unwrap().iter().map(num).collect();
            assert_eq!(c, [0.0, 0.0]);
            let p = num(&t["period"]);
            assert!(period.is_none_or(|q| q == p), "one period");
            period = Some(p);
            let sense = match t["turn"].as_str() {
                Some("ccw") => 1.0,
                Some("cw") => -1.0,
                other => panic!("turn {other:?}"),
            };
            (num(&t["radius"]), sense, num(&t["phase"]))
        })
        .collect();
    (circles, period.expect("vehicles"))
}

/// What `s` says R_p is, and the most any virtual agent can move in a period.
fn virtual_reach(s: &Scenario) -> (f64, f64) {
    let built = s.build().expect("builds");
    match &built.simulation {
        tether_sim::BuiltScenario::Two(sim) => {
            let st = sim.settings();
            let omega = s
                .file
                .classes
                .iter()
                .map(|c| c.desired_speed_bound + c.planner_speed)
                .fold(0.0, f64::max);
            (st.virtual_sensing_radius, omega * st.control_step)
        }
        tether_sim::BuiltScenario::Three(_) => unreachable!("a 2-D scenario"),
    }
}

// ---------------------------------------------------------------------------
// The paper's Sec. VI, as published and as certified.
// ---------------------------------------------------------------------------

#[test]
fn paper_swap_two_layer_resolves_the_conflict_as_the_paper_reports() {
    let r = run(&load("paper-swap.toml"));
    let closest = r.min_vehicle_distance.unwrap();
    // The paper: closest approach near t ≈ 7 s, above r = 0.3 m, both goals reached.
    assert!(
        closest.distance > 0.3 && closest.time > 6.5 && closest.time < 7.5,
        "{closest:?}"
    );
    assert_eq!(r.arrived, 2);
    assert!(r.safe);
    // Tether's own numbers, pinned (1 kHz, tolerance 1e-7 m).
    assert!(
        (closest.distance - 0.308_666_6).abs() < 1e-6,
        "{}",
        closest.distance
    );
    assert!(
        (min_virtual(&r) - 0.334_452_4).abs() < 1e-6,
        "{}",
        min_virtual(&r)
    );
    // The virtual agents never entered r_p = 0.315 m.
    assert!(min_virtual(&r) > 0.315);
    // The paper's ε = 0.0075 m (from its rule R = r + 4ε + 0.02) is not a tracking
    // bound of this controller: ‖q − p‖ reaches 6.2 cm.
    let worst = r.worst_tracking.unwrap();
    assert!(worst.ratio > 8.0 && worst.value > 0.06, "{worst:?}");
    assert!(
        r.violations
            .iter()
            .all(|v| matches!(v, Violation::TrackingBound { .. }))
    );
}

#[test]
fn paper_swap_with_the_printed_baseline_gains_collides_instead_of_deadlocking() {
    // k_p = 100, k_v = 60 saturate at μ and reach ~6.8 m/s: with R = 0.35 m there is
    // no room to stop, and the vehicles pass through each other. The paper reports a
    // deadlock at 0.31 m: its printed gains cannot be those it simulated.
    let r = run(&load("paper-swap-baseline.toml"));
    assert!(min_vehicle(&r) < 0.3, "{:?}", r.min_vehicle_distance);
    assert!(matches!(r.violations[0], Violation::Collision { .. }));
    assert!(r.vehicles.iter().all(|v| v.max_speed > 6.0));
}

/// The speed-matched baseline on a symmetric swap, reduced to one coordinate:
/// vehicle 0 at (x, 0) flies to (g, 0) and vehicle 1 mirrors it at (−x, 0), so the
/// pair is `d = 2|x|` apart. Written out here from the law, not from Tether's code:
/// `u = −sat_μ(k_v (v + ρ e/(|e| + σ)) + c(d²)·2x)`, `e = x − g`, with the barrier
/// (2) between the vehicles (radii r < R), `c(s) = 4(R² − r²)(s − R²)/(s − r²)³` for
/// `r² < s < R²` and 0 beyond R. As the engine does, the input is computed from the
/// state at the start of each period h and held, and the motion over the period is
/// exact: `x += v h + ½ u h²`, `v += u h`.
struct ReducedSwap {
    kv: f64,
    rho: f64,
    sigma: f64,
    mu: f64,
    r: f64,
    big_r: f64,
    goal: f64,
}

/// What the reduced model gives: the least distance over the whole motion (each
/// period's parabola, its vertex included) and when, and the distance at the end.
struct ReducedRun {
    min_distance: f64,
    min_time: f64,
    final_distance: f64,
    final_speed: f64,
}

impl ReducedSwap {
    fn input(&self, x: f64, v: f64) -> f64 {
        let e = x - self.goal;
        let s = 4.0 * x * x;
        let (a2, b2) = (self.r * self.r, self.big_r * self.big_r);
        let barrier = if s < b2 && s > a2 {
            4.0 * (b2 - a2) * (s - b2) / (s - a2).powi(3) * (2.0 * x)
        } else {
            0.0
        };
        let demand = self.kv * (v + self.rho * e / (e.abs() + self.sigma)) + barrier;
        -demand.clamp(-self.mu, self.mu)
    }

    fn run(&self, start: f64, h: f64, periods: u64) -> ReducedRun {
        let (mut x, mut v) = (start, 0.0);
        let mut least = (f64::INFINITY, 0.0);
        for k in 0..periods {
            let u = self.input(x, v);
            let t0 = k as f64 * h;
            // The pair is closest where |x| is least: at the end of the period, or at
            // the vertex of the parabola if it falls inside.
            let mut candidates = vec![(h, x + v * h + 0.5 * u * h * h)];
            if u != 0.0 {
                let s = -v / u;
                if s > 0.0 && s < h {
                    candidates.push((s, x + v * s + 0.5 * u * s * s));
                }
            }
            for (s, at) in candidates {
                if 2.0 * at.abs() < least.0 {
                    least = (2.0 * at.abs(), t0 + s);
                }
            }
            x += v * h + 0.5 * u * h * h;
            v += u * h;
        }
        ReducedRun {
            min_distance: least.0,
            min_time: least.1,
            final_distance: 2.0 * x.abs(),
            final_speed: v.abs(),
        }
    }

    /// The distance at which the pair rests: the root in (r, R) of the force balance
    /// at v = 0, `k_v ρ (g + d/2)/(g + d/2 + σ) = 4(R² − r²)(R² − d²) d/(d² − r²)³`
    /// (attraction to the goal against the barrier's push), by bisection. The
    /// barrier side falls from +∞ at r to 0 at R while the attraction stays positive,
    /// so there is exactly one root.
    fn rest_distance(&self) -> f64 {
        let (a2, b2) = (self.r * self.r, self.big_r * self.big_r);
        let excess = |d: f64| {
            let e = self.goal + 0.5 * d;
            self.kv * self.rho * e / (e + self.sigma)
                - 4.0 * (b2 - a2) * (b2 - d * d) * d / (d * d - a2).powi(3)
        };
        let (mut lo, mut hi) = (self.r, self.big_r);
        assert!(excess(hi) > 0.0 && excess(lo + 1e-9) < 0.0);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if excess(mid) > 0.0 {
                hi = mid
            } else {
                lo = mid
            }
        }
        0.5 * (lo + hi)
    }
}

#[test]
fn paper_swap_with_the_speed_matched_baseline_deadlocks_near_the_published_distance() {
    let s = load("paper-swap-matched-baseline.toml");
    let f = &s.file;
    let c = &f.classes[0];
    let sensing = match f.radii.sensing {
        tether_sim::RadiusChoice::Value(v) => v,
        ref other => panic!("R is given in this file, not {other:?}"),
    };
    // The file's swap: ±(3, 0) m to ∓(3, 0) m, from rest, no disturbance.
    assert_eq!(f.vehicles.len(), 2);
    assert_eq!(f.vehicles[0].start.as_deref(), Some(&[-3.0, 0.0][..]));
    assert_eq!(f.vehicles[0].goal.as_deref(), Some(&[3.0, 0.0][..]));
    assert_eq!(f.vehicles[1].start.as_deref(), Some(&[3.0, 0.0][..]));
    assert_eq!(f.vehicles[1].goal.as_deref(), Some(&[-3.0, 0.0][..]));
    assert!(f.disturbance.is_none() && c.disturbance_bound == 0.0);
    let model = ReducedSwap {
        kv: f.baseline.matched_kv,
        rho: c.planner_speed,
        sigma: c.sigma,
        mu: c.accel_bound,
        r: f.radii.safety,
        big_r: sensing,
        goal: 3.0,
    };
    let h = 1.0 / f.control_rate;
    let periods = (f.duration * f.control_rate).round() as u64;
    let reduced = model.run(-3.0, h, periods);
    let rest = model.rest_distance();

    let mut built = s.build().expect("builds");
    let r = built.run();
    assert_eq!(r.deadlocked, vec![0, 1]);
    assert_eq!(r.arrived, 0);
    assert!(r.safe);
    // The least distance, 0.33277 m at t ≈ 6.98 s, is the overshoot while the pair
    // approaches, not where it settles (0.3387 m, below). The reduced model gives
    // both; it does the engine's arithmetic in one coordinate, so the two agree to
    // rounding, far inside 1e-9 m.
    let closest = r.min_vehicle_distance.expect("vehicles met");
    assert!(
        (closest.distance - reduced.min_distance).abs() < 1e-9,
        "engine {} vs reduced model {}",
        closest.distance,
        reduced.min_distance
    );
    assert!(
        (closest.time - reduced.min_time).abs() <= h,
        "engine at {} s vs reduced model at {} s",
        closest.time,
        reduced.min_time
    );
    // Then the pair backs off and rests where the force balance puts it: 0.3387 m
    // apart, inside R = 0.35 m (the paper reports a deadlock near 0.31 m). The run
    // (30 s) is long enough for both the model and the engine to settle to rounding.
    assert!(rest > closest.distance + 1e-3 && rest < sensing, "{rest}");
    assert!(
        (reduced.final_distance - rest).abs() < 1e-12 && reduced.final_speed < 1e-12,
        "the reduced model settled at {} (speed {}), the balance at {rest}",
        reduced.final_distance,
        reduced.final_speed
    );
    let end = match &built.simulation {
        tether_sim::BuiltScenario::Two(sim) => sim.agents().to_vec(),
        tether_sim::BuiltScenario::Three(_) => unreachable!("a 2-D scenario"),
    };
    let settled = (end[0].position - end[1].position).norm();
    assert!(
        (settled - rest).abs() < 1e-9,
        "the engine's pair rests {settled} m apart, the force balance says {rest}"
    );
    assert!(end.iter().all(|a| a.velocity.norm() < 1e-9));
}

#[test]
fn paper_swap_certified_is_safe_with_margin_and_within_epsilon() {
    let s = load("paper-swap-certified.toml");
    let built = s.build().unwrap();
    assert!(built.hypotheses.guaranteed, "{:?}", built.hypotheses);
    let r = run(&s);
    assert!(r.safe && r.violation_count == 0, "{:?}", r.violations);
    assert_eq!(r.arrived, 2);
    assert!(r.worst_tracking.unwrap().ratio < 1.0);
    assert!(r.worst_speed.unwrap().ratio <= 1.0 + 1e-9);
    assert!(min_vehicle(&r) > 0.3);
}

// ---------------------------------------------------------------------------
// Table 1.
// ---------------------------------------------------------------------------

#[test]
fn four_corners_as_published_avoids_collisions_but_not_the_measured_epsilon() {
    let r = run(&load("four-corners.toml"));
    assert!(r.safe, "{:?}", r.violations);
    assert!(min_vehicle(&r) > 0.1);
    assert_eq!(r.arrived, 4);
    // α = 11.2 with μ = 5 gives v̄ = 0.223 m/s, below ρ = 0.5 m/s: the vehicles cannot
    // keep up with their virtual agents, and ‖q − p‖ far exceeds the measured 0.2 m.
    let worst = r.worst_tracking.unwrap();
    assert!(worst.value > 0.4, "{worst:?}");
}

/// The checks a clock deadlock of a shipped circles scenario must pass whatever
/// its time: the run ends the first tick the stall has lasted the stall window, and
/// no clock can pause before two virtual agents come within R_p. Until then each
/// virtual agent rides its own q^d (no neighbour within R_p: g = p − q^d = 0, so
/// w = q̇^d and its clock runs), so the first time two desired positions, taken from
/// the file's circles, come within R_p (plus the ω h each moves in a period) is a
/// lower bound on the deadlock's start. Returns that bound.
fn check_clock_deadlock(name: &str, s: &Scenario, r: &RunReport) -> f64 {
    let since = r.clock_deadlock.expect("a clock deadlock");
    let h = 1.0 / s.file.control_rate;
    assert!(
        (r.time - (since + s.file.stall_window)).abs() <= 1e-9 * r.time,
        "{name}: stopped at {} s, the stall began at {since} s",
        r.time
    );
    assert!(r.time < s.file.duration, "{name}: stopped early");
    let ticks = since / h;
    assert!(
        (ticks - ticks.round()).abs() < 1e-6,
        "{name}: {since} s is a tick"
    );
    let (circles, period) = circles_in(name);
    let (big_rp, step) = virtual_reach(s);
    let first = first_meeting(&circles, period, big_rp + 2.0 * step, h, r.time)
        .unwrap_or_else(|| panic!("{name}: the circles never come within R_p"));
    assert!(
        since >= first,
        "{name}: stalled at {since} s, before any pair met ({first} s)"
    );
    first
}

#[test]
fn concentric_circles_as_published_stop_for_good_under_assumption_iv2() {
    let s = load("concentric-circles.toml");
    let r = run(&s);
    let first = check_clock_deadlock("concentric-circles.toml", &s, &r);
    // Vehicles 1 and 2, on the inner circle a quarter turn apart and turning towards
    // each other, come within R_p = 0.6 m first: chord 2·1.4 sin(Δθ/2) = 0.6 at
    // Δθ = π/2 − 2·(2π/30) t, t = 2.72 s.
    let closing = (std::f64::consts::FRAC_PI_2 - 2.0 * (0.6f64 / 2.8).asin())
        / (2.0 * std::f64::consts::TAU / 30.0);
    assert!(
        (first - closing).abs() < 0.01,
        "first meeting {first} s vs {closing} s"
    );
    // When the four then lock is pinned from Tether's own output (1 kHz; nothing
    // here derives it): the checks above are the independent ones.
    let since = r.clock_deadlock.unwrap();
    assert!((since - 6.636).abs() < 1.5e-3, "{since}");
    assert_eq!(
        r.stopped_early,
        Some(tether_sim::Stop::ClockDeadlock { since })
    );
    assert!(r.safe);
}

// ---------------------------------------------------------------------------
// Certified scenarios: a certified design never produces a violation.
// ---------------------------------------------------------------------------

#[test]
fn every_certified_shipped_scenario_passes() {
    for name in [
        "four-corners-certified.toml",
        "antipodal-circle-2d.toml",
        "antipodal-sphere-3d.toml",
        "random-pairs-2d.toml",
        "random-pairs-3d.toml",
        "grid-swap-2d.toml",
        "grid-swap-3d.toml",
    ] {
        let s = load(name);
        assert!(s.build().unwrap().hypotheses.guaranteed, "{name}");
        let r = run(&s);
        assert!(
            r.safe && r.violation_count == 0,
            "{name}: {:?}",
            r.violations
        );
        assert_eq!(r.stopped_early, None, "{name}");
        assert_eq!(r.arrived, r.vehicles_count, "{name}");
        assert!(r.worst_tracking.unwrap().ratio < 1.0, "{name}");
    }
}

#[test]
fn an_adversarial_disturbance_stays_within_the_certified_epsilon() {
    let mut s = load("grid-swap-2d.toml");
    s.file.disturbance = Some(tether_sim::DisturbanceFile::Adversarial { fraction: 0.999 });
    let r = run(&s);
    assert!(r.safe && r.violation_count == 0, "{:?}", r.violations);
    let worst = r.worst_tracking.unwrap();
    assert!(worst.ratio < 1.0 && worst.ratio > 0.3, "{worst:?}");
}

/// One vehicle at rest on a fixed goal (its virtual agent stays there: no
/// neighbours, ω plays no part) under the tracker's aligned worst-case disturbance
/// peaking at `peak_time`, at `rate` Hz, with given gains: the run's report.
fn lone_worst_case(alpha: f64, beta: f64, peak_time: f64, rate: f64) -> RunReport {
    let text = format!(
        "name = \"worst-case\"\nduration = {duration}\ncontrol_rate = {rate}\n\
         [radii]\nsafety = 0.1\nsensing = 5.0\nepsilon = 1.0\n\
         [[class]]\nname = \"q\"\naccel_bound = 10.0\ndisturbance_bound = 1.0\n\
         planner_speed = 0.5\nalpha = {alpha}\nbeta = {beta}\n\
         [disturbance]\nkind = \"worst-case\"\nfraction = 0.999\n\
         direction = [0.6, -0.8]\npeak_time = {peak_time}\n\
         [[vehicle]]\nstart = [1.0, 2.0]\ngoal = [1.0, 2.0]\n",
        duration = (peak_time + 0.5).ceil(),
    );
    let mut built = scenario(&text).expect("parses").build().expect("builds");
    built.run()
}

/// The slowest decay rate of the tracker's responses at gains α, β, 1/s: σ for
/// complex roots −σ ± iν, the slower real root otherwise.
fn slowest_rate(alpha: f64, beta: f64) -> f64 {
    let sigma = 0.5 * alpha;
    if beta > sigma * sigma {
        sigma
    } else {
        beta / (sigma + (sigma * sigma - beta).sqrt())
    }
}

/// The engine holds u (and d) over each control period; the certificate is for the
/// continuous loop. The hold's delay lowers the loop's damping a little, so the held
/// peak sits O(h) *above* the continuous worst case (α = 4, β = 20: by about 1.3 h/s
/// relative, 1.3e-3 at the shipped 1 kHz, when this test was written); what the
/// closed form must match is the limit h → 0, first order in h, from either side.
#[test]
fn the_worst_case_disturbance_reaches_the_peak_certificates_disturbance_part() {
    // Complex roots (α² = 16 < 4β = 80) and real ones (α² = 36 > 4β = 16); both stay
    // in the linear region (f Δ ∫|h_ed| well below ε̄ = (μ − Δ)/(2β)).
    for (alpha, beta) in [(4.0, 20.0), (6.0, 4.0)] {
        let norms = tether_design::impulse_norms(alpha, beta);
        // The disturbance-only part of ε_pp: f Δ ∫₀^∞ |h_ed|.
        let exact = 0.999 * 1.0 * norms.error_per_disturbance.mid();
        // ∫₀ᵀ |h_ed| misses a tail about e^{−18} of it at T = 18 over the slowest rate.
        let peak_time = 18.0 / slowest_rate(alpha, beta);
        let deviation = |rate: f64| {
            let r = lone_worst_case(alpha, beta, peak_time, rate);
            let worst = r.worst_tracking.expect("two-layer");
            eprintln!(
                "α {alpha} β {beta} at {rate} Hz: peak ‖q − p‖ {} at {} s, f Δ ∫|h_ed| {exact}",
                worst.value, worst.time
            );
            // The error comes back near its peak every 2π/ν before and after T
            // (complex roots), or creeps up to it (real roots): late in the run.
            assert!(worst.time >= 0.5 * peak_time, "{worst:?}");
            (worst.value - exact) / exact
        };
        let (coarse, fine) = (deviation(2_000.0), deviation(40_000.0));
        // Within 1e-4 at 40 kHz, and shrinking as h: (h_fine/h_coarse = 1/20).
        assert!(
            fine.abs() <= 1e-4,
            "α {alpha} β {beta}: {fine:e} off at 40 kHz"
        );
        assert!(
            fine.abs() <= 0.1 * coarse.abs() + 1e-7,
            "α {alpha} β {beta}: {coarse:e} at 2 kHz, {fine:e} at 40 kHz: not converging"
        );
        // A peak early in the run is lower: ∫₀ᵀ |h_ed| grows with T.
        let early = lone_worst_case(alpha, beta, 1.0 / slowest_rate(alpha, beta), 40_000.0);
        let e = early.worst_tracking.expect("two-layer").value;
        assert!(
            e < exact * (1.0 - 1e-2) && e > 0.5 * exact,
            "{e} vs {exact}"
        );
    }
}

/// One vehicle whose virtual agent follows the tracker's aligned worst-case motion
/// (a `worst-case` trajectory at 0.25 m/s along (0.6, −0.8)) peaking at `peak_time`,
/// under the aligned worst-case disturbance along the same direction and peak time
/// when `disturbed`, at `rate` Hz: the run's report.
fn lone_worst_motion(
    (alpha, beta): (f64, f64),
    peak_time: f64,
    rate: f64,
    disturbed: bool,
) -> RunReport {
    let disturbance = if disturbed {
        format!(
            "[disturbance]\nkind = \"worst-case\"\nfraction = 0.999\n\
             direction = [0.6, -0.8]\npeak_time = {peak_time}\n"
        )
    } else {
        String::new()
    };
    let text = format!(
        "name = \"worst-motion\"\nduration = {duration}\ncontrol_rate = {rate}\n\
         [radii]\nsafety = 0.1\nsensing = 5.0\nepsilon = 1.0\n\
         [[class]]\nname = \"q\"\naccel_bound = 10.0\ndisturbance_bound = 1.0\n\
         desired_speed_bound = 0.5\nplanner_speed = 0.5\nalpha = {alpha}\nbeta = {beta}\n\
         {disturbance}\
         [[vehicle]]\nstart = [1.0, 2.0]\ntrajectory = {{ kind = \"worst-case\", \
         start = [1.0, 2.0], direction = [0.6, -0.8], speed = 0.25, peak_time = {peak_time} }}\n",
        duration = (peak_time + 0.25).ceil(),
    );
    let mut built = scenario(&text).expect("parses").build().expect("builds");
    built.run()
}

/// The virtual agent that follows a `worst-case` trajectory moves as the aligned
/// worst case of PEAK.md (w = v sign h_ew(T − t) u: the planner of a lone agent on
/// its trajectory adds nothing), so the peak error reaches v ∫|h_ew|, and with the
/// aligned disturbance v ∫|h_ew| + f Δ ∫|h_ed|: the closed forms of the design crate,
/// in the limit h → 0 (see the disturbance's test above for the hold's O(h)).
#[test]
fn the_worst_case_motion_reaches_the_peak_certificates_motion_part() {
    for (alpha, beta) in [(4.0, 20.0), (6.0, 4.0)] {
        let norms = tether_design::impulse_norms(alpha, beta);
        // Both stay in the linear region: below ε̄ = (μ − Δ)/(2β) (0.225 m for
        // β = 20) and v̄; beyond it the certificate does not apply.
        let motion = 0.25 * norms.error_per_speed.mid();
        let both = motion + 0.999 * 1.0 * norms.error_per_disturbance.mid();
        let peak_time = 18.0 / slowest_rate(alpha, beta);
        for (disturbed, exact) in [(false, motion), (true, both)] {
            let deviation = |rate: f64| {
                let r = lone_worst_motion((alpha, beta), peak_time, rate, disturbed);
                let worst = r.worst_tracking.expect("two-layer");
                eprintln!(
                    "α {alpha} β {beta} disturbed {disturbed} at {rate} Hz: peak {} at {} s \
                     of {exact}",
                    worst.value, worst.time
                );
                // The error comes back near its peak every 2π/ν before and after T
                // (complex roots), or creeps up to it (real roots): late in the run.
                assert!(worst.time >= 0.5 * peak_time, "{worst:?}");
                (worst.value - exact) / exact
            };
            let (coarse, fine) = (deviation(2_000.0), deviation(40_000.0));
            assert!(
                fine.abs() <= 1e-4,
                "α {alpha} β {beta}: {fine:e} off at 40 kHz"
            );
            assert!(
                fine.abs() <= 0.1 * coarse.abs() + 1e-7,
                "α {alpha} β {beta}: {coarse:e} at 2 kHz, {fine:e} at 40 kHz: not converging"
            );
        }
    }
}

#[test]
fn a_bad_worst_case_trajectory_names_its_field() {
    let base = "name = \"bad\"\nduration = 1.0\n[radii]\nsafety = 0.1\nsensing = 5.0\n\
                epsilon = 1.0\n[[class]]\nname = \"q\"\naccel_bound = 10.0\n\
                disturbance_bound = 0.0\ndesired_speed_bound = 0.5\nplanner_speed = 0.5\n\
                alpha = 4.0\nbeta = 20.0\n[[vehicle]]\n";
    for (trajectory, field) in [
        (
            "start = [0.0, 0.0], speed = 0.0, peak_time = 1.0",
            "vehicle[0].trajectory.speed",
        ),
        (
            "start = [0.0, 0.0], speed = 0.1, peak_time = -1.0",
            "vehicle[0].trajectory.peak_time",
        ),
        (
            "start = [0.0], speed = 0.1, peak_time = 1.0",
            "vehicle[0].trajectory.start",
        ),
        (
            "start = [0.0, 0.0], speed = 0.1, peak_time = 1.0, direction = [0.0, 0.0]",
            "vehicle[0].trajectory.direction",
        ),
    ] {
        let text = format!("{base}trajectory = {{ kind = \"worst-case\", {trajectory} }}\n");
        let e = scenario(&text)
            .expect("parses")
            .build()
            .err()
            .expect("refused");
        assert!(e.to_string().contains(field), "{field}: {e}");
    }
}

// ---------------------------------------------------------------------------
// Determinism and convergence.
// ---------------------------------------------------------------------------

fn run_on_threads(s: &Scenario, threads: usize) -> String {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    let report = pool.install(|| run(s));
    format!("{report:?}")
}

#[test]
fn results_are_identical_on_one_and_two_threads() {
    for name in ["random-pairs-2d.toml", "grid-swap-3d.toml"] {
        let mut s = load(name);
        s.file.duration = 15.0;
        assert_eq!(run_on_threads(&s, 1), run_on_threads(&s, 2), "{name}");
    }
}

#[test]
fn a_large_interacting_team_is_identical_on_one_and_two_threads() {
    // 3,000 random start/goal pairs at 2.5 agents per 10 m², so that the parallel
    // loops split and islands form within the run.
    let mut s = load("random-pairs-2d.toml");
    s.file.generator = Some(tether_sim::GeneratorFile::RandomPairs {
        count: 3000,
        size: vec![110.0, 110.0],
        min_spacing: 1.6,
        class: None,
    });
    s.file.duration = 3.0;
    let one = run_on_threads(&s, 1);
    assert!(one.contains("planner_substeps"), "a report");
    assert_eq!(one, run_on_threads(&s, 2));
    let r = run(&s);
    assert!(
        r.min_virtual_distance.is_some(),
        "virtual agents interacted"
    );
}

/// `s` with each class's gains designed for the hold of its own control rate, and
/// kept at any other rate: the same controller, sampled faster (without this, a
/// designed class is designed anew for each rate's hold).
fn with_designs_pinned(mut s: Scenario) -> Scenario {
    let hold = s.build().expect("builds").hypotheses.hold;
    for (c, (_, h)) in s.file.classes.iter_mut().zip(&hold) {
        c.design_disturbance_bound = Some(h.design_disturbance);
    }
    s
}

/// Halving the control step, or the planner tolerance, moves the minimum distances
/// by less than 1e-4 m.
fn assert_converged(name: &str) {
    let base = with_designs_pinned(load(name));
    let r0 = run(&base);
    let mut fine_step = base.clone();
    fine_step.file.control_rate *= 2.0;
    let r1 = run(&fine_step);
    let mut fine_tol = base.clone();
    fine_tol.file.planner_tolerance *= 0.5;
    let r2 = run(&fine_tol);
    for (label, r) in [("step", &r1), ("tolerance", &r2)] {
        let dv = (min_vehicle(r) - min_vehicle(&r0)).abs();
        let dp = (min_virtual(r) - min_virtual(&r0)).abs();
        assert!(
            dv < 1e-4 && dp < 1e-4,
            "{name}, halved {label}: vehicle Δ {dv:e}, virtual Δ {dp:e}"
        );
    }
}

#[test]
fn the_paper_swap_converges_in_step_and_tolerance() {
    assert_converged("paper-swap.toml");
}

#[test]
fn the_certified_swap_and_corners_converge_in_step_and_tolerance() {
    assert_converged("paper-swap-certified.toml");
    assert_converged("four-corners.toml");
    assert_converged("four-corners-certified.toml");
    assert_converged("concentric-circles.toml");
}

#[test]
fn the_random_pairs_converge_in_step_and_tolerance() {
    assert_converged("random-pairs-2d.toml");
    assert_converged("random-pairs-3d.toml");
}

#[test]
fn the_grid_swap_and_the_sphere_converge_in_step_and_tolerance() {
    assert_converged("grid-swap-2d.toml");
    assert_converged("antipodal-sphere-3d.toml");
}

// Two shipped scenarios do not converge in the control step, for a reason of their
// own (README, "Convergence"): in `antipodal-circle-2d` and `grid-swap-3d` many pairs
// come almost equally close, and the held input decides which is closest.
//
// `concentric-circles-certified` has γ = 0, so nothing breaks a symmetric stand-off:
// Assumption IV.2 stops the team for good, safe and within ε, at the same moment at
// every control rate. (Before Tether slid pairs along R_p, a pair chattering across
// R_p at 1 kHz let the paused clocks creep on, and that run never quite stopped.)
#[test]
fn the_certified_circles_stop_for_good_at_the_same_moment_at_every_control_rate() {
    assert_converged("concentric-circles-certified.toml");
    let base = with_designs_pinned(load("concentric-circles-certified.toml"));
    let mut fast = base.clone();
    fast.file.control_rate *= 2.0;
    let reports = [run(&base), run(&fast)];
    for r in &reports {
        assert!(r.safe && r.violation_count == 0, "{:?}", r.violations);
        assert!(r.worst_tracking.unwrap().ratio < 1.0);
    }
    let name = "concentric-circles-certified.toml";
    check_clock_deadlock(name, &base, &reports[0]);
    check_clock_deadlock(name, &fast, &reports[1]);
    let since = reports.map(|r| r.clock_deadlock.expect("a clock deadlock"));
    // The independent check: the two rates agree, within two periods of the slower.
    assert!((since[0] - since[1]).abs() <= 2e-3, "since {since:?} s");
    // The moment itself is pinned from Tether's own output (87.133 s at 1 kHz;
    // nothing here derives it), so that a change to it is seen. (It was 87.155 s
    // before the radii rule gained the least band, which widens R by 2⁻¹⁰ r_p.)
    assert!(
        since.iter().all(|t| (t - 87.133).abs() <= 2.5e-3),
        "since {since:?} s"
    );
}

// ---------------------------------------------------------------------------
// The hypotheses check and bad input.
// ---------------------------------------------------------------------------

const SWAP: &str = r#"
duration = 1.0
[radii]
safety = 0.3
sensing = "certified"
[[class]]
name = "q"
accel_bound = 12.5
planner_speed = 0.5
[[vehicle]]
start = [-3.0, 0.0]
goal = [3.0, 0.0]
[[vehicle]]
start = [3.0, 0.0]
goal = [-3.0, 0.0]
"#;

fn scenario(text: &str) -> Result<Scenario, ScenarioError> {
    Scenario::from_toml_str(text, Path::new("test.toml"))
}

fn build_error(text: &str) -> String {
    match scenario(text).and_then(|s| s.build().map(|_| ())) {
        Ok(()) => panic!("expected an error"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn a_valid_start_satisfies_the_hypotheses() {
    let b = scenario(SWAP).unwrap().build().unwrap();
    assert!(b.hypotheses.guaranteed, "{:?}", b.hypotheses);
}

#[test]
fn starts_that_break_the_hypotheses_are_reported() {
    // Closer than r_p + 2ε = r + 4ε ≈ 2.25 m, but outside r_p ≈ 1.28 m.
    let close = SWAP.replace("start = [3.0, 0.0]", "start = [-1.3, 0.0]");
    let b = scenario(&close).unwrap().build().unwrap();
    assert!(
        b.hypotheses
            .violations
            .iter()
            .any(|v| v.contains("Prop. 4")),
        "{:?}",
        b.hypotheses
    );
    let fast = SWAP.replace(
        "goal = [3.0, 0.0]",
        "goal = [3.0, 0.0]\nvelocity = [2.0, 0.0]",
    );
    let b = scenario(&fast).unwrap().build().unwrap();
    assert!(
        b.hypotheses
            .violations
            .iter()
            .any(|v| v.contains("Prop. 1")),
        "{:?}",
        b.hypotheses
    );
    let circling = SWAP.replace(
        "goal = [3.0, 0.0]\n",
        "trajectory = { kind = \"circle\", center = [0.0, 0.0], radius = 3.0, period = 10.0 }\n",
    );
    let b = scenario(&circling).unwrap().build().unwrap();
    assert!(
        b.hypotheses.violations.iter().any(|v| v.contains("IV.1")),
        "{:?}",
        b.hypotheses
    );
}

/// The text of a shipped scenario with the value of its line `key = ...` replaced
/// (the old value is left as a comment).
fn shipped_with(name: &str, key: &str, value: &str) -> String {
    let text = std::fs::read_to_string(shipped(name)).expect("shipped");
    assert!(
        text.contains(&format!("\n{key} = ")),
        "{name} has no `{key}`"
    );
    text.replace(&format!("\n{key} = "), &format!("\n{key} = {value} #"))
}

#[test]
fn generated_starts_far_out_are_refused() {
    // Each number is finite and in range, but the circle puts the starts at 1e300 m.
    let err = build_error(&shipped_with("antipodal-circle-2d.toml", "radius", "1e300"));
    assert!(err.contains("invalid `generator.radius`"), "{err}");
    assert!(err.contains("beyond ±1e7"), "{err}");
}

#[test]
fn starts_inside_the_safety_radii_name_what_placed_them() {
    let err = build_error(&shipped_with("grid-swap-2d.toml", "spacing", "0.3"));
    assert!(err.contains("invalid `generator.spacing`"), "{err}");
    assert!(err.contains("start them more than"), "{err}");
    let touching = SWAP.replace("start = [3.0, 0.0]", "start = [-2.9, 0.0]");
    let err = build_error(&touching);
    assert!(err.contains("invalid `vehicle[1].start`"), "{err}");
    assert!(err.contains("a collision at t = 0"), "{err}");
    // A little jitter does not take the blame for a placement that already collides.
    let err = build_error(&format!("{touching}\n[perturb]\nstart_jitter = 0.001\n"));
    assert!(err.contains("invalid `vehicle[1].start`"), "{err}");
    // 3 m apart, each moved by up to 1.5 m: some draws come within r_p ≈ 1.28 m.
    let jittered = SWAP
        .replace("start = [-3.0, 0.0]", "start = [-1.5, 0.0]")
        .replace("start = [3.0, 0.0]", "start = [1.5, 0.0]")
        + "\n[perturb]\nstart_jitter = 1.5\n";
    let moved = (0..100).find_map(|seed| {
        let text = format!("seed = {seed}\n{jittered}");
        scenario(&text)
            .unwrap()
            .build()
            .err()
            .map(|e| e.to_string())
    });
    let err = moved.expect("some seed jitters the pair together");
    assert!(err.contains("invalid `perturb.start_jitter`"), "{err}");
    assert!(
        err.contains("after jittering the starts by up to 1.5 m"),
        "{err}"
    );
}

#[test]
fn bad_scenarios_are_errors_that_name_the_field() {
    let cases = [
        (
            SWAP.replace("start = [3.0, 0.0]", "start = [-2.9, 0.0]"),
            "collision at t = 0",
        ),
        (
            SWAP.replace("start = [3.0, 0.0]", "start = [-2.0, 0.0]"),
            "inside r_p",
        ),
        (
            SWAP.replace("start = [3.0, 0.0]", "start = [3.0]"),
            "vehicle[1].start",
        ),
        (
            SWAP.replace("start = [3.0, 0.0]", "start = [1e308, 0.0]"),
            "move the origin into the scene",
        ),
        (
            SWAP.replace("duration = 1.0", "duration = -1.0"),
            "duration",
        ),
        (
            SWAP.replace("duration = 1.0", "duration = 5e6"),
            "more than the 4294967293 a run can record",
        ),
        (
            // 1000.5 periods at the default 1 kHz.
            SWAP.replace("duration = 1.0", "duration = 1.0005"),
            "use 1 s or 1.001 s",
        ),
        (
            SWAP.replace("duration = 1.0", "duration = 1000000.0005"),
            "use 1000000 s or 1000000.001 s",
        ),
        (
            SWAP.replace("duration = 1.0", "duration = 0.0006"),
            "use 0.001 s,",
        ),
        (
            format!("{SWAP}\n[perturb]\nstart_jitter = -0.1\n"),
            "perturb.start_jitter",
        ),
        (
            SWAP.replace("accel_bound = 12.5", "accel_bound = nan"),
            "class[0].accel_bound",
        ),
        (
            SWAP.replace("safety = 0.3", "safety = 0.3\ncolour = 1"),
            "colour",
        ),
        (
            SWAP.replace("sensing = \"certified\"", "sensing = 0.2"),
            "radii.sensing",
        ),
        (
            SWAP.replace("sensing = \"certified\"", "sensing = 0.35"),
            "R_p",
        ),
        (
            format!(
                "{SWAP}\n[disturbance]\nkind = \"wind\"\nfraction = 1.0\ndirection = [1.0, 0.0]\n"
            ),
            "disturbance.fraction",
        ),
        (
            format!("{SWAP}\n[disturbance]\nkind = \"worst-case\"\npeak_time = -1.0\n"),
            "disturbance.peak_time",
        ),
        (
            format!("{SWAP}\n[disturbance]\nkind = \"worst-case\"\npeak_time = inf\n"),
            "disturbance.peak_time",
        ),
        (
            format!("{SWAP}\n[disturbance]\nkind = \"worst-case\"\n"),
            "missing field `peak_time`",
        ),
        (
            format!(
                "{SWAP}\n[disturbance]\nkind = \"worst-case\"\npeak_time = 1.0\nfraction = 1.5\n"
            ),
            "disturbance.fraction",
        ),
        (
            format!(
                "{SWAP}\n[disturbance]\nkind = \"worst-case\"\npeak_time = 1.0\ndirection = [0.0, 0.0]\n"
            ),
            "disturbance.direction",
        ),
        (
            format!(
                "{SWAP}\n[disturbance]\nkind = \"worst-case\"\npeak_time = 1.0\ndirection = [1.0]\n"
            ),
            "disturbance.direction",
        ),
        (
            SWAP.replace("goal = [3.0, 0.0]", "goal = [3.0, 0.0]\nclass = \"nobody\""),
            "no class named",
        ),
        (
            SWAP.replace("duration = 1.0", "duration = 1.0\ndimension = 4"),
            "dimension",
        ),
        ("duration = 1.0\n".to_owned(), "missing field"),
    ];
    for (text, needle) in &cases {
        let e = build_error(text);
        assert!(e.contains(needle), "expected `{needle}` in: {e}");
    }
}

#[test]
fn turning_assumption_iv2_off_voids_the_guarantee() {
    let mut s = scenario(SWAP).unwrap();
    s.file.pause_clocks = false;
    let b = s.build().unwrap();
    assert!(!b.hypotheses.guaranteed);
    assert!(
        b.hypotheses
            .not_certified
            .iter()
            .any(|w| w.contains("IV.2"))
    );
}

// ---------------------------------------------------------------------------
// R_min sweeps (Fig. 5).
// ---------------------------------------------------------------------------

fn safe_at(base: &Scenario, mass: f64, big_r: f64) -> bool {
    let mut s = base.clone();
    for c in &mut s.file.classes {
        c.accel_bound = 25.0 / mass;
    }
    s.file.radii.sensing = tether_sim::RadiusChoice::Value(big_r);
    let r = s.build().map(|mut b| b.run());
    r.is_ok_and(|r| r.safe)
}

#[test]
fn rmin_brackets_the_least_collision_free_radius_and_grows_as_mu_shrinks() {
    let mut base = load("paper-swap.toml");
    base.file.duration = 15.0;
    let settings = tether_sim::RminSettings {
        thrust: 25.0,
        epsilon: tether_sim::RminEpsilon::PaperRule,
        tolerance: 1e-3,
        max_radius: 10.0,
    };
    // Observed, as `tether sweep rmin` draws its bar: one call a point.
    let calls = std::sync::atomic::AtomicUsize::new(0);
    let points = tether_sim::rmin_sweep_observed(
        &base,
        &[0.5, 5.0],
        &[tether_sim::ControllerName::TwoLayer],
        &settings,
        &|| {
            calls.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        },
    );
    assert_eq!(points.len(), 2);
    assert_eq!(calls.into_inner(), 2);
    for p in &points {
        let (lo, hi) = p.bracket.expect("an R_min exists");
        assert!(hi - lo <= 1e-3 && p.r_min == Some(hi));
        // Checked independently: safe at the upper end, not at the lower end.
        assert!(safe_at(&base, p.mass, hi), "{p:?}");
        assert!(!safe_at(&base, p.mass, lo), "{p:?}");
        // The Prop. 3 line lies far above what simulation needs.
        assert!(p.prop3_line.unwrap() > hi);
    }
    assert!(
        points[1].r_min.unwrap() > points[0].r_min.unwrap(),
        "{points:?}"
    );
}

#[test]
fn a_baselines_rmin_does_not_depend_on_the_epsilon_option() {
    // Law (11) uses no ε. Under the paper's rule R ≤ r + 0.02 m has ε ≤ 0, which
    // once made those radii undefined for the baselines too.
    let mut base = load("paper-swap.toml");
    base.file.duration = 15.0;
    let at = |epsilon| {
        let settings = tether_sim::RminSettings {
            thrust: 25.0,
            epsilon,
            tolerance: 1e-3,
            max_radius: 2.0,
        };
        tether_sim::rmin_sweep(
            &base,
            &[0.5],
            &[tether_sim::ControllerName::BaselineMatched],
            &settings,
        )[0]
        .clone()
    };
    let rule = at(tether_sim::RminEpsilon::PaperRule);
    let given = at(tether_sim::RminEpsilon::Given(0.001));
    assert_eq!(rule.r_min, given.r_min);
    assert_eq!(rule.bracket, given.bracket);
    // And the least radius is below r + 0.02 m, where the rule has no ε.
    let (lo, hi) = rule.bracket.expect("an R_min exists");
    assert!(hi < 0.32, "{rule:?}");
    // Checked by hand with the baseline and a given ε: safe at the top of the
    // bracket, not at its bottom.
    let safe = |big_r: f64| {
        let mut s = base.clone();
        s.file.controller = tether_sim::ScenarioFile::baseline_matched();
        for c in &mut s.file.classes {
            c.accel_bound = 50.0;
        }
        s.file.radii.sensing = tether_sim::RadiusChoice::Value(big_r);
        s.file.radii.epsilon = tether_sim::EpsilonChoice::Value(0.001);
        s.build().map(|mut b| b.run()).is_ok_and(|r| r.safe)
    };
    assert!(safe(hi) && !safe(lo), "{rule:?}");
}

#[test]
fn perturbations_are_seeded_and_stay_in_their_balls() {
    let starts = |seed: u64, jitter: f64| -> Vec<[f64; 2]> {
        let text = format!(
            "seed = {seed}\n{SWAP}\n[perturb]\nstart_jitter = {jitter}\ninitial_speed = 0.01\n"
        );
        let s = Scenario::from_toml_str(&text, Path::new("perturbed.toml")).expect("parses");
        let built = s.build().expect("builds");
        match &built.simulation {
            tether_sim::BuiltScenario::Two(sim) => sim
                .agents()
                .iter()
                .map(|a| {
                    assert!(a.velocity.norm() <= 0.01, "{}", a.velocity.norm());
                    [a.position[0], a.position[1]]
                })
                .collect(),
            tether_sim::BuiltScenario::Three(_) => unreachable!("a 2-D scenario"),
        }
    };
    let plain = starts(1, 0.0);
    let a = starts(1, 0.05);
    assert_eq!(a, starts(1, 0.05), "the same seed draws the same");
    assert_ne!(a, starts(2, 0.05), "another seed draws differently");
    for (p, q) in plain.iter().zip(&a) {
        let d = ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sqrt();
        assert!(d > 0.0 && d <= 0.05, "moved {d} m");
    }
}

// ---------------------------------------------------------------------------
// Symmetry: the engine's numbering of vehicles and its axes are not physics.
// ---------------------------------------------------------------------------

/// Six vehicles on crossing paths, with no symmetry of their own (all arrive, the
/// closest pass is 0.59 m).
const CROSSINGS: [([f64; 2], [f64; 2]); 6] = [
    ([-3.1, -2.2], [2.9, 2.4]),
    ([2.7, -2.9], [-2.6, 2.1]),
    ([0.3, 3.2], [0.1, -3.3]),
    ([-3.4, 0.6], [3.3, -0.4]),
    ([3.5, 1.3], [-3.0, -1.1]),
    ([-0.9, -3.6], [1.4, 3.4]),
];

fn crossings(order: &[usize], turn: bool) -> Scenario {
    let mut text = String::from(
        "name = \"crossings\"\ndimension = 2\nduration = 40.0\ncontroller = \"two-layer\"\n\
         [radii]\nsafety = 0.1\nsensing = \"certified\"\nepsilon = \"certified\"\n\
         [[class]]\nname = \"quadrotor\"\naccel_bound = 25.0\ndisturbance_bound = 0.0\n\
         desired_speed_bound = 0.0\nplanner_speed = 0.5\nsigma = 1.0\ngamma = 0.1\n",
    );
    // A quarter turn, (x, y) → (−y, x), is exact in floating point.
    let place = |[x, y]: [f64; 2]| if turn { [-y, x] } else { [x, y] };
    for &k in order {
        let (start, goal) = (place(CROSSINGS[k].0), place(CROSSINGS[k].1));
        text += &format!("[[vehicle]]\nstart = {start:?}\ngoal = {goal:?}\n");
    }
    scenario(&text).expect("the crossings parse")
}

#[test]
fn renumbering_the_vehicles_and_turning_the_plane_change_nothing_physical() {
    let natural: Vec<usize> = (0..CROSSINGS.len()).collect();
    let base = run(&crossings(&natural, false));
    assert!(
        base.min_virtual_distance.is_some(),
        "the crossings interact"
    );
    let order = [4, 1, 5, 0, 3, 2];
    for turn in [false, true] {
        let other = run(&crossings(&order, turn));
        // Only rounding differs (the sums over neighbours run in another order),
        // amplified by the run: about 1e-9 here.
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-7 * (1.0 + a.abs());
        assert!(
            close(min_vehicle(&base), min_vehicle(&other)),
            "turn {turn}: least distance {} vs {}",
            min_vehicle(&base),
            min_vehicle(&other)
        );
        assert!(close(min_virtual(&base), min_virtual(&other)));
        let pair = |r: &RunReport, map: &dyn Fn(usize) -> usize| {
            let p = r.min_vehicle_distance.as_ref().unwrap().vehicles;
            let (a, b) = (map(p.0), map(p.1));
            (a.min(b), a.max(b))
        };
        assert_eq!(pair(&base, &|i| i), pair(&other, &|i| order[i]));
        assert_eq!(base.arrived, other.arrived);
        for (slot, &k) in order.iter().enumerate() {
            let (a, b) = (&base.vehicles[k], &other.vehicles[slot]);
            assert!(
                close(a.max_tracking_error, b.max_tracking_error),
                "vehicle {k}"
            );
            assert!(close(a.final_goal_error, b.final_goal_error), "vehicle {k}");
            match (a.arrival_time, b.arrival_time) {
                (Some(x), Some(y)) => assert!((x - y).abs() <= 1e-3 + 1e-9, "vehicle {k}"),
                (x, y) => assert_eq!(x, y, "vehicle {k}"),
            }
        }
    }
}
