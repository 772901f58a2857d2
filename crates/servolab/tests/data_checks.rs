//! Issue 18: data that cannot be volts and counts, or too long to identify quickly, are refused
//! with a message that names the experiment, the variable, the sample and what to check.

use servolab::data::{Experiment, MAX_SAMPLES};

fn experiment(n: usize, scale_y: f64) -> servolab::Result<Experiment> {
    let t = 0.04;
    let k: Vec<f64> = (0..n).map(|k| k as f64).collect();
    let time: Vec<f64> = k.iter().map(|k| k * t).collect();
    let y: Vec<f64> = k.iter().map(|k| k * scale_y).collect();
    Experiment::new("binary", k, time, vec![1.5; n], y, t)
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
    let err = Experiment::new("step", k, time, vec![1e4; 20], vec![0.0; 20], t)
        .unwrap_err()
        .to_string();
    assert!(err.contains("input at sample 0 is 10000 V"), "{err}");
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
