//! `raps fit-generator` recovers the synthetic bench's true generator
//! (tests/data/calib/bench.csv: the preset's tables with the current limit × 0.92 and the
//! efficiency − 0.03, current noise σ 1 A, voltage 0.05 V, torque 0.5 %).
//!
//! Tolerances: max current within 2 % and efficiency within 0.01 at every bench speed with
//! output; zero output at and below the cut-in (1800 rpm).

use crate::calibrate::data;
use raps::calib::generator::{self, GenFitConfig};
use raps::calib::synth;
use raps::params::Params;
use raps::vehicle::engine::RAD_PER_RPM;

#[test]
fn recovers_the_true_tables_within_tolerance() {
    let base = Params::defaults().vehicle.generator;
    let truth = synth::truth_generator(&base);
    let pts = generator::load_bench(&data("bench.csv")).unwrap();
    let fit = generator::fit_generator(&pts, &base, &GenFitConfig::default()).unwrap();
    let g = &fit.generator;
    for rpm in synth::BENCH_SPEEDS {
        let w = rpm * RAD_PER_RPM;
        let (i_t, i_f) = (
            truth.max_power_w(w) / truth.bus_voltage_v,
            g.max_power_w(w) / g.bus_voltage_v,
        );
        if i_t == 0.0 {
            assert_eq!(i_f, 0.0, "{rpm} rpm");
            continue;
        }
        assert!(
            (i_f - i_t).abs() / i_t <= 0.02,
            "{rpm} rpm: max current {i_f} vs {i_t}"
        );
        let (e_t, e_f) = (truth.efficiency_at(w), g.efficiency_at(w));
        assert!(
            (e_f - e_t).abs() <= 0.01,
            "{rpm} rpm: efficiency {e_f} vs {e_t}"
        );
    }
    assert_eq!(g.max_power_w(1500.0 * RAD_PER_RPM), 0.0);
    // The written section is a drop-in [generator] for a vehicle file.
    let text = generator::generator_toml(g, &["test".into()]).unwrap();
    let mut v: toml::Table = raps::params::VEHICLES[0].1.parse().unwrap();
    let sec: toml::Table = text.parse().unwrap();
    v.insert("generator".into(), sec["generator"].clone());
    let veh: raps::vehicle::Vehicle = toml::Value::Table(v).try_into().unwrap();
    raps::params::validate::vehicle(&veh).unwrap();
    assert_eq!(&veh.generator, g);
}

#[test]
fn bench_errors_name_file_line_and_field() {
    let e = generator::parse_bench(
        "b.csv",
        "speed_rpm,current_a,voltage_v,torque_nm\n3000,100,14,1\n",
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.starts_with("b.csv:2: field `torque_nm`") && e.contains("efficiency above 1"),
        "{e}"
    );
    let e = generator::parse_bench(
        "b.csv",
        "speed_rpm,current_a,voltage_v,torque_nm\n3000,100,14,9\n3000,x,14,9\n",
    )
    .unwrap_err()
    .to_string();
    assert!(e.starts_with("b.csv:3: field `current_a`"), "{e}");
    let e = generator::parse_bench("b.csv", "speed_rpm,current_a,voltage_v\n3000,100,14\n")
        .unwrap_err()
        .to_string();
    assert!(e.contains("torque_nm or shaft_power_w"), "{e}");
}

#[test]
fn monotone_cleaning_and_given_breakpoints() {
    // Max current falls at 4000 rpm in these points: cleaned to non-decreasing, with a notice.
    let mut s = String::from("speed_rpm,current_a,voltage_v,shaft_power_w\n");
    for (rpm, imax) in [
        (1000.0, 0.0),
        (3000.0, 100.0),
        (4000.0, 90.0),
        (5000.0, 120.0),
    ] {
        for k in 1..=5 {
            // Each point once: the no-output speed's points differ in their drag.
            let i = imax * k as f64 / 5.0;
            s += &format!(
                "{rpm},{i},14,{}\n",
                (14.0 * i / 0.6).max(40.0 + 2.0 * k as f64)
            );
        }
    }
    let pts = generator::parse_bench("b.csv", &s).unwrap();
    let base = Params::defaults().vehicle.generator;
    let fit = generator::fit_generator(&pts, &base, &GenFitConfig::default()).unwrap();
    let g = &fit.generator;
    assert_eq!(
        g.speed_rpm,
        vec![0.0, 999.0, 1000.0, 3000.0, 4000.0, 5000.0]
    );
    assert!(
        g.max_current_a.windows(2).all(|w| w[1] >= w[0]),
        "{:?}",
        g.max_current_a
    );
    assert!(fit.notices.iter().any(|n| n.contains("non-decreasing")));
    assert!(g.efficiency[3..].iter().all(|e| (e - 0.6).abs() < 1e-9));
    let cfg = GenFitConfig {
        speeds: Some(vec![1000.0, 3500.0, 5000.0]),
        ..GenFitConfig::default()
    };
    let fit = generator::fit_generator(&pts, &base, &cfg).unwrap();
    assert_eq!(fit.breakpoints.len(), 3);
}

#[test]
fn degenerate_bench_data_is_refused_with_the_reason() {
    let base = Params::defaults().vehicle.generator;
    let header = "speed_rpm,current_a,voltage_v,torque_nm\n";
    // One bench point given twice: refused, naming both lines.
    let twice = format!("{header}3000,80,14,5\n3000,80,14,5\n");
    let e = generator::parse_bench("b.csv", &twice)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("b.csv") && e.contains("line 3 repeats the bench point of line 2"),
        "{e}"
    );
    // Distinct points at one speed: no table over speed can come from them.
    let one_speed = format!("{header}3000,40,14,5\n3000,80,14,5\n3000,60,14,5\n");
    let pts = generator::parse_bench("b.csv", &one_speed).unwrap();
    let e = generator::fit_generator(&pts, &base, &GenFitConfig::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("one speed (3000 rpm)"), "{e}");
    // Points with no output anywhere: the fit would never generate; said, not written.
    let none = format!("{header}1000,0,14,5\n3000,0.5,14,5\n5000,1,14,5\n");
    let pts = generator::parse_bench("b.csv", &none).unwrap();
    let e = generator::fit_generator(&pts, &base, &GenFitConfig::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("produces no current at any speed"), "{e}");
}
