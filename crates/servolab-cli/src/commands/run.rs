//! `servolab run`: the whole job, and `servolab config init`.
//!
//! The pipeline ([`servolab::pipeline`]) computes everything first; only then are the outputs
//! written, as one transaction ([`OutputTransaction`]: staged beside the folder, then swapped
//! in), so a failure anywhere leaves the output folder as it was. The folder's layout:
//!
//! ```text
//! servolab-out/
//!   report.html                    the report (self-contained)
//!   figures/NN-name.svg, .csv      every figure of the report, and its data
//!   summary.json                   predicted and lab figures of every design
//!   model.json                     the chosen model (accepted by --model)
//!   controllers/<initials><type>.m the submitted controller of each form, and each Part II
//!                                  design (<initials>ss….m)
//!   designs/<type>-<method>.json   every design (method pole-placement or tuned) with its plant
//!   data.mat, data.rig.json        the rig's experiments and its parameters (rig runs only)
//! ```
//!
//! Re-running replaces these files and keeps everything else in the folder; in
//! `controllers/`, `designs/` and `figures/` it also removes what the last run wrote and this
//! one does not (listed in the folder's `.servolab-outputs`), and names any other file it keeps
//! there; an
//! input file is never overwritten (a `--data` file inside the output folder is refused if it has an output's name).

use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use servolab::export::transaction::OutputTransaction;
use servolab::export::{Overwrite, write_atomic};
use servolab::pipeline::config::{EXAMPLE_CONFIG, RunConfig};
use servolab::pipeline::{
    CONTROLLERS_FOLDER, DESIGNS_FOLDER, DesignKind, OutputFile, RunResult, Summary, run_pipeline,
};
use servolab_report::run::FIGURES_FOLDER;

use crate::args::{ConfigCommand, RunArgs};
use crate::commands::show;
use crate::progress::Bars;

pub fn run(args: &RunArgs) -> Result<()> {
    let config = load_config(args)?;
    let transaction = OutputTransaction::begin(&config.output_dir).with_context(|| {
        format!(
            "cannot prepare the output folder {}",
            config.output_dir.display()
        )
    })?;
    run_into(args, &config, transaction)
}

fn run_into(args: &RunArgs, config: &RunConfig, transaction: OutputTransaction) -> Result<()> {
    let out_dir = config.output_dir.clone();
    let show = !(args.quiet || args.json) && std::io::stderr().is_terminal();
    let progress = Bars::new(show, true);
    let result = run_pipeline(config, &progress).context("the run failed; nothing was written")?;
    progress.finish();
    let report = servolab_report::render_run(&result).context("cannot render the report")?;
    let mut files = result.outputs()?;
    files.extend(report.into_outputs());
    refuse_overwriting_inputs(config, &out_dir, &files)?;
    let committed = transaction
        .replacing_folder(CONTROLLERS_FOLDER)
        .replacing_folder(DESIGNS_FOLDER)
        .replacing_folder(FIGURES_FOLDER)
        .commit(
            files
                .iter()
                .map(|f| (f.relative_path.as_path(), f.bytes.as_slice())),
        )
        .with_context(|| format!("cannot write into {}; it is as it was", out_dir.display()))?;
    if !committed.kept.is_empty() {
        let names: Vec<String> = committed
            .kept
            .iter()
            .map(|p| p.display().to_string())
            .collect();
        eprintln!(
            "kept {} file(s) in the folders servolab writes that it has no record of writing: {}",
            names.len(),
            names.join(", ")
        );
    }
    let mut out = std::io::stdout().lock();
    if args.json {
        out.write_all(result.summary_json()?.as_bytes())?;
    } else if !args.quiet {
        print_summary(&mut out, &result, &out_dir, &files)?;
    }
    Ok(())
}

pub fn config(command: &ConfigCommand) -> Result<()> {
    match command {
        ConfigCommand::Init { output, force } => {
            let overwrite = if *force {
                Overwrite::Replace
            } else {
                Overwrite::Refuse
            };
            write_atomic(output, EXAMPLE_CONFIG.as_bytes(), overwrite)?;
            println!(
                "wrote {} (every option with its default; edit and pass it with --config)",
                output.display()
            );
            Ok(())
        }
    }
}

/// The configuration: a file or the defaults, with the command line's overrides on top.
fn load_config(args: &RunArgs) -> Result<RunConfig> {
    let mut config = match &args.config {
        Some(path) => RunConfig::read(path)
            .with_context(|| format!("cannot use {} as the run configuration", path.display()))?,
        None => RunConfig::default(),
    };
    if let Some(data) = &args.data {
        config.data.file = Some(data.clone());
    }
    if let Some(map) = &args.variables {
        config.data.variables = map.clone();
    }
    if let Some(out) = &args.out {
        config.output_dir = out.clone();
    }
    if let Some(seed) = args.seed {
        config.data.seed = seed;
    }
    if let Some(initials) = &args.initials {
        config.initials = initials.clone();
    }
    if let Some(candidates) = args.candidates {
        config.design.candidates = candidates;
    }
    config.validate()?;
    Ok(config)
}

/// A user's data file must not be one of the outputs.
fn refuse_overwriting_inputs(config: &RunConfig, dir: &Path, files: &[OutputFile]) -> Result<()> {
    let inputs: Vec<PathBuf> = [config.data.file.as_ref(), config.data.rig.as_ref()]
        .into_iter()
        .flatten()
        .filter_map(|p| p.canonicalize().ok())
        .collect();
    for f in files {
        let target = dir.join(&f.relative_path);
        if let Ok(target) = target.canonicalize()
            && inputs.contains(&target)
        {
            bail!(
                "{} is an input of this run and would be overwritten by an output; choose another \
                 output folder (--out)",
                target.display()
            );
        }
    }
    Ok(())
}

/// The Part II legend's name column: the longest design name ("pole placement, feed-forward").
const PART_TWO_NAME_WIDTH: usize = 28;

fn print_summary(
    out: &mut impl Write,
    r: &RunResult,
    dir: &Path,
    files: &[OutputFile],
) -> Result<()> {
    let s = r.summary();
    writeln!(out, "data        {}", s.data)?;
    writeln!(
        out,
        "model       {}  G(z) = {}",
        s.model,
        show::transfer_function(&s.model_plant)
    )?;
    let lab = match (&s.lab_rig, r.lab_sample_time_s) {
        (Some(servolab::pipeline::LabRig::DataRig), _) => {
            "lab = the virtual rig that produced the data".to_string()
        }
        (Some(servolab::pipeline::LabRig::Generic), Some(t)) => {
            format!("lab = a GENERIC virtual rig at T = {t} s (the data's), not your hardware")
        }
        (Some(servolab::pipeline::LabRig::Generic), None) => {
            "lab = a GENERIC virtual rig, not your hardware".to_string()
        }
        (None, _) => "no lab evaluation".to_string(),
    };
    writeln!(
        out,
        "target      ζ = {:.2}, ωn = {:.3} rad/s; {lab}",
        r.target.damping_ratio, r.target.natural_frequency_rad_s
    )?;
    writeln!(out)?;
    print_designs(out, r, &s)?;
    for f in &s.failures {
        writeln!(
            out,
            "no {} design ({}): {}",
            f.kind,
            f.method.name(),
            f.reason
        )?;
    }
    writeln!(out)?;
    writeln!(
        out,
        "wrote {} files to {} — open {}",
        files.len(),
        dir.display(),
        dir.join("report.html").display()
    )?;
    Ok(())
}

/// The table of every design, each row with its missed specifications, then what each Part II
/// design is.
fn print_designs(out: &mut impl Write, r: &RunResult, s: &Summary) -> Result<()> {
    let mut part_two = r.state_space.designs.iter();
    let mut legend = Vec::new();
    for row in &s.designs {
        if row.kind == DesignKind::StateSpace {
            let d = part_two
                .next()
                .context("a Part II row without its design (a bug)")?;
            legend.push(format!(
                "  {} {:<12} {}",
                show::pad(&d.name, PART_TWO_NAME_WIDTH),
                d.file_name,
                super::statespace::structure_name(&d.structure)
            ));
        }
    }
    let methods = r.method_labels();
    let parameters: Vec<String> = s
        .designs
        .iter()
        .map(|row| show::parameters(&row.parameters, true))
        .collect();
    let width = parameters
        .iter()
        .map(|p| p.chars().count())
        .max()
        .unwrap_or(0);
    // The method column fits the longest name ("pole placement, feed-forward").
    let method_width = methods
        .iter()
        .map(|m| m.chars().count())
        .max()
        .unwrap_or(0)
        .max(22);
    writeln!(
        out,
        "{:<8} {:<method_width$} {:<width$} {:>10} {:>10} {:>8} {:>8} {:>8}",
        "form", "method", "parameters", "pred RMS", "lab RMS", "peak |v|", "GM dB", "PM deg"
    )?;
    for ((row, method), parameters) in s.designs.iter().zip(&methods).zip(&parameters) {
        writeln!(
            out,
            "{:<8} {} {:<width$} {:>10} {:>10} {:>8} {:>8} {:>8}{}",
            row.kind.to_string(),
            show::pad(method, method_width),
            parameters,
            show::optional(row.predicted_rms_error_counts, 5),
            show::optional(row.lab_rms_error_counts, 5),
            show::optional(row.predicted_peak_command_v, 3),
            show::optional(row.gain_margin_db, 3),
            show::optional(row.phase_margin_deg, 3),
            if row.submitted { "  *" } else { "" }
        )?;
        if !row.missed_specs.is_empty() {
            let words: Vec<String> = row.missed_specs.iter().map(show::words).collect();
            writeln!(out, "{:<8} ✗ MISSED: {}", "", words.join("; "))?;
        }
    }
    writeln!(
        out,
        "(* the submitted design of its form; RMS in counts, peak |v| in V, Part I's K in V/count; \
         GM and PM of the loop cut at the plant input; ✗ a missed specification)"
    )?;
    if !legend.is_empty() {
        writeln!(out, "Part II designs (ss), every one in controllers/:")?;
        for line in legend {
            writeln!(out, "{line}")?;
        }
    }
    Ok(())
}
