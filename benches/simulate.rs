//! Reference path speed: one design over the `general` day (18040 steps).
//! Target (issue 2): ≥ 20 million design-steps per second on one core.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use raps::cycle::{self, ServiceLoad};
use raps::design::Design;
use raps::params::Params;
use raps::sim::{self, Case};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let params = Params::defaults();
    let cycle = cycle::load("general").unwrap();
    let case = Case::new(params, cycle, ServiceLoad::default_reefer()).unwrap();
    let design = Design {
        bank: case.params.banks.index_of("EV12_8DA_A").unwrap(),
        banks: 2,
        soc_low: 0.70,
        soc_high: 0.75,
    };
    let mut g = c.benchmark_group("reference");
    g.throughput(Throughput::Elements(case.len() as u64));
    g.bench_function("general_day_one_design", |b| {
        b.iter(|| sim::evaluate(black_box(&case), black_box(&design)))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
