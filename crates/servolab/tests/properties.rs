//! Property tests with fixed seeds (proptest's default deterministic RNG per test name is
//! replaced by an explicit seed in the config, so failures reproduce).

use num_complex::Complex64;
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use servolab::controller::{Controller, ControllerKind};
use servolab::feedback::Loop;
use servolab::lti::margins::margins;
use servolab::lti::time_response::forced_response;
use servolab::lti::{Discrete, TransferFunction};
use servolab::simulate::{LoopOptions, Outcome, Simulation};
use servolab::trajectory::{TrajectorySpec, build_trajectory};

fn runner(cases: u32) -> TestRunner {
    let config = Config {
        cases,
        failure_persistence: None,
        ..Config::default()
    };
    let seed = [7u8; 32];
    TestRunner::new_with_rng(config, TestRng::from_seed(RngAlgorithm::ChaCha, &seed))
}

/// Poles/zeros as conjugate-closed sets: `n` roots with magnitude below `radius`.
fn roots(n: usize, radius: f64) -> impl Strategy<Value = Vec<Complex64>> {
    prop::collection::vec((0.0..radius, 0.0..std::f64::consts::PI, any::<bool>()), n).prop_map(
        move |raw| {
            let mut out = Vec::new();
            for (r, angle, complex) in raw {
                if out.len() + 2 <= n && complex {
                    let z = Complex64::from_polar(r, angle);
                    out.push(z);
                    out.push(z.conj());
                } else if out.len() < n {
                    out.push(Complex64::new(if angle > 1.5 { -r } else { r }, 0.0));
                }
            }
            out
        },
    )
}

fn plant() -> impl Strategy<Value = TransferFunction<Discrete>> {
    (1usize..=5, 0.2..1.6f64, -50.0..50.0f64).prop_flat_map(|(n, radius, gain)| {
        (roots(n, radius), roots(n - 1, 1.2)).prop_map(move |(p, z)| {
            TransferFunction::from_zeros_poles_gain(&z, &p, gain, Discrete::new(0.04).unwrap())
                .unwrap()
        })
    })
}

fn controller() -> impl Strategy<Value = Controller> {
    (
        0usize..6,
        prop::collection::vec(-2.0..2.0f64, 3),
        -0.5..0.5f64,
    )
        .prop_map(|(i, p, k)| {
            let kind = ControllerKind::ALL[i];
            let names = kind.parameter_names();
            let params: Vec<(&str, f64)> = names
                .iter()
                .enumerate()
                .map(|(j, n)| (*n, if *n == "K" { k } else { p[j.min(2)] }))
                .collect();
            Controller::from_parameters(kind, &params).unwrap()
        })
}

/// Random plants (stable and unstable) and controllers: the kernels never panic, a completed
/// run has finite figures and a diverged one has none.
#[test]
fn loop_never_panics_and_never_hides_nan() {
    let reference = build_trajectory(&TrajectorySpec::brief(), servolab::brief::time_base())
        .unwrap()
        .position_counts;
    runner(600)
        .run(&(plant(), controller(), 0.1..10.0f64), |(g, c, limit)| {
            let options = LoopOptions {
                command_limit_v: limit,
                ..LoopOptions::default()
            };
            let simulation = Simulation::new(&g, &c, &options).unwrap();
            let fast = simulation.run(&reference).unwrap();
            prop_assert_eq!(
                (fast.outcome, fast.metrics),
                simulation.figures(&reference).unwrap()
            );
            match (&fast.outcome, &fast.metrics) {
                (Outcome::Completed, Some(m)) => {
                    prop_assert!(m.rms_error_counts.is_finite());
                    prop_assert!(m.peak_command_v.is_finite() && m.chatter_v.is_finite());
                    prop_assert!((0.0..=1.0).contains(&m.saturated_fraction));
                }
                (Outcome::Diverged { at_sample }, None) => {
                    prop_assert!(*at_sample < reference.len());
                }
                other => prop_assert!(false, "inconsistent run: {other:?}"),
            }
            Ok(())
        })
        .unwrap();
}

/// Where the loop is linear (stable closed loops with the limit out of reach) the kernel's
/// output equals the forced response of the closed loop DG/(1 + DG) to r, an independent
/// computation, to 1e-7 of the output scale.
#[test]
fn kernel_equals_the_closed_loop_transfer_function() {
    let reference = build_trajectory(&TrajectorySpec::brief(), servolab::brief::time_base())
        .unwrap()
        .position_counts;
    let compared = std::sync::atomic::AtomicUsize::new(0);
    let options = LoopOptions {
        command_limit_v: 1e12,
        divergence_bound_counts: 1e15,
        divergence_bound_v: 1e15,
    };
    runner(600)
        .run(&(plant(), controller()), |(g, c)| {
            let the_loop = Loop::at_plant_rate(&c, &g).unwrap();
            if !the_loop.stability().is_ok_and(|s| s.stable) {
                return Ok(());
            }
            let run = Simulation::new(&g, &c, &options)
                .unwrap()
                .run(&reference)
                .unwrap();
            prop_assert_eq!(run.outcome, Outcome::Completed);
            let closed = the_loop.closed_loop().unwrap();
            let expected = forced_response(&closed, &reference).unwrap().output;
            let scale = expected.iter().fold(1.0f64, |m, y| m.max(y.abs()));
            for (a, b) in run.samples.output_counts.iter().zip(&expected) {
                prop_assert!((a - b).abs() <= 1e-7 * scale, "{a} vs {b} (scale {scale})");
            }
            compared.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            Ok(())
        })
        .unwrap();
    let compared = compared.into_inner();
    assert!(
        compared >= 30,
        "only {compared} of 600 random loops were stable; widen the strategy"
    );
}

/// Roots of a polynomial built from random well-separated roots are recovered.
#[test]
fn roots_round_trip() {
    runner(300)
        .run(&(1usize..=8).prop_flat_map(|n| roots(n, 2.0)), |r| {
            let p = servolab::poly::Polynomial::from_roots(&r).unwrap();
            let found = p.roots().unwrap();
            prop_assert_eq!(found.len(), r.len());
            // Residual test: each found root makes |p| small relative to the coefficient scale.
            let scale: f64 = p.ascending().iter().map(|c| c.abs()).sum::<f64>().max(1.0);
            for z in &found {
                let value = p.eval_complex(*z).norm();
                prop_assert!(
                    value <= 1e-9 * scale * (1.0 + z.norm()).powi(r.len() as i32),
                    "{value}"
                );
            }
            Ok(())
        })
        .unwrap();
}

/// At every reported crossover the defining condition holds: |L| = 1 at a gain crossover,
/// L real and negative at a phase crossover; and stability agrees with the closed-loop poles.
#[test]
fn margins_satisfy_their_definitions() {
    runner(300)
        .run(&(plant(), controller()), |(g, c)| {
            let l = c.transfer_function(0.04).unwrap().series(&g).unwrap();
            let m = margins(&l).unwrap();
            for pm in &m.gain_crossings {
                let z = Complex64::from_polar(1.0, pm.gain_crossover_rad_s * 0.04);
                prop_assert!((l.evaluate(z).norm() - 1.0).abs() < 1e-6);
            }
            for gm in &m.phase_crossings {
                let z = Complex64::from_polar(1.0, gm.phase_crossover_rad_s * 0.04);
                let v = l.evaluate(z);
                prop_assert!(v.re < 0.0 && v.im.abs() <= 1e-6 * v.norm(), "{v}");
                prop_assert!((gm.gain_margin_ratio * v.norm() - 1.0).abs() < 1e-9);
            }
            let radius = l
                .unity_feedback()
                .unwrap()
                .poles()
                .unwrap()
                .iter()
                .map(|p| p.norm())
                .fold(0.0, f64::max);
            prop_assert_eq!(m.closed_loop_stable, radius < 1.0);
            Ok(())
        })
        .unwrap();
}
