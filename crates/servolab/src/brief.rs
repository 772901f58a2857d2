//! The brief's constants in one place: the sample time, the command limit, the encoder, the
//! reference trajectory, and the nominal model G1 for use before any model has been identified.
//!
//! Every default in servolab that comes from the brief (the CLI's defaults, the loop's and the
//! rig evaluation's options, the tuner's constraints) reads it from here.
//!
//! G1(s) = 6450 / (s (s + 0.4)) counts/V is the servo's textbook shape (current drive into an
//! inertia with viscous friction, then an integrator) with the default rig's numbers
//! (`docs/domain.md`, "Default virtual rig"). It stands in for an identified G(z) in
//! `servolab simulate` with no arguments and in examples. It is a fixed model, not a reading of
//! the virtual rig: identification and design never look at the rig's parameters.

use crate::controller::Controller;
use crate::error::Result;
use crate::lti::discretize::{Discretization, discretize};
use crate::lti::{Continuous, Discrete, TransferFunction};

/// The brief's sample period, seconds (25 Hz).
pub const SAMPLE_TIME_S: f64 = 0.04;
/// The limit on the controller's command, ± volts (10 A through the 2.5 A/V amplifier).
pub const COMMAND_LIMIT_V: f64 = 4.0;
/// Encoder counts per revolution (quadrature).
pub const ENCODER_COUNTS_PER_REV: f64 = 4000.0;
/// Travel from the start beyond which the beam hits its bumpers, ± counts (a project
/// assumption, not the brief's).
pub const TRAVEL_LIMIT_COUNTS: f64 = 1500.0;
/// Where the brief's reference starts, counts.
pub const REFERENCE_START_COUNTS: f64 = 0.0;
/// The brief's reference, segment by segment: (target counts of a cubic move, or `None` for a
/// hold; duration seconds).
pub const REFERENCE_MOVES: [(Option<f64>, f64); 4] = [
    (Some(1000.0), 1.0),
    (Some(-1000.0), 2.0),
    (Some(0.0), 1.0),
    (None, 1.0),
];

/// Gain of G1, counts/(V·s²).
pub const G1_GAIN: f64 = 6450.0;
/// Viscous pole of G1, 1/s (B/J of the default rig).
pub const G1_POLE_RAD_S: f64 = 0.4;

/// The brief's time base, T = [`SAMPLE_TIME_S`].
pub fn time_base() -> Discrete {
    Discrete::new(SAMPLE_TIME_S).expect("the brief's sample time is valid")
}

/// G1(s) = 6450 / (s (s + 0.4)).
///
/// ```
/// let g1 = servolab::brief::g1();
/// assert_eq!(g1.denominator().descending(), vec![1.0, 0.4, 0.0]);
/// ```
pub fn g1() -> TransferFunction<Continuous> {
    TransferFunction::continuous(&[G1_GAIN], &[1.0, G1_POLE_RAD_S, 0.0])
        .expect("G1 is a valid proper transfer function")
}

/// The ZOH model of G1 at `sample_time_s`.
///
/// # Errors
/// An invalid sample time.
pub fn g1_zoh(sample_time_s: f64) -> Result<TransferFunction<Discrete>> {
    discretize(&g1(), sample_time_s, Discretization::ZeroOrderHold)
}

/// A sensible, robust lead for ZOH(G1) at 25 Hz: zero at z = 0.94, pole at z = 0.3, K = 0.038.
/// On the brief's trajectory it gives about 61 counts RMS with a peak command near 1 V, a 45°
/// phase margin and an 11 dB gain margin (chosen on a grid over the margin-constrained designs);
/// the tuned designs of `servolab design --tune` do better.
pub fn default_lead() -> Controller {
    Controller::Lead {
        a: -0.3,
        b: -0.94,
        k: 0.038,
    }
}
