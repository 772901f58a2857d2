//! The JSON API, independent of HTTP: each request type with its limits, and the function that
//! answers it. Every number and every drawing comes from the `servolab` core and the report's
//! figure code ([`servolab_report::single`]); the page only shows them.
//!
//! | request | answer |
//! | --- | --- |
//! | [`EvaluateRequest`]: a controller (optionally with one root moved) and the rig's `vary`/`seed` | [`Evaluation`]: the panels as SVG, the root locus's axis transforms, the figures table, the missed specifications |
//! | [`GainRequest`]: a controller and a ζ or an ωn | the controller with the gain that puts a stable dominant pair there |
//! | [`FormRequest`]: a form and a ζ/ωn target | the pole-placement design of that form |
//! | [`SaveRequest`]: a controller, initials and a folder | `<initials><type>.m` (the lab's format) and `<initials><type>.json` written there |

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use servolab::controller::{Controller, ControllerKind};
use servolab::design::root_locus::{gains_for_damping, gains_for_frequency, pick_solution};
use servolab::design::targets::PoleTarget;
use servolab::export::Overwrite;
use servolab::export::controller_files::{DesignFile, DesignMethod, MFile};
use servolab::lti::{Discrete, TransferFunction};
use servolab_report::plot::AxisTransform;
use servolab_report::single::{Analysis, AnalysisOptions, Figure, Miss, analyze};

use crate::edit::{Root, RootKind, move_root, roots};
use crate::session::{StartDesign, StudioRig};

/// The largest |value| of a controller parameter or a z-plane coordinate a request may carry.
pub const MAX_ABS_VALUE: f64 = 1.0e6;
/// The largest rig variation (that of `servolab lab evaluate --vary`).
pub const MAX_VARY: f64 = 0.5;
/// The largest request body, bytes.
pub const MAX_BODY_BYTES: usize = 16 * 1024;

/// A request the API refuses, with what is wrong and what to do (HTTP 400), or a design the
/// core cannot evaluate (HTTP 422).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ApiError {
    /// 400 (the request) or 422 (the design).
    #[serde(skip)]
    pub status: u16,
    /// The message.
    pub error: String,
}

impl ApiError {
    pub(crate) fn bad(error: impl Into<String>) -> Self {
        ApiError {
            status: 400,
            error: error.into(),
        }
    }

    pub(crate) fn design(error: &servolab::Error) -> Self {
        ApiError {
            status: 422,
            error: error.to_string(),
        }
    }
}

/// Shorthand for API answers.
pub type ApiResult<T> = std::result::Result<T, ApiError>;

/// Parses a request body, answering malformed JSON with a message.
pub fn parse<T: serde::de::DeserializeOwned>(body: &[u8]) -> ApiResult<T> {
    serde_json::from_slice(body).map_err(|e| {
        ApiError::bad(format!(
            "the request is not valid JSON of the expected shape: {e}; the page sends it, so \
             reload the page"
        ))
    })
}

fn check_controller(c: &Controller) -> ApiResult<()> {
    for (name, v) in c.parameters() {
        if !(v.is_finite() && v.abs() <= MAX_ABS_VALUE) {
            return Err(ApiError::bad(format!(
                "the parameter {name} = {v} must be a finite number within ±{MAX_ABS_VALUE}"
            )));
        }
    }
    Ok(())
}

/// The rig to run on.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RigRequest {
    /// Whether to run the rig at all.
    pub enabled: bool,
    /// Parameters varied by up to ±`vary` (0 to [`MAX_VARY`]).
    pub vary: f64,
    /// The variation's seed.
    pub seed: u64,
}

/// One root moved to a z-plane point.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MoveRequest {
    /// Zero or pole.
    pub kind: RootKind,
    /// Its index among the movable roots of its kind.
    pub index: usize,
    /// Where it is dropped.
    pub z: [f64; 2],
}

/// Evaluate a controller (after an optional move).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EvaluateRequest {
    /// The page's sequence number: a request older than the newest seen is dropped.
    pub seq: u64,
    /// The controller.
    pub controller: Controller,
    /// A root to move first.
    #[serde(default, rename = "move")]
    pub moved: Option<MoveRequest>,
    /// The rig.
    pub rig: RigRequest,
}

/// The panels of an evaluation as SVG.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Panels {
    /// The root locus: the unit disk and near z = 1.
    pub root_locus: Vec<String>,
    /// Where each root-locus panel's data area lies (pixel → z).
    pub root_locus_transforms: Vec<AxisTransform>,
    /// The Bode diagram.
    pub bode: Vec<String>,
    /// The step response.
    pub step: Vec<String>,
    /// Tracking, error and command.
    pub run: Vec<String>,
}

/// The headline figures.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Headline {
    /// RMS error on the model, counts.
    pub rms_model_counts: Option<f64>,
    /// RMS error on the rig, counts.
    pub rms_rig_counts: Option<f64>,
    /// |GM|, dB.
    pub gain_margin_db: Option<f64>,
    /// PM, degrees.
    pub phase_margin_deg: Option<f64>,
    /// Ms on the model.
    pub sensitivity_peak: Option<f64>,
    /// Whether the linear closed loop is stable.
    pub closed_loop_stable: bool,
}

/// The answer to an [`EvaluateRequest`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Evaluation {
    /// The request's sequence number.
    pub seq: u64,
    /// The controller evaluated (after the move).
    pub controller: Controller,
    /// Its parameters, name and value, in the form's order.
    pub parameters: Vec<(&'static str, f64)>,
    /// D(z) as text.
    pub transfer_function: String,
    /// The controller's roots, movable and fixed.
    pub roots: Vec<Root>,
    /// The panels.
    pub panels: Panels,
    /// The figures table: figure, predicted, on the rig.
    pub table: Vec<Vec<String>>,
    /// Every missed specification.
    pub misses: Vec<Miss>,
    /// The headline figures.
    pub headline: Headline,
    /// The rig, in words.
    pub rig: String,
}

/// What every evaluation shares: the model and the rig.
#[derive(Debug, Clone, PartialEq)]
pub struct Context {
    /// The plant model.
    pub plant: TransferFunction<Discrete>,
    /// The rig before the page's `vary` ([`crate::session`] says which).
    pub rig: StudioRig,
    /// Part II's design model, or why there is none ([`crate::state_space`]).
    pub state_space: Result<servolab::statespace::StateSpace, String>,
}

impl Context {
    fn time_base(&self) -> Discrete {
        self.plant.time_base()
    }

    /// Answers an [`EvaluateRequest`].
    ///
    /// # Errors
    /// 400 for values out of range or a move the form does not have; 422 for a design the core
    /// cannot evaluate.
    pub fn evaluate(&self, request: &EvaluateRequest) -> ApiResult<Evaluation> {
        check_controller(&request.controller)?;
        let controller = match request.moved {
            Some(m) => {
                if !m
                    .z
                    .iter()
                    .all(|v| v.is_finite() && v.abs() <= MAX_ABS_VALUE)
                {
                    return Err(ApiError::bad("the moved root's z must be finite"));
                }
                move_root(&request.controller, m.kind, m.index, m.z).ok_or_else(|| {
                    ApiError::bad(format!(
                        "a {} has no movable {:?} number {}",
                        request.controller.kind(),
                        m.kind,
                        m.index
                    ))
                })?
            }
            None => request.controller,
        };
        let (options, rig) = self.options(&request.rig)?;
        let analysis =
            analyze(&self.plant, &controller, &options).map_err(|e| ApiError::design(&e))?;
        self.answer(request.seq, &analysis, rig)
    }

    pub(crate) fn options(&self, rig: &RigRequest) -> ApiResult<(AnalysisOptions, String)> {
        if !(rig.vary.is_finite() && (0.0..=MAX_VARY).contains(&rig.vary)) {
            return Err(ApiError::bad(format!(
                "vary = {} must be between 0 and {MAX_VARY}",
                rig.vary
            )));
        }
        let mut options = AnalysisOptions::default();
        if !rig.enabled {
            options.rig = None;
            return Ok((options, "not run".into()));
        }
        let params = self
            .rig
            .parameters
            .vary(rig.vary, rig.seed)
            .map_err(|e| ApiError::design(&e))?;
        let rig_file = self
            .rig
            .file
            .as_ref()
            .map_or(String::new(), |f| format!(" --rig {}", f.display()));
        let words = if rig.vary == 0.0 {
            format!("{} (as `servolab lab evaluate{rig_file}`)", self.rig.words)
        } else {
            format!(
                "{} varied by up to ±{} % with seed {} (as `servolab lab evaluate{rig_file} \
                 --vary {} --seed {}`)",
                self.rig.words,
                100.0 * rig.vary,
                rig.seed,
                rig.vary,
                rig.seed
            )
        };
        options.rig = Some((params, "rig".into()));
        Ok((options, words))
    }

    fn answer(&self, seq: u64, a: &Analysis, rig: String) -> ApiResult<Evaluation> {
        // The root locus is half the drawing: it is drawn on a second thread meanwhile.
        let (locus, others) = std::thread::scope(|scope| {
            let locus = scope.spawn(|| draw_locus(a));
            let others = [a.bode_figure(), a.step_figure(), a.run_figure()].map(|f| draw(&f));
            let locus = locus
                .join()
                .unwrap_or_else(|_| Err(ApiError::bad("drawing the root locus failed (a bug)")));
            (locus, others)
        });
        let (root_locus, root_locus_transforms) = locus?;
        let [bode, step, run] = others;
        let e = &a.evaluation;
        Ok(Evaluation {
            seq,
            controller: e.controller,
            parameters: e.controller.parameters(),
            transfer_function: e.controller_transfer_function.to_string(),
            roots: roots(&e.controller),
            panels: Panels {
                root_locus,
                root_locus_transforms,
                bode: bode?,
                step: step?,
                run: run?,
            },
            table: a.figures_table(),
            misses: a.misses(),
            headline: Headline {
                rms_model_counts: e.rms_error_counts,
                rms_rig_counts: a.lab.as_ref().map(|l| l.metrics.rms_error_counts),
                gain_margin_db: e.margins.gain_margin.map(|g| g.gain_margin_db.abs()),
                phase_margin_deg: e.margins.phase_margin.map(|p| p.phase_margin_deg),
                sensitivity_peak: a.score.as_ref().map(|s| s.sensitivity_peak),
                closed_loop_stable: e.margins.closed_loop_stable,
            },
            rig,
        })
    }

    /// Answers a [`GainRequest`].
    ///
    /// # Errors
    /// 400 without exactly one target; 422 when no gain gives a stable dominant pair there.
    pub fn gain(&self, request: &GainRequest) -> ApiResult<Controller> {
        check_controller(&request.controller)?;
        let c = request.controller;
        let shape = servolab::feedback::Loop::unit_gain(&c, &self.plant)
            .map_err(|e| ApiError::design(&e))?
            .loop_gain()
            .clone();
        let locus = servolab::design::root_locus::root_locus(&shape, &Default::default())
            .map_err(|e| ApiError::design(&e))?;
        let (solutions, target) = match (request.damping_ratio, request.natural_frequency_rad_s) {
            (Some(z), None) if z > 0.0 && z < 1.0 => {
                (gains_for_damping(&shape, &locus, z), format!("ζ = {z}"))
            }
            (None, Some(w)) if w > 0.0 && w.is_finite() => (
                gains_for_frequency(&shape, &locus, w),
                format!("ωn = {w} rad/s"),
            ),
            _ => {
                return Err(ApiError::bad(
                    "give one target: damping_ratio in (0, 1) or natural_frequency_rad_s > 0",
                ));
            }
        };
        let solutions = solutions.map_err(|e| ApiError::design(&e))?;
        let picked = pick_solution(&solutions, None).ok_or_else(|| ApiError {
            status: 422,
            error: format!(
                "no gain puts a stable, dominant pole pair at {target} on this locus: move the \
                 zeros and poles, or pick another target"
            ),
        })?;
        Ok(c.with_gain(picked.gain))
    }

    /// Answers a [`FormRequest`].
    ///
    /// # Errors
    /// 400 for a target out of range, 422 when the form cannot place the pair.
    pub fn form(&self, request: &FormRequest) -> ApiResult<Controller> {
        let target = PoleTarget::new(request.damping_ratio, request.natural_frequency_rad_s)
            .map_err(|e| ApiError::bad(e.to_string()))?;
        servolab::design(&self.plant, request.kind, &target)
            .map(|d| d.controller)
            .map_err(|e| ApiError::design(&e))
    }

    /// Answers a [`SaveRequest`]: writes the `.m` and the design JSON (never over an input file;
    /// an existing file only with `replace`).
    ///
    /// # Errors
    /// 400 for bad initials, an input file or an existing file; 422 when writing fails.
    pub fn save(
        &self,
        request: &SaveRequest,
        designs: &[StartDesign],
        is_input: impl Fn(&Path) -> bool,
    ) -> ApiResult<Saved> {
        check_controller(&request.controller)?;
        let c = request.controller;
        let name = MFile::file_name(&request.initials, c.kind())
            .map_err(|e| ApiError::bad(e.to_string()))?;
        let folder = PathBuf::from(&request.folder);
        let m_path = folder.join(&name);
        let json_path = m_path.with_extension("json");
        for p in [&m_path, &json_path] {
            if is_input(p) {
                return Err(ApiError::bad(format!(
                    "{} is one of the studio's input files: save to another folder",
                    p.display()
                )));
            }
        }
        let reference = servolab::build_trajectory(
            &servolab::trajectory::TrajectorySpec::brief(),
            self.time_base(),
        )
        .map_err(|e| ApiError::design(&e))?;
        let e = servolab::design::evaluate::evaluate_design(
            &self.plant,
            &c,
            &reference.position_counts,
            &Default::default(),
        )
        .map_err(|e| ApiError::design(&e))?;
        let (Some(rms), Some(peak), Some(chatter)) =
            (e.rms_error_counts, e.peak_command_v, e.chatter_v)
        else {
            return Err(ApiError::bad(
                "the loop diverges on the model: there is no predicted RMS to save; stabilize it first",
            ));
        };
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
        let (method, note) = self.provenance(&c, &request.origin, designs);
        let design = DesignFile::new(c, method, self.plant.clone(), (rms, peak, chatter), note);
        let written = |e: servolab::Error| {
            ApiError::bad(format!("{e}; tick 'replace' or pick another folder"))
        };
        MFile::new(c, Some(rms))
            .write(&m_path, self.plant.sample_time_s(), overwrite)
            .map_err(written)?;
        design.write(&json_path, overwrite).map_err(written)?;
        Ok(Saved {
            m_file: m_path.display().to_string(),
            design_file: json_path.display().to_string(),
            predicted_rms_error_counts: rms,
        })
    }
}

/// A figure's panels as SVG (Part I's and Part II's).
pub(crate) fn draw(f: &Figure) -> ApiResult<Vec<String>> {
    f.render_panels()
        .map_err(|e| ApiError::bad(format!("cannot draw a panel: {e}")))
}

/// The root locus's panels and where each one's data area lies.
fn draw_locus(a: &Analysis) -> ApiResult<(Vec<String>, Vec<AxisTransform>)> {
    let locus = a.root_locus_figure();
    let transforms = (0..locus.panels.len())
        .map(|i| locus.axis_transform(i))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| ApiError::bad(format!("cannot place the root locus: {e}")))?;
    Ok((draw(&locus)?, transforms))
}

impl Context {
    /// How `c` was designed: the claimed placement or loaded design when `c` is exactly that
    /// design, else by hand; with the design file's note.
    fn provenance(
        &self,
        c: &Controller,
        origin: &Origin,
        designs: &[StartDesign],
    ) -> (DesignMethod, String) {
        match origin {
            Origin::PolePlacement {
                damping_ratio,
                natural_frequency_rad_s,
            } => {
                let form = FormRequest {
                    kind: c.kind(),
                    damping_ratio: *damping_ratio,
                    natural_frequency_rad_s: *natural_frequency_rad_s,
                };
                if self.form(&form).is_ok_and(|placed| placed == *c) {
                    return (
                        DesignMethod::PolePlacement,
                        format!(
                            "the {} placed for ζ = {damping_ratio}, ωn = {natural_frequency_rad_s} \
                             rad/s in servolab studio",
                            c.kind()
                        ),
                    );
                }
            }
            Origin::Loaded { name } => {
                if let Some(d) = designs
                    .iter()
                    .find(|d| &d.name == name && d.controller == *c)
                {
                    return (
                        d.method,
                        format!("the run's design {name}, saved unchanged from servolab studio"),
                    );
                }
            }
            Origin::ByHand => {}
        }
        (
            DesignMethod::ByHand,
            "zeros, poles and gain set by hand in servolab studio".into(),
        )
    }
}

/// The gain for a target.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GainRequest {
    /// The controller whose gain is set.
    pub controller: Controller,
    /// The damping ratio asked for.
    #[serde(default)]
    pub damping_ratio: Option<f64>,
    /// The natural frequency asked for, rad/s.
    #[serde(default)]
    pub natural_frequency_rad_s: Option<f64>,
}

/// The pole-placement design of a form.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FormRequest {
    /// The form.
    pub kind: ControllerKind,
    /// ζ of the pair.
    pub damping_ratio: f64,
    /// ωn of the pair, rad/s.
    pub natural_frequency_rad_s: f64,
}

/// Save a controller.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SaveRequest {
    /// The controller.
    pub controller: Controller,
    /// Lower-case initials.
    pub initials: String,
    /// The folder (relative to where the studio was started, or absolute).
    pub folder: String,
    /// Replace existing files (never input files).
    #[serde(default)]
    pub replace: bool,
    /// The design the page last placed or loaded; the saved file names it only when the
    /// controller is still exactly that design (checked), else the design is one by hand.
    #[serde(default)]
    pub origin: Origin,
}

/// Where a saved controller came from, as the page claims it (checked by [`Context::save`]).
#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Origin {
    /// The form's pole placement for this ζ and ωn (the "place" button).
    PolePlacement {
        /// ζ of the pair.
        damping_ratio: f64,
        /// ωn of the pair, rad/s.
        natural_frequency_rad_s: f64,
    },
    /// A design of the run folder, by its name.
    Loaded {
        /// The design's name ([`crate::session::StartDesign::name`]).
        name: String,
    },
    /// Set by hand: dragged, typed or given a gain.
    #[default]
    ByHand,
}

/// What a save wrote.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Saved {
    /// The `.m` file.
    pub m_file: String,
    /// The design JSON.
    pub design_file: String,
    /// The RMS the `.m` states.
    pub predicted_rms_error_counts: f64,
}
