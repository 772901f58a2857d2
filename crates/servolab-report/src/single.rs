//! The report's figures for one controller: a student's own design gets the root locus on the
//! labelled ζ/ωn grid, the Bode diagram with its margins and Ms, the step response, and the
//! trajectory's tracking, error and command v with the ±4 V band, on the model and on the rig.
//!
//! Every panel is drawn by the report's own builders (the `run` module's design part), so a
//! figure here is the report's figure of the same design. The entry points:
//!
//! - [`analyze`]: one controller on one model (and a rig, if given): its [`DesignEvaluation`],
//!   its root locus, its score over the model (Ms) and its lab run, every number computed by the
//!   `servolab` core;
//! - [`Analysis`]'s figure methods and [`Analysis::figures_table`] / [`Analysis::misses`] (the
//!   report's figures table and its specification checks);
//! - the figure functions of plain result structs ([`root_locus_figure`], [`bode_figure`],
//!   [`step_figure`], [`run_figure`], [`reference_figure`]) for commands that hold only part of
//!   an analysis;
//! - [`Figure::render`]: the panels as SVG (each, and stacked in one document) with the data
//!   behind them as CSV, the same points in both.
//!
//! ```
//! use servolab_report::single::{AnalysisOptions, analyze};
//! let plant = servolab::brief::g1_zoh(0.04).unwrap();
//! let a = analyze(&plant, &servolab::brief::default_lead(), &AnalysisOptions::default()).unwrap();
//! let bode = a.bode_figure().render().unwrap();
//! assert!(bode.svg.contains("phase of L") && bode.csv.contains("∠L"));
//! ```

use num_complex::Complex64;
use serde::Serialize;
use servolab::controller::{Controller, ControllerKind};
use servolab::design::evaluate::{BodeData, DesignEvaluation, evaluate_design};
use servolab::design::root_locus::{RootLocus, RootLocusOptions, root_locus};
use servolab::design::specs::{SpecFigures, SpecLimits, missed_specs};
use servolab::design::targets::{ZPlaneGrid, default_z_plane_grid};
use servolab::design::tune::{Constraints, Score, TuneOptions, score_design};
use servolab::design::verdict::hold_error_counts;
use servolab::lab::evaluate::{EvaluationOptions, LabEvaluation, evaluate_on_rig};
use servolab::lab::rig::RigParameters;
use servolab::lti::margins::StabilityMargins;
use servolab::lti::time_response::StepAnalysis;
use servolab::lti::{Discrete, TransferFunction};
use servolab::simulate::{LoopOptions, LoopSamples};
use servolab::trajectory::{Trajectory, TrajectorySpec, build_trajectory};

use crate::error::Result;
use crate::format;
use crate::plot::{AxisTransform, Plot, axis_transform, render_panel_svgs, render_panels};
use crate::run::design::{
    RootLocusView, bode_plots, figures_rows, root_locus_plot, run_plots, step_plot,
};
pub use crate::specs::Miss;
use crate::specs::{AdviceSetting, MissContext, in_words};

/// The panels of one figure and how many go to a row.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// The panels.
    pub panels: Vec<Plot>,
    /// Panels to a row in the stacked SVG.
    pub columns: usize,
}

/// A figure drawn: each panel's SVG, all of them in one standalone SVG document, and the data.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RenderedFigure {
    /// Each panel as an `<svg>` element.
    pub panels: Vec<String>,
    /// The panels laid out `columns` to a row in one SVG document (what `--svg` writes).
    pub svg: String,
    /// The points the SVG draws, under [`crate::plot::CSV_HEADER`] (what `--figure-csv` writes).
    pub csv: String,
}

impl Figure {
    /// Draws the figure (module doc).
    ///
    /// # Errors
    /// [`crate::ReportError::Plot`] when a panel has nothing drawable.
    pub fn render(&self) -> Result<RenderedFigure> {
        let (panels, csv) = render_panels(&self.panels)?;
        let svg = crate::plot::svg::stack(&panels, self.columns);
        Ok(RenderedFigure { panels, svg, csv })
    }

    /// Each panel's SVG only, as [`Figure::render`] draws it (no stacked document, no CSV).
    ///
    /// # Errors
    /// [`crate::ReportError::Plot`] when a panel has nothing drawable.
    pub fn render_panels(&self) -> Result<Vec<String>> {
        render_panel_svgs(&self.panels)
    }

    /// Where panel `index`'s data area lies in its SVG (linear panels), as [`Figure::render`]
    /// draws it.
    ///
    /// # Errors
    /// No such panel, a log axis, or nothing drawable.
    pub fn axis_transform(&self, index: usize) -> Result<AxisTransform> {
        let plot = self
            .panels
            .get(index)
            .ok_or_else(|| crate::ReportError::Plot {
                reason: format!("the figure has no panel {index}"),
            })?;
        // `render` draws the thinned plot, whose ranges are the plot's own (`thinned` fixes
        // them) on the same layout: no need to thin it again here.
        axis_transform(plot)
    }
}

/// The root locus on the whole unit disk and near z = 1, with the ζ/ωn grid and the closed-loop
/// poles; `kind` names the form in the titles.
pub fn root_locus_figure(
    kind: &str,
    grid: &ZPlaneGrid,
    locus: &RootLocus,
    closed_loop_poles: &[Complex64],
) -> Figure {
    let view = |v| root_locus_plot(grid, locus, closed_loop_poles, kind, v);
    Figure {
        panels: vec![view(RootLocusView::Full), view(RootLocusView::NearOne)],
        columns: 2,
    }
}

/// |L| and |T| with the crossovers, and ∠L with the phase margin; Ms in the first panel's title
/// when given.
pub fn bode_figure(
    bode: &BodeData,
    margins: &StabilityMargins,
    sensitivity_peak: Option<f64>,
) -> Figure {
    bode_panels_figure(bode_plots(bode, margins), sensitivity_peak)
}

/// The Bode figure of `panels` ([`bode_figure`]'s): Ms in the first panel's title when given.
pub(crate) fn bode_panels_figure(mut panels: Vec<Plot>, sensitivity_peak: Option<f64>) -> Figure {
    if let (Some(ms), Some(first)) = (sensitivity_peak, panels.first_mut()) {
        first.title = format!("{} (Ms {})", first.title, format::number(ms, 3));
    }
    Figure { panels, columns: 2 }
}

/// The closed loop's unit-step response.
pub fn step_figure(kind: &str, step: &StepAnalysis) -> Figure {
    Figure {
        panels: vec![step_plot(step, kind)],
        columns: 1,
    }
}

/// Tracking, error and command v with the ±`command_limit_v` band on the reference
/// `(time_s, reference_counts)`: predicted on the model and measured on the rig (named
/// `rig_name`), either absent.
pub fn run_figure(
    kind: &str,
    reference: (&[f64], &[f64]),
    predicted: Option<&LoopSamples>,
    rig: Option<(&str, &LoopSamples)>,
    command_limit_v: f64,
) -> Figure {
    Figure {
        panels: run_plots(reference, predicted, rig, command_limit_v, kind),
        columns: 3,
    }
}

/// The reference's position and velocity.
pub fn reference_figure(reference: &Trajectory) -> Figure {
    Figure {
        panels: crate::run::trajectory::reference_plots(reference).to_vec(),
        columns: 2,
    }
}

/// What [`analyze`] runs: the loop, the constraints the misses are judged by, and the rig.
#[derive(Debug, Clone, PartialEq)]
pub struct AnalysisOptions {
    /// The model's loop (the command limit).
    pub loop_options: LoopOptions,
    /// The specifications.
    pub constraints: Constraints,
    /// The rig to run the controller on, with its name; `None`: the model only.
    pub rig: Option<(RigParameters, String)>,
    /// Travel from the start beyond which the beam hits the bumpers, ± counts.
    pub travel_limit_counts: f64,
}

impl Default for AnalysisOptions {
    /// The brief's loop and limit, the default constraints, the default rig.
    fn default() -> Self {
        AnalysisOptions {
            loop_options: LoopOptions::default(),
            constraints: Constraints::default(),
            rig: Some((RigParameters::default(), "rig".into())),
            travel_limit_counts: servolab::brief::TRAVEL_LIMIT_COUNTS,
        }
    }
}

/// One controller on one model and, when asked, on the rig.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Analysis {
    /// The form.
    pub kind: ControllerKind,
    /// Everything the model predicts.
    pub evaluation: DesignEvaluation,
    /// The loop shape D(z)G(z)/K whose locus is drawn.
    pub loop_shape: TransferFunction<Discrete>,
    /// The root locus over the gain.
    pub root_locus: RootLocus,
    /// The z-plane's ζ/ωn grid.
    pub grid: ZPlaneGrid,
    /// The reference.
    pub reference: Trajectory,
    /// The tuners' figures on the model (Ms, Mt, the hold error); `None` if they could not be
    /// computed (an unstable loop).
    pub score: Option<Score>,
    /// The run on the rig.
    pub lab: Option<LabEvaluation>,
    /// The rig's name.
    pub rig_name: String,
    /// The constraints the misses are judged by.
    pub constraints: Constraints,
    /// The command limit, ± volts.
    pub command_limit_v: f64,
}

/// The tuners' figures of `controller` on `plant` over `reference` (Ms, Mt, the hold error,
/// judged by the options' constraints); `None` when they cannot be computed (an unstable loop).
/// [`analyze`] and the CLI's `bode` and `margins` take Ms from here, so they print one number.
///
/// # Errors
/// Bad tuner options for the plant (a reference or sample time it cannot use).
pub fn model_score(
    plant: &TransferFunction<Discrete>,
    controller: &Controller,
    reference: &[f64],
    options: &AnalysisOptions,
) -> std::result::Result<Option<Score>, servolab::Error> {
    let mut tune = TuneOptions::for_plant(controller.kind(), plant, reference)?;
    tune.constraints = options.constraints;
    Ok(score_design(
        std::slice::from_ref(plant),
        reference,
        &options.loop_options,
        &tune,
        controller,
    )
    .ok())
}

/// Evaluates `controller` on `plant` and on the options' rig (module doc).
///
/// # Errors
/// Bad parameters or options, a plant that is not strictly proper, a rig at another sample
/// time, a controller whose own output overflows on the rig.
pub fn analyze(
    plant: &TransferFunction<Discrete>,
    controller: &Controller,
    options: &AnalysisOptions,
) -> std::result::Result<Analysis, servolab::Error> {
    let reference = build_trajectory(&TrajectorySpec::brief(), plant.time_base())?;
    let r = &reference.position_counts;
    let evaluation = evaluate_design(plant, controller, r, &options.loop_options)?;
    let loop_shape = servolab::feedback::Loop::unit_gain(controller, plant)?
        .loop_gain()
        .clone();
    let root_locus = root_locus(&loop_shape, &RootLocusOptions::default())?;
    let score = model_score(plant, controller, r, options)?;
    let (lab, rig_name) = match &options.rig {
        Some((rig, name)) => {
            let evaluation_options = EvaluationOptions {
                command_limit_v: options.loop_options.command_limit_v,
                travel_limit_counts: options.travel_limit_counts,
            };
            let sampled = evaluation.sampled_controller();
            let lab = evaluate_on_rig(rig, &sampled, r, &evaluation_options)?;
            (Some(lab), name.clone())
        }
        None => (None, "rig (not run)".into()),
    };
    Ok(Analysis {
        kind: controller.kind(),
        grid: default_z_plane_grid(plant.sample_time_s())?,
        evaluation,
        loop_shape,
        root_locus,
        reference,
        score,
        lab,
        rig_name,
        constraints: options.constraints,
        command_limit_v: options.loop_options.command_limit_v,
    })
}

impl Analysis {
    /// [`root_locus_figure`] of this design.
    pub fn root_locus_figure(&self) -> Figure {
        root_locus_figure(
            &self.kind.to_string(),
            &self.grid,
            &self.root_locus,
            &self.evaluation.closed_loop_poles,
        )
    }

    /// [`bode_figure`] of this design, with Ms on the model.
    pub fn bode_figure(&self) -> Figure {
        bode_figure(
            &self.evaluation.bode,
            &self.evaluation.margins,
            self.score.as_ref().map(|s| s.sensitivity_peak),
        )
    }

    /// [`step_figure`] of this design.
    pub fn step_figure(&self) -> Figure {
        step_figure(&self.kind.to_string(), &self.evaluation.step)
    }

    /// [`run_figure`] of this design: predicted and on the rig.
    pub fn run_figure(&self) -> Figure {
        run_figure(
            &self.kind.to_string(),
            (&self.reference.time_s, &self.reference.position_counts),
            Some(&self.evaluation.trajectory_run.samples),
            self.lab
                .as_ref()
                .map(|l| (self.rig_name.as_str(), &l.samples)),
            self.command_limit_v,
        )
    }

    /// The report's figures table (figure, predicted, on the rig), with Ms and the error over the
    /// final hold.
    pub fn figures_table(&self) -> Vec<Vec<String>> {
        let mut rows = figures_rows(&self.evaluation, self.lab.as_ref());
        let opt = format::optional;
        rows.push(vec![
            "Ms on the model".into(),
            opt(self.score.as_ref().map(|s| s.sensitivity_peak), 4),
            "—".into(),
        ]);
        let hold = |s: &LoopSamples| hold_error_counts(s, servolab::pipeline::HOLD_S);
        rows.push(vec![
            "mean |e| over the final hold (counts)".into(),
            opt(hold(&self.evaluation.trajectory_run.samples), 4),
            opt(self.lab.as_ref().and_then(|l| hold(&l.samples)), 4),
        ]);
        rows
    }

    /// Every specification the design misses (the core's one check,
    /// [`servolab::design::specs::missed_specs`], under this analysis's constraints), in words.
    pub fn misses(&self) -> Vec<Miss> {
        let figures = SpecFigures::of_design(
            &self.evaluation,
            self.score.as_ref(),
            self.lab.as_ref().map(|l| (l.metrics, l.travel.exceeded)),
            &self.reference.position_counts,
        );
        let missed = missed_specs(&figures, &SpecLimits::from_constraints(&self.constraints));
        in_words(
            &missed,
            &MissContext {
                constraints: &self.constraints,
                lab_name: self.lab.as_ref().map(|_| self.rig_name.as_str()),
                setting: AdviceSetting::SingleController,
            },
        )
    }
}
