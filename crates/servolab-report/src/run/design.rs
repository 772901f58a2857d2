//! One collapsible part per design: D(z) and its parameters, the figures predicted against the
//! rig with the missed specifications, the root locus on the labelled ζ/ωn grid with the step
//! response, the Bode diagram with its margins, and the run on the trajectory.

use servolab::controller::ControllerKind;
use servolab::design::evaluate::BodeData;
use servolab::design::root_locus::RootLocus;
use servolab::design::targets::ZPlaneGrid;
use servolab::export::controller_files::DesignMethod;
use servolab::lti::margins::StabilityMargins;
use servolab::lti::time_response::StepAnalysis;
use servolab::pipeline::{DesignOutcome, RunResult};
use servolab::simulate::LoopSamples;

use super::summary::misses;
use super::{Figures, lab_label, lab_rig_name};
use crate::error::Result;
use crate::format;
use crate::html::{Block, Section, Table};
use crate::plot::{Axis, Marker, Orientation, Plot, Series, Style};

/// The designs section: one `<details>` per design, closed until opened.
pub(super) fn section(r: &RunResult, figures: &mut Figures) -> Result<Section> {
    let mut blocks = vec![Block::Paragraph(format!(
        "{} designs, each by pole placement for ζ = {} and ωn = {} rad/s{}. Open a design for its figures.",
        r.designs.len(),
        format::number(r.target.damping_ratio, 3),
        format::number(r.target.natural_frequency_rad_s, 4),
        if r.designs.iter().any(|d| d.method == DesignMethod::Tuned) {
            ", or tuned for the lowest RMS within the specifications"
        } else {
            ""
        }
    ))];
    // Each design's part is drawn on its own thread; the figures keep the page's order.
    let numbered: Vec<(usize, &DesignOutcome)> = r
        .designs
        .iter()
        .chain(&r.counter_examples)
        .enumerate()
        .collect();
    let mut parts = figures.side_by_side(
        &numbered,
        |&(i, d), f| design_block(r, i, d, f),
        std::slice::from_mut,
    )?;
    let counter_examples = parts.split_off(r.designs.len());
    blocks.extend(parts);
    if let Some(words) = counter_example_words(r) {
        blocks.push(Block::Paragraph(words));
    }
    blocks.extend(counter_examples);
    Ok(Section::new("designs", "The designs", blocks))
}

/// The brief's counter-examples in the core's sentences ([`DesignOutcome::choice`], made from
/// their figures by `servolab::pipeline::counter_examples`, as `summary.json` has them): P at
/// the asked-for ζ, the lightly damped P (at the target's ωn when a stable P reaches it), and
/// the best damping PI reaches.
fn counter_example_words(r: &RunResult) -> Option<String> {
    let placed = |kind: ControllerKind| {
        r.designs
            .iter()
            .filter(move |d| d.kind == kind && d.method == DesignMethod::PolePlacement)
    };
    let said = |d: &DesignOutcome, what: &str| {
        let reason = d
            .choice
            .trim_start_matches("a counter-example: ")
            .trim_start_matches("the lab does not implement this form; ");
        format!("{} ({what}): {reason}.", d.kind.name().to_uppercase())
    };
    let out: Vec<String> = placed(ControllerKind::P)
        .map(|d| said(d, "pole placement"))
        .chain(
            r.counter_examples
                .iter()
                .map(|d| said(d, "counter-example")),
        )
        .chain(placed(ControllerKind::Pi).map(|d| said(d, "pole placement")))
        .collect();
    (!out.is_empty()).then(|| {
        format!(
            "Counter-examples (the lab does not implement P or PI). {}",
            out.join(" ")
        )
    })
}

fn design_block(
    r: &RunResult,
    i: usize,
    d: &DesignOutcome,
    figures: &mut Figures,
) -> Result<Block> {
    let p = &d.predicted;
    let name = d.label();
    let missed = misses(r, d);
    let params = parameter_text(p);
    let summary = summary_line(r, d, &name, &missed);
    let mut rows = figures_rows(&d.predicted, d.lab.as_ref());
    for m in &missed {
        rows.push(vec![
            format!("✗ missed: {}", m.what),
            "—".into(),
            "—".into(),
        ]);
    }
    let kind = d.kind.to_string();
    let mut blocks = vec![
        Block::Paragraph(formula_words(d, &params)),
        Block::Paragraph(rig_words(r, d)),
        Block::Table(Table {
            header: vec!["figure".into(), "predicted".into(), lab_label(r).into()],
            rows,
            caption: "Predicted (chosen model, linear loop with the limit) against the lab run."
                .into(),
        }),
        figures.plot(
            &format!("{} root locus", d.file_name_part()),
            3,
            &[
                root_locus_plot(&r.z_plane_grid, &d.root_locus, &d.predicted.closed_loop_poles, &kind, RootLocusView::Full),
                root_locus_plot(&r.z_plane_grid, &d.root_locus, &d.predicted.closed_loop_poles, &kind, RootLocusView::NearOne),
                step_plot(&d.predicted.step, &kind),
            ],
            &format!("{name}: root locus of D(z)G(z) over the gain K on the z-plane grid of constant ζ and constant ωn (rad/s), ωn labelled on the unit disk, ζ near z = 1; × open-loop poles, ○ zeros, ■ the closed-loop poles of this design. Right: the closed-loop unit-step response on the chosen model."),
        )?,
    ];
    // A counter-example shows its locus and its run; its margins are in the table (the Bode
    // figure would add a page to the printed report and teach nothing the table does not).
    if i < r.designs.len() {
        let bode = figures.plot(
            &format!("{} bode", d.file_name_part()),
            2,
            &bode_plots(&d.predicted.bode, &d.predicted.margins),
            &bode_caption(&name, d),
        )?;
        blocks.push(bode);
    }
    blocks.push(trajectory_figure(r, d, figures)?);
    Ok(Block::Details {
        id: format!("design-{i}-{kind}"),
        summary,
        blocks,
    })
}

/// D(z) as a formula and with its numbers, the rule that placed it, and whether it is submitted.
fn formula_words(d: &DesignOutcome, params: &str) -> String {
    let p = &d.predicted;
    format!(
        "D(z) = {} = {} with {params}. {}{}{}",
        d.kind.formula(),
        p.controller_transfer_function,
        d.rule,
        if d.rule.ends_with('.') { "" } else { "." },
        if d.submitted {
            " This is the submitted design of its form."
        } else {
            ""
        }
    )
}

/// The design on the trajectory: tracking, error and command, predicted and on the lab's rig.
fn trajectory_figure(r: &RunResult, d: &DesignOutcome, figures: &mut Figures) -> Result<Block> {
    let name = d.label();
    let kind = d.kind.to_string();
    figures.plot(
        &format!("{} trajectory", d.file_name_part()),
        3,
        &run_plots(
            (&r.trajectory.time_s, &r.trajectory.position_counts),
            Some(&d.predicted.trajectory_run.samples),
            d.lab.as_ref().map(|l| (lab_label(r), &l.samples)),
            r.config.design.command_limit_v,
            &kind,
        ),
        &match r.lab_rig {
            Some(_) => format!("{name} on the trajectory: tracking, error and command, predicted and on the {}.", lab_rig_name(r)),
            None => format!("{name} on the trajectory: tracking, error and command, predicted (not run on a rig)."),
        },
    )
}

/// The parameters in words, with the PID gains where the form has them.
fn parameter_text(p: &servolab::design::evaluate::DesignEvaluation) -> String {
    let mut params = p
        .controller
        .parameters()
        .iter()
        .map(|(n, v)| format!("{n} = {}", format::number(*v, 6)))
        .collect::<Vec<_>>()
        .join(", ");
    if let Some(g) = p.parallel_gains {
        params.push_str(&format!(
            "; as PID gains (backward-Euler reading s ≈ (z − 1)/(T z)): Kp = {} V/count, Ki = {} V/(count·s), Kd = {} V·s/count",
            format::number(g.kp, 4),
            format::number(g.ki_per_s, 4),
            format::number(g.kd_s, 4)
        ));
    }
    params
}

/// What the design does on the rig and why the prediction differs, from the figures: the
/// choice and the binding constraint, a beam that never moves, the hold error against the
/// linear prediction with the Coulomb load step, saturation.
fn rig_words(r: &RunResult, d: &DesignOutcome) -> String {
    let c = &r.config.design.constraints;
    let mut out = format!("Choice: {}.", d.choice);
    if let Some(b) = servolab::pipeline::stages::binding_constraint(d, c) {
        out.push_str(&format!(" Over the model set it {b}."));
    }
    let Some(lab) = &d.lab else {
        return out;
    };
    let m = &lab.metrics;
    if servolab::design::verdict::beam_never_moves(m, &r.trajectory.position_counts) {
        out.push_str(&format!(
            " On the {} the beam never moves: the RMS error {} counts is the reference's own, \
             because the command peaks at {} V, {}.",
            lab_rig_name(r),
            format::number(m.rms_error_counts, 4),
            format::number(m.peak_command_v, 3),
            super::compare::breakaway_words(r)
        ));
        return out;
    }
    if let Some(p) = d.predicted.rms_error_counts {
        out.push_str(&format!(
            " On the {} the RMS is {} counts against {} predicted ({:+.1} %).",
            lab_rig_name(r),
            format::number(m.rms_error_counts, 4),
            format::number(p, 4),
            100.0 * (m.rms_error_counts / p - 1.0)
        ));
    }
    let hold =
        servolab::design::verdict::hold_error_counts(&lab.samples, servolab::pipeline::HOLD_S);
    if let (Some(h), Some(s)) = (hold, &d.score) {
        out.push_str(&format!(
            " The hold ends {} counts off on average over its last second, where the linear \
             model with a Coulomb-sized load step leaves {} counts: {}",
            format::number(h, 3),
            format::number(s.hold_error_counts, 3),
            hold_words(
                hold_chatter_v(&lab.samples, servolab::pipeline::HOLD_S),
                r.config.design.constraints.max_chatter_v,
                h,
                s.hold_error_counts
            )
        ));
    }
    if m.saturated_fraction > 0.0 {
        out.push_str(&format!(
            " The command saturates on {} % of the samples.",
            format::number(100.0 * m.saturated_fraction, 3)
        ));
    }
    out
}

/// Why the rig's hold error `lab` differs from the linear model's with the Coulomb-sized load
/// step, `model`, or that it does not (`chatter_v` the command's chatter over the hold, against
/// the limit `chatter_limit`): a loop that chatters is not at rest in the hold at all;
/// more than [`HOLD_RATIO`] times the model's is friction sticking the beam short; less than
/// the model's over that factor is the model's constant load acting on a beam at rest, which
/// real friction does not do.
fn hold_words(chatter_v: f64, chatter_limit: f64, lab: f64, model: f64) -> String {
    if chatter_v > chatter_limit {
        return format!(
            "the command chatters through it ({} V, limit {} V), so the beam is not at rest in \
             the hold and the error is that motion's, not friction's.",
            format::number(chatter_v, 3),
            format::number(chatter_limit, 3)
        );
    }
    let floor = model.max(0.5);
    if lab > HOLD_RATIO * floor {
        "friction sticks the beam short of the target (a dead band the linear model does not \
         have), which integral action only removes slowly if at all."
            .into()
    } else if lab * HOLD_RATIO < model {
        "less than that model predicts, because its load keeps pushing a beam at rest, while \
         the rig's friction only opposes motion: a beam that has stopped stays until the command exceeds the breakaway."
            .into()
    } else {
        "within a factor of 1.5 of it, so the friction acts about as that load step does.".into()
    }
}

/// The applied command's chatter over the last `hold_s` seconds of a run (the samples
/// [`servolab::design::verdict::hold_error_counts`] averages).
fn hold_chatter_v(samples: &servolab::simulate::LoopSamples, hold_s: f64) -> f64 {
    let Some(&end) = samples.time_s.last() else {
        return 0.0;
    };
    let first = samples
        .time_s
        .iter()
        .position(|t| *t >= end - hold_s - 1e-9)
        .unwrap_or(0);
    servolab::simulate::chatter(&samples.command_v[first..])
}

/// The rig's hold error and the model's count as alike within this factor ([`hold_words`]).
const HOLD_RATIO: f64 = 1.5;

/// The line a closed design shows: its RMS predicted and on the rig, and what it misses.
fn summary_line(
    r: &RunResult,
    d: &DesignOutcome,
    name: &str,
    missed: &[crate::specs::Miss],
) -> String {
    let p = &d.predicted;
    let lab = d.lab.as_ref().map_or(String::new(), |l| {
        format!(
            ", {} RMS {} counts",
            lab_label(r),
            format::number(l.metrics.rms_error_counts, 4)
        )
    });
    format!(
        "{name}: predicted RMS {} counts{lab}{}{}",
        format::optional(p.rms_error_counts, 4),
        if d.submitted { "; submitted" } else { "" },
        if missed.is_empty() {
            String::new()
        } else {
            format!(
                "; ✗ {}",
                missed
                    .iter()
                    .map(|m| m.what.as_str())
                    .collect::<Vec<_>>()
                    .join("; ")
            )
        }
    )
}

/// Where to write a grid curve's label: from the curve's start (constant-ωn curves, at ζ = 0) or
/// from its middle (constant-ζ spirals), the first point inside the view.
fn label_point(
    points: &[[f64; 2]],
    window: Option<((f64, f64), (f64, f64))>,
    at_start: bool,
) -> Option<(f64, f64)> {
    let inside = |p: &[f64; 2]| {
        window.is_none_or(|((x0, x1), (y0, y1))| {
            let (mx, my) = (0.04 * (x1 - x0), 0.04 * (y1 - y0));
            p[0] > x0 + mx && p[0] < x1 - mx && p[1] > y0 + my && p[1] < y1 - my
        })
    };
    let from = if at_start { 0 } else { points.len() / 2 };
    let pick = |p: &[f64; 2]| (p[0], p[1]);
    points[from..]
        .iter()
        .find(|p| inside(p))
        .or_else(|| points[..from].iter().rev().find(|p| inside(p)))
        .map(pick)
}

/// The ζ/ωn grid, mirrored to the lower half, with every other curve labelled (ωn on the unit
/// disk, ζ near z = 1, so that the labels stay apart).
pub(crate) fn with_grid(mut plot: Plot, grid: &ZPlaneGrid, view: RootLocusView) -> Plot {
    let window = plot.x.range.zip(plot.y.range);
    for curve in grid.damping_curves.iter().chain(&grid.frequency_curves) {
        let x: Vec<f64> = curve
            .points
            .iter()
            .map(|p| p[0])
            .chain(curve.points.iter().rev().map(|p| p[0]))
            .collect();
        let y: Vec<f64> = curve
            .points
            .iter()
            .map(|p| p[1])
            .chain(curve.points.iter().rev().map(|p| -p[1]))
            .collect();
        plot = plot.with_series(
            Series::line("", x, y)
                .as_curve()
                .styled(Style::Faint)
                .colored(5),
        );
    }
    let (curves, name, at_start) = match view {
        RootLocusView::Full => (&grid.frequency_curves, "ωn", true),
        RootLocusView::NearOne => (&grid.damping_curves, "ζ", false),
    };
    {
        for curve in curves.iter().filter(|c| c.value > 0.0).skip(1).step_by(2) {
            if let Some(at) = label_point(&curve.points, window, at_start) {
                plot = plot.with_note(at, &format!("{name}={}", format::number(curve.value, 2)));
            }
        }
    }
    plot
}

/// |L| and |T| in one panel with the crossovers, ∠L in the other with the phase margin.
pub(crate) fn bode_plots(bode: &BodeData, m: &StabilityMargins) -> Vec<Plot> {
    bode_plots_titled(
        bode,
        m,
        ["loop gain L = DG and closed loop T", "phase of L"],
    )
}

/// [`bode_plots`] with the magnitude panel's and the phase panel's titles given (a loop other
/// than Part I's D G says which loop it is).
pub(crate) fn bode_plots_titled(
    bode: &BodeData,
    m: &StabilityMargins,
    [magnitude_title, phase_title]: [&str; 2],
) -> Vec<Plot> {
    let b = &bode.open_loop;
    let cl = &bode.closed_loop;
    let mut mag = Plot::new(Axis::log("ω (rad/s)"), Axis::linear("magnitude (dB)"))
        .titled(magnitude_title)
        .with_series(Series::line("|L|", b.omega_rad_s.clone(), b.magnitude_db.clone()).as_curve())
        .with_series(
            Series::line("|T|", cl.omega_rad_s.clone(), cl.magnitude_db.clone())
                .as_curve()
                .styled(Style::Dashed)
                .colored(2),
        )
        .with_guide(Orientation::Horizontal, 0.0, "0 dB")
        .sized(470, 280);
    let mut phase = Plot::new(Axis::log("ω (rad/s)"), Axis::linear("∠L (°)"))
        .titled(phase_title)
        .without_legend()
        .with_series(
            Series::line("∠L", b.omega_rad_s.clone(), b.phase_deg.clone())
                .as_curve()
                .colored(1),
        )
        .with_guide(Orientation::Horizontal, -180.0, "−180°")
        .sized(470, 280);
    if let Some(pm) = m.phase_margin {
        mag = mag.with_guide(Orientation::Vertical, pm.gain_crossover_rad_s, "ωc");
        phase = phase.with_guide(
            Orientation::Vertical,
            pm.gain_crossover_rad_s,
            &format!("PM {}°", format::number(pm.phase_margin_deg, 3)),
        );
    }
    if let Some(gm) = m.gain_margin
        && gm.phase_crossover_rad_s > 0.0
    {
        mag = mag.with_guide(
            Orientation::Vertical,
            gm.phase_crossover_rad_s,
            &format!("GM {} dB", format::number(gm.gain_margin_db.abs(), 3)),
        );
    }
    vec![mag, phase]
}

fn bode_caption(name: &str, d: &DesignOutcome) -> String {
    let m = &d.predicted.margins;
    let opt = format::optional;
    format!(
        "{name}: Bode diagram of the loop with its margins (|GM| {} dB at {} rad/s, PM {}° at {} rad/s) and the closed loop's magnitude. The phase is unwrapped (continuous over frequency, as MATLAB's bode draws it): with the beam mode in the model it carries on below −360° rather than jumping back by 360°.",
        opt(m.gain_margin.map(|g| g.gain_margin_db.abs()), 3),
        opt(m.gain_margin.map(|g| g.phase_crossover_rad_s), 3),
        opt(m.phase_margin.map(|p| p.phase_margin_deg), 3),
        opt(m.phase_margin.map(|p| p.gain_crossover_rad_s), 3)
    )
}

/// The figures table's rows: figure, predicted, on the rig.
pub(crate) fn figures_rows(
    p: &servolab::design::evaluate::DesignEvaluation,
    lab: Option<&servolab::lab::evaluate::LabEvaluation>,
) -> Vec<Vec<String>> {
    let opt = format::optional;
    let m = p.trajectory_run.metrics;
    vec![
        vec![
            "RMS error (counts)".into(),
            opt(p.rms_error_counts, 4),
            opt(lab.map(|l| l.metrics.rms_error_counts), 4),
        ],
        vec![
            "max |e| (counts)".into(),
            opt(m.map(|m| m.max_abs_error_counts), 4),
            opt(lab.map(|l| l.metrics.max_abs_error_counts), 4),
        ],
        vec![
            "peak |v|, unclipped (V)".into(),
            opt(p.peak_command_v, 4),
            opt(lab.map(|l| l.metrics.peak_command_v), 4),
        ],
        vec![
            "saturated (% of samples)".into(),
            opt(m.map(|m| 100.0 * m.saturated_fraction), 3),
            opt(lab.map(|l| 100.0 * l.metrics.saturated_fraction), 3),
        ],
        vec![
            "chatter (V)".into(),
            opt(p.chatter_v, 4),
            opt(lab.map(|l| l.metrics.chatter_v), 4),
        ],
        vec![
            "|gain margin| (dB)".into(),
            opt(p.margins.gain_margin.map(|g| g.gain_margin_db.abs()), 4),
            "—".into(),
        ],
        vec![
            "phase margin (°)".into(),
            opt(p.margins.phase_margin.map(|g| g.phase_margin_deg), 4),
            "—".into(),
        ],
        vec![
            "closed loop stable".into(),
            if p.margins.closed_loop_stable {
                "yes"
            } else {
                "NO"
            }
            .into(),
            "—".into(),
        ],
        vec![
            "beam hit the bumpers".into(),
            "—".into(),
            lab.map_or("—".into(), |l| {
                if l.travel.exceeded {
                    "YES".into()
                } else {
                    "no".into()
                }
            }),
        ],
    ]
}

/// Which part of the z-plane a root-locus panel shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum RootLocusView {
    /// The unit disk.
    Full,
    /// 0.5 ≤ Re z ≤ 1.1, |Im z| ≤ 0.3: the slow poles.
    NearOne,
}

/// The root locus of `locus` on the labelled ζ/ωn `grid`, with the closed-loop poles of the
/// design; `kind` names the form in the title.
pub(crate) fn root_locus_plot(
    grid: &ZPlaneGrid,
    locus: &RootLocus,
    closed_loop_poles: &[num_complex::Complex64],
    kind: &str,
    view: RootLocusView,
) -> Plot {
    let (x, y, title) = match view {
        RootLocusView::Full => {
            let (x, y) = super::identification::z_axes();
            (x, y, format!("{kind} root locus"))
        }
        RootLocusView::NearOne => (
            Axis::linear("Re z (dimensionless)").with_range(0.5, 1.1),
            Axis::linear("Im z (dimensionless)").with_range(-0.3, 0.3),
            format!("{kind} root locus near z = 1"),
        ),
    };
    let mut plot = Plot::new(x, y).titled(&title).square(310);
    plot = plot.with_series(super::identification::unit_circle());
    plot = with_grid(plot, grid, view);
    let branches = locus.poles.first().map_or(0, |p| p.len());
    for j in 0..branches {
        // Every computed gain: the figure keeps the points that show (`thinned`).
        plot = plot.with_series(
            Series::line(
                "",
                locus.poles.iter().map(|row| row[j].re).collect(),
                locus.poles.iter().map(|row| row[j].im).collect(),
            )
            .as_curve()
            .colored(0),
        );
    }
    let re = |v: &[num_complex::Complex64]| v.iter().map(|z| z.re).collect::<Vec<_>>();
    let im = |v: &[num_complex::Complex64]| v.iter().map(|z| z.im).collect::<Vec<_>>();
    plot.without_legend()
        .with_series(
            Series::line(
                "open-loop poles",
                re(&locus.open_loop_poles),
                im(&locus.open_loop_poles),
            )
            .styled(Style::Points(Marker::Cross))
            .colored(7),
        )
        .with_series(
            Series::line(
                "zeros",
                re(&locus.open_loop_zeros),
                im(&locus.open_loop_zeros),
            )
            .styled(Style::Points(Marker::Circle))
            .colored(7),
        )
        .with_series(
            Series::line(
                "closed-loop poles",
                re(closed_loop_poles),
                im(closed_loop_poles),
            )
            .styled(Style::Points(Marker::Square))
            .colored(1),
        )
}

/// The closed-loop unit-step response (its first 126 samples); `kind` names the form.
pub(crate) fn step_plot(step: &StepAnalysis, kind: &str) -> Plot {
    step_samples_plot(&step.response.time_s, &step.response.output, kind)
}

/// The closed-loop unit-step response `(time_s, output)` (its first 126 samples).
pub(crate) fn step_samples_plot(time_s: &[f64], output: &[f64], kind: &str) -> Plot {
    let n = time_s.len().min(output.len()).min(126);
    Plot::new(Axis::linear("t (s)"), Axis::linear("y/r (dimensionless)"))
        .titled(&format!("{kind} closed-loop step"))
        .without_legend()
        .with_series(Series::line(
            "step response",
            time_s[..n].to_vec(),
            output[..n].to_vec(),
        ))
        .with_guide(Orientation::Horizontal, 1.0, "1")
        .sized(310, 310)
}

/// Tracking, error and command v with the ±`limit` band on the trajectory `(t, r)`: the
/// prediction (colour 0) and the rig's run under its name (colour 1), either of them absent.
pub(crate) fn run_plots(
    (time_s, reference): (&[f64], &[f64]),
    predicted: Option<&LoopSamples>,
    lab: Option<(&str, &LoopSamples)>,
    limit: f64,
    kind: &str,
) -> Vec<Plot> {
    let mut tracking = Plot::new(Axis::linear("t (s)"), Axis::linear("position (counts)"))
        .titled(&format!("{kind} tracking"))
        .with_series(
            Series::line("r", time_s.to_vec(), reference.to_vec())
                .styled(Style::Dashed)
                .colored(7),
        )
        .sized(310, 240);
    let mut error = Plot::new(Axis::linear("t (s)"), Axis::linear("e (counts)"))
        .titled("error")
        .sized(310, 240);
    let mut command = Plot::new(Axis::linear("t (s)"), Axis::linear("u (V)"))
        .titled("command")
        .with_guide(
            Orientation::Horizontal,
            limit,
            &format!("+{} V", format::number(limit, 3)),
        )
        .with_guide(
            Orientation::Horizontal,
            -limit,
            &format!("−{} V", format::number(limit, 3)),
        )
        .sized(310, 240);
    let runs = predicted
        .map(|p| ("predicted", p, 0))
        .into_iter()
        .chain(lab.map(|(name, l)| (name, l, 1)));
    for (name, s, color) in runs {
        tracking = tracking.with_series(
            Series::line(name, s.time_s.clone(), s.output_counts.clone()).colored(color),
        );
        error = error.with_series(
            Series::line(name, s.time_s.clone(), s.error_counts.clone()).colored(color),
        );
        command = command.with_series(
            Series::line(name, s.time_s.clone(), s.command_v.clone())
                .styled(Style::Steps)
                .colored(color),
        );
    }
    vec![tracking, error, command]
}

#[cfg(test)]
mod tests {
    use super::hold_words;

    /// Each reading of the hold error follows its figures: chatter first, then the ratio.
    #[test]
    fn the_hold_sentence_follows_the_ratio_and_the_chatter() {
        assert!(hold_words(0.9, 0.05, 133.0, 12.2).contains("chatters through it (0.9 V"));
        assert!(hold_words(0.01, 0.05, 23.6, 12.4).contains("sticks the beam short"));
        assert!(hold_words(0.01, 0.05, 25.7, 122.0).contains("less than that model predicts"));
        assert!(hold_words(0.01, 0.05, 17.1, 15.0).contains("within a factor of 1.5"));
        // Below half a count the model's figure is the floor: 1 count against 0.4 is alike.
        assert!(hold_words(0.01, 0.05, 0.7, 0.4).contains("within a factor of 1.5"));
    }
}
