//! `servolab simulate`: one controller in the brief's loop on the reference.

use std::io::Write;

use anyhow::{Context, Result, bail};
use serde::Serialize;
use servolab::brief;
use servolab::controller::{Controller, ControllerKind, SampledController};
use servolab::design::stated_time::stated_sample_time_s;
use servolab::export::controller_files::MFile;
use servolab::feedback::Loop;
use servolab::lti::discretize::{Discretization, discretize};
use servolab::lti::{Discrete, TransferFunction};
use servolab::simulate::{
    ClosedLoopRun, LoopMetrics, LoopOptions, LoopSamples, Outcome, simulate_closed_loop,
};
use servolab::trajectory::{TrajectorySpec, build_trajectory};

use crate::args::{ControllerArgs, PlantArgs, SimulateArgs};

pub fn run(args: &SimulateArgs) -> Result<()> {
    let plant = plant_from_args(&args.plant)?;
    let sampled = controller_from_args(&args.controller, plant.time_base(), "the plant")?;
    let controller = *sampled.controller();
    let reference = build_trajectory(&TrajectorySpec::brief(), plant.time_base())
        .context("cannot build the reference trajectory")?;
    let options = LoopOptions {
        command_limit_v: args.limit_v,
        ..LoopOptions::default()
    };
    let run = simulate_closed_loop(&plant, &sampled, &reference.position_counts, &options)
        .context("cannot simulate the loop")?;
    let stability = LinearStability::of(&plant, &controller)?;
    let predicted = match &args.controller.controller_file {
        Some(path) => MFile::read(path)?.predicted_rms_error_counts,
        None => None,
    };
    args.figure.write(
        || {
            Ok(servolab_report::single::run_figure(
                &controller.kind().to_string(),
                (&reference.time_s, &reference.position_counts),
                Some(&run.samples),
                None,
                options.command_limit_v,
            ))
        },
        &crate::figures::inputs(&args.plant, &args.controller),
    )?;
    let mut out = std::io::stdout().lock();
    if args.json {
        let mut report =
            JsonReport::new(&plant, &controller, &options, &run, stability, args.samples)?;
        report.predicted_rms_error_counts = predicted;
        serde_json::to_writer(&mut out, &report)?;
        writeln!(out)?;
    } else {
        print_text(&mut out, &plant, &controller, &options, &run, args.samples)?;
        if let Some(rms) = predicted {
            writeln!(
                out,
                "predicted   {rms:.4} counts (stated in the controller file)"
            )?;
        }
        if !stability.closed_loop_stable {
            writeln!(
                out,
                "stability   UNSTABLE: the linear closed loop has a pole at |z| = {:.4}",
                stability.closed_loop_spectral_radius
            )?;
        }
    }
    out.flush()?;
    if let Outcome::Diverged { at_sample } = run.outcome {
        bail!(
            "the loop diverged at sample {at_sample} (t = {:.2} s): the closed loop is unstable \
             with this controller; lower the gain or move the controller's zero and pole \
             (see `servolab margins`)",
            at_sample as f64 * plant.sample_time_s()
        );
    }
    if !stability.closed_loop_stable {
        bail!(
            "the linear closed loop is unstable (largest pole magnitude {:.4} ≥ 1), so the \
             figures above only describe a loop held up by the command limit; lower the gain or \
             move the controller's zero and pole (see `servolab margins`)",
            stability.closed_loop_spectral_radius
        );
    }
    Ok(())
}

/// Whether the linear loop (no limit) is stable: the roots of den + num of D·G.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct LinearStability {
    closed_loop_stable: bool,
    closed_loop_spectral_radius: f64,
}

impl LinearStability {
    pub fn of(plant: &TransferFunction<Discrete>, controller: &Controller) -> Result<Self> {
        let s = Loop::at_plant_rate(controller, plant)?.stability()?;
        Ok(LinearStability {
            closed_loop_stable: s.stable,
            closed_loop_spectral_radius: s.spectral_radius,
        })
    }
}

/// The plant named on the command line (model file or coefficients), or ZOH(G1).
pub fn plant_from_args(args: &PlantArgs) -> Result<TransferFunction<Discrete>> {
    if let Some(path) = &args.model {
        let file = servolab::export::model_file::ModelFile::read(path)
            .with_context(|| format!("cannot use {} as the plant model", path.display()))?;
        return Ok(file.plant);
    }
    let t = args.sample_time_s;

    match (&args.plant_num, &args.plant_den) {
        (Some(num), Some(den)) if args.continuous => {
            let g =
                TransferFunction::continuous(&num.0, &den.0).context("invalid continuous plant")?;
            discretize(&g, t, Discretization::ZeroOrderHold)
                .context("cannot discretize the plant by zero-order hold")
        }
        (Some(num), Some(den)) => {
            let g =
                TransferFunction::discrete(&num.0, &den.0, t).context("invalid discrete plant")?;
            if !g.is_strictly_proper() {
                bail!(
                    "the plant G(z) must be strictly proper (numerator degree below denominator \
                     degree), as every ZOH-sampled plant is; check the coefficient order \
                     (descending powers of z)"
                );
            }
            Ok(g)
        }
        _ => brief::g1_zoh(t).context("cannot build the nominal model"),
    }
}

/// The controller named on the command line (form and parameters, or a `.m` controller file),
/// or the default lead, on `time_base` (that of `what` it will run against). A file that states
/// another sample time is refused, naming both.
pub fn controller_from_args(
    args: &ControllerArgs,
    time_base: Discrete,
    what: &str,
) -> Result<SampledController> {
    if let Some(path) = &args.controller_file {
        return controller_from_file(path, time_base, what);
    }
    if args.controller.is_none() && args.params.is_empty() {
        return Ok(SampledController::on(brief::default_lead(), time_base));
    }
    let kind: ControllerKind = match &args.controller {
        Some(name) => name.parse()?,
        None => bail!("--param needs --controller to say which form it belongs to"),
    };
    let c = Controller::from_parameters(kind, &args.params)?;
    Ok(SampledController::on(c, time_base))
}

/// A `.m` controller file on the sample time it states (checked against `time_base`, that of
/// `what` it will run against), or on `time_base` if it states none.
pub fn controller_from_file(
    path: &std::path::Path,
    time_base: Discrete,
    what: &str,
) -> Result<SampledController> {
    let file = MFile::read(path)
        .with_context(|| format!("cannot read the controller file {}", path.display()))?;
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read the controller file {}", path.display()))?;
    let Some(t) = stated_sample_time_s(&text) else {
        return Ok(SampledController::on(file.controller, time_base));
    };
    let sampled = SampledController::new(file.controller, t)?;
    sampled.time_base().require_same(
        &time_base,
        &format!("the controller in {}", path.display()),
        what,
        "redesign the controller at that sample time",
    )?;
    Ok(sampled)
}

#[derive(Serialize)]
struct JsonReport<'a> {
    plant: &'a TransferFunction<Discrete>,
    controller: &'a Controller,
    command_limit_v: f64,
    outcome: &'a Outcome,
    #[serde(flatten)]
    stability: LinearStability,
    rms_error_counts: Option<f64>,
    max_abs_error_counts: Option<f64>,
    peak_command_v: Option<f64>,
    peak_applied_command_v: Option<f64>,
    saturated_fraction: Option<f64>,
    chatter_v: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    predicted_rms_error_counts: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    samples: Option<&'a servolab::simulate::LoopSamples>,
}

impl<'a> JsonReport<'a> {
    fn new(
        plant: &'a TransferFunction<Discrete>,
        controller: &'a Controller,
        options: &LoopOptions,
        run: &'a ClosedLoopRun,
        stability: LinearStability,
        samples: bool,
    ) -> Result<Self> {
        let m = run.metrics.as_ref();
        Ok(JsonReport {
            plant,
            controller,
            command_limit_v: options.command_limit_v,
            outcome: &run.outcome,
            stability,
            rms_error_counts: m.map(|m| m.rms_error_counts),
            max_abs_error_counts: m.map(|m| m.max_abs_error_counts),
            peak_command_v: m.map(|m| m.peak_command_v),
            peak_applied_command_v: m.map(|m| m.peak_applied_command_v),
            saturated_fraction: m.map(|m| m.saturated_fraction),
            chatter_v: m.map(|m| m.chatter_v),
            predicted_rms_error_counts: None,
            samples: samples.then_some(&run.samples),
        })
    }
}

fn print_text(
    out: &mut impl Write,
    plant: &TransferFunction<Discrete>,
    controller: &Controller,
    options: &LoopOptions,
    run: &ClosedLoopRun,
    samples: bool,
) -> Result<()> {
    let d = controller.transfer_function(plant.sample_time_s())?;
    writeln!(out, "plant       G(z) = {plant}")?;
    writeln!(out, "controller  {controller}")?;
    writeln!(out, "            D(z) = {d}")?;
    writeln!(
        out,
        "reference   {} samples over {:.2} s",
        run.samples.reference_counts.len(),
        run.samples.time_s.last().copied().unwrap_or(0.0)
    )?;
    match (&run.outcome, &run.metrics) {
        (Outcome::Completed, Some(m)) => {
            writeln!(out, "outcome     completed")?;
            print_metrics(out, m, options.command_limit_v)?;
        }
        (Outcome::Diverged { at_sample }, _) => {
            writeln!(
                out,
                "outcome     DIVERGED at sample {at_sample}: the loop is unstable; no RMS is reported"
            )?;
        }
        (Outcome::Completed, None) => bail!("a completed run without metrics (a bug)"),
    }
    if samples {
        print_samples(out, &run.samples)?;
    }
    Ok(())
}

/// The figures of a completed run, one per line.
pub fn print_metrics(out: &mut impl Write, m: &LoopMetrics, command_limit_v: f64) -> Result<()> {
    writeln!(out, "RMS error   {:.4} counts", m.rms_error_counts)?;
    writeln!(out, "max |e|     {:.4} counts", m.max_abs_error_counts)?;
    writeln!(
        out,
        "peak |v|    {:.4} V (limit ±{} V)",
        m.peak_command_v, command_limit_v
    )?;
    writeln!(
        out,
        "saturated   {:.1} % of samples",
        100.0 * m.saturated_fraction
    )?;
    writeln!(out, "chatter     {:.4} V", m.chatter_v)?;
    Ok(())
}

/// The per-sample table k, t, r, y, e, v, u.
pub fn print_samples(out: &mut impl Write, s: &LoopSamples) -> Result<()> {
    writeln!(
        out,
        "{:>4} {:>6} {:>11} {:>11} {:>10} {:>9} {:>9}",
        "k", "t (s)", "r (counts)", "y (counts)", "e (counts)", "v (V)", "u (V)"
    )?;
    for k in 0..s.time_s.len() {
        writeln!(
            out,
            "{:>4} {:>6.2} {:>11.3} {:>11.3} {:>10.3} {:>9.4} {:>9.4}",
            k,
            s.time_s[k],
            s.reference_counts[k],
            s.output_counts[k],
            s.error_counts[k],
            s.unclipped_command_v[k],
            s.command_v[k]
        )?;
    }
    Ok(())
}
