//! The report in a real browser (headless Chromium) as a student meets it:
//!
//! - no console messages (the page has no scripts and loads nothing, so any message is an
//!   error), and no network requests: the page is loaded under a Content-Security-Policy that
//!   forbids every external resource (a violation is a console message) and the browser's own
//!   resource timing must list no request;
//! - the one-screen summary lies within the first 1,000 px of a 1280 × 1000 window;
//! - every `<svg>` sits in a figure with a numbered caption naming its `figures/` file, and that
//!   file holds the same drawing;
//! - printed to A4 PDF with every design opened, the report has at most 25 pages (page count by
//!   `pdfinfo` from poppler-utils);
//! - the screenshot is not blank.
//!
//! Needs Debian's `chromium` and `poppler-utils` (`scripts/install-browser.sh`, which `.ci/run`
//! calls). Without them the test says so loudly on stderr and passes: set
//! `SERVOLAB_REQUIRE_BROWSER=1` to make a missing tool a failure instead.

use std::path::{Path, PathBuf};
use std::process::Command as Process;

use assert_cmd::Command;

const MAX_SUMMARY_BOTTOM_PX: f64 = 1000.0;
const MAX_PAGES: usize = 25;

fn found(name: &str, arg: &str) -> bool {
    Process::new(name)
        .arg(arg)
        .output()
        .is_ok_and(|o| o.status.success())
}

fn chromium() -> Option<PathBuf> {
    if let Ok(path) = std::env::var("SERVOLAB_CHROMIUM") {
        return Some(PathBuf::from(path));
    }
    ["chromium", "chromium-browser", "google-chrome"]
        .iter()
        .find(|name| found(name, "--version"))
        .map(PathBuf::from)
}

/// Skips loudly, or fails under `SERVOLAB_REQUIRE_BROWSER=1`.
fn skip(message: &str) {
    if std::env::var("SERVOLAB_REQUIRE_BROWSER").is_ok_and(|v| v == "1") {
        panic!("{message}, and SERVOLAB_REQUIRE_BROWSER=1");
    }
    eprintln!("\n!!!!!!!! SKIPPED {message} (run scripts/install-browser.sh) !!!!!!!!\n");
}

/// Runs Chromium headless on `page` with `extra` arguments; returns (stdout, stderr).
fn headless(browser: &Path, profile: &Path, page: &Path, extra: &[String]) -> (String, String) {
    let out = Process::new(browser)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--hide-scrollbars",
            "--enable-logging=stderr",
            "--v=0",
            "--window-size=1280,1000",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .args(extra)
        .arg(format!("file://{}", page.display()))
        .output()
        .expect("chromium starts");
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "chromium failed: {stderr}");
    (String::from_utf8_lossy(&out.stdout).into_owned(), stderr)
}

/// The page under a policy that forbids every external load, with a script (allowed by its
/// nonce) that records the summary's extent and the number of resources the page fetched.
fn instrumented(html: &str) -> String {
    let policy = "<meta http-equiv=\"Content-Security-Policy\" content=\"default-src 'none'; \
                  style-src 'unsafe-inline'; script-src 'nonce-servolab-test'\">";
    let probe = "<script nonce=\"servolab-test\">\
        const s = document.getElementById('summary').getBoundingClientRect();\
        document.body.dataset.summaryTop = Math.round(s.top + window.scrollY);\
        document.body.dataset.summaryBottom = Math.round(s.bottom + window.scrollY);\
        document.body.dataset.resources = performance.getEntriesByType('resource').length;\
        </script>";
    html.replacen("<head>", &format!("<head>\n{policy}"), 1)
        .replacen("</body>", &format!("{probe}</body>"), 1)
}

fn body_data(dom: &str, name: &str) -> f64 {
    let key = format!("data-{name}=\"");
    let start = dom
        .find(&key)
        .unwrap_or_else(|| panic!("no {key} in the DOM"))
        + key.len();
    dom[start..].split('"').next().unwrap().parse().unwrap()
}

/// The share of pixels that are not (near) white.
fn ink_fraction(png_path: &Path) -> f64 {
    let decoder = png::Decoder::new(std::io::BufReader::new(
        std::fs::File::open(png_path).unwrap(),
    ));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    let channels = info.color_type.samples();
    let pixels = &buf[..info.buffer_size()];
    let inked = pixels
        .chunks(channels)
        .filter(|p| p.iter().take(3).any(|&c| c < 230))
        .count();
    inked as f64 / (pixels.len() / channels) as f64
}

/// Every inline SVG is in a figure whose caption names its file, and the file holds the panel
/// (its content, byte for byte, inside the file's own `<svg>`).
fn check_figure_files(html: &str, out: &Path) {
    let doc = scraper::Html::parse_document(html);
    let all_svgs = doc
        .select(&scraper::Selector::parse("svg").unwrap())
        .count();
    let mut svgs = 0;
    for figure in html.split("<figure class=\"plot\"").skip(1) {
        let figure = &figure[..figure.find("</figure>").expect("a closed figure")];
        let caption = &figure[figure.find("<figcaption>").expect("a caption")..];
        assert!(
            caption.starts_with("<figcaption><b>Figure "),
            "unnumbered caption: {caption}"
        );
        let file = caption
            .split(['[', ',', ']', ' '])
            .find(|w| w.starts_with("figures/") && w.ends_with(".svg"))
            .unwrap_or_else(|| panic!("no figures/ file named in: {caption}"));
        let bytes = std::fs::read_to_string(out.join(file))
            .unwrap_or_else(|e| panic!("{file} named in a caption: {e}"));
        for panel in figure.split("<svg ").skip(1) {
            svgs += 1;
            let panel = format!("<svg {}", &panel[..panel.find("</svg>").unwrap() + 6]);
            let content = servolab_report::plot::svg::content(&panel);
            assert!(
                !content.trim().is_empty() && bytes.contains(content),
                "{file} does not hold an inline panel of its figure"
            );
        }
    }
    assert_eq!(svgs, all_svgs, "an <svg> outside a figure");
    assert!(svgs > 20, "only {svgs} SVG panels");
}

#[test]
fn report_works_in_headless_chromium() {
    let Some(browser) = chromium() else {
        return skip("report_works_in_headless_chromium: no chromium on this machine");
    };
    if !found("pdfinfo", "-v") {
        return skip("report_works_in_headless_chromium: no pdfinfo (poppler-utils)");
    }
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    Command::cargo_bin("servolab")
        .unwrap()
        .args(["run", "--quiet", "--candidates", "16384", "-o"])
        .arg(&out)
        .assert()
        .success();
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    check_figure_files(&html, &out);

    // Console, network and the summary's place, in the page as written.
    let probe = out.join("probe.html");
    std::fs::write(&probe, instrumented(&html)).unwrap();
    let profile = dir.path().join("profile");
    let (dom, log) = headless(&browser, &profile, &probe, &["--dump-dom".into()]);
    let console: Vec<&str> = log.lines().filter(|l| l.contains("CONSOLE")).collect();
    assert!(
        console.is_empty(),
        "console messages:\n{}",
        console.join("\n")
    );
    assert_eq!(
        body_data(&dom, "resources"),
        0.0,
        "the page fetched resources"
    );
    let (top, bottom) = (
        body_data(&dom, "summary-top"),
        body_data(&dom, "summary-bottom"),
    );
    assert!(
        bottom <= MAX_SUMMARY_BOTTOM_PX && top < bottom,
        "the summary spans {top}–{bottom} px, not within the first {MAX_SUMMARY_BOTTOM_PX} px"
    );

    // The first screen, as a student sees it.
    let png = dir.path().join("report.png");
    let page = out.join("report.html");
    headless(
        &browser,
        &profile,
        &page,
        &[format!("--screenshot={}", png.display())],
    );
    let ink = ink_fraction(&png);
    assert!(
        ink > 0.02,
        "the screenshot is blank ({:.4} of pixels inked)",
        ink
    );

    // Printed with every design open.
    let opened = out.join("opened.html");
    std::fs::write(&opened, html.replace("<details ", "<details open ")).unwrap();
    let pdf = dir.path().join("report.pdf");
    headless(
        &browser,
        &profile,
        &opened,
        &[
            "--no-pdf-header-footer".into(),
            format!("--print-to-pdf={}", pdf.display()),
        ],
    );
    let info = Process::new("pdfinfo").arg(&pdf).output().unwrap();
    let info = String::from_utf8_lossy(&info.stdout);
    let pages: usize = info
        .lines()
        .find_map(|l| l.strip_prefix("Pages:"))
        .and_then(|n| n.trim().parse().ok())
        .unwrap_or_else(|| panic!("no page count from pdfinfo: {info}"));
    assert!(info.contains("(A4)"), "not A4: {info}");
    eprintln!("summary at {top}–{bottom} px; {pages} A4 pages printed with every design open");
    assert!(
        (1..=MAX_PAGES).contains(&pages),
        "{pages} pages printed, at most {MAX_PAGES}"
    );
}
