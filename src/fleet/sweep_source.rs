//! A finished whole-fleet sweep read back as the analyses' evaluations (`raps fleet run
//! --sweep`, [`SweepSource`]): the summary must describe a whole sweep of this fleet and
//! grid, each row is checked as it is read, and the file's hash is compared with the
//! summary's at the end of every pass.

use super::analysis::Source;
use super::designs::{DesignSet, FleetDesigns};
use super::engine::{Consumer, EngineStats, Layout, Outcome, Position};
use super::survey::Survey;
use super::sweep::fingerprint;
use super::sweep_record::{COLUMNS, Check, FleetSummary};
use super::{Fleet, FleetError};
use crate::design::Design;
use crate::fsio::FsError;
use crate::progress::Progress;
use crate::sweep::verified::{hex, summary_path};
use crate::sweep::{GridRequest, SweepError};
use std::path::Path;
use std::time::Instant;

/// A finished whole-fleet sweep read back as evaluations (see the module documentation).
pub struct SweepSource {
    path: std::path::PathBuf,
    summary: FleetSummary,
}

impl SweepSource {
    /// Opens `path`, checking that its summary is a whole sweep of this fleet and grid.
    pub fn open(
        path: &Path,
        fleet: &Fleet,
        survey: &Survey,
        grid: &GridRequest,
    ) -> Result<SweepSource, FleetError> {
        let designs = FleetDesigns::new(fleet, grid)?;
        let summary = FleetSummary::load(&summary_path(path))?;
        let fp = fingerprint(survey, &designs);
        if summary.head.fingerprint != fp {
            return Err(SweepError::data(
                path,
                format!(
                    "a sweep of another fleet or grid (fingerprint {}, this manifest and grid: {fp}); run `raps fleet sweep` with the same manifest and grid flags",
                    summary.head.fingerprint
                ),
            )
            .into());
        }
        if (summary.head.start, summary.head.end) != (0, summary.head.total) {
            return Err(SweepError::data(
                path,
                format!(
                    "holds indices {}..{} of {}: merge every shard first (`raps fleet merge`)",
                    summary.head.start, summary.head.end, summary.head.total
                ),
            )
            .into());
        }
        let len = std::fs::metadata(path)
            .map_err(|e| FsError::new("reading", path, e))?
            .len();
        if len != summary.head.bytes {
            return Err(SweepError::data(
                path,
                format!(
                    "{len} bytes, but its summary records {}: it was changed since raps wrote it",
                    summary.head.bytes
                ),
            )
            .into());
        }
        Ok(SweepSource {
            path: path.to_path_buf(),
            summary,
        })
    }
}

impl Source for SweepSource {
    fn describe(&self) -> String {
        format!(
            "the fleet sweep {} ({}, {:.1} s of evaluation)",
            self.path.display(),
            self.summary.head.backend,
            self.summary.head.elapsed_s
        )
    }

    // long: one pass over the fleet's days whose steps share the pass's buffers.
    fn pass(
        &mut self,
        fleet: &Fleet,
        designs: &dyn DesignSet,
        layout: &Layout,
        consumer: &mut dyn Consumer,
        progress: &mut dyn Progress,
    ) -> Result<EngineStats, FleetError> {
        let t = Instant::now();
        let s = &self.summary;
        let check = Check::new(&s.vehicles, &s.bank_names);
        let file =
            std::fs::File::open(&self.path).map_err(|e| FsError::new("opening", &self.path, e))?;
        let mut hashing = HashRead {
            inner: std::io::BufReader::with_capacity(1 << 20, file),
            hasher: blake3::Hasher::new(),
        };
        let mut r = ::csv::ReaderBuilder::new()
            .has_headers(false)
            .flexible(true)
            .from_reader(&mut hashing);
        let mut rec = ::csv::StringRecord::new();
        let mut header = false;
        let mut want = 0u64;
        let mut stats = EngineStats::default();
        let mut done = 0usize;
        let mut batch: Option<(Position, Vec<Design>, Vec<Outcome>)> = None;
        let at_line = |line: u64| format!("{}:{line}", self.path.display());
        let flush = |b: &mut Option<(Position, Vec<Design>, Vec<Outcome>)>,
                     c: &mut dyn Consumer|
         -> Result<(), FleetError> {
            match b.take() {
                Some((p, d, o)) => c.take(p, &d, &o),
                None => Ok(()),
            }
        };
        while r.read_record(&mut rec).map_err(|e| {
            SweepError::data(
                at_line(e.position().map_or(0, |p| p.line())),
                format!("not a fleet sweep row: {e}"),
            )
        })? {
            let line = rec.position().map_or(0, |p| p.line());
            if !header {
                if !rec.iter().eq(COLUMNS.iter().copied()) {
                    return Err(SweepError::data(
                        at_line(line),
                        "expected the fleet sweep CSV header (docs/fleet.md)",
                    )
                    .into());
                }
                header = true;
                continue;
            }
            let p = check
                .row(&rec)
                .map_err(|e| SweepError::data(at_line(line), e.0))?;
            if p.index != want {
                return Err(SweepError::data(
                    at_line(line),
                    format!("field `index`: expected {want}, found {}", p.index),
                )
                .into());
            }
            want += 1;
            while done < p.vehicle {
                flush(&mut batch, consumer)?;
                consumer.vehicle_done(done)?;
                done += 1;
            }
            let Some(j) = designs.local_of(p.vehicle, p.design_index) else {
                continue;
            };
            let position = Position {
                vehicle: p.vehicle,
                day: p.day as usize,
                option: p.option,
                design: j,
                index: layout.day_range(p.vehicle, p.day).start
                    + p.option as u64 * layout.vehicles[p.vehicle].designs
                    + j,
            };
            let extends = batch.as_ref().is_some_and(|(b, d, _)| {
                b.vehicle == position.vehicle
                    && b.day == position.day
                    && b.option == position.option
                    && b.design + d.len() as u64 == j
                    && d.len() < 65_536
            });
            if !extends {
                flush(&mut batch, consumer)?;
                batch = Some((position, Vec::new(), Vec::new()));
            }
            let mut d = designs.designs(p.vehicle, j..j + 1)[0];
            d.generator = fleet.vehicles[p.vehicle].generator_ids[p.option];
            if let Some((_, ds, os)) = &mut batch {
                ds.push(d);
                os.push(p.outcome);
            }
            stats.pairs += 1;
            if stats.pairs % 65_536 == 0 {
                progress.advance(65_536);
            }
        }
        flush(&mut batch, consumer)?;
        drop(r);
        if want != s.head.total || hex(&hashing.hasher) != s.head.hash {
            return Err(SweepError::data(
                &self.path,
                format!(
                    "holds {want} rows of {} and does not match the hash in its summary: it was changed since raps wrote it",
                    s.head.total
                ),
            )
            .into());
        }
        while done < s.vehicles.len() {
            consumer.vehicle_done(done)?;
            done += 1;
        }
        progress.advance(stats.pairs % 65_536);
        stats.calls = 0;
        stats.seconds = t.elapsed().as_secs_f64();
        stats.eval_seconds = s.head.elapsed_s;
        stats.design_steps = 0;
        Ok(stats)
    }
}

/// Hashes what passes through.
struct HashRead<R> {
    inner: R,
    hasher: blake3::Hasher,
}

impl<R: std::io::Read> std::io::Read for HashRead<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let k = self.inner.read(buf)?;
        self.hasher.update(&buf[..k]);
        Ok(k)
    }
}
