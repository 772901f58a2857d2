//! Time responses of discrete systems (step, impulse, forced) and step-response metrics.
//!
//! All responses start from rest (zero initial conditions) and are computed by the difference
//! equation of G(z). The impulse response is the response to the unit *pulse* δ(k) (the Markov
//! parameters, as scipy's `dimpulse`), not MATLAB's pulse of area one.
//!
//! [`step_analysis`] (MATLAB `stepinfo`) says explicitly what kind of step response a system has:
//!
//! - [`StepBehaviour::Settling`]: every pole inside the unit circle; the final value is the exact
//!   DC gain times the step amplitude, and [`StepMetrics`] are defined as
//!   - *rise time*: from the first crossing of 10 % to the first crossing of 90 % of the final
//!     value, with linear interpolation between samples;
//!   - *settling time*: the first sample instant after which the response stays within ±2 % of
//!     the final value (the window is long enough for the slowest pole to decay to 1e-6);
//!   - *overshoot*: how far the response goes beyond the final value, in % of it (0 if never);
//!   - *undershoot*: how far it first goes the wrong way, in % of the final value;
//!   - *peak*: the largest |y| and the time it occurs.
//!
//!   A zero final value leaves rise time and overshoot undefined (`None`).
//! - [`StepBehaviour::Integrating`]: one pole at z = 1 and the others inside; the response ends
//!   as a ramp whose slope (output units per second) is reported. There is no final value.
//! - [`StepBehaviour::NotConvergent`]: a pole outside the unit circle, a repeated pole at
//!   z = 1 or a pole elsewhere on the circle.
//!
//! ```
//! use servolab::lti::TransferFunction;
//! use servolab::lti::time_response::{step_analysis, StepBehaviour};
//! let g = TransferFunction::discrete(&[0.5], &[1.0, -0.5], 0.1).unwrap(); // DC gain 1
//! let a = step_analysis(&g, 1.0).unwrap();
//! let StepBehaviour::Settling(m) = a.behaviour else { panic!() };
//! assert!((m.final_value - 1.0).abs() < 1e-15);
//! assert_eq!(m.overshoot_percent, Some(0.0));
//! ```

use serde::Serialize;

use crate::error::{Error, Result};
use crate::lti::{DcGain, Discrete, TransferFunction, split_roots_at};

/// A sampled response: times and output values.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TimeResponse {
    /// Sample instants k·T in seconds, starting at 0.
    pub time_s: Vec<f64>,
    /// The output at those instants.
    pub output: Vec<f64>,
}

/// Step-response figures of a settling system (definitions in the module doc).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StepMetrics {
    /// The final value (DC gain × amplitude).
    pub final_value: f64,
    /// 10–90 % rise time in seconds; `None` for a zero final value.
    pub rise_time_s: Option<f64>,
    /// 2 % settling time in seconds.
    pub settling_time_s: f64,
    /// Overshoot in % of the final value; `None` for a zero final value.
    pub overshoot_percent: Option<f64>,
    /// Initial wrong-way excursion in % of the final value; `None` for a zero final value.
    pub undershoot_percent: Option<f64>,
    /// The largest |y|.
    pub peak: f64,
    /// When the peak occurs, in seconds.
    pub peak_time_s: f64,
}

/// What kind of step response a system has.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum StepBehaviour {
    /// Converges to a final value.
    Settling(StepMetrics),
    /// Ends as a ramp: one integrator, other poles stable.
    Integrating {
        /// Slope of the final ramp, output units per second.
        ramp_rate_per_s: f64,
    },
    /// Grows without bound or oscillates for ever.
    NotConvergent {
        /// The largest pole magnitude.
        spectral_radius: f64,
    },
}

/// A step response with its classification.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StepAnalysis {
    /// Step amplitude used.
    pub amplitude: f64,
    /// The response (long enough to settle, or 100 samples for a system that does not).
    pub response: TimeResponse,
    /// Settling, integrating or not convergent.
    pub behaviour: StepBehaviour,
}

/// The response to `input` from rest (MATLAB `lsim`).
///
/// An output that overflows (an unstable system over a long window) is an error, not `inf`.
#[doc(alias = "lsim")]
pub fn forced_response(system: &TransferFunction<Discrete>, input: &[f64]) -> Result<TimeResponse> {
    Error::check_finite("input signal", input)?;
    let n = system.order();
    let beta = system.numerator().descending_padded(n + 1);
    let alpha = system.denominator().descending(); // monic: alpha[0] = 1
    let mut output = Vec::with_capacity(input.len());
    for k in 0..input.len() {
        let mut y = 0.0;
        for i in 0..=n.min(k) {
            y += beta[i] * input[k - i];
        }
        for i in 1..=n.min(k) {
            y -= alpha[i] * output[k - i];
        }
        if !y.is_finite() {
            return Err(Error::Numerical {
                operation: "forced response".into(),
                reason: format!("the output overflowed at sample {k}: the system is unstable"),
            });
        }
        output.push(y);
    }
    let t = system.sample_time_s();
    Ok(TimeResponse {
        time_s: (0..input.len()).map(|k| k as f64 * t).collect(),
        output,
    })
}

/// The unit-step response over `samples` samples (MATLAB `step`).
///
/// ```
/// # use servolab::lti::TransferFunction;
/// # use servolab::lti::time_response::step_response;
/// let g = TransferFunction::discrete(&[1.0], &[1.0, -1.0], 0.04).unwrap(); // 1/(z-1)
/// assert_eq!(step_response(&g, 4).unwrap().output, vec![0.0, 1.0, 2.0, 3.0]);
/// ```
#[doc(alias = "step")]
pub fn step_response(system: &TransferFunction<Discrete>, samples: usize) -> Result<TimeResponse> {
    forced_response(system, &vec![1.0; samples])
}

/// The unit-pulse response over `samples` samples (scipy `dimpulse`).
#[doc(alias = "impulse")]
pub fn impulse_response(
    system: &TransferFunction<Discrete>,
    samples: usize,
) -> Result<TimeResponse> {
    let mut u = vec![0.0; samples];
    if let Some(first) = u.first_mut() {
        *first = 1.0;
    }
    forced_response(system, &u)
}

/// The step response of amplitude `amplitude` and its classification (MATLAB `stepinfo`).
///
/// # Errors
/// A non-finite amplitude, or a response that overflows.
#[doc(alias = "stepinfo")]
pub fn step_analysis(system: &TransferFunction<Discrete>, amplitude: f64) -> Result<StepAnalysis> {
    Error::check_finite("step amplitude", &[amplitude])?;
    let poles = system.poles()?;
    let (at_one, rest) = split_roots_at(system.denominator(), 1.0);
    let rest_radius = rest.roots()?.iter().map(|p| p.norm()).fold(0.0, f64::max);
    let radius = poles.iter().map(|p| p.norm()).fold(0.0, f64::max);
    let t = system.sample_time_s();
    match (system.dc_gain(), at_one) {
        (DcGain::Finite { gain }, _) if radius < 1.0 - 1e-12 => {
            let samples = settling_window(radius);
            let mut response = step_response(system, samples)?;
            response.output.iter_mut().for_each(|y| *y *= amplitude);
            let metrics = step_metrics(&response, gain * amplitude);
            Ok(StepAnalysis {
                amplitude,
                response,
                behaviour: StepBehaviour::Settling(metrics),
            })
        }
        (DcGain::Infinite { integrators: 1 }, 1) if rest_radius < 1.0 - 1e-12 => {
            let residue = system.numerator().eval(1.0) / rest.eval(1.0);
            let mut response = step_response(system, 100)?;
            response.output.iter_mut().for_each(|y| *y *= amplitude);
            Ok(StepAnalysis {
                amplitude,
                response,
                behaviour: StepBehaviour::Integrating {
                    ramp_rate_per_s: amplitude * residue / t,
                },
            })
        }
        _ => {
            let mut response = step_response(system, 100)?;
            response.output.iter_mut().for_each(|y| *y *= amplitude);
            Ok(StepAnalysis {
                amplitude,
                response,
                behaviour: StepBehaviour::NotConvergent {
                    spectral_radius: radius,
                },
            })
        }
    }
}

/// Samples needed for a mode of magnitude `radius` to decay to 1e-6 (at least 50, at most 200 000).
fn settling_window(radius: f64) -> usize {
    if radius <= 0.0 {
        return 50;
    }
    let n = (1e-6f64.ln() / radius.ln()).ceil();
    (n as usize).clamp(50, 200_000)
}

fn step_metrics(response: &TimeResponse, final_value: f64) -> StepMetrics {
    let y = &response.output;
    let t = &response.time_s;
    let (peak_index, peak) =
        y.iter()
            .enumerate()
            .map(|(i, v)| (i, v.abs()))
            .fold(
                (0, 0.0),
                |best, cur| if cur.1 > best.1 { cur } else { best },
            );
    let band = 0.02 * final_value.abs();
    let settle_index = y
        .iter()
        .rposition(|v| (v - final_value).abs() > band)
        .map_or(0, |i| i + 1)
        .min(y.len().saturating_sub(1));
    let (rise, over, under) = if final_value == 0.0 {
        (None, None, None)
    } else {
        let sign = final_value.signum();
        let normalized: Vec<f64> = y.iter().map(|v| v * sign / final_value.abs()).collect();
        let rise = match (
            crossing_time(&normalized, t, 0.1),
            crossing_time(&normalized, t, 0.9),
        ) {
            (Some(a), Some(b)) => Some(b - a),
            _ => None,
        };
        let max = normalized.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let min = normalized.iter().copied().fold(f64::INFINITY, f64::min);
        (
            rise,
            Some(((max - 1.0) * 100.0).max(0.0)),
            Some((-min * 100.0).max(0.0)),
        )
    };
    StepMetrics {
        final_value,
        rise_time_s: rise,
        settling_time_s: t[settle_index],
        overshoot_percent: over,
        undershoot_percent: under,
        peak,
        peak_time_s: t[peak_index],
    }
}

/// First time the (normalized, rising) signal reaches `level`, interpolated between samples.
fn crossing_time(y: &[f64], t: &[f64], level: f64) -> Option<f64> {
    let i = y.iter().position(|&v| v >= level)?;
    if i == 0 {
        return Some(t[0]);
    }
    let (y0, y1) = (y[i - 1], y[i]);
    Some(t[i - 1] + (level - y0) / (y1 - y0) * (t[i] - t[i - 1]))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_order_metrics_in_closed_form() {
        // y(k) = 1 - p^k for G = (1-p)/(z-p), from y(0) = 0.
        let p: f64 = 0.8;
        let g = TransferFunction::discrete(&[1.0 - p], &[1.0, -p], 0.1).unwrap();
        let a = step_analysis(&g, 2.0).unwrap();
        let StepBehaviour::Settling(m) = a.behaviour else {
            panic!("{:?}", a.behaviour)
        };
        assert!((m.final_value - 2.0).abs() < 1e-14);
        // y(k) = 2(1 - p^k): within 2 % from the first k with p^k ≤ 0.02.
        let k_settle = (0.02f64.ln() / p.ln()).ceil();
        assert!((m.settling_time_s - k_settle * 0.1).abs() < 1e-12);
        assert_eq!(m.overshoot_percent, Some(0.0));
        // 10 %: 1 - p^(k-1) = 0.1 between samples; interpolated rise time is positive and finite.
        assert!(m.rise_time_s.unwrap() > 0.0);
    }

    #[test]
    fn second_order_overshoot_matches_peak_of_sampled_response() {
        // Poles 0.9 ± 0.3i, unit DC gain.
        let den = [1.0, -1.8, 0.9];
        let dc = 1.0 - 1.8 + 0.9;
        let g = TransferFunction::discrete(&[dc], &den, 0.05).unwrap();
        let a = step_analysis(&g, 1.0).unwrap();
        let StepBehaviour::Settling(m) = a.behaviour else {
            panic!()
        };
        let max = a.response.output.iter().copied().fold(0.0, f64::max);
        assert!((m.overshoot_percent.unwrap() - (max - 1.0) * 100.0).abs() < 1e-12);
        assert!(m.overshoot_percent.unwrap() > 10.0);
    }

    #[test]
    fn integrator_is_reported_as_ramp() {
        // 0.2 (z+1) / ((z-1)(z-0.5)): residue at 1 is 0.2·2/0.5 = 0.8 per sample.
        let g = TransferFunction::discrete(&[0.2, 0.2], &[1.0, -1.5, 0.5], 0.04).unwrap();
        let a = step_analysis(&g, 1.5).unwrap();
        let StepBehaviour::Integrating { ramp_rate_per_s } = a.behaviour else {
            panic!()
        };
        assert!((ramp_rate_per_s - 1.5 * 0.8 / 0.04).abs() < 1e-9);
        // The sampled slope tends to the same value.
        let y = &a.response.output;
        let slope = (y[99] - y[98]) / 0.04;
        assert!((slope - ramp_rate_per_s).abs() < 1e-6 * ramp_rate_per_s);
    }

    #[test]
    fn unstable_is_not_convergent() {
        let g = TransferFunction::discrete(&[1.0], &[1.0, -1.1], 0.04).unwrap();
        let a = step_analysis(&g, 1.0).unwrap();
        assert!(matches!(a.behaviour, StepBehaviour::NotConvergent { .. }));
        let double = TransferFunction::discrete(&[1.0], &[1.0, -2.0, 1.0], 0.04).unwrap();
        assert!(matches!(
            step_analysis(&double, 1.0).unwrap().behaviour,
            StepBehaviour::NotConvergent { .. }
        ));
    }

    #[test]
    fn overflow_is_an_error_not_infinity() {
        let g = TransferFunction::discrete(&[1.0], &[1.0, -10.0], 1.0).unwrap();
        assert!(step_response(&g, 1000).is_err());
    }

    #[test]
    fn impulse_is_markov_parameters() {
        // (z + 0.5)/(z² - 0.25): h = [0, 1, 0.5, 0.25, 0.125]
        let g = TransferFunction::discrete(&[1.0, 0.5], &[1.0, 0.0, -0.25], 1.0).unwrap();
        let h = impulse_response(&g, 5).unwrap().output;
        assert_eq!(h, vec![0.0, 1.0, 0.5, 0.25, 0.125]);
    }
}
