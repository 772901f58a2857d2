//! `servolab lab experiment` and `servolab lab evaluate`: the virtual rig.

use std::io::Write;
use std::path::Path;

use anyhow::{Context, Result, bail};
use serde::Serialize;
use servolab::controller::Controller;
use servolab::data::ExperimentSet;
use servolab::design::specs::MissedSpec;
use servolab::export::controller_files::MFile;
use servolab::export::{Overwrite, write_atomic};
use servolab::lab::evaluate::{EvaluationOptions, LabEvaluation, TravelCheck, evaluate_on_rig};
use servolab::lab::experiment::{
    CLOSED_LOOP_COMMAND_LIMIT_V, ExperimentKind, ExperimentSidecar, hold_controller,
    run_lab_experiments_of, sidecar_path,
};
use servolab::lab::rig::RigParameters;
use servolab::lti::Discrete;
use servolab::simulate::{LoopMetrics, LoopSamples};
use servolab::trajectory::{TrajectorySpec, build_trajectory};

use super::show;
use super::simulate::{controller_from_args, controller_from_file, print_samples};
use crate::args::{ExperimentInputArg, LabCommand, LabEvaluateArgs, LabExperimentArgs, RigArgs};

pub fn run(command: &LabCommand) -> Result<()> {
    match command {
        LabCommand::Experiment(args) => experiment(args),
        LabCommand::Evaluate(args) => evaluate(args),
        LabCommand::Rig(args) => print_rig(args),
    }
}

fn print_rig(args: &RigArgs) -> Result<()> {
    let (rig, source) = varied_rig(args)?;
    let mut out = std::io::stdout().lock();
    writeln!(
        out,
        "# servolab rig file: {source}{}",
        describe_variation(args)
    )?;
    write!(out, "{}", rig.to_toml())?;
    Ok(())
}

/// The rig named on the command line: the default, a TOML rig file or a sidecar's rig.
pub(crate) fn base_rig(args: &RigArgs) -> Result<(RigParameters, String)> {
    let Some(path) = &args.rig else {
        return Ok((RigParameters::default(), "the default virtual rig".into()));
    };
    let rig = if path.extension().is_some_and(|e| e == "json") {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("cannot read the sidecar {}", path.display()))?;
        ExperimentSidecar::from_json(&text)
            .with_context(|| format!("cannot use {} as a rig", path.display()))?
            .rig
    } else {
        RigParameters::read(path)
            .with_context(|| format!("cannot use {} as a rig file", path.display()))?
    };
    Ok((rig, format!("the rig from {}", path.display())))
}

/// [`base_rig`] varied by `--vary` and `--seed`.
pub(crate) fn varied_rig(args: &RigArgs) -> Result<(RigParameters, String)> {
    let (base, source) = base_rig(args)?;
    let rig = base
        .vary(args.vary, args.seed)
        .context("cannot vary the rig")?;
    Ok((rig, source))
}

/// The brief's reference at the rig's sample time, and the evaluation options of the limits.
pub(crate) fn rig_reference(
    rig: &RigParameters,
    command_limit_v: f64,
    travel_limit_counts: f64,
) -> Result<(Vec<f64>, EvaluationOptions)> {
    let time_base = Discrete::new(rig.timing.sample_time_s)?;
    let reference = build_trajectory(&TrajectorySpec::brief(), time_base)
        .context("cannot build the reference trajectory")?;
    let options = EvaluationOptions {
        command_limit_v,
        travel_limit_counts,
    };
    Ok((reference.position_counts, options))
}

pub(crate) fn describe_variation(args: &RigArgs) -> String {
    if args.vary == 0.0 {
        String::new()
    } else {
        format!(
            ", varied by up to ±{} % with seed {}",
            100.0 * args.vary,
            args.seed
        )
    }
}

fn experiment(args: &LabExperimentArgs) -> Result<()> {
    let (base, source) = base_rig(&args.rig)?;
    let sidecar = sidecar_path(&args.output);
    if let Some(input) = &args.rig.rig
        && (same_file(input, &args.output) || same_file(input, &sidecar))
    {
        bail!(
            "the output {} would overwrite the rig file {}; choose another -o",
            args.output.display(),
            input.display()
        );
    }
    let overwrite = if args.force {
        Overwrite::Replace
    } else {
        for path in [&args.output, &sidecar] {
            if path.exists() {
                bail!(
                    "{} exists; servolab will not overwrite it (pass --force to replace it)",
                    path.display()
                );
            }
        }
        Overwrite::Refuse
    };
    let kind = match args.input {
        ExperimentInputArg::Brief => ExperimentKind::Brief,
        ExperimentInputArg::ZeroMean => ExperimentKind::ZeroMean,
        ExperimentInputArg::ClosedLoop => ExperimentKind::ClosedLoop,
    };
    let lab = run_lab_experiments_of(kind, &base, args.rig.seed, args.rig.vary)
        .context("cannot run the experiments on the rig")?;
    let mat = encode_data_mat(&lab.set)?;
    write_atomic(&args.output, &mat, overwrite)?;
    write_atomic(&sidecar, lab.sidecar.to_json().as_bytes(), overwrite)?;
    let mut out = std::io::stdout().lock();
    writeln!(
        out,
        "wrote {} (binary, normal, step: {} samples each at T = {} s) from {source}{}",
        args.output.display(),
        lab.set.experiments()[0].len(),
        lab.set.sample_time_s(),
        describe_variation(&args.rig)
    )?;
    let travel: Vec<String> = lab
        .sidecar
        .travel
        .iter()
        .map(|t| format!("{} {:.0}", t.experiment, t.max_abs_counts))
        .collect();
    writeln!(
        out,
        "input {:?}; largest |y| from the start, counts: {}",
        kind,
        travel.join(", ")
    )?;
    if let (ExperimentKind::ClosedLoop, Controller::Pd { b, k }) = (kind, hold_controller()) {
        writeln!(
            out,
            "closed loop: identify with `servolab identify {} --feedback pd:b={b},K={k}` (the \
             holding PD; commands within ±{CLOSED_LOOP_COMMAND_LIMIT_V} V)",
            args.output.display()
        )?;
    }
    writeln!(
        out,
        "wrote {} (seed, variation and the rig's parameters; keep it from the students)",
        sidecar.display()
    )?;
    Ok(())
}

/// The seed's 13 variables as an uncompressed (v6-compatible) MAT-file.
fn encode_data_mat(set: &ExperimentSet) -> Result<Vec<u8>> {
    Ok(servolab::data::mat::write_seed_mat(
        set,
        servolab::data::mat::MatCompression::None,
    )?)
}

/// True if the two paths name the same existing file (or are equal as written).
pub(crate) fn same_file(a: &Path, b: &Path) -> bool {
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(x), Ok(y)) => x == y,
        _ => a == b,
    }
}

fn evaluate(args: &LabEvaluateArgs) -> Result<()> {
    let (rig, source) = varied_rig(&args.rig)?;
    if let Some(path) = &args.file
        && let Some(file) = super::statespace::read_state_space_file(path)?
    {
        let source = format!("{source}{}", describe_variation(&args.rig));
        return evaluate_state_space(args, path, &file, &rig, &source);
    }
    let rig_time_base = Discrete::new(rig.timing.sample_time_s)?;
    let (controller, predicted) = match &args.file {
        Some(path) => {
            let file = MFile::read(path)
                .with_context(|| format!("cannot read the controller file {}", path.display()))?;
            let sampled = controller_from_file(path, rig_time_base, "the rig")?;
            (sampled, file.predicted_rms_error_counts)
        }
        None => (
            controller_from_args(&args.controller, rig_time_base, "the rig")?,
            None,
        ),
    };
    let (reference, options) = rig_reference(&rig, args.limit_v, args.travel_limit_counts)?;
    let lab = evaluate_on_rig(&rig, &controller, &reference, &options)
        .context("cannot evaluate the controller on the rig")?;
    let source = format!("{source}{}", describe_variation(&args.rig));
    let missed = show::run_specs(
        &lab.metrics,
        Some(lab.travel.exceeded),
        &reference,
        &show::limits_for(args.limit_v),
    );
    write_rig_figure(args, &lab.controller.kind().to_string(), &lab.samples)?;
    let mut out = std::io::stdout().lock();
    if args.json {
        let report = JsonReport {
            predicted_rms_error_counts: predicted,
            rig_source: &source,
            rig: &rig,
            controller: Some(&lab.controller),
            structure: None,
            command_limit_v: lab.command_limit_v,
            metrics: &lab.metrics,
            travel: &lab.travel,
            missed_specs: show::flags(&missed),
            samples: args.samples.then_some(&lab.samples),
        };
        serde_json::to_writer(&mut out, &report)?;
        writeln!(out)?;
    } else {
        print_text(&mut out, &source, &rig, &lab, &missed)?;
        if args.samples {
            print_samples(&mut out, &lab.samples)?;
        }
        show::write_predicted(&mut out, predicted)?;
    }
    Ok(())
}

/// The specifications checked on the rig, in words (the rig has no model: no margins).
const RIG_SPECS: &str = "chatter, saturation, peak |v|, the bumpers, the beam moves; margins and Ms need a model: `servolab design`";

/// `lab evaluate` of a Part II file (`<initials>ss….m`).
fn evaluate_state_space(
    args: &LabEvaluateArgs,
    path: &Path,
    file: &servolab::statespace::mfile::ReadBack,
    rig: &RigParameters,
    source: &str,
) -> Result<()> {
    let options = EvaluationOptions {
        command_limit_v: args.limit_v,
        travel_limit_counts: args.travel_limit_counts,
    };
    let lab = super::statespace::evaluate_state_space_file(path, &file.design, rig, &options)?;
    let structure = servolab::statespace::mfile::structure_text(&file.design);
    let reference = lab.samples.reference_counts.clone();
    let missed = show::run_specs(
        &lab.metrics,
        Some(lab.travel.exceeded),
        &reference,
        &show::limits_for(args.limit_v),
    );
    write_rig_figure(args, "state space", &lab.samples)?;
    let mut out = std::io::stdout().lock();
    if args.json {
        let report = JsonReport {
            predicted_rms_error_counts: file.predicted_rms_error_counts,
            rig_source: source,
            rig,
            controller: None,
            structure: Some(&structure),
            command_limit_v: args.limit_v,
            metrics: &lab.metrics,
            travel: &lab.travel,
            missed_specs: show::flags(&missed),
            samples: args.samples.then_some(&lab.samples),
        };
        serde_json::to_writer(&mut out, &report)?;
        writeln!(out)?;
        return Ok(());
    }
    writeln!(out, "rig         {source}")?;
    writeln!(
        out,
        "controller  state space, {}: {structure}",
        super::statespace::design_name(&file.design, None)
    )?;
    show::write_run_figures(&mut out, &lab.metrics, args.limit_v, "lab RMS", &missed)?;
    print_travel(&mut out, &lab.travel)?;
    show::write_specs_line(&mut out, &missed, RIG_SPECS)?;
    if args.samples {
        print_samples(&mut out, &lab.samples)?;
    }
    show::write_predicted(&mut out, file.predicted_rms_error_counts)
}

/// `--svg` / `--figure-csv` of `lab evaluate`: the run on the rig.
fn write_rig_figure(args: &LabEvaluateArgs, kind: &str, samples: &LoopSamples) -> Result<()> {
    let mut inputs = crate::figures::controller_inputs(&args.controller);
    inputs.extend(args.file.as_deref());
    inputs.extend(args.rig.rig.as_deref());
    args.figure.write(
        || {
            Ok(servolab_report::single::run_figure(
                kind,
                (&samples.time_s, &samples.reference_counts),
                None,
                Some(("rig", samples)),
                args.limit_v,
            ))
        },
        &inputs,
    )
}

#[derive(Serialize)]
struct JsonReport<'a> {
    #[serde(skip_serializing_if = "Option::is_none")]
    predicted_rms_error_counts: Option<f64>,
    rig_source: &'a str,
    rig: &'a RigParameters,
    /// A Part I controller.
    #[serde(skip_serializing_if = "Option::is_none")]
    controller: Option<&'a Controller>,
    /// A Part II design's structure.
    #[serde(skip_serializing_if = "Option::is_none")]
    structure: Option<&'a str>,
    command_limit_v: f64,
    #[serde(flatten)]
    metrics: &'a LoopMetrics,
    travel: &'a TravelCheck,
    /// Every specification missed on the rig (`[]`: none).
    missed_specs: Vec<show::Flag>,
    #[serde(skip_serializing_if = "Option::is_none")]
    samples: Option<&'a LoopSamples>,
}

fn print_text(
    out: &mut impl Write,
    source: &str,
    rig: &RigParameters,
    lab: &LabEvaluation,
    missed: &[MissedSpec],
) -> Result<()> {
    let d = lab.controller.transfer_function(rig.timing.sample_time_s)?;
    writeln!(out, "rig         {source}")?;
    writeln!(out, "controller  {}", show::controller(&lab.controller))?;
    writeln!(out, "            D(z) = {}", show::transfer_function(&d))?;
    writeln!(
        out,
        "reference   {} samples over {:.2} s",
        lab.samples.reference_counts.len(),
        lab.samples.time_s.last().copied().unwrap_or(0.0)
    )?;
    show::write_run_figures(out, &lab.metrics, lab.command_limit_v, "lab RMS", missed)?;
    print_travel(out, &lab.travel)?;
    show::write_specs_line(out, missed, RIG_SPECS)
}

fn print_travel(out: &mut impl Write, t: &TravelCheck) -> Result<()> {
    match t.first_exceeded_at_sample {
        None => writeln!(
            out,
            "travel      {:.0} counts from the start at most: inside the bumpers (±{} counts)",
            t.peak_travel_counts, t.limit_counts
        )?,
        Some(k) => writeln!(
            out,
            "travel      HIT THE BUMPERS: beyond ±{} counts from sample {k} on (peak {:.0} counts)",
            t.limit_counts, t.peak_travel_counts
        )?,
    }
    Ok(())
}
