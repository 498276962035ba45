//! The figures of one day of the study ([`day_figures`]): speed and service load, SOC at each
//! bank's optimum with its thresholds, optimiser convergence and gaps, J against the bank
//! count, and one J landscape over the thresholds per bank.

use super::ReportError;
use super::doc::Block;
use super::format::pretty_cycle;
use super::plots::{self, HeatMap, Series, Size, SocPanel, YScale, desc};
use crate::study::{Cell, CycleStudy, OptResult, Study};

fn figure(
    file: String,
    caption: String,
    svg: Result<String, plots::PlotError>,
    half: bool,
) -> Result<Block, ReportError> {
    Ok(Block::Figure {
        file,
        caption,
        svg: svg?,
        half,
    })
}

/// The best J found so far against the designs evaluated (feasible points only).
fn convergence(r: &OptResult, label: &str) -> Series {
    Series::new(
        label,
        r.outcome
            .history
            .iter()
            .filter(|p| p.best_feasible)
            .map(|p| (p.evaluations as f64, p.best))
            .collect(),
    )
}

/// Every figure of cycle `c`, in report order.
// long: the figures of a cycle in report order.
pub fn day_figures(s: &Study, c: &CycleStudy) -> Result<Vec<Block>, ReportError> {
    let mut out = Vec::new();
    let tag = &c.cycle;
    let pretty = pretty_cycle(tag);
    let t: Vec<f64> = (0..c.speed_kmh.len()).map(|i| i as f64).collect();
    let title = format!("{pretty}: speed and service load");
    out.push(figure(
        format!("{tag}_day.svg"),
        title.clone(),
        plots::speed_and_load(&title, &t, &c.speed_kmh, &c.load_w, Size::new(900, 340)),
        false,
    )?);

    let panels: Vec<SocPanel> = c
        .banks
        .iter()
        .map(|b| SocPanel {
            label: format!("{} ×{}", s.bank_names[b.bank], b.best.design.banks),
            points: b.soc_trace.clone(),
            soc_low: b.best.design.soc_low,
            soc_high: b.best.design.soc_high,
        })
        .collect();
    let rows = panels.len().div_ceil(3).max(1) as u32;
    out.push(figure(
        format!("{tag}_soc.svg"),
        format!("{pretty}: SOC over the day at each bank's grid optimum, with its thresholds: the engine charges the bank from SOC_low up to SOC_high"),
        plots::soc_panels(
            &format!("{pretty}: SOC at each bank's optimum"),
            &panels,
            Size::new(960, 90 + 230 * rows),
        ),
        false,
    )?);

    let j_best = c.banks[c.best_bank].best.costs.objective;
    out.push(figure(
        format!("{tag}_convergence.svg"),
        format!("{pretty}: best J against designs evaluated, GA and SA over all banks, against the exhaustive optimum (y axis up to +1 % of the optimum)"),
        plots::line_chart(
            &format!("{pretty}: convergence over all banks"),
            &desc("Designs evaluated", ""),
            &desc("Best J", s.params.economics.money().symbol()),
            &[convergence(&c.ga_all, "GA"), convergence(&c.sa_all, "SA")],
            &[("exhaustive optimum".to_string(), j_best)],
            YScale::Linear,
            Some((j_best - 0.001 * j_best.abs(), j_best + 0.01 * j_best.abs())),
            Size::default(),
        ),
        false,
    )?);
    for (method, runs) in [("GA", &c.ga), ("SA", &c.sa)] {
        let series: Vec<Series> = c
            .banks
            .iter()
            .zip(runs.iter())
            .map(|(b, r)| {
                let jg = b.best.costs.objective;
                Series::new(
                    s.bank_names[b.bank].clone(),
                    r.outcome
                        .history
                        .iter()
                        .filter(|p| p.best_feasible)
                        .map(|p| (p.evaluations as f64, (100.0 * (p.best - jg) / jg).max(1e-4)))
                        .collect(),
                )
            })
            .collect();
        out.push(figure(
            format!("{tag}_{}_gap.svg", method.to_lowercase()),
            format!("{pretty}: {method} per bank, gap of the best J to the bank's exhaustive optimum (floored at 1e-4 %)"),
            plots::line_chart(
                &format!("{pretty}: {method} gap to the grid optimum"),
                &desc("Designs evaluated", ""),
                &desc("Gap to grid optimum", "%"),
                &series,
                &[],
                YScale::Log10,
                None,
                Size::new(560, 400),
            ),
            true,
        )?);
    }
    let by_n: Vec<Series> = c
        .banks
        .iter()
        .map(|b| {
            Series::new(
                s.bank_names[b.bank].clone(),
                b.by_count
                    .iter()
                    .filter(|c| c.feasible)
                    .map(|c| (c.banks as f64, c.objective))
                    .collect(),
            )
        })
        .collect();
    out.push(figure(
        format!("{tag}_j_vs_banks.svg"),
        format!(
            "{pretty}: best J over the thresholds against the bank count (feasible counts only)"
        ),
        plots::marker_chart(
            &format!("{pretty}: J against bank count"),
            &desc("Banks in parallel", ""),
            &desc("Best J", s.params.economics.money().symbol()),
            &by_n,
            Size::default(),
        ),
        false,
    )?);
    for b in &c.banks {
        let name = &s.bank_names[b.bank];
        let lo = b
            .landscape
            .iter()
            .flatten()
            .filter_map(|c| match c {
                Cell::Feasible(j) => Some(*j),
                _ => None,
            })
            .fold(f64::INFINITY, f64::min);
        let clip = lo.is_finite().then(|| (lo, lo + (lo * 0.05).max(1.0)));
        let title = format!("{pretty}: {name} ×{}", b.best.design.banks);
        out.push(figure(
            format!("{tag}_landscape_{name}.svg"),
            format!(
                "{pretty}: J over SOC_low × SOC_high for {name} at {} banks (colours clipped at +5 %; the ring marks the optimum)",
                b.best.design.banks
            ),
            plots::heat_map(
                &HeatMap {
                    title: &title,
                    x_label: "SOC_low",
                    y_label: "SOC_high",
                    xs: &b.landscape_low,
                    ys: &b.landscape_high,
                    z: &b.landscape,
                    z_label: "J [$]",
                    z_clip: clip,
                    mark: Some((b.best.design.soc_low, b.best.design.soc_high, "optimum")),
                },
                Size::new(560, 480),
            ),
            true,
        )?);
    }
    Ok(out)
}
