//! The brief's counter-examples, P and PI, and why each fails, in sentences made from their
//! figures (the designs' [`DesignOutcome::choice`], so `summary.json` and the report say the
//! same).
//!
//! The brief asks for "P at the target ωn (ζ ≈ 0.02, oscillatory) beside P at ζ 0.7 (the beam
//! never moves)". On a sampled model with its zero-order hold the P locus leaves the unit circle
//! at a frequency that may be below the target's ωn: no stable P reaches it. The counter-example
//! is then P at [`COUNTER_EXAMPLE_DAMPING`] (ζ = 0.02), the lightly damped ringing loop the brief
//! means, and its sentence gives the crossing's gain and frequency. After the rig run
//! ([`explain_on_rig`]) each counter-example's sentence says what it did there: the command
//! against the friction's breakaway level, and how long the lightly damped pair rings against
//! the reference's longest move; PI's, the best damping its locus reaches.

use crate::controller::ControllerKind;
use crate::design::analytic::{AnalyticDesign, p_at_damping, p_at_natural_frequency};
use crate::design::root_locus::{RootLocusOptions, closed_loop_poles, root_locus};
use crate::design::verdict::{beam_never_moves, reference_rms_counts};
use crate::error::{Error, Result};
use crate::export::controller_files::DesignMethod;
use crate::feedback::Loop;
use crate::identify::friction::FrictionFinding;
use crate::lti::{Discrete, TransferFunction};
use crate::pipeline::DesignOutcome;
use crate::pipeline::stages::DesignStage;
use crate::trajectory::{Segment, TrajectorySpec};

/// The damping of the P counter-example when no stable P reaches the target's ωn: the brief's
/// "ζ ≈ 0.02, oscillatory".
pub const COUNTER_EXAMPLE_DAMPING: f64 = 0.02;

/// Damping below which a pair is said to ring.
const RINGS_BELOW_DAMPING: f64 = 0.1;

/// The P counter-example on `plant` for the target's ωn `natural_frequency_rad_s`, and its
/// sentence: P at that ωn when a stable P reaches it (what damping it leaves), else P at
/// [`COUNTER_EXAMPLE_DAMPING`] with the gain and the frequency at which the P locus leaves the
/// unit circle.
///
/// # Errors
/// A P locus that has neither (no complex pair at all); a locus that cannot be computed.
pub fn p_counter_example(
    plant: &TransferFunction<Discrete>,
    natural_frequency_rad_s: f64,
) -> Result<(AnalyticDesign, String)> {
    let wn = natural_frequency_rad_s;
    let shape = Loop::unit_gain(&crate::controller::Controller::P { k: 1.0 }, plant)?;
    let loop_shape = shape.loop_gain();
    let stable = |a: &AnalyticDesign| -> Result<bool> {
        let poles = closed_loop_poles(loop_shape, a.controller.gain())?;
        Ok(poles.iter().all(|p| p.norm() < 1.0))
    };
    match p_at_natural_frequency(plant, wn) {
        Ok(a) if stable(&a)? => {
            let words = format!(
                "a counter-example: P at the target's ωn = {wn:.3} rad/s (K = {:.4e} V/count) \
                 leaves the pair at ζ = {:.3}, which P cannot choose",
                a.controller.gain(),
                a.target.damping_ratio
            );
            return Ok((a, words));
        }
        Ok(_) | Err(Error::DesignFailed { .. }) => {}
        Err(e) => return Err(e),
    }
    let locus = root_locus(loop_shape, &RootLocusOptions::default())?;
    let crossing =
        locus
            .critical_gain
            .map_or("its locus never has a stable pair there".to_string(), |c| {
                format!(
                    "the P locus leaves the unit circle at K = {:.4e} V/count, at {:.3} rad/s",
                    c.gain, c.frequency_rad_s
                )
            });
    let a = p_at_damping(plant, COUNTER_EXAMPLE_DAMPING)?;
    let words = format!(
        "a counter-example: no stable P reaches the target's ωn = {wn:.3} rad/s on this sampled \
         model ({crossing}), so the lightly damped P is shown instead: ζ = {:.2} at K = {:.4e} \
         V/count, ωn = {:.3} rad/s",
        a.target.damping_ratio,
        a.controller.gain(),
        a.target.natural_frequency_rad_s
    );
    Ok((a, words))
}

/// What the counter-examples' sentences read of the run besides the designs.
#[derive(Debug, Clone, Copy)]
pub struct RunFacts<'a> {
    /// The friction the identification found (its breakaway and Coulomb levels).
    pub friction: &'a FrictionFinding,
    /// The reference's segments.
    pub trajectory: &'a TrajectorySpec,
    /// The reference, counts.
    pub reference: &'a [f64],
    /// The damping ratio asked of the placed designs.
    pub target_damping_ratio: f64,
}

/// [`explain_on_rig`] of the stage's placed designs and of its counter-examples.
pub fn explain_stage(stage: &mut DesignStage, facts: &RunFacts<'_>) {
    explain_on_rig(&mut stage.designs, facts, true);
    explain_on_rig(&mut stage.counter_examples, facts, false);
}

/// Adds to the choice of every P and PI design what its run shows and why: on the rig when it
/// ran there, else on the model. `placed`: the designs placed for the asked-for target (their
/// damping against the asked-for one is said too), not the counter-examples' own.
pub fn explain_on_rig(designs: &mut [DesignOutcome], facts: &RunFacts<'_>, placed: bool) {
    for d in designs
        .iter_mut()
        .filter(|d| matches!(d.kind, ControllerKind::P | ControllerKind::Pi))
    {
        let mut parts = Vec::new();
        if placed && d.method == DesignMethod::PolePlacement {
            parts.push(placed_words(d, facts));
        }
        parts.push(run_words(d, facts));
        if let Some(ring) = ring_words(d, facts) {
            parts.push(ring);
        }
        d.choice = format!("{}; {}", d.choice, parts.join("; "));
    }
}

/// A placed P's or PI's damping against the asked-for one.
fn placed_words(d: &DesignOutcome, facts: &RunFacts<'_>) -> String {
    let asked = facts.target_damping_ratio;
    let k = d.predicted.controller.gain();
    match (d.kind, d.predicted.dominant_pole) {
        (ControllerKind::Pi, Some(p)) if p.damping_ratio < asked - 0.005 => format!(
            "PI cannot reach ζ = {asked:.2}: its best-damped stable gain (K = {k:.4e} V/count) \
             leaves the dominant pair at ζ = {:.3}, ωn = {:.3} rad/s, because its integrator and \
             the plant's take away the phase a well-damped pair needs",
            p.damping_ratio, p.natural_frequency_rad_s
        ),
        (_, Some(p)) => format!(
            "{} at ζ = {:.3} needs K = {k:.4e} V/count, which puts the pair at ωn = {:.3} rad/s",
            d.kind.name().to_uppercase(),
            p.damping_ratio,
            p.natural_frequency_rad_s
        ),
        (_, None) => format!("{} at K = {k:.4e} V/count", d.kind.name().to_uppercase()),
    }
}

/// The command against the friction and the RMS, on the rig (or the model).
fn run_words(d: &DesignOutcome, facts: &RunFacts<'_>) -> String {
    let reference = facts.reference;
    let (place, m) = match (&d.lab, d.predicted.trajectory_run.metrics) {
        (Some(l), _) => ("on the rig", l.metrics),
        (None, Some(m)) => ("on the model", m),
        (None, None) => return "its loop diverges on the model".into(),
    };
    let level = friction_level(facts.friction);
    if beam_never_moves(&m, reference) {
        let below = level.map_or("too small to break the friction away".to_string(), |l| {
            format!("below {l}")
        });
        format!(
            "{place} its command peaks at {:.3} V, {below}, so the beam never moves: its RMS \
             error {:.2} counts is the reference's own RMS ({:.2})",
            m.peak_command_v,
            m.rms_error_counts,
            reference_rms_counts(reference)
        )
    } else {
        let above = level.map_or(String::new(), |l| format!(", above {l}, so the beam moves"));
        let bumpers = if d.lab.as_ref().is_some_and(|l| l.travel.exceeded) {
            ", and the beam hits the bumpers"
        } else {
            ""
        };
        format!(
            "{place} its command peaks at {:.3} V{above}; its RMS error is {:.2} counts with \
             {:.1} % of the samples saturated{bumpers}",
            m.peak_command_v,
            m.rms_error_counts,
            100.0 * m.saturated_fraction
        )
    }
}

/// The friction level a command must exceed, in words (`None`: the model has no friction term).
fn friction_level(f: &FrictionFinding) -> Option<String> {
    match (f.static_v, f.coulomb_v) {
        (Some(s), _) => Some(format!("the {s:.3} V that breaks the friction away")),
        (None, Some(c)) => Some(format!(
            "the identified Coulomb friction of {c:.3} V (the breakaway level is above it)"
        )),
        (None, None) => None,
    }
}

/// How long a lightly damped pair rings against the reference's longest move (`None`: it is
/// not lightly damped).
fn ring_words(d: &DesignOutcome, facts: &RunFacts<'_>) -> Option<String> {
    let pole = d.predicted.dominant_pole?;
    if pole.damping_ratio >= RINGS_BELOW_DAMPING || pole.damping_ratio <= 0.0 {
        return None;
    }
    let decay_s = 1.0 / (pole.damping_ratio * pole.natural_frequency_rad_s);
    let longest_move_s = facts
        .trajectory
        .segments
        .iter()
        .filter_map(|s| match s {
            Segment::Move { duration_s, .. } => Some(*duration_s),
            Segment::Hold { .. } => None,
        })
        .fold(0.0, f64::max);
    Some(format!(
        "its pair at ζ = {:.3}, ωn = {:.3} rad/s decays to 1/e only after 1/(ζωn) = {decay_s:.1} \
         s, {} the reference's longest move ({longest_move_s:.1} s): it rings",
        pole.damping_ratio,
        pole.natural_frequency_rad_s,
        if decay_s > longest_move_s {
            "longer than"
        } else {
            "within"
        }
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lti::discretize::{Discretization, discretize};
    use crate::lti::margins::margins;

    /// The default rig's linear part with the 7.5 Hz beam mode, ZOH at T = 0.04 s (DOMAIN.md).
    fn g2_zoh() -> TransferFunction<Discrete> {
        let wr = 2.0 * std::f64::consts::PI * 7.5;
        let mode =
            TransferFunction::continuous(&[wr * wr], &[1.0, 2.0 * 0.03 * wr, wr * wr]).unwrap();
        let g2 = crate::brief::g1().series(&mode).unwrap();
        discretize(&g2, 0.04, Discretization::ZeroOrderHold).unwrap()
    }

    /// On the mode model no stable P reaches 10 rad/s: the counter-example is P at ζ = 0.02,
    /// stable, and its sentence gives the locus's unit-circle crossing. The crossing is checked
    /// by a second method: the phase crossover of the unit-gain P loop (`margins`, from the
    /// frequency response), where K = 10^(GM/20) puts a closed-loop pole on the unit circle at
    /// that frequency. The P's pair is checked on the closed loop's own poles.
    #[test]
    fn p_counter_example_on_the_mode_model_is_p_at_light_damping_short_of_the_crossing() {
        let plant = g2_zoh();
        let (a, words) = p_counter_example(&plant, 10.0).unwrap();
        let shape = Loop::unit_gain(&crate::controller::Controller::P { k: 1.0 }, &plant).unwrap();
        let gm = margins(shape.loop_gain()).unwrap().gain_margin.unwrap();
        let kc = 10f64.powf(gm.gain_margin_db / 20.0);
        let crossing = format!(
            "leaves the unit circle at K = {kc:.4e} V/count, at {:.3} rad/s",
            gm.phase_crossover_rad_s
        );
        assert!(words.contains(&crossing), "{words}\nexpected: {crossing}");
        assert!(
            words.starts_with("a counter-example: no stable P reaches"),
            "{words}"
        );
        assert!(gm.phase_crossover_rad_s < 10.0);
        let k = a.controller.gain();
        assert!(k < kc);
        let poles = closed_loop_poles(shape.loop_gain(), k).unwrap();
        assert!(poles.iter().all(|p| p.norm() < 1.0), "{poles:?}");
        // The pair nearest the reported one has ζ = 0.02 by z = e^(sT): s = ln z / T.
        let pair = poles
            .iter()
            .min_by(|x, y| {
                (**x - a.target_pole)
                    .norm()
                    .total_cmp(&(**y - a.target_pole).norm())
            })
            .unwrap();
        let s = pair.ln() / 0.04;
        let (wn, zeta) = (s.norm(), -s.re / s.norm());
        assert!((zeta - COUNTER_EXAMPLE_DAMPING).abs() < 1e-4, "ζ {zeta}");
        assert!(
            (wn - a.target.natural_frequency_rad_s).abs() < 1e-3 * wn,
            "ωn {wn}"
        );
        assert!(wn < gm.phase_crossover_rad_s + 1e-9);
    }

    /// Where a stable P reaches the target's ωn (ZOH of G1 at 3 rad/s), that P is the
    /// counter-example, with the damping the locus leaves there.
    #[test]
    fn p_counter_example_at_a_reachable_frequency_is_p_at_that_frequency() {
        let plant = crate::brief::g1_zoh(0.04).unwrap();
        let (a, words) = p_counter_example(&plant, 3.0).unwrap();
        assert!((a.target.natural_frequency_rad_s - 3.0).abs() < 1e-6);
        assert!(
            words.contains("P at the target's ωn = 3.000 rad/s"),
            "{words}"
        );
        assert!(words.contains(&format!("ζ = {:.3}", a.target.damping_ratio)));
    }
}
