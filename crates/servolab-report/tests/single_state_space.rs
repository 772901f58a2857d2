//! The Bode figure of a Part II design (`servolab_report::single_state_space`): it is the loop
//! broken at the plant input, L(z) of `plant_input_loop`. Its margins are `plant_input_loop`'s
//! GM and PM to 1e-9; the rendered figure says which loop it is, puts its guides at those
//! margins and crossovers and its Ms in the title, and its |L| curve is |L(e^{jωT})| of that
//! L, read back from the CSV; for full-state feedback, a prediction estimator, and the LQR with
//! a current (Kalman) estimator and integral action.

use num_complex::Complex64;
use servolab::design::evaluate::BODE_POINTS;
use servolab::pipeline::state_space::GainChoice;
use servolab::statespace::design::{AntiWindup, DesignSpec, EstimatorSpec, FeedbackSpec, design};
use servolab::statespace::estimator::{EstimatorKind, EstimatorSource};
use servolab::statespace::place::PoleSpec;
use servolab::statespace::realize::{motor_physical, zero_order_hold};
use servolab::statespace::riccati::KalmanNoise;
use servolab_report::format::number;
use servolab_report::single::AnalysisOptions;
use servolab_report::single_state_space::analyze_state_space;

const T: f64 = 0.04;

/// One CSV row: panel, series, x and y (either empty for a guide).
struct Row {
    panel: usize,
    series: String,
    x: Option<f64>,
    y: Option<f64>,
}

/// The rows of a figure's CSV (`panel,"x axis","y axis","series",x,y`; no commas in the labels
/// of these panels).
fn rows(csv: &str) -> Vec<Row> {
    csv.lines()
        .skip(1)
        .map(|line| {
            let fields: Vec<&str> = line.split(',').collect();
            assert_eq!(fields.len(), 6, "{line}");
            let value = |s: &str| (!s.is_empty()).then(|| s.parse::<f64>().unwrap());
            Row {
                panel: fields[0].parse().unwrap(),
                series: fields[3].trim_matches('"').to_string(),
                x: value(fields[4]),
                y: value(fields[5]),
            }
        })
        .collect()
}

fn pair(zeta: f64, wn_rad_s: f64) -> PoleSpec {
    PoleSpec::DampingFrequency { zeta, wn_rad_s }
}

fn cases() -> Vec<(&'static str, GainChoice, DesignSpec)> {
    let placed = |poles: Vec<PoleSpec>| GainChoice::PolePlacement { poles };
    vec![
        (
            "full state",
            placed(vec![pair(0.7, 10.0)]),
            DesignSpec::default(),
        ),
        (
            "prediction",
            placed(vec![pair(0.7, 12.0)]),
            DesignSpec {
                feedback: FeedbackSpec::Poles(vec![pair(0.7, 12.0)]),
                estimator: EstimatorSpec {
                    kind: EstimatorKind::Prediction,
                    source: EstimatorSource::Poles {
                        poles: vec![pair(0.7, 35.0)],
                    },
                },
                ..DesignSpec::default()
            },
        ),
        (
            "LQR, current Kalman estimator, integral",
            GainChoice::Lqr {
                state_max: vec![50.0, 1500.0, 300.0],
                command_max_v: 4.0,
            },
            DesignSpec {
                feedback: FeedbackSpec::Lqr {
                    state_weights: vec![1.0 / 2500.0, 1.0 / 2.25e6, 1.0 / 9.0e4],
                    command_weight: 1.0 / 16.0,
                },
                estimator: EstimatorSpec {
                    kind: EstimatorKind::Current,
                    source: EstimatorSource::Kalman {
                        noise: KalmanNoise::default(),
                    },
                },
                integral: Some(AntiWindup::ConditionalIntegration),
                ..DesignSpec::default()
            },
        ),
    ]
}

#[test]
fn the_bode_figure_is_the_loop_broken_at_the_plant_input_with_its_margins() {
    let plant = zero_order_hold(&motor_physical(6450.0, 0.4).unwrap(), T).unwrap();
    let options = AnalysisOptions {
        rig: None,
        ..AnalysisOptions::default()
    };
    let mut gain_margins = 0;
    for (name, gain, spec) in cases() {
        let d = design(&plant, &spec).unwrap();
        let a = analyze_state_space(name, gain, &d, &options).unwrap();
        let at_input = a.outcome.plant_input_loop.clone().unwrap();
        let (bode, m) = a.plant_input_bode().unwrap().unwrap();

        // The figure's margins are plant_input_loop's.
        let pm = m.phase_margin.expect("a gain crossover");
        let pm_loop = at_input.phase_margin_deg.unwrap();
        assert!(
            (pm.phase_margin_deg - pm_loop).abs() <= 1e-9,
            "{name}: PM {} vs {pm_loop}",
            pm.phase_margin_deg
        );
        assert_eq!(
            m.gain_margin.is_some(),
            at_input.gain_margin_db.is_some(),
            "{name}"
        );
        if let (Some(gm), Some(gm_loop)) = (m.gain_margin, at_input.gain_margin_db) {
            assert!(
                (gm.gain_margin_db - gm_loop).abs() <= 1e-9,
                "{name}: GM {} vs {gm_loop}",
                gm.gain_margin_db
            );
            gain_margins += 1;
        }
        // On Part I's grid: up to the Nyquist frequency, BODE_POINTS points.
        let w = &bode.open_loop.omega_rad_s;
        assert_eq!(w.len(), BODE_POINTS, "{name}");
        assert!((w[w.len() - 1] - std::f64::consts::PI / T).abs() < 1e-9);

        let figure = a.bode_figure().unwrap().unwrap().render().unwrap();
        assert!(
            figure.svg.contains("loop broken at the plant input")
                && figure
                    .svg
                    .contains("phase of L (broken at the plant input)"),
            "{name}: the titles say which loop"
        );
        let ms = format!("(Ms {})", number(at_input.sensitivity_peak, 3));
        assert!(figure.svg.contains(&ms), "{name}: {ms} not in the title");
        let rows = rows(&figure.csv);
        let series = |panel: usize, s: &str| -> Vec<&Row> {
            rows.iter()
                .filter(|r| r.panel == panel && r.series == s)
                .collect()
        };
        for (panel, s) in [
            (1, "|L|"),
            (1, "|T|"),
            (1, "guide: 0 dB"),
            (1, "guide: ωc"),
            (2, "∠L"),
            (2, "guide: −180°"),
        ] {
            assert!(
                !series(panel, s).is_empty(),
                "{name}: no {s} in panel {panel}"
            );
        }
        // The PM guide at ωc, labelled with plant_input_loop's PM.
        let pm_guide = series(2, &format!("guide: PM {}°", number(pm_loop, 3)));
        assert_eq!(pm_guide.len(), 1, "{name}: the PM guide");
        let wc = pm_guide[0].x.unwrap();
        assert!((wc / pm.gain_crossover_rad_s - 1.0).abs() < 1e-5, "{name}");
        if let Some(gm_loop) = at_input.gain_margin_db {
            let gm_guide = series(1, &format!("guide: GM {} dB", number(gm_loop.abs(), 3)));
            assert_eq!(gm_guide.len(), 1, "{name}: the GM guide");
        }
        // |L| drawn is |L(e^{jωT})| of the loop at the plant input (the CSV's six digits).
        let magnitude = series(1, "|L|");
        // Thinned to what the SVG draws, but over the whole grid.
        assert!(magnitude.len() > 4, "{name}: {} points", magnitude.len());
        let drawn_to = magnitude[magnitude.len() - 1].x.unwrap();
        assert!(
            (drawn_to * T / std::f64::consts::PI - 1.0).abs() < 1e-5,
            "{name}"
        );
        for r in magnitude {
            let (w, db) = (r.x.unwrap(), r.y.unwrap());
            let l = at_input
                .loop_gain
                .evaluate(Complex64::from_polar(1.0, w * T));
            let want = 20.0 * l.norm().log10();
            assert!(
                (db - want).abs() <= 1e-3 * want.abs().max(1.0),
                "{name}: |L| at {w} rad/s drawn {db} dB, L gives {want} dB"
            );
        }
    }
    assert!(gain_margins >= 1, "no case had a gain margin to compare");
}
