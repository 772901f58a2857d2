//! The report of `servolab run`: results first, then the detail in the order of the brief's
//! semester report.
//!
//! [`render_run`] turns a [`RunResult`] into the HTML page and the figure files; it draws and
//! formats, it recomputes nothing (every number and every curve is a field of the result; a
//! missed specification is a comparison of a figure with its limit). The page: the summary
//! (`summary`: the chosen model in words, the submitted controllers and their missed
//! specifications, the files to hand in, what to try next), the table of contents, the
//! identification (`identification`: data, order selection, validation, the chosen model),
//! the reference and the loop (`trajectory`), one collapsible part per design (`design`), the
//! Part II state-space designs (`state_space`), and every design compared with the
//! RMS-against-peak trade-off (`compare`).
//!
//! Every figure is numbered in its caption and also written as `figures/NN-name.svg` with its data
//! as `figures/NN-name.csv`, so it can be put in a written report.

mod compare;
pub(crate) mod design;
mod hold;
mod identification;
mod state_space;
pub(crate) mod summary;
pub(crate) mod trajectory;

use std::path::PathBuf;

use servolab::pipeline::{LabRig, OutputFile, RunResult};

use crate::error::Result;
use crate::html::{Block, Document, Figure};
use crate::plot::{Plot, render_panels};

/// The folder of the figure files, which a run writes as a whole (a re-run with fewer figures
/// leaves none of the old ones).
pub const FIGURES_FOLDER: &str = "figures";

/// The rendered report: the page and the figure files.
#[derive(Debug, Clone, PartialEq)]
pub struct RunReport {
    /// `report.html`.
    pub html: String,
    /// `figures/NN-name.svg` and `.csv`, in figure order.
    pub figures: Vec<OutputFile>,
}

impl RunReport {
    /// Every file of the report, `report.html` first, as paths relative to the output folder.
    pub fn into_outputs(self) -> Vec<OutputFile> {
        let mut files = vec![OutputFile {
            relative_path: "report.html".into(),
            bytes: self.html.into_bytes(),
        }];
        files.extend(self.figures);
        files
    }
}

/// Renders the whole report.
///
/// # Errors
/// [`crate::ReportError::Plot`] when a plot has nothing drawable.
pub fn render_run(r: &RunResult) -> Result<RunReport> {
    let mut figures = Figures::default();
    let mut doc = Document::new("servolab report: digital control of the DC-motor servo");
    doc.lead = summary::lead(r);
    doc.summary = Some(summary::section(r));
    doc.sections
        .push(identification::data_section(r, &mut figures)?);
    doc.sections
        .push(identification::selection_section(r, &mut figures)?);
    doc.sections
        .push(identification::validation_section(r, &mut figures)?);
    doc.sections.push(identification::model_section(r));
    doc.sections.push(trajectory::section(r, &mut figures)?);
    doc.sections.push(design::section(r, &mut figures)?);
    doc.sections.push(state_space::section(r, &mut figures)?);
    doc.sections.push(compare::section(r, &mut figures)?);
    Ok(RunReport {
        html: doc.render(),
        figures: figures.files,
    })
}

/// Numbers the figures and collects their files.
#[derive(Debug, Default)]
pub(crate) struct Figures {
    files: Vec<OutputFile>,
    count: usize,
}

impl Figures {
    /// A numbered figure of `panels`, `columns` to a row; writes `figures/NN-name.svg` and
    /// `.csv`.
    pub(crate) fn plot(
        &mut self,
        name: &str,
        columns: usize,
        panels: &[Plot],
        caption: &str,
    ) -> Result<Block> {
        let (svgs, csv) = render_panels(panels)?;
        Ok(self.push(name, columns, svgs, caption, Some(csv)))
    }

    /// A numbered figure of ready SVG (a drawing without data: the block diagram).
    pub(crate) fn drawing(&mut self, name: &str, svg: String, caption: &str) -> Block {
        self.push(name, 1, vec![svg], caption, None)
    }

    fn push(
        &mut self,
        name: &str,
        columns: usize,
        panels: Vec<String>,
        caption: &str,
        csv: Option<String>,
    ) -> Block {
        self.count += 1;
        let stem = format!("{FIGURES_FOLDER}/{:02}-{}", self.count, slug(name));
        self.files.push(OutputFile {
            relative_path: PathBuf::from(format!("{stem}.svg")),
            bytes: crate::plot::svg::stack(&panels, columns).into_bytes(),
        });
        let has_data = csv.is_some();
        if let Some(csv) = csv {
            self.files.push(OutputFile {
                relative_path: PathBuf::from(format!("{stem}.csv")),
                bytes: csv.into_bytes(),
            });
        }
        Block::Figure(Figure {
            panels,
            columns,
            number: self.count,
            caption: caption.into(),
            file_stem: stem,
            has_data,
        })
    }
}

/// A file-name part: lower-case letters, digits and dashes.
fn slug(name: &str) -> String {
    let mut out = String::new();
    for c in name.chars() {
        if c.is_ascii_alphanumeric() {
            out.push(c.to_ascii_lowercase());
        } else if !out.ends_with('-') && !out.is_empty() {
            out.push('-');
        }
    }
    out.trim_end_matches('-').to_string()
}

/// The lab figures' name in column heads and legends ("lab RMS", as `summary.json`'s `lab_*`
/// keys): "lab" is the virtual rig's run, as the summary's first line says.
pub(crate) fn lab_label(r: &RunResult) -> &'static str {
    match r.lab_rig {
        Some(LabRig::DataRig) => "lab",
        Some(LabRig::Generic) => "lab (generic rig)",
        None => "lab (not run)",
    }
}

/// The rig the lab figures come from, in sentences ("on the virtual rig").
pub(crate) fn lab_rig_name(r: &RunResult) -> &'static str {
    match r.lab_rig {
        Some(LabRig::DataRig) => "virtual rig",
        Some(LabRig::Generic) => "generic virtual rig",
        None => "rig (not run)",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slugs_are_file_names() {
        assert_eq!(slug("pidlead (tuned): Bode"), "pidlead-tuned-bode");
        assert_eq!(slug("  ζ grid "), "grid");
    }
}
