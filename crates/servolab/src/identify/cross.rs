//! "The other ways round": the recommended structure fitted on each other experiment with a
//! varying input and validated on the rest ([`CrossFit`], run by [`crate::identify::identify`]
//! when [`crate::identify::CrossValidation::RecommendedStructure`] asks for it).

use serde::Serialize;

use crate::data::ExperimentSet;
use crate::error::Result;
use crate::identify::model::FittedModel;
use crate::identify::structure::{Method, Segment};
use crate::identify::validate::{self, Role, ValidationSettings, validate};
use crate::identify::{IdentifyOptions, closed_loop, fit_arx};

/// A fit of the recommended structure on one experiment, validated on the others.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CrossFit {
    /// The experiment it was fitted on.
    pub estimation_experiment: String,
    /// Its label.
    pub label: String,
    /// Against each other experiment.
    pub results: Vec<CrossResult>,
    /// Why the fit failed, if it did.
    pub failure: Option<String>,
}

/// One validation of a [`CrossFit`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CrossResult {
    /// The validation experiment.
    pub experiment: String,
    /// Simulation (position) fit, %.
    pub simulation_fit_pct: Option<f64>,
    /// Velocity fit, %.
    pub velocity_fit_pct: Option<f64>,
}

/// Fits `chosen`'s structure and method on each experiment with a varying input and validates
/// on every other experiment.
pub(crate) fn cross_fits(
    set: &ExperimentSet,
    chosen: &FittedModel,
    options: &IdentifyOptions,
    settings: ValidationSettings,
) -> Vec<CrossFit> {
    let t = set.sample_time_s();
    let settings = ValidationSettings {
        keep_traces: false,
        ..settings
    };
    let label = chosen.label();
    set.experiments()
        .iter()
        .filter(|e| validate::detect_step(e.input_v()).is_none())
        .map(|e| {
            let estimation_experiment = e.name().to_string();
            let fit = Segment::of(e, None).and_then(|seg| {
                let arx = fit_arx(&[seg], &chosen.structure, t)?;
                match chosen.method {
                    Method::Arx => Ok(arx),
                    Method::OutputError => {
                        closed_loop::refine(&[seg], &arx, &options.feedback, t, &options.oe)
                    }
                }
            });
            let results = fit.and_then(|fit| {
                set.experiments()
                    .iter()
                    .filter(|other| other.name() != e.name())
                    .filter_map(|other| Segment::of(other, None).ok())
                    .map(|seg| {
                        let v = validate(&fit, &seg, Role::Validation, settings)?;
                        Ok(CrossResult {
                            experiment: v.experiment,
                            simulation_fit_pct: v.simulation_fit_pct,
                            velocity_fit_pct: v.velocity_fit_pct,
                        })
                    })
                    .collect::<Result<Vec<_>>>()
            });
            match results {
                Ok(results) => CrossFit {
                    estimation_experiment,
                    label: label.clone(),
                    results,
                    failure: None,
                },
                Err(err) => CrossFit {
                    estimation_experiment,
                    label: label.clone(),
                    results: Vec::new(),
                    failure: Some(err.to_string()),
                },
            }
        })
        .collect()
}
