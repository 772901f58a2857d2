//! `--svg FILE` and `--figure-csv FILE`: a command's result drawn by the report's plotting code
//! (`servolab_report::single`), written atomically, never over one of the command's inputs.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use clap::Args;
use servolab::design::evaluate::BodeData;
use servolab::export::{Overwrite, write_atomic};
use servolab::feedback::Loop;
use servolab::lti::frequency::frequency_response;
use servolab::lti::margins::StabilityMargins;
use servolab_report::single::{Figure, bode_figure};

use crate::args::{ControllerArgs, PlantArgs};
use crate::commands::same_file;

/// Where to write the command's figure.
#[derive(Debug, Clone, Default, Args)]
pub struct FigureArgs {
    /// Write the command's figure as SVG, drawn as in the report (`servolab run`), to FILE
    /// (replaced if it exists; never one of the command's input files).
    #[arg(long, value_name = "FILE")]
    pub svg: Option<PathBuf>,
    /// Write the points that figure draws as CSV (panel,x axis,y axis,series,x,y) to FILE.
    #[arg(long = "figure-csv", value_name = "FILE")]
    pub figure_csv: Option<PathBuf>,
}

impl FigureArgs {
    /// Whether a figure file was asked for (the figure need not be built otherwise).
    pub fn wanted(&self) -> bool {
        self.svg.is_some() || self.figure_csv.is_some()
    }

    /// Renders `figure` and writes the files asked for; `inputs` are the command's input files,
    /// which are never overwritten.
    pub fn write(&self, figure: impl FnOnce() -> Result<Figure>, inputs: &[&Path]) -> Result<()> {
        if !self.wanted() {
            return Ok(());
        }
        let targets = [(&self.svg, "--svg"), (&self.figure_csv, "--figure-csv")];
        for (path, flag) in targets {
            if let Some(path) = path {
                refuse_input(path, flag, inputs)?;
            }
        }
        if let (Some(a), Some(b)) = (&self.svg, &self.figure_csv)
            && same_file(a, b)
        {
            bail!(
                "--svg and --figure-csv both name {}: give two different files",
                a.display()
            );
        }
        let rendered = figure()?.render().context("cannot draw the figure")?;
        if let Some(path) = &self.svg {
            write_atomic(path, rendered.svg.as_bytes(), Overwrite::Replace)
                .with_context(|| format!("cannot write the SVG {}", path.display()))?;
        }
        if let Some(path) = &self.figure_csv {
            write_atomic(path, rendered.csv.as_bytes(), Overwrite::Replace)
                .with_context(|| format!("cannot write the figure data {}", path.display()))?;
        }
        Ok(())
    }
}

/// An error when `path` is one of `inputs`.
fn refuse_input(path: &Path, flag: &str, inputs: &[&Path]) -> Result<()> {
    if let Some(input) = inputs.iter().find(|i| same_file(path, i)) {
        bail!(
            "{flag} {} would overwrite the input file {}: write the figure to another file",
            path.display(),
            input.display()
        );
    }
    Ok(())
}

/// Points of the Bode figure of `margins`: those of the report's Bode figures.
pub use servolab::design::evaluate::BODE_POINTS;

/// The input files named by the controller arguments.
pub fn controller_inputs(controller: &ControllerArgs) -> Vec<&Path> {
    controller.controller_file.as_deref().into_iter().collect()
}

/// The input files named by the plant and controller arguments.
pub fn inputs<'a>(plant: &'a PlantArgs, controller: &'a ControllerArgs) -> Vec<&'a Path> {
    let mut files = controller_inputs(controller);
    files.extend(plant.model.as_deref());
    files
}

/// The report's Bode figure of `the_loop` on `grid`: the loop and the closed loop, with the
/// margins `m` and Ms (when known) in the first panel's title, as the report and the studio.
pub fn loop_bode_figure(
    the_loop: &Loop,
    grid: &[f64],
    m: &StabilityMargins,
    sensitivity_peak: Option<f64>,
) -> Result<Figure> {
    let bode = BodeData {
        open_loop: frequency_response(the_loop.loop_gain(), grid)?,
        closed_loop: frequency_response(&the_loop.closed_loop()?, grid)?,
    };
    Ok(bode_figure(&bode, m, sensitivity_peak))
}

/// Ms, the peak of |S| = 1/|1 + D G| on the model over the brief's reference (the number the
/// report and the studio show, from [`servolab_report::single::model_score`]); `None` for a
/// loop whose figures cannot be computed (an unstable closed loop).
pub fn sensitivity_peak(
    plant: &servolab::lti::TransferFunction<servolab::lti::Discrete>,
    controller: &servolab::controller::Controller,
) -> Result<Option<f64>> {
    let reference = servolab::trajectory::build_trajectory(
        &servolab::trajectory::TrajectorySpec::brief(),
        plant.time_base(),
    )?;
    let score = servolab_report::single::model_score(
        plant,
        controller,
        &reference.position_counts,
        &Default::default(),
    )?;
    Ok(score.map(|s| s.sensitivity_peak))
}
