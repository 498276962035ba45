//! Line and marker charts ([`XyPlot`], drawn by [`draw_xy`]): several [`Series`] against a
//! linear x axis, a linear y axis or plotters' `log_scale()`, dashed horizontal reference
//! lines, and the legend in a column beside the plotting area. Long lines (thousands of points,
//! e.g. a logged day) are thinned to a few points per pixel column, keeping their extremes.
//!
//! Points are handled in "plot space" (log10 of y on a log axis) for ranges and clipping, and
//! mapped back to data values when drawn on the log coordinate.

use plotters::coord::Shift;
use plotters::coord::ranged1d::{Ranged, ValueFormatter};
use plotters::prelude::*;

use super::axes::{
    self, Axis, Tk, X_LABEL_AREA, Y_LABEL_AREA, fmt_log_value, log_range, min_max, padded, palette,
    ref_line, tick_target,
};
use super::frame::{self, Frame};
use super::geometry::{Rect, clip_polylines, decimate};
use super::legend::{self, Entry, Swatch};
use super::{PlotError, Series, YScale};

/// A line or marker chart.
#[derive(Debug, Clone, Copy)]
pub struct XyPlot<'a> {
    pub title: &'a str,
    /// Axis descriptions, `Quantity [unit]` ([`axes::desc`]).
    pub x_label: &'a str,
    pub y_label: &'a str,
    pub series: &'a [Series],
    /// Horizontal reference lines `(label, y)`, dashed across the chart, in the legend.
    pub hlines: &'a [(String, f64)],
    pub y_scale: YScale,
    /// The y range exactly (lines outside it are clipped), or `None` for the data's range
    /// with 5 % padding (whole decades on a log axis).
    pub y_range: Option<(f64, f64)>,
    /// Circle markers on every point and integer x ticks (e.g. J against the bank count); x
    /// on a log axis (ticks at 1, 2, 3, 5, 10, …) when the counts span 16× or more.
    pub markers: bool,
}

/// Draws `o` on `area`: title, legend column on the right, the chart in the rest.
pub fn draw_xy<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    o: &XyPlot<'_>,
) -> Result<(), PlotError> {
    let log = o.y_scale == YScale::Log10;
    let ty = |y: f64| -> Option<f64> {
        if !y.is_finite() || (log && y <= 0.0) {
            None
        } else if log {
            Some(y.log10())
        } else {
            Some(y)
        }
    };
    let plotted: Vec<Vec<Option<(f64, f64)>>> = o
        .series
        .iter()
        .map(|s| {
            s.points
                .iter()
                .map(|p| p.0.is_finite().then(|| ty(p.1).map(|y| (p.0, y))).flatten())
                .collect()
        })
        .collect();
    // Counts over a wide range (J against 1 to 61 banks) go on a log x axis, so that the
    // optima at a few banks do not crowd into a corner.
    let x_log = o.markers
        && matches!(min_max(plotted.iter().flatten().flatten().map(|p| p.0)),
            Some((lo, hi)) if lo >= 1.0 && hi / lo >= 16.0);
    let plotted: Vec<Vec<Option<(f64, f64)>>> = if x_log {
        plotted
            .into_iter()
            .map(|s| {
                s.into_iter()
                    .map(|p| p.map(|(x, y)| (x.log10(), y)))
                    .collect()
            })
            .collect()
    } else {
        plotted
    };
    let hlines: Vec<Option<f64>> = o.hlines.iter().map(|(_, y)| ty(*y)).collect();
    let (x_range, y_range) = ranges(o, &plotted, &hlines, x_log)?;
    let entries = legend_entries(o);
    let body = axes::title(area, o.title)?;
    let (chart_area, legend_area) = legend::split_right(&body, &entries);
    if let Some(l) = &legend_area {
        legend::draw_column(l, &entries, 10)?;
    }

    let (plot_w, plot_h) = frame::plot_size(&chart_area);
    let x_axis = if x_log {
        log_count_axis(x_range)
    } else {
        Axis::linear(x_range.0, x_range.1, tick_target(plot_w, 90), o.markers)
    };
    let x_desc = if x_log {
        format!("{} (log scale)", o.x_label)
    } else {
        o.x_label.to_string()
    };
    let rect = Rect::new((x_axis.lo, x_axis.hi), y_range);
    let parts = Parts {
        o,
        plotted: &plotted,
        hlines: &hlines,
        rect,
    };
    if !log {
        let y_axis = Axis::linear(y_range.0, y_range.1, tick_target(plot_h, 45), false);
        let mut frame = Frame::of_axes(&chart_area, x_axis, y_axis, 0)?;
        frame.mesh(&x_desc, o.y_label)?;
        return draw_data(&mut frame.chart, &parts, &|y| y);
    }
    let (lo, hi) = (10f64.powf(y_range.0), 10f64.powf(y_range.1));
    let mut chart = ChartBuilder::on(&chart_area)
        .margin(10)
        .margin_right(16)
        .x_label_area_size(X_LABEL_AREA)
        .y_label_area_size(Y_LABEL_AREA)
        .build_cartesian_2d(x_axis.coord(), (lo..hi).log_scale())?;
    // plotters may give a decade twice (a hair apart): its label is written once.
    let seen = std::cell::RefCell::new(Vec::<String>::new());
    let yf = |v: &f64| {
        let l = fmt_log_value(*v);
        let mut seen = seen.borrow_mut();
        if seen.contains(&l) {
            String::new()
        } else {
            seen.push(l.clone());
            l
        }
    };
    let xf = |v: &f64| x_axis.label(*v);
    axes::mesh(&mut chart, &x_desc, o.y_label, &xf, &yf, true)?;
    draw_data(&mut chart, &parts, &|y| 10f64.powf(y))
}

/// A range `(lo, hi)` on one axis.
type Span = (f64, f64);

/// The x and y ranges in plot space: x over the data (padded for markers, 4 % on a log x),
/// y as given or over the data and reference lines (5 % padding, whole decades on a log
/// axis).
fn ranges(
    o: &XyPlot<'_>,
    plotted: &[Vec<Option<(f64, f64)>>],
    hlines: &[Option<f64>],
    x_log: bool,
) -> Result<(Span, Span), PlotError> {
    let log = o.y_scale == YScale::Log10;
    let all = || plotted.iter().flatten().flatten();
    let x_range = match min_max(all().map(|p| p.0)) {
        Some((lo, hi)) if x_log => (lo - 0.04 * (hi - lo), hi + 0.04 * (hi - lo)),
        Some((lo, hi)) if o.markers => {
            let pad = (0.04 * (hi - lo)).max(0.5);
            (lo - pad, hi + pad)
        }
        Some((lo, hi)) if hi > lo => (lo, hi),
        Some((lo, hi)) => padded(lo, hi, 0.0),
        None => (0.0, 1.0),
    };
    let y_range = match o.y_range {
        Some((lo, hi)) => {
            if !(lo.is_finite() && hi.is_finite() && lo < hi) || (log && lo <= 0.0) {
                return Err(PlotError::Input(format!(
                    "y_range ({lo}, {hi}) must be finite with lo < hi{}",
                    if log {
                        " and lo > 0 on a log scale"
                    } else {
                        ""
                    }
                )));
            }
            if log {
                (lo.log10(), hi.log10())
            } else {
                (lo, hi)
            }
        }
        None => {
            let ys = all().map(|p| p.1).chain(hlines.iter().flatten().copied());
            match (min_max(ys), log) {
                (Some((lo, hi)), true) => {
                    let (a, b) = log_range(10f64.powf(lo), 10f64.powf(hi));
                    (a.log10(), b.log10())
                }
                (Some((lo, hi)), false) => padded(lo, hi, 0.05),
                (None, _) => (0.0, 1.0),
            }
        }
    };

    Ok((x_range, y_range))
}

/// The legend: each series' line (or marker), then the reference lines.
fn legend_entries(o: &XyPlot<'_>) -> Vec<Entry> {
    let mut entries: Vec<Entry> = o
        .series
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let c = palette(i);
            let sw = if o.markers {
                Swatch::Marker(c)
            } else {
                Swatch::Line(c)
            };
            Entry::new(s.label.clone(), sw)
        })
        .collect();
    entries.extend(
        o.hlines
            .iter()
            .enumerate()
            .map(|(k, (l, _))| Entry::new(l.clone(), Swatch::Dashed(ref_line(k)))),
    );
    entries
}

/// A log10 x axis (in plot space, `log10(count)`) over `range` with ticks at the counts 1,
/// 2, 3, 5, 10, 20, 30, 50, … it holds.
fn log_count_axis(range: (f64, f64)) -> Axis {
    let mut a = Axis::bare(range.0, range.1);
    for e in 0..7 {
        for m in [1.0, 2.0, 3.0, 5.0] {
            let n: f64 = m * 10f64.powi(e);
            let x = n.log10();
            if x >= range.0 && x <= range.1 {
                a.ticks.push(x);
                a.labels.push(crate::report::format::number(n, 0));
            }
        }
    }
    a.minor = a.ticks.clone();
    a
}

/// What [`draw_data`] needs, in plot space.
struct Parts<'a> {
    o: &'a XyPlot<'a>,
    plotted: &'a [Vec<Option<(f64, f64)>>],
    hlines: &'a [Option<f64>],
    rect: Rect,
}

/// Draws the series and reference lines on a chart whose y coordinate takes
/// `from_plot(y)` for a plot-space `y`.
fn draw_data<'a, DB, Y>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<Tk, Y>>,
    p: &Parts<'_>,
    from_plot: &dyn Fn(f64) -> f64,
) -> Result<(), PlotError>
where
    DB: DrawingBackend + 'a,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let data = |q: (f64, f64)| (q.0, from_plot(q.1));
    let columns = chart.plotting_area().dim_in_pixel().0.max(50) as usize;
    let mut any_data = false;
    for (i, pts) in p.plotted.iter().enumerate() {
        let colour = palette(i);
        let lines = clip_polylines(pts.iter().copied(), &p.rect);
        any_data |= pts.iter().any(Option::is_some);
        for line in &lines {
            let line = &decimate(line, columns);
            chart.draw_series(LineSeries::new(
                line.iter().map(|&q| data(q)),
                colour.stroke_width(2),
            ))?;
            if line.len() == 1 && !p.o.markers {
                chart.draw_series(std::iter::once(Circle::new(
                    data(line[0]),
                    3,
                    colour.filled(),
                )))?;
            }
        }
        if p.o.markers {
            let inside = pts
                .iter()
                .flatten()
                .copied()
                .filter(|q| p.rect.contains(*q));
            chart.draw_series(inside.map(|q| Circle::new(data(q), 4, colour.filled())))?;
        }
    }
    for (k, y) in p.hlines.iter().enumerate() {
        let colour = ref_line(k);
        if let Some(y) = y.filter(|y| *y >= p.rect.y0 && *y <= p.rect.y1) {
            chart.draw_series(DashedLineSeries::new(
                vec![data((p.rect.x0, y)), data((p.rect.x1, y))],
                8,
                5,
                colour.stroke_width(2),
            ))?;
        }
    }
    if !any_data {
        axes::no_data_note(&chart.plotting_area().strip_coord_spec())?;
    }
    Ok(())
}
