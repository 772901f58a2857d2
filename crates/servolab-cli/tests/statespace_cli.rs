//! `servolab statespace` end to end: its JSON equals the library's design (computed here
//! independently of the binary through the same public API), the lab file it writes reads back
//! to the same gains and RMS, it refuses to overwrite, and bad input exits with code 2 and a
//! clear message.

use std::process::Command;

use assert_cmd::cargo::CommandCargoExt;
use servolab::statespace::controller::StateSpaceController;
use servolab::statespace::design::{DesignSpec, FeedbackSpec, Feedforward, design};
use servolab::statespace::mfile;
use servolab::statespace::place::PoleSpec;
use servolab::statespace::realize::{motor_physical, zero_order_hold};
use servolab::statespace::simulate::{SimulationOptions, simulate};
use servolab::trajectory::{TrajectorySpec, build_trajectory};

fn servolab() -> Command {
    Command::cargo_bin("servolab").unwrap()
}

fn floats(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

#[test]
fn statespace_json_and_lab_file_match_the_library() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().join("out");
    let args = [
        "statespace",
        "--plant-num",
        "6450",
        "--plant-den",
        "1,0.4,0",
        "--continuous",
        "--poles",
        "zeta=0.7,wn=10",
        "--feedforward",
        "nbar",
        "--json",
        "--initials",
        "gps",
        "-o",
        d.to_str().unwrap(),
    ];
    let out = servolab().args(args).output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let plant = zero_order_hold(&motor_physical(6450.0, 0.4).unwrap(), 0.04).unwrap();
    let spec = DesignSpec {
        feedback: FeedbackSpec::Poles(vec![PoleSpec::DampingFrequency {
            zeta: 0.7,
            wn_rad_s: 10.0,
        }]),
        feedforward: Feedforward::Nbar,
        ..DesignSpec::default()
    };
    let lib = design(&plant, &spec).unwrap();
    assert_eq!(
        floats(&j["k"]),
        lib.gain.iter().copied().collect::<Vec<_>>()
    );
    assert_eq!(j["nbar"].as_f64().unwrap(), lib.nbar);
    let reference =
        build_trajectory(&TrajectorySpec::brief(), servolab::brief::time_base()).unwrap();
    let c = StateSpaceController::new(&lib, &reference).unwrap();
    let rms = simulate(
        &plant,
        &c,
        &reference.position_counts,
        &SimulationOptions::default(),
    )
    .unwrap()
    .metrics
    .rms_error_counts;
    assert_eq!(j["trajectory"]["rms_error_counts"].as_f64().unwrap(), rms);
    let back = mfile::read(&d.join("gpsss.m")).unwrap();
    assert_eq!(back.design.gain, lib.gain);
    assert_eq!(back.predicted_rms_error_counts, Some(rms));
    // A second run refuses to overwrite the file.
    let again = servolab().args(args).output().unwrap();
    assert_eq!(again.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&again.stderr).contains("--force"));
}

#[test]
fn statespace_bad_input_exits_2_with_a_message() {
    for (args, needle) in [
        (vec!["statespace"], "give the closed-loop poles"),
        (vec!["statespace", "--poles", "zeta=0.7"], "zeta=Z,wn=W"),
        (
            vec![
                "statespace",
                "--poles",
                "zeta=0.7,wn=10",
                "--estimator",
                "current",
            ],
            "--estimator-poles",
        ),
        (
            vec!["statespace", "--poles", "zeta=0.7,wn=10", "--poles", "s=-3"],
            "give exactly 2",
        ),
        (
            vec!["statespace", "--lqr", "--state-max", "50"],
            "1 state weights were given for 2 states",
        ),
        (vec!["statespace", "--poles", "zeta=-1,wn=10"], "ζ > 0"),
    ] {
        let out = servolab().args(&args).output().unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(stderr.contains(needle), "{args:?}: {stderr}");
        assert!(
            !stderr.contains("panicked") && !stderr.contains("NaN"),
            "{stderr}"
        );
    }
}

/// `lab evaluate` and `grade` read a Part II file: the rig RMS they print is the library's rig
/// run of the file's design (read back through the library, run through its public API), and
/// a Part II file whose sample time is not the rig's is refused naming both.
#[test]
fn lab_evaluate_and_grade_read_part_two_files() {
    use servolab::lab::evaluate::EvaluationOptions;
    use servolab::lab::rig::RigParameters;
    use servolab::pipeline::state_space::evaluate_state_space_on_rig;
    let dir = tempfile::tempdir().unwrap();
    let out = servolab()
        .args([
            "statespace",
            "--poles",
            "zeta=0.7,wn=10",
            "--estimator",
            "current",
        ])
        .args(["--kalman", "--friction-v", "0.15", "-o"])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let path = dir.path().join("slsst.m");
    let back = mfile::read(&path).unwrap();
    let reference =
        build_trajectory(&TrajectorySpec::brief(), servolab::brief::time_base()).unwrap();
    let expected = evaluate_state_space_on_rig(
        &RigParameters::default(),
        &back.design,
        &reference,
        &EvaluationOptions::default(),
    )
    .unwrap()
    .metrics
    .rms_error_counts;
    let lab = servolab()
        .args(["lab", "evaluate", "--json"])
        .arg(&path)
        .output()
        .unwrap();
    assert!(
        lab.status.success(),
        "{}",
        String::from_utf8_lossy(&lab.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&lab.stdout).unwrap();
    assert_eq!(v["rms_error_counts"].as_f64().unwrap(), expected);
    assert!(
        v["structure"]
            .as_str()
            .unwrap()
            .contains("current estimator")
    );
    let graded = servolab()
        .args(["grade", "--json"])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(
        graded.status.success(),
        "{}",
        String::from_utf8_lossy(&graded.stderr)
    );
    let g: serde_json::Value = serde_json::from_slice(&graded.stdout).unwrap();
    let row = &g["grades"][0];
    assert_eq!(row["kind"], "ss");
    assert_eq!(row["lab_rms_error_counts"].as_f64().unwrap(), expected);
    // The same design at T = 0.02 s on the 0.04 s rig: refused, both times named.
    let text = std::fs::read_to_string(&path)
        .unwrap()
        .replace("T = 0.04;", "T = 0.02;");
    let other = dir.path().join("fast.m");
    std::fs::write(&other, text).unwrap();
    let refused = servolab()
        .args(["lab", "evaluate"])
        .arg(&other)
        .output()
        .unwrap();
    assert_eq!(refused.status.code(), Some(2));
    let message = String::from_utf8_lossy(&refused.stderr);
    assert!(
        message.contains("0.02 s") && message.contains("0.04 s"),
        "{message}"
    );
}
