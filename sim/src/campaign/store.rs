//! Results on disk: Parquet files of rows (their bytes are `parquet_codec`'s),
//! written atomically and read back with every check that lets a resumed campaign
//! trust them.
//!
//! A file carries, in its key-value metadata, the campaign's fingerprint, its run
//! count, the shard, what the file is (a part of a running campaign or the final
//! results), its row count and a hash of its rows. Reading checks all of them: a
//! truncated file fails at its footer, a damaged one at its pages or at the hash.

use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};

use super::batch::Batch;
use super::parquet_codec::{decode, encode};
use super::tags::{FileKind, FileTag, Shard, StoreError, corrupt};

/// Writes `rows` to `path` atomically: to a temporary file in the same directory,
/// flushed to disk, then renamed over `path`.
pub fn write_rows<B: Batch>(
    path: &Path,
    batch: &B,
    tag: &FileTag,
    rows: &[B::Row],
) -> Result<(), StoreError> {
    let bytes = encode(batch, tag, rows).map_err(|e| {
        io(path)(std::io::Error::other(format!(
            "cannot encode the results: {e}"
        )))
    })?;
    write_atomically(path, &bytes)
}

/// Writes `bytes` to `path` atomically: to `path` + `.tmp`, flushed to disk, renamed
/// over `path`, and the directory synced.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), StoreError> {
    let io = io(path);
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = PathBuf::from(tmp);
    let mut f = File::create(&tmp).map_err(io)?;
    f.write_all(bytes).map_err(io)?;
    f.sync_all().map_err(io)?;
    drop(f);
    std::fs::rename(&tmp, path).map_err(io)?;
    // Make the rename itself durable.
    if let Some(dir) = path.parent() {
        sync_dir(dir);
    }
    Ok(())
}

/// An I/O error at `path`.
pub(crate) fn io(path: &Path) -> impl Fn(std::io::Error) -> StoreError + Copy + '_ {
    move |error| StoreError::Io {
        path: path.to_owned(),
        error,
    }
}

/// Creates the results directory `out` (and its parents), refusing a path that
/// names a file or a dangling link (which `create_dir_all` would report only as
/// "File exists").
pub(crate) fn make_out_dir(out: &Path) -> Result<(), StoreError> {
    if let Ok(meta) = std::fs::symlink_metadata(out)
        && !std::fs::metadata(out).is_ok_and(|m| m.is_dir())
    {
        let what = if meta.file_type().is_symlink() {
            "a link to nothing, or to something other than a folder"
        } else {
            "a file"
        };
        return Err(StoreError::NotADirectory {
            path: out.to_owned(),
            what,
        });
    }
    std::fs::create_dir_all(out).map_err(io(out))
}

/// Makes a directory's entries durable (best effort: not every platform allows it).
pub(crate) fn sync_dir(dir: &Path) {
    if let Ok(d) = File::open(dir) {
        let _ = d.sync_all();
    }
}

/// Reads a file Tether wrote, checks it against the batch, the `expected` shard
/// (if given) and its kind (`part` or `results`), and returns its tag and rows.
///
/// The bytes before the footer are checked against their hash before any page is
/// decoded; should the Parquet decoder still panic on damaged input (a damaged
/// footer can make it), the panic is reported as a corrupt file, and prints nothing.
pub fn read_rows<B: Batch>(
    path: &Path,
    batch: &B,
    expected: Option<Shard>,
    kind: FileKind,
) -> Result<(FileTag, Vec<B::Row>), StoreError> {
    let bytes = std::fs::read(path).map_err(io(path))?;
    let decoded = quietly(|| decode(path, bytes, batch, expected));
    if let Ok(Ok((tag, _))) = &decoded
        && tag.kind != kind
    {
        return Err(corrupt(
            path,
            format!(
                "a `{}` file where a `{}` file belongs",
                tag.kind.name(),
                kind.name()
            ),
        ));
    }
    decoded.unwrap_or_else(|_| Err(corrupt(path, "the Parquet decoder failed on it")))
}

thread_local! {
    /// Whether a panic on this thread is caught and reported by [`quietly`].
    static QUIET: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// Runs `f`, catching a panic, which then prints nothing: the caller reports it (a
/// damaged file that the Parquet decoder chokes on is an error to report, not a
/// crash to show). The process's panic hook is wrapped once, to stay silent while
/// this thread is in here and to do what it did before everywhere else.
fn quietly<R>(f: impl FnOnce() -> R) -> std::thread::Result<R> {
    static WRAP: std::sync::Once = std::sync::Once::new();
    WRAP.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if !QUIET.with(std::cell::Cell::get) {
                previous(info);
            }
        }));
    });
    let was = QUIET.with(|q| q.replace(true));
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(f));
    QUIET.with(|q| q.set(was));
    result
}
