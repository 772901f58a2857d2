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
pub(crate) mod identification;
mod state_space;
pub(crate) mod summary;
pub(crate) mod trajectory;

use std::path::PathBuf;

use servolab::pipeline::{LabRig, OutputFile, RunResult};

use crate::error::Result;
use crate::html::{Block, Document, Figure, Section};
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
    type Part = fn(&RunResult, &mut Figures) -> Result<Section>;
    let parts: [Part; 8] = [
        identification::data_section,
        identification::selection_section,
        identification::validation_section,
        |r, _| Ok(identification::model_section(r)),
        trajectory::section,
        design::section,
        state_space::section,
        compare::section,
    ];
    doc.sections = figures.side_by_side(&parts, |part, f| part(r, f), |s| &mut s.blocks)?;
    Ok(RunReport {
        html: doc.render(),
        figures: figures.into_files(),
    })
}

/// Numbers the figures and collects their files.
#[derive(Debug, Default)]
pub(crate) struct Figures {
    files: Vec<FigureFile>,
    count: usize,
}

/// One file of a numbered figure, named when the report is done (parts drawn side by side are
/// renumbered when they are put in order).
#[derive(Debug)]
struct FigureFile {
    number: usize,
    slug: String,
    extension: &'static str,
    bytes: Vec<u8>,
}

/// `figures/NN-name`: a figure's files without the extension.
fn stem(number: usize, slug: &str) -> String {
    format!("{FIGURES_FOLDER}/{number:02}-{slug}")
}

impl Figures {
    /// Builds one part per item on the thread pool, each numbering its figures from 1, and puts
    /// them in item order as if built one after another: the same page and files, bit for bit,
    /// as a loop over the items (`blocks` reaches a part's blocks to renumber them). The first
    /// failing item, in item order, is the error.
    pub(crate) fn side_by_side<I: Sync, T: Send>(
        &mut self,
        items: &[I],
        build: impl Fn(&I, &mut Figures) -> Result<T> + Sync,
        blocks: impl Fn(&mut T) -> &mut [Block],
    ) -> Result<Vec<T>> {
        use rayon::prelude::*;
        let parts: Vec<Result<(T, Figures)>> = items
            .par_iter()
            .map(|item| {
                let mut own = Figures::default();
                build(item, &mut own).map(|part| (part, own))
            })
            .collect();
        let mut out = Vec::with_capacity(parts.len());
        for part in parts {
            let (mut part, own) = part?;
            self.absorb(own, blocks(&mut part));
            out.push(part);
        }
        Ok(out)
    }

    /// Appends a part's figures after this one's, renumbering the part's blocks to match.
    fn absorb(&mut self, part: Figures, blocks: &mut [Block]) {
        let offset = self.count;
        renumber(blocks, offset);
        self.files.extend(part.files.into_iter().map(|mut f| {
            f.number += offset;
            f
        }));
        self.count += part.count;
    }

    /// The figure files, in figure order.
    fn into_files(self) -> Vec<OutputFile> {
        self.files
            .into_iter()
            .map(|f| OutputFile {
                relative_path: PathBuf::from(format!(
                    "{}.{}",
                    stem(f.number, &f.slug),
                    f.extension
                )),
                bytes: f.bytes,
            })
            .collect()
    }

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
        let (number, slug) = (self.count, slug(name));
        let has_data = csv.is_some();
        self.files.push(FigureFile {
            number,
            slug: slug.clone(),
            extension: "svg",
            bytes: crate::plot::svg::stack(&panels, columns).into_bytes(),
        });
        if let Some(csv) = csv {
            self.files.push(FigureFile {
                number,
                slug: slug.clone(),
                extension: "csv",
                bytes: csv.into_bytes(),
            });
        }
        Block::Figure(Figure {
            panels,
            columns,
            number,
            caption: caption.into(),
            file_stem: stem(number, &slug),
            has_data,
        })
    }
}

/// Adds `offset` to the number of every figure in `blocks` (in collapsible parts too) and names
/// its files to match.
fn renumber(blocks: &mut [Block], offset: usize) {
    for block in blocks {
        match block {
            Block::Figure(f) => {
                f.number += offset;
                if let Some((_, slug)) = f.file_stem.split_once('-') {
                    f.file_stem = stem(f.number, slug);
                }
            }
            Block::Details { blocks, .. } => renumber(blocks, offset),
            _ => {}
        }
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
