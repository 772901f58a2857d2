//! Root locus against an independent tool: the critical gain and the three ζ = 0.7 gains of the
//! lead a = −0.6, b = −0.92 on ZOH(G1), from `tools/oracles/root_locus_lead.py` (python-control
//! 0.10.2 `margin`, numpy roots, scipy brentq; versions in the fixture). Tolerance 1e-9 relative:
//! both sides polish to near machine precision, so this checks the method, not the grid.

use servolab::controller::Controller;
use servolab::design::root_locus::{
    RootLocusOptions, gains_for_damping, pick_solution, root_locus,
};

const ORACLE: &str = include_str!("fixtures/root_locus_lead_oracle.json");

#[test]
fn critical_gain_and_damping_gains_match_python_control() {
    let oracle: serde_json::Value = serde_json::from_str(ORACLE).unwrap();
    let plant = servolab::brief::g1_zoh(0.04).unwrap();
    let shape = Controller::Lead {
        a: -0.6,
        b: -0.92,
        k: 1.0,
    }
    .unit_gain_transfer_function(0.04)
    .unwrap()
    .series(&plant)
    .unwrap();
    let locus = root_locus(&shape, &RootLocusOptions::default()).unwrap();
    let kc = locus.critical_gain.unwrap();
    let expected = oracle["critical_gain"].as_f64().unwrap();
    assert!(
        (kc.gain - expected).abs() < 1e-9 * expected,
        "{} vs {expected}",
        kc.gain
    );
    let wc = oracle["critical_frequency_rad_s"].as_f64().unwrap();
    assert!((kc.frequency_rad_s - wc).abs() < 1e-7 * wc);

    let solutions = gains_for_damping(&shape, &locus, 0.7).unwrap();
    let expected = oracle["gains_for_damping"].as_array().unwrap();
    assert_eq!(solutions.len(), 3, "{solutions:?}");
    for (s, e) in solutions.iter().zip(expected) {
        let g = e["gain"].as_f64().unwrap();
        assert!((s.gain - g).abs() < 1e-9 * g, "{} vs {g}", s.gain);
        assert!((s.pole.re - e["pole_re"].as_f64().unwrap()).abs() < 1e-9);
        assert!((s.pole.im - e["pole_im"].as_f64().unwrap()).abs() < 1e-9);
        assert!((s.damping_ratio - 0.7).abs() < 1e-9, "{}", s.damping_ratio);
    }
    // The rule: stable, dominant, largest ωn → the third gain.
    let picked = pick_solution(&solutions, None).unwrap();
    assert_eq!(picked.gain, solutions[2].gain);
    // With ωn asked for, the nearest one.
    let picked = pick_solution(&solutions, Some(4.0)).unwrap();
    assert_eq!(picked.gain, solutions[1].gain);
}
