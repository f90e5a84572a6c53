//! `tether verify certificate`: verdicts, exit codes, JSON, ranges and bad input.

use predicates::prelude::*;
use serde_json::Value;

use crate::common::*;

fn statuses(v: &Value) -> Vec<(String, String)> {
    let mut out = Vec::new();
    for c in v["classes"].as_array().unwrap() {
        for o in c["obligations"].as_array().unwrap() {
            out.push((
                o["name"].as_str().unwrap().into(),
                o["status"]["status"].as_str().unwrap().into(),
            ));
        }
    }
    for o in v["team_obligations"].as_array().unwrap() {
        out.push((
            o["name"].as_str().unwrap().into(),
            o["status"]["status"].as_str().unwrap().into(),
        ));
    }
    out
}

#[test]
fn the_shipped_examples_are_certified_obligation_by_obligation() {
    // Under Prop. 3 alone, at its optimal gains, where every obligation holds (under
    // `best` the gains are the peak certificate's, where (9) need not).
    for example in ["examples/two-rotorcraft.toml", "examples/mixed-fleet.toml"] {
        let (code, v) = json(&[
            "verify",
            "certificate",
            "--config",
            example,
            "--bound",
            "prop3",
        ]);
        assert_eq!(code, 0, "{example}");
        assert_eq!(v["certified"], true);
        let s = statuses(&v);
        // 17 per class (the peak certificate and its closed-form check included)
        // and 3 for the team.
        let classes = v["classes"].as_array().unwrap().len();
        assert_eq!(s.len(), 17 * classes + 3, "{s:?}");
        assert!(s.iter().all(|(_, st)| st == "certified"), "{s:?}");
        // The optimality gap meets the target on the shipped examples.
        for c in v["classes"].as_array().unwrap() {
            let gap = c["optimality"]["gap"].as_f64().unwrap();
            assert!((0.0..=1e-4).contains(&gap), "{example}: gap {gap}");
        }
    }
}

#[test]
fn the_papers_published_gains_are_not_certified_and_it_says_which() {
    tether()
        .args([
            "verify",
            "certificate",
            "--config",
            "examples/paper-sec-vi-published.toml",
        ])
        .assert()
        .code(1)
        .stdout(predicate::str::contains("condition-9 (9): violated"))
        .stdout(predicate::str::contains("not certified"));
}

#[test]
fn the_certificates_epsilon_matches_the_design() {
    let team = "examples/two-rotorcraft.toml";
    // The default, `best`: both ask the class decision, and certify one ε.
    let (code, cert) = json(&["verify", "certificate", "--config", team]);
    assert_eq!(code, 0);
    let (code, design) = json(&["design", "--config", team]);
    assert_eq!(code, 0);
    assert_eq!(cert["epsilon"], design["team"]["radii_epsilon"]);
    assert_eq!(
        cert["classes"][0]["gains"]["alpha"],
        design["team"]["classes"][0]["analysis"]["gains"]["alpha"]
    );
    // Prop. 3 alone: the chain's ε against the closed form's.
    let (_, cert) = json(&[
        "verify",
        "certificate",
        "--config",
        team,
        "--bound",
        "prop3",
    ]);
    let (_, design) = json(&["design", "--config", team, "--bound", "prop3"]);
    let ours = cert["classes"][0]["obligations"]
        .as_array()
        .unwrap()
        .iter()
        .find(|o| o["name"] == "prop3-epsilon")
        .unwrap()["value"]
        .as_f64()
        .unwrap();
    let theirs = design["team"]["max_epsilon"].as_f64().unwrap();
    // The chain's enclosure is independent of the closed form's: the two upper
    // ends agree to rounding (the chain's quadrature is a few ulps wider).
    assert!(
        (ours - theirs).abs() <= 1e-12 * theirs,
        "{ours} vs {theirs}"
    );
}

#[test]
fn a_five_percent_box_in_four_parameters_is_certified_for_every_value() {
    let (code, v) = json(&[
        "verify",
        "certificate",
        "--accel-bound",
        "12.5±5%",
        "--disturbance-bound",
        "1±5%",
        "--desired-speed-bound",
        "0.2±5%",
        "--planner-speed",
        "0.5+-5%",
        "--safety-radius",
        "0.3",
    ]);
    assert_eq!(code, 0, "{v}");
    let p = &v["classes"][0]["params"];
    assert_eq!(p["accel_bound"]["lo"], 11.875);
    assert_eq!(p["accel_bound"]["hi"], 13.125);
}

#[test]
fn a_box_too_wide_for_the_given_gains_is_violated_with_a_witness() {
    // Gains designed for Δ = 1 cannot cover Δ up to 3.
    let out = tether()
        .args([
            "verify",
            "certificate",
            "--accel-bound",
            "12.5",
            "--disturbance-bound",
            "0..3",
            "--planner-speed",
            "0.5",
            "--safety-radius",
            "0.3",
            "--alpha",
            "4",
            "--beta",
            "2.5",
            "--lambda",
            "4",
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("violated") && text.contains("witness"),
        "{text}"
    );
}

#[test]
fn bad_input_exits_two_naming_the_flag() {
    for (args, what) in [
        (
            vec!["--planner-speed", "0.5", "--safety-radius", "0.3"],
            "--accel-bound is required",
        ),
        (
            vec![
                "--accel-bound",
                "5..4",
                "--planner-speed",
                "0.5",
                "--safety-radius",
                "0.3",
            ],
            "empty",
        ),
        (
            vec!["--accel-bound", "5", "--planner-speed", "0.5"],
            "--safety-radius is required",
        ),
        (
            vec![
                "--accel-bound",
                "5",
                "--disturbance-bound",
                "1..6",
                "--planner-speed",
                "0.5",
                "--safety-radius",
                "0.3",
            ],
            "disturbance-bound",
        ),
        (
            vec![
                "--accel-bound",
                "5",
                "--planner-speed",
                "-1",
                "--safety-radius",
                "0.3",
            ],
            "planner-speed",
        ),
        (
            vec![
                "--accel-bound",
                "nan",
                "--planner-speed",
                "1",
                "--safety-radius",
                "0.3",
            ],
            "not finite",
        ),
        (
            vec![
                "--accel-bound",
                "5",
                "--planner-speed",
                "1",
                "--safety-radius",
                "0.3",
                "--budget",
                "0",
            ],
            "--budget",
        ),
        (vec!["--config", "no/such/team.toml"], "no/such/team.toml"),
    ] {
        tether()
            .args(["verify", "certificate"])
            .args(&args)
            .assert()
            .code(2)
            .stderr(predicate::str::contains(what));
    }
}

#[test]
fn a_tiny_budget_is_inconclusive_not_certified() {
    // The antisymmetry obligation needs thousands of cells in 2-D.
    let out = tether()
        .args([
            "verify",
            "certificate",
            "--config",
            "examples/two-rotorcraft.toml",
            "--budget",
            "10",
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stdout).contains("inconclusive"));
}

#[test]
fn scenario_files_are_certified_with_their_start() {
    let (code, v) = json(&[
        "verify",
        "certificate",
        "--scenario",
        "scenarios/four-corners-certified.toml",
        "--no-optimality",
    ]);
    assert_eq!(code, 0, "{v}");
    let s = statuses(&v);
    for name in ["start-hypotheses", "scenario-conditions", "sensing-radius"] {
        assert!(
            s.iter().any(|(n, st)| n == name && st == "certified"),
            "{name}: {s:?}"
        );
    }
    // The paper's own swap runs the published gains: not certified, and why.
    tether()
        .args([
            "verify",
            "certificate",
            "--scenario",
            "scenarios/paper-swap.toml",
            "--no-optimality",
        ])
        .assert()
        .code(1)
        .stdout(predicate::str::contains("scenario-conditions"))
        .stdout(predicate::str::contains("violated"));
    // A scenario that does not build is bad input.
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, "duration = -1\n").unwrap();
    tether()
        .args(["verify", "certificate", "--scenario"])
        .arg(&bad)
        .assert()
        .code(2);
}

#[test]
fn the_peak_certified_scenarios_are_certified_by_their_peak_certificates() {
    // The sim runs the peak-optimal gains of `bound = "peak"`; the certificate takes
    // the same gains, finds Prop. 3 failing at them (a note, not needed) and the
    // peak certificates holding, with an ε the scenario's radii cover.
    for file in [
        "scenarios/paper-swap-peak.toml",
        "scenarios/four-corners-peak.toml",
    ] {
        let (code, v) = json(&[
            "verify",
            "certificate",
            "--scenario",
            file,
            "--no-optimality",
        ]);
        assert_eq!(code, 0, "{file}: {v}");
        assert_eq!(v["certified"], true);
        let class = &v["classes"][0];
        assert_eq!(class["source"], "given-best-lambda");
        let from = class["epsilon_from"].as_str().unwrap();
        assert!(from.contains("peak"), "{file}: {from}");
        let s = statuses(&v);
        assert!(
            s.iter()
                .any(|(n, st)| n == "condition-9" && st == "violated")
        );
        assert!(
            s.iter()
                .any(|(n, st)| n == "scenario-epsilon" && st == "certified")
        );
        let (_, sim) = json(&["sim", file]);
        let eps = v["epsilon"].as_f64().unwrap();
        assert!(eps <= sim["hypotheses"]["epsilon"].as_f64().unwrap());
    }
}

#[test]
fn a_scenario_that_starts_moving_carries_its_initial_speed_into_the_peak_certificates() {
    let text = std::fs::read_to_string("scenarios/paper-swap-certified.toml").unwrap();
    let moving = text.replacen(
        "start = [-3.0, 0.0]\n",
        "start = [-3.0, 0.0]\nvelocity = [0.2, 0.0]\n",
        1,
    );
    assert_ne!(
        moving, text,
        "the scenario's first vehicle moved in the file"
    );
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("moving.toml");
    std::fs::write(&path, moving).unwrap();
    let (_, at_rest) = json(&[
        "verify",
        "certificate",
        "--scenario",
        "scenarios/paper-swap-certified.toml",
        "--no-optimality",
    ]);
    let (_, v) = json(&[
        "verify",
        "certificate",
        "--scenario",
        path.to_str().unwrap(),
        "--no-optimality",
    ]);
    let find = |v: &Value, name: &str| {
        v["classes"][0]["obligations"]
            .as_array()
            .unwrap()
            .iter()
            .find(|o| o["name"] == name)
            .unwrap()
            .clone()
    };
    // The continuous peak bound grows by v₀ sup|h_ed|; the held loop's, which is
    // for a start at rest, is not claimed.
    let rest = find(&at_rest, "peak-linear-regime")["value"]
        .as_f64()
        .unwrap();
    let moving = find(&v, "peak-linear-regime")["value"].as_f64().unwrap();
    assert!(moving > rest, "{moving} ≤ {rest}");
    assert_eq!(find(&v, "peak-sampled")["status"]["status"], "inconclusive");
}

#[test]
fn the_rate_curve_reaches_continuous_time_and_names_where_it_ends() {
    let out = tether()
        .args([
            "verify",
            "rates",
            "--config",
            "examples/two-rotorcraft.toml",
            "--json",
        ])
        .output()
        .unwrap();
    // Some rates certify nothing: an answer, exit 1.
    assert_eq!(out.status.code(), Some(1));
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    let curve = v[0]["curve"].as_array().unwrap();
    assert!(
        curve[0]["rate"].is_null(),
        "the first row is continuous time"
    );
    let best = |p: &Value| {
        ["prop3_held", "peak_held", "peak_held_prop3_gains"]
            .iter()
            .filter_map(|k| p[k].as_f64())
            .fold(f64::INFINITY, f64::min)
    };
    // At 1 kHz the best certified ε is within 0.1 % of continuous time's.
    assert_eq!(curve[1]["rate"], 1000.0);
    assert!(best(&curve[1]) <= best(&curve[0]) * 1.001);
    // At 1 Hz nothing holds.
    assert!(best(curve.last().unwrap()).is_infinite());
    tether()
        .args([
            "verify",
            "rates",
            "--config",
            "examples/two-rotorcraft.toml",
            "--rates",
            "0",
        ])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("--rates"));
}
