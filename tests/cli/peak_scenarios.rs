//! Scenarios certified by the peak certificate (`bound = "peak"`): the paper's swap
//! and Table 1 #1, with the radii the smaller bound buys.

use crate::common::{json, least_radius, tether};
use predicates::prelude::*;

/// `tether design --bound peak` for the class of a scenario, held at 1 kHz: the
/// bound the scenario's radii must use, from the design command's own path.
fn designed_bound(accel: &str, safety: &str) -> f64 {
    let (code, v) = json(&[
        "design",
        "--bound",
        "peak",
        "--control-rate",
        "1000",
        "--accel-bound",
        accel,
        "--planner-speed",
        "0.5",
        "--safety-radius",
        safety,
    ]);
    assert_eq!(code, 0);
    assert_eq!(v["team"]["radii_certificate"], "sampled-peak");
    v["team"]["radii_epsilon"].as_f64().unwrap()
}

#[test]
fn the_peak_certified_swap_and_four_corners_are_guaranteed_and_safe() {
    for (file, accel, safety, margin, prop3_file) in [
        (
            "scenarios/paper-swap-peak.toml",
            "12.5",
            0.3,
            0.02,
            "scenarios/paper-swap-certified.toml",
        ),
        (
            "scenarios/four-corners-peak.toml",
            "5",
            0.1,
            0.02,
            "scenarios/four-corners-certified.toml",
        ),
    ] {
        let (code, v) = json(&["sim", file]);
        assert_eq!(code, 0, "{file}");
        let h = &v["hypotheses"];
        assert_eq!(h["guaranteed"], true, "{file}: {h}");
        assert_eq!(h["bound"], "peak");
        // From rest at 1 kHz the held loop's own peak certificate is the sharper.
        assert_eq!(h["certificates"][0][1], "sampled-peak");
        let eps = h["epsilon"].as_f64().unwrap();
        assert_eq!(eps, designed_bound(accel, &safety.to_string()), "{file}");
        // The paper's rule with the certified bound and Tether's least band:
        // R = r + 4ε + κ r_p + margin, to rounding.
        let radii: Vec<f64> = serde_json::from_value(h["radii"].clone()).unwrap();
        let rule = least_radius(safety, eps) + margin;
        assert!(
            (radii[1] / rule - 1.0).abs() < 1e-12,
            "{file}: R {}",
            radii[1]
        );
        assert!(radii[2] >= safety + 2.0 * eps, "r_p");
        // Safe, and the worst error seen stays below the certified bound.
        let r = &v["report"];
        assert_eq!(r["safe"], true);
        assert!(r["min_vehicle_distance"]["distance"].as_f64().unwrap() > safety);
        let worst = r["worst_tracking"]["value"].as_f64().unwrap();
        assert!(worst > 0.0 && worst < eps, "{file}: {worst} vs {eps}");
        // Prop. 3's certified version of the same scenario needs a larger R.
        let (_, p) = json(&["sim", prop3_file]);
        let prop3_r = p["hypotheses"]["radii"][1].as_f64().unwrap();
        assert!(
            radii[1] < 0.6 * prop3_r,
            "{file}: {} vs {prop3_r}",
            radii[1]
        );
    }
}

#[test]
fn the_peak_gains_are_designed_for_the_fastest_start_of_its_class() {
    // The peak-optimal gains from rest sit on the edge ε_pp = ε̄, so a vehicle that
    // starts at 0.1 m/s (v₀ = 0.1) needs gains designed for v₀: the sim designs
    // them, the run is guaranteed, and its ε is the design command's for v₀.
    let dir = tempfile::tempdir().unwrap();
    let shipped = std::fs::read_to_string("scenarios/paper-swap-peak.toml").unwrap();
    let moving = shipped.replacen(
        "start = [-3.0, 0.0]\n",
        "start = [-3.0, 0.0]\nvelocity = [0.1, 0.0]\n",
        1,
    );
    assert_ne!(moving, shipped);
    let path = dir.path().join("moving.toml");
    let at = |text: &str| {
        std::fs::write(&path, text).unwrap();
        let (code, v) = json(&["sim", path.to_str().unwrap()]);
        assert_eq!(code, 0, "{v}");
        assert_eq!(v["hypotheses"]["guaranteed"], true, "{}", v["hypotheses"]);
        // The held loop's own certificate is for a start at rest; a moving one is
        // bounded by the peak certificate at Δ_d.
        let cert = v["hypotheses"]["certificates"][0][1]
            .as_str()
            .unwrap()
            .to_owned();
        assert!(
            ["sampled-peak", "peak-at-design"].contains(&cert.as_str()),
            "{cert}"
        );
        let eps = v["hypotheses"]["epsilon"].as_f64().unwrap();
        let worst = v["report"]["worst_tracking"]["value"].as_f64().unwrap();
        assert_eq!(v["report"]["safe"], true);
        assert!(worst > 0.0 && worst < eps, "{worst} vs {eps}");
        eps
    };
    let rest = at(&shipped);
    let fast = at(&moving);
    assert!(fast > rest, "{fast} {rest}");
    let (code, v) = json(&[
        "design",
        "--bound",
        "peak",
        "--control-rate",
        "1000",
        "--accel-bound",
        "12.5",
        "--planner-speed",
        "0.5",
        "--initial-speed",
        "0.1",
        "--safety-radius",
        "0.3",
    ]);
    assert_eq!(code, 0);
    assert_eq!(v["team"]["classes"][0]["peak"]["initial_speed"], 0.1);
    assert_eq!(v["team"]["radii_epsilon"].as_f64().unwrap(), fast);
    // With `best`, the better of the two designs for v₀: a bound above its bound
    // from rest too.
    let rest = at(&shipped.replace("bound = \"peak\"", "bound = \"best\""));
    let moving = at(&moving.replace("bound = \"peak\"", "bound = \"best\""));
    assert!(moving > rest, "{moving} {rest}");
    // A bound the file cannot name is bad input, naming the field.
    let bad = shipped.replace("bound = \"peak\"", "bound = \"sharpest\"");
    std::fs::write(&path, bad).unwrap();
    tether()
        .args(["sim", path.to_str().unwrap()])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("bound"));
}

#[test]
fn a_team_files_initial_speed_bound_sets_the_peak_certificate_and_is_validated() {
    let dir = tempfile::tempdir().unwrap();
    let shipped = std::fs::read_to_string("examples/two-rotorcraft.toml").unwrap();
    let path = dir.path().join("team.toml");
    let with = |v0: &str| {
        let text = shipped.replace(
            "gamma = 0.05              # γ, m",
            &format!("gamma = 0.05\ninitial_speed = {v0}\n#"),
        );
        assert_ne!(text, shipped);
        std::fs::write(&path, text).unwrap();
        json(&["design", "--config", path.to_str().unwrap()])
    };
    let (code, rest) = with("0.0");
    assert_eq!(code, 0);
    let (code, moving) = with("0.05");
    assert_eq!(code, 0);
    let class = &moving["team"]["classes"][0];
    assert_eq!(class["peak"]["initial_speed"], 0.05);
    assert_eq!(moving["team"]["initial_speed_bounds"][0][1], 0.05);
    let eps = |v: &serde_json::Value| v["team"]["radii_epsilon"].as_f64().unwrap();
    assert!(eps(&moving) > eps(&rest));
    for bad in ["-1.0", "nan"] {
        let text = shipped.replace(
            "gamma = 0.05              # γ, m",
            &format!("gamma = 0.05\ninitial_speed = {bad}\n#"),
        );
        std::fs::write(&path, text).unwrap();
        tether()
            .args(["design", "--config", path.to_str().unwrap()])
            .assert()
            .code(2)
            .stderr(predicate::str::contains("class[0].initial_speed"));
    }
}
