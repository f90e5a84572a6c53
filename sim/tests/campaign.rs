//! Campaign tests: shards merged equal one whole run bit for bit, results do not
//! depend on the thread count, an interrupted campaign resumes to the same bytes,
//! and damaged or foreign results are refused.

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use tether_sim::campaign::{
    self, Campaign, CampaignError, FileKind, Quiet, RunOptions, RunRow, Shard, Status, StoreError,
};

mod common;
use common::BASE;

const CAMPAIGN: &str = r#"
name = "test-grid"
scenario = "base.toml"
seed = 7
replicates = 2
[[vary]]
field = "controller"
values = ["two-layer", "baseline-matched"]
[[vary]]
field = "radii.sensing"
values = [0.35, 0.6, 1.0]
[[vary]]
field = "perturb.start_jitter"
values = [0.01]
"#;

fn setup(campaign: &str) -> (tempfile::TempDir, Campaign) {
    let dir = tempfile::tempdir().expect("a temporary directory");
    std::fs::write(dir.path().join("base.toml"), BASE).expect("write base");
    let path = dir.path().join("campaign.toml");
    std::fs::write(&path, campaign).expect("write campaign");
    let c = Campaign::load(&path).expect("the test campaign is valid");
    (dir, c)
}

fn run_into(c: &Campaign, out: &Path, shard: Shard, threads: usize) -> campaign::Outcome {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("a pool");
    let options = RunOptions {
        shard,
        ..RunOptions::default()
    };
    pool.install(|| campaign::run_campaign(c, out, &options, &Quiet, &AtomicBool::new(false)))
        .expect("the campaign runs")
}

fn threads<T: Send>(n: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(n)
        .build()
        .expect("a pool")
        .install(f)
}

fn one_thread<T: Send>(f: impl FnOnce() -> T + Send) -> T {
    threads(1, f)
}

fn bytes(p: PathBuf) -> Vec<u8> {
    std::fs::read(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

#[test]
fn a_campaign_runs_every_run_once_with_its_metrics() {
    let (dir, c) = setup(CAMPAIGN);
    assert_eq!(c.runs(), 12);
    let out = dir.path().join("whole");
    let o = run_into(&c, &out, Shard::WHOLE, 2);
    assert!(!o.interrupted);
    let runs: Vec<u64> = o.rows.iter().map(|r| r.run).collect();
    assert_eq!(runs, (0..12).collect::<Vec<_>>());
    // What was written is what was returned.
    let (_, read) = campaign::read_results(&c, &out).expect("readable");
    assert_eq!(read, o.rows);
    assert!(!out.join(campaign::PARTS).exists(), "parts are removed");
    // Each row agrees with running its scenario directly.
    for k in [0, 7, 11] {
        let spec = c.run(k).expect("run");
        let mut sim = spec.scenario.build().expect("builds");
        let report = sim.run();
        let row = RunRow::from_report(&c, k, &sim.hypotheses, &report);
        assert_eq!(row, o.rows[k as usize]);
        assert_eq!(
            row.min_vehicle_distance,
            report.min_vehicle_distance.map(|m| m.distance)
        );
    }
    // The grid: the controller is the slowest axis.
    assert_eq!(o.rows[0].controller.as_deref(), Some("two-layer"));
    assert_eq!(o.rows[6].controller.as_deref(), Some("baseline-matched"));
    assert_eq!(o.rows[2].sensing_radius, Some(0.6));
    // The summary's extremes are the rows' extremes.
    let least = o
        .rows
        .iter()
        .filter_map(|r| r.min_vehicle_distance)
        .fold(f64::INFINITY, f64::min);
    assert_eq!(
        o.summary.worst_min_vehicle_distance.map(|e| e.value),
        Some(least)
    );
    let e = o.summary.worst_min_vehicle_distance.expect("some");
    assert_eq!(o.rows[e.run as usize].min_vehicle_distance, Some(least));
    assert_eq!(
        o.summary.passed + o.summary.failed + o.summary.refused + o.summary.invalid,
        12
    );
    // ε from the paper's rule is not certified, and half the runs are the
    // baseline: no run that ran is guaranteed.
    assert_eq!(o.summary.unguaranteed, o.summary.passed + o.summary.failed);
    assert!(o.summary.unguaranteed > 0);
}

#[test]
fn shards_merged_equal_one_whole_run_bit_for_bit_whatever_the_threads() {
    let (dir, c) = setup(CAMPAIGN);
    let whole = dir.path().join("whole");
    run_into(&c, &whole, Shard::WHOLE, 1);
    let two = dir.path().join("two-threads");
    run_into(&c, &two, Shard::WHOLE, 2);
    assert_eq!(
        bytes(whole.join(campaign::RESULTS)),
        bytes(two.join(campaign::RESULTS))
    );
    let shards: Vec<PathBuf> = (1..=5)
        .map(|k| {
            let d = dir.path().join(format!("shard-{k}"));
            let o = run_into(&c, &d, Shard::parse(&format!("{k}/5")).expect("K/N"), 2);
            assert!(o.rows.iter().all(|r| r.run % 5 == k - 1));
            d
        })
        .collect();
    let merged = dir.path().join("merged");
    let summary = campaign::merge(&c, &shards, &merged).expect("the shards make the campaign");
    assert_eq!(summary.runs, 12);
    for file in [campaign::RESULTS, campaign::SUMMARY] {
        assert_eq!(
            bytes(whole.join(file)),
            bytes(merged.join(file)),
            "{file} differs"
        );
    }
    // Missing and duplicated shards are caught.
    let err = campaign::merge(&c, &shards[..4], &dir.path().join("m2")).expect_err("missing");
    assert!(
        matches!(&err, CampaignError::MissingRuns { missing, planned: 12, .. } if *missing > 0),
        "{err}"
    );
    let mut twice = shards.clone();
    twice.push(shards[0].clone());
    let err = campaign::merge(&c, &twice, &dir.path().join("m3")).expect_err("duplicated");
    assert!(
        matches!(&err, CampaignError::DuplicateRuns { count, .. } if *count > 0),
        "{err}"
    );
}

#[test]
fn an_interrupted_campaign_resumes_to_the_same_results() {
    let (dir, c) = setup(CAMPAIGN);
    let whole = dir.path().join("whole");
    run_into(&c, &whole, Shard::WHOLE, 2);

    let out = dir.path().join("interrupted");
    // Stopped after exactly 5 runs, on two threads, however fast the machine.
    let options = RunOptions {
        stop_after: Some(5),
        ..RunOptions::default()
    };
    let first = threads(2, || {
        campaign::run_campaign(&c, &out, &options, &Quiet, &AtomicBool::new(false))
    })
    .expect("runs until stopped");
    assert!(first.interrupted);
    assert_eq!(first.rows.len(), 5);
    assert!(!out.join(campaign::RESULTS).exists());
    // A part whose writing was cut short (as by kill -9) is discarded, not read.
    std::fs::write(
        out.join(campaign::PARTS).join("part-000099.parquet.tmp"),
        b"PAR1 half a file",
    )
    .expect("write");
    let second = run_into(&c, &out, Shard::WHOLE, 1);
    assert!(!second.interrupted);
    assert_eq!(second.resumed, first.rows.len() as u64);
    assert_eq!(second.notes.len(), 1, "{:?}", second.notes);
    for file in [campaign::RESULTS, campaign::SUMMARY] {
        assert_eq!(bytes(whole.join(file)), bytes(out.join(file)), "{file}");
    }
    // Running a finished campaign again changes nothing.
    let third = run_into(&c, &out, Shard::WHOLE, 2);
    assert_eq!(third.resumed, 12);
    assert_eq!(
        bytes(whole.join(campaign::RESULTS)),
        bytes(out.join(campaign::RESULTS))
    );
}

fn interrupted_parts(c: &Campaign, out: &Path) -> Vec<PathBuf> {
    let options = RunOptions {
        // Every run in its own part, and 4 runs of 12.
        flush_every: std::time::Duration::ZERO,
        stop_after: Some(4),
        ..RunOptions::default()
    };
    one_thread(|| campaign::run_campaign(c, out, &options, &Quiet, &AtomicBool::new(false)))
        .expect("runs until stopped");
    let mut parts: Vec<PathBuf> = std::fs::read_dir(out.join(campaign::PARTS))
        .expect("parts")
        .map(|e| e.expect("entry").path())
        .collect();
    parts.sort();
    assert!(parts.len() >= 2, "{parts:?}");
    parts
}

fn resume_error(c: &Campaign, out: &Path) -> CampaignError {
    campaign::run_campaign(
        c,
        out,
        &RunOptions::default(),
        &Quiet,
        &AtomicBool::new(false),
    )
    .expect_err("damaged results are refused")
}

#[test]
fn truncated_or_damaged_results_are_reported_never_reused() {
    let (dir, c) = setup(CAMPAIGN);

    // Truncated: the footer is gone.
    let out = dir.path().join("truncated");
    let parts = interrupted_parts(&c, &out);
    let full = bytes(parts[0].clone());
    std::fs::write(&parts[0], &full[..full.len() / 2]).expect("truncate");
    let err = resume_error(&c, &out);
    assert!(
        matches!(&err, CampaignError::Store(StoreError::Corrupt { path, .. }) if path == &parts[0]),
        "{err}"
    );
    assert!(err.to_string().contains("corrupt or truncated"), "{err}");
    // Nothing was overwritten: the damaged file is still there for the user to see.
    assert_eq!(bytes(parts[0].clone()).len(), full.len() / 2);

    // Damaged: a byte changed anywhere is either reported, or changes nothing that
    // is read back (a byte of an unused statistic, say); rows that differ from what
    // was written are never returned.
    let out = dir.path().join("damaged");
    let parts = interrupted_parts(&c, &out);
    let good = bytes(parts[1].clone());
    let (_, written) =
        campaign::read_rows(&parts[1], &c, Some(Shard::WHOLE), FileKind::Part).expect("intact");
    let mut caught = 0;
    for at in (0..good.len()).step_by(3) {
        let mut bad = good.clone();
        bad[at] ^= 0x5a;
        std::fs::write(&parts[1], &bad).expect("damage");
        match campaign::read_rows(&parts[1], &c, Some(Shard::WHOLE), FileKind::Part) {
            Err(StoreError::Corrupt { .. } | StoreError::Foreign { .. }) => caught += 1,
            Err(other) => panic!("byte {at}: {other}"),
            Ok((_, rows)) => assert_eq!(rows, written, "byte {at}: damaged rows accepted"),
        }
    }
    assert!(
        caught * 2 > good.len() / 3,
        "{caught} of {} caught",
        good.len() / 3
    );
    std::fs::write(&parts[1], &good).expect("restore");

    // Another campaign's results (the seed changed) are refused by name.
    let other = CAMPAIGN.replace("seed = 7", "seed = 8");
    std::fs::write(dir.path().join("campaign.toml"), other).expect("write");
    let changed = Campaign::load(&dir.path().join("campaign.toml")).expect("valid");
    let err = resume_error(&changed, &out);
    assert!(
        matches!(&err, CampaignError::Store(StoreError::Foreign { .. })),
        "{err}"
    );
    assert!(err.to_string().contains("changed"), "{err}");
    // And another shard's.
    let err = campaign::run_campaign(
        &c,
        &out,
        &RunOptions {
            shard: Shard::parse("1/2").expect("K/N"),
            ..RunOptions::default()
        },
        &Quiet,
        &AtomicBool::new(false),
    )
    .expect_err("another shard");
    assert!(err.to_string().contains("shard 1/1"), "{err}");
}

#[test]
fn refused_and_invalid_runs_are_rows_not_crashes() {
    // The starts are 0.43 m apart. At R = 0.5 m and the paper's margin 0.02 m, ε =
    // 0.045 m and r_p + 2ε = 0.48 m: refused. Each axis value is valid with the base,
    // but R = 0.35 m with a margin of 0.1 m gives ε < 0: that combination is invalid.
    let base = BASE
        .replace("sensing = 0.35", "sensing = 0.5")
        .replace("start = [1.0, 0.0]", "start = [-0.57, 0.0]");
    let dir = tempfile::tempdir().expect("tmp");
    std::fs::write(dir.path().join("base.toml"), base).expect("write");
    let text = r#"
scenario = "base.toml"
[[vary]]
field = "radii.sensing"
values = [0.5, 0.35]
[[vary]]
field = "radii.sensing_margin"
values = [0.02, 0.1]
"#;
    std::fs::write(dir.path().join("c.toml"), text).expect("write");
    let c = Campaign::load(&dir.path().join("c.toml")).expect("each value is valid alone");
    let o = run_into(&c, &dir.path().join("out"), Shard::WHOLE, 1);
    let status: Vec<Status> = o.rows.iter().map(|r| r.status).collect();
    assert_eq!(status[0], Status::Refused);
    assert!(
        o.rows[0].reason.as_deref().unwrap_or("").contains("force"),
        "{:?}",
        o.rows[0].reason
    );
    assert!(matches!(status[1], Status::Passed | Status::Failed));
    assert!(matches!(status[2], Status::Passed | Status::Failed));
    assert_eq!(status[3], Status::Invalid);
    assert!(
        o.rows[3]
            .reason
            .as_deref()
            .unwrap_or("")
            .contains("radii.epsilon"),
        "{:?}",
        o.rows[3].reason
    );
    assert_eq!((o.summary.refused, o.summary.invalid), (1, 1));
    assert_eq!(o.summary.first_invalid.as_ref().map(|f| f.run), Some(3));
}

#[test]
fn a_draw_that_cannot_start_is_refused_even_with_force() {
    // Starts 2 m apart jittered by up to 1.2 m: some draws put the pair within
    // r = 0.3 m or r_p = 0.315 m. Those runs cannot start; they are answers of the
    // campaign (refused), not errors in its file.
    let dir = tempfile::tempdir().expect("tmp");
    std::fs::write(dir.path().join("base.toml"), BASE).expect("write");
    let text = r#"
scenario = "base.toml"
replicates = 60
force = true
[[vary]]
field = "duration"
values = [0.2]
[[vary]]
field = "perturb.start_jitter"
values = [1.2]
"#;
    std::fs::write(dir.path().join("c.toml"), text).expect("write");
    let c = Campaign::load(&dir.path().join("c.toml")).expect("the base seed's draw starts");
    let o = run_into(&c, &dir.path().join("out"), Shard::WHOLE, 1);
    let refused: Vec<&RunRow> = o
        .rows
        .iter()
        .filter(|r| r.status == Status::Refused)
        .collect();
    assert!(
        !refused.is_empty() && refused.len() < 60,
        "{}",
        refused.len()
    );
    for r in &refused {
        let why = r.reason.as_deref().unwrap_or("");
        assert!(why.contains("cannot run even with `force`"), "{why}");
        assert!(why.contains("perturb.start_jitter"), "{why}");
    }
    assert_eq!(o.summary.invalid, 0);
    assert_eq!(o.summary.refused, refused.len() as u64);

    // Two axis values, each fine alone, that together start the pair 0.25 m apart:
    // no seed changes that, so the run is invalid (the file's fault), not refused.
    let text = r#"
scenario = "base.toml"
[[vary]]
field = "duration"
values = [0.2]
[[vary]]
field = "vehicle.0.start"
values = [[-1.0, 0.0], [-0.2, 0.0]]
[[vary]]
field = "vehicle.1.start"
values = [[1.0, 0.0], [0.05, 0.0]]
"#;
    std::fs::write(dir.path().join("d.toml"), text).expect("write");
    let c = Campaign::load(&dir.path().join("d.toml")).expect("each value is valid alone");
    let o = run_into(&c, &dir.path().join("out-d"), Shard::WHOLE, 1);
    assert_eq!(o.rows[3].status, Status::Invalid);
    let why = o.rows[3].reason.as_deref().unwrap_or("");
    assert!(
        why.contains("vehicle[1].start") && why.contains("a collision at t = 0"),
        "{why}"
    );
    assert_eq!((o.summary.invalid, o.summary.refused), (1, 0));
}

#[test]
fn a_directory_in_use_is_refused() {
    let (dir, c) = setup(CAMPAIGN);
    let out = dir.path().join("out");
    std::fs::create_dir_all(&out).expect("dir");
    let held = std::fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(out.join(campaign::LOCK))
        .expect("lock file");
    held.lock().expect("locked");
    let err = campaign::run_campaign(
        &c,
        &out,
        &RunOptions::default(),
        &Quiet,
        &AtomicBool::new(false),
    )
    .expect_err("busy");
    assert!(err.to_string().contains("in use"), "{err}");
    drop(held);
    run_into(&c, &out, Shard::WHOLE, 2);
}

#[test]
fn shard_parsing_names_the_rule() {
    assert_eq!(Shard::parse("3/8"), Ok(Shard { index: 3, count: 8 }));
    for bad in ["0/4", "5/4", "1/0", "2", "a/b"] {
        assert!(Shard::parse(bad).is_err(), "{bad}");
    }
    let s = Shard::parse("2/3").expect("K/N");
    assert_eq!(s.len(10), 3); // 1, 4, 7
    assert_eq!((0..10).filter(|&k| s.contains(k)).count(), 3);
}

#[test]
fn a_copied_part_is_called_a_duplicate_not_corrupt() {
    let (dir, c) = setup(CAMPAIGN);
    let out = dir.path().join("copied");
    let parts = interrupted_parts(&c, &out);
    let copy = out.join(campaign::PARTS).join("part-000100.parquet");
    std::fs::copy(&parts[0], &copy).expect("copy");
    let err = resume_error(&c, &out);
    assert!(
        matches!(&err, CampaignError::Store(StoreError::Duplicate { path, earlier, .. })
            if path == &copy && earlier == &parts[0]),
        "{err}"
    );
    assert!(err.to_string().contains("duplicate"), "{err}");
    assert!(!err.to_string().contains("corrupt"), "{err}");
}
