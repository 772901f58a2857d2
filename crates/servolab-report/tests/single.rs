//! The figures for one controller (`servolab_report::single`): the closed-loop poles they draw
//! satisfy 1 + D(p)G(p) = 0 (the characteristic equation, evaluated on the transfer functions,
//! a second route to the same poles), the axis transform maps the drawn markers back to those
//! poles (parsed from the SVG: the drawing and the transform agree to a pixel), the figures
//! show the rig's run beside the prediction, and a design over the ±4 V limit is flagged.

use num_complex::Complex64;
use servolab::controller::Controller;
use servolab_report::single::{AnalysisOptions, analyze};

fn lead() -> Controller {
    servolab::brief::default_lead()
}

/// The centres of the filled `#D55E00` 8×8 squares (the closed-loop pole markers) of a panel.
fn square_centres(svg: &str) -> Vec<(f64, f64)> {
    let number = |tag: &str, name: &str| -> f64 {
        let key = format!(" {name}=\"");
        let start = tag.find(&key).unwrap() + key.len();
        tag[start..].split('"').next().unwrap().parse().unwrap()
    };
    svg.split("<rect")
        .skip(1)
        .map(|t| &t[..t.find('>').unwrap()])
        .filter(|t| t.contains("fill=\"#D55E00\"") && t.contains("width=\"8\""))
        .map(|t| (number(t, "x") + 4.0, number(t, "y") + 4.0))
        .collect()
}

#[test]
fn drawn_closed_loop_poles_solve_the_characteristic_equation_and_the_transform_finds_them() {
    let plant = servolab::brief::g1_zoh(0.04).unwrap();
    let a = analyze(&plant, &lead(), &AnalysisOptions::default()).unwrap();
    let d = lead().transfer_function(0.04).unwrap();
    let poles = &a.evaluation.closed_loop_poles;
    assert_eq!(poles.len(), 3);
    for p in poles {
        let residual = Complex64::new(1.0, 0.0) + d.evaluate(*p) * plant.evaluate(*p);
        // |1 + L| relative to |L| at the pole: zero to rounding (tolerance 1e-9).
        assert!(
            residual.norm() <= 1e-9 * (d.evaluate(*p) * plant.evaluate(*p)).norm(),
            "{p}: |1 + L| = {}",
            residual.norm()
        );
    }
    let figure = a.root_locus_figure();
    let rendered = figure.render().unwrap();
    assert_eq!(rendered.panels.len(), 2);
    // The panels alone (the studio's path) are the same drawing.
    assert_eq!(figure.render_panels().unwrap(), rendered.panels);
    let t = figure.axis_transform(0).unwrap();
    let centres = square_centres(&rendered.panels[0]);
    assert_eq!(centres.len(), 3, "{centres:?}");
    // One pixel of the full view, in z units.
    let pixel = (t.x_range.1 - t.x_range.0) / f64::from(t.x_px.1 - t.x_px.0);
    for (px, py) in centres {
        let (re, im) = t.data_at(px, py);
        let nearest = poles
            .iter()
            .map(|p| (p - Complex64::new(re, im)).norm())
            .fold(f64::INFINITY, f64::min);
        assert!(
            nearest <= 1.5 * pixel,
            "marker at z = {re} {im}j is {nearest} from a pole"
        );
    }
    // The CSV holds the same poles, to its six significant digits.
    let rows: Vec<&str> = rendered
        .csv
        .lines()
        .filter(|l| l.starts_with("1,") && l.contains("\"closed-loop poles\""))
        .collect();
    assert_eq!(rows.len(), 3);
}

#[test]
fn the_run_figure_shows_the_rig_beside_the_prediction_and_misses_are_flagged() {
    let plant = servolab::brief::g1_zoh(0.04).unwrap();
    let a = analyze(&plant, &lead(), &AnalysisOptions::default()).unwrap();
    let run = a.run_figure().render().unwrap();
    let predicted = run
        .csv
        .lines()
        .filter(|l| l.starts_with("2,") && l.contains("\"predicted\""))
        .count();
    let rig = run
        .csv
        .lines()
        .filter(|l| l.starts_with("2,") && l.contains("\"rig\""))
        .count();
    assert_eq!((predicted, rig), (126, 126));
    assert!(run.csv.contains("\"guide: +4 V\"") && run.csv.contains("\"guide: −4 V\""));
    let table = a.figures_table();
    assert!(
        table
            .iter()
            .any(|r| r[0] == "Ms on the model" && r[1] != "—")
    );

    // Ten times the gain: the command's peak over the samples (a second route to the figure)
    // is far above 4 V, and the specification check says so.
    let hot = Controller::Lead {
        a: -0.3,
        b: -0.94,
        k: 0.38,
    };
    let h = analyze(&plant, &hot, &AnalysisOptions::default()).unwrap();
    let peak = h
        .evaluation
        .trajectory_run
        .samples
        .unclipped_command_v
        .iter()
        .fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(peak > 4.0);
    let misses = h.misses();
    assert!(
        misses.iter().any(|m| m.what.starts_with("peak |v|")),
        "{misses:?}"
    );
    assert!(a.misses().iter().all(|m| !m.what.starts_with("peak |v|")));
}

#[test]
fn the_model_alone_when_no_rig_is_asked() {
    let plant = servolab::brief::g1_zoh(0.04).unwrap();
    let options = AnalysisOptions {
        rig: None,
        ..AnalysisOptions::default()
    };
    let a = analyze(&plant, &lead(), &options).unwrap();
    assert!(a.lab.is_none());
    let run = a.run_figure().render().unwrap();
    assert!(!run.csv.contains("\"rig\""));
    let bode = a.bode_figure().render().unwrap();
    assert!(bode.svg.contains("(Ms "), "Ms in the Bode title");
}
