//! The selection table: one row per model, with why it is or is not sensible and what its
//! residual tests mean, in words.

use serde::Serialize;

use crate::identify::structure::{Method, Variant};
use crate::identify::validate::{ResidualAnalysis, Role};
use crate::identify::{IdentifiedModel, mean};

/// One row of the selection table.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TableRow {
    /// Label.
    pub label: String,
    /// Order.
    pub order: usize,
    /// Variant.
    pub variant: Variant,
    /// Method.
    pub method: Method,
    /// Parameters d.
    pub parameters: usize,
    /// Loss V, counts².
    pub loss: f64,
    /// FPE, counts².
    pub fpe: f64,
    /// AIC.
    pub aic: Option<f64>,
    /// BIC.
    pub bic: Option<f64>,
    /// Scaled condition number.
    pub condition_number: f64,
    /// One-step prediction fit on the estimation data, %.
    pub estimation_prediction_fit_pct: Option<f64>,
    /// Simulation fit on the estimation data, %.
    pub estimation_simulation_fit_pct: Option<f64>,
    /// Mean simulation (position) fit on the validation experiments, %.
    pub validation_simulation_fit_pct: Option<f64>,
    /// Mean velocity fit on the validation experiments, % (the score).
    pub validation_velocity_fit_pct: Option<f64>,
    /// Model over measured final step velocity minus one, %.
    pub step_final_velocity_error_pct: Option<f64>,
    /// The integrator pole.
    pub integrator_pole_z: Option<f64>,
    /// Largest magnitude of the other poles.
    pub largest_other_pole_magnitude: Option<f64>,
    /// Residuals white on every validation experiment that has residual tests (`None`: none has).
    pub white: Option<bool>,
    /// Residuals independent of the input on every validation experiment that has the tests.
    pub independent: Option<bool>,
    /// Passes the physical checks.
    pub sensible: bool,
    /// Why it is or is not sensible, in words.
    pub sensible_in_words: String,
    /// What its residual tests mean, in words.
    pub residuals_in_words: String,
    /// Number of warnings.
    pub warnings: usize,
    /// The recommended model.
    pub recommended: bool,
}

pub(crate) fn table_row(m: &IdentifiedModel, recommended: bool) -> TableRow {
    let c = &m.fit.criteria;
    let of_role = |role: Role| m.validation.iter().filter(move |v| v.role == role);
    let estimation = of_role(Role::Estimation).next();
    let integrator = m.reading.integrator_pole_z;
    let largest_other = m
        .poles_z
        .iter()
        .filter(|p| !(p.im == 0.0 && Some(p.re) == integrator))
        .map(|p| p.norm())
        .max_by(f64::total_cmp);
    // Over the validation experiments that have residual tests (none for a constant input).
    let all_validation = |f: fn(&ResidualAnalysis) -> bool| -> Option<bool> {
        let v: Vec<bool> = of_role(Role::Validation)
            .filter_map(|v| v.residuals.as_ref().map(f))
            .collect();
        (!v.is_empty()).then(|| v.iter().all(|b| *b))
    };
    TableRow {
        label: m.label.clone(),
        order: m.fit.structure.order,
        variant: m.fit.structure.variant,
        method: m.fit.method,
        parameters: c.parameters,
        loss: c.loss,
        fpe: c.fpe,
        aic: c.aic,
        bic: c.bic,
        condition_number: c.condition_number,
        estimation_prediction_fit_pct: estimation.and_then(|v| v.prediction_fit_pct),
        estimation_simulation_fit_pct: estimation.and_then(|v| v.simulation_fit_pct),
        validation_simulation_fit_pct: mean(
            of_role(Role::Validation).map(|v| v.simulation_fit_pct),
        ),
        validation_velocity_fit_pct: m.score_pct,
        step_final_velocity_error_pct: m
            .validation
            .iter()
            .filter_map(|v| v.step.as_ref())
            .find_map(|s| s.final_velocity_error_pct),
        integrator_pole_z: integrator,
        largest_other_pole_magnitude: largest_other,
        white: all_validation(|r| r.white),
        independent: all_validation(|r| r.independent),
        sensible: m.physical.sensible,
        sensible_in_words: sensible_in_words(m),
        residuals_in_words: residuals_in_words(
            all_validation(|r| r.white),
            all_validation(|r| r.independent),
            m.fit.method,
        )
        .into(),
        warnings: m.warnings.len(),
        recommended,
    }
}

/// Why `m` is or is not physically sensible, in words.
pub fn sensible_in_words(m: &IdentifiedModel) -> String {
    if m.physical.sensible {
        let k = m
            .reading
            .velocity_gain_counts_per_s_per_v
            .unwrap_or(f64::NAN);
        format!(
            "sensible: integrator at z = 1, the other poles inside the unit circle, no \
             spurious real zero above 1, velocity gain {k:.0} counts/s per V consistent with \
             the step"
        )
    } else {
        format!("not sensible: {}", m.physical.reasons.join("; "))
    }
}

/// What the residual tests (on every validation experiment that has them) mean.
///
/// ```
/// use servolab::identify::{Method, table::residuals_in_words};
/// assert!(residuals_in_words(Some(false), Some(true), Method::OutputError).contains("captured"));
/// ```
pub fn residuals_in_words(
    white: Option<bool>,
    independent: Option<bool>,
    method: Method,
) -> &'static str {
    match (white, independent, method) {
        (None, _, _) | (_, None, _) => {
            "no residual tests (no validation data with a varying input)"
        }
        (_, Some(false), _) => {
            "the residuals correlate with past inputs: some input-to-output dynamics (or friction) \
             are not in the model"
        }
        (Some(true), Some(true), _) => {
            "the residuals are white and independent of the input: nothing systematic is left"
        }
        (Some(false), Some(true), Method::OutputError) => {
            "the residuals are independent of the input but not white: the dynamics are \
             captured; the rest is coloured noise (quantization, friction detail), which an \
             output-error model does not model and need not"
        }
        (Some(false), Some(true), Method::Arx) => {
            "the residuals are independent of the input but not white: the ARX noise model \
             (1/A) does not describe the noise, so its estimate may be biased"
        }
    }
}
