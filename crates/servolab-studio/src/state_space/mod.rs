//! Part II in the studio: a state-space design as the page edits it ([`StateSpaceSpec`]: the
//! gain by pole placement or by LQR with Bryson's maxima, the estimator and its gain, integral
//! action, how the reference enters), the designs it starts from, and its evaluation and save.
//!
//! The page does no control math: every design is made by the core's
//! [`servolab::statespace::design::design`], run by the report's
//! [`servolab_report::single_state_space::analyze_state_space`] (the design model, its unit
//! step and the rig, as `servolab run`'s Part II runs them), and saved by the core's
//! [`servolab::statespace::mfile`] writer, the file `servolab statespace -o` and `servolab run`
//! write.
//!
//! The design model and the designs the page starts from: [`mod@start`].

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use servolab::export::Overwrite;
use servolab::pipeline::config::StateSpaceConfig;
use servolab::pipeline::state_space::GainChoice;
use servolab::statespace::design::{
    AntiWindup, Design, DesignSpec, EstimatorSpec, FeedbackSpec, Feedforward, design,
};
use servolab::statespace::estimator::{EstimatorKind, EstimatorSource, GainForm};
use servolab::statespace::mfile;
use servolab::statespace::place::{PlacementMethod, PoleSpec};
use servolab::statespace::riccati::{KalmanNoise, bryson_weights};
use servolab::statespace::{ComplexValue, StateSpace};
use servolab_report::single::Miss;
use servolab_report::single_state_space::{StateSpaceAnalysis, analyze_state_space};

use crate::api::{ApiError, ApiResult, Context, MAX_ABS_VALUE, RigRequest, draw};

pub mod start;
pub use start::{StartStateSpace, StateSpaceStart, start};

/// The most poles (or Bryson maxima) one list of a request may hold.
pub const MAX_LIST: usize = 12;
/// The relative difference of gains under which a design made again reproduces a run's file.
pub const REPRODUCE_TOLERANCE: f64 = 1e-6;

/// How the state-feedback gain is chosen (the JSON of `summary.json`'s `structure.gain`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum GainSpec {
    /// Place the closed-loop poles (n of them, n + 1 with integral action).
    PolePlacement {
        /// The poles.
        poles: Vec<PoleSpec>,
    },
    /// `dlqr` with Bryson's weights.
    Lqr {
        /// The largest acceptable value of each state (the integrator's last).
        state_max: Vec<f64>,
        /// The largest acceptable command, volts.
        command_max_v: f64,
    },
}

/// A state-space design as the page edits it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StateSpaceSpec {
    /// The gain.
    pub gain: GainSpec,
    /// The estimator.
    pub estimator: EstimatorKind,
    /// Its gain's source: poles, or the steady-state Kalman filter's noise.
    pub estimator_source: EstimatorSource,
    /// Integral action with its anti-windup, or none.
    pub integral: Option<AntiWindup>,
    /// How the reference enters.
    pub feedforward: Feedforward,
    /// Friction feed-forward level, volts, or none.
    pub friction_feedforward_v: Option<f64>,
}

fn check_values(what: &str, values: &[f64]) -> ApiResult<()> {
    if values.len() > MAX_LIST {
        return Err(ApiError::bad(format!(
            "{what}: {} values, at most {MAX_LIST}",
            values.len()
        )));
    }
    match values
        .iter()
        .find(|v| !(v.is_finite() && v.abs() <= MAX_ABS_VALUE))
    {
        Some(v) => Err(ApiError::bad(format!(
            "{what}: {v} must be a finite number within ±{MAX_ABS_VALUE}"
        ))),
        None => Ok(()),
    }
}

fn pole_values(poles: &[PoleSpec]) -> Vec<f64> {
    let values: Vec<f64> = poles
        .iter()
        .flat_map(|p| match *p {
            PoleSpec::DampingFrequency { zeta, wn_rad_s } => [zeta, wn_rad_s],
            PoleSpec::SPlane { re, im } | PoleSpec::ZPlane { re, im } => [re, im],
        })
        .collect();
    values
}

impl StateSpaceSpec {
    /// Refuses lists longer than [`MAX_LIST`] and values that are not finite or beyond
    /// [`MAX_ABS_VALUE`] (the core judges the rest).
    fn check(&self) -> ApiResult<()> {
        let lists: [(&str, &[PoleSpec]); 2] = [
            (
                "the closed-loop poles",
                match &self.gain {
                    GainSpec::PolePlacement { poles } => poles,
                    GainSpec::Lqr { .. } => &[],
                },
            ),
            (
                "the estimator poles",
                match &self.estimator_source {
                    EstimatorSource::Poles { poles } => poles,
                    EstimatorSource::Kalman { .. } => &[],
                },
            ),
        ];
        for (what, poles) in lists {
            if poles.len() > MAX_LIST {
                return Err(ApiError::bad(format!(
                    "{what}: {} entries, at most {MAX_LIST}",
                    poles.len()
                )));
            }
            for p in pole_values(poles).chunks(2) {
                check_values(what, p)?;
            }
        }
        if let GainSpec::Lqr {
            state_max,
            command_max_v,
        } = &self.gain
        {
            check_values("Bryson's maxima", state_max)?;
            check_values("Bryson's command maximum", &[*command_max_v])?;
        }
        if let EstimatorSource::Kalman { noise } = &self.estimator_source {
            check_values(
                "the Kalman filter's noise",
                &[
                    noise.process_variance_v2,
                    noise.measurement_variance_counts2,
                ],
            )?;
        }
        check_values(
            "the friction feed-forward",
            self.friction_feedforward_v.as_slice(),
        )
    }

    /// The core's specification (Bryson's maxima made weights).
    fn design_spec(&self) -> servolab::Result<DesignSpec> {
        let feedback = match &self.gain {
            GainSpec::PolePlacement { poles } => FeedbackSpec::Poles(poles.clone()),
            GainSpec::Lqr {
                state_max,
                command_max_v,
            } => {
                let (q, r) = bryson_weights(state_max, *command_max_v)?;
                FeedbackSpec::Lqr {
                    state_weights: q.diagonal().iter().copied().collect(),
                    command_weight: r,
                }
            }
        };
        Ok(DesignSpec {
            feedback,
            method: PlacementMethod::OrthogonalHessenberg,
            estimator: EstimatorSpec {
                kind: self.estimator,
                source: self.estimator_source.clone(),
            },
            integral: self.integral,
            feedforward: self.feedforward,
            friction_feedforward_v: self.friction_feedforward_v,
        })
    }

    fn gain_choice(&self) -> GainChoice {
        match &self.gain {
            GainSpec::PolePlacement { poles } => GainChoice::PolePlacement {
                poles: poles.clone(),
            },
            GainSpec::Lqr {
                state_max,
                command_max_v,
            } => GainChoice::Lqr {
                state_max: state_max.clone(),
                command_max_v: *command_max_v,
            },
        }
    }

    /// The design's name in the panels' titles, in the words of `servolab run`'s Part II names.
    pub fn name(&self) -> String {
        let mut name = match self.gain {
            GainSpec::PolePlacement { .. } => "pole placement".to_string(),
            GainSpec::Lqr { .. } => "LQR".to_string(),
        };
        name.push_str(match self.feedforward {
            Feedforward::Nbar => ", N̄",
            Feedforward::Trajectory => ", feed-forward",
        });
        if self.integral.is_some() {
            name.push_str(", integral");
        }
        name
    }

    fn from_design_spec(spec: &DesignSpec, gain: &GainChoice) -> StateSpaceSpec {
        StateSpaceSpec {
            gain: match gain {
                GainChoice::PolePlacement { poles } => GainSpec::PolePlacement {
                    poles: poles.clone(),
                },
                GainChoice::Lqr {
                    state_max,
                    command_max_v,
                } => GainSpec::Lqr {
                    state_max: state_max.clone(),
                    command_max_v: *command_max_v,
                },
            },
            estimator: spec.estimator.kind,
            estimator_source: spec.estimator.source.clone(),
            integral: spec.integral,
            feedforward: spec.feedforward,
            friction_feedforward_v: spec.friction_feedforward_v,
        }
    }
}

/// Evaluate a state-space design.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StateSpaceRequest {
    /// The page's sequence number (shared with Part I's: the newest wins).
    pub seq: u64,
    /// The design.
    pub spec: StateSpaceSpec,
    /// The rig.
    pub rig: RigRequest,
}

/// The panels of a state-space evaluation as SVG.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StateSpacePanels {
    /// The z-plane: the unit disk and near z = 1.
    pub poles: Vec<String>,
    /// The Bode diagram of the loop broken at the plant input (|L| and |T|, ∠L); empty when
    /// that loop could not be formed (its margins are then absent from the headline too).
    pub bode: Vec<String>,
    /// The unit step on the model.
    pub step: Vec<String>,
    /// Tracking, error and command.
    pub run: Vec<String>,
}

/// The headline figures of a state-space design.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StateSpaceHeadline {
    /// RMS error on the model, counts.
    pub rms_model_counts: f64,
    /// RMS error on the rig, counts.
    pub rms_rig_counts: Option<f64>,
    /// Whether every closed-loop and estimator pole is inside the unit circle.
    pub closed_loop_stable: bool,
    /// |GM| of the loop broken at the plant input, dB (`None`: no phase crossover).
    pub gain_margin_db: Option<f64>,
    /// PM of that loop, degrees (`None`: no gain crossover).
    pub phase_margin_deg: Option<f64>,
    /// Ms of that loop.
    pub sensitivity_peak: Option<f64>,
}

/// The answer to a [`StateSpaceRequest`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StateSpaceEvaluation {
    /// The request's sequence number.
    pub seq: u64,
    /// The design evaluated.
    pub spec: StateSpaceSpec,
    /// Its name.
    pub name: String,
    /// The structure in one line (the lab file's comment).
    pub structure: String,
    /// The lab file's name, `<initials>ss….m`.
    pub file_name: String,
    /// The design model's states.
    pub state_names: Vec<String>,
    /// K.
    pub gain: Vec<f64>,
    /// Ki.
    pub integral_gain: Option<f64>,
    /// N̄.
    pub nbar: f64,
    /// The estimator's gain and which form it is.
    pub estimator_gain: Option<(GainForm, Vec<f64>)>,
    /// The closed-loop poles (the integrator's included).
    pub closed_loop_poles: Vec<ComplexValue>,
    /// The estimator-error poles.
    pub estimator_poles: Vec<ComplexValue>,
    /// The panels.
    pub panels: StateSpacePanels,
    /// The figures table: figure, predicted, on the rig.
    pub table: Vec<Vec<String>>,
    /// Every missed specification.
    pub misses: Vec<Miss>,
    /// The headline figures.
    pub headline: StateSpaceHeadline,
    /// The rig, in words.
    pub rig: String,
}

/// Save a state-space design as its lab file.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StateSpaceSaveRequest {
    /// The design.
    pub spec: StateSpaceSpec,
    /// Lower-case initials.
    pub initials: String,
    /// The folder (relative to where the studio was started, or absolute).
    pub folder: String,
    /// Replace an existing file (never an input file).
    #[serde(default)]
    pub replace: bool,
}

/// What a state-space save wrote.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StateSpaceSaved {
    /// The `.m` file.
    pub m_file: String,
    /// The RMS the file states.
    pub predicted_rms_error_counts: f64,
}

/// The Bode panels of the loop broken at the plant input, none without that loop.
fn draw_bode(a: &StateSpaceAnalysis) -> ApiResult<Vec<String>> {
    match a.bode_figure().map_err(|e| ApiError::design(&e))? {
        Some(f) => draw(&f),
        None => Ok(Vec::new()),
    }
}

impl Context {
    fn state_space_plant(&self) -> ApiResult<&StateSpace> {
        self.state_space.as_ref().map_err(|why| ApiError {
            status: 422,
            error: why.clone(),
        })
    }

    fn state_space_design(&self, spec: &StateSpaceSpec) -> ApiResult<Design> {
        spec.check()?;
        let plant = self.state_space_plant()?;
        spec.design_spec()
            .and_then(|s| design(plant, &s))
            .map_err(|e| ApiError::design(&e))
    }

    /// Answers a [`StateSpaceRequest`].
    ///
    /// # Errors
    /// 400 for values out of range; 422 for a design the core cannot make or run.
    pub fn evaluate_state_space(
        &self,
        request: &StateSpaceRequest,
    ) -> ApiResult<StateSpaceEvaluation> {
        let d = self.state_space_design(&request.spec)?;
        let (options, rig) = self.options(&request.rig)?;
        let name = request.spec.name();
        let a = analyze_state_space(&name, request.spec.gain_choice(), &d, &options)
            .map_err(|e| ApiError::design(&e))?;
        answer(request, a, rig)
    }

    /// Answers a [`StateSpaceSaveRequest`]: writes `<initials>ss….m` (never over an input file;
    /// an existing file only with `replace`).
    ///
    /// # Errors
    /// 400 for bad initials, an input file or an existing file; 422 for a design the core
    /// cannot make or run.
    pub fn save_state_space(
        &self,
        request: &StateSpaceSaveRequest,
        is_input: impl Fn(&Path) -> bool,
    ) -> ApiResult<StateSpaceSaved> {
        let d = self.state_space_design(&request.spec)?;
        let name =
            mfile::file_name(&request.initials, &d).map_err(|e| ApiError::bad(e.to_string()))?;
        let folder = PathBuf::from(&request.folder);
        let path = folder.join(name);
        if is_input(&path) {
            return Err(ApiError::bad(format!(
                "{} is one of the studio's input files: save to another folder",
                path.display()
            )));
        }
        let (options, _) = self.options(&NO_RIG)?;
        let a = analyze_state_space(
            &request.spec.name(),
            request.spec.gain_choice(),
            &d,
            &options,
        )
        .map_err(|e| ApiError::design(&e))?;
        let rms = a.outcome.predicted.metrics.rms_error_counts;
        std::fs::create_dir_all(&folder).map_err(|e| {
            ApiError::bad(format!(
                "cannot create the folder {}: {e}",
                folder.display()
            ))
        })?;
        let overwrite = if request.replace {
            Overwrite::Replace
        } else {
            Overwrite::Refuse
        };
        mfile::write(&path, &d, rms, overwrite)
            .map_err(|e| ApiError::bad(format!("{e}; tick 'replace' or pick another folder")))?;
        Ok(StateSpaceSaved {
            m_file: path.display().to_string(),
            predicted_rms_error_counts: rms,
        })
    }
}

/// The rig not run (a save needs the model's figures only).
const NO_RIG: RigRequest = RigRequest {
    enabled: false,
    vary: 0.0,
    seed: 0,
};

fn answer(
    request: &StateSpaceRequest,
    a: StateSpaceAnalysis,
    rig: String,
) -> ApiResult<StateSpaceEvaluation> {
    // The Bode diagram (its data, margins and two panels) is drawn on a second thread
    // meanwhile, as Part I draws its root locus.
    let (bode, others) = std::thread::scope(|scope| {
        let bode = scope.spawn(|| draw_bode(&a));
        let others = [a.pole_figure(), a.step_figure(), a.run_figure()].map(|f| draw(&f));
        let bode = bode
            .join()
            .unwrap_or_else(|_| Err(ApiError::bad("drawing the Bode diagram failed (a bug)")));
        (bode, others)
    });
    let [poles, step, run] = others;
    let panels = StateSpacePanels {
        poles: poles?,
        bode: bode?,
        step: step?,
        run: run?,
    };
    let o = &a.outcome;
    let rig = match &o.lab {
        Some(_) => rig,
        None if request.rig.enabled => a.rig_name.clone(),
        None => rig,
    };
    Ok(StateSpaceEvaluation {
        seq: request.seq,
        spec: request.spec.clone(),
        name: o.name.clone(),
        structure: o.structure.description.clone(),
        file_name: o.file_name.clone(),
        state_names: o.design.plant.state_names.clone(),
        gain: o.gain.clone(),
        integral_gain: o.integral_gain,
        nbar: o.nbar,
        estimator_gain: o
            .design
            .estimator
            .as_ref()
            .map(|e| (e.form, o.estimator_gain.clone())),
        closed_loop_poles: o.closed_loop_poles.clone(),
        estimator_poles: o.estimator_poles.clone(),
        table: a.figures_table(),
        misses: a.misses(),
        headline: StateSpaceHeadline {
            rms_model_counts: o.predicted.metrics.rms_error_counts,
            rms_rig_counts: o.lab.as_ref().map(|l| l.metrics.rms_error_counts),
            closed_loop_stable: a.closed_loop_stable(),
            gain_margin_db: o
                .plant_input_loop
                .as_ref()
                .and_then(|l| l.gain_margin_db)
                .map(f64::abs),
            phase_margin_deg: o.plant_input_loop.as_ref().and_then(|l| l.phase_margin_deg),
            sensitivity_peak: o.plant_input_loop.as_ref().map(|l| l.sensitivity_peak),
        },
        rig,
        panels,
    })
}

/// The Kalman filter's default noise (`servolab run`'s `[statespace]` defaults), for the page's
/// "Kalman" choice.
pub fn default_kalman_noise() -> KalmanNoise {
    StateSpaceConfig::default().kalman_noise()
}
