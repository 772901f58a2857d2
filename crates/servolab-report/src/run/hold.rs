//! The final hold on the rig for the submitted PD and PID: whether integral action pays, with
//! the figure of the hold and the numbers that say why.

use servolab::controller::ControllerKind;
use servolab::design::verdict::hold_error_counts;
use servolab::pipeline::{DesignOutcome, HOLD_S, RunResult};

use super::{Figures, lab_label};
use crate::error::Result;
use crate::format;
use crate::html::Block;
use crate::plot::{Axis, Orientation, Plot, Series, Style};

/// The submitted design of `kind` with its rig run and hold error.
fn submitted(r: &RunResult, kind: ControllerKind) -> Option<(&DesignOutcome, f64)> {
    let d = r.designs.iter().find(|d| d.kind == kind && d.submitted)?;
    let hold = hold_error_counts(&d.lab.as_ref()?.samples, HOLD_S)?;
    Some((d, hold))
}

/// The hold figure and its paragraph, when both PD and PID were submitted and run on a rig.
pub(super) fn blocks(r: &RunResult, figures: &mut Figures) -> Result<Vec<Block>> {
    let (Some(pd), Some(pid)) = (
        submitted(r, ControllerKind::Pd),
        submitted(r, ControllerKind::Pid),
    ) else {
        return Ok(Vec::new());
    };
    let plot = figures.plot(
        "hold pd pid",
        2,
        &hold_plots(r, &[pd.0, pid.0]),
        &format!(
            "The final {} s hold on the {}: the error and the command of the submitted PD and PID, {}.",
            format::number(HOLD_S, 3),
            lab_label(r),
            match r.identification.friction.static_v {
                Some(_) => "with the identified breakaway (static friction) level of the command",
                None => "without a breakaway level: the data show no breakaway from rest, so static friction is not identified",
            }
        ),
    )?;
    Ok(vec![Block::Paragraph(words(r, pd, pid)), plot])
}

/// The error and the command over the last [`HOLD_S`] seconds, each design a series.
fn hold_plots(r: &RunResult, designs: &[&DesignOutcome]) -> Vec<Plot> {
    let mut error = Plot::new(Axis::linear("t (s)"), Axis::linear("e (counts)"))
        .titled("error over the hold")
        .sized(470, 260);
    let mut command = Plot::new(Axis::linear("t (s)"), Axis::linear("u (V)"))
        .titled("command over the hold")
        .sized(470, 260);
    for (i, d) in designs.iter().enumerate() {
        let Some(lab) = &d.lab else { continue };
        let s = &lab.samples;
        let end = s.time_s.last().copied().unwrap_or(0.0);
        let from = s.time_s.partition_point(|&t| t < end - HOLD_S - 1e-9);
        let t = s.time_s[from..].to_vec();
        error = error.with_series(
            Series::line(
                &d.kind.to_string(),
                t.clone(),
                s.error_counts[from..].to_vec(),
            )
            .colored(i),
        );
        command = command.with_series(
            Series::line(&d.kind.to_string(), t, s.command_v[from..].to_vec())
                .styled(Style::Steps)
                .colored(i),
        );
    }
    if let Some(v) = r.identification.friction.static_v {
        let label = format!("±{} V breakaway", format::number(v, 3));
        command = command
            .with_guide(Orientation::Horizontal, v, &label)
            .with_guide(Orientation::Horizontal, -v, "");
    }
    vec![error, command]
}

/// PD's and PID's hold errors, and why integral action pays or does not, from the figures.
fn words(
    r: &RunResult,
    (pd, pd_hold): (&DesignOutcome, f64),
    (pid, pid_hold): (&DesignOutcome, f64),
) -> String {
    let ratio = pid_hold / pd_hold.max(f64::MIN_POSITIVE);
    let head = format!(
        "Integral action in the hold: on the {} the submitted PID ends the reference {} counts off on average over the last {} s, the submitted PD {} counts (PID/PD = {}).",
        lab_label(r),
        format::number(pid_hold, 3),
        format::number(HOLD_S, 3),
        format::number(pd_hold, 3),
        format::number(ratio, 3)
    );
    let mut out = head;
    if ratio <= 0.5 {
        out.push_str(" Integral action pays: the PID's integrator pushes the command past the friction's breakaway and the beam moves on to the target.");
        return out;
    }
    let ends = |d: &DesignOutcome| {
        let s = &d.lab.as_ref()?.samples;
        let end = *s.time_s.last()?;
        let from = s.time_s.partition_point(|&t| t < end - HOLD_S - 1e-9);
        Some((*s.error_counts.get(from)?, *s.error_counts.last()?))
    };
    if let (Some((pd0, pd1)), Some((pid0, pid1))) = (ends(pd), ends(pid))
        && pd0.abs() > 2.0 * pd_hold
    {
        out.push_str(&format!(
            " Integral action cannot pay here: over the hold the error is mostly what is left of the last move. At the start of the hold the PD is {} counts off and the PID {}; they end at {} and {} counts, so the mean |e| is the decay of that lag, which an integrator does not speed up.",
            format::number(pd0, 3),
            format::number(pid0, 3),
            format::number(pd1, 3),
            format::number(pid1, 3)
        ));
    }
    if let (Some(g), Some(vs)) = (
        pd.predicted.parallel_gains,
        r.identification.friction.static_v,
    ) && g.kp.abs() > 0.0
    {
        out.push_str(&format!(
            " The friction's dead band, the breakaway {} V over the PD's Kp = {} V/count, is ±{} counts: that is the error friction can hold, not the mean.",
            format::number(vs, 3),
            format::number(g.kp, 3),
            format::number(vs / g.kp.abs(), 3)
        ));
    }
    if let Some(g) = pid.predicted.parallel_gains {
        out.push_str(&format!(
            " The submitted PID has Ki = {} V/(count·s) against Kp = {} V/count.",
            format::number(g.ki_per_s, 3),
            format::number(g.kp, 3)
        ));
    }
    out
}
