//! The missed specifications in words: the figure and its limit ([`words`]), and in the report
//! with where it was judged and what to try ([`Miss`], [`in_words`]). The check itself is the
//! core's one ([`servolab::design::specs::missed_specs`]); this module only writes it, for the
//! report, the studio and the CLI alike.
//!
//! ```
//! use servolab::design::specs::{MissedSpec, Spec};
//! use servolab_report::specs::words;
//! let m = MissedSpec { spec: Spec::PhaseMargin, value: 25.04, limit: 40.0 };
//! assert_eq!(words(&m), "PM 25° < 40°");
//! ```

use serde::Serialize;
use servolab::design::specs::{MissedSpec, Spec};
use servolab::design::tune::Constraints;
use servolab::design::verdict::NEVER_MOVES_TOLERANCE;

use crate::format::number;

/// A missed specification in words, with its figure and limit: `PM 25° < 40°`.
pub fn words(m: &MissedSpec) -> String {
    let (v, l) = (m.value, m.limit);
    match m.spec {
        Spec::Stability => "the closed loop is unstable".into(),
        Spec::GainMargin => format!("GM {} dB < {} dB", number(v, 3), number(l, 3)),
        Spec::PhaseMargin => format!("PM {}° < {}°", number(v, 3), number(l, 3)),
        Spec::SensitivityPeak => format!("Ms {} > {}", number(v, 3), number(l, 3)),
        Spec::Chatter => format!("chatter {} V > {} V", number(v, 3), number(l, 3)),
        Spec::Saturation => format!(
            "{} % of samples saturated > {} %",
            number(100.0 * v, 3),
            number(100.0 * l, 3)
        ),
        Spec::PeakCommand => format!("peak |v| {} V > {} V", number(v, 3), number(l, 3)),
        Spec::Travel => "the beam hit the bumpers".into(),
        Spec::BeamMoves => format!(
            "the beam never moves (RMS {} counts, within {} % of the reference's own {})",
            number(v, 5),
            number(100.0 * NEVER_MOVES_TOLERANCE, 3),
            number(l, 5)
        ),
    }
}

/// A specification a design misses, in words, with what to try.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Miss {
    /// What is missed, with the figure and the limit: "PM 34.4° < 40°".
    pub what: String,
    /// What to try.
    pub advice: String,
}

/// Where the misses were judged, for their words and advice.
#[derive(Debug, Clone, Copy)]
pub struct MissContext<'a> {
    /// The tuners' constraints (a PM between the tuners' limit and the lab's gets its own
    /// advice).
    pub constraints: &'a Constraints,
    /// What the rig is called, when the design ran on one (the saturation, the bumpers and the
    /// beam's travel are then the rig's).
    pub lab_name: Option<&'a str>,
    /// Where the advice is read, so that it names only what the reader can change.
    pub setting: AdviceSetting,
}

/// Where a missed specification's advice is read.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AdviceSetting {
    /// A run that holds a tuned design of this form (the advice names it).
    RunWithTuned,
    /// A run without one (its configuration can ask for it).
    RunWithoutTuned,
    /// One controller on its own (the studio, the figure commands): no run configuration
    /// applies.
    SingleController,
}

/// Every miss of `missed` in words ([`words`], with "over the model set" for Ms and "on the"
/// and the rig's name for the rig's figures) and with its advice.
pub fn in_words(missed: &[MissedSpec], c: &MissContext<'_>) -> Vec<Miss> {
    missed
        .iter()
        .map(|m| {
            let on_rig = c.lab_name.map_or(String::new(), |n| format!(" on the {n}"));
            let place = match m.spec {
                Spec::SensitivityPeak => " over the model set".to_string(),
                Spec::Saturation | Spec::Travel | Spec::BeamMoves => on_rig,
                _ => String::new(),
            };
            Miss {
                what: format!("{}{place}", words(m)),
                advice: advice(m, c),
            }
        })
        .collect()
}

/// What to try for a miss.
fn advice(m: &MissedSpec, c: &MissContext<'_>) -> String {
    let tuners_pm = c.constraints.min_phase_margin_deg;
    match m.spec {
        Spec::Stability => {
            "lower K, or move the zeros so the locus stays inside the unit circle".into()
        }
        Spec::GainMargin => "lower K, or add phase lead at the phase crossover".into(),
        Spec::PhaseMargin if c.setting == AdviceSetting::SingleController => format!(
            "the lab asks PM ≥ {}°: raise ζ or lower ωn, or add phase lead at the gain \
             crossover",
            number(m.limit, 3)
        ),
        Spec::PhaseMargin if m.value >= tuners_pm => format!(
            "the lab asks PM ≥ {}° and the tuners are held to {}°: set [design.constraints] \
             min_phase_margin_deg = {} to tune for it, and compare the lab RMS",
            number(m.limit, 3),
            number(tuners_pm, 3),
            number(m.limit, 3)
        ),
        Spec::PhaseMargin if c.setting == AdviceSetting::RunWithTuned => {
            "raise ζ or lower ωn of the target, or take the tuned design of this form".into()
        }
        Spec::PhaseMargin => {
            "raise ζ or lower ωn of the target, or tune this form ([design] tuned_forms)".into()
        }
        Spec::SensitivityPeak => {
            "lower K or add phase lead where |1 + DG| is smallest (often at the beam mode)".into()
        }
        Spec::Chatter => {
            "lower the high-frequency gain (a smaller K or a lead zero nearer z = 1)".into()
        }
        Spec::Saturation => format!(
            "lower K or ωn: the command hits the ±{} V limit",
            number(c.constraints.max_peak_command_v, 3)
        ),
        Spec::PeakCommand => "lower K or ωn: the command saturates".into(),
        Spec::Travel => "lower the gain: the overshoot is larger than the beam's travel".into(),
        Spec::BeamMoves => "raise K: the command stays below the friction's breakaway level, \
                            so the beam sticks"
            .into(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The words carry the figure and the limit in the report's number format, and the place:
    /// Ms over the model set, saturation on the rig.
    #[test]
    fn misses_in_words_name_figure_limit_and_place() {
        let c = Constraints::default();
        let context = MissContext {
            constraints: &c,
            lab_name: Some("lab rig"),
            setting: AdviceSetting::RunWithTuned,
        };
        let missed = [
            MissedSpec {
                spec: Spec::SensitivityPeak,
                value: 2.345,
                limit: 2.0,
            },
            MissedSpec {
                spec: Spec::Saturation,
                value: 0.0612,
                limit: 0.05,
            },
            MissedSpec {
                spec: Spec::PhaseMargin,
                value: 34.44,
                limit: 40.0,
            },
            MissedSpec {
                spec: Spec::PhaseMargin,
                value: 25.0,
                limit: 40.0,
            },
        ];
        let w = in_words(&missed, &context);
        assert_eq!(w[0].what, "Ms 2.35 > 2 over the model set");
        assert_eq!(
            w[1].what,
            "6.12 % of samples saturated > 5 % on the lab rig"
        );
        assert_eq!(w[2].what, "PM 34.4° < 40°");
        // Between the tuners' 30° and the lab's 40°: tune for 40°; below 30°: change the target.
        assert!(
            w[2].advice.contains("min_phase_margin_deg = 40"),
            "{}",
            w[2].advice
        );
        assert!(w[3].advice.starts_with("raise ζ"), "{}", w[3].advice);
    }
}
