//! `servolab lab`: the binary end to end (exit codes, messages, files), checked against the
//! library it fronts.

use std::path::Path;

use servolab::controller::Controller;
use servolab::lab::evaluate::{EvaluationOptions, evaluate_on_rig};
use servolab::lab::experiment::run_lab_experiments;
use servolab::lab::rig::RigParameters;
use servolab::trajectory::{TrajectorySpec, build_trajectory};

mod common;
use common::servolab;

const LEAD: [&str; 8] = [
    "--controller",
    "lead",
    "--param",
    "a=-0.6",
    "--param",
    "b=-0.92",
    "--param",
    "K=0.004",
];

fn library_evaluation(rig: &RigParameters) -> servolab::lab::evaluate::LabEvaluation {
    let r = build_trajectory(&TrajectorySpec::brief(), servolab::brief::time_base()).unwrap();
    let lead = Controller::Lead {
        a: -0.6,
        b: -0.92,
        k: 0.004,
    };
    evaluate_on_rig(
        rig,
        &servolab::controller::SampledController::on(lead, r.time_base),
        &r.position_counts,
        &EvaluationOptions::default(),
    )
    .unwrap()
}

fn evaluate_json(extra: &[&str]) -> serde_json::Value {
    let out = servolab()
        .args(["lab", "evaluate", "--json"])
        .args(LEAD)
        .args(extra)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn evaluate_reports_the_library_figures() {
    let expected = library_evaluation(&RigParameters::default());
    let json = evaluate_json(&[]);
    assert_eq!(
        json["rms_error_counts"].as_f64().unwrap(),
        expected.metrics.rms_error_counts
    );
    assert_eq!(
        json["peak_command_v"].as_f64().unwrap(),
        expected.metrics.peak_command_v
    );
    assert_eq!(json["travel"]["exceeded"], false);
    assert_eq!(json["rig"]["motor"]["inertia_kg_m2"], 0.0225);
    assert!(json.get("samples").is_none());
    let with_samples = evaluate_json(&["--samples"]);
    assert_eq!(
        with_samples["samples"]["output_counts"]
            .as_array()
            .unwrap()
            .len(),
        126
    );

    let out = servolab()
        .args(["lab", "evaluate"])
        .args(LEAD)
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    // The lab RMS in the report's format, five significant digits.
    let rms = format!(
        "lab RMS     {} counts",
        servolab_report::format::number(expected.metrics.rms_error_counts, 5)
    );
    assert!(text.contains(&rms), "{text}");
    assert!(text.contains("inside the bumpers"), "{text}");
}

#[test]
fn evaluate_flags_the_bumpers() {
    let json = evaluate_json(&["--travel-limit-counts", "500"]);
    assert_eq!(json["travel"]["exceeded"], true);
    assert!(
        json["travel"]["first_exceeded_at_sample"]
            .as_u64()
            .is_some()
    );
}

#[test]
fn evaluate_uses_rig_files_variation_and_sidecars() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("heavy.toml");
    std::fs::write(&file, "[motor]\ninertia_kg_m2 = 0.03\n").unwrap();
    let mut heavy = RigParameters::default();
    heavy.motor.inertia_kg_m2 = 0.03;
    let json = evaluate_json(&["--rig", file.to_str().unwrap()]);
    assert_eq!(
        json["rms_error_counts"].as_f64().unwrap(),
        library_evaluation(&heavy).metrics.rms_error_counts
    );

    let varied = RigParameters::default().vary(0.3, 17).unwrap();
    let json = evaluate_json(&["--vary", "0.3", "--seed", "17"]);
    assert_eq!(
        json["rms_error_counts"].as_f64().unwrap(),
        library_evaluation(&varied).metrics.rms_error_counts
    );

    // The sidecar of a student's data names the student's rig.
    let lab = run_lab_experiments(&RigParameters::default(), 17, 0.3).unwrap();
    let sidecar = dir.path().join("data.rig.json");
    std::fs::write(&sidecar, lab.sidecar.to_json()).unwrap();
    let json = evaluate_json(&["--rig", sidecar.to_str().unwrap()]);
    assert_eq!(
        json["rms_error_counts"].as_f64().unwrap(),
        library_evaluation(&varied).metrics.rms_error_counts
    );
}

fn assert_fails(args: &[&str], message: &str) {
    let out = servolab().args(args).output().unwrap();
    assert_eq!(out.status.code(), Some(2), "{args:?}");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains(message), "{args:?}: {stderr}");
    assert!(out.stdout.is_empty(), "{args:?}");
}

/// Negative inertia, zero sample period, non-finite values and unknown keys: a message that
/// names the key, exit code 2.
#[test]
fn bad_rig_files_are_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        (
            "[motor]\ninertia_kg_m2 = -0.02\n",
            "motor.inertia_kg_m2 = -0.02",
        ),
        (
            "[timing]\nsample_time_s = 0.0\n",
            "timing.sample_time_s = 0",
        ),
        (
            "[friction]\ncoulomb_n_m = nan\n",
            "friction.coulomb_n_m = NaN",
        ),
        (
            "[structural_mode]\nfrequency_hz = inf\n",
            "frequency_hz = inf",
        ),
        ("[motor]\ninertia = 0.02\n", "unknown field `inertia`"),
        ("[gearbox]\nratio = 3\n", "unknown field `gearbox`"),
    ];
    for (i, (text, message)) in cases.iter().enumerate() {
        let path = dir.path().join(format!("bad{i}.toml"));
        std::fs::write(&path, text).unwrap();
        let p = path.to_str().unwrap();
        assert_fails(&["lab", "evaluate", "--rig", p], message);
        assert_fails(&["lab", "rig", "--rig", p], message);
        let out = dir.path().join(format!("out{i}.mat"));
        assert_fails(
            &["lab", "experiment", "--rig", p, "-o", out.to_str().unwrap()],
            message,
        );
    }
    assert_fails(&["lab", "evaluate", "--vary", "0.9"], "variation fraction");
    assert_fails(
        &["lab", "evaluate", "--rig", "no-such.toml"],
        "no-such.toml",
    );
}

/// `lab rig` prints a complete rig file that reads back as the rig it describes.
#[test]
fn lab_rig_prints_a_file_that_reads_back() {
    let out = servolab()
        .args(["lab", "rig", "--vary", "0.2", "--seed", "5"])
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert_eq!(
        RigParameters::from_toml_str(&text).unwrap(),
        RigParameters::default().vary(0.2, 5).unwrap()
    );
}

fn run_experiment(dir: &Path, name: &str, extra: &[&str]) -> (Vec<u8>, Vec<u8>) {
    let data = dir.join(format!("{name}.mat"));
    let out = servolab()
        .args(["lab", "experiment", "-o", data.to_str().unwrap()])
        .args(extra)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    (
        std::fs::read(&data).unwrap(),
        std::fs::read(dir.join(format!("{name}.rig.json"))).unwrap(),
    )
}

/// Same seed, same bytes (data file and sidecar); `--vary 0` is the nominal rig; existing files
/// are not overwritten without --force.
#[test]
fn experiment_files_are_deterministic() {
    let dir = tempfile::tempdir().unwrap();
    let a = run_experiment(dir.path(), "a", &["--seed", "3", "--vary", "0.2"]);
    let b = run_experiment(dir.path(), "b", &["--seed", "3", "--vary", "0.2"]);
    assert_eq!(a, b);
    let c = run_experiment(dir.path(), "c", &["--seed", "4", "--vary", "0.2"]);
    assert_ne!(a.0, c.0);
    let nominal = run_experiment(dir.path(), "n", &["--seed", "3", "--vary", "0"]);
    let lab = run_lab_experiments(&RigParameters::default(), 3, 0.0).unwrap();
    assert_eq!(nominal.1, lab.sidecar.to_json().into_bytes());
    let again = dir.path().join("a.mat");
    assert_fails(
        &["lab", "experiment", "-o", again.to_str().unwrap()],
        "exists",
    );
}
