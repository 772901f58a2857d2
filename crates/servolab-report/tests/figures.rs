//! The figures of a whole run, checked as a reader would: every text at least 11 px, and every
//! tick label a well-formed number (the defects this catches: `500000.0`, `1e-14`, ASCII minus
//! signs, labels run together). Also: every figure has its SVG and its CSV, the CSV has a row
//! for every point drawn, and the folder stays a few MB.

use servolab::pipeline::{Quiet, RunConfig, run_pipeline};
use servolab_report::format;
use servolab_report::plot::svg::text_elements;

/// Text made only of the characters of a number, as a tick label is.
fn numeric_looking(text: &str) -> bool {
    text.chars().any(|c| c.is_ascii_digit())
        && text
            .chars()
            .all(|c| c.is_ascii_digit() || ".−-×⁰¹²³⁴⁵⁶⁷⁸⁹⁻e+ ".contains(c))
}

/// A tick label as the report writes them: it parses, uses the typographic minus, no `e`
/// notation, no trailing zeros after a decimal point, at most six integer digits.
fn well_formed(text: &str) -> bool {
    let integer_digits = text
        .split(['.', '×'])
        .next()
        .map_or(0, |i| i.chars().filter(char::is_ascii_digit).count());
    let trailing_zero = text.contains('.') && !text.contains('×') && text.ends_with('0');
    let foreign = text.contains(['-', 'e', ' ']);
    format::parse(text).is_some() && !foreign && !trailing_zero && integer_digits <= 6
}

#[test]
fn the_checks_catch_the_old_defects() {
    for bad in ["500000.0", "1e-14", "-3", "0.50", "1 2", "10⁻¹⁴1"] {
        assert!(numeric_looking(bad), "{bad}");
        assert!(!well_formed(bad), "{bad}");
    }
    for good in ["0", "−0.5", "10³", "13.3×10⁻⁶", "100", "2.5"] {
        assert!(well_formed(good), "{good}");
    }
}

#[test]
fn every_figure_has_readable_text_well_formed_ticks_and_its_data() {
    let mut config = RunConfig::default();
    config.design.candidates = 4096;
    let run = run_pipeline(&config, &Quiet).unwrap();
    let report = servolab_report::render_run(&run).unwrap();
    let svgs: Vec<_> = report
        .figures
        .iter()
        .filter(|f| f.relative_path.extension().is_some_and(|e| e == "svg"))
        .collect();
    assert!(svgs.len() > 3 * run.designs.len(), "{} figures", svgs.len());
    let mut ticks = 0;
    for f in &svgs {
        let name = f.relative_path.display().to_string();
        let svg = String::from_utf8(f.bytes.clone()).unwrap();
        assert!(svg.starts_with("<?xml") && svg.contains("xmlns=\"http://www.w3.org/2000/svg\""));
        let texts = text_elements(&svg);
        let is_diagram = name.contains("diagram");
        for (text, size) in &texts {
            assert!(*size >= 11.0, "{name}: '{text}' at {size} px");
            if numeric_looking(text) && !is_diagram {
                ticks += 1;
                assert!(well_formed(text), "{name}: malformed tick label '{text}'");
            }
        }
        let csv = f.relative_path.with_extension("csv");
        let data = report.figures.iter().find(|g| g.relative_path == csv);
        if is_diagram {
            assert!(data.is_none(), "the diagram has no data");
            continue;
        }
        let data = String::from_utf8(data.expect("a CSV beside each plot").bytes.clone()).unwrap();
        assert!(
            data.starts_with("panel,x axis,y axis,series,x,y\n"),
            "{name}"
        );
        assert!(data.lines().count() > 2, "{name}: no data rows");
    }
    assert!(
        ticks > 20 * svgs.len() / 2,
        "only {ticks} tick labels found"
    );
    // Thinned to what shows, the figures of the default forms stay a few MB (12 MB before).
    let bytes: usize = report.figures.iter().map(|f| f.bytes.len()).sum();
    assert!(bytes < 3_500_000, "figures/ holds {bytes} bytes");
}

/// The CSV holds the drawn numbers: the reference's figure (126 samples across 720 px, so not
/// thinned) lists the trajectory's samples, every one of them, to the CSV's six significant
/// digits (relative error at most 5·10⁻⁶; exact zeros stay zero).
#[test]
fn the_reference_csv_holds_the_trajectory() {
    let mut config = RunConfig::default();
    config.design.candidates = 4096;
    config.design.forms = vec![servolab::controller::ControllerKind::Lead];
    config.design.tuned_forms = vec![];
    let run = run_pipeline(&config, &Quiet).unwrap();
    let report = servolab_report::render_run(&run).unwrap();
    let csv = report
        .figures
        .iter()
        .find(|f| {
            f.relative_path
                .to_string_lossy()
                .ends_with("-reference.csv")
        })
        .expect("the reference figure's data");
    let text = String::from_utf8(csv.bytes.clone()).unwrap();
    let position: Vec<f64> = text
        .lines()
        .filter(|l| l.starts_with("1,") && l.contains("\"position r\""))
        .map(|l| l.rsplit(',').next().unwrap().parse().unwrap())
        .collect();
    assert_eq!(position.len(), run.trajectory.position_counts.len());
    for (written, sample) in position.iter().zip(&run.trajectory.position_counts) {
        assert!(
            (written - sample).abs() <= 5e-6 * sample.abs(),
            "{written} for {sample}"
        );
    }
}
