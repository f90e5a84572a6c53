//! `tether certify`: the report's files, exit codes, golden files, the JSON
//! Schema, `--check` and the HTML in a real browser.
//!
//! Regenerate the golden files and the shipped schema after an intended change
//! with `TETHER_BLESS=1 cargo test --release --test cli certify`, and review the
//! diff.

use std::path::{Path, PathBuf};

use serde_json::Value;

use crate::common::*;

const SHIPPED: &str = "examples/two-rotorcraft.toml";
const FAILING: &str = "examples/paper-sec-vi-published.toml";

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn bless() -> bool {
    std::env::var_os("TETHER_BLESS").is_some()
}

/// Runs `tether certify` from the repository root; (exit code, stdout).
fn certify(args: &[&str]) -> (i32, String, String) {
    let out = tether()
        .current_dir(root())
        .arg("certify")
        .args(args)
        .output()
        .expect("runs");
    (
        out.status.code().expect("exited"),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn read_json(path: &Path) -> Value {
    serde_json::from_str(&read(path)).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// A certified team and a failing one, each certified once for every test here
/// (OnceLock: the tests of this module share the two runs).
struct Runs {
    _dir: tempfile::TempDir,
    shipped: PathBuf,
    shipped_out: (i32, String, String),
    failing: PathBuf,
    failing_out: (i32, String, String),
}

fn runs() -> &'static Runs {
    static RUNS: std::sync::OnceLock<Runs> = std::sync::OnceLock::new();
    RUNS.get_or_init(|| {
        let dir = tempfile::tempdir().expect("tmp");
        let shipped = dir.path().join("shipped");
        let failing = dir.path().join("failing");
        let shipped_out = certify(&[
            SHIPPED,
            "--out",
            arg(&shipped),
            "--cases",
            "12",
            "--property-cases",
            "8",
        ]);
        let failing_out = certify(&[
            FAILING,
            "--out",
            arg(&failing),
            "--cases",
            "4",
            "--property-cases",
            "4",
        ]);
        Runs {
            _dir: dir,
            shipped,
            shipped_out,
            failing,
            failing_out,
        }
    })
}

#[test]
fn a_certified_team_exits_0_and_writes_three_files() {
    let r = runs();
    let (code, stdout, stderr) = &r.shipped_out;
    assert_eq!(*code, 0, "{stdout}{stderr}");
    assert!(stdout.contains("verdict: CERTIFIED"), "{stdout}");
    for f in ["report.html", "report.md", "certificate.json"] {
        assert!(r.shipped.join(f).is_file(), "{f} not written");
    }
    let cert = read_json(&r.shipped.join("certificate.json"));
    assert_eq!(cert["verdict"]["certified"], true);
    assert_eq!(cert["format"], "tether-certificate/1");
    // The inputs verbatim, with the hash of their bytes (computed here with the
    // sha2 crate's own test vector checked in the reports crate).
    let text = read(&root().join(SHIPPED));
    assert_eq!(cert["inputs"]["team"]["text"], text.as_str());
    assert_eq!(
        cert["inputs"]["team"]["sha256"],
        tether_reports::sha256_hex(text.as_bytes()).as_str()
    );
    // Every obligation certified (17 per class, and for the default 1 kHz the held
    // loop's peak certificate and the hold's coverage; 3 for the team), and the
    // campaign clean: 12 cases, no violation.
    let obligations = cert["obligations"].as_array().unwrap();
    assert_eq!(obligations.len(), 22);
    // The gains are the best certified design's (the peak certificate's, held at
    // 1 kHz): Prop. 3's chain need not hold there, and is marked not needed.
    for o in obligations {
        assert!(o["decision"] == "certified" || o["needed"] == false, "{o}");
    }
    assert_eq!(cert["design"]["classes"][0]["epsilon_from"], "sampled peak");
    assert!(
        obligations
            .iter()
            .any(|o| o["id"] == "rotorcraft-2kg/peak-sampled")
    );
    assert_eq!(cert["inputs"]["control_rate"], 1000.0);
    assert_eq!(cert["design"]["team"]["control_rate"], 1000.0);
    let assumed: Vec<&str> = cert["assumptions"]
        .as_array()
        .unwrap()
        .iter()
        .map(|a| a["id"].as_str().unwrap())
        .collect();
    assert!(assumed.contains(&"control-rate"), "{assumed:?}");
    // The class is designed for a Δ_d that covers the hold (Δ = 0 here).
    let class = &cert["design"]["classes"][0];
    assert!(
        class["design_disturbance"].as_f64().unwrap() > 0.0,
        "{class}"
    );
    // Its ε is the class decision's for the loop that runs (`tether design` for the
    // same team and rate).
    let (code, design) =
        crate::common::json(&["design", "--config", SHIPPED, "--control-rate", "1000"]);
    assert_eq!(code, 0);
    assert_eq!(class["epsilon"], design["team"]["radii_epsilon"]);
    let campaign = &cert["evidence"]["campaign"];
    assert_eq!(
        (campaign["cases"].as_u64(), campaign["violations"].as_u64()),
        (Some(12), Some(0))
    );
    // The least distance stays above r, as the certificate says it must.
    let worst = &campaign["worst"][0];
    assert!(worst["value"].as_f64().unwrap() > 0.3, "{worst}");
    // The property search over the same team: 8 cases, none broke a property.
    let property = &cert["evidence"]["property"];
    assert_eq!(
        (property["cases"].as_u64(), property["violations"].as_u64()),
        (Some(8), Some(0)),
        "{property}"
    );
    assert_eq!(property["kind"], "property");
    assert!(cert["fixes"].as_array().unwrap().is_empty());
    // The campaign's worst case (the least distance above) recorded for Rerun in
    // traces/, listed with its size and linked from both reports.
    let case = worst["case"].as_u64().expect("the worst case");
    let traces = cert["traces"].as_array().expect("traces listed");
    assert_eq!(traces.len(), 2, "{traces:?}");
    let file = format!("campaign-case-{case}.rrd");
    assert_eq!(traces[0]["file"], file.as_str());
    assert_eq!(
        traces[0]["run"],
        format!("campaign case {case} (least distance)").as_str()
    );
    assert_trace(&r.shipped, &file, &traces[0]);
    // And the property search's case with the highest ratio to its bound.
    let property = &cert["evidence"]["property"];
    let closest = property["worst"]
        .as_array()
        .expect("the property search's worst ratios")
        .iter()
        .reduce(|a, b| {
            if b["value"].as_f64() > a["value"].as_f64() {
                b
            } else {
                a
            }
        })
        .expect("a ratio");
    let file = format!("property-case-{}.rrd", closest["case"]);
    assert_eq!(traces[1]["file"], file.as_str(), "{closest}");
    assert_trace(&r.shipped, &file, &traces[1]);
    assert!(
        stdout.contains("traces: 2 Rerun recording(s) in"),
        "{stdout}"
    );
}

/// `DIR/traces/FILE` exists and is a Rerun file, its listing's samples are
/// those of 20 a second up to its last time, and report.md and report.html link
/// to it by its relative path.
fn assert_trace(dir: &Path, file: &str, listed: &Value) {
    let path = dir.join("traces").join(file);
    let data = std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let samples = listed["samples"].as_u64().expect("samples") as f64;
    let last = listed["last_time"].as_f64().expect("last_time");
    assert!(last > 1.0, "{listed}");
    assert!(
        (samples - (20.0 * last + 1.0)).abs() <= 1.0,
        "{samples} samples to t = {last} s at 20 Hz"
    );
    // Rerun's file header (`RRF` and a version), then messages: not empty.
    assert!(data.len() > 1000 && data.starts_with(b"RRF"), "{file}");
    let link = format!("traces/{file}");
    let md = read(&dir.join("report.md"));
    assert!(
        md.contains(&format!("[{file}]({link})")),
        "{file} not linked from report.md"
    );
    let html = read(&dir.join("report.html"));
    assert!(
        html.contains(&format!("<a href=\"{link}\">{file}</a>")),
        "{file} not linked from report.html"
    );
}

#[test]
fn the_papers_published_gains_are_not_certified_with_reasons_and_fixes() {
    let r = runs();
    let (code, stdout, stderr) = &r.failing_out;
    assert_eq!(*code, 1, "{stdout}{stderr}");
    assert!(stdout.contains("verdict: NOT CERTIFIED"), "{stdout}");
    for f in ["report.html", "report.md", "certificate.json"] {
        assert!(r.failing.join(f).is_file(), "{f} not written");
    }
    let cert = read_json(&r.failing.join("certificate.json"));
    assert_eq!(cert["verdict"]["certified"], false);
    let reasons: Vec<&str> = cert["verdict"]["reasons"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    // (9) fails at the gains α = 8.9, β = 80 and the peak certificate's linear
    // regime is left: no ε, so no radii.
    assert!(
        reasons
            .iter()
            .any(|r| r.starts_with("rotorcraft-2kg/condition-9") && r.contains("violated")),
        "{reasons:?}"
    );
    assert!(
        reasons
            .iter()
            .any(|r| r.starts_with("rotorcraft-2kg/peak-linear-regime")),
        "{reasons:?}"
    );
    // The fixes, for the loop the report certifies (1 kHz): each re-run through the
    // class decision at its value certifies R = 0.35 m, and a value 1 % beyond does
    // not (the searches end at the certified end of a bracket). Checked here from
    // the design crate's held team design, at the optimal gains under each bound.
    let fixes = cert["fixes"].as_array().unwrap();
    let find = |kind: &str, certificate: &str| -> Option<f64> {
        fixes
            .iter()
            .find(|f| f["kind"] == kind && f["certificate"] == certificate)
            .unwrap_or_else(|| panic!("no {kind} under {certificate}: {fixes:?}"))["value"]
            .as_f64()
    };
    let held_epsilon = |mu: f64, rho: f64, bound: tether_design::Bound| -> Option<f64> {
        let class = tether_design::TeamClass {
            name: "rotorcraft-2kg".into(),
            count: 2,
            vehicle: tether_design::VehicleClass::new(
                tether_design::ClassParams {
                    accel_bound: mu,
                    disturbance_bound: 0.0,
                    desired_speed_bound: 0.0,
                    planner_speed: rho,
                    sigma: 1.0,
                    gamma: 0.05,
                },
                "",
            )
            .ok()?,
            gains: None,
            design_disturbance: None,
            initial_speed: 0.0,
        };
        let team = tether_design::Team::new(
            0.3,
            None,
            tether_design::Dimension::Two,
            tether_design::Variant::Communicated,
            vec![class],
        )
        .unwrap();
        let opts = tether_design::DesignOptions {
            bound,
            ..tether_design::DesignOptions::default()
        };
        tether_design::TeamReport::held(&team, &opts, 1e-3, &[]).radii_epsilon
    };
    let fits = |eps: Option<f64>| eps.is_some_and(|e| least_radius(0.3, e) < 0.35);
    for (certificate, bound) in [
        ("Prop. 3", tether_design::Bound::Prop3),
        ("peak", tether_design::Bound::Peak),
    ] {
        let least_r = find("least-sensing-radius", certificate).expect("a least R");
        let eps = held_epsilon(12.5, 0.5, bound).expect("certified held");
        assert!(
            (least_r - least_radius(0.3, eps)).abs() <= 1e-12 * least_r,
            "{certificate}: least R {least_r}"
        );
        if let Some(rho) = find("largest-planner-speed", certificate) {
            assert!(
                fits(held_epsilon(12.5, rho, bound)),
                "{certificate}: ρ {rho}"
            );
            assert!(
                !fits(held_epsilon(12.5, rho * 1.01, bound)),
                "{certificate}: ρ {rho}"
            );
        }
        if let Some(mu) = find("least-accel-bound", certificate) {
            assert!(fits(held_epsilon(mu, 0.5, bound)), "{certificate}: μ {mu}");
            assert!(
                !fits(held_epsilon(mu / 1.01, 0.5, bound)),
                "{certificate}: μ {mu}"
            );
        }
    }
    // The peak certificate's planner speed exists at 1 kHz (ε_h ∝ ω² roughly).
    assert!(find("largest-planner-speed", "peak").is_some());
    // The least R: the held optimal designs (Prop. 3 0.5226 m, peak 0.1086 m) by
    // r + 4ε and the least band.
    assert!((find("least-sensing-radius", "Prop. 3").unwrap() - 2.3919).abs() < 1e-4);
    assert!((find("least-sensing-radius", "peak").unwrap() - 0.7350).abs() < 1e-4);
    // The report says so too.
    let md = read(&r.failing.join("report.md"));
    assert!(
        md.contains("NOT CERTIFIED") && md.contains("What would fix it"),
        "{md}"
    );
}

#[test]
fn certificates_validate_against_the_shipped_schema() {
    let shipped = root().join("schemas/certificate.schema.json");
    let generated = tether_reports::schema_json();
    if bless() {
        std::fs::write(&shipped, &generated).expect("write the schema");
    }
    assert_eq!(
        read(&shipped),
        generated,
        "schemas/certificate.schema.json is not the schema of the report's types: \
         regenerate it with TETHER_BLESS=1 cargo test --release --test cli certify"
    );
    let schema: Value = serde_json::from_str(&generated).unwrap();
    let validator = jsonschema::validator_for(&schema).expect("a valid JSON Schema");
    let r = runs();
    for dir in [&r.shipped, &r.failing] {
        let cert = read_json(&dir.join("certificate.json"));
        let errors: Vec<String> = validator
            .iter_errors(&cert)
            .map(|e| format!("{} at {}", e, e.instance_path))
            .collect();
        assert!(errors.is_empty(), "{}: {errors:?}", dir.display());
    }
    // The schema is strict: an unknown field, or a verdict of the wrong type, fails.
    let mut cert = read_json(&r.shipped.join("certificate.json"));
    cert["verdict"]["certified"] = Value::String("yes".into());
    assert!(!validator.is_valid(&cert));
    let mut cert = read_json(&r.shipped.join("certificate.json"));
    cert["extra"] = Value::Bool(true);
    assert!(!validator.is_valid(&cert));
}

/// Numbers within a relative `tol`; everything else exactly.
fn same_json(path: &str, a: &Value, b: &Value, tol: f64, out: &mut Vec<String>) {
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            let mut keys: Vec<&String> = x.keys().chain(y.keys()).collect();
            keys.sort();
            keys.dedup();
            for k in keys {
                same_json(
                    &format!("{path}.{k}"),
                    x.get(k).unwrap_or(&Value::Null),
                    y.get(k).unwrap_or(&Value::Null),
                    tol,
                    out,
                );
            }
        }
        (Value::Array(x), Value::Array(y)) if x.len() == y.len() => {
            for (k, (p, q)) in x.iter().zip(y).enumerate() {
                same_json(&format!("{path}[{k}]"), p, q, tol, out);
            }
        }
        (Value::Number(x), Value::Number(y)) => {
            let (p, q) = (x.as_f64().unwrap(), y.as_f64().unwrap());
            if (p - q).abs() > tol * p.abs().max(q.abs()) {
                out.push(format!("{path}: golden {p}, now {q}"));
            }
        }
        (x, y) if x == y => {}
        (x, y) => out.push(format!("{path}: golden {x}, now {y}")),
    }
}

/// The date and the commit, which change with every run and build.
fn normalised_json(mut v: Value) -> Value {
    v["date"] = Value::String("DATE".into());
    v["tether"]["commit"] = Value::String("COMMIT".into());
    v
}

fn normalised_md(text: &str) -> String {
    text.lines()
        .map(|l| {
            if l.starts_with("- date: ") {
                "- date: DATE".to_owned()
            } else if l.starts_with("- Tether ") {
                "- Tether VERSION, commit COMMIT".to_owned()
            } else {
                l.to_owned()
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
        + "\n"
}

/// Lines equal but for numbers within a relative `tol` (a printed digit's drift).
fn same_line(a: &str, b: &str, tol: f64) -> bool {
    let split = |s: &str| -> Vec<String> {
        s.split(|c: char| c.is_whitespace() || c == '|' || c == ',' || c == '(' || c == ')')
            .filter(|t| !t.is_empty())
            .map(str::to_owned)
            .collect()
    };
    let (x, y) = (split(a), split(b));
    x.len() == y.len()
        && x.iter().zip(&y).all(|(p, q)| {
            p == q
                || match (p.parse::<f64>(), q.parse::<f64>()) {
                    (Ok(p), Ok(q)) => (p - q).abs() <= tol * p.abs().max(q.abs()),
                    _ => false,
                }
        })
}

#[test]
fn report_md_and_certificate_json_match_their_golden_files() {
    let r = runs();
    let golden = root().join("tests/golden/two-rotorcraft");
    let md = normalised_md(&read(&r.shipped.join("report.md")));
    let json = normalised_json(read_json(&r.shipped.join("certificate.json")));
    if bless() {
        std::fs::create_dir_all(&golden).unwrap();
        std::fs::write(golden.join("report.md"), &md).unwrap();
        std::fs::write(
            golden.join("certificate.json"),
            serde_json::to_string_pretty(&json).unwrap() + "\n",
        )
        .unwrap();
    }
    let hint = "regenerate with TETHER_BLESS=1 cargo test --release --test cli certify, then \
                review `git diff tests/golden`";
    // report.md: line by line, numbers within 1e-6 (seven printed digits).
    let want = read(&golden.join("report.md"));
    let (w, g): (Vec<&str>, Vec<&str>) = (want.lines().collect(), md.lines().collect());
    let differing: Vec<String> = (0..w.len().max(g.len()))
        .filter(|&k| !same_line(w.get(k).unwrap_or(&""), g.get(k).unwrap_or(&""), 1e-6))
        .take(8)
        .map(|k| {
            format!(
                "line {}:\n  golden: {}\n  now:    {}",
                k + 1,
                w.get(k).unwrap_or(&""),
                g.get(k).unwrap_or(&"")
            )
        })
        .collect();
    assert!(
        differing.is_empty(),
        "report.md differs from the golden file ({hint}):\n{}",
        differing.join("\n")
    );
    // certificate.json: field by field, numbers within 1e-9.
    let mut out = Vec::new();
    same_json(
        "",
        &read_json(&golden.join("certificate.json")),
        &json,
        1e-9,
        &mut out,
    );
    assert!(
        out.is_empty(),
        "certificate.json differs from the golden file ({hint}):\n{}",
        out.join("\n")
    );
}

#[test]
fn the_golden_comparison_sees_a_changed_digit_and_forgives_the_last() {
    assert!(same_line(
        "| ε | m | 0.3157251 |",
        "| ε | m | 0.3157252 |",
        1e-6
    ));
    assert!(!same_line(
        "| ε | m | 0.3157251 |",
        "| ε | m | 0.3158251 |",
        1e-6
    ));
    assert!(!same_line(
        "| ε | m | certified |",
        "| ε | m | violated |",
        1e-6
    ));
    let mut out = Vec::new();
    same_json(
        "",
        &serde_json::json!({"a": [1.0, "x"]}),
        &serde_json::json!({"a": [1.1, "x"]}),
        1e-9,
        &mut out,
    );
    assert_eq!(out, [".a[0]: golden 1, now 1.1"]);
}

#[test]
fn check_re_derives_a_certificate_and_names_what_changed() {
    let r = runs();
    let path = r.shipped.join("certificate.json");
    let (code, stdout, stderr) = certify(&["--check", arg(&path)]);
    assert_eq!(code, 0, "{stdout}{stderr}");
    assert!(stdout.contains("every claim holds"), "{stdout}");
    // An edited claim: the margin of (9) and the campaign's count.
    let dir = tempfile::tempdir().unwrap();
    let mut cert = read_json(&path);
    let obligations = cert["obligations"].as_array_mut().unwrap();
    let nine = obligations
        .iter_mut()
        .find(|o| o["name"] == "condition-9")
        .unwrap();
    nine["margin"] = serde_json::json!(1.0);
    cert["evidence"]["campaign"]["passed"] = serde_json::json!(3);
    let edited = dir.path().join("edited.json");
    std::fs::write(&edited, serde_json::to_string_pretty(&cert).unwrap()).unwrap();
    let (code, stdout, _) = certify(&["--check", arg(&edited)]);
    assert_eq!(code, 1, "{stdout}");
    assert!(stdout.contains("2 claim(s) no longer hold"), "{stdout}");
    assert!(
        stdout.contains("obligations[rotorcraft-2kg/condition-9].margin: recorded 1.0"),
        "{stdout}"
    );
    assert!(
        stdout.contains("evidence.campaign.passed: recorded 3, derived 12"),
        "{stdout}"
    );
    // Edited inputs: the hash no longer matches the text.
    let mut cert = read_json(&path);
    let text = cert["inputs"]["team"]["text"]
        .as_str()
        .unwrap()
        .replace("sensing_radius = 2.26", "sensing_radius = 2.5");
    cert["inputs"]["team"]["text"] = Value::String(text);
    std::fs::write(&edited, serde_json::to_string_pretty(&cert).unwrap()).unwrap();
    let (code, stdout, _) = certify(&["--check", arg(&edited)]);
    assert_eq!(code, 1, "{stdout}");
    assert!(
        stdout.contains("inputs.team.sha256 (the input changed)"),
        "{stdout}"
    );
    assert!(
        stdout.contains("inputs.hash (the inputs changed)"),
        "{stdout}"
    );
    // The changed input is the answer: nothing is re-derived from the edited text
    // (issue 23: an edit that did not parse was exit 2 with a TOML error).
    assert!(stdout.contains("2 claim(s) no longer hold"), "{stdout}");
    assert!(!stdout.contains("design.team.sensing_radius"), "{stdout}");
}

#[test]
fn continuous_time_certifies_the_papers_loop_and_changes_the_inputs_hash() {
    let dir = tempfile::tempdir().unwrap();
    let (held, continuous) = (dir.path().join("held"), dir.path().join("continuous"));
    let few = ["--cases", "2", "--property-cases", "0", "--no-traces"];
    let (code, stdout, stderr) = certify(&[&[SHIPPED, "--out", arg(&held)][..], &few].concat());
    assert_eq!(code, 0, "{stdout}{stderr}");
    let (code, stdout, stderr) = certify(
        &[
            &[SHIPPED, "--out", arg(&continuous), "--continuous-time"][..],
            &few,
        ]
        .concat(),
    );
    assert_eq!(code, 0, "{stdout}{stderr}");
    let (h, c) = (
        read_json(&held.join("certificate.json")),
        read_json(&continuous.join("certificate.json")),
    );
    assert!(c["inputs"]["control_rate"].is_null());
    assert_ne!(h["inputs"]["hash"], c["inputs"]["hash"]);
    // No held loop: no sampled certificate, Δ_d = Δ, and the assumption says so.
    let ids = |v: &Value| -> Vec<String> {
        v["obligations"]
            .as_array()
            .unwrap()
            .iter()
            .map(|o| o["id"].as_str().unwrap().to_owned())
            .collect()
    };
    for held_only in ["/peak-sampled", "/hold-covered"] {
        assert!(!ids(&c).iter().any(|id| id.ends_with(held_only)));
        assert!(ids(&h).iter().any(|id| id.ends_with(held_only)));
    }
    assert_eq!(ids(&c).len() + 2, ids(&h).len());
    assert_eq!(c["design"]["classes"][0]["design_disturbance"], 0.0);
    assert!(
        c["assumptions"]
            .as_array()
            .unwrap()
            .iter()
            .any(|a| a["id"] == "continuous-control")
    );
    // The hold costs tracking: the held loop's certified ε is the larger.
    let eps = |v: &Value| v["design"]["team"]["epsilon"].as_f64().unwrap();
    assert!(eps(&h) > eps(&c), "{} vs {}", eps(&h), eps(&c));
    // --check re-derives each at its own rate: both still hold.
    for d in [&held, &continuous] {
        let (code, stdout, _) = certify(&["--check", arg(&d.join("certificate.json"))]);
        assert_eq!(code, 0, "{stdout}");
    }
    // A control rate edited in the certificate is an input that changed.
    let mut edited = h.clone();
    edited["inputs"]["control_rate"] = Value::from(500.0);
    let path = dir.path().join("edited.json");
    std::fs::write(&path, serde_json::to_string(&edited).unwrap()).unwrap();
    let (code, stdout, _) = certify(&["--check", arg(&path)]);
    assert_eq!(code, 1, "{stdout}");
    assert!(
        stdout.contains("inputs.hash (the inputs changed)"),
        "{stdout}"
    );
    // A rate that is not a positive number is bad input.
    let (code, _, stderr) = certify(&[SHIPPED, "--out", arg(&held), "--control-rate", "0"]);
    assert_eq!(code, 2);
    assert!(stderr.contains("--control-rate"), "{stderr}");
}

#[test]
fn bad_input_exits_2_naming_the_file_or_field() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let (code, _, stderr) = certify(&["no/such/team.toml", "--out", arg(&out)]);
    assert_eq!(code, 2);
    assert!(stderr.contains("no/such/team.toml"), "{stderr}");
    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, "safety_radius = -1\n[[class]]\naccel_bound = 5\ndisturbance_bound = 0\ndesired_speed_bound = 0\nplanner_speed = 0.5\n").unwrap();
    let (code, _, stderr) = certify(&[arg(&bad), "--out", arg(&out)]);
    assert_eq!(code, 2);
    assert!(stderr.contains("safety_radius"), "{stderr}");
    let (code, _, stderr) = certify(&[SHIPPED, "--out", arg(&out), "--cases", "1000000"]);
    assert_eq!(code, 2);
    assert!(stderr.contains("--cases"), "{stderr}");
    let (code, _, stderr) = certify(&[SHIPPED, "--out", arg(&out), "--scenario", "no/such.toml"]);
    assert_eq!(code, 2);
    assert!(stderr.contains("no/such.toml"), "{stderr}");
    // Nothing was written for bad input.
    assert!(!out.exists());
    // A `traces` that is a file is refused before the campaign.
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("traces"), "x").unwrap();
    let (code, _, stderr) = certify(&[SHIPPED, "--out", arg(&out)]);
    assert_eq!(code, 2);
    assert!(
        stderr.contains("traces") && stderr.contains("--no-traces"),
        "{stderr}"
    );
    assert!(!out.join("report.md").exists());
    let garbage = dir.path().join("garbage.json");
    std::fs::write(&garbage, "{\"format\": 1}").unwrap();
    let (code, _, stderr) = certify(&["--check", arg(&garbage)]);
    assert_eq!(code, 2);
    assert!(stderr.contains("not a Tether certificate"), "{stderr}");
    let (code, _, stderr) = certify(&[SHIPPED]);
    assert_eq!(code, 2);
    assert!(stderr.contains("--out"), "{stderr}");
}

#[test]
fn a_given_scenario_is_evidence_in_the_report() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    // The shipped team with one scenario as its only evidence.
    let with_scenario = |out: &Path, scenario: &str, extra: &[&str]| {
        let only = [
            SHIPPED,
            "--out",
            arg(out),
            "--cases",
            "0",
            "--property-cases",
            "0",
            "--scenario",
            scenario,
        ];
        certify(&[&only[..], extra].concat())
    };
    let (code, stdout, stderr) = with_scenario(&out, "scenarios/paper-swap-certified.toml", &[]);
    assert_eq!(code, 0, "{stdout}{stderr}");
    let cert = read_json(&out.join("certificate.json"));
    assert!(cert["evidence"]["campaign"].is_null());
    assert!(cert["evidence"]["property"].is_null());
    let s = &cert["evidence"]["scenarios"][0];
    assert_eq!(s["name"], "paper-swap-certified");
    assert_eq!(
        (s["passed"].as_bool(), s["violations"].as_u64()),
        (Some(true), Some(0))
    );
    assert_eq!(
        cert["inputs"]["scenarios"][0]["text"],
        read(&root().join("scenarios/paper-swap-certified.toml")).as_str()
    );
    // The same run as `tether sim` reports: its least distance.
    let sim = tether()
        .current_dir(root())
        .args(["sim", "scenarios/paper-swap-certified.toml", "--json"])
        .output()
        .unwrap();
    let sim: Value = serde_json::from_slice(&sim.stdout).unwrap();
    let least = sim["report"]["min_vehicle_distance"]["distance"]
        .as_f64()
        .expect("the least distance");
    assert_eq!(s["worst"][0]["value"].as_f64(), Some(least));
    // Its recording, linked; no campaign, so no other.
    let traces = cert["traces"].as_array().expect("traces listed");
    assert_eq!(traces.len(), 1, "{traces:?}");
    assert_eq!(traces[0]["file"], "scenario-1-paper-swap-certified.rrd");
    assert_eq!(
        traces[0]["run"],
        "scenario scenarios/paper-swap-certified.toml"
    );
    assert_trace(&out, "scenario-1-paper-swap-certified.rrd", &traces[0]);
    // --no-traces: none written, none listed, none linked.
    let bare = dir.path().join("bare");
    let (code, stdout, stderr) = with_scenario(
        &bare,
        "scenarios/paper-swap-certified.toml",
        &["--no-traces"],
    );
    assert_eq!(code, 0, "{stdout}{stderr}");
    assert!(!bare.join("traces").exists());
    assert!(read_json(&bare.join("certificate.json"))["traces"].is_null());
    assert!(!read(&bare.join("report.md")).contains("traces/"));
    // A scenario with a violation makes the team not certified, with the reason.
    let (code, stdout, _) = with_scenario(&out, "scenarios/paper-swap.toml", &[]);
    assert_eq!(code, 1, "{stdout}");
    assert!(
        stdout.contains("evidence: scenario `paper-swap`"),
        "{stdout}"
    );
}

/// Chromium, as Debian installs it (`.ci/run` does: `apt-get install -y chromium`).
fn chromium() -> PathBuf {
    ["/usr/bin/chromium", "/usr/bin/chromium-browser"]
        .iter()
        .map(PathBuf::from)
        .find(|p| p.exists())
        .expect(
            "the browser test needs Debian's chromium (/usr/bin/chromium): install it with \
             `apt-get install -y chromium` (.ci/run does)",
        )
}

fn headless(page: &Path, extra: &[&str]) -> std::process::Output {
    let profile = tempfile::tempdir().unwrap();
    std::process::Command::new(chromium())
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--no-first-run",
            "--disable-extensions",
            "--enable-logging=stderr",
            "--v=0",
            "--allow-file-access-from-files",
            "--virtual-time-budget=5000",
        ])
        .arg(format!("--user-data-dir={}", profile.path().display()))
        .args(extra)
        .arg(format!("file://{}", page.display()))
        .output()
        .expect("chromium runs")
}

#[test]
fn the_html_report_loads_in_a_real_browser_and_every_plot_has_a_size() {
    let r = runs();
    let page = std::fs::canonicalize(r.failing.join("report.html")).unwrap();
    let html = read(&page);
    // Self-contained: no script, no external resource.
    assert!(!html.contains("<script"), "the report needs no scripts");
    for external in ["src=\"http", "href=\"http", "url(http", "<link"] {
        assert!(!html.contains(external), "external resource `{external}`");
    }
    let figures = html.matches("<figure class=\"plot\"").count();
    assert!(figures >= 6, "{figures} plots");
    // The page as shipped: no console message, no failed load.
    let logs =
        std::env::var_os("CI_LOGS").map_or_else(|| root().join("target/ci-logs"), PathBuf::from);
    std::fs::create_dir_all(&logs).unwrap();
    let shot = logs.join("certify-report.png");
    let _ = std::fs::remove_file(&shot);
    let out = headless(
        &page,
        &[
            "--window-size=1024,4000",
            &format!("--screenshot={}", shot.display()),
        ],
    );
    assert!(
        out.status.success(),
        "chromium failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    let console: Vec<&str> = stderr
        .lines()
        .filter(|l| l.contains("CONSOLE") || l.contains("Failed to load"))
        .collect();
    assert!(console.is_empty(), "console messages: {console:?}");
    let png = std::fs::read(&shot).expect("a screenshot");
    assert!(
        png.starts_with(b"\x89PNG") && png.len() > 10_000,
        "{} bytes",
        png.len()
    );
    // The same page with a probe appended (a copy: the report itself has no script)
    // that writes every plot's rendered size into the DOM.
    let probe = page.with_file_name("probe.html");
    std::fs::write(
        &probe,
        html.replace(
            "</body>",
            "<script>window.addEventListener('load',function(){var s=[];\
             document.querySelectorAll('figure.plot svg').forEach(function(e){var r=e.getBoundingClientRect();\
             s.push(Math.round(r.width)+'x'+Math.round(r.height));});\
             var p=document.createElement('pre');p.id='probe';p.textContent='SIZES '+document.documentElement.clientWidth+' '+s.join(' ');\
             document.body.appendChild(p);});</script></body>",
        ),
    )
    .unwrap();
    let out = headless(&probe, &["--window-size=390,844", "--dump-dom"]);
    let dom = String::from_utf8_lossy(&out.stdout);
    let line = dom
        .lines()
        .find(|l| l.contains("<pre id=\"probe\">"))
        .unwrap_or_else(|| panic!("no probe in the DOM: {dom}"));
    let mut numbers = line
        .split("<pre id=\"probe\">SIZES")
        .nth(1)
        .and_then(|rest| rest.split("</pre>").next())
        .unwrap_or_else(|| panic!("no sizes in {line}"))
        .split_whitespace();
    let viewport: f64 = numbers
        .next()
        .and_then(|w| w.parse().ok())
        .expect("the viewport");
    let sizes: Vec<(f64, f64)> = numbers
        .map(|s| {
            let (w, h) = s.split_once('x').unwrap();
            (w.parse().unwrap(), h.parse().unwrap())
        })
        .collect();
    assert_eq!(sizes.len(), figures, "{line}");
    // On a phone's width every plot is drawn, scaled to the screen (headless
    // Chromium keeps its window at least 500 px wide, so the viewport is measured).
    assert!(viewport > 0.0 && viewport < 800.0, "viewport {viewport} px");
    for (w, h) in sizes {
        assert!(
            w > 100.0 && w <= viewport && h > 50.0,
            "a plot of {w} x {h} px in a viewport {viewport} px wide"
        );
    }
}
