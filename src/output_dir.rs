//! An output directory written whole or not at all: every file goes to a staging
//! folder beside the target (same parent, so the same file system), and only
//! once all of them are written do they move into place, by renames, which need
//! no space. A write that fails (a full disk, a recording that cannot be made)
//! leaves the target as it was: no half report beside an old certificate.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};

/// The staging folder of `out`: `.NAME.partial` beside it. A folder left there by
/// an interrupted run is removed before the next one writes.
fn staging(out: &Path) -> PathBuf {
    let name = out
        .file_name()
        .map_or_else(|| "out".into(), |n| n.to_string_lossy().into_owned());
    out.with_file_name(format!(".{name}.partial"))
}

fn remove(path: &Path) -> std::io::Result<()> {
    if path.is_dir() && !path.is_symlink() {
        std::fs::remove_dir_all(path)
    } else {
        std::fs::remove_file(path)
    }
}

/// Refuses an `out` that exists and is not a folder (checked before any work).
pub fn check_target(out: &Path) -> Result<()> {
    if out.exists() && !out.is_dir() {
        anyhow::bail!(
            "`{}` is not a folder: choose another --out, or remove it",
            out.display()
        );
    }
    Ok(())
}

/// Runs `write` on a fresh staging folder, then moves each of `entries` (names
/// `write` created in it, in that order: put the one that vouches for the others
/// last) into `out`, replacing what was there under those names; anything else in
/// `out` is kept. If `write` fails, the staging folder is removed and `out` is not
/// touched.
pub fn write_whole<T>(
    out: &Path,
    entries: &[&str],
    write: impl FnOnce(&Path) -> Result<T>,
) -> Result<T> {
    check_target(out)?;
    let stage = staging(out);
    if stage.exists() {
        remove(&stage).with_context(|| {
            format!(
                "cannot remove `{}`, left by an interrupted run: remove it by hand",
                stage.display()
            )
        })?;
    }
    std::fs::create_dir_all(&stage)
        .with_context(|| format!("cannot create `{}`", stage.display()))?;
    let written = match write(&stage) {
        Ok(v) => v,
        Err(e) => {
            // The error is the answer; a staging folder that cannot be removed is
            // removed by the next run.
            let _ = remove(&stage);
            return Err(e.context(format!(
                "nothing was written to `{}` (it is as it was)",
                out.display()
            )));
        }
    };
    if !out.exists() {
        std::fs::rename(&stage, out)
            .with_context(|| format!("cannot move `{}` to `{}`", stage.display(), out.display()))?;
        return Ok(written);
    }
    for name in entries {
        let (from, to) = (stage.join(name), out.join(name));
        if !from.exists() {
            continue;
        }
        if to.exists() || to.is_symlink() {
            remove(&to).with_context(|| format!("cannot replace `{}`", to.display()))?;
        }
        std::fs::rename(&from, &to).with_context(|| {
            format!(
                "cannot move `{}` to `{}` (the rest of the output is in `{}`)",
                from.display(),
                to.display(),
                stage.display()
            )
        })?;
    }
    remove(&stage).with_context(|| format!("cannot remove `{}`", stage.display()))?;
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn files(dir: &Path) -> Vec<(String, String)> {
        let mut out: Vec<(String, String)> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| {
                let e = e.unwrap();
                let text = std::fs::read_to_string(e.path()).unwrap_or_else(|_| "<dir>".into());
                (e.file_name().to_string_lossy().into_owned(), text)
            })
            .collect();
        out.sort();
        out
    }

    #[test]
    fn a_write_that_fails_halfway_leaves_the_old_output_and_no_staging_folder() {
        let tmp = tempfile::tempdir().unwrap();
        let out = tmp.path().join("certified");
        std::fs::create_dir(&out).unwrap();
        std::fs::write(out.join("report.md"), "old report").unwrap();
        std::fs::write(out.join("certificate.json"), "old certificate").unwrap();
        std::fs::write(out.join("notes.txt"), "the user's").unwrap();
        let before = files(&out);
        let e = write_whole(
            &out,
            &["report.md", "certificate.json"],
            |stage| -> Result<()> {
                std::fs::write(stage.join("report.md"), "new report")?;
                anyhow::bail!("No space left on device")
            },
        )
        .unwrap_err();
        assert!(format!("{e:#}").contains("No space left"), "{e:#}");
        assert!(format!("{e:#}").contains("nothing was written"), "{e:#}");
        assert_eq!(files(&out), before);
        assert!(!staging(&out).exists());
    }

    #[test]
    fn a_write_that_succeeds_replaces_its_entries_and_keeps_the_rest() {
        let tmp = tempfile::tempdir().unwrap();
        let out = tmp.path().join("certified");
        std::fs::create_dir_all(out.join("traces")).unwrap();
        std::fs::write(out.join("traces/old.rrd"), "old").unwrap();
        std::fs::write(out.join("report.md"), "old report").unwrap();
        std::fs::write(out.join("notes.txt"), "the user's").unwrap();
        write_whole(&out, &["traces", "report.md"], |stage| {
            std::fs::create_dir(stage.join("traces"))?;
            std::fs::write(stage.join("traces/new.rrd"), "new")?;
            std::fs::write(stage.join("report.md"), "new report")?;
            Ok(())
        })
        .unwrap();
        assert_eq!(
            files(&out),
            [
                ("notes.txt".to_owned(), "the user's".to_owned()),
                ("report.md".to_owned(), "new report".to_owned()),
                ("traces".to_owned(), "<dir>".to_owned()),
            ]
        );
        assert_eq!(
            files(&out.join("traces")),
            [("new.rrd".into(), "new".into())]
        );
        assert!(!staging(&out).exists());
    }

    #[test]
    fn a_new_output_is_the_staging_folder_renamed_and_a_stale_one_is_cleared() {
        let tmp = tempfile::tempdir().unwrap();
        let out = tmp.path().join("fresh");
        std::fs::create_dir(staging(&out)).unwrap();
        std::fs::write(staging(&out).join("stale.md"), "left by a kill").unwrap();
        write_whole(&out, &["report.md"], |stage| {
            std::fs::write(stage.join("report.md"), "r")?;
            Ok(())
        })
        .unwrap();
        assert_eq!(files(&out), [("report.md".into(), "r".into())]);
        assert!(!staging(&out).exists());
    }
}
