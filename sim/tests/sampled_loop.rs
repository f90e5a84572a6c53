//! The guarantee a run claims covers the loop that ran: the tracker is held for a
//! control period, and a run counts as guaranteed only where the gains and
//! saturation levels were designed for the disturbance that hold adds.

use tether_sim::Violation;

mod held;
use held::{shipped, with_continuous_radii};

/// δ_h = h (α (μ + Δ) + β (v̄ + ω)) with v̄ = (μ + Δ_d)/(2α), by hand.
fn hold_excess(h: f64, (alpha, beta): (f64, f64), mu: f64, delta: f64, dd: f64, omega: f64) -> f64 {
    h * (alpha * (mu + delta) + beta * ((mu + dd) / (2.0 * alpha) + omega))
}

#[test]
fn a_guarantee_is_not_claimed_where_the_hold_is_not_covered() {
    // The defect: at 2 Hz the certified swap claimed the guarantee, then collided.
    let mut s = shipped("paper-swap-certified.toml");
    s.file.control_rate = 2.0;
    // No gains cover a 2 Hz hold, and none certifies the continuous ones there: the
    // radii are given, as a user runs outside the guarantee.
    with_continuous_radii(&mut s);
    let mut built = s.build().expect("builds");
    let h = &built.hypotheses;
    assert!(!h.guaranteed);
    assert!(!h.hold[0].1.covered);
    assert!(
        h.not_certified
            .iter()
            .any(|n| n.contains("zero-order hold")),
        "{:?}",
        h.not_certified
    );
    assert!(h.assumptions.iter().any(|a| a.contains("NOT met")));
    let report = built.run();
    assert!(
        report
            .violations
            .iter()
            .any(|v| matches!(v, Violation::Collision { .. }))
    );
}

#[test]
fn designed_gains_cover_the_hold_of_their_control_rate() {
    for rate in [1000.0, 200.0] {
        let mut s = shipped("paper-swap-certified.toml");
        s.file.control_rate = rate;
        let built = s.build().expect("builds");
        let h = &built.hypotheses;
        assert!(h.guaranteed, "{rate} Hz: {:?}", h.not_certified);
        let hold = h.hold[0].1;
        assert!(hold.covered && hold.control_step == 1.0 / rate);
        // Δ = 0 here: the design's Δ_d must exceed the hold's δ_h.
        assert!(hold.design_disturbance >= hold.hold_excess && hold.hold_excess > 0.0);
        assert!(h.assumptions.iter().any(|a| a.contains("(checked)")));
    }
}

#[test]
fn given_gains_cover_the_hold_only_when_designed_for_it() {
    // The paper's α = 8.9, β = 80 at 1 kHz (μ = 12.5, Δ = 0, ω = 0.5).
    let s = shipped("paper-swap.toml");
    let h = s.build().expect("builds").hypotheses;
    assert!(!h.hold[0].1.covered);
    let need = hold_excess(1e-3, (8.9, 80.0), 12.5, 0.0, 0.0, 0.5);
    let got = h.hold[0].1.hold_excess;
    assert!(got >= need && got <= need * (1.0 + 1e-12), "{got} {need}");
    // Saturation levels designed for Δ_d = 0.25 cover it: δ_h grows with Δ_d
    // through v̄, and stays below 0.25.
    let mut covered = s.clone();
    covered.file.classes[0].design_disturbance_bound = Some(0.25);
    let h = covered.build().expect("builds").hypotheses;
    assert!(hold_excess(1e-3, (8.9, 80.0), 12.5, 0.0, 0.25, 0.5) < 0.25);
    assert!(h.hold[0].1.covered);
    assert!(
        !h.not_certified
            .iter()
            .any(|n| n.contains("zero-order hold"))
    );
    // A Δ_d below Δ is bad input.
    let mut below = s.clone();
    below.file.classes[0].disturbance_bound = 1.0;
    below.file.classes[0].design_disturbance_bound = Some(0.5);
    let err = below.build().err().expect("refused").to_string();
    assert!(err.contains("design_disturbance_bound"), "{err}");
}
