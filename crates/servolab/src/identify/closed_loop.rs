//! Identification from closed-loop data by the **indirect method**: the known controller and
//! the test signal, with G's own parameters.
//!
//! In a closed-loop experiment (the rig's `lab experiment --input closed-loop`) a known
//! controller D(z) acts on e = −y and an external signal r(k) is added to its command:
//! u(k) = clip(v(k) + r(k)), v = D(z) e, clipped to ± the command limit. r is the test signal,
//! plus D(z) applied to a reference when the controller makes the beam follow one
//! (D(z)(ref − y) = D(z)(−y) + D(z) ref, so both are the same loop). The measured u
//! is then a function of the measured y, so an open-loop simulation of a model on the measured u
//! (the *direct* method, as for open-loop data) weighs what the feedback hides: an integrating
//! plant simulated open loop over a record the feedback keeps near 0 drifts with the smallest
//! error in its gain, and the fit trades the dynamics for that drift.
//!
//! The indirect method fits the closed loop instead, from the signal that drives it:
//!
//! 1. the **test signal** is recovered from the data and the known controller,
//!    r(k) = u(k) − v(k) with v = D(z)(−y) run on the measured y ([`test_signal`]); a sample
//!    whose command sat at the limit cannot be recovered, and is an error;
//! 2. the **closed loop is simulated** with the model G(θ) of the structure (ARX form, the
//!    same parameters θ = [a, b, c] as the open-loop fits, so the result is G itself, not a
//!    closed-loop transfer function to be divided out): ŷ from the model's recursion on û,
//!    ê = −ŷ, v̂ = D(z) ê, û = clip(v̂ + r), initialized from the measured first samples;
//! 3. θ minimizes Σ (y(k) − ŷ(k))², by the Levenberg–Marquardt loop of output error
//!    ([`crate::identify::oe`]), started from the ARX (direct) estimate. The Jacobian is exact:
//!    the sensitivities of ŝ, ŷ, v̂ and û run through the loop like the signals
//!    (∂û = ∂v̂, zero where û is clipped).
//!
//! This parameterization of the closed loop by G's parameters (Ljung 1999, §13.5: "indirect
//! identification" with the controller known) gives G with the structure's order, where
//! dividing an identified closed loop T(z) by the controller would raise the order. The
//! friction term is that of open-loop output error: at the plant's input, through B(z), in
//! volts (an offset, or a Coulomb term with the sign of the measured velocity over one beam-mode
//! period, fixed before the fit; [`mod@crate::identify::input_friction`]).
//!
//! ```
//! use servolab::controller::Controller;
//! use servolab::identify::closed_loop::Feedback;
//! let hold = Feedback::KnownController { controller: Controller::Pd { b: -0.9, k: 0.02 }, command_limit_v: 4.0 };
//! assert!(hold.describe().contains("indirect"));
//! assert!(Feedback::OpenLoop.describe().contains("open loop"));
//! ```

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use crate::controller::{Controller, DifferenceEquation};
use crate::error::{Error, Result};
use crate::identify::input_friction::{CoulombSign, FrictionInput, mode_period_samples};
use crate::identify::model::{FittedModel, regressed_signal};
use crate::identify::oe::{OeOptions, SimulationError, minimize_simulation_error};
use crate::identify::structure::{ModelStructure, Segment, Variant};

/// How the data were taken, and so how output error treats them.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Feedback {
    /// Open-loop data: output error simulates the model on the measured input.
    #[default]
    OpenLoop,
    /// The data were taken with `controller` holding the beam at 0 (e = −y) and the test
    /// signal added to its command, clipped to ±`command_limit_v`: output error simulates the
    /// closed loop (the indirect method, module doc).
    KnownController {
        /// D(z), V per count.
        controller: Controller,
        /// The command limit, ± V.
        command_limit_v: f64,
    },
}

impl Feedback {
    /// The method in words, for the text, the JSON and the report.
    pub fn describe(&self) -> String {
        match self {
            Feedback::OpenLoop => "open loop: output error simulates each model on the \
                                   measured input"
                .into(),
            Feedback::KnownController {
                controller,
                command_limit_v,
            } => format!(
                "closed loop, indirect method: the test signal is recovered from the data and \
                 the known controller D(z) = {} ({}) with e = -y and the command clipped to \
                 ±{command_limit_v} V, and output error simulates each model inside that loop \
                 (ARX fits are direct: least squares on the measured u and y)",
                controller.kind().formula(),
                controller
                    .parameters()
                    .iter()
                    .map(|(n, v)| format!("{n} = {v}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        }
    }
}

/// The test signal r(k) = u(k) − v(k) of `segment`, v = D(z)(−y) on the measured y (module doc).
///
/// Fails when a command sits at the limit (it was clipped: r cannot be recovered there).
pub fn test_signal(
    segment: &Segment<'_>,
    controller: &DifferenceEquation,
    command_limit_v: f64,
) -> Result<Vec<f64>> {
    let (u, y) = (segment.input_v, segment.output_counts);
    let error: Vec<f64> = y.iter().map(|y| -y).collect();
    let v = run_controller(controller, &error);
    if let Some(k) = u.iter().position(|u| u.abs() >= command_limit_v) {
        return Err(Error::InvalidModelStructure {
            reason: format!(
                "the command of '{}' sits at the limit ±{command_limit_v} V at sample {}: the \
                 test signal cannot be recovered where the command was clipped; repeat the \
                 experiment with a smaller test signal, or identify it as open-loop data",
                segment.experiment,
                segment.first_sample + k
            ),
        });
    }
    Ok(u.iter().zip(&v).map(|(u, v)| u - v).collect())
}

/// Checks that the test signal of every segment can be recovered (nothing to check in open loop).
pub fn check_recoverable(segments: &[Segment<'_>], feedback: &Feedback) -> Result<()> {
    if let Feedback::KnownController {
        controller,
        command_limit_v,
    } = feedback
    {
        let d = controller.difference_equation();
        for segment in segments {
            test_signal(segment, &d, *command_limit_v)?;
        }
    }
    Ok(())
}

/// v(k) = Σ bᵢ e(k − i) − Σ aᵢ v(k − i) from rest.
fn run_controller(d: &DifferenceEquation, e: &[f64]) -> Vec<f64> {
    let mut v = vec![0.0; e.len()];
    for k in 0..e.len() {
        v[k] = controller_step(d, e, &v, k);
    }
    v
}

/// One step of the controller's recursion at k (past values before 0 are 0).
fn controller_step(d: &DifferenceEquation, e: &[f64], v: &[f64], k: usize) -> f64 {
    let mut out = 0.0;
    for (i, b) in d.b.iter().enumerate().filter(|(i, _)| *i <= k) {
        out += b * e[k - i];
    }
    for (i, a) in d.a.iter().enumerate().filter(|(i, _)| *i < k) {
        out -= a * v[k - 1 - i];
    }
    out
}

/// Output-error refinement of `start` (an ARX fit of the same segments) as `feedback` asks: on
/// the measured input ([`crate::identify::refine_output_error`]), or on the closed loop of the
/// known controller (the indirect method, module doc).
///
/// Fails like [`crate::identify::refine_output_error`], and on closed-loop data when a test
/// signal cannot be recovered ([`test_signal`]).
pub fn refine(
    segments: &[Segment<'_>],
    start: &FittedModel,
    feedback: &Feedback,
    sample_time_s: f64,
    options: &OeOptions,
) -> Result<FittedModel> {
    match *feedback {
        Feedback::OpenLoop => {
            crate::identify::refine_output_error(segments, start, sample_time_s, options)
        }
        Feedback::KnownController {
            controller,
            command_limit_v,
        } => {
            let problem = LoopProblem::new(
                segments,
                start.structure,
                controller,
                command_limit_v,
                sample_time_s,
            )?;
            minimize_simulation_error(&problem, start, sample_time_s, options)
        }
    }
}

/// One segment of the closed-loop problem.
struct LoopSegment<'a> {
    segment: &'a Segment<'a>,
    /// The regressed signal (y or Δy) from data, for the first samples.
    signal: Vec<f64>,
    /// The recovered test signal.
    test: Vec<f64>,
    /// The controller output v on the measured y (for the first samples).
    measured_v: Vec<f64>,
    /// The friction input column, if any.
    friction: Option<FrictionInput>,
}

/// The closed-loop simulation-error problem.
struct LoopProblem<'a> {
    segments: Vec<LoopSegment<'a>>,
    structure: ModelStructure,
    controller: DifferenceEquation,
    limit_v: f64,
    rows: usize,
}

impl<'a> LoopProblem<'a> {
    fn new(
        segments: &'a [Segment<'a>],
        structure: ModelStructure,
        controller: Controller,
        limit_v: f64,
        sample_time_s: f64,
    ) -> Result<Self> {
        let controller = controller.difference_equation();
        let sign = CoulombSign::Measured {
            period_samples: mode_period_samples(sample_time_s),
        };
        let first = structure.first_row();
        let mut out = Vec::with_capacity(segments.len());
        for segment in segments {
            let test = test_signal(segment, &controller, limit_v)?;
            let error: Vec<f64> = segment.output_counts.iter().map(|y| -y).collect();
            out.push(LoopSegment {
                segment,
                signal: regressed_signal(segment.output_counts, structure.variant),
                test,
                measured_v: run_controller(&controller, &error),
                friction: FrictionInput::new(structure.friction, segment.output_counts, sign),
            });
        }
        let rows = segments.iter().map(|s| s.len().saturating_sub(first)).sum();
        Ok(LoopProblem {
            segments: out,
            structure,
            controller,
            limit_v,
            rows,
        })
    }
}

/// The simulated signals of one segment and their sensitivities (row-major, d per sample).
struct LoopState {
    s: Vec<f64>,
    y: Vec<f64>,
    e: Vec<f64>,
    v: Vec<f64>,
    u: Vec<f64>,
    ds: Vec<f64>,
    dy: Vec<f64>,
    dv: Vec<f64>,
    du: Vec<f64>,
}

impl SimulationError for LoopProblem<'_> {
    fn evaluate(
        &self,
        theta: &[f64],
        jacobian: bool,
    ) -> Option<(DVector<f64>, Option<DMatrix<f64>>)> {
        let d = theta.len();
        let first = self.structure.first_row();
        let mut r = DVector::zeros(self.rows);
        let mut jm = jacobian.then(|| DMatrix::zeros(self.rows, d));
        let mut row = 0;
        for seg in &self.segments {
            let state = self.simulate(seg, theta, jacobian)?;
            for k in first..seg.segment.len() {
                r[row] = seg.segment.output_counts[k] - state.y[k];
                if let Some(jm) = jm.as_mut() {
                    for p in 0..d {
                        jm[(row, p)] = state.dy[k * d + p];
                    }
                }
                row += 1;
            }
        }
        Some((r, jm))
    }
}

impl LoopProblem<'_> {
    /// The closed loop of the module doc on one segment; `None` on overflow.
    fn simulate(&self, seg: &LoopSegment<'_>, theta: &[f64], jacobian: bool) -> Option<LoopState> {
        let s = &self.structure;
        let (na, nb, nk) = (s.fitted_denominator_terms(), s.input_terms, s.input_delay);
        let (a, rest) = theta.split_at(na);
        let (b, c) = rest.split_at(nb);
        let (n, d) = (seg.segment.len(), if jacobian { theta.len() } else { 0 });
        let first = s.first_row();
        let integrate = s.variant == Variant::IntegratorImposed;
        let y_data = seg.segment.output_counts;
        let mut st = LoopState {
            s: seg.signal.clone(),
            y: y_data.to_vec(),
            e: y_data.iter().map(|y| -y).collect(),
            v: seg.measured_v.clone(),
            u: seg.segment.input_v.to_vec(),
            ds: vec![0.0; n * d],
            dy: vec![0.0; n * d],
            dv: vec![0.0; n * d],
            du: vec![0.0; n * d],
        };
        let f = c.first().copied().unwrap_or(0.0);
        let mut friction = seg.friction.clone();
        let mut phi = vec![0.0; d];
        for k in first..n {
            let mut x = 0.0;
            for (i, ai) in a.iter().enumerate() {
                x += ai * st.s[k - 1 - i];
            }
            for (j, bj) in b.iter().enumerate() {
                x += bj * st.u[k - nk - j];
            }
            let previous = st.s[k - 1];
            let velocity = |x: f64| if integrate { x } else { x - previous };
            let phi_f = friction
                .as_mut()
                .map_or(0.0, |w| w.filtered(k, nk, b, f, x, velocity));
            x += f * phi_f;
            if !x.is_finite() || x.abs() > 1e15 {
                return None;
            }
            if let Some(w) = friction.as_mut() {
                w.settle(k, nk, velocity(x));
            }
            st.s[k] = x;
            st.y[k] = if integrate { st.y[k - 1] + x } else { x };
            st.e[k] = -st.y[k];
            st.v[k] = controller_step(&self.controller, &st.e, &st.v, k);
            let command = st.v[k] + seg.test[k];
            st.u[k] = command.clamp(-self.limit_v, self.limit_v);
            if jacobian {
                // The regressors: past ŝ, the input with its friction (ũ = û + f·w), and φ_f.
                for (p, value) in phi.iter_mut().enumerate() {
                    *value = if p < na {
                        st.s[k - 1 - p]
                    } else if p < na + nb {
                        let m = k - nk - (p - na);
                        st.u[m] + f * friction.as_ref().map_or(0.0, |w| w.at(m))
                    } else {
                        phi_f
                    };
                }
                self.sensitivities(&mut st, k, (a, b), &phi, first, integrate, command);
            }
        }
        Some(st)
    }

    /// The sensitivities at sample k (module doc, step 3), from the regressors `phi`.
    #[allow(clippy::too_many_arguments)]
    fn sensitivities(
        &self,
        st: &mut LoopState,
        k: usize,
        (a, b): (&[f64], &[f64]),
        phi: &[f64],
        first: usize,
        integrate: bool,
        command: f64,
    ) {
        let nk = self.structure.input_delay;
        let d = phi.len();
        let clipped = command.abs() > self.limit_v;
        // The sample k − lag when it is simulated (before `first` the data set it: no sensitivity).
        let live = |lag: usize| k.checked_sub(lag).filter(|j| *j >= first);
        for (p, &regressor) in phi.iter().enumerate() {
            let mut g = regressor;
            for (i, ai) in a.iter().enumerate() {
                if let Some(j) = live(1 + i) {
                    g += ai * st.ds[j * d + p];
                }
            }
            for (jb, bj) in b.iter().enumerate() {
                if let Some(j) = live(nk + jb) {
                    g += bj * st.du[j * d + p];
                }
            }
            st.ds[k * d + p] = g;
            let dy = match live(1) {
                Some(j) if integrate => st.dy[j * d + p] + g,
                _ => g,
            };
            st.dy[k * d + p] = dy;
            let mut dv = 0.0;
            for (i, bi) in self.controller.b.iter().enumerate() {
                if let Some(j) = live(i) {
                    dv -= bi * st.dy[j * d + p];
                }
            }
            for (i, ai) in self.controller.a.iter().enumerate() {
                if let Some(j) = live(1 + i) {
                    dv -= ai * st.dv[j * d + p];
                }
            }
            st.dv[k * d + p] = dv;
            st.du[k * d + p] = if clipped { 0.0 } else { dv };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::identify::arx::fit_arx;
    use crate::identify::oe::tests::assert_jacobian_matches;
    use crate::identify::structure::{FrictionTerm, ImposedInputTerms};

    const PD: Controller = Controller::Pd { b: -0.9, k: 0.02 };

    /// Closed-loop data from an exact ARX plant G held by the PD, with test signal `r`.
    fn closed_loop_data(
        structure: ModelStructure,
        theta: &[f64],
        r: &[f64],
    ) -> (Vec<f64>, Vec<f64>) {
        let seg_u = vec![0.0; r.len()];
        let seg_y = vec![0.0; r.len()];
        let segment = Segment {
            experiment: "t",
            first_sample: 0,
            input_v: &seg_u,
            output_counts: &seg_y,
        };
        let controller = PD.difference_equation();
        let seg = LoopSegment {
            segment: &segment,
            signal: vec![0.0; r.len()],
            test: r.to_vec(),
            measured_v: vec![0.0; r.len()],
            friction: FrictionInput::new(
                structure.friction,
                &seg_y,
                CoulombSign::Measured {
                    period_samples: mode_period_samples(0.04),
                },
            ),
        };
        let problem = LoopProblem {
            segments: Vec::new(),
            structure,
            controller,
            limit_v: 4.0,
            rows: 0,
        };
        let st = problem.simulate(&seg, theta, false).unwrap();
        (st.u, st.y)
    }

    fn test_input(n: usize) -> Vec<f64> {
        (0..n)
            .map(|k| if (k * 7919) % 13 < 6 { 1.0 } else { -1.0 })
            .collect()
    }

    /// The recovered test signal is the one that drove the loop, and a clipped sample is an error.
    #[test]
    fn test_signal_is_recovered_exactly() {
        let structure = ModelStructure::integrator_imposed(2, ImposedInputTerms::SameAsOrder);
        let r = test_input(200);
        let (u, y) = closed_loop_data(structure, &[0.984, 5.13, 5.11], &r);
        let seg = Segment {
            experiment: "t",
            first_sample: 0,
            input_v: &u,
            output_counts: &y,
        };
        let got = test_signal(&seg, &PD.difference_equation(), 4.0).unwrap();
        // From sample `first` on the loop ran on the model; before it u = 0, y = 0: r = 0 there.
        for k in structure.first_row()..200 {
            assert!((got[k] - r[k]).abs() < 1e-12, "{k}: {} vs {}", got[k], r[k]);
        }
        let err = test_signal(&seg, &PD.difference_equation(), 0.5).unwrap_err();
        assert!(err.to_string().contains("sits at the limit"), "{err}");
    }

    /// The exact Jacobian agrees with central finite differences of the residuals.
    #[test]
    fn jacobian_matches_finite_differences() {
        let r = test_input(120);
        let imposed = ModelStructure::integrator_imposed(2, ImposedInputTerms::SameAsOrder);
        for (structure, truth) in [
            (imposed, vec![0.98, 5.0, 5.0]),
            (
                imposed.with_friction(FrictionTerm::Coulomb),
                vec![0.98, 5.0, 5.0, -0.15],
            ),
            (ModelStructure::free(2), vec![1.98, -0.98, 5.0, 5.0]),
        ] {
            let (u, y) = closed_loop_data(structure, &truth, &r);
            let y: Vec<f64> = y.iter().map(|y| y.round()).collect();
            let seg = [Segment {
                experiment: "t",
                first_sample: 0,
                input_v: &u,
                output_counts: &y,
            }];
            let problem = LoopProblem::new(&seg, structure, PD, 4.0, 0.04).unwrap();
            let theta: Vec<f64> = truth.iter().map(|t| t * 1.0005).collect();
            assert_jacobian_matches(&problem, &theta, |p| 1e-6 * theta[p].abs().max(1e-3), 1e-4);
        }
    }

    /// On noise-free closed-loop data of an exact model, the indirect fit recovers the
    /// model's parameters from a perturbed start.
    #[test]
    fn indirect_fit_recovers_the_plant() {
        let structure = ModelStructure::integrator_imposed(2, ImposedInputTerms::SameAsOrder);
        let truth = [0.984, 5.13, 5.11];
        let r = test_input(501);
        let (u, y) = closed_loop_data(structure, &truth, &r);
        let seg = [Segment {
            experiment: "t",
            first_sample: 0,
            input_v: &u,
            output_counts: &y,
        }];
        let mut start = fit_arx(&seg, &structure, 0.04).unwrap();
        // The ARX fit of exact data is exact: start the refinement away from it.
        start.a[0] *= 0.999;
        start.b[0] *= 1.05;
        start.b[1] *= 0.95;
        let feedback = Feedback::KnownController {
            controller: PD,
            command_limit_v: 4.0,
        };
        let fit = refine(&seg, &start, &feedback, 0.04, &OeOptions::default()).unwrap();
        for (x, t) in fit.parameters().iter().zip(truth) {
            assert!((x / t - 1.0).abs() < 1e-9, "{x} vs {t}");
        }
    }
}
