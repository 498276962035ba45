//! `fit-generator`: bench points → the generator's speed-indexed maximum-current and
//! efficiency tables (docs/model.md §7; thesis Figs. 5-8 and 5-9).
//!
//! Bench CSV columns: `speed_rpm` (generator shaft), `current_a`, `voltage_v`, and
//! `torque_nm` (shaft) or `shaft_power_w`. The fit:
//! - breakpoints: the given speeds (each point goes to the nearest), or the data's speed
//!   clusters (sorted speeds split where consecutive points differ by more than
//!   max(50 rpm, 3 %)); a breakpoint's speed is its points' median speed;
//! - maximum current per breakpoint: the upper envelope, taken robustly as the median of the
//!   [`GenFitConfig::top`] largest currents (a single noisy maximum would bias it upward);
//!   made non-decreasing in speed by pool-adjacent-violators (an alternator's current limit
//!   does not fall with speed), with a notice when that changes a value;
//! - efficiency per breakpoint: `Σ V·I / Σ P_shaft` over the points at or above
//!   [`GenFitConfig::load_share`] of that breakpoint's maximum current — the loads where the
//!   model's generator works (engine charging and regen run at or near the current limit),
//!   leaving out light loads where fixed losses dominate; the sum ratio is the least-squares
//!   slope of `P_e` on `P_shaft` weighted by `1/P_shaft`, robust to torque noise at small loads;
//! - cut-in: breakpoints whose envelope is below max(2 A, 2 % of the largest) make no output;
//!   the highest of them (or `--cut-in RPM`) is the cut-in speed `c`: the table reads
//!   `0 → 0`, `c − 1 → 0`, then at `c` current 0 with the first output breakpoint's
//!   efficiency (the preset's `1799 → 0, 1800 → η` convention), then the output breakpoints;
//! - automatic breakpoint speeds are rounded to 10 rpm, currents to 0.01 A, efficiencies to
//!   4 decimals.

use super::CalibError;
use crate::error::{InputError, read_text};
use crate::input::{CsvInput, CsvOptions};
use crate::report::folder::{self, Contents, FolderKind};
use crate::report::plots::{self, PointsAndCurves, Series, Size, desc};
use crate::vehicle::Generator;
use serde::Serialize;
use std::path::Path;

/// One bench point.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BenchPoint {
    pub speed_rpm: f64,
    pub current_a: f64,
    pub voltage_v: f64,
    pub shaft_w: f64,
    pub line: u64,
}

/// Reads a bench CSV.
pub fn load_bench(path: &Path) -> Result<Vec<BenchPoint>, InputError> {
    parse_bench(&path.display().to_string(), &read_text(path)?)
}

/// Parses bench CSV text; `file` names it in errors.
pub fn parse_bench(file: &str, text: &str) -> Result<Vec<BenchPoint>, InputError> {
    let mut rd = CsvInput::new(file, text, CsvOptions::COMMENTED)?;
    let expected = "expected speed_rpm, current_a, voltage_v and torque_nm or shaft_power_w";
    let (sc, ic, vc) = (
        rd.require("speed_rpm", expected)?,
        rd.require("current_a", expected)?,
        rd.require("voltage_v", expected)?,
    );
    let (tc, pc) = (rd.column("torque_nm"), rd.column("shaft_power_w"));
    if tc.is_none() && pc.is_none() {
        return Err(rd.missing("torque_nm", "expected torque_nm or shaft_power_w"));
    }
    let mut out = Vec::new();
    for row in rd.rows() {
        let row = row?;
        let line = row.line;
        let num = |c: usize, field: &str, lo: f64, hi: f64, what: &str| {
            row.ranged(c, field, (lo, hi), what)
        };
        let speed = num(sc, "speed_rpm", 0.0, 50_000.0, "a speed in [0, 50000] rpm")?;
        let current = num(ic, "current_a", -10.0, 2000.0, "a current in [-10, 2000] A")?;
        let voltage = num(vc, "voltage_v", 0.0, 1000.0, "a voltage in [0, 1000] V")?;
        let shaft = match (tc, pc) {
            (Some(c), _) => {
                num(c, "torque_nm", 0.0, 1000.0, "a torque in [0, 1000] N·m")?
                    * speed
                    * std::f64::consts::PI
                    / 30.0
            }
            (None, Some(c)) => num(
                c,
                "shaft_power_w",
                0.0,
                500_000.0,
                "a power in [0, 500000] W",
            )?,
            _ => unreachable!(),
        };
        if current * voltage > shaft * 1.0001 && current > 1.0 {
            return Err(InputError::field(
                file,
                line,
                if tc.is_some() {
                    "torque_nm"
                } else {
                    "shaft_power_w"
                },
                format!(
                    "electrical power {:.0} W exceeds the shaft power {shaft:.0} W (efficiency above 1): check the units",
                    current * voltage
                ),
            ));
        }
        out.push(BenchPoint {
            speed_rpm: speed,
            current_a: current,
            voltage_v: voltage,
            shaft_w: shaft,
            line,
        });
    }
    for (i, p) in out.iter().enumerate() {
        if let Some(q) = out[..i].iter().find(|q| {
            q.speed_rpm == p.speed_rpm
                && q.current_a == p.current_a
                && q.voltage_v == p.voltage_v
                && q.shaft_w == p.shaft_w
        }) {
            return Err(InputError::file(
                file,
                format!(
                    "line {} repeats the bench point of line {} ({} rpm, {} A, {} V): give each measurement once",
                    p.line, q.line, p.speed_rpm, p.current_a, p.voltage_v
                ),
            ));
        }
    }
    if out.len() < 2 {
        return Err(InputError::file(
            file,
            format!("expected at least 2 bench points, found {}", out.len()),
        ));
    }
    Ok(out)
}

/// How the tables are fitted.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GenFitConfig {
    /// Breakpoint speeds, rpm (default: the data's speed clusters).
    pub speeds: Option<Vec<f64>>,
    /// A zero-output point at this generator speed, rpm.
    pub cut_in_rpm: Option<f64>,
    /// Currents the envelope's median is taken over (3).
    pub top: usize,
    /// Efficiency uses points at or above this share of the breakpoint's max current (0.5).
    pub load_share: f64,
}

impl Default for GenFitConfig {
    fn default() -> Self {
        GenFitConfig {
            speeds: None,
            cut_in_rpm: None,
            top: 3,
            load_share: 0.5,
        }
    }
}

/// One breakpoint of the fit.
#[derive(Debug, Clone, Serialize)]
pub struct BreakpointFit {
    pub speed_rpm: f64,
    pub points: usize,
    /// The envelope before and after the monotone cleaning, A.
    pub max_current_raw_a: f64,
    pub max_current_a: f64,
    pub efficiency: f64,
    /// Points the efficiency was taken over.
    pub efficiency_points: usize,
}

/// The fitted tables.
#[derive(Debug, Clone, Serialize)]
pub struct GeneratorFit {
    pub breakpoints: Vec<BreakpointFit>,
    /// The base generator with the fitted tables.
    pub generator: Generator,
    pub notices: Vec<String>,
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// Pool-adjacent-violators: the non-decreasing sequence nearest to `y` in least squares.
pub fn isotonic(y: &[f64]) -> Vec<f64> {
    let mut blocks: Vec<(f64, usize)> = Vec::new();
    for &v in y {
        blocks.push((v, 1));
        while blocks.len() > 1 && blocks[blocks.len() - 2].0 > blocks[blocks.len() - 1].0 {
            let (b, nb) = blocks.pop().expect("two blocks");
            let (a, na) = blocks.pop().expect("two blocks");
            blocks.push(((a * na as f64 + b * nb as f64) / (na + nb) as f64, na + nb));
        }
    }
    blocks
        .iter()
        .flat_map(|&(v, n)| std::iter::repeat_n(v, n))
        .collect()
}

/// Fits the tables; the fields the bench does not measure come from `base`.
// long: the bench fit in order (rows, breakpoints, cut-in rule, tables, checks) over one set of
// rows.
pub fn fit_generator(
    points: &[BenchPoint],
    base: &Generator,
    cfg: &GenFitConfig,
) -> Result<GeneratorFit, CalibError> {
    let mut pts = points.to_vec();
    pts.sort_by(|a, b| a.speed_rpm.total_cmp(&b.speed_rpm));
    let groups: Vec<Vec<BenchPoint>> = match &cfg.speeds {
        Some(s) => {
            if s.is_empty()
                || s.windows(2).any(|w| w[1] <= w[0])
                || s.iter().any(|v| !(v.is_finite() && *v >= 0.0))
            {
                return Err(
                    InputError::value("--speeds", "expected increasing speeds ≥ 0 rpm").into(),
                );
            }
            let mut g = vec![Vec::new(); s.len()];
            for p in &pts {
                let k = (0..s.len())
                    .min_by(|&a, &b| {
                        (s[a] - p.speed_rpm)
                            .abs()
                            .total_cmp(&(s[b] - p.speed_rpm).abs())
                    })
                    .expect("speeds");
                g[k].push(*p);
            }
            g.into_iter().filter(|g| !g.is_empty()).collect()
        }
        None => {
            let mut g: Vec<Vec<BenchPoint>> = Vec::new();
            for p in &pts {
                match g.last_mut() {
                    Some(last)
                        if p.speed_rpm - last.last().expect("non-empty").speed_rpm
                            <= (0.03 * p.speed_rpm).max(50.0) =>
                    {
                        last.push(*p)
                    }
                    _ => g.push(vec![*p]),
                }
            }
            g
        }
    };
    if groups.len() < 2 {
        return Err(CalibError::Problem(format!(
            "the bench points lie at one speed ({:.0} rpm): a table over speed needs points at two or more speeds (they would be stretched over all speeds)",
            pts[0].speed_rpm
        )));
    }
    let mut bps = Vec::new();
    let envelope = |g: &[BenchPoint]| {
        let mut c: Vec<f64> = g.iter().map(|p| p.current_a).collect();
        c.sort_by(|a, b| b.total_cmp(a));
        let top = cfg.top.clamp(1, c.len());
        median(&mut c[..top].to_vec()).max(0.0)
    };
    let peak = groups.iter().map(|g| envelope(g)).fold(0.0, f64::max);
    let zero_below = (0.02 * peak).max(2.0);
    for g in &groups {
        let mut speed = median(&mut g.iter().map(|p| p.speed_rpm).collect::<Vec<_>>());
        if cfg.speeds.is_none() {
            speed = (speed / 10.0).round() * 10.0;
        }
        let imax = envelope(g);
        let zero = imax < zero_below;
        let (eff, used) = if zero {
            (0.0, 0)
        } else {
            let sel: Vec<&BenchPoint> = g
                .iter()
                .filter(|p| p.current_a >= cfg.load_share * imax && p.shaft_w > 0.0)
                .collect();
            let pe: f64 = sel.iter().map(|p| p.current_a * p.voltage_v).sum();
            let ps: f64 = sel.iter().map(|p| p.shaft_w).sum();
            let eta = if ps > 0.0 {
                (pe / ps).clamp(0.0, 1.0)
            } else {
                0.0
            };
            ((eta * 1e4).round() / 1e4, sel.len())
        };
        bps.push(BreakpointFit {
            speed_rpm: speed,
            points: g.len(),
            max_current_raw_a: if zero {
                0.0
            } else {
                (imax * 100.0).round() / 100.0
            },
            max_current_a: 0.0,
            efficiency: eff,
            efficiency_points: used,
        });
    }
    let mut notices = Vec::new();
    let clean = isotonic(&bps.iter().map(|b| b.max_current_raw_a).collect::<Vec<_>>());
    for (b, c) in bps.iter_mut().zip(clean) {
        let c = (c * 100.0).round() / 100.0;
        if (c - b.max_current_raw_a).abs() > 0.1 {
            notices.push(format!(
                "max current at {:.0} rpm: {:.1} A → {:.1} A to keep it non-decreasing in speed",
                b.speed_rpm, b.max_current_raw_a, c
            ));
        }
        b.max_current_a = c;
    }
    // Zero output up to the cut-in: the highest zero-output breakpoint (or --cut-in) gets a
    // point 1 rpm below it with efficiency 0 and, at it, the first output breakpoint's
    // efficiency (the preset's `1799 → 0, 1800 → η` convention), so η does not ramp from 0.
    let first_output = bps.iter().find(|b| b.max_current_a > 0.0);
    let eta_first = first_output.map(|b| b.efficiency).unwrap_or(0.0);
    let cut = match cfg.cut_in_rpm {
        Some(c) if !(c.is_finite() && c >= 1.0) => {
            return Err(InputError::value(
                "--cut-in",
                format!("expected a speed ≥ 1 rpm, found {c}"),
            )
            .into());
        }
        Some(c) => Some(c),
        None => bps
            .iter()
            .take_while(|b| b.max_current_a == 0.0)
            .last()
            .map(|b| b.speed_rpm)
            .filter(|s| *s >= 1.0),
    };
    let mut speed = vec![0.0];
    let mut imax = vec![0.0];
    let mut eff = vec![0.0];
    match cut {
        Some(c) => {
            speed.extend([c - 1.0, c]);
            imax.extend([0.0, 0.0]);
            eff.extend([0.0, eta_first]);
        }
        None => notices.push(format!(
            "no bench point without output: the table ramps linearly from 0 rpm to {:.0} rpm; give --cut-in RPM if the generator starts later",
            first_output.map(|b| b.speed_rpm).unwrap_or(0.0)
        )),
    }
    for b in &bps {
        if b.speed_rpm <= *speed.last().expect("non-empty") {
            if b.max_current_a > 0.0 {
                notices.push(format!(
                    "the breakpoint at {:.0} rpm is at or below the cut-in speed: left out",
                    b.speed_rpm
                ));
            }
            continue;
        }
        speed.push(b.speed_rpm);
        imax.push(b.max_current_a);
        eff.push(b.efficiency);
    }
    if imax.iter().all(|&i| i <= 0.0) {
        return Err(CalibError::Problem(format!(
            "the fitted generator produces no current at any speed: the largest bench current, {:.2} A, is below the {zero_below:.1} A counted as output; check the current_a column",
            points.iter().map(|p| p.current_a).fold(0.0, f64::max)
        )));
    }
    if speed.len() > 16 {
        return Err(CalibError::Problem(format!(
            "{} breakpoints: the model takes at most 16; give fewer with --speeds",
            speed.len()
        )));
    }
    let mut generator = base.clone();
    generator.speed_rpm = speed;
    generator.max_current_a = imax;
    generator.efficiency = eff;
    Ok(GeneratorFit {
        breakpoints: bps,
        generator,
        notices,
    })
}

/// The `[generator]` section (drop-in for a vehicle file), with a header comment.
pub fn generator_toml(g: &Generator, header: &[String]) -> Result<String, CalibError> {
    #[derive(Serialize)]
    struct Wrap<'a> {
        generator: &'a Generator,
    }
    let body =
        toml::to_string(&Wrap { generator: g }).map_err(|e| CalibError::Problem(e.to_string()))?;
    let mut s: String = header.iter().map(|l| format!("# {l}\n")).collect();
    s += &body;
    Ok(s)
}

/// The two figures: max current (points + fitted envelope) and efficiency (per-point
/// `V·I/P_shaft` + the fitted table) against generator speed.
pub fn plots(points: &[BenchPoint], fit: &GeneratorFit) -> Result<(String, String), CalibError> {
    let g = &fit.generator;
    let speed = desc("Generator speed", "rpm");
    let table = |values: &[f64]| -> Vec<(f64, f64)> {
        g.speed_rpm
            .iter()
            .copied()
            .zip(values.iter().copied())
            .collect()
    };
    let current = plots::points_and_curves(
        &PointsAndCurves {
            title: "Maximum current against generator speed",
            x_label: &speed,
            y_label: &desc("Current", "A"),
            points: &[Series::new(
                "bench points",
                points.iter().map(|p| (p.speed_rpm, p.current_a)).collect(),
            )],
            curves: &[Series::new("fitted max current", table(&g.max_current_a))],
        },
        Size::new(900, 420),
    )?;
    let efficiency = plots::points_and_curves(
        &PointsAndCurves {
            title: "Generator efficiency against speed",
            x_label: &speed,
            y_label: &desc("Efficiency V·I / P_shaft", "-"),
            points: &[Series::new(
                "bench points",
                points
                    .iter()
                    .filter(|p| p.shaft_w > 0.0 && p.current_a > 1.0)
                    .map(|p| (p.speed_rpm, p.current_a * p.voltage_v / p.shaft_w))
                    .collect(),
            )],
            curves: &[Series::new("fitted efficiency", table(&g.efficiency))],
        },
        Size::new(900, 420),
    )?;
    Ok((current, efficiency))
}

/// The generator-fit folder (`fit-generator --out`).
pub const FOLDER: FolderKind = FolderKind::marked("generator-fit", "the generator-fit report");

/// Writes the fit's folder `out` ([`folder::write`]): `generator.toml` (the drop-in section
/// under `header`), `fit.json`, and the two figures of [`plots`] in `figures/`.
pub fn write_report(
    out: &Path,
    points: &[BenchPoint],
    fit: &GeneratorFit,
    header: &[String],
) -> Result<(), CalibError> {
    FOLDER.check(out)?;
    let toml_text = generator_toml(&fit.generator, header)?;
    let (current, efficiency) = plots(points, fit)?;
    let json = serde_json::to_string_pretty(fit).map_err(|e| CalibError::Problem(e.to_string()))?;
    let contents = Contents::new()
        .file("generator.toml", toml_text)
        .file("fit.json", json)
        .file("figures/max_current.svg", current)
        .file("figures/efficiency.svg", efficiency);
    folder::write(out, &FOLDER, contents)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn isotonic_pools_violators() {
        assert_eq!(isotonic(&[1.0, 3.0, 2.0, 4.0]), vec![1.0, 2.5, 2.5, 4.0]);
        assert_eq!(isotonic(&[5.0, 1.0]), vec![3.0, 3.0]);
    }
}
