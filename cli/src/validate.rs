//! `raps validate LOG`: the model on a measured log's inputs against its measured channels.

use super::ModelArgs;
use super::calibrate::command_line;
use anyhow::Result;
use clap::Args;
use raps::calib::log::Log;
use raps::calib::validate;
use raps::design::{BankBounds, Design};
use raps::sim::Case;
use std::path::PathBuf;

#[derive(Debug, Args)]
pub struct ValidateArgs {
    /// Log CSV: time_s, speed_mps|speed_kmh|speed_mph, optional grade and service_w, and
    /// measured battery_a, battery_v, soc, generator_a, fuel_lph, engine_rpm; or a
    /// telematics CSV/GPX log of one day, read as --cycle reads it (--log-options).
    #[arg(value_name = "LOG")]
    pub log: PathBuf,
    /// The RAPS design of the measured van `BANK:n:SOC_low:SOC_high` (default: conventional).
    #[arg(long, value_name = "BANK:N:LOW:HIGH")]
    pub design: Option<String>,
    /// Report folder (report.md, report.html, validation.json, figures/).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub model: ModelArgs,
}

pub fn run(a: &ValidateArgs) -> Result<()> {
    if let Some(out) = &a.out {
        raps::calib::validate::FOLDER.check(out)?;
    }
    let log = Log::load_with(&a.log, &a.model.log_options()?)?;
    let mut params = a.model.params()?;
    let sets_soc = a
        .model
        .set
        .iter()
        .any(|s| s.trim_start().starts_with("vehicle.control.soc_initial"));
    if let (Some(s), false, Some(_)) = (log.initial_soc(), sets_soc, &a.design) {
        params.vehicle.control.soc_initial = s.min(params.vehicle.control.soc_max).max(1e-6);
        crate::say::note(format_args!("the model starts at the log's first SOC, {s}"));
    }
    let service = log.service(&a.model.service()?);
    let case = Case::new(params, log.cycle(), service)?;
    let design = a
        .design
        .as_deref()
        .map(|d| Design::parse(d, &case.params.banks))
        .transpose()?;
    if let Some(d) = &design {
        // The logged controller is what it was: outside the optimiser's bounds is said, not refused.
        let bounds = BankBounds::new(&case.params.banks, d.bank, case.peak_service_w, u32::MAX);
        if let Err(e) = bounds.check(d) {
            crate::say::note(format_args!("--design is {e}; validated all the same"));
        }
    }
    let v = validate::validate(&case, &log, design.as_ref())?;
    if a.json {
        println!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        println!(
            "{:<14} {:>7} {:>12} {:>12}  cumulative",
            "channel", "samples", "RMSE", "bias"
        );
        for c in &v.channels {
            let cum = c
                .cumulative
                .as_ref()
                .map(|k| {
                    format!(
                        "{}: measured {:.4}, model {:.4}, error {:+.4} ({:+.2} % of {})",
                        k.quantity,
                        k.measured,
                        k.model,
                        k.error,
                        100.0 * k.relative_error,
                        k.relative_to
                    )
                })
                .unwrap_or_default();
            println!(
                "{:<14} {:>7} {:>12.4} {:>+12.4}  {cum}",
                format!("{} [{}]", c.channel.name(), c.unit),
                c.samples,
                c.rmse,
                c.bias
            );
        }
    }
    for n in &v.notices {
        crate::say::note(n);
    }
    if let Some(out) = &a.out {
        validate::write_report(out, &v, &command_line())?;
        crate::say!("wrote {}", out.display());
    }
    Ok(())
}
