//! The identification sections: the data (the brief's Figure 3), order selection, validation of
//! the chosen model and the model itself.

use servolab::design::tune::Robustness;
use servolab::identify::structure::{Method, Variant};
use servolab::identify::validate::{ExperimentValidation, ModelTraces, ResidualAnalysis, Role};
use servolab::identify::{Identification, IdentifiedModel, MeasuredTraces};
use servolab::pipeline::RunResult;

use super::Figures;
use crate::error::Result;
use crate::format;
use crate::html::{Block, Section, Table};
use crate::plot::{Axis, Marker, Orientation, Plot, Series, Style};

/// A percentage with four significant digits.
fn percent(v: Option<f64>) -> String {
    format::optional(v, 4)
}

fn experiment_plots(e: &servolab::data::Experiment) -> [Plot; 2] {
    let t = e.time_s().to_vec();
    [
        Plot::new(Axis::linear("t (s)"), Axis::linear("u (V)"))
            .titled(&format!("{} input", e.name()))
            .with_series(Series::line("u", t.clone(), e.input_v().to_vec()).styled(Style::Steps))
            .sized(470, 230),
        Plot::new(Axis::linear("t (s)"), Axis::linear("y (counts)"))
            .titled(&format!("{} output", e.name()))
            .with_series(Series::line("y", t, e.output_counts().to_vec()).colored(1))
            .sized(470, 230),
    ]
}

/// The experiments as recorded.
pub(super) fn data_section(r: &RunResult, figures: &mut Figures) -> Result<Section> {
    let mut blocks = vec![Block::Paragraph(format!(
        "The experiments as recorded: input u in volts, output y in encoder counts, T = {} s, {} samples each.",
        format::number(r.data.sample_time_s(), 4),
        r.data.experiments().first().map_or(0, |e| e.time_s().len())
    ))];
    for e in r.data.experiments() {
        blocks.push(figures.plot(
            &format!("{} experiment", e.name()),
            2,
            &experiment_plots(e),
            &format!("Experiment '{}': input and measured position.", e.name()),
        )?);
    }
    Ok(Section::new("data", "Identification data", blocks))
}

/// A table row's model label, `oe2io ←` for the chosen one.
fn row_label(t: &servolab::identify::TableRow) -> String {
    format!("{}{}", t.label, if t.recommended { " ←" } else { "" })
}

/// The order table: every model's criteria and fits.
fn order_table(id: &Identification) -> Table {
    let header = [
        "model",
        "n",
        "loss",
        "FPE",
        "AIC",
        "cond",
        "prediction fit %",
        "simulation fit %",
        "validation fit %",
        "velocity fit %",
        "step velocity error %",
        "pole near z = 1",
        "sensible",
    ];
    let rows = id
        .table
        .iter()
        .map(|t| {
            vec![
                row_label(t),
                t.order.to_string(),
                format::number(t.loss, 4),
                format::number(t.fpe, 4),
                format::optional(t.aic, 4),
                format::number(t.condition_number, 3),
                percent(t.estimation_prediction_fit_pct),
                percent(t.estimation_simulation_fit_pct),
                percent(t.validation_simulation_fit_pct),
                percent(t.validation_velocity_fit_pct),
                percent(t.step_final_velocity_error_pct),
                format::optional(t.integrator_pole_z, 6),
                if t.sensible { "yes" } else { "no" }.into(),
            ]
        })
        .collect();
    Table {
        header: header.iter().map(|h| h.to_string()).collect(),
        rows,
        caption: "Every model (← the chosen one): loss and FPE on the estimation data (counts²), fits in % as MATLAB's compare (NRMSE); the velocity fit of the differentiated comparison on the validation data is the score.".into(),
    }
}

/// Per model, in words: why it is or is not physically sensible and what its residual tests
/// mean (both sentences computed by the core, [`servolab::identify::TableRow`]).
fn words_table(id: &Identification) -> Table {
    let header = ["model", "physically sensible", "residuals in words"];
    let rows = id
        .table
        .iter()
        .map(|t| {
            vec![
                row_label(t),
                t.sensible_in_words.clone(),
                t.residuals_in_words.clone(),
            ]
        })
        .collect();
    Table {
        header: header.iter().map(|h| h.to_string()).collect(),
        rows,
        caption: "Every model (← the chosen one): the physical checks (integrator at z = 1, stable other poles, no real zero above 1 unless the data insist, velocity gain consistent with the step) and the residual tests on the validation data (whiteness, independence of the input, 99 % per lag), in words.".into(),
    }
}

/// The rule's score against the order, one line per structure.
fn fit_by_order_plot(id: &Identification) -> Plot {
    // Fits far below zero (models that drift) would squash the interesting range.
    let lowest = id
        .table
        .iter()
        .filter_map(|t| t.validation_velocity_fit_pct)
        .fold(f64::INFINITY, f64::min);
    let fit_axis = Axis::linear("validation velocity fit (%)");
    let fit_axis = if lowest < -50.0 {
        fit_axis.with_range(-50.0, 100.0)
    } else {
        fit_axis
    };
    let mut plot = Plot::new(Axis::linear("model order n (dimensionless)"), fit_axis)
        .titled("Cross-validated fit by order")
        .sized(560, 380);
    for (i, (variant, method, label)) in [
        (Variant::Free, Method::Arx, "ARX, free"),
        (
            Variant::IntegratorImposed,
            Method::Arx,
            "ARX, z = 1 imposed",
        ),
        (Variant::Free, Method::OutputError, "OE, free"),
        (
            Variant::IntegratorImposed,
            Method::OutputError,
            "OE, z = 1 imposed",
        ),
    ]
    .into_iter()
    .enumerate()
    {
        let rows: Vec<_> = id
            .table
            .iter()
            .filter(|t| t.variant == variant && t.method == method)
            .collect();
        let x = rows.iter().map(|t| t.order as f64).collect();
        let y = rows
            .iter()
            .map(|t| t.validation_velocity_fit_pct.unwrap_or(f64::NAN))
            .collect();
        plot = plot.with_series(Series::line(label, x, y).styled(if i % 2 == 0 {
            Style::Line
        } else {
            Style::Dashed
        }));
    }
    plot
}

pub(super) fn selection_section(r: &RunResult, figures: &mut Figures) -> Result<Section> {
    let id = &r.identification;
    let mut blocks = vec![
        Block::Paragraph(format!(
            "Estimation on {}; validation on {}. Rule: {} (tolerance {} points). {}",
            id.estimation,
            id.validation_experiments.join(", "),
            id.rule,
            format::number(id.tolerance_pct, 3),
            id.recommendation.explanation
        )),
        // The identification in words, computed by servolab::identify::explain.
        Block::Paragraph(id.explanation.join(" ")),
        Block::Table(order_table(id)),
        Block::Table(words_table(id)),
    ];
    let plot = fit_by_order_plot(id);
    let chosen = id.recommended();
    let outside: Vec<String> = chosen
        .zeros_z
        .iter()
        .chain(&chosen.poles_z)
        .filter(|z| z.re.abs() > 1.25 || z.im.abs() > 1.25)
        .map(|z| servolab::identify::select::format_complex(*z))
        .collect();
    let off = if outside.is_empty() {
        String::new()
    } else {
        format!(" Outside the view: {}.", outside.join(", "))
    };
    blocks.push(figures.plot(
        "model order",
        2,
        &[plot, pole_zero_map(chosen)],
        &format!(
            "Left: the rule's score of every model against its order (higher is better; the axis stops at −50 %). Right: poles (×) and zeros (○) of {}, with the unit circle.{off}",
            id.recommendation.label
        ),
    )?);
    Ok(Section::new("selection", "Model order selection", blocks))
}

pub(crate) fn unit_circle() -> Series {
    let (x, y): (Vec<f64>, Vec<f64>) = (0..=240)
        .map(|i| {
            let t = i as f64 / 240.0 * std::f64::consts::TAU;
            (t.cos(), t.sin())
        })
        .unzip();
    Series::line("unit circle", x, y)
        .as_curve()
        .styled(Style::Faint)
        .colored(6)
}

/// The axes of a full z-plane view: the unit disk and a margin.
pub(crate) fn z_axes() -> (Axis, Axis) {
    (
        Axis::linear("Re z (dimensionless)").with_range(-1.25, 1.25),
        Axis::linear("Im z (dimensionless)").with_range(-1.25, 1.25),
    )
}

fn pole_zero_map(m: &IdentifiedModel) -> Plot {
    let re = |v: &[num_complex::Complex64]| v.iter().map(|z| z.re).collect::<Vec<_>>();
    let im = |v: &[num_complex::Complex64]| v.iter().map(|z| z.im).collect::<Vec<_>>();
    let (x, y) = z_axes();
    Plot::new(x, y)
        .titled(&format!("{} pole-zero map", m.label))
        .with_series(unit_circle())
        .with_series(
            Series::line("poles", re(&m.poles_z), im(&m.poles_z))
                .styled(Style::Points(Marker::Cross))
                .colored(1),
        )
        .with_series(
            Series::line("zeros", re(&m.zeros_z), im(&m.zeros_z))
                .styled(Style::Points(Marker::Circle))
                .colored(0),
        )
        .square(380)
}

/// The chosen model against every experiment, with the residual tests.
pub(super) fn validation_section(r: &RunResult, figures: &mut Figures) -> Result<Section> {
    let id = &r.identification;
    let m = id.recommended();
    let mut blocks = vec![Block::Paragraph(format!(
        "{} against every experiment: the free-run simulation (the brief's drift problem), the differentiated comparison (model velocity against the differentiated output, free of the integrator's drift), the 1.5 V step, and the residual tests of MATLAB's resid with 99 % bounds.",
        m.label
    ))];
    for v in &m.validation {
        let Some(measured) = id.measured.iter().find(|x| x.experiment == v.experiment) else {
            continue;
        };
        let Some(traces) = &v.traces else { continue };
        let [position, velocity] = trace_plots(&m.label, v, measured, traces);
        let caption = format!(
            "Experiment '{}' ({} data): simulation fit {} %, velocity fit {} %{}",
            v.experiment,
            match v.role {
                Role::Estimation => "estimation",
                Role::Validation => "validation",
            },
            format::optional(v.simulation_fit_pct, 4),
            format::optional(v.velocity_fit_pct, 4),
            v.step.as_ref().map_or(String::new(), |s| format!(
                "; {} V step: final velocity {} counts/s measured, {} counts/s by the model",
                format::number(s.amplitude_v, 3),
                format::number(s.measured_final_velocity_counts_per_s, 4),
                format::number(s.model_final_velocity_counts_per_s, 4)
            ))
        );
        let mut panels = vec![position, velocity];
        let mut caption = caption;
        if let Some(res) = &v.residuals {
            panels.extend(residual_plots(&v.experiment, res));
            caption.push_str(&format!(
                "; residuals white: {} ({} lags outside the 99 % bounds), independent of the input: {} ({} lags outside)",
                if res.white { "yes" } else { "no" },
                res.autocorrelation_outside,
                if res.independent { "yes" } else { "no" },
                res.cross_correlation_outside
            ));
        }
        caption.push('.');
        blocks.push(figures.plot(
            &format!("validation {}", v.experiment),
            2,
            &panels,
            &caption,
        )?);
    }
    Ok(Section::new(
        "validation",
        "Validation of the chosen model",
        blocks,
    ))
}

/// The residual tests of one experiment: autocorrelation and cross-correlation with the input,
/// each with its 99 % bounds.
fn residual_plots(experiment: &str, res: &ResidualAnalysis) -> [Plot; 2] {
    let lags: Vec<f64> = (0..res.autocorrelation.len()).map(|k| k as f64).collect();
    let auto = Plot::new(
        Axis::linear("lag (samples)"),
        Axis::linear("autocorrelation (dimensionless)"),
    )
    .titled(&format!("{}: whiteness", experiment))
    .with_series(
        Series::line("r_ee", lags, res.autocorrelation.clone()).styled(Style::Points(Marker::Dot)),
    )
    .with_guide(Orientation::Horizontal, res.autocorrelation_bound, "+99 %")
    .with_guide(Orientation::Horizontal, -res.autocorrelation_bound, "−99 %")
    .sized(470, 230);
    let cross = Plot::new(
        Axis::linear("lag (samples)"),
        Axis::linear("correlation with u (dimensionless)"),
    )
    .titled(&format!("{}: independence of the input", experiment))
    .with_series(
        Series::line(
            "r_eu",
            res.cross_correlation_lags
                .iter()
                .map(|&k| k as f64)
                .collect(),
            res.cross_correlation.clone(),
        )
        .styled(Style::Points(Marker::Dot))
        .colored(2),
    )
    .with_guide(
        Orientation::Horizontal,
        res.cross_correlation_bound,
        "+99 %",
    )
    .with_guide(
        Orientation::Horizontal,
        -res.cross_correlation_bound,
        "−99 %",
    )
    .sized(470, 230);
    [auto, cross]
}

/// The free-run simulation and the differentiated comparison against one experiment.
fn trace_plots(
    label: &str,
    v: &ExperimentValidation,
    measured: &MeasuredTraces,
    traces: &ModelTraces,
) -> [Plot; 2] {
    let n = traces.simulated_counts.len().min(measured.time_s.len());
    let t = measured.time_s[v.first_sample..v.first_sample + n].to_vec();
    let position = Plot::new(Axis::linear("t (s)"), Axis::linear("y (counts)"))
        .titled(&format!("{}: position, simulated", v.experiment))
        .with_series(
            Series::line(
                "measured",
                t.clone(),
                measured.output_counts[v.first_sample..v.first_sample + n].to_vec(),
            )
            .colored(7),
        )
        .with_series(
            Series::line(
                &format!("{} simulated", label),
                t,
                traces.simulated_counts[..n].to_vec(),
            )
            .styled(Style::Dashed)
            .colored(1),
        )
        .sized(470, 230);
    let nv = traces.velocity_counts_per_s.len().min(
        measured
            .velocity_time_s
            .len()
            .saturating_sub(v.first_sample),
    );
    let tv = measured.velocity_time_s[v.first_sample..v.first_sample + nv].to_vec();
    let velocity = Plot::new(Axis::linear("t (s)"), Axis::linear("velocity (counts/s)"))
        .titled(&format!("{}: differentiated comparison", v.experiment))
        .with_series(
            Series::line(
                "measured Δy/T",
                tv.clone(),
                measured.velocity_counts_per_s[v.first_sample..v.first_sample + nv].to_vec(),
            )
            .colored(7),
        )
        .with_series(
            Series::line(
                &format!("{} velocity", label),
                tv,
                traces.velocity_counts_per_s[..nv].to_vec(),
            )
            .styled(Style::Dashed)
            .colored(1),
        )
        .sized(470, 230);
    [position, velocity]
}

/// The chosen model: G(z), poles and zeros, its physical reading, the tuners' model set.
pub(super) fn model_section(r: &RunResult) -> Section {
    let m = r.identification.recommended();
    let reading = &m.reading;
    let mut lines = vec![
        format!("G(z) = {}", m.fit.plant),
        format!(
            "poles  {}",
            m.poles_z
                .iter()
                .map(|z| servolab::identify::select::format_complex(*z))
                .collect::<Vec<_>>()
                .join(", ")
        ),
        format!(
            "zeros  {}",
            m.zeros_z
                .iter()
                .map(|z| servolab::identify::select::format_complex(*z))
                .collect::<Vec<_>>()
                .join(", ")
        ),
    ];
    if let Some(k) = reading.velocity_gain_counts_per_s_per_v {
        lines.push(format!(
            "reading  K/(s(τs+1)) with K = {} counts/s/V, τ = {} s",
            format::number(k, 5),
            format::optional(reading.time_constant_s, 4)
        ));
    }
    for mode in &reading.modes {
        lines.push(format!(
            "mode  {} Hz ({} rad/s), ζ = {}",
            format::number(mode.natural_frequency_hz, 4),
            format::number(mode.natural_frequency_rad_s, 4),
            format::number(mode.damping_ratio, 3)
        ));
    }
    let mut blocks = vec![
        Block::Paragraph(r.model.description.clone()),
        Block::Preformatted(lines.join("\n")),
    ];
    if !m.warnings.is_empty() {
        blocks.push(Block::Paragraph(format!(
            "Warnings: {}.",
            m.warnings
                .iter()
                .map(|w| w.to_string())
                .collect::<Vec<_>>()
                .join("; ")
        )));
    }
    blocks.push(Block::Table(Table {
        header: vec!["model".into(), "G(z)".into()],
        rows: r.model_set.iter().map(|n| vec![n.label.clone(), n.plant.to_string()]).collect(),
        caption: format!(
            "The tuners' model set: every tuned design meets the constraints on each of these models, and its RMS is the {} over them.",
            match r.config.design.robustness {
                Robustness::WorstCase => "worst case",
                Robustness::Mean => "mean",
            }
        ),
    }));
    Section::new("model", "The chosen model", blocks)
}
