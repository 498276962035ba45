//! Measured against model over time ([`draw_overlay`]): one channel of a log (SOC, a current,
//! the fuel rate, …) and the model's value of it, as a line chart ([`super::xy`]) with time in
//! minutes up to 2 h, in hours beyond (thesis Fig. 5-12). The measured trace is drawn first,
//! the model over it; long traces are thinned by the line chart.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::axes::{desc, min_max, time_unit};
use super::xy::{XyPlot, draw_xy};
use super::{PlotError, Series, YScale};

/// Draws `measured` and `model` against `time_s` (s) on `area`, y described by `y_label`; the
/// three slices have equal lengths (checked by [`fn@super::overlay`]).
pub fn draw_overlay<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    y_label: &str,
    time_s: &[f64],
    measured: &[f64],
    model: &[f64],
) -> Result<(), PlotError> {
    let (unit_s, unit) = time_unit(min_max(time_s.iter().copied()));
    let trace = |label: &str, y: &[f64]| {
        Series::new(
            label,
            time_s
                .iter()
                .zip(y)
                .map(|(t, v)| (t / unit_s, *v))
                .collect(),
        )
    };
    let series = [trace("measured", measured), trace("model", model)];
    let o = XyPlot {
        title,
        x_label: &desc("Time", unit),
        y_label,
        series: &series,
        hlines: &[],
        y_scale: YScale::Linear,
        y_range: None,
        markers: false,
    };
    draw_xy(area, &o)
}
