//! The tuner's loop figures of one design on one model, beside the trajectory run: the
//! sensitivity peaks, the margins, the command noise from encoder quantization, the closed-loop
//! spectral radius and the error a load step leaves at the end of the hold.
//!
//! **On a frequency grid.** Each model's response G(e^{jωT}) is computed once on a grid of
//! [`LOG_POINTS`] log-spaced frequencies from [`LOWEST_RAD_S`] to the Nyquist frequency π/T,
//! plus [`RESONANCE_POINTS`] points across every lightly damped pole pair (ζ < 0.2: the beam
//! mode), spaced a quarter of its half-power half-width ζωn, so a peak of the mode is resolved to
//! better than 1 %. For a design D(z), with L = DG, S = 1/(1 + L) and T = L/(1 + L):
//!
//! - **Ms** = max |S| and **Mt** = max |T| over the grid points (Ms ≤ 2 keeps the loop at least
//!   0.5 from −1 at every frequency, which alone implies |GM| ≥ 6 dB and PM ≥ 29° at every
//!   crossover; GM/PM judge the crossovers only, and near the mode there are several);
//! - **gain and phase margins**: every sign change of |L| − 1 (gain crossover) and of Im L with
//!   Re L < 0 (phase crossover) between grid neighbours, polished by regula falsi on the exact
//!   response to 10⁻¹² of the cell, and the phase crossover at π/T when L(−1) < 0; the minimum
//!   |GM| in dB and the PM of smallest magnitude, as [`crate::lti::margins::margins`] reports them
//!   (a crossing pair inside one grid cell is missed, which the exact polynomial method does not);
//! - **command noise**: the RMS of the command caused by the encoder's quantization, ±½ count
//!   uniform and white (variance 1/12 count²), through D(z)S(z):
//!   sqrt((1/12)(T/π)∫₀^{π/T} |D S|² dω), by the trapezoid rule on the grid (below the lowest
//!   grid frequency |S| → 0 with the plant's integrator, and the integral there is neglected).
//!
//! **Hold error.** A load step of `load_step_v` volts at the plant's input from the first sample
//! of the hold: the |error| it leaves at the last sample, by the linear response of
//! G/(1 + DG). A loop with the plant's integrator alone keeps d/D(1) counts; integral action in
//! D(z) takes it to zero at its own pace.

use num_complex::Complex64;

use crate::controller::Controller;
use crate::error::{Error, Result};
use crate::feedback::Loop;
use crate::lti::frequency::log_grid;
use crate::lti::time_response::step_response;
use crate::lti::{Discrete, TransferFunction};

/// Log-spaced points of the grid.
pub const LOG_POINTS: usize = 128;
/// The grid's lowest frequency, rad/s (0.0016 Hz: far below any crossover of this servo).
pub const LOWEST_RAD_S: f64 = 0.01;
/// Points added across each lightly damped pole pair.
pub const RESONANCE_POINTS: usize = 33;
/// Most steps polishing a crossing.
const POLISH_STEPS: usize = 40;

/// The figures of one design on one model (module doc).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct LoopFigures {
    pub(crate) sensitivity_peak: f64,
    pub(crate) complementary_sensitivity_peak: f64,
    pub(crate) gain_margin_db: Option<f64>,
    pub(crate) phase_margin_deg: Option<f64>,
    pub(crate) noise_command_v: f64,
    pub(crate) spectral_radius: f64,
    pub(crate) hold_error_counts: f64,
}

/// One model with its response on the grid.
#[derive(Debug, Clone)]
pub(crate) struct ModelGrid {
    model: TransferFunction<Discrete>,
    omega_rad_s: Vec<f64>,
    z: Vec<Complex64>,
    g: Vec<Complex64>,
}

impl ModelGrid {
    /// The grid of the module doc for `model`.
    pub(crate) fn new(model: &TransferFunction<Discrete>) -> Result<Self> {
        let t = model.sample_time_s();
        let nyquist = std::f64::consts::PI / t;
        let mut omega = log_grid(LOWEST_RAD_S.min(nyquist / 1e3), nyquist, LOG_POINTS)?;
        for p in model.poles()? {
            let s = p.ln() / t;
            let wn = s.norm();
            let zeta = -s.re / wn;
            if p.im > 0.0 && wn.is_finite() && zeta > 0.0 && zeta < 0.2 {
                let half = (RESONANCE_POINTS / 2) as f64;
                for j in 0..RESONANCE_POINTS {
                    let w = wn * (1.0 + zeta * (j as f64 - half) / 4.0);
                    if w > omega[0] && w < nyquist {
                        omega.push(w);
                    }
                }
            }
        }
        omega.sort_by(f64::total_cmp);
        omega.dedup();
        let z: Vec<Complex64> = omega
            .iter()
            .map(|w| Complex64::from_polar(1.0, w * t))
            .collect();
        let g: Vec<Complex64> = z.iter().map(|&z| model.evaluate(z)).collect();
        if g.iter().any(|g| !(g.re.is_finite() && g.im.is_finite())) {
            return Err(Error::Numerical {
                operation: "the tuner's frequency grid".into(),
                reason: "the model has a pole on the unit circle away from z = 1".into(),
            });
        }
        Ok(ModelGrid {
            model: model.clone(),
            omega_rad_s: omega,
            z,
            g,
        })
    }

    /// The figures of `controller` (module doc) for a load step of `load_step_v` during the
    /// last `hold_samples` samples.
    #[cfg(test)]
    pub(crate) fn figures(
        &self,
        controller: &Controller,
        load_step_v: f64,
        hold_samples: usize,
    ) -> Result<LoopFigures> {
        self.figures_given(controller, None, load_step_v, hold_samples)
    }

    /// [`ModelGrid::figures`], with the frequency figures already computed by
    /// [`ModelGrid::frequency_figures`] when `on_grid` is given (the same numbers, not computed
    /// twice).
    pub(crate) fn figures_given(
        &self,
        controller: &Controller,
        on_grid: Option<LoopFigures>,
        load_step_v: f64,
        hold_samples: usize,
    ) -> Result<LoopFigures> {
        let t = self.model.sample_time_s();
        let d = controller.transfer_function(t)?;
        let radius = Loop::of(&d, &self.model)?
            .closed_loop_poles()?
            .iter()
            .map(|p| p.norm())
            .fold(0.0, f64::max);
        let mut f = on_grid.unwrap_or_else(|| self.on_grid(&d));
        f.spectral_radius = radius;
        if load_step_v != 0.0 && hold_samples > 0 && radius < 1.0 {
            let to_output = self.model.feedback(&d)?;
            let y = step_response(&to_output, hold_samples)?.output;
            f.hold_error_counts = (load_step_v * y[hold_samples - 1]).abs();
        }
        Ok(f)
    }

    /// Peaks, margins and noise of `controller` on the grid (spectral radius and hold error left
    /// at zero): the cheap part of [`ModelGrid::figures`].
    pub(crate) fn frequency_figures(&self, controller: &Controller) -> Result<LoopFigures> {
        Ok(self.on_grid(&controller.transfer_function(self.t())?))
    }

    /// Whether the closed loop of `controller` surely has a pole outside the unit circle: one at
    /// |z| ≥ 1 + 10⁻⁶ by the Jury test ([`crate::poly::Polynomial::roots_within`]), far enough
    /// from the circle that rounding cannot put it inside, so such a design is unstable by the
    /// spectral radius too (the cheap test the screening makes before the eigenvalues).
    pub(crate) fn surely_unstable(&self, controller: &Controller) -> Result<bool> {
        let d = controller.transfer_function(self.t())?;
        let characteristic = Loop::of(&d, &self.model)?.characteristic_polynomial();
        Ok(!characteristic.roots_within(1.0 + 1e-6))
    }

    /// Whether |S| or |T| of `controller` exceeds `max_s` or `max_t` at some grid point (the
    /// cheapest test, stopping at the first such point).
    pub(crate) fn peaks_exceed(
        &self,
        controller: &Controller,
        max_s: f64,
        max_t: f64,
    ) -> Result<bool> {
        let d = controller.transfer_function(self.t())?;
        let (inv_s2, max_t2) = (1.0 / (max_s * max_s), max_t * max_t);
        Ok(self.z.iter().zip(&self.g).any(|(&z, &g)| {
            let l = d.evaluate(z) * g;
            let one2 = (1.0 + l).norm_sqr();
            one2 < inv_s2 || l.norm_sqr() > max_t2 * one2
        }))
    }

    /// Peaks, margins and noise on the grid (spectral radius and hold error left at zero).
    fn on_grid(&self, d: &TransferFunction<Discrete>) -> LoopFigures {
        let n = self.omega_rad_s.len();
        let (mut ms2, mut mt2, mut noise) = (0.0f64, 0.0f64, 0.0f64);
        let mut gm: Option<f64> = None;
        let mut pm: Option<f64> = None;
        let mut previous: Option<f64> = None;
        let mut prev_l = Complex64::new(0.0, 0.0);
        for i in 0..n {
            let dz = d.evaluate(self.z[i]);
            let l = dz * self.g[i];
            let s2 = 1.0 / (1.0 + l).norm_sqr();
            ms2 = ms2.max(s2);
            mt2 = mt2.max(l.norm_sqr() * s2);
            let ds2 = dz.norm_sqr() * s2;
            if let Some(prev_ds2) = previous {
                let dw = self.omega_rad_s[i] - self.omega_rad_s[i - 1];
                noise += 0.5 * (ds2 + prev_ds2) * dw;
                let (w0, w1) = (self.omega_rad_s[i - 1], self.omega_rad_s[i]);
                if (prev_l.norm_sqr() - 1.0).signum() != (l.norm_sqr() - 1.0).signum() {
                    let w = self.polish(d, w0, w1, |l| l.norm_sqr() - 1.0);
                    let l = self.loop_at(d, w);
                    let p = wrap_180(180.0 + l.im.atan2(l.re).to_degrees());
                    pm = Some(pm.map_or(p, |q: f64| if p.abs() < q.abs() { p } else { q }));
                }
                // Im L at π/T is zero up to rounding: that end is checked on its own below.
                let last = i == n - 1;
                if !last && prev_l.im.signum() != l.im.signum() {
                    let w = self.polish(d, w0, w1, |l| l.im);
                    gm = min_gain_margin(gm, self.loop_at(d, w));
                }
            }
            previous = Some(ds2);
            prev_l = l;
        }
        gm = min_gain_margin(gm, self.loop_at(d, std::f64::consts::PI / self.t()));
        let t = self.t();
        LoopFigures {
            sensitivity_peak: ms2.sqrt(),
            complementary_sensitivity_peak: mt2.sqrt(),
            gain_margin_db: gm,
            phase_margin_deg: pm,
            noise_command_v: (noise * t / std::f64::consts::PI / 12.0).sqrt(),
            spectral_radius: 0.0,
            hold_error_counts: 0.0,
        }
    }

    fn t(&self) -> f64 {
        self.model.sample_time_s()
    }

    fn loop_at(&self, d: &TransferFunction<Discrete>, w: f64) -> Complex64 {
        let z = Complex64::from_polar(1.0, w * self.t());
        d.evaluate(z) * self.model.evaluate(z)
    }

    /// A root of `f(L(ω))` in [w0, w1], where `f` changes sign, by regula falsi with the
    /// Illinois modification (superlinear, bracketing), to 10⁻¹² of the cell or
    /// [`POLISH_STEPS`] steps.
    fn polish(
        &self,
        d: &TransferFunction<Discrete>,
        mut w0: f64,
        mut w1: f64,
        f: impl Fn(Complex64) -> f64,
    ) -> f64 {
        let (mut f0, mut f1) = (f(self.loop_at(d, w0)), f(self.loop_at(d, w1)));
        let tolerance = 1e-12 * (w1 - w0);
        let mut side = 0i8;
        let mut last = 0.5 * (w0 + w1);
        for _ in 0..POLISH_STEPS {
            if (w1 - w0) <= tolerance || f0 == f1 {
                break;
            }
            let w = (w0 * f1 - w1 * f0) / (f1 - f0);
            let fw = f(self.loop_at(d, w));
            last = w;
            if fw == 0.0 {
                return w;
            }
            if fw.signum() == f0.signum() {
                (w0, f0) = (w, fw);
                if side == -1 {
                    f1 *= 0.5;
                }
                side = -1;
            } else {
                (w1, f1) = (w, fw);
                if side == 1 {
                    f0 *= 0.5;
                }
                side = 1;
            }
        }
        last
    }
}

/// The smaller |GM| in dB of `gm` and a phase crossover at `l` (counted when Re L < 0).
fn min_gain_margin(gm: Option<f64>, l: Complex64) -> Option<f64> {
    if !(l.re < 0.0 && l.re.is_finite()) {
        return gm;
    }
    let g = (-20.0 * l.norm().log10()).abs();
    Some(gm.map_or(g, |x| x.min(g)))
}

/// An angle in degrees wrapped to (−180, 180].
fn wrap_180(deg: f64) -> f64 {
    let mut x = deg % 360.0;
    if x > 180.0 {
        x -= 360.0;
    } else if x <= -180.0 {
        x += 360.0;
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::controller::ControllerKind;
    use crate::lti::margins::margins;

    fn lead(k: f64) -> Controller {
        Controller::from_parameters(
            ControllerKind::Lead,
            &[("a", -0.16), ("b", -0.85), ("K", k)],
        )
        .unwrap()
    }

    /// The ZOH of G1 times the 7.5 Hz, ζ 0.03 mode at T = 0.04 s (DOMAIN.md's G2).
    fn g2() -> TransferFunction<Discrete> {
        let wr = 2.0 * std::f64::consts::PI * 7.5;
        let num = [6450.0 * wr * wr];
        let den = &crate::poly::Polynomial::from_descending(&[1.0, 0.4, 0.0])
            * &crate::poly::Polynomial::from_descending(&[1.0, 2.0 * 0.03 * wr, wr * wr]);
        let g = TransferFunction::continuous(&num, &den.descending()).unwrap();
        crate::lti::discretize::discretize(
            &g,
            0.04,
            crate::lti::discretize::Discretization::ZeroOrderHold,
        )
        .unwrap()
    }

    /// The grid's margins equal the exact polynomial method's (a second method) to 1e-6 dB and
    /// 1e-6°, on G1 and on the model with the mode (several crossovers near it).
    #[test]
    fn margins_match_the_exact_method() {
        for (plant, k) in [
            (crate::brief::g1_zoh(0.04).unwrap(), 0.04),
            (g2(), 0.04),
            (g2(), 0.07),
        ] {
            let c = lead(k);
            let exact =
                margins(&c.transfer_function(0.04).unwrap().series(&plant).unwrap()).unwrap();
            let f = ModelGrid::new(&plant).unwrap().figures(&c, 0.0, 0).unwrap();
            let gm = exact.gain_margin.map(|g| g.gain_margin_db.abs());
            let pm = exact.phase_margin.map(|p| p.phase_margin_deg);
            assert!(
                (f.gain_margin_db.unwrap() - gm.unwrap()).abs() < 1e-6,
                "{f:?} {gm:?}"
            );
            assert!(
                (f.phase_margin_deg.unwrap() - pm.unwrap()).abs() < 1e-6,
                "{f:?} {pm:?}"
            );
            assert!((f.spectral_radius - exact.closed_loop_spectral_radius).abs() < 1e-12);
        }
    }

    /// Ms is at least 1/(distance of L from −1 at the phase crossover) = 1/(1 − 1/GM) and the
    /// bound from a phase margin, 1/(2 sin(PM/2)); a proportional loop on 1/(z − 1) has
    /// |1 + L| = |z − 1 + K|/|z − 1|, largest |S| at ω = π/T: 2/(2 − K) (closed form).
    #[test]
    fn sensitivity_peak_of_a_closed_form_loop() {
        let plant = TransferFunction::discrete(&[1.0], &[1.0, -1.0], 0.04).unwrap();
        let k = 0.5;
        let p = Controller::from_parameters(ControllerKind::P, &[("K", k)]).unwrap();
        let f = ModelGrid::new(&plant).unwrap().figures(&p, 0.0, 0).unwrap();
        assert!(
            (f.sensitivity_peak - 2.0 / (2.0 - k)).abs() < 1e-12,
            "{f:?}"
        );
        // T = K/(z − 1 + K): largest at DC-side... |T| ≤ 1 here, max at ω → 0 (1).
        assert!(f.complementary_sensitivity_peak <= 1.0 + 1e-9);
    }

    /// The hold error of a load step d: with the plant's integrator alone the loop keeps
    /// d / D(1) (final-value theorem); a PI's integrator removes it.
    #[test]
    fn hold_error_of_a_load_step() {
        let plant = crate::brief::g1_zoh(0.04).unwrap();
        let grid = ModelGrid::new(&plant).unwrap();
        let c = lead(0.04);
        let d1 = 0.04 * (1.0 - 0.85) / (1.0 - 0.16);
        let f = grid.figures(&c, 0.15, 4000).unwrap();
        assert!(
            (f.hold_error_counts - 0.15 / d1).abs() < 1e-6 * 0.15 / d1,
            "{f:?}"
        );
        // Closed-loop spectral radius 0.9958 (numpy roots): the error decays by e^-25 in 6000.
        let pi = Controller::from_parameters(ControllerKind::Pi, &[("b", -0.995), ("K", 0.0005)])
            .unwrap();
        let f = grid.figures(&pi, 0.15, 6000).unwrap();
        assert!(
            f.spectral_radius < 1.0 && f.hold_error_counts < 1e-3,
            "{f:?}"
        );
    }

    /// The noise integral on a loop whose D S is constant: D = K on a plant G = 0 ... here a
    /// tiny plant gain leaves S ≈ 1, so the command noise is K · sqrt(1/12) (white noise through
    /// a constant gain).
    #[test]
    fn command_noise_of_a_constant_gain() {
        let plant = TransferFunction::discrete(&[1e-12], &[1.0, -1.0], 0.04).unwrap();
        let p = Controller::from_parameters(ControllerKind::P, &[("K", 0.02)]).unwrap();
        let f = ModelGrid::new(&plant).unwrap().figures(&p, 0.0, 0).unwrap();
        let expected = 0.02 * (1.0f64 / 12.0).sqrt();
        // The grid starts at 0.01 rad/s of 78.5: the part below is missing (1.3e-4 relative).
        assert!(
            (f.noise_command_v - expected).abs() < 2e-4 * expected,
            "{f:?}"
        );
    }
}
