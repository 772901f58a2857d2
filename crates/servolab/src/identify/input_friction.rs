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
//! - [`FrictionTerm::Coulomb`]: w(m) = σ(m + 1), the sign of the **simulated** velocity over the
//!   interval (m, m + 1) the input u(m) is held for, with the rest dead band
//!   ([`crate::identify::REST_DEAD_BAND_COUNTS`]); f = −Fc. Before the simulation starts the
//!   measured velocity's sign is used. With an input delay of one sample the current interval's
//!   sign σ(k) reaches ŷ(k) through b₁, so it is solved for: σ(k) = +1 when the velocity with
//!   that friction, Δŷ(k) = v + b₁·f, is still above the dead band (v: every other term), −1
//!   when v − b₁·f is below minus the dead band, and 0 (rest) when neither holds — friction
//!   opposes motion, it does not reverse it (only a pushing f, b₁·f > 0 during the iterations,
//!   allows both; then the previous interval's sign decides). The signs count as constant in
//!   the Jacobian (they change only where the velocity crosses the dead band).
//!
//! In the ARX form (least squares) the friction stays a column of the equation, c·w(k) beside
//! B(q)u ([`crate::identify::structure`]), because through B the column would be B(q)·w, bilinear
//! in b and f; that fit is output error's start, with f₀ = c / B(1).
//!
//! Why it matters: with the term beside B(z) (c·w(k) in the equation, i.e. c/A(q)·w at the
//! output) the friction skipped B's zeros. For the second order B(z) ≈ B(1)(1 + z⁻¹)/2, the
//! Coulomb column's own two-sign mean, so little changed; for the order-4 model carrying the beam
//! mode the two differ wherever the velocity reverses. Measured on the default rig, seed 0,
//! closed-loop experiment: the recommended oe4ic read K +2.46 % (−0.18 % with the mode off,
//! −0.02 % with the dry friction off) with the term beside B; through B the recommended oe3c
//! reads −0.15 % (`crates/servolab/examples/identify_sweep.rs`; every row in
//! `docs/identification-sweep.md`). The zero-mean experiment reads K −1.12 % through B (+0.16 %
//! beside it): its Coulomb sign comes from the simulated angle, which rings with the mode, while
//! the rig's friction follows the motor.

use crate::identify::structure::{FrictionTerm, velocity_sign};

/// The friction input column w(m) of one segment as a simulation runs (module doc).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct FrictionInput {
    coulomb: bool,
    /// w(m) for m = 0 … N−1: 1, or σ(m + 1) (measured until the simulation sets it; w(N−1) = 0).
    column: Vec<f64>,
}

impl FrictionInput {
    /// The column for `term` on a segment with measured output `output` (counts); `None`
    /// without a term.
    pub(crate) fn new(term: FrictionTerm, output: &[f64]) -> Option<Self> {
        let n = output.len();
        let column = match term {
            FrictionTerm::None => return None,
            FrictionTerm::Offset => vec![1.0; n],
            FrictionTerm::Coulomb => (0..n)
                .map(|m| {
                    output
                        .get(m + 1)
                        .map_or(0.0, |next| velocity_sign(next - output[m]))
                })
                .collect(),
        };
        Some(FrictionInput {
            coulomb: term == FrictionTerm::Coulomb,
            column,
        })
    }

    /// w(m).
    pub(crate) fn at(&self, m: usize) -> f64 {
        self.column[m]
    }

    /// φ_f(k) = Σⱼ bⱼ w(k − nk − j): the friction's path to s(k) per volt of f (the Jacobian's
    /// column for f). For a Coulomb term with nk = 1 it first sets w(k − 1) = σ(k), solved
    /// from `partial` (s(k) without the friction) as the module doc says; `velocity` turns a
    /// value of s(k) into the simulated Δŷ(k).
    pub(crate) fn filtered(
        &mut self,
        k: usize,
        input_delay: usize,
        b: &[f64],
        f: f64,
        partial: f64,
        velocity: impl Fn(f64) -> f64,
    ) -> f64 {
        let known: f64 = b
            .iter()
            .enumerate()
            .filter(|(j, _)| !self.coulomb || input_delay + j >= 2)
            .map(|(j, bj)| bj * self.column[k - input_delay - j])
            .sum();
        if !self.coulomb || input_delay != 1 || b.is_empty() {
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

    /// Once s(k) is known: for a Coulomb term with nk ≥ 2, σ(k) = the sign of the simulated
    /// velocity `velocity_k` = Δŷ(k) (with nk = 1 [`FrictionInput::filtered`] set it).
    pub(crate) fn settle(&mut self, k: usize, input_delay: usize, velocity_k: f64) {
        if self.coulomb && input_delay >= 2 && k >= 1 {
            self.column[k - 1] = velocity_sign(velocity_k);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn offset_passes_through_the_dc_gain_and_coulomb_through_each_input_term() {
        let y = [0.0, 5.0, 10.0, 15.0, 20.0];
        let mut offset = FrictionInput::new(FrictionTerm::Offset, &y).unwrap();
        let b = [2.0, 3.0];
        assert_eq!(offset.filtered(3, 1, &b, -0.1, 0.0, |x| x), 5.0);
        let mut coulomb = FrictionInput::new(FrictionTerm::Coulomb, &y).unwrap();
        // The simulated velocity at k = 3 turns negative: σ(3) = −1 through b1, σ(2) = +1 through b2.
        let phi = coulomb.filtered(3, 1, &b, -0.1, -4.0, |x| x);
        assert_eq!((phi, coulomb.at(2)), (-2.0 + 3.0, -1.0));
        // Friction of −0.1 V cannot reverse a forward partial of +4 counts: σ stays +1.
        let mut forward = FrictionInput::new(FrictionTerm::Coulomb, &y).unwrap();
        assert_eq!(forward.filtered(3, 1, &b, -0.1, 4.0, |x| x), 5.0);
        // Nor reverse a partial of 0.5 count: the interval is at rest, σ(3) = 0.
        let mut rest = FrictionInput::new(FrictionTerm::Coulomb, &y).unwrap();
        assert_eq!(
            (rest.filtered(3, 1, &b, -0.1, 0.5, |x| x), rest.at(2)),
            (3.0, 0.0)
        );
        // With a delay of two samples the sign is set after the value.
        let mut delayed = FrictionInput::new(FrictionTerm::Coulomb, &y).unwrap();
        assert_eq!(delayed.filtered(3, 2, &b, -0.1, 0.0, |x| x), 5.0);
        delayed.settle(3, 2, -3.0);
        assert_eq!(delayed.at(2), -1.0);
        assert!(FrictionInput::new(FrictionTerm::None, &y).is_none());
    }
}
