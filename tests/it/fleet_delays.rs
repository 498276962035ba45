//! `fleet run --shutdown-delays` (src/fleet/analysis/delay.rs): each vehicle's optimum at
//! every candidate delay is the optimum of the fleet with every vehicle at that delay; each
//! vehicle is set to the delay whose optimum ranks first; the final study at the chosen
//! delays has exactly those optima; dear restarts move vehicles off a zero delay; a vehicle's
//! own delay off the list is a candidate; bad lists and a --sweep are refused by name.

use crate::fleet_analysis::{manifest, study};
use raps::fleet::Fleet;
use raps::fleet::analysis::delay::choose;
use raps::fleet::analysis::{AnalysisConfig, Evaluate};
use raps::sweep::GridRequest;
use std::process::Command;

/// Three urban vans whose restarts cost a minute of idle fuel (so a delay can pay), one with
/// its own delay of 7 s.
const DEAR_RESTARTS: &str = r#"
name = "restarts"
[economics]
fuel_price_per_l = 1.8
[[vehicle]]
id = "a"
preset = "gmc_savana_2500"
[[vehicle.days]]
synth = "urban"
days = 2
seed = 21
[[vehicle]]
id = "b"
preset = "ford_transit_250"
[[vehicle.days]]
synth = "urban"
days = 1
seed = 22
[[vehicle]]
id = "c"
preset = "gmc_savana_2500"
[[vehicle.days]]
synth = "suburban"
days = 1
seed = 23
"#;

fn cfg() -> AnalysisConfig {
    AnalysisConfig {
        grid: GridRequest {
            banks: vec!["EV12_8DA_A".into(), "GBS_100AH_4S".into()],
            soc_step: 0.1,
            battery_budget_money: 3000.0,
            ..GridRequest::default()
        },
        ..AnalysisConfig::default()
    }
}

fn fleet(dir: &std::path::Path) -> Fleet {
    let mut f = Fleet::load(&manifest(dir, DEAR_RESTARTS)).unwrap();
    raps::fleet::overrides::apply(&mut f, &["vehicle.engine.restart_idle_s=60".into()], &[])
        .unwrap();
    f.vehicles[2].vehicle.control.idle_shutdown_delay_s = 7.0;
    f
}

#[test]
fn each_vehicle_gets_the_delay_whose_optimum_ranks_first() {
    let dir = tempfile::tempdir().unwrap();
    let f = fleet(dir.path());
    let cfg = cfg();
    let delays = [0.0, 30.0];
    let mut ev = crate::common::cpu(Some(2));
    let mut src = Evaluate {
        evaluator: &mut ev,
        cfg: cfg.engine,
    };
    let (set, found) = choose(&f, &delays, &cfg, &mut src, &mut ()).unwrap();
    assert_eq!(found.vehicles.len(), 3);
    // Each row is the optimum of the fleet with every vehicle at that delay.
    for d in delays {
        let mut at = f.clone();
        for v in &mut at.vehicles {
            v.vehicle.control.idle_shutdown_delay_s = d;
        }
        let s = study(&at, &cfg);
        for (v, vd) in found.vehicles.iter().enumerate() {
            let row = vd.rows.iter().find(|r| r.delay_s == d).unwrap();
            assert_eq!(
                row.best.as_ref(),
                s.vehicles[v].optimum(),
                "{} at {d} s",
                vd.id
            );
        }
    }
    // The vehicle whose own delay is off the list has a row at it; the others do not.
    assert_eq!(found.vehicles[2].own_delay_s, 7.0);
    assert!(found.vehicles[2].rows.iter().any(|r| r.delay_s == 7.0));
    assert_eq!(found.vehicles[0].rows.len(), 2);
    let mut moved = false;
    for vd in &found.vehicles {
        let chosen = vd.chosen().expect("the chosen delay has a row");
        let best = chosen.best.as_ref().expect("a design at the chosen delay");
        assert!(best.feasible, "{}", vd.id);
        for r in &vd.rows {
            if let Some(b) = r.best.as_ref().filter(|b| b.feasible) {
                assert!(
                    best.cost_money <= b.cost_money,
                    "{}: {} s at {} beats the chosen {} s at {}",
                    vd.id,
                    r.delay_s,
                    b.cost_money,
                    vd.chosen_delay_s,
                    best.cost_money
                );
            }
        }
        moved |= vd.chosen_delay_s > 0.0;
    }
    assert!(
        moved,
        "a minute of idle fuel per restart makes some delay pay"
    );
    // The fleet returned is at the chosen delays, and its study has the chosen optima.
    let s = study(&set, &cfg);
    for (v, vd) in found.vehicles.iter().enumerate() {
        assert_eq!(
            set.vehicles[v].vehicle.control.idle_shutdown_delay_s,
            vd.chosen_delay_s
        );
        assert_eq!(s.vehicles[v].optimum(), vd.chosen().unwrap().best.as_ref());
    }
}

#[test]
fn the_cli_writes_the_section_and_refuses_bad_lists() {
    let dir = tempfile::tempdir().unwrap();
    let m = manifest(dir.path(), DEAR_RESTARTS);
    let out = dir.path().join("r");
    let run = |extra: &[&str], out: &std::path::Path| {
        Command::new(env!("CARGO_BIN_EXE_raps"))
            .args(["fleet", "run"])
            .arg(&m)
            .args(["--soc-step", "0.1", "--battery-budget", "3000", "--out"])
            .arg(out)
            .args(extra)
            .output()
            .unwrap()
    };
    let o = run(
        &[
            "--shutdown-delays",
            "0,30",
            "--set",
            "vehicle.engine.restart_idle_s=60",
        ],
        &out,
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(md.contains("## Which shutdown delay to set"), "{md}");
    assert!(md.contains("J C$ at 30 s"), "{md}");
    for (list, says) in [
        (
            "5,abc",
            "--shutdown-delays: `abc` is not a number of seconds",
        ),
        ("-5", "--shutdown-delays"),
    ] {
        let flag = format!("--shutdown-delays={list}");
        let o = run(&[&flag], &dir.path().join("bad"));
        assert!(!o.status.success(), "{list}");
        let e = String::from_utf8_lossy(&o.stderr);
        assert!(e.contains(says), "{list}: {e}");
    }
    let o = run(
        &["--shutdown-delays", "0,10", "--sweep", "nowhere.csv"],
        &dir.path().join("bad2"),
    );
    assert!(!o.status.success());
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("cannot run on a --sweep file"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}
