//! SVG plots: every chart renders realistic data as well-formed SVG of the requested size
//! with its title, legend and data elements; degenerate data never panics.

use raps::report::plots::{
    Cell, HeatMap, PlotError, Series, Size, YScale, heat_map, line_chart, marker_chart,
    speed_and_load,
};

/// A heat map with the usual axis labels.
pub(crate) fn hm(
    title: &str,
    xs: &[f64],
    ys: &[f64],
    z: &[Vec<Cell>],
    z_clip: Option<(f64, f64)>,
    mark: Option<(f64, f64, &str)>,
    size: Size,
) -> Result<String, PlotError> {
    heat_map(
        &HeatMap {
            title,
            x_label: "SOC_low",
            y_label: "SOC_high",
            xs,
            ys,
            z,
            z_label: "J [$]",
            z_clip,
            mark,
        },
        size,
    )
}

/// Parses `svg`, checks the root, size and texts, and returns the number of data elements
/// (polylines, paths, circles and rects not counting the white background) drawn in one of
/// `colours` (`#RRGGBB`, as stroke or fill).
pub(crate) fn check(svg: &str, size: Size, texts: &[&str], colours: &[&str]) -> usize {
    dump(svg);
    let doc = roxmltree::Document::parse(svg).expect("SVG is well-formed XML");
    let root = doc.root_element();
    assert_eq!(root.tag_name().name(), "svg");
    assert_eq!(
        root.attribute("width"),
        Some(size.width.to_string().as_str())
    );
    assert_eq!(
        root.attribute("height"),
        Some(size.height.to_string().as_str())
    );
    let all_text: Vec<String> = doc
        .descendants()
        .filter(|n| n.has_tag_name("text"))
        .map(|n| n.text().unwrap_or("").trim().to_string())
        .collect();
    for t in texts {
        assert!(
            all_text.iter().any(|s| s == t),
            "text {t:?} missing; have {all_text:?}"
        );
    }
    for label in &all_text {
        assert!(label.chars().count() < 60, "overlong label {label:?}");
    }
    doc.descendants()
        .filter(|n| {
            ["polyline", "path", "circle", "rect", "polygon"].contains(&n.tag_name().name())
        })
        .filter(|n| {
            let paint = [n.attribute("stroke"), n.attribute("fill")];
            paint
                .iter()
                .flatten()
                .any(|p| colours.iter().any(|c| p.eq_ignore_ascii_case(c)))
        })
        .count()
}

/// With `RAPS_PLOT_DIR` set, each rendered SVG is also written there for a visual check.
fn dump(svg: &str) {
    if let Some(dir) = std::env::var_os("RAPS_PLOT_DIR") {
        use std::sync::atomic::{AtomicUsize, Ordering};
        static N: AtomicUsize = AtomicUsize::new(0);
        let name = format!(
            "{}-{}.svg",
            std::thread::current()
                .name()
                .unwrap_or("plot")
                .replace("::", "-"),
            N.fetch_add(1, Ordering::Relaxed)
        );
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(std::path::Path::new(&dir).join(name), svg).unwrap();
    }
}

/// Every `<text>` of the document.
pub(crate) fn texts(svg: &str) -> Vec<String> {
    let doc = roxmltree::Document::parse(svg).unwrap();
    doc.descendants()
        .filter(|n| n.has_tag_name("text"))
        .map(|n| n.text().unwrap_or("").trim().to_string())
        .collect()
}

pub(crate) const BLUE: &str = "#1F77B4";
pub(crate) const ORANGE: &str = "#FF7F0E";
pub(crate) const GREEN: &str = "#2CA02C";

fn convergence() -> Vec<Series> {
    let curve = |j0: f64, rate: f64| -> Vec<(f64, f64)> {
        (0..=40)
            .map(|k| (k as f64 * 50.0, 30_000.0 + j0 * (-rate * k as f64).exp()))
            .collect()
    };
    vec![
        Series::new("Nelder–Mead", curve(9000.0, 0.15)),
        Series::new("differential evolution", curve(12_000.0, 0.08)),
        Series::new("random search", curve(15_000.0, 0.03)),
    ]
}

#[test]
fn line_chart_renders_series_legend_and_reference_line() {
    let size = Size::default();
    let hl = vec![("exhaustive optimum".to_string(), 30_100.0)];
    let svg = line_chart(
        "Optimiser convergence",
        "evaluations",
        "best J ($)",
        &convergence(),
        &hl,
        YScale::Linear,
        None,
        size,
    )
    .unwrap();
    let n = check(
        &svg,
        size,
        &[
            "Optimiser convergence",
            "evaluations",
            "best J ($)",
            "Nelder–Mead",
            "differential evolution",
            "random search",
            "exhaustive optimum",
        ],
        &[BLUE, ORANGE, GREEN],
    );
    assert!(n >= 3, "one line per series, got {n}");
    // Large $ values get thousands separators (k from 100,000), never 15 digits.
    let t = texts(&svg);
    assert!(
        t.iter().any(|s| s.contains(',') || s.ends_with('k')),
        "separated or k labels expected in {t:?}"
    );
    assert!(t.iter().all(|s| !s.contains("000000")), "{t:?}");
}

#[test]
fn line_chart_with_fixed_y_range_and_custom_size() {
    let size = Size::new(640, 360);
    let svg = line_chart(
        "Zoomed",
        "evaluations",
        "best J ($)",
        &convergence(),
        &[],
        YScale::Linear,
        Some((29_000.0, 35_000.0)),
        size,
    )
    .unwrap();
    assert!(
        check(
            &svg,
            size,
            &["Zoomed", "random search"],
            &[BLUE, ORANGE, GREEN]
        ) >= 3
    );
}

#[test]
fn line_chart_log_scale_skips_non_positive_points() {
    let size = Size::default();
    let err: Vec<(f64, f64)> = (0..30).map(|k| (k as f64, 1e4 * 0.5f64.powi(k))).collect();
    let mut with_bad = err.clone();
    with_bad.push((30.0, 0.0));
    with_bad.push((31.0, -5.0));
    let series = [
        Series::new("gap to optimum", with_bad),
        Series::new("only zeros", vec![(1.0, 0.0)]),
    ];
    let hl = [("tolerance".to_string(), 1e-2)];
    let svg = line_chart(
        "Log gap",
        "iteration",
        "gap ($)",
        &series,
        &hl,
        YScale::Log10,
        None,
        size,
    )
    .unwrap();
    assert!(
        check(
            &svg,
            size,
            &["Log gap", "gap to optimum", "only zeros", "tolerance"],
            &[BLUE]
        ) >= 1
    );
    let t = texts(&svg);
    assert!(
        t.iter().any(|s| s == "100"),
        "decade labels expected in {t:?}"
    );
    // An explicit range must be positive on a log scale.
    let bad = line_chart(
        "x",
        "x",
        "y",
        &series,
        &[],
        YScale::Log10,
        Some((0.0, 10.0)),
        size,
    );
    assert!(matches!(bad, Err(PlotError::Input(_))));
    // A narrow log range (less than a decade) still gets ticks.
    let narrow = [Series::new("narrow", vec![(0.0, 120.0), (1.0, 180.0)])];
    let svg = line_chart("Narrow", "x", "y", &narrow, &[], YScale::Log10, None, size).unwrap();
    check(&svg, size, &["Narrow"], &[BLUE]);
    assert!(texts(&svg).len() >= 8);
}

#[test]
fn marker_chart_draws_a_circle_per_point_and_integer_ticks() {
    let size = Size::default();
    let series = [
        Series::new(
            "EV12_140X",
            (2..=8)
                .map(|n| (n as f64, 31_000.0 + 400.0 * (n as f64 - 4.0).powi(2)))
                .collect(),
        ),
        Series::new(
            "GBS_100AH_4S",
            (1..=6)
                .map(|n| (n as f64, 30_500.0 + 700.0 * (n as f64 - 3.0).powi(2)))
                .collect(),
        ),
    ];
    let svg = marker_chart("J vs bank count", "banks", "J ($)", &series, size).unwrap();
    check(
        &svg,
        size,
        &[
            "J vs bank count",
            "banks",
            "J ($)",
            "EV12_140X",
            "GBS_100AH_4S",
        ],
        &[BLUE, ORANGE],
    );
    let doc = roxmltree::Document::parse(&svg).unwrap();
    let circles = doc
        .descendants()
        .filter(|n| n.has_tag_name("circle"))
        .count();
    assert!(circles >= 13, "13 points (+ legend markers), got {circles}");
    // x ticks are whole numbers of banks.
    let t = texts(&svg);
    for k in 1..=8 {
        assert!(
            t.iter().any(|s| *s == k.to_string()),
            "tick {k} missing in {t:?}"
        );
    }
    assert!(!t.iter().any(|s| s == "2.5" || s == "1.5"), "{t:?}");
}

/// A synthetic 8 h day at 1 Hz: stop-and-go driving, a stepped reefer load.
fn day() -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let n = 8 * 3600;
    let t: Vec<f64> = (0..n).map(|i| i as f64).collect();
    let v = t
        .iter()
        .map(|&s| {
            let phase = (s / 300.0).fract();
            if phase < 0.7 {
                45.0 * (std::f64::consts::PI * phase / 0.7).sin()
            } else {
                0.0
            }
        })
        .collect();
    let l = t
        .iter()
        .map(|&s| {
            if ((s / 1800.0) as u32).is_multiple_of(2) {
                1500.0
            } else {
                800.0
            }
        })
        .collect();
    (t, v, l)
}

#[test]
fn speed_and_load_renders_both_axes() {
    let size = Size::new(1000, 400);
    let (t, v, l) = day();
    let svg = speed_and_load("Reefer delivery day", &t, &v, &l, size).unwrap();
    let n = check(
        &svg,
        size,
        &[
            "Reefer delivery day",
            "Time [h]",
            "Speed [km/h]",
            "Service load [W]",
            "Speed (left axis)",
            "Service load (right axis)",
        ],
        &[BLUE, ORANGE],
    );
    assert!(n >= 2, "speed line and load area, got {n}");
    assert!(
        svg.len() < 600_000,
        "long days are thinned, got {} bytes",
        svg.len()
    );
    // A short trace is shown in minutes.
    let svg = speed_and_load("Short", &t[..1200], &v[..1200], &l[..1200], size).unwrap();
    check(&svg, size, &["Short", "Time [min]"], &[BLUE, ORANGE]);
    // Mismatched lengths are an error, not a panic.
    assert!(matches!(
        speed_and_load("x", &t[..10], &v[..9], &l[..10], size),
        Err(PlotError::Input(_))
    ));
}

/// SOC grid 0.10..0.60 × 0.40..1.00 in 0.05 steps: impossible where SOC_high < SOC_low +
/// 0.05; with `infeasible`, the designs with SOC_low < 0.16 are infeasible.
pub(crate) fn soc_grid(infeasible: bool) -> (Vec<f64>, Vec<f64>, Vec<Vec<Cell>>) {
    let xs: Vec<f64> = (0..11).map(|i| 0.10 + 0.05 * i as f64).collect();
    let ys: Vec<f64> = (0..13).map(|j| 0.40 + 0.05 * j as f64).collect();
    let z = ys
        .iter()
        .map(|&h| {
            xs.iter()
                .map(|&l| {
                    if h < l + 0.05 - 1e-9 {
                        Cell::Impossible
                    } else if infeasible && l < 0.16 {
                        Cell::Infeasible
                    } else {
                        Cell::Feasible(
                            30_000.0 + 40_000.0 * ((l - 0.3).powi(2) + (h - 0.85).powi(2)),
                        )
                    }
                })
                .collect()
        })
        .collect();
    (xs, ys, z)
}

#[test]
fn heat_map_renders_cells_colour_bar_and_marker() {
    let size = Size::new(800, 500);
    let (xs, ys, z) = soc_grid(false);
    let svg = hm(
        "J over SOC window",
        &xs,
        &ys,
        &z,
        None,
        Some((0.30, 0.85, "optimum")),
        size,
    )
    .unwrap();
    check(
        &svg,
        size,
        &[
            "J over SOC window",
            "SOC_low",
            "SOC_high",
            "J [$]",
            "optimum",
        ],
        &[],
    );
    let doc = roxmltree::Document::parse(&svg).unwrap();
    let rects = doc.descendants().filter(|n| n.has_tag_name("rect")).count();
    assert!(
        rects >= 11 * 13 + 64,
        "cells and colour-bar steps, got {rects}"
    );
    // The colour bar shows the min and the max.
    let t = texts(&svg);
    assert!(t.iter().any(|s| s == "30,000"), "min label in {t:?}");
}

#[test]
fn degenerate_data_never_panics() {
    let size = Size::default();
    let cases: Vec<Vec<Series>> = vec![
        vec![],
        vec![Series::new("empty", vec![])],
        vec![Series::new("one point", vec![(3.0, 7.0)])],
        vec![Series::new(
            "flat",
            vec![(0.0, 5.0), (1.0, 5.0), (2.0, 5.0)],
        )],
        vec![Series::new("flat zero", vec![(0.0, 0.0), (1.0, 0.0)])],
        vec![Series::new("same x", vec![(2.0, 1.0), (2.0, 3.0)])],
        vec![Series::new(
            "non-finite",
            vec![
                (0.0, 1.0),
                (1.0, f64::NAN),
                (2.0, f64::INFINITY),
                (f64::NAN, 3.0),
                (3.0, 2.0),
                (4.0, 2.5),
            ],
        )],
        vec![Series::new(
            "all NaN",
            vec![(f64::NAN, f64::NAN), (1.0, f64::NEG_INFINITY)],
        )],
        vec![Series::new("huge", vec![(0.0, 1e300), (1.0, -1e300)])],
        vec![Series::new("tiny", vec![(0.0, 1e-7), (1.0, 3e-7)])],
    ];
    for series in &cases {
        for scale in [YScale::Linear, YScale::Log10] {
            let svg = line_chart("Edge", "x", "y", series, &[], scale, None, size).unwrap();
            let labels: Vec<&str> = series.iter().map(|s| s.label.as_str()).collect();
            check(&svg, size, &[&["Edge"], labels.as_slice()].concat(), &[]);
        }
        let svg = marker_chart("Edge markers", "n", "y", series, size).unwrap();
        check(&svg, size, &["Edge markers"], &[]);
    }
    // Nothing drawable: a "no data" note.
    let svg = line_chart("Empty", "x", "y", &[], &[], YScale::Linear, None, size).unwrap();
    assert!(texts(&svg).iter().any(|s| s == "no data"));
    // A reference line alone, a non-finite one, and a range that hides everything.
    let hl = [("ref".to_string(), 2.0), ("bad".to_string(), f64::NAN)];
    let svg = line_chart("Ref only", "x", "y", &[], &hl, YScale::Linear, None, size).unwrap();
    check(&svg, size, &["Ref only", "ref", "bad"], &[]);
    let s = [Series::new("outside", vec![(0.0, 100.0), (1.0, 200.0)])];
    let svg = line_chart(
        "Hidden",
        "x",
        "y",
        &s,
        &hl,
        YScale::Linear,
        Some((0.0, 1.0)),
        size,
    )
    .unwrap();
    check(&svg, size, &["Hidden", "outside"], &[]);
    // Tiny sizes are refused.
    assert!(matches!(
        line_chart(
            "x",
            "x",
            "y",
            &[],
            &[],
            YScale::Linear,
            None,
            Size::new(10, 10)
        ),
        Err(PlotError::Size { .. })
    ));

    // speed_and_load: empty, one sample, non-finite samples.
    for (t, v, l) in [
        (vec![], vec![], vec![]),
        (vec![0.0], vec![10.0], vec![500.0]),
        (
            vec![0.0, 1.0, 2.0, f64::NAN],
            vec![f64::NAN, 5.0, f64::INFINITY, 3.0],
            vec![100.0, f64::NAN, 100.0, 100.0],
        ),
        (vec![0.0, 1.0], vec![0.0, 0.0], vec![0.0, 0.0]),
    ] {
        let svg = speed_and_load("Edge day", &t, &v, &l, size).unwrap();
        check(&svg, size, &["Edge day"], &[]);
    }

    // heat_map: nothing feasible, empty grid, one cell, all equal, non-finite values, a NaN
    // marker.
    let xs = [0.2, 0.3, 0.4];
    let ys = [0.5, 0.6];
    let none = vec![vec![Cell::Infeasible; 3]; 2];
    let svg = hm("All none", &xs, &ys, &none, None, None, size).unwrap();
    check(&svg, size, &["All none", "no data"], &[]);
    let svg = hm(
        "All none clipped",
        &xs,
        &ys,
        &none,
        Some((0.0, 1.0)),
        None,
        size,
    )
    .unwrap();
    check(&svg, size, &["All none clipped"], &[]);
    let svg = hm("Empty grid", &[], &[], &[], None, None, size).unwrap();
    check(&svg, size, &["Empty grid"], &[]);
    let one = vec![vec![Cell::Feasible(4.0)]];
    let svg = hm(
        "One",
        &[0.3],
        &[0.8],
        &one,
        None,
        Some((0.3, 0.8, "only")),
        size,
    )
    .unwrap();
    check(&svg, size, &["One", "only"], &[]);
    let flat = vec![vec![Cell::Feasible(7.0); 3]; 2];
    let svg = hm("Flat", &xs, &ys, &flat, None, None, size).unwrap();
    check(&svg, size, &["Flat"], &[]);
    let nan = vec![
        vec![
            Cell::Feasible(f64::NAN),
            Cell::Feasible(1.0),
            Cell::Feasible(f64::INFINITY),
        ],
        vec![Cell::Feasible(2.0), Cell::Impossible, Cell::Feasible(1e9)],
    ];
    let svg = hm(
        "NaN",
        &xs,
        &ys,
        &nan,
        Some((0.0, 5.0)),
        Some((f64::NAN, 0.5, "nowhere")),
        size,
    )
    .unwrap();
    check(&svg, size, &["NaN"], &[]);
}

#[test]
fn text_is_escaped() {
    let size = Size::default();
    let s = [Series::new("a < b & c", vec![(0.0, 1.0), (1.0, 2.0)])];
    let svg = line_chart(
        "<J> & \"cost\"",
        "x",
        "y",
        &s,
        &[],
        YScale::Linear,
        None,
        size,
    )
    .unwrap();
    check(&svg, size, &["<J> & \"cost\"", "a < b & c"], &[BLUE]);
}
