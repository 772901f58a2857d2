//! The state-space lab file `<initials>ss*.m` run in GNU Octave: `tools/oracles/ss_simulate.m`
//! (an independent transcription of `docs/domain.md`'s Part II loop) simulates the file and must give
//! the RMS servolab predicts, to 1e-9 counts. Skipped, loudly, without Octave
//! (`scripts/install-octave.sh` installs it).

use std::path::{Path, PathBuf};
use std::process::Command;

use servolab::statespace::controller::StateSpaceController;
use servolab::statespace::design::{
    AntiWindup, DesignSpec, EstimatorSpec, FeedbackSpec, Feedforward, design,
};
use servolab::statespace::estimator::{EstimatorKind, EstimatorSource};
use servolab::statespace::mfile;
use servolab::statespace::place::PoleSpec;
use servolab::statespace::realize::{motor_physical, motor_with_mode, zero_order_hold};
use servolab::statespace::riccati::KalmanNoise;
use servolab::statespace::simulate::{SimulationOptions, simulate};
use servolab::trajectory::{TrajectorySpec, build_trajectory};

fn octave_rms(file: &Path) -> Option<f64> {
    if Command::new("octave").arg("--version").output().is_err() {
        let message = "Octave is not installed (scripts/install-octave.sh installs it), so the \
                       lab file is not simulated in Octave";
        if std::env::var("SERVOLAB_REQUIRE_OCTAVE").is_ok_and(|v| v == "1") {
            panic!("{message}, and SERVOLAB_REQUIRE_OCTAVE=1");
        }
        eprintln!("SKIPPED: {message} (set SERVOLAB_REQUIRE_OCTAVE=1 to make this a failure)");
        return None;
    }
    let oracles = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tools/oracles");
    let script = format!(
        "addpath('{}'); printf('RMS=%.17g\\n', ss_simulate('{}'));",
        oracles.display(),
        file.display()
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
    let line = stdout
        .lines()
        .find(|l| l.starts_with("RMS="))
        .expect("RMS line");
    Some(line[4..].parse().unwrap())
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("servolab-ss-octave-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

#[test]
fn octave_simulation_of_the_lab_file_gives_the_same_rms() {
    let t = 0.04;
    let g1 = zero_order_hold(&motor_physical(6450.0, 0.4).unwrap(), t).unwrap();
    let wr = 2.0 * std::f64::consts::PI * 7.5;
    let g2 = zero_order_hold(&motor_with_mode(6450.0, 0.4, wr, 0.03).unwrap(), t).unwrap();
    let fast_integral = FeedbackSpec::Poles(vec![
        PoleSpec::DampingFrequency {
            zeta: 0.7,
            wn_rad_s: 25.0,
        },
        PoleSpec::SPlane { re: -25.0, im: 0.0 },
    ]);
    let cases = [
        (
            g1.clone(),
            DesignSpec {
                feedback: fast_integral.clone(),
                estimator: EstimatorSpec {
                    kind: EstimatorKind::Reduced,
                    source: EstimatorSource::Poles {
                        poles: vec![PoleSpec::SPlane { re: -30.0, im: 0.0 }],
                    },
                },
                integral: Some(AntiWindup::ConditionalIntegration),
                feedforward: Feedforward::Trajectory,
                friction_feedforward_v: Some(0.15),
                ..DesignSpec::default()
            },
        ),
        (
            g1,
            DesignSpec {
                feedback: fast_integral,
                estimator: EstimatorSpec {
                    kind: EstimatorKind::Prediction,
                    source: EstimatorSource::Poles {
                        poles: vec![PoleSpec::DampingFrequency {
                            zeta: 0.7,
                            wn_rad_s: 30.0,
                        }],
                    },
                },
                integral: Some(AntiWindup::ConditionalIntegration),
                ..DesignSpec::default()
            },
        ),
        (
            g2,
            DesignSpec {
                feedback: FeedbackSpec::Lqr {
                    state_weights: vec![1.0 / 2500.0, 1.0 / 2.25e6, 1.0 / 2500.0, 1.0 / 2.25e6],
                    command_weight: 1.0 / 16.0,
                },
                estimator: EstimatorSpec {
                    kind: EstimatorKind::Current,
                    source: EstimatorSource::Kalman {
                        noise: KalmanNoise::default(),
                    },
                },
                feedforward: Feedforward::Trajectory,
                ..DesignSpec::default()
            },
        ),
    ];
    let reference =
        build_trajectory(&TrajectorySpec::brief(), servolab::brief::time_base()).unwrap();
    for (i, (plant, spec)) in cases.into_iter().enumerate() {
        let d = design(&plant, &spec).unwrap();
        let c = StateSpaceController::new(&d, &reference).unwrap();
        let run = simulate(
            &plant,
            &c,
            &reference.position_counts,
            &SimulationOptions::default(),
        )
        .unwrap();
        let rms = run.metrics.rms_error_counts;
        let path = scratch(&format!("case{i}{}", mfile::file_name("gps", &d).unwrap()));
        mfile::write(&path, &d, rms, servolab::export::Overwrite::Replace).unwrap();
        let Some(octave) = octave_rms(&path) else {
            return;
        };
        assert!(
            (octave - rms).abs() <= 1e-9,
            "case {i}: Octave {octave} vs servolab {rms}"
        );
    }
}
