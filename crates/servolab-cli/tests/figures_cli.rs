//! `--svg FILE` and `--figure-csv FILE` on rlocus, bode, margins, simulate, lab evaluate and
//! trajectory: the SVG (parsed) holds the expected panels and series, its data file holds the
//! points of the command's own JSON output (a second path to the same numbers), a figure never
//! overwrites an input file, and every SVG renders in headless Chromium (not blank, no errors).

#[path = "common/cdp.rs"]
mod cdp;
mod common;

use std::collections::BTreeMap;
use std::path::Path;

use common::{json, run_fails, run_ok};

/// The rows of a figure CSV by series name: (panel, x, y).
fn series(csv: &str) -> BTreeMap<String, Vec<(usize, f64, f64)>> {
    let mut reader = csv::Reader::from_reader(csv.as_bytes());
    let mut out: BTreeMap<String, Vec<(usize, f64, f64)>> = BTreeMap::new();
    for row in reader.records() {
        let row = row.unwrap();
        let num = |i: usize| row[i].parse::<f64>().unwrap_or(f64::NAN);
        out.entry(row[3].to_string())
            .or_default()
            .push((row[0].parse().unwrap(), num(4), num(5)));
    }
    out
}

/// The texts of the SVG's `<text>` elements.
fn texts(svg: &str) -> Vec<String> {
    let doc = scraper::Html::parse_fragment(svg);
    let selector = scraper::Selector::parse("text").unwrap();
    doc.select(&selector)
        .map(|t| t.text().collect::<String>().trim().to_string())
        .collect()
}

/// Runs `servolab args… --svg D/name.svg --figure-csv D/name.csv`; returns (svg, csv, stdout).
fn figure(dir: &Path, name: &str, args: &[&str]) -> (String, String, String) {
    let svg = dir.join(format!("{name}.svg"));
    let csv = dir.join(format!("{name}.csv"));
    let mut all: Vec<&str> = args.to_vec();
    let (s, c) = (svg.to_str().unwrap(), csv.to_str().unwrap());
    all.extend(["--svg", s, "--figure-csv", c]);
    let stdout = run_ok(&all);
    (
        std::fs::read_to_string(&svg).unwrap(),
        std::fs::read_to_string(&csv).unwrap(),
        stdout,
    )
}

const LEAD: [&str; 8] = [
    "--controller",
    "lead",
    "--param",
    "a=-0.3",
    "--param",
    "b=-0.94",
    "--param",
    "K=0.038",
];

#[test]
fn simulate_figure_holds_the_simulated_samples() {
    let dir = tempfile::tempdir().unwrap();
    let mut args = vec!["simulate", "--json", "--samples"];
    args.extend(LEAD);
    let (svg, csv, stdout) = figure(dir.path(), "simulate", &args);
    let out = json(&stdout);
    let series = series(&csv);
    // Tracking (panel 1): every one of the 126 samples of y, equal to --samples' y to the CSV's
    // six significant digits.
    let y: Vec<f64> = out["samples"]["output_counts"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let drawn: Vec<f64> = series["predicted"]
        .iter()
        .filter(|p| p.0 == 1)
        .map(|p| p.2)
        .collect();
    assert_eq!(drawn.len(), 126);
    for (d, y) in drawn.iter().zip(&y) {
        assert!((d - y).abs() <= 1e-5 * y.abs().max(1.0), "{d} vs {y}");
    }
    assert!(series.contains_key("r"));
    assert!(series.contains_key("guide: +4 V") && series.contains_key("guide: −4 V"));
    let t = texts(&svg);
    for title in ["lead tracking", "error", "command"] {
        assert!(t.iter().any(|x| x == title), "no '{title}' in {t:?}");
    }
}

#[test]
fn rlocus_figure_holds_the_locus_and_the_closed_loop_poles() {
    let dir = tempfile::tempdir().unwrap();
    let mut args = vec!["rlocus", "--json"];
    args.extend(LEAD);
    let (svg, csv, stdout) = figure(dir.path(), "rlocus", &args);
    let series = series(&csv);
    for name in [
        "open-loop poles",
        "zeros",
        "closed-loop poles",
        "unit circle",
    ] {
        assert!(series.contains_key(name), "no {name}: {:?}", series.keys());
    }
    // The closed-loop poles drawn are those of the lead at K = 0.038: the roots of
    // den + K num of D(z)G(z), as `servolab margins` reports the loop stable with them, and
    // the locus passes through them (each is within 0.02 of a locus point).
    let poles: Vec<(f64, f64)> = series["closed-loop poles"]
        .iter()
        .filter(|p| p.0 == 1)
        .map(|p| (p.1, p.2))
        .collect();
    assert_eq!(poles.len(), 3, "{poles:?}");
    let out = json(&stdout);
    let branches: Vec<(f64, f64)> = out["locus"]["poles"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|row| row.as_array().unwrap().clone())
        .map(|z| (z[0].as_f64().unwrap(), z[1].as_f64().unwrap()))
        .collect();
    for (re, im) in &poles {
        assert!(re.hypot(*im) < 1.0, "an unstable pole {re} {im}");
        let near = branches
            .iter()
            .map(|(r, i)| (r - re).hypot(i - im))
            .fold(f64::INFINITY, f64::min);
        assert!(near < 0.02, "pole {re}+{im}j is {near} from the locus");
    }
    let t = texts(&svg);
    assert!(t.iter().any(|x| x == "lead root locus"), "{t:?}");
    assert!(t.iter().any(|x| x.starts_with("ωn=")) && t.iter().any(|x| x.starts_with("ζ=")));
}

#[test]
fn bode_and_margins_figures_mark_the_margins() {
    let dir = tempfile::tempdir().unwrap();
    let mut args = vec!["margins", "--json"];
    args.extend(LEAD);
    let (svg, csv, stdout) = figure(dir.path(), "margins", &args);
    let m = json(&stdout);
    let series = series(&csv);
    let pm = m["phase_margin"]["phase_margin_deg"].as_f64().unwrap();
    let wc = m["phase_margin"]["gain_crossover_rad_s"].as_f64().unwrap();
    let label = format!("guide: PM {}°", servolab_report::format::number(pm, 3));
    let guide = &series
        .get(&label)
        .unwrap_or_else(|| panic!("no {label}: {:?}", series.keys()))[0];
    assert!((guide.1 - wc).abs() <= 1e-5 * wc);
    assert!(series.contains_key("|L|") && series.contains_key("|T|") && series.contains_key("∠L"));
    assert!(texts(&svg).iter().any(|x| x == "phase of L"));
    let mut args = vec!["bode", "--json", "--points", "50"];
    args.extend(LEAD);
    let (_, csv, stdout) = figure(dir.path(), "bode", &args);
    let b = json(&stdout);
    // |L| at the lowest frequency, drawn and printed.
    let first_db = b["response"]["magnitude_db"][0].as_f64().unwrap();
    let drawn = self::series(&csv)["|L|"][0].2;
    assert!(
        (drawn - first_db).abs() <= 1e-5 * first_db.abs(),
        "{drawn} vs {first_db}"
    );
}

#[test]
fn lab_evaluate_and_trajectory_figures() {
    let dir = tempfile::tempdir().unwrap();
    let mut args = vec!["lab", "evaluate", "--json", "--samples"];
    args.extend(LEAD);
    let (_, csv, stdout) = figure(dir.path(), "lab", &args);
    let out = json(&stdout);
    let e: Vec<f64> = out["samples"]["error_counts"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let drawn: Vec<f64> = series(&csv)["rig"]
        .iter()
        .filter(|p| p.0 == 2)
        .map(|p| p.2)
        .collect();
    assert_eq!(drawn.len(), e.len());
    for (d, e) in drawn.iter().zip(&e) {
        assert!((d - e).abs() <= 1e-5 * e.abs().max(1.0), "{d} vs {e}");
    }
    let (svg, csv, _) = figure(dir.path(), "trajectory", &["trajectory", "--json"]);
    let s = series(&csv);
    assert_eq!(s["position r"].len(), 126);
    let peak = s["velocity ṙ"]
        .iter()
        .map(|p| p.2.abs())
        .fold(0.0f64, f64::max);
    // DOMAIN.md: the reference's peak velocity is 1500 counts/s, reached at the samples by the
    // 2 s move at its midpoint t = 2.0 s (3/2 · 2000 counts / 2 s).
    assert!((peak - 1500.0).abs() < 1e-6, "{peak}");
    assert!(texts(&svg).iter().any(|x| x == "Velocity"));
}

#[test]
fn a_figure_never_overwrites_an_input() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("gpslead.m");
    std::fs::write(
        &file,
        "% lead\ndisp('rms error = 10 counts');\na = -0.3;\nb = -0.94;\nK = 0.038;\n",
    )
    .unwrap();
    let before = std::fs::read(&file).unwrap();
    let f = file.to_str().unwrap();
    run_fails(
        &["simulate", "--controller-file", f, "--svg", f],
        "would overwrite the input file",
    );
    run_fails(
        &["lab", "evaluate", f, "--figure-csv", f],
        "would overwrite the input file",
    );
    assert_eq!(std::fs::read(&file).unwrap(), before);
}

#[test]
fn figures_render_in_headless_chromium() {
    let Some(browser) = cdp::chromium() else {
        return cdp::skip("figures_render_in_headless_chromium: no chromium on this machine");
    };
    let dir = tempfile::tempdir().unwrap();
    let cases: [(&str, Vec<&str>); 4] = [
        ("rlocus", vec!["rlocus"]),
        ("bode", vec!["bode"]),
        ("simulate", vec!["simulate"]),
        ("trajectory", vec!["trajectory"]),
    ];
    for (name, args) in cases {
        let (svg, _, _) = figure(dir.path(), name, &args);
        let path = dir.path().join(format!("{name}.svg"));
        let profile = dir.path().join(format!("profile-{name}"));
        let url = format!("file://{}", path.display());
        let mut page = cdp::Browser::open(&browser, &profile, &url, (1000, 700));
        page.wait_for(
            "document.readyState === 'complete'",
            std::time::Duration::from_secs(30),
        );
        let size = page.eval(
            "(() => { const r = document.documentElement.getBoundingClientRect(); return [r.width, r.height]; })()",
        );
        assert!(size[0].as_f64().unwrap() > 300.0, "{name}: {size}");
        let ink = cdp::ink_fraction(&page.screenshot());
        assert!(ink > 0.01, "{name}.svg renders blank ({ink:.4} inked)");
        assert!(page.errors().is_empty(), "{name}: {:?}", page.errors());
        assert!(svg.starts_with("<?xml"));
    }
}
