//! The binary, end to end: outputs, JSON shapes and exit codes.

use serde_json::Value;

mod common;
use common::servolab;

fn oracle() -> Value {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../servolab/tests/fixtures/oracles/foundation.json"
    );
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

const ACCEPTANCE: &[&str] = &[
    "simulate",
    "--plant-num",
    "6450",
    "--plant-den",
    "1,0.4,0",
    "--continuous",
    "--sample-time-s",
    "0.04",
    "--controller",
    "lead",
    "--param",
    "a=-0.6",
    "--param",
    "b=-0.92",
    "--param",
    "K=0.004",
    "--json",
];

/// Issue 2's acceptance command: the RMS equals the independent Python transcription of the
/// loop (tools/oracles/foundation.py) to 1e-9 relative.
#[test]
fn acceptance_command_matches_the_oracle() {
    let out = servolab()
        .args(ACCEPTANCE)
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    let v: Value = serde_json::from_slice(&out).unwrap();
    let expected = oracle()["brief_loop"][0]["rms_error_counts"]
        .as_f64()
        .unwrap();
    let rms = v["rms_error_counts"].as_f64().unwrap();
    assert!(
        (rms - expected).abs() <= 1e-9 * expected,
        "{rms} vs {expected}"
    );
    assert_eq!(v["outcome"]["status"], "completed");
    assert_eq!(v["saturated_fraction"].as_f64(), Some(0.0));
    assert!(v["peak_command_v"].as_f64().unwrap() < 4.0);
    assert!(v.get("samples").is_none());
}

#[test]
fn samples_flag_adds_the_arrays() {
    let mut args = ACCEPTANCE.to_vec();
    args.push("--samples");
    let out = servolab()
        .args(&args)
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    let v: Value = serde_json::from_slice(&out).unwrap();
    for key in [
        "time_s",
        "reference_counts",
        "output_counts",
        "error_counts",
        "unclipped_command_v",
        "command_v",
    ] {
        assert_eq!(v["samples"][key].as_array().unwrap().len(), 126, "{key}");
    }
}

#[test]
fn saturating_limit_is_reported() {
    let mut args = ACCEPTANCE.to_vec();
    args.extend(["--limit-v", "0.5"]);
    let out = servolab()
        .args(&args)
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    let v: Value = serde_json::from_slice(&out).unwrap();
    let expected = oracle()["brief_loop"][1]["rms_error_counts"]
        .as_f64()
        .unwrap();
    assert!((v["rms_error_counts"].as_f64().unwrap() - expected).abs() <= 1e-9 * expected);
    assert!(v["saturated_fraction"].as_f64().unwrap() > 0.0);
}

#[test]
fn default_simulate_prints_the_figures() {
    let out = servolab()
        .arg("simulate")
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    let text = String::from_utf8(out).unwrap();
    for needle in ["RMS error", "peak |v|", "saturated", "lead"] {
        assert!(text.contains(needle), "missing {needle} in\n{text}");
    }
}

#[test]
fn trajectory_formats() {
    let csv = servolab()
        .args(["trajectory", "--csv"])
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    let csv = String::from_utf8(csv).unwrap();
    assert_eq!(csv.lines().count(), 127);
    assert!(csv.starts_with("t_s,position_counts"));
    let json = servolab()
        .args(["trajectory", "--json"])
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    let v: Value = serde_json::from_slice(&json).unwrap();
    assert_eq!(v["position_counts"].as_array().unwrap().len(), 126);
}

/// Bad input: a message on stderr naming the problem, exit code 2, never a panic.
#[test]
fn bad_input_exits_2_with_a_message() {
    let cases: &[(&[&str], &str)] = &[
        (
            &["simulate", "--plant-num", "1,0,0", "--plant-den", "1,1"],
            "improper",
        ),
        (
            &["simulate", "--plant-num", "1", "--plant-den", "0"],
            "denominator",
        ),
        (
            &["simulate", "--plant-num", "1", "--plant-den", "1,nan"],
            "finite",
        ),
        (
            &[
                "simulate",
                "--plant-num",
                "1",
                "--plant-den",
                "1,-0.5",
                "--sample-time-s",
                "0",
            ],
            "sample time",
        ),
        (
            &[
                "simulate",
                "--plant-num",
                "1",
                "--plant-den",
                "1,-0.5",
                "--sample-time-s",
                "-1",
            ],
            "sample time",
        ),
        (
            &["simulate", "--plant-num", "1,0", "--plant-den", "1,-0.5"],
            "strictly proper",
        ),
        (
            &[
                "simulate",
                "--controller",
                "lead",
                "--param",
                "a=-0.6",
                "--param",
                "b=-0.9",
                "--param",
                "K=1",
                "--param",
                "c=1",
            ],
            "no parameter 'c'",
        ),
        (
            &["simulate", "--controller", "lead", "--param", "a=-0.6"],
            "needs parameter",
        ),
        (
            &["simulate", "--controller", "lag", "--param", "K=1"],
            "unknown controller form",
        ),
        (&["simulate", "--param", "K=1"], "--controller"),
        (
            &["simulate", "--controller", "p", "--param", "K=-1"],
            "unstable",
        ),
        (
            &[
                "simulate",
                "--controller",
                "p",
                "--param",
                "K=-5",
                "--limit-v",
                "1e9",
            ],
            "diverged",
        ),
        (&["simulate", "--limit-v", "0"], "limit"),
        (&["simulate", "--model", "/nonexistent/model.json"], "model"),
        (&["trajectory", "--sample-time-s", "0.03"], "multiple of T"),
    ];
    for (args, needle) in cases {
        let assert = servolab().args(*args).assert().code(2);
        let stderr = String::from_utf8(assert.get_output().stderr.clone()).unwrap();
        assert!(
            stderr.contains(needle),
            "{args:?}: expected '{needle}' in stderr:\n{stderr}"
        );
        assert!(!stderr.contains("panicked"), "{args:?} panicked:\n{stderr}");
    }
}

/// Output cut short by its reader (`servolab bode | head -1`) is no failure: exit 0 and nothing
/// on stderr. 20,000 points make a 1 MB table, far more than a pipe holds, so a write fails
/// with a broken pipe after the reader has gone.
#[test]
fn a_closed_pipe_is_not_an_error() {
    use std::io::{BufRead, BufReader};
    use std::process::{Command, Stdio};
    let mut child = Command::new(env!("CARGO_BIN_EXE_servolab"))
        .args(["bode", "--points", "20000"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut first = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut first)
        .unwrap();
    let out = child.wait_with_output().unwrap();
    assert!(!first.is_empty());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{:?}: {stderr}", out.status);
    assert!(stderr.is_empty(), "{stderr}");
}
