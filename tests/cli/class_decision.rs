//! One question, one answer: every caller of the class decision (`tether design`
//! for a class and for a team, the sim's scenario resolver, the verify crate's
//! certificate) gives the answer `tether_design::decide_class` gives, to the bit, on
//! every combination of given or optimal gains, continuous or held control, the
//! three bounds, and a start at rest or moving.

use serde_json::Value;
use tether_design::{
    Bound, ClassDecision, ClassParams, ClassRequest, DesignOptions, Dimension, GainRequest,
    HeldFallback, Team, TeamClass, TeamReport, Variant, VehicleClass, decide_class, design_team,
};
use tether_sim::Scenario;
use tether_verify::certificate::{Request, certify};
use tether_verify::class::Settings;

use crate::common::{json, tether};

/// The paper's rotorcraft (μ = 12.5 m/s², ρ = 0.5 m/s).
fn rotorcraft() -> ClassParams {
    ClassParams {
        accel_bound: 12.5,
        disturbance_bound: 0.0,
        desired_speed_bound: 0.0,
        planner_speed: 0.5,
        sigma: 1.0,
        gamma: 0.05,
    }
}

/// Given (α, β) with the best λ: soft gains a 50 Hz hold does not cover.
const GIVEN: (f64, f64) = (5.0, 20.0);

#[derive(Debug, Clone, Copy)]
struct Case {
    given: bool,
    rate: Option<f64>,
    bound: Bound,
    initial_speed: f64,
}

fn cases() -> Vec<Case> {
    let mut out = Vec::new();
    for given in [false, true] {
        for rate in [None, Some(1000.0), Some(50.0)] {
            for bound in [Bound::Prop3, Bound::Peak, Bound::Best] {
                for initial_speed in [0.0, 0.05] {
                    out.push(Case {
                        given,
                        rate,
                        bound,
                        initial_speed,
                    });
                }
            }
        }
    }
    out
}

fn request(case: Case) -> ClassRequest {
    ClassRequest {
        class: VehicleClass::new(rotorcraft(), "").unwrap(),
        gains: if case.given {
            GainRequest::Given {
                alpha: GIVEN.0,
                beta: GIVEN.1,
                lambda: None,
            }
        } else {
            GainRequest::Optimal
        },
        control_step: case.rate.map(tether_design::control_period),
        design_disturbance: None,
        initial_speed: case.initial_speed,
        bound: case.bound,
        fallback: HeldFallback::Continuous,
    }
}

fn options(bound: Bound) -> DesignOptions {
    DesignOptions {
        bound,
        ..DesignOptions::default()
    }
}

fn team_of(case: Case) -> Team {
    let class = TeamClass {
        name: "rotorcraft".into(),
        count: 2,
        vehicle: VehicleClass::new(rotorcraft(), "").unwrap(),
        gains: case.given.then_some((GIVEN.0, GIVEN.1, None)),
        design_disturbance: None,
        initial_speed: case.initial_speed,
    };
    Team::new(
        0.3,
        None,
        Dimension::Two,
        Variant::Communicated,
        vec![class],
    )
    .unwrap()
}

#[test]
fn the_team_design_answers_as_the_class_decision() {
    for case in cases() {
        let direct = decide_class(&request(case), &options(case.bound));
        let team = team_of(case);
        let report = match case.rate {
            None => design_team(&team, &options(case.bound)),
            Some(f) => TeamReport::held(
                &team,
                &options(case.bound),
                tether_design::control_period(f),
                &[],
            ),
        };
        assert_eq!(report.classes[0].decision, direct, "{case:?}");
    }
}

/// `tether design [analyse] --json` for one class, as JSON.
fn cli_class(case: Case) -> (i32, Value) {
    let mut args: Vec<String> = vec!["design".into()];
    if case.given {
        args.extend(["analyse", "--alpha", "5", "--beta", "20"].map(String::from));
    }
    args.extend(
        [
            "--accel-bound",
            "12.5",
            "--planner-speed",
            "0.5",
            "--gamma",
            "0.05",
            "--bound",
            case.bound.name(),
        ]
        .map(String::from),
    );
    if let Some(f) = case.rate {
        args.extend(["--control-rate".into(), f.to_string()]);
    }
    if case.initial_speed > 0.0 {
        args.extend(["--initial-speed".into(), case.initial_speed.to_string()]);
    }
    let refs: Vec<&str> = args.iter().map(String::as_str).collect();
    json(&refs)
}

#[test]
fn tether_design_prints_the_class_decision_itself() {
    for case in cases() {
        let direct = decide_class(&request(case), &options(case.bound));
        let (code, printed) = cli_class(case);
        let certified = direct.verdict.is_certified();
        assert_eq!(code, if certified { 0 } else { 1 }, "{case:?}: {printed}");
        assert_eq!(printed["certified"], Value::Bool(certified), "{case:?}");
        // Every field of the answer, as serialised: floats print in their shortest
        // round-trip form, so equal JSON is equal bits.
        let Value::Object(fields) = serde_json::to_value(&direct).unwrap() else {
            panic!("a decision serialises to an object")
        };
        for (key, value) in fields {
            assert_eq!(printed[&key], value, "{case:?}: field `{key}`");
        }
    }
}

#[test]
fn the_verify_crate_certifies_the_gains_the_decision_chose() {
    for case in cases() {
        let direct = decide_class(&request(case), &options(case.bound));
        let cert = certify(
            &team_of(case),
            &Request {
                control_step: case.rate.map(tether_design::control_period),
                initial_speed: case.initial_speed,
                bound: case.bound,
                optimality: false,
                ..Request::new(Settings::default())
            },
        );
        let c = &cert.classes[0];
        let gains = |d: &ClassDecision| d.gains().map(|g| (g.alpha.to_bits(), g.beta.to_bits()));
        assert_eq!(
            c.gains.map(|g| (g.alpha.to_bits(), g.beta.to_bits())),
            gains(&direct),
            "{case:?}"
        );
        assert_eq!(
            c.levels, direct.levels,
            "{case:?}: the levels the controller holds"
        );
        // The verify crate decides ε by its own obligations (Prop. 3 re-derived
        // step by step); where the decision's bound admits what the obligations
        // certify, both name the same certificate.
        if let (Some(b), Some(from)) = (direct.tracking_bound, c.epsilon_from)
            && from.admitted_by(case.bound)
        {
            assert_eq!(from, b.certificate, "{case:?}");
        }
    }
}

#[test]
fn the_sims_resolver_runs_the_gains_the_decision_chose() {
    for case in cases() {
        // The sim always holds (8): continuous control has no scenario.
        let Some(rate) = case.rate else { continue };
        let mut text = format!(
            "name = \"decision\"\ndimension = 2\nduration = 1.0\ncontrol_rate = {rate}\n\
             bound = \"{}\"\n[radii]\nsafety = 0.3\nsensing = 40.0\nepsilon = 5.0\n[[class]]\nname = \"rotorcraft\"\naccel_bound = 12.5\n\
             disturbance_bound = 0.0\ndesired_speed_bound = 0.0\nplanner_speed = 0.5\n\
             sigma = 1.0\ngamma = 0.05\n",
            case.bound.name()
        );
        if case.given {
            text.push_str("alpha = 5.0\nbeta = 20.0\n");
        }
        let velocity = if case.initial_speed > 0.0 {
            format!("velocity = [0.0, {}]\n", case.initial_speed)
        } else {
            String::new()
        };
        // Far apart: a 50 Hz hold at v₀ > 0 certifies ε of metres, and r_p with it.
        for (start, goal) in [
            ("[-500.0, 0.0]", "[-500.0, 10.0]"),
            ("[500.0, 0.0]", "[500.0, 10.0]"),
        ] {
            text.push_str(&format!(
                "[[vehicle]]\nstart = {start}\ngoal = {goal}\n{velocity}"
            ));
        }
        let scenario = Scenario::from_toml_str(&text, std::path::Path::new("decision.toml"))
            .unwrap_or_else(|e| panic!("{case:?}: {e}"));
        let v0 = scenario.initial_speed_bound(0);
        let direct = decide_class(
            &ClassRequest {
                initial_speed: v0,
                ..request(case)
            },
            &DesignOptions::default(),
        );
        let run = match scenario.build() {
            Ok(run) => run,
            // The sim refuses a class without gains, as the decision found none.
            Err(e) => {
                assert!(direct.no_design.is_some(), "{case:?}: {e}");
                continue;
            }
        };
        let h = &run.hypotheses;
        assert_eq!(
            h.certified_epsilon[0].1.map(f64::to_bits),
            direct.epsilon().map(f64::to_bits),
            "{case:?}: {:?} {:?} (v₀ = {v0})",
            h.certified_epsilon,
            direct.tracking_bound
        );
        assert_eq!(
            h.certificates[0].1,
            direct.tracking_bound.map(|b| b.certificate),
            "{case:?}"
        );
        assert_eq!(h.hold[0].1, direct.hold.unwrap(), "{case:?}");
    }
}

#[test]
fn a_team_files_bound_is_the_decision_of_design_verify_and_certify() {
    // The shipped rotorcraft with `bound = "prop3"` (and the larger R that Prop. 3's
    // ε at 1 kHz needs): every command designs Prop. 3's gains for the 1 kHz loop; a
    // flag overrides the file.
    let dir = tempfile::tempdir().expect("tmp");
    let shipped = std::fs::read_to_string("examples/two-rotorcraft.toml").expect("shipped");
    let path = dir.path().join("prop3.toml");
    std::fs::write(
        &path,
        shipped
            .replace(
                "variant = \"communicated\"",
                "variant = \"communicated\"\nbound = \"prop3\"",
            )
            .replace("sensing_radius = 2.26", "sensing_radius = 3.0"),
    )
    .unwrap();
    let team = path.to_str().unwrap();
    let design = |extra: &[&str]| {
        let (code, v) = json(
            &[
                &["design", "--config", team, "--control-rate", "1000"][..],
                extra,
            ]
            .concat(),
        );
        assert_eq!(code, 0, "{v}");
        v
    };
    let by_file = design(&[]);
    assert_eq!(by_file["team"]["bound"], "prop3");
    assert_eq!(by_file["team"]["radii_certificate"], "prop3");
    let by_flag = design(&["--bound", "prop3"]);
    assert_eq!(by_file, by_flag);
    let best = design(&["--bound", "best"]);
    assert!(best["team"]["radii_epsilon"].as_f64() < by_file["team"]["radii_epsilon"].as_f64());
    // verify certificate reads the same field.
    let (code, cert) = json(&[
        "verify",
        "certificate",
        "--config",
        team,
        "--control-rate",
        "1000",
    ]);
    assert_eq!(code, 0, "{cert}");
    assert_eq!(
        cert["classes"][0]["gains"]["alpha"],
        by_file["team"]["classes"][0]["analysis"]["gains"]["alpha"]
    );
    assert_eq!(cert["classes"][0]["epsilon_from"], "prop3");
    // certify (the proofs alone, to be quick) too.
    let out = dir.path().join("out");
    let status = crate::common::tether()
        .args([
            "certify",
            team,
            "--out",
            out.to_str().unwrap(),
            "--no-traces",
        ])
        .args(["--cases", "0", "--property-cases", "0"])
        .output()
        .unwrap();
    assert_eq!(
        status.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&status.stdout)
    );
    let report: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("certificate.json")).unwrap())
            .unwrap();
    assert_eq!(report["design"]["classes"][0]["epsilon_from"], "Prop. 3");
    assert_eq!(
        report["design"]["classes"][0]["alpha"],
        by_file["team"]["classes"][0]["analysis"]["gains"]["alpha"]
    );
}

/// The paper's Sec. VI gains (α = 8.9, β = 80), which neither Prop. 3 nor the peak
/// certificate certifies: the invariant set does, and `design analyse` and `verify
/// certificate` give the same ε to the bit under `--bound invariant`; under `best`
/// (every certificate but the invariant set) both say not certified, even when
/// verify is asked to evaluate the set (`--invariant-set`: reported, not counted).
#[test]
fn the_invariant_set_is_one_answer_of_design_and_verify() {
    let class = [
        "--alpha",
        "8.9",
        "--beta",
        "80",
        "--accel-bound",
        "12.5",
        "--planner-speed",
        "0.5",
    ];
    let with = |head: &[&str], tail: &[&str]| -> Vec<String> {
        head.iter()
            .chain(&class)
            .chain(tail)
            .map(|s| (*s).to_owned())
            .collect()
    };
    let run = |args: Vec<String>| {
        let refs: Vec<&str> = args.iter().map(String::as_str).collect();
        json(&refs)
    };
    let (code, design) = run(with(&["design", "analyse"], &["--bound", "invariant"]));
    assert_eq!(code, 0, "{design}");
    assert_eq!(design["tracking_bound"]["certificate"], "invariant-set");
    let (code, verify) = run(with(
        &["verify", "certificate"],
        &["--bound", "invariant", "--safety-radius", "0.3"],
    ));
    assert_eq!(code, 0, "{verify}");
    let epsilon = design["tracking_bound"]["epsilon"].as_f64().unwrap();
    assert_eq!(
        epsilon.to_bits(),
        verify["epsilon"].as_f64().unwrap().to_bits(),
        "{design} {verify}"
    );
    // No causal tracker with ‖u‖ ≤ μ beats the reversal limit.
    let reversal = design["reversal_limit"].as_f64().unwrap();
    assert!(epsilon > reversal, "{epsilon} {reversal}");
    // `best` does not count it: neither answer is certified.
    let (code, best) = run(with(&["design", "analyse"], &["--bound", "best"]));
    assert_eq!(code, 1, "{best}");
    assert!(best["tracking_bound"].is_null(), "{best}");
    let (code, asked) = run(with(
        &["verify", "certificate"],
        &[
            "--bound",
            "best",
            "--invariant-set",
            "--safety-radius",
            "0.3",
        ],
    ));
    assert_eq!(code, 1, "{asked}");
    assert!(asked["epsilon"].is_null(), "{asked}");
    // The inverse design, which decides a design per value it tries, refuses it.
    let out = tether()
        .args([
            "design",
            "inverse",
            "--solve-for",
            "planner-speed",
            "--accel-bound",
            "12.5",
            "--safety-radius",
            "0.3",
            "--sensing-radius",
            "1.0",
            "--bound",
            "invariant",
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--bound best"));
}
