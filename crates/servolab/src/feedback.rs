//! The feedback loop D(z)·G(z) as one value: its loop gain, its closed loop, the closed-loop
//! poles, and the one definition of stability used everywhere in servolab.
//!
//! **Stability** is decided by the spectral radius of the closed loop, the largest |z| over the
//! roots of the characteristic polynomial den(L) + num(L): the loop is stable exactly when it is
//! below 1 ([`Stability`]). The margins, the root locus's stable gain ranges, the tuner's
//! constraints and the pipeline's choice of starting designs all call [`Stability::of_characteristic`].
//!
//! ```
//! use servolab::controller::SampledController;
//! use servolab::feedback::Loop;
//! let plant = servolab::brief::g1_zoh(0.04).unwrap();
//! let lead = SampledController::new(servolab::brief::default_lead(), 0.04).unwrap();
//! let l = Loop::new(&lead, &plant).unwrap();
//! let s = l.stability().unwrap();
//! assert!(s.stable && s.spectral_radius < 1.0);
//! assert_eq!(l.closed_loop_poles().unwrap().len(), 3);
//! ```

use num_complex::Complex64;
use serde::Serialize;

use crate::controller::{Controller, SampledController};
use crate::error::Result;
use crate::lti::{Discrete, TransferFunction};
use crate::poly::Polynomial;

/// Whether a closed loop is stable, and by how much.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Stability {
    /// The largest |z| over the closed-loop poles.
    pub spectral_radius: f64,
    /// `spectral_radius < 1`.
    pub stable: bool,
}

impl Stability {
    /// The stability of the closed loop whose poles are `poles`.
    pub fn of_poles(poles: &[Complex64]) -> Self {
        let spectral_radius = poles.iter().map(|p| p.norm()).fold(0.0, f64::max);
        Stability {
            spectral_radius,
            stable: spectral_radius < 1.0,
        }
    }

    /// The stability of the closed loop whose characteristic polynomial is `characteristic`.
    ///
    /// # Errors
    /// A polynomial whose roots cannot be computed (non-finite coefficients).
    pub fn of_characteristic(characteristic: &Polynomial) -> Result<Self> {
        Ok(Self::of_poles(&characteristic.roots()?))
    }
}

/// The loop L(z) = D(z) G(z) of a controller and a plant on one time base.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Loop {
    gain: TransferFunction<Discrete>,
}

impl Loop {
    /// The loop of `controller` around `plant`.
    ///
    /// # Errors
    /// [`crate::Error::TimeBaseMismatch`] when their sample times differ; non-finite parameters.
    pub fn new(controller: &SampledController, plant: &TransferFunction<Discrete>) -> Result<Self> {
        controller.time_base().require_same(
            &plant.time_base(),
            "the controller",
            "the plant G(z)",
            "design the controller at the plant's sample time",
        )?;
        Self::of(&controller.transfer_function()?, plant)
    }

    /// The loop of `controller` run at the plant's sample time (a design made on that plant).
    ///
    /// # Errors
    /// Non-finite parameters.
    pub fn at_plant_rate(
        controller: &Controller,
        plant: &TransferFunction<Discrete>,
    ) -> Result<Self> {
        Self::of(&controller.transfer_function(plant.sample_time_s())?, plant)
    }

    /// The loop shape D(z)G(z)/K of `controller` at the plant's sample time: the loop whose gain
    /// the root locus varies.
    ///
    /// # Errors
    /// Non-finite parameters.
    pub fn unit_gain(controller: &Controller, plant: &TransferFunction<Discrete>) -> Result<Self> {
        Self::at_plant_rate(&controller.with_gain(1.0), plant)
    }

    /// The loop of any D(z) and G(z) on one time base.
    ///
    /// # Errors
    /// Different sample times.
    pub fn of(
        controller: &TransferFunction<Discrete>,
        plant: &TransferFunction<Discrete>,
    ) -> Result<Self> {
        Ok(Loop {
            gain: controller.series(plant)?,
        })
    }

    /// The loop gain L = D G.
    pub fn loop_gain(&self) -> &TransferFunction<Discrete> {
        &self.gain
    }

    /// The characteristic polynomial den(L) + num(L), whose roots are the closed-loop poles.
    pub fn characteristic_polynomial(&self) -> Polynomial {
        self.gain.denominator() + self.gain.numerator()
    }

    /// The closed loop T = L/(1 + L).
    ///
    /// # Errors
    /// A degenerate loop (1 + L identically zero).
    pub fn closed_loop(&self) -> Result<TransferFunction<Discrete>> {
        self.gain.unity_feedback()
    }

    /// The closed-loop poles.
    ///
    /// # Errors
    /// Roots that cannot be computed.
    pub fn closed_loop_poles(&self) -> Result<Vec<Complex64>> {
        self.characteristic_polynomial().roots()
    }

    /// Stability by the spectral radius (module doc).
    ///
    /// # Errors
    /// Roots that cannot be computed.
    pub fn stability(&self) -> Result<Stability> {
        Stability::of_characteristic(&self.characteristic_polynomial())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The closed-loop poles are the poles of the unity-feedback transfer function, a second
    /// computation of the same loop.
    #[test]
    fn poles_are_those_of_the_closed_loop_transfer_function() {
        let plant = crate::brief::g1_zoh(0.04).unwrap();
        let l = Loop::at_plant_rate(&crate::brief::default_lead(), &plant).unwrap();
        let mut a = l.closed_loop_poles().unwrap();
        let mut b = l.closed_loop().unwrap().poles().unwrap();
        let key = |z: &Complex64| (z.re, z.im);
        a.sort_by(|x, y| key(x).partial_cmp(&key(y)).unwrap());
        b.sort_by(|x, y| key(x).partial_cmp(&key(y)).unwrap());
        assert_eq!(a.len(), b.len());
        for (x, y) in a.iter().zip(&b) {
            assert!((x - y).norm() < 1e-9, "{x} vs {y}");
        }
    }

    /// P on ZOH(G1) is stable exactly below the critical gain of Jury's test (closed form).
    #[test]
    fn high_gain_is_unstable() {
        let plant = crate::brief::g1_zoh(0.04).unwrap();
        // z² + (K b1 − (1 + p)) z + (p + K b2) with p = e^{−0.4 T}: |z1 z2| = p + K b2 ≥ 1 for
        // K ≥ (1 − p)/b2, the critical gain of the product of the roots.
        let b = plant.numerator().descending();
        let p = (-0.4f64 * 0.04).exp();
        let critical = (1.0 - p) / b[1];
        for (k, stable) in [(0.9 * critical, true), (1.1 * critical, false)] {
            let l = Loop::at_plant_rate(&Controller::P { k }, &plant).unwrap();
            assert_eq!(l.stability().unwrap().stable, stable, "K = {k}");
        }
    }
}
