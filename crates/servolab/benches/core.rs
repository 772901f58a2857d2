//! Benchmarks of the core numerics (issue targets in brackets):
//! the 126-sample closed loop, lead on ZOH(G1) [≤ 1 µs]; the frequency response at 1000 points
//! [≤ 20 µs]; polynomial roots of degree 3 to 8.
//!
//! Run with `cargo bench -p servolab --bench core`. The `_cpu_time` benchmarks time the same
//! calls by the thread's CPU time (`common`), steadier than wall-clock time on a shared machine.

mod common;

use std::hint::black_box;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use num_complex::Complex64;
use servolab::brief;
use servolab::controller::Controller;
use servolab::controller::SampledController;
use servolab::lti::frequency::{frequency_response, frequency_response_with, log_grid};
use servolab::poly::Polynomial;
use servolab::simulate::{LoopOptions, Simulation, simulate_closed_loop};
use servolab::trajectory::{TrajectorySpec, build_trajectory};

fn closed_loop(c: &mut Criterion) {
    let plant = brief::g1_zoh(0.04).unwrap();
    let reference = build_trajectory(&TrajectorySpec::brief(), servolab::brief::time_base())
        .unwrap()
        .position_counts;
    let lead = Controller::Lead {
        a: -0.6,
        b: -0.92,
        k: 0.004,
    };
    let options = LoopOptions::default();
    let sampled = SampledController::on(lead, plant.time_base());
    c.bench_function("closed_loop_126_lead_zoh_g1", |b| {
        b.iter(|| {
            simulate_closed_loop(black_box(&plant), black_box(&sampled), &reference, &options)
        })
    });
    let simulation = Simulation::new(&plant, &lead, &options).unwrap();
    c.bench_function("closed_loop_126_prepared_kernel", |b| {
        b.iter(|| black_box(&simulation).run(black_box(&reference)))
    });
    c.bench_function("closed_loop_126_prepared_figures_only", |b| {
        b.iter(|| black_box(&simulation).figures(black_box(&reference)))
    });
    c.bench_function("closed_loop_126_lead_zoh_g1_cpu_time", |b| {
        common::iter_cpu_time(b, || {
            simulate_closed_loop(black_box(&plant), black_box(&sampled), &reference, &options)
        })
    });
    c.bench_function("closed_loop_126_prepared_kernel_cpu_time", |b| {
        common::iter_cpu_time(b, || black_box(&simulation).run(black_box(&reference)))
    });
    c.bench_function("closed_loop_126_prepared_figures_only_cpu_time", |b| {
        common::iter_cpu_time(b, || black_box(&simulation).figures(black_box(&reference)))
    });
}

fn frequency(c: &mut Criterion) {
    let plant = brief::g1_zoh(0.04).unwrap();
    let lead = Controller::Lead {
        a: -0.6,
        b: -0.92,
        k: 0.004,
    };
    let loop_gain = lead
        .transfer_function(0.04)
        .unwrap()
        .series(&plant)
        .unwrap();
    let grid = log_grid(1e-2, std::f64::consts::PI / 0.04, 1000).unwrap();
    c.bench_function("frequency_response_1000_points_lead_g1", |b| {
        b.iter(|| frequency_response(black_box(&loop_gain), black_box(&grid)))
    });
    // The same with each instruction set the processor has (identical numbers; speed only).
    for &set in servolab::simulate::batch::available_instruction_sets() {
        c.bench_function(
            &format!("frequency_response_1000_points_lead_g1_{set:?}"),
            |b| {
                b.iter(|| {
                    frequency_response_with(set, black_box(&loop_gain), black_box(&grid)).unwrap()
                })
            },
        );
    }
    c.bench_function("margins_lead_g1", |b| {
        b.iter(|| servolab::lti::margins::margins(black_box(&loop_gain)))
    });
}

fn roots(c: &mut Criterion) {
    let mut group = c.benchmark_group("roots");
    for degree in 3..=8usize {
        let roots: Vec<Complex64> = (0..degree)
            .map(|i| Complex64::new(0.9 - 0.2 * i as f64, 0.0))
            .collect();
        let p = Polynomial::from_roots(&roots).unwrap();
        group.bench_with_input(BenchmarkId::from_parameter(degree), &p, |b, p| {
            b.iter(|| black_box(p).roots())
        });
    }
    group.finish();
}

criterion_group!(benches, closed_loop, frequency, roots);
criterion_main!(benches);
