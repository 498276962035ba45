//! Logs as vendors export them: headers with units and vendor profiles, engine state from
//! ignition/RPM channels, throttled logging at a standstill, parked stretches cut the same
//! way everywhere, `--cycle` taking logs, and outputs that never overwrite inputs. The
//! synthetic exports (`raps::fleet::synth_export`) carry their truth by construction.

use raps::cycle::log::{self, Channel, LogOptions, Profile};
use raps::cycle::{self, stats};
use raps::fleet::synth::{self, SynthClass};
use raps::fleet::synth_export::{self, ExportOptions, Truth};
use std::path::Path;
use std::process::Command;

/// 2024-03-04T13:00:00Z.
const EPOCH: f64 = 1_709_557_200.0;

fn geotab_day(seed: u64) -> (String, Truth) {
    let d = synth::day(SynthClass::Suburban, seed, 0, 0);
    synth_export::geotab_csv(&d, EPOCH, &ExportOptions::default())
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-9)
}

/// Checks one cleaned day against its truth; returns a line for the record.
fn against_truth(l: &log::Log, t: &Truth, dist_tol: f64, idle_tol: f64, what: &str) -> String {
    assert_eq!(l.days.len(), 1, "{what}: {:?}", l.report.summary());
    let d = &l.days[0];
    let s = stats::of_day(d);
    let line = format!(
        "{what}: distance {:.2} km (truth {:.2}, {:+.2} %), stops {} (truth {}, ≥20 s {}), parked {:.0} s (truth {:.0}), idle {:.0} s (truth {:.0})",
        s.distance_km,
        t.distance_km,
        100.0 * (s.distance_km - t.distance_km) / t.distance_km,
        s.stops,
        t.stops,
        t.stops_20s,
        s.parked_s,
        t.parked_s,
        s.stopped_s,
        t.idle_s
    );
    assert!(rel(s.distance_km, t.distance_km) < dist_tol, "{line}");
    assert!((s.parked_s - t.parked_s).abs() <= 2.0, "{line}");
    assert!(rel(s.stopped_s, t.idle_s) < idle_tol, "{line}");
    line
}

#[test]
fn geotab_style_csv_gives_the_truth() {
    for seed in [1, 2, 3] {
        let (text, t) = geotab_day(seed);
        assert!(
            t.parked_s > 0.0 && t.stops > 5,
            "a day with parking and stops"
        );
        let l = log::parse_csv("geotab.csv", &text, &LogOptions::default()).unwrap();
        let line = against_truth(&l, &t, 0.03, 0.03, "geotab csv");
        let s = stats::of_day(&l.days[0]);
        assert_eq!(s.stops, t.stops, "{line}");
        let r = &l.report;
        assert!(
            r.speed_source.contains("Speed (km/h)"),
            "{}",
            r.speed_source
        );
        assert_eq!(r.engine_source, "ignition");
        assert!(r.ignored_columns.is_empty(), "{:?}", r.ignored_columns);
        assert!(r.gaps_idle > 0, "throttled standstill logging is idling");
        assert_eq!(
            l.days[0].channel(Channel::Ignition).map(|c| c.values.len()),
            Some(l.days[0].cycle.speed_mps.len())
        );
        eprintln!("{line}");
    }
}

#[test]
fn noisy_phone_gpx_gives_the_truth() {
    for (seed, class) in [
        (1, SynthClass::Suburban),
        (2, SynthClass::Urban),
        (3, SynthClass::Regional),
    ] {
        let d = synth::day(class, seed, 0, 0);
        let (gpx, t) = synth_export::phone_gpx(&d, EPOCH, &ExportOptions::default());
        let l = log::gpx::parse("phone.gpx", &gpx, &LogOptions::default()).unwrap();
        let line = against_truth(&l, &t, 0.05, 0.08, "noisy gpx");
        let s = stats::of_day(&l.days[0]);
        let lo = t.stops_20s;
        assert!(
            s.stops >= lo && s.stops <= t.stops,
            "stops of at least 20 s are found, none invented: {line}"
        );
        eprintln!("{line}");
    }
}

#[test]
fn vendor_profiles_read_bare_headers_and_auto_refuses_them() {
    let (text, t) = geotab_day(4);
    let bare = text.replacen("Speed (km/h),Ignition", "Speed,IsIgnitionOn", 1);
    let e = log::parse_csv("g.csv", &bare, &LogOptions::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("g.csv:1: field `Speed`: ambiguous unit") && e.contains("log.profile"),
        "{e}"
    );
    let geotab = LogOptions {
        profile: Profile::Geotab,
        ..LogOptions::default()
    };
    let l = log::parse_csv("g.csv", &bare, &geotab).unwrap();
    against_truth(&l, &t, 0.03, 0.03, "geotab profile");
    assert!(
        l.report
            .notices
            .iter()
            .any(|n| n.contains("geotab profile"))
    );
    // Samsara: a bare speed is mph, so the same numbers read as mph are 1.609 times longer.
    let samsara = LogOptions {
        profile: Profile::Samsara,
        ..LogOptions::default()
    };
    let l = log::parse_csv("s.csv", &bare, &samsara).unwrap();
    let km = stats::of_day(&l.days[0]).distance_km;
    assert!(rel(km, t.distance_km * 1.609_344) < 0.03, "{km}");
    // Options from TOML, as `--options` and `[log]` give them.
    let o: LogOptions = toml::from_str("profile = \"geotab\"").unwrap();
    assert_eq!(o.profile, Profile::Geotab);
    assert!(toml::from_str::<LogOptions>("profile = \"tomtom\"").is_err());
}

/// Defaults, but days as short as 1 s.
fn short() -> LogOptions {
    LogOptions {
        min_day_s: 1.0,
        ..LogOptions::default()
    }
}

fn csv(header: &str, rows: &[&str]) -> String {
    let mut s = format!("{header}\n");
    for r in rows {
        s.push_str(r);
        s.push('\n');
    }
    s
}

#[test]
fn headers_with_units_in_every_spelling() {
    let one = |header: &str, scale: f64| {
        let rows: Vec<String> = (0..10)
            .map(|k| format!("2024-05-01T08:00:0{k}Z,{}", 10.0 * scale))
            .collect();
        let rows: Vec<&str> = rows.iter().map(String::as_str).collect();
        let l = log::parse_csv(
            "t.csv",
            &csv(&format!("DateTime,{header}"), &rows),
            &short(),
        )
        .unwrap_or_else(|e| panic!("{header}: {e}"));
        let v = l.days[0].cycle.speed_mps[5];
        assert!((v - 10.0).abs() < 1e-9, "{header}: {v}");
    };
    one("Speed (km/h)", 3.6);
    one("speed [mph]", 1.0 / 0.44704);
    one("Vehicle Speed km/h", 3.6);
    one("speedMilesPerHour", 1.0 / 0.44704);
    one("SPEED_MPS", 1.0);
    one("Wheel-Based Vehicle Speed (km/h)", 3.6);
    one("GPS Speed [kn]", 3600.0 / 1852.0);
    // A measured speed beats a GPS speed, which is named as not used.
    let rows: Vec<String> = (0..10)
        .map(|k| format!("2024-05-01T08:00:0{k}Z,36,50,43.45,-80.49,Bob"))
        .collect();
    let rows: Vec<&str> = rows.iter().map(String::as_str).collect();
    let text = csv(
        "DateTime,Vehicle Speed (km/h),GPS Speed (km/h),Latitude,Longitude,Driver",
        &rows,
    );
    let l = log::parse_csv("t.csv", &text, &short()).unwrap();
    assert!((l.days[0].cycle.speed_mps[5] - 10.0).abs() < 1e-9);
    assert_eq!(
        l.report.ignored_columns,
        ["GPS Speed (km/h)", "Driver"],
        "header order"
    );
    let said = l.report.summary().join("\n");
    assert!(
        said.contains("column `GPS Speed (km/h)` not used: `Vehicle Speed (km/h)` gives speed"),
        "{said}"
    );
    assert!(said.contains("column `Driver` not used"), "{said}");
    // Two columns of one rank are ambiguous, and the error lists both.
    let text = csv(
        "time,speed_kmh,lat,Latitude,lon",
        &[
            "2024-05-01T08:00:00,1,43,43,-80",
            "2024-05-01T08:00:01,1,43,43,-80",
        ],
    );
    let e = log::parse_csv("t.csv", &text, &short())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("ambiguous columns: `lat` and `Latitude` both give lat"),
        "{e}"
    );
    // Explicit mapping, with its unit; a mapped name that is not there is named.
    let rows: Vec<String> = (0..10).map(|k| format!("{k},36")).collect();
    let rows: Vec<&str> = rows.iter().map(String::as_str).collect();
    let text = csv("Zeit,Geschw", &rows);
    let o: LogOptions = toml::from_str(
        "min_day_s = 1\n[columns]\ntime = \"Zeit\"\nspeed = \"Geschw\"\n[units]\ntime = \"s\"\nspeed = \"km/h\"",
    )
    .unwrap();
    let l = log::parse_csv("t.csv", &text, &o).unwrap();
    assert!((l.days[0].cycle.speed_mps[5] - 10.0).abs() < 1e-9);
    let mut o2 = o.clone();
    o2.columns.insert("speed".into(), "Tempo".into());
    let e = log::parse_csv("t.csv", &text, &o2).unwrap_err().to_string();
    assert!(
        e.contains("log.columns.speed") && e.contains("no column `Tempo`"),
        "{e}"
    );
}

/// Rows at 1 Hz: `(speed km/h, ignition)` from 08:00:00Z.
fn ign_rows(spec: &[(usize, f64, &str)]) -> String {
    let mut s = String::from("DateTime,Speed (km/h),Ignition\n");
    let mut t = 0usize;
    for &(n, v, ign) in spec {
        for _ in 0..n {
            s.push_str(&format!(
                "{},{v},{ign}\n",
                log::utc_string(1_714_550_400.0 + t as f64)
            ));
            t += 1;
        }
    }
    s
}

#[test]
fn ignition_off_rows_are_parked_and_throttled_standstill_is_idle() {
    // Off rows logged every second for 100 s: parked, cut, not idled.
    let text = ign_rows(&[
        (20, 30.0, "On"),
        (30, 0.0, "On"),
        (100, 0.0, "Off"),
        (10, 0.0, "On"),
        (20, 30.0, "On"),
    ]);
    let l = log::parse_csv("t.csv", &text, &short()).unwrap();
    let d = &l.days[0];
    assert_eq!(d.parked, vec![(50, 150)]);
    let s = stats::of_day(d);
    assert_eq!(s.parked_s, 100.0);
    assert_eq!(s.duration_s, 79.0, "180 samples less 100 parked, 79 steps");
    let cut = d.driven_cycle();
    assert_eq!(cut.speed_mps.len(), 80);
    assert!(cut.notices[0].contains("100 s parked"), "{:?}", cut.notices);
    // An off row at speed is a faulty signal, not parking.
    let text = ign_rows(&[(20, 30.0, "Off"), (20, 30.0, "On")]);
    let l = log::parse_csv("t.csv", &text, &short()).unwrap();
    assert!(l.days[0].parked.is_empty());
    assert_eq!(l.report.engine_off_moving, 20);
    // RPM decides when there is no ignition column.
    let mut text = String::from("timestamp_s,speed_mps,Engine RPM\n");
    for k in 0..300 {
        let (v, rpm) = match k {
            0..50 => (8.0, 1500.0),
            50..100 => (0.0, 700.0),
            100..250 => (0.0, 0.0),
            _ => (8.0, 1500.0),
        };
        text.push_str(&format!("{},{v},{rpm}\n", 1_714_550_400 + k));
    }
    let l = log::parse_csv("t.csv", &text, &short()).unwrap();
    assert_eq!(l.report.engine_source, "engine_rpm");
    assert_eq!(l.days[0].parked, vec![(100, 250)]);
}

#[test]
fn gaps_are_judged_by_engine_movement_and_logging_pattern() {
    // No engine channel. A device that logs every 90 s at a standstill: idle, not parked.
    let mut text = String::from("timestamp_s,speed_mps\n");
    let mut t = 1_714_550_400i64;
    let push = |t: i64, v: f64, text: &mut String| text.push_str(&format!("{t},{v}\n"));
    for _ in 0..30 {
        push(t, 8.0, &mut text);
        t += 1;
    }
    push(t, 0.0, &mut text);
    for _ in 0..8 {
        t += 90;
        push(t, 0.0, &mut text);
    }
    for _ in 0..30 {
        t += 1;
        push(t, 8.0, &mut text);
    }
    // Then one long silent stop: parked.
    push(t + 1, 0.0, &mut text);
    t += 1801;
    push(t, 0.0, &mut text);
    for _ in 0..30 {
        t += 1;
        push(t, 8.0, &mut text);
    }
    let l = log::parse_csv("t.csv", &text, &short()).unwrap();
    let r = &l.report;
    assert_eq!(r.gaps_idle, 8, "{:?}", r.summary());
    assert_eq!(r.gaps_parked, 1, "{:?}", r.summary());
    assert!(
        (r.standstill_logging_s - 112.5).abs() < 1e-9,
        "{}",
        r.standstill_logging_s
    );
    assert_eq!(l.days[0].parked_s(), 1799.0);
    // Stated instead of detected: a shorter standstill interval makes the 90 s gaps parked.
    let o = LogOptions {
        standstill_logging_s: 30.0,
        ..short()
    };
    let l = log::parse_csv("t.csv", &text, &o).unwrap();
    assert_eq!(l.report.gaps_parked, 9);
    // A gap across which the position moved was driven.
    let text = "timestamp_s,lat,lon\n0,43.45,-80.49\n1,43.45001,-80.49\n2,43.45002,-80.49\n600,43.47,-80.49\n601,43.47001,-80.49\n602,43.47002,-80.49\n"
        .lines()
        .enumerate()
        .map(|(i, l)| {
            if i == 0 {
                l.to_string()
            } else {
                let (t, rest) = l.split_once(',').unwrap();
                format!("{},{rest}", 1_714_550_400 + t.parse::<i64>().unwrap())
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    let l = log::parse_csv("t.csv", &text, &short()).unwrap();
    assert_eq!(l.report.gaps_driven, 1);
    assert!(l.days[0].parked.is_empty());
    assert!(stats::of_day(&l.days[0]).distance_km > 2.2);
}

#[test]
fn fuel_channels_and_gpx_speed_are_kept() {
    let text = csv(
        "Time (s),Vehicle Speed (km/h),Engine Fuel Rate (L/h),Engine Total Fuel Used (L),Engine Total Idle Fuel Used (L)",
        &[
            "1714550400,0,1.2,1000.0,200.0",
            "1714550401,10,3.0,1000.001,200.0",
            "1714550402,20,9.0,1000.003,200.0",
        ],
    );
    let l = log::parse_csv(
        "t.csv",
        &text,
        &LogOptions {
            min_day_s: 1.0,
            ..LogOptions::default()
        },
    )
    .unwrap();
    let d = &l.days[0];
    assert_eq!(
        d.channel(Channel::FuelLph).unwrap().values,
        vec![1.2, 3.0, 9.0]
    );
    assert_eq!(d.channel(Channel::TotalFuelL).unwrap().values[2], 1000.003);
    assert_eq!(d.channel(Channel::IdleFuelL).unwrap().values[0], 200.0);
    let gpx = "<gpx><trk><trkseg>\
        <trkpt lat=\"43.45\" lon=\"-80.49\"><time>2024-05-01T08:00:00Z</time><extensions><gpxtpx:TrackPointExtension><gpxtpx:speed>0</gpxtpx:speed></gpxtpx:TrackPointExtension></extensions></trkpt>\
        <trkpt lat=\"43.45\" lon=\"-80.49\"><time>2024-05-01T08:00:01Z</time><extensions><gpxtpx:TrackPointExtension><gpxtpx:speed>5</gpxtpx:speed></gpxtpx:TrackPointExtension></extensions></trkpt>\
        <trkpt lat=\"43.45\" lon=\"-80.49\"><time>2024-05-01T08:00:02Z</time><speed>7</speed></trkpt>\
        </trkseg></trk></gpx>"
        .replace("gpxtpx:", "");
    let o = LogOptions {
        min_day_s: 1.0,
        ..LogOptions::default()
    };
    let l = log::gpx::parse("t.gpx", &gpx, &o).unwrap();
    assert_eq!(l.days[0].cycle.speed_mps, vec![0.0, 5.0, 7.0]);
    assert!(l.report.speed_source.contains("trkpt speed"));
}

fn raps(args: &[&str]) -> (bool, String, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_raps"))
        .args(args)
        .output()
        .unwrap();
    (
        o.status.success(),
        String::from_utf8_lossy(&o.stdout).into(),
        String::from_utf8_lossy(&o.stderr).into(),
    )
}

/// The conventional van's fuel from `simulate` output.
fn fuel(stdout: &str) -> String {
    stdout
        .lines()
        .find(|l| l.starts_with("fuel [L/day]"))
        .unwrap_or_else(|| panic!("{stdout}"))
        .split_whitespace()
        .nth(2)
        .unwrap()
        .to_string()
}

#[test]
fn ingest_simulate_and_fleet_agree_on_a_logged_day() {
    let dir = tempfile::tempdir().unwrap();
    let (text, _) = geotab_day(5);
    let log_path = dir.path().join("van1.csv");
    std::fs::write(&log_path, &text).unwrap();
    // The library: --cycle, the fleet's prepared day and ingest's trace are one cycle.
    let from_cycle = cycle::load(log_path.to_str().unwrap()).unwrap();
    let l = log::load(&log_path, &LogOptions::default()).unwrap();
    assert_eq!(from_cycle.speed_mps, l.days[0].driven_cycle().speed_mps);
    let manifest = dir.path().join("fleet.toml");
    std::fs::write(
        &manifest,
        "[[vehicle]]\nid = \"v1\"\npreset = \"ford_transit_250\"\n[[vehicle.days]]\nlogs = [\"van1.csv\"]\n",
    )
    .unwrap();
    let fleet = raps::fleet::Fleet::load(&manifest).unwrap();
    let day = fleet.days().next().unwrap().unwrap();
    let prepared = raps::fleet::cases::prepare(&fleet, day);
    assert_eq!(prepared.cycle.speed_mps, from_cycle.speed_mps);
    // The CLI: simulate on the log and on ingest's day file give the same fuel.
    let out = dir.path().join("ing");
    let (ok, _, err) = raps(&[
        "fleet",
        "ingest",
        log_path.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    assert!(err.contains("parked stretches cut"), "{err}");
    let day_file = out.join(format!("{}.csv", l.days[0].cycle.name));
    let (ok, a, err) = raps(&["simulate", "--cycle", log_path.to_str().unwrap()]);
    assert!(ok, "{err}");
    assert!(err.contains("s parked with the engine off"), "{err}");
    let (ok, b, err) = raps(&["simulate", "--cycle", day_file.to_str().unwrap()]);
    assert!(ok, "{err}");
    assert_eq!(fuel(&a), fuel(&b));
    // stats.csv speaks of the engine-on day, as the fleet report does.
    let st = std::fs::read_to_string(out.join("stats.csv")).unwrap();
    let s = stats::of_day(&l.days[0]);
    assert!(st.contains(&format!(",{:?},", s.parked_s)), "{st}");
    assert!(!st.contains(",-0,") && !st.contains(",-0.0,"), "{st}");
    assert_eq!(s.duration_s, prepared.info.duration_s);
    assert_eq!(s.stopped_s, prepared.info.stopped_s);
}

#[test]
fn cycle_takes_gpx_and_refuses_a_multi_day_log_naming_ingest() {
    let dir = tempfile::tempdir().unwrap();
    let d = synth::day(SynthClass::Urban, 6, 0, 0);
    let (gpx, _) = synth_export::phone_gpx(&d, EPOCH, &ExportOptions::default());
    let p = dir.path().join("day.gpx");
    std::fs::write(&p, gpx).unwrap();
    let (ok, stdout, err) = raps(&["simulate", "--cycle", p.to_str().unwrap()]);
    assert!(ok, "{err}");
    assert!(stdout.contains("fuel"), "{stdout}");
    let two = "timestamp,speed_kmh\n2024-05-01T08:00:00,0\n2024-05-01T09:00:00,0\n2024-05-02T08:00:00,0\n2024-05-02T09:00:00,0\n";
    let p = dir.path().join("two.csv");
    std::fs::write(&p, two).unwrap();
    let (ok, _, err) = raps(&["simulate", "--cycle", p.to_str().unwrap()]);
    assert!(!ok);
    assert!(
        err.contains("found 2 days (2024-05-01, 2024-05-02)") && err.contains("raps fleet ingest"),
        "{err}"
    );
}

#[test]
fn outputs_never_overwrite_inputs_or_user_files() {
    let dir = tempfile::tempdir().unwrap();
    let (text, _) = geotab_day(7);
    let logs = dir.path().join("logs");
    std::fs::create_dir(&logs).unwrap();
    let log_path = logs.join("van1.csv");
    std::fs::write(&log_path, &text).unwrap();
    let lp = log_path.to_str().unwrap();
    // The log's own folder, and a user's folder.
    let (ok, _, err) = raps(&["fleet", "ingest", lp, "--out", logs.to_str().unwrap()]);
    assert!(!ok && err.contains("the input"), "{err}");
    let user = dir.path().join("mine");
    std::fs::create_dir(&user).unwrap();
    std::fs::write(user.join("stats.csv"), "my numbers").unwrap();
    let (ok, _, err) = raps(&["fleet", "ingest", lp, "--out", user.to_str().unwrap()]);
    assert!(!ok && err.contains("raps did not write"), "{err}");
    assert_eq!(
        std::fs::read_to_string(user.join("stats.csv")).unwrap(),
        "my numbers"
    );
    // Its own output may be replaced.
    let out = dir.path().join("ing");
    for _ in 0..2 {
        let (ok, _, err) = raps(&["fleet", "ingest", lp, "--out", out.to_str().unwrap()]);
        assert!(ok, "{err}");
    }
    assert!(out.join(".raps-report").is_file());
    // fleet check --stats / --reports: never the manifest, a log or a user's file.
    let manifest = dir.path().join("fleet.toml");
    let m = "[[vehicle]]\nid = \"v1\"\npreset = \"ford_transit_250\"\n[[vehicle.days]]\nlogs = [\"logs/van1.csv\"]\n";
    std::fs::write(&manifest, m).unwrap();
    let mp = manifest.to_str().unwrap();
    for target in [mp, lp] {
        let (ok, _, err) = raps(&["fleet", "check", mp, "--stats", target]);
        assert!(!ok && err.contains("the input"), "{err}");
        let (ok, _, err) = raps(&["fleet", "check", mp, "--reports", target]);
        assert!(!ok && err.contains("the input"), "{err}");
    }
    assert_eq!(std::fs::read_to_string(&manifest).unwrap(), m);
    let notes = dir.path().join("notes.csv");
    std::fs::write(&notes, "mine").unwrap();
    let (ok, _, err) = raps(&["fleet", "check", mp, "--stats", notes.to_str().unwrap()]);
    assert!(!ok && err.contains("raps did not write"), "{err}");
    let st = dir.path().join("stats.csv");
    let rp = dir.path().join("reports.json");
    for _ in 0..2 {
        let (ok, _, err) = raps(&[
            "fleet",
            "check",
            mp,
            "--stats",
            st.to_str().unwrap(),
            "--reports",
            rp.to_str().unwrap(),
        ]);
        assert!(ok, "{err}");
    }
    assert!(Path::new(&st).is_file() && Path::new(&rp).is_file());
}

#[test]
fn implausible_days_are_said() {
    // Three hours at a steady 10 m/s: no stop; an odometer that advanced half as far.
    let mut text = String::from("timestamp_s,speed_mps,odometer (km)\n");
    for k in 0..10_800 {
        text.push_str(&format!(
            "{},10,{}\n",
            1_714_550_400 + k,
            1000.0 + k as f64 * 0.005
        ));
    }
    let l = log::parse_csv("t.csv", &text, &LogOptions::default()).unwrap();
    let said = l.report.summary().join("\n");
    assert!(said.contains("no stop in 3.0 h"), "{said}");
    assert!(
        said.contains("108.0 km logged but the odometer advanced 54.0 km"),
        "{said}"
    );
    // A real delivery day says neither.
    let (text, _) = geotab_day(9);
    let l = log::parse_csv("g.csv", &text, &LogOptions::default()).unwrap();
    assert!(
        !l.report.summary().join("\n").contains("day 2024"),
        "{:?}",
        l.report.notices
    );
}

#[test]
fn log_options_and_a_logged_service_load_on_the_commands() {
    let dir = tempfile::tempdir().unwrap();
    // A Geotab export with bare headers, a logged reefer power, and an evening shift that
    // crosses midnight UTC (20:00Z on): one day in Los Angeles, two in UTC.
    let d = synth::day(SynthClass::Urban, 11, 0, 0);
    let (text, _) = synth_export::geotab_csv(&d, EPOCH + 7.0 * 3600.0, &ExportOptions::default());
    let mut g = String::new();
    for (i, line) in text.lines().enumerate() {
        if i == 0 {
            g.push_str(&line.replace("Speed (km/h)", "Speed"));
            g.push_str(",Reefer Power (kW),Fuel Rate (L/h)\n");
        } else {
            g.push_str(line);
            g.push_str(",2.5,1.5\n");
        }
    }
    let p = dir.path().join("evening.csv");
    std::fs::write(&p, &g).unwrap();
    let lp = p.to_str().unwrap();
    let (ok, _, err) = raps(&["simulate", "--cycle", lp]);
    assert!(!ok && err.contains("log.profile"), "{err}");
    let (ok, _, err) = raps(&[
        "simulate",
        "--cycle",
        lp,
        "--log-options",
        "profile = \"geotab\"",
    ]);
    assert!(!ok && err.contains("found 2 days"), "{err}");
    let opts = dir.path().join("log.toml");
    std::fs::write(
        &opts,
        "profile = \"geotab\"\ntime_zone = \"America/Los_Angeles\"\n",
    )
    .unwrap();
    let inline = "profile = \"geotab\"; time_zone = \"America/Los_Angeles\"";
    let (ok, a, err) = raps(&[
        "simulate",
        "--cycle",
        lp,
        "--log-options",
        opts.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    assert!(err.contains("geotab profile"), "{err}");
    let (ok, b, err) = raps(&["simulate", "--cycle", lp, "--log-options", inline]);
    assert!(ok, "{err}");
    assert_eq!(fuel(&a), fuel(&b));
    // --service from the log: its 2.5 kW, cut as the cycle is cut, is a constant 2500 W.
    let (ok, from_log, err) = raps(&[
        "simulate",
        "--cycle",
        lp,
        "--log-options",
        inline,
        "--service",
        lp,
        "--design",
        "EV12_8DA_A:6:0.40:0.80",
    ]);
    assert!(ok, "{err}");
    assert!(
        err.contains("--service: service load from") && err.contains("parked cut"),
        "{err}"
    );
    let flat = dir.path().join("flat.toml");
    std::fs::write(
        &flat,
        "name = \"flat\"\nphases = [{ power_w = 2500.0, duration_s = 60 }]\n",
    )
    .unwrap();
    let (ok, constant, err) = raps(&[
        "simulate",
        "--cycle",
        lp,
        "--log-options",
        inline,
        "--service",
        flat.to_str().unwrap(),
        "--design",
        "EV12_8DA_A:6:0.40:0.80",
    ]);
    assert!(ok, "{err}");
    let raps_fuel = |s: &str| {
        s.lines()
            .find(|l| l.starts_with("fuel [L/day]"))
            .unwrap()
            .to_string()
    };
    assert_eq!(raps_fuel(&from_log), raps_fuel(&constant));
    assert_ne!(
        fuel(&from_log),
        fuel(&a),
        "the logged load is not the default reefer"
    );
    // A log without a power column, or a bad option, is refused naming it.
    let plain = dir.path().join("plain.csv");
    std::fs::write(&plain, &text).unwrap();
    let (ok, _, err) = raps(&[
        "simulate",
        "--cycle",
        lp,
        "--log-options",
        inline,
        "--service",
        plain.to_str().unwrap(),
    ]);
    assert!(
        !ok && err.contains("expected a logged service power channel"),
        "{err}"
    );
    let (ok, _, err) = raps(&[
        "simulate",
        "--cycle",
        lp,
        "--log-options",
        "profile = \"tomtom\"",
    ]);
    assert!(!ok && err.contains("--log-options"), "{err}");
    let (ok, _, err) = raps(&["simulate", "--cycle", lp, "--log-options", "nofile.toml"]);
    assert!(
        !ok && err.contains("--log-options: no file `nofile.toml`"),
        "{err}"
    );
    // validate reads the same log through the same pipeline.
    let (ok, out, err) = raps(&["validate", lp, "--log-options", inline, "--json"]);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["channels"][0]["channel"], "fuel_lph", "{out}");
    assert!(err.contains("s parked with the engine off"), "{err}");
    // The logged 1.5 L/h over the engine-on day (parked time cut) is what is measured.
    let cum = &v["channels"][0]["cumulative"];
    let hours = v["duration_s"].as_f64().unwrap() / 3600.0;
    assert!(
        (cum["measured"].as_f64().unwrap() - 1.5 * hours).abs() < 1e-6,
        "{cum}"
    );
}

#[test]
fn gps_standstill_holds_for_other_error_shapes() {
    // Other seeds, days and error processes than the shipped example: stronger and shorter
    // correlated error, weaker and longer, short-correlated and nearly white jitter, with the
    // default Kalman/RTS smoother. Measured 2026-12 (without the smoother in brackets):
    // σ 4 m τ 30 s +0.4 % km (+2.4 %); σ 2 m τ 120 s −0.1 % (−0.1 %); σ 3 m τ 10 s +0.1 %,
    // idle −5 % (+0.6 %, idle −16 %, a stop too many); σ 1.5 m τ 2 s +0.2 % (+4.3 %).
    let mut lines = Vec::new();
    let mut bad = Vec::new();
    for (seed, class, sigma, tau) in [
        (17, SynthClass::Urban, 4.0, 30.0),
        (23, SynthClass::Suburban, 2.0, 120.0),
        (31, SynthClass::Regional, 3.0, 10.0),
        (37, SynthClass::Urban, 1.5, 2.0),
    ] {
        let d = synth::day(class, seed, 0, 0);
        let o = ExportOptions {
            seed,
            gps_sigma_m: sigma,
            gps_tau_s: tau,
            ..ExportOptions::default()
        };
        let (gpx, t) = synth_export::phone_gpx(&d, EPOCH, &o);
        let l = log::gpx::parse("phone.gpx", &gpx, &LogOptions::default()).unwrap();
        assert_eq!(l.days.len(), 1);
        let s = stats::of_day(&l.days[0]);
        let line = format!(
            "σ {sigma} m, τ {tau} s: distance {:.2} km (truth {:.2}, {:+.2} %), stops {} (truth {}, ≥20 s {}), parked {:.0} s (truth {:.0}), idle {:.0} s (truth {:.0})",
            s.distance_km,
            t.distance_km,
            100.0 * (s.distance_km - t.distance_km) / t.distance_km,
            s.stops,
            t.stops,
            t.stops_20s,
            s.parked_s,
            t.parked_s,
            s.stopped_s,
            t.idle_s
        );
        eprintln!("{line}");
        let ok = rel(s.distance_km, t.distance_km) < 0.05
            && (s.parked_s - t.parked_s).abs() <= 2.0
            && rel(s.stopped_s, t.idle_s) < 0.1
            && s.stops * 10 >= t.stops_20s * 9
            && s.stops <= t.stops;
        if !ok {
            bad.push(line.clone());
        }
        lines.push(line);
    }
    assert!(bad.is_empty(), "{bad:#?}\nall: {lines:#?}");
}

#[test]
fn the_kalman_smoother_takes_out_white_gps_jitter() {
    // Nearly white jitter adds phantom distance while driving; the smoother takes it out.
    let d = synth::day(SynthClass::Urban, 37, 0, 0);
    let o = ExportOptions {
        seed: 37,
        gps_sigma_m: 1.5,
        gps_tau_s: 2.0,
        ..ExportOptions::default()
    };
    let (gpx, t) = synth_export::phone_gpx(&d, EPOCH, &o);
    let off = LogOptions {
        gps_smooth_m: 0.0,
        ..LogOptions::default()
    };
    let raw = log::gpx::parse("phone.gpx", &gpx, &off).unwrap();
    let smoothed = LogOptions::default();
    let sm = log::gpx::parse("phone.gpx", &gpx, &smoothed).unwrap();
    assert_eq!(raw.report.gps_smoothed_samples, 0);
    assert!(sm.report.gps_smoothed_samples > 10_000);
    let err = |l: &log::Log| {
        let s = stats::of_day(&l.days[0]);
        (s.distance_km - t.distance_km) / t.distance_km
    };
    let (e_raw, e_sm) = (err(&raw), err(&sm));
    eprintln!(
        "white jitter: distance error {:+.2} % raw, {:+.2} % smoothed",
        100.0 * e_raw,
        100.0 * e_sm
    );
    let line = against_truth(&sm, &t, 0.01, 0.05, "smoothed");
    eprintln!("{line}");
    assert!(e_sm.abs() < e_raw.abs(), "{e_raw} {e_sm}");
    // On the shipped example's correlated error it still gives the truth.
    let d = synth::day(SynthClass::Suburban, 1, 0, 0);
    let (gpx, t) = synth_export::phone_gpx(&d, EPOCH, &ExportOptions::default());
    let l = log::gpx::parse("phone.gpx", &gpx, &smoothed).unwrap();
    let line = against_truth(&l, &t, 0.05, 0.1, "smoothed, correlated error");
    eprintln!("{line}");
    let s = stats::of_day(&l.days[0]);
    assert!(
        s.stops >= t.stops_20s * 9 / 10 && s.stops <= t.stops,
        "{line}"
    );
    assert!(
        l.report
            .summary()
            .iter()
            .any(|n| n.contains("GPS fixes smoothed (Kalman/RTS)")),
        "{:?}",
        l.report.summary()
    );
}
