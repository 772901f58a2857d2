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
//! 2. **Identification** ([`crate::identify`](mod@crate::identify)) of every order and variant, and the recommended
//!    (or chosen) model. The tuners' model set is that model plus, with
//!    [`config::ModelSetChoice::Validated`], the other sensible models within the rule's tolerance.
//! 3. **Trajectory** and its Fourier content; the suggested ωn is the pole-placement target's
//!    default.
//! 4. **Designs**: pole placement for every form in `design.forms` (P and PI as the brief's
//!    counter-examples), automatic tuning for `design.tuned_forms`, each evaluated on the chosen
//!    model (margins, Bode, step, root locus, the trajectory run: the *predicted* RMS). The tuned
//!    forms' global stages run at once; then each tuner refines, besides its global stage's best,
//!    the form's pole-placement design and the tuned designs of the forms it contains, so the
//!    refinements go in waves (PD; lead and PID; PIDlead) ([`stages::design_stage`]). A smaller
//!    form's design is written in the larger form ([`crate::controller::Controller::embed_in`],
//!    with the integrator-cancelling zero at z = 1 − 10⁻⁴), so a
//!    PIDlead is no worse than the lead inside it (up to the tuner's gain back-off of a start).
//! 5. **Lab**: every design on the virtual rig ([`crate::lab`]): the *measured* RMS. Only this
//!    stage and the data stage see the rig; identification and design see data and models.
//!
//! The submitted controller of each form is written as `<initials><type>.m`: after the lab
//! stage, the placed or tuned design with the lowest worst-case RMS over the lab rig and its
//! varied rigs among those meeting every design constraint ([`stages::choose_on_rig`]); without a
//! rig, the tuned design when there is one, else the pole-placement design.
//!
//! Same configuration, same results: every stage is deterministic, and nothing time- or
//! machine-dependent enters the results.

pub mod config;
pub mod counter_examples;
pub mod stages;
pub mod state_space;

use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::controller::ControllerKind;
use crate::data::ExperimentSet;
use crate::data::mat::{MatCompression, read_mat, write_seed_mat};
use crate::design::analytic::AnalyticDesign;
use crate::design::bandwidth::TrajectoryBandwidth;
use crate::design::evaluate::DesignEvaluation;
use crate::design::root_locus::RootLocus;
use crate::design::specs::{MissedSpec, SpecFigures, SpecLimits, missed_specs};
use crate::design::targets::{PoleTarget, ZPlaneGrid, default_z_plane_grid};
use crate::design::tune::Progress as TuneProgress;
use crate::design::verdict::hold_error_counts;
use crate::error::{Error, Result};
use crate::export::controller_files::{DesignFile, DesignMethod, MFile};
use crate::export::model_file::{ModelFile, ModelSource};
use crate::identify::structure::{DataSelection, Variant};
use crate::identify::{Identification, IdentifyOptions, OrderRange, identify};
use crate::lab::ensemble::EnsembleFigures;
use crate::lab::evaluate::LabEvaluation;
use crate::lab::experiment::{ExperimentSidecar, run_lab_experiments};
use crate::lab::rig::RigParameters;
use crate::lti::{Discrete, TransferFunction};
use crate::trajectory::Trajectory;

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
    /// The pole-placement details (placed designs).
    pub analytic: Option<AnalyticDesign>,
    /// The tuner's summary (tuned designs).
    pub tuning: Option<TuningSummary>,
    /// The run on the virtual rig, when the lab stage ran.
    pub lab: Option<LabEvaluation>,
    /// The figures on the lab rig and its varied rigs (`[lab.ensemble]`) that the submitted
    /// design of each form is chosen by, when the lab stage ran.
    pub ensemble: Option<EnsembleFigures>,
    /// Whether this is the submitted design of its form (the one in `<initials><type>.m`).
    pub submitted: bool,
    /// The design judged as the tuners judge (every figure over the model set, against the
    /// run's constraints), placed designs too.
    pub score: Option<crate::design::tune::Score>,
    /// Why this design is or is not the submitted one of its form, in a sentence.
    pub choice: String,
    /// Whether this is one of the brief's counter-examples (shown to be rejected, never
    /// submitted).
    pub counter_example: bool,
}

impl DesignOutcome {
    /// The design's name in tables and captions: `lead (tuned)`, `pd (pole placement)`, and for
    /// a counter-example the damping it was placed at, `p (counter-example, ζ = 0.02)`.
    pub fn label(&self) -> String {
        format!("{} ({})", self.kind, self.method_label())
    }

    /// The method part of [`DesignOutcome::label`]: the method's name, or `counter-example,
    /// ζ = …` for a counter-example.
    pub fn method_label(&self) -> String {
        match (&self.analytic, self.counter_example) {
            (Some(a), true) => format!("counter-example, ζ = {:.2}", a.target.damping_ratio),
            (None, true) => "counter-example".into(),
            (_, false) => self.method.name().into(),
        }
    }

    /// The name figure files are made from: `lead tuned`, `p counter-example`.
    pub fn file_name_part(&self) -> String {
        if self.counter_example {
            format!("{} counter-example", self.kind)
        } else {
            format!("{} {}", self.kind, self.method.name())
        }
    }

    /// Every specification the design misses ([`crate::design::specs`]): stability, margins,
    /// chatter and peak |v| on the chosen model, Ms over the model set, and the saturation, the
    /// bumpers and the beam's travel on the rig (predicted when the design did not run on a rig).
    pub fn missed_specs(&self, limits: &SpecLimits, reference: &[f64]) -> Vec<MissedSpec> {
        let figures = SpecFigures::of_design(
            &self.predicted,
            self.score.as_ref(),
            self.lab.as_ref().map(|l| (l.metrics, l.travel.exceeded)),
            reference,
        );
        missed_specs(&figures, limits)
    }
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
    /// The best objective RMS of the global stage, before refinement, counts.
    pub global_best_rms_error_counts: f64,
    /// Objective evaluations of the local refinement.
    pub local_evaluations: usize,
    /// How the global stage sampled the box.
    pub sampling: crate::design::tune::Sampling,
    /// Its seed.
    pub seed: u64,
    /// Every figure of the best design over the model set.
    pub best_score: crate::design::tune::Score,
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
    /// The brief's counter-examples beside [`RunResult::designs`]: P at the target's ωn
    /// ([`stages::DesignStage::counter_examples`]); no files are written for them.
    pub counter_examples: Vec<DesignOutcome>,
    /// The rig of the lab figures (`None` when the lab stage did not run).
    pub lab_rig: Option<LabRig>,
    /// The lab rig's sample time, seconds (a generic rig takes the data's).
    pub lab_sample_time_s: Option<f64>,
    /// Part II: the state-space designs ([`state_space`]).
    pub state_space: state_space::StateSpaceStage,
}

/// The folder of the design files (`designs/<type>-<method>.json`), which a run writes as a
/// whole: files of an earlier run in it that this run does not write are not kept.
pub const DESIGNS_FOLDER: &str = "designs";

/// The folder of the lab files (`controllers/<initials><type>.m`, Part I's and Part II's),
/// which a run writes as a whole, as [`DESIGNS_FOLDER`]: a re-run with other initials or fewer
/// designs leaves no file that is not this run's.
pub const CONTROLLERS_FOLDER: &str = "controllers";

/// An output file: its path relative to the output folder and its bytes.
#[derive(Debug, Clone, PartialEq)]
pub struct OutputFile {
    /// Relative path, e.g. `controllers/sllead.m`.
    pub relative_path: PathBuf,
    /// Contents.
    pub bytes: Vec<u8>,
}

/// Runs the whole job (module doc): each stage is one call.
///
/// # Errors
/// A bad configuration, unreadable data, a failed identification, a trajectory that does not fit
/// the data's sample time, a design stage that fails for a reason other than an infeasible
/// tuning (which is recorded in [`RunResult::failures`]), a rig whose sample time is not the
/// designs'.
pub fn run_pipeline(config: &RunConfig, progress: &dyn Progress) -> Result<RunResult> {
    config.validate()?;
    progress.stage("data");
    let (data_source, data, data_rig) = load_data(config)?;
    progress.stage("identification");
    let identification = identify(&data, &identify_options(config))?;
    let (model, model_set) = choose_models(config, &identification)?;
    progress.stage("trajectory");
    let time_base = Discrete::new(data.sample_time_s())?;
    let reference = stages::reference_stage(config, time_base)?;
    let inputs = stages::DesignInputs {
        plant: &model.plant,
        models: model_set.iter().map(|m| m.plant.clone()).collect(),
        reference: &reference.trajectory.position_counts,
        target: reference.target,
        loop_options: stages::loop_options(config),
        load_step_v: identification.friction.coulomb_v.unwrap_or(0.0),
    };
    let mut stage = stages::design_stage(config, &inputs, progress)?;
    progress.stage("state-space design");
    let friction_v = identification.friction.coulomb_v;
    // State feedback acts on every state it is given: it is designed on the model with the beam
    // mode whenever the set holds one, so the mode is estimated, not excited blindly.
    let ss_model = identification
        .mode_model()
        .and_then(|m| model_set.iter().find(|s| s.label == m.label))
        .unwrap_or(&model_set[0]);
    let mut part_two = state_space::design_for_run(config, ss_model, friction_v, &reference);
    let lab_rig = lab_rig_choice(config, &data_source);
    let lab_sample_time_s = match &lab_rig {
        Some(which) => {
            progress.stage("lab evaluation");
            let rig = stages::lab_rig(config, which, data_rig, time_base)?;
            Some(lab_stages(
                config,
                &rig,
                &mut stage,
                &mut part_two,
                &reference,
            )?)
        }
        None => None,
    };
    counter_examples::explain_stage(
        &mut stage,
        &counter_examples::RunFacts {
            friction: &identification.friction,
            trajectory: &config.trajectory,
            reference: inputs.reference,
            target_damping_ratio: reference.target.damping_ratio,
        },
    );
    Ok(RunResult {
        config: config.clone(),
        version: env!("CARGO_PKG_VERSION").into(),
        data_source,
        z_plane_grid: default_z_plane_grid(data.sample_time_s())?,
        data,
        identification,
        model,
        model_set,
        trajectory: reference.trajectory,
        bandwidth: reference.bandwidth,
        target: reference.target,
        designs: stage.designs,
        failures: stage.failures,
        counter_examples: stage.counter_examples,
        lab_rig,
        lab_sample_time_s,
        state_space: part_two,
    })
}

/// Every design, counter-example and Part II design on `rig`, the submitted designs chosen
/// there; the rig's sample time.
fn lab_stages(
    config: &RunConfig,
    rig: &RigParameters,
    stage: &mut stages::DesignStage,
    part_two: &mut state_space::StateSpaceStage,
    reference: &stages::ReferenceStage,
) -> Result<f64> {
    let counts = &reference.trajectory.position_counts;
    stages::lab_stage(config, rig, &mut stage.designs, counts)?;
    stages::lab_stage(config, rig, &mut stage.counter_examples, counts)?;
    stages::choose_on_rig(&mut stage.designs, &config.design.constraints);
    let options = state_space::evaluation_options(config);
    state_space::state_space_lab_stage(part_two, rig, &reference.trajectory, &options)?;
    Ok(rig.timing.sample_time_s)
}

/// The data and, when the rig produced it, the rig's parameters (kept from identification).
fn load_data(config: &RunConfig) -> Result<(DataSource, ExperimentSet, Option<RigParameters>)> {
    if let Some(path) = &config.data.file {
        let set = crate::data::load_experiment_file_with(path, &config.data.variables);
        let set = set.map_err(|e| match e {
            e @ Error::Io { .. } => e,
            e => Error::InFile {
                path: path.clone(),
                source: Box::new(e),
            },
        })?;
        config.identify.check_estimation(&set)?;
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
        label: Some(chosen.label.clone()),
        structure: Some(chosen.fit.structure.describe()),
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
        // The model that carries the beam mode, whenever the data show one, comes first.
        let mode = id.mode_model().filter(|m| m.label != chosen.label);
        for m in mode.into_iter().chain(&id.models) {
            if set.iter().any(|s| s.label == m.label) {
                continue;
            }
            if set.len() >= 4 {
                break;
            }
            let is_mode = mode.is_some_and(|x| x.label == m.label);
            let passes = m.physical.sensible
                && (is_mode || matches!((m.score_pct, threshold), (Some(s), Some(t)) if s >= t));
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
            // The lab implements lead, PD, PID and PIDlead; P and PI are counter-examples.
            if d.submitted && stages::is_lab_form(d.kind) {
                let name = MFile::file_name(&self.config.initials, d.kind)?;
                files.push(OutputFile {
                    relative_path: Path::new(CONTROLLERS_FOLDER).join(name),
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
            files.push(OutputFile {
                relative_path: Path::new(DESIGNS_FOLDER).join(format!(
                    "{}-{}.json",
                    d.kind,
                    d.method.file_name_part()
                )),
                bytes: file.to_json().into_bytes(),
            });
        }
        for d in &self.state_space.designs {
            let text =
                crate::statespace::mfile::to_text(&d.design, d.predicted.metrics.rms_error_counts);
            files.push(OutputFile {
                relative_path: Path::new(CONTROLLERS_FOLDER).join(&d.file_name),
                bytes: text.into_bytes(),
            });
        }
        files.push(OutputFile {
            relative_path: "summary.json".into(),
            bytes: self.summary_json()?.into_bytes(),
        });
        Ok(files)
    }

    /// A design's row of the summary.
    fn summary_row(&self, d: &DesignOutcome) -> SummaryRow {
        SummaryRow {
            kind: DesignKind::Form(d.kind),
            method: d.method,
            submitted: d.submitted,
            counter_example: d.counter_example,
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
            structure: None,
            lab_hold_error_counts: d
                .lab
                .as_ref()
                .and_then(|l| hold_error_counts(&l.samples, HOLD_S)),
            lab_saturated_fraction: d.lab.as_ref().map(|l| l.metrics.saturated_fraction),
            lab_ensemble: d.ensemble.clone(),
            binding_constraint: stages::binding_constraint(d, &self.config.design.constraints),
            sensitivity_peak: d.score.as_ref().map(|s| s.sensitivity_peak),
            hold_error_predicted_counts: d.score.as_ref().map(|s| s.hold_error_counts),
            missed_specs: d.missed_specs(
                &SpecLimits::from_constraints(&self.config.design.constraints),
                &self.trajectory.position_counts,
            ),
            choice: d.choice.clone(),
        }
    }

    /// The method column of the summary table, row for row with [`RunResult::summary`]'s
    /// designs: [`DesignOutcome::method_label`] for Part I's designs and counter-examples, the
    /// design's name (`pole placement, N̄`, `LQR`, …) for Part II's.
    pub fn method_labels(&self) -> Vec<String> {
        self.designs
            .iter()
            .chain(&self.counter_examples)
            .map(DesignOutcome::method_label)
            .chain(self.state_space.designs.iter().map(|d| d.name.clone()))
            .collect()
    }

    /// The summary table, one row per design (Part I's, its counter-examples, Part II's).
    pub fn summary(&self) -> Summary {
        let limits = SpecLimits::from_constraints(&self.config.design.constraints);
        let reference = &self.trajectory.position_counts;
        let rows = self
            .designs
            .iter()
            .chain(&self.counter_examples)
            .map(|d| self.summary_row(d))
            .chain(
                self.state_space
                    .designs
                    .iter()
                    .map(|d| state_space::summary_row(d, &limits, reference)),
            )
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
            friction_coulomb_v: self.identification.friction.coulomb_v,
            friction_static_v: self.identification.friction.static_v,
            lab_rig: self.lab_rig.clone(),
            designs: rows,
            failures: self.failures.clone(),
            state_space_failures: self.state_space.failures.clone(),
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
    /// The Coulomb friction identified, volts of equivalent input (`None`: no friction term).
    pub friction_coulomb_v: Option<f64>,
    /// The static (breakaway) friction, a lower bound, where the data show breakaway, volts.
    pub friction_static_v: Option<f64>,
    /// The rig of the lab figures.
    pub lab_rig: Option<LabRig>,
    /// One row per design.
    pub designs: Vec<SummaryRow>,
    /// The designs that could not be made (a tuner that found nothing feasible), with why.
    pub failures: Vec<DesignFailure>,
    /// The Part II designs that could not be made (all of them when the chosen model has no
    /// state-space realization), with why.
    pub state_space_failures: Vec<state_space::StateSpaceFailure>,
}

/// What a summary row is: one of Part I's forms, or a Part II state-space design (`"ss"`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DesignKind {
    /// A transfer-function form of Part I.
    Form(ControllerKind),
    /// A state-space design of Part II.
    StateSpace,
}

impl std::fmt::Display for DesignKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            DesignKind::Form(kind) => kind.fmt(f),
            DesignKind::StateSpace => f.write_str("ss"),
        }
    }
}

impl Serialize for DesignKind {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        match self {
            DesignKind::Form(kind) => kind.serialize(s),
            DesignKind::StateSpace => s.serialize_str("ss"),
        }
    }
}

/// One design in the summary.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SummaryRow {
    /// The form, or `ss` for a state-space design.
    pub kind: DesignKind,
    /// Pole placement, tuning, or (Part II) LQR: `pole_placement`, `tuned`, `lqr`.
    pub method: DesignMethod,
    /// Whether it is in `<initials><type>.m`.
    pub submitted: bool,
    /// Whether it is one of the brief's counter-examples (P at light damping).
    pub counter_example: bool,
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
    /// A state-space design's structure (gain, estimator, integral action, reference input).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub structure: Option<state_space::StateSpaceStructure>,
    /// Mean |e| over the final hold second on the rig, counts.
    pub lab_hold_error_counts: Option<f64>,
    /// Share of samples whose command exceeded the limit on the rig.
    pub lab_saturated_fraction: Option<f64>,
    /// The figures on the lab rig and its varied rigs that the choice of the submitted design
    /// uses (the worst case over them), for the lab forms.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lab_ensemble: Option<EnsembleFigures>,
    /// The constraint that binds the design over the model set (the tightest, with its figure
    /// and limit), or the ones it misses.
    pub binding_constraint: Option<String>,
    /// Largest sensitivity peak Ms over the model set.
    pub sensitivity_peak: Option<f64>,
    /// Largest |error| a Coulomb-sized load step leaves at the end of the hold over the model
    /// set (linear), counts.
    pub hold_error_predicted_counts: Option<f64>,
    /// Every specification of the lab the design misses, with its figure and limit
    /// ([`DesignOutcome::missed_specs`], the one check of [`crate::design::specs`]: stable,
    /// |GM| ≥ 6 dB, PM ≥ 40°, Ms ≤ 2, chatter ≤ 0.05 V, ≤ 5 % saturated, peak |v| ≤ 4 V, off
    /// the bumpers, the beam moves, with the run's limits), on the chosen model and the rig;
    /// for a Part II design, on its runs; empty: none.
    pub missed_specs: Vec<MissedSpec>,
    /// Why the design is or is not the submitted one of its form.
    pub choice: String,
}

/// The final hold of the brief's reference, seconds (`lab_hold_error_counts` is over it).
pub const HOLD_S: f64 = 1.0;
