//! Part II of `servolab run`: state-space designs on the design model (the model with the beam
//! mode when the model set holds one, else the chosen model), run on the model (the
//! *predicted* figures) and on the rig (the *measured* ones), like Part I's designs.
//!
//! **Realization.** The design model's G(z) in observer canonical form, moved to physical coordinates
//! ([`position_velocity_mode`]): [position, velocity] for a 2-state model, [position, velocity,
//! beam-mode deflection, beam-mode rate] for a 4-state model with a complex pair; any other
//! model keeps its canonical states (and gets no LQR design: Bryson's maxima need states with
//! units).
//!
//! **Designs** ([`design_specs`]; which of them, and every constant below, are keys of the
//! configuration's `[statespace]` table, [`StateSpaceConfig`], whose defaults are given here in
//! braces), all with the current estimator whose gain is the steady-state Kalman filter's M
//! (input disturbance through Γ of standard deviation {0.15 V}, measurement noise of the
//! {1-count} encoder quantization, variance step²/12), fed the applied command:
//! 1. *pole placement, N̄* (`nbar`): the dominant pair at Part I's ζ/ωn target, the beam-mode
//!    pair at its identified frequency with its damping raised to {[`MODE_DAMPING`]}, any other
//!    state's pole at s = −{3}ωn; the reference enters as N̄ r, the state-space counterpart of
//!    Part I's loop;
//! 2. *pole placement, trajectory feed-forward* (`feedforward`): the same poles,
//!    u = u_ff − K(x̂ − x_r), plus friction feed-forward F·sign(ṙ) at the identified Coulomb
//!    level (when the model has one);
//! 3. *integral action* (`integral`): as 2 with the integrator of y − r (its pole at
//!    s = −{1}ωn), conditional integration as anti-windup;
//! 4. *LQR* (`lqr`): `dlqr` with Bryson's weights from {[`BRYSON_POSITION_COUNTS`]}, {the
//!    reference's peak velocity}, {[`BRYSON_MODE_COUNTS`]} of mode deflection (and that times ωr
//!    of rate) and {the command limit}, with trajectory and friction feed-forward.
//!
//! A design model that cannot be realized, or a design that cannot be made or run, is a
//! finding of the run, not its end: [`StateSpaceStage::failures`] says why, beside Part I's
//! results.
//!
//! **Evaluation.** Each design runs on the design model over the reference (the predicted
//! figures and the estimator's state error from a start x̂(0) off by
//! [`ESTIMATOR_START_ERROR_COUNTS`] in position), on the rig (the measured figures and the
//! output estimate error y − Hx̂), and on the [`ENSEMBLE_VARIATION`] ensemble of rigs varied
//! with seeds 1–[`ENSEMBLE_SEEDS`]. The best design ([`StateSpaceStage::best`]) is the lowest
//! lab RMS (on the rig) among those within the limit on the rig that clip at most
//! [`ENSEMBLE_SATURATION_LIMIT`] of the samples on every rig of the ensemble.

use serde::Serialize;

use super::config::{StateSpaceConfig, StateSpaceDesign};
use crate::design::specs::{SpecFigures, SpecLimits, missed_specs};
use crate::design::targets::PoleTarget;
use crate::design::verdict::{hold_error_counts, reference_rms_counts};
use crate::error::Result;
use crate::export::controller_files::DesignMethod;
use crate::lti::{Discrete, TransferFunction};
use crate::statespace::analysis::{
    RankReport, controllability_matrix, observability_matrix, rank_report,
};
use crate::statespace::controller::StateSpaceController;
use crate::statespace::design::{
    AntiWindup, Design, DesignSpec, EstimatorSpec, FeedbackSpec, Feedforward, design,
};
use crate::statespace::estimator::{EstimatorKind, EstimatorSource, GainForm};
use crate::statespace::loop_gain::{PlantInputLoop, plant_input_loop};
use crate::statespace::place::{PlacementMethod, PoleSpec};
use crate::statespace::realize::{observer_canonical, position_velocity_mode};
use crate::statespace::riccati::bryson_weights;
use crate::statespace::simulate::{SimulationOptions, SimulationRun, simulate};
use crate::statespace::{ComplexValue, StateSpace, eigenvalues, matrix_rows, mfile};
use crate::trajectory::Trajectory;

mod lab;
pub use lab::{
    Ensemble, StateSpaceLab, evaluate_state_space_on_rig, evaluation_options, state_space_lab_stage,
};

/// Damping ratio the designs give the beam mode (the identified one is about 0.03): enough that
/// the loop stays stable on rigs whose mode is ±20 % off, little enough not to need a large gain.
pub const MODE_DAMPING: f64 = 0.1;
/// Bryson's largest acceptable position error, counts.
pub const BRYSON_POSITION_COUNTS: f64 = 50.0;
/// Bryson's largest acceptable beam-mode deflection, counts.
pub const BRYSON_MODE_COUNTS: f64 = 20.0;
/// A model without a mode: the poles beyond the dominant pair at s = −this × ωn.
pub const EXTRA_POLE_FACTOR: f64 = 3.0;
/// Integral action's pole at s = −this × ωn.
pub const INTEGRATOR_POLE_FACTOR: f64 = 1.0;
/// The Kalman filter's input disturbance, standard deviation, volts (about the brush friction).
pub const KALMAN_INPUT_NOISE_V: f64 = 0.15;
/// The Kalman filter's measurement noise: the encoder's quantization step, counts.
pub const KALMAN_QUANTIZATION_COUNTS: f64 = 1.0;
/// Position error of the estimator's start in the estimator-error run, counts.
pub const ESTIMATOR_START_ERROR_COUNTS: f64 = 20.0;
/// The ensemble's variation, a fraction (the rig's `vary`).
pub const ENSEMBLE_VARIATION: f64 = 0.2;
/// The ensemble's seeds are 1 to this.
pub const ENSEMBLE_SEEDS: u64 = 10;
/// The largest fraction of clipped samples on any rig of the ensemble for a robust design.
pub const ENSEMBLE_SATURATION_LIMIT: f64 = 0.05;

/// The coordinates of the realization.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Coordinates {
    /// [position, velocity] (a 2-state model).
    PositionVelocity,
    /// [position, velocity, mode deflection, mode rate] (a 4-state model with a mode).
    PositionVelocityMode,
    /// The observer canonical form (any other model).
    ObserverCanonical,
}

/// The design model as a state-space system.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Realization {
    /// The model's label in the identification table.
    pub model_label: String,
    /// Its coordinates.
    pub coordinates: Coordinates,
    /// What each state is, with its unit.
    pub state_names: Vec<String>,
    /// Φ, rows.
    pub phi: Vec<Vec<f64>>,
    /// Γ.
    pub gamma: Vec<f64>,
    /// H.
    pub h: Vec<f64>,
    /// Sample period, seconds.
    pub sample_time_s: f64,
    /// The eigenvalues of Φ.
    pub open_loop_poles: Vec<ComplexValue>,
    /// The beam mode (ωr rad/s, ζ) seen in Φ, if any.
    pub mode: Option<(f64, f64)>,
    /// Rank and condition of the controllability matrix.
    pub controllability: RankReport,
    /// Rank and condition of the observability matrix.
    pub observability: RankReport,
    /// The system itself.
    #[serde(skip)]
    pub system: StateSpace,
}

/// How a Part II design's gain was chosen.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum GainChoice {
    /// Pole placement at these poles.
    PolePlacement {
        /// The requested poles.
        poles: Vec<PoleSpec>,
    },
    /// `dlqr` with Bryson's weights.
    Lqr {
        /// The largest acceptable value of each state (its unit in the state names).
        state_max: Vec<f64>,
        /// The largest acceptable command, volts.
        command_max_v: f64,
    },
}

/// The structure of a Part II design, as `summary.json` states it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StateSpaceStructure {
    /// The design's name, as the report's tables give it ([`NBAR`], …, [`LQR`]).
    pub name: String,
    /// Its lab file, in `controllers/`.
    pub file: String,
    /// The gain's source.
    pub gain: GainChoice,
    /// The estimator.
    pub estimator: EstimatorKind,
    /// Which gain the estimator's `L` is.
    pub estimator_gain_form: Option<GainForm>,
    /// The estimator gain's source, in words.
    pub estimator_source: String,
    /// Integral action's anti-windup, or none.
    pub integral: Option<AntiWindup>,
    /// How the reference enters.
    pub feedforward: Feedforward,
    /// Friction feed-forward level, volts.
    pub friction_feedforward_v: Option<f64>,
    /// The whole structure in one line (the lab file's comment).
    pub description: String,
}

impl StateSpaceStructure {
    /// How the gain was found: pole placement or LQR (the `method` of its `summary.json` row).
    pub fn method(&self) -> DesignMethod {
        match self.gain {
            GainChoice::PolePlacement { .. } => DesignMethod::PolePlacement,
            GainChoice::Lqr { .. } => DesignMethod::Lqr,
        }
    }
}

/// One Part II design and its figures.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StateSpaceOutcome {
    /// A short name ([`NBAR`], [`FEEDFORWARD`], [`INTEGRAL`], [`LQR`]).
    pub name: String,
    /// Its lab file, `<initials>ss….m`.
    pub file_name: String,
    /// The structure.
    pub structure: StateSpaceStructure,
    /// K.
    pub gain: Vec<f64>,
    /// Ki, with integral action.
    pub integral_gain: Option<f64>,
    /// N̄.
    pub nbar: f64,
    /// The estimator's gain (its form in the structure).
    pub estimator_gain: Vec<f64>,
    /// The closed-loop poles of the state feedback (with the integrator's).
    pub closed_loop_poles: Vec<ComplexValue>,
    /// The estimator-error poles.
    pub estimator_poles: Vec<ComplexValue>,
    /// The Riccati residual of an LQR design.
    pub riccati_relative_residual: Option<f64>,
    /// The loop broken at the plant input on the design model, with its margins and Ms
    /// ([`crate::statespace::loop_gain`]); `None` when it cannot be formed.
    pub plant_input_loop: Option<PlantInputLoop>,
    /// The run on the design model: the predicted figures.
    pub predicted: SimulationRun,
    /// The run on the design model from a wrong estimator start: x − x̂ per sample.
    pub estimator_start_error: Vec<Vec<f64>>,
    /// The run on the rig, when the lab stage ran.
    pub lab: Option<StateSpaceLab>,
    /// The runs on the varied rigs, when the lab stage ran.
    pub ensemble: Option<Ensemble>,
    /// The design itself.
    #[serde(skip)]
    pub design: Design,
}

/// A Part II design that could not be made (or all of them, when the model cannot be
/// realized), with why.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StateSpaceFailure {
    /// The design's name, or `Part II` for all of them.
    pub design: String,
    /// Why, and what to try.
    pub reason: String,
}

/// Everything Part II computed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StateSpaceStage {
    /// The design model (`None`: it could not be realized; [`Self::failures`] says why).
    pub realization: Option<Realization>,
    /// The designs, in the order of the configuration.
    pub designs: Vec<StateSpaceOutcome>,
    /// Designs that could not be made.
    pub failures: Vec<StateSpaceFailure>,
}

impl StateSpaceStage {
    /// The best design: the lowest lab RMS (predicted RMS without a rig) among those whose
    /// command stays within the limit and that are [robust](Ensemble::robust) on the varied
    /// rigs, else among those within the limit, else among all.
    pub fn best(&self) -> Option<usize> {
        let rms = |d: &StateSpaceOutcome| {
            d.lab
                .as_ref()
                .map_or(d.predicted.metrics.rms_error_counts, |l| {
                    l.metrics.rms_error_counts
                })
        };
        let within = |d: &StateSpaceOutcome| {
            d.lab
                .as_ref()
                .map_or(d.predicted.metrics.saturated_fraction, |l| {
                    l.metrics.saturated_fraction
                })
                == 0.0
        };
        let robust = |d: &StateSpaceOutcome| d.ensemble.as_ref().is_none_or(Ensemble::robust);
        let pick = |keep: &dyn Fn(&StateSpaceOutcome) -> bool| {
            (0..self.designs.len())
                .filter(|&i| keep(&self.designs[i]))
                .min_by(|&a, &b| rms(&self.designs[a]).total_cmp(&rms(&self.designs[b])))
        };
        pick(&|d| within(d) && robust(d))
            .or_else(|| pick(&within))
            .or_else(|| pick(&|_| true))
    }
}

/// What the Part II stage works on.
#[derive(Debug, Clone)]
pub struct StateSpaceInputs<'a> {
    /// The design model and its label.
    pub model: (&'a str, &'a TransferFunction<Discrete>),
    /// The reference, on the model's time base.
    pub reference: &'a Trajectory,
    /// Part I's ζ/ωn target.
    pub target: PoleTarget,
    /// The identified Coulomb friction, volts (none without a friction term).
    pub friction_v: Option<f64>,
    /// The command limit, volts.
    pub command_limit_v: f64,
    /// The `[statespace]` choices.
    pub config: &'a StateSpaceConfig,
}

/// [`state_space_stage`] for `servolab run`: the design model (the caller's choice), the run's reference, target,
/// limit, initials and `[statespace]` table, and the identified friction. The dominant pair is
/// Part I's target unless `[statespace]` sets its ζ or ωn.
pub fn design_for_run(
    config: &super::RunConfig,
    model: &super::NamedModel,
    friction_v: Option<f64>,
    reference: &super::stages::ReferenceStage,
) -> StateSpaceStage {
    let ss = &config.statespace;
    let target = PoleTarget {
        damping_ratio: ss.damping_ratio.unwrap_or(reference.target.damping_ratio),
        natural_frequency_rad_s: ss
            .natural_frequency_rad_s
            .unwrap_or(reference.target.natural_frequency_rad_s),
    };
    let inputs = StateSpaceInputs {
        model: (&model.label, &model.plant),
        reference: &reference.trajectory,
        target,
        friction_v: friction_v.filter(|v| v.is_finite() && *v > 0.0),
        command_limit_v: config.design.command_limit_v,
        config: ss,
    };
    state_space_stage(&inputs, &config.initials)
}

/// A Part II design as a row of `summary.json`; its missed specifications under `limits` on
/// `reference`.
pub fn summary_row(
    d: &StateSpaceOutcome,
    limits: &SpecLimits,
    reference: &[f64],
) -> super::SummaryRow {
    let mut parameters: Vec<(String, f64)> = d
        .gain
        .iter()
        .enumerate()
        .map(|(i, &k)| (format!("K{}", i + 1), k))
        .collect();
    parameters.extend(d.integral_gain.map(|ki| ("Ki".to_string(), ki)));
    parameters.push(("Nbar".into(), d.nbar));
    let p = &d.predicted.metrics;
    let closed_loop_stable = d
        .closed_loop_poles
        .iter()
        .chain(&d.estimator_poles)
        .all(|z| z.re.hypot(z.im) < 1.0);
    let run = d.lab.as_ref().map_or(p, |l| &l.metrics);
    let at_input = d.plant_input_loop.as_ref();
    let figures = SpecFigures {
        closed_loop_stable: Some(closed_loop_stable),
        gain_margin_db: at_input.and_then(|l| l.gain_margin_db),
        phase_margin_deg: at_input.and_then(|l| l.phase_margin_deg),
        sensitivity_peak: at_input.map(|l| l.sensitivity_peak),
        chatter_v: Some(p.chatter_v),
        saturated_fraction: Some(run.saturated_fraction),
        peak_command_v: Some(p.peak_command_v),
        hit_bumpers: d.lab.as_ref().map(|l| l.travel.exceeded),
        rms_and_reference_rms_counts: Some((run.rms_error_counts, reference_rms_counts(reference))),
    };
    super::SummaryRow {
        kind: super::DesignKind::StateSpace,
        method: d.structure.method(),
        submitted: true,
        counter_example: false,
        parameters,
        predicted_rms_error_counts: Some(p.rms_error_counts),
        lab_rms_error_counts: d.lab.as_ref().map(|l| l.metrics.rms_error_counts),
        predicted_peak_command_v: Some(p.peak_command_v),
        lab_peak_command_v: d.lab.as_ref().map(|l| l.metrics.peak_command_v),
        gain_margin_db: at_input.and_then(|l| l.gain_margin_db),
        phase_margin_deg: at_input.and_then(|l| l.phase_margin_deg),
        closed_loop_stable,
        lab_hit_bumpers: d.lab.as_ref().map(|l| l.travel.exceeded),
        lab_hold_error_counts: d
            .lab
            .as_ref()
            .and_then(|l| hold_error_counts(&l.samples, super::HOLD_S)),
        lab_saturated_fraction: d.lab.as_ref().map(|l| l.metrics.saturated_fraction),
        lab_ensemble: None,
        binding_constraint: None,
        sensitivity_peak: at_input.map(|l| l.sensitivity_peak),
        hold_error_predicted_counts: None,
        missed_specs: missed_specs(&figures, limits),
        choice: "a Part II design: every one is exported".into(),
        structure: Some(d.structure.clone()),
    }
}

/// Realizes the model, designs every Part II controller and runs each on the model. A model
/// that cannot be realized (not strictly proper, say), and a design that cannot be made or run,
/// are recorded in [`StateSpaceStage::failures`].
pub fn state_space_stage(inputs: &StateSpaceInputs<'_>, initials: &str) -> StateSpaceStage {
    let realization = match realize(inputs.model.0, inputs.model.1) {
        Ok(r) => r,
        Err(e) => {
            return StateSpaceStage {
                realization: None,
                designs: Vec::new(),
                failures: vec![StateSpaceFailure {
                    design: "Part II".into(),
                    reason: format!(
                        "the design model {} has no state-space realization: {e}. Choose \
                         another model ([identify] choose) for Part II; Part I's results stand",
                        inputs.model.0
                    ),
                }],
            };
        }
    };
    let mut designs = Vec::new();
    let mut failures = Vec::new();
    for (name, spec, gain) in design_specs(&realization, inputs) {
        let made = design(&realization.system, &spec)
            .and_then(|d| outcome(name.clone(), d, gain, inputs, initials));
        match made {
            Ok(d) => designs.push(d),
            Err(e) => failures.push(StateSpaceFailure {
                design: name,
                reason: e.to_string(),
            }),
        }
    }
    StateSpaceStage {
        realization: Some(realization),
        designs,
        failures,
    }
}

/// The design model in physical coordinates where it has them (module doc).
///
/// # Errors
/// A model that is not strictly proper or has no dynamics.
pub fn realize(label: &str, model: &TransferFunction<Discrete>) -> Result<Realization> {
    let canonical = observer_canonical(model)?;
    let (system, coordinates) = match position_velocity_mode(&canonical) {
        Ok(s) if s.order() == 2 => (s, Coordinates::PositionVelocity),
        Ok(s) => (s, Coordinates::PositionVelocityMode),
        Err(_) => (canonical, Coordinates::ObserverCanonical),
    };
    let poles = eigenvalues(&system.phi)?;
    let t = system.sample_time_s;
    let mode = poles
        .iter()
        .filter(|z| z.im > 0.0)
        .max_by(|a, b| a.im.total_cmp(&b.im))
        .map(|z| {
            let s = z.ln() / t;
            (s.norm(), -s.re / s.norm())
        });
    Ok(Realization {
        model_label: label.into(),
        coordinates,
        state_names: system.state_names.clone(),
        phi: matrix_rows(&system.phi),
        gamma: system.gamma.iter().copied().collect(),
        h: system.h.iter().copied().collect(),
        sample_time_s: t,
        open_loop_poles: poles.into_iter().map(Into::into).collect(),
        mode: mode.filter(|_| coordinates == Coordinates::PositionVelocityMode),
        controllability: rank_report(&controllability_matrix(&system.phi, &system.gamma)),
        observability: rank_report(&observability_matrix(&system.phi, &system.h)),
        system,
    })
}

/// The poles of the placed designs (module doc): the dominant pair, then the beam mode's pair
/// or the extra poles.
fn placed_poles(realization: &Realization, inputs: &StateSpaceInputs<'_>) -> Vec<PoleSpec> {
    let wn = inputs.target.natural_frequency_rad_s;
    let mut poles = vec![PoleSpec::DampingFrequency {
        zeta: inputs.target.damping_ratio,
        wn_rad_s: wn,
    }];
    if let Some((mode_rad_s, zeta)) = realization.mode {
        poles.push(PoleSpec::DampingFrequency {
            zeta: zeta.max(inputs.config.mode_damping_ratio),
            wn_rad_s: mode_rad_s,
        });
    } else {
        let n = realization.system.order();
        poles.extend((2..n).map(|_| PoleSpec::SPlane {
            re: -inputs.config.extra_pole_factor * wn,
            im: 0.0,
        }));
    }
    poles
}

/// The designs of the module doc that `[statespace] designs` lists, in its order: name,
/// specification and how the gain is chosen.
pub fn design_specs(
    realization: &Realization,
    inputs: &StateSpaceInputs<'_>,
) -> Vec<(String, DesignSpec, GainChoice)> {
    let wn = inputs.target.natural_frequency_rad_s;
    let poles = placed_poles(realization, inputs);
    let estimator = EstimatorSpec {
        kind: EstimatorKind::Current,
        source: EstimatorSource::Kalman {
            noise: inputs.config.kalman_noise(),
        },
    };
    let base = DesignSpec {
        feedback: FeedbackSpec::Poles(poles.clone()),
        method: PlacementMethod::OrthogonalHessenberg,
        estimator,
        integral: None,
        feedforward: Feedforward::Nbar,
        friction_feedforward_v: None,
    };
    let tracking = DesignSpec {
        feedforward: Feedforward::Trajectory,
        friction_feedforward_v: inputs.friction_v,
        ..base.clone()
    };
    let mut with_integrator = poles.clone();
    with_integrator.push(PoleSpec::SPlane {
        re: -inputs.config.integrator_pole_factor * wn,
        im: 0.0,
    });
    let placed = |p: &[PoleSpec]| GainChoice::PolePlacement { poles: p.to_vec() };
    let spec_of = |which: StateSpaceDesign| match which {
        StateSpaceDesign::Nbar => Some((NBAR.to_string(), base.clone(), placed(&poles))),
        StateSpaceDesign::Feedforward => {
            Some((FEEDFORWARD.into(), tracking.clone(), placed(&poles)))
        }
        StateSpaceDesign::Integral => Some((
            INTEGRAL.into(),
            DesignSpec {
                feedback: FeedbackSpec::Poles(with_integrator.clone()),
                integral: Some(AntiWindup::ConditionalIntegration),
                ..tracking.clone()
            },
            placed(&with_integrator),
        )),
        StateSpaceDesign::Lqr => lqr_spec(realization, inputs, &tracking),
    };
    inputs
        .config
        .designs
        .iter()
        .filter_map(|&which| spec_of(which))
        .collect()
}

/// The name of the pole-placement design with N̄ in tables and `summary.json`.
pub const NBAR: &str = "pole placement, N̄";
/// The name of the pole-placement design with trajectory feed-forward.
pub const FEEDFORWARD: &str = "pole placement, feed-forward";
/// The name of the pole-placement design with integral action.
pub const INTEGRAL: &str = "pole placement, integral";
/// The name of the LQR design.
pub const LQR: &str = "LQR";

/// The LQR design by Bryson's rule, for physical coordinates only.
fn lqr_spec(
    realization: &Realization,
    inputs: &StateSpaceInputs<'_>,
    tracking: &DesignSpec,
) -> Option<(String, DesignSpec, GainChoice)> {
    let c = inputs.config;
    let velocity = c
        .bryson_velocity_counts_per_s
        .unwrap_or_else(|| inputs.reference.peak_velocity_counts_per_s());
    let state_max = match (realization.coordinates, realization.mode) {
        (Coordinates::PositionVelocity, _) => vec![c.bryson_position_counts, velocity],
        (Coordinates::PositionVelocityMode, Some((mode_rad_s, _))) => vec![
            c.bryson_position_counts,
            velocity,
            c.bryson_mode_counts,
            c.bryson_mode_counts * mode_rad_s,
        ],
        _ => return None,
    };
    let command_max_v = c.bryson_command_v.unwrap_or(inputs.command_limit_v);
    let (q, r) = bryson_weights(&state_max, command_max_v).ok()?;
    let spec = DesignSpec {
        feedback: FeedbackSpec::Lqr {
            state_weights: q.diagonal().iter().copied().collect(),
            command_weight: r,
        },
        ..tracking.clone()
    };
    let choice = GainChoice::Lqr {
        state_max,
        command_max_v,
    };
    Some((LQR.into(), spec, choice))
}

fn structure_of(
    (name, file): (&str, &str),
    d: &Design,
    gain: GainChoice,
    config: &StateSpaceConfig,
) -> StateSpaceStructure {
    StateSpaceStructure {
        name: name.into(),
        file: file.into(),
        gain,
        estimator: d.estimator.as_ref().map_or(EstimatorKind::None, |e| e.kind),
        estimator_gain_form: d.estimator.as_ref().map(|e| e.form),
        estimator_source: match d.estimator.as_ref().map(|e| e.kalman.is_some()) {
            Some(true) => format!(
                "steady-state Kalman filter (input disturbance of {} V standard deviation \
                 through Γ, measurement noise of the {}-count encoder step: variance step²/12)",
                config.kalman_input_noise_v, config.kalman_quantization_counts
            ),
            Some(false) => "placed estimator poles".into(),
            None => "no estimator".into(),
        },
        integral: d.integral.map(|(_, aw)| aw),
        feedforward: d.feedforward,
        friction_feedforward_v: d.friction_feedforward_v,
        description: mfile::structure_text(d),
    }
}

fn outcome(
    name: String,
    d: Design,
    gain: GainChoice,
    inputs: &StateSpaceInputs<'_>,
    initials: &str,
) -> Result<StateSpaceOutcome> {
    let controller = StateSpaceController::new(&d, inputs.reference)?;
    let options = SimulationOptions {
        command_limit_v: inputs.command_limit_v,
        initial_state: None,
    };
    let reference = &inputs.reference.position_counts;
    let predicted = simulate(&d.plant, &controller, reference, &options)?;
    let mut start = vec![0.0; d.plant.order()];
    start[0] = ESTIMATOR_START_ERROR_COUNTS;
    let off = controller.clone().with_initial_estimate(&start)?;
    let estimator_start_error = simulate(&d.plant, &off, reference, &options)?
        .estimator_error
        .unwrap_or_default();
    let estimator = d.estimator.as_ref();
    let file_name = mfile::file_name(initials, &d)?;
    Ok(StateSpaceOutcome {
        structure: structure_of((&name, &file_name), &d, gain, inputs.config),
        name,
        file_name,
        gain: d.gain.iter().copied().collect(),
        integral_gain: d.integral.map(|(ki, _)| ki),
        nbar: d.nbar,
        estimator_gain: estimator.map_or(Vec::new(), |e| e.gain.iter().copied().collect()),
        closed_loop_poles: d.closed_loop_poles.clone(),
        estimator_poles: estimator.map_or(Vec::new(), |e| e.poles.clone()),
        riccati_relative_residual: d.riccati_relative_residual,
        plant_input_loop: plant_input_loop(&d).ok(),
        predicted,
        estimator_start_error,
        lab: None,
        ensemble: None,
        design: d,
    })
}
