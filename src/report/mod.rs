//! Reports: tables, SVG plots (plotters) and the Markdown/HTML case-study report.

pub mod plots;
