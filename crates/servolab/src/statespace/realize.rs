//! Realizations: the physical [θ, ω] model of K/(s(s+p)), the 4-state model with the beam mode,
//! the observer and controller canonical forms of an identified G(z), the transformation to
//! position/velocity coordinates, and the ZOH of (Φ, Γ) by the matrix exponential.
//!
//! - [`motor_physical`]: A = [[0, 1], [0, −p]], B = [0, K]ᵀ, C = [1, 0] (θ in counts, ω in
//!   counts/s); [`physical_from_continuous`] generalizes it to any constant-numerator G(s) with
//!   states [y, ẏ, …].
//! - [`motor_with_mode`]: x = [θ, ω, y, ẏ], the measured angle y following the motor angle through
//!   ωr²/(s² + 2ζωr s + ωr²) (`docs/domain.md`: the mode acts on the measured angle).
//! - [`controller_canonical`] and [`observer_canonical`] of G(z) = (b₁zⁿ⁻¹ + … + bₙ)/(zⁿ + a₁zⁿ⁻¹ +
//!   … + aₙ), Franklin, Powell & Workman's forms.
//! - [`position_velocity`]: any 2-state realization of a type-1 plant in the coordinates where a
//!   steady ramp r = v·t is the state [r, v] (T = [Nx Nv]⁻¹, see [`crate::statespace::reference`]);
//!   for the ZOH of [`motor_physical`] this is the identity, so it recovers θ and ω from an
//!   identified G(z).
//! - [`zero_order_hold`]: Φ = e^{AT}, Γ = ∫₀ᵀ e^{Aτ}dτ B from exp([[A, B], [0, 0]]·T) (nalgebra's
//!   scaling-and-squaring Padé `exp`).
//!
//! [`transfer_function`] gives G(z) of a realization (characteristic polynomial by
//! Faddeev–LeVerrier, numerator from the Markov parameters), which the tests compare to 1e-12.

use nalgebra::{DMatrix, DVector};

use crate::error::{Error, Result};
use crate::lti::{Continuous, Discrete, TransferFunction};
use crate::poly::Polynomial;
use crate::statespace::{ContinuousStateSpace, StateSpace};

/// The motor K/(s(s + p)) in physical states [θ (counts), ω (counts/s)].
///
/// ```
/// let m = servolab::statespace::realize::motor_physical(6450.0, 0.4).unwrap();
/// assert_eq!(m.a[(1, 1)], -0.4);
/// assert_eq!(m.b[1], 6450.0);
/// ```
pub fn motor_physical(gain: f64, pole_rad_s: f64) -> Result<ContinuousStateSpace> {
    check_parameter("motor gain K", gain, gain != 0.0)?;
    check_parameter("viscous pole p", pole_rad_s, pole_rad_s >= 0.0)?;
    Ok(ContinuousStateSpace {
        a: DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, -pole_rad_s]),
        b: DVector::from_vec(vec![0.0, gain]),
        c: DVector::from_vec(vec![1.0, 0.0]),
        state_names: vec!["position (counts)".into(), "velocity (counts/s)".into()],
    })
}

/// The motor with the beam mode on the measured angle: x = [θ, ω, y, ẏ] (counts, counts/s),
/// ÿ = ωr²(θ − y) − 2ζωr ẏ, output y.
pub fn motor_with_mode(
    gain: f64,
    pole_rad_s: f64,
    mode_rad_s: f64,
    damping_ratio: f64,
) -> Result<ContinuousStateSpace> {
    let motor = motor_physical(gain, pole_rad_s)?;
    check_parameter("mode frequency ωr", mode_rad_s, mode_rad_s > 0.0)?;
    check_parameter("mode damping ζ", damping_ratio, damping_ratio >= 0.0)?;
    let w2 = mode_rad_s * mode_rad_s;
    let mut a = DMatrix::zeros(4, 4);
    a.view_mut((0, 0), (2, 2)).copy_from(&motor.a);
    a[(2, 3)] = 1.0;
    a[(3, 0)] = w2;
    a[(3, 2)] = -w2;
    a[(3, 3)] = -2.0 * damping_ratio * mode_rad_s;
    Ok(ContinuousStateSpace {
        a,
        b: DVector::from_vec(vec![0.0, gain, 0.0, 0.0]),
        c: DVector::from_vec(vec![0.0, 0.0, 1.0, 0.0]),
        state_names: vec![
            "motor angle (counts)".into(),
            "motor velocity (counts/s)".into(),
            "measured angle (counts)".into(),
            "measured velocity (counts/s)".into(),
        ],
    })
}

/// Physical states [y, ẏ, …, y⁽ⁿ⁻¹⁾] of a G(s) with a constant numerator b₀/(sⁿ + a₁sⁿ⁻¹ + …).
pub fn physical_from_continuous(
    system: &TransferFunction<Continuous>,
) -> Result<ContinuousStateSpace> {
    let num = system.numerator();
    if num.degree() != Some(0) {
        return Err(Error::StateSpaceDesign {
            reason: format!(
                "the physical states [y, ẏ, …] need a G(s) with a constant numerator; this one \
                 is {system}; give the plant as K/(s(s + p)) or use its discrete canonical form"
            ),
        });
    }
    let den = system.denominator();
    let n = system.order();
    let lead = den.leading();
    let mut a = DMatrix::zeros(n, n);
    for i in 0..n.saturating_sub(1) {
        a[(i, i + 1)] = 1.0;
    }
    for j in 0..n {
        a[(n - 1, j)] = -den.coefficient(j) / lead;
    }
    let mut b = DVector::zeros(n);
    b[n - 1] = num.coefficient(0) / lead;
    let mut c = DVector::zeros(n);
    c[0] = 1.0;
    let state_names = (0..n)
        .map(|i| match i {
            0 => "position (counts)".to_string(),
            1 => "velocity (counts/s)".to_string(),
            _ => format!("derivative {i} of the position (counts/s^{i})"),
        })
        .collect();
    Ok(ContinuousStateSpace {
        a,
        b,
        c,
        state_names,
    })
}

/// ZOH of a continuous system: Φ = e^{AT}, Γ = ∫₀ᵀ e^{Aτ}dτ B, H = C.
#[doc(alias = "c2d")]
pub fn zero_order_hold(system: &ContinuousStateSpace, sample_time_s: f64) -> Result<StateSpace> {
    if !(sample_time_s.is_finite() && sample_time_s > 0.0) {
        return Err(Error::InvalidSampleTime { sample_time_s });
    }
    let n = system.a.nrows();
    let mut m = DMatrix::zeros(n + 1, n + 1);
    m.view_mut((0, 0), (n, n))
        .copy_from(&(&system.a * sample_time_s));
    m.view_mut((0, n), (n, 1))
        .copy_from(&(&system.b * sample_time_s));
    let e = m.exp();
    if e.iter().any(|v| !v.is_finite()) {
        return Err(Error::Numerical {
            operation: "matrix exponential".into(),
            reason: "e^{AT} overflowed; the system is too fast for this sample time".into(),
        });
    }
    StateSpace::new(
        e.view((0, 0), (n, n)).into_owned(),
        e.view((0, n), (n, 1)).column(0).into_owned(),
        system.c.clone(),
        sample_time_s,
        system.state_names.clone(),
    )
}

/// Monic denominator [a₁ … aₙ] and numerator [b₁ … bₙ] of a strictly proper G(z) of order n.
fn monic_coefficients(g: &TransferFunction<Discrete>) -> Result<(Vec<f64>, Vec<f64>)> {
    if !g.is_strictly_proper() {
        return Err(Error::NotStrictlyProper {
            what: "the plant G(z) of a state-space design".into(),
        });
    }
    let n = g.order();
    if n == 0 {
        return Err(Error::StateSpaceDesign {
            reason: "the plant has no dynamics (order 0); give a plant with poles".into(),
        });
    }
    let lead = g.denominator().leading();
    let den = g.denominator().descending();
    let num = g.numerator().descending_padded(n + 1);
    let a = den[1..].iter().map(|c| c / lead).collect();
    let b = num[1..].iter().map(|c| c / lead).collect();
    Ok((a, b))
}

fn canonical_names(n: usize) -> Vec<String> {
    (1..=n).map(|i| format!("canonical state {i}")).collect()
}

/// Controller canonical form: Φ = [[−a₁ … −aₙ], [1 0 …], …], Γ = e₁, H = [b₁ … bₙ].
pub fn controller_canonical(g: &TransferFunction<Discrete>) -> Result<StateSpace> {
    let (a, b) = monic_coefficients(g)?;
    let n = a.len();
    let mut phi = DMatrix::zeros(n, n);
    for j in 0..n {
        phi[(0, j)] = -a[j];
    }
    for i in 1..n {
        phi[(i, i - 1)] = 1.0;
    }
    let mut gamma = DVector::zeros(n);
    gamma[0] = 1.0;
    StateSpace::new(
        phi,
        gamma,
        DVector::from_vec(b),
        g.sample_time_s(),
        canonical_names(n),
    )
}

/// Observer canonical form: Φ = [[−a₁ 1 0 …], [−a₂ 0 1 …], …], Γ = [b₁ … bₙ]ᵀ, H = e₁.
pub fn observer_canonical(g: &TransferFunction<Discrete>) -> Result<StateSpace> {
    let (a, b) = monic_coefficients(g)?;
    let n = a.len();
    let mut phi = DMatrix::zeros(n, n);
    for i in 0..n {
        phi[(i, 0)] = -a[i];
        if i + 1 < n {
            phi[(i, i + 1)] = 1.0;
        }
    }
    let mut h = DVector::zeros(n);
    h[0] = 1.0;
    StateSpace::new(
        phi,
        DVector::from_vec(b),
        h,
        g.sample_time_s(),
        canonical_names(n),
    )
}

/// A 2-state realization of a type-1 plant in [position (counts), velocity (counts/s)]: the
/// coordinates in which the steady ramp r = v·t is the state [r, v].
pub fn position_velocity(system: &StateSpace) -> Result<StateSpace> {
    if system.order() != 2 {
        return Err(Error::StateSpaceDesign {
            reason: format!(
                "position/velocity coordinates are defined for a 2-state plant; this one has {} \
                 states; keep its canonical form (the trajectory feed-forward works in any \
                 coordinates)",
                system.order()
            ),
        });
    }
    let ramp = crate::statespace::reference::ramp_states(system)?;
    let mut basis = DMatrix::zeros(2, 2);
    basis.set_column(0, &ramp.nx);
    basis.set_column(1, &ramp.nv);
    let t = basis.try_inverse().ok_or_else(|| Error::StateSpaceDesign {
        reason: "the ramp states are dependent; the plant has no velocity state".into(),
    })?;
    system.transformed(
        &t,
        vec!["position (counts)".into(), "velocity (counts/s)".into()],
    )
}

/// A 4-state realization of a type-1 plant with one lightly damped complex pair (the beam mode)
/// in [position (counts), velocity (counts/s), mode deflection (counts), mode rate (counts/s)].
///
/// The first two coordinates are those of [`position_velocity`] (a steady ramp r = v·t is the
/// state [r, v, 0, 0]); the last two span the real invariant subspace of the complex pair
/// λ, λ̄ (the null space of Φ² − 2 Re λ Φ + |λ|² I): q₁ is the mode's contribution to the
/// measurement (H w₁ = 1) and q₂ its rate, so that free motion gives q₁(k+1) = q₁(k) + T q₂(k).
/// A 2-state plant gets [`position_velocity`].
///
/// # Errors
/// A plant of another order, or a 4-state plant without a complex pair, or one whose mode does
/// not reach the measurement (keep its canonical form then).
pub fn position_velocity_mode(system: &StateSpace) -> Result<StateSpace> {
    if system.order() == 2 {
        return position_velocity(system);
    }
    let refuse = |why: &str| Error::StateSpaceDesign {
        reason: format!(
            "position/velocity/mode coordinates need a 2-state plant, or a 4-state plant with one \
             complex pair seen by the measurement; this {}-state plant {why}; keep its canonical \
             form (the trajectory feed-forward works in any coordinates)",
            system.order()
        ),
    };
    if system.order() != 4 {
        return Err(refuse("has another order"));
    }
    let mode = crate::statespace::eigenvalues(&system.phi)?
        .into_iter()
        .filter(|z| z.im > 0.0)
        .max_by(|a, b| a.im.total_cmp(&b.im))
        .ok_or_else(|| refuse("has no complex pair"))?;
    let identity = DMatrix::<f64>::identity(4, 4);
    let quadratic =
        &system.phi * &system.phi - &system.phi * (2.0 * mode.re) + &identity * mode.norm_sqr();
    let svd = quadratic.svd(false, true);
    let v_t = svd
        .v_t
        .ok_or_else(|| refuse("has no computable mode subspace"))?;
    // The two smallest singular values' right singular vectors span the mode's subspace.
    let mut order: Vec<usize> = (0..4).collect();
    order.sort_by(|&a, &b| svd.singular_values[a].total_cmp(&svd.singular_values[b]));
    let w: Vec<DVector<f64>> = order[..2].iter().map(|&i| v_t.row(i).transpose()).collect();
    let seen = DVector::from_vec(vec![system.h.dot(&w[0]), system.h.dot(&w[1])]);
    if seen.norm() < 1e-9 * system.h.norm() {
        return Err(refuse("has a mode the measurement does not see"));
    }
    let w1 = (&w[0] * seen[0] + &w[1] * seen[1]) / seen.norm_squared();
    let w2 = (&system.phi * &w1 - &w1) / system.sample_time_s;
    let ramp = crate::statespace::reference::ramp_states(system)?;
    let basis = DMatrix::from_columns(&[ramp.nx, ramp.nv, w1, w2]);
    let t = basis
        .try_inverse()
        .ok_or_else(|| refuse("has dependent ramp and mode directions"))?;
    system.transformed(
        &t,
        vec![
            "position (counts)".into(),
            "velocity (counts/s)".into(),
            "beam-mode deflection (counts)".into(),
            "beam-mode rate (counts/s)".into(),
        ],
    )
}

/// The transfer function H (zI − Φ)⁻¹ Γ of a realization.
#[doc(alias = "ss2tf")]
pub fn transfer_function(system: &StateSpace) -> Result<TransferFunction<Discrete>> {
    let n = system.order();
    let den = characteristic_polynomial(&system.phi);
    // N(z) = den(z) Σ_{k≥1} h_k z^{-k} truncated at the polynomial part, h_k = H Φ^{k−1} Γ.
    let d = den.descending();
    let mut markov = Vec::with_capacity(n);
    let mut v = system.gamma.clone();
    for _ in 0..n {
        markov.push(system.h.dot(&v));
        v = &system.phi * v;
    }
    let mut num = vec![0.0; n];
    for (i, slot) in num.iter_mut().enumerate() {
        *slot = (0..=i).map(|j| d[j] * markov[i - j]).sum();
    }
    TransferFunction::discrete(&num, &d, system.sample_time_s)
}

/// det(zI − A) by Faddeev–LeVerrier (exact in exact arithmetic; fine for the small n here).
pub fn characteristic_polynomial(a: &DMatrix<f64>) -> Polynomial {
    let n = a.nrows();
    let mut descending = vec![1.0];
    let mut m = DMatrix::<f64>::zeros(n, n);
    let identity = DMatrix::<f64>::identity(n, n);
    for k in 1..=n {
        m = a * &m + &identity * descending[k - 1];
        let c = -(a * &m).trace() / k as f64;
        descending.push(c);
    }
    Polynomial::from_descending(&descending)
}

fn check_parameter(name: &str, value: f64, ok: bool) -> Result<()> {
    if value.is_finite() && ok {
        Ok(())
    } else {
        Err(Error::OutOfRange {
            name: name.into(),
            value,
            expected: "a finite number (gain non-zero, pole, frequency and damping not negative)"
                .into(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The position/velocity/mode coordinates of the ZOH of G1 with the beam mode keep G(z)
    /// (compared with the canonical form's to 1e-12), hold a position at rest (Φ e₁ = e₁),
    /// measure position plus the mode's deflection (H = [1, 0, 1, ·]) and refuse a 3-state plant.
    #[test]
    fn position_velocity_mode_coordinates() {
        let g2 = zero_order_hold(
            &motor_with_mode(6450.0, 0.4, std::f64::consts::TAU * 7.5, 0.03).unwrap(),
            0.04,
        )
        .unwrap();
        let g = transfer_function(&g2).unwrap();
        let canonical = observer_canonical(&g).unwrap();
        let s = position_velocity_mode(&canonical).unwrap();
        let back = transfer_function(&s).unwrap();
        let (n0, n1) = (g.numerator().descending(), back.numerator().descending());
        let (d0, d1) = (
            g.denominator().descending(),
            back.denominator().descending(),
        );
        for (a, b) in n0.iter().zip(&n1).chain(d0.iter().zip(&d1)) {
            assert!((a - b).abs() <= 1e-12 * a.abs().max(1.0), "{a} vs {b}");
        }
        let e1 = DVector::from_vec(vec![1.0, 0.0, 0.0, 0.0]);
        assert!((&s.phi * &e1 - &e1).norm() < 1e-12);
        for (i, expected) in [(0, 1.0), (1, 0.0), (2, 1.0)] {
            assert!((s.h[i] - expected).abs() < 1e-12, "H = {}", s.h);
        }
        let third =
            TransferFunction::discrete(&[1.0, 0.5, 0.2], &[1.0, -1.5, 0.7, -0.1], 0.04).unwrap();
        assert!(position_velocity_mode(&observer_canonical(&third).unwrap()).is_err());
    }

    /// The companion forms' characteristic polynomial is their denominator, exactly.
    #[test]
    fn faddeev_leverrier_of_a_companion_matrix() {
        let g = TransferFunction::discrete(&[1.0, 0.5], &[1.0, -1.7, 0.72], 0.04).unwrap();
        let s = controller_canonical(&g).unwrap();
        assert_eq!(
            characteristic_polynomial(&s.phi).descending(),
            vec![1.0, -1.7, 0.72]
        );
    }
}
