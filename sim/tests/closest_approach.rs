//! The least vehicle distance accounts for the whole motion within every control
//! period, at any control rate: checked against dense sampling of the exact motion,
//! rebuilt here from each tick's state and the input held after it.

use tether_sim::{Agent, Observer, RunReport, Scenario, Vector, VehicleFile};

mod held;
use held::{shipped, with_continuous_radii};

/// Per vehicle, a vector padded to three coordinates.
type Column = Vec<[f64; 3]>;

/// Every tick's positions, velocities and the inputs held over the period that
/// ended there.
#[derive(Default)]
struct Recorder {
    ticks: Vec<(Column, Column, Column)>,
}

fn padded<const D: usize>(v: &Vector<D>) -> [f64; 3] {
    std::array::from_fn(|k| if k < D { v[k] } else { 0.0 })
}

impl<const D: usize> Observer<D> for Recorder {
    fn on_tick(&mut self, _: f64, agents: &[Agent<D>], inputs: &[Vector<D>]) {
        self.ticks.push((
            agents.iter().map(|a| padded(&a.position)).collect(),
            agents.iter().map(|a| padded(&a.velocity)).collect(),
            inputs.iter().map(padded).collect(),
        ));
    }
}

/// The least distance between any two vehicles over the run, from `k + 1` samples a
/// period of the motion `q + v s + ½ u s²` that starts at each tick (the inputs of
/// the next tick are the ones held after this one), and only among pairs that come
/// within `cutoff`; and how far above the true least distance that can be (the
/// distance changes at most twice as fast as the fastest vehicle moves, and every
/// instant is within h/(2k) of a sample).
fn sampled_min(
    start: &[([f64; 3], [f64; 3])],
    rec: &Recorder,
    h: f64,
    k: usize,
    cutoff: f64,
) -> (f64, f64) {
    let norm = |x: &[f64; 3]| x.iter().map(|c| c * c).sum::<f64>().sqrt();
    let mut least = f64::INFINITY;
    let mut fastest: f64 = 0.0;
    let mut state: Vec<([f64; 3], [f64; 3])> = start.to_vec();
    for (q, v, u) in &rec.ticks {
        for (i, (_, v)) in state.iter().enumerate() {
            fastest = fastest.max(norm(v) + norm(&u[i]) * h);
        }
        for s in 0..=k {
            let s = h * s as f64 / k as f64;
            let at = |i: usize| -> [f64; 3] {
                std::array::from_fn(|c| state[i].0[c] + state[i].1[c] * s + 0.5 * u[i][c] * s * s)
            };
            for i in 0..state.len() {
                let a = at(i);
                for j in i + 1..state.len() {
                    let b = at(j);
                    let d = (0..3).map(|c| (a[c] - b[c]).powi(2)).sum::<f64>().sqrt();
                    if d < cutoff {
                        least = least.min(d);
                    }
                }
            }
        }
        state = q.iter().zip(v).map(|(q, v)| (*q, *v)).collect();
    }
    (least, fastest * h / k as f64 * (1.0 + 1e-9))
}

/// Runs `s` at `rate` Hz for `periods` periods with no disturbance, and checks the
/// reported least distance against the sampled motion.
fn check(name: &str, mut s: Scenario, rate: f64, periods: u32) {
    s.file.control_rate = rate;
    s.file.duration = f64::from(periods) / rate;
    s.file.disturbance = None;
    // The same design at every rate (the continuous one): only the rate changes.
    for c in &mut s.file.classes {
        c.design_disturbance_bound = Some(c.disturbance_bound);
    }
    with_continuous_radii(&mut s);
    let mut built = s.build().expect("builds");
    let start: Vec<([f64; 3], [f64; 3])> = match &built.simulation {
        tether_sim::BuiltScenario::Two(sim) => sim
            .agents()
            .iter()
            .map(|a| (padded(&a.position), padded(&a.velocity)))
            .collect(),
        tether_sim::BuiltScenario::Three(sim) => sim
            .agents()
            .iter()
            .map(|a| (padded(&a.position), padded(&a.velocity)))
            .collect(),
    };
    let big_r = built.hypotheses.radii[1];
    let mut rec = Recorder::default();
    let report: RunReport = built.run_observed(&mut rec);
    let h = 1.0 / rate;
    let (dense, gap) = sampled_min(&start, &rec, h, 400, big_r);
    let reported = report.min_vehicle_distance.map(|p| p.distance);
    match reported {
        None => assert!(
            dense.is_infinite(),
            "{name} at {rate} Hz: none within range reported, the motion comes within {dense} m"
        ),
        Some(d) => {
            // Never above the motion; below it by no more than the sampling's gap.
            let tiny = 1e-12 * (1.0 + dense);
            assert!(
                d <= dense + tiny,
                "{name} at {rate} Hz: {d} above the motion's {dense}"
            );
            assert!(
                dense - d <= gap + tiny,
                "{name} at {rate} Hz: {d} far below {dense}"
            );
        }
    }
    let r = built.hypotheses.radii[0];
    let collided = report
        .violations
        .iter()
        .any(|v| matches!(v, tether_sim::Violation::Collision { .. }));
    if dense + gap <= r {
        assert!(
            collided,
            "{name} at {rate} Hz: a collision at {dense} m not reported"
        );
    }
}

const RATES: [f64; 8] = [1000.0, 50.0, 5.0, 2.0, 1.0, 0.5, 0.2, 0.1];

#[test]
fn collisions_at_slow_control_rates_are_never_missed() {
    // The defect's own case: 0.5 Hz and 0.1 Hz passed "none within range".
    for rate in RATES {
        let periods = if rate >= 50.0 { 400 } else { 40 };
        check(
            "paper-swap-certified",
            shipped("paper-swap-certified.toml"),
            rate,
            periods,
        );
        check(
            "paper-swap (given gains)",
            shipped("paper-swap.toml"),
            rate,
            periods,
        );
        check(
            "paper-swap-baseline",
            shipped("paper-swap-baseline.toml"),
            rate,
            periods,
        );
        check(
            "four-corners-certified",
            shipped("four-corners-certified.toml"),
            rate,
            periods,
        );
    }
}

#[test]
fn collisions_at_slow_control_rates_are_never_missed_by_the_grid_search() {
    // Above 16 vehicles the pair search runs on the grid: the swap with 18 idle
    // vehicles far away, and 24 random pairs in 3-D.
    for rate in RATES {
        let periods = if rate >= 50.0 { 200 } else { 30 };
        let mut s = shipped("paper-swap-certified.toml");
        for k in 0..18 {
            let at = vec![-40.0 + 5.0 * f64::from(k), 40.0];
            s.file.vehicles.push(VehicleFile {
                class: None,
                start: Some(at.clone()),
                velocity: None,
                goal: Some(at),
                trajectory: None,
            });
        }
        check("paper-swap-certified + 18 idle", s, rate, periods);
        check(
            "random-pairs-3d",
            shipped("random-pairs-3d.toml"),
            rate,
            periods,
        );
        check("grid-swap-2d", shipped("grid-swap-2d.toml"), rate, periods);
    }
}
