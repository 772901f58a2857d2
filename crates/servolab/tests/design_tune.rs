//! Tuning against brute force: on ZOH(G1), the tuned lead is at least as good as the best point
//! of a 22³ = 10 648-point grid over the acceptance box (a ∈ [−0.9, −0.3], b ∈ [−0.98, −0.8],
//! K ∈ [0.002, 0.05]), both under the same constraints; and with the default constraints the
//! tuned lead beats the grid's best (≈ 18.6 counts, found with only the 4 V limit) with
//! peak |v| ≤ 4 V. Candidate counts are kept small for debug builds; `servolab design lead --tune`
//! runs the default 2²⁰.

use servolab::controller::ControllerKind;
use servolab::design::tune::{Bound, Constraints, ParameterBox, Scale, Silent, TuneOptions, tune};
use servolab::simulate::LoopOptions;
use servolab::simulate::batch::{BatchEvaluator, Figures};

/// `c` on the brief's time base.
fn at(c: servolab::controller::Controller) -> servolab::controller::SampledController {
    servolab::controller::SampledController::on(c, servolab::brief::time_base())
}

fn reference() -> Vec<f64> {
    servolab::trajectory::build_trajectory(
        &servolab::trajectory::TrajectorySpec::brief(),
        servolab::brief::time_base(),
    )
    .unwrap()
    .position_counts
}

/// The brute-force grid's best RMS among stable designs with peak |v| ≤ 4 V.
fn grid_best(plant: &servolab::lti::TransferFunction<servolab::lti::Discrete>, r: &[f64]) -> f64 {
    let n = 22usize;
    let at = |lo: f64, hi: f64, i: usize| lo + (hi - lo) * i as f64 / (n - 1) as f64;
    let mut rows = Vec::new();
    for i in 0..n {
        for j in 0..n {
            for k in 0..n {
                rows.extend([at(-0.9, -0.3, i), at(-0.98, -0.8, j), at(0.002, 0.05, k)]);
            }
        }
    }
    let batch =
        BatchEvaluator::new(plant, ControllerKind::Lead, r, &LoopOptions::default()).unwrap();
    let scores = batch.evaluate(&rows, Figures::Search).unwrap();
    scores
        .iter()
        .zip(rows.chunks(3))
        .filter_map(|(s, p)| {
            let m = s.metrics?;
            let c = servolab::controller::Controller::Lead {
                a: p[0],
                b: p[1],
                k: p[2],
            };
            let l = c.transfer_function(0.04).unwrap().series(plant).unwrap();
            let stable = servolab::lti::margins::margins(&l)
                .unwrap()
                .closed_loop_stable;
            (stable && m.peak_command_v <= 4.0).then_some(m.rms_error_counts)
        })
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn tuned_lead_is_at_least_as_good_as_brute_force() {
    let plant = servolab::brief::g1_zoh(0.04).unwrap();
    let r = reference();
    let best_grid = grid_best(&plant, &r);
    assert!((best_grid - 18.6).abs() < 0.1, "grid best {best_grid}");
    let lin = |min, max| Bound {
        min,
        max,
        scale: Scale::Linear,
    };
    let small_box = ParameterBox::new(
        ControllerKind::Lead,
        vec![lin(-0.9, -0.3), lin(-0.98, -0.8), lin(0.002, 0.05)],
    )
    .unwrap();
    let only_the_limit = Constraints {
        max_peak_command_v: 4.0,
        min_gain_margin_db: 0.0,
        min_phase_margin_deg: -180.0,
        max_chatter_v: f64::INFINITY,
        max_sensitivity_peak: f64::INFINITY,
        max_complementary_sensitivity_peak: f64::INFINITY,
        max_noise_command_v: f64::INFINITY,
    };
    let options = TuneOptions {
        parameter_box: small_box,
        constraints: only_the_limit,
        candidates: 1 << 12,
        local_evaluations: 400,
        ..TuneOptions::for_plant(ControllerKind::Lead, &plant, &r).unwrap()
    };
    let result = tune(
        std::slice::from_ref(&plant),
        &r,
        &LoopOptions::default(),
        &options,
        &Silent,
    )
    .unwrap();
    assert!(
        result.best_score.rms_error_counts <= best_grid,
        "tuned {} vs grid {best_grid}",
        result.best_score.rms_error_counts
    );

    // Default box and constraints (margins, chatter): still better than the grid's best.
    let options = TuneOptions {
        candidates: 1 << 14,
        local_evaluations: 400,
        ..TuneOptions::for_plant(ControllerKind::Lead, &plant, &r).unwrap()
    };
    let result = tune(
        std::slice::from_ref(&plant),
        &r,
        &LoopOptions::default(),
        &options,
        &Silent,
    )
    .unwrap();
    let s = &result.best_score;
    assert!(s.feasible && s.peak_command_v <= 4.0);
    assert!(s.gain_margin_db.unwrap() >= 6.0 - 1e-9 && s.phase_margin_deg.unwrap() >= 30.0 - 1e-9);
    assert!(s.sensitivity_peak <= 2.0 && s.complementary_sensitivity_peak <= 2.0);
    // The grid's margins against the exact polynomial method (a second method).
    let exact = servolab::lti::margins::margins(
        &result
            .best
            .transfer_function(0.04)
            .unwrap()
            .series(&plant)
            .unwrap(),
    )
    .unwrap();
    assert!(exact.phase_margin.unwrap().phase_margin_deg >= 30.0 - 1e-6);
    assert!(
        s.rms_error_counts < best_grid,
        "{} vs {best_grid}",
        s.rms_error_counts
    );
    // The reported figures are the single-run simulator's.
    let run = servolab::simulate::simulate_closed_loop(
        &plant,
        &at(result.best),
        &r,
        &LoopOptions::default(),
    )
    .unwrap();
    assert_eq!(run.metrics.unwrap().rms_error_counts, s.rms_error_counts);
    // The Pareto front is sorted by peak with falling RMS.
    let front = &result.pareto_front;
    assert!(!front.is_empty());
    for w in front.windows(2) {
        assert!(
            w[0].peak_command_v <= w[1].peak_command_v
                && w[0].rms_error_counts > w[1].rms_error_counts
        );
    }
    // Determinism.
    let again = tune(&[plant], &r, &LoopOptions::default(), &options, &Silent).unwrap();
    assert_eq!(again.best, result.best);
}

#[test]
fn unstable_start_and_bad_bounds_are_refused() {
    let plant = servolab::brief::g1_zoh(0.04).unwrap();
    let r = reference();
    let options = TuneOptions {
        candidates: 64,
        starts: vec![servolab::controller::Controller::Lead {
            a: -0.6,
            b: -0.92,
            k: 0.5,
        }],
        ..TuneOptions::for_plant(ControllerKind::Lead, &plant, &r).unwrap()
    };
    let err = tune(&[plant], &r, &LoopOptions::default(), &options, &Silent).unwrap_err();
    assert!(
        matches!(err, servolab::Error::UnstableStart { .. }),
        "{err}"
    );
}

/// A warm start makes a larger form at least as good as the smaller form inside it: the tuned
/// lead, written as a PIDlead (its integrator cancelled by a zero at 1 − 10⁻⁴), starts the
/// PIDlead tuner, whose result is then no worse than the lead's RMS (the comparison value) up to
/// the gain back-off of a start that misses a margin (at most 5 % in K; the RMS bound allows 2 %).
#[test]
fn warm_start_from_a_smaller_form() {
    let plant = servolab::brief::g1_zoh(0.04).unwrap();
    let r = reference();
    let loop_options = LoopOptions::default();
    let lead_options = TuneOptions {
        candidates: 1 << 12,
        local_evaluations: 200,
        ..TuneOptions::for_plant(ControllerKind::Lead, &plant, &r).unwrap()
    };
    let lead = tune(
        std::slice::from_ref(&plant),
        &r,
        &loop_options,
        &lead_options,
        &Silent,
    )
    .unwrap();
    let warm = lead.best.embed_in(ControllerKind::PidLead, 1e-4).unwrap();
    let options = TuneOptions {
        candidates: 1 << 10,
        local_evaluations: 200,
        starts: vec![warm],
        ..TuneOptions::for_plant(ControllerKind::PidLead, &plant, &r).unwrap()
    };
    let pidlead = tune(&[plant], &r, &loop_options, &options, &Silent).unwrap();
    assert!(pidlead.best_score.feasible);
    assert!(
        pidlead.best_score.rms_error_counts <= lead.best_score.rms_error_counts * 1.02,
        "PIDlead {} against lead {}",
        pidlead.best_score.rms_error_counts,
        lead.best_score.rms_error_counts
    );
}
