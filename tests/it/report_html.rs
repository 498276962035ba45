//! The report as a reader sees it: `report.html` rendered in headless Chromium (screenshot
//! and DOM: lists, tables, every figure drawn, nothing wider than the page, no numeric cell
//! wrapped, the sections on what the conclusion depends on, the thesis-like preset and the
//! energy flow with their figures), and `raps study` on a cycle the thesis does not cover
//! with a bank subset writing a report without the thesis' columns and sections.
//!
//! Chromium is required (the test fails without it) when `RAPS_REQUIRE_CHROMIUM=1` or
//! `RAPS_REQUIRE_GPU=1` is set, as CI does; otherwise it is skipped with a notice.
//! `RAPS_CHROMIUM` names the binary; `RAPS_SHOT_DIR` keeps the screenshots.

use crate::common::{chromium, chromium_required, run_chromium};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Instant;

/// Measures the laid-out page and writes the result as JSON into `<pre id="probe">`.
const PROBE: &str = r#"<script>
const body = document.body.getBoundingClientRect();
const heights = [...document.querySelectorAll('td.n')].map(td => td.getBoundingClientRect().height);
const line = Math.min(...heights);
const r = {
  lists: document.querySelectorAll('ul > li').length,
  tables: document.querySelectorAll('table').length,
  callouts: document.querySelectorAll('.callout').length,
  figures: [...document.querySelectorAll('figure')].map(f => {
    const s = f.querySelector('svg');
    const b = s ? s.getBoundingClientRect() : {width: 0, height: 0, right: 0};
    return [f.id, Math.round(b.width), Math.round(b.height), b.right <= body.right + 1];
  }),
  page_overflows: document.documentElement.scrollWidth > window.innerWidth + 1,
  wide_tables: [...document.querySelectorAll('table')].filter(t => t.getBoundingClientRect().right > body.right + 1).length,
  wrapped_cells: heights.filter(h => h > 1.8 * line).length,
  headings: [...document.querySelectorAll('h2')].map(h => h.id),
  list_in_cell: document.querySelectorAll('td ul, td ol').length,
};
document.body.insertAdjacentHTML('beforeend', '<pre id="probe">' + JSON.stringify(r) + '</pre>');
</script>"#;

/// Renders `dir/report.html` in Chromium: screenshots at two widths and the probe's
/// measurements. `None` (after a notice) when there is no Chromium and it is not required.
fn render(dir: &Path) -> Option<serde_json::Value> {
    let Some(bin) = chromium() else {
        if chromium_required() {
            panic!(
                "RAPS_REQUIRE_CHROMIUM=1 or RAPS_REQUIRE_GPU=1 but no Chromium found; \
install it (`apt-get install chromium`) or set RAPS_CHROMIUM"
            );
        }
        eprintln!(
            "notice: skipping the browser check, no Chromium found; set RAPS_REQUIRE_CHROMIUM=1 to make this fail"
        );
        return None;
    };
    let t = Instant::now();
    let html = std::fs::read_to_string(dir.join("report.html")).unwrap();
    let probed = dir.join("probed.html");
    std::fs::write(&probed, html.replace("</body>", &format!("{PROBE}</body>"))).unwrap();
    let dom = run_chromium(&bin, &probed, &["--window-size=1280,900", "--dump-dom"]);
    std::fs::remove_file(&probed).unwrap();
    // The last one: the script's own text holds the marker too.
    let json = dom
        .rsplit_once("<pre id=\"probe\">")
        .and_then(|(_, s)| s.split("</pre>").next())
        .unwrap_or_else(|| {
            panic!(
                "no probe output in the DOM:\n{}",
                &dom[..dom.len().min(2000)]
            )
        });
    let probe: serde_json::Value = serde_json::from_str(&json.replace("&quot;", "\"")).unwrap();
    let page = dir.join("report.html");
    let shots = std::env::var_os("RAPS_SHOT_DIR")
        .map(PathBuf::from)
        .unwrap_or(dir.to_path_buf());
    std::fs::create_dir_all(&shots).unwrap();
    for (name, size) in [
        ("report-1280.png", "1280,2400"),
        ("report-800.png", "800,1600"),
    ] {
        let shot = shots.join(name);
        run_chromium(
            &bin,
            &page,
            &[
                &format!("--window-size={size}"),
                &format!("--screenshot={}", shot.display()),
            ],
        );
        let bytes = std::fs::metadata(&shot).map(|m| m.len()).unwrap_or(0);
        assert!(
            bytes > 20_000,
            "{} is {bytes} bytes: an empty page?",
            shot.display()
        );
    }
    eprintln!(
        "chromium: {} and screenshots in {:.1} s",
        dir.display(),
        t.elapsed().as_secs_f64()
    );
    Some(probe)
}

/// The checks every rendered report passes: lists, tables, every figure drawn at a size,
/// nothing wider than the page, no numeric cell wrapped.
fn check_layout(dir: &Path, probe: &serde_json::Value, min_lists: u64) {
    let html = std::fs::read_to_string(dir.join("report.html")).unwrap();
    assert_eq!(probe["callouts"], 1, "one verdict box: {probe}");
    assert!(
        probe["lists"].as_u64().unwrap() >= min_lists,
        "list items: {probe}"
    );
    assert_eq!(
        probe["tables"].as_u64().unwrap() as usize,
        html.matches("<table>").count()
    );
    let figures: Vec<String> = std::fs::read_dir(dir.join("figures"))
        .unwrap()
        .map(|e| {
            e.unwrap()
                .file_name()
                .to_string_lossy()
                .trim_end_matches(".svg")
                .to_string()
        })
        .collect();
    let drawn = probe["figures"].as_array().unwrap();
    assert_eq!(drawn.len(), figures.len(), "{probe}");
    for f in &figures {
        let d = drawn
            .iter()
            .find(|d| d[0] == f.as_str())
            .unwrap_or_else(|| panic!("figure {f} not in the page"));
        assert!(
            d[1].as_u64().unwrap() > 200 && d[2].as_u64().unwrap() > 150,
            "{f} drawn at {d}"
        );
        assert_eq!(d[3], true, "{f} sticks out of the page");
    }
    assert_eq!(
        probe["page_overflows"], false,
        "the page scrolls sideways: {probe}"
    );
    assert_eq!(
        probe["wide_tables"], 0,
        "tables wider than the page: {probe}"
    );
    assert_eq!(probe["wrapped_cells"], 0, "numeric cells wrap: {probe}");
    assert_eq!(
        probe["list_in_cell"], 0,
        "a table cell reads as a list: {probe}"
    );
}

/// The ids of the page's `h2` headings.
fn headings(probe: &serde_json::Value) -> Vec<String> {
    probe["headings"]
        .as_array()
        .unwrap()
        .iter()
        .map(|h| h.as_str().unwrap().to_string())
        .collect()
}

#[test]
fn report_html_renders_in_chromium() {
    let (s, dir) = crate::study::default_study();
    crate::report_layout::check_widths(dir, "case-study");
    let Some(probe) = render(dir) else { return };
    // 9 differences from the thesis, one verdict bullet per day.
    check_layout(dir, &probe, 9 + s.cycles.len() as u64);
    // The new sections, in order after the verdict, and their figures drawn.
    let h = headings(&probe);
    let at = |id: &str| {
        h.iter()
            .position(|x| x == id)
            .unwrap_or_else(|| panic!("no section {id}: {h:?}"))
    };
    assert!(at("verdict") < at("what-the-conclusion-depends-on"));
    assert!(
        at("what-the-conclusion-depends-on")
            < at("the-thesis-like-parameter-set-beside-the-default")
    );
    assert!(at("fuel-table-4-7") < at("where-the-energy-goes"));
    let drawn: Vec<&str> = probe["figures"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f[0].as_str().unwrap())
        .collect();
    let mut want = vec!["depends_waterfall".to_string()];
    want.extend(s.cycles.iter().map(|c| format!("{}_energy", c.cycle)));
    for w in &want {
        assert!(
            drawn.contains(&w.as_str()),
            "figure {w} not drawn: {drawn:?}"
        );
    }
}

#[test]
fn study_off_the_thesis_writes_no_thesis_columns() {
    let out = tempfile::tempdir().unwrap();
    let dir = out.path().join("report");
    let t = Instant::now();
    let status = Command::new(env!("CARGO_BIN_EXE_raps"))
        .args([
            "study",
            "--backend",
            "cpu",
            "--cycle",
            "nycc",
            "--cycle",
            "industry_partner",
        ])
        .args([
            "--bank",
            "GBS_100AH_4S",
            "--bank",
            "EV12_8DA_A",
            "--soc-step",
            "0.05",
        ])
        .args(["--ga-generations", "8", "--sa-iterations", "20", "--out"])
        .arg(&dir)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .unwrap();
    assert!(status.success());
    eprintln!("off-thesis study: {:.1} s", t.elapsed().as_secs_f64());
    let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
    for absent in [
        "Table 4-",
        "thesis GA",
        "thesis SA",
        "| Δ |",
        "Why our numbers differ",
        "chapter 4",
    ] {
        assert!(!md.contains(absent), "report.md has {absent:?}");
    }
    assert!(
        md.contains("No thesis comparison for the nycc cycle: the thesis has no results"),
        "{md}"
    );
    assert!(
        md.contains(
            "No thesis comparison for the industry-partner day: the study covers the banks"
        )
    );
    assert!(md.contains("## Verdict") && md.contains("## Fuel\n"));
    // The decomposition and the thesis-like preset need a day the thesis covers; the report
    // says so. The energy flow is there for every day.
    assert!(md.contains("## What the conclusion depends on") && md.contains("Not computed for"));
    assert!(!md.contains("thesis-like parameter set") && !md.contains("hangs mostly on"));
    assert!(md.contains("## Where the energy goes"));
    let headline = std::fs::read_to_string(dir.join("figures/headline_saving.svg")).unwrap();
    assert!(!headline.contains("thesis"), "the headline has thesis bars");
    // The headline; per cycle the energy flow, the six charts and one landscape per bank.
    assert_eq!(
        std::fs::read_dir(dir.join("figures")).unwrap().count(),
        1 + 2 * (1 + 6 + 2)
    );
    if let Some(probe) = render(&dir) {
        check_layout(&dir, &probe, 2);
    }
    crate::report_layout::check_widths(&dir, "case-study-off-thesis");
}
