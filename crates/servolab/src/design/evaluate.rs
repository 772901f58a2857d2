//! Everything a design is judged by, computed from a model: D(z), the closed-loop poles and the
//! dominant pair, margins, Bode data, the step response and the trajectory run.
//!
//! [`evaluate_design`] is what every design path (analytic, root locus, tuned, read from a file)
//! returns alongside its controller, so the CLI and the HTML report show the same numbers.
//!
//! The **dominant pole** is the closed-loop pole of largest magnitude that is not cancelled by a
//! zero of the loop D(z)G(z) (within 10⁻⁶): a controller zero placed on a plant pole leaves that
//! pole in the closed loop, but r never excites it, so it does not shape the response.
//!
//! ```
//! use servolab::design::evaluate::evaluate_design;
//! use servolab::simulate::LoopOptions;
//! let plant = servolab::brief::g1_zoh(0.04).unwrap();
//! let r = servolab::trajectory::build_trajectory(
//!     &servolab::trajectory::TrajectorySpec::brief(), plant.time_base()).unwrap().position_counts;
//! let e = evaluate_design(&plant, &servolab::brief::default_lead(), &r, &LoopOptions::default()).unwrap();
//! assert!(e.margins.closed_loop_stable && e.rms_error_counts.unwrap() < 100.0);
//! ```

use num_complex::Complex64;
use serde::Serialize;

use crate::controller::{Controller, ParallelGains, SampledController};
use crate::design::targets::damping_and_frequency;
use crate::error::Result;
use crate::feedback::Loop;
use crate::lti::frequency::{FrequencyResponse, default_grid, frequency_response};
use crate::lti::margins::{StabilityMargins, margins};
use crate::lti::time_response::{StepAnalysis, step_analysis};
use crate::lti::{Discrete, TransferFunction};
use crate::simulate::{ClosedLoopRun, LoopOptions, Simulation};

/// A closed-loop pole with its damping ratio and natural frequency.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DominantPole {
    /// The pole (upper half plane for a complex pair).
    pub pole: Complex64,
    /// Damping ratio ζ of s = ln(z)/T.
    pub damping_ratio: f64,
    /// Natural frequency ωn, rad/s.
    pub natural_frequency_rad_s: f64,
}

/// Bode data of the loop and of the closed loop, on the same grid.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BodeData {
    /// L(e^{jωT}) = D G.
    pub open_loop: FrequencyResponse,
    /// T = L/(1 + L).
    pub closed_loop: FrequencyResponse,
}

/// Points of [`BodeData`]'s grid, up to the Nyquist frequency.
pub const BODE_POINTS: usize = 400;

/// The Bode data of the loop `loop_gain` and of its closed loop `closed_loop` = L/(1 + L), on
/// [`default_grid`] of L with [`BODE_POINTS`] points: what [`evaluate_design`] gives for D G, and
/// what any other loop (Part II's, broken at the plant input) is drawn from.
///
/// # Errors
/// Roots of L that cannot be computed; a response that cannot be evaluated.
pub fn bode_data(
    loop_gain: &TransferFunction<Discrete>,
    closed_loop: &TransferFunction<Discrete>,
) -> Result<BodeData> {
    let grid = default_grid(loop_gain, BODE_POINTS)?;
    Ok(BodeData {
        open_loop: frequency_response(loop_gain, &grid)?,
        closed_loop: frequency_response(closed_loop, &grid)?,
    })
}

/// One design, evaluated.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DesignEvaluation {
    /// The controller.
    pub controller: Controller,
    /// D(z).
    pub controller_transfer_function: TransferFunction<Discrete>,
    /// Kp, Ki, Kd (backward Euler; `None` for the lead).
    pub parallel_gains: Option<ParallelGains>,
    /// The loop L = D G.
    pub loop_gain: TransferFunction<Discrete>,
    /// All closed-loop poles.
    pub closed_loop_poles: Vec<Complex64>,
    /// The dominant pole (module doc).
    pub dominant_pole: Option<DominantPole>,
    /// Margins and the closed loop's stability.
    pub margins: StabilityMargins,
    /// Bode data ([`BODE_POINTS`] points up to the Nyquist frequency, [`bode_data`]).
    pub bode: BodeData,
    /// The closed loop's unit-step response.
    pub step: StepAnalysis,
    /// The run on the reference in the brief's loop (with the command limit).
    pub trajectory_run: ClosedLoopRun,
    /// RMS tracking error, counts (`None` if the run diverged).
    pub rms_error_counts: Option<f64>,
    /// Peak unclipped command |v|, volts.
    pub peak_command_v: Option<f64>,
    /// Chatter of the applied command, volts.
    pub chatter_v: Option<f64>,
}

impl DesignEvaluation {
    /// The controller with the time base it was designed on (the model's).
    pub fn sampled_controller(&self) -> SampledController {
        SampledController::on(
            self.controller,
            self.controller_transfer_function.time_base(),
        )
    }
}

/// Evaluates `controller`, run at the plant's sample time, on `plant` (module doc).
///
/// # Errors
/// Non-finite parameters, bad loop options, a plant that is not strictly proper, an empty or
/// non-finite reference.
pub fn evaluate_design(
    plant: &TransferFunction<Discrete>,
    controller: &Controller,
    reference: &[f64],
    options: &LoopOptions,
) -> Result<DesignEvaluation> {
    let t = plant.sample_time_s();
    let d = controller.transfer_function(t)?;
    let the_loop = Loop::of(&d, plant)?;
    let closed = the_loop.closed_loop()?;
    let closed_loop_poles = the_loop.closed_loop_poles()?;
    let loop_gain = the_loop.loop_gain().clone();
    let zeros = loop_gain.zeros()?;
    let dominant_pole = dominant(&closed_loop_poles, &zeros, t);
    let bode = bode_data(&loop_gain, &closed)?;
    let trajectory_run = Simulation::new(plant, controller, options)?.run(reference)?;
    let m = trajectory_run.metrics;
    Ok(DesignEvaluation {
        controller: *controller,
        controller_transfer_function: d,
        parallel_gains: controller.parallel_gains(t)?,
        margins: margins(&loop_gain)?,
        loop_gain,
        closed_loop_poles,
        dominant_pole,
        bode,
        step: step_analysis(&closed, 1.0)?,
        rms_error_counts: m.map(|m| m.rms_error_counts),
        peak_command_v: m.map(|m| m.peak_command_v),
        chatter_v: m.map(|m| m.chatter_v),
        trajectory_run,
    })
}

/// The largest-magnitude pole not within 1e-6 of a loop zero (upper half for a pair).
fn dominant(poles: &[Complex64], zeros: &[Complex64], t: f64) -> Option<DominantPole> {
    poles
        .iter()
        .copied()
        .filter(|p| p.im >= 0.0)
        .filter(|p| zeros.iter().all(|z| (p - z).norm() > 1e-6))
        .max_by(|a, b| a.norm().total_cmp(&b.norm()))
        .map(|pole| {
            let (damping_ratio, natural_frequency_rad_s) = damping_and_frequency(pole, t);
            DominantPole {
                pole,
                damping_ratio,
                natural_frequency_rad_s,
            }
        })
}
