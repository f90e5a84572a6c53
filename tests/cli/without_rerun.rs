//! A Tether built without Rerun (`--no-default-features`): every flag that needs a
//! recording exits 2, before anything runs, with the rebuild that brings it back;
//! `certify` and `verify search` run and write everything but the traces, and say
//! so. (The modules that read recordings, or the transcripts and golden files of
//! the default build, are compiled with the `rerun` feature only: see
//! `tests/cli/main.rs`.)

use crate::common::*;

/// `tether ARGS` in `dir`: (exit code, stdout, stderr).
fn run_in(dir: &std::path::Path, args: &[&str]) -> (i32, String, String) {
    let out = tether().current_dir(dir).args(args).output().expect("runs");
    (
        out.status.code().expect("exited"),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn shipped(path: &str) -> String {
    std::fs::canonicalize(path)
        .expect("shipped")
        .display()
        .to_string()
}

/// The refusal names the missing feature and the rebuild.
fn says_rebuild(stderr: &str) {
    assert!(
        stderr.contains("built without Rerun") && stderr.contains("cargo install --path ."),
        "{stderr}"
    );
}

#[test]
fn every_recording_flag_exits_2_with_the_rebuild_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let swap = shipped("scenarios/paper-swap.toml");
    let campaign = shipped("campaigns/four-corners-monte-carlo.toml");
    for args in [
        vec!["sim", swap.as_str(), "--rrd", "swap.rrd"],
        vec![
            "campaign",
            campaign.as_str(),
            "--out",
            "mc",
            "--rrd-worst",
            "1",
            "--rrd-dir",
            "mc-rrd",
        ],
        vec!["reproduce", "--out", "paper", "--rrd-dir", "paper-rrd"],
        vec!["bench", "rrd", "--agents", "4"],
    ] {
        let (code, _, stderr) = run_in(dir.path(), &args);
        assert_eq!(code, 2, "{args:?}: {stderr}");
        says_rebuild(&stderr);
    }
    // Refused before any run: no recording, no campaign results.
    let left: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".rrd") || n == "mc")
        .collect();
    assert!(left.is_empty(), "{left:?}");
}

#[test]
fn certify_writes_its_report_without_traces_and_says_why() {
    let dir = tempfile::tempdir().unwrap();
    let team = shipped("examples/two-rotorcraft.toml");
    let (code, stdout, stderr) = run_in(
        dir.path(),
        &[
            "certify",
            team.as_str(),
            "--out",
            "out",
            "--cases",
            "2",
            "--property-cases",
            "2",
        ],
    );
    assert_eq!(code, 0, "{stderr}");
    assert!(
        stdout.contains("traces: none (this tether was built without Rerun"),
        "{stdout}"
    );
    let out = dir.path().join("out");
    for file in ["report.html", "report.md", "certificate.json"] {
        assert!(out.join(file).is_file(), "{file}");
    }
    assert!(!out.join("traces").exists());
    let cert: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("certificate.json")).unwrap())
            .unwrap();
    assert!(
        cert["traces"].as_array().is_none_or(Vec::is_empty),
        "{}",
        cert["traces"]
    );
}
