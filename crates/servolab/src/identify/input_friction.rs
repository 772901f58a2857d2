//! Friction at the input, as output error fits and simulates it: ŷ = G(q) (u + f·w).
//!
//! On the rig the friction is a torque beside the motor's: a command u and a friction level f
//! (volts of equivalent input) drive the same current-to-angle dynamics, beam mode included.
//! Output-error models therefore put the friction term **through B(z)**, the input's own
//! numerator: the recursion of `docs/domain.md` runs on ũ(m) = u(m) + f·w(m), so the friction
//! parameter f is directly in volts of equivalent input, where
//!
//! - [`FrictionTerm::Offset`]: w(m) = 1; f = −Fc for forward rotation (the constant torque of
//!   one-way rotation). For a constant, B(q)·f = B(1)·f, so this is the equation constant
//!   c = B(1)·f of the ARX form exactly: the same model, read in volts without a division;
//! - [`FrictionTerm::Coulomb`], **in the fits** (open and closed loop): w(m) = the sign of the
//!   **measured** velocity over the interval (m, m + 1) the input u(m) is held for, averaged
//!   over one period of the beam mode centred on that interval ([`coulomb_input`]), with the
//!   rest dead band ([`crate::identify::REST_DEAD_BAND_COUNTS`]) on the mean; f = −Fc. It is
//!   fixed before the fit, so ŷ is linear in f for given (a, b), the criterion is smooth in the
//!   parameters and the Jacobian exact;
//! - [`FrictionTerm::Coulomb`], **in validation's free-run simulations**: w(m) = σ(m + 1), the
//!   sign of the **simulated** velocity over (m, m + 1), solved per interval (before the
//!   simulation starts the measured sign is used). With an input delay of one sample the
//!   current interval's sign σ(k) reaches ŷ(k) through b₁, so: σ(k) = +1 when the velocity with
//!   that friction, Δŷ(k) = v + b₁·f, is still above the dead band (v: every other term), −1
//!   when v − b₁·f is below minus the dead band, and 0 (rest) when neither holds — friction
//!   opposes motion, it does not reverse it (only a pushing f, b₁·f > 0, allows both; then the
//!   previous interval's sign decides). A simulation must make its own friction oppose its own
//!   motion: with the measured sign, an open-loop simulation of the closed-loop experiment that
//!   drifts off the data is pushed on by friction in the data's direction (measured: every
//!   closed-loop row then recommends an ARX model, K +18.5 … +41.3 % or no reading, with the
//!   one-interval and with the mode-period sign alike).
//!
//! **Why the fits' sign is measured and averaged.** The rig's friction follows the motor's
//! velocity; the encoder is on the motor shaft, but the structural mode (7.5 Hz, ζ = 0.03)
//! acts on the measured angle, downstream of the motor (`docs/domain.md`). Both the measured
//! Δy and the simulated Δŷ of a model carrying the mode ring with it, so near each reversal
//! their sign flips with the ringing, not with the motor. The mean over one period of a
//! sinusoid is zero, so the mean of Δy over one mode period ([`mode_period_samples`] of the
//! data's T: 25/7.5 = 3.33 intervals at the brief's 25 Hz, the interval itself and its
//! neighbours whole and 1/6 of each next one; 6.67 at 50 Hz) keeps the motor's velocity and drops the ringing (to 3 % of its amplitude at 7.5 Hz,
//! 24 % at 6 Hz and 10 % at 9 Hz, the range of `vary = 0.2`). A window of whole intervals is
//! either shorter (3: 13 % left at 7.5 Hz) or longer (5) than the period. Measured on the
//! default rig, seed 0, zero-mean experiment (`crates/servolab/examples/identify_sweep.rs`,
//! every row in `docs/identification-sweep.md`), the recommended model's K (validation's
//! simulations keep the simulated sign in every row):
//!
//! | w in the fit | K | vary 0.2, seeds 1–10 | closed loop, seed 0 / seeds 1–10 |
//! | --- | --- | --- | --- |
//! | simulated sign (before) | −1.12 % (oe4ic) | −1.37 … +3.08 % | −0.15 % / −0.47 … +0.59 % |
//! | measured Δy, one interval | −1.00 % | −2.77 … +1.60 % | −0.20 % (p −7.0 %) / −0.93 … +0.47 % |
//! | mean over 3 intervals | −0.29 % | −1.16 … +0.80 %, a zero at 10.2 (seed 10) | −0.99 % (p −10.6 %) / −0.86 … +0.60 % |
//! | mean over 5 intervals | +0.13 % | −3.80 (seed 3) … +0.76 % | −1.07 % (p −4.5 %) / −0.97 … +0.80 % |
//! | 3-tap notch (1, 0.618, 1) at 7.5 Hz | −0.22 % | −1.28 … +1.07 %, a zero at 9.94 (seed 6) | −0.66 % (p +0.60 %) / −0.51 … +0.44 % |
//! | mean over one mode period | **−0.21 %** (oe5ic) | **−0.78 … +2.17 %** | −0.78 % (p −1.72 %) / −1.27 … +0.21 % |
//!
//! With the mode off the zero-mean row reads +0.09 % (−0.21 % with the simulated sign), with
//! the dry friction off +0.01 % either way. The closed-loop rows lose a little (−0.15 → −0.78 %
//! at seed 0), all within the acceptance.
//!
//! In the ARX form (least squares) the friction stays a column of the equation, c·w(k) beside
//! B(q)u ([`crate::identify::structure`]), because through B the column would be B(q)·w, bilinear
//! in b and f; that fit is output error's start, with f₀ = c / B(1).
//!
//! Why the term goes through B: with it beside B(z) (c·w(k) in the equation, i.e. c/A(q)·w at
//! the output) the friction skipped B's zeros. For the second order B(z) ≈ B(1)(1 + z⁻¹)/2, the
//! Coulomb column's own two-sign mean, so little changed; for the order-4 model carrying the beam
//! mode the two differ wherever the velocity reverses. Measured on the default rig, seed 0,
//! closed-loop experiment: the recommended oe4ic read K +2.46 % (−0.18 % with the mode off,
//! −0.02 % with the dry friction off) with the term beside B; through B (and the simulated sign)
//! the recommended oe3c read −0.15 %.

use crate::identify::structure::{FrictionTerm, velocity_sign};

/// The beam mode's frequency, Hz (the rig's, `docs/domain.md`): the window the fits' Coulomb
/// sign averages the measured velocity over is one period of it (module doc).
pub const BEAM_MODE_HZ: f64 = 7.5;

/// One period of the beam mode in sample intervals at `sample_time_s`: 1/(7.5 Hz · T), 3.33 at
/// the brief's 25 Hz and 6.67 at 50 Hz; the width of [`coulomb_input`]'s window.
pub fn mode_period_samples(sample_time_s: f64) -> f64 {
    1.0 / (BEAM_MODE_HZ * sample_time_s)
}

/// The fits' Coulomb input w(m), m = 0 … N−1, of a measured output (counts): the sign of the
/// measured velocity averaged over one beam-mode period centred on the held interval (m, m + 1),
/// with the rest dead band; the plain Δy(m + 1) where the window runs off the record;
/// w(N − 1) = 0 (module doc).
///
/// ```
/// use servolab::identify::input_friction::coulomb_input;
/// // Forward at 5 counts a sample, with a 4-count ringing at 7.5 Hz (sampled at 25 Hz).
/// let y: Vec<f64> = (0..16)
///     .map(|k| 5.0 * k as f64 + 4.0 * (2.0 * std::f64::consts::PI * 0.3 * k as f64).sin())
///     .collect();
/// // The ringing alone reverses the measured velocity over (8, 9) ...
/// assert!(y[9] - y[8] < -1.0);
/// // ... but not its mean over one mode period: w(8) (the interval (8, 9)) stays +1.
/// let w = coulomb_input(&y, 25.0 / 7.5);
/// assert!(w[2..13].iter().all(|&s| s == 1.0));
/// assert_eq!(w[15], 0.0);
/// ```
pub fn coulomb_input(output_counts: &[f64], period_samples: f64) -> Vec<f64> {
    let n = output_counts.len();
    let dy = |j: usize| output_counts[j] - output_counts[j - 1];
    // A box of `period_samples` intervals centred on interval j: j and its `half` neighbours on
    // each side whole, the rest (`edge` of an interval) from each of j ± (half + 1). A period
    // shorter than one interval (a mode above the Nyquist frequency) leaves the plain Δy.
    // A period longer than the record (or not finite: T = 0) is cut to the record.
    let period = if period_samples.is_finite() {
        period_samples.clamp(1.0, n.max(1) as f64)
    } else {
        n.max(1) as f64
    };
    let half = ((period - 1.0) / 2.0).floor() as usize;
    let edge = (period - (2 * half + 1) as f64) / 2.0;
    (0..n)
        .map(|m| {
            let j = m + 1;
            if j >= n {
                0.0
            } else if j < half + 2 || j + half + 1 >= n {
                velocity_sign(dy(j))
            } else {
                let whole = (j - half..=j + half).fold(0.0, |sum, i| sum + dy(i));
                velocity_sign((whole + edge * (dy(j - half - 1) + dy(j + half + 1))) / period)
            }
        })
        .collect()
}

/// Where a Coulomb term's sign comes from (module doc).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum CoulombSign {
    /// From the measured motion over one mode period of `period_samples` intervals
    /// ([`mode_period_samples`] of the data's T), fixed before the fit ([`coulomb_input`]):
    /// output error's fits, open and closed loop.
    Measured { period_samples: f64 },
    /// From the simulated velocity, solved per interval as the simulation runs: the free-run
    /// simulations of validation.
    Simulated,
}

/// The friction input column w(m) of one segment as a simulation runs (module doc).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct FrictionInput {
    /// A Coulomb term whose sign the simulation sets ([`CoulombSign::Simulated`]).
    simulated: bool,
    /// w(m) for m = 0 … N−1: 1, [`coulomb_input`], or σ(m + 1) (measured until the
    /// simulation sets it; w(N−1) = 0).
    column: Vec<f64>,
}

impl FrictionInput {
    /// The column for `term` on a segment with measured output `output` (counts), a Coulomb
    /// sign from `sign`; `None` without a term.
    pub(crate) fn new(term: FrictionTerm, output: &[f64], sign: CoulombSign) -> Option<Self> {
        let n = output.len();
        let column = match (term, sign) {
            (FrictionTerm::None, _) => return None,
            (FrictionTerm::Offset, _) => vec![1.0; n],
            (FrictionTerm::Coulomb, CoulombSign::Measured { period_samples }) => {
                coulomb_input(output, period_samples)
            }
            (FrictionTerm::Coulomb, CoulombSign::Simulated) => (0..n)
                .map(|m| {
                    output
                        .get(m + 1)
                        .map_or(0.0, |next| velocity_sign(next - output[m]))
                })
                .collect(),
        };
        Some(FrictionInput {
            simulated: term == FrictionTerm::Coulomb && sign == CoulombSign::Simulated,
            column,
        })
    }

    /// w(m).
    pub(crate) fn at(&self, m: usize) -> f64 {
        self.column[m]
    }

    /// φ_f(k) = Σⱼ bⱼ w(k − nk − j): the friction's path to s(k) per volt of f (the Jacobian's
    /// column for f). For a simulated Coulomb sign with nk = 1 it first sets w(k − 1) = σ(k),
    /// solved from `partial` (s(k) without the friction) as the module doc says; `velocity`
    /// turns a value of s(k) into the simulated Δŷ(k).
    pub(crate) fn filtered(
        &mut self,
        k: usize,
        input_delay: usize,
        b: &[f64],
        f: f64,
        partial: f64,
        velocity: impl Fn(f64) -> f64,
    ) -> f64 {
        let solve = self.simulated && input_delay == 1 && !b.is_empty();
        let known: f64 = b
            .iter()
            .enumerate()
            .filter(|(j, _)| !solve || *j >= 1)
            .map(|(j, bj)| bj * self.column[k - input_delay - j])
            .sum();
        if !solve {
            return known;
        }
        let previous = k.checked_sub(2).map_or(0.0, |m| self.column[m]);
        let base = partial + f * known;
        let forward = velocity_sign(velocity(base + f * b[0])) > 0.0;
        let backward = velocity_sign(velocity(base - f * b[0])) < 0.0;
        let sign = match (forward, backward) {
            (true, false) => 1.0,
            (false, true) => -1.0,
            (false, false) => 0.0,
            // Only a friction that pushes (f·b₁ > 0, during the iterations) allows both.
            (true, true) => velocity_sign(velocity(base + f * b[0] * previous)),
        };
        self.column[k - 1] = sign;
        known + b[0] * sign
    }

    /// Once s(k) is known: for a simulated Coulomb sign with nk ≥ 2, σ(k) = the sign of the
    /// simulated velocity `velocity_k` = Δŷ(k) (with nk = 1 [`FrictionInput::filtered`] set it).
    pub(crate) fn settle(&mut self, k: usize, input_delay: usize, velocity_k: f64) {
        if self.simulated && input_delay >= 2 && k >= 1 {
            self.column[k - 1] = velocity_sign(velocity_k);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// The window is one mode period at the data's T: at 50 Hz (6.67 intervals) a 7.5 Hz ringing
    /// that reverses Δy on a forward motion leaves the sign forward, where the 25 Hz window (3.33
    /// intervals) passes about sinc(1/2) = 64 % of it and reverses the sign.
    #[test]
    fn the_window_is_one_mode_period_at_the_data_sample_time() {
        assert_eq!(mode_period_samples(0.04), 25.0 / 7.5);
        assert!((mode_period_samples(0.02) - 50.0 / 7.5).abs() < 1e-12);
        // Forward at 5 counts an interval, with a 10-count ringing at 7.5 Hz sampled at 50 Hz:
        // its Δy swings by 2·10·sin(π·7.5/50) = 9.08 counts.
        let y: Vec<f64> = (0..80)
            .map(|k| 5.0 * k as f64 + 10.0 * (2.0 * PI * 7.5 * 0.02 * k as f64).sin())
            .collect();
        assert!(y.windows(2).any(|w| w[1] - w[0] < -1.0));
        let right = coulomb_input(&y, mode_period_samples(0.02));
        assert!(right[5..74].iter().all(|&s| s == 1.0), "{right:?}");
        let wrong = coulomb_input(&y, mode_period_samples(0.04));
        assert!(wrong[5..74].iter().any(|&s| s != 1.0), "{wrong:?}");
        // Bad periods do not panic: NaN, infinite (T = 0) and an empty record.
        assert_eq!(coulomb_input(&y, f64::NAN).len(), y.len());
        assert_eq!(coulomb_input(&y, mode_period_samples(0.0)).len(), y.len());
        assert!(coulomb_input(&[], 3.3).is_empty());
    }

    #[test]
    fn offset_passes_through_the_dc_gain_and_coulomb_through_each_input_term_fixed_or_solved() {
        let y = [0.0, 5.0, 10.0, 15.0, 20.0];
        let mut offset = FrictionInput::new(
            FrictionTerm::Offset,
            &y,
            CoulombSign::Measured {
                period_samples: 25.0 / 7.5,
            },
        )
        .unwrap();
        let b = [2.0, 3.0];
        assert_eq!(offset.filtered(3, 1, &b, -0.1, 0.0, |x| x), 5.0);
        let mut coulomb =
            FrictionInput::new(FrictionTerm::Coulomb, &y, CoulombSign::Simulated).unwrap();
        // The simulated velocity at k = 3 turns negative: σ(3) = −1 through b1, σ(2) = +1 through b2.
        let phi = coulomb.filtered(3, 1, &b, -0.1, -4.0, |x| x);
        assert_eq!((phi, coulomb.at(2)), (-2.0 + 3.0, -1.0));
        // Friction of −0.1 V cannot reverse a forward partial of +4 counts: σ stays +1.
        let mut forward =
            FrictionInput::new(FrictionTerm::Coulomb, &y, CoulombSign::Simulated).unwrap();
        assert_eq!(forward.filtered(3, 1, &b, -0.1, 4.0, |x| x), 5.0);
        // Nor reverse a partial of 0.5 count: the interval is at rest, σ(3) = 0.
        let mut rest =
            FrictionInput::new(FrictionTerm::Coulomb, &y, CoulombSign::Simulated).unwrap();
        assert_eq!(
            (rest.filtered(3, 1, &b, -0.1, 0.5, |x| x), rest.at(2)),
            (3.0, 0.0)
        );
        // With a delay of two samples the sign is set after the value.
        let mut delayed =
            FrictionInput::new(FrictionTerm::Coulomb, &y, CoulombSign::Simulated).unwrap();
        assert_eq!(delayed.filtered(3, 2, &b, -0.1, 0.0, |x| x), 5.0);
        delayed.settle(3, 2, -3.0);
        assert_eq!(delayed.at(2), -1.0);
        assert!(
            FrictionInput::new(
                FrictionTerm::None,
                &y,
                CoulombSign::Measured {
                    period_samples: 25.0 / 7.5
                }
            )
            .is_none()
        );
        // The measured sign is fixed: every term is the column's, whatever the simulation does.
        let mut fixed = FrictionInput::new(
            FrictionTerm::Coulomb,
            &y,
            CoulombSign::Measured {
                period_samples: 25.0 / 7.5,
            },
        )
        .unwrap();
        assert_eq!(fixed.filtered(3, 1, &b, -0.1, -4.0, |x| x), 5.0);
        fixed.settle(3, 1, -3.0);
        fixed.settle(3, 2, -3.0);
        assert_eq!(fixed.column, coulomb_input(&y, 25.0 / 7.5));
        assert_eq!(fixed.column, [1.0, 1.0, 1.0, 1.0, 0.0]);
    }
}
