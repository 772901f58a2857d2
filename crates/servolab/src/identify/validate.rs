//! Validating a model against an experiment: prediction and simulation fit (MATLAB `compare`),
//! the differentiated comparison, the step comparison and the residual tests (MATLAB `resid`).
//!
//! Every comparison runs the model's difference equation on the experiment's measured input:
//!
//! - **one-step prediction** ŷ(k|k−1) = Σ aᵢ y(k−i) + Σ bⱼ u(k−j), from measured outputs. For an
//!   output-error model the noise model is H = 1 and the predictor *is* the simulation (as in
//!   MATLAB), so its prediction fit equals its simulation fit;
//! - **free-run simulation** ŷ(k) = Σ aᵢ ŷ(k−i) + Σ bⱼ u(k−j), initialized from data: ŷ(k) = y(k)
//!   for the first k < n samples (the ARX state is past outputs and inputs, so this sets the
//!   initial state from measurements; MATLAB's `compare` estimates it instead);
//! - **the differentiated comparison** (the brief's second remedy): the model velocity against
//!   the numerically differentiated output v(k) = (y(k) − y(k−1))/T. The velocity model is
//!   (1 − z⁻¹)/T · G(z) with the integrator removed: the real pole nearest z = 1 (within
//!   [`INTEGRATOR_WINDOW`]) is cancelled against the differentiator's zero at z = 1, exactly for
//!   an imposed integrator and to within its distance from 1 for a free one, so a free model's
//!   slightly unstable integrator no longer drifts. It is simulated like the position, from the
//!   measured velocity's first samples;
//! - **the step comparison**, for an experiment whose input is a step (constant but non-zero, or
//!   one jump): the simulated response against the measured one, and the final velocities (the
//!   mean over the last tenth of the record) — the DC velocity gain seen by a 1.5 V step;
//! - **friction terms**: a model with a friction term ([`crate::identify::FrictionTerm`]) runs
//!   it in every recursion (position, prediction and velocity) as it was fitted, so the term is
//!   validated with the dynamics. An ARX model adds c·w(k), with w(k) from the experiment's
//!   measured output (1, or the sign of its measured velocity); for the velocity model the same
//!   c applies, exactly when the integrator is imposed (c is the Δy equation's constant), to
//!   within the integrator's distance from 1 for a free model. An output-error model runs its
//!   input on u + f·w through the same B ([`simulate_input_friction`]), a Coulomb sign from the
//!   simulated velocity (the fit took it from the measured one, fixed; a free-run simulation's
//!   friction must oppose its own motion: [`mod@crate::identify::input_friction`]);
//! - **fit %** = 100 (1 − ‖y − ŷ‖ / ‖y − mean(y)‖), MATLAB's NRMSE fit, over the samples the
//!   model runs freely (k ≥ n). 100 is perfect; it is unbounded below (a drifting simulation can
//!   score −1000 %). `None` when the measured signal is constant;
//! - **residual tests**: the one-step errors ε (means removed) over lags 0 … M (default 25).
//!   Whiteness: the normalized autocorrelation r_ε(τ) = R_ε(τ)/R_ε(0) against ±z/√N.
//!   Independence: r_εu(τ) = R_εu(τ)/√(R_ε(0)R_u(0)), R_εu(τ) = (1/N) Σ ε(k) u(k−τ), τ = −M … M,
//!   against ±z √(P/N) with P = Σ_{|k|≤M} (1 − |k|/(M+1)) r_ε(k) r_u(k) (Ljung 1999, §16.6; the
//!   Bartlett weights keep P ≥ 0), which holds for a coloured input. z = 2.576, 99 % per lag
//!   (`resid`'s default). A test passes when no lag is outside: τ = 1 … M for whiteness,
//!   τ = 0 … M (past inputs) for independence; negative lags are reported but not tested, as they
//!   show feedback, not model error. For OE models only independence matters (`resid`'s advice).

use serde::Serialize;

use super::{MeasuredTraces, Traces};

use crate::error::Result;
use crate::identify::input_friction::{CoulombSign, FrictionInput};
use crate::identify::model::FittedModel;
use crate::identify::structure::{FrictionTerm, Method, Segment};
use crate::lti::{Discrete, TransferFunction, synthetic_division};

/// The two-sided 99 % quantile of the standard normal distribution.
pub const RESIDUAL_CONFIDENCE_Z: f64 = 2.575_829_303_548_901;

/// A real pole within this distance of z = 1 is read as the integrator.
pub const INTEGRATOR_WINDOW: f64 = 0.05;

/// Whether an experiment was used to estimate the model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Role {
    /// The model was fitted on it.
    Estimation,
    /// Independent data.
    Validation,
}

/// A model against one experiment.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ExperimentValidation {
    /// The experiment.
    pub experiment: String,
    /// Estimation or validation data.
    pub role: Role,
    /// Position of the first sample used within the experiment.
    pub first_sample: usize,
    /// Samples used.
    pub samples: usize,
    /// First sample (within the segment) the model runs freely; fits start there.
    pub free_from_sample: usize,
    /// One-step prediction fit, %.
    pub prediction_fit_pct: Option<f64>,
    /// Free-run simulation fit of the position, %.
    pub simulation_fit_pct: Option<f64>,
    /// Differentiated comparison: simulated velocity fit, %.
    pub velocity_fit_pct: Option<f64>,
    /// The step comparison, for a step experiment.
    pub step: Option<StepComparison>,
    /// Residual whiteness and independence.
    pub residuals: Option<ResidualAnalysis>,
    /// Model outputs for plots (when traces were asked for).
    pub traces: Option<ModelTraces>,
}

/// Model outputs over one experiment, aligned with its samples (the first `free_from_sample`
/// values are the measured ones the simulation starts from).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModelTraces {
    /// Free-run simulated position, counts.
    pub simulated_counts: Vec<f64>,
    /// One-step predicted position, counts.
    pub predicted_counts: Vec<f64>,
    /// Simulated velocity of the differentiated comparison, counts/s, for samples 1 … N−1.
    pub velocity_counts_per_s: Vec<f64>,
}

/// The step comparison.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StepComparison {
    /// The sample where the input steps (0 when it is constant from the start).
    pub step_sample: usize,
    /// The step size, V.
    pub amplitude_v: f64,
    /// Mean measured velocity over the last tenth of the record, counts/s.
    pub measured_final_velocity_counts_per_s: f64,
    /// The same for the simulated model, counts/s.
    pub model_final_velocity_counts_per_s: f64,
    /// Model over measured final velocity minus one, % (`None` if the measured one is 0).
    pub final_velocity_error_pct: Option<f64>,
}

/// Residual correlations with their 99 % bounds (definitions in the module doc).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ResidualAnalysis {
    /// Residual samples N.
    pub samples: usize,
    /// Normalized autocorrelation at lags 0 … M (the first is 1).
    pub autocorrelation: Vec<f64>,
    /// ± bound for the autocorrelation.
    pub autocorrelation_bound: f64,
    /// Lags of the cross-correlation, −M … M.
    pub cross_correlation_lags: Vec<i64>,
    /// Normalized residual–input cross-correlation at those lags.
    pub cross_correlation: Vec<f64>,
    /// ± bound for the cross-correlation.
    pub cross_correlation_bound: f64,
    /// Autocorrelation lags 1 … M outside the bound.
    pub autocorrelation_outside: usize,
    /// Cross-correlation lags 0 … M outside the bound.
    pub cross_correlation_outside: usize,
    /// No autocorrelation lag outside.
    pub white: bool,
    /// No cross-correlation lag 0 … M outside.
    pub independent: bool,
}

/// A model in lag form: s(k) = Σ aᵢ s(k−i) + Σ bⱼ u(k−j), both lists from lag 1.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LagForm {
    /// Output coefficients.
    pub a: Vec<f64>,
    /// Input coefficients (leading zeros for a delay).
    pub b: Vec<f64>,
}

impl LagForm {
    /// The first sample the recursion can run: every lag exists (s(k−i) needs k − i ≥ `origin`).
    pub fn start(&self, origin: usize) -> usize {
        (self.a.len() + origin).max(self.b.len())
    }
}

/// The lag form of G(z); a biproper G (no ARX form) is an error.
pub fn lag_form(plant: &TransferFunction<Discrete>) -> Result<LagForm> {
    let (a, b) = plant.to_arx()?;
    Ok(LagForm { a, b })
}

/// The velocity model (1 − z⁻¹)/T · G(z) with the integrator cancelled, in lag form for Δy
/// (the 1/T is applied by the caller), and the pole that was cancelled.
pub fn velocity_model(plant: &TransferFunction<Discrete>) -> Result<(LagForm, Option<f64>)> {
    let form = lag_form(plant)?;
    let poles = plant.poles().unwrap_or_default();
    let integrator = poles
        .iter()
        .filter(|p| p.im == 0.0 && (p.re - 1.0).abs() <= INTEGRATOR_WINDOW)
        .map(|p| p.re)
        .min_by(|x, y| (x - 1.0).abs().total_cmp(&(y - 1.0).abs()));
    match integrator {
        Some(p) => {
            // den(z) = (z − p) rest(z); G_v = N(z) / (z rest(z)): same b, a from rest.
            let rest = synthetic_division(plant.denominator(), p);
            let desc = rest.descending();
            let a = desc[1..].iter().map(|c| -c).collect();
            Ok((LagForm { a, b: form.b }, Some(p)))
        }
        None => {
            let mut b = vec![0.0; form.b.len() + 1];
            for (j, bj) in form.b.iter().enumerate() {
                b[j] += bj;
                b[j + 1] -= bj;
            }
            Ok((LagForm { a: form.a, b }, None))
        }
    }
}

/// Free-run simulation of `form` on input `u`, initialized with `s` for k < `start`, with the
/// additive term `disturbance[k]` (c·w(k) of a friction term; empty for none).
pub fn simulate(
    form: &LagForm,
    s: &[f64],
    u: &[f64],
    disturbance: &[f64],
    start: usize,
) -> Vec<f64> {
    let mut out = s.to_vec();
    for k in start..s.len() {
        out[k] = step(form, &out, u, disturbance, k);
    }
    out
}

/// One-step prediction of `form` from the measured `s` (the first `start` values are `s`),
/// with the additive term `disturbance[k]` as in [`simulate`].
pub fn predict_one_step(
    form: &LagForm,
    s: &[f64],
    u: &[f64],
    disturbance: &[f64],
    start: usize,
) -> Vec<f64> {
    let mut out = s.to_vec();
    for k in start..s.len() {
        out[k] = step(form, s, u, disturbance, k);
    }
    out
}

/// What the simulated signal of [`simulate_input_friction`] is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Simulated {
    /// The position: the velocity is its difference.
    Position,
    /// The velocity (Δy) itself.
    Velocity,
}

/// Free-run simulation of `form` on the input with its friction, u + f·w, initialized like
/// [`simulate`]: the form output error fits, f in volts, a Coulomb term's sign from the
/// simulated velocity, solved per interval (the fits fix it from the measured velocity instead;
/// [`mod@crate::identify::input_friction`] says why each). `measured` is the measured output
/// (counts) the first signs come from.
pub fn simulate_input_friction(
    form: &LagForm,
    s: &[f64],
    u: &[f64],
    (term, f, measured): (FrictionTerm, f64, &[f64]),
    start: usize,
    simulated: Simulated,
) -> Vec<f64> {
    let Some(mut friction) = FrictionInput::new(term, measured, CoulombSign::Simulated) else {
        return simulate(form, s, u, &[], start);
    };
    let mut out = s.to_vec();
    for k in start..s.len() {
        let partial = step(form, &out, u, &[], k);
        let previous = if k > 0 { out[k - 1] } else { 0.0 };
        let velocity = |x: f64| match simulated {
            Simulated::Position => x - previous,
            Simulated::Velocity => x,
        };
        // The lag form's b carries the delay as leading zeros: its first term is u(k − 1).
        let phi = friction.filtered(k, 1, &form.b, f, partial, velocity);
        out[k] = partial + f * phi;
        friction.settle(k, 1, velocity(out[k]));
    }
    out
}

fn step(form: &LagForm, past: &[f64], u: &[f64], disturbance: &[f64], k: usize) -> f64 {
    let mut v = disturbance.get(k).copied().unwrap_or(0.0);
    for (i, a) in form.a.iter().enumerate() {
        v += a * past[k - 1 - i];
    }
    for (j, b) in form.b.iter().enumerate() {
        v += b * u[k - 1 - j];
    }
    v
}

/// MATLAB's NRMSE fit, 100 (1 − ‖y − ŷ‖/‖y − ȳ‖) %; `None` for a constant or empty `measured`
/// or a non-finite model output.
///
/// ```
/// use servolab::identify::fit_percent;
/// assert_eq!(fit_percent(&[1.0, 2.0, 3.0], &[1.0, 2.0, 3.0]), Some(100.0));
/// assert_eq!(fit_percent(&[1.0, 2.0, 3.0], &[2.0, 2.0, 2.0]), Some(0.0));
/// assert_eq!(fit_percent(&[1.0, 1.0], &[1.0, 1.0]), None);
/// ```
pub fn fit_percent(measured: &[f64], model: &[f64]) -> Option<f64> {
    if measured.is_empty() || measured.len() != model.len() {
        return None;
    }
    let mean = measured.iter().sum::<f64>() / measured.len() as f64;
    let spread = measured
        .iter()
        .map(|y| (y - mean).powi(2))
        .sum::<f64>()
        .sqrt();
    let error = measured
        .iter()
        .zip(model)
        .map(|(y, m)| (y - m).powi(2))
        .sum::<f64>()
        .sqrt();
    (spread > 0.0 && error.is_finite()).then(|| 100.0 * (1.0 - error / spread))
}

/// Residual whiteness and input independence over lags 0 … `max_lag` (MATLAB `resid`).
///
/// `None` if fewer than `max_lag + 2` residuals or a constant residual or input (a step from
/// k = 0 is constant: its experiment has no residual tests).
pub fn residual_analysis(
    residual: &[f64],
    input: &[f64],
    max_lag: usize,
) -> Option<ResidualAnalysis> {
    let n = residual.len();
    if n < max_lag + 2 || input.len() != n {
        return None;
    }
    let centre = |x: &[f64]| {
        let m = x.iter().sum::<f64>() / x.len() as f64;
        x.iter().map(|v| v - m).collect::<Vec<f64>>()
    };
    let (e, u) = (centre(residual), centre(input));
    let nf = n as f64;
    // corr(x, w, τ) = (1/N) Σ_k x(k) w(k − τ), τ ≥ 0.
    let corr = |x: &[f64], w: &[f64], tau: usize| -> f64 {
        (tau..n).map(|k| x[k] * w[k - tau]).sum::<f64>() / nf
    };
    let (re0, ru0) = (corr(&e, &e, 0), corr(&u, &u, 0));
    if !(re0 > 0.0 && ru0 > 0.0) {
        return None;
    }
    let autocorrelation: Vec<f64> = (0..=max_lag).map(|t| corr(&e, &e, t) / re0).collect();
    let input_auto: Vec<f64> = (0..=max_lag).map(|t| corr(&u, &u, t) / ru0).collect();
    let scale = (re0 * ru0).sqrt();
    let m = max_lag as i64;
    let cross_correlation_lags: Vec<i64> = (-m..=m).collect();
    let cross_correlation: Vec<f64> = cross_correlation_lags
        .iter()
        .map(|&t| {
            if t >= 0 {
                corr(&e, &u, t as usize) / scale
            } else {
                corr(&u, &e, (-t) as usize) / scale
            }
        })
        .collect();
    let p: f64 = (0..=max_lag)
        .map(|k| {
            let w = 1.0 - k as f64 / (max_lag as f64 + 1.0);
            let term = w * autocorrelation[k] * input_auto[k];
            if k == 0 { term } else { 2.0 * term }
        })
        .sum::<f64>()
        .max(0.0);
    let autocorrelation_bound = RESIDUAL_CONFIDENCE_Z / nf.sqrt();
    let cross_correlation_bound = RESIDUAL_CONFIDENCE_Z * (p / nf).sqrt();
    let autocorrelation_outside = autocorrelation[1..]
        .iter()
        .filter(|r| r.abs() > autocorrelation_bound)
        .count();
    let cross_correlation_outside = cross_correlation[max_lag..]
        .iter()
        .filter(|r| r.abs() > cross_correlation_bound)
        .count();
    Some(ResidualAnalysis {
        samples: n,
        autocorrelation,
        autocorrelation_bound,
        cross_correlation_lags,
        cross_correlation,
        cross_correlation_bound,
        autocorrelation_outside,
        cross_correlation_outside,
        white: autocorrelation_outside == 0,
        independent: cross_correlation_outside == 0,
    })
}

/// What [`validate`] computes besides the fits.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ValidationSettings {
    /// Residual lags M.
    pub residual_lags: usize,
    /// Keep the model traces.
    pub keep_traces: bool,
}

/// Compares the model `fit` (its G(z) and friction term) with `segment`.
pub fn validate(
    fit: &FittedModel,
    segment: &Segment<'_>,
    role: Role,
    settings: ValidationSettings,
) -> Result<ExperimentValidation> {
    let plant = &fit.plant;
    let t = plant.sample_time_s();
    let (y, u) = (segment.output_counts, segment.input_v);
    let n = y.len();
    let c = fit.friction_coefficient();
    let disturbance: Vec<f64> = fit
        .structure
        .friction
        .regressor(y)
        .map(|w| w.iter().map(|w| c * w).collect())
        .unwrap_or_default();
    let form = lag_form(plant)?;
    let start = form.start(0).min(n);
    // Output error fitted its friction at the input (a Coulomb sign from the simulated
    // velocity): simulate it so.
    let input_side =
        fit.method == Method::OutputError && fit.structure.friction != FrictionTerm::None;
    let friction = (fit.structure.friction, fit.friction_input_v(), y);
    let simulated = if input_side {
        simulate_input_friction(&form, y, u, friction, start, Simulated::Position)
    } else {
        simulate(&form, y, u, &disturbance, start)
    };
    let predicted = match fit.method {
        Method::Arx => predict_one_step(&form, y, u, &disturbance, start),
        Method::OutputError => simulated.clone(),
    };
    let (vform, _) = velocity_model(plant)?;
    let dy: Vec<f64> = (0..n)
        .map(|k| if k == 0 { 0.0 } else { y[k] - y[k - 1] })
        .collect();
    let vstart = vform.start(1).min(n);
    let dv = if input_side {
        simulate_input_friction(&vform, &dy, u, friction, vstart, Simulated::Velocity)
    } else {
        simulate(&vform, &dy, u, &disturbance, vstart)
    };
    let velocity: Vec<f64> = dv.iter().skip(1).map(|d| d / t).collect();
    let measured_velocity: Vec<f64> = dy.iter().skip(1).map(|d| d / t).collect();
    let vfrom = vstart.max(1) - 1;
    let residual: Vec<f64> = (start..n).map(|k| y[k] - predicted[k]).collect();
    let step = step_comparison(u, &measured_velocity, &velocity);
    Ok(ExperimentValidation {
        experiment: segment.experiment.to_string(),
        role,
        first_sample: segment.first_sample,
        samples: n,
        free_from_sample: start,
        prediction_fit_pct: fit_percent(&y[start..], &predicted[start..]),
        simulation_fit_pct: fit_percent(&y[start..], &simulated[start..]),
        velocity_fit_pct: fit_percent(
            measured_velocity.get(vfrom..).unwrap_or(&[]),
            velocity.get(vfrom..).unwrap_or(&[]),
        ),
        step,
        residuals: residual_analysis(&residual, &u[start..], settings.residual_lags),
        traces: settings.keep_traces.then_some(ModelTraces {
            simulated_counts: simulated,
            predicted_counts: predicted,
            velocity_counts_per_s: velocity,
        }),
    })
}

/// The step in `u`: (sample, size) for a constant non-zero input (a step at 0) or one jump.
pub fn detect_step(u: &[f64]) -> Option<(usize, f64)> {
    let first = *u.first()?;
    let jumps: Vec<usize> = (1..u.len()).filter(|&k| u[k] != u[k - 1]).collect();
    match jumps.as_slice() {
        [] if first != 0.0 => Some((0, first)),
        [k] => Some((*k, u[*k] - first)),
        _ => None,
    }
}

fn step_comparison(
    u: &[f64],
    measured_velocity: &[f64],
    model_velocity: &[f64],
) -> Option<StepComparison> {
    let (step_sample, amplitude_v) = detect_step(u)?;
    let n = measured_velocity.len();
    let tail = (n / 10).max(5).min(n);
    if tail == 0 {
        return None;
    }
    let mean = |v: &[f64]| v[n - tail..].iter().sum::<f64>() / tail as f64;
    let measured = mean(measured_velocity);
    let model = mean(model_velocity);
    Some(StepComparison {
        step_sample,
        amplitude_v,
        measured_final_velocity_counts_per_s: measured,
        model_final_velocity_counts_per_s: model,
        final_velocity_error_pct: (measured != 0.0).then(|| 100.0 * (model / measured - 1.0)),
    })
}

/// The measured traces of every experiment, unless `traces` is [`Traces::Off`].
pub(super) fn measured_traces(
    set: &crate::data::ExperimentSet,
    traces: Traces,
) -> Vec<MeasuredTraces> {
    if traces == Traces::Off {
        return Vec::new();
    }
    let t = set.sample_time_s();
    set.experiments()
        .iter()
        .map(|e| experiment_traces(e, t))
        .collect()
}

fn experiment_traces(e: &crate::data::Experiment, sample_time_s: f64) -> MeasuredTraces {
    let y = e.output_counts();
    let t = e.time_s();
    MeasuredTraces {
        experiment: e.name().to_string(),
        time_s: t.to_vec(),
        input_v: e.input_v().to_vec(),
        output_counts: y.to_vec(),
        velocity_time_s: t[1..].to_vec(),
        velocity_counts_per_s: y
            .windows(2)
            .map(|w| (w[1] - w[0]) / sample_time_s)
            .collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lti::time_response::forced_response;

    #[test]
    fn velocity_model_of_an_exact_integrator_is_the_lag() {
        // G = ZOH(G1) = N/((z−1)(z−e)); the velocity model is N/(z (z − e)).
        let g = crate::brief::g1_zoh(0.04).unwrap();
        let (v, p) = velocity_model(&g).unwrap();
        let e = (-0.4f64 * 0.04).exp();
        assert!((p.unwrap() - 1.0).abs() < 1e-12);
        assert_eq!(v.a.len(), 1);
        assert!((v.a[0] - e).abs() < 1e-12, "{:?}", v.a);
        // Simulating it on Δy from rest reproduces Δy exactly.
        let u: Vec<f64> = (0..50).map(|k| ((k % 7) as f64 - 3.0) / 3.0).collect();
        let y = forced_response(&g, &u).unwrap().output;
        let dy: Vec<f64> = (0..50)
            .map(|k| if k == 0 { 0.0 } else { y[k] - y[k - 1] })
            .collect();
        let sim = simulate(&v, &dy, &u, &[], v.start(1));
        for k in 1..50 {
            assert!((sim[k] - dy[k]).abs() < 1e-9 * (1.0 + dy[k].abs()));
        }
    }

    #[test]
    fn white_residuals_pass_and_correlated_ones_fail() {
        // A deterministic pseudo-random white sequence (LCG) and an input independent of it.
        let mut x: u64 = 12345;
        let mut next = || {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (x >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let e: Vec<f64> = (0..2000).map(|_| next()).collect();
        let u: Vec<f64> = (0..2000).map(|_| next()).collect();
        let a = residual_analysis(&e, &u, 25).unwrap();
        assert!((a.autocorrelation[0] - 1.0).abs() < 1e-15);
        // 99 % bounds over 25 lags: a few outside would be unusual; none expected at this seed.
        assert!(
            a.autocorrelation_outside <= 1 && a.cross_correlation_outside <= 1,
            "{a:?}"
        );
        // A residual that is the input delayed by 3 samples fails independence at lag 3.
        let e3: Vec<f64> = (0..2000)
            .map(|k| if k >= 3 { u[k - 3] } else { 0.0 })
            .collect();
        let b = residual_analysis(&e3, &u, 25).unwrap();
        assert!(!b.independent);
        let lag3 = b.cross_correlation[25 + 3];
        assert!(lag3 > 0.99, "{lag3}");
        // A moving-average residual fails whiteness at lag 1: r(1) = 0.5 for e(k) + e(k−1).
        let ma: Vec<f64> = (0..2000)
            .map(|k| e[k] + if k > 0 { e[k - 1] } else { 0.0 })
            .collect();
        let c = residual_analysis(&ma, &u, 25).unwrap();
        assert!(!c.white && (c.autocorrelation[1] - 0.5).abs() < 0.05);
    }

    #[test]
    fn steps_are_detected() {
        assert_eq!(detect_step(&[1.5; 10]), Some((0, 1.5)));
        assert_eq!(detect_step(&[0.0, 0.0, 1.5, 1.5]), Some((2, 1.5)));
        assert_eq!(detect_step(&[0.0; 4]), None);
        assert_eq!(detect_step(&[0.0, 1.0, 0.0]), None);
    }
}
