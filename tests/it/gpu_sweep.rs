//! A GPU sweep's best design, re-evaluated on the float64 reference, is within 1e-4 of the
//! CPU sweep's best J over the same grid.

use raps::cycle::{self, ServiceLoad};
use raps::design::Design;
use raps::eval::Evaluator;
use raps::params::Params;
use raps::sim::{self, Case, Evaluation};
use raps::sweep::run::{self, Leaders, Ranked, Sink, SweepConfig};
use raps::sweep::{Grid, GridSpec, default_max_banks};

struct Best(Leaders);

impl Sink for Best {
    fn chunk(
        &mut self,
        first: u64,
        _d: &[Design],
        evals: &[Vec<Evaluation>],
    ) -> Result<(), raps::sweep::SweepError> {
        for (j, e) in evals[0].iter().enumerate() {
            self.0.offer(Ranked::of(first + j as u64, e));
        }
        Ok(())
    }
}

#[test]
fn gpu_sweep_best_matches_cpu_sweep_best() {
    let Some(mut gpu) = crate::common::gpu("GPU sweep test") else {
        return;
    };
    let p = Params::defaults();
    let case = Case::new(
        p.clone(),
        cycle::load("industry_partner").unwrap(),
        ServiceLoad::default_reefer(),
    )
    .unwrap();
    let cat = &p.banks;
    let spec = GridSpec {
        banks: cat.bank.iter().map(|b| b.name.clone()).collect(),
        soc_step: 0.05,
        soc_low_min: 0.0,
        soc_low_max: 0.95,
        soc_high_max: 1.0,
        bank_counts: cat
            .bank
            .iter()
            .map(|b| {
                let n = b.min_banks(case.peak_service_w);
                (
                    n,
                    default_max_banks(b.price_money, p.economics.battery_tax, 5000.0, n),
                )
            })
            .collect(),
    };
    let grid = Grid::new(spec, cat).unwrap();
    let cfg = SweepConfig {
        chunk: 4096,
        stop_after_chunks: None,
    };
    let best = |ev: &mut dyn Evaluator| {
        let mut sink = Best(Leaders::new(1));
        run::run(
            &grid,
            0..grid.total,
            std::slice::from_ref(&case),
            ev,
            &cfg,
            &mut sink,
            &mut (),
        )
        .unwrap();
        sink.0.top[0].clone()
    };
    let g = best(&mut gpu);
    let c = best(&mut crate::common::cpu(None));
    let g_on_cpu = sim::evaluate(&case, &g.design).costs.objective;
    let rel = (g_on_cpu - c.objective).abs() / c.objective.abs();
    assert!(
        rel <= 1e-4,
        "GPU sweep best {:?} has J {g_on_cpu} on the CPU; CPU sweep best {:?} has J {} (rel {rel:e})",
        g.design,
        c.design,
        c.objective
    );
    eprintln!(
        "{} designs: GPU best index {}, CPU best index {}, rel {rel:e}",
        grid.total, g.index, c.index
    );
}
