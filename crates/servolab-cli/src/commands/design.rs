//! `servolab design <type>`: pole placement or automatic tuning, and the controller files.

use std::io::{IsTerminal, Write};
use std::path::Path;

use anyhow::{Context, Result, bail};
use serde::Serialize;
use servolab::controller::{Controller, ControllerKind};
use servolab::design::analytic::AnalyticDesign;
use servolab::design::bandwidth::{ContentFractions, TrajectoryBandwidth, trajectory_bandwidth};
use servolab::design::evaluate::DesignEvaluation;
use servolab::design::targets::PoleTarget;
use servolab::design::tune::{Constraints, ParameterBox, Robustness, Sampling, TuneOptions};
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
    let outcome = design_stage(args, kind, &inputs)?;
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
    let names = [file_name(&m_path)?, file_name(&json_path)?];
    transaction
        .commit([
            (Path::new(&names[0]), m_text.as_bytes()),
            (Path::new(&names[1]), json_text.as_bytes()),
        ])
        .with_context(|| format!("cannot write into {}", args.output_dir.display()))?;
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
            files,
        };
        serde_json::to_writer(&mut out, &report)?;
        writeln!(out)?;
    } else {
        print_text(&mut out, &outcome, &files)?;
    }
    Ok(())
}

/// The pipeline's design stage for one form: the same placement and tuning as `servolab run`.
fn design_stage(
    args: &DesignArgs,
    kind: ControllerKind,
    inputs: &DesignInputs<'_>,
) -> Result<DesignOutcome> {
    if args.tune {
        let options = tune_options(args, kind, inputs)?;
        let show = !args.json && std::io::stderr().is_terminal();
        match design_by_tuning(inputs, &options, &Bars::new(show, false))? {
            Ok(outcome) => Ok(outcome),
            Err(failure) => bail!("{}", failure.reason),
        }
    } else {
        Ok(design_by_placement(inputs, kind)?)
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
    options.constraints = Constraints {
        max_peak_command_v: args.max_peak_v,
        min_gain_margin_db: args.min_gain_margin_db,
        min_phase_margin_deg: args.min_phase_margin_deg,
        max_chatter_v: args.max_chatter_v,
        max_sensitivity_peak: args.max_sensitivity_peak,
        max_complementary_sensitivity_peak: args.max_complementary_peak,
        max_noise_command_v: args.max_noise_v,
    };
    options.load_step_v = args.load_step_v;
    if let Some(path) = &args.start {
        options.starts = vec![start_from(path, kind)?];
    }
    Ok(options)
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

fn print_text(out: &mut impl Write, outcome: &DesignOutcome, files: &[String; 2]) -> Result<()> {
    let e = &outcome.predicted;
    writeln!(out, "controller  {}", e.controller)?;
    writeln!(out, "            D(z) = {}", e.controller_transfer_function)?;
    if let Some(g) = e.parallel_gains {
        writeln!(
            out,
            "            Kp = {:.6} V/count, Ki = {:.6} V/(count s), Kd = {:.6} V s/count (backward Euler)",
            g.kp, g.ki_per_s, g.kd_s
        )?;
    }
    if let Some(a) = &outcome.analytic {
        writeln!(
            out,
            "target      zeta = {}, wn = {:.4} rad/s -> z = {:.6} {:+.6}j",
            a.target.damping_ratio,
            a.target.natural_frequency_rad_s,
            a.target_pole.re,
            a.target_pole.im
        )?;
        writeln!(out, "rule        {}", a.rule)?;
    }
    if let Some(t) = &outcome.tuning {
        writeln!(
            out,
            "tuning      {} candidates, {} passed the cheap checks, {} local evaluations; global best {:.4} counts",
            t.candidates_evaluated,
            t.candidates_passing_cheap_checks,
            t.local_evaluations,
            t.global_best_rms_error_counts
        )?;
        writeln!(
            out,
            "            Pareto front (peak |v| V, RMS counts): {} points",
            t.pareto_front.len()
        )?;
        for p in t.pareto_front.iter().rev().take(5) {
            writeln!(
                out,
                "              {:7.3} {:10.4}  {}",
                p.peak_command_v, p.rms_error_counts, p.controller
            )?;
        }
    }
    if let Some(d) = e.dominant_pole {
        writeln!(
            out,
            "dominant    z = {:.6} {:+.6}j (zeta = {:.4}, wn = {:.4} rad/s)",
            d.pole.re, d.pole.im, d.damping_ratio, d.natural_frequency_rad_s
        )?;
    }
    let m = &e.margins;
    writeln!(out, "stability   {}", stability_text(m))?;
    match m.gain_margin {
        Some(g) => writeln!(
            out,
            "GM          {:.3} dB at {:.4} rad/s",
            g.gain_margin_db, g.phase_crossover_rad_s
        )?,
        None => writeln!(out, "GM          infinite")?,
    }
    match m.phase_margin {
        Some(p) => writeln!(
            out,
            "PM          {:.3} deg at {:.4} rad/s",
            p.phase_margin_deg, p.gain_crossover_rad_s
        )?,
        None => writeln!(out, "PM          none (|L| never crosses 1)")?,
    }
    if let (Some(rms), Some(peak), Some(chatter)) =
        (e.rms_error_counts, e.peak_command_v, e.chatter_v)
    {
        writeln!(out, "RMS error   {rms:.4} counts")?;
        writeln!(out, "peak |v|    {peak:.4} V")?;
        writeln!(out, "chatter     {chatter:.4} V")?;
    }
    writeln!(out, "wrote       {} and {}", files[0], files[1])?;
    Ok(())
}
