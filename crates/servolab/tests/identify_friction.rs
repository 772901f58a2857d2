//! The friction structures (offset, Coulomb) against an independent fit, and on the virtual rig
//! with its dry friction on and off.
//!
//! Fixture: `tests/fixtures/friction_oracle.json`, written by `tools/oracles/friction_oracle.py`
//! (Python 3.11.7, numpy 2.4.6, scipy 1.17.1; versions also recorded in the file): two
//! 501-sample data sets from the ZOH of G1 with a −0.15 V input offset (one-way rotation) and
//! with −0.15 sgn(velocity) V (reversing), noise and integer rounding. ARX: numpy `lstsq` (LAPACK
//! gelsd), tolerance 1e-9 relative per coefficient. OE: scipy `least_squares` (LM, tolerances
//! 1e-15) from the same start, tolerance 1e-5 relative (both stop on a relative cost change, so
//! the parameters agree to about the square root of the cost tolerance; measured: 1.9e-6 on
//! the Coulomb model's b2, the worst).

use serde::Deserialize;
use servolab::identify::{
    FrictionTerm, IdentifyOptions, ImposedInputTerms, ModelStructure, OeOptions, Segment, fit_arx,
    identify, refine_output_error,
};
use servolab::lab::experiment::{ExperimentDesign, run_experiments};
use servolab::lab::rig::{DryFriction, RigParameters};

#[derive(Deserialize)]
struct Set {
    input_v: Vec<f64>,
    output_counts: Vec<f64>,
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
    c: f64,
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
        let (ours, tolerance) = if fit.method == "arx" {
            (arx, 1e-9)
        } else {
            let options = OeOptions {
                max_iterations: 500,
                relative_tolerance: 1e-14,
            };
            (
                refine_output_error(&[segment], &arx, t, &options).unwrap(),
                1e-5,
            )
        };
        let what = format!(
            "{} {} on {}",
            fit.method,
            structure.label(ours.method),
            fit.data
        );
        agree(&format!("{what} a"), &ours.a, &fit.a, tolerance);
        agree(&format!("{what} b"), &ours.b, &fit.b, tolerance);
        agree(
            &format!("{what} c"),
            &[ours.friction_coefficient()],
            &[fit.c],
            tolerance,
        );
    }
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

#[test]
fn default_rig_reads_back_k_p_coulomb_and_the_mode() {
    let rig = RigParameters::default();
    let set = run_experiments(&rig, &ExperimentDesign::default(), 0).unwrap();
    let id = identify(&set, &IdentifyOptions::default()).unwrap();
    let m = id.recommended();
    let r = &m.reading;
    let tau = r.time_constant_s.unwrap();
    let k = r.velocity_gain_counts_per_s_per_v.unwrap() / tau;
    // Acceptance of the friction issue: K within 1 %, p within 2 %, Coulomb within 15 %.
    assert!((k / true_k(&rig) - 1.0).abs() < 0.01, "K = {k}");
    assert!((1.0 / tau / 0.4 - 1.0).abs() < 0.02, "p = {}", 1.0 / tau);
    assert!(
        m.zeros_z.iter().all(|z| z.im != 0.0 || z.re <= 1.0),
        "{:?}",
        m.zeros_z
    );
    let coulomb = id.friction.coulomb_v.unwrap();
    assert!(
        (coulomb / true_coulomb_v(&rig) - 1.0).abs() < 0.15,
        "{coulomb}"
    );
    let mode = id.mode_model().expect("the data show the beam mode");
    let hz = mode.reading.modes[0].natural_frequency_hz;
    assert!((hz / 7.5 - 1.0).abs() < 0.01, "{hz}");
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

#[test]
fn varied_rigs_read_back_their_own_velocity_gain() {
    // Acceptance: vary = 0.2, seeds 1–10: no real zero above 1; K within 3 % of the varied rig's.
    for seed in 1..=10 {
        let rig = RigParameters::default().vary(0.2, seed).unwrap();
        let set = run_experiments(&rig, &ExperimentDesign::default(), seed).unwrap();
        let id = identify(&set, &IdentifyOptions::default()).unwrap();
        let m = id.recommended();
        let tau = m.reading.time_constant_s.unwrap();
        let k = m.reading.velocity_gain_counts_per_s_per_v.unwrap() / tau;
        assert!(
            (k / true_k(&rig) - 1.0).abs() < 0.03,
            "seed {seed}: {} K = {k}, rig {}",
            m.label,
            true_k(&rig)
        );
        assert!(
            m.zeros_z.iter().all(|z| z.im != 0.0 || z.re <= 1.0),
            "seed {seed}: {} zeros {:?}",
            m.label,
            m.zeros_z
        );
    }
}
