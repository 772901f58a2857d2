//! The seed's three identification experiments, run on the virtual rig.
//!
//! Each experiment starts from rest and records, for k = 0 … 500 at the rig's sample period,
//! the command u(k) in volts (as the experiment program sent it, before the D/A) and the encoder
//! reading y(k) in counts taken at kT, before u(k) is applied:
//!
//! | name | input ([`ExperimentDesign::default`]) |
//! | --- | --- |
//! | `binary` | each sample independently 0.5 V or 3.5 V with probability ½ |
//! | `normal` | 2.0 V + 0.6 V·N(0, 1), clipped to [0.5, 3.5] V (±2.5σ: about 1 % of samples clip) |
//! | `step` | 1.5 V from k = 0 on (the brief's 1.5 V step, not a unit step) |
//!
//! **Why these levels.** The brief's inputs "were scaled and biased to use as much range as
//! possible of the quantization". The random inputs span 3 V of the 12-bit D/A's ±5 V (1229
//! codes) and stay inside the controller's ±4 V. They are biased so the command never falls
//! below 0.5 V: that is 2.5 times the breakaway command Ts/(Kt·Ka) ≈ 0.20 V, and still 1.7
//! times it with every parameter varied by 50 % against it. The torque therefore always exceeds
//! the Coulomb friction: the shaft never stops or reverses, the friction is a constant torque
//! and the data are those of the linear model plus a constant offset (−Tc/(Kt·Ka) ≈ −0.15 V at
//! the input), which is what an identification from such data must cope with.
//! (The beam turns continuously during these runs: the bumpers matter only in the evaluation.)
//!
//! **Other experiment kinds** ([`ExperimentKind`]), each writing the same three experiments
//! (same names, same 13 MAT variables) and recording the travel it used in the sidecar:
//!
//! - [`ExperimentKind::ZeroMean`]: `binary` is a zero-mean ±1 V random binary sequence and
//!   `normal` 0.5 V·N(0, 1) clipped to ±1.5 V, each around a slow bias 0.6 V·sin(2π t / 10 s),
//!   so the velocity reverses (a few times per record) and friction acts as −Fc·sgn(ω) with
//!   sticking near rest; `step` stays the brief's 1.5 V step (the velocity gain's check);
//! - [`ExperimentKind::ClosedLoop`]: a low-gain PD ([`hold_controller`]),
//!   u(k) = Kp e(k) + Kd (e(k) − e(k−1)), e = r − y, Kp = [`HOLD_PD_GAIN_V_PER_COUNT`],
//!   Kd = [`HOLD_PD_DERIVATIVE_V_PER_COUNT`], with a test signal added to its command: for
//!   `binary` and `normal` the zero-mean sequences above (without the bias) times
//!   [`CLOSED_LOOP_TEST_SCALE`], while the PD makes the beam follow a reference of straight legs
//!   between ±1000 counts at four speeds ([`sweep_reference`]); for `step` a 1.5 V step with the
//!   beam held at r = 0. u(k) is the whole command sent (PD plus test signal), clipped to ±4 V.
//!   **Why the reference**: held at 0, the beam's velocity reverses and the shaft sticks all
//!   the time, and a model whose friction is a Coulomb term (no stiction) reads the sticking as
//!   viscous damping (measured on the default rig, seed 0: p +205 %, K +1.3 %; with the dry
//!   friction off, −0.6 % and +0.01 %). Along the legs the velocity keeps its sign and the
//!   friction is a known square wave that reverses at the legs' ends. The PD's stiffness keeps
//!   the beam inside its bumpers (±1500 counts). `servolab identify --feedback pd:b=…,K=…` (the
//!   line `lab experiment` prints, [`closed_loop_feedback`]) fits these data by the **indirect
//!   method**: the external signal recovered from u, y and the known PD (the test signal plus
//!   D(z) applied to the reference) drives each model inside the loop. Treated as open-loop data
//!   (the direct method) they identify badly: an integrating plant simulated open loop over a
//!   record the feedback keeps near 0 drifts with the smallest gain error.
//!
//! **The friction's entry** (measured, recommended model, default rig seed 0): while the
//! models' friction term entered the difference equation on its own (c·w(k), through 1/A(z)),
//! the closed-loop data read p −0.4 % but K +2.5 % (−0.2 % with the beam mode off, −0.02 % with
//! the dry friction off): on the rig the friction torque acts where the input does and reaches
//! the encoder through the mode, B(z)/A(z)·(u − Fc·sgn ω), and at each reversal the mode rang.
//! Output error now puts it there ([`mod@crate::identify::input_friction`]): the closed-loop
//! data read K −0.15 %, p −0.8 % (`vary = 0.2`, seeds 1–10: K within +0.6 %), but the zero-mean
//! experiment K −1.1 % (seed 0; +3.1 % at seed 2 of `vary = 0.2`): the Coulomb sign was taken
//! from the model's simulated angle, which rings with the mode, while the rig's friction follows
//! the motor's velocity. With the fits' sign from the measured velocity averaged over one mode
//! period, the zero-mean experiment reads K −0.2 % (seeds 1–10: −0.8 … +2.2 %) and the
//! closed-loop one −0.8 %, p −1.7 % (seeds 1–10: −1.3 … +0.2 %).
//!
//! **Randomness** is ChaCha8 seeded with the seed on stream 0 ([`SIGNAL_STREAM`]): the binary
//! sequence is drawn first, then the normal one (`rand_distr::StandardNormal`). Parameter
//! variation uses stream 1 of the same seed ([`crate::lab::rig::VARIATION_STREAM`]), so the
//! signals do not depend on `--vary`. Same seed, same numbers, on every run.
//!
//! **The sidecar.** The parameters of the rig that produced the data go to a JSON file beside
//! the data ([`ExperimentSidecar`], `data.rig.json` for `data.mat`), never into the data file:
//! the data file is what a student gets; the sidecar is the instructor's key.
//!
//! ```
//! use servolab::lab::experiment::{run_experiments, ExperimentDesign};
//! use servolab::lab::rig::RigParameters;
//! let set = run_experiments(&RigParameters::default(), &ExperimentDesign::default(), 1).unwrap();
//! let step = set.require("step").unwrap();
//! assert_eq!(step.len(), 501);
//! assert!(step.output_counts()[500] > 1e5); // the motor spins up under 1.5 V
//! ```

use std::path::{Path, PathBuf};

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

use crate::controller::Controller;
use crate::data::{Experiment, ExperimentSet, MIN_SAMPLES};
use crate::error::{Error, Result};
use crate::identify::Feedback;
use crate::lab::dynamics::{Rig, simulate_open_loop};
use crate::lab::rig::RigParameters;

/// The ChaCha stream the experiment signals are drawn from.
pub const SIGNAL_STREAM: u64 = 0;

/// The `format` value of a sidecar file.
pub const SIDECAR_FORMAT: &str = "servolab-rig-experiment";
/// The sidecar version this build writes.
pub const SIDECAR_VERSION: u32 = 1;

/// Which identification experiments to run on the rig (module doc).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum ExperimentKind {
    /// The brief's biased signals (one-way rotation).
    #[default]
    Brief,
    /// Zero-mean signals around a slow bias: the velocity reverses.
    ZeroMean,
    /// A low-gain PD holds the beam; the test signals are added to its command.
    ClosedLoop,
}

/// Proportional gain of the closed-loop experiment's holding PD, V per count.
pub const HOLD_PD_GAIN_V_PER_COUNT: f64 = 0.002;
/// Derivative gain of the holding PD, V per count of change per sample (ζ ≈ 0.6 on G1).
pub const HOLD_PD_DERIVATIVE_V_PER_COUNT: f64 = 0.015;
/// The closed-loop experiment adds the zero-mean test signals times this. Small enough that
/// the velocity they add (about 220 counts/s RMS through the held loop, from its closed-loop
/// transfer function) seldom reverses the reference's legs; measured on the default rig, seed
/// 0: at 0.3, 0.5, 0.8 and 1.0 the recommended model's K read +2.1, +2.5, +2.7 and +2.9 % and
/// its p +4.5, −0.4, −4.5 and −5.7 %; at 1.5 and held at 0 (no reference) p read +205 %.
pub const CLOSED_LOOP_TEST_SCALE: f64 = 0.5;
/// Amplitude of the zero-mean random binary sequence, V.
pub const ZERO_MEAN_BINARY_V: f64 = 1.0;
/// Standard deviation of the zero-mean normal sequence, V (clipped at ±3σ).
pub const ZERO_MEAN_NORMAL_STD_V: f64 = 0.5;
/// Amplitude of the slow bias of the zero-mean kind, V.
pub const SLOW_BIAS_V: f64 = 0.6;
/// Period of the slow bias, s.
pub const SLOW_BIAS_PERIOD_S: f64 = 10.0;
/// The command limit of the closed-loop experiment, ± V (the brief's).
pub const CLOSED_LOOP_COMMAND_LIMIT_V: f64 = 4.0;

/// The zero-mean test signals (binary, normal) for `seed`, without bias, V.
fn zero_mean_signals(samples: usize, seed: u64) -> (Vec<f64>, Vec<f64>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(SIGNAL_STREAM);
    let binary = (0..samples)
        .map(|_| {
            if rng.random_bool(0.5) {
                ZERO_MEAN_BINARY_V
            } else {
                -ZERO_MEAN_BINARY_V
            }
        })
        .collect();
    let limit = 3.0 * ZERO_MEAN_NORMAL_STD_V;
    let normal = (0..samples)
        .map(|_| {
            let z: f64 = rng.sample(StandardNormal);
            (ZERO_MEAN_NORMAL_STD_V * z).clamp(-limit, limit)
        })
        .collect();
    (binary, normal)
}

/// The closed-loop experiment's holding PD, u = Kp e(k) + Kd (e(k) − e(k−1)), in the PD form of
/// `docs/domain.md`: D(z) = K (z + b)/z with K = Kp + Kd, b = −Kd/K.
///
/// ```
/// use servolab::lab::experiment::hold_controller;
/// let d = hold_controller().difference_equation();
/// assert!((d.b[0] - 0.017).abs() < 1e-15 && (d.b[1] + 0.015).abs() < 1e-15);
/// ```
pub fn hold_controller() -> Controller {
    let k = HOLD_PD_GAIN_V_PER_COUNT + HOLD_PD_DERIVATIVE_V_PER_COUNT;
    Controller::Pd {
        b: -HOLD_PD_DERIVATIVE_V_PER_COUNT / k,
        k,
    }
}

/// How `servolab identify` must treat the data of the closed-loop experiment: the holding PD
/// ([`hold_controller`]) and the command limit, known (the indirect method).
pub fn closed_loop_feedback() -> Feedback {
    Feedback::KnownController {
        controller: hold_controller(),
        command_limit_v: CLOSED_LOOP_COMMAND_LIMIT_V,
    }
}

/// The reference of the closed-loop experiment's `binary` and `normal` runs, counts: straight
/// legs from 0 to +[`SWEEP_REFERENCE_COUNTS`], then between ± that, at the speeds of
/// [`SWEEP_SPEEDS_COUNTS_PER_S`] in turn (module doc).
///
/// ```
/// use servolab::lab::experiment::sweep_reference;
/// let r = sweep_reference(501, 0.04);
/// assert_eq!((r[0], r[25], r[50]), (0.0, 1000.0, -1000.0)); // 1000 counts/s, then 2000
/// assert!(r.iter().all(|r| r.abs() <= 1000.0));
/// ```
pub fn sweep_reference(samples: usize, sample_time_s: f64) -> Vec<f64> {
    let mut out = Vec::with_capacity(samples);
    let speeds = SWEEP_SPEEDS_COUNTS_PER_S;
    let (mut r, mut target, mut leg) = (0.0_f64, SWEEP_REFERENCE_COUNTS, 0);
    for _ in 0..samples {
        out.push(r);
        let step = speeds[leg % speeds.len()] * sample_time_s;
        if (target - r).abs() <= step {
            r = target;
            target = -target;
            leg += 1;
        } else {
            r += step * (target - r).signum();
        }
    }
    out
}

/// Amplitude of the closed-loop experiment's reference legs, counts (the beam's response to
/// the test signal and the tracking lag add up to about 320 counts more: at most 1317 counts
/// on the default rig and rigs varied by 20 %, seeds 1–10).
pub const SWEEP_REFERENCE_COUNTS: f64 = 1000.0;
/// Speeds of the reference legs in turn, counts/s: four speeds, so the steady command
/// p·v/K + Fc·sgn(v) of each leg separates the viscous pole p from the Coulomb level Fc.
pub const SWEEP_SPEEDS_COUNTS_PER_S: [f64; 4] = [1000.0, 2000.0, 600.0, 1400.0];

/// The beam made to follow `reference` by the PD of the module doc, e = r − y, with `test_v`
/// added to its command: the commands sent and the encoder readings.
fn run_closed_loop(
    rig: &RigParameters,
    reference: &[f64],
    test_v: &[f64],
) -> Result<(Vec<f64>, Vec<f64>)> {
    let mut plant = Rig::new(rig)?;
    let pd = hold_controller().difference_equation();
    let mut previous_error = 0.0;
    let mut u = Vec::with_capacity(test_v.len());
    let mut y = Vec::with_capacity(test_v.len());
    for (&s, &r) in test_v.iter().zip(reference) {
        let counts = plant.encoder_counts();
        let error = r - counts;
        let command = (pd.b[0] * error + pd.b[1] * previous_error + s)
            .clamp(-CLOSED_LOOP_COMMAND_LIMIT_V, CLOSED_LOOP_COMMAND_LIMIT_V);
        previous_error = error;
        plant.advance(command)?;
        u.push(command);
        y.push(counts);
    }
    Ok((u, y))
}

/// The three experiments of `kind` (the brief's with `design`) on `rig` with `seed`.
pub fn run_experiments_of(
    kind: ExperimentKind,
    rig: &RigParameters,
    design: &ExperimentDesign,
    seed: u64,
) -> Result<ExperimentSet> {
    if kind == ExperimentKind::Brief {
        return run_experiments(rig, design, seed);
    }
    design.validate()?;
    let n = design.samples;
    let t = rig.timing.sample_time_s;
    let (binary, normal) = zero_mean_signals(n, seed);
    let step = vec![design.step_v; n];
    let k: Vec<f64> = (0..n).map(|k| k as f64).collect();
    let time: Vec<f64> = k.iter().map(|k| k * t).collect();
    let bias: Vec<f64> = time
        .iter()
        .map(|t| SLOW_BIAS_V * (2.0 * std::f64::consts::PI * t / SLOW_BIAS_PERIOD_S).sin())
        .collect();
    let mut experiments = Vec::with_capacity(3);
    for (name, signal) in [("binary", binary), ("normal", normal), ("step", step)] {
        let (input, output) = match kind {
            ExperimentKind::ClosedLoop => {
                let scale = if name == "step" {
                    1.0
                } else {
                    CLOSED_LOOP_TEST_SCALE
                };
                let test: Vec<f64> = signal.iter().map(|s| scale * s).collect();
                let reference = if name == "step" {
                    vec![0.0; n]
                } else {
                    sweep_reference(n, t)
                };
                run_closed_loop(rig, &reference, &test)?
            }
            _ if name == "step" => {
                let y = simulate_open_loop(rig, &signal)?;
                (signal, y)
            }
            _ => {
                let u: Vec<f64> = signal.iter().zip(&bias).map(|(s, b)| s + b).collect();
                let y = simulate_open_loop(rig, &u)?;
                (u, y)
            }
        };
        experiments.push(Experiment::new(
            name,
            k.clone(),
            time.clone(),
            input,
            output,
            t,
        )?);
    }
    ExperimentSet::new(t, experiments)
}

/// The largest |y| of each experiment of `set`, counts: the travel it used.
pub fn travel_counts(set: &ExperimentSet) -> Vec<ExperimentTravel> {
    set.experiments()
        .iter()
        .map(|e| ExperimentTravel {
            experiment: e.name().to_string(),
            max_abs_counts: e.output_counts().iter().fold(0.0, |m, y| m.max(y.abs())),
        })
        .collect()
}

/// The travel an experiment used.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExperimentTravel {
    /// The experiment.
    pub experiment: String,
    /// The largest |y| from the start, counts.
    pub max_abs_counts: f64,
}

/// The inputs of the three experiments.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExperimentDesign {
    /// Samples per experiment (501: k = 0 … 500).
    pub samples: usize,
    /// Low level of the random binary input, volts.
    pub binary_low_v: f64,
    /// High level of the random binary input, volts.
    pub binary_high_v: f64,
    /// Mean of the random normal input, volts.
    pub normal_mean_v: f64,
    /// Standard deviation of the random normal input, volts.
    pub normal_std_v: f64,
    /// The random normal input is clipped to [min, max], volts.
    pub normal_min_v: f64,
    /// Upper clip of the random normal input, volts.
    pub normal_max_v: f64,
    /// Step amplitude, volts.
    pub step_v: f64,
}

impl Default for ExperimentDesign {
    fn default() -> Self {
        ExperimentDesign {
            samples: 501,
            binary_low_v: 0.5,
            binary_high_v: 3.5,
            normal_mean_v: 2.0,
            normal_std_v: 0.6,
            normal_min_v: 0.5,
            normal_max_v: 3.5,
            step_v: 1.5,
        }
    }
}

impl ExperimentDesign {
    fn validate(&self) -> Result<()> {
        if self.samples < MIN_SAMPLES {
            return Err(Error::OutOfRange {
                name: "experiment samples".into(),
                value: self.samples as f64,
                expected: format!("at least {MIN_SAMPLES}"),
            });
        }
        let values = [
            self.binary_low_v,
            self.binary_high_v,
            self.normal_mean_v,
            self.normal_std_v,
            self.normal_min_v,
            self.normal_max_v,
            self.step_v,
        ];
        Error::check_finite("experiment design", &values)?;
        if self.normal_std_v < 0.0 || self.normal_min_v > self.normal_max_v {
            return Err(Error::OutOfRange {
                name: "normal input".into(),
                value: self.normal_std_v,
                expected: "a standard deviation of zero or above and min ≤ max".into(),
            });
        }
        Ok(())
    }
}

/// The three input sequences, volts.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ExperimentInputs {
    /// Random binary input.
    pub binary_v: Vec<f64>,
    /// Random normal input.
    pub normal_v: Vec<f64>,
    /// Step input.
    pub step_v: Vec<f64>,
}

/// The inputs of `design` for `seed` (module doc).
pub fn generate_inputs(design: &ExperimentDesign, seed: u64) -> Result<ExperimentInputs> {
    design.validate()?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(SIGNAL_STREAM);
    let n = design.samples;
    let binary_v = (0..n)
        .map(|_| {
            if rng.random_bool(0.5) {
                design.binary_high_v
            } else {
                design.binary_low_v
            }
        })
        .collect();
    let normal_v = (0..n)
        .map(|_| {
            let z: f64 = rng.sample(StandardNormal);
            (design.normal_mean_v + design.normal_std_v * z)
                .clamp(design.normal_min_v, design.normal_max_v)
        })
        .collect();
    Ok(ExperimentInputs {
        binary_v,
        normal_v,
        step_v: vec![design.step_v; n],
    })
}

/// Runs the three experiments of `design` with `seed` on the rig `rig`: a set with the
/// experiments `binary`, `normal` and `step`.
pub fn run_experiments(
    rig: &RigParameters,
    design: &ExperimentDesign,
    seed: u64,
) -> Result<ExperimentSet> {
    let inputs = generate_inputs(design, seed)?;
    let t = rig.timing.sample_time_s;
    let k: Vec<f64> = (0..design.samples).map(|k| k as f64).collect();
    let time: Vec<f64> = k.iter().map(|k| k * t).collect();
    let mut experiments = Vec::with_capacity(3);
    for (name, input) in [
        ("binary", inputs.binary_v),
        ("normal", inputs.normal_v),
        ("step", inputs.step_v),
    ] {
        let output = simulate_open_loop(rig, &input)?;
        experiments.push(Experiment::new(
            name,
            k.clone(),
            time.clone(),
            input,
            output,
            t,
        )?);
    }
    ExperimentSet::new(t, experiments)
}

/// What produced a data set: written beside it, never into it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExperimentSidecar {
    /// Always [`SIDECAR_FORMAT`].
    pub format: String,
    /// Always [`SIDECAR_VERSION`].
    pub version: u32,
    /// The program that wrote it.
    pub generator: String,
    /// The seed of the signals and of the variation.
    pub seed: u64,
    /// The variation fraction F (0: the given rig).
    pub variation_fraction: f64,
    /// The inputs' design.
    pub design: ExperimentDesign,
    /// The rig the experiments ran on (after variation).
    pub rig: RigParameters,
    /// Which experiments were run.
    #[serde(default)]
    pub kind: ExperimentKind,
    /// The travel each experiment used.
    #[serde(default)]
    pub travel: Vec<ExperimentTravel>,
}

impl ExperimentSidecar {
    /// Pretty JSON with a final newline; the same record gives the same bytes.
    pub fn to_json(&self) -> String {
        let mut text =
            serde_json::to_string_pretty(self).expect("a sidecar always serializes to JSON");
        text.push('\n');
        text
    }

    /// Parses a sidecar, refusing other files.
    pub fn from_json(text: &str) -> Result<Self> {
        let sidecar: ExperimentSidecar =
            serde_json::from_str(text).map_err(|e| Error::MalformedFile {
                kind: "experiment sidecar (JSON)".into(),
                reason: e.to_string(),
            })?;
        if sidecar.format != SIDECAR_FORMAT {
            return Err(Error::WrongFileKind {
                expected: SIDECAR_FORMAT.into(),
                found: sidecar.format,
            });
        }
        sidecar.rig.validate()?;
        Ok(sidecar)
    }
}

/// A data set and the record of what produced it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LabExperiments {
    /// The three experiments.
    pub set: ExperimentSet,
    /// Seed, variation and the rig used.
    pub sidecar: ExperimentSidecar,
}

/// Varies `base` by up to ±`variation_fraction` with `seed` ([`RigParameters::vary`]) and runs
/// the default experiments on the result with the same seed.
///
/// ```
/// use servolab::lab::experiment::run_lab_experiments;
/// use servolab::lab::rig::RigParameters;
/// let nominal = RigParameters::default();
/// let a = run_lab_experiments(&nominal, 5, 0.0).unwrap();
/// assert_eq!(a.sidecar.rig, nominal);
/// assert_eq!(a.sidecar.to_json(), run_lab_experiments(&nominal, 5, 0.0).unwrap().sidecar.to_json());
/// ```
pub fn run_lab_experiments(
    base: &RigParameters,
    seed: u64,
    variation_fraction: f64,
) -> Result<LabExperiments> {
    run_lab_experiments_of(ExperimentKind::Brief, base, seed, variation_fraction)
}

/// [`run_lab_experiments`] for any [`ExperimentKind`].
pub fn run_lab_experiments_of(
    kind: ExperimentKind,
    base: &RigParameters,
    seed: u64,
    variation_fraction: f64,
) -> Result<LabExperiments> {
    let rig = base.vary(variation_fraction, seed)?;
    let design = ExperimentDesign::default();
    let set = run_experiments_of(kind, &rig, &design, seed)?;
    let travel = travel_counts(&set);
    Ok(LabExperiments {
        set,
        sidecar: ExperimentSidecar {
            format: SIDECAR_FORMAT.into(),
            version: SIDECAR_VERSION,
            generator: format!("servolab {}", env!("CARGO_PKG_VERSION")),
            seed,
            variation_fraction,
            design,
            rig,
            kind,
            travel,
        },
    })
}

/// The sidecar's path for a data file: `data.mat` → `data.rig.json`.
///
/// ```
/// use std::path::Path;
/// use servolab::lab::experiment::sidecar_path;
/// assert_eq!(sidecar_path(Path::new("out/data.mat")), Path::new("out/data.rig.json"));
/// ```
pub fn sidecar_path(data_path: &Path) -> PathBuf {
    data_path.with_extension("rig.json")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inputs_follow_the_design() {
        let d = ExperimentDesign::default();
        let u = generate_inputs(&d, 11).unwrap();
        assert!(u.binary_v.iter().all(|&v| v == 0.5 || v == 3.5));
        let highs = u.binary_v.iter().filter(|&&v| v == 3.5).count();
        // Binomial(501, ½): mean 250.5, σ ≈ 11.2; ±5σ.
        assert!((194..=307).contains(&highs), "{highs}");
        let mean = u.normal_v.iter().sum::<f64>() / 501.0;
        // σ/√501 ≈ 0.027 V; ±5σ.
        assert!((mean - 2.0).abs() < 0.14, "{mean}");
        assert!(u.normal_v.iter().all(|&v| (0.5..=3.5).contains(&v)));
        assert!(u.step_v.iter().all(|&v| v == 1.5));
        assert_ne!(u, generate_inputs(&d, 12).unwrap());
    }

    #[test]
    fn bad_designs_are_rejected() {
        let d = ExperimentDesign {
            samples: 3,
            ..ExperimentDesign::default()
        };
        assert!(generate_inputs(&d, 0).is_err());
        let d = ExperimentDesign {
            normal_std_v: f64::NAN,
            ..ExperimentDesign::default()
        };
        assert!(generate_inputs(&d, 0).is_err());
    }

    #[test]
    fn sidecar_round_trips_and_refuses_other_files() {
        let lab = run_lab_experiments(&RigParameters::default(), 2, 0.1).unwrap();
        let text = lab.sidecar.to_json();
        assert_eq!(ExperimentSidecar::from_json(&text).unwrap(), lab.sidecar);
        let other = text.replace(SIDECAR_FORMAT, "servolab-model");
        assert!(matches!(
            ExperimentSidecar::from_json(&other),
            Err(Error::WrongFileKind { .. })
        ));
    }
}
