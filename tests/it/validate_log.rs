//! `raps validate`: the model on a log's inputs against its measured channels.

use crate::calibrate::data;
use raps::calib::log::Log;
use raps::calib::{synth, validate};
use raps::cycle::ServiceLoad;
use raps::cycle::log::Channel;
use raps::design::Design;
use raps::sim::Case;

fn case_for(log: &Log, mut p: raps::params::Params) -> Case {
    p.vehicle.control.soc_initial = log.initial_soc().unwrap();
    Case::new(p, log.cycle(), log.service(&ServiceLoad::default_reefer())).unwrap()
}

#[test]
fn the_true_model_matches_the_synthetic_log_to_its_noise() {
    let log = Log::load(&data("log.csv")).unwrap();
    let case = case_for(&log, synth::truth_params().unwrap());
    let d = Design::parse(synth::LOG_DESIGN, &case.params.banks).unwrap();
    let v = validate::validate(&case, &log, Some(&d)).unwrap();
    let ch = |c: Channel| v.channels.iter().find(|r| r.channel == c).unwrap();
    // Noise σ: current 0.5 A, SOC 0.002, voltage 0.02 V, fuel 2 % + 0.05 L/h, rpm 10.
    assert!(
        ch(Channel::BatteryA).rmse < 0.7,
        "{}",
        ch(Channel::BatteryA).rmse
    );
    assert!(ch(Channel::GeneratorA).rmse < 0.7);
    assert!(ch(Channel::BatteryV).rmse < 0.03);
    assert!(ch(Channel::Soc).rmse < 0.004);
    assert!(ch(Channel::EngineRpm).rmse < 12.0);
    let fuel = ch(Channel::FuelLph).cumulative.clone().unwrap();
    assert_eq!(fuel.quantity, "fuel_l");
    assert!(fuel.relative_error.abs() < 0.01, "{fuel:?}");
    let e = ch(Channel::BatteryA).cumulative.clone().unwrap();
    assert_eq!(e.quantity, "energy_wh");
    assert!(e.relative_error.abs() < 0.01, "{e:?}");
    // The default van (T_R 20, e 0.36, the preset generator) misses the fuel by far more.
    let case = case_for(&log, raps::params::Params::defaults());
    let v = validate::validate(&case, &log, Some(&d)).unwrap();
    let fuel = v
        .channels
        .iter()
        .find(|r| r.channel == Channel::FuelLph)
        .unwrap();
    assert!(fuel.cumulative.as_ref().unwrap().relative_error < -0.05);
}

#[test]
fn the_report_folder_is_atomic_and_guarded() {
    let log = Log::load(&data("log.csv")).unwrap();
    let case = case_for(&log, raps::params::Params::defaults());
    let v = validate::validate(&case, &log, None).unwrap();
    // The conventional van has no battery channels: said, not compared.
    assert!(v.notices.iter().any(|n| n.contains("battery_a")));
    assert_eq!(v.channels.len(), 2);
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("val");
    validate::write_report(&out, &v, "raps validate").unwrap();
    let marker: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out.join(raps::fsio::marker::MARKER)).unwrap(),
    )
    .unwrap();
    assert_eq!(marker["kind"], "validation");
    for f in [
        "report.md",
        "report.html",
        "validation.json",
        "figures/fuel_lph.svg",
        "figures/engine_rpm.svg",
    ] {
        assert!(out.join(f).is_file(), "{f}");
    }
    validate::write_report(&out, &v, "raps validate").unwrap();
    // A file added by hand to a raps folder is never replaced with it.
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    let e = validate::write_report(&out, &v, "raps validate")
        .unwrap_err()
        .to_string();
    assert!(e.contains("notes.txt"), "{e}");
    assert_eq!(
        std::fs::read_to_string(out.join("notes.txt")).unwrap(),
        "mine"
    );
    std::fs::remove_file(out.join("notes.txt")).unwrap();
    let mine = dir.path().join("mine");
    std::fs::create_dir(&mine).unwrap();
    std::fs::write(mine.join("notes.txt"), "keep").unwrap();
    let e = validate::write_report(&mine, &v, "raps validate")
        .unwrap_err()
        .to_string();
    assert!(e.contains("refusing"), "{e}");
    assert_eq!(
        std::fs::read_to_string(mine.join("notes.txt")).unwrap(),
        "keep"
    );
}

#[test]
fn log_errors_name_file_line_and_field() {
    let cases = [
        (
            "time_s,speed_kmh\n0,0\n1,900\n",
            "l.csv:3: field `speed_kmh`",
        ),
        ("time_s,speed_mps\n0,0\n0,1\n", "l.csv:3: field `time_s`"),
        (
            "time_s,speed_mps,fuel_lph\n0,0,1\n1,1,-3\n",
            "l.csv:3: field `fuel_lph`",
        ),
        (
            "time_s,speed_mps,grade\n0,0,5\n1,1,0\n",
            "l.csv:2: field `grade`",
        ),
        ("time,speed_mps\n0,0\n", "l.csv:1: field `time_s`"),
    ];
    for (text, want) in cases {
        let e = Log::parse("l", "l.csv", text).unwrap_err().to_string();
        assert!(e.starts_with(want), "{e} (wanted {want})");
    }
}

#[test]
fn gaps_are_named_and_left_out_of_the_errors() {
    // The synthetic log with its second half 3 h later: a 3-hour gap between two samples.
    let text = std::fs::read_to_string(data("log.csv")).unwrap();
    let mut out = String::new();
    let mut rows = 0;
    for line in text.lines() {
        let t = line.split(',').next().unwrap().parse::<f64>().ok();
        match t {
            Some(t) => {
                rows += 1;
                let shifted = if t > 1500.0 { t + 10_800.0 } else { t };
                let rest = line.split_once(',').unwrap().1;
                out.push_str(&format!("{shifted},{rest}\n"));
            }
            None => {
                out.push_str(line);
                out.push('\n');
            }
        }
    }
    let log = Log::parse("gap", "gap.csv", &out).unwrap();
    assert_eq!(log.gaps.len(), 1, "{:?}", log.gaps);
    let g = &log.gaps[0];
    assert_eq!((g.from_s, g.to_s), (1500.0, 1501.0 + 10_800.0));
    let case = case_for(&log, synth::truth_params().unwrap());
    let d = Design::parse(synth::LOG_DESIGN, &case.params.banks).unwrap();
    let v = validate::validate(&case, &log, Some(&d)).unwrap();
    let said = v.notices.join("\n");
    assert!(
        said.contains("a gap of 3.0 h from t = 1500 s to t = 12301 s (lines 1503–1504)")
            && said.contains("left out of the errors"),
        "{said}"
    );
    for c in &v.channels {
        // Every logged step is compared; none of the 10,800 interpolated ones.
        assert_eq!(c.gap_steps, 10_800, "{:?}", c.channel);
        assert_eq!(c.samples, rows - 1, "{:?}", c.channel);
        assert_eq!(c.samples + c.gap_steps, case.cycle.steps());
    }
    assert!(!said.contains("samples missing"), "{said}");
    // Before the gap the comparison is the ungapped one's.
    let full = Log::load(&data("log.csv")).unwrap();
    let vf = validate::validate(
        &case_for(&full, synth::truth_params().unwrap()),
        &full,
        Some(&d),
    )
    .unwrap();
    let soc = |v: &validate::Validation| {
        v.channels
            .iter()
            .find(|r| r.channel == Channel::Soc)
            .unwrap()
            .model[..1500]
            .to_vec()
    };
    assert_eq!(soc(&v), soc(&vf));
}
