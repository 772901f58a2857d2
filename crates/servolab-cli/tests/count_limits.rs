//! Every count flag of `identify`, `data`, `bode` and the tuner at its largest accepted value: no panic,
//! and a peak resident memory under 1 GB (issue 18). One above the largest is refused with
//! exit 2 (the messages are checked in `limits.rs` and `identify.rs`).
//!
//! The peak is the kernel's own figure for the child, `VmHWM` of `/proc/PID/status` (the
//! high-water mark of its resident set), read every 2 ms while it runs: a mark is never lowered,
//! so a peak over the bound is seen unless it comes in the child's last 2 ms.
#![cfg(target_os = "linux")]

use std::io::Read;
use std::path::Path;
use std::process::Stdio;
use std::time::Duration;

use assert_cmd::Command;

const ONE_GB_KIB: u64 = 1 << 20;

fn servolab() -> Command {
    Command::cargo_bin("servolab").expect("the servolab binary is built")
}

/// `VmHWM` of process `pid`, KiB (`None` once it has exited).
fn high_water_kib(pid: u32) -> Option<u64> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

/// Runs `args` to completion; asserts success, no panic, and a peak resident set under 1 GB.
fn at_the_limit(args: &[&str]) {
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_servolab"))
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut peak = 0;
    let status = loop {
        if let Some(kib) = high_water_kib(child.id()) {
            peak = peak.max(kib);
        }
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        std::thread::sleep(Duration::from_millis(2));
    };
    let mut err = String::new();
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut err)
        .unwrap();
    assert!(!err.contains("panicked"), "{args:?}: {err}");
    assert!(status.success(), "{args:?}: {status}: {err}");
    assert!(peak > 0, "{args:?}: no memory figure was read");
    assert!(peak < ONE_GB_KIB, "{args:?}: peak {peak} KiB");
}

fn seed_data(dir: &Path) -> String {
    let data = dir.join("data.mat");
    let data_s = data.to_str().unwrap().to_string();
    servolab()
        .args(["lab", "experiment", "-o", &data_s])
        .assert()
        .success();
    data_s
}

#[test]
fn identify_at_its_largest_order_and_sample_range() {
    let dir = tempfile::tempdir().unwrap();
    let data = seed_data(dir.path());
    // The largest order (20, structure::MAX_ORDER), every sample of the file (0..501), the
    // largest delay the order allows and all traces in the JSON. (The whole range 1..20 runs
    // the same fits one order at a time: 8 s and 7.5 MB in a release build.)
    at_the_limit(&[
        "identify",
        &data,
        "--orders",
        "20..20",
        "--samples",
        "0..501",
        "--delay",
        "20",
        "--traces",
        "all",
        "--json",
    ]);
    let out = servolab()
        .args(["identify", &data, "--orders", "1..21"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let out = servolab()
        .args(["identify", &data, "--samples", "0..502"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
}

/// The tuner's global stage is drawn and kept in bounded chunks: 2²³ candidates (the limit) of a
/// PD, with the Latin hypercube, the one sampling drawn whole (8 bytes per candidate and
/// parameter), stay far under 1 GB (it was 5.6 GB for 10⁸ grid points; about 0.2 GB now).
#[test]
fn tuner_at_its_largest_candidate_count() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    at_the_limit(&[
        "design",
        "pd",
        "--tune",
        "--candidates",
        "8388608",
        "--sampling",
        "lhs",
        "-o",
        out.to_str().unwrap(),
    ]);
}

#[test]
fn bode_at_its_largest_point_count() {
    at_the_limit(&["bode", "--points", "1000000"]);
}

#[test]
fn data_info_and_convert_of_the_largest_file() {
    // The data commands have no count flag; their count is the file's samples, at most
    // data::MAX_SAMPLES (100 000) per experiment: a CSV of that size is read and converted.
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("big.csv");
    let n = servolab::data::MAX_SAMPLES;
    let mut text = String::from("experiment,k,t,u,y\n");
    for k in 0..n {
        let u = if (k / 7) % 2 == 0 { 1.0 } else { -1.0 };
        text.push_str(&format!("binary,{k},{},{u},{}\n", k as f64 * 0.04, k % 50));
    }
    std::fs::write(&csv, text).unwrap();
    let csv_s = csv.to_str().unwrap();
    at_the_limit(&["data", "info", csv_s]);
    let out = dir.path().join("copy.csv");
    at_the_limit(&[
        "data",
        "convert",
        csv_s,
        "--to",
        "csv",
        "-o",
        out.to_str().unwrap(),
    ]);
}
