//! A results file that makes the Parquet decoder panic is reported as corrupt, and
//! the panic prints nothing. (Alone in its test binary: it installs a panic hook.)

use std::sync::atomic::{AtomicUsize, Ordering};

use tether_sim::campaign::{self, Campaign, FileKind, FileTag, Shard, StoreError};

mod common;
use common::BASE;

const CAMPAIGN: &str = r#"
name = "decoder"
scenario = "base.toml"
seed = 3
replicates = 3
[[vary]]
field = "perturb.start_jitter"
values = [0.01]
"#;

/// Panic messages that reached the hook this test installs.
static SHOWN: AtomicUsize = AtomicUsize::new(0);

#[test]
fn a_decoder_panic_is_a_corrupt_file_and_prints_nothing() {
    let shown = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        SHOWN.fetch_add(1, Ordering::SeqCst);
        shown(info);
    }));
    let dir = tempfile::tempdir().expect("a temporary directory");
    std::fs::write(dir.path().join("base.toml"), BASE).expect("write base");
    std::fs::write(dir.path().join("campaign.toml"), CAMPAIGN).expect("write campaign");
    let c = Campaign::load(&dir.path().join("campaign.toml")).expect("valid");
    let cache = Default::default();
    let rows: Vec<_> = (0..c.runs())
        .map(|k| campaign::run_one(&c, k, &cache))
        .collect();
    let tag = FileTag {
        fingerprint: c.fingerprint().to_owned(),
        runs: c.runs(),
        shard: Shard::WHOLE,
        kind: FileKind::Results,
    };
    let path = dir.path().join("results.parquet");
    campaign::write_rows(&path, &c, &tag, &rows).expect("written");
    let good = std::fs::read(&path).expect("read");
    // Every byte of the file, changed: the decoder panics on some of the footer's.
    let mut decoder_failures = 0;
    for at in 0..good.len() {
        let mut bad = good.clone();
        bad[at] ^= 0x5a;
        std::fs::write(&path, &bad).expect("damage");
        match campaign::read_rows(&path, &c, Some(Shard::WHOLE), FileKind::Results) {
            Err(StoreError::Corrupt { why, .. }) if why.contains("decoder failed") => {
                decoder_failures += 1;
            }
            Err(StoreError::Corrupt { .. } | StoreError::Foreign { .. }) => {}
            Err(other) => panic!("byte {at}: {other}"),
            Ok((_, read)) => assert_eq!(read, rows, "byte {at}: damaged rows accepted"),
        }
    }
    assert!(decoder_failures > 0, "no change made the decoder panic");
    assert_eq!(SHOWN.load(Ordering::SeqCst), 0, "a panic message was shown");
}
