//! Joining finished shards into one file: every shard's rows checked one by one by a
//! [`Rows`] checker while they are copied and hashed, every shard's rows, range, size and
//! hash compared with its summary ([`build_merged`]), and the result put in place only once
//! all of it passed ([`install`]).

use super::Result;
use super::files::{hex, summary_path};
use crate::fsio::{FsError, write_atomic};
use crate::sweep::SweepError;
use std::io::{BufWriter, Read, Write};
use std::path::{Path, PathBuf};

/// One shard to merge: its file and what its summary says.
pub struct Piece<'a> {
    pub path: &'a Path,
    pub start: u64,
    pub end: u64,
    pub rows: u64,
    pub bytes: u64,
    pub hash: &'a str,
    /// The Parquet file when the shard is one (its rows, bytes and hash are then those of
    /// the canonical CSV it decodes to).
    pub encoded: Option<&'a super::parquet::FileRecord>,
}

/// How the rows of a merge are checked.
pub trait Rows {
    /// The header's fields.
    fn columns(&self) -> &[&str];
    /// Each column's kind (how it is typed in Parquet).
    fn kinds(&self) -> &[super::parquet::Kind];
    /// Rows per index (the sweep: one per cycle).
    fn per_index(&self) -> u64;
    /// Checks record `rec`, the `k`-th row of its index (0-based); returns the index it
    /// holds, or what is wrong (with the field when one is to blame).
    fn check(&mut self, rec: &::csv::StringRecord, k: u64) -> std::result::Result<u64, RowProblem>;
}

/// What is wrong with one CSV row (the field and what was expected); the caller adds the
/// file and line.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct RowProblem(pub String);

impl From<String> for RowProblem {
    fn from(s: String) -> RowProblem {
        RowProblem(s)
    }
}

/// Hashes and counts what passes through.
struct Hashing<T> {
    inner: T,
    hasher: blake3::Hasher,
    bytes: u64,
}

impl<T> Hashing<T> {
    fn new(inner: T) -> Self {
        Hashing {
            inner,
            hasher: blake3::Hasher::new(),
            bytes: 0,
        }
    }
}

impl<R: Read> Read for Hashing<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let k = self.inner.read(buf)?;
        self.hasher.update(&buf[..k]);
        self.bytes += k as u64;
        Ok(k)
    }
}

impl<W: Write> Write for Hashing<W> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let k = self.inner.write(buf)?;
        self.hasher.update(&buf[..k]);
        self.bytes += k as u64;
        Ok(k)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.inner.flush()
    }
}

type Out = ::csv::Writer<Hashing<BufWriter<std::fs::File>>>;

/// Writes the merged CSV of `pieces` (sorted by start) to `tmp`, checking every row with
/// `rows`, that the pieces tile `0..total`, and each piece against its summary; returns the
/// merged file's hash and size. On error `tmp` is removed.
pub fn build_merged(
    pieces: &[Piece<'_>],
    total: u64,
    tmp: &Path,
    rows: &mut dyn Rows,
) -> Result<(String, u64)> {
    let built = write_merged(pieces, total, tmp, rows);
    if built.is_err() {
        let _ = std::fs::remove_file(tmp);
    }
    built
}

fn write_merged(
    pieces: &[Piece<'_>],
    total: u64,
    tmp: &Path,
    rows: &mut dyn Rows,
) -> Result<(String, u64)> {
    let file = std::fs::File::create(tmp).map_err(|e| FsError::new("creating", tmp, e))?;
    let mut w: Out =
        crate::sweep::csv::writer(Hashing::new(BufWriter::with_capacity(1 << 20, file)));
    let w_err = |e: ::csv::Error| SweepError::from(FsError::new("writing", tmp, e.into()));
    w.write_record(rows.columns()).map_err(w_err)?;
    let mut at = 0u64;
    for p in pieces {
        let (start, end) = check_piece(p, &mut w, rows, tmp)?;
        if start != at {
            return Err(SweepError::data(
                p.path,
                format!(
                    "shards do not tile the grid: expected one starting at design {at}, found designs {start}..{end}"
                ),
            ));
        }
        at = end;
    }
    if at != total {
        return Err(SweepError::Refused(format!(
            "shards cover designs 0..{at} of {total}: some shard is missing"
        )));
    }
    let h = w
        .into_inner()
        .map_err(|e| FsError::new("writing", tmp, e.into_error()))?;
    let (hasher, bytes) = (h.hasher, h.bytes);
    let f = h
        .inner
        .into_inner()
        .map_err(|e| FsError::new("writing", tmp, e.into_error()))?;
    f.sync_all().map_err(|e| FsError::new("syncing", tmp, e))?;
    Ok((hex(&hasher), bytes))
}

/// Reads one piece, checking every row and its summary's claims; copies its rows to `w`.
/// Returns the index range its rows hold.
fn check_piece(p: &Piece<'_>, w: &mut Out, rows: &mut dyn Rows, tmp: &Path) -> Result<(u64, u64)> {
    let at_line = |line: u64| PathBuf::from(format!("{}:{line}", p.path.display()));
    let source: Box<dyn Read> = match p.encoded {
        None => {
            let f = std::fs::File::open(p.path).map_err(|e| FsError::new("opening", p.path, e))?;
            Box::new(std::io::BufReader::with_capacity(1 << 20, f))
        }
        // A Parquet shard is checked as the CSV it decodes to (hash and all).
        Some(rec) => {
            let table = super::parquet::Table {
                columns: rows.columns(),
                kinds: rows.kinds(),
            };
            let text = super::parquet::decode_file(p.path, rec, table)?;
            Box::new(std::io::Cursor::new(text))
        }
    };
    let mut r = ::csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .from_reader(Hashing::new(source));
    let per = rows.per_index().max(1);
    let mut n = 0u64;
    let mut start = None;
    let mut rec = ::csv::StringRecord::new();
    let mut header = false;
    loop {
        let more = r.read_record(&mut rec).map_err(|e| {
            let line = e.position().map(|q| q.line()).unwrap_or(0);
            SweepError::data(at_line(line), format!("not a sweep CSV row: {e}"))
        })?;
        if !more {
            break;
        }
        let line = rec.position().map(|q| q.line()).unwrap_or(0);
        if !header {
            if !rec.iter().eq(rows.columns().iter().copied()) {
                return Err(SweepError::data(
                    at_line(line),
                    "expected the sweep CSV header (see docs/sweep-csv.md)",
                ));
            }
            header = true;
            continue;
        }
        let index = rows
            .check(&rec, n % per)
            .map_err(|e| SweepError::data(at_line(line), e.0))?;
        let s0 = *start.get_or_insert(index);
        let want = s0 + n / per;
        if index != want {
            return Err(SweepError::data(
                at_line(line),
                format!(
                    "field `index`: expected design {want} (rows of a shard are contiguous), found {index}"
                ),
            ));
        }
        w.write_record(&rec)
            .map_err(|e| FsError::new("writing", tmp, e.into()))?;
        n += 1;
    }
    let reader = r.into_inner();
    if !header {
        return Err(SweepError::data(
            p.path,
            "empty: expected the sweep CSV header (see docs/sweep-csv.md)",
        ));
    }
    if !n.is_multiple_of(per) {
        return Err(SweepError::data(
            p.path,
            format!("ends in the middle of a design ({n} rows for {per} cycles): it is truncated"),
        ));
    }
    let start = start.unwrap_or(p.start);
    let end = start + n / per;
    if (start, end) != (p.start, p.end) || n != p.rows {
        return Err(SweepError::data(
            p.path,
            format!(
                "holds designs {start}..{end} ({n} rows), but its summary says {}..{} ({} rows)",
                p.start, p.end, p.rows
            ),
        ));
    }
    if reader.bytes != p.bytes || hex(&reader.hasher) != p.hash {
        return Err(SweepError::data(
            p.path,
            format!(
                "does not match the size and hash in its summary {} ({} bytes read, {} recorded): it was edited since raps wrote it",
                summary_path(p.path).display(),
                reader.bytes,
                p.bytes
            ),
        ));
    }
    Ok((start, end))
}

/// Puts a merged file in place: writes `summary` beside `out`, renames `tmp` to `out`
/// (removing `tmp` if that fails) and syncs the folder.
pub fn install(tmp: &Path, out: &Path, summary: &str) -> Result<()> {
    let installed = write_atomic(&summary_path(out), summary.as_bytes()).and_then(|()| {
        std::fs::rename(tmp, out)
            .map_err(|e| FsError::new(format!("renaming {} to", tmp.display()), out, e))
    });
    if let Err(e) = installed {
        let _ = std::fs::remove_file(tmp);
        return Err(e.into());
    }
    crate::fsio::sync_dir(crate::fsio::parent_dir(out))?;
    Ok(())
}
