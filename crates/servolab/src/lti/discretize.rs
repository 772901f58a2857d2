//! Continuous → discrete conversion (ZOH, Tustin, matched pole-zero) and back (inverse ZOH).
//!
//! [`discretize`] (MATLAB `c2d`) turns a G(s) into a G(z) at sample time T:
//!
//! - [`Discretization::ZeroOrderHold`] is exact for a piecewise-constant input, the case of a D/A
//!   converter driving the plant. It is computed from a controllable-canonical realization
//!   (A, B, C, D): the matrix exponential of `[[A, B], [0, 0]]·T` gives Φ = e^{AT} and
//!   Γ = ∫₀ᵀ e^{Aτ} dτ B; the denominator is ∏(z − e^{pᵢT}) (exact pole mapping) and the numerator
//!   follows from the Markov parameters h₀ = D, hₖ = C Φ^{k−1} Γ by N(z) = den(z)·Σ hₖ z^{−k},
//!   truncated at zⁿ, which is exact because the product is a polynomial.
//! - [`Discretization::Tustin`] substitutes s = c (z − 1)/(z + 1) with c = 2/T, or
//!   c = ω₀ / tan(ω₀T/2) when prewarped at ω₀ (the responses then agree exactly at ω₀).
//! - [`Discretization::MatchedPoleZero`] maps every finite pole and zero by z = e^{sT}
//!   (a pole or zero at s = 0 goes to z = 1 exactly). Zeros at infinity go to z = −1: all of them
//!   with [`InfiniteZeros::ToMinusOne`], all but one with [`InfiniteZeros::KeepOneDelay`] (the
//!   "modified" rule of Franklin & Powell, which keeps the result strictly proper, like a ZOH
//!   plant). The gain is matched at low frequency: with q the net number of poles at s = 0,
//!   lim_{s→0} s^q G(s) = lim_{z→1} ((z − 1)/T)^q G(z), which for q = 0 is the ordinary DC gain.
//!
//! [`continuous_equivalent`] (MATLAB `d2c`, ZOH) inverts the ZOH: poles map back by
//! s = ln(z)/T, and the continuous numerator is found exactly by linear algebra, since the ZOH of
//! N(s)/den(s) is linear in the coefficients of N. It is what reads an identified G(z) as
//! K/(s(τs + 1)).
//!
//! ```
//! use servolab::lti::TransferFunction;
//! use servolab::lti::discretize::{discretize, Discretization};
//! let g1 = TransferFunction::continuous(&[6450.0], &[1.0, 0.4, 0.0]).unwrap();
//! let g = discretize(&g1, 0.04, Discretization::ZeroOrderHold).unwrap();
//! // `docs/domain.md`: about (5.13 z + 5.11)/((z - 1)(z - 0.9841)).
//! let num = g.numerator().descending();
//! assert!((num[0] - 5.1326).abs() < 1e-4 && (num[1] - 5.1053).abs() < 1e-4);
//! ```

use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::lti::{Continuous, Discrete, TransferFunction};
use crate::poly::Polynomial;

/// How to map a continuous system to discrete time.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "method", rename_all = "snake_case")]
pub enum Discretization {
    /// Zero-order hold: exact for piecewise-constant inputs.
    ZeroOrderHold,
    /// Bilinear (trapezoidal) rule, optionally prewarped to match at one frequency.
    Tustin {
        /// Frequency (rad/s) where continuous and discrete responses agree exactly; must be below
        /// the Nyquist frequency π/T.
        prewarp_rad_s: Option<f64>,
    },
    /// Pole-zero mapping z = e^{sT} with the gain matched at low frequency.
    MatchedPoleZero {
        /// Where the zeros at infinity go.
        infinite_zeros: InfiniteZeros,
    },
}

/// Where the matched pole-zero method puts the zeros of G(s) at infinity.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum InfiniteZeros {
    /// Every zero at infinity maps to z = −1 (a biproper result).
    ToMinusOne,
    /// All but one map to z = −1; one stays at infinity (a strictly proper result, one sample
    /// of delay, as a ZOH plant).
    KeepOneDelay,
}

/// Converts G(s) to G(z) at `sample_time_s` by `method`.
///
/// # Errors
/// An invalid sample time, or a result whose coefficients are not finite (a pole so fast that
/// e^{pT} overflows).
#[doc(alias = "c2d")]
pub fn discretize(
    system: &TransferFunction<Continuous>,
    sample_time_s: f64,
    method: Discretization,
) -> Result<TransferFunction<Discrete>> {
    let time_base = Discrete::new(sample_time_s)?;
    match method {
        Discretization::ZeroOrderHold => zero_order_hold(system, time_base),
        Discretization::Tustin { prewarp_rad_s } => tustin(system, time_base, prewarp_rad_s),
        Discretization::MatchedPoleZero { infinite_zeros } => {
            matched(system, time_base, infinite_zeros)
        }
    }
}

/// Controllable-canonical realization of a proper G(s): (A, B, C, D).
struct Realization {
    a: DMatrix<f64>,
    b: DVector<f64>,
    c: DVector<f64>,
    d: f64,
}

fn realize(system: &TransferFunction<Continuous>) -> Realization {
    let n = system.order();
    let den = system.denominator(); // monic
    let d = system.numerator().coefficient(n);
    let mut a = DMatrix::zeros(n, n);
    for i in 0..n.saturating_sub(1) {
        a[(i, i + 1)] = 1.0;
    }
    for j in 0..n {
        a[(n - 1, j)] = -den.coefficient(j);
    }
    let mut b = DVector::zeros(n);
    if n > 0 {
        b[n - 1] = 1.0;
    }
    // Strictly proper part: N(s) − d·den(s).
    let c = DVector::from_fn(n, |j, _| {
        system.numerator().coefficient(j) - d * den.coefficient(j)
    });
    Realization { a, b, c, d }
}

fn zero_order_hold(
    system: &TransferFunction<Continuous>,
    time_base: Discrete,
) -> Result<TransferFunction<Discrete>> {
    let t = time_base.sample_time_s();
    let n = system.order();
    if n == 0 {
        return TransferFunction::new(
            system.numerator().clone(),
            Polynomial::constant(1.0),
            time_base,
        );
    }
    let r = realize(system);
    let mut m = DMatrix::zeros(n + 1, n + 1);
    m.view_mut((0, 0), (n, n)).copy_from(&(&r.a * t));
    m.view_mut((0, n), (n, 1)).copy_from(&(&r.b * t));
    let e = m.exp();
    let phi = e.view((0, 0), (n, n)).into_owned();
    let gamma: DVector<f64> = e.view((0, n), (n, 1)).column(0).into_owned();
    if phi.iter().chain(gamma.iter()).any(|v| !v.is_finite()) {
        return Err(Error::Numerical {
            operation: "zero-order hold".into(),
            reason:
                "the matrix exponential overflowed; the system is too fast for this sample time"
                    .into(),
        });
    }
    // Markov parameters h0 = D, hk = C Φ^{k-1} Γ.
    let mut markov = Vec::with_capacity(n + 1);
    markov.push(r.d);
    let mut x = gamma;
    for _ in 0..n {
        markov.push(r.c.dot(&x));
        x = &phi * x;
    }
    let den = mapped_polynomial(&system.poles()?, t)?;
    let den_desc = den.descending(); // [1, δ1, …, δn]
    let num_desc: Vec<f64> = (0..=n)
        .map(|j| (0..=j).map(|i| den_desc[i] * markov[j - i]).sum())
        .collect();
    TransferFunction::new(Polynomial::from_descending(&num_desc), den, time_base)
}

/// ∏ (z − e^{rᵢT}) for roots rᵢ of the s-plane.
fn mapped_polynomial(roots: &[Complex64], t: f64) -> Result<Polynomial> {
    let mapped: Vec<Complex64> = roots.iter().map(|r| map_root(*r, t)).collect();
    Polynomial::from_roots(&mapped)
}

/// e^{rT}, exact for r = 0 and real r.
fn map_root(r: Complex64, t: f64) -> Complex64 {
    if r.im == 0.0 {
        Complex64::new((r.re * t).exp(), 0.0)
    } else {
        (r * t).exp()
    }
}

fn tustin(
    system: &TransferFunction<Continuous>,
    time_base: Discrete,
    prewarp_rad_s: Option<f64>,
) -> Result<TransferFunction<Discrete>> {
    let t = time_base.sample_time_s();
    let c = match prewarp_rad_s {
        None => 2.0 / t,
        Some(w) => {
            if !(w.is_finite() && w > 0.0 && w < time_base.nyquist_rad_s()) {
                return Err(Error::OutOfRange {
                    name: "prewarp frequency (rad/s)".into(),
                    value: w,
                    expected: format!("0 < ω < π/T = {} rad/s", time_base.nyquist_rad_s()),
                });
            }
            w / (w * t / 2.0).tan()
        }
    };
    let n = system.order();
    let z_minus_1 = Polynomial::from_descending(&[1.0, -1.0]);
    let z_plus_1 = Polynomial::from_descending(&[1.0, 1.0]);
    // P(s) = Σ pᵢ sⁱ  ↦  Σ pᵢ cⁱ (z − 1)ⁱ (z + 1)ⁿ⁻ⁱ
    let substitute = |p: &Polynomial| -> Polynomial {
        (0..=n).fold(Polynomial::zero(), |acc, i| {
            let term = power(&z_minus_1, i) * power(&z_plus_1, n - i);
            &acc + &term.scale(p.coefficient(i) * c.powi(i as i32))
        })
    };
    TransferFunction::new(
        substitute(system.numerator()),
        substitute(system.denominator()),
        time_base,
    )
}

fn power(p: &Polynomial, k: usize) -> Polynomial {
    (0..k).fold(Polynomial::constant(1.0), |acc, _| &acc * p)
}

fn matched(
    system: &TransferFunction<Continuous>,
    time_base: Discrete,
    infinite_zeros: InfiniteZeros,
) -> Result<TransferFunction<Discrete>> {
    let t = time_base.sample_time_s();
    let poles = system.poles()?;
    let zeros = system.zeros()?;
    let relative = poles.len() - zeros.len();
    let at_minus_one = match infinite_zeros {
        InfiniteZeros::ToMinusOne => relative,
        InfiniteZeros::KeepOneDelay => relative.saturating_sub(1),
    };
    let mut z_zeros: Vec<Complex64> = zeros.iter().map(|r| map_root(*r, t)).collect();
    z_zeros.extend(std::iter::repeat_n(Complex64::new(-1.0, 0.0), at_minus_one));
    let den = mapped_polynomial(&poles, t)?;
    let num = Polynomial::from_roots(&z_zeros)?;
    // Low-frequency gain matching with the integrators and differentiators at DC removed.
    let s_poles = system.denominator().zero_root_count();
    let s_zeros = system.numerator().zero_root_count();
    let cont_gain = system.numerator().deflate_zero_roots(s_zeros).eval(0.0)
        / system.denominator().deflate_zero_roots(s_poles).eval(0.0);
    let (num_rest, num_at_one) = strip_roots_at_one(&num, s_zeros);
    let (den_rest, den_at_one) = strip_roots_at_one(&den, s_poles);
    let q = den_at_one as i32 - num_at_one as i32;
    let disc_gain = num_rest.eval(1.0) / den_rest.eval(1.0) / t.powi(q);
    let k = cont_gain / disc_gain;
    if !k.is_finite() {
        return Err(Error::Numerical {
            operation: "matched pole-zero".into(),
            reason: "the low-frequency gain cannot be matched (a zero maps onto z = 1)".into(),
        });
    }
    TransferFunction::new(num.scale(k), den, time_base)
}

/// Divides out `count` roots at z = 1 (those mapped from s = 0), returning the rest.
fn strip_roots_at_one(p: &Polynomial, count: usize) -> (Polynomial, usize) {
    let mut rest = p.clone();
    for _ in 0..count {
        rest = super::synthetic_division(&rest, 1.0);
    }
    (rest, count)
}

/// The continuous system whose zero-order-hold equivalent is `system` (MATLAB `d2c`, ZOH).
///
/// Fails when a pole is at z = 0 (a pure delay) or on the negative real axis (no real
/// continuous equivalent), or when the linear system for the numerator is singular.
///
/// ```
/// use servolab::lti::TransferFunction;
/// use servolab::lti::discretize::{continuous_equivalent, discretize, Discretization};
/// let g1 = TransferFunction::continuous(&[6450.0], &[1.0, 0.4, 0.0]).unwrap();
/// let g = discretize(&g1, 0.04, Discretization::ZeroOrderHold).unwrap();
/// let back = continuous_equivalent(&g).unwrap();
/// assert!((back.numerator().coefficient(0) - 6450.0).abs() < 1e-6);
/// ```
#[doc(alias = "d2c")]
pub fn continuous_equivalent(
    system: &TransferFunction<Discrete>,
) -> Result<TransferFunction<Continuous>> {
    let t = system.sample_time_s();
    let n = system.order();
    let mut s_poles = Vec::with_capacity(n);
    for z in system.poles()? {
        if z.norm() < 1e-12 {
            return Err(Error::NoContinuousEquivalent {
                reason: "a pole at z = 0 is a pure delay, which no finite G(s) matches".into(),
            });
        }
        if z.im == 0.0 && z.re < 0.0 {
            return Err(Error::NoContinuousEquivalent {
                reason: format!(
                    "the real pole at z = {} is negative; ln(z) is complex without a conjugate \
                     partner, so no real G(s) has this ZOH equivalent",
                    z.re
                ),
            });
        }
        s_poles.push(if z.im == 0.0 {
            Complex64::new(z.re.ln() / t, 0.0)
        } else {
            z.ln() / t
        });
    }
    let den_c = Polynomial::from_roots(&s_poles)?;
    // Basis responses: ZOH of s^j / den_c(s), j = 0..n (j = n only for a biproper model).
    let biproper = !system.is_strictly_proper();
    let unknowns = if biproper { n + 1 } else { n };
    let target = system.numerator().descending_padded(n + 1);
    let mut basis = DMatrix::zeros(n + 1, unknowns);
    let mut den_d = None;
    for j in 0..unknowns {
        let mut coeffs = vec![0.0; j + 1];
        coeffs[0] = 1.0;
        let basis_tf = TransferFunction::new(
            Polynomial::from_descending(&coeffs),
            den_c.clone(),
            Continuous,
        )?;
        let g = zero_order_hold(&basis_tf, system.time_base())?;
        basis.set_column(
            j,
            &DVector::from_vec(g.numerator().descending_padded(n + 1)),
        );
        den_d.get_or_insert_with(|| g.denominator().clone());
    }
    // The target numerator is relative to the system's own denominator; rescale to den_d's
    // (both are monic with the same roots, so they agree to rounding).
    let rhs = DVector::from_vec(target);
    let solution = basis
        .clone()
        .svd(true, true)
        .solve(&rhs, 1e-14)
        .map_err(|e| Error::Numerical {
            operation: "inverse zero-order hold".into(),
            reason: e.to_string(),
        })?;
    let residual = (&basis * &solution - &rhs).norm() / rhs.norm().max(f64::MIN_POSITIVE);
    if !residual.is_finite() || residual > 1e-8 {
        return Err(Error::NoContinuousEquivalent {
            reason: format!("the numerator cannot be matched (relative residual {residual:.2e})"),
        });
    }
    let mut num_asc: Vec<f64> = solution.iter().copied().collect();
    num_asc.truncate(unknowns);
    TransferFunction::new(Polynomial::from_ascending(&num_asc), den_c, Continuous)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// ZOH of K/(s(s+a)) in closed form (Franklin, Powell & Workman, table of ZOH equivalents):
    /// G(z) = K/a² · [(aT − 1 + e^{−aT}) z + (1 − e^{−aT} − aT e^{−aT})] / ((z − 1)(z − e^{−aT})).
    #[test]
    fn zoh_of_integrator_lag_matches_closed_form() {
        for &(k, a, t) in &[(6450.0, 0.4, 0.04), (1.0, 3.0, 0.1), (250.0, 20.0, 0.01)] {
            let g = TransferFunction::continuous(&[k], &[1.0, a, 0.0]).unwrap();
            let d = discretize(&g, t, Discretization::ZeroOrderHold).unwrap();
            let e = (-a * t).exp();
            let n1 = k / (a * a) * (a * t - 1.0 + e);
            let n0 = k / (a * a) * (1.0 - e - a * t * e);
            let num = d.numerator().descending();
            let den = d.denominator().descending();
            // Tolerance 1e-12 relative: both are double-precision evaluations of the same formula.
            assert!(
                (num[0] - n1).abs() <= 1e-12 * n1.abs(),
                "{} vs {n1}",
                num[0]
            );
            assert!(
                (num[1] - n0).abs() <= 1e-12 * n1.abs(),
                "{} vs {n0}",
                num[1]
            );
            assert!((den[1] + 1.0 + e).abs() < 1e-14);
            assert!((den[2] - e).abs() < 1e-14);
        }
    }

    /// Tustin of a/(s + a): (aT/(2 + aT)) (z + 1)/(z − (2 − aT)/(2 + aT)), derived by hand.
    #[test]
    fn tustin_of_first_order_lag_by_hand() {
        let (a, t) = (3.0, 0.1);
        let g = TransferFunction::continuous(&[a], &[1.0, a]).unwrap();
        let d = discretize(
            &g,
            t,
            Discretization::Tustin {
                prewarp_rad_s: None,
            },
        )
        .unwrap();
        let k = a * t / (2.0 + a * t);
        let p = (2.0 - a * t) / (2.0 + a * t);
        let num = d.numerator().descending();
        let den = d.denominator().descending();
        assert!((num[0] - k).abs() < 1e-15 && (num[1] - k).abs() < 1e-15);
        assert!((den[1] + p).abs() < 1e-15);
    }

    /// With prewarping at ω₀ the discrete response equals the continuous one at ω₀.
    #[test]
    fn prewarped_tustin_matches_at_the_prewarp_frequency() {
        let g = TransferFunction::continuous(&[100.0], &[1.0, 2.0, 100.0]).unwrap();
        let w0 = 10.0;
        let t = 0.05;
        let d = discretize(
            &g,
            t,
            Discretization::Tustin {
                prewarp_rad_s: Some(w0),
            },
        )
        .unwrap();
        let gc = g.evaluate(Complex64::new(0.0, w0));
        let gd = d.evaluate(Complex64::from_polar(1.0, w0 * t));
        assert!((gc - gd).norm() < 1e-12 * gc.norm());
        assert!(
            discretize(
                &g,
                t,
                Discretization::Tustin {
                    prewarp_rad_s: Some(100.0)
                }
            )
            .is_err()
        );
    }

    /// Matched pole-zero of K/(s(s+a)), by hand: poles 1 and e^{−aT}; modified rule puts no zero
    /// at −1 for relative degree 2 minus one, i.e. one zero at −1:
    /// G(z) = K' (z + 1)/((z − 1)(z − e^{−aT})), with K' from the velocity-gain match
    /// K/a = K' · 2 / (T (1 − e^{−aT})).
    #[test]
    fn matched_of_integrator_lag_by_hand() {
        let (k, a, t) = (6450.0, 0.4, 0.04);
        let g = TransferFunction::continuous(&[k], &[1.0, a, 0.0]).unwrap();
        let d = discretize(
            &g,
            t,
            Discretization::MatchedPoleZero {
                infinite_zeros: InfiniteZeros::KeepOneDelay,
            },
        )
        .unwrap();
        let e = (-a * t).exp();
        let k_prime = k / a * t * (1.0 - e) / 2.0;
        let num = d.numerator().descending();
        assert_eq!(num.len(), 2);
        assert!((num[0] - k_prime).abs() < 1e-12 * k_prime);
        assert!((num[1] - k_prime).abs() < 1e-12 * k_prime);
        let all = discretize(
            &g,
            t,
            Discretization::MatchedPoleZero {
                infinite_zeros: InfiniteZeros::ToMinusOne,
            },
        )
        .unwrap();
        assert_eq!(all.numerator().degree(), Some(2));
        assert!((all.numerator().descending()[0] - k_prime / 2.0).abs() < 1e-12 * k_prime);
    }

    /// The ZOH model's step response equals the continuous step response at the samples. For
    /// G1 = K/(s(s+a)) the continuous step is y(t) = K/a (t − (1 − e^{−at})/a).
    #[test]
    fn zoh_step_equals_continuous_step_at_samples() {
        let (k, a, t) = (6450.0, 0.4, 0.04);
        let g = TransferFunction::continuous(&[k], &[1.0, a, 0.0]).unwrap();
        let d = discretize(&g, t, Discretization::ZeroOrderHold).unwrap();
        let y = crate::lti::time_response::step_response(&d, 200)
            .unwrap()
            .output;
        for (i, yk) in y.iter().enumerate() {
            let tk = i as f64 * t;
            let exact = k / a * (tk - (1.0 - (-a * tk).exp()) / a);
            assert!(
                (yk - exact).abs() <= 1e-9 * exact.abs().max(1.0),
                "k={i}: {yk} vs {exact}"
            );
        }
    }

    #[test]
    fn continuous_equivalent_inverts_zoh() {
        let g = TransferFunction::continuous(&[5.0, 2.0], &[1.0, 3.0, 7.0, 0.0]).unwrap();
        let d = discretize(&g, 0.1, Discretization::ZeroOrderHold).unwrap();
        let back = continuous_equivalent(&d).unwrap();
        // The recovered numerator has degree up to n - 1; its s² coefficient is rounding noise.
        let recovered = back.numerator().descending_padded(3);
        for (x, y) in recovered.iter().zip(g.numerator().descending_padded(3)) {
            assert!((x - y).abs() < 1e-8 * 5.0, "{x} vs {y}");
        }
        for (x, y) in back
            .denominator()
            .descending()
            .iter()
            .zip(g.denominator().descending())
        {
            assert!((x - y).abs() < 1e-8 * y.abs().max(1.0), "{x} vs {y}");
        }
        let delay = TransferFunction::discrete(&[1.0], &[1.0, 0.0], 0.1).unwrap();
        assert!(continuous_equivalent(&delay).is_err());
        let negative = TransferFunction::discrete(&[1.0], &[1.0, 0.5], 0.1).unwrap();
        assert!(continuous_equivalent(&negative).is_err());
    }
}
