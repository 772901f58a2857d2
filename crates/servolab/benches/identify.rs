//! Benchmarks of identification (issue targets in brackets), on 501 samples of the beam-mode
//! model G2 by ZOH with a random binary input and integer-count quantization:
//! ARX orders 1..6, free [≤ 0.2 ms in total] and integrator imposed; one output-error refinement
//! of the order-4 imposed model [≤ 20 ms]; the whole `identify` call (orders 1..6, both variants,
//! ARX and OE, validation on two more experiments) for reference.
//!
//! Run with `cargo bench -p servolab --bench identify`.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use servolab::data::{Experiment, ExperimentSet};
use servolab::identify::{
    IdentifyOptions, ImposedInputTerms, ModelStructure, OeOptions, Segment, Traces, fit_arx,
    identify, refine_output_error,
};
use servolab::lti::TransferFunction;
use servolab::lti::discretize::{Discretization, discretize};
use servolab::lti::time_response::forced_response;

const T: f64 = 0.04;

fn g2() -> TransferFunction<servolab::lti::Discrete> {
    let wr = 2.0 * std::f64::consts::PI * 7.5;
    let mode = TransferFunction::continuous(&[wr * wr], &[1.0, 2.0 * 0.03 * wr, wr * wr]).unwrap();
    let g = servolab::brief::g1().series(&mode).unwrap();
    discretize(&g, T, Discretization::ZeroOrderHold).unwrap()
}

fn experiment(name: &str, seed: u64) -> Experiment {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let u: Vec<f64> = (0..501)
        .map(|_| if rng.random::<bool>() { 1.0 } else { -1.0 })
        .collect();
    let y: Vec<f64> = forced_response(&g2(), &u)
        .unwrap()
        .output
        .iter()
        .map(|y| y.round())
        .collect();
    let k: Vec<f64> = (0..501).map(f64::from).collect();
    let t = k.iter().map(|k| k * T).collect();
    Experiment::new(name, k, t, u, y, T).unwrap()
}

fn arx(c: &mut Criterion) {
    let e = experiment("binary", 1);
    let seg = [Segment::of(&e, None).unwrap()];
    c.bench_function("arx_orders_1_to_6_free_501", |b| {
        b.iter(|| {
            for n in 1..=6 {
                black_box(fit_arx(black_box(&seg), &ModelStructure::free(n), T).unwrap());
            }
        })
    });
    c.bench_function("arx_orders_1_to_6_imposed_501", |b| {
        b.iter(|| {
            for n in 1..=6 {
                let s = ModelStructure::integrator_imposed(n, ImposedInputTerms::SameAsOrder);
                black_box(fit_arx(black_box(&seg), &s, T).unwrap());
            }
        })
    });
    let s = ModelStructure::integrator_imposed(4, ImposedInputTerms::SameAsOrder);
    let start = fit_arx(&seg, &s, T).unwrap();
    c.bench_function("oe_refinement_order_4_imposed_501", |b| {
        b.iter(|| {
            black_box(
                refine_output_error(&seg, black_box(&start), T, &OeOptions::default()).unwrap(),
            )
        })
    });
}

fn whole(c: &mut Criterion) {
    let set = ExperimentSet::new(
        T,
        vec![
            experiment("binary", 1),
            experiment("normal", 2),
            experiment("other", 3),
        ],
    )
    .unwrap();
    let options = IdentifyOptions {
        traces: Traces::Off,
        ..IdentifyOptions::default()
    };
    let mut group = c.benchmark_group("identify");
    group.sample_size(20);
    group.bench_function("identify_orders_1_to_6_both_variants_arx_and_oe", |b| {
        b.iter(|| black_box(identify(black_box(&set), &options).unwrap()))
    });
    group.finish();
}

criterion_group!(benches, arx, whole);
criterion_main!(benches);
