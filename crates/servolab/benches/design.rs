//! Benchmarks of the design stage: the batch evaluator on leads around ZOH(G1) over the
//! 126-sample reference, with saturation and RMS (`rms_and_peak`) and with the tuner's figures
//! (`search`, adds chatter), writing into one output vector reused from call to call as the
//! tuner does (and once with a fresh vector per call). Throughput is in candidates per second.
//!
//! The acceptance figures of issue 12 and the benchmarks that give them:
//!
//! | figure | benchmark |
//! | --- | --- |
//! | one core, ≥ 15 M candidates/s | `rms_and_peak_one_core` (wall), `rms_and_peak_one_core_cpu_time` (the thread's CPU time) |
//! | two cores, ≥ 1.8× one core | `rms_and_peak_pool_2_threads` over `rms_and_peak_pool_1_threads`: `evaluate_into` on rayon pools of exactly two and exactly one thread |
//!
//! The `_cpu_time` runs time the one-core cases by the thread's CPU time (`common`), steadier
//! than wall-clock time on a shared machine. The `_process_cpu_time` runs of the two pools time
//! the CPU time of the whole process, the core-seconds a call costs: on an idle machine the
//! two-thread pool's wall time is that over two if the work scales perfectly, so the pair shows
//! what the split itself costs apart from the other work on the machine. `all_cores` uses
//! rayon's global pool (one thread per core).
//!
//! Run with `cargo bench -p servolab --bench design -- rms_and_peak` (the acceptance pairs:
//! `-- 'rms_and_peak_(one_core|pool_1_threads|pool_2_threads)$'`);
//! `tools/bench_batch_vs_numpy.sh` runs the one-core case and the numpy baseline
//! (`tools/numpy_batch_baseline.py`) back to back.

mod common;

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use servolab::brief;
use servolab::controller::ControllerKind;
use servolab::simulate::LoopOptions;
use servolab::simulate::batch::{
    BatchEvaluator, Figures, available_instruction_sets, instruction_set,
};
use servolab::trajectory::{TrajectorySpec, build_trajectory};

/// `count` leads on a deterministic lattice of the box a ∈ [−0.9, −0.3], b ∈ [−0.98, −0.8],
/// K ∈ [0.002, 0.05] (the acceptance grid's box).
fn lead_rows(count: usize) -> Vec<f64> {
    let mut rows = Vec::with_capacity(3 * count);
    for i in 0..count {
        let x = |mult: f64| (i as f64 * mult).fract();
        rows.push(-0.9 + 0.6 * x(0.618_033_988_75));
        rows.push(-0.98 + 0.18 * x(0.754_877_666_25));
        rows.push(0.002 + 0.048 * x(0.569_840_290_99));
    }
    rows
}

fn batch(c: &mut Criterion) {
    let plant = brief::g1_zoh(0.04).unwrap();
    let reference = build_trajectory(&TrajectorySpec::brief(), servolab::brief::time_base())
        .unwrap()
        .position_counts;
    let batch = BatchEvaluator::new(
        &plant,
        ControllerKind::Lead,
        &reference,
        &LoopOptions::default(),
    )
    .unwrap();
    eprintln!("batch kernel instruction set: {:?}", instruction_set());
    let count = 1 << 16;
    let rows = lead_rows(count);
    let mut group = c.benchmark_group("batch_lead_zoh_g1_126");
    group.throughput(Throughput::Elements(count as u64));
    // The search's way: one output vector reused from call to call.
    let mut out = Vec::new();
    for (name, figures) in [
        ("rms_and_peak", Figures::RmsAndPeak),
        ("search", Figures::Search),
    ] {
        group.bench_function(format!("{name}_one_core"), |b| {
            b.iter(|| {
                batch
                    .evaluate_serial_into(black_box(&rows), figures, &mut out)
                    .unwrap()
            })
        });
        group.bench_function(format!("{name}_all_cores"), |b| {
            b.iter(|| {
                batch
                    .evaluate_into(black_box(&rows), figures, &mut out)
                    .unwrap()
            })
        });
    }
    // The one-core runs timed by the thread's CPU time (`common`: steadier on a shared machine).
    for (name, figures) in [
        ("rms_and_peak", Figures::RmsAndPeak),
        ("search", Figures::Search),
    ] {
        group.bench_function(format!("{name}_one_core_cpu_time"), |b| {
            common::iter_cpu_time(b, || {
                batch
                    .evaluate_serial_into(black_box(&rows), figures, &mut out)
                    .unwrap()
            })
        });
    }
    // The acceptance pair for the two-core speed-up: `evaluate_into` on rayon pools of exactly
    // one and of exactly two threads (speed-up = the one-thread time over the two-thread time).
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let mut pool_out = Vec::new();
        group.bench_function(format!("rms_and_peak_pool_{threads}_threads"), |b| {
            b.iter(|| {
                pool.install(|| {
                    batch
                        .evaluate_into(black_box(&rows), Figures::RmsAndPeak, &mut pool_out)
                        .unwrap()
                })
            })
        });
        group.bench_function(
            format!("rms_and_peak_pool_{threads}_threads_process_cpu_time"),
            |b| {
                common::iter_process_cpu_time(b, || {
                    pool.install(|| {
                        batch
                            .evaluate_into(black_box(&rows), Figures::RmsAndPeak, &mut pool_out)
                            .unwrap()
                    })
                })
            },
        );
    }
    // A fresh output vector per call (`evaluate_serial`): the same work plus its page faults.
    group.bench_function("rms_and_peak_one_core_fresh_vector", |b| {
        b.iter(|| {
            batch
                .evaluate_serial(black_box(&rows), Figures::RmsAndPeak)
                .unwrap()
        })
    });
    // The same run with each instruction set the processor has (identical numbers; speed only).
    for &set in available_instruction_sets() {
        let forced = batch.clone().with_instruction_set(set).unwrap();
        group.bench_function(format!("rms_and_peak_one_core_{set:?}"), |b| {
            b.iter(|| {
                forced
                    .evaluate_serial_into(black_box(&rows), Figures::RmsAndPeak, &mut out)
                    .unwrap()
            })
        });
    }
    group.finish();
}

criterion_group!(benches, batch);
criterion_main!(benches);
