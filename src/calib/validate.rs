//! `validate`: the model run on a measured log's inputs (speed, grade, service load), compared
//! with what was measured, channel by channel (the analogue of thesis Fig. 5-12).
//!
//! Alignment: model step k covers `[t_{k−1}, t_k]`. A state channel (SOC) is compared at the
//! step's end with the sample at `t_k`; a rate channel (currents, voltage, fuel rate, engine
//! speed) with the sample at `t_{k−1}`, held over the step (the zero-order hold the model
//! applies to the service load). Model channels: battery
//! current `I`, terminal voltage `V_oc(SOC_{k−1}) + R·I`, SOC, generator current `P_e/V_bus`,
//! fuel rate and engine speed (0 when off). The log's engine speed is compared, not imposed:
//! forcing the model's engine speed from a log needs a change in the step (`src/sim/`).
//!
//! Per channel: RMSE, bias (mean of model − measured) and a cumulative error — energy
//! `∫V·I dt` (battery, when voltage is measured; else charge `∫I dt`), charge (generator),
//! litres (fuel), the SOC change over the log — relative to the measured throughput
//! `∫|x| dt` (battery) or the measured total. Main type: [`Validation`].
//!
//! Gaps in the log ([`Gap`]: no sample for longer than the logger's rhythm) are named in the
//! notices and left out of every error: the model runs through them on the interpolated
//! inputs, but what lies between two samples far apart was not measured.

use super::CalibError;
use super::log::{Gap, Log};
use crate::cycle::log::Channel;
use crate::design::Design;
use crate::nonfinite;
use crate::report::doc::{Block, Table};
use crate::report::folder::{self, Contents, FolderKind};
use crate::report::plots::{self, Size, desc};
use crate::sim::{self, Case, trace::TraceRow};
use crate::vehicle::engine::RAD_PER_RPM;
use serde::Serialize;
use std::path::Path;

/// A cumulative comparison of one channel.
#[derive(Debug, Clone, Serialize)]
pub struct Cumulative {
    /// `energy_wh`, `charge_ah`, `fuel_l` or `soc_change`.
    pub quantity: &'static str,
    pub measured: f64,
    pub model: f64,
    /// `model − measured`.
    pub error: f64,
    /// `error` over the reference named by `relative_to`.
    #[serde(with = "nonfinite")]
    pub relative_error: f64,
    pub relative_to: &'static str,
}

/// One channel's comparison.
#[derive(Debug, Clone, Serialize)]
pub struct ChannelResult {
    pub channel: Channel,
    pub unit: &'static str,
    /// Steps with a measured value.
    pub samples: usize,
    /// Steps left out because they lie in a gap of the log.
    pub gap_steps: usize,
    pub rmse: f64,
    /// Mean of model − measured.
    pub bias: f64,
    pub mean_measured: f64,
    pub mean_model: f64,
    pub cumulative: Option<Cumulative>,
    /// Step times (s, the step's end for states, its start for rates) and values, for plots.
    #[serde(skip)]
    pub time_s: Vec<f64>,
    #[serde(skip)]
    pub measured: Vec<f64>,
    #[serde(skip)]
    pub model: Vec<f64>,
}

/// The result of a validation.
#[derive(Debug, Clone, Serialize)]
pub struct Validation {
    pub log: String,
    pub source: String,
    pub duration_s: f64,
    pub distance_km: f64,
    /// The RAPS design, or `None` for the conventional van.
    pub design: Option<String>,
    pub vehicle: String,
    /// Stretches of the log without measurements, left out of the errors.
    pub gaps: Vec<Gap>,
    pub notices: Vec<String>,
    pub channels: Vec<ChannelResult>,
}

/// Model values per step of every channel the model has.
fn model_channels(
    case: &Case,
    design: Option<&Design>,
    rows: &[TraceRow],
) -> Vec<(Channel, Vec<f64>)> {
    let rpm: Vec<f64> = rows.iter().map(|r| r.omega_e / RAD_PER_RPM).collect();
    let fuel: Vec<f64> = rows.iter().map(|r| r.fuel_lps * 3600.0).collect();
    let mut out = vec![(Channel::FuelLph, fuel), (Channel::EngineRpm, rpm)];
    if let Some(d) = design {
        let m = case.design_model(d);
        let mut soc_prev = case.params.vehicle.control.soc_initial;
        let mut v = Vec::with_capacity(rows.len());
        for r in rows {
            v.push(m.pack.ocv_v(soc_prev) + m.pack.resistance_ohm * r.i_a);
            soc_prev = r.soc;
        }
        let bus = case.params.vehicle.generator.bus_voltage_v;
        out.push((Channel::BatteryA, rows.iter().map(|r| r.i_a).collect()));
        out.push((Channel::BatteryV, v));
        out.push((Channel::Soc, rows.iter().map(|r| r.soc).collect()));
        out.push((
            Channel::GeneratorA,
            rows.iter().map(|r| r.p_gen_w / bus).collect(),
        ));
    }
    out
}

/// Runs the model on the log's inputs (`case` is built from the log) and compares.
pub fn validate(case: &Case, log: &Log, design: Option<&Design>) -> Result<Validation, CalibError> {
    if log.channels.is_empty() {
        return Err(CalibError::Problem(format!(
            "{}: no measured channel: expected one of {}",
            log.source,
            Channel::COMPARED.map(Channel::name).join(", ")
        )));
    }
    let mut rows = Vec::with_capacity(case.len());
    match design {
        Some(d) => {
            sim::raps::simulate(case, &case.design_model(d), &mut rows);
        }
        None => {
            sim::conventional::simulate(case, &mut rows);
        }
    }
    let model = model_channels(case, design, &rows);
    let mut notices = log.notices.clone();
    for g in &log.gaps {
        notices.push(format!(
            "{}: its {} s are interpolated, not measured: left out of the errors (the model runs through it on the interpolated inputs)",
            g.describe(),
            g.samples.1 - g.samples.0
        ));
    }
    let mut channels = Vec::new();
    let batt_v = log.on_steps(Channel::BatteryV);
    let model_v = model
        .iter()
        .find(|m| m.0 == Channel::BatteryV)
        .map(|m| m.1.clone());
    for ch in Channel::COMPARED {
        let Some(meas) = log.on_steps(ch) else {
            continue;
        };
        let Some((_, sim)) = model.iter().find(|m| m.0 == ch) else {
            notices.push(format!(
                "{} is measured but the conventional van has no such channel: give --design to compare it",
                ch.name()
            ));
            continue;
        };
        let time_s: Vec<f64> = (1..=meas.len())
            .map(|k| {
                if ch.is_state() {
                    k as f64
                } else {
                    k as f64 - 0.5
                }
            })
            .collect();
        let ok: Vec<usize> = (0..meas.len()).filter(|&k| meas[k].is_finite()).collect();
        let n = ok.len();
        let gap_steps = log.gap_steps(ch).iter().filter(|x| **x).count();
        if n == 0 {
            notices.push(format!("{}: every sample is missing", ch.name()));
            continue;
        }
        let diff: Vec<f64> = ok.iter().map(|&k| sim[k] - meas[k]).collect();
        let rmse = (diff.iter().map(|d| d * d).sum::<f64>() / n as f64).sqrt();
        let bias = diff.iter().sum::<f64>() / n as f64;
        let mean_measured = ok.iter().map(|&k| meas[k]).sum::<f64>() / n as f64;
        let mean_model = ok.iter().map(|&k| sim[k]).sum::<f64>() / n as f64;
        let soc_initial = case.params.vehicle.control.soc_initial;
        let soc_start = (log.initial_soc().unwrap_or(soc_initial), soc_initial);
        let cumulative = cumulative(ch, &ok, &meas, sim, (&batt_v, &model_v), soc_start);
        let missing = meas.len() - n - gap_steps;
        if missing > 0 {
            notices.push(format!(
                "{}: {} of {} samples missing",
                ch.name(),
                missing,
                meas.len()
            ));
        }
        channels.push(ChannelResult {
            channel: ch,
            unit: ch.label_unit(),
            samples: n,
            gap_steps,
            rmse,
            bias,
            mean_measured,
            mean_model,
            cumulative,
            time_s,
            measured: meas.clone(),
            model: sim.clone(),
        });
    }
    Ok(Validation {
        log: log.name.clone(),
        source: log.source.clone(),
        duration_s: case.cycle.duration_s(),
        distance_km: case.cycle.distance_km(),
        design: design.map(|d| d.label(&case.params.banks)),
        vehicle: case.params.vehicle.name.clone(),
        gaps: log.gaps.clone(),
        notices,
        channels,
    })
}

/// The cumulative comparison of channel `ch` over the steps `ok` with a measurement:
/// battery energy (charge without voltages), generator charge, fuel, the change of SOC
/// from `soc_start` (the log's first SOC, the model's initial one); none for voltage and
/// engine speed. `volts` are the measured and model battery voltages.
fn cumulative(
    ch: Channel,
    ok: &[usize],
    meas: &[f64],
    sim: &[f64],
    volts: (&Option<Vec<f64>>, &Option<Vec<f64>>),
    soc_start: (f64, f64),
) -> Option<Cumulative> {
    let sum = |f: &dyn Fn(usize) -> f64| ok.iter().map(|&k| f(k)).sum::<f64>();
    let cum = |quantity, measured: f64, model: f64, reference: f64, relative_to| Cumulative {
        quantity,
        measured,
        model,
        error: model - measured,
        relative_error: (model - measured) / reference,
        relative_to,
    };
    match ch {
        Channel::BatteryA => match volts {
            (Some(vm), Some(vs)) if ok.iter().all(|&k| vm[k].is_finite()) => Some(cum(
                "energy_wh",
                sum(&|k| vm[k] * meas[k]) / 3600.0,
                sum(&|k| vs[k] * sim[k]) / 3600.0,
                sum(&|k| (vm[k] * meas[k]).abs()) / 3600.0,
                "measured throughput ∫|V·I|dt",
            )),
            _ => Some(cum(
                "charge_ah",
                sum(&|k| meas[k]) / 3600.0,
                sum(&|k| sim[k]) / 3600.0,
                sum(&|k| meas[k].abs()) / 3600.0,
                "measured throughput ∫|I|dt",
            )),
        },
        Channel::GeneratorA => {
            let m = sum(&|k| meas[k]) / 3600.0;
            Some(cum(
                "charge_ah",
                m,
                sum(&|k| sim[k]) / 3600.0,
                m,
                "measured total",
            ))
        }
        Channel::FuelLph => {
            let m = sum(&|k| meas[k]) / 3600.0;
            Some(cum(
                "fuel_l",
                m,
                sum(&|k| sim[k]) / 3600.0,
                m,
                "measured total",
            ))
        }
        Channel::Soc => {
            let (first, initial) = soc_start;
            let last = *ok.last().expect("n > 0");
            let m = meas[last] - first;
            Some(cum(
                "soc_change",
                m,
                sim[last] - initial,
                m.abs(),
                "measured |ΔSOC|",
            ))
        }
        // Battery voltage, engine speed: errors only.
        _ => None,
    }
}

fn g(v: f64) -> String {
    if !v.is_finite() {
        return format!("{v}");
    }
    let a = v.abs();
    if a >= 100.0 {
        format!("{v:.1}")
    } else if a >= 1.0 {
        format!("{v:.3}")
    } else {
        format!("{v:.4}")
    }
}

/// The report's blocks: summary table and one overlay figure per channel.
pub fn blocks(v: &Validation, command: &str) -> Result<Vec<Block>, CalibError> {
    let mut b = vec![
        Block::Heading(1, format!("Validation: {}", v.log)),
        Block::Paragraph(format!(
            "The model ({}, {}) run on the inputs of log `{}` ({:.0} s, {:.1} km) and compared with its measured channels. Made with `{command}`.",
            v.vehicle,
            v.design
                .as_deref()
                .map(|d| format!("design {d}"))
                .unwrap_or_else(|| "conventional van".into()),
            v.source,
            v.duration_s,
            v.distance_km
        )),
    ];
    let mut t = Table {
        header: [
            "channel",
            "samples",
            "RMSE",
            "bias (model − measured)",
            "cumulative",
            "measured",
            "model",
            "error",
        ]
        .map(String::from)
        .to_vec(),
        rows: Vec::new(),
        numeric: true,
        text_columns: Vec::new(),
    };
    for c in &v.channels {
        let (q, m, s, e) = match &c.cumulative {
            Some(k) => (
                k.quantity.to_string(),
                g(k.measured),
                g(k.model),
                format!(
                    "{} ({:+.1} % of {})",
                    g(k.error),
                    100.0 * k.relative_error,
                    k.relative_to
                ),
            ),
            None => Default::default(),
        };
        t.rows.push(vec![
            format!("{} [{}]", c.channel.name(), c.unit),
            c.samples.to_string(),
            g(c.rmse),
            g(c.bias),
            q,
            m,
            s,
            e,
        ]);
    }
    b.push(Block::Table(t));
    if !v.notices.is_empty() {
        b.push(Block::Note(v.notices.join("\n")));
    }
    b.push(Block::Paragraph(
        "Alignment: SOC is compared at each step's end, rates with the sample at the step's start (held over the step, as the service load). The log's engine speed is compared, not imposed on the model.".into(),
    ));
    for c in &v.channels {
        let svg = plots::overlay(
            &format!("{}: measured and model", c.channel.title()),
            &desc(c.channel.name(), c.unit),
            &c.time_s,
            &c.measured,
            &c.model,
            Size::new(900, 380),
        )?;
        b.push(Block::Figure {
            half: false,
            file: format!("{}.svg", c.channel.name()),
            caption: format!(
                "{}: measured (blue) and model (orange); RMSE {} {}, bias {} {}",
                c.channel.title(),
                g(c.rmse),
                c.unit,
                g(c.bias),
                c.unit
            ),
            svg,
        });
    }
    Ok(b)
}

/// Marker kind of a validation report folder.
pub const MARKER_KIND: &str = "validation";

/// The validation report folder.
pub const FOLDER: FolderKind = FolderKind::marked(MARKER_KIND, "the validation report");

/// Writes `validation.json`, `report.md`, `report.html` and `figures/*.svg` into `out`
/// atomically; refuses a non-empty folder raps did not write.
pub fn write_report(out: &Path, v: &Validation, command: &str) -> Result<(), CalibError> {
    FOLDER.check(out)?;
    let blocks = blocks(v, command)?;
    let json = serde_json::to_string_pretty(v).map_err(|e| CalibError::Problem(e.to_string()))?;
    let contents = Contents::new()
        .doc(format!("Validation: {}", v.log), &blocks)
        .file("validation.json", json);
    folder::write(out, &FOLDER, contents)?;
    Ok(())
}
