//! SVG plots for the case-study report, drawn with `plotters` into an in-memory SVG string.
//!
//! The public functions each return one complete SVG document:
//! - [`line_chart`]: several [`Series`] as lines with a legend, optional dashed horizontal
//!   reference lines (e.g. "exhaustive optimum"), linear or [`YScale::Log10`] y axis;
//! - [`marker_chart`]: like [`line_chart`] but every point also gets a circle marker and the
//!   x axis has integer ticks (e.g. cost against bank count, one series per bank type);
//! - [`speed_and_load`]: a drive day, speed on the left axis and the service load as a filled
//!   step area on the right axis, over time in minutes (days up to 2 h) or hours;
//! - [`heat_map`]: a value over a (SOC_low, SOC_high) grid with a viridis-like colour bar,
//!   grey cells for non-designs, optional colour clipping and an optional optimum marker.
//!
//! Every chart is a private `draw_*` function of a plotters drawing area, so it can be drawn
//! on any backend; the public wrappers make an `SVGBackend::with_string` of the requested
//! [`Size`], draw and `present()`.
//!
//! Data handling is forgiving: non-finite points (and non-positive y on a log scale) are
//! skipped and break the line there, lines are clipped to the plotting area (so a fixed
//! `y_range` narrower than the data is fine), and a chart with nothing left to draw shows
//! empty axes with a "no data" note. Errors ([`PlotError`]) are only returned for malformed
//! arguments (zero size, mismatched lengths, a bad explicit range, unsorted heat-map axes) or
//! a failure of the drawing backend.
//!
//! Text is written as SVG `<text>` elements (plotters is built without a font backend, so
//! layout uses estimated text sizes); the viewer's `sans-serif` font renders it.

use plotters::coord::Shift;
use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint, Ranged};
use plotters::drawing::DrawingAreaErrorKind;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// One named data series of `(x, y)` points, drawn in the order given.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// The legend label.
    pub label: String,
    /// The points; non-finite ones are skipped (the line is broken there).
    pub points: Vec<(f64, f64)>,
}

impl Series {
    /// A series from a label and its points.
    pub fn new(label: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Self {
            label: label.into(),
            points,
        }
    }
}

/// Size of the SVG document in pixels (user units). Defaults to 800×400.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Size {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
}

impl Size {
    /// A size of `width`×`height` pixels.
    pub fn new(width: u32, height: u32) -> Self {
        Self { width, height }
    }
}

impl Default for Size {
    fn default() -> Self {
        Self {
            width: 800,
            height: 400,
        }
    }
}

/// Scale of the y axis of [`line_chart`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum YScale {
    /// A linear axis.
    #[default]
    Linear,
    /// A base-10 logarithmic axis; points with y ≤ 0 are skipped.
    Log10,
}

/// Why a plot could not be drawn.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlotError {
    /// The requested document size is too small to hold a chart.
    #[error("plot size {width}×{height} px is too small: need at least {MIN_WIDTH}×{MIN_HEIGHT}")]
    Size {
        /// Requested width.
        width: u32,
        /// Requested height.
        height: u32,
    },
    /// A malformed argument (mismatched lengths, a bad range, unsorted axis values, …).
    #[error("{0}")]
    Input(String),
    /// The drawing backend failed.
    #[error("drawing the plot failed: {0}")]
    Drawing(String),
}

impl<E: std::error::Error + Send + Sync> From<DrawingAreaErrorKind<E>> for PlotError {
    fn from(e: DrawingAreaErrorKind<E>) -> Self {
        PlotError::Drawing(e.to_string())
    }
}

/// Smallest accepted document width in pixels.
pub const MIN_WIDTH: u32 = 200;
/// Smallest accepted document height in pixels.
pub const MIN_HEIGHT: u32 = 150;

// ---------------------------------------------------------------------------------------------
// Style

/// Distinct colours for up to 8 series (Tableau 10 without grey and olive); cycles beyond.
const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
];
/// Colours of the dashed reference lines.
const HLINE_COLOURS: [RGBColor; 3] = [
    RGBColor(40, 40, 40),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
];
/// Fill of heat-map cells that are not designs.
const NO_DESIGN: RGBColor = RGBColor(217, 217, 217);
const GRID_BOLD: RGBColor = RGBColor(215, 215, 215);
const GRID_LIGHT: RGBColor = RGBColor(238, 238, 238);
const FONT: &str = "sans-serif";
const TITLE_PX: u32 = 20;
const DESC_PX: u32 = 15;
const LABEL_PX: u32 = 12;
const LEGEND_PX: u32 = 13;
const X_LABEL_AREA: u32 = 48;
const Y_LABEL_AREA: u32 = 70;

fn palette(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

/// A linear f64 coordinate with our own tick (bold grid) and minor (light grid) positions.
#[derive(Debug, Clone)]
struct Tk {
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

// ---------------------------------------------------------------------------------------------
// Public wrappers

/// Line chart of several series with a legend.
///
/// `hlines` are horizontal reference lines `(label, y)`, drawn dashed across the chart and
/// listed in the legend. The y range is taken from the data and the reference lines with 5 %
/// padding, or is `y_range` exactly (lines outside it are clipped); with [`YScale::Log10`]
/// the range must be positive and points with y ≤ 0 are skipped. Non-finite points break the
/// line; isolated points are drawn as dots. The legend goes in the emptiest corner.
#[allow(clippy::too_many_arguments)]
pub fn line_chart(
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
    hlines: &[(String, f64)],
    y_scale: YScale,
    y_range: Option<(f64, f64)>,
    size: Size,
) -> Result<String, PlotError> {
    let opts = XyOpts {
        title,
        x_label,
        y_label,
        series,
        hlines,
        log: y_scale == YScale::Log10,
        y_range,
        markers: false,
    };
    render(size, |area| draw_xy(area, &opts))
}

/// Line chart where every point also gets a circle marker and the x axis has integer ticks,
/// e.g. the best cost J against the bank count, one series per bank type. Linear y axis with
/// the range from the data; otherwise as [`line_chart`].
pub fn marker_chart(
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
    size: Size,
) -> Result<String, PlotError> {
    let opts = XyOpts {
        title,
        x_label,
        y_label,
        series,
        hlines: &[],
        log: false,
        y_range: None,
        markers: true,
    };
    render(size, |area| draw_xy(area, &opts))
}

/// A drive day: speed (km/h, left axis, blue line) and service load (W, right axis, orange
/// filled step area: `load_w[i]` holds from `time_s[i]` to `time_s[i + 1]`) over time.
///
/// `time_s` is in seconds, ascending; it is shown in minutes when the day spans at most 2 h,
/// in hours otherwise (the axis label says which). The three slices must have equal lengths.
/// Long traces are thinned to a few points per pixel column (keeping minima and maxima).
pub fn speed_and_load(
    title: &str,
    time_s: &[f64],
    speed_kmh: &[f64],
    load_w: &[f64],
    size: Size,
) -> Result<String, PlotError> {
    if speed_kmh.len() != time_s.len() || load_w.len() != time_s.len() {
        return Err(PlotError::Input(format!(
            "speed_and_load: time_s, speed_kmh and load_w must have equal lengths, got {}, {} and {}",
            time_s.len(),
            speed_kmh.len(),
            load_w.len()
        )));
    }
    render(size, |area| {
        draw_speed_and_load(area, title, time_s, speed_kmh, load_w)
    })
}

/// Heat map of `z` over a grid: `z[j][i]` is the value at `(xs[i], ys[j])`, e.g. the cost over
/// (SOC_low = x, SOC_high = y). `xs` and `ys` must be finite and strictly ascending; `z` must
/// have `ys.len()` rows of `xs.len()` values. Each cell spans half-way to its neighbours.
///
/// Infeasible cells: pass `None` (or a non-finite value) for cells that are not designs
/// (e.g. below SOC_high ≥ SOC_low + 0.05): they are drawn grey. Designs that are valid but
/// penalised (e.g. J = 1e9) can be passed as such together with `z_clip = Some((lo, hi))`:
/// the colour scale then spans `lo..hi`, values above `hi` take the top colour and values
/// below `lo` the bottom colour, and the colour bar's end label is marked "≥"/"≤". Without
/// `z_clip` the scale spans the finite values' min..max (so penalties would wash it out).
///
/// The colour bar on the right is labelled `z_label` and shows the min, the max and a few
/// ticks. `mark = Some((x, y, label))` draws a red ring with the label, e.g. at the optimum.
#[allow(clippy::too_many_arguments)]
pub fn heat_map(
    title: &str,
    x_label: &str,
    y_label: &str,
    xs: &[f64],
    ys: &[f64],
    z: &[Vec<Option<f64>>],
    z_label: &str,
    z_clip: Option<(f64, f64)>,
    mark: Option<(f64, f64, String)>,
    size: Size,
) -> Result<String, PlotError> {
    check_axis_values("xs", xs)?;
    check_axis_values("ys", ys)?;
    if z.len() != ys.len() {
        return Err(PlotError::Input(format!(
            "heat_map: z has {} rows, expected one per ys value ({})",
            z.len(),
            ys.len()
        )));
    }
    if let Some((j, row)) = z.iter().enumerate().find(|(_, r)| r.len() != xs.len()) {
        return Err(PlotError::Input(format!(
            "heat_map: z row {j} has {} values, expected one per xs value ({})",
            row.len(),
            xs.len()
        )));
    }
    if let Some((lo, hi)) = z_clip
        && !(lo.is_finite() && hi.is_finite() && lo < hi)
    {
        return Err(PlotError::Input(format!(
            "heat_map: z_clip ({lo}, {hi}) must be finite with lo < hi"
        )));
    }
    let opts = HeatOpts {
        title,
        x_label,
        y_label,
        xs,
        ys,
        z,
        z_label,
        z_clip,
        mark: mark.as_ref(),
    };
    render(size, |area| draw_heat_map(area, &opts))
}

fn render(
    size: Size,
    draw: impl FnOnce(&DrawingArea<SVGBackend<'_>, Shift>) -> Result<(), PlotError>,
) -> Result<String, PlotError> {
    if size.width < MIN_WIDTH || size.height < MIN_HEIGHT {
        return Err(PlotError::Size {
            width: size.width,
            height: size.height,
        });
    }
    let mut buf = String::new();
    {
        let root = SVGBackend::with_string(&mut buf, (size.width, size.height)).into_drawing_area();
        root.fill(&WHITE)?;
        draw(&root)?;
        root.present()?;
    }
    Ok(buf)
}

fn check_axis_values(name: &str, v: &[f64]) -> Result<(), PlotError> {
    if v.iter().any(|x| !x.is_finite()) {
        return Err(PlotError::Input(format!("heat_map: {name} must be finite")));
    }
    if v.windows(2).any(|w| w[1] <= w[0]) {
        return Err(PlotError::Input(format!(
            "heat_map: {name} must be strictly ascending"
        )));
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Axes: ranges, ticks and labels

/// One axis: its range, tick positions with their labels, and minor grid positions.
/// For a log axis the positions are log10 of the values.
#[derive(Debug, Clone)]
struct Axis {
    lo: f64,
    hi: f64,
    ticks: Vec<f64>,
    labels: Vec<String>,
    minor: Vec<f64>,
}

impl Axis {
    /// A linear axis over `lo..hi` (lo < hi) with about `target` ticks.
    fn linear(lo: f64, hi: f64, target: usize, integer: bool) -> Self {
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

    /// A log10 axis over the exponents `lo..hi` (lo < hi).
    fn log10(lo: f64, hi: f64, target: usize) -> Self {
        let decades = hi - lo;
        let (k0, k1) = (lo.floor() as i64, hi.ceil() as i64);
        let in_range = |p: f64| p >= lo - 1e-9 && p <= hi + 1e-9;
        let multiples = |ms: &[f64]| -> Vec<f64> {
            let mut v = Vec::new();
            for k in k0..=k1 {
                for &m in ms {
                    let p = k as f64 + m.log10();
                    if in_range(p) {
                        v.push(p);
                    }
                }
            }
            v
        };
        let stride = ((decades / target.max(1) as f64).ceil() as i64).max(1);
        let mut ticks: Vec<f64> = (k0..=k1)
            .filter(|k| k.rem_euclid(stride) == 0)
            .map(|k| k as f64)
            .filter(|&p| in_range(p))
            .collect();
        if ticks.len() < 3 {
            ticks = multiples(&[1.0, 2.0, 5.0]);
        }
        if ticks.len() < 3 {
            // Less than about half a decade: linear ticks on the values.
            let (vlo, vhi) = (10f64.powf(lo), 10f64.powf(hi));
            let step = nice_step(vhi - vlo, target, false);
            let values: Vec<f64> = ticks_in(vlo, vhi, step)
                .into_iter()
                .filter(|&v| v > 0.0)
                .collect();
            let fmt = TickFormat::new(vhi, step);
            let labels = values.iter().map(|&v| fmt.format(v)).collect();
            let minor = ticks_in(vlo, vhi, step / 2.0)
                .into_iter()
                .filter(|&v| v > 0.0)
                .map(f64::log10)
                .collect();
            return Self {
                lo,
                hi,
                ticks: values.iter().map(|v| v.log10()).collect(),
                labels,
                minor,
            };
        }
        let labels = ticks
            .iter()
            .map(|&p| fmt_log_value(10f64.powf(p)))
            .collect();
        let minor = if decades <= 8.0 {
            multiples(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0])
        } else {
            (k0..=k1)
                .map(|k| k as f64)
                .filter(|&p| in_range(p))
                .collect()
        };
        Self {
            lo,
            hi,
            ticks,
            labels,
            minor,
        }
    }

    /// The plotters coordinate with these key points.
    fn coord(&self) -> Tk {
        Tk {
            lo: self.lo,
            hi: self.hi,
            ticks: self.ticks.clone(),
            minor: self.minor.clone(),
        }
    }

    /// The label of the tick at `v` (the mesh only asks for tick positions).
    fn label(&self, v: f64) -> String {
        let tol = (self.hi - self.lo).abs() * 1e-9;
        self.ticks
            .iter()
            .position(|t| (t - v).abs() <= tol)
            .map(|i| self.labels[i].clone())
            .unwrap_or_else(|| TickFormat::new(v.abs(), (self.hi - self.lo) / 5.0).format(v))
    }

    fn span(&self) -> f64 {
        self.hi - self.lo
    }
}

/// A "nice" tick step (1, 2, 2.5 or 5 × 10^k) giving about `target` ticks over `span`.
fn nice_step(span: f64, target: usize, integer: bool) -> f64 {
    let raw = span / target.max(1) as f64;
    if !(raw.is_finite() && raw > 0.0) {
        return 1.0;
    }
    if integer && span <= 15.0 {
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
fn ticks_in(lo: f64, hi: f64, step: f64) -> Vec<f64> {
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
struct TickFormat {
    scale: f64,
    suffix: &'static str,
    decimals: usize,
    scientific: bool,
}

impl TickFormat {
    /// A format for labels up to `max_abs` in steps of `step`.
    fn new(max_abs: f64, step: f64) -> Self {
        let step = step.abs();
        let (scale, suffix) = if max_abs >= 1e6 && step >= 1e5 && max_abs < 1e12 {
            (1e6, "M")
        } else if max_abs >= 1e4 && step >= 1e3 && max_abs < 1e12 {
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

    fn format(&self, v: f64) -> String {
        if !v.is_finite() {
            return String::new();
        }
        if self.scientific {
            if v == 0.0 {
                return "0".into();
            }
            return format!("{:.*e}", self.decimals, v);
        }
        let s = format!("{:.*}", self.decimals, v / self.scale);
        let s = if s.trim_start_matches(['-', '0', '.']).is_empty() {
            "0".to_string()
        } else {
            s
        };
        if s == "0" {
            s
        } else {
            format!("{s}{}", self.suffix)
        }
    }

    /// The label of `v` in this format, or with more decimals (up to 2 more) where this
    /// format would round it (for exact min/max labels).
    fn format_exact(&self, v: f64) -> String {
        let mut f = *self;
        if !f.scientific {
            for _ in 0..2 {
                let scaled = v / f.scale * 10f64.powi(f.decimals as i32);
                if (scaled - scaled.round()).abs() <= 1e-6 * scaled.abs().max(1.0) {
                    break;
                }
                f.decimals += 1;
            }
        }
        f.format(v)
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
fn fmt_log_value(v: f64) -> String {
    if !(v.is_finite() && v > 0.0) {
        return String::new();
    }
    let e = v.log10().floor();
    let m = v / 10f64.powf(e);
    let m = (m * 10.0).round() / 10.0;
    let e = e as i32;
    if !(-3..9).contains(&e) {
        let ms = format!("{m}");
        return format!("{ms}e{e}");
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
    format!("{:.*}{suffix}", decimals, scaled)
}

/// A padded range around `lo..=hi` (both finite, lo ≤ hi): `frac` of the span on each side;
/// a zero span is widened to ±10 % of the value, or ±1 around 0.
fn padded(lo: f64, hi: f64, frac: f64) -> (f64, f64) {
    let span = hi - lo;
    if span > 0.0 && span.is_finite() {
        (lo - frac * span, hi + frac * span)
    } else {
        let d = if lo.abs() > 0.0 { lo.abs() * 0.1 } else { 1.0 };
        (lo - d, hi + d)
    }
}

fn min_max(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    values
        .filter(|v| v.is_finite())
        .fold(None, |acc, v| match acc {
            None => Some((v, v)),
            Some((a, b)) => Some((a.min(v), b.max(v))),
        })
}

fn tick_target(pixels: u32, per_tick: u32) -> usize {
    (pixels / per_tick).clamp(3, 10) as usize
}

// ---------------------------------------------------------------------------------------------
// Geometry helpers

#[derive(Debug, Clone, Copy)]
struct Rect {
    x0: f64,
    x1: f64,
    y0: f64,
    y1: f64,
}

impl Rect {
    fn of(x: &Axis, y: &Axis) -> Self {
        Self {
            x0: x.lo,
            x1: x.hi,
            y0: y.lo,
            y1: y.hi,
        }
    }

    fn contains(&self, p: (f64, f64)) -> bool {
        p.0 >= self.x0 && p.0 <= self.x1 && p.1 >= self.y0 && p.1 <= self.y1
    }
}

/// Clips the segment `a–b` to `r` (Liang–Barsky); `None` if it misses.
fn clip_segment(a: (f64, f64), b: (f64, f64), r: &Rect) -> Option<((f64, f64), (f64, f64))> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let mut t0 = 0.0f64;
    let mut t1 = 1.0f64;
    for (p, q) in [
        (-dx, a.0 - r.x0),
        (dx, r.x1 - a.0),
        (-dy, a.1 - r.y0),
        (dy, r.y1 - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let t = q / p;
            if p < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
            if t0 > t1 {
                return None;
            }
        }
    }
    let at = |t: f64| {
        if t == 0.0 {
            a
        } else if t == 1.0 {
            b
        } else {
            (a.0 + t * dx, a.1 + t * dy)
        }
    };
    Some((at(t0), at(t1)))
}

/// Splits a sequence of points (`None` = a gap) into polylines clipped to `r`.
fn clip_polylines(
    points: impl IntoIterator<Item = Option<(f64, f64)>>,
    r: &Rect,
) -> Vec<Vec<(f64, f64)>> {
    let mut out = Vec::new();
    let mut cur: Vec<(f64, f64)> = Vec::new();
    let mut prev: Option<(f64, f64)> = None;
    let flush = |cur: &mut Vec<(f64, f64)>, out: &mut Vec<Vec<(f64, f64)>>| {
        if !cur.is_empty() {
            out.push(std::mem::take(cur));
        }
    };
    for p in points {
        let Some(q) = p else {
            flush(&mut cur, &mut out);
            prev = None;
            continue;
        };
        match prev {
            None => {
                if r.contains(q) {
                    cur.push(q);
                }
            }
            Some(p0) => match clip_segment(p0, q, r) {
                Some((a, b)) => {
                    if cur.last() != Some(&a) {
                        flush(&mut cur, &mut out);
                        cur.push(a);
                    }
                    cur.push(b);
                    if b != q {
                        flush(&mut cur, &mut out);
                    }
                }
                None => flush(&mut cur, &mut out),
            },
        }
        prev = Some(q);
    }
    flush(&mut cur, &mut out);
    out
}

/// Thins a polyline with many points to at most about `4 × buckets` points, keeping the first,
/// minimum, maximum and last point of each x bucket (in their order).
fn decimate(points: &[(f64, f64)], buckets: usize) -> Vec<(f64, f64)> {
    if points.len() <= 4 * buckets.max(1) {
        return points.to_vec();
    }
    let (x0, x1) = (points[0].0, points[points.len() - 1].0);
    let width = (x1 - x0) / buckets as f64;
    if !(width.is_finite() && width > 0.0) {
        return points.to_vec();
    }
    let bucket_of = |x: f64| (((x - x0) / width).floor().max(0.0) as usize).min(buckets - 1);
    let mut out = Vec::with_capacity(4 * buckets);
    let mut start = 0;
    while start < points.len() {
        let b = bucket_of(points[start].0);
        let mut end = start + 1;
        while end < points.len() && bucket_of(points[end].0) == b {
            end += 1;
        }
        let chunk = &points[start..end];
        let (mut imin, mut imax) = (0, 0);
        for (i, p) in chunk.iter().enumerate() {
            if p.1 < chunk[imin].1 {
                imin = i;
            }
            if p.1 > chunk[imax].1 {
                imax = i;
            }
        }
        let mut keep = vec![0, imin, imax, chunk.len() - 1];
        keep.sort_unstable();
        keep.dedup();
        out.extend(keep.into_iter().map(|i| chunk[i]));
        start = end;
    }
    out
}

/// The legend corner with the fewest data points under a legend of `legend_w`×`legend_h`
/// (fractions of the plotting area), preferring upper right, upper left, lower right, lower left.
fn emptiest_corner(
    points: &[(f64, f64)],
    r: &Rect,
    legend_w: f64,
    legend_h: f64,
) -> SeriesLabelPosition {
    let (w, h) = (r.x1 - r.x0, r.y1 - r.y0);
    let corners = [
        (SeriesLabelPosition::UpperRight, true, true),
        (SeriesLabelPosition::UpperLeft, false, true),
        (SeriesLabelPosition::LowerRight, true, false),
        (SeriesLabelPosition::LowerLeft, false, false),
    ];
    let stride = (points.len() / 20_000).max(1);
    let mut best = (usize::MAX, SeriesLabelPosition::UpperRight);
    for (pos, right, upper) in corners {
        let count = points
            .iter()
            .step_by(stride)
            .filter(|p| {
                let u = (p.0 - r.x0) / w;
                let v = (p.1 - r.y0) / h;
                let in_x = if right {
                    u >= 1.0 - legend_w
                } else {
                    u <= legend_w
                };
                let in_y = if upper {
                    v >= 1.0 - legend_h
                } else {
                    v <= legend_h
                };
                in_x && in_y
            })
            .count();
        if count < best.0 {
            best = (count, pos);
        }
    }
    best.1
}

/// Points along polylines (segments sampled), for legend placement.
fn sample_polylines(lines: &[Vec<(f64, f64)>]) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    for line in lines {
        if let [p] = line.as_slice() {
            out.push(*p);
        }
        for w in line.windows(2) {
            for k in 0..8 {
                let t = k as f64 / 8.0;
                out.push((
                    w[0].0 + t * (w[1].0 - w[0].0),
                    w[0].1 + t * (w[1].1 - w[0].1),
                ));
            }
        }
        if let Some(p) = line.last() {
            out.push(*p);
        }
    }
    out
}

// ---------------------------------------------------------------------------------------------
// Shared drawing pieces

fn mesh<DB: DrawingBackend>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<Tk, Tk>>,
    x: &Axis,
    y: &Axis,
    x_desc: &str,
    y_desc: &str,
    grid: bool,
) -> Result<(), PlotError> {
    let xf = |v: &f64| x.label(*v);
    let yf = |v: &f64| y.label(*v);
    let mut m = chart.configure_mesh();
    m.x_desc(x_desc)
        .y_desc(y_desc)
        .x_label_formatter(&xf)
        .y_label_formatter(&yf)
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

fn no_data_note<DB: DrawingBackend>(
    chart: &ChartContext<'_, DB, Cartesian2d<Tk, Tk>>,
    x: &Axis,
    y: &Axis,
) -> Result<(), PlotError> {
    let style = (FONT, DESC_PX)
        .into_font()
        .color(&RGBColor(110, 110, 110))
        .pos(Pos::new(HPos::Center, VPos::Center));
    chart.plotting_area().draw(&Text::new(
        "no data",
        (x.lo + 0.5 * x.span(), y.lo + 0.5 * y.span()),
        style,
    ))?;
    Ok(())
}

fn legend<'a, DB: DrawingBackend + 'a>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<Tk, Tk>>,
    pos: SeriesLabelPosition,
) -> Result<(), PlotError> {
    chart
        .configure_series_labels()
        .position(pos)
        .margin(10)
        .label_font((FONT, LEGEND_PX))
        .background_style(WHITE.mix(0.9))
        .border_style(RGBColor(160, 160, 160))
        .draw()?;
    Ok(())
}

/// Legend size as fractions of the plotting area.
fn legend_fraction(labels: &[&str], plot_w: u32, plot_h: u32) -> (f64, f64) {
    let chars = labels.iter().map(|l| l.chars().count()).max().unwrap_or(0);
    let w = (chars as f64 * 0.6 * LEGEND_PX as f64 + 50.0) / plot_w.max(1) as f64;
    let h = (labels.len() as f64 * (LEGEND_PX as f64 + 6.0) + 20.0) / plot_h.max(1) as f64;
    (w.min(0.9), h.min(0.9))
}

// ---------------------------------------------------------------------------------------------
// Line and marker charts

struct XyOpts<'a> {
    title: &'a str,
    x_label: &'a str,
    y_label: &'a str,
    series: &'a [Series],
    hlines: &'a [(String, f64)],
    log: bool,
    y_range: Option<(f64, f64)>,
    markers: bool,
}

fn draw_xy<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    o: &XyOpts<'_>,
) -> Result<(), PlotError> {
    let ty = |y: f64| -> Option<f64> {
        if !y.is_finite() || (o.log && y <= 0.0) {
            None
        } else if o.log {
            Some(y.log10())
        } else {
            Some(y)
        }
    };
    let to_plot = |p: &(f64, f64)| -> Option<(f64, f64)> {
        if p.0.is_finite() {
            ty(p.1).map(|y| (p.0, y))
        } else {
            None
        }
    };
    let plotted: Vec<Vec<Option<(f64, f64)>>> = o
        .series
        .iter()
        .map(|s| s.points.iter().map(to_plot).collect())
        .collect();
    let hlines: Vec<(&str, Option<f64>)> =
        o.hlines.iter().map(|(l, y)| (l.as_str(), ty(*y))).collect();
    let all = || plotted.iter().flatten().flatten();

    let x_range = match min_max(all().map(|p| p.0)) {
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
            let bad = !(lo.is_finite() && hi.is_finite() && lo < hi) || (o.log && lo <= 0.0);
            if bad {
                return Err(PlotError::Input(format!(
                    "y_range ({lo}, {hi}) must be finite with lo < hi{}",
                    if o.log {
                        " and lo > 0 on a log scale"
                    } else {
                        ""
                    }
                )));
            }
            if o.log {
                (lo.log10(), hi.log10())
            } else {
                (lo, hi)
            }
        }
        None => {
            let ys = all().map(|p| p.1).chain(hlines.iter().filter_map(|h| h.1));
            match min_max(ys) {
                Some((lo, hi)) if o.log && hi <= lo => (lo - 0.5, hi + 0.5),
                Some((lo, hi)) => padded(lo, hi, 0.05),
                None if o.log => (0.0, 1.0),
                None => (0.0, 1.0),
            }
        }
    };

    let (w, h) = area.dim_in_pixel();
    let plot_w = w.saturating_sub(Y_LABEL_AREA + 30);
    let plot_h = h.saturating_sub(X_LABEL_AREA + 50);
    let x_axis = Axis::linear(x_range.0, x_range.1, tick_target(plot_w, 90), o.markers);
    let y_axis = if o.log {
        Axis::log10(y_range.0, y_range.1, tick_target(plot_h, 45))
    } else {
        Axis::linear(y_range.0, y_range.1, tick_target(plot_h, 45), false)
    };

    let mut chart = ChartBuilder::on(area)
        .caption(o.title, (FONT, TITLE_PX))
        .margin(10)
        .margin_right(25)
        .x_label_area_size(X_LABEL_AREA)
        .y_label_area_size(Y_LABEL_AREA)
        .build_cartesian_2d(x_axis.coord(), y_axis.coord())?;
    mesh(&mut chart, &x_axis, &y_axis, o.x_label, o.y_label, true)?;

    let rect = Rect::of(&x_axis, &y_axis);
    let mut drawn: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut any_data = false;
    let mut labels: Vec<&str> = Vec::new();
    for (i, (s, pts)) in o.series.iter().zip(&plotted).enumerate() {
        let colour = palette(i);
        let line_style = colour.stroke_width(2);
        let lines = clip_polylines(pts.iter().copied(), &rect);
        any_data |= pts.iter().any(Option::is_some);
        for line in &lines {
            chart.draw_series(LineSeries::new(line.iter().copied(), line_style))?;
            if line.len() == 1 && !o.markers {
                chart.draw_series(std::iter::once(Circle::new(line[0], 3, colour.filled())))?;
            }
        }
        if o.markers {
            let inside = pts.iter().flatten().copied().filter(|p| rect.contains(*p));
            chart.draw_series(inside.map(|p| Circle::new(p, 4, colour.filled())))?;
        }
        // The legend entry, registered on an empty series so that it exists even when
        // nothing of the series is visible.
        let markers = o.markers;
        chart
            .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())?
            .label(s.label.clone())
            .legend(move |(x, y)| {
                let line = PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2));
                let dot = Circle::new((x + 10, y), if markers { 4 } else { 0 }, colour.filled());
                EmptyElement::at((0, 0)) + line + dot
            });
        labels.push(&s.label);
        drawn.extend(lines);
    }
    for (k, (label, y)) in hlines.iter().enumerate() {
        let colour = HLINE_COLOURS[k % HLINE_COLOURS.len()];
        let style = colour.stroke_width(2);
        if let Some(y) = y.filter(|y| *y >= rect.y0 && *y <= rect.y1) {
            chart.draw_series(DashedLineSeries::new(
                vec![(rect.x0, y), (rect.x1, y)],
                8,
                5,
                style,
            ))?;
            drawn.push(vec![(rect.x0, y), (rect.x1, y)]);
        }
        chart
            .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())?
            .label(label.to_string())
            .legend(move |(x, y)| {
                EmptyElement::at((0, 0))
                    + PathElement::new(vec![(x, y), (x + 8, y)], style)
                    + PathElement::new(vec![(x + 12, y), (x + 20, y)], style)
            });
        labels.push(label);
    }
    if !any_data {
        no_data_note(&chart, &x_axis, &y_axis)?;
    }
    if !labels.is_empty() {
        let (lw, lh) = legend_fraction(&labels, plot_w, plot_h);
        let pos = emptiest_corner(&sample_polylines(&drawn), &rect, lw, lh);
        legend(&mut chart, pos)?;
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Speed and load over a day

fn draw_speed_and_load<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    time_s: &[f64],
    speed_kmh: &[f64],
    load_w: &[f64],
) -> Result<(), PlotError> {
    let t_range = min_max(time_s.iter().copied());
    let (unit_s, unit) = match t_range {
        Some((lo, hi)) if hi - lo > 7200.0 => (3600.0, "h"),
        _ => (60.0, "min"),
    };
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
    let top = |max: Option<(f64, f64)>, floor: f64| -> (f64, f64) {
        let (lo, hi) = max.map_or((0.0, floor), |m| (m.0.min(0.0), m.1.max(0.0)));
        let hi = if hi > lo { hi } else { floor };
        (lo, lo + (hi - lo) * 1.25)
    };
    let s_range = top(min_max(speed.iter().flatten().map(|p| p.1)), 10.0);
    let l_range = top(min_max(load.iter().map(|p| p.1)), 100.0);

    let (w, h) = area.dim_in_pixel();
    let plot_w = w.saturating_sub(2 * Y_LABEL_AREA + 20);
    let plot_h = h.saturating_sub(X_LABEL_AREA + 50);
    let x_axis = Axis::linear(x_range.0, x_range.1, tick_target(plot_w, 90), false);
    let s_axis = Axis::linear(s_range.0, s_range.1, tick_target(plot_h, 45), false);
    let l_axis = Axis::linear(l_range.0, l_range.1, tick_target(plot_h, 45), false);

    let mut chart = ChartBuilder::on(area)
        .caption(title, (FONT, TITLE_PX))
        .margin(10)
        .x_label_area_size(X_LABEL_AREA)
        .y_label_area_size(Y_LABEL_AREA)
        .right_y_label_area_size(Y_LABEL_AREA)
        .build_cartesian_2d(x_axis.coord(), s_axis.coord())?
        .set_secondary_coord(x_axis.coord(), l_axis.coord());
    let x_desc = format!("Time ({unit})");
    mesh(&mut chart, &x_axis, &s_axis, &x_desc, "Speed (km/h)", true)?;
    let lf = |v: &f64| l_axis.label(*v);
    chart
        .configure_secondary_axes()
        .y_desc("Service load (W)")
        .y_label_formatter(&lf)
        .label_style((FONT, LABEL_PX))
        .axis_desc_style((FONT, DESC_PX))
        .draw()?;

    let load_colour = palette(1);
    let speed_colour = palette(0);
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
    chart
        .draw_secondary_series(
            AreaSeries::new(
                steps.iter().copied(),
                baseline,
                load_colour.mix(0.3).filled(),
            )
            .border_style(load_colour.stroke_width(1)),
        )?
        .label("Service load (W, right axis)")
        .legend(move |(x, y)| {
            Rectangle::new([(x, y - 5), (x + 20, y + 5)], load_colour.mix(0.5).filled())
        });

    let s_rect = Rect::of(&x_axis, &s_axis);
    let lines: Vec<Vec<(f64, f64)>> = clip_polylines(speed.iter().copied(), &s_rect)
        .into_iter()
        .map(|l| decimate(&l, plot_w.max(50) as usize))
        .collect();
    for line in &lines {
        chart.draw_series(LineSeries::new(
            line.iter().copied(),
            speed_colour.stroke_width(1),
        ))?;
    }
    chart
        .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())?
        .label("Speed (km/h)")
        .legend(move |(x, y)| {
            PathElement::new(vec![(x, y), (x + 20, y)], speed_colour.stroke_width(2))
        });

    if !any_data {
        no_data_note(&chart, &x_axis, &s_axis)?;
    }
    // Legend placement: the speed line and the load area, in the speed axis' units.
    let to_s =
        |l: f64| s_range.0 + (l - l_range.0) / (l_range.1 - l_range.0) * (s_range.1 - s_range.0);
    let mut occupied = sample_polylines(&lines);
    occupied.extend(
        steps
            .iter()
            .flat_map(|&(x, l)| [(x, to_s(l)), (x, to_s(0.5 * l))]),
    );
    let (lw, lh) = legend_fraction(&["Service load (W, right axis)", "Speed"], plot_w, plot_h);
    let pos = emptiest_corner(&occupied, &s_rect, lw, lh);
    chart
        .configure_series_labels()
        .position(pos)
        .margin(10)
        .label_font((FONT, LEGEND_PX))
        .background_style(WHITE.mix(0.9))
        .border_style(RGBColor(160, 160, 160))
        .draw()?;
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Heat map

struct HeatOpts<'a> {
    title: &'a str,
    x_label: &'a str,
    y_label: &'a str,
    xs: &'a [f64],
    ys: &'a [f64],
    z: &'a [Vec<Option<f64>>],
    z_label: &'a str,
    z_clip: Option<(f64, f64)>,
    mark: Option<&'a (f64, f64, String)>,
}

/// Viridis control points (matplotlib's map at 0, 1/8, …, 1).
const VIRIDIS: [(u8, u8, u8); 9] = [
    (68, 1, 84),
    (71, 44, 122),
    (59, 81, 139),
    (44, 113, 142),
    (33, 144, 141),
    (39, 173, 129),
    (92, 200, 99),
    (170, 220, 50),
    (253, 231, 37),
];

/// A viridis-like colour for `t` in 0..=1 (clamped), by linear interpolation of [`VIRIDIS`].
fn viridis(t: f64) -> RGBColor {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let n = VIRIDIS.len() - 1;
    let f = t * n as f64;
    let i = (f.floor() as usize).min(n - 1);
    let u = f - i as f64;
    let (a, b) = (VIRIDIS[i], VIRIDIS[i + 1]);
    let mix = |p: u8, q: u8| (p as f64 + u * (q as f64 - p as f64)).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// Cell edges for ascending centres: half-way between neighbours, the ends mirrored.
fn cell_edges(c: &[f64]) -> Vec<f64> {
    match c {
        [] => Vec::new(),
        [x] => {
            let d = if *x != 0.0 { x.abs() * 0.1 } else { 0.5 };
            vec![x - d, x + d]
        }
        _ => {
            let mut e = Vec::with_capacity(c.len() + 1);
            e.push(c[0] - 0.5 * (c[1] - c[0]));
            e.extend(c.windows(2).map(|w| 0.5 * (w[0] + w[1])));
            let n = c.len();
            e.push(c[n - 1] + 0.5 * (c[n - 1] - c[n - 2]));
            e
        }
    }
}

fn draw_heat_map<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    o: &HeatOpts<'_>,
) -> Result<(), PlotError> {
    let value = |v: &Option<f64>| v.filter(|z| z.is_finite());
    let data = min_max(o.z.iter().flatten().filter_map(value));
    let (zlo, zhi) = match (o.z_clip, data) {
        (Some(c), _) => c,
        (None, Some((lo, hi))) if hi > lo => (lo, hi),
        (None, Some((lo, hi))) => padded(lo, hi, 0.0),
        (None, None) => (0.0, 1.0),
    };
    let colour_of = |z: f64| viridis((z - zlo) / (zhi - zlo));

    let x_edges = cell_edges(o.xs);
    let y_edges = cell_edges(o.ys);
    let x_range = match (x_edges.first(), x_edges.last()) {
        (Some(&a), Some(&b)) => (a, b),
        _ => (0.0, 1.0),
    };
    let y_range = match (y_edges.first(), y_edges.last()) {
        (Some(&a), Some(&b)) => (a, b),
        _ => (0.0, 1.0),
    };

    const BAR_AREA: u32 = 98;
    let (w, h) = area.dim_in_pixel();
    let titled = area.titled(o.title, (FONT, TITLE_PX))?;
    let (main, bar) = titled.split_horizontally(w.saturating_sub(BAR_AREA));
    let plot_w = w.saturating_sub(BAR_AREA + Y_LABEL_AREA + 20);
    let plot_h = h.saturating_sub(X_LABEL_AREA + 50);
    let x_axis = Axis::linear(x_range.0, x_range.1, tick_target(plot_w, 80), false);
    let y_axis = Axis::linear(y_range.0, y_range.1, tick_target(plot_h, 45), false);

    let mut chart = ChartBuilder::on(&main)
        .margin(10)
        .x_label_area_size(X_LABEL_AREA)
        .y_label_area_size(Y_LABEL_AREA)
        .build_cartesian_2d(x_axis.coord(), y_axis.coord())?;
    chart.plotting_area().fill(&NO_DESIGN.mix(0.35))?;
    mesh(&mut chart, &x_axis, &y_axis, o.x_label, o.y_label, false)?;

    let mut cells = Vec::with_capacity(o.xs.len() * o.ys.len());
    for (j, row) in o.z.iter().enumerate() {
        for (i, v) in row.iter().enumerate() {
            let fill = match value(v) {
                Some(z) => colour_of(z),
                None => NO_DESIGN,
            };
            cells.push(Rectangle::new(
                [(x_edges[i], y_edges[j]), (x_edges[i + 1], y_edges[j + 1])],
                fill.filled(),
            ));
        }
    }
    chart.draw_series(cells)?;
    if data.is_none() {
        no_data_note(&chart, &x_axis, &y_axis)?;
    }

    if let Some((mx, my, label)) = o.mark
        && mx.is_finite()
        && my.is_finite()
    {
        let red = palette(3);
        let p = (*mx, *my);
        chart.draw_series([
            Circle::new(p, 7, WHITE.stroke_width(4)),
            Circle::new(p, 7, red.stroke_width(2)),
        ])?;
        if !label.is_empty() {
            let (px, _) = chart.backend_coord(&p);
            let (xr, _) = chart.plotting_area().get_pixel_range();
            let text_w = (label.chars().count() as f64 * 0.6 * LEGEND_PX as f64).ceil() as i32 + 8;
            let dx = if px + 12 + text_w > xr.end {
                -12 - text_w
            } else {
                12
            };
            let font = (FONT, LEGEND_PX).into_font().color(&BLACK);
            let tag = EmptyElement::at(p)
                + Rectangle::new(
                    [(dx, -22), (dx + text_w, -4)],
                    ShapeStyle::from(WHITE.mix(0.92)).filled(),
                )
                + Text::new(label.clone(), (dx + 4, -19), font);
            chart.plotting_area().draw(&tag)?;
        }
    }

    // The colour bar: its own chart beside the map, with the same vertical layout.
    let bar_axis = {
        let mut a = Axis::linear(zlo, zhi, tick_target(plot_h, 50), false);
        let step = a
            .ticks
            .get(1)
            .zip(a.ticks.first())
            .map_or(zhi - zlo, |(b, c)| b - c);
        let fmt = TickFormat::new(zlo.abs().max(zhi.abs()), step);
        let keep =
            |t: &f64| (t - zlo).abs() > 0.08 * (zhi - zlo) && (zhi - t).abs() > 0.08 * (zhi - zlo);
        let (ticks, labels): (Vec<f64>, Vec<String>) = a
            .ticks
            .iter()
            .zip(&a.labels)
            .filter(|(t, _)| keep(t))
            .map(|(t, l)| (*t, l.clone()))
            .unzip();
        let above = o.z_clip.is_some() && o.z.iter().flatten().filter_map(value).any(|z| z > zhi);
        let below = o.z_clip.is_some() && o.z.iter().flatten().filter_map(value).any(|z| z < zlo);
        let mut t = vec![zlo];
        let mut l = vec![format!(
            "{}{}",
            if below { "≤ " } else { "" },
            fmt.format_exact(zlo)
        )];
        t.extend(ticks);
        l.extend(labels);
        t.push(zhi);
        l.push(format!(
            "{}{}",
            if above { "≥ " } else { "" },
            fmt.format_exact(zhi)
        ));
        if data.is_none() && o.z_clip.is_none() {
            t.clear();
            l.clear();
        }
        a.ticks = t;
        a.labels = l;
        a.minor = Vec::new();
        a
    };
    let unit = Axis {
        lo: 0.0,
        hi: 1.0,
        ticks: Vec::new(),
        labels: Vec::new(),
        minor: Vec::new(),
    };
    let mut bar_chart = ChartBuilder::on(&bar)
        .margin(10)
        .margin_left(0)
        .x_label_area_size(X_LABEL_AREA)
        .right_y_label_area_size(BAR_AREA - 10 - 24)
        .build_cartesian_2d(unit.coord(), bar_axis.coord())?;
    let yf = |v: &f64| bar_axis.label(*v);
    bar_chart
        .configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_desc(o.z_label)
        .y_label_formatter(&yf)
        .label_style((FONT, LABEL_PX))
        .axis_desc_style((FONT, DESC_PX))
        .draw()?;
    const STEPS: usize = 64;
    let dz = (zhi - zlo) / STEPS as f64;
    bar_chart.draw_series((0..STEPS).map(|k| {
        let z0 = zlo + k as f64 * dz;
        let fill = if data.is_none() && o.z_clip.is_none() {
            NO_DESIGN
        } else {
            colour_of(z0 + 0.5 * dz)
        };
        Rectangle::new([(0.0, z0), (1.0, z0 + dz)], fill.filled())
    }))?;
    bar_chart.draw_series(std::iter::once(Rectangle::new(
        [(0.0, zlo), (1.0, zhi)],
        RGBColor(120, 120, 120).stroke_width(1),
    )))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tick_labels_are_short() {
        let f = TickFormat::new(30000.0, 5000.0);
        assert_eq!(f.format(30000.0), "30k");
        assert_eq!(f.format(0.0), "0");
        let f = TickFormat::new(1.0, 0.25);
        assert_eq!(f.format(0.75), "0.75");
        let f = TickFormat::new(0.0001, 0.00002);
        assert_eq!(f.format(0.00004), "4.0e-5");
        assert_eq!(fmt_log_value(100.0), "100");
        assert_eq!(fmt_log_value(0.02), "0.02");
        assert_eq!(fmt_log_value(50_000.0), "50k");
        assert_eq!(fmt_log_value(1e9), "1e9");
        assert_eq!(nice_step(10.0, 5, false), 2.0);
        assert_eq!(nice_step(6.0, 5, true), 1.0);
    }

    #[test]
    fn clipping_splits_and_cuts() {
        let r = Rect {
            x0: 0.0,
            x1: 10.0,
            y0: 0.0,
            y1: 1.0,
        };
        let pts = [(0.0, 0.5), (5.0, 2.0), (10.0, 0.5)].map(Some);
        let lines = clip_polylines(pts, &r);
        assert_eq!(lines.len(), 2);
        assert!(lines.iter().flatten().all(|p| r.contains(*p)));
        let gap = [Some((1.0, 0.5)), None, Some((2.0, 0.5)), Some((3.0, 0.5))];
        let lines = clip_polylines(gap, &r);
        assert_eq!(lines, vec![vec![(1.0, 0.5)], vec![(2.0, 0.5), (3.0, 0.5)]]);
    }

    #[test]
    fn decimation_keeps_extremes() {
        let pts: Vec<(f64, f64)> = (0..10_000).map(|i| (i as f64, (i % 97) as f64)).collect();
        let d = decimate(&pts, 100);
        assert!(d.len() <= 400);
        assert_eq!(d.iter().map(|p| p.1).fold(f64::MIN, f64::max), 96.0);
        assert_eq!(d.first(), pts.first());
        assert_eq!(d.last(), pts.last());
    }
}
