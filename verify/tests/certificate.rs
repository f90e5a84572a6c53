//! End-to-end certificates of the shipped examples.

use std::path::Path;

use tether_design::Team;
use tether_verify::certificate::{Request, certify};
use tether_verify::class::Settings;

fn request() -> Request {
    Request::new(Settings::default())
}

fn example(name: &str) -> Team {
    Team::load(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../examples")
            .join(name),
    )
    .unwrap()
}

#[test]
fn the_two_rotorcraft_are_certified_in_full() {
    let cert = certify(&example("two-rotorcraft.toml"), &request());
    for (class, o) in cert.obligations() {
        println!("{class:?} {} {:?} {:?}", o.name, o.value, o.status);
    }
    println!("{:?}", cert.classes[0].optimality);
    assert!(cert.certified);
}

#[test]
fn a_held_loop_counts_the_continuous_peak_certificate_only_where_the_hold_is_covered() {
    let team = example("two-rotorcraft.toml");
    let value = |c: &tether_verify::certificate::ClassCertificate, name: &str| {
        let o = c.obligations.iter().find(|o| o.name == name).unwrap();
        (o.status.is_certified(), o.value)
    };
    // At 1 kHz the gains are designed for Δ_d ≥ Δ + δ_h: the hold is covered, so
    // the peak certificate at Δ_d bounds the held loop; so does the held loop's own
    // (at Δ itself: it models the hold exactly), and here it is the least.
    let held = certify(
        &team,
        &Request {
            control_step: Some(1e-3),
            ..request()
        },
    );
    assert!(held.certified);
    let c = &held.classes[0];
    let (covered, _) = value(c, "hold-covered");
    let (peak_ok, peak) = value(c, "peak-linear-regime");
    let (sampled_ok, sampled) = value(c, "peak-sampled");
    assert!(covered && peak_ok && sampled_ok);
    assert_eq!(
        c.epsilon_from,
        Some(tether_design::EpsilonSource::SampledPeak)
    );
    assert_eq!(c.epsilon, sampled);
    assert!(sampled.unwrap() < peak.unwrap());
    // The design crate bounds the same held design by the same certificate.
    let design = tether_design::TeamReport::held(
        &team,
        &tether_design::DesignOptions {
            bound: tether_design::Bound::Best,
            ..tether_design::DesignOptions::default()
        },
        1e-3,
        &[None],
    );
    let by_design = design.classes[0].decision.tracking_bound.unwrap().epsilon;
    let eps = c.epsilon.unwrap();
    assert!(
        (eps - by_design).abs() <= 1e-9 * eps,
        "verify {eps}, design {by_design}"
    );
    // At 20 Hz no gains are designed for the hold (the continuous ones are used,
    // at Δ_d = Δ = 0): the hold is not covered, the continuous certificate does not
    // count, and the held loop's own certificate gives ε.
    let coarse = certify(
        &team,
        &Request {
            control_step: Some(0.05),
            ..request()
        },
    );
    let c = &coarse.classes[0];
    let (covered, _) = value(c, "hold-covered");
    let (peak_ok, _) = value(c, "peak-linear-regime");
    assert!(!covered && peak_ok, "{:?}", c.obligations);
    assert_eq!(
        c.epsilon_from,
        Some(tether_design::EpsilonSource::SampledPeak)
    );
    assert_eq!(c.epsilon, value(c, "peak-sampled").1);
}
