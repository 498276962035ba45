//! Reports: a document model rendered to Markdown and HTML ([`doc`]), SVG plots ([`plots`],
//! plotters) and the case-study report ([`case_study`]): its verdict ([`verdict`]), tables
//! ([`tables`]), figures ([`figures`]), what the conclusion depends on ([`depends`]), the
//! thesis-like preset ([`thesis_like`]), where the energy goes ([`energy`]) and CSV files
//! ([`csv`]), numbers written by [`format`](mod@format). Every report folder (these, and
//! those of validation, uncertainty, generator fits and `fleet ingest`) is written by
//! [`folder::write`].

pub mod case_study;
pub mod csv;
pub mod delay;
pub mod depends;
pub mod doc;
pub mod energy;
pub mod figures;
pub mod fleet;
pub mod folder;
pub mod format;
pub mod plots;
pub mod tables;
pub mod thesis_findings;
pub mod thesis_like;
pub mod verdict;

/// Why a report could not be written.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    #[error("plot: {0}")]
    Plot(#[from] plots::PlotError),
    #[error(transparent)]
    Fs(#[from] crate::fsio::FsError),
}
