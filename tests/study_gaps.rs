//! The case study at a fixed seed: GA and SA land within 0.5 % of the exhaustive optimum of
//! every bank on both days; runs are deterministic.

use raps::cycle::ServiceLoad;
use raps::eval::cpu::CpuEvaluator;
use raps::params::Params;
use raps::study::{self, StudyConfig};

#[test]
fn optimisers_within_half_a_percent_of_the_grid_per_bank() {
    let t = std::time::Instant::now();
    let mut ev = CpuEvaluator::new(None);
    let s = study::run(&StudyConfig::default(), &Params::defaults(), &ServiceLoad::default_reefer(), &mut ev, &mut |m| eprintln!("{m}")).unwrap();
    eprintln!("study took {:.1} s", t.elapsed().as_secs_f64());
    let mut bad = Vec::new();
    for (cycle, bank, method, gap) in study::gaps(&s) {
        eprintln!("{cycle:>18} {bank:<14} {method} gap {:+.4} %", 100.0 * gap);
        if gap > 0.005 {
            bad.push(format!("{cycle} {bank} {method}: {:+.3} %", 100.0 * gap));
        }
    }
    for c in &s.cycles {
        eprintln!("{} all: GA {:+.4} % SA {:+.4} %", c.cycle, 100.0 * c.ga_all.gap, 100.0 * c.sa_all.gap);
    }
    assert!(bad.is_empty(), "optimisers more than 0.5 % above the grid optimum: {bad:?}");
}
