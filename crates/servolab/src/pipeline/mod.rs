//! The whole job in one call: data → identification → trajectory → designs → predicted RMS →
//! lab evaluation → controller files, as `servolab run` does it.
//!
//! [`run_pipeline`] computes everything and writes nothing: the caller gets one [`RunResult`]
//! (plain data, `Serialize`) and the bytes of every output file ([`RunResult::outputs`]), and
//! writes them only once all of it has succeeded, so a failure leaves no half-written outputs.
//!
//! The stages, in the order of the brief's semester report:
//!
//! 1. **Data.** The user's file ([`config::DataConfig::file`], MAT or CSV), or the virtual rig's
//!    identification experiments (random binary, random normal, a 1.5 V step), which are written
//!    to MAT bytes and read back, so they travel the same path as a user's `data.mat`. The rig's
//!    parameters go to a sidecar, never into the data.
//! 2. **Identification** ([`crate::identify`]) of every order and variant, and the recommended
//!    (or chosen) model. The tuners' model set is that model plus, with
//!    [`config::ModelSetChoice::Validated`], the other sensible models within the rule's tolerance.
//! 3. **Trajectory** and its Fourier content; the suggested ωn is the pole-placement target's
//!    default.
//! 4. **Designs**: pole placement for every form in `design.forms` (P and PI as the brief's
//!    counter-examples), automatic tuning for `design.tuned_forms`, each evaluated on the chosen
//!    model (margins, Bode, step, root locus, the trajectory run: the *predicted* RMS). The tuned
//!    forms go smallest first (PD, lead, PID, PIDlead); each tuner refines, besides its global
//!    stage's best, the form's pole-placement design and the tuned designs of the forms it
//!    contains ([`Controller::embed_in`], the integrator-cancelling zero at z = 1 − 10⁻⁴), so a
//!    PIDlead is no worse than the lead inside it (up to the tuner's gain back-off of a start).
//! 5. **Lab**: every design on the virtual rig ([`crate::lab`]): the *measured* RMS. Only this
//!    stage and the data stage see the rig; identification and design see data and models.
//!
//! The submitted controller of each form (the tuned design when there is one, else the
//! pole-placement design) is written as `<initials><type>.m`.
//!
//! Same configuration, same results: every stage is deterministic, and nothing time- or
//! machine-dependent enters the results.

pub mod config;

use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::closed_loop::LoopOptions;
use crate::controller::{Controller, ControllerKind};
use crate::data::ExperimentSet;
use crate::data::mat::{MatCompression, read_mat, write_seed_mat};
use crate::design::analytic::{AnalyticDesign, design};
use crate::design::bandwidth::{ContentFractions, TrajectoryBandwidth, trajectory_bandwidth};
use crate::design::evaluate::{DesignEvaluation, evaluate_design};
use crate::design::root_locus::{RootLocus, RootLocusOptions, root_locus};
use crate::design::targets::{PoleTarget, ZPlaneGrid, default_z_plane_grid};
use crate::design::tune::{Progress as TuneProgress, TuneOptions, TuneResult, tune};
use crate::error::{Error, Result};
use crate::export::controller_files::{DesignFile, DesignMethod, MFile};
use crate::export::model_file::{ModelFile, ModelSource};
use crate::identify::structure::{DataSelection, Variant};
use crate::identify::{Identification, IdentifyOptions, OrderRange, identify};
use crate::lab::evaluate::{EvaluationOptions, LabEvaluation, evaluate_on_rig};
use crate::lab::experiment::{ExperimentSidecar, run_lab_experiments};
use crate::lab::rig::RigParameters;
use crate::lti::{Discrete, TransferFunction};
use crate::trajectory::{Trajectory, build_trajectory};

pub use config::RunConfig;

/// Reports which stage the pipeline is in (the CLI draws it; tuners report their own steps).
pub trait Progress: TuneProgress {
    /// A stage starts.
    fn stage(&self, _name: &str) {}
}

/// No progress reports.
#[derive(Debug, Clone, Copy, Default)]
pub struct Quiet;
impl TuneProgress for Quiet {}
impl Progress for Quiet {}

/// Where the data came from.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum DataSource {
    /// The virtual rig's experiments (the sidecar records seed, variation and parameters).
    Rig {
        /// The record written beside the data.
        sidecar: Box<ExperimentSidecar>,
    },
    /// The user's file.
    File {
        /// The file as given.
        path: PathBuf,
    },
}

/// What rig the lab figures come from.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum LabRig {
    /// The rig that produced the data: predicted against measured is an honest comparison.
    DataRig,
    /// A generic rig (the user's data came from other hardware): indicative only.
    Generic,
}

/// One design and its figures.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DesignOutcome {
    /// The form.
    pub kind: ControllerKind,
    /// Pole placement or tuning.
    pub method: DesignMethod,
    /// How it was reached, in words.
    pub rule: String,
    /// The predicted figures on the chosen model (Bode, margins, step, the trajectory run).
    pub predicted: DesignEvaluation,
    /// The root locus of the loop shape D(z)G(z)/K over the gain.
    pub root_locus: RootLocus,
    /// The tuner's summary (tuned designs).
    pub tuning: Option<TuningSummary>,
    /// The run on the virtual rig, when the lab stage ran.
    pub lab: Option<LabEvaluation>,
    /// Whether this is the submitted design of its form (the one in `<initials><type>.m`).
    pub submitted: bool,
}

/// A design that could not be made.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DesignFailure {
    /// The form.
    pub kind: ControllerKind,
    /// The method that failed.
    pub method: DesignMethod,
    /// Why, and what to try.
    pub reason: String,
}

/// What a tuner did.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TuningSummary {
    /// Candidates of the global stage.
    pub candidates_evaluated: usize,
    /// Of those, how many passed the cheap checks.
    pub candidates_passing_cheap_checks: usize,
    /// Objective RMS over the model set (worst case or mean), counts.
    pub objective_rms_error_counts: f64,
    /// RMS on each model of the set, counts.
    pub rms_per_model_counts: Vec<f64>,
    /// The RMS-versus-peak-|v| front of the global stage.
    pub pareto_front: Vec<crate::design::tune::ParetoPoint>,
}

/// A model of the tuners' set.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NamedModel {
    /// Its label in the identification table.
    pub label: String,
    /// G(z).
    pub plant: TransferFunction<Discrete>,
}

/// Everything `servolab run` computed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunResult {
    /// The configuration used.
    pub config: RunConfig,
    /// servolab's version.
    pub version: String,
    /// Where the data came from.
    pub data_source: DataSource,
    /// The experiments.
    pub data: ExperimentSet,
    /// Every identified model, the table and the recommendation.
    pub identification: Identification,
    /// The chosen model, as written to `model.json`.
    pub model: ModelFile,
    /// The tuners' model set (the chosen model first).
    pub model_set: Vec<NamedModel>,
    /// The reference.
    pub trajectory: Trajectory,
    /// Its Fourier content and suggested ωn.
    pub bandwidth: TrajectoryBandwidth,
    /// The pole-placement target.
    pub target: PoleTarget,
    /// The z-plane ζ/ωn grid for the root-locus plots.
    pub z_plane_grid: ZPlaneGrid,
    /// Every design, in the order of `design.forms`, pole placement before tuning.
    pub designs: Vec<DesignOutcome>,
    /// Designs that could not be made (a tuner that found no candidate meeting the constraints).
    pub failures: Vec<DesignFailure>,
    /// The rig of the lab figures (`None` when the lab stage did not run).
    pub lab_rig: Option<LabRig>,
}

/// An output file: its path relative to the output folder and its bytes.
#[derive(Debug, Clone, PartialEq)]
pub struct OutputFile {
    /// Relative path, e.g. `controllers/sllead.m`.
    pub relative_path: PathBuf,
    /// Contents.
    pub bytes: Vec<u8>,
}

/// Runs the whole job (module doc).
pub fn run_pipeline(config: &RunConfig, progress: &dyn Progress) -> Result<RunResult> {
    config.validate()?;
    progress.stage("data");
    let (data_source, data, data_rig) = load_data(config)?;
    let t = data.sample_time_s();

    progress.stage("identification");
    let identification = identify(&data, &identify_options(config))?;
    let (model, model_set) = choose_models(config, &identification)?;
    let plant = model.plant.clone();

    progress.stage("trajectory");
    let trajectory = build_trajectory(&crate::trajectory::TrajectorySpec {
        sample_time_s: t,
        ..config.trajectory.clone()
    })?;
    let bandwidth =
        trajectory_bandwidth(&trajectory.position_counts, t, ContentFractions::default())?;
    let target = PoleTarget::new(
        config.design.damping_ratio,
        config
            .design
            .natural_frequency_rad_s
            .unwrap_or(bandwidth.suggested_natural_frequency_rad_s),
    )?;
    let loop_options = LoopOptions {
        command_limit_v: config.design.command_limit_v,
        ..LoopOptions::default()
    };
    let reference = &trajectory.position_counts;

    let mut analytic = Vec::new();
    for &kind in &config.design.forms {
        progress.stage(&format!("design: {kind} by pole placement"));
        let a = design(&plant, kind, &target)?;
        let outcome = outcome_of_analytic(&plant, &a, reference, &loop_options)?;
        analytic.push((a, outcome));
    }
    // Tuned forms smallest first, so that each can start from the tuned designs of the forms it
    // contains (Controller::embed_in): a PIDlead is no worse than the lead it contains.
    let mut to_tune: Vec<ControllerKind> = config
        .design
        .forms
        .iter()
        .copied()
        .filter(|k| config.design.tuned_forms.contains(k))
        .collect();
    to_tune.sort_by_key(|k| nesting_rank(*k));
    let models: Vec<_> = model_set.iter().map(|m| m.plant.clone()).collect();
    let mut tuned: Vec<(
        ControllerKind,
        std::result::Result<DesignOutcome, DesignFailure>,
    )> = Vec::new();
    for kind in to_tune {
        progress.stage(&format!("design: {kind} tuned"));
        let own = analytic
            .iter()
            .find(|(a, _)| a.kind == kind)
            .map(|(a, _)| a.controller);
        let smaller = tuned
            .iter()
            .filter_map(|(_, t)| t.as_ref().ok())
            .filter_map(|d| {
                d.predicted
                    .controller
                    .embed_in(kind, WARM_START_INTEGRATOR_OFFSET)
            });
        let candidates: Vec<Controller> = own.into_iter().chain(smaller).collect();
        let options = tune_options(
            config,
            kind,
            &plant,
            reference,
            &candidates,
            &models,
            &loop_options,
        )?;
        let outcome = match tune(&models, reference, &loop_options, &options, progress) {
            Ok(result) => Ok(outcome_of_tuned(&plant, &result, reference, &loop_options)?),
            // A form the tuner cannot satisfy is a finding of the run, not its end.
            Err(e @ Error::NoFeasibleDesign { .. }) => Err(DesignFailure {
                kind,
                method: DesignMethod::Tuned,
                reason: e.to_string(),
            }),
            Err(e) => return Err(e),
        };
        tuned.push((kind, outcome));
    }
    // Designs and failures in the configured order of the forms, each form's tuned design after
    // its pole-placement one.
    let mut designs = Vec::new();
    let mut failures = Vec::new();
    for (a, outcome) in analytic {
        designs.push(outcome);
        if let Some(i) = tuned.iter().position(|(k, _)| *k == a.kind) {
            match tuned.remove(i).1 {
                Ok(d) => designs.push(d),
                Err(f) => failures.push(f),
            }
        }
    }
    mark_submitted(&mut designs);

    let lab_rig = lab_rig_choice(config, &data_source);
    if let Some(which) = &lab_rig {
        progress.stage("lab evaluation");
        let rig = match (which, &data_rig) {
            (LabRig::DataRig, Some(rig)) => rig.clone(),
            _ => generic_rig(config)?,
        };
        let options = EvaluationOptions {
            command_limit_v: config.design.command_limit_v,
            travel_limit_counts: config.lab.travel_limit_counts,
        };
        for d in &mut designs {
            d.lab = Some(evaluate_on_rig(
                &rig,
                &d.predicted.controller,
                reference,
                &options,
            )?);
        }
    }

    Ok(RunResult {
        config: config.clone(),
        version: env!("CARGO_PKG_VERSION").into(),
        data_source,
        data,
        identification,
        model,
        model_set,
        trajectory,
        bandwidth,
        target,
        z_plane_grid: default_z_plane_grid(t)?,
        designs,
        failures,
        lab_rig,
    })
}

/// The data and, when the rig produced it, the rig's parameters (kept from identification).
fn load_data(config: &RunConfig) -> Result<(DataSource, ExperimentSet, Option<RigParameters>)> {
    if let Some(path) = &config.data.file {
        let set = crate::data::load_experiment_file(path).map_err(|e| match e {
            e @ Error::Io { .. } => e,
            e => Error::InFile {
                path: path.clone(),
                source: Box::new(e),
            },
        })?;
        return Ok((DataSource::File { path: path.clone() }, set, None));
    }
    let base = generic_rig(config)?;
    let lab = run_lab_experiments(&base, config.data.seed, config.data.vary)?;
    // Through MAT bytes and back: the same conversions as a user's data.mat.
    let bytes = write_seed_mat(&lab.set, MatCompression::None)?;
    let set = read_mat(&bytes)?.to_experiment_set()?;
    let rig = lab.sidecar.rig.clone();
    Ok((
        DataSource::Rig {
            sidecar: Box::new(lab.sidecar),
        },
        set,
        Some(rig),
    ))
}

/// The default rig, or the configured rig file.
fn generic_rig(config: &RunConfig) -> Result<RigParameters> {
    match &config.data.rig {
        Some(path) => RigParameters::read(path),
        None => Ok(RigParameters::default()),
    }
}

fn identify_options(config: &RunConfig) -> IdentifyOptions {
    let id = &config.identify;
    let defaults = IdentifyOptions::default();
    IdentifyOptions {
        orders: OrderRange {
            lowest: id.min_order,
            highest: id.max_order,
        },
        estimation: Some(DataSelection::experiment(id.estimation.clone())),
        rule: crate::identify::select::SelectionRule {
            tolerance_pct: id.tolerance_pct,
        },
        choice: id.choose.clone(),
        // The report plots the chosen model's traces only.
        traces: crate::identify::Traces::Recommended,
        ..defaults
    }
}

/// The chosen model (as a model file) and the tuners' model set, the chosen model first.
fn choose_models(config: &RunConfig, id: &Identification) -> Result<(ModelFile, Vec<NamedModel>)> {
    let chosen = id.recommended();
    let plant = chosen.fit.plant.clone();
    let source = ModelSource {
        method: chosen.fit.method.short_name().into(),
        order: chosen.fit.structure.order,
        integrator_imposed: chosen.fit.structure.variant == Variant::IntegratorImposed,
        experiment: Some(id.estimation_experiments.join(", ")),
        data_file: config.data.file.as_ref().map(|p| p.display().to_string()),
    };
    let description = format!("{} — {}", chosen.label, id.recommendation.explanation);
    let model = ModelFile::new(description, plant.clone(), Some(source))?;
    let mut set = vec![NamedModel {
        label: chosen.label.clone(),
        plant,
    }];
    if config.design.model_set == config::ModelSetChoice::Validated {
        let threshold = id.recommendation.threshold_pct;
        for m in &id.models {
            if set.len() >= 4 {
                break;
            }
            let passes = m.physical.sensible
                && m.label != chosen.label
                && matches!((m.score_pct, threshold), (Some(s), Some(t)) if s >= t);
            if passes && m.fit.plant.is_strictly_proper() {
                set.push(NamedModel {
                    label: m.label.clone(),
                    plant: m.fit.plant.clone(),
                });
            }
        }
    }
    Ok((model, set))
}

/// Offset δ of the integrator-cancelling zero of a warm start (Controller::embed_in).
const WARM_START_INTEGRATOR_OFFSET: f64 = 1e-4;

/// Forms in an order where every form comes after the forms it contains.
fn nesting_rank(kind: ControllerKind) -> u8 {
    match kind {
        ControllerKind::P => 0,
        ControllerKind::Pd => 1,
        ControllerKind::Pi => 2,
        ControllerKind::Lead => 3,
        ControllerKind::Pid => 4,
        ControllerKind::PidLead => 5,
    }
}

#[allow(clippy::too_many_arguments)]
fn tune_options(
    config: &RunConfig,
    kind: ControllerKind,
    plant: &TransferFunction<Discrete>,
    reference: &[f64],
    starts: &[Controller],
    models: &[TransferFunction<Discrete>],
    loop_options: &LoopOptions,
) -> Result<TuneOptions> {
    let mut options = TuneOptions::for_plant(kind, plant, reference)?;
    options.candidates = config.design.candidates;
    options.seed = config.design.seed;
    options.robustness = config.design.robustness;
    options.constraints = config.design.constraints;
    // Refine the pole-placement design and the warm starts too, those stable on every model.
    let stable_everywhere = |start: &Controller| {
        models.iter().all(|g| {
            crate::closed_loop::LoopKernel::new(g, start, loop_options).is_ok()
                && start
                    .transfer_function(g.sample_time_s())
                    .and_then(|d| d.series(g))
                    .and_then(|l| l.unity_feedback())
                    .and_then(|t| t.poles())
                    .is_ok_and(|p| p.iter().all(|z| z.norm() < 1.0))
        })
    };
    for start in starts {
        if start.kind() == kind && stable_everywhere(start) && !options.starts.contains(start) {
            options.starts.push(*start);
        }
    }
    Ok(options)
}

fn outcome_of_analytic(
    plant: &TransferFunction<Discrete>,
    a: &AnalyticDesign,
    reference: &[f64],
    options: &LoopOptions,
) -> Result<DesignOutcome> {
    Ok(DesignOutcome {
        kind: a.kind,
        method: DesignMethod::Analytic,
        rule: format!(
            "pole placement at ζ = {:.3}, ωn = {:.3} rad/s: {}",
            a.target.damping_ratio, a.target.natural_frequency_rad_s, a.rule
        ),
        predicted: evaluate_design(plant, &a.controller, reference, options)?,
        root_locus: locus_of(plant, &a.controller)?,
        tuning: None,
        lab: None,
        submitted: false,
    })
}

fn outcome_of_tuned(
    plant: &TransferFunction<Discrete>,
    tuned: &TuneResult,
    reference: &[f64],
    options: &LoopOptions,
) -> Result<DesignOutcome> {
    let score = &tuned.best_score;
    Ok(DesignOutcome {
        kind: tuned.kind,
        method: DesignMethod::Tuned,
        rule: format!(
            "tuned: lowest {} RMS over {} model(s) of {} candidates, then COBYLA, subject to the \
             constraints",
            match tuned.options.robustness {
                crate::design::tune::Robustness::WorstCase => "worst-case",
                crate::design::tune::Robustness::Mean => "mean",
            },
            score.rms_per_model_counts.len(),
            tuned.candidates_evaluated
        ),
        predicted: evaluate_design(plant, &tuned.best, reference, options)?,
        root_locus: locus_of(plant, &tuned.best)?,
        tuning: Some(TuningSummary {
            candidates_evaluated: tuned.candidates_evaluated,
            candidates_passing_cheap_checks: tuned.candidates_passing_cheap_checks,
            objective_rms_error_counts: score.rms_error_counts,
            rms_per_model_counts: score.rms_per_model_counts.clone(),
            pareto_front: tuned.pareto_front.clone(),
        }),
        lab: None,
        submitted: false,
    })
}

fn locus_of(plant: &TransferFunction<Discrete>, controller: &Controller) -> Result<RootLocus> {
    let shape = controller
        .unit_gain_transfer_function(plant.sample_time_s())?
        .series(plant)?;
    root_locus(&shape, &RootLocusOptions::default())
}

/// The submitted design of each form: the tuned one when there is one, else pole placement.
fn mark_submitted(designs: &mut [DesignOutcome]) {
    for kind in ControllerKind::ALL {
        let tuned = designs
            .iter()
            .position(|d| d.kind == kind && d.method == DesignMethod::Tuned);
        let analytic = designs
            .iter()
            .position(|d| d.kind == kind && d.method == DesignMethod::Analytic);
        if let Some(i) = tuned.or(analytic) {
            designs[i].submitted = true;
        }
    }
}

fn lab_rig_choice(config: &RunConfig, source: &DataSource) -> Option<LabRig> {
    use config::LabEvaluation::*;
    match (config.lab.evaluate, source) {
        (Never, _) => None,
        (Auto, DataSource::File { .. }) => None,
        (Auto | Always, DataSource::Rig { .. }) => Some(LabRig::DataRig),
        (Always, DataSource::File { .. }) => Some(LabRig::Generic),
    }
}

impl RunResult {
    /// The output files: data (rig runs only), model, controller and design files, summary.
    /// The HTML report is rendered by the report crate and added by the caller.
    pub fn outputs(&self) -> Result<Vec<OutputFile>> {
        let mut files = Vec::new();
        if let DataSource::Rig { sidecar } = &self.data_source {
            files.push(OutputFile {
                relative_path: "data.mat".into(),
                bytes: write_seed_mat(&self.data, MatCompression::None)?,
            });
            files.push(OutputFile {
                relative_path: "data.rig.json".into(),
                bytes: sidecar.to_json().into_bytes(),
            });
        }
        files.push(OutputFile {
            relative_path: "model.json".into(),
            bytes: self.model.to_json().into_bytes(),
        });
        let t = self.data.sample_time_s();
        for d in &self.designs {
            let rms = d.predicted.rms_error_counts;
            if d.submitted {
                let name = MFile::file_name(&self.config.initials, d.kind)?;
                files.push(OutputFile {
                    relative_path: Path::new("controllers").join(name),
                    bytes: MFile::new(d.predicted.controller, rms)
                        .to_text(t)
                        .into_bytes(),
                });
            }
            let (Some(rms), Some(peak), Some(chatter)) =
                (rms, d.predicted.peak_command_v, d.predicted.chatter_v)
            else {
                continue; // a diverged design has no figures to record
            };
            let file = DesignFile::new(
                d.predicted.controller,
                d.method,
                self.model.plant.clone(),
                (rms, peak, chatter),
                d.rule.clone(),
            );
            let method = match d.method {
                DesignMethod::Analytic => "analytic",
                DesignMethod::Tuned => "tuned",
            };
            files.push(OutputFile {
                relative_path: Path::new("designs").join(format!("{}-{method}.json", d.kind)),
                bytes: file.to_json().into_bytes(),
            });
        }
        files.push(OutputFile {
            relative_path: "summary.json".into(),
            bytes: self.summary_json()?.into_bytes(),
        });
        Ok(files)
    }

    /// The summary table, one row per design.
    pub fn summary(&self) -> Summary {
        let rows = self
            .designs
            .iter()
            .map(|d| SummaryRow {
                kind: d.kind,
                method: d.method,
                submitted: d.submitted,
                parameters: d
                    .predicted
                    .controller
                    .parameters()
                    .into_iter()
                    .map(|(n, v)| (n.to_string(), v))
                    .collect(),
                predicted_rms_error_counts: d.predicted.rms_error_counts,
                lab_rms_error_counts: d.lab.as_ref().map(|l| l.metrics.rms_error_counts),
                predicted_peak_command_v: d.predicted.peak_command_v,
                lab_peak_command_v: d.lab.as_ref().map(|l| l.metrics.peak_command_v),
                gain_margin_db: d.predicted.margins.gain_margin.map(|g| g.gain_margin_db),
                phase_margin_deg: d.predicted.margins.phase_margin.map(|p| p.phase_margin_deg),
                closed_loop_stable: d.predicted.margins.closed_loop_stable,
                lab_hit_bumpers: d.lab.as_ref().map(|l| l.travel.exceeded),
            })
            .collect();
        Summary {
            format: "servolab-summary".into(),
            version: 1,
            servolab: self.version.clone(),
            data: match &self.data_source {
                DataSource::Rig { sidecar } => format!(
                    "virtual rig experiments (seed {}, variation ±{})",
                    sidecar.seed, sidecar.variation_fraction
                ),
                DataSource::File { path } => format!("file {}", path.display()),
            },
            model: self.identification.recommended().label.clone(),
            model_plant: self.model.plant.clone(),
            lab_rig: self.lab_rig.clone(),
            designs: rows,
            failures: self.failures.clone(),
        }
    }

    /// `summary.json`'s text (pretty, ending with a newline, byte-identical for the same run).
    pub fn summary_json(&self) -> Result<String> {
        let mut text =
            serde_json::to_string_pretty(&self.summary()).map_err(|e| Error::Numerical {
                operation: "summary".into(),
                reason: e.to_string(),
            })?;
        text.push('\n');
        Ok(text)
    }
}

/// `summary.json`: what each design predicts and what the lab measured.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// Always `servolab-summary`.
    pub format: String,
    /// Always 1.
    pub version: u32,
    /// servolab's version.
    pub servolab: String,
    /// Where the data came from.
    pub data: String,
    /// The chosen model's label.
    pub model: String,
    /// The chosen model.
    pub model_plant: TransferFunction<Discrete>,
    /// The rig of the lab figures.
    pub lab_rig: Option<LabRig>,
    /// One row per design.
    pub designs: Vec<SummaryRow>,
    /// The designs that could not be made (a tuner that found nothing feasible), with why.
    pub failures: Vec<DesignFailure>,
}

/// One design in the summary.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SummaryRow {
    /// The form.
    pub kind: ControllerKind,
    /// Pole placement or tuning.
    pub method: DesignMethod,
    /// Whether it is in `<initials><type>.m`.
    pub submitted: bool,
    /// Parameters, by name.
    pub parameters: Vec<(String, f64)>,
    /// Predicted RMS error on the chosen model, counts (`None`: the loop diverged).
    pub predicted_rms_error_counts: Option<f64>,
    /// RMS error on the rig, counts.
    pub lab_rms_error_counts: Option<f64>,
    /// Predicted peak |v|, volts.
    pub predicted_peak_command_v: Option<f64>,
    /// Peak |v| on the rig, volts.
    pub lab_peak_command_v: Option<f64>,
    /// Minimum gain margin, dB (`None`: infinite).
    pub gain_margin_db: Option<f64>,
    /// Minimum phase margin, degrees (`None`: no crossover).
    pub phase_margin_deg: Option<f64>,
    /// Whether the linear closed loop is stable.
    pub closed_loop_stable: bool,
    /// Whether the beam hit the bumpers on the rig.
    pub lab_hit_bumpers: Option<bool>,
}
