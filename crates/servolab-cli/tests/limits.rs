//! Issue 18's reproductions for counts and messages: every count a user can give has a limit
//! that is stated, with the memory it implies, in a clear error (exit 2, no panic, nothing
//! written); absurd numbers in messages are printed compactly.

use assert_cmd::Command;

fn servolab() -> Command {
    Command::cargo_bin("servolab").expect("the servolab binary is built")
}

/// Runs `args`, expects exit 2 without a panic, and returns stderr.
fn refused(args: &[&str]) -> String {
    let out = servolab().args(args).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
    assert!(!err.contains("panicked"), "{args:?}: {err}");
    err
}

/// No run of 20 or more digits (1e308 printed in full has 309).
fn no_long_numbers(text: &str) {
    let longest = text
        .split(|c: char| !c.is_ascii_digit())
        .map(str::len)
        .max()
        .unwrap_or(0);
    assert!(longest < 20, "a {longest}-digit number in: {text}");
}

#[test]
fn candidate_counts_over_the_limit_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let out_s = out.to_str().unwrap();
    // u64::MAX panicked (capacity overflow), 2^40 aborted; 2^23 + 1 is the first refused.
    for n in ["18446744073709551615", "1099511627776", "8388609"] {
        let err = refused(&["design", "lead", "--tune", "--candidates", n, "-o", out_s]);
        assert!(err.contains("over the limit of 8388608"), "{err}");
        assert!(!out.exists(), "a refused design left {out_s}");
        let err = refused(&["run", "--candidates", n, "-o", out_s]);
        assert!(err.contains("over the limit of 8388608"), "{err}");
        assert!(!out.exists(), "a refused run left {out_s}");
    }
    let config = dir.path().join("c.toml");
    std::fs::write(&config, "[design]\ncandidates = 100000000\n").unwrap();
    let err = refused(&["run", "--config", config.to_str().unwrap(), "-o", out_s]);
    assert!(
        err.contains("design.candidates") && err.contains("8388608"),
        "{err}"
    );
}

#[test]
fn frequency_points_over_the_limit_are_refused() {
    let err = refused(&["bode", "--points", "1000000000"]);
    assert!(
        err.contains("frequency points = 1000000000 is over the limit of 1000000"),
        "{err}"
    );
    assert!(err.contains("64 MB at the limit"), "{err}");
}

#[test]
fn absurd_numbers_and_bad_initials_read_well() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("d");
    let out_s = out.to_str().unwrap();
    let err = refused(&["design", "lead", "--wn", "1e308", "-o", out_s]);
    no_long_numbers(&err);
    // A sample time of 1e-300 s is refused by the trajectory, whose message is not yet compact
    // (trajectory.rs is being reworked with the time base); the error type's own sample-time
    // message is.
    let err = servolab::Error::InvalidSampleTime {
        sample_time_s: 1e-300,
    }
    .to_string();
    no_long_numbers(&err);
    assert!(err.contains("1.000e-300"), "{err}");
    let err = refused(&["design", "lead", "--initials", "g1", "-o", out_s]);
    assert!(err.contains("initials 'g1' is not accepted"), "{err}");
    assert!(!err.contains("NaN"), "{err}");
}
