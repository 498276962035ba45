//! Part of each vehicle's designs, as a [`DesignSet`] the engine can stream ([`Subset`]),
//! and the [`Consumer`] that keeps every evaluated design's sums ([`Collector`]).

use crate::design::Design;
use crate::fleet::FleetError;
use crate::fleet::analysis::vehicle::Sums;
use crate::fleet::designs::{DesignSet, FleetDesigns};
use crate::fleet::engine::{Consumer, Outcome, Position};
use std::collections::BTreeMap;
use std::ops::Range;

/// For each vehicle, a rising list of its local design numbers in the fleet grid.
pub struct Subset<'a> {
    pub fleet: &'a FleetDesigns,
    pub local: Vec<Vec<u64>>,
}

impl Subset<'_> {
    /// Designs in all.
    pub fn len(&self) -> u64 {
        self.local.iter().map(|l| l.len() as u64).sum()
    }
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

impl DesignSet for Subset<'_> {
    fn count(&self, v: usize) -> u64 {
        self.local[v].len() as u64
    }

    fn designs(&self, v: usize, range: Range<u64>) -> Vec<Design> {
        let l = &self.local[v];
        let end = (range.end as usize).min(l.len());
        let mut at = (range.start as usize).min(end);
        let mut out = Vec::with_capacity(end - at);
        // Contiguous runs of local numbers at a time.
        while at < end {
            let mut stop = at + 1;
            while stop < end && l[stop] == l[stop - 1] + 1 {
                stop += 1;
            }
            out.extend(self.fleet.designs(v, l[at]..l[stop - 1] + 1));
            at = stop;
        }
        out
    }

    fn index_of(&self, v: usize, j: u64) -> u64 {
        self.local[v]
            .get(j as usize)
            .map_or(u64::MAX, |&l| self.fleet.index_of(v, l))
    }

    fn local_of(&self, v: usize, i: u64) -> Option<u64> {
        let l = self.fleet.local_of(v, i)?;
        self.local[v].binary_search(&l).ok().map(|k| k as u64)
    }
}

/// Per vehicle, the sums of every evaluated design (by local number in the fleet grid), one
/// per generator option.
pub type Evaluated = Vec<BTreeMap<u64, Vec<Sums>>>;

/// Adds a pass over a [`Subset`] to the evaluated sums.
pub struct Collector<'a, 'b> {
    pub subset: &'a Subset<'b>,
    pub options: Vec<usize>,
    pub evaluated: &'a mut Evaluated,
}

impl Consumer for Collector<'_, '_> {
    fn take(&mut self, at: Position, _: &[Design], outcomes: &[Outcome]) -> Result<(), FleetError> {
        let v = at.vehicle;
        let n = self.options[v];
        let local = &self.subset.local[v][at.design as usize..][..outcomes.len()];
        let map = &mut self.evaluated[v];
        for (&j, o) in local.iter().zip(outcomes) {
            map.entry(j).or_insert_with(|| vec![Sums::default(); n])[at.option].add(o);
        }
        Ok(())
    }
}
