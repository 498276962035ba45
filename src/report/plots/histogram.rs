//! Histograms ([`Histogram`], drawn by [`draw_histogram`]): counts (or weights) in bins
//! between ascending edges, one bar per bin with its count written above it, and optional
//! extra bars after the last bin for values that have no place on the axis (e.g. a payback
//! that never comes), labelled under the axis.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::PlotError;
use super::axes::{self, Axis, FONT, LABEL_PX, X_LABEL_AREA, Y_LABEL_AREA, tick_target};

/// A histogram.
#[derive(Debug, Clone, Copy)]
pub struct Histogram<'a> {
    pub title: &'a str,
    pub x_label: &'a str,
    pub y_label: &'a str,
    /// Bin edges, finite and strictly ascending (one more than `counts`).
    pub edges: &'a [f64],
    pub counts: &'a [f64],
    /// Extra bars after the last bin: `(label, count)`.
    pub extra: &'a [(String, f64)],
}

const BAR: RGBColor = RGBColor(31, 119, 180);
const EXTRA: RGBColor = RGBColor(170, 170, 170);

/// A count as written above a bar: whole numbers plainly, others with one decimal.
fn count_label(c: f64) -> String {
    if (c - c.round()).abs() < 1e-9 {
        format!("{c:.0}")
    } else {
        format!("{c:.1}")
    }
}

/// Draws `o` on `area` (arguments checked by [`super::histogram`]).
pub fn draw_histogram<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    o: &Histogram<'_>,
) -> Result<(), PlotError> {
    let body = axes::title(area, o.title)?;
    let (lo, hi) = (o.edges[0], o.edges[o.edges.len() - 1]);
    let width = (hi - lo) / o.counts.len().max(1) as f64;
    // Extra bars: one bin width each, after a gap of half a bin.
    let x_hi = hi + o.extra.len() as f64 * 1.5 * width;
    let top = o
        .counts
        .iter()
        .chain(o.extra.iter().map(|(_, c)| c))
        .copied()
        .filter(|c| c.is_finite())
        .fold(0.0, f64::max);
    let y_hi = if top > 0.0 { top * 1.18 } else { 1.0 };
    let (w, h) = body.dim_in_pixel();
    let x_axis = {
        let mut a = Axis::linear(
            lo,
            hi,
            tick_target(w.saturating_sub(Y_LABEL_AREA + 20), 70),
            false,
        );
        a.hi = x_hi;
        a
    };
    let y_axis = Axis::linear(
        0.0,
        y_hi,
        tick_target(h.saturating_sub(X_LABEL_AREA + 20), 45),
        top > 0.0 && top < 20.0 && o.counts.iter().all(|c| c.fract() == 0.0),
    );
    let mut chart = ChartBuilder::on(&body)
        .margin(10)
        .margin_right(16)
        .x_label_area_size(X_LABEL_AREA)
        .y_label_area_size(Y_LABEL_AREA)
        .build_cartesian_2d(x_axis.coord(), y_axis.coord())?;
    let xf = |v: &f64| x_axis.label(*v);
    let yf = |v: &f64| y_axis.label(*v);
    axes::mesh(&mut chart, o.x_label, o.y_label, &xf, &yf, true)?;
    let mut bars = Vec::new();
    for (k, &c) in o.counts.iter().enumerate() {
        bars.push((o.edges[k], o.edges[k + 1], c, BAR, String::new()));
    }
    for (k, (label, c)) in o.extra.iter().enumerate() {
        let x0 = hi + (0.5 + 1.5 * k as f64) * width;
        bars.push((x0, x0 + width, *c, EXTRA, label.clone()));
    }
    let (bx, by) = body.get_base_pixel();
    for (x0, x1, c, colour, label) in &bars {
        if !(c.is_finite() && *c > 0.0) {
            if label.is_empty() {
                continue;
            }
        } else {
            chart.draw_series(std::iter::once(Rectangle::new(
                [(*x0, 0.0), (*x1, *c)],
                colour.filled(),
            )))?;
            chart.draw_series(std::iter::once(Rectangle::new(
                [(*x0, 0.0), (*x1, *c)],
                WHITE.stroke_width(1),
            )))?;
            let (px, py) = chart.backend_coord(&(0.5 * (x0 + x1), *c));
            let font = (FONT, LABEL_PX)
                .into_font()
                .color(&BLACK)
                .pos(Pos::new(HPos::Center, VPos::Bottom));
            body.draw(&Text::new(count_label(*c), (px - bx, py - by - 3), font))?;
        }
        if !label.is_empty() {
            let (px, py) = chart.backend_coord(&(0.5 * (x0 + x1), 0.0));
            let font = (FONT, LABEL_PX)
                .into_font()
                .color(&BLACK)
                .pos(Pos::new(HPos::Center, VPos::Top));
            body.draw(&Text::new(label.clone(), (px - bx, py - by + 6), font))?;
        }
    }
    if top <= 0.0 {
        axes::no_data_note(&chart.plotting_area().strip_coord_spec())?;
    }
    Ok(())
}

/// Draws [`Histogram`] `o` on an SVG of `size`; checks that the edges are finite, strictly
/// ascending and one more than the counts.
pub fn histogram(o: &Histogram<'_>, size: super::Size) -> Result<String, PlotError> {
    if o.edges.len() != o.counts.len() + 1 || o.counts.is_empty() {
        return Err(PlotError::Input(format!(
            "histogram: {} edges for {} bins, expected one more edge than bins (at least one bin)",
            o.edges.len(),
            o.counts.len()
        )));
    }
    if o.edges.iter().any(|e| !e.is_finite()) || o.edges.windows(2).any(|w| w[1] <= w[0]) {
        return Err(PlotError::Input(
            "histogram: edges must be finite and strictly ascending".into(),
        ));
    }
    super::render(size, |area| draw_histogram(area, o))
}
