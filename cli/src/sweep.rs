//! `raps sweep` and `raps merge`.
//!
//! Everything that can be checked is checked before the evaluator is opened (no GPU probing
//! for a run that cannot start): parameters, cycles, the grid flags, the shard, and, with
//! `--out`, the output's lock and whether the file may be written or resumed.

use super::progress::Bar;
use super::{BackendArg, ModelArgs, evaluator, load_cycle, print_notices};
use anyhow::{Result, bail};
use clap::Args;
use raps::sim::Case;
use raps::sweep::csv::flag_names;
use raps::sweep::run::{self, CsvSink, CsvSpec, Leaders, Opened, Ranked, Sink, SweepConfig};
use raps::sweep::{self, Grid, GridRequest, Shard, SweepError};
use std::path::PathBuf;
use std::time::Instant;

#[derive(Debug, Args)]
pub struct SweepArgs {
    /// Drive cycle(s) to evaluate every design on (repeatable).
    #[arg(
        long = "cycle",
        default_value = "industry_partner",
        value_name = "NAME|FILE"
    )]
    pub cycles: Vec<String>,
    /// Restrict to these banks (repeatable, each once; default all catalogue banks).
    #[arg(long = "bank", id = "bank", value_name = "NAME")]
    pub banks: Vec<String>,
    /// Threshold grid step (the same default as `raps study`).
    #[arg(long, default_value_t = 0.02, allow_negative_numbers = true)]
    pub soc_step: f64,
    /// Lowest SOC_low (each bank's floor 1 − DOD_max applies too).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub soc_low_min: f64,
    /// Highest SOC_low.
    #[arg(long, default_value_t = 0.95, allow_negative_numbers = true)]
    pub soc_low_max: f64,
    /// Highest SOC_high.
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    pub soc_high_max: f64,
    /// Largest bank count for every bank (default: what --battery-budget buys).
    #[arg(long)]
    pub banks_max: Option<u32>,
    /// Budget that sets the default largest bank count per bank, in the economics' currency
    /// (tax included).
    #[arg(long, default_value_t = 5000.0, allow_negative_numbers = true)]
    pub battery_budget: f64,
    /// Write every result to this CSV (streamed; resumable; columns in docs/sweep-csv.md),
    /// or Parquet when it ends in `.parquet` (the same columns; streamed as CSV to
    /// FILE.partial, encoded at the finish).
    #[arg(long, value_name = "FILE.csv|FILE.parquet")]
    pub out: Option<PathBuf>,
    /// How the finished file is encoded: settles --out's name (`--out a --format parquet`
    /// writes a.parquet; a name ending in the other format's extension is refused).
    #[arg(long, value_enum, value_name = "csv|parquet")]
    pub format: Option<crate::format::FormatArg>,
    /// Evaluate only shard K of N (0 ≤ K < N) of the grid.
    #[arg(long, value_name = "K/N", allow_hyphen_values = true)]
    pub shard: Option<String>,
    /// Discard an interrupted sweep at --out instead of resuming it.
    #[arg(long)]
    pub restart: bool,
    /// Allow resuming on another backend than the one that started the file (the summary
    /// records which designs each backend produced).
    #[arg(long)]
    pub allow_mixed_backends: bool,
    /// How many best designs to print per cycle (≥ 1).
    #[arg(long, default_value_t = 10)]
    pub top: usize,
    /// Print the leaders (and, with --out, the files written) as JSON on stdout instead of tables.
    #[arg(long)]
    pub json: bool,
    /// Designs per evaluator call (≥ 1).
    #[arg(long, default_value_t = 16384)]
    pub chunk: usize,
    /// Evaluator backend.
    #[arg(long, value_enum, default_value_t = BackendArg::Auto)]
    pub backend: BackendArg,
    /// CPU threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    #[command(flatten)]
    pub model: ModelArgs,
}

#[derive(Debug, Args)]
pub struct MergeArgs {
    /// Merged CSV to write, or Parquet when it ends in `.parquet` (a `.summary.json` is
    /// written beside it).
    #[arg(long, value_name = "FILE.csv|FILE.parquet")]
    pub out: PathBuf,
    /// How the finished file is encoded: settles --out's name (`--out a --format parquet`
    /// writes a.parquet; a name ending in the other format's extension is refused).
    #[arg(long, value_enum, value_name = "csv|parquet")]
    pub format: Option<crate::format::FormatArg>,
    /// Finished shards, CSV or Parquet (each with its `.summary.json`).
    #[arg(required = true, value_name = "SHARD")]
    pub shards: Vec<PathBuf>,
    /// How many best designs to print per cycle (≥ 1).
    #[arg(long, default_value_t = 10)]
    pub top: usize,
    /// Print the merged leaders as JSON on stdout instead of tables.
    #[arg(long)]
    pub json: bool,
}

/// What the flags ask for.
pub fn grid_request(a: &SweepArgs) -> GridRequest {
    GridRequest {
        banks: a.banks.clone(),
        soc_step: a.soc_step,
        soc_low_min: a.soc_low_min,
        soc_low_max: a.soc_low_max,
        soc_high_max: a.soc_high_max,
        banks_max: a.banks_max,
        battery_budget_money: a.battery_budget,
    }
}

/// Builds the grid of a sweep from its flags.
pub fn grid_from(a: &SweepArgs, case: &Case) -> Result<Grid> {
    let p = &case.params;
    Ok(grid_request(a).grid(&p.banks, p.economics.battery_tax, case.peak_service_w)?)
}

/// Keeps only the leaders (no CSV).
struct LeadersSink {
    leaders: Vec<Leaders>,
}

impl Sink for LeadersSink {
    fn chunk(
        &mut self,
        first: u64,
        designs: &[raps::design::Design],
        evals: &[Vec<raps::sim::Evaluation>],
    ) -> Result<(), SweepError> {
        for (c, ev) in evals.iter().enumerate() {
            for (j, e) in ev.iter().enumerate().take(designs.len()) {
                self.leaders[c].offer(Ranked::of(first + j as u64, e));
            }
        }
        Ok(())
    }
}

// long: the command in order: lock and check the output, choose the backend, run, print.
pub fn run(a: &SweepArgs) -> Result<()> {
    if a.top == 0 {
        bail!("--top: expected at least 1");
    }
    if a.chunk == 0 {
        bail!("--chunk: expected at least 1 design per evaluator call");
    }
    let params = a.model.params()?;
    let service = a.model.service()?;
    let mut cases = Vec::new();
    for c in &a.cycles {
        cases.push(Case::new(
            params.clone(),
            load_cycle(c, &a.model)?,
            service.clone(),
        )?);
    }
    let infos = run::cycle_infos(&cases)?;
    let grid = grid_from(a, &cases[0])?;
    let shard = a
        .shard
        .as_deref()
        .map(Shard::parse)
        .transpose()?
        .unwrap_or(Shard::WHOLE);
    let range = shard.range(grid.total);
    let bank_names: Vec<String> = params.banks.bank.iter().map(|b| b.name.clone()).collect();
    // The output is locked and checked (or its partial verified) before any GPU probing.
    let mut sink = match &a.out {
        Some(out) => {
            let spec = CsvSpec {
                fingerprint: run::fingerprint(&grid, &cases),
                shard,
                range: range.clone(),
                total: grid.total,
                cycles: infos.clone(),
                bank_names: bank_names.clone(),
                top_k: a.top,
            };
            Some(CsvSink::open(out, spec, a.restart)?)
        }
        None => None,
    };
    crate::say!(
        "grid: {} designs ({}, SOC step {}) × {}; shard {}/{}: designs {}..{}",
        grid.total,
        crate::say::count(grid.blocks.len(), "bank"),
        grid.spec.soc_step,
        crate::say::count(cases.len(), "cycle"),
        shard.k,
        shard.n,
        range.start,
        range.end
    );
    let mut evaluator = match evaluator(a.backend, a.threads) {
        Ok(e) => e,
        Err(e) => {
            if let Some((s, _)) = sink {
                s.discard_if_empty();
            }
            return Err(e);
        }
    };
    let cfg = SweepConfig {
        chunk: a.chunk,
        stop_after_chunks: None,
    };
    let started = Instant::now();
    let mut bar = Bar::new("designs");
    raps::progress::Progress::stage(&mut bar, "evaluating", Some(range.end - range.start));
    let leaders = if let (Some((mut sink, opened)), Some(out)) = (sink.take(), &a.out) {
        if let Opened::Resumed {
            from,
            dropped_bytes,
        } = opened
        {
            crate::say!(
                "resuming {} at design {from} of {}..{}{}",
                out.display(),
                range.start,
                range.end,
                if dropped_bytes > 0 {
                    format!(" ({dropped_bytes} bytes of an unfinished chunk dropped)")
                } else {
                    String::new()
                }
            );
            bar.set_position(from - range.start);
        }
        let from = sink.manifest.head.next;
        let kept = |e: SweepError| {
            anyhow::anyhow!(
                "{e}; the designs finished so far are kept in {}: run the same command again to resume",
                raps::sweep::verified::partial_path(out).display()
            )
        };
        sink.begin(
            evaluator.kind(),
            &evaluator.describe(),
            a.allow_mixed_backends,
        )?;
        run::run(
            &grid,
            from..range.end,
            &cases,
            evaluator.as_mut(),
            &cfg,
            &mut sink,
            &mut bar,
        )
        .map_err(kept)?;
        bar.finish();
        let summary = sink.finish(started.elapsed().as_secs_f64()).map_err(kept)?;
        crate::say!(
            "wrote {} and {}",
            out.display(),
            raps::sweep::verified::summary_path(out).display()
        );
        summary.leaders
    } else {
        let mut sink = LeadersSink {
            leaders: cases.iter().map(|_| Leaders::new(a.top)).collect(),
        };
        run::run(
            &grid,
            range.clone(),
            &cases,
            evaluator.as_mut(),
            &cfg,
            &mut sink,
            &mut bar,
        )?;
        bar.finish();
        sink.leaders
    };
    print_notices(evaluator.as_mut());
    let secs = started.elapsed().as_secs_f64().max(1e-9);
    let steps: usize = cases.iter().map(|c| c.len()).sum();
    let n = range.end - range.start;
    crate::say!(
        "{n} designs × {} in {secs:.2} s: {}, {} ({})",
        crate::say::count(cases.len(), "cycle"),
        crate::say::rate(n as f64 / secs, "designs"),
        crate::say::rate(n as f64 * steps as f64 / secs, "design-steps"),
        evaluator.describe()
    );
    if a.json {
        return print_json(n, &infos, &leaders, &bank_names, a.top, a.out.as_deref());
    }
    for (c, l) in infos.iter().zip(&leaders) {
        print_leaders(
            &c.name,
            c.conventional_fuel_l_per_day,
            l,
            &bank_names,
            a.top,
        );
    }
    Ok(())
}

/// The leaders of every cycle as one JSON document on stdout (`--json`): the sweep's own
/// records (`CycleInfo`, `Leaders`, as in its summary file), each ranked design labelled.
fn print_json(
    designs: u64,
    cycles: &[raps::sweep::record::CycleInfo],
    leaders: &[Leaders],
    bank_names: &[String],
    top: usize,
    out: Option<&std::path::Path>,
) -> Result<()> {
    let label = |r: &Ranked| {
        let mut v = serde_json::to_value(r).unwrap_or_default();
        v["bank_name"] = serde_json::json!(bank_names.get(r.design.bank));
        v
    };
    let doc = serde_json::json!({
        "designs": designs,
        "bank_names": bank_names,
        "cycles": cycles.iter().zip(leaders).map(|(c, l)| serde_json::json!({
            "cycle": c,
            "top": l.top.iter().take(top).map(label).collect::<Vec<_>>(),
            "best_per_bank": l.per_bank.iter().map(|(_, r)| label(r)).collect::<Vec<_>>(),
        })).collect::<Vec<_>>(),
        "csv": out.map(|p| p.display().to_string()),
        "summary": out.map(|p| raps::sweep::verified::summary_path(p).display().to_string()),
    });
    println!("{}", serde_json::to_string_pretty(&doc)?);
    Ok(())
}

/// A number for the leaders table: fixed decimals, `never` for an infinite payback, `—`
/// for anything else that is not finite.
fn cell(x: f64, decimals: usize, infinite: &str) -> String {
    if x.is_finite() {
        format!("{x:.decimals$}")
    } else if x == f64::INFINITY {
        infinite.to_string()
    } else {
        "—".into()
    }
}

/// Prints one cycle's leaders. An infeasible design shows `infeasible` and its flags, never
/// the penalised J as a dollar figure.
pub fn print_leaders(cycle: &str, conv_fuel: f64, l: &Leaders, bank_names: &[String], top: usize) {
    println!(
        "\n{cycle}: conventional van {} L/day",
        cell(conv_fuel, 3, "—")
    );
    println!(
        "  {:>4} {:>10} {:<14} {:>3} {:>7} {:>7} {:>12} {:>9} {:>10} {:>8}",
        "rank", "index", "bank", "n", "low", "high", "J [$]", "fuel L/d", "saving $", "payback"
    );
    let row = |rank: String, r: &Ranked| {
        let bank = bank_names.get(r.design.bank).map_or("?", |s| s.as_str());
        let (j, why) = if r.feasible {
            (cell(r.objective, 1, "—"), String::new())
        } else {
            (
                "infeasible".to_string(),
                format!("  ({})", flag_names(r.flags)),
            )
        };
        println!(
            "  {:>4} {:>10} {:<14} {:>3} {:>7.3} {:>7.3} {:>12} {:>9} {:>10} {:>8}{why}",
            rank,
            r.index,
            bank,
            r.design.banks,
            r.design.soc_low,
            r.design.soc_high,
            j,
            cell(r.fuel_l_per_day, 3, "—"),
            cell(r.total_saving, 1, "—"),
            cell(r.payback_years, 3, "never"),
        )
    };
    for (i, r) in l.top.iter().take(top).enumerate() {
        row(format!("{}", i + 1), r);
    }
    println!("  best per bank:");
    for (_, r) in &l.per_bank {
        row("-".into(), r);
    }
}

pub fn merge(a: &MergeArgs) -> Result<()> {
    if a.top == 0 {
        bail!("--top: expected at least 1");
    }
    let inputs: Vec<&std::path::Path> = a.shards.iter().map(|p| p.as_path()).collect();
    // Nothing is printed until every shard has been read and checked.
    let m = sweep::merge::merge(&inputs, &a.out)?;
    for n in &m.notices {
        crate::say::note(n);
    }
    let s = m.summary;
    crate::say!(
        "merged {} shards ({} designs) into {}",
        inputs.len(),
        s.head.total,
        a.out.display()
    );
    if a.json {
        return print_json(
            s.head.total,
            &s.cycles,
            &s.leaders,
            &s.bank_names,
            a.top,
            Some(&a.out),
        );
    }
    for (c, l) in s.cycles.iter().zip(&s.leaders) {
        print_leaders(
            &c.name,
            c.conventional_fuel_l_per_day,
            l,
            &s.bank_names,
            a.top,
        );
    }
    Ok(())
}
