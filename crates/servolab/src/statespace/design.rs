//! The state-space design: state feedback (pole placement or LQR), optional integral action,
//! reference input and estimator, in one [`Design`] from one [`DesignSpec`].
//!
//! Integral action augments the state with x_I(k+1) = x_I(k) + y(k) − r(k) (`docs/domain.md`): the
//! augmented system is z = [x; x_I], Φa = [[Φ, 0], [H, 1]], Γa = [Γ; 0], and the gain [K, Ki] is
//! placed (n + 1 poles) or found by `dlqr` (n + 1 weights, the integrator's last), with
//! anti-windup by conditional integration ([`AntiWindup`]). The reference then enters through the
//! integrator alone in the N̄ form, u = −K x̂ − Ki x_I (adding N̄ r as well puts a zero in the
//! closed loop: about 33 % step overshoot for ζ = 0.8 poles on G1, against none this way), and
//! through the reference's states in the trajectory form, u = u_ff − K (x̂ − x_r) − Ki x_I (the
//! integrator then only removes what the feed-forward leaves).

use nalgebra::{DMatrix, DVector};
use serde::Serialize;

use crate::error::{Error, Result};
use crate::statespace::analysis::{
    RankReport, controllability_matrix, observability_matrix, rank_report,
};
use crate::statespace::estimator::{
    EstimatorDesign, EstimatorKind, EstimatorSource, design_estimator,
};
use crate::statespace::place::{PlacementMethod, PoleSpec, place, z_plane_poles};
use crate::statespace::reference::{RampStates, nbar, ramp_states};
use crate::statespace::riccati::dlqr;
use crate::statespace::{ComplexValue, StateSpace, eigenvalues};

/// How the state-feedback gain is chosen.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum FeedbackSpec {
    /// Place the closed-loop poles (n of them, n + 1 with integral action).
    Poles(Vec<PoleSpec>),
    /// `dlqr` with Q = diag(state_weights) (n, or n + 1 with the integrator's last) and R.
    Lqr {
        /// The diagonal of Q.
        state_weights: Vec<f64>,
        /// R, 1/V².
        command_weight: f64,
    },
}

/// How the reference enters.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Feedforward {
    /// u = −K x̂ + N̄ r.
    Nbar,
    /// u = u_ff − K (x̂ − x_r) with the reference's states (see [`crate::statespace::reference`]).
    Trajectory,
}

/// What keeps the integrator from winding up while the command is clipped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AntiWindup {
    /// Conditional integration: the error of a sample whose command was clipped is not
    /// integrated (the integrator holds while the actuator is at its limit).
    ConditionalIntegration,
    /// None: the integrator always integrates (to show windup).
    None,
}

/// The estimator part of a specification.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct EstimatorSpec {
    /// Which estimator.
    pub kind: EstimatorKind,
    /// Its gain's source (ignored for [`EstimatorKind::None`]).
    pub source: EstimatorSource,
}

/// Everything a state-space design is asked for.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct DesignSpec {
    /// The state feedback.
    pub feedback: FeedbackSpec,
    /// The placement method (for the gain and the estimator).
    pub method: PlacementMethod,
    /// The estimator.
    pub estimator: EstimatorSpec,
    /// Integral action, with its anti-windup, or none.
    pub integral: Option<AntiWindup>,
    /// How the reference enters.
    pub feedforward: Feedforward,
    /// Friction feed-forward level, volts (the Coulomb friction as a command), or none.
    pub friction_feedforward_v: Option<f64>,
}

impl Default for DesignSpec {
    /// ζ = 0.7, ωn = 10 rad/s, the robust placement, no estimator, N̄, no integral or friction
    /// feed-forward.
    fn default() -> Self {
        DesignSpec {
            feedback: FeedbackSpec::Poles(vec![PoleSpec::DampingFrequency {
                zeta: 0.7,
                wn_rad_s: 10.0,
            }]),
            method: PlacementMethod::OrthogonalHessenberg,
            estimator: EstimatorSpec {
                kind: EstimatorKind::None,
                source: EstimatorSource::Poles { poles: Vec::new() },
            },
            integral: None,
            feedforward: Feedforward::Nbar,
            friction_feedforward_v: None,
        }
    }
}

/// A finished state-space design.
#[derive(Debug, Clone, PartialEq)]
pub struct Design {
    /// The design model.
    pub plant: StateSpace,
    /// K (u = −K x̂ + …).
    pub gain: DVector<f64>,
    /// Ki of the integral action, with its anti-windup.
    pub integral: Option<(f64, AntiWindup)>,
    /// Nx, Nu, Nv, Nc.
    pub ramp: RampStates,
    /// N̄ = Nu + K Nx.
    pub nbar: f64,
    /// How the reference enters.
    pub feedforward: Feedforward,
    /// Friction feed-forward level, volts.
    pub friction_feedforward_v: Option<f64>,
    /// The estimator, if any.
    pub estimator: Option<EstimatorDesign>,
    /// The closed-loop poles of the state feedback (with the integrator's).
    pub closed_loop_poles: Vec<ComplexValue>,
    /// The Riccati residual of an LQR design.
    pub riccati_relative_residual: Option<f64>,
    /// Rank and condition of the controllability matrix.
    pub controllability: RankReport,
    /// Rank and condition of the observability matrix.
    pub observability: RankReport,
}

/// The augmented system z = [x; x_I] of integral action.
pub fn augmented_with_integrator(system: &StateSpace) -> Result<StateSpace> {
    let n = system.order();
    let mut phi = DMatrix::zeros(n + 1, n + 1);
    phi.view_mut((0, 0), (n, n)).copy_from(&system.phi);
    phi.view_mut((n, 0), (1, n))
        .copy_from(&system.h.transpose());
    phi[(n, n)] = 1.0;
    let mut gamma = DVector::zeros(n + 1);
    gamma.rows_mut(0, n).copy_from(&system.gamma);
    let mut h = DVector::zeros(n + 1);
    h.rows_mut(0, n).copy_from(&system.h);
    let mut names = system.state_names.clone();
    names.push("integral of y − r (counts·samples)".into());
    StateSpace::new(phi, gamma, h, system.sample_time_s, names)
}

/// Designs the controller `spec` asks for on `plant`.
pub fn design(plant: &StateSpace, spec: &DesignSpec) -> Result<Design> {
    let controllability = rank_report(&controllability_matrix(&plant.phi, &plant.gamma));
    let observability = rank_report(&observability_matrix(&plant.phi, &plant.h));
    let feedback_system = match spec.integral {
        Some(_) => augmented_with_integrator(plant)?,
        None => plant.clone(),
    };
    let (full_gain, riccati_relative_residual) = feedback_gain(&feedback_system, spec)?;
    let n = plant.order();
    let gain = full_gain.rows(0, n).into_owned();
    let integral = spec.integral.map(|aw| (full_gain[n], aw));
    let closed = &feedback_system.phi - &feedback_system.gamma * full_gain.transpose();
    let ramp = ramp_states(plant)?;
    if let Some(level) = spec.friction_feedforward_v
        && !(level.is_finite() && level >= 0.0)
    {
        return Err(Error::OutOfRange {
            name: "friction feed-forward (V)".into(),
            value: level,
            expected: "a finite level of zero or more volts".into(),
        });
    }
    let estimator = match spec.estimator.kind {
        EstimatorKind::None => None,
        kind => Some(design_estimator(
            plant,
            kind,
            &spec.estimator.source,
            spec.method,
        )?),
    };
    Ok(Design {
        plant: plant.clone(),
        nbar: nbar(&ramp, &gain),
        gain,
        integral,
        ramp,
        feedforward: spec.feedforward,
        friction_feedforward_v: spec.friction_feedforward_v,
        estimator,
        closed_loop_poles: eigenvalues(&closed)?.into_iter().map(Into::into).collect(),
        riccati_relative_residual,
        controllability,
        observability,
    })
}

fn feedback_gain(system: &StateSpace, spec: &DesignSpec) -> Result<(DVector<f64>, Option<f64>)> {
    match &spec.feedback {
        FeedbackSpec::Poles(poles) => {
            let z = z_plane_poles(poles, system.sample_time_s)?;
            if z.len() != system.order() {
                return Err(Error::StateSpaceDesign {
                    reason: format!(
                        "{} closed-loop poles were given for {} states{}; give exactly {} (a ζ/ωn \
                         pair counts as two, a real s- or z-plane point as one)",
                        z.len(),
                        system.order(),
                        if spec.integral.is_some() {
                            " (the plant's and the integrator)"
                        } else {
                            ""
                        },
                        system.order()
                    ),
                });
            }
            let placed = place(system, &z, spec.method)?;
            Ok((DVector::from_vec(placed.gain), None))
        }
        FeedbackSpec::Lqr {
            state_weights,
            command_weight,
        } => {
            if state_weights.len() != system.order() {
                return Err(Error::StateSpaceDesign {
                    reason: format!(
                        "{} state weights were given for {} states{}; give one per state",
                        state_weights.len(),
                        system.order(),
                        if spec.integral.is_some() {
                            " (the integrator's last)"
                        } else {
                            ""
                        }
                    ),
                });
            }
            let q = DMatrix::from_diagonal(&DVector::from_vec(state_weights.clone()));
            let regulator = dlqr(system, &q, *command_weight)?;
            Ok((regulator.gain, Some(regulator.riccati.relative_residual)))
        }
    }
}
