//! The virtual rig's parameters: physical names and units, defaults, TOML loading, validation
//! and seeded variation.
//!
//! [`RigParameters::default`] is `docs/domain.md`'s "Default virtual rig". Every value can be overridden
//! from a TOML file that names only what it changes; an unknown key is an error (a misspelt key
//! must not silently leave the default in place):
//!
//! ```toml
//! [timing]
//! sample_time_s = 0.04             # T
//! computation_delay_samples = 0    # whole samples between reading y(k) and applying u(k)
//! integration_step_s = 0.001       # largest RK4 step; each sample takes ceil(T/step) equal steps
//!
//! [motor]
//! inertia_kg_m2 = 0.0225           # J: motor rotor and beam
//! torque_constant_n_m_per_a = 0.0912
//!
//! [friction]
//! viscous_n_m_s_per_rad = 0.009    # B
//! dry = "stick_slip"               # or "none" (viscous friction stays)
//! coulomb_n_m = 0.035              # Tc, while sliding
//! static_n_m = 0.045               # Ts ≥ Tc, to break away from rest
//!
//! [structural_mode]
//! model = "on_measured_angle"      # or "none"
//! frequency_hz = 7.5
//! damping_ratio = 0.03
//!
//! [amplifier]
//! gain_a_per_v = 2.5
//! limits = "enforced"              # or "removed"
//! input_limit_v = 5.0              # ±
//! current_limit_a = 12.0           # ±
//! current_loop = "ideal"           # or "first_order_lag"
//! current_loop_time_constant_s = 0.0005
//!
//! [dac]
//! model = "quantized"              # or "ideal"
//! bits = 12
//! range_v = 5.0                    # ±
//!
//! [encoder]
//! counts_per_revolution = 4000
//! reading = "round"                # "floor" or "continuous"
//! ```
//!
//! Validation ([`RigParameters::validate`]) rejects non-finite values, a non-positive inertia,
//! torque constant, gain, limit, time constant or sample period, negative friction, a static
//! friction below the Coulomb friction, an integration step longer than the sample period or too
//! long for the structural mode, and names the key and what to do.
//!
//! [`RigParameters::vary`] perturbs the physical parameters by up to ±F (seeded), so every
//! student gets their own rig; F = 0 returns the parameters unchanged, bit for bit.
//!
//! ```
//! use servolab::lab::rig::RigParameters;
//! let rig = RigParameters::from_toml_str("[motor]\ninertia_kg_m2 = 0.03\n").unwrap();
//! assert_eq!(rig.motor.inertia_kg_m2, 0.03);
//! assert_eq!(rig.friction.coulomb_n_m, 0.035); // the default
//! assert!(RigParameters::from_toml_str("[motor]\ninertia = 0.03\n").is_err());
//! ```

use std::f64::consts::PI;
use std::path::Path;

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// The ChaCha stream that [`RigParameters::vary`] draws from (the experiment signals use
/// stream 0 of the same seed, so the two never share numbers).
pub const VARIATION_STREAM: u64 = 1;

/// The largest variation fraction [`RigParameters::vary`] accepts (±50 %).
pub const MAX_VARIATION: f64 = 0.5;

/// The largest ωr·h (structural-mode frequency times RK4 step) accepted: RK4's error per step
/// on the mode is about (ωr h)⁵/120, so 0.5 keeps it below 3·10⁻⁴ of the mode's amplitude.
pub const MAX_MODE_STEP_PRODUCT: f64 = 0.5;

/// All parameters of the virtual rig.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct RigParameters {
    /// Sampling, computation delay and integration step.
    pub timing: Timing,
    /// Inertia and torque constant.
    pub motor: Motor,
    /// Viscous and dry friction.
    pub friction: Friction,
    /// The beam's structural resonance.
    pub structural_mode: StructuralMode,
    /// The PWM current amplifier.
    pub amplifier: Amplifier,
    /// The D/A converter.
    pub dac: Dac,
    /// The quadrature encoder.
    pub encoder: Encoder,
}

/// Sampling, computation delay and integration step.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Timing {
    /// Sample period T, seconds (the brief's 25 Hz: 0.04 s).
    pub sample_time_s: f64,
    /// Whole samples between reading y(k) and applying the command computed from it (0: the
    /// command computed at kT is applied from kT on, the brief's loop).
    pub computation_delay_samples: u32,
    /// Largest RK4 step, seconds; each sample is split into ceil(T / step) equal steps.
    pub integration_step_s: f64,
}

impl Default for Timing {
    fn default() -> Self {
        Timing {
            sample_time_s: crate::brief::SAMPLE_TIME_S,
            computation_delay_samples: 0,
            integration_step_s: 0.001,
        }
    }
}

/// The motor and the beam as one rigid inertia.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Motor {
    /// J, kg m²: 0.21 kg channel, 0.559 m, end-mounted (m L²/3 ≈ 0.022) plus rotor.
    pub inertia_kg_m2: f64,
    /// Kt, N m/A: 155 oz-in at the 12 A peak.
    pub torque_constant_n_m_per_a: f64,
}

impl Default for Motor {
    fn default() -> Self {
        Motor {
            inertia_kg_m2: 0.0225,
            torque_constant_n_m_per_a: 0.0912,
        }
    }
}

/// Whether the rig has dry (Coulomb and static) friction.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DryFriction {
    /// Karnopp-style stick-slip: stuck until the motor torque exceeds the static friction,
    /// then a constant Coulomb torque against the motion.
    StickSlip,
    /// No dry friction (viscous friction only): the rig is linear in this respect.
    None,
}

/// Viscous and dry friction at the motor shaft.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Friction {
    /// B, N m s/rad: J/B = 2.5 s (current drive, so no back-EMF damping).
    pub viscous_n_m_s_per_rad: f64,
    /// Whether there is dry friction.
    pub dry: DryFriction,
    /// Tc, N m, opposing the motion while sliding (brush friction, ≈ 0.15 V of command).
    pub coulomb_n_m: f64,
    /// Ts ≥ Tc, N m: the torque needed to break away from rest (≈ 0.20 V of command).
    pub static_n_m: f64,
}

impl Default for Friction {
    fn default() -> Self {
        Friction {
            viscous_n_m_s_per_rad: 0.009,
            dry: DryFriction::StickSlip,
            coulomb_n_m: 0.035,
            static_n_m: 0.045,
        }
    }
}

/// Whether the rig has the structural mode.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StructuralModeModel {
    /// The measured angle is the shaft angle through ωr²/(s² + 2ζωr s + ωr²) (G2 of `docs/domain.md`).
    OnMeasuredAngle,
    /// The measured angle is the shaft angle.
    None,
}

/// The beam's structural resonance, as it appears in the measured angle.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct StructuralMode {
    /// On or off.
    pub model: StructuralModeModel,
    /// Natural frequency, Hz.
    pub frequency_hz: f64,
    /// Damping ratio ζ.
    pub damping_ratio: f64,
}

impl Default for StructuralMode {
    fn default() -> Self {
        StructuralMode {
            model: StructuralModeModel::OnMeasuredAngle,
            frequency_hz: 7.5,
            damping_ratio: 0.03,
        }
    }
}

/// Whether the amplifier's input and current limits act.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AmplifierLimits {
    /// The input is clipped to ±input limit and the current to ±current limit.
    Enforced,
    /// No clipping (for the linear-consistency check).
    Removed,
}

/// How the amplifier's current follows its command.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CurrentLoop {
    /// The current equals the command at once.
    Ideal,
    /// The current follows the command through 1/(τ s + 1).
    FirstOrderLag,
}

/// The PWM current amplifier.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Amplifier {
    /// Ka, A/V.
    pub gain_a_per_v: f64,
    /// Whether the limits act.
    pub limits: AmplifierLimits,
    /// Input range, ± volts.
    pub input_limit_v: f64,
    /// Current limit, ± amperes (the motor's peak rating).
    pub current_limit_a: f64,
    /// Ideal or lagging current loop.
    pub current_loop: CurrentLoop,
    /// τ of the lagging current loop, seconds (used with `first_order_lag`).
    pub current_loop_time_constant_s: f64,
}

impl Default for Amplifier {
    fn default() -> Self {
        Amplifier {
            gain_a_per_v: 2.5,
            limits: AmplifierLimits::Enforced,
            input_limit_v: 5.0,
            current_limit_a: 12.0,
            current_loop: CurrentLoop::Ideal,
            current_loop_time_constant_s: 0.0005,
        }
    }
}

/// Whether the D/A converter quantizes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DacModel {
    /// Offset-binary codes 0 … 2^bits − 1 over ±range: out = −range + code·LSB,
    /// code = round((u + range)/LSB) clamped, LSB = 2·range/2^bits (0 V is code 2^(bits−1)).
    Quantized,
    /// The command passes unchanged.
    Ideal,
}

/// The D/A converter.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Dac {
    /// Quantized or ideal.
    pub model: DacModel,
    /// Resolution, bits (1 … 24).
    pub bits: u32,
    /// Output range, ± volts.
    pub range_v: f64,
}

impl Default for Dac {
    fn default() -> Self {
        Dac {
            model: DacModel::Quantized,
            bits: 12,
            range_v: 5.0,
        }
    }
}

impl Dac {
    /// One code step, volts.
    pub fn lsb_v(&self) -> f64 {
        2.0 * self.range_v / f64::from(1u32 << self.bits)
    }
}

/// How the encoder turns the measured angle into counts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EncoderReading {
    /// The nearest whole count (the start position sits at the centre of a count).
    Round,
    /// The whole count at or below (the start position sits on a count edge).
    Floor,
    /// No quantization (for the linear-consistency check).
    Continuous,
}

/// The incremental quadrature encoder.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Encoder {
    /// Counts per revolution (quadrature edges).
    pub counts_per_revolution: u32,
    /// How angles become counts.
    pub reading: EncoderReading,
}

impl Default for Encoder {
    fn default() -> Self {
        Encoder {
            counts_per_revolution: 4000,
            reading: EncoderReading::Round,
        }
    }
}

impl Encoder {
    /// Counts per radian, N/(2π).
    pub fn counts_per_rad(&self) -> f64 {
        f64::from(self.counts_per_revolution) / (2.0 * PI)
    }
}

impl RigParameters {
    /// Parses a rig file: any subset of the keys in the module doc; the rest keep their
    /// defaults. The result is validated.
    pub fn from_toml_str(text: &str) -> Result<Self> {
        let rig: RigParameters = toml::from_str(text).map_err(|e| Error::MalformedFile {
            kind: "rig file (TOML)".into(),
            reason: format!(
                "{}; `servolab lab rig` prints every key with its default",
                e.to_string().trim_end()
            ),
        })?;
        rig.validate()?;
        Ok(rig)
    }

    /// The parameters as a complete rig file (TOML), which [`RigParameters::from_toml_str`]
    /// reads back exactly.
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("rig parameters always serialize to TOML")
    }

    /// Reads and validates a rig file.
    pub fn read(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::Io {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        Self::from_toml_str(&text).map_err(|e| match e {
            Error::MalformedFile { kind, reason } => Error::MalformedFile {
                kind: format!("{kind} {}", path.display()),
                reason,
            },
            other => other,
        })
    }

    /// The same rig with dry friction, D/A and encoder quantization and amplifier limits off:
    /// a linear system whose sampled response is the ZOH model of
    /// [`crate::lab::dynamics::linear_model`].
    pub fn linearized(&self) -> Self {
        let mut rig = self.clone();
        rig.friction.dry = DryFriction::None;
        rig.dac.model = DacModel::Ideal;
        rig.encoder.reading = EncoderReading::Continuous;
        rig.amplifier.limits = AmplifierLimits::Removed;
        rig
    }

    /// Integration sub-steps per sample, ceil(T / step) (at least 1).
    pub fn substeps_per_sample(&self) -> usize {
        let n = (self.timing.sample_time_s / self.timing.integration_step_s).ceil();
        // Validation bounds T/step, so the cast is exact.
        (n.max(1.0)) as usize
    }

    /// The structural mode's natural frequency ωr, rad/s.
    pub fn mode_rad_s(&self) -> f64 {
        2.0 * PI * self.structural_mode.frequency_hz
    }

    /// Checks every value; the error names the key and what is accepted.
    ///
    /// # Errors
    /// [`Error::InvalidRigParameter`] naming the key, its value and what is accepted.
    pub fn validate(&self) -> Result<()> {
        self.validate_timing()?;
        self.validate_mechanics()?;
        self.validate_electronics()
    }

    /// Sample period, integration step, computation delay.
    fn validate_timing(&self) -> Result<()> {
        let t = &self.timing;
        positive("timing.sample_time_s", t.sample_time_s)?;
        positive("timing.integration_step_s", t.integration_step_s)?;
        if t.integration_step_s > t.sample_time_s {
            return Err(invalid(
                "timing.integration_step_s",
                t.integration_step_s,
                format!(
                    "at most the sample period ({} s); each sample is split into equal RK4 steps",
                    t.sample_time_s
                ),
            ));
        }
        if t.sample_time_s / t.integration_step_s > 1e6 {
            return Err(invalid(
                "timing.integration_step_s",
                t.integration_step_s,
                "at least a millionth of the sample period".into(),
            ));
        }
        if t.computation_delay_samples > 1000 {
            return Err(invalid(
                "timing.computation_delay_samples",
                f64::from(t.computation_delay_samples),
                "a whole number of samples from 0 to 1000".into(),
            ));
        }
        Ok(())
    }

    /// Motor, friction and the structural mode (with the step it needs).
    fn validate_mechanics(&self) -> Result<()> {
        let t = &self.timing;
        positive("motor.inertia_kg_m2", self.motor.inertia_kg_m2)?;
        positive(
            "motor.torque_constant_n_m_per_a",
            self.motor.torque_constant_n_m_per_a,
        )?;
        let f = &self.friction;
        non_negative("friction.viscous_n_m_s_per_rad", f.viscous_n_m_s_per_rad)?;
        non_negative("friction.coulomb_n_m", f.coulomb_n_m)?;
        non_negative("friction.static_n_m", f.static_n_m)?;
        if f.static_n_m < f.coulomb_n_m {
            return Err(invalid(
                "friction.static_n_m",
                f.static_n_m,
                format!(
                    "at least the Coulomb friction ({} N m): breaking away takes at least the \
                     torque that keeps the shaft sliding",
                    f.coulomb_n_m
                ),
            ));
        }
        let m = &self.structural_mode;
        positive("structural_mode.frequency_hz", m.frequency_hz)?;
        non_negative("structural_mode.damping_ratio", m.damping_ratio)?;
        let step = t.sample_time_s / self.substeps_per_sample() as f64;
        if m.model == StructuralModeModel::OnMeasuredAngle
            && self.mode_rad_s() * step > MAX_MODE_STEP_PRODUCT
        {
            return Err(invalid(
                "timing.integration_step_s",
                t.integration_step_s,
                format!(
                    "at most {:.3e} s for a {} Hz structural mode (2π·f·step ≤ \
                     {MAX_MODE_STEP_PRODUCT} keeps RK4 accurate); reduce the step",
                    MAX_MODE_STEP_PRODUCT / self.mode_rad_s(),
                    m.frequency_hz
                ),
            ));
        }
        Ok(())
    }

    /// Amplifier, D/A and encoder.
    fn validate_electronics(&self) -> Result<()> {
        let a = &self.amplifier;
        positive("amplifier.gain_a_per_v", a.gain_a_per_v)?;
        positive("amplifier.input_limit_v", a.input_limit_v)?;
        positive("amplifier.current_limit_a", a.current_limit_a)?;
        positive(
            "amplifier.current_loop_time_constant_s",
            a.current_loop_time_constant_s,
        )?;
        if !(1..=24).contains(&self.dac.bits) {
            return Err(invalid(
                "dac.bits",
                f64::from(self.dac.bits),
                "a whole number of bits from 1 to 24".into(),
            ));
        }
        positive("dac.range_v", self.dac.range_v)?;
        if self.encoder.counts_per_revolution == 0 {
            return Err(invalid(
                "encoder.counts_per_revolution",
                0.0,
                "a whole number above zero (4000 for the brief's encoder)".into(),
            ));
        }
        Ok(())
    }

    /// This rig with its physical parameters each multiplied by 1 + F·x, x uniform in [−1, 1),
    /// drawn from ChaCha8 seeded with `seed` on stream [`VARIATION_STREAM`], in a fixed order:
    /// inertia, torque constant, viscous friction, Coulomb friction, the static friction's
    /// excess over Coulomb (so Ts ≥ Tc stays true), mode frequency, mode damping, amplifier
    /// gain. Sample period, limits, D/A, encoder and delays are the equipment's specification
    /// and stay. `fraction` = F must lie in [0, [`MAX_VARIATION`]]; F = 0 returns the same
    /// parameters bit for bit.
    ///
    /// ```
    /// use servolab::lab::rig::RigParameters;
    /// let nominal = RigParameters::default();
    /// assert_eq!(nominal.vary(0.0, 7).unwrap(), nominal);
    /// let student = nominal.vary(0.2, 7).unwrap();
    /// let ratio = student.motor.inertia_kg_m2 / nominal.motor.inertia_kg_m2;
    /// assert!((0.8..1.2).contains(&ratio) && ratio != 1.0);
    /// ```
    pub fn vary(&self, fraction: f64, seed: u64) -> Result<Self> {
        if !(fraction.is_finite() && (0.0..=MAX_VARIATION).contains(&fraction)) {
            return Err(Error::OutOfRange {
                name: "variation fraction".into(),
                value: fraction,
                expected: format!("a number from 0 to {MAX_VARIATION} (0.1 = up to ±10 %)"),
            });
        }
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(VARIATION_STREAM);
        let mut factor = || 1.0 + fraction * (2.0 * rng.random::<f64>() - 1.0);
        let mut rig = self.clone();
        rig.motor.inertia_kg_m2 *= factor();
        rig.motor.torque_constant_n_m_per_a *= factor();
        let f = &mut rig.friction;
        f.viscous_n_m_s_per_rad *= factor();
        let excess = self.friction.static_n_m - self.friction.coulomb_n_m;
        f.coulomb_n_m *= factor();
        f.static_n_m = f.coulomb_n_m + excess * factor();
        if fraction == 0.0 {
            // Coulomb + excess need not round back to the given static friction.
            f.static_n_m = self.friction.static_n_m;
        }
        rig.structural_mode.frequency_hz *= factor();
        rig.structural_mode.damping_ratio *= factor();
        rig.amplifier.gain_a_per_v *= factor();
        rig.validate()?;
        Ok(rig)
    }
}

fn invalid(name: &str, value: f64, expected: String) -> Error {
    Error::InvalidRigParameter {
        name: name.to_string(),
        value,
        expected,
    }
}

fn positive(name: &str, value: f64) -> Result<()> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(invalid(name, value, "a finite number above zero".into()))
    }
}

fn non_negative(name: &str, value: f64) -> Result<()> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(invalid(
            name,
            value,
            "a finite number, zero or above".into(),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_domain_md_and_valid() {
        let rig = RigParameters::default();
        rig.validate().unwrap();
        // Brush friction ≈ 0.15 V / 0.20 V of command (`docs/domain.md`): T / (Kt·Ka).
        let nm_per_v = rig.motor.torque_constant_n_m_per_a * rig.amplifier.gain_a_per_v;
        assert!((rig.friction.coulomb_n_m / nm_per_v - 0.1535).abs() < 1e-3);
        assert!((rig.friction.static_n_m / nm_per_v - 0.1974).abs() < 1e-3);
        assert_eq!(rig.substeps_per_sample(), 40);
        assert_eq!(rig.dac.lsb_v(), 10.0 / 4096.0);
    }

    #[test]
    fn an_empty_file_is_the_default_and_a_full_one_round_trips() {
        assert_eq!(
            RigParameters::from_toml_str("").unwrap(),
            RigParameters::default()
        );
        let mut rig = RigParameters::default();
        rig.amplifier.current_loop = CurrentLoop::FirstOrderLag;
        rig.encoder.reading = EncoderReading::Floor;
        rig.timing.computation_delay_samples = 1;
        assert_eq!(RigParameters::from_toml_str(&rig.to_toml()).unwrap(), rig);
        let varied = RigParameters::default().vary(0.3, 8).unwrap();
        assert_eq!(
            RigParameters::from_toml_str(&varied.to_toml()).unwrap(),
            varied
        );
    }

    /// The annotated file in the module doc is the default rig.
    #[test]
    fn the_module_doc_file_is_the_default() {
        let source = include_str!("rig.rs");
        let start = source.find("//! ```toml\n").unwrap() + "//! ```toml\n".len();
        let end = start + source[start..].find("//! ```\n").unwrap();
        let text: String = source[start..end]
            .lines()
            .map(|l| l.strip_prefix("//!").unwrap_or(l).trim_start())
            .map(|l| format!("{l}\n"))
            .collect();
        assert!(text.contains("inertia_kg_m2"));
        assert_eq!(
            RigParameters::from_toml_str(&text).unwrap(),
            RigParameters::default()
        );
    }

    #[test]
    fn bad_values_name_the_key() {
        let cases = [
            ("[motor]\ninertia_kg_m2 = -0.02\n", "motor.inertia_kg_m2"),
            ("[timing]\nsample_time_s = 0.0\n", "timing.sample_time_s"),
            ("[friction]\ncoulomb_n_m = nan\n", "friction.coulomb_n_m"),
            (
                "[amplifier]\ngain_a_per_v = inf\n",
                "amplifier.gain_a_per_v",
            ),
            ("[friction]\nstatic_n_m = 0.01\n", "friction.static_n_m"),
            ("[dac]\nbits = 0\n", "dac.bits"),
            (
                "[timing]\nintegration_step_s = 0.02\n",
                "timing.integration_step_s",
            ),
        ];
        for (text, key) in cases {
            let e = RigParameters::from_toml_str(text).unwrap_err();
            assert!(
                matches!(&e, Error::InvalidRigParameter { name, .. } if name == key),
                "{text}: {e}"
            );
        }
        for text in [
            "[motor]\ninertia = 0.02\n",
            "speed = 3\n",
            "[dac]\nmodel = \"perfect\"\n",
            "[motor\n",
        ] {
            let e = RigParameters::from_toml_str(text).unwrap_err();
            assert!(matches!(e, Error::MalformedFile { .. }), "{text}: {e}");
        }
        let e = RigParameters::from_toml_str("[motor]\ninertia = 0.02\n").unwrap_err();
        assert!(e.to_string().contains("inertia"), "{e}");
    }

    #[test]
    fn variation_is_seeded_bounded_and_keeps_static_above_coulomb() {
        let nominal = RigParameters::default();
        let a = nominal.vary(0.5, 3).unwrap();
        assert_eq!(a, nominal.vary(0.5, 3).unwrap());
        assert_ne!(a, nominal.vary(0.5, 4).unwrap());
        for seed in 0..200 {
            let r = nominal.vary(0.5, seed).unwrap();
            let ratio = r.motor.inertia_kg_m2 / nominal.motor.inertia_kg_m2;
            assert!((0.5..1.5).contains(&ratio));
            assert!(r.friction.static_n_m >= r.friction.coulomb_n_m);
            assert_eq!(r.timing, nominal.timing);
            assert_eq!(r.dac, nominal.dac);
        }
        assert!(nominal.vary(0.6, 1).is_err());
        assert!(nominal.vary(-0.1, 1).is_err());
        assert!(nominal.vary(f64::NAN, 1).is_err());
    }
}
