//! Why `servolab design --tune` may give another design than `servolab run` on the same model:
//! a sentence made from what this tuning did, compared with what `run` does with its default
//! configuration ([`RunConfig::default`]): the model set, the search, the load step, the
//! constraints, and the choice on the rig that only `run` makes.

use servolab::controller::ControllerKind;
use servolab::design::tune::{Constraints, Robustness, TuneOptions};
use servolab::pipeline::RunConfig;
use servolab::pipeline::config::ModelSetChoice;
use servolab::pipeline::stages::is_lab_form;

use super::show::number;

/// The sentence: every way this tuning (`options` over `models` models) differs from `run`'s
/// for `kind`, then the rig choice, which `run` makes and this command cannot.
pub fn why_it_differs(kind: ControllerKind, options: &TuneOptions, models: usize) -> String {
    let run = RunConfig::default();
    let d = &run.design;
    let mut ways = vec![model_set_words(models, d.model_set)];
    ways.push(format!(
        "refines from {} where run refines from the placed {kind} and the tuned designs of the \
         forms a {kind} contains, with {} candidates where this used {}",
        if options.starts.is_empty() {
            "no start".to_string()
        } else {
            "the --start design".to_string()
        },
        d.candidates,
        options.candidates
    ));
    if options.load_step_v == 0.0 {
        ways.push(
            "judged a load step of 0 V where run uses the identified Coulomb friction \
             (--load-step-v)"
                .into(),
        );
    }
    if options.hold_error_weight != d.hold_error_weight {
        ways.push(format!(
            "weighted the hold error by {} where run weights it by {}",
            number(options.hold_error_weight, 4),
            number(d.hold_error_weight, 4)
        ));
    }
    if options.robustness != d.robustness {
        ways.push(format!(
            "took the {} over the models where run takes the {}",
            robustness_words(options.robustness),
            robustness_words(d.robustness)
        ));
    }
    if options.seed != d.seed {
        ways.push(format!(
            "sampled with seed {} where run uses {}",
            options.seed, d.seed
        ));
    }
    ways.extend(constraint_differences(&options.constraints, &d.constraints));
    format!(
        "servolab run may give another {kind}: this tuning {}; and {}.",
        ways.join("; "),
        rig_choice_words(kind, &run)
    )
}

/// The model set in words.
fn model_set_words(models: usize, run_set: ModelSetChoice) -> String {
    let run_words = match run_set {
        ModelSetChoice::Validated => {
            "the chosen model and up to three more validated ones (the beam mode's first)"
        }
        ModelSetChoice::Chosen => "the chosen model alone",
    };
    format!(
        "used {models} model{} (the plant{}) where run tunes over {run_words}",
        if models == 1 { "" } else { "s" },
        if models == 1 {
            String::new()
        } else {
            format!(" and {} --robust-model file(s)", models - 1)
        }
    )
}

fn robustness_words(r: Robustness) -> &'static str {
    match r {
        Robustness::WorstCase => "worst case",
        Robustness::Mean => "mean",
    }
}

/// Each constraint this tuning held to another limit than run's, in words.
fn constraint_differences(this: &Constraints, run: &Constraints) -> Vec<String> {
    let pairs = [
        (
            "peak |v| ≤",
            "V",
            this.max_peak_command_v,
            run.max_peak_command_v,
        ),
        (
            "GM ≥",
            "dB",
            this.min_gain_margin_db,
            run.min_gain_margin_db,
        ),
        (
            "PM ≥",
            "°",
            this.min_phase_margin_deg,
            run.min_phase_margin_deg,
        ),
        ("chatter ≤", "V", this.max_chatter_v, run.max_chatter_v),
        (
            "Ms ≤",
            "",
            this.max_sensitivity_peak,
            run.max_sensitivity_peak,
        ),
        (
            "Mt ≤",
            "",
            this.max_complementary_sensitivity_peak,
            run.max_complementary_sensitivity_peak,
        ),
        (
            "noise ≤",
            "V",
            this.max_noise_command_v,
            run.max_noise_command_v,
        ),
    ];
    pairs
        .iter()
        .filter(|(_, _, a, b)| a != b)
        .map(|(name, unit, a, b)| {
            format!(
                "held {name} {}{unit} where run holds {}{unit}",
                number(*a, 4),
                number(*b, 4)
            )
        })
        .collect()
}

/// What run does after tuning: the choice on the rig, in words from its configuration.
fn rig_choice_words(kind: ControllerKind, run: &RunConfig) -> String {
    if !is_lab_form(kind) {
        return format!("run submits no {kind}: it is one of the brief's counter-examples");
    }
    let e = &run.lab.ensemble;
    format!(
        "run then submits, of its placed and tuned {kind}, the one with the lowest worst-case lab \
         RMS over the lab rig and {} rigs varied by up to ±{} % among those that meet every \
         specification, which may be the placed one; this command sees no rig and gives the \
         tuned design",
        e.count,
        number(100.0 * e.variation_fraction, 3)
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The sentence is made from the options: a clause appears exactly when this tuning
    /// differs from run's default configuration, and the rig's ensemble is run's.
    #[test]
    fn the_sentence_names_what_differs_and_only_that() {
        let plant = servolab::brief::g1_zoh(0.04).unwrap();
        let reference = servolab::trajectory::build_trajectory(
            &servolab::trajectory::TrajectorySpec::brief(),
            plant.time_base(),
        )
        .unwrap()
        .position_counts;
        let mut options = TuneOptions::for_plant(ControllerKind::Pd, &plant, &reference).unwrap();
        let run = RunConfig::default();
        let s = why_it_differs(ControllerKind::Pd, &options, 1);
        assert!(s.contains("used 1 model (the plant)"), "{s}");
        assert!(s.contains("load step of 0 V"), "{s}");
        assert!(!s.contains("PM ≥"), "{s}");
        assert!(!s.contains("seed"), "{s}");
        let ensemble = format!("the lab rig and {} rigs", run.lab.ensemble.count);
        assert!(s.contains(&ensemble), "{s}");
        options.load_step_v = 0.15;
        options.constraints.min_phase_margin_deg = 40.0;
        options.seed = run.design.seed + 1;
        let s = why_it_differs(ControllerKind::Pd, &options, 3);
        assert!(
            s.contains("used 3 models (the plant and 2 --robust-model"),
            "{s}"
        );
        assert!(!s.contains("load step of 0 V"), "{s}");
        assert!(s.contains("held PM ≥ 40° where run holds 30°"), "{s}");
        assert!(s.contains(&format!("seed {}", run.design.seed + 1)), "{s}");
        let p = why_it_differs(ControllerKind::P, &options, 1);
        assert!(p.contains("run submits no p"), "{p}");
    }
}
