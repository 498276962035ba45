//! `--format csv|parquet` on `sweep`, `merge`, `fleet sweep` and `fleet merge`: the encoding
//! of the finished file, resolved into `--out` before anything runs. The library reads the
//! encoding from the file name (`raps::sweep::verified::parquet::Encoding::of`), and its
//! sidecars (`FILE.partial`, `FILE.summary.json`) are named after it, so the flag only ever
//! settles the name: `--out results --format parquet` writes `results.parquet`; a name that
//! already ends in the format's extension is kept; a name that says the other format
//! (`--out a.csv --format parquet`) is refused, naming both flags as typed.

use anyhow::{Result, bail};
use clap::ValueEnum;
use std::path::{Path, PathBuf};

/// `--format`: how the finished file is encoded.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum FormatArg {
    /// Comma-separated text (the canonical form; docs/sweep-csv.md).
    Csv,
    /// Apache Parquet with the same columns (encoded from the CSV at the finish).
    Parquet,
}

impl FormatArg {
    fn extension(self) -> &'static str {
        match self {
            FormatArg::Csv => "csv",
            FormatArg::Parquet => "parquet",
        }
    }
}

/// `out` as `--format` settles it (unchanged without `--format`).
pub fn resolve(out: &Path, format: Option<FormatArg>) -> Result<PathBuf> {
    let Some(f) = format else {
        return Ok(out.to_path_buf());
    };
    let want = f.extension();
    let ext = out
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match ext.as_deref() {
        None => {
            let mut name = out.as_os_str().to_owned();
            name.push(".");
            name.push(want);
            Ok(PathBuf::from(name))
        }
        Some(e) if e == want => Ok(out.to_path_buf()),
        Some("parquet") => bail!(
            "--format {want} contradicts --out {} (a .parquet name is written as Parquet): \
             drop --format or name a .{want} file",
            out.display()
        ),
        Some(e) if f == FormatArg::Parquet => bail!(
            "--format parquet needs --out to end in .parquet or to have no extension, not \
             .{e} (--out {}): its .partial and .summary.json files are named after it",
            out.display()
        ),
        // Any other name is CSV, as without --format.
        Some(_) => Ok(out.to_path_buf()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_format_settles_the_name() {
        let p = |s: &str, f| resolve(Path::new(s), f);
        assert_eq!(
            p("out/a", Some(FormatArg::Parquet)).unwrap(),
            Path::new("out/a.parquet")
        );
        assert_eq!(
            p("out/a", Some(FormatArg::Csv)).unwrap(),
            Path::new("out/a.csv")
        );
        assert_eq!(
            p("out/a.PARQUET", Some(FormatArg::Parquet)).unwrap(),
            Path::new("out/a.PARQUET")
        );
        assert_eq!(
            p("out/a.txt", Some(FormatArg::Csv)).unwrap(),
            Path::new("out/a.txt")
        );
        assert_eq!(p("out/a.txt", None).unwrap(), Path::new("out/a.txt"));
        let e = p("out/a.csv", Some(FormatArg::Parquet))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("--format parquet") && e.contains("--out out/a.csv"),
            "{e}"
        );
        let e = p("out/a.parquet", Some(FormatArg::Csv))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("--format csv") && e.contains("--out out/a.parquet"),
            "{e}"
        );
    }
}
