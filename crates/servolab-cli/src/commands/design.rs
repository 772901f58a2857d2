//! `servolab design <type>`: pole placement or automatic tuning, and the controller files.

use std::io::{IsTerminal, Write};
use std::path::Path;

use anyhow::{Context, Result, bail};
use serde::Serialize;
use servolab::controller::{Controller, ControllerKind};
use servolab::design::analytic::AnalyticDesign;
use servolab::design::bandwidth::{ContentFractions, TrajectoryBandwidth, trajectory_bandwidth};
use servolab::design::evaluate::DesignEvaluation;
use servolab::design::specs::{MissedSpec, Spec, SpecLimits};
use servolab::design::targets::PoleTarget;
use servolab::design::tune::{
    Constraints, ParameterBox, Robustness, Sampling, TuneOptions, score_design,
};
use servolab::export::controller_files::{DesignFile, MFile};
use servolab::export::model_file::ModelFile;
use servolab::export::transaction::OutputTransaction;
use servolab::lti::{Discrete, TransferFunction};
use servolab::pipeline::stages::{DesignInputs, design_by_placement, design_by_tuning};
use servolab::pipeline::{DesignOutcome, TuningSummary};
use servolab::simulate::LoopOptions;
use servolab::trajectory::{TrajectorySpec, build_trajectory};

use crate::args::{DesignArgs, RobustnessArg, SamplingArg};
use crate::commands::margins::stability_text;
use crate::commands::show;
use crate::commands::simulate::plant_from_args;
use crate::progress::Bars;

/// The default damping ratio of a design target.
const DEFAULT_ZETA: f64 = 0.7;

#[derive(Serialize)]
struct DesignReport<'a> {
    kind: ControllerKind,
    controller: &'a Controller,
    bandwidth: &'a TrajectoryBandwidth,
    /// The pole-placement details, under the name the tables and files use.
    #[serde(rename = "pole_placement", skip_serializing_if = "Option::is_none")]
    analytic: Option<&'a AnalyticDesign>,
    #[serde(skip_serializing_if = "Option::is_none")]
    tuning: Option<&'a TuningSummary>,
    evaluation: &'a DesignEvaluation,
    /// Largest sensitivity peak Ms over the model set (the plant and the --robust-model files).
    sensitivity_peak: f64,
    /// Every specification the design misses (`[]`: none).
    missed_specs: Vec<show::Flag>,
    /// Tuned: why `servolab run` may give another design of this form, in a sentence.
    #[serde(skip_serializing_if = "Option::is_none")]
    differs_from_run: Option<&'a str>,
    files: [String; 2],
}

pub fn run(args: &DesignArgs) -> Result<()> {
    // The output transaction is opened (the place proved writable) before any work, as
    // `servolab run` does; a failure leaves the folder as it was, or absent if it was.
    let transaction = OutputTransaction::begin(&args.output_dir).with_context(|| {
        format!(
            "cannot prepare the output folder {}",
            args.output_dir.display()
        )
    })?;
    design_into(args, transaction)
}

fn design_into(args: &DesignArgs, transaction: OutputTransaction) -> Result<()> {
    let kind: ControllerKind = args.kind.parse()?;
    let plant = plant_from_args(&args.plant)?;
    let reference = reference_for(&plant)?;
    let bandwidth = trajectory_bandwidth(
        &reference,
        plant.sample_time_s(),
        ContentFractions::default(),
    )?;
    let (m_path, json_path) = output_paths(args, kind)?;
    let wn = args
        .wn
        .unwrap_or(bandwidth.suggested_natural_frequency_rad_s);
    let inputs = DesignInputs {
        plant: &plant,
        models: robust_models(args, &plant)?,
        reference: &reference,
        target: PoleTarget::new(args.zeta.unwrap_or(DEFAULT_ZETA), wn)?,
        loop_options: LoopOptions::default(),
        load_step_v: args.load_step_v,
    };
    let (mut outcome, tuned_with) = design_stage(args, kind, &inputs)?;
    let differs = tuned_with
        .map(|options| super::design_vs_run::why_it_differs(kind, &options, inputs.models.len()));
    let missed = judge(args, &inputs, &mut outcome)?;
    write_files(args, transaction, &outcome, &plant, [&m_path, &json_path])?;
    let evaluation = &outcome.predicted;
    let controller = evaluation.controller;
    let mut out = std::io::stdout().lock();
    let files = [
        m_path.display().to_string(),
        json_path.display().to_string(),
    ];
    if args.json {
        let report = DesignReport {
            kind,
            controller: &controller,
            bandwidth: &bandwidth,
            analytic: outcome.analytic.as_ref(),
            tuning: outcome.tuning.as_ref(),
            evaluation,
            sensitivity_peak: outcome
                .score
                .as_ref()
                .map_or(f64::NAN, |s| s.sensitivity_peak),
            missed_specs: show::flags(&missed),
            differs_from_run: differs.as_deref(),
            files,
        };
        serde_json::to_writer(&mut out, &report)?;
        writeln!(out)?;
    } else {
        print_text(&mut out, &outcome, &missed, &files)?;
        if let Some(why) = &differs {
            writeln!(out, "vs run      {why}")?;
        }
    }
    Ok(())
}

/// The `.m` and JSON files of `outcome` on `plant`, written at `paths` in one transaction; a
/// design that diverges on the reference is an error and writes nothing.
fn write_files(
    args: &DesignArgs,
    transaction: OutputTransaction,
    outcome: &DesignOutcome,
    plant: &TransferFunction<Discrete>,
    paths: [&Path; 2],
) -> Result<()> {
    let evaluation = &outcome.predicted;
    let controller = evaluation.controller;
    let (Some(rms), Some(peak), Some(chatter)) = (
        evaluation.rms_error_counts,
        evaluation.peak_command_v,
        evaluation.chatter_v,
    ) else {
        bail!(
            "the design {controller} diverges on the reference (the closed loop is unstable); \
             choose another target (--zeta, --wn) or use --tune"
        );
    };
    let t = plant.sample_time_s();
    let m_text = MFile::new(controller, Some(rms)).to_text(t);
    let json_text = DesignFile::new(
        controller,
        outcome.method,
        plant.clone(),
        (rms, peak, chatter),
        outcome.rule.clone(),
    )
    .to_json();
    let names = [file_name(paths[0])?, file_name(paths[1])?];
    transaction
        .commit([
            (Path::new(&names[0]), m_text.as_bytes()),
            (Path::new(&names[1]), json_text.as_bytes()),
        ])
        .with_context(|| format!("cannot write into {}", args.output_dir.display()))?;
    Ok(())
}

/// Scores the design over the model set as the pipeline does (the tuner's score of a tuned
/// one) and returns every specification it misses under the command line's constraints.
fn judge(
    args: &DesignArgs,
    inputs: &DesignInputs<'_>,
    outcome: &mut DesignOutcome,
) -> Result<Vec<MissedSpec>> {
    let constraints = constraints_from(args);
    let score = match &outcome.tuning {
        Some(t) => t.best_score.clone(),
        None => {
            let mut options = TuneOptions::for_plant(outcome.kind, inputs.plant, inputs.reference)?;
            options.constraints = constraints;
            options.load_step_v = args.load_step_v;
            score_design(
                &inputs.models,
                inputs.reference,
                &inputs.loop_options,
                &options,
                &outcome.predicted.controller,
            )?
        }
    };
    outcome.score = Some(score);
    Ok(outcome.missed_specs(
        &SpecLimits::from_constraints(&constraints),
        inputs.reference,
    ))
}

/// The pipeline's design stage for one form: the same placement and tuning as `servolab run`;
/// a tuned design comes with the tuner's options.
fn design_stage(
    args: &DesignArgs,
    kind: ControllerKind,
    inputs: &DesignInputs<'_>,
) -> Result<(DesignOutcome, Option<TuneOptions>)> {
    if args.tune {
        let options = tune_options(args, kind, inputs)?;
        let show = !args.json && std::io::stderr().is_terminal();
        match design_by_tuning(inputs, &options, &Bars::new(show, false))? {
            Ok(outcome) => Ok((outcome, Some(options))),
            Err(failure) => bail!("{}", failure.reason),
        }
    } else {
        Ok((design_by_placement(inputs, kind)?, None))
    }
}

/// The `.m` and JSON paths in the output folder (an existing one without `--force` is an
/// error before any work).
fn output_paths(
    args: &DesignArgs,
    kind: ControllerKind,
) -> Result<(std::path::PathBuf, std::path::PathBuf)> {
    let m_name = MFile::file_name(&args.initials, kind)?;
    let json_name = m_name.replace(".m", ".json");
    let (m_path, json_path) = (
        args.output_dir.join(&m_name),
        args.output_dir.join(&json_name),
    );
    if !args.force {
        for path in [&m_path, &json_path] {
            if path.exists() {
                bail!(
                    "{} exists; servolab will not overwrite it (pass --force to replace it)",
                    path.display()
                );
            }
        }
    }
    Ok((m_path, json_path))
}

/// The file name of an output path.
fn file_name(path: &Path) -> Result<String> {
    path.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .context("an output file needs a name")
}

/// The brief's reference at the plant's sample time.
pub fn reference_for(plant: &TransferFunction<Discrete>) -> Result<Vec<f64>> {
    Ok(
        build_trajectory(&TrajectorySpec::brief(), plant.time_base())
            .context("cannot build the reference trajectory")?
            .position_counts,
    )
}

/// The plant and the `--robust-model` files: the tuner's model set.
fn robust_models(
    args: &DesignArgs,
    plant: &TransferFunction<Discrete>,
) -> Result<Vec<TransferFunction<Discrete>>> {
    let mut models = vec![plant.clone()];
    for path in &args.robust_models {
        let file = ModelFile::read(path)
            .with_context(|| format!("cannot use {} as a robustness model", path.display()))?;
        models.push(file.plant);
    }
    Ok(models)
}

/// The tuner's options from the command line.
fn tune_options(
    args: &DesignArgs,
    kind: ControllerKind,
    inputs: &DesignInputs<'_>,
) -> Result<TuneOptions> {
    let mut options = TuneOptions::for_plant(kind, inputs.plant, inputs.reference)?;
    options.parameter_box = box_with_bounds(options.parameter_box, &args.bounds)?;
    options.candidates = args.candidates;
    options.seed = args.seed;
    options.sampling = match args.sampling {
        SamplingArg::Sobol => Sampling::Sobol,
        SamplingArg::Lhs => Sampling::LatinHypercube,
        SamplingArg::Grid => Sampling::Grid,
    };
    options.robustness = match args.robustness {
        RobustnessArg::Worst => Robustness::WorstCase,
        RobustnessArg::Mean => Robustness::Mean,
    };
    options.constraints = constraints_from(args);
    options.load_step_v = args.load_step_v;
    if let Some(path) = &args.start {
        options.starts = vec![start_from(path, kind)?];
    }
    Ok(options)
}

/// The constraints of the command line: the tuner's, and the limits of the specifications.
fn constraints_from(args: &DesignArgs) -> Constraints {
    Constraints {
        max_peak_command_v: args.max_peak_v,
        min_gain_margin_db: args.min_gain_margin_db,
        min_phase_margin_deg: args.min_phase_margin_deg,
        max_chatter_v: args.max_chatter_v,
        max_sensitivity_peak: args.max_sensitivity_peak,
        max_complementary_sensitivity_peak: args.max_complementary_peak,
        max_noise_command_v: args.max_noise_v,
    }
}

fn start_from(path: &Path, kind: ControllerKind) -> Result<Controller> {
    let file = MFile::read(path)
        .with_context(|| format!("cannot read the starting design {}", path.display()))?;
    if file.controller.kind() != kind {
        bail!(
            "the starting design in {} is a {} controller, not {kind}",
            path.display(),
            file.controller.kind()
        );
    }
    Ok(file.controller)
}

/// The default box with the bounds given on the command line replacing theirs.
fn box_with_bounds(default: ParameterBox, bounds: &[(String, f64, f64)]) -> Result<ParameterBox> {
    let kind = default.kind;
    let names = kind.parameter_names();
    let mut out = default.bounds;
    for (name, min, max) in bounds {
        let canonical = if name == "k" { "K" } else { name.as_str() };
        let Some(i) = names.iter().position(|n| *n == canonical) else {
            bail!(
                "controller {kind} has no parameter '{name}'; its parameters are {}",
                names.join(", ")
            );
        };
        out[i].min = *min;
        out[i].max = *max;
    }
    Ok(ParameterBox::new(kind, out)?)
}

fn print_text(
    out: &mut impl Write,
    outcome: &DesignOutcome,
    missed: &[MissedSpec],
    files: &[String; 2],
) -> Result<()> {
    let e = &outcome.predicted;
    writeln!(out, "controller  {}", show::controller(&e.controller))?;
    writeln!(
        out,
        "            D(z) = {}",
        show::transfer_function(&e.controller_transfer_function)
    )?;
    if let Some(g) = e.parallel_gains {
        writeln!(
            out,
            "            Kp = {} V/count, Ki = {} V/(count s), Kd = {} V s/count (backward Euler)",
            show::number(g.kp, 5),
            show::number(g.ki_per_s, 5),
            show::number(g.kd_s, 5)
        )?;
    }
    if let Some(a) = &outcome.analytic {
        writeln!(
            out,
            "target      ζ = {}, ωn = {} rad/s -> z = {} {}j",
            show::number(a.target.damping_ratio, 4),
            show::number(a.target.natural_frequency_rad_s, 5),
            show::number(a.target_pole.re, 6),
            show::signed(a.target_pole.im, 6)
        )?;
        writeln!(out, "rule        {}", a.rule)?;
    }
    if let Some(t) = &outcome.tuning {
        print_tuning(out, t)?;
    }
    if let Some(d) = e.dominant_pole {
        writeln!(
            out,
            "dominant    z = {} {}j (ζ = {}, ωn = {} rad/s)",
            show::number(d.pole.re, 6),
            show::signed(d.pole.im, 6),
            show::number(d.damping_ratio, 4),
            show::number(d.natural_frequency_rad_s, 5)
        )?;
    }
    print_figures(out, outcome, missed)?;
    writeln!(out, "wrote       {} and {}", files[0], files[1])?;
    Ok(())
}

fn print_tuning(out: &mut impl Write, t: &TuningSummary) -> Result<()> {
    writeln!(
        out,
        "tuning      {} candidates, {} passed the cheap checks, {} local evaluations; global best {} counts",
        t.candidates_evaluated,
        t.candidates_passing_cheap_checks,
        t.local_evaluations,
        show::number(t.global_best_rms_error_counts, 5)
    )?;
    writeln!(
        out,
        "            Pareto front (peak |v| V, RMS counts): {} points",
        t.pareto_front.len()
    )?;
    for p in t.pareto_front.iter().rev().take(5) {
        writeln!(
            out,
            "              {:>7} {:>10}  {}",
            show::number(p.peak_command_v, 4),
            show::number(p.rms_error_counts, 5),
            show::controller(&p.controller)
        )?;
    }
    Ok(())
}

/// Stability, margins, Ms and the trajectory figures, each with its missed specification.
fn print_figures(
    out: &mut impl Write,
    outcome: &DesignOutcome,
    missed: &[MissedSpec],
) -> Result<()> {
    let e = &outcome.predicted;
    let m = &e.margins;
    writeln!(
        out,
        "stability   {}{}",
        stability_text(m),
        show::beside(missed, Spec::Stability)
    )?;
    let gm = show::beside(missed, Spec::GainMargin);
    match m.gain_margin {
        Some(g) => writeln!(
            out,
            "GM          {} dB at {} rad/s{gm}",
            show::number(g.gain_margin_db, 4),
            show::number(g.phase_crossover_rad_s, 5)
        )?,
        None => writeln!(out, "GM          infinite")?,
    }
    let pm = show::beside(missed, Spec::PhaseMargin);
    match m.phase_margin {
        Some(p) => writeln!(
            out,
            "PM          {}° at {} rad/s{pm}",
            show::number(p.phase_margin_deg, 4),
            show::number(p.gain_crossover_rad_s, 5)
        )?,
        None => writeln!(out, "PM          none (|L| never crosses 1)")?,
    }
    if let Some(s) = &outcome.score {
        writeln!(
            out,
            "Ms          {} over {} model(s){}",
            show::number(s.sensitivity_peak, 4),
            s.rms_per_model_counts.len(),
            show::beside(missed, Spec::SensitivityPeak)
        )?;
    }
    if let Some(run) = &e.trajectory_run.metrics {
        let limit_v = LoopOptions::default().command_limit_v;
        show::write_run_figures(out, run, limit_v, "RMS error", missed)?;
    }
    show::write_specs_line(
        out,
        missed,
        "stable, GM, PM, Ms, chatter, saturation, peak |v|, the beam moves",
    )
}
