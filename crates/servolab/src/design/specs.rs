//! The specifications a design is held to, checked in one place for every command that shows a
//! design's figures (`design`, `simulate`, `lab evaluate`, `grade`) and for the pipeline.
//!
//! Each specification compares one figure with one limit, and the limits are the pipeline's:
//! the margins, Ms, chatter and peak |v| are the tuners' [`Constraints`] (the `[design]`
//! configuration's, whose defaults follow the brief: [`crate::brief::COMMAND_LIMIT_V`]), except
//! that PM is held to at least the lab's 40° ([`super::verdict::SPEC_MIN_PHASE_MARGIN_DEG`])
//! where the tuners allow 30°, so a tuned design between the two is flagged; the
//! saturation limit is [`MAX_SATURATED_FRACTION`], the beam must stay off the bumpers, and a
//! beam that never moves is the RMS error within
//! [`NEVER_MOVES_TOLERANCE`](super::verdict::NEVER_MOVES_TOLERANCE) of the reference's own RMS
//! ([`super::verdict`]).
//!
//! This is the one check: the CLI's commands, the pipeline (`summary.json`'s `missed_specs`)
//! and the report all call [`missed_specs`]. A command passes the figures it has
//! ([`SpecFigures`], `None` for one it has not got: `lab evaluate` has no model, so no margins;
//! [`SpecFigures::of_design`] for a design evaluated on a model and perhaps on a rig) and gets
//! back every [`MissedSpec`], with the figure and the limit, in the fixed order of [`Spec`].
//!
//! ```
//! use servolab::design::specs::{Spec, SpecFigures, SpecLimits, missed_specs};
//! let figures = SpecFigures {
//!     phase_margin_deg: Some(25.0),
//!     peak_command_v: Some(1.2),
//!     ..SpecFigures::default()
//! };
//! let missed = missed_specs(&figures, &SpecLimits::default());
//! assert_eq!(missed.len(), 1);
//! assert_eq!((missed[0].spec, missed[0].value, missed[0].limit), (Spec::PhaseMargin, 25.0, 40.0));
//! ```

use serde::Serialize;

use super::evaluate::DesignEvaluation;
use super::tune::{Constraints, Score};
use super::verdict::{reference_rms_counts, rms_is_the_reference};
use crate::simulate::LoopMetrics;

/// Largest share of samples whose command may exceed the limit (5 %).
pub const MAX_SATURATED_FRACTION: f64 = 0.05;

/// One specification.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Spec {
    /// The linear closed loop is stable (value 1 stable, 0 not; limit 1).
    Stability,
    /// |gain margin| ≥ the minimum, dB.
    GainMargin,
    /// Phase margin ≥ the minimum, degrees.
    PhaseMargin,
    /// Sensitivity peak Ms = max |1/(1 + L)| ≤ the maximum.
    SensitivityPeak,
    /// Chatter of the applied command ≤ the maximum, volts.
    Chatter,
    /// Share of samples whose command exceeds the limit ≤ [`MAX_SATURATED_FRACTION`].
    Saturation,
    /// Peak unclipped command |v| ≤ the maximum, volts.
    PeakCommand,
    /// The beam stays within its travel, off the bumpers (value 0 when it hit them; limit 1).
    Travel,
    /// The beam moves: the RMS error is not within [`NEVER_MOVES_TOLERANCE`](super::verdict::NEVER_MOVES_TOLERANCE) of the reference's
    /// own RMS (value the RMS error, limit the reference's RMS, counts).
    BeamMoves,
}

/// The limits of the specifications.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SpecLimits {
    /// Minimum |gain margin|, dB.
    pub min_gain_margin_db: f64,
    /// Minimum phase margin, degrees.
    pub min_phase_margin_deg: f64,
    /// Maximum sensitivity peak Ms.
    pub max_sensitivity_peak: f64,
    /// Maximum chatter, volts.
    pub max_chatter_v: f64,
    /// Maximum peak unclipped command |v|, volts.
    pub max_peak_command_v: f64,
    /// Maximum share of saturated samples.
    pub max_saturated_fraction: f64,
}

impl SpecLimits {
    /// The limits of `constraints` (the tuners' and the `[design]` configuration's) with the
    /// saturation limit [`MAX_SATURATED_FRACTION`].
    pub fn from_constraints(c: &Constraints) -> Self {
        SpecLimits {
            min_gain_margin_db: c.min_gain_margin_db,
            // The lab's specification PM ≥ 40°, above the tuners' 30° constraint:
            // a design the tuner accepts at PM 30–40° is flagged, not hidden.
            min_phase_margin_deg: c
                .min_phase_margin_deg
                .max(crate::design::verdict::SPEC_MIN_PHASE_MARGIN_DEG),
            max_sensitivity_peak: c.max_sensitivity_peak,
            max_chatter_v: c.max_chatter_v,
            max_peak_command_v: c.max_peak_command_v,
            max_saturated_fraction: MAX_SATURATED_FRACTION,
        }
    }
}

impl Default for SpecLimits {
    /// The limits of the default [`Constraints`]: GM ≥ 6 dB, PM ≥ 40° (the lab's; the tuners
    /// allow 30°), Ms ≤ 2, chatter ≤ 0.05 V, peak |v| ≤ 4 V, at most 5 % saturated.
    fn default() -> Self {
        SpecLimits::from_constraints(&Constraints::default())
    }
}

/// The figures a command has of one design; `None` for a figure it has not got (or, for the
/// gain and phase margins, one that is infinite or has no crossover: nothing to miss).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct SpecFigures {
    /// Whether the linear closed loop is stable.
    pub closed_loop_stable: Option<bool>,
    /// Gain margin, dB (its magnitude is judged: a negative margin is a gain-reduction one).
    pub gain_margin_db: Option<f64>,
    /// Phase margin, degrees.
    pub phase_margin_deg: Option<f64>,
    /// Sensitivity peak Ms.
    pub sensitivity_peak: Option<f64>,
    /// Chatter of the applied command, volts.
    pub chatter_v: Option<f64>,
    /// Share of samples whose command exceeded the limit.
    pub saturated_fraction: Option<f64>,
    /// Peak unclipped command |v|, volts.
    pub peak_command_v: Option<f64>,
    /// Whether the beam hit the bumpers (a run on a rig).
    pub hit_bumpers: Option<bool>,
    /// RMS error over the reference, counts, and the reference's own RMS, counts.
    pub rms_and_reference_rms_counts: Option<(f64, f64)>,
}

impl SpecFigures {
    /// The figures of a design: stability, margins, chatter and peak |v| on the model it was
    /// evaluated on (`predicted`), Ms over the model set (`score`), and the saturation, the
    /// bumpers and the beam's travel on the rig (`lab`: the rig run's metrics and whether the
    /// beam hit the bumpers; without a rig run, the saturation and the RMS are the model's).
    /// `reference` is the trajectory, counts.
    pub fn of_design(
        predicted: &DesignEvaluation,
        score: Option<&Score>,
        lab: Option<(LoopMetrics, bool)>,
        reference: &[f64],
    ) -> Self {
        let p = predicted;
        let run = lab.map(|l| l.0).or(p.trajectory_run.metrics);
        SpecFigures {
            closed_loop_stable: Some(p.margins.closed_loop_stable),
            gain_margin_db: p.margins.gain_margin.map(|g| g.gain_margin_db),
            phase_margin_deg: p.margins.phase_margin.map(|m| m.phase_margin_deg),
            sensitivity_peak: score.map(|s| s.sensitivity_peak),
            chatter_v: p.chatter_v,
            saturated_fraction: run.map(|m| m.saturated_fraction),
            peak_command_v: p.peak_command_v,
            hit_bumpers: lab.map(|l| l.1),
            rms_and_reference_rms_counts: run
                .map(|m| (m.rms_error_counts, reference_rms_counts(reference))),
        }
    }
}

/// A specification a design misses: its figure and the limit it should meet.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MissedSpec {
    /// Which one.
    pub spec: Spec,
    /// The design's figure (the unit of the [`Spec`]).
    pub value: f64,
    /// The limit.
    pub limit: f64,
}

/// Every specification `figures` misses under `limits`, in the order of [`Spec`] (module doc).
/// A figure that is not finite misses its specification (a diverged run has no sensible peak).
pub fn missed_specs(figures: &SpecFigures, limits: &SpecLimits) -> Vec<MissedSpec> {
    let f = figures;
    let missed = |spec, value: f64, limit: f64| MissedSpec { spec, value, limit };
    let over = |spec, value: Option<f64>, limit: f64| {
        value
            .filter(|v| v.is_nan() || *v > limit)
            .map(|v| missed(spec, v, limit))
    };
    let under = |spec, value: Option<f64>, limit: f64| {
        value
            .filter(|v| v.is_nan() || *v < limit)
            .map(|v| missed(spec, v, limit))
    };
    let never_moves = f
        .rms_and_reference_rms_counts
        .filter(|&(rms, own)| rms_is_the_reference(rms, own))
        .map(|(rms, own)| missed(Spec::BeamMoves, rms, own));
    [
        (f.closed_loop_stable == Some(false)).then(|| missed(Spec::Stability, 0.0, 1.0)),
        under(
            Spec::GainMargin,
            f.gain_margin_db.map(f64::abs),
            limits.min_gain_margin_db,
        ),
        under(
            Spec::PhaseMargin,
            f.phase_margin_deg,
            limits.min_phase_margin_deg,
        ),
        over(
            Spec::SensitivityPeak,
            f.sensitivity_peak,
            limits.max_sensitivity_peak,
        ),
        over(Spec::Chatter, f.chatter_v, limits.max_chatter_v),
        over(
            Spec::Saturation,
            f.saturated_fraction,
            limits.max_saturated_fraction,
        ),
        over(
            Spec::PeakCommand,
            f.peak_command_v,
            limits.max_peak_command_v,
        ),
        (f.hit_bumpers == Some(true)).then(|| missed(Spec::Travel, 0.0, 1.0)),
        never_moves,
    ]
    .into_iter()
    .flatten()
    .collect()
}

/// Whether `missed` holds `spec`.
pub fn misses(missed: &[MissedSpec], spec: Spec) -> Option<&MissedSpec> {
    missed.iter().find(|m| m.spec == spec)
}

#[cfg(test)]
mod tests {
    use super::super::verdict::NEVER_MOVES_TOLERANCE;
    use super::*;

    /// Each limit is met at the limit itself and missed just beyond it (the comparisons are
    /// the tuner's: `≥` for the margins, `≤` for the rest).
    #[test]
    fn each_spec_is_met_at_its_limit_and_missed_beyond() {
        let l = SpecLimits::default();
        let at = SpecFigures {
            closed_loop_stable: Some(true),
            gain_margin_db: Some(-l.min_gain_margin_db),
            phase_margin_deg: Some(l.min_phase_margin_deg),
            sensitivity_peak: Some(l.max_sensitivity_peak),
            chatter_v: Some(l.max_chatter_v),
            saturated_fraction: Some(l.max_saturated_fraction),
            peak_command_v: Some(l.max_peak_command_v),
            hit_bumpers: Some(false),
            rms_and_reference_rms_counts: Some((
                583.21 * (1.0 + 1.1 * NEVER_MOVES_TOLERANCE),
                583.21,
            )),
        };
        assert!(missed_specs(&at, &l).is_empty());
        let beyond = SpecFigures {
            closed_loop_stable: Some(false),
            gain_margin_db: Some(5.99),
            phase_margin_deg: Some(29.9),
            sensitivity_peak: Some(2.01),
            chatter_v: Some(0.051),
            saturated_fraction: Some(0.051),
            peak_command_v: Some(f64::NAN),
            hit_bumpers: Some(true),
            rms_and_reference_rms_counts: Some((583.21, 583.21)),
        };
        let missed: Vec<Spec> = missed_specs(&beyond, &l).iter().map(|m| m.spec).collect();
        assert_eq!(
            missed,
            [
                Spec::Stability,
                Spec::GainMargin,
                Spec::PhaseMargin,
                Spec::SensitivityPeak,
                Spec::Chatter,
                Spec::Saturation,
                Spec::PeakCommand,
                Spec::Travel,
                Spec::BeamMoves,
            ]
        );
        assert!(missed_specs(&SpecFigures::default(), &l).is_empty());
    }
}
