//! The transcripts of the README and of the book, against what `tether` prints.

use crate::common::*;

#[test]
fn the_readme_transcripts_are_what_tether_prints() {
    let transcripts = readme_transcripts();
    assert!(transcripts.len() >= 8, "found {}", transcripts.len());
    for file in ["README.md", "docs/src/design.md", "docs/src/simulation.md"] {
        assert!(
            transcripts.iter().any(|(f, _, _)| f == file),
            "no transcript in {file}"
        );
    }
    // TETHER_BLESS=1 writes what `tether` prints into the files instead (review
    // the diff: every number that moved should have a reason).
    let bless = std::env::var_os("TETHER_BLESS").is_some();
    for (file, command, expected) in transcripts {
        let out = tether()
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .args(command.split_whitespace())
            .output()
            .expect("runs");
        assert!(
            out.stderr.is_empty(),
            "`{command}` ({file}) wrote to stderr"
        );
        // An answer (0 certified or passed, 1 not), never an error.
        assert!(
            matches!(out.status.code(), Some(0 | 1)),
            "`{command}` ({file}): {:?}",
            out.status
        );
        if bless {
            let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(&file);
            let text = std::fs::read_to_string(&path).expect("readable");
            let (old, new) = (
                format!("$ tether {command}\n{expected}```"),
                format!(
                    "$ tether {command}\n{}```",
                    String::from_utf8_lossy(&out.stdout)
                ),
            );
            assert!(text.contains(&old), "{file}: `{command}` not found");
            std::fs::write(&path, text.replacen(&old, &new, 1)).expect("writable");
            continue;
        }
        assert_eq!(
            String::from_utf8_lossy(&out.stdout),
            expected,
            "{file}'s transcript of `tether {command}` is stale: paste the new output"
        );
    }
}
