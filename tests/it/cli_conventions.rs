//! The command line's conventions (issue: what a person sees): `--quiet` and `--json`,
//! refusals that name what was typed and the bound, help for every option, no misleading
//! clap tips, and one meaning per flag name.

use std::process::{Command, Output};

fn raps(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_raps"))
        .args(args)
        .env("RAPS_REQUIRE_GPU", "0")
        .output()
        .unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn designs_name_the_unit_or_bound_they_break() {
    for (design, says) in [
        // 1.5 would be 1.5 % beside 0.5 as a fraction: one unit for both thresholds.
        (
            "EV12_8DA_A:2:0.5:1.5",
            "SOC_high 1.5 is above 1, so it reads as a percent, but SOC_low 0.5 is a fraction",
        ),
        (
            "EV12_8DA_A:2:70:170",
            "SOC_high 170 is outside 0–1 (or 0–100 as a percent)",
        ),
    ] {
        let o = raps(&["simulate", "--design", design]);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{design}: {e}");
        assert!(e.contains("--design") && e.contains(says), "{design}: {e}");
    }
    // Both as percent is the same design as both as fractions.
    let a = raps(&["simulate", "--design", "EV12_8DA_A:2:70:75", "--json", "-q"]);
    let b = raps(&[
        "simulate",
        "--design",
        "EV12_8DA_A:2:0.70:0.75",
        "--json",
        "-q",
    ]);
    assert!(a.status.success(), "{}", stderr(&a));
    assert_eq!(a.stdout, b.stdout);
    // Outside the bounds: simulated all the same, with a warning (kept under --quiet) that
    // names the bound.
    for (design, says) in [
        ("EV12_8DA_A:2:0:0", "below the SOC floor 1 − DOD_max = 0.7"),
        ("EV12_8DA_A:2:0.80:0.82", "0.05 gap"),
        ("ALM12V7:1:0.40:0.90", "fewer than n_min"),
    ] {
        let o = raps(&["simulate", "--design", design, "-q"]);
        let e = stderr(&o);
        assert!(o.status.success(), "{design}: {e}");
        assert!(
            e.starts_with("warning: --design") && e.contains(says),
            "{design}: {e}"
        );
    }
}

#[test]
fn quiet_leaves_only_results_and_json_parses() {
    let o = raps(&[
        "sweep",
        "--cycle",
        "udds",
        "--bank",
        "EV12_8DA_A",
        "--soc-step",
        "0.05",
        "--json",
        "--quiet",
        "--top",
        "2",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        stderr(&o),
        "",
        "--quiet prints nothing but errors and warnings"
    );
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let c = &v["cycles"][0];
    assert_eq!(c["cycle"]["name"], "udds");
    assert_eq!(c["top"].as_array().unwrap().len(), 2);
    assert_eq!(c["top"][0]["bank_name"], "EV12_8DA_A");
    assert!(v["designs"].as_u64().unwrap() > 10);
    // Without --quiet the same run says what it does.
    let o = raps(&[
        "sweep",
        "--cycle",
        "udds",
        "--bank",
        "EV12_8DA_A",
        "--soc-step",
        "0.05",
        "--top",
        "1",
    ]);
    let e = stderr(&o);
    assert!(
        e.contains("backend: cpu") || e.contains("backend: gpu"),
        "{e}"
    );
    assert!(e.contains("× 1 cycle in"), "singular and SI rates: {e}");
    assert!(
        !e.contains("e6 design-steps") && !e.contains("cycle(s)"),
        "{e}"
    );
    assert!(
        !e.contains("no GPU adapter found"),
        "the expected fallback is not a notice: {e}"
    );
}

#[test]
fn fleet_check_speaks_json() {
    let m = crate::common::repo("fleets/example.toml");
    let o = raps(&["fleet", "check", m.to_str().unwrap(), "--json", "-q"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let vehicles = v["vehicles"].as_array().unwrap();
    assert!(!vehicles.is_empty());
    for row in vehicles {
        assert!(row["days"].as_u64().unwrap() >= 1, "{row}");
        let share = row["stopped_share"].as_f64().unwrap();
        assert!((0.0..=1.0).contains(&share), "{row}");
    }
    assert_eq!(v["errors"].as_array().unwrap().len(), 0);
}

#[test]
fn range_errors_name_the_flag_typed() {
    let d = crate::common::repo("tests/data/calib/distributions.toml");
    let d = d.to_str().unwrap();
    for (flag, value) in [("--grid-step", "0"), ("--optima-step", "0.9")] {
        let o = raps(&[
            "uncertainty",
            "--distributions",
            d,
            flag,
            value,
            "--out",
            "out/never",
        ]);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{e}");
        assert!(
            e.contains(&format!("{flag}: expected a step in [0.0001, 0.5]")),
            "{e}"
        );
        assert!(!e.contains("--soc-step"), "{e}");
    }
    let m = crate::common::repo("fleets/example.toml");
    let m = m.to_str().unwrap();
    for (args, says) in [
        (
            vec!["--fuel-price", "-1"],
            "--fuel-price: expected a finite number ≥ 0",
        ),
        (
            vec!["--set", "vehicle.engine.restart_idle_s=-3"],
            "--set vehicle.engine.restart_idle_s: expected a number in [0, 600]",
        ),
        (
            vec!["--set", "banks.bank.0.price_usd=1"],
            "--set banks.bank.0.price_usd: not for a fleet",
        ),
        (vec!["--plan-options", "0"], "--plan-options"),
    ] {
        let mut all = vec!["fleet", "run", m, "--out", "out/never-fleet"];
        all.extend(args.iter().copied());
        let o = raps(&all);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {e}");
        assert!(e.contains(says), "{args:?}: {e}");
    }
    assert!(!crate::common::repo("out/never-fleet").exists());
    assert!(!crate::common::repo("out/never").exists());
}

#[test]
fn unknown_flags_get_no_misleading_tip() {
    let o = raps(&["fleet", "check", "x.toml", "--fuel-price", "1.2"]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(e.contains("unexpected argument '--fuel-price'"), "{e}");
    assert!(!e.contains("as a value, use '--"), "{e}");
}

/// Every option of every command has a description in `-h`, where clap puts it on the flag's
/// line (a bare `[default: …]` there means none was written).
#[test]
fn every_option_has_help() {
    let commands: &[&[&str]] = &[
        &["study"],
        &["simulate"],
        &["presets"],
        &["params"],
        &["sweep"],
        &["merge"],
        &["bench"],
        &["fleet", "synth"],
        &["fleet", "check"],
        &["fleet", "ingest"],
        &["fleet", "run"],
        &["fleet", "sweep"],
        &["fleet", "merge"],
        &["fleet", "bench"],
        &["calibrate"],
        &["validate"],
        &["fit-generator"],
        &["uncertainty"],
        &["synth-calib"],
    ];
    let mut bare = Vec::new();
    for c in commands {
        let mut args = c.to_vec();
        args.push("-h");
        let o = raps(&args);
        assert!(o.status.success(), "{c:?}");
        let text = String::from_utf8_lossy(&o.stdout).into_owned();
        let lines: Vec<&str> = text.lines().collect();
        let indent = |l: &str| l.len() - l.trim_start().len();
        for (i, line) in lines.iter().enumerate() {
            let t = line.trim_start();
            if !(t.starts_with("--") || (t.starts_with('-') && t.len() > 2)) {
                continue;
            }
            // "--flag <V>  description", or the description on the next, deeper line (clap's
            // layout when descriptions are long).
            let rest = t.split_once("  ").map(|(_, r)| r.trim()).unwrap_or("");
            let below = lines.get(i + 1).is_some_and(|n| {
                indent(n) > indent(line)
                    && !n.trim_start().starts_with('-')
                    && !n.trim_start().starts_with('[')
            });
            let described =
                !(rest.is_empty() || rest.starts_with("[default") || rest.starts_with("[possible"));
            if !described && !below {
                bare.push(format!("{}: {t}", c.join(" ")));
            }
        }
    }
    assert!(
        bare.is_empty(),
        "options without help:\n{}",
        bare.join("\n")
    );
}

/// `fleet run --set/--fuel-price` change every vehicle and every fuel's economics, through
/// the same checks as one vehicle's `--set`; a refused override changes nothing.
#[test]
fn fleet_overrides_reach_every_vehicle_and_fuel() {
    use raps::fleet::{Fleet, Fuel, overrides};
    use raps::params::FlagValue;
    let m = crate::common::repo("fleets/example.toml");
    let base = Fleet::load(&m).unwrap();
    let mut f = base.clone();
    let set = vec![
        "vehicle.engine.restart_idle_s=2.5".to_string(),
        "economics.years=7".to_string(),
    ];
    let flags = vec![FlagValue {
        flag: "--fuel-price".into(),
        path: "economics.fuel_price_per_l".into(),
        value: 2.25,
    }];
    overrides::apply(&mut f, &set, &flags).unwrap();
    assert!(
        f.vehicles
            .iter()
            .all(|v| v.vehicle.engine.restart_idle_s == 2.5)
    );
    for fuel in Fuel::ALL {
        assert_eq!(f.economics.fuel_price_per_l[&fuel], 2.25);
        assert_eq!(f.economics.for_fuel(fuel).years, 7.0);
    }
    // Untouched parts stay as the manifest had them.
    assert_eq!(f.economics.co2_kg_per_l, base.economics.co2_kg_per_l);
    assert_eq!(f.vehicles[0].vehicle.body, base.vehicles[0].vehicle.body);
    let mut g = base.clone();
    let e = overrides::apply(&mut g, &["vehicle.body.cargo_mass_kg=300".into()], &[])
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("--set vehicle.body.cargo_mass_kg: not for a fleet"),
        "{e}"
    );
    assert_eq!(g, base);
}
