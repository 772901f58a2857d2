//! The discrete algebraic Riccati equation, `dlqr`, Bryson's rule and the steady-state Kalman
//! filter.
//!
//! [`solve_dare`] solves AᵀXA − X − AᵀXB(R + BᵀXB)⁻¹BᵀXA + Q = 0 for the stabilizing X ≥ 0 by the
//! structure-preserving doubling algorithm (Chu, Fan & Lin 2005: quadratic convergence, no
//! inverse of A needed, so a plant pole at z = 0 is fine), then refines it by Newton–Hewer steps
//! (each a Stein equation solved exactly by its Kronecker form) while the residual falls. The
//! returned [`RiccatiSolution::relative_residual`] is ‖residual‖_F / ‖X‖_F; the tests check it
//! against 1e-12 and X against scipy's `solve_discrete_are`.
//!
//! [`dlqr`]: K = (R + ΓᵀXΓ)⁻¹ΓᵀXΦ minimizes Σ xᵀQx + uᵀRu with u = −Kx (MATLAB `dlqr`).
//! [`bryson_weights`]: Q = diag(1/xᵢ,max²), R = 1/u_max² (`docs/domain.md`).
//! [`kalman`]: the steady-state filter for w entering through Γ (variance Qw, V²) and measurement
//! noise of variance Rv (counts²); it returns both gain forms (see [`KalmanGains`]).

use nalgebra::{DMatrix, DVector};
use serde::Serialize;

use crate::error::{Error, Result};
use crate::statespace::StateSpace;

/// X of the discrete Riccati equation and how well it satisfies it.
#[derive(Debug, Clone, PartialEq)]
pub struct RiccatiSolution {
    /// The stabilizing solution X.
    pub x: DMatrix<f64>,
    /// ‖AᵀXA − X − AᵀXB(R + BᵀXB)⁻¹BᵀXA + Q‖_F / ‖X‖_F.
    pub relative_residual: f64,
}

/// Solves the DARE for A (n×n), B (n×m), Q (n×n, symmetric ≥ 0), R (m×m, symmetric > 0).
#[doc(alias = "dare")]
pub fn solve_dare(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> Result<RiccatiSolution> {
    let r_inverse = r
        .clone()
        .try_inverse()
        .ok_or_else(|| failed("R is singular; give R > 0"))?;
    let n = a.nrows();
    let identity = DMatrix::<f64>::identity(n, n);
    let (mut ak, mut gk, mut hk) = (a.clone(), b * &r_inverse * b.transpose(), q.clone());
    for _ in 0..200 {
        let w = (&identity + &gk * &hk)
            .try_inverse()
            .ok_or_else(|| failed("the doubling iteration met a singular matrix"))?;
        let wa = &w * &ak;
        let g_next = symmetric(&(&gk + &ak * &w * &gk * ak.transpose()));
        let h_next = symmetric(&(&hk + ak.transpose() * &hk * &wa));
        ak = &ak * wa;
        let change = (&h_next - &hk).norm();
        gk = g_next;
        hk = h_next;
        if !hk.iter().all(|v| v.is_finite()) {
            return Err(failed(
                "the doubling iteration diverged; is (A, B) stabilizable?",
            ));
        }
        if change <= 1e-15 * hk.norm() {
            break;
        }
    }
    let mut best = hk;
    let mut best_residual = relative_residual(a, b, q, r, &best)?;
    for _ in 0..4 {
        let candidate = newton_step(a, b, q, r, &best)?;
        let residual = relative_residual(a, b, q, r, &candidate)?;
        if residual >= best_residual {
            break;
        }
        best = candidate;
        best_residual = residual;
    }
    if best_residual.is_nan() || best_residual >= 1e-8 {
        return Err(failed(&format!(
            "no stabilizing solution found (relative residual {best_residual:e}); check that \
             (A, B) is stabilizable and (A, Q) detectable"
        )));
    }
    Ok(RiccatiSolution {
        x: best,
        relative_residual: best_residual,
    })
}

fn failed(reason: &str) -> Error {
    Error::Numerical {
        operation: "discrete Riccati equation".into(),
        reason: reason.into(),
    }
}

fn symmetric(m: &DMatrix<f64>) -> DMatrix<f64> {
    (m + m.transpose()) * 0.5
}

/// K = (R + BᵀXB)⁻¹BᵀXA.
fn riccati_gain(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    r: &DMatrix<f64>,
    x: &DMatrix<f64>,
) -> Result<DMatrix<f64>> {
    let s = r + b.transpose() * x * b;
    s.lu()
        .solve(&(b.transpose() * x * a))
        .ok_or_else(|| failed("R + BᵀXB is singular"))
}

/// ‖AᵀXA − X − AᵀXB K + Q‖_F / ‖X‖_F.
pub fn relative_residual(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    x: &DMatrix<f64>,
) -> Result<f64> {
    let k = riccati_gain(a, b, r, x)?;
    let residual = a.transpose() * x * a - x - a.transpose() * x * b * k + q;
    let scale = x.norm();
    Ok(if scale > 0.0 {
        residual.norm() / scale
    } else {
        residual.norm()
    })
}

/// One Newton–Hewer step: X' = AcᵀX'Ac + Q + KᵀRK with Ac = A − BK.
fn newton_step(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    x: &DMatrix<f64>,
) -> Result<DMatrix<f64>> {
    let k = riccati_gain(a, b, r, x)?;
    let ac = a - b * &k;
    let rhs = q + k.transpose() * r * &k;
    solve_stein(&ac, &rhs).map(|m| symmetric(&m))
}

/// X = AᵀXA + C by the Kronecker form (I − Aᵀ⊗Aᵀ) vec X = vec C.
fn solve_stein(a: &DMatrix<f64>, c: &DMatrix<f64>) -> Result<DMatrix<f64>> {
    let n = a.nrows();
    let at = a.transpose();
    let kron = at.kronecker(&at);
    let system = DMatrix::<f64>::identity(n * n, n * n) - kron;
    let rhs = DVector::from_column_slice(c.as_slice());
    let v = system
        .lu()
        .solve(&rhs)
        .ok_or_else(|| failed("the Stein equation is singular (closed loop not stable)"))?;
    Ok(DMatrix::from_column_slice(n, n, v.as_slice()))
}

/// A linear-quadratic regulator.
#[derive(Debug, Clone, PartialEq)]
pub struct Regulator {
    /// K (u = −Kx).
    pub gain: DVector<f64>,
    /// The Riccati solution.
    pub riccati: RiccatiSolution,
}

/// `dlqr`: the gain minimizing Σ xᵀQx + R u² for the system's (Φ, Γ).
pub fn dlqr(system: &StateSpace, q: &DMatrix<f64>, r: f64) -> Result<Regulator> {
    let n = system.order();
    check_weights(q, n, r)?;
    let b = DMatrix::from_column_slice(n, 1, system.gamma.as_slice());
    let rm = DMatrix::from_element(1, 1, r);
    let riccati = solve_dare(&system.phi, &b, q, &rm)?;
    let k = riccati_gain(&system.phi, &b, &rm, &riccati.x)?;
    Ok(Regulator {
        gain: k.row(0).transpose(),
        riccati,
    })
}

fn check_weights(q: &DMatrix<f64>, n: usize, r: f64) -> Result<()> {
    if q.nrows() != n || q.ncols() != n {
        return Err(Error::StateSpaceDesign {
            reason: format!(
                "Q is {}×{} for {n} states; give {n} weights",
                q.nrows(),
                q.ncols()
            ),
        });
    }
    Error::check_finite("Q", q.as_slice())?;
    if !(r.is_finite() && r > 0.0) || q.iter().any(|&v| v < 0.0) {
        return Err(Error::OutOfRange {
            name: "LQR weights".into(),
            value: r,
            expected: "R > 0 and Q ≥ 0 (finite)".into(),
        });
    }
    Ok(())
}

/// Bryson's rule: Q = diag(1/xᵢ,max²), R = 1/u_max².
pub fn bryson_weights(state_max: &[f64], command_max_v: f64) -> Result<(DMatrix<f64>, f64)> {
    for &m in state_max.iter().chain([&command_max_v]) {
        if !(m.is_finite() && m > 0.0) {
            return Err(Error::OutOfRange {
                name: "Bryson maximum".into(),
                value: m,
                expected: "every state maximum and the command maximum finite and above zero"
                    .into(),
            });
        }
    }
    let diagonal = DVector::from_iterator(state_max.len(), state_max.iter().map(|m| 1.0 / (m * m)));
    Ok((
        DMatrix::from_diagonal(&diagonal),
        1.0 / (command_max_v * command_max_v),
    ))
}

/// The two forms of a steady-state Kalman gain.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct KalmanGains {
    /// Current-form gain M (MATLAB `dlqe`): x̂(k) = x̄(k) + M (y(k) − H x̄(k)).
    pub current_form_m: Vec<f64>,
    /// Prediction-form gain L = Φ M (python-control `dlqe`):
    /// x̂(k+1) = Φ x̂(k) + Γ u(k) + L (y(k) − H x̂(k)).
    pub prediction_form_l: Vec<f64>,
    /// The a-priori error covariance P (rows), counts² and (counts/s)².
    pub prior_covariance: Vec<Vec<f64>>,
    /// Relative residual of its Riccati equation.
    pub riccati_relative_residual: f64,
}

/// Noise levels of the Kalman filter.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize)]
pub struct KalmanNoise {
    /// Variance of the input disturbance w (entering through Γ), V².
    pub process_variance_v2: f64,
    /// Variance of the measurement noise, counts².
    pub measurement_variance_counts2: f64,
}

impl Default for KalmanNoise {
    /// w: 0.15 V standard deviation (about the brush friction level, `docs/domain.md`); v: the ±½-count
    /// encoder quantization, variance 1/12 count².
    fn default() -> Self {
        KalmanNoise {
            process_variance_v2: 0.15 * 0.15,
            measurement_variance_counts2: 1.0 / 12.0,
        }
    }
}

/// The steady-state Kalman filter: P from the DARE of (Φᵀ, Hᵀ, Γ Qw Γᵀ, Rv).
#[doc(alias = "dlqe")]
pub fn kalman(system: &StateSpace, noise: &KalmanNoise) -> Result<KalmanGains> {
    let (qw, rv) = (
        noise.process_variance_v2,
        noise.measurement_variance_counts2,
    );
    if !(qw.is_finite() && qw > 0.0 && rv.is_finite() && rv > 0.0) {
        return Err(Error::OutOfRange {
            name: "Kalman noise variances".into(),
            value: if qw > 0.0 { rv } else { qw },
            expected: "process and measurement variances finite and above zero".into(),
        });
    }
    let n = system.order();
    let c = DMatrix::from_column_slice(n, 1, system.h.as_slice());
    let q = &system.gamma * system.gamma.transpose() * qw;
    let riccati = solve_dare(
        &system.phi.transpose(),
        &c,
        &q,
        &DMatrix::from_element(1, 1, rv),
    )?;
    let p = &riccati.x;
    let innovation = system.h.dot(&(p * &system.h)) + rv;
    let m = (p * &system.h) / innovation;
    let l = &system.phi * &m;
    Ok(KalmanGains {
        current_form_m: m.iter().copied().collect(),
        prediction_form_l: l.iter().copied().collect(),
        prior_covariance: crate::statespace::matrix_rows(p),
        riccati_relative_residual: riccati.relative_residual,
    })
}
