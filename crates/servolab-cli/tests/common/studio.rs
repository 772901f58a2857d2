#![allow(dead_code)]
//! What the studio's browser tests share: a run folder to start from, `servolab studio` started
//! on it, the page's figures, and drag moves with their latency (change to all panels redrawn).

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::Duration;

use serde_json::Value;

use crate::cdp;

/// The latency targets, ms.
pub const MEDIAN_TARGET_MS: f64 = 30.0;
/// The 95th-percentile target, ms.
pub const P95_TARGET_MS: f64 = 80.0;
/// Moves in one round of the latency measurement.
pub const DRAG: usize = 40;

/// A running `servolab studio`, ended when dropped.
pub struct Server(Child);

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// `servolab run --quiet --candidates 16384 -o DIR`: a run folder with Part I and Part II
/// designs, data from the virtual rig and its sidecar.
pub fn run_folder(out: &Path) {
    crate::common::servolab()
        .args(["run", "--quiet", "--candidates", "16384", "-o"])
        .arg(out)
        .assert()
        .success();
}

/// Starts `servolab studio --from DIR --port 0` in `cwd` and returns it with its URL.
pub fn studio(from: &Path, cwd: &Path) -> (Server, String) {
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

/// A run folder `dir/out`, the studio started on it in `dir` and a page (1400 × 1000) open on
/// it with the run's first design shown: the server, the page and the run folder.
pub fn open_on_run(browser: &Path, dir: &Path) -> (Server, cdp::Browser, PathBuf) {
    let out = dir.join("out");
    run_folder(&out);
    let (server, url) = studio(&out, dir);
    let mut page = cdp::Browser::open(browser, &dir.join("profile"), &url, (1400, 1000));
    page.wait_for(
        "document.body.dataset.ready === '1'",
        Duration::from_secs(60),
    );
    (server, page, out)
}

/// Sets the initials to `st` and the folder to `folder`, presses save, and waits for the
/// page to say it saved.
pub fn save(page: &mut cdp::Browser, folder: &Path) {
    page.eval(&format!(
        "(() => {{ document.getElementById('initials').value = 'st'; \
         document.getElementById('folder').value = {}; document.getElementById('save').click(); }})()",
        serde_json::to_string(folder.to_str().unwrap()).unwrap()
    ));
    page.wait_for("!!document.body.dataset.saved", Duration::from_secs(30));
}

/// The headline figures, the panels' SVG and the controller the page shows.
pub fn figures(page: &mut cdp::Browser) -> Value {
    page.eval(
        "(() => { const v = (id) => Number(document.getElementById(id).dataset.value); \
         return { rms_model: v('rms-model'), rms_rig: v('rms-rig'), gm: v('gm'), pm: v('pm'), \
         locus: document.getElementById('root-locus').innerHTML.length, \
         poles: document.getElementById('ss-poles').innerHTML, \
         ss_bode: document.getElementById('ss-bode').innerHTML, \
         ss_bode_shown: !document.getElementById('ss-bode').hidden, \
         bode: document.getElementById('bode').innerHTML, run: document.getElementById('run').innerHTML, \
         step: document.getElementById('step').innerHTML, controller: studio.controller, \
         spec: studio.ss.spec, table: document.getElementById('table').innerText }; })()",
    )
}

/// The `q` quantile of sorted values (nearest rank).
pub fn percentile(sorted: &[f64], q: f64) -> f64 {
    let i = ((sorted.len() - 1) as f64 * q).round() as usize;
    sorted[i]
}

/// Presses the pointer on the lead's zero (its handle in the view near z = 1 if it shows
/// there): the pointer's place and the panel.
pub fn grab_zero(page: &mut cdp::Browser) -> (f64, f64, u64) {
    let start = page.eval(
        "(() => { const h = document.querySelector('#root-locus .handle.zero[data-panel=\"1\"]') \
         || document.querySelector('#root-locus .handle.zero'); const r = h.getBoundingClientRect(); \
         h.dispatchEvent(new PointerEvent('pointerdown', { bubbles: true, clientX: r.x + 7, clientY: r.y + 7 })); \
         return [r.x + 7, r.y + 7, Number(h.dataset.panel)]; })()",
    );
    (
        start[0].as_f64().unwrap(),
        start[1].as_f64().unwrap(),
        start[2].as_u64().unwrap(),
    )
}

/// One round of drag moves: the latency of each (change to all panels redrawn) and the part
/// until the answer was parsed.
pub struct Round {
    pub median_ms: f64,
    pub p95_ms: f64,
    pub answer_median_ms: f64,
    pub moves: usize,
}

impl Round {
    /// Whether the round meets both targets.
    pub fn met(&self) -> bool {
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
pub fn drag(page: &mut cdp::Browser, x: &mut f64, y: f64, direction: f64, steps: usize) -> Round {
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

/// `servolab lab evaluate FILE --rig SIDECAR --json`: the rig's RMS and the file's predicted
/// RMS.
pub fn lab_evaluate(file: &Path, sidecar: &Path) -> (f64, f64) {
    let lab = crate::common::run_ok(&[
        "lab",
        "evaluate",
        file.to_str().unwrap(),
        "--rig",
        sidecar.to_str().unwrap(),
        "--json",
    ]);
    let lab: Value = serde_json::from_str(&lab).unwrap();
    (
        lab["rms_error_counts"].as_f64().unwrap(),
        lab["predicted_rms_error_counts"].as_f64().unwrap(),
    )
}

/// Whether `a` and `b` agree to 1e-9 relative (the same run, to rounding of the sums).
pub fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * b.abs()
}
