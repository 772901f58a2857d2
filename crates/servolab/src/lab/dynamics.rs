//! The virtual rig in time: D/A, zero-order hold, amplifier, motor with stick-slip friction,
//! the beam's structural mode and the encoder, integrated by fixed-step RK4.
//!
//! **Signal path of one sample** ([`Rig::advance`]): the command u(k) waits
//! `computation_delay_samples` samples, then the D/A converts it (12-bit offset-binary codes over
//! ±5 V by default, [`crate::lab::rig::DacModel`]) and holds it for one sample (ZOH); the
//! amplifier clips its input to ±5 V, multiplies by Ka and clips the current command to ±12 A; the
//! current follows the command at once or through 1/(τ s + 1) (solved exactly over the sample,
//! so a fast current loop makes nothing stiff).
//!
//! **Mechanics**, shaft angle θ (rad), velocity ω: J ω' = Kt i − B ω − friction.
//!
//! **Friction** is Karnopp-style stick-slip, written as a hybrid system with two modes, so it
//! sticks exactly and cannot chatter at zero velocity:
//! - *stuck*: ω = 0 and θ does not change while |Kt i| ≤ Ts (the friction torque balances the
//!   motor torque). When |Kt i| exceeds Ts the shaft breaks away in the direction of the torque
//!   (with a lagging current loop the breakaway instant is found exactly, the current being an
//!   exponential over the sample).
//! - *sliding* in direction d = ±1: J ω' = Kt i − B ω − d·Tc, a smooth ODE. When a step would
//!   carry ω through zero, the crossing instant is located (Illinois regula falsi on the RK4
//!   step length), ω is set to exactly 0 there, and the shaft sticks if |Kt i| ≤ Ts or slides
//!   the other way otherwise.
//!
//! A classic Karnopp band |ω| < Δ would leave a slow creep at the band's velocity and a
//! tuning constant Δ; the hybrid form has neither.
//!
//! **Structural mode**: as G2 of `docs/domain.md`, the mode acts on the *measured* angle:
//! ψ'' = ωr² (θ − ψ) − 2ζ ωr ψ', and the encoder reads ψ. (A physical two-inertia model would
//! also put the mode's zeros into the motor's torque balance; G2 is what the issue's linear
//! consistency check and the identification experiments are specified against, so it is
//! used as is.) With the mode off the encoder reads θ.
//!
//! **Encoder**: counts = round(ψ · N/(2π)) by default ([`crate::lab::rig::EncoderReading`]).
//!
//! **Integration**: classical RK4 with `ceil(T / integration_step_s)` equal steps per sample
//! (40 by default). The model is hand-written rather than built on an ODE crate because the
//! stick/slip events must be located inside the fixed steps and the per-sample cost must stay in
//! microseconds; the ODE right-hand side is four lines.
//!
//! **Linearization** ([`linear_model`]): with dry friction, quantization and limits off the rig
//! is linear, and from u (V) to y (counts)
//!
//! ```text
//! G(s) = (N/2π) · (Kt·Ka/J) / (s (s + B/J))  ·  ωr²/(s² + 2ζωr s + ωr²)  ·  1/(τ s + 1)
//! ```
//!
//! (the mode factor only with the mode on, the lag only with the lagging current loop), and the
//! sampled rig equals the ZOH model of G(s) times z^(−delay). With the defaults,
//! (N/2π)·Kt·Ka/J = 636.62 · 0.228 / 0.0225 = 6451 counts/(V s²) and B/J = 0.4 1/s: `docs/domain.md`'s
//! G1 = 6450/(s(s + 0.4)), rounded.
//!
//! ```
//! use servolab::lab::dynamics::simulate_open_loop;
//! use servolab::lab::rig::RigParameters;
//! let rig = RigParameters::default();
//! // From rest, 0.15 V is below the breakaway torque: the beam does not move at all.
//! let y = simulate_open_loop(&rig, &vec![0.15; 50]).unwrap();
//! assert!(y.iter().all(|&c| c == 0.0));
//! ```

use std::collections::VecDeque;

use serde::Serialize;

use crate::error::{Error, Result};
use crate::lab::rig::{
    AmplifierLimits, CurrentLoop, DacModel, DryFriction, EncoderReading, RigParameters,
    StructuralModeModel,
};
use crate::lti::discretize::{Discretization, discretize};
use crate::lti::{Continuous, Discrete, TransferFunction};
use crate::poly::Polynomial;

/// Direction of sliding.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Direction {
    /// ω > 0.
    Forward,
    /// ω < 0.
    Backward,
}

impl Direction {
    fn sign(self) -> f64 {
        match self {
            Direction::Forward => 1.0,
            Direction::Backward => -1.0,
        }
    }

    fn of(x: f64) -> Self {
        if x >= 0.0 {
            Direction::Forward
        } else {
            Direction::Backward
        }
    }
}

/// The friction mode of the shaft.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case", tag = "mode", content = "direction")]
pub enum Motion {
    /// Held by static friction: ω = 0 exactly.
    Stuck,
    /// Sliding against Coulomb friction.
    Sliding(Direction),
    /// No dry friction in the model: the shaft moves freely.
    Free,
}

/// A snapshot of the rig's physical state.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RigState {
    /// Time since the start, seconds.
    pub time_s: f64,
    /// Shaft angle θ, rad.
    pub shaft_angle_rad: f64,
    /// Shaft velocity ω, rad/s.
    pub shaft_velocity_rad_s: f64,
    /// The angle the encoder sees (ψ with the mode, θ without), rad.
    pub measured_angle_rad: f64,
    /// Motor current, A.
    pub current_a: f64,
    /// Stuck, sliding or free.
    pub motion: Motion,
}

/// The current over one sample, as a function of the time s since the sample start.
#[derive(Debug, Clone, Copy)]
enum CurrentProfile {
    Constant(f64),
    Lag { target: f64, start: f64, tau: f64 },
}

impl CurrentProfile {
    #[inline(always)]
    fn at(self, s: f64) -> f64 {
        match self {
            CurrentProfile::Constant(i) => i,
            CurrentProfile::Lag { target, start, tau } => {
                target + (start - target) * (-s / tau).exp()
            }
        }
    }
}

/// Coefficients of the ODE, precomputed from the parameters.
#[derive(Debug, Clone, Copy)]
struct Coefficients {
    inv_inertia: f64,
    torque_constant: f64,
    viscous: f64,
    coulomb: f64,
    static_friction: f64,
    mode_on: bool,
    mode_stiffness: f64, // ωr²
    mode_damping: f64,   // 2ζωr
}

/// State vector: θ, ω, ψ, ψ'.
type State = [f64; 4];

/// The rig, sample by sample: read [`Rig::encoder_counts`] at kT, then [`Rig::advance`] with
/// the command u(k).
#[derive(Debug, Clone)]
pub struct Rig {
    parameters: RigParameters,
    c: Coefficients,
    x: State,
    motion: Motion,
    current_a: f64,
    pending_v: VecDeque<f64>,
    samples: u64,
    substeps: usize,
    counts_per_rad: f64,
}

/// The most stick/slip events handled in one integration step (a safeguard; physically there
/// are at most two: a stop and a reversal or breakaway).
const MAX_EVENTS_PER_STEP: usize = 8;

impl Rig {
    /// A rig at rest (θ = ψ = 0, stuck if it has dry friction) with validated `parameters`.
    pub fn new(parameters: &RigParameters) -> Result<Self> {
        parameters.validate()?;
        let p = parameters;
        let wr = p.mode_rad_s();
        let c = Coefficients {
            inv_inertia: 1.0 / p.motor.inertia_kg_m2,
            torque_constant: p.motor.torque_constant_n_m_per_a,
            viscous: p.friction.viscous_n_m_s_per_rad,
            coulomb: p.friction.coulomb_n_m,
            static_friction: p.friction.static_n_m,
            mode_on: p.structural_mode.model == StructuralModeModel::OnMeasuredAngle,
            mode_stiffness: wr * wr,
            mode_damping: 2.0 * p.structural_mode.damping_ratio * wr,
        };
        let delay = p.timing.computation_delay_samples as usize;
        Ok(Rig {
            parameters: p.clone(),
            c,
            x: [0.0; 4],
            motion: match p.friction.dry {
                DryFriction::StickSlip => Motion::Stuck,
                DryFriction::None => Motion::Free,
            },
            current_a: 0.0,
            pending_v: std::iter::repeat_n(0.0, delay).collect(),
            samples: 0,
            substeps: p.substeps_per_sample(),
            counts_per_rad: p.encoder.counts_per_rad(),
        })
    }

    /// The parameters this rig runs with.
    pub fn parameters(&self) -> &RigParameters {
        &self.parameters
    }

    /// The encoder reading now, counts (a whole number unless the reading is `continuous`).
    pub fn encoder_counts(&self) -> f64 {
        let c = self.measured_angle_counts();
        match self.parameters.encoder.reading {
            EncoderReading::Round => c.round(),
            EncoderReading::Floor => c.floor(),
            EncoderReading::Continuous => c,
        }
    }

    /// The measured angle before the encoder's quantization, counts.
    pub fn measured_angle_counts(&self) -> f64 {
        self.measured_angle_rad() * self.counts_per_rad
    }

    fn measured_angle_rad(&self) -> f64 {
        if self.c.mode_on { self.x[2] } else { self.x[0] }
    }

    /// The physical state now.
    pub fn state(&self) -> RigState {
        RigState {
            time_s: self.samples as f64 * self.parameters.timing.sample_time_s,
            shaft_angle_rad: self.x[0],
            shaft_velocity_rad_s: self.x[1],
            measured_angle_rad: self.measured_angle_rad(),
            current_a: self.current_a,
            motion: self.motion,
        }
    }

    /// The voltage the D/A converter puts out for `command_v`.
    pub fn dac_output_v(&self, command_v: f64) -> f64 {
        let dac = &self.parameters.dac;
        match dac.model {
            DacModel::Ideal => command_v,
            DacModel::Quantized => {
                let lsb = dac.lsb_v();
                let top = f64::from((1u32 << dac.bits) - 1);
                let code = ((command_v + dac.range_v) / lsb).round().clamp(0.0, top);
                -dac.range_v + code * lsb
            }
        }
    }

    /// The current the amplifier commands for the D/A output `dac_v`, amperes.
    fn current_command_a(&self, dac_v: f64) -> f64 {
        let a = &self.parameters.amplifier;
        match a.limits {
            AmplifierLimits::Removed => a.gain_a_per_v * dac_v,
            AmplifierLimits::Enforced => {
                let v = dac_v.clamp(-a.input_limit_v, a.input_limit_v);
                (a.gain_a_per_v * v).clamp(-a.current_limit_a, a.current_limit_a)
            }
        }
    }

    /// Applies the command `command_v` computed at this sample (after the computation delay,
    /// through D/A, hold and amplifier) and advances the rig by one sample period.
    pub fn advance(&mut self, command_v: f64) -> Result<()> {
        Error::check_finite("rig command", &[command_v])?;
        let applied_v = if self.pending_v.is_empty() {
            command_v
        } else {
            self.pending_v.push_back(command_v);
            self.pending_v.pop_front().unwrap_or(0.0)
        };
        let target = self.current_command_a(self.dac_output_v(applied_v));
        let amplifier = &self.parameters.amplifier;
        let profile = match amplifier.current_loop {
            CurrentLoop::Ideal => CurrentProfile::Constant(target),
            CurrentLoop::FirstOrderLag => CurrentProfile::Lag {
                target,
                start: self.current_a,
                tau: amplifier.current_loop_time_constant_s,
            },
        };
        let t = self.parameters.timing.sample_time_s;
        let n = self.substeps;
        let h = t / n as f64;
        for j in 0..n {
            let end = if j + 1 == n { t } else { (j + 1) as f64 * h };
            self.integrate(j as f64 * h, end, profile);
        }
        self.current_a = profile.at(t);
        self.samples += 1;
        if self.x.iter().all(|v| v.is_finite()) {
            Ok(())
        } else {
            Err(Error::Numerical {
                operation: "rig integration".into(),
                reason: format!(
                    "the state became non-finite at sample {}; check the rig parameters",
                    self.samples
                ),
            })
        }
    }

    /// Integrates from `a` to `b` (seconds since the sample start), handling stick/slip events.
    fn integrate(&mut self, mut a: f64, b: f64, profile: CurrentProfile) {
        for _ in 0..MAX_EVENTS_PER_STEP {
            match self.motion {
                Motion::Free => {
                    self.x = self.rk4(&self.x, a, b - a, profile, Motion::Free);
                    return;
                }
                Motion::Stuck => {
                    let torque = self.torque(profile, a);
                    if torque.abs() > self.c.static_friction {
                        self.motion = Motion::Sliding(Direction::of(torque));
                        continue;
                    }
                    let torque_end = self.torque(profile, b);
                    if torque_end.abs() > self.c.static_friction {
                        let at = self.breakaway_time(profile, a, b, torque_end);
                        self.x = self.rk4(&self.x, a, at - a, profile, Motion::Stuck);
                        self.motion = Motion::Sliding(Direction::of(torque_end));
                        a = at;
                        continue;
                    }
                    self.x = self.rk4(&self.x, a, b - a, profile, Motion::Stuck);
                    return;
                }
                Motion::Sliding(direction) => {
                    let d = direction.sign();
                    let moving = |rig: &Self, s: f64| {
                        d * rig.rk4(&rig.x, a, s - a, profile, Motion::Sliding(direction))[1]
                    };
                    let next = self.rk4(&self.x, a, b - a, profile, self.motion);
                    if d * next[1] > 0.0 {
                        self.x = next;
                        return;
                    }
                    // ω reaches zero in (a, b]: find the instant, stop there, then decide.
                    // Right after a breakaway or reversal ω(a) = 0, but the torque drives ω
                    // away from zero first, so g > 0 just after a and the bracket holds.
                    let start = (d * self.x[1]).max(0.0);
                    let at = find_crossing(a, b, start, d * next[1], |s| moving(self, s));
                    if at > a {
                        self.x = self.rk4(&self.x, a, at - a, profile, self.motion);
                    }
                    self.x[1] = 0.0;
                    let torque = self.torque(profile, at);
                    self.motion = if torque.abs() > self.c.static_friction {
                        Motion::Sliding(Direction::of(torque))
                    } else {
                        Motion::Stuck
                    };
                    a = at;
                    if a >= b {
                        return;
                    }
                }
            }
        }
        // Safeguard only (see MAX_EVENTS_PER_STEP): finish the step in the current mode.
        self.x = self.rk4(&self.x, a, b - a, profile, self.motion);
    }

    #[inline(always)]
    fn torque(&self, profile: CurrentProfile, s: f64) -> f64 {
        self.c.torque_constant * profile.at(s)
    }

    /// The instant in (a, b] at which |Kt i| reaches Ts, for an exponential current whose
    /// torque is within ±Ts at `a` and beyond it (`torque_end`) at `b`.
    fn breakaway_time(&self, profile: CurrentProfile, a: f64, b: f64, torque_end: f64) -> f64 {
        match profile {
            CurrentProfile::Constant(_) => a,
            CurrentProfile::Lag { target, start, tau } => {
                let level = torque_end.signum() * self.c.static_friction / self.c.torque_constant;
                let ratio = (level - target) / (start - target);
                (-tau * ratio.ln()).clamp(a, b)
            }
        }
    }

    /// One classical RK4 step of length `h` from `x` at time `s` (since the sample start).
    #[inline(always)]
    fn rk4(&self, x: &State, s: f64, h: f64, profile: CurrentProfile, motion: Motion) -> State {
        let (t0, t1, t2) = (
            self.torque(profile, s),
            self.torque(profile, s + 0.5 * h),
            self.torque(profile, s + h),
        );
        let k1 = self.derivative(x, t0, motion);
        let k2 = self.derivative(&axpy(x, 0.5 * h, &k1), t1, motion);
        let k3 = self.derivative(&axpy(x, 0.5 * h, &k2), t1, motion);
        let k4 = self.derivative(&axpy(x, h, &k3), t2, motion);
        let mut out = *x;
        for i in 0..4 {
            out[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        out
    }

    /// The ODE right-hand side in one friction mode.
    #[inline(always)]
    fn derivative(&self, x: &State, torque: f64, motion: Motion) -> State {
        let c = &self.c;
        let (angle_rate, acceleration) = match motion {
            Motion::Stuck => (0.0, 0.0),
            Motion::Free => (x[1], (torque - c.viscous * x[1]) * c.inv_inertia),
            Motion::Sliding(d) => (
                x[1],
                (torque - c.viscous * x[1] - d.sign() * c.coulomb) * c.inv_inertia,
            ),
        };
        let (mode_rate, mode_acceleration) = if c.mode_on {
            (
                x[3],
                c.mode_stiffness * (x[0] - x[2]) - c.mode_damping * x[3],
            )
        } else {
            (0.0, 0.0)
        };
        [angle_rate, acceleration, mode_rate, mode_acceleration]
    }
}

#[inline(always)]
fn axpy(x: &State, a: f64, y: &State) -> State {
    [
        x[0] + a * y[0],
        x[1] + a * y[1],
        x[2] + a * y[2],
        x[3] + a * y[3],
    ]
}

/// The first s in (a, b] with g(s) ≤ 0, given g(a) = `ga` ≥ 0 (g > 0 just after a) and
/// g(b) = `gb` ≤ 0: the Illinois variant of regula falsi (bisection when the secant leaves the
/// bracket), stopped when the bracket is below 10⁻¹² of the step.
fn find_crossing(a: f64, b: f64, ga: f64, gb: f64, g: impl Fn(f64) -> f64) -> f64 {
    let (mut lo, mut glo, mut hi, mut ghi) = (a, ga, b, gb);
    let tolerance = 1e-12 * (b - a);
    let mut last_side = 0i8;
    for _ in 0..100 {
        if hi - lo <= tolerance || ghi == 0.0 {
            break;
        }
        let m = (lo * ghi - hi * glo) / (ghi - glo);
        let m = if m > lo && m < hi { m } else { 0.5 * (lo + hi) };
        let gm = g(m);
        if gm > 0.0 {
            (lo, glo) = (m, gm);
            if last_side == 1 {
                ghi *= 0.5;
            }
            last_side = 1;
        } else {
            (hi, ghi) = (m, gm);
            if last_side == -1 {
                glo *= 0.5;
            }
            last_side = -1;
        }
    }
    hi
}

/// The rig's response from rest to `input_v` (volts): y(k) is the encoder reading at kT, before
/// u(k) is applied, so y(0) = 0.
pub fn simulate_open_loop(parameters: &RigParameters, input_v: &[f64]) -> Result<Vec<f64>> {
    let mut rig = Rig::new(parameters)?;
    let mut output = Vec::with_capacity(input_v.len());
    for &u in input_v {
        output.push(rig.encoder_counts());
        rig.advance(u)?;
    }
    Ok(output)
}

/// The rig's linear part G(s), counts/V (module doc): what the rig is with dry friction,
/// quantization and limits off, apart from the computation delay.
///
/// ```
/// use servolab::lab::dynamics::linear_model;
/// use servolab::lab::rig::{RigParameters, StructuralModeModel};
/// let mut rig = RigParameters::default();
/// rig.structural_mode.model = StructuralModeModel::None;
/// let g1 = linear_model(&rig).unwrap(); // ≈ 6450/(s(s + 0.4)), `docs/domain.md`'s G1
/// assert!((g1.numerator().descending()[0] - 6450.0).abs() < 2.0);
/// ```
pub fn linear_model(parameters: &RigParameters) -> Result<TransferFunction<Continuous>> {
    parameters.validate()?;
    let p = parameters;
    let gain =
        p.encoder.counts_per_rad() * p.motor.torque_constant_n_m_per_a * p.amplifier.gain_a_per_v
            / p.motor.inertia_kg_m2;
    let viscous_pole = p.friction.viscous_n_m_s_per_rad / p.motor.inertia_kg_m2;
    let mut num = Polynomial::constant(gain);
    let mut den = Polynomial::from_descending(&[1.0, viscous_pole, 0.0]);
    if p.structural_mode.model == StructuralModeModel::OnMeasuredAngle {
        let wr = p.mode_rad_s();
        let zeta = p.structural_mode.damping_ratio;
        num = num.scale(wr * wr);
        den = &den * &Polynomial::from_descending(&[1.0, 2.0 * zeta * wr, wr * wr]);
    }
    if p.amplifier.current_loop == CurrentLoop::FirstOrderLag {
        let tau = p.amplifier.current_loop_time_constant_s;
        den = &den * &Polynomial::from_descending(&[tau, 1.0]);
    }
    TransferFunction::new(num, den, Continuous)
}

/// The ZOH model of [`linear_model`] at the rig's sample period, times z^(−delay): the sampled
/// linearized rig, exactly.
pub fn linear_model_zoh(parameters: &RigParameters) -> Result<TransferFunction<Discrete>> {
    let t = parameters.timing.sample_time_s;
    let g = discretize(&linear_model(parameters)?, t, Discretization::ZeroOrderHold)?;
    let delay = parameters.timing.computation_delay_samples as usize;
    if delay == 0 {
        return Ok(g);
    }
    let mut shift = vec![0.0; delay + 1];
    shift[0] = 1.0;
    g.series(&TransferFunction::discrete(&[1.0], &shift, t)?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dac_codes_are_offset_binary_and_clamped() {
        let rig = Rig::new(&RigParameters::default()).unwrap();
        let lsb = 10.0 / 4096.0;
        assert_eq!(rig.dac_output_v(0.0), 0.0);
        assert_eq!(rig.dac_output_v(1.25), 1.25); // code 2560
        assert_eq!(rig.dac_output_v(0.4 * lsb), 0.0);
        assert_eq!(rig.dac_output_v(0.6 * lsb), lsb);
        assert_eq!(rig.dac_output_v(9.0), 5.0 - lsb);
        assert_eq!(rig.dac_output_v(-9.0), -5.0);
    }

    #[test]
    fn amplifier_clips_input_then_current() {
        let rig = Rig::new(&RigParameters::default()).unwrap();
        assert_eq!(rig.current_command_a(2.0), 5.0);
        assert_eq!(rig.current_command_a(4.9), 12.0); // 12.25 A clipped
        assert_eq!(rig.current_command_a(-7.0), -12.0);
        let free = Rig::new(&RigParameters::default().linearized()).unwrap();
        assert_eq!(free.current_command_a(7.0), 17.5);
    }

    #[test]
    fn crossing_finder_brackets_the_root() {
        let root = find_crossing(0.0, 1.0, 0.3, -0.7, |s| 0.3 - s);
        assert!((root - 0.3).abs() < 1e-12 && 0.3 - root <= 0.0);
        let root = find_crossing(0.0, 2.0, 1.0, -3.0, |s| 1.0 - s * s);
        assert!((root - 1.0).abs() < 1e-11);
        // g(a) = 0 with g > 0 just after a (a stop right after a breakaway): the later root.
        let root = find_crossing(0.0, 1.0, 0.0, -0.24, |s| s * (0.6 - s));
        assert!((root - 0.6).abs() < 1e-11, "{root}");
    }

    /// With a lagging current loop the breakaway instant solves Kt·i(s) = Ts exactly.
    #[test]
    fn breakaway_instant_with_current_lag_is_exact() {
        let mut p = RigParameters::default();
        p.amplifier.current_loop = CurrentLoop::FirstOrderLag;
        p.amplifier.current_loop_time_constant_s = 0.01;
        let rig = Rig::new(&p).unwrap();
        let profile = CurrentProfile::Lag {
            target: 1.0,
            start: 0.0,
            tau: 0.01,
        };
        let torque_end = rig.torque(profile, 0.04);
        let s = rig.breakaway_time(profile, 0.0, 0.04, torque_end);
        // i(s) = 1 − e^(−s/τ) = Ts/Kt  ⇒  s = −τ ln(1 − Ts/Kt).
        let expected = -0.01 * (1.0 - 0.045 / 0.0912f64).ln();
        assert!((s - expected).abs() < 1e-15, "{s} vs {expected}");
    }
}
