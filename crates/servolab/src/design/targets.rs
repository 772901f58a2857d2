//! Pole targets: a damping ratio ζ and natural frequency ωn mapped to the z-plane, and back.
//!
//! A continuous-time pair s = −ζωn ± jωn√(1 − ζ²) maps to z = e^{sT} (`docs/domain.md`, "Controllers").
//! The inverse, [`damping_and_frequency`], takes the principal logarithm s = ln(z)/T, so it is
//! exact for poles whose damped frequency is below the Nyquist frequency π/T. A real pole
//! 0 < z < 1 has ζ = 1; a pole on the negative real axis reads as ωd = π/T.
//! [`z_plane_grid`] draws the constant-ζ spirals and constant-ωn curves of a root-locus plot
//! (MATLAB `zgrid`).
//!
//! ```
//! use servolab::design::targets::{PoleTarget, damping_and_frequency};
//! let target = PoleTarget::new(0.7, 20.0).unwrap();
//! let z = target.z_plane_pole(0.04);
//! let (zeta, wn) = damping_and_frequency(z, 0.04);
//! assert!((zeta - 0.7).abs() < 1e-12 && (wn - 20.0).abs() < 1e-12);
//! ```

use num_complex::Complex64;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// A desired dominant pole pair: damping ratio and natural frequency.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PoleTarget {
    /// Damping ratio ζ, 0 < ζ < 1 (an underdamped pair).
    pub damping_ratio: f64,
    /// Natural frequency ωn, rad/s.
    pub natural_frequency_rad_s: f64,
}

impl PoleTarget {
    /// A target with 0 < ζ < 1 and ωn > 0 (finite).
    pub fn new(damping_ratio: f64, natural_frequency_rad_s: f64) -> Result<Self> {
        if !(damping_ratio > 0.0 && damping_ratio < 1.0) {
            return Err(Error::OutOfRange {
                name: "damping ratio ζ".into(),
                value: damping_ratio,
                expected: "0 < ζ < 1 (a complex pole pair); e.g. 0.7".into(),
            });
        }
        if !(natural_frequency_rad_s.is_finite() && natural_frequency_rad_s > 0.0) {
            return Err(Error::OutOfRange {
                name: "natural frequency ωn".into(),
                value: natural_frequency_rad_s,
                expected: "a finite frequency above 0 rad/s".into(),
            });
        }
        Ok(PoleTarget {
            damping_ratio,
            natural_frequency_rad_s,
        })
    }

    /// The upper s-plane pole −ζωn + jωn√(1 − ζ²), rad/s.
    pub fn s_plane_pole(&self) -> Complex64 {
        let (zeta, wn) = (self.damping_ratio, self.natural_frequency_rad_s);
        Complex64::new(-zeta * wn, wn * (1.0 - zeta * zeta).sqrt())
    }

    /// The upper z-plane pole e^{sT}. The damped frequency must stay below π/T for the
    /// mapping to be invertible ([`PoleTarget::check_below_nyquist`]).
    pub fn z_plane_pole(&self, sample_time_s: f64) -> Complex64 {
        (self.s_plane_pole() * sample_time_s).exp()
    }

    /// Errors if the damped frequency ωn√(1 − ζ²) reaches the Nyquist frequency π/T.
    pub fn check_below_nyquist(&self, sample_time_s: f64) -> Result<()> {
        let wd = self.s_plane_pole().im;
        let nyquist = std::f64::consts::PI / sample_time_s;
        if wd >= nyquist {
            return Err(Error::OutOfRange {
                name: "damped frequency ωn√(1−ζ²)".into(),
                value: wd,
                expected: format!("below the Nyquist frequency π/T = {nyquist:.3} rad/s"),
            });
        }
        Ok(())
    }
}

/// (ζ, ωn in rad/s) of a z-plane pole through s = ln(z)/T (principal branch). A pole at the
/// origin has ζ = 1 and ωn = ∞; a pole outside the unit circle has ζ < 0.
pub fn damping_and_frequency(z: Complex64, sample_time_s: f64) -> (f64, f64) {
    let s = z.ln() / sample_time_s;
    let wn = s.norm();
    if wn == 0.0 {
        return (1.0, 0.0);
    }
    (-s.re / wn, wn)
}

/// One curve of the z-plane grid.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GridCurve {
    /// The constant value (ζ, or ωn in rad/s).
    pub value: f64,
    /// Points (Re z, Im z) of the upper half; the lower half is its mirror image.
    pub points: Vec<[f64; 2]>,
}

/// Constant-ζ and constant-ωn curves for a z-plane plot.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ZPlaneGrid {
    /// Sample time, seconds.
    pub sample_time_s: f64,
    /// Constant-damping spirals, ωn from 0 up to where the damped frequency reaches π/T.
    pub damping_curves: Vec<GridCurve>,
    /// Constant-ωn curves, ζ from 0 to 1.
    pub frequency_curves: Vec<GridCurve>,
}

/// The grid of constant ζ (`damping_ratios`, each in [0, 1)) and constant ωn (rad/s, each below
/// π/T) curves with `points` points each (MATLAB `zgrid`). Defaults: [`default_z_plane_grid`].
pub fn z_plane_grid(
    sample_time_s: f64,
    damping_ratios: &[f64],
    natural_frequencies_rad_s: &[f64],
    points: usize,
) -> Result<ZPlaneGrid> {
    crate::lti::Discrete::new(sample_time_s)?;
    let nyquist = std::f64::consts::PI / sample_time_s;
    let points = points.max(2);
    let z_of = |zeta: f64, wn: f64| {
        let s = Complex64::new(-zeta * wn, wn * (1.0 - zeta * zeta).sqrt());
        let z = (s * sample_time_s).exp();
        [z.re, z.im]
    };
    let mut damping_curves = Vec::new();
    for &zeta in damping_ratios {
        if !(0.0..1.0).contains(&zeta) {
            return Err(Error::OutOfRange {
                name: "grid damping ratio".into(),
                value: zeta,
                expected: "0 ≤ ζ < 1".into(),
            });
        }
        let wn_max = nyquist / (1.0 - zeta * zeta).sqrt();
        let curve = (0..points)
            .map(|i| z_of(zeta, wn_max * i as f64 / (points - 1) as f64))
            .collect();
        damping_curves.push(GridCurve {
            value: zeta,
            points: curve,
        });
    }
    let mut frequency_curves = Vec::new();
    for &wn in natural_frequencies_rad_s {
        if !(wn > 0.0 && wn <= nyquist) {
            return Err(Error::OutOfRange {
                name: "grid natural frequency".into(),
                value: wn,
                expected: format!("0 < ωn ≤ π/T = {nyquist:.3} rad/s"),
            });
        }
        let curve = (0..points)
            .map(|i| z_of(i as f64 / (points - 1) as f64, wn))
            .collect();
        frequency_curves.push(GridCurve {
            value: wn,
            points: curve,
        });
    }
    Ok(ZPlaneGrid {
        sample_time_s,
        damping_curves,
        frequency_curves,
    })
}

/// The usual grid: ζ = 0, 0.1, …, 0.9 and ωn = π/(10T), 2π/(10T), …, π/T, 50 points a curve.
pub fn default_z_plane_grid(sample_time_s: f64) -> Result<ZPlaneGrid> {
    let nyquist = std::f64::consts::PI / sample_time_s;
    let zetas: Vec<f64> = (0..10).map(|i| i as f64 / 10.0).collect();
    let wns: Vec<f64> = (1..=10).map(|i| nyquist * i as f64 / 10.0).collect();
    z_plane_grid(sample_time_s, &zetas, &wns, 50)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Closed forms: |z| = e^{−ζωnT} and ∠z = ωn√(1−ζ²)T.
    #[test]
    fn mapping_in_closed_form_and_round_trip() {
        let t = 0.04;
        for (zeta, wn) in [(0.7, 20.0), (0.3, 50.0), (0.95, 3.0)] {
            let z = PoleTarget::new(zeta, wn).unwrap().z_plane_pole(t);
            assert!((z.norm() - (-zeta * wn * t).exp()).abs() < 1e-15);
            assert!((z.arg() - wn * (1.0 - zeta * zeta).sqrt() * t).abs() < 1e-14);
            let (z2, w2) = damping_and_frequency(z, t);
            assert!((z2 - zeta).abs() < 1e-12 && (w2 - wn).abs() < 1e-10);
        }
        assert!(PoleTarget::new(1.0, 1.0).is_err());
        assert!(PoleTarget::new(0.5, -1.0).is_err());
        assert!(
            PoleTarget::new(0.1, 100.0)
                .unwrap()
                .check_below_nyquist(t)
                .is_err()
        );
    }

    #[test]
    fn grid_curves_keep_their_value() {
        let t = 0.04;
        let grid = default_z_plane_grid(t).unwrap();
        assert_eq!(grid.damping_curves.len(), 10);
        for curve in &grid.damping_curves {
            for p in &curve.points[1..curve.points.len() - 1] {
                let (zeta, _) = damping_and_frequency(Complex64::new(p[0], p[1]), t);
                assert!(
                    (zeta - curve.value).abs() < 1e-9,
                    "{zeta} vs {}",
                    curve.value
                );
            }
        }
        for curve in &grid.frequency_curves[..9] {
            for p in &curve.points[..curve.points.len() - 1] {
                let (_, wn) = damping_and_frequency(Complex64::new(p[0], p[1]), t);
                assert!((wn - curve.value).abs() < 1e-9 * curve.value);
            }
        }
    }
}
