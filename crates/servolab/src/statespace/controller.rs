//! The state-space design as a runnable discrete controller ([`LoopController`]).
//!
//! Per sample k, from r(k), y(k) and the applied (clipped) u(k − 1):
//! 1. the estimator gives x̂(k) (fed the applied command; [`crate::statespace::estimator`]);
//! 2. with integral action, x_I(k) = x_I(k − 1) + y(k − 1) − r(k − 1), skipped under
//!    conditional integration when v(k − 1) was clipped (the applied u(k − 1) differs from it);
//! 3. v(k) = N̄ r(k) − K x̂(k) (N̄ form), −K x̂(k) − Ki x_I(k) (N̄ form with integral action:
//!    the reference enters through the integrator alone, see [`crate::statespace::design`]) or
//!    u_ff(k) − K (x̂(k) − x_r(k)) − Ki x_I(k) (trajectory form), plus F·sign(ṙ(k)) with
//!    friction feed-forward.
//!
//! The trajectory form holds the reference it was built for (its x_r and u_ff are precomputed);
//! the r(k) passed to [`LoopController::command`] is used by N̄ and the integrator. A design with
//! no estimator needs the plant state, which only [`StateSpaceController::command_from_state`]
//! (the linear simulation) can give.

use nalgebra::DVector;

use crate::error::{Error, Result};
use crate::simulate::LoopController;
use crate::statespace::design::{AntiWindup, Design, Feedforward};
use crate::statespace::estimator::EstimatorState;
use crate::statespace::reference::{
    friction_feedforward, reference_states, trajectory_feedforward,
};
use crate::trajectory::Trajectory;

/// A state-space design ready to run on a reference.
#[derive(Debug, Clone, PartialEq)]
pub struct StateSpaceController {
    design: Design,
    /// x_r(k), k = 0 … N (trajectory form only).
    reference_states: Vec<DVector<f64>>,
    /// u_ff(k) plus friction feed-forward, volts.
    feedforward_v: Vec<f64>,
    initial_estimate: DVector<f64>,
}

/// The controller's memory between samples.
#[derive(Debug, Clone, PartialEq)]
pub struct ControllerState {
    estimator: Option<EstimatorState>,
    integral: f64,
    previous_error: f64,
    previous_command_v: f64,
    applied_prev: f64,
    started: bool,
    /// The last estimate x̂(k) (or the state given), for estimator-error figures.
    pub estimate: DVector<f64>,
}

impl StateSpaceController {
    /// Prepares `design` for `reference` (its positions and velocities).
    pub fn new(design: &Design, reference: &Trajectory) -> Result<Self> {
        let states = reference_states(
            &design.ramp,
            &reference.position_counts,
            &reference.velocity_counts_per_s,
        )?;
        let mut feedforward_v = match design.feedforward {
            Feedforward::Trajectory => trajectory_feedforward(&design.plant, &states),
            Feedforward::Nbar => vec![0.0; reference.len()],
        };
        if let Some(level) = design.friction_feedforward_v {
            let friction = friction_feedforward(level, &reference.velocity_counts_per_s);
            feedforward_v
                .iter_mut()
                .zip(friction)
                .for_each(|(u, f)| *u += f);
        }
        let n = design.plant.order();
        Ok(StateSpaceController {
            design: design.clone(),
            reference_states: states,
            feedforward_v,
            initial_estimate: DVector::zeros(n),
        })
    }

    /// The same controller with the estimator starting from x̂(0) = `estimate`.
    pub fn with_initial_estimate(mut self, estimate: &[f64]) -> Result<Self> {
        if estimate.len() != self.design.plant.order() {
            return Err(Error::StateSpaceDesign {
                reason: format!(
                    "the initial estimate has {} values for {} states",
                    estimate.len(),
                    self.design.plant.order()
                ),
            });
        }
        Error::check_finite("initial estimate", estimate)?;
        self.initial_estimate = DVector::from_column_slice(estimate);
        Ok(self)
    }

    /// The design it runs.
    pub fn design(&self) -> &Design {
        &self.design
    }

    /// v(k) given the plant state x(k) instead of an estimate (designs without an estimator).
    pub fn command_from_state(
        &self,
        state: &mut ControllerState,
        k: usize,
        r: f64,
        y: f64,
        applied_prev: f64,
        x: &DVector<f64>,
    ) -> f64 {
        state.applied_prev = applied_prev;
        state.estimate.copy_from(x);
        self.law(state, k, r, y)
    }

    fn law(&self, state: &mut ControllerState, k: usize, r: f64, y: f64) -> f64 {
        if let Some((_, anti_windup)) = self.design.integral {
            if state.started {
                self.integrate(state, anti_windup);
            }
            state.previous_error = y - r;
        }
        state.started = true;
        let d = &self.design;
        let feedback = match d.feedforward {
            Feedforward::Nbar if d.integral.is_some() => -d.gain.dot(&state.estimate),
            Feedforward::Nbar => d.nbar * r - d.gain.dot(&state.estimate),
            Feedforward::Trajectory => {
                let xr = &self.reference_states[k.min(self.reference_states.len() - 1)];
                -d.gain.dot(&(&state.estimate - xr))
            }
        };
        let ff = self.feedforward_v.get(k).copied().unwrap_or(0.0);
        let ki = d.integral.map_or(0.0, |(ki, _)| ki);
        let v = ff + feedback - ki * state.integral;
        state.previous_command_v = v;
        v
    }

    fn integrate(&self, state: &mut ControllerState, anti_windup: AntiWindup) {
        let clipped = state.previous_command_v != state.applied_prev;
        if anti_windup == AntiWindup::None || !clipped {
            state.integral += state.previous_error;
        }
    }
}

impl LoopController<f64> for StateSpaceController {
    type State = ControllerState;

    fn start(&self) -> ControllerState {
        ControllerState {
            estimator: self
                .design
                .estimator
                .as_ref()
                .map(|e| e.start(&self.initial_estimate)),
            integral: 0.0,
            previous_error: 0.0,
            previous_command_v: 0.0,
            applied_prev: 0.0,
            started: false,
            estimate: self.initial_estimate.clone(),
        }
    }

    /// With no estimator the state is unknown here: the law then runs on x̂ = x̂(0) (the kernel
    /// cannot give the plant state; use [`StateSpaceController::command_from_state`]).
    fn command(
        &self,
        state: &mut ControllerState,
        k: usize,
        r: f64,
        y: f64,
        applied_prev: f64,
    ) -> f64 {
        state.applied_prev = applied_prev;
        if let (Some(estimator), Some(memory)) = (&self.design.estimator, state.estimator.as_mut())
        {
            state.estimate = estimator.update(&self.design.plant, memory, y, applied_prev);
        }
        self.law(state, k, r, y)
    }
}
