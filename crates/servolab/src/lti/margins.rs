//! Gain and phase margins of a discrete loop, found exactly.
//!
//! [`margins`] (MATLAB `margin`/`allmargin`) takes the loop gain L(z) = D(z)G(z) and finds every
//! crossover on 0 < ω ≤ π/T by polynomial methods, then polishes each to machine precision:
//!
//! - On the unit circle, with x = cos(ωT), |N(e^{jωT})|² = Σ cₖ Tₖ(x) where Tₖ are the Chebyshev
//!   polynomials and cₖ the autocorrelations of N's coefficients. The gain crossovers
//!   |L| = 1 are the roots in [−1, 1] of the real polynomial Σ (cₖᴺ − cₖᴰ) Tₖ(x).
//! - Im(N(e^{jωT}) D(e^{−jωT})) = sin(ωT) Σ sₖ Uₖ₋₁(x) (Uₖ: Chebyshev polynomials of the second
//!   kind), so the phase crossovers (L real and negative) are the roots of Σ sₖ Uₖ₋₁(x) in
//!   (−1, 1) where Re L < 0, plus ω = π/T (z = −1) when L(−1) < 0, plus DC when L(1) is finite
//!   and negative.
//!
//! Working in x = cos ωT halves the degree and never evaluates anything at z = 1, so a loop with
//! an integrator (a pole at z = 1, the normal case for this servo) needs no special treatment;
//! this is where python-control's z-plane polynomial `H(z)H(1/z)` has failed (its issues #465,
//! #523, #544). Each root is then polished in ω by bisection on the exact function, keeping
//! tangent (double) crossings as found.
//!
//! Reported figures: every crossing, and the *minimum* margins as MATLAB's `margin` does: the
//! gain margin with the smallest |GM| in dB (the smallest gain change, up or down, that reaches
//! the stability boundary) and the phase margin with the smallest |PM|. Phase margin is
//! PM = 180° + ∠L(jωc), wrapped to (−180°, 180°]. Margins alone do not prove stability (an
//! unstable open loop may have positive margins and an unstable closed loop), so the result also
//! says whether the closed loop's poles, the roots of den + num, lie inside the unit circle.
//!
//! ```
//! use servolab::lti::TransferFunction;
//! use servolab::lti::margins::margins;
//! // python-control issue #465: c2d(2/(s(s+1)(s+2)), 0.05); MATLAB gives GM 2.79, PM 31.5°.
//! let gp = TransferFunction::continuous(&[2.0], &[1.0, 3.0, 2.0, 0.0]).unwrap();
//! let gz = servolab::lti::discretize::discretize(
//!     &gp, 0.05, servolab::lti::discretize::Discretization::ZeroOrderHold).unwrap();
//! let m = margins(&gz).unwrap();
//! let gm = m.gain_margin.unwrap();
//! assert!((gm.gain_margin_ratio - 2.79).abs() < 0.01);
//! assert!((m.phase_margin.unwrap().phase_margin_deg - 31.5).abs() < 0.1);
//! ```

use std::f64::consts::PI;

use num_complex::Complex64;
use serde::Serialize;

use crate::error::Result;
use crate::lti::{Discrete, TransferFunction};
use crate::poly::Polynomial;

/// A phase crossover (L real and negative) and the gain margin there.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct GainMargin {
    /// Gain margin 1/|L| at the phase crossover (a ratio).
    pub gain_margin_ratio: f64,
    /// The same in dB, −20 log10 |L|.
    pub gain_margin_db: f64,
    /// The phase-crossover frequency, rad/s.
    pub phase_crossover_rad_s: f64,
}

/// A gain crossover (|L| = 1) and the phase margin there.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PhaseMargin {
    /// Phase margin in degrees, 180° + ∠L, wrapped to (−180°, 180°].
    pub phase_margin_deg: f64,
    /// The gain-crossover frequency, rad/s.
    pub gain_crossover_rad_s: f64,
    /// Extra loop delay the loop tolerates, PM / ωc in seconds (`None` for PM ≤ 0).
    pub delay_margin_s: Option<f64>,
}

/// All crossovers of a discrete loop and its minimum margins.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StabilityMargins {
    /// The minimum gain margin; `None` when the phase never crosses −180° (infinite margin).
    pub gain_margin: Option<GainMargin>,
    /// The minimum phase margin; `None` when |L| never crosses 1.
    pub phase_margin: Option<PhaseMargin>,
    /// Every phase crossover, by increasing frequency.
    pub phase_crossings: Vec<GainMargin>,
    /// Every gain crossover, by increasing frequency.
    pub gain_crossings: Vec<PhaseMargin>,
    /// Whether all closed-loop poles (roots of den + num) lie strictly inside the unit circle.
    pub closed_loop_stable: bool,
    /// The largest closed-loop pole magnitude.
    pub closed_loop_spectral_radius: f64,
}

/// The crossovers and margins of the loop gain `loop_gain` = D(z)G(z) under unity negative
/// feedback.
///
/// # Errors
/// Roots that cannot be computed (non-finite coefficients).
#[doc(alias = "margin")]
#[doc(alias = "allmargin")]
#[doc(alias = "stability_margins")]
pub fn margins(loop_gain: &TransferFunction<Discrete>) -> Result<StabilityMargins> {
    let num = loop_gain.numerator().ascending();
    let den = loop_gain.denominator().ascending();
    let gain_crossings = gain_crossings(loop_gain)?;
    let phase_crossings = phase_crossings(loop_gain)?;
    let closed_loop = &Polynomial::from_ascending(den) + &Polynomial::from_ascending(num);
    let stability = crate::feedback::Stability::of_characteristic(&closed_loop)?;
    Ok(StabilityMargins {
        gain_margin: phase_crossings
            .iter()
            .copied()
            .min_by(|a, b| a.gain_margin_db.abs().total_cmp(&b.gain_margin_db.abs())),
        phase_margin: gain_crossings.iter().copied().min_by(|a, b| {
            a.phase_margin_deg
                .abs()
                .total_cmp(&b.phase_margin_deg.abs())
        }),
        phase_crossings,
        gain_crossings,
        closed_loop_stable: stability.stable,
        closed_loop_spectral_radius: stability.spectral_radius,
    })
}

/// Every gain crossover (|L(e^{jθ})| = 1, θ in (0, π]) with its phase margin, by frequency.
fn gain_crossings(loop_gain: &TransferFunction<Discrete>) -> Result<Vec<PhaseMargin>> {
    let t = loop_gain.sample_time_s();
    let num = loop_gain.numerator().ascending();
    let den = loop_gain.denominator().ascending();
    let eval = |theta: f64| {
        let z = Complex64::from_polar(1.0, theta);
        loop_gain.evaluate(z)
    };
    // Gain crossovers.
    let magnitude_poly = chebyshev_to_power(
        &difference(&autocorrelation(num), &autocorrelation(den)),
        Kind::First,
    );
    let mut gain_thetas = Vec::new();
    if !magnitude_poly.is_zero() {
        for x in real_roots_in_unit_interval(&magnitude_poly)? {
            let theta = x.clamp(-1.0, 1.0).acos();
            if theta > 0.0 {
                let f = |th: f64| eval(th).norm().ln();
                gain_thetas.push(polish(f, theta));
            }
        }
    }
    dedupe(&mut gain_thetas);
    Ok(gain_thetas
        .iter()
        .map(|&theta| {
            let l = eval(theta);
            let pm = wrap_180(180.0 + l.im.atan2(l.re).to_degrees());
            let wc = theta / t;
            PhaseMargin {
                phase_margin_deg: pm,
                gain_crossover_rad_s: wc,
                delay_margin_s: (pm > 0.0).then(|| pm.to_radians() / wc),
            }
        })
        .collect())
}

/// Every phase crossover (∠L = −180°) with its gain margin, by frequency, and a negative DC gain.
fn phase_crossings(loop_gain: &TransferFunction<Discrete>) -> Result<Vec<GainMargin>> {
    let t = loop_gain.sample_time_s();
    let num = loop_gain.numerator().ascending();
    let den = loop_gain.denominator().ascending();
    let eval = |theta: f64| {
        let z = Complex64::from_polar(1.0, theta);
        loop_gain.evaluate(z)
    };
    // Phase crossovers.
    let imaginary_poly = chebyshev_to_power(&cross_sine_coefficients(num, den), Kind::Second);
    let mut phase_thetas = Vec::new();
    if !imaginary_poly.is_zero() {
        for x in real_roots_in_unit_interval(&imaginary_poly)? {
            let theta = x.clamp(-1.0, 1.0).acos();
            if theta > 0.0 && theta < PI {
                let f = |th: f64| {
                    let l = eval(th);
                    l.im
                };
                phase_thetas.push(polish(f, theta));
            }
        }
    }
    let at_nyquist = eval(PI);
    if at_nyquist.re.is_finite() && at_nyquist.re < 0.0 {
        phase_thetas.push(PI);
    }
    dedupe(&mut phase_thetas);
    let mut phase_crossings: Vec<GainMargin> = phase_thetas
        .iter()
        .filter_map(|&theta| {
            let l = eval(theta);
            (l.re < 0.0 && l.norm() > 0.0).then(|| gain_margin_at(l.norm(), theta / t))
        })
        .collect();
    let dc = loop_gain.dc_gain().finite();
    if let Some(g) = dc.filter(|g| *g < 0.0) {
        phase_crossings.insert(0, gain_margin_at(g.abs(), 0.0));
    }
    Ok(phase_crossings)
}

fn gain_margin_at(magnitude: f64, omega: f64) -> GainMargin {
    GainMargin {
        gain_margin_ratio: 1.0 / magnitude,
        gain_margin_db: -20.0 * magnitude.log10(),
        phase_crossover_rad_s: omega,
    }
}

fn wrap_180(deg: f64) -> f64 {
    let w = deg - 360.0 * (deg / 360.0).floor(); // [0, 360)
    if w > 180.0 { w - 360.0 } else { w }
}

/// cₖ with |P(e^{jθ})|² = Σₖ cₖ cos(kθ): c₀ = Σ pᵢ², cₖ = 2 Σ pᵢ pᵢ₊ₖ.
fn autocorrelation(p: &[f64]) -> Vec<f64> {
    (0..p.len())
        .map(|k| {
            let s: f64 = (0..p.len() - k).map(|i| p[i] * p[i + k]).sum();
            if k == 0 { s } else { 2.0 * s }
        })
        .collect()
}

fn difference(a: &[f64], b: &[f64]) -> Vec<f64> {
    let n = a.len().max(b.len());
    (0..n)
        .map(|k| a.get(k).copied().unwrap_or(0.0) - b.get(k).copied().unwrap_or(0.0))
        .collect()
}

/// Coefficients aₖ (k ≥ 0) of Σ aₖ Uₖ(x) such that Im(N D̄)(e^{jθ}) = sin θ · Σ aₖ Uₖ(cos θ).
fn cross_sine_coefficients(num: &[f64], den: &[f64]) -> Vec<f64> {
    // N(z) D(1/z) = Σ_k w_k z^k, k = i - j; Im at e^{jθ} = Σ_{k>0} (w_k - w_{-k}) sin kθ,
    // and sin kθ = sin θ U_{k-1}(cos θ).
    let max_lag = num.len().max(den.len());
    let mut s = vec![0.0; max_lag];
    for (i, &n) in num.iter().enumerate() {
        for (j, &d) in den.iter().enumerate() {
            let k = i as isize - j as isize;
            if k > 0 {
                s[k as usize - 1] += n * d;
            } else if k < 0 {
                s[(-k) as usize - 1] -= n * d;
            }
        }
    }
    s
}

#[derive(Clone, Copy)]
enum Kind {
    First,
    Second,
}

/// Converts a Chebyshev series Σ aₖ Tₖ(x) (or Uₖ) to the power basis.
fn chebyshev_to_power(a: &[f64], kind: Kind) -> Polynomial {
    let two_x = Polynomial::from_ascending(&[0.0, 2.0]);
    let mut prev = Polynomial::constant(1.0); // T0 = U0 = 1
    let mut cur = match kind {
        Kind::First => Polynomial::from_ascending(&[0.0, 1.0]), // T1 = x
        Kind::Second => two_x.clone(),                          // U1 = 2x
    };
    let mut acc = Polynomial::zero();
    for (k, &ak) in a.iter().enumerate() {
        let basis = match k {
            0 => prev.clone(),
            1 => cur.clone(),
            _ => {
                let next = &(&two_x * &cur) - &prev;
                prev = std::mem::replace(&mut cur, next);
                cur.clone()
            }
        };
        acc = &acc + &basis.scale(ak);
    }
    acc
}

/// Real roots of `p` in [−1, 1] (with a small tolerance for rounding), sorted.
fn real_roots_in_unit_interval(p: &Polynomial) -> Result<Vec<f64>> {
    let scale = p.ascending().iter().map(|c| c.abs()).fold(0.0, f64::max);
    let trimmed = trim_small_leading(p, scale);
    let mut out: Vec<f64> = trimmed
        .roots()?
        .into_iter()
        .filter(|r| r.im.abs() < 1e-6 && r.re >= -1.0 - 1e-9 && r.re <= 1.0 + 1e-9)
        .map(|r| r.re)
        .collect();
    out.sort_by(f64::total_cmp);
    Ok(out)
}

/// Drops leading coefficients that are rounding noise relative to the largest one.
fn trim_small_leading(p: &Polynomial, scale: f64) -> Polynomial {
    let mut asc = p.ascending().to_vec();
    while asc.len() > 1 && asc.last().is_some_and(|c| c.abs() <= 1e-14 * scale) {
        asc.pop();
    }
    Polynomial::from_ascending(&asc)
}

/// Refines a root θ₀ of `f` by bisection in a bracket around it; keeps θ₀ if no sign change is
/// found (a tangent crossing).
fn polish(f: impl Fn(f64) -> f64, theta0: f64) -> f64 {
    let f0 = f(theta0);
    if f0 == 0.0 {
        return theta0;
    }
    let mut width = 1e-9 * theta0.max(1e-6);
    for _ in 0..12 {
        let (a, b) = (
            (theta0 - width).max(f64::MIN_POSITIVE),
            (theta0 + width).min(PI),
        );
        let (fa, fb) = (f(a), f(b));
        if fa.signum() != fb.signum() {
            return bisect(&f, a, b, fa);
        }
        width *= 10.0;
        if width > 0.01 {
            break;
        }
    }
    theta0
}

fn bisect(f: &impl Fn(f64) -> f64, mut a: f64, mut b: f64, mut fa: f64) -> f64 {
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        if m <= a || m >= b {
            break;
        }
        let fm = f(m);
        if fm == 0.0 {
            return m;
        }
        if fm.signum() == fa.signum() {
            a = m;
            fa = fm;
        } else {
            b = m;
        }
    }
    0.5 * (a + b)
}

fn dedupe(v: &mut Vec<f64>) {
    v.sort_by(f64::total_cmp);
    v.dedup_by(|a, b| (*a - *b).abs() <= 1e-10 * b.abs().max(1e-12));
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chebyshev_identities() {
        // |1 + z|² on the unit circle = 2 + 2 cos θ = 2 + 2x.
        let p = chebyshev_to_power(&autocorrelation(&[1.0, 1.0]), Kind::First);
        assert_eq!(p.ascending(), &[2.0, 2.0]);
        // U2(x) = 4x² - 1
        let u2 = chebyshev_to_power(&[0.0, 0.0, 1.0], Kind::Second);
        assert_eq!(u2.ascending(), &[-1.0, 0.0, 4.0]);
    }

    #[test]
    fn integrator_loop_crossover_in_closed_form() {
        // L = k/(z - 1): |L| = k / (2 sin(θ/2)) = 1 at θ = 2 asin(k/2);
        // ∠L = -(π + θ)/2 so PM = 90° - θ/2 (degrees). Closed loop pole 1 - k.
        let k = 0.5;
        let t = 0.04;
        let l = TransferFunction::discrete(&[k], &[1.0, -1.0], t).unwrap();
        let m = margins(&l).unwrap();
        let theta = 2.0 * (k / 2.0f64).asin();
        let pm = m.phase_margin.unwrap();
        assert!((pm.gain_crossover_rad_s - theta / t).abs() < 1e-12 * theta / t);
        assert!((pm.phase_margin_deg - (90.0 - theta.to_degrees() / 2.0)).abs() < 1e-10);
        // Phase -180° only at Nyquist: |L(-1)| = k/2, GM = 2/k.
        let gm = m.gain_margin.unwrap();
        assert!((gm.gain_margin_ratio - 2.0 / k).abs() < 1e-12);
        assert!((gm.phase_crossover_rad_s - PI / t).abs() < 1e-12);
        assert!(m.closed_loop_stable);
    }

    #[test]
    fn no_crossing_means_none() {
        // L = 0.1/(z - 0.5): |L| ≤ 0.2 everywhere, phase crossover at Nyquist only.
        let l = TransferFunction::discrete(&[0.1], &[1.0, -0.5], 1.0).unwrap();
        let m = margins(&l).unwrap();
        assert!(m.phase_margin.is_none());
        assert!(m.gain_crossings.is_empty());
        let gm = m.gain_margin.unwrap();
        assert!((gm.gain_margin_ratio - 15.0).abs() < 1e-12); // |L(-1)| = 0.1/1.5
    }

    #[test]
    fn wrap_is_half_open() {
        assert_eq!(wrap_180(180.0), 180.0);
        assert_eq!(wrap_180(-180.0), 180.0);
        assert_eq!(wrap_180(190.0), -170.0);
        assert_eq!(wrap_180(45.0), 45.0);
    }
}
