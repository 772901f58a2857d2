//! A chosen model without a state-space realization is a finding of the run, not its end
//! (issue 15): Part II records why, `summary.json` says so beside Part I's rows, no Part II
//! file is written, and the report's summary and Part II section say why.

use servolab::lti::TransferFunction;
use servolab::pipeline::state_space::{StateSpaceInputs, state_space_stage};
use servolab::pipeline::{Quiet, RunConfig, run_pipeline};

#[test]
fn an_unrealizable_model_is_reported_beside_part_one() {
    let mut config = RunConfig::default();
    config.design.tuned_forms.clear();
    let mut run = run_pipeline(&config, &Quiet).unwrap();
    let part_one_rows = run.designs.len() + run.counter_examples.len();
    // Part II of the same run on a biproper model, (z − 0.5)/(z − 0.9): it has a direct
    // feed-through, so no strictly proper realization x(k+1) = Φx + Γu, y = Hx exists.
    let biproper = TransferFunction::discrete(&[1.0, -0.5], &[1.0, -0.9], 0.04).unwrap();
    let inputs = StateSpaceInputs {
        model: ("biproper1", &biproper),
        reference: &run.trajectory,
        target: run.target,
        friction_v: None,
        command_limit_v: config.design.command_limit_v,
        config: &config.statespace,
    };
    run.state_space = state_space_stage(&inputs, &config.initials);
    let ss = &run.state_space;
    assert!(ss.realization.is_none() && ss.designs.is_empty());
    assert_eq!(ss.failures.len(), 1);
    let failure = &ss.failures[0];
    assert_eq!(failure.design, "Part II");
    assert!(
        failure.reason.contains("biproper1") && failure.reason.contains("[identify] choose"),
        "{}",
        failure.reason
    );

    let summary: serde_json::Value = serde_json::from_str(&run.summary_json().unwrap()).unwrap();
    let listed = summary["state_space_failures"].as_array().unwrap();
    assert_eq!(listed.len(), 1);
    assert_eq!(listed[0]["design"], "Part II");
    assert_eq!(listed[0]["reason"], failure.reason.as_str());
    let rows = summary["designs"].as_array().unwrap();
    assert_eq!(rows.len(), part_one_rows, "Part I's rows, no ss row");
    assert!(rows.iter().all(|r| r["kind"] != "ss"));

    let files: Vec<String> = run
        .outputs()
        .unwrap()
        .iter()
        .map(|f| f.relative_path.display().to_string())
        .collect();
    assert!(
        files.iter().any(|f| f == "controllers/sllead.m"),
        "{files:?}"
    );
    assert!(
        !files.iter().any(|f| f.starts_with("controllers/slss")),
        "{files:?}"
    );

    let html = servolab_report::render_run(&run).unwrap().html;
    let section_of = |id: &str| {
        let start = html.find(&format!("id=\"{id}\"")).expect(id);
        let rest = &html[start..];
        rest[..rest.find("</section>").unwrap()].to_string()
    };
    let section = section_of("state-space");
    assert!(
        section.contains("No Part II design: the design model biproper1 has no state-space"),
        "{}",
        &section[..section.len().min(2000)]
    );
    assert!(
        section_of("summary")
            .contains("Part II (state space): no design. Part II: the design model"),
        "{}",
        section_of("summary")
    );
}
