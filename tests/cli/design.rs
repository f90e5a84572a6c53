//! `tether design` and its subcommands: certified designs, analyses, inverse
//! designs, sweeps, team files, and their bad input.

use predicates::prelude::*;
use serde_json::Value;

use crate::common::*;

#[test]
fn the_shipped_example_is_certified() {
    tether()
        .args(["design", "--config", "examples/two-rotorcraft.toml"])
        .assert()
        .code(0)
        .stdout(predicate::str::contains("verdict: CERTIFIED"));
}

#[test]
fn every_shipped_example_runs_and_says_what_it_claims() {
    tether()
        .args(["design", "--config", "examples/mixed-fleet.toml"])
        .assert()
        .code(0);
    tether()
        .args(["design", "--config", "examples/paper-sec-vi-published.toml"])
        .assert()
        .code(1)
        .stdout(predicate::str::contains("fails for every λ"));
}

#[test]
fn team_json_is_consistent() {
    let (code, v) = json(&["design", "--config", "examples/two-rotorcraft.toml"]);
    assert_eq!(code, 0);
    assert_eq!(v["certified"], true);
    let team = &v["team"];
    let eps = team["radii_epsilon"].as_f64().unwrap();
    let least = team["min_sensing_radius"].as_f64().unwrap();
    assert!((least - least_radius(0.3, eps)).abs() < 1e-12);
    // Prop. 3's ε at the gains, where it certifies them, is never below the ε used.
    assert!(team["max_epsilon"].as_f64().is_none_or(|m| eps <= m));
    let class = &team["classes"][0];
    assert_eq!(class["source"], "optimal");
    assert_eq!(class["verdict"]["status"], "certified");
    let gains = &class["analysis"]["gains"];
    assert!(gains["alpha"].as_f64().unwrap() > 0.0 && gains["lambda"].as_f64().unwrap() > 0.0);
}

#[test]
fn design_from_flags_without_radii_reports_the_class() {
    let (code, v) = json(&["design", "--accel-bound", "5", "--planner-speed", "0.5"]);
    assert_eq!(code, 0);
    assert_eq!(v["command"], "optimise");
    let e = v["analysis"]["epsilon"].as_f64().unwrap();
    // The same class designed twice as hard (μ ×2) halves ε*.
    let (_, w) = json(&[
        "design",
        "optimise",
        "--accel-bound",
        "10",
        "--planner-speed",
        "0.5",
    ]);
    let e2 = w["analysis"]["epsilon"].as_f64().unwrap();
    assert!((e / e2 - 2.0).abs() < 1e-5, "{e} {e2}");
}

#[test]
fn backends_agree() {
    let args = [
        "design",
        "--accel-bound",
        "7",
        "--disturbance-bound",
        "1",
        "--planner-speed",
        "0.4",
    ];
    let (_, a) = json(&[&args[..], &["--backend", "faer"]].concat());
    let (_, b) = json(&[&args[..], &["--backend", "qdldl"]].concat());
    let (ea, eb) = (
        a["analysis"]["epsilon"].as_f64().unwrap(),
        b["analysis"]["epsilon"].as_f64().unwrap(),
    );
    assert!(((ea - eb) / ea).abs() < 1e-7);
}

#[test]
fn the_papers_gains_are_not_certified() {
    tether()
        .args([
            "design",
            "analyse",
            "--alpha",
            "8.9",
            "--beta",
            "80",
            "--accel-bound",
            "12.5",
            "--planner-speed",
            "0.5",
        ])
        .assert()
        .code(1)
        .stdout(predicate::str::contains("NOT certified").and(predicate::str::contains("every λ")));
    let (code, v) = json(&[
        "design",
        "analyse",
        "--alpha",
        "11.2",
        "--beta",
        "13.9",
        "--lambda",
        "2",
        "--accel-bound",
        "5",
        "--planner-speed",
        "0.5",
    ]);
    assert_eq!(code, 1);
    assert_eq!(v["analysis"]["verdict"]["status"], "violated");
}

#[test]
fn analysing_optimal_gains_certifies_them() {
    let (_, d) = json(&[
        "design",
        "--accel-bound",
        "5",
        "--disturbance-bound",
        "0.5",
        "--planner-speed",
        "0.5",
    ]);
    let g = &d["analysis"]["gains"];
    let (alpha, beta, lambda) = (
        g["alpha"].to_string(),
        g["beta"].to_string(),
        g["lambda"].to_string(),
    );
    let (code, a) = json(&[
        "design",
        "analyse",
        "--alpha",
        &alpha,
        "--beta",
        &beta,
        "--lambda",
        &lambda,
        "--accel-bound",
        "5",
        "--disturbance-bound",
        "0.5",
        "--planner-speed",
        "0.5",
    ]);
    assert_eq!(code, 0);
    assert_eq!(a["analysis"]["epsilon"], d["analysis"]["epsilon"]);
}

#[test]
fn infeasible_designs_exit_one_with_the_reason() {
    tether()
        .args([
            "design",
            "--accel-bound",
            "3",
            "--disturbance-bound",
            "1.5",
            "--planner-speed",
            "0.5",
        ])
        .assert()
        .code(1)
        .stdout(predicate::str::contains("μ > 3Δ"));
}

#[test]
fn bad_input_exits_two_and_names_the_field() {
    let cases: &[(&[&str], &str)] = &[
        (
            &["design", "--planner-speed", "0.5"],
            "--accel-bound is required",
        ),
        (
            &["design", "--accel-bound", "-1", "--planner-speed", "0.5"],
            "--accel-bound",
        ),
        (
            &["design", "--accel-bound", "NaN", "--planner-speed", "0.5"],
            "finite",
        ),
        (
            &[
                "design",
                "--accel-bound",
                "2",
                "--disturbance-bound",
                "2",
                "--planner-speed",
                "0.5",
            ],
            "--disturbance-bound",
        ),
        (
            &[
                "design",
                "--accel-bound",
                "5",
                "--planner-speed",
                "0.5",
                "--safety-radius",
                "-0.3",
            ],
            "--safety-radius",
        ),
        (
            &[
                "design",
                "--accel-bound",
                "5",
                "--planner-speed",
                "0.5",
                "--safety-radius",
                "0.3",
                "--sensing-radius",
                "0.2",
            ],
            "--sensing-radius",
        ),
        (
            &[
                "design",
                "--accel-bound",
                "5",
                "--planner-speed",
                "0.5",
                "--sensing-radius",
                "2",
            ],
            "--safety-radius",
        ),
        (
            &[
                "design",
                "--accel-bound",
                "5",
                "--planner-speed",
                "0.5",
                "--safety-radius",
                "0.3",
                "--dimension",
                "4",
            ],
            "--dimension",
        ),
        (
            &[
                "design",
                "--accel-bound",
                "5",
                "--planner-speed",
                "0.5",
                "--margin",
                "0",
            ],
            "--margin",
        ),
        (
            &["design", "--config", "does-not-exist.toml"],
            "does-not-exist.toml",
        ),
        (
            &[
                "design",
                "--config",
                "examples/two-rotorcraft.toml",
                "--accel-bound",
                "3",
            ],
            "--config",
        ),
        (
            &[
                "design",
                "analyse",
                "--alpha",
                "0",
                "--beta",
                "1",
                "--accel-bound",
                "5",
                "--planner-speed",
                "0.5",
            ],
            "--alpha",
        ),
        (
            &[
                "design",
                "inverse",
                "--solve-for",
                "planner-speed",
                "--accel-bound",
                "5",
                "--safety-radius",
                "0.3",
            ],
            "--sensing-radius",
        ),
        (
            &[
                "design",
                "inverse",
                "--solve-for",
                "planner-speed",
                "--accel-bound",
                "5",
                "--planner-speed",
                "1",
                "--safety-radius",
                "0.3",
                "--sensing-radius",
                "1",
            ],
            "unknown",
        ),
        (
            &["design", "sweep", "--planner-speed", "0.5"],
            "exactly one",
        ),
        (
            &[
                "design",
                "sweep",
                "--planner-speed",
                "0.5",
                "--mass-range",
                "0.5",
                "5",
                "--points",
                "1",
            ],
            "--points",
        ),
        (
            &[
                "design",
                "sweep",
                "--planner-speed",
                "0.5",
                "--masses",
                "1,-2",
            ],
            "--masses",
        ),
    ];
    for (args, needle) in cases {
        tether()
            .args(*args)
            .assert()
            .code(2)
            .stderr(predicate::str::contains(*needle));
    }
}

#[test]
fn malformed_team_files_exit_two() {
    let dir = std::env::temp_dir().join(format!("tether-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let cases = [
        (
            "unknown.toml",
            "safety_radius = 0.3\ncolour = 2\n[[class]]\n",
            "colour",
        ),
        (
            "nan.toml",
            "safety_radius = nan\n[[class]]\naccel_bound = 5.0\ndisturbance_bound = 0.0\ndesired_speed_bound = 0.0\nplanner_speed = 0.5\n",
            "safety_radius",
        ),
        (
            "missing.toml",
            "safety_radius = 0.3\n[[class]]\naccel_bound = 5.0\n",
            "missing field",
        ),
        (
            "truncated.toml",
            "safety_radius = 0.3\n[[class]\n",
            "not a valid team file",
        ),
    ];
    for (name, text, needle) in cases {
        let path = dir.join(name);
        std::fs::write(&path, text).unwrap();
        tether()
            .args(["design", "--config"])
            .arg(&path)
            .assert()
            .code(2)
            .stderr(predicate::str::contains(needle));
    }
}

#[test]
fn inverse_design_finds_a_certified_limit() {
    let (code, v) = json(&[
        "design",
        "inverse",
        "--bound",
        "prop3",
        "--solve-for",
        "planner-speed",
        "--accel-bound",
        "12.5",
        "--safety-radius",
        "0.3",
        "--sensing-radius",
        "2.26",
    ]);
    assert_eq!(code, 0);
    let rho = v["result"]["value"].as_f64().unwrap();
    // The limit from one forward design and the scaling laws (Δ = 0, v^d = 0):
    // ε* ∝ ω²/μ, and the limit puts r + 4ε* on R, i.e. ε* = (R − r)/4 = 0.49 m.
    let (code, forward) = json(&[
        "design",
        "--bound",
        "prop3",
        "--accel-bound",
        "12.5",
        "--planner-speed",
        "0.5",
        "--safety-radius",
        "0.3",
    ]);
    assert_eq!(code, 0);
    let eps0 = forward["team"]["max_epsilon"].as_f64().unwrap();
    let target = epsilon_budget(2.26, 0.3);
    // R = 2.26 m certifies ρ = 0.5 (the shipped example), and only a little more:
    // ρ* = 0.5 √(0.49/ε*(0.5)) = 0.50103 m/s. ε* is the optimiser's to 1e-8 and the
    // search stops within 1e-9, so the two agree to far better than 1e-6.
    let predicted = 0.5 * (target / eps0).sqrt();
    assert!(
        (rho / predicted - 1.0).abs() < 1e-6,
        "ρ {rho} vs {predicted} by the ω² law"
    );
    let fits = |v: &Value| {
        let eps = v["result"]["design"]["analysis"]["epsilon"]
            .as_f64()
            .unwrap();
        let margin = v["result"]["sensing_margin"].as_f64().unwrap();
        assert_eq!(
            v["result"]["design"]["analysis"]["verdict"]["status"],
            "certified"
        );
        assert!(
            least_radius(0.3, eps) <= 2.26 && margin >= 0.0,
            "ε {eps}, margin {margin}"
        );
    };
    fits(&v);
    let (code, v) = json(&[
        "design",
        "inverse",
        "--bound",
        "prop3",
        "--solve-for",
        "accel-bound",
        "--planner-speed",
        "0.5",
        "--safety-radius",
        "0.3",
        "--sensing-radius",
        "2.26",
    ]);
    assert_eq!(code, 0);
    let mu = v["result"]["value"].as_f64().unwrap();
    // μ* = 12.5 ε*(12.5)/0.49 = 12.4488 m/s², by ε* ∝ 1/μ.
    let predicted = 12.5 * eps0 / target;
    assert!(
        (mu / predicted - 1.0).abs() < 1e-6,
        "μ {mu} vs {predicted} by the 1/μ law"
    );
    fits(&v);
}

#[test]
fn inverse_design_under_the_peak_certificate_follows_its_scaling_laws() {
    // The forward peak-optimal design at ρ = 0.5 m/s, and the ω² and 1/μ laws of
    // ε_pp* (Δ = 0, v^d = 0), predict both inverse answers for R = 1 m.
    let (code, forward) = json(&[
        "design",
        "--bound",
        "peak",
        "--accel-bound",
        "12.5",
        "--planner-speed",
        "0.5",
        "--safety-radius",
        "0.3",
    ]);
    assert_eq!(code, 0);
    assert_eq!(forward["team"]["radii_certificate"], "peak");
    let eps0 = forward["team"]["radii_epsilon"].as_f64().unwrap();
    let target = epsilon_budget(1.0, 0.3);
    let inverse = |unknown: &str, known: &str, value: &str| {
        let (code, v) = json(&[
            "design",
            "inverse",
            "--bound",
            "peak",
            "--solve-for",
            unknown,
            known,
            value,
            "--safety-radius",
            "0.3",
            "--sensing-radius",
            "1",
        ]);
        assert_eq!(code, 0);
        assert_eq!(v["bound"], "peak");
        let bound = &v["result"]["tracking_bound"];
        assert_eq!(bound["certificate"], "peak");
        assert_eq!(v["result"]["peak"]["verdict"]["status"], "certified");
        assert!(least_radius(0.3, bound["epsilon"].as_f64().unwrap()) < 1.0);
        v["result"]["value"].as_f64().unwrap()
    };
    let rho = inverse("planner-speed", "--accel-bound", "12.5");
    let predicted = 0.5 * (target / eps0).sqrt();
    assert!(
        (rho / predicted - 1.0).abs() < 1e-6,
        "ρ {rho} vs {predicted}"
    );
    let mu = inverse("accel-bound", "--planner-speed", "0.5");
    let predicted = 12.5 * eps0 / target;
    assert!((mu / predicted - 1.0).abs() < 1e-6, "μ {mu} vs {predicted}");
}

#[test]
fn sweep_reproduces_the_prop_3_line_and_is_thread_count_independent() {
    let args = [
        "design",
        "sweep",
        "--mass-range",
        "0.5",
        "5",
        "--points",
        "10",
        "--planner-speed",
        "0.5",
        "--safety-radius",
        "0.3",
        "--json",
    ];
    let one = tether()
        .args(args)
        .env("RAYON_NUM_THREADS", "1")
        .output()
        .unwrap();
    let two = tether()
        .args(args)
        .env("RAYON_NUM_THREADS", "2")
        .output()
        .unwrap();
    assert_eq!(one.status.code(), Some(0));
    assert_eq!(one.stdout, two.stdout, "output depends on the thread count");
    let v: Value = serde_json::from_slice(&one.stdout).unwrap();
    // μ is what the sweep varies: null in the class, given in each row.
    assert_eq!(v["class"].get("accel_bound"), Some(&Value::Null));
    assert_eq!(v["class"]["planner_speed"], 0.5);
    let rows = v["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 10);
    // With Δ = 0, ε* ∝ 1/μ ∝ m: the least R grows linearly in the mass.
    let first = &rows[0];
    for row in rows {
        let m = row["mass"].as_f64().unwrap();
        let ratio = row["epsilon"].as_f64().unwrap() / first["epsilon"].as_f64().unwrap();
        assert!((ratio / (m / 0.5) - 1.0).abs() < 1e-6);
        let least = row["min_sensing_radius"].as_f64().unwrap();
        assert!((least - least_radius(0.3, row["epsilon"].as_f64().unwrap())).abs() < 1e-12);
    }
}

#[test]
fn help_teaches_the_quantities() {
    tether()
        .args(["design", "--help"])
        .assert()
        .code(0)
        .stdout(predicate::str::contains("m/s²").and(predicate::str::contains("Exit codes")));
    tether()
        .args(["design", "sweep", "--help"])
        .assert()
        .code(0)
        .stdout(predicate::str::contains("--mass-range"));
}

#[test]
fn extreme_numbers_are_shown_in_exponent_form() {
    let out = tether()
        .args(["design", "--accel-bound", "5", "--planner-speed", "-1e300"])
        .output()
        .expect("runs");
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("`--planner-speed` = -1e300"), "{err}");
    let out = tether()
        .args([
            "design",
            "sweep",
            "--accel-bounds",
            "1e300",
            "--planner-speed",
            "0.5",
        ])
        .output()
        .expect("runs");
    assert_eq!(out.status.code(), Some(1), "no design is an answer");
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("μ = 1e300: no design"), "{text}");
    assert!(!text.contains("0000000000"), "{text}");
}

#[test]
fn a_sweep_refuses_flags_it_would_ignore() {
    let cases: [(&[&str], &str); 3] = [
        (
            &["--masses", "1,2", "--sensing-radius", "6"],
            "--sensing-radius",
        ),
        (&["--accel-bounds", "5,10", "--thrust", "30"], "--thrust"),
        (&["--accel-bounds", "5,10", "--points", "3"], "--points"),
    ];
    for (args, flag) in cases {
        tether()
            .args(["design", "sweep", "--planner-speed", "0.5"])
            .args(args)
            .assert()
            .code(2)
            .stderr(predicate::str::contains(format!("error: {flag}")));
    }
    // Where they apply, they are taken.
    tether()
        .args([
            "design",
            "sweep",
            "--planner-speed",
            "0.5",
            "--mass-range",
            "1",
            "2",
        ])
        .args(["--points", "3", "--thrust", "30", "--json"])
        .assert()
        .code(0);
}

fn run(args: &[&str]) -> (i32, String) {
    let out = tether().args(args).output().unwrap();
    (
        out.status.code().unwrap(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
    )
}

const PAPER_ROTORCRAFT: [&str; 5] = ["design", "--accel-bound", "12.5", "--planner-speed", "0.5"];

fn with<'a>(base: &[&'a str], more: &[&'a str]) -> Vec<&'a str> {
    base.iter().chain(more).copied().collect()
}

#[test]
fn bound_prop3_reproduces_the_papers_rule() {
    let (code, v) = json(&with(&PAPER_ROTORCRAFT, &["--bound", "prop3"]));
    assert_eq!(code, 0);
    assert_eq!(v["bound"], "prop3");
    let eps = v["analysis"]["epsilon"].as_f64().unwrap();
    assert_eq!(v["tracking_bound"]["certificate"], "prop3");
    assert_eq!(v["tracking_bound"]["epsilon"].as_f64().unwrap(), eps);
    // ε_pp is reported beside it, with the reversal limit ω²/(μ−Δ) = 0.02 m.
    assert!(v["peak"]["epsilon_pp"].as_f64().unwrap() < eps);
    let limit = v["reversal_limit"].as_f64().unwrap();
    assert!((limit - 0.02).abs() < 1e-12);
    // A team's radii are Prop. 3's, as before the peak certificate.
    let (code, t) = json(&with(
        &PAPER_ROTORCRAFT,
        &["--bound", "prop3", "--safety-radius", "0.3"],
    ));
    assert_eq!(code, 0);
    assert_eq!(t["team"]["radii_certificate"], "prop3");
    assert_eq!(t["team"]["radii_epsilon"], t["team"]["max_epsilon"]);
    assert_eq!(t["team"]["max_epsilon"].as_f64().unwrap(), eps);
}

#[test]
fn bound_peak_designs_for_the_peak_certificate() {
    let (code, v) = json(&with(&PAPER_ROTORCRAFT, &["--bound", "peak"]));
    assert_eq!(code, 0);
    assert_eq!(v["certified"], true);
    assert_eq!(v["bound"], "peak");
    let eps_pp = v["peak"]["epsilon_pp"].as_f64().unwrap();
    assert_eq!(
        v["peak_design"]["analysis"]["epsilon_pp"].as_f64().unwrap(),
        eps_pp
    );
    assert_eq!(v["tracking_bound"]["certificate"], "peak");
    // Far below Prop. 3's ε* ≈ 0.488 m, above the reversal limit.
    assert!(eps_pp < 0.2 && eps_pp > v["reversal_limit"].as_f64().unwrap());
    assert!(v["peak_design"]["evaluations"].as_u64().unwrap() > 0);
    // Prop. 3 does not certify the peak-optimal gains.
    assert_eq!(v["analysis"]["verdict"]["status"], "violated");
    let (code, text) = run(&with(&PAPER_ROTORCRAFT, &["--bound", "peak"]));
    assert_eq!(code, 0);
    assert!(text.contains("Peak-optimal design"), "{text}");
    assert!(text.contains("by the peak certificate"), "{text}");
    // A team: radii from ε_pp, vehicles at rest.
    let (code, t) = json(&with(
        &PAPER_ROTORCRAFT,
        &["--bound", "peak", "--safety-radius", "0.3"],
    ));
    assert_eq!(code, 0);
    let team = &t["team"];
    assert_eq!(team["radii_certificate"], "peak");
    let least = team["min_sensing_radius"].as_f64().unwrap();
    assert!((least - least_radius(0.3, eps_pp)).abs() < 1e-12);
    assert!(team["max_epsilon"].is_null());
    assert_eq!(team["initial_speed_bounds"][0][1].as_f64().unwrap(), 0.0);
}

#[test]
fn bound_peak_designs_for_the_initial_speed_bound() {
    // The paper's rotorcraft starting at up to 0.1 m/s: the peak-optimal gains for
    // v₀, certified at v₀, and a larger ε_pp than from rest.
    let (_, rest) = json(&with(&PAPER_ROTORCRAFT, &["--bound", "peak"]));
    assert!(rest.get("initial_speed").is_none(), "v₀ = 0 is not shown");
    let (code, v) = json(&with(
        &PAPER_ROTORCRAFT,
        &["--bound", "peak", "--initial-speed", "0.1"],
    ));
    assert_eq!(code, 0);
    assert_eq!(v["certified"], true);
    assert_eq!(v["initial_speed"], 0.1);
    let peak = &v["peak_design"]["analysis"];
    assert_eq!(peak["initial_speed"], 0.1);
    assert_eq!(peak["verdict"]["status"], "certified");
    let eps = |v: &Value| v["tracking_bound"]["epsilon"].as_f64().unwrap();
    assert!(eps(&v) > eps(&rest));
    // The design from rest, analysed for the moving start, is not certified.
    let g = &rest["peak_design"]["analysis"];
    let alpha = g["alpha"].to_string();
    let beta = g["beta"].to_string();
    let (code, a) = json(&[
        "design",
        "analyse",
        "--accel-bound",
        "12.5",
        "--planner-speed",
        "0.5",
        "--bound",
        "peak",
        "--alpha",
        &alpha,
        "--beta",
        &beta,
        "--initial-speed",
        "0.1",
    ]);
    assert_eq!(code, 1);
    assert_eq!(a["initial_speed"], 0.1);
    assert_ne!(a["peak"]["verdict"]["status"], "certified");
    // The tables show v₀.
    let (code, text) = run(&with(
        &PAPER_ROTORCRAFT,
        &["--bound", "peak", "--initial-speed", "0.1"],
    ));
    assert_eq!(code, 0);
    assert!(text.contains("v₀ = 0.1 m/s"), "{text}");
    assert!(text.contains("initial-speed bound"), "{text}");
    // A team from flags: the class's start bound is v₀.
    let (code, t) = json(&with(
        &PAPER_ROTORCRAFT,
        &[
            "--bound",
            "peak",
            "--initial-speed",
            "0.1",
            "--safety-radius",
            "0.3",
        ],
    ));
    assert_eq!(code, 0);
    assert_eq!(t["team"]["initial_speed_bounds"][0][1], 0.1);
    assert_eq!(t["team"]["radii_epsilon"].as_f64().unwrap(), eps(&v));
    // Past Prop. 3's v̄ (about 0.77 m/s), `best` bounds the start by the peak
    // certificate only where it holds; `prop3` certifies nothing.
    let (code, p3) = json(&with(
        &PAPER_ROTORCRAFT,
        &["--bound", "prop3", "--initial-speed", "1"],
    ));
    assert_eq!(code, 1);
    assert!(p3["tracking_bound"].is_null());
    let (code, fast) = json(&with(
        &PAPER_ROTORCRAFT,
        &["--bound", "peak", "--initial-speed", "1"],
    ));
    assert_eq!(code, 0);
    assert!(eps(&fast) > eps(&v));
    // Bad values name the flag, exit 2; a team file carries its own v₀.
    for bad in ["-0.1", "nan", "inf"] {
        tether()
            .args(with(&PAPER_ROTORCRAFT, &["--initial-speed", bad]))
            .assert()
            .code(2)
            .stderr(predicate::str::contains("--initial-speed"));
    }
    tether()
        .args([
            "design",
            "--config",
            "examples/two-rotorcraft.toml",
            "--initial-speed",
            "0.1",
        ])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("initial_speed"));
}

#[test]
fn bound_best_is_the_default_and_takes_the_best_certified_design() {
    let (code, default) = json(&with(&PAPER_ROTORCRAFT, &["--safety-radius", "0.3"]));
    assert_eq!(code, 0);
    let (_, best) = json(&with(
        &PAPER_ROTORCRAFT,
        &["--bound", "best", "--safety-radius", "0.3"],
    ));
    assert_eq!(default, best);
    let (_, peak) = json(&with(
        &PAPER_ROTORCRAFT,
        &["--bound", "peak", "--safety-radius", "0.3"],
    ));
    let (_, prop3) = json(&with(
        &PAPER_ROTORCRAFT,
        &["--bound", "prop3", "--safety-radius", "0.3"],
    ));
    let team = &best["team"];
    let class = &team["classes"][0];
    // The better certified of the two optimal designs: here the peak certificate's,
    // below ε_pp at Prop. 3's optimal gains, which is below Prop. 3's ε.
    let eps = |v: &Value| v["team"]["radii_epsilon"].as_f64().unwrap();
    let at_prop3_gains = prop3["team"]["classes"][0]["peak"]["epsilon_pp"]
        .as_f64()
        .unwrap();
    assert!(eps(&best) < at_prop3_gains && at_prop3_gains < eps(&prop3));
    assert_eq!(eps(&best).to_bits(), eps(&peak).to_bits());
    assert_eq!(class["objective"], "peak");
    assert_eq!(team["radii_certificate"], "peak");
    assert_eq!(
        class["peak"]["alpha"],
        peak["team"]["classes"][0]["peak"]["alpha"]
    );
    // Prop. 3's design is kept beside it.
    assert_eq!(
        class["prop3_design"]["analysis"]["gains"],
        prop3["team"]["classes"][0]["analysis"]["gains"]
    );
    let (code, text) = run(&with(&PAPER_ROTORCRAFT, &["--safety-radius", "0.3"]));
    assert_eq!(code, 0);
    assert!(text.contains("radii set by"), "{text}");
    assert!(text.contains("Peak-optimal design"), "{text}");
    assert!(text.contains("Prop. 3's optimal design (α = "), "{text}");
}

#[test]
fn a_held_loop_is_bounded_by_the_peak_certificate_of_its_design_disturbance() {
    // At 1 kHz the peak-optimal gains are designed for Δ_d ≥ Δ + δ_h; the hold is
    // re-derived here from the printed gains, and costs ε_pp a little.
    let (code, v) = json(&with(
        &PAPER_ROTORCRAFT,
        &["--bound", "peak", "--control-rate", "1000"],
    ));
    assert_eq!(code, 0);
    // The least of the peak certificates: at Δ_d, or the held loop's own.
    let cert = v["tracking_bound"]["certificate"].as_str().unwrap();
    assert!(["peak-at-design", "sampled-peak"].contains(&cert), "{cert}");
    let d = &v["peak_design"]["analysis"];
    let (alpha, beta) = (d["alpha"].as_f64().unwrap(), d["beta"].as_f64().unwrap());
    let dd = v["design_disturbance"].as_f64().unwrap();
    let delta_h = 1e-3 * (alpha * 12.5 + beta * ((12.5 + dd) / (2.0 * alpha) + 0.5));
    assert!(delta_h <= dd, "δ_h {delta_h} Δ_d {dd}");
    assert_eq!(v["hold"]["covered"], true);
    // The certificate's levels are those of Δ_d, which the tracker runs with.
    let v_bar = (12.5 + dd) / (2.0 * alpha);
    assert!((d["speed_bound"].as_f64().unwrap() / v_bar - 1.0).abs() < 1e-12);
    let held = v["tracking_bound"]["epsilon"].as_f64().unwrap();
    let (code, c) = json(&with(&PAPER_ROTORCRAFT, &["--bound", "peak"]));
    assert_eq!(code, 0);
    let continuous = c["tracking_bound"]["epsilon"].as_f64().unwrap();
    assert!(
        held > continuous && held < 1.2 * continuous,
        "{held} {continuous}"
    );
    tether()
        .args(with(&PAPER_ROTORCRAFT, &["--bound", "nonsense"]))
        .assert()
        .code(2);
    // best with a rate: the same peak-optimal gains for the hold, bounded by the
    // least certified ε of every certificate there.
    let (code, v) = json(&with(&PAPER_ROTORCRAFT, &["--control-rate", "1000"]));
    assert_eq!(code, 0);
    assert_eq!(v["objective"], "peak");
    assert!(v["tracking_bound"]["epsilon"].as_f64().unwrap() <= held);
    assert!(
        v["tracking_bound"]["epsilon"].as_f64().unwrap()
            < v["analysis"]["epsilon"].as_f64().unwrap()
    );
}

#[test]
fn bound_peak_refuses_gains_that_saturate() {
    // The paper's Sec. VI gains leave the linear regime: the peak certificate says
    // nothing, and Prop. 3 fails for them too.
    let (code, v) = json(&[
        "design",
        "analyse",
        "--alpha",
        "8.9",
        "--beta",
        "80",
        "--accel-bound",
        "12.5",
        "--planner-speed",
        "0.5",
        "--bound",
        "peak",
    ]);
    assert_eq!(code, 1);
    assert_eq!(v["peak"]["verdict"]["status"], "violated");
    assert!(v["tracking_bound"].is_null());
}

#[test]
fn bound_infeasible_class_exits_one() {
    let (code, v) = json(&[
        "design",
        "--accel-bound",
        "3",
        "--disturbance-bound",
        "1",
        "--planner-speed",
        "0.5",
        "--bound",
        "peak",
    ]);
    assert_eq!(code, 1);
    assert_eq!(v["no_design"]["kind"], "infeasible");
}

#[test]
fn design_sweep_shows_the_peak_line_below_prop3s() {
    let (code, v) = json(&[
        "design",
        "sweep",
        "--masses",
        "1,2,4",
        "--planner-speed",
        "0.5",
        "--safety-radius",
        "0.3",
    ]);
    assert_eq!(code, 0);
    for row in v["rows"].as_array().unwrap() {
        let eps = row["epsilon"].as_f64().unwrap();
        let peak = row["peak_epsilon"].as_f64().unwrap();
        assert!(peak < eps / 4.0, "{row}");
        let least = row["peak_min_sensing_radius"].as_f64().unwrap();
        assert!((least - least_radius(0.3, peak)).abs() < 1e-12);
    }
}

/// `tether design inverse` for the paper's rotorcraft (r = 0.3 m, R = 1 m), with
/// `more` flags, as JSON.
fn inverse_rotorcraft(unknown: &str, more: &[&str]) -> (i32, Value) {
    let known: &[&str] = match unknown {
        "planner-speed" => &["--accel-bound", "12.5"],
        _ => &["--planner-speed", "0.5"],
    };
    let base = [
        &["design", "inverse", "--solve-for", unknown][..],
        known,
        &["--safety-radius", "0.3", "--sensing-radius", "1"],
        more,
    ]
    .concat();
    json(&base)
}

/// The bound `tether design` certifies for the rotorcraft at ρ (or μ) = `value`,
/// for starts ‖q̇(0)‖ ≤ `v0`, under `bound`: the forward design, or `None`.
fn forward_bound(unknown: &str, value: f64, bound: &str, v0: &str) -> Option<f64> {
    let value = value.to_string();
    let class: [&str; 4] = match unknown {
        "planner-speed" => ["--accel-bound", "12.5", "--planner-speed", &value],
        _ => ["--accel-bound", &value, "--planner-speed", "0.5"],
    };
    let args = [
        &["design"][..],
        &class,
        &["--bound", bound, "--initial-speed", v0],
    ]
    .concat();
    let (_, v) = json(&args);
    v["tracking_bound"]["epsilon"].as_f64()
}

#[test]
fn inverse_design_for_a_moving_start_designs_every_value_for_it() {
    for (unknown, faster_is_worse) in [("planner-speed", true), ("accel-bound", false)] {
        for bound in ["peak", "best"] {
            let (_, rest) = inverse_rotorcraft(unknown, &["--bound", bound]);
            assert!(rest.get("initial_speed").is_none(), "v₀ = 0 is not shown");
            // --initial-speed 0 is the search from rest, to the bit.
            let (_, zero) =
                inverse_rotorcraft(unknown, &["--bound", bound, "--initial-speed", "0"]);
            assert_eq!(zero, rest);
            let (code, v) =
                inverse_rotorcraft(unknown, &["--bound", bound, "--initial-speed", "0.1"]);
            assert_eq!(code, 0, "{unknown} {bound}");
            assert_eq!(v["initial_speed"], 0.1);
            assert_eq!(v["certified"], true);
            let value = v["result"]["value"].as_f64().unwrap();
            let from_rest = rest["result"]["value"].as_f64().unwrap();
            // A moving start asks for a slower planner or more acceleration.
            if faster_is_worse {
                assert!(value < from_rest, "{bound}: {value} {from_rest}");
            } else {
                assert!(value > from_rest, "{bound}: {value} {from_rest}");
            }
            assert_eq!(v["result"]["peak"]["initial_speed"], 0.1);
            // Checked against the forward design at v₀ (an independent run): the value
            // found certifies R, a value 1e-6 beyond it does not.
            let fits = |x: f64| {
                forward_bound(unknown, x, bound, "0.1").is_some_and(|e| least_radius(0.3, e) < 1.0)
            };
            assert!(fits(value), "{unknown} {bound}");
            let beyond = if faster_is_worse {
                value * (1.0 + 1e-6)
            } else {
                value * (1.0 - 1e-6)
            };
            assert!(!fits(beyond), "{unknown} {bound}");
        }
    }
    // The tables say v₀ under the class.
    let (code, text) = run(&[
        "design",
        "inverse",
        "--solve-for",
        "planner-speed",
        "--accel-bound",
        "12.5",
        "--safety-radius",
        "0.3",
        "--sensing-radius",
        "1",
        "--bound",
        "peak",
        "--initial-speed",
        "0.3",
    ]);
    assert_eq!(code, 0);
    assert!(
        text.contains("starting no faster than v₀ = 0.3 m/s"),
        "{text}"
    );
    // A start no tracker can absorb within R: not certified (exit 1), with the reason.
    let (code, v) = inverse_rotorcraft(
        "planner-speed",
        &["--bound", "peak", "--initial-speed", "5"],
    );
    assert_eq!(code, 1);
    assert_eq!(v["no_design"]["kind"], "infeasible");
    let why = v["no_design"]["reason"].as_str().unwrap();
    assert!(why.contains("v₀ = 5 m/s"), "{v}");
    // Bad values name the flag, exit 2.
    for bad in ["-0.1", "nan", "inf"] {
        for unknown in ["planner-speed", "accel-bound"] {
            let known = if unknown == "planner-speed" {
                "--accel-bound"
            } else {
                "--planner-speed"
            };
            tether()
                .args([
                    "design",
                    "inverse",
                    "--solve-for",
                    unknown,
                    known,
                    "1",
                    "--safety-radius",
                    "0.3",
                    "--sensing-radius",
                    "1",
                    "--initial-speed",
                    bad,
                ])
                .assert()
                .code(2)
                .stderr(predicate::str::contains("--initial-speed"));
        }
    }
}

#[test]
fn a_sweep_for_a_moving_start_designs_the_peak_line_for_it() {
    let sweep = |more: &[&str]| {
        let args = [
            &[
                "design",
                "sweep",
                "--masses",
                "1,2,4",
                "--planner-speed",
                "0.5",
            ][..],
            &["--safety-radius", "0.3"],
            more,
        ]
        .concat();
        json(&args)
    };
    let (_, rest) = sweep(&[]);
    assert!(rest.get("initial_speed").is_none());
    let (code, v) = sweep(&["--initial-speed", "0.3"]);
    assert_eq!(code, 0);
    assert_eq!(v["initial_speed"], 0.3);
    for (row, at_rest) in v["rows"]
        .as_array()
        .unwrap()
        .iter()
        .zip(rest["rows"].as_array().unwrap())
    {
        // Prop. 3's line does not move (v₀ = 0.3 m/s < v̄ ≈ 0.77 m/s); the peak line
        // rises, to the forward peak design for v₀ at that μ.
        assert_eq!(row["epsilon"], at_rest["epsilon"]);
        let pp = row["peak_epsilon"].as_f64().unwrap();
        assert!(pp > at_rest["peak_epsilon"].as_f64().unwrap());
        let mu = row["accel_bound"].as_f64().unwrap();
        let own = forward_bound("accel-bound", mu, "peak", "0.3").unwrap();
        assert!((pp / own - 1.0).abs() < 1e-9, "{pp} {own}");
    }
    // Past Prop. 3's v̄ its line is left out, with the reason: not certified.
    let (code, v) = sweep(&["--initial-speed", "2"]);
    assert_eq!(code, 1);
    let row = &v["rows"][0];
    assert!(row["epsilon"].is_null() && row["peak_epsilon"].is_f64());
    assert!(
        row["reason"].as_str().unwrap().contains("Prop. 1 needs"),
        "{row}"
    );
    tether()
        .args([
            "design",
            "sweep",
            "--masses",
            "1,2",
            "--planner-speed",
            "0.5",
            "--initial-speed",
            "-1",
        ])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("--initial-speed"));
}

#[test]
fn design_analyse_bounds_a_moving_start_by_the_sharper_cover() {
    // The rotorcraft's peak gains designed for v₀ = 0.3 m/s sit on ε_pp = ε̄ of the
    // sum of the sups; `design analyse` at them, for the same v₀, bounds the
    // supremum itself: certified, with a smaller ε_pp and sup ‖q̇‖.
    let (code, d) = json(&with(
        &PAPER_ROTORCRAFT,
        &["--bound", "peak", "--initial-speed", "0.3"],
    ));
    assert_eq!(code, 0);
    let design = &d["peak_design"]["analysis"];
    let (alpha, beta) = (design["alpha"].to_string(), design["beta"].to_string());
    let analyse = |v0: &str| {
        json(&[
            "design",
            "analyse",
            "--accel-bound",
            "12.5",
            "--planner-speed",
            "0.5",
            "--bound",
            "peak",
            "--alpha",
            &alpha,
            "--beta",
            &beta,
            "--initial-speed",
            v0,
        ])
    };
    let (code, a) = analyse("0.3");
    assert_eq!(code, 0);
    let f = |v: &Value, k: &str| v[k].as_f64().unwrap();
    assert!(
        f(&a["peak"], "epsilon_pp") < 0.99 * f(design, "epsilon_pp"),
        "{a}"
    );
    assert!(
        f(&a["peak"], "speed_peak") < 0.9 * f(design, "speed_peak"),
        "{a}"
    );
    // No tracker does better than the reversal limit, nor than the start's own
    // transient from rest (E(∞) ≤ sup E): the bound stays above both.
    let (_, rest) = analyse("0");
    assert!(f(&a["peak"], "epsilon_pp") > f(&rest["peak"], "epsilon_pp"));
    assert!(f(&a["peak"], "epsilon_pp") > f(&a["peak"], "reversal_limit"));
}
