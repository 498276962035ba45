//! Joining the shards of one sweep: the same CSV and leaders as a single run.

use super::run::{CSV_HEADER, Leaders, Summary, summary_path};
use anyhow::{Context, Result, bail};
use std::io::{BufRead, BufReader, BufWriter, Write};
use std::path::Path;

/// Merges finished shard CSVs (each with its `.summary.json`) into `out`.
/// The shards must come from one sweep (same fingerprint) and cover every shard once.
pub fn merge(inputs: &[&Path], out: &Path) -> Result<Summary> {
    if inputs.is_empty() {
        bail!("merge: expected at least one shard CSV");
    }
    let mut parts: Vec<(Summary, &Path)> = Vec::new();
    for p in inputs {
        let sp = summary_path(p);
        let text = std::fs::read_to_string(&sp).with_context(|| {
            format!(
                "{}: missing summary {} (is the shard finished?)",
                p.display(),
                sp.display()
            )
        })?;
        let s: Summary = serde_json::from_str(&text)
            .with_context(|| format!("{}: not a sweep summary", sp.display()))?;
        parts.push((s, p));
    }
    parts.sort_by_key(|(s, _)| s.start);
    let first = &parts[0].0;
    for (s, p) in &parts {
        if s.fingerprint != first.fingerprint {
            bail!(
                "{}: from a different sweep (fingerprint {} vs {} of {})",
                p.display(),
                s.fingerprint,
                first.fingerprint,
                parts[0].1.display()
            );
        }
    }
    let mut at = 0;
    for (s, p) in &parts {
        if s.start != at {
            bail!(
                "{}: shards do not tile the grid: expected one starting at index {at}, found {}..{}",
                p.display(),
                s.start,
                s.end
            );
        }
        at = s.end;
    }
    if at != first.total {
        bail!(
            "shards cover designs 0..{at} of {}: some shard is missing",
            first.total
        );
    }
    let backends: std::collections::BTreeSet<&str> =
        parts.iter().map(|(s, _)| s.backend.as_str()).collect();
    if backends.len() > 1 {
        eprintln!(
            "note: shards were evaluated on different backends ({backends:?}); float32 and float64 results differ slightly"
        );
    }
    let tmp = out.with_extension("merge.tmp");
    {
        let mut w = BufWriter::new(
            std::fs::File::create(&tmp).with_context(|| format!("creating {}", tmp.display()))?,
        );
        writeln!(w, "{CSV_HEADER}")?;
        for (_, p) in &parts {
            let r = BufReader::new(
                std::fs::File::open(p).with_context(|| format!("opening {}", p.display()))?,
            );
            let mut lines = r.lines();
            match lines.next() {
                Some(Ok(h)) if h == CSV_HEADER => {}
                _ => bail!("{}:1: expected the sweep CSV header", p.display()),
            }
            for line in lines {
                let line = line.with_context(|| format!("reading {}", p.display()))?;
                w.write_all(line.as_bytes())?;
                w.write_all(b"\n")?;
            }
        }
        w.flush()?;
    }
    let mut leaders: Vec<Leaders> = first.leaders.iter().map(|l| Leaders::new(l.k)).collect();
    for (s, _) in &parts {
        for (c, l) in s.leaders.iter().enumerate() {
            leaders[c].merge(l);
        }
    }
    let summary = Summary {
        fingerprint: first.fingerprint.clone(),
        shard: None,
        start: 0,
        end: first.total,
        total: first.total,
        cycles: first.cycles.clone(),
        bank_names: first.bank_names.clone(),
        backend: backends.into_iter().collect::<Vec<_>>().join("+"),
        elapsed_s: parts.iter().map(|(s, _)| s.elapsed_s).sum(),
        leaders,
    };
    crate::cli::write_atomic(
        &summary_path(out),
        serde_json::to_string_pretty(&summary)?.as_bytes(),
    )?;
    std::fs::rename(&tmp, out).with_context(|| format!("renaming to {}", out.display()))?;
    Ok(summary)
}
