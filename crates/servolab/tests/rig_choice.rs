//! Issue-level acceptance of the default run (virtual rig, seed 0): every submitted lab form
//! measures at most 60 counts on the rig and the best at most 45, none saturates more than 5 %
//! of its samples, a placed design that measures better than the submitted one of its form
//! names the specification it misses, and P and PI are counter-examples, not submitted. (Part
//! II's state-space rows, every one exported, are checked in `statespace_rig.rs`.)

use servolab::controller::ControllerKind;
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
}
