//! The fleet report's figures: the saving-vs-capex curve of the budget plan
//! ([`budget_curve`]), the payback histogram ([`payback_histogram`]), idle share against
//! saving ([`idle_scatter`]), and the fleet-standard landscape: the fleet's J over the
//! standard pack's thresholds ([`standard_landscape`]) and its best saving by bank and count
//! ([`standard_by_count`]).

use crate::fleet::analysis::FleetStudy;
use crate::report::ReportError;
use crate::report::doc::Block;
use crate::report::plots::{self, Cell, HeatMap, Series, Size, YScale, desc};
use crate::report::plots::{Histogram, Scatter, ScatterPoint, histogram, scatter};

fn figure(
    file: &str,
    caption: String,
    svg: Result<String, plots::PlotError>,
    half: bool,
) -> Result<Block, ReportError> {
    Ok(Block::Figure {
        file: file.to_string(),
        caption,
        svg: svg?,
        half,
    })
}

/// The best saving for every budget (a step curve), with the budget marked.
pub fn budget_curve(s: &FleetStudy) -> Result<Block, ReportError> {
    let f = &s.plan.frontier;
    let mut pts: Vec<(f64, f64)> = Vec::new();
    for p in f {
        if let Some(&(_, last)) = pts.last() {
            pts.push((p.budget_money, last));
        }
        pts.push((p.budget_money, p.value_money()));
    }
    pts.push((
        s.plan.solved_money.max(1.0),
        f.last().map_or(0.0, |p| p.value_money()),
    ));
    // Under `--objective npv` the curve is the NPV's (what the plan maximised).
    let (what, title, caption, axis) = if super::verdict::by_npv(s) {
        (
            "best NPV for the budget",
            "NPV against capital spent (the plan's efficient frontier)",
            format!(
                "The largest {} for every capital budget",
                super::verdict::npv_at(s)
            ),
            "NPV",
        )
    } else {
        (
            "best saving for the budget",
            "Saving against capital spent (the plan's efficient frontier)",
            "The largest saving over the horizon for every capital budget".to_string(),
            "Saving over the horizon",
        )
    };
    // The budget line spans the curve's height (some height when nothing saves money).
    let top = pts.iter().map(|p| p.1).fold(1.0, f64::max);
    let mut series = vec![Series::new(what, pts)];
    if let Some(b) = s.plan.budget_money {
        series.push(Series::new(
            format!("budget {}", crate::report::format::amount(b, s.currency)),
            vec![(b, 0.0), (b, top)],
        ));
    }
    figure(
        "budget_curve.svg",
        format!(
            "{caption} (multiple-choice knapsack over each vehicle's capex–{} options, capex in {} steps); the plan at the budget is the table above",
            if super::verdict::by_npv(s) {
                "NPV"
            } else {
                "saving"
            },
            crate::report::format::amount(s.plan.resolution_money, s.currency)
        ),
        plots::line_chart(
            title,
            &desc("Capital budget", s.currency.symbol()),
            &desc(axis, s.currency.symbol()),
            &series,
            &[],
            YScale::Linear,
            None,
            Size::new(900, 380),
        ),
        false,
    )
}

/// Paybacks of every vehicle's optimum, weighted by the vehicles each entry stands for.
pub fn payback_histogram(s: &FleetStudy) -> Result<Block, ReportError> {
    let h = s.horizon_years.max(1.0);
    let finite: Vec<(f64, f64)> = s
        .vehicles
        .iter()
        .filter_map(|r| r.optimum().map(|b| (b.payback_years, r.weight)))
        .filter(|(p, _)| p.is_finite())
        .collect();
    let hi = finite
        .iter()
        .map(|p| p.0)
        .fold(h, f64::max)
        .min(4.0 * h)
        .ceil();
    let width = if hi <= 6.0 { 0.5 } else { 1.0 };
    let bins = (hi / width).ceil().max(1.0) as usize;
    let edges: Vec<f64> = (0..=bins).map(|k| k as f64 * width).collect();
    let mut counts = vec![0.0; bins];
    let mut beyond = 0.0;
    for (p, w) in &finite {
        let k = (p / width).floor() as usize;
        if k < bins {
            counts[k] += w;
        } else {
            beyond += w;
        }
    }
    let never: f64 = s
        .vehicles
        .iter()
        .filter(|r| r.optimum().is_some_and(|b| !b.payback_years.is_finite()))
        .map(|r| r.weight)
        .sum();
    let none: f64 = s
        .vehicles
        .iter()
        .filter(|r| r.optimum().is_none())
        .map(|r| r.weight)
        .sum();
    let mut extra = Vec::new();
    if beyond > 0.0 {
        extra.push((format!("> {hi:.0}"), beyond));
    }
    extra.push(("never".to_string(), never));
    if none > 0.0 {
        extra.push(("no design".to_string(), none));
    }
    figure(
        "payback_histogram.svg",
        format!(
            "Net payback of each vehicle's optimum (investment over the yearly fuel saving less plug-in electricity), vehicles counted with their entry's count{}; a RAPS pays back within the horizon left of the dashed line at {} years",
            super::verdict::weighting(s),
            super::verdict::trim(h)
        ),
        histogram(
            &Histogram {
                title: "Payback of each vehicle's optimum",
                x_label: &desc("Payback", "years"),
                y_label: &desc("Vehicles", ""),
                edges: &edges,
                series: &[(String::new(), counts)],
                extra: &extra,
                vlines: &[(format!("{}-year horizon", super::verdict::trim(h)), h)],
                count_labels: true,
            },
            Size::new(560, 380),
        ),
        true,
    )
}

/// Idle share against the optimum's saving, one point per entry sized by its count.
pub fn idle_scatter(s: &FleetStudy) -> Result<Block, ReportError> {
    let mut groups: Vec<String> = Vec::new();
    let mut points = Vec::new();
    let label = s.vehicles.len() <= 30;
    for r in &s.vehicles {
        let Some(b) = r.optimum() else { continue };
        let g = match groups.iter().position(|x| *x == r.source) {
            Some(g) => g,
            None => {
                groups.push(r.source.clone());
                groups.len() - 1
            }
        };
        points.push(ScatterPoint {
            x: 100.0 * r.survey.idle_share(),
            y: b.saving_money,
            group: g,
            weight: r.weight,
            label: if label { r.id.clone() } else { String::new() },
        });
    }
    let short: Vec<String> = groups
        .iter()
        .map(|g| {
            std::path::Path::new(g)
                .file_stem()
                .map(|f| f.to_string_lossy().to_string())
                .unwrap_or_else(|| g.clone())
        })
        .collect();
    figure(
        "idle_vs_saving.svg",
        "Share of the day standing with the ignition on (where the conventional van idles) against the saving of each vehicle's optimum over the horizon, per vehicle; marker area grows with the vehicles an entry stands for".into(),
        scatter(
            &Scatter {
                title: "Idle share against saving",
                x_label: &desc("Idle share", "%"),
                y_label: &desc("Saving per vehicle over the horizon", s.currency.symbol()),
                groups: &short,
                points: &points,
            },
            Size::new(560, 380),
        ),
        true,
    )
}

/// The fleet's J over the standard pack's thresholds at its bank and count.
pub fn standard_landscape(s: &FleetStudy) -> Result<Option<Block>, ReportError> {
    let (Some(l), Some(st)) = (&s.landscape, &s.standard) else {
        return Ok(None);
    };
    let z: Vec<Vec<Cell>> = l
        .cells
        .iter()
        .map(|row| {
            row.iter()
                .map(|c| match c {
                    None => Cell::Impossible,
                    Some(None) => Cell::Infeasible,
                    Some(Some(j)) => Cell::Feasible(*j),
                })
                .collect()
        })
        .collect();
    let npv = super::verdict::by_npv(s);
    let (cost, z_label) = if npv {
        ("−NPV", "−NPV [$]")
    } else {
        ("J", "J [$]")
    };
    let title = format!(
        "Fleet {cost} over the thresholds: {} × {}",
        st.banks, st.bank
    );
    Ok(Some(figure(
        "standard_landscape.svg",
        format!(
            "The fleet's total {} (RAPS fitted where it pays) with {} × {} on every vehicle, over SOC_low and SOC_high; grey: feasible on no vehicle; the ring marks the standard design",
            if npv {
                format!("−NPV (minus its {})", super::verdict::npv_at(s))
            } else {
                "J over the horizon".into()
            },
            st.banks,
            st.bank
        ),
        plots::heat_map(
            &HeatMap {
                title: &title,
                x_label: &desc("SOC_low", ""),
                y_label: &desc("SOC_high", ""),
                xs: &l.soc_low,
                ys: &l.soc_high,
                z: &z,
                z_label,
                z_clip: None,
                mark: Some((st.soc_low, st.soc_high, "standard")),
            },
            Size::new(760, 520),
        ),
        false,
    )?))
}

/// The fleet's best saving with one pack on every vehicle, by bank count, one series per bank.
pub fn standard_by_count(s: &FleetStudy) -> Result<Block, ReportError> {
    let mut series: Vec<Series> = Vec::new();
    for c in &s.by_count {
        match series.iter_mut().find(|x| x.label == c.bank) {
            Some(x) => x.points.push((c.banks as f64, c.value_money())),
            None => series.push(Series::new(
                c.bank.clone(),
                vec![(c.banks as f64, c.value_money())],
            )),
        }
    }
    let npv = super::verdict::by_npv(s);
    let (what, title, axis) = if npv {
        (
            format!("fleet {}", super::verdict::npv_at(s)),
            "Fleet NPV with one standard pack, by bank and count",
            "Fleet NPV",
        )
    } else {
        (
            "fleet's saving over the horizon".to_string(),
            "Fleet saving with one standard pack, by bank and count",
            "Fleet saving over the horizon",
        )
    };
    figure(
        "standard_by_count.svg",
        format!(
            "The {what} with one pack for every vehicle (the best thresholds for each bank and count; RAPS fitted where it pays): the highest point is the standard design"
        ),
        plots::marker_chart(
            title,
            &desc("Banks in parallel", ""),
            &desc(axis, s.currency.symbol()),
            &series,
            Size::new(900, 400),
        ),
        false,
    )
}
