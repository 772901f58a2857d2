//! `servolab grade DIR`: every controller file of a folder on the virtual rig, for an instructor.
//!
//! Each `*.m` file is read with the brief's format ([`MFile`]), or as a Part II state-space file
//! (one that assigns `Phi`, type `ss`), and run on the rig over the reference trajectory. The verdict, in this order of precedence:
//!
//! - `unreadable: …` — the file does not parse (the reason is given; grading goes on);
//! - `diverged` — the loop on the rig left every sensible bound;
//! - `hit the bumpers` — the beam travelled beyond the travel limit;
//! - `beam never moves` — the lab RMS is within 1 % of the reference's own RMS (the error
//!   is the reference: the command stayed below the friction's breakaway level); failing;
//! - `saturates` — the controller asked for more than the command limit on more than 5 % of
//!   the samples (the saturation specification's limit; a few clipped samples are not a
//!   verdict);
//! - `worse than predicted` — lab RMS above (1 + tolerance) × the RMS the file states;
//! - `no prediction` — the file states no RMS;
//! - `ok` — otherwise.
//!
//! Beside the verdict, every specification the run misses on the rig
//! ([`servolab::design::specs`]: chatter, more than 5 % of samples saturated, peak |v|, the
//! bumpers, a beam that never moves) is listed, in the table and as `missed_specs` in `--json`;
//! the verdicts `hit the bumpers`, `beam never moves` and `saturates` are those misses, so the
//! verdict and the flags follow one rule.
//!
//! A folder with no `.m` file, or that cannot be read, is an error (exit 2); unreadable files
//! are rows of the table, not errors, so one bad submission does not stop the grading.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use serde::Serialize;
use servolab::controller::Controller;
use servolab::design::specs::{MissedSpec, Spec, SpecLimits, misses};
use servolab::export::controller_files::MFile;
use servolab::lab::evaluate::{EvaluationOptions, evaluate_on_rig};
use servolab::lab::rig::RigParameters;

use super::lab::{describe_variation, rig_reference, varied_rig};
use super::show;
use crate::args::GradeArgs;

/// One graded file.
#[derive(Debug, Serialize)]
struct Grade {
    file: String,
    /// The form (`lead`, …) or `ss` for a Part II state-space file.
    kind: String,
    controller: Option<Controller>,
    predicted_rms_error_counts: Option<f64>,
    lab_rms_error_counts: Option<f64>,
    peak_command_v: Option<f64>,
    saturated_fraction: Option<f64>,
    hit_bumpers: Option<bool>,
    verdict: String,
    /// Every specification missed on the rig (`[]`: none, or the file was not run).
    missed_specs: Vec<show::Flag>,
    /// The same, in words, for the table.
    #[serde(skip)]
    missed_words: Vec<String>,
}

impl Grade {
    /// This grade with the specifications `missed` on the rig.
    fn with_missed(mut self, missed: &[MissedSpec]) -> Self {
        self.missed_specs = show::flags(missed);
        self.missed_words = missed.iter().map(show::words).collect();
        self
    }
}

#[derive(Serialize)]
struct GradeReport<'a> {
    rig_source: &'a str,
    tolerance: f64,
    grades: &'a [Grade],
}

pub fn run(args: &GradeArgs) -> Result<()> {
    if !(args.tolerance.is_finite() && args.tolerance >= 0.0) {
        bail!("--tolerance must be a finite fraction ≥ 0 (e.g. 0.25 for 25 %)");
    }
    let files = controller_files(&args.dir)?;
    let (rig, source) = varied_rig(&args.rig)?;
    let source = format!("{source}{}", describe_variation(&args.rig));
    let (reference, options) = rig_reference(&rig, args.limit_v, args.travel_limit_counts)?;
    let limits = show::limits_for(args.limit_v);
    let grades: Vec<Grade> = files
        .iter()
        .map(|path| grade(path, &rig, &reference, &options, args.tolerance, &limits))
        .collect::<Result<_>>()?;
    let mut out = std::io::stdout().lock();
    if args.json {
        serde_json::to_writer(
            &mut out,
            &GradeReport {
                rig_source: &source,
                tolerance: args.tolerance,
                grades: &grades,
            },
        )?;
        writeln!(out)?;
    } else {
        print_table(&mut out, &source, &grades)?;
    }
    Ok(())
}

/// The `.m` files of `dir`, sorted by name.
fn controller_files(dir: &Path) -> Result<Vec<PathBuf>> {
    let entries = std::fs::read_dir(dir)
        .with_context(|| format!("cannot read the folder {}", dir.display()))?;
    let mut files = Vec::new();
    for entry in entries {
        let path = entry
            .with_context(|| format!("cannot read the folder {}", dir.display()))?
            .path();
        if path.is_file() && path.extension().is_some_and(|e| e == "m") {
            files.push(path);
        }
    }
    files.sort();
    if files.is_empty() {
        bail!("{} holds no .m controller files to grade", dir.display());
    }
    Ok(files)
}

fn grade(
    path: &Path,
    rig: &RigParameters,
    reference: &[f64],
    options: &EvaluationOptions,
    tolerance: f64,
    limits: &SpecLimits,
) -> Result<Grade> {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    match super::statespace::read_state_space_file(path) {
        Ok(Some(file)) => {
            let (path, file) = (path, &file);
            return Ok(grade_state_space(
                (path, name, file),
                rig,
                reference,
                options,
                tolerance,
                limits,
            ));
        }
        Ok(None) => {}
        Err(e) => return Ok(unreadable(name, &e)),
    }
    let file = match MFile::read(path) {
        Ok(file) => file,
        Err(e) => return Ok(unreadable(name, &e)),
    };
    let rig_time_base = servolab::lti::Discrete::new(rig.timing.sample_time_s)?;
    let sampled = match super::simulate::controller_from_file(path, rig_time_base, "the rig") {
        Ok(sampled) => sampled,
        Err(e) => return Ok(refused(name, &file, &e)),
    };
    let lab = evaluate_on_rig(rig, &sampled, reference, options)
        .with_context(|| format!("cannot evaluate {name} on the rig"))?;
    let m = lab.metrics;
    let diverged = !(m.rms_error_counts.is_finite() && m.peak_command_v.is_finite());
    let missed = show::run_specs(&m, Some(lab.travel.exceeded), reference, limits);
    let verdict = verdict(
        diverged,
        &m,
        &missed,
        file.predicted_rms_error_counts,
        tolerance,
    );
    Ok(Grade {
        file: name,
        kind: file.controller.kind().to_string(),
        controller: Some(file.controller),
        predicted_rms_error_counts: file.predicted_rms_error_counts,
        lab_rms_error_counts: (!diverged).then_some(m.rms_error_counts),
        peak_command_v: (!diverged).then_some(m.peak_command_v),
        saturated_fraction: Some(m.saturated_fraction),
        hit_bumpers: Some(lab.travel.exceeded),
        verdict,
        missed_specs: Vec::new(),
        missed_words: Vec::new(),
    }
    .with_missed(if diverged {
        &[] // a diverged run has no figures to judge: its verdict says so
    } else {
        &missed
    }))
}

/// The grade of a file that was read but cannot run on the rig (e.g. its sample time is not the
/// rig's).
fn refused(name: String, file: &MFile, e: &anyhow::Error) -> Grade {
    Grade {
        file: name,
        kind: file.controller.kind().to_string(),
        controller: Some(file.controller),
        predicted_rms_error_counts: file.predicted_rms_error_counts,
        lab_rms_error_counts: None,
        peak_command_v: None,
        saturated_fraction: None,
        hit_bumpers: None,
        verdict: format!("refused: {e:#}"),
        missed_specs: Vec::new(),
        missed_words: Vec::new(),
    }
}

/// The verdict of the module doc, for a file that was read and run; `missed` are the run's
/// missed specifications ([`show::run_specs`]), whose bumpers, beam-moves and saturation misses
/// are the verdicts of the same names.
fn verdict(
    diverged: bool,
    m: &servolab::simulate::LoopMetrics,
    missed: &[MissedSpec],
    predicted: Option<f64>,
    tolerance: f64,
) -> String {
    if diverged {
        "diverged".to_string()
    } else if misses(missed, Spec::Travel).is_some() {
        "hit the bumpers".into()
    } else if let Some(still) = misses(missed, Spec::BeamMoves) {
        format!(
            "beam never moves (failing): lab RMS {} counts is within 1 % of the reference's \
             own RMS {} counts; the command (peak |v| {} V) stays below the friction's breakaway",
            show::number(still.value, 5),
            show::number(still.limit, 5),
            show::number(m.peak_command_v, 3)
        )
    } else if let Some(s) = misses(missed, Spec::Saturation) {
        format!(
            "saturates ({} % of the samples, over {} %)",
            show::number(100.0 * s.value, 3),
            show::number(100.0 * s.limit, 3)
        )
    } else {
        match predicted {
            None => "no prediction".into(),
            Some(p) if m.rms_error_counts > (1.0 + tolerance) * p => "worse than predicted".into(),
            Some(_) => "ok".into(),
        }
    }
}

/// A graded Part II file (`<initials>ss….m`): its type is `ss`.
fn grade_state_space(
    (path, name, file): (&Path, String, &servolab::statespace::mfile::ReadBack),
    rig: &RigParameters,
    reference: &[f64],
    options: &EvaluationOptions,
    tolerance: f64,
    limits: &SpecLimits,
) -> Grade {
    let predicted = file.predicted_rms_error_counts;
    let lab = match super::statespace::evaluate_state_space_file(path, &file.design, rig, options) {
        Ok(lab) => lab,
        Err(e) => {
            return Grade {
                kind: "ss".into(),
                predicted_rms_error_counts: predicted,
                verdict: format!("refused: {e:#}"),
                ..unreadable(name, &e)
            };
        }
    };
    let m = lab.metrics;
    let missed = show::run_specs(&m, Some(lab.travel.exceeded), reference, limits);
    Grade {
        file: name,
        kind: "ss".into(),
        controller: None,
        predicted_rms_error_counts: predicted,
        lab_rms_error_counts: Some(m.rms_error_counts),
        peak_command_v: Some(m.peak_command_v),
        saturated_fraction: Some(m.saturated_fraction),
        hit_bumpers: Some(lab.travel.exceeded),
        verdict: verdict(false, &m, &missed, predicted, tolerance),
        missed_specs: Vec::new(),
        missed_words: Vec::new(),
    }
    .with_missed(&missed)
}

/// The row of a file that could not be read.
fn unreadable(name: String, e: &dyn std::fmt::Display) -> Grade {
    Grade {
        file: name,
        kind: "—".into(),
        controller: None,
        predicted_rms_error_counts: None,
        lab_rms_error_counts: None,
        peak_command_v: None,
        saturated_fraction: None,
        hit_bumpers: None,
        verdict: format!("unreadable: {e:#}"),
        missed_specs: Vec::new(),
        missed_words: Vec::new(),
    }
}

fn print_table(out: &mut impl Write, source: &str, grades: &[Grade]) -> Result<()> {
    writeln!(out, "rig  {source}")?;
    writeln!(
        out,
        "{:<20} {:<8} {:>14} {:>13} {:>10}  verdict",
        "file", "type", "predicted RMS", "lab RMS", "peak |v|"
    )?;
    for g in grades {
        let missed = if g.missed_words.is_empty() {
            String::new()
        } else {
            format!("  ✗ MISSED: {}", g.missed_words.join("; "))
        };
        writeln!(
            out,
            "{:<20} {:<8} {:>14} {:>13} {:>10}  {}{missed}",
            g.file,
            g.kind,
            show::optional(g.predicted_rms_error_counts, 5),
            show::optional(g.lab_rms_error_counts, 5),
            show::optional(g.peak_command_v, 3),
            g.verdict
        )?;
    }
    writeln!(
        out,
        "(RMS in counts; peak |v| is the largest command asked for, V; the specifications \
         checked on the rig: chatter, saturation, peak |v|, the bumpers, the beam moves)"
    )?;
    Ok(())
}
