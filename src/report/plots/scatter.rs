//! Scatter plots ([`Scatter`], drawn by [`draw_scatter`]): points in groups (a colour and a
//! legend entry each, in a strip below the chart), markers sized by a weight (e.g. the vehicles a fleet entry stands
//! for), an optional label beside each point (below or above it where that is taken, left
//! out where all three are), and a dashed zero line when the y range
//! crosses zero.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::PlotError;
use super::axes::{self, FONT, LABEL_PX, LEGEND_PX, min_max, padded, palette};
use super::frame::{Frame, Scale};
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// One point.
#[derive(Debug, Clone, PartialEq)]
pub struct ScatterPoint {
    pub x: f64,
    pub y: f64,
    /// Index into [`Scatter::groups`].
    pub group: usize,
    /// Marker area ∝ weight (1 = the smallest marker).
    pub weight: f64,
    /// Written beside the point (empty: none).
    pub label: String,
}

/// A scatter plot.
#[derive(Debug, Clone, Copy)]
pub struct Scatter<'a> {
    pub title: &'a str,
    pub x_label: &'a str,
    pub y_label: &'a str,
    /// Group names (legend), in colour order.
    pub groups: &'a [String],
    pub points: &'a [ScatterPoint],
}

/// Legend rows of `(group, x offset)` wrapped to the width of `area`, and the split-off
/// strip below the chart that holds them (none without groups).
#[allow(clippy::type_complexity)]
fn legend_below<'g, DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    groups: &'g [String],
) -> (
    DrawingArea<DB, Shift>,
    Option<(DrawingArea<DB, Shift>, Vec<Vec<(usize, &'g str, i32)>>)>,
) {
    if groups.is_empty() {
        return (area.clone(), None);
    }
    let (w, h) = area.dim_in_pixel();
    let mut rows: Vec<Vec<(usize, &str, i32)>> = vec![Vec::new()];
    let mut x = 0;
    for (i, g) in groups.iter().enumerate() {
        let dx = 18 + axes::text_width(g, LEGEND_PX) as i32 + 18;
        if x + dx > w as i32 - 20 && x > 0 {
            rows.push(Vec::new());
            x = 0;
        }
        if let Some(r) = rows.last_mut() {
            r.push((i, g.as_str(), x));
        }
        x += dx;
    }
    let strip = (rows.len() as u32 * ROW_PX + 8).min(h / 3);
    let (chart, legend) = area.split_vertically(h.saturating_sub(strip));
    (chart, Some((legend, rows)))
}

const ROW_PX: u32 = LEGEND_PX + 7;

fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    rows: &[Vec<(usize, &str, i32)>],
) -> Result<(), PlotError> {
    let font = (FONT, LEGEND_PX)
        .into_font()
        .color(&BLACK)
        .pos(Pos::new(HPos::Left, VPos::Center));
    let (w, _) = area.dim_in_pixel();
    for (k, row) in rows.iter().enumerate() {
        let width = row.last().map_or(0, |(_, g, x)| {
            x + 18 + axes::text_width(g, LEGEND_PX) as i32
        });
        let x0 = ((w as i32 - width) / 2).max(4);
        let y = 4 + k as i32 * ROW_PX as i32 + ROW_PX as i32 / 2;
        for &(i, g, x) in row {
            area.draw(&Circle::new((x0 + x + 5, y), 5, palette(i).filled()))?;
            area.draw(&Text::new(g.to_string(), (x0 + x + 16, y), font.clone()))?;
        }
    }
    Ok(())
}

/// Marker radius of a point of `weight`, px: 4 px for 1, growing with √weight, at most 14.
fn radius(weight: f64) -> i32 {
    (4.0 * weight.max(1.0).sqrt()).clamp(4.0, 14.0).round() as i32
}

/// Draws `o` on `area` (groups checked by [`fn@super::scatter`]): title, legend strip below,
/// the chart in the rest.
pub fn draw_scatter<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    o: &Scatter<'_>,
) -> Result<(), PlotError> {
    let pts: Vec<&ScatterPoint> = o
        .points
        .iter()
        .filter(|p| p.x.is_finite() && p.y.is_finite())
        .collect();
    let body = axes::title(area, o.title)?;
    let (chart_area, legend_area) = legend_below(&body, o.groups);
    if let Some((l, rows)) = &legend_area {
        draw_legend(l, rows)?;
    }
    let xr = match min_max(pts.iter().map(|p| p.x)) {
        Some((lo, hi)) => padded(lo, hi, 0.08),
        None => (0.0, 1.0),
    };
    let yr = match min_max(pts.iter().map(|p| p.y).chain([0.0])) {
        Some((lo, hi)) => padded(lo, hi, 0.1),
        None => (0.0, 1.0),
    };
    let mut frame = Frame::new(&chart_area, Scale::new(xr, 90), Scale::new(yr, 45), 0)?;
    frame.mesh(o.x_label, o.y_label)?;
    let (x_axis, chart) = (&frame.x, &mut frame.chart);
    if yr.0 < 0.0 && yr.1 > 0.0 {
        chart.draw_series(DashedLineSeries::new(
            vec![(x_axis.lo, 0.0), (x_axis.hi, 0.0)],
            8,
            5,
            RGBColor(60, 60, 60).stroke_width(1),
        ))?;
    }
    if pts.is_empty() {
        return axes::no_data_note(&chart.plotting_area().strip_coord_spec());
    }
    // Heavier points first, so that small ones stay visible on top.
    let mut order = pts.clone();
    order.sort_by(|a, b| b.weight.total_cmp(&a.weight));
    for p in &order {
        let c = palette(p.group);
        chart.draw_series(std::iter::once(Circle::new(
            (p.x, p.y),
            radius(p.weight),
            c.mix(0.75).filled(),
        )))?;
        chart.draw_series(std::iter::once(Circle::new(
            (p.x, p.y),
            radius(p.weight),
            c.stroke_width(1),
        )))?;
    }
    let (pw, _) = chart.plotting_area().dim_in_pixel();
    let (bx, by) = chart_area.get_base_pixel();
    // Labels right of their point (left near the right edge), else below or above it; a
    // label that would cover one already written is left out (the table names every entry).
    let mut placed: Vec<[i32; 4]> = Vec::new();
    let lh = LABEL_PX as i32 + 2;
    for p in &pts {
        if p.label.is_empty() {
            continue;
        }
        let (px, py) = chart.backend_coord(&(p.x, p.y));
        let r = radius(p.weight);
        let tw = axes::text_width(&p.label, LABEL_PX) as i32;
        let right_edge = chart.plotting_area().get_base_pixel().0 + pw as i32;
        let x = if px + r + 4 + tw > right_edge {
            px - r - 4 - tw
        } else {
            px + r + 4
        };
        let top = py - lh / 2;
        let candidates = [
            [x, top, x + tw, top + lh],
            [px - tw / 2, py + r + 2, px + tw / 2, py + r + 2 + lh],
            [px - tw / 2, py - r - 2 - lh, px + tw / 2, py - r - 2],
        ];
        let free = |b: &[i32; 4]| {
            !placed
                .iter()
                .any(|q| b[0] < q[2] && q[0] < b[2] && b[1] < q[3] && q[1] < b[3])
        };
        let Some(b) = candidates.iter().find(|b| free(b)) else {
            continue;
        };
        placed.push(*b);
        let font = (FONT, LABEL_PX).into_font().color(&RGBColor(50, 50, 50));
        chart_area.draw(&Text::new(
            p.label.clone(),
            (b[0] - bx, b[1] - by + 1),
            font,
        ))?;
    }
    Ok(())
}
