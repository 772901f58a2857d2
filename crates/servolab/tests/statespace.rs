//! Oracle tests of the state-space design (Part II) against scipy and python-control.
//!
//! The fixture `tests/fixtures/oracles/statespace.json` is written by
//! `tools/oracles/statespace.py` (python, numpy, scipy and python-control versions are recorded
//! in it). Its closed loops are independent Python transcriptions of `docs/domain.md`'s Part II loop.
//! Tolerances are stated at each assertion.

use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;
use serde_json::Value;
use servolab::lti::TransferFunction;
use servolab::lti::discretize::{Discretization, discretize};
use servolab::statespace::analysis::{
    controllability_matrix, observability_matrix, rank_report, require_controllable,
};
use servolab::statespace::controller::StateSpaceController;
use servolab::statespace::design::{
    AntiWindup, Design, DesignSpec, EstimatorSpec, FeedbackSpec, Feedforward, design,
};
use servolab::statespace::estimator::{EstimatorKind, EstimatorSource};
use servolab::statespace::place::{PlacementMethod, PoleSpec, place, z_plane_poles};
use servolab::statespace::realize::{
    characteristic_polynomial, controller_canonical, motor_physical, motor_with_mode,
    observer_canonical, position_velocity, transfer_function, zero_order_hold,
};
use servolab::statespace::riccati::{KalmanNoise, bryson_weights, dlqr, kalman};
use servolab::statespace::simulate::{SimulationOptions, simulate};
use servolab::statespace::{StateSpace, mfile};
use servolab::trajectory::{Trajectory, TrajectorySpec, build_trajectory};

const T: f64 = 0.04;
const X0: [f64; 2] = [20.0, -100.0];

fn fixture() -> Value {
    serde_json::from_str(include_str!("fixtures/oracles/statespace.json")).expect("fixture parses")
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .expect("array")
        .iter()
        .map(|x| x.as_f64().expect("number"))
        .collect()
}

/// Every entry within `rel` of the other, relative to the largest entry of the expected values.
fn assert_all_close(ours: &[f64], theirs: &[f64], rel: f64, what: &str) {
    assert_eq!(ours.len(), theirs.len(), "{what}: lengths");
    let scale = theirs.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for (i, (a, b)) in ours.iter().zip(theirs).enumerate() {
        assert!(
            (a - b).abs() <= rel * scale,
            "{what}[{i}]: {a} vs {b} (rel {:.3e})",
            (a - b).abs() / scale
        );
    }
}

fn row_major(m: &DMatrix<f64>) -> Vec<f64> {
    m.transpose().as_slice().to_vec()
}

fn g1() -> StateSpace {
    zero_order_hold(&motor_physical(6450.0, 0.4).unwrap(), T).unwrap()
}

fn g2() -> StateSpace {
    let wr = 2.0 * std::f64::consts::PI * 7.5;
    zero_order_hold(&motor_with_mode(6450.0, 0.4, wr, 0.03).unwrap(), T).unwrap()
}

fn pair(zeta: f64, wn_rad_s: f64) -> PoleSpec {
    PoleSpec::DampingFrequency { zeta, wn_rad_s }
}

fn reference() -> Trajectory {
    build_trajectory(&TrajectorySpec::brief(), servolab::brief::time_base()).unwrap()
}

/// ZOH by the matrix exponential against scipy's cont2discrete: 1e-12 relative to the largest
/// entry (two double-precision exponentials of these small, well-scaled systems).
#[test]
fn zoh_matches_scipy() {
    let f = fixture();
    for (name, sys) in [("zoh_g1", g1()), ("zoh_g2", g2())] {
        assert_all_close(&row_major(&sys.phi), &floats(&f[name]["phi"]), 1e-12, name);
        assert_all_close(
            sys.gamma.as_slice(),
            &floats(&f[name]["gamma"]),
            1e-12,
            name,
        );
    }
}

fn assert_same_tf(
    a: &TransferFunction<servolab::lti::Discrete>,
    b: &TransferFunction<servolab::lti::Discrete>,
    rel: f64,
    what: &str,
) {
    let (la, lb) = (a.denominator().leading(), b.denominator().leading());
    let scaled = |p: &servolab::poly::Polynomial, l: f64| -> Vec<f64> {
        p.descending().iter().map(|c| c / l).collect()
    };
    assert_all_close(
        &scaled(a.denominator(), la),
        &scaled(b.denominator(), lb),
        rel,
        what,
    );
    assert_all_close(
        &scaled(a.numerator(), la),
        &scaled(b.numerator(), lb),
        rel,
        what,
    );
}

/// Every realization reproduces its transfer function to 1e-12 (relative to the largest
/// coefficient): the physical models against the transfer-function ZOH of G1 and G2, the
/// canonical forms against the G(z) they were built from; and the position/velocity
/// transformation of an identified-style G(z) recovers the physical [θ, ω] model to 1e-9.
#[test]
fn realizations_reproduce_the_transfer_function() {
    let g1_tf = discretize(&servolab::brief::g1(), T, Discretization::ZeroOrderHold).unwrap();
    assert_same_tf(
        &transfer_function(&g1()).unwrap(),
        &g1_tf,
        1e-12,
        "physical G1",
    );
    let wr = 2.0 * std::f64::consts::PI * 7.5;
    let g2_s = TransferFunction::continuous(
        &[6450.0 * wr * wr],
        &(&servolab::poly::Polynomial::from_descending(&[1.0, 0.4, 0.0])
            * &servolab::poly::Polynomial::from_descending(&[1.0, 2.0 * 0.03 * wr, wr * wr]))
            .descending(),
    )
    .unwrap();
    let g2_tf = discretize(&g2_s, T, Discretization::ZeroOrderHold).unwrap();
    assert_same_tf(
        &transfer_function(&g2()).unwrap(),
        &g2_tf,
        1e-10,
        "physical G2",
    );
    for g in [&g1_tf, &g2_tf] {
        assert_same_tf(
            &transfer_function(&observer_canonical(g).unwrap()).unwrap(),
            g,
            1e-12,
            "observer",
        );
        assert_same_tf(
            &transfer_function(&controller_canonical(g).unwrap()).unwrap(),
            g,
            1e-12,
            "controller",
        );
    }
    let recovered = position_velocity(&observer_canonical(&g1_tf).unwrap()).unwrap();
    let physical = g1();
    assert_all_close(
        &row_major(&recovered.phi),
        &row_major(&physical.phi),
        1e-9,
        "Φ",
    );
    assert_all_close(
        recovered.gamma.as_slice(),
        physical.gamma.as_slice(),
        1e-9,
        "Γ",
    );
    assert_all_close(recovered.h.as_slice(), physical.h.as_slice(), 1e-9, "H");
}

/// ctrb/obsv against python-control to 1e-12 relative; rank against numpy's matrix_rank;
/// condition number against numpy's cond to 1e-6 (it is ≈1e6 for G2, so the last digits are
/// rounding of the singular values).
#[test]
fn controllability_and_observability_match_python_control() {
    let f = fixture();
    for (name, sys) in [("ctrb_g1", g1()), ("ctrb_g2", g2())] {
        let c = controllability_matrix(&sys.phi, &sys.gamma);
        let o = observability_matrix(&sys.phi, &sys.h);
        assert_all_close(&row_major(&c), &floats(&f[name]["matrix"]), 1e-12, name);
        assert_all_close(&row_major(&o), &floats(&f[name]["obsv"]), 1e-12, name);
        let (rc, ro) = (rank_report(&c), rank_report(&o));
        assert_eq!(rc.rank as u64, f[name]["rank"].as_u64().unwrap());
        assert_eq!(ro.rank as u64, f[name]["obsv_rank"].as_u64().unwrap());
        assert_all_close(
            &[rc.condition_number.unwrap()],
            &[f[name]["cond"].as_f64().unwrap()],
            1e-6,
            "cond",
        );
        assert_all_close(
            &[ro.condition_number.unwrap()],
            &[f[name]["obsv_cond"].as_f64().unwrap()],
            1e-6,
            "cond",
        );
    }
}

/// A mode the input cannot reach is refused by name.
#[test]
fn placement_is_refused_naming_the_unreachable_mode() {
    let sys = StateSpace::new(
        DMatrix::from_row_slice(2, 2, &[0.5, 0.0, 0.0, 0.9]),
        DVector::from_vec(vec![1.0, 0.0]),
        DVector::from_vec(vec![1.0, 1.0]),
        T,
        vec!["a".into(), "b".into()],
    )
    .unwrap();
    let message = require_controllable(&sys).unwrap_err().to_string();
    assert!(
        message.contains("z = 0.900000") && message.contains("unreachable"),
        "{message}"
    );
    let poles = z_plane_poles(&[pair(0.7, 10.0)], T).unwrap();
    assert!(place(&sys, &poles, PlacementMethod::Ackermann).is_err());
}

/// Ackermann and the orthogonal-Hessenberg method against python-control's acker and scipy's
/// place_poles: K to 1e-9 relative, placed poles to 1e-9; with a 4-fold pole (which scipy
/// refuses) the characteristic polynomial of Φ − ΓK equals (z − 0.8)⁴ to 1e-9 (a 4-fold
/// eigenvalue itself is only defined to about ε^¼ ≈ 1e-4, so it is checked through the
/// polynomial).
#[test]
fn placement_matches_acker_and_place_poles() {
    let f = fixture();
    let cases = [
        (g1(), vec![pair(0.7, 10.0)], "acker_g1", "place_g1"),
        (
            g2(),
            vec![pair(0.7, 10.0), pair(0.5, 40.0)],
            "acker_g2",
            "place_g2",
        ),
    ];
    for (sys, specs, acker_name, place_name) in cases {
        let poles = z_plane_poles(&specs, T).unwrap();
        for method in [
            PlacementMethod::Ackermann,
            PlacementMethod::OrthogonalHessenberg,
        ] {
            let p = place(&sys, &poles, method).unwrap();
            assert_all_close(&p.gain, &floats(&f[acker_name]["k"]), 1e-9, acker_name);
            assert_all_close(&p.gain, &floats(&f[place_name]["k"]), 1e-9, place_name);
            assert!(p.max_pole_error <= 1e-9, "{method:?}: {}", p.max_pole_error);
        }
    }
    let sys = g2();
    let repeated = vec![Complex64::new(0.8, 0.0); 4];
    let expected = [1.0, -3.2, 3.84, -2.048, 0.4096];
    for method in [
        PlacementMethod::Ackermann,
        PlacementMethod::OrthogonalHessenberg,
    ] {
        let p = place(&sys, &repeated, method).unwrap();
        assert_all_close(
            &p.gain,
            &floats(&f["acker_g2_repeated"]["k"]),
            1e-9,
            "repeated",
        );
        let closed = &sys.phi - &sys.gamma * DVector::from_vec(p.gain).transpose();
        assert_all_close(
            &characteristic_polynomial(&closed).descending(),
            &expected,
            1e-9,
            "(z-0.8)^4",
        );
    }
}

/// Nx, Nu, Nv and N̄ against numpy's solve of the same equations, 1e-12 relative.
#[test]
fn reference_gains_match_numpy() {
    let f = &fixture()["nbar_g1"];
    let d = design(
        &g1(),
        &DesignSpec {
            feedback: FeedbackSpec::Poles(vec![pair(0.7, 10.0)]),
            ..DesignSpec::default()
        },
    )
    .unwrap();
    assert_all_close(d.ramp.nx.as_slice(), &floats(&f["nx"]), 1e-12, "Nx");
    assert!((d.ramp.nu - f["nu"].as_f64().unwrap()).abs() <= 1e-15, "Nu");
    assert_all_close(d.ramp.nv.as_slice(), &floats(&f["nv"]), 1e-12, "Nv");
    assert_all_close(&[d.nbar], &[f["nbar"].as_f64().unwrap()], 1e-12, "N̄");
}

fn with_estimator(kind: EstimatorKind, poles: Vec<PoleSpec>) -> EstimatorSpec {
    EstimatorSpec {
        kind,
        source: EstimatorSource::Poles { poles },
    }
}

/// Prediction, current and reduced-order gains from poles against python-control's place/acker
/// on the dual systems, 1e-9 relative.
#[test]
fn estimator_gains_match_python_control() {
    let f = &fixture()["estimators_g1"];
    let cases = [
        (
            EstimatorKind::Prediction,
            vec![pair(0.7, 30.0)],
            "prediction",
        ),
        (EstimatorKind::Current, vec![pair(0.7, 30.0)], "current"),
        (
            EstimatorKind::Reduced,
            vec![PoleSpec::SPlane { re: -30.0, im: 0.0 }],
            "reduced",
        ),
    ];
    for (kind, poles, name) in cases {
        let spec = DesignSpec {
            estimator: with_estimator(kind, poles),
            ..DesignSpec::default()
        };
        let d = design(&g1(), &spec).unwrap();
        let e = d.estimator.unwrap();
        assert_all_close(e.gain.as_slice(), &floats(&f[name]), 1e-9, name);
    }
}

/// dlqr against python-control's dlqr (K, 1e-9) and X against scipy's solve_discrete_are
/// (1e-9 relative to the largest entry); our Riccati residual ≤ 1e-12 relative.
#[test]
fn dlqr_matches_python_control_and_scipy() {
    let f = fixture();
    for (name, sys) in [("dlqr_g1", g1()), ("dlqr_g2", g2())] {
        let q = DMatrix::from_diagonal(&DVector::from_vec(floats(&f[name]["q"])));
        let reg = dlqr(&sys, &q, f[name]["r"].as_f64().unwrap()).unwrap();
        assert_all_close(reg.gain.as_slice(), &floats(&f[name]["k"]), 1e-9, name);
        assert_all_close(
            &row_major(&reg.riccati.x),
            &floats(&f[name]["x"]),
            1e-9,
            name,
        );
        assert!(
            reg.riccati.relative_residual <= 1e-12,
            "{name}: {}",
            reg.riccati.relative_residual
        );
    }
    let (q, r) = bryson_weights(&[50.0, 1500.0], 4.0).unwrap();
    assert_eq!(
        (q[(0, 0)], q[(1, 1)], r),
        (1.0 / 2500.0, 1.0 / 2_250_000.0, 1.0 / 16.0)
    );
}

/// The Kalman filter's current-form M (MATLAB dlqe) against M = P Hᵀ(HPHᵀ + R)⁻¹ from scipy's
/// DARE, and L = ΦM against python-control's dlqe L, 1e-9 relative.
#[test]
fn kalman_gains_match_both_conventions() {
    let f = &fixture()["kalman_g1"];
    let k = kalman(&g1(), &KalmanNoise::default()).unwrap();
    assert_all_close(&k.current_form_m, &floats(&f["m"]), 1e-9, "M");
    assert_all_close(
        &k.prediction_form_l,
        &floats(&f["python_control_l"]),
        1e-9,
        "L",
    );
    assert!(k.riccati_relative_residual <= 1e-12);
}

fn run_rms(plant: &StateSpace, d: &Design, x0: Option<Vec<f64>>) -> f64 {
    let r = reference();
    let c = StateSpaceController::new(d, &r).unwrap();
    let options = SimulationOptions {
        initial_state: x0,
        ..SimulationOptions::default()
    };
    simulate(plant, &c, &r.position_counts, &options)
        .unwrap()
        .metrics
        .rms_error_counts
}

/// The trajectory RMS of full-state, estimator, integral and LQR/Kalman designs against the
/// independent Python loop, 1e-9 counts (absolute).
#[test]
fn trajectory_rms_matches_the_python_loop() {
    let f = &fixture()["rms"];
    let poles = FeedbackSpec::Poles(vec![pair(0.7, 10.0)]);
    let base = DesignSpec {
        feedback: poles,
        method: PlacementMethod::Ackermann,
        ..DesignSpec::default()
    };
    let est = |kind, p| with_estimator(kind, p);
    let x0 = Some(X0.to_vec());
    let cases: Vec<(&str, StateSpace, DesignSpec, Option<Vec<f64>>)> = vec![
        ("full_state_nbar", g1(), base.clone(), None),
        (
            "full_state_trajectory",
            g1(),
            DesignSpec {
                feedforward: Feedforward::Trajectory,
                ..base.clone()
            },
            None,
        ),
        (
            "prediction_nbar",
            g1(),
            DesignSpec {
                estimator: est(EstimatorKind::Prediction, vec![pair(0.7, 30.0)]),
                ..base.clone()
            },
            x0.clone(),
        ),
        (
            "current_trajectory",
            g1(),
            DesignSpec {
                estimator: est(EstimatorKind::Current, vec![pair(0.7, 30.0)]),
                feedforward: Feedforward::Trajectory,
                ..base.clone()
            },
            x0.clone(),
        ),
        (
            "reduced_trajectory",
            g1(),
            DesignSpec {
                estimator: est(
                    EstimatorKind::Reduced,
                    vec![PoleSpec::SPlane { re: -30.0, im: 0.0 }],
                ),
                feedforward: Feedforward::Trajectory,
                ..base.clone()
            },
            x0.clone(),
        ),
        (
            "integral_prediction_nbar",
            g1(),
            DesignSpec {
                feedback: FeedbackSpec::Poles(vec![
                    pair(0.7, 10.0),
                    PoleSpec::SPlane { re: -10.0, im: 0.0 },
                ]),
                estimator: est(EstimatorKind::Prediction, vec![pair(0.7, 30.0)]),
                integral: Some(AntiWindup::ConditionalIntegration),
                ..base.clone()
            },
            x0.clone(),
        ),
        (
            "integral_saturating_prediction_nbar",
            g1(),
            DesignSpec {
                feedback: FeedbackSpec::Poles(vec![
                    pair(0.7, 25.0),
                    PoleSpec::SPlane { re: -25.0, im: 0.0 },
                ]),
                estimator: est(EstimatorKind::Prediction, vec![pair(0.7, 30.0)]),
                integral: Some(AntiWindup::ConditionalIntegration),
                ..base.clone()
            },
            x0.clone(),
        ),
        (
            "lqr_g2_kalman_current_trajectory",
            g2(),
            DesignSpec {
                feedforward: Feedforward::Trajectory,
                ..lqr_kalman_current(&base)
            },
            Some([X0, X0].concat()),
        ),
    ];
    for (name, plant, spec, x0) in cases {
        let d = design(&plant, &spec).unwrap();
        let rms = run_rms(&plant, &d, x0);
        let expected = f[name].as_f64().unwrap();
        assert!(
            (rms - expected).abs() <= 1e-9,
            "{name}: {rms} vs {expected}"
        );
    }
}

/// LQR with Bryson's weights (50 counts, 1500 counts/s, 4 V) and the current Kalman estimator
/// on the mode model's four states, the rest from `base`.
fn lqr_kalman_current(base: &DesignSpec) -> DesignSpec {
    DesignSpec {
        feedback: FeedbackSpec::Lqr {
            state_weights: vec![1.0 / 2500.0, 1.0 / 2.25e6, 1.0 / 2500.0, 1.0 / 2.25e6],
            command_weight: 1.0 / 16.0,
        },
        estimator: EstimatorSpec {
            kind: EstimatorKind::Current,
            source: EstimatorSource::Kalman {
                noise: KalmanNoise::default(),
            },
        },
        ..base.clone()
    }
}

/// Every component of the estimator error x − x̂ (plant = model, x̂(0) ≠ x(0)) satisfies the
/// recurrence whose characteristic polynomial is ∏(z − pᵢ) of the placed estimator poles, to
/// 1e-9 of the initial error: the error decays at exactly those poles.
#[test]
fn estimator_error_decays_at_the_placed_poles() {
    let cases = [
        (
            EstimatorKind::Prediction,
            vec![
                PoleSpec::SPlane { re: -20.0, im: 0.0 },
                PoleSpec::SPlane { re: -35.0, im: 0.0 },
            ],
        ),
        (EstimatorKind::Current, vec![pair(0.6, 25.0)]),
        (
            EstimatorKind::Reduced,
            vec![PoleSpec::SPlane { re: -15.0, im: 0.0 }],
        ),
    ];
    for (kind, poles) in cases {
        let spec = DesignSpec {
            estimator: with_estimator(kind, poles.clone()),
            ..DesignSpec::default()
        };
        let d = design(&g1(), &spec).unwrap();
        let r = reference();
        let c = StateSpaceController::new(&d, &r).unwrap();
        let options = SimulationOptions {
            initial_state: Some(X0.to_vec()),
            ..SimulationOptions::default()
        };
        let run = simulate(&g1(), &c, &r.position_counts, &options).unwrap();
        let errors = run.estimator_error.unwrap();
        let z = z_plane_poles(&poles, T).unwrap();
        let alpha = servolab::poly::Polynomial::from_roots(&z)
            .unwrap()
            .descending();
        let m = alpha.len() - 1;
        // The current estimator's first estimate already uses y(0), so start after sample 0.
        let start = 1;
        let scale = errors[start].iter().fold(0.0f64, |a, v| a.max(v.abs()));
        assert!(scale > 1.0, "{kind:?}: the initial error must be visible");
        for k in start..errors.len() - m {
            for i in 0..2 {
                let combination: f64 = (0..=m).map(|j| alpha[j] * errors[k + m - j][i]).sum();
                assert!(
                    combination.abs() <= 1e-9 * scale,
                    "{kind:?} k={k}: {combination}"
                );
            }
        }
    }
}

fn step_reference(level: f64, samples: usize) -> Trajectory {
    Trajectory {
        time_base: servolab::lti::Discrete::new(T).unwrap(),
        time_s: (0..samples).map(|k| k as f64 * T).collect(),
        position_counts: vec![level; samples],
        velocity_counts_per_s: vec![0.0; samples],
        acceleration_counts_per_s2: vec![0.0; samples],
    }
}

fn step_overshoot(d: &Design, level: f64) -> (f64, usize) {
    let r = step_reference(level, 150);
    let c = StateSpaceController::new(d, &r).unwrap();
    let run = simulate(&g1(), &c, &r.position_counts, &SimulationOptions::default()).unwrap();
    let peak = run
        .samples
        .output_counts
        .iter()
        .fold(f64::MIN, |a, &y| a.max(y));
    let saturated = run
        .samples
        .command_v
        .iter()
        .filter(|u| u.abs() >= 4.0)
        .count();
    ((peak - level) / level, saturated)
}

/// Anti-windup (issue 15): a step that holds the ±4 V limit for over 0.5 s overshoots, with the
/// integrator and conditional integration, by no more than the design without the integrator
/// plus 10 % of the step; without anti-windup the same integral design overshoots by far more
/// (so the test can fail).
#[test]
fn conditional_integration_prevents_windup() {
    let level = 6000.0;
    let plain = design(
        &g1(),
        &DesignSpec {
            feedback: FeedbackSpec::Poles(vec![pair(0.8, 12.0)]),
            ..DesignSpec::default()
        },
    )
    .unwrap();
    let integral_spec = |aw| DesignSpec {
        feedback: FeedbackSpec::Poles(vec![
            pair(0.8, 12.0),
            PoleSpec::SPlane { re: -12.0, im: 0.0 },
        ]),
        integral: Some(aw),
        ..DesignSpec::default()
    };
    let (plain_overshoot, _) = step_overshoot(&plain, level);
    let (guarded, saturated) = step_overshoot(
        &design(&g1(), &integral_spec(AntiWindup::ConditionalIntegration)).unwrap(),
        level,
    );
    let (wound, _) = step_overshoot(
        &design(&g1(), &integral_spec(AntiWindup::None)).unwrap(),
        level,
    );
    assert!(
        saturated as f64 * T > 0.5,
        "the limit is held for {} s",
        saturated as f64 * T
    );
    assert!(
        guarded <= plain_overshoot + 0.10,
        "{guarded} vs {plain_overshoot}"
    );
    assert!(
        wound > guarded + 0.10,
        "windup must show without anti-windup: {wound} vs {guarded}"
    );
}

/// The lab file reads back as the same design, bit for bit, and gives the same RMS.
#[test]
fn lab_file_round_trips() {
    let spec = DesignSpec {
        feedback: FeedbackSpec::Poles(vec![
            pair(0.7, 10.0),
            PoleSpec::SPlane { re: -10.0, im: 0.0 },
        ]),
        estimator: with_estimator(
            EstimatorKind::Reduced,
            vec![PoleSpec::SPlane { re: -30.0, im: 0.0 }],
        ),
        integral: Some(AntiWindup::ConditionalIntegration),
        feedforward: Feedforward::Trajectory,
        friction_feedforward_v: Some(0.15),
        ..DesignSpec::default()
    };
    let d = design(&g1(), &spec).unwrap();
    let rms = run_rms(&d.plant, &d, None);
    let text = mfile::to_text(&d, rms);
    let back = mfile::parse(&text).unwrap();
    assert_eq!(back.predicted_rms_error_counts, Some(rms));
    assert_eq!(back.design.plant.phi, d.plant.phi);
    assert_eq!(back.design.gain, d.gain);
    assert_eq!(back.design.integral, d.integral);
    assert_eq!(
        back.design.estimator.as_ref().unwrap().gain,
        d.estimator.as_ref().unwrap().gain
    );
    assert_eq!(run_rms(&d.plant, &back.design, None), rms);
    assert_eq!(mfile::file_name("gps", &d).unwrap(), "gpsssit.m");
    assert!(mfile::parse("Phi = [1 2; 3];\n").is_err());
}

/// The loop broken at the plant input, L(z), against the controller that runs on the rig: the
/// plant driven by a chirp-like u(k), the controller fed y(k) and its own v(k − 1) with r = 0, its
/// command v(k) equals −L(z) u(k) by L's difference equation to 1e-9 of the largest |v|; and
/// 1 + L = 0 at the closed-loop poles with the estimator poles (separation principle), to 1e-7
/// relative to |1 + L|'s scale (|den| at the pole), for every estimator kind, with and without
/// integral action, and the LQR with the Kalman estimator on the mode model.
#[test]
fn plant_input_loop_is_the_running_controller() {
    use servolab::simulate::LoopController;
    use servolab::statespace::loop_gain::plant_input_loop;
    let est = |kind, p| with_estimator(kind, p);
    let with_integral = |estimator| DesignSpec {
        feedback: FeedbackSpec::Poles(vec![
            pair(0.7, 10.0),
            PoleSpec::SPlane { re: -10.0, im: 0.0 },
        ]),
        estimator,
        // Open, the applied u(k − 1) is never the v(k − 1) computed: conditional integration
        // would read that as clipping. L is the loop unclipped, where the two integrate alike.
        integral: Some(AntiWindup::None),
        ..DesignSpec::default()
    };
    let cases: Vec<(&str, StateSpace, DesignSpec)> = vec![
        ("full state", g1(), DesignSpec::default()),
        (
            "prediction",
            g1(),
            DesignSpec {
                estimator: est(EstimatorKind::Prediction, vec![pair(0.7, 30.0)]),
                ..DesignSpec::default()
            },
        ),
        (
            "current",
            g1(),
            DesignSpec {
                estimator: est(EstimatorKind::Current, vec![pair(0.6, 25.0)]),
                ..DesignSpec::default()
            },
        ),
        (
            "reduced",
            g1(),
            DesignSpec {
                estimator: est(
                    EstimatorKind::Reduced,
                    vec![PoleSpec::SPlane { re: -15.0, im: 0.0 }],
                ),
                ..DesignSpec::default()
            },
        ),
        (
            "integral, prediction",
            g1(),
            with_integral(est(EstimatorKind::Prediction, vec![pair(0.7, 30.0)])),
        ),
        (
            "integral, current",
            g1(),
            with_integral(est(EstimatorKind::Current, vec![pair(0.7, 30.0)])),
        ),
        (
            "LQR, Kalman current, mode model",
            g2(),
            lqr_kalman_current(&DesignSpec::default()),
        ),
    ];
    let samples = 200;
    let zero = Trajectory {
        position_counts: vec![0.0; samples],
        velocity_counts_per_s: vec![0.0; samples],
        acceleration_counts_per_s2: vec![0.0; samples],
        time_s: (0..samples).map(|k| k as f64 * T).collect(),
        ..reference()
    };
    let u: Vec<f64> = (0..samples)
        .map(|k| {
            let t = k as f64 * T;
            0.5 * (3.0 * t + 0.4 * t * t).sin() + if k == 3 { 1.0 } else { 0.0 }
        })
        .collect();
    for (name, plant, spec) in cases {
        let d = design(&plant, &spec).unwrap();
        let found = plant_input_loop(&d).unwrap();
        let l = &found.loop_gain;
        // The controller as it runs, on the open loop.
        let c = StateSpaceController::new(&d, &zero).unwrap();
        let mut state = c.start();
        let mut x = DVector::zeros(plant.order());
        let mut v = Vec::with_capacity(samples);
        for k in 0..samples {
            let y = plant.h.dot(&x);
            // Broken at the plant input, the controller is told its own command was applied.
            let applied_prev = if k == 0 { 0.0 } else { v[k - 1] };
            v.push(if d.estimator.is_some() {
                c.command(&mut state, k, 0.0, y, applied_prev)
            } else {
                c.command_from_state(&mut state, k, 0.0, y, applied_prev, &x)
            });
            x = &plant.phi * &x + &plant.gamma * u[k];
        }
        // −L(z) u by its difference equation.
        let den = l.denominator().descending();
        let num = l.numerator().descending_padded(den.len());
        let mut w = vec![0.0; samples];
        for k in 0..samples {
            let mut acc = 0.0;
            for i in 0..den.len() {
                if k >= i {
                    acc -= num[i] * u[k - i];
                    if i > 0 {
                        acc -= den[i] * w[k - i];
                    }
                }
            }
            w[k] = acc / den[0];
        }
        let scale = v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        assert!(scale > 1e-3, "{name}: the controller must answer");
        for k in 0..samples {
            assert!(
                (v[k] - w[k]).abs() <= 1e-9 * scale,
                "{name} k={k}: controller {} vs −L u {}",
                v[k],
                w[k]
            );
        }
        // 1 + L = 0 at every closed-loop and estimator pole.
        let poles: Vec<Complex64> = d
            .closed_loop_poles
            .iter()
            .chain(d.estimator.iter().flat_map(|e| e.poles.iter()))
            .map(|p| Complex64::new(p.re, p.im))
            .collect();
        assert_eq!(poles.len(), den.len() - 1, "{name}: the loop's order");
        for p in poles {
            let (n, dd) = (
                l.numerator().eval_complex(p),
                l.denominator().eval_complex(p),
            );
            let size = l
                .denominator()
                .descending()
                .iter()
                .fold(0.0f64, |m, a| m.max(a.abs()));
            assert!(
                (n + dd).norm() <= 1e-7 * size,
                "{name}: 1 + L at {p} is {}",
                (n + dd).norm()
            );
        }
        assert!(
            found.sensitivity_peak >= 1.0,
            "{name}: Ms ≥ 1 for L → 0 at π/T"
        );
    }
}
