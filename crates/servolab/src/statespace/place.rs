//! Pole placement for a single input: u = −K x puts the eigenvalues of Φ − ΓK at chosen points.
//!
//! Poles are given as ζ/ωn pairs, s-plane or z-plane points ([`PoleSpec`]); s-plane poles map by
//! z = e^{sT}. A complex point stands for itself and its conjugate.
//!
//! Two methods ([`PlacementMethod`]), which give the same (unique, single-input) K:
//! - [`PlacementMethod::Ackermann`] (MATLAB `acker`): K = eₙᵀ 𝒞⁻¹ αc(Φ). Its accuracy is limited by
//!   the condition number of 𝒞 and by the expanded coefficients of αc; fine for small orders.
//! - [`PlacementMethod::OrthogonalHessenberg`], the robust method: orthogonal (Householder)
//!   reduction to the controller-Hessenberg form U ᵀΦU (upper Hessenberg) with UᵀΓ = β e₁, in which
//!   the controllability matrix is upper triangular, and αc applied as a product of real first-
//!   and second-order factors (never expanded), so repeated and clustered poles are handled
//!   without the conditioning loss of 𝒞 and of polynomial coefficients (the single-input
//!   counterpart of Kautsky–Nichols–Van Dooren, whose eigenvector freedom exists only with
//!   several inputs; scipy's `place_poles` and MATLAB's `place` refuse repeated poles here).
//!
//! Placement is refused, naming the unreachable mode, when 𝒞 is rank deficient; every result
//! reports the achieved poles and the largest distance to the requested ones.

use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;
use serde::Serialize;

use crate::error::{Error, Result};
use crate::statespace::analysis::require_controllable;
use crate::statespace::{ComplexValue, StateSpace, eigenvalues, sort_complex};

/// One or two desired poles.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum PoleSpec {
    /// The pair s = −ζωn ± jωn√(1 − ζ²) (two real poles −ωn(ζ ± √(ζ² − 1)) for ζ > 1).
    DampingFrequency {
        /// Damping ratio ζ > 0.
        zeta: f64,
        /// Natural frequency ωn, rad/s.
        wn_rad_s: f64,
    },
    /// An s-plane point (with its conjugate when complex), 1/s.
    SPlane {
        /// Real part.
        re: f64,
        /// Imaginary part.
        im: f64,
    },
    /// A z-plane point (with its conjugate when complex).
    ZPlane {
        /// Real part.
        re: f64,
        /// Imaginary part.
        im: f64,
    },
}

/// The placement algorithm.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PlacementMethod {
    /// Ackermann's formula.
    Ackermann,
    /// Orthogonal controller-Hessenberg form with the factored polynomial (module doc).
    OrthogonalHessenberg,
}

/// A placed gain and what it achieves.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Placement {
    /// K (u = −K x).
    pub gain: Vec<f64>,
    /// The requested z-plane poles.
    pub requested_poles: Vec<ComplexValue>,
    /// The eigenvalues of Φ − ΓK.
    pub achieved_poles: Vec<ComplexValue>,
    /// The largest |achieved − requested| (each requested pole matched to its nearest).
    pub max_pole_error: f64,
}

/// The z-plane poles of a list of specifications at sample time T.
pub fn z_plane_poles(specs: &[PoleSpec], sample_time_s: f64) -> Result<Vec<Complex64>> {
    let mut out = Vec::new();
    for spec in specs {
        match *spec {
            PoleSpec::DampingFrequency { zeta, wn_rad_s } => {
                if !(zeta.is_finite() && zeta > 0.0 && wn_rad_s.is_finite() && wn_rad_s > 0.0) {
                    return Err(Error::OutOfRange {
                        name: "pole ζ/ωn".into(),
                        value: if zeta > 0.0 { wn_rad_s } else { zeta },
                        expected: "ζ > 0 and ωn > 0 rad/s, both finite".into(),
                    });
                }
                let root = Complex64::new(zeta * zeta - 1.0, 0.0).sqrt() * wn_rad_s;
                for s in [-zeta * wn_rad_s + root, -zeta * wn_rad_s - root] {
                    out.push(map_s(s, sample_time_s));
                }
            }
            PoleSpec::SPlane { re, im } => {
                push_with_conjugate(&mut out, map_s(Complex64::new(re, im), sample_time_s))
            }
            PoleSpec::ZPlane { re, im } => push_with_conjugate(&mut out, Complex64::new(re, im)),
        }
    }
    if let Some(z) = out.iter().find(|z| !(z.re.is_finite() && z.im.is_finite())) {
        return Err(Error::NonFinite {
            what: "a desired pole".into(),
            value: if z.re.is_finite() { z.im } else { z.re },
        });
    }
    Ok(out)
}

fn map_s(s: Complex64, t: f64) -> Complex64 {
    if s.im == 0.0 {
        Complex64::new((s.re * t).exp(), 0.0)
    } else {
        (s * t).exp()
    }
}

fn push_with_conjugate(out: &mut Vec<Complex64>, z: Complex64) {
    out.push(z);
    if z.im != 0.0 {
        out.push(z.conj());
    }
}

/// αc(z) = ∏(z − pᵢ) as real second- and first-order factors (descending coefficients).
fn real_factors(poles: &[Complex64]) -> Result<Vec<Vec<f64>>> {
    let mut rest: Vec<Complex64> = poles.to_vec();
    let mut factors = Vec::new();
    while let Some(p) = rest.pop() {
        if p.im == 0.0 {
            factors.push(vec![1.0, -p.re]);
            continue;
        }
        let partner = rest
            .iter()
            .position(|q| {
                (q.re - p.re).abs() <= 1e-12 * p.norm() && (q.im + p.im).abs() <= 1e-12 * p.norm()
            })
            .ok_or_else(|| Error::StateSpaceDesign {
                reason: format!(
                    "the desired pole {} + {}j has no conjugate; complex poles come in pairs",
                    p.re, p.im
                ),
            })?;
        rest.remove(partner);
        factors.push(vec![1.0, -2.0 * p.re, p.norm_sqr()]);
    }
    Ok(factors)
}

/// αc(A) as the product of the real factors.
fn polynomial_of_matrix(a: &DMatrix<f64>, factors: &[Vec<f64>]) -> DMatrix<f64> {
    let n = a.nrows();
    let identity = DMatrix::<f64>::identity(n, n);
    let mut out = identity.clone();
    for f in factors {
        let term = if f.len() == 2 {
            a + &identity * f[1]
        } else {
            a * a + a * f[1] + &identity * f[2]
        };
        out *= term;
    }
    out
}

/// Places the poles of Φ − ΓK at `poles` (z-plane; n of them, complex ones in conjugate pairs).
#[doc(alias = "acker")]
pub fn place(
    system: &StateSpace,
    poles: &[Complex64],
    method: PlacementMethod,
) -> Result<Placement> {
    let n = system.order();
    if poles.len() != n {
        return Err(Error::StateSpaceDesign {
            reason: format!(
                "{} poles were given for {n} states; give exactly {n} (a ζ/ωn pair counts as two)",
                poles.len()
            ),
        });
    }
    require_controllable(system)?;
    let factors = real_factors(poles)?;
    let gain = match method {
        PlacementMethod::Ackermann => ackermann(&system.phi, &system.gamma, &factors)?,
        PlacementMethod::OrthogonalHessenberg => {
            hessenberg_gain(&system.phi, &system.gamma, &factors)?
        }
    };
    placement_result(system, poles, gain)
}

fn placement_result(
    system: &StateSpace,
    poles: &[Complex64],
    gain: DVector<f64>,
) -> Result<Placement> {
    let closed = &system.phi - &system.gamma * gain.transpose();
    let achieved = eigenvalues(&closed)?;
    let mut requested = poles.to_vec();
    sort_complex(&mut requested);
    let max_pole_error = requested
        .iter()
        .map(|p| {
            achieved
                .iter()
                .map(|a| (a - p).norm())
                .fold(f64::INFINITY, f64::min)
        })
        .fold(0.0, f64::max);
    Ok(Placement {
        gain: gain.iter().copied().collect(),
        requested_poles: requested.into_iter().map(Into::into).collect(),
        achieved_poles: achieved.into_iter().map(Into::into).collect(),
        max_pole_error,
    })
}

/// K = eₙᵀ 𝒞⁻¹ αc(Φ).
fn ackermann(
    phi: &DMatrix<f64>,
    gamma: &DVector<f64>,
    factors: &[Vec<f64>],
) -> Result<DVector<f64>> {
    let n = phi.nrows();
    let c = crate::statespace::analysis::controllability_matrix(phi, gamma);
    let mut last = DVector::zeros(n);
    last[n - 1] = 1.0;
    // eₙᵀ 𝒞⁻¹ = wᵀ with 𝒞ᵀ w = eₙ.
    let w = c.transpose().lu().solve(&last).ok_or_else(singular)?;
    Ok((w.transpose() * polynomial_of_matrix(phi, factors)).transpose())
}

fn singular() -> Error {
    Error::Numerical {
        operation: "pole placement".into(),
        reason: "the controllability matrix is numerically singular".into(),
    }
}

/// Ackermann's formula in the orthogonal controller-Hessenberg coordinates (module doc).
fn hessenberg_gain(
    phi: &DMatrix<f64>,
    gamma: &DVector<f64>,
    factors: &[Vec<f64>],
) -> Result<DVector<f64>> {
    let n = phi.nrows();
    let p = householder_to_first_axis(gamma);
    let (q, hess) = nalgebra::linalg::Hessenberg::new(&p * phi * &p).unpack();
    let u = &p * q;
    let b = u.transpose() * gamma;
    let hc = crate::statespace::analysis::controllability_matrix(&hess, &b);
    let mut last = DVector::zeros(n);
    last[n - 1] = 1.0;
    // 𝒞_H is upper triangular up to rounding in its strict lower part; solve 𝒞_Hᵀ w = eₙ.
    let w = hc
        .transpose()
        .upper_triangle()
        .transpose()
        .solve_lower_triangular(&last)
        .ok_or_else(singular)?;
    let k_h = w.transpose() * polynomial_of_matrix(&hess, factors);
    Ok((k_h * u.transpose()).transpose())
}

/// The Householder reflector P (symmetric, orthogonal) with P v = ±‖v‖ e₁.
pub(crate) fn householder_to_first_axis(v: &DVector<f64>) -> DMatrix<f64> {
    let n = v.len();
    let norm = v.norm();
    let mut w = v.clone();
    let sign = if v[0] >= 0.0 { 1.0 } else { -1.0 };
    w[0] += sign * norm;
    let ww = w.norm_squared();
    let identity = DMatrix::<f64>::identity(n, n);
    if ww == 0.0 {
        return identity;
    }
    identity - (&w * w.transpose()) * (2.0 / ww)
}

/// The estimator gain by duality: L with the eigenvalues of Φ − L H at `poles` (prediction form).
pub fn place_observer(
    system: &StateSpace,
    poles: &[Complex64],
    method: PlacementMethod,
) -> Result<Placement> {
    let dual = StateSpace::new(
        system.phi.transpose(),
        system.h.clone(),
        system.gamma.clone(),
        system.sample_time_s,
        system.state_names.clone(),
    )?;
    place(&dual, poles, method).map_err(|e| match e {
        Error::RankDeficient {
            rank, order, mode, ..
        } => Error::RankDeficient {
            matrix: "observability".into(),
            rank,
            order,
            mode,
            property: "unobservable".into(),
            advice: "remove the mode from the model or measure a state that shows it".into(),
        },
        other => other,
    })
}
