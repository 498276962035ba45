//! Axes and style shared by every chart: colours and font sizes, a linear coordinate with our
//! own "nice" ticks (`Axis`, `Tk`), tick labels that stay short (`TickFormat`: `30k`,
//! `0.75`, `−2,500`, `4.0e−5`, written by `report::format::number`; [`Axis::relabel`] writes
//! them with a chart's own value format, e.g. money as `−$5,000`), log axes on plotters' own `log_scale()` (`log_range`), the mesh (grid,
//! tick labels and axis descriptions, all in one style), the colours of dashed reference lines
//! (`ref_line`) and the time unit of a trace over a day (`time_unit`).
//!
//! Axis descriptions are written `Quantity [unit]` everywhere (see [`desc`]).

use plotters::coord::Shift;
use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint, Ranged, ValueFormatter};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::PlotError;

/// Distinct colours for up to 8 series (Tableau 10 without grey and olive); cycles beyond.
pub(super) const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
];
/// Colours of dashed reference lines (break-even, horizon, optimum, …), in order.
pub(super) const REF_LINES: [RGBColor; 3] = [
    RGBColor(40, 40, 40),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
];
pub(super) const GRID_BOLD: RGBColor = RGBColor(215, 215, 215);
pub(super) const GRID_LIGHT: RGBColor = RGBColor(238, 238, 238);
pub(super) const TEXT_GREY: RGBColor = RGBColor(90, 90, 90);
pub(super) const FONT: &str = "sans-serif";
pub(super) const TITLE_PX: u32 = 18;
pub(super) const DESC_PX: u32 = 14;
pub(super) const LABEL_PX: u32 = 12;
pub(super) const LEGEND_PX: u32 = 13;
pub(super) const X_LABEL_AREA: u32 = 46;
pub(super) const Y_LABEL_AREA: u32 = 74;

/// The colour of series `i`.
pub(super) fn palette(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

/// The colour of reference line `k`.
pub(super) fn ref_line(k: usize) -> RGBColor {
    REF_LINES[k % REF_LINES.len()]
}

/// The time unit for a trace spanning `t_range` seconds: `(seconds per unit, unit)`,
/// minutes up to 2 h, hours beyond.
pub(super) fn time_unit(t_range: Option<(f64, f64)>) -> (f64, &'static str) {
    match t_range {
        Some((lo, hi)) if hi - lo > 7200.0 => (3600.0, "h"),
        _ => (60.0, "min"),
    }
}

/// An axis description in the one style of every chart: `Quantity [unit]`, or just
/// `Quantity` for a plain number.
pub fn desc(quantity: &str, unit: &str) -> String {
    if unit.is_empty() {
        quantity.to_string()
    } else {
        format!("{quantity} [{unit}]")
    }
}

/// Estimated width in pixels of `text` at `px` (plotters is built without a font backend).
pub(super) fn text_width(text: &str, px: u32) -> u32 {
    (text.chars().count() as f64 * 0.58 * px as f64).ceil() as u32
}

/// A linear f64 coordinate with our own tick (bold grid) and minor (light grid) positions.
#[derive(Debug, Clone)]
pub(super) struct Tk {
    lo: f64,
    hi: f64,
    ticks: Vec<f64>,
    minor: Vec<f64>,
}

impl Ranged for Tk {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, v: &f64, limit: (i32, i32)) -> i32 {
        let len = limit.1 - limit.0;
        let u = (*v - self.lo) / (self.hi - self.lo);
        if len == 0 || !u.is_finite() {
            return if u.is_sign_negative() {
                limit.0
            } else {
                limit.1
            };
        }
        // Far-off values are pinned so that pixel coordinates cannot overflow.
        let u = u.clamp(-10.0, 11.0);
        if len > 0 {
            limit.0 + (len as f64 * u + 1e-3).floor() as i32
        } else {
            limit.0 + (len as f64 * u - 1e-3).ceil() as i32
        }
    }

    fn key_points<Hint: KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            self.minor.clone()
        } else {
            self.ticks.clone()
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.lo..self.hi
    }
}

/// One linear axis: its range, tick positions with their labels, and minor grid positions.
#[derive(Debug, Clone)]
pub(super) struct Axis {
    pub lo: f64,
    pub hi: f64,
    pub ticks: Vec<f64>,
    pub labels: Vec<String>,
    pub minor: Vec<f64>,
}

impl Axis {
    /// A linear axis over `lo..hi` (lo < hi) with about `target` ticks.
    pub fn linear(lo: f64, hi: f64, target: usize, integer: bool) -> Self {
        let step = nice_step(hi - lo, target, integer);
        let ticks = ticks_in(lo, hi, step);
        let fmt = TickFormat::new(ticks.iter().fold(0.0f64, |m, t| m.max(t.abs())), step);
        let labels = ticks.iter().map(|&t| fmt.format(t)).collect();
        let minor_step = if integer && step <= 1.0 {
            step
        } else {
            step / 2.0
        };
        let minor = ticks_in(lo, hi, minor_step);
        Self {
            lo,
            hi,
            ticks,
            labels,
            minor,
        }
    }

    /// The same ticks written by `label` (e.g. the chart's money format, so that the axis
    /// reads like its bars).
    pub fn relabel(mut self, label: &dyn Fn(f64) -> String) -> Self {
        self.labels = self.ticks.iter().map(|&t| label(t)).collect();
        self
    }

    /// An axis with no ticks (e.g. the colour bar's x).
    pub fn bare(lo: f64, hi: f64) -> Self {
        Self {
            lo,
            hi,
            ticks: Vec::new(),
            labels: Vec::new(),
            minor: Vec::new(),
        }
    }

    /// The plotters coordinate with these key points.
    pub fn coord(&self) -> Tk {
        Tk {
            lo: self.lo,
            hi: self.hi,
            ticks: self.ticks.clone(),
            minor: self.minor.clone(),
        }
    }

    /// The label of the tick at `v` (the mesh only asks for tick positions).
    pub fn label(&self, v: f64) -> String {
        let tol = (self.hi - self.lo).abs() * 1e-9;
        self.ticks
            .iter()
            .position(|t| (t - v).abs() <= tol)
            .map(|i| self.labels[i].clone())
            .unwrap_or_else(|| TickFormat::new(v.abs(), (self.hi - self.lo) / 5.0).format(v))
    }
}

/// The range of a log axis for data in `lo..=hi` (both > 0): widened to whole decades (and
/// a hair beyond, so that rounding in plotters' `log_scale()` keeps both end decades as
/// ticks), so that there are always decade ticks to label.
pub(super) fn log_range(lo: f64, hi: f64) -> (f64, f64) {
    let a = 10f64.powf(lo.log10().floor());
    let b = 10f64.powf(hi.log10().ceil());
    let b = if b > a { b } else { a * 10.0 };
    (a * (1.0 - 1e-9), b * (1.0 + 1e-9))
}

/// A "nice" tick step (1, 2, 2.5 or 5 × 10^k) giving about `target` ticks over `span`.
pub(super) fn nice_step(span: f64, target: usize, integer: bool) -> f64 {
    let raw = span / target.max(1) as f64;
    if !(raw.is_finite() && raw > 0.0) {
        return 1.0;
    }
    if integer && raw <= 1.0 {
        return 1.0;
    }
    let mag = 10f64.powf(raw.log10().floor());
    let norm = raw / mag;
    // The candidate nearest to the raw step (on a log scale).
    let candidates: &[f64] = if integer && mag < 10.0 {
        &[1.0, 2.0, 5.0, 10.0]
    } else {
        &[1.0, 2.0, 2.5, 5.0, 10.0]
    };
    let n = candidates
        .iter()
        .copied()
        .min_by(|a, b| (a / norm).ln().abs().total_cmp(&(b / norm).ln().abs()))
        .unwrap_or(1.0);
    let step = n * mag;
    if integer { step.round().max(1.0) } else { step }
}

/// The multiples of `step` within `lo..=hi` (with a little tolerance), at most 1000.
pub(super) fn ticks_in(lo: f64, hi: f64, step: f64) -> Vec<f64> {
    if !(step.is_finite() && step > 0.0 && lo.is_finite() && hi.is_finite()) {
        return Vec::new();
    }
    let tol = step * 1e-9;
    let first = ((lo - tol) / step).ceil();
    let mut v = Vec::new();
    let mut k = first;
    while v.len() < 1000 {
        let t = k * step;
        if t > hi + tol {
            break;
        }
        v.push(if t.abs() < tol { 0.0 } else { t });
        k += 1.0;
    }
    v
}

/// How to write the tick labels of one axis: a scale with a suffix ("k", "M"), a number of
/// decimals, or scientific notation for very small or very large values.
#[derive(Debug, Clone, Copy)]
pub(super) struct TickFormat {
    scale: f64,
    suffix: &'static str,
    decimals: usize,
    scientific: bool,
}

impl TickFormat {
    /// A format for labels up to `max_abs` in steps of `step`.
    pub fn new(max_abs: f64, step: f64) -> Self {
        let step = step.abs();
        let (scale, suffix) = if max_abs >= 1e6 && step >= 1e5 && max_abs < 1e12 {
            (1e6, "M")
        } else if max_abs >= 1e5 && step >= 1e3 && max_abs < 1e12 {
            // Up to 99,999 in full with thousands separators, as amounts read in the text
            // ("60,000" beside "4,000" on the other axis, not "60k").
            (1e3, "k")
        } else {
            (1.0, "")
        };
        let scientific = max_abs > 0.0 && !(1e-3..1e12).contains(&max_abs);
        let decimals = if scientific {
            let e = max_abs.log10().floor();
            decimals_for(step / 10f64.powf(e)).min(3)
        } else {
            decimals_for(step / scale)
        };
        Self {
            scale,
            suffix,
            decimals,
            scientific,
        }
    }

    pub fn format(&self, v: f64) -> String {
        if !v.is_finite() {
            return String::new();
        }
        if self.scientific {
            if v == 0.0 {
                return "0".into();
            }
            return format!("{:.*e}", self.decimals, v).replace('-', "−");
        }
        let s = crate::report::format::number(v / self.scale, self.decimals);
        if s.trim_start_matches(['−', '0', '.', ',']).is_empty() {
            "0".to_string()
        } else {
            format!("{s}{}", self.suffix)
        }
    }
}

/// Decimals needed to write multiples of `step` exactly (at most 8).
fn decimals_for(step: f64) -> usize {
    if !(step.is_finite() && step > 0.0) {
        return 2;
    }
    let mut d = (-step.log10()).ceil().max(0.0) as usize;
    while d < 8 {
        let scaled = step * 10f64.powi(d as i32);
        if (scaled - scaled.round()).abs() <= 1e-6 * scaled.max(1.0) {
            break;
        }
        d += 1;
    }
    d.min(8)
}

/// A label for a value on a log axis (1, 2 or 5 × 10^k): "0.01", "200", "50k", "2e7".
pub(super) fn fmt_log_value(v: f64) -> String {
    if !(v.is_finite() && v > 0.0) {
        return String::new();
    }
    let e = v.log10().floor();
    let m = v / 10f64.powf(e);
    let m = (m * 10.0).round() / 10.0;
    let e = e as i32;
    if !(-3..9).contains(&e) {
        return format!("{m}e{e}").replace('-', "−");
    }
    let (scaled, suffix) = if e >= 6 {
        (v / 1e6, "M")
    } else if e >= 4 {
        (v / 1e3, "k")
    } else {
        (v, "")
    };
    let se = scaled.log10().floor() as i32;
    let decimals = (-se).max(0) as usize + usize::from((m - m.round()).abs() > 1e-9);
    format!(
        "{}{suffix}",
        crate::report::format::number(scaled, decimals)
    )
}

/// A padded range around `lo..=hi` (both finite, lo ≤ hi): `frac` of the span on each side;
/// a zero span is widened to ±10 % of the value, or ±1 around 0.
pub(super) fn padded(lo: f64, hi: f64, frac: f64) -> (f64, f64) {
    let span = hi - lo;
    if span > 0.0 && span.is_finite() {
        (lo - frac * span, hi + frac * span)
    } else {
        let d = if lo.abs() > 0.0 { lo.abs() * 0.1 } else { 1.0 };
        (lo - d, hi + d)
    }
}

pub(super) fn min_max(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    values
        .filter(|v| v.is_finite())
        .fold(None, |acc, v| match acc {
            None => Some((v, v)),
            Some((a, b)) => Some((a.min(v), b.max(v))),
        })
}

/// About one tick per `per_tick` pixels, 3 to 10.
pub(super) fn tick_target(pixels: u32, per_tick: u32) -> usize {
    (pixels / per_tick).clamp(3, 10) as usize
}

/// Draws the mesh: light and bold grid lines (unless `grid` is false), tick labels from the
/// formatters and the axis descriptions, all in the charts' one style.
pub(super) fn mesh<'a, DB, X, Y>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<X, Y>>,
    x_desc: &str,
    y_desc: &str,
    xf: &dyn Fn(&f64) -> String,
    yf: &dyn Fn(&f64) -> String,
    grid: bool,
) -> Result<(), PlotError>
where
    DB: DrawingBackend + 'a,
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let mut m = chart.configure_mesh();
    m.x_desc(x_desc)
        .y_desc(y_desc)
        .x_label_formatter(xf)
        .y_label_formatter(yf)
        .x_labels(12)
        .y_labels(12)
        .label_style((FONT, LABEL_PX))
        .axis_desc_style((FONT, DESC_PX))
        .bold_line_style(GRID_BOLD)
        .light_line_style(GRID_LIGHT);
    if !grid {
        m.disable_mesh();
    }
    m.draw()?;
    Ok(())
}

/// A centred grey "no data" note in the middle of a chart's plotting area.
pub(super) fn no_data_note<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
) -> Result<(), PlotError> {
    let (w, h) = area.dim_in_pixel();
    let style = (FONT, DESC_PX)
        .into_font()
        .color(&TEXT_GREY)
        .pos(Pos::new(HPos::Center, VPos::Center));
    area.draw(&Text::new("no data", (w as i32 / 2, h as i32 / 2), style))?;
    Ok(())
}

/// A chart title centred at the top of `area`; returns the area below it.
pub(super) fn title<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    text: &str,
) -> Result<DrawingArea<DB, Shift>, PlotError> {
    Ok(area.titled(text, (FONT, TITLE_PX))?)
}

/// `c` at opacity `a` over white, as an opaque colour (for legend swatches of translucent
/// fills).
pub(super) fn tint(c: RGBColor, a: f64) -> RGBColor {
    let m = |v: u8| (a * v as f64 + (1.0 - a) * 255.0).round() as u8;
    RGBColor(m(c.0), m(c.1), m(c.2))
}
