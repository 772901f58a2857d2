//! Every design compared: one table, the predicted-against-measured discussion from its
//! numbers, and the RMS-against-peak-command trade-off.

use servolab::export::controller_files::DesignMethod;
use servolab::pipeline::RunResult;

use super::{Figures, lab_label, lab_rig_name};
use crate::error::Result;
use crate::format;
use crate::html::{Block, Section, Table};
use crate::plot::{Axis, Marker, Orientation, Plot, Series, Style};

/// Every design in one table, the predicted-against-measured discussion and the trade-off.
pub(super) fn section(r: &RunResult, figures: &mut Figures) -> Result<Section> {
    let s = r.summary();
    let lab = lab_label(r);
    let opt = format::optional;
    let rows = s
        .designs
        .iter()
        .map(|row| {
            vec![
                format!("{}{}", row.kind, if row.submitted { " *" } else { "" }),
                row.method.name().into(),
                row.parameters
                    .iter()
                    .map(|(n, v)| format!("{n} = {}", format::number(*v, 5)))
                    .collect::<Vec<_>>()
                    .join(", "),
                opt(row.predicted_rms_error_counts, 4),
                opt(row.lab_rms_error_counts, 4),
                opt(row.predicted_peak_command_v, 3),
                opt(row.lab_peak_command_v, 3),
                opt(row.gain_margin_db.map(f64::abs), 3),
                opt(row.phase_margin_deg, 3),
            ]
        })
        .collect();
    let mut blocks = vec![Block::Table(Table {
        header: [
            "controller",
            "method",
            "parameters",
            "predicted RMS (counts)",
            &format!("{lab} RMS (counts)"),
            "predicted peak |v| (V)",
            &format!("{lab} peak |v| (V)"),
            "|GM| (dB)",
            "PM (°)",
        ]
        .iter()
        .map(|h| h.to_string())
        .collect(),
        rows,
        caption: format!(
            "Every design; * the submitted design of its form (in controllers/{}<form>.m).",
            r.config.initials
        ),
    })];
    blocks.push(Block::Paragraph(discussion(r)));
    for f in &r.failures {
        blocks.push(Block::Paragraph(format!(
            "No {} design ({}): {}",
            f.kind,
            f.method.name(),
            f.reason
        )));
    }
    blocks.push(tradeoff(r, figures)?);
    Ok(Section::new(
        "compare",
        "Every design: predicted against measured",
        blocks,
    ))
}

/// The predicted-versus-measured discussion, from the numbers.
fn discussion(r: &RunResult) -> String {
    if r.lab_rig.is_none() {
        return "No lab figures: the designs were not run on a rig.".into();
    }
    let mut changes = Vec::new();
    for d in r.designs.iter().filter(|d| d.submitted) {
        let (Some(p), Some(l)) = (
            d.predicted.rms_error_counts,
            d.lab.as_ref().map(|l| l.metrics.rms_error_counts),
        ) else {
            continue;
        };
        changes.push((d, p, l, 100.0 * (l - p) / p));
    }
    let signed = |c: f64| {
        format!(
            "{}{}",
            if c >= 0.0 { "+" } else { "" },
            format::decimals(c, 0)
        )
    };
    let parts: Vec<String> = changes
        .iter()
        .map(|(d, p, l, c)| {
            format!(
                "{} {} → {} counts ({} %)",
                d.kind,
                format::number(*p, 4),
                format::number(*l, 4),
                signed(*c)
            )
        })
        .collect();
    let by_size =
        |a: &&(_, f64, f64, f64), b: &&(_, f64, f64, f64)| a.3.abs().total_cmp(&b.3.abs());
    let extremes = match (
        changes.iter().max_by(by_size),
        changes.iter().min_by(by_size),
    ) {
        (Some(most), Some(least)) if changes.len() > 1 => {
            let margins = |d: &servolab::pipeline::DesignOutcome| {
                format!(
                    "PM {}°, chatter {} V",
                    format::optional(
                        d.predicted.margins.phase_margin.map(|m| m.phase_margin_deg),
                        3
                    ),
                    format::optional(d.predicted.chatter_v, 3)
                )
            };
            format!(
                " The largest departure is {}'s ({} %; {}), the smallest {}'s ({} %; {}).",
                most.0.kind,
                signed(most.3),
                margins(most.0),
                least.0.kind,
                signed(least.3),
                margins(least.0)
            )
        }
        _ => String::new(),
    };
    format!(
        "Predicted → measured RMS of the submitted designs: {}.{extremes} The prediction is the linear loop on the chosen model; the {} adds what the model leaves out: Coulomb and static friction, quantization of the command and of the angle, amplifier limits and the beam mode.",
        parts.join("; "),
        lab_rig_name(r)
    )
}

fn tradeoff(r: &RunResult, figures: &mut Figures) -> Result<Block> {
    let mut plot = Plot::new(
        Axis::linear("peak |v| (V)"),
        Axis::log("RMS error (counts)"),
    )
    .titled("RMS against peak command");
    for (i, d, t) in r
        .designs
        .iter()
        .enumerate()
        .filter_map(|(i, d)| Some((i, d, d.tuning.as_ref()?)))
    {
        plot = plot.with_series(
            Series::line(
                &format!("{} front", d.kind),
                t.pareto_front.iter().map(|p| p.peak_command_v).collect(),
                t.pareto_front.iter().map(|p| p.rms_error_counts).collect(),
            )
            .colored(i),
        );
    }
    let designs: Vec<_> = r
        .designs
        .iter()
        .filter(|d| d.predicted.rms_error_counts.is_some())
        .collect();
    plot = plot.with_series(
        Series::line(
            "designs",
            designs
                .iter()
                .map(|d| d.predicted.peak_command_v.unwrap_or(f64::NAN))
                .collect(),
            designs
                .iter()
                .map(|d| d.predicted.rms_error_counts.unwrap_or(f64::NAN))
                .collect(),
        )
        .styled(Style::Points(Marker::Square))
        .colored(7),
    );
    let limit = r.config.design.command_limit_v;
    plot = plot
        .with_guide(
            Orientation::Vertical,
            limit,
            &format!("{} V limit", format::number(limit, 3)),
        )
        .sized(940, 420);
    for d in &designs {
        if let (Some(x), Some(y)) = (d.predicted.peak_command_v, d.predicted.rms_error_counts) {
            plot = plot.with_note(
                (x, y),
                &format!(
                    "{}{}",
                    d.kind,
                    match d.method {
                        DesignMethod::PolePlacement => "",
                        DesignMethod::Tuned => " tuned",
                        DesignMethod::Lqr => " LQR",
                    }
                ),
            );
        }
    }
    figures.plot(
        "rms against peak",
        1,
        &[plot],
        "Pareto fronts of the tuners' global stage (designs meeting every constraint but the peak limit) and the designs themselves (■, labelled; tuned ones say so).",
    )
}
