//! Which friction term the data need, and the friction the identification found, in volts of
//! equivalent input.
//!
//! `docs/domain.md`: with one-way rotation (the brief's biased inputs) Coulomb friction is a constant
//! torque, so a constant term ([`FrictionTerm::Offset`]) is what the data can tell apart; with a
//! velocity that reverses, friction acts as −Fc·sgn(ω) ([`FrictionTerm::Coulomb`]). A Coulomb
//! column on one-way data would equal the offset column up to the rest samples, so
//! [`FrictionChoice::Auto`] decides from the estimation data's measured velocity:
//!
//! - the velocity **reverses** when, among the moving samples (|Δy| above
//!   [`REST_DEAD_BAND_COUNTS`]), each direction holds at least [`REVERSAL_FRACTION`] (5 %) of
//!   them: Coulomb term;
//! - otherwise, when at least half the samples move: one-way rotation, offset term;
//! - otherwise (a beam mostly at rest): no term.
//!
//! **Static friction** is read where the data show breakaway: from rest (Δy = 0 exactly, a
//! whole sample without a count) the shaft either stays (the command was below the breakaway
//! level) or moves. The estimate is the largest |u| held at rest for a sample, a lower bound
//! of the static level, reported only when the data also hold at least one breakaway (rest,
//! then motion) and three holds; the brief's one-way data never rest, so it is `None` there.

use serde::{Deserialize, Serialize};

use crate::identify::model::FittedModel;
use crate::identify::structure::{FrictionTerm, REST_DEAD_BAND_COUNTS, Segment};

/// Each direction must hold this fraction of the moving samples for the velocity to reverse.
pub const REVERSAL_FRACTION: f64 = 0.05;

/// A friction estimate is significant when it is this many standard deviations from zero
/// (the 99 % two-sided normal quantile).
pub const SIGNIFICANCE_Z: f64 = 2.575_829_303_548_901;

/// Which friction term the models carry.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum FrictionChoice {
    /// What the data need (module doc).
    #[default]
    Auto,
    /// No friction term.
    None,
    /// A constant term.
    Offset,
    /// A Coulomb term.
    Coulomb,
}

/// How the estimation data move.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MotionSummary {
    /// Samples with Δy above the dead band.
    pub forward_samples: usize,
    /// Samples with Δy below minus the dead band.
    pub backward_samples: usize,
    /// Samples at rest (|Δy| within the dead band).
    pub rest_samples: usize,
}

impl MotionSummary {
    /// Counts the samples of `segments`.
    pub fn of(segments: &[Segment<'_>]) -> Self {
        let mut s = MotionSummary {
            forward_samples: 0,
            backward_samples: 0,
            rest_samples: 0,
        };
        for seg in segments {
            for w in seg.output_counts.windows(2) {
                let dy = w[1] - w[0];
                if dy > REST_DEAD_BAND_COUNTS {
                    s.forward_samples += 1;
                } else if dy < -REST_DEAD_BAND_COUNTS {
                    s.backward_samples += 1;
                } else {
                    s.rest_samples += 1;
                }
            }
        }
        s
    }

    /// Whether the velocity reverses (module doc).
    pub fn reverses(&self) -> bool {
        let moving = (self.forward_samples + self.backward_samples) as f64;
        let least = self.forward_samples.min(self.backward_samples) as f64;
        moving > 0.0 && least >= REVERSAL_FRACTION * moving
    }

    /// +1 or −1: the direction of most moving samples.
    pub fn direction(&self) -> f64 {
        if self.backward_samples > self.forward_samples {
            -1.0
        } else {
            1.0
        }
    }

    fn mostly_moving(&self) -> bool {
        let all = self.forward_samples + self.backward_samples + self.rest_samples;
        2 * (self.forward_samples + self.backward_samples) >= all
    }
}

/// The term `choice` resolves to on data that move as `motion`, and why, in words.
pub fn resolve(choice: FrictionChoice, motion: &MotionSummary) -> (FrictionTerm, String) {
    let counts = format!(
        "{} samples forward, {} backward, {} at rest (|Δy| ≤ {} count)",
        motion.forward_samples, motion.backward_samples, motion.rest_samples, REST_DEAD_BAND_COUNTS
    );
    match choice {
        FrictionChoice::None => (FrictionTerm::None, "no friction term, as asked".into()),
        FrictionChoice::Offset => (FrictionTerm::Offset, "an offset term, as asked".into()),
        FrictionChoice::Coulomb => (FrictionTerm::Coulomb, "a Coulomb term, as asked".into()),
        FrictionChoice::Auto if motion.reverses() => (
            FrictionTerm::Coulomb,
            format!(
                "the velocity reverses in the estimation data ({counts}), so friction acts as \
                 -Fc·sgn(ω): a Coulomb term"
            ),
        ),
        FrictionChoice::Auto if motion.mostly_moving() => (
            FrictionTerm::Offset,
            format!(
                "the beam turns one way in the estimation data ({counts}), so Coulomb friction \
                 is a constant torque: an offset term"
            ),
        ),
        FrictionChoice::Auto => (
            FrictionTerm::None,
            format!("the beam is mostly at rest in the estimation data ({counts}): no term"),
        ),
    }
}

/// The friction the identification found.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FrictionFinding {
    /// The term every model of the table carries.
    pub term: FrictionTerm,
    /// Why that term, in words.
    pub reason: String,
    /// How the estimation data move.
    pub motion: MotionSummary,
    /// The Coulomb level of the recommended model, volts of equivalent input (positive).
    pub coulomb_v: Option<f64>,
    /// Its standard deviation, volts.
    pub coulomb_std_dev_v: Option<f64>,
    /// Whether it is more than [`SIGNIFICANCE_Z`] standard deviations from zero.
    pub significant: Option<bool>,
    /// The static (breakaway) level, a lower bound, where the data show breakaway, volts.
    pub static_v: Option<f64>,
}

impl FrictionFinding {
    /// The finding for the recommended model `fit` on `segments`.
    pub fn new(
        term: FrictionTerm,
        reason: String,
        motion: MotionSummary,
        fit: &FittedModel,
        segments: &[Segment<'_>],
    ) -> Self {
        let coulomb = fit
            .friction
            .as_ref()
            .map(|f| f.coulomb_v(motion.direction()))
            .filter(|(v, s)| v.is_finite() && s.is_finite());
        FrictionFinding {
            term,
            reason,
            motion,
            coulomb_v: coulomb.map(|c| c.0),
            coulomb_std_dev_v: coulomb.map(|c| c.1),
            significant: coulomb.map(|(v, s)| v.abs() > SIGNIFICANCE_Z * s),
            static_v: static_level_v(segments),
        }
    }
}

/// The largest |u| held at rest for a sample, when the data also show breakaway (module doc).
pub fn static_level_v(segments: &[Segment<'_>]) -> Option<f64> {
    let mut held = Vec::new();
    let mut breakaways = 0;
    for seg in segments {
        let (u, y) = (seg.input_v, seg.output_counts);
        for k in 1..y.len().saturating_sub(1) {
            if y[k] != y[k - 1] {
                continue; // not at rest at k
            }
            if y[k + 1] == y[k] {
                held.push(u[k].abs());
            } else {
                breakaways += 1;
            }
        }
    }
    (breakaways >= 1 && held.len() >= 3).then(|| held.iter().copied().fold(0.0, f64::max))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn seg<'a>(u: &'a [f64], y: &'a [f64]) -> Segment<'a> {
        Segment {
            experiment: "t",
            first_sample: 0,
            input_v: u,
            output_counts: y,
        }
    }

    #[test]
    fn one_way_data_get_an_offset_and_reversing_data_a_coulomb_term() {
        let u = vec![1.0; 40];
        let forward: Vec<f64> = (0..40).map(|k| 10.0 * k as f64).collect();
        let m = MotionSummary::of(&[seg(&u, &forward)]);
        assert_eq!((m.forward_samples, m.backward_samples), (39, 0));
        assert_eq!(resolve(FrictionChoice::Auto, &m).0, FrictionTerm::Offset);
        // Up 20 samples, down 19: reverses.
        let updown: Vec<f64> = (0..40)
            .map(|k: i32| 10.0 * f64::from(20 - (k - 20).abs()))
            .collect();
        let m = MotionSummary::of(&[seg(&u, &updown)]);
        assert!(m.reverses());
        assert_eq!(resolve(FrictionChoice::Auto, &m).0, FrictionTerm::Coulomb);
        let still = vec![3.0; 40];
        let m = MotionSummary::of(&[seg(&u, &still)]);
        assert_eq!(resolve(FrictionChoice::Auto, &m).0, FrictionTerm::None);
        assert_eq!(
            resolve(FrictionChoice::Coulomb, &m).0,
            FrictionTerm::Coulomb
        );
    }

    #[test]
    fn static_level_is_the_largest_held_command_when_the_data_break_away() {
        // At rest under 0.1, 0.15 and 0.18 V, then breaks away under 0.3 V.
        let u = [0.1, 0.1, 0.15, 0.18, 0.3, 0.3, 0.3];
        let y = [0.0, 0.0, 0.0, 0.0, 0.0, 2.0, 6.0];
        assert_eq!(static_level_v(&[seg(&u, &y)]), Some(0.18));
        // Never at rest: no estimate.
        let moving = [0.0, 1.0, 3.0, 6.0, 10.0, 15.0, 21.0];
        assert_eq!(static_level_v(&[seg(&u, &moving)]), None);
    }
}
