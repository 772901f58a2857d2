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

/// The phase margin the lab's specification asks of a submitted design, degrees. The tuners'
/// default limit is lower ([`crate::design::tune::Constraints`], 30°): tuned for 40° on the
/// default rig the designs measure worse (`servolab run` with `[design.constraints]
/// min_phase_margin_deg = 40`: the best submitted design about 54 counts on the rig against 41),
/// so a design that meets the tuners' limit but not this one is flagged, not refused.
pub const SPEC_MIN_PHASE_MARGIN_DEG: f64 = 40.0;

/// Spearman's rank correlation of paired samples (ties take their mean rank): +1 when `y`
/// rises with `x` in rank, −1 when it falls; `None` for fewer than three pairs or a sample
/// whose ranks are all equal.
///
/// ```
/// use servolab::design::verdict::rank_correlation;
/// assert_eq!(rank_correlation(&[1.0, 2.0, 3.0], &[10.0, 20.0, 90.0]), Some(1.0));
/// assert_eq!(rank_correlation(&[1.0, 2.0, 3.0], &[5.0, 4.0, -1.0]), Some(-1.0));
/// assert_eq!(rank_correlation(&[1.0, 1.0, 1.0], &[5.0, 4.0, -1.0]), None);
/// ```
pub fn rank_correlation(x: &[f64], y: &[f64]) -> Option<f64> {
    if x.len() != y.len() || x.len() < 3 {
        return None;
    }
    let (rx, ry) = (ranks(x), ranks(y));
    let mean = (x.len() as f64 + 1.0) / 2.0;
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for (a, b) in rx.iter().zip(&ry) {
        sxy += (a - mean) * (b - mean);
        sxx += (a - mean) * (a - mean);
        syy += (b - mean) * (b - mean);
    }
    (sxx > 0.0 && syy > 0.0).then(|| sxy / (sxx * syy).sqrt())
}

/// 1-based ranks, ties sharing their mean rank.
fn ranks(v: &[f64]) -> Vec<f64> {
    let mut order: Vec<usize> = (0..v.len()).collect();
    order.sort_by(|&a, &b| v[a].total_cmp(&v[b]));
    let mut out = vec![0.0; v.len()];
    let mut i = 0;
    while i < order.len() {
        let mut j = i;
        while j + 1 < order.len() && v[order[j + 1]] == v[order[i]] {
            j += 1;
        }
        let rank = (i + j) as f64 / 2.0 + 1.0;
        for &k in &order[i..=j] {
            out[k] = rank;
        }
        i = j + 1;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Against scipy 1.17.1: `scipy.stats.rankdata` gives the mean ranks below and
    /// `scipy.stats.spearmanr(x, y).statistic` = 0.19885368120992467 (to 1e-12).
    #[test]
    fn rank_correlation_with_ties_is_pearson_of_mean_ranks() {
        let x = [3.0, 1.0, 4.0, 1.0, 5.0, 9.0, 2.0, 6.0];
        let y = [2.0, 7.0, 1.0, 8.0, 2.0, 8.0, 1.0, 8.0];
        assert_eq!(ranks(&x), vec![4.0, 1.5, 5.0, 1.5, 6.0, 8.0, 3.0, 7.0]);
        assert_eq!(ranks(&y), vec![3.5, 5.0, 1.5, 7.0, 3.5, 7.0, 1.5, 7.0]);
        let rho = rank_correlation(&x, &y).unwrap();
        assert!((rho - 0.19885368120992467).abs() < 1e-12, "{rho}");
    }
}
