//! Horizontal waterfall charts in panels one above the other ([`draw_waterfall_panels`]): each row
//! is a bar from one value to another — a total from zero (blue), or a step that raises
//! (green) or lowers (red) the value — with the total or the step written at its end
//! (beyond it, inside the bar or beyond its other end: never across the zero line or out of
//! the chart, see `LabelPlace`; a step that changes nothing reads "no change"), dashed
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

/// Draws `panels` one above the other under `title`; the value axis is described by `x_label`,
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
    // Panels one above the other: each gets the full width for its labels.
    let cells = grid.split_evenly((panels.len().max(1), 1));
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
    let mut chart =
        super::bars::category_chart(area, &p.title, &categories, range, x_label, labels.value)?;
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
        let text = if r.total {
            (labels.value)(r.to)
        } else {
            (labels.step)(r.to - r.from)
        };
        let y = 0.5 * (top + bottom);
        let px = |v: f64| chart.backend_coord(&(v, y)).0 - bx;
        let bar = (px(r.from.min(r.to)), px(r.from.max(r.to)));
        let flat =
            bar.1 - bar.0 < 1 && !r.total && !text.bytes().any(|b| b.is_ascii_digit() && b != b'0');
        let (text, colour) = if flat {
            ("no change".to_string(), TEXT_GREY)
        } else {
            (text, BLACK)
        };
        let grows_right = if r.total { r.to >= 0.0 } else { r.to >= r.from };
        let place = LabelPlace {
            bar,
            zero: px(0.0),
            plot: (px(range.0), px(range.1)),
            width: axes::text_width(&text, LABEL_PX) as i32,
        };
        let (x, anchor, inside) = place.choose(grows_right);
        let font = (FONT, LABEL_PX)
            .into_font()
            .color(if inside { &WHITE } else { &colour })
            .pos(Pos::new(anchor, VPos::Center));
        let cy = chart.backend_coord(&(r.to, y)).1 - by;
        area.draw(&Text::new(text, (x, cy), font))?;
    }
    chart.draw_series(std::iter::once(PathElement::new(
        vec![(0.0, 0.0), (0.0, n as f64)],
        BLACK.stroke_width(1),
    )))?;
    Ok(())
}

/// Where a bar's value label goes, in px of the panel: beyond the bar's end in the
/// direction it grows, else inside the bar when it fits, else beyond its other end; never
/// across the zero line or out of the plotting area (the first place that keeps both wins;
/// with none, the first).
struct LabelPlace {
    /// The bar's left and right ends.
    bar: (i32, i32),
    zero: i32,
    /// The plotting area's left and right edges.
    plot: (i32, i32),
    width: i32,
}

const PAD: i32 = 4;

impl LabelPlace {
    /// `(x, anchor, inside)`: the text's anchor point and side, and whether it sits inside
    /// the bar (written in white).
    fn choose(&self, grows_right: bool) -> (i32, HPos, bool) {
        let (l, r) = self.bar;
        let right = (r + PAD, HPos::Left, false, (r + PAD, r + PAD + self.width));
        let left = (l - PAD, HPos::Right, false, (l - PAD - self.width, l - PAD));
        let mid = (l + r) / 2;
        let inside = (
            mid,
            HPos::Center,
            true,
            (mid - self.width / 2, mid + self.width / 2),
        );
        let fits_inside = r - l >= self.width + 2 * PAD;
        let mut order = if grows_right {
            vec![right, left]
        } else {
            vec![left, right]
        };
        if fits_inside {
            order.insert(1, inside);
        }
        let ok = |(a, b): (i32, i32)| {
            a >= self.plot.0 && b <= self.plot.1 && !(a < self.zero && self.zero < b)
        };
        let best = order.iter().find(|c| ok(c.3)).unwrap_or(&order[0]);
        (best.0, best.1, best.2)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_keep_off_the_zero_line_and_inside_the_chart() {
        // A rise ending just left of zero: the label would cross zero to its right, so it
        // goes inside the bar (it fits) rather than across the axis.
        let p = LabelPlace {
            bar: (100, 190),
            zero: 200,
            plot: (0, 400),
            width: 50,
        };
        let (x, a, inside) = p.choose(true);
        assert!(inside && matches!(a, HPos::Center) && x == 145);
        // A short bar: beyond its other end.
        let p = LabelPlace {
            bar: (170, 190),
            ..p
        };
        assert!(matches!(p.choose(true), (166, HPos::Right, false)));
        // A fall near the left edge: beyond its right end.
        let p = LabelPlace {
            bar: (10, 30),
            zero: 300,
            plot: (0, 400),
            width: 50,
        };
        assert!(matches!(p.choose(false), (34, HPos::Left, false)));
    }
}
