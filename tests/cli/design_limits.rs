//! `tether design`: control rates, the supported numeric range,
//! how numbers print, and the wording of verdicts. Each test is named after what
//! broke (most come from a hostile-user audit).

use predicates::prelude::*;

use crate::common::*;

/// Exit code and stdout of `tether <args>`.
fn run(args: &[&str]) -> (i32, String) {
    let out = tether().args(args).output().expect("runs");
    (
        out.status.code().expect("an exit code"),
        String::from_utf8_lossy(&out.stdout).into_owned(),
    )
}

/// The paper's rotorcraft under Prop. 3 alone: most of these tests are about its
/// tables and numbers.
const ROTORCRAFT: [&str; 7] = [
    "design",
    "--bound",
    "prop3",
    "--accel-bound",
    "12.5",
    "--planner-speed",
    "0.5",
];

/// The longest run of consecutive digits in `text`.
fn longest_digit_run(text: &str) -> usize {
    text.split(|c: char| !c.is_ascii_digit())
        .map(str::len)
        .max()
        .unwrap_or(0)
}

// ---------------------------------------------------------------------------
// 1. --control-rate
// ---------------------------------------------------------------------------

#[test]
fn a_control_rate_designs_for_the_zero_order_hold() {
    // Prop. 3's held design: its table shows Δ_d and δ_h.
    let (code, text) = run(&[&ROTORCRAFT[..], &["--control-rate", "100"]].concat());
    assert_eq!(code, 0, "{text}");
    assert!(
        text.contains("Δ_d        disturbance bound designed for"),
        "{text}"
    );
    assert!(text.contains("δ_h        hold excess"), "{text}");
    assert!(
        text.contains("hold: the gains cover the zero-order hold at 100 Hz (h = 0.01 s)"),
        "{text}"
    );
    let (code, v) = json(&[&ROTORCRAFT[..], &["--control-rate", "100"]].concat());
    assert_eq!(code, 0);
    let control = &v["hold"];
    assert_eq!(v["control_rate"], 100.0);
    assert_eq!(control["control_step"], 0.01);
    assert_eq!(control["covered"], true);
    let (dd, excess) = (
        control["design_disturbance"].as_f64().unwrap(),
        control["hold_excess"].as_f64().unwrap(),
    );
    // Δ = 0 here: Δ + δ_h ≤ Δ_d, recomputed from the printed gains.
    let g = &v["analysis"]["gains"];
    let (a, b) = (g["alpha"].as_f64().unwrap(), g["beta"].as_f64().unwrap());
    let by_hand = 0.01 * (a * 12.5 + b * ((12.5 + dd) / (2.0 * a) + 0.5));
    assert!(
        excess >= by_hand && by_hand <= dd,
        "{excess} {by_hand} {dd}"
    );
    // Continuous control (no rate) is unchanged and has no `hold` entry; a held
    // loop pays with a larger ε.
    let (_, continuous) = json(&ROTORCRAFT);
    assert!(continuous.get("hold").is_none());
    assert!(v["analysis"]["epsilon"].as_f64() > continuous["analysis"]["epsilon"].as_f64());
}

#[test]
fn a_control_rate_designs_every_class_of_a_team_file() {
    let args = [
        "design",
        "--config",
        "examples/mixed-fleet.toml",
        "--control-rate",
        "500",
        "--bound",
        "prop3",
    ];
    let (_, v) = json(&args);
    let team = &v["team"];
    assert_eq!(v["control_rate"], 500.0);
    assert_eq!(team["control_step"], 0.002);
    let classes = team["classes"].as_array().unwrap();
    assert!(classes.len() >= 2);
    for c in classes {
        assert_eq!(c["hold"]["covered"], true, "{c}");
        assert_eq!(c["verdict"]["status"], "certified", "{c}");
    }
    let (_, text) = run(&args);
    assert_eq!(
        text.matches("cover the zero-order hold at 500 Hz").count(),
        classes.len(),
        "{text}"
    );
}

#[test]
fn a_control_rate_too_slow_is_not_certified_with_the_reason() {
    let out = tether()
        .args(ROTORCRAFT)
        .args(["--control-rate", "2"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(out.stderr.is_empty());
    let text = String::from_utf8_lossy(&out.stdout);
    // No held design exists: the continuous design is judged for the hold instead,
    // and no certificate holds it at 2 Hz.
    assert!(
        text.contains("note: no gains cover the zero-order hold"),
        "{text}"
    );
    assert!(text.contains("Raise the control rate"), "{text}");
    assert!(text.contains("bound on ‖q − p‖: none certified"), "{text}");
}

#[test]
fn analyse_with_a_control_rate_reports_whether_the_gains_cover_the_hold() {
    // Under Prop. 3 alone, where the hold must be covered (under `best` the held
    // loop's own certificate may bound gains whose hold is not).
    let held = [&ROTORCRAFT[..], &["--control-rate", "200"]].concat();
    let (_, design) = json(&held);
    let g = &design["analysis"]["gains"];
    let gains = [
        g["alpha"].to_string(),
        g["beta"].to_string(),
        g["lambda"].to_string(),
    ];
    let dd = design["design_disturbance"].to_string();
    let analyse = |extra: &[&str]| {
        let mut args = vec![
            "design",
            "analyse",
            "--alpha",
            &gains[0],
            "--beta",
            &gains[1],
            "--lambda",
            &gains[2],
            "--accel-bound",
            "12.5",
            "--planner-speed",
            "0.5",
            "--control-rate",
            "200",
            "--bound",
            "prop3",
        ];
        args.extend_from_slice(extra);
        run(&args)
    };
    // Designed for Δ_d: covered, and certified.
    let (code, text) = analyse(&["--design-disturbance-bound", &dd]);
    assert_eq!(code, 0, "{text}");
    assert!(
        text.contains("hold: the gains cover the zero-order hold at 200 Hz"),
        "{text}"
    );
    // Taken as designed for Δ (the default): its saturation levels do not cover the
    // hold, whatever (9) says.
    let (code, text) = analyse(&[]);
    assert_eq!(code, 1, "{text}");
    assert!(text.contains("hold: NOT covered at 200 Hz"), "{text}");
}

#[test]
fn bad_control_rates_exit_two() {
    for (rate, needle) in [
        ("0", "--control-rate"),
        ("-100", "--control-rate"),
        ("NaN", "--control-rate"),
        ("inf", "--control-rate"),
        // 1/f overflows: no finite period.
        ("1e-320", "--control-rate"),
    ] {
        tether()
            .args(ROTORCRAFT)
            .args(["--control-rate", rate])
            .assert()
            .code(2)
            .stderr(predicate::str::contains(needle));
    }
    // Δ_d only means something for a held loop.
    tether()
        .args([
            "design",
            "analyse",
            "--alpha",
            "8",
            "--beta",
            "12",
            "--accel-bound",
            "12.5",
            "--planner-speed",
            "0.5",
            "--design-disturbance-bound",
            "0.3",
        ])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("--control-rate"));
}

// ---------------------------------------------------------------------------
// 2. Solver failures are not proofs; the supported numeric range
// ---------------------------------------------------------------------------

#[test]
fn solver_failures_are_not_reported_as_proofs() {
    let cases: [(&[&str], &str); 3] = [
        (
            &[
                "design",
                "inverse",
                "--solve-for",
                "accel-bound",
                "--planner-speed",
                "1e-300",
                "--safety-radius",
                "0.3",
                "--sensing-radius",
                "1",
            ],
            "invalid `--planner-speed` = 1e-300: outside the supported numeric range",
        ),
        (
            &[
                "design",
                "inverse",
                "--solve-for",
                "planner-speed",
                "--accel-bound",
                "1e300",
                "--safety-radius",
                "0.3",
                "--sensing-radius",
                "1",
            ],
            "invalid `--accel-bound` = 1e300: outside the supported numeric range",
        ),
        (
            &["design", "--accel-bound", "1e200", "--planner-speed", "0.5"],
            "invalid `--accel-bound` = 1e200: outside the supported numeric range",
        ),
    ];
    for (args, needle) in cases {
        let out = tether().args(args).output().unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(needle), "{args:?}: {err}");
        // The supported range is named, and no solver status is passed off as an answer.
        assert!(err.contains("from 1e-100 to 1e100 1/s"), "{err}");
        assert!(!err.contains("clarabel"), "{err}");
        assert!(out.stdout.is_empty());
    }
    // In a team file the field is the file's.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("huge.toml");
    std::fs::write(
        &path,
        "safety_radius = 0.3\n[[class]]\naccel_bound = 1e250\ndisturbance_bound = 0.0\n\
         desired_speed_bound = 0.0\nplanner_speed = 0.5\n",
    )
    .unwrap();
    tether()
        .args(["design", "--config"])
        .arg(&path)
        .assert()
        .code(2)
        .stderr(predicate::str::contains(
            "invalid `class[0].accel_bound` = 1e250: outside the supported numeric range",
        ));
}

#[test]
fn designs_far_from_unit_scale_are_normalised_and_certified() {
    // ε*(μ, 0, ω) = (ω²/μ) f(0): μ = 1e-20 and μ = 12.5 at the same ω differ in ε by
    // exactly their ratio, and the scaled design passes the interval check.
    let (code, small) = json(&[
        "design",
        "--bound",
        "prop3",
        "--accel-bound",
        "1e-20",
        "--planner-speed",
        "0.5",
    ]);
    assert_eq!(code, 0);
    let (_, ordinary) = json(&ROTORCRAFT);
    let (e, e0) = (
        small["analysis"]["epsilon"].as_f64().unwrap(),
        ordinary["analysis"]["epsilon"].as_f64().unwrap(),
    );
    let rel = (e / (e0 * 12.5 / 1e-20) - 1.0).abs();
    assert!(rel < 1e-9, "{e} vs {e0}: {rel}");
    // The printed gains, analysed afresh, are certified at the same ε.
    let g = &small["analysis"]["gains"];
    let (code, again) = json(&[
        "design",
        "analyse",
        "--alpha",
        &g["alpha"].to_string(),
        "--beta",
        &g["beta"].to_string(),
        "--lambda",
        &g["lambda"].to_string(),
        "--accel-bound",
        "1e-20",
        "--planner-speed",
        "0.5",
    ]);
    assert_eq!(code, 0);
    assert_eq!(again["analysis"]["epsilon"], small["analysis"]["epsilon"]);
}

// ---------------------------------------------------------------------------
// 3-4. How numbers print
// ---------------------------------------------------------------------------

#[test]
fn design_outputs_print_extreme_numbers_in_exponent_form() {
    let cases: [&[&str]; 3] = [
        &[
            "design",
            "analyse",
            "--alpha",
            "1e300",
            "--beta",
            "1e300",
            "--accel-bound",
            "5",
            "--planner-speed",
            "0.5",
        ],
        &[
            "design",
            "--accel-bound",
            "1e-20",
            "--planner-speed",
            "0.5",
            "--safety-radius",
            "0.3",
            "--sensing-radius",
            "1",
        ],
        &[
            "design",
            "inverse",
            "--solve-for",
            "planner-speed",
            "--accel-bound",
            "12.5",
            "--safety-radius",
            "0.3",
            "--sensing-radius",
            "1e300",
        ],
    ];
    for args in cases {
        let (code, text) = run(args);
        assert!(matches!(code, 0 | 1), "{args:?}");
        // Gains print in full (17 digits at most); nothing runs to 20 digits.
        assert!(longest_digit_run(&text) <= 17, "{args:?}:\n{text}");
        assert!(!text.contains("0000000000"), "{args:?}:\n{text}");
    }
}

#[test]
fn a_sensing_radius_just_short_prints_the_digits_that_show_it() {
    // "R = 2.25196942116671 m does not exceed ... = 2.251969 m" read as false.
    let (_, v) = json(&[&ROTORCRAFT[..], &["--safety-radius", "0.3"]].concat());
    let least = v["team"]["min_sensing_radius"].as_f64().unwrap();
    let short = f64::from_bits(least.to_bits() - 3);
    let (code, text) = run(&[
        &ROTORCRAFT[..],
        &[
            "--safety-radius",
            "0.3",
            "--sensing-radius",
            &short.to_string(),
        ],
    ]
    .concat());
    assert_eq!(code, 1);
    let line = text
        .lines()
        .find(|l| l.starts_with("verdict: NOT certified"))
        .expect("a verdict");
    let number = |after: &str| -> f64 {
        let rest = &line[line.find(after).unwrap() + after.len()..];
        rest.split(' ').next().unwrap().parse().unwrap()
    };
    let (given, printed_least) = (number("R = "), number("2⁻¹⁰ r_p = "));
    assert_eq!(given, short);
    assert!(printed_least > given && printed_least >= least, "{line}");
}

#[test]
fn bounds_print_outward_with_the_digits_that_show_nine() {
    // At a relative margin of 1e-13, ψ and (μ−Δ)/2 agree to 13 digits.
    let (code, text) = run(&[&ROTORCRAFT[..], &["--margin", "1e-13"]].concat());
    assert_eq!(code, 0);
    let value = |label: &str| -> f64 {
        let line = text.lines().find(|l| l.contains(label)).unwrap();
        line.split_whitespace()
            .find_map(|w| w.parse::<f64>().ok())
            .unwrap()
    };
    let (psi, limit) = (value("left side of (9)"), value("right side of (9)"));
    assert!(psi < limit && limit <= 6.25, "{psi} {limit}");
    // ε prints rounded up from its certified value.
    let (_, v) = json(&[&ROTORCRAFT[..], &["--margin", "1e-13"]].concat());
    let eps = v["analysis"]["epsilon"].as_f64().unwrap();
    assert!(value("tracking bound (10)") >= eps);
}

#[test]
fn the_certificate_names_its_binary64_inputs_once() {
    for args in [
        vec!["design", "--config", "examples/two-rotorcraft.toml"],
        ROTORCRAFT.to_vec(),
    ] {
        let (code, text) = run(&args);
        assert_eq!(code, 0);
        assert_eq!(
            text.matches("certified for the binary64 values listed")
                .count(),
            1,
            "{text}"
        );
    }
    // Not under a verdict that is not certified.
    let (code, text) = run(&["design", "--config", "examples/paper-sec-vi-published.toml"]);
    assert_eq!(code, 1);
    assert!(!text.contains("binary64"), "{text}");
}

// ---------------------------------------------------------------------------
// 5-6. Wording of verdicts
// ---------------------------------------------------------------------------

#[test]
fn an_overflowing_epsilon_is_not_called_a_failure_of_nine() {
    let (code, text) = run(&[
        "design",
        "analyse",
        "--alpha",
        "8.087339",
        "--beta",
        "1e-320",
        "--accel-bound",
        "12.5",
        "--planner-speed",
        "0.5",
    ]);
    assert_eq!(code, 1);
    assert!(!text.contains("(9) fails"), "{text}");
    assert!(text.contains("(10), NOT a bound: it overflows"), "{text}");
    assert!(text.contains("verdict: NOT certified: (9) holds"), "{text}");
}

#[test]
fn the_neighbour_bound_reads_as_a_count() {
    let (_, text) = run(&[
        "design",
        "--config",
        "examples/two-rotorcraft.toml",
        "--bound",
        "prop3",
    ]);
    assert!(text.contains("at most 1 (Remark 3's bound: 1.01"), "{text}");
    assert!(!text.contains("(≤"), "{text}");
    let (code, text) = run(&[
        &ROTORCRAFT[..],
        &[
            "--safety-radius",
            "0.3",
            "--sensing-radius",
            "1e300",
            "--dimension",
            "3",
        ],
    ]
    .concat());
    assert_eq!(code, 0);
    assert!(
        text.contains("no finite bound (Remark 3's bound overflows)"),
        "{text}"
    );
    assert!(!text.contains(" inf"), "{text}");
}

// ---------------------------------------------------------------------------
// 7. --help says what the flags do
// ---------------------------------------------------------------------------

#[test]
fn help_says_what_each_command_takes() {
    let help = |sub: &str| {
        let out = tether().args(["design", sub, "--help"]).output().unwrap();
        assert_eq!(out.status.code(), Some(0));
        String::from_utf8_lossy(&out.stdout).into_owned()
    };
    let inverse = help("inverse");
    assert!(
        inverse.contains("Required by `design inverse`"),
        "{inverse}"
    );
    // A sweep refuses these, so its help does not offer them.
    let sweep = help("sweep");
    for flag in ["--accel-bound <", "--sensing-radius", "--dimension"] {
        assert!(!sweep.contains(flag), "{flag}: {sweep}");
    }
    assert!(sweep.contains("--accel-bounds"), "{sweep}");
    tether()
        .args([
            "design",
            "sweep",
            "--accel-bound",
            "5",
            "--planner-speed",
            "0.5",
        ])
        .assert()
        .code(2)
        .stderr(predicate::str::contains(
            "--accel-bound is what a sweep varies",
        ));
    let optimise = help("optimise");
    assert!(optimise.contains("--control-rate <HZ>"), "{optimise}");
}

#[test]
fn a_team_files_given_gains_cover_the_hold_with_their_design_disturbance_bound() {
    // Without a Δ_d key, given gains of a team file could never cover the hold.
    let (_, designed) = json(&[
        "design",
        "--bound",
        "prop3",
        "--accel-bound",
        "12.5",
        "--planner-speed",
        "0.5",
        "--control-rate",
        "1000",
    ]);
    let gains = &designed["analysis"]["gains"];
    let dd = designed["design_disturbance"].as_f64().unwrap();
    let dir = tempfile::tempdir().expect("tmp");
    let team = |dd: Option<f64>| {
        let path = dir.path().join("team.toml");
        let key = dd.map_or(String::new(), |d| {
            format!(", design_disturbance_bound = {d:?}")
        });
        std::fs::write(
            &path,
            format!(
                "safety_radius = 0.3\n[[class]]\naccel_bound = 12.5\ndisturbance_bound = 0.0\n\
                 desired_speed_bound = 0.0\nplanner_speed = 0.5\n\
                 gains = {{ alpha = {:?}, beta = {:?}{key} }}\n",
                gains["alpha"].as_f64().unwrap(),
                gains["beta"].as_f64().unwrap()
            ),
        )
        .unwrap();
        path
    };
    let covered = team(Some(dd));
    let (code, v) = json(&[
        "design",
        "--config",
        arg(&covered),
        "--control-rate",
        "1000",
    ]);
    assert_eq!(code, 0, "{v}");
    assert_eq!(v["certified"], true);
    let bare = team(None);
    let (code, v) = json(&[
        "design",
        "--config",
        arg(&bare),
        "--control-rate",
        "1000",
        "--bound",
        "prop3",
    ]);
    assert_eq!(code, 1, "given gains for Δ alone do not cover the hold");
    assert_eq!(v["team"]["classes"][0]["hold"]["covered"], false);
    // Under `best` the held loop's own certificate, which models the hold exactly,
    // may still bound them: then it is the one named.
    // bounds them (issue 24: `design analyse` called these gains not certified while
    // `verify certificate` certified ε = 0.3325888 m for them).
    let (code, v) = json(&["design", "--config", arg(&bare), "--control-rate", "1000"]);
    assert_eq!(code, 0, "{v}");
    assert_eq!(v["team"]["radii_certificate"], "sampled-peak");
    let alpha = gains["alpha"].to_string();
    let beta = gains["beta"].to_string();
    let (code, one) = json(&[
        "design",
        "analyse",
        "--alpha",
        &alpha,
        "--beta",
        &beta,
        "--accel-bound",
        "12.5",
        "--planner-speed",
        "0.5",
        "--control-rate",
        "1000",
    ]);
    assert_eq!(code, 0, "{one}");
    assert_eq!(v["team"]["radii_epsilon"], one["tracking_bound"]["epsilon"]);
    let (code, cert) = json(&[
        "verify",
        "certificate",
        "--config",
        arg(&bare),
        "--control-rate",
        "1000",
    ]);
    assert_eq!(code, 0, "{cert}");
    assert_eq!(
        cert["classes"][0]["epsilon"],
        one["tracking_bound"]["epsilon"]
    );
    let below = team(Some(-0.5));
    let out = tether()
        .args(["design", "--config", arg(&below)])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("gains.design_disturbance_bound"));
}
