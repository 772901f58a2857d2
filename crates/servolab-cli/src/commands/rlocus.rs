//! `servolab rlocus`: the root locus of D(z)G(z) over the gain.

use std::io::Write;

use anyhow::Result;
use serde::Serialize;
use servolab::controller::Controller;
use servolab::design::root_locus::{
    RootLocus, RootLocusOptions, TargetSolution, closed_loop_poles, gains_for_damping,
    gains_for_frequency, pick_solution, root_locus,
};
use servolab::design::targets::{ZPlaneGrid, default_z_plane_grid};

use servolab_report::single::root_locus_figure;

use crate::args::RlocusArgs;
use crate::commands::show;
use crate::commands::simulate::{controller_from_args, plant_from_args};
use crate::figures::inputs;

#[derive(Serialize)]
struct Report<'a> {
    controller_shape: &'a Controller,
    locus: &'a RootLocus,
    damping_solutions: &'a [TargetSolution],
    frequency_solutions: &'a [TargetSolution],
    picked: Option<TargetSolution>,
    z_plane_grid: &'a ZPlaneGrid,
}

pub fn run(args: &RlocusArgs) -> Result<()> {
    let plant = plant_from_args(&args.plant)?;
    // The gain is what the locus varies: K may be left out.
    let mut shape_args = args.controller.clone();
    let gain_omitted = shape_args.controller.is_some()
        && !shape_args
            .params
            .iter()
            .any(|(n, _)| n.trim() == "K" || n.trim() == "k");
    if gain_omitted {
        shape_args.params.push(("K".into(), 1.0));
    }
    let given = controller_from_args(&shape_args, plant.time_base(), "the plant")?;
    let given_gain = (!gain_omitted).then(|| given.controller().gain());
    let controller = given.controller().with_gain(1.0);
    let shape = servolab::feedback::Loop::unit_gain(&controller, &plant)?
        .loop_gain()
        .clone();
    let locus = root_locus(&shape, &RootLocusOptions::default())?;
    let damping = match args.zeta {
        Some(z) => gains_for_damping(&shape, &locus, z)?,
        None => Vec::new(),
    };
    let frequency = match args.wn {
        Some(w) if args.zeta.is_none() => gains_for_frequency(&shape, &locus, w)?,
        _ => Vec::new(),
    };
    let picked = if args.zeta.is_some() {
        pick_solution(&damping, args.wn)
    } else {
        pick_solution(&frequency, args.wn)
    };
    // The figure's closed-loop poles: at the picked gain, else at the K given.
    args.figure.write(
        || {
            let poles = match picked.map(|p| p.gain).or(given_gain) {
                Some(k) => closed_loop_poles(&shape, k)?,
                None => Vec::new(),
            };
            let grid = default_z_plane_grid(plant.sample_time_s())?;
            let kind = controller.kind().to_string();
            Ok(root_locus_figure(&kind, &grid, &locus, &poles))
        },
        &inputs(&args.plant, &args.controller),
    )?;
    let mut out = std::io::stdout().lock();
    if args.json {
        let grid = default_z_plane_grid(plant.sample_time_s())?;
        let report = Report {
            z_plane_grid: &grid,
            controller_shape: &controller,
            locus: &locus,
            damping_solutions: &damping,
            frequency_solutions: &frequency,
            picked,
        };
        serde_json::to_writer(&mut out, &report)?;
        writeln!(out)?;
        return Ok(());
    }
    writeln!(out, "loop shape  D(z)G(z)/K = {shape}")?;
    print_locus(&mut out, &locus)?;
    print_solutions(&mut out, args, &damping, &frequency, picked)
}

/// The locus's gain range, critical gain, stable ranges and break points, one per line.
fn print_locus(out: &mut impl Write, locus: &RootLocus) -> Result<()> {
    writeln!(
        out,
        "gains       {} points, 0 to {} V/count",
        locus.gains.len(),
        show::number(locus.gains.last().copied().unwrap_or(0.0), 6)
    )?;
    match locus.critical_gain {
        Some(c) => writeln!(
            out,
            "critical    K = {} V/count (pole on the unit circle at {} rad/s)",
            show::number(c.gain, 8),
            show::number(c.frequency_rad_s, 5)
        )?,
        None => writeln!(out, "critical    none: the loop does not become unstable")?,
    }
    for r in &locus.stable_gain_ranges {
        writeln!(
            out,
            "stable for  {} < K < {} V/count",
            show::number(r[0], 6),
            show::number(r[1], 6)
        )?;
    }
    for b in &locus.break_points {
        writeln!(
            out,
            "{:<11} z = {} at K = {} V/count",
            format!("{:?}", b.kind).to_lowercase(),
            show::number(b.z, 6),
            show::number(b.gain, 6)
        )?;
    }
    Ok(())
}

/// The gains for the asked-for ζ or ωn, and the one picked.
fn print_solutions(
    out: &mut impl Write,
    args: &RlocusArgs,
    damping: &[TargetSolution],
    frequency: &[TargetSolution],
    picked: Option<TargetSolution>,
) -> Result<()> {
    for (label, list) in [("zeta", damping), ("wn", frequency)] {
        for s in list.iter() {
            writeln!(
                out,
                "{label:<11} K = {} V/count: z = {} {}j, ζ = {}, ωn = {} rad/s{}{}",
                show::number(s.gain, 8),
                show::number(s.pole.re, 6),
                show::signed(s.pole.im, 6),
                show::number(s.damping_ratio, 4),
                show::number(s.natural_frequency_rad_s, 5),
                if s.stable { "" } else { ", UNSTABLE" },
                if s.dominant { ", dominant" } else { "" }
            )?;
        }
    }
    if args.zeta.is_some() || args.wn.is_some() {
        match picked {
            Some(p) => writeln!(
                out,
                "picked      K = {} V/count (rule: stable and dominant; ωn nearest --wn if given, else the largest)",
                show::number(p.gain, 8)
            )?,
            None => writeln!(
                out,
                "picked      none: no solution is stable with a dominant pair"
            )?,
        }
    }
    Ok(())
}
