//! Reading CSV and TOML inputs the one way, with errors that name file:line:field.
//!
//! - [`CsvInput`]: a CSV text with its header read (`cannot read the header line: …`),
//!   column look-up ([`CsvInput::require`]: `missing column: … (found `…`)` on the header's
//!   line), and
//!   its rows with their line numbers ([`CsvInput::rows`]: `malformed row: …`);
//! - [`Row`]: one row's fields as finite numbers ([`Row::number`]) or numbers in a range
//!   ([`Row::ranged`]), each failure an [`InputError::Field`] at the row's line;
//! - [`line_at`]: the line of a byte offset, for TOML values located by their spans
//!   (`toml::Spanned`, `toml::de::Error::span`); [`entry_line`]: the line of a key in the
//!   `i`-th entry of a `[[array]]`, for values deserialised without spans.

use crate::error::InputError;
use csv::StringRecord;

/// A CSV text being read: the file name for errors, the header and the reader of the rows.
pub struct CsvInput<'a> {
    file: &'a str,
    text: &'a str,
    headers: StringRecord,
    header_line: u64,
    comments: bool,
    reader: csv::Reader<&'a [u8]>,
    row_hint: String,
}

/// How a CSV text is read.
#[derive(Debug, Clone, Copy, Default)]
pub struct CsvOptions {
    /// Lines starting with `#` are comments.
    pub comments: bool,
    /// Rows may have fewer or more fields than the header.
    pub flexible: bool,
}

impl CsvOptions {
    /// `#` comments, every row as wide as the header: the inputs' usual form.
    pub const COMMENTED: CsvOptions = CsvOptions {
        comments: true,
        flexible: false,
    };
}

impl<'a> CsvInput<'a> {
    /// Reads the header of `text` (fields trimmed); `file` names it in errors.
    pub fn new(file: &'a str, text: &'a str, options: CsvOptions) -> Result<Self, InputError> {
        let mut reader = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .flexible(options.flexible)
            .comment(options.comments.then_some(b'#'))
            .from_reader(text.as_bytes());
        let headers = reader
            .headers()
            .map_err(|e| InputError::file(file, format!("cannot read the header line: {e}")))?
            .clone();
        // The header is the first line that is neither blank nor (with comments) a comment;
        // lines are counted in the text, as the CSV reader's own count skips blank lines.
        let header_line = text
            .lines()
            .position(|l| {
                let l = l.trim();
                !(l.is_empty() || (options.comments && l.starts_with('#')))
            })
            .map_or(1, |i| i as u64 + 1);
        Ok(CsvInput {
            file,
            text,
            headers,
            header_line,
            comments: options.comments,
            reader,
            row_hint: String::new(),
        })
    }

    /// Appended to every "malformed row" message (e.g. "; expected 2 comma-separated
    /// fields").
    pub fn row_hint(mut self, hint: impl Into<String>) -> Self {
        self.row_hint = hint.into();
        self
    }

    /// The file name errors give.
    pub fn file(&self) -> &'a str {
        self.file
    }

    pub fn headers(&self) -> &StringRecord {
        &self.headers
    }

    /// The header as written, comma-separated (for "found `…`").
    pub fn found(&self) -> String {
        self.headers.iter().collect::<Vec<_>>().join(",")
    }

    /// The position of column `name`.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.headers.iter().position(|h| h == name)
    }

    /// How often column `name` appears in the header.
    pub fn count(&self, name: &str) -> usize {
        self.headers.iter().filter(|h| *h == name).count()
    }

    /// The error for a missing column, on the header's line at `field`: `missing column:
    /// {expected} (found `…`)`.
    pub fn missing(&self, field: &str, expected: &str) -> InputError {
        InputError::field(
            self.file,
            self.header_line,
            field,
            format!("missing column: {expected} (found `{}`)", self.found()),
        )
    }

    /// The position of column `name`, or [`CsvInput::missing`] with `expected`.
    pub fn require(&self, name: &str, expected: &str) -> Result<usize, InputError> {
        self.column(name)
            .ok_or_else(|| self.missing(name, expected))
    }

    /// The rows, each with its line number; a row the CSV reader cannot read is an error at
    /// field `(row)`.
    pub fn rows(&mut self) -> impl Iterator<Item = Result<Row<'a>, InputError>> + '_ {
        let (file, text, hint) = (self.file, self.text, &self.row_hint);
        // Lines counted in the text from the last row on (the reader's own count skips blank
        // lines), so the whole file is scanned once.
        let comments = self.comments;
        let mut at = (0usize, 1u64);
        let mut line_of = move |byte: u64| {
            // The reader's position is where it began reading the record: before any blank
            // (or comment) lines it skipped on the way.
            let mut byte = (byte as usize).min(text.len());
            while byte < text.len() {
                let rest = &text[byte..];
                let end = rest.find('\n').map_or(rest.len(), |i| i + 1);
                let l = rest[..end].trim();
                if l.is_empty() || (comments && l.starts_with('#')) {
                    byte += end;
                } else {
                    break;
                }
            }
            let byte = byte.min(text.len());
            if byte < at.0 {
                at = (0, 1);
            }
            at.1 += text.as_bytes()[at.0..byte]
                .iter()
                .filter(|&&b| b == b'\n')
                .count() as u64;
            at.0 = byte;
            at.1
        };
        self.reader.records().map(move |r| {
            let record = r.map_err(|e| {
                InputError::field(
                    file,
                    e.position().map_or(0, |p| line_of(p.byte())),
                    "(row)",
                    format!("malformed row: {e}{hint}"),
                )
            })?;
            let line = record.position().map_or(0, |p| line_of(p.byte()));
            Ok(Row { file, line, record })
        })
    }
}

/// One CSV row and the line it is on.
pub struct Row<'a> {
    file: &'a str,
    pub line: u64,
    pub record: StringRecord,
}

impl Row<'_> {
    /// The field in column `c` as written ("" past the end).
    pub fn get(&self, c: usize) -> &str {
        self.record.get(c).unwrap_or("")
    }

    /// An error at this row's line, in `field`.
    pub fn error(&self, field: &str, expected: impl Into<String>) -> InputError {
        InputError::field(self.file, self.line, field, expected)
    }

    /// Column `c` as a finite number (`expected a finite number, found `…``).
    pub fn number(&self, c: usize, field: &str) -> Result<f64, InputError> {
        let raw = self.get(c);
        raw.parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| self.error(field, format!("expected a finite number, found `{raw}`")))
    }

    /// Column `c` as a finite number in `lo..=hi` (`expected {what}, found `…``).
    pub fn ranged(
        &self,
        c: usize,
        field: &str,
        (lo, hi): (f64, f64),
        what: &str,
    ) -> Result<f64, InputError> {
        let raw = self.get(c);
        match raw.parse::<f64>() {
            Ok(x) if x.is_finite() && x >= lo && x <= hi => Ok(x),
            _ => Err(self.error(field, format!("expected {what}, found `{raw}`"))),
        }
    }
}

/// The line of `key = …` inside the `i`-th `[[array]]` entry of TOML `text` (`array` is
/// e.g. `parameter`), or of that entry's header line when `key` is `None` or not written
/// there (line 1 when there is no such entry). For fields whose values were deserialised
/// without spans; a value read as `toml::Spanned` takes [`line_at`] of its span.
pub fn entry_line(text: &str, array: &str, i: usize, key: Option<&str>) -> u64 {
    let header = format!("[[{array}]]");
    let mut block = None;
    let mut at = 1;
    for (n, l) in text.lines().enumerate() {
        let t = l.trim();
        if t.starts_with(&header) {
            block = Some(block.map_or(0, |b| b + 1));
            if block == Some(i) {
                at = n as u64 + 1;
            }
        } else if block == Some(i)
            && let Some(k) = key
            && t.split('=').next().map(str::trim) == Some(k)
        {
            return n as u64 + 1;
        }
    }
    at
}

/// The 1-based line of byte `offset` in `text` (clamped to the text).
pub fn line_at(text: &str, offset: usize) -> u64 {
    let end = offset.min(text.len());
    text.as_bytes()[..end]
        .iter()
        .filter(|&&b| b == b'\n')
        .count() as u64
        + 1
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_carry_their_lines_and_errors_name_file_line_field() {
        let text = "# note\na,b\n1,2\n\n3,x\n";
        let mut c = CsvInput::new("f.csv", text, CsvOptions::COMMENTED).unwrap();
        assert_eq!(c.found(), "a,b");
        let b = c.require("b", "expected `b`").unwrap();
        assert_eq!(
            c.require("z", "expected `z`").unwrap_err().to_string(),
            "f.csv:2: field `z`: missing column: expected `z` (found `a,b`)"
        );
        let rows: Vec<Row> = c.rows().collect::<Result<_, _>>().unwrap();
        assert_eq!(rows.iter().map(|r| r.line).collect::<Vec<_>>(), [3, 5]);
        assert_eq!(
            rows[0].ranged(b, "b", (0.0, 5.0), "b in [0, 5]").unwrap(),
            2.0
        );
        assert_eq!(
            rows[1].number(b, "b").unwrap_err().to_string(),
            "f.csv:5: field `b`: expected a finite number, found `x`"
        );
        assert_eq!(line_at("a\nb\nc", 2), 2);
        let toml = "x = 1\n[[p]]\na = 1\n[[p]]\nb = 2\na = 3\n";
        assert_eq!(entry_line(toml, "p", 1, Some("a")), 6);
        assert_eq!(entry_line(toml, "p", 1, Some("z")), 4);
        assert_eq!(entry_line(toml, "p", 0, None), 2);
        assert_eq!(entry_line(toml, "p", 5, None), 1);
        assert_eq!(line_at("a\nb\nc", 99), 3);
    }

    #[test]
    fn a_row_of_the_wrong_width_is_malformed() {
        let mut c = CsvInput::new("f.csv", "a,b\n1,2,3\n", CsvOptions::default())
            .unwrap()
            .row_hint("; expected 2 comma-separated fields");
        let e = c.rows().next().unwrap().err().unwrap().to_string();
        assert!(
            e.starts_with("f.csv:2: field `(row)`: malformed row: "),
            "{e}"
        );
        assert!(e.ends_with("; expected 2 comma-separated fields"), "{e}");
    }
}
