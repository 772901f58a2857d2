//! Part II on the virtual rig: each design run on the rig (the *measured* figures, and what its
//! estimate misses of the measurement) and on the ensemble of varied rigs.

use std::cell::RefCell;

use serde::Serialize;

use super::{ENSEMBLE_SATURATION_LIMIT, ENSEMBLE_SEEDS, ENSEMBLE_VARIATION, StateSpaceStage};
use crate::error::{Error, Result};
use crate::lab::evaluate::{EvaluationOptions, TravelCheck, evaluate_controller_on_rig};
use crate::lab::rig::RigParameters;
use crate::lti::Discrete;
use crate::simulate::{LoopController, LoopMetrics, LoopSamples};
use crate::statespace::controller::{ControllerState, StateSpaceController};
use crate::statespace::design::Design;
use crate::trajectory::Trajectory;

/// A Part II design's run on the rig.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StateSpaceLab {
    /// RMS error, peak command, saturation, chatter.
    pub metrics: LoopMetrics,
    /// The bumper check.
    pub travel: TravelCheck,
    /// Per-sample t, r, y, e, v, u.
    pub samples: LoopSamples,
    /// y(k) − H x̂(k) per sample: what the estimate misses of the measurement, counts.
    pub output_estimate_error_counts: Vec<f64>,
}

/// A design on the ensemble of varied rigs.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Ensemble {
    /// The variation, a fraction.
    pub variation_fraction: f64,
    /// The seeds, 1 … N.
    pub seeds: Vec<u64>,
    /// RMS error per seed, counts.
    pub rms_error_counts: Vec<f64>,
    /// Saturated fraction per seed.
    pub saturated_fraction: Vec<f64>,
    /// The median RMS, counts.
    pub median_rms_error_counts: f64,
}

impl Ensemble {
    /// Whether no rig of the ensemble clips more than [`ENSEMBLE_SATURATION_LIMIT`] of the
    /// samples.
    pub fn robust(&self) -> bool {
        self.saturated_fraction
            .iter()
            .all(|&s| s <= ENSEMBLE_SATURATION_LIMIT)
    }
}

/// A state-space controller that records its estimate's output H x̂(k) at every sample.
struct Recording<'a> {
    controller: &'a StateSpaceController,
    output_estimates: RefCell<Vec<f64>>,
}

impl LoopController<f64> for Recording<'_> {
    type State = ControllerState;
    fn start(&self) -> ControllerState {
        self.output_estimates.borrow_mut().clear();
        self.controller.start()
    }
    fn command(&self, s: &mut ControllerState, k: usize, r: f64, y: f64, applied: f64) -> f64 {
        let v = self.controller.command(s, k, r, y, applied);
        let h = &self.controller.design().plant.h;
        self.output_estimates.borrow_mut().push(h.dot(&s.estimate));
        v
    }
}

/// Runs a state-space design on `rig` over `reference` (the design must have an estimator: the
/// rig's state is not the controller's to read).
///
/// # Errors
/// A design without an estimator; a design at another sample time than the rig's; a failed rig
/// run.
pub fn evaluate_state_space_on_rig(
    rig: &RigParameters,
    design: &Design,
    reference: &Trajectory,
    options: &EvaluationOptions,
) -> Result<StateSpaceLab> {
    if design.estimator.is_none() {
        return Err(Error::StateSpaceDesign {
            reason: "a design without an estimator needs the plant's state, which a rig does not \
                     give; add an estimator"
                .into(),
        });
    }
    let controller = StateSpaceController::new(design, reference)?;
    let recording = Recording {
        controller: &controller,
        output_estimates: RefCell::new(Vec::new()),
    };
    let time_base = Discrete::new(design.plant.sample_time_s)?;
    let (metrics, travel, samples) = evaluate_controller_on_rig(
        rig,
        &recording,
        time_base,
        &reference.position_counts,
        options,
    )?;
    let estimates = recording.output_estimates.into_inner();
    let output_estimate_error_counts = samples
        .output_counts
        .iter()
        .zip(&estimates)
        .map(|(y, yhat)| y - yhat)
        .collect();
    Ok(StateSpaceLab {
        metrics,
        travel,
        samples,
        output_estimate_error_counts,
    })
}

/// The rig evaluation's options from the configuration (as Part I's lab stage).
pub fn evaluation_options(config: &crate::pipeline::RunConfig) -> EvaluationOptions {
    EvaluationOptions {
        command_limit_v: config.design.command_limit_v,
        travel_limit_counts: config.lab.travel_limit_counts,
    }
}

/// Every design on `rig` and on the rigs varied from it (the ensemble).
///
/// # Errors
/// A failed rig run; a rig that cannot be varied.
pub fn state_space_lab_stage(
    stage: &mut StateSpaceStage,
    rig: &RigParameters,
    reference: &Trajectory,
    options: &EvaluationOptions,
) -> Result<()> {
    let seeds: Vec<u64> = (1..=ENSEMBLE_SEEDS).collect();
    let varied: Vec<RigParameters> = seeds
        .iter()
        .map(|&seed| rig.vary(ENSEMBLE_VARIATION, seed))
        .collect::<Result<_>>()?;
    for d in &mut stage.designs {
        d.lab = Some(evaluate_state_space_on_rig(
            rig, &d.design, reference, options,
        )?);
        let mut rms = Vec::with_capacity(seeds.len());
        let mut saturated = Vec::with_capacity(seeds.len());
        for v in &varied {
            let run = evaluate_state_space_on_rig(v, &d.design, reference, options)?;
            rms.push(run.metrics.rms_error_counts);
            saturated.push(run.metrics.saturated_fraction);
        }
        d.ensemble = Some(Ensemble {
            variation_fraction: ENSEMBLE_VARIATION,
            median_rms_error_counts: median(&rms),
            seeds: seeds.clone(),
            rms_error_counts: rms,
            saturated_fraction: saturated,
        });
    }
    Ok(())
}

/// The median of a non-empty list (the mean of the middle two for an even count).
fn median(values: &[f64]) -> f64 {
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    let n = sorted.len();
    if n == 0 {
        return f64::NAN;
    }
    if n % 2 == 1 {
        sorted[n / 2]
    } else {
        0.5 * (sorted[n / 2 - 1] + sorted[n / 2])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_of_odd_and_even_lists() {
        assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&[4.0, 1.0, 3.0, 2.0]), 2.5);
    }
}
