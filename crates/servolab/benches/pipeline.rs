//! Benchmark of the whole job as `servolab run` does it, without the report and the file writes
//! (issue target for the command, report included: ≤ 1 s wall on the 2-core machine): the rig's
//! experiments, identification, trajectory, pole placement of six forms, tuning of four, the lab
//! evaluation of all ten designs; then, separately, the tuning of each form alone.
//!
//! Run with `cargo bench -p servolab --bench pipeline`.

use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use servolab::controller::ControllerKind;
use servolab::design::tune::{Silent, TuneOptions, tune};
use servolab::pipeline::{Progress, RunConfig, run_pipeline};
use servolab::simulate::LoopOptions;

struct Quiet;
impl Progress for Quiet {
    fn stage(&self, _: &str) {}
}
impl servolab::design::tune::Progress for Quiet {}

fn pipeline(c: &mut Criterion) {
    let config = RunConfig::default();
    let mut group = c.benchmark_group("pipeline");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(10));
    group.bench_function("run_pipeline_default", |b| {
        b.iter(|| run_pipeline(black_box(&config), &Quiet).unwrap())
    });
    // One tuner at the run's settings on the run's model set, without warm starts.
    let untuned = RunConfig {
        design: servolab::pipeline::config::DesignConfig {
            tuned_forms: Vec::new(),
            ..config.design.clone()
        },
        ..config.clone()
    };
    let result = run_pipeline(&untuned, &Quiet).unwrap();
    let models: Vec<_> = result.model_set.iter().map(|m| m.plant.clone()).collect();
    let reference = &result.trajectory.position_counts;
    for kind in [
        ControllerKind::Pd,
        ControllerKind::Lead,
        ControllerKind::Pid,
        ControllerKind::PidLead,
    ] {
        let options = TuneOptions {
            candidates: config.design.candidates,
            ..TuneOptions::for_plant(kind, &models[0], reference).unwrap()
        };
        group.bench_function(format!("tune_{kind}_2^16_two_models"), |b| {
            b.iter(|| {
                tune(
                    &models,
                    reference,
                    &LoopOptions::default(),
                    &options,
                    &Silent,
                )
                .unwrap()
            })
        });
    }
    group.finish();
}

criterion_group!(benches, pipeline);
criterion_main!(benches);
