//! The continuous-time reading of an identified G(z): K/(s(τs + 1)), the modes, and d2c.
//!
//! `docs/domain.md` expects current → velocity K/(Js + B) times an integrator, perhaps with a beam mode.
//! [`read_continuous`] reads that out of the poles, each mapped by the inverse of the ZOH pole
//! map, s = ln(z)/T (exact for a ZOH model):
//!
//! - the **integrator**: the real pole nearest z = 1 within [`INTEGRATOR_WINDOW`] (exactly 1 when
//!   imposed; e.g. 1.0036 for a free fit, which reads as s = +0.09 rad/s);
//! - the **viscous lag**: of the remaining real poles in (0, 1), the one nearest 1, read as
//!   τ = −T / ln z (2.5 s for the default rig, z = 0.9841);
//! - the **modes**: each complex pair z = e^{(−ζω ± jω√(1−ζ²))T}, read as ω = |ln z|/T and
//!   ζ = −Re(ln z)/|ln z| (the beam mode: 7.5 Hz, ζ = 0.03);
//! - **K**, the DC velocity gain in counts/s per V: the velocity model's gain at DC,
//!   lim_{z→1} (z − 1) G(z) / T with the integrator pole treated as exactly 1, i.e.
//!   N(1) / (T · rest(1)) where den(z) = (z − p) rest(z). For the ZOH of K/(s(τs + 1)) this is
//!   exactly K (the ZOH of K/s is KT/(z − 1)).
//!
//! Poles left over (negative real ones, real ones beyond the lag) are listed as such: they have
//! no place in the physical model. [`ContinuousReading::continuous_equivalent`] is the whole
//! model's ZOH inverse ([`continuous_equivalent`], MATLAB `d2c`) where one exists (no pole at
//! z = 0 or on the negative real axis).

use num_complex::Complex64;
use serde::Serialize;

use crate::error::Result;
use crate::identify::validate::INTEGRATOR_WINDOW;
use crate::lti::discretize::continuous_equivalent;
use crate::lti::{Continuous, Discrete, TransferFunction, synthetic_division};

/// A lightly damped (or any complex) pole pair read as a continuous mode.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Mode {
    /// The pole with positive imaginary part.
    pub pole_z: Complex64,
    /// Natural frequency ω, rad/s.
    pub natural_frequency_rad_s: f64,
    /// ω / 2π, Hz.
    pub natural_frequency_hz: f64,
    /// Damping ratio ζ.
    pub damping_ratio: f64,
}

/// The continuous-time reading (definitions in the module doc).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ContinuousReading {
    /// The pole read as the integrator.
    pub integrator_pole_z: Option<f64>,
    /// Its s-plane value ln(z)/T, rad/s (0 when imposed; > 0 means a slowly unstable fit).
    pub integrator_pole_s_rad_s: Option<f64>,
    /// K, counts/s per V.
    pub velocity_gain_counts_per_s_per_v: Option<f64>,
    /// The viscous pole.
    pub lag_pole_z: Option<f64>,
    /// τ, s.
    pub time_constant_s: Option<f64>,
    /// K/(s(τs + 1)) (or K/s without a lag) as G(s), counts/V.
    pub first_order_model: Option<TransferFunction<Continuous>>,
    /// Complex pole pairs read as modes, lowest frequency first.
    pub modes: Vec<Mode>,
    /// Poles with no physical reading (negative real, extra real ones).
    pub unexplained_poles_z: Vec<Complex64>,
    /// The whole model's continuous equivalent (ZOH inverse), if it exists.
    pub continuous_equivalent: Option<TransferFunction<Continuous>>,
    /// Why there is none, if there is none.
    pub continuous_equivalent_note: Option<String>,
}

/// Reads `plant` as K/(s(τs + 1)) times its modes.
///
/// ```
/// use servolab::identify::read_continuous;
/// let g = servolab::brief::g1_zoh(0.04).unwrap(); // ZOH of 6450/(s(s + 0.4))
/// let r = read_continuous(&g).unwrap();
/// assert!((r.time_constant_s.unwrap() - 2.5).abs() < 1e-9);
/// assert!((r.velocity_gain_counts_per_s_per_v.unwrap() - 16125.0).abs() < 1e-6);
/// ```
pub fn read_continuous(plant: &TransferFunction<Discrete>) -> Result<ContinuousReading> {
    let t = plant.sample_time_s();
    let poles = plant.poles()?;
    let is_real = |p: &Complex64| p.im == 0.0;
    let integrator = poles
        .iter()
        .enumerate()
        .filter(|(_, p)| is_real(p) && (p.re - 1.0).abs() <= INTEGRATOR_WINDOW)
        .min_by(|a, b| (a.1.re - 1.0).abs().total_cmp(&(b.1.re - 1.0).abs()))
        .map(|(i, p)| (i, p.re));
    let lag = poles
        .iter()
        .enumerate()
        .filter(|(i, p)| {
            Some(*i) != integrator.map(|x| x.0) && is_real(p) && p.re > 0.0 && p.re < 1.0
        })
        .max_by(|a, b| a.1.re.total_cmp(&b.1.re))
        .map(|(i, p)| (i, p.re));
    let mut modes: Vec<Mode> = poles
        .iter()
        .filter(|p| p.im > 0.0)
        .map(|&p| {
            let s = p.ln() / t;
            let w = s.norm();
            Mode {
                pole_z: p,
                natural_frequency_rad_s: w,
                natural_frequency_hz: w / (2.0 * std::f64::consts::PI),
                damping_ratio: -s.re / w,
            }
        })
        .collect();
    modes.sort_by(|a, b| {
        a.natural_frequency_rad_s
            .total_cmp(&b.natural_frequency_rad_s)
    });
    let used = [integrator.map(|x| x.0), lag.map(|x| x.0)];
    let unexplained_poles_z = poles
        .iter()
        .enumerate()
        .filter(|(i, p)| is_real(p) && !used.contains(&Some(*i)))
        .map(|(_, p)| *p)
        .collect();
    let gain = integrator.and_then(|(_, p)| velocity_gain(plant, p));
    let time_constant_s = lag.map(|(_, p)| -t / p.ln());
    let first_order_model = gain.and_then(|k| first_order(k, time_constant_s));
    let (continuous_equivalent, continuous_equivalent_note) = match continuous_equivalent(plant) {
        Ok(g) => (Some(g), None),
        Err(e) => (None, Some(e.to_string())),
    };
    Ok(ContinuousReading {
        integrator_pole_z: integrator.map(|x| x.1),
        integrator_pole_s_rad_s: integrator.map(|(_, p)| p.ln() / t),
        velocity_gain_counts_per_s_per_v: gain,
        lag_pole_z: lag.map(|x| x.1),
        time_constant_s,
        first_order_model,
        modes,
        unexplained_poles_z,
        continuous_equivalent,
        continuous_equivalent_note,
    })
}

/// N(1) / (T · rest(1)), den = (z − p) rest: the DC velocity gain with p read as exactly 1.
pub fn velocity_gain(plant: &TransferFunction<Discrete>, integrator_pole: f64) -> Option<f64> {
    let rest_at_one = synthetic_division(plant.denominator(), integrator_pole).eval(1.0);
    let k = plant.numerator().eval(1.0) / (plant.sample_time_s() * rest_at_one);
    k.is_finite().then_some(k)
}

fn first_order(k: f64, tau: Option<f64>) -> Option<TransferFunction<Continuous>> {
    match tau {
        Some(tau) if tau > 0.0 && tau.is_finite() => {
            TransferFunction::continuous(&[k / tau], &[1.0, 1.0 / tau, 0.0]).ok()
        }
        _ => TransferFunction::continuous(&[k], &[1.0, 0.0]).ok(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lti::discretize::{Discretization, discretize};

    /// The ZOH of G2 = G1 ωr²/(s² + 2ζωr s + ωr²) reads back as K, τ, 7.5 Hz and ζ = 0.03.
    #[test]
    fn mode_model_reads_back() {
        let wr = 2.0 * std::f64::consts::PI * 7.5;
        let g1 = crate::brief::g1();
        let mode =
            TransferFunction::continuous(&[wr * wr], &[1.0, 2.0 * 0.03 * wr, wr * wr]).unwrap();
        let g2 = discretize(
            &g1.series(&mode).unwrap(),
            0.04,
            Discretization::ZeroOrderHold,
        )
        .unwrap();
        let r = read_continuous(&g2).unwrap();
        // Tolerances: the ZOH and the root finder are accurate to ~1e-12 relative here.
        assert!((r.time_constant_s.unwrap() - 2.5).abs() < 1e-8);
        assert!((r.velocity_gain_counts_per_s_per_v.unwrap() - 16125.0).abs() < 1e-6);
        assert_eq!(r.modes.len(), 1);
        assert!((r.modes[0].natural_frequency_hz - 7.5).abs() < 1e-9);
        assert!((r.modes[0].damping_ratio - 0.03).abs() < 1e-9);
        assert!(r.unexplained_poles_z.is_empty());
        assert!(r.integrator_pole_s_rad_s.unwrap().abs() < 1e-9);
    }

    /// A free fit's integrator slightly outside the circle reads as a small positive s-pole, and
    /// the gain is still the velocity gain.
    #[test]
    fn slightly_unstable_integrator_reads_as_positive_s() {
        let g = TransferFunction::discrete(
            &[5.13, 5.11],
            &[1.0, -(1.0036 + 0.9841), 1.0036 * 0.9841],
            0.04,
        )
        .unwrap();
        let r = read_continuous(&g).unwrap();
        let s = r.integrator_pole_s_rad_s.unwrap();
        assert!((s - 1.0036f64.ln() / 0.04).abs() < 1e-9);
        let k = r.velocity_gain_counts_per_s_per_v.unwrap();
        assert!((k - (5.13 + 5.11) / (0.04 * (1.0 - 0.9841))).abs() < 1e-6 * k);
    }
}
