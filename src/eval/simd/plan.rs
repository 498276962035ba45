//! Laying a batch out in lanes and running it: classes of equal (case, bank, count), their
//! tables, bundles of vectors, waves that bound the tables' memory, one rayon region per wave.

use super::kernel::{self, BUNDLE, Job};
use super::step::{Consts, OcvTables};
use super::table::{self, Row, TABLE_BUDGET_BYTES};
use super::{CpuPath, RunStats, TABLE_MIN_DESIGNS};
use crate::eval::Pair;
use crate::sim::{Case, DayTotals, DesignModel};
use rayon::prelude::*;
use std::collections::HashMap;

/// Designs of one (case, bank, count).
struct Class {
    case: usize,
    model: DesignModel,
    /// Offset of its OCV curve in the batch's tables.
    ocv_off: usize,
    /// Wave whose table this class reads (`None`: no table).
    wave: Option<usize>,
}

/// One bundle: `lanes` are pair indices (padding repeats a real lane, whose result it then
/// writes again, identically); `tables` the class of each vector when they read tables.
struct Bundle {
    case: usize,
    lanes: Vec<usize>,
    tables: Option<Vec<usize>>,
}

// long: the wave plan: classes, tables, bundles and their evaluation share the per-wave state.
pub fn run(
    pool: &rayon::ThreadPool,
    path: CpuPath,
    use_tables: bool,
    cases: &[&Case],
    pairs: &[Pair],
) -> (Vec<DayTotals>, RunStats) {
    let width = path.lanes();
    let lanes = kernel::lanes(path);
    let mut order: Vec<usize> = (0..pairs.len()).collect();
    let key = |i: usize| {
        let p = &pairs[i];
        (p.case, p.design.bank, p.design.banks)
    };
    order.sort_by_key(|&i| key(i));

    // Classes, their OCV curves, and which wave builds their table.
    let mut classes: Vec<Class> = Vec::new();
    let mut class_of = vec![0usize; pairs.len()];
    let mut members: Vec<Vec<usize>> = Vec::new();
    let mut ocv = OcvTables::default();
    let mut ocv_at: HashMap<(u32, usize), usize> = HashMap::new();
    for &i in &order {
        if classes.is_empty() || key(members.last().unwrap()[0]) != key(i) {
            let p = &pairs[i];
            let case = cases[p.case as usize];
            let model = case.design_model(&p.design);
            let ocv_off = *ocv_at
                .entry((p.case, p.design.bank))
                .or_insert_with(|| ocv.push(&model));
            classes.push(Class {
                case: p.case as usize,
                model,
                ocv_off,
                wave: None,
            });
            members.push(Vec::new());
        }
        class_of[i] = classes.len() - 1;
        members.last_mut().unwrap().push(i);
    }
    let mut waves = 0usize;
    let mut wave_bytes = 0usize;
    let mut most_bytes = 0usize;
    for (c, m) in classes.iter_mut().zip(&members) {
        if !use_tables || m.len() < TABLE_MIN_DESIGNS.max(width) {
            continue;
        }
        let bytes = cases[c.case].steps.len() * Row::BYTES;
        if waves == 0 || wave_bytes + bytes > TABLE_BUDGET_BYTES {
            waves += 1;
            wave_bytes = 0;
        }
        wave_bytes += bytes;
        most_bytes = most_bytes.max(wave_bytes);
        c.wave = Some(waves - 1);
    }

    // Bundles: full vectors of a tabled class read its table; every other design shares
    // vectors that prepare their own steps. Bundles never mix cases or waves.
    let mut work: Vec<Vec<Bundle>> = (0..waves.max(1)).map(|_| Vec::new()).collect();
    let mut mixed: Vec<usize> = Vec::new();
    let mut vectors: Vec<(usize, Vec<usize>)> = Vec::new();
    let flush_mixed = |mixed: &mut Vec<usize>, out: &mut Vec<Bundle>| {
        for chunk in mixed.chunks(lanes) {
            let mut l = chunk.to_vec();
            l.resize(lanes, chunk[0]);
            out.push(Bundle {
                case: pairs[chunk[0]].case as usize,
                lanes: l,
                tables: None,
            });
        }
        mixed.clear();
    };
    let flush_vectors = |vectors: &mut Vec<(usize, Vec<usize>)>, out: &mut Vec<Bundle>| {
        for chunk in vectors.chunks(BUNDLE) {
            let mut v = chunk.to_vec();
            v.resize(BUNDLE, chunk[0].clone());
            out.push(Bundle {
                case: classes[v[0].0].case,
                lanes: v.iter().flat_map(|(_, l)| l.iter().copied()).collect(),
                tables: Some(v.iter().map(|(c, _)| *c).collect()),
            });
        }
        vectors.clear();
    };
    let mut at: Option<(usize, usize)> = None;
    for (ci, m) in members.iter().enumerate() {
        let c = &classes[ci];
        let full = if c.wave.is_some() { m.len() / width } else { 0 };
        if let Some(w) = c.wave {
            if at.is_some_and(|a| a != (c.case, w)) {
                flush_vectors(&mut vectors, &mut work[at.unwrap().1]);
            }
            at = Some((c.case, w));
        }
        for v in m[..full * width].chunks(width) {
            vectors.push((ci, v.to_vec()));
        }
        if mixed
            .first()
            .is_some_and(|&i| pairs[i].case as usize != c.case)
        {
            flush_mixed(&mut mixed, &mut work[0]);
        }
        mixed.extend_from_slice(&m[full * width..]);
    }
    if let Some((_, w)) = at {
        flush_vectors(&mut vectors, &mut work[w]);
    }
    flush_mixed(&mut mixed, &mut work[0]);

    let consts: Vec<Consts> = cases.iter().map(|c| Consts::of(c)).collect();
    let thresholds: Vec<[f64; 2]> = pairs
        .iter()
        .map(|p| [p.design.soc_low, p.design.soc_high])
        .collect();
    let mut out: Vec<DayTotals> = vec![DayTotals::start(0.0); pairs.len()];
    let mut stats = RunStats {
        designs: pairs.len(),
        table_bytes: most_bytes,
        ..RunStats::default()
    };
    for (w, bundles) in work.iter().enumerate() {
        // This wave's tables, then its bundles.
        let wave_classes: Vec<usize> = (0..classes.len())
            .filter(|&c| classes[c].wave == Some(w))
            .collect();
        let built: Vec<Vec<Row>> = pool.install(|| {
            wave_classes
                .par_iter()
                .map(|&c| {
                    let cl = &classes[c];
                    table::build(cases[cl.case], &consts[cl.case], cl.model.mass_kg)
                })
                .collect()
        });
        let table_of: HashMap<usize, &[Row]> = wave_classes
            .iter()
            .zip(&built)
            .map(|(&c, t)| (c, t.as_slice()))
            .collect();
        let results: Vec<Vec<DayTotals>> = pool.install(|| {
            bundles
                .par_iter()
                .map(|b| {
                    let models: Vec<&DesignModel> = b
                        .lanes
                        .iter()
                        .map(|&i| &classes[class_of[i]].model)
                        .collect();
                    let th: Vec<[f64; 2]> = b.lanes.iter().map(|&i| thresholds[i]).collect();
                    let offs: Vec<usize> = b
                        .lanes
                        .iter()
                        .map(|&i| classes[class_of[i]].ocv_off)
                        .collect();
                    let rows: Option<Vec<&[Row]>> = b
                        .tables
                        .as_ref()
                        .map(|t| t.iter().map(|c| table_of[c]).collect());
                    let job = Job {
                        case: cases[b.case],
                        consts: &consts[b.case],
                        models: &models,
                        thresholds: &th,
                        ocv_off: &offs,
                        ocv: &ocv,
                        rows: rows.as_deref(),
                    };
                    let mut days = vec![DayTotals::start(0.0); lanes];
                    kernel::run(path, &job, &mut days);
                    days
                })
                .collect()
        });
        for (b, days) in bundles.iter().zip(results) {
            for (&i, d) in b.lanes.iter().zip(days) {
                out[i] = d;
            }
        }
        stats.bundles += bundles.len();
        stats.table_bundles += bundles.iter().filter(|b| b.tables.is_some()).count();
        stats.tables += built.len();
    }
    (out, stats)
}
