//! Histograms ([`Histogram`], drawn by [`draw_histogram`]): counts (or weights, or shares) in
//! bins between ascending edges, for one series or several over the same bins, with dashed
//! vertical reference lines (break-even, a horizon).
//!
//! - One series is drawn as solid bars, optionally with each bar's count written above it,
//!   and optional extra bars after the last bin for values that have no place on the axis
//!   (e.g. a payback that never comes), labelled under the axis (the fleet report; a tick
//!   label that would run into theirs is left out, an empty one is written "0").
//! - Several series are drawn as translucent bars over each other in the palette's colours
//!   (e.g. the total saving of a few designs over Monte Carlo scenarios).
//!
//! Labelled series and reference lines get a legend in a column beside the chart. Raw values
//! are binned by [`shares`]: common equal bins over all series, each bin's share of the
//! series' values in %.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::PlotError;
use super::axes::Tk;
use super::axes::{self, FONT, LABEL_PX, Y_LABEL_AREA, min_max, padded, palette, ref_line};
use super::frame::{Frame, Scale};
use super::legend::{self, Entry, Swatch};

/// A histogram.
#[derive(Debug, Clone, Copy)]
pub struct Histogram<'a> {
    pub title: &'a str,
    pub x_label: &'a str,
    pub y_label: &'a str,
    /// Bin edges, finite and strictly ascending (one more than the bins).
    pub edges: &'a [f64],
    /// `(label, counts)`, one count per bin, for each series; a series with an empty label
    /// has no legend entry.
    pub series: &'a [(String, Vec<f64>)],
    /// Extra bars after the last bin (and after any reference line): `(label, count)`.
    pub extra: &'a [(String, f64)],
    /// Dashed vertical reference lines `(label, x)`, in the legend; the x axis reaches them.
    pub vlines: &'a [(String, f64)],
    /// Write each bar's count above it (one series only).
    pub count_labels: bool,
}

const EXTRA: RGBColor = RGBColor(170, 170, 170);
/// Opacity of the bars when several series overlap.
const OVERLAP_ALPHA: f64 = 0.45;

/// A count as written above a bar, in whole units (bars of weighted counts, such as vehicles
/// standing for 6.5 vehicle-equivalents, read as whole vehicles; the caption states the
/// weighting): rounded, at least 1 when above 0.
fn count_label(c: f64) -> String {
    let whole = if c > 0.0 {
        c.round().max(1.0)
    } else {
        c.round()
    };
    format!("{:.0}", whole + 0.0)
}

/// Common bins for raw values: `bins` equal bins over the finite values of every series and
/// the positions in `include` (e.g. reference lines), padded by 5 % of the span on each side,
/// and per series each bin's share of its finite values, in % (labels kept). Returns the
/// edges and the shares, ready for [`Histogram`].
#[allow(clippy::type_complexity)]
pub fn shares(
    series: &[(String, Vec<f64>)],
    bins: usize,
    include: &[f64],
) -> Result<(Vec<f64>, Vec<(String, Vec<f64>)>), PlotError> {
    if bins == 0 || bins > 500 {
        return Err(PlotError::Input(format!(
            "histogram: expected 1 to 500 bins, found {bins}"
        )));
    }
    let all = series
        .iter()
        .flat_map(|s| s.1.iter())
        .chain(include)
        .copied();
    let (lo, hi) = match min_max(all) {
        Some((lo, hi)) => padded(lo, hi, 0.05),
        None => (0.0, 1.0),
    };
    let w = (hi - lo) / bins as f64;
    let edges = (0..=bins).map(|k| lo + k as f64 * w).collect();
    let shares = series
        .iter()
        .map(|(label, v)| {
            let mut c = vec![0.0; bins];
            let mut total = 0usize;
            for x in v.iter().filter(|x| x.is_finite()) {
                c[(((x - lo) / w).floor() as usize).min(bins - 1)] += 1.0;
                total += 1;
            }
            let total = total.max(1) as f64;
            (label.clone(), c.iter().map(|k| 100.0 * k / total).collect())
        })
        .collect();
    Ok((edges, shares))
}

/// One bar in data coordinates.
struct Bar {
    x0: f64,
    x1: f64,
    count: f64,
    fill: RGBColor,
    /// Written under the axis (extra bars).
    label: String,
    /// How far below the first row of labels it is written, px.
    row: i32,
}

/// Draws `o` on `area` (arguments checked by [`fn@super::histogram`]).
pub fn draw_histogram<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    o: &Histogram<'_>,
) -> Result<(), PlotError> {
    let vlines: Vec<(usize, f64)> = o
        .vlines
        .iter()
        .enumerate()
        .filter(|(_, v)| v.1.is_finite())
        .map(|(k, v)| (k, v.1))
        .collect();
    let entries = legend_entries(o);
    let body = axes::title(area, o.title)?;
    let (chart_area, legend_area) = legend::split_right(&body, &entries);
    if let Some(l) = &legend_area {
        legend::draw_column(l, &entries, 10)?;
    }

    let (lo, hi) = (o.edges[0], o.edges[o.edges.len() - 1]);
    let (lo, hi) =
        min_max(vlines.iter().map(|v| v.1)).map_or((lo, hi), |(a, b)| (lo.min(a), hi.max(b)));
    let bins = o.edges.len() - 1;
    let width = (o.edges[bins] - o.edges[0]) / bins as f64;
    let plot_px = chart_area
        .dim_in_pixel()
        .0
        .saturating_sub(Y_LABEL_AREA + 30) as f64;
    let (step, row_px) = extra_spacing(o.extra, plot_px, width, hi - lo);
    let x_hi = hi + o.extra.len() as f64 * step;
    let counts = || o.series.iter().flat_map(|s| s.1.iter());
    let top = counts()
        .chain(o.extra.iter().map(|(_, c)| c))
        .copied()
        .filter(|c| c.is_finite())
        .fold(0.0, f64::max);
    let y_hi = if top > 0.0 { top * 1.18 } else { 1.0 };
    // Counts (of vehicles, scenarios) tick in whole numbers, weighted ones too.
    let integer_counts = top >= 1.0;
    let mut frame = Frame::new(
        &chart_area,
        Scale::new((lo, hi), 70).reaching(x_hi),
        Scale::new((0.0, y_hi), 45).integer(integer_counts),
        row_px as u32,
    )?;
    // A tick label that would run into an extra bar's label under the axis is left out.
    for k in 0..o.extra.len() {
        let x = hi + (k + 1) as f64 * step - 0.5 * width;
        let ex = frame.chart.backend_coord(&(x, 0.0)).0;
        let ew = axes::text_width(&o.extra[k].0, LABEL_PX) as i32;
        for (t, l) in frame.x.ticks.iter().zip(frame.x.labels.iter_mut()) {
            let tx = frame.chart.backend_coord(&(*t, 0.0)).0;
            if 2 * (tx - ex).abs() < ew + axes::text_width(l, LABEL_PX) as i32 + 8 {
                l.clear();
            }
        }
    }
    frame.mesh(o.x_label, o.y_label)?;
    let chart = &mut frame.chart;

    let mut bars = Vec::new();
    for (i, (_, c)) in o.series.iter().enumerate() {
        bars.extend(c.iter().enumerate().map(|(k, &count)| Bar {
            x0: o.edges[k],
            x1: o.edges[k + 1],
            count,
            fill: palette(i),
            label: String::new(),
            row: 0,
        }));
    }
    for (k, (label, c)) in o.extra.iter().enumerate() {
        let x0 = hi + (k + 1) as f64 * step - width;
        bars.push(Bar {
            x0,
            x1: x0 + width,
            count: *c,
            fill: EXTRA,
            label: label.clone(),
            row: (k % 2) as i32 * row_px,
        });
    }
    draw_bars(chart, &chart_area, &bars, o)?;
    for (k, x) in &vlines {
        chart.draw_series(DashedLineSeries::new(
            vec![(*x, 0.0), (*x, y_hi)],
            8,
            5,
            ref_line(*k).stroke_width(2),
        ))?;
    }
    if top <= 0.0 {
        axes::no_data_note(&chart.plotting_area().strip_coord_spec())?;
    }
    Ok(())
}

/// The legend: each labelled series' fill, then the reference lines.
fn legend_entries(o: &Histogram<'_>) -> Vec<Entry> {
    let several = o.series.len() > 1;
    let colour = |i: usize| {
        if several {
            axes::tint(palette(i), OVERLAP_ALPHA)
        } else {
            palette(i)
        }
    };
    let mut entries: Vec<Entry> = o
        .series
        .iter()
        .enumerate()
        .filter(|(_, s)| !s.0.is_empty())
        .map(|(i, s)| Entry::new(s.0.clone(), Swatch::Fill(colour(i))))
        .collect();
    entries.extend(
        o.vlines
            .iter()
            .enumerate()
            .map(|(k, v)| Entry::new(v.0.clone(), Swatch::Dashed(ref_line(k)))),
    );
    entries
}

/// Where the extra bars go: `(step, row_px)`, the distance in data units from one extra
/// bar's right edge to the next (the first counts from the bins' end, `span` after their
/// start) and how much lower every second label is written under the axis. A bar is one bin
/// `width` wide, after a gap of half a bin, or further apart when the labels need it, where
/// the bins keep half of the `plot_px` plot; else side by side, the labels on two rows.
fn extra_spacing(extra: &[(String, f64)], plot_px: f64, width: f64, span: f64) -> (f64, i32) {
    let k = extra.len() as f64;
    let need_px = extra
        .iter()
        .map(|(l, _)| axes::text_width(l, LABEL_PX) as f64 + 10.0)
        .fold(0.0, f64::max);
    let stagger = k > 1.0 && plot_px <= 2.0 * k * need_px;
    // Staggered, a label needs room only against the one two places away.
    let need = if stagger { 0.5 * need_px } else { need_px };
    let step = if k > 0.0 && plot_px > 2.0 * k * need {
        (1.5 * width).max(need * span / (plot_px - k * need))
    } else {
        1.5 * width
    };
    (step, if stagger { LABEL_PX as i32 + 4 } else { 0 })
}

/// Draws the bars (solid with a white outline for one series, translucent for several),
/// the counts above them and the extra bars' labels under the axis.
fn draw_bars<DB: DrawingBackend>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<Tk, Tk>>,
    chart_area: &DrawingArea<DB, Shift>,
    bars: &[Bar],
    o: &Histogram<'_>,
) -> Result<(), PlotError> {
    let several = o.series.len() > 1;
    let (bx, by) = chart_area.get_base_pixel();
    let text = |s: String, (px, py): (i32, i32), v: VPos| {
        let font = (FONT, LABEL_PX)
            .into_font()
            .color(&BLACK)
            .pos(Pos::new(HPos::Center, v));
        chart_area.draw(&Text::new(s, (px - bx, py - by), font))
    };
    for b in bars {
        if b.count.is_finite() && b.count > 0.0 {
            let corners = [(b.x0, 0.0), (b.x1, b.count)];
            if several {
                chart.draw_series(std::iter::once(Rectangle::new(
                    corners,
                    b.fill.mix(OVERLAP_ALPHA).filled(),
                )))?;
            } else {
                chart.draw_series(std::iter::once(Rectangle::new(corners, b.fill.filled())))?;
                chart.draw_series(std::iter::once(Rectangle::new(
                    corners,
                    WHITE.stroke_width(1),
                )))?;
            }
            if o.count_labels && !several {
                let (px, py) = chart.backend_coord(&(0.5 * (b.x0 + b.x1), b.count));
                text(count_label(b.count), (px, py - 3), VPos::Bottom)?;
            }
        }
        if !b.label.is_empty() && o.count_labels && !several && b.count == 0.0 {
            // An extra bar with nothing in it still says so.
            let (px, py) = chart.backend_coord(&(0.5 * (b.x0 + b.x1), 0.0));
            text("0".into(), (px, py - 3), VPos::Bottom)?;
        }
        if !b.label.is_empty() {
            let (px, py) = chart.backend_coord(&(0.5 * (b.x0 + b.x1), 0.0));
            text(b.label.clone(), (px, py + 6 + b.row), VPos::Top)?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shares_bin_every_series_over_common_edges() {
        let s = vec![
            ("a".to_string(), vec![0.0, 1.0, 2.0, 3.0, f64::NAN]),
            ("b".to_string(), vec![3.0, 3.0]),
        ];
        let (edges, sh) = shares(&s, 4, &[-1.0]).unwrap();
        assert_eq!(edges.len(), 5);
        assert!(edges[0] < -1.0 && edges[4] > 3.0);
        for (_, c) in &sh {
            assert!((c.iter().sum::<f64>() - 100.0).abs() < 1e-9);
        }
        assert_eq!(sh[1].1[3], 100.0);
        assert!(shares(&s, 0, &[]).is_err());
    }
}
