//! `servolab bode`: Bode data of D(z)G(z) up to the Nyquist frequency, with its margins.

use std::io::Write;

use anyhow::Result;
use serde::Serialize;
use servolab::lti::frequency::{FrequencyResponse, default_grid, frequency_response};
use servolab::lti::margins::{StabilityMargins, margins};

use crate::args::BodeArgs;
use crate::commands::simulate::{controller_from_args, plant_from_args};
use crate::figures::{inputs, loop_bode_figure, sensitivity_peak};

#[derive(Serialize)]
struct Report<'a> {
    response: &'a FrequencyResponse,
    margins: &'a StabilityMargins,
    /// Ms on the model (`null`: the closed loop is unstable).
    sensitivity_peak: Option<f64>,
}

pub fn run(args: &BodeArgs) -> Result<()> {
    let plant = plant_from_args(&args.plant)?;
    let controller = controller_from_args(&args.controller, plant.time_base(), "the plant")?;
    let the_loop = servolab::feedback::Loop::new(&controller, &plant)?;
    let loop_gain = the_loop.loop_gain();
    let grid = default_grid(loop_gain, args.points)?;
    let response = frequency_response(loop_gain, &grid)?;
    let m = margins(loop_gain)?;
    let ms = sensitivity_peak(&plant, controller.controller())?;
    args.figure.write(
        || loop_bode_figure(&the_loop, &grid, &m, ms),
        &inputs(&args.plant, &args.controller),
    )?;
    let mut out = std::io::stdout().lock();
    if args.json {
        serde_json::to_writer(
            &mut out,
            &Report {
                response: &response,
                margins: &m,
                sensitivity_peak: ms,
            },
        )?;
        writeln!(out)?;
        return Ok(());
    }
    if args.csv {
        writeln!(out, "omega_rad_s,frequency_hz,magnitude_db,phase_deg")?;
    } else {
        writeln!(out, "# L(z) = {loop_gain}")?;
        if let Some(g) = m.gain_margin {
            writeln!(
                out,
                "# GM {:.4} dB at {:.4} rad/s",
                g.gain_margin_db, g.phase_crossover_rad_s
            )?;
        }
        if let Some(p) = m.phase_margin {
            writeln!(
                out,
                "# PM {:.4} deg at {:.4} rad/s",
                p.phase_margin_deg, p.gain_crossover_rad_s
            )?;
        }
        match ms {
            Some(ms) => writeln!(out, "# Ms {ms:.4} (peak of |1/(1 + L)|)")?,
            None => writeln!(out, "# Ms none (the closed loop is unstable)")?,
        }
        writeln!(
            out,
            "{:>14} {:>12} {:>12} {:>12}",
            "omega (rad/s)", "f (Hz)", "|L| (dB)", "phase (deg)"
        )?;
    }
    for i in 0..response.omega_rad_s.len() {
        let (w, f, db, ph) = (
            response.omega_rad_s[i],
            response.frequency_hz[i],
            response.magnitude_db[i],
            response.phase_deg[i],
        );
        if args.csv {
            writeln!(out, "{w},{f},{db},{ph}")?;
        } else {
            writeln!(out, "{w:>14.6} {f:>12.6} {db:>12.4} {ph:>12.4}")?;
        }
    }
    Ok(())
}
