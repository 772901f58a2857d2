//! Helpers shared by the command-line tests: run the built `servolab` binary and check how it
//! ended. Each test binary uses some of them, so unused ones are allowed here.
#![allow(dead_code)]

use assert_cmd::Command;

/// The built `servolab` binary.
pub fn servolab() -> Command {
    Command::cargo_bin("servolab").expect("the servolab binary is built")
}

/// Runs `servolab args…`, requires success, and returns its standard output.
pub fn run_ok(args: &[&str]) -> String {
    let out = servolab().args(args).output().unwrap();
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

/// Runs `servolab args…`, requires exit code 2 and `needle` in the standard error, and returns
/// the standard error.
pub fn run_fails(args: &[&str], needle: &str) -> String {
    let out = servolab().args(args).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(
        out.status.code(),
        Some(2),
        "{args:?} should exit 2: {stderr}"
    );
    assert!(
        stderr.contains(needle),
        "{args:?}: expected '{needle}' in: {stderr}"
    );
    stderr
}

/// Parses JSON output.
pub fn json(text: &str) -> serde_json::Value {
    serde_json::from_str(text).unwrap()
}

/// Whether an optional external tool's test must run: `SERVOLAB_REQUIRE_<NAME>=1` turns its
/// skip into a failure (CI sets it, since CI installs the tool). Otherwise the skip is said
/// loudly on standard error.
pub fn skip_or_fail(switch: &str, message: &str) {
    if std::env::var(switch).is_ok_and(|v| v == "1") {
        panic!("{message}, and {switch}=1");
    }
    eprintln!("SKIPPED: {message} (set {switch}=1 to make this a failure)");
}

/// The report's sentence on the trajectory feed-forward agrees with `summary.json`: it says the
/// feed-forward brings the RMS down only where the feed-forward row's lab RMS is below the N̄
/// row's at the same poles, and that it does not help otherwise.
pub fn check_feedforward_sentence(html: &str, summary: &serde_json::Value) {
    let rms_of = |feedforward: &str| {
        summary["designs"]
            .as_array()
            .unwrap()
            .iter()
            .find(|d| {
                d["kind"] == "ss"
                    && d["structure"]["feedforward"] == feedforward
                    && d["structure"]["integral"].is_null()
            })
            .map(|d| {
                d["lab_rms_error_counts"]
                    .as_f64()
                    .or_else(|| d["predicted_rms_error_counts"].as_f64())
                    .unwrap()
            })
    };
    let (Some(nbar), Some(ff)) = (rms_of("nbar"), rms_of("trajectory")) else {
        panic!("the run has N̄ and feed-forward Part II rows");
    };
    let (helps, does_not) = (
        html.contains("the trajectory feed-forward brings it to"),
        html.contains("the trajectory feed-forward does not help here"),
    );
    assert_eq!(
        (helps, does_not),
        (ff < nbar, ff >= nbar),
        "N̄ {nbar} counts, feed-forward {ff} counts"
    );
}
