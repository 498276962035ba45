//! `raps fleet sweep MANIFEST --out FILE.csv [--shard K/N]` and `raps fleet merge --out
//! FILE.csv SHARDS…`: the fleet's (vehicle, day, generator, design) evaluations to CSV, for
//! many machines ([`raps::fleet::sweep`]). `--out` is checked before any computation; a
//! shard that was interrupted resumes when the same command runs again.

use super::run::{EvalArgs, GridArgs};
use crate::progress::Bar;
use crate::{evaluator, print_notices};
use anyhow::Result;
use clap::Args;
use raps::fleet::designs::FleetDesigns;
use raps::fleet::sweep::{self, check_out};
use raps::fleet::{Fleet, survey};
use raps::sweep::Shard;
use raps::sweep::verified::Opened;
use raps::sweep::verified::{partial_path, summary_path};
use std::path::PathBuf;
use std::time::Instant;

#[derive(Debug, Args)]
pub struct SweepArgs {
    /// The fleet manifest (TOML).
    pub manifest: PathBuf,
    /// Output CSV (columns in docs/fleet.md), with FILE.csv.summary.json; FILE.csv.partial
    /// and its manifest while running. A new path or an earlier fleet sweep's CSV. Parquet
    /// (the same columns, encoded at the finish) when it ends in `.parquet`.
    #[arg(long, value_name = "FILE.csv|FILE.parquet")]
    pub out: PathBuf,
    /// How the finished file is encoded: settles --out's name (`--out a --format parquet`
    /// writes a.parquet; a name ending in the other format's extension is refused).
    #[arg(long, value_enum, value_name = "csv|parquet")]
    pub format: Option<crate::format::FormatArg>,
    /// Evaluate only shard K of N (0 ≤ K < N): a contiguous range of the (vehicle, day,
    /// generator, design) index.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
    /// Discard an unfinished sweep at --out instead of resuming it.
    #[arg(long)]
    pub restart: bool,
    /// Allow resuming on another backend than the one that started the file.
    #[arg(long)]
    pub allow_mixed_backends: bool,
    /// Stop after this many evaluator calls, keeping the partial file (for tests of resume).
    #[arg(long, hide = true)]
    pub stop_after_calls: Option<u64>,
    #[command(flatten)]
    pub grid: GridArgs,
    #[command(flatten)]
    pub eval: EvalArgs,
}

#[derive(Debug, Args)]
pub struct MergeArgs {
    /// Merged CSV (a new path or an earlier merge); Parquet when it ends in `.parquet`.
    #[arg(long, value_name = "FILE.csv|FILE.parquet")]
    pub out: PathBuf,
    /// How the finished file is encoded: settles --out's name (`--out a --format parquet`
    /// writes a.parquet; a name ending in the other format's extension is refused).
    #[arg(long, value_enum, value_name = "csv|parquet")]
    pub format: Option<crate::format::FormatArg>,
    /// Finished shards, CSV or Parquet (each with its .summary.json).
    #[arg(required = true)]
    pub shards: Vec<PathBuf>,
}

pub fn sweep(a: &SweepArgs) -> Result<()> {
    check_out(&a.out)?;
    let fleet = Fleet::load(&a.manifest)?;
    let request = a.grid.request();
    request.check()?;
    let engine = a.eval.engine();
    raps::fleet::analysis::AnalysisConfig {
        grid: request.clone(),
        engine,
        ..Default::default()
    }
    .check()?;
    let shard = a
        .shard
        .as_deref()
        .map(Shard::parse)
        .transpose()?
        .unwrap_or(Shard::WHOLE);
    let designs = FleetDesigns::new(&fleet, &request)?;
    let mut bar = Bar::new("design-days");
    let survey = survey::survey(&fleet, &mut bar)?;
    bar.finish();
    let (mut sink, opened) = sweep::open(&a.out, &fleet, &survey, &designs, shard, a.restart)?;
    sink.stop_after_calls = a.stop_after_calls;
    let m = &sink.manifest;
    crate::say!(
        "fleet sweep: {} vehicle entries, {} days, grid of {} designs: {} indices; shard {}/{}: {}..{}",
        fleet.vehicles.len(),
        survey.days,
        designs.grid.total,
        sweep_total(&sink),
        shard.k,
        shard.n,
        m.head.start,
        m.head.end
    );
    if let Opened::Resumed {
        from,
        dropped_bytes,
    } = opened
    {
        crate::say!(
            "resuming {} at index {from}{}",
            a.out.display(),
            if dropped_bytes > 0 {
                format!(" ({dropped_bytes} bytes of an unfinished call dropped)")
            } else {
                String::new()
            }
        );
    }
    let mut ev = match evaluator(a.eval.backend, a.eval.threads) {
        Ok(e) => e,
        Err(e) => {
            sink.discard_if_empty();
            return Err(e);
        }
    };
    sink.begin(ev.kind(), &ev.describe(), a.allow_mixed_backends)?;
    let started = Instant::now();
    let (start, next, end) = (
        sink.manifest.head.start,
        sink.manifest.head.next,
        sink.manifest.head.end,
    );
    raps::progress::Progress::stage(&mut bar, "evaluating", Some(end - start));
    bar.set_position(next - start);
    let stats = sink
        .run(&fleet, &designs, ev.as_mut(), &engine, &mut bar)
        .map_err(|e| {
            anyhow::anyhow!(
                "{e}; the rows finished so far are kept in {}: run the same command again to resume",
                partial_path(&a.out).display()
            )
        })?;
    bar.finish();
    print_notices(ev.as_mut());
    let s = sink.finish(started.elapsed().as_secs_f64())?;
    let secs = started.elapsed().as_secs_f64().max(1e-9);
    crate::say!(
        "{} design-days in {secs:.1} s: {}, {} ({})",
        stats.pairs,
        crate::say::rate(stats.pairs as f64 / secs, "design-days"),
        crate::say::rate(stats.design_steps as f64 / secs, "design-steps"),
        ev.describe()
    );
    crate::say!(
        "wrote {} ({} rows) and {}",
        a.out.display(),
        s.head.rows,
        summary_path(&a.out).display()
    );
    Ok(())
}

fn sweep_total(sink: &sweep::FleetSink) -> u64 {
    raps::fleet::sweep_record::layout_of(&sink.manifest.vehicles).total
}

pub fn merge(a: &MergeArgs) -> Result<()> {
    let inputs: Vec<&std::path::Path> = a.shards.iter().map(|p| p.as_path()).collect();
    let (s, notices) = sweep::merge(&inputs, &a.out)?;
    for n in notices {
        crate::say::note(n);
    }
    crate::say!(
        "merged {} shards ({} rows) into {}",
        inputs.len(),
        s.head.rows,
        a.out.display()
    );
    Ok(())
}
