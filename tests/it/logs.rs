//! Telematics CSV logs: timestamps, units, resampling, gaps, days, grade and the cleaning
//! counts of every dirty-data class, and errors naming file:line:field.

use raps::cycle::log::{self, Channel, DaySplit, GapRule, LogOptions, haversine_m};
use raps::cycle::{self, stats};

/// Defaults, but days as short as 1 s (the tests use short logs).
fn opts() -> LogOptions {
    LogOptions {
        min_day_s: 1.0,
        ..LogOptions::default()
    }
}

fn parse(text: &str) -> log::Log {
    log::parse_csv("t.csv", text, &opts()).unwrap()
}

fn parse_with(text: &str, opts: &LogOptions) -> log::Log {
    log::parse_csv("t.csv", text, opts).unwrap()
}

fn err(text: &str) -> String {
    log::parse_csv("t.csv", text, &opts())
        .unwrap_err()
        .to_string()
}

/// Rows `t, v` at 1 s from `t0` (epoch s) with speed in m/s.
fn rows(t0: i64, speeds: &[f64]) -> String {
    let mut s = String::from("timestamp_s,speed_mps\n");
    for (i, v) in speeds.iter().enumerate() {
        s.push_str(&format!("{},{v}\n", t0 + i as i64));
    }
    s
}

#[test]
fn iso_with_and_without_offset_and_z() {
    let text = "timestamp,speed_kmh\n\
        2024-05-01T08:00:00+02:00,0\n\
        2024-05-01T06:00:01Z,18\n\
        2024-05-01 08:00:02+02:00,7.2\n\
        2024-05-01T08:00:03.000+02:00,0\n";
    let l = parse(text);
    assert_eq!(l.days.len(), 1);
    let d = &l.days[0];
    assert_eq!(d.cycle.speed_mps, vec![0.0, 5.0, 2.0, 0.0]);
    assert_eq!(d.date, "2024-05-01");
    assert_eq!(d.start_local, "2024-05-01T08:00:00");
    assert_eq!(d.start_unix_s, 1_714_543_200.0);
    // Without an offset: local time as written.
    let l = parse_with(
        "time,speed_mps\n2024-05-01T23:59:58,1\n2024-05-01T23:59:59,1\n2024-05-02T00:00:00,1\n",
        &opts(),
    );
    assert_eq!(
        l.days.len(),
        1,
        "the 1-row piece after midnight is too short for a day"
    );
    assert_eq!(l.days[0].date, "2024-05-01");
    assert_eq!(l.report.days_dropped_short, 1);
}

#[test]
fn epoch_seconds_and_milliseconds() {
    let s = parse("timestamp_s,speed_mps\n1714550400,0\n1714550401,1\n1714550402,2\n");
    let ms = parse("timestamp_ms,speed_mps\n1714550400000,0\n1714550401000,1\n1714550402000,2\n");
    let auto = parse("timestamp,speed_mps\n1714550400000,0\n1714550401000,1\n1714550402000,2\n");
    assert_eq!(s.days[0].cycle.speed_mps, ms.days[0].cycle.speed_mps);
    assert_eq!(s.days[0].start_unix_s, ms.days[0].start_unix_s);
    assert_eq!(s.days[0].start_unix_s, auto.days[0].start_unix_s);
    assert_eq!(s.days[0].date, "2024-05-01");
    // Milliseconds in a seconds column are refused, naming the line.
    let e = err("timestamp_s,speed_mps\n1714550400000,0\n1714550401000,1\n");
    assert!(e.starts_with("t.csv:2: field `timestamp_s`:"), "{e}");
}

#[test]
fn speed_units() {
    let one = |col: &str, v: f64| {
        parse(&format!("t_s,{col}\n0,{v}\n1,{v}\n2,{v}\n")).days[0]
            .cycle
            .speed_mps[1]
    };
    assert!((one("speed_mps", 10.0) - 10.0).abs() < 1e-12);
    assert!((one("speed_kmh", 36.0) - 10.0).abs() < 1e-12);
    assert!((one("Speed_KPH", 36.0) - 10.0).abs() < 1e-12);
    assert!((one("speed_mph", 10.0) - 4.4704).abs() < 1e-12);
    assert!((one("speed_kn", 10.0) - 5.144_444).abs() < 1e-6);
    assert!((one("vehicle_speed_kmh", 36.0) - 10.0).abs() < 1e-12);
    let e = err("t_s,speed\n0,0\n1,1\n");
    assert!(e.contains("t.csv:1: field `speed`: ambiguous unit"), "{e}");
}

#[test]
fn irregular_sampling_resampled_to_1s() {
    let l = parse("t_s,speed_mps\n0,0\n2.5,5\n5,10\n");
    let v = &l.days[0].cycle.speed_mps;
    assert_eq!(v.len(), 6);
    assert!((v[1] - 2.0).abs() < 1e-12 && (v[5] - 10.0).abs() < 1e-12);
    assert!(l.report.resampled);
    assert_eq!(l.report.sample_interval_s, 2.5);
    assert_eq!(
        l.report.gaps_interpolated, 0,
        "2.5 s is this logger's interval, not a gap"
    );
}

#[test]
fn unsorted_and_duplicate_timestamps_are_counted() {
    let l = parse("t_s,speed_mps\n0,0\n2,2\n1,1\n2,9\n3,3\n3,3\n4,0\n");
    assert_eq!(l.report.out_of_order, 1);
    assert_eq!(l.report.duplicates, 2);
    assert_eq!(l.days[0].cycle.speed_mps, vec![0.0, 1.0, 2.0, 3.0, 0.0]);
    assert_eq!(l.report.rows_read, 7);
    assert_eq!(l.report.rows_used, 5);
}

#[test]
fn gap_rule_park_and_split() {
    // 0..=9 driving, a 300 s gap, then 10 more samples.
    let mut text = String::from("t_s,speed_mps\n");
    for t in 0..70 {
        text.push_str(&format!(
            "{t},{}\n",
            if t == 0 || t == 69 { 0.0 } else { 5.0 }
        ));
    }
    for t in 370..440 {
        text.push_str(&format!(
            "{t},{}\n",
            if t == 370 || t == 439 { 0.0 } else { 5.0 }
        ));
    }
    let park = parse(&text);
    assert_eq!(park.days.len(), 1);
    let d = &park.days[0];
    assert_eq!(d.cycle.speed_mps.len(), 440);
    assert_eq!(d.parked, vec![(70, 370)]);
    assert!(d.cycle.speed_mps[70..370].iter().all(|v| *v == 0.0));
    assert_eq!(park.report.gaps_parked, 1);
    assert_eq!(park.report.parked_s, 300.0);
    let split = parse_with(
        &text,
        &LogOptions {
            gap_rule: GapRule::Split,
            ..opts()
        },
    );
    assert_eq!(split.days.len(), 2);
    assert_eq!(split.report.gaps_split, 1);
    assert_eq!(split.days[1].cycle.name, "t_1970-01-01_2");
    // A short gap (≤ 60 s) is interpolated instead.
    let l = parse("t_s,speed_mps\n0,0\n1,10\n41,10\n42,0\n");
    assert_eq!(l.days[0].cycle.speed_mps.len(), 43);
    assert!(l.days[0].cycle.speed_mps[20] == 10.0);
    assert_eq!(l.report.gaps_interpolated, 1);
    assert_eq!(l.report.gap_interpolated_s, 39.0);
}

#[test]
fn multi_day_split_by_calendar_and_by_gap() {
    // Two days of 2 minutes each, 07:00 local at −05:00.
    let mut text = String::from("timestamp,speed_kmh\n");
    for day in [1, 2] {
        for s in 0..120 {
            text.push_str(&format!(
                "2024-05-0{day}T07:{:02}:{:02}-05:00,{}\n",
                s / 60,
                s % 60,
                if s % 119 == 0 { 0 } else { 30 }
            ));
        }
    }
    let cal = parse(&text);
    assert_eq!(cal.days.len(), 2);
    assert_eq!(cal.days[0].date, "2024-05-01");
    assert_eq!(cal.days[1].date, "2024-05-02");
    assert_eq!(cal.days[1].start_local, "2024-05-02T07:00:00");
    assert_eq!(cal.days[0].cycle.name, "t_2024-05-01");
    let gap = parse_with(
        &text,
        &LogOptions {
            day_split: DaySplit::Gap,
            ..opts()
        },
    );
    assert_eq!(gap.days.len(), 2);
    // One day with a 24 h gap parked in it is refused as too long only past 7 days; here the
    // whole log is a day of ~24 h.
    let whole = parse_with(
        &text,
        &LogOptions {
            day_split: DaySplit::Whole,
            ..opts()
        },
    );
    assert_eq!(whole.days.len(), 1);
    assert_eq!(whole.days[0].cycle.speed_mps.len(), 86_400 + 120);
    // Calendar days starting at 03:00: a drive at 01:00 belongs to the day before.
    let late = "timestamp,speed_kmh\n2024-05-02T01:00:00,0\n2024-05-02T01:02:00,0\n";
    let o = LogOptions {
        day_start_h: 3.0,
        ..opts()
    };
    assert_eq!(parse_with(late, &o).days[0].date, "2024-05-01");
    // UTC epoch with a local offset: 03:00Z is 22:00 the day before at −05:00.
    let utc = "timestamp_s,speed_mps\n1714532400,0\n1714532500,0\n";
    let o = LogOptions {
        utc_offset_h: -5.0,
        ..opts()
    };
    assert_eq!(parse_with(utc, &o).days[0].date, "2024-04-30");
}

#[test]
fn haversine_known_distance() {
    // One degree of latitude on the mean-radius sphere: 6371008.8·π/180 = 111195.08 m.
    assert!((haversine_m(0.0, 0.0, 1.0, 0.0) - 111_195.08).abs() < 0.01);
    // Paris (48.8566, 2.3522) – London (51.5074, −0.1278): 343.5 km on the sphere.
    let d = haversine_m(48.8566, 2.3522, 51.5074, -0.1278);
    assert!((d / 1000.0 - 343.5).abs() < 0.5, "{d}");
}

#[test]
fn speed_from_positions_and_grade_from_elevation() {
    // Due north at 10 m/s on a 5 % climb for 300 s.
    let mut text = String::from("timestamp_s,lat,lon,elevation_m\n");
    let m_per_deg = haversine_m(0.0, 0.0, 1.0, 0.0);
    for t in 0..=300 {
        let s = 10.0 * t as f64;
        text.push_str(&format!(
            "{t},{:.9},0.0,{:.3}\n",
            45.0 + s / m_per_deg,
            100.0 + 0.05 * s
        ));
    }
    let l = parse(&text);
    let c = &l.days[0].cycle;
    assert!((c.distance_km() - 3.0).abs() < 0.03, "{}", c.distance_km());
    assert!(c.speed_mps[150] > 9.9 && c.speed_mps[150] < 10.1);
    assert!((c.grade[150] - 0.05).abs() < 1e-3, "{}", c.grade[150]);
    assert_eq!(l.report.speed_source, "lat/lon (haversine)");
    // A 30 % ramp is clamped to the 15 % limit, counted.
    let mut t2 = String::from("timestamp_s,speed_mps,alt_m\n");
    for t in 0..=100 {
        t2.push_str(&format!("{t},10,{}\n", 3.0 * t as f64));
    }
    let l2 = parse(&t2);
    assert!(
        l2.days[0]
            .cycle
            .grade
            .iter()
            .all(|g| g.abs() <= 0.15 + 1e-12)
    );
    assert!(l2.report.grade_clamped > 90);
}

#[test]
fn cleaning_counts_each_dirty_class() {
    let text = "# logger v2\n\
        timestamp_s,speed_kmh,engine_rpm,soc_pct,extra\n\
        0,0,700,90,a\n\
        1,10,800,90,a\n\
        2,,900,90,a\n\
        3,-0.3,900,,a\n\
        4,20,1000,89,a,too,many\n\
        5,NaN,1000,89,a\n\
        6,20,1000,89,a\n\
        7,150,1000,89,a\n\
        8,20,1000,89,a\n\
        9,200,1000,89,a\n\
        10,20,1000,89,a\n\
        11,20,1000,89,a\n\
        12,0,700,88,a\n";
    let l = parse(text);
    let r = &l.report;
    assert_eq!(r.rows_read, 13);
    assert_eq!(r.rows_malformed, 1);
    assert_eq!(r.rows_missing_value, 2);
    assert_eq!(r.negative_speed_clamped, 1);
    assert_eq!(r.speed_over_limit, 1, "200 km/h > 162 km/h");
    assert_eq!(r.speed_spikes, 1, "150 km/h between two 20 km/h samples");
    assert_eq!(r.channel_missing.get("soc"), Some(&1));
    assert_eq!(r.ignored_columns, vec!["extra".to_string()]);
    assert_eq!(r.rows_used, 10);
    let d = &l.days[0];
    assert!(d.cycle.speed_mps.iter().all(|v| *v <= 45.0));
    assert!((d.channel(Channel::Soc).unwrap().values[0] - 0.9).abs() < 1e-12);
    assert_eq!(
        d.channel(Channel::EngineRpm).unwrap().values.len(),
        d.cycle.speed_mps.len()
    );
    assert!(r.summary().len() > 5);
    // Acceleration clip: 0 → 30 m/s in one second.
    let l = parse(&rows(0, &[0.0, 0.0, 30.0, 30.0, 30.0, 30.0, 30.0, 30.0]));
    assert!(l.report.accel_clipped > 0);
    assert!(
        l.days[0]
            .cycle
            .speed_mps
            .windows(2)
            .all(|w| (w[1] - w[0]).abs() <= 6.0 + 1e-9)
    );
}

#[test]
fn gps_jumps_no_fix_and_jitter_are_counted() {
    let m_per_deg = haversine_m(0.0, 0.0, 1.0, 0.0);
    let mut text = String::from("timestamp_s,lat,lon\n");
    for t in 0..=120 {
        let s = if t < 10 { 0.0 } else { 8.0 * (t - 10) as f64 };
        let mut lat = 10.0 + s / m_per_deg;
        if t == 50 {
            lat += 0.05; // 5.5 km out and back: a jump
        }
        if t == 60 {
            text.push_str(&format!("{t},0,0\n"));
            continue;
        }
        text.push_str(&format!("{t},{lat:.8},20.0\n"));
    }
    let l = parse(&text);
    assert_eq!(l.report.gps_jumps, 1);
    assert_eq!(l.report.rows_no_fix, 1);
    let km = l.days[0].cycle.distance_km();
    assert!((km - 0.88).abs() < 0.02, "{km}");
}

#[test]
fn errors_name_file_line_and_field() {
    let e = err("timestamp_s,speed_kmh\n0,0\n1,fast\n");
    assert_eq!(
        e,
        "t.csv:3: field `speed_kmh`: expected a number, found `fast`"
    );
    let e = err("timestamp,speed_kmh\n2024-05-01T08:00:00,0\nyesterday,1\n");
    assert!(
        e.starts_with("t.csv:3: field `timestamp`: expected an ISO 8601"),
        "{e}"
    );
    let e = err("t_s,speed_kmh\n0,0\n1,400\n");
    assert!(
        e.starts_with("t.csv:3: field `speed_kmh`: expected a speed ≤ 100"),
        "{e}"
    );
    let e = err("t_s,lat,lon\n0,91,0\n1,1,1\n");
    assert!(e.starts_with("t.csv:2: field `lat`"), "{e}");
    let e = err("t_s,speed_mps,fuel_lph\n0,0,1\n1,1,-3\n");
    assert!(e.starts_with("t.csv:3: field `fuel_lph`"), "{e}");
    let e = err("when,speed_mps\n0,0\n");
    assert!(
        e.starts_with("t.csv:1: field `timestamp`: missing column"),
        "{e}"
    );
    let e = err("");
    assert!(e.starts_with("t.csv: empty file"), "{e}");
    // Mostly garbage is refused, not accepted with a few rows left.
    let e = err("t_s,speed_mps\n0,\n1,\n2,\n3,1\n4,1\n");
    assert!(e.contains("3 of 5 rows are unusable"), "{e}");
    // More than 7 days in one day.
    let o = LogOptions {
        day_split: DaySplit::Whole,
        ..opts()
    };
    let e = log::parse_csv("t.csv", "t_s,speed_mps\n0,0\n700000,0\n", &o).unwrap_err();
    assert!(e.to_string().starts_with("t.csv:3: field `t_s`"), "{e}");
}

#[test]
fn service_channel_becomes_a_service_load() {
    let l = parse("t_s,speed_mps,reefer_w\n0,0,1100\n1,1,1100\n2,1,0\n3,0,0\n");
    let s = l.days[0].service_load().unwrap();
    assert_eq!(s.per_step(3, 1.0).unwrap(), vec![1100.0, 1100.0, 0.0]);
}

#[test]
fn day_statistics() {
    // 10 s stopped (leading), 20 s at 10 m/s, 30 s stop, 20 s driving, 5 s stop, 10 s drive, end stop.
    let mut v = vec![0.0; 11];
    v.extend(vec![10.0; 20]);
    v.extend(vec![0.0; 31]);
    v.extend(vec![10.0; 20]);
    v.extend(vec![0.0; 6]);
    v.extend(vec![10.0; 10]);
    v.push(0.0);
    let c = cycle::DriveCycle {
        name: "x".into(),
        source: "x".into(),
        dt_s: 1.0,
        speed_mps: v,
        grade: vec![],
        notices: vec![],
    };
    let s = stats::of(&c);
    assert_eq!(s.stops, 2);
    assert_eq!(s.stop_max_s, 30.0);
    assert_eq!(s.stop_median_s, 17.5);
    assert_eq!(s.stopped_s, 10.0 + 30.0 + 5.0);
    assert!((s.idle_share - 45.0 / c.duration_s()).abs() < 1e-12);
    assert!((s.distance_km - c.distance_km()).abs() < 1e-12);
    let mut buf = Vec::new();
    stats::write_csv(&mut buf, &[s]).unwrap();
    let text = String::from_utf8(buf).unwrap();
    assert!(
        text.starts_with(
            "name,source,date,duration_s,distance_km,driving_s,stopped_s,parked_s,idle_share,stops,"
        ),
        "{text}"
    );
    // The shipped NYCC cycle: many short stops.
    let nycc = stats::of(&cycle::load("nycc").unwrap());
    assert!(nycc.stops > 5 && nycc.idle_share > 0.2, "{nycc:?}");
}
