//! Bad input never panics: each case gives an error naming the file, line, field and what
//! was expected.

use raps::cycle::{self, ServiceLoad};
use std::path::PathBuf;

fn write(dir: &tempfile::TempDir, name: &str, text: &str) -> PathBuf {
    let p = dir.path().join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn cycle_error(text: &str) -> (String, String) {
    let dir = tempfile::tempdir().unwrap();
    let p = write(&dir, "bad.csv", text);
    let file = p.display().to_string();
    let err = cycle::load(&file).unwrap_err().to_string();
    (file, err)
}

#[test]
fn missing_speed_column() {
    let (file, err) = cycle_error("time_s,velocity\n0,0\n1,1\n");
    assert_eq!(
        err,
        format!(
            "{file}:1: field `speed_mps`: missing column: expected a speed column named one of speed_mps, cycMps, speed_mph, speed_kmh (found `time_s,velocity`)"
        )
    );
}

#[test]
fn missing_time_column() {
    let (file, err) = cycle_error("t,speed_mps\n0,0\n1,1\n");
    assert!(
        err.starts_with(&format!("{file}:1: field `time_s`: missing column")),
        "{err}"
    );
}

#[test]
fn non_numeric_value() {
    let (file, err) = cycle_error("time_s,speed_mps\n0,0\n1,abc\n2,0\n");
    assert_eq!(
        err,
        format!("{file}:3: field `speed_mps`: expected a number (speed ≥ 0), found `abc`")
    );
}

#[test]
fn nan_and_infinity() {
    let (file, err) = cycle_error("time_s,speed_mps\n0,0\n1,NaN\n");
    assert_eq!(
        err,
        format!("{file}:3: field `speed_mps`: expected a finite number (speed ≥ 0), found `NaN`")
    );
    let (file, err) = cycle_error("time_s,speed_mps\n0,0\ninf,1\n");
    assert_eq!(
        err,
        format!("{file}:3: field `time_s`: expected a finite number (seconds), found `inf`")
    );
}

#[test]
fn negative_speed() {
    let (file, err) = cycle_error("time_s,speed_mps\n0,0\n1,2\n2,-0.5\n");
    assert_eq!(
        err,
        format!("{file}:4: field `speed_mps`: expected a speed ≥ 0, found -0.5")
    );
}

#[test]
fn time_not_increasing() {
    let (file, err) = cycle_error("time_s,speed_mps\n0,0\n1,2\n1,3\n");
    assert_eq!(
        err,
        format!("{file}:4: field `time_s`: expected time to increase, found 1 after 1")
    );
}

#[test]
fn fewer_than_two_samples() {
    let (file, err) = cycle_error("time_s,speed_mps\n0,0\n");
    assert_eq!(err, format!("{file}: expected at least 2 samples, found 1"));
}

#[test]
fn empty_file() {
    let (file, err) = cycle_error("");
    assert_eq!(
        err,
        format!(
            "{file}: empty file: expected a header such as `time_s,speed_mps` and at least 2 samples"
        )
    );
}

#[test]
fn malformed_row() {
    let (file, err) = cycle_error("time_s,speed_mps\n0,0\n1,2,3\n");
    assert!(
        err.starts_with(&format!("{file}:3: field `(row)`: malformed row")),
        "{err}"
    );
}

#[test]
fn unknown_cycle_name() {
    let err = cycle::load("udds2").unwrap_err().to_string();
    assert_eq!(
        err,
        "unknown drive cycle `udds2`: expected one of udds, ftp75, hwfet, nycc, us06, industry_partner, general, or a path to a file"
    );
}

#[test]
fn composite_errors_name_line_and_field() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(
        &dir,
        "day.toml",
        "segments = [\n  { cycle = \"udds\" },\n  { cycle = \"nope\" },\n]\n",
    );
    let f = p.display().to_string();
    let err = cycle::load(&f).unwrap_err().to_string();
    assert!(
        err.starts_with(&format!("{f}:3: field `cycle`: unknown cycle `nope`")),
        "{err}"
    );
    let p = write(
        &dir,
        "day2.toml",
        "segments = [\n  { idle_s = 10, cycle = \"udds\" },\n]\n",
    );
    let f = p.display().to_string();
    let err = cycle::load(&f).unwrap_err().to_string();
    assert_eq!(
        err,
        format!("{f}:2: field `segment`: expected exactly one of `cycle`, `idle_s` or `group`")
    );
    let p = write(
        &dir,
        "day3.toml",
        "segments = [\n  { cycle = \"udds\", repeat = 0 },\n]\n",
    );
    let f = p.display().to_string();
    let err = cycle::load(&f).unwrap_err().to_string();
    assert_eq!(
        err,
        format!("{f}:2: field `repeat`: expected an integer ≥ 1, found 0")
    );
    let p = write(
        &dir,
        "day4.toml",
        "segments = [\n  { cycle = \"udds\", speed = 3 },\n]\n",
    );
    let f = p.display().to_string();
    let err = cycle::load(&f).unwrap_err().to_string();
    assert!(err.starts_with(&format!("{f}:2: field `speed`")), "{err}");
    // A segment that starts moving after one that ended stopped.
    let ramp = write(&dir, "moving.csv", "time_s,speed_mps\n0,5\n1,5\n");
    let p = write(
        &dir,
        "day5.toml",
        &format!(
            "segments = [\n  {{ cycle = \"udds\" }},\n  {{ cycle = {:?} }},\n]\n",
            ramp.display().to_string()
        ),
    );
    let f = p.display().to_string();
    let err = cycle::load(&f).unwrap_err().to_string();
    assert!(
        err.starts_with(&format!("{f}:3: field `cycle`"))
            && err.contains("expected segments to meet"),
        "{err}"
    );
}

#[test]
fn service_load_errors() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(&dir, "s.csv", "time_s,power_w\n0,100\n1,x\n");
    let f = p.display().to_string();
    assert_eq!(
        ServiceLoad::load(&f).unwrap_err().to_string(),
        format!("{f}:3: field `power_w`: expected a finite number, found `x`")
    );
    let p = write(&dir, "s2.csv", "time_s,power_w\n0,100\n1,-5\n");
    let f = p.display().to_string();
    assert_eq!(
        ServiceLoad::load(&f).unwrap_err().to_string(),
        format!("{f}:3: field `power_w`: expected a power ≥ 0 W, found -5")
    );
    let p = write(
        &dir,
        "s3.toml",
        "phases = [ { power_w = 100.0, duration_s = 0.0 } ]\n",
    );
    let f = p.display().to_string();
    assert_eq!(
        ServiceLoad::load(&f).unwrap_err().to_string(),
        format!(
            "{f}:1: field `phases[0].duration_s`: expected a duration in (0, 604800] s, found 0"
        )
    );
    assert!(
        ServiceLoad::load("fridge")
            .unwrap_err()
            .to_string()
            .starts_with("unknown service load `fridge`")
    );
}

#[test]
fn parameter_errors() {
    use raps::params::{ParamSources, Params};
    let set = |s: &str| {
        Params::load(&ParamSources {
            set: vec![s.into()],
            ..Default::default()
        })
        .unwrap_err()
        .to_string()
    };
    assert!(
        set("vehicle.body.cargo_mass=3").contains("no such parameter"),
        "{}",
        set("vehicle.body.cargo_mass=3")
    );
    assert!(set("vehicle.body.cargo_mass_kg").contains("expected `path=value`"));
    // The bad value is blamed on the override that set it, not on the preset file.
    assert_eq!(
        set("vehicle.body.cargo_mass_kg=-3"),
        "--set vehicle.body.cargo_mass_kg: expected a number in [0, 30000], found -3"
    );
    assert!(
        set("vehicle.body.cargo_mass_kg=heavy").contains("expected a float"),
        "{}",
        set("vehicle.body.cargo_mass_kg=heavy")
    );
    assert!(set("banks.bank.NOPE.price_money=1").contains("no entry named `NOPE`"));
    let e = set("economics.infeasible_penalty=-1");
    assert_eq!(
        e,
        "--set economics.infeasible_penalty: expected a finite number ≥ 0, found -1"
    );
    let dir = tempfile::tempdir().unwrap();
    let p = write(
        &dir,
        "v.toml",
        "name = \"x\"\n[body]\nvehicle_mass_kg = \"heavy\"\n",
    );
    let f = p.display().to_string();
    let err = Params::load(&ParamSources {
        vehicle: Some(f.clone()),
        ..Default::default()
    })
    .unwrap_err()
    .to_string();
    assert!(
        err.starts_with(&format!(
            "{f}:3: field `body.vehicle_mass_kg`: invalid type"
        )),
        "{err}"
    );
    let p = write(&dir, "broken.toml", "name = \"x\"\n[body\n");
    let f = p.display().to_string();
    let err = Params::load(&ParamSources {
        vehicle: Some(f.clone()),
        ..Default::default()
    })
    .unwrap_err()
    .to_string();
    assert!(err.starts_with(&format!("{f}:2:")), "{err}");
}

#[test]
fn design_errors() {
    use raps::design::Design;
    let cat = raps::params::Params::defaults().banks;
    assert!(
        Design::parse("EV12_8DA_A:2:0.7", &cat)
            .unwrap_err()
            .to_string()
            .contains("found 3 fields")
    );
    assert!(
        Design::parse("EV12_8DA_A:0:0.7:0.8", &cat)
            .unwrap_err()
            .to_string()
            .contains("n must be a whole number ≥ 1")
    );
    assert!(
        Design::parse("XX:1:0.7:0.8", &cat)
            .unwrap_err()
            .to_string()
            .starts_with("unknown battery bank `XX`")
    );
    assert!(
        Design::parse("EV12_8DA_A:1:0.8:0.7", &cat)
            .unwrap_err()
            .to_string()
            .contains("SOC_high must not be below SOC_low")
    );
    let d = Design::parse("EV12_8DA_A:2:70:75", &cat).unwrap();
    assert_eq!((d.soc_low, d.soc_high), (0.70, 0.75));
}

#[test]
fn cli_reports_errors_without_panicking() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(&dir, "bad.csv", "time_s,speed_mps\n0,0\n1,abc\n");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_raps"))
        .args(["simulate", "--cycle", p.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("bad.csv:3: field `speed_mps`: expected a number"),
        "{stderr}"
    );
    assert!(!stderr.contains("panicked"), "{stderr}");
}

#[test]
fn implausible_speed_grade_and_duration() {
    // A speed column in the wrong unit.
    let (file, err) = cycle_error("time_s,speed_mps\n0,0\n1,2\n2,150\n");
    assert_eq!(
        err,
        format!(
            "{file}:4: field `speed_mps`: expected a speed ≤ 100 m/s (360 km/h), found 150 (= 150.0 m/s)"
        )
    );
    let (file, err) = cycle_error("time_s,speed_mph\n0,0\n1,250\n");
    assert_eq!(
        err,
        format!(
            "{file}:3: field `speed_mph`: expected a speed ≤ 100 m/s (360 km/h), found 250 (= 111.8 m/s)"
        )
    );
    // Grade in percent instead of rise over run.
    let (file, err) = cycle_error("time_s,speed_mps,grade\n0,0,0\n1,2,5\n");
    assert_eq!(
        err,
        format!(
            "{file}:3: field `grade`: expected a grade in [-1, 1] as rise over run (0.05 is 5 %), found 5"
        )
    );
    // Milliseconds for seconds: refused before anything is resampled.
    let (file, err) = cycle_error("time_s,speed_mps\n0,0\n1000000000,1\n");
    assert_eq!(
        err,
        format!(
            "{file}:3: field `time_s`: expected a trace of at most 604800 s (7 days) in seconds, found 1000000000 s after a start at 0 s"
        )
    );
    // A composite that would expand without bound.
    let dir = tempfile::tempdir().unwrap();
    let p = write(
        &dir,
        "long.toml",
        "segments = [\n  { cycle = \"udds\", repeat = 1000000000000 },\n]\n",
    );
    let f = p.display().to_string();
    let err = cycle::load(&f).unwrap_err().to_string();
    assert_eq!(
        err,
        format!(
            "{f}:2: field `repeat`: the day expands past 604800 s (7 days): expected a day no longer than that"
        )
    );
    let p = write(
        &dir,
        "idle.toml",
        "segments = [\n  { idle_s = 99999999999 },\n]\n",
    );
    let f = p.display().to_string();
    let err = cycle::load(&f).unwrap_err().to_string();
    assert_eq!(
        err,
        format!(
            "{f}:2: field `idle_s`: expected a whole number of seconds in [1, 604800], found 99999999999"
        )
    );
}
