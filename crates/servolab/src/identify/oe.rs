//! Output-error refinement: the prediction-error method for y = G(q) u + e, started from ARX.
//!
//! ARX minimizes the one-step *equation* error, which is biased when the output is noisy or
//! quantized (the noise enters the regressors). [`refine_output_error`] (MATLAB `oe`) instead
//! minimizes the free-run *simulation* error Σ (y(k) − ŷ(k))² over the same rows as the ARX fit,
//! by Levenberg–Marquardt started from an ARX estimate, keeping its structure: an imposed
//! integrator stays exactly at z = 1.
//!
//! The simulation is initialized from data, as everywhere in servolab: ŷ(k) = y(k) for the
//! first rows k < n of each segment (the ARX state is past outputs and inputs, so this sets the
//! initial state from measurements), then runs the model's own recursion. For the imposed
//! variant the recursion runs on Δy and ŷ is its running sum from the last measured sample.
//!
//! A friction term enters at the input, through B(z): the recursion runs on u + f·w with f in
//! volts, a Coulomb term's w the sign of the measured velocity over one beam-mode period, fixed
//! before the fit ([`mod@crate::identify::input_friction`]), so the criterion is smooth in the
//! parameters. The ARX start's f is c / B(1).
//!
//! The Jacobian is exact: the sensitivity recursion ∂ŷ(k)/∂θ = φ(k) + Σ aᵢ ∂ŷ(k−i)/∂θ, with φ
//! the simulated regressors (Ljung 1999, §10.2). Each step solves the damped problem
//! `[J; √μ D] δ ≈ [r; 0]` by QR (D = the Jacobian's column norms, Marquardt's scaling), never
//! the normal equations; a step is accepted only if it lowers the cost, else μ grows fourfold.
//! It stops when an accepted step lowers the cost by less than `relative_tolerance` of it, when μ
//! passes 1e10 (no descent is left at working precision), or at `max_iterations`.
//!
//! The covariance is λ (JᵀJ)⁻¹ at the optimum (λ = the noise variance of the simulation error),
//! and [`crate::identify::Criteria`] use the simulation error as the loss (as MATLAB's `oe`).
//!
//! Hand-written rather than taken from a crate: the problem is small (≤ 40 parameters), the
//! Jacobian is a recursion that a generic LM crate would only call back into, and the QR-based
//! step keeps the numerics the same as the ARX solver's.

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::identify::input_friction::{CoulombSign, FrictionInput, mode_period_samples};
use crate::identify::model::{Criteria, FittedModel, OeStop, Refinement, regressed_signal};
use crate::identify::structure::{Method, ModelStructure, Segment, Variant};

/// Levenberg–Marquardt settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct OeOptions {
    /// Most iterations (accepted or rejected steps).
    pub max_iterations: usize,
    /// Stop when an accepted step lowers the cost by less than this fraction of it.
    pub relative_tolerance: f64,
}

impl Default for OeOptions {
    fn default() -> Self {
        OeOptions {
            max_iterations: 100,
            relative_tolerance: 1e-10,
        }
    }
}

/// Refines `start` (an ARX fit of the same segments) to the output-error optimum (MATLAB `oe`).
///
/// Fails if `start`'s own simulation overflows (an ARX model unstable enough to blow up over the
/// data), or if the Jacobian at the optimum is rank-deficient.
#[doc(alias = "oe")]
pub fn refine_output_error(
    segments: &[Segment<'_>],
    start: &FittedModel,
    sample_time_s: f64,
    options: &OeOptions,
) -> Result<FittedModel> {
    let problem = Problem::new(segments, start.structure, sample_time_s);
    minimize_simulation_error(&problem, start, sample_time_s, options)
}

/// A simulation-error problem: residuals y − ŷ over its rows and, if asked, the Jacobian ∂ŷ/∂θ
/// (`None` on overflow). Open loop ([`refine_output_error`]) or closed loop
/// ([`crate::identify::closed_loop`]).
pub(crate) trait SimulationError {
    /// The residuals and the Jacobian at `theta`.
    fn evaluate(
        &self,
        theta: &[f64],
        jacobian: bool,
    ) -> Option<(DVector<f64>, Option<DMatrix<f64>>)>;
}

/// The Levenberg–Marquardt loop of the module doc on `problem`, from `start`'s parameters.
///
/// It is over 80 lines for a reason: the damped step, its acceptance test and the three stop
/// tests share the loop's state (λ, the residual, the Jacobian, the counts) and read as one loop.
pub(crate) fn minimize_simulation_error(
    problem: &impl SimulationError,
    start: &FittedModel,
    sample_time_s: f64,
    options: &OeOptions,
) -> Result<FittedModel> {
    let mut theta = start.input_side_parameters();
    let Some((mut r, mut j)) = problem.evaluate(&theta, true) else {
        return Err(Error::Numerical {
            operation: "output-error refinement".into(),
            reason: format!(
                "the starting model {} overflows in free-run simulation; refine a stable model",
                start.label()
            ),
        });
    };
    let mut cost = r.norm_squared();
    let initial_loss = cost / r.len() as f64;
    let mut mu = 1e-3;
    let mut stop = OeStop::IterationLimit;
    let mut iterations = 0;
    while iterations < options.max_iterations {
        iterations += 1;
        let j_now = j
            .as_ref()
            .expect("the Jacobian is kept with the accepted point");
        let delta = damped_step(j_now, &r, mu)?;
        let trial: Vec<f64> = theta.iter().zip(delta.iter()).map(|(t, d)| t + d).collect();
        match problem.evaluate(&trial, false) {
            Some((r_trial, _)) if r_trial.norm_squared() < cost => {
                let new_cost = r_trial.norm_squared();
                let decrease = cost - new_cost;
                theta = trial;
                cost = new_cost;
                mu = (mu / 3.0).max(1e-12);
                // The point simulated without its Jacobian; a finite-difference step beside it
                // can still overflow (a model at the edge of stability).
                let Some((r_new, j_new)) = problem.evaluate(&theta, true) else {
                    return Err(Error::Numerical {
                        operation: "output-error refinement".into(),
                        reason: format!(
                            "the model's simulation overflows beside an accepted step from {} \
                             (it is at the edge of stability); use the ARX fit, or a lower order",
                            start.label()
                        ),
                    });
                };
                r = r_new;
                j = j_new;
                if decrease <= options.relative_tolerance * cost {
                    stop = OeStop::Converged;
                    break;
                }
            }
            _ => {
                mu *= 4.0;
                if mu > 1e10 {
                    stop = OeStop::NoDescent;
                    break;
                }
            }
        }
    }
    let j = j.expect("the Jacobian is kept with the accepted point");
    let (covariance_scale, condition_number) = inverse_gram(&j)?;
    let rows = r.len();
    let criteria = Criteria::new(cost, rows, theta.len(), condition_number);
    let covariance = covariance_scale * criteria.noise_variance;
    let mut model = FittedModel::from_parameters(
        Method::OutputError,
        start.structure,
        &theta,
        &covariance,
        criteria,
        sample_time_s,
    )?;
    model.refinement = Some(Refinement {
        iterations,
        stop,
        initial_loss,
        final_loss: cost / rows as f64,
    });
    Ok(model)
}

/// The damped Gauss–Newton step: least squares of `[J; √μ D] δ ≈ [r; 0]` by QR.
fn damped_step(j: &DMatrix<f64>, r: &DVector<f64>, mu: f64) -> Result<DVector<f64>> {
    let (rows, d) = j.shape();
    let mut m = DMatrix::zeros(rows + d, d + 1);
    m.view_mut((0, 0), (rows, d)).copy_from(j);
    m.view_mut((0, d), (rows, 1)).copy_from(r);
    for c in 0..d {
        let norm = j.column(c).norm().max(f64::MIN_POSITIVE.sqrt());
        m[(rows + c, c)] = mu.sqrt() * norm;
    }
    let rr = m.qr().r();
    let r1 = rr.view((0, 0), (d, d)).into_owned();
    let rhs = rr.view((0, d), (d, 1)).column(0).into_owned();
    r1.solve_upper_triangular(&rhs)
        .ok_or_else(|| Error::Numerical {
            operation: "output-error refinement".into(),
            reason: "the damped step is singular (a parameter has no effect on the output)".into(),
        })
}

/// (JᵀJ)⁻¹ by the SVD of J's column-scaled R factor, and the scaled condition number.
fn inverse_gram(j: &DMatrix<f64>) -> Result<(DMatrix<f64>, f64)> {
    let d = j.ncols();
    let mut scaled = j.clone();
    let mut norms = Vec::with_capacity(d);
    for c in 0..d {
        let norm = scaled.column(c).norm();
        if norm == 0.0 || !norm.is_finite() {
            return Err(Error::Numerical {
                operation: "output-error refinement".into(),
                reason: format!("parameter {} has no effect on the simulated output", c + 1),
            });
        }
        scaled.column_mut(c).unscale_mut(norm);
        norms.push(norm);
    }
    let r = scaled.qr().r();
    let svd = r.svd(false, true);
    let v_t = svd.v_t.as_ref().expect("requested");
    let s = &svd.singular_values;
    let condition_number = s.max() / s.min();
    let mut inv = DMatrix::zeros(d, d);
    for k in 0..d {
        let w = 1.0 / (s[k] * s[k]);
        for a in 0..d {
            for b in 0..d {
                inv[(a, b)] += w * v_t[(k, a)] * v_t[(k, b)] / (norms[a] * norms[b]);
            }
        }
    }
    Ok((inv, condition_number))
}

/// The simulation-error problem on fixed segments.
struct Problem<'a> {
    segments: &'a [Segment<'a>],
    structure: ModelStructure,
    signals: Vec<Vec<f64>>,
    /// The friction input column w of each segment (from the measured output, fixed), if any.
    friction: Vec<Option<FrictionInput>>,
    rows: usize,
}

impl SimulationError for Problem<'_> {
    fn evaluate(
        &self,
        theta: &[f64],
        jacobian: bool,
    ) -> Option<(DVector<f64>, Option<DMatrix<f64>>)> {
        Problem::evaluate(self, theta, jacobian)
    }
}

impl<'a> Problem<'a> {
    fn new(segments: &'a [Segment<'a>], structure: ModelStructure, sample_time_s: f64) -> Self {
        let sign = CoulombSign::Measured {
            period_samples: mode_period_samples(sample_time_s),
        };
        let signals = segments
            .iter()
            .map(|s| regressed_signal(s.output_counts, structure.variant))
            .collect();
        let friction = segments
            .iter()
            .map(|s| FrictionInput::new(structure.friction, s.output_counts, sign))
            .collect();
        let first = structure.first_row();
        let rows = segments.iter().map(|s| s.len().saturating_sub(first)).sum();
        Problem {
            segments,
            structure,
            signals,
            friction,
            rows,
        }
    }

    /// Residuals y − ŷ over the rows and, if asked, the Jacobian ∂ŷ/∂θ; `None` on overflow.
    fn evaluate(
        &self,
        theta: &[f64],
        jacobian: bool,
    ) -> Option<(DVector<f64>, Option<DMatrix<f64>>)> {
        let na = self.structure.fitted_denominator_terms();
        let nb = self.structure.input_terms;
        let nk = self.structure.input_delay;
        let d = theta.len();
        let first = self.structure.first_row();
        let integrate = self.structure.variant == Variant::IntegratorImposed;
        let (a, rest) = theta.split_at(na);
        let (b, c) = rest.split_at(nb);
        let f = c.first().copied().unwrap_or(0.0);
        let mut r = DVector::zeros(self.rows);
        let mut jm = jacobian.then(|| DMatrix::zeros(self.rows, d));
        let mut row = 0;
        for ((seg, signal), friction) in self.segments.iter().zip(&self.signals).zip(&self.friction)
        {
            let mut friction = friction.clone();
            let n = seg.len();
            let mut s_hat = signal.clone();
            // Sensitivities of ŝ (row-major n × d) and their running sums for ŷ.
            let mut sens = vec![0.0; if jacobian { n * d } else { 0 }];
            let mut sum = vec![0.0; if jacobian { d } else { 0 }];
            let mut y_hat = seg.output_counts.get(first - 1).copied().unwrap_or(0.0);
            for k in first..n {
                let mut v = 0.0;
                for i in 0..na {
                    v += a[i] * s_hat[k - 1 - i];
                }
                for (jb, bj) in b.iter().enumerate() {
                    v += bj * seg.input_v[k - nk - jb];
                }
                let previous = s_hat[k - 1];
                let velocity = |x: f64| if integrate { x } else { x - previous };
                let phi_f = friction
                    .as_mut()
                    .map_or(0.0, |w| w.filtered(k, nk, b, f, v, velocity));
                v += f * phi_f;
                if !v.is_finite() || v.abs() > 1e15 {
                    return None;
                }
                if let Some(w) = friction.as_mut() {
                    w.settle(k, nk, velocity(v));
                }
                s_hat[k] = v;
                if jacobian {
                    let w = friction.as_ref();
                    let regressor = |p: usize| {
                        if p < na {
                            s_hat[k - 1 - p]
                        } else if p < na + nb {
                            let m = k - nk - (p - na);
                            seg.input_v[m] + f * w.map_or(0.0, |w| w.at(m))
                        } else {
                            phi_f
                        }
                    };
                    sensitivity_row(&mut sens, k, d, first, a, regressor);
                }
                let predicted = if integrate {
                    y_hat += v;
                    y_hat
                } else {
                    v
                };
                r[row] = seg.output_counts[k] - predicted;
                if let Some(jm) = jm.as_mut() {
                    jacobian_row(jm, row, &sens[k * d..(k + 1) * d], &mut sum, integrate);
                }
                row += 1;
            }
        }
        Some((r, jm))
    }
}

/// Row `row` of ∂ŷ/∂θ from the sensitivities `g` of ŝ at that sample: ŷ = ŝ, or (integrator
/// imposed) their running sum `sum`.
fn jacobian_row(jm: &mut DMatrix<f64>, row: usize, g: &[f64], sum: &mut [f64], integrate: bool) {
    for (p, g) in g.iter().enumerate() {
        jm[(row, p)] = if integrate {
            sum[p] += g;
            sum[p]
        } else {
            *g
        };
    }
}

/// Row k of the simulation's sensitivities (row-major, `d` per row):
/// ∂ŝ(k)/∂θ_p = φ_p(k) + Σᵢ aᵢ ∂ŝ(k−1−i)/∂θ_p, where φ_p is the regressor `regressor(p)` and
/// rows before `first` (initial conditions from data) have none.
#[inline]
fn sensitivity_row(
    sens: &mut [f64],
    k: usize,
    d: usize,
    first: usize,
    a: &[f64],
    regressor: impl Fn(usize) -> f64,
) {
    for p in 0..d {
        let mut g = regressor(p);
        for (i, ai) in a.iter().enumerate() {
            if k - 1 - i >= first {
                g += ai * sens[(k - 1 - i) * d + p];
            }
        }
        sens[k * d + p] = g;
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::identify::arx::fit_arx;
    use crate::identify::structure::{FrictionTerm, ImposedInputTerms};

    /// The exact Jacobian agrees with central finite differences of the residuals.
    #[test]
    fn jacobian_matches_finite_differences() {
        let u: Vec<f64> = (0..80)
            .map(|k| ((k * 37 % 11) as f64 - 5.0) / 5.0)
            .collect();
        let y: Vec<f64> = (0..80)
            .map(|k| (k as f64 * 0.3).sin() * 40.0 + k as f64)
            .collect();
        let seg = [Segment {
            experiment: "t",
            first_sample: 0,
            input_v: &u,
            output_counts: &y,
        }];
        let imposed = ModelStructure::integrator_imposed(3, ImposedInputTerms::SameAsOrder);
        for structure in [
            ModelStructure::free(3),
            imposed,
            imposed.with_friction(FrictionTerm::Offset),
            ModelStructure::free(2).with_friction(FrictionTerm::Coulomb),
        ] {
            let problem = Problem::new(&seg, structure, 0.04);
            let theta: Vec<f64> = (0..structure.parameters())
                .map(|i| 0.3 / (i + 1) as f64)
                .collect();
            assert_jacobian_matches(&problem, &theta, |_| 1e-6, 1e-5);
        }
    }

    /// The Jacobian of `problem` at `theta` against central differences with steps `h(p)`:
    /// within `tolerance` × (1 + |J|) (O(h²) truncation and rounding).
    pub(crate) fn assert_jacobian_matches(
        problem: &impl SimulationError,
        theta: &[f64],
        h: impl Fn(usize) -> f64,
        tolerance: f64,
    ) {
        let (_, j) = problem.evaluate(theta, true).unwrap();
        let j = j.unwrap();
        for p in 0..theta.len() {
            let (mut plus, mut minus) = (theta.to_vec(), theta.to_vec());
            plus[p] += h(p);
            minus[p] -= h(p);
            let (rp, _) = problem.evaluate(&plus, false).unwrap();
            let (rm, _) = problem.evaluate(&minus, false).unwrap();
            for row in 0..rp.len() {
                // r = y − ŷ, so ∂ŷ/∂θ = −∂r/∂θ.
                let fd = -(rp[row] - rm[row]) / (2.0 * h(p));
                let scale = 1.0 + j[(row, p)].abs();
                assert!(
                    (fd - j[(row, p)]).abs() < tolerance * scale,
                    "parameter {p}, row {row}: {fd} vs {}",
                    j[(row, p)]
                );
            }
        }
    }

    /// On noise-free data the ARX estimate is already the OE optimum (zero error).
    #[test]
    fn noise_free_start_stays_put() {
        let g = crate::brief::g1_zoh(0.04).unwrap();
        let u: Vec<f64> = (0..150)
            .map(|k| if (k * 13) % 7 < 3 { 1.0 } else { -1.0 })
            .collect();
        let y = crate::lti::time_response::forced_response(&g, &u)
            .unwrap()
            .output;
        let seg = [Segment {
            experiment: "t",
            first_sample: 0,
            input_v: &u,
            output_counts: &y,
        }];
        let s = ModelStructure::integrator_imposed(2, ImposedInputTerms::SameAsOrder);
        let arx = fit_arx(&seg, &s, 0.04).unwrap();
        let oe = refine_output_error(&seg, &arx, 0.04, &OeOptions::default()).unwrap();
        let r = oe.refinement.as_ref().unwrap();
        assert!(r.initial_loss < 1e-12 && r.final_loss <= r.initial_loss);
        for (x, t) in oe.parameters().iter().zip(arx.parameters()) {
            assert!((x - t).abs() <= 1e-9 * t.abs());
        }
    }
}
