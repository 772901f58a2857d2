//! The six controller forms of `docs/domain.md`, their D(z), PID gains and difference equations.
//!
//! | form | D(z) | parameters |
//! | --- | --- | --- |
//! | P | K | K |
//! | PI | K (z + b)/(z − 1) | b, K |
//! | lead | K (z + b)/(z + a) | a, b, K |
//! | PD | K (z + b)/z | b, K |
//! | PID | K (z² + b1 z + b2)/(z (z − 1)) | b1, b2, K |
//! | PIDlead | K (z² + b1 z + b2)/((z − 1)(z + a)) | a, b1, b2, K |
//!
//! Signs follow the brief's Simulink diagram: a lead with its zero at z = 0.92 and pole at 0.6
//! has b = −0.92 and a = −0.6. Parameter names are `a`, `b`, `b1`, `b2` and `K` (`k` is accepted
//! for `K`).
//!
//! **Parallel (Kp, Ki, Kd) reading**, for the forms with an integrator or a derivative, with the
//! *backward-Euler* discretization s ≈ (z − 1)/(T z):
//! D(z) = Kp + Ki·T z/(z − 1) + Kd·(z − 1)/(T z). Matching coefficients gives, for PID,
//! Kp = −K(b1 + 2 b2), Ki = K(1 + b1 + b2)/T, Kd = K b2 T. PIDlead reads the derivative as
//! filtered, Kd s/(τ s + 1) under the same substitution, whose pole is z = τ/(τ + T) = −a, so
//! τ = −aT/(1 + a) (a physical filter needs −1 < a ≤ 0); then Ki T = K(1 + b1 + b2)/(1 + a),
//! Kd/(τ + T) = K(a² − a b1 + b2)/(1 + a)², Kp = K − Ki T − Kd/(τ + T). PI and PD are the
//! special cases without the derivative or the integral.
//!
//! **Difference equation**: D(z) is written in z⁻¹ as
//! v(k) = Σᵢ bᵢ e(k − i) − Σᵢ aᵢ v(k − i) ([`DifferenceEquation`]); D may be biproper, so v(k)
//! depends on e(k).
//!
//! ```
//! use servolab::controller::{Controller, ControllerKind};
//! let lead = Controller::from_parameters(ControllerKind::Lead, &[("a", -0.6), ("b", -0.92), ("K", 0.004)]).unwrap();
//! let d = lead.transfer_function(0.04).unwrap();
//! assert_eq!(d.denominator().descending(), vec![1.0, -0.6]);
//! ```

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::lti::{Discrete, TransferFunction};
use crate::poly::Polynomial;
use crate::simulate::Lane;

/// The controller forms.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ControllerKind {
    /// Proportional (a counter-example: no phase lead).
    P,
    /// Proportional-integral (a counter-example).
    Pi,
    /// Lead compensator.
    Lead,
    /// Proportional-derivative.
    Pd,
    /// Proportional-integral-derivative.
    Pid,
    /// PID with a lead (filtered derivative) pole.
    #[serde(rename = "pidlead")]
    PidLead,
}

impl ControllerKind {
    /// All forms, in the order of `docs/domain.md`'s table.
    pub const ALL: [ControllerKind; 6] = [
        ControllerKind::P,
        ControllerKind::Pi,
        ControllerKind::Lead,
        ControllerKind::Pd,
        ControllerKind::Pid,
        ControllerKind::PidLead,
    ];

    /// The lower-case name used on the command line and in file names (`lead`, `pidlead`, …).
    pub fn name(self) -> &'static str {
        match self {
            ControllerKind::P => "p",
            ControllerKind::Pi => "pi",
            ControllerKind::Lead => "lead",
            ControllerKind::Pd => "pd",
            ControllerKind::Pid => "pid",
            ControllerKind::PidLead => "pidlead",
        }
    }

    /// The parameter names, in the order of `docs/domain.md`'s table.
    pub fn parameter_names(self) -> &'static [&'static str] {
        match self {
            ControllerKind::P => &["K"],
            ControllerKind::Pi => &["b", "K"],
            ControllerKind::Lead => &["a", "b", "K"],
            ControllerKind::Pd => &["b", "K"],
            ControllerKind::Pid => &["b1", "b2", "K"],
            ControllerKind::PidLead => &["a", "b1", "b2", "K"],
        }
    }

    /// D(z) written out with its parameters, e.g. `K (z + b)/(z + a)`.
    pub fn formula(self) -> &'static str {
        match self {
            ControllerKind::P => "K",
            ControllerKind::Pi => "K (z + b)/(z - 1)",
            ControllerKind::Lead => "K (z + b)/(z + a)",
            ControllerKind::Pd => "K (z + b)/z",
            ControllerKind::Pid => "K (z^2 + b1 z + b2)/(z (z - 1))",
            ControllerKind::PidLead => "K (z^2 + b1 z + b2)/((z - 1)(z + a))",
        }
    }
}

impl fmt::Display for ControllerKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for ControllerKind {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        let lower = s.trim().to_ascii_lowercase();
        ControllerKind::ALL
            .into_iter()
            .find(|k| k.name() == lower || (lower == "pid-lead" && *k == ControllerKind::PidLead))
            .ok_or(Error::UnknownControllerKind {
                name: s.to_string(),
            })
    }
}

/// A controller of one of the six forms with its parameter values.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase", deny_unknown_fields)]
pub enum Controller {
    /// D(z) = K.
    P {
        /// Gain, V/count.
        #[serde(rename = "K")]
        k: f64,
    },
    /// D(z) = K (z + b)/(z − 1).
    Pi {
        /// Zero at z = −b.
        b: f64,
        /// Gain.
        #[serde(rename = "K")]
        k: f64,
    },
    /// D(z) = K (z + b)/(z + a).
    Lead {
        /// Pole at z = −a.
        a: f64,
        /// Zero at z = −b.
        b: f64,
        /// Gain.
        #[serde(rename = "K")]
        k: f64,
    },
    /// D(z) = K (z + b)/z.
    Pd {
        /// Zero at z = −b.
        b: f64,
        /// Gain.
        #[serde(rename = "K")]
        k: f64,
    },
    /// D(z) = K (z² + b1 z + b2)/(z (z − 1)).
    Pid {
        /// Numerator coefficient of z.
        b1: f64,
        /// Numerator constant.
        b2: f64,
        /// Gain.
        #[serde(rename = "K")]
        k: f64,
    },
    /// D(z) = K (z² + b1 z + b2)/((z − 1)(z + a)).
    #[serde(rename = "pidlead")]
    PidLead {
        /// Lead pole at z = −a.
        a: f64,
        /// Numerator coefficient of z.
        b1: f64,
        /// Numerator constant.
        b2: f64,
        /// Gain.
        #[serde(rename = "K")]
        k: f64,
    },
}

/// A controller as a difference equation: v(k) = Σᵢ bᵢ e(k − i) − Σᵢ aᵢ v(k − i).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DifferenceEquation {
    /// Coefficients of e(k), e(k − 1), …
    pub b: Vec<f64>,
    /// Coefficients of v(k − 1), v(k − 2), … (the monic denominator without its leading 1).
    pub a: Vec<f64>,
}

/// Parallel PID gains under the backward-Euler reading of the module doc.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ParallelGains {
    /// Proportional gain, V/count.
    pub kp: f64,
    /// Integral gain, V/(count·s).
    pub ki_per_s: f64,
    /// Derivative gain, V·s/count.
    pub kd_s: f64,
    /// Derivative filter time constant τ (PIDlead), seconds; `None` when there is no filter or
    /// the pole is not that of a physical filter (a outside (−1, 0]).
    pub derivative_filter_s: Option<f64>,
}

impl Controller {
    /// Builds a controller of `kind` from named parameters; unknown, missing, repeated or
    /// non-finite parameters are errors.
    pub fn from_parameters<S: AsRef<str>>(
        kind: ControllerKind,
        params: &[(S, f64)],
    ) -> Result<Self> {
        let names = kind.parameter_names();
        let expected = names.join(", ");
        let mut values: Vec<Option<f64>> = vec![None; names.len()];
        for (name, value) in params {
            let name = name.as_ref().trim();
            let canonical = if name == "k" { "K" } else { name };
            let Some(i) = names.iter().position(|n| *n == canonical) else {
                return Err(Error::UnknownParameter {
                    kind: kind.name().into(),
                    name: name.into(),
                    expected,
                });
            };
            if values[i].is_some() {
                return Err(Error::DuplicateParameter {
                    name: canonical.into(),
                });
            }
            Error::check_finite(&format!("controller parameter {canonical}"), &[*value])?;
            values[i] = Some(*value);
        }
        let mut got = Vec::with_capacity(names.len());
        for (i, v) in values.iter().enumerate() {
            got.push(v.ok_or_else(|| Error::MissingParameter {
                kind: kind.name().into(),
                name: names[i].into(),
                expected: expected.clone(),
            })?);
        }
        Ok(match kind {
            ControllerKind::P => Controller::P { k: got[0] },
            ControllerKind::Pi => Controller::Pi {
                b: got[0],
                k: got[1],
            },
            ControllerKind::Lead => Controller::Lead {
                a: got[0],
                b: got[1],
                k: got[2],
            },
            ControllerKind::Pd => Controller::Pd {
                b: got[0],
                k: got[1],
            },
            ControllerKind::Pid => Controller::Pid {
                b1: got[0],
                b2: got[1],
                k: got[2],
            },
            ControllerKind::PidLead => Controller::PidLead {
                a: got[0],
                b1: got[1],
                b2: got[2],
                k: got[3],
            },
        })
    }

    /// The form.
    pub fn kind(&self) -> ControllerKind {
        match self {
            Controller::P { .. } => ControllerKind::P,
            Controller::Pi { .. } => ControllerKind::Pi,
            Controller::Lead { .. } => ControllerKind::Lead,
            Controller::Pd { .. } => ControllerKind::Pd,
            Controller::Pid { .. } => ControllerKind::Pid,
            Controller::PidLead { .. } => ControllerKind::PidLead,
        }
    }

    /// The parameters as (name, value), in the order of [`ControllerKind::parameter_names`].
    pub fn parameters(&self) -> Vec<(&'static str, f64)> {
        let values: Vec<f64> = match *self {
            Controller::P { k } => vec![k],
            Controller::Pi { b, k } | Controller::Pd { b, k } => vec![b, k],
            Controller::Lead { a, b, k } => vec![a, b, k],
            Controller::Pid { b1, b2, k } => vec![b1, b2, k],
            Controller::PidLead { a, b1, b2, k } => vec![a, b1, b2, k],
        };
        self.kind()
            .parameter_names()
            .iter()
            .copied()
            .zip(values)
            .collect()
    }

    /// The gain K.
    pub fn gain(&self) -> f64 {
        match *self {
            Controller::P { k }
            | Controller::Pi { k, .. }
            | Controller::Lead { k, .. }
            | Controller::Pd { k, .. }
            | Controller::Pid { k, .. }
            | Controller::PidLead { k, .. } => k,
        }
    }

    /// The same controller with gain `k`.
    pub fn with_gain(&self, k: f64) -> Self {
        let mut c = *self;
        match &mut c {
            Controller::P { k: g }
            | Controller::Pi { k: g, .. }
            | Controller::Lead { k: g, .. }
            | Controller::Pd { k: g, .. }
            | Controller::Pid { k: g, .. }
            | Controller::PidLead { k: g, .. } => *g = k,
        }
        c
    }

    /// The same D(z) written as a controller of the richer form `kind`, when `kind` contains
    /// this one; `None` otherwise (and for `kind` equal to the own form, the controller itself).
    ///
    /// Exact embeddings set the extra pole to z = 0 (a PD is a lead with a = 0; a PI is a PID
    /// with b2 = 0; a PID is a PIDlead with a = 0). A form without the integrator goes into one
    /// with it by putting a zero at z = 1 − `integrator_offset` next to the pole at z = 1: the
    /// result differs from D(z) by the factor (z − 1 + δ)/(z − 1), which is 1 away from ω = 0 to
    /// within δ/|e^{jωT} − 1| and, in a loop around an integrating plant, adds a closed-loop pole
    /// near z = 1 − δ. The tuner uses these as warm starts, so that a form's optimum is no worse
    /// than that of a form it contains (up to δ and the tuner's gain back-off). δ must lie in (0, 1) (`None`
    /// otherwise: δ = 0 would leave an uncontrollable pole at z = 1).
    pub fn embed_in(&self, kind: ControllerKind, integrator_offset: f64) -> Option<Controller> {
        use ControllerKind as K;
        if !(integrator_offset > 0.0 && integrator_offset < 1.0) {
            return None;
        }
        // The integrator-cancelling zero: z + c with c = −(1 − δ).
        let c = -(1.0 - integrator_offset);
        let k = self.gain();
        // D(z) as K (z + n1) z/(z (z + a)), or K (z + n1) z/(z (z − 1)) when `integrating`.
        let (n1, a, integrating) = match *self {
            Controller::P { .. } => (0.0, 0.0, false),
            Controller::Pd { b, .. } => (b, 0.0, false),
            Controller::Lead { a, b, .. } => (b, a, false),
            Controller::Pi { b, .. } => (b, 0.0, true),
            Controller::Pid { b1, b2, .. } => {
                return match kind {
                    K::Pid => Some(*self),
                    K::PidLead => Some(Controller::PidLead { a: 0.0, b1, b2, k }),
                    _ => None,
                };
            }
            Controller::PidLead { .. } => return (kind == K::PidLead).then_some(*self),
        };
        if kind == self.kind() {
            return Some(*self);
        }
        match (kind, integrating) {
            (K::Pd, false) if a == 0.0 => Some(Controller::Pd { b: n1, k }),
            (K::Lead, false) => Some(Controller::Lead { a, b: n1, k }),
            (K::Pi, false) if a == 0.0 && n1 == 0.0 => Some(Controller::Pi { b: c, k }),
            // K (z + n1) z/(z (z − 1)) for a PI; K (z + n1)(z + c)/(z (z − 1)) otherwise.
            (K::Pid, true) => Some(Controller::Pid { b1: n1, b2: 0.0, k }),
            (K::Pid, false) if a == 0.0 => Some(Controller::Pid {
                b1: n1 + c,
                b2: n1 * c,
                k,
            }),
            (K::PidLead, true) => Some(Controller::PidLead {
                a: 0.0,
                b1: n1,
                b2: 0.0,
                k,
            }),
            (K::PidLead, false) => Some(Controller::PidLead {
                a,
                b1: n1 + c,
                b2: n1 * c,
                k,
            }),
            _ => None,
        }
    }

    /// The parameter values, in the order of [`ControllerKind::parameter_names`].
    fn values(&self) -> ([f64; 4], usize) {
        match *self {
            Controller::P { k } => ([k, 0.0, 0.0, 0.0], 1),
            Controller::Pi { b, k } | Controller::Pd { b, k } => ([b, k, 0.0, 0.0], 2),
            Controller::Lead { a, b, k } => ([a, b, k, 0.0], 3),
            Controller::Pid { b1, b2, k } => ([b1, b2, k, 0.0], 3),
            Controller::PidLead { a, b1, b2, k } => ([a, b1, b2, k], 4),
        }
    }

    /// F = [1, f₁, …] and C = [c₀, c₁, …] of the difference equation and their length, in
    /// place (no allocation: the single run prepares itself from these).
    pub(crate) fn lag_form(&self) -> ([f64; 3], [f64; 3], usize) {
        let (values, n) = self.values();
        lag_coefficients(self.kind(), &values[..n])
    }

    /// D(z) at sample time `sample_time_s`: the coefficients of the difference equation read
    /// in descending powers of z (every form is biproper, so C and F have one length).
    ///
    /// # Errors
    /// An invalid sample time ([`Error::InvalidSampleTime`]) or non-finite parameters.
    pub fn transfer_function(&self, sample_time_s: f64) -> Result<TransferFunction<Discrete>> {
        let (f, c, len) = self.lag_form();
        TransferFunction::new(
            Polynomial::from_descending(&c[..len]),
            Polynomial::from_descending(&f[..len]),
            Discrete::new(sample_time_s)?,
        )
    }

    /// D(z)/K: the loop shape whose gain the root locus varies.
    pub fn unit_gain_transfer_function(
        &self,
        sample_time_s: f64,
    ) -> Result<TransferFunction<Discrete>> {
        self.with_gain(1.0).transfer_function(sample_time_s)
    }

    /// The difference equation v(k) = Σ bᵢ e(k − i) − Σ aᵢ v(k − i).
    pub fn difference_equation(&self) -> DifferenceEquation {
        let (f, c, len) = self.lag_form();
        DifferenceEquation {
            b: c[..len].to_vec(),
            a: f[1..len].to_vec(),
        }
    }

    /// Kp, Ki, Kd under the backward-Euler reading (module doc); `None` for the lead, which has
    /// neither an integrator nor a derivative.
    pub fn parallel_gains(&self, sample_time_s: f64) -> Result<Option<ParallelGains>> {
        let t = Discrete::new(sample_time_s)?.sample_time_s();
        let gains = |kp, ki_per_s, kd_s, derivative_filter_s| {
            Some(ParallelGains {
                kp,
                ki_per_s,
                kd_s,
                derivative_filter_s,
            })
        };
        Ok(match *self {
            Controller::P { k } => gains(k, 0.0, 0.0, None),
            Controller::Pi { b, k } => gains(-k * b, k * (1.0 + b) / t, 0.0, None),
            Controller::Pd { b, k } => gains(k * (1.0 + b), 0.0, -k * b * t, None),
            Controller::Pid { b1, b2, k } => gains(
                -k * (b1 + 2.0 * b2),
                k * (1.0 + b1 + b2) / t,
                k * b2 * t,
                None,
            ),
            Controller::PidLead { a, b1, b2, k } => {
                if (1.0 + a).abs() < 1e-12 {
                    return Err(Error::OutOfRange {
                        name: "PIDlead a".into(),
                        value: a,
                        expected: "a ≠ -1 (a = -1 is a second integrator, not a lead)".into(),
                    });
                }
                let ki_t = k * (1.0 + b1 + b2) / (1.0 + a);
                let kf = k * (a * a - a * b1 + b2) / ((1.0 + a) * (1.0 + a));
                let kp = k - ki_t - kf;
                let tau = -a * t / (1.0 + a);
                let filter = (a > -1.0 && a <= 0.0).then_some(tau);
                gains(kp, ki_t / t, kf * t / (1.0 + a), filter)
            }
            Controller::Lead { .. } => None,
        })
    }
}

/// F = [1, f₁, …] and C = [c₀, c₁, …] of the difference equation of a controller of `kind`
/// with parameters `p` (in the order of [`ControllerKind::parameter_names`]), for one controller
/// (`f64`) or lane by lane for many (the batch evaluator): the forms of the module doc written
/// once. The monic D(z)/K gives F; its numerator scaled by K, delayed to the denominator's degree,
/// gives C. Returns F, C and their length (the first `len` entries are used).
#[inline(always)]
pub(crate) fn lag_coefficients<L: Lane>(kind: ControllerKind, p: &[L]) -> ([L; 3], [L; 3], usize) {
    let (one, zero) = (L::splat(1.0), L::splat(0.0));
    let (num, den, num_len, den_len): ([L; 3], [L; 3], usize, usize) = match kind {
        ControllerKind::P => ([one, zero, zero], [one, zero, zero], 1, 1),
        ControllerKind::Pi => ([one, p[0], zero], [one, L::splat(-1.0), zero], 2, 2),
        ControllerKind::Lead => ([one, p[1], zero], [one, p[0], zero], 2, 2),
        ControllerKind::Pd => ([one, p[0], zero], [one, L::splat(0.0), zero], 2, 2),
        ControllerKind::Pid => (
            [one, p[0], p[1]],
            [one, L::splat(-1.0), L::splat(0.0)],
            3,
            3,
        ),
        ControllerKind::PidLead => (
            [one, p[1], p[2]],
            [one, p[0].sub(one), p[0].mul(L::splat(-1.0))],
            3,
            3,
        ),
    };
    let k = p[p.len() - 1];
    let delay = den_len - num_len;
    let mut c_q = [zero; 3];
    for (i, c) in num.iter().enumerate().take(num_len) {
        c_q[i + delay] = k.mul(*c);
    }
    (den, c_q, den_len)
}

/// A controller with its time base: D(z) as a discrete system, the form and parameters of a
/// [`Controller`] at a sample time T (as a discrete transfer function carries its T). Running it
/// against a plant or a rig of another T is refused ([`Error::TimeBaseMismatch`]).
///
/// ```
/// use servolab::controller::{Controller, SampledController};
/// let d = SampledController::new(Controller::Pd { b: -0.9, k: 0.02 }, 0.04).unwrap();
/// assert_eq!(d.sample_time_s(), 0.04);
/// assert!(SampledController::new(Controller::P { k: 1.0 }, 0.0).is_err());
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SampledController {
    controller: Controller,
    time_base: Discrete,
}

impl SampledController {
    /// `controller` at `sample_time_s`.
    ///
    /// # Errors
    /// [`Error::InvalidSampleTime`] for a sample time that is not finite and above zero.
    pub fn new(controller: Controller, sample_time_s: f64) -> Result<Self> {
        Ok(SampledController {
            controller,
            time_base: Discrete::new(sample_time_s)?,
        })
    }

    /// `controller` on `time_base`.
    pub fn on(controller: Controller, time_base: Discrete) -> Self {
        SampledController {
            controller,
            time_base,
        }
    }

    /// The form and its parameters.
    pub fn controller(&self) -> &Controller {
        &self.controller
    }

    /// The time base.
    pub fn time_base(&self) -> Discrete {
        self.time_base
    }

    /// The sample time T, seconds.
    pub fn sample_time_s(&self) -> f64 {
        self.time_base.sample_time_s()
    }

    /// D(z) on its time base.
    ///
    /// # Errors
    /// Non-finite parameters.
    pub fn transfer_function(&self) -> Result<TransferFunction<Discrete>> {
        self.controller.transfer_function(self.sample_time_s())
    }
}

impl fmt::Display for SampledController {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} [T = {} s]", self.controller, self.sample_time_s())
    }
}

impl fmt::Display for Controller {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.kind())?;
        for (name, value) in self.parameters() {
            write!(f, " {name}={value}")?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use num_complex::Complex64;

    fn one_of_each() -> [Controller; 6] {
        [
            Controller::P { k: 0.3 },
            Controller::Pi { b: -0.9, k: 0.01 },
            Controller::Lead {
                a: -0.6,
                b: -0.92,
                k: 0.004,
            },
            Controller::Pd { b: -0.9, k: 0.02 },
            Controller::Pid {
                b1: -1.8,
                b2: 0.81,
                k: 0.02,
            },
            Controller::PidLead {
                a: -0.3,
                b1: -1.8,
                b2: 0.81,
                k: 0.02,
            },
        ]
    }

    /// Every embedding reproduces D(z): exactly when the extra pole goes to z = 0, and within
    /// the factor (z − 1 + δ)/(z − 1) (evaluated independently here) when a zero cancels the
    /// integrator.
    #[test]
    fn embeddings_reproduce_the_controller() {
        let t = 0.04;
        let delta = 1e-4;
        let sources = one_of_each();
        let points = [Complex64::new(0.3, 0.8), Complex64::from_polar(1.0, 2.0)];
        let mut embedded = 0;
        for source in sources {
            let d = source.transfer_function(t).unwrap();
            let has_integrator = matches!(
                source.kind(),
                ControllerKind::Pi | ControllerKind::Pid | ControllerKind::PidLead
            );
            for kind in ControllerKind::ALL {
                let Some(e) = source.embed_in(kind, delta) else {
                    continue;
                };
                assert_eq!(e.kind(), kind);
                embedded += 1;
                let de = e.transfer_function(t).unwrap();
                let target_integrates = matches!(
                    kind,
                    ControllerKind::Pi | ControllerKind::Pid | ControllerKind::PidLead
                );
                for z in points {
                    let factor = if target_integrates && !has_integrator {
                        (z - 1.0 + delta) / (z - 1.0)
                    } else {
                        Complex64::new(1.0, 0.0)
                    };
                    let want = d.evaluate(z) * factor;
                    let got = de.evaluate(z);
                    assert!(
                        (got - want).norm() <= 1e-12 * want.norm(),
                        "{source} in {kind}: {got} against {want}"
                    );
                }
            }
        }
        // P: 6 forms; PI: PI, PID, PIDlead; lead: lead, PIDlead; PD: PD, lead, PID, PIDlead;
        // PID: PID, PIDlead; PIDlead: itself.
        assert_eq!(embedded, 6 + 3 + 2 + 4 + 2 + 1);
        assert!(
            Controller::Pi { b: -0.9, k: 0.01 }
                .embed_in(ControllerKind::Lead, delta)
                .is_none()
        );
        for bad in [0.0, -1e-4, 1.0, f64::NAN, f64::INFINITY] {
            assert!(
                Controller::Pd { b: -0.9, k: 0.02 }
                    .embed_in(ControllerKind::Pid, bad)
                    .is_none()
            );
        }
    }

    #[test]
    fn parameters_are_checked() {
        let k = ControllerKind::Lead;
        assert!(matches!(
            Controller::from_parameters(k, &[("a", 1.0), ("b", 1.0)]),
            Err(Error::MissingParameter { .. })
        ));
        assert!(matches!(
            Controller::from_parameters(k, &[("a", 1.0), ("b", 1.0), ("K", 1.0), ("c", 2.0)]),
            Err(Error::UnknownParameter { .. })
        ));
        assert!(matches!(
            Controller::from_parameters(k, &[("a", 1.0), ("a", 1.0)]),
            Err(Error::DuplicateParameter { .. })
        ));
        assert!(
            Controller::from_parameters(k, &[("a", f64::NAN), ("b", 1.0), ("K", 1.0)]).is_err()
        );
        assert!("lag".parse::<ControllerKind>().is_err());
        assert_eq!(
            "PIDlead".parse::<ControllerKind>().unwrap(),
            ControllerKind::PidLead
        );
    }

    /// D(z) evaluated from the difference equation's coefficients equals the transfer function,
    /// and the parallel form reproduces D(z) at arbitrary points.
    #[test]
    fn forms_agree_with_each_other() {
        let t = 0.04;
        let controllers = one_of_each();
        let z = Complex64::new(0.3, 0.8);
        for c in controllers {
            let d = c.transfer_function(t).unwrap();
            let de = c.difference_equation();
            let zi = 1.0 / z;
            let num: Complex64 =
                de.b.iter()
                    .enumerate()
                    .map(|(i, b)| b * zi.powi(i as i32))
                    .sum();
            let den: Complex64 = Complex64::new(1.0, 0.0)
                + de.a
                    .iter()
                    .enumerate()
                    .map(|(i, a)| a * zi.powi(i as i32 + 1))
                    .sum::<Complex64>();
            assert!((num / den - d.evaluate(z)).norm() < 1e-14, "{c}");
            if let Some(g) = c.parallel_gains(t).unwrap() {
                let integral = g.ki_per_s * t * z / (z - 1.0);
                let derivative = match (c, g.derivative_filter_s) {
                    (Controller::PidLead { .. }, Some(tau)) => {
                        // Kd s/(τ s + 1), s = (z - 1)/(T z)
                        let s = (z - 1.0) / (t * z);
                        g.kd_s * s / (tau * s + 1.0)
                    }
                    _ => g.kd_s * (z - 1.0) / (t * z),
                };
                let parallel = g.kp + integral + derivative;
                assert!(
                    (parallel - d.evaluate(z)).norm() < 1e-12,
                    "{c}: {parallel} vs {}",
                    d.evaluate(z)
                );
            }
        }
    }

    #[test]
    fn serde_uses_the_brief_names() {
        let c = Controller::Lead {
            a: -0.6,
            b: -0.92,
            k: 0.004,
        };
        let text = serde_json::to_string(&c).unwrap();
        assert_eq!(text, r#"{"kind":"lead","a":-0.6,"b":-0.92,"K":0.004}"#);
        assert_eq!(serde_json::from_str::<Controller>(&text).unwrap(), c);
    }
}
