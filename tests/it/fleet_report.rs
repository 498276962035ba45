//! `raps fleet run` end to end: the report folder (files, marker, CSV units, non-finite
//! values), refusals before any computation (a folder raps did not write, bad flags), and
//! `report.html` rendered in headless Chromium: verdict box, tables, every figure drawn,
//! nothing wider than the page, no numeric cell wrapped.
//!
//! Chromium is required (the test fails without it) when `RAPS_REQUIRE_CHROMIUM=1` or
//! `RAPS_REQUIRE_GPU=1` is set; otherwise it is skipped with a notice. `RAPS_CHROMIUM` names
//! the binary; `RAPS_SHOT_DIR` keeps the screenshot.

use crate::common::{chromium, chromium_required, run_chromium};
use crate::fleet_analysis::{URBAN, manifest};
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn fleet_run(m: &Path, out: &Path, extra: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_raps"))
        .args(["fleet", "run"])
        .arg(m)
        .arg("--out")
        .arg(out)
        .args([
            "--backend",
            "cpu",
            "--bank",
            "EV12_8DA_A",
            "--bank",
            "GBS_100AH_4S",
            "--soc-step",
            "0.05",
            "--battery-budget",
            "3000",
        ])
        .args(extra)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .output()
        .unwrap()
}

const PROBE: &str = r#"<script>
const body = document.body.getBoundingClientRect();
const heights = [...document.querySelectorAll('td.n')].map(td => td.getBoundingClientRect().height);
const line = Math.min(...heights);
const r = {
  callouts: document.querySelectorAll('.callout').length,
  verdict: (document.querySelector('.callout') || {innerText: ''}).innerText,
  tables: document.querySelectorAll('table').length,
  rows: [...document.querySelectorAll('table')].map(t => t.querySelectorAll('tbody tr').length),
  figures: [...document.querySelectorAll('figure')].map(f => {
    const s = f.querySelector('svg');
    const b = s ? s.getBoundingClientRect() : {width: 0, height: 0, right: 0};
    return [f.id, Math.round(b.width), Math.round(b.height), b.right <= body.right + 1];
  }),
  page_overflows: document.documentElement.scrollWidth > window.innerWidth + 1,
  wide_tables: [...document.querySelectorAll('table')].filter(t => t.getBoundingClientRect().right > body.right + 1).length,
  wrapped_cells: heights.filter(h => h > 1.8 * line).length,
};
document.body.insertAdjacentHTML('beforeend', '<pre id="probe">' + JSON.stringify(r) + '</pre>');
</script>"#;

#[test]
fn fleet_report_is_complete_and_renders_in_chromium() {
    let dir = tempfile::tempdir().unwrap();
    let m = manifest(dir.path(), URBAN);
    let out = dir.path().join("report");
    let t = Instant::now();
    let o = fleet_run(&m, &out, &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    eprintln!("raps fleet run: {:.1} s", t.elapsed().as_secs_f64());
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("Equipping"), "{stdout}");
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    for section in [
        "## Verdict",
        "## The fleet at a glance",
        "## Each vehicle's best design",
        "## Retrofit order under the budget",
        "## The fleet-standard design",
        "## Paybacks and idle time",
        "## Method",
    ] {
        assert!(md.contains(section), "report.md lacks {section}");
    }
    assert!(md.contains("standardising costs"), "{md}");
    let figures: Vec<String> = std::fs::read_dir(out.join("figures"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .collect();
    for f in [
        "budget_curve.svg",
        "payback_histogram.svg",
        "idle_vs_saving.svg",
        "standard_landscape.svg",
        "standard_by_count.svg",
    ] {
        assert!(figures.iter().any(|x| x == f), "no {f} in {figures:?}");
    }
    let marker = raps::fsio::marker::read(&out).unwrap();
    assert_eq!(marker.kind, "fleet-study");
    // CSVs: units in every numeric field name; one row per vehicle entry.
    let vehicles = std::fs::read_to_string(out.join("vehicles.csv")).unwrap();
    let header: Vec<&str> = vehicles.lines().next().unwrap().split(',').collect();
    for h in [
        "idle_share",
        "capex_money",
        "saving_money",
        "payback_years",
        "km_per_day",
    ] {
        assert!(header.contains(&h), "{h} in {header:?}");
    }
    assert_eq!(vehicles.lines().count(), 1 + 3);
    let params: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("params.json")).unwrap()).unwrap();
    assert_eq!(params["config"]["feasible_share"], 1.0);
    assert_eq!(params["budget_money"], 12000.0);
    // A second run replaces the report; a folder raps did not write is refused before any
    // work, and so are bad flags.
    assert!(fleet_run(&m, &out, &[]).status.success());
    let mine = dir.path().join("mine");
    std::fs::create_dir(&mine).unwrap();
    std::fs::write(mine.join("notes.txt"), "mine").unwrap();
    let t = Instant::now();
    let o = fleet_run(&m, &mine, &[]);
    assert!(!o.status.success());
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("raps did not write"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(
        t.elapsed() < Duration::from_secs(5),
        "refused before the work"
    );
    for (flag, value) in [
        ("--feasible-share", "0"),
        ("--feasible-share", "1.5"),
        ("--plan-options", "0"),
        ("--budget", "-1"),
        ("--days-per-call", "0"),
        ("--soc-step", "nan"),
    ] {
        let o = fleet_run(&m, &dir.path().join("bad"), &[flag, value]);
        assert!(!o.status.success(), "{flag} {value}");
        let e = String::from_utf8_lossy(&o.stderr);
        assert!(e.contains(flag), "{flag} {value}: {e}");
    }
    // The browser.
    let Some(bin) = chromium() else {
        if chromium_required() {
            panic!("RAPS_REQUIRE_CHROMIUM=1 or RAPS_REQUIRE_GPU=1 but no Chromium found");
        }
        eprintln!("notice: skipping the browser check, no Chromium found");
        return;
    };
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    let probed = out.join("probed.html");
    std::fs::write(&probed, html.replace("</body>", &format!("{PROBE}</body>"))).unwrap();
    let dom = run_chromium(&bin, &probed, &["--window-size=1280,900", "--dump-dom"]);
    let json = dom
        .rsplit_once("<pre id=\"probe\">")
        .and_then(|(_, s)| s.split("</pre>").next())
        .unwrap_or_else(|| panic!("no probe output in the DOM"));
    let probe: serde_json::Value = serde_json::from_str(
        &json
            .replace("&quot;", "\"")
            .replace("&lt;", "<")
            .replace("&gt;", ">")
            .replace("&amp;", "&"),
    )
    .unwrap();
    assert_eq!(probe["callouts"], 1, "{probe}");
    assert!(
        probe["verdict"].as_str().unwrap().starts_with("Equipping"),
        "{probe}"
    );
    let drawn = probe["figures"].as_array().unwrap();
    assert_eq!(drawn.len(), figures.len(), "{probe}");
    for d in drawn {
        assert!(
            d[1].as_u64().unwrap() > 200 && d[2].as_u64().unwrap() > 150,
            "{d} drawn too small"
        );
        assert_eq!(d[3], true, "{d} sticks out of the page");
    }
    assert!(probe["tables"].as_u64().unwrap() >= 4, "{probe}");
    assert_eq!(probe["page_overflows"], false, "{probe}");
    assert_eq!(probe["wide_tables"], 0, "{probe}");
    assert_eq!(probe["wrapped_cells"], 0, "{probe}");
    let shots = std::env::var_os("RAPS_SHOT_DIR")
        .map(PathBuf::from)
        .unwrap_or(out.clone());
    std::fs::create_dir_all(&shots).unwrap();
    let shot = shots.join("fleet-report-1280.png");
    run_chromium(
        &bin,
        &out.join("report.html"),
        &[
            "--window-size=1280,4000",
            &format!("--screenshot={}", shot.display()),
        ],
    );
    let bytes = std::fs::metadata(&shot).map(|m| m.len()).unwrap_or(0);
    assert!(bytes > 50_000, "{} is {bytes} bytes", shot.display());
    crate::report_layout::check_widths(&out, "fleet");
}

#[test]
fn fleet_bench_reports_rates() {
    let o = Command::new(env!("CARGO_BIN_EXE_raps"))
        .args([
            "fleet",
            "bench",
            "--vehicles",
            "3",
            "--days",
            "1",
            "--designs",
            "16",
            "--backend",
            "cpu",
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s = String::from_utf8_lossy(&o.stdout);
    assert!(s.contains("design_days: 48"), "{s}");
    assert!(s.contains("design_steps_per_s:"), "{s}");
    let bad = Command::new(env!("CARGO_BIN_EXE_raps"))
        .args(["fleet", "bench", "--vehicles", "0"])
        .output()
        .unwrap();
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--vehicles"));
}

#[test]
fn fleet_run_by_npv_names_the_objective_and_shows_the_npv() {
    let dir = tempfile::tempdir().unwrap();
    let m = manifest(dir.path(), URBAN);
    let header = |out: &Path, f: &str| {
        std::fs::read_to_string(out.join(f))
            .unwrap()
            .lines()
            .next()
            .unwrap()
            .to_string()
    };
    let params = |out: &Path| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(out.join("params.json")).unwrap()).unwrap()
    };
    let npv = dir.path().join("npv");
    let o = fleet_run(
        &m,
        &npv,
        &["--objective", "npv", "--set", "economics.discount_rate=0.1"],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let md = std::fs::read_to_string(npv.join("report.md")).unwrap();
    assert!(md.contains("**Objective: NPV at the discount rate"), "{md}");
    assert!(md.contains("NPV at 10 % real"), "{md}");
    assert!(md.contains("| NPV C$ |"), "{md}");
    let p = params(&npv);
    assert_eq!(p["config"]["objective"], "npv");
    assert!(header(&npv, "frontier.csv").starts_with("budget_money,capex_money,npv_money,"));
    assert!(header(&npv, "plan.csv").ends_with(",plan_npv_money,running_npv_money"));
    assert!(header(&npv, "totals.csv").ends_with(",npv_money"));
    // The default is J, and J's files name no objective, as before.
    let j = dir.path().join("j");
    let o = fleet_run(&m, &j, &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(params(&j)["config"].get("objective").is_none());
    assert!(header(&j, "frontier.csv").starts_with("budget_money,capex_money,saving_money,"));
    assert!(
        !std::fs::read_to_string(j.join("report.md"))
            .unwrap()
            .contains("Objective:")
    );
    // A bad name is refused with the flag and the names it takes.
    let o = fleet_run(&m, &dir.path().join("bad"), &["--objective", "irr"]);
    assert!(!o.status.success());
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("--objective") && e.contains("unknown objective `irr`, expected one of j, npv"),
        "{e}"
    );
}
