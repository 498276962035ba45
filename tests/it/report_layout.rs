//! A report as a reader sees it at two page widths, 1000 and 1400 px, in headless Chromium:
//! nothing wider than the page (its body), no SVG text box overlapping another (the boxes are read in
//! the DOM with `getBoundingClientRect`), and at 1000 px no figure text under 12 px. A
//! full-page screenshot at each width is kept (in `RAPS_SHOT_DIR` when set, else beside the
//! report) for a person to look at. Used by the case-study, fleet and uncertainty tests.

use crate::common::{chromium, chromium_required, run_chromium};
use std::path::{Path, PathBuf};

/// The page widths every report is checked at, px.
pub const WIDTHS: [u32; 2] = [1000, 1400];

/// Measures the laid-out page and writes its findings as JSON into `<pre id="layout">`.
const PROBE: &str = r#"<script>
(() => {
const W = document.documentElement.clientWidth;
const R = Math.min(W, document.body.getBoundingClientRect().right);
const r = {width: W, height: document.documentElement.scrollHeight,
  overflows: document.documentElement.scrollWidth > W + 1, wide: [], overlaps: [], small: [], texts: 0};
for (const el of document.body.querySelectorAll('*')) {
  const b = el.getBoundingClientRect();
  if (b.width > 0 && b.right > R + 1 && r.wide.length < 10) {
    r.wide.push([el.tagName, (el.textContent || '').slice(0, 50), Math.round(b.right)]);
  }
}
document.querySelectorAll('svg').forEach((svg, si) => {
  const fig = svg.closest('figure');
  const name = fig && fig.id ? fig.id : 'svg' + si;
  const vb = svg.viewBox && svg.viewBox.baseVal && svg.viewBox.baseVal.width;
  const scale = vb ? svg.getBoundingClientRect().width / vb : 1;
  const boxes = [...svg.querySelectorAll('text')].filter(t => t.textContent.trim() !== '').map(t => {
    const b = t.getBoundingClientRect();
    return {t: t.textContent.trim(), x0: b.left, y0: b.top, x1: b.right, y1: b.bottom,
      px: parseFloat(getComputedStyle(t).fontSize) * scale};
  });
  r.texts += boxes.length;
  for (const b of boxes) if (b.px < 11.9 && r.small.length < 10) r.small.push([name, b.t, Math.round(b.px * 10) / 10]);
  for (let i = 0; i < boxes.length; i++) for (let j = i + 1; j < boxes.length; j++) {
    const a = boxes[i], c = boxes[j];
    const ox = Math.min(a.x1, c.x1) - Math.max(a.x0, c.x0);
    const oy = Math.min(a.y1, c.y1) - Math.max(a.y0, c.y0);
    if (ox > 1 && oy > 1 && r.overlaps.length < 20) r.overlaps.push([name, a.t, c.t, Math.round(ox), Math.round(oy)]);
  }
});
document.body.insertAdjacentHTML('beforeend', '<pre id="layout">' + JSON.stringify(r).replace(/[<>&]/g, c => '\\u' + c.charCodeAt(0).toString(16).padStart(4, '0')) + '</pre>');
})();
</script>"#;

/// The probe's findings for `dir/report.html` at `width` px.
fn probe(bin: &Path, dir: &Path, width: u32) -> serde_json::Value {
    let html = std::fs::read_to_string(dir.join("report.html")).unwrap();
    let probed = dir.join(format!("layout-{width}.html"));
    std::fs::write(&probed, html.replace("</body>", &format!("{PROBE}</body>"))).unwrap();
    let dom = run_chromium(
        bin,
        &probed,
        &[&format!("--window-size={width},900"), "--dump-dom"],
    );
    std::fs::remove_file(&probed).unwrap();
    // The last one: the script's own text holds the marker too.
    let json = dom
        .rsplit_once("<pre id=\"layout\">")
        .and_then(|(_, s)| s.split("</pre>").next())
        .unwrap_or_else(|| panic!("no layout probe output in the DOM of {}", dir.display()));
    serde_json::from_str(&json.replace("&quot;", "\"")).unwrap()
}

/// Checks `dir/report.html` at both [`WIDTHS`] and keeps a full-page screenshot of each,
/// named `{name}-{width}.png`. Skipped (with a notice) without Chromium unless it is
/// required.
pub fn check_widths(dir: &Path, name: &str) {
    let Some(bin) = chromium() else {
        if chromium_required() {
            panic!("RAPS_REQUIRE_CHROMIUM=1 or RAPS_REQUIRE_GPU=1 but no Chromium found");
        }
        eprintln!("notice: skipping the layout check of {name}, no Chromium found");
        return;
    };
    let shots = std::env::var_os("RAPS_SHOT_DIR")
        .map(PathBuf::from)
        .unwrap_or(dir.to_path_buf());
    std::fs::create_dir_all(&shots).unwrap();
    for width in WIDTHS {
        let p = probe(&bin, dir, width);
        let at = format!("{name} at {width} px");
        assert!(p["texts"].as_u64().unwrap() > 0, "{at}: no SVG text: {p}");
        assert_eq!(
            p["overflows"], false,
            "{at}: the page scrolls sideways: {p}"
        );
        assert_eq!(
            p["wide"],
            serde_json::json!([]),
            "{at}: wider than the page: {p}"
        );
        assert_eq!(
            p["overlaps"],
            serde_json::json!([]),
            "{at}: text boxes overlap: {p}"
        );
        if width == 1000 {
            assert_eq!(
                p["small"],
                serde_json::json!([]),
                "{at}: text under 12 px: {p}"
            );
        }
        let height = p["height"].as_u64().unwrap().clamp(900, 30_000);
        let shot = shots.join(format!("{name}-{width}.png"));
        run_chromium(
            &bin,
            &dir.join("report.html"),
            &[
                &format!("--window-size={width},{height}"),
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
}
