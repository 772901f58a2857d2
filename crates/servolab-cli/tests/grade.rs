//! `servolab grade DIR` and `servolab lab evaluate FILE.m`: controller files on the rig.

use std::path::Path;

use servolab::controller::Controller;
use servolab::export::controller_files::MFile;
use servolab::lab::evaluate::{EvaluationOptions, evaluate_on_rig};
use servolab::lab::rig::RigParameters;
use servolab::trajectory::{TrajectorySpec, build_trajectory};

mod common;
use common::servolab;

fn write_m(dir: &Path, name: &str, controller: Controller, predicted: Option<f64>) {
    std::fs::write(
        dir.join(name),
        MFile::new(controller, predicted).to_text(0.04),
    )
    .unwrap();
}

fn lab_rms(controller: &Controller) -> f64 {
    let r = build_trajectory(&TrajectorySpec::brief(), servolab::brief::time_base()).unwrap();
    evaluate_on_rig(
        &RigParameters::default(),
        &servolab::controller::SampledController::on(*controller, r.time_base),
        &r.position_counts,
        &EvaluationOptions::default(),
    )
    .unwrap()
    .metrics
    .rms_error_counts
}

#[test]
fn grade_reports_every_file_with_a_verdict() {
    let dir = tempfile::tempdir().unwrap();
    let good = servolab::brief::default_lead();
    let measured = lab_rms(&good);
    write_m(dir.path(), "abclead.m", good, Some(measured));
    write_m(dir.path(), "abdlead.m", good, Some(measured / 2.0));
    write_m(
        dir.path(),
        "abcpd.m",
        Controller::Pd { b: -0.9, k: 0.2 },
        Some(5.0),
    );
    write_m(dir.path(), "abdp.m", Controller::P { k: -0.01 }, Some(5.0));
    std::fs::write(dir.path().join("abcpid.m"), "b1 = -0.9;\n").unwrap();
    std::fs::write(dir.path().join("notes.txt"), "not a controller").unwrap();
    let out = servolab()
        .args(["grade", "--json"])
        .arg(dir.path())
        .assert()
        .success();
    let v: serde_json::Value = serde_json::from_slice(&out.get_output().stdout).unwrap();
    let grades = v["grades"].as_array().unwrap();
    let verdict = |file: &str| {
        grades
            .iter()
            .find(|g| g["file"] == file)
            .unwrap_or_else(|| panic!("{file} missing"))["verdict"]
            .as_str()
            .unwrap()
            .to_string()
    };
    assert_eq!(grades.len(), 5, "only the .m files are graded");
    assert_eq!(verdict("abclead.m"), "ok");
    let lead = grades.iter().find(|g| g["file"] == "abclead.m").unwrap();
    assert_eq!(lead["lab_rms_error_counts"].as_f64().unwrap(), measured);
    assert_eq!(verdict("abdlead.m"), "worse than predicted");
    // "saturates (72.2 % of the samples, over 5 %)": the lab's limit, with the figure.
    let saturates = verdict("abcpd.m");
    let share: f64 = saturates
        .strip_prefix("saturates (")
        .and_then(|t| t.split(" %").next())
        .and_then(|t| t.parse().ok())
        .unwrap_or_else(|| panic!("{saturates}"));
    assert!(share > 5.0, "{saturates}");
    assert_eq!(verdict("abdp.m"), "hit the bumpers");
    assert!(
        verdict("abcpid.m").starts_with("unreadable"),
        "{}",
        verdict("abcpid.m")
    );
    let text = servolab().arg("grade").arg(dir.path()).assert().success();
    let text = String::from_utf8(text.get_output().stdout.clone()).unwrap();
    assert!(
        text.contains("abclead.m") && text.contains("worse than predicted"),
        "{text}"
    );
}

#[test]
fn grade_without_files_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let out = servolab().arg("grade").arg(dir.path()).assert().code(2);
    assert!(String::from_utf8_lossy(&out.get_output().stderr).contains("no .m controller files"));
    servolab()
        .args(["grade", "/no/such/folder"])
        .assert()
        .code(2);
}

#[test]
fn lab_evaluate_takes_a_controller_file() {
    let dir = tempfile::tempdir().unwrap();
    let c = servolab::brief::default_lead();
    write_m(dir.path(), "gpslead.m", c, Some(61.5));
    let out = servolab()
        .args(["lab", "evaluate", "--json"])
        .arg(dir.path().join("gpslead.m"))
        .assert()
        .success();
    let v: serde_json::Value = serde_json::from_slice(&out.get_output().stdout).unwrap();
    assert_eq!(v["rms_error_counts"].as_f64().unwrap(), lab_rms(&c));
    assert_eq!(v["predicted_rms_error_counts"].as_f64(), Some(61.5));
    servolab()
        .args(["lab", "evaluate", "--controller", "lead", "--param", "K=1"])
        .arg(dir.path().join("gpslead.m"))
        .assert()
        .code(2);
}
