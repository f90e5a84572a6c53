//! The bytes of a results file: rows as Parquet columns, with the metadata that
//! identifies the file ([`FileTag`]) and a hash of the rows, and their decoding
//! with every check (footer, metadata, hash, cells). Files on disk are `store`'s.

use std::path::Path;
use std::sync::Arc;

use parquet::basic::{Compression, IntType, LogicalType, Repetition, Type as Physical};
use parquet::data_type::{BoolType, ByteArray, ByteArrayType, DoubleType, Int64Type};
use parquet::file::metadata::KeyValue;
use parquet::file::properties::{EnabledStatistics, WriterProperties};
use parquet::file::reader::{FileReader, SerializedFileReader};
use parquet::file::writer::SerializedFileWriter;
use parquet::record::Field;
use parquet::schema::types::Type;

use super::batch::{Batch, BatchRow};
use super::columns::{Cell, Column, Kind};
use super::spec::Fnv1a;
use super::tags::{FileKind, FileTag, Shard, StoreError, corrupt};

/// A hash of rows, over their cells' exact bits.
fn rows_hash<R: BatchRow>(rows: &[R]) -> u64 {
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
/// The Parquet bytes of `rows`.
pub(super) fn encode<B: Batch>(
    batch: &B,
    tag: &FileTag,
    rows: &[B::Row],
) -> parquet::errors::Result<Vec<u8>> {
    let cols = batch.columns();
    let meta = vec![
        KeyValue::new("tether.fingerprint".into(), tag.fingerprint.clone()),
        KeyValue::new("tether.campaign".into(), batch.name()),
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
    let cells: Vec<Vec<Cell>> = rows.iter().map(BatchRow::cells).collect();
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

pub(super) fn decode<B: Batch>(
    path: &Path,
    bytes: Vec<u8>,
    batch: &B,
    expected: Option<Shard>,
) -> Result<(FileTag, Vec<B::Row>), StoreError> {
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
    if fingerprint != batch.fingerprint() || runs != batch.runs() {
        let name = kv("tether.campaign").unwrap_or_default();
        return Err(StoreError::Foreign {
            path: path.to_owned(),
            found: format!("`{name}` of fingerprint {fingerprint} ({runs} runs)"),
            expected: format!(
                "`{}` (fingerprint {}, {} runs): its file, its scenario, its settings or \
                 Tether's version changed",
                batch.name(),
                batch.fingerprint(),
                batch.runs()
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
    let cols = batch.columns();
    let names: Vec<&str> = meta
        .schema_descr()
        .columns()
        .iter()
        .map(|c| c.name())
        .collect();
    let want: Vec<&str> = cols.iter().map(|c| c.name.as_str()).collect();
    if names != want {
        return Err(corrupt(
            path,
            "its columns are not this Tether's (written by another version?)",
        ));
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
        let row = batch
            .row_from_cells(cells)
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
        .find(|r| r.index() >= runs || !shard.contains(r.index()))
    {
        return Err(corrupt(
            path,
            format!("run {} is not in shard {shard}", r.index()),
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
