//! The design commands end to end: files written atomically and never overwritten by accident,
//! the `.m` round trip (re-simulating the file reproduces its RMS), Octave running the file, and
//! bad input giving a clear message and exit code 2.

use std::path::Path;
use std::process::Command;

mod common;
use common::{json, run_fails, run_ok};

#[test]
fn design_writes_files_and_the_m_file_reproduces_its_rms() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().to_str().unwrap();
    let report = json(&run_ok(&[
        "design",
        "lead",
        "--initials",
        "gps",
        "-o",
        d,
        "--json",
    ]));
    let rms = report["evaluation"]["rms_error_counts"].as_f64().unwrap();
    let m = dir.path().join("gpslead.m");
    assert!(m.exists() && dir.path().join("gpslead.json").exists());
    // Re-simulate from the file: the same RMS (the file's digits round-trip).
    let sim = json(&run_ok(&[
        "simulate",
        "--controller-file",
        m.to_str().unwrap(),
        "--json",
    ]));
    let again = sim["rms_error_counts"].as_f64().unwrap();
    assert!((again - rms).abs() <= 1e-9 * rms, "{again} vs {rms}");
    assert_eq!(sim["predicted_rms_error_counts"].as_f64().unwrap(), rms);
    // No overwrite without --force; with it, fine.
    run_fails(&["design", "lead", "--initials", "gps", "-o", d], "--force");
    run_ok(&[
        "design",
        "lead",
        "--initials",
        "gps",
        "-o",
        d,
        "--force",
        "--zeta",
        "0.6",
        "--wn",
        "15",
    ]);
    octave_runs_the_file(&m);
}

/// Runs the exported file in Octave and checks what it prints and defines.
fn octave_runs_the_file(m: &Path) {
    if Command::new("octave").arg("--version").output().is_err() {
        common::skip_or_fail(
            "SERVOLAB_REQUIRE_OCTAVE",
            "Octave is not installed (scripts/install-octave.sh installs it), so the exported \
             .m file is not run in Octave",
        );
        return;
    }
    let file = servolab::export::controller_files::MFile::read(m).unwrap();
    let script = format!(
        "run('{}'); printf('a=%.17g b=%.17g K=%.17g\\n', a, b, K);",
        m.display()
    );
    let out = Command::new("octave")
        .args([
            "--no-gui",
            "--no-window-system",
            "--quiet",
            "--norc",
            "--eval",
            &script,
        ])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "octave failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let rms = file.predicted_rms_error_counts.unwrap();
    assert!(
        stdout.contains(&format!("rms error = {rms} counts")),
        "{stdout}"
    );
    let line = stdout.lines().find(|l| l.starts_with("a=")).unwrap();
    let values: Vec<f64> = line
        .split_whitespace()
        .map(|kv| kv.split_once('=').unwrap().1.parse().unwrap())
        .collect();
    let expected: Vec<f64> = file
        .controller
        .parameters()
        .iter()
        .map(|(_, v)| *v)
        .collect();
    assert_eq!(values, expected, "Octave reads back the same doubles");
}

#[test]
fn tuned_design_and_analysis_commands() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().to_str().unwrap();
    let report = json(&run_ok(&[
        "design",
        "pd",
        "--tune",
        "--candidates",
        "4096",
        "-o",
        d,
        "--initials",
        "ab",
        "--json",
    ]));
    let t = &report["tuning"]["best_score"];
    assert!(t["feasible"].as_bool().unwrap());
    assert!(t["peak_command_v"].as_f64().unwrap() <= 4.0);
    let lead = [
        "--controller",
        "lead",
        "--param",
        "a=-0.6",
        "--param",
        "b=-0.92",
    ];
    let mut args = vec!["rlocus"];
    args.extend(lead);
    args.extend(["--zeta", "0.7", "--json"]);
    let locus = json(&run_ok(&args));
    assert_eq!(locus["damping_solutions"].as_array().unwrap().len(), 3);
    let mut args = vec!["margins"];
    args.extend(lead);
    args.extend(["--param", "K=0.004"]);
    let text = run_ok(&args);
    assert!(text.contains("GM") && text.contains("stable"));
    let csv = run_ok(&["bode", "--csv", "--points", "50"]);
    assert_eq!(csv.lines().count(), 51);
}

/// `-o` names a folder that does not exist yet: it is made; a design that fails leaves none.
#[test]
fn design_makes_its_output_folder_and_a_failure_removes_it() {
    let dir = tempfile::tempdir().unwrap();
    let made = dir.path().join("new").join("designs");
    run_ok(&["design", "pd", "-o", made.to_str().unwrap()]);
    assert!(made.join("slpd.m").exists() && made.join("slpd.json").exists());
    let unmade = dir.path().join("other").join("designs");
    run_fails(
        &["design", "lag", "-o", unmade.to_str().unwrap()],
        "unknown controller form 'lag'",
    );
    assert!(!dir.path().join("other").exists());
}

#[test]
fn bad_input_is_explained_with_exit_code_2() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().to_str().unwrap();
    run_fails(&["design", "lag", "-o", d], "unknown controller form 'lag'");
    run_fails(
        &[
            "simulate",
            "--controller",
            "lead",
            "--param",
            "a=-0.6",
            "--param",
            "b=-0.9",
        ],
        "needs parameter 'K'",
    );
    run_fails(
        &[
            "design",
            "lead",
            "--tune",
            "--candidates",
            "64",
            "--bound",
            "a=-0.3:-0.9",
            "-o",
            d,
        ],
        "min ≤ max",
    );
    let unstable = dir.path().join("xxlead.m");
    std::fs::write(
        &unstable,
        "% lead compensator\na = -0.6; b = -0.92; K = 0.5;\n",
    )
    .unwrap();
    let start = unstable.to_str().unwrap();
    run_fails(
        &[
            "design",
            "lead",
            "--tune",
            "--candidates",
            "64",
            "--start",
            start,
            "-o",
            d,
        ],
        "unstable closed loop",
    );
    // A design file where a model file is needed.
    run_ok(&["design", "pd", "-o", d, "--initials", "zz"]);
    let design_file = dir.path().join("zzpd.json");
    let model = design_file.to_str().unwrap();
    run_fails(
        &["design", "lead", "--model", model, "-o", d],
        "expected a servolab-model file",
    );
    run_fails(
        &["design", "lead", "--initials", "GPS", "-o", d],
        "lower-case",
    );
}

/// `margins` and `bode` print Ms, the peak of |1/(1 + L)|: the same number in both, and that of
/// a brute-force scan of L(e^{jωT}) over 20,000 frequencies up to Nyquist (a second route; the
/// command's grid is coarser, so they agree to 0.5 %, its peak never above the scan's by more
/// than rounding).
#[test]
fn margins_and_bode_print_the_sensitivity_peak() {
    let margins = json(&run_ok(&["margins", "--json"]));
    let bode = json(&run_ok(&["bode", "--json", "--points", "50"]));
    let ms = margins["sensitivity_peak"].as_f64().unwrap();
    assert_eq!(bode["sensitivity_peak"].as_f64(), Some(ms));
    // Both commands' defaults: the default lead on the nominal model.
    let t = servolab::brief::SAMPLE_TIME_S;
    let plant = servolab::brief::g1_zoh(t).unwrap();
    let d = servolab::brief::default_lead()
        .transfer_function(t)
        .unwrap();
    let scan = (1..=20_000)
        .map(|i| {
            let w = std::f64::consts::PI / t * f64::from(i) / 20_000.0;
            let z = num_complex::Complex64::from_polar(1.0, w * t);
            1.0 / (1.0 + d.evaluate(z) * plant.evaluate(z)).norm()
        })
        .fold(0.0f64, f64::max);
    assert!(
        (ms - scan).abs() <= 5e-3 * scan && ms <= scan * (1.0 + 1e-9),
        "Ms {ms} vs the scan's {scan}"
    );
    assert!(run_ok(&["margins"]).contains("Ms          "));
    assert!(run_ok(&["bode"]).contains("# Ms "));
}
