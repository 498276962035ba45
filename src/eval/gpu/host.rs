//! The host side of a batch: (case, design) items, their coherent order, and the design
//! records and end-of-day models cached per (case, bank, count).
//!
//! A design's record (`DesignGpu`) and its `DesignModel` (which `sim::finish` and
//! `Ledger::raps` read) depend on the design's bank and bank count only, apart from the two
//! thresholds; [`ModelCache`] builds each (case, bank, count) once, in parallel (rayon),
//! and a design's record is then its block with the thresholds and case index filled in.
//! `Case::design_model` resamples the OCV table every time (about 0.6 µs); a cached block
//! costs a table look-up. `sim::finish` reads only the model's pack (plug-in energy, SOC
//! floor), and `Ledger::raps` its pack and mass — both (bank, count) properties — so the
//! cached model (whose thresholds are those of no particular design) gives the same
//! results; `tests/it/gpu_host.rs` checks that bit for bit.

use super::layout::double as d;
use crate::design::Design;
use crate::eval::Pair;
use crate::sim::{Case, DesignModel};
use rayon::prelude::*;
use std::collections::HashMap;

/// A batch's items: designs on one case, or (case, design) pairs.
#[derive(Clone, Copy)]
pub enum Items<'a> {
    One(&'a [Design]),
    Pairs(&'a [Pair]),
}

impl<'a> Items<'a> {
    pub fn len(&self) -> usize {
        match self {
            Items::One(d) => d.len(),
            Items::Pairs(p) => p.len(),
        }
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Item `i`: its case index and design.
    #[inline]
    pub fn get(&self, i: usize) -> (u32, &'a Design) {
        match self {
            Items::One(d) => (0, &d[i]),
            Items::Pairs(p) => (p[i].case, &p[i].design),
        }
    }
}

/// Where a cached entry lives: the case's position in the cache and the entry's index.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Entry {
    pub slot: u32,
    pub index: u32,
}

const NONE: u32 = u32::MAX;

const BUILDING: u32 = u32::MAX - 1;
/// Bank counts below this are looked up in a dense table, larger ones in a hash map.
const DENSE_COUNTS: u32 = 1 << 12;

/// One case's cached (bank, count) entries.
struct CaseModels {
    id: u64,
    /// `dense[bank][count]`: the entry, `NONE` or `BUILDING`.
    dense: Vec<Vec<u32>>,
    sparse: HashMap<(usize, u32), u32>,
    blocks: Vec<d::DesignGpu>,
    models: Vec<DesignModel>,
}

impl CaseModels {
    #[inline]
    fn get(&self, bank: usize, banks: u32) -> u32 {
        if banks < DENSE_COUNTS {
            self.dense[bank]
                .get(banks as usize)
                .copied()
                .unwrap_or(NONE)
        } else {
            self.sparse.get(&(bank, banks)).copied().unwrap_or(NONE)
        }
    }

    fn set(&mut self, bank: usize, banks: u32, v: u32) {
        if banks < DENSE_COUNTS {
            let row = &mut self.dense[bank];
            if row.len() <= banks as usize {
                row.resize(banks as usize + 1, NONE);
            }
            row[banks as usize] = v;
        } else {
            self.sparse.insert((bank, banks), v);
        }
    }
}

/// Design records and end-of-day models per (case, bank, count), kept across calls.
#[derive(Default)]
pub struct ModelCache {
    cases: Vec<CaseModels>,
}

/// Cases kept after a call (at least those of the call).
const KEEP_CASES: usize = 64;

impl ModelCache {
    /// Makes sure every (case, bank, count) of `items` is cached, building the missing ones
    /// in parallel; returns each call case's slot. Evicts the least recently used cases
    /// beyond `KEEP_CASES` that the call does not use.
    pub fn prepare(&mut self, cases: &[&Case], items: Items) -> Vec<u32> {
        // Most recently used last: the call's cases move to the end.
        for c in cases {
            let m = match self.cases.iter().position(|m| m.id == c.id) {
                Some(p) => self.cases.remove(p),
                None => CaseModels {
                    id: c.id,
                    dense: vec![Vec::new(); c.params.banks.bank.len()],
                    sparse: HashMap::new(),
                    blocks: Vec::new(),
                    models: Vec::new(),
                },
            };
            self.cases.push(m);
        }
        let slot: Vec<usize> = cases.iter().map(|c| self.slot_of(c.id)).collect();
        // The missing keys, in first-seen order, marked as being built.
        let mut missing: Vec<(usize, usize, u32)> = Vec::new();
        for i in 0..items.len() {
            let (c, dsg) = items.get(i);
            let cm = &mut self.cases[slot[c as usize]];
            if cm.get(dsg.bank, dsg.banks) == NONE {
                cm.set(dsg.bank, dsg.banks, BUILDING);
                missing.push((c as usize, dsg.bank, dsg.banks));
            }
        }
        let built: Vec<(d::DesignGpu, DesignModel)> = missing
            .par_iter()
            .map(|&(c, bank, banks)| {
                let m = cases[c].design_model(&Design {
                    bank,
                    banks,
                    soc_low: f64::NAN,
                    soc_high: f64::NAN,
                    generator: cases[c].generator_id,
                });
                (d::DesignGpu::block(bank, &m), m)
            })
            .collect();
        for ((c, bank, banks), (block, model)) in missing.into_iter().zip(built) {
            let cm = &mut self.cases[slot[c]];
            let index = cm.blocks.len() as u32;
            cm.set(bank, banks, index);
            cm.blocks.push(block);
            cm.models.push(model);
        }
        // Evict beyond the limit, oldest first, never the call's own.
        let keep = KEEP_CASES.max(cases.len());
        if self.cases.len() > keep {
            let used: Vec<u64> = cases.iter().map(|c| c.id).collect();
            let mut excess = self.cases.len() - keep;
            self.cases.retain(|m| {
                if excess > 0 && !used.contains(&m.id) {
                    excess -= 1;
                    false
                } else {
                    true
                }
            });
        }
        cases.iter().map(|c| self.slot_of(c.id) as u32).collect()
    }

    fn slot_of(&self, id: u64) -> usize {
        self.cases
            .iter()
            .rposition(|m| m.id == id)
            .expect("case cached")
    }

    /// The cached entry of `design` on the case at `slot` (after [`ModelCache::prepare`]).
    #[inline]
    pub fn entry(&self, slot: u32, design: &Design) -> Entry {
        let index = self.cases[slot as usize].get(design.bank, design.banks);
        debug_assert!(index < BUILDING, "entry prepared");
        Entry { slot, index }
    }

    #[inline]
    pub fn block(&self, e: Entry) -> &d::DesignGpu {
        &self.cases[e.slot as usize].blocks[e.index as usize]
    }

    /// The end-of-day model of an entry (thresholds NaN: no reader needs them).
    #[inline]
    pub fn model(&self, e: Entry) -> &DesignModel {
        &self.cases[e.slot as usize].models[e.index as usize]
    }

    /// Entries cached now (all cases).
    pub fn len(&self) -> usize {
        self.cases.iter().map(|c| c.blocks.len()).sum()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// A batch prepared on the host: the coherent order of its items and, in that order, each
/// item's cached entry and float64 design record.
pub struct Prepared {
    /// `order[j]`: the item at sorted position `j`.
    pub order: Vec<u32>,
    pub entries: Vec<Entry>,
    pub records: Vec<d::DesignGpu>,
}

/// Sorts the items (case, bank, count, SOC_low, SOC_high) — pairs of one case together
/// and similar designs side by side, whose trajectories are similar, so that invocations
/// of one warp diverge less — and builds their records from the cache, in parallel.
pub fn prepare(cache: &ModelCache, slots: &[u32], items: Items) -> Prepared {
    let n = items.len();
    let key = |i: u32| {
        let (c, dsg) = items.get(i as usize);
        (
            c,
            dsg.bank as u32,
            dsg.banks,
            dsg.soc_low.to_bits(),
            dsg.soc_high.to_bits(),
        )
    };
    let mut order: Vec<u32> = (0..n as u32).collect();
    let sorted = (1..n)
        .into_par_iter()
        .all(|j| key(j as u32 - 1) <= key(j as u32));
    if !sorted {
        order.par_sort_unstable_by_key(|&i| key(i));
    }
    let (entries, records): (Vec<Entry>, Vec<d::DesignGpu>) = order
        .par_iter()
        .map(|&i| {
            let (c, dsg) = items.get(i as usize);
            let e = cache.entry(slots[c as usize], dsg);
            (e, cache.block(e).with(c, dsg.soc_low, dsg.soc_high))
        })
        .unzip();
    Prepared {
        order,
        entries,
        records,
    }
}

/// The record the host path built before the cache (`Case::design_model` per design, then
/// the conversion), kept to measure the old host cost against (`raps bench`).
pub fn uncached_record(case: &Case, dsg: &Design) -> d::DesignGpu {
    let m = case.design_model(dsg);
    d::DesignGpu::block(dsg.bank, &m).with(0, dsg.soc_low, dsg.soc_high)
}
