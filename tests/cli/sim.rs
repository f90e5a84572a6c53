//! `tether sim`: scenario runs, traces, the hypotheses check and bad input.

use predicates::prelude::*;
use serde_json::Value;

use crate::common::*;

#[test]
fn sim_certified_swap_passes_and_reports_json() {
    let out = tether()
        .args(["sim", "scenarios/paper-swap-certified.toml", "--json"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0));
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["passed"], true);
    assert_eq!(v["hypotheses"]["guaranteed"], true);
    let r = &v["report"];
    assert_eq!(r["arrived"], 2);
    assert!(r["min_vehicle_distance"]["distance"].as_f64().unwrap() > 0.3);
    assert!(r["worst_tracking"]["ratio"].as_f64().unwrap() < 1.0);
}

#[test]
fn sim_reports_every_certified_bound_beside_the_one_it_uses() {
    // Prop. 3's swap: ε from Prop. 3, the peak certificate's ε_pp reported beside
    // it (not used), and the reversal limit ω²/(μ − Δ).
    let (code, v) = json(&["sim", "scenarios/paper-swap-certified.toml"]);
    assert_eq!(code, 0);
    let b = &v["hypotheses"]["bounds"][0][1];
    let (prop3, peak) = (b["prop3"].as_f64().unwrap(), b["peak"].as_f64().unwrap());
    assert_eq!(
        Some(prop3),
        v["hypotheses"]["certified_epsilon"][0][1].as_f64()
    );
    // Both bound what the run saw (independent evidence), and the peak
    // certificate is the sharper one; neither beats what any tracker can do.
    let seen = v["report"]["worst_tracking"]["value"].as_f64().unwrap();
    let limit = b["reversal_limit"].as_f64().unwrap();
    let (omega, mu) = (0.5, 12.5); // v^d + ρ and μ of the file, Δ = 0
    assert!((limit - omega * omega / mu).abs() <= 1e-15, "{limit}");
    assert!(seen < peak && peak < prop3 && limit < peak, "{b} {seen}");
    let out = tether()
        .args(["sim", "scenarios/paper-swap-certified.toml"])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("(not used: the scenario's bound is Prop. 3)"),
        "{text}"
    );
    // The peak scenario: ε from the least of the peak certificates (at Δ_d, or the
    // held loop's own), Prop. 3 does not certify its gains.
    let (code, v) = json(&["sim", "scenarios/paper-swap-peak.toml"]);
    assert_eq!(code, 0);
    let b = &v["hypotheses"]["bounds"][0][1];
    assert!(b["prop3"].is_null(), "{b}");
    let least = b["peak"]
        .as_f64()
        .unwrap()
        .min(b["held_peak"].as_f64().unwrap());
    assert_eq!(
        Some(least),
        v["hypotheses"]["certified_epsilon"][0][1].as_f64()
    );
}

#[test]
fn sim_controller_override_and_failures_exit_one() {
    tether()
        .args([
            "sim",
            "scenarios/paper-swap.toml",
            "--controller",
            "baseline",
        ])
        .assert()
        .code(1)
        .stdout(predicate::str::contains("collision"));
    tether()
        .args([
            "sim",
            "scenarios/paper-swap.toml",
            "--controller",
            "baseline-matched",
        ])
        .assert()
        .code(1)
        .stdout(predicate::str::contains("deadlock"));
    tether()
        .args(["sim", "scenarios/concentric-circles.toml"])
        .assert()
        .code(1)
        .stdout(predicate::str::contains("IV.2"));
}

#[test]
fn sim_writes_a_trace() {
    let path = std::env::temp_dir().join(format!("tether-trace-{}.csv", std::process::id()));
    tether()
        .args([
            "sim",
            "scenarios/paper-swap-certified.toml",
            "--duration",
            "1",
            "--trace-every",
            "100",
            "--trace",
        ])
        .arg(&path)
        .assert()
        .code(1); // 1 s is too short to arrive
    let text = std::fs::read_to_string(&path).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some("t,vehicle,qx,qy,vx,vy,px,py,ux,uy,clock")
    );
    // t = 0, then every 100th of 1000 periods, 2 vehicles; no input before t = 0.
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 22);
    assert!(rows[0].starts_with("0,0,-3,0,0,0,-3,0,,,"), "{}", rows[0]);
    assert!(rows[2].starts_with("0.1,0,"), "{}", rows[2]);
}

#[test]
fn sim_refuses_a_start_that_breaks_the_hypotheses_unless_forced() {
    let dir = std::env::temp_dir().join(format!("tether-sim-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let text = std::fs::read_to_string("scenarios/paper-swap-certified.toml")
        .unwrap()
        .replace("start = [3.0, 0.0]", "start = [-1.6, 0.0]");
    let path = dir.join("close.toml");
    std::fs::write(&path, text).unwrap();
    tether()
        .args(["sim"])
        .arg(&path)
        .assert()
        .code(2)
        .stderr(predicate::str::contains("Prop. 4").and(predicate::str::contains("--force")));
    tether()
        .args(["sim", "--force", "--duration", "2"])
        .arg(&path)
        .assert()
        .code(1) // it runs, but 2 s is too short to arrive
        .stdout(predicate::str::contains("running anyway"));
}

#[test]
fn sim_bad_input_exits_two() {
    tether()
        .args(["sim", "no-such-file.toml"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("no-such-file.toml"));
    tether()
        .args(["sim", "scenarios/paper-swap.toml", "--duration", "-3"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("duration"));
    tether()
        .args(["sim", "scenarios/paper-swap.toml", "--threads", "0"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("--threads"));
    tether()
        .args(["sim", "scenarios/paper-swap.toml", "--trace-every", "0"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("--trace-every"));
}

#[test]
fn sizes_beyond_what_a_run_can_do_are_refused_with_the_limit() {
    let cases: [(&[&str], &str); 7] = [
        (
            &[
                "design",
                "sweep",
                "--planner-speed",
                "1",
                "--safety-radius",
                "1",
                "--accel-range",
                "5",
                "10",
                "--points",
                "18446744073709551615",
            ],
            "2 to 100000 points",
        ),
        (
            &["sweep", "rmin", "--points", "100001"],
            "2 to 100000 points",
        ),
        // Below what a double resolves, the bisection on R would never stop.
        (
            &["sweep", "rmin", "--tolerance", "1e-16"],
            "at least 1e-9 × --max-radius",
        ),
        (
            &[
                "bench",
                "sim",
                "--agents",
                "2",
                "--steps",
                "1",
                "--threads",
                "100000",
            ],
            "from 1 to 1024",
        ),
        (
            &["sweep", "rmin", "--max-radius", "0.1"],
            "invalid `--max-radius` = 0.1 m",
        ),
        (
            &["bench", "sim", "--agents", "100000000000", "--steps", "1"],
            "invalid `--agents` = 100000000000: give 2 to 10000000",
        ),
        (
            &["bench", "campaign", "--runs", "18446744073709551615"],
            "invalid `--runs`",
        ),
    ];
    for (args, needle) in cases {
        tether()
            .args(args)
            .assert()
            .code(2)
            .stderr(predicate::str::contains(needle));
    }
}

#[test]
fn sim_runs_the_worst_case_disturbance_and_names_its_bad_fields() {
    let dir = tempfile::tempdir().expect("tmp");
    // A team with Δ > 0 and no disturbance table of its own.
    let base = std::fs::read_to_string("scenarios/search-gusty-team.toml").unwrap();
    let with = |table: &str| {
        let path = dir.path().join("worst.toml");
        std::fs::write(&path, format!("{base}\n[disturbance]\n{table}")).unwrap();
        path
    };
    // The same file, the same run, bit for bit.
    let good = with("kind = \"worst-case\"\npeak_time = 3.0\ndirection = [0.0, 1.0]\n");
    let run = || {
        tether()
            .args(["sim", good.to_str().unwrap(), "--duration", "4", "--json"])
            .output()
            .unwrap()
    };
    let (a, b) = (run(), run());
    assert!(matches!(a.status.code(), Some(0 | 1)), "{a:?}");
    assert_eq!(a.stdout, b.stdout);
    for (table, field) in [
        (
            "kind = \"worst-case\"\npeak_time = 0.0\n",
            "disturbance.peak_time",
        ),
        (
            "kind = \"worst-case\"\npeak_time = 1.0\nfraction = 1.0\n",
            "disturbance.fraction",
        ),
        (
            "kind = \"worst-case\"\npeak_time = 1.0\ndirection = [0.0, 0.0, 1.0]\n",
            "disturbance.direction",
        ),
        ("kind = \"worst-case\"\n", "peak_time"),
    ] {
        tether()
            .args(["sim", with(table).to_str().unwrap()])
            .assert()
            .code(2)
            .stderr(predicate::str::contains(field));
    }
}
