//! Every number checked, every error naming its source: parameter ranges, `--set` and flag
//! attribution, `file:line: field`, JSON and exported presets that load back identically,
//! composite days that cannot recurse, one column per quantity, named design bounds, and
//! command-line flags checked before any computation or GPU probing.

use raps::cycle::{self, ServiceLoad};
use raps::design::{BankBounds, Design};
use raps::params::{FlagValue, ParamSources, Params};
use std::path::{Path, PathBuf};
use std::process::Command;

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn set_err(specs: &[&str]) -> String {
    Params::load(&ParamSources {
        set: specs.iter().map(|s| s.to_string()).collect(),
        ..Default::default()
    })
    .unwrap_err()
    .to_string()
}

#[test]
fn errors_name_the_override_flag_or_file_line() {
    assert_eq!(
        set_err(&["vehicle.engine.max_rpm=100"]),
        "--set vehicle.engine.max_rpm: vehicle.engine.idle_rpm: expected less than engine.max_rpm (100), found 600"
    );
    assert!(
        set_err(&["vehicle.generator.drive=pto2"])
            .starts_with("--set vehicle.generator.drive: unknown variant `pto2`"),
    );
    let flag = |flag: &str, path: &str, value: f64| {
        Params::load(&ParamSources {
            flags: vec![FlagValue {
                flag: flag.into(),
                path: path.into(),
                value,
            }],
            ..Default::default()
        })
        .unwrap_err()
        .to_string()
    };
    assert_eq!(
        flag("--fuel-price", "economics.fuel_price_per_l", f64::NAN),
        "--fuel-price: expected a finite number ≥ 0, found NaN"
    );
    assert_eq!(
        flag(
            "--electricity-price",
            "economics.electricity_price_per_kwh",
            -1.0
        ),
        "--electricity-price: expected a finite number ≥ 0, found -1"
    );
    // A value from a user file: its line and field.
    let dir = tempfile::tempdir().unwrap();
    let text = raps::params::BANKS.replacen("price_money = 585.0", "price_money = -585.0", 1);
    let line = text.lines().position(|l| l.contains("-585.0")).unwrap() + 1;
    let f = write(dir.path(), "banks.toml", &text);
    let err = Params::load(&ParamSources {
        banks: Some(f.display().to_string()),
        ..Default::default()
    })
    .unwrap_err()
    .to_string();
    assert_eq!(
        err,
        format!(
            "{}:{line}: field `bank.EV12_180X.price_money`: expected a finite number ≥ 0, found -585",
            f.display()
        )
    );
    // The same value fixed by --set is accepted: the override wins.
    Params::load(&ParamSources {
        banks: Some(f.display().to_string()),
        set: vec!["banks.bank.EV12_180X.price_money=585".into()],
        ..Default::default()
    })
    .unwrap();
}

#[test]
fn every_parameter_has_a_physical_range() {
    for (spec, expected) in [
        (
            "vehicle.driveline.transmission_efficiency=1.5",
            "a number in (0, 1], found 1.5",
        ),
        (
            "vehicle.control.regen_fraction=2",
            "a number in [0, 1], found 2",
        ),
        (
            "vehicle.body.vehicle_mass_kg=inf",
            "a number in (0, 40000], found inf",
        ),
        (
            "vehicle.body.cargo_mass_kg=nan",
            "a number in [0, 30000], found NaN",
        ),
        (
            "vehicle.engine.accessory_power_w=-5",
            "vehicle.engine.accessory_power_w: expected a number in [0, 20000], found -5",
        ),
        (
            "vehicle.engine.accessory_power_w=nan",
            "vehicle.engine.accessory_power_w: expected a number in [0, 20000], found NaN",
        ),
        (
            "vehicle.engine.charge_idle_rpm=9000",
            "expected a speed from engine.idle_rpm (600) to engine.max_rpm (5600), found 9000",
        ),
        (
            "vehicle.generator.efficiency=[0.5, 1.5]",
            "vehicle.generator.efficiency[1]: expected a number in [0, 1], found 1.5",
        ),
        (
            "vehicle.generator.efficiency=[0.5, 0.6]",
            "expected as many values as generator.speed_rpm has breakpoints (10), found 2",
        ),
        (
            "vehicle.driveline.upshift_kmh=[24.0, 40.0, 30.0, 80.0, 100.0]",
            "strictly increasing",
        ),
        (
            "banks.chemistry.lfp.ocv_soc=[0.0, 0.5, 1.2]",
            "banks.chemistry.lfp.ocv_soc[2]: expected a number in [0, 1], found 1.2",
        ),
        (
            "banks.chemistry.lead_acid.ocv_v=[12.0, 11.9, 12.0, 12.1, 12.2, 12.3, 12.4, 12.5, 12.6, 12.7, 12.8]",
            "never decreasing",
        ),
        (
            "banks.chemistry.lead_acid.accessories_money=-1",
            "a finite number ≥ 0, found -1",
        ),
        (
            "banks.bank.ALM12V7.discharge_current_a=0",
            "a finite number > 0, found 0",
        ),
        ("banks.bank.ALM12V7.dod_max=1.2", "a number in (0, 1]"),
        (
            "economics.years=1e9",
            "a number in (0, 100], found 1000000000",
        ),
        ("economics.days_per_year=400", "a number in (0, 366]"),
        ("economics.battery_tax=13", "a number in [0, 1], found 13"),
        (
            "economics.charger_efficiency=0",
            "a number in (0, 1], found 0",
        ),
    ] {
        let e = set_err(&[spec]);
        let path = spec.split('=').next().unwrap();
        assert!(
            e.starts_with(&format!("--set {path}")) && e.contains(expected),
            "{spec}: {e}"
        );
    }
    assert_eq!(
        set_err(&["vehicle.control.soc_max=0.9"]),
        "--set vehicle.control.soc_max: vehicle.control.soc_initial: expected ≤ control.soc_max (0.9), found 0.95"
    );
}

#[test]
fn json_and_exported_presets_load_back_identically() {
    let defaults = Params::defaults();
    let dir = tempfile::tempdir().unwrap();
    let export = dir.path().join("presets");
    let files = raps::params::export_presets(&export).unwrap();
    // Every vehicle preset, the banks, every economics preset and the shipped service load.
    assert_eq!(
        files.len(),
        raps::params::VEHICLES.len() + raps::params::ECONOMICS_PRESETS.len() + 2
    );
    let at = |n: &str| Some(export.join(n).display().to_string());
    let loaded = Params::load(&ParamSources {
        vehicle: at("gmc_savana_2500.toml"),
        banks: at("banks.toml"),
        economics: at("thesis_ontario_2016.toml"),
        ..Default::default()
    })
    .unwrap();
    assert_eq!(loaded, defaults);
    let reefer = ServiceLoad::load(&export.join("reefer_1100w.toml").display().to_string());
    assert_eq!(reefer.unwrap().kind, ServiceLoad::default_reefer().kind);
    let again = raps::params::export_presets(&export)
        .unwrap_err()
        .to_string();
    assert!(again.contains("already there"), "{again}");

    // `raps params` output is accepted by all three flags; so is one part alone.
    let out = Command::new(env!("CARGO_BIN_EXE_raps"))
        .args(["params", "--set", "vehicle.body.cargo_mass_kg=512.5"])
        .output()
        .unwrap();
    assert!(out.status.success());
    let json = write(
        dir.path(),
        "run.json",
        &String::from_utf8(out.stdout).unwrap(),
    );
    let j = Some(json.display().to_string());
    let from_json = Params::load(&ParamSources {
        vehicle: j.clone(),
        banks: j.clone(),
        economics: j,
        ..Default::default()
    })
    .unwrap();
    let mut expected = defaults.clone();
    expected.vehicle.body.cargo_mass_kg = 512.5;
    assert_eq!(from_json, expected);
    let econ = write(
        dir.path(),
        "econ.json",
        &serde_json::to_string(&defaults.economics).unwrap(),
    );
    let p = Params::load(&ParamSources {
        economics: Some(econ.display().to_string()),
        ..Default::default()
    })
    .unwrap();
    assert_eq!(p, defaults);
    let broken = write(
        dir.path(),
        "broken.json",
        "{\n  \"vehicle\": {\n    \"name\": ,\n",
    );
    let err = Params::load(&ParamSources {
        vehicle: Some(broken.display().to_string()),
        ..Default::default()
    })
    .unwrap_err()
    .to_string();
    assert!(
        err.starts_with(&format!("{}:3:", broken.display())),
        "{err}"
    );
}

#[test]
fn missing_files_say_file_not_found() {
    let err = cycle::load("trips/monday.csv").unwrap_err().to_string();
    assert!(err.starts_with("file not found: trips/monday.csv"), "{err}");
    let err = ServiceLoad::load("loads/fridge.csv")
        .unwrap_err()
        .to_string();
    assert!(err.starts_with("file not found: loads/fridge.csv"), "{err}");
    let err = Params::load(&ParamSources {
        vehicle: Some("my_van.toml".into()),
        ..Default::default()
    })
    .unwrap_err()
    .to_string();
    assert!(err.starts_with("file not found: my_van.toml"), "{err}");
    let dir = tempfile::tempdir().unwrap();
    let day = write(
        dir.path(),
        "day.toml",
        "segments = [\n  { cycle = \"gone.csv\" },\n]\n",
    );
    let err = cycle::load(&day.display().to_string())
        .unwrap_err()
        .to_string();
    assert!(
        err.contains(":2: field `cycle`: file not found: ") && err.contains("gone.csv"),
        "{err}"
    );
}

#[test]
fn composite_days_cannot_recurse_or_spin() {
    let dir = tempfile::tempdir().unwrap();
    let me = write(
        dir.path(),
        "me.toml",
        "segments = [\n  { cycle = \"udds\" },\n  { cycle = \"me.toml\" },\n]\n",
    );
    let err = cycle::load(&me.display().to_string())
        .unwrap_err()
        .to_string();
    assert!(err.contains("refer to each other in a loop"), "{err}");
    write(
        dir.path(),
        "a.toml",
        "segments = [ { cycle = \"b.toml\" } ]\n",
    );
    write(
        dir.path(),
        "b.toml",
        "segments = [ { cycle = \"a.toml\" } ]\n",
    );
    let a = dir.path().join("a.toml").display().to_string();
    let err = cycle::load(&a).unwrap_err().to_string();
    assert!(
        err.contains("in a loop") && err.contains("a.toml → ") && err.contains("b.toml → "),
        "{err}"
    );
    let t = std::time::Instant::now();
    for text in [
        "segments = [ { group = [], repeat = 1000000000000 } ]\n",
        "segments = [ { group = [ { group = [] } ], repeat = 1000000000000 } ]\n",
        "segments = [ { group = [ { idle_s = 1 } ], repeat = 1000000000000 } ]\n",
    ] {
        let err = cycle::composite::parse("spin.toml", text, None)
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("expected at least one segment") || err.contains("expands past"),
            "{err}"
        );
    }
    assert!(t.elapsed().as_secs_f64() < 2.0, "took {:?}", t.elapsed());
}

#[test]
fn one_column_per_quantity() {
    let err = cycle::trace::parse("x", "x.csv", "time_s,speed_mps,speed_kmh\n0,0,0\n1,1,3.6\n")
        .unwrap_err()
        .to_string();
    assert_eq!(
        err,
        "x.csv:1: field `speed_kmh`: expected one speed column, found `speed_mps` and `speed_kmh`: keep only one"
    );
    let err = cycle::trace::parse("x", "x.csv", "time_s,cycSecs,speed_mps\n0,0,0\n1,1,1\n")
        .unwrap_err()
        .to_string();
    assert!(err.contains("expected one time column"), "{err}");
    let dir = tempfile::tempdir().unwrap();
    let s = write(
        dir.path(),
        "s.csv",
        "time_s,power_w,power_w\n0,1,2\n1,1,2\n",
    );
    let err = ServiceLoad::load(&s.display().to_string())
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("field `power_w`: expected the column once"),
        "{err}"
    );
}

#[test]
fn designs_outside_the_bounds_name_the_bound() {
    let p = Params::defaults();
    let cat = &p.banks;
    let b = cat.index_of("EV12_8DA_A").unwrap();
    let bounds = BankBounds::new(cat, b, 1100.0, 5);
    let err = |spec: &str| {
        bounds
            .check(&Design::parse(spec, cat).unwrap())
            .unwrap_err()
            .to_string()
    };
    assert!(err("EV12_8DA_A:1:0.50:0.80").contains("below the SOC floor 1 − DOD_max = 0.7"));
    assert!(err("EV12_8DA_A:1:0.80:0.82").contains("0.05 gap"));
    assert!(err("EV12_8DA_A:9:0.80:0.90").contains("more than the largest count considered, 5"));
    let alm = cat.index_of("ALM12V7").unwrap();
    let small = BankBounds::new(cat, alm, 1100.0, 10);
    let d = Design::parse("ALM12V7:1:0.40:0.90", cat).unwrap();
    let e = small.check(&d).unwrap_err().to_string();
    assert!(e.contains("fewer than n_min = 5"), "{e}");
    assert_eq!(cat.bank[alm].checked_min_banks(1e30), None);
}

fn raps(args: &[&str], env: &[(&str, &str)]) -> (Option<i32>, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_raps"))
        .args(args)
        .envs(env.iter().copied())
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr).to_string();
    assert!(!stderr.contains("panicked"), "{stderr}");
    (out.status.code(), stderr)
}

/// Flag errors name the flag, and come before any GPU probing: with an adapter name that
/// matches nothing, a bad flag is still reported as the flag.
#[test]
fn flags_are_checked_before_any_computation() {
    let no_gpu = [("RAPS_GPU_ADAPTER", "no such adapter")];
    let quick = [
        "sweep",
        "--cycle",
        "nycc",
        "--bank",
        "GBS_100AH_4S",
        "--backend",
        "gpu",
    ];
    let cases: &[(&[&str], &str)] = &[
        (&["--soc-step", "nan"], "error: --soc-step: expected a step"),
        (
            &["--battery-budget", "-5"],
            "error: --battery-budget: expected a finite amount ≥ 0",
        ),
        (&["--shard", "-1/2"], "error: --shard: expected K/N"),
        (
            &["--bank", "GBS_100AH_4S"],
            "error: --bank: bank GBS_100AH_4S is given twice",
        ),
        (
            &["--soc-low-min", "0.9", "--soc-low-max", "0.5"],
            "the grid would be empty",
        ),
        (
            &["--fuel-price", "-1"],
            "error: --fuel-price: expected a finite number ≥ 0, found -1",
        ),
        (
            &["--set", "economics.years=0"],
            "error: --set economics.years: expected a number in (0, 100]",
        ),
        (&["--chunk", "0"], "error: --chunk: expected at least 1"),
    ];
    for (extra, needle) in cases {
        let args: Vec<&str> = quick.iter().chain(extra.iter()).copied().collect();
        let (code, err) = raps(&args, &no_gpu);
        assert_eq!(code, Some(1), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(
            !err.contains("adapter"),
            "{args:?} probed the GPU first: {err}"
        );
    }
    let (code, err) = raps(&["sweep", "--top", "-1"], &[]);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("hint: to give --top a negative value, write it in one word: --top=-1"),
        "{err}"
    );
    let (code, err) = raps(&quick, &no_gpu);
    assert_eq!(code, Some(1));
    assert!(
        err.contains("RAPS_GPU_ADAPTER=\"no such adapter\" matches none of the adapters found"),
        "{err}"
    );
}

/// `--banks FILE` is the catalogue file and `--bank NAME` picks a bank, in sweep and study.
#[test]
fn banks_file_and_bank_name_do_not_clash() {
    let dir = tempfile::tempdir().unwrap();
    // The shipped chemistries and one bank, renamed.
    let banks = raps::params::BANKS;
    let start = banks.find("[[bank]]").unwrap();
    let len = banks[start + 8..].find("[[bank]]").unwrap() + 8;
    let one = format!(
        "{}{}",
        &banks[..start],
        banks[start..start + len].replace("EV12_140X", "ONLY")
    );
    let f = write(dir.path(), "one.toml", &one);
    let f = f.to_str().unwrap();
    let (code, err) = raps(
        &[
            "sweep",
            "--banks",
            f,
            "--cycle",
            "nycc",
            "--soc-step",
            "0.1",
            "--backend",
            "cpu",
        ],
        &[],
    );
    assert_eq!(code, Some(0), "{err}");
    assert!(err.contains("(1 bank,"), "{err}");
    let out = dir.path().join("study");
    let (code, err) = raps(
        &[
            "study",
            "--banks",
            f,
            "--bank",
            "NOPE",
            "--out",
            out.to_str().unwrap(),
        ],
        &[],
    );
    assert_eq!(code, Some(1));
    assert!(
        err.contains("unknown battery bank `NOPE`: expected one of ONLY"),
        "{err}"
    );
    assert!(!out.exists(), "nothing written");
}

/// A `--set` that empties a bank's name is blamed on that `--set` (the check names the
/// entry by index, since its name is what is wrong).
#[test]
fn an_emptied_bank_name_names_the_set() {
    use raps::params::{ParamSources, Params};
    let e = Params::load(&ParamSources {
        set: vec!["banks.bank.GBS_100AH_4S.name=".into()],
        ..Default::default()
    })
    .unwrap_err()
    .to_string();
    assert!(e.starts_with("--set banks.bank.GBS_100AH_4S.name"), "{e}");
    assert!(e.contains("expected a name"), "{e}");
}

/// A `--set` that renames a bank to another bank's name is blamed on that `--set`.
#[test]
fn a_bank_renamed_to_another_names_the_set() {
    use raps::params::{ParamSources, Params};
    let e = Params::load(&ParamSources {
        set: vec!["banks.bank.GBS_100AH_4S.name=EV12_140X".into()],
        ..Default::default()
    })
    .unwrap_err()
    .to_string();
    assert!(e.starts_with("--set banks.bank.GBS_100AH_4S.name"), "{e}");
    assert!(e.contains("unique bank names"), "{e}");
}

/// A finite but absurd body (a 1e308 kg payload gave infinite fuel and no flag) is refused
/// with its physical ceiling.
#[test]
fn absurd_body_values_are_refused() {
    use raps::params::{ParamSources, Params};
    for (set, bound) in [
        ("vehicle.body.cargo_mass_kg=1e308", "[0, 30000]"),
        ("vehicle.body.vehicle_mass_kg=1e9", "(0, 40000]"),
        ("vehicle.body.frontal_area_m2=1e6", "[0, 15]"),
    ] {
        let e = Params::load(&ParamSources {
            set: vec![set.into()],
            ..Default::default()
        })
        .unwrap_err()
        .to_string();
        let path = set.split('=').next().unwrap();
        assert!(
            e.starts_with(&format!("--set {path}")) && e.contains(bound),
            "{e}"
        );
    }
}
