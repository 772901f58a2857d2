//! Part II: the state-space designs — the realization, the design choices, each design's gains
//! and estimator, the z-plane poles, tracking, command and estimator-error figures, predicted
//! against rig, and what state feedback and feed-forward buy over Part I, from the numbers.

use servolab::design::specs::SpecLimits;
use servolab::pipeline::RunResult;
use servolab::pipeline::state_space::{
    Coordinates, ENSEMBLE_SATURATION_LIMIT, ENSEMBLE_SEEDS, ENSEMBLE_VARIATION, FEEDFORWARD,
    GainChoice, NBAR, Realization, StateSpaceOutcome, StateSpaceStage,
};
use servolab::statespace::ComplexValue;
use servolab::statespace::estimator::GainForm;
use servolab::statespace::loop_gain::plant_input_loop;

use super::{Figures, lab_label, lab_rig_name};
use crate::error::Result;
use crate::format;
use crate::html::{Block, Section, Table};
use crate::plot::{Axis, Marker, Orientation, Plot, Series, Style};

/// The Part II section.
pub(super) fn section(r: &RunResult, figures: &mut Figures) -> Result<Section> {
    let ss = &r.state_space;
    let mut blocks = Vec::new();
    if let Some(realization) = &ss.realization {
        blocks.extend(realization_blocks(realization));
        let chosen = &r.identification.recommended().label;
        if &realization.model_label != chosen {
            blocks.push(Block::Paragraph(format!(
                "The design model is {}, the model set's model with the beam mode, not the chosen \
                 {}, which has none: state feedback acts on the states it is given, so the mode \
                 must be one of them to be estimated and damped rather than excited.",
                realization.model_label, chosen
            )));
        }
        blocks.push(Block::Paragraph(choices_text(r, ss)));
        blocks.push(Block::Table(design_table(r, ss)));
    }
    for f in &ss.failures {
        blocks.push(Block::Paragraph(format!(
            "No {} design: {}",
            f.design, f.reason
        )));
    }
    if !ss.designs.is_empty() {
        blocks.push(Block::Paragraph(discussion(r, ss)));
        blocks.extend(figure_blocks(r, ss, figures)?);
    }
    Ok(Section::new(
        "state-space",
        "Part II: state-space designs",
        blocks,
    ))
}

fn complex_text(z: &ComplexValue) -> String {
    if z.im == 0.0 {
        format::number(z.re, 5)
    } else {
        format!(
            "{} {} {}j",
            format::number(z.re, 5),
            if z.im < 0.0 { "−" } else { "+" },
            format::number(z.im.abs(), 5)
        )
    }
}

fn list(values: &[f64]) -> String {
    let items: Vec<String> = values.iter().map(|v| format::number(*v, 5)).collect();
    format!("[{}]", items.join(", "))
}

fn realization_blocks(z: &Realization) -> Vec<Block> {
    let coordinates = match z.coordinates {
        Coordinates::PositionVelocity => {
            "physical coordinates, a steady ramp being the state [r, ṙ]"
        }
        Coordinates::PositionVelocityMode => {
            "physical coordinates: a steady ramp is the state [r, ṙ, 0, 0], the last two states span the beam mode's invariant subspace (q₁ its part of the measurement, q₂ its rate)"
        }
        Coordinates::ObserverCanonical => {
            "observer canonical form (the model has no position/velocity/mode coordinates here, so no LQR is made: Bryson's rule weighs position, velocity and the mode, which these states are not)"
        }
    };
    let poles: Vec<String> = z.open_loop_poles.iter().map(complex_text).collect();
    let mode = z.mode.map_or(String::new(), |(w, zeta)| {
        format!(
            " The beam mode in Φ: ωr = {} rad/s ({} Hz), ζ = {}.",
            format::number(w, 4),
            format::number(w / std::f64::consts::TAU, 3),
            format::number(zeta, 2)
        )
    });
    let text = format!(
        "Design model: {} realized in {coordinates}. States: {}. Open-loop poles: {}.{mode} Controllability matrix rank {} of {} (condition {}), observability rank {} (condition {}).",
        z.model_label,
        z.state_names.join(", "),
        poles.join(", "),
        z.controllability.rank,
        z.state_names.len(),
        format::optional(z.controllability.condition_number, 3),
        z.observability.rank,
        format::optional(z.observability.condition_number, 3),
    );
    let rows: Vec<String> = z.phi.iter().map(|row| list(row)).collect();
    let matrices = format!(
        "T   = {} s\nPhi = [{}]\nGam = {}\nH   = {}",
        z.sample_time_s,
        rows.join(";\n       "),
        list(&z.gamma),
        list(&z.h)
    );
    vec![Block::Paragraph(text), Block::Preformatted(matrices)]
}

fn choices_text(r: &RunResult, ss: &StateSpaceStage) -> String {
    let c = &r.config.statespace;
    let mode = ss
        .realization
        .as_ref()
        .and_then(|z| z.mode)
        .map_or(String::new(), |(w, _)| {
            format!(
                ", the beam-mode pair at its identified ωr = {} rad/s with ζ raised to {}",
                format::number(w, 4),
                format::number(c.mode_damping_ratio, 3)
            )
        });
    let (zeta, wn) = (
        c.damping_ratio.unwrap_or(r.target.damping_ratio),
        c.natural_frequency_rad_s
            .unwrap_or(r.target.natural_frequency_rad_s),
    );
    let target = if (zeta, wn) == (r.target.damping_ratio, r.target.natural_frequency_rad_s) {
        "Part I's target"
    } else {
        "the [statespace] target"
    };
    let friction = match ss
        .designs
        .iter()
        .find_map(|d| d.structure.friction_feedforward_v)
    {
        Some(f) => format!(
            "friction feed-forward F·sign(ṙ) at the identified Coulomb level F = {} V",
            format::number(f, 3)
        ),
        None => "no friction feed-forward (the model has no friction term)".into(),
    };
    let lqr = ss.designs.iter().find_map(|d| match &d.structure.gain {
        GainChoice::Lqr {
            state_max,
            command_max_v,
        } => Some(format!(
            " LQR: Bryson's rule, Q = diag(1/xᵢ,max²) with xmax = {} and R = 1/{}² (u_max = the limit in V).",
            list(state_max),
            format::number(*command_max_v, 3)
        )),
        GainChoice::PolePlacement { .. } => None,
    });
    format!(
        "Pole placement uses {target}: the dominant pair at ζ = {}, ωn = {} rad/s (z = e^(sT)){mode}; integral action adds a real pole at s = −{}ωn with conditional integration as anti-windup. The reference enters as N̄ r (the counterpart of Part I's error-driven loop) or as trajectory feed-forward u = u_ff − K(x̂ − x_r), x_r = Nx r + Nv ṙ, with {friction}.{} Every design uses the current estimator with the steady-state Kalman gain (an input disturbance of {} V standard deviation through Γ, the {}-count encoder step as measurement noise of variance step²/12), fed the applied command; its gain L is the current-form Lc, MATLAB dlqe's M (python-control's L is Φ·M).",
        format::number(zeta, 3),
        format::number(wn, 4),
        format::number(c.integrator_pole_factor, 3),
        lqr.unwrap_or_default(),
        format::number(c.kalman_input_noise_v, 3),
        format::number(c.kalman_quantization_counts, 3),
    )
}

fn poles_text(poles: &[ComplexValue]) -> String {
    poles
        .iter()
        .filter(|z| z.im >= 0.0)
        .map(complex_text)
        .collect::<Vec<_>>()
        .join(", ")
}

fn design_table(r: &RunResult, ss: &StateSpaceStage) -> Table {
    let lab = lab_label(r);
    let opt = format::optional;
    let rows = ss
        .designs
        .iter()
        .map(|d| {
            let form = match d.structure.estimator_gain_form {
                Some(GainForm::Current) => "Lc",
                Some(GainForm::Prediction) => "Lp",
                Some(GainForm::Reduced) => "Lr",
                None => "L",
            };
            let lab_metrics = d.lab.as_ref().map(|l| l.metrics);
            vec![
                d.name.clone(),
                d.file_name.clone(),
                format!(
                    "K = {}{}, N̄ = {}",
                    list(&d.gain),
                    d.integral_gain.map_or(String::new(), |ki| format!(
                        ", Ki = {}",
                        format::number(ki, 5)
                    )),
                    format::number(d.nbar, 5)
                ),
                format!("{form} = {}", list(&d.estimator_gain)),
                poles_text(&d.closed_loop_poles),
                poles_text(&d.estimator_poles),
                margins_cell(d),
                format::number(d.predicted.metrics.rms_error_counts, 4),
                opt(lab_metrics.map(|m| m.rms_error_counts), 4),
                opt(lab_metrics.map(|m| m.peak_command_v), 3),
                opt(lab_metrics.map(|m| 100.0 * m.saturated_fraction), 3),
                d.ensemble.as_ref().map_or("—".into(), |e| {
                    let worst = e.saturated_fraction.iter().copied().fold(0.0, f64::max);
                    format!(
                        "median {} counts, worst clipping {} %",
                        format::number(e.median_rms_error_counts, 4),
                        format::number(100.0 * worst, 3)
                    )
                }),
            ]
        })
        .collect();
    Table {
        header: [
            "design",
            "file",
            "gains",
            "estimator gain",
            "closed-loop poles (z, upper half)",
            "estimator poles (z, upper half)",
            "|GM| / PM / Ms at the plant input",
            "predicted RMS (counts)",
            &format!("{lab} RMS (counts)"),
            &format!("{lab} peak |v| (V)"),
            &format!("{lab} saturated (%)"),
            &format!(
                "varied rigs (±{} %, seeds 1–{})",
                format::number(100.0 * ENSEMBLE_VARIATION, 3),
                ENSEMBLE_SEEDS
            ),
        ]
        .iter()
        .map(|h| h.to_string())
        .collect(),
        rows,
        caption: format!(
            "Part II designs; every one is written as controllers/<file> (the comment line names its structure). The best design is the lowest lab RMS among those that stay within the limit and clip at most {} % of the samples on every varied rig.",
            format::number(100.0 * ENSEMBLE_SATURATION_LIMIT, 3)
        ),
    }
}

/// |GM| dB / PM ° / Ms of the loop broken at the plant input.
fn margins_cell(d: &StateSpaceOutcome) -> String {
    d.plant_input_loop.as_ref().map_or("—".into(), |l| {
        format!(
            "{} dB / {}° / {}",
            format::optional(l.gain_margin_db.map(f64::abs), 3),
            format::optional(l.phase_margin_deg, 3),
            format::number(l.sensitivity_peak, 3)
        )
    })
}

/// The best design's loop at the plant input against the lab's margins, and what the same
/// state feedback would have with the state measured (no estimator in the loop).
fn margins_text(r: &RunResult, best: &StateSpaceOutcome) -> Option<String> {
    let at_input = best.plant_input_loop.as_ref()?;
    let limits = SpecLimits::from_constraints(&r.config.design.constraints);
    let gm = at_input.gain_margin_db.map(f64::abs);
    let mut missed = Vec::new();
    if gm.is_some_and(|g| g < limits.min_gain_margin_db) {
        missed.push(format!(
            "|GM| ≥ {} dB",
            format::number(limits.min_gain_margin_db, 3)
        ));
    }
    if at_input
        .phase_margin_deg
        .is_some_and(|p| p < limits.min_phase_margin_deg)
    {
        missed.push(format!(
            "PM ≥ {}°",
            format::number(limits.min_phase_margin_deg, 3)
        ));
    }
    if at_input.sensitivity_peak > limits.max_sensitivity_peak {
        missed.push(format!(
            "Ms ≤ {}",
            format::number(limits.max_sensitivity_peak, 3)
        ));
    }
    let mut text = format!(
        " Cut where the command enters the plant, its loop has |GM| {} dB, PM {}° and Ms {}",
        format::optional(gm, 3),
        format::optional(at_input.phase_margin_deg, 3),
        format::number(at_input.sensitivity_peak, 3)
    );
    if missed.is_empty() {
        text.push_str(", within the lab's margins.");
        return Some(text);
    }
    text.push_str(&format!(": short of the lab's {}.", missed.join(", ")));
    let mut measured = best.design.clone();
    let Some(estimator) = measured.estimator.take() else {
        return Some(text);
    };
    let Ok(full) = plant_input_loop(&measured) else {
        return Some(text);
    };
    let full_gm = full.gain_margin_db.map(f64::abs);
    let figures = format!(
        "|GM| {} dB, PM {}° and Ms {}",
        format::optional(full_gm, 3),
        format::optional(full.phase_margin_deg, 3),
        format::number(full.sensitivity_peak, 3)
    );
    let close = |a: Option<f64>, b: Option<f64>, tol: f64| match (a, b) {
        (Some(a), Some(b)) => (a - b).abs() <= tol,
        (None, None) => true,
        _ => false,
    };
    let same = close(gm, full_gm, MARGIN_DB_SAME)
        && close(
            at_input.phase_margin_deg,
            full.phase_margin_deg,
            MARGIN_DEG_SAME,
        )
        && (at_input.sensitivity_peak - full.sensitivity_peak).abs()
            <= MS_SAME * full.sensitivity_peak;
    text.push_str(&if same {
        let why = if estimator.kalman.is_some() {
            " (its Kalman gain is made for a disturbance that enters with the command, through Γ, which is the recipe for that recovery)"
        } else {
            ""
        };
        format!(
            " With the state measured instead of estimated the same gains have the same margins ({figures}): the estimator recovers the full-state loop at the plant input{why}, so the shortfall is the state feedback's own."
        )
    } else {
        format!(
            " With the state measured instead of estimated the same gains would have {figures}: the difference is the estimator's dynamics in the loop."
        )
    });
    Some(text)
}

/// Margins this close count as the same in [`margins_text`]: 0.1 dB, 0.5°, 1 % of Ms.
const MARGIN_DB_SAME: f64 = 0.1;
const MARGIN_DEG_SAME: f64 = 0.5;
const MS_SAME: f64 = 0.01;

/// The best submitted Part I design on the rig (or predicted without a rig): its form and RMS.
/// Only submitted designs compete: a placed design that misses its constraints is not the
/// comparison a student would make.
fn best_part_one(r: &RunResult) -> Option<(String, f64)> {
    r.designs
        .iter()
        .filter(|d| d.submitted)
        .filter_map(|d| {
            let rms = match &d.lab {
                Some(l) => Some(l.metrics.rms_error_counts),
                None => d.predicted.rms_error_counts,
            }?;
            Some((format!("{} ({})", d.kind, d.method.name()), rms))
        })
        .min_by(|a, b| a.1.total_cmp(&b.1))
}

fn figure_of(d: &StateSpaceOutcome) -> f64 {
    d.lab
        .as_ref()
        .map_or(d.predicted.metrics.rms_error_counts, |l| {
            l.metrics.rms_error_counts
        })
}

/// What the trajectory feed-forward does against N̄ at the same poles, read from both figures:
/// why it helps when it does; when it does not, whether it already fails on the design model.
fn feedforward_words(nbar: &StateSpaceOutcome, ff: &StateSpaceOutcome, which: &str) -> String {
    let (with_nbar, with_ff) = (figure_of(nbar), figure_of(ff));
    let head = format!(
        "At the same poles, state feedback with N̄ gives {} counts RMS ({which}); ",
        format::number(with_nbar, 4)
    );
    if with_ff < with_nbar {
        return format!(
            "{head}the trajectory feed-forward brings it to {} counts: the loop no longer waits for an error to move, so the poles only have to correct what the model does not predict. ",
            format::number(with_ff, 4)
        );
    }
    let (nbar_model, ff_model) = (
        nbar.predicted.metrics.rms_error_counts,
        ff.predicted.metrics.rms_error_counts,
    );
    let where_it_fails = if ff_model >= nbar_model {
        format!(
            "it is worse on the design model too ({} against {} counts predicted), so the feed-forward as designed, not the rig, is at fault",
            format::number(ff_model, 4),
            format::number(nbar_model, 4)
        )
    } else {
        format!(
            "on the design model it is better ({} against {} counts predicted), so the rig departs from the model the feed-forward is computed from",
            format::number(ff_model, 4),
            format::number(nbar_model, 4)
        )
    };
    format!(
        "{head}the trajectory feed-forward does not help here: {} counts; {where_it_fails}. ",
        format::number(with_ff, 4)
    )
}

fn discussion(r: &RunResult, ss: &StateSpaceStage) -> String {
    let which = if r.lab_rig.is_some() {
        lab_label(r)
    } else {
        "predicted"
    };
    let mut text = String::new();
    let by_name = |name: &str| ss.designs.iter().find(|d| d.name == name);
    if let (Some(nbar), Some(ff)) = (by_name(NBAR), by_name(FEEDFORWARD)) {
        text.push_str(&feedforward_words(nbar, ff, which));
    }
    if let Some((form, rms)) = best_part_one(r) {
        text.push_str(&format!(
            "Part I's best submitted design, {form}, gives {} counts. ",
            format::number(rms, 4)
        ));
    }
    if let Some(best) = ss.best().map(|i| &ss.designs[i]) {
        let peak = best
            .lab
            .as_ref()
            .map_or(best.predicted.metrics.peak_command_v, |l| {
                l.metrics.peak_command_v
            });
        text.push_str(&format!(
            "The best Part II design is {} ({}): {} counts RMS ({which}, predicted {}) with a peak command of {} V.",
            best.name,
            best.file_name,
            format::number(figure_of(best), 4),
            format::number(best.predicted.metrics.rms_error_counts, 4),
            format::number(peak, 3)
        ));
        text.push_str(&margins_text(r, best).unwrap_or_default());
    }
    if let Some(e) = ss.best().and_then(|i| ss.designs[i].ensemble.as_ref()) {
        let worst = e.rms_error_counts.iter().copied().fold(0.0, f64::max);
        let saturated = e.saturated_fraction.iter().copied().fold(0.0, f64::max);
        text.push_str(&format!(
            " On {} rigs varied by up to ±{} % (seeds {}–{}) it gives a median of {} counts (worst {}), saturating at most {} % of the samples.",
            e.seeds.len(),
            format::number(100.0 * e.variation_fraction, 3),
            e.seeds.first().copied().unwrap_or(0),
            e.seeds.last().copied().unwrap_or(0),
            format::number(e.median_rms_error_counts, 4),
            format::number(worst, 4),
            format::number(100.0 * saturated, 3)
        ));
    }
    text
}

fn z_plane(d: &StateSpaceOutcome) -> Plot {
    let (x, y) = super::identification::z_axes();
    let re = |v: &[ComplexValue]| v.iter().map(|z| z.re).collect::<Vec<_>>();
    let im = |v: &[ComplexValue]| v.iter().map(|z| z.im).collect::<Vec<_>>();
    Plot::new(x, y)
        .titled(&d.name)
        .square(300)
        .with_series(super::identification::unit_circle())
        .with_series(
            Series::line(
                "closed-loop poles",
                re(&d.closed_loop_poles),
                im(&d.closed_loop_poles),
            )
            .styled(Style::Points(Marker::Cross))
            .colored(0),
        )
        .with_series(
            Series::line(
                "estimator poles",
                re(&d.estimator_poles),
                im(&d.estimator_poles),
            )
            .styled(Style::Points(Marker::Circle))
            .colored(1),
        )
}

/// One panel with a series per design, from `pick` (time, values) of each design.
fn per_design(
    ss: &StateSpaceStage,
    title: &str,
    y_label: &str,
    style: Style,
    pick: impl Fn(&StateSpaceOutcome) -> Option<(Vec<f64>, Vec<f64>)>,
) -> Plot {
    let mut plot = Plot::new(Axis::linear("t (s)"), Axis::linear(y_label))
        .titled(title)
        .sized(470, 320);
    for (i, d) in ss.designs.iter().enumerate() {
        if let Some((t, v)) = pick(d) {
            plot = plot.with_series(Series::line(&d.name, t, v).styled(style).colored(i));
        }
    }
    plot
}

fn figure_blocks(r: &RunResult, ss: &StateSpaceStage, figures: &mut Figures) -> Result<Vec<Block>> {
    let lab = lab_label(r);
    let on_rig = r.lab_rig.is_some();
    let source = if on_rig { lab } else { "predicted" };
    let poles: Vec<Plot> = ss.designs.iter().map(z_plane).collect();
    let limit = r.config.design.command_limit_v;
    let [tracking, command] = tracking_and_command(r, ss, source);
    let mut blocks = vec![
        figures.plot(
            "state-space poles",
            3,
            &poles,
            "Part II: the closed-loop poles of the state feedback (×, the integrator's included) and the estimator-error poles (○) of each design on the z-plane.",
        )?,
        figures.plot(
            "state-space tracking and command",
            2,
            &[tracking, command],
            &format!("Part II: the tracking error and the applied command of each design ({source}), with the ±{} V limit.", format::number(limit, 3)),
        )?,
    ];
    let estimator = estimator_panels(r, ss, on_rig);
    blocks.push(figures.plot(
        "state-space estimator error",
        2,
        &estimator,
        &format!(
            "Part II: the estimator's position error on the design model when x̂(0) is {} counts off (it decays at the estimator poles while the loop tracks){}.",
            format::number(servolab::pipeline::state_space::ESTIMATOR_START_ERROR_COUNTS, 3),
            if on_rig { format!(", and what the estimate misses of the measurement on the {}", lab_rig_name(r)) } else { String::new() }
        ),
    )?);
    if on_rig {
        blocks.push(figures.plot(
            "state-space predicted against lab",
            1,
            &[predicted_against_rig(r, ss)],
            &format!("Predicted against {lab} RMS of every Part I design (○) and Part II design (×); on the dashed line the prediction is exact."),
        )?);
    }
    Ok(blocks)
}

/// The tracking error and the applied command of every design (on the rig when it ran), with
/// the ±limit guides.
fn tracking_and_command(r: &RunResult, ss: &StateSpaceStage, source: &str) -> [Plot; 2] {
    let signals = |d: &StateSpaceOutcome| match &d.lab {
        Some(l) => l.samples.clone(),
        None => d.predicted.samples.clone(),
    };
    let tracking = per_design(
        ss,
        &format!("tracking error ({source})"),
        "e (counts)",
        Style::Line,
        |d| {
            let s = signals(d);
            Some((s.time_s, s.error_counts))
        },
    );
    let limit = r.config.design.command_limit_v;
    let command = per_design(
        ss,
        &format!("command ({source})"),
        "u (V)",
        Style::Steps,
        |d| {
            let s = signals(d);
            Some((s.time_s, s.command_v))
        },
    )
    .with_guide(
        Orientation::Horizontal,
        limit,
        &format!("+{} V", format::number(limit, 3)),
    )
    .with_guide(
        Orientation::Horizontal,
        -limit,
        &format!("−{} V", format::number(limit, 3)),
    );
    [tracking, command]
}

/// The estimator's error from a wrong start on the model, and what the estimate misses of the
/// measurement on the rig when it ran.
fn estimator_panels(r: &RunResult, ss: &StateSpaceStage, on_rig: bool) -> Vec<Plot> {
    let lab = lab_label(r);
    let t = r.trajectory.time_s.clone();
    let start = per_design(
        ss,
        "position estimate error from a wrong start (model)",
        "x₁ − x̂₁ (counts)",
        Style::Line,
        |d| {
            let e: Vec<f64> = d.estimator_start_error.iter().map(|row| row[0]).collect();
            (!e.is_empty()).then(|| (t[..e.len()].to_vec(), e))
        },
    );
    let mut estimator = vec![start];
    if on_rig {
        estimator.push(per_design(
            ss,
            &format!("output estimate error ({lab})"),
            "y − Hx̂ (counts)",
            Style::Line,
            |d| {
                d.lab.as_ref().map(|l| {
                    (
                        l.samples.time_s.clone(),
                        l.output_estimate_error_counts.clone(),
                    )
                })
            },
        ));
    }
    estimator
}

fn predicted_against_rig(r: &RunResult, ss: &StateSpaceStage) -> Plot {
    let lab = lab_label(r);
    let part_one: Vec<(f64, f64)> = r
        .designs
        .iter()
        .filter_map(|d| {
            Some((
                d.predicted.rms_error_counts?,
                d.lab.as_ref()?.metrics.rms_error_counts,
            ))
        })
        .collect();
    let part_two: Vec<(f64, f64)> = ss
        .designs
        .iter()
        .filter_map(|d| {
            Some((
                d.predicted.metrics.rms_error_counts,
                d.lab.as_ref()?.metrics.rms_error_counts,
            ))
        })
        .collect();
    let top = part_one
        .iter()
        .chain(&part_two)
        .map(|p| p.0.max(p.1))
        .fold(1.0, f64::max);
    let split = |v: &[(f64, f64)]| v.iter().copied().unzip::<f64, f64, Vec<f64>, Vec<f64>>();
    let (x1, y1) = split(&part_one);
    let (x2, y2) = split(&part_two);
    Plot::new(
        Axis::log("predicted RMS (counts)").with_range(1.0, 2.0 * top),
        Axis::log(&format!("{lab} RMS (counts)")).with_range(1.0, 2.0 * top),
    )
    .titled("predicted against measured")
    .square(360)
    .with_series(
        Series::line("equal", vec![1.0, 2.0 * top], vec![1.0, 2.0 * top])
            .styled(Style::Dashed)
            .colored(7),
    )
    .with_series(
        Series::line("Part I", x1, y1)
            .styled(Style::Points(Marker::Circle))
            .colored(0),
    )
    .with_series(
        Series::line("Part II", x2, y2)
            .styled(Style::Points(Marker::Cross))
            .colored(1),
    )
}
