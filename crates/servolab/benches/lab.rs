//! Benchmarks of the virtual rig (issue targets in brackets): one lab evaluation, the brief's
//! lead over the 126-sample reference with 40 RK4 sub-steps per sample [≤ 1 ms]; one set of
//! identification experiments, 3 × 501 samples [≤ 20 ms].
//!
//! Run with `cargo bench -p servolab --bench lab`.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use servolab::controller::Controller;
use servolab::lab::evaluate::{EvaluationOptions, evaluate_on_rig};
use servolab::lab::experiment::{ExperimentDesign, run_experiments};
use servolab::lab::rig::RigParameters;
use servolab::trajectory::{TrajectorySpec, build_trajectory};

fn lab(c: &mut Criterion) {
    let rig = RigParameters::default();
    let reference = build_trajectory(&TrajectorySpec::brief(), servolab::brief::time_base())
        .unwrap()
        .position_counts;
    let lead = Controller::Lead {
        a: -0.6,
        b: -0.92,
        k: 0.004,
    };
    let options = EvaluationOptions::default();
    let lead = servolab::controller::SampledController::on(lead, servolab::brief::time_base());
    c.bench_function("lab_evaluation_126_lead_default_rig", |b| {
        b.iter(|| evaluate_on_rig(black_box(&rig), black_box(&lead), &reference, &options))
    });
    let design = ExperimentDesign::default();
    c.bench_function("lab_experiment_set_3x501", |b| {
        b.iter(|| run_experiments(black_box(&rig), black_box(&design), black_box(7)))
    });
}

criterion_group!(benches, lab);
criterion_main!(benches);
