//! Horizontal waterfall charts in side-by-side panels ([`draw_waterfall_panels`]): each row
//! is a bar from one value to another — a total from zero (blue), or a step that raises
//! (green) or lowers (red) the value — with the total or the step written at its end, dashed
//! connectors between linked steps, a zero line, and one legend strip below. Panels share
//! the value axis. Used for "what the conclusion depends on": from our default to the
//! thesis-like assumptions one step at a time, and each assumption alone.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::PlotError;
use super::axes::{self, FONT, LABEL_PX, TEXT_GREY};
use super::legend::{self, Entry, Swatch};

/// One row: a bar from `from` to `to` (none when either is not finite: a heading row).
#[derive(Debug, Clone, PartialEq)]
pub struct WaterfallRow {
    pub label: String,
    pub from: f64,
    pub to: f64,
    /// A total (drawn from `from`, normally 0, in the total colour, its value written);
    /// otherwise a step (coloured by its sign, the change written).
    pub total: bool,
    /// Draw a dashed connector from the previous row's `to` to this row.
    pub linked: bool,
}

/// One panel: rows from top to bottom.
#[derive(Debug, Clone, PartialEq)]
pub struct WaterfallPanel {
    pub title: String,
    pub rows: Vec<WaterfallRow>,
}

const TOTAL: RGBColor = RGBColor(31, 119, 180);
const UP: RGBColor = RGBColor(44, 160, 44);
const DOWN: RGBColor = RGBColor(214, 39, 40);

/// The panels as an SVG document of `size` (see [`draw_waterfall_panels`]).
pub fn waterfall_panels(
    title: &str,
    x_label: &str,
    panels: &[WaterfallPanel],
    value_label: &dyn Fn(f64) -> String,
    step_label: &dyn Fn(f64) -> String,
    size: super::Size,
) -> Result<String, PlotError> {
    super::render(size, |area| {
        draw_waterfall_panels(area, title, x_label, panels, value_label, step_label)
    })
}

/// Draws `panels` side by side under `title`; the value axis is described by `x_label`,
/// totals are written by `value_label` and steps by `step_label`.
pub fn draw_waterfall_panels<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    x_label: &str,
    panels: &[WaterfallPanel],
    value_label: &dyn Fn(f64) -> String,
    step_label: &dyn Fn(f64) -> String,
) -> Result<(), PlotError> {
    let entries = vec![
        Entry::new("total", Swatch::Fill(TOTAL)),
        Entry::new("raises it", Swatch::Fill(UP)),
        Entry::new("lowers it", Swatch::Fill(DOWN)),
    ];
    let body = axes::title(area, title)?;
    let (grid, legend_area) = legend::split_below(&body, &entries);
    if let Some(l) = &legend_area {
        legend::draw_row(l, &entries)?;
    }
    let values = panels
        .iter()
        .flat_map(|p| p.rows.iter().flat_map(|r| [r.from, r.to]))
        .filter(|v| v.is_finite());
    let Some((lo, hi)) = axes::min_max(values.chain([0.0])) else {
        return axes::no_data_note(&grid);
    };
    if panels.iter().all(|p| p.rows.is_empty()) {
        return axes::no_data_note(&grid);
    }
    let span = if hi > lo { hi - lo } else { 1.0 };
    // Room for the labels at the bars' ends.
    let range = (
        if lo < 0.0 { lo - 0.32 * span } else { 0.0 },
        if hi > 0.0 { hi + 0.32 * span } else { 0.0 },
    );
    let cells = grid.split_evenly((1, panels.len().max(1)));
    let labels = Labels {
        value: value_label,
        step: step_label,
    };
    for (p, cell) in panels.iter().zip(&cells) {
        draw_panel(cell, p, range, x_label, &labels)?;
    }
    Ok(())
}

struct Labels<'a> {
    value: &'a dyn Fn(f64) -> String,
    step: &'a dyn Fn(f64) -> String,
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    p: &WaterfallPanel,
    range: (f64, f64),
    x_label: &str,
    labels: &Labels<'_>,
) -> Result<(), PlotError> {
    let n = p.rows.len().max(1);
    let categories: Vec<String> = p.rows.iter().map(|r| r.label.clone()).collect();
    let mut chart = super::bars::category_chart(area, &p.title, &categories, range, x_label)?;
    let (bx, by) = area.get_base_pixel();
    let mut previous: Option<(f64, f64)> = None;
    for (k, r) in p.rows.iter().enumerate() {
        let top = (n - k) as f64 - 0.18;
        let bottom = (n - k - 1) as f64 + 0.18;
        if !(r.from.is_finite() && r.to.is_finite()) {
            previous = None;
            continue;
        }
        let colour = if r.total {
            TOTAL
        } else if r.to >= r.from {
            UP
        } else {
            DOWN
        };
        chart.draw_series(std::iter::once(Rectangle::new(
            [(r.from, bottom), (r.to, top)],
            colour.filled(),
        )))?;
        if r.linked
            && let Some((x, y)) = previous
        {
            chart.draw_series(DashedLineSeries::new(
                [(x, y), (x, top)],
                3,
                3,
                TEXT_GREY.stroke_width(1),
            ))?;
        }
        previous = Some((r.to, bottom));
        // The label sits beyond the bar's end in the direction it grows; a step that lowers
        // the value is labelled left of its left end.
        let (text, right) = if r.total {
            ((labels.value)(r.to), r.to >= 0.0)
        } else {
            ((labels.step)(r.to - r.from), r.to >= r.from)
        };
        let anchor = if right { HPos::Left } else { HPos::Right };
        let dx = if right { 4 } else { -4 };
        let font = (FONT, LABEL_PX)
            .into_font()
            .color(&BLACK)
            .pos(Pos::new(anchor, VPos::Center));
        let c = chart.backend_coord(&(r.to, 0.5 * (top + bottom)));
        area.draw(&Text::new(text, (c.0 - bx + dx, c.1 - by), font))?;
    }
    chart.draw_series(std::iter::once(PathElement::new(
        vec![(0.0, 0.0), (0.0, n as f64)],
        BLACK.stroke_width(1),
    )))?;
    Ok(())
}
