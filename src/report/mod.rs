//! Reports: a document model rendered to Markdown and HTML ([`doc`]), SVG plots
//! ([`plots`], plotters) and the case-study report ([`case_study`]).

pub mod case_study;
pub mod doc;
pub mod plots;
