//! `servolab margins`: every crossover of D(z)G(z), the minimum margins and stability.

use std::io::Write;

use anyhow::Result;
use servolab::lti::frequency::default_grid;
use servolab::lti::margins::{StabilityMargins, margins};

use crate::args::MarginsArgs;
use crate::commands::simulate::{controller_from_args, plant_from_args};
use crate::figures::{BODE_POINTS, inputs, loop_bode_figure};

/// "stable (largest pole magnitude …)" or "UNSTABLE (…)".
pub(crate) fn stability_text(m: &StabilityMargins) -> String {
    format!(
        "{} (largest pole magnitude {:.6})",
        if m.closed_loop_stable {
            "stable"
        } else {
            "UNSTABLE"
        },
        m.closed_loop_spectral_radius
    )
}

pub fn run(args: &MarginsArgs) -> Result<()> {
    let plant = plant_from_args(&args.plant)?;
    let controller = controller_from_args(&args.controller, plant.time_base(), "the plant")?;
    let the_loop = servolab::feedback::Loop::new(&controller, &plant)?;
    let loop_gain = the_loop.loop_gain();
    let m = margins(loop_gain)?;
    args.figure.write(
        || {
            let grid = default_grid(loop_gain, BODE_POINTS)?;
            loop_bode_figure(&the_loop, &grid, &m)
        },
        &inputs(&args.plant, &args.controller),
    )?;
    let mut out = std::io::stdout().lock();
    if args.json {
        serde_json::to_writer(&mut out, &m)?;
        writeln!(out)?;
        return Ok(());
    }
    writeln!(out, "controller  {controller}")?;
    writeln!(out, "loop        L(z) = {loop_gain}")?;
    match m.gain_margin {
        Some(g) => writeln!(
            out,
            "GM          {:.4} dB ({:.6}x) at {:.4} rad/s",
            g.gain_margin_db, g.gain_margin_ratio, g.phase_crossover_rad_s
        )?,
        None => writeln!(
            out,
            "GM          infinite (the phase never crosses -180 deg)"
        )?,
    }
    match m.phase_margin {
        Some(p) => writeln!(
            out,
            "PM          {:.4} deg at {:.4} rad/s",
            p.phase_margin_deg, p.gain_crossover_rad_s
        )?,
        None => writeln!(out, "PM          none (|L| never crosses 1)")?,
    }
    for g in &m.phase_crossings {
        writeln!(
            out,
            "  phase crossover {:.4} rad/s: GM {:.4} dB",
            g.phase_crossover_rad_s, g.gain_margin_db
        )?;
    }
    for p in &m.gain_crossings {
        writeln!(
            out,
            "  gain crossover  {:.4} rad/s: PM {:.4} deg",
            p.gain_crossover_rad_s, p.phase_margin_deg
        )?;
    }
    writeln!(out, "closed loop {}", stability_text(&m))?;
    Ok(())
}
