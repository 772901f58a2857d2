//! The shared vocabulary of the estimators: an estimated model ([`FittedModel`]), its figures
//! ([`Criteria`], defined in [`mod@crate::identify::arx`]'s module doc) and the output-error
//! diagnostics ([`Refinement`]), with the helpers both estimators use to turn parameters into
//! G(z). ARX ([`crate::identify::arx`]) and OE ([`crate::identify::oe`]) both depend on this
//! module and not on each other.

use nalgebra::DMatrix;
use serde::Serialize;

use crate::error::Result;
use crate::identify::structure::{FrictionTerm, Method, ModelStructure, Variant};
use crate::lti::{Discrete, TransferFunction};

/// Why the iteration stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum OeStop {
    /// An accepted step changed the cost by less than the tolerance.
    Converged,
    /// No step lowered the cost even with heavy damping: a minimum to working precision.
    NoDescent,
    /// The iteration limit was reached first.
    IterationLimit,
}

/// Diagnostics of an output-error refinement.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Refinement {
    /// Iterations used.
    pub iterations: usize,
    /// Why it stopped.
    pub stop: OeStop,
    /// Mean squared simulation error of the starting (ARX) model, counts².
    pub initial_loss: f64,
    /// Mean squared simulation error at the end, counts².
    pub final_loss: f64,
}

/// Estimation figures of one model (definitions in the module doc).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Criteria {
    /// Regression (or simulation) rows N.
    pub rows: usize,
    /// Estimated parameters d.
    pub parameters: usize,
    /// Loss V: mean squared one-step error (ARX) or simulation error (OE), counts².
    pub loss: f64,
    /// Noise variance λ = N V / (N − d), counts².
    pub noise_variance: f64,
    /// Akaike's final prediction error, counts².
    pub fpe: f64,
    /// Akaike's information criterion (MATLAB's raw AIC); `None` for an exact fit.
    pub aic: Option<f64>,
    /// Bayesian (Schwarz) information criterion; `None` for an exact fit.
    pub bic: Option<f64>,
    /// Condition number of the column-scaled regression (ARX) or Jacobian (OE).
    pub condition_number: f64,
}

impl Criteria {
    /// The figures for a sum of squared errors `sse` over `rows` rows with `parameters` parameters.
    pub fn new(sse: f64, rows: usize, parameters: usize, condition_number: f64) -> Self {
        let n = rows as f64;
        let d = parameters as f64;
        let loss = sse / n;
        let constant = n * ((2.0 * std::f64::consts::PI).ln() + 1.0);
        let log_term = (loss > 0.0).then(|| n * loss.ln());
        Criteria {
            rows,
            parameters,
            loss,
            noise_variance: sse / (n - d),
            fpe: loss * (1.0 + d / n) / (1.0 - d / n),
            aic: log_term.map(|l| l + 2.0 * d + constant),
            bic: log_term.map(|l| l + d * n.ln() + constant),
            condition_number,
        }
    }
}

/// An estimated model: parameters with standard deviations, figures, and G(z).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FittedModel {
    /// How it was estimated.
    pub method: Method,
    /// Its structure.
    pub structure: ModelStructure,
    /// Fitted denominator coefficients in `docs/domain.md`'s sign: A (free) or A' (imposed), lag 1 first.
    pub a: Vec<f64>,
    /// Standard deviations of `a`.
    pub a_std_dev: Vec<f64>,
    /// Input coefficients b1 … bnb (b1 multiplies u(k − nk)).
    pub b: Vec<f64>,
    /// Standard deviations of `b`.
    pub b_std_dev: Vec<f64>,
    /// The friction term's estimate (`None` for a structure without one).
    pub friction: Option<FrictionEstimate>,
    /// Parameter covariance, [`FittedModel::parameters`]' order, row by row.
    pub covariance: Vec<Vec<f64>>,
    /// Estimation figures.
    pub criteria: Criteria,
    /// G(z), counts/V (the integrator multiplied in for the imposed variant).
    pub plant: TransferFunction<Discrete>,
    /// Output-error diagnostics (`None` for ARX).
    pub refinement: Option<Refinement>,
}

impl FittedModel {
    /// The label, e.g. `arx2i`.
    pub fn label(&self) -> String {
        self.structure.label(self.method)
    }

    /// The parameter vector `[a, b, c]` as estimated (c only with a friction term: the
    /// equation's c for ARX, the input friction f in volts for output error, [`FrictionEntry`]).
    pub fn parameters(&self) -> Vec<f64> {
        self.a
            .iter()
            .chain(&self.b)
            .copied()
            .chain(self.friction.as_ref().map(FrictionEstimate::parameter))
            .collect()
    }

    /// The parameters `[a, b, f]` with the friction at the input (f in volts, the form output
    /// error estimates; an ARX fit's f is c / B(1)): output error's start.
    pub fn input_side_parameters(&self) -> Vec<f64> {
        self.a
            .iter()
            .chain(&self.b)
            .copied()
            .chain(self.friction.as_ref().map(|f| f.equivalent_input_v))
            .collect()
    }

    /// The friction coefficient c of the equation (0 without a friction term).
    pub fn friction_coefficient(&self) -> f64 {
        self.friction.as_ref().map_or(0.0, |f| f.coefficient)
    }

    /// The input friction f, volts (0 without a friction term).
    pub fn friction_input_v(&self) -> f64 {
        self.friction.as_ref().map_or(0.0, |f| f.equivalent_input_v)
    }

    /// Builds the model from parameters `[a, b, c]` and their covariance.
    pub(crate) fn from_parameters(
        method: Method,
        structure: ModelStructure,
        theta: &[f64],
        covariance: &DMatrix<f64>,
        criteria: Criteria,
        sample_time_s: f64,
    ) -> Result<Self> {
        let na = structure.fitted_denominator_terms();
        let nb = structure.input_terms;
        let (a, rest) = theta.split_at(na);
        let b = &rest[..nb];
        let std: Vec<f64> = (0..theta.len())
            .map(|i| covariance[(i, i)].max(0.0).sqrt())
            .collect();
        let friction = (structure.friction != FrictionTerm::None)
            .then(|| FrictionEstimate::new(structure.friction, method, na, nb, theta, covariance));
        Ok(FittedModel {
            method,
            structure,
            a: a.to_vec(),
            a_std_dev: std[..na].to_vec(),
            b: b.to_vec(),
            b_std_dev: std[na..na + nb].to_vec(),
            friction,
            covariance: covariance
                .row_iter()
                .map(|r| r.iter().copied().collect())
                .collect(),
            criteria,
            plant: plant_of(&structure, a, b, sample_time_s)?,
            refinement: None,
        })
    }
}

/// Where a fitted friction term enters the model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FrictionEntry {
    /// Beside B(q)u in the equation, c·w(k) (ARX: one more least-squares column). Its input
    /// equivalent c / B(1) is exact for an offset and the DC reading of a Coulomb term.
    Equation,
    /// At the input, G(q)(u + f·w), f in volts (output error; [`mod@crate::identify::input_friction`]).
    Input,
}

impl FrictionEntry {
    /// How `method` estimates the term: ARX in the equation, output error at the input.
    pub fn of(method: Method) -> Self {
        match method {
            Method::Arx => FrictionEntry::Equation,
            Method::OutputError => FrictionEntry::Input,
        }
    }
}

/// A friction term's estimate, in the equation's units and in volts of equivalent input.
///
/// [`FrictionEntry::Equation`] (ARX): the equation's constant (or Coulomb column) c passes to
/// the output like an input through B(1) = Σ bⱼ at DC, so the equivalent input is c / B(1) volts,
/// its standard deviation the delta method's from the joint covariance of c and b (∂/∂c =
/// 1/B(1), ∂/∂bⱼ = −c/B(1)²). [`FrictionEntry::Input`] (output error): the parameter is f itself,
/// in volts, and c = B(1)·f is its equation equivalent at DC (∂/∂f = B(1), ∂/∂bⱼ = f).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FrictionEstimate {
    /// Which term.
    pub term: FrictionTerm,
    /// Where it enters the model.
    pub entry: FrictionEntry,
    /// c: counts per sample (free: the y equation; imposed: the Δy equation); B(1)·f for
    /// [`FrictionEntry::Input`].
    pub coefficient: f64,
    /// Standard deviation of c.
    pub coefficient_std_dev: f64,
    /// The input equivalent, volts: f, or c / B(1) for [`FrictionEntry::Equation`]. The input
    /// offset (Offset; negative for forward rotation against friction) or minus the Coulomb
    /// level (Coulomb).
    pub equivalent_input_v: f64,
    /// Its standard deviation, volts.
    pub equivalent_input_std_dev_v: f64,
}

impl FrictionEstimate {
    fn new(
        term: FrictionTerm,
        method: Method,
        na: usize,
        nb: usize,
        theta: &[f64],
        covariance: &DMatrix<f64>,
    ) -> Self {
        let ic = na + nb;
        let x = theta[ic];
        let b1: f64 = theta[na..ic].iter().sum();
        let entry = FrictionEntry::of(method);
        // The derived figure (f from c, or c from f) and its gradient over na … na + nb.
        let (derived, mut g) = match entry {
            FrictionEntry::Equation => (x / b1, vec![-x / (b1 * b1); nb + 1]),
            FrictionEntry::Input => (b1 * x, vec![x; nb + 1]),
        };
        g[nb] = match entry {
            FrictionEntry::Equation => 1.0 / b1,
            FrictionEntry::Input => b1,
        };
        let mut var = 0.0;
        for (i, gi) in g.iter().enumerate() {
            for (j, gj) in g.iter().enumerate() {
                var += gi * gj * covariance[(na + i, na + j)];
            }
        }
        let (own_sd, derived_sd) = (covariance[(ic, ic)].max(0.0).sqrt(), var.max(0.0).sqrt());
        let ((c, c_sd), (f, f_sd)) = match entry {
            FrictionEntry::Equation => ((x, own_sd), (derived, derived_sd)),
            FrictionEntry::Input => ((derived, derived_sd), (x, own_sd)),
        };
        FrictionEstimate {
            term,
            entry,
            coefficient: c,
            coefficient_std_dev: c_sd,
            equivalent_input_v: f,
            equivalent_input_std_dev_v: f_sd,
        }
    }

    /// The estimated parameter: c ([`FrictionEntry::Equation`]) or f ([`FrictionEntry::Input`]).
    pub fn parameter(&self) -> f64 {
        match self.entry {
            FrictionEntry::Equation => self.coefficient,
            FrictionEntry::Input => self.equivalent_input_v,
        }
    }

    /// The Coulomb level in volts (positive) for a model fitted on data whose velocity had sign
    /// `direction` (±1; used for the offset term only), with its standard deviation.
    pub fn coulomb_v(&self, direction: f64) -> (f64, f64) {
        let level = match self.term {
            FrictionTerm::Offset => -self.equivalent_input_v * direction,
            FrictionTerm::Coulomb | FrictionTerm::None => -self.equivalent_input_v,
        };
        (level, self.equivalent_input_std_dev_v)
    }
}

/// G(z) from fitted coefficients: `from_arx` with the delay as leading zero input terms and, for
/// the imposed variant, the denominator multiplied by (1 − z⁻¹).
pub(crate) fn plant_of(
    structure: &ModelStructure,
    a: &[f64],
    b: &[f64],
    sample_time_s: f64,
) -> Result<TransferFunction<Discrete>> {
    let full_a = match structure.variant {
        Variant::Free => a.to_vec(),
        Variant::IntegratorImposed => integrate_denominator(a),
    };
    let mut full_b = vec![0.0; structure.input_delay - 1];
    full_b.extend_from_slice(b);
    TransferFunction::from_arx(&full_a, &full_b, sample_time_s)
}

/// The ARX a-coefficients of (1 − z⁻¹)(1 − a'1 z⁻¹ − …): a_i = a'_i − a'_{i−1} with a'_0 = −1.
pub(crate) fn integrate_denominator(a_prime: &[f64]) -> Vec<f64> {
    let at = |i: usize| {
        if i == 0 {
            -1.0
        } else {
            a_prime.get(i - 1).copied().unwrap_or(0.0)
        }
    };
    (1..=a_prime.len() + 1).map(|i| at(i) - at(i - 1)).collect()
}

/// The signal the regression explains: y (free) or Δy (imposed; Δy(0) is never used).
pub(crate) fn regressed_signal(output: &[f64], variant: Variant) -> Vec<f64> {
    match variant {
        Variant::Free => output.to_vec(),
        Variant::IntegratorImposed => {
            let mut d = vec![0.0; output.len()];
            for k in 1..output.len() {
                d[k] = output[k] - output[k - 1];
            }
            d
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn integrate_denominator_multiplies_by_one_minus_z() {
        // (1 − q⁻¹)(1 − 0.98 q⁻¹) = 1 − 1.98 q⁻¹ + 0.98 q⁻²  →  a = [1.98, −0.98].
        let a = integrate_denominator(&[0.98]);
        assert!((a[0] - 1.98).abs() < 1e-15 && (a[1] + 0.98).abs() < 1e-15);
        assert_eq!(integrate_denominator(&[]), vec![1.0]);
    }
}
