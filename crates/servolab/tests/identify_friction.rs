//! The friction structures (offset, Coulomb) against an independent fit, and on the virtual rig
//! with its dry friction on and off, for every experiment kind (the brief's, zero-mean, closed
//! loop by the indirect method).
//!
//! Fixture: `tests/fixtures/friction_oracle.json`, written by `tools/oracles/friction_oracle.py`
//! (Python 3.11.7, numpy 2.4.6, scipy 1.17.1; versions also recorded in the file; run it from
//! the repository root with `python3 tools/oracles/friction_oracle.py`): two 501-sample data sets
//! from the ZOH of G1 with a −0.15 V input offset (one-way rotation) and with −0.15 sgn(velocity)
//! V (reversing), noise and integer rounding. ARX (friction in the equation): numpy `lstsq`
//! (LAPACK gelsd), tolerance 1e-9 relative per coefficient. OE (friction at the input, through
//! B, in volts), offset and Coulomb: see [`output_error_matches`]; the Coulomb input column of
//! the fits (the mode-period mean sign of the measured velocity) must equal the oracle's.

use rayon::prelude::*;
use serde::Deserialize;
use servolab::identify::FittedModel;
use servolab::identify::input_friction::{coulomb_input, mode_period_samples};
use servolab::identify::{
    Feedback, FrictionTerm, Identification, IdentifyOptions, ImposedInputTerms, Method,
    ModelStructure, OeOptions, Segment, fit_arx, identify, refine_output_error,
};
use servolab::lab::experiment::{
    ExperimentDesign, ExperimentKind, closed_loop_feedback, run_experiments, run_experiments_of,
    run_lab_experiments_of,
};
use servolab::lab::rig::{DryFriction, RigParameters};

#[derive(Deserialize)]
struct Set {
    input_v: Vec<f64>,
    output_counts: Vec<f64>,
    /// The oracle's Coulomb input w(m) of output error's fits.
    coulomb_input: Vec<f64>,
}

#[derive(Deserialize)]
struct Sets {
    one_way: Set,
    reversing: Set,
}

#[derive(Deserialize)]
struct Fit {
    data: String,
    method: String,
    variant: String,
    order: usize,
    friction: String,
    a: Vec<f64>,
    b: Vec<f64>,
    /// The equation's friction coefficient (ARX).
    c: Option<f64>,
    /// The input friction, volts (OE).
    f: Option<f64>,
    /// Sum of squared simulation errors at the optimum (output error only).
    sse: Option<f64>,
}

#[derive(Deserialize)]
struct Fixture {
    sample_time_s: f64,
    sets: Sets,
    fits: Vec<Fit>,
}

fn agree(what: &str, ours: &[f64], theirs: &[f64], tolerance: f64) {
    assert_eq!(ours.len(), theirs.len(), "{what}: lengths");
    for (i, (x, r)) in ours.iter().zip(theirs).enumerate() {
        assert!(
            (x - r).abs() <= tolerance * r.abs(),
            "{what}[{i}]: servolab {x:e}, oracle {r:e}, relative {:e}",
            (x - r).abs() / r.abs()
        );
    }
}

#[test]
fn offset_and_coulomb_fits_match_numpy_and_scipy() {
    let text = include_str!("fixtures/friction_oracle.json");
    let fixture: Fixture = serde_json::from_str(text).unwrap();
    let t = fixture.sample_time_s;
    for set in [&fixture.sets.one_way, &fixture.sets.reversing] {
        // The oracle's window is 25/7.5 intervals, the mode period at the fixture's T = 0.04 s.
        assert_eq!(
            coulomb_input(&set.output_counts, mode_period_samples(t)),
            set.coulomb_input
        );
    }
    for fit in &fixture.fits {
        let set = match fit.data.as_str() {
            "one_way" => &fixture.sets.one_way,
            _ => &fixture.sets.reversing,
        };
        let segment = Segment {
            experiment: &fit.data,
            first_sample: 0,
            input_v: &set.input_v,
            output_counts: &set.output_counts,
        };
        let term = match fit.friction.as_str() {
            "offset" => FrictionTerm::Offset,
            _ => FrictionTerm::Coulomb,
        };
        let structure = match fit.variant.as_str() {
            "free" => ModelStructure::free(fit.order),
            _ => ModelStructure::integrator_imposed(fit.order, ImposedInputTerms::SameAsOrder),
        }
        .with_friction(term);
        let arx = fit_arx(&[segment], &structure, t).unwrap();
        if fit.method == "oe" {
            output_error_matches(fit, &segment, &arx, t);
            continue;
        }
        let what = format!("arx {} on {}", structure.label(arx.method), fit.data);
        agree(&format!("{what} a"), &arx.a, &fit.a, 1e-9);
        agree(&format!("{what} b"), &arx.b, &fit.b, 1e-9);
        agree(
            &format!("{what} c"),
            &[arx.friction_coefficient()],
            &[fit.c.unwrap()],
            1e-9,
        );
    }
}

/// Output error with the friction at the input (f in volts; a Coulomb sign from the measured
/// velocity over one mode period, fixed before the fit) against scipy's `least_squares` (LM,
/// tolerances 1e-15), three ways:
///
/// 1. servolab's output-error criterion at scipy's optimum (a refinement of no iterations)
///    gives scipy's squared error to 1e-9 (the same recursion on u + f·w, computed
///    independently);
/// 2. servolab's refinement started at scipy's optimum stays there: every parameter within 1e-9
///    relative (with w fixed the criterion is smooth: scipy's point is servolab's optimum too;
///    measured 4e-14 offset, 5e-13 Coulomb);
/// 3. from the ARX start both structures reach scipy's parameters to 1e-7 relative (both stop
///    on a relative cost change, so parameters agree to about the square root of the cost
///    tolerance 1e-14; measured 2e-12 offset, 4.2e-9 Coulomb).
fn output_error_matches(fit: &Fit, segment: &Segment<'_>, arx: &FittedModel, t: f64) {
    let what = format!(
        "oe {} on {}",
        arx.structure.label(Method::OutputError),
        fit.data
    );
    let f = fit.f.unwrap();
    let mut at_scipy = arx.clone();
    at_scipy.a = fit.a.clone();
    at_scipy.b = fit.b.clone();
    at_scipy.friction.as_mut().unwrap().equivalent_input_v = f;
    let evaluate = OeOptions {
        max_iterations: 0,
        relative_tolerance: 0.0,
    };
    let at = refine_output_error(&[*segment], &at_scipy, t, &evaluate).unwrap();
    let sse = at.criteria.loss * at.criteria.rows as f64;
    let oracle = fit.sse.unwrap();
    assert!(
        (sse / oracle - 1.0).abs() < 1e-9,
        "{what}: criterion at scipy's optimum: servolab {sse}, scipy {oracle}"
    );
    let options = OeOptions {
        max_iterations: 500,
        relative_tolerance: 1e-14,
    };
    let stays = refine_output_error(&[*segment], &at_scipy, t, &options).unwrap();
    let scipy: Vec<f64> = fit.a.iter().chain(&fit.b).copied().chain([f]).collect();
    agree(
        &format!("{what} from scipy's optimum"),
        &stays.parameters(),
        &scipy,
        1e-9,
    );
    let ours = refine_output_error(&[*segment], arx, t, &options).unwrap();
    agree(&what, &ours.parameters(), &scipy, 1e-7);
}

/// The rig's true velocity gain K of K/(s(s + p)): Ka·Kt/J · 4000/2π (the rig file).
fn true_k(rig: &RigParameters) -> f64 {
    rig.amplifier.gain_a_per_v * rig.motor.torque_constant_n_m_per_a / rig.motor.inertia_kg_m2
        * rig.encoder.counts_per_rad()
}

/// Coulomb friction in volts of command: Tc / (Kt·Ka).
fn true_coulomb_v(rig: &RigParameters) -> f64 {
    rig.friction.coulomb_n_m / (rig.motor.torque_constant_n_m_per_a * rig.amplifier.gain_a_per_v)
}

/// The identification of `kind`'s experiments on `rig` with `seed` (closed-loop data by the
/// indirect method, with the experiment's known PD).
fn identify_kind(kind: ExperimentKind, rig: &RigParameters, seed: u64) -> Identification {
    let set = run_experiments_of(kind, rig, &ExperimentDesign::default(), seed).unwrap();
    let feedback = match kind {
        ExperimentKind::ClosedLoop => closed_loop_feedback(),
        ExperimentKind::Brief | ExperimentKind::ZeroMean => Feedback::OpenLoop,
    };
    let options = IdentifyOptions {
        feedback,
        ..IdentifyOptions::default()
    };
    identify(&set, &options).unwrap()
}

/// The recommended model's K of K/(s(s + p)) and p, after checking it has no real zero above 1.
fn k_and_p(id: &Identification, what: &str) -> (f64, f64) {
    let m = id.recommended();
    assert!(
        m.zeros_z.iter().all(|z| z.im != 0.0 || z.re <= 1.0),
        "{what}: {} zeros {:?}",
        m.label,
        m.zeros_z
    );
    let tau = m.reading.time_constant_s.unwrap();
    (
        m.reading.velocity_gain_counts_per_s_per_v.unwrap() / tau,
        1.0 / tau,
    )
}

/// K within `k_tolerance` of `rig`'s (the acceptance's is 1 %), p within 2 %, no real zero
/// above 1, the mode model at 7.5 Hz ± 1 %, and the method the identification says it used;
/// returns the identification.
fn check_acceptance(kind: ExperimentKind, rig: &RigParameters, k_tolerance: f64) -> Identification {
    let p_true = rig.friction.viscous_n_m_s_per_rad / rig.motor.inertia_kg_m2;
    let id = identify_kind(kind, rig, 0);
    let what = format!("{kind:?} ({})", id.recommendation.label);
    let (k, p) = k_and_p(&id, &what);
    assert!(
        (k / true_k(rig) - 1.0).abs() < k_tolerance,
        "{what}: K = {k}"
    );
    assert!((p / p_true - 1.0).abs() < 0.02, "{what}: p = {p}");
    let mode = id.mode_model().expect("the data show the beam mode");
    let hz = mode.reading.modes[0].natural_frequency_hz;
    assert!((hz / 7.5 - 1.0).abs() < 0.01, "{what}: mode {hz} Hz");
    let closed = kind == ExperimentKind::ClosedLoop;
    assert_eq!(
        id.method.contains("indirect"),
        closed,
        "{what}: {}",
        id.method
    );
    id
}

/// Acceptance of the friction issue on the default rig, seed 0, for every experiment kind
/// ([`check_acceptance`], and the Coulomb level within 15 %). Closed-loop data by the indirect
/// method; K read +2.46 % there while the friction term sat beside B(z) (−0.18 % with the mode
/// off, −0.02 % with the dry friction off), −0.15 % with it at the input, through B(z), and the
/// Coulomb sign of the simulated velocity. The zero-mean experiment read −1.12 % with that sign
/// (it rang with the beam mode, while the rig's friction follows the motor's velocity); with the
/// fits' sign from the measured velocity averaged over one mode period
/// ([`servolab::identify::input_friction`]) it reads −0.21 %, the closed loop −0.78 % (p −1.72 %),
/// the brief's +0.02 % (measured; every row in `docs/identification-sweep.md`).
#[test]
fn default_rig_reads_back_k_p_coulomb_and_the_mode() {
    let rig = RigParameters::default();
    for kind in [
        ExperimentKind::Brief,
        ExperimentKind::ZeroMean,
        ExperimentKind::ClosedLoop,
    ] {
        let id = check_acceptance(kind, &rig, 0.01);
        let coulomb = id.friction.coulomb_v.unwrap();
        assert!(
            (coulomb / true_coulomb_v(&rig) - 1.0).abs() < 0.15,
            "{kind:?}: Coulomb {coulomb} V"
        );
    }
}

/// The closed-loop experiment by the indirect method, on the default rig with its dry friction
/// off: within the acceptance ([`check_acceptance`]).
#[test]
fn closed_loop_data_identify_by_the_indirect_method_without_dry_friction() {
    let mut rig = RigParameters::default();
    rig.friction.dry = DryFriction::None;
    check_acceptance(ExperimentKind::ClosedLoop, &rig, 0.01);
}

/// The closed-loop experiment keeps the beam inside its bumpers (±1500 counts) and its command
/// inside ±4 V (unclipped, so the indirect method sees the test signal) on the default rig and
/// on rigs varied by 20 %, seeds 1–10.
#[test]
fn closed_loop_experiment_never_leaves_the_bumpers() {
    for seed in 0..=10 {
        let variation = if seed == 0 { 0.0 } else { 0.2 };
        let lab = run_lab_experiments_of(
            ExperimentKind::ClosedLoop,
            &RigParameters::default(),
            seed,
            variation,
        )
        .unwrap();
        for e in lab.set.experiments() {
            let peak = e.input_v().iter().fold(0.0, |m: f64, u| m.max(u.abs()));
            assert!(peak < 4.0, "seed {seed}: {} commands {peak} V", e.name());
        }
        for t in &lab.sidecar.travel {
            assert!(
                t.max_abs_counts < 1500.0,
                "seed {seed}: {} reaches {} counts",
                t.experiment,
                t.max_abs_counts
            );
        }
    }
}

#[test]
fn friction_free_data_give_a_zero_offset_within_its_uncertainty() {
    let mut rig = RigParameters::default();
    rig.friction.dry = DryFriction::None;
    let set = run_experiments(&rig, &ExperimentDesign::default(), 0).unwrap();
    let id = identify(&set, &IdentifyOptions::default()).unwrap();
    assert_eq!(id.friction.term, FrictionTerm::Offset);
    let (v, sd) = (
        id.friction.coulomb_v.unwrap(),
        id.friction.coulomb_std_dev_v.unwrap(),
    );
    // 2.576 σ: the 99 % interval. With friction on the same estimate is ~0.153 V (above).
    assert!(v.abs() < 2.576 * sd, "{v} ± {sd}");
    assert_eq!(id.friction.significant, Some(false));
}

/// Acceptance: vary = 0.2, seeds 1–10, every experiment kind: no real zero above 1; K within
/// 3 % of the varied rig's (measured, worst: brief +1.28 % at seed 1, zero-mean +2.17 % at
/// seed 4, closed loop −1.27 % at seed 2). Before the fits' Coulomb sign came from the measured
/// velocity over one mode period, zero-mean seed 2 recommended an oe6c at +3.08 %.
#[test]
fn varied_rigs_read_back_their_own_velocity_gain() {
    let kinds = [
        ExperimentKind::Brief,
        ExperimentKind::ZeroMean,
        ExperimentKind::ClosedLoop,
    ];
    let tolerance = 0.03;
    let cases: Vec<(ExperimentKind, u64)> = kinds
        .iter()
        .flat_map(|&kind| (1..=10).map(move |seed| (kind, seed)))
        .collect();
    let failures: Vec<String> = cases
        .par_iter()
        .filter_map(|&(kind, seed)| {
            let rig = RigParameters::default().vary(0.2, seed).unwrap();
            let id = identify_kind(kind, &rig, seed);
            let what = format!("{kind:?} seed {seed} ({})", id.recommendation.label);
            let (k, _) = k_and_p(&id, &what);
            ((k / true_k(&rig) - 1.0).abs() >= tolerance)
                .then(|| format!("{what}: K = {k}, rig {}", true_k(&rig)))
        })
        .collect();
    assert!(failures.is_empty(), "{failures:#?}");
}
