//! Order selection: per-model warnings, the physical checks and the recommendation rule.
//!
//! MATLAB's `selstruc` picks a structure from a loss table by AIC or MDL. Here every model of the
//! table (each order, both variants, ARX and OE) has a **score**: its cross-validated fit in the
//! differentiated comparison, i.e. the mean velocity fit % over the validation experiments (the
//! drift-free comparison the brief recommends; see [`mod@crate::identify::validate`]). The rule,
//! [`RULE`]:
//!
//! 1. the best score among the models whose poles and zeros make physical sense (below) is
//!    found — a model that makes no physical sense does not set the bar, however well it fits;
//! 2. the candidates are the sensible models whose score is within
//!    [`SelectionRule::tolerance_pct`] fit points (default 2) of that best;
//! 3. the lowest order wins; among equal orders, the highest score.
//!
//! If no model is sensible at all, the best-scoring model **usable for a design** is
//! recommended, else the best-scoring model, with that said. Usable: its integrator within 0.01
//! of z = 1, every other pole inside the unit circle and no real zero above 1 (insisted on or
//! not: without a sensible model to compare with, the zero test's second half cannot be made).
//! These are the failures that would mislead a design (a drifting or unstable model, a
//! non-minimum-phase zero); a near cancellation, a negative real pole or a missed step velocity
//! are not. The case arose on the rig's zero-mean experiment at `vary = 0.2` with an earlier
//! friction term (every model missing the step's final velocity, the best score an oe6c with a
//! real zero at 4.06); the sweep's current rows are in `docs/identification-sweep.md`.
//! The user can override the choice by label (`--choose oe4i`).
//!
//! A model **makes physical sense** (`docs/domain.md`: current → velocity K/(Js + B) and an integrator,
//! perhaps a beam mode) when
//!
//! - a real pole lies within [`INTEGRATOR_TOLERANCE`] (0.01) of z = 1: the integrator;
//! - every other pole is strictly inside the unit circle;
//! - no real pole lies below −[`NEGATIVE_POLE_LIMIT`] (−0.1): the ZOH of a real continuous pole
//!   is positive, so a clearly negative real pole has no continuous-time meaning;
//! - no pole and zero are within [`CANCELLATION_DISTANCE`] (0.02) of each other: such a pair does
//!   nothing but fit noise, so the order is too high;
//! - the DC velocity gain K is finite and non-zero;
//! - no **real zero above z = 1** unless the data insist: a real zero z₀ > 1 is not physical for
//!   this plant (`docs/domain.md`; it is what unmodelled one-way friction leaves in a linear fit), so
//!   it disqualifies unless the data insist, which takes both: the zero is above 1 at 99 %
//!   confidence, z₀ − [`ZERO_CONFIDENCE_Z`]·σ(z₀) > 1 (σ(z₀) by the delta method:
//!   ∂z₀/∂bⱼ = −z₀^(nb−j) / B'(z₀) on B(z) = b₁ z^(nb−1) + … + b_nb with the fit's b
//!   covariance), and the model scores more than the rule's tolerance above every sensible
//!   model without such a zero ([`demote_unneeded_zeros`]): a precise zero of a model with
//!   the wrong structure is precise, not needed;
//! - the velocity gain is **consistent with the step experiment**: where a validation
//!   experiment is a step, the model's final velocity (friction term included) is within
//!   [`STEP_VELOCITY_TOLERANCE_PCT`] (5 %) of the measured one.
//!
//! Other zeros outside the unit circle are *not* disqualifying: the ZOH of the beam-mode model
//! has a real one on the negative axis (relative degree 4 sampled at 25 Hz, about −7.6). They
//! are warned about, since they limit a controller.

use std::fmt;

use num_complex::Complex64;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::identify::arx::ILL_CONDITIONED;
use crate::identify::model::{Criteria, FittedModel, OeStop, Refinement};
use crate::identify::reading::ContinuousReading;
use crate::identify::validate::{ExperimentValidation, Role};

/// A pole within this distance of z = 1 is the integrator (the acceptance's 0.01).
pub const INTEGRATOR_TOLERANCE: f64 = 0.01;
/// A pole and a zero closer than this are a near cancellation.
pub const CANCELLATION_DISTANCE: f64 = 0.02;
/// Real poles below the negative of this are not physical.
pub const NEGATIVE_POLE_LIMIT: f64 = 0.1;
/// A real zero above 1 is accepted only when it exceeds 1 by this many standard deviations (99 %).
pub const ZERO_CONFIDENCE_Z: f64 = 2.575_829_303_548_901;
/// The largest model-versus-measured final step velocity difference of a sensible model, %.
pub const STEP_VELOCITY_TOLERANCE_PCT: f64 = 5.0;

/// The recommendation rule, as printed with the table.
pub const RULE: &str = "score = mean velocity fit % of the differentiated comparison on the \
    validation experiments; among the models whose poles and zeros make physical sense (a real \
    pole within 0.01 of z = 1, every other pole inside the unit circle, no real pole below -0.1, \
    no pole-zero pair closer than 0.02, a finite non-zero velocity gain, no real zero above 1 \
    unless it is above 1 at 99 % confidence, a final step velocity within 5 % of the measured \
    one) and whose score is \
    within the tolerance of the best score among them, the lowest order wins; among equal \
    orders, the highest score";

/// Something about a model worth knowing before using it.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum ModelWarning {
    /// The integrator was estimated just outside the unit circle: free-run simulation drifts.
    SlightlyUnstableIntegrator {
        /// The pole.
        pole: f64,
    },
    /// A pole on or outside the unit circle (other than a near-1 integrator).
    UnstablePole {
        /// The pole.
        pole: Complex64,
        /// Its magnitude.
        magnitude: f64,
    },
    /// No real pole near z = 1: the model has no integrator.
    NoIntegrator,
    /// A real pole on the negative axis, which no continuous pole maps to.
    NegativeRealPole {
        /// The pole.
        pole: f64,
    },
    /// A pole and a zero almost cancel.
    NearCancellation {
        /// The pole.
        pole: Complex64,
        /// The zero.
        zero: Complex64,
        /// Their distance.
        distance: f64,
    },
    /// A zero outside the unit circle (non-minimum phase in discrete time).
    ZeroOutsideUnitCircle {
        /// The zero.
        zero: Complex64,
        /// Its magnitude.
        magnitude: f64,
    },
    /// The regression (or OE Jacobian) is ill-conditioned.
    IllConditioned {
        /// Its scaled condition number.
        condition_number: f64,
    },
    /// The output-error iteration hit its limit.
    RefinementNotConverged {
        /// Iterations used.
        iterations: usize,
    },
}

impl fmt::Display for ModelWarning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ModelWarning::SlightlyUnstableIntegrator { pole } => write!(
                f,
                "integrator estimated at z = 1 + {:.2e}, just outside the unit circle: the free-run \
                 simulation drifts (the differentiated comparison removes it; or impose it)",
                pole - 1.0
            ),
            ModelWarning::UnstablePole { pole, magnitude } => write!(
                f,
                "pole at z = {} is outside the unit circle (|z| = {magnitude:.4})",
                format_complex(*pole)
            ),
            ModelWarning::NoIntegrator => write!(
                f,
                "no real pole within 0.05 of z = 1: the model has no integrator, but the plant has"
            ),
            ModelWarning::NegativeRealPole { pole } => write!(
                f,
                "real pole at z = {pole:.4} on the negative axis has no continuous-time meaning"
            ),
            ModelWarning::NearCancellation {
                pole,
                zero,
                distance,
            } => write!(
                f,
                "pole {} and zero {} nearly cancel (distance {distance:.4}): the order may be \
                 too high",
                format_complex(*pole),
                format_complex(*zero)
            ),
            ModelWarning::ZeroOutsideUnitCircle { zero, magnitude } => write!(
                f,
                "zero at z = {} is outside the unit circle (|z| = {magnitude:.3}): non-minimum \
                 phase, which limits the achievable bandwidth",
                format_complex(*zero)
            ),
            ModelWarning::IllConditioned { condition_number } => write!(
                f,
                "ill-conditioned fit (condition number {condition_number:.2e}): the parameters \
                 are poorly determined"
            ),
            ModelWarning::RefinementNotConverged { iterations } => write!(
                f,
                "output-error refinement stopped at its limit of {iterations} iterations"
            ),
        }
    }
}

/// A pole or zero as text, `0.9500+0.3100j` or `0.9800` (four decimals).
///
/// ```
/// use num_complex::Complex64;
/// use servolab::identify::format_complex;
/// assert_eq!(format_complex(Complex64::new(0.95, -0.31)), "0.9500-0.3100j");
/// assert_eq!(format_complex(Complex64::new(1.0, 0.0)), "1.0000");
/// ```
pub fn format_complex(z: Complex64) -> String {
    if z.im == 0.0 {
        format!("{:.4}", z.re)
    } else {
        format!("{:.4}{:+.4}j", z.re, z.im)
    }
}

/// The warnings for a model with these poles, zeros and figures.
pub fn model_warnings(
    poles: &[Complex64],
    zeros: &[Complex64],
    criteria: &Criteria,
    refinement: Option<&Refinement>,
    reading: &ContinuousReading,
) -> Vec<ModelWarning> {
    let mut out = Vec::new();
    let integrator = reading.integrator_pole_z;
    match integrator {
        // An imposed integrator comes back from the root finder as 1 ± a few ulps.
        Some(p) if p > 1.0 + 1e-9 => out.push(ModelWarning::SlightlyUnstableIntegrator { pole: p }),
        Some(_) => {}
        None => out.push(ModelWarning::NoIntegrator),
    }
    for &p in poles {
        let is_integrator = p.im == 0.0 && Some(p.re) == integrator;
        if !is_integrator && p.norm() >= 1.0 {
            out.push(ModelWarning::UnstablePole {
                pole: p,
                magnitude: p.norm(),
            });
        }
        if p.im == 0.0 && p.re < -NEGATIVE_POLE_LIMIT {
            out.push(ModelWarning::NegativeRealPole { pole: p.re });
        }
    }
    for (pole, zero, distance) in cancellations(poles, zeros) {
        out.push(ModelWarning::NearCancellation {
            pole,
            zero,
            distance,
        });
    }
    for &z in zeros {
        if z.norm() > 1.0 {
            out.push(ModelWarning::ZeroOutsideUnitCircle {
                zero: z,
                magnitude: z.norm(),
            });
        }
    }
    if criteria.condition_number > ILL_CONDITIONED {
        out.push(ModelWarning::IllConditioned {
            condition_number: criteria.condition_number,
        });
    }
    if let Some(r) = refinement
        && r.stop == OeStop::IterationLimit
    {
        out.push(ModelWarning::RefinementNotConverged {
            iterations: r.iterations,
        });
    }
    out
}

fn cancellations(poles: &[Complex64], zeros: &[Complex64]) -> Vec<(Complex64, Complex64, f64)> {
    let mut out = Vec::new();
    for &p in poles {
        for &z in zeros {
            let d = (p - z).norm();
            if d < CANCELLATION_DISTANCE {
                out.push((p, z, d));
            }
        }
    }
    out
}

/// Whether a model makes physical sense, and if not, why.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PhysicalCheck {
    /// All checks passed.
    pub sensible: bool,
    /// The failed checks, in words.
    pub reasons: Vec<String>,
    /// Usable for a design even if another check fails (module doc): the integrator within
    /// 0.01 of z = 1, every other pole inside the unit circle, no real zero above 1.
    pub usable_for_design: bool,
}

/// The physical checks of the module doc.
pub fn physical_check(
    poles: &[Complex64],
    zeros: &[Complex64],
    reading: &ContinuousReading,
) -> PhysicalCheck {
    let mut reasons = Vec::new();
    let integrator = reading
        .integrator_pole_z
        .filter(|p| (p - 1.0).abs() <= INTEGRATOR_TOLERANCE);
    if integrator.is_none() {
        reasons.push("no real pole within 0.01 of z = 1 (the plant integrates)".into());
    }
    for &p in poles {
        let is_integrator = p.im == 0.0 && Some(p.re) == integrator;
        if !is_integrator && p.norm() >= 1.0 {
            reasons.push(format!(
                "pole {} is not inside the unit circle",
                format_complex(p)
            ));
        }
        if p.im == 0.0 && p.re < -NEGATIVE_POLE_LIMIT {
            reasons.push(format!("negative real pole {:.4}", p.re));
        }
    }
    for (p, z, _) in cancellations(poles, zeros) {
        reasons.push(format!(
            "pole {} and zero {} nearly cancel",
            format_complex(p),
            format_complex(z)
        ));
    }
    match reading.velocity_gain_counts_per_s_per_v {
        Some(k) if k != 0.0 && k.is_finite() => {}
        _ => reasons.push("no finite non-zero velocity gain".into()),
    }
    let other_poles_inside = poles.iter().all(|p| {
        let is_integrator = p.im == 0.0 && Some(p.re) == integrator;
        is_integrator || p.norm() < 1.0
    });
    PhysicalCheck {
        sensible: reasons.is_empty(),
        usable_for_design: integrator.is_some()
            && other_poles_inside
            && real_zeros_above_one(zeros).is_empty(),
        reasons,
    }
}

/// Adds the zero and step checks of the module doc to `check`.
pub fn check_zeros_and_step(
    check: &mut PhysicalCheck,
    fit: &FittedModel,
    zeros: &[Complex64],
    validation: &[ExperimentValidation],
) {
    for z in zeros.iter().filter(|z| z.im == 0.0 && z.re > 1.0) {
        let sigma = real_zero_std_dev(&fit.b, &fit.covariance, fit.a.len(), z.re);
        let insisted = sigma.is_some_and(|s| z.re - ZERO_CONFIDENCE_Z * s > 1.0);
        if !insisted {
            check.reasons.push(format!(
                "real zero at z = {:.4} above 1 (not physical for this plant; σ = {}: the data \
                 do not insist on it)",
                z.re,
                sigma.map_or("n/a".into(), |s| format!("{s:.3}"))
            ));
        }
    }
    let step = validation
        .iter()
        .filter(|v| v.role == Role::Validation)
        .filter_map(|v| v.step.as_ref())
        .find_map(|s| s.final_velocity_error_pct);
    if let Some(e) = step.filter(|e| e.abs() > STEP_VELOCITY_TOLERANCE_PCT) {
        check.reasons.push(format!(
            "final step velocity {e:+.1} % off the measured one (more than \
             {STEP_VELOCITY_TOLERANCE_PCT} %): the velocity gain is not the step's"
        ));
    }
    check.sensible = check.reasons.is_empty();
}

/// The real zeros above 1 of `zeros`.
pub fn real_zeros_above_one(zeros: &[Complex64]) -> Vec<f64> {
    zeros
        .iter()
        .filter(|z| z.im == 0.0 && z.re > 1.0)
        .map(|z| z.re)
        .collect()
}

/// The second half of the zero test (module doc): sensible models with a real zero above 1
/// stay sensible only if they score more than `tolerance_pct` above the best sensible model
/// without one. `models` are (zeros, score, check) of every model of the table.
pub fn demote_unneeded_zeros(
    models: &mut [(&[Complex64], Option<f64>, &mut PhysicalCheck)],
    tolerance_pct: f64,
) {
    let best_without = models
        .iter()
        .filter(|(z, _, c)| c.sensible && real_zeros_above_one(z).is_empty())
        .filter_map(|(_, s, _)| *s)
        .max_by(f64::total_cmp);
    let Some(best) = best_without else {
        return;
    };
    for (zeros, score, check) in models.iter_mut() {
        let above = real_zeros_above_one(zeros);
        if !check.sensible || above.is_empty() {
            continue;
        }
        if score.is_none_or(|s| s <= best + tolerance_pct) {
            check.reasons.push(format!(
                "real zero at z = {:.4} above 1 (not physical for this plant): a model without \
                 it scores within {tolerance_pct} points ({best:.2} %), so the data do not \
                 insist on it",
                above[0]
            ));
            check.sensible = false;
        }
    }
}

/// σ of the real root `z0` of b₁ z^(nb−1) + … + b_nb by the delta method (b's covariance is the
/// block after the `na` denominator terms of `covariance`).
pub fn real_zero_std_dev(b: &[f64], covariance: &[Vec<f64>], na: usize, z0: f64) -> Option<f64> {
    let nb = b.len();
    let derivative: f64 = (0..nb.saturating_sub(1))
        .map(|j| b[j] * (nb - 1 - j) as f64 * z0.powi((nb - 2 - j) as i32))
        .sum();
    if derivative == 0.0 || !derivative.is_finite() {
        return None;
    }
    let g: Vec<f64> = (0..nb)
        .map(|j| -z0.powi((nb - 1 - j) as i32) / derivative)
        .collect();
    let mut var = 0.0;
    for i in 0..nb {
        for j in 0..nb {
            var += g[i] * g[j] * covariance.get(na + i)?.get(na + j)?;
        }
    }
    (var.is_finite() && var >= 0.0).then(|| var.sqrt())
}

/// A mode with a damping ratio at or below this is "lightly damped": a structural resonance.
pub const MODE_DAMPING_LIMIT: f64 = 0.2;

/// The label of the best-scoring sensible model with a lightly damped mode, if any.
pub fn find_mode_model(models: &[crate::identify::IdentifiedModel]) -> Option<String> {
    models
        .iter()
        .filter(|m| m.physical.sensible)
        .filter(|m| {
            m.reading
                .modes
                .iter()
                .any(|mode| mode.damping_ratio > 0.0 && mode.damping_ratio <= MODE_DAMPING_LIMIT)
        })
        .max_by(|a, b| {
            a.score_pct
                .unwrap_or(f64::MIN)
                .total_cmp(&b.score_pct.unwrap_or(f64::MIN))
        })
        .map(|m| m.label.clone())
}

/// The tunable part of the rule.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SelectionRule {
    /// How far below the best score a candidate may be, in fit percentage points.
    pub tolerance_pct: f64,
}

impl Default for SelectionRule {
    fn default() -> Self {
        SelectionRule { tolerance_pct: 2.0 }
    }
}

/// What the rule needs to know of a model.
#[derive(Debug, Clone, PartialEq)]
pub struct Candidate {
    /// The model's label.
    pub label: String,
    /// Its order.
    pub order: usize,
    /// Its score (cross-validated velocity fit %).
    pub score_pct: Option<f64>,
    /// Whether it makes physical sense.
    pub sensible: bool,
    /// Whether it is usable for a design ([`PhysicalCheck::usable_for_design`]).
    pub usable_for_design: bool,
}

/// How the recommended model was chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum RecommendationBasis {
    /// By the rule.
    Rule,
    /// No sensible model was within the tolerance; the best sensible one.
    BestSensibleOutsideTolerance,
    /// No model made physical sense; the best score.
    NoSensibleModel,
    /// The user chose it.
    UserChoice,
}

/// The recommended model and why.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Recommendation {
    /// Its label.
    pub label: String,
    /// How it was chosen.
    pub basis: RecommendationBasis,
    /// The best score among the sensible models (of all models when none is sensible), %.
    pub best_score_pct: Option<f64>,
    /// The lowest score a candidate could have, %.
    pub threshold_pct: Option<f64>,
    /// In words.
    pub explanation: String,
}

/// Applies the rule (or the user's `choice`) to the candidates.
///
/// ```
/// use servolab::identify::{recommend, Candidate, SelectionRule};
/// let c = |label: &str, order, score, sensible| Candidate {
///     label: label.into(), order, score_pct: Some(score), sensible,
///     usable_for_design: sensible };
/// let table = [c("arx1i", 1, 80.0, true), c("arx2i", 2, 96.5, true), c("arx4", 4, 98.0, false)];
/// let r = recommend(&table, &SelectionRule::default(), None).unwrap();
/// assert_eq!(r.label, "arx2i"); // within 2 points of the best (98.0), lowest sensible order
/// ```
pub fn recommend(
    candidates: &[Candidate],
    rule: &SelectionRule,
    choice: Option<&str>,
) -> Result<Recommendation> {
    let best_of = |sensible_only: bool| {
        candidates
            .iter()
            .filter(|c| c.sensible || !sensible_only)
            .filter_map(|c| c.score_pct)
            .max_by(f64::total_cmp)
    };
    // The bar is set by the best sensible model (by any model when none is sensible).
    let best = best_of(true).or_else(|| best_of(false));
    let threshold = best.map(|b| b - rule.tolerance_pct);
    if let Some(label) = choice {
        return user_choice(candidates, label, best, threshold);
    }
    let by_order_then_score = |a: &&Candidate, b: &&Candidate| {
        a.order.cmp(&b.order).then(
            b.score_pct
                .unwrap_or(f64::MIN)
                .total_cmp(&a.score_pct.unwrap_or(f64::MIN)),
        )
    };
    let within = |c: &&Candidate| matches!((c.score_pct, threshold), (Some(s), Some(t)) if s >= t);
    if let Some(c) = candidates
        .iter()
        .filter(|c| c.sensible)
        .filter(within)
        .min_by(by_order_then_score)
    {
        return Ok(Recommendation {
            label: c.label.clone(),
            basis: RecommendationBasis::Rule,
            best_score_pct: best,
            threshold_pct: threshold,
            explanation: format!(
                "{} is the lowest-order physically sensible model within {} points of the best \
                 score {} (its score: {})",
                c.label,
                rule.tolerance_pct,
                score_text(best),
                score_text(c.score_pct)
            ),
        });
    }
    best_outside_rule(candidates, best, threshold)
}

/// The user's choice, if it names a candidate.
fn user_choice(
    candidates: &[Candidate],
    label: &str,
    best: Option<f64>,
    threshold: Option<f64>,
) -> Result<Recommendation> {
    let Some(c) = candidates.iter().find(|c| c.label == label) else {
        return Err(Error::UnknownModel {
            label: label.into(),
            available: candidates
                .iter()
                .map(|c| c.label.as_str())
                .collect::<Vec<_>>()
                .join(", "),
        });
    };
    Ok(Recommendation {
        label: c.label.clone(),
        basis: RecommendationBasis::UserChoice,
        best_score_pct: best,
        threshold_pct: threshold,
        explanation: format!("{} was chosen by the user", c.label),
    })
}

/// When no sensible model is within the tolerance: the best sensible one, else the best of all.
fn best_outside_rule(
    candidates: &[Candidate],
    best: Option<f64>,
    threshold: Option<f64>,
) -> Result<Recommendation> {
    let by_score = |a: &&Candidate, b: &&Candidate| {
        a.score_pct
            .unwrap_or(f64::MIN)
            .total_cmp(&b.score_pct.unwrap_or(f64::MIN))
    };
    let (pick, basis, why) = match candidates.iter().filter(|c| c.sensible).max_by(by_score) {
        Some(c) => (
            c,
            RecommendationBasis::BestSensibleOutsideTolerance,
            "no physically sensible model is within the tolerance; this is the best sensible one",
        ),
        None => match candidates
            .iter()
            .filter(|c| c.usable_for_design)
            .max_by(by_score)
        {
            Some(c) => (
                c,
                RecommendationBasis::NoSensibleModel,
                "no model passes every physical check; this one has the best score among those \
                 usable for a design (the integrator at z = 1, the other poles inside the unit \
                 circle, no real zero above 1): check the data",
            ),
            None => (
                candidates
                    .iter()
                    .max_by(by_score)
                    .ok_or_else(|| Error::InvalidModelStructure {
                        reason: "no model could be estimated, so there is nothing to recommend"
                            .into(),
                    })?,
                RecommendationBasis::NoSensibleModel,
                "no model makes physical sense; this one has the best score: check the data",
            ),
        },
    };
    Ok(Recommendation {
        label: pick.label.clone(),
        basis,
        best_score_pct: best,
        threshold_pct: threshold,
        explanation: format!(
            "{}: {why} (score {})",
            pick.label,
            score_text(pick.score_pct)
        ),
    })
}

/// A score for the explanation: `96.50 %`, or `n/a`.
fn score_text(v: Option<f64>) -> String {
    v.map_or("n/a".to_string(), |v| format!("{v:.2} %"))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn c(label: &str, order: usize, score: Option<f64>, sensible: bool) -> Candidate {
        Candidate {
            label: label.into(),
            order,
            score_pct: score,
            sensible,
            usable_for_design: sensible,
        }
    }

    #[test]
    fn rule_prefers_low_order_then_score_and_reports_fallbacks() {
        let table = [
            c("arx1", 1, Some(97.0), false),
            c("arx2", 2, Some(96.4), true),
            c("oe2", 2, Some(97.5), true),
            c("arx3", 3, Some(98.0), true),
        ];
        let r = recommend(&table, &SelectionRule::default(), None).unwrap();
        assert_eq!(
            (r.label.as_str(), r.basis),
            ("oe2", RecommendationBasis::Rule)
        );
        assert_eq!(r.threshold_pct, Some(96.0));
        let tight = SelectionRule { tolerance_pct: 0.1 };
        assert_eq!(recommend(&table, &tight, None).unwrap().label, "arx3");
        let none_sensible = [c("a", 1, Some(50.0), false), c("b", 2, Some(60.0), false)];
        let r = recommend(&none_sensible, &SelectionRule::default(), None).unwrap();
        assert_eq!(
            (r.label.as_str(), r.basis),
            ("b", RecommendationBasis::NoSensibleModel)
        );
        // With none sensible, one usable for a design beats a better-scoring one that is not.
        let mut step_only = c("a", 1, Some(50.0), false);
        step_only.usable_for_design = true;
        let r = recommend(
            &[step_only, c("b", 2, Some(60.0), false)],
            &SelectionRule::default(),
            None,
        )
        .unwrap();
        assert_eq!(
            (r.label.as_str(), r.basis),
            ("a", RecommendationBasis::NoSensibleModel)
        );
        assert!(
            r.explanation.contains("usable for a design"),
            "{}",
            r.explanation
        );
        // A model that makes no physical sense does not set the bar, however well it fits.
        let outside = [c("a", 1, Some(50.0), true), c("b", 2, Some(90.0), false)];
        let r = recommend(&outside, &SelectionRule::default(), None).unwrap();
        assert_eq!(
            (r.label.as_str(), r.basis),
            ("a", RecommendationBasis::Rule)
        );
        assert_eq!(r.best_score_pct, Some(50.0));
        // Sensible models without a score fall back to the best sensible one, said so.
        let unscored = [c("a", 1, None, true), c("b", 2, Some(90.0), false)];
        let r = recommend(&unscored, &SelectionRule::default(), None).unwrap();
        assert_eq!(r.basis, RecommendationBasis::BestSensibleOutsideTolerance);
        let r = recommend(&table, &SelectionRule::default(), Some("arx1")).unwrap();
        assert_eq!(r.basis, RecommendationBasis::UserChoice);
        let e = recommend(&table, &SelectionRule::default(), Some("oe9")).unwrap_err();
        assert!(e.to_string().contains("arx1, arx2, oe2, arx3"), "{e}");
    }
}
