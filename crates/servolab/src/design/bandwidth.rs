//! The reference trajectory's frequency content, and the natural frequency it suggests.
//!
//! The brief suggests choosing the closed-loop ωn from the Fourier magnitude of the reference:
//! respond to most of its harmonic content, not all of it. [`trajectory_bandwidth`] computes the
//! one-sided magnitude |R(f)| of the sampled reference with a real FFT (`realfft`), zero-padded
//! to at least 4096 points to interpolate the spectrum, and the cumulative *magnitude* fraction
//! Σ|R| from the first non-DC bin up (the mean position needs no bandwidth). The magnitude, not
//! the energy |R|², is what the brief plots (on a log scale) and reads: the energy of a cubic
//! trajectory sits almost all below 1 Hz, and a loop designed to that would lag the reference by
//! hundreds of counts. The suggested ωn range is 2π times the frequencies at which the cumulative
//! fraction reaches the two fractions asked for (defaults 99 % and 99.9 %), and the suggested
//! ωn, the default design target, is the lower end: most, not all, of the content.
//!
//! ```
//! use servolab::design::bandwidth::{trajectory_bandwidth, ContentFractions};
//! let r = servolab::trajectory::build_trajectory(
//!     &servolab::trajectory::TrajectorySpec::brief(), servolab::brief::time_base()).unwrap();
//! let b = trajectory_bandwidth(&r.position_counts, 0.04, ContentFractions::default()).unwrap();
//! assert!(b.suggested_natural_frequency_rad_s > 1.0 && b.suggested_natural_frequency_rad_s < 20.0);
//! ```

use realfft::RealFftPlanner;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// The two cumulative-magnitude fractions that bound the suggested ωn range.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ContentFractions {
    /// The lower fraction (the suggested ωn), e.g. 0.99.
    pub low: f64,
    /// The upper fraction, e.g. 0.999.
    pub high: f64,
}

impl Default for ContentFractions {
    fn default() -> Self {
        ContentFractions {
            low: 0.99,
            high: 0.999,
        }
    }
}

/// The reference's spectrum and the ωn range it suggests.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TrajectoryBandwidth {
    /// Bin frequencies, Hz (0 to the Nyquist frequency).
    pub frequency_hz: Vec<f64>,
    /// |R(f)|, counts·s (the DFT times T, so it approximates the continuous transform).
    pub magnitude_counts_s: Vec<f64>,
    /// Cumulative magnitude fraction of the non-DC content up to each bin (0 at DC).
    pub cumulative_fraction: Vec<f64>,
    /// The fractions used.
    pub fractions: ContentFractions,
    /// [ωn at the low fraction, ωn at the high fraction], rad/s.
    pub suggested_range_rad_s: [f64; 2],
    /// The suggested ωn (the low end), rad/s.
    pub suggested_natural_frequency_rad_s: f64,
}

/// The spectrum of `reference` (counts, sampled at `sample_time_s`) and its suggested ωn.
pub fn trajectory_bandwidth(
    reference: &[f64],
    sample_time_s: f64,
    fractions: ContentFractions,
) -> Result<TrajectoryBandwidth> {
    crate::lti::Discrete::new(sample_time_s)?;
    if reference.len() < 4 {
        return Err(Error::InvalidTrajectory {
            reason: "the reference needs at least 4 samples for a spectrum".into(),
        });
    }
    Error::check_finite("reference", reference)?;
    if !(fractions.low > 0.0 && fractions.low <= fractions.high && fractions.high < 1.0) {
        return Err(Error::OutOfRange {
            name: "content fractions".into(),
            value: fractions.low,
            expected: "0 < low ≤ high < 1, e.g. 0.95 and 0.99".into(),
        });
    }
    let n = reference.len().next_power_of_two().max(4096);
    let mut input = vec![0.0; n];
    input[..reference.len()].copy_from_slice(reference);
    let fft = RealFftPlanner::<f64>::new().plan_fft_forward(n);
    let mut spectrum = fft.make_output_vec();
    fft.process(&mut input, &mut spectrum)
        .map_err(|e| Error::Numerical {
            operation: "FFT of the reference".into(),
            reason: e.to_string(),
        })?;
    let bins = spectrum.len();
    let frequency_hz: Vec<f64> = (0..bins)
        .map(|i| i as f64 / (n as f64 * sample_time_s))
        .collect();
    let magnitude_counts_s: Vec<f64> = spectrum.iter().map(|c| c.norm() * sample_time_s).collect();
    let total: f64 = magnitude_counts_s[1..].iter().sum();
    if total == 0.0 {
        return Err(Error::InvalidTrajectory {
            reason: "the reference is zero: it has no frequency content to design for".into(),
        });
    }
    let mut cumulative = Vec::with_capacity(bins);
    let mut acc = 0.0;
    cumulative.push(0.0);
    for e in &magnitude_counts_s[1..] {
        acc += e;
        cumulative.push(acc / total);
    }
    let at = |fraction: f64| {
        let i = cumulative
            .iter()
            .position(|&c| c >= fraction)
            .unwrap_or(bins - 1);
        std::f64::consts::TAU * frequency_hz[i]
    };
    let range = [at(fractions.low), at(fractions.high)];
    Ok(TrajectoryBandwidth {
        frequency_hz,
        magnitude_counts_s,
        cumulative_fraction: cumulative,
        fractions,
        suggested_range_rad_s: range,
        suggested_natural_frequency_rad_s: range[0],
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A sampled sinusoid of f0 puts its content at f0: the cumulative fraction jumps there, and
    /// the FFT magnitude at the bin equals the closed form N·A·T/2 for a whole number of periods.
    #[test]
    fn sinusoid_content_is_at_its_frequency() {
        let t = 0.04;
        let n = 4096;
        let f0 = 64.0 / (n as f64 * t); // exactly on a bin
        let r: Vec<f64> = (0..n)
            .map(|k| 3.0 * (std::f64::consts::TAU * f0 * k as f64 * t).sin())
            .collect();
        let b = trajectory_bandwidth(&r, t, ContentFractions::default()).unwrap();
        assert!((b.magnitude_counts_s[64] - n as f64 * 3.0 * t / 2.0).abs() < 1e-9);
        assert!((b.suggested_range_rad_s[0] - std::f64::consts::TAU * f0).abs() < 1e-12);
        assert!((b.suggested_range_rad_s[1] - std::f64::consts::TAU * f0).abs() < 1e-12);
    }

    #[test]
    fn bad_inputs_are_refused() {
        assert!(trajectory_bandwidth(&[0.0; 10], 0.04, ContentFractions::default()).is_err());
        let r: Vec<f64> = (0..20).map(f64::from).collect();
        let bad = ContentFractions {
            low: 0.99,
            high: 0.9,
        };
        assert!(trajectory_bandwidth(&r, 0.04, bad).is_err());
    }
}
