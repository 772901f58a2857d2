//! `servolab studio` in headless Chromium, driven over the DevTools protocol as a student uses
//! it.
//!
//! Part I: the page loads the run's first design (the lead), the lead's zero is dragged on the
//! root locus, the RMS on the model and on the rig, the margins and every panel change; undo
//! and redo; the design is saved as a `.m`, and `servolab lab evaluate` of that file reproduces
//! the rig RMS and the predicted RMS the page showed, and the design file says the design was
//! made by hand.
//!
//! Part II: the page loads the run's state-space design with trajectory feed-forward with the
//! figures `servolab run` wrote for it in `summary.json` (predicted and on the rig) and the Bode
//! diagram of its loop broken at the plant input with the headline's PM, the controller's ωn is
//! changed, the figures and panels (Bode's included) change, the design is saved as its lab
//! file and `servolab lab evaluate` of that file reproduces the figures shown.
//!
//! The drag's latency is measured in `studio_latency.rs`, a test binary of its own, so that
//! nothing of this file runs beside it.
//!
//! Needs Chromium (`scripts/install-browser.sh`); without it the tests skip loudly, and fail
//! under `SERVOLAB_REQUIRE_BROWSER=1`. `SERVOLAB_STUDIO_SCREENSHOT=FILE` keeps the Part I
//! screenshot.

#[path = "common/cdp.rs"]
mod cdp;
mod common;
#[path = "common/studio.rs"]
mod studio;

use std::time::Duration;

use serde_json::Value;
use studio::{close, drag, figures, grab_zero, lab_evaluate};

/// Moves of the Part I drag.
const DRAG_STEPS: usize = 12;

#[test]
fn studio_part_one_drag_save_and_evaluate_in_headless_chromium() {
    let Some(browser) = cdp::chromium() else {
        return cdp::skip(
            "studio_part_one_drag_save_and_evaluate_in_headless_chromium: no chromium",
        );
    };
    let dir = tempfile::tempdir().unwrap();
    let (_server, mut page, out) = studio::open_on_run(&browser, dir.path());
    let before = figures(&mut page);
    assert_eq!(before["controller"]["kind"], "lead", "{before}");
    assert!(
        before["rms_model"].as_f64().unwrap() > 0.0 && before["rms_rig"].as_f64().unwrap() > 0.0
    );

    let (x0, y0, panel) = grab_zero(&mut page);
    let mut x = x0;
    drag(&mut page, &mut x, y0, -1.0, DRAG_STEPS);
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
    studio::save(&mut page, &saved_dir);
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
    let (rig, predicted) = lab_evaluate(&m_file, &sidecar);
    // The .m states every parameter to its shortest round-trip form: the same run, the same
    // figures (to rounding of the sums, 1e-9 relative).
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
}

/// Waits until the page has shown `n` evaluations or more.
fn wait_evaluations(page: &mut cdp::Browser, n: u64) {
    page.wait_for(
        &format!("studio.evaluations >= {n} && !studio.inflight"),
        Duration::from_secs(60),
    );
}

fn evaluations(page: &mut cdp::Browser) -> u64 {
    page.eval("studio.evaluations").as_u64().unwrap()
}

#[test]
fn studio_part_two_state_space_in_headless_chromium() {
    let Some(browser) = cdp::chromium() else {
        return cdp::skip("studio_part_two_state_space_in_headless_chromium: no chromium");
    };
    let dir = tempfile::tempdir().unwrap();
    let (_server, mut page, out) = studio::open_on_run(&browser, dir.path());
    // The run's figures of its Part II design with trajectory feed-forward.
    let name = "pole placement, feed-forward";
    let summary: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let row = summary["designs"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["structure"]["name"] == name)
        .unwrap_or_else(|| panic!("no {name} in summary.json"));

    let n = evaluations(&mut page);
    page.eval(
        "(() => { const p = document.getElementById('part'); p.value = 'ss'; \
         p.dispatchEvent(new Event('change')); })()",
    );
    wait_evaluations(&mut page, n + 1);
    let n = evaluations(&mut page);
    page.eval(&format!(
        "(() => {{ const s = document.getElementById('ss-designs'); \
         s.value = [...s.options].find((o) => o.textContent === {name:?}).value; \
         document.getElementById('ss-load').click(); }})()"
    ));
    wait_evaluations(&mut page, n + 1);
    let note = page.eval("document.getElementById('ss-note').textContent");
    assert!(
        !note
            .as_str()
            .unwrap()
            .contains("does not design the file's gains again"),
        "the run's structure should design its file again: {note}"
    );
    let before = figures(&mut page);
    assert_eq!(
        before["spec"]["feedforward"], "trajectory",
        "{}",
        before["spec"]
    );
    // The run wrote these figures for this design; the studio designs it again from its
    // structure and runs it on the same model and rig.
    for (shown, run) in [
        ("rms_model", "predicted_rms_error_counts"),
        ("rms_rig", "lab_rms_error_counts"),
    ] {
        assert!(
            close(before[shown].as_f64().unwrap(), row[run].as_f64().unwrap()),
            "{shown} {} vs the run's {run} {}",
            before[shown],
            row[run]
        );
    }
    assert!(
        before["poles"]
            .as_str()
            .unwrap()
            .contains("poles near z = 1")
    );
    // The Bode diagram of the loop broken at the plant input, shown in Part II with the
    // headline's PM on its phase-margin guide.
    let ss_bode = before["ss_bode"].as_str().unwrap();
    let pm = servolab_report::format::number(before["pm"].as_f64().unwrap(), 3);
    assert!(
        before["ss_bode_shown"] == true
            && ss_bode.contains("loop broken at the plant input")
            && ss_bode.contains(&format!("PM {pm}°")),
        "the Part II Bode panel: shown {}, PM {pm}",
        before["ss_bode_shown"]
    );
    let estimator_poles = page.eval("studio.ss.last.estimator_poles.length");
    assert_eq!(
        estimator_poles, 4,
        "the design model's 4 states, a current estimator"
    );

    // The controller's ωn, 3 rad/s up.
    let wn = before["spec"]["gain"]["poles"][0]["wn_rad_s"]
        .as_f64()
        .unwrap();
    let n = evaluations(&mut page);
    page.eval(&format!(
        "(() => {{ const i = document.getElementById('ss-pole-0-1'); i.value = '{}'; \
         i.dispatchEvent(new Event('change')); }})()",
        wn + 3.0
    ));
    wait_evaluations(&mut page, n + 1);
    let after = figures(&mut page);
    assert_eq!(
        after["spec"]["gain"]["poles"][0]["wn_rad_s"]
            .as_f64()
            .unwrap(),
        wn + 3.0
    );
    for key in [
        "rms_model",
        "rms_rig",
        "poles",
        "ss_bode",
        "step",
        "run",
        "table",
    ] {
        assert_ne!(before[key], after[key], "{key} did not change");
    }

    // Save the lab file and evaluate it on the run's rig.
    let saved_dir = dir.path().join("saved");
    studio::save(&mut page, &saved_dir);
    let m_file = saved_dir.join("stsst.m");
    assert_eq!(
        page.eval("document.body.dataset.saved").as_str().unwrap(),
        m_file.display().to_string()
    );
    let (rig, predicted) = lab_evaluate(&m_file, &out.join("data.rig.json"));
    assert!(
        close(rig, after["rms_rig"].as_f64().unwrap()),
        "rig {rig} vs {}",
        after["rms_rig"]
    );
    assert!(
        close(predicted, after["rms_model"].as_f64().unwrap()),
        "predicted {predicted} vs {}",
        after["rms_model"]
    );
    assert!(page.errors().is_empty(), "page errors: {:?}", page.errors());
}
