//! `servolab margins`: every crossover of D(z)G(z), the minimum margins and stability.

use std::io::Write;

use anyhow::Result;
use servolab::controller::SampledController;
use servolab::lti::frequency::default_grid;
use servolab::lti::margins::{StabilityMargins, margins};
use servolab::lti::{Discrete, TransferFunction};

use crate::args::MarginsArgs;
use crate::commands::show;
use crate::commands::simulate::{controller_from_args, plant_from_args};
use crate::figures::{BODE_POINTS, inputs, loop_bode_figure, sensitivity_peak};

/// `--json`: the margins with Ms beside them.
#[derive(serde::Serialize)]
struct Report<'a> {
    #[serde(flatten)]
    margins: &'a StabilityMargins,
    /// Ms on the model (`null`: the closed loop is unstable).
    sensitivity_peak: Option<f64>,
}

/// "stable (largest pole magnitude …)" or "UNSTABLE (…)".
pub(crate) fn stability_text(m: &StabilityMargins) -> String {
    format!(
        "{} (largest pole magnitude {})",
        if m.closed_loop_stable {
            "stable"
        } else {
            "UNSTABLE"
        },
        show::number(m.closed_loop_spectral_radius, 6)
    )
}

pub fn run(args: &MarginsArgs) -> Result<()> {
    let plant = plant_from_args(&args.plant)?;
    let controller = controller_from_args(&args.controller, plant.time_base(), "the plant")?;
    let the_loop = servolab::feedback::Loop::new(&controller, &plant)?;
    let loop_gain = the_loop.loop_gain();
    let m = margins(loop_gain)?;
    let ms = sensitivity_peak(&plant, controller.controller())?;
    args.figure.write(
        || {
            let grid = default_grid(loop_gain, BODE_POINTS)?;
            loop_bode_figure(&the_loop, &grid, &m, ms)
        },
        &inputs(&args.plant, &args.controller),
    )?;
    let mut out = std::io::stdout().lock();
    if args.json {
        serde_json::to_writer(
            &mut out,
            &Report {
                margins: &m,
                sensitivity_peak: ms,
            },
        )?;
        writeln!(out)?;
        return Ok(());
    }
    write_text(&mut out, &controller, loop_gain, &m, ms)
}

/// The margins in words, one figure per line.
fn write_text(
    out: &mut impl Write,
    controller: &SampledController,
    loop_gain: &TransferFunction<Discrete>,
    m: &StabilityMargins,
    ms: Option<f64>,
) -> Result<()> {
    writeln!(
        out,
        "controller  {}",
        show::controller(controller.controller())
    )?;
    writeln!(
        out,
        "loop        L(z) = {}",
        show::transfer_function(loop_gain)
    )?;
    match m.gain_margin {
        Some(g) => writeln!(
            out,
            "GM          {} dB ({}×) at {} rad/s",
            show::number(g.gain_margin_db, 5),
            show::number(g.gain_margin_ratio, 6),
            show::number(g.phase_crossover_rad_s, 5)
        )?,
        None => writeln!(out, "GM          infinite (the phase never crosses −180°)")?,
    }
    match m.phase_margin {
        Some(p) => writeln!(
            out,
            "PM          {}° at {} rad/s",
            show::number(p.phase_margin_deg, 5),
            show::number(p.gain_crossover_rad_s, 5)
        )?,
        None => writeln!(out, "PM          none (|L| never crosses 1)")?,
    }
    for g in &m.phase_crossings {
        writeln!(
            out,
            "  phase crossover {} rad/s: GM {} dB",
            show::number(g.phase_crossover_rad_s, 5),
            show::number(g.gain_margin_db, 5)
        )?;
    }
    for p in &m.gain_crossings {
        writeln!(
            out,
            "  gain crossover  {} rad/s: PM {}°",
            show::number(p.gain_crossover_rad_s, 5),
            show::number(p.phase_margin_deg, 5)
        )?;
    }
    match ms {
        Some(ms) => writeln!(
            out,
            "Ms          {} (peak of |1/(1 + L)|)",
            show::number(ms, 5)
        )?,
        None => writeln!(out, "Ms          none (the closed loop is unstable)")?,
    }
    writeln!(out, "closed loop {}", stability_text(m))?;
    Ok(())
}
