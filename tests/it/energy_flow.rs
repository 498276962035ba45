//! The energy-flow figure: every node of the Sankey diagram balances (inflows = outflows,
//! from the ledger's closure) for both vans on random designs, both regen rules and shutdown
//! delays; the sources are the fuel and the pack; the diagram draws as SVG; `ledger.csv`
//! carries every ledger term with its unit.

use proptest::prelude::*;
use raps::cycle::{self, ServiceLoad};
use raps::design::{BankBounds, Design};
use raps::params::Params;
use raps::report::energy::{Van, balance, flow_panel};
use raps::report::plots::sankey::{self, SankeyPanel};
use raps::sim::{self, Case, Ledger};
use raps::vehicle::RegenRule;

/// Balance tolerance, relative to the fuel energy.
const BALANCES: f64 = 1e-9;

fn assert_balances(p: &SankeyPanel, l: &Ledger, what: &str) {
    let fuel_kwh = l.fuel_j / 3.6e6;
    let tol = BALANCES * fuel_kwh.max(1.0);
    let mut sources = 0.0;
    let mut sinks = 0.0;
    for (name, inflow, outflow) in balance(p) {
        assert!(
            inflow >= 0.0 && outflow >= 0.0,
            "{what}: {name} has a negative flow"
        );
        let through = p.flows.iter().any(|f| p.nodes[f.to].label == name)
            && p.flows.iter().any(|f| p.nodes[f.from].label == name);
        if through {
            assert!(
                (inflow - outflow).abs() <= tol,
                "{what}: node {name} takes {inflow} kWh and gives {outflow} kWh"
            );
        } else if p.flows.iter().any(|f| p.nodes[f.from].label == name) {
            sources += outflow;
        } else {
            sinks += inflow;
        }
    }
    assert!(
        (sources - sinks).abs() <= tol,
        "{what}: in {sources}, out {sinks}"
    );
    let fuel = balance(p).into_iter().find(|n| n.0 == "Fuel").unwrap();
    assert!(
        (fuel.2 - fuel_kwh).abs() <= tol,
        "{what}: fuel {} vs {fuel_kwh}",
        fuel.2
    );
    assert!(
        p.flows
            .iter()
            .all(|f| f.value >= 0.0 && f.value.is_finite())
    );
}

fn case_with(name: &str, rule: RegenRule, delay_s: f64) -> Case {
    let mut p = Params::defaults();
    p.vehicle.control.regen_rule = rule;
    p.vehicle.control.idle_shutdown_delay_s = delay_s;
    Case::new(p, cycle::load(name).unwrap(), ServiceLoad::default_reefer()).unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    #[test]
    fn every_node_balances(
        cycle in prop::sample::select(vec!["udds", "nycc", "us06", "industry_partner"]),
        wheel_only in any::<bool>(),
        delay in prop::sample::select(vec![0.0, 30.0]),
        bank in 0usize..6,
        n in 1u32..12,
        low in 0.0f64..1.0,
        gap in 0.05f64..0.7,
    ) {
        let rule = if wheel_only { RegenRule::WheelOnly } else { RegenRule::Surplus };
        let case = case_with(cycle, rule, delay);
        let cat = &case.params.banks;
        let bounds = BankBounds::new(cat, bank, case.peak_service_w, 40);
        let mut d = Design { bank, banks: n, soc_low: low, soc_high: low + gap, generator: 0 };
        bounds.repair(&mut d);
        let (_, l) = sim::raps::simulate_with_ledger(&case, &case.design_model(&d), &mut ());
        let what = format!("{cycle} {rule:?} {delay} s {}", d.label(cat));
        assert_balances(&flow_panel(&l, Van::Raps, what.clone()), &l, &what);
        let c = &case.conventional.ledger;
        assert_balances(&flow_panel(c, Van::Conventional, what.clone()), c, &what);
    }
}

#[test]
fn the_study_figures_balance_and_draw() {
    let (s, dir) = crate::study::default_study();
    for c in &s.cycles {
        for (van, l) in [
            (Van::Conventional, &c.ledger.conventional),
            (Van::Raps, &c.ledger.raps),
        ] {
            let p = flow_panel(l, van, c.cycle.clone());
            assert_balances(&p, l, &c.cycle);
        }
        let svg =
            std::fs::read_to_string(dir.join(format!("figures/{}_energy.svg", c.cycle))).unwrap();
        let doc = roxmltree::Document::parse(&svg).unwrap();
        let bands = doc
            .descendants()
            .filter(|n| n.has_tag_name("polygon"))
            .count();
        assert!(bands >= 20, "{}: {bands} bands", c.cycle);
        for label in [
            "Fuel",
            "Brake work",
            "Aerodynamic drag",
            "Reefer (service)",
            "Electric",
        ] {
            assert!(svg.contains(label), "{}: no {label}", c.cycle);
        }
    }
}

#[test]
fn a_long_flow_passes_through_the_columns_between() {
    use sankey::{EnergyKind, SankeyFlow, SankeyNode};
    let node = |label: &str, rank: f64| SankeyNode {
        label: label.into(),
        note: String::new(),
        kind: EnergyKind::Mechanical,
        rank,
    };
    let p = SankeyPanel {
        title: "t".into(),
        nodes: vec![
            node("a", 0.0),
            node("b", 1.0),
            node("c", 2.0),
            node("d", 3.0),
            node("e", 4.0),
        ],
        flows: vec![
            SankeyFlow {
                from: 0,
                to: 1,
                value: 2.0,
            },
            SankeyFlow {
                from: 1,
                to: 2,
                value: 1.0,
            },
            SankeyFlow {
                from: 0,
                to: 3,
                value: 3.0,
            },
            SankeyFlow {
                from: 1,
                to: 4,
                value: 1.0,
            },
            SankeyFlow {
                from: 2,
                to: 4,
                value: 1e-6,
            },
        ],
    };
    let l = sankey::layout(&p, 0.01).unwrap();
    // a → b → c, and the sinks d and e in the last column; the 1e-6 flow is left out.
    assert_eq!(l.column, vec![Some(0), Some(1), Some(2), Some(2), Some(2)]);
    assert_eq!(l.kept.len(), 4);
    let svg = sankey::sankey_panels(
        "t",
        &[p.clone(), p],
        0.01,
        100.0,
        &|v| format!("{v:.1}"),
        600,
    )
    .unwrap();
    roxmltree::Document::parse(&svg).unwrap();
    let cyclic = SankeyPanel {
        title: "loop".into(),
        nodes: vec![node("a", 0.0), node("b", 1.0)],
        flows: vec![
            SankeyFlow {
                from: 0,
                to: 1,
                value: 1.0,
            },
            SankeyFlow {
                from: 1,
                to: 0,
                value: 1.0,
            },
        ],
    };
    assert!(sankey::layout(&cyclic, 0.0).is_err());
}

#[test]
fn ledger_csv_has_every_term_with_its_unit() {
    let (s, dir) = crate::study::default_study();
    let text = std::fs::read_to_string(dir.join("ledger.csv")).unwrap();
    let mut rows = csv::Reader::from_reader(text.as_bytes());
    let header: Vec<String> = rows.headers().unwrap().iter().map(str::to_string).collect();
    let fields = serde_json::to_value(Ledger::default()).unwrap();
    for name in fields.as_object().unwrap().keys() {
        let want = format!("{}_kwh_per_day", name.trim_end_matches("_j"));
        assert!(
            header.contains(&want),
            "ledger.csv lacks {want}: {header:?}"
        );
    }
    assert!(
        header
            .iter()
            .all(|h| h.contains('_') || ["cycle", "van", "bank", "banks"].contains(&h.as_str()))
    );
    let records: Vec<csv::StringRecord> = rows.records().map(|r| r.unwrap()).collect();
    assert_eq!(records.len(), 2 * s.cycles.len());
    let col = |h: &str| header.iter().position(|x| x == h).unwrap();
    for (r, c) in records.chunks(2).zip(&s.cycles) {
        let fuel: f64 = r[1][col("fuel_kwh_per_day")].parse().unwrap();
        assert!((fuel - c.ledger.raps.fuel_j / 3.6e6).abs() < 1e-5);
        let closure: f64 = r[0][col("closure_rel")].parse().unwrap();
        assert!(closure < 1e-9);
    }
}
