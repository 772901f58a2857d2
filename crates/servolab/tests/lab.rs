//! The virtual rig against independent values: closed-form friction physics, the ZOH models of
//! its linearization, step-size convergence, determinism and parameter variation.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use servolab::controller::Controller;
use servolab::lab::dynamics::{Motion, Rig, linear_model, linear_model_zoh, simulate_open_loop};
use servolab::lab::evaluate::{EvaluationOptions, evaluate_on_rig};
use servolab::lab::experiment::{ExperimentDesign, run_experiments, run_lab_experiments};
use servolab::lab::rig::{CurrentLoop, EncoderReading, RigParameters, StructuralModeModel};
use servolab::lti::time_response::forced_response;
use servolab::simulate::{LoopOptions, simulate_closed_loop};
use servolab::trajectory::{TrajectorySpec, build_trajectory};

/// `c` on the brief's time base.
fn at(c: servolab::controller::Controller) -> servolab::controller::SampledController {
    servolab::controller::SampledController::on(c, servolab::brief::time_base())
}

fn reference() -> Vec<f64> {
    build_trajectory(&TrajectorySpec::brief(), servolab::brief::time_base())
        .unwrap()
        .position_counts
}

fn brief_lead() -> Controller {
    Controller::Lead {
        a: -0.6,
        b: -0.92,
        k: 0.004,
    }
}

/// Kt·Ka, N m/V.
fn torque_per_volt(p: &RigParameters) -> f64 {
    p.motor.torque_constant_n_m_per_a * p.amplifier.gain_a_per_v
}

fn max_abs_difference(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// From rest, 0.15 V (0.034 N m < Ts = 0.045 N m) does not move the beam at all, in either
/// direction; 0.30 V (0.068 N m > Ts) does. The same with a lagging current loop, whose
/// breakaway happens inside a sample.
#[test]
fn stick_test_below_breakaway_nothing_moves_above_it_the_beam_turns() {
    let mut lagging = RigParameters::default();
    lagging.amplifier.current_loop = CurrentLoop::FirstOrderLag;
    lagging.amplifier.current_loop_time_constant_s = 0.01;
    for (p, sign) in [
        (RigParameters::default(), 1.0),
        (RigParameters::default(), -1.0),
        (lagging.clone(), 1.0),
        (lagging, -1.0),
    ] {
        let mut rig = Rig::new(&p).unwrap();
        for _ in 0..100 {
            rig.advance(sign * 0.15).unwrap();
            assert_eq!(rig.encoder_counts(), 0.0);
            let s = rig.state();
            assert_eq!(s.motion, Motion::Stuck);
            assert_eq!((s.shaft_angle_rad, s.shaft_velocity_rad_s), (0.0, 0.0));
            assert_eq!(s.measured_angle_rad, 0.0);
        }
        let y = simulate_open_loop(&p, &[sign * 0.30; 25]).unwrap();
        // 1 s at 0.30 V: θ ≈ (τ−Tc)/(2J)·t² ≈ 0.74 rad ≈ 470 counts, less the viscous loss.
        assert!(sign * y[24] > 300.0, "{}", y[24]);
    }
}

/// Under a constant command v the shaft settles at ω = (Kt·Ka·v − Tc)/B (torque balance);
/// 1.25 V is exactly a D/A code (2560), so no quantization enters.
#[test]
fn steady_velocity_is_the_torque_balance() {
    let p = RigParameters::default();
    for v in [1.25, -1.25] {
        let mut rig = Rig::new(&p).unwrap();
        // 60 s = 24 mechanical time constants J/B: the transient is e^-24 ≈ 4e-11 of it.
        let mut counts = Vec::new();
        for _ in 0..1500 {
            counts.push(rig.encoder_counts());
            rig.advance(v).unwrap();
        }
        let expected = (torque_per_volt(&p) * v.abs() - p.friction.coulomb_n_m)
            / p.friction.viscous_n_m_s_per_rad
            * f64::signum(v);
        let omega = rig.state().shaft_velocity_rad_s;
        assert!(
            (omega - expected).abs() < 1e-9 * expected.abs(),
            "{omega} vs {expected}"
        );
        // The encoder sees the same speed: over the last 10 s (250 samples), within a count.
        let slope = (counts[1499] - counts[1249]) / 10.0;
        let expected_counts = expected * 4000.0 / (2.0 * std::f64::consts::PI);
        assert!(
            (slope - expected_counts).abs() <= 0.1,
            "{slope} vs {expected_counts}"
        );
    }
}

/// Slide at 0.5 V for 1 s, then drop to 0.1 V (below Tc): the shaft decelerates, stops at the
/// instant and angle of the closed-form solution of J ω' = τ − B ω ∓ Tc, and stays stuck with
/// ω = 0 exactly — no chatter at zero velocity.
#[test]
fn the_shaft_stops_where_the_closed_form_says_and_stays_stuck() {
    let mut p = RigParameters::default();
    p.structural_mode.model = StructuralModeModel::None;
    let (j, b, tc) = (
        p.motor.inertia_kg_m2,
        p.friction.viscous_n_m_s_per_rad,
        p.friction.coulomb_n_m,
    );
    let tau_m = j / b;
    let rig = Rig::new(&p).unwrap();
    let (u1, u2) = (rig.dac_output_v(0.5), rig.dac_output_v(0.1));
    // Phase 1, from rest for t1 = 1 s: ω(t) = w1 (1 − e^(−t/τm)).
    let w1 = (torque_per_volt(&p) * u1 - tc) / b;
    let t1: f64 = 1.0;
    let omega1 = w1 * (1.0 - (-t1 / tau_m).exp());
    let theta1 = w1 * (t1 - tau_m * (1.0 - (-t1 / tau_m).exp()));
    // Phase 2: ω(t) = w2 + (ω1 − w2) e^(−t/τm) with w2 < 0; stops at t*.
    let w2 = (torque_per_volt(&p) * u2 - tc) / b;
    let t_stop = tau_m * ((omega1 - w2) / -w2).ln();
    let theta_stop = theta1 + w2 * t_stop + (omega1 - w2) * tau_m * (1.0 - (-t_stop / tau_m).exp());
    assert!(t_stop > 0.2 && t_stop < 3.0, "{t_stop}");

    let mut rig = Rig::new(&p).unwrap();
    for _ in 0..25 {
        rig.advance(0.5).unwrap();
    }
    let stop_sample = 25 + (t_stop / 0.04).ceil() as usize;
    let mut held = None;
    for k in 25..200 {
        rig.advance(0.1).unwrap();
        let s = rig.state();
        if k + 1 < stop_sample {
            assert!(matches!(s.motion, Motion::Sliding(_)), "sample {k}");
        } else {
            assert_eq!(s.motion, Motion::Stuck, "sample {k}");
            assert_eq!(s.shaft_velocity_rad_s, 0.0);
            let angle = *held.get_or_insert(s.shaft_angle_rad);
            assert_eq!(
                s.shaft_angle_rad, angle,
                "sample {k}: the stuck shaft moved"
            );
        }
    }
    let angle = held.unwrap();
    assert!(
        (angle - theta_stop).abs() < 1e-9 * theta_stop,
        "{angle} vs {theta_stop}"
    );
}

/// Reversing from 0.5 V to −0.5 V (|τ| > Ts at zero speed) passes through zero without sticking.
#[test]
fn a_reversal_above_breakaway_does_not_stick() {
    let p = RigParameters::default();
    let mut rig = Rig::new(&p).unwrap();
    for _ in 0..25 {
        rig.advance(0.5).unwrap();
    }
    let mut stuck_samples = 0;
    for _ in 0..100 {
        rig.advance(-0.5).unwrap();
        stuck_samples += usize::from(rig.state().motion == Motion::Stuck);
    }
    assert_eq!(stuck_samples, 0);
    assert!(rig.state().shaft_velocity_rad_s < 0.0);
}

fn random_input(seed: u64, n: usize) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n).map(|_| rng.random_range(-3.0..3.0)).collect()
}

/// With dry friction, quantization and limits off, the rig's sampled response to an arbitrary
/// input equals the ZOH model of its linearization (discretized by `lti::discretize`, an
/// independent matrix-exponential computation) to 1e-6 of the response's peak: with the mode
/// (G2), without it (G1), with a lagging current loop and with a computation delay. (Measured:
/// 8e-9 of the peak with the mode, whose RK4 error dominates; 3e-14 without it.)
#[test]
fn linearized_rig_equals_the_zoh_model() {
    let input = random_input(42, 300);
    let base = RigParameters::default().linearized();
    let mut cases = Vec::new();
    cases.push(("G2 (mode on)", base.clone()));
    let mut g1 = base.clone();
    g1.structural_mode.model = StructuralModeModel::None;
    cases.push(("G1 (mode off)", g1));
    let mut lag = base.clone();
    lag.amplifier.current_loop = CurrentLoop::FirstOrderLag;
    lag.amplifier.current_loop_time_constant_s = 0.005;
    cases.push(("G2 with current lag", lag));
    let mut delayed = base.clone();
    delayed.timing.computation_delay_samples = 2;
    cases.push(("G2 with 2-sample delay", delayed));
    for (name, p) in cases {
        let y_rig = simulate_open_loop(&p, &input).unwrap();
        let y_zoh = forced_response(&linear_model_zoh(&p).unwrap(), &input)
            .unwrap()
            .output;
        let peak = y_zoh.iter().fold(0.0, |m: f64, y| m.max(y.abs()));
        let worst = max_abs_difference(&y_rig, &y_zoh);
        assert!(peak > 1e3, "{name}: the test input must move the rig");
        assert!(
            worst <= 1e-6 * peak,
            "{name}: {worst} counts vs peak {peak}"
        );
    }
}

/// The parameter → G1 mapping: (N/2π)·Kt·Ka/J and B/J, computed by hand from `docs/domain.md`'s
/// table, give its 6450/(s(s + 0.4)) (`docs/domain.md` rounds 6451.1 to 6450).
#[test]
fn default_linear_model_is_domain_md_g1() {
    let mut p = RigParameters::default();
    p.structural_mode.model = StructuralModeModel::None;
    let g = linear_model(&p).unwrap();
    let by_hand = 4000.0 / (2.0 * std::f64::consts::PI) * 0.0912 * 2.5 / 0.0225;
    assert!((by_hand - 6451.08).abs() < 0.01);
    assert!((g.numerator().descending()[0] - by_hand).abs() < 1e-9);
    assert!((by_hand - 6450.0).abs() / 6450.0 < 2.5e-4);
    let den = g.denominator().descending();
    assert_eq!(den.len(), 3);
    assert!((den[1] - 0.4).abs() < 1e-15 && den[2] == 0.0);
}

/// The lab loop on the linearized rig is the brief's linear loop on its ZOH model
/// (`closed_loop`, a separate implementation): same y, e, v, u to 1e-6.
#[test]
fn lab_evaluation_on_the_linearized_rig_is_the_linear_simulation() {
    let p = RigParameters::default().linearized();
    let r = reference();
    for c in [
        brief_lead(),
        Controller::Lead {
            a: -0.3,
            b: -0.95,
            k: 0.03,
        },
    ] {
        let lab = evaluate_on_rig(&p, &at(c), &r, &EvaluationOptions::default()).unwrap();
        let plant = linear_model_zoh(&p).unwrap();
        let sim = simulate_closed_loop(&plant, &at(c), &r, &LoopOptions::default()).unwrap();
        let m = sim.metrics.unwrap();
        let peak = 1000.0;
        assert!(
            max_abs_difference(&lab.samples.output_counts, &sim.samples.output_counts)
                < 1e-6 * peak
        );
        assert!(max_abs_difference(&lab.samples.command_v, &sim.samples.command_v) < 1e-8);
        assert!((lab.metrics.rms_error_counts - m.rms_error_counts).abs() < 1e-6);
        assert!((lab.metrics.peak_command_v - m.peak_command_v).abs() < 1e-8);
        assert_eq!(lab.metrics.saturated_fraction, m.saturated_fraction);
        assert!((lab.metrics.chatter_v - m.chatter_v).abs() < 1e-8);
    }
}

/// Halving the RK4 step (1 ms → 0.5 ms) changes the sampled output by less than 1e-4 counts on
/// the experiments (outputs up to 10⁶ counts) and 1e-5 counts in the closed loop: far below the
/// encoder's one count, so 1 ms is converged. (Measured: 3.6e-5 and 4.1e-7 counts; each halving
/// divides the change by 16, RK4's fourth order, events included.) The same with a lagging
/// current loop. The encoder reads continuously here so that count rounding does not mask the
/// difference.
#[test]
fn halving_the_integration_step_changes_little() {
    let mut coarse = RigParameters::default();
    coarse.encoder.reading = EncoderReading::Continuous;
    assert_eq!(coarse.timing.integration_step_s, 0.001);
    let mut fine = coarse.clone();
    fine.timing.integration_step_s = 0.0005;
    let mut lagging = (coarse.clone(), fine.clone());
    for p in [&mut lagging.0, &mut lagging.1] {
        p.amplifier.current_loop = CurrentLoop::FirstOrderLag;
        p.amplifier.current_loop_time_constant_s = 0.01;
    }
    let design = ExperimentDesign::default();
    let r = reference();
    let options = EvaluationOptions::default();
    for (coarse, fine) in [(coarse, fine), lagging] {
        let a = run_experiments(&coarse, &design, 3).unwrap();
        let b = run_experiments(&fine, &design, 3).unwrap();
        for (x, y) in a.experiments().iter().zip(b.experiments()) {
            let d = max_abs_difference(x.output_counts(), y.output_counts());
            assert!(d < 1e-4, "{}: {d} counts", x.name());
        }
        let a = evaluate_on_rig(&coarse, &at(brief_lead()), &r, &options).unwrap();
        let b = evaluate_on_rig(&fine, &at(brief_lead()), &r, &options).unwrap();
        let d = max_abs_difference(&a.samples.output_counts, &b.samples.output_counts);
        assert!(d < 1e-5, "closed loop: {d} counts");
    }
}

fn bits(values: &[f64]) -> Vec<u64> {
    values.iter().map(|v| v.to_bits()).collect()
}

/// Same seed, same numbers and the same sidecar bytes; another seed, other numbers.
#[test]
fn experiments_are_deterministic() {
    let nominal = RigParameters::default();
    let a = run_lab_experiments(&nominal, 9, 0.2).unwrap();
    let b = run_lab_experiments(&nominal, 9, 0.2).unwrap();
    assert_eq!(
        a.sidecar.to_json().as_bytes(),
        b.sidecar.to_json().as_bytes()
    );
    for (x, y) in a.set.experiments().iter().zip(b.set.experiments()) {
        assert_eq!(bits(x.input_v()), bits(y.input_v()));
        assert_eq!(bits(x.output_counts()), bits(y.output_counts()));
    }
    let c = run_lab_experiments(&nominal, 10, 0.2).unwrap();
    assert_ne!(a.set, c.set);
    assert_ne!(a.sidecar.rig, c.sidecar.rig);
}

/// `--vary 0` is the nominal rig: the same parameters and the same data as running the
/// nominal rig directly; a non-zero variation changes the data.
#[test]
fn vary_zero_is_the_nominal_rig() {
    let nominal = RigParameters::default();
    let lab = run_lab_experiments(&nominal, 4, 0.0).unwrap();
    assert_eq!(lab.sidecar.rig, nominal);
    let direct = run_experiments(&nominal, &ExperimentDesign::default(), 4).unwrap();
    assert_eq!(lab.set, direct);
    let varied = run_lab_experiments(&nominal, 4, 0.1).unwrap();
    assert_ne!(varied.set, direct);
    // The signals depend on the seed only, not on the variation.
    for (x, y) in varied.set.experiments().iter().zip(direct.experiments()) {
        assert_eq!(bits(x.input_v()), bits(y.input_v()));
    }
}

/// The seed's shape: `binary`, `normal`, `step`; 501 samples at T = 0.04 s; whole counts; and
/// the inputs clear the breakaway, so the shaft never stops or reverses (y never decreases),
/// even on a rig varied by 50 %.
#[test]
fn experiments_have_the_seed_shape_and_clear_breakaway() {
    for fraction in [0.0, 0.5] {
        let lab = run_lab_experiments(&RigParameters::default(), 21, fraction).unwrap();
        let set = &lab.set;
        assert_eq!(set.sample_time_s(), 0.04);
        let names: Vec<&str> = set.experiments().iter().map(|e| e.name()).collect();
        assert_eq!(names, ["binary", "normal", "step"]);
        for e in set.experiments() {
            assert_eq!(e.len(), 501);
            assert_eq!(e.time_s()[500], 500.0 * 0.04);
            let y = e.output_counts();
            assert_eq!(y[0], 0.0);
            assert!(y.iter().all(|c| c.fract() == 0.0));
            assert!(y.windows(2).all(|w| w[1] >= w[0]), "{} reverses", e.name());
            assert!(y[500] > 1e5, "{}: {}", e.name(), y[500]);
            assert!(e.input_v().iter().all(|&u| (0.5..=3.5).contains(&u)));
        }
    }
}

/// The brief's lead on the full rig: completes inside the bumpers and ends stuck inside the
/// friction dead band: over the last 0.4 s every command is below the breakaway command
/// Ts/(Kt·Ka), so the shaft cannot move, and the reading changes by at most one count (the
/// lightly damped beam mode still rings after the stop).
#[test]
fn the_brief_lead_on_the_rig_ends_inside_the_friction_dead_band() {
    let p = RigParameters::default();
    let lab = evaluate_on_rig(
        &p,
        &at(brief_lead()),
        &reference(),
        &EvaluationOptions::default(),
    )
    .unwrap();
    assert!(!lab.travel.exceeded);
    assert_eq!(lab.metrics.saturated_fraction, 0.0);
    let breakaway_v = p.friction.static_n_m / torque_per_volt(&p);
    let u = &lab.samples.command_v[116..];
    assert!(u.iter().all(|u| u.abs() < breakaway_v), "{u:?}");
    let y = &lab.samples.output_counts[116..];
    let spread =
        y.iter().fold(f64::MIN, |m, &v| m.max(v)) - y.iter().fold(f64::MAX, |m, &v| m.min(v));
    assert!(spread <= 1.0, "{y:?}");
    // Not the linear loop's end: that overshoots to about −178 counts and is still moving.
    assert!(lab.samples.error_counts[125].abs() < 100.0);
}
