//! `servolab simulate`: one controller in the brief's loop on the reference.

use std::io::Write;

use anyhow::{Context, Result, bail};
use serde::Serialize;
use servolab::brief;
use servolab::controller::{Controller, ControllerKind, SampledController};
use servolab::design::specs::{MissedSpec, Spec, SpecFigures, missed_specs};
use servolab::design::stated_time::stated_sample_time_s;
use servolab::design::tune::{TuneOptions, score_design};
use servolab::design::verdict::reference_rms_counts;
use servolab::export::controller_files::MFile;
use servolab::feedback::Loop;
use servolab::lti::discretize::{Discretization, discretize};
use servolab::lti::margins::margins;
use servolab::lti::{Discrete, TransferFunction};
use servolab::simulate::{ClosedLoopRun, LoopOptions, LoopSamples, Outcome, simulate_closed_loop};
use servolab::trajectory::{TrajectorySpec, build_trajectory};

use crate::args::{ControllerArgs, PlantArgs, SimulateArgs};
use crate::commands::show;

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
    let figures = LoopFigures::of(&plant, &controller, &reference.position_counts, &options)?;
    let missed = figures.missed_specs(stability, &run, &reference.position_counts, &options);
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
        report.figures = Some(figures);
        report.missed_specs = show::flags(&missed);
        serde_json::to_writer(&mut out, &report)?;
        writeln!(out)?;
    } else {
        print_text(&mut out, &plant, &controller, &options, &run, &missed)?;
        writeln!(
            out,
            "stability   {} (largest closed-loop pole magnitude {}){}",
            if stability.closed_loop_stable {
                "stable"
            } else {
                "UNSTABLE"
            },
            show::number(stability.closed_loop_spectral_radius, 5),
            show::beside(&missed, Spec::Stability)
        )?;
        figures.write(&mut out, &missed)?;
        show::write_specs_line(
            &mut out,
            &missed,
            "stable, GM, PM, Ms, chatter, saturation, peak |v|, the beam moves",
        )?;
        if args.samples {
            print_samples(&mut out, &run.samples)?;
        }
        show::write_predicted(&mut out, predicted)?;
    }
    out.flush()?;
    refuse_unstable(run.outcome, stability, plant.sample_time_s())
}

/// The error (after the figures are printed) of a loop that diverged or whose linear closed loop
/// is unstable.
fn refuse_unstable(outcome: Outcome, stability: LinearStability, sample_time_s: f64) -> Result<()> {
    if let Outcome::Diverged { at_sample } = outcome {
        bail!(
            "the loop diverged at sample {at_sample} (t = {:.2} s): the closed loop is unstable \
             with this controller; lower the gain or move the controller's zero and pole \
             (see `servolab margins`)",
            at_sample as f64 * sample_time_s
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

/// The loop's margins on the plant and its sensitivity peak, as `servolab design` judges them.
#[derive(Debug, Clone, Copy, Serialize)]
struct LoopFigures {
    /// Minimum |gain margin|, dB (`None`: infinite).
    gain_margin_db: Option<f64>,
    /// Minimum phase margin, degrees (`None`: |L| never crosses 1).
    phase_margin_deg: Option<f64>,
    /// Sensitivity peak Ms = max |1/(1 + L)| on the tuner's frequency grid.
    sensitivity_peak: f64,
}

impl LoopFigures {
    fn of(
        plant: &TransferFunction<Discrete>,
        controller: &Controller,
        reference: &[f64],
        options: &LoopOptions,
    ) -> Result<Self> {
        let the_loop = Loop::at_plant_rate(controller, plant)?;
        let m = margins(the_loop.loop_gain()).context("cannot compute the loop's margins")?;
        let tune = TuneOptions::for_plant(controller.kind(), plant, reference)?;
        let score = score_design(
            std::slice::from_ref(plant),
            reference,
            options,
            &tune,
            controller,
        )
        .context("cannot compute the loop's sensitivity peak")?;
        Ok(LoopFigures {
            gain_margin_db: m.gain_margin.map(|g| g.gain_margin_db),
            phase_margin_deg: m.phase_margin.map(|p| p.phase_margin_deg),
            sensitivity_peak: score.sensitivity_peak,
        })
    }

    /// Every specification missed: these figures and the run's, with the default limits and
    /// the command limit as the peak's.
    fn missed_specs(
        &self,
        stability: LinearStability,
        run: &ClosedLoopRun,
        reference: &[f64],
        options: &LoopOptions,
    ) -> Vec<MissedSpec> {
        let m = run.metrics.as_ref();
        let figures = SpecFigures {
            closed_loop_stable: Some(stability.closed_loop_stable),
            gain_margin_db: self.gain_margin_db,
            phase_margin_deg: self.phase_margin_deg,
            sensitivity_peak: Some(self.sensitivity_peak),
            chatter_v: m.map(|m| m.chatter_v),
            saturated_fraction: m.map(|m| m.saturated_fraction),
            peak_command_v: m.map(|m| m.peak_command_v),
            hit_bumpers: None,
            rms_and_reference_rms_counts: m
                .map(|m| (m.rms_error_counts, reference_rms_counts(reference))),
        };
        missed_specs(&figures, &show::limits_for(options.command_limit_v))
    }

    fn write(&self, out: &mut impl Write, missed: &[MissedSpec]) -> Result<()> {
        match self.gain_margin_db {
            Some(g) => writeln!(
                out,
                "GM          {} dB{}",
                show::number(g, 4),
                show::beside(missed, Spec::GainMargin)
            )?,
            None => writeln!(out, "GM          infinite")?,
        }
        match self.phase_margin_deg {
            Some(p) => writeln!(
                out,
                "PM          {}°{}",
                show::number(p, 4),
                show::beside(missed, Spec::PhaseMargin)
            )?,
            None => writeln!(out, "PM          none (|L| never crosses 1)")?,
        }
        writeln!(
            out,
            "Ms          {}{}",
            show::number(self.sensitivity_peak, 4),
            show::beside(missed, Spec::SensitivityPeak)
        )?;
        Ok(())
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
    #[serde(flatten)]
    figures: Option<LoopFigures>,
    /// Every specification missed (`[]`: none).
    missed_specs: Vec<show::Flag>,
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
            figures: None,
            missed_specs: Vec::new(),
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
    missed: &[MissedSpec],
) -> Result<()> {
    let d = controller.transfer_function(plant.sample_time_s())?;
    writeln!(out, "plant       G(z) = {}", show::transfer_function(plant))?;
    writeln!(out, "controller  {}", show::controller(controller))?;
    writeln!(out, "            D(z) = {}", show::transfer_function(&d))?;
    writeln!(
        out,
        "reference   {} samples over {:.2} s",
        run.samples.reference_counts.len(),
        run.samples.time_s.last().copied().unwrap_or(0.0)
    )?;
    match (&run.outcome, &run.metrics) {
        (Outcome::Completed, Some(m)) => {
            writeln!(out, "outcome     completed")?;
            show::write_run_figures(out, m, options.command_limit_v, "RMS error", missed)?;
        }
        (Outcome::Diverged { at_sample }, _) => {
            writeln!(
                out,
                "outcome     DIVERGED at sample {at_sample}: the loop is unstable; no RMS is reported"
            )?;
        }
        (Outcome::Completed, None) => bail!("a completed run without metrics (a bug)"),
    }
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
