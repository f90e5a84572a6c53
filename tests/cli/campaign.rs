//! `tether campaign`: runs, interruption and resumption, shards and merges, bad
//! input.

use predicates::prelude::*;

use crate::common::*;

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

#[test]
fn rows_carry_every_certified_bound_and_the_error_against_each() {
    // The certified four corners: both certificates hold at its (Prop. 3) gains.
    let dir = tempfile::tempdir().expect("tmp");
    let scenario = std::fs::canonicalize("scenarios/four-corners-certified.toml").expect("shipped");
    let campaign = dir.path().join("campaign.toml");
    std::fs::write(
        &campaign,
        format!(
            "scenario = {:?}\nseed = 3\nreplicates = 2\n[[vary]]\nfield = \"duration\"\n\
             values = [3.0]\n",
            scenario.display().to_string()
        ),
    )
    .expect("write");
    let out = dir.path().join("out");
    let (_, summary) = json(&["campaign", arg(&campaign), "--out", arg(&out)]);
    for k in [0u64, 1] {
        let (_, row) = json(&[
            "campaign",
            "show",
            arg(&campaign),
            "--out",
            arg(&out),
            "--run",
            &k.to_string(),
        ]);
        let (_, sim) = json(&[
            "sim",
            "--from-campaign",
            arg(&campaign),
            "--run",
            &k.to_string(),
        ]);
        // The run's bounds per class, from `tether sim`'s report of the same run.
        let bounds: Vec<(String, serde_json::Value)> = sim["hypotheses"]["bounds"]
            .as_array()
            .expect("per class")
            .iter()
            .map(|b| (b[0].as_str().expect("a name").to_owned(), b[1].clone()))
            .collect();
        let largest = |field: &str| {
            bounds
                .iter()
                .map(|(_, b)| b[field].as_f64().expect("certified here"))
                .fold(f64::NEG_INFINITY, f64::max)
        };
        for field in ["prop3", "peak", "reversal_limit"] {
            let column = match field {
                "reversal_limit" => field.to_owned(),
                _ => format!("epsilon_{field}"),
            };
            assert_eq!(row[&column].as_f64(), Some(largest(field)), "{column}");
        }
        assert!(largest("peak") < largest("prop3"), "the sharper bound");
        // Each vehicle's ‖q − p‖ against its own class's bound, computed here.
        for field in ["prop3", "peak"] {
            let worst = sim["report"]["vehicles"]
                .as_array()
                .expect("vehicles")
                .iter()
                .map(|v| {
                    let class = v["class"].as_str().expect("a class");
                    let (_, b) = bounds.iter().find(|(n, _)| n == class).expect("bounded");
                    v["max_tracking_error"].as_f64().expect("an error")
                        / b[field].as_f64().expect("a bound")
                })
                .fold(f64::NEG_INFINITY, f64::max);
            let column = format!("worst_tracking_{field}_ratio");
            assert_eq!(row[&column].as_f64(), Some(worst), "{column}");
            assert!(worst > 0.0 && worst < 1.0, "{column} = {worst}");
        }
    }
    // The summary's worst of each, over both runs.
    for field in ["prop3", "peak"] {
        let key = format!("worst_tracking_{field}_ratio");
        assert!(
            summary[&key]["value"].as_f64().is_some_and(|v| v > 0.0),
            "{key}"
        );
    }
}
