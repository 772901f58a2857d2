//! The brief's loop with a state-space controller on a linear state-space plant.
//!
//! Per sample k: y(k) = H x(k); the controller gives v(k) (from y, or from x itself when it has
//! no estimator); u(k) = clip(v(k), ±limit); x(k+1) = Φ x(k) + Γ u(k). The plant may differ from
//! the design model (e.g. the design on G1 run on G1 with the beam mode). The figures are
//! [`LoopMetrics`] over the reference, the same sums as Part I's loop; the estimator error
//! x(k) − x̂(k) is recorded when the plant has the design model's states.

use nalgebra::DVector;
use serde::Serialize;

use crate::error::{Error, Result};
use crate::simulate::LoopController;
use crate::simulate::{LoopMetrics, LoopSamples};
use crate::statespace::StateSpace;
use crate::statespace::controller::StateSpaceController;

/// Options of a linear state-space simulation.
#[derive(Debug, Clone, PartialEq)]
pub struct SimulationOptions {
    /// The command limit, ± volts (the brief's 4 V).
    pub command_limit_v: f64,
    /// The plant's state at sample 0 (zeros when `None`).
    pub initial_state: Option<Vec<f64>>,
}

impl Default for SimulationOptions {
    fn default() -> Self {
        SimulationOptions {
            command_limit_v: 4.0,
            initial_state: None,
        }
    }
}

/// A finished run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SimulationRun {
    /// RMS error, peak |v| and |u|, saturation, chatter.
    pub metrics: LoopMetrics,
    /// Per-sample t, r, y, e, v, u.
    pub samples: LoopSamples,
    /// x(k) − x̂(k) per sample (rows: samples), when the plant has the design model's states
    /// and the controller has an estimator.
    pub estimator_error: Option<Vec<Vec<f64>>>,
}

/// Runs `controller` on `plant` over `reference_counts`.
pub fn simulate(
    plant: &StateSpace,
    controller: &StateSpaceController,
    reference_counts: &[f64],
    options: &SimulationOptions,
) -> Result<SimulationRun> {
    let limit = options.command_limit_v;
    if !(limit.is_finite() && limit > 0.0) {
        return Err(Error::OutOfRange {
            name: "command limit (V)".into(),
            value: limit,
            expected: "a finite number above zero".into(),
        });
    }
    Error::check_finite("reference", reference_counts)?;
    let design = controller.design();
    let same_states = plant.order() == design.plant.order();
    let full_state = design.estimator.is_none();
    if full_state && !same_states {
        return Err(Error::StateSpaceDesign {
            reason: format!(
                "full-state feedback needs the plant's state, but the plant has {} states and \
                 the design model {}; add an estimator",
                plant.order(),
                design.plant.order()
            ),
        });
    }
    let mut x = initial_state(plant, options)?;
    let mut state = controller.start();
    let n = reference_counts.len();
    let t = plant.sample_time_s;
    let mut s = LoopSamples {
        time_s: (0..n).map(|k| k as f64 * t).collect(),
        reference_counts: reference_counts.to_vec(),
        output_counts: Vec::with_capacity(n),
        error_counts: Vec::with_capacity(n),
        unclipped_command_v: Vec::with_capacity(n),
        command_v: Vec::with_capacity(n),
    };
    let mut estimator_error = (same_states && !full_state).then(Vec::new);
    let mut applied = 0.0;
    for (k, &r) in reference_counts.iter().enumerate() {
        let y = plant.h.dot(&x);
        let v = if full_state {
            controller.command_from_state(&mut state, k, r, y, applied, &x)
        } else {
            controller.command(&mut state, k, r, y, applied)
        };
        if !(v.is_finite() && y.is_finite() && y.abs() < 1e12) {
            return Err(Error::Numerical {
                operation: "state-space simulation".into(),
                reason: format!(
                    "the loop diverged at sample {k}; the closed loop is unstable on this plant \
                     (slow the poles or add an estimator that matches the plant)"
                ),
            });
        }
        if let Some(errors) = estimator_error.as_mut() {
            errors.push((&x - &state.estimate).iter().copied().collect());
        }
        applied = v.clamp(-limit, limit);
        x = &plant.phi * &x + &plant.gamma * applied;
        s.output_counts.push(y);
        s.error_counts.push(r - y);
        s.unclipped_command_v.push(v);
        s.command_v.push(applied);
    }
    let metrics =
        LoopMetrics::from_signals(&s.error_counts, &s.unclipped_command_v, &s.command_v, limit);
    Ok(SimulationRun {
        metrics,
        samples: s,
        estimator_error,
    })
}

fn initial_state(plant: &StateSpace, options: &SimulationOptions) -> Result<DVector<f64>> {
    match &options.initial_state {
        None => Ok(DVector::zeros(plant.order())),
        Some(x0) if x0.len() == plant.order() => {
            Error::check_finite("initial state", x0)?;
            Ok(DVector::from_column_slice(x0))
        }
        Some(x0) => Err(Error::StateSpaceDesign {
            reason: format!(
                "the initial state has {} values for a plant of {} states",
                x0.len(),
                plant.order()
            ),
        }),
    }
}
