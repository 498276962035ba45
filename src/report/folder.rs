//! The one writer of report folders (case study, fleet, validation, uncertainty, generator
//! fit, ingested days), through the one marker convention of [`crate::fsio::marker`]: a
//! folder raps wrote carries `.raps-report` listing its kind and every file raps put there.
//!
//! A report module names its folder with a [`FolderKind`] (marker kind, how messages name
//! it, and how to recognise one an older raps wrote before markers existed) and:
//!
//! 1. calls [`FolderKind::check`] before any work: a missing or empty folder, or a raps
//!    folder of the same kind with nothing added by hand, may be replaced; anything else is
//!    refused, so a typo in `--out` never removes a user's files;
//! 2. gathers what the folder holds in a [`Contents`]: the document (Markdown, HTML and
//!    figures), CSV, JSON and other files, and folders that exist even when
//!    empty;
//! 3. hands both to [`write`], which checks again, builds the folder beside `out`, seals the
//!    marker last and swaps it in atomically ([`crate::fsio::replace_dir`]).

use super::doc::{self, Block};
use crate::fsio::FsResult;
use crate::fsio::marker::{self, DirState, Kind};
use std::path::Path;

/// A kind of report folder.
#[derive(Debug, Clone, Copy)]
pub struct FolderKind {
    /// Marker kind (e.g. `validation`).
    pub name: &'static str,
    /// How messages name the output (e.g. "the validation report").
    pub what: &'static str,
    /// Whether a relative entry is one raps writes in such a folder (to recognise folders
    /// written before markers existed).
    pub known: fn(&str) -> bool,
    /// Whether a folder without a marker carries raps's signature; asked only when every
    /// entry is `known`.
    pub signed: fn(&Path) -> bool,
}

impl FolderKind {
    /// A kind whose folders have always carried the marker: nothing older to recognise.
    pub const fn marked(name: &'static str, what: &'static str) -> Self {
        FolderKind {
            name,
            what,
            known: |_| false,
            signed: |_| false,
        }
    }

    /// Checks, before any work, that `out` may receive a folder of this kind.
    pub fn check(&self, out: &Path) -> FsResult<DirState> {
        let k = Kind {
            name: self.name,
            known: &self.known,
            signed: &self.signed,
        };
        marker::check_replaceable(out, &k, self.what)
    }
}

/// What a report folder holds, gathered before anything is written.
#[derive(Default)]
pub struct Contents<'a> {
    doc: Option<(String, &'a [Block])>,
    files: Vec<(String, Vec<u8>)>,
    folders: Vec<&'static str>,
}

impl<'a> Contents<'a> {
    pub fn new() -> Self {
        Self::default()
    }

    /// The document: `report.md`, `report.html` (titled `title`) and `figures/*.svg`.
    pub fn doc(mut self, title: impl Into<String>, blocks: &'a [Block]) -> Self {
        self.doc = Some((title.into(), blocks));
        self
    }

    /// A file at `rel` (relative, `/`-separated; its folders are created).
    pub fn file(mut self, rel: impl Into<String>, bytes: impl Into<Vec<u8>>) -> Self {
        self.files.push((rel.into(), bytes.into()));
        self
    }

    /// A folder that exists even when nothing is put in it (e.g. `figures`).
    pub fn folder(mut self, rel: &'static str) -> Self {
        self.folders.push(rel);
        self
    }
}

/// Writes the folder `out` of kind `kind` with `contents`, atomically: everything goes to a
/// temporary sibling folder, synced, that then replaces `out`; an existing folder is removed
/// only once the new one is whole. `out` is checked again ([`FolderKind::check`]); the new
/// folder carries the marker that lists what raps wrote.
pub fn write(out: &Path, kind: &FolderKind, contents: Contents) -> FsResult<()> {
    kind.check(out)?;
    crate::fsio::replace_dir(out, |dir| {
        for f in &contents.folders {
            crate::fsio::create_dir_all(&dir.join(f))?;
        }
        if let Some((title, blocks)) = &contents.doc {
            write_doc(dir, title, blocks)?;
        }
        for (rel, bytes) in &contents.files {
            crate::fsio::write_atomic(&dir.join(rel), bytes)?;
        }
        marker::seal(dir, kind.name)
    })
}

/// Writes a document's Markdown, HTML and figures into `dir`.
fn write_doc(dir: &Path, title: &str, blocks: &[Block]) -> FsResult<()> {
    for b in blocks {
        if let Block::Figure { file, svg, .. } = b {
            crate::fsio::write_atomic(&dir.join("figures").join(file), svg.as_bytes())?;
        }
    }
    crate::fsio::write_atomic(&dir.join("report.md"), doc::markdown(blocks).as_bytes())?;
    crate::fsio::write_atomic(
        &dir.join("report.html"),
        doc::html(title, blocks).as_bytes(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    const KIND: FolderKind = FolderKind::marked("test-report", "the test report");

    #[test]
    fn writes_the_document_files_and_marker_and_replaces_only_its_own_kind() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("r");
        let blocks = vec![
            Block::Paragraph("hello".into()),
            Block::Figure {
                half: false,
                file: "f.svg".into(),
                caption: "a figure".into(),
                svg: "<svg/>".into(),
            },
        ];
        let contents = || {
            Contents::new()
                .folder("empty")
                .doc("T", &blocks)
                .file("a.csv", "x\n")
                .file("sub/b.json", b"{}".to_vec())
        };
        write(&out, &KIND, contents()).unwrap();
        let m = marker::read(&out).unwrap();
        assert_eq!(m.kind, "test-report");
        assert_eq!(
            m.files,
            [
                "a.csv",
                "empty",
                "figures",
                "figures/f.svg",
                "report.html",
                "report.md",
                "sub",
                "sub/b.json"
            ]
        );
        assert_eq!(
            std::fs::read_to_string(out.join("figures/f.svg")).unwrap(),
            "<svg/>"
        );
        assert!(
            std::fs::read_to_string(out.join("report.md"))
                .unwrap()
                .contains("hello")
        );
        // Its own folder is replaced; one with a file added by hand, or of another kind, not.
        write(&out, &KIND, contents()).unwrap();
        std::fs::write(out.join("mine.txt"), "notes").unwrap();
        let e = write(&out, &KIND, contents()).unwrap_err().to_string();
        assert!(
            e.contains("refusing to write the test report") && e.contains("mine.txt"),
            "{e}"
        );
        std::fs::remove_file(out.join("mine.txt")).unwrap();
        let other = FolderKind::marked("other", "the other report");
        let e = other.check(&out).unwrap_err().to_string();
        assert!(e.contains("not a other"), "{e}");
    }
}
