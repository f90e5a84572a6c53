//! `--rrd`: Rerun recordings from `sim`, `campaign`, `campaign show` and
//! `reproduce`, the size line, and bad paths refused (exit 2, the path named)
//! before anything runs. What a recording holds is checked in
//! `verify/tests/rrd.rs`, with Rerun's decoder and its CLI.

use crate::common::*;

/// The `recording: ...` lines of `stdout`.
fn recording_lines(stdout: &[u8]) -> Vec<String> {
    String::from_utf8_lossy(stdout)
        .lines()
        .filter(|l| l.starts_with("recording: "))
        .map(str::to_owned)
        .collect()
}

#[test]
fn sim_writes_a_recording_and_reports_its_size() {
    let dir = tempfile::tempdir().expect("tmp");
    let path = dir.path().join("swap.rrd");
    let out = tether()
        .args([
            "sim",
            "scenarios/paper-swap.toml",
            "--duration",
            "5",
            "--rrd",
            arg(&path),
        ])
        .output()
        .expect("runs");
    // The run's own verdict: the paper's ε is exceeded.
    assert_eq!(out.status.code(), Some(1));
    let bytes = std::fs::metadata(&path).expect("written").len();
    assert!(bytes > 1000);
    let lines = recording_lines(&out.stdout);
    assert_eq!(lines.len(), 1, "{lines:?}");
    let line = &lines[0];
    assert!(line.contains(&path.display().to_string()), "{line}");
    assert!(
        line.contains("5001 samples of 2 vehicles at 1000 Hz, to t = 5 s"),
        "{line}"
    );
    assert!(line.contains("KiB") || line.contains("MiB"), "{line}");

    // JSON: one document, the recording in it.
    let (code, v) = json(&[
        "sim",
        "scenarios/paper-swap.toml",
        "--duration",
        "5",
        "--rrd",
        arg(&path),
        "--rrd-rate",
        "100",
    ]);
    assert_eq!(code, 1);
    assert_eq!(v["recording"]["samples"], 501);
    assert_eq!(v["recording"]["every"], 10);
    assert_eq!(v["recording"]["layout"], "per-vehicle");
    assert_eq!(
        v["recording"]["bytes"].as_u64(),
        Some(std::fs::metadata(&path).unwrap().len())
    );
}

#[test]
fn a_bad_recording_path_exits_two_before_the_run() {
    let dir = tempfile::tempdir().expect("tmp");
    let file = dir.path().join("file.txt");
    std::fs::write(&file, "x").unwrap();
    for (path, why) in [
        (dir.path().to_owned(), "a directory"),
        (dir.path().join("no/such/run.rrd"), "does not exist"),
        (file.join("run.rrd"), "does not exist"),
    ] {
        let out = tether()
            .args(["sim", "scenarios/paper-swap.toml", "--rrd", arg(&path)])
            .output()
            .expect("runs");
        assert_eq!(out.status.code(), Some(2), "{}", path.display());
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains(&path.display().to_string()) && err.contains(why),
            "{err}"
        );
        assert!(out.stdout.is_empty(), "nothing ran");
    }
    let out = tether()
        .args(["sim", "scenarios/paper-swap.toml", "--rrd-rate", "0"])
        .args(["--rrd", arg(&dir.path().join("x.rrd"))])
        .output()
        .expect("runs");
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("`--rrd-rate`"));
}

#[test]
fn a_campaign_records_its_worst_runs_and_show_records_one() {
    let dir = tempfile::tempdir().expect("tmp");
    // 9 s: the vehicles meet at about 7 s.
    let campaign = swap_campaign(dir.path(), 4, 9.0);
    let results = dir.path().join("results");
    let rrd = dir.path().join("rrd");
    let out = campaign_cmd(
        &["--rrd-worst", "2", "--rrd-dir", arg(&rrd)],
        &campaign,
        &results,
    )
    .output()
    .expect("runs");
    assert_eq!(
        out.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(results.join("results.parquet").exists());
    // The two runs with the least vehicle distance, from the results.
    let (_, summary) = json(&["campaign", "show", arg(&campaign), "--out", arg(&results)]);
    let worst = summary["worst_min_vehicle_distance"]["run"]
        .as_u64()
        .unwrap();
    let lines = recording_lines(&out.stdout);
    assert_eq!(lines.len(), 2, "{lines:?}");
    assert!(
        lines[0].starts_with(&format!("recording: run {worst} ")),
        "{}",
        lines[0]
    );
    let files: Vec<_> = std::fs::read_dir(&rrd)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    assert_eq!(files.len(), 2);
    assert!(rrd.join(format!("run-{worst}.rrd")).exists());

    // One run of the finished campaign.
    let one = dir.path().join("run-1.rrd");
    let out = tether()
        .args(["campaign", "show", arg(&campaign), "--out", arg(&results)])
        .args(["--run", "1", "--rrd", arg(&one)])
        .output()
        .expect("runs");
    assert!(matches!(out.status.code(), Some(0 | 1)));
    assert_eq!(recording_lines(&out.stdout).len(), 1);
    assert!(std::fs::metadata(&one).unwrap().len() > 1000);
}

#[test]
fn a_bad_recording_folder_stops_a_campaign_before_its_first_run() {
    let dir = tempfile::tempdir().expect("tmp");
    let campaign = swap_campaign(dir.path(), 2, 1.0);
    let results = dir.path().join("results");
    let file = dir.path().join("file.txt");
    std::fs::write(&file, "x").unwrap();
    let out = campaign_cmd(
        &["--rrd-worst", "1", "--rrd-dir", arg(&file)],
        &campaign,
        &results,
    )
    .output()
    .expect("runs");
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains(&file.display().to_string()), "{err}");
    assert!(!results.exists(), "no run started");
    // Each flag needs the other.
    let out = campaign_cmd(&["--rrd-worst", "1"], &campaign, &results)
        .output()
        .expect("runs");
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn reproduce_records_each_paper_scenario() {
    let dir = tempfile::tempdir().expect("tmp");
    let out = dir.path().join("repro");
    let rrd = dir.path().join("rrd");
    let run = tether()
        .args(["reproduce", "--out", arg(&out), "--rrd-dir", arg(&rrd)])
        .output()
        .expect("runs");
    // The paper and Tether differ in places (exit 1), as without recordings.
    assert_eq!(run.status.code(), Some(1));
    let lines = recording_lines(&run.stdout);
    let names = [
        "paper-swap.rrd",
        "paper-swap-baseline.rrd",
        "paper-swap-matched-baseline.rrd",
        "four-corners.rrd",
        "concentric-circles.rrd",
    ];
    assert_eq!(lines.len(), names.len(), "{lines:?}");
    for (line, name) in lines.iter().zip(names) {
        let path = rrd.join(name);
        assert!(
            line.starts_with(&format!("recording: {}: ", path.display())),
            "{line}"
        );
        assert!(std::fs::metadata(&path).expect(name).len() > 1000);
    }
    // A recordings folder that is a file: refused before anything runs.
    let file = dir.path().join("file.txt");
    std::fs::write(&file, "x").unwrap();
    let fresh = dir.path().join("fresh");
    let bad = tether()
        .args(["reproduce", "--out", arg(&fresh), "--rrd-dir", arg(&file)])
        .output()
        .expect("runs");
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains(&file.display().to_string()));
    assert!(!fresh.join("paper-vs-tether.md").exists());
}
