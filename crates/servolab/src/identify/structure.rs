//! Model structures (order, integrator, input terms, delay) and the estimation data they are fitted
//! on (experiments, sample range, regression segments).
//!
//! A [`ModelStructure`] of order n is, in `docs/domain.md`'s sign convention,
//!
//! - [`Variant::Free`]: `y(k) = a1 y(k-1) + … + an y(k-n) + b1 u(k-nk) + … + bnb u(k-nk-nb+1)`,
//!   with nb = n input terms by default;
//! - [`Variant::IntegratorImposed`]: the same equation for Δy(k) = y(k) − y(k−1) with n − 1
//!   denominator terms, so that `G(z) = B(z) / ((1 − z⁻¹) A'(z))` has its pole at exactly z = 1.
//!   By default B has n input terms ([`ImposedInputTerms::SameAsOrder`]), the count of the free
//!   model of the same order: the ZOH of K/(s(τs+1)) has a numerator of degree one (two terms) over
//!   a denominator of degree two, so n terms are what the physics needs. [`ImposedInputTerms::OneFewer`]
//!   gives n − 1 terms (one fewer parameter; at order 1 it is still one term).
//!
//! A structure may carry one **friction term** ([`FrictionTerm`]) estimated jointly with the
//! dynamics, one more column c·w(k) in the same equation (for y, or Δy when imposed):
//!
//! - [`FrictionTerm::Offset`]: w(k) = 1. With one-way rotation (the brief's biased inputs)
//!   Coulomb friction is a constant torque, i.e. a constant input offset d = c / B(1) volts
//!   (B(1) = Σ bⱼ: the constant passes through the same DC gain as the input);
//! - [`FrictionTerm::Coulomb`]: w(k) = ½ (σ(k) + σ(k−1)), σ(j) = sgn(Δy(j)) the sign of the
//!   measured velocity over the sample interval (j−1, j), with a dead band for rest:
//!   |Δy(j)| ≤ [`REST_DEAD_BAND_COUNTS`] (1 count per sample, 25 counts/s at 25 Hz) counts as
//!   rest, σ = 0. The friction torque of the intervals (k−1, k) and (k−2, k−1) reaches y(k)
//!   like u(k−1) and u(k−2) do; the mean of the two signs is its one-parameter form. The friction level is
//!   Fc = −c / B(1) volts of equivalent input (torque −Fc·sgn(ω) at the input).
//!
//! The column above is what least squares (ARX) regresses on. Output error instead puts the
//! friction at the input, through B(z), in volts ([`mod@crate::identify::input_friction`]), and
//! its Coulomb sign in the fits comes from the measured Δy **averaged over one period of the
//! beam mode** (the same dead band), fixed before the fit: the friction acts on the motor's
//! velocity, while the measured angle (and a simulated one carrying the mode) rings with the
//! mode, so near a reversal the one-interval sign changes with the ringing, not with the motor.
//! Measured on the default rig (seed 0, zero-mean experiment): while the term was in the
//! equation, the one-interval measured σ read K 1.06 % low (0.15 % with the mode switched off,
//! +0.01 % with the dry friction off), the simulated σ 0.16 % high, and smoothing over three
//! intervals or a wider dead band (2, 3, 5 counts) made it worse; with the term through B, the
//! simulated σ read −1.12 % and the mode-period mean −0.21 % (every figure in that module).
//!
//! Both are read in volts of equivalent input by [`crate::identify::FrictionEstimate`].
//!
//! The input delay nk (≥ 1, default 1) shifts every input term; nk + nb − 1 may not exceed n, so
//! the order stays the denominator degree. Least squares uses the rows k = n … N−1 of each segment
//! (`docs/domain.md`), and a row never straddles two experiments.

use serde::{Deserialize, Serialize};

use crate::data::{Experiment, ExperimentSet};
use crate::error::{Error, Result};

/// The highest model order servolab accepts; beyond it a fit on 501 samples means nothing.
pub const MAX_ORDER: usize = 20;

/// Whether the pole at z = 1 is estimated or imposed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Variant {
    /// Ordinary ARX: every pole is estimated (the integrator lands near, not at, z = 1).
    Free,
    /// The pole at z = 1 is imposed; the rest is fitted on Δy.
    IntegratorImposed,
}

/// How many input terms an integrator-imposed model of order n has.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ImposedInputTerms {
    /// n terms (the default; what the ZOH of K/(s(τs+1)) needs at n = 2).
    SameAsOrder,
    /// n − 1 terms (at least one).
    OneFewer,
}

/// |Δy| per sample at or below this (counts) is rest for the Coulomb regressor.
pub const REST_DEAD_BAND_COUNTS: f64 = 1.0;

/// The friction term a model carries besides its linear dynamics (module doc).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum FrictionTerm {
    /// No friction term: the linear model alone.
    #[default]
    None,
    /// A constant term: the Coulomb friction of one-way rotation (label suffix `o`).
    Offset,
    /// c·½(sgn Δy(k) + sgn Δy(k−1)) with the rest dead band: Coulomb friction that reverses
    /// with the velocity (label suffix `c`).
    Coulomb,
}

impl FrictionTerm {
    /// The regression column w(k) for `output` (counts), k = 0 … N−1 (module doc); `None`
    /// without a term. w(0) = w(1) = 0 for the Coulomb term; its rows start at k ≥ 2.
    ///
    /// ```
    /// use servolab::identify::FrictionTerm;
    /// // σ = [·, +1, 0 (rest), −1, 0 (within the dead band)]
    /// let w = FrictionTerm::Coulomb.regressor(&[0.0, 5.0, 5.0, 2.0, 2.5]).unwrap();
    /// assert_eq!(w, [0.0, 0.0, 0.5, -0.5, -0.5]);
    /// assert_eq!(FrictionTerm::Offset.regressor(&[0.0, 1.0]).unwrap(), [1.0, 1.0]);
    /// ```
    pub fn regressor(self, output: &[f64]) -> Option<Vec<f64>> {
        match self {
            FrictionTerm::None => None,
            FrictionTerm::Offset => Some(vec![1.0; output.len()]),
            FrictionTerm::Coulomb => {
                let sign = |j: usize| velocity_sign(output[j] - output[j - 1]);
                Some(
                    (0..output.len())
                        .map(|k| {
                            if k < 2 {
                                0.0
                            } else {
                                0.5 * (sign(k) + sign(k - 1))
                            }
                        })
                        .collect(),
                )
            }
        }
    }

    /// The regression column's name.
    pub fn column_name(self) -> Option<&'static str> {
        match self {
            FrictionTerm::None => None,
            FrictionTerm::Offset => Some("1"),
            FrictionTerm::Coulomb => Some("sgn(Δy)"),
        }
    }

    /// Parameters it adds (0 or 1).
    pub fn parameters(self) -> usize {
        usize::from(self != FrictionTerm::None)
    }
}

/// σ = sgn(Δy) with the rest dead band: 0 when |Δy| ≤ [`REST_DEAD_BAND_COUNTS`].
pub(crate) fn velocity_sign(dy: f64) -> f64 {
    if dy.abs() <= REST_DEAD_BAND_COUNTS {
        0.0
    } else {
        dy.signum()
    }
}

/// How a model's parameters were estimated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// Least squares on the one-step (equation) error.
    Arx,
    /// Output error: minimizes the free-run simulation error, started from the ARX estimate.
    OutputError,
}

impl Method {
    /// `arx` or `oe`, the label prefix.
    pub fn short_name(self) -> &'static str {
        match self {
            Method::Arx => "arx",
            Method::OutputError => "oe",
        }
    }
}

/// The shape of one model: variant, order, input terms and delay.
///
/// ```
/// use servolab::identify::{ImposedInputTerms, Method, ModelStructure};
/// let s = ModelStructure::integrator_imposed(2, ImposedInputTerms::SameAsOrder);
/// assert_eq!(s.parameters(), 3); // a'1, b1, b2
/// assert_eq!(s.label(Method::Arx), "arx2i");
/// assert_eq!(s.column_names(), ["Δy(k-1)", "u(k-1)", "u(k-2)"]);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct ModelStructure {
    /// Free or integrator imposed.
    pub variant: Variant,
    /// The order n: the denominator degree of G(z).
    pub order: usize,
    /// Number of input terms nb.
    pub input_terms: usize,
    /// Input delay nk ≥ 1: the first input term is u(k − nk).
    pub input_delay: usize,
    /// The friction term estimated with the dynamics.
    #[serde(default)]
    pub friction: FrictionTerm,
}

impl ModelStructure {
    /// A free ARX model of order n with n input terms and delay 1.
    pub fn free(order: usize) -> Self {
        ModelStructure {
            variant: Variant::Free,
            order,
            input_terms: order,
            input_delay: 1,
            friction: FrictionTerm::None,
        }
    }

    /// An integrator-imposed model of order n (n − 1 fitted denominator terms) and delay 1.
    pub fn integrator_imposed(order: usize, terms: ImposedInputTerms) -> Self {
        let input_terms = match terms {
            ImposedInputTerms::SameAsOrder => order,
            ImposedInputTerms::OneFewer => order.saturating_sub(1).max(1),
        };
        ModelStructure {
            variant: Variant::IntegratorImposed,
            order,
            input_terms,
            input_delay: 1,
            friction: FrictionTerm::None,
        }
    }

    /// The same structure with input delay `nk`.
    pub fn with_input_delay(self, input_delay: usize) -> Self {
        ModelStructure {
            input_delay,
            ..self
        }
    }

    /// The same structure with friction term `friction`.
    pub fn with_friction(self, friction: FrictionTerm) -> Self {
        ModelStructure { friction, ..self }
    }

    /// Fitted denominator terms: n (free) or n − 1 (imposed).
    pub fn fitted_denominator_terms(&self) -> usize {
        match self.variant {
            Variant::Free => self.order,
            Variant::IntegratorImposed => self.order.saturating_sub(1),
        }
    }

    /// Number of estimated parameters d.
    pub fn parameters(&self) -> usize {
        self.fitted_denominator_terms() + self.input_terms + self.friction.parameters()
    }

    /// The first sample k (within a segment) that can be a regression row.
    pub fn first_row(&self) -> usize {
        let input_lag = self.input_delay + self.input_terms - 1;
        let first = match self.variant {
            Variant::Free => self.order.max(input_lag),
            // Δy(k − i) exists for k − i ≥ 1.
            Variant::IntegratorImposed => (self.fitted_denominator_terms() + 1).max(input_lag),
        };
        // sgn(Δy(k − 1)) needs y(k − 2).
        match self.friction {
            FrictionTerm::Coulomb => first.max(2),
            FrictionTerm::None | FrictionTerm::Offset => first,
        }
    }

    /// Checks the structure can be estimated.
    pub fn validate(&self) -> Result<()> {
        let fail = |reason: String| Err(Error::InvalidModelStructure { reason });
        if self.order == 0 {
            return fail(
                "the order must be at least 1 (the plant has at least its integrator)".into(),
            );
        }
        if self.order > MAX_ORDER {
            return fail(format!(
                "order {} is absurdly large; servolab fits orders 1 to {MAX_ORDER} (the brief \
                 expects 2 to 4)",
                self.order
            ));
        }
        if self.input_terms == 0 {
            return fail("a model needs at least one input term".into());
        }
        if self.input_delay == 0 {
            return fail(
                "the input delay must be at least 1: a sampled plant cannot respond to u(k) at \
                 sample k"
                    .into(),
            );
        }
        if self.input_delay + self.input_terms - 1 > self.order {
            return fail(format!(
                "delay {} with {} input terms reaches u(k-{}), beyond the order {}; lower the \
                 delay or raise the order",
                self.input_delay,
                self.input_terms,
                self.input_delay + self.input_terms - 1,
                self.order
            ));
        }
        Ok(())
    }

    /// A short label: `arx2`, `arx2i`, `oe4i`; `b3` is appended when the input terms differ from
    /// the order, `k2` when the delay is not 1, and `o` (offset) or `c` (Coulomb) for a
    /// friction term: `oe2io`.
    pub fn label(&self, method: Method) -> String {
        let mut label = format!("{}{}", method.short_name(), self.order);
        if self.variant == Variant::IntegratorImposed {
            label.push('i');
        }
        if self.input_terms != self.order {
            label.push_str(&format!("b{}", self.input_terms));
        }
        if self.input_delay != 1 {
            label.push_str(&format!("k{}", self.input_delay));
        }
        match self.friction {
            FrictionTerm::None => {}
            FrictionTerm::Offset => label.push('o'),
            FrictionTerm::Coulomb => label.push('c'),
        }
        label
    }

    /// In words, e.g. "order 2, integrator imposed, 2 input terms from u(k-1)".
    pub fn describe(&self) -> String {
        let variant = match self.variant {
            Variant::Free => "free",
            Variant::IntegratorImposed => "integrator imposed",
        };
        let friction = match self.friction {
            FrictionTerm::None => "",
            FrictionTerm::Offset => ", with a constant (offset) term",
            FrictionTerm::Coulomb => ", with a Coulomb term ½(sgn Δy(k) + sgn Δy(k-1))",
        };
        format!(
            "order {}, {variant}, {} input term{} from u(k-{}){friction}",
            self.order,
            self.input_terms,
            if self.input_terms == 1 { "" } else { "s" },
            self.input_delay
        )
    }

    /// Names of the regression columns, denominator terms first.
    pub fn column_names(&self) -> Vec<String> {
        let y = match self.variant {
            Variant::Free => "y",
            Variant::IntegratorImposed => "Δy",
        };
        let mut names: Vec<String> = (1..=self.fitted_denominator_terms())
            .map(|i| format!("{y}(k-{i})"))
            .collect();
        names.extend((0..self.input_terms).map(|j| format!("u(k-{})", self.input_delay + j)));
        names.extend(self.friction.column_name().map(str::to_string));
        names
    }
}

/// A half-open range of sample positions `start..end` (0-based positions in the experiment's
/// arrays, not the stored sample indices k).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct SampleRange {
    /// First sample used.
    pub start: usize,
    /// One past the last sample used.
    pub end: usize,
}

/// Which data a model is estimated on: one or several experiments, optionally a sample range of
/// each.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DataSelection {
    /// Experiment names.
    pub experiments: Vec<String>,
    /// The range applied to each experiment, or all samples.
    pub samples: Option<SampleRange>,
}

impl DataSelection {
    /// All samples of one experiment.
    pub fn experiment(name: impl Into<String>) -> Self {
        DataSelection {
            experiments: vec![name.into()],
            samples: None,
        }
    }

    /// The regression segments of this selection.
    pub fn segments<'a>(&self, set: &'a ExperimentSet) -> Result<Vec<Segment<'a>>> {
        if self.experiments.is_empty() {
            return Err(Error::InvalidModelStructure {
                reason: "no estimation experiment was given".into(),
            });
        }
        for (i, name) in self.experiments.iter().enumerate() {
            if self.experiments[..i].contains(name) {
                return Err(Error::InvalidModelStructure {
                    reason: format!("experiment '{name}' is selected twice; give it once"),
                });
            }
        }
        self.experiments
            .iter()
            .map(|name| Segment::of(set.require(name)?, self.samples))
            .collect()
    }

    /// In words, e.g. "binary (samples 0..501)".
    pub fn describe(&self, set: &ExperimentSet) -> String {
        self.experiments
            .iter()
            .map(|name| {
                let (start, end) = match (self.samples, set.get(name)) {
                    (Some(r), _) => (r.start, r.end),
                    (None, Some(e)) => (0, e.len()),
                    (None, None) => (0, 0),
                };
                format!("{name} (samples {start}..{end})")
            })
            .collect::<Vec<_>>()
            .join(" + ")
    }
}

/// A contiguous stretch of one experiment: the unit of regression (rows never cross segments).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment<'a> {
    /// The experiment's name.
    pub experiment: &'a str,
    /// Position of the segment's first sample in the experiment.
    pub first_sample: usize,
    /// Input u, volts.
    pub input_v: &'a [f64],
    /// Output y, counts.
    pub output_counts: &'a [f64],
}

impl<'a> Segment<'a> {
    /// The whole experiment, or `range` of it.
    pub fn of(experiment: &'a Experiment, range: Option<SampleRange>) -> Result<Self> {
        let n = experiment.len();
        let r = range.unwrap_or(SampleRange { start: 0, end: n });
        if r.start >= r.end || r.end > n {
            return Err(Error::OutOfRange {
                name: format!(
                    "sample range {}..{} of '{}'",
                    r.start,
                    r.end,
                    experiment.name()
                ),
                value: r.end as f64,
                expected: format!("start < end ≤ {n} (the experiment has {n} samples)"),
            });
        }
        Ok(Segment {
            experiment: experiment.name(),
            first_sample: r.start,
            input_v: &experiment.input_v()[r.start..r.end],
            output_counts: &experiment.output_counts()[r.start..r.end],
        })
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.input_v.len()
    }

    /// True for a segment without samples (never built by [`Segment::of`]).
    pub fn is_empty(&self) -> bool {
        self.input_v.is_empty()
    }
}

/// Regression rows `structure` gets from `segments`.
pub(crate) fn regression_rows(segments: &[Segment<'_>], structure: &ModelStructure) -> usize {
    let first = structure.first_row();
    segments.iter().map(|s| s.len().saturating_sub(first)).sum()
}

/// "binary (samples 0..501)" for segments.
pub(crate) fn describe_segments(segments: &[Segment<'_>]) -> String {
    segments
        .iter()
        .map(|s| {
            format!(
                "{} (samples {}..{})",
                s.experiment,
                s.first_sample,
                s.first_sample + s.len()
            )
        })
        .collect::<Vec<_>>()
        .join(" + ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_rows_follow_domain() {
        // Free order n: rows k = n … N−1.
        for n in 1..=6 {
            assert_eq!(ModelStructure::free(n).first_row(), n);
            let imposed = ModelStructure::integrator_imposed(n, ImposedInputTerms::SameAsOrder);
            assert_eq!(imposed.first_row(), n);
            assert_eq!(imposed.parameters(), 2 * n - 1);
        }
        let fewer = ModelStructure::integrator_imposed(3, ImposedInputTerms::OneFewer);
        assert_eq!((fewer.input_terms, fewer.first_row()), (2, 3));
        assert_eq!(
            ModelStructure::integrator_imposed(1, ImposedInputTerms::OneFewer).input_terms,
            1
        );
    }

    #[test]
    fn bad_structures_are_explained() {
        assert!(ModelStructure::free(0).validate().is_err());
        let big = ModelStructure::free(MAX_ORDER + 1).validate().unwrap_err();
        assert!(big.to_string().contains("absurdly large"), "{big}");
        assert!(
            ModelStructure::free(2)
                .with_input_delay(0)
                .validate()
                .is_err()
        );
        assert!(
            ModelStructure::free(2)
                .with_input_delay(2)
                .validate()
                .is_err()
        );
        let s = ModelStructure {
            input_terms: 1,
            ..ModelStructure::free(2)
        }
        .with_input_delay(2);
        assert!(s.validate().is_ok());
        assert_eq!(s.label(Method::OutputError), "oe2b1k2");
    }
}
