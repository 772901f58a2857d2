//! Issue 18: data that cannot be volts and counts, or too long to identify quickly, are refused
//! with a message that names the experiment, the variable, the sample and what to check.

use servolab::data::{Experiment, ExperimentSet, MAX_SAMPLES};

fn experiment(n: usize, scale_y: f64) -> servolab::Result<ExperimentSet> {
    let t = 0.04;
    let k: Vec<f64> = (0..n).map(|k| k as f64).collect();
    let time: Vec<f64> = k.iter().map(|k| k * t).collect();
    let y: Vec<f64> = k.iter().map(|k| k * scale_y).collect();
    let set = ExperimentSet::new(
        t,
        vec![Experiment::new("binary", k, time, vec![1.5; n], y, t)?],
    )?;
    set.check_plausible_scale()?;
    Ok(set)
}

#[test]
fn absurd_scaling_is_refused() {
    assert!(experiment(501, 1.0).is_ok());
    // y × 1e300 (the reproduction): refused at the first sample beyond 1e9 counts.
    let err = experiment(501, 1e300).unwrap_err().to_string();
    assert!(
        err.contains("experiment 'binary': output at sample 1"),
        "{err}"
    );
    assert!(
        err.contains("1.000e300 counts") && err.contains("check the data's units"),
        "{err}"
    );
    let t = 0.04;
    let k: Vec<f64> = (0..20).map(f64::from).collect();
    let time: Vec<f64> = k.iter().map(|k| k * t).collect();
    let e = Experiment::new("step", k, time, vec![1e4; 20], vec![0.0; 20], t).unwrap();
    let err = ExperimentSet::new(t, vec![e])
        .unwrap()
        .check_plausible_scale()
        .unwrap_err()
        .to_string();
    assert!(err.contains("input at sample 0 is 10000 V"), "{err}");
}

/// Through a file, as `run --data` and `identify` load it.
#[test]
fn a_scaled_file_is_refused_when_loaded() {
    let mut set = experiment(501, 1.0).unwrap();
    let mut scaled = Vec::new();
    for e in set.experiments() {
        let y: Vec<f64> = e.output_counts().iter().map(|y| y * 1e300).collect();
        scaled.push(
            Experiment::new(
                e.name(),
                e.sample_index().to_vec(),
                e.time_s().to_vec(),
                e.input_v().to_vec(),
                y,
                0.04,
            )
            .unwrap(),
        );
    }
    set = ExperimentSet::new(0.04, scaled).unwrap();
    let path = std::env::temp_dir().join(format!("servolab-scaled-{}.csv", std::process::id()));
    std::fs::write(&path, servolab::data::csv::write_csv(&set).unwrap()).unwrap();
    let err = servolab::data::load_experiment_file(&path)
        .unwrap_err()
        .to_string();
    std::fs::remove_file(&path).unwrap();
    assert!(err.contains("beyond the plausible"), "{err}");
}

#[test]
fn too_many_samples_are_refused_with_the_limit() {
    assert!(experiment(MAX_SAMPLES, 1e-3).is_ok());
    let err = experiment(MAX_SAMPLES + 1, 1e-3).unwrap_err().to_string();
    assert!(
        err.contains("has 100001 samples") && err.contains("at most 100000"),
        "{err}"
    );
}

/// Issue 18 item 7: an Octave text file and a MAT-file given as a model say what they are.
#[test]
fn other_kinds_of_file_say_what_they_are() {
    let octave = b"# Created by Octave 8.4.0, Tue Dec 15 01:00:00 2026 UTC\n# name: T\n";
    let err = servolab::data::mat::read_mat(octave)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("Octave text file") && err.contains("save('-v7'"),
        "{err}"
    );
    let path = std::env::temp_dir().join(format!("servolab-model-{}.mat", std::process::id()));
    let mut mat = b"MATLAB 5.0 MAT-file".to_vec();
    mat.extend_from_slice(&[0xff, 0xfe, 0x00, 0x80]);
    std::fs::write(&path, &mat).unwrap();
    let err = servolab::export::model_file::ModelFile::read(&path)
        .unwrap_err()
        .to_string();
    std::fs::remove_file(&path).unwrap();
    assert!(err.contains("a MAT-file (data, not a model)"), "{err}");
    assert!(
        err.contains("servolab identify data.mat -o model.json"),
        "{err}"
    );
}
