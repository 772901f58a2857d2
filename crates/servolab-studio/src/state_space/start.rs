//! Part II's starting point.
//!
//! A run folder whose `controllers/` holds Part II files (`<initials>ss….m`) gives the design
//! model they were made on (their `Phi`, `Gam`, `H`) and its designs: each file with the structure its `summary.json` row states (the
//! poles or Bryson's maxima, the estimator, integral action, the reference input). A structure
//! is checked by designing it again: where the gain K (with Ki) or the estimator gain L differs
//! from the file's by more than [`REPRODUCE_TOLERANCE`] (relative), e.g. a run whose
//! `[statespace]` Kalman noise was not the default, that part is placed at the file's own
//! closed-loop or estimator poles (a single-output design's gains are fixed by its poles), and
//! the design's note says so. Otherwise the studio realizes its model as `servolab run` does
//! ([`servolab::pipeline::state_space::realize`]) and offers `servolab run`'s four designs
//! with the default `[statespace]` table for ζ 0.7 and the reference's suggested ωn.

use std::path::{Path, PathBuf};

use serde::Serialize;
use servolab::lti::{Discrete, TransferFunction};
use servolab::pipeline::config::StateSpaceConfig;
use servolab::pipeline::state_space::{StateSpaceInputs, design_specs, realize};
use servolab::statespace::design::{Design, design};
use servolab::statespace::estimator::{EstimatorKind, EstimatorSource};
use servolab::statespace::mfile;
use servolab::statespace::place::PoleSpec;
use servolab::statespace::{ComplexValue, StateSpace};

use super::{GainSpec, REPRODUCE_TOLERANCE, StateSpaceSpec};

/// A Part II design to start from.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StartStateSpace {
    /// Its name (the run's, e.g. `pole placement, feed-forward`).
    pub name: String,
    /// The design as the page edits it.
    pub spec: StateSpaceSpec,
    /// Where it came from, and anything changed to reproduce the run's file.
    pub note: String,
}

/// Part II's starting point (module doc).
#[derive(Debug, Clone, PartialEq)]
pub struct StateSpaceStart {
    /// The design model, or why there is none.
    pub plant: Result<StateSpace, String>,
    /// Where the design model came from, in words.
    pub plant_words: String,
    /// The designs to start from.
    pub designs: Vec<StartStateSpace>,
}

/// Part II's starting point for a session (module doc): the run folder's Part II files when
/// `from` holds some, else `servolab run`'s designs on `plant`. Files read are added to
/// `inputs`.
pub fn start(
    from: Option<&Path>,
    plant: &TransferFunction<Discrete>,
    target: (f64, f64),
    inputs: &mut Vec<PathBuf>,
) -> StateSpaceStart {
    if let Some(dir) = from
        && let Some(found) = from_run_folder(dir, plant, inputs)
    {
        return found;
    }
    match defaults(plant, target) {
        Ok(s) => s,
        Err(e) => StateSpaceStart {
            plant: Err(format!(
                "the model has no state-space realization ({e}): Part II needs a strictly \
                 proper model"
            )),
            plant_words: String::new(),
            designs: Vec::new(),
        },
    }
}

fn defaults(
    plant: &TransferFunction<Discrete>,
    (zeta, wn): (f64, f64),
) -> servolab::Result<StateSpaceStart> {
    let realization = realize("the model", plant)?;
    let reference = servolab::build_trajectory(
        &servolab::trajectory::TrajectorySpec::brief(),
        plant.time_base(),
    )?;
    let config = StateSpaceConfig::default();
    let inputs = StateSpaceInputs {
        model: ("the model", plant),
        reference: &reference,
        target: servolab::design::targets::PoleTarget {
            damping_ratio: zeta,
            natural_frequency_rad_s: wn,
        },
        friction_v: None,
        command_limit_v: servolab::brief::COMMAND_LIMIT_V,
        config: &config,
    };
    let designs = design_specs(&realization, &inputs)
        .into_iter()
        .map(|(name, spec, gain)| StartStateSpace {
            note: format!(
                "servolab run's design \"{name}\" on the studio's model (default [statespace] \
                 table, ζ {zeta}, ωn {} rad/s)",
                servolab_report::format::number(wn, 4)
            ),
            name,
            spec: StateSpaceSpec::from_design_spec(&spec, &gain),
        })
        .collect();
    Ok(StateSpaceStart {
        plant_words: format!(
            "the studio's model realized in states {}",
            realization.state_names.join(", ")
        ),
        plant: Ok(realization.system),
        designs,
    })
}

/// The run's Part II files with their `summary.json` structures (module doc); `None` when the
/// folder holds no readable Part II file.
fn from_run_folder(
    dir: &Path,
    plant: &TransferFunction<Discrete>,
    inputs: &mut Vec<PathBuf>,
) -> Option<StateSpaceStart> {
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).ok()?).ok()?;
    let rows = summary["designs"].as_array()?;
    let mut model: Option<StateSpace> = None;
    let mut designs = Vec::new();
    for structure in rows
        .iter()
        .map(|r| &r["structure"])
        .filter(|s| s.is_object())
    {
        let (Some(file), Some(name)) = (structure["file"].as_str(), structure["name"].as_str())
        else {
            continue;
        };
        let path = dir.join(servolab::pipeline::CONTROLLERS_FOLDER).join(file);
        let Ok(back) = mfile::read(&path) else {
            continue;
        };
        let Ok(gain) = serde_json::from_value::<GainSpec>(structure["gain"].clone()) else {
            continue;
        };
        let plant_of_file = named_states(back.design.plant.clone(), plant);
        if model.is_none() {
            model = Some(plant_of_file.clone());
        }
        let kalman = structure["estimator_source"]
            .as_str()
            .is_some_and(|s| s.contains("Kalman"));
        let (spec, note) = reproduce(&plant_of_file, &back.design, gain, kalman);
        designs.push(StartStateSpace {
            name: name.to_string(),
            spec,
            note: format!("the run's {} ({}){note}", path.display(), name),
        });
    }
    let plant = model?;
    Some(StateSpaceStart {
        plant_words: format!(
            "that of the run's Part II files in {} (states {})",
            dir.join(servolab::pipeline::CONTROLLERS_FOLDER).display(),
            plant.state_names.join(", ")
        ),
        plant: Ok(plant),
        designs,
    })
    .inspect(|_| {
        inputs.push(dir.join("summary.json"));
    })
}

/// The file's system with the state names of the model's realization when the two are the
/// same system (the run's design model is its chosen model), else `state 1`, ….
fn named_states(system: StateSpace, model: &TransferFunction<Discrete>) -> StateSpace {
    let Ok(r) = realize("", model) else {
        return system;
    };
    let same = r.system.order() == system.order()
        && close(r.system.phi.as_slice(), system.phi.as_slice(), 1e-9)
        && close(r.system.gamma.as_slice(), system.gamma.as_slice(), 1e-9)
        && close(r.system.h.as_slice(), system.h.as_slice(), 1e-9);
    if same {
        StateSpace {
            state_names: r.state_names,
            ..system
        }
    } else {
        system
    }
}

/// Whether `a` and `b` agree to `tolerance` relative to the larger norm.
fn close(a: &[f64], b: &[f64], tolerance: f64) -> bool {
    let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
    let diff: Vec<f64> = a.iter().zip(b).map(|(x, y)| x - y).collect();
    a.len() == b.len() && norm(&diff) <= tolerance * norm(a).max(norm(b)).max(f64::MIN_POSITIVE)
}

/// The z-plane points of `poles` for a [`PoleSpec`] list (a complex pair once).
fn z_points(poles: &[ComplexValue]) -> Vec<PoleSpec> {
    poles
        .iter()
        .filter(|z| z.im >= 0.0)
        .map(|z| PoleSpec::ZPlane { re: z.re, im: z.im })
        .collect()
}

/// The structure `gain` of the file's `file` design as a page spec that designs the same gains
/// (module doc), and a note of what had to be placed at the file's poles.
fn reproduce(
    plant: &StateSpace,
    file: &Design,
    gain: GainSpec,
    kalman: bool,
) -> (StateSpaceSpec, String) {
    let estimator = file.estimator.as_ref();
    let mut spec = StateSpaceSpec {
        gain,
        estimator: estimator.map_or(EstimatorKind::None, |e| e.kind),
        estimator_source: match estimator {
            Some(_) if kalman => EstimatorSource::Kalman {
                noise: StateSpaceConfig::default().kalman_noise(),
            },
            Some(e) => EstimatorSource::Poles {
                poles: z_points(&e.poles),
            },
            None => EstimatorSource::Poles { poles: Vec::new() },
        },
        integral: file.integral.map(|(_, aw)| aw),
        feedforward: file.feedforward,
        friction_feedforward_v: file.friction_feedforward_v,
    };
    let gains = |d: &Design| -> (Vec<f64>, Vec<f64>) {
        let mut k: Vec<f64> = d.gain.iter().copied().collect();
        k.extend(d.integral.map(|(ki, _)| ki));
        let l = d
            .estimator
            .as_ref()
            .map_or(Vec::new(), |e| e.gain.iter().copied().collect());
        (k, l)
    };
    let (file_k, file_l) = gains(file);
    let mut notes = Vec::new();
    let made = spec
        .design_spec()
        .and_then(|s| design(plant, &s))
        .map(|d| gains(&d));
    let (k_ok, l_ok) = match &made {
        Ok((k, l)) => (
            close(k, &file_k, REPRODUCE_TOLERANCE),
            close(l, &file_l, REPRODUCE_TOLERANCE),
        ),
        Err(_) => (false, false),
    };
    if !k_ok {
        spec.gain = GainSpec::PolePlacement {
            poles: z_points(&file.closed_loop_poles),
        };
        notes.push("the gain placed at the file's closed-loop poles");
    }
    if !l_ok && let Some(e) = estimator {
        spec.estimator_source = EstimatorSource::Poles {
            poles: z_points(&e.poles),
        };
        notes.push("the estimator placed at the file's estimator poles");
    }
    let note = if notes.is_empty() {
        String::new()
    } else {
        format!(
            "; its structure does not design the file's gains again, so: {}",
            notes.join(", ")
        )
    };
    (spec, note)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::state_space::default_kalman_noise;
    use servolab::statespace::design::Feedforward;
    use servolab::statespace::realize::{motor_physical, zero_order_hold};
    use servolab::statespace::riccati::KalmanNoise;

    fn plant() -> StateSpace {
        zero_order_hold(&motor_physical(6450.0, 0.4).unwrap(), 0.04).unwrap()
    }

    fn kalman_spec(process_variance_v2: f64) -> StateSpaceSpec {
        StateSpaceSpec {
            gain: GainSpec::PolePlacement {
                poles: vec![PoleSpec::DampingFrequency {
                    zeta: 0.7,
                    wn_rad_s: 10.0,
                }],
            },
            estimator: EstimatorKind::Current,
            estimator_source: EstimatorSource::Kalman {
                noise: KalmanNoise {
                    process_variance_v2,
                    measurement_variance_counts2: 1.0 / 12.0,
                },
            },
            integral: None,
            feedforward: Feedforward::Trajectory,
            friction_feedforward_v: None,
        }
    }

    fn estimator_gain(d: &Design) -> Vec<f64> {
        d.estimator.as_ref().unwrap().gain.iter().copied().collect()
    }

    /// A run's file made with the default Kalman noise is designed again from its structure
    /// as it is; one made with other noise gets its estimator placed at the file's estimator
    /// poles, which gives the file's gain L again (a single-output estimator's gain is fixed by
    /// its poles: a second route to the same L, to 1e-6), and the note says so.
    #[test]
    fn a_structure_that_does_not_design_its_file_again_is_placed_at_the_files_poles() {
        let plant = plant();
        let gain = kalman_spec(0.0).gain;
        let default = default_kalman_noise().process_variance_v2;
        for (variance, reproduced) in [(default, true), (0.5, false)] {
            let file = design(&plant, &kalman_spec(variance).design_spec().unwrap()).unwrap();
            let (spec, note) = reproduce(&plant, &file, gain.clone(), true);
            assert_eq!(note.is_empty(), reproduced, "{note}");
            assert_eq!(
                matches!(spec.estimator_source, EstimatorSource::Kalman { .. }),
                reproduced
            );
            let again = design(&plant, &spec.design_spec().unwrap()).unwrap();
            assert!(
                close(&estimator_gain(&again), &estimator_gain(&file), 1e-6),
                "{:?} vs {:?}",
                estimator_gain(&again),
                estimator_gain(&file)
            );
            assert!(close(
                again.gain.as_slice(),
                file.gain.as_slice(),
                REPRODUCE_TOLERANCE
            ));
        }
    }
}
