//! The lab evaluation: a controller run on the virtual rig over the reference trajectory, as
//! the brief's instructor evaluates every submitted design.
//!
//! The loop is the brief's (`docs/domain.md`, "The loop"), with the rig in place of G(z), run by
//! the same kernel as the linear simulation ([`crate::simulate::kernel`]): per sample k, y(k) is
//! the encoder reading at kT; e(k) = r(k) − y(k); the controller's difference equation (the same
//! recurrence, summed in the same order, as in the model's simulation) gives the unclipped v(k)
//! from e and its own unclipped past; u(k) = clip(v(k), ±4 V) goes to the rig
//! ([`crate::lab::dynamics::Rig::advance`]: delay, D/A, hold, amplifier, motor).
//!
//! The controller must run at the rig's sample time: a controller designed for another T is
//! refused ([`Error::TimeBaseMismatch`]), never run at the wrong rate.
//!
//! The figures are [`LoopMetrics`], accumulated by the kernel's sums: RMS error, max |e|, peak
//! |v| and |u|, saturated fraction and chatter. The rig's physics keeps every signal bounded, so a run always completes; an
//! unstable *controller* (a pole outside the unit circle, whose own output overflows) is an
//! error. The travel check flags the beam moving beyond ±`travel_limit_counts` (1500 counts
//! by default, where the bumpers are) from its start position, as seen by the encoder at the
//! samples.
//!
//! Any controller of the kernel's interface can be evaluated ([`evaluate_controller_on_rig`]);
//! [`evaluate_on_rig`] takes one of the six forms with its time base.

use serde::Serialize;

use crate::brief;
use crate::controller::{Controller, SampledController};
use crate::error::{Error, Result};
use crate::lab::dynamics::Rig;
use crate::lab::rig::RigParameters;
use crate::lti::Discrete;
use crate::simulate::kernel::{LoopController, LoopPlant, Parts};
use crate::simulate::linear::DynamicForm;
use crate::simulate::single::{check_reference, run_storing};
use crate::simulate::{LoopMetrics, LoopSamples};

/// Options of a lab evaluation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EvaluationOptions {
    /// The controller's command limit, ± volts (the brief's 4 V).
    pub command_limit_v: f64,
    /// Travel from the start beyond which the beam hits the bumpers, ± counts.
    pub travel_limit_counts: f64,
}

impl Default for EvaluationOptions {
    fn default() -> Self {
        EvaluationOptions {
            command_limit_v: brief::COMMAND_LIMIT_V,
            travel_limit_counts: brief::TRAVEL_LIMIT_COUNTS,
        }
    }
}

impl EvaluationOptions {
    fn validate(&self) -> Result<()> {
        for (name, value) in [
            ("command limit (V)", self.command_limit_v),
            ("travel limit (counts)", self.travel_limit_counts),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(Error::OutOfRange {
                    name: name.into(),
                    value,
                    expected: "a finite number above zero".into(),
                });
            }
        }
        Ok(())
    }
}

/// Whether the beam stayed between the bumpers.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TravelCheck {
    /// The limit, ± counts from the start.
    pub limit_counts: f64,
    /// The largest |y(k) − y(0)|, counts.
    pub peak_travel_counts: f64,
    /// The first sample beyond the limit, if any.
    pub first_exceeded_at_sample: Option<usize>,
    /// True if the beam went beyond the limit.
    pub exceeded: bool,
}

/// A controller's run on the rig.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LabEvaluation {
    /// The controller evaluated.
    pub controller: Controller,
    /// The command limit used, ± volts.
    pub command_limit_v: f64,
    /// RMS error, peak command, saturation, chatter.
    pub metrics: LoopMetrics,
    /// The bumper check.
    pub travel: TravelCheck,
    /// Per-sample t, r, y, e, v, u.
    pub samples: LoopSamples,
}

/// Runs `controller` on a rig with `rig` parameters (from rest) over `reference_counts`.
///
/// # Errors
/// [`Error::TimeBaseMismatch`] when the controller's sample time is not the rig's; bad options;
/// an empty or non-finite reference; a controller whose own output overflows (D(z) unstable);
/// a rig whose integration fails.
pub fn evaluate_on_rig(
    rig: &RigParameters,
    controller: &SampledController,
    reference_counts: &[f64],
    options: &EvaluationOptions,
) -> Result<LabEvaluation> {
    let de = controller.controller().difference_equation();
    let mut f = vec![1.0];
    f.extend_from_slice(&de.a);
    let form = DynamicForm { c: de.b, f };
    let (metrics, travel, samples) = evaluate_controller_on_rig(
        rig,
        &form,
        controller.time_base(),
        reference_counts,
        options,
    )?;
    Ok(LabEvaluation {
        controller: *controller.controller(),
        command_limit_v: options.command_limit_v,
        metrics,
        travel,
        samples,
    })
}

/// Runs any controller of the loop kernel's interface (on `time_base`, which must be the rig's)
/// on a rig with `rig` parameters from rest over `reference_counts`: the figures, the bumper
/// check and the signals.
///
/// # Errors
/// As [`evaluate_on_rig`].
pub fn evaluate_controller_on_rig<C: LoopController<f64>>(
    rig: &RigParameters,
    controller: &C,
    time_base: Discrete,
    reference_counts: &[f64],
    options: &EvaluationOptions,
) -> Result<(LoopMetrics, TravelCheck, LoopSamples)> {
    options.validate()?;
    check_reference(reference_counts)?;
    let rig_time_base = Discrete::new(rig.timing.sample_time_s)?;
    time_base.require_same(
        &rig_time_base,
        "the controller",
        "the rig",
        "design the controller at the rig's sample time, or give a rig file whose \
         timing.sample_time_s is the controller's",
    )?;
    let plant = RigPlant {
        at_rest: Rig::new(rig)?,
    };
    let mut plant_state = plant.start();
    let mut controller_state = controller.start();
    let parts = Parts {
        plant: &plant,
        plant_state: &mut plant_state,
        controller,
        controller_state: &mut controller_state,
    };
    let limit = options.command_limit_v;
    let (run, _) = run_storing(parts, reference_counts, limit, time_base, |y, v| {
        !(y.is_finite() && v.is_finite())
    });
    if let Some(failure) = plant_state.failure {
        return Err(failure);
    }
    let (Some(metrics), crate::simulate::Outcome::Completed) = (run.metrics, run.outcome) else {
        let k = run.samples.command_v.len().saturating_sub(1);
        return Err(Error::Numerical {
            operation: "lab evaluation".into(),
            reason: format!(
                "the controller's output overflowed at sample {k}: the controller itself is \
                 unstable (a pole outside the unit circle); check its parameters"
            ),
        });
    };
    let travel = check_travel(&run.samples.output_counts, options.travel_limit_counts);
    Ok((metrics, travel, run.samples))
}

/// The virtual rig as the loop kernel's plant (its state is [`RigRun`]).
struct RigPlant {
    at_rest: Rig,
}

/// A rig being run, and the first failure of its integration (after which its output is NaN,
/// which stops the kernel).
struct RigRun {
    rig: Rig,
    failure: Option<Error>,
}

impl LoopPlant<f64> for RigPlant {
    type State = RigRun;
    fn start(&self) -> RigRun {
        RigRun {
            rig: self.at_rest.clone(),
            failure: None,
        }
    }
    fn output(&self, s: &mut RigRun) -> f64 {
        if s.failure.is_some() {
            f64::NAN
        } else {
            s.rig.encoder_counts()
        }
    }
    fn advance(&self, s: &mut RigRun, u: f64) {
        if s.failure.is_none()
            && let Err(e) = s.rig.advance(u)
        {
            s.failure = Some(e);
        }
    }
}

fn check_travel(output_counts: &[f64], limit_counts: f64) -> TravelCheck {
    let start = output_counts.first().copied().unwrap_or(0.0);
    let travel = |y: f64| (y - start).abs();
    let first = output_counts.iter().position(|&y| travel(y) > limit_counts);
    TravelCheck {
        limit_counts,
        peak_travel_counts: output_counts.iter().map(|&y| travel(y)).fold(0.0, f64::max),
        first_exceeded_at_sample: first,
        exceeded: first.is_some(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lti::time_response::forced_response;

    fn at_25_hz(c: Controller) -> SampledController {
        SampledController::new(c, 0.04).unwrap()
    }

    /// On a rig that is a pure ZOH double integrator in all but name (no friction, no mode, no
    /// quantization, no delay), the commands the controller computes equal D(z) applied to the
    /// measured errors: the forced response of D(z), an independent computation.
    #[test]
    fn the_rig_runs_d_of_z() {
        let c = Controller::PidLead {
            a: -0.5,
            b1: -1.6,
            b2: 0.65,
            k: 0.01,
        };
        let r: Vec<f64> = (0..40)
            .map(|k| f64::from((k * 7) % 11) * 20.0 - 100.0)
            .collect();
        let lab = evaluate_on_rig(
            &RigParameters::default().linearized(),
            &at_25_hz(c),
            &r,
            &EvaluationOptions::default(),
        )
        .unwrap();
        let d = c.transfer_function(0.04).unwrap();
        let expected = forced_response(&d, &lab.samples.error_counts)
            .unwrap()
            .output;
        for (a, b) in lab.samples.unclipped_command_v.iter().zip(&expected) {
            assert!((a - b).abs() < 1e-12 * b.abs().max(1.0), "{a} vs {b}");
        }
    }

    /// A controller designed for another sample time is refused, naming both.
    #[test]
    fn another_time_base_is_refused() {
        let lead = SampledController::new(brief::default_lead(), 0.02).unwrap();
        let e = evaluate_on_rig(
            &RigParameters::default(),
            &lead,
            &[0.0; 10],
            &EvaluationOptions::default(),
        )
        .unwrap_err();
        assert!(matches!(e, Error::TimeBaseMismatch { .. }), "{e}");
        let text = e.to_string();
        assert!(text.contains("0.02 s") && text.contains("0.04 s"), "{text}");
    }

    #[test]
    fn travel_is_measured_from_the_start() {
        let t = check_travel(&[10.0, 900.0, -1495.0, 1600.0], 1500.0);
        assert_eq!(t.peak_travel_counts, 1590.0);
        assert_eq!(t.first_exceeded_at_sample, Some(2));
        assert!(t.exceeded);
        assert!(!check_travel(&[0.0, 1500.0, -1500.0], 1500.0).exceeded);
    }

    #[test]
    fn bad_options_and_unstable_controllers_are_errors() {
        let rig = RigParameters::default();
        let lead = at_25_hz(Controller::Lead {
            a: -0.6,
            b: -0.92,
            k: 0.004,
        });
        let r = vec![100.0; 20];
        let bad = EvaluationOptions {
            travel_limit_counts: f64::NAN,
            ..EvaluationOptions::default()
        };
        assert!(evaluate_on_rig(&rig, &lead, &r, &bad).is_err());
        assert!(evaluate_on_rig(&rig, &lead, &[], &EvaluationOptions::default()).is_err());
        let unstable = at_25_hz(Controller::Lead {
            a: -1e100,
            b: 0.0,
            k: 1.0,
        });
        let e = evaluate_on_rig(&rig, &unstable, &r, &EvaluationOptions::default()).unwrap_err();
        assert!(e.to_string().contains("unstable"), "{e}");
    }
}
