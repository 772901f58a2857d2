//! Issue-level acceptance of the default run (virtual rig, seed 0): every submitted lab form
//! measures at most 60 counts on the rig and the best at most 45, none saturates more than 5 %
//! of its samples, a placed design that measures better than the submitted one of its form
//! names the specification it misses, and P and PI are counter-examples, not submitted. The
//! choice is by the worst case over the lab rig and its varied rigs (`[lab.ensemble]`): the
//! submitted design of each form has the lowest worst-case RMS among the eligible ones, each
//! rig's figure is the one a run on that rig alone gives, and every submitted design with a PM
//! under the lab's 40° names that miss. (Part II's state-space rows, every one exported, are
//! checked in `statespace_rig.rs`.)

use servolab::controller::ControllerKind;
use servolab::lab::evaluate::{EvaluationOptions, evaluate_on_rig};
use servolab::pipeline::{DesignKind, Quiet, RunConfig, run_pipeline};

#[test]
fn submitted_designs_work_on_the_rig() {
    let result = run_pipeline(&RunConfig::default(), &Quiet).unwrap();
    let summary = result.summary();
    let submitted: Vec<_> = summary
        .designs
        .iter()
        .filter(|d| d.submitted && d.kind != DesignKind::StateSpace)
        .collect();
    let kinds: Vec<DesignKind> = submitted.iter().map(|d| d.kind).collect();
    assert_eq!(
        kinds,
        [
            ControllerKind::Lead,
            ControllerKind::Pd,
            ControllerKind::Pid,
            ControllerKind::PidLead
        ]
        .map(DesignKind::Form)
    );
    let mut best = f64::INFINITY;
    for d in &submitted {
        let lab = d.lab_rms_error_counts.unwrap();
        best = best.min(lab);
        assert!(lab <= 60.0, "{:?} measures {lab}", d.kind);
        assert!(d.lab_saturated_fraction.unwrap() <= 0.05);
        assert!(d.lab_peak_command_v.unwrap() <= 4.0);
        assert!(d.lab_hold_error_counts.is_some());
        assert!(
            d.binding_constraint
                .as_deref()
                .unwrap()
                .starts_with("binds")
        );
        for other in summary
            .designs
            .iter()
            .filter(|o| o.kind == d.kind && !o.submitted)
        {
            let better = other.lab_rms_error_counts.unwrap() < lab;
            let named = other
                .binding_constraint
                .as_deref()
                .is_some_and(|b| b.starts_with("misses"));
            assert!(
                !better || named,
                "{:?} {:?}: {}",
                other.kind,
                other.method,
                other.choice
            );
        }
    }
    assert!(best <= 45.0, "best {best}");
    ensemble_choice_is_the_worst_case(&result);
}

/// The submitted design of each lab form has the lowest worst-case RMS over the ensemble among
/// the designs not rejected; the figures are those of independent runs on each rig.
fn ensemble_choice_is_the_worst_case(result: &servolab::pipeline::RunResult) {
    let config = &result.config;
    let DataSourceRig(rig) = data_rig(result);
    let rigs = config.lab.ensemble.rigs(&rig).unwrap();
    assert_eq!(rigs.len(), 1 + config.lab.ensemble.count);
    let options = EvaluationOptions {
        command_limit_v: config.design.command_limit_v,
        travel_limit_counts: config.lab.travel_limit_counts,
    };
    let reference = &result.trajectory.position_counts;
    for d in result.designs.iter().filter(|d| d.submitted) {
        let e = d.ensemble.as_ref().unwrap();
        assert!(e.max_saturated_fraction <= 0.05, "{}: {e:?}", d.kind);
        assert!(e.hit_bumpers.iter().all(|b| !b));
        // An independent run on the last varied rig.
        let alone = evaluate_on_rig(
            rigs.last().unwrap(),
            &d.predicted.sampled_controller(),
            reference,
            &options,
        )
        .unwrap();
        assert_eq!(
            *e.rms_error_counts.last().unwrap(),
            alone.metrics.rms_error_counts
        );
        for other in result
            .designs
            .iter()
            .filter(|o| o.kind == d.kind && !o.submitted)
        {
            let w = other.ensemble.as_ref().unwrap().worst_rms_error_counts;
            assert!(
                w > e.worst_rms_error_counts || other.choice.starts_with("not submitted: it "),
                "{} {:?}: {}",
                other.kind,
                other.method,
                other.choice
            );
        }
        let pm = d.predicted.margins.phase_margin.unwrap().phase_margin_deg;
        let row = result
            .summary()
            .designs
            .into_iter()
            .find(|r| r.submitted && r.kind == DesignKind::Form(d.kind))
            .unwrap();
        assert_eq!(
            row.missed_specs
                .iter()
                .any(|m| m.spec == servolab::design::specs::Spec::PhaseMargin),
            pm < 40.0,
            "{}: PM {pm}, {:?}",
            d.kind,
            row.missed_specs
        );
    }
}

struct DataSourceRig(servolab::lab::rig::RigParameters);

fn data_rig(result: &servolab::pipeline::RunResult) -> DataSourceRig {
    match &result.data_source {
        servolab::pipeline::DataSource::Rig { sidecar } => DataSourceRig(sidecar.rig.clone()),
        other => panic!("the default run's data come from the rig, not {other:?}"),
    }
}
