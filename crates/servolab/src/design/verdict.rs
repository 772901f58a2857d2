//! Verdicts on a design's run, shared by the pipeline, `grade` and the report: whether the beam
//! moved at all, and the error left over the final hold.
//!
//! A controller whose command stays below the friction's breakaway level never moves the beam:
//! the error is then the reference itself, and the RMS error equals the reference's own RMS
//! (583.21 counts for the brief's reference). [`beam_never_moves`] says so when the RMS error is
//! within [`NEVER_MOVES_TOLERANCE`] of it.

use crate::simulate::{LoopMetrics, LoopSamples};

/// Relative distance from the reference's RMS within which a run counts as never moving.
pub const NEVER_MOVES_TOLERANCE: f64 = 0.01;

/// The RMS of the reference itself, sqrt(Σ r(k)² / N), counts: the RMS error of a loop whose
/// output never leaves zero.
///
/// ```
/// use servolab::design::verdict::reference_rms_counts;
/// assert_eq!(reference_rms_counts(&[3.0, -4.0]), (12.5f64).sqrt());
/// ```
pub fn reference_rms_counts(reference: &[f64]) -> f64 {
    if reference.is_empty() {
        return 0.0;
    }
    (reference.iter().map(|r| r * r).sum::<f64>() / reference.len() as f64).sqrt()
}

/// Whether a run's RMS error is within [`NEVER_MOVES_TOLERANCE`] of the reference's own RMS.
///
/// ```
/// use servolab::design::verdict::beam_never_moves;
/// use servolab::simulate::LoopMetrics;
/// let r = [0.0, 100.0, 100.0];
/// let still = LoopMetrics::from_signals(&r, &[0.01; 3], &[0.01; 3], 4.0);
/// assert!(beam_never_moves(&still, &r));
/// let moving = LoopMetrics::from_signals(&[0.0, 10.0, 1.0], &[1.0; 3], &[1.0; 3], 4.0);
/// assert!(!beam_never_moves(&moving, &r));
/// ```
pub fn beam_never_moves(metrics: &LoopMetrics, reference: &[f64]) -> bool {
    rms_is_the_reference(metrics.rms_error_counts, reference_rms_counts(reference))
}

/// Whether an RMS error is within [`NEVER_MOVES_TOLERANCE`] of the reference's own RMS
/// `reference_rms_counts` (positive): the test of [`beam_never_moves`].
///
/// ```
/// use servolab::design::verdict::rms_is_the_reference;
/// assert!(rms_is_the_reference(583.21, 583.21) && rms_is_the_reference(580.0, 583.21));
/// assert!(!rms_is_the_reference(570.0, 583.21) && !rms_is_the_reference(0.0, 0.0));
/// ```
pub fn rms_is_the_reference(rms_error_counts: f64, reference_rms_counts: f64) -> bool {
    let own = reference_rms_counts;
    own > 0.0 && (rms_error_counts - own).abs() <= NEVER_MOVES_TOLERANCE * own
}

/// The mean |e| over the last `hold_s` seconds of a run (the final hold of the brief's
/// reference is 1 s), counts; `None` for a run shorter than that or without times.
///
/// ```
/// use servolab::design::verdict::hold_error_counts;
/// use servolab::simulate::LoopSamples;
/// let s = LoopSamples {
///     time_s: vec![0.0, 0.5, 1.0, 1.5, 2.0],
///     error_counts: vec![9.0, 9.0, -2.0, 4.0, -6.0],
///     ..LoopSamples::default()
/// };
/// assert_eq!(hold_error_counts(&s, 1.0), Some(4.0)); // (2 + 4 + 6) / 3: t ≥ 2.0 − 1.0
/// ```
pub fn hold_error_counts(samples: &LoopSamples, hold_s: f64) -> Option<f64> {
    let end = *samples.time_s.last()?;
    if end < hold_s {
        return None;
    }
    let start = end - hold_s - 1e-9;
    let held: Vec<f64> = samples
        .time_s
        .iter()
        .zip(&samples.error_counts)
        .filter(|(t, _)| **t >= start)
        .map(|(_, e)| e.abs())
        .collect();
    Some(held.iter().sum::<f64>() / held.len() as f64)
}
