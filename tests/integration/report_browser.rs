//! The pipeline's `report.html` in a real browser (issue 21): Debian's
//! Chromium, headless, opens a report the real binary wrote (the pipeline
//! on six of the fixtures' captures) and says what it loaded: every
//! image and animation decoded (natural size above zero), every link
//! resolved (a local file that exists, or an anchor on the page), and
//! the page's text holding every section. A screenshot of the first
//! screen is taken too, the way docs/report-screenshot.png is made from
//! the whole pipeline's report (docs/testing.md).
//!
//! How: Chromium's own `--dump-dom` on a copy of the page with one inline
//! script added before `</body>`, which on the `load` event (fired once
//! every image has loaded or failed) writes what it found into the DOM,
//! hex-encoded JSON; no driver, no Python package.

use crate::common::{ok, poulaine, root, s, tmp};
use std::path::{Path, PathBuf};
use std::process::Command;

/// Debian's Chromium (`apt-get install chromium`; `.ci/run` installs it).
const CHROMIUM: &str = "/usr/bin/chromium";

/// What the inline script reports: per image its `src` and natural size,
/// per link its `href`, the URL the browser resolved it to and, for an
/// anchor, whether the page has it; the headings; the text.
const CHECK: &str = r#"<script>
window.addEventListener('load', () => {
  const images = [...document.images].map(i => ({
    src: i.getAttribute('src'), width: i.naturalWidth, height: i.naturalHeight }));
  const links = [...document.querySelectorAll('a[href]')].map(a => {
    const href = a.getAttribute('href');
    return { href, url: a.href,
      anchor: href.startsWith('#') ? document.getElementById(decodeURIComponent(href.slice(1))) !== null : null };
  });
  const headings = [...document.querySelectorAll('h1, h2, h3')].map(h => h.textContent);
  const json = JSON.stringify({ images, links, headings, text: document.body.innerText });
  const hex = [...new TextEncoder().encode(json)].map(b => b.toString(16).padStart(2, '0')).join('');
  const pre = document.createElement('pre');
  pre.id = 'poulaine-check';
  pre.textContent = hex;
  document.body.appendChild(pre);
});
</script>
"#;

/// Chromium's flags on this machine: headless, no sandbox (root), no GPU,
/// and no network of its own (the network is closed: without these it
/// tries Google's hosts at every start), a fresh profile in `profile`.
fn chromium(profile: &Path) -> Command {
    assert!(
        Path::new(CHROMIUM).is_file(),
        "{CHROMIUM} is missing: apt-get install -y --no-install-recommends chromium chromium-driver (.ci/run does)"
    );
    let mut c = Command::new(CHROMIUM);
    c.args([
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--hide-scrollbars",
    ])
    .arg(format!("--user-data-dir={}", profile.display()));
    c
}

/// `file://` URL of an absolute path.
fn url(path: &Path) -> String {
    format!("file://{}", path.display()).replace(' ', "%20")
}

/// The local path of a resolved `file://` URL (its fragment and query
/// dropped, %XX decoded).
fn local(url: &str) -> Option<PathBuf> {
    let rest = url.strip_prefix("file://")?;
    let rest = rest.split(['#', '?']).next()?;
    let bytes = rest.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' && i + 2 < bytes.len() {
            let h = std::str::from_utf8(&bytes[i + 1..i + 3]).ok()?;
            out.push(u8::from_str_radix(h, 16).ok()?);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    Some(PathBuf::from(String::from_utf8(out).ok()?))
}

#[test]
fn the_report_loads_in_chromium_with_every_image_link_and_section() {
    let work = tmp("report-browser");
    let out = work.join("report");
    let captures: Vec<String> = ["S01_W1", "S01_W2", "S02_W1", "S02_W2", "S03_W1", "S03_W2"]
        .iter()
        .map(|c| {
            root()
                .join(format!("fixtures/walks-gapped/{c}.c3d"))
                .display()
                .to_string()
        })
        .collect();
    let mut args: Vec<&str> = vec!["pipeline"];
    args.extend(captures.iter().map(String::as_str));
    args.extend(["-o", s(&out)]);
    ok(&poulaine(&args));
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    let probe = out.join("report-check.html");
    let body_end = html.rfind("</body>").expect("no </body>");
    std::fs::write(
        &probe,
        format!("{}{CHECK}{}", &html[..body_end], &html[body_end..]),
    )
    .unwrap();
    let dump = chromium(&work.join("profile-dom"))
        .args(["--virtual-time-budget=10000", "--dump-dom"])
        .arg(url(&probe))
        .output()
        .expect("run chromium");
    let dom = String::from_utf8_lossy(&dump.stdout);
    let hex = dom
        .split("<pre id=\"poulaine-check\">")
        .nth(1)
        .and_then(|h| h.split("</pre>").next())
        .unwrap_or_else(|| {
            panic!(
                "the page's script wrote nothing: {}\n{}",
                &dom[..dom.len().min(400)],
                String::from_utf8_lossy(&dump.stderr)
            )
        });
    let bytes: Vec<u8> = (0..hex.len() / 2)
        .map(|k| u8::from_str_radix(&hex[2 * k..2 * k + 2], 16).unwrap())
        .collect();
    let seen: serde_json::Value = serde_json::from_slice(&bytes).unwrap();

    // Every image and animation decoded.
    let images = seen["images"].as_array().unwrap();
    let srcs: Vec<&str> = images.iter().map(|i| i["src"].as_str().unwrap()).collect();
    for i in images {
        assert!(
            i["width"].as_u64().unwrap() > 0 && i["height"].as_u64().unwrap() > 0,
            "not loaded: {i}"
        );
    }
    // The walks among them: each synthesis's animation and strobe, and
    // the validation's median and worst beside their captures.
    for name in [
        "subject3",
        "australopithecus-bent",
        "australopithecus-upright",
    ] {
        for f in ["walk.gif", "walk.svg", "angles.svg", "norms.svg"] {
            let src = format!("synth/{name}/{f}");
            assert!(srcs.contains(&src.as_str()), "{src} not shown: {srcs:?}");
        }
    }
    for f in [
        "validation/median.gif",
        "validation/median.svg",
        "validation/worst.gif",
        "validation/worst.svg",
    ] {
        assert!(srcs.contains(&f), "{f} not shown: {srcs:?}");
    }
    // The side-by-side animation: two rows of 800 x 400.
    let median = images
        .iter()
        .find(|i| i["src"] == "validation/median.gif")
        .unwrap();
    assert_eq!(
        (median["width"].as_u64(), median["height"].as_u64()),
        (Some(800), Some(800))
    );

    // Every link resolves: a file that exists, or an anchor of the page.
    let links = seen["links"].as_array().unwrap();
    let mut anchors = 0;
    for l in links {
        let href = l["href"].as_str().unwrap();
        if href.starts_with('#') {
            assert_eq!(l["anchor"], true, "no anchor {href} on the page");
            anchors += 1;
        } else {
            let path = local(l["url"].as_str().unwrap())
                .unwrap_or_else(|| panic!("{href} leaves the report's folder: {l}"));
            assert!(path.exists(), "{href}: {} does not exist", path.display());
            assert!(path.starts_with(&out), "{href} points outside the report");
        }
    }
    assert!(
        anchors >= 6,
        "{anchors} anchors: the contents line is missing"
    );
    assert!(links.len() > images.len(), "{} links", links.len());

    // The page's text holds every section.
    let text = seen["text"].as_str().unwrap();
    let headings: Vec<&str> = seen["headings"]
        .as_array()
        .unwrap()
        .iter()
        .map(|h| h.as_str().unwrap())
        .collect();
    for section in [
        "poulaine report",
        "At a glance",
        "Gap filling",
        "The database",
        "Poulaines (the paper's Figures 3 and 4)",
        "Speed profile (Figure 5) and the Coons model (Figure 7)",
        "Controlling the speed (Figures 8 and 9)",
        "Validation: each walk left out of the database and synthesised back",
        "Seen beside the capture: the median and the worst walk",
        "Syntheses",
        "subject3",
        "Sweep (subject 3's skeleton and posture)",
    ] {
        assert!(
            headings.contains(&section),
            "no section {section:?}: {headings:?}"
        );
        assert!(text.contains(section), "{section:?} not in the page's text");
    }
    assert!(text.contains("poulaine RMS"), "no error written");

    // The first screen, as a PNG.
    let shot = work.join("report-screenshot.png");
    let o = chromium(&work.join("profile-shot"))
        .args(["--window-size=1280,900", "--virtual-time-budget=5000"])
        .arg(format!("--screenshot={}", shot.display()))
        .arg(url(&out.join("report.html")))
        .output()
        .expect("run chromium");
    let png = std::fs::read(&shot).unwrap_or_else(|e| {
        panic!(
            "no screenshot ({e}): {}",
            String::from_utf8_lossy(&o.stderr)
        )
    });
    assert!(png.starts_with(b"\x89PNG\r\n\x1a\n"));
    // IHDR: width and height, big-endian, at bytes 16..24.
    let size = |k: usize| u32::from_be_bytes(png[k..k + 4].try_into().unwrap());
    assert_eq!((size(16), size(20)), (1280, 900));
}
