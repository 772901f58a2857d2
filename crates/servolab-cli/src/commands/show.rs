//! How the commands write figures: numbers in the report's engineering format
//! ([`servolab_report::format`]: `12.5×10⁻⁶`, never `0.00001`), controller parameters with
//! their unit, and the missed specifications ([`servolab::design::specs`]) in words, beside the
//! figure each concerns and in `--json`.

use std::io::Write;

use anyhow::Result;
use serde::Serialize;
use servolab::controller::Controller;
use servolab::design::specs::{MissedSpec, Spec, SpecFigures, SpecLimits, missed_specs};
use servolab::design::verdict::reference_rms_counts;
use servolab::lti::{Discrete, TransferFunction};
use servolab::simulate::LoopMetrics;
use servolab_report::format;

/// Significant digits of controller parameters (enough to tell designs apart; the `.m` files
/// keep round-trip digits).
pub const PARAMETER_DIGITS: usize = 5;

/// `v` with `significant` digits in the report's format (`—` for no value).
pub fn number(v: f64, significant: usize) -> String {
    format::number(v, significant)
}

/// An optional figure in the report's format, `—` without one.
pub fn optional(v: Option<f64>, significant: usize) -> String {
    format::optional(v, significant)
}

/// `text` left-aligned in `width` columns, counting combining marks (the bar of N̄) as none.
pub fn pad(text: &str, width: usize) -> String {
    let shown = text
        .chars()
        .filter(|c| !('\u{0300}'..='\u{036f}').contains(c))
        .count();
    format!("{text}{}", " ".repeat(width.saturating_sub(shown)))
}

/// `+0.25` or `−0.25`: the imaginary part of a pole after its real part.
pub fn signed(v: f64, significant: usize) -> String {
    let text = number(v, significant);
    if text.starts_with('−') {
        text
    } else {
        format!("+{text}")
    }
}

/// `(0.038 z − 0.03572) / (z − 0.3)  [T = 0.04 s]`: G(z) or D(z) with coefficients in the
/// report's format (6 significant digits), descending powers of z.
pub fn transfer_function(tf: &TransferFunction<Discrete>) -> String {
    format!(
        "({}) / ({})  [T = {} s]",
        polynomial(&tf.numerator().descending()),
        polynomial(&tf.denominator().descending()),
        number(tf.sample_time_s(), 6)
    )
}

/// `z^2 − 1.98413 z + 0.984127` from descending coefficients (zero terms left out).
fn polynomial(descending: &[f64]) -> String {
    let Some(n) = descending.len().checked_sub(1) else {
        return "0".into();
    };
    let mut out = String::new();
    for (i, &c) in descending.iter().enumerate() {
        let power = n - i;
        if c == 0.0 && n > 0 {
            continue;
        }
        let magnitude = number(c.abs(), 6);
        let sign = if c < 0.0 { "−" } else { "+" };
        if out.is_empty() {
            out.push_str(if c < 0.0 { "−" } else { "" });
        } else {
            out.push_str(&format!(" {sign} "));
        }
        let term = match (power, magnitude.as_str()) {
            (0, _) => magnitude.clone(),
            (1, "1") => "z".into(),
            (1, _) => format!("{magnitude} z"),
            (_, "1") => format!("z^{power}"),
            (_, _) => format!("{magnitude} z^{power}"),
        };
        out.push_str(&term);
    }
    if out.is_empty() { "0".into() } else { out }
}

/// A controller's parameters, `a = −0.3, b = −0.94, K = 0.038 V/count` (`compact`:
/// `a=−0.3 b=−0.94 K=0.038`, for tables whose header names the unit).
pub fn parameters(parameters: &[(impl AsRef<str>, f64)], compact: bool) -> String {
    let items: Vec<String> = parameters
        .iter()
        .map(|(name, v)| {
            let name = name.as_ref();
            let value = number(*v, PARAMETER_DIGITS);
            match (compact, name) {
                (true, _) => format!("{name}={value}"),
                (false, "K") => format!("K = {value} V/count"),
                (false, _) => format!("{name} = {value}"),
            }
        })
        .collect();
    items.join(if compact { " " } else { ", " })
}

/// `lead a = −0.3, b = −0.94, K = 0.038 V/count`.
pub fn controller(c: &Controller) -> String {
    format!("{} {}", c.kind(), parameters(&c.parameters(), false))
}

/// A missed specification as `--json` writes it: figure, limit and words.
#[derive(Debug, Serialize)]
pub struct Flag {
    #[serde(flatten)]
    missed: MissedSpec,
    text: String,
}

/// The missed specifications for `--json`.
pub fn flags(missed: &[MissedSpec]) -> Vec<Flag> {
    missed
        .iter()
        .map(|m| Flag {
            missed: *m,
            text: words(m),
        })
        .collect()
}

/// A missed specification in words, with its figure and limit: `PM 25° < 30°` (the
/// report's words, [`servolab_report::specs::words`]).
pub fn words(m: &MissedSpec) -> String {
    servolab_report::specs::words(m)
}

/// `  ✗ MISSED: PM 25° < 30°` to end the line of the figure `spec` concerns, or nothing.
pub fn beside(missed: &[MissedSpec], spec: Spec) -> String {
    servolab::design::specs::misses(missed, spec)
        .map_or(String::new(), |m| format!("  ✗ MISSED: {}", words(m)))
}

/// The closing `specs` line: every miss, or that the specifications checked (`checked`, in
/// words) are all met.
pub fn write_specs_line(out: &mut impl Write, missed: &[MissedSpec], checked: &str) -> Result<()> {
    if missed.is_empty() {
        writeln!(out, "specs       all met ({checked})")?;
    } else {
        let all: Vec<String> = missed.iter().map(words).collect();
        writeln!(out, "specs       ✗ MISSED: {}", all.join("; "))?;
    }
    Ok(())
}

/// The figures of a completed run, one per line, each with its missed specification; the RMS
/// under `rms_label` (`RMS error` on a model, `lab RMS` on the rig).
pub fn write_run_figures(
    out: &mut impl Write,
    m: &LoopMetrics,
    command_limit_v: f64,
    rms_label: &str,
    missed: &[MissedSpec],
) -> Result<()> {
    writeln!(
        out,
        "{rms_label:<11} {} counts{}",
        number(m.rms_error_counts, 5),
        beside(missed, Spec::BeamMoves)
    )?;
    writeln!(
        out,
        "max |e|     {} counts",
        number(m.max_abs_error_counts, 5)
    )?;
    writeln!(
        out,
        "peak |v|    {} V (limit ±{} V){}",
        number(m.peak_command_v, 4),
        number(command_limit_v, 4),
        beside(missed, Spec::PeakCommand)
    )?;
    writeln!(
        out,
        "saturated   {} % of samples{}",
        number(100.0 * m.saturated_fraction, 3),
        beside(missed, Spec::Saturation)
    )?;
    writeln!(
        out,
        "chatter     {} V{}",
        number(m.chatter_v, 4),
        beside(missed, Spec::Chatter)
    )?;
    Ok(())
}

/// The `predicted` line: the RMS a controller file states, if it states one.
pub fn write_predicted(out: &mut impl Write, predicted: Option<f64>) -> Result<()> {
    if let Some(p) = predicted {
        writeln!(
            out,
            "predicted   {} counts (stated in the controller file)",
            number(p, 5)
        )?;
    }
    Ok(())
}

/// The specifications of a run without a model (on the rig): chatter, saturation, peak |v|,
/// the bumpers (`hit_bumpers`, a rig's run) and the beam's travel, against `limits` with the
/// command limit as the peak's.
pub fn run_specs(
    m: &LoopMetrics,
    hit_bumpers: Option<bool>,
    reference: &[f64],
    limits: &SpecLimits,
) -> Vec<MissedSpec> {
    let figures = SpecFigures {
        chatter_v: Some(m.chatter_v),
        saturated_fraction: Some(m.saturated_fraction),
        peak_command_v: Some(m.peak_command_v),
        hit_bumpers,
        rms_and_reference_rms_counts: Some((m.rms_error_counts, reference_rms_counts(reference))),
        ..SpecFigures::default()
    };
    missed_specs(&figures, limits)
}

/// The default limits ([`SpecLimits::default`]) with `command_limit_v` as the peak |v| limit.
pub fn limits_for(command_limit_v: f64) -> SpecLimits {
    SpecLimits {
        max_peak_command_v: command_limit_v,
        ..SpecLimits::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parameters_in_engineering_format_with_the_gain_unit() {
        let p = Controller::P { k: 1.25e-5 };
        assert_eq!(controller(&p), "p K = 12.5×10⁻⁶ V/count");
        let lead = Controller::Lead {
            a: -0.51249,
            b: -0.98413,
            k: 0.011952,
        };
        assert_eq!(
            parameters(&lead.parameters(), true),
            "a=−0.51249 b=−0.98413 K=0.011952"
        );
    }

    #[test]
    fn transfer_functions_keep_small_coefficients() {
        let d = Controller::P { k: 1.25e-5 }
            .transfer_function(0.04)
            .unwrap();
        assert_eq!(transfer_function(&d), "(12.5×10⁻⁶) / (1)  [T = 0.04 s]");
        let g = TransferFunction::discrete(&[5.13259, 5.105289], &[1.0, -1.984127, 0.984127], 0.04)
            .unwrap();
        assert_eq!(
            transfer_function(&g),
            "(5.13259 z + 5.10529) / (z^2 − 1.98413 z + 0.984127)  [T = 0.04 s]"
        );
    }
}
