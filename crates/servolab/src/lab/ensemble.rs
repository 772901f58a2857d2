//! An ensemble of rigs: the lab rig and seeded variations of it, and controllers run on every
//! one of them in parallel, so a design can be chosen by how it does on rigs it was not
//! identified on (the spread a lab's several benches show).
//!
//! The ensemble is the given rig first, then `count` rigs [`RigParameters::vary`]-ed from it by
//! up to ±`variation_fraction`, with the seeds `first_seed`, `first_seed + 1`, …
//! ([`EnsembleSpec`]). [`evaluate_on_ensemble`] runs every controller on every rig (one rayon
//! task per pair) and returns, per controller, the full run on the first rig and the figures
//! on every rig ([`EnsembleFigures`]). The robust figure is the worst case: the largest RMS
//! error over the rigs, and the largest share of saturated samples.
//!
//! ```
//! use servolab::controller::{Controller, SampledController};
//! use servolab::lab::ensemble::{EnsembleSpec, evaluate_on_ensemble};
//! use servolab::lab::{evaluate::EvaluationOptions, rig::RigParameters};
//! use servolab::trajectory::{build_trajectory, TrajectorySpec};
//! let r = build_trajectory(&TrajectorySpec::brief(), servolab::brief::time_base()).unwrap();
//! let lead = SampledController::on(Controller::Lead { a: -0.6, b: -0.92, k: 0.004 }, r.time_base);
//! let spec = EnsembleSpec { count: 2, variation_fraction: 0.2, first_seed: 1000 };
//! let runs = evaluate_on_ensemble(&RigParameters::default(), &spec, &[lead],
//!     &r.position_counts, &EvaluationOptions::default()).unwrap();
//! let (first, figures) = &runs[0];
//! assert_eq!(figures.rms_error_counts.len(), 3);
//! assert_eq!(figures.rms_error_counts[0], first.metrics.rms_error_counts);
//! assert!(figures.worst_rms_error_counts >= first.metrics.rms_error_counts);
//! ```

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::controller::SampledController;
use crate::error::Result;
use crate::lab::evaluate::{EvaluationOptions, LabEvaluation, evaluate_on_rig};
use crate::lab::rig::RigParameters;

/// Which rigs besides the lab rig a design is run on.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EnsembleSpec {
    /// Varied rigs besides the lab rig (0: the lab rig alone).
    pub count: usize,
    /// Each physical parameter varied by up to ± this fraction (0 … 0.5).
    pub variation_fraction: f64,
    /// The seed of the first varied rig; the others take the next seeds.
    pub first_seed: u64,
}

impl Default for EnsembleSpec {
    /// Four rigs varied by up to ±20 % (seeds 1000 … 1003, apart from the small seeds a user
    /// gives `--vary` runs): with the lab rig, five benches; 32 rig runs for the eight placed
    /// and tuned lab designs, in parallel.
    fn default() -> Self {
        EnsembleSpec {
            count: 4,
            variation_fraction: 0.2,
            first_seed: 1000,
        }
    }
}

impl EnsembleSpec {
    /// The seeds of the varied rigs, in order.
    pub fn seeds(&self) -> Vec<u64> {
        (0..self.count as u64)
            .map(|i| self.first_seed.wrapping_add(i))
            .collect()
    }

    /// The ensemble: `rig` first, then its variations.
    ///
    /// # Errors
    /// A variation fraction outside [0, 0.5]; a varied rig that fails validation.
    pub fn rigs(&self, rig: &RigParameters) -> Result<Vec<RigParameters>> {
        let mut rigs = vec![rig.clone()];
        for seed in self.seeds() {
            rigs.push(rig.vary(self.variation_fraction, seed)?);
        }
        Ok(rigs)
    }
}

/// One controller's figures on every rig of the ensemble, the lab rig first.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EnsembleFigures {
    /// The variation of the varied rigs, ± fraction.
    pub variation_fraction: f64,
    /// The seeds of the varied rigs (the lab rig has none).
    pub seeds: Vec<u64>,
    /// RMS error on each rig, counts.
    pub rms_error_counts: Vec<f64>,
    /// Share of saturated samples on each rig.
    pub saturated_fraction: Vec<f64>,
    /// Whether the beam hit the bumpers on each rig.
    pub hit_bumpers: Vec<bool>,
    /// The robust figure: the largest RMS error over the rigs, counts.
    pub worst_rms_error_counts: f64,
    /// The largest share of saturated samples over the rigs.
    pub max_saturated_fraction: f64,
}

impl EnsembleFigures {
    fn of(spec: &EnsembleSpec, runs: &[LabEvaluation]) -> Self {
        let rms: Vec<f64> = runs.iter().map(|l| l.metrics.rms_error_counts).collect();
        let saturated: Vec<f64> = runs.iter().map(|l| l.metrics.saturated_fraction).collect();
        EnsembleFigures {
            variation_fraction: spec.variation_fraction,
            seeds: spec.seeds(),
            worst_rms_error_counts: rms.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            max_saturated_fraction: saturated.iter().copied().fold(0.0, f64::max),
            rms_error_counts: rms,
            saturated_fraction: saturated,
            hit_bumpers: runs.iter().map(|l| l.travel.exceeded).collect(),
        }
    }

    /// The rig's name for a sentence: "the lab rig" (index 0) or "varied rig 2 (seed 1001)".
    pub fn rig_name(&self, index: usize) -> String {
        match index.checked_sub(1).and_then(|i| self.seeds.get(i)) {
            None => "the lab rig".into(),
            Some(seed) => format!("varied rig {index} (seed {seed})"),
        }
    }
}

/// Every controller on every rig of the ensemble ([`EnsembleSpec::rigs`] of `rig`), in
/// parallel: per controller, its full run on `rig` and its figures on the ensemble.
///
/// # Errors
/// As [`evaluate_on_rig`] on any rig; a bad ensemble ([`EnsembleSpec::rigs`]).
pub fn evaluate_on_ensemble(
    rig: &RigParameters,
    spec: &EnsembleSpec,
    controllers: &[SampledController],
    reference_counts: &[f64],
    options: &EvaluationOptions,
) -> Result<Vec<(LabEvaluation, EnsembleFigures)>> {
    let rigs = spec.rigs(rig)?;
    let jobs: Vec<(usize, usize)> = (0..controllers.len())
        .flat_map(|c| (0..rigs.len()).map(move |r| (c, r)))
        .collect();
    let runs: Vec<LabEvaluation> = jobs
        .par_iter()
        .map(|&(c, r)| evaluate_on_rig(&rigs[r], &controllers[c], reference_counts, options))
        .collect::<Result<_>>()?;
    Ok(runs
        .chunks(rigs.len())
        .map(|per_rig| (per_rig[0].clone(), EnsembleFigures::of(spec, per_rig)))
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::controller::Controller;

    /// The figures on each rig are the ones a run on that rig alone gives (an independent,
    /// serial evaluation), and the worst case is their largest.
    #[test]
    fn ensemble_figures_are_the_single_runs() {
        let spec = EnsembleSpec {
            count: 3,
            variation_fraction: 0.2,
            first_seed: 7,
        };
        let base = RigParameters::default();
        let c = SampledController::new(
            Controller::Lead {
                a: -0.5,
                b: -0.95,
                k: 0.01,
            },
            0.04,
        )
        .unwrap();
        let r: Vec<f64> = (0..60).map(|k| if k < 10 { 0.0 } else { 300.0 }).collect();
        let o = EvaluationOptions::default();
        let runs = evaluate_on_ensemble(&base, &spec, &[c, c], &r, &o).unwrap();
        assert_eq!(runs.len(), 2);
        let (first, f) = &runs[1];
        assert_eq!(f.seeds, vec![7, 8, 9]);
        for (i, seed) in [None, Some(7), Some(8), Some(9)].into_iter().enumerate() {
            let rig = seed.map_or(base.clone(), |s| base.vary(0.2, s).unwrap());
            let alone = evaluate_on_rig(&rig, &c, &r, &o).unwrap();
            assert_eq!(f.rms_error_counts[i], alone.metrics.rms_error_counts);
            assert_eq!(f.saturated_fraction[i], alone.metrics.saturated_fraction);
            if i == 0 {
                assert_eq!(first, &alone);
            }
        }
        let largest = f.rms_error_counts.iter().copied().fold(0.0, f64::max);
        assert_eq!(f.worst_rms_error_counts, largest);
        assert!(
            f.rms_error_counts[1..]
                .iter()
                .all(|&x| x != f.rms_error_counts[0])
        );
        assert_eq!(f.rig_name(0), "the lab rig");
        assert_eq!(f.rig_name(2), "varied rig 2 (seed 8)");
    }

    #[test]
    fn a_bad_variation_is_an_error() {
        let spec = EnsembleSpec {
            variation_fraction: 0.9,
            ..EnsembleSpec::default()
        };
        assert!(spec.rigs(&RigParameters::default()).is_err());
        let none = EnsembleSpec {
            count: 0,
            ..EnsembleSpec::default()
        };
        assert_eq!(none.rigs(&RigParameters::default()).unwrap().len(), 1);
    }
}
