//! Reference path speed: one design over the `general` day (18040 steps), with and without
//! the energy ledger (target: ≥ 20 million design-steps per second on one core); the CPU
//! batch backend on one thread, every CPU path this machine has side by side (scalar
//! lockstep, AVX2, AVX-512: target ≥ 2e8 design-steps/s), and the ledger (scalar path).

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use raps::cycle::{self, ServiceLoad};
use raps::design::{Design, random_designs};
use raps::eval::Evaluator;
use raps::eval::cpu::CpuEvaluator;
use raps::eval::simd::CpuPath;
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
        generator: 0,
    };
    let mut g = c.benchmark_group("reference");
    g.throughput(Throughput::Elements(case.len() as u64));
    g.bench_function("general_day_one_design", |b| {
        b.iter(|| sim::evaluate(black_box(&case), black_box(&design)))
    });
    let model = case.design_model(&design);
    g.bench_function("general_day_one_design_ledger", |b| {
        b.iter(|| sim::raps::simulate_with_ledger(black_box(&case), black_box(&model), &mut ()))
    });
    g.finish();

    // One thread, each path on the same 1024 designs (results are the same bits on every
    // path; the tests check that, this only times them).
    let designs = random_designs(&case.params.banks, case.peak_service_w, 1024, 12, 7);
    let mut g = c.benchmark_group("cpu_paths_1_thread");
    g.throughput(Throughput::Elements((case.len() * designs.len()) as u64));
    g.sample_size(10);
    for path in CpuPath::ALL.into_iter().filter(|p| p.available()) {
        let mut ev = CpuEvaluator::with_path(Some(1), path).unwrap();
        g.bench_function(format!("general_1024_designs_{path}"), |b| {
            b.iter(|| ev.days(black_box(&case), black_box(&designs)).unwrap())
        });
    }
    g.finish();

    let designs = &designs[..64];
    let mut ev = CpuEvaluator::new(Some(1));
    let mut g = c.benchmark_group("cpu_ledger_1_thread");
    g.throughput(Throughput::Elements((case.len() * designs.len()) as u64));
    g.sample_size(20);
    g.bench_function("general_64_designs_ledger", |b| {
        b.iter(|| {
            ev.days_with_ledger(black_box(&case), black_box(designs))
                .unwrap()
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
