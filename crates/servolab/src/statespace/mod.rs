//! Part II of the brief: digital state-space design (Franklin, Powell & Workman's chapters on
//! pole placement, estimators, reference input, integral action, LQR and the Kalman filter).
//!
//! The plant is x(k+1) = Φ x(k) + Γ u(k), y(k) = H x(k) ([`StateSpace`], sample time in the
//! type); for the brief's motor the physical states are x = [θ, ω] in counts and counts/s
//! ([`realize`]). The design ([`design::design`]) combines
//!
//! | part | module | choices |
//! | --- | --- | --- |
//! | realization, ZOH by the matrix exponential | [`realize`] | physical, 4-state with the beam mode, observer / controller canonical |
//! | controllability, observability | [`analysis`] | rank, condition number, unreachable modes |
//! | pole placement | [`place`] | Ackermann, orthogonal-Hessenberg (robust) |
//! | LQR, Riccati | [`riccati`] | `dlqr`, Bryson's rule, the steady-state Kalman filter |
//! | estimators | [`estimator`] | prediction, current, reduced order; from poles or Kalman |
//! | reference input | [`reference`](mod@reference) | N̄ from (Nx, Nu), trajectory feed-forward, friction feed-forward |
//! | the runnable controller | [`controller`] | implements the loop kernel's [`crate::simulate::LoopController`] |
//! | linear simulation | [`simulate`] | the brief's loop with the ±4 V clip, RMS over the trajectory |
//! | the lab file `<initials>ss.m` | [`mfile`] | writer and reader |
//!
//! Sign convention: u = −K x̂ + …, so the closed-loop matrix is Φ − ΓK (MATLAB `place`, `dlqr`).
//!
//! ```
//! use servolab::statespace::design::{design, DesignSpec, FeedbackSpec};
//! use servolab::statespace::place::PoleSpec;
//! use servolab::statespace::realize::{motor_physical, zero_order_hold};
//! let plant = zero_order_hold(&motor_physical(6450.0, 0.4).unwrap(), 0.04).unwrap();
//! let spec = DesignSpec {
//!     feedback: FeedbackSpec::Poles(vec![PoleSpec::DampingFrequency { zeta: 0.7, wn_rad_s: 10.0 }]),
//!     ..DesignSpec::default()
//! };
//! let d = design(&plant, &spec).unwrap();
//! assert_eq!(d.gain.len(), 2);
//! ```

pub mod analysis;
pub mod controller;
pub mod design;
pub mod estimator;
pub mod loop_gain;
pub mod mfile;
pub mod place;
pub mod realize;
pub mod reference;
pub mod riccati;
pub mod simulate;

use nalgebra::{DMatrix, DVector};
use serde::Serialize;

use crate::error::{Error, Result};

/// A discrete single-input single-output system x(k+1) = Φ x + Γ u, y = H x at a sample time.
#[derive(Debug, Clone, PartialEq)]
pub struct StateSpace {
    /// Φ, n × n.
    pub phi: DMatrix<f64>,
    /// Γ, n.
    pub gamma: DVector<f64>,
    /// H (a row), n.
    pub h: DVector<f64>,
    /// Sample period, seconds.
    pub sample_time_s: f64,
    /// What each state is, with its unit (e.g. "position (counts)").
    pub state_names: Vec<String>,
}

/// A continuous single-input single-output system ẋ = A x + B u, y = C x.
#[derive(Debug, Clone, PartialEq)]
pub struct ContinuousStateSpace {
    /// A, n × n.
    pub a: DMatrix<f64>,
    /// B, n.
    pub b: DVector<f64>,
    /// C (a row), n.
    pub c: DVector<f64>,
    /// What each state is, with its unit.
    pub state_names: Vec<String>,
}

impl StateSpace {
    /// Builds a system after checking the dimensions, the sample time and finiteness.
    pub fn new(
        phi: DMatrix<f64>,
        gamma: DVector<f64>,
        h: DVector<f64>,
        sample_time_s: f64,
        state_names: Vec<String>,
    ) -> Result<Self> {
        let n = phi.nrows();
        if n == 0 || phi.ncols() != n || gamma.len() != n || h.len() != n || state_names.len() != n
        {
            return Err(Error::StateSpaceDesign {
                reason: format!(
                    "inconsistent dimensions: Φ is {}×{}, Γ has {}, H has {}, {} state names; \
                     give a square Φ and Γ, H and names of its size",
                    phi.nrows(),
                    phi.ncols(),
                    gamma.len(),
                    h.len(),
                    state_names.len()
                ),
            });
        }
        if !(sample_time_s.is_finite() && sample_time_s > 0.0) {
            return Err(Error::InvalidSampleTime { sample_time_s });
        }
        Error::check_finite("Φ", phi.as_slice())?;
        Error::check_finite("Γ", gamma.as_slice())?;
        Error::check_finite("H", h.as_slice())?;
        Ok(StateSpace {
            phi,
            gamma,
            h,
            sample_time_s,
            state_names,
        })
    }

    /// The number of states n.
    pub fn order(&self) -> usize {
        self.phi.nrows()
    }

    /// The same system in coordinates x' = T x: (T Φ T⁻¹, T Γ, H T⁻¹).
    pub fn transformed(&self, t: &DMatrix<f64>, state_names: Vec<String>) -> Result<Self> {
        let inverse = t
            .clone()
            .try_inverse()
            .ok_or_else(|| Error::StateSpaceDesign {
                reason: "the coordinate transformation is singular; give an invertible T".into(),
            })?;
        let h = (self.h.transpose() * &inverse).transpose();
        StateSpace::new(
            t * &self.phi * &inverse,
            t * &self.gamma,
            h,
            self.sample_time_s,
            state_names,
        )
    }
}

/// A matrix as rows, for JSON and text output.
pub fn matrix_rows(m: &DMatrix<f64>) -> Vec<Vec<f64>> {
    m.row_iter().map(|r| r.iter().copied().collect()).collect()
}

/// A complex number for JSON output: `{"re": …, "im": …}`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ComplexValue {
    /// Real part.
    pub re: f64,
    /// Imaginary part.
    pub im: f64,
}

impl From<num_complex::Complex64> for ComplexValue {
    fn from(z: num_complex::Complex64) -> Self {
        ComplexValue { re: z.re, im: z.im }
    }
}

/// The eigenvalues of a real square matrix, sorted by real part then imaginary part.
pub fn eigenvalues(m: &DMatrix<f64>) -> Result<Vec<num_complex::Complex64>> {
    let mut values: Vec<num_complex::Complex64> = m
        .clone()
        .complex_eigenvalues()
        .iter()
        .map(|z| num_complex::Complex64::new(z.re, z.im))
        .collect();
    if values
        .iter()
        .any(|z| !(z.re.is_finite() && z.im.is_finite()))
    {
        return Err(Error::Numerical {
            operation: "eigenvalues".into(),
            reason: "the eigenvalue iteration did not converge".into(),
        });
    }
    sort_complex(&mut values);
    Ok(values)
}

/// Sorts complex numbers by real part, then imaginary part (a stable order for comparisons).
pub fn sort_complex(values: &mut [num_complex::Complex64]) {
    values.sort_by(|a, b| a.re.total_cmp(&b.re).then(a.im.total_cmp(&b.im)));
}
