//! `raps uncertainty`: Monte Carlo over parameter distributions × designs, one-at-a-time
//! sensitivities (tornado), break-even values and a report with a plain-language verdict.

use super::calibrate::{command_line, sources};
use super::progress::Bar;
use super::{BackendArg, ModelArgs, evaluator, load_cycle, print_notices};
use anyhow::Result;
use clap::Args;
use raps::design::Design;
use raps::sweep::GridRequest;
use raps::uncertainty::{self, DesignChoice, Request, dist, mc::McConfig, report};
use std::path::PathBuf;

#[derive(Debug, Args)]
pub struct UncertaintyArgs {
    /// Parameter-distribution file: TOML `[[parameter]]` tables with path (any --set path, or
    /// banks.price_scale), optional label, dist (uniform: low, high; normal: mean, sd, optional
    /// low/high truncation; triangular: low, mode, high); see docs/calibration.md, "Distribution file".
    #[arg(long, value_name = "FILE.toml")]
    pub distributions: PathBuf,
    /// Drive cycle (day).
    #[arg(long, default_value = "industry_partner", value_name = "NAME|FILE")]
    pub cycle: String,
    /// Scenarios to draw.
    #[arg(long, default_value_t = 1000)]
    pub scenarios: usize,
    /// Seed of the scenario draws (and of --random-designs): the same seed, the same scenarios.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// A design to analyse, `BANK:n:LOW:HIGH` (repeatable). Without designs: the grid's
    /// per-bank optima at nominal.
    #[arg(long = "design", value_name = "BANK:N:LOW:HIGH")]
    pub designs: Vec<String>,
    /// Analyse every design of a grid with this SOC step (instead of the per-bank optima).
    #[arg(long, value_name = "STEP")]
    pub grid_step: Option<f64>,
    /// SOC step of the grid whose per-bank optima are analysed.
    #[arg(long, default_value_t = 0.02)]
    pub optima_step: f64,
    /// Analyse this many random designs (seeded by --seed).
    #[arg(long, value_name = "N")]
    pub random_designs: Option<usize>,
    /// Largest bank count of the grid (default: what --battery-budget buys).
    #[arg(long)]
    pub banks_max: Option<u32>,
    /// Battery budget (tax included, in the economics' currency) that sets each bank's largest
    /// count on the grid, unless --banks-max is given.
    #[arg(long, default_value_t = 5000.0, value_name = "MONEY")]
    pub battery_budget: f64,
    /// The parameter behind the idle-fuel break-even.
    #[arg(
        long,
        default_value = "vehicle.engine.resist_torque_nm",
        value_name = "PATH"
    )]
    pub idle_param: String,
    /// Scan range of --idle-param, `LO..HI` (default: its distribution's range widened to ¼–6× nominal).
    #[arg(long, value_name = "LO..HI")]
    pub idle_range: Option<String>,
    /// Scenario cases per evaluator call.
    #[arg(long, default_value_t = 48)]
    pub chunk_cases: usize,
    /// Report folder (report.md, report.html, analysis.json, designs.csv, scenarios.csv, figures/).
    #[arg(long, default_value = "out/uncertainty", value_name = "DIR")]
    pub out: PathBuf,
    /// Print the JSON instead of the summary.
    #[arg(long)]
    pub json: bool,
    /// Which evaluator runs the scenarios: auto (a hardware GPU, else the CPU), gpu or cpu.
    #[arg(long, value_enum, default_value_t = BackendArg::Auto)]
    pub backend: BackendArg,
    /// CPU threads (default: every core).
    #[arg(long)]
    pub threads: Option<usize>,
    #[command(flatten)]
    pub model: ModelArgs,
}

// long: the command in order: check the folder, load the sources, run, write, print.
pub fn run(a: &UncertaintyArgs) -> Result<()> {
    report::FOLDER.check(&a.out)?;
    let src = sources(&a.model);
    let base = a.model.params()?;
    let dists = dist::load(&a.distributions, &base)?;
    let grid = |step: f64| GridRequest {
        soc_step: step,
        banks_max: a.banks_max,
        battery_budget_money: a.battery_budget,
        ..GridRequest::default()
    };
    let designs = if !a.designs.is_empty() {
        DesignChoice::List(
            a.designs
                .iter()
                .map(|d| Design::parse(d, &base.banks))
                .collect::<Result<_, _>>()?,
        )
    } else if let Some(n) = a.random_designs {
        anyhow::ensure!(
            (1..=100_000).contains(&n),
            "--random-designs: expected 1 to 100000, found {n}"
        );
        DesignChoice::Random {
            count: n,
            extra_banks: 4,
            seed: a.seed,
        }
    } else if let Some(s) = a.grid_step {
        raps::sweep::check_soc_step("--grid-step", s)?;
        DesignChoice::Grid(grid(s))
    } else {
        raps::sweep::check_soc_step("--optima-step", a.optima_step)?;
        DesignChoice::PerBankOptima(grid(a.optima_step))
    };
    let idle_bracket = a
        .idle_range
        .as_deref()
        .map(|r| -> Result<(f64, f64)> {
            let (lo, hi) = r
                .split_once("..")
                .ok_or_else(|| anyhow::anyhow!("--idle-range: expected LO..HI, found `{r}`"))?;
            let (lo, hi): (f64, f64) = (lo.trim().parse()?, hi.trim().parse()?);
            anyhow::ensure!(
                lo.is_finite() && hi.is_finite() && lo < hi,
                "--idle-range: expected finite LO < HI, found `{r}`"
            );
            Ok((lo, hi))
        })
        .transpose()?;
    let req = Request {
        sources: src,
        cycle: load_cycle(&a.cycle, &a.model)?,
        service: a.model.service()?,
        dists,
        designs,
        optimum_grid: grid(a.grid_step.unwrap_or(a.optima_step)),
        mc: McConfig {
            scenarios: a.scenarios,
            seed: a.seed,
            chunk_cases: a.chunk_cases.max(1),
        },
        idle_param: a.idle_param.clone(),
        idle_bracket,
        oat_quantiles: (0.1, 0.9),
        cvar_share: 0.1,
        min_feasible_share: 0.9,
    };
    let mut ev = evaluator(a.backend, a.threads)?;
    let mut bar = Bar::new("scenarios");
    let an = uncertainty::analyse(&req, ev.as_mut(), &mut bar)?;
    bar.finish();
    print_notices(ev.as_mut());
    report::write(&a.out, &an, &command_line())?;
    if a.json {
        println!("{}", serde_json::to_string_pretty(&an)?);
    } else {
        println!("{}\n", an.verdict);
        let cur = an.currency.to_string();
        println!("amounts in {cur}");
        println!(
            "{:<32} {:>12} {:>12} {:>12} {:>12} {:>9} {:>8}",
            "design", "nominal", "mean", "10 %", "CVaR", "P(pay)", "P(feas)"
        );
        for (i, role) in report::reported(&an) {
            let d = &an.designs[i];
            println!(
                "{:<32} {:>12.0} {:>12.0} {:>12.0} {:>12.0} {:>8.1}% {:>7.1}%  {role}",
                d.design,
                d.nominal_total_saving_money,
                d.mean_total_saving_money,
                d.quantiles_total_saving_money[1],
                d.cvar_total_saving_money,
                100.0 * d.p_payback_within_horizon,
                100.0 * d.p_feasible
            );
        }
        println!("\nsensitivities of the nominal optimum's saving (10th → 90th percentile):");
        for s in &an.sensitivities {
            println!(
                "  {:<40} {:>10.0} → {:>10.0}  (swing {:.0})",
                s.label, s.saving_at_low_money, s.saving_at_high_money, s.swing_money
            );
        }
        let b = &an.break_even;
        let shown = |v: Option<f64>, digits: usize| match v {
            Some(x) => format!("{x:.digits$}"),
            None => "none in range".into(),
        };
        println!(
            "break-even: fuel price {} {cur}/L, battery price scale {}, {} {} (idle {} L/h)",
            shown(b.fuel_price_per_l, 3),
            shown(b.battery_price_scale, 2),
            b.idle.path,
            shown(b.idle.value, 3),
            shown(b.idle.idle_fuel_lph_at_break_even, 3)
        );
        println!(
            "{} scenarios × {} designs: Monte Carlo {:.1} s, total {:.1} s, {} evaluator calls",
            an.scenarios,
            an.designs.len(),
            an.seconds_monte_carlo,
            an.seconds_total,
            an.evaluator_calls
        );
    }
    crate::say!("wrote {}", a.out.display());
    Ok(())
}
