//! State estimators: prediction, current and reduced order, with gains from desired estimator
//! poles or from the steady-state Kalman filter.
//!
//! Every estimator is fed the applied (clipped) command u(k − 1) and the measurement y(k) and
//! gives x̂(k) for the control law of sample k (`docs/domain.md`, Part II):
//! - prediction: x̂(k) = Φ x̂(k−1) + Γ u(k−1) + Lp (y(k−1) − H x̂(k−1)); error poles eig(Φ − Lp H);
//! - current: x̄(k) = Φ x̂(k−1) + Γ u(k−1), x̂(k) = x̄(k) + Lc (y(k) − H x̄(k)); error poles
//!   eig(Φ − Lc H Φ). Lp = Φ Lc relates the two forms (MATLAB `dlqe` returns Lc = M,
//!   python-control `dlqe` returns Lp = L);
//! - reduced order: in coordinates x' = T x whose first state is the measurement y = H x, the
//!   other states x_b are estimated by x̂_b(k) = Φbb x̂_b(k−1) + Φba y(k−1) + Γb u(k−1)
//!   plus Lr (y(k) − Φaa y(k−1) − Γa u(k−1) − Φab x̂_b(k−1)), error poles eig(Φbb − Lr Φab);
//!   then x̂ = T⁻¹ [y; x̂_b]. T takes the measured state first when H picks one state (as for
//!   the physical models), else H and an orthonormal complement.
//!
//! [`GainForm`] says which gain an [`EstimatorDesign`] holds; every output names it.

use nalgebra::{DMatrix, DVector};
use serde::Serialize;

use crate::error::{Error, Result};
use crate::statespace::place::{PlacementMethod, PoleSpec, place_observer, z_plane_poles};
use crate::statespace::riccati::{KalmanNoise, kalman};
use crate::statespace::{ComplexValue, StateSpace, eigenvalues};

/// Which estimator, if any.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EstimatorKind {
    /// None: the controller is given the plant state (simulation only).
    None,
    /// Prediction estimator.
    Prediction,
    /// Current estimator.
    Current,
    /// Reduced-order estimator of the unmeasured states.
    Reduced,
}

/// Where the estimator gain comes from.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
#[serde(tag = "source", rename_all = "snake_case")]
pub enum EstimatorSource {
    /// Desired estimator-error poles.
    Poles {
        /// The poles (n of them, n − 1 for the reduced-order estimator).
        poles: Vec<PoleSpec>,
    },
    /// The steady-state Kalman filter with these noise levels.
    Kalman {
        /// The noise levels.
        noise: KalmanNoise,
    },
}

/// Which gain a design holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GainForm {
    /// Lp of x̂(k+1) = Φx̂ + Γu + Lp(y − Hx̂) (python-control `dlqe`'s L).
    Prediction,
    /// Lc of x̂(k) = x̄(k) + Lc(y(k) − Hx̄(k)) (MATLAB `dlqe`'s M).
    Current,
    /// Lr of the reduced-order estimator.
    Reduced,
}

/// The reduced-order estimator's partition in coordinates x' = T x (measured state first).
#[derive(Debug, Clone, PartialEq)]
pub struct ReducedPartition {
    /// T (x' = T x; its first row is H).
    pub t: DMatrix<f64>,
    /// T⁻¹.
    pub t_inverse: DMatrix<f64>,
    /// Φ' = T Φ T⁻¹.
    pub phi: DMatrix<f64>,
    /// Γ' = T Γ.
    pub gamma: DVector<f64>,
}

/// A designed estimator.
#[derive(Debug, Clone, PartialEq)]
pub struct EstimatorDesign {
    /// The kind (never [`EstimatorKind::None`]).
    pub kind: EstimatorKind,
    /// Which gain `gain` is.
    pub form: GainForm,
    /// Lp, Lc or Lr.
    pub gain: DVector<f64>,
    /// The estimator-error poles achieved.
    pub poles: Vec<ComplexValue>,
    /// For the reduced-order estimator, its coordinates.
    pub reduced: Option<ReducedPartition>,
    /// The Kalman gains when the source was the Kalman filter (both forms).
    pub kalman: Option<crate::statespace::riccati::KalmanGains>,
}

/// Designs an estimator of `kind` for `system`.
pub fn design_estimator(
    system: &StateSpace,
    kind: EstimatorKind,
    source: &EstimatorSource,
    method: PlacementMethod,
) -> Result<EstimatorDesign> {
    crate::statespace::analysis::require_observable(system)?;
    match (kind, source) {
        (EstimatorKind::None, _) => Err(Error::StateSpaceDesign {
            reason: "no estimator was asked for".into(),
        }),
        (EstimatorKind::Reduced, EstimatorSource::Kalman { .. }) => Err(Error::StateSpaceDesign {
            reason: "the reduced-order estimator takes its gain from poles here; give \
                     estimator poles, or choose the current (Kalman) estimator"
                .into(),
        }),
        (EstimatorKind::Reduced, EstimatorSource::Poles { poles }) => {
            reduced_from_poles(system, poles, method)
        }
        (_, EstimatorSource::Poles { poles }) => full_from_poles(system, kind, poles, method),
        (_, EstimatorSource::Kalman { noise }) => full_from_kalman(system, kind, noise),
    }
}

fn full_from_poles(
    system: &StateSpace,
    kind: EstimatorKind,
    poles: &[PoleSpec],
    method: PlacementMethod,
) -> Result<EstimatorDesign> {
    let z = z_plane_poles(poles, system.sample_time_s)?;
    let gain = if kind == EstimatorKind::Prediction {
        DVector::from_vec(place_observer(system, &z, method)?.gain)
    } else {
        // eig(Φ − Lc H Φ): the observer problem of (Φ, HΦ).
        let dual = StateSpace {
            h: (system.h.transpose() * &system.phi).transpose(),
            ..system.clone()
        };
        DVector::from_vec(place_observer(&dual, &z, method)?.gain)
    };
    EstimatorDesign::from_gain(system, kind, gain, None, None)
}

fn full_from_kalman(
    system: &StateSpace,
    kind: EstimatorKind,
    noise: &KalmanNoise,
) -> Result<EstimatorDesign> {
    let k = kalman(system, noise)?;
    let gain = if kind == EstimatorKind::Prediction {
        DVector::from_vec(k.prediction_form_l.clone())
    } else {
        DVector::from_vec(k.current_form_m.clone())
    };
    EstimatorDesign::from_gain(system, kind, gain, None, Some(k))
}

impl EstimatorDesign {
    /// An estimator of `kind` with `gain` (its form follows from the kind; the reduced-order
    /// estimator needs its `reduced` coordinates); the error poles are computed from the gain.
    pub fn from_gain(
        system: &StateSpace,
        kind: EstimatorKind,
        gain: DVector<f64>,
        reduced: Option<ReducedPartition>,
        kalman: Option<crate::statespace::riccati::KalmanGains>,
    ) -> Result<Self> {
        let n = system.order();
        let (form, expected) = match kind {
            EstimatorKind::Prediction => (GainForm::Prediction, n),
            EstimatorKind::Current => (GainForm::Current, n),
            EstimatorKind::Reduced => (GainForm::Reduced, n.saturating_sub(1)),
            EstimatorKind::None => {
                return Err(Error::StateSpaceDesign {
                    reason: "no estimator was asked for".into(),
                });
            }
        };
        if gain.len() != expected {
            return Err(Error::StateSpaceDesign {
                reason: format!(
                    "the estimator gain has {} entries; this estimator needs {expected}",
                    gain.len()
                ),
            });
        }
        let error_matrix = match (form, &reduced) {
            (GainForm::Prediction, _) => &system.phi - &gain * system.h.transpose(),
            (GainForm::Current, _) => &system.phi - &gain * (system.h.transpose() * &system.phi),
            (GainForm::Reduced, Some(r)) => {
                let m = expected;
                r.phi.view((1, 1), (m, m)) - &gain * r.phi.view((0, 1), (1, m))
            }
            (GainForm::Reduced, None) => {
                return Err(Error::StateSpaceDesign {
                    reason: "the reduced-order estimator needs its coordinates Tr".into(),
                });
            }
        };
        Ok(EstimatorDesign {
            kind,
            form,
            gain,
            poles: eigenvalues(&error_matrix)?
                .into_iter()
                .map(Into::into)
                .collect(),
            reduced,
            kalman,
        })
    }
}

/// T with first row H: the measured state first when H picks one state, else an orthonormal
/// complement of H.
fn measured_first(h: &DVector<f64>) -> DMatrix<f64> {
    let n = h.len();
    let nonzero: Vec<usize> = (0..n).filter(|&i| h[i] != 0.0).collect();
    let mut t = DMatrix::zeros(n, n);
    t.set_row(0, &h.transpose());
    if let [j] = nonzero[..] {
        for (row, i) in (0..n).filter(|&i| i != j).enumerate() {
            t[(row + 1, i)] = 1.0;
        }
    } else {
        let p = crate::statespace::place::householder_to_first_axis(h);
        for row in 1..n {
            t.set_row(row, &p.column(row).transpose());
        }
    }
    t
}

fn reduced_from_poles(
    system: &StateSpace,
    poles: &[PoleSpec],
    method: PlacementMethod,
) -> Result<EstimatorDesign> {
    let n = system.order();
    if n < 2 {
        return Err(Error::StateSpaceDesign {
            reason: "a reduced-order estimator needs at least 2 states (one measured)".into(),
        });
    }
    let t = measured_first(&system.h);
    let names = (0..n).map(|i| format!("x'{i}")).collect();
    let moved = system.transformed(&t, names)?;
    let t_inverse = t.clone().try_inverse().ok_or_else(|| Error::Numerical {
        operation: "reduced-order estimator".into(),
        reason: "the measured-first transformation is singular".into(),
    })?;
    let m = n - 1;
    let sub = StateSpace::new(
        moved.phi.view((1, 1), (m, m)).into_owned(),
        moved.gamma.rows(1, m).into_owned(),
        moved
            .phi
            .view((0, 1), (1, m))
            .transpose()
            .column(0)
            .into_owned(),
        system.sample_time_s,
        (1..n).map(|i| format!("x'{i}")).collect(),
    )?;
    let z = z_plane_poles(poles, system.sample_time_s)?;
    let placed = place_observer(&sub, &z, method)?;
    let reduced = ReducedPartition {
        t,
        t_inverse,
        phi: moved.phi,
        gamma: moved.gamma,
    };
    EstimatorDesign::from_gain(
        system,
        EstimatorKind::Reduced,
        DVector::from_vec(placed.gain),
        Some(reduced),
        None,
    )
}

/// The estimator's memory between samples.
#[derive(Debug, Clone, PartialEq)]
pub struct EstimatorState {
    /// x̂(k−1) (prediction, current) or x̂_b(k−1) (reduced order), in the estimator's coordinates.
    memory: DVector<f64>,
    /// y(k − 1).
    previous_output: f64,
    /// False before sample 0 has been processed.
    started: bool,
}

impl EstimatorDesign {
    /// The state at sample 0 for the initial estimate x̂(0) = `initial` (the plant's coordinates).
    pub fn start(&self, initial: &DVector<f64>) -> EstimatorState {
        let memory = match &self.reduced {
            Some(r) => {
                let moved = &r.t * initial;
                moved.rows(1, moved.len() - 1).into_owned()
            }
            None => initial.clone(),
        };
        EstimatorState {
            memory,
            previous_output: 0.0,
            started: false,
        }
    }

    /// x̂(k) from y(k) and the applied u(k − 1) (ignored at the first sample).
    pub fn update(
        &self,
        system: &StateSpace,
        state: &mut EstimatorState,
        y: f64,
        applied_prev: f64,
    ) -> DVector<f64> {
        let first = !state.started;
        state.started = true;
        let estimate = match (&self.reduced, self.form) {
            (Some(r), _) => self.reduced_update(r, state, y, applied_prev, first),
            (None, GainForm::Prediction) => {
                if !first {
                    let innovation = state.previous_output - system.h.dot(&state.memory);
                    state.memory = &system.phi * &state.memory
                        + &system.gamma * applied_prev
                        + &self.gain * innovation;
                }
                state.memory.clone()
            }
            (None, _) => {
                let predicted = if first {
                    state.memory.clone()
                } else {
                    &system.phi * &state.memory + &system.gamma * applied_prev
                };
                let innovation = y - system.h.dot(&predicted);
                state.memory = predicted + &self.gain * innovation;
                state.memory.clone()
            }
        };
        state.previous_output = y;
        estimate
    }

    fn reduced_update(
        &self,
        r: &ReducedPartition,
        state: &mut EstimatorState,
        y: f64,
        u: f64,
        first: bool,
    ) -> DVector<f64> {
        let m = state.memory.len();
        if !first {
            let phi_bb = r.phi.view((1, 1), (m, m));
            let phi_ab = r.phi.view((0, 1), (1, m));
            let phi_ba = r.phi.view((1, 0), (m, 1));
            let (phi_aa, gamma_a) = (r.phi[(0, 0)], r.gamma[0]);
            let yp = state.previous_output;
            let measured_change = y - phi_aa * yp - gamma_a * u - (phi_ab * &state.memory)[0];
            state.memory = phi_bb * &state.memory
                + phi_ba.column(0) * yp
                + r.gamma.rows(1, m) * u
                + &self.gain * measured_change;
        }
        let mut moved = DVector::zeros(m + 1);
        moved[0] = y;
        moved.rows_mut(1, m).copy_from(&state.memory);
        &r.t_inverse * moved
    }
}
