//! `servolab identify`: the selection table, the recommended model, and its model file.

use std::io::Write;

use anyhow::{Context, Result, bail};
use serde::Serialize;
use servolab::controller::{Controller, ControllerKind};
use servolab::data::ExperimentSet;
use servolab::export::Overwrite;
use servolab::identify::{
    ContinuousReading, DataSelection, Feedback, FittedModel, FrictionChoice, Identification,
    IdentifiedModel, IdentifyOptions, ImposedInputTerms, Method, OrderRange, OutputErrorRefinement,
    Role, SampleRange, SelectionRule, TableRow, Traces, Variants, format_complex, identify,
};

use crate::args::{FrictionArg, IdentifyArgs, InputTermsChoice, TracesChoice};
use crate::commands::show;

pub fn run(args: &IdentifyArgs) -> Result<()> {
    check_output(args)?;
    let map = args.variables.clone().unwrap_or_default();
    let set = servolab::data::load_experiment_file_with(&args.data, &map)
        .with_context(|| format!("cannot read identification data {}", args.data.display()))?;
    let options = options(args)?;
    let id = identify(&set, &options).context("identification failed")?;
    let data_file = args.data.display().to_string();
    let written = match &args.output {
        Some(path) => {
            let overwrite = if args.force {
                Overwrite::Replace
            } else {
                Overwrite::Refuse
            };
            id.model_file(Some(&data_file))?
                .write(path, overwrite)
                .with_context(|| format!("cannot write the model file {}", path.display()))?;
            Some(path.display().to_string())
        }
        None => None,
    };
    let mut out = std::io::stdout().lock();
    if args.json {
        let report = JsonReport {
            data_file: &data_file,
            model_file: written.as_deref(),
            identification: &id,
        };
        serde_json::to_writer(&mut out, &report)?;
        writeln!(out)?;
    } else {
        print_text(&mut out, &data_file, &set, &id, written.as_deref())?;
    }
    Ok(())
}

/// Refuses, before any work, an output that exists (without --force) or that is the input.
fn check_output(args: &IdentifyArgs) -> Result<()> {
    let Some(output) = &args.output else {
        return Ok(());
    };
    if output.exists() {
        let same = match (output.canonicalize(), args.data.canonicalize()) {
            (Ok(a), Ok(b)) => a == b,
            _ => false,
        };
        if same {
            bail!(
                "the output {} is the data file; servolab never overwrites its input: choose \
                 another -o",
                output.display()
            );
        }
        if !args.force {
            return Err(servolab::Error::OutputExists {
                path: output.clone(),
            }
            .into());
        }
    }
    Ok(())
}

fn options(args: &IdentifyArgs) -> Result<IdentifyOptions> {
    let (lowest, highest) = args.orders;
    let estimation = if args.experiments.is_empty() && args.samples.is_none() {
        None
    } else {
        let experiments = if args.experiments.is_empty() {
            vec!["binary".to_string()]
        } else {
            args.experiments.clone()
        };
        Some(DataSelection {
            experiments,
            samples: args.samples.map(|(start, end)| SampleRange { start, end }),
        })
    };
    if !args.tolerance_pct.is_finite() || args.tolerance_pct < 0.0 {
        bail!(
            "--tolerance-pct {} is invalid; give a fit difference of 0 points or more",
            args.tolerance_pct
        );
    }
    Ok(IdentifyOptions {
        orders: OrderRange::new(lowest, highest)?,
        variants: match (args.integrator, args.free) {
            (true, _) => Variants::ImposedOnly,
            (_, true) => Variants::FreeOnly,
            _ => Variants::Both,
        },
        imposed_input_terms: match args.imposed_input_terms {
            InputTermsChoice::Order => ImposedInputTerms::SameAsOrder,
            InputTermsChoice::OrderMinusOne => ImposedInputTerms::OneFewer,
        },
        input_delay: args.delay,
        estimation,
        output_error: if args.no_oe {
            OutputErrorRefinement::Off
        } else {
            OutputErrorRefinement::AllModels
        },
        rule: SelectionRule {
            tolerance_pct: args.tolerance_pct,
        },
        choice: args.choose.clone(),
        traces: match (args.json, args.traces) {
            (false, _) | (_, TracesChoice::None) => Traces::Off,
            (true, TracesChoice::All) => Traces::All,
            (true, TracesChoice::Recommended) => Traces::Recommended,
        },
        friction: match args.friction {
            FrictionArg::Auto => FrictionChoice::Auto,
            FrictionArg::Offset => FrictionChoice::Offset,
            FrictionArg::Coulomb => FrictionChoice::Coulomb,
            FrictionArg::None => FrictionChoice::None,
        },
        feedback: feedback(args)?,
        ..IdentifyOptions::default()
    })
}

/// `--feedback FORM:NAME=VALUE,...` as the known controller of closed-loop data.
fn feedback(args: &IdentifyArgs) -> Result<Feedback> {
    let Some(text) = &args.feedback else {
        return Ok(Feedback::OpenLoop);
    };
    let Some((form, list)) = text.split_once(':') else {
        bail!(
            "--feedback '{text}' is not of the form FORM:NAME=VALUE,... (e.g. \
             pd:b=-0.88235,K=0.017)"
        );
    };
    let kind: ControllerKind = form
        .trim()
        .parse()
        .map_err(|e| anyhow::anyhow!("--feedback '{text}': {e}"))?;
    let params = list
        .split(',')
        .map(crate::parse::parameter)
        .collect::<std::result::Result<Vec<_>, String>>()
        .map_err(|e| anyhow::anyhow!("--feedback '{text}': {e}"))?;
    let controller = Controller::from_parameters(kind, &params)
        .with_context(|| format!("--feedback '{text}' is not a controller"))?;
    let limit = args.feedback_limit_v;
    if !(limit.is_finite() && limit > 0.0) {
        bail!("--feedback-limit-v {limit} is invalid; give the command limit in volts, above 0");
    }
    Ok(Feedback::KnownController {
        controller,
        command_limit_v: limit,
    })
}

#[derive(Serialize)]
struct JsonReport<'a> {
    data_file: &'a str,
    model_file: Option<&'a str>,
    identification: &'a Identification,
}

/// Four significant digits in the report's engineering format.
fn number(x: f64) -> String {
    show::number(x, 4)
}

fn percent(x: Option<f64>) -> String {
    x.map_or("—".into(), |v| format!("{v:.2}"))
}

fn print_text(
    out: &mut impl Write,
    data_file: &str,
    set: &ExperimentSet,
    id: &Identification,
    written: Option<&str>,
) -> Result<()> {
    let names: Vec<String> = set
        .experiments()
        .iter()
        .map(|e| format!("{} ({} samples)", e.name(), e.len()))
        .collect();
    writeln!(
        out,
        "data        {data_file}: {}, T = {} s",
        names.join(", "),
        id.sample_time_s
    )?;
    writeln!(out, "estimation  {}", id.estimation)?;
    writeln!(
        out,
        "validation  {}",
        if id.validation_experiments.is_empty() {
            "none independent: scores are on the estimation data".to_string()
        } else {
            id.validation_experiments.join(", ")
        }
    )?;
    writeln!(
        out,
        "rule        {} (tolerance {} points)",
        id.rule, id.tolerance_pct
    )?;
    writeln!(out, "method      {}", id.method)?;
    writeln!(out)?;
    print_table(out, &id.table)?;
    print_table_words(out, &id.table)?;
    for f in &id.failures {
        writeln!(out, "not estimated: {}: {}", f.label, f.reason)?;
    }
    writeln!(out)?;
    let m = id.recommended();
    writeln!(
        out,
        "recommended {} — {}",
        m.label, id.recommendation.explanation
    )?;
    print_model(out, m)?;
    print_friction(out, id)?;
    print_cross_validation(out, id)?;
    writeln!(out, "in words:")?;
    for sentence in &id.explanation {
        writeln!(out, "  {sentence}")?;
    }
    match written {
        Some(path) => writeln!(out, "model written to {path} (use it with --model {path})")?,
        None => writeln!(out, "model not written (add -o model.json to write it)")?,
    }
    Ok(())
}

/// The recommended structure fitted on each other experiment and scored on the rest.
fn print_cross_validation(out: &mut impl Write, id: &Identification) -> Result<()> {
    if id.cross_validation.is_empty() {
        return Ok(());
    }
    let m = id.recommended();
    writeln!(out, "the other ways round ({}):", m.label)?;
    for c in &id.cross_validation {
        match &c.failure {
            Some(reason) => writeln!(out, "  fit on {}: {reason}", c.estimation_experiment)?,
            None => {
                let results: Vec<String> = c
                    .results
                    .iter()
                    .map(|r| {
                        format!(
                            "{} velocity {} % / position {} %",
                            r.experiment,
                            percent(r.velocity_fit_pct),
                            percent(r.simulation_fit_pct)
                        )
                    })
                    .collect();
                writeln!(
                    out,
                    "  fit on {:<8} → {}",
                    c.estimation_experiment,
                    results.join("; ")
                )?;
            }
        }
    }
    Ok(())
}

fn print_friction(out: &mut impl Write, id: &Identification) -> Result<()> {
    let f = &id.friction;
    writeln!(out, "friction    {}", f.reason)?;
    if let (Some(v), Some(sd)) = (f.coulomb_v, f.coulomb_std_dev_v) {
        writeln!(
            out,
            "            Coulomb {} ± {} V of equivalent input{}",
            show::number(v, 4),
            show::number(sd, 2),
            if f.significant == Some(true) {
                ""
            } else {
                " (not significant at 99 %)"
            }
        )?;
    }
    if let Some(v) = f.static_v {
        writeln!(
            out,
            "            static (breakaway) at least {} V",
            show::number(v, 4)
        )?;
    }
    Ok(())
}

/// Per model, the table's sentences (the report's words table): why it is or is not physically
/// sensible, and what its residual tests mean.
fn print_table_words(out: &mut impl Write, table: &[TableRow]) -> Result<()> {
    writeln!(out, "in words, per model:")?;
    for r in table {
        writeln!(
            out,
            "  {:<8} {}; residuals: {}",
            r.label, r.sensible_in_words, r.residuals_in_words
        )?;
    }
    Ok(())
}

fn print_table(out: &mut impl Write, table: &[TableRow]) -> Result<()> {
    writeln!(
        out,
        "{:<8} {:>2} {:>2} {:>10} {:>10} {:>10} {:>9} {:>8} {:>8} {:>9} {:>9} {:>8} {:>9} {:>6} {:>5} {:>4}",
        "model",
        "n",
        "d",
        "loss",
        "FPE",
        "AIC",
        "cond",
        "pred%",
        "sim%",
        "val sim%",
        "val vel%",
        "step v%",
        "int. pole",
        "|p|max",
        "white",
        "ok"
    )?;
    writeln!(
        out,
        "{:<8} {:>2} {:>2} {:>10} {:>10} {:>10} {:>9} {:>8} {:>8} {:>9} {:>9} {:>8} {:>9} {:>6} {:>5} {:>4}",
        "",
        "",
        "",
        "(est.)",
        "(est.)",
        "(est.)",
        "",
        "(est.)",
        "(est.)",
        "(mean)",
        "(score)",
        "error",
        "",
        "other",
        "",
        ""
    )?;
    for r in table {
        writeln!(
            out,
            "{:<8} {:>2} {:>2} {:>10} {:>10} {:>10} {:>9} {:>8} {:>8} {:>9} {:>9} {:>8} {:>9} {:>6} {:>5} {:>4}{}",
            r.label,
            r.order,
            r.parameters,
            number(r.loss),
            number(r.fpe),
            r.aic.map_or("—".into(), |a| format!("{a:.1}")),
            show::number(r.condition_number, 3),
            percent(r.estimation_prediction_fit_pct),
            percent(r.estimation_simulation_fit_pct),
            percent(r.validation_simulation_fit_pct),
            percent(r.validation_velocity_fit_pct),
            percent(r.step_final_velocity_error_pct),
            r.integrator_pole_z
                .map_or("—".into(), |p| format!("{p:.5}")),
            r.largest_other_pole_magnitude
                .map_or("—".into(), |p| format!("{p:.4}")),
            match r.white {
                Some(true) => "yes",
                Some(false) => "no",
                None => "—",
            },
            if r.sensible { "yes" } else { "no" },
            if r.recommended {
                "  ← recommended"
            } else {
                ""
            }
        )?;
    }
    Ok(())
}

fn print_model(out: &mut impl Write, m: &IdentifiedModel) -> Result<()> {
    let f = &m.fit;
    let method = match f.method {
        Method::Arx => "ARX least squares",
        Method::OutputError => "output error (Levenberg–Marquardt from ARX)",
    };
    writeln!(out, "  structure  {}, {method}", f.structure.describe())?;
    writeln!(out, "  G(z)       {}", f.plant)?;
    print_coefficients(out, f)?;
    let list = |v: &[_]| -> String {
        if v.is_empty() {
            "none".into()
        } else {
            v.iter()
                .map(|z| format_complex(*z))
                .collect::<Vec<_>>()
                .join(", ")
        }
    };
    writeln!(out, "  poles      {}", list(&m.poles_z))?;
    writeln!(out, "  zeros      {}", list(&m.zeros_z))?;
    print_reading(out, &m.reading)?;
    print_validation(out, m)?;
    for w in &m.warnings {
        writeln!(out, "  warning    {w}")?;
    }
    if !m.physical.sensible {
        writeln!(out, "  not physical: {}", m.physical.reasons.join("; "))?;
    }
    Ok(())
}

/// The fitted coefficients with their standard deviations, and the friction term's.
fn print_coefficients(out: &mut impl Write, f: &FittedModel) -> Result<()> {
    let coefficients = |name: &str, v: &[f64], sd: &[f64]| -> String {
        v.iter()
            .zip(sd)
            .enumerate()
            .map(|(i, (x, s))| {
                format!(
                    "{name}{} = {} ± {}",
                    i + 1,
                    show::number(*x, 7),
                    show::number(*s, 3)
                )
            })
            .collect::<Vec<_>>()
            .join(", ")
    };
    let a_name = match f.structure.variant {
        servolab::identify::Variant::Free => "a",
        servolab::identify::Variant::IntegratorImposed => "a'",
    };
    if !f.a.is_empty() {
        writeln!(
            out,
            "  fitted     {}",
            coefficients(a_name, &f.a, &f.a_std_dev)
        )?;
    }
    writeln!(
        out,
        "             {}",
        coefficients("b", &f.b, &f.b_std_dev)
    )?;
    if let Some(fr) = &f.friction {
        writeln!(
            out,
            "             c = {} ± {} ({:?}: {} ± {} V of equivalent input)",
            show::number(fr.coefficient, 7),
            show::number(fr.coefficient_std_dev, 3),
            fr.term,
            show::number(fr.equivalent_input_v, 4),
            show::number(fr.equivalent_input_std_dev_v, 2)
        )?;
    }
    Ok(())
}

/// The model read as K/(s(τs + 1)), its integrator and the modes it carries.
fn print_reading(out: &mut impl Write, r: &ContinuousReading) -> Result<()> {
    match (r.velocity_gain_counts_per_s_per_v, r.time_constant_s) {
        (Some(k), Some(tau)) => writeln!(
            out,
            "  reading    K/(s(τs+1)) with K = {} counts/s/V, τ = {} s  (= {}/(s(s + {})))",
            show::number(k, 5),
            show::number(tau, 4),
            show::number(k / tau, 5),
            show::number(1.0 / tau, 4)
        )?,
        (Some(k), None) => writeln!(
            out,
            "  reading    K/s with K = {} counts/s/V",
            show::number(k, 5)
        )?,
        _ => writeln!(
            out,
            "  reading    no integrator: the model is not of the expected form"
        )?,
    }
    if let Some(s) = r.integrator_pole_s_rad_s {
        writeln!(
            out,
            "             integrator at s = {} rad/s",
            show::number(s, 4)
        )?;
    }
    for mode in &r.modes {
        writeln!(
            out,
            "             mode {} Hz ({} rad/s), ζ = {}",
            show::number(mode.natural_frequency_hz, 4),
            show::number(mode.natural_frequency_rad_s, 4),
            show::number(mode.damping_ratio, 3)
        )?;
    }
    Ok(())
}

/// The model's scores on each experiment, its residual tests and its step check.
fn print_validation(out: &mut impl Write, m: &IdentifiedModel) -> Result<()> {
    for v in &m.validation {
        let role = match v.role {
            Role::Estimation => "estimation",
            Role::Validation => "validation",
        };
        let residuals = v.residuals.as_ref().map_or("—".to_string(), |r| {
            format!(
                "residuals {} ({} of {} lags outside ±{:.3}), {} of the input",
                if r.white { "white" } else { "not white" },
                r.autocorrelation_outside,
                r.autocorrelation.len() - 1,
                r.autocorrelation_bound,
                if r.independent {
                    "independent"
                } else {
                    "not independent"
                }
            )
        });
        writeln!(
            out,
            "  {:<10} {:<8} pred {} %, sim {} %, velocity {} %; {residuals}",
            role,
            v.experiment,
            percent(v.prediction_fit_pct),
            percent(v.simulation_fit_pct),
            percent(v.velocity_fit_pct)
        )?;
        if let Some(s) = &v.step {
            writeln!(
                out,
                "             step of {:.3} V at sample {}: final velocity {:.1} counts/s measured, \
                 {:.1} model ({} %)",
                s.amplitude_v,
                s.step_sample,
                s.measured_final_velocity_counts_per_s,
                s.model_final_velocity_counts_per_s,
                percent(s.final_velocity_error_pct)
            )?;
        }
    }
    Ok(())
}
