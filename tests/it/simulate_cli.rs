//! `raps simulate` as a process: machine-readable output with units in the field names,
//! infinite paybacks that read back, flags by name, designs outside the bounds named, and no
//! penalty shown as a dollar figure.

use std::process::Command;

fn simulate(args: &[&str]) -> (String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_raps"))
        .arg("simulate")
        .args(args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    (
        String::from_utf8(out.stdout).unwrap(),
        String::from_utf8(out.stderr).unwrap(),
    )
}

#[test]
fn json_carries_units_flag_names_and_explicit_infinities() {
    // Below the lead-acid SOC floor and too heavy for the general day: infeasible, outside the
    // bounds; at a fuel price of 0 it can never pay back (an infinite payback).
    let (out, _) = simulate(&[
        "--cycle",
        "general",
        "--design",
        "EV12_8DA_A:2:0.60:0.75",
        "--json",
        "--fuel-price",
        "0",
    ]);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let r = &v["raps"];
    for key in [
        "initial_money",
        "plug_in_money",
        "fuel_money",
        "fuel_saving_money",
        "total_saving_money",
        "objective_money",
        "payback_years",
    ] {
        assert!(
            r["costs"].get(key).is_some(),
            "costs lack {key}: {}",
            r["costs"]
        );
    }
    for key in ["plug_in_kwh_per_day", "regen_kwh_per_day", "fuel_l_per_day"] {
        assert!(r.get(key).is_some(), "{key} missing");
    }
    // No fuel price: nothing is saved, the payback never comes and says so.
    assert_eq!(r["costs"]["payback_years"], "inf");
    assert!(
        r["out_of_bounds"]
            .as_str()
            .unwrap()
            .contains("below the SOC floor"),
        "{}",
        r["out_of_bounds"]
    );
    assert_eq!(r["flag_names"], "soc_floor|overload");
    assert_eq!(r["feasible"], false);
    assert!(
        !out.contains("null"),
        "non-finite values must not be null: {out}"
    );
}

#[test]
fn the_table_names_infeasibility_instead_of_a_penalised_cost() {
    let (out, _) = simulate(&["--cycle", "general", "--design", "EV12_8DA_A:2:0.60:0.75"]);
    let j = out.lines().find(|l| l.starts_with("objective J")).unwrap();
    assert!(j.contains("infeasible"), "{j}");
    assert!(out.contains("NO (soc_floor, overload)"), "{out}");
    assert!(
        !out.contains("10000000"),
        "penalty shown as dollars:\n{out}"
    );
    assert!(out.contains("outside bounds"), "{out}");
}
