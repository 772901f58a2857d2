//! The search space: one bound per parameter of a form ([`ParameterBox`]), sampled linearly or
//! on a log scale, and the map between the unit cube and parameter values.

use serde::{Deserialize, Serialize};

use crate::controller::{Controller, ControllerKind};
use crate::design::bandwidth::{ContentFractions, trajectory_bandwidth};
use crate::error::{Error, Result};
use crate::lti::{Discrete, TransferFunction};

/// How a parameter's range is sampled.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Scale {
    /// Evenly in the value.
    Linear,
    /// Evenly in the logarithm (both bounds must be above zero).
    Log,
}

/// The range of one parameter.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Bound {
    /// Lower bound.
    pub min: f64,
    /// Upper bound.
    pub max: f64,
    /// Sampling scale.
    pub scale: Scale,
}

/// The search box: one bound per parameter, in the order of
/// [`ControllerKind::parameter_names`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ParameterBox {
    /// The form.
    pub kind: ControllerKind,
    /// The bounds.
    pub bounds: Vec<Bound>,
}

impl ParameterBox {
    /// A box, checked: one finite bound per parameter with min ≤ max, log bounds above zero.
    pub fn new(kind: ControllerKind, bounds: Vec<Bound>) -> Result<Self> {
        let names = kind.parameter_names();
        if bounds.len() != names.len() {
            return Err(Error::InvalidCandidates {
                reason: format!(
                    "a {kind} box needs {} bounds ({}), got {}",
                    names.len(),
                    names.join(", "),
                    bounds.len()
                ),
            });
        }
        for (name, b) in names.iter().zip(&bounds) {
            let log_ok = b.scale == Scale::Linear || b.min > 0.0;
            if !(b.min.is_finite() && b.max.is_finite() && b.min <= b.max && log_ok) {
                return Err(Error::InvalidBounds {
                    parameter: (*name).into(),
                    min: b.min,
                    max: b.max,
                });
            }
        }
        Ok(ParameterBox { kind, bounds })
    }

    /// The default box for `kind` around `plant`: controller roots inside the unit circle, K over
    /// seven decades (log), 10⁻⁴ to 10³ times k₀ = 1/|G(e^{jω₀T})| at the reference's suggested ω₀.
    pub fn default_for(
        kind: ControllerKind,
        plant: &TransferFunction<Discrete>,
        reference: &[f64],
    ) -> Result<Self> {
        let t = plant.sample_time_s();
        let w0 = trajectory_bandwidth(reference, t, ContentFractions::default())?
            .suggested_natural_frequency_rad_s;
        let g = plant
            .evaluate(num_complex::Complex64::from_polar(1.0, w0 * t))
            .norm();
        let k0 = 1.0 / g;
        let lin = |min, max| Bound {
            min,
            max,
            scale: Scale::Linear,
        };
        let gain = Bound {
            min: k0 * 1e-4,
            max: k0 * 1e3,
            scale: Scale::Log,
        };
        let bounds = match kind {
            ControllerKind::P => vec![gain],
            ControllerKind::Pi => vec![lin(-0.9999, 0.5), gain],
            ControllerKind::Lead => vec![lin(-0.99, 0.9), lin(-0.999, 0.5), gain],
            ControllerKind::Pd => vec![lin(-0.999, 0.5), gain],
            ControllerKind::Pid => vec![lin(-2.0, 1.0), lin(-0.5, 1.0), gain],
            ControllerKind::PidLead => vec![lin(-0.99, 0.9), lin(-2.0, 1.0), lin(-0.5, 1.0), gain],
        };
        ParameterBox::new(kind, bounds)
    }

    /// Maps a point of the unit cube to parameter values.
    pub fn map(&self, unit: &[f64]) -> Vec<f64> {
        let mut values = unit[..unit.len().min(self.bounds.len())].to_vec();
        self.map_in_place(&mut values);
        values
    }

    /// [`ParameterBox::map`] over the same slice.
    pub fn map_in_place(&self, unit: &mut [f64]) {
        for (b, u) in self.bounds.iter().zip(unit.iter_mut()) {
            let x = u.clamp(0.0, 1.0);
            *u = match b.scale {
                Scale::Linear => b.min + (b.max - b.min) * x,
                Scale::Log => (b.min.ln() + (b.max.ln() - b.min.ln()) * x).exp(),
            };
        }
    }

    /// Maps parameter values to the unit cube (the inverse of [`ParameterBox::map`]).
    pub fn unmap(&self, values: &[f64]) -> Vec<f64> {
        self.bounds
            .iter()
            .zip(values)
            .map(|(b, &v)| {
                let (lo, hi, x) = match b.scale {
                    Scale::Linear => (b.min, b.max, v),
                    Scale::Log => (b.min.ln(), b.max.ln(), v.max(f64::MIN_POSITIVE).ln()),
                };
                if hi > lo {
                    ((x - lo) / (hi - lo)).clamp(0.0, 1.0)
                } else {
                    0.0
                }
            })
            .collect()
    }
}

/// The controller of `kind` with `values` in the order of its parameter names.
pub(crate) fn controller_from(kind: ControllerKind, values: &[f64]) -> Result<Controller> {
    let params: Vec<(&str, f64)> = kind
        .parameter_names()
        .iter()
        .copied()
        .zip(values.iter().copied())
        .collect();
    Controller::from_parameters(kind, &params)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_boxes_are_refused() {
        let bad = vec![
            Bound {
                min: -0.3,
                max: -0.9,
                scale: Scale::Linear,
            },
            Bound {
                min: -0.98,
                max: -0.8,
                scale: Scale::Linear,
            },
            Bound {
                min: 0.002,
                max: 0.05,
                scale: Scale::Log,
            },
        ];
        assert!(matches!(
            ParameterBox::new(ControllerKind::Lead, bad),
            Err(Error::InvalidBounds { .. })
        ));
        let log_negative = vec![Bound {
            min: -1.0,
            max: 1.0,
            scale: Scale::Log,
        }];
        assert!(ParameterBox::new(ControllerKind::P, log_negative).is_err());
    }
}
