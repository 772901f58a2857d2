//! Oracle tests of the foundation against values written by scipy and python-control.
//!
//! The fixture `tests/fixtures/oracles/foundation.json` is produced by
//! `tools/oracles/foundation.py` (tool versions are recorded in the file). Tolerances are stated
//! at each assertion with the reason.

use num_complex::Complex64;
use serde_json::Value;
use servolab::controller::Controller;
use servolab::lti::TransferFunction;
use servolab::lti::discretize::{Discretization, discretize};
use servolab::lti::frequency::frequency_response;
use servolab::lti::margins::margins;
use servolab::simulate::{LoopOptions, Outcome, simulate_closed_loop};
use servolab::trajectory::{TrajectorySpec, build_trajectory};

/// `c` on the brief's time base.
fn at(c: servolab::controller::Controller) -> servolab::controller::SampledController {
    servolab::controller::SampledController::on(c, servolab::brief::time_base())
}

fn fixture() -> Value {
    let text = include_str!("fixtures/oracles/foundation.json");
    serde_json::from_str(text).expect("fixture parses")
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .expect("array")
        .iter()
        .map(|x| x.as_f64().expect("number"))
        .collect()
}

fn assert_close(a: f64, b: f64, rel: f64, what: &str) {
    let scale = a.abs().max(b.abs()).max(f64::MIN_POSITIVE);
    assert!(
        (a - b).abs() <= rel * scale,
        "{what}: {a} vs {b} (rel {:.3e})",
        (a - b).abs() / scale
    );
}

/// scipy's cont2discrete (matrix exponential) against ours: 1e-10 relative on every coefficient,
/// the level at which two double-precision matrix exponentials of these well-scaled systems agree.
#[test]
fn zoh_matches_scipy() {
    for case in fixture()["zoh"].as_array().unwrap() {
        let g = TransferFunction::continuous(&floats(&case["num"]), &floats(&case["den"])).unwrap();
        let t = case["t"].as_f64().unwrap();
        let d = discretize(&g, t, Discretization::ZeroOrderHold).unwrap();
        let num = floats(&case["num_d"]);
        let den = floats(&case["den_d"]);
        let scale = num.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let ours = d.numerator().descending_padded(num.len());
        for (a, b) in ours.iter().zip(&num) {
            assert!(
                (a - b).abs() <= 1e-10 * scale,
                "{}: num {a} vs {b}",
                case["name"]
            );
        }
        for (a, b) in d.denominator().descending().iter().zip(&den) {
            assert!((a - b).abs() <= 1e-12, "{}: den {a} vs {b}", case["name"]);
        }
    }
}

/// python-control's Tustin (with prewarp) against ours: 1e-12 relative (a rational substitution,
/// exact up to rounding).
#[test]
fn tustin_matches_python_control() {
    for case in fixture()["tustin"].as_array().unwrap() {
        let g = TransferFunction::continuous(&floats(&case["num"]), &floats(&case["den"])).unwrap();
        let t = case["t"].as_f64().unwrap();
        let prewarp = case["prewarp_rad_s"].as_f64();
        let d = discretize(
            &g,
            t,
            Discretization::Tustin {
                prewarp_rad_s: prewarp,
            },
        )
        .unwrap();
        let den = floats(&case["den_d"]);
        let lead = den[0];
        let num: Vec<f64> = floats(&case["num_d"]).iter().map(|x| x / lead).collect();
        for (a, b) in d.numerator().descending_padded(num.len()).iter().zip(&num) {
            assert_close(*a, *b, 1e-12, "tustin numerator");
        }
        for (a, b) in d
            .denominator()
            .descending()
            .iter()
            .zip(den.iter().map(|x| x / lead))
        {
            assert_close(*a, b, 1e-12, "tustin denominator");
        }
    }
}

/// Margins against scipy brentq on the exact loop functions (xtol 1e-15), 1e-9 relative; also
/// within 1e-8 of python-control's `margin`, which interpolates when it falls back to FRD data.
#[test]
fn margins_match_independent_root_finding() {
    for case in fixture()["loops"].as_array().unwrap() {
        let name = case["name"].as_str().unwrap();
        let l = TransferFunction::discrete(
            &floats(&case["num"]),
            &floats(&case["den"]),
            case["t"].as_f64().unwrap(),
        )
        .unwrap();
        let m = margins(&l).unwrap();
        let brentq = &case["brentq"];
        let gc = floats(&brentq["gain_crossovers_rad_s"]);
        let pm = floats(&brentq["phase_margins_deg"]);
        assert_eq!(m.gain_crossings.len(), gc.len(), "{name}");
        for (ours, (w, p)) in m.gain_crossings.iter().zip(gc.iter().zip(&pm)) {
            assert_close(ours.gain_crossover_rad_s, *w, 1e-9, name);
            assert_close(ours.phase_margin_deg, *p, 1e-9, name);
        }
        let pc = floats(&brentq["phase_crossovers_rad_s"]);
        let gm = floats(&brentq["gain_margins_ratio"]);
        assert_eq!(m.phase_crossings.len(), pc.len(), "{name}");
        for (ours, (w, g)) in m.phase_crossings.iter().zip(pc.iter().zip(&gm)) {
            assert_close(ours.phase_crossover_rad_s, *w, 1e-9, name);
            assert_close(ours.gain_margin_ratio, *g, 1e-9, name);
        }
        let pc_margin = &case["python_control_margin"];
        assert_close(
            m.gain_margin.unwrap().gain_margin_ratio,
            pc_margin["gm_ratio"].as_f64().unwrap(),
            1e-8,
            name,
        );
        assert_close(
            m.phase_margin.unwrap().phase_margin_deg,
            pc_margin["pm_deg"].as_f64().unwrap(),
            1e-8,
            name,
        );
        assert!(m.closed_loop_stable, "{name}");
    }
}

/// Closed-loop poles (roots of den + num) against python-control's `feedback(L, 1).poles()`:
/// 1e-9 absolute (eigenvalues of well-separated roots).
#[test]
fn feedback_poles_match_python_control() {
    for case in fixture()["loops"].as_array().unwrap() {
        let l = TransferFunction::discrete(
            &floats(&case["num"]),
            &floats(&case["den"]),
            case["t"].as_f64().unwrap(),
        )
        .unwrap();
        let mut ours = l.unity_feedback().unwrap().poles().unwrap();
        ours.sort_by(|a, b| a.re.total_cmp(&b.re).then(a.im.total_cmp(&b.im)));
        let theirs: Vec<Complex64> = case["closed_loop_poles"]
            .as_array()
            .unwrap()
            .iter()
            .map(|p| Complex64::new(p[0].as_f64().unwrap(), p[1].as_f64().unwrap()))
            .collect();
        assert_eq!(ours.len(), theirs.len());
        for p in &theirs {
            let nearest = ours
                .iter()
                .map(|q| (q - p).norm())
                .fold(f64::INFINITY, f64::min);
            assert!(
                nearest < 1e-9,
                "{}: pole {p} not found ({nearest:e})",
                case["name"]
            );
        }
    }
}

/// Bode data against scipy's dfreqresp: magnitude to 1e-10 dB, phase to 1e-9° modulo 360.
#[test]
fn frequency_response_matches_scipy() {
    let f = fixture();
    let fr = &f["frequency_response"];
    let lead = Controller::Lead {
        a: -0.6,
        b: -0.92,
        k: 0.004,
    };
    let loop_gain = lead
        .transfer_function(0.04)
        .unwrap()
        .series(&servolab::brief::g1_zoh(0.04).unwrap())
        .unwrap();
    let w = floats(&fr["omega_rad_s"]);
    let r = frequency_response(&loop_gain, &w).unwrap();
    for (i, (m, p)) in floats(&fr["magnitude_db"])
        .iter()
        .zip(floats(&fr["phase_deg_wrapped"]))
        .enumerate()
    {
        assert!(
            (r.magnitude_db[i] - m).abs() < 1e-10,
            "magnitude at {}",
            w[i]
        );
        let d = (r.phase_deg[i] - p).rem_euclid(360.0);
        assert!(
            d.min(360.0 - d) < 1e-9,
            "phase at {}: {} vs {p}",
            w[i],
            r.phase_deg[i]
        );
    }
}

/// The acceptance loop of issue 2 (lead a=-0.6, b=-0.92, K=0.004 on ZOH(G1)) against a plain
/// Python transcription of `docs/domain.md`'s loop: RMS to 1e-9 relative, for the ±4 V limit (never
/// saturates) and a ±0.5 V limit (saturates); outputs sample by sample to 1e-9 relative.
#[test]
fn brief_loop_matches_independent_transcription() {
    let f = fixture();
    let plant = discretize(&servolab::brief::g1(), 0.04, Discretization::ZeroOrderHold).unwrap();
    let r = build_trajectory(&TrajectorySpec::brief(), servolab::brief::time_base()).unwrap();
    for case in f["brief_loop"].as_array().unwrap() {
        let c: Controller = serde_json::from_value(case["controller"].clone()).unwrap();
        let limit = case["limit_v"].as_f64().unwrap();
        let options = LoopOptions {
            command_limit_v: limit,
            ..LoopOptions::default()
        };
        let run = simulate_closed_loop(&plant, &at(c), &r.position_counts, &options).unwrap();
        assert_eq!(run.outcome, Outcome::Completed);
        let m = run.metrics.unwrap();
        assert_close(
            m.rms_error_counts,
            case["rms_error_counts"].as_f64().unwrap(),
            1e-9,
            "rms",
        );
        assert_close(
            m.peak_command_v,
            case["peak_command_v"].as_f64().unwrap(),
            1e-9,
            "peak",
        );
        assert_eq!(
            m.saturated_fraction,
            case["saturated_fraction"].as_f64().unwrap()
        );
        for (a, b) in run
            .samples
            .output_counts
            .iter()
            .zip(floats(&case["output_counts"]))
        {
            assert!((a - b).abs() <= 1e-9 * b.abs().max(1.0), "{a} vs {b}");
        }
        if limit == 0.5 {
            assert!(m.saturated_fraction > 0.0, "the 0.5 V case must saturate");
        }
    }
    // The unsaturated case also equals scipy's dlsim of the closed loop.
    let dlsim = f["dlsim_rms_error_counts"].as_f64().unwrap();
    let run = simulate_closed_loop(
        &plant,
        &at(Controller::Lead {
            a: -0.6,
            b: -0.92,
            k: 0.004,
        }),
        &r.position_counts,
        &LoopOptions::default(),
    )
    .unwrap();
    assert_close(run.metrics.unwrap().rms_error_counts, dlsim, 1e-9, "dlsim");
}
