//! Real polynomials with an explicit coefficient order, and their roots.
//!
//! A [`Polynomial`] is built either from coefficients in *descending* powers (MATLAB's and
//! python-control's order: `[1, 0.4, 0]` is s² + 0.4 s) or in *ascending* powers; the constructor
//! says which, so the order is never guessed. Internally coefficients are stored ascending and
//! trailing zero high-order coefficients are dropped, so `degree()` is exact.
//!
//! Roots are the eigenvalues of the companion matrix (nalgebra's Schur decomposition), each
//! polished by guarded Newton steps on the original polynomial; roots at zero are split off
//! exactly first, and degrees one and two use closed forms. nalgebra's real Schur iteration
//! does not converge on some companion matrices (it returns NaN eigenvalues: for example a
//! plant pole at z = 1 cancelled by a near-double controller pole, met by the tuner at
//! T = 0.02 s); then the roots come from the Aberth–Ehrlich simultaneous iteration written
//! here (`aberth_roots`), since no well-kept crate offers a polynomial root finder that is
//! robust to clustered roots.
//!
//! ```
//! use servolab::poly::Polynomial;
//! let p = Polynomial::from_descending(&[1.0, -3.0, 2.0]); // z² - 3z + 2
//! assert_eq!(p.eval(1.0), 0.0);
//! let mut roots: Vec<f64> = p.roots().unwrap().iter().map(|r| r.re).collect();
//! roots.sort_by(f64::total_cmp);
//! assert!((roots[0] - 1.0).abs() < 1e-14 && (roots[1] - 2.0).abs() < 1e-14);
//! ```

use std::ops::{Add, Mul, Neg, Sub};

use nalgebra::DMatrix;
use num_complex::Complex64;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// A polynomial with real coefficients.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(into = "PolynomialRepr", from = "PolynomialRepr")]
pub struct Polynomial {
    /// Ascending coefficients, `c[i]` multiplies x^i; no trailing zeros (the zero polynomial is empty).
    ascending: Vec<f64>,
}

/// Serialized form: coefficients in descending powers, as engineers write them.
#[derive(Serialize, Deserialize)]
struct PolynomialRepr {
    descending: Vec<f64>,
}

impl From<Polynomial> for PolynomialRepr {
    fn from(p: Polynomial) -> Self {
        PolynomialRepr {
            descending: p.descending(),
        }
    }
}

impl From<PolynomialRepr> for Polynomial {
    fn from(r: PolynomialRepr) -> Self {
        Polynomial::from_descending(&r.descending)
    }
}

impl Polynomial {
    /// Builds from coefficients in descending powers: `[c_n, …, c_1, c_0]`.
    ///
    /// ```
    /// # use servolab::poly::Polynomial;
    /// assert_eq!(Polynomial::from_descending(&[1.0, 0.4, 0.0]).ascending(), &[0.0, 0.4, 1.0]);
    /// ```
    pub fn from_descending(descending: &[f64]) -> Self {
        let mut ascending = descending.to_vec();
        ascending.reverse();
        Self::from_ascending_vec(ascending)
    }

    /// Builds from coefficients in ascending powers: `[c_0, c_1, …, c_n]`.
    ///
    /// ```
    /// # use servolab::poly::Polynomial;
    /// assert_eq!(Polynomial::from_ascending(&[2.0, 1.0]).eval(3.0), 5.0);
    /// ```
    pub fn from_ascending(ascending: &[f64]) -> Self {
        Self::from_ascending_vec(ascending.to_vec())
    }

    fn from_ascending_vec(mut ascending: Vec<f64>) -> Self {
        while ascending.last() == Some(&0.0) {
            ascending.pop();
        }
        Polynomial { ascending }
    }

    /// The constant polynomial `c`.
    pub fn constant(c: f64) -> Self {
        Self::from_ascending_vec(vec![c])
    }

    /// The polynomial `x` (a single root at zero).
    pub fn x() -> Self {
        Self::from_ascending_vec(vec![0.0, 1.0])
    }

    /// The zero polynomial.
    pub fn zero() -> Self {
        Polynomial {
            ascending: Vec::new(),
        }
    }

    /// Builds the monic polynomial ∏ (x − rᵢ) from its roots.
    ///
    /// Complex roots must come in conjugate pairs (the imaginary parts of the product are then
    /// rounding noise and are discarded); an unpaired complex root is an error.
    ///
    /// ```
    /// # use servolab::poly::Polynomial;
    /// # use num_complex::Complex64;
    /// let p = Polynomial::from_roots(&[Complex64::new(1.0, 2.0), Complex64::new(1.0, -2.0)]).unwrap();
    /// assert_eq!(p.descending(), vec![1.0, -2.0, 5.0]);
    /// ```
    pub fn from_roots(roots: &[Complex64]) -> Result<Self> {
        for r in roots {
            Error::check_finite("polynomial root", &[r.re, r.im])?;
        }
        let mut acc: Vec<Complex64> = vec![Complex64::new(1.0, 0.0)];
        for &r in roots {
            let mut next = vec![Complex64::new(0.0, 0.0); acc.len() + 1];
            for (i, &c) in acc.iter().enumerate() {
                next[i + 1] += c;
                next[i] -= c * r;
            }
            acc = next;
        }
        let scale = acc.iter().map(|c| c.norm()).fold(1.0, f64::max);
        let imaginary = acc.iter().map(|c| c.im.abs()).fold(0.0, f64::max);
        if imaginary > 1e-9 * scale {
            return Err(Error::Numerical {
                operation: "polynomial from roots".into(),
                reason: "complex roots must come in conjugate pairs for real coefficients".into(),
            });
        }
        Ok(Self::from_ascending_vec(acc.iter().map(|c| c.re).collect()))
    }

    /// Builds the monic polynomial ∏ (x − rᵢ) from real roots.
    pub fn from_real_roots(roots: &[f64]) -> Self {
        let mut p = Polynomial::constant(1.0);
        for &r in roots {
            p = &p * &Polynomial::from_ascending_vec(vec![-r, 1.0]);
        }
        p
    }

    /// Coefficients in ascending powers (`[c_0, c_1, …]`); empty for the zero polynomial.
    pub fn ascending(&self) -> &[f64] {
        &self.ascending
    }

    /// Coefficients in descending powers (`[c_n, …, c_0]`); empty for the zero polynomial.
    pub fn descending(&self) -> Vec<f64> {
        self.ascending.iter().rev().copied().collect()
    }

    /// The coefficient of x^i (zero beyond the degree).
    pub fn coefficient(&self, i: usize) -> f64 {
        self.ascending.get(i).copied().unwrap_or(0.0)
    }

    /// Descending coefficients padded with leading zeros to `len` entries (for degree < `len`).
    ///
    /// ```
    /// # use servolab::poly::Polynomial;
    /// assert_eq!(Polynomial::from_descending(&[2.0, 1.0]).descending_padded(3), vec![0.0, 2.0, 1.0]);
    /// ```
    pub fn descending_padded(&self, len: usize) -> Vec<f64> {
        let desc = self.descending();
        let mut out = vec![0.0; len.saturating_sub(desc.len())];
        out.extend(desc);
        out
    }

    /// The degree, or `None` for the zero polynomial.
    pub fn degree(&self) -> Option<usize> {
        self.ascending.len().checked_sub(1)
    }

    /// True for the zero polynomial.
    pub fn is_zero(&self) -> bool {
        self.ascending.is_empty()
    }

    /// The highest-power coefficient (zero for the zero polynomial).
    pub fn leading(&self) -> f64 {
        self.ascending.last().copied().unwrap_or(0.0)
    }

    /// Evaluates at a real point (Horner).
    pub fn eval(&self, x: f64) -> f64 {
        self.ascending.iter().rev().fold(0.0, |acc, &c| acc * x + c)
    }

    /// Evaluates at a complex point (Horner).
    pub fn eval_complex(&self, x: Complex64) -> Complex64 {
        self.ascending
            .iter()
            .rev()
            .fold(Complex64::new(0.0, 0.0), |acc, &c| acc * x + c)
    }

    /// The derivative.
    ///
    /// ```
    /// # use servolab::poly::Polynomial;
    /// let p = Polynomial::from_descending(&[1.0, 0.0, 3.0, 1.0]);
    /// assert_eq!(p.derivative().descending(), vec![3.0, 0.0, 3.0]);
    /// ```
    pub fn derivative(&self) -> Self {
        let d = self
            .ascending
            .iter()
            .enumerate()
            .skip(1)
            .map(|(i, &c)| c * i as f64)
            .collect();
        Self::from_ascending_vec(d)
    }

    /// Multiplies every coefficient by `k`.
    pub fn scale(&self, k: f64) -> Self {
        Self::from_ascending_vec(self.ascending.iter().map(|c| c * k).collect())
    }

    /// Number of roots exactly at zero (the count of leading zero ascending coefficients).
    pub fn zero_root_count(&self) -> usize {
        self.ascending.iter().take_while(|&&c| c == 0.0).count()
    }

    /// The polynomial divided by x^k, for `k` no larger than [`Polynomial::zero_root_count`].
    pub fn deflate_zero_roots(&self, k: usize) -> Self {
        let k = k.min(self.zero_root_count());
        Self::from_ascending_vec(self.ascending[k..].to_vec())
    }

    /// Substitutes x ↦ p(x): returns self(p(x)).
    pub fn compose(&self, p: &Polynomial) -> Self {
        self.ascending
            .iter()
            .rev()
            .fold(Polynomial::zero(), |acc, &c| {
                &(&acc * p) + &Polynomial::constant(c)
            })
    }

    /// Whether every root lies strictly inside the circle |z| < `radius`, by the Schur–Cohn
    /// recursion (the Jury test) on p(radius · z): while |a₀| < |aₙ|, p has all its roots in the
    /// unit disk exactly when (aₙ p(z) − a₀ zⁿ p(1/z))/z does, one degree lower. O(n²) operations
    /// against an eigenvalue problem for [`Polynomial::roots`] (a test checks the two agree), for
    /// callers that need only the answer. Constants and the zero polynomial have no roots (true);
    /// non-finite coefficients give false.
    pub fn roots_within(&self, radius: f64) -> bool {
        let mut a: Vec<f64> = self
            .ascending
            .iter()
            .scan(1.0, |power, &c| {
                let scaled = c * *power;
                *power *= radius;
                Some(scaled)
            })
            .collect();
        while a.len() > 1 {
            let n = a.len() - 1;
            let (a0, an) = (a[0], a[n]);
            // Not |a₀| < |aₙ| (NaN included).
            if a0.abs().partial_cmp(&an.abs()) != Some(std::cmp::Ordering::Less) {
                return false;
            }
            a = (0..n).map(|k| an * a[k + 1] - a0 * a[n - 1 - k]).collect();
        }
        a.iter().all(|c| c.is_finite())
    }

    /// All complex roots, counted with multiplicity (`degree()` of them).
    ///
    /// The zero polynomial and constants have no roots (an empty vector). Non-finite coefficients
    /// are an error.
    pub fn roots(&self) -> Result<Vec<Complex64>> {
        Error::check_finite("polynomial coefficients", &self.ascending)?;
        let zeros_at_origin = self.zero_root_count();
        let p = self.deflate_zero_roots(zeros_at_origin);
        let mut roots = vec![Complex64::new(0.0, 0.0); zeros_at_origin];
        match p.degree() {
            None | Some(0) => {}
            Some(1) => roots.push(Complex64::new(-p.ascending[0] / p.ascending[1], 0.0)),
            Some(2) => roots.extend(quadratic_roots(
                p.ascending[2],
                p.ascending[1],
                p.ascending[0],
            )),
            Some(_) => {
                for r in companion_roots(&p)? {
                    roots.push(polish_root(&p, r));
                }
            }
        }
        Ok(roots)
    }
}

/// Roots of a x² + b x + c with the cancellation-free formula.
fn quadratic_roots(a: f64, b: f64, c: f64) -> [Complex64; 2] {
    let disc = b * b - 4.0 * a * c;
    if disc >= 0.0 {
        let q = -0.5 * (b + b.signum_or_one() * disc.sqrt());
        let r1 = q / a;
        let r2 = if q != 0.0 { c / q } else { 0.0 };
        [Complex64::new(r1, 0.0), Complex64::new(r2, 0.0)]
    } else {
        let re = -b / (2.0 * a);
        let im = (-disc).sqrt() / (2.0 * a.abs());
        [Complex64::new(re, im), Complex64::new(re, -im)]
    }
}

trait SignumOrOne {
    fn signum_or_one(self) -> f64;
}

impl SignumOrOne for f64 {
    fn signum_or_one(self) -> f64 {
        if self < 0.0 { -1.0 } else { 1.0 }
    }
}

/// Eigenvalues of the companion matrix of `p` (degree ≥ 1, no zero roots).
fn companion_roots(p: &Polynomial) -> Result<Vec<Complex64>> {
    let n = p.ascending.len() - 1;
    let lead = p.ascending[n];
    let mut m = DMatrix::<f64>::zeros(n, n);
    for i in 1..n {
        m[(i, i - 1)] = 1.0;
    }
    for i in 0..n {
        m[(i, n - 1)] = -p.ascending[i] / lead;
    }
    let eig = m.complex_eigenvalues();
    let roots: Vec<Complex64> = eig.iter().copied().collect();
    if roots.iter().all(|r| r.re.is_finite() && r.im.is_finite()) {
        return Ok(roots);
    }
    aberth_roots(p).ok_or_else(|| Error::Numerical {
        operation: "polynomial roots".into(),
        reason: "neither the companion-matrix eigenvalues nor the Aberth–Ehrlich iteration \
                 converged"
            .into(),
    })
}

/// The Aberth–Ehrlich iteration's limit on sweeps; it converges cubically from the start
/// below, so a few dozen sweeps suffice for simple roots and a few hundred for clusters.
const ABERTH_SWEEPS: usize = 500;

/// All roots of `p` (degree ≥ 1) by the Aberth–Ehrlich simultaneous iteration: each estimate
/// rᵢ moves by the Newton step w = p/p′ corrected for the other estimates,
/// rᵢ ← rᵢ − w / (1 − w Σⱼ≠ᵢ 1/(rᵢ − rⱼ)) (Gauss–Seidel order). The start is n points on the
/// circle of radius max |aₖ/aₙ|^(1/(n−k)) (the roots' size), turned off the real axis so that
/// no two start equal or conjugate; the settled estimates are made conjugate-symmetric
/// ([`conjugate_symmetric`]). `None` when they do not settle within [`ABERTH_SWEEPS`].
fn aberth_roots(p: &Polynomial) -> Option<Vec<Complex64>> {
    let n = p.ascending.len() - 1;
    let lead = p.ascending[n];
    let dp = p.derivative();
    let radius = (0..n)
        .map(|k| (p.ascending[k] / lead).abs().powf(1.0 / (n - k) as f64))
        .fold(0.0, f64::max)
        .max(f64::MIN_POSITIVE);
    let mut r: Vec<Complex64> = (0..n)
        .map(|i| {
            let angle = std::f64::consts::TAU * (i as f64 + 0.25) / n as f64 + 0.4;
            Complex64::from_polar(radius, angle)
        })
        .collect();
    // An estimate is settled once |p(r)| is at the rounding level of evaluating p there.
    let rounding = |z: Complex64| {
        let size = p
            .ascending
            .iter()
            .rev()
            .fold(0.0, |acc, &c| acc * z.norm() + c.abs());
        8.0 * (n as f64) * f64::EPSILON * size
    };
    for _ in 0..ABERTH_SWEEPS {
        let mut settled = true;
        for i in 0..n {
            let value = p.eval_complex(r[i]);
            if value.norm() <= rounding(r[i]) {
                continue;
            }
            settled = false;
            let w = value / dp.eval_complex(r[i]);
            let repulsion: Complex64 = (0..n)
                .filter(|&j| j != i)
                .map(|j| (r[i] - r[j]).inv())
                .sum();
            let step = w / (1.0 - w * repulsion);
            if !step.re.is_finite() || !step.im.is_finite() {
                return None;
            }
            r[i] -= step;
        }
        if settled {
            return Some(conjugate_symmetric(r));
        }
    }
    None
}

/// The estimates of a real polynomial's roots made exactly real or in exact conjugate pairs, as
/// the companion matrix's are: each estimate, largest imaginary part first, is matched with the
/// remaining estimate whose conjugate is nearest; matched with itself it is real, else the pair
/// becomes m and m̄ with m their mean.
fn conjugate_symmetric(mut left: Vec<Complex64>) -> Vec<Complex64> {
    left.sort_by(|a, b| b.im.abs().total_cmp(&a.im.abs()));
    let mut out = Vec::with_capacity(left.len());
    while !left.is_empty() {
        let r = left.remove(0);
        let nearest = (0..left.len()).min_by(|&i, &j| {
            (r - left[i].conj())
                .norm()
                .total_cmp(&(r - left[j].conj()).norm())
        });
        match nearest {
            Some(j) if (r - left[j].conj()).norm() < (r - r.conj()).norm() => {
                let m = (r + left.remove(j).conj()) * 0.5;
                out.extend([m, m.conj()]);
            }
            _ => out.push(Complex64::new(r.re, 0.0)),
        }
    }
    out
}

/// A few guarded Newton steps: a step is kept only if it reduces |p(r)|.
fn polish_root(p: &Polynomial, mut r: Complex64) -> Complex64 {
    let dp = p.derivative();
    let mut value = p.eval_complex(r).norm();
    for _ in 0..3 {
        let d = dp.eval_complex(r);
        if d.norm() == 0.0 {
            break;
        }
        let candidate = r - p.eval_complex(r) / d;
        let candidate_value = p.eval_complex(candidate).norm();
        if candidate_value.is_finite() && candidate_value < value {
            r = candidate;
            value = candidate_value;
        } else {
            break;
        }
    }
    r
}

impl Add for &Polynomial {
    type Output = Polynomial;
    fn add(self, other: &Polynomial) -> Polynomial {
        let n = self.ascending.len().max(other.ascending.len());
        let sum = (0..n)
            .map(|i| self.coefficient(i) + other.coefficient(i))
            .collect();
        Polynomial::from_ascending_vec(sum)
    }
}

impl Sub for &Polynomial {
    type Output = Polynomial;
    fn sub(self, other: &Polynomial) -> Polynomial {
        let n = self.ascending.len().max(other.ascending.len());
        let diff = (0..n)
            .map(|i| self.coefficient(i) - other.coefficient(i))
            .collect();
        Polynomial::from_ascending_vec(diff)
    }
}

impl Mul for &Polynomial {
    type Output = Polynomial;
    fn mul(self, other: &Polynomial) -> Polynomial {
        if self.is_zero() || other.is_zero() {
            return Polynomial::zero();
        }
        let mut prod = vec![0.0; self.ascending.len() + other.ascending.len() - 1];
        for (i, &a) in self.ascending.iter().enumerate() {
            for (j, &b) in other.ascending.iter().enumerate() {
                prod[i + j] += a * b;
            }
        }
        Polynomial::from_ascending_vec(prod)
    }
}

impl Mul for Polynomial {
    type Output = Polynomial;
    fn mul(self, other: Polynomial) -> Polynomial {
        &self * &other
    }
}

impl Neg for &Polynomial {
    type Output = Polynomial;
    fn neg(self) -> Polynomial {
        self.scale(-1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A cubic on which nalgebra's Schur iteration returns NaN (met by the tuner at T = 0.02 s:
    /// a pole at 0.99596 nearly double, one at 5.35e-5). Reference: numpy 2.4.6,
    /// `np.roots([1.0, -1.9919660219146977, 0.9920354627677661, -5.3089814665590615e-5])` =
    /// 0.995956243, 0.995956257, 5.35217970e-05; the double pair is only determined to about
    /// √ε relative (the tolerance 1e-7), the simple root to 1e-12.
    #[test]
    fn a_companion_matrix_schur_cannot_settle_still_has_its_roots() {
        let p = Polynomial::from_descending(&[
            1.0,
            -1.9919660219146977,
            0.9920354627677661,
            -5.3089814665590615e-5,
        ]);
        let mut roots = p.roots().unwrap();
        roots.sort_by(|a, b| a.re.total_cmp(&b.re));
        assert!((roots[0] - Complex64::new(5.35217970e-05, 0.0)).norm() < 1e-12);
        for r in &roots[1..] {
            assert!((r - Complex64::new(0.99595625, 0.0)).norm() < 1e-7, "{r}");
        }
        // Vieta: the sum of the roots is 1.9919660219146977 (to the pair's √ε).
        let sum: Complex64 = roots.iter().sum();
        assert!(
            (sum.re - 1.9919660219146977).abs() < 1e-7 && sum.im.abs() < 1e-12,
            "{sum}"
        );
    }

    /// The fallback on its own agrees with the companion matrix on well-separated roots.
    #[test]
    fn aberth_agrees_with_the_companion_matrix() {
        // (z − 0.9)(z + 0.5)(z² − 1.2 z + 0.61)(z − 2): roots 0.9, −0.5, 0.6 ± 0.5j, 2.
        let p = Polynomial::from_descending(&[1.0, -0.9])
            * Polynomial::from_descending(&[1.0, 0.5])
            * Polynomial::from_descending(&[1.0, -1.2, 0.61])
            * Polynomial::from_descending(&[1.0, -2.0]);
        let aberth = aberth_roots(&p).unwrap();
        let exact = [
            Complex64::new(0.9, 0.0),
            Complex64::new(-0.5, 0.0),
            Complex64::new(0.6, 0.5),
            Complex64::new(0.6, -0.5),
            Complex64::new(2.0, 0.0),
        ];
        assert_eq!(aberth.len(), exact.len());
        for e in &exact {
            let nearest = aberth
                .iter()
                .map(|a| (a - e).norm())
                .fold(f64::INFINITY, f64::min);
            assert!(
                nearest < 1e-12,
                "{e}: nearest estimate {nearest} away in {aberth:?}"
            );
        }
    }

    fn sorted_re(mut v: Vec<Complex64>) -> Vec<Complex64> {
        v.sort_by(|a, b| a.re.total_cmp(&b.re).then(a.im.total_cmp(&b.im)));
        v
    }

    #[test]
    fn order_is_explicit_and_trailing_zeros_dropped() {
        let p = Polynomial::from_descending(&[0.0, 0.0, 2.0, 3.0]);
        assert_eq!(p.degree(), Some(1));
        assert_eq!(p.ascending(), &[3.0, 2.0]);
        assert_eq!(Polynomial::from_descending(&[0.0]).degree(), None);
    }

    #[test]
    fn arithmetic_matches_hand_expansion() {
        // (x + 1)(x - 2) = x² - x - 2 ; + (3x + 1) = x² + 2x - 1
        let a = Polynomial::from_descending(&[1.0, 1.0]);
        let b = Polynomial::from_descending(&[1.0, -2.0]);
        let prod = &a * &b;
        assert_eq!(prod.descending(), vec![1.0, -1.0, -2.0]);
        let sum = &prod + &Polynomial::from_descending(&[3.0, 1.0]);
        assert_eq!(sum.descending(), vec![1.0, 2.0, -1.0]);
        assert!((&sum - &sum).is_zero());
    }

    #[test]
    fn complex_evaluation_matches_factored_form() {
        let p = Polynomial::from_real_roots(&[0.5, -0.25, 2.0]);
        let z = Complex64::new(0.3, 0.7);
        let expected = (z - 0.5) * (z + 0.25) * (z - 2.0);
        assert!((p.eval_complex(z) - expected).norm() < 1e-15);
    }

    /// The Jury test agrees with the roots' largest magnitude (a second method) on random
    /// polynomials of degree 1 to 7, away from the boundary, inside and outside radii 1 and 1.3.
    #[test]
    fn roots_within_agrees_with_the_roots() {
        use rand_chacha::ChaCha8Rng;
        use rand_chacha::rand_core::{Rng, SeedableRng};
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut uniform =
            |lo: f64, hi: f64| lo + (hi - lo) * (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
        let (mut inside, mut outside) = (0, 0);
        for case in 0..4000 {
            let degree = 1 + case % 7;
            let p = if case % 2 == 0 {
                let roots: Vec<f64> = (0..degree).map(|_| uniform(-1.3, 1.3)).collect();
                Polynomial::from_real_roots(&roots)
            } else {
                let c: Vec<f64> = (0..=degree).map(|_| uniform(-1.0, 1.0)).collect();
                Polynomial::from_descending(&c)
            };
            let largest = p
                .roots()
                .unwrap()
                .iter()
                .map(|r| r.norm())
                .fold(0.0, f64::max);
            for radius in [1.0, 1.3] {
                if (largest / radius - 1.0).abs() < 1e-6 {
                    continue;
                }
                assert_eq!(p.roots_within(radius), largest < radius, "{p:?} {largest}");
                inside += usize::from(largest < radius);
                outside += usize::from(largest >= radius);
            }
        }
        assert!(inside > 500 && outside > 500, "{inside} {outside}");
        assert!(Polynomial::from_descending(&[2.0]).roots_within(1.0));
        assert!(!Polynomial::from_descending(&[1.0, -1.0]).roots_within(1.0));
        assert!(!Polynomial::from_descending(&[1.0, f64::NAN]).roots_within(1.0));
    }

    #[test]
    fn roots_of_known_polynomials() {
        // Roots 0 (twice), 1, 0.9841, -0.5 ± 0.5i: companion path plus exact zeros.
        let roots = [
            Complex64::new(0.0, 0.0),
            Complex64::new(0.0, 0.0),
            Complex64::new(1.0, 0.0),
            Complex64::new(0.9841, 0.0),
            Complex64::new(-0.5, 0.5),
            Complex64::new(-0.5, -0.5),
        ];
        let p = Polynomial::from_roots(&roots).unwrap();
        let found = sorted_re(p.roots().unwrap());
        let expected = sorted_re(roots.to_vec());
        for (f, e) in found.iter().zip(&expected) {
            assert!((f - e).norm() < 1e-12, "{f} vs {e}");
        }
    }

    #[test]
    fn quadratic_without_cancellation() {
        // x² - 1e8 x + 1: roots 1e8 and 1e-8; the naive formula loses the small one.
        let r = Polynomial::from_descending(&[1.0, -1e8, 1.0])
            .roots()
            .unwrap();
        let small = r.iter().map(|c| c.re).fold(f64::INFINITY, f64::min);
        assert!((small - 1e-8).abs() < 1e-22);
    }

    #[test]
    fn non_finite_coefficients_are_an_error() {
        assert!(
            Polynomial::from_descending(&[1.0, f64::NAN, 2.0])
                .roots()
                .is_err()
        );
    }

    #[test]
    fn compose_substitutes() {
        // p(x) = x² + 1, q(x) = 2x - 1 → p(q(x)) = 4x² - 4x + 2
        let p = Polynomial::from_descending(&[1.0, 0.0, 1.0]);
        let q = Polynomial::from_descending(&[2.0, -1.0]);
        assert_eq!(p.compose(&q).descending(), vec![4.0, -4.0, 2.0]);
    }
}
