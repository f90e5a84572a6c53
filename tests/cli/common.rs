//! What the command tests share: the binary, JSON output, campaign helpers.

use assert_cmd::Command;
use serde_json::Value;

pub(crate) fn tether() -> Command {
    Command::cargo_bin("tether").expect("the binary is built")
}

pub(crate) fn json(args: &[&str]) -> (i32, Value) {
    let out = tether().args(args).arg("--json").output().unwrap();
    let code = out.status.code().unwrap();
    let value = serde_json::from_slice(&out.stdout)
        .unwrap_or_else(|e| panic!("not JSON ({e}): {}", String::from_utf8_lossy(&out.stdout)));
    (code, value)
}

/// The duration of the swap runs in the interruption tests. The campaigns they
/// interrupt hold after a few runs (`--hold-after`) until the signal comes, so the
/// signal lands while they run however fast the machine is.
pub(crate) const INTERRUPTIBLE: f64 = 6.0;

/// A campaign of `replicates` jittered Sec. VI swaps, in a temporary directory.
pub(crate) fn swap_campaign(
    dir: &std::path::Path,
    replicates: u32,
    duration: f64,
) -> std::path::PathBuf {
    let scenario = std::fs::canonicalize("scenarios/paper-swap.toml").expect("shipped");
    let path = dir.join("campaign.toml");
    std::fs::write(
        &path,
        format!(
            "scenario = {:?}\nseed = 11\nreplicates = {replicates}\n\
             [[vary]]\nfield = \"perturb.start_jitter\"\nvalues = [0.02]\n\
             [[vary]]\nfield = \"duration\"\nvalues = [{duration:?}]\n",
            scenario.display().to_string()
        ),
    )
    .expect("write");
    path
}

/// How many finished parts (not temporary files) a results directory holds.
pub(crate) fn finished_parts(out: &std::path::Path) -> usize {
    std::fs::read_dir(out.join("parts")).map_or(0, |d| {
        d.filter(|e| {
            e.as_ref()
                .is_ok_and(|e| e.path().extension().is_some_and(|x| x == "parquet"))
        })
        .count()
    })
}

/// Starts `tether campaign` on one thread and returns once it has a finished part
/// on disk (and is not done).
pub(crate) fn spawn_until_a_part(
    campaign: &std::path::Path,
    out: &std::path::Path,
    stderr: std::process::Stdio,
) -> std::process::Child {
    let bin = assert_cmd::cargo::cargo_bin("tether");
    let child = std::process::Command::new(&bin)
        .args([
            "campaign",
            arg(campaign),
            "--out",
            arg(out),
            "--threads",
            "1",
            "--hold-after",
            "5",
        ])
        .stdout(std::process::Stdio::null())
        .stderr(stderr)
        .spawn()
        .expect("spawn");
    let started = std::time::Instant::now();
    while finished_parts(out) == 0 {
        assert!(
            !out.join("results.parquet").exists(),
            "the campaign finished before it could be interrupted: make it longer"
        );
        assert!(started.elapsed().as_secs() < 300, "no part written");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    child
}

pub(crate) fn arg(p: &std::path::Path) -> &str {
    p.to_str().expect("utf-8 path")
}

/// `tether campaign [SUB...] FILE --out DIR`.
pub(crate) fn campaign_cmd(
    sub: &[&str],
    campaign: &std::path::Path,
    out: &std::path::Path,
) -> Command {
    let mut cmd = tether();
    cmd.arg("campaign")
        .args(sub)
        .args([arg(campaign), "--out", arg(out)]);
    cmd
}

/// The transcripts (```console blocks starting `$ tether`) of the README and of
/// every chapter of the book, but for the benchmarks, whose numbers are timings:
/// (where, command, output). (Checked by `transcripts`, a module of the default
/// build only: the transcripts show the traces.)
#[cfg(feature = "rerun")]
pub(crate) fn readme_transcripts() -> Vec<(String, String, String)> {
    let root = env!("CARGO_MANIFEST_DIR");
    let mut files = vec![std::path::PathBuf::from(root).join("README.md")];
    let mut chapters: Vec<_> = std::fs::read_dir(std::path::Path::new(root).join("docs/src"))
        .expect("the book's sources")
        .map(|e| e.expect("an entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "md"))
        .collect();
    chapters.sort();
    files.extend(chapters);
    let mut out = Vec::new();
    for file in files {
        let text = std::fs::read_to_string(&file).expect("readable");
        let name = file
            .strip_prefix(root)
            .unwrap_or(&file)
            .display()
            .to_string();
        out.extend(text.split("```console\n").skip(1).filter_map(|block| {
            let block = block.split("```").next()?;
            let (command, output) = block.split_once('\n')?;
            let command = command.strip_prefix("$ tether ")?;
            (!command.starts_with("bench "))
                .then(|| (name.clone(), command.to_owned(), output.to_owned()))
        }));
    }
    out
}

/// κ, the barrier's least band as a fraction of r_p (the method chapter).
const LEAST_BAND: f64 = 1.0 / 1024.0;

/// Tether's least sensing radius, restated from the method chapter rather than
/// taken from the design crate: R must exceed (1 + κ)(r + 2ε) + 2ε, that is
/// r + 4ε plus the least band κ r_p (communicated virtual positions).
pub(crate) fn least_radius(r: f64, eps: f64) -> f64 {
    (1.0 + LEAST_BAND) * (r + 2.0 * eps) + 2.0 * eps
}

/// The largest ε that a sensing radius R admits under [`least_radius`]'s rule.
pub(crate) fn epsilon_budget(big_r: f64, r: f64) -> f64 {
    (big_r - (1.0 + LEAST_BAND) * r) / (2.0 * (1.0 + LEAST_BAND) + 2.0)
}
