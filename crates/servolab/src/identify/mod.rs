//! System identification: from experiment data to the lowest-order G(z) that is accurate, with
//! the evidence (MATLAB's `arx`, `compare`, `resid`, `selstruc` and `oe`).
//!
//! [`identify`] is the one entry point. For every order of [`IdentifyOptions::orders`] (default
//! 1 … 6) it fits, on the estimation data (default: the `binary` experiment),
//!
//! - a **free ARX** model (every pole estimated; the integrator lands near z = 1) and
//! - an **integrator-imposed** model (the pole at exactly z = 1, the rest fitted on Δy; n input
//!   terms by default, see [`ImposedInputTerms`]),
//!
//! each by QR least squares ([`fit_arx`]) and then refined by **output error** ([`refine_output_error`]),
//! so ARX and OE estimates stand side by side. Every model gets its coefficients with standard
//! deviations, loss, FPE, AIC, BIC and condition number ([`Criteria`]), poles and zeros, the DC
//! velocity gain and the continuous-time reading K/(s(τs + 1)) with any modes
//! ([`read_continuous`]), warnings ([`ModelWarning`]) and the physical checks
//! ([`physical_check`]); and it is validated on every experiment ([`validate()`]: prediction and
//! simulation fit, the differentiated comparison, the step comparison, residual tests). The rule
//! of [`select`] then recommends one model ([`RULE`]); [`IdentifyOptions::choice`] overrides it.
//! For the recommended structure the fit is also repeated on each other experiment and validated
//! on the rest ("the other ways round", [`CrossFit`]).
//!
//! Every model carries the friction term the data need ([`FrictionChoice::Auto`], see
//! [`mod@friction`]): a constant offset for one-way rotation, a Coulomb term when the velocity
//! reverses; the friction found is [`Identification::friction`], the model carrying the beam
//! mode [`Identification::mode_model`], and [`explain()`] puts it all in sentences.
//!
//! Closed-loop data ([`IdentifyOptions::feedback`], [`Feedback`]) are fitted by the indirect
//! method: ARX on the measured u and y (direct), output error on the closed loop of the known
//! controller driven by the recovered test signal ([`mod@closed_loop`]); the method used is
//! [`Identification::method`].
//!
//! The result, [`Identification`], is plain data: the table, every model with its validation
//! traces (per [`Traces`]), and the measured signals, enough for a report to plot without
//! recomputing anything. [`Identification::model_file`] turns the recommended model into a
//! [`ModelFile`] for `servolab simulate --model`.
//!
//! ```
//! use servolab::data::{Experiment, ExperimentSet};
//! use servolab::identify::{identify, IdentifyOptions, OrderRange};
//! use servolab::lti::time_response::forced_response;
//! // Two experiments from the nominal model G1 by ZOH, with integer-count quantization.
//! let g = servolab::brief::g1_zoh(0.04).unwrap();
//! let make = |name: &str, seed: u32| {
//!     let u: Vec<f64> = (0..200u32)
//!         .map(|k| if k.wrapping_mul(2654435761).wrapping_add(seed) >> 31 == 1 { 1.0 } else { -1.0 })
//!         .collect();
//!     let y: Vec<f64> = forced_response(&g, &u).unwrap().output.iter().map(|y| y.round()).collect();
//!     let k: Vec<f64> = (0..200).map(f64::from).collect();
//!     let t = k.iter().map(|k| k * 0.04).collect();
//!     Experiment::new(name, k, t, u, y, 0.04).unwrap()
//! };
//! let set = ExperimentSet::new(0.04, vec![make("binary", 1), make("normal", 7)]).unwrap();
//! let options = IdentifyOptions { orders: OrderRange::new(1, 3).unwrap(), ..Default::default() };
//! let id = identify(&set, &options).unwrap();
//! let chosen = id.recommended();
//! assert_eq!(chosen.fit.structure.order, 2);
//! let k = chosen.reading.velocity_gain_counts_per_s_per_v.unwrap();
//! assert!((k / 16125.0 - 1.0).abs() < 0.01);
//! ```

pub mod arx;
pub mod closed_loop;
pub mod cross;
pub mod explain;
pub mod friction;
pub mod input_friction;
pub mod model;
pub mod oe;
pub mod reading;
pub mod select;
pub mod structure;
pub mod table;
pub mod validate;

pub use arx::fit_arx;
pub use closed_loop::Feedback;
pub use cross::{CrossFit, CrossResult};
pub use explain::explain;
pub use friction::{FrictionChoice, FrictionFinding, MotionSummary};
pub use model::{Criteria, FittedModel, FrictionEntry, FrictionEstimate, OeStop, Refinement};
pub use oe::{OeOptions, refine_output_error};
pub use reading::{ContinuousReading, Mode, read_continuous};
pub use select::{
    Candidate, MODE_DAMPING_LIMIT, ModelWarning, PhysicalCheck, RULE, Recommendation,
    RecommendationBasis, SelectionRule, format_complex, physical_check, recommend,
};
pub use structure::{
    DataSelection, FrictionTerm, ImposedInputTerms, MAX_ORDER, Method, ModelStructure,
    REST_DEAD_BAND_COUNTS, SampleRange, Segment, Variant,
};
pub use table::TableRow;
pub use validate::{
    ExperimentValidation, ModelTraces, ResidualAnalysis, Role, StepComparison, ValidationSettings,
    fit_percent, residual_analysis, validate,
};

use num_complex::Complex64;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::data::ExperimentSet;
use crate::error::{Error, Result};
use crate::export::model_file::{ModelFile, ModelSource};
use structure::{describe_segments, regression_rows};
use table::table_row;
use validate::measured_traces;

/// Orders lowest … highest (inclusive).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct OrderRange {
    /// The lowest order, ≥ 1.
    pub lowest: usize,
    /// The highest order, ≤ [`MAX_ORDER`].
    pub highest: usize,
}

impl OrderRange {
    /// Checks 1 ≤ lowest ≤ highest ≤ [`MAX_ORDER`].
    pub fn new(lowest: usize, highest: usize) -> Result<Self> {
        if lowest == 0 {
            return Err(Error::InvalidModelStructure {
                reason: "order 0 is not a model: the lowest order is 1 (the integrator alone)"
                    .into(),
            });
        }
        if highest > MAX_ORDER {
            return Err(Error::InvalidModelStructure {
                reason: format!(
                    "order {highest} is absurdly large; servolab fits orders 1 to {MAX_ORDER} \
                     (the brief expects 2 to 4)"
                ),
            });
        }
        if lowest > highest {
            return Err(Error::InvalidModelStructure {
                reason: format!("the order range {lowest}..{highest} is empty; give low..high"),
            });
        }
        Ok(OrderRange { lowest, highest })
    }
}

impl Default for OrderRange {
    fn default() -> Self {
        OrderRange {
            lowest: 1,
            highest: 6,
        }
    }
}

/// Which variants the table holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Variants {
    /// Free and integrator-imposed models.
    Both,
    /// Free models only.
    FreeOnly,
    /// Integrator-imposed models only.
    ImposedOnly,
}

/// Whether each ARX model is also refined by output error.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum OutputErrorRefinement {
    /// Every ARX model gets an OE twin.
    AllModels,
    /// ARX only.
    Off,
}

/// Which models keep their validation traces (the per-sample model outputs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Traces {
    /// Every model (what a report comparing models needs).
    All,
    /// The recommended model only.
    Recommended,
    /// None.
    Off,
}

/// Whether the recommended structure is re-fitted on each other experiment.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CrossValidation {
    /// Fit on each experiment with a varying input, validate on the others.
    RecommendedStructure,
    /// Skip it.
    Off,
}

/// What to identify and how.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IdentifyOptions {
    /// Orders to fit.
    pub orders: OrderRange,
    /// Free, imposed or both.
    pub variants: Variants,
    /// Input terms of the imposed variant.
    pub imposed_input_terms: ImposedInputTerms,
    /// Input delay nk ≥ 1 (orders below it are an error).
    pub input_delay: usize,
    /// Estimation data; `None`: the `binary` experiment if there is one, else the first.
    pub estimation: Option<DataSelection>,
    /// OE refinement.
    pub output_error: OutputErrorRefinement,
    /// Levenberg–Marquardt settings.
    pub oe: OeOptions,
    /// The tolerance of the rule.
    pub rule: SelectionRule,
    /// A model label that overrides the rule (e.g. `oe4i`).
    pub choice: Option<String>,
    /// Residual-test lags M.
    pub residual_lags: usize,
    /// Which models keep traces.
    pub traces: Traces,
    /// The other-ways-round cross-validation.
    pub cross_validation: CrossValidation,
    /// The friction term of every model (default: what the data need).
    pub friction: FrictionChoice,
    /// Open-loop data, or closed-loop data with the known controller (the indirect method).
    #[serde(default)]
    pub feedback: Feedback,
}

impl Default for IdentifyOptions {
    fn default() -> Self {
        IdentifyOptions {
            orders: OrderRange::default(),
            variants: Variants::Both,
            imposed_input_terms: ImposedInputTerms::SameAsOrder,
            input_delay: 1,
            estimation: None,
            output_error: OutputErrorRefinement::AllModels,
            oe: OeOptions::default(),
            rule: SelectionRule::default(),
            choice: None,
            residual_lags: 25,
            traces: Traces::All,
            cross_validation: CrossValidation::RecommendedStructure,
            friction: FrictionChoice::Auto,
            feedback: Feedback::OpenLoop,
        }
    }
}

/// One model of the table with everything known about it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct IdentifiedModel {
    /// Its label, e.g. `oe2i`.
    pub label: String,
    /// The estimate.
    pub fit: FittedModel,
    /// Poles of G(z).
    pub poles_z: Vec<Complex64>,
    /// Finite zeros of G(z).
    pub zeros_z: Vec<Complex64>,
    /// The continuous-time reading (K, τ, modes).
    pub reading: ContinuousReading,
    /// Warnings.
    pub warnings: Vec<ModelWarning>,
    /// The physical checks.
    pub physical: PhysicalCheck,
    /// Against every experiment (estimation first).
    pub validation: Vec<ExperimentValidation>,
    /// The rule's score: mean validation velocity fit, %.
    pub score_pct: Option<f64>,
}

/// A structure that could not be estimated (e.g. rank-deficient at a high order).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FitFailure {
    /// The label it would have had.
    pub label: String,
    /// Its structure.
    pub structure: ModelStructure,
    /// ARX or OE.
    pub method: Method,
    /// The error message.
    pub reason: String,
}

/// Where the score comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ValidationBasis {
    /// Experiments not used for estimation.
    IndependentExperiments,
    /// Every experiment was used for estimation: the score is on estimation data (weak).
    EstimationDataOnly,
}

/// The measured signals of one experiment, for plots.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MeasuredTraces {
    /// Experiment name.
    pub experiment: String,
    /// Sample times, s.
    pub time_s: Vec<f64>,
    /// Input, V.
    pub input_v: Vec<f64>,
    /// Output, counts.
    pub output_counts: Vec<f64>,
    /// Times of the velocity samples (k ≥ 1), s.
    pub velocity_time_s: Vec<f64>,
    /// (y(k) − y(k−1))/T, counts/s.
    pub velocity_counts_per_s: Vec<f64>,
}

/// Everything [`identify`] found.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Identification {
    /// Sample period, s.
    pub sample_time_s: f64,
    /// The estimation data in words.
    pub estimation: String,
    /// Estimation experiment names.
    pub estimation_experiments: Vec<String>,
    /// Validation experiment names.
    pub validation_experiments: Vec<String>,
    /// Where the score comes from.
    pub validation_basis: ValidationBasis,
    /// The recommendation rule in words.
    pub rule: String,
    /// The rule's tolerance, fit points.
    pub tolerance_pct: f64,
    /// The selection table (one row per model, in table order).
    pub table: Vec<TableRow>,
    /// Every model.
    pub models: Vec<IdentifiedModel>,
    /// Structures that could not be estimated.
    pub failures: Vec<FitFailure>,
    /// The recommendation.
    pub recommendation: Recommendation,
    /// The other-ways-round fits.
    pub cross_validation: Vec<CrossFit>,
    /// Measured signals (empty when traces are off).
    pub measured: Vec<MeasuredTraces>,
    /// The friction term used and the friction found (recommended model).
    pub friction: FrictionFinding,
    /// How the data were taken and so how the output-error fits treat them.
    pub feedback: Feedback,
    /// The identification method in words ([`Feedback::describe`]).
    pub method: String,
    /// The model that carries the beam mode, when the data show one ([`Identification::mode_model`]).
    pub mode_model_label: Option<String>,
    /// The identification in sentences for a report ([`explain()`]).
    pub explanation: Vec<String>,
}

impl Identification {
    /// The model called `label`.
    pub fn model(&self, label: &str) -> Option<&IdentifiedModel> {
        self.models.iter().find(|m| m.label == label)
    }

    /// The recommended model.
    pub fn recommended(&self) -> &IdentifiedModel {
        self.model(&self.recommendation.label)
            .expect("the recommendation names a model of the table")
    }

    /// The best-scoring physically sensible model with a lightly damped mode (ζ ≤
    /// [`MODE_DAMPING_LIMIT`]), if any: the data show the mode when such a model passes the
    /// physical checks.
    pub fn mode_model(&self) -> Option<&IdentifiedModel> {
        self.mode_model_label.as_deref().and_then(|l| self.model(l))
    }

    /// The recommended model as a model file (`data_file` as given by the user).
    pub fn model_file(&self, data_file: Option<&str>) -> Result<ModelFile> {
        let m = self.recommended();
        let s = &m.fit.structure;
        let method = match m.fit.method {
            Method::Arx => "ARX",
            Method::OutputError => "OE",
        };
        ModelFile::new(
            format!(
                "{} ({method}, {}), fitted on {}",
                m.label,
                s.describe(),
                self.estimation
            ),
            m.fit.plant.clone(),
            Some(ModelSource {
                label: Some(m.label.clone()),
                structure: Some(s.describe()),
                method: m.fit.method.short_name().into(),
                order: s.order,
                integrator_imposed: s.variant == Variant::IntegratorImposed,
                experiment: Some(self.estimation_experiments.join("+")),
                data_file: data_file.map(str::to_string),
            }),
        )
    }
}

/// Identifies G(z) from `set` (see the module doc).
///
/// Errors: invalid options (order 0 or above [`MAX_ORDER`], delay 0), unknown experiments or an
/// out-of-range sample range, too few samples for the highest order, a constant output, and —
/// when not a single structure can be estimated — the first structure's error (a constant or
/// zero input gives a rank-deficient regression naming the input columns).
pub fn identify(set: &ExperimentSet, options: &IdentifyOptions) -> Result<Identification> {
    let t = set.sample_time_s();
    let selection = options.estimation.clone().unwrap_or_else(|| {
        let name = set
            .get("binary")
            .map_or_else(|| set.experiments()[0].name(), |e| e.name());
        DataSelection::experiment(name)
    });
    let segments = selection.segments(set)?;
    let motion = MotionSummary::of(&segments);
    let (term, friction_reason) = friction::resolve(options.friction, &motion);
    let structures = structures(options, term)?;
    check_rows(&segments, &structures)?;
    check_output_moves(&segments)?;
    closed_loop::check_recoverable(&segments, &options.feedback)?;

    let (fits, mut failures, first_error) = fit_all(&segments, &structures, options, t);
    if fits.is_empty() {
        return Err(first_error.unwrap_or(Error::InvalidModelStructure {
            reason: "no model structure was requested".into(),
        }));
    }
    let (validation_names, basis) = validation_experiments(set, &selection);
    let settings = ValidationSettings {
        residual_lags: options.residual_lags,
        keep_traces: options.traces != Traces::Off,
    };
    let mut models = analyze_all(
        fits,
        &mut failures,
        set,
        &segments,
        &validation_names,
        basis,
        settings,
    )?;
    let recommendation = recommend_among(&mut models, options)?;
    if options.traces == Traces::Recommended {
        drop_traces_except(&mut models, &recommendation.label);
    }
    let table = models
        .iter()
        .map(|m| table_row(m, m.label == recommendation.label))
        .collect();
    let chosen = models
        .iter()
        .find(|m| m.label == recommendation.label)
        .expect("recommend picks a candidate");
    let cross_validation = match options.cross_validation {
        CrossValidation::RecommendedStructure => {
            cross::cross_fits(set, &chosen.fit, options, settings)
        }
        CrossValidation::Off => Vec::new(),
    };
    let friction = FrictionFinding::new(term, friction_reason, motion, &chosen.fit, &segments);
    let mode_model = select::find_mode_model(&models);
    let mut id = Identification {
        sample_time_s: t,
        estimation: describe_segments(&segments),
        estimation_experiments: selection.experiments.clone(),
        validation_experiments: validation_names,
        validation_basis: basis,
        rule: RULE.to_string(),
        tolerance_pct: options.rule.tolerance_pct,
        table,
        models,
        failures,
        recommendation,
        cross_validation,
        measured: measured_traces(set, options.traces),
        friction,
        feedback: options.feedback,
        method: options.feedback.describe(),
        mode_model_label: mode_model,
        explanation: Vec::new(),
    };
    id.explanation = explain(&id);
    Ok(id)
}

/// Validates every fit; a fit whose G(z) cannot be analyzed (e.g. its roots do not converge)
/// joins `failures` as a failure of that structure, not of the identification.
///
/// Errors: the first analysis error when no fit could be analyzed.
fn analyze_all(
    fits: Vec<FittedModel>,
    failures: &mut Vec<FitFailure>,
    set: &ExperimentSet,
    segments: &[Segment<'_>],
    validation_names: &[String],
    basis: ValidationBasis,
    settings: ValidationSettings,
) -> Result<Vec<IdentifiedModel>> {
    let analyzed: Vec<(FitFailure, Result<IdentifiedModel>)> = fits
        .into_par_iter()
        .map(|fit| {
            let failure = FitFailure {
                label: fit.label(),
                structure: fit.structure,
                method: fit.method,
                reason: String::new(),
            };
            let model = analyze(fit, set, segments, validation_names, basis, settings);
            (failure, model)
        })
        .collect();
    let mut models = Vec::with_capacity(analyzed.len());
    let mut analysis_error = None;
    for (failure, model) in analyzed {
        match model {
            Ok(m) => models.push(m),
            Err(e) => {
                failures.push(FitFailure {
                    reason: e.to_string(),
                    ..failure
                });
                analysis_error.get_or_insert(e);
            }
        }
    }
    match analysis_error {
        Some(e) if models.is_empty() => Err(e),
        _ => Ok(models),
    }
}

/// The experiments not used for estimation, and whether the scores are therefore independent.
fn validation_experiments(
    set: &ExperimentSet,
    selection: &DataSelection,
) -> (Vec<String>, ValidationBasis) {
    let names: Vec<String> = set
        .experiments()
        .iter()
        .map(|e| e.name().to_string())
        .filter(|n| !selection.experiments.contains(n))
        .collect();
    let basis = if names.is_empty() {
        ValidationBasis::EstimationDataOnly
    } else {
        ValidationBasis::IndependentExperiments
    };
    (names, basis)
}

/// Keeps the simulated traces of the model labelled `keep` only ([`Traces::Recommended`]).
fn drop_traces_except(models: &mut [IdentifiedModel], keep: &str) {
    for m in models.iter_mut().filter(|m| m.label != keep) {
        for v in &mut m.validation {
            v.traces = None;
        }
    }
}

/// The zero test's second half ([`select::demote_unneeded_zeros`]), then the rule.
fn recommend_among(
    models: &mut [IdentifiedModel],
    options: &IdentifyOptions,
) -> Result<Recommendation> {
    {
        let mut checks: Vec<_> = models
            .iter_mut()
            .map(|m| (m.zeros_z.as_slice(), m.score_pct, &mut m.physical))
            .collect();
        select::demote_unneeded_zeros(&mut checks, options.rule.tolerance_pct);
    }
    let candidates: Vec<Candidate> = models
        .iter()
        .map(|m| Candidate {
            label: m.label.clone(),
            order: m.fit.structure.order,
            score_pct: m.score_pct,
            sensible: m.physical.sensible,
            usable_for_design: m.physical.usable_for_design,
        })
        .collect();
    recommend(&candidates, &options.rule, options.choice.as_deref())
}

/// The structures of the table: for each order, free then imposed, each with `friction`.
fn structures(options: &IdentifyOptions, friction: FrictionTerm) -> Result<Vec<ModelStructure>> {
    let o = OrderRange::new(options.orders.lowest, options.orders.highest)?;
    let nk = options.input_delay;
    if nk == 0 || nk > o.lowest {
        return Err(Error::InvalidModelStructure {
            reason: format!(
                "input delay {nk} is invalid for orders {}..{}: it must be at least 1 and at \
                 most the lowest order",
                o.lowest, o.highest
            ),
        });
    }
    if options.residual_lags == 0 {
        return Err(Error::InvalidModelStructure {
            reason: "the residual tests need at least one lag".into(),
        });
    }
    let mut out = Vec::new();
    for n in o.lowest..=o.highest {
        let cap = |mut s: ModelStructure| {
            s.input_terms = s.input_terms.min(n + 1 - nk);
            s.with_input_delay(nk).with_friction(friction)
        };
        if options.variants != Variants::ImposedOnly {
            out.push(cap(ModelStructure::free(n)));
        }
        if options.variants != Variants::FreeOnly {
            out.push(cap(ModelStructure::integrator_imposed(
                n,
                options.imposed_input_terms,
            )));
        }
    }
    for s in &out {
        s.validate()?;
    }
    Ok(out)
}

/// Too few rows for the largest structure is an error up front (lower the orders).
fn check_rows(segments: &[Segment<'_>], structures: &[ModelStructure]) -> Result<()> {
    for s in structures {
        let rows = regression_rows(segments, s);
        if rows < 2 * s.parameters() {
            return Err(Error::TooFewSamples {
                model: format!("{} ({})", s.label(Method::Arx), s.describe()),
                data: describe_segments(segments),
                parameters: s.parameters(),
                rows,
                needed: 2 * s.parameters(),
            });
        }
    }
    Ok(())
}

/// An output that never changes carries no information (and an order-1 model would "fit" it).
fn check_output_moves(segments: &[Segment<'_>]) -> Result<()> {
    let mut all = segments.iter().flat_map(|s| s.output_counts.iter());
    let Some(&y0) = all.next() else {
        return Ok(());
    };
    if all.all(|&y| y == y0) {
        return Err(Error::RankDeficientRegression {
            model: "every model".into(),
            data: describe_segments(segments),
            columns: "y(k-1), …, y(k-n) (constant) and Δy(k-1), … (zero)".into(),
            condition_number: f64::INFINITY,
            hint: format!(
                "The output stays at {y0} counts over the estimation samples: check that the data \
                 holds the encoder counts of a moving motor."
            ),
        });
    }
    Ok(())
}

fn fit_all(
    segments: &[Segment<'_>],
    structures: &[ModelStructure],
    options: &IdentifyOptions,
    t: f64,
) -> (Vec<FittedModel>, Vec<FitFailure>, Option<Error>) {
    let mut fits = Vec::new();
    let mut failures = Vec::new();
    let mut first_error = None;
    let mut fail = |s: &ModelStructure, method: Method, e: Error| {
        let reason = e.to_string();
        first_error.get_or_insert(e);
        failures.push(FitFailure {
            label: s.label(method),
            structure: *s,
            method,
            reason,
        })
    };
    // The structures are fitted side by side; their results are taken in structure order, so
    // the list, the failures and the first error are those of a loop.
    let results: Vec<_> = structures
        .par_iter()
        .map(|s| {
            let arx = fit_arx(segments, s, t);
            let oe = match (&arx, options.output_error) {
                (Ok(arx), OutputErrorRefinement::AllModels) => Some(closed_loop::refine(
                    segments,
                    arx,
                    &options.feedback,
                    t,
                    &options.oe,
                )),
                _ => None,
            };
            (arx, oe)
        })
        .collect();
    for (s, (arx, oe)) in structures.iter().zip(results) {
        let arx = match arx {
            Ok(f) => f,
            Err(e) => {
                fail(s, Method::Arx, e);
                continue;
            }
        };
        let oe = match oe {
            Some(Ok(f)) => Some(f),
            Some(Err(e)) => {
                fail(s, Method::OutputError, e);
                None
            }
            None => None,
        };
        fits.push(arx);
        fits.extend(oe);
    }
    (fits, failures, first_error)
}

fn analyze(
    fit: FittedModel,
    set: &ExperimentSet,
    segments: &[Segment<'_>],
    validation_names: &[String],
    basis: ValidationBasis,
    settings: ValidationSettings,
) -> Result<IdentifiedModel> {
    let poles_z = fit.plant.poles()?;
    let zeros_z = fit.plant.zeros()?;
    let reading = read_continuous(&fit.plant)?;
    let warnings = select::model_warnings(
        &poles_z,
        &zeros_z,
        &fit.criteria,
        fit.refinement.as_ref(),
        &reading,
    );
    let mut validation: Vec<ExperimentValidation> = segments
        .iter()
        .map(|s| validate(&fit, s, Role::Estimation, settings))
        .collect::<Result<_>>()?;
    for name in validation_names {
        let segment = Segment::of(set.require(name)?, None)?;
        validation.push(validate(&fit, &segment, Role::Validation, settings)?);
    }
    let mut physical = physical_check(&poles_z, &zeros_z, &reading);
    select::check_zeros_and_step(&mut physical, &fit, &zeros_z, &validation);
    let scored_role = match basis {
        ValidationBasis::IndependentExperiments => Role::Validation,
        ValidationBasis::EstimationDataOnly => Role::Estimation,
    };
    let score_pct = mean(
        validation
            .iter()
            .filter(|v| v.role == scored_role)
            .map(|v| v.velocity_fit_pct),
    );
    Ok(IdentifiedModel {
        label: fit.label(),
        fit,
        poles_z,
        zeros_z,
        reading,
        warnings,
        physical,
        validation,
        score_pct,
    })
}

/// The mean of the values, `None` if any is `None` or there are none.
pub(crate) fn mean(values: impl Iterator<Item = Option<f64>>) -> Option<f64> {
    let v: Option<Vec<f64>> = values.collect();
    let v = v?;
    (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
}
