//! `servolab trajectory`: the reference as a table, CSV or JSON.

use std::io::Write;

use anyhow::{Context, Result};
use servolab::lti::Discrete;
use servolab::trajectory::{TrajectorySpec, build_trajectory};

use crate::args::TrajectoryArgs;

pub fn run(args: &TrajectoryArgs) -> Result<()> {
    let time_base = Discrete::new(args.sample_time_s)?;
    let r = build_trajectory(&TrajectorySpec::brief(), time_base)
        .context("cannot build the reference trajectory")?;
    args.figure
        .write(|| Ok(servolab_report::single::reference_figure(&r)), &[])?;
    let mut out = std::io::stdout().lock();
    if args.json {
        serde_json::to_writer(&mut out, &r)?;
        writeln!(out)?;
    } else if args.csv {
        writeln!(
            out,
            "t_s,position_counts,velocity_counts_per_s,acceleration_counts_per_s2"
        )?;
        for k in 0..r.len() {
            writeln!(
                out,
                "{},{},{},{}",
                r.time_s[k],
                r.position_counts[k],
                r.velocity_counts_per_s[k],
                r.acceleration_counts_per_s2[k]
            )?;
        }
    } else {
        writeln!(
            out,
            "# reference: {} samples at T = {} s, peak velocity {:.1} counts/s",
            r.len(),
            r.sample_time_s(),
            r.peak_velocity_counts_per_s()
        )?;
        writeln!(
            out,
            "{:>4} {:>7} {:>12} {:>14} {:>16}",
            "k", "t (s)", "r (counts)", "v (counts/s)", "a (counts/s^2)"
        )?;
        for k in 0..r.len() {
            writeln!(
                out,
                "{:>4} {:>7.2} {:>12.4} {:>14.4} {:>16.4}",
                k,
                r.time_s[k],
                r.position_counts[k],
                r.velocity_counts_per_s[k],
                r.acceleration_counts_per_s2[k]
            )?;
        }
    }
    Ok(())
}
