//! Linear time-invariant SISO systems as transfer functions, with the time base in the type.
//!
//! [`TransferFunction<Continuous>`] is a function of s; [`TransferFunction<Discrete>`] is a
//! function of z and carries its sample time in seconds. The two cannot be mixed: `series`,
//! `parallel` and `feedback` only combine systems of the same time base, and two discrete
//! systems only if their sample times agree.
//!
//! Conventions:
//! - numerator and denominator are [`Polynomial`]s in s or z, built from *descending* coefficient
//!   lists by the convenience constructors (as MATLAB's `tf(num, den)`);
//! - the denominator is stored monic (divided by its leading coefficient), so two equal systems
//!   have equal coefficients;
//! - only proper systems exist (numerator degree ≤ denominator degree): the constructors reject
//!   improper ones;
//! - the ARX form of `docs/domain.md`, `G(z) = (b1 z⁻¹ + … + bn z⁻ⁿ) / (1 − a1 z⁻¹ − … − an z⁻ⁿ)`, is
//!   [`TransferFunction::from_arx`] (note the minus signs: a1 ≈ 2 for a double integrator).
//!
//! ```
//! use servolab::lti::TransferFunction;
//! // G1(s) = 6450 / (s (s + 0.4)) counts/V
//! let g1 = TransferFunction::continuous(&[6450.0], &[1.0, 0.4, 0.0]).unwrap();
//! assert_eq!(g1.poles().unwrap().len(), 2);
//! assert!(g1.dc_gain().is_infinite()); // the integrator
//! ```

pub mod discretize;
pub mod frequency;
mod lane_math;
pub mod margins;
pub mod time_response;

use std::fmt;

use num_complex::Complex64;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::poly::Polynomial;

mod sealed {
    pub trait Sealed {}
}

/// The time base of a system: [`Continuous`] or [`Discrete`].
pub trait TimeBase: Copy + fmt::Debug + PartialEq + Serialize + sealed::Sealed {
    /// The transform variable, `'s'` or `'z'`.
    const VARIABLE: char;

    /// The sample time in seconds, `None` for continuous time.
    fn sample_time(&self) -> Option<f64>;

    /// The point of the s- or z-plane that corresponds to the real frequency ω (rad/s):
    /// jω in continuous time, e^{jωT} in discrete time.
    fn frequency_point(&self, omega_rad_s: f64) -> Complex64;

    /// The point corresponding to DC: s = 0 or z = 1.
    fn dc_point(&self) -> f64;

    /// Checks two time bases can be combined.
    fn check_compatible(&self, other: &Self) -> Result<()>;
}

/// Continuous time (the Laplace variable s).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Continuous;

impl sealed::Sealed for Continuous {}

impl TimeBase for Continuous {
    const VARIABLE: char = 's';

    fn sample_time(&self) -> Option<f64> {
        None
    }

    fn frequency_point(&self, omega_rad_s: f64) -> Complex64 {
        Complex64::new(0.0, omega_rad_s)
    }

    fn dc_point(&self) -> f64 {
        0.0
    }

    fn check_compatible(&self, _other: &Self) -> Result<()> {
        Ok(())
    }
}

/// Discrete time (the z-transform variable), with its sample time.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "DiscreteRepr")]
pub struct Discrete {
    sample_time_s: f64,
}

#[derive(Deserialize)]
struct DiscreteRepr {
    sample_time_s: f64,
}

impl TryFrom<DiscreteRepr> for Discrete {
    type Error = Error;
    fn try_from(r: DiscreteRepr) -> Result<Self> {
        Discrete::new(r.sample_time_s)
    }
}

impl Discrete {
    /// A discrete time base; the sample time must be finite and positive.
    ///
    /// ```
    /// # use servolab::lti::Discrete;
    /// assert!(Discrete::new(0.04).is_ok());
    /// assert!(Discrete::new(0.0).is_err());
    /// ```
    pub fn new(sample_time_s: f64) -> Result<Self> {
        if sample_time_s.is_finite() && sample_time_s > 0.0 {
            Ok(Discrete { sample_time_s })
        } else {
            Err(Error::InvalidSampleTime { sample_time_s })
        }
    }

    /// Whether `other` is the same time base (sample times equal to 1e-12 relative).
    pub fn same_as(&self, other: &Discrete) -> bool {
        self.check_compatible(other).is_ok()
    }

    /// Requires `other` to be the same time base: `this` and `that` name the two things whose
    /// sample times are compared, `advice` says what to do if they differ.
    ///
    /// ```
    /// # use servolab::lti::Discrete;
    /// let (a, b) = (Discrete::new(0.02).unwrap(), Discrete::new(0.04).unwrap());
    /// let e = a.require_same(&b, "the controller", "the rig", "redesign it").unwrap_err();
    /// assert!(e.to_string().contains("0.02 s") && e.to_string().contains("0.04 s"));
    /// ```
    ///
    /// # Errors
    /// [`Error::TimeBaseMismatch`] naming both sample times.
    pub fn require_same(
        &self,
        other: &Discrete,
        this: &str,
        that: &str,
        advice: &str,
    ) -> Result<()> {
        if self.same_as(other) {
            Ok(())
        } else {
            Err(Error::TimeBaseMismatch {
                this: this.into(),
                this_s: self.sample_time_s,
                that: that.into(),
                that_s: other.sample_time_s,
                advice: advice.into(),
            })
        }
    }

    /// The sample time in seconds.
    pub fn sample_time_s(&self) -> f64 {
        self.sample_time_s
    }

    /// The Nyquist frequency π/T in rad/s.
    pub fn nyquist_rad_s(&self) -> f64 {
        std::f64::consts::PI / self.sample_time_s
    }
}

impl sealed::Sealed for Discrete {}

impl TimeBase for Discrete {
    const VARIABLE: char = 'z';

    fn sample_time(&self) -> Option<f64> {
        Some(self.sample_time_s)
    }

    fn frequency_point(&self, omega_rad_s: f64) -> Complex64 {
        Complex64::from_polar(1.0, omega_rad_s * self.sample_time_s)
    }

    fn dc_point(&self) -> f64 {
        1.0
    }

    fn check_compatible(&self, other: &Self) -> Result<()> {
        let (a, b) = (self.sample_time_s, other.sample_time_s);
        if (a - b).abs() <= 1e-12 * a.max(b) {
            Ok(())
        } else {
            Err(Error::SampleTimeMismatch {
                left_s: a,
                right_s: b,
            })
        }
    }
}

/// The DC gain of a system: finite, or infinite because of integrators.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum DcGain {
    /// A finite gain G(0) (continuous) or G(1) (discrete).
    Finite {
        /// The gain.
        gain: f64,
    },
    /// An infinite gain: the denominator has `integrators` more roots at DC than the numerator.
    Infinite {
        /// Net number of poles at s = 0 (z = 1).
        integrators: usize,
    },
}

impl DcGain {
    /// True for [`DcGain::Infinite`].
    pub fn is_infinite(&self) -> bool {
        matches!(self, DcGain::Infinite { .. })
    }

    /// The finite gain, if it is finite.
    pub fn finite(&self) -> Option<f64> {
        match *self {
            DcGain::Finite { gain } => Some(gain),
            DcGain::Infinite { .. } => None,
        }
    }
}

/// A proper SISO transfer function N/D in s or z.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(
    try_from = "TransferFunctionRepr<T>",
    bound(deserialize = "T: TimeBase + Deserialize<'de>")
)]
pub struct TransferFunction<T: TimeBase> {
    numerator: Polynomial,
    denominator: Polynomial,
    time_base: T,
}

#[derive(Deserialize)]
struct TransferFunctionRepr<T> {
    numerator: Polynomial,
    denominator: Polynomial,
    time_base: T,
}

impl<T: TimeBase> TryFrom<TransferFunctionRepr<T>> for TransferFunction<T> {
    type Error = Error;
    fn try_from(r: TransferFunctionRepr<T>) -> Result<Self> {
        TransferFunction::new(r.numerator, r.denominator, r.time_base)
    }
}

impl TransferFunction<Continuous> {
    /// G(s) from descending coefficient lists, as MATLAB's `tf(num, den)`.
    ///
    /// ```
    /// # use servolab::lti::TransferFunction;
    /// let g = TransferFunction::continuous(&[1.0], &[1.0, 1.0]).unwrap(); // 1/(s+1)
    /// assert_eq!(g.dc_gain().finite(), Some(1.0));
    /// ```
    pub fn continuous(numerator: &[f64], denominator: &[f64]) -> Result<Self> {
        Self::new(
            Polynomial::from_descending(numerator),
            Polynomial::from_descending(denominator),
            Continuous,
        )
    }
}

impl TransferFunction<Discrete> {
    /// G(z) from descending coefficient lists and the sample time, as MATLAB's `tf(num, den, T)`.
    ///
    /// ```
    /// # use servolab::lti::TransferFunction;
    /// let g = TransferFunction::discrete(&[5.13, 5.11], &[1.0, -1.9841, 0.9841], 0.04).unwrap();
    /// assert!(g.is_strictly_proper());
    /// ```
    pub fn discrete(numerator: &[f64], denominator: &[f64], sample_time_s: f64) -> Result<Self> {
        Self::new(
            Polynomial::from_descending(numerator),
            Polynomial::from_descending(denominator),
            Discrete::new(sample_time_s)?,
        )
    }

    /// G(z) from the ARX coefficients of `docs/domain.md`:
    /// `y(k) = a1 y(k-1) + … + an y(k-n) + b1 u(k-1) + … + bm u(k-m)`, i.e.
    /// `G(z) = (b1 z⁻¹ + … + bm z⁻ᵐ) / (1 − a1 z⁻¹ − … − an z⁻ⁿ)`.
    ///
    /// Both lists start at lag one; a pure input delay is written as leading zeros in `b`.
    ///
    /// ```
    /// # use servolab::lti::TransferFunction;
    /// // y(k) = 2 y(k-1) - y(k-2) + u(k-1): a double integrator, a1 = 2, a2 = -1.
    /// let g = TransferFunction::from_arx(&[2.0, -1.0], &[1.0], 0.04).unwrap();
    /// assert_eq!(g.denominator().descending(), vec![1.0, -2.0, 1.0]);
    /// assert_eq!(g.numerator().descending(), vec![1.0, 0.0]);
    /// ```
    pub fn from_arx(a: &[f64], b: &[f64], sample_time_s: f64) -> Result<Self> {
        Error::check_finite("ARX a coefficients", a)?;
        Error::check_finite("ARX b coefficients", b)?;
        let n = a.len().max(b.len());
        // Multiply through by zⁿ: den = zⁿ − a1 zⁿ⁻¹ − … − an ; num = b1 zⁿ⁻¹ + … + bm zⁿ⁻ᵐ.
        let mut den = vec![0.0; n + 1];
        den[0] = 1.0;
        for (i, &ai) in a.iter().enumerate() {
            den[i + 1] = -ai;
        }
        let mut num = vec![0.0; n + 1];
        for (i, &bi) in b.iter().enumerate() {
            num[i + 1] = bi;
        }
        Self::discrete(&num, &den, sample_time_s)
    }

    /// The ARX coefficients `(a, b)` of this model in `docs/domain.md`'s sign convention, both of length
    /// n = denominator degree (the inverse of [`TransferFunction::from_arx`]). A biproper model
    /// has no ARX form and is an error.
    pub fn to_arx(&self) -> Result<(Vec<f64>, Vec<f64>)> {
        if !self.is_strictly_proper() {
            return Err(Error::NotStrictlyProper {
                what: "an ARX model".into(),
            });
        }
        let n = self.order();
        let a = (1..=n)
            .map(|i| -self.denominator.coefficient(n - i))
            .collect();
        let b = (1..=n).map(|i| self.numerator.coefficient(n - i)).collect();
        Ok((a, b))
    }

    /// The sample time in seconds.
    pub fn sample_time_s(&self) -> f64 {
        self.time_base.sample_time_s
    }
}

impl<T: TimeBase> TransferFunction<T> {
    /// Builds N/D on a time base, validating it: finite coefficients, a non-zero denominator and a
    /// proper ratio. The denominator is made monic.
    pub fn new(numerator: Polynomial, denominator: Polynomial, time_base: T) -> Result<Self> {
        Error::check_finite("transfer-function numerator", numerator.ascending())?;
        Error::check_finite("transfer-function denominator", denominator.ascending())?;
        let Some(den_degree) = denominator.degree() else {
            return Err(Error::ZeroDenominator {
                what: "transfer-function denominator".into(),
            });
        };
        if let Some(num_degree) = numerator.degree()
            && num_degree > den_degree
        {
            return Err(Error::Improper {
                what: "the transfer function".into(),
                numerator_degree: num_degree,
                denominator_degree: den_degree,
            });
        }
        let lead = denominator.leading();
        let (numerator, denominator) = (numerator.scale(1.0 / lead), denominator.scale(1.0 / lead));
        Error::check_finite("normalized numerator", numerator.ascending())?;
        Error::check_finite("normalized denominator", denominator.ascending())?;
        Ok(TransferFunction {
            numerator,
            denominator,
            time_base,
        })
    }

    /// The transfer function K·∏(x − zᵢ)/∏(x − pᵢ); complex zeros and poles in conjugate pairs.
    ///
    /// ```
    /// # use servolab::lti::{TransferFunction, Continuous};
    /// # use num_complex::Complex64;
    /// let g = TransferFunction::from_zeros_poles_gain(&[], &[Complex64::new(0.0, 0.0)], 2.0, Continuous).unwrap();
    /// assert_eq!(g.denominator().descending(), vec![1.0, 0.0]);
    /// ```
    pub fn from_zeros_poles_gain(
        zeros: &[Complex64],
        poles: &[Complex64],
        gain: f64,
        time_base: T,
    ) -> Result<Self> {
        Error::check_finite("gain", &[gain])?;
        let num = Polynomial::from_roots(zeros)?.scale(gain);
        let den = Polynomial::from_roots(poles)?;
        Self::new(num, den, time_base)
    }

    /// The numerator polynomial.
    pub fn numerator(&self) -> &Polynomial {
        &self.numerator
    }

    /// The (monic) denominator polynomial.
    pub fn denominator(&self) -> &Polynomial {
        &self.denominator
    }

    /// The time base.
    pub fn time_base(&self) -> T {
        self.time_base
    }

    /// The order: the degree of the denominator.
    pub fn order(&self) -> usize {
        self.denominator.degree().unwrap_or(0)
    }

    /// Denominator degree minus numerator degree (the number of zeros at infinity). A zero
    /// numerator counts as relative degree equal to the order.
    pub fn relative_degree(&self) -> usize {
        self.order() - self.numerator.degree().unwrap_or(0)
    }

    /// True if the numerator degree equals the denominator degree or less.
    pub fn is_proper(&self) -> bool {
        self.numerator.degree().is_none_or(|d| d <= self.order())
    }

    /// True if the numerator degree is below the denominator degree (or the numerator is zero).
    pub fn is_strictly_proper(&self) -> bool {
        self.numerator.degree().is_none_or(|d| d < self.order())
    }

    /// The poles (roots of the denominator).
    pub fn poles(&self) -> Result<Vec<Complex64>> {
        self.denominator.roots()
    }

    /// The finite zeros (roots of the numerator).
    pub fn zeros(&self) -> Result<Vec<Complex64>> {
        self.numerator.roots()
    }

    /// The high-frequency gain factor K of the zeros-poles-gain form (numerator leading
    /// coefficient, the denominator being monic).
    pub fn zpk_gain(&self) -> f64 {
        self.numerator.leading()
    }

    /// Evaluates G at a complex point of the s- or z-plane.
    pub fn evaluate(&self, x: Complex64) -> Complex64 {
        self.numerator.eval_complex(x) / self.denominator.eval_complex(x)
    }

    /// The DC gain G(0) (continuous) or G(1) (discrete), or [`DcGain::Infinite`] when the
    /// system has integrators there.
    ///
    /// Roots at DC are detected with a relative tolerance of 1e-12 of the coefficient sum (a pole
    /// built as exactly 1 may be off by rounding in the expanded coefficients) and cancelled
    /// between numerator and denominator before the gain is evaluated.
    pub fn dc_gain(&self) -> DcGain {
        let x0 = self.time_base.dc_point();
        let (num_roots, num_rest) = split_roots_at(&self.numerator, x0);
        let (den_roots, den_rest) = split_roots_at(&self.denominator, x0);
        if den_roots > num_roots {
            DcGain::Infinite {
                integrators: den_roots - num_roots,
            }
        } else if num_roots > den_roots || num_rest.is_zero() {
            DcGain::Finite { gain: 0.0 }
        } else {
            DcGain::Finite {
                gain: num_rest.eval(x0) / den_rest.eval(x0),
            }
        }
    }

    /// Multiplies the system by a constant.
    pub fn scale(&self, k: f64) -> Result<Self> {
        Self::new(
            self.numerator.scale(k),
            self.denominator.clone(),
            self.time_base,
        )
    }

    /// The series connection `self · other`.
    pub fn series(&self, other: &Self) -> Result<Self> {
        self.time_base.check_compatible(&other.time_base)?;
        Self::new(
            &self.numerator * &other.numerator,
            &self.denominator * &other.denominator,
            self.time_base,
        )
    }

    /// The parallel connection `self + other`.
    pub fn parallel(&self, other: &Self) -> Result<Self> {
        self.time_base.check_compatible(&other.time_base)?;
        let num = &(&self.numerator * &other.denominator) + &(&other.numerator * &self.denominator);
        Self::new(num, &self.denominator * &other.denominator, self.time_base)
    }

    /// Negative feedback of `self` (forward path) around `feedback` (return path):
    /// `self / (1 + self · feedback)`.
    pub fn feedback(&self, feedback: &Self) -> Result<Self> {
        self.time_base.check_compatible(&feedback.time_base)?;
        let num = &self.numerator * &feedback.denominator;
        let den =
            &(&self.denominator * &feedback.denominator) + &(&self.numerator * &feedback.numerator);
        if den.is_zero() {
            return Err(Error::ZeroDenominator {
                what: "the closed loop 1 + L".into(),
            });
        }
        Self::new(num, den, self.time_base)
    }

    /// Unity negative feedback `L / (1 + L)`: the closed loop from r to y for loop gain `self`.
    ///
    /// Its poles are the roots of `den + num`.
    ///
    /// ```
    /// # use servolab::lti::TransferFunction;
    /// let l = TransferFunction::discrete(&[0.5], &[1.0, -1.0], 1.0).unwrap(); // 0.5/(z-1)
    /// let t = l.unity_feedback().unwrap();
    /// assert_eq!(t.denominator().descending(), vec![1.0, -0.5]);
    /// ```
    pub fn unity_feedback(&self) -> Result<Self> {
        let den = &self.denominator + &self.numerator;
        if den.is_zero() {
            return Err(Error::ZeroDenominator {
                what: "the closed loop 1 + L".into(),
            });
        }
        Self::new(self.numerator.clone(), den, self.time_base)
    }
}

/// Splits `p` into (number of roots at `x0`, p / (x − x0)^count).
pub(crate) fn split_roots_at(p: &Polynomial, x0: f64) -> (usize, Polynomial) {
    let mut count = 0;
    let mut rest = p.clone();
    while let Some(d) = rest.degree() {
        if d == 0 {
            break;
        }
        let scale: f64 = (rest.ascending().iter().enumerate())
            .map(|(i, c)| (c * x0.powi(i as i32)).abs())
            .sum();
        if rest.eval(x0).abs() > 1e-12 * scale {
            break;
        }
        rest = synthetic_division(&rest, x0);
        count += 1;
    }
    (count, rest)
}

/// p(x) / (x − x0), dropping the (near-zero) remainder.
pub(crate) fn synthetic_division(p: &Polynomial, x0: f64) -> Polynomial {
    let desc = p.descending();
    let mut quotient = Vec::with_capacity(desc.len().saturating_sub(1));
    let mut acc = 0.0;
    for &c in &desc[..desc.len().saturating_sub(1)] {
        acc = acc * x0 + c;
        quotient.push(acc);
    }
    Polynomial::from_descending(&quotient)
}

/// Writes a polynomial as `5.13 z + 5.11` with `var` as the variable.
pub fn format_polynomial(p: &Polynomial, var: char) -> String {
    let desc = p.descending();
    if desc.is_empty() {
        return "0".into();
    }
    let n = desc.len() - 1;
    let mut out = String::new();
    for (i, &c) in desc.iter().enumerate() {
        let power = n - i;
        if c == 0.0 && n > 0 {
            continue;
        }
        let sign = if c < 0.0 { "-" } else { "+" };
        let magnitude = c.abs();
        if out.is_empty() {
            if c < 0.0 {
                out.push('-');
            }
        } else {
            out.push_str(&format!(" {sign} "));
        }
        let show_coefficient = magnitude != 1.0 || power == 0;
        if show_coefficient {
            out.push_str(&format!("{magnitude:.6}"));
            trim_zeros(&mut out);
        }
        match power {
            0 => {}
            1 => out.push_str(&format!("{}{var}", if show_coefficient { " " } else { "" })),
            _ => out.push_str(&format!(
                "{}{var}^{power}",
                if show_coefficient { " " } else { "" }
            )),
        }
    }
    out
}

fn trim_zeros(s: &mut String) {
    if s.contains('.') {
        while s.ends_with('0') {
            s.pop();
        }
        if s.ends_with('.') {
            s.pop();
        }
    }
}

impl<T: TimeBase> fmt::Display for TransferFunction<T> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "({}) / ({})",
            format_polynomial(&self.numerator, T::VARIABLE),
            format_polynomial(&self.denominator, T::VARIABLE)
        )?;
        if let Some(t) = self.time_base.sample_time() {
            write!(f, "  [T = {t} s]")?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn improper_and_zero_denominators_are_rejected() {
        assert!(matches!(
            TransferFunction::discrete(&[1.0, 0.0, 0.0], &[1.0, 0.5], 0.1),
            Err(Error::Improper { .. })
        ));
        assert!(matches!(
            TransferFunction::continuous(&[1.0], &[0.0, 0.0]),
            Err(Error::ZeroDenominator { .. })
        ));
        assert!(matches!(
            TransferFunction::continuous(&[1.0], &[]),
            Err(Error::ZeroDenominator { .. })
        ));
        assert!(matches!(
            TransferFunction::continuous(&[f64::NAN], &[1.0, 1.0]),
            Err(Error::NonFinite { .. })
        ));
        assert!(matches!(
            TransferFunction::discrete(&[1.0], &[1.0, 1.0], -0.1),
            Err(Error::InvalidSampleTime { .. })
        ));
    }

    #[test]
    fn dc_gain_of_integrator_is_infinite_and_cancellation_works() {
        let g = TransferFunction::discrete(&[5.13, 5.11], &[1.0, -1.9841, 0.9841], 0.04).unwrap();
        assert_eq!(g.dc_gain(), DcGain::Infinite { integrators: 1 });
        // (z-1)/((z-1)(z-0.5)) has DC gain 1/(1-0.5) = 2 after cancellation.
        let h = TransferFunction::discrete(&[1.0, -1.0], &[1.0, -1.5, 0.5], 1.0).unwrap();
        assert!((h.dc_gain().finite().unwrap() - 2.0).abs() < 1e-12);
    }

    #[test]
    fn mixing_sample_times_is_an_error() {
        let a = TransferFunction::discrete(&[1.0], &[1.0, -0.5], 0.04).unwrap();
        let b = TransferFunction::discrete(&[1.0], &[1.0, -0.5], 0.05).unwrap();
        assert!(matches!(
            a.series(&b),
            Err(Error::SampleTimeMismatch { .. })
        ));
    }

    #[test]
    fn feedback_poles_are_roots_of_den_plus_k_num() {
        // L = K (z + 0.5)/((z - 1)(z - 0.8)), K = 0.3 ; den + K num = z² - 1.5 z + 0.95
        let l = TransferFunction::discrete(&[0.3, 0.15], &[1.0, -1.8, 0.8], 1.0).unwrap();
        let t = l.unity_feedback().unwrap();
        let expected = [1.0, -1.8 + 0.3, 0.8 + 0.15];
        for (a, b) in t.denominator().descending().iter().zip(expected) {
            assert!((a - b).abs() < 1e-15);
        }
    }

    #[test]
    fn arx_round_trip() {
        let a = [1.9841, -0.9841];
        let b = [5.13, 5.11];
        let g = TransferFunction::from_arx(&a, &b, 0.04).unwrap();
        let (a2, b2) = g.to_arx().unwrap();
        assert_eq!(a2, a);
        assert_eq!(b2, b);
    }

    #[test]
    fn display_is_readable() {
        let g = TransferFunction::discrete(&[5.13, 5.11], &[1.0, -1.9841, 0.9841], 0.04).unwrap();
        assert_eq!(
            g.to_string(),
            "(5.13 z + 5.11) / (z^2 - 1.9841 z + 0.9841)  [T = 0.04 s]"
        );
    }

    #[test]
    fn serde_round_trip_validates() {
        let g = TransferFunction::discrete(&[5.13, 5.11], &[1.0, -1.9841, 0.9841], 0.04).unwrap();
        let text = serde_json::to_string(&g).unwrap();
        let back: TransferFunction<Discrete> = serde_json::from_str(&text).unwrap();
        assert_eq!(back, g);
        let bad = text.replace("0.04", "-1.0");
        assert!(serde_json::from_str::<TransferFunction<Discrete>>(&bad).is_err());
    }
}
