//! Controllability and observability: the matrices, their numerical rank and condition number,
//! and the modes a deficient rank leaves unreachable or unobservable (the PBH test).
//!
//! 𝒞 = [Γ ΦΓ … Φⁿ⁻¹Γ] (MATLAB `ctrb`) and 𝒪 = [H; HΦ; …; HΦⁿ⁻¹] (`obsv`). The rank is the
//! number of singular values above n·ε·σ_max; the condition number is σ_max/σ_min (none when
//! the rank is deficient). A mode λ of Φ is unreachable when rank [λI − Φ, Γ] < n and
//! unobservable when rank [λI − Φ; H] < n; [`require_controllable`] and [`require_observable`]
//! name it in the refusal.

use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;
use serde::Serialize;

use crate::error::{Error, Result};
use crate::statespace::{StateSpace, eigenvalues};

/// Rank and conditioning of a controllability or observability matrix.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RankReport {
    /// The numerical rank.
    pub rank: usize,
    /// The state dimension n.
    pub order: usize,
    /// σ_max/σ_min, or `None` when the rank is deficient.
    pub condition_number: Option<f64>,
}

/// The controllability matrix [Γ ΦΓ … Φⁿ⁻¹Γ].
#[doc(alias = "ctrb")]
pub fn controllability_matrix(phi: &DMatrix<f64>, gamma: &DVector<f64>) -> DMatrix<f64> {
    let n = phi.nrows();
    let mut c = DMatrix::zeros(n, n);
    let mut v = gamma.clone();
    for j in 0..n {
        c.set_column(j, &v);
        v = phi * v;
    }
    c
}

/// The observability matrix [H; HΦ; …; HΦⁿ⁻¹].
#[doc(alias = "obsv")]
pub fn observability_matrix(phi: &DMatrix<f64>, h: &DVector<f64>) -> DMatrix<f64> {
    controllability_matrix(&phi.transpose(), h).transpose()
}

/// Rank and condition number of a square matrix by its singular values.
pub fn rank_report(m: &DMatrix<f64>) -> RankReport {
    let sv = m.singular_values();
    let max = sv.max();
    let tolerance = m.nrows().max(m.ncols()) as f64 * f64::EPSILON * max;
    let rank = sv.iter().filter(|&&s| s > tolerance).count();
    let order = m.nrows();
    RankReport {
        rank,
        order,
        condition_number: (rank == order && max > 0.0).then(|| max / sv.min()),
    }
}

/// The modes λ of Φ with rank [λI − Φ, v] < n (v = Γ: unreachable; with Φᵀ and v = Hᵀ:
/// unobservable).
pub fn uncoupled_modes(phi: &DMatrix<f64>, v: &DVector<f64>) -> Result<Vec<Complex64>> {
    let n = phi.nrows();
    let scale = phi.norm().max(v.norm()).max(1.0);
    let mut out = Vec::new();
    for lambda in eigenvalues(phi)? {
        let mut m = DMatrix::<nalgebra::Complex<f64>>::zeros(n, n + 1);
        for i in 0..n {
            for j in 0..n {
                let diagonal = if i == j {
                    lambda
                } else {
                    Complex64::new(0.0, 0.0)
                };
                let z = diagonal - Complex64::new(phi[(i, j)], 0.0);
                m[(i, j)] = nalgebra::Complex::new(z.re, z.im);
            }
            m[(i, n)] = nalgebra::Complex::new(v[i], 0.0);
        }
        let smallest = m.singular_values().min();
        if smallest <= 1e-10 * scale {
            out.push(lambda);
        }
    }
    Ok(out)
}

/// Refuses a system whose controllability matrix is rank deficient, naming the unreachable mode.
pub fn require_controllable(system: &StateSpace) -> Result<RankReport> {
    let report = rank_report(&controllability_matrix(&system.phi, &system.gamma));
    if report.rank < report.order {
        let modes = uncoupled_modes(&system.phi, &system.gamma)?;
        return Err(deficient(&report, "controllability", "unreachable", &modes));
    }
    Ok(report)
}

/// Refuses a system whose observability matrix is rank deficient, naming the unobservable mode.
pub fn require_observable(system: &StateSpace) -> Result<RankReport> {
    let report = rank_report(&observability_matrix(&system.phi, &system.h));
    if report.rank < report.order {
        let modes = uncoupled_modes(&system.phi.transpose(), &system.h)?;
        return Err(deficient(&report, "observability", "unobservable", &modes));
    }
    Ok(report)
}

fn deficient(report: &RankReport, matrix: &str, property: &str, modes: &[Complex64]) -> Error {
    let mode = match modes.first() {
        Some(z) if z.im.abs() > 0.0 => format!("{:.6} ± {:.6}j", z.re, z.im.abs()),
        Some(z) => format!("{:.6}", z.re),
        None => "(not isolated: the rank loss is numerical)".into(),
    };
    let advice = if matrix == "controllability" {
        "remove the mode from the model (a pole-zero cancellation) or add an actuator that \
         reaches it"
    } else {
        "remove the mode from the model or measure a state that shows it"
    };
    Error::RankDeficient {
        matrix: matrix.into(),
        rank: report.rank,
        order: report.order,
        mode,
        property: property.into(),
        advice: advice.into(),
    }
}
