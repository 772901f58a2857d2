//! Every design compared: one table, the predicted-against-measured discussion from its
//! numbers, and the RMS-against-peak-command trade-off.

use servolab::design::verdict;
use servolab::export::controller_files::DesignMethod;
use servolab::pipeline::{DesignOutcome, RunResult};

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
        .zip(r.method_labels())
        .map(|(row, method)| {
            vec![
                format!("{}{}", row.kind, if row.submitted { " *" } else { "" }),
                method,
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
    blocks.extend(super::hold::blocks(r, figures)?);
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

/// The predicted-versus-measured discussion, from the numbers: the submitted designs, then
/// every Part I design of the table ranked by how far the rig departs from its prediction,
/// with the cause each figure shows, and whether the departure follows the margins or the
/// chatter (Spearman's ρ over the table).
fn discussion(r: &RunResult) -> String {
    if r.lab_rig.is_none() {
        return "No lab figures: the designs were not run on a rig.".into();
    }
    let all = departures(r);
    let parts: Vec<String> = all
        .iter()
        .filter(|x| x.design.submitted)
        .map(|x| {
            format!(
                "{} {} → {} counts ({} %)",
                x.design.kind,
                format::number(x.predicted, 4),
                format::number(x.measured, 4),
                signed(x.change_pct)
            )
        })
        .collect();
    format!(
        "Predicted → measured RMS of the submitted designs: {}.{}{} The prediction is the linear loop on the chosen model; the {} adds what the model leaves out: Coulomb and static friction, quantization of the command and of the angle, amplifier limits and the beam mode.",
        parts.join("; "),
        largest_departures(r, &all),
        follows_margins(&all),
        lab_rig_name(r)
    )
}

/// A Part I design's prediction against the rig.
struct Departure<'a> {
    design: &'a DesignOutcome,
    label: String,
    predicted: f64,
    measured: f64,
    change_pct: f64,
}

/// Every Part I design and counter-example with a prediction and a rig run, the largest
/// |departure| first.
fn departures(r: &RunResult) -> Vec<Departure<'_>> {
    let mut out: Vec<Departure<'_>> = r
        .designs
        .iter()
        .chain(&r.counter_examples)
        .filter_map(|d| {
            let predicted = d.predicted.rms_error_counts?;
            let measured = d.lab.as_ref()?.metrics.rms_error_counts;
            Some(Departure {
                design: d,
                label: d.label(),
                predicted,
                measured,
                change_pct: 100.0 * (measured - predicted) / predicted,
            })
        })
        .collect();
    out.sort_by(|a, b| b.change_pct.abs().total_cmp(&a.change_pct.abs()));
    out
}

fn signed(c: f64) -> String {
    format!(
        "{}{}",
        if c >= 0.0 { "+" } else { "" },
        format::decimals(c, 0)
    )
}

/// The two largest departures of the table, each with its margin and what its rig run shows.
fn largest_departures(r: &RunResult, all: &[Departure<'_>]) -> String {
    if all.len() < 2 {
        return String::new();
    }
    let words: Vec<String> = all
        .iter()
        .take(2)
        .map(|x| {
            format!(
                "{} {} % (PM {}°): {}",
                x.label,
                signed(x.change_pct),
                format::optional(
                    x.design
                        .predicted
                        .margins
                        .phase_margin
                        .map(|m| m.phase_margin_deg),
                    3
                ),
                cause(r, x.design)
            )
        })
        .collect();
    format!(
        " Of the {} Part I designs in the table, the rig departs most from {}.",
        all.len(),
        words.join("; and from ")
    )
}

/// The friction level a still beam's command stays under, as identified: the static
/// (breakaway) level when the data show breakaway, else the Coulomb level, a lower bound.
pub(super) fn breakaway_words(r: &RunResult) -> String {
    let f = &r.identification.friction;
    match (f.static_v, f.coulomb_v) {
        (Some(s), _) => format!(
            "below the {} V that breaks the friction away",
            format::number(s, 3)
        ),
        (None, Some(c)) => format!(
            "below the identified Coulomb friction of {} V (the breakaway level is above it)",
            format::number(c, 3)
        ),
        (None, None) => {
            "too small to break the friction away (the model has no friction term)".into()
        }
    }
}

/// What a design's rig run shows that its prediction does not: a beam that never moves, a
/// saturated command, or neither.
pub(super) fn cause(r: &RunResult, d: &DesignOutcome) -> String {
    let Some(lab) = &d.lab else {
        return "no rig run".into();
    };
    let m = &lab.metrics;
    if verdict::beam_never_moves(m, &r.trajectory.position_counts) {
        format!(
            "the beam never moves, its command peaking at {} V, {}",
            format::number(m.peak_command_v, 3),
            breakaway_words(r)
        )
    } else if m.saturated_fraction > servolab::pipeline::stages::MAX_LAB_SATURATED_FRACTION {
        format!(
            "its command saturates on {} % of the samples",
            format::number(100.0 * m.saturated_fraction, 3)
        )
    } else {
        format!(
            "neither a still beam nor saturation ({} % saturated)",
            format::number(100.0 * m.saturated_fraction, 3)
        )
    }
}

/// Whether |departure| rises or falls with the phase margin and with the chatter over the
/// table, by Spearman's ρ (|ρ| < 0.3: it does not follow).
fn follows_margins(all: &[Departure<'_>]) -> String {
    let pairs = |figure: fn(&DesignOutcome) -> Option<f64>| -> (Vec<f64>, Vec<f64>) {
        all.iter()
            .filter_map(|x| Some((figure(x.design)?, x.change_pct.abs())))
            .unzip()
    };
    let pm = pairs(|d| d.predicted.margins.phase_margin.map(|m| m.phase_margin_deg));
    let chatter = pairs(|d| d.predicted.chatter_v);
    let say = |name: &str, (x, y): &(Vec<f64>, Vec<f64>)| {
        verdict::rank_correlation(x, y).map(|rho| {
            let how = if rho >= 0.3 {
                format!("rises with the {name}")
            } else if rho <= -0.3 {
                format!("falls as the {name} rises")
            } else {
                format!("does not follow the {name}")
            };
            format!(
                "{how} (Spearman's ρ = {} over {} designs)",
                format::decimals(rho, 2),
                x.len()
            )
        })
    };
    let found: Vec<String> = [say("phase margin", &pm), say("chatter", &chatter)]
        .into_iter()
        .flatten()
        .collect();
    if found.is_empty() {
        return String::new();
    }
    format!(" The departure {}.", found.join("; it "))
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
                        DesignMethod::ByHand => " by hand",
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
