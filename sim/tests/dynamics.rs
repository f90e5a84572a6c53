//! The engine's dynamics against a closed form: one unsaturated vehicle whose
//! virtual agent rests at its goal obeys the tracker's linear regime,
//! `q̈ = −α q̇ + β (p − q)`, with `u` held over each period and the motion exact for
//! the held input. Per axis the state `x = (q − p, q̇)` then follows `x_{k+1} = A x_k`,
//! `A = [[1 − βh²/2, h − αh²/2], [−βh, 1 − αh]]`, so `x_k = A^k x_0`, computed here
//! by repeated squaring (another order of operations than the engine's steps).

use std::path::Path;

use tether_sim::{Agent, Observer, Scenario, Vector};

#[derive(Default)]
struct States(Vec<(f64, [f64; 2], [f64; 2])>);

impl Observer<2> for States {
    fn on_tick(&mut self, t: f64, agents: &[Agent<2>], _: &[Vector<2>]) {
        let a = &agents[0];
        self.0.push((
            t,
            [a.position[0], a.position[1]],
            [a.velocity[0], a.velocity[1]],
        ));
    }
}

impl Observer<3> for States {
    fn on_tick(&mut self, _: f64, _: &[Agent<3>], _: &[Vector<3>]) {
        unreachable!("a 2-D scenario")
    }
}

type M = [[f64; 2]; 2];

fn mul(a: &M, b: &M) -> M {
    std::array::from_fn(|i| std::array::from_fn(|j| a[i][0] * b[0][j] + a[i][1] * b[1][j]))
}

fn power(a: &M, mut k: u64) -> M {
    let (mut result, mut base) = ([[1.0, 0.0], [0.0, 1.0]], *a);
    while k > 0 {
        if k & 1 == 1 {
            result = mul(&result, &base);
        }
        base = mul(&base, &base);
        k >>= 1;
    }
    result
}

#[test]
fn one_unsaturated_vehicle_follows_the_closed_form_of_the_held_loop() {
    let (alpha, beta, rate) = (8.9, 80.0, 200.0);
    let text = format!(
        r#"
duration = 3.0
control_rate = {rate}
[radii]
safety = 0.3
sensing = 1.0
epsilon = 0.1
[[class]]
name = "c"
accel_bound = 12.5
planner_speed = 0.5
alpha = {alpha}
beta = {beta}
[[vehicle]]
start = [1.0, -2.0]
velocity = [0.05, -0.03]
goal = [1.0, -2.0]
"#
    );
    let s = Scenario::from_toml_str(&text, Path::new("dynamics.toml")).expect("parses");
    let mut built = s.build().expect("builds");
    let mut states = States::default();
    let report = built.run_observed(&mut states);
    assert_eq!(states.0.len(), 600);
    // Unsaturated throughout: ‖q̇‖ below v̄ = μ/(2α) and ‖q − p‖ below ε̄ = μ/(2β).
    assert!(report.vehicles[0].max_speed < 12.5 / (2.0 * alpha));
    assert!(report.vehicles[0].max_tracking_error < 12.5 / (2.0 * beta));
    let h = 1.0 / rate;
    let a: M = [
        [1.0 - 0.5 * beta * h * h, h - 0.5 * alpha * h * h],
        [-beta * h, 1.0 - alpha * h],
    ];
    let (p, v0) = ([1.0, -2.0], [0.05, -0.03]);
    for (k, (t, q, v)) in states.0.iter().enumerate() {
        let steps = k as u64 + 1;
        assert!((t - steps as f64 * h).abs() < 1e-12);
        let ak = power(&a, steps);
        for axis in 0..2 {
            // x_0 = (0, v0): the vehicle starts at its virtual agent.
            let (e, w) = (ak[0][1] * v0[axis], ak[1][1] * v0[axis]);
            assert!(
                (q[axis] - p[axis] - e).abs() < 1e-13 && (v[axis] - w).abs() < 1e-13,
                "tick {steps}, axis {axis}: engine ({}, {}) closed form ({e}, {w})",
                q[axis] - p[axis],
                v[axis]
            );
        }
    }
    // The loop is stable and damped: the error has decayed by the end.
    let (_, q, _) = states.0.last().unwrap();
    assert!((q[0] - 1.0).abs() < 1e-4);
}
