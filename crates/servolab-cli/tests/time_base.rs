//! One time base end to end: identification data sampled at T = 0.02 s. The designs are made at
//! 0.02 s, the generic rig of a `--data` run takes the data's T and says so, so predicted and
//! lab figures come from loops at the same rate; a 0.02 s controller file is refused by a 0.04 s
//! rig with a message naming both sample times, and accepted by a 0.02 s rig.

use servolab::lab::rig::RigParameters;

mod common;
use common::{run_fails, run_ok};

#[test]
fn data_at_twenty_milliseconds_runs_on_one_time_base() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let mut rig = RigParameters::default();
    rig.timing.sample_time_s = 0.02;
    let rig_file = d.join("rig-50hz.toml");
    std::fs::write(&rig_file, rig.to_toml()).unwrap();
    let data = d.join("data.mat");
    let (rig_arg, data_arg) = (rig_file.to_str().unwrap(), data.to_str().unwrap());
    run_ok(&["lab", "experiment", "--rig", rig_arg, "-o", data_arg]);
    let config = d.join("servolab.toml");
    std::fs::write(&config, "[lab]\nevaluate = \"always\"\n").unwrap();
    let out = d.join("out");
    let printed = run_ok(&[
        "run",
        "--data",
        data_arg,
        "--config",
        config.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(printed.contains("T = 0.02 s"), "{printed}");
    assert!(
        printed.contains("GENERIC virtual rig at T = 0.02 s"),
        "{printed}"
    );
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(html.contains("sampled at T = 0.02 s"));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    // At T = 0.02 s Part II is placed on a canonical realization of the 6-state mode model, where
    // the feed-forward can do worse than N̄: the report's sentence follows the figures either way.
    common::check_feedforward_sentence(&html, &summary);
    // Predicted and measured come from loops at one rate: the submitted lead's lab RMS is
    // within a factor of two of its prediction (friction and quantization only), where a rig
    // at 0.04 s measured 93 against a predicted 160.
    let lead = summary["designs"]
        .as_array()
        .unwrap()
        .iter()
        .find(|d| d["kind"] == "lead" && d["submitted"] == true)
        .expect("a submitted lead");
    let (pred, lab) = (
        lead["predicted_rms_error_counts"].as_f64().unwrap(),
        lead["lab_rms_error_counts"].as_f64().unwrap(),
    );
    assert!(
        lab / pred > 0.5 && lab / pred < 2.0,
        "predicted {pred}, lab {lab}"
    );

    let m_file = out.join("controllers").join("sllead.m");
    let m_arg = m_file.to_str().unwrap();
    let stderr = run_fails(&["lab", "evaluate", m_arg], "0.02 s");
    assert!(stderr.contains("0.04 s"), "{stderr}");
    let grade_printed = run_ok(&["lab", "evaluate", m_arg, "--rig", rig_arg]);
    assert!(grade_printed.contains("lab RMS"), "{grade_printed}");
}
