//! The stages of [`super::run_pipeline`] after identification, each one call: the reference and
//! the design target, the designs (pole placement and tuning, shared with `servolab design`), and
//! the lab evaluation.

use crate::controller::{Controller, ControllerKind};
use crate::design::analytic::{AnalyticDesign, design};
use crate::design::bandwidth::{ContentFractions, TrajectoryBandwidth, trajectory_bandwidth};
use crate::design::evaluate::evaluate_design;
use crate::design::root_locus::{RootLocus, RootLocusOptions, root_locus};
use crate::design::targets::PoleTarget;
use crate::design::tune::{
    Constraints, Exploration, Robustness, Silent, TuneOptions, TuneResult, explore, finish,
    score_design, tune,
};
use crate::error::{Error, Result};
use crate::export::controller_files::DesignMethod;
use crate::feedback::Loop;
use crate::lab::ensemble::{EnsembleFigures, EnsembleSpec, evaluate_on_ensemble};
use crate::lab::evaluate::EvaluationOptions;
use crate::lab::rig::RigParameters;
use crate::lti::{Discrete, TransferFunction};
use crate::pipeline::{DesignFailure, DesignOutcome, LabRig, Progress, RunConfig, TuningSummary};
use crate::simulate::{LoopOptions, Simulation};
use crate::trajectory::{Trajectory, build_trajectory};

/// The reference on the loop's time base, its Fourier content, and the pole-placement target.
#[derive(Debug, Clone, PartialEq)]
pub struct ReferenceStage {
    /// The sampled reference.
    pub trajectory: Trajectory,
    /// Its Fourier content and the suggested ωn.
    pub bandwidth: TrajectoryBandwidth,
    /// ζ from the configuration, ωn from it or suggested by the bandwidth.
    pub target: PoleTarget,
}

/// The configured reference sampled on `time_base` (the data's), and the design target.
///
/// # Errors
/// A segment that is not a whole multiple of T; a bad target.
pub fn reference_stage(config: &RunConfig, time_base: Discrete) -> Result<ReferenceStage> {
    let trajectory = build_trajectory(&config.trajectory, time_base)?;
    let t = time_base.sample_time_s();
    let bandwidth =
        trajectory_bandwidth(&trajectory.position_counts, t, ContentFractions::default())?;
    let wn = config.design.natural_frequency_rad_s;
    let wn = wn.unwrap_or(bandwidth.suggested_natural_frequency_rad_s);
    let target = PoleTarget::new(config.design.damping_ratio, wn)?;
    Ok(ReferenceStage {
        trajectory,
        bandwidth,
        target,
    })
}

/// The loop's options from the configuration (its command limit).
pub fn loop_options(config: &RunConfig) -> LoopOptions {
    LoopOptions {
        command_limit_v: config.design.command_limit_v,
        ..LoopOptions::default()
    }
}

/// What the design stage works on.
#[derive(Debug, Clone)]
pub struct DesignInputs<'a> {
    /// The chosen model: designs are placed and evaluated on it.
    pub plant: &'a TransferFunction<Discrete>,
    /// The tuners' model set, the chosen model first.
    pub models: Vec<TransferFunction<Discrete>>,
    /// The reference, counts, on the plant's time base.
    pub reference: &'a [f64],
    /// The pole-placement target.
    pub target: PoleTarget,
    /// The loop's options.
    pub loop_options: LoopOptions,
    /// The tuners' load step during the hold, volts: the identified Coulomb friction (0 when
    /// the model has no friction term).
    pub load_step_v: f64,
}

/// Every design of the run and the ones that could not be made.
#[derive(Debug, Clone, PartialEq)]
pub struct DesignStage {
    /// In the order of `design.forms`, each form's tuned design after its pole placement.
    pub designs: Vec<DesignOutcome>,
    /// Tuned forms the tuner could not satisfy.
    pub failures: Vec<DesignFailure>,
    /// The brief's counter-examples beside the designs (when P is a configured form): P at the
    /// target's ωn, whose damping P cannot choose, or, when no stable P reaches it, P at ζ = 0.02
    /// ([`super::counter_examples::p_counter_example`]).
    pub counter_examples: Vec<DesignOutcome>,
}

/// Pole placement for every configured form, then the tuned forms (every form's global stage at
/// once, then the refinements in waves, each form after the forms it contains: PD; lead and PID;
/// PIDlead), then the submitted design of each form marked.
///
/// # Errors
/// A design that fails for another reason than an infeasible tuning.
pub fn design_stage(
    config: &RunConfig,
    inputs: &DesignInputs<'_>,
    progress: &dyn Progress,
) -> Result<DesignStage> {
    use rayon::prelude::*;
    progress.stage(&format!(
        "design: {} forms by pole placement",
        config.design.forms.len()
    ));
    let placed: Vec<Result<DesignOutcome>> = config
        .design
        .forms
        .par_iter()
        .map(|&kind| design_by_placement(inputs, kind))
        .collect();
    let placed = placed.into_iter().collect::<Result<Vec<_>>>()?;
    let mut to_tune: Vec<ControllerKind> = config.design.forms.clone();
    to_tune.retain(|k| config.design.tuned_forms.contains(k));
    let mut tuned = tune_forms(config, inputs, &placed, &to_tune, progress)?;
    let mut stage = DesignStage {
        designs: Vec::new(),
        failures: Vec::new(),
        counter_examples: Vec::new(),
    };
    for outcome in placed {
        let kind = outcome.kind;
        stage.designs.push(outcome);
        if let Some(i) = tuned.iter().position(|(k, _)| *k == kind) {
            match tuned.remove(i).1 {
                Ok(d) => stage.designs.push(d),
                Err(f) => stage.failures.push(f),
            }
        }
    }
    let scores: Vec<Result<_>> = stage
        .designs
        .par_iter()
        .map(|d| {
            let options = tune_options(config, d.kind, inputs, &[])?;
            score_design(
                &inputs.models,
                inputs.reference,
                &inputs.loop_options,
                &options,
                &d.predicted.controller,
            )
        })
        .collect();
    for (d, score) in stage.designs.iter_mut().zip(scores) {
        d.score = Some(score?);
    }
    mark_submitted(&mut stage.designs);
    if config.design.forms.contains(&ControllerKind::P) {
        let wn = inputs.target.natural_frequency_rad_s;
        let (a, choice) = super::counter_examples::p_counter_example(inputs.plant, wn)?;
        let mut p = outcome_of_analytic(inputs, &a)?;
        p.choice = choice;
        p.counter_example = true;
        stage.counter_examples.push(p);
    }
    Ok(stage)
}

/// The pole-placement design of `kind` for the inputs' target, evaluated on the plant.
///
/// # Errors
/// A target the form cannot reach; an evaluation that fails.
pub fn design_by_placement(
    inputs: &DesignInputs<'_>,
    kind: ControllerKind,
) -> Result<DesignOutcome> {
    let a = design(inputs.plant, kind, &inputs.target)?;
    outcome_of_analytic(inputs, &a)
}

/// The tuned design for `options` over the inputs' models, evaluated on the plant; a form the
/// tuner cannot satisfy is a [`DesignFailure`] (a finding of the run, not its end).
///
/// # Errors
/// A tuning or evaluation that fails for another reason.
pub fn design_by_tuning(
    inputs: &DesignInputs<'_>,
    options: &TuneOptions,
    progress: &dyn Progress,
) -> Result<std::result::Result<DesignOutcome, DesignFailure>> {
    let result = tune(
        &inputs.models,
        inputs.reference,
        &inputs.loop_options,
        options,
        progress,
    );
    tuning_outcome(inputs, options, result)
}

/// A tuned design's outcome, or the failure of a form the tuner cannot satisfy.
type Tuned = (
    ControllerKind,
    std::result::Result<DesignOutcome, DesignFailure>,
);

/// The tuned designs of `forms`, in nesting order. Every form's global stage runs at once
/// ([`explore`]: it does not depend on other forms); then the refinements run in waves, each
/// form after the forms it contains ([`contains`]), whose tuned designs it starts from
/// ([`warm_starts`]), the forms of a wave at once: with the default forms, PD; then lead and PID;
/// then PIDlead. The result is that of tuning them one by one in nesting order.
fn tune_forms(
    config: &RunConfig,
    inputs: &DesignInputs<'_>,
    placed: &[DesignOutcome],
    forms: &[ControllerKind],
    progress: &dyn Progress,
) -> Result<Vec<Tuned>> {
    use rayon::prelude::*;
    let mut forms = forms.to_vec();
    forms.sort_by_key(|k| nesting_rank(*k));
    if forms.is_empty() {
        return Ok(Vec::new());
    }
    progress.stage(&format!(
        "design: global stage of {} tuned forms",
        forms.len()
    ));
    let explored = forms
        .par_iter()
        .map(|&kind| {
            let options = tune_options(config, kind, inputs, &[])?;
            explore(
                &inputs.models,
                inputs.reference,
                &inputs.loop_options,
                &options,
                &Silent,
            )
        })
        .collect::<Result<Vec<_>>>()?;
    let mut pending: Vec<(ControllerKind, Exploration)> = forms.into_iter().zip(explored).collect();
    let mut tuned: Vec<Tuned> = Vec::new();
    while !pending.is_empty() {
        let waiting: Vec<ControllerKind> = pending.iter().map(|(k, _)| *k).collect();
        let (wave, rest): (Vec<_>, Vec<_>) = pending
            .into_iter()
            .partition(|(kind, _)| !waiting.iter().any(|&w| contains(*kind, w)));
        let names: Vec<String> = wave.iter().map(|(k, _)| k.to_string()).collect();
        progress.stage(&format!("design: {} tuned", names.join(", ")));
        let done = wave
            .into_par_iter()
            .map(|(kind, exploration)| {
                let starts = warm_starts(kind, placed, &tuned);
                let options = tune_options(config, kind, inputs, &starts)?;
                Ok((kind, finish_tuning(inputs, &options, exploration)?))
            })
            .collect::<Result<Vec<_>>>()?;
        tuned.extend(done);
        tuned.sort_by_key(|(k, _)| nesting_rank(*k));
        pending = rest;
    }
    Ok(tuned)
}

/// [`design_by_tuning`] from an [`Exploration`] of `options`.
fn finish_tuning(
    inputs: &DesignInputs<'_>,
    options: &TuneOptions,
    exploration: Exploration,
) -> Result<std::result::Result<DesignOutcome, DesignFailure>> {
    let result = finish(
        &inputs.models,
        inputs.reference,
        &inputs.loop_options,
        options,
        exploration,
        &Silent,
    );
    tuning_outcome(inputs, options, result)
}

/// A tuning's result as a design outcome, or a failure when the tuner could not satisfy the
/// form.
fn tuning_outcome(
    inputs: &DesignInputs<'_>,
    options: &TuneOptions,
    result: Result<TuneResult>,
) -> Result<std::result::Result<DesignOutcome, DesignFailure>> {
    match result {
        Ok(result) => Ok(Ok(outcome_of_tuned(inputs, &result)?)),
        Err(e @ Error::NoFeasibleDesign { .. }) => Ok(Err(DesignFailure {
            kind: options.parameter_box.kind,
            method: DesignMethod::Tuned,
            reason: e.to_string(),
        })),
        Err(e) => Err(e),
    }
}

/// The rig of the lab stage: the rig that made the data, or the generic one (the configured rig
/// file, or the default rig at the data's sample time).
///
/// # Errors
/// An unreadable rig file; a rig file whose sample time is not the data's.
pub fn lab_rig(
    config: &RunConfig,
    which: &LabRig,
    data_rig: Option<RigParameters>,
    time_base: Discrete,
) -> Result<RigParameters> {
    match (which, data_rig, &config.data.rig) {
        (LabRig::DataRig, Some(rig), _) => Ok(rig),
        (_, _, Some(path)) => RigParameters::read(path),
        (_, _, None) => {
            let mut rig = RigParameters::default();
            rig.timing.sample_time_s = time_base.sample_time_s();
            rig.timing.integration_step_s =
                rig.timing.integration_step_s.min(rig.timing.sample_time_s);
            rig.validate()?;
            Ok(rig)
        }
    }
}

/// Every design run on `rig` over `reference`; the lab forms also on the varied rigs of
/// `[lab.ensemble]` (in parallel), whose figures the choice of the submitted design uses.
///
/// # Errors
/// A rig whose sample time is not the designs'; a rig evaluation that fails; a bad ensemble.
pub fn lab_stage(
    config: &RunConfig,
    rig: &RigParameters,
    designs: &mut [DesignOutcome],
    reference: &[f64],
) -> Result<()> {
    let options = EvaluationOptions {
        command_limit_v: config.design.command_limit_v,
        travel_limit_counts: config.lab.travel_limit_counts,
    };
    let ensemble = config.lab.ensemble;
    let lab_rig_alone = EnsembleSpec {
        count: 0,
        ..ensemble
    };
    for (spec, lab_forms) in [(ensemble, true), (lab_rig_alone, false)] {
        let chosen: Vec<usize> = (0..designs.len())
            .filter(|&i| is_lab_form(designs[i].kind) == lab_forms)
            .collect();
        let controllers: Vec<_> = chosen
            .iter()
            .map(|&i| designs[i].predicted.sampled_controller())
            .collect();
        let runs = evaluate_on_ensemble(rig, &spec, &controllers, reference, &options)?;
        for (&i, (lab, figures)) in chosen.iter().zip(runs) {
            designs[i].lab = Some(lab);
            designs[i].ensemble = Some(figures);
        }
    }
    Ok(())
}

/// Offset δ of the integrator-cancelling zero of a warm start (Controller::embed_in).
const WARM_START_INTEGRATOR_OFFSET: f64 = 1e-4;

/// Forms in an order where every form comes after the forms it contains.
fn nesting_rank(kind: ControllerKind) -> u8 {
    match kind {
        ControllerKind::P => 0,
        ControllerKind::Pd => 1,
        ControllerKind::Pi => 2,
        ControllerKind::Lead => 3,
        ControllerKind::Pid => 4,
        ControllerKind::PidLead => 5,
    }
}

/// Whether a controller of the form `small` is one of the form `big` (with some parameters at
/// zero or cancelling: [`Controller::embed_in`]): P is in every form, PD in lead and PID, PI in
/// PID, and every form in PIDlead.
fn contains(big: ControllerKind, small: ControllerKind) -> bool {
    use ControllerKind as K;
    match (big, small) {
        (K::P, _) => false,
        (K::Pd | K::Pi, s) => s == K::P,
        (K::Lead, s) => matches!(s, K::P | K::Pd),
        (K::Pid, s) => matches!(s, K::P | K::Pd | K::Pi),
        (K::PidLead, s) => s != K::PidLead,
    }
}

/// The starts a tuner of `kind` refines besides its own best: the form's pole-placement design
/// and the tuned designs of the forms it contains ([`contains`]), in nesting order.
fn warm_starts(kind: ControllerKind, placed: &[DesignOutcome], tuned: &[Tuned]) -> Vec<Controller> {
    let own = placed
        .iter()
        .find(|d| d.kind == kind)
        .map(|d| d.predicted.controller);
    let smaller = tuned
        .iter()
        .filter(|(k, _)| contains(kind, *k))
        .filter_map(|(_, t)| t.as_ref().ok())
        .filter_map(|d| {
            d.predicted
                .controller
                .embed_in(kind, WARM_START_INTEGRATOR_OFFSET)
        });
    own.into_iter().chain(smaller).collect()
}

/// The tuner's options from the configuration, with the starts that are stable on every model.
fn tune_options(
    config: &RunConfig,
    kind: ControllerKind,
    inputs: &DesignInputs<'_>,
    starts: &[Controller],
) -> Result<TuneOptions> {
    let mut options = TuneOptions::for_plant(kind, inputs.plant, inputs.reference)?;
    options.candidates = config.design.candidates;
    options.seed = config.design.seed;
    options.robustness = config.design.robustness;
    options.constraints = config.design.constraints;
    options.load_step_v = inputs.load_step_v;
    options.hold_error_weight = config.design.hold_error_weight;
    let stable_everywhere = |start: &Controller| {
        inputs.models.iter().all(|g| {
            Simulation::new(g, start, &inputs.loop_options).is_ok()
                && Loop::at_plant_rate(start, g)
                    .and_then(|l| l.stability())
                    .is_ok_and(|s| s.stable)
        })
    };
    for start in starts {
        if start.kind() == kind && stable_everywhere(start) && !options.starts.contains(start) {
            options.starts.push(*start);
        }
    }
    Ok(options)
}

fn outcome_of_analytic(inputs: &DesignInputs<'_>, a: &AnalyticDesign) -> Result<DesignOutcome> {
    let (plant, reference) = (inputs.plant, inputs.reference);
    Ok(DesignOutcome {
        kind: a.kind,
        method: DesignMethod::PolePlacement,
        rule: format!(
            "pole placement at ζ = {:.3}, ωn = {:.3} rad/s: {}",
            a.target.damping_ratio, a.target.natural_frequency_rad_s, a.rule
        ),
        predicted: evaluate_design(plant, &a.controller, reference, &inputs.loop_options)?,
        root_locus: locus_of(plant, &a.controller)?,
        analytic: Some(a.clone()),
        tuning: None,
        lab: None,
        ensemble: None,
        submitted: false,
        score: None,
        choice: String::new(),
        counter_example: false,
    })
}

fn outcome_of_tuned(inputs: &DesignInputs<'_>, tuned: &TuneResult) -> Result<DesignOutcome> {
    let (plant, reference) = (inputs.plant, inputs.reference);
    let score = &tuned.best_score;
    let robustness = match tuned.options.robustness {
        Robustness::WorstCase => "worst-case",
        Robustness::Mean => "mean",
    };
    Ok(DesignOutcome {
        kind: tuned.kind,
        method: DesignMethod::Tuned,
        rule: format!(
            "tuned: lowest {robustness} RMS over {} model(s) of {} candidates, then COBYLA, \
             subject to the constraints",
            score.rms_per_model_counts.len(),
            tuned.candidates_evaluated
        ),
        predicted: evaluate_design(plant, &tuned.best, reference, &inputs.loop_options)?,
        root_locus: locus_of(plant, &tuned.best)?,
        analytic: None,
        tuning: Some(TuningSummary {
            candidates_evaluated: tuned.candidates_evaluated,
            candidates_passing_cheap_checks: tuned.candidates_passing_cheap_checks,
            objective_rms_error_counts: score.rms_error_counts,
            rms_per_model_counts: score.rms_per_model_counts.clone(),
            pareto_front: tuned.pareto_front.clone(),
            global_best_rms_error_counts: tuned.global_best_score.rms_error_counts,
            local_evaluations: tuned.local_evaluations,
            sampling: tuned.options.sampling,
            seed: tuned.options.seed,
            best_score: tuned.best_score.clone(),
        }),
        lab: None,
        ensemble: None,
        submitted: false,
        score: None,
        choice: String::new(),
        counter_example: false,
    })
}

fn locus_of(plant: &TransferFunction<Discrete>, controller: &Controller) -> Result<RootLocus> {
    let shape = Loop::unit_gain(controller, plant)?;
    root_locus(shape.loop_gain(), &RootLocusOptions::default())
}

/// Whether the lab implements `kind` (lead, PD, PID, PIDlead); P and PI are the brief's
/// counter-examples, shown but not submitted.
pub fn is_lab_form(kind: ControllerKind) -> bool {
    !matches!(kind, ControllerKind::P | ControllerKind::Pi)
}

/// The submitted design of each lab form before the rig is seen: the tuned one when there is
/// one, else pole placement.
fn mark_submitted(designs: &mut [DesignOutcome]) {
    for kind in ControllerKind::ALL {
        let tuned = designs
            .iter()
            .position(|d| d.kind == kind && d.method == DesignMethod::Tuned);
        let analytic = designs
            .iter()
            .position(|d| d.kind == kind && d.method == DesignMethod::PolePlacement);
        let chosen = tuned.or(analytic).filter(|_| is_lab_form(kind));
        for (i, d) in designs.iter_mut().enumerate() {
            if d.kind != kind {
                continue;
            }
            d.submitted = chosen == Some(i);
            d.choice = if !is_lab_form(kind) {
                "a counter-example: the lab does not implement this form".into()
            } else if d.submitted {
                "submitted: the tuned design of its form (no rig evaluation)".into()
            } else {
                "not submitted: the tuned design of its form is".into()
            };
        }
    }
}

/// Largest share of saturated samples on the rig for a design to be submitted (the
/// specification's, [`crate::design::specs::MAX_SATURATED_FRACTION`]).
pub const MAX_LAB_SATURATED_FRACTION: f64 = crate::design::specs::MAX_SATURATED_FRACTION;

/// Why `d` cannot be submitted on its rig runs (`None`: it can): a missed specification over
/// the model set, a command saturated on over 5 % of the samples or the bumpers hit on any rig
/// of the ensemble (the first such rig named).
fn rig_rejection(d: &DesignOutcome, c: &Constraints) -> Option<String> {
    let e = d.ensemble.as_ref()?;
    if let Some(b) = binding_constraint(d, c).filter(|b| b.starts_with("misses")) {
        return Some(b);
    }
    if let Some(i) = (0..e.saturated_fraction.len())
        .find(|&i| e.saturated_fraction[i] > MAX_LAB_SATURATED_FRACTION)
    {
        return Some(format!(
            "saturates {:.1} % of samples on {} (limit 5 %)",
            100.0 * e.saturated_fraction[i],
            e.rig_name(i)
        ));
    }
    let bumped = e.hit_bumpers.iter().position(|&b| b)?;
    Some(format!("hits the bumpers on {}", e.rig_name(bumped)))
}

/// The ensemble in words: "the 5 rigs (the lab rig and 4 varied by up to ±20 %)".
fn ensemble_words(e: &EnsembleFigures) -> String {
    match e.seeds.len() {
        0 => "the lab rig".into(),
        n => format!(
            "the {} rigs (the lab rig and {n} varied by up to ±{} %)",
            n + 1,
            100.0 * e.variation_fraction
        ),
    }
}

/// The submitted design of each lab form chosen on the rigs: of its placed and tuned designs,
/// the one with the lowest worst-case RMS over the lab rig and its varied rigs
/// ([`EnsembleFigures::worst_rms_error_counts`]) among those that meet every design constraint:
/// the tuners' limits `c` over the model set (its PM limit is the tuners' 30°, below the lab's
/// 40°, which the report flags) and on every rig not saturated over 5 %, off the bumpers; when none does,
/// the tuned design stays, its misses named. Each design's [`DesignOutcome::choice`] says why.
pub fn choose_on_rig(designs: &mut [DesignOutcome], c: &Constraints) {
    for kind in ControllerKind::ALL.into_iter().filter(|k| is_lab_form(*k)) {
        let worst = |d: &DesignOutcome| d.ensemble.as_ref().map(|e| e.worst_rms_error_counts);
        let best = designs
            .iter()
            .enumerate()
            .filter(|(_, d)| d.kind == kind && rig_rejection(d, c).is_none())
            .filter_map(|(i, d)| Some((i, worst(d)?)))
            .min_by(|a, b| a.1.total_cmp(&b.1));
        for (i, d) in designs
            .iter_mut()
            .enumerate()
            .filter(|(_, d)| d.kind == kind)
        {
            let Some(e) = &d.ensemble else {
                continue; // not run on a rig: the choice before the rig stands
            };
            let own = format!(
                "worst-case RMS {:.2} counts over {}, {:.2} on the lab rig",
                e.worst_rms_error_counts,
                ensemble_words(e),
                e.rms_error_counts[0]
            );
            let why = rig_rejection(d, c);
            if let Some((chosen, _)) = best {
                d.submitted = i == chosen;
            }
            d.choice = match (why, best) {
                (_, Some((chosen, _))) if i == chosen => format!(
                    "submitted: the lowest worst-case lab RMS over the rigs of its form among \
                     the designs that meet every design constraint (the tuners' limits over the \
                     model set; on every rig at most 5 % saturated, off the bumpers) ({own})"
                ),
                (Some(why), None) if d.submitted => format!(
                    "submitted although it {why}: no design of its form meets every design \
                     constraint, so the tuned one stays ({own})"
                ),
                (Some(why), _) => format!("not submitted: it {why} ({own})"),
                (None, best) => format!(
                    "not submitted: {own}, above the submitted design's worst case {:.2}",
                    best.map_or(f64::NAN, |b| b.1)
                ),
            };
        }
    }
}

/// A constraint this close to its limit (as a share of it) binds ([`binding_constraint`]).
pub const BINDING_SLACK: f64 = 0.05;

/// The tightest met constraint in words: it binds within [`BINDING_SLACK`], else it is only the
/// nearest to its limit, with the share to spare.
fn tightest_words(figure: &str, slack_fraction: f64) -> String {
    if slack_fraction <= BINDING_SLACK {
        format!("binds: {figure}")
    } else {
        format!(
            "comes nearest its limit: {figure}, {:.0} % to spare",
            100.0 * slack_fraction
        )
    }
}

/// The constraint that binds `d` over the model set: `binds: …` with the tightest figure when it
/// meets every one and that one is within [`BINDING_SLACK`] of its limit, `comes nearest its limit: …`
/// (with the share to spare) when even the tightest has more room, else `misses: …` with every
/// missed one; `None` without a score.
pub fn binding_constraint(d: &DesignOutcome, c: &Constraints) -> Option<String> {
    let s = d.score.as_ref()?;
    let all = s.bindings(c);
    let missed: Vec<String> = all
        .iter()
        .filter(|b| b.slack_fraction < 0.0)
        .map(|b| b.figure.clone())
        .chain((s.spectral_radius >= 1.0).then(|| "closed loop unstable".to_string()))
        .collect();
    if missed.is_empty() {
        all.first()
            .map(|b| tightest_words(&b.figure, b.slack_fraction))
    } else {
        Some(format!("misses: {}", missed.join("; ")))
    }
}

#[cfg(test)]
mod tests {
    use super::tightest_words;

    /// Ms 2.0000 of 2 binds; Ms 1.28 of 2 (36 % to spare) is only the nearest to its limit.
    #[test]
    fn a_constraint_binds_only_near_its_limit() {
        assert_eq!(
            tightest_words("Ms 2.0000 (limit 2)", 0.0),
            "binds: Ms 2.0000 (limit 2)"
        );
        assert_eq!(
            tightest_words("PM 31.2000° (limit 30°)", 0.04),
            "binds: PM 31.2000° (limit 30°)"
        );
        assert_eq!(
            tightest_words("Ms 1.2794 (limit 2)", 0.3603),
            "comes nearest its limit: Ms 1.2794 (limit 2), 36 % to spare"
        );
    }
}
