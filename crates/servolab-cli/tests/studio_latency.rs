//! The studio's drag latency in headless Chromium, driven over the DevTools protocol: from a
//! pointer move on the lead's zero to all panels redrawn (the model simulation, the rig run,
//! the root locus, Bode and the figures together), held to the targets, median ≤ 30 ms
//! and 95th percentile ≤ 80 ms, after [`WARM_UP_STEPS`] warm-up moves, over rounds of
//! [`DRAG_STEPS`] moves: the best of up to [`ATTEMPTS`] rounds must meet both, and every round
//! is printed with the part of the time until the answer was parsed.
//!
//! **Isolation.** This file is a test binary of its own holding this one test (beside it only
//! the DevTools client's base64 unit test, which ends in microseconds while this test is still
//! making its run folder), so under `cargo test --workspace`, which runs the test binaries one
//! after another and only the tests inside one binary side by side, nothing else of the suite
//! runs beside the measurement: the studio's other browser tests are in `studio_browser.rs`, a
//! separate binary. The machine's other load is not the suite's to control.
//!
//! Needs Chromium (`scripts/install-browser.sh`); without it the test skips loudly, and fails
//! under `SERVOLAB_REQUIRE_BROWSER=1`.

#[path = "common/cdp.rs"]
mod cdp;
mod common;
#[path = "common/studio.rs"]
mod studio;

use studio::{DRAG, MEDIAN_TARGET_MS, P95_TARGET_MS, Round, drag, grab_zero};

const WARM_UP_STEPS: usize = 5;
const DRAG_STEPS: usize = DRAG;
/// Rounds of DRAG_STEPS moves measured at most; one must meet the targets.
const ATTEMPTS: usize = 3;

#[test]
fn studio_drag_latency_in_headless_chromium() {
    let Some(browser) = cdp::chromium() else {
        return cdp::skip("studio_drag_latency_in_headless_chromium: no chromium");
    };
    let dir = tempfile::tempdir().unwrap();
    let (_server, mut page, _out) = studio::open_on_run(&browser, dir.path());
    let (x0, y0, _) = grab_zero(&mut page);
    // A few moves to warm up (the first answers build the server's and the page's caches),
    // then rounds of DRAG_STEPS moves, left and back right: a round on a machine busy with
    // other work may miss the targets, so up to ATTEMPTS rounds are measured and the best one
    // is held to them.
    let mut x = x0;
    drag(&mut page, &mut x, y0, -1.0, WARM_UP_STEPS);
    let mut rounds: Vec<Round> = Vec::new();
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
