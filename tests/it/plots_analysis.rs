//! The calibration and uncertainty charts: measured-against-model overlays, points with fitted
//! curves, tornado bars and histograms of several series share the plots' axes and legends
//! (beside the data, never on it), and bad arguments are errors, not panics.

use crate::plots::{BLUE, GREEN, ORANGE, check, texts};
use raps::report::plots::{
    Histogram, PointsAndCurves, Series, Size, Tornado, TornadoBar, histogram, overlay,
    points_and_curves, share_histogram, tornado,
};

/// `(x, y)` of the `<text>` reading `label`.
fn text_at(svg: &str, label: &str) -> (f64, f64) {
    let doc = roxmltree::Document::parse(svg).unwrap();
    let n = doc
        .descendants()
        .find(|n| n.has_tag_name("text") && n.text().map(str::trim) == Some(label))
        .unwrap_or_else(|| panic!("no text {label:?}"));
    let num = |a: &str| n.attribute(a).unwrap().parse::<f64>().unwrap();
    (num("x"), num("y"))
}

/// The largest x of any polyline point or rect edge drawn in `colour`.
fn right_edge(svg: &str, colour: &str) -> f64 {
    let doc = roxmltree::Document::parse(svg).unwrap();
    let mut right = f64::MIN;
    for n in doc.descendants() {
        let painted = [n.attribute("stroke"), n.attribute("fill")]
            .iter()
            .flatten()
            .any(|c| c.eq_ignore_ascii_case(colour));
        if !painted {
            continue;
        }
        if let Some(pts) = n.attribute("points") {
            for p in pts.split_whitespace() {
                right = right.max(p.split(',').next().unwrap().parse().unwrap());
            }
        }
        if let (Some(x), Some(w)) = (n.attribute("x"), n.attribute("width")) {
            right = right.max(x.parse::<f64>().unwrap() + w.parse::<f64>().unwrap());
        }
    }
    right
}

/// Number of points of the longest polyline drawn in `colour`.
fn longest_line(svg: &str, colour: &str) -> usize {
    let doc = roxmltree::Document::parse(svg).unwrap();
    doc.descendants()
        .filter(|n| {
            n.attribute("stroke")
                .is_some_and(|c| c.eq_ignore_ascii_case(colour))
        })
        .filter_map(|n| n.attribute("points"))
        .map(|p| p.split_whitespace().count())
        .max()
        .unwrap_or(0)
}

#[test]
fn overlay_thins_long_logs_and_keeps_the_legend_beside_them() {
    let size = Size::new(900, 380);
    let t: Vec<f64> = (0..20_000).map(|k| k as f64).collect();
    let measured: Vec<f64> = t
        .iter()
        .map(|s| 0.8 - s * 1e-5 + 0.01 * (s * 0.7).sin())
        .collect();
    let model: Vec<f64> = t.iter().map(|s| 0.8 - s * 1e-5).collect();
    let svg = overlay(
        "SOC: measured and model",
        "soc [-]",
        &t,
        &measured,
        &model,
        size,
    )
    .unwrap();
    check(
        &svg,
        size,
        &[
            "SOC: measured and model",
            "measured",
            "model",
            "Time [h]",
            "soc [-]",
        ],
        &[BLUE, ORANGE],
    );
    assert!(longest_line(&svg, BLUE) < 4_000, "not thinned");
    let data = right_edge(&svg, BLUE).max(right_edge(&svg, ORANGE));
    assert!(text_at(&svg, "measured").0 > data);
    // A short log is in minutes; mismatched lengths are an error.
    let svg = overlay("Short", "y", &t[..600], &model[..600], &model[..600], size).unwrap();
    check(&svg, size, &["Time [min]"], &[BLUE]);
    assert!(overlay("Bad", "y", &t, &model[..3], &model, size).is_err());
}

#[test]
fn points_and_curves_share_colours_and_include_zero() {
    let size = Size::new(900, 420);
    let pts: Vec<(f64, f64)> = (0..60)
        .map(|k| {
            let s = 2000.0 + 100.0 * k as f64;
            (s, 40.0 + 0.01 * s + (k % 7) as f64)
        })
        .collect();
    let curve = vec![(2000.0, 60.0), (4000.0, 80.0), (8000.0, 120.0)];
    let o = PointsAndCurves {
        title: "Maximum current against generator speed",
        x_label: "Generator speed [rpm]",
        y_label: "Current [A]",
        points: &[Series::new("bench points", pts)],
        curves: &[Series::new("fitted max current", curve)],
    };
    let svg = points_and_curves(&o, size).unwrap();
    let n = check(
        &svg,
        size,
        &["bench points", "fitted max current", "0", "Current [A]"],
        &[BLUE],
    );
    assert!(n > 60 + 3, "{n}");
    let empty = PointsAndCurves {
        points: &[],
        curves: &[],
        ..o
    };
    assert!(texts(&points_and_curves(&empty, size).unwrap()).contains(&"no data".to_string()));
}

#[test]
fn tornado_puts_the_widest_swing_on_top() {
    let size = Size::new(900, 300);
    let bar = |label: &str, lo: f64, hi: f64| TornadoBar {
        label: label.into(),
        at_low: lo,
        at_high: hi,
        low_text: format!("{label} low"),
        high_text: format!("{label} high"),
    };
    let bars = [
        bar("narrow", -10.0, 12.0),
        bar("wide", 100.0, -150.0),
        bar("one side", 5.0, 30.0),
    ];
    let o = Tornado {
        title: "Saving",
        x_label: "Total saving [$]",
        nominal: 0.0,
        bars: &bars,
        low_label: "at 10 %",
        high_label: "at 90 %",
        nominal_label: "nominal",
    };
    let svg = tornado(&o, size).unwrap();
    check(
        &svg,
        size,
        &["wide low", "one side high", "at 10 %", "nominal"],
        &[BLUE, ORANGE],
    );
    let y = |l: &str| text_at(&svg, l).1;
    assert!(y("wide") < y("one side") && y("one side") < y("narrow"));
    // Values are written outside their bars, inside the chart.
    let (x_low, _) = text_at(&svg, "wide high");
    assert!(x_low > 150.0, "{x_low}");
    assert!(text_at(&svg, "wide low").0 < f64::from(size.width) - 20.0);
    let svg = tornado(&Tornado { bars: &[], ..o }, size).unwrap();
    assert!(texts(&svg).contains(&"no data".to_string()));
}

#[test]
fn histograms_of_several_series_use_distinct_colours_and_reference_lines() {
    let size = Size::new(900, 420);
    let wave = |c: f64| -> Vec<f64> {
        (0..400)
            .map(|k| c + 300.0 * (k as f64 * 0.37).sin())
            .collect()
    };
    let series = vec![
        ("design A".to_string(), wave(-2000.0)),
        ("design B".to_string(), wave(-1500.0)),
        ("design C".to_string(), wave(-1200.0)),
    ];
    let svg = share_histogram(
        "Total saving over the scenarios",
        "Total saving [$]",
        "Share of scenarios [%]",
        &series,
        40,
        &[("break-even".to_string(), 0.0)],
        size,
    )
    .unwrap();
    for c in [BLUE, ORANGE, GREEN] {
        assert!(check(&svg, size, &["design A", "break-even", "0"], &[c]) > 5);
    }
    let data = [BLUE, ORANGE, GREEN]
        .iter()
        .map(|c| right_edge(&svg, c))
        .fold(f64::MIN, f64::max);
    assert!(text_at(&svg, "design C").0 > data);
    assert!(share_histogram("h", "x", "y", &series, 0, &[], size).is_err());

    // One series with count labels and an extra bar (the fleet report's payback).
    let edges = [0.0, 1.0, 2.0, 3.0];
    let one = [(String::new(), vec![2.0, 5.0, 1.0])];
    let o = Histogram {
        title: "Payback",
        x_label: "Payback [years]",
        y_label: "Vehicles",
        edges: &edges,
        series: &one,
        extra: &[("never".to_string(), 3.0)],
        vlines: &[],
        count_labels: true,
    };
    let svg = histogram(&o, Size::new(620, 380)).unwrap();
    check(&svg, Size::new(620, 380), &["5", "never", "3"], &[BLUE]);
    assert!(
        histogram(
            &Histogram {
                edges: &edges[..2],
                ..o
            },
            size
        )
        .is_err()
    );
    assert!(
        histogram(
            &Histogram {
                series: &series[..2]
                    .iter()
                    .map(|s| (s.0.clone(), vec![1.0; 3]))
                    .collect::<Vec<_>>(),
                ..o
            },
            size
        )
        .is_err(),
        "count labels are for one series"
    );
}
