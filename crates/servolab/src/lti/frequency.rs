//! Frequency response (Bode data) of continuous and discrete systems.
//!
//! [`frequency_response`] (MATLAB `bode`) evaluates G at s = jω or z = e^{jωT} and returns the
//! magnitude in dB, the phase in degrees, *unwrapped*, and the frequency in rad/s and Hz.
//!
//! Phase convention: the phase at the first grid point is the sum of the factor angles of the
//! zeros-poles-gain form, arg K + Σ arg(x − zᵢ) − Σ arg(x − pᵢ) with each angle in (−180°, 180°]
//! and a negative gain counted as −180°; this is the phase reached by continuity from DC, so an
//! integrator starts near −90° and a double integrator near −180°, as in MATLAB. Later points are
//! unwrapped against their predecessor (steps of more than 180° are taken as wraps), so the grid
//! must be fine enough to resolve sharp resonances.
//!
//! A zero exactly on the grid gives |G| = 0; its magnitude is reported as −400 dB
//! ([`MAGNITUDE_FLOOR_DB`]) and its phase as that of the previous point. A pole exactly on the grid
//! is an error ([`Error::FrequencyAtPole`]).
//!
//! ```
//! use servolab::lti::TransferFunction;
//! use servolab::lti::frequency::frequency_response;
//! let g = TransferFunction::continuous(&[1.0], &[1.0, 0.0]).unwrap(); // 1/s
//! let r = frequency_response(&g, &[1.0, 10.0]).unwrap();
//! assert!((r.magnitude_db[1] + 20.0).abs() < 1e-12);
//! assert!((r.phase_deg[0] + 90.0).abs() < 1e-12);
//! ```

use crate::error::{Error, Result};
use crate::lti::lane_math;
use crate::lti::{TimeBase, TransferFunction};
pub use crate::simd::InstructionSet;
use crate::simd::instruction_set;
use num_complex::Complex64;
use serde::Serialize;

/// Magnitude reported for a zero that lies exactly on the frequency grid.
pub const MAGNITUDE_FLOOR_DB: f64 = -400.0;

/// Bode data on a frequency grid.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FrequencyResponse {
    /// Angular frequencies, rad/s.
    pub omega_rad_s: Vec<f64>,
    /// The same frequencies in Hz.
    pub frequency_hz: Vec<f64>,
    /// 20 log10 |G|, dB.
    pub magnitude_db: Vec<f64>,
    /// Unwrapped phase of G, degrees.
    pub phase_deg: Vec<f64>,
}

/// `points` logarithmically spaced frequencies from `min` to `max` (both included), rad/s; at
/// most [`MAX_GRID_POINTS`].
///
/// ```
/// # use servolab::lti::frequency::log_grid;
/// let w = log_grid(0.1, 10.0, 3).unwrap();
/// assert!((w[1] - 1.0).abs() < 1e-15);
/// ```
pub fn log_grid(min: f64, max: f64, points: usize) -> Result<Vec<f64>> {
    if points > MAX_GRID_POINTS {
        return Err(Error::TooMany {
            name: "frequency points".into(),
            value: points as u64,
            limit: MAX_GRID_POINTS as u64,
            bytes_per_item: BYTES_PER_GRID_POINT,
        });
    }
    if !(min.is_finite() && max.is_finite() && min > 0.0 && max > min) || points < 2 {
        return Err(Error::InvalidFrequencyGrid {
            reason: format!(
                "need 0 < min < max and at least 2 points (got min {min}, max {max}, {points} points)"
            ),
        });
    }
    let (a, b) = (min.log10(), max.log10());
    let step = (b - a) / (points - 1) as f64;
    let mut grid: Vec<f64> = (0..points)
        .map(|i| 10f64.powf(a + step * i as f64))
        .collect();
    grid[0] = min;
    grid[points - 1] = max;
    Ok(grid)
}

/// Most points of a frequency grid: a Bode plot needs hundreds; a million is far past any screen.
pub const MAX_GRID_POINTS: usize = 1_000_000;
/// Memory of one grid point with its response (frequency, magnitude, phase, a flag), rounded up,
/// bytes.
const BYTES_PER_GRID_POINT: u64 = 64;

/// A default Bode grid of `points` log-spaced frequencies: from two decades below the slowest
/// non-DC pole or zero (clamped to 1e-3 … 1e-2 rad/s) up to the Nyquist frequency π/T for a
/// discrete system, or two decades above the fastest root for a continuous one.
pub fn default_grid<T: TimeBase>(system: &TransferFunction<T>, points: usize) -> Result<Vec<f64>> {
    let mut roots = system.poles()?;
    roots.extend(system.zeros()?);
    let dt = system.time_base().sample_time();
    // Natural frequencies of the roots in rad/s (s-plane equivalents for discrete systems).
    let speeds: Vec<f64> = roots
        .iter()
        .filter_map(|r| match dt {
            Some(t) if r.norm() > 0.0 => Some(r.ln().norm() / t),
            Some(_) => None,
            None => Some(r.norm()),
        })
        .filter(|w| *w > 1e-9 && w.is_finite())
        .collect();
    let slowest = speeds.iter().copied().fold(f64::INFINITY, f64::min);
    let fastest = speeds.iter().copied().fold(0.0, f64::max);
    let low = if slowest.is_finite() {
        (slowest / 100.0).clamp(1e-3, 1e-2)
    } else {
        1e-2
    };
    let high = match dt {
        Some(t) => std::f64::consts::PI / t,
        None => (fastest * 100.0).max(100.0 * low).max(10.0),
    };
    log_grid(low.min(high / 1e3), high, points)
}

/// Evaluates the frequency response of `system` on `omega_rad_s` (positive, increasing).
///
/// # Errors
/// An empty, non-finite or non-increasing grid, or a frequency at a pole on the imaginary axis
/// or the unit circle.
#[doc(alias = "bode")]
#[doc(alias = "freqresp")]
pub fn frequency_response<T: TimeBase>(
    system: &TransferFunction<T>,
    omega_rad_s: &[f64],
) -> Result<FrequencyResponse> {
    frequency_response_with(instruction_set(), system, omega_rad_s)
}

/// [`frequency_response`] with the lane loop compiled for `set` instead of the widest one the
/// processor has (to compare them: all give identical numbers); a set the processor lacks is an
/// error.
pub fn frequency_response_with<T: TimeBase>(
    set: InstructionSet,
    system: &TransferFunction<T>,
    omega_rad_s: &[f64],
) -> Result<FrequencyResponse> {
    crate::simd::require(set)?;
    check_grid(omega_rad_s)?;
    let n = omega_rad_s.len();
    let mut magnitude_db = vec![0.0; n];
    let mut phase_deg = vec![0.0; n];
    let mut numerator_zero = vec![false; n];
    evaluate_lanes(
        set,
        system,
        omega_rad_s,
        &mut magnitude_db,
        &mut phase_deg,
        &mut numerator_zero,
    )?;
    // Unwrap: phase_deg holds wrapped phases; continue from the phase reached from DC.
    let mut previous = initial_phase_deg(system, omega_rad_s[0])?;
    let mut offset = 360.0 * ((previous - phase_deg[0]) / 360.0).round();
    for (p, &zero) in phase_deg.iter_mut().zip(&numerator_zero) {
        if zero {
            *p = previous;
            continue;
        }
        let mut unwrapped = *p + offset;
        while unwrapped - previous > 180.0 {
            unwrapped -= 360.0;
            offset -= 360.0;
        }
        while unwrapped - previous < -180.0 {
            unwrapped += 360.0;
            offset += 360.0;
        }
        *p = unwrapped;
        previous = unwrapped;
    }
    let frequency_hz = omega_rad_s
        .iter()
        .map(|w| w / std::f64::consts::TAU)
        .collect();
    Ok(FrequencyResponse {
        omega_rad_s: omega_rad_s.to_vec(),
        frequency_hz,
        magnitude_db,
        phase_deg,
    })
}

/// Frequencies per lane block in each instruction-set copy: four vector registers' worth with
/// AVX-512 and AVX2, eight with SSE2, so that the long dependency chains of the lane functions
/// overlap (measured best of 8, 16, 32 and 64). A lane computes the same whatever the block
/// width, so the copies agree bit for bit (a test).
const W_AVX512: usize = 32;
const W_AVX2: usize = 16;
const W_PORTABLE: usize = 16;

/// Magnitude (dB) and wrapped phase (degrees) at each frequency, a block of frequencies at a time in
/// lanes ([`lane_math`]'s sin/cos, ln and atan2, in the copy compiled for the processor's widest
/// instruction set: [`crate::simd`]). A frequency outside those functions' domains (ωT beyond
/// 10⁶, a magnitude ratio that is not a normal number) is redone alone with libm. Marks where the
/// numerator vanishes; a vanishing denominator is an error.
fn evaluate_lanes<T: TimeBase>(
    set: InstructionSet,
    system: &TransferFunction<T>,
    omega: &[f64],
    magnitude_db: &mut [f64],
    phase_deg: &mut [f64],
    numerator_zero: &mut [bool],
) -> Result<()> {
    let num = system.numerator().ascending();
    let den = system.denominator().ascending();
    let sample_time = system.time_base().sample_time();
    // `numerator_zero` first marks the points to look at again: a vanishing numerator or
    // denominator, or a lane function outside its domain.
    let out = LaneOutputs {
        magnitude_db,
        phase_deg,
        special: numerator_zero,
    };
    evaluate_dispatched(set, num, den, sample_time, omega, out);
    for k in 0..omega.len() {
        if !numerator_zero[k] {
            continue;
        }
        let point = scalar_point(system, omega[k]);
        if point.dn == 0.0 {
            return Err(Error::FrequencyAtPole {
                omega_rad_s: omega[k],
            });
        }
        numerator_zero[k] = point.nn == 0.0;
        magnitude_db[k] = if point.nn == 0.0 {
            MAGNITUDE_FLOOR_DB
        } else {
            point.db.max(MAGNITUDE_FLOOR_DB)
        };
        phase_deg[k] = point.phase_deg;
    }
    Ok(())
}

/// Where the lane loop writes: dB, wrapped phase in degrees, and whether a point needs another
/// look ([`scalar_point`]).
struct LaneOutputs<'a> {
    magnitude_db: &'a mut [f64],
    phase_deg: &'a mut [f64],
    special: &'a mut [bool],
}

/// One frequency's |N|², |D|², dB and wrapped phase.
struct RawPoint {
    nn: f64,
    dn: f64,
    db: f64,
    phase_deg: f64,
}

/// The point with libm and complex arithmetic (frequencies outside the lane functions' domains).
fn scalar_point<T: TimeBase>(system: &TransferFunction<T>, omega: f64) -> RawPoint {
    let x = system.time_base().frequency_point(omega);
    let n = horner_complex(system.numerator().ascending(), x);
    let d = horner_complex(system.denominator().ascending(), x);
    RawPoint {
        nn: n.norm_sqr(),
        dn: d.norm_sqr(),
        db: 20.0 * (n.norm().log10() - d.norm().log10()),
        phase_deg: (n.arg() - d.arg()).to_degrees(),
    }
}

fn horner_complex(ascending: &[f64], x: Complex64) -> Complex64 {
    ascending
        .iter()
        .rev()
        .fold(Complex64::new(0.0, 0.0), |acc, &c| acc * x + c)
}

/// The lane loop over all frequencies (a short last block is padded with the last frequency).
#[inline(always)]
fn evaluate_portable<const W: usize>(
    num: &[f64],
    den: &[f64],
    sample_time: Option<f64>,
    omega: &[f64],
    out: LaneOutputs<'_>,
) {
    let blocks = omega
        .chunks(W)
        .zip(out.magnitude_db.chunks_mut(W))
        .zip(out.phase_deg.chunks_mut(W))
        .zip(out.special.chunks_mut(W));
    for (((w, db), phase), special) in blocks {
        let mut block = [w[w.len() - 1]; W];
        block[..w.len()].copy_from_slice(w);
        let (b_db, b_phase, b_special) = evaluate_block(num, den, sample_time, &block);
        db.copy_from_slice(&b_db[..w.len()]);
        phase.copy_from_slice(&b_phase[..w.len()]);
        special.copy_from_slice(&b_special[..w.len()]);
    }
}

/// `W` frequencies: x = jω or e^{jωT}, N(x) and D(x) by Horner's rule, |N|², |D|², and the
/// magnitude (dB, floored) and wrapped phase (degrees) of N/D from |N|²/|D|² and N·conj(D);
/// marks the points where N or D vanishes or a lane function left its domain.
#[inline(always)]
fn evaluate_block<const W: usize>(
    num: &[f64],
    den: &[f64],
    sample_time: Option<f64>,
    omega: &[f64; W],
) -> ([f64; W], [f64; W], [bool; W]) {
    let (mut xr, mut xi, mut x_fast) = ([0.0; W], [0.0; W], [true; W]);
    match sample_time {
        Some(t) => {
            for i in 0..W {
                let theta = omega[i] * t;
                let (sin, cos) = lane_math::sin_cos(theta);
                (xr[i], xi[i]) = (cos, sin);
                x_fast[i] = lane_math::sin_cos_in_domain(theta);
            }
        }
        None => xi = *omega,
    }
    let (nr, ni) = horner_lanes(num, &xr, &xi);
    let (dr, di) = horner_lanes(den, &xr, &xi);
    let (mut db, mut phase, mut special) = ([0.0; W], [0.0; W], [false; W]);
    for i in 0..W {
        let nn = nr[i] * nr[i] + ni[i] * ni[i];
        let dn = dr[i] * dr[i] + di[i] * di[i];
        // N · conj(D) has the phase of N/D.
        let (pr, pi) = (nr[i] * dr[i] + ni[i] * di[i], ni[i] * dr[i] - nr[i] * di[i]);
        let ratio = nn / dn;
        db[i] = (DB_PER_NEPER_POWER * lane_math::ln(ratio)).max(MAGNITUDE_FLOOR_DB);
        phase[i] = lane_math::atan2(pi, pr) * (180.0 / std::f64::consts::PI);
        let fast = x_fast[i] & lane_math::ln_in_domain(ratio) & lane_math::atan2_in_domain(pi, pr);
        special[i] = !fast | (nn == 0.0) | (dn == 0.0);
    }
    (db, phase, special)
}

/// Horner's rule for real ascending coefficients at `W` complex points.
#[inline(always)]
fn horner_lanes<const W: usize>(
    ascending: &[f64],
    xr: &[f64; W],
    xi: &[f64; W],
) -> ([f64; W], [f64; W]) {
    let (mut ar, mut ai) = ([0.0; W], [0.0; W]);
    for &c in ascending.iter().rev() {
        for i in 0..W {
            let r = ar[i] * xr[i] - ai[i] * xi[i] + c;
            ai[i] = ar[i] * xi[i] + ai[i] * xr[i];
            ar[i] = r;
        }
    }
    (ar, ai)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn evaluate_avx512(
    num: &[f64],
    den: &[f64],
    sample_time: Option<f64>,
    omega: &[f64],
    out: LaneOutputs<'_>,
) {
    evaluate_portable::<W_AVX512>(num, den, sample_time, omega, out)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn evaluate_avx2(
    num: &[f64],
    den: &[f64],
    sample_time: Option<f64>,
    omega: &[f64],
    out: LaneOutputs<'_>,
) {
    evaluate_portable::<W_AVX2>(num, den, sample_time, omega, out)
}

/// Calls the copy of the lane loop compiled for `set`.
#[allow(unsafe_code)]
fn evaluate_dispatched(
    set: InstructionSet,
    num: &[f64],
    den: &[f64],
    sample_time: Option<f64>,
    omega: &[f64],
    out: LaneOutputs<'_>,
) {
    match set {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: `evaluate_avx512` is safe code compiled with AVX-512F instructions; calling it
        // is sound exactly when the processor has AVX-512F, and `set` is AVX-512 only when
        // `simd::available_instruction_sets` detected it (`is_x86_feature_detected!`).
        InstructionSet::Avx512 => unsafe { evaluate_avx512(num, den, sample_time, omega, out) },
        #[cfg(target_arch = "x86_64")]
        // SAFETY: as above, with AVX2 detected by `is_x86_feature_detected!("avx2")`.
        InstructionSet::Avx2 => unsafe { evaluate_avx2(num, den, sample_time, omega, out) },
        _ => evaluate_portable::<W_PORTABLE>(num, den, sample_time, omega, out),
    }
}

/// 10 / ln 10: converts ln of a power ratio to dB.
const DB_PER_NEPER_POWER: f64 = 10.0 / std::f64::consts::LN_10;

fn check_grid(omega: &[f64]) -> Result<()> {
    if omega.is_empty() {
        return Err(Error::InvalidFrequencyGrid {
            reason: "the grid is empty".into(),
        });
    }
    // One branch-free pass for the common, valid case; the checks below say what is wrong.
    let mut valid = omega[0].is_finite() & (omega[0] > 0.0);
    for pair in omega.windows(2) {
        valid &= pair[1].is_finite() & (pair[1] > pair[0]);
    }
    if valid {
        return Ok(());
    }
    if let Some(w) = omega.iter().find(|w| !(w.is_finite() && **w > 0.0)) {
        return Err(Error::InvalidFrequencyGrid {
            reason: format!("frequencies must be finite and above zero (found {w})"),
        });
    }
    Err(Error::InvalidFrequencyGrid {
        reason: "frequencies must increase".into(),
    })
}

/// The phase at `omega`, reached by continuity from DC: the sum of factor angles.
fn initial_phase_deg<T: TimeBase>(system: &TransferFunction<T>, omega: f64) -> Result<f64> {
    let x = system.time_base().frequency_point(omega);
    let gain = system.zpk_gain();
    let mut phase = if gain < 0.0 { -180.0 } else { 0.0 };
    for z in system.zeros()? {
        if (x - z).norm() > 0.0 {
            phase += arg_deg(x - z);
        }
    }
    for p in system.poles()? {
        phase -= arg_deg(x - p);
    }
    Ok(phase)
}

fn arg_deg(c: Complex64) -> f64 {
    c.im.atan2(c.re).to_degrees()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lti::TransferFunction;
    use crate::simd::available_instruction_sets;

    #[test]
    fn first_order_lag_in_closed_form() {
        // 1/(s+1): |G| = 1/sqrt(1+w²), phase = -atan(w).
        let g = TransferFunction::continuous(&[1.0], &[1.0, 1.0]).unwrap();
        let w = log_grid(0.01, 100.0, 41).unwrap();
        let r = frequency_response(&g, &w).unwrap();
        for i in 0..w.len() {
            let mag = -10.0 * (1.0 + w[i] * w[i]).log10();
            assert!((r.magnitude_db[i] - mag).abs() < 1e-12);
            assert!((r.phase_deg[i] + w[i].atan().to_degrees()).abs() < 1e-10);
        }
    }

    #[test]
    fn double_integrator_phase_starts_at_minus_180_and_unwraps() {
        // ZOH of 1/s² is T²(z+1)/(2(z-1)²): phase -180° at DC falling to -270°... at Nyquist
        // the zero at -1 is hit exactly.
        let t = 0.1;
        let g =
            TransferFunction::discrete(&[t * t / 2.0, t * t / 2.0], &[1.0, -2.0, 1.0], t).unwrap();
        let w = log_grid(1e-3, std::f64::consts::PI / t, 200).unwrap();
        let r = frequency_response(&g, &w).unwrap();
        assert!((r.phase_deg[0] + 180.0).abs() < 0.01, "{}", r.phase_deg[0]);
        // Exact: phase = -180° for all w < Nyquist (the zero at -1 adds +wT/2, the double pole -wT).
        for (i, p) in r.phase_deg.iter().enumerate().take(199) {
            let expected = -180.0 + (w[i] * t / 2.0).to_degrees() - (w[i] * t).to_degrees();
            assert!((p - expected).abs() < 1e-9, "{i}: {p} vs {expected}");
        }
        // At Nyquist the zero at -1 is hit up to the rounding of e^{jπ}: a deep notch.
        assert!(r.magnitude_db[199] < -300.0);
    }

    /// Every instruction-set copy of the lane loop gives the same bits.
    #[test]
    fn instruction_sets_give_identical_responses() {
        let plant = crate::brief::g1_zoh(0.04).unwrap();
        let lead = TransferFunction::discrete(&[0.004, -0.00368], &[1.0, -0.6], 0.04).unwrap();
        let l = lead.series(&plant).unwrap();
        let w = log_grid(1e-3, std::f64::consts::PI / 0.04, 1001).unwrap();
        let reference = frequency_response(&l, &w).unwrap();
        for &set in available_instruction_sets() {
            assert_eq!(
                frequency_response_with(set, &l, &w).unwrap(),
                reference,
                "{set:?}"
            );
        }
    }

    /// Frequencies where the lane functions are out of their domains (ωT beyond 10⁶, |G|² beyond
    /// the largest double) are evaluated with libm, and agree with G evaluated directly.
    #[test]
    fn points_outside_the_lane_domains_agree_with_direct_evaluation() {
        let t = 0.04;
        let g = TransferFunction::discrete(&[0.5, 0.2], &[1.0, -1.5, 0.7], t).unwrap();
        let w = [1.0, 2.4e7 + 1.0, 5e7 + 3.0, 1.0e8 + 7.0];
        let r = frequency_response(&g, &w).unwrap();
        for (i, &omega) in w.iter().enumerate() {
            let h = g.evaluate(Complex64::from_polar(1.0, omega * t));
            assert!(
                (r.magnitude_db[i] - 20.0 * h.norm().log10()).abs() < 1e-9,
                "{omega}"
            );
            let wrapped = (r.phase_deg[i] - h.arg().to_degrees()).rem_euclid(360.0);
            assert!(
                wrapped.min(360.0 - wrapped) < 1e-6,
                "{omega}: {}",
                r.phase_deg[i]
            );
        }
        // 1e300/(s + 1): |G|² overflows a double; 20 log10 |G| does not.
        let huge = TransferFunction::continuous(&[1e300], &[1.0, 1.0]).unwrap();
        let r = frequency_response(&huge, &[1.0, 10.0]).unwrap();
        for (i, omega) in [1.0f64, 10.0].into_iter().enumerate() {
            let mag = 6000.0 - 10.0 * (1.0 + omega * omega).log10();
            assert!(
                (r.magnitude_db[i] - mag).abs() < 1e-9,
                "{}",
                r.magnitude_db[i]
            );
            assert!((r.phase_deg[i] + omega.atan().to_degrees()).abs() < 1e-9);
        }
    }

    #[test]
    fn bad_grids_and_poles_on_the_grid_are_errors() {
        let g = TransferFunction::continuous(&[1.0], &[1.0, 0.0, 1.0]).unwrap(); // poles ±j
        assert!(matches!(
            frequency_response(&g, &[0.5, 1.0]),
            Err(Error::FrequencyAtPole { .. })
        ));
        assert!(frequency_response(&g, &[]).is_err());
        assert!(frequency_response(&g, &[2.0, 1.5]).is_err());
        assert!(frequency_response(&g, &[0.0, 1.5]).is_err());
    }
}
