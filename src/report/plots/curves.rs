//! Measured points with fitted curves ([`PointsAndCurves`], drawn by
//! [`draw_points_and_curves`]), e.g. the generator's bench points and its fitted max-current
//! and efficiency tables against speed (thesis Figs. 5-8, 5-9).
//!
//! Point series are translucent dots, curve series lines (broken at non-finite points) with a
//! marker on every breakpoint; the `i`-th point series and the `i`-th curve share a colour, so
//! that a fit sits on its data. The y axis always includes zero; the legend is a column beside
//! the chart.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::axes::{self, min_max, padded, palette};
use super::frame::{Frame, Scale};
use super::geometry::clip_polylines;
use super::legend::{self, Entry, Swatch};
use super::{PlotError, Series};

/// Measured points and fitted curves over one pair of axes.
#[derive(Debug, Clone, Copy)]
pub struct PointsAndCurves<'a> {
    pub title: &'a str,
    /// Axis descriptions, `Quantity [unit]` ([`axes::desc`]).
    pub x_label: &'a str,
    pub y_label: &'a str,
    /// Measured points, one series per colour (no line between them).
    pub points: &'a [Series],
    /// Fitted curves, in the same colours as the point series in order.
    pub curves: &'a [Series],
}

/// Opacity of the measured points (they pile up at a bench speed).
const POINT_ALPHA: f64 = 0.55;

/// Draws `o` on `area`: title, legend column on the right, the chart in the rest.
pub fn draw_points_and_curves<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    o: &PointsAndCurves<'_>,
) -> Result<(), PlotError> {
    let finite = |s: &Series| -> Vec<(f64, f64)> {
        s.points
            .iter()
            .copied()
            .filter(|p| p.0.is_finite() && p.1.is_finite())
            .collect()
    };
    let points: Vec<Vec<(f64, f64)>> = o.points.iter().map(finite).collect();
    let curves: Vec<Vec<(f64, f64)>> = o.curves.iter().map(finite).collect();
    let all = || points.iter().chain(&curves).flatten();
    let x_range = match min_max(all().map(|p| p.0)) {
        Some((lo, hi)) => padded(lo, hi, 0.05),
        None => (0.0, 1.0),
    };
    let y_range = match min_max(all().map(|p| p.1).chain([0.0])) {
        Some((lo, hi)) => {
            let (a, b) = padded(lo, hi, 0.05);
            (if lo < 0.0 { a } else { 0.0 }, b)
        }
        None => (0.0, 1.0),
    };

    let point_colour = |i: usize| axes::tint(palette(i), POINT_ALPHA);
    let mut entries: Vec<Entry> = o
        .points
        .iter()
        .enumerate()
        .map(|(i, s)| Entry::new(s.label.clone(), Swatch::Dot(point_colour(i))))
        .collect();
    entries.extend(
        o.curves
            .iter()
            .enumerate()
            .map(|(i, s)| Entry::new(s.label.clone(), Swatch::Marker(palette(i)))),
    );
    let body = axes::title(area, o.title)?;
    let (chart_area, legend_area) = legend::split_right(&body, &entries);
    if let Some(l) = &legend_area {
        legend::draw_column(l, &entries, 10)?;
    }

    let mut frame = Frame::new(
        &chart_area,
        Scale::new(x_range, 90),
        Scale::new(y_range, 45),
        0,
    )?;
    frame.mesh(o.x_label, o.y_label)?;
    let rect = frame.rect();
    let chart = &mut frame.chart;
    for (i, pts) in points.iter().enumerate() {
        let c = palette(i).mix(POINT_ALPHA);
        chart.draw_series(
            pts.iter()
                .filter(|p| rect.contains(**p))
                .map(|&p| Circle::new(p, 3, c.filled())),
        )?;
    }
    for (i, (pts, s)) in curves.iter().zip(o.curves).enumerate() {
        let c = palette(i);
        let gapped = s
            .points
            .iter()
            .map(|&p| (p.0.is_finite() && p.1.is_finite()).then_some(p));
        for line in clip_polylines(gapped, &rect) {
            chart.draw_series(LineSeries::new(line, c.stroke_width(2)))?;
        }
        chart.draw_series(
            pts.iter()
                .filter(|p| rect.contains(**p))
                .map(|&p| Circle::new(p, 4, c.filled())),
        )?;
    }
    if all().next().is_none() {
        axes::no_data_note(&chart.plotting_area().strip_coord_spec())?;
    }
    Ok(())
}
