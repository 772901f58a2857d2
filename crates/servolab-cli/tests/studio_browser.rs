//! `servolab studio` in headless Chromium, driven over the DevTools protocol as a student uses
//! it: the page loads the run's first design (the lead), the lead's zero is dragged on the root
//! locus, the RMS on the model and on the rig, the margins and every panel change; the design
//! is saved as a `.m`, and `servolab lab evaluate` of that file reproduces the rig RMS and the
//! predicted RMS the page showed, and the design file says the design was made by hand. The
//! drag's latency (change to all panels redrawn) is held to the targets (median ≤ 30 ms,
//! 95th percentile ≤ 80 ms) after a warm-up, over rounds of [`DRAG_STEPS`] moves: the best of
//! up to [`ATTEMPTS`] rounds must meet both (a round on a machine busy with other work may not),
//! and every round is printed with the part of the time until the answer was parsed.
//!
//! Needs Chromium (`scripts/install-browser.sh`); without it the test skips loudly, and fails
//! under `SERVOLAB_REQUIRE_BROWSER=1`. `SERVOLAB_STUDIO_SCREENSHOT=FILE` keeps the screenshot.

#[path = "common/cdp.rs"]
mod cdp;
mod common;

use std::io::{BufRead, BufReader};
use std::process::{Child, Command, Stdio};
use std::time::Duration;

use serde_json::Value;

const MEDIAN_TARGET_MS: f64 = 30.0;
const P95_TARGET_MS: f64 = 80.0;
const WARM_UP_STEPS: usize = 5;
const DRAG_STEPS: usize = 40;
/// Rounds of DRAG_STEPS moves measured at most; one must meet the targets.
const ATTEMPTS: usize = 3;

struct Server(Child);

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// Starts `servolab studio --from DIR --port 0` and returns it with its URL.
fn studio(from: &std::path::Path, cwd: &std::path::Path) -> (Server, String) {
    let mut child = Command::new(assert_cmd::cargo::cargo_bin("servolab"))
        .args(["studio", "--port", "0", "--from"])
        .arg(from)
        .current_dir(cwd)
        .stdout(Stdio::piped())
        .spawn()
        .expect("the studio starts");
    let stdout = child.stdout.take().unwrap();
    let mut lines = BufReader::new(stdout).lines();
    let line = lines.next().unwrap().unwrap();
    // Keep reading, so the studio never writes into a closed pipe.
    std::thread::spawn(move || for _ in lines {});
    let url = line
        .split_whitespace()
        .find(|w| w.starts_with("http://127.0.0.1:"))
        .unwrap_or_else(|| panic!("no URL in: {line}"))
        .to_string();
    (Server(child), url)
}

fn figures(page: &mut cdp::Browser) -> Value {
    page.eval(
        "(() => { const v = (id) => Number(document.getElementById(id).dataset.value); \
         return { rms_model: v('rms-model'), rms_rig: v('rms-rig'), gm: v('gm'), pm: v('pm'), \
         locus: document.getElementById('root-locus').innerHTML.length, \
         bode: document.getElementById('bode').innerHTML, run: document.getElementById('run').innerHTML, \
         step: document.getElementById('step').innerHTML, controller: studio.controller }; })()",
    )
}

fn percentile(sorted: &[f64], q: f64) -> f64 {
    let i = ((sorted.len() - 1) as f64 * q).round() as usize;
    sorted[i]
}

#[test]
fn studio_drag_save_and_evaluate_in_headless_chromium() {
    let Some(browser) = cdp::chromium() else {
        return cdp::skip("studio_drag_save_and_evaluate_in_headless_chromium: no chromium");
    };
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    common::servolab()
        .args(["run", "--quiet", "--candidates", "16384", "-o"])
        .arg(&out)
        .assert()
        .success();
    let (_server, url) = studio(&out, dir.path());
    let mut page = cdp::Browser::open(&browser, &dir.path().join("profile"), &url, (1400, 1000));
    page.wait_for(
        "document.body.dataset.ready === '1'",
        Duration::from_secs(60),
    );
    let before = figures(&mut page);
    assert_eq!(before["controller"]["kind"], "lead", "{before}");
    assert!(
        before["rms_model"].as_f64().unwrap() > 0.0 && before["rms_rig"].as_f64().unwrap() > 0.0
    );

    // The lead's zero: its handle in the view near z = 1 (panel 1) if it shows there.
    let start = page.eval(
        "(() => { const h = document.querySelector('#root-locus .handle.zero[data-panel=\"1\"]') \
         || document.querySelector('#root-locus .handle.zero'); const r = h.getBoundingClientRect(); \
         h.dispatchEvent(new PointerEvent('pointerdown', { bubbles: true, clientX: r.x + 7, clientY: r.y + 7 })); \
         return [r.x + 7, r.y + 7, Number(h.dataset.panel)]; })()",
    );
    let panel = start[2].as_u64().unwrap();
    let (x0, y0) = (start[0].as_f64().unwrap(), start[1].as_f64().unwrap());
    // A few moves to warm up (the first answers build the server's and the page's caches),
    // then rounds of DRAG_STEPS moves, left and back right: a round on a machine busy with
    // other work may miss the targets, so up to ATTEMPTS rounds are measured and the best one
    // is held to them.
    let mut x = x0;
    drag(&mut page, &mut x, y0, -1.0, WARM_UP_STEPS);
    let mut rounds = Vec::new();
    for attempt in 0..ATTEMPTS {
        let direction = if attempt % 2 == 0 { -1.0 } else { 1.0 };
        let round = drag(&mut page, &mut x, y0, direction, DRAG_STEPS);
        let met = round.met();
        eprintln!("studio drag latency, round {}: {round}", attempt + 1);
        rounds.push(round);
        if met {
            break;
        }
    }
    page.eval("window.dispatchEvent(new PointerEvent('pointerup', {}))");
    let after = figures(&mut page);
    for key in ["rms_model", "rms_rig", "pm"] {
        assert_ne!(before[key], after[key], "{key} did not change: {after}");
    }
    for key in ["bode", "run", "step"] {
        assert_ne!(before[key], after[key], "the {key} panels did not change");
    }
    // The zero went where the pointer went (b = −zero): the pixels moved to the left times the
    // panel's z per pixel (its axis transform), to a pixel.
    let moved =
        after["controller"]["b"].as_f64().unwrap() - before["controller"]["b"].as_f64().unwrap();
    let z_per_px = page.eval(&format!(
        "(() => {{ const t = studio.last.panels.root_locus_transforms[{panel}]; \
         return (t.x_range[1] - t.x_range[0]) / (t.x_px[1] - t.x_px[0]); }})()"
    ));
    let z_per_px = z_per_px.as_f64().unwrap();
    let expected = (x0 - x) * z_per_px;
    assert!(
        expected > 0.0 && (moved - expected).abs() <= z_per_px,
        "b went from {} to {} (expected a change of {expected})",
        before["controller"]["b"],
        after["controller"]["b"]
    );
    assert_eq!(
        before["controller"]["a"], after["controller"]["a"],
        "only the zero moved"
    );
    assert!(page.errors().is_empty(), "page errors: {:?}", page.errors());

    // Undo goes back to the loaded design, redo to the dragged one.
    page.eval("document.getElementById('undo').click()");
    page.wait_for(
        &format!("studio.controller.b === {}", before["controller"]["b"]),
        Duration::from_secs(30),
    );
    page.eval("document.getElementById('redo').click()");
    page.wait_for(
        &format!("studio.controller.b === {}", after["controller"]["b"]),
        Duration::from_secs(30),
    );

    // Save the .m beside the run, in a folder of its own, and evaluate it on the rig.
    let saved_dir = dir.path().join("saved");
    page.eval(&format!(
        "(() => {{ document.getElementById('initials').value = 'st'; \
         document.getElementById('folder').value = {}; document.getElementById('save').click(); }})()",
        serde_json::to_string(saved_dir.to_str().unwrap()).unwrap()
    ));
    page.wait_for("!!document.body.dataset.saved", Duration::from_secs(30));
    let m_file = saved_dir.join("stlead.m");
    // Dragged by hand since it was loaded: the design file says so.
    let design: Value =
        serde_json::from_str(&std::fs::read_to_string(saved_dir.join("stlead.json")).unwrap())
            .unwrap();
    assert_eq!(design["method"], "by_hand", "{design}");
    let shown = figures(&mut page);
    // The run's data came from the virtual rig: the studio runs on that rig (its sidecar) and
    // says so, and `lab evaluate --rig` of the sidecar is the same rig.
    let sidecar = out.join("data.rig.json");
    let words = page.eval("document.getElementById('rig-words').textContent");
    assert!(
        words.as_str().unwrap().contains(&format!(
            "the rig that made the data ({})",
            sidecar.display()
        )),
        "{words}"
    );
    let lab = common::run_ok(&[
        "lab",
        "evaluate",
        m_file.to_str().unwrap(),
        "--rig",
        sidecar.to_str().unwrap(),
        "--json",
    ]);
    let lab: Value = serde_json::from_str(&lab).unwrap();
    let rig = lab["rms_error_counts"].as_f64().unwrap();
    let predicted = lab["predicted_rms_error_counts"].as_f64().unwrap();
    // The .m states every parameter to its shortest round-trip form: the same run, the same
    // figures (to rounding of the sums, 1e-9 relative).
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * b.abs();
    assert!(
        close(rig, shown["rms_rig"].as_f64().unwrap()),
        "rig {rig} vs {}",
        shown["rms_rig"]
    );
    assert!(
        close(predicted, shown["rms_model"].as_f64().unwrap()),
        "predicted {predicted} vs {}",
        shown["rms_model"]
    );

    let png = page.screenshot();
    if let Ok(path) = std::env::var("SERVOLAB_STUDIO_SCREENSHOT") {
        std::fs::write(path, &png).unwrap();
    }
    assert!(
        cdp::ink_fraction(&png) > 0.02,
        "the studio screenshot is blank"
    );
    assert!(page.errors().is_empty(), "page errors: {:?}", page.errors());
    let best = rounds
        .iter()
        .min_by(|a, b| a.median_ms.total_cmp(&b.median_ms))
        .unwrap();
    assert!(
        rounds.iter().any(Round::met),
        "no round of {DRAG_STEPS} moves met the targets (median ≤ {MEDIAN_TARGET_MS} ms, 95th \
         percentile ≤ {P95_TARGET_MS} ms); the best: {best}"
    );
}

/// One round of drag moves: the latency of each (change to all panels redrawn) and the part
/// until the answer was parsed.
struct Round {
    median_ms: f64,
    p95_ms: f64,
    answer_median_ms: f64,
    moves: usize,
}

impl Round {
    fn met(&self) -> bool {
        self.median_ms <= MEDIAN_TARGET_MS && self.p95_ms <= P95_TARGET_MS
    }
}

impl std::fmt::Display for Round {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} moves (change to all panels redrawn: model + rig + locus + Bode + figures): \
             median {:.1} ms, 95th percentile {:.1} ms, of which until the answer was parsed \
             median {:.1} ms (targets {MEDIAN_TARGET_MS} / {P95_TARGET_MS} ms: {})",
            self.moves,
            self.median_ms,
            self.p95_ms,
            self.answer_median_ms,
            if self.met() { "met" } else { "NOT MET" }
        )
    }
}

/// `steps` pointer moves of one pixel each in `direction` from `x`, each waiting for its
/// panels; the round's latencies.
fn drag(page: &mut cdp::Browser, x: &mut f64, y: f64, direction: f64, steps: usize) -> Round {
    let first = page.eval("studio.timings.length").as_u64().unwrap() as usize;
    for _ in 0..steps {
        *x += direction;
        page.eval(&format!(
            "(async () => {{ const n = studio.evaluations; \
             window.dispatchEvent(new PointerEvent('pointermove', {{ clientX: {x}, clientY: {y} }})); \
             const t = performance.now(); \
             while (studio.evaluations === n && performance.now() - t < 20000) \
               await new Promise((r) => setTimeout(r, 1)); }})()",
            x = *x
        ));
    }
    let mut values = |name: &str| -> Vec<f64> {
        let mut v: Vec<f64> = page.eval(name).as_array().unwrap()[first..]
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        v.sort_by(f64::total_cmp);
        v
    };
    let (all, answered) = (values("studio.timings"), values("studio.answerTimings"));
    assert_eq!(all.len(), steps, "each move redrew the panels once");
    Round {
        median_ms: percentile(&all, 0.5),
        p95_ms: percentile(&all, 0.95),
        answer_median_ms: percentile(&answered, 0.5),
        moves: steps,
    }
}
