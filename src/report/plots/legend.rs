//! Legends drawn beside the plotting area, never on it: a chart splits off a column on its
//! right ([`split_right`]) or a strip below ([`split_below`]) sized to its entries, and
//! [`draw`] writes one swatch and label per [`Entry`] there, so no legend covers data.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::PlotError;
use super::axes::{FONT, LEGEND_PX, text_width};

/// What an entry's swatch looks like.
#[derive(Debug, Clone, Copy)]
pub(super) enum Swatch {
    /// A solid line.
    Line(RGBColor),
    /// A line with a dot (marker charts).
    Marker(RGBColor),
    /// A dot alone (measured points).
    Dot(RGBColor),
    /// A dashed line (reference lines, thresholds).
    Dashed(RGBColor),
    /// A filled square (areas, bars, heat-map classes).
    Fill(RGBColor),
}

/// One legend entry.
#[derive(Debug, Clone)]
pub(super) struct Entry {
    pub label: String,
    pub swatch: Swatch,
}

impl Entry {
    pub fn new(label: impl Into<String>, swatch: Swatch) -> Self {
        Self {
            label: label.into(),
            swatch,
        }
    }
}

const SWATCH_W: i32 = 22;
const GAP: i32 = 6;
const ROW_H: i32 = LEGEND_PX as i32 + 7;

/// Width of a legend column holding `entries` (0 when there are none).
fn column_width(entries: &[Entry]) -> u32 {
    entries
        .iter()
        .map(|e| text_width(&e.label, LEGEND_PX))
        .max()
        .map_or(0, |w| w + (SWATCH_W + 2 * GAP) as u32 + 12)
}

/// Splits `area` into the chart (left) and a legend column (right) wide enough for
/// `entries`, at most 40 % of the width; no column when there are no entries.
pub(super) fn split_right<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[Entry],
) -> (DrawingArea<DB, Shift>, Option<DrawingArea<DB, Shift>>) {
    let w = column_width(entries);
    if w == 0 {
        return (area.clone(), None);
    }
    let (total, _) = area.dim_in_pixel();
    let w = w.min(total * 2 / 5);
    let (chart, legend) = area.split_horizontally(total.saturating_sub(w));
    (chart, Some(legend))
}

/// Splits `area` into the chart (top) and a one-row legend strip (bottom).
pub(super) fn split_below<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[Entry],
) -> (DrawingArea<DB, Shift>, Option<DrawingArea<DB, Shift>>) {
    if entries.is_empty() {
        return (area.clone(), None);
    }
    let (_, h) = area.dim_in_pixel();
    let (chart, legend) = area.split_vertically(h.saturating_sub(ROW_H as u32 + 8));
    (chart, Some(legend))
}

fn swatch<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    s: Swatch,
    x: i32,
    y: i32,
) -> Result<(), PlotError> {
    let line = |c: RGBColor| PathElement::new(vec![(x, y), (x + SWATCH_W, y)], c.stroke_width(2));
    match s {
        Swatch::Line(c) => area.draw(&line(c))?,
        Swatch::Marker(c) => {
            area.draw(&line(c))?;
            area.draw(&Circle::new((x + SWATCH_W / 2, y), 4, c.filled()))?;
        }
        Swatch::Dot(c) => area.draw(&Circle::new((x + SWATCH_W / 2, y), 4, c.filled()))?,
        Swatch::Dashed(c) => {
            for k in 0..3 {
                let x0 = x + k * 8;
                area.draw(&PathElement::new(
                    vec![(x0, y), (x0 + 5, y)],
                    c.stroke_width(2),
                ))?;
            }
        }
        Swatch::Fill(c) => {
            let corners = [(x + 4, y - 6), (x + SWATCH_W - 4, y + 6)];
            area.draw(&Rectangle::new(corners, c.filled()))?;
            area.draw(&Rectangle::new(
                corners,
                RGBColor(120, 120, 120).stroke_width(1),
            ))?;
        }
    }
    Ok(())
}

/// Draws `entries` in a column, starting `top` pixels below the top of `area`.
pub(super) fn draw_column<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[Entry],
    top: i32,
) -> Result<(), PlotError> {
    let font = (FONT, LEGEND_PX)
        .into_font()
        .color(&BLACK)
        .pos(Pos::new(HPos::Left, VPos::Center));
    for (k, e) in entries.iter().enumerate() {
        let y = top + ROW_H / 2 + k as i32 * ROW_H;
        swatch(area, e.swatch, GAP, y)?;
        area.draw(&Text::new(
            e.label.clone(),
            (GAP + SWATCH_W + GAP, y),
            font.clone(),
        ))?;
    }
    Ok(())
}

/// Draws `entries` in one row, centred in `area`.
pub(super) fn draw_row<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[Entry],
) -> Result<(), PlotError> {
    let font = (FONT, LEGEND_PX)
        .into_font()
        .color(&BLACK)
        .pos(Pos::new(HPos::Left, VPos::Center));
    let widths: Vec<i32> = entries
        .iter()
        .map(|e| SWATCH_W + GAP + text_width(&e.label, LEGEND_PX) as i32 + 3 * GAP)
        .collect();
    let (w, h) = area.dim_in_pixel();
    let mut x = ((w as i32 - widths.iter().sum::<i32>()) / 2).max(GAP);
    let y = h as i32 / 2;
    for (e, dx) in entries.iter().zip(widths) {
        swatch(area, e.swatch, x, y)?;
        area.draw(&Text::new(
            e.label.clone(),
            (x + SWATCH_W + GAP, y),
            font.clone(),
        ))?;
        x += dx;
    }
    Ok(())
}
