//! Automatic tuning: the controller of a form that minimizes the predicted trajectory RMS.
//!
//! [`tune`] minimizes the RMS tracking error on the reference over a set of models (the nominal
//! or identified model, plus any models drawn from the identification's parameter covariance),
//! taking the worst case or the mean over the set ([`Robustness`]), subject to
//!
//! - a stable closed loop on every model (all poles strictly inside the unit circle);
//! - peak |v| ≤ 4 V: the controller never asks for more than the limit (default; configurable);
//! - gain margin ≥ 6 dB and phase margin ≥ 40° on every model (the minimum margins of
//!   [`crate::lti::margins::margins`], |GM| in dB so a conditionally stable loop needs 6 dB both
//!   ways);
//! - chatter ≤ a bound (default 0.05 V, [`crate::simulate::LoopMetrics::chatter_v`]), which
//!   keeps away from designs that excite unmodelled dynamics.
//!
//! **Global stage.** By default 2²⁰ ≈ 1.05 × 10⁶ candidates fill a bounded parameter box
//! ([`ParameterBox`]; the gain K on a log scale, the others linear) by a scrambled Sobol sequence
//! (Joe–Kuo direction numbers, a random digital shift per dimension from a seeded ChaCha
//! generator; hand-written because the crates on offer stop at 2¹⁶ points or 32-bit floats, and
//! checked against scipy's unscrambled points), a Latin hypercube, or a full grid
//! ([`Sampling`]). The batch evaluator ([`crate::simulate::batch`]) runs them all on every model.
//! The cheap figures (RMS, peak |v|, chatter, completion) rank them; the expensive ones (poles,
//! margins) are checked in rank order (in parallel blocks, taken in order) until three pass.
//!
//! **Local stage.** COBYLA (`cobyla`, derivative-free, bounded, with the constraints above as
//! inequality constraints) refines the best three feasible candidates of the global stage
//! (initial step 0.02 of the unit cube, about their spacing) and every given start
//! ([`TuneOptions::starts`], initial step 0.002) in the unit cube of the box, with the
//! single-run simulator, 300 objective evaluations each by default, the refinements in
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

use std::cell::RefCell;

use rayon::prelude::*;

use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};

use crate::controller::{Controller, ControllerKind};
use crate::design::bandwidth::{ContentFractions, trajectory_bandwidth};
use crate::error::{Error, Result};
use crate::lti::margins::margins;
use crate::lti::{Discrete, TransferFunction};
use crate::simulate::batch::{BatchEvaluator, Figures};
use crate::simulate::{LoopOptions, Simulation};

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

/// How the global stage fills the box.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Sampling {
    /// Scrambled Sobol points (the default).
    Sobol,
    /// A Latin hypercube.
    LatinHypercube,
    /// A full grid with ⌊N^(1/p)⌋ levels per parameter.
    Grid,
}

/// Worst case or mean over the model set.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Robustness {
    /// The largest RMS over the models (and every constraint on every model).
    WorstCase,
    /// The mean RMS (constraints still on every model).
    Mean,
}

/// The constraints of the module doc.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Constraints {
    /// Peak unclipped command, volts.
    pub max_peak_command_v: f64,
    /// Minimum |gain margin|, dB.
    pub min_gain_margin_db: f64,
    /// Minimum phase margin, degrees.
    pub min_phase_margin_deg: f64,
    /// Maximum chatter, volts.
    pub max_chatter_v: f64,
}

impl Default for Constraints {
    fn default() -> Self {
        Constraints {
            max_peak_command_v: crate::brief::COMMAND_LIMIT_V,
            min_gain_margin_db: 6.0,
            min_phase_margin_deg: 40.0,
            max_chatter_v: 0.05,
        }
    }
}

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
    /// Starting designs refined besides the global stage's best (each of the form and stable on
    /// every model), e.g. the pole-placement design or a smaller form's tuned design
    /// ([`Controller::embed_in`]).
    pub starts: Vec<Controller>,
}

impl TuneOptions {
    /// Defaults for `kind` on `plant`: the default box, 2²⁰ Sobol candidates, seed 6, worst case,
    /// 300 objective evaluations per local refinement.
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
            local_evaluations: 300,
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

/// A design's figures over the model set.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Score {
    /// The objective: worst-case or mean RMS over the models, counts.
    pub rms_error_counts: f64,
    /// RMS on each model, counts.
    pub rms_per_model_counts: Vec<f64>,
    /// Largest peak |v| over the models, volts.
    pub peak_command_v: f64,
    /// Largest chatter over the models, volts.
    pub chatter_v: f64,
    /// Smallest |gain margin| over the models, dB (`None`: infinite).
    pub gain_margin_db: Option<f64>,
    /// Smallest phase margin over the models, degrees (`None`: no crossover).
    pub phase_margin_deg: Option<f64>,
    /// Largest closed-loop pole magnitude over the models.
    pub spectral_radius: f64,
    /// Whether every constraint holds.
    pub feasible: bool,
}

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

/// Tunes a controller of `options.parameter_box.kind` (module doc).
pub fn tune(
    models: &[TransferFunction<Discrete>],
    reference: &[f64],
    loop_options: &LoopOptions,
    options: &TuneOptions,
    progress: &dyn Progress,
) -> Result<TuneResult> {
    let kind = options.parameter_box.kind;
    ParameterBox::new(kind, options.parameter_box.bounds.clone())?;
    check_candidates(options.candidates)?;
    if models.is_empty() {
        return Err(Error::InvalidCandidates {
            reason: "the model set is empty; give at least one plant model".into(),
        });
    }
    let judge = Judge {
        models,
        reference,
        loop_options,
        options,
    };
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
    let p = kind.parameter_names().len();
    let unit = sample_unit_cube(options.sampling, options.candidates.max(1), p, options.seed);
    let mut rows = unit;
    for u in rows.chunks_mut(p) {
        options.parameter_box.map_in_place(u);
    }
    let cheap = judge.global_stage(&rows, progress)?;
    let count = rows.len() / p;
    let limit = options.constraints.max_peak_command_v;
    let mut ranked: Vec<usize> = (0..count)
        .filter(|&i| cheap[i].passes && cheap[i].peak_v <= limit)
        .collect();
    ranked.sort_by(|&i, &j| {
        cheap[i]
            .objective
            .total_cmp(&cheap[j].objective)
            .then(i.cmp(&j))
    });
    let passing = ranked.len();
    let controller_at = |i: usize| controller_from(kind, &rows[i * p..(i + 1) * p]);
    // Screening: poles and margins in rank order; keep the first three feasible ones. Blocks of
    // candidates are checked in parallel and taken in order, so the result is that of the serial
    // loop.
    progress.begin(Stage::Screening, ranked.len() as u64);
    let mut starts: Vec<(Controller, Score, f64)> = Vec::new();
    'screen: for block in ranked.chunks(SCREENING_BLOCK) {
        let scored = block
            .par_iter()
            .map(|&i| {
                let c = controller_at(i)?;
                let s = judge.score(&c)?;
                progress.advance(1);
                Ok((c, s))
            })
            .collect::<Result<Vec<_>>>()?;
        for (c, s) in scored {
            if s.feasible {
                starts.push((c, s, GLOBAL_START_STEP));
                if starts.len() == 3 {
                    break 'screen;
                }
            }
        }
    }
    progress.end();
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
    // Local refinement from each start.
    progress.begin(
        Stage::Local,
        (starts.len() * options.local_evaluations) as u64,
    );
    let mut best = starts
        .iter()
        .filter(|(_, s, _)| s.feasible)
        .min_by(|(_, x, _), (_, y, _)| x.rms_error_counts.total_cmp(&y.rms_error_counts))
        .map(|(c, s, _)| (*c, s.clone()))
        .unwrap_or((global_best, global_best_score.clone()));
    let mut local_evaluations = 0;
    // The refinements are independent: run in parallel, taken in order.
    let refinements = starts
        .par_iter()
        .map(|(c, _, step)| judge.refine(c, *step, progress))
        .collect::<Result<Vec<_>>>()?;
    for (refined, used) in refinements {
        local_evaluations += used;
        if let Some((rc, rs)) = refined
            && rs.feasible
            && rs.rms_error_counts < best.1.rms_error_counts
        {
            best = (rc, rs);
        }
    }
    progress.end();
    let pareto_front = judge.pareto(&cheap, &rows)?;
    Ok(TuneResult {
        kind,
        best: best.0,
        best_score: best.1,
        global_best,
        global_best_score,
        candidates_evaluated: count,
        candidates_passing_cheap_checks: passing,
        local_evaluations,
        pareto_front,
        options: options.clone(),
    })
}

/// Most global-stage candidates one tuning takes. The global stage evaluates the candidates on
/// the models in chunks of 65 536 (the per-model figures are reused from chunk to chunk) but keeps
/// every candidate's parameters (up to 4 × 8 bytes), its cheap figures (24 bytes) and its rank
/// (8 bytes): [`BYTES_PER_CANDIDATE`] each, whatever the number of models, so the limit bounds
/// the search at about 0.54 GB. 2²³ is 8 × the `design --tune` default.
pub const MAX_CANDIDATES: usize = 1 << 23;

/// Memory the global stage keeps per candidate, bytes (see [`MAX_CANDIDATES`]).
pub const BYTES_PER_CANDIDATE: u64 = 64;

/// Refuses a candidate count above [`MAX_CANDIDATES`], naming the limit and its memory.
///
/// ```
/// use servolab::design::tune::{check_candidates, MAX_CANDIDATES};
/// assert!(check_candidates(MAX_CANDIDATES).is_ok());
/// let err = check_candidates(usize::MAX).unwrap_err().to_string();
/// assert!(err.contains("over the limit of 8388608") && err.contains("537 MB at the limit"), "{err}");
/// ```
pub fn check_candidates(candidates: usize) -> Result<()> {
    if candidates > MAX_CANDIDATES {
        return Err(Error::TooMany {
            name: "candidates".into(),
            value: candidates as u64,
            limit: MAX_CANDIDATES as u64,
            bytes_per_item: BYTES_PER_CANDIDATE,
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

/// Candidates verified in parallel at a time for the Pareto front.
const PARETO_BLOCK: usize = 64;

/// Gain factors tried, in order, on a given start that misses a constraint.
const GAIN_BACK_OFF: [f64; 6] = [0.9999, 0.999, 0.995, 0.99, 0.98, 0.95];

/// Ranked candidates checked in parallel at a time by the screening.
const SCREENING_BLOCK: usize = 32;

/// The cheap figures of one global candidate.
#[derive(Debug, Clone, Copy)]
struct Cheap {
    objective: f64,
    peak_v: f64,
    /// Completed on every model within the chatter bound.
    passes: bool,
}

struct Judge<'a> {
    models: &'a [TransferFunction<Discrete>],
    reference: &'a [f64],
    loop_options: &'a LoopOptions,
    options: &'a TuneOptions,
}

impl Judge<'_> {
    fn constraints_text(&self) -> String {
        let c = &self.options.constraints;
        format!(
            "stable, peak |v| ≤ {} V, GM ≥ {} dB, PM ≥ {}°, chatter ≤ {} V",
            c.max_peak_command_v, c.min_gain_margin_db, c.min_phase_margin_deg, c.max_chatter_v
        )
    }

    fn combine(&self, values: impl Iterator<Item = f64>) -> f64 {
        let values: Vec<f64> = values.collect();
        match self.options.robustness {
            Robustness::WorstCase => values.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            Robustness::Mean => values.iter().sum::<f64>() / values.len() as f64,
        }
    }

    /// The batch evaluator over every model, in chunks (for progress).
    fn global_stage(&self, rows: &[f64], progress: &dyn Progress) -> Result<Vec<Cheap>> {
        let kind = self.options.parameter_box.kind;
        let p = kind.parameter_names().len();
        let batches = self
            .models
            .iter()
            .map(|m| BatchEvaluator::new(m, kind, self.reference, self.loop_options))
            .collect::<Result<Vec<_>>>()?;
        let count = rows.len() / p;
        let mut out = Vec::with_capacity(count);
        progress.begin(Stage::Global, count as u64);
        // One output vector per model, reused from chunk to chunk.
        let mut scores = vec![Vec::new(); batches.len()];
        for chunk in rows.chunks(p * 65_536) {
            for (batch, out) in batches.iter().zip(scores.iter_mut()) {
                batch.evaluate_into(chunk, Figures::Search, out)?;
            }
            for i in 0..chunk.len() / p {
                let metrics: Option<Vec<_>> = scores.iter().map(|s| s[i].metrics).collect();
                out.push(match metrics {
                    Some(m) => Cheap {
                        objective: self.combine(m.iter().map(|m| m.rms_error_counts)),
                        peak_v: m.iter().map(|m| m.peak_command_v).fold(0.0, f64::max),
                        passes: m
                            .iter()
                            .all(|m| m.chatter_v <= self.options.constraints.max_chatter_v),
                    },
                    None => Cheap {
                        objective: f64::INFINITY,
                        peak_v: f64::INFINITY,
                        passes: false,
                    },
                });
            }
            progress.advance((chunk.len() / p) as u64);
        }
        progress.end();
        Ok(out)
    }

    /// Every figure of one design over the model set.
    fn score(&self, controller: &Controller) -> Result<Score> {
        let c = &self.options.constraints;
        let t = self.models[0].sample_time_s();
        let d = controller.transfer_function(t)?;
        let mut rms = Vec::new();
        let (mut peak, mut chatter, mut radius) = (0.0f64, 0.0f64, 0.0f64);
        let (mut gm, mut pm): (Option<f64>, Option<f64>) = (None, None);
        let mut completed = true;
        for model in self.models {
            let (_, metrics) =
                Simulation::new(model, controller, self.loop_options)?.figures(self.reference)?;
            match metrics {
                Some(m) => {
                    rms.push(m.rms_error_counts);
                    peak = peak.max(m.peak_command_v);
                    chatter = chatter.max(m.chatter_v);
                }
                None => completed = false,
            }
            let m = margins(&d.series(model)?)?;
            radius = radius.max(m.closed_loop_spectral_radius);
            if let Some(g) = m.gain_margin {
                gm = Some(gm.map_or(g.gain_margin_db.abs(), |x| x.min(g.gain_margin_db.abs())));
            }
            if let Some(p) = m.phase_margin {
                pm = Some(pm.map_or(p.phase_margin_deg, |x| x.min(p.phase_margin_deg)));
            }
        }
        let objective = if completed {
            self.combine(rms.iter().copied())
        } else {
            f64::INFINITY
        };
        let feasible = completed
            && radius < 1.0
            && peak <= c.max_peak_command_v
            && chatter <= c.max_chatter_v
            && gm.is_none_or(|g| g >= c.min_gain_margin_db)
            && pm.is_none_or(|p| p >= c.min_phase_margin_deg);
        Ok(Score {
            rms_error_counts: objective,
            rms_per_model_counts: rms,
            peak_command_v: peak,
            chatter_v: chatter,
            gain_margin_db: gm,
            phase_margin_deg: pm,
            spectral_radius: radius,
            feasible,
        })
    }

    /// A given start as it is when feasible, else the first of its gain backed off by
    /// [`GAIN_BACK_OFF`] that is (a smaller form's optimum sits on a margin or peak constraint,
    /// and its embedding in a larger form misses it by a hair), else as it is.
    fn backed_off(&self, start: Controller, s: Score) -> Result<(Controller, Score)> {
        if s.feasible {
            return Ok((start, s));
        }
        for factor in GAIN_BACK_OFF {
            let c = start.with_gain(start.gain() * factor);
            let t = self.score(&c)?;
            if t.feasible {
                return Ok((c, t));
            }
        }
        Ok((start, s))
    }

    /// COBYLA from `start` in the unit cube of the box; returns the best feasible point seen.
    fn refine(
        &self,
        start: &Controller,
        step: f64,
        progress: &dyn Progress,
    ) -> Result<(Option<(Controller, Score)>, usize)> {
        let pbox = &self.options.parameter_box;
        let kind = pbox.kind;
        let values: Vec<f64> = start.parameters().iter().map(|(_, v)| *v).collect();
        let x0 = pbox.unmap(&values);
        let best: RefCell<Option<(Controller, Score)>> = RefCell::new(None);
        let memo: RefCell<Option<(Vec<f64>, Option<Score>)>> = RefCell::new(None);
        let evaluations = RefCell::new(0usize);
        let evaluate = |x: &[f64]| -> Option<Score> {
            if let Some((mx, s)) = memo.borrow().as_ref()
                && mx.as_slice() == x
            {
                return s.clone();
            }
            *evaluations.borrow_mut() += 1;
            progress.advance(1);
            // A probe the optimizer makes that cannot be evaluated (non-finite coordinates, a
            // numerical failure) is an infeasible point, not an error of the tuning.
            let result = controller_from(kind, &pbox.map(x)).and_then(|c| Ok((c, self.score(&c)?)));
            let score = match result {
                Ok((c, s)) => {
                    let mut b = best.borrow_mut();
                    if s.feasible
                        && b.as_ref()
                            .is_none_or(|(_, bs)| s.rms_error_counts < bs.rms_error_counts)
                    {
                        *b = Some((c, s.clone()));
                    }
                    Some(s)
                }
                Err(_) => None,
            };
            *memo.borrow_mut() = Some((x.to_vec(), score.clone()));
            score
        };
        let c = self.options.constraints;
        let objective =
            |x: &[f64], _: &mut ()| evaluate(x).map_or(1e12, |s| s.rms_error_counts.min(1e12));
        let stable =
            |x: &[f64], _: &mut ()| evaluate(x).map_or(-1.0, |s| 1.0 - 1e-9 - s.spectral_radius);
        let peak = |x: &[f64], _: &mut ()| {
            evaluate(x).map_or(-1.0, |s| {
                (c.max_peak_command_v - s.peak_command_v).max(-1e6)
            })
        };
        let chatter =
            |x: &[f64], _: &mut ()| evaluate(x).map_or(-1.0, |s| c.max_chatter_v - s.chatter_v);
        let gain_margin = |x: &[f64], _: &mut ()| {
            evaluate(x).map_or(-1.0, |s| {
                s.gain_margin_db.map_or(1.0, |g| g - c.min_gain_margin_db)
            })
        };
        let phase_margin = |x: &[f64], _: &mut ()| {
            evaluate(x).map_or(-1.0, |s| {
                s.phase_margin_deg
                    .map_or(1.0, |p| p - c.min_phase_margin_deg)
            })
        };
        let constraints: Vec<&dyn cobyla::Func<()>> =
            vec![&stable, &peak, &chatter, &gain_margin, &phase_margin];
        let bounds = vec![(0.0, 1.0); x0.len()];
        // Either outcome leaves the best feasible point seen in `best`.
        let _ = cobyla::minimize(
            objective,
            &x0,
            &bounds,
            &constraints,
            (),
            self.options.local_evaluations,
            cobyla::RhoBeg::All(step),
            Some(cobyla::StopTols {
                ftol_rel: 1e-10,
                ..cobyla::StopTols::default()
            }),
        );
        Ok((best.into_inner(), evaluations.into_inner()))
    }

    /// The RMS-versus-peak front of the candidates that pass every check but the peak limit,
    /// each point verified (poles and margins).
    fn pareto(&self, cheap: &[Cheap], rows: &[f64]) -> Result<Vec<ParetoPoint>> {
        let kind = self.options.parameter_box.kind;
        let p = kind.parameter_names().len();
        let mut order: Vec<usize> = (0..cheap.len()).filter(|&i| cheap[i].passes).collect();
        order.sort_by(|&i, &j| {
            cheap[i]
                .peak_v
                .total_cmp(&cheap[j].peak_v)
                .then(cheap[i].objective.total_cmp(&cheap[j].objective))
        });
        // In order of increasing peak, a candidate is on the verified front exactly when its RMS
        // is below that of every verified candidate with a lower peak: one pass, verifying only
        // the candidates that would improve the front.
        // Blocks are verified in parallel (those that could improve the front as it stood at
        // the block's start), then taken in order: the result is that of the serial pass.
        let mut points: Vec<ParetoPoint> = Vec::new();
        let mut best_rms = f64::INFINITY;
        for block in order.chunks(PARETO_BLOCK) {
            let verified = block
                .par_iter()
                .map(|&i| {
                    if cheap[i].objective >= best_rms {
                        return Ok(None);
                    }
                    let c = controller_from(kind, &rows[i * p..(i + 1) * p])?;
                    Ok(self.robust(&c)?.then_some(c))
                })
                .collect::<Result<Vec<_>>>()?;
            for (&i, c) in block.iter().zip(verified) {
                if let Some(c) = c
                    && cheap[i].objective < best_rms
                {
                    best_rms = cheap[i].objective;
                    points.push(ParetoPoint {
                        controller: c,
                        rms_error_counts: cheap[i].objective,
                        peak_command_v: cheap[i].peak_v,
                    });
                }
            }
        }
        Ok(points)
    }

    /// Stable with the minimum margins on every model (the checks the global stage cannot make).
    fn robust(&self, controller: &Controller) -> Result<bool> {
        let c = &self.options.constraints;
        let d = controller.transfer_function(self.models[0].sample_time_s())?;
        for model in self.models {
            let m = margins(&d.series(model)?)?;
            let ok = m.closed_loop_spectral_radius < 1.0
                && m.gain_margin
                    .is_none_or(|g| g.gain_margin_db.abs() >= c.min_gain_margin_db)
                && m.phase_margin
                    .is_none_or(|p| p.phase_margin_deg >= c.min_phase_margin_deg);
            if !ok {
                return Ok(false);
            }
        }
        Ok(true)
    }
}

fn controller_from(kind: ControllerKind, values: &[f64]) -> Result<Controller> {
    let params: Vec<(&str, f64)> = kind
        .parameter_names()
        .iter()
        .copied()
        .zip(values.iter().copied())
        .collect();
    Controller::from_parameters(kind, &params)
}

/// `count` points of the unit cube in `dims` dimensions, row-major.
pub fn sample_unit_cube(sampling: Sampling, count: usize, dims: usize, seed: u64) -> Vec<f64> {
    match sampling {
        Sampling::Sobol => sobol(count, dims, seed),
        Sampling::LatinHypercube => latin_hypercube(count, dims, seed),
        Sampling::Grid => grid(count, dims),
    }
}

/// Joe–Kuo (new-joe-kuo-6.21201) primitive polynomials and initial direction numbers for
/// dimensions 2…6: (degree s, coefficients a, m₁…m_s).
const JOE_KUO: [(u32, u32, &[u32]); 5] = [
    (1, 0, &[1]),
    (2, 1, &[1, 3]),
    (3, 1, &[1, 3, 1]),
    (3, 2, &[1, 1, 1]),
    (4, 1, &[1, 1, 3, 3]),
];

/// 32-bit direction numbers of dimension `d` (0-based; at most 6 dimensions).
fn direction_numbers(d: usize) -> [u32; 32] {
    let mut v = [0u32; 32];
    if d == 0 {
        for (i, x) in v.iter_mut().enumerate() {
            *x = 1 << (31 - i);
        }
        return v;
    }
    let (s, a, m) = JOE_KUO[d - 1];
    let s = s as usize;
    for i in 0..32 {
        v[i] = if i < s {
            m[i] << (31 - i)
        } else {
            let mut x = v[i - s] ^ (v[i - s] >> s);
            for k in 1..s {
                if (a >> (s - 1 - k)) & 1 == 1 {
                    x ^= v[i - k];
                }
            }
            x
        };
    }
    v
}

/// Unscrambled Sobol points as 32-bit integers (Gray-code order), `dims` ≤ 6.
fn sobol_bits(count: usize, dims: usize) -> Vec<u32> {
    let dims = dims.min(6);
    let v: Vec<[u32; 32]> = (0..dims).map(direction_numbers).collect();
    let mut out = Vec::with_capacity(count * dims);
    let mut x = vec![0u32; dims];
    for n in 0..count {
        if n > 0 {
            let c = (n - 1).trailing_ones() as usize; // rightmost zero bit of n − 1
            for d in 0..dims {
                x[d] ^= v[d][c.min(31)];
            }
        }
        out.extend_from_slice(&x);
    }
    out
}

fn sobol(count: usize, dims: usize, seed: u64) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let shifts: Vec<u32> = (0..dims).map(|_| rng.next_u32()).collect();
    let scale = 1.0 / 4_294_967_296.0;
    sobol_bits(count, dims)
        .chunks(dims.min(6))
        .flat_map(|p| {
            p.iter()
                .zip(&shifts)
                .map(|(&x, &s)| (f64::from(x ^ s) + 0.5) * scale)
                .collect::<Vec<_>>()
        })
        .collect()
}

fn latin_hypercube(count: usize, dims: usize, seed: u64) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut uniform = move || (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
    let mut out = vec![0.0; count * dims];
    for d in 0..dims {
        let mut perm: Vec<usize> = (0..count).collect();
        for i in (1..count).rev() {
            let j = (uniform() * (i + 1) as f64) as usize;
            perm.swap(i, j.min(i));
        }
        for (i, &stratum) in perm.iter().enumerate() {
            out[i * dims + d] = (stratum as f64 + uniform()) / count as f64;
        }
    }
    out
}

fn grid(count: usize, dims: usize) -> Vec<f64> {
    let mut levels = (count as f64).powf(1.0 / dims as f64).floor() as usize;
    while (levels + 1)
        .checked_pow(dims as u32)
        .is_some_and(|n| n <= count)
    {
        levels += 1;
    }
    let levels = levels.max(1);
    let total = levels.pow(dims as u32);
    let at = |i: usize| {
        if levels == 1 {
            0.5
        } else {
            i as f64 / (levels - 1) as f64
        }
    };
    let mut out = Vec::with_capacity(total * dims);
    for n in 0..total {
        let mut rest = n;
        for _ in 0..dims {
            out.push(at(rest % levels));
            rest /= levels;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The first 16 unscrambled points in 6 dimensions, ×2³², from scipy 1.17.1
    /// (`scipy.stats.qmc.Sobol(6, scramble=False).random(16) * 2**32`, tools/oracles/sobol_points.py).
    const SCIPY_SOBOL: [[u32; 6]; 16] = [
        [0, 0, 0, 0, 0, 0],
        [
            2147483648, 2147483648, 2147483648, 2147483648, 2147483648, 2147483648,
        ],
        [
            3221225472, 1073741824, 1073741824, 1073741824, 3221225472, 3221225472,
        ],
        [
            1073741824, 3221225472, 3221225472, 3221225472, 1073741824, 1073741824,
        ],
        [
            1610612736, 1610612736, 2684354560, 3758096384, 1610612736, 536870912,
        ],
        [
            3758096384, 3758096384, 536870912, 1610612736, 3758096384, 2684354560,
        ],
        [
            2684354560, 536870912, 3758096384, 2684354560, 2684354560, 3758096384,
        ],
        [
            536870912, 2684354560, 1610612736, 536870912, 536870912, 1610612736,
        ],
        [
            805306368, 1342177280, 4026531840, 1879048192, 2415919104, 1342177280,
        ],
        [
            2952790016, 3489660928, 1879048192, 4026531840, 268435456, 3489660928,
        ],
        [
            4026531840, 268435456, 2952790016, 805306368, 1342177280, 2415919104,
        ],
        [
            1879048192, 2415919104, 805306368, 2952790016, 3489660928, 268435456,
        ],
        [
            1342177280, 805306368, 1342177280, 2415919104, 4026531840, 1879048192,
        ],
        [
            3489660928, 2952790016, 3489660928, 268435456, 1879048192, 4026531840,
        ],
        [
            2415919104, 1879048192, 268435456, 3489660928, 805306368, 2952790016,
        ],
        [
            268435456, 4026531840, 2415919104, 1342177280, 2952790016, 805306368,
        ],
    ];

    #[test]
    fn sobol_matches_scipy() {
        let bits = sobol_bits(16, 6);
        for (i, row) in SCIPY_SOBOL.iter().enumerate() {
            assert_eq!(&bits[i * 6..(i + 1) * 6], row, "point {i}");
        }
    }

    /// A digital shift keeps the (0, m, s)-net property: every dyadic box of volume 1/N holds
    /// exactly one of the first N points; the Latin hypercube has one point per stratum.
    #[test]
    fn samples_are_stratified_and_seeded() {
        let n = 256;
        let x = sobol(n, 2, 11);
        let mut cells = vec![0; n];
        for p in x.chunks(2) {
            let (i, j) = ((p[0] * 16.0) as usize, (p[1] * 16.0) as usize);
            cells[i * 16 + j] += 1;
        }
        assert!(cells.iter().all(|&c| c == 1));
        assert_eq!(sobol(n, 2, 11), x);
        assert_ne!(sobol(n, 2, 12), x);
        let l = latin_hypercube(n, 3, 5);
        for d in 0..3 {
            let mut strata: Vec<usize> = l.chunks(3).map(|p| (p[d] * n as f64) as usize).collect();
            strata.sort_unstable();
            assert_eq!(strata, (0..n).collect::<Vec<_>>());
        }
        assert_eq!(grid(1000, 3).len(), 3000);
    }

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
