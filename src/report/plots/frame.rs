//! The linear chart frame that line, point, scatter and histogram charts share
//! ([`Frame`]): two linear axes whose tick counts follow the plotting area's size, the
//! plotters chart over them with the charts' one margin and label areas, and the mesh
//! (grid, tick labels, axis descriptions) written from the axes' own labels.
//!
//! A chart computes its data ranges, describes each axis as a [`Scale`] (range, pixels per
//! tick, integer ticks) and builds the frame on the area left beside its title and legend;
//! it may rewrite tick labels ([`Frame::x`]) before it draws the mesh ([`Frame::mesh`]).

use plotters::coord::Shift;
use plotters::prelude::*;

use super::PlotError;
use super::axes::{self, Axis, Tk, X_LABEL_AREA, Y_LABEL_AREA, tick_target};
use super::geometry::Rect;

/// One linear axis before the frame knows its size: the range, about how many pixels a
/// tick takes, and whether ticks are whole numbers.
#[derive(Debug, Clone, Copy)]
pub(super) struct Scale {
    pub lo: f64,
    pub hi: f64,
    pub per_tick: u32,
    pub integer: bool,
    /// Where the coordinate ends when it reaches past the ticked range (e.g. a histogram's
    /// extra bars after the last bin): ticks stay within `lo..=hi`.
    pub end: Option<f64>,
}

impl Scale {
    /// A scale over `range` with about one tick per `per_tick` pixels.
    pub fn new(range: (f64, f64), per_tick: u32) -> Self {
        Scale {
            lo: range.0,
            hi: range.1,
            per_tick,
            integer: false,
            end: None,
        }
    }

    /// Whole-number ticks when `yes`.
    pub fn integer(self, yes: bool) -> Self {
        Scale {
            integer: yes,
            ..self
        }
    }

    /// The coordinate reaches on to `end` (beyond the ticked range).
    pub fn reaching(self, end: f64) -> Self {
        Scale {
            end: Some(end),
            ..self
        }
    }

    fn axis(&self, pixels: u32) -> Axis {
        let mut a = Axis::linear(
            self.lo,
            self.hi,
            tick_target(pixels, self.per_tick),
            self.integer,
        );
        if let Some(end) = self.end {
            a.hi = end;
        }
        a
    }
}

/// The plotting area's size within a chart area, px, as the tick counts assume it: the
/// label areas and margins taken off.
pub(super) fn plot_size<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>) -> (u32, u32) {
    let (w, h) = area.dim_in_pixel();
    (
        w.saturating_sub(Y_LABEL_AREA + 20),
        h.saturating_sub(X_LABEL_AREA + 20),
    )
}

/// A chart over two linear axes.
pub(super) struct Frame<'a, DB: DrawingBackend> {
    pub chart: ChartContext<'a, DB, Cartesian2d<Tk, Tk>>,
    pub x: Axis,
    pub y: Axis,
}

impl<'a, DB: DrawingBackend + 'a> Frame<'a, DB> {
    /// The frame of `x` and `y` on `area`, with `extra_x_label_px` more room under the x
    /// axis (e.g. a second row of labels).
    pub fn new(
        area: &'a DrawingArea<DB, Shift>,
        x: Scale,
        y: Scale,
        extra_x_label_px: u32,
    ) -> Result<Self, PlotError> {
        let (pw, ph) = plot_size(area);
        Self::of_axes(area, x.axis(pw), y.axis(ph), extra_x_label_px)
    }

    /// The frame of axes made elsewhere (e.g. a log-count x axis in plot space).
    pub fn of_axes(
        area: &'a DrawingArea<DB, Shift>,
        x: Axis,
        y: Axis,
        extra_x_label_px: u32,
    ) -> Result<Self, PlotError> {
        let chart = ChartBuilder::on(area)
            .margin(10)
            .margin_right(16)
            .x_label_area_size(X_LABEL_AREA + extra_x_label_px)
            .y_label_area_size(Y_LABEL_AREA)
            .build_cartesian_2d(x.coord(), y.coord())?;
        Ok(Frame { chart, x, y })
    }

    /// Draws the grid, the axes' tick labels and the descriptions `x_desc`, `y_desc`.
    pub fn mesh(&mut self, x_desc: &str, y_desc: &str) -> Result<(), PlotError> {
        let (x, y) = (&self.x, &self.y);
        let xf = |v: &f64| x.label(*v);
        let yf = |v: &f64| y.label(*v);
        axes::mesh(&mut self.chart, x_desc, y_desc, &xf, &yf, true)
    }

    /// The frame's data rectangle.
    pub fn rect(&self) -> Rect {
        Rect::of(&self.x, &self.y)
    }
}
