//! How low can a design go with the invariant-set certificate? A coarse grid over
//! (α, β) for the paper's Sec. VI class (μ = 12.5 m/s², Δ = 0, ω = 0.5 m/s) by
//! the float search of `tether_verify::invariant`, the best point certified with
//! intervals, beside ε_pp* of the peak-optimal design. A measurement (about four
//! minutes), not a test:
//!
//! ```text
//! cargo run --release -p tether-verify --example invariant_design_search
//! ```

use tether_design::{ClassParams, DesignOptions, VehicleClass, optimise_peak, saturation_levels};

use tether_verify::invariant::{TrackerLoop, certify_set};

/// The class's loop at (α, β), with the controller's levels
/// ([`TrackerLoop::new`]).
fn tracker(class: &VehicleClass, alpha: f64, beta: f64) -> TrackerLoop {
    let p = class.params();
    let levels = saturation_levels(p.accel_bound, p.disturbance_bound, alpha, beta);
    TrackerLoop::new(class, &levels, alpha, beta)
}

fn certified(l: &TrackerLoop) -> Option<f64> {
    let (set, status) = certify_set(l, 0.0, 100_000);
    status
        .is_certified()
        .then(|| set.map(|s| s.error_bound().sup()))
        .flatten()
}

fn main() {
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
    let peak = optimise_peak(&class, &DesignOptions::default(), 0.0).unwrap();
    let mut rows = Vec::new();
    // v̄ = μ/(2α) must exceed ω, so α < μ/(2ω) = 12.5.
    for i in 0..=16 {
        let alpha = 6.0 + 6.4 * f64::from(i) / 16.0;
        for j in 0..=16 {
            let beta = 20.0 * (2000.0f64 / 20.0).powf(f64::from(j) / 16.0);
            let l = tracker(&class, alpha, beta);
            if let Some(s) = tether_verify::invariant::search_set(&l, 0.0) {
                let e = (s.level * s.p3 / (s.p1 * s.p3 - s.p2 * s.p2)).sqrt();
                rows.push((e, alpha, beta));
            }
        }
    }
    rows.sort_by(|a, b| a.0.total_cmp(&b.0));
    for r in rows.iter().take(10) {
        println!(
            "float search: ε_inv ≈ {:.5} m at α = {:.3}, β = {:.2}",
            r.0, r.1, r.2
        );
    }
    let (_, alpha, beta) = rows[0];
    let Some(eps) = certified(&tracker(&class, alpha, beta)) else {
        println!("not certified at α = {alpha:.3}, β = {beta:.2} by the interval check");
        return;
    };
    println!(
        "certified ε_inv = {eps:.5} m at α = {alpha:.3}, β = {beta:.2}; ε_pp* = {:.5} m at \
         α = {:.3}, β = {:.2}; reversal limit 0.02 m",
        peak.analysis.epsilon_pp, peak.analysis.alpha, peak.analysis.beta
    );
}
