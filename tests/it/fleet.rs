//! Fleet manifests: the worked example resolves and streams; every kind of bad manifest gives
//! an error naming file:line:field; the generator catalogue validates.

use raps::cycle::log::Channel;
use raps::fleet::manifest::{Cargo, DaySource};
use raps::fleet::{Fleet, Fuel, GeneratorCatalogue};

fn parse(text: &str) -> Result<Fleet, String> {
    Fleet::parse("m.toml", text, &crate::common::repo("fleets")).map_err(|e| e.to_string())
}

const ONE: &str = "[[vehicle]]\nid = \"a\"\npreset = \"gmc_savana_2500\"\n\n[[vehicle.days]]\nroute = \"udds\"\ndays = 2\n";

#[test]
fn worked_example_resolves_and_streams() {
    let f = Fleet::load(&crate::common::repo("fleets/example.toml")).unwrap();
    assert_eq!(f.vehicles.len(), 6);
    assert_eq!(f.weighted_vehicles(), 1.0 + 1.0 + 1.0 + 12.0 + 4.5 + 3.0);
    assert_eq!(f.economics.fuel_price_per_l[&Fuel::Diesel], 1.62);
    assert_eq!(f.economics.capital_budget_money, Some(60000.0));
    assert_eq!(f.economics.for_fuel(Fuel::Diesel).co2_kg_per_l, 2.69);
    let trucks = f.vehicles.iter().find(|v| v.id == "trucks").unwrap();
    assert_eq!(trucks.fuel, Fuel::Diesel);
    assert_eq!(trucks.generators.len(), 2);
    assert_eq!(f.vehicles[0].generators[1].name, "belt_14v_250a");
    assert_eq!(f.vehicles[2].generators[0].name, "own");
    assert_eq!(f.vehicles[0].vehicle.body.cargo_mass_kg, 350.0);
    let (route_days, files) = f.planned();
    assert_eq!((route_days, files), (3 + 1 + 2 + 2, 3));
    let days: Vec<_> = f.days().collect::<Result<_, _>>().unwrap();
    assert_eq!(days.len(), 2 + 1 + 1 + 3 + 3 + 2);
    // van01: two logged days, cargo by date, measured reefer load and channels.
    assert_eq!(days[0].vehicle_id, "van01");
    assert_eq!(days[0].date.as_deref(), Some("2024-05-06"));
    assert_eq!(days[0].cargo_mass_kg, 350.0);
    assert_eq!(days[1].cargo_mass_kg, 500.0);
    assert!(days[0].measured_service.is_some());
    assert!(
        days[0]
            .channels
            .iter()
            .any(|c| c.channel == Channel::FuelLph)
    );
    assert_eq!(days[0].parked.len(), 1);
    let r = days[0].report.as_ref().unwrap();
    assert_eq!(
        (r.duplicates, r.out_of_order, r.rows_missing_value),
        (2, 2, 2)
    );
    // van02 (GPX) and van03 (GPS CSV with a jump) have grade from elevation.
    assert!(!days[2].cycle.grade.is_empty());
    assert_eq!(days[3].report.as_ref().unwrap().gps_jumps, 1);
    // Route days with per-day cargo; day indices count within a vehicle.
    let pool: Vec<_> = days
        .iter()
        .filter(|d| d.vehicle_id == "city-pool")
        .collect();
    assert_eq!(
        pool.iter().map(|d| d.cargo_mass_kg).collect::<Vec<_>>(),
        vec![300.0, 400.0, 500.0]
    );
    assert_eq!(
        pool.iter().map(|d| d.index).collect::<Vec<_>>(),
        vec![0, 1, 2]
    );
    assert!((pool[0].cycle.distance_km() - 92.0).abs() < 0.5);
    // Synthetic days are deterministic and carry the synthetic grade.
    let t: Vec<_> = days.iter().filter(|d| d.vehicle_id == "trucks").collect();
    assert_eq!(t[0].origin, "synth:regional");
    let again: Vec<_> = f.vehicle_days(5).collect::<Result<_, _>>().unwrap();
    assert_eq!(again[0].cycle, t[0].cycle);
}

#[test]
fn days_stream_lazily_and_errors_do_not_stop_the_stream() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("a_1.csv"), "t_s,speed_mps\n0,0\n100,0\n").unwrap();
    std::fs::write(dir.path().join("a_2.csv"), "t_s,speed_mps\n0,0\n1,fast\n").unwrap();
    // (a_3 is later than a_1: the same times twice would be the same day from two sources)
    std::fs::write(dir.path().join("a_3.csv"), "t_s,speed_mps\n200,0\n300,0\n").unwrap();
    let text = "[[vehicle]]\nid = \"a\"\npreset = \"gmc_savana_2500\"\n[[vehicle.days]]\nlogs = [\"a_*.csv\"]\n";
    let f = Fleet::parse("m.toml", text, dir.path()).unwrap();
    let items: Vec<_> = f.days().collect();
    assert_eq!(items.len(), 3);
    assert!(items[0].is_ok() && items[2].is_ok());
    let e = items[1].as_ref().unwrap_err().to_string();
    assert!(
        e.ends_with("a_2.csv:3: field `speed_mps`: expected a number, found `fast`"),
        "{e}"
    );
    // A thousand vans × twenty days stream one at a time.
    let big = "[[vehicle]]\nid = \"v\"\npreset = \"ford_transit_connect\"\ncount = 1000\n[[vehicle.days]]\nroute = \"nycc\"\ndays = 20\n";
    let mut text = String::new();
    for i in 0..1000 {
        text.push_str(&big.replace("id = \"v\"", &format!("id = \"v{i}\"")));
    }
    let f = Fleet::parse("big.toml", &text, dir.path()).unwrap();
    assert_eq!(f.planned().0, 20_000);
    let mut n = 0;
    let mut km = 0.0;
    for d in f.days() {
        let d = d.unwrap();
        km += d.cycle.distance_km();
        n += 1;
    }
    assert_eq!(n, 20_000);
    assert!((km / n as f64 - 1.9).abs() < 0.1);
}

#[test]
fn manifest_errors_name_file_line_and_field() {
    let cases: &[(&str, &str)] = &[
        (
            &ONE.replace("days = 2", "days = 0"),
            "m.toml:7: field `vehicle[0].days[0].days`: expected a whole number of days",
        ),
        (
            &ONE.replace("gmc_savana_2500", "tesla_semi"),
            "m.toml:3: field `vehicle[0].preset`: unknown preset `tesla_semi`",
        ),
        (
            &ONE.replace("route = \"udds\"\ndays = 2", "logs = [\"nothing/*.csv\"]"),
            "m.toml:6: field `vehicle[0].days[0].logs`: `nothing/*.csv` matches no file",
        ),
        (
            &ONE.replace("route = \"udds\"", "route = \"mars\""),
            "m.toml:6: field `vehicle[0].days[0].route`: unknown route `mars`",
        ),
        (
            &ONE.replace("id = \"a\"", "id = \"a\"\ncount = -3"),
            "m.toml:3: field `vehicle[0].count`: expected a whole number in [1, 1000000]",
        ),
        (
            &ONE.replace("id = \"a\"", "id = \"a\"\ncount = 2\nweight = 1.5"),
            "m.toml:4: field `vehicle[0].weight`: expected either `count` or `weight`",
        ),
        (
            &ONE.replace("id = \"a\"", "id = \"a\"\ngenerators = [\"jet_turbine\"]"),
            "m.toml:3: field `vehicle[0].generators`: unknown generator `jet_turbine`",
        ),
        (
            &ONE.replace("id = \"a\"", "id = \"a\"\ncargo_mass_kg = 90000"),
            "m.toml:3: field `vehicle[0].cargo_mass_kg`: expected a cargo mass in [0, 30000] kg",
        ),
        (
            &ONE.replace("days = 2", "days = 2\ncargo_mass_kg = [100]"),
            "m.toml:8: field `vehicle[0].days[0].cargo_mass_kg`: expected 2 cargo masses",
        ),
        (
            &ONE.replace("days = 2", "days = 2\nseed = 3"),
            "m.toml:8: field `vehicle[0].days[0].seed`: `seed` applies to synth days only",
        ),
        (
            &ONE.replace("id = \"a\"", "id = \"a\"\nservice = \"sauna\""),
            "m.toml:3: field `vehicle[0].service`: unknown service load `sauna`",
        ),
        (
            &format!("{ONE}{ONE}"),
            "m.toml:9: field `vehicle[1].id`: `a` appears twice",
        ),
        (
            &format!("[economics]\nyears = 0\n{ONE}"),
            "m.toml:2: field `economics.years`: expected a number in (0, 50]",
        ),
        (
            &format!("[economics]\nfuel_price_per_l = {{ diesel = -1 }}\n{ONE}"),
            "m.toml:2: field `economics.fuel_price_per_l.diesel`: expected a number in [0, 100]",
        ),
        (
            &format!("[economics]\nfuel_price_per_l = {{ hydrogen = 9 }}\n{ONE}"),
            "m.toml:2: field `economics.fuel_price_per_l.hydrogen`: unknown fuel",
        ),
        (
            &format!("[log]\ngap_s = 1\n{ONE}"),
            "m.toml:2: field `log.gap_s`: expected a number in [2, 86400]",
        ),
        (
            &format!("[log]\ngap_rule = \"teleport\"\n{ONE}"),
            "m.toml:2: field `log.gap_rule`",
        ),
        (
            &ONE.replace("preset", "presett"),
            "m.toml:3: field `vehicle.presett`: unknown field `presett`",
        ),
        (
            &ONE.replace("route = \"udds\"\n", ""),
            "m.toml:5: field `vehicle[0].days[0].logs`: expected exactly one of `logs`, `route` or `synth`",
        ),
        (
            "name = \"x\"\nvehicle = []\n",
            "m.toml: field `vehicle`: expected at least one [[vehicle]]",
        ),
        ("name = \n", "m.toml:1: field `name`"),
    ];
    for (text, want) in cases {
        let e = parse(text).unwrap_err();
        assert!(e.starts_with(want), "\n{text}\nwant: {want}\ngot:  {e}");
    }
    // Log cargo by date must be a date.
    let logs = "[[vehicle]]\nid = \"a\"\npreset = \"gmc_savana_2500\"\n[[vehicle.days]]\nlogs = [\"example/van03_gps.csv\"]\ncargo_mass_kg = { \"May 6\" = 3 }\n";
    let e = parse(logs).unwrap_err();
    assert!(
        e.starts_with(
            "m.toml:6: field `vehicle[0].days[0].cargo_mass_kg`: expected dates as YYYY-MM-DD"
        ),
        "{e}"
    );
    // The good one parses.
    let f = parse(ONE).unwrap();
    assert!(matches!(
        &f.vehicles[0].days[0],
        DaySource::Route {
            days: 2,
            cargo: Cargo::Default,
            ..
        }
    ));
}

#[test]
fn generator_catalogue_loads_and_validates() {
    let c = GeneratorCatalogue::embedded();
    assert!(c.generator.len() >= 8);
    for name in [
        "belt_14v_130a",
        "belt_14v_200a",
        "belt_14v_250a",
        "belt_28v_150a",
        "pto_14v_3kw",
        "pto_28v_6kw",
    ] {
        c.get(name).unwrap();
    }
    let thesis = c.get("thesis_185a").unwrap();
    let savana = raps::params::Params::defaults().vehicle.generator;
    assert_eq!(thesis.generator, savana);
    assert!(
        c.get("nope")
            .unwrap_err()
            .to_string()
            .contains("belt_14v_250a")
    );
    let entry = "[[generator]]\nname = \"g\"\ndrive = \"belt\"\nratio = 3.0\nlink_efficiency = 0.98\nbus_voltage_v = 14.0\nspeed_rpm = [0.0, 1000.0]\nmax_current_a = [0.0, 100.0]\nefficiency = [0.0, 0.6]\nmass_kg = 5.0\nprice_money = 200.0\n";
    GeneratorCatalogue::parse("g.toml", entry).unwrap();
    let e = |t: &str| {
        GeneratorCatalogue::parse("g.toml", t)
            .unwrap_err()
            .to_string()
    };
    assert!(
        e(&entry.replace("mass_kg", "mass_lb")).starts_with("g.toml:"),
        "{}",
        e(&entry.replace("mass_kg", "mass_lb"))
    );
    let bad_eff = e(&entry.replace("[0.0, 0.6]", "[0.0, 1.6]"));
    assert!(
        bad_eff.starts_with(
            "g.toml:9: field `generator[g]`: generator[g].efficiency[1]: expected a number in [0, 1], found 1.6"
        ),
        "{bad_eff}"
    );
    let bad_ratio = e(&entry.replace("ratio = 3.0", "ratio = -3.0"));
    assert!(
        bad_ratio.starts_with("g.toml:4: field `generator[g]`: generator[g].ratio"),
        "{bad_ratio}"
    );
    let extra = e(&entry.replace("mass_kg = 5.0", "mass_kg = 5.0\ncolour = \"red\""));
    assert!(
        extra.starts_with("g.toml:11: field `generator.colour`: unknown field"),
        "{extra}"
    );
    let twice = e(&format!("{entry}{entry}"));
    assert!(twice.contains("`g` appears twice"), "{twice}");
}

#[test]
fn cli_synth_check_and_ingest() {
    let t = tempfile::tempdir().unwrap();
    let out = t.path().join("fleet");
    let raps = |args: &[&str]| {
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_raps"))
            .args(args)
            .output()
            .unwrap();
        (
            o.status.success(),
            String::from_utf8_lossy(&o.stdout).to_string(),
            String::from_utf8_lossy(&o.stderr).to_string(),
        )
    };
    let o = out.display().to_string();
    let (ok, _, err) = raps(&[
        "fleet",
        "synth",
        "--vehicles",
        "2",
        "--days",
        "1",
        "--seed",
        "3",
        "--out",
        &o,
    ]);
    assert!(ok, "{err}");
    let stats = t.path().join("stats.csv").display().to_string();
    let (ok, stdout, err) = raps(&[
        "fleet",
        "check",
        &format!("{o}/fleet.toml"),
        "--stats",
        &stats,
    ]);
    assert!(ok, "{err}");
    assert!(
        stdout.contains("v001") && stdout.contains("v002"),
        "{stdout}"
    );
    assert_eq!(std::fs::read_to_string(&stats).unwrap().lines().count(), 3);
    let ing = t.path().join("ing").display().to_string();
    let (ok, _, err) = raps(&[
        "fleet",
        "ingest",
        &crate::common::repo("fleets/example/van01_telematics.csv")
            .display()
            .to_string(),
        "--out",
        &ing,
    ]);
    assert!(ok, "{err}");
    assert!(err.contains("duplicate timestamps dropped: 2"), "{err}");
    let day = format!("{ing}/van01_telematics_2024-05-06.csv");
    let (ok, stdout, err) = raps(&["simulate", "--cycle", &day]);
    assert!(ok, "{err}");
    assert!(stdout.contains("fuel"), "{stdout}");
    // Refusal of a foreign folder is an error message, not a panic.
    let (ok, _, err) = raps(&[
        "fleet",
        "synth",
        "--out",
        &crate::common::repo("fleets").display().to_string(),
    ]);
    assert!(!ok && err.contains("refusing"), "{err}");
}
