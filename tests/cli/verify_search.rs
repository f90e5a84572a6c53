//! `tether verify search` (and `tether verify FILE --cases K`): exit codes, JSON,
//! determinism across thread counts, counterexample files `tether sim` replays,
//! and bad input.

use predicates::prelude::*;

use crate::common::*;

const CERTIFIED: &str = "scenarios/four-corners-certified.toml";

/// The rows a search wrote into `out` (results.parquet, or its parts), read back
/// through the search its summary describes.
fn search_rows(out: &std::path::Path) -> Vec<tether_verify::search::CaseRow> {
    tether_verify::search::SavedSearch::load(&out.join("summary.json"))
        .expect("a summary")
        .rows(out)
        .expect("its rows")
}

/// The ratio `row` measured for the property named `name`.
fn observed(row: &tether_verify::search::CaseRow, name: &str) -> Option<f64> {
    match &row.outcome {
        tether_verify::search::CaseOutcome::Ran { observed, .. } => observed
            .iter()
            .find(|o| o.property.name() == name)
            .map(|o| o.ratio),
        _ => None,
    }
}

fn search_json(args: &[&str]) -> (i32, serde_json::Value) {
    let mut all = vec!["verify", "search"];
    all.extend_from_slice(args);
    json(&all)
}

#[test]
fn a_certified_team_breaks_nothing_and_says_how_close_it_came() {
    let (code, v) = search_json(&[CERTIFIED, "--cases", "12", "--max-duration", "2"]);
    assert_eq!(code, 0, "{v:#}");
    assert_eq!(v["ran"], 12);
    assert_eq!(v["failures"], 0);
    assert_eq!(v["template_certified"], true);
    let properties = v["properties"].as_array().expect("a list");
    assert_eq!(properties.len(), 9);
    let tracking = properties
        .iter()
        .find(|p| p["property"] == "tracking-radii")
        .expect("listed");
    let worst = tracking["worst_ratio"].as_f64().expect("a ratio");
    assert!(worst > 0.0 && worst < 1.0, "{tracking}");
}

#[test]
fn the_short_form_and_every_thread_count_print_the_same() {
    let args = [CERTIFIED, "--cases", "8", "--max-duration", "1.5", "--json"];
    let run = |prefix: &[&str], threads: &str| {
        let out = tether()
            .args(prefix)
            .args(args)
            .args(["--threads", threads])
            .output()
            .expect("runs");
        assert_eq!(out.status.code(), Some(0));
        out.stdout
    };
    let long = run(&["verify", "search"], "1");
    assert_eq!(long, run(&["verify"], "2"));
    assert_eq!(long, run(&["verify", "search"], "2"));
}

#[test]
fn the_papers_gains_break_and_the_counterexample_replays_in_tether_sim() {
    let dir = tempfile::tempdir().expect("tmp");
    let out = dir.path().join("search");
    let run = tether()
        .args(["verify", "scenarios/paper-swap.toml", "--cases", "6"])
        .args(["--max-duration", "2", "--shrink-budget", "40", "--out"])
        .arg(&out)
        .output()
        .expect("runs");
    assert_eq!(run.status.code(), Some(1));
    let shown = String::from_utf8(run.stdout).expect("UTF-8");
    assert!(shown.contains("counterexample: tracking-radii"), "{shown}");
    assert!(shown.contains("result: BROKEN"), "{shown}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).expect("written"))
            .expect("JSON");
    let file = summary["counterexamples"][0]["file"]
        .as_str()
        .expect("a file");
    assert_eq!(search_rows(&out).len(), 6);
    assert!(out.join("results.parquet").is_file());
    assert!(
        !out.join("parts").exists(),
        "the parts are removed once complete"
    );
    tether()
        .arg("sim")
        .arg(out.join(file))
        .assert()
        .code(1)
        .stdout(predicate::str::contains("tracking bound"));
    // Its Rerun trace beside it, named in the output; a recording of the replay
    // (verify/tests/rrd.rs checks what recordings hold).
    let trace = out.join(file).with_extension("rrd");
    let size = std::fs::metadata(&trace)
        .expect("the trace is written")
        .len();
    assert!(size > 1000, "{size} bytes");
    assert!(
        shown.contains(&format!("(trace: {})", trace.display())),
        "{shown}"
    );
}

#[test]
fn one_case_is_written_as_a_scenario_file_that_replays_its_numbers() {
    let dir = tempfile::tempdir().expect("tmp");
    let (out, file) = (dir.path().join("search"), dir.path().join("case.toml"));
    let args = [CERTIFIED, "--cases", "6", "--max-duration", "2"];
    tether()
        .args(["verify", "search"])
        .args(args)
        .arg("--out")
        .arg(&out)
        .assert()
        .code(0);
    tether()
        .args(["verify", "search"])
        .args(args)
        .args(["--case", "3", "--write"])
        .arg(&file)
        .assert()
        .code(0)
        .stdout(predicate::str::contains("case 3 of seed 0 written"));
    let text = std::fs::read_to_string(&file).expect("written");
    assert!(text.contains("four-corners-certified case 3"), "{text}");
    // `tether sim` of the file reports the worst ‖q − p‖/ε the search recorded for
    // case 3, bit for bit (whether or not the short run arrives).
    let sim = tether()
        .arg("sim")
        .arg(&file)
        .arg("--json")
        .output()
        .expect("runs");
    let sim: serde_json::Value = serde_json::from_slice(&sim.stdout).expect("JSON");
    let rows = search_rows(&out);
    let case = &rows[3];
    assert_eq!(case.case, 3);
    assert_eq!(
        sim["report"]["worst_tracking"]["ratio"].as_f64(),
        observed(case, "tracking-radii")
    );
}

/// `tether verify search CERTIFIED ARGS --out DIR` (exit 0), with its summary
/// and rows read back.
fn saved_search(
    out: &std::path::Path,
    args: &[&str],
) -> (serde_json::Value, Vec<tether_verify::search::CaseRow>) {
    tether()
        .args(["verify", "search", CERTIFIED])
        .args(args)
        .arg("--out")
        .arg(out)
        .assert()
        .code(0);
    let read = |name: &str| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(out.join(name)).expect("written"))
            .expect("JSON")
    };
    (read("summary.json"), search_rows(out))
}

/// `tether sim --from-verify OUT/summary.json --case K --json`.
fn from_verify(out: &std::path::Path, case: u64) -> serde_json::Value {
    let summary = out.join("summary.json");
    json(&[
        "sim",
        "--from-verify",
        arg(&summary),
        "--case",
        &case.to_string(),
    ])
    .1
}

#[test]
fn sim_from_verify_replays_a_saved_case_bit_for_bit() {
    let dir = tempfile::tempdir().expect("tmp");
    let out = dir.path().join("search");
    // Not the defaults: the seed, the vehicle bound and the limits must come back
    // from the summary.
    let (summary, cases) = saved_search(
        &out,
        &[
            "--cases",
            "6",
            "--seed",
            "7",
            "--max-vehicles",
            "3",
            "--max-duration",
            "2.5",
            "--same-dimension",
        ],
    );
    let worst = summary["properties"]
        .as_array()
        .expect("a list")
        .iter()
        .find(|p| p["property"] == "tracking-radii")
        .expect("listed");
    let worst_case = worst["worst_case"].as_u64().expect("a case");
    for k in [worst_case, 0, 5] {
        let sim = from_verify(&out, k);
        let case = &cases[k as usize];
        assert_eq!(case.case, k);
        let observed = |name: &str| observed(case, name);
        let report = &sim["report"];
        assert_eq!(sim["scenario"], format!("four-corners-certified case {k}"));
        for (property, field) in [
            ("tracking-radii", "worst_tracking"),
            ("speed", "worst_speed"),
            ("input", "worst_input"),
        ] {
            assert_eq!(
                report[field]["ratio"].as_f64(),
                observed(property),
                "case {k}: {property}"
            );
        }
        if let Some(ratio) = observed("vehicle-distance") {
            let r = sim["hypotheses"]["radii"][0].as_f64().expect("r");
            let d = report["min_vehicle_distance"]["distance"]
                .as_f64()
                .expect("a distance");
            assert_eq!(ratio, r / d, "case {k}");
        }
        if k == worst_case {
            assert_eq!(report["worst_tracking"]["ratio"], worst["worst_ratio"]);
        }
    }
}

#[test]
fn sim_from_verify_refuses_a_bad_summary_or_case_with_exit_2() {
    let dir = tempfile::tempdir().expect("tmp");
    let out = dir.path().join("search");
    saved_search(&out, &["--cases", "2", "--max-duration", "1"]);
    let summary = out.join("summary.json");
    let corrupt = dir.path().join("corrupt.json");
    std::fs::write(&corrupt, "{\"template\": \"four-corners\", ").expect("write");
    let missing = dir.path().join("no-such-summary.json");
    for (args, what) in [
        (
            vec!["--from-verify", arg(&summary), "--case", "2"],
            "--case",
        ),
        (
            vec!["--from-verify", arg(&summary), "--case", "99"],
            "numbered 0 to 1",
        ),
        (
            vec!["--from-verify", arg(&corrupt), "--case", "0"],
            "not the summary of a search",
        ),
        // Another file of the search, not its summary.
        (
            vec![
                "--from-verify",
                arg(&out.join("results.parquet")),
                "--case",
                "0",
            ],
            "not the summary of a search",
        ),
        (
            vec!["--from-verify", arg(&missing), "--case", "0"],
            "no-such-summary.json",
        ),
        (vec!["--from-verify", arg(&summary)], "--case"),
        (vec![CERTIFIED, "--case", "0"], "--case"),
    ] {
        tether()
            .arg("sim")
            .args(&args)
            .assert()
            .code(2)
            .stderr(predicate::str::contains(what));
    }
}

#[test]
fn the_shipped_counterexamples_replay_as_failures() {
    for (file, what) in [
        ("counterexamples/paper-sec-vi-collision.toml", "collision:"),
        ("counterexamples/table1-2-collision.toml", "collision:"),
        (
            "counterexamples/paper-sec-vi-tracking.toml",
            "tracking bound",
        ),
        ("counterexamples/table1-1-tracking.toml", "tracking bound"),
    ] {
        tether()
            .args(["sim", file])
            .assert()
            .code(1)
            .stdout(predicate::str::contains(what));
    }
}

#[test]
fn bad_input_names_the_flag_and_exits_2() {
    for (args, what) in [
        (vec![CERTIFIED, "--cases", "0"], "--cases"),
        (vec![CERTIFIED, "--max-duration", "0.5"], "--max-duration"),
        (vec![CERTIFIED, "--shard", "3/2"], "--shard"),
        (vec![CERTIFIED, "--max-vehicles", "0"], "--max-vehicles"),
        (
            vec![
                CERTIFIED, "--cases", "5", "--case", "7", "--write", "x.toml",
            ],
            "--case",
        ),
        (vec!["no/such/file.toml"], "no/such/file.toml"),
    ] {
        tether()
            .arg("verify")
            .args(&args)
            .assert()
            .code(2)
            .stderr(predicate::str::contains(what));
    }
    tether().arg("verify").assert().code(2);
}

#[test]
fn bench_search_reports_its_rates_and_the_shrink() {
    let (code, v) = json(&["bench", "search", "--cases", "20"]);
    assert_eq!(code, 0, "{v:#}");
    assert_eq!(v["cases"], 20);
    assert_eq!(v["failures"], 0, "the certified four corners");
    let f = |k: &str| v[k].as_f64().unwrap_or_else(|| panic!("{k}: {v}"));
    assert!((f("cases_per_second") * f("seconds") / 20.0 - 1.0).abs() < 1e-12);
    assert!(f("shrink_runs") > 0.0 && f("shrink_seconds") > 0.0);
    assert!(f("shrunk_vehicles") >= 1.0);
}

#[test]
fn a_search_interrupted_by_sigint_writes_its_partial_summary_and_exits_130() {
    use std::io::BufRead as _;
    let dir = tempfile::tempdir().expect("tmp");
    let out = dir.path().join("search");
    // One thread, held after 3 cases until the signal: exactly 3 run.
    let mut child = std::process::Command::new(assert_cmd::cargo::cargo_bin("tether"))
        .args(["verify", "search", CERTIFIED, "--cases", "40"])
        .args([
            "--max-duration",
            "1.5",
            "--threads",
            "1",
            "--hold-after",
            "3",
        ])
        .args(["--out", arg(&out)])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("spawn");
    let mut stderr = std::io::BufReader::new(child.stderr.take().expect("piped"));
    let mut err = String::new();
    while !err.contains("holding after 3 cases") {
        assert!(
            stderr.read_line(&mut err).expect("reads") > 0,
            "exited before holding: {err}"
        );
    }
    let sent = std::process::Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .expect("kill");
    assert!(sent.success());
    let done = child.wait_with_output().expect("exits");
    let mut rest = String::new();
    std::io::Read::read_to_string(&mut stderr, &mut rest).expect("reads");
    err.push_str(&rest);
    assert_eq!(done.status.code(), Some(130), "{err}");
    assert!(err.contains("interrupted after 3 of 40 cases"), "{err}");
    let shown = String::from_utf8(done.stdout).expect("UTF-8");
    assert!(
        shown.contains("result: INTERRUPTED after 3 of 40 cases"),
        "{shown}"
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).expect("written"))
            .expect("JSON");
    assert_eq!(summary["interrupted"], true);
    assert_eq!(summary["ran"], 3);
    assert_eq!(summary["planned"], 40);
    // The rows of the cases that ran are on disk, as parts (no results.parquet
    // for an unfinished search).
    let ran: Vec<u64> = search_rows(&out).iter().map(|r| r.case).collect();
    assert_eq!(ran, [0, 1, 2]);
    assert!(!out.join("results.parquet").exists());
    // An uninterrupted search says so.
    let (code, whole) = search_json(&[CERTIFIED, "--cases", "2", "--max-duration", "1"]);
    assert_eq!(code, 0);
    assert_eq!(whole["interrupted"], false);
}

#[test]
fn a_case_with_the_trackers_worst_case_replays_from_the_summary_bit_for_bit() {
    // A team with Δ > 0, so that the search draws disturbances.
    const GUSTY: &str = "scenarios/search-gusty-team.toml";
    let dir = tempfile::tempdir().expect("tmp");
    let limits = ["--seed", "3", "--max-vehicles", "2", "--max-duration", "2"];
    let written = dir.path().join("case.toml");
    let k = (0..40)
        .find(|k| {
            tether()
                .args(["verify", "search", GUSTY, "--case", &k.to_string()])
                .args(limits)
                .arg("--write")
                .arg(&written)
                .assert()
                .code(0);
            std::fs::read_to_string(&written)
                .expect("written")
                .contains("kind = \"worst-case\"")
        })
        .expect("a worst-case disturbance among 40 cases");
    let out = dir.path().join("search");
    tether()
        .args(["verify", "search", GUSTY, "--cases", &(k + 1).to_string()])
        .args(limits)
        .arg("--out")
        .arg(&out)
        .assert()
        .code(0);
    let rows = search_rows(&out);
    let case = rows.iter().find(|c| c.case == k).expect("ran");
    let sim = from_verify(&out, k);
    // And the written file is the same run.
    let (_, file) = json(&["sim", arg(&written)]);
    for (property, field) in [
        ("tracking-radii", "worst_tracking"),
        ("speed", "worst_speed"),
        ("input", "worst_input"),
    ] {
        assert_eq!(
            sim["report"][field]["ratio"].as_f64(),
            observed(case, property),
            "case {k}: {property}"
        );
        assert_eq!(file["report"][field], sim["report"][field], "{property}");
    }
}

/// Every file a finished search wrote into `dir`, by name, except the Rerun traces
/// (whose bytes carry the clock's ids) and the lock.
fn written_files(dir: &std::path::Path) -> std::collections::BTreeMap<String, Vec<u8>> {
    std::fs::read_dir(dir)
        .expect("a directory")
        .map(|e| e.expect("an entry").path())
        .filter(|p| p.is_file())
        .map(|p| {
            let name = p.file_name().expect("named").to_string_lossy().into_owned();
            (name, std::fs::read(&p).expect("readable"))
        })
        .filter(|(name, _)| !name.ends_with(".rrd") && name != ".lock")
        .collect()
}

/// A short search of the paper's swap, which breaks (and so shrinks and writes
/// counterexamples).
const SWAP_SEARCH: [&str; 9] = [
    "verify",
    "search",
    "scenarios/paper-swap.toml",
    "--cases",
    "5",
    "--max-duration",
    "2",
    "--shrink-budget",
    "20",
];

#[test]
fn a_search_stopped_after_k_cases_resumes_to_the_uninterrupted_files() {
    let dir = tempfile::tempdir().expect("tmp");
    let (stopped, whole) = (dir.path().join("stopped"), dir.path().join("whole"));
    let args = SWAP_SEARCH;
    let first = tether()
        .args(args)
        .args([
            "--stop-after",
            "2",
            "--threads",
            "1",
            "--out",
            arg(&stopped),
        ])
        .output()
        .expect("runs");
    assert_eq!(first.status.code(), Some(130));
    let err = String::from_utf8(first.stderr).expect("UTF-8");
    assert!(err.contains("the same command resumes"), "{err}");
    assert_eq!(search_rows(&stopped).len(), 2);
    assert!(!stopped.join("results.parquet").exists());
    // The same command resumes: 3 more cases run, on another thread count.
    tether()
        .args(args)
        .args(["--threads", "2", "--out", arg(&stopped)])
        .assert()
        .code(1);
    tether()
        .args(args)
        .args(["--out", arg(&whole)])
        .assert()
        .code(1);
    let (a, b) = (written_files(&stopped), written_files(&whole));
    assert!(a.contains_key("results.parquet") && a.contains_key("summary.json"));
    assert!(a.keys().any(|k| k.ends_with(".toml")), "{:?}", a.keys());
    assert_eq!(
        a, b,
        "a resumed search writes the uninterrupted one's files"
    );
    // Run again on a complete directory: nothing reruns, the same files.
    tether()
        .args(args)
        .args(["--out", arg(&whole)])
        .assert()
        .code(1);
    assert_eq!(written_files(&whole), b);
}

#[test]
fn shards_merge_into_the_unsharded_searchs_files() {
    let dir = tempfile::tempdir().expect("tmp");
    let args = SWAP_SEARCH;
    let whole = dir.path().join("whole");
    tether()
        .args(args)
        .args(["--out", arg(&whole)])
        .assert()
        .code(1);
    let shard = |k: u32| dir.path().join(format!("shard-{k}"));
    for k in 1..=3 {
        tether()
            .args(args)
            .args(["--shard", &format!("{k}/3"), "--out", arg(&shard(k))])
            .assert()
            .code(predicate::in_iter([0, 1]));
    }
    assert_eq!(
        search_rows(&shard(2))
            .iter()
            .map(|r| r.case)
            .collect::<Vec<_>>(),
        [1, 4]
    );
    let merged = dir.path().join("merged");
    let run = tether()
        .args(["verify", "search", "merge", "--out", arg(&merged)])
        .args([arg(&shard(3)), arg(&shard(1)), arg(&shard(2))])
        .output()
        .expect("runs");
    assert_eq!(
        run.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let shown = String::from_utf8(run.stdout).expect("UTF-8");
    assert!(shown.contains("result: BROKEN"), "{shown}");
    assert_eq!(written_files(&merged), written_files(&whole));
    // Shards that do not make the whole search, or of another search, are refused.
    let refused = |shards: &[&std::path::Path], why: &str| {
        let out = dir.path().join("refused");
        tether()
            .args(["verify", "search", "merge", "--out", arg(&out)])
            .args(shards.iter().map(|p| arg(p)))
            .assert()
            .code(2)
            .stderr(predicate::str::contains(why));
    };
    refused(&[&shard(1), &shard(2)], "missing");
    refused(
        &[&shard(1), &shard(2), &shard(3), &shard(3)],
        "more than one shard",
    );
    let other = dir.path().join("other");
    tether()
        .args([
            "verify",
            "search",
            "scenarios/paper-swap.toml",
            "--cases",
            "5",
        ])
        .args(["--max-duration", "2", "--seed", "1", "--shrink-budget", "0"])
        .args(["--out", arg(&other)])
        .assert()
        .code(1);
    refused(&[&shard(1), &other], "belongs to");
    refused(&[&dir.path().join("nowhere")], "holds no summary.json");
}

#[test]
fn a_damaged_or_foreign_results_directory_is_refused_with_exit_2() {
    let dir = tempfile::tempdir().expect("tmp");
    let out = dir.path().join("search");
    let args = [CERTIFIED, "--cases", "3", "--max-duration", "1"];
    saved_search(&out, &args[1..]);
    // Another seed into the same directory: its rows belong to another search.
    tether()
        .args(["verify", "search"])
        .args(args)
        .args(["--seed", "5", "--out", arg(&out)])
        .assert()
        .code(2)
        .stderr(
            predicate::str::contains("belongs to")
                .and(predicate::str::contains("use another --out directory")),
        );
    // A damaged results file is never reused (a byte of its first data page).
    let results = out.join("results.parquet");
    let mut bytes = std::fs::read(&results).expect("written");
    bytes[8] ^= 0xff;
    std::fs::write(&results, bytes).expect("writable");
    tether()
        .args(["verify", "search"])
        .args(args)
        .args(["--out", arg(&out)])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("corrupt"));
}

#[test]
fn a_team_file_is_searched_as_tether_certify_runs_it() {
    let (code, s) = search_json(&[
        "examples/two-rotorcraft.toml",
        "--cases",
        "3",
        "--max-duration",
        "1",
    ]);
    assert_eq!(code, 0, "{s:#}");
    assert_eq!(s["template"], "two-rotorcraft");
    // Its campaign scenario runs under the guarantee: the radii's ε is the
    // certificate's (the held peak one), Prop. 3's is checked beside it.
    assert_eq!(s["template_certified"], true, "{:#}", s["not_certified"]);
    assert_eq!(s["ran"], 3);
    let scenario = s["template_scenario"].as_str().expect("TOML");
    assert!(scenario.contains("control_rate = 1000"), "{scenario}");
    assert!(scenario.contains("bound = \"best\""), "{scenario}");
    // The published Sec. VI team runs outside it, and breaks.
    let (code, s) = search_json(&[
        "examples/paper-sec-vi-published.toml",
        "--cases",
        "2",
        "--max-duration",
        "1",
        "--shrink-budget",
        "0",
    ]);
    assert_eq!(code, 1);
    assert_eq!(s["template_certified"], false);
}
