//! Automatic tuning: the controller of a form that a lab engineer would sign on a model set.
//!
//! [`tune`] minimizes an objective over a set of models (the chosen model and the other
//! validated ones, among them the model with the beam mode), taking the worst case or the mean
//! over the set ([`Robustness`]):
//!
//! **objective** = RMS tracking error on the reference + `hold_error_weight` × the error that a
//! load step of `load_step_v` (the identified Coulomb friction) at the plant's input from the
//! start of the final hold leaves at its end ([`Score::objective`]); so integral action earns its
//! place by the error it removes from the hold, or is shown not to. The constraints, each on
//! every model ([`Constraints`], defaults and their reasons there):
//!
//! - a stable closed loop (all poles strictly inside the unit circle);
//! - peak |v| ≤ 4 V: the controller never asks for more than the limit;
//! - sensitivity peak Ms ≤ 2 and complementary sensitivity peak Mt ≤ 2, on a frequency grid that
//!   resolves the beam mode ([`LOG_POINTS`] log-spaced points from [`LOWEST_RAD_S`] to π/T and
//!   [`RESONANCE_POINTS`] across each lightly damped pole pair);
//! - |gain margin| ≥ 6 dB and phase margin ≥ 30° at every crossover, from the same grid,
//!   polished to the exact crossing (the margins of [`crate::lti::margins::margins`] to 10⁻⁶);
//! - chatter ≤ 0.05 V ([`crate::simulate::LoopMetrics::chatter_v`]) and the command noise from
//!   ±½-count encoder quantization through D(z)S(z) ≤ 0.05 V RMS, which keep away from designs
//!   that excite unmodelled dynamics.
//!
//! Which constraint binds a design, and by how much, is [`Score::bindings`].
//!
//! **Global stage.** By default 2²⁰ ≈ 1.05 × 10⁶ candidates fill a bounded parameter box
//! ([`ParameterBox`]; the gain K on a log scale, the others linear) by a scrambled Sobol sequence
//! (Joe–Kuo direction numbers, a random digital shift per dimension from a seeded ChaCha
//! generator; hand-written because the crates on offer stop at 2¹⁶ points or 32-bit floats, and
//! checked against scipy's unscrambled points), a Latin hypercube, or a full grid
//! ([`Sampling`]). The batch evaluator ([`crate::simulate::batch`]) runs them all on every model,
//! drawn and evaluated 65,536 at a time. The cheap figures (RMS, peak |v|, chatter, completion)
//! rank them, and the 2¹⁸ that pass the cheap checks with the lowest cheap objective are kept
//! (all of them in a search of up to 2¹⁸ candidates), so the search's memory does not grow with
//! the candidate count ([`MAX_CANDIDATES`]); the full score (poles, frequency figures, hold error)
//! is checked in rank order (in parallel blocks, taken in order) until [`GLOBAL_STARTS`] pass.
//!
//! **Local stage.** COBYLA (`cobyla`, derivative-free, bounded, with the constraints above as
//! inequality constraints) refines the best feasible candidates of the global stage
//! (initial step 0.02 of the unit cube, about their spacing) and every given start
//! ([`TuneOptions::starts`], initial step 0.002) in the unit cube of the box, with the
//! single-run simulator, 150 objective evaluations each by default, the refinements in
//! parallel; the best feasible result of both stages is returned. A given start that misses a
//! constraint is first backed off in gain to the first feasible point of
//! K × {0.9999, 0.999, 0.995, 0.99, 0.98, 0.95}: the warm starts `servolab run` gives, a smaller
//! form's tuned design written in the larger form ([`Controller::embed_in`]), sit on a margin
//! constraint that the embedding misses by a hair. With them a form is no worse than a form it
//! contains, up to that back-off (a test bounds it at 2 % of RMS), and 2¹⁶ global candidates
//! reach what 2²⁰ did without them.
//!
//! **Pareto front.** Among the global stage's candidates that meet every constraint except the
//! peak limit, the designs not beaten on both RMS and peak |v| ([`TuneResult::pareto_front`]).
//!
//! Same inputs and seed give the same result, bit for bit.
//!
//! ```no_run
//! use servolab::simulate::LoopOptions;
//! use servolab::controller::ControllerKind;
//! use servolab::design::tune::{tune, TuneOptions, Silent};
//! let plant = servolab::brief::g1_zoh(0.04).unwrap();
//! let r = servolab::trajectory::build_trajectory(
//!     &servolab::trajectory::TrajectorySpec::brief(), servolab::brief::time_base()).unwrap().position_counts;
//! let options = TuneOptions::for_plant(ControllerKind::Lead, &plant, &r).unwrap();
//! let result = tune(&[plant], &r, &LoopOptions::default(), &options, &Silent).unwrap();
//! println!("{} -> {:.3} counts", result.best, result.best_score.rms_error_counts);
//! ```

mod judge;
mod loop_figures;
mod refine;
mod sampling;
mod search;
mod space;

use serde::Serialize;

pub use judge::{Binding, Constraints, Robustness, Score};
pub use loop_figures::{LOG_POINTS, LOWEST_RAD_S, RESONANCE_POINTS};
pub use sampling::{Sampling, sample_unit_cube};
pub use space::{Bound, ParameterBox, Scale};

use crate::controller::{Controller, ControllerKind};
use crate::error::{Error, Result};
use crate::lti::{Discrete, TransferFunction};
use crate::simulate::LoopOptions;
use judge::Judge;

/// Options of [`tune`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TuneOptions {
    /// The box (and with it the form).
    pub parameter_box: ParameterBox,
    /// Constraints.
    pub constraints: Constraints,
    /// Candidates of the global stage.
    pub candidates: usize,
    /// How they fill the box.
    pub sampling: Sampling,
    /// Seed of the scrambling (Sobol, Latin hypercube).
    pub seed: u64,
    /// Worst case or mean.
    pub robustness: Robustness,
    /// Objective evaluations of each local refinement.
    pub local_evaluations: usize,
    /// The load step at the plant's input during the final hold, volts (the identified Coulomb
    /// friction; 0: no load step).
    pub load_step_v: f64,
    /// Counts of objective per count of hold error ([`Score::objective`]).
    pub hold_error_weight: f64,
    /// Starting designs refined besides the global stage's best (each of the form and stable on
    /// every model), e.g. the pole-placement design or a smaller form's tuned design
    /// ([`Controller::embed_in`]).
    pub starts: Vec<Controller>,
}

impl TuneOptions {
    /// Defaults for `kind` on `plant`: the default box, 2²⁰ Sobol candidates, seed 6, worst case,
    /// 150 objective evaluations per local refinement, no load step, the default hold-error
    /// weight.
    pub fn for_plant(
        kind: ControllerKind,
        plant: &TransferFunction<Discrete>,
        reference: &[f64],
    ) -> Result<Self> {
        Ok(TuneOptions {
            parameter_box: ParameterBox::default_for(kind, plant, reference)?,
            constraints: Constraints::default(),
            candidates: 1 << 20,
            sampling: Sampling::Sobol,
            seed: 6,
            robustness: Robustness::WorstCase,
            local_evaluations: 150,
            load_step_v: 0.0,
            hold_error_weight: DEFAULT_HOLD_ERROR_WEIGHT,
            starts: Vec::new(),
        })
    }
}

/// Which stage a progress report is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    /// Evaluating the global candidates.
    Global,
    /// Checking poles and margins of the ranked candidates.
    Screening,
    /// COBYLA refinements.
    Local,
}

/// Progress reports of a long search (the CLI draws them as progress bars).
pub trait Progress: Sync {
    /// A stage starts with `total` steps.
    fn begin(&self, _stage: Stage, _total: u64) {}
    /// `steps` more are done.
    fn advance(&self, _steps: u64) {}
    /// The stage is over.
    fn end(&self) {}
}

/// No progress reports.
#[derive(Debug, Clone, Copy, Default)]
pub struct Silent;
impl Progress for Silent {}

/// A point of the RMS-versus-peak-command front.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ParetoPoint {
    /// The design.
    pub controller: Controller,
    /// Its objective RMS, counts.
    pub rms_error_counts: f64,
    /// Its peak |v|, volts.
    pub peak_command_v: f64,
}

/// The result of [`tune`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TuneResult {
    /// The form.
    pub kind: ControllerKind,
    /// The best feasible design.
    pub best: Controller,
    /// Its figures.
    pub best_score: Score,
    /// The best feasible candidate of the global stage, before refinement (when the global stage
    /// found none, the first feasible starting design).
    pub global_best: Controller,
    /// Its figures.
    pub global_best_score: Score,
    /// Candidates evaluated in the global stage.
    pub candidates_evaluated: usize,
    /// Of those, how many completed on every model within the chatter bound and peak limit.
    pub candidates_passing_cheap_checks: usize,
    /// Local objective evaluations made.
    pub local_evaluations: usize,
    /// The RMS-versus-peak-|v| front (by increasing peak).
    pub pareto_front: Vec<ParetoPoint>,
    /// The options used.
    pub options: TuneOptions,
}

/// Tunes a controller of `options.parameter_box.kind` (module doc): [`explore`], then
/// [`finish`].
///
/// # Errors
/// A bad box or candidate count, an empty model set, a start of another form or unstable on a
/// model, [`Error::NoFeasibleDesign`] when no candidate meets the constraints.
pub fn tune(
    models: &[TransferFunction<Discrete>],
    reference: &[f64],
    loop_options: &LoopOptions,
    options: &TuneOptions,
    progress: &dyn Progress,
) -> Result<TuneResult> {
    let exploration = explore(models, reference, loop_options, options, progress)?;
    finish(
        models,
        reference,
        loop_options,
        options,
        exploration,
        progress,
    )
}

/// What the global stage of a tuning found: its screened candidates and the Pareto front. It
/// does not depend on the given starts ([`TuneOptions::starts`]), so the tunings of several forms
/// can explore at once and [`finish`] later, each after the forms whose designs it starts from
/// (as `servolab run` does).
#[derive(Debug, Clone, PartialEq)]
pub struct Exploration {
    /// The options explored with, without their starts.
    options: TuneOptions,
    /// The first feasible candidates by cheap rank ([`GLOBAL_STARTS`] at most), with scores.
    screened: Vec<(Controller, Score)>,
    candidates_evaluated: usize,
    candidates_passing_cheap_checks: usize,
    pareto_front: Vec<ParetoPoint>,
}

impl Exploration {
    /// Candidates evaluated by the global stage.
    pub fn candidates_evaluated(&self) -> usize {
        self.candidates_evaluated
    }
}

/// The global stage of [`tune`] (module doc): every candidate on every model, the screening of
/// the ranked candidates by the full score, and the Pareto front. The given starts are not used.
///
/// # Errors
/// A bad box or candidate count, an empty model set, a model or candidate that cannot be
/// evaluated.
pub fn explore(
    models: &[TransferFunction<Discrete>],
    reference: &[f64],
    loop_options: &LoopOptions,
    options: &TuneOptions,
    progress: &dyn Progress,
) -> Result<Exploration> {
    check_request(models, options)?;
    let judge = Judge::new(models, reference, loop_options, options)?;
    let global = judge.global_stage(progress)?;
    let screened = judge.screen(&global.kept, GLOBAL_STARTS, progress)?;
    let pareto_front = judge.pareto(&global.kept)?;
    Ok(Exploration {
        options: without_starts(options),
        screened,
        candidates_evaluated: global.evaluated,
        candidates_passing_cheap_checks: global.passing,
        pareto_front,
    })
}

/// The local stage of [`tune`] after its [`explore`]: the given starts (backed off in gain when
/// they miss a constraint by a hair) and the screened candidates refined by COBYLA; the best
/// feasible design of both stages.
///
/// # Errors
/// An exploration made with other options (besides the starts); a start of another form or
/// unstable on a model; [`Error::NoFeasibleDesign`] when no candidate or start meets the
/// constraints.
pub fn finish(
    models: &[TransferFunction<Discrete>],
    reference: &[f64],
    loop_options: &LoopOptions,
    options: &TuneOptions,
    exploration: Exploration,
    progress: &dyn Progress,
) -> Result<TuneResult> {
    let kind = options.parameter_box.kind;
    check_request(models, options)?;
    if exploration.options != without_starts(options) {
        return Err(Error::DesignFailed {
            kind: kind.name().into(),
            reason: "the global stage was explored with other options than the refinement's; \
                     explore again with these options"
                .into(),
        });
    }
    let judge = Judge::new(models, reference, loop_options, options)?;
    let given = given_starts(&judge, options)?;
    let mut starts: Vec<(Controller, Score, f64)> = exploration
        .screened
        .into_iter()
        .map(|(c, s)| (c, s, GLOBAL_START_STEP))
        .collect();
    for (start, score) in given {
        let (c, s) = judge.backed_off(start, score)?;
        starts.push((c, s, GIVEN_START_STEP));
    }
    // The global stage's best (the first screened start), else the first feasible given start.
    let Some((global_best, global_best_score)) = starts
        .iter()
        .find(|(_, s, _)| s.feasible)
        .map(|(c, s, _)| (*c, s.clone()))
    else {
        return Err(Error::NoFeasibleDesign {
            kind: kind.name().into(),
            constraints: judge.constraints_text(),
            advice: "widen the parameter box, relax a constraint, or use more candidates".into(),
        });
    };
    let (best, local_evaluations) = refine_all(&judge, &starts, progress)?;
    Ok(TuneResult {
        kind,
        best: best.0,
        best_score: best.1,
        global_best,
        global_best_score,
        candidates_evaluated: exploration.candidates_evaluated,
        candidates_passing_cheap_checks: exploration.candidates_passing_cheap_checks,
        local_evaluations,
        pareto_front: exploration.pareto_front,
        options: options.clone(),
    })
}

/// `options` without its given starts (what an [`Exploration`] depends on).
fn without_starts(options: &TuneOptions) -> TuneOptions {
    TuneOptions {
        starts: Vec::new(),
        ..options.clone()
    }
}

/// A checked box and candidate count, and a model set that is not empty.
fn check_request(models: &[TransferFunction<Discrete>], options: &TuneOptions) -> Result<()> {
    ParameterBox::new(
        options.parameter_box.kind,
        options.parameter_box.bounds.clone(),
    )?;
    check_candidates(options.candidates)?;
    if models.is_empty() {
        return Err(Error::InvalidCandidates {
            reason: "the model set is empty; give at least one plant model".into(),
        });
    }
    if !(options.load_step_v.is_finite() && options.hold_error_weight >= 0.0) {
        return Err(Error::InvalidCandidates {
            reason: format!(
                "the load step ({} V) must be finite and the hold-error weight ({}) at least 0",
                options.load_step_v, options.hold_error_weight
            ),
        });
    }
    Ok(())
}

/// The given starts with their scores: each of the form and stable on every model.
fn given_starts(judge: &Judge<'_>, options: &TuneOptions) -> Result<Vec<(Controller, Score)>> {
    let kind = options.parameter_box.kind;
    let mut given = Vec::with_capacity(options.starts.len());
    for start in &options.starts {
        if start.kind() != kind {
            return Err(Error::DesignFailed {
                kind: kind.name().into(),
                reason: format!("the starting design is a {} controller", start.kind()),
            });
        }
        let s = judge.score(start)?;
        if s.spectral_radius >= 1.0 {
            return Err(Error::UnstableStart {
                controller: start.to_string(),
                spectral_radius: s.spectral_radius,
            });
        }
        given.push((*start, s));
    }
    Ok(given)
}

/// COBYLA from every start (in parallel, taken in order); the best feasible design of the
/// starts and the refinements, and the objective evaluations made.
fn refine_all(
    judge: &Judge<'_>,
    starts: &[(Controller, Score, f64)],
    progress: &dyn Progress,
) -> Result<((Controller, Score), usize)> {
    use rayon::prelude::*;
    let evaluations = judge.options.local_evaluations;
    progress.begin(Stage::Local, (starts.len() * evaluations) as u64);
    let mut best = starts
        .iter()
        .filter(|(_, s, _)| s.feasible)
        .min_by(|(_, x, _), (_, y, _)| x.objective.total_cmp(&y.objective))
        .map(|(c, s, _)| (*c, s.clone()))
        .ok_or_else(|| Error::Numerical {
            operation: "tuning".into(),
            reason: "no feasible start to refine".into(),
        })?;
    let refinements = starts
        .par_iter()
        .map(|(c, _, step)| judge.refine(c, *step, progress))
        .collect::<Result<Vec<_>>>()?;
    let mut used = 0;
    for (refined, n) in refinements {
        used += n;
        if let Some((rc, rs)) = refined
            && rs.feasible
            && rs.objective < best.1.objective
        {
            best = (rc, rs);
        }
    }
    progress.end();
    Ok((best, used))
}

/// Most global-stage candidates one tuning takes. The global stage draws and evaluates them in
/// chunks of 65,536 and keeps at most 2¹⁸ of them (64 bytes each), so its memory stays under
/// about 70 MB with up to six models whatever the count; a Latin hypercube is drawn whole
/// (8 bytes per candidate and parameter: 268 MB for a PIDlead at the limit). The limit bounds
/// the time: 2²³ (8 × the `design --tune` default) takes a few seconds per model.
pub const MAX_CANDIDATES: usize = 1 << 23;

/// Refuses a candidate count above [`MAX_CANDIDATES`], naming the limit.
///
/// ```
/// use servolab::design::tune::{check_candidates, MAX_CANDIDATES};
/// assert!(check_candidates(MAX_CANDIDATES).is_ok());
/// let err = check_candidates(usize::MAX).unwrap_err().to_string();
/// assert!(err.contains("over the limit of 8388608"), "{err}");
/// ```
pub fn check_candidates(candidates: usize) -> Result<()> {
    if candidates > MAX_CANDIDATES {
        return Err(Error::TooMany {
            name: "candidates".into(),
            value: candidates as u64,
            limit: MAX_CANDIDATES as u64,
            bytes_per_item: 0,
        });
    }
    Ok(())
}

/// COBYLA's initial step (in the unit cube) from a global-stage candidate: about the spacing of
/// the candidates.
const GLOBAL_START_STEP: f64 = 0.02;
/// COBYLA's initial step from a given start (typically near-optimal already, e.g. a smaller
/// form's tuned design).
const GIVEN_START_STEP: f64 = 0.002;

/// Feasible global candidates refined by COBYLA.
pub const GLOBAL_STARTS: usize = 2;

/// The default [`TuneOptions::hold_error_weight`]: a count of error left at the end of the hold
/// weighs as much as a count of trajectory RMS (the hold is where the lab sees the beam stop).
pub const DEFAULT_HOLD_ERROR_WEIGHT: f64 = 1.0;

/// The [`Score`] of one `controller` over `models` under `options` (its constraints, load
/// step, weight and robustness; the box and budgets are not used): how [`tune`] judges a
/// design, for a design made another way (pole placement) or to say what binds a tuned one.
///
/// # Errors
/// An empty model set; a controller or model that cannot be evaluated.
pub fn score_design(
    models: &[TransferFunction<Discrete>],
    reference: &[f64],
    loop_options: &LoopOptions,
    options: &TuneOptions,
    controller: &Controller,
) -> Result<Score> {
    check_request(models, options)?;
    Judge::new(models, reference, loop_options, options)?.score(controller)
}
