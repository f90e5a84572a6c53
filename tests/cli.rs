//! End-to-end tests of the `tether` binary: exit codes, messages and JSON.

use assert_cmd::Command;
use predicates::prelude::*;
use serde_json::Value;

fn tether() -> Command {
    Command::cargo_bin("tether").expect("the binary is built")
}

fn json(args: &[&str]) -> (i32, Value) {
    let out = tether().args(args).arg("--json").output().unwrap();
    let code = out.status.code().unwrap();
    let value = serde_json::from_slice(&out.stdout)
        .unwrap_or_else(|e| panic!("not JSON ({e}): {}", String::from_utf8_lossy(&out.stdout)));
    (code, value)
}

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
    let eps = team["max_epsilon"].as_f64().unwrap();
    let least = team["min_sensing_radius"].as_f64().unwrap();
    assert!((least - (0.3 + 4.0 * eps)).abs() < 1e-12);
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
    let e = v["design"]["epsilon"].as_f64().unwrap();
    // The same class designed twice as hard (μ ×2) halves ε*.
    let (_, w) = json(&[
        "design",
        "optimise",
        "--accel-bound",
        "10",
        "--planner-speed",
        "0.5",
    ]);
    let e2 = w["design"]["epsilon"].as_f64().unwrap();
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
        a["design"]["epsilon"].as_f64().unwrap(),
        b["design"]["epsilon"].as_f64().unwrap(),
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
    assert_eq!(v["design"]["verdict"]["status"], "violated");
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
    let g = &d["design"]["gains"];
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
    assert_eq!(a["design"]["epsilon"], d["design"]["epsilon"]);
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
        "--accel-bound",
        "12.5",
        "--planner-speed",
        "0.5",
        "--safety-radius",
        "0.3",
    ]);
    assert_eq!(code, 0);
    let eps0 = forward["team"]["max_epsilon"].as_f64().unwrap();
    let target = (2.26 - 0.3) / 4.0;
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
            0.3 + 4.0 * eps <= 2.26 && margin >= 0.0,
            "ε {eps}, margin {margin}"
        );
    };
    fits(&v);
    let (code, v) = json(&[
        "design",
        "inverse",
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
        assert!((least - 0.3 - 4.0 * row["epsilon"].as_f64().unwrap()).abs() < 1e-12);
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

// ---------------------------------------------------------------------------
// tether sim and tether bench
// ---------------------------------------------------------------------------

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
fn bench_sim_reports_agent_steps_per_second() {
    let out = tether()
        .args([
            "bench",
            "sim",
            "--agents",
            "200,300",
            "--threads",
            "1,2",
            "--steps",
            "5",
            "--json",
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0));
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    let rows = v.as_array().expect("rows");
    // One row for each agents × threads asked for.
    let mut asked: Vec<(u64, u64)> = rows
        .iter()
        .map(|r| {
            (
                r["agents"].as_u64().unwrap(),
                r["threads"].as_u64().unwrap(),
            )
        })
        .collect();
    asked.sort_unstable();
    assert_eq!(asked, [(200, 1), (200, 2), (300, 1), (300, 2)]);
    for row in rows {
        let f = |k: &str| row[k].as_f64().unwrap_or_else(|| panic!("{k}: {row}"));
        let (agents, threads) = (f("agents"), f("threads"));
        assert_eq!(row["steps"], 5);
        // The rate is the agent-steps timed over the seconds they took, and the
        // per-thread rate that over the threads.
        let seconds = f("seconds");
        assert!(seconds > 0.0 && seconds.is_finite(), "{row}");
        let rate = f("agent_steps_per_second");
        assert!(
            (rate * seconds / (agents * 5.0) - 1.0).abs() < 1e-12,
            "{rate}/s over {seconds} s is not {agents} × 5 agent-steps"
        );
        let per_thread = f("agent_steps_per_second_per_thread");
        assert!((per_thread * threads / rate - 1.0).abs() < 1e-12, "{row}");
        // The heap the simulation holds: a whole number of bytes over the agents, at
        // least each agent's state (8 f64), input (2) and running metrics (8 words),
        // far from a whole page an agent.
        let bytes = f("bytes_per_agent");
        let total = bytes * agents;
        assert!((total - total.round()).abs() < 1e-6, "{total} bytes in all");
        assert!(
            (8.0 * 18.0..4096.0).contains(&bytes),
            "{bytes} bytes an agent"
        );
    }
}

#[test]
fn sweep_rmin_reports_json_and_rejects_bad_ranges() {
    let out = tether()
        .args([
            "sweep",
            "rmin",
            "--points",
            "2",
            "--duration",
            "12",
            "--controllers",
            "two-layer",
            "--json",
        ])
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    let points = v["points"].as_array().unwrap();
    assert_eq!(points.len(), 2);
    for p in points {
        let r_min = p["r_min"].as_f64().unwrap();
        assert!(r_min > 0.3 && r_min < p["prop3_line"].as_f64().unwrap());
    }
    let svg = std::env::temp_dir().join(format!("tether-fig5-{}.svg", std::process::id()));
    tether()
        .args([
            "sweep",
            "rmin",
            "--points",
            "2",
            "--duration",
            "12",
            "--controllers",
            "two-layer",
            "--svg",
        ])
        .arg(&svg)
        .assert()
        .code(0);
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.starts_with("<svg") && text.contains("Prop. 3") && text.contains("two-layer"));
    tether()
        .args(["sweep", "rmin", "--mass-range", "0", "5"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("--mass-range"));
    tether()
        .args(["sweep", "rmin", "--epsilon-value", "-1"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("--epsilon-value"));
}

// ---------------------------------------------------------------------------
// Campaigns.
// ---------------------------------------------------------------------------

/// The duration of the swap runs in the interruption tests. The campaigns they
/// interrupt hold after a few runs (`--hold-after`) until the signal comes, so the
/// signal lands while they run however fast the machine is.
const INTERRUPTIBLE: f64 = 6.0;

/// A campaign of `replicates` jittered Sec. VI swaps, in a temporary directory.
fn swap_campaign(dir: &std::path::Path, replicates: u32, duration: f64) -> std::path::PathBuf {
    let scenario = std::fs::canonicalize("scenarios/paper-swap.toml").expect("shipped");
    let path = dir.join("campaign.toml");
    std::fs::write(
        &path,
        format!(
            "scenario = {:?}\nseed = 11\nreplicates = {replicates}\n\
             [[vary]]\nfield = \"perturb.start_jitter\"\nvalues = [0.02]\n\
             [[vary]]\nfield = \"duration\"\nvalues = [{duration:?}]\n",
            scenario.display().to_string()
        ),
    )
    .expect("write");
    path
}

/// How many finished parts (not temporary files) a results directory holds.
fn finished_parts(out: &std::path::Path) -> usize {
    std::fs::read_dir(out.join("parts")).map_or(0, |d| {
        d.filter(|e| {
            e.as_ref()
                .is_ok_and(|e| e.path().extension().is_some_and(|x| x == "parquet"))
        })
        .count()
    })
}

/// Starts `tether campaign` on one thread and returns once it has a finished part
/// on disk (and is not done).
fn spawn_until_a_part(
    campaign: &std::path::Path,
    out: &std::path::Path,
    stderr: std::process::Stdio,
) -> std::process::Child {
    let bin = assert_cmd::cargo::cargo_bin("tether");
    let child = std::process::Command::new(&bin)
        .args([
            "campaign",
            arg(campaign),
            "--out",
            arg(out),
            "--threads",
            "1",
            "--hold-after",
            "5",
        ])
        .stdout(std::process::Stdio::null())
        .stderr(stderr)
        .spawn()
        .expect("spawn");
    let started = std::time::Instant::now();
    while finished_parts(out) == 0 {
        assert!(
            !out.join("results.parquet").exists(),
            "the campaign finished before it could be interrupted: make it longer"
        );
        assert!(started.elapsed().as_secs() < 300, "no part written");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    child
}

fn arg(p: &std::path::Path) -> &str {
    p.to_str().expect("utf-8 path")
}

/// `tether campaign [SUB...] FILE --out DIR`.
fn campaign_cmd(sub: &[&str], campaign: &std::path::Path, out: &std::path::Path) -> Command {
    let mut cmd = tether();
    cmd.arg("campaign")
        .args(sub)
        .args([arg(campaign), "--out", arg(out)]);
    cmd
}

#[test]
fn a_campaign_killed_with_sigkill_resumes_to_the_uninterrupted_results() {
    let dir = tempfile::tempdir().expect("tmp");
    let campaign = swap_campaign(dir.path(), 40, INTERRUPTIBLE);
    let whole = dir.path().join("whole");
    campaign_cmd(&[], &campaign, &whole)
        .assert()
        .code(1) // the paper's ε is exceeded: runs report violations
        .stdout(predicate::str::is_match(r"\nruns +40\n").unwrap());

    let out = dir.path().join("killed");
    let mut child = spawn_until_a_part(&campaign, &out, std::process::Stdio::null());
    child.kill().expect("SIGKILL");
    child.wait().expect("reaped");
    assert!(
        !out.join("results.parquet").exists(),
        "killed before the end"
    );

    let resumed = campaign_cmd(&[], &campaign, &out).output().expect("runs");
    assert_eq!(resumed.status.code(), Some(1));
    let err = String::from_utf8_lossy(&resumed.stderr);
    assert!(err.contains("resuming:"), "{err}");
    for file in ["results.parquet", "summary.json"] {
        assert_eq!(
            std::fs::read(whole.join(file)).expect("whole"),
            std::fs::read(out.join(file)).expect("resumed"),
            "{file} differs"
        );
    }
}

#[test]
fn sim_from_campaign_reproduces_a_run_alone() {
    let dir = tempfile::tempdir().expect("tmp");
    let campaign = swap_campaign(dir.path(), 4, 12.0);
    let out = dir.path().join("out");
    campaign_cmd(&[], &campaign, &out)
        .arg("--json")
        .assert()
        .code(1);
    for k in ["0", "3"] {
        let (_, row) = json(&[
            "campaign",
            "show",
            arg(&campaign),
            "--out",
            arg(&out),
            "--run",
            k,
        ]);
        let (code, sim) = json(&["sim", "--from-campaign", arg(&campaign), "--run", k]);
        assert_eq!(code, 1);
        let report = &sim["report"];
        assert_eq!(row["run"], serde_json::json!(k.parse::<u64>().unwrap()));
        assert_eq!(
            row["min_vehicle_distance"],
            report["min_vehicle_distance"]["distance"]
        );
        assert_eq!(
            row["min_vehicle_time"],
            report["min_vehicle_distance"]["time"]
        );
        assert_eq!(row["planner_substeps"], report["planner_substeps"]);
        assert_eq!(
            row["worst_tracking_ratio"],
            report["worst_tracking"]["ratio"]
        );
        assert_eq!(row["violation_count"], report["violation_count"]);
        assert_eq!(row["arrived"], report["arrived"]);
        assert_eq!(row["last_arrival"], report["last_arrival"]);
        assert_eq!(row["time"], report["time"]);
        assert_eq!(row["steps"], report["steps"]);
        assert_eq!(
            row["min_virtual_distance"],
            report["min_virtual_distance"]["distance"]
        );
        assert_eq!(row["worst_speed_ratio"], report["worst_speed"]["ratio"]);
        assert_eq!(row["worst_input_ratio"], report["worst_input"]["ratio"]);
        assert_eq!(row["stopped_early"], report["stopped_early"]);
        // By hand: the base with the campaign's settings and the row's seed (any u64,
        // which a TOML file cannot always hold) gives the same run.
        let by_hand = dir.path().join(format!("by-hand-{k}.toml"));
        let base = std::fs::read_to_string("scenarios/paper-swap.toml").unwrap();
        std::fs::write(
            &by_hand,
            format!("{base}\n[perturb]\nstart_jitter = 0.02\n"),
        )
        .unwrap();
        let seed = row["seed"].as_u64().expect("a u64 seed").to_string();
        let (_, alone) = json(&["sim", arg(&by_hand), "--duration", "12", "--seed", &seed]);
        assert_eq!(alone["report"], sim["report"], "run {k} by hand");
    }
    // Different runs draw different starts.
    let (_, a) = json(&[
        "campaign",
        "show",
        arg(&campaign),
        "--out",
        arg(&out),
        "--run",
        "0",
    ]);
    let (_, b) = json(&[
        "campaign",
        "show",
        arg(&campaign),
        "--out",
        arg(&out),
        "--run",
        "1",
    ]);
    assert_ne!(a["min_vehicle_distance"], b["min_vehicle_distance"]);
    assert_ne!(a["seed"], b["seed"]);
    // The summary as JSON.
    let (code, summary) = json(&["campaign", "show", arg(&campaign), "--out", arg(&out)]);
    assert_eq!(code, 1);
    assert_eq!(summary["runs"], 4);
    assert_eq!(summary["collisions"], 0);
}

#[test]
fn campaign_shards_merge_on_the_command_line() {
    let dir = tempfile::tempdir().expect("tmp");
    let campaign = swap_campaign(dir.path(), 5, 12.0);
    let whole = dir.path().join("whole");
    campaign_cmd(&[], &campaign, &whole).assert().code(1);
    let mut shards = Vec::new();
    for k in 1..=2 {
        let d = dir.path().join(format!("shard-{k}"));
        campaign_cmd(&[], &campaign, &d)
            .args(["--shard", &format!("{k}/2")])
            .assert()
            .code(1);
        shards.push(d);
    }
    let merged = dir.path().join("merged");
    campaign_cmd(&["merge"], &campaign, &merged)
        .args([arg(&shards[0]), arg(&shards[1])])
        .assert()
        .code(1)
        .stdout(predicate::str::is_match(r"\nruns +5\n").unwrap());
    for file in ["results.parquet", "summary.json"] {
        assert_eq!(
            std::fs::read(whole.join(file)).expect("whole"),
            std::fs::read(merged.join(file)).expect("merged"),
            "{file} differs"
        );
    }
    // Merging again replaces the merged results with the same bytes; --exit-zero
    // exits 0 although runs failed.
    campaign_cmd(&["merge"], &campaign, &merged)
        .args([arg(&shards[0]), arg(&shards[1]), "--exit-zero"])
        .assert()
        .code(0);
    campaign_cmd(&["merge"], &campaign, &merged)
        .arg(arg(&shards[0]))
        .assert()
        .code(2)
        .stderr(predicate::str::contains("missing"));
    // A shard's own directory is never a merge's output.
    tether()
        .args([
            "campaign",
            "merge",
            arg(&campaign),
            "--out",
            arg(&shards[0]),
        ])
        .args([arg(&shards[0]), arg(&shards[1])])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("one of the shards"));
}

#[test]
fn campaign_bad_input_exits_two_and_names_the_field() {
    let dir = tempfile::tempdir().expect("tmp");
    let campaign = swap_campaign(dir.path(), 2, 12.0);
    let out = dir.path().join("out");
    let write = |text: &str| {
        let p = dir.path().join("bad.toml");
        std::fs::write(&p, text).expect("write");
        p
    };
    let no_scenario = write("seed = 1\n");
    campaign_cmd(&[], &no_scenario, &out)
        .assert()
        .code(2)
        .stderr(predicate::str::contains("scenario"));
    let bad_value = std::fs::read_to_string(&campaign)
        .unwrap()
        .replace("[12.0]", "[-1.0]");
    let bad_value = write(&bad_value);
    campaign_cmd(&[], &bad_value, &out)
        .assert()
        .code(2)
        .stderr(predicate::str::contains("duration"));
    let unknown = std::fs::read_to_string(&campaign).unwrap() + "colour = \"red\"\n";
    let unknown = write(&unknown);
    campaign_cmd(&[], &unknown, &out)
        .assert()
        .code(2)
        .stderr(predicate::str::contains("colour"));
    tether()
        .args([
            "campaign",
            arg(&campaign),
            "--out",
            arg(&out),
            "--shard",
            "0/3",
        ])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("numbered 1 to N"));
    // A truncated results file is reported, and left alone.
    campaign_cmd(&[], &campaign, &out).assert().code(1);
    let results = out.join("results.parquet");
    let full = std::fs::read(&results).unwrap();
    std::fs::write(&results, &full[..full.len() - 100]).unwrap();
    campaign_cmd(&[], &campaign, &out)
        .assert()
        .code(2)
        .stderr(predicate::str::contains("corrupt or truncated"));
    assert_eq!(std::fs::read(&results).unwrap().len(), full.len() - 100);
    tether()
        .args(["sim", "--from-campaign", arg(&campaign), "--run", "2"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("numbered 0 to 1"));
}

#[test]
fn reproduce_writes_the_comparison_and_the_plots() {
    let dir = tempfile::tempdir().expect("tmp");
    let out = dir.path().join("repro");
    let (code, rows) = json(&["reproduce", "--out", arg(&out)]);
    // The paper and Tether differ in places; the command says so with exit 1.
    assert_eq!(code, 1);
    let rows = rows.as_array().expect("rows");
    let read = |file: &str| std::fs::read_to_string(out.join(file)).expect(file);
    // The JSON file holds exactly the rows printed, and the Markdown table each of
    // them, cell by cell.
    let saved: Value = serde_json::from_str(&read("paper-vs-tether.json")).expect("JSON");
    assert_eq!(saved.as_array(), Some(rows));
    let md = read("paper-vs-tether.md");
    for r in rows {
        let cell = |k: &str| r[k].as_str().unwrap_or_else(|| panic!("{k}: {r}"));
        let agrees = if r["agrees"].as_bool().expect("agrees") {
            "yes"
        } else {
            "**no**"
        };
        let line = format!(
            "| {} | {} | {} | {} | {agrees} | {} | {} |",
            cell("figure"),
            cell("quantity"),
            cell("paper"),
            cell("tether"),
            cell("tolerance"),
            cell("note")
        );
        assert!(md.lines().any(|l| l == line), "no table line {line}");
    }
    // Each plot is a whole SVG with its title, every curve on its canvas.
    let mut longest = Vec::new();
    for (file, title) in [
        (
            "fig4-distance.svg",
            "Fig. 4(b): distance between the two vehicles",
        ),
        (
            "fig5-rmin.svg",
            "Fig. 5: minimum collision-free sensing radius",
        ),
        ("table1-1-distance.svg", "Table 1 #1 (four corners)"),
        (
            "table1-2-distance.svg",
            "Table 1 #2 (concentric circles, IV.2 on)",
        ),
    ] {
        let svg = read(file);
        assert!(
            svg.starts_with("<svg ") && svg.trim_end().ends_with("</svg>"),
            "{file}"
        );
        assert!(svg.contains(title), "{file}: no title `{title}`");
        let size = |key: &str| -> f64 {
            let at = svg.find(&format!(" {key}=\"")).expect(key) + key.len() + 3;
            svg[at..svg[at..].find('"').unwrap() + at].parse().unwrap()
        };
        let (width, height) = (size("width"), size("height"));
        let curves: Vec<Vec<(f64, f64)>> = svg
            .split("<polyline")
            .skip(1)
            .map(|p| {
                let at = p.find("points=\"").expect("points") + 8;
                p[at..p[at..].find('"').unwrap() + at]
                    .split_whitespace()
                    .map(|xy| {
                        let (x, y) = xy.split_once(',').expect("x,y");
                        (x.parse().unwrap(), y.parse().unwrap())
                    })
                    .collect()
            })
            .collect();
        for &(x, y) in curves.iter().flatten() {
            assert!(
                (0.0..=width).contains(&x) && (0.0..=height).contains(&y),
                "{file}: ({x}, {y}) off the {width}×{height} canvas"
            );
        }
        longest.push(curves.iter().map(Vec::len).max().unwrap_or(0));
    }
    assert!(longest[1] >= 2, "Fig. 5 has a curve");
    // The distance plots sample their runs alike: as many points a second of
    // simulated time, to one point, so the circles' curve ends where Assumption IV.2
    // stopped that run (8.6 s of 60 s).
    let run_time = |scenario: &str| {
        let (_, sim) = json(&["sim", scenario]);
        sim["report"]["time"].as_f64().expect("time")
    };
    let times = [
        run_time("scenarios/paper-swap.toml"),
        run_time("scenarios/four-corners.toml"),
        run_time("scenarios/concentric-circles.toml"),
    ];
    assert!(times[2] < 10.0, "the circles stop early: {times:?}");
    let counts = [longest[0], longest[2], longest[3]];
    let rate = counts[0] as f64 / times[0];
    assert!(rate > 10.0, "{counts:?} points over {times:?} s");
    for (n, t) in counts.iter().zip(times) {
        assert!(
            (*n as f64 - rate * t).abs() <= 1.0,
            "{counts:?} points over {times:?} s"
        );
    }
    let row = |q: &str| {
        rows.iter()
            .find(|r| r["quantity"].as_str().unwrap().starts_with(q))
            .unwrap_or_else(|| panic!("no row `{q}`"))
    };
    // The closest approach agrees, and is the one `tether sim` reports.
    let closest = row("time of closest approach, two-layer");
    assert_eq!(closest["agrees"], true);
    let (_, sim) = json(&["sim", "scenarios/paper-swap.toml"]);
    let t = sim["report"]["min_vehicle_distance"]["time"]
        .as_f64()
        .unwrap();
    assert_eq!(closest["tether"], format!("{t:.3} s").as_str());
    // The printed baseline collides, which the paper does not report.
    let base = row("stays above r = 0.3 m, baseline, printed");
    assert_eq!(base["agrees"], false);
    assert!(base["tether"].as_str().unwrap().starts_with("collision"));
    // Prop. 3 does not certify R = 0.35 m.
    assert_eq!(row("R = 0.35 m satisfies Prop. 3")["agrees"], false);
    assert_eq!(
        md.matches("\n| Sec. VI").count() + md.matches("\n| Table 1").count(),
        rows.len()
    );
}

#[test]
fn a_campaign_interrupted_by_sigint_exits_130_and_resumes() {
    let dir = tempfile::tempdir().expect("tmp");
    let campaign = swap_campaign(dir.path(), 40, INTERRUPTIBLE);
    let out = dir.path().join("out");
    let child = spawn_until_a_part(&campaign, &out, std::process::Stdio::piped());
    let pid = child.id().to_string();
    let sent = std::process::Command::new("kill")
        .args(["-INT", &pid])
        .status()
        .expect("kill");
    assert!(sent.success());
    let done = child.wait_with_output().expect("exits");
    let err = String::from_utf8_lossy(&done.stderr);
    assert_eq!(done.status.code(), Some(130), "{err}");
    assert!(err.contains("the same command resumes"), "{err}");
    assert!(!out.join("results.parquet").exists());
    // What is done so far can be read, but it is no verdict.
    let (code, partial) = json(&["campaign", "show", arg(&campaign), "--out", arg(&out)]);
    assert_eq!(code, 1);
    assert_eq!(partial["planned"], 40);
    // It held after 5 runs until the signal.
    assert_eq!(partial["runs"], 5);
    campaign_cmd(&["show"], &campaign, &out)
        .assert()
        .code(1)
        .stdout(predicate::str::contains(
            "result: UNFINISHED: 5 of 40 runs done",
        ))
        // An unfinished folder has no results file to point at yet.
        .stdout(predicate::str::contains("results so far: the parts in"));
    campaign_cmd(&[], &campaign, &out)
        .arg("--json")
        .assert()
        .code(1)
        .stderr(predicate::str::contains("resuming:"));
    let (_, summary) = json(&["campaign", "show", arg(&campaign), "--out", arg(&out)]);
    assert_eq!(summary["runs"], 40);
}

#[test]
fn a_file_that_cannot_be_read_is_named_with_its_reason_once() {
    let dir = tempfile::tempdir().expect("tmp");
    let missing = dir.path().join("missing.toml");
    let campaign = swap_campaign(dir.path(), 2, 1.0);
    let blocked = dir.path().join("a-file");
    std::fs::write(&blocked, "not a folder").unwrap();
    let under_a_file = blocked.join("out");
    let cases: [Vec<&str>; 4] = [
        vec!["design", "--config", arg(&missing)],
        vec!["sim", arg(&missing)],
        vec!["campaign", arg(&missing), "--out", arg(dir.path())],
        // The results folder's parent is a file.
        vec!["campaign", arg(&campaign), "--out", arg(&under_a_file)],
    ];
    for args in cases {
        let out = tether().args(&args).output().expect("runs");
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(err.matches("(os error").count(), 1, "{args:?}: {err}");
    }
}

/// The transcripts (```console blocks starting `$ tether`) of the README and of
/// every chapter of the book, but for the benchmarks, whose numbers are timings:
/// (where, command, output).
fn readme_transcripts() -> Vec<(String, String, String)> {
    let root = env!("CARGO_MANIFEST_DIR");
    let mut files = vec![std::path::PathBuf::from(root).join("README.md")];
    let mut chapters: Vec<_> = std::fs::read_dir(std::path::Path::new(root).join("docs/src"))
        .expect("the book's sources")
        .map(|e| e.expect("an entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "md"))
        .collect();
    chapters.sort();
    files.extend(chapters);
    let mut out = Vec::new();
    for file in files {
        let text = std::fs::read_to_string(&file).expect("readable");
        let name = file
            .strip_prefix(root)
            .unwrap_or(&file)
            .display()
            .to_string();
        out.extend(text.split("```console\n").skip(1).filter_map(|block| {
            let block = block.split("```").next()?;
            let (command, output) = block.split_once('\n')?;
            let command = command.strip_prefix("$ tether ")?;
            (!command.starts_with("bench "))
                .then(|| (name.clone(), command.to_owned(), output.to_owned()))
        }));
    }
    out
}

#[test]
fn the_readme_transcripts_are_what_tether_prints() {
    let transcripts = readme_transcripts();
    assert!(transcripts.len() >= 8, "found {}", transcripts.len());
    for file in ["README.md", "docs/src/design.md", "docs/src/simulation.md"] {
        assert!(
            transcripts.iter().any(|(f, _, _)| f == file),
            "no transcript in {file}"
        );
    }
    for (file, command, expected) in transcripts {
        let out = tether()
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .args(command.split_whitespace())
            .output()
            .expect("runs");
        assert!(
            out.stderr.is_empty(),
            "`{command}` ({file}) wrote to stderr"
        );
        // An answer (0 certified or passed, 1 not), never an error.
        assert!(
            matches!(out.status.code(), Some(0 | 1)),
            "`{command}` ({file}): {:?}",
            out.status
        );
        assert_eq!(
            String::from_utf8_lossy(&out.stdout),
            expected,
            "{file}'s transcript of `tether {command}` is stale: paste the new output"
        );
    }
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
