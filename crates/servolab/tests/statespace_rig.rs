//! Part II on the virtual rig, through `run_pipeline` (issue 15's acceptance): the best
//! state-space design on the default rig, against Part I's designs, and on the `vary = 0.2`
//! ensemble; the exported `.m` files reproduce the rig figures.
//!
//! The run tunes no Part I form (`design.tuned_forms = []`) to keep the test quick in a debug
//! build: the Part I figure compared with is the best of the six pole-placement designs on the
//! rig. On the default run the tuned designs measure more than the placed PD on this rig
//! (52.1–66.3 against 44.9 counts), so the best Part I figure is the same either way.

use servolab::lab::evaluate::EvaluationOptions;
use servolab::lab::rig::RigParameters;
use servolab::pipeline::state_space::{ENSEMBLE_VARIATION, evaluate_state_space_on_rig};
use servolab::pipeline::{DataSource, Quiet, RunConfig, RunResult, run_pipeline};
use servolab::statespace::mfile;

fn default_run() -> RunResult {
    let mut config = RunConfig::default();
    config.design.tuned_forms.clear();
    run_pipeline(&config, &Quiet).unwrap()
}

fn rig_of(run: &RunResult) -> RigParameters {
    match &run.data_source {
        DataSource::Rig { sidecar } => sidecar.rig.clone(),
        DataSource::File { .. } => panic!("the default run uses the rig's data"),
    }
}

#[test]
fn part_two_meets_the_acceptance_on_the_rig() {
    let started = std::time::Instant::now();
    let run = default_run();
    let ss = &run.state_space;
    assert_eq!(ss.designs.len(), 4, "{:?}", ss.failures);
    let best = &ss.designs[ss.best().unwrap()];
    let lab = best.lab.as_ref().unwrap();
    // Within ±4 V: no sample clipped.
    assert_eq!(lab.metrics.saturated_fraction, 0.0, "{}", best.name);
    assert!(lab.metrics.peak_command_v <= 4.0);
    assert!(
        lab.metrics.rms_error_counts <= 15.0,
        "{}: {} counts",
        best.name,
        lab.metrics.rms_error_counts
    );
    let part_one = run
        .designs
        .iter()
        .map(|d| d.lab.as_ref().unwrap().metrics.rms_error_counts)
        .fold(f64::INFINITY, f64::min);
    assert!(
        lab.metrics.rms_error_counts <= part_one / 3.0,
        "{} against Part I's {part_one}",
        lab.metrics.rms_error_counts
    );
    let ensemble = best.ensemble.as_ref().unwrap();
    assert_eq!(ensemble.seeds, (1..=10).collect::<Vec<u64>>());
    assert!(ensemble.median_rms_error_counts <= 25.0, "{ensemble:?}");
    assert!(
        ensemble.saturated_fraction.iter().all(|&s| s <= 0.05),
        "{ensemble:?}"
    );
    // The median is the middle of the per-seed figures.
    let mut sorted = ensemble.rms_error_counts.clone();
    sorted.sort_by(f64::total_cmp);
    assert_eq!(
        ensemble.median_rms_error_counts,
        0.5 * (sorted[4] + sorted[5])
    );
    println!(
        "best {} ({}): rig {:.3} counts, Part I best {part_one:.3}, ensemble median {:.3}; {:?}",
        best.name,
        best.file_name,
        lab.metrics.rms_error_counts,
        ensemble.median_rms_error_counts,
        started.elapsed()
    );
}

/// Every exported Part II file, read back, gives the predicted RMS it states and, run on the rig
/// (default and one varied seed), the stage's rig figures to 1e-9 (the same design through the
/// file's text: an independent path from the stage's in-memory design).
#[test]
fn exported_files_reproduce_the_rig_figures() {
    let run = default_run();
    let outputs = run.outputs().unwrap();
    let rig = rig_of(&run);
    let options = EvaluationOptions::default();
    let ss = &run.state_space;
    for d in &ss.designs {
        let path = std::path::Path::new("controllers").join(&d.file_name);
        let file = outputs.iter().find(|f| f.relative_path == path).unwrap();
        let back = mfile::parse(std::str::from_utf8(&file.bytes).unwrap()).unwrap();
        assert_eq!(
            back.predicted_rms_error_counts,
            Some(d.predicted.metrics.rms_error_counts)
        );
        let lab =
            evaluate_state_space_on_rig(&rig, &back.design, &run.trajectory, &options).unwrap();
        let expected = d.lab.as_ref().unwrap().metrics.rms_error_counts;
        assert!(
            (lab.metrics.rms_error_counts - expected).abs() <= 1e-9 * expected,
            "{}: {} vs {expected}",
            d.name,
            lab.metrics.rms_error_counts
        );
        let ensemble = d.ensemble.as_ref().unwrap();
        {
            let varied = rig.vary(ENSEMBLE_VARIATION, 3).unwrap();
            let third =
                evaluate_state_space_on_rig(&varied, &back.design, &run.trajectory, &options)
                    .unwrap();
            let expected = ensemble.rms_error_counts[2];
            assert!((third.metrics.rms_error_counts - expected).abs() <= 1e-9 * expected);
        }
    }
    let names: Vec<&str> = ss.designs.iter().map(|d| d.file_name.as_str()).collect();
    assert_eq!(names, ["slss.m", "slsst.m", "slssit.m", "slssqt.m"]);
}

/// A varied rig whose recommended model has no beam mode (`vary = 0.2`, seed 1: oe2io, while
/// the data show the 7.5 Hz mode and the model set carries a model with it): Part II is
/// realized from the mode model, so its estimator tracks the mode instead of the state feedback
/// exciting it. Measured end to end before the change: LQR 70.6 counts with 71 % of the
/// samples saturated, the integral design 46.7 with 56 %; after: 4.7 and 2.4 without
/// saturation. The bound is issue 15's (≤ 15 counts, ≤ 5 % saturated).
#[test]
fn part_two_is_designed_on_the_mode_model_when_the_chosen_model_has_none() {
    let mut config = RunConfig::default();
    config.design.tuned_forms.clear();
    config.data.vary = 0.2;
    config.data.seed = 1;
    let run = run_pipeline(&config, &Quiet).unwrap();
    let chosen = run.identification.recommended().label.clone();
    let mode = run
        .identification
        .mode_model()
        .expect("the data show the beam mode")
        .label
        .clone();
    assert_ne!(
        chosen, mode,
        "this seed must exercise a chosen model without the mode"
    );
    let realization = run.state_space.realization.as_ref().unwrap();
    assert_eq!(realization.model_label, mode);
    assert!(!run.state_space.designs.is_empty());
    for d in &run.state_space.designs {
        let lab = d.lab.as_ref().unwrap();
        assert!(
            lab.metrics.saturated_fraction <= 0.05,
            "{}: {} saturated",
            d.name,
            lab.metrics.saturated_fraction
        );
    }
    let best = &run.state_space.designs[run.state_space.best().unwrap()];
    let rms = best.lab.as_ref().unwrap().metrics.rms_error_counts;
    assert!(
        rms <= 15.0,
        "best Part II design {}: {rms} counts",
        best.name
    );
}
