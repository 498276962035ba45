//! `raps calibrate`'s observation kinds (EPA label, idle rate, fuel cards, ECU totals;
//! `calib::observe`, docs/calibration.md "Calibrating a vehicle class to a fleet's fuel
//! cards"): observations made by the model itself from a known truth (the Express 1500
//! perturbed: e 0.41, accessories 1400 W, reefer belt η 0.80) give that truth back, the shipped
//! example file is those observations, and bad entries are refused by file:line:field.

use raps::calib::calibrate;
use raps::calib::fit::FitConfig;
use raps::calib::model::FitParam;
use raps::calib::observe::ObservationSet;
use raps::cycle::{self, DriveCycle, ServiceLoad};
use raps::params::{ParamSources, Params};
use raps::sim::Case;
use raps::vehicle::anchors::{EPA_TEST_LOAD_KG, KM_PER_MI, L_PER_GAL};
use std::path::Path;

/// The truth the example was made from.
const TRUTH: [(&str, f64); 3] = [
    ("vehicle.engine.willans_e", 0.41),
    ("vehicle.engine.accessory_power_w", 1400.0),
    ("vehicle.service_drive.efficiency", 0.80),
];
/// The fuel-card period: days of each cycle.
const DAYS: [(&str, u32); 2] = [("industry_partner", 14), ("general", 6)];
const IDLE_HOURS: f64 = 29.5;

fn sources(set: &[(&str, f64)]) -> ParamSources {
    ParamSources {
        vehicle: Some("chevrolet_express_1500".into()),
        set: set.iter().map(|(p, v)| format!("{p}={v}")).collect(),
        ..Default::default()
    }
}

fn conventional_l(p: &Params, c: DriveCycle, service: ServiceLoad) -> f64 {
    Case::new(p.clone(), c, service)
        .unwrap()
        .conventional
        .fuel_l
}

/// The label (mpg) whose unadjusted value is `l_per_100km` (EPA's formula run forward).
fn label(l_per_100km: f64, a: f64, b: f64) -> f64 {
    let mpg = 100.0 * L_PER_GAL / (KM_PER_MI * l_per_100km);
    1.0 / (b + a / mpg)
}

/// What the truth's vans measure: city and highway labels, the ECU idle fuel over
/// [`IDLE_HOURS`] with the reefer on, and the fuel cards' litres over [`DAYS`].
fn measured() -> (f64, f64, f64, f64) {
    let p = Params::load(&sources(&TRUTH)).unwrap();
    let mut epa = p.clone();
    epa.vehicle.body.cargo_mass_kg = EPA_TEST_LOAD_KG;
    let none = || ServiceLoad::load("none").unwrap();
    let per_100 = |name: &str| {
        let c = cycle::load(name).unwrap();
        let km = c.distance_km();
        100.0 * conventional_l(&epa, c, none()) / km
    };
    let city = label(per_100("udds"), 1.1805, 0.003259);
    let highway = label(per_100("hwfet"), 1.3466, 0.001376);
    let idle_lph = conventional_l(&p, DriveCycle::idle(3600), ServiceLoad::default_reefer());
    let cards: f64 = DAYS
        .iter()
        .map(|(c, n)| {
            *n as f64 * conventional_l(&p, cycle::load(c).unwrap(), ServiceLoad::default_reefer())
        })
        .sum();
    (city, highway, idle_lph * IDLE_HOURS, cards)
}

fn example() -> std::path::PathBuf {
    crate::common::repo("examples/calibration/fleet_fuel_cards.toml")
}

/// The observations of the shipped example, as numbers (label, ECU idle fuel, fuel cards).
fn shipped() -> toml::Table {
    std::fs::read_to_string(example()).unwrap().parse().unwrap()
}

#[test]
fn the_shipped_example_is_the_truth_measured() {
    let (city, highway, idle_fuel, cards) = measured();
    let t = shipped();
    let obs = t["observation"].as_array().unwrap();
    let get = |kind: &str, key: &str| {
        obs.iter()
            .find(|o| o["kind"].as_str() == Some(kind))
            .and_then(|o| o[key].as_float())
            .unwrap()
    };
    for (what, model, file, digits) in [
        ("city label", city, get("epa_label", "city_mpg"), 0.01),
        (
            "highway label",
            highway,
            get("epa_label", "highway_mpg"),
            0.01,
        ),
        ("ECU idle fuel", idle_fuel, get("ecu", "idle_fuel_l"), 0.01),
        ("fuel cards", cards, get("fuel_card", "litres"), 0.1),
    ] {
        assert!(
            (model - file).abs() <= digits,
            "{what}: the model gives {model}, the example says {file}: regenerate the example \
             (docs/calibration.md)"
        );
    }
}

#[test]
fn fuel_cards_ecu_and_label_give_the_truth_back() {
    let src = sources(&[]);
    let base = Params::load(&src).unwrap();
    let obs =
        ObservationSet::load(&example(), &ServiceLoad::default_reefer(), &base.banks).unwrap();
    // epa_label gives two, ecu one (no total), fuel_card one.
    assert_eq!(obs.observations.len(), 4);
    let fit: Vec<FitParam> = [
        "vehicle.engine.willans_e=0.30..0.48",
        "vehicle.engine.accessory_power_w=0..3000",
        "vehicle.service_drive.efficiency=0.5..1",
    ]
    .iter()
    .map(|s| FitParam::parse(s).unwrap())
    .collect();
    let mut ev = crate::common::cpu(Some(2));
    let cal = calibrate(&src, &fit, &obs, &FitConfig::default(), &mut ev, &mut ()).unwrap();
    for (p, (path, truth)) in cal.params.iter().zip(TRUTH) {
        assert_eq!(p.path, path);
        let rel = (p.value - truth).abs() / truth;
        // The example rounds labels to 0.01 mpg and litres to 0.01 L: recovered within 2 %.
        assert!(rel < 0.02, "{path}: fitted {} vs truth {truth}", p.value);
    }
}

/// A period of days sums its days: fuel cards over 2 × udds are twice one udds day.
#[test]
fn a_period_sums_its_days() {
    let base = Params::load(&sources(&[])).unwrap();
    let one = conventional_l(
        &base,
        cycle::load("udds").unwrap(),
        ServiceLoad::default_reefer(),
    );
    let text = format!(
        "[[observation]]\nkind = \"fuel_card\"\nlabel = \"cards\"\nlitres = {}\n\
         days = [{{ cycle = \"udds\", count = 2 }}, {{ cycle = \"hwfet\", count = 3 }}]\nsigma = 1.0\n",
        2.0 * one
    );
    let obs = ObservationSet::parse(
        "cards.toml",
        &text,
        Path::new("."),
        &ServiceLoad::default_reefer(),
        &base.banks,
    )
    .unwrap();
    let o = &obs.observations[0];
    assert_eq!(o.terms.len(), 2);
    assert_eq!(
        o.terms.iter().map(|t| t.1).collect::<Vec<_>>(),
        vec![2.0, 3.0]
    );
    assert!(
        o.input_label.contains("2 × udds + 3 × hwfet"),
        "{}",
        o.input_label
    );
}

#[test]
fn bad_entries_name_file_line_and_field() {
    let base = Params::defaults();
    let bad = |body: &str| {
        let text = format!("# fleet data\n[[observation]]\nlabel = \"x\"\nsigma = 1.0\n{body}");
        ObservationSet::parse(
            "obs.toml",
            &text,
            Path::new("."),
            &ServiceLoad::default_reefer(),
            &base.banks,
        )
        .unwrap_err()
        .to_string()
    };
    for (body, want) in [
        (
            "kind = \"tachograph\"\n",
            "obs.toml:5: field `observation.kind`",
        ),
        (
            "kind = \"epa_label\"\ncity_mpg = 15.0\n",
            "needs `highway_mpg`",
        ),
        (
            "kind = \"epa_label\"\ncity_mpg = 15.0\nhighway_mpg = 19.0\nservice = \"reefer_1100w\"\n",
            "obs.toml:8: field `observation.service`",
        ),
        (
            "kind = \"epa_label\"\ncity_mpg = -15.0\nhighway_mpg = 19.0\n",
            "obs.toml:6: field `observation.city_mpg`",
        ),
        (
            "kind = \"idle_rate\"\nl_per_h = 0\n",
            "obs.toml:6: field `observation.l_per_h`",
        ),
        (
            "kind = \"idle_rate\"\nl_per_h = 2.0\nidle_s = 60\n",
            "`observation.idle_s`",
        ),
        (
            "kind = \"fuel_card\"\nlitres = 400.0\ndays = [{ cycle = \"udds\", count = 0 }]\n",
            "obs.toml:7: field `observation.days`",
        ),
        (
            "kind = \"fuel_card\"\nlitres = 400.0\ndays = [{ cycle = \"no_such_cycle\", count = 3 }]\n",
            "`observation.days`",
        ),
        (
            "kind = \"fuel_card\"\nlitres = 400.0\ndays = []\n",
            "at least one",
        ),
        (
            "kind = \"ecu\"\nidle_fuel_l = 60.0\nidle_hours = 30.0\ntotal_fuel_l = 400.0\n",
            "total_fuel_l, days and total_sigma",
        ),
        (
            "kind = \"ecu\"\nidle_fuel_l = 60.0\nidle_hours = 0.0\n",
            "obs.toml:7: field `observation.idle_hours`",
        ),
        ("value = 2.0\nidle_s = 60\n", "expected a quantity"),
    ] {
        let e = bad(body);
        assert!(e.contains(want), "{body:?}: {e}");
    }
}

#[test]
fn logs_an_observation_names_are_read_with_the_log_options() {
    let base = Params::defaults();
    let dir = tempfile::tempdir().unwrap();
    // A vendor export with German headers: seconds, km/h, and a driver column raps ignores.
    let mut log = String::from("Zeit,Geschw,Fahrer\n");
    for k in 0..900 {
        let v = if (k / 150) % 2 == 0 { 0.0 } else { 36.0 };
        log.push_str(&format!("{k},{v},A\n"));
    }
    std::fs::write(dir.path().join("day.csv"), log).unwrap();
    let text = "[[observation]]\nlabel = \"day\"\nquantity = \"fuel_l\"\ncycle = \"day.csv\"\nvalue = 1.0\nsigma = 0.1\n";
    let parse = |opts: &raps::cycle::LogOptions| {
        ObservationSet::parse_with(
            "obs.toml",
            text,
            dir.path(),
            &ServiceLoad::default_reefer(),
            &base.banks,
            opts,
        )
    };
    // With the defaults the reader cannot find the time and speed columns, and says where.
    let e = parse(&Default::default()).unwrap_err().to_string();
    assert!(
        e.contains("obs.toml:4") && e.contains("observation.cycle"),
        "{e}"
    );
    let opts: raps::cycle::LogOptions = toml::from_str(
        "min_day_s = 1\n[columns]\ntime = \"Zeit\"\nspeed = \"Geschw\"\n[units]\ntime = \"s\"\nspeed = \"km/h\"",
    )
    .unwrap();
    let set = parse(&opts).unwrap();
    let c = &set.inputs[set.observations[0].input].cycle;
    // Three driving stretches of 150 s at 10 m/s.
    assert!(
        (c.distance_km() - 4.5).abs() < 0.05,
        "{} km",
        c.distance_km()
    );
    // --cycle reads the same file the same way with the same options.
    let path = dir.path().join("day.csv");
    let direct = cycle::load_with(path.to_str().unwrap(), &opts).unwrap();
    assert_eq!(direct.speed_mps, c.speed_mps);
    assert!(
        set.notices.iter().any(
            |n| n.starts_with("obs.toml:4: observation.cycle day.csv:") && n.contains("Fahrer")
        ),
        "{:?}",
        set.notices
    );
}
