//! The report of `servolab run`: one page in the order of the brief's semester report.
//!
//! [`render_run`] turns a [`RunResult`] into the HTML page; it draws and formats, it recomputes
//! nothing (every number and every curve is a field of the result). Sections: the
//! identification data (the brief's Figure 3), order selection and validation, the chosen model,
//! the trajectory and its Fourier content (Figure 4), the simulated loop (Figure 5), one section
//! per controller (D(z), root locus on the ζ/ωn grid, Bode with margins, step, tracking, error,
//! command — predicted and on the rig), the summary table, and the RMS-versus-peak-command
//! trade-off.

use servolab::closed_loop::LoopSamples;
use servolab::design::files::DesignMethod;
use servolab::identify::IdentifiedModel;
use servolab::identify::structure::{Method, Variant};
use servolab::pipeline::{DataSource, DesignOutcome, LabRig, RunResult};
use servolab::trajectory::Trajectory;

use crate::diagram::{LoopDiagram, render_loop_diagram};
use crate::error::Result;
use crate::html::{Block, Document, Figure, Section, Table};
use crate::plot::{Axis, Marker, Orientation, Plot, Series, Style, render_svg};

/// Renders the whole report.
pub fn render_run(r: &RunResult) -> Result<String> {
    let mut doc = Document::new("servolab report: digital control of the DC-motor servo");
    doc.lead = lead(r);
    doc.sections.push(data_section(r)?);
    doc.sections.push(selection_section(r)?);
    doc.sections.push(validation_section(r)?);
    doc.sections.push(model_section(r)?);
    doc.sections.push(trajectory_section(r)?);
    doc.sections.push(loop_section(r));
    for (i, d) in r.designs.iter().enumerate() {
        doc.sections.push(design_section(r, i, d)?);
    }
    doc.sections.push(summary_section(r));
    doc.sections.push(tradeoff_section(r)?);
    Ok(doc.render())
}

fn figure(panels: Vec<Plot>, caption: &str) -> Result<Block> {
    let panels = panels.iter().map(render_svg).collect::<Result<Vec<_>>>()?;
    Ok(Block::Figure(Figure {
        panels,
        caption: caption.into(),
    }))
}

fn method_name(m: DesignMethod) -> &'static str {
    match m {
        DesignMethod::Analytic => "pole placement",
        DesignMethod::Tuned => "tuning",
    }
}

fn num(v: f64, digits: usize) -> String {
    format!("{v:.digits$}")
}

fn opt(v: Option<f64>, digits: usize) -> String {
    v.map_or("—".to_string(), |v| num(v, digits))
}

fn lab_label(r: &RunResult) -> &'static str {
    match r.lab_rig {
        Some(LabRig::DataRig) => "rig",
        Some(LabRig::Generic) => "generic rig",
        None => "rig",
    }
}

fn lead(r: &RunResult) -> String {
    let data = match &r.data_source {
        DataSource::Rig { sidecar } => format!(
            "Data: the virtual rig's identification experiments (seed {}, parameters varied by up to ±{}).",
            sidecar.seed, sidecar.variation_fraction
        ),
        DataSource::File { path } => format!("Data: {}.", path.display()),
    };
    let lab = match r.lab_rig {
        Some(LabRig::DataRig) => {
            "Every design is also run on the virtual rig that produced the data (friction, quantization, saturation, the beam mode): predicted against measured."
        }
        Some(LabRig::Generic) => {
            "Lab figures come from a GENERIC virtual rig, not from the hardware that produced your data: read them as indicative only."
        }
        None => {
            "The designs were not run on a rig (your own data: servolab does not know your hardware)."
        }
    };
    format!(
        "servolab {}. {data} Chosen model: {}. {lab}",
        r.version, r.identification.recommendation.label
    )
}

// ---- 1. Identification data ------------------------------------------------------------------

fn data_section(r: &RunResult) -> Result<Section> {
    let mut blocks = vec![Block::Paragraph(format!(
        "The experiments as recorded: input u in volts, output y in encoder counts, T = {} s.",
        r.data.sample_time_s()
    ))];
    for e in r.data.experiments() {
        let t = e.time_s().to_vec();
        let u = Plot::new(Axis::linear("t (s)"), Axis::linear("u (V)"))
            .titled(&format!("{} input", e.name()))
            .with_series(Series::line("u", t.clone(), e.input_v().to_vec()).styled(Style::Steps))
            .sized(720, 220);
        let y = Plot::new(Axis::linear("t (s)"), Axis::linear("y (counts)"))
            .titled(&format!("{} output", e.name()))
            .with_series(Series::line("y", t, e.output_counts().to_vec()).colored(1))
            .sized(720, 220);
        blocks.push(figure(
            vec![u, y],
            &format!("Experiment '{}': input and measured position.", e.name()),
        )?);
    }
    Ok(Section::new("data", "Identification data", blocks))
}

// ---- 2. Model order selection ----------------------------------------------------------------

fn selection_section(r: &RunResult) -> Result<Section> {
    let id = &r.identification;
    let header = [
        "model",
        "n",
        "loss",
        "FPE",
        "AIC",
        "cond",
        "pred %",
        "sim %",
        "val sim %",
        "val vel %",
        "step v err %",
        "integrator",
        "sensible",
    ];
    let rows = id
        .table
        .iter()
        .map(|t| {
            vec![
                format!("{}{}", t.label, if t.recommended { " ←" } else { "" }),
                t.order.to_string(),
                format!("{:.4e}", t.loss),
                format!("{:.4e}", t.fpe),
                opt(t.aic, 1),
                format!("{:.2e}", t.condition_number),
                opt(t.estimation_prediction_fit_pct, 2),
                opt(t.estimation_simulation_fit_pct, 2),
                opt(t.validation_simulation_fit_pct, 2),
                opt(t.validation_velocity_fit_pct, 2),
                opt(t.step_final_velocity_error_pct, 2),
                opt(t.integrator_pole_z, 5),
                if t.sensible { "yes" } else { "no" }.into(),
            ]
        })
        .collect();
    let mut blocks = vec![
        Block::Paragraph(format!(
            "Estimation on {}; validation on {}. Rule: {} (tolerance {} points). {}",
            id.estimation,
            id.validation_experiments.join(", "),
            id.rule,
            id.tolerance_pct,
            id.recommendation.explanation
        )),
        // The identification in words, computed by servolab::identify::explain.
        Block::Paragraph(id.explanation.join(" ")),
        Block::Table(Table {
            header: header.iter().map(|h| h.to_string()).collect(),
            rows,
            caption: "Every model: loss and FPE on the estimation data (counts²), fits in % as MATLAB's compare (NRMSE), the velocity fit of the differentiated comparison is the score.".into(),
        }),
    ];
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
    let mut plot =
        Plot::new(Axis::linear("model order n"), fit_axis).titled("Cross-validated fit by order");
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
    blocks.push(figure(
        vec![plot],
        "The rule's score of every model against its order (higher is better; the axis stops at −50 %).",
    )?);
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
    blocks.push(figure(
        vec![pole_zero_map(chosen)],
        &format!(
            "Poles (×) and zeros (○) of {}, with the unit circle.{off}",
            id.recommendation.label
        ),
    )?);
    Ok(Section::new("selection", "Model order selection", blocks))
}

fn unit_circle() -> Series {
    let (x, y): (Vec<f64>, Vec<f64>) = (0..=240)
        .map(|i| {
            let t = i as f64 / 240.0 * std::f64::consts::TAU;
            (t.cos(), t.sin())
        })
        .unzip();
    Series::line("unit circle", x, y)
        .styled(Style::Faint)
        .colored(6)
}

/// The axes of a full z-plane view: the unit disk and a margin.
fn z_axes() -> (Axis, Axis) {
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
        .square(440)
}

// ---- 3. Validation of the chosen model -------------------------------------------------------

fn validation_section(r: &RunResult) -> Result<Section> {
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
                    &format!("{} simulated", m.label),
                    t,
                    traces.simulated_counts[..n].to_vec(),
                )
                .styled(Style::Dashed)
                .colored(1),
            )
            .sized(720, 240);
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
                    &format!("{} velocity", m.label),
                    tv,
                    traces.velocity_counts_per_s[..nv].to_vec(),
                )
                .styled(Style::Dashed)
                .colored(1),
            )
            .sized(720, 240);
        let caption = format!(
            "Experiment '{}' ({:?}): simulation fit {} %, velocity fit {} %{}.",
            v.experiment,
            v.role,
            opt(v.simulation_fit_pct, 2),
            opt(v.velocity_fit_pct, 2),
            v.step.as_ref().map_or(String::new(), |s| format!(
                "; {} V step: final velocity {} counts/s measured, {} model",
                num(s.amplitude_v, 2),
                num(s.measured_final_velocity_counts_per_s, 1),
                num(s.model_final_velocity_counts_per_s, 1)
            ))
        );
        blocks.push(figure(vec![position, velocity], &caption)?);
        if let Some(res) = &v.residuals {
            let lags: Vec<f64> = (0..res.autocorrelation.len()).map(|k| k as f64).collect();
            let auto = Plot::new(
                Axis::linear("lag (samples)"),
                Axis::linear("residual autocorrelation"),
            )
            .titled(&format!("{}: whiteness", v.experiment))
            .with_series(
                Series::line("r_ee", lags, res.autocorrelation.clone())
                    .styled(Style::Points(Marker::Dot)),
            )
            .with_guide(Orientation::Horizontal, res.autocorrelation_bound, "+99 %")
            .with_guide(Orientation::Horizontal, -res.autocorrelation_bound, "−99 %")
            .sized(720, 220);
            let cross = Plot::new(
                Axis::linear("lag (samples)"),
                Axis::linear("residual-input correlation"),
            )
            .titled(&format!("{}: independence of the input", v.experiment))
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
            .sized(720, 220);
            blocks.push(figure(
                vec![auto, cross],
                &format!(
                    "Residual tests on '{}': white {} ({} lags outside), independent of the input {} ({} lags outside).",
                    v.experiment,
                    if res.white { "yes" } else { "no" },
                    res.autocorrelation_outside,
                    if res.independent { "yes" } else { "no" },
                    res.cross_correlation_outside
                ),
            )?);
        }
    }
    Ok(Section::new(
        "validation",
        "Validation of the chosen model",
        blocks,
    ))
}

// ---- 4. The chosen model ----------------------------------------------------------------------

fn model_section(r: &RunResult) -> Result<Section> {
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
            num(k, 1),
            opt(reading.time_constant_s, 4)
        ));
    }
    for mode in &reading.modes {
        lines.push(format!("mode  {mode:?}"));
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
            "The tuners' model set ({:?}): every tuned design meets the constraints on each of these models.",
            r.config.design.robustness
        ),
    }));
    Ok(Section::new("model", "The chosen model", blocks))
}

// ---- 5. Trajectory -----------------------------------------------------------------------------

fn trajectory_section(r: &RunResult) -> Result<Section> {
    let tr: &Trajectory = &r.trajectory;
    let b = &r.bandwidth;
    let position = Plot::new(Axis::linear("t (s)"), Axis::linear("r (counts)"))
        .titled("Position")
        .with_series(Series::line(
            "position r",
            tr.time_s.clone(),
            tr.position_counts.clone(),
        ))
        .sized(720, 240);
    let velocity = Plot::new(Axis::linear("t (s)"), Axis::linear("ṙ (counts/s)"))
        .titled("Velocity")
        .with_series(
            Series::line(
                "velocity ṙ",
                tr.time_s.clone(),
                tr.velocity_counts_per_s.clone(),
            )
            .colored(1),
        )
        .sized(720, 240);
    let hz = |w: f64| w / std::f64::consts::TAU;
    let (lo, hi) = (b.suggested_range_rad_s[0], b.suggested_range_rad_s[1]);
    let x: Vec<f64> = b.frequency_hz.iter().skip(1).copied().collect();
    let y: Vec<f64> = b.magnitude_counts_s.iter().skip(1).copied().collect();
    let spectrum = Plot::new(Axis::log("f (Hz)"), Axis::log("|R(f)| (counts·s)"))
        .titled("Fourier magnitude of the position")
        .with_series(Series::line("|R(f)|", x, y).styled(Style::Points(Marker::Dot)))
        .with_guide(Orientation::Vertical, hz(lo), "suggested ωn (low)")
        .with_guide(Orientation::Vertical, hz(hi), "high")
        .with_guide(
            Orientation::Vertical,
            hz(r.target.natural_frequency_rad_s),
            "target ωn",
        )
        .sized(720, 300);
    let blocks = vec![
        Block::Paragraph(format!(
            "{} samples over {} s, peak velocity {} counts/s. The suggested natural frequency range covers the trajectory's harmonic content from {} % to {} % of its cumulative magnitude: {}–{} rad/s ({}–{} Hz). Pole-placement target: ζ = {}, ωn = {} rad/s.",
            tr.len(),
            num(tr.time_s.last().copied().unwrap_or(0.0), 2),
            num(tr.peak_velocity_counts_per_s(), 1),
            num(100.0 * b.fractions.low, 1),
            num(100.0 * b.fractions.high, 1),
            num(lo, 2),
            num(hi, 2),
            num(hz(lo), 3),
            num(hz(hi), 3),
            r.target.damping_ratio,
            num(r.target.natural_frequency_rad_s, 3)
        )),
        figure(
            vec![position, velocity],
            "The reference: three cubic moves with zero end velocities and a hold (the brief's Figure 4a).",
        )?,
        figure(
            vec![spectrum],
            "Fourier magnitude of the reference on log axes with the suggested ωn range (the brief's Figure 4b).",
        )?,
    ];
    Ok(Section::new("trajectory", "Reference trajectory", blocks))
}

// ---- 6. The loop -----------------------------------------------------------------------------

fn loop_section(r: &RunResult) -> Section {
    let diagram = render_loop_diagram(&LoopDiagram {
        controller: "D(z)".into(),
        plant: "G(z)".into(),
        limit_v: r.config.design.command_limit_v,
        sample_time_s: r.data.sample_time_s(),
    });
    Section::new(
        "loop",
        "The simulated loop",
        vec![
            Block::Paragraph(format!(
                "Per sample: y(k) is read, e(k) = r(k) − y(k), D(z) computes v(k) on its own unclipped history, u(k) = clip(v(k), ±{} V) drives the plant through a zero-order hold. The prediction uses the chosen model G(z); the lab run uses the virtual rig (stick-slip friction, D/A and encoder quantization, amplifier limits, the beam mode). RMS error = sqrt(Σe²/N) over the N = {} samples.",
                r.config.design.command_limit_v,
                r.trajectory.len()
            )),
            Block::Figure(Figure {
                panels: vec![diagram],
                caption: "Block diagram of the loop (the brief's Figure 5).".into(),
            }),
        ],
    )
}

// ---- 7. One section per design ----------------------------------------------------------------

fn design_section(r: &RunResult, i: usize, d: &DesignOutcome) -> Result<Section> {
    let p = &d.predicted;
    let title = format!("{} by {}", d.kind, method_name(d.method));
    let mut params: Vec<Vec<String>> = p
        .controller
        .parameters()
        .iter()
        .map(|(n, v)| vec![n.to_string(), format!("{v}")])
        .collect();
    if let Some(g) = p.parallel_gains {
        params.push(vec!["Kp (V/count)".into(), num(g.kp, 6)]);
        params.push(vec!["Ki (V/(count·s))".into(), num(g.ki_per_s, 6)]);
        params.push(vec!["Kd (V·s/count)".into(), num(g.kd_s, 6)]);
    }
    let mut blocks = vec![
        Block::Paragraph(format!(
            "D(z) = {} = {}. {}{}{}",
            d.kind.formula(),
            p.controller_transfer_function,
            d.rule,
            if d.rule.ends_with('.') { "" } else { "." },
            if d.submitted {
                " This is the submitted design of its form."
            } else {
                ""
            }
        )),
        Block::Table(Table {
            header: vec!["parameter".into(), "value".into()],
            rows: params,
            caption: "Parameters (Kp, Ki, Kd: backward-Euler reading s ≈ (z − 1)/(T z)).".into(),
        }),
        Block::Table(Table {
            header: vec!["figure".into(), "predicted".into(), lab_label(r).into()],
            rows: figures_rows(d),
            caption: "Predicted (chosen model, linear loop with the limit) against the lab run."
                .into(),
        }),
    ];
    blocks.push(figure(
        vec![root_locus_plot(r, d, RootLocusView::Full), root_locus_plot(r, d, RootLocusView::NearOne)],
        "Root locus of D(z)G(z) over the gain K on the z-plane ζ/ωn grid (the unit disk, then the region near z = 1 where the dominant poles lie); ■ the closed-loop poles of this design.",
    )?);
    blocks.push(figure(bode_plots(d), &bode_caption(d))?);
    blocks.push(figure(
        vec![step_plot(d)],
        "Closed-loop unit-step response of the chosen model.",
    )?);
    blocks.push(figure(
        run_plots(r, d),
        "The trajectory: tracking, error and command, predicted and on the rig.",
    )?);
    Ok(Section::new(
        &format!("design-{i}-{}", d.kind),
        &title,
        blocks,
    ))
}

fn figures_rows(d: &DesignOutcome) -> Vec<Vec<String>> {
    let p = &d.predicted;
    let lab = d.lab.as_ref();
    let m = p.trajectory_run.metrics;
    vec![
        vec![
            "RMS error (counts)".into(),
            opt(p.rms_error_counts, 3),
            opt(lab.map(|l| l.metrics.rms_error_counts), 3),
        ],
        vec![
            "max |e| (counts)".into(),
            opt(m.map(|m| m.max_abs_error_counts), 2),
            opt(lab.map(|l| l.metrics.max_abs_error_counts), 2),
        ],
        vec![
            "peak |v| (V)".into(),
            opt(p.peak_command_v, 3),
            opt(lab.map(|l| l.metrics.peak_command_v), 3),
        ],
        vec![
            "saturated (% of samples)".into(),
            opt(m.map(|m| 100.0 * m.saturated_fraction), 1),
            opt(lab.map(|l| 100.0 * l.metrics.saturated_fraction), 1),
        ],
        vec![
            "chatter (V)".into(),
            opt(p.chatter_v, 4),
            opt(lab.map(|l| l.metrics.chatter_v), 4),
        ],
        vec![
            "gain margin (dB)".into(),
            opt(p.margins.gain_margin.map(|g| g.gain_margin_db), 2),
            "—".into(),
        ],
        vec![
            "phase margin (°)".into(),
            opt(p.margins.phase_margin.map(|g| g.phase_margin_deg), 2),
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
enum RootLocusView {
    /// The unit disk.
    Full,
    /// 0.5 ≤ Re z ≤ 1.1, |Im z| ≤ 0.3: the slow poles.
    NearOne,
}

fn root_locus_plot(r: &RunResult, d: &DesignOutcome, view: RootLocusView) -> Plot {
    let (x, y, title) = match view {
        RootLocusView::Full => {
            let (x, y) = z_axes();
            (x, y, format!("{} root locus", d.kind))
        }
        RootLocusView::NearOne => (
            Axis::linear("Re z (dimensionless)").with_range(0.5, 1.1),
            Axis::linear("Im z (dimensionless)").with_range(-0.3, 0.3),
            format!("{} root locus near z = 1", d.kind),
        ),
    };
    let mut plot = Plot::new(x, y).titled(&title).square(480);
    plot = plot.with_series(unit_circle());
    for curve in r
        .z_plane_grid
        .damping_curves
        .iter()
        .chain(&r.z_plane_grid.frequency_curves)
    {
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
        plot = plot.with_series(Series::line("", x, y).styled(Style::Faint).colored(5));
    }
    let locus = &d.root_locus;
    let branches = locus.poles.first().map_or(0, |p| p.len());
    let step = (locus.gains.len() / 400).max(1);
    for j in 0..branches {
        let pts: Vec<_> = locus.poles.iter().step_by(step).map(|row| row[j]).collect();
        let label = if j == 0 { "locus" } else { "" };
        plot = plot.with_series(
            Series::line(
                label,
                pts.iter().map(|z| z.re).collect(),
                pts.iter().map(|z| z.im).collect(),
            )
            .colored(0),
        );
    }
    let re = |v: &[num_complex::Complex64]| v.iter().map(|z| z.re).collect::<Vec<_>>();
    let im = |v: &[num_complex::Complex64]| v.iter().map(|z| z.im).collect::<Vec<_>>();
    plot.with_series(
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
            re(&d.predicted.closed_loop_poles),
            im(&d.predicted.closed_loop_poles),
        )
        .styled(Style::Points(Marker::Square))
        .colored(1),
    )
}

fn bode_plots(d: &DesignOutcome) -> Vec<Plot> {
    let b = &d.predicted.bode.open_loop;
    let m = &d.predicted.margins;
    let mut mag = Plot::new(Axis::log("ω (rad/s)"), Axis::linear("|L| (dB)"))
        .titled(&format!("{} loop gain L = DG", d.kind))
        .with_series(Series::line(
            "|L|",
            b.omega_rad_s.clone(),
            b.magnitude_db.clone(),
        ))
        .with_guide(Orientation::Horizontal, 0.0, "0 dB")
        .sized(720, 260);
    let mut phase = Plot::new(Axis::log("ω (rad/s)"), Axis::linear("∠L (°)"))
        .with_series(Series::line("∠L", b.omega_rad_s.clone(), b.phase_deg.clone()).colored(1))
        .with_guide(Orientation::Horizontal, -180.0, "−180°")
        .sized(720, 260);
    if let Some(pm) = m.phase_margin {
        mag = mag.with_guide(Orientation::Vertical, pm.gain_crossover_rad_s, "ωc");
        phase = phase.with_guide(
            Orientation::Vertical,
            pm.gain_crossover_rad_s,
            &format!("PM {:.1}°", pm.phase_margin_deg),
        );
    }
    if let Some(gm) = m.gain_margin
        && gm.phase_crossover_rad_s > 0.0
    {
        mag = mag.with_guide(
            Orientation::Vertical,
            gm.phase_crossover_rad_s,
            &format!("GM {:.1} dB", gm.gain_margin_db),
        );
    }
    let cl = &d.predicted.bode.closed_loop;
    let closed = Plot::new(Axis::log("ω (rad/s)"), Axis::linear("|T| (dB)"))
        .titled("closed loop T = L/(1 + L)")
        .with_series(
            Series::line("|T|", cl.omega_rad_s.clone(), cl.magnitude_db.clone()).colored(2),
        )
        .with_guide(Orientation::Horizontal, -3.0, "−3 dB")
        .sized(720, 220);
    vec![mag, phase, closed]
}

fn bode_caption(d: &DesignOutcome) -> String {
    let m = &d.predicted.margins;
    format!(
        "Bode diagram of the loop with its margins (GM {} dB at {} rad/s, PM {}° at {} rad/s) and of the closed loop.",
        opt(m.gain_margin.map(|g| g.gain_margin_db), 2),
        opt(m.gain_margin.map(|g| g.phase_crossover_rad_s), 2),
        opt(m.phase_margin.map(|p| p.phase_margin_deg), 2),
        opt(m.phase_margin.map(|p| p.gain_crossover_rad_s), 2)
    )
}

fn step_plot(d: &DesignOutcome) -> Plot {
    let s = &d.predicted.step.response;
    let n = s.time_s.len().min(126);
    Plot::new(
        Axis::linear("t (s)"),
        Axis::linear("y (counts per count of r)"),
    )
    .titled(&format!("{} closed-loop step", d.kind))
    .with_series(Series::line(
        "step response",
        s.time_s[..n].to_vec(),
        s.output[..n].to_vec(),
    ))
    .with_guide(Orientation::Horizontal, 1.0, "1")
    .sized(720, 240)
}

fn run_plots(r: &RunResult, d: &DesignOutcome) -> Vec<Plot> {
    let p: &LoopSamples = &d.predicted.trajectory_run.samples;
    let lab = d.lab.as_ref().map(|l| &l.samples);
    let lab_name = lab_label(r);
    let mut tracking = Plot::new(Axis::linear("t (s)"), Axis::linear("position (counts)"))
        .titled(&format!("{} tracking", d.kind))
        .with_series(
            Series::line(
                "r",
                r.trajectory.time_s.clone(),
                r.trajectory.position_counts.clone(),
            )
            .styled(Style::Dashed)
            .colored(7),
        )
        .with_series(
            Series::line("y predicted", p.time_s.clone(), p.output_counts.clone()).colored(0),
        )
        .sized(720, 260);
    let mut error = Plot::new(Axis::linear("t (s)"), Axis::linear("e (counts)"))
        .with_series(
            Series::line("e predicted", p.time_s.clone(), p.error_counts.clone()).colored(0),
        )
        .sized(720, 220);
    let limit = r.config.design.command_limit_v;
    let mut command = Plot::new(Axis::linear("t (s)"), Axis::linear("u (V)"))
        .with_series(
            Series::line("u predicted", p.time_s.clone(), p.command_v.clone())
                .styled(Style::Steps)
                .colored(0),
        )
        .with_guide(Orientation::Horizontal, limit, &format!("+{limit} V"))
        .with_guide(Orientation::Horizontal, -limit, &format!("−{limit} V"))
        .sized(720, 220);
    if let Some(l) = lab {
        tracking = tracking.with_series(
            Series::line(
                &format!("y {lab_name}"),
                l.time_s.clone(),
                l.output_counts.clone(),
            )
            .colored(1),
        );
        error = error.with_series(
            Series::line(
                &format!("e {lab_name}"),
                l.time_s.clone(),
                l.error_counts.clone(),
            )
            .colored(1),
        );
        command = command.with_series(
            Series::line(
                &format!("u {lab_name}"),
                l.time_s.clone(),
                l.command_v.clone(),
            )
            .styled(Style::Steps)
            .colored(1),
        );
    }
    vec![tracking, error, command]
}

// ---- 8. Summary and trade-off -------------------------------------------------------------------

fn summary_section(r: &RunResult) -> Section {
    let s = r.summary();
    let lab = lab_label(r);
    let rows = s
        .designs
        .iter()
        .map(|row| {
            vec![
                format!("{}{}", row.kind, if row.submitted { " *" } else { "" }),
                method_name(row.method).into(),
                row.parameters
                    .iter()
                    .map(|(n, v)| format!("{n} = {v:.5}"))
                    .collect::<Vec<_>>()
                    .join(", "),
                opt(row.predicted_rms_error_counts, 2),
                opt(row.lab_rms_error_counts, 2),
                opt(row.predicted_peak_command_v, 2),
                opt(row.lab_peak_command_v, 2),
                opt(row.gain_margin_db, 1),
                opt(row.phase_margin_deg, 1),
            ]
        })
        .collect();
    let mut blocks = vec![Block::Table(Table {
        header: ["controller", "method", "parameters", "predicted RMS", &format!("{lab} RMS"), "predicted peak |v|", &format!("{lab} peak |v|"), "GM (dB)", "PM (°)"]
            .iter()
            .map(|h| h.to_string())
            .collect(),
        rows,
        caption: "Every design: RMS in counts, peak |v| in volts; * the submitted design of its form (in <initials><type>.m).".into(),
    })];
    blocks.push(Block::Paragraph(discussion(r)));
    for f in &r.failures {
        blocks.push(Block::Paragraph(format!(
            "No {} design by {}: {}",
            f.kind,
            method_name(f.method),
            f.reason
        )));
    }
    Section::new("summary", "Summary: predicted against measured", blocks)
}

/// The predicted-versus-measured discussion, from the numbers.
fn discussion(r: &RunResult) -> String {
    if r.lab_rig.is_none() {
        return "No lab figures: the designs were not run on a rig.".into();
    }
    let mut parts = Vec::new();
    for d in r.designs.iter().filter(|d| d.submitted) {
        let (Some(p), Some(l)) = (
            d.predicted.rms_error_counts,
            d.lab.as_ref().map(|l| l.metrics.rms_error_counts),
        ) else {
            continue;
        };
        let change = 100.0 * (l - p) / p;
        parts.push(format!(
            "{} {} → {} counts ({}{:.0} %)",
            d.kind,
            num(p, 1),
            num(l, 1),
            if change >= 0.0 { "+" } else { "" },
            change
        ));
    }
    format!(
        "Predicted → measured RMS of the submitted designs: {}. The model is linear; the rig adds Coulomb and static friction (the beam sticks near rest and lags at the start of each move, and a low-gain loop leaves a dead band), quantization of the command and of the angle, and the beam mode that aggressive, high-bandwidth designs excite. Designs with small margins or much chatter are the ones whose measured RMS departs most from the prediction.",
        parts.join("; ")
    )
}

fn tradeoff_section(r: &RunResult) -> Result<Section> {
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
        .with_guide(Orientation::Vertical, limit, &format!("{limit} V limit"))
        .sized(720, 360);
    for d in &designs {
        if let (Some(x), Some(y)) = (d.predicted.peak_command_v, d.predicted.rms_error_counts) {
            plot = plot.with_note((x, y), &format!(" {}", d.kind));
        }
    }
    Ok(Section::new(
        "tradeoff",
        "The trade-off: RMS against peak command",
        vec![figure(
            vec![plot],
            "Pareto fronts of the tuners' global stage (designs meeting every constraint but the peak limit) and the designs themselves.",
        )?],
    ))
}
