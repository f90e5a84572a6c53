//! Results on disk: Parquet files of rows, written atomically and read back with
//! every check that lets a resumed campaign trust them.
//!
//! A file carries, in its key-value metadata, the campaign's fingerprint, its run
//! count, the shard, what the file is (a part of a running campaign or the final
//! results), its row count and a hash of its rows. Reading checks all of them: a
//! truncated file fails at its footer, a damaged one at its pages or at the hash.

use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use parquet::basic::{Compression, IntType, LogicalType, Repetition, Type as Physical};
use parquet::data_type::{BoolType, ByteArray, ByteArrayType, DoubleType, Int64Type};
use parquet::file::metadata::KeyValue;
use parquet::file::properties::{EnabledStatistics, WriterProperties};
use parquet::file::reader::{FileReader, SerializedFileReader};
use parquet::file::writer::SerializedFileWriter;
use parquet::record::Field;
use parquet::schema::types::Type;

use super::columns::{Cell, Column, Kind};
use super::row::RunRow;
use super::spec::{Campaign, Fnv1a};

/// What a results file is.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FileTag {
    /// The campaign's fingerprint.
    pub fingerprint: String,
    /// The campaign's run count.
    pub runs: u64,
    /// The shard, `K/N` (1-based).
    pub shard: Shard,
    /// What the file is.
    pub kind: FileKind,
}

/// What a results file is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FileKind {
    /// Rows of a running campaign (`parts/part-NNNNNN.parquet`).
    Part,
    /// Every row of a finished shard (`results.parquet`).
    Results,
}

impl FileKind {
    /// Its name in the file's metadata.
    pub fn name(self) -> &'static str {
        match self {
            Self::Part => "part",
            Self::Results => "results",
        }
    }
}

/// The K-th of N disjoint slices of a campaign: runs with index ≡ K − 1 (mod N).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// K, from 1.
    pub index: u64,
    /// N.
    pub count: u64,
}

impl Shard {
    /// The whole campaign.
    pub const WHOLE: Self = Self { index: 1, count: 1 };

    /// Parses `K/N`.
    pub fn parse(s: &str) -> Result<Self, String> {
        let (k, n) = s
            .split_once('/')
            .ok_or_else(|| format!("`{s}` is not K/N (e.g. 3/8)"))?;
        let k: u64 = k
            .trim()
            .parse()
            .map_err(|_| format!("`{k}` in `{s}` is not a whole number"))?;
        let n: u64 = n
            .trim()
            .parse()
            .map_err(|_| format!("`{n}` in `{s}` is not a whole number"))?;
        if n == 0 || k == 0 || k > n {
            return Err(format!(
                "`{s}`: shards are numbered 1 to N, with N ≥ 1 (a Kubernetes index i is shard i+1)"
            ));
        }
        Ok(Self { index: k, count: n })
    }

    /// Whether run `run` belongs to this shard.
    pub fn contains(&self, run: u64) -> bool {
        run % self.count == self.index - 1
    }

    /// How many of `runs` runs it holds.
    pub fn len(&self, runs: u64) -> u64 {
        let first = self.index - 1;
        if runs <= first {
            0
        } else {
            (runs - first).div_ceil(self.count)
        }
    }

    /// Whether it holds no run of `runs`.
    pub fn is_empty(&self, runs: u64) -> bool {
        self.len(runs) == 0
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// Why a results file cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    /// I/O.
    #[error("`{path}`: {error}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error: in the message, not `source()`, so that a printed chain
        /// shows it once.
        error: std::io::Error,
    },
    /// Not readable as what Tether writes.
    #[error(
        "`{path}` is corrupt or truncated ({why}); Tether never reuses it: delete it to re-run \
         its runs, or restore it from a copy"
    )]
    Corrupt {
        /// The file.
        path: PathBuf,
        /// What failed.
        why: String,
    },
    /// A part repeats runs of another (a copied part, say).
    #[error(
        "`{path}` repeats run {run} of `{earlier}`, a duplicate (a copied part?); delete the \
         copy to resume"
    )]
    Duplicate {
        /// The later part.
        path: PathBuf,
        /// The part that holds the run first.
        earlier: PathBuf,
        /// The repeated run.
        run: u64,
    },
    /// The results directory names something that is not a directory.
    #[error("`{path}` is not a directory ({what}): name a folder for --out")]
    NotADirectory {
        /// The path given.
        path: PathBuf,
        /// What it is instead.
        what: &'static str,
    },
    /// Another process is writing into the directory.
    #[error(
        "`{path}` is in use by another tether campaign or merge (it holds the lock `.lock`); \
         wait for it, or use another --out directory"
    )]
    Busy {
        /// The directory.
        path: PathBuf,
    },
    /// Readable, but of another campaign or shard.
    #[error("`{path}` belongs to {found}, not to {expected}; use another --out directory")]
    Foreign {
        /// The file.
        path: PathBuf,
        /// What it is.
        found: String,
        /// What was expected.
        expected: String,
    },
}

/// A hash of rows, over their cells' exact bits.
pub fn rows_hash(rows: &[RunRow]) -> u64 {
    let mut h = Fnv1a::new();
    let mut eat = |bytes: &[u8]| h.eat(bytes);
    for row in rows {
        for cell in row.cells() {
            match cell {
                Cell::Count(v) => {
                    eat(&[1, v.is_some() as u8]);
                    eat(&v.unwrap_or(0).to_le_bytes());
                }
                Cell::Real(v) => {
                    eat(&[2, v.is_some() as u8]);
                    eat(&v.unwrap_or(0.0).to_bits().to_le_bytes());
                }
                Cell::Flag(v) => eat(&[3, v.is_some() as u8, u8::from(v == Some(true))]),
                Cell::Text(v) => {
                    let s = v.as_deref().unwrap_or("");
                    eat(&[4, v.is_some() as u8]);
                    eat(&(s.len() as u64).to_le_bytes());
                    eat(s.as_bytes());
                }
            }
        }
    }
    h.finish()
}

fn schema(cols: &[Column]) -> parquet::errors::Result<Type> {
    let fields = cols
        .iter()
        .map(|c| {
            let (physical, logical) = match c.kind {
                Kind::Count => (
                    Physical::INT64,
                    Some(LogicalType::Integer(IntType {
                        bit_width: 64,
                        is_signed: false,
                    })),
                ),
                Kind::Real => (Physical::DOUBLE, None),
                Kind::Flag => (Physical::BOOLEAN, None),
                Kind::Text => (Physical::BYTE_ARRAY, Some(LogicalType::String)),
            };
            Type::primitive_type_builder(&c.name, physical)
                .with_repetition(if c.required {
                    Repetition::REQUIRED
                } else {
                    Repetition::OPTIONAL
                })
                .with_logical_type(logical)
                .build()
                .map(Arc::new)
        })
        .collect::<Result<Vec<_>, _>>()?;
    Type::group_type_builder("tether_run")
        .with_fields(fields)
        .build()
}

fn corrupt(path: &Path, why: impl std::fmt::Display) -> StoreError {
    StoreError::Corrupt {
        path: path.to_owned(),
        why: why.to_string(),
    }
}

/// Writes `rows` to `path` atomically: to a temporary file in the same directory,
/// flushed to disk, then renamed over `path`.
pub fn write_rows(
    path: &Path,
    campaign: &Campaign,
    tag: &FileTag,
    rows: &[RunRow],
) -> Result<(), StoreError> {
    let bytes = encode(campaign, tag, rows).map_err(|e| {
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

/// The Parquet bytes of `rows`.
pub fn encode(
    campaign: &Campaign,
    tag: &FileTag,
    rows: &[RunRow],
) -> parquet::errors::Result<Vec<u8>> {
    let cols = campaign.columns();
    let meta = vec![
        KeyValue::new("tether.fingerprint".into(), tag.fingerprint.clone()),
        KeyValue::new("tether.campaign".into(), campaign.name()),
        KeyValue::new("tether.runs".into(), tag.runs.to_string()),
        KeyValue::new("tether.shard".into(), tag.shard.to_string()),
        KeyValue::new("tether.kind".into(), tag.kind.name().to_owned()),
        KeyValue::new("tether.rows".into(), rows.len().to_string()),
        KeyValue::new(
            "tether.rows_hash".into(),
            format!("{:016x}", rows_hash(rows)),
        ),
    ];
    // No page indexes: close() then writes the footer alone after the data.
    let props = WriterProperties::builder()
        .set_compression(Compression::SNAPPY)
        .set_statistics_enabled(EnabledStatistics::Chunk)
        .set_offset_index_disabled(true)
        .set_created_by(format!("tether {}", env!("CARGO_PKG_VERSION")))
        .set_key_value_metadata(Some(meta))
        .build();
    let cells: Vec<Vec<Cell>> = rows.iter().map(RunRow::cells).collect();
    let mut out = Vec::new();
    let mut writer =
        SerializedFileWriter::new(&mut out, Arc::new(schema(&cols)?), Arc::new(props))?;
    // Row groups of at most 65,536 rows keep memory bounded for big campaigns.
    for chunk in cells.chunks(65_536) {
        let mut group = writer.next_row_group()?;
        let mut c = 0;
        while let Some(mut column) = group.next_column()? {
            let required = cols[c].required;
            let defs: Vec<i16> = chunk.iter().map(|r| i16::from(!is_null(&r[c]))).collect();
            let defs = (!required).then_some(defs.as_slice());
            // The non-null values of column c, as `f` reads them.
            fn present<T>(chunk: &[Vec<Cell>], c: usize, f: impl Fn(&Cell) -> Option<T>) -> Vec<T> {
                chunk.iter().filter_map(|r| f(&r[c])).collect()
            }
            match cols[c].kind {
                Kind::Count => {
                    // UINT_64 is stored as the same 64 bits.
                    let v = present(chunk, c, |x| match x {
                        Cell::Count(Some(x)) => Some(*x as i64),
                        _ => None,
                    });
                    column.typed::<Int64Type>().write_batch(&v, defs, None)?;
                }
                Kind::Real => {
                    let v = present(chunk, c, |x| match x {
                        Cell::Real(x) => *x,
                        _ => None,
                    });
                    column.typed::<DoubleType>().write_batch(&v, defs, None)?;
                }
                Kind::Flag => {
                    let v = present(chunk, c, |x| match x {
                        Cell::Flag(x) => *x,
                        _ => None,
                    });
                    column.typed::<BoolType>().write_batch(&v, defs, None)?;
                }
                Kind::Text => {
                    let v = present(chunk, c, |x| match x {
                        Cell::Text(Some(x)) => Some(ByteArray::from(x.as_str())),
                        _ => None,
                    });
                    column
                        .typed::<ByteArrayType>()
                        .write_batch(&v, defs, None)?;
                }
            }
            column.close()?;
            c += 1;
        }
        group.close()?;
    }
    // The hash of every byte before the footer, checked before any page is decoded.
    writer.flush()?;
    let data: &[u8] = writer.inner();
    let (data_len, data_hash) = (data.len(), Fnv1a::of(data));
    writer.append_key_value_metadata(KeyValue::new(
        "tether.data_hash".into(),
        format!("{data_len}:{data_hash:016x}"),
    ));
    writer.close()?;
    Ok(out)
}

/// Whether a file ends as a Parquet file does (its footer's length, then `PAR1`).
fn has_footer(bytes: &[u8]) -> bool {
    let n = bytes.len();
    n >= 12 && &bytes[n - 4..] == b"PAR1" && {
        let footer = u32::from_le_bytes([bytes[n - 8], bytes[n - 7], bytes[n - 6], bytes[n - 5]]);
        (footer as usize) + 12 <= n
    }
}

fn is_null(c: &Cell) -> bool {
    matches!(
        c,
        Cell::Count(None) | Cell::Real(None) | Cell::Flag(None) | Cell::Text(None)
    )
}

/// Reads a file Tether wrote, checks it against the campaign, the `expected` shard
/// (if given) and its kind (`part` or `results`), and returns its tag and rows.
///
/// The bytes before the footer are checked against their hash before any page is
/// decoded; should the Parquet decoder still panic on damaged input (a damaged
/// footer can make it), the panic is reported as a corrupt file, and prints nothing.
pub fn read_rows(
    path: &Path,
    campaign: &Campaign,
    expected: Option<Shard>,
    kind: FileKind,
) -> Result<(FileTag, Vec<RunRow>), StoreError> {
    let bytes = std::fs::read(path).map_err(io(path))?;
    let decoded = quietly(|| decode(path, bytes, campaign, expected));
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

fn decode(
    path: &Path,
    bytes: Vec<u8>,
    campaign: &Campaign,
    expected: Option<Shard>,
) -> Result<(FileTag, Vec<RunRow>), StoreError> {
    if !has_footer(&bytes) {
        return Err(corrupt(path, "no Parquet footer: the file is cut short"));
    }
    let bytes = bytes::Bytes::from(bytes);
    let reader = SerializedFileReader::new(bytes.clone()).map_err(|e| corrupt(path, e))?;
    let meta = reader.metadata().file_metadata();
    let kv = |key: &str| -> Option<String> {
        meta.key_value_metadata()?
            .iter()
            .find(|k| k.key == key)
            .and_then(|k| k.value.clone())
    };
    let need = |key: &str| {
        kv(key).ok_or_else(|| corrupt(path, format!("no `{key}` metadata: not a Tether file")))
    };
    let fingerprint = need("tether.fingerprint")?;
    let runs: u64 = need("tether.runs")?
        .parse()
        .map_err(|_| corrupt(path, "bad `tether.runs`"))?;
    let shard = Shard::parse(&need("tether.shard")?).map_err(|e| corrupt(path, e))?;
    let kind = match need("tether.kind")?.as_str() {
        "part" => FileKind::Part,
        "results" => FileKind::Results,
        other => return Err(corrupt(path, format!("unknown kind `{other}`"))),
    };
    let count: usize = need("tether.rows")?
        .parse()
        .map_err(|_| corrupt(path, "bad `tether.rows`"))?;
    let hash = need("tether.rows_hash")?;
    let data_hash = need("tether.data_hash")?;
    let data_ok = data_hash
        .split_once(':')
        .and_then(|(len, _)| len.parse::<usize>().ok())
        .and_then(|len| bytes.get(..len))
        .is_some_and(|data| data_hash.ends_with(&format!(":{:016x}", Fnv1a::of(data))));
    if !data_ok {
        return Err(corrupt(path, "its bytes do not match their hash"));
    }
    if fingerprint != campaign.fingerprint() || runs != campaign.runs() {
        return Err(StoreError::Foreign {
            path: path.to_owned(),
            found: format!("a campaign of fingerprint {fingerprint} ({runs} runs)"),
            expected: format!(
                "`{}` (fingerprint {}, {} runs): the campaign file or its scenario changed",
                campaign.name(),
                campaign.fingerprint(),
                campaign.runs()
            ),
        });
    }
    if let Some(expected) = expected.filter(|&e| e != shard) {
        return Err(StoreError::Foreign {
            path: path.to_owned(),
            found: format!("shard {shard}"),
            expected: format!("shard {expected}"),
        });
    }
    let cols = campaign.columns();
    let names: Vec<&str> = meta
        .schema_descr()
        .columns()
        .iter()
        .map(|c| c.name())
        .collect();
    let want: Vec<&str> = cols.iter().map(|c| c.name.as_str()).collect();
    if names != want {
        return Err(corrupt(path, "its columns are not the campaign's"));
    }
    // The count is checked below; it only sizes the first allocation.
    let mut rows = Vec::with_capacity(count.min(1 << 16));
    let iter = reader.get_row_iter(None).map_err(|e| corrupt(path, e))?;
    for row in iter {
        let row = row.map_err(|e| corrupt(path, e))?;
        let cells = row
            .get_column_iter()
            .zip(&cols)
            .map(|((_, field), col)| cell(field, col.kind))
            .collect::<Option<Vec<_>>>()
            .ok_or_else(|| corrupt(path, "a value has the wrong type"))?;
        let row = RunRow::from_cells(cells, campaign.fields().len())
            .ok_or_else(|| corrupt(path, "a row does not fit the columns"))?;
        rows.push(row);
    }
    if rows.len() != count {
        return Err(corrupt(
            path,
            format!("{} rows, its metadata says {count}", rows.len()),
        ));
    }
    if format!("{:016x}", rows_hash(&rows)) != hash {
        return Err(corrupt(path, "its rows do not match their hash"));
    }
    if let Some(r) = rows
        .iter()
        .find(|r| r.run >= runs || !shard.contains(r.run))
    {
        return Err(corrupt(
            path,
            format!("run {} is not in shard {shard}", r.run),
        ));
    }
    Ok((
        FileTag {
            fingerprint,
            runs,
            shard,
            kind,
        },
        rows,
    ))
}

fn cell(field: &Field, kind: Kind) -> Option<Cell> {
    Some(match (kind, field) {
        (Kind::Count, Field::Null) => Cell::Count(None),
        (Kind::Count, Field::ULong(x)) => Cell::Count(Some(*x)),
        (Kind::Count, Field::Long(x)) => Cell::Count(Some(*x as u64)),
        (Kind::Real, Field::Null) => Cell::Real(None),
        (Kind::Real, Field::Double(x)) => Cell::Real(Some(*x)),
        (Kind::Flag, Field::Null) => Cell::Flag(None),
        (Kind::Flag, Field::Bool(x)) => Cell::Flag(Some(*x)),
        (Kind::Text, Field::Null) => Cell::Text(None),
        (Kind::Text, Field::Str(x)) => Cell::Text(Some(x.clone())),
        _ => return None,
    })
}
