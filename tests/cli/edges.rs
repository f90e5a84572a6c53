//! Regression tests of the second hostile-user audit (issue 23): runs that never
//! ended, a check that missed an edited input, answers that came out as errors.
//! Each team is a file under `tests/teams/`: the two rotorcraft of
//! `examples/two-rotorcraft.toml` with the field its name says changed.

use serde_json::Value;

use crate::common::*;

fn team(name: &str) -> String {
    format!("tests/teams/{name}.toml")
}

/// `tether ARGS`: (exit code, stdout, stderr).
fn run(args: &[&str]) -> (i32, String, String) {
    let out = tether().args(args).output().expect("runs");
    (
        out.status.code().expect("exited"),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// `tether certify TEAM --out DIR --no-traces EXTRA...` into a fresh directory.
fn certify(team: &str, extra: &[&str]) -> (i32, String, String, tempfile::TempDir) {
    let dir = tempfile::tempdir().expect("tmp");
    let out = dir.path().join("out");
    let (code, stdout, stderr) = run(&[
        &["certify", team, "--out", arg(&out), "--no-traces"][..],
        extra,
    ]
    .concat());
    (code, stdout, stderr, dir)
}

/// No message names a file the user never wrote, or advice for one.
fn names_only_the_users_files(text: &str) {
    for internal in ["team-scenario.toml", "certify-campaign.toml", "shorten it"] {
        assert!(!text.contains(internal), "`{internal}` in:\n{text}");
    }
}

#[test]
fn a_sensing_radius_of_1e308_is_answered_in_a_second_not_drawn_for_ever() {
    // It ran at 100 % CPU in the report's plot of R against μ: plotters stepped a
    // decade past 1.25e308.
    let (code, stdout, stderr, dir) = certify(&team("sensing-1e308"), &["--cases", "0"]);
    assert_eq!(code, 1, "{stdout}{stderr}");
    assert!(stdout.contains("verdict: NOT CERTIFIED"), "{stdout}");
    assert!(stdout.contains("no property search:"), "{stdout}");
    assert!(stdout.contains("`sensing_radius`"), "{stdout}");
    // R_p² overflows binary64: the barrier's enclosure is empty there, which is no
    // witness of a violation (it read "10¹² − A ≥ inf > 0 at the witness").
    assert!(
        stdout.contains("barrier-grows (2): inconclusive"),
        "{stdout}"
    );
    names_only_the_users_files(&stdout);
    let html = std::fs::read_to_string(dir.path().join("out/report.html")).expect("written");
    assert!(html.contains("</html>"));
}

#[test]
fn a_band_below_the_least_is_not_certified_by_design_verify_or_certify() {
    // R a part in 10⁹ above r + 4ε: R_p − r_p ≈ 7e-10 m, which the planner would
    // step through 10⁹ times a simulated second. The least band is 2⁻¹⁰ r_p.
    let narrow = team("narrow-band");
    // At 1 kHz, the rate certify designs for (ε = 0.1086241 m, by the held loop's
    // peak certificate at the peak-optimal held gains).
    let (code, design) = json(&["design", "--config", &narrow, "--control-rate", "1000"]);
    assert_eq!(code, 1);
    let t = &design["team"];
    let (r_p, big_rp) = (
        t["virtual_safety_radius"].as_f64().unwrap(),
        t["virtual_sensing_radius"].as_f64().unwrap(),
    );
    // Independently of the rule: the band is positive, and far below r_p / 1024.
    assert!(big_rp > r_p && big_rp - r_p < 1e-8, "{r_p} {big_rp}");
    assert!(big_rp - r_p < r_p / 1024.0);
    let (code, _, _) = run(&[
        "verify",
        "certificate",
        "--config",
        &narrow,
        "--control-rate",
        "1000",
    ]);
    assert_eq!(code, 1);
    let (code, stdout, stderr, _dir) = certify(&narrow, &["--cases", "1", "--property-cases", "0"]);
    assert_eq!(code, 1, "{stdout}{stderr}");
    for needed in ["team/virtual-radii", "least band", "raise `sensing_radius`"] {
        assert!(stdout.contains(needed), "{needed}: {stdout}");
    }
    assert!(stdout.contains("no campaign: `sensing_radius`"), "{stdout}");
    names_only_the_users_files(&stdout);
    // The search refuses the team up front, naming the field.
    let (code, _, stderr) = run(&["verify", "search", &narrow, "--cases", "1"]);
    assert_eq!(code, 2);
    assert!(stderr.contains("`sensing_radius`"), "{stderr}");
    // A scenario with such a band breaks a hypothesis (the run needs --force).
    let dir = tempfile::tempdir().expect("tmp");
    let scenario = dir.path().join("narrow.toml");
    let text = std::fs::read_to_string("scenarios/paper-swap-certified.toml").expect("shipped");
    // r + 4ε with the scenario's own ε, plus a nanometre of band.
    let (_, v) = json(&[
        "sim",
        "scenarios/paper-swap-certified.toml",
        "--duration",
        "0.01",
    ]);
    let radii: Vec<f64> = v["hypotheses"]["radii"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    let eps = v["hypotheses"]["epsilon"].as_f64().unwrap();
    let sensing = radii[2] + 2.0 * eps + 1e-9;
    std::fs::write(
        &scenario,
        text.replace("sensing = \"certified\"", &format!("sensing = {sensing:?}"))
            .replace("sensing_margin = 0.02\n", ""),
    )
    .unwrap();
    let (code, _, stderr) = run(&["sim", arg(&scenario)]);
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.contains("least band"), "{stderr}");
    assert!(stderr.contains("radii.sensing"), "{stderr}");
}

#[test]
fn a_team_of_a_trillion_vehicles_is_refused_before_anything_is_built() {
    // certify and verify search grew to 16.6 GB in a minute.
    let huge = team("count-1e12");
    let (code, _, stderr, dir) = certify(&huge, &[]);
    assert_eq!(code, 2, "{stderr}");
    assert!(
        stderr.contains("class[0].count = 1000000000000"),
        "{stderr}"
    );
    assert!(!dir.path().join("out").exists(), "nothing is written");
    let (code, _, stderr) = run(&["verify", "search", &huge, "--cases", "1"]);
    assert_eq!(code, 2);
    assert!(stderr.contains("`count`"), "{stderr}");
    // The proofs do not depend on N: the design certifies and says so, and so does
    // a certification without simulations.
    let (code, stdout, _) = run(&["design", "--config", &huge]);
    assert_eq!(code, 0);
    assert!(
        stdout.contains("the proofs do not depend on their number"),
        "{stdout}"
    );
    let (code, stdout, stderr, _dir) = certify(&huge, &["--cases", "0", "--property-cases", "0"]);
    assert_eq!(code, 0, "{stdout}{stderr}");
    assert!(stdout.contains("rests on the proofs alone"), "{stdout}");
}

#[test]
fn a_hypothesis_that_fails_is_an_answer_in_the_users_own_fields() {
    // Each was exit 2, "bad input" in an internal team-scenario.toml.
    let dir = tempfile::tempdir().expect("tmp");
    // R exactly r + 4ε with the certified ε (in full in the certificate), computed
    // here.
    let (code, _, _) = run(&[
        "certify",
        "examples/two-rotorcraft.toml",
        "--out",
        arg(&dir.path().join("base")),
        "--cases",
        "0",
        "--property-cases",
        "0",
        "--no-traces",
    ]);
    assert_eq!(code, 0);
    let base: Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("base/certificate.json")).expect("written"),
    )
    .expect("JSON");
    let eps = base["design"]["team"]["epsilon"].as_f64().expect("ε");
    let exact = dir.path().join("exact.toml");
    let text = std::fs::read_to_string("examples/two-rotorcraft.toml").expect("shipped");
    std::fs::write(
        &exact,
        text.replace(
            "sensing_radius = 2.26",
            &format!("sensing_radius = {:?}", 0.3 + 4.0 * eps),
        ),
    )
    .unwrap();
    let exact = arg(&exact).to_owned();
    for (file, field) in [
        (exact.as_str(), "sensing_radius"),
        (&team("planner-speed-1e-12"), "planner_speed"),
        (&team("accel-bound-1e-12"), "sensing_radius"),
        (&team("desired-speed-1e300"), "supported numeric range"),
        (&team("sensing-1e307"), "sensing_radius"),
    ] {
        let (code, stdout, stderr, _out) =
            certify(file, &["--cases", "2", "--property-cases", "2"]);
        assert_eq!(code, 1, "{file}: {stdout}{stderr}");
        assert!(
            stdout.contains("verdict: NOT CERTIFIED"),
            "{file}: {stdout}"
        );
        assert!(stdout.contains(field), "{file}: {field} not in {stdout}");
        names_only_the_users_files(&stdout);
        names_only_the_users_files(&stderr);
    }
}

#[test]
fn an_edited_input_whose_hash_was_kept_is_named_before_anything_is_parsed() {
    // It was exit 2 with a TOML parse error.
    let (code, stdout, stderr, dir) = certify(
        "examples/two-rotorcraft.toml",
        &["--cases", "2", "--property-cases", "0"],
    );
    assert_eq!(code, 0, "{stdout}{stderr}");
    let path = dir.path().join("out/certificate.json");
    let mut cert: Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).expect("JSON");
    cert["inputs"]["team"]["text"] = Value::String("[[[ not a team".into());
    std::fs::write(&path, serde_json::to_string_pretty(&cert).unwrap()).unwrap();
    let (code, stdout, stderr) = run(&["certify", "--check", arg(&path)]);
    assert_eq!(code, 1, "{stdout}{stderr}");
    assert!(
        stdout.contains("inputs.team.sha256 (the input changed)"),
        "{stdout}"
    );
    assert!(!stdout.contains("parse"), "{stdout}");
}

#[test]
fn an_edited_report_beside_its_certificate_fails_the_check() {
    let (code, stdout, _, dir) = certify(
        "examples/two-rotorcraft.toml",
        &["--cases", "2", "--property-cases", "0"],
    );
    assert_eq!(code, 0, "{stdout}");
    let out = dir.path().join("out");
    let check = || run(&["certify", "--check", arg(&out.join("certificate.json"))]);
    let (code, stdout, _) = check();
    assert_eq!(code, 0, "{stdout}");
    assert!(
        stdout.contains(
            "reports: report.md and report.html rendered again from the certificate: identical"
        ),
        "{stdout}"
    );
    for name in ["report.md", "report.html"] {
        let path = out.join(name);
        let text = std::fs::read_to_string(&path).unwrap();
        // The first digit of the design's ε, edited.
        let edited = text.replacen("0.1086241", "0.2086241", 1);
        assert_ne!(edited, text, "{name} shows ε");
        std::fs::write(&path, &edited).unwrap();
        let (code, stdout, _) = check();
        assert_eq!(code, 1, "{name}: {stdout}");
        assert!(
            stdout.contains(&format!("{name} line")) && stdout.contains("the report was edited"),
            "{stdout}"
        );
        std::fs::write(&path, &text).unwrap();
    }
    // Without the reports beside it, --check says what it checked.
    std::fs::remove_file(out.join("report.md")).unwrap();
    std::fs::remove_file(out.join("report.html")).unwrap();
    let (code, stdout, _) = check();
    assert_eq!(code, 0);
    assert!(
        stdout.contains("only certificate.json was checked"),
        "{stdout}"
    );
}

#[test]
fn a_replayed_case_of_an_edited_summary_is_refused_by_its_fingerprint() {
    // `sim --from-verify` ran an edited template and accepted an all-zero fingerprint.
    let dir = tempfile::tempdir().expect("tmp");
    let out = dir.path().join("search");
    let (code, _, stderr) = run(&[
        "verify",
        "search",
        "scenarios/paper-swap-certified.toml",
        "--cases",
        "2",
        "--max-duration",
        "1",
        "--shrink-budget",
        "0",
        "--out",
        arg(&out),
    ]);
    assert!(matches!(code, 0 | 1), "{stderr}");
    let path = out.join("summary.json");
    let summary: Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).expect("JSON");
    let replay = |s: &Value| {
        std::fs::write(&path, serde_json::to_string_pretty(s).unwrap()).unwrap();
        run(&["sim", "--from-verify", arg(&path), "--case", "1", "--json"])
    };
    let (code, _, stderr) = replay(&summary);
    assert!(
        matches!(code, 0 | 1),
        "the summary as written replays: {stderr}"
    );
    let mut zero = summary.clone();
    zero["fingerprint"] = Value::String("0".repeat(16));
    let (code, _, stderr) = replay(&zero);
    assert_eq!(code, 2);
    assert!(stderr.contains("`fingerprint`"), "{stderr}");
    let mut edited = summary.clone();
    let template = summary["template_scenario"].as_str().unwrap();
    assert!(template.contains("safety = 0.3"), "{template}");
    edited["template_scenario"] = Value::String(template.replace("safety = 0.3", "safety = 0.2"));
    let (code, _, stderr) = replay(&edited);
    assert_eq!(code, 2);
    assert!(stderr.contains("does not match"), "{stderr}");
}

#[test]
fn a_certificate_without_evidence_says_it_rests_on_the_proofs_alone() {
    let (code, stdout, _, _dir) = certify(
        "examples/two-rotorcraft.toml",
        &["--cases", "0", "--property-cases", "0"],
    );
    assert_eq!(code, 0);
    assert!(stdout.contains("rests on the proofs alone"), "{stdout}");
    assert!(
        !stdout.contains("the evidence has no violation"),
        "{stdout}"
    );
}

#[test]
fn a_certification_into_an_existing_folder_replaces_its_reports_and_keeps_the_rest() {
    let (code, _, _, dir) = certify(
        "examples/two-rotorcraft.toml",
        &["--cases", "0", "--property-cases", "0"],
    );
    assert_eq!(code, 0);
    let out = dir.path().join("out");
    std::fs::write(out.join("notes.txt"), "the user's").unwrap();
    std::fs::write(out.join("report.md"), "stale").unwrap();
    let (code, _, stderr) = run(&[
        "certify",
        "examples/two-rotorcraft.toml",
        "--out",
        arg(&out),
        "--no-traces",
        "--cases",
        "0",
        "--property-cases",
        "0",
    ]);
    assert_eq!(code, 0, "{stderr}");
    assert_eq!(
        std::fs::read_to_string(out.join("notes.txt")).unwrap(),
        "the user's"
    );
    assert!(
        std::fs::read_to_string(out.join("report.md"))
            .unwrap()
            .starts_with("# ")
    );
    // No staging folder is left beside it.
    let left: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(left, ["out"], "{left:?}");
}

#[test]
fn a_range_that_starts_with_a_minus_sign_is_a_value_not_a_flag() {
    // `--accel-bound -1..5` was taken for a flag.
    let (code, _, stderr) = run(&[
        "verify",
        "certificate",
        "--accel-bound",
        "-1..5",
        "--planner-speed",
        "0.5",
        "--safety-radius",
        "0.3",
    ]);
    assert_eq!(code, 2);
    assert!(stderr.contains("`--accel-bound`"), "{stderr}");
    assert!(stderr.contains("must be positive"), "{stderr}");
    assert!(!stderr.contains("unexpected argument"), "{stderr}");
}
