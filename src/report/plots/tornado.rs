//! Tornado charts ([`Tornado`], drawn by [`draw_tornado`]): one-at-a-time sensitivities as
//! horizontal bars from a nominal output to the output with one input at its low value and at
//! its high value, the widest swing on top, each input named on the left and its low and high
//! values written at the bar ends (the shorter bar's, when both lie on one side, beside the
//! nominal on the free side: never on a bar); the nominal is a
//! vertical line, and the legend a strip below the chart.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::PlotError;
use super::axes::{
    self, Axis, DESC_PX, FONT, LABEL_PX, X_LABEL_AREA, min_max, padded, palette, text_width,
    tick_target,
};
use super::legend::{self, Entry, Swatch};

/// One bar of a tornado chart: the output with one input at its low and at its high value.
#[derive(Debug, Clone, PartialEq)]
pub struct TornadoBar {
    /// The input, e.g. `T_R`.
    pub label: String,
    /// Output with the input at its low / high value.
    pub at_low: f64,
    pub at_high: f64,
    /// The low / high input values as text, drawn at the bar ends.
    pub low_text: String,
    pub high_text: String,
}

/// A tornado chart.
#[derive(Debug, Clone, Copy)]
pub struct Tornado<'a> {
    pub title: &'a str,
    /// The output's axis description, `Quantity [unit]` ([`axes::desc`]).
    pub x_label: &'a str,
    /// The output with every input at its nominal value.
    pub nominal: f64,
    /// In any order; drawn widest swing first.
    pub bars: &'a [TornadoBar],
    /// Legend labels of the low-value bars, the high-value bars and the nominal line.
    pub low_label: &'a str,
    pub high_label: &'a str,
    pub nominal_label: &'a str,
}

const NOMINAL: RGBColor = RGBColor(0, 0, 0);

/// Draws `o` on `area`: title, legend strip below, input names on the left.
pub fn draw_tornado<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    o: &Tornado<'_>,
) -> Result<(), PlotError> {
    let (low, high) = (palette(0), palette(1));
    let entries = [
        Entry::new(o.low_label, Swatch::Fill(low)),
        Entry::new(o.high_label, Swatch::Fill(high)),
        Entry::new(o.nominal_label, Swatch::Line(NOMINAL)),
    ];
    let body = axes::title(area, o.title)?;
    let (chart_area, legend_area) = legend::split_below(&body, &entries);
    if let Some(l) = &legend_area {
        legend::draw_row(l, &entries)?;
    }
    let swing = |t: &TornadoBar| (t.at_high - t.at_low).abs();
    let mut bars: Vec<&TornadoBar> = o.bars.iter().collect();
    bars.sort_by(|p, q| swing(q).total_cmp(&swing(p)));
    let n = bars.len().max(1);

    let (w, _) = chart_area.dim_in_pixel();
    let label_w = (bars
        .iter()
        .map(|t| text_width(&t.label, LABEL_PX))
        .max()
        .unwrap_or(20)
        + 14)
        .min(w * 2 / 5);
    // Room beyond the bars' ends for the input values written there.
    let values = bars.iter().flat_map(|t| [t.at_low, t.at_high]);
    let (lo, hi) = padded_or_unit(min_max(values.chain([o.nominal])));
    let text_px = bars
        .iter()
        .flat_map(|t| [&t.low_text, &t.high_text])
        .map(|s| text_width(s, LABEL_PX) as f64 + 8.0)
        .fold(0.0, f64::max);
    let plot_px = w.saturating_sub(label_w + 30) as f64;
    let room = if plot_px > 3.0 * text_px {
        text_px * (hi - lo) / (plot_px - 2.0 * text_px)
    } else {
        0.3 * (hi - lo)
    };
    let x_axis = Axis::linear(lo - room, hi + room, tick_target(plot_px as u32, 80), false);
    let mut y_axis = Axis::bare(0.0, n as f64);
    y_axis.ticks = (0..bars.len()).map(|k| (n - 1 - k) as f64 + 0.5).collect();
    y_axis.labels = bars.iter().map(|t| t.label.clone()).collect();

    let mut chart = ChartBuilder::on(&chart_area)
        .margin(10)
        .margin_right(16)
        .x_label_area_size(X_LABEL_AREA)
        .y_label_area_size(label_w)
        .build_cartesian_2d(x_axis.coord(), y_axis.coord())?;
    let xf = |v: &f64| x_axis.label(*v);
    let yf = |v: &f64| y_axis.label(*v);
    chart
        .configure_mesh()
        .x_desc(o.x_label)
        .x_label_formatter(&xf)
        .y_label_formatter(&yf)
        .label_style((FONT, LABEL_PX))
        .axis_desc_style((FONT, DESC_PX))
        .disable_y_mesh()
        .bold_line_style(axes::GRID_BOLD)
        .light_line_style(axes::GRID_LIGHT)
        .draw()?;
    if bars.is_empty() {
        return axes::no_data_note(&chart.plotting_area().strip_coord_spec());
    }

    let (bx, by) = chart_area.get_base_pixel();
    for (k, t) in bars.iter().enumerate() {
        let top = (n - k) as f64 - 0.18;
        let bottom = (n - k - 1) as f64 + 0.18;
        let mut ends = [
            (t.at_low, low, &t.low_text),
            (t.at_high, high, &t.high_text),
        ];
        // The longer bar first, so that a shorter one on the same side stays visible.
        ends.sort_by(|a, b| (b.0 - o.nominal).abs().total_cmp(&(a.0 - o.nominal).abs()));
        for (v, colour, _) in ends.iter().filter(|e| e.0.is_finite()) {
            chart.draw_series(std::iter::once(Rectangle::new(
                [(o.nominal, bottom), (*v, top)],
                colour.filled(),
            )))?;
        }
        let outer = ends[0].0;
        for (k, (v, _, text)) in ends.iter().enumerate().filter(|e| e.1.0.is_finite()) {
            let mut right = *v >= o.nominal;
            // The shorter bar's value, on the same side as the longer one, goes beside the
            // nominal line on the free side: never on a bar.
            if k == 1 && right == (outer >= o.nominal) && outer.is_finite() {
                right = !right;
            }
            let at = if right == (*v >= o.nominal) {
                *v
            } else {
                o.nominal
            };
            let (anchor, dx) = if right {
                (HPos::Left, 4)
            } else {
                (HPos::Right, -4)
            };
            let font = (FONT, LABEL_PX)
                .into_font()
                .color(&BLACK)
                .pos(Pos::new(anchor, VPos::Center));
            let (px, py) = chart.backend_coord(&(at, 0.5 * (top + bottom)));
            chart_area.draw(&Text::new(text.to_string(), (px - bx + dx, py - by), font))?;
        }
    }
    if o.nominal.is_finite() {
        chart.draw_series(std::iter::once(PathElement::new(
            vec![(o.nominal, 0.0), (o.nominal, n as f64)],
            NOMINAL.stroke_width(1),
        )))?;
    }
    Ok(())
}

/// `lo..hi` padded by 5 % (a zero span widened), or `0..1` without values.
fn padded_or_unit(r: Option<(f64, f64)>) -> (f64, f64) {
    r.map_or((0.0, 1.0), |(lo, hi)| padded(lo, hi, 0.05))
}
