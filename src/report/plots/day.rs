//! Charts over one drive day:
//! - [`draw_speed_and_load`]: speed on the left axis, the service load as a filled step area
//!   on the right axis;
//! - [`draw_soc_panels`]: small multiples, one panel per design, each with its SOC over the
//!   day and its two controller thresholds SOC_low and SOC_high as dashed lines.
//!
//! Time is shown in minutes for days up to 2 h, in hours otherwise (the axis says which).
//! Legends go in a strip below the panels.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::PlotError;
use super::axes::{
    self, Axis, DESC_PX, FONT, LABEL_PX, X_LABEL_AREA, Y_LABEL_AREA, min_max, padded, palette,
    tick_target, time_unit,
};
use super::geometry::{Rect, clip_polylines, decimate};
use super::legend::{self, Entry, Swatch};

/// A range starting at min(0, data) with 25 % headroom above the data.
fn with_headroom(max: Option<(f64, f64)>, floor: f64) -> (f64, f64) {
    let (lo, hi) = max.map_or((0.0, floor), |m| (m.0.min(0.0), m.1.max(0.0)));
    let hi = if hi > lo { hi } else { floor };
    (lo, lo + (hi - lo) * 1.25)
}

/// Draws a drive day: speed (km/h, left axis, blue line) and service load (W, right axis,
/// orange filled step area: `load_w[i]` holds from `time_s[i]` to `time_s[i + 1]`).
/// The three slices have equal lengths (checked by the caller).
pub fn draw_speed_and_load<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    time_s: &[f64],
    speed_kmh: &[f64],
    load_w: &[f64],
) -> Result<(), PlotError> {
    let t_range = min_max(time_s.iter().copied());
    let (unit_s, unit) = time_unit(t_range);
    let t = |s: f64| s / unit_s;
    let speed: Vec<Option<(f64, f64)>> = time_s
        .iter()
        .zip(speed_kmh)
        .map(|(&ts, &v)| (ts.is_finite() && v.is_finite()).then(|| (t(ts), v)))
        .collect();
    let load: Vec<(f64, f64)> = time_s
        .iter()
        .zip(load_w)
        .filter(|(ts, l)| ts.is_finite() && l.is_finite())
        .map(|(&ts, &l)| (t(ts), l))
        .collect();
    let any_data = speed.iter().any(Option::is_some) || !load.is_empty();
    let x_range = match t_range {
        Some((lo, hi)) if hi > lo => (t(lo), t(hi)),
        Some((lo, hi)) => padded(t(lo), t(hi), 0.0),
        None => (0.0, 1.0),
    };
    let s_range = with_headroom(min_max(speed.iter().flatten().map(|p| p.1)), 10.0);
    let l_range = with_headroom(min_max(load.iter().map(|p| p.1)), 100.0);

    let (speed_colour, load_colour) = (palette(0), palette(1));
    let entries = [
        Entry::new("Speed (left axis)", Swatch::Line(speed_colour)),
        Entry::new(
            "Service load (right axis)",
            Swatch::Fill(axes::tint(load_colour, 0.45)),
        ),
    ];
    let body = axes::title(area, title)?;
    let (chart_area, legend_area) = legend::split_below(&body, &entries);
    if let Some(l) = &legend_area {
        legend::draw_row(l, &entries)?;
    }
    let (w, h) = chart_area.dim_in_pixel();
    let plot_w = w.saturating_sub(2 * Y_LABEL_AREA + 20);
    let plot_h = h.saturating_sub(X_LABEL_AREA + 20);
    let x_axis = Axis::linear(x_range.0, x_range.1, tick_target(plot_w, 90), false);
    let s_axis = Axis::linear(s_range.0, s_range.1, tick_target(plot_h, 40), false);
    let l_axis = Axis::linear(l_range.0, l_range.1, tick_target(plot_h, 40), false);

    let mut chart = ChartBuilder::on(&chart_area)
        .margin(10)
        .x_label_area_size(X_LABEL_AREA)
        .y_label_area_size(Y_LABEL_AREA)
        .right_y_label_area_size(Y_LABEL_AREA)
        .build_cartesian_2d(x_axis.coord(), s_axis.coord())?
        .set_secondary_coord(x_axis.coord(), l_axis.coord());
    let xf = |v: &f64| x_axis.label(*v);
    let sf = |v: &f64| s_axis.label(*v);
    axes::mesh(
        &mut chart,
        &axes::desc("Time", unit),
        &axes::desc("Speed", "km/h"),
        &xf,
        &sf,
        true,
    )?;
    let lf = |v: &f64| l_axis.label(*v);
    chart
        .configure_secondary_axes()
        .y_desc(axes::desc("Service load", "W"))
        .y_label_formatter(&lf)
        .label_style((FONT, LABEL_PX))
        .axis_desc_style((FONT, DESC_PX))
        .draw()?;

    // Load as a step area: compress runs of equal values, then make the steps.
    let mut steps: Vec<(f64, f64)> = Vec::new();
    for (i, &(x, l)) in load.iter().enumerate() {
        match steps.last() {
            Some(&(_, prev)) if prev == l && i + 1 < load.len() => continue,
            Some(&(_, prev)) => {
                steps.push((x, prev));
                steps.push((x, l));
            }
            None => steps.push((x, l)),
        }
    }
    let baseline = l_range.0.max(0.0).min(l_range.1);
    let l_rect = Rect::of(&x_axis, &l_axis);
    steps.retain(|p| l_rect.contains(*p));
    chart.draw_secondary_series(
        AreaSeries::new(
            steps.iter().copied(),
            baseline,
            load_colour.mix(0.3).filled(),
        )
        .border_style(load_colour.stroke_width(1)),
    )?;
    let s_rect = Rect::of(&x_axis, &s_axis);
    for line in clip_polylines(speed.iter().copied(), &s_rect) {
        let line = decimate(&line, plot_w.max(50) as usize);
        chart.draw_series(LineSeries::new(line, speed_colour.stroke_width(1)))?;
    }
    if !any_data {
        axes::no_data_note(&chart.plotting_area().strip_coord_spec())?;
    }
    Ok(())
}

/// One panel of [`draw_soc_panels`]: a design's SOC over the day and its thresholds.
#[derive(Debug, Clone, PartialEq)]
pub struct SocPanel {
    /// The panel's title, e.g. `EV12_8DA_A ×2`.
    pub label: String,
    /// `(t_s, soc)` samples, ascending in time.
    pub points: Vec<(f64, f64)>,
    /// The controller's thresholds, drawn dashed.
    pub soc_low: f64,
    pub soc_high: f64,
}

const SOC_COLOUR: RGBColor = RGBColor(31, 119, 180);
const HIGH_COLOUR: RGBColor = RGBColor(44, 160, 44);
const LOW_COLOUR: RGBColor = RGBColor(214, 39, 40);

/// Draws one panel per [`SocPanel`] in a grid of up to three columns, SOC from 0 to 1, with
/// one legend strip below.
pub fn draw_soc_panels<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    panels: &[SocPanel],
) -> Result<(), PlotError> {
    let entries = [
        Entry::new("SOC", Swatch::Line(SOC_COLOUR)),
        Entry::new("SOC_high (stop charging)", Swatch::Dashed(HIGH_COLOUR)),
        Entry::new("SOC_low (start charging)", Swatch::Dashed(LOW_COLOUR)),
    ];
    let body = axes::title(area, title)?;
    let (grid, legend_area) = legend::split_below(&body, &entries);
    if let Some(l) = &legend_area {
        legend::draw_row(l, &entries)?;
    }
    if panels.is_empty() {
        return axes::no_data_note(&grid);
    }
    let cols = panels.len().min(3);
    let rows = panels.len().div_ceil(cols);
    let cells = grid.split_evenly((rows, cols));
    let t_all = min_max(panels.iter().flat_map(|p| p.points.iter().map(|q| q.0)));
    let (unit_s, unit) = time_unit(t_all);
    let x_range = match t_all {
        Some((lo, hi)) if hi > lo => (lo / unit_s, hi / unit_s),
        _ => (0.0, 1.0),
    };
    for (p, cell) in panels.iter().zip(&cells) {
        let (w, h) = cell.dim_in_pixel();
        let x_axis = Axis::linear(
            x_range.0,
            x_range.1,
            tick_target(w.saturating_sub(90), 70),
            false,
        );
        let y_axis = Axis::linear(0.0, 1.0, tick_target(h.saturating_sub(70), 35), false);
        let mut chart = ChartBuilder::on(cell)
            .caption(&p.label, (FONT, DESC_PX))
            .margin(6)
            .margin_right(14)
            .x_label_area_size(44)
            .y_label_area_size(50)
            .build_cartesian_2d(x_axis.coord(), y_axis.coord())?;
        let xf = |v: &f64| x_axis.label(*v);
        let yf = |v: &f64| y_axis.label(*v);
        axes::mesh(&mut chart, &axes::desc("Time", unit), "SOC", &xf, &yf, true)?;
        let rect = Rect::of(&x_axis, &y_axis);
        for (y, c) in [(p.soc_high, HIGH_COLOUR), (p.soc_low, LOW_COLOUR)] {
            if y.is_finite() && (0.0..=1.0).contains(&y) {
                chart.draw_series(DashedLineSeries::new(
                    vec![(rect.x0, y), (rect.x1, y)],
                    6,
                    4,
                    c.stroke_width(2),
                ))?;
            }
        }
        let pts = p
            .points
            .iter()
            .map(|&(t, s)| (t.is_finite() && s.is_finite()).then_some((t / unit_s, s)));
        let lines = clip_polylines(pts, &rect);
        if lines.is_empty() {
            axes::no_data_note(&chart.plotting_area().strip_coord_spec())?;
        }
        for line in lines {
            let line = decimate(&line, w.max(50) as usize);
            chart.draw_series(LineSeries::new(line, SOC_COLOUR.stroke_width(2)))?;
        }
    }
    Ok(())
}
