//! Missed specifications flagged by `design`, `simulate`, `lab evaluate` and `grade`: each flag
//! is raised by a real controller that misses it, beside the figure it concerns and in
//! `--json`, and not by one that meets it.
//!
//! The limits are the defaults of the tuners' constraints (GM ≥ 6 dB, PM ≥ 40° (the lab's, above the tuners' 30°), Ms ≤ 2, chatter
//! ≤ 0.05 V, peak |v| ≤ the 4 V command limit) and at most 5 % of samples saturated. Each flag's
//! figure is checked against the figure the same command prints beside it, the GM also against
//! `servolab margins` (another path through the library), and the still beam's RMS against the
//! reference's own RMS computed here from the brief's reference, sqrt(Σ r²/N).

use std::path::Path;

use serde_json::Value;
use servolab::controller::Controller;
use servolab::export::controller_files::MFile;
use servolab::trajectory::{TrajectorySpec, build_trajectory};

mod common;
use common::{json, run_ok, servolab};

/// G2(s) = 6450 ωr² / (s (s + 0.4) (s² + 2ζωr s + ωr²)), ωr = 2π·7.5 rad/s, ζ = 0.03: the
/// default rig's linear part with the beam mode (DOMAIN.md), numerator and denominator.
fn g2_args() -> [String; 5] {
    let wr = 2.0 * std::f64::consts::PI * 7.5;
    let (a, b) = (2.0 * 0.03 * wr, wr * wr);
    // s (s + 0.4) (s² + a s + b) = s⁴ + (a + 0.4) s³ + (b + 0.4 a) s² + 0.4 b s.
    [
        "--plant-num".into(),
        format!("{}", 6450.0 * b),
        "--plant-den".into(),
        format!("1,{},{},{},0", a + 0.4, b + 0.4 * a, 0.4 * b),
        "--continuous".into(),
    ]
}

/// The `spec` names of a JSON output's `missed_specs`.
fn missed(v: &Value) -> Vec<String> {
    v["missed_specs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m["spec"].as_str().unwrap().to_string())
        .collect()
}

/// The `missed_specs` entry for `spec`.
fn entry<'a>(v: &'a Value, spec: &str) -> &'a Value {
    v["missed_specs"]
        .as_array()
        .unwrap()
        .iter()
        .find(|m| m["spec"] == spec)
        .unwrap_or_else(|| panic!("{spec} not flagged: {v}"))
}

/// The text line that starts with `label`.
fn line<'a>(text: &'a str, label: &str) -> &'a str {
    text.lines()
        .find(|l| l.starts_with(label))
        .unwrap_or_else(|| panic!("no '{label}' line in:\n{text}"))
}

fn reference_rms_counts() -> f64 {
    let r = build_trajectory(&TrajectorySpec::brief(), servolab::brief::time_base()).unwrap();
    let n = r.position_counts.len() as f64;
    (r.position_counts.iter().map(|x| x * x).sum::<f64>() / n).sqrt()
}

#[test]
fn simulate_flags_the_margins_ms_and_chatter_of_a_hot_lead_and_not_of_the_default() {
    // The default lead on ZOH(G1): 11 dB, 45°, no saturation (brief.rs): every spec met.
    let good = json(&run_ok(&["simulate", "--json"]));
    assert!(missed(&good).is_empty(), "{good}");
    assert!(good["gain_margin_db"].as_f64().unwrap().abs() >= 6.0);
    assert!(good["phase_margin_deg"].as_f64().unwrap() >= 30.0);
    assert!(good["sensitivity_peak"].as_f64().unwrap() <= 2.0);
    let text = run_ok(&["simulate"]);
    assert!(line(&text, "specs").contains("all met"), "{text}");
    assert!(!text.contains("MISSED"), "{text}");

    // The same lead with K = 0.1: still stable, but 2.5 dB, 12°, Ms 6 and 0.055 V of chatter.
    let hot = [
        "simulate",
        "--controller",
        "lead",
        "--param",
        "a=-0.3",
        "--param",
        "b=-0.94",
        "--param",
        "K=0.1",
    ];
    let v = json(&run_ok(&[&hot[..], &["--json"]].concat()));
    assert_eq!(v["closed_loop_stable"], true);
    assert_eq!(
        missed(&v),
        ["gain_margin", "phase_margin", "sensitivity_peak", "chatter"]
    );
    for (spec, figure, limit) in [
        ("gain_margin", "gain_margin_db", 6.0),
        ("phase_margin", "phase_margin_deg", 40.0),
        ("sensitivity_peak", "sensitivity_peak", 2.0),
        ("chatter", "chatter_v", 0.05),
    ] {
        let m = entry(&v, spec);
        assert_eq!(
            m["value"].as_f64().unwrap(),
            v[figure].as_f64().unwrap().abs()
        );
        assert_eq!(m["limit"].as_f64().unwrap(), limit, "{spec}");
    }
    let gm = json(&run_ok(
        &[&["margins"][..], &hot[1..], &["--json"]].concat(),
    ))["gain_margin"]["gain_margin_db"]
        .as_f64()
        .unwrap();
    assert!((gm - v["gain_margin_db"].as_f64().unwrap()).abs() < 1e-12);
    let text = run_ok(&hot);
    for (label, flag) in [
        ("GM ", "✗ MISSED: GM 2.55 dB < 6 dB"),
        ("PM ", "✗ MISSED: PM 11.8° < 40°"),
        ("Ms ", "✗ MISSED: Ms 6.18 > 2"),
        ("chatter ", "✗ MISSED: chatter 0.0546 V > 0.05 V"),
    ] {
        assert!(line(&text, label).ends_with(flag), "{label}: {text}");
    }
    assert!(!line(&text, "saturated").contains("MISSED"), "{text}");
}

#[test]
fn simulate_flags_an_unstable_saturating_loop_and_exits_2() {
    let out = servolab()
        .args(["simulate", "--controller", "pd", "--param", "b=-0.8"])
        .args(["--param", "K=0.3"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        line(&text, "stability").contains("UNSTABLE")
            && line(&text, "stability").ends_with("✗ MISSED: the closed loop is unstable"),
        "{text}"
    );
    assert!(line(&text, "saturated").contains("% of samples saturated > 5 %"));
    assert!(line(&text, "peak |v|").contains("✗ MISSED: peak |v|"));
}

#[test]
fn lab_evaluate_flags_saturation_peak_chatter_and_a_beam_that_never_moves() {
    // The default lead on the default rig: 1.26 V, no saturation, the beam moves.
    let good = json(&run_ok(&["lab", "evaluate", "--json"]));
    assert!(missed(&good).is_empty(), "{good}");
    assert!(!run_ok(&["lab", "evaluate"]).contains("MISSED"));

    let hot = [
        "lab",
        "evaluate",
        "--controller",
        "pd",
        "--param",
        "b=-0.85",
    ];
    let v = json(&run_ok(
        &[&hot[..], &["--param", "K=0.15", "--json"]].concat(),
    ));
    assert_eq!(missed(&v), ["chatter", "saturation", "peak_command"]);
    assert_eq!(
        entry(&v, "saturation")["value"].as_f64(),
        v["saturated_fraction"].as_f64()
    );
    assert!(v["saturated_fraction"].as_f64().unwrap() > 0.05);
    assert_eq!(entry(&v, "saturation")["limit"].as_f64(), Some(0.05));
    assert!(v["peak_command_v"].as_f64().unwrap() > 4.0);
    assert_eq!(entry(&v, "peak_command")["limit"].as_f64(), Some(4.0));
    let text = run_ok(&[&hot[..], &["--param", "K=0.15"]].concat());
    assert!(line(&text, "saturated").contains("✗ MISSED"), "{text}");
    assert!(line(&text, "peak |v|").contains("✗ MISSED"), "{text}");
    assert!(line(&text, "lab RMS").ends_with("counts"), "{text}");

    // P at K = 1.25e-5 V/count: 12.5 mV at most, far below the 0.2 V breakaway.
    let still = [
        "lab",
        "evaluate",
        "--controller",
        "p",
        "--param",
        "K=1.25e-5",
    ];
    let v = json(&run_ok(&[&still[..], &["--json"]].concat()));
    assert_eq!(missed(&v), ["beam_moves"]);
    let own = reference_rms_counts();
    let m = entry(&v, "beam_moves");
    assert!((m["limit"].as_f64().unwrap() - own).abs() < 1e-9 * own);
    assert!((m["value"].as_f64().unwrap() - own).abs() <= 0.01 * own);
    let text = run_ok(&still);
    assert!(
        line(&text, "lab RMS").contains("✗ MISSED: the beam never moves"),
        "{text}"
    );
    assert!(line(&text, "controller").contains("K = 12.5×10⁻⁶ V/count"));
}

#[test]
fn design_flags_a_placed_pd_that_ignores_the_beam_mode() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_str().unwrap();
    // On ZOH(G1) the placed PD meets every spec ...
    let v = json(&run_ok(&["design", "pd", "--json", "-o", out]));
    assert!(missed(&v).is_empty(), "{v}");
    // ... on ZOH(G2), with the 7.5 Hz mode, its crossover near the mode misses GM, PM and Ms.
    let g2 = g2_args();
    let g2: Vec<&str> = g2.iter().map(String::as_str).collect();
    let args = [&["design", "pd", "--force", "-o", out][..], &g2].concat();
    let v = json(&run_ok(&[&args[..], &["--json"]].concat()));
    assert_eq!(
        missed(&v),
        ["gain_margin", "phase_margin", "sensitivity_peak"]
    );
    let margins = &v["evaluation"]["margins"];
    assert_eq!(
        entry(&v, "gain_margin")["value"].as_f64().unwrap(),
        margins["gain_margin"]["gain_margin_db"]
            .as_f64()
            .unwrap()
            .abs()
    );
    assert_eq!(
        entry(&v, "phase_margin")["value"].as_f64(),
        margins["phase_margin"]["phase_margin_deg"].as_f64()
    );
    assert!(v["sensitivity_peak"].as_f64().unwrap() > 2.0);
    let text = run_ok(&args);
    for label in ["GM ", "PM ", "Ms "] {
        assert!(line(&text, label).contains("✗ MISSED"), "{label}: {text}");
    }
    assert!(line(&text, "specs").contains("✗ MISSED: GM"), "{text}");
}

fn write_m(dir: &Path, name: &str, controller: Controller) {
    std::fs::write(
        dir.join(name),
        MFile::new(controller, Some(60.0)).to_text(0.04),
    )
    .unwrap();
}

/// The grade of `file` in `grade --json`'s output.
fn grade_of(v: &Value, file: &str) -> Value {
    v["grades"]
        .as_array()
        .unwrap()
        .iter()
        .find(|g| g["file"] == file)
        .unwrap()
        .clone()
}

#[test]
fn grade_marks_a_beam_that_never_moves_as_failing_and_lists_missed_specs() {
    let dir = tempfile::tempdir().unwrap();
    write_m(dir.path(), "aap.m", Controller::P { k: 1.25e-5 });
    write_m(dir.path(), "ablead.m", servolab::brief::default_lead());
    write_m(dir.path(), "acpd.m", Controller::Pd { b: -0.85, k: 0.15 });
    let v = json(&run_ok(&["grade", "--json", dir.path().to_str().unwrap()]));
    let grade = |file: &str| grade_of(&v, file);
    let still = grade("aap.m");
    assert!(
        still["verdict"]
            .as_str()
            .unwrap()
            .starts_with("beam never moves (failing)"),
        "{still}"
    );
    assert_eq!(missed(&still), ["beam_moves"]);
    let own = reference_rms_counts();
    assert!((still["lab_rms_error_counts"].as_f64().unwrap() - own).abs() <= 0.01 * own);
    let lead = grade("ablead.m");
    assert!(missed(&lead).is_empty(), "{lead}");
    assert_eq!(
        missed(&grade("acpd.m")),
        ["chatter", "saturation", "peak_command"]
    );
    let text = run_ok(&["grade", dir.path().to_str().unwrap()]);
    assert!(line(&text, "file").contains("lab RMS") && line(&text, "file").contains("peak |v|"));
    assert!(line(&text, "aap.m").contains("✗ MISSED: the beam never moves"));
    assert!(!line(&text, "ablead.m").contains("MISSED"), "{text}");
    assert!(line(&text, "acpd.m").contains("% of samples saturated > 5 %"));
}

/// `grade`'s `saturates` verdict is the saturation specification's miss (more than 5 % of the
/// samples), not any clipped sample: a PD clipped on one sample of the 126 (0.8 %) is graded on
/// its RMS, a hot PD clipped on far more is `saturates`, and each verdict agrees with its
/// `missed_specs`.
#[test]
fn grade_saturates_only_over_the_five_percent_limit() {
    let dir = tempfile::tempdir().unwrap();
    write_m(dir.path(), "adpd.m", Controller::Pd { b: -0.85, k: 0.08 });
    write_m(dir.path(), "aepd.m", Controller::Pd { b: -0.85, k: 0.15 });
    let v = json(&run_ok(&["grade", "--json", dir.path().to_str().unwrap()]));
    let grade = |file: &str| grade_of(&v, file);
    let few = grade("adpd.m");
    let n = reference_samples();
    let clipped = few["saturated_fraction"].as_f64().unwrap() * n;
    assert!(
        (1.0..=0.05 * n).contains(&clipped.round()),
        "{clipped} clipped samples: {few}"
    );
    let verdict = few["verdict"].as_str().unwrap();
    assert!(!verdict.starts_with("saturates"), "{few}");
    assert!(!missed(&few).contains(&"saturation".to_string()), "{few}");
    let many = grade("aepd.m");
    let fraction = many["saturated_fraction"].as_f64().unwrap();
    assert!(fraction > 0.05, "{many}");
    assert!(
        many["verdict"].as_str().unwrap().starts_with("saturates ("),
        "{many}"
    );
    let s = entry(&many, "saturation");
    assert_eq!(s["value"].as_f64().unwrap(), fraction);
    assert_eq!(s["limit"].as_f64().unwrap(), 0.05);
}

/// The brief's reference has 126 samples (DOMAIN.md), counted here from the trajectory.
fn reference_samples() -> f64 {
    build_trajectory(&TrajectorySpec::brief(), servolab::brief::time_base())
        .unwrap()
        .position_counts
        .len() as f64
}
