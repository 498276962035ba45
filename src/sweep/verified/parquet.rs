//! Parquet next to CSV: a finished sweep whose `OUT` ends in `.parquet` is the same rows as
//! its CSV twin, in typed Arrow columns (same names, units and order; ∞ and NaN as IEEE
//! values, which Parquet holds natively).
//!
//! The CSV stays the canonical form every guarantee is built on: a sweep streams CSV to
//! `OUT.partial` (resumable, hashed), and only [`encode_file`] at the finish turns it into
//! Parquet. The summary keeps the rows, bytes and hash of the canonical CSV and adds a
//! [`FileRecord`] of the Parquet file itself, so `check_out` recognises the file raps
//! wrote, and a merge proves a Parquet shard by decoding it ([`decode_file`]) back to CSV
//! text whose size and hash must be what the summary recorded. Numbers are decoded with the
//! CSV's own formatting ([`crate::sweep::csv::number`]), which round-trips every float64, so
//! a decoded shard is byte-identical to the CSV it was encoded from, and a merged Parquet
//! file equals the one a single run writes.

use super::files::hex;
use crate::fsio::FsError;
use crate::sweep::SweepError;
use arrow_array::builder::{
    BooleanBuilder, Float64Builder, StringBuilder, UInt32Builder, UInt64Builder,
};
use arrow_array::{Array, ArrayRef, RecordBatch};
use arrow_schema::{DataType, Field, Schema, SchemaRef};
use parquet::arrow::ArrowWriter;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use parquet::basic::Compression;
use parquet::file::properties::WriterProperties;
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::sync::Arc;

type Result<T, E = SweepError> = std::result::Result<T, E>;

/// Rows per Parquet row group (fixed, so the same rows always give the same file).
pub const ROW_GROUP: usize = 65536;

/// The type of one column, as the CSV text writes it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// A whole number ≥ 0 (indices).
    U64,
    /// A count or bit mask (`banks`, `flags`).
    U32,
    /// Text (names).
    Str,
    /// `0`/`1` in the CSV, a boolean in Parquet (`feasible`).
    Bool,
    /// A float64 in shortest round-trip form, or `inf`, `-inf`, `nan`.
    F64,
}

impl Kind {
    fn data_type(self) -> DataType {
        match self {
            Kind::U64 => DataType::UInt64,
            Kind::U32 => DataType::UInt32,
            Kind::Str => DataType::Utf8,
            Kind::Bool => DataType::Boolean,
            Kind::F64 => DataType::Float64,
        }
    }
}

/// A sweep's columns and their kinds.
#[derive(Debug, Clone, Copy)]
pub struct Table<'a> {
    pub columns: &'a [&'a str],
    pub kinds: &'a [Kind],
}

impl Table<'_> {
    /// The Arrow schema of its rows.
    pub fn schema(&self) -> SchemaRef {
        schema(self.columns, self.kinds)
    }
}

/// The Arrow schema of a table of `columns` with `kinds` (no column is nullable).
pub fn schema(columns: &[&str], kinds: &[Kind]) -> SchemaRef {
    Arc::new(Schema::new(
        columns
            .iter()
            .zip(kinds)
            .map(|(c, k)| Field::new(*c, k.data_type(), false))
            .collect::<Vec<_>>(),
    ))
}

/// Which encoding a sweep's finished file has.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Encoding {
    #[default]
    Csv,
    Parquet,
}

impl Encoding {
    /// Parquet when `out` ends in `.parquet` (any case), else CSV.
    pub fn of(out: &Path) -> Encoding {
        match out.extension().and_then(|e| e.to_str()) {
            Some(e) if e.eq_ignore_ascii_case("parquet") => Encoding::Parquet,
            _ => Encoding::Csv,
        }
    }
}

/// The finished file itself when it is not the canonical CSV: its format, size and blake3
/// hash (hex).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct FileRecord {
    pub format: String,
    pub bytes: u64,
    pub hash: String,
}

/// One column being filled.
enum Builder {
    U64(UInt64Builder),
    U32(UInt32Builder),
    Str(StringBuilder),
    Bool(BooleanBuilder),
    F64(Float64Builder),
}

/// Typed columns filled from CSV text fields, row by row.
pub struct Columns {
    schema: SchemaRef,
    kinds: Vec<Kind>,
    builders: Vec<Builder>,
    rows: usize,
}

impl Columns {
    pub fn new(columns: &[&str], kinds: &[Kind]) -> Columns {
        let mut c = Columns {
            schema: schema(columns, kinds),
            kinds: kinds.to_vec(),
            builders: Vec::new(),
            rows: 0,
        };
        c.reset();
        c
    }

    fn reset(&mut self) {
        self.builders = self
            .kinds
            .iter()
            .map(|k| match k {
                Kind::U64 => Builder::U64(UInt64Builder::new()),
                Kind::U32 => Builder::U32(UInt32Builder::new()),
                Kind::Str => Builder::Str(StringBuilder::new()),
                Kind::Bool => Builder::Bool(BooleanBuilder::new()),
                Kind::F64 => Builder::F64(Float64Builder::new()),
            })
            .collect();
        self.rows = 0;
    }

    /// Rows pushed since the last batch.
    pub fn len(&self) -> usize {
        self.rows
    }

    pub fn is_empty(&self) -> bool {
        self.rows == 0
    }

    /// Appends one row of CSV text fields; the error names the column and the text.
    pub fn push_text(&mut self, rec: &::csv::StringRecord) -> std::result::Result<(), String> {
        if rec.len() != self.builders.len() {
            return Err(format!(
                "expected {} fields, found {}",
                self.builders.len(),
                rec.len()
            ));
        }
        for (i, (b, f)) in self.builders.iter_mut().zip(rec.iter()).enumerate() {
            let bad = || format!("field `{}`: cannot read `{f}`", self.schema.field(i).name());
            match b {
                Builder::U64(b) => b.append_value(f.parse().map_err(|_| bad())?),
                Builder::U32(b) => b.append_value(f.parse().map_err(|_| bad())?),
                Builder::Str(b) => b.append_value(f),
                Builder::Bool(b) => b.append_value(match f {
                    "0" => false,
                    "1" => true,
                    _ => return Err(bad()),
                }),
                Builder::F64(b) => b.append_value(f.parse().map_err(|_| bad())?),
            }
        }
        self.rows += 1;
        Ok(())
    }

    /// The rows pushed so far as a record batch (the columns start empty again).
    pub fn batch(&mut self) -> RecordBatch {
        let arrays: Vec<ArrayRef> = self
            .builders
            .iter_mut()
            .map(|b| -> ArrayRef {
                match b {
                    Builder::U64(b) => Arc::new(b.finish()),
                    Builder::U32(b) => Arc::new(b.finish()),
                    Builder::Str(b) => Arc::new(b.finish()),
                    Builder::Bool(b) => Arc::new(b.finish()),
                    Builder::F64(b) => Arc::new(b.finish()),
                }
            })
            .collect();
        self.rows = 0;
        RecordBatch::try_new(self.schema.clone(), arrays).expect("columns match the schema")
    }
}

/// The writer settings of every Parquet file raps writes (snappy, fixed row groups).
pub fn writer_properties() -> WriterProperties {
    WriterProperties::builder()
        .set_compression(Compression::SNAPPY)
        .set_max_row_group_row_count(Some(ROW_GROUP))
        .build()
}

/// Encodes the CSV file `csv` (header and rows of `columns`) as Parquet into `dest`;
/// returns the Parquet file's record. `dest` is written in place: give it a temporary name.
pub fn encode_file(csv: &Path, dest: &Path, table: Table<'_>) -> Result<FileRecord> {
    let (columns, kinds) = (table.columns, table.kinds);
    let f = std::fs::File::open(csv).map_err(|e| FsError::new("opening", csv, e))?;
    let mut r = ::csv::ReaderBuilder::new()
        .has_headers(true)
        .from_reader(std::io::BufReader::with_capacity(1 << 20, f));
    let header = r
        .headers()
        .map_err(|e| SweepError::data(csv, format!("not a sweep CSV: {e}")))?
        .clone();
    if !header.iter().eq(columns.iter().copied()) {
        return Err(SweepError::data(csv, "expected the sweep CSV header"));
    }
    let out = std::fs::File::create(dest).map_err(|e| FsError::new("creating", dest, e))?;
    let pq = |e: parquet::errors::ParquetError| {
        SweepError::from(FsError::new(
            "writing Parquet to",
            dest,
            std::io::Error::other(e),
        ))
    };
    let mut cols = Columns::new(columns, kinds);
    let mut w =
        ArrowWriter::try_new(out, cols.schema.clone(), Some(writer_properties())).map_err(pq)?;
    let mut rec = ::csv::StringRecord::new();
    loop {
        let more = r
            .read_record(&mut rec)
            .map_err(|e| SweepError::data(csv, format!("not a sweep CSV row: {e}")))?;
        if more {
            let line = rec.position().map(|p| p.line()).unwrap_or(0);
            cols.push_text(&rec)
                .map_err(|e| SweepError::data(format!("{}:{line}", csv.display()), e))?;
        }
        if cols.len() == ROW_GROUP || (!more && !cols.is_empty()) {
            w.write(&cols.batch()).map_err(pq)?;
        }
        if !more {
            break;
        }
    }
    let file = w.into_inner().map_err(pq)?;
    file.sync_all()
        .map_err(|e| FsError::new("syncing", dest, e))?;
    let (h, bytes) = super::hash_file(dest, None)?;
    Ok(FileRecord {
        format: "parquet".into(),
        bytes,
        hash: hex(&h),
    })
}

/// Reads a Parquet file raps wrote back as the canonical CSV text (header included), after
/// checking the file is the one `record` describes and has exactly `columns` of `kinds`.
pub fn decode_file(path: &Path, record: &FileRecord, table: Table<'_>) -> Result<Vec<u8>> {
    let (columns, kinds) = (table.columns, table.kinds);
    let (h, bytes) = super::hash_file(path, None)?;
    if bytes != record.bytes || hex(&h) != record.hash {
        return Err(SweepError::data(
            path,
            format!(
                "does not match the size and hash of the Parquet file in its summary ({bytes} bytes read, {} recorded): it was edited since raps wrote it",
                record.bytes
            ),
        ));
    }
    let f = std::fs::File::open(path).map_err(|e| FsError::new("opening", path, e))?;
    let bad = |e: String| SweepError::data(path, format!("not a sweep Parquet file: {e}"));
    let reader = ParquetRecordBatchReaderBuilder::try_new(f)
        .map_err(|e| bad(e.to_string()))?
        .build()
        .map_err(|e| bad(e.to_string()))?;
    let want = schema(columns, kinds);
    let mut w = crate::sweep::csv::writer(Vec::new());
    let w_err = |e: ::csv::Error| bad(e.to_string());
    w.write_record(columns).map_err(w_err)?;
    for batch in reader {
        let batch = batch.map_err(|e| bad(e.to_string()))?;
        if batch.schema().fields() != want.fields() {
            return Err(bad("its columns are not the sweep's".into()));
        }
        write_csv_rows(&batch, &mut w).map_err(w_err)?;
    }
    w.into_inner().map_err(|e| bad(e.to_string()))
}

/// Writes the rows of `batch` as the CSV writes them.
fn write_csv_rows<W: std::io::Write>(
    batch: &RecordBatch,
    w: &mut ::csv::Writer<W>,
) -> ::csv::Result<()> {
    use arrow_array::cast::AsArray;
    use arrow_array::types::{Float64Type, UInt32Type, UInt64Type};
    let cols = batch.columns();
    let mut fields: Vec<String> = vec![String::new(); cols.len()];
    for row in 0..batch.num_rows() {
        for (slot, c) in fields.iter_mut().zip(cols) {
            *slot = match c.data_type() {
                DataType::UInt64 => c.as_primitive::<UInt64Type>().value(row).to_string(),
                DataType::UInt32 => c.as_primitive::<UInt32Type>().value(row).to_string(),
                DataType::Utf8 => c.as_string::<i32>().value(row).to_string(),
                DataType::Boolean => (c.as_boolean().value(row) as u8).to_string(),
                DataType::Float64 => {
                    crate::sweep::csv::number(c.as_primitive::<Float64Type>().value(row))
                }
                _ => unreachable!("the schema was checked"),
            };
            debug_assert!(!c.is_null(row));
        }
        w.write_record(&fields)?;
    }
    Ok(())
}
