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
