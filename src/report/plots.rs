//! SVG plots (to be written).
