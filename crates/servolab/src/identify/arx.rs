//! ARX least squares in `docs/domain.md`'s sign convention, with covariance and the MATLAB criteria.
//!
//! [`fit_arx`] (MATLAB `arx`) stacks the regression rows of every segment (k = first row … N−1
//! of each, so no row straddles two experiments), scales each column to unit 2-norm and solves by
//! Householder QR of the augmented matrix `[Φ D⁻¹ | Y] = Q R`, as Ljung (1999, §10.1) and Octave's
//! `arx` do. The residual sum of squares is R's last diagonal element squared; the parameters follow
//! by back substitution in the small triangle R₁ (d × d), whose SVD gives the singular values for
//! the rank check and the covariance, so the condition number reported is that of the column-scaled regression Φ D⁻¹ (independent of units: counts vs volts).
//! The normal equations are never formed: at order 6 on this data they would square a condition
//! number of ~10⁴ and lose about eight digits.
//!
//! A structure with a friction term ([`crate::identify::FrictionTerm`]) has one more column,
//! w(k) (1, or the Coulomb sign), estimated jointly with the dynamics like any other.
//!
//! A regression whose scaled condition number exceeds 1/[`RANK_TOLERANCE`] (or with an identically
//! zero column) is rank-deficient: the error names the dependent columns, read off the right
//! singular vector of the smallest singular value.
//!
//! Figures, with N the number of regression rows and d the number of parameters (the definitions
//! of MATLAB's System Identification Toolbox, single output):
//!
//! | figure | definition |
//! | --- | --- |
//! | loss V | (1/N) Σ ε(k)², the mean squared one-step error (simulation error for OE) |
//! | noise variance λ | N V / (N − d), the unbiased estimate |
//! | covariance | λ (ΦᵀΦ)⁻¹, computed as λ D⁻¹ V_R S⁻² V_Rᵀ D⁻¹ from the SVD of R₁ |
//! | FPE | V (1 + d/N) / (1 − d/N) |
//! | AIC | N ln V + 2d + N (ln 2π + 1) (MATLAB's raw AIC) |
//! | BIC | N ln V + d ln N + N (ln 2π + 1) (Schwarz; MDL orders models the same way) |
//!
//! AIC and BIC are `None` for an exact fit (V = 0: the logarithm is −∞).
//!
//! ```
//! use servolab::identify::{fit_arx, ModelStructure, Segment};
//! use servolab::lti::{time_response::forced_response, TransferFunction};
//! // Noise-free data from y(k) = 1.5 y(k-1) - 0.5 y(k-2) + 0.2 u(k-1) + 0.1 u(k-2).
//! let g = TransferFunction::from_arx(&[1.5, -0.5], &[0.2, 0.1], 0.04).unwrap();
//! let u: Vec<f64> = (0..60).map(|k| if (k * 7) % 5 < 2 { 1.0 } else { -1.0 }).collect();
//! let y = forced_response(&g, &u).unwrap().output;
//! let segment = Segment { experiment: "demo", first_sample: 0, input_v: &u, output_counts: &y };
//! let fit = fit_arx(&[segment], &ModelStructure::free(2), 0.04).unwrap();
//! assert!((fit.a[0] - 1.5).abs() < 1e-12 && (fit.b[1] - 0.1).abs() < 1e-12);
//! ```

use nalgebra::DMatrix;

use crate::error::{Error, Result};
use crate::identify::model::{Criteria, FittedModel, regressed_signal};
use crate::identify::structure::{
    Method, ModelStructure, Segment, describe_segments, regression_rows,
};

/// Columns are dependent when the smallest singular value of the scaled regression is below this
/// fraction of the largest (the solution would carry fewer than ~6 correct digits).
pub const RANK_TOLERANCE: f64 = 1e-10;

/// A regression whose scaled condition number exceeds this is flagged as ill-conditioned.
pub const ILL_CONDITIONED: f64 = 1e6;

/// Estimates an ARX model of `structure` on `segments` by QR least squares (MATLAB `arx`).
///
/// Errors: an invalid structure, too few rows (fewer than 2d), or a rank-deficient regression
/// (the error names the columns).
#[doc(alias = "arx")]
pub fn fit_arx(
    segments: &[Segment<'_>],
    structure: &ModelStructure,
    sample_time_s: f64,
) -> Result<FittedModel> {
    structure.validate()?;
    let d = structure.parameters();
    let rows = regression_rows(segments, structure);
    let data = describe_segments(segments);
    let model = format!(
        "{} ({})",
        structure.label(Method::Arx),
        structure.describe()
    );
    if rows < 2 * d {
        return Err(Error::TooFewSamples {
            model,
            data,
            parameters: d,
            rows,
            needed: 2 * d,
        });
    }
    let names = structure.column_names();
    let mut m = build_regression(segments, structure, rows);
    check_constant_input(segments, structure, &names, &model, &data)?;
    let norms = scale_columns(&mut m, rows, d, &names, &model, &data)?;
    let r = DMatrix::from_vec(rows, d + 1, m).qr().r();
    let sse = r[(d, d)] * r[(d, d)];
    let r1 = r.view((0, 0), (d, d)).into_owned();
    let r2 = r.view((0, d), (d, 1)).into_owned();
    let svd = r1.clone().svd(false, true);
    let Some(v_t) = &svd.v_t else {
        return Err(Error::Numerical {
            operation: "ARX least squares".into(),
            reason: "the SVD did not return singular vectors".into(),
        });
    };
    let s = &svd.singular_values;
    let (s_max, s_min) = (s.max(), s.min());
    let condition_number = s_max / s_min;
    if s_min.is_nan() || s_min <= RANK_TOLERANCE * s_max {
        let k_min = s.imin();
        let null: Vec<f64> = v_t.row(k_min).iter().copied().collect();
        return Err(rank_deficient(
            &model,
            &data,
            &names,
            &null,
            condition_number,
        ));
    }
    // θ_s = R₁⁻¹ R₂ by back substitution (R₁ is well conditioned here), then θ = D⁻¹ θ_s.
    let theta_s = r1
        .solve_upper_triangular(&r2)
        .ok_or_else(|| rank_deficient(&model, &data, &names, &[], condition_number))?;
    let theta: Vec<f64> = (0..d).map(|i| theta_s[i] / norms[i]).collect();
    let criteria = Criteria::new(sse, rows, d, condition_number);
    // cov = λ D⁻¹ V S⁻² Vᵀ D⁻¹
    let mut cov = DMatrix::zeros(d, d);
    for k in 0..d {
        let vk = v_t.row(k);
        let w = criteria.noise_variance / (s[k] * s[k]);
        for i in 0..d {
            for j in 0..d {
                cov[(i, j)] += w * vk[i] * vk[j] / (norms[i] * norms[j]);
            }
        }
    }
    FittedModel::from_parameters(
        Method::Arx,
        *structure,
        &theta,
        &cov,
        criteria,
        sample_time_s,
    )
}

/// The augmented matrix `[Φ | Y]`, rows × (d + 1), column-major, filled column by column.
fn build_regression(segments: &[Segment<'_>], structure: &ModelStructure, rows: usize) -> Vec<f64> {
    let na = structure.fitted_denominator_terms();
    let nb = structure.input_terms;
    let nk = structure.input_delay;
    let first = structure.first_row();
    let signals: Vec<Vec<f64>> = segments
        .iter()
        .map(|s| regressed_signal(s.output_counts, structure.variant))
        .collect();
    let outputs: Vec<&[f64]> = signals.iter().map(Vec::as_slice).collect();
    let inputs: Vec<&[f64]> = segments.iter().map(|s| s.input_v).collect();
    let mut m = Vec::with_capacity(rows * (na + nb + 1));
    // The column of lag `lag`: x(k − lag) for the rows k = first … len − 1 of each segment.
    let mut push = |sources: &[&[f64]], lag: usize| {
        for x in sources {
            if x.len() > first {
                m.extend_from_slice(&x[first - lag..x.len() - lag]);
            }
        }
    };
    for i in 1..=na {
        push(&outputs, i);
    }
    for j in 0..nb {
        push(&inputs, nk + j);
    }
    let friction: Vec<Vec<f64>> = segments
        .iter()
        .filter_map(|s| structure.friction.regressor(s.output_counts))
        .collect();
    if !friction.is_empty() {
        let columns: Vec<&[f64]> = friction.iter().map(Vec::as_slice).collect();
        push(&columns, 0);
    }
    push(&outputs, 0);
    m
}

/// A constant input excites nothing: name the input columns and say so.
fn check_constant_input(
    segments: &[Segment<'_>],
    structure: &ModelStructure,
    names: &[String],
    model: &str,
    data: &str,
) -> Result<()> {
    let first = structure.first_row();
    let lowest = first - structure.input_delay - (structure.input_terms - 1);
    let mut used = segments
        .iter()
        .filter(|s| s.len() > first)
        .flat_map(|s| s.input_v[lowest..s.len() - structure.input_delay].iter());
    let Some(&u0) = used.next() else {
        return Ok(());
    };
    if used.all(|&u| u == u0) {
        let na = structure.fitted_denominator_terms();
        return Err(Error::RankDeficientRegression {
            model: model.into(),
            data: data.into(),
            columns: names[na..na + structure.input_terms].join(", "),
            condition_number: f64::INFINITY,
            hint: format!(
                "The input is constant ({u0} V) over the estimation samples and excites no \
                 dynamics: estimate on an experiment with a varying input (binary or normal)."
            ),
        });
    }
    Ok(())
}

/// Divides each of the first d columns by its 2-norm; a zero column is an error naming it.
fn scale_columns(
    m: &mut [f64],
    rows: usize,
    d: usize,
    names: &[String],
    model: &str,
    data: &str,
) -> Result<Vec<f64>> {
    let mut norms = Vec::with_capacity(d);
    for j in 0..d {
        let column = &mut m[j * rows..(j + 1) * rows];
        let norm = column.iter().map(|x| x * x).sum::<f64>().sqrt();
        if norm == 0.0 || !norm.is_finite() {
            let hint = if names[j].starts_with('u') {
                "The input is zero over the estimation samples: estimate on an experiment that \
                 drives the motor (binary or normal)."
            } else {
                "The output does not change over the estimation samples: check that the data \
                 holds the encoder counts of a moving motor."
            };
            return Err(Error::RankDeficientRegression {
                model: model.into(),
                data: data.into(),
                columns: format!("{} (identically zero)", names[j]),
                condition_number: f64::INFINITY,
                hint: hint.into(),
            });
        }
        column.iter_mut().for_each(|x| *x /= norm);
        norms.push(norm);
    }
    Ok(norms)
}

fn rank_deficient(
    model: &str,
    data: &str,
    names: &[String],
    null: &[f64],
    condition_number: f64,
) -> Error {
    let biggest = null.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    let columns: Vec<&str> = names
        .iter()
        .zip(null)
        .filter(|(_, v)| v.abs() >= 0.1 * biggest)
        .map(|(n, _)| n.as_str())
        .collect();
    Error::RankDeficientRegression {
        model: model.into(),
        data: data.into(),
        columns: columns.join(", "),
        condition_number,
        hint: "The input does not excite this many parameters, or the data are noise-free from a \
               lower-order system: use a lower order or a richer input."
            .into(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::identify::structure::ImposedInputTerms;
    use crate::lti::TransferFunction;
    use crate::lti::time_response::forced_response;

    fn binary(n: usize) -> Vec<f64> {
        // A deterministic ±1 sequence with irregular switching (a 7-bit LFSR).
        let mut state = 0x5Bu8;
        (0..n)
            .map(|_| {
                let bit = ((state >> 6) ^ (state >> 5)) & 1;
                state = ((state << 1) | bit) & 0x7F;
                if bit == 1 { 1.0 } else { -1.0 }
            })
            .collect()
    }

    fn segment<'a>(u: &'a [f64], y: &'a [f64]) -> Segment<'a> {
        Segment {
            experiment: "test",
            first_sample: 0,
            input_v: u,
            output_counts: y,
        }
    }

    #[test]
    fn imposed_fit_recovers_exact_integrator_model() {
        let g = crate::brief::g1_zoh(0.04).unwrap();
        let u = binary(200);
        let y = forced_response(&g, &u).unwrap().output;
        let s = ModelStructure::integrator_imposed(2, ImposedInputTerms::SameAsOrder);
        let fit = fit_arx(&[segment(&u, &y)], &s, 0.04).unwrap();
        let (a_true, b_true) = g.to_arx().unwrap();
        let (a, b) = fit.plant.to_arx().unwrap();
        for (x, t) in a.iter().zip(&a_true).chain(b.iter().zip(&b_true)) {
            assert!((x - t).abs() <= 1e-9 * t.abs(), "{x} vs {t}");
        }
    }

    #[test]
    fn criteria_follow_their_definitions() {
        // sse = 20 over N = 100 rows, d = 4: V = 0.2, FPE = 0.2·1.04/0.96.
        let c = Criteria::new(20.0, 100, 4, 1.0);
        assert!((c.loss - 0.2).abs() < 1e-15);
        assert!((c.fpe - 0.2 * 1.04 / 0.96).abs() < 1e-15);
        assert!((c.noise_variance - 20.0 / 96.0).abs() < 1e-15);
        let base = 100.0 * (0.2f64).ln() + 100.0 * ((2.0 * std::f64::consts::PI).ln() + 1.0);
        assert!((c.aic.unwrap() - (base + 8.0)).abs() < 1e-12);
        assert!((c.bic.unwrap() - (base + 4.0 * 100f64.ln())).abs() < 1e-12);
        assert_eq!(Criteria::new(0.0, 100, 4, 1.0).aic, None);
    }

    #[test]
    fn rank_deficiency_names_the_columns() {
        let g = crate::brief::g1_zoh(0.04).unwrap();
        let u = binary(200);
        let y = forced_response(&g, &u).unwrap().output;
        // Noise-free data from an order-2 system fitted at order 3: dependent columns.
        let err = fit_arx(&[segment(&u, &y)], &ModelStructure::free(3), 0.04).unwrap_err();
        assert!(
            matches!(err, Error::RankDeficientRegression { .. }),
            "{err}"
        );
        let zero = vec![0.0; 200];
        let err = fit_arx(&[segment(&zero, &y)], &ModelStructure::free(2), 0.04).unwrap_err();
        assert!(err.to_string().contains("u(k-1), u(k-2)"), "{err}");
        let ones = vec![1.5; 200];
        let err = fit_arx(&[segment(&ones, &y)], &ModelStructure::free(1), 0.04).unwrap_err();
        assert!(err.to_string().contains("constant (1.5 V)"), "{err}");
        let flat = vec![3.0; 200];
        let s = ModelStructure::integrator_imposed(2, ImposedInputTerms::SameAsOrder);
        let err = fit_arx(&[segment(&u, &flat)], &s, 0.04).unwrap_err();
        assert!(
            err.to_string().contains("Δy(k-1) (identically zero)"),
            "{err}"
        );
        let err = fit_arx(
            &[segment(&u[..12], &y[..12])],
            &ModelStructure::free(4),
            0.04,
        )
        .unwrap_err();
        assert!(
            matches!(
                err,
                Error::TooFewSamples {
                    rows: 8,
                    needed: 16,
                    ..
                }
            ),
            "{err}"
        );
    }

    #[test]
    fn rows_never_straddle_segments() {
        // Two experiments of the same system, each from rest. As two segments the data satisfy
        // the model exactly; glued into one, the rows at the junction mix the experiments.
        let g = TransferFunction::from_arx(&[1.2, -0.5], &[0.3, 0.2], 0.04).unwrap();
        let u1 = binary(80);
        let u2: Vec<f64> = binary(160)[40..].to_vec();
        let y1 = forced_response(&g, &u1).unwrap().output;
        let y2 = forced_response(&g, &u2).unwrap().output;
        let two = fit_arx(
            &[segment(&u1, &y1), segment(&u2, &y2)],
            &ModelStructure::free(2),
            0.04,
        )
        .unwrap();
        assert_eq!(two.criteria.rows, 78 + 118);
        assert!(two.criteria.loss < 1e-20, "{}", two.criteria.loss);
        assert!((two.a[0] - 1.2).abs() < 1e-12 && (two.b[1] - 0.2).abs() < 1e-12);
        let u: Vec<f64> = u1.iter().chain(&u2).copied().collect();
        let y: Vec<f64> = y1.iter().chain(&y2).copied().collect();
        let glued = fit_arx(&[segment(&u, &y)], &ModelStructure::free(2), 0.04).unwrap();
        assert!(glued.criteria.loss > 1e-6, "{}", glued.criteria.loss);
    }
}
