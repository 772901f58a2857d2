//! Identification through the public API: recovery, derived bounds, OE against ARX, residual
//! tests, rig-like data, bad input and determinism. Data are generated here from known transfer
//! functions (`forced_response`) or the test support's rig-like simulation, with seeded noise.

#[path = "support/rig_like.rs"]
mod rig_like;

use nalgebra::DMatrix;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use servolab::data::{Experiment, ExperimentSet};
use servolab::error::Error;
use servolab::identify::{
    DataSelection, IdentifyOptions, ImposedInputTerms, Method, ModelStructure, OeOptions,
    OrderRange, RecommendationBasis, SampleRange, Segment, Traces, ValidationSettings, Variants,
    fit_arx, identify, refine_output_error, validate,
};
use servolab::lti::discretize::{Discretization, discretize};
use servolab::lti::time_response::forced_response;
use servolab::lti::{Discrete, TransferFunction};

const T: f64 = 0.04;

fn g1() -> TransferFunction<Discrete> {
    servolab::brief::g1_zoh(T).unwrap()
}

fn g2() -> TransferFunction<Discrete> {
    let wr = 2.0 * std::f64::consts::PI * 7.5;
    let mode = TransferFunction::continuous(&[wr * wr], &[1.0, 2.0 * 0.03 * wr, wr * wr]).unwrap();
    discretize(
        &servolab::brief::g1().series(&mode).unwrap(),
        T,
        Discretization::ZeroOrderHold,
    )
    .unwrap()
}

fn binary(seed: u64, n: usize) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|_| if rng.random::<bool>() { 1.0 } else { -1.0 })
        .collect()
}

fn experiment(name: &str, u: Vec<f64>, y: Vec<f64>) -> Experiment {
    let k: Vec<f64> = (0..u.len()).map(|k| k as f64).collect();
    let t = k.iter().map(|k| k * T).collect();
    Experiment::new(name, k, t, u, y, T).unwrap()
}

fn response(g: &TransferFunction<Discrete>, u: &[f64]) -> Vec<f64> {
    forced_response(g, u).unwrap().output
}

/// Max over coefficients of |x − t| / |t| for the full ARX forms of two plants.
fn max_relative_error(fit: &TransferFunction<Discrete>, truth: &TransferFunction<Discrete>) -> f64 {
    let (a, b) = fit.to_arx().unwrap();
    let (at, bt) = truth.to_arx().unwrap();
    assert_eq!((a.len(), b.len()), (at.len(), bt.len()));
    a.iter()
        .zip(&at)
        .chain(b.iter().zip(&bt))
        .map(|(x, t)| (x - t).abs() / t.abs())
        .fold(0.0, f64::max)
}

/// Noise-free data of G1 (order 2) and G2 (order 4) are recovered to 1e-9 relative, free and
/// imposed, on one experiment, a sample range, and two experiments together.
#[test]
fn noise_free_data_is_recovered_to_1e_9() {
    for (truth, order) in [(g1(), 2), (g2(), 4)] {
        let u1 = binary(1, 501);
        let u2 = binary(2, 501);
        let (y1, y2) = (response(&truth, &u1), response(&truth, &u2));
        let e1 = experiment("binary", u1, y1);
        let e2 = experiment("normal", u2, y2);
        let whole = [Segment::of(&e1, None).unwrap()];
        let range = [Segment::of(
            &e1,
            Some(SampleRange {
                start: 100,
                end: 300,
            }),
        )
        .unwrap()];
        let both = [
            Segment::of(&e1, None).unwrap(),
            Segment::of(&e2, None).unwrap(),
        ];
        for structure in [
            ModelStructure::free(order),
            ModelStructure::integrator_imposed(order, ImposedInputTerms::SameAsOrder),
        ] {
            for segments in [&whole[..], &range[..], &both[..]] {
                let fit = fit_arx(segments, &structure, T).unwrap();
                let err = max_relative_error(&fit.plant, &truth);
                assert!(
                    err < 1e-9,
                    "{} on {} segments: {err:e}",
                    fit.label(),
                    segments.len()
                );
            }
        }
    }
}

/// Rounded (integer-count) output of G1, fitted at order 2.
///
/// Derivation of the bound: with y_q = y + q, |q| ≤ 1/2, the exact parameters θ satisfy
/// y_q(k) − φ_q(k)ᵀθ = e(k) = q(k) − Σ aᵢ q(k−i) (the input is exact), so |e(k)| ≤ ½(1 + Σ|aᵢ|)
/// and θ̂ − θ = Φ_q⁺ e. Hence |θ̂ᵢ − θᵢ| ≤ ‖(Φ_q⁺)ᵢ‖₂ ‖e‖₂ ≤ ‖(Φ_q⁺)ᵢ‖₂ · ½(1 + Σ|aᵢ|) · √N.
/// For the imposed variant (on Δy_q) e(k) = Δq(k) − Σ a'ᵢ Δq(k−i) and |e(k)| ≤ 1 + Σ|a'ᵢ|.
/// Φ_q⁺ is computed here from the quantized data by nalgebra's SVD pseudo-inverse, independently
/// of the QR solver under test. The test also checks the bound says something: the b
/// coefficients (which carry the gain) come out within 2 % of the truth.
#[test]
fn quantized_estimates_are_within_the_derived_bound() {
    let truth = g1();
    let (a_true, b_true) = truth.to_arx().unwrap();
    let u = binary(3, 501);
    let y: Vec<f64> = response(&truth, &u).iter().map(|y| y.round()).collect();
    let e = experiment("binary", u.clone(), y.clone());
    let seg = [Segment::of(&e, None).unwrap()];
    // Free: θ = (a1, a2, b1, b2); rows k = 2 … 500.
    let rows: Vec<usize> = (2..501).collect();
    let phi = DMatrix::from_fn(rows.len(), 4, |r, c| {
        let k = rows[r];
        [y[k - 1], y[k - 2], u[k - 1], u[k - 2]][c]
    });
    let fit = fit_arx(&seg, &ModelStructure::free(2), T).unwrap();
    let theta_true: Vec<f64> = a_true.iter().chain(&b_true).copied().collect();
    let e_max = 0.5 * (1.0 + a_true.iter().map(|a| a.abs()).sum::<f64>());
    check_bound(&phi, &fit.parameters(), &theta_true, e_max);
    // Imposed: θ = (a'1, b1, b2) on Δy; a'1 = e^{−0.4T}.
    let lag = (-0.4 * T).exp();
    let dy: Vec<f64> = (0..501)
        .map(|k| if k == 0 { 0.0 } else { y[k] - y[k - 1] })
        .collect();
    let phi = DMatrix::from_fn(rows.len(), 3, |r, c| {
        let k = rows[r];
        [dy[k - 1], u[k - 1], u[k - 2]][c]
    });
    let s = ModelStructure::integrator_imposed(2, ImposedInputTerms::SameAsOrder);
    let fit = fit_arx(&seg, &s, T).unwrap();
    let theta_true = [lag, b_true[0], b_true[1]];
    check_bound(&phi, &fit.parameters(), &theta_true, 1.0 + lag);
    for (b, t) in fit.b.iter().zip(&b_true) {
        assert!((b - t).abs() < 0.02 * t.abs(), "b = {b}, true {t}");
    }
}

fn check_bound(phi: &DMatrix<f64>, theta: &[f64], truth: &[f64], e_max: f64) {
    let pinv = phi.clone().pseudo_inverse(1e-15).unwrap();
    let e_norm = e_max * (phi.nrows() as f64).sqrt();
    for i in 0..theta.len() {
        let bound = pinv.row(i).norm() * e_norm;
        let err = (theta[i] - truth[i]).abs();
        println!("θ{i} = {:.6}: error {err:.3e}, bound {bound:.3e}", theta[i]);
        assert!(
            err <= bound,
            "θ{i}: error {err:e} exceeds the bound {bound:e}"
        );
    }
}

/// With white output noise (σ = 5 counts) ARX is biased (the noise enters the regressors) and
/// OE, which minimizes the simulation error, is not: on five seeds OE's velocity gain and lag
/// pole are both closer to the truth (K = 16125 counts/s/V, z = e^{−0.016}).
#[test]
fn output_error_removes_the_bias_of_noisy_data() {
    let truth = g1();
    let lag = (-0.4 * T).exp();
    for seed in 1..=5 {
        let u = binary(10 + seed, 501);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let y: Vec<f64> = response(&truth, &u)
            .iter()
            .map(|y| y + 5.0 * rng.sample::<f64, _>(StandardNormal))
            .collect();
        let e = experiment("binary", u, y);
        let seg = [Segment::of(&e, None).unwrap()];
        let s = ModelStructure::integrator_imposed(2, ImposedInputTerms::SameAsOrder);
        let arx = fit_arx(&seg, &s, T).unwrap();
        let oe = refine_output_error(&seg, &arx, T, &OeOptions::default()).unwrap();
        let r = oe.refinement.as_ref().unwrap();
        assert!(r.final_loss <= r.initial_loss);
        assert_eq!(oe.method, Method::OutputError);
        let gain = |m: &servolab::identify::FittedModel| {
            servolab::identify::read_continuous(&m.plant)
                .unwrap()
                .velocity_gain_counts_per_s_per_v
                .unwrap()
        };
        let (k_arx, k_oe) = (gain(&arx), gain(&oe));
        assert!(
            (k_oe - 16125.0).abs() < (k_arx - 16125.0).abs(),
            "seed {seed}: K arx {k_arx}, oe {k_oe}"
        );
        assert!(
            (oe.a[0] - lag).abs() < (arx.a[0] - lag).abs(),
            "seed {seed}: lag arx {}, oe {}",
            arx.a[0],
            oe.a[0]
        );
    }
}

/// Data from an ARX process with white equation noise: the true order's residuals on fresh data
/// pass both tests (at most one of 25 lags outside the 99 % bounds), an order too low fails
/// whiteness.
#[test]
fn residual_tests_separate_right_and_wrong_orders() {
    let (a, b) = ([1.5, -0.7], [1.0, 0.5]);
    let process = |seed: u64| {
        let u = binary(seed, 1000);
        let mut rng = ChaCha8Rng::seed_from_u64(seed + 100);
        let mut y = vec![0.0; 1000];
        for k in 2..1000 {
            y[k] = a[0] * y[k - 1]
                + a[1] * y[k - 2]
                + b[0] * u[k - 1]
                + b[1] * u[k - 2]
                + rng.sample::<f64, _>(StandardNormal);
        }
        experiment("x", u, y)
    };
    let (est, val) = (process(1), process(2));
    let seg = [Segment::of(&est, None).unwrap()];
    let val_seg = Segment::of(&val, None).unwrap();
    let settings = ValidationSettings {
        residual_lags: 25,
        keep_traces: false,
    };
    let right = fit_arx(&seg, &ModelStructure::free(2), T).unwrap();
    let v = validate(
        &right,
        &val_seg,
        servolab::identify::Role::Validation,
        settings,
    )
    .unwrap();
    let r = v.residuals.unwrap();
    assert!(r.autocorrelation_outside <= 1, "{:?}", r.autocorrelation);
    assert!(
        r.cross_correlation_outside <= 1,
        "{:?}",
        r.cross_correlation
    );
    let wrong = fit_arx(&seg, &ModelStructure::free(1), T).unwrap();
    let v = validate(
        &wrong,
        &val_seg,
        servolab::identify::Role::Validation,
        settings,
    )
    .unwrap();
    assert!(!v.residuals.unwrap().white);
}

/// A plant with no ARX form (biproper: a direct term from u(k)) cannot be validated as an ARX or
/// OE model: an error that says so, not a panic.
#[test]
fn validating_a_biproper_plant_is_an_error() {
    let u: Vec<f64> = (0..50).map(|k| (k % 5) as f64).collect();
    let y: Vec<f64> = (0..50).map(|k| k as f64).collect();
    let e = experiment("x", u, y);
    let seg = Segment::of(&e, None).unwrap();
    let biproper = TransferFunction::discrete(&[1.0, 0.5], &[1.0, -0.9], T).unwrap();
    let settings = ValidationSettings {
        residual_lags: 5,
        keep_traces: false,
    };
    // Any fitted model, with its G(z) replaced by the biproper one.
    let mut fit = fit_arx(&[seg], &ModelStructure::free(1), T).unwrap();
    fit.plant = biproper;
    let err = validate(&fit, &seg, servolab::identify::Role::Validation, settings).unwrap_err();
    assert!(matches!(err, Error::NotStrictlyProper { .. }), "{err}");
}

/// Rig-like data (integrator, 2.5 s lag, 7.5 Hz mode, Coulomb friction, integer counts): for
/// three seeds the velocity reverses (a Coulomb term), most models miss the step check (said
/// so), at seeds 2 and 3 none passes every physical check, at seed 1 exactly one does and the
/// rule recommends it; the recommended model has a pole within 0.01 of z = 1, and the order-4
/// imposed model finds the mode. Run with `--nocapture` to see the tables.
#[test]
fn rig_like_data_recommends_a_model_with_the_integrator() {
    for seed in 1..=3 {
        let set = rig_like::rig_like_set(seed);
        let options = IdentifyOptions {
            traces: Traces::Off,
            ..IdentifyOptions::default()
        };
        let id = identify(&set, &options).unwrap();
        println!("seed {seed}:");
        for r in &id.table {
            println!(
                "  {:7} vel {:>9.2} %  sim {:>9.2} %  int {:?}  sensible {}{}",
                r.label,
                r.validation_velocity_fit_pct.unwrap_or(f64::NAN),
                r.validation_simulation_fit_pct.unwrap_or(f64::NAN),
                r.integrator_pole_z,
                r.sensible,
                if r.recommended {
                    "  <= recommended"
                } else {
                    ""
                }
            );
        }
        // These ±1 V zero-mean records stick and slip all the time (floor encoder): most
        // linear models, with or without their Coulomb term, miss the 1.5 V step's final
        // velocity by more than 5 %. At seeds 2 and 3 none passes every physical check, so the
        // rule says no model makes physical sense, and why, per model. At seed 1 one model
        // (oe2c) passes since output error's Coulomb sign comes from the measured velocity over
        // one beam-mode period (with the simulated sign none did), and the rule recommends it.
        assert_eq!(id.friction.term, servolab::identify::FrictionTerm::Coulomb);
        let sensible = id
            .models
            .iter()
            .filter(|m| m.physical.reasons.is_empty())
            .count();
        let (basis, count) = if seed == 1 {
            (RecommendationBasis::Rule, 1)
        } else {
            (RecommendationBasis::NoSensibleModel, 0)
        };
        assert_eq!(
            (id.recommendation.basis, sensible),
            (basis, count),
            "seed {seed}"
        );
        let step_misses = id
            .models
            .iter()
            .filter(|m| {
                m.physical
                    .reasons
                    .iter()
                    .any(|r| r.contains("final step velocity"))
            })
            .count();
        assert!(2 * step_misses > id.models.len(), "{step_misses}");
        // The recommendation integrates at every seed (the fallback, best score with nothing
        // sensible, at seeds 2 and 3; measured: within 3e-4 of z = 1 at all three).
        let chosen = id.recommended();
        let nearest = chosen
            .poles_z
            .iter()
            .map(|p| (p - 1.0).norm())
            .fold(f64::INFINITY, f64::min);
        assert!(nearest < 0.01, "seed {seed}: {:?}", chosen.poles_z);
        let arx4i = id.model("arx4ic").unwrap();
        let mode = arx4i.reading.modes.first().expect("a mode");
        assert!((mode.natural_frequency_hz - 7.5).abs() < 0.25, "{mode:?}");
        assert!(
            mode.damping_ratio > 0.0 && mode.damping_ratio < 0.1,
            "{mode:?}"
        );
        // Cross-validation the other way round: fitted on normal too (step is constant).
        let names: Vec<&str> = id
            .cross_validation
            .iter()
            .map(|c| c.estimation_experiment.as_str())
            .collect();
        assert_eq!(names, ["binary", "normal"]);
    }
}

fn set_of(experiments: Vec<Experiment>) -> ExperimentSet {
    ExperimentSet::new(T, experiments).unwrap()
}

/// Bad input: clear errors naming what is wrong, never a panic.
#[test]
fn bad_input_is_a_clear_error() {
    let u = binary(5, 501);
    let y = response(&g1(), &u);
    let options = IdentifyOptions::default();
    // Constant and zero input: rank-deficient regression naming the input columns.
    let constant = set_of(vec![experiment("binary", vec![1.5; 501], y.clone())]);
    let e = identify(&constant, &options).unwrap_err();
    assert!(matches!(e, Error::RankDeficientRegression { .. }), "{e}");
    assert!(
        e.to_string().contains("u(k-1)") && e.to_string().contains("constant"),
        "{e}"
    );
    let zero = set_of(vec![experiment("binary", vec![0.0; 501], y.clone())]);
    let e = identify(&zero, &options).unwrap_err();
    assert!(e.to_string().contains("u(k-1)"), "{e}");
    // A constant output.
    let still = set_of(vec![experiment("binary", u.clone(), vec![7.0; 501])]);
    let e = identify(&still, &options).unwrap_err();
    assert!(e.to_string().contains("stays at 7 counts"), "{e}");
    // Too few samples for the order.
    let short = set_of(vec![experiment(
        "binary",
        u[..20].to_vec(),
        y[..20].to_vec(),
    )]);
    let e = identify(&short, &options).unwrap_err();
    assert!(matches!(e, Error::TooFewSamples { .. }), "{e}");
    assert!(e.to_string().contains("lower order"), "{e}");
    // Orders 0 and absurd, a bad delay, an unknown experiment, a bad range, an unknown choice.
    let good = set_of(vec![experiment("binary", u.clone(), y.clone())]);
    for orders in [
        OrderRange {
            lowest: 0,
            highest: 3,
        },
        OrderRange {
            lowest: 1,
            highest: 50,
        },
    ] {
        let e = identify(
            &good,
            &IdentifyOptions {
                orders,
                ..options.clone()
            },
        )
        .unwrap_err();
        assert!(matches!(e, Error::InvalidModelStructure { .. }), "{e}");
    }
    assert!(
        OrderRange::new(1, 21)
            .unwrap_err()
            .to_string()
            .contains("absurdly large")
    );
    let e = identify(
        &good,
        &IdentifyOptions {
            input_delay: 0,
            ..options.clone()
        },
    )
    .unwrap_err();
    assert!(e.to_string().contains("delay"), "{e}");
    let e = identify(
        &good,
        &IdentifyOptions {
            estimation: Some(DataSelection::experiment("normal")),
            ..options.clone()
        },
    )
    .unwrap_err();
    assert!(e.to_string().contains("no experiment 'normal'"), "{e}");
    let e = identify(
        &good,
        &IdentifyOptions {
            estimation: Some(DataSelection {
                experiments: vec!["binary".into()],
                samples: Some(SampleRange {
                    start: 400,
                    end: 600,
                }),
            }),
            ..options.clone()
        },
    )
    .unwrap_err();
    assert!(e.to_string().contains("501 samples"), "{e}");
    let e = identify(
        &good,
        &IdentifyOptions {
            choice: Some("oe9".into()),
            ..options.clone()
        },
    )
    .unwrap_err();
    assert!(matches!(e, Error::UnknownModel { .. }), "{e}");
    // NaN and mismatched lengths are refused when the experiment is built, naming the sample.
    let mut bad = y.clone();
    bad[42] = f64::NAN;
    let k: Vec<f64> = (0..501).map(f64::from).collect();
    let t: Vec<f64> = k.iter().map(|k| k * T).collect();
    let e = Experiment::new("normal", k.clone(), t.clone(), u.clone(), bad, T).unwrap_err();
    assert!(
        e.to_string().contains("'normal'") && e.to_string().contains("sample 42"),
        "{e}"
    );
    let e = Experiment::new("normal", k, t, u[..500].to_vec(), y, T).unwrap_err();
    assert!(
        e.to_string().contains("samples but the input has 500"),
        "{e}"
    );
}

/// Same data and options → the same result, to the byte; the chosen model's file round-trips.
#[test]
fn identification_is_deterministic_and_writes_a_model_file() {
    let set = rig_like::rig_like_set(7);
    let options = IdentifyOptions {
        orders: OrderRange::new(1, 4).unwrap(),
        variants: Variants::Both,
        ..IdentifyOptions::default()
    };
    let a = serde_json::to_string(&identify(&set, &options).unwrap()).unwrap();
    let id = identify(&set, &options).unwrap();
    assert_eq!(a, serde_json::to_string(&id).unwrap());
    let file = id.model_file(Some("rig.json")).unwrap();
    let back = servolab::export::model_file::ModelFile::from_json(&file.to_json()).unwrap();
    assert_eq!(back.plant, id.recommended().fit.plant);
    let source = back.source.unwrap();
    assert_eq!(source.order, id.recommended().fit.structure.order);
    assert_eq!(source.experiment.as_deref(), Some("binary"));
    // Traces: every model has them by default, and they span the experiment.
    let v = &id.models[0].validation[0];
    let traces = v.traces.as_ref().unwrap();
    assert_eq!(traces.simulated_counts.len(), 501);
    assert_eq!(traces.velocity_counts_per_s.len(), 500);
    assert_eq!(id.measured.len(), 3);
}
