//! SVG plots for the report, drawn with `plotters`. A plot is a function of a drawing area
//! (`draw_*`, any plotters backend); the wrappers here draw it on an in-memory SVG of a given
//! [`Size`], call `present()` and return the SVG text.
//!
//! - [`xy`]: line and marker charts ([`line_chart`], [`marker_chart`]), linear or log y axis
//!   (plotters' `log_scale()`), dashed reference lines;
//! - [`day`]: a drive day's speed and service load ([`speed_and_load`]) and SOC panels with
//!   each design's thresholds ([`soc_panels`]);
//! - [`heatmap`]: a value over the (SOC_low, SOC_high) grid with plotters' viridis colormap,
//!   infeasible and impossible cells told apart ([`heat_map`]);
//! - [`bars`]: grouped horizontal bars in panels ([`bar_panels`]), the report's headline;
//! - [`mod@scatter`]: points in groups sized by weight ([`fn@scatter`], the fleet report's
//!   idle-share scatter);
//! - [`mod@histogram`]: binned counts of one series or several, with dashed reference lines
//!   ([`fn@histogram`]; [`share_histogram`] bins raw values first): the fleet report's payback
//!   histogram, the uncertainty report's saving and payback over the scenarios;
//! - [`mod@overlay`]: measured and model traces of one channel over time ([`fn@overlay`], the
//!   validation report);
//! - [`curves`]: measured points with fitted curves ([`points_and_curves`], the generator fit);
//! - [`mod@tornado`]: one-at-a-time sensitivity bars around a nominal value ([`fn@tornado`],
//!   the uncertainty report);
//! - [`waterfall`]: waterfall bars in panels ([`waterfall::waterfall_panels`]);
//! - [`sankey`]: energy-flow diagrams ([`sankey::sankey_panels`]);
//! - [`axes`] (ticks, labels, style, time units), `geometry` (clipping, thinning) and `legend`
//!   (legends beside the data, never on it) are shared by all; `frame` (two linear axes sized
//!   to the plotting area, the chart over them and its mesh) by [`curves`], [`mod@scatter`],
//!   [`mod@histogram`] and the linear charts of [`xy`].
//!
//! Data handling is forgiving: non-finite points (and non-positive y on a log scale) are
//! skipped and break the line there, lines are clipped to the plotting area, and a chart with
//! nothing to draw shows empty axes with a "no data" note. Errors ([`PlotError`]) are only
//! returned for malformed arguments (too small a size, mismatched lengths, a bad explicit
//! range, unsorted heat-map axes) or a failure of the drawing backend.
//!
//! Text is written as SVG `<text>` elements (plotters is built without a font backend, so
//! layout uses estimated text sizes); the viewer's `sans-serif` font renders it at the sizes
//! of [`axes`] (12 px at the least), which [`render`] writes back after plotters' SVG backend
//! has shrunk them. Numbers in ticks and labels are written by `report::format`.

pub mod axes;
pub mod bars;
pub mod curves;
pub mod day;
mod frame;
mod geometry;
pub mod heatmap;
pub mod histogram;
mod legend;
pub mod overlay;
pub mod sankey;
pub mod scatter;
pub mod tornado;
pub mod waterfall;
pub mod xy;

use plotters::coord::Shift;
use plotters::drawing::DrawingAreaErrorKind;
use plotters::prelude::*;

pub use axes::desc;
pub use bars::{BarGroup, BarPanel};
pub use curves::PointsAndCurves;
pub use day::SocPanel;
pub use heatmap::{Cell, HeatMap};
pub use histogram::Histogram;
pub use scatter::{Scatter, ScatterPoint};
pub use tornado::{Tornado, TornadoBar};
pub use xy::XyPlot;

/// One named data series of `(x, y)` points, drawn in the order given.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// The legend label.
    pub label: String,
    /// The points; non-finite ones are skipped (the line is broken there).
    pub points: Vec<(f64, f64)>,
}

impl Series {
    /// A series from a label and its points.
    pub fn new(label: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Self {
            label: label.into(),
            points,
        }
    }
}

/// Size of the SVG document in pixels (user units). Defaults to 800×400.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Size {
    pub width: u32,
    pub height: u32,
}

impl Size {
    /// A size of `width`×`height` pixels.
    pub fn new(width: u32, height: u32) -> Self {
        Self { width, height }
    }
}

impl Default for Size {
    fn default() -> Self {
        Self::new(800, 400)
    }
}

/// Scale of a y axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum YScale {
    #[default]
    Linear,
    /// Base 10 (plotters' `log_scale()`), widened to whole decades; points with y ≤ 0 are
    /// skipped.
    Log10,
}

/// Why a plot could not be drawn.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlotError {
    /// The requested document size is too small to hold a chart.
    #[error("plot size {width}×{height} px is too small: need at least {MIN_WIDTH}×{MIN_HEIGHT}")]
    Size { width: u32, height: u32 },
    /// A malformed argument (mismatched lengths, a bad range, unsorted axis values, …).
    #[error("{0}")]
    Input(String),
    /// The drawing backend failed.
    #[error("drawing the plot failed: {0}")]
    Drawing(String),
}

impl<E: std::error::Error + Send + Sync> From<DrawingAreaErrorKind<E>> for PlotError {
    fn from(e: DrawingAreaErrorKind<E>) -> Self {
        PlotError::Drawing(e.to_string())
    }
}

/// Smallest accepted document width in pixels.
pub const MIN_WIDTH: u32 = 200;
/// Smallest accepted document height in pixels.
pub const MIN_HEIGHT: u32 = 150;

/// Draws on a white SVG of `size` and returns the document.
pub fn render(
    size: Size,
    draw: impl FnOnce(&DrawingArea<SVGBackend<'_>, Shift>) -> Result<(), PlotError>,
) -> Result<String, PlotError> {
    if size.width < MIN_WIDTH || size.height < MIN_HEIGHT {
        return Err(PlotError::Size {
            width: size.width,
            height: size.height,
        });
    }
    let mut buf = String::new();
    {
        let root = SVGBackend::with_string(&mut buf, (size.width, size.height)).into_drawing_area();
        root.fill(&WHITE)?;
        draw(&root)?;
        root.present()?;
    }
    Ok(true_font_sizes(&buf))
}

/// plotters' SVG backend writes every `font-size` as the size asked for / 1.24 (12 px
/// labels came out 9.7 px); this writes the sizes the layout was made for.
fn true_font_sizes(svg: &str) -> String {
    const KEY: &str = "font-size=\"";
    let mut out = String::with_capacity(svg.len());
    let mut rest = svg;
    while let Some(i) = rest.find(KEY) {
        let (head, tail) = rest.split_at(i + KEY.len());
        out.push_str(head);
        let end = tail.find('"').unwrap_or(tail.len());
        match tail[..end].parse::<f64>() {
            Ok(v) => out.push_str(&format!("{}", (v * 1.24 * 10.0).round() / 10.0)),
            Err(_) => out.push_str(&tail[..end]),
        }
        rest = &tail[end..];
    }
    out.push_str(rest);
    out
}

/// Line chart of several series, legend beside the chart. `hlines` are dashed horizontal
/// reference lines `(label, y)`; see [`XyPlot`].
#[allow(clippy::too_many_arguments)]
pub fn line_chart(
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
    hlines: &[(String, f64)],
    y_scale: YScale,
    y_range: Option<(f64, f64)>,
    size: Size,
) -> Result<String, PlotError> {
    let o = XyPlot {
        title,
        x_label,
        y_label,
        series,
        hlines,
        y_scale,
        y_range,
        markers: false,
    };
    render(size, |area| xy::draw_xy(area, &o))
}

/// Like [`line_chart`] with a circle on every point and integer x ticks (e.g. J against the
/// bank count, one series per bank type); linear y from the data.
pub fn marker_chart(
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
    size: Size,
) -> Result<String, PlotError> {
    let o = XyPlot {
        title,
        x_label,
        y_label,
        series,
        hlines: &[],
        y_scale: YScale::Linear,
        y_range: None,
        markers: true,
    };
    render(size, |area| xy::draw_xy(area, &o))
}

/// A drive day: speed (km/h, left axis) and service load (W, right axis, filled steps) over
/// time (`time_s` ascending, s). The three slices must have equal lengths; long traces are
/// thinned to a few points per pixel column (keeping minima and maxima).
pub fn speed_and_load(
    title: &str,
    time_s: &[f64],
    speed_kmh: &[f64],
    load_w: &[f64],
    size: Size,
) -> Result<String, PlotError> {
    if speed_kmh.len() != time_s.len() || load_w.len() != time_s.len() {
        return Err(PlotError::Input(format!(
            "speed_and_load: time_s, speed_kmh and load_w must have equal lengths, got {}, {} and {}",
            time_s.len(),
            speed_kmh.len(),
            load_w.len()
        )));
    }
    render(size, |area| {
        day::draw_speed_and_load(area, title, time_s, speed_kmh, load_w)
    })
}

/// SOC over the day, one panel per design with its SOC_low and SOC_high.
pub fn soc_panels(title: &str, panels: &[SocPanel], size: Size) -> Result<String, PlotError> {
    render(size, |area| day::draw_soc_panels(area, title, panels))
}

/// Grouped horizontal bars in side-by-side panels sharing the value axis.
pub fn bar_panels(
    title: &str,
    x_label: &str,
    panels: &[BarPanel],
    value_label: &dyn Fn(f64) -> String,
    size: Size,
) -> Result<String, PlotError> {
    for p in panels {
        if let Some(g) = p
            .groups
            .iter()
            .find(|g| g.values.len() != p.categories.len())
        {
            return Err(PlotError::Input(format!(
                "bar_panels: group {:?} of panel {:?} has {} values for {} categories",
                g.label,
                p.title,
                g.values.len(),
                p.categories.len()
            )));
        }
    }
    render(size, |area| {
        bars::draw_bar_panels(area, title, x_label, panels, value_label)
    })
}

/// Measured and model values of one channel over time (`time_s`, s), as lines with the
/// legend beside the chart; time in minutes up to 2 h, in hours beyond. The three slices must
/// have equal lengths; long traces are thinned (keeping minima and maxima).
pub fn overlay(
    title: &str,
    y_label: &str,
    time_s: &[f64],
    measured: &[f64],
    model: &[f64],
    size: Size,
) -> Result<String, PlotError> {
    if measured.len() != time_s.len() || model.len() != time_s.len() {
        return Err(PlotError::Input(format!(
            "overlay: time_s, measured and model must have equal lengths, got {}, {} and {}",
            time_s.len(),
            measured.len(),
            model.len()
        )));
    }
    render(size, |area| {
        overlay::draw_overlay(area, title, y_label, time_s, measured, model)
    })
}

/// Measured points with fitted curves (see [`PointsAndCurves`]).
pub fn points_and_curves(o: &PointsAndCurves<'_>, size: Size) -> Result<String, PlotError> {
    render(size, |area| curves::draw_points_and_curves(area, o))
}

/// Tornado chart (see [`Tornado`]); no bars draws empty axes with a "no data" note.
pub fn tornado(o: &Tornado<'_>, size: Size) -> Result<String, PlotError> {
    render(size, |area| tornado::draw_tornado(area, o))
}

/// Scatter plot (see [`Scatter`]); a point naming a group outside `o.groups` is an error.
pub fn scatter(o: &Scatter<'_>, size: Size) -> Result<String, PlotError> {
    if let Some(p) = o.points.iter().find(|p| p.group >= o.groups.len().max(1)) {
        return Err(PlotError::Input(format!(
            "scatter: point ({}, {}) names group {} of {}",
            p.x,
            p.y,
            p.group,
            o.groups.len()
        )));
    }
    render(size, |area| scatter::draw_scatter(area, o))
}

/// Histogram (see [`Histogram`]); checks that the edges are finite, strictly ascending and
/// one more than each series' counts (at least one bin), and that count labels are asked for
/// one series only. No series (or only zero counts) draws empty axes with a "no data" note.
pub fn histogram(o: &Histogram<'_>, size: Size) -> Result<String, PlotError> {
    let bins = o.edges.len().saturating_sub(1);
    if bins == 0 {
        return Err(PlotError::Input(format!(
            "histogram: {} edges, expected at least two (one bin)",
            o.edges.len()
        )));
    }
    if let Some((label, c)) = o.series.iter().find(|s| s.1.len() != bins) {
        return Err(PlotError::Input(format!(
            "histogram: series {label:?} has {} counts for {bins} bins",
            c.len()
        )));
    }
    if o.edges.iter().any(|e| !e.is_finite()) || o.edges.windows(2).any(|w| w[1] <= w[0]) {
        return Err(PlotError::Input(
            "histogram: edges must be finite and strictly ascending".into(),
        ));
    }
    if o.count_labels && o.series.len() > 1 {
        return Err(PlotError::Input(
            "histogram: count labels are written for one series only".into(),
        ));
    }
    render(size, |area| histogram::draw_histogram(area, o))
}

/// Histograms of raw values: each series' share of its finite values (%) in `bins` common
/// bins over every series and reference line ([`histogram::shares`]), several series in
/// distinct translucent colours, `vlines` dashed at `(label, x)`, legend beside the chart.
pub fn share_histogram(
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[(String, Vec<f64>)],
    bins: usize,
    vlines: &[(String, f64)],
    size: Size,
) -> Result<String, PlotError> {
    let at: Vec<f64> = vlines.iter().map(|v| v.1).collect();
    let (edges, shares) = histogram::shares(series, bins, &at)?;
    histogram(
        &Histogram {
            title,
            x_label,
            y_label,
            edges: &edges,
            series: &shares,
            extra: &[],
            vlines,
            count_labels: false,
        },
        size,
    )
}

fn check_axis_values(name: &str, v: &[f64]) -> Result<(), PlotError> {
    if v.iter().any(|x| !x.is_finite()) {
        return Err(PlotError::Input(format!("heat_map: {name} must be finite")));
    }
    if v.windows(2).any(|w| w[1] <= w[0]) {
        return Err(PlotError::Input(format!(
            "heat_map: {name} must be strictly ascending"
        )));
    }
    Ok(())
}

/// Heat map (see [`HeatMap`]); checks that the axes are finite and ascending, that `z` has
/// one row per `ys` value of one cell per `xs` value, and that `z_clip` is a finite range.
pub fn heat_map(o: &HeatMap<'_>, size: Size) -> Result<String, PlotError> {
    check_axis_values("xs", o.xs)?;
    check_axis_values("ys", o.ys)?;
    if o.z.len() != o.ys.len() {
        return Err(PlotError::Input(format!(
            "heat_map: z has {} rows, expected one per ys value ({})",
            o.z.len(),
            o.ys.len()
        )));
    }
    if let Some((j, row)) = o.z.iter().enumerate().find(|(_, r)| r.len() != o.xs.len()) {
        return Err(PlotError::Input(format!(
            "heat_map: z row {j} has {} values, expected one per xs value ({})",
            row.len(),
            o.xs.len()
        )));
    }
    if let Some((lo, hi)) = o.z_clip
        && !(lo.is_finite() && hi.is_finite() && lo < hi)
    {
        return Err(PlotError::Input(format!(
            "heat_map: z_clip ({lo}, {hi}) must be finite with lo < hi"
        )));
    }
    render(size, |area| heatmap::draw_heat_map(area, o))
}

#[cfg(test)]
mod tests {
    use super::axes::{TickFormat, fmt_log_value, nice_step};

    #[test]
    fn tick_labels_are_short() {
        let f = TickFormat::new(30000.0, 5000.0);
        assert_eq!(f.format(30000.0), "30,000");
        let f = TickFormat::new(300000.0, 50000.0);
        assert_eq!(f.format(250000.0), "250k");
        assert_eq!(f.format(0.0), "0");
        let f = TickFormat::new(1.0, 0.25);
        assert_eq!(f.format(0.75), "0.75");
        let f = TickFormat::new(0.0001, 0.00002);
        assert_eq!(f.format(0.00004), "4.0e−5");
        let f = TickFormat::new(5000.0, 2500.0);
        assert_eq!(f.format(-5000.0), "−5,000");
        assert_eq!(f.format(-0.0), "0");
        assert_eq!(fmt_log_value(100.0), "100");
        assert_eq!(fmt_log_value(0.02), "0.02");
        assert_eq!(fmt_log_value(50_000.0), "50k");
        assert_eq!(fmt_log_value(1e9), "1e9");
        assert_eq!(nice_step(10.0, 5, false), 2.0);
        assert_eq!(nice_step(6.0, 5, true), 1.0);
    }

    #[test]
    fn text_is_written_at_the_size_laid_out() {
        use plotters::prelude::*;
        let svg = super::render(super::Size::new(300, 200), |a| {
            a.draw(&Text::new("x", (10, 10), ("sans-serif", 12)))?;
            Ok(())
        })
        .unwrap();
        assert!(svg.contains("font-size=\"12\""), "{svg}");
    }
}
