//! Rig-like synthetic identification data, for tests only (identification never sees a rig).
//!
//! A small stand-alone simulation of `docs/domain.md`'s default rig, written here so that the
//! identification tests do not depend on `servolab::lab`: inertia J = 0.0225 kg m², torque
//! constant 0.0912 N m/A, viscous friction 0.009 N m s/rad (τ = 2.5 s), Coulomb / static friction
//! 0.035 / 0.045 N m with stick–slip, a PWM current amplifier of 2.5 A/V clipping at ±5 V and
//! ±12 A, a 12-bit D/A over ±5 V, a 7.5 Hz mode with ζ = 0.03 on the measured angle, and a
//! 4000-count encoder read as whole counts (floor). Its linear part is G2 of `docs/domain.md`.
//!
//! Integration: symplectic Euler at 200 substeps per sample (h = 0.2 ms; h·ω_r ≈ 0.01), with the
//! motor stuck whenever it stops and the motor torque is within the static friction.
//! Inputs (seeded ChaCha8): `binary` ±1 V, a fresh random sign each sample; `normal` N(0, 1) V
//! clipped to ±4 V; `step` 1.5 V from k = 0. 501 samples each at T = 0.04 s.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use servolab::data::{Experiment, ExperimentSet};

pub const T: f64 = 0.04;
pub const SAMPLES: usize = 501;

const J: f64 = 0.0225;
const KT: f64 = 0.0912;
const B: f64 = 0.009;
const COULOMB: f64 = 0.035;
const STATIC: f64 = 0.045;
const AMP_GAIN: f64 = 2.5;
const COUNTS_PER_RAD: f64 = 4000.0 / (2.0 * std::f64::consts::PI);
const SUBSTEPS: usize = 200;

/// The D/A: 12 bits over ±5 V.
fn dac(u: f64) -> f64 {
    let lsb = 10.0 / 4096.0;
    ((u / lsb).round() * lsb).clamp(-5.0, 5.0 - lsb)
}

/// Simulates the rig from rest at angle 0 for the commanded inputs; returns (applied u, counts).
pub fn simulate(commands: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let wr = 2.0 * std::f64::consts::PI * 7.5;
    let zeta = 0.03;
    let h = T / SUBSTEPS as f64;
    let (mut theta, mut omega) = (0.0f64, 0.0f64);
    let (mut meas, mut meas_rate) = (0.0f64, 0.0f64);
    let mut applied = Vec::with_capacity(commands.len());
    let mut counts = Vec::with_capacity(commands.len());
    for &c in commands {
        counts.push((meas * COUNTS_PER_RAD).floor());
        let u = dac(c);
        applied.push(u);
        let current = (AMP_GAIN * u.clamp(-5.0, 5.0)).clamp(-12.0, 12.0);
        let torque = KT * current;
        for _ in 0..SUBSTEPS {
            if omega == 0.0 && torque.abs() <= STATIC {
                // Stuck.
            } else {
                let friction = if omega != 0.0 {
                    COULOMB * omega.signum()
                } else {
                    COULOMB * torque.signum()
                };
                let next = omega + h * (torque - B * omega - friction) / J;
                omega = if omega != 0.0 && next.signum() != omega.signum() {
                    0.0
                } else {
                    next
                };
            }
            theta += h * omega;
            meas_rate += h * (wr * wr * (theta - meas) - 2.0 * zeta * wr * meas_rate);
            meas += h * meas_rate;
        }
    }
    (applied, counts)
}

fn experiment(name: &str, commands: &[f64]) -> Experiment {
    let (u, y) = simulate(commands);
    let k: Vec<f64> = (0..commands.len()).map(|k| k as f64).collect();
    let t = k.iter().map(|k| k * T).collect();
    Experiment::new(name, k, t, u, y, T).unwrap()
}

/// The three seed-shaped experiments.
pub fn rig_like_set(seed: u64) -> ExperimentSet {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let binary: Vec<f64> = (0..SAMPLES)
        .map(|_| if rng.random::<bool>() { 1.0 } else { -1.0 })
        .collect();
    let normal: Vec<f64> = (0..SAMPLES)
        .map(|_| rng.sample::<f64, _>(StandardNormal).clamp(-4.0, 4.0))
        .collect();
    let step = vec![1.5; SAMPLES];
    ExperimentSet::new(
        T,
        vec![
            experiment("binary", &binary),
            experiment("normal", &normal),
            experiment("step", &step),
        ],
    )
    .unwrap()
}
